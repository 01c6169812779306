"""The exact rewrite a - (a - b) -> b of the proof's graph: the same function (CasADi and the
independent model), enclosures that still contain every value, and narrower over a t interval."""

from __future__ import annotations

import casadi as ca
import numpy as np
from certificate_reference import vdot

from sfc_verify.certificate.interval_ad import evaluate
from sfc_verify.certificate.proof import vdot_functions
from sfc_verify.certificate.rewrite import cancel_differences


def test_a_minus_a_minus_b_is_b_and_nothing_else_changes():
    x, t = ca.SX.sym("x"), ca.SX.sym("t")
    expr = ca.vertcat(ca.sin(t) - (ca.sin(t) - x), ca.cos(t) - (ca.sin(t) - x), (t - x) - t)
    out = cancel_differences(expr)
    assert str(out[0]) == "x"  # the two sin(t) are merged first, then cancelled
    assert "sin" in str(out[1]) and "cos" in str(out[1])  # a different a: kept
    f0, f1 = ca.Function("f0", [x, t], [expr]), ca.Function("f1", [x, t], [out])
    rng = np.random.default_rng(0)
    for xv, tv in rng.uniform(-3, 3, (20, 2)):
        np.testing.assert_allclose(np.asarray(f1(xv, tv)), np.asarray(f0(xv, tv)), atol=1e-12)


def _boxes(rng, B, t_width):
    lo = np.column_stack([rng.uniform(0, 9.9, B), rng.uniform(-1.5, 1.5, (B, 4))])
    hi = lo + np.column_stack([np.full(B, t_width), rng.uniform(0, 0.1, (B, 4))])
    return lo, hi


def test_the_rewritten_vdot_is_the_loop_and_its_enclosures_hold(
    half_friction, half_friction_sampled
):
    """At random points the rewritten dV/dt equals the graph as built and the independent model
    (friction x 0.5); over random boxes with a t width its enclosure contains the independent
    model's values and is narrower than the one of the graph as built."""
    P = half_friction_sampled.P
    T = np.linalg.inv(np.linalg.cholesky(P).T)
    f, dq = vdot_functions(half_friction, "sfc-ff", P, T)
    f0, _ = vdot_functions(half_friction, "sfc-ff", P, T, cancel=False)
    rng = np.random.default_rng(8)
    B = 300
    lo, hi = _boxes(rng, B, 0.01)
    enc_s = evaluate(dq, [(lo[:, :1], hi[:, :1]), (lo[:, 1:], hi[:, 1:])], grad=False)
    slo = np.stack([np.where(d.lo > 0, 1.0, -1.0) for d in enc_s], axis=1)
    shi = np.stack([np.where(d.hi < 0, -1.0, 1.0) for d in enc_s], axis=1)
    ins = [(lo[:, :1], hi[:, :1]), (lo[:, 1:], hi[:, 1:]), (slo, shi)]
    enc, enc0 = evaluate(f, ins)[0], evaluate(f0, ins)[0]
    for k in range(B):
        p = lo[k] + (hi[k] - lo[k]) * rng.uniform(size=5)
        x = T @ p[1:]
        s = np.sign(np.asarray(dq(p[0], p[1:])).ravel())
        v = float(f(p[0], p[1:], s))
        assert abs(v - float(f0(p[0], p[1:], s))) <= 1e-9 * (1 + abs(v))
        ref = vdot(P, p[0], x, 0.5)
        assert abs(v - ref) <= 1e-7 * (1 + abs(ref))
        assert enc.lo[k] <= ref <= enc.hi[k]
    ratio = (enc.hi - enc.lo) / (enc0.hi - enc0.lo)
    print(f"width ratio: median {np.median(ratio):.3g}, max {np.max(ratio):.3g}")
    assert np.median(ratio) < 0.8
