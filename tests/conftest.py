"""Shared fixtures: the bundled arms, loaded once per test session. The simulation's kernel and
weight cache goes to a fresh folder of the session (never the user's cache)."""

from __future__ import annotations

import os
import tempfile

import pytest

from sfc_verify.resources import bundled_urdfs
from sfc_verify.robot.model import RobotModel

ARM_NAMES = [p.stem for p in bundled_urdfs()]


def pytest_configure(config) -> None:
    if "SFC_VERIFY_CACHE_DIR" not in os.environ:
        os.environ["SFC_VERIFY_CACHE_DIR"] = tempfile.mkdtemp(prefix="sfc-verify-test-cache-")


@pytest.fixture(scope="session")
def arms() -> dict[str, RobotModel]:
    return {p.stem: RobotModel.from_urdf(p) for p in bundled_urdfs()}


@pytest.fixture(scope="session")
def cicese(arms) -> RobotModel:
    return arms["cicese_2dof"]
