"""Scenario files (TOML, ``sim/*.toml``): the arm, the trajectory, the controllers and the experiment.

Units are resolved once, here, at the edge: everything a :class:`Scenario` holds is SI and radians.
Unknown keys, missing keys, wrong types and non-finite numbers are :class:`InputError` naming the key
and the file. Sections other than ``[robot]`` and ``[trajectory]`` are parsed by the modules that own
them (listed in :data:`SECTIONS`).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from sfc_verify.errors import InputError
from sfc_verify.resources import resolve_scenario, resolve_urdf
from sfc_verify.trajectory import PaperTrajectory

SCHEMA = "sfc-verify/scenario/1"
#: Top-level keys a scenario may have.
SECTIONS = {"schema", "name", "description", "robot", "trajectory", "sfc", "controllers", "plant",
            "simulation", "analysis"}
ANGLE_UNITS = {"rad": 1.0, "deg": math.pi / 180.0}


@dataclass(frozen=True)
class Scenario:
    """A loaded scenario. ``raw`` keeps the parsed TOML (for reproducibility records)."""

    path: Path
    name: str
    description: str
    urdf: Path
    trajectory: PaperTrajectory
    raw: dict[str, Any] = field(repr=False)

    def section(self, key: str) -> dict[str, Any]:
        """A raw section (empty dict when absent)."""
        return dict(self.raw.get(key, {}))


def check_keys(table: dict, allowed: set[str], source: Path | str, where: str,
               required: set[str] = frozenset()) -> None:
    """Unknown or missing keys in ``table`` (a TOML table at ``where``) are an InputError."""
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        raise InputError(source, f"{where}.{unknown[0]}" if where else unknown[0],
                         f"unknown key (allowed: {', '.join(sorted(allowed))})")
    missing = sorted(set(required) - set(table))
    if missing:
        raise InputError(source, f"{where}.{missing[0]}" if where else missing[0], "required key is missing")


def number(value: Any, source: Path | str, key: str, positive: bool = False, nonneg: bool = False) -> float:
    """A finite float from TOML (bool rejected), optionally > 0 or >= 0."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(source, key, f"expected a number, got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise InputError(source, key, f"{value!r} is not a finite number")
    if positive and not x > 0:
        raise InputError(source, key, f"must be > 0, got {x:g}")
    if nonneg and not x >= 0:
        raise InputError(source, key, f"must be >= 0, got {x:g}")
    return x


def vector(value: Any, n: int | None, source: Path | str, key: str, positive: bool = False,
           nonneg: bool = False) -> np.ndarray:
    """A list of finite numbers of length n (any length when n is None)."""
    if not isinstance(value, list):
        raise InputError(source, key, f"expected a list of numbers, got {value!r}")
    if n is not None and len(value) != n:
        raise InputError(source, key, f"expected {n} values (one per joint), got {len(value)}")
    return np.array([number(v, source, f"{key}[{i}]", positive, nonneg) for i, v in enumerate(value)])


def _trajectory(table: dict, source: Path) -> PaperTrajectory:
    where = "trajectory"
    kind = table.get("kind")
    if kind != "paper":
        raise InputError(source, f"{where}.kind", f"unknown trajectory kind {kind!r} (supported: 'paper')")
    check_keys(table, {"kind", "angle_unit", "a", "b", "c", "d", "w"}, source, where,
               {"kind", "angle_unit", "a", "b", "c", "d", "w"})
    unit = table["angle_unit"]
    if unit not in ANGLE_UNITS:
        raise InputError(source, f"{where}.angle_unit", f"{unit!r} is not one of {sorted(ANGLE_UNITS)}")
    n = len(table["a"]) if isinstance(table["a"], list) else None
    s = ANGLE_UNITS[unit]
    return PaperTrajectory(
        a=vector(table["a"], n, source, f"{where}.a") * s,
        b=vector(table["b"], n, source, f"{where}.b") * s,
        c=vector(table["c"], n, source, f"{where}.c") * s,
        d=vector(table["d"], n, source, f"{where}.d", positive=True),
        w=vector(table["w"], n, source, f"{where}.w", nonneg=True),
    )


def load_scenario(path: str | Path | None = None) -> Scenario:
    """Load and validate a scenario (``None``: the bundled default, the paper's experiment)."""
    source = resolve_scenario(path)
    if not source.is_file():
        raise InputError(source, "", "scenario file not found")
    try:
        raw = tomllib.loads(source.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise InputError(source, "", f"malformed TOML ({exc})") from None
    except UnicodeDecodeError:
        raise InputError(source, "", "not a UTF-8 text file") from None
    check_keys(raw, SECTIONS, source, "", {"schema", "robot", "trajectory"})
    if raw["schema"] != SCHEMA:
        raise InputError(source, "schema", f"{raw['schema']!r} is not {SCHEMA!r}")
    robot = raw["robot"]
    if not isinstance(robot, dict):
        raise InputError(source, "robot", "must be a table")
    check_keys(robot, {"urdf"}, source, "robot", {"urdf"})
    urdf = resolve_urdf(robot["urdf"], relative_to=source.parent)
    if not isinstance(raw["trajectory"], dict):
        raise InputError(source, "trajectory", "must be a table")
    traj = _trajectory(raw["trajectory"], source)
    return Scenario(path=source, name=str(raw.get("name", source.stem)),
                    description=str(raw.get("description", "")), urdf=urdf, trajectory=traj, raw=raw)
