"""The ``[sfc]`` scenario section -> :class:`~sfc_verify.fuzzy.spec.SFCSpec` (units converted here,
once: everything in the spec is SI and radians).

Layout::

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
from collections.abc import Sequence
from itertools import pairwise
from typing import Any

import numpy as np

from sfc_verify.errors import InputError
from sfc_verify.fuzzy.spec import Membership, SFCInput, SFCJoint, SFCSpec, five_sets
from sfc_verify.scenario.fields import choice

#: Units accepted for each quantity and their factor to SI/radians.
ERROR_UNITS = {"rad": 1.0, "deg": math.pi / 180.0}
RATE_UNITS = {"rad/s": 1.0, "deg/s": math.pi / 180.0}
OUTPUT_UNITS = {"N m": 1.0, "N*m": 1.0, "Nm": 1.0}
INFERENCES = ("product", "minimum")
DEFUZZIFICATIONS = ("centre_average",)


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


def _outputs(
    jt: dict, source: Any, where: str, scale: float
) -> tuple[tuple[tuple[str, float], ...], tuple[float, ...] | None]:
    """(ordered output singletons in N m, the five-set form's (Y0, Y1, Y2) or None)."""
    if "output" in jt:
        yv = jt["output"]
        if not isinstance(yv, list) or len(yv) != 3:
            raise InputError(
                source, f"{where}.output", f"expected 3 numbers [Y0, Y1, Y2], got {yv!r}"
            )
        y = tuple(_num(v, source, f"{where}.output[{k}]") * scale for k, v in enumerate(yv))
        outputs: tuple[tuple[str, float], ...] = (
            ("NB", -y[2]),
            ("NS", -y[1]),
            ("Z", y[0]),
            ("PS", y[1]),
            ("PB", y[2]),
        )
    else:
        y = None
        ot = jt["outputs"]
        if not isinstance(ot, dict) or not ot:
            raise InputError(source, f"{where}.outputs", "expected a table NAME = singleton value")
        outputs = tuple(
            (str(k), _num(v, source, f"{where}.outputs.{k}") * scale) for k, v in ot.items()
        )
    okey = f"{where}.output" if "output" in jt else f"{where}.outputs"
    if not math.isfinite(2.0 * max(abs(v) for _, v in outputs)):
        raise InputError(
            source,
            okey,
            "singletons too large for double precision (their differences overflow)",
        )
    return outputs, y


def _joint(
    i: int,
    jt: dict,
    table: dict,
    source: Any,
    scales: tuple[float, float, float],
    inference: str,
    defuzz: str,
) -> SFCJoint:
    """``[[sfc.joints]]`` entry ``i`` (``scales``: error, rate and output unit factors to SI)."""
    where = f"sfc.joints[{i}]"
    unknown = sorted(set(jt) - _JOINT_KEYS)
    if unknown:
        raise InputError(
            source,
            f"{where}.{unknown[0]}",
            f"unknown key (allowed: {', '.join(sorted(_JOINT_KEYS))})",
        )
    for form in (
        ("error_partition", "error_sets"),
        ("rate_partition", "rate_sets"),
        ("output", "outputs"),
    ):
        if (form[0] in jt) == (form[1] in jt):
            raise InputError(
                source, f"{where}.{form[0]}", f"give exactly one of {form[0]} / {form[1]}"
            )
    p1, err_sets = _input_sets(jt, "error", source, where, scales[0])
    p2, rate_sets = _input_sets(jt, "rate", source, where, scales[1])
    outputs, y = _outputs(jt, source, where, scales[2])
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
    partition = None
    if p1 is not None and p2 is not None and y is not None:
        partition = (p1, p2, y)
    return SFCJoint(
        index=i,
        error=err,
        rate=rate,
        outputs=outputs,
        rules=rules,
        inference=inference,
        defuzzification=defuzz,
        partition=partition,
    )


def parse_sfc(table: dict, n_joints: int, source: Any) -> SFCSpec:
    """Parse and validate the ``[sfc]`` section (raw TOML table) for a robot with ``n_joints``
    joints.

    Raises:
        InputError: unknown/missing keys, wrong types, bad partitions, unknown set names, or sets
            that leave part of the real line uncovered. Guideline violations are *not* errors here:
            see :mod:`sfc_verify.fuzzy.guidelines`.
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
    joints = tuple(
        _joint(i, jt, table, source, (es, rs, os_), inference, defuzz)
        for i, jt in enumerate(joints_raw)
    )
    return SFCSpec(joints=joints, source=str(source), units={"error": eu, "rate": ru, "output": ou})
