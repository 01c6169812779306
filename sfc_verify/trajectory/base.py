"""The interface every desired trajectory q_d(t) offers (rad, rad/s, rad/s^2; t in s, t >= 0).

A trajectory kind is a frozen dataclass with:

- ``kind`` (str), ``n`` (joints), ``slow_down`` (kappa >= 1: the path traversed kappa times slower,
  q_d(t / kappa)), ``scaled(kappa)``;
- ``evaluate(t, backend)`` -> (q, dq, ddq), lists of n backend scalars (NumPy arrays, or CasADi SX
  when ``backend`` is the ``casadi`` module), and ``__call__(t)`` -> NumPy arrays (n,) or (n,
  len(t));
- ``sup_norm(order, rel_tol, budget)`` -> :class:`NormBound`, the certified enclosure of
  sup_{t >= 0} ||d^order q_d / dt^order||_2 (order 1: ||dq_d||_M in rad/s, order 2: ||ddq_d||_M in
  rad/s^2), the trajectory norms of the constants k_h1, k_h2;
- ``extents(rel_tol, budget)`` -> one :class:`JointExtent` per joint: certified enclosures of
  min_t q_i, max_t q_i and max_t |dq_i| over t >= 0, for the position and velocity limit checks;
- ``enclose(t)`` -> (q_d(t), dq_d(t)) as lists of Arb balls at the ball ``t``;
- ``sample_window_s()`` -> a time T such that sampling [0, T] sees every kind of behaviour of q_d
  (the transient and at least one period, or the whole motion and the rest after it);
- ``to_dict()`` -> the resolved parameters (SI, rad) for the report record.

The paper's family (:mod:`sfc_verify.trajectory.paper`) has its certified norms in
``sfc_verify.bounds.methods.trajectory_norms``; :mod:`sfc_verify.bounds.methods.trajectory_adapter`
gives the
bounds one call for every kind.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any, Protocol, runtime_checkable

import numpy as np

NUMPY = SimpleNamespace(exp=np.exp, sin=np.sin, cos=np.cos)


def is_casadi(backend: Any) -> bool:
    """Whether ``backend`` is the CasADi module (symbolic evaluation)."""
    return getattr(backend, "__name__", "") == "casadi"


@dataclass(frozen=True)
class NormBound:
    """Enclosure of sup_{t >= 0} ||d^k q_d / dt^k||_2 (k = 1: rad/s, k = 2: rad/s^2): ``lower`` is
    attained (at ``witness_t``, s), ``upper`` is rigorous; ``converged`` is False when the work
    budget ran out before the requested gap (the enclosure is still valid, only wider)."""

    lower: float
    upper: float
    witness_t: float
    converged: bool
    note: str


@dataclass(frozen=True)
class Enclosure:
    """lower <= true value <= upper; ``witness_t`` (s) is where the attained end was found."""

    lower: float
    upper: float
    witness_t: float


@dataclass(frozen=True)
class JointExtent:
    """Certified enclosures of min_t q_i and max_t q_i (rad) and max_t |dq_i| (rad/s), t >= 0."""

    q_min: Enclosure
    q_max: Enclosure
    speed: Enclosure
    note: str = ""

    def to_dict(self) -> dict[str, Any]:
        def enc(e: Enclosure) -> dict[str, float]:
            return {"lower": e.lower, "upper": e.upper, "witness_t_s": e.witness_t}

        return {
            "q_min_rad": enc(self.q_min),
            "q_max_rad": enc(self.q_max),
            "speed_max_rad_s": enc(self.speed),
            "note": self.note,
        }


@runtime_checkable
class Trajectory(Protocol):
    """What the analysis, the simulation and the report use of a desired trajectory."""

    @property
    def kind(self) -> str: ...

    @property
    def slow_down(self) -> float: ...

    @property
    def n(self) -> int: ...

    def extents(self, rel_tol: float = 1e-3, budget_s: float = 10.0) -> list[JointExtent]: ...

    def scaled(self, kappa: float) -> Trajectory: ...

    def evaluate(self, t: Any, backend: Any = NUMPY) -> tuple[list, list, list]: ...

    def __call__(self, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...

    def sample_window_s(self) -> float: ...

    def to_dict(self) -> dict[str, Any]: ...


def check_kappa(kappa: float) -> float:
    if not (isinstance(kappa, (int, float)) and kappa > 0 and not math.isnan(kappa)):
        raise ValueError("kappa must be positive")
    return float(kappa)


def numpy_call(traj: Any, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``traj.evaluate`` on NumPy as arrays (n,) for scalar t, (n, len(t)) for an array."""
    t = np.asarray(t, dtype=float)
    q, dq, ddq = traj.evaluate(t)
    shape = t.shape
    return tuple(np.array([np.broadcast_to(x, shape) for x in v]) for v in (q, dq, ddq))  # type: ignore[return-value]
