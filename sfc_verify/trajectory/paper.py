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
from flint import arb

from sfc_verify.trajectory.base import Enclosure, JointExtent
from sfc_verify.trajectory.certify import Maximum, box, down, maximize, up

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
            ddu = (6 * d * s - 9 * d * d * s**4) * e
            sn, cs = backend.sin(w * s), backend.cos(w * s)
            qi = a + b * u + c * u * sn
            dqi = b * du + c * (du * sn + u * w * cs)
            ddqi = b * ddu + c * (
                ddu * sn + 2 * du * w * cs - u * w * w * sn
            )  # no OverflowError: inf
            q.append(qi)
            dq.append(dqi / k)
            ddq.append(ddqi / k**2)
        return q, dq, ddq

    def __call__(self, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """NumPy evaluation: arrays of shape (n,) for scalar t, (n, len(t)) for an array."""
        q, dq, ddq = self.evaluate(np.asarray(t, dtype=float))
        return np.array(q), np.array(dq), np.array(ddq)

    def transient_s(self) -> float:
        """End of the transient in s = t / kappa: e^{-d_i s^3} <= 1e-12 for every joint."""
        return max(max((math.log(1e12) / float(d)) ** (1 / 3), 1.0) for d in self.d)

    def sample_window_s(self) -> float:
        """Three transients and two periods of the slowest sinusoid (s)."""
        slowest = min((float(w) for w in self.w if w > 0), default=1.0)
        return float(self.slow_down) * (3.0 * self.transient_s() + 4.0 * math.pi / slowest)

    def extents(self, rel_tol: float = 1e-3, budget_s: float = 10.0) -> list[JointExtent]:
        """Certified min/max of q_i (rad) and max |dq_i| (rad/s) over t >= 0.

        Position: q_i - a_i = u (b_i + c_i sin(w_i s)) with u = 1 - e^{-d_i s^3} in [0, 1), so q_i
        lies in a_i + [min(0, b_i - |c_i|), max(0, b_i + |c_i|)] (c_i drops out when w_i = 0),
        approached as t -> inf; the attained ends are the best grid values, in ball arithmetic.
        Speed: branch and bound of |dq_i/ds| over the transient [0, S], and beyond S the bound
        |c_i| w_i + the decaying remainder at S (as in sfc_verify.bounds.methods.trajectory_norms),
        / kappa.
        """
        k = arb(float(self.slow_down))
        S = self.transient_s()
        grid = np.linspace(0.0, self.sample_window_s(), 20001)
        q_grid, dq_grid, _ = self(grid)
        out = []
        for i in range(self.n):
            a, b, c, d, w = (float(v[i]) for v in (self.a, self.b, self.c, self.d, self.w))
            par = _Joint(a, b, c, d, w)
            cc = abs(c) if w != 0 else 0.0
            hi_q = up(arb(a) + arb(max(0.0, b + cc)))
            lo_q = down(arb(a) + arb(min(0.0, b - cc)))
            j_hi, j_lo = int(np.argmax(q_grid[i])), int(np.argmin(q_grid[i]))
            speed = [par.speed_max(sign, S, rel_tol) for sign in (1.0, -1.0)]
            best = max(speed, key=lambda m: m.lower)
            sp_lo, sp_wit = best.lower, best.witness * float(self.slow_down)
            j_v = int(np.argmax(np.abs(dq_grid[i])))  # the grid also sees the tail
            v_grid = down(abs(par.dq(arb(float(grid[j_v])) / k)))
            if v_grid > sp_lo:
                sp_lo, sp_wit = v_grid, float(grid[j_v])
            sp_hi = max(speed[0].upper, speed[1].upper, par.tail_speed(S))
            t_lo, t_hi = float(grid[j_lo]), float(grid[j_hi])
            out.append(
                JointExtent(
                    q_min=Enclosure(lo_q, max(lo_q, up(par.q(arb(t_lo) / k))), t_lo),
                    q_max=Enclosure(min(hi_q, down(par.q(arb(t_hi) / k))), hi_q, t_hi),
                    speed=Enclosure(max(0.0, down(arb(sp_lo) / k)), up(arb(sp_hi) / k), sp_wit),
                    note="closed-form position range (approached as t -> inf); speed: branch "
                    "and bound over the transient, bounded tail",
                )
            )
        return out

    def to_dict(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            "a_rad": self.a.tolist(),
            "b_rad": self.b.tolist(),
            "c_rad": self.c.tolist(),
            "d_per_s3": self.d.tolist(),
            "w_rad_s": self.w.tolist(),
            "slow_down": self.slow_down,
        }


@dataclass(frozen=True)
class _Joint:
    """One joint of the family, in ball arithmetic (s = t / kappa)."""

    a: float
    b: float
    c: float
    d: float
    w: float

    def q(self, s: arb) -> arb:
        u = 1 - (-arb(self.d) * s * s * s).exp()
        return arb(self.a) + u * (arb(self.b) + arb(self.c) * (arb(self.w) * s).sin())

    def dq(self, s: arb) -> arb:
        """dq_i/ds."""
        e = (-arb(self.d) * s * s * s).exp()
        u, du = 1 - e, 3 * arb(self.d) * s * s * e
        ws = arb(self.w) * s
        return arb(self.b) * du + arb(self.c) * (du * ws.sin() + u * arb(self.w) * ws.cos())

    def speed_max(self, sign: float, S: float, rel_tol: float) -> Maximum:
        """Enclosure of max_{s in [0, S]} sign * dq_i/ds (branch and bound)."""

        def fbox(lo: float, hi: float) -> float:
            return up(sign * self.dq(box(lo, hi)))

        def fpoint(x: float) -> float:
            return down(sign * self.dq(arb(x)))

        def gap(lo: float, hi: float) -> float:
            return (hi - lo) / max(abs(hi), 1e-300)

        return maximize(fbox, fpoint, 0.0, S, rel_tol, gap=gap)

    def tail_speed(self, S: float) -> float:
        """sup_{s >= S} |dq_i/ds| <= |c| w + (|b| + |c|) 3 d S^2 e(S) + |c| w e(S) (S beyond the
        peak of s^2 e^{-d s^3})."""
        Sa, D, W = arb(S), arb(self.d), arb(self.w)
        e = (-D * Sa * Sa * Sa).exp()
        B, C = arb(abs(self.b)), arb(abs(self.c))
        return up(C * W + (B + C) * 3 * D * Sa * Sa * e + C * W * e)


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
