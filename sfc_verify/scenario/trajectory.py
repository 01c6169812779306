"""The ``[trajectory]`` section -> a desired trajectory (:mod:`sfc_verify.trajectory`), in rad.

Kinds and keys (angles in ``angle_unit``, "deg" or "rad"; times in s):

- ``paper`` (section 6.5): q_d = a + b (1 - e^{-d t^3}) + c (1 - e^{-d t^3}) sin(w t); per-joint
  lists ``a``, ``b``, ``c`` (angle), ``d`` (1/s^3, > 0), ``w`` (rad/s, >= 0);
- ``fourier``: q_di = q0_i + sum_k a_ik sin(k w t) + b_ik cos(k w t); ``w`` (rad/s, > 0, the
  fundamental), ``q0`` (per joint), ``a`` and ``b`` (one list of N coefficients per joint);
- ``quintic``: rest-to-rest quintic segments through ``waypoints`` (one row of joint angles per
  waypoint) at ``times_s`` (strictly increasing, from >= 0);
- ``samples``: ``file``, a CSV of t (s) and one angle per joint per row (a path relative to the
  scenario), interpolated by the clamped cubic spline.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from sfc_verify.errors import InputError
from sfc_verify.scenario.fields import ANGLE_UNITS, check_keys, choice, number, text, vector
from sfc_verify.trajectory import (
    FourierTrajectory,
    PaperTrajectory,
    QuinticTrajectory,
    SampledTrajectory,
)
from sfc_verify.trajectory.base import Trajectory
from sfc_verify.trajectory.samples import read_samples

#: Keys of each kind (all required).
KIND_KEYS = {
    "paper": {"kind", "angle_unit", "a", "b", "c", "d", "w"},
    "fourier": {"kind", "angle_unit", "w", "q0", "a", "b"},
    "quintic": {"kind", "angle_unit", "times_s", "waypoints"},
    "samples": {"kind", "angle_unit", "file"},
}
PAPER_KEYS = KIND_KEYS["paper"]
#: Largest number of harmonics / waypoints accepted (far beyond any excitation trajectory).
MAX_HARMONICS = 1000
MAX_WAYPOINTS = 100_000


def _rows(
    value: Any, rows: int | None, cols: int | None, source: Path, key: str, limit: int
) -> np.ndarray:
    """A list of lists of finite numbers: ``rows`` x ``cols`` (any non-zero count when None)."""
    if not isinstance(value, list) or not value:
        raise InputError(source, key, f"expected a non-empty list of lists, got {value!r}")
    if rows is not None and len(value) != rows:
        raise InputError(source, key, f"expected {rows} rows, got {len(value)}")
    if len(value) > limit:
        raise InputError(source, key, f"more than {limit} rows")
    out = []
    for i, row in enumerate(value):
        v = vector(row, cols, source, f"{key}[{i}]")
        cols = len(v) if cols is None else cols
        out.append(v)
    return np.array(out)


def parse_trajectory(table: dict, source: Path) -> Trajectory:
    """``[trajectory]`` of any kind (see the module docstring)."""
    where = "trajectory"
    if "kind" not in table:
        raise InputError(
            source,
            f"{where}.kind",
            f"required key is missing (supported: {', '.join(repr(k) for k in KIND_KEYS)})",
        )
    kind = choice(table["kind"], tuple(KIND_KEYS), source, f"{where}.kind")
    keys = KIND_KEYS[kind]
    check_keys(table, keys, source, where, keys)
    unit = choice(table["angle_unit"], ANGLE_UNITS, source, f"{where}.angle_unit")
    s = ANGLE_UNITS[unit]
    if kind == "paper":
        n = (
            len(vector(table["a"], None, source, f"{where}.a"))
            if isinstance(table["a"], list)
            else None
        )
        return PaperTrajectory(
            a=vector(table["a"], n, source, f"{where}.a") * s,
            b=vector(table["b"], n, source, f"{where}.b") * s,
            c=vector(table["c"], n, source, f"{where}.c") * s,
            d=vector(table["d"], n, source, f"{where}.d", positive=True),
            w=vector(table["w"], n, source, f"{where}.w", nonneg=True),
        )
    if kind == "fourier":
        q0 = vector(table["q0"], None, source, f"{where}.q0") * s
        n = len(q0)
        a = _rows(table["a"], n, None, source, f"{where}.a", n)
        b = _rows(table["b"], n, a.shape[1], source, f"{where}.b", n)
        if a.shape[1] > MAX_HARMONICS:
            raise InputError(source, f"{where}.a", f"more than {MAX_HARMONICS} harmonics")
        w = number(table["w"], source, f"{where}.w", positive=True)
        return FourierTrajectory(q0, a * s, b * s, w)
    if kind == "quintic":
        times = vector(table["times_s"], None, source, f"{where}.times_s")
        if len(times) < 2:
            raise InputError(source, f"{where}.times_s", "needs at least two times")
        if len(times) > MAX_WAYPOINTS:
            raise InputError(source, f"{where}.times_s", f"more than {MAX_WAYPOINTS} waypoints")
        if times[0] < 0 or not np.all(np.diff(times) > 0):
            raise InputError(
                source, f"{where}.times_s", "must start at >= 0 s and increase strictly"
            )
        wp = _rows(
            table["waypoints"], len(times), None, source, f"{where}.waypoints", MAX_WAYPOINTS
        )
        return QuinticTrajectory(times, wp * s)
    name = text(table["file"], source, f"{where}.file", nonempty=True)
    path = Path(name) if Path(name).is_absolute() else source.parent / name
    try:
        t, q = read_samples(path, s)
    except InputError as exc:
        if exc.source == str(path) and exc.problem.endswith("not found"):
            raise InputError(source, f"{where}.file", f"{str(path)!r} not found") from None
        raise
    return SampledTrajectory(t, q, source=name)
