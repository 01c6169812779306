"""Vectorised, rigorous interval evaluation of many TrigPolys over many boxes (sparse matrices).

A family of polynomials on the cos/sin lift shares one table of *factors* c_v^a s_v^b (one angle
each) and one table of *monomials* (products of factors of distinct angles). Over a box of angles:

- each factor's range is computed exactly (endpoint values and every critical angle of
  cos^a sin^b that may lie in the interval: multiples of pi/2 and, for b = 1, the angles with
  tan^2 = 1/a), widened by (a + b) * 1e-15 for the platform's cos/sin (accurate to an ulp on
  |x| <= 8, as in :mod:`sfc_verify.bounds.poly.npinterval`);
- a monomial's range is the interval product of its factors' ranges (exact up to rounding, since
  the factors depend on different angles). Monomials share prefixes (a monomial is its longest
  proper prefix times one factor), so each costs one interval product. Every factor lies in
  [-1, 1], so each product in round-to-nearest is off by at most one unit roundoff u in absolute
  value; the monomial enclosures are widened by (level + 1) u at the end;
- a polynomial's range is C mid(m) +- (|C| rad(m) + e), two sparse products, where e covers the
  coefficient balls, the monomial widening and the a-priori error (T + 4) u sum |c| of any
  floating-point summation order of T terms; plus the polynomial's ``tail`` (the rigorous bound of
  the terms pruned from it, see :class:`~sfc_verify.bounds.poly.trigpoly.TrigPoly`).

Point values (:meth:`PolyFamily.eval_points`) skip the interval products: monomials are products of
float cos/sin values, and the error bound is a constant per polynomial (every |monomial| <= 1).

``basis="fourier"``: the same machinery on the factors cos(j q_v), sin(j q_v) (every c^a s^b is
an exact dyadic combination of them, :func:`fourier_terms`); a factor's range is that of cos or
sin over [j lo, j hi], widened for the rounding of j lo, j hi. The monomial basis after the
reduction s^2 = 1 - c^2 carries large cancelling coefficients (sum |coef| of ||C(q)||_F^2 over its
sampled maximum: bundled ur5_6dof 47x in monomials, 2.1x in the Fourier basis; example-robot-data
UR5 119x and 1.3x, Kinova 113x and 1.9x), so its enclosures are wider: 0.68-0.76x the width in
Fourier on ur5_6dof's Christoffel symbols and M, and the k_M flattening's search reaches a gap of
0.27 instead of 0.93 with 20 000 boxes (``benchmarks/bench_fourier.py``).
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import scipy.sparse as sps
from flint import arb

from sfc_verify.bounds.poly import ckernel
from sfc_verify.bounds.poly.trigpoly import Mono, TrigPoly, down, up

_EPS = float(np.finfo(float).eps)
_U = 0.5 * _EPS
_TWO_PI = 2.0 * math.pi
_HALF_PI = 0.5 * math.pi
#: absolute error allowed for the platform's cos / sin of |x| <= 8 (rad)
_TRIG_ERR = 1e-15
#: Families with fewer monomial-tree nodes keep the NumPy loops (a call's fixed cost is not worth
#: it; the 2-DOF arm's families stay on the path of its committed report).
COMPILED_MIN_NODES = 64


def _dn(x: np.ndarray) -> np.ndarray:
    return np.nextafter(x, -np.inf)


def _upr(x: np.ndarray) -> np.ndarray:
    return np.nextafter(x, np.inf)


def _may_contain(a: np.ndarray, b: np.ndarray, angle: float, slack: float = 1e-12) -> np.ndarray:
    """Whether angle + 2 pi k may lie in [a, b] for some integer k (conservative)."""
    k = np.ceil((a - angle) / _TWO_PI - slack)
    return angle + k * _TWO_PI <= b + slack


def _critical(a: int, b: int) -> list[tuple[float, float]]:
    """(angle, value of cos^a sin^b there) for every critical angle of cos^a sin^b in [0, 2 pi)."""
    out = []
    for ang, c, s in ((0.0, 1, 0), (_HALF_PI, 0, 1), (math.pi, -1, 0), (3 * _HALF_PI, 0, -1)):
        out.append((ang, float(c**a * s**b)))
    if b == 1 and a >= 1:
        t0 = math.atan(math.sqrt(1.0 / a))
        cm, sm = math.sqrt(a / (a + 1.0)), math.sqrt(1.0 / (a + 1.0))
        for ang, sc, ss in ((t0, 1, 1), (math.pi - t0, -1, 1), (math.pi + t0, -1, -1)):
            out.append((ang, (sc * cm) ** a * (ss * sm)))
        out.append((_TWO_PI - t0, cm**a * (-sm)))
    return out


_UNIVARIATE: dict[tuple[int, int], dict[tuple[int, int], Fraction]] = {}


def _univariate_fourier(a: int, b: int) -> dict[tuple[int, int], Fraction]:
    """cos^a sin^b (b in {0, 1}) as sum of coef * f_j with f = (j, 0): cos(j x), (j, 1):
    sin(j x) (j >= 0, (0, 0) the constant); exact dyadic rationals."""
    key = (a, b)
    if key in _UNIVARIATE:
        return _UNIVARIATE[key]
    cur: dict[tuple[int, int], Fraction] = {(0, 0): Fraction(1)}
    for kind in [0] * a + [1] * b:
        nxt: dict[tuple[int, int], Fraction] = {}
        for (j, k), c in cur.items():
            h = c / 2
            if kind == 0:  # cos x cos jx = (cos(j+1)x + cos(j-1)x) / 2, same for sin jx
                parts = [(j + 1, k, h), (j - 1, k, h)]
            elif k == 0:  # sin x cos jx = (sin(j+1)x - sin(j-1)x) / 2
                parts = [(j + 1, 1, h), (j - 1, 1, -h)]
            else:  # sin x sin jx = (cos(j-1)x - cos(j+1)x) / 2
                parts = [(j - 1, 0, h), (j + 1, 0, -h)]
            for jj, kk, cc in parts:
                if jj < 0:  # cos(-jx) = cos(jx), sin(-jx) = -sin(jx)
                    jj, cc = -jj, (cc if kk == 0 else -cc)
                if jj == 0 and kk == 1:
                    continue  # sin(0) = 0
                nxt[(jj, kk)] = nxt.get((jj, kk), Fraction(0)) + cc
        cur = {jk: c for jk, c in nxt.items() if c != 0}
    _UNIVARIATE[key] = cur
    return cur


_MONO_FOURIER: dict[Mono, list[tuple[Mono, arb]]] = {}


def _mono_fourier(mono: Mono) -> list[tuple[Mono, arb]]:
    """One monomial prod_v c_v^a s_v^b in the Fourier basis (cached: families share monomials)."""
    got = _MONO_FOURIER.get(mono)
    if got is not None:
        return got
    acc: list[tuple[Mono, Fraction]] = [((), Fraction(1))]
    for v, a, b in mono:
        opts = [((v, j, k) if j else None, c) for (j, k), c in _univariate_fourier(a, b).items()]
        acc = [(m + ((f,) if f is not None else ()), c * d) for m, c in acc for f, d in opts]
    out = [(m, arb(c.numerator) / arb(c.denominator)) for m, c in acc]
    _MONO_FOURIER[mono] = out
    return out


def fourier_terms(p: TrigPoly) -> dict[Mono, arb]:
    """The terms of ``p`` in the Fourier basis: monomials prod_v f_v with factor triples
    (v, j, 0) = cos(j q_v), (v, j, 1) = sin(j q_v), j >= 1 (the constant is ()). Exact: every
    c^a s^b is a dyadic combination of cos(j q), sin(j q) (exact in Arb), and the coefficient
    balls are scaled by them in ball arithmetic (``p``'s pruned tail is not included)."""
    out: dict[Mono, arb] = {}
    for mono, coef in p.terms.items():
        for m, d in _mono_fourier(mono):
            term = coef * d
            prev = out.get(m)
            out[m] = term if prev is None else prev + term
    return out


def _fourier_range(
    lo: np.ndarray, hi: np.ndarray, j: int, kind: int
) -> tuple[np.ndarray, np.ndarray]:
    """Rigorous enclosure of cos(j x) (kind 0) or sin(j x) (kind 1) over x in [lo, hi]: the
    range of cos / sin over [j lo, j hi] widened by the rounding of j * lo, j * hi (relative
    2 u) and, beyond |x| = 8, by the platform's cos / sin error in proportion to |x|."""
    jl, jh = j * lo, j * hi
    jl = _dn(jl - 2 * _U * np.abs(jl))
    jh = _upr(jh + 2 * _U * np.abs(jh))
    flo, fhi = factor_range(jl, jh, 1 - kind, kind)
    extra = _TRIG_ERR * np.maximum(np.maximum(np.abs(jl), np.abs(jh)) / 8.0 - 1.0, 0.0)
    return np.maximum(flo - extra, -1.0), np.minimum(fhi + extra, 1.0)


def factor_range(lo: np.ndarray, hi: np.ndarray, a: int, b: int) -> tuple[np.ndarray, np.ndarray]:
    """Rigorous enclosure of cos(x)^a sin(x)^b over x in [lo, hi] (arrays), b in {0, 1}."""
    w = (a + b) * _TRIG_ERR + 1e-300
    fa = np.cos(lo) ** a * (np.sin(lo) ** b)
    fb = np.cos(hi) ** a * (np.sin(hi) ** b)
    flo, fhi = np.minimum(fa, fb), np.maximum(fa, fb)
    full = (hi - lo) >= _TWO_PI
    for ang, val in _critical(a, b):
        inside = full | _may_contain(lo, hi, ang)
        flo = np.where(inside, np.minimum(flo, val), flo)
        fhi = np.where(inside, np.maximum(fhi, val), fhi)
    # the irrational critical values were computed in floating point: the widening covers them
    return np.maximum(flo - w, -1.0), np.minimum(fhi + w, 1.0)


class PolyFamily:
    """Polynomials ``polys`` compiled for interval evaluation in the angle ``variables`` (the
    columns of the box arrays). Every variable a polynomial uses must be listed."""

    def __init__(
        self, polys: list[TrigPoly], variables: list[int], basis: str = "monomial"
    ) -> None:
        if basis not in ("monomial", "fourier"):
            raise ValueError(f"unknown basis {basis!r}")
        #: "monomial": factors c_v^a s_v^b (key (v, a, b)); "fourier": cos(j q_v) (key (v, j, 0))
        #: and sin(j q_v) (key (v, j, 1)), far better conditioned after the s^2 = 1 - c^2
        #: reduction (see the module docstring).
        self.basis = basis
        self.variables = list(variables)
        col = {v: i for i, v in enumerate(self.variables)}
        keys: dict[tuple[int, int, int], int] = {}
        monos: dict[tuple[int, ...], int] = {(): 0}
        rows, cols, mids, rads = [], [], [], []
        self.npolys = len(polys)
        tails = np.zeros(self.npolys)
        nterms = np.zeros(self.npolys, dtype=int)
        for pi, p in enumerate(polys):
            tails[pi] = p.tail
            terms = fourier_terms(p) if basis == "fourier" else p.terms
            nterms[pi] = len(terms)
            for mono, coef in terms.items():
                fidx = []
                for key in mono:
                    if key[0] not in col:
                        raise ValueError(f"variable {key[0]} is not among {self.variables}")
                    if key not in keys:
                        keys[key] = len(keys)
                    fidx.append(keys[key])
                t = tuple(sorted(fidx))
                if t not in monos:
                    monos[t] = len(monos)
                lo_c, hi_c = down(coef), up(coef)
                mid = 0.5 * (lo_c + hi_c)
                rows.append(pi)
                cols.append(monos[t])
                mids.append(mid)
                rads.append(math.nextafter(max(hi_c - mid, mid - lo_c), math.inf))
        self.keys = sorted(keys, key=lambda k: keys[k])
        self.key_cols = np.array([col[v] for v, _, _ in self.keys], dtype=int)
        # prefix tree: node = (parent node, factor); node 0 is the constant 1
        nodes: dict[tuple[int, ...], int] = {(): 0}
        parent, factor, level = [0], [-1], [0]
        for m in sorted(monos, key=len):
            for L in range(1, len(m) + 1):
                pre = m[:L]
                if pre not in nodes:
                    nodes[pre] = len(nodes)
                    parent.append(nodes[pre[:-1]])
                    factor.append(pre[-1])
                    level.append(L)
        self.nnodes = len(nodes)
        self.levels = []
        lv = np.array(level)
        par, fac = np.array(parent), np.array(factor)
        for L in range(1, int(lv.max(initial=0)) + 1):
            idx = np.where(lv == L)[0]
            self.levels.append((idx, par[idx], fac[idx]))
        self.node_level = lv
        ordered = sorted(monos, key=lambda m: monos[m])
        self.mono_node = np.array([nodes[m] for m in ordered], dtype=np.int64)
        self.nmonos = len(monos)
        shape = (self.npolys, self.nmonos)
        mids_a = np.array(mids, dtype=float)
        rads_a = np.array(rads, dtype=float)
        r_a, c_a = np.array(rows, dtype=int), np.array(cols, dtype=int)
        self.C = sps.csr_matrix((mids_a, (r_a, c_a)), shape=shape)
        self.Cabs = sps.csr_matrix((np.abs(mids_a), (r_a, c_a)), shape=shape)
        gamma = (int(nterms.max(initial=0)) + 4) * _EPS
        depth = int(lv.max(initial=0))
        # per polynomial: sum |c|, sum rad; the constant part of every error bound
        self.abs_sum = np.asarray(self.Cabs.sum(axis=1)).ravel()
        rad_sum = np.bincount(r_a, weights=rads_a, minlength=self.npolys) if len(rads) else 0.0
        self.const_err = _upr(
            (rad_sum + tails + (gamma + (depth + 2) * _U) * self.abs_sum) * (1 + 2 * gamma)
        )
        self.gamma = gamma
        # point evaluation: monomials from float factors, each factor within (a+b) 1e-15
        max_fac_err = max((self._point_factor_err(a, b) for _, a, b in self.keys), default=0.0)
        self.point_err = _upr(
            self.const_err + self.abs_sum * (depth * (max_fac_err + 2 * _U)) * (1 + 2 * gamma)
        )
        self.nterms = int(len(mids))
        #: the arrays of the compiled kernel (:mod:`sfc_verify.bounds.poly.ckernel`), CSR order of C
        self.tables = ckernel.Tables(
            par,
            fac,
            self.C.indptr,
            self.mono_node[self.C.indices],
            self.C.data,
            self.const_err,
            self.point_err,
            self.gamma,
        )

    def _point_factor_err(self, a: int, b: int) -> float:
        """Error of one float factor at a point with |x| <= 8 (rad)."""
        if self.basis == "fourier":  # cos(j x): the argument j * x rounded (2 u |j x|), then cos
            return _TRIG_ERR * max(1.0, a) + 2 * _U * 8.0 * a
        return (a + b) * _TRIG_ERR

    def _factor_range(self, lo, hi, a: int, b: int):
        if self.basis == "fourier":
            return _fourier_range(lo, hi, a, b)
        return factor_range(lo, hi, a, b)

    def _nodes(self, Flo: np.ndarray, Fhi: np.ndarray, N: int) -> tuple[np.ndarray, np.ndarray]:
        nlo = np.empty((self.nnodes, N))
        nhi = np.empty((self.nnodes, N))
        nlo[0] = 1.0
        nhi[0] = 1.0
        for idx, par, fac in self.levels:
            al, ah = nlo[par], nhi[par]
            bl, bh = Flo[fac], Fhi[fac]
            p1, p2, p3, p4 = al * bl, al * bh, ah * bl, ah * bh
            nlo[idx] = np.minimum(np.minimum(p1, p2), np.minimum(p3, p4))
            nhi[idx] = np.maximum(np.maximum(p1, p2), np.maximum(p3, p4))
        return nlo, nhi

    def _factors(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Ranges (nkeys, N) of every factor over the boxes [lo, hi] (shape (N, nvars))."""
        N = lo.shape[0]
        Flo = np.empty((len(self.keys), N))
        Fhi = np.empty((len(self.keys), N))
        for k, (_, a, b) in enumerate(self.keys):
            c = self.key_cols[k]
            Flo[k], Fhi[k] = self._factor_range(lo[:, c], hi[:, c], a, b)
        return Flo, Fhi

    def monomials(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Enclosures (nmonos, N) of every monomial over the boxes [lo, hi] (shape (N, nvars)),
        before the final (level + 1) u widening (see :meth:`eval`)."""
        Flo, Fhi = self._factors(lo, hi)
        nlo, nhi = self._nodes(Flo, Fhi, lo.shape[0])
        return nlo[self.mono_node], nhi[self.mono_node]

    @property
    def compiled(self) -> bool:
        """Whether :meth:`eval` and :meth:`eval_points` run the compiled kernel (else NumPy)."""
        return self.nnodes >= COMPILED_MIN_NODES and ckernel.library() is not None

    def eval(
        self, lo: np.ndarray, hi: np.ndarray, compiled: bool | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Rigorous enclosures (npolys, N) of every polynomial over the boxes [lo, hi].
        ``compiled``: force the C kernel (True) or NumPy (False); None: :attr:`compiled`. Both
        give the same numbers (:mod:`sfc_verify.bounds.poly.ckernel`)."""
        lib = ckernel.library() if (self.compiled if compiled is None else compiled) else None
        if lib is not None:
            Flo, Fhi = self._factors(lo, hi)
            return ckernel.interval(lib, self.tables, Flo, Fhi)
        ml, mh = self.monomials(lo, hi)
        mid = 0.5 * (ml + mh)
        rad = 0.5 * (mh - ml)
        val = self.C @ mid
        err = self.Cabs @ rad
        err = _upr((err * (1 + 2 * self.gamma) + 4 * _EPS * np.abs(val)) + self.const_err[:, None])
        return _dn(val - err), _upr(val + err)

    def eval_points(
        self, x: np.ndarray, compiled: bool | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Rigorous enclosures (npolys, N) of the polynomials at the points x (shape (N, nvars));
        ``compiled`` as for :meth:`eval`."""
        lib = ckernel.library() if (self.compiled if compiled is None else compiled) else None
        if lib is not None:
            lo, hi = ckernel.points(lib, self.tables, self._point_factors(x), rigorous=True)
            assert hi is not None
            return lo, hi
        val = self.eval_float(x, False)
        err = _upr(self.point_err[:, None] + 4 * _EPS * np.abs(val))
        return _dn(val - err), _upr(val + err)

    def eval_float(self, x: np.ndarray, compiled: bool | None = None) -> np.ndarray:
        """Midpoint polynomials at the points x, floating point (not rigorous by itself)."""
        F = self._point_factors(x)
        lib = ckernel.library() if (self.compiled if compiled is None else compiled) else None
        if lib is not None:
            return ckernel.points(lib, self.tables, F, rigorous=False)[0]
        nodes = np.empty((self.nnodes, x.shape[0]))
        nodes[0] = 1.0
        for idx, par, fac in self.levels:
            nodes[idx] = nodes[par] * F[fac]
        return self.C @ nodes[self.mono_node]

    def _point_factors(self, x: np.ndarray) -> np.ndarray:
        """Float factor values (nkeys, N) at the points x (shape (N, nvars))."""
        N = x.shape[0]
        F = np.empty((len(self.keys), N))
        cs: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        for k, (_, a, b) in enumerate(self.keys):
            c = int(self.key_cols[k])
            if self.basis == "fourier":
                F[k] = np.sin(a * x[:, c]) if b else np.cos(a * x[:, c])
                continue
            if c not in cs:
                cs[c] = (np.cos(x[:, c]), np.sin(x[:, c]))
            cv, sv = cs[c]
            F[k] = cv**a * sv**b if b else cv**a
        return F
