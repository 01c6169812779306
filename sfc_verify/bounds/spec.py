"""What one constant is, in a form every bound method can read: :class:`ConstantSpec`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from flint import arb

from sfc_verify.bounds.poly.forms import Problem
from sfc_verify.bounds.poly.lift import RobotPolys
from sfc_verify.bounds.poly.trigpoly import TrigPoly, down, up

#: Units of every constant (SI).
UNITS = {
    "lambda_min_M": "kg m^2",
    "lambda_max_M": "kg m^2",
    "k_M": "kg m^2/rad",
    "k_C1": "kg m^2",
    "k_C2": "kg m^2/rad",
    "k_g": "N m/rad",
    "g_max": "N m",
    "qd_dot_max": "rad/s",
    "qd_ddot_max": "rad/s^2",
    "k_h1": "N m s/rad",
    "k_h1_necessary": "N m s/rad",
    "k_h2": "N m",
}
NAMES = tuple(UNITS)
VARIANTS = ("book", "tight")


@dataclass
class ConstantSpec:
    """One robot constant to bound.

    ``problem``: tight constants, a single maximisation (see :mod:`sfc_verify.bounds.poly.forms`);
    ``entries``/``multiplier``: book constants, ``multiplier * max_e sup_q |entry_e(q)|``.
    """

    name: str
    variant: str
    polys: RobotPolys
    problem: Problem | None = None
    entries: list[TrigPoly] | None = None
    multiplier: int = 1
    domain: dict[int, tuple[float, float]] = field(default_factory=dict)
    #: work budget (:class:`sfc_verify.bounds.engine.search.Work`): boxes, outer deadline, client,
    #: progress
    work: Any = None
    #: book entries of n >= 3 arms: at most this many scalar SOS certificates for the entries the
    #: branch and bound leaves above the target (:mod:`sfc_verify.bounds.certificates.sos_book`; 0:
    #: none)
    sos_entries: int = 0

    @property
    def max_boxes(self) -> int:
        return int(self.work.max_boxes) if self.work is not None else 5_000_000

    @property
    def unit(self) -> str:
        return UNITS[self.name]

    @property
    def sense(self) -> str:
        return "min" if self.name == "lambda_min_M" else "max"


def transform_enclosure(transform: str, lo: float, hi: float) -> tuple[float, float]:
    """Map an enclosure [lo, hi] of max f to one of the constant (outward rounded)."""
    if transform == "id":
        return lo, hi
    if transform == "neg":
        return -hi, -lo
    if transform == "sqrt":
        return (down(arb(max(lo, 0.0)).sqrt()) if lo > 0 else 0.0), up(arb(max(hi, 0.0)).sqrt())
    raise ValueError(transform)


def gap_ok_for(transform: str, rel_tol: float):
    """Stopping rule on (lower, upper) of max f so that the constant's relative gap is <=
    rel_tol."""
    if transform == "sqrt":
        return lambda l, u: u <= l or (l > 0 and math.sqrt(l) >= (1 - rel_tol) * math.sqrt(u))
    return lambda l, u: u - l <= rel_tol * max(abs(l), abs(u))


def scale_enclosure(lo: float, hi: float, k: int) -> tuple[float, float]:
    return down(arb(lo) * k), up(arb(hi) * k)
