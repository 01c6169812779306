"""Robot constants with declared, certified methods (issue 4): :func:`compute_constants`."""

from sfc_verify.bounds.constants import RobotConstants, compute_constants
from sfc_verify.bounds.result import METHODS, BoundResult

__all__ = ["BoundResult", "METHODS", "RobotConstants", "compute_constants"]
