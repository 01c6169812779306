"""The trajectory kinds fourier, quintic and samples: derivatives, CasADi = NumPy, certified sup
norms and limit extents against dense sampling and closed forms, time scaling, the CSV reader, and
the bounds' adapter. Seeded."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from flint import arb
from hypothesis import given, settings
from hypothesis import strategies as st

from sfc_verify.errors import InputError
from sfc_verify.trajectory import paper_trajectory
from sfc_verify.trajectory.fourier import FourierTrajectory
from sfc_verify.trajectory.quintic import QuinticTrajectory
from sfc_verify.trajectory.samples import SampledTrajectory, read_samples


def fourier(seed: int = 0, n: int = 3, N: int = 4, w: float = 0.9) -> FourierTrajectory:
    rng = np.random.default_rng(seed)
    return FourierTrajectory(
        rng.normal(0, 0.5, n), rng.normal(0, 0.3, (n, N)), rng.normal(0, 0.3, (n, N)), w
    )


def quintic() -> QuinticTrajectory:
    return QuinticTrajectory(
        np.array([0.5, 1.5, 2.5, 4.0]),
        np.array([[0.0, 0.2, -0.1], [1.0, -0.8, 0.4], [0.3, 0.3, 0.3], [-0.5, 1.2, 0.0]]),
    )


def samples(seed: int = 0) -> SampledTrajectory:
    t = np.linspace(0.0, 3.0, 61)
    q = np.c_[np.sin(2 * t), 0.5 * np.cos(t) - 0.5, 0.2 * t**2 / (1 + t)]
    return SampledTrajectory(t, q)


KINDS = {"fourier": fourier, "quintic": quintic, "samples": samples}


@pytest.fixture(params=sorted(KINDS))
def traj(request):
    return KINDS[request.param]()


def window(tr) -> np.ndarray:
    return np.linspace(0.0, tr.sample_window_s(), 200001)


def test_derivatives_are_those_of_q(traj):
    h = 1e-6
    for t in (0.3, 1.1, 2.0, 3.7):
        q0, dq0, ddq0 = traj(t)
        qp, dqp, _ = traj(t + h)
        qm, dqm, _ = traj(t - h)
        np.testing.assert_allclose((qp - qm) / (2 * h), dq0, rtol=0, atol=2e-7)
        np.testing.assert_allclose((dqp - dqm) / (2 * h), ddq0, rtol=0, atol=2e-6)


def test_casadi_evaluation_equals_numpy(traj):
    t = ca.SX.sym("t")
    q, dq, ddq = traj.evaluate(t, ca)
    f = ca.Function("f", [t], [ca.vertcat(*q), ca.vertcat(*dq), ca.vertcat(*ddq)])
    for tt in (0.0, 0.2, 1.7, 3.05, 9.0):
        for got, want in zip(f(tt), traj(tt), strict=True):
            np.testing.assert_allclose(np.array(got).ravel(), want, rtol=0, atol=1e-12)


def test_balls_contain_the_values(traj):
    for tt in (0.25, 1.3, 2.9, 7.0):
        qa, dqa = traj.enclose(arb(tt))
        q, dq, _ = traj(tt)
        for ball, x in zip(qa + dqa, np.r_[q, dq], strict=True):
            assert ball.contains(arb(float(x))) or abs(float(ball.mid()) - x) < 1e-14


@pytest.mark.parametrize("order", [1, 2])
def test_certified_sup_norm_encloses_the_sampled_supremum(traj, order):
    nb = traj.sup_norm(order, rel_tol=1e-4)
    ts = window(traj)
    sampled = np.linalg.norm(traj(ts)[order], axis=0).max()
    assert nb.converged
    assert nb.lower <= nb.upper
    assert sampled <= nb.upper
    assert (nb.upper - nb.lower) <= 1e-4 * nb.upper
    # the lower end is attained at the witness
    at = np.linalg.norm(traj(nb.witness_t)[order])
    assert at >= nb.lower * (1 - 1e-12)
    # and sampling comes close to it
    assert sampled >= nb.lower * (1 - 1e-3)


def test_extents_enclose_the_sampled_extremes(traj):
    ts = window(traj)
    q, dq, _ = traj(ts)
    for i, e in enumerate(traj.extents(rel_tol=1e-4)):
        assert e.q_min.lower <= q[i].min() and e.q_max.upper >= q[i].max()
        assert e.q_min.upper >= e.q_min.lower and e.q_max.upper >= e.q_max.lower
        assert np.abs(dq[i]).max() <= e.speed.upper
        assert e.speed.lower <= e.speed.upper
        assert q[i].min() <= e.q_min.upper + 1e-3 and q[i].max() >= e.q_max.lower - 1e-3


@pytest.mark.parametrize("kappa", [2.0, 3.5])
def test_slow_down_scales_the_norms_exactly(traj, kappa):
    base, slow = traj.sup_norm(1), traj.scaled(kappa).sup_norm(1)
    assert slow.upper == pytest.approx(base.upper / kappa, rel=1e-12)
    base2, slow2 = traj.sup_norm(2), traj.scaled(kappa).sup_norm(2)
    assert slow2.upper == pytest.approx(base2.upper / kappa**2, rel=1e-12)
    q1, _, _ = traj(1.3)
    q2, _, _ = traj.scaled(kappa)(1.3 * kappa)
    np.testing.assert_allclose(q1, q2, rtol=0, atol=1e-12)


def test_quintic_peaks_match_the_closed_form():
    d = np.array([0.6, -0.8])  # |d| = 1
    tr = QuinticTrajectory(np.array([0.0, 2.0]), np.array([[0.1, 0.2], [0.7, -0.6]]))
    v, a = tr.sup_norm(1), tr.sup_norm(2)
    assert v.lower == pytest.approx(15 / 8 * np.linalg.norm(d) / 2.0, rel=1e-14)
    assert v.upper == pytest.approx(v.lower, rel=1e-13)
    assert a.lower == pytest.approx(10 / math.sqrt(3) * np.linalg.norm(d) / 4.0, rel=1e-13)
    assert v.witness_t == pytest.approx(1.0, abs=1e-9)


def test_quintic_rests_at_every_waypoint_and_outside():
    tr = quintic()
    for t in (0.0, 0.5, 1.5, 2.5, 4.0, 10.0):
        _, dq, ddq = tr(t)
        assert np.abs(dq).max() < 1e-12 and np.abs(ddq).max() < 1e-9
    np.testing.assert_allclose(tr(0.0)[0], tr.waypoints[0])
    np.testing.assert_allclose(tr(10.0)[0], tr.waypoints[-1], rtol=0, atol=1e-14)


def test_quintic_extents_are_the_waypoints():
    tr = quintic()
    for i, e in enumerate(tr.extents()):
        assert e.q_min.lower == pytest.approx(tr.waypoints[:, i].min(), abs=1e-12)
        assert e.q_max.upper == pytest.approx(tr.waypoints[:, i].max(), abs=1e-12)


def test_fourier_is_periodic_and_its_norm_is_one_periods():
    tr = fourier(3)
    T = tr.period_s
    for t in (0.1, 1.7):
        np.testing.assert_allclose(tr(t)[0], tr(t + 3 * T)[0], rtol=0, atol=1e-12)
    long = np.linspace(0, 20 * T, 400001)
    assert np.linalg.norm(tr(long)[1], axis=0).max() <= tr.sup_norm(1).upper


def test_samples_interpolate_the_samples_and_start_and_end_at_rest():
    tr = samples()
    np.testing.assert_allclose(tr(tr.times)[0], tr.q.T, rtol=0, atol=1e-12)
    for t in (0.0, 3.0, 5.0):
        assert np.abs(tr(t)[1]).max() < 1e-12
    np.testing.assert_allclose(tr(5.0)[0], tr.q[-1])


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 10**6),
    n=st.integers(1, 4),
    N=st.integers(1, 5),
    w=st.floats(0.2, 5.0),
)
def test_fourier_norm_never_below_a_sample(seed, n, N, w):
    tr = fourier(seed, n, N, w)
    ts = np.random.default_rng(seed).uniform(0, tr.period_s, 2000)
    for order in (1, 2):
        assert np.linalg.norm(tr(ts)[order], axis=0).max() <= tr.sup_norm(order).upper


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10**6), k=st.integers(2, 30))
def test_spline_norm_never_below_a_sample(seed, k):
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(0.01, 1.0, k))
    tr = SampledTrajectory(t - t[0], rng.normal(0, 1, (k, 2)))
    ts = np.linspace(0, t[-1] - t[0], 20001)
    for order in (1, 2):
        nb = tr.sup_norm(order)
        assert np.linalg.norm(tr(ts)[order], axis=0).max() <= nb.upper
        assert nb.upper - nb.lower <= 1e-12 * nb.upper + 1e-300


# -- the CSV reader --------------------------------------------------------------------------------


def test_csv_with_header_comments_and_degrees(tmp_path):
    p = tmp_path / "path.csv"
    p.write_text("# from the planner\nt,shoulder,elbow\n0,0,90\n0.5,10,80\n1.0,20,60\n")
    t, q = read_samples(p, math.pi / 180)
    np.testing.assert_allclose(t, [0, 0.5, 1.0])
    np.testing.assert_allclose(q[:, 1], np.radians([90, 80, 60]))


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("0,0\n0,1\n", "sample 2: time 0 s does not increase"),
        ("0,0\n1,nan\n", "line 2: a value is not finite"),
        ("0,0,1\n1,2\n", "line 2: 2 columns, expected 3"),
        ("0,0\n", "needs at least two samples"),
        ("-1,0\n1,1\n", "time -1 s is negative"),
        ("t,q\n0,0\nx,1\n", "line 3: not a row of numbers"),
    ],
)
def test_bad_csv_is_an_input_error_naming_the_line(tmp_path, text, fragment):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(InputError, match=fragment) as info:
        read_samples(p)
    assert str(p) in str(info.value)


# -- the bounds' adapter ---------------------------------------------------------------------------


def test_adapter_gives_the_paper_kind_its_own_norms_and_the_others_theirs():
    from sfc_verify.bounds.methods import trajectory_adapter as ad
    from sfc_verify.bounds.methods.trajectory_norms import trajectory_sup_norm

    p = paper_trajectory(2)
    assert ad.sup_norm(p, 1) == trajectory_sup_norm(p, 1)
    q = quintic()
    assert ad.sup_norm(q, 2).upper == q.sup_norm(2).upper
    assert ad.sample_window_s(q) > q.duration_s()
    qa, _ = ad.enclose_q_dq(q, arb(1.0))
    assert abs(float(qa[0].mid()) - q(1.0)[0][0]) < 1e-14


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_robot_constants_certify_every_kind(cicese, kind):
    from sfc_verify.bounds.robot_constants import robot_constants

    tr = KINDS[kind]()
    tr = QuinticTrajectory(tr.times, tr.waypoints[:, :2]) if kind == "quintic" else tr
    if kind == "fourier":
        tr = fourier(1, n=2)
    if kind == "samples":
        tr = SampledTrajectory(tr.times, tr.q[:, :2])
    rc = robot_constants(cicese, tr, budget_s=2.0)
    for name in ("qd_dot_max", "qd_ddot_max", "k_h1", "k_h2"):
        assert rc.get(name).certified, name
    assert rc.get("qd_dot_max").upper == pytest.approx(tr.sup_norm(1).upper)


def test_limit_checks_say_inside_outside_and_not_given():
    from sfc_verify.trajectory.limits import check_limits

    tr = QuinticTrajectory(np.array([0.0, 1.0]), np.array([[0.0, 0.0], [1.0, -2.0]]))
    ex = tr.extents()
    checks = check_limits(ex, ["a", "b"], [-0.5, None], [1.5, None], [1.0, math.inf])
    by = {(c.joint, c.quantity): c for c in checks}
    assert by["a", "position"].status == "inside"
    assert by["b", "position"].status == "not given"
    assert by["a", "velocity"].status == "outside"  # 15/8 rad/s > 1 rad/s
    assert by["a", "velocity"].excess == pytest.approx(0.875, rel=1e-12)
    assert by["b", "velocity"].status == "not given"
    tight = check_limits(ex, ["a", "b"], [0.2, -3], [0.9, 0], [2.0, 4.0])
    by = {(c.joint, c.quantity): c for c in tight}
    assert by["a", "position"].status == "outside"
    assert by["a", "position"].excess == pytest.approx(0.2, abs=1e-12)
    assert by["b", "velocity"].status == "inside"
