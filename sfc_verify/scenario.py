"""Scenario files (TOML, ``sim/*.toml``): the arm, the trajectory, the controllers and the
experiment.

Units are resolved once, here, at the edge: everything a :class:`Scenario` holds is SI and radians.
Unknown keys, missing keys, wrong types and non-finite numbers are :class:`InputError` naming the
key and the file. Sections other than ``[robot]`` and ``[trajectory]`` are parsed by the modules
that own them (listed in :data:`SECTIONS`).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from sfc_verify.errors import InputError
from sfc_verify.resources import bundled_urdfs, resolve_scenario, resolve_urdf
from sfc_verify.trajectory import PaperTrajectory

SCHEMA = "sfc-verify/scenario/1"
#: Top-level keys a scenario may have.
SECTIONS = {
    "schema",
    "name",
    "description",
    "robot",
    "trajectory",
    "sfc",
    "controllers",
    "plant",
    "simulation",
    "analysis",
}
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
        """A raw section (empty dict when absent); a section that is not a table is an InputError."""
        value = self.raw.get(key, {})
        if not isinstance(value, dict):
            raise InputError(self.path, key, f"must be a table [{key}], got {value!r}")
        return dict(value)


def check_keys(
    table: dict, allowed: set[str], source: Path | str, where: str, required: set[str] = frozenset()
) -> None:
    """Unknown or missing keys in ``table`` (a TOML table at ``where``) are an InputError."""
    if not isinstance(table, dict):
        raise InputError(source, where, f"must be a table, got {table!r}")
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        raise InputError(
            source,
            f"{where}.{unknown[0]}" if where else unknown[0],
            f"unknown key (allowed: {', '.join(sorted(allowed))})"
            if allowed
            else f"unknown key ([{where}] takes no keys)",
        )
    missing = sorted(set(required) - set(table))
    if missing:
        raise InputError(
            source, f"{where}.{missing[0]}" if where else missing[0], "required key is missing"
        )


def number(
    value: Any, source: Path | str, key: str, positive: bool = False, nonneg: bool = False
) -> float:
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


def choice(value: Any, choices: Any, source: Path | str, key: str) -> str:
    """One of the strings ``choices`` (any container of str); a non-string value (a list, a table, a
    number) is an InputError like any other wrong value, never a TypeError."""
    if not isinstance(value, str) or value not in choices:
        raise InputError(
            source, key, f"{value!r} is not one of {', '.join(repr(c) for c in choices)}"
        )
    return value


def text(value: Any, source: Path | str, key: str, nonempty: bool = False) -> str:
    """A TOML string (other types are not silently converted)."""
    if not isinstance(value, str):
        raise InputError(source, key, f"expected a string, got {value!r}")
    if nonempty and not value.strip():
        raise InputError(source, key, "must not be empty")
    return value


def vector(
    value: Any,
    n: int | None,
    source: Path | str,
    key: str,
    positive: bool = False,
    nonneg: bool = False,
) -> np.ndarray:
    """A list of finite numbers of length n (any non-zero length when n is None)."""
    if not isinstance(value, list):
        raise InputError(source, key, f"expected a list of numbers, got {value!r}")
    if n is None and not value:
        raise InputError(
            source, key, "expected at least one value (one per joint), got an empty list"
        )
    if n is not None and len(value) != n:
        raise InputError(source, key, f"expected {n} values (one per joint), got {len(value)}")
    return np.array(
        [number(v, source, f"{key}[{i}]", positive, nonneg) for i, v in enumerate(value)]
    )


def _trajectory(table: dict, source: Path) -> PaperTrajectory:
    where = "trajectory"
    if "kind" not in table:
        raise InputError(source, f"{where}.kind", "required key is missing (supported: 'paper')")
    choice(table["kind"], ("paper",), source, f"{where}.kind")
    check_keys(
        table,
        {"kind", "angle_unit", "a", "b", "c", "d", "w"},
        source,
        where,
        {"kind", "angle_unit", "a", "b", "c", "d", "w"},
    )
    unit = choice(table["angle_unit"], ANGLE_UNITS, source, f"{where}.angle_unit")
    n = None
    if isinstance(table["a"], list):
        n = len(vector(table["a"], None, source, f"{where}.a"))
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
    if not source.exists():
        raise InputError(source, "", "scenario file not found")
    if not source.is_file():
        raise InputError(source, "", "is not a file (a directory?)")
    try:
        body = source.read_text(encoding="utf-8")
        raw = tomllib.loads(body)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(source, "", f"malformed TOML ({exc})") from None
    except UnicodeDecodeError:
        raise InputError(source, "", "not a UTF-8 text file") from None
    except OSError as exc:
        raise InputError(source, "", f"cannot be read ({exc.strerror})") from None
    if not raw:
        raise InputError(
            source, "", "the scenario is empty (needs schema, [robot] and [trajectory])"
        )
    check_keys(raw, SECTIONS, source, "", {"schema", "robot", "trajectory"})
    if raw["schema"] != SCHEMA:
        raise InputError(source, "schema", f"{raw['schema']!r} is not {SCHEMA!r}")
    for key in ("robot", "trajectory"):
        if not isinstance(raw[key], dict):
            raise InputError(source, key, f"must be a table [{key}], got {raw[key]!r}")
    robot = raw["robot"]
    check_keys(robot, {"urdf"}, source, "robot", {"urdf"})
    urdf = resolve_urdf(
        text(robot["urdf"], source, "robot.urdf", nonempty=True), relative_to=source.parent
    )
    if not urdf.is_file():
        raise InputError(
            source,
            "robot.urdf",
            f"URDF {str(urdf)!r} "
            + (
                "is not a file"
                if urdf.exists()
                else "not found (a path relative to the scenario, or a bundled arm: "
                + ", ".join(p.stem for p in bundled_urdfs())
                + ")"
            ),
        )
    traj = _trajectory(raw["trajectory"], source)
    return Scenario(
        path=source,
        name=text(raw.get("name", source.stem), source, "name", nonempty=True),
        description=text(raw.get("description", ""), source, "description"),
        urdf=urdf,
        trajectory=traj,
        raw=raw,
    )
