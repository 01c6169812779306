"""Rest-to-rest quintic segments through waypoints (``kind = "quintic"``).

Waypoints q_0, ..., q_K (rad, one angle per joint) at times t_0 < t_1 < ... < t_K (s, t_0 >= 0). On
[t_k, t_{k+1}], with h = t_{k+1} - t_k and u = (t - t_k) / h,
    q_d(t) = q_k + (q_{k+1} - q_k) (10 u^3 - 15 u^4 + 6 u^5),
the minimum-jerk profile: velocity and acceleration are 0 at every waypoint, so the segments join
with continuous q_d, dq_d, ddq_d, and the arm rests at q_0 before t_0 and at q_K after t_K. Per
segment the peak speed is 15/8 |q_{k+1} - q_k| / h (at u = 1/2) and the peak acceleration
10/sqrt(3) |q_{k+1} - q_k| / h^2; the certified norms are computed exactly
(:mod:`sfc_verify.trajectory.piecewise`).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from sfc_verify.trajectory.base import check_kappa
from sfc_verify.trajectory.piecewise import PiecewisePolynomial
from sfc_verify.trajectory.pp_kind import PiecewiseKind, check_times


def quintic_pieces(times: np.ndarray, waypoints: np.ndarray) -> PiecewisePolynomial:
    """The piecewise polynomial of rest-to-rest quintics through (times[k], waypoints[k])."""
    h = np.diff(times)[:, None]  # (K, 1)
    q0, dq = waypoints[:-1], np.diff(waypoints, axis=0)  # (K, n)
    K, n = dq.shape
    c = np.zeros((K, n, 6))
    c[:, :, 0] = q0
    c[:, :, 3] = 10.0 * dq / h**3
    c[:, :, 4] = -15.0 * dq / h**4
    c[:, :, 5] = 6.0 * dq / h**5
    return PiecewisePolynomial(np.asarray(times, dtype=float), c)


@dataclass(frozen=True)
class QuinticTrajectory(PiecewiseKind):
    """``times`` (K + 1,) s, ``waypoints`` (K + 1, n) rad."""

    times: np.ndarray
    waypoints: np.ndarray
    slow_down: float = 1.0
    piecewise: PiecewisePolynomial = field(init=False, repr=False, compare=False)

    kind = "quintic"

    def __post_init__(self) -> None:
        times = np.asarray(self.times, dtype=float)
        wp = np.asarray(self.waypoints, dtype=float)
        check_times(times)
        if wp.ndim != 2 or wp.shape[0] != len(times) or wp.shape[1] < 1:
            raise ValueError("waypoints must be one row of joint angles per time")
        if not np.all(np.isfinite(wp)):
            raise ValueError("waypoints must be finite")
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "waypoints", wp)
        object.__setattr__(self, "piecewise", quintic_pieces(times, wp))

    def scaled(self, kappa: float) -> QuinticTrajectory:
        """The same path traversed kappa times slower: q_d(t / kappa)."""
        return replace(self, slow_down=self.slow_down * check_kappa(kappa))

    def to_dict(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            "times_s": self.times.tolist(),
            "waypoints_rad": self.waypoints.tolist(),
            "slow_down": self.slow_down,
        }
