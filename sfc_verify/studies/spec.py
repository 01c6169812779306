"""A parameter study (schema ``sfc-verify/study/1``): what varies, how, and which controllers run.

The study file is read and validated by :mod:`sfc_verify.scenario.study` (only the scenario
package reads TOML); this module holds the typed result.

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
``normal = [mean, sd]`` (each of the two a number, or a list with one number per element, e.g.
``uniform = [[0, 0], [10, 1]]`` for per-joint ranges), ``values = [v1, v2, ...]`` (Monte Carlo: each
drawn with equal probability; grid: the axis), and for grids ``linspace = [lo, hi, count]``,
``logspace = [lo, hi, count]`` (both ends included). Options: ``relative = true`` (the value
multiplies the scenario's nominal value, element by element), ``per_element = false`` (one draw for
every element of a per-joint key instead of one draw per element), ``axis = "NAME"`` (grid:
parameters with the same axis name move together, zipped, instead of forming a product; their value
lists must have the same length). A value in ``values`` may be a number (every element of a per-
joint key) or a list (one number per element).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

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
            lo, hi = (list(x) if isinstance(x, tuple) else x for x in self.args[:2])
            body = f"{self.distribution} [{_fmt(lo)}, {_fmt(hi)}]"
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
