"""The sampled stage of ``certify``: the error dynamics against an independent model, the LMI's
candidate on the x 0.5 friction arm, the witness on the paper's plant."""

from __future__ import annotations

import math

import numpy as np
import reference_integrator as ref
from certificate_reference import error_rate, vdot

from sfc_verify.certificate.dynamics import build_error_dynamics


def test_error_dynamics_match_the_independent_model(half_friction):
    """f(t, x) of the certificate is the loop of the reference integrator (friction x 0.5), also
    where joint 1 saturates."""
    dyn = build_error_dynamics(half_friction, "sfc-ff")
    rng = np.random.default_rng(3)
    for _ in range(20):
        t = float(rng.uniform(0, 10))
        x = rng.normal(0, [0.05, 0.05, 0.5, 0.5])
        got = np.asarray(dyn.f(t, x[:2], x[2:])).ravel()
        np.testing.assert_allclose(got, error_rate(t, x, 0.5)[2:], rtol=1e-9, atol=1e-9)
    # a saturated point: joint 1's feedforward peak plus a large error
    t = 4.925
    x = np.array([0.2, 0.0, 0.0, 0.0])
    u = np.asarray(dyn.parts(t, x[:2], x[2:])[1]).ravel()
    tff = np.asarray(dyn.parts(t, x[:2], x[2:])[5]).ravel()
    assert abs(u[0] + tff[0]) > 150.0  # the command exceeds the limit
    np.testing.assert_allclose(
        np.asarray(dyn.f(t, x[:2], x[2:])).ravel(), error_rate(t, x, 0.5)[2:], rtol=1e-9
    )


def test_half_friction_has_a_sampled_shell(half_friction_sampled):
    res = half_friction_sampled
    assert res.status == "undecided"  # sampling is never a proof
    assert res.c_in is not None and res.c_out is not None and res.c_in < res.c_out
    assert res.eta_per_s is not None and res.eta_per_s > 0
    assert res.witness is None
    assert np.all(np.linalg.eigvalsh(res.P) > 0)


def test_paper_plant_witness_is_real(paper_sampled):
    """The witness of the paper's plant has dV/dt > 0 by the independent model, and its
    explanation's numbers are that model's margin and friction of the joint it names."""
    res = paper_sampled
    assert res.status == "none"
    w = res.witness
    assert w is not None and w.vdot > 0
    assert vdot(res.P, w.t_s, w.x, 1.0) > 0
    np.testing.assert_allclose(vdot(res.P, w.t_s, w.x, 1.0), w.vdot, rtol=1e-7)
    j = w.joint - 1
    qd, dqd, ddqd = ref.desired(w.t_s)
    margin = ref.LIMIT[j] - abs(ref.tau_desired(qd, dqd, ddqd)[j])
    assert math.isclose(w.margin_N_m[j], margin, rel_tol=1e-9)
    assert f"{margin:.4g} N m" in w.explanation
    d = w.to_dict()
    assert d["joint"] == w.joint and len(d["q_error_deg"]) == 2


def test_runs_from_the_shell_boundary_stay_inside_and_enter_the_inner_set(half_friction_sampled):
    """Simulated (independent RK4, friction x 0.5) from points of V = c_out at several phases t0:
    V stays <= c_out and reaches V <= c_in within the entry-time bound."""
    from certificate_reference import simulate

    res = half_friction_sampled
    P, c_in, c_out = res.P, res.c_in, res.c_out
    assert c_in is not None and c_out is not None and res.entry_time_s is not None
    L = np.linalg.cholesky(P)
    rng = np.random.default_rng(11)
    horizon = min(res.entry_time_s, 2.0)
    for t0 in (0.3, 3.2, 4.9):
        for _ in range(2):
            u = rng.standard_normal(4)
            x0 = np.linalg.solve(L.T, u / np.linalg.norm(u)) * np.sqrt(c_out)
            _, xs = simulate(t0, x0, horizon, 0.5, h=1e-3)
            V = np.einsum("ki,ij,kj->k", xs, P, xs)
            assert V.max() <= c_out * (1 + 1e-9)
            assert V.min() <= c_in
