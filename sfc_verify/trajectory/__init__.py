"""Desired trajectories q_d(t) with analytic derivatives (rad, rad/s, rad/s^2; t in s)."""

from sfc_verify.trajectory.paper import PaperTrajectory, paper_trajectory

__all__ = ["PaperTrajectory", "paper_trajectory"]
