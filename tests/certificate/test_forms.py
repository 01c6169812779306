"""The sequential centred form of :mod:`sfc_verify.certificate.forms`: an upper bound of every
value in the box (a kinked test function and the proof's dV/dt), never above the centred form,
and below it on most boxes."""

from __future__ import annotations

import casadi as ca
import numpy as np
from certificate_reference import vdot

from sfc_verify.certificate.forms import gradient_terms, sequential_spread
from sfc_verify.certificate.interval_ad import evaluate
from sfc_verify.certificate.proof import vdot_functions


def _bounds(f: ca.Function, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(centred, sequential) upper bounds of f (one vector input) over the boxes."""
    mid = 0.5 * (lo + hi)
    rad = np.nextafter(np.maximum(hi - mid, mid - lo), np.inf)
    g = evaluate(f, [(lo, hi)])[0]
    fm = evaluate(f, [(mid, mid)], grad=False)[0].hi
    terms = gradient_terms(g, rad)
    seq = sequential_spread(
        lambda a, b, d: evaluate(f, [(a, b)], seeds=[d[:, :, None]])[0], lo, hi, terms
    )
    return fm + terms.sum(axis=1), fm + seq


def test_a_kinked_function_is_bounded_on_random_boxes():
    z = ca.SX.sym("z", 3)
    expr = ca.sin(z[0] * z[1]) * z[2] ** 2 + ca.fmin(z[0], z[1] - z[2]) * ca.exp(z[1]) - z[0] * z[2]
    f = ca.Function("f", [z], [expr])
    rng = np.random.default_rng(4)
    lo = rng.uniform(-2, 2, (400, 3))
    hi = lo + rng.uniform(0, 0.6, (400, 3))
    centred, seq = _bounds(f, lo, hi)
    assert np.all(seq <= centred)
    assert np.mean(seq < centred) > 0.5
    for _ in range(50):
        p = lo + (hi - lo) * rng.uniform(size=lo.shape)
        v = np.asarray(f.map(len(p))(p.T)).ravel()
        assert np.all(v <= seq)


def test_the_proof_s_vdot_is_bounded_on_random_boxes(half_friction, half_friction_sampled):
    """dV/dt with sgn(dq) fixed to s over random boxes of (t, y): its values at random points, and
    the independent model's where sgn(dq) = s there, stay below the sequential bound."""
    P = half_friction_sampled.P
    T = np.linalg.inv(np.linalg.cholesky(P).T)
    vf, dq = vdot_functions(half_friction, "sfc-ff", P, T)
    t, y = ca.SX.sym("t"), ca.SX.sym("y", 4)
    rng = np.random.default_rng(6)
    B = 100
    lo = np.column_stack([rng.uniform(0, 9.9, B), rng.uniform(-1.5, 1.5, (B, 4))])
    hi = lo + np.column_stack([rng.uniform(0, 0.01, B), rng.uniform(0, 0.2, (B, 4))])
    checked = 0
    for s in ((-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)):
        f = ca.Function("f", [ca.vertcat(t, y)], [vf(t, y, ca.DM(s))])
        centred, seq = _bounds(f, lo, hi)
        assert np.all(seq <= centred) and np.mean(seq < centred) > 0.5
        for _ in range(5):
            p = lo + (hi - lo) * rng.uniform(size=lo.shape)
            v = np.asarray(f.map(B)(p.T)).ravel()
            assert np.all(v <= seq)
            same = np.all(np.sign(np.asarray(dq.map(B)(p[:, 0], p[:, 1:].T)).T) == s, axis=1)
            for k in np.flatnonzero(same):
                assert vdot(P, p[k, 0], T @ p[k, 1:], 0.5) <= seq[k] + 1e-9 * (1 + abs(seq[k]))
                checked += 1
    assert checked > 200


def test_a_seeded_derivative_is_that_column_of_the_gradient():
    z = ca.SX.sym("z", 3)
    f = ca.Function("f", [z], [ca.cos(z[0]) * z[1] / (2 + z[2] ** 2) + ca.fmax(z[0], z[2])])
    rng = np.random.default_rng(1)
    lo = rng.uniform(-1, 1, (50, 3))
    hi = lo + rng.uniform(0, 0.5, (50, 3))
    full = evaluate(f, [(lo, hi)])[0]
    assert full.glo is not None and full.ghi is not None
    col = rng.integers(0, 3, 50)
    seed = np.zeros((50, 3, 1))
    seed[np.arange(50), col, 0] = 1.0
    one = evaluate(f, [(lo, hi)], seeds=[seed])[0]
    assert one.glo is not None and one.ghi is not None and one.glo.shape == (50, 1)
    np.testing.assert_array_equal(one.glo[:, 0], full.glo[np.arange(50), col])
    np.testing.assert_array_equal(one.ghi[:, 0], full.ghi[np.arange(50), col])
    np.testing.assert_array_equal(one.lo, full.lo)
