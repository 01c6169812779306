"""Check a desired trajectory against the joints' position and velocity limits.

Each check compares a certified enclosure (:meth:`extents` of the trajectory kind) with the limit:
``inside`` when the rigorous end is within it, ``outside`` when the attained end is beyond it (the
trajectory does leave the limits), ``undecided`` when the limit lies inside the enclosure (tighten
the tolerance to decide). Limits that are not given (None, inf) are not checked (``not given``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from sfc_verify.trajectory.base import JointExtent


@dataclass(frozen=True)
class LimitCheck:
    """One joint, one limit: ``quantity`` "position" (rad) or "velocity" (rad/s); ``status`` in
    inside | outside | undecided | not given; ``excess`` >= 0 by how much the attained value passes
    the limit (0 when inside)."""

    joint: str
    quantity: str
    status: str
    limit: tuple[float, float] | float | None
    attained: tuple[float, float] | float
    bound: tuple[float, float] | float
    excess: float
    witness_t: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "joint": self.joint,
            "quantity": self.quantity,
            "status": self.status,
            "limit": self.limit,
            "attained": self.attained,
            "bound": self.bound,
            "excess": self.excess,
            "witness_t_s": self.witness_t,
        }


def check_limits(
    extents: Sequence[JointExtent],
    names: Sequence[str],
    lower: Sequence[float | None],
    upper: Sequence[float | None],
    velocity: Sequence[float],
) -> list[LimitCheck]:
    """Position and velocity checks per joint (rad, rad/s); ``velocity`` inf = not given."""
    out = []
    for e, name, lo, hi, v in zip(extents, names, lower, upper, velocity, strict=True):
        att = (e.q_min.upper, e.q_max.lower)  # attained extremes (inner ends)
        bnd = (e.q_min.lower, e.q_max.upper)  # rigorous extremes (outer ends)
        if lo is None or hi is None:
            out.append(LimitCheck(name, "position", "not given", None, att, bnd, 0.0, 0.0))
        else:
            excess = max(lo - att[0], att[1] - hi, 0.0)
            if bnd[0] >= lo and bnd[1] <= hi:
                status = "inside"
            elif excess > 0:
                status = "outside"
            else:
                status = "undecided"
            wit = e.q_min.witness_t if lo - att[0] >= att[1] - hi else e.q_max.witness_t
            out.append(LimitCheck(name, "position", status, (lo, hi), att, bnd, excess, wit))
        if not math.isfinite(v):
            out.append(
                LimitCheck(
                    name, "velocity", "not given", None, e.speed.lower, e.speed.upper, 0.0, 0.0
                )
            )
            continue
        if e.speed.upper <= v:
            status = "inside"
        elif e.speed.lower > v:
            status = "outside"
        else:
            status = "undecided"
        out.append(
            LimitCheck(
                name,
                "velocity",
                status,
                v,
                e.speed.lower,
                e.speed.upper,
                max(e.speed.lower - v, 0.0),
                e.speed.witness_t,
            )
        )
    return out
