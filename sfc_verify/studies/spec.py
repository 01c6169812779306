"""A parameter study (schema ``sfc-verify/study/1``): what varies, how, and which controllers run.

A study names *dotted scenario keys* (``"plant.mass_scale"``, ``"controllers.sfc_nn.gamma_per_s"``)
and, for each, a distribution (Monte Carlo) or a list of values (grid). Values are in the units of
the scenario key (its name says which). The study does not know the scenario: the shape of a key
(scalar, per joint) and its nominal value come from the scenario when the samples are drawn
(:mod:`sfc_verify.studies.sampling`).

```toml
schema = "sfc-verify/study/1"
kind = "monte_carlo"              # or "grid" (every combination of `values`)
samples = 64                      # monte_carlo only
seed = 1
controllers = ["sfc-ff"]          # default: all three
[parameters]
"plant.mass_scale" = {uniform = [0.8, 1.2]}
"plant.coulomb_positive_N_m" = {uniform = [0.5, 1.5], relative = true}
"controllers.sfc_nn.gamma_per_s" = {values = [0.2, 0.4, 0.8]}
```

Distributions (one per parameter): ``uniform = [lo, hi]``, ``loguniform = [lo, hi]`` (lo > 0),
``normal = [mean, sd]``, ``values = [v1, v2, ...]`` (Monte Carlo: each drawn with equal
probability; grid: the axis), and for grids ``linspace = [lo, hi, count]``, ``logspace = [lo, hi,
count]`` (both ends included). Options: ``relative = true`` (the value multiplies the scenario's
nominal value, element by element), ``per_element = false`` (one draw for every element of a
per-joint key instead of one draw per element), ``axis = "NAME"`` (grid: parameters with the same
axis name move together, zipped, instead of forming a product; their value lists must have the
same length). A value in ``values`` may be a number (every element of a per-joint key) or a list
(one number per element).
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from sfc_verify.errors import InputError
from sfc_verify.scenario.fields import check_keys, choice, number, text

SCHEMA = "sfc-verify/study/1"
KINDS = ("monte_carlo", "grid")
SAMPLING = ("random", "latin_hypercube")
DISTRIBUTIONS = ("uniform", "loguniform", "normal", "values", "linspace", "logspace")
GRID_DISTRIBUTIONS = ("values", "linspace", "logspace")
MC_DISTRIBUTIONS = ("uniform", "loguniform", "normal", "values")
#: Largest number of samples (Monte Carlo) or grid points a study may ask for.
MAX_SAMPLES = 100_000
#: Largest number of replicates (runs per sample with shifted initial states).
MAX_REPLICATES = 100
#: Initial-state shift between replicates: q_1(0) + k * REPLICATE_SHIFT_RAD, k = 0..replicates-1
#: (the same perturbation as ``simulate``'s RMS spread).
REPLICATE_SHIFT_RAD = 1e-9
METRICS = ("steady", "total")


@dataclass(frozen=True)
class Parameter:
    """One varied scenario key."""

    key: str  #: dotted scenario key, e.g. "plant.mass_scale"
    distribution: str  #: one of DISTRIBUTIONS
    args: tuple[Any, ...]  #: (lo, hi), (mean, sd), the values, or (lo, hi, count)
    relative: bool = False  #: the value multiplies the scenario's nominal value
    per_element: bool = True  #: one draw per element of a per-joint key
    axis: str | None = None  #: grid: zipped axis name (None: its own axis)

    def grid_values(self) -> list[Any]:
        """The values of a grid axis (``values``, ``linspace`` or ``logspace``)."""
        if self.distribution == "values":
            return list(self.args)
        lo, hi, count = self.args
        if self.distribution == "linspace":
            return [float(x) for x in np.linspace(lo, hi, count)]
        return [float(x) for x in np.geomspace(lo, hi, count)]

    def describe(self) -> str:
        """A short human-readable form, e.g. "uniform [0.8, 1.2] x nominal"."""
        if self.distribution in ("values",):
            body = "values " + ", ".join(_fmt(v) for v in self.args)
        elif self.distribution in ("linspace", "logspace"):
            lo, hi, count = self.args
            body = f"{self.distribution} {_fmt(lo)} .. {_fmt(hi)}, {count} values"
        else:
            body = f"{self.distribution} [{_fmt(self.args[0])}, {_fmt(self.args[1])}]"
        if self.relative:
            body += " x nominal"
        if not self.per_element:
            body += " (one draw for all elements)"
        if self.axis:
            body += f" (axis {self.axis!r})"
        return body


@dataclass(frozen=True)
class Compare:
    """The study's question: where does ``better`` have a smaller RMS error than ``than`` on every
    joint (metric "steady" or "total")?"""

    better: str
    than: str
    metric: str = "steady"


@dataclass(frozen=True)
class StudySpec:
    """A parsed study file."""

    source: Path
    name: str
    description: str
    kind: str  #: "monte_carlo" or "grid"
    samples: int  #: Monte Carlo samples (grid: the number of grid points)
    seed: int
    sampling: str  #: Monte Carlo: "random" or "latin_hypercube"
    controllers: tuple[str, ...]
    replicates: int  #: runs per sample, q_1(0) shifted by k * REPLICATE_SHIFT_RAD
    parameters: tuple[Parameter, ...]
    scenario: str | None  #: the study's default scenario (path relative to the file or bundled)
    compare: Compare | None = None
    raw: dict[str, Any] = field(default_factory=dict, repr=False)

    @property
    def keys(self) -> tuple[str, ...]:
        return tuple(p.key for p in self.parameters)

    def grid_axes(self) -> list[list[Parameter]]:
        """Grid axes in file order: each a list of parameters that move together."""
        axes: list[list[Parameter]] = []
        named: dict[str, list[Parameter]] = {}
        for p in self.parameters:
            if p.axis is None:
                axes.append([p])
            elif p.axis in named:
                named[p.axis].append(p)
            else:
                named[p.axis] = [p]
                axes.append(named[p.axis])
        return axes


def _fmt(v: Any) -> str:
    if isinstance(v, list):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return f"{v:g}" if isinstance(v, float) else str(v)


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
            raise InputError(source, dk, "expected two numbers")
        a, b = number(arg[0], source, f"{dk}[0]"), number(arg[1], source, f"{dk}[1]")
        if dist == "normal":
            if not b > 0:
                raise InputError(source, dk, f"the standard deviation must be > 0, got {b:g}")
        elif not a < b:
            raise InputError(source, dk, f"expected lo < hi, got [{a:g}, {b:g}]")
        if dist == "loguniform" and not a > 0:
            raise InputError(source, dk, "loguniform needs lo > 0")
        args = (a, b)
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
