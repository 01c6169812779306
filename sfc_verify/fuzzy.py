"""The sectorial fuzzy controller (SFC) of ref. [10], one definition for NumPy and CasADi.

Per joint i the SFC maps the position error x1 = q~_i (rad) and the velocity error x2 = dq~_i
(rad/s) to a torque phi_i(x1, x2) (N m), section 3 of Pizarro-Lerma et al. (2025), Tables 2-4:

    phi = sum_{l1,l2} mu_l1(x1) mu_l2(x2) y_l1l2 / sum_{l1,l2} mu_l1(x1) mu_l2(x2)

(singleton fuzzifier, product inference, centre-average defuzzification; ``inference = "minimum"``
replaces the product by min and is accepted only so that the guideline checker can reject it).

Every input membership is piecewise linear and constant beyond its first and last breakpoint, so it
is defined on the whole real line; :func:`parse_sfc` rejects memberships whose sum vanishes
anywhere, so the centre average never divides by zero.

Scenario layout (``[sfc]``; units converted once here, everything inside is SI and radians)::

    [sfc]
    error_unit = "deg"            # "deg" or "rad"        (x1 breakpoints)
    rate_unit = "deg/s"           # "deg/s" or "rad/s"    (x2 breakpoints)
    output_unit = "N m"           # output singletons
    inference = "product"         # or "minimum"
    defuzzification = "centre_average"
    rules = [[...], ...]          # rows: error-rate sets (top to bottom), columns: error sets
                                  # (left to right); entries are output set names
    [[sfc.joints]]                # one per robot joint, in joint order
    error_partition = [P10, P11, P12, P13]   # the paper's five-set form (Tables 3-4)
    rate_partition = [P20, P21, P22, P23]
    output = [Y0, Y1, Y2]                    # singletons Z = Y0, PS/NS = +-Y1, PB/NB = +-Y2

A joint may instead give explicit sets, ``error_sets = {NB = [[x, mu], ...], ...}`` (and
``rate_sets``, ``outputs = {NB = y, ...}``), listed from the most negative to the most positive, and
may override ``rules``. The five-set partition form builds (for P0 <= P1 < P2 < P3, mirrored for x <
0): Z = 1 on [-P0, P0], 0 beyond +-P1 (a triangle when P0 = 0); PS = 0 at P0, 1 on [P1, P2], 0 from
P3; PB = 0 up to P2, 1 from P3 on.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from itertools import pairwise
from types import SimpleNamespace
from typing import Any

import numpy as np

from sfc_verify.errors import InputError
from sfc_verify.scenario import choice

#: Units accepted for each quantity and their factor to SI/radians.
ERROR_UNITS = {"rad": 1.0, "deg": math.pi / 180.0}
RATE_UNITS = {"rad/s": 1.0, "deg/s": math.pi / 180.0}
OUTPUT_UNITS = {"N m": 1.0, "N*m": 1.0, "Nm": 1.0}
INFERENCES = ("product", "minimum")
DEFUZZIFICATIONS = ("centre_average",)
#: Set names of the five-set partition form, most negative first.
FIVE_SETS = ("NB", "NS", "Z", "PS", "PB")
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
        return _membership(self, x, _NUMPY_OPS)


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


# --------------------------------------------------------------------------------------------------
# The one evaluation definition. ``ops`` supplies fmin/fmax; everything else is arithmetic, so the
# same sequence of floating-point operations runs in NumPy and in CasADi.

_NUMPY_OPS = SimpleNamespace(fmin=np.minimum, fmax=np.maximum)


def _casadi_ops() -> SimpleNamespace:
    import casadi

    return SimpleNamespace(fmin=casadi.fmin, fmax=casadi.fmax)


def _membership(m: Membership, x: Any, ops: SimpleNamespace) -> Any:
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


def _phi(joint: SFCJoint, e: Any, de: Any, ops: SimpleNamespace) -> Any:
    mu1 = [_membership(m, e, ops) for m in joint.error.sets]
    mu2 = [_membership(m, de, ops) for m in joint.rate.sets]
    y = joint.consequents
    num: Any = 0.0
    den: Any = 0.0
    for r, m2 in enumerate(mu2):
        for c, m1 in enumerate(mu1):
            w = m1 * m2 if joint.inference == "product" else ops.fmin(m1, m2)
            num = num + w * float(y[r, c])
            den = den + w
    return num / den


def phi(joint: SFCJoint, e: Any, de: Any) -> np.ndarray:
    """SFC output phi_i(q~, dq~) in N m; e in rad, de in rad/s (NumPy, broadcast).

    Float64 unless an argument has a wider float type (np.longdouble evaluates the same function
    with less rounding, which the tests use to check tightness where phi(q~) - phi(0) cancels).
    """
    dt = np.result_type(np.asarray(e).dtype, np.asarray(de).dtype, np.float64)
    e = np.asarray(e, dtype=dt)
    de = np.asarray(de, dtype=dt)
    return np.asarray(_phi(joint, e, de, _NUMPY_OPS), dtype=dt) + np.zeros(
        np.broadcast(e, de).shape, dtype=dt
    )


def phi_casadi(joint: SFCJoint, e: Any, de: Any) -> Any:
    """The same phi_i as a CasADi expression of SX/MX scalars e (rad) and de (rad/s); N m."""
    return _phi(joint, e, de, _casadi_ops())


def phi_vector(
    spec: SFCSpec, e: Sequence[Any], de: Sequence[Any], backend: str = "numpy"
) -> list[Any]:
    """Phi(q~, dq~) = [phi_1(q~_1, dq~_1), ..., phi_n(q~_n, dq~_n)] (backend "numpy" or "casadi")."""
    f: Callable = phi if backend == "numpy" else phi_casadi
    return [f(j, e[i], de[i]) for i, j in enumerate(spec.joints)]


# --------------------------------------------------------------------------------------------------
# Parsing.


def _num(value: Any, source: Any, key: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(source, key, f"expected a number, got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise InputError(source, key, f"{value!r} is not a finite number")
    return x


def _unit(table: dict, key: str, allowed: dict[str, float], source: Any) -> tuple[str, float]:
    if key not in table:
        raise InputError(
            source, f"sfc.{key}", f"required key is missing (one of {sorted(allowed)})"
        )
    u = choice(table[key], sorted(allowed), source, f"sfc.{key}")
    return u, allowed[u]


def _partition(value: Any, source: Any, key: str, scale: float) -> tuple[float, ...]:
    if not isinstance(value, list) or len(value) != 4:
        raise InputError(source, key, f"expected 4 numbers [P0, P1, P2, P3], got {value!r}")
    p = [_num(v, source, f"{key}[{k}]") for k, v in enumerate(value)]
    if not (0.0 <= p[0] and p[0] < p[1] < p[2] < p[3]):
        raise InputError(source, key, f"need 0 <= P0 < P1 < P2 < P3, got {p}")
    si = tuple(v * scale for v in p)
    _check_resolvable(
        (-si[3], -si[2], -si[1], si[1], si[2], si[3]) + ((si[0],) if si[0] > 0 else ()), source, key
    )
    return si


def _check_resolvable(xs: Sequence[float], source: Any, key: str) -> None:
    """Breakpoints (SI) whose spacing or span overflows double precision make every slope, hence
    rho, zeta and alpha, infinite or NaN: an InputError instead of silently non-finite constants."""
    with np.errstate(over="ignore", divide="ignore"):
        gaps = np.diff(np.asarray(xs, dtype=float))
        bad = (
            (len(xs) > 1 and not np.all(np.isfinite(1.0 / gaps)))
            or not np.isfinite(xs[-1] - xs[0])
            or not np.isfinite(xs[-1] + xs[0])
        )
    if bad:
        raise InputError(
            source,
            key,
            f"breakpoints {list(xs)} (SI) are too close together or too large for "
            "double precision (a membership slope overflows)",
        )


def five_sets(p: Sequence[float]) -> tuple[Membership, ...]:
    """NB, NS, Z, PS, PB of the partition form from P0..P3 (SI), mirrored for negative values."""
    p0, p1, p2, p3 = (float(v) for v in p)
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


def _explicit_sets(value: Any, source: Any, key: str, scale: float) -> tuple[Membership, ...]:
    if not isinstance(value, dict) or not value:
        raise InputError(source, key, "expected a table of sets: NAME = [[x, mu], ...]")
    sets = []
    for name, pts in value.items():
        k = f"{key}.{name}"
        if (
            not isinstance(pts, list)
            or not pts
            or not all(isinstance(p, list) and len(p) == 2 for p in pts)
        ):
            raise InputError(source, k, "expected a non-empty list of [x, mu] pairs")
        xs = [_num(p[0], source, f"{k}[{i}][0]") * scale for i, p in enumerate(pts)]
        mus = [_num(p[1], source, f"{k}[{i}][1]") for i, p in enumerate(pts)]
        if any(b <= a for a, b in pairwise(xs)):
            raise InputError(source, k, "breakpoints x must be strictly increasing")
        if any(not 0.0 <= m <= 1.0 for m in mus):
            raise InputError(source, k, "membership values must lie in [0, 1]")
        _check_resolvable(xs, source, k)
        if len(xs) == 1:  # a constant membership
            xs, mus = [xs[0], xs[0] + 1.0], [mus[0], mus[0]]
        sets.append(Membership(str(name), tuple(xs), tuple(mus)))
    return tuple(sets)


def _check_coverage(inp: SFCInput, source: Any, key: str) -> None:
    """The memberships' sum is piecewise linear: positive everywhere iff positive at every
    breakpoint."""
    pts = inp.breakpoints()
    total = sum(m(pts) for m in inp.sets)
    if np.min(total) <= 0.0:
        x = float(pts[int(np.argmin(total))])
        raise InputError(
            source, key, f"no set covers x = {x:.6g} (SI): the centre average would divide by zero"
        )


def _rules(
    value: Any,
    source: Any,
    key: str,
    rows: tuple[str, ...],
    cols: tuple[str, ...],
    outputs: dict[str, float],
) -> tuple[tuple[str, ...], ...]:
    if not isinstance(value, list) or len(value) != len(rows):
        raise InputError(
            source, key, f"expected {len(rows)} rows (error-rate sets {', '.join(rows)})"
        )
    out = []
    for r, row in enumerate(value):
        if not isinstance(row, list) or len(row) != len(cols):
            raise InputError(
                source,
                f"{key}[{r}]",
                f"expected {len(cols)} entries (error sets {', '.join(cols)})",
            )
        for c, name in enumerate(row):
            if not isinstance(name, str) or name not in outputs:
                raise InputError(
                    source,
                    f"{key}[{r}][{c}]",
                    f"{name!r} is not an output set ({', '.join(outputs)})",
                )
        out.append(tuple(row))
    return tuple(out)


_SPEC_KEYS = {
    "error_unit",
    "rate_unit",
    "output_unit",
    "inference",
    "defuzzification",
    "rules",
    "joints",
}
_JOINT_KEYS = {
    "error_partition",
    "rate_partition",
    "output",
    "error_sets",
    "rate_sets",
    "outputs",
    "rules",
}


def _input_sets(
    jt: dict, name: str, source: Any, where: str, scale: float
) -> tuple[tuple[float, ...] | None, tuple[Membership, ...]]:
    """(partition or None, memberships) of input ``name`` ("error"/"rate") from ``<name>_partition``
    (the five-set form) or ``<name>_sets`` (explicit), in SI (``scale`` converts the user's unit).
    """
    if f"{name}_partition" in jt:
        p = _partition(jt[f"{name}_partition"], source, f"{where}.{name}_partition", scale)
        return p, five_sets(p)
    return None, _explicit_sets(jt[f"{name}_sets"], source, f"{where}.{name}_sets", scale)


def parse_sfc(table: dict, n_joints: int, source: Any) -> SFCSpec:
    """Parse and validate the ``[sfc]`` section (raw TOML table) for a robot with ``n_joints``
    joints.

    Raises:
        InputError: unknown/missing keys, wrong types, bad partitions, unknown set names, or sets
            that leave part of the real line uncovered. Guideline violations are *not* errors here:
            see :mod:`sfc_verify.fuzzy_guidelines`.
    """
    if not isinstance(table, dict) or not table:
        raise InputError(source, "sfc", "the [sfc] section is missing or empty")
    unknown = sorted(set(table) - _SPEC_KEYS)
    if unknown:
        raise InputError(
            source, f"sfc.{unknown[0]}", f"unknown key (allowed: {', '.join(sorted(_SPEC_KEYS))})"
        )
    eu, es = _unit(table, "error_unit", ERROR_UNITS, source)
    ru, rs = _unit(table, "rate_unit", RATE_UNITS, source)
    ou, os_ = _unit(table, "output_unit", OUTPUT_UNITS, source)
    inference = choice(table.get("inference", "product"), INFERENCES, source, "sfc.inference")
    defuzz = choice(
        table.get("defuzzification", "centre_average"),
        DEFUZZIFICATIONS,
        source,
        "sfc.defuzzification",
    )
    joints_raw = table.get("joints")
    if not isinstance(joints_raw, list) or not all(isinstance(j, dict) for j in joints_raw):
        raise InputError(
            source, "sfc.joints", "expected an array of tables [[sfc.joints]], one per joint"
        )
    if len(joints_raw) != n_joints:
        raise InputError(
            source,
            "sfc.joints",
            f"expected {n_joints} joints (one per robot joint), got {len(joints_raw)}",
        )
    joints = []
    for i, jt in enumerate(joints_raw):
        where = f"sfc.joints[{i}]"
        unknown = sorted(set(jt) - _JOINT_KEYS)
        if unknown:
            raise InputError(
                source,
                f"{where}.{unknown[0]}",
                f"unknown key (allowed: {', '.join(sorted(_JOINT_KEYS))})",
            )
        partition = None
        for form in (
            ("error_partition", "error_sets"),
            ("rate_partition", "rate_sets"),
            ("output", "outputs"),
        ):
            if (form[0] in jt) == (form[1] in jt):
                raise InputError(
                    source, f"{where}.{form[0]}", f"give exactly one of {form[0]} / {form[1]}"
                )
        p1, err_sets = _input_sets(jt, "error", source, where, es)
        p2, rate_sets = _input_sets(jt, "rate", source, where, rs)
        if "output" in jt:
            yv = jt["output"]
            if not isinstance(yv, list) or len(yv) != 3:
                raise InputError(
                    source, f"{where}.output", f"expected 3 numbers [Y0, Y1, Y2], got {yv!r}"
                )
            y = tuple(_num(v, source, f"{where}.output[{k}]") * os_ for k, v in enumerate(yv))
            outputs = (("NB", -y[2]), ("NS", -y[1]), ("Z", y[0]), ("PS", y[1]), ("PB", y[2]))
        else:
            y = None
            ot = jt["outputs"]
            if not isinstance(ot, dict) or not ot:
                raise InputError(
                    source, f"{where}.outputs", "expected a table NAME = singleton value"
                )
            outputs = tuple(
                (str(k), _num(v, source, f"{where}.outputs.{k}") * os_) for k, v in ot.items()
            )
        okey = f"{where}.output" if "output" in jt else f"{where}.outputs"
        if not math.isfinite(2.0 * max(abs(v) for _, v in outputs)):
            raise InputError(
                source,
                okey,
                "singletons too large for double precision (their differences overflow)",
            )
        err = SFCInput("error", "rad", err_sets)
        rate = SFCInput("rate", "rad/s", rate_sets)
        _check_coverage(err, source, f"{where}.error")
        _check_coverage(rate, source, f"{where}.rate")
        rules_raw = jt.get("rules", table.get("rules"))
        if rules_raw is None:
            raise InputError(
                source, f"{where}.rules", "no rule table (give sfc.rules or a per-joint rules)"
            )
        rkey = f"{where}.rules" if "rules" in jt else "sfc.rules"
        rules = _rules(rules_raw, source, rkey, rate.names, err.names, dict(outputs))
        if p1 is not None and p2 is not None and y is not None:
            partition = (p1, p2, y)
        joints.append(
            SFCJoint(
                index=i,
                error=err,
                rate=rate,
                outputs=outputs,
                rules=rules,
                inference=inference,
                defuzzification=defuzz,
                partition=partition,
            )
        )
    return SFCSpec(
        joints=tuple(joints), source=str(source), units={"error": eu, "rate": ru, "output": ou}
    )


def load_sfc(scenario: Any) -> SFCSpec:
    """The SFC of a loaded :class:`~sfc_verify.scenario.Scenario` (one joint per trajectory joint)."""
    return parse_sfc(scenario.section("sfc"), scenario.trajectory.n, scenario.path)
