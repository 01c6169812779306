"""Certified sup norms of the paper trajectory over all t >= 0: commensurate and incommensurate
tails, time scaling."""

from __future__ import annotations

import math

import numpy as np

from sfc_verify.bounds.methods.trajectory_norms import common_period, trajectory_sup_norm
from sfc_verify.trajectory import PaperTrajectory


def _traj(w, kappa=1.0):
    return PaperTrajectory(
        a=np.array([0.3, -0.2]),
        b=np.array([0.5, 0.4]),
        c=np.array([0.2, 0.6]),
        d=np.array([2.0, 1.0]),
        w=np.array(w, dtype=float),
        slow_down=kappa,
    )


def test_common_period():
    assert abs(common_period([15.0, 3.5]) - 4 * math.pi) < 1e-12
    assert common_period([1.0, math.sqrt(2.0)]) is None  # the float ratio's denominator is huge
    assert common_period([0.0, 0.0]) is None


def test_incommensurate_tail_uses_the_torus_bound():
    tr = _traj([1.0, math.sqrt(2.0)])
    for order in (1, 2):
        nb = trajectory_sup_norm(tr, order)
        t = np.linspace(0, 400, 400_001)
        s = np.linalg.norm(tr(t)[order], axis=0).max()
        assert nb.upper >= s and s * (1 - 1e-3) <= nb.lower <= nb.upper
        assert "torus" in nb.note
        amp = math.sqrt(sum((c * w**order) ** 2 for c, w in zip(tr.c, tr.w, strict=True)))
        assert nb.upper >= amp  # the limit set reaches the torus bound


def test_commensurate_tail_and_time_scaling():
    tr = _traj([2.0, 3.0])
    v1 = trajectory_sup_norm(tr, 1)
    v2 = trajectory_sup_norm(tr.scaled(2.0), 1)
    a1 = trajectory_sup_norm(tr, 2)
    a2 = trajectory_sup_norm(tr.scaled(2.0), 2)
    assert "common period" in v1.note
    assert v1.upper - v1.lower <= 1e-3 * v1.upper
    assert abs(v2.upper - v1.upper / 2) <= 1e-3 * v1.upper
    assert abs(a2.upper - a1.upper / 4) <= 1e-3 * a1.upper
    t = np.linspace(0, 100, 1_000_001)
    assert v1.upper >= np.linalg.norm(tr(t)[1], axis=0).max()
    assert a1.upper >= np.linalg.norm(tr(t)[2], axis=0).max()
