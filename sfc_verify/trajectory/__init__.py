"""Desired trajectories q_d(t) with analytic derivatives (rad, rad/s, rad/s^2; t in s).

Kinds: ``paper`` (the paper's family, section 6.5), ``fourier`` (a finite Fourier series per joint),
``quintic`` (rest-to-rest segments through waypoints), ``samples`` (a spline through a CSV of
samples). Their common interface: :mod:`sfc_verify.trajectory.base`.
"""

from sfc_verify.trajectory.base import JointExtent, NormBound, Trajectory
from sfc_verify.trajectory.fourier import FourierTrajectory
from sfc_verify.trajectory.paper import PaperTrajectory, paper_trajectory
from sfc_verify.trajectory.quintic import QuinticTrajectory
from sfc_verify.trajectory.samples import SampledTrajectory

KINDS = {
    "paper": PaperTrajectory,
    "fourier": FourierTrajectory,
    "quintic": QuinticTrajectory,
    "samples": SampledTrajectory,
}

__all__ = [
    "KINDS",
    "FourierTrajectory",
    "JointExtent",
    "NormBound",
    "PaperTrajectory",
    "QuinticTrajectory",
    "SampledTrajectory",
    "Trajectory",
    "paper_trajectory",
]
