"""One call per trajectory quantity the bounds need, for every trajectory kind.

The paper's family keeps its certified norms here in bounds (:mod:`.trajectory_norms`); the other
kinds (``fourier``, ``quintic``, ``samples`` in :mod:`sfc_verify.trajectory`) certify their own
(``sup_norm``, ``enclose``, ``sample_window_s``: see :mod:`sfc_verify.trajectory.base`).
:mod:`.robot_constants` calls these three functions instead of the paper-only ones.
"""

from __future__ import annotations

from typing import Any

from flint import arb

from sfc_verify.bounds.methods.trajectory_norms import NormBound, joint_q_dq, trajectory_sup_norm
from sfc_verify.trajectory import PaperTrajectory


def sup_norm(traj: Any, order: int, rel_tol: float = 1e-3, budget_s: float = 10.0) -> NormBound:
    """Certified enclosure of sup_{t >= 0} ||d^order q_d / dt^order||_2 (order 1 or 2)."""
    if isinstance(traj, PaperTrajectory):
        return trajectory_sup_norm(traj, order, rel_tol, budget_s)
    nb = traj.sup_norm(order, rel_tol, budget_s)
    return NormBound(nb.lower, nb.upper, nb.witness_t, nb.converged, nb.note)


def enclose_q_dq(traj: Any, t: arb) -> tuple[list[arb], list[arb]]:
    """(q_d(t), dq_d(t)) as Arb balls at the ball t (s)."""
    if isinstance(traj, PaperTrajectory):
        return joint_q_dq(traj, t)
    return traj.enclose(t)


def sample_window_s(traj: Any) -> float:
    """A time T (s) such that sampling [0, T] sees the whole behaviour of q_d (for the sampled
    necessary bounds): the transient and periods of the paper's family, one or two periods of a
    Fourier series, the motion of a piecewise trajectory and the rest after it."""
    return float(traj.sample_window_s())
