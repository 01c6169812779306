"""The ``[trajectory]`` section -> a desired trajectory (:mod:`sfc_verify.trajectory`), in rad."""

from __future__ import annotations

from pathlib import Path

from sfc_verify.errors import InputError
from sfc_verify.scenario.fields import ANGLE_UNITS, check_keys, choice, vector
from sfc_verify.trajectory import PaperTrajectory

#: Keys of ``kind = "paper"`` (section 6.5):
#: q_d = a + b (1 - e^{-d t^3}) + c (1 - e^{-d t^3}) sin(w t).
PAPER_KEYS = {"kind", "angle_unit", "a", "b", "c", "d", "w"}


def parse_trajectory(table: dict, source: Path) -> PaperTrajectory:
    """``[trajectory]``: ``kind = "paper"`` with ``angle_unit`` ("deg" or "rad", for a, b, c) and
    the per-joint lists a, b, c (angle unit), d (1/s^3, > 0), w (rad/s, >= 0)."""
    where = "trajectory"
    if "kind" not in table:
        raise InputError(source, f"{where}.kind", "required key is missing (supported: 'paper')")
    choice(table["kind"], ("paper",), source, f"{where}.kind")
    check_keys(table, PAPER_KEYS, source, where, PAPER_KEYS)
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
