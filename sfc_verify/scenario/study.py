"""Reading and validating study files (schema ``sfc-verify/study/1``) into
:class:`sfc_verify.studies.spec.StudySpec`; see that module for the format."""

from __future__ import annotations

import tomllib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from sfc_verify.errors import InputError
from sfc_verify.scenario.fields import check_keys, choice, number, text
from sfc_verify.studies.spec import (
    DISTRIBUTIONS,
    GRID_DISTRIBUTIONS,
    KINDS,
    MAX_REPLICATES,
    MAX_SAMPLES,
    MC_DISTRIBUTIONS,
    METRICS,
    SAMPLING,
    SCHEMA,
    Compare,
    Parameter,
    StudySpec,
)


def _int(value: Any, source: Path, key: str, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise InputError(source, key, f"expected an integer, got {value!r}")
    if not lo <= value <= hi:
        raise InputError(source, key, f"must be between {lo} and {hi}, got {value}")
    return value


def _bool(value: Any, source: Path, key: str) -> bool:
    if not isinstance(value, bool):
        raise InputError(source, key, f"expected true or false, got {value!r}")
    return value


def _value(v: Any, source: Path, key: str) -> float | list[float]:
    """A value of a ``values`` list: a finite number or a non-empty list of finite numbers."""
    if isinstance(v, list):
        if not v:
            raise InputError(source, key, "an empty list is not a value")
        return [number(x, source, f"{key}[{i}]") for i, x in enumerate(v)]
    return number(v, source, key)


def parse_parameter(key: str, table: Any, kind: str, source: Path) -> Parameter:
    """One entry of ``[parameters]``."""
    where = f"parameters.{key}"
    if not isinstance(key, str) or not key or any(not part for part in key.split(".")):
        raise InputError(
            source, where, "a parameter key is a dotted scenario key such as 'plant.mass_scale'"
        )
    if key.split(".")[0] not in ("controllers", "plant", "simulation"):
        raise InputError(
            source, where, "only [controllers], [plant] and [simulation] keys can be varied"
        )
    if not isinstance(table, dict):
        raise InputError(
            source, where, f"expected a table such as {{uniform = [0.8, 1.2]}}, got {table!r}"
        )
    check_keys(table, {*DISTRIBUTIONS, "relative", "per_element", "axis"}, source, where)
    dists = [d for d in DISTRIBUTIONS if d in table]
    if len(dists) != 1:
        raise InputError(
            source,
            where,
            f"give exactly one of {', '.join(DISTRIBUTIONS)}"
            + (f" (got {', '.join(dists)})" if dists else ""),
        )
    dist = dists[0]
    allowed = GRID_DISTRIBUTIONS if kind == "grid" else MC_DISTRIBUTIONS
    if dist not in allowed:
        raise InputError(
            source,
            f"{where}.{dist}",
            f"not available for kind = {kind!r} (use {', '.join(allowed)})",
        )
    arg = table[dist]
    dk = f"{where}.{dist}"
    args: tuple[Any, ...]
    if dist == "values":
        if not isinstance(arg, list) or not arg:
            raise InputError(source, dk, "expected a non-empty list of values")
        if len(arg) > MAX_SAMPLES:
            raise InputError(source, dk, f"at most {MAX_SAMPLES} values")
        args = tuple(_value(v, source, f"{dk}[{i}]") for i, v in enumerate(arg))
    elif dist in ("linspace", "logspace"):
        if not isinstance(arg, list) or len(arg) != 3:
            raise InputError(source, dk, "expected [first, last, count]")
        lo, hi = number(arg[0], source, f"{dk}[0]"), number(arg[1], source, f"{dk}[1]")
        count = _int(arg[2], source, f"{dk}[2]", 1, MAX_SAMPLES)
        if dist == "logspace" and not (lo > 0 and hi > 0):
            raise InputError(source, dk, "logspace needs positive ends")
        args = (lo, hi, count)
    else:
        if not isinstance(arg, list) or len(arg) != 2:
            raise InputError(
                source, dk, "expected two numbers (or two lists: one number per element)"
            )
        a, b = _value(arg[0], source, f"{dk}[0]"), _value(arg[1], source, f"{dk}[1]")
        la = len(a) if isinstance(a, list) else None
        lb = len(b) if isinstance(b, list) else None
        if la is not None and lb is not None and la != lb:
            raise InputError(source, dk, f"the two lists have {la} and {lb} elements")
        size = la or lb or 1
        A = [a] * size if not isinstance(a, list) else a
        B = [b] * size if not isinstance(b, list) else b
        for x, y in zip(A, B, strict=True):
            if dist == "normal":
                if not y > 0:
                    raise InputError(source, dk, f"the standard deviation must be > 0, got {y:g}")
            elif not x < y:
                raise InputError(source, dk, f"expected lo < hi, got [{x:g}, {y:g}]")
            if dist == "loguniform" and not x > 0:
                raise InputError(source, dk, "loguniform needs lo > 0")
        args = (tuple(a) if isinstance(a, list) else a, tuple(b) if isinstance(b, list) else b)
    axis = None
    if "axis" in table:
        if kind != "grid":
            raise InputError(source, f"{where}.axis", "axis is for kind = 'grid' only")
        axis = text(table["axis"], source, f"{where}.axis", nonempty=True)
    return Parameter(
        key=key,
        distribution=dist,
        args=args,
        relative=_bool(table.get("relative", False), source, f"{where}.relative"),
        per_element=_bool(table.get("per_element", True), source, f"{where}.per_element"),
        axis=axis,
    )


def parse_study(table: Mapping[str, Any], source: Path, controllers: Sequence[str]) -> StudySpec:
    """Validate a study table (the parsed TOML of a study file); ``controllers`` are the known
    controller names."""
    table = dict(table)
    allowed = {
        "schema",
        "name",
        "description",
        "scenario",
        "kind",
        "samples",
        "seed",
        "sampling",
        "controllers",
        "replicates",
        "parameters",
        "compare",
    }
    check_keys(table, allowed, source, "", {"schema", "kind", "parameters"})
    if table["schema"] != SCHEMA:
        raise InputError(source, "schema", f"expected {SCHEMA!r}, got {table['schema']!r}")
    kind = choice(table["kind"], KINDS, source, "kind")
    if kind == "monte_carlo":
        if "samples" not in table:
            raise InputError(source, "samples", "required for kind = 'monte_carlo'")
        samples = _int(table["samples"], source, "samples", 1, MAX_SAMPLES)
    elif "samples" in table:
        raise InputError(source, "samples", "a grid has as many samples as grid points; remove it")
    else:
        samples = 0
    if kind == "grid" and "sampling" in table:
        raise InputError(source, "sampling", "for kind = 'monte_carlo' only")
    seed = _int(table.get("seed", 0), source, "seed", 0, 2**63 - 1)
    sampling = choice(table.get("sampling", "random"), SAMPLING, source, "sampling")
    ctrl_raw = table.get("controllers", list(controllers))
    if not isinstance(ctrl_raw, list) or not ctrl_raw:
        raise InputError(source, "controllers", "expected a non-empty list of controller names")
    ctrls = tuple(
        choice(c, controllers, source, f"controllers[{i}]") for i, c in enumerate(ctrl_raw)
    )
    if len(set(ctrls)) != len(ctrls):
        raise InputError(source, "controllers", "a controller is listed twice")
    replicates = _int(table.get("replicates", 1), source, "replicates", 1, MAX_REPLICATES)
    params_t = table["parameters"]
    if not isinstance(params_t, dict) or not params_t:
        raise InputError(source, "parameters", "expected a table with at least one parameter")
    params = tuple(parse_parameter(k, v, kind, source) for k, v in params_t.items())
    if kind == "grid":
        axes = StudySpec(
            source, "", "", kind, 0, seed, sampling, ctrls, replicates, params, None
        ).grid_axes()
        count = 1
        for ax in axes:
            lengths = {len(p.grid_values()) for p in ax}
            if len(lengths) != 1:
                raise InputError(
                    source,
                    f"parameters.{ax[0].key}.axis",
                    f"the parameters of axis {ax[0].axis!r} have value lists of different lengths",
                )
            count *= lengths.pop()
        if count > MAX_SAMPLES:
            raise InputError(
                source, "parameters", f"the grid has {count} points; at most {MAX_SAMPLES}"
            )
        samples = count
    if samples * replicates * len(ctrls) > 10 * MAX_SAMPLES:
        raise InputError(
            source,
            "replicates",
            f"{samples} samples x {replicates} replicates x {len(ctrls)} controllers is more than "
            f"{10 * MAX_SAMPLES} runs",
        )
    compare = None
    if "compare" in table:
        c = table["compare"]
        check_keys(c, {"better", "than", "metric"}, source, "compare", {"better", "than"})
        compare = Compare(
            better=choice(c["better"], ctrls, source, "compare.better"),
            than=choice(c["than"], ctrls, source, "compare.than"),
            metric=choice(c.get("metric", "steady"), METRICS, source, "compare.metric"),
        )
        if compare.better == compare.than:
            raise InputError(source, "compare.than", "compare two different controllers")
    scenario = None
    if "scenario" in table:
        scenario = text(table["scenario"], source, "scenario", nonempty=True)
    name = text(table.get("name", source.stem), source, "name", nonempty=True)
    description = text(table.get("description", ""), source, "description")
    if any(ch in name for ch in "\n\r"):
        raise InputError(source, "name", "must be one line")
    return StudySpec(
        source=source,
        name=name,
        description=description,
        kind=kind,
        samples=samples,
        seed=seed,
        sampling=sampling,
        controllers=ctrls,
        replicates=replicates,
        parameters=params,
        scenario=scenario,
        compare=compare,
        raw=table,
    )


def read_study(path: str | Path, controllers: Sequence[str]) -> StudySpec:
    """Read and validate a study file (TOML)."""
    src = Path(path)
    if not src.is_file():
        raise InputError(src, "", "study file not found" if not src.exists() else "not a file")
    try:
        with src.open("rb") as fh:
            table = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(src, "", f"not valid TOML: {exc}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(src, "", f"cannot be read: {exc}") from None
    return parse_study(table, src, controllers)
