"""Fixtures of the bounds tests."""

from __future__ import annotations

import pytest

from sfc_verify.bounds.poly.lift import RobotPolys
from sfc_verify.bounds.poly.trigpoly import pruning


@pytest.fixture(scope="session")
def ur5_3_polys(arms):
    """The bundled first three UR5 joints and their polynomial lift (pruned at 1e-14)."""
    robot = arms["ur5_3dof"]
    with pruning(1e-14):
        polys = RobotPolys.from_tree(robot.tree)
    return robot, polys


@pytest.fixture(scope="session")
def ur5(arms):
    """The bundled 6-DOF UR5 and its polynomial lift (pruned at 1e-14)."""
    robot = arms["ur5_6dof"]
    with pruning(1e-14):
        polys = RobotPolys.from_tree(robot.tree)
    return robot, polys
