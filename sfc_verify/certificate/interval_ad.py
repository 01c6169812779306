"""Interval evaluation, value and gradient, of a CasADi SX Function over many boxes at once.

The Function's instruction list (:meth:`casadi.Function.instruction_id`) is replayed on NumPy
arrays of boxes with outward rounding: every sum, product and quotient is rounded one ulp outward
(``nextafter``), exp two ulps, and sin / cos take
:func:`sfc_verify.bounds.poly.npinterval.icos_sin`.
The gradient is forward-mode with interval coefficients; at a kink of fmin / fmax whose two
arguments overlap it is the hull of both branches, which encloses Clarke's generalized gradient, so
the centred form f(box) ⊂ f(m) + ∇f(box) (box - m) holds for the locally Lipschitz functions met
here (saturation, the SFC's memberships). A quotient by an interval containing 0 and a sign of an
interval containing 0 give (-inf, inf): the box then cannot be decided and is split.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from sfc_verify.bounds.poly.npinterval import icos_sin, imul

_OPS = {getattr(ca, k): k[3:] for k in dir(ca) if k.startswith("OP_")}


def _dn(x: np.ndarray) -> np.ndarray:
    return np.nextafter(x, -np.inf)


def _up(x: np.ndarray) -> np.ndarray:
    return np.nextafter(x, np.inf)


@dataclass
class IV:
    """An interval per box (lo, hi of shape (B,)) and its gradient (glo, ghi of shape (B, D)) or
    None when the gradient is zero."""

    lo: np.ndarray
    hi: np.ndarray
    glo: np.ndarray | None = None
    ghi: np.ndarray | None = None


def _gadd(a: IV, b: IV, sub: bool = False) -> tuple:
    if a.glo is None and b.glo is None:
        return None, None
    if b.glo is None:
        return a.glo, a.ghi
    assert b.ghi is not None
    blo, bhi = (-b.ghi, -b.glo) if sub else (b.glo, b.ghi)
    if a.glo is None:
        return blo, bhi
    assert a.ghi is not None
    return _dn(a.glo + blo), _up(a.ghi + bhi)


def _gscale(s_lo: np.ndarray, s_hi: np.ndarray, g: IV) -> tuple:
    """[s] * gradient of g (s per box)."""
    if g.glo is None:
        return None, None
    return imul(s_lo[:, None], s_hi[:, None], g.glo, g.ghi)


def _gsum(*terms: tuple) -> tuple:
    lo = hi = None
    for tl, th in terms:
        if tl is None:
            continue
        if lo is None:
            lo, hi = tl, th
        else:
            lo, hi = _dn(lo + tl), _up(hi + th)
    return lo, hi


def _div(a: IV, b: IV, grad: bool) -> IV:
    zero = (b.lo <= 0) & (b.hi >= 0)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        rl, rh = _dn(1.0 / b.hi), _up(1.0 / b.lo)
    rl = np.where(zero, -np.inf, rl)
    rh = np.where(zero, np.inf, rh)
    lo, hi = imul(a.lo, a.hi, rl, rh)
    lo, hi = np.where(zero, -np.inf, lo), np.where(zero, np.inf, hi)
    out = IV(lo, hi)
    if grad and (a.glo is not None or b.glo is not None):
        # d(a/b) = (da - (a/b) db) / b
        nb = IV(-hi, -lo)
        num = _gsum((a.glo, a.ghi), _gscale(nb.lo, nb.hi, b))
        if num[0] is not None:
            gl, gh = imul(rl[:, None], rh[:, None], num[0], num[1])
            bad = zero[:, None] | ~np.isfinite(gl) | ~np.isfinite(gh)
            out.glo, out.ghi = np.where(bad, -np.inf, gl), np.where(bad, np.inf, gh)
    return out


def evaluate(
    f: ca.Function,
    inputs: list[tuple[np.ndarray, np.ndarray]],
    grad: bool = True,
    seeds: list[np.ndarray] | None = None,
) -> list[IV]:
    """Enclosures of every output nonzero of ``f`` (in order, outputs concatenated) over boxes.

    ``inputs``: per input of ``f`` a pair (lo, hi) of shape (B, nnz of that input). The gradient
    is with respect to all input nonzeros, in order (D = their total count); with ``seeds`` (per
    input an array of shape (B, nnz, D), one set of D directions per box) it is the derivative
    along those directions instead (forward mode seeded with them)."""
    B = inputs[0][0].shape[0]
    offsets = np.cumsum([0] + [lo.shape[1] for lo, _ in inputs])
    D = int(offsets[-1]) if seeds is None else int(seeds[0].shape[2])
    w: dict[int, IV] = {}
    out: dict[tuple[int, int], IV] = {}
    for k in range(f.n_instructions()):
        op = _OPS.get(f.instruction_id(k), str(f.instruction_id(k)))
        ii, oo = f.instruction_input(k), f.instruction_output(k)
        if op == "INPUT":
            lo, hi = inputs[ii[0]]
            v = IV(lo[:, ii[1]].copy(), hi[:, ii[1]].copy())
            if grad:
                if seeds is None:
                    g = np.zeros((B, D))
                    g[:, offsets[ii[0]] + ii[1]] = 1.0
                else:
                    g = np.array(seeds[ii[0]][:, ii[1], :], dtype=float)
                v.glo, v.ghi = g, g.copy()
            w[oo[0]] = v
            continue
        if op == "OUTPUT":
            out[(oo[0], oo[1])] = w[ii[0]]
            continue
        if op == "CONST":
            c = float(f.instruction_constant(k))
            w[oo[0]] = IV(np.full(B, c), np.full(B, c))
            continue
        a = w[ii[0]]
        b = w[ii[1]] if len(ii) > 1 else a
        if op == "ADD":
            r = IV(_dn(a.lo + b.lo), _up(a.hi + b.hi))
            if grad:
                r.glo, r.ghi = _gadd(a, b)
        elif op == "SUB":
            r = IV(_dn(a.lo - b.hi), _up(a.hi - b.lo))
            if grad:
                r.glo, r.ghi = _gadd(a, b, sub=True)
        elif op == "NEG":
            r = IV(-a.hi, -a.lo)
            if grad and a.glo is not None:
                assert a.ghi is not None
                r.glo, r.ghi = -a.ghi, -a.glo
        elif op == "MUL":
            r = IV(*imul(a.lo, a.hi, b.lo, b.hi))
            if grad:
                r.glo, r.ghi = _gsum(_gscale(a.lo, a.hi, b), _gscale(b.lo, b.hi, a))
        elif op == "DIV":
            r = _div(a, b, grad)
        elif op == "SQ":
            m = np.where((a.lo <= 0) & (a.hi >= 0), 0.0, np.minimum(np.abs(a.lo), np.abs(a.hi)))
            M = np.maximum(np.abs(a.lo), np.abs(a.hi))
            r = IV(np.maximum(_dn(m * m), 0.0), _up(M * M))
            if grad:
                r.glo, r.ghi = _gscale(_dn(2 * a.lo), _up(2 * a.hi), a)
        elif op in ("SIN", "COS"):
            clo, chi, slo, shi = icos_sin(a.lo, a.hi)
            if op == "SIN":
                r = IV(slo, shi)
                if grad:
                    r.glo, r.ghi = _gscale(clo, chi, a)
            else:
                r = IV(clo, chi)
                if grad:
                    r.glo, r.ghi = _gscale(-shi, -slo, a)
        elif op == "EXP":
            with np.errstate(over="ignore"):
                lo, hi = np.maximum(_dn(_dn(np.exp(a.lo))), 0.0), _up(_up(np.exp(a.hi)))
            r = IV(lo, hi)
            if grad:
                r.glo, r.ghi = _gscale(lo, hi, a)
        elif op in ("FMIN", "FMAX"):
            if op == "FMIN":
                r = IV(np.minimum(a.lo, b.lo), np.minimum(a.hi, b.hi))
                first, second = a.hi < b.lo, b.hi < a.lo
            else:
                r = IV(np.maximum(a.lo, b.lo), np.maximum(a.hi, b.hi))
                first, second = a.lo > b.hi, b.lo > a.hi
            if grad and (a.glo is not None or b.glo is not None):
                z = np.zeros((B, D))
                al = a.glo if a.glo is not None else z
                ah = a.ghi if a.ghi is not None else z
                bl = b.glo if b.glo is not None else z
                bh = b.ghi if b.ghi is not None else z
                f1, f2 = first[:, None], second[:, None]
                r.glo = np.where(f1, al, np.where(f2, bl, np.minimum(al, bl)))
                r.ghi = np.where(f1, ah, np.where(f2, bh, np.maximum(ah, bh)))
        elif op == "SIGN":
            r = IV(np.sign(a.lo), np.sign(a.hi))
            if grad:
                jump = (a.lo <= 0) & (a.hi >= 0)
                g = np.where(jump[:, None], np.inf, 0.0) * np.ones((B, D))
                r.glo, r.ghi = -g, g
        elif op == "ASSIGN":
            r = a
        elif op == "TWICE":  # 2 a is exact in binary floating point
            r = IV(2 * a.lo, 2 * a.hi)
            if grad and a.glo is not None:
                assert a.ghi is not None
                r.glo, r.ghi = 2 * a.glo, 2 * a.ghi
        elif op == "INV":
            one = IV(np.ones(B), np.ones(B))
            r = _div(one, a, grad)
        elif op == "FABS":
            m = np.where((a.lo <= 0) & (a.hi >= 0), 0.0, np.minimum(np.abs(a.lo), np.abs(a.hi)))
            r = IV(m, np.maximum(np.abs(a.lo), np.abs(a.hi)))
            if grad:
                s_lo = np.where(a.lo >= 0, 1.0, -1.0)
                s_hi = np.where(a.hi <= 0, -1.0, 1.0)
                r.glo, r.ghi = _gscale(s_lo, s_hi, a)
        else:
            raise NotImplementedError(f"interval evaluation of CasADi operation {op}")
        w[oo[0]] = r
    return [out[k] for k in sorted(out)]
