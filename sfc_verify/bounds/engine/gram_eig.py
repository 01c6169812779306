"""sup lambda_max(T(p) T(p)') over boxes, without expanding the products: the second-order
eigenvalue bound of :class:`~sfc_verify.bounds.engine.eig2.EigenMaxObjective` fed with enclosures
of the
Gram matrix computed from enclosures of its factor.

T is a K x m matrix of TrigPolys (a flattening of a tensor, see
:mod:`~sfc_verify.bounds.methods.eigen_method`); F = T T' is K x K. Expanding F's entries
multiplies the
polynomials: 12 000-160 000 terms on 6-joint arms, far more on 7-joint arms, and each term costs
time in every box. Here only T, its gradients and its Hessians are polynomial families (m K (1 +
d + d (d + 1) / 2) polynomials of the size of T's own entries); F and its derivatives follow by
the product rule,

    F = T T',  dF/dp_k = T_k T' + T T_k',  d2F/dp_k dp_j = T_kj T' + T_k T_j' + T_j T_k' + T T_kj',

in midpoint-radius (ball) interval matrix arithmetic: (A +- R_A)(B +- R_B) lies in A B +- (|A| R_B
+ R_A (|B| + R_B) + gamma |A||B|), gamma = (k + 2) eps for a k-term dot product, each radius then
rounded up. The enclosures are valid for every T; over a box they are wider than those of the
expanded polynomials (the two factors vary together), by an amount that shrinks with the box.
Units: those of T squared.
"""

from __future__ import annotations

import numpy as np

from sfc_verify.bounds.engine.eig2 import EigenMaxObjective
from sfc_verify.bounds.poly.trigpoly import TrigPoly

_EPS = float(np.finfo(float).eps)
#: an absolute floor on every product radius (covers underflow of the float products)
_TINY = 1e-300


def _ball(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Midpoint and radius of the intervals [lo, hi]: |x - mid| <= (hi - lo) / 2 + |mid - (lo +
    hi) / 2|, the second term at most eps |mid| (the rounding of mid); the float subtraction and
    products are covered by the factor (1 + 4 eps)."""
    mid = 0.5 * (lo + hi)
    return mid, (0.5 * (hi - lo) + _EPS * np.abs(mid)) * (1 + 4 * _EPS) + _TINY


def ball_matmul(
    A: np.ndarray, RA: np.ndarray, B: np.ndarray, RB: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """A ball (C, R) containing every product X Y with |X - A| <= RA and |Y - B| <= RB entrywise
    (batched over leading axes, as ``@``): R = |A| (RB + gamma |B|) + RA (|B| + RB), gamma = (k +
    2) eps for the float product A B (k-term dot products), computed as one product of the
    stacked factors; the radius is a sum of 2 k non-negative float products (relative error <=
    (2 k + 2) eps, covered by the final factor)."""
    k = A.shape[-1]
    aB = np.abs(B)
    left = np.concatenate([np.abs(A), RA], axis=-1)
    right = np.concatenate([RB + (k + 2) * _EPS * aB, aB + RB], axis=-2)
    return A @ B, (left @ right) * (1 + (4 * k + 8) * _EPS) + _TINY


def _sym_sum(C: np.ndarray, R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The ball of X + X' for X in the ball (C, R) (one float addition per entry)."""
    S = C + np.swapaxes(C, -1, -2)
    RS = R + np.swapaxes(R, -1, -2)
    return S, (RS + 2 * _EPS * np.abs(S)) * (1 + 4 * _EPS) + _TINY


def _add(C1, R1, C2, R2):
    S = C1 + C2
    return S, (R1 + R2 + 2 * _EPS * np.abs(S)) * (1 + 4 * _EPS) + _TINY


class GramEigenMaxObjective(EigenMaxObjective):
    """Maximise lambda_max(T(p) T(p)') over ``domain`` = {variable: (lo, hi)} (rad); ``T``: a
    K x m matrix (list of rows) of TrigPolys. The bound of :class:`EigenMaxObjective` (order 2)
    with the entries' enclosures from T's (see the module docstring)."""

    def __init__(
        self,
        T: list[list[TrigPoly]],
        domain: dict[int, tuple[float, float]],
        basis: str = "fourier",
        order: int = 2,
    ) -> None:
        K, m = len(T), len(T[0]) if T else 0
        self.n = K
        self.m = m
        self.pairs = [(i, j) for i in range(K) for j in range(i, K)]
        # the family: T, then dT/dp_k, then d2T/dp_k dp_j (k <= j), K m polynomials each
        self._taylor_family([p for row in T for p in row], domain, order, basis)
        self.E = len(self.pairs)
        self.I = np.array([i for i, _ in self.pairs])
        self.J = np.array([j for _, j in self.pairs])
        self.stats = {"tracked": 0, "first_order": 0}

    def _gram(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Enclosures (lower, upper), each (E + d E + P E, N), of F, dF/dp_k, d2F/dp_k dp_j from
        the enclosures [lo, hi] of T and its derivatives (the family's rows)."""
        K, m, d = self.n, self.m, len(self.variables)
        P = len(self.hpairs) if self.order >= 2 else 0
        N = lo.shape[1]
        c, r = _ball(lo, hi)  # (rows, N)

        def mats(x: np.ndarray, count: int, start: int) -> np.ndarray:
            # rows [start, start + count K m) -> (N, count, K, m)
            y = x[start : start + count * K * m].reshape(count, K, m, N)
            return np.moveaxis(y, -1, 0)

        T, RT = mats(c, 1, 0)[:, 0], mats(r, 1, 0)[:, 0]  # (N, K, m)
        Tt, RTt = np.swapaxes(T, -1, -2), np.swapaxes(RT, -1, -2)
        F, RF = ball_matmul(T, RT, Tt, RTt)
        blocks_c, blocks_r = [F[:, None]], [RF[:, None]]
        if d:
            # every T_k stacked: (N, d K, m); one product with T' gives all T_k T'
            Tk = mats(c, d, K * m).reshape(N, d * K, m)
            RTk = mats(r, d, K * m).reshape(N, d * K, m)
            S, RS = ball_matmul(Tk, RTk, Tt, RTt)
            G, RG = _sym_sum(S.reshape(N, d, K, K), RS.reshape(N, d, K, K))
            blocks_c.append(G)
            blocks_r.append(RG)
        if P:
            Th = mats(c, P, K * m * (1 + d)).reshape(N, P * K, m)
            RTh = mats(r, P, K * m * (1 + d)).reshape(N, P * K, m)
            S1, R1 = ball_matmul(Th, RTh, Tt, RTt)
            # every T_k T_j' at once: (N, d K, d K), then the blocks (k, j) of ``hpairs``
            S2, R2 = ball_matmul(Tk, RTk, np.swapaxes(Tk, -1, -2), np.swapaxes(RTk, -1, -2))
            kk = np.array([k for k, _ in self.hpairs])
            jj = np.array([j for _, j in self.hpairs])
            S2 = S2.reshape(N, d, K, d, K)[:, kk, :, jj].swapaxes(0, 1)  # (N, P, K, K)
            R2 = R2.reshape(N, d, K, d, K)[:, kk, :, jj].swapaxes(0, 1)
            S, RS = _add(S1.reshape(N, P, K, K), R1.reshape(N, P, K, K), S2, R2)
            H, RH = _sym_sum(S, RS)
            blocks_c.append(H)
            blocks_r.append(RH)
        Cc = np.concatenate(blocks_c, axis=1)  # (N, 1 + d + P, K, K)
        Rr = np.concatenate(blocks_r, axis=1)
        # upper-triangle entries in the order of ``pairs``, then rows (block, entry), columns N
        ce = np.moveaxis(Cc[:, :, self.I, self.J], 0, -1).reshape(-1, N)
        re = np.moveaxis(Rr[:, :, self.I, self.J], 0, -1).reshape(-1, N)
        return np.nextafter(ce - re, -np.inf), np.nextafter(ce + re, np.inf)

    def enclosures(
        self, lo: np.ndarray, hi: np.ndarray, mid: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """As :meth:`EigenMaxObjective.enclosures`, for F = T T' (see the module docstring)."""
        pl, ph = self._gram(*self.fam.eval_points(mid))
        bl, bh = self._gram(*self.fam.eval(lo, hi))
        return pl, ph, bl, bh
