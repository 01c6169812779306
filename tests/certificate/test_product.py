"""The product form of :mod:`sfc_verify.certificate.product`: rounded interval sums and products
that contain the exact rational results, and an upper bound of dV/dt over random boxes (CasADi's
point values and the independent model), tighter than the centred form on most boxes."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
from certificate_reference import vdot

from sfc_verify.certificate.forms import gradient_terms
from sfc_verify.certificate.interval_ad import evaluate
from sfc_verify.certificate.product import exact_product, product_upper
from sfc_verify.certificate.proof import _jacobian, rate_function, vdot_functions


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
    T = np.linalg.inv(np.linalg.cholesky(P).T)
    vf, dq = vdot_functions(half_friction, "sfc-ff", P, T)
    rf = rate_function(half_friction, "sfc-ff", T)
    pt = exact_product(P, T)
    rng = np.random.default_rng(12)
    B = 200
    checked, tighter = 0, []
    for s in ((-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)):
        lo = np.column_stack(
            [rng.uniform(0, 9.9, B), rng.uniform(-1.5, 1.5, (B, 4)), np.tile(s, (B, 1))]
        )
        hi = lo + np.column_stack(
            [rng.uniform(0, 0.01, B), rng.uniform(0, 0.2, (B, 4)), 0 * lo[:, 5:]]
        )
        mid = 0.5 * (lo + hi)
        rad = np.nextafter(np.maximum(hi - mid, mid - lo), np.inf)

        def ins(a, b):
            return [(a[:, :1], b[:, :1]), (a[:, 1:5], b[:, 1:5]), (a[:, 5:], b[:, 5:])]

        pm = evaluate(vf, ins(mid, mid), grad=False)[0]
        fm = evaluate(rf, ins(mid, mid), grad=False)
        fmid = (np.stack([v.lo for v in fm], 1), np.stack([v.hi for v in fm], 1))
        ub, share = product_upper(pm.hi, pt, mid, rad, fmid, _jacobian(evaluate(rf, ins(lo, hi))))
        assert share.shape == lo.shape and np.all(share >= 0)
        g = evaluate(vf, ins(lo, hi))[0]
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
