"""What the piecewise-polynomial kinds (``quintic``, ``samples``) share: evaluation on every
backend, the certified norms and extents, the time scale kappa."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from flint import arb

from sfc_verify.trajectory.base import NUMPY, Enclosure, JointExtent, NormBound, is_casadi
from sfc_verify.trajectory.certify import down, up
from sfc_verify.trajectory.piecewise import PiecewisePolynomial, joint_extremes, sup_norm


class PiecewiseKind:
    """Mixin: the subclass (a frozen dataclass) provides ``piecewise`` (q_d on its own time scale,
    at rest outside its range) and ``slow_down``."""

    kind: str
    slow_down: float
    piecewise: PiecewisePolynomial

    @property
    def n(self) -> int:
        return self.piecewise.n

    def _derivs(self) -> tuple[PiecewisePolynomial, PiecewisePolynomial, PiecewisePolynomial]:
        cache = self.__dict__.get("_derivs_cache")
        if cache is None:
            d1 = self.piecewise.derivative()
            cache = (self.piecewise, d1, d1.derivative())
            object.__setattr__(self, "_derivs_cache", cache)
        return cache

    def evaluate(self, t: Any, backend: Any = NUMPY) -> tuple[list, list, list]:
        """(q_d, dq_d, ddq_d) per joint at time(s) t; rad, rad/s, rad/s^2."""
        k = float(self.slow_down)
        p0, p1, p2 = self._derivs()
        s = t / k
        if is_casadi(backend):
            q = p0.casadi_values(s)
            dq = [x / k for x in p1.casadi_values(s, inside_only=True)]
            ddq = [x / k**2 for x in p2.casadi_values(s, inside_only=True)]
            return q, dq, ddq
        s = np.asarray(s, dtype=float)
        q = list(p0.values(s))
        dq = list(p1.values(s, inside_only=True) / k)
        ddq = list(p2.values(s, inside_only=True) / k**2)
        return q, dq, ddq

    def __call__(self, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """NumPy evaluation: arrays of shape (n,) for scalar t, (n, len(t)) for an array."""
        q, dq, ddq = self.evaluate(np.asarray(t, dtype=float))
        return np.array(q), np.array(dq), np.array(ddq)

    def sample_window_s(self) -> float:
        """The motion and as long again at rest (s)."""
        return 2.0 * float(self.piecewise.breaks[-1]) * float(self.slow_down) + 1.0

    def sup_norm(self, order: int, rel_tol: float = 1e-3, budget_s: float = 10.0) -> NormBound:
        """Certified sup_{t >= 0} ||d^order q_d/dt^order||_2 (exact up to outward rounding; the
        tolerance and the time budget are not needed: see :mod:`sfc_verify.trajectory.piecewise`).
        """
        if order not in (1, 2):
            raise ValueError("order must be 1 or 2")
        k = float(self.slow_down)
        m = sup_norm(self._derivs()[order])
        scale = arb(k) ** (-order)
        note = (
            f"sup over t >= 0 of the {self.kind} trajectory: exact maximum on each of "
            f"{len(self.piecewise.breaks) - 1} polynomial segments (critical points isolated in "
            f"rational arithmetic, {m.exact_segments} segment(s) evaluated exactly, the others "
            "excluded by Bernstein bounds); at rest outside them"
        )
        if not m.converged:
            note += "; work budget exhausted: float Bernstein bound for the remaining segments"
        return NormBound(
            lower=max(0.0, down(arb(m.lower) * scale)),
            upper=up(arb(m.upper) * scale),
            witness_t=m.witness_t * k,
            converged=m.converged,
            note=note,
        )

    def extents(self, rel_tol: float = 1e-3, budget_s: float = 10.0) -> list[JointExtent]:
        """Certified min/max of q_i and max |dq_i| over t >= 0, per joint."""
        k = float(self.slow_down)
        p0, p1, _ = self._derivs()
        out = []
        for i in range(self.n):
            hi, neg = joint_extremes(p0, i)
            vhi, vneg = joint_extremes(p1, i)
            sp_lo = max(vhi.lower, vneg.lower, 0.0)
            sp_hi = max(vhi.upper, vneg.upper, 0.0)
            wit = vhi.witness_t if vhi.lower >= vneg.lower else vneg.witness_t
            out.append(
                JointExtent(
                    q_min=Enclosure(-neg.upper, -neg.lower, neg.witness_t * k),
                    q_max=Enclosure(hi.lower, hi.upper, hi.witness_t * k),
                    speed=Enclosure(
                        max(0.0, down(arb(sp_lo) / arb(k))), up(arb(sp_hi) / arb(k)), wit * k
                    ),
                    note="exact extrema of the polynomial segments (outward rounded)",
                )
            )
        return out

    def enclose(self, t: arb) -> tuple[list[arb], list[arb]]:
        """(q_d(t), dq_d(t)) as balls at the ball t (s)."""
        k = arb(float(self.slow_down))
        s = t / k
        p0, p1, _ = self._derivs()
        return p0.enclose(s), [x / k for x in p1.enclose(s, inside_only=True)]

    def duration_s(self) -> float:
        """End of the motion (s); at rest after it."""
        return float(self.piecewise.breaks[-1]) * float(self.slow_down)


def check_times(times: np.ndarray) -> None:
    if times.ndim != 1 or len(times) < 2:
        raise ValueError("at least two times are needed")
    if not np.all(np.isfinite(times)) or times[0] < 0 or not np.all(np.diff(times) > 0):
        raise ValueError("times must be finite, >= 0 and strictly increasing")


def isfinite_all(*arrays: np.ndarray) -> bool:
    return all(bool(np.all(np.isfinite(a))) for a in arrays) and not any(
        math.isnan(float(np.sum(a))) for a in arrays
    )
