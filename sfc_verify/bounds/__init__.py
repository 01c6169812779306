"""Robot constants with declared, certified methods (issue 4): :func:`robot_constants`."""

from sfc_verify.bounds.result import METHODS, BoundResult
from sfc_verify.bounds.robot_constants import RobotConstants, robot_constants

__all__ = ["BoundResult", "METHODS", "RobotConstants", "robot_constants"]
