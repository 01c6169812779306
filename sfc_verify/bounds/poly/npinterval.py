"""Vectorised interval evaluation of TrigPolys over many boxes at once (NumPy, outward rounding).

Why hand-written: the per-box Arb evaluation (:meth:`TrigPoly.eval_arb`) costs about a microsecond
per ball operation plus Python overhead, and branch and bound in 3-5 dimensions needs 10^4-10^5
boxes (``benchmarks/bench_bounds.py`` measures both). Here every operation acts on arrays of boxes:

- products of intervals take the min/max of the four endpoint products and round outward by one ulp
  (IEEE-754 products are correctly rounded, so one ``nextafter`` step encloses the exact product);
- sums over a polynomial's terms use the a-priori error bound |fl(sum) - sum| <= (T eps) sum |x_i|
  of recursive summation (any order), applied outward;
- cos / sin of an angle interval [a, b] take the endpoint values widened by 1e-15 (the platform libm
  is accurate to within an ulp on |x| <= 8) and 1 or -1 whenever an extremum k pi / 2 may lie in [a,
  b] (tested with a 1e-12 slack, which can only widen the enclosure).
Coefficients are the outward-rounded ends of the polynomial's Arb balls, so the enclosures are
rigorous for the exact (URDF-number) polynomial.
"""

from __future__ import annotations

import math

import numpy as np

from sfc_verify.bounds.poly.trigpoly import TrigPoly, down, up

_EPS = np.finfo(float).eps
_TWO_PI = 2.0 * math.pi


def _dn(x: np.ndarray) -> np.ndarray:
    return np.nextafter(x, -np.inf)


def _upr(x: np.ndarray) -> np.ndarray:
    return np.nextafter(x, np.inf)


def imul(al, ah, bl, bh):
    """Interval product, outward rounded."""
    p1, p2, p3, p4 = al * bl, al * bh, ah * bl, ah * bh
    lo = np.minimum(np.minimum(p1, p2), np.minimum(p3, p4))
    hi = np.maximum(np.maximum(p1, p2), np.maximum(p3, p4))
    return _dn(lo), _upr(hi)


def _contains_point(a, b, offset, period=_TWO_PI, slack=1e-12):
    """Whether some offset + k period (k integer) may lie in [a, b] (conservative)."""
    k = np.ceil((a - offset) / period - slack)
    return offset + k * period <= b + slack


def icos_sin(a: np.ndarray, b: np.ndarray):
    """Enclosures (cos_lo, cos_hi, sin_lo, sin_hi) of cos and sin over [a, b] (arrays)."""
    w = 1e-15
    ca, cb, sa, sb = np.cos(a), np.cos(b), np.sin(a), np.sin(b)
    clo, chi = np.minimum(ca, cb) - w, np.maximum(ca, cb) + w
    slo, shi = np.minimum(sa, sb) - w, np.maximum(sa, sb) + w
    full = (b - a) >= _TWO_PI
    chi = np.where(full | _contains_point(a, b, 0.0), 1.0, chi)
    clo = np.where(full | _contains_point(a, b, math.pi), -1.0, clo)
    shi = np.where(full | _contains_point(a, b, 0.5 * math.pi), 1.0, shi)
    slo = np.where(full | _contains_point(a, b, -0.5 * math.pi), -1.0, slo)
    return (np.clip(clo, -1, 1), np.clip(chi, -1, 1), np.clip(slo, -1, 1), np.clip(shi, -1, 1))


def _ipow(lo, hi, k):
    if k == 1:
        return lo, hi
    if k % 2 == 1:
        el, eh = _ipow(lo, hi, k - 1)
        return imul(lo, hi, el, eh)
    m = np.where((lo <= 0) & (hi >= 0), 0.0, np.minimum(np.abs(lo), np.abs(hi)))
    M = np.maximum(np.abs(lo), np.abs(hi))
    plo, phi = m, M
    for _ in range(k - 1):
        plo, phi = _dn(plo * m), _upr(phi * M)
    return np.maximum(plo, 0.0), phi


class CompiledFamily:
    """Several TrigPolys compiled for vectorised interval evaluation on a shared factor table."""

    def __init__(self, polys: list[TrigPoly], variables: list[int]) -> None:
        self.variables = list(variables)
        keys: dict[tuple[int, int, int], int] = {}
        rows, clo, chi, owner = [], [], [], []
        width = 1
        for p in polys:
            for mono in p.terms:
                width = max(width, len(mono))
        for pi, p in enumerate(polys):
            for mono, coef in p.terms.items():
                row = []
                for key in mono:
                    if key not in keys:
                        keys[key] = len(keys) + 1  # 0 is the constant factor 1
                    row.append(keys[key])
                rows.append(row + [0] * (width - len(row)))
                clo.append(down(coef))
                chi.append(up(coef))
                owner.append(pi)
        self.keys = sorted(keys, key=lambda k: keys[k])
        self.idx = np.array(rows, dtype=int).reshape(len(rows), width)
        self.clo, self.chi = np.array(clo), np.array(chi)
        self.owner = np.array(owner, dtype=int)
        self.npolys = len(polys)
        order = np.argsort(self.owner, kind="stable")
        self.idx, self.clo, self.chi, self.owner = (
            self.idx[order],
            self.clo[order],
            self.chi[order],
            self.owner[order],
        )
        self.starts = np.searchsorted(self.owner, np.arange(self.npolys))
        self.counts = np.bincount(self.owner, minlength=self.npolys)

    def eval(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Enclosures of every polynomial over boxes [lo, hi] (shape (N, len(variables))), as arrays
        of shape (npolys, N)."""
        N = lo.shape[0]
        col = {v: i for i, v in enumerate(self.variables)}
        cs: dict[int, tuple] = {}
        Flo = [np.ones(N)]
        Fhi = [np.ones(N)]
        for v, cp, sp in self.keys:
            if v not in cs:
                cs[v] = icos_sin(lo[:, col[v]], hi[:, col[v]])
            cl, ch, sl, sh = cs[v]
            fl, fh = _ipow(cl, ch, cp) if cp else (np.ones(N), np.ones(N))
            if sp:
                fl, fh = imul(fl, fh, sl, sh) if cp else (sl, sh)
            Flo.append(fl)
            Fhi.append(fh)
        F_lo, F_hi = np.array(Flo), np.array(Fhi)
        tl, th = F_lo[self.idx[:, 0]], F_hi[self.idx[:, 0]]
        for j in range(1, self.idx.shape[1]):
            tl, th = imul(tl, th, F_lo[self.idx[:, j]], F_hi[self.idx[:, j]])
        tl, th = imul(tl, th, self.clo[:, None], self.chi[:, None])
        out_lo = np.zeros((self.npolys, N))
        out_hi = np.zeros((self.npolys, N))
        nz = self.counts > 0
        if tl.shape[0]:
            starts = self.starts[nz]
            sl = np.add.reduceat(tl, starts, axis=0)
            sh = np.add.reduceat(th, starts, axis=0)
            al = np.add.reduceat(np.abs(tl), starts, axis=0)
            ah = np.add.reduceat(np.abs(th), starts, axis=0)
            cnt = self.counts[nz][:, None]
            err_l = (cnt * _EPS) * al + 1e-300
            err_h = (cnt * _EPS) * ah + 1e-300
            out_lo[nz] = _dn(sl - err_l)
            out_hi[nz] = _upr(sh + err_h)
        return out_lo, out_hi
