"""Interval branch and bound for lambda_max{M} and lambda_min{M} over the joint torus only (no
sphere angles), for arms where the Rayleigh-quotient formulation has too many dimensions (n >= 3).

On a box X with midpoint m: A = the float matrix nearest M(m); every entry of M(q) - A over X is
enclosed (the natural and the centred forms of the entry polynomials, NumPy intervals), giving a
radius matrix R with |M(q) - A| <= R entrywise, hence ||M(q) - A||_2 <= max row sum of R =: eps and,
by Weyl, lambda_max(M(q)) <= lambda_max(A) + eps, lambda_min(M(q)) >= lambda_min(A) - eps. lambda(A)
is enclosed rigorously without trusting the eigen-solver: with V from ``eigh`` (nearly orthogonal),
B = V'AV and W = V'V are computed with the a-priori error bound (2n + 2) eps |V|'|A||V| of
floating-point products; Gershgorin discs of B enclose its eigenvalues; and by Ostrowski's theorem
lambda_k(V'AV) = theta_k lambda_k(A) with theta_k in [1 - eta, 1 + eta], eta >= ||W - I||_2. The
bound converges linearly in the box width (Weyl), so the requested gap may need a large budget.
"""

from __future__ import annotations

import numpy as np

from sfc_verify.bounds.poly.npinterval import CompiledFamily
from sfc_verify.bounds.poly.trigpoly import TrigPoly

_EPS = np.finfo(float).eps


def _up(x, k=2):
    for _ in range(k):
        x = np.nextafter(x, np.inf)
    return x


def _dn(x, k=2):
    for _ in range(k):
        x = np.nextafter(x, -np.inf)
    return x


def eig_enclosure(A: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """For symmetric float matrices A (N, n, n): rigorous (lmax_hi, lmax_lo, lmin_lo, lmin_hi)."""
    n = A.shape[-1]
    _, V = np.linalg.eigh(A)
    g = (2 * n + 2) * _EPS * 1.01
    B = np.swapaxes(V, -1, -2) @ A @ V
    aV = np.abs(V)
    errB = g * (np.swapaxes(aV, -1, -2) @ np.abs(A) @ aV) + 1e-300
    W = np.swapaxes(V, -1, -2) @ V
    errW = g * (np.swapaxes(aV, -1, -2) @ aV)
    eta = _up((np.abs(W - np.eye(n)) + errW).sum(axis=-1).max(axis=-1) * (1 + 4 * n * _EPS))
    d = np.diagonal(B, axis1=-2, axis2=-1)
    off = np.abs(B).sum(axis=-1) - np.abs(d)
    rad = _up((off + errB.sum(axis=-1)) * (1 + 4 * n * _EPS))
    bmax = _up((d + rad).max(axis=-1))
    bmin = _dn((d - rad).min(axis=-1))
    dmax_lo = _dn((d - np.diagonal(errB, axis1=-2, axis2=-1)).max(axis=-1))
    dmin_hi = _up((d + np.diagonal(errB, axis1=-2, axis2=-1)).min(axis=-1))
    lmax_hi = _up(np.where(bmax >= 0, bmax / (1 - eta), bmax / (1 + eta)))
    lmin_lo = _dn(np.where(bmin >= 0, bmin / (1 + eta), bmin / (1 - eta)))
    lmax_lo = _dn(np.where(dmax_lo >= 0, dmax_lo / (1 + eta), dmax_lo / (1 - eta)))
    lmin_hi = _up(np.where(dmin_hi >= 0, dmin_hi / (1 - eta), dmin_hi / (1 + eta)))
    return lmax_hi, lmax_lo, lmin_lo, lmin_hi


class EigObjective:
    """Maximise sign * lambda_{max|min}(M(q)) (sign +1: lambda_max; -1: -lambda_min) over joint
    boxes."""

    def __init__(self, S: list[list[TrigPoly]], which: str) -> None:
        """``S``: a symmetric matrix of polynomials (for example M(q), or M(x) - M(y))."""
        if which not in ("max", "min"):
            raise ValueError(which)
        self.which = which
        n = len(S)
        self.n = n
        self.pairs = [(i, j) for i in range(n) for j in range(i, n)]
        entries = [S[i][j] for i, j in self.pairs]
        self.variables = sorted(set().union(*(p.absorb_residues().variables() for p in entries)))
        self.domain = {v: (-np.pi, np.pi) for v in self.variables}
        grads = [p.diff(v).absorb_residues() for p in entries for v in self.variables]
        vals = [p.absorb_residues() for p in entries]
        self.fam_vals = CompiledFamily(vals, self.variables)
        self.fam_grads = CompiledFamily(grads, self.variables) if self.variables else None

    def _sym(self, X: np.ndarray) -> np.ndarray:
        N = X.shape[1]
        A = np.zeros((N, self.n, self.n))
        for k, (i, j) in enumerate(self.pairs):
            A[:, i, j] = X[k]
            A[:, j, i] = X[k]
        return A

    def batch(self, lo: np.ndarray, hi: np.ndarray):
        """(upper bound of the objective, split column, rigorous value at the midpoint,
        midpoints)."""
        mid = 0.5 * (lo + hi)
        r = np.nextafter(np.maximum(hi - mid, mid - lo), np.inf)
        ml, mh = self.fam_vals.eval(mid, mid)
        A = 0.5 * (ml + mh)
        R0 = np.maximum(mh - A, A - ml)
        nl, nh = self.fam_vals.eval(lo, hi)
        Rnat = np.maximum(nh - A, A - nl)
        d = len(self.variables)
        E = len(self.pairs)
        if d:
            assert self.fam_grads is not None  # built whenever there are variables
            gl, gh = self.fam_grads.eval(lo, hi)
            G = np.maximum(np.abs(gl), np.abs(gh)).reshape(E, d, -1)  # (E, d, N)
            contrib = G * r.T[None, :, :]
            Rc = R0 + contrib.sum(axis=1)
            split = np.argmax(contrib.sum(axis=0), axis=0)
        else:
            Rc = R0
            split = np.zeros(len(lo), dtype=int)
        R = _up(np.minimum(Rnat, Rc) * (1 + 4 * d * _EPS))
        eps = _up(self._sym(R).sum(axis=-1).max(axis=-1) * (1 + 4 * self.n * _EPS))
        eps0 = _up(self._sym(R0).sum(axis=-1).max(axis=-1))
        Am = self._sym(A)
        lmax_hi, lmax_lo, lmin_lo, lmin_hi = eig_enclosure(Am)
        if self.which == "max":
            return _up(lmax_hi + eps), split, _dn(lmax_lo - eps0), mid
        return _up(-(lmin_lo - eps)), split, _dn(-(lmin_hi + eps0)), mid


def mass_matrix_diameter(M: list[list[TrigPoly]], rel_tol: float, budget_s: float):
    """sup_{x, y} ||M(x) - M(y)||_2 (kg m^2): lambda_max of M(x) - M(y) over two copies of the joint
    torus (the spectral norm, as swapping x and y negates the matrix). Returns the BnBResult."""
    from sfc_verify.bounds.engine.interval import maximize_batch

    n = len(M)
    shift = {v: v + n for v in range(n)}
    D = [[M[i][j] - M[i][j].rename(shift) for j in range(n)] for i in range(n)]
    obj = EigObjective(D, "max")
    return maximize_batch(
        obj, lambda l, u: u - l <= rel_tol * max(abs(l), abs(u)), budget_s=budget_s
    )
