"""Desired trajectories q_d(t) with analytic derivatives.

The paper's family (section 6.5), per joint i, t in s:
    q_di(t) = a_i + b_i (1 - e^{-d_i t^3}) + c_i (1 - e^{-d_i t^3}) sin(w_i t)
with a, b, c in rad, d in 1/s^3, w in rad/s. A time scale kappa >= 1 (``slow_down``) evaluates
q_d(t / kappa), so velocities scale by 1/kappa and accelerations by 1/kappa^2.

One definition serves NumPy (vectorised over t) and CasADi (symbolic t): the backend's ``exp``,
``sin`` and ``cos`` are passed in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from types import SimpleNamespace
from typing import Any

import numpy as np

_NUMPY = SimpleNamespace(exp=np.exp, sin=np.sin, cos=np.cos)


@dataclass(frozen=True)
class PaperTrajectory:
    """The paper's trajectory family; arrays of length n (SI units, rad)."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    w: np.ndarray
    slow_down: float = 1.0

    kind = "paper"

    @property
    def n(self) -> int:
        return len(self.a)

    def scaled(self, kappa: float) -> PaperTrajectory:
        """The same path traversed kappa times slower: q_d(t / kappa) (kappa > 0)."""
        if not kappa > 0:
            raise ValueError("kappa must be positive")
        return replace(self, slow_down=self.slow_down * kappa)

    def evaluate(self, t: Any, backend: Any = _NUMPY) -> tuple[list, list, list]:
        """(q_d, dq_d, ddq_d) per joint at time(s) t; rad, rad/s, rad/s^2."""
        k = self.slow_down
        q, dq, ddq = [], [], []
        for i in range(self.n):
            a, b, c, d, w = (float(v[i]) for v in (self.a, self.b, self.c, self.d, self.w))
            s = t / k
            e = backend.exp(-d * s**3)
            u = 1 - e  # rises 0 -> 1
            du = 3 * d * s**2 * e  # du/ds
            ddu = (6 * d * s - 9 * d**2 * s**4) * e
            sn, cs = backend.sin(w * s), backend.cos(w * s)
            qi = a + b * u + c * u * sn
            dqi = b * du + c * (du * sn + u * w * cs)
            ddqi = b * ddu + c * (ddu * sn + 2 * du * w * cs - u * w**2 * sn)
            q.append(qi)
            dq.append(dqi / k)
            ddq.append(ddqi / k**2)
        return q, dq, ddq

    def __call__(self, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """NumPy evaluation: arrays of shape (n,) for scalar t, (n, len(t)) for an array."""
        q, dq, ddq = self.evaluate(np.asarray(t, dtype=float))
        return np.array(q), np.array(dq), np.array(ddq)


def paper_trajectory(n: int = 2) -> PaperTrajectory:
    """The paper's trajectory (section 6.5, rad, 1/s^3, rad/s); for n != 2 its parameters cycled
    over the n joints (joint i uses paper joint ((i - 1) mod 2) + 1)."""
    a, b, c = (
        [math.pi / 2, math.pi / 2],
        [math.pi / 4, math.pi / 3],
        [math.pi / 18, 25 * math.pi / 36],
    )
    d, w = [2.0, 1.8], [15.0, 3.5]
    pick = [i % 2 for i in range(n)]
    a_, b_, c_, d_, w_ = (np.array([v[k] for k in pick]) for v in (a, b, c, d, w))
    return PaperTrajectory(a_, b_, c_, d_, w_)
