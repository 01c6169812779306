"""The compact RNEA dynamics with per-body scales (sfc_verify.robot.scaled_dynamics) against
Pinocchio (scale 1) and against the sum of per-body models (the explicit path's plant) with scales.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from sfc_verify.robot.model import RobotModel
from sfc_verify.robot.scaled_dynamics import build_scaled_dynamics
from sfc_verify.simulation.loop import _blocks, exact_sign, plant_terms
from sfc_verify.simulation.setup import Setup, load_setup


@pytest.mark.parametrize("arm", ["ur5_6dof", "cicese_2dof"])
def test_unscaled_matches_pinocchio(arms, arm):
    robot: RobotModel = arms[arm]
    sd = build_scaled_dynamics(robot.tree)
    rng = np.random.default_rng(7)
    ones = np.ones(robot.n)
    for _ in range(5):
        q, dq, ddq = (rng.uniform(-2, 2, robot.n) for _ in range(3))
        tau = np.array(sd.inverse_dynamics(q, dq, ddq, ones)).ravel()
        assert tau == pytest.approx(robot.inverse_dynamics(q, dq, ddq), rel=1e-10, abs=1e-9)
        M = np.array(sd.mass_matrix(q, ones))
        assert M == pytest.approx(robot.M(q), rel=1e-10, abs=1e-10)


def test_scaled_plant_matches_sum_over_bodies(arms):
    """mass_scale s_b: the compact plant (M_p, C_p dq + g_p + friction) equals the explicit path's
    sum of per-body models (Christoffel symbols) to round-off, on the 6-DOF UR5."""
    robot = arms["ur5_6dof"]
    n = robot.n
    paper = load_setup(None)
    s6 = Setup(paper.scenario, robot, paper.sfc, paper.experiment)  # only robot is read here
    rng = np.random.default_rng(11)
    q, dq, p = ca.SX.sym("q", n), ca.SX.sym("dq", n), ca.SX.sym("p", 7 * n)
    f_exp = ca.Function("e", [q, dq, p], list(plant_terms(s6, q, dq, p, exact_sign)[:2]))
    f_cmp = ca.Function("c", [q, dq, p], list(plant_terms(s6, q, dq, p, exact_sign, True)[:2]))
    for _ in range(4):
        pv = np.concatenate(
            [rng.uniform(0, 2, n), rng.uniform(0, 2, n), rng.uniform(0, 5, n)]
            + [rng.uniform(0.5, 1.5, n), np.zeros(n), np.zeros(n), np.full(n, 100.0)]
        )
        assert _blocks(pv, n)["mass_scale"].shape == (n,)
        qv, dqv = rng.uniform(-2, 2, n), rng.uniform(-2, 2, n)
        Me, he = (np.array(v) for v in f_exp(qv, dqv, pv))
        Mc, hc = (np.array(v) for v in f_cmp(qv, dqv, pv))
        assert Mc == pytest.approx(Me, rel=1e-10, abs=1e-10)
        assert hc == pytest.approx(he, rel=1e-10, abs=1e-9)
