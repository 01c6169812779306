"""The product form of :mod:`sfc_verify.certificate.product`: rounded interval sums and products
that contain the exact rational results, and an upper bound of dV/dt over random boxes (CasADi's
point values and the independent model), tighter than the centred form on most boxes."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
from certificate_reference import vdot

from sfc_verify.certificate.forms import gradient_terms
from sfc_verify.certificate.interval_ad import evaluate
from sfc_verify.certificate.product import (
    alpha_objective,
    exact_product,
    product_upper,
    shell_alpha,
)
from sfc_verify.certificate.proof import _jacobian, rate_function, vdot_functions


def _ins(a, b):
    """The (t, y, sigma) inputs of the CasADi functions for boxes [a, b] (rows)."""
    return [(a[:, :1], b[:, :1]), (a[:, 1:5], b[:, 1:5]), (a[:, 5:], b[:, 5:])]


def _loop(scenario, P):
    """T, the dV/dt and dq functions, the rate function and the exact P T of the 2-joint loop."""
    T = np.linalg.inv(np.linalg.cholesky(P).T)
    vf, dq = vdot_functions(scenario, "sfc-ff", P, T)
    return T, vf, dq, rate_function(scenario, "sfc-ff", T), exact_product(P, T)


def _boxes(rng, B, s, y_range, y_width):
    """B random boxes of (t, y) with sgn(dq) = s: lo, hi, midpoint, outward radius."""
    lo = np.column_stack(
        [rng.uniform(0, 9.9, B), rng.uniform(*y_range, (B, 4)), np.tile(s, (B, 1))]
    )
    hi = lo + np.column_stack(
        [rng.uniform(0, 0.01, B), rng.uniform(0, y_width, (B, 4)), 0 * lo[:, 5:]]
    )
    mid = 0.5 * (lo + hi)
    return lo, hi, mid, np.nextafter(np.maximum(hi - mid, mid - lo), np.inf)


def _at_mid(vf, rf, lo, hi, mid):
    """dV/dt at the midpoints, f at the midpoints (lo, hi), f's interval Jacobian over the box."""
    pm = evaluate(vf, _ins(mid, mid), grad=False)[0]
    fm = evaluate(rf, _ins(mid, mid), grad=False)
    fmid = (np.stack([v.lo for v in fm], 1), np.stack([v.hi for v in fm], 1))
    return pm, fmid, _jacobian(evaluate(rf, _ins(lo, hi)))


def test_the_exact_product_of_float_matrices_is_enclosed():
    rng = np.random.default_rng(0)
    for _ in range(20):
        A = rng.standard_normal((4, 4)) * 10.0 ** rng.integers(-3, 4)
        B = rng.standard_normal((4, 4)) * 10.0 ** rng.integers(-3, 4)
        lo, hi = exact_product(A, B)
        for i in range(4):
            for j in range(4):
                exact = sum(Fraction(float(A[i, k])) * Fraction(float(B[k, j])) for k in range(4))
                assert Fraction(float(lo[i, j])) <= exact <= Fraction(float(hi[i, j]))
        assert np.all(hi - lo <= 1e-13 * (1 + np.abs(A) @ np.abs(B)))


def test_the_product_form_bounds_vdot_on_random_boxes(half_friction, half_friction_sampled):
    """sgn(dq) fixed to s per run: CasADi's dV/dt at random points of random boxes of (t, y) stays
    below the bound, and so does the independent model's where sgn(dq) = s there."""
    P = half_friction_sampled.P
    T, vf, dq, rf, pt = _loop(half_friction, P)
    rng = np.random.default_rng(12)
    B = 200
    checked, tighter = 0, []
    for s in ((-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)):
        lo, hi, mid, rad = _boxes(rng, B, s, (-1.5, 1.5), 0.2)
        pm, fmid, jac = _at_mid(vf, rf, lo, hi, mid)
        ub, share = product_upper(pm.hi, pt, mid, rad, fmid, jac)
        assert share.shape == lo.shape and np.all(share >= 0)
        g = evaluate(vf, _ins(lo, hi))[0]
        tighter.append(ub < pm.hi + gradient_terms(g, rad).sum(axis=1))
        for _ in range(5):
            p = lo + (hi - lo) * rng.uniform(size=lo.shape)
            v = np.asarray(vf.map(B)(p[:, 0], p[:, 1:5].T, p[:, 5:].T)).ravel()
            assert np.all(v <= ub)
            same = np.all(np.sign(np.asarray(dq.map(B)(p[:, 0], p[:, 1:5].T)).T) == s, axis=1)
            for k in np.flatnonzero(same):
                assert vdot(P, p[k, 0], T @ p[k, 1:5], 0.5) <= ub[k] + 1e-9 * (1 + abs(ub[k]))
                checked += 1
    assert checked > 200
    assert np.mean(np.concatenate(tighter)) > 0.5


def test_the_shell_multiplier_bounds_vdot_on_the_shell(half_friction, half_friction_sampled):
    """With the shell (rho_in, rho_out) the bound holds at every sampled point of a random box
    with rho_in <= |y|^2 <= rho_out (CasADi's values and the independent model's), it is below
    the bound without the shell on every box (alpha = 0 is among the candidates; rounding aside),
    and strictly below on many."""
    P = half_friction_sampled.P
    T, vf, dq, rf, pt = _loop(half_friction, P)
    shell = (1.0, 4.0)
    rng = np.random.default_rng(23)
    B = 300
    checked, model_checked, lower = 0, 0, []
    for s in ((-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)):
        lo, hi, mid, rad = _boxes(rng, B, s, (-1.8, 1.6), 0.3)
        pm, fmid, jac = _at_mid(vf, rf, lo, hi, mid)
        ub0, _ = product_upper(pm.hi, pt, mid, rad, fmid, jac)
        ub, share = product_upper(pm.hi, pt, mid, rad, fmid, jac, shell)
        assert share.shape == lo.shape and np.all(share >= 0)
        assert np.all(ub <= ub0 + 1e-9 * (1 + np.abs(ub0)))
        lower.append(ub < ub0 - 1e-6 * (1 + np.abs(ub0)))
        for _ in range(8):
            p = lo + (hi - lo) * rng.uniform(size=lo.shape)
            r2 = np.sum(p[:, 1:5] ** 2, axis=1)
            on = (shell[0] <= r2) & (r2 <= shell[1])
            v = np.asarray(vf.map(B)(p[:, 0], p[:, 1:5].T, p[:, 5:].T)).ravel()
            assert np.all(v[on] <= ub[on])
            checked += int(np.sum(on))
            same = np.all(np.sign(np.asarray(dq.map(B)(p[:, 0], p[:, 1:5].T)).T) == s, axis=1)
            for k in np.flatnonzero(same & on)[:20]:
                assert vdot(P, p[k, 0], T @ p[k, 1:5], 0.5) <= ub[k] + 1e-9 * (1 + abs(ub[k]))
                model_checked += 1
    assert checked > 2000 and model_checked > 100
    assert np.mean(np.concatenate(lower)) > 0.2


def test_the_shell_multiplier_is_near_the_best_alpha():
    """shell_alpha's alpha gives an objective no larger than alpha = 0 and within 10 % of the
    smallest over a fine grid (the objective is convex, its candidates are its piecewise linear
    part's breakpoints), on random data with the boxes' midpoints on the shell."""
    rng = np.random.default_rng(3)
    B, m = 50, 4
    c = rng.standard_normal((B, m)) * 50
    clo, chi = c - rng.uniform(0, 5, (B, m)), c + rng.uniform(0, 5, (B, m))
    h = rng.standard_normal((B, m)) * 20
    ym, ry = rng.standard_normal((B, m)), rng.uniform(0.01, 0.2, (B, m))
    shell = (1.0, 4.0)
    # midpoints on the shell (else the objective may be unbounded below: no point of the box
    # is on the shell)
    ym *= np.sqrt(rng.uniform(*shell, (B, 1)) / np.sum(ym * ym, axis=1, keepdims=True))

    def F(a):
        return alpha_objective(a, clo, chi, h, ym, ry, shell)

    best = F(shell_alpha(clo, chi, h, ym, ry, shell))
    zero = F(np.zeros(B))
    grid = np.min([F(np.full(B, a)) for a in np.linspace(-200, 200, 4001)], axis=0)
    assert np.all(best <= zero + 1e-9 * (1 + np.abs(zero)))
    assert np.all(best - grid <= 0.1 * np.abs(grid) + 1e-9)
