"""Every fixed-base arm of example-robot-data loads, reduced to the arm (grippers locked, Baxter's
left arm by its tip), and its M(q), C(q, dq), g(q) equal Pinocchio's reduced model
(``pinocchio.buildReducedModel`` on the original file) to 1e-10 relative, through both the
Pinocchio model sfc-verify builds and the CasADi dynamics rebuilt from it. Seeded."""

from __future__ import annotations

import pytest
from robot_corpus import ARMS, BY_ID, FIXED_BASE, compare_with_pinocchio

from sfc_verify.robot.model import RobotModel

TOL = 1e-10


@pytest.fixture(scope="module", params=ARMS, ids=[a.id for a in ARMS])
def loaded(request):
    arm = request.param
    return arm, RobotModel.from_urdf(arm.path, arm.lock, arm.tip)


def test_the_corpus_holds_every_fixed_base_arm():
    assert len(FIXED_BASE) == 22
    assert all(a.path.is_file() for a in ARMS)


def test_loads_with_the_expected_joints(loaded):
    arm, robot = loaded
    assert robot.n == arm.dof
    locked = {lj.name for lj in robot.arm.locked}
    assert set(arm.lock) <= locked
    assert not locked & {j.name for j in robot.joints}


def test_dynamics_equal_pinocchios_reduced_model(loaded):
    arm, robot = loaded
    err = compare_with_pinocchio(robot, arm)
    worst = {k: v for k, v in err.items() if k != "reduced" and v > TOL}
    assert not worst, f"{arm.id}: relative differences above {TOL:g}: {worst}"
    if arm.id != "so100":  # Pinocchio cannot reduce it: see robot_corpus._reference_models
        assert err["reduced"] == 1.0


def test_the_comparison_sees_a_wrong_lock():
    """Negative control: the gripper held at -0.9 rad instead of the reference's 0 changes M, C, g
    by far more than the tolerance."""
    arm = BY_ID["talos_left_arm"]
    robot = RobotModel.from_urdf(arm.path, {"gripper_left_joint": -0.9})
    err = compare_with_pinocchio(robot, arm, samples=5)
    assert min(err["M"], err["C"], err["g"]) > 1e-4
