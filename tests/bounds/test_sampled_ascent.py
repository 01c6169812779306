"""The attained lower ends of the tight tensor norms: random q plus a local ascent in q."""

from __future__ import annotations

import pytest

import sfc_verify.bounds.methods.sampled as sampled
from sfc_verify.resources import resolve_urdf
from sfc_verify.robot.model import RobotModel


@pytest.fixture(scope="module")
def ur5():
    return RobotModel.from_urdf(resolve_urdf("ur5_6dof"))


def test_the_ascent_reaches_the_known_k_C1_of_the_6_joint_arm(ur5, monkeypatch):
    """1 500 random q reach 2.3227 on ur5_6dof; the ascent from the best 4 reaches the sup measured
    independently (2.352, 10^5 random directions after alternating ascent; issue 21) within
    0.1 %, and is an attained value: never above the certified upper end (2.5865)."""
    plain_starts = 0
    monkeypatch.setattr(sampled, "ASCENT_STARTS", plain_starts)
    plain = sampled.numeric_tensor_sample(ur5, "k_C1", 1500)
    monkeypatch.undo()
    refined = sampled.numeric_tensor_sample(ur5, "k_C1", 1500)
    assert refined >= plain
    assert refined >= 2.352 * (1 - 1e-3)
    assert refined <= 2.5866
