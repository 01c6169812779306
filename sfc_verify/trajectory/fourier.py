"""A finite Fourier series per joint (``kind = "fourier"``), the usual excitation trajectory.

Per joint i, t in s, fundamental angular frequency w (rad/s), N harmonics:
    q_di(t) = q0_i + sum_{k=1}^{N} ( a_ik sin(k w t) + b_ik cos(k w t) )     (rad).
It is periodic with period 2 pi / w, so its suprema over t >= 0 are those over one period; they are
certified by branch and bound over the phase theta = w t in [0, 2 pi] in Arb ball arithmetic (the
mean-value form f(m) + f'(I)(I - m) intersected with the natural extension), see
:mod:`sfc_verify.trajectory.certify`. A time scale kappa (``slow_down``) evaluates q_d(t / kappa).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from flint import arb

from sfc_verify.trajectory.base import (
    NUMPY,
    Enclosure,
    JointExtent,
    NormBound,
    check_kappa,
)
from sfc_verify.trajectory.certify import MAX_BOXES, box, down, maximize, up

TWO_PI = 2.0 * math.pi


def _coefficients(
    a: np.ndarray, b: np.ndarray, w: float, order: int
) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) with d^order q / dt^order - [order == 0] q0 = sum_k A_ik cos(k theta) + B_ik sin(k
    theta), theta = w t."""
    k = np.arange(1, a.shape[1] + 1, dtype=float)
    s = (k * w) ** order
    if order == 0:
        return b.copy(), a.copy()
    if order == 1:
        return a * s, -b * s
    if order == 2:
        return -b * s, -a * s
    raise ValueError("order must be 0, 1 or 2")


class _Series:
    """sum_k A_ik cos(k theta) + B_ik sin(k theta) per joint i, in ball arithmetic."""

    def __init__(self, A: np.ndarray, B: np.ndarray) -> None:
        self.n, self.N = A.shape
        self.A = [[arb(float(x)) for x in row] for row in A]
        self.B = [[arb(float(x)) for x in row] for row in B]

    def values(self, th: arb) -> tuple[list[arb], list[arb]]:
        """(v_i(theta), dv_i/dtheta) for all joints."""
        cs = [((k + 1) * th).cos() for k in range(self.N)]
        sn = [((k + 1) * th).sin() for k in range(self.N)]
        vals, ders = [], []
        for i in range(self.n):
            v, d = arb(0), arb(0)
            for k in range(self.N):
                v += self.A[i][k] * cs[k] + self.B[i][k] * sn[k]
                d += (k + 1) * (self.B[i][k] * cs[k] - self.A[i][k] * sn[k])
            vals.append(v)
            ders.append(d)
        return vals, ders


def _sum_sq(xs: list[arb]) -> arb:
    out = arb(0)
    for x in xs:
        out += x * x
    return out


@dataclass(frozen=True)
class FourierTrajectory:
    """``q0`` (n,) rad, ``a`` and ``b`` (n, N) rad, ``w`` rad/s (> 0)."""

    q0: np.ndarray
    a: np.ndarray
    b: np.ndarray
    w: float
    slow_down: float = 1.0

    kind = "fourier"

    def __post_init__(self) -> None:
        q0 = np.asarray(self.q0, dtype=float).reshape(-1)
        a = np.atleast_2d(np.asarray(self.a, dtype=float))
        b = np.atleast_2d(np.asarray(self.b, dtype=float))
        if a.shape != b.shape or a.shape[0] != len(q0) or a.shape[1] < 1:
            raise ValueError("a and b must be (n, N) with n = len(q0), N >= 1")
        if not (np.all(np.isfinite(q0)) and np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
            raise ValueError("coefficients must be finite")
        if not (math.isfinite(self.w) and self.w > 0):
            raise ValueError("w must be a positive finite frequency (rad/s)")
        object.__setattr__(self, "q0", q0)
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "b", b)
        object.__setattr__(self, "w", float(self.w))

    @property
    def n(self) -> int:
        return len(self.q0)

    @property
    def harmonics(self) -> int:
        return int(self.a.shape[1])

    @property
    def period_s(self) -> float:
        return TWO_PI / self.w * self.slow_down

    def scaled(self, kappa: float) -> FourierTrajectory:
        """The same path traversed kappa times slower: q_d(t / kappa)."""
        return replace(self, slow_down=self.slow_down * check_kappa(kappa))

    def evaluate(self, t: Any, backend: Any = NUMPY) -> tuple[list, list, list]:
        """(q_d, dq_d, ddq_d) per joint at time(s) t; rad, rad/s, rad/s^2."""
        kap = self.slow_down
        th = self.w * (t / kap)
        sins = [backend.sin((k + 1) * th) for k in range(self.harmonics)]
        coss = [backend.cos((k + 1) * th) for k in range(self.harmonics)]
        q, dq, ddq = [], [], []
        for i in range(self.n):
            qi, dqi, ddqi = float(self.q0[i]), 0.0, 0.0
            for k in range(self.harmonics):
                kw = (k + 1) * self.w
                a, b = float(self.a[i, k]), float(self.b[i, k])
                qi = qi + a * sins[k] + b * coss[k]
                dqi = dqi + kw * (a * coss[k] - b * sins[k])
                ddqi = ddqi - kw * kw * (a * sins[k] + b * coss[k])
            q.append(qi)
            dq.append(dqi / kap)
            ddq.append(ddqi / kap**2)
        return q, dq, ddq

    def __call__(self, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """NumPy evaluation: arrays of shape (n,) for scalar t, (n, len(t)) for an array."""
        t = np.asarray(t, dtype=float)
        q, dq, ddq = self.evaluate(t)
        return tuple(np.array([np.broadcast_to(x, t.shape) for x in v]) for v in (q, dq, ddq))  # type: ignore[return-value]

    def sample_window_s(self) -> float:
        """Two periods (s)."""
        return 2.0 * self.period_s

    # -- certified quantities ---------------------------------------------------------------------
    def _series(self, order: int) -> _Series:
        A, B = _coefficients(self.a, self.b, self.w, order)
        return _Series(A, B)

    def sup_norm(self, order: int, rel_tol: float = 1e-3, budget_s: float = 10.0) -> NormBound:
        """Certified sup_{t >= 0} ||d^order q_d / dt^order||_2 (one period suffices)."""
        if order not in (1, 2):
            raise ValueError("order must be 1 or 2")
        ser = self._series(order)

        def fbox(lo: float, hi: float) -> float:
            I = box(lo, hi)
            m = arb(0.5 * (lo + hi))
            v, d = ser.values(I)
            natural = _sum_sq(v)
            vm, _ = ser.values(m)
            fprime = 2 * sum((x * y for x, y in zip(v, d, strict=True)), arb(0))
            mv = _sum_sq(vm) + fprime * (I - m)
            return min(up(natural), up(mv))

        def fpoint(x: float) -> float:
            return down(_sum_sq(ser.values(arb(x))[0]))

        def gap(lo: float, hi: float) -> float:
            if hi <= 0:
                return 0.0
            return 1.0 - math.sqrt(max(lo, 0.0)) / math.sqrt(hi)

        m = maximize(fbox, fpoint, 0.0, TWO_PI, rel_tol, MAX_BOXES, gap=gap)
        k = arb(self.slow_down) ** (-order)
        note = (
            f"sup over t >= 0 = sup over one period {TWO_PI / self.w:.6g} s (in t/kappa): branch "
            f"and bound in ball arithmetic, {m.boxes} bisections"
        )
        if not m.converged:
            note += f"; work budget ({MAX_BOXES} bisections) exhausted before the requested gap"
        return NormBound(
            lower=max(0.0, down(arb(max(m.lower, 0.0)).sqrt() * k)),
            upper=up(arb(max(m.upper, 0.0)).sqrt() * k),
            witness_t=m.witness / self.w * self.slow_down,
            converged=m.converged,
            note=note,
        )

    def _joint_max(self, order: int, i: int, sign: float, rel_tol: float):
        A, B = _coefficients(self.a[i : i + 1], self.b[i : i + 1], self.w, order)
        ser = _Series(sign * A, sign * B)
        scale = float(np.sum(np.abs(A)) + np.sum(np.abs(B))) or 1.0

        def fbox(lo: float, hi: float) -> float:
            I = box(lo, hi)
            m = arb(0.5 * (lo + hi))
            v, d = ser.values(I)
            vm, _ = ser.values(m)
            return min(up(v[0]), up(vm[0] + d[0] * (I - m)))

        def fpoint(x: float) -> float:
            return down(ser.values(arb(x))[0][0])

        return maximize(
            fbox, fpoint, 0.0, TWO_PI, rel_tol, MAX_BOXES, gap=lambda lo, hi: (hi - lo) / scale
        )

    def extents(self, rel_tol: float = 1e-3, budget_s: float = 10.0) -> list[JointExtent]:
        """Certified min/max of q_i and max |dq_i| over t >= 0 (one period), per joint."""
        out = []
        T = self.slow_down / self.w
        for i in range(self.n):
            q0 = arb(float(self.q0[i]))
            hi = self._joint_max(0, i, 1.0, rel_tol)
            lo = self._joint_max(0, i, -1.0, rel_tol)
            vp = self._joint_max(1, i, 1.0, rel_tol)
            vn = self._joint_max(1, i, -1.0, rel_tol)
            k = arb(self.slow_down)
            best = vp if vp.lower >= vn.lower else vn
            out.append(
                JointExtent(
                    q_min=Enclosure(
                        down(q0 - arb(lo.upper)), up(q0 - arb(lo.lower)), lo.witness * T
                    ),
                    q_max=Enclosure(
                        down(q0 + arb(hi.lower)), up(q0 + arb(hi.upper)), hi.witness * T
                    ),
                    speed=Enclosure(
                        max(0.0, down(arb(max(vp.lower, vn.lower)) / k)),
                        up(arb(max(vp.upper, vn.upper, 0.0)) / k),
                        best.witness * T,
                    ),
                    note="one period, branch and bound in ball arithmetic",
                )
            )
        return out

    def enclose(self, t: arb) -> tuple[list[arb], list[arb]]:
        """(q_d(t), dq_d(t)) as balls at the ball t (s)."""
        th = arb(self.w) * t / arb(self.slow_down)
        q, _ = self._series(0).values(th)
        dq, _ = self._series(1).values(th)
        k = arb(self.slow_down)
        return [arb(float(x)) + v for x, v in zip(self.q0, q, strict=True)], [v / k for v in dq]

    def to_dict(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            "q0_rad": self.q0.tolist(),
            "a_rad": self.a.tolist(),
            "b_rad": self.b.tolist(),
            "w_rad_s": self.w,
            "slow_down": self.slow_down,
        }
