"""Shared fixtures: the bundled arms, loaded once per test session."""

from __future__ import annotations

import pytest

from sfc_verify.resources import bundled_urdfs
from sfc_verify.robot.model import RobotModel

ARM_NAMES = [p.stem for p in bundled_urdfs()]


@pytest.fixture(scope="session")
def arms() -> dict[str, RobotModel]:
    return {p.stem: RobotModel.from_urdf(p) for p in bundled_urdfs()}


@pytest.fixture(scope="session")
def cicese(arms) -> RobotModel:
    return arms["cicese_2dof"]
