"""The ``[robot]`` section -> the arm (:class:`~sfc_verify.robot.model.RobotModel`).

Keys::

    [robot]
    urdf = "arm.urdf"            # a path relative to the scenario, or a bundled arm's name
    lock = {finger = 0.0}        # joints held (angle_unit, m for prismatic) and removed from q
    tip = "tool_link"            # the chain root -> tip is the arm; every other joint held (at 0)
    angle_unit = "rad"           # of lock values of revolute joints and of the joints' angles below

    [robot.joints.shoulder]      # per-joint values replacing the URDF's
    effort_N_m = 150.0
    velocity = 3.14              # angle_unit per s; "none": stated as not known (not published),
                                 # which replaces a URDF placeholder 0 without a warning
    position_limits = [-3.14, 3.14]   # angle_unit
    viscous_N_m_s_per_rad = 0.5  # the model's F_v (used by the analysis)
    coulomb_N_m = 1.0            # the model's F_c

Locks and the tip may also come from the command line (``--lock NAME=VALUE`` in rad or m,
``--tip LINK``): they take precedence over the scenario's.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sfc_verify.errors import InputError
from sfc_verify.resources import bundled_urdfs, resolve_urdf
from sfc_verify.robot.model import RobotModel
from sfc_verify.robot.urdf import Selection
from sfc_verify.scenario.fields import ANGLE_UNITS, check_keys, choice, number, text

ROBOT_KEYS = {"urdf", "lock", "tip", "angle_unit", "joints"}
JOINT_KEYS = {
    "effort_N_m",
    "velocity",
    "position_limits",
    "viscous_N_m_s_per_rad",
    "coulomb_N_m",
}


@dataclass(frozen=True)
class RobotSpec:
    """The parsed ``[robot]`` section (values in SI units, rad)."""

    urdf: Path
    selection: Selection
    #: joint name -> JointSpec field -> value (effort, velocity, lower, upper, damping, friction)
    overrides: dict[str, dict[str, float]] = field(default_factory=dict)


def _urdf(table: dict[str, Any], source: Path) -> Path:
    urdf = resolve_urdf(
        text(table["urdf"], source, "robot.urdf", nonempty=True), relative_to=source.parent
    )
    if not urdf.is_file():
        where = (
            "is not a file"
            if urdf.exists()
            else "not found (a path relative to the scenario, or a bundled arm: "
            + ", ".join(p.stem for p in bundled_urdfs())
            + ")"
        )
        raise InputError(source, "robot.urdf", f"URDF {str(urdf)!r} {where}")
    return urdf


def parse_robot(
    table: dict[str, Any],
    source: Path,
    lock: Mapping[str, float] | None = None,
    tip: str | None = None,
) -> RobotSpec:
    """``[robot]`` of the scenario at ``source``, with the command line's ``lock`` and ``tip``
    (rad or m) taking precedence."""
    check_keys(table, ROBOT_KEYS, source, "robot", {"urdf"})
    urdf = _urdf(table, source)
    unit = choice(table.get("angle_unit", "rad"), ANGLE_UNITS, source, "robot.angle_unit")
    scale = ANGLE_UNITS[unit]
    locks: dict[str, float] = {}
    origin: dict[str, tuple[str, str]] = {}
    raw_lock = table.get("lock", {})
    if not isinstance(raw_lock, dict):
        raise InputError(source, "robot.lock", "must be a table {JOINT = VALUE, ...}")
    for name, value in raw_lock.items():
        key = f"robot.lock.{name}"
        locks[name] = number(value, source, key)
        origin[name] = (str(source), key)
    for name, value in (lock or {}).items():
        locks[name] = value
        origin[name] = ("--lock", name)
    tip_origin = ("--tip", "")
    the_tip = tip
    if tip is None and "tip" in table:
        the_tip = text(table["tip"], source, "robot.tip", nonempty=True)
        tip_origin = (str(source), "robot.tip")
    # the scenario's lock values of revolute joints are in angle_unit (the loader knows the joint
    # types); the command line's are rad (or m) already
    selection = Selection(
        locks,
        the_tip,
        origin,
        tip_origin,
        angle_scale={n: scale for n, o in origin.items() if o[0] != "--lock"},
    )
    overrides = _joint_overrides(table.get("joints", {}), source, scale)
    return RobotSpec(urdf, selection, overrides)


def _joint_overrides(value: Any, source: Path, scale: float) -> dict[str, dict[str, float]]:
    if not isinstance(value, dict):
        raise InputError(source, "robot.joints", "must be a table of [robot.joints.NAME] tables")
    out: dict[str, dict[str, float]] = {}
    for name, table in value.items():
        where = f"robot.joints.{name}"
        if not isinstance(table, dict):
            raise InputError(source, where, "must be a table (effort_N_m, velocity, ...)")
        check_keys(table, JOINT_KEYS, source, where)
        o: dict[str, float] = {}
        if "effort_N_m" in table:
            o["effort"] = number(table["effort_N_m"], source, f"{where}.effort_N_m", positive=True)
        if "velocity" in table:
            o["velocity"] = _velocity(table["velocity"], source, f"{where}.velocity", scale)
        if "position_limits" in table:
            lim = table["position_limits"]
            key = f"{where}.position_limits"
            if not isinstance(lim, list) or len(lim) != 2:
                raise InputError(source, key, f"expected [lower, upper], got {lim!r}")
            lo, hi = (number(x, source, f"{key}[{i}]") * scale for i, x in enumerate(lim))
            if not lo < hi:
                raise InputError(source, key, f"lower {lim[0]!r} is not below upper {lim[1]!r}")
            o["lower"], o["upper"] = lo, hi
        if "viscous_N_m_s_per_rad" in table:
            o["damping"] = number(
                table["viscous_N_m_s_per_rad"],
                source,
                f"{where}.viscous_N_m_s_per_rad",
                nonneg=True,
            )
        if "coulomb_N_m" in table:
            o["friction"] = number(
                table["coulomb_N_m"], source, f"{where}.coulomb_N_m", nonneg=True
            )
        out[name] = o
    return out


def _velocity(value: Any, source: Path, key: str, scale: float) -> float:
    """A joint's velocity limit (rad/s, or m/s for prismatic joints) from ``value`` in
    ``angle_unit``/s; the string ``"none"`` states that no limit is known (inf: the trajectory is
    not checked against one), so a URDF's placeholder ``velocity="0"`` is not warned about."""
    if value == "none":
        return math.inf
    if isinstance(value, str):
        raise InputError(source, key, f'expected a number > 0 or "none", got {value!r}')
    return number(value, source, key, positive=True) * scale


def load_robot(spec: RobotSpec, source: Path) -> RobotModel:
    """The arm of ``spec``: the URDF loaded with the locks and the tip, then the per-joint
    values."""
    robot = RobotModel.from_urdf(spec.urdf, selection=spec.selection)
    if not spec.overrides:
        return robot
    chain = [j.name for j in robot.joints]
    held = {lj.name for lj in robot.arm.locked}
    for name in spec.overrides:
        if name not in chain:
            why = (
                "is held (locked or off the chain to the tip): its values do not enter the analysis"
                if name in held
                else f"is not a movable joint of the arm (joints: {', '.join(chain)})"
            )
            raise InputError(source, f"robot.joints.{name}", f"joint '{name}' {why}")
    return robot.with_joint_overrides(spec.overrides, source)
