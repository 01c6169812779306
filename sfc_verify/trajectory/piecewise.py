"""Piecewise-polynomial joint trajectories (quintic segments, splines through samples).

On segment k, t in [t_k, t_{k+1}], joint i follows q_i(t) = sum_p c[k, i, p] (t - t_k)^p. Before t_0
and after t_K the trajectory rests at its end positions (velocity and acceleration 0): the kinds
that use this module make sure that it ends at rest, so that q_d and dq_d are continuous there.

Certified suprema (:func:`sup_norm`, :func:`joint_extremes`) are exact up to outward rounding: the
coefficients are binary floats, hence exact rationals, and on each segment the maximum of f(s) =
||p(s)||^2 (or of p_i(s)) lies at s = 0, s = h or a real root of f' in (0, h); the roots are
isolated in exact rational arithmetic (FLINT's ``fmpq_poly.complex_roots``: certified balls) and f
is evaluated on them in ball arithmetic. Segments are visited in decreasing order of a float upper
bound (the largest Bernstein coefficient of f on the segment, plus 1e-12 of the sum of the absolute
values that went into it, which exceeds every rounding error of the few dozen float operations by
orders of magnitude); once that bound is below the best attained value, the remaining segments
cannot hold the maximum. A work budget (segments certified exactly) caps the effort; beyond it the
float bounds of the rest are used and the note says so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from math import comb
from typing import Any

import numpy as np
from flint import arb, fmpq, fmpq_poly

from sfc_verify.trajectory.certify import down, up

#: Work budget: segments whose maximum is computed exactly per supremum.
MAX_EXACT_SEGMENTS = 2000


@dataclass(frozen=True)
class PiecewisePolynomial:
    """``breaks`` (K + 1,) strictly increasing times (s); ``coeffs`` (K, n, d + 1), ascending powers
    of the local time s = t - breaks[k]; held constant outside [breaks[0], breaks[-1]]."""

    breaks: np.ndarray
    coeffs: np.ndarray

    @property
    def n(self) -> int:
        return int(self.coeffs.shape[1])

    @property
    def degree(self) -> int:
        return int(self.coeffs.shape[2]) - 1

    def derivative(self) -> PiecewisePolynomial:
        """d/dt, held at 0 outside the range (the trajectory rests there)."""
        d = self.degree
        if d == 0:
            return PiecewisePolynomial(self.breaks, np.zeros_like(self.coeffs))
        p = np.arange(1, d + 1, dtype=float)
        return PiecewisePolynomial(self.breaks, self.coeffs[:, :, 1:] * p)

    # -- NumPy ----------------------------------------------------------------------------------
    def values(self, t: np.ndarray, inside_only: bool = False) -> np.ndarray:
        """(n, *t.shape) values at t; outside the range the end values (or 0 with
        ``inside_only``, for derivatives)."""
        t = np.asarray(t, dtype=float)
        b = self.breaks
        tc = np.clip(t, b[0], b[-1])
        k = np.clip(np.searchsorted(b, tc, side="right") - 1, 0, len(b) - 2)
        s = tc - b[k]
        c = self.coeffs[k]  # (*shape, n, d + 1)
        out = c[..., -1]
        for p in range(self.degree - 1, -1, -1):
            out = out * s[..., None] + c[..., p]
        out = np.moveaxis(out, -1, 0)
        if inside_only:
            out = np.where((t >= b[0]) & (t <= b[-1]), out, 0.0)
        return out

    # -- Arb --------------------------------------------------------------------------------------
    def enclose(self, t: arb, inside_only: bool = False) -> list[arb]:
        """Balls of the n values at the ball t (t inside one segment, or outside the range)."""
        b = self.breaks
        if t < arb(b[0]) or t > arb(b[-1]):
            if inside_only:
                return [arb(0)] * self.n
            k, s = (0, arb(0)) if t < arb(b[0]) else (len(b) - 2, arb(b[-1]) - arb(b[-2]))
        else:
            mid = float(t.mid())
            k = int(np.clip(np.searchsorted(b, mid, side="right") - 1, 0, len(b) - 2))
            s = t - arb(b[k])
        out = []
        for i in range(self.n):
            acc = arb(0)
            for p in range(self.degree, -1, -1):
                acc = acc * s + arb(float(self.coeffs[k, i, p]))
            out.append(acc)
        return out

    # -- CasADi -----------------------------------------------------------------------------------
    @cached_property
    def _casadi(self) -> Any:
        import casadi as ca

        K, n, dp1 = self.coeffs.shape
        t = ca.MX.sym("t")
        b = ca.MX(ca.DM(self.breaks))
        tc = ca.fmin(ca.fmax(t, float(self.breaks[0])), float(self.breaks[-1]))
        k = ca.fmin(ca.fmax(ca.low(b, tc), 0), K - 1)
        s = tc - b[k]
        flat = ca.MX(ca.DM(self.coeffs.reshape(-1)))
        outs = []
        for i in range(n):
            acc = flat[k * (n * dp1) + i * dp1 + (dp1 - 1)]
            for p in range(dp1 - 2, -1, -1):
                acc = acc * s + flat[k * (n * dp1) + i * dp1 + p]
            outs.append(acc)
        # never inlined: SX expressions call it (CasADi evaluates the segment lookup in MX only)
        return ca.Function("piecewise", [t], [ca.vertcat(*outs)], {"never_inline": True})

    def casadi_values(self, t: Any, inside_only: bool = False) -> list:
        import casadi as ca

        v = self._casadi(t)
        if inside_only:
            inside = ca.logic_and(t >= float(self.breaks[0]), t <= float(self.breaks[-1]))
            v = ca.if_else(inside, v, 0.0)
        return [v[i] for i in range(self.n)]


# -- certified suprema
# ------------------------------------------------------------------------------


def _square_norm(c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Coefficients (K, 2d + 1) of sum_i p_i(s)^2 and of sum_i |p_i|(s)^2 (absolute values)."""
    K, n, dp1 = c.shape
    f = np.zeros((K, 2 * dp1 - 1))
    fa = np.zeros_like(f)
    a = np.abs(c)
    for p in range(dp1):
        for q in range(dp1):
            f[:, p + q] += np.einsum("ki,ki->k", c[:, :, p], c[:, :, q])
            fa[:, p + q] += np.einsum("ki,ki->k", a[:, :, p], a[:, :, q])
    return f, fa


def _bernstein_upper(f: np.ndarray, fa: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Float upper bound of max_{s in [0, h_k]} f_k(s) per segment (see the module docstring)."""
    D = f.shape[1] - 1
    hp = h[:, None] ** np.arange(D + 1)
    a, aa = f * hp, fa * hp
    best = np.full(len(h), -np.inf)
    for j in range(D + 1):
        w = np.array([comb(j, m) / comb(D, m) if m <= j else 0.0 for m in range(D + 1)])
        bj = a @ w
        err = 1e-12 * (aa @ w) + 1e-300
        best = np.maximum(best, bj + err)
    return best


def _exact_segment_max(poly: fmpq_poly, h: float) -> tuple[float, float, float]:
    """(lower, upper, witness s) of max_{s in [0, h]} poly(s), rigorous."""
    ha = arb(h)
    cands: list[tuple[arb, float]] = [(arb(0), 0.0), (ha, h)]
    dpoly = poly.derivative()
    if dpoly.degree() >= 1:
        roots: Any = dpoly.complex_roots()  # [(acb ball, multiplicity), ...]
        for root, _mult in roots:
            re, im = root.real, root.imag
            if not im.contains(0):
                continue
            if re.upper() < 0 or re.lower() > ha:
                continue
            lo = max(float(re.lower()), 0.0)
            hi = min(float(re.upper()), h)
            lo = math.nextafter(lo, -math.inf) if lo > 0 else 0.0
            hi = math.nextafter(hi, math.inf) if hi < h else h
            ball = arb(max(lo, 0.0)).union(arb(min(hi, h)))
            cands.append((ball, float(re.mid())))
    lower, upper, wit = -math.inf, -math.inf, 0.0
    for ball, mid in cands:
        val = _eval_fmpq(poly, ball)
        upper = max(upper, up(val))
        s = min(max(mid, 0.0), h)
        pv = down(_eval_fmpq(poly, arb(s)))
        if pv > lower:
            lower, wit = pv, s
    return lower, max(upper, lower), wit


def _eval_fmpq(poly: fmpq_poly, x: arb) -> arb:
    acc = arb(0)
    for c in reversed(poly.coeffs()):
        acc = acc * x + arb(c)
    return acc


def _exact(x: float) -> fmpq:
    return fmpq(*float(x).as_integer_ratio())


def _segment_poly(c: np.ndarray, square: bool) -> fmpq_poly:
    """Exact f(s) = sum_i p_i(s)^2 (``square``) or p_0(s) of one segment's coefficients (n, d+1)."""
    polys = [fmpq_poly([_exact(x) for x in row]) for row in c]
    if not square:
        return polys[0]
    out = fmpq_poly([0])
    for p in polys:
        out += p * p
    return out


@dataclass(frozen=True)
class SegmentMax:
    lower: float
    upper: float
    witness_t: float
    converged: bool
    exact_segments: int


def _maximize(
    pp: PiecewisePolynomial, square: bool, max_exact: int = MAX_EXACT_SEGMENTS
) -> SegmentMax:
    """max over [t_0, t_K] of sum_i p_i^2 (``square``) or of p_0."""
    b, c = pp.breaks, pp.coeffs
    h = np.diff(b)
    if square:
        f, fa = _square_norm(c)
    else:
        f, fa = c[:, 0, :], np.abs(c[:, 0, :])
    ub = _bernstein_upper(f, fa, h)
    # cheap attained candidates: segment ends and midpoints (floats, for the visiting order)
    order = np.argsort(-ub, kind="stable")
    lower, upper, wit = -math.inf, -math.inf, float(b[0])
    exact = 0
    converged = True
    for k in order:
        if ub[k] <= lower:
            break
        if exact >= max_exact:
            converged = False
            upper = max(upper, float(ub[k]))  # valid float bound of every remaining segment
            break
        lo_k, hi_k, s_k = _exact_segment_max(_segment_poly(c[k], square), float(h[k]))
        exact += 1
        upper = max(upper, hi_k)
        if lo_k > lower:
            lower, wit = lo_k, float(b[k]) + s_k
    return SegmentMax(lower, max(upper, lower), wit, converged, exact)


def sup_norm(pp: PiecewisePolynomial) -> SegmentMax:
    """Certified enclosure of sup_{t in [t_0, t_K]} ||p(t)||_2 (the square root of the maximum of
    the squared norm, rounded outward)."""
    m = _maximize(pp, square=True)
    lo = down(arb(max(m.lower, 0.0)).sqrt())
    hi = up(arb(max(m.upper, 0.0)).sqrt())
    return SegmentMax(max(lo, 0.0), hi, m.witness_t, m.converged, m.exact_segments)


def joint_extremes(pp: PiecewisePolynomial, i: int) -> tuple[SegmentMax, SegmentMax]:
    """Certified enclosures of (max_t p_i(t), max_t -p_i(t)) over [t_0, t_K]."""
    one = PiecewisePolynomial(pp.breaks, pp.coeffs[:, i : i + 1, :])
    neg = PiecewisePolynomial(pp.breaks, -pp.coeffs[:, i : i + 1, :])
    return _maximize(one, square=False), _maximize(neg, square=False)
