"""PD+FF gains of ``sfc-verify init`` (stability/pdff_design.py): they meet the PD+FF conditions on
the inflated sampled estimates they were designed on, K_p is above the gravity stiffness, and the
starter keeps the initial PD+FF torque inside the effort limits."""

from __future__ import annotations

import numpy as np
import pytest
from robot_corpus import BY_ID

from sfc_verify.robot.model import RobotModel
from sfc_verify.scenario.starter import (
    STICK_ERROR_RAD,
    TORQUE_SHARE,
    GainChoice,
    design,
    feedforward_peak,
)
from sfc_verify.stability import pdff
from sfc_verify.stability.conditions import Quantity
from sfc_verify.stability.pdff_design import MARGIN, design_gains, estimate_constants


def _inputs(est, kp, kv, fv) -> dict[str, Quantity]:
    D = kv + fv
    vals = dict(
        lambda_min_M=est.lambda_min_M,
        lambda_max_M=est.lambda_max_M,
        k_C1=est.k_C1,
        k_h1=est.k_h1,
        k_h2=est.k_h2,
        qd_dot_max=est.qd_dot_max,
        lambda_min_Kp=kp.min(),
        lambda_min_D=D.min(),
        lambda_max_D=D.max(),
        n=est.n,
    )
    return {k: Quantity(k, float(v), pdff.INPUTS[k], "sampled", False) for k, v in vals.items()}


def _gains(robot):
    return lambda r, traj, inertia: (lambda g: GainChoice(g.kp, g.kv, g.rule, g.used.k_h2, MARGIN))(
        design_gains(r, traj, inertia)
    )


@pytest.mark.parametrize("arm", ["cicese", "so100"])
def test_designed_gains_meet_the_conditions_on_their_estimates(arm, cicese):
    if arm == "cicese":
        robot = cicese
    else:
        a = BY_ID["so100"]
        robot = RobotModel.from_urdf(a.path, a.lock, a.tip)
    st = design(robot, pd_gains=_gains(robot))
    g = design_gains(robot, st.trajectory, st.scales.inertia)
    # init raises K_p,i where the Coulomb friction would hold joint i beyond STICK_ERROR_RAD
    # (the paper arm's joint 1: 7.17 N m); lambda_min{K_p}, all the conditions read, is kept
    fc = np.array([j.friction for j in robot.joints])
    assert np.allclose(st.kp, np.maximum(g.kp, fc / STICK_ERROR_RAD)) and np.allclose(st.kv, g.kv)
    assert np.isclose(st.kp.min(), g.kp.min())
    for est in (g.estimates, g.estimates.inflated()):
        gs = pdff.feasible_gamma(_inputs(est, g.kp, g.kv, robot.viscous))
        assert gs.intervals, gs.explanation
    # gravity cannot win: K_p above the largest gravity stiffness sampled
    est = estimate_constants(robot, st.trajectory)
    assert g.kp.min() > est.k_g
    # the start is inside the effort limits (the analysis ignores saturation)
    ff = feedforward_peak(robot, st.trajectory)
    qd0 = st.trajectory(0.0)[0]
    torque = st.kp * np.abs(st.q0 - qd0) + ff + fc
    lim = robot.effort_limit
    assert np.all(torque[np.isfinite(lim)] <= TORQUE_SHARE * lim[np.isfinite(lim)] * (1 + 1e-9))
    assert np.all(np.abs(st.q0 - qd0) > 0)


def test_the_old_bandwidth_rule_lets_gravity_win_on_so100():
    """What issue 20 found: K_p = M_i (10 rad/s)^2 is below the gravity stiffness of SO-100's
    shoulder lift, so (P78a) fails; the designed gains fix that."""
    a = BY_ID["so100"]
    robot = RobotModel.from_urdf(a.path, a.lock, a.tip)
    st = design(robot)  # the fallback rule
    est = estimate_constants(robot, st.trajectory)
    assert st.kp.min() < est.k_h2
    st2 = design(robot, pd_gains=_gains(robot))
    assert st2.kp.min() > est.k_h2


def test_a_fast_overdamped_mode_keeps_the_designed_gains_under_ros2():
    """Kinova: the conditions' gains on its near-massless last joint make an overdamped loop of
    ~1e6 1/s (explicit RK4 would need a 5e-7 s step: 2e7 steps, beyond memory). That mode is
    real: the L-stable ROS2 step takes it, so init keeps the gains, picks ROS2 at a step of at
    least MIN_STEP_S and reports no scaling."""
    from sfc_verify.scenario.starter import MIN_STEP_S, configurations_along, fastest_rate

    a = BY_ID["kinova"]
    robot = RobotModel.from_urdf(a.path, a.lock, a.tip)
    st = design(robot, pd_gains=_gains(robot))
    along = configurations_along(st.trajectory, st.q0)
    g = design_gains(robot, st.trajectory, st.scales.inertia)
    assert fastest_rate(robot, g.kp, g.kv, along) > 0.5 / MIN_STEP_S  # beyond explicit RK4
    np.testing.assert_array_equal(st.kp, g.kp)
    assert st.integrator == "ros2" and st.step_s >= MIN_STEP_S
    assert not any("scaled by" in f for f in st.findings)


def test_gains_with_a_fast_oscillatory_mode_are_scaled_down_and_said():
    """Kinova with a stiff, barely damped PD (K_p = 1e6 N m/rad, K_v = 1e-3 N m s/rad on every
    joint): its light joints ring at ~1e5 rad/s, which no step of at least MIN_STEP_S resolves;
    init halves the gains until its step rule gives at least MIN_STEP_S and says so."""
    from sfc_verify.scenario.starter import MIN_STEP_S, configurations_along, integration_rule

    a = BY_ID["kinova"]
    robot = RobotModel.from_urdf(a.path, a.lock, a.tip)
    n = robot.n

    def stiff(r, traj, inertia):
        return GainChoice(np.full(n, 1e6), np.full(n, 1e-3), "stiff")

    st = design(robot, pd_gains=stiff)
    along = configurations_along(st.trajectory, st.q0)
    assert integration_rule(robot, np.full(n, 1e6), np.full(n, 1e-3), along)[1] < MIN_STEP_S
    assert st.kp.max() < 1e6
    assert integration_rule(robot, st.kp, st.kv, along)[1] >= MIN_STEP_S
    assert st.step_s >= MIN_STEP_S
    assert any("scaled by" in f and "j2s6s200_joint_6" in f for f in st.findings)
