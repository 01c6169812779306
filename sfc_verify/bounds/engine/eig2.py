"""Second-order enclosures of sup lambda_max(A(p)) over boxes, for branch and bound.

A(p) is a symmetric matrix of TrigPolys in angle variables p (joint angles and, for the tensor
norms, the hyperspherical angles of unit vectors). On a box X with midpoint m, half-widths r and
delta = p - m:

1. Taylor model. A(p) = A(m) + sum_k delta_k G_k + R(p) with G_k = dA/dp_k(m) and, by the mean
   value theorem applied to each entry, |R(p)| <= sum_k r_k |dA/dp_k(X) - G_k| entrywise (the
   gradient enclosures over X minus their midpoint values: a second-order quantity). All of it in
   rigorous interval arithmetic (:mod:`sfc_verify.bounds.poly.polyfam`).
2. Eigenvector tracking. With V the float eigenvectors of A(m) (columns sorted by eigenvalue, t =
   the top one) and D_k = V'G_k V, the congruence T(p) = V(I + Y(delta)) with Y skew, Y_lt =
   sum_k delta_k D_k,lt / (lambda_t - lambda_l) = -Y_tl (zero elsewhere) removes the first-order
   coupling of the top direction with all others: in T'A(p)T the (l, t) entries are second order.
   Every other term of the exact expansion of (I + Y)'V'A(p)V(I + Y) is bounded entrywise (first
   order: sum_k r_k |D_k + Y_k'L + L Y_k| with L = V'A(m)V; second and higher order: products of
   the absolute bounds of Y, sum delta_k D_k, V'RV and L).
3. Metzler majorant. For a symmetric B and K with K_ll >= B_ll, K_lj >= |B_lj|, x'Bx <= |x|'K|x|,
   so lambda_max(B) <= lambda_max(K), bounded rigorously by Collatz-Wielandt with the Perron vector
   of K. In the tracked basis K is diagonal up to second-order terms, so the bound is lambda_t +
   sum_k |D_k,tt| r_k (the exact first-order change of the top eigenvalue) plus second-order terms,
   each coupling divided by its own gap.
4. Congruence back. lambda_k(T'AT) = theta_k lambda_k(A) with theta_k in [1 - eta, (1 + ||Y||^2)(1 +
   eta)] (Ostrowski; eta >= ||V'V - I||, and I + Y has singular values in [1, sqrt(1 + ||Y||^2)]
   for skew Y).

A first-order bound (Metzler majorant of V'(natural enclosure - A(m))V) is kept as well; the
smaller of the two is returned. The attained lower value at the midpoint is the Rayleigh quotient
of the top eigenvector at A(m), rounded down. Every float product carries the a-priori error bound
(2n + 2) eps |X||Y| of an n-term dot product.
"""

from __future__ import annotations

import numpy as np

from sfc_verify.bounds.poly.polyfam import PolyFamily
from sfc_verify.bounds.poly.trigpoly import TrigPoly

_EPS = float(np.finfo(float).eps)


def _up(x: np.ndarray, k: int = 1) -> np.ndarray:
    for _ in range(k):
        x = np.nextafter(x, np.inf)
    return x


def _dn(x: np.ndarray, k: int = 1) -> np.ndarray:
    for _ in range(k):
        x = np.nextafter(x, -np.inf)
    return x


def metzler_lambda_max(K: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rigorous upper bounds of lambda_max(K) for symmetric matrices K (N, n, n) with non-negative
    off-diagonal entries, and their (approximate, positive) Perron vectors.

    K + cI >= 0 entrywise for c = max(0, -min diag K); by Collatz-Wielandt, rho(K + cI) <= max_l
    ((K + cI) x)_l / x_l for every x > 0, here x = |top eigenvector| floored at a tiny positive
    value (entries near the top are accurate; rows with tiny x_l have ratios far below the max).
    """
    n = K.shape[-1]
    _, U = np.linalg.eigh(K)
    x = np.abs(U[:, :, -1])
    x = np.maximum(x, 1e-150 + 1e-30 * x.max(axis=-1, keepdims=True))
    dg = np.diagonal(K, axis1=-2, axis2=-1)
    c = _up(np.maximum(0.0, -dg.min(axis=-1)))
    Kc = K.copy()
    idx = np.arange(n)
    Kc[:, idx, idx] = _up(dg + c[:, None])
    y = _up(np.einsum("nlj,nj->nl", Kc, x) * (1 + (n + 2) * _EPS))
    ratio = _up(y / x).max(axis=-1)
    return _up(ratio - c, 2), x


class EigenMaxObjective:
    """Maximise lambda_max(A(p)) over ``domain`` = {variable: (lo, hi)} (rad).

    ``A``: a symmetric matrix (list of lists) of TrigPolys. The branch and bound
    (:func:`sfc_verify.bounds.engine.interval.maximize_batch`) calls :meth:`batch`. Angles that
    only the
    pruned tails depend on are not searched (the tails bound them, see :class:`TrigPoly`).
    """

    def __init__(
        self,
        A: list[list[TrigPoly]],
        domain: dict[int, tuple[float, float]],
        order: int = 2,
        basis: str = "monomial",
    ) -> None:
        n = len(A)
        self.n = n
        self.pairs = [(i, j) for i in range(n) for j in range(i, n)]
        entries = [A[i][j] for i, j in self.pairs]
        self._taylor_family(entries, domain, order, basis)
        self.E = len(entries)
        self.I = np.array([i for i, _ in self.pairs])
        self.J = np.array([j for _, j in self.pairs])
        self.stats = {"tracked": 0, "first_order": 0}

    def _taylor_family(
        self,
        entries: list[TrigPoly],
        domain: dict[int, tuple[float, float]],
        order: int,
        basis: str,
    ) -> None:
        """Set ``variables`` (the domain's angles the entries use), ``domain``, ``order``,
        ``hpairs`` and ``fam``: one family (shared monomial table) of the entries, then their
        gradients, then (order 2, the second-order Taylor model) their Hessians d2/dp_k dp_j,
        k <= j."""
        used: set[int] = set()
        for p in entries:
            used |= p.variables()
        self.variables = sorted(v for v in domain if v in used)
        self.domain = {v: domain[v] for v in self.variables}
        d = len(self.variables)
        self.order = order if d else 1
        dpolys = [[p.diff(v) for p in entries] for v in self.variables]
        self.hpairs = [(k, j) for k in range(d) for j in range(k, d)]
        fam = [p.absorb_residues() for p in entries]
        fam += [q.absorb_residues() for row in dpolys for q in row]
        if self.order >= 2:
            fam += [
                dpolys[k][e].diff(self.variables[j]).absorb_residues()
                for k, j in self.hpairs
                for e in range(len(entries))
            ]
        self.fam = PolyFamily(fam, self.variables, basis)

    def _sym(self, X: np.ndarray) -> np.ndarray:
        """(..., E, N) entry values -> (N, ..., n, n) symmetric matrices."""
        lead = X.shape[:-2]
        N = X.shape[-1]
        out = np.zeros((N, *lead, self.n, self.n))
        Xt = np.moveaxis(X, -1, 0)  # (N, ..., E)
        out[..., self.I, self.J] = Xt
        out[..., self.J, self.I] = Xt
        return out

    def enclosures(
        self, lo: np.ndarray, hi: np.ndarray, mid: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Rigorous enclosures (lower, upper), each (E + d E + P E, N), of the upper-triangle
        entries of A, then of dA/dp_k (k over the variables), then of d2A/dp_k dp_j (k <= j, the
        order of ``hpairs``): at the midpoints ``mid`` (first pair) and over the boxes [lo, hi]
        (second pair)."""
        pl, ph = self.fam.eval_points(mid)
        bl, bh = self.fam.eval(lo, hi)
        return pl, ph, bl, bh

    def batch(self, lo: np.ndarray, hi: np.ndarray):
        """(upper bound over each box, column to split, rigorous value at the midpoint,
        midpoints)."""
        n, d, E = self.n, len(self.variables), self.E
        N = lo.shape[0]
        g = (2 * n + 2) * _EPS * 1.01
        mid = 0.5 * (lo + hi)
        r = _up(np.maximum(hi - mid, mid - lo))  # (N, d)
        P = len(self.hpairs)
        pl, ph, bl, bh = self.enclosures(lo, hi, mid)
        ml, mh = pl[:E], ph[:E]
        Am_e = 0.5 * (ml + mh)
        R0 = _up(np.maximum(mh - Am_e, Am_e - ml))  # A(m) in Am_e +- R0
        nl, nh = bl[:E], bh[:E]
        Rnat = _up(np.maximum(nh - Am_e, Am_e - nl))  # A(p) in Am_e +- Rnat on the box
        A = self._sym(Am_e)
        lam, V = np.linalg.eigh(A)
        aV = np.abs(V)
        VT = np.swapaxes(V, -1, -2)
        aVT = np.swapaxes(aV, -1, -2)
        W = VT @ V
        eta = _up(
            (np.abs(W - np.eye(n)) + g * (aVT @ aV)).sum(axis=-1).max(axis=-1) * (1 + 4 * n * _EPS)
        )
        L = VT @ A @ V  # ~ diag(lam)
        errL = g * (aVT @ np.abs(A) @ aV) + 1e-300
        RL0 = _up(aVT @ self._sym(R0) @ aV * (1 + g)) + errL  # |V'A(m)V - L| <= RL0
        diag = np.arange(n)

        # -- first-order bound: Metzler majorant of V'(A(p) - Am)V from the natural enclosure
        Knat = np.abs(L) + _up(aVT @ self._sym(Rnat) @ aV * (1 + g)) + errL
        Knat[:, diag, diag] = L[:, diag, diag] + Knat[:, diag, diag] - np.abs(L[:, diag, diag])
        lm_nat, _ = metzler_lambda_max(Knat)
        first = _ostrowski_up(lm_nat, eta, np.zeros(N))
        upper = first
        split = np.argmax(hi - lo, axis=1) if d else np.zeros(N, dtype=int)

        if d:
            # -- gradients at the midpoint (G_k) and over the box
            gpl, gph = pl[E : E + d * E], ph[E : E + d * E]
            Gm = 0.5 * (gpl + gph)  # (d * E, N)
            Gr0 = _up(np.maximum(gph - Gm, Gm - gpl))
            gl, gh = bl[E : E + d * E], bh[E : E + d * E]
            grad_rad = _up(np.maximum(gh - Gm, Gm - gl))  # |dA/dp_k(xi) - Gm_k| on the box
            Gm = Gm.reshape(d, E, N)
            Gr0 = Gr0.reshape(d, E, N)
            grad_rad = grad_rad.reshape(d, E, N)
            # Taylor remainder R(p) = A(p) - A(m) - sum delta_k G_k, entrywise
            if self.order >= 2:
                # A(p) = A(m) + sum delta_k G_k + 1/2 delta'H(m)delta + R with |R| <= 1/2 sum_kj
                # r_k r_j |H_kj(X) - H_kj(m)| (Lagrange form per entry); the quadratic term is
                # projected with its signs (cancellations kept)
                hpl, hph = pl[E + d * E :], ph[E + d * E :]
                Hm = 0.5 * (hpl + hph)
                Hr0 = _up(np.maximum(hph - Hm, Hm - hpl))
                hl, hh = bl[E + d * E :], bh[E + d * E :]
                hrad = _up(np.maximum(hh - Hm, Hm - hl)).reshape(P, E, N)
                Hm = Hm.reshape(P, E, N)
                Hr0 = Hr0.reshape(P, E, N)
                kk = np.array([k for k, _ in self.hpairs])
                jj = np.array([j for _, j in self.hpairs])
                wkj = np.where(kk == jj, 0.5, 1.0)  # 1/2 sum_kj over ordered pairs
                rr = r[:, kk] * r[:, jj] * wkj[None, :]  # (N, P)
                R2e = _up(np.einsum("pen,np->en", hrad + Hr0, rr) * (1 + (P + 2) * _EPS))
                Hs = self._sym(Hm)  # (N, P, n, n)
                PH = VT[:, None] @ Hs @ V[:, None]
                errPH = g * (aVT[:, None] @ np.abs(Hs) @ aV[:, None])
                QV = _up(np.einsum("npij,np->nij", np.abs(PH) + errPH, rr) * (1 + (P + 2) * _EPS))
            else:
                R2e = _up(np.einsum("ken,nk->en", grad_rad, r) * (1 + (d + 2) * _EPS))
                QV = np.zeros((N, n, n))
            # D_k = V'G_k V (N, d, n, n) and its float / midpoint-ball error
            Gs = self._sym(Gm)  # (N, d, n, n)
            D = VT[:, None] @ Gs @ V[:, None]
            errD = (g * (aVT[:, None] @ np.abs(Gs) @ aV[:, None])) + _up(
                aVT[:, None] @ self._sym(Gr0) @ aV[:, None] * (1 + g)
            )
            # eigenvector tracking of the top direction t = n - 1
            t = n - 1
            gap = lam[:, t][:, None] - lam[:, :t]  # (N, n-1) >= 0
            scale = np.abs(lam).max(axis=-1, keepdims=True) + 1e-300
            usable = gap > 1e-9 * scale
            y = np.where(
                usable[:, None, :], D[:, :, :t, t] / np.where(usable, gap, 1.0)[:, None, :], 0.0
            )  # (N, d, n-1)
            Yk = np.zeros((N, d, n, n))
            Yk[:, :, :t, t] = y
            Yk[:, :, t, :t] = -y
            YkT = np.swapaxes(Yk, -1, -2)
            Lb = L[:, None]
            Z = D + YkT @ Lb + Lb @ Yk  # first-order terms in the tracked basis
            aYk = np.abs(Yk)
            aYkT = np.swapaxes(aYk, -1, -2)
            aL = np.abs(L)[:, None]
            errZ = (
                errD
                + g * (np.abs(D) + aYkT @ aL + aL @ aYk)
                + aYkT @ errL[:, None]
                + errL[:, None] @ aYk
            )
            F1 = _up(np.einsum("nkij,nk->nij", np.abs(Z) + errZ, r) * (1 + (d + 2) * _EPS))
            # absolute bounds of the second- and higher-order pieces
            Yab = _up(np.einsum("nkij,nk->nij", aYk, r) * (1 + (d + 2) * _EPS))
            Lab = _up(
                np.einsum("nkij,nk->nij", np.abs(D) + errD, r) * (1 + (d + 2) * _EPS)
            )  # |sum delta_k D_k|
            RV = _up(aVT @ self._sym(R2e) @ aV * (1 + g)) + RL0 + QV  # |V'(A(p) - A(m) - lin)V|
            YabT = np.swapaxes(Yab, -1, -2)
            aLL = np.abs(L)
            S2 = (
                RV
                + YabT @ Lab
                + Lab @ Yab
                + YabT @ aLL @ Yab
                + YabT @ RV
                + RV @ Yab
                + YabT @ Lab @ Yab
                + YabT @ RV @ Yab
            )
            S2 = _up(S2 * (1 + 8 * g))
            K = np.abs(L) + F1 + S2
            K[:, diag, diag] = L[:, diag, diag] + F1[:, diag, diag] + S2[:, diag, diag]
            lmK, x = metzler_lambda_max(K)
            if getattr(self, "debug", False):
                np.set_printoptions(precision=2, linewidth=220)
                for i in range(min(N, 2)):
                    print("box w", hi[i] - lo[i], "lam", lam[i], "lmK", lmK[i], "first", first[i])
                    print(
                        " K top row",
                        K[i, -1],
                        "\n F1 top",
                        F1[i, -1],
                        "\n RV top",
                        RV[i, -1],
                        "\n YL top",
                        (YabT @ Lab + Lab @ Yab)[i, -1],
                        "\n YLY",
                        (YabT @ aLL @ Yab)[i, -1],
                    )
                    print(
                        " K diag",
                        K[i, diag, diag],
                        "\n F1 diag",
                        F1[i, diag, diag],
                        "\n RV diag",
                        RV[i, diag, diag],
                    )
                    print(" Yab top col", Yab[i, :, -1])
            ynorm2 = _up((Yab * Yab).sum(axis=(-1, -2)))
            tracked = _ostrowski_up(lmK, eta, ynorm2)
            better = tracked < first
            self.stats["tracked"] += int(better.sum())
            self.stats["first_order"] += int((~better).sum())
            upper = np.minimum(first, tracked)
            # split: the variable whose half-width the tracked bound is most sensitive to
            # (first-order share x'|Z_k|x r_k plus its share of the Taylor remainder)
            sens1 = np.einsum("ni,nkij,nj->nk", x, np.abs(Z) + errZ, x) * r
            Rk = self._sym(grad_rad * r.T[:, None, :])  # (N, d, n, n), each k's remainder share
            u = np.einsum("nij,nj->ni", aV, x)
            sens2 = np.einsum("ni,nkij,nj->nk", u, Rk, u) * r.sum(axis=1)[:, None]
            score = sens1 + sens2
            split = np.argmax(score, axis=1)
            flat = ~(score.max(axis=1) > 0.0)
            split[flat] = np.argmax(hi - lo, axis=1)[flat]
        upper = np.where(eta < 0.5, upper, np.inf)

        # -- attained value at the midpoint: the Rayleigh quotient of the top eigenvector at A(m)
        v1 = V[:, :, -1]
        num = L[:, -1, -1] - RL0[:, -1, -1]
        vv = (v1 * v1).sum(axis=-1)
        den_hi = _up(vv * (1 + 2 * n * _EPS))
        den_lo = _dn(vv * (1 - 2 * n * _EPS))
        lower_mid = _dn(np.where(num >= 0, num / den_hi, num / den_lo))
        return upper, split, lower_mid, mid


def _ostrowski_up(lam_b: np.ndarray, eta: np.ndarray, ynorm2: np.ndarray) -> np.ndarray:
    """An upper bound of lambda(A) from an upper bound of lambda(T'AT), theta in [1 - eta, (1 +
    ||Y||^2)(1 + eta)]."""
    hi_theta = _up((1 + ynorm2) * (1 + eta))
    return _up(np.where(lam_b >= 0, lam_b / _dn(1 - eta), lam_b / hi_theta))
