"""The sectorial fuzzy controller (SFC) of ref. [10]: its specification as typed data.

Per joint i the SFC maps the position error x1 = q~_i (rad) and the velocity error x2 = dq~_i
(rad/s) to a torque phi_i(x1, x2) (N m), section 3 of Pizarro-Lerma et al. (2025), Tables 2-4:

    phi = sum_{l1,l2} mu_l1(x1) mu_l2(x2) y_l1l2 / sum_{l1,l2} mu_l1(x1) mu_l2(x2)

(singleton fuzzifier, product inference, centre-average defuzzification; ``inference = "minimum"``
replaces the product by min and is accepted only so that the guideline checker can reject it).
Evaluation: :mod:`sfc_verify.fuzzy.evaluate`; the ``[sfc]`` scenario section is parsed by
:mod:`sfc_verify.scenario.sfc`.

Every input membership is piecewise linear and constant beyond its first and last breakpoint, so it
is defined on the whole real line. The five-set partition form (:func:`five_sets`, for
P0 <= P1 < P2 < P3, mirrored for x < 0): Z = 1 on [-P0, P0], 0 beyond +-P1 (a triangle when P0 = 0);
PS = 0 at P0, 1 on [P1, P2], 0 from P3; PB = 0 up to P2, 1 from P3 on.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Any

import numpy as np

#: The paper's rule table (Table 2): rows error rate NB..PB, columns error NB..PB.
PAPER_RULES = (
    ("NB", "NB", "NS", "Z", "Z"),
    ("NB", "NB", "NS", "Z", "Z"),
    ("NS", "NS", "Z", "PS", "PS"),
    ("Z", "Z", "PS", "PB", "PB"),
    ("Z", "Z", "PS", "PB", "PB"),
)


@dataclass(frozen=True)
class Membership:
    """A piecewise-linear membership function, constant beyond its end breakpoints (at least two).

    Attributes:
        name: set name (e.g. ``"PS"``).
        x: breakpoints, strictly increasing, SI (rad or rad/s).
        mu: membership values at the breakpoints, in [0, 1].
    """

    name: str
    x: tuple[float, ...]
    mu: tuple[float, ...]

    def slopes(self) -> tuple[float, ...]:
        """Slope on each segment [x_k, x_k+1] (1/rad or s/rad)."""
        return tuple(
            (self.mu[k + 1] - self.mu[k]) / (self.x[k + 1] - self.x[k])
            for k in range(len(self.x) - 1)
        )

    def __call__(self, x: Any) -> Any:
        """NumPy evaluation (vectorised)."""
        return membership(self, x, NUMPY_OPS)


@dataclass(frozen=True)
class SFCInput:
    """One input of the SFC: its ordered sets (most negative first) and SI unit."""

    name: str
    unit: str
    sets: tuple[Membership, ...]

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.sets)

    def breakpoints(self) -> np.ndarray:
        """All breakpoints of all sets, 0 and their mirror images, sorted and unique (SI)."""
        pts = {0.0}
        for s in self.sets:
            pts.update(s.x)
            pts.update(-v for v in s.x)
        return np.array(sorted(pts))


@dataclass(frozen=True)
class SFCJoint:
    """The SFC of one joint.

    Attributes:
        index: joint index (0-based).
        error: input x1 = q~ (rad).
        rate: input x2 = dq~ (rad/s).
        outputs: ordered (name, singleton value in N m) pairs, most negative first.
        rules: rule table by output-set name; rows follow ``rate.sets``, columns ``error.sets``.
        inference: "product" or "minimum".
        defuzzification: "centre_average".
        partition: the five-set form's (P1 in rad, P2 in rad/s, Y in N m) when given that way, else
            None.
    """

    index: int
    error: SFCInput
    rate: SFCInput
    outputs: tuple[tuple[str, float], ...]
    rules: tuple[tuple[str, ...], ...]
    inference: str = "product"
    defuzzification: str = "centre_average"
    partition: tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]] | None = None

    @property
    def output_values(self) -> dict[str, float]:
        return dict(self.outputs)

    @property
    def consequents(self) -> np.ndarray:
        """Rule consequents y[l2, l1] in N m (rows: rate sets, columns: error sets)."""
        v = self.output_values
        return np.array([[v[name] for name in row] for row in self.rules], dtype=float)


@dataclass(frozen=True)
class SFCSpec:
    """The SFC of every joint, with the user's units (for reports)."""

    joints: tuple[SFCJoint, ...]
    source: str = "<input>"
    units: dict[str, str] = field(default_factory=dict, hash=False)

    @property
    def n(self) -> int:
        return len(self.joints)


# The one membership definition. ``ops`` supplies fmin/fmax; everything else is arithmetic, so the
# same sequence of floating-point operations runs in NumPy and in CasADi.

#: fmin/fmax of the NumPy backend (CasADi's: :func:`casadi_ops`).
NUMPY_OPS = SimpleNamespace(fmin=np.minimum, fmax=np.maximum)


def casadi_ops() -> SimpleNamespace:
    import casadi

    return SimpleNamespace(fmin=casadi.fmin, fmax=casadi.fmax)


def membership(m: Membership, x: Any, ops: SimpleNamespace) -> Any:
    """mu(x) = sum_k mu_k hat_k(x) with the tent basis hat_k of the breakpoints (shoulders at the
    ends).

    hat_k(x) = max(0, min((x - x_k-1)/(x_k - x_k-1), (x_k+1 - x)/(x_k+1 - x_k))), so at a breakpoint
    x_j hat_j = 1 and every other hat is 0 exactly: memberships, hence phi(0, 0) = 0, are exact
    there.
    """
    xs, mus = m.x, m.mu
    n = len(xs)
    out: Any = 0.0
    for k in range(n):
        if mus[k] == 0.0:
            continue
        if k == 0:
            hat = ops.fmin(ops.fmax((xs[1] - x) / (xs[1] - xs[0]), 0.0), 1.0)
        elif k == n - 1:
            hat = ops.fmin(ops.fmax((x - xs[k - 1]) / (xs[k] - xs[k - 1]), 0.0), 1.0)
        else:
            hat = ops.fmax(
                ops.fmin(
                    (x - xs[k - 1]) / (xs[k] - xs[k - 1]), (xs[k + 1] - x) / (xs[k + 1] - xs[k])
                ),
                0.0,
            )
        out = out + (hat if mus[k] == 1.0 else mus[k] * hat)
    return out


def five_sets(p: Sequence[float]) -> tuple[Membership, ...]:
    """NB, NS, Z, PS, PB of the partition form from P0..P3 (SI), mirrored for negative values."""
    p0, p1, p2, p3 = (float(v) for v in p)
    z_x: tuple[float, ...]
    z_mu: tuple[float, ...]
    if p0 == 0.0:
        z_x, z_mu = (-p1, 0.0, p1), (0.0, 1.0, 0.0)
    else:
        z_x, z_mu = (-p1, -p0, p0, p1), (0.0, 1.0, 1.0, 0.0)
    return (
        Membership("NB", (-p3, -p2), (1.0, 0.0)),
        Membership("NS", (-p3, -p2, -p1, 0.0 - p0), (0.0, 1.0, 1.0, 0.0)),
        Membership("Z", z_x, z_mu),
        Membership("PS", (p0, p1, p2, p3), (0.0, 1.0, 1.0, 0.0)),
        Membership("PB", (p2, p3), (0.0, 1.0)),
    )
