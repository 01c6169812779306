"""The samples of a study: every grid point, or Monte Carlo draws that depend on the seed only.

A Monte Carlo sample i is drawn from its own generator, ``numpy.random.default_rng(
SeedSequence(seed, spawn_key=(i,)))`` (Latin hypercube: one scipy ``qmc.LatinHypercube`` seeded
with ``seed`` for the whole design), in the driver process, before any run starts: the values of a
sample never depend on the number of workers, on the order in which runs finish, or (random
sampling) on the number of samples. Each dimension is one uniform number u in [0, 1) mapped by the
inverse distribution function (normal: ``scipy.special.ndtri``).
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from sfc_verify.errors import InputError
from sfc_verify.studies.spec import Parameter, StudySpec

#: A scenario value: a number or one number per element (per joint, per NN input, ...).
Value = float | tuple[float, ...]


@dataclass(frozen=True)
class Sample:
    """One point of the study: the value of every varied key (in the key's units)."""

    index: int
    values: dict[str, Value]
    #: grid: the index of the value on every axis (file order); Monte Carlo: ()
    coords: tuple[int, ...] = ()


def _shape(nominal: Value) -> int | None:
    """None for a scalar key, else the number of elements."""
    return None if isinstance(nominal, float) else len(nominal)


def _as_nominal(v: float | np.ndarray | tuple | list) -> Value:
    if isinstance(v, (int, float)):
        return float(v)
    return tuple(float(x) for x in np.asarray(v, dtype=float).ravel())


def _dims(p: Parameter, nominal: Value) -> int:
    size = _shape(nominal)
    return 1 if size is None or not p.per_element else size


def _broadcast(p: Parameter, x: np.ndarray, nominal: Value, spec: StudySpec) -> Value:
    """Drawn numbers x (one, or one per element) as the key's value; ``relative`` multiplies."""
    size = _shape(nominal)
    if size is None:
        v = float(x.reshape(-1)[0])
        return v * nominal if p.relative else v  # type: ignore[operator]
    arr = np.broadcast_to(np.asarray(x, dtype=float).reshape(-1), (size,)) if x.size == 1 else x
    if arr.size != size:
        raise InputError(
            spec.source,
            f"parameters.{p.key}",
            f"the scenario value has {size} elements, the study gives {arr.size}",
        )
    if p.relative:
        arr = arr * np.asarray(nominal)
    return tuple(float(a) for a in arr)


def _from_uniform(p: Parameter, u: np.ndarray, spec: StudySpec) -> np.ndarray:
    """Inverse distribution function of ``p`` applied to u in [0, 1) (per-element bounds: one
    pair per element of u)."""
    a, b = (np.asarray(x, dtype=float) for x in p.args[:2])
    if (a.size > 1 or b.size > 1) and max(a.size, b.size) != u.size:
        raise InputError(
            spec.source,
            f"parameters.{p.key}.{p.distribution}",
            f"{max(a.size, b.size)} per-element bounds for {u.size} drawn value(s)"
            + (" (per_element = false draws one)" if not p.per_element else ""),
        )
    if p.distribution == "uniform":
        return a + u * (b - a)
    if p.distribution == "loguniform":
        return np.exp(np.log(a) + u * (np.log(b) - np.log(a)))
    if p.distribution == "normal":
        from scipy.special import ndtri  # imported only when needed (0.3-0.5 s)

        return a + b * ndtri(np.clip(u, 1e-300, 1.0 - 2**-53))
    raise AssertionError(p.distribution)


def _draw_values(p: Parameter, u: np.ndarray, nominal: Value, spec: StudySpec) -> Value:
    """``values`` in a Monte Carlo study: each element (or the whole entry) drawn uniformly."""
    k = len(p.args)
    idx = np.minimum((u * k).astype(int), k - 1)
    size = _shape(nominal)
    if size is not None and p.per_element and all(not isinstance(v, list) for v in p.args):
        return _broadcast(p, np.array([p.args[i] for i in idx]), nominal, spec)
    return _value_of(p, p.args[int(idx[0])], nominal, spec)


def _value_of(p: Parameter, v: float | list, nominal: Value, spec: StudySpec) -> Value:
    size = _shape(nominal)
    if isinstance(v, list) and size is None:
        raise InputError(
            spec.source, f"parameters.{p.key}", "the scenario value is a number, not a list"
        )
    return _broadcast(p, np.atleast_1d(np.asarray(v, dtype=float)), nominal, spec)


def draw(spec: StudySpec, nominal: Mapping[str, float | np.ndarray | tuple | list]) -> list[Sample]:
    """Every sample of ``spec``; ``nominal`` maps each varied key to its value in the scenario
    (number or per-element list, in the key's units)."""
    for key in spec.keys:
        if key not in nominal:
            raise InputError(spec.source, f"parameters.{key}", "not a key of the scenario")
    nom = {k: _as_nominal(nominal[k]) for k in spec.keys}
    if spec.kind == "grid":
        return _grid(spec, nom)
    widths = [_width(p, nom[p.key]) for p in spec.parameters]
    total = sum(widths)
    if spec.sampling == "latin_hypercube":
        from scipy.stats import qmc

        U = qmc.LatinHypercube(d=total, seed=np.random.default_rng(spec.seed)).random(spec.samples)
    else:
        U = np.vstack(
            [
                np.random.default_rng(np.random.SeedSequence(spec.seed, spawn_key=(i,))).random(
                    total
                )
                for i in range(spec.samples)
            ]
        )
    out = []
    for i in range(spec.samples):
        values: dict[str, Value] = {}
        col = 0
        for p, w in zip(spec.parameters, widths, strict=True):
            u = U[i, col : col + w]
            col += w
            if p.distribution == "values":
                values[p.key] = _draw_values(p, u, nom[p.key], spec)
            else:
                values[p.key] = _broadcast(p, _from_uniform(p, u, spec), nom[p.key], spec)
        out.append(Sample(i, values))
    return out


def _width(p: Parameter, nominal: Value) -> int:
    """Uniform numbers one sample draws for ``p``."""
    if p.distribution == "values" and _vector_values(p, nominal):
        return 1
    return _dims(p, nominal)


def _vector_values(p: Parameter, nominal: Value) -> bool:
    """A ``values`` list whose entries are whole vectors (one draw picks one entry)."""
    return _shape(nominal) is None or not p.per_element or any(isinstance(v, list) for v in p.args)


def _grid(spec: StudySpec, nom: dict[str, Value]) -> list[Sample]:
    axes = spec.grid_axes()
    lengths = [len(ax[0].grid_values()) for ax in axes]
    out = []
    for i, coords in enumerate(itertools.product(*(range(k) for k in lengths))):
        values: dict[str, Value] = {}
        for ax, c in zip(axes, coords, strict=True):
            for p in ax:
                values[p.key] = _value_of(p, p.grid_values()[c], nom[p.key], spec)
        out.append(Sample(i, {k: values[k] for k in spec.keys}, tuple(coords)))
    return out
