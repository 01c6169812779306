"""Scenario values changed by dotted key (``"plant.mass_scale"``), for parameter studies.

:func:`nominal` gives a key's value in the scenario's own units (the unit its name or the section's
``angle_unit`` states): the value written in the file, or the default the parser uses when the key
is absent (for example the URDF's friction, or 1 for ``plant.mass_scale``). :func:`with_values`
returns the scenario with some keys replaced, re-parsed by the same parsers as the file, so a value
a scenario file could not hold (a negative mass scale, a step that does not divide the horizon) is
the same :class:`~sfc_verify.errors.InputError`, naming the study and the key.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from sfc_verify.errors import InputError
from sfc_verify.scenario.experiment import parse_controllers, parse_plant, parse_simulation
from sfc_verify.scenario.fields import ANGLE_UNITS
from sfc_verify.scenario.load import LoadedScenario

#: Sections whose keys a study may vary.
VARIABLE_SECTIONS = ("controllers", "plant", "simulation")

Value = float | tuple[float, ...]


def _angle(sc: LoadedScenario) -> float:
    unit = sc.raw.get("simulation", {}).get("angle_unit", "deg")
    return ANGLE_UNITS.get(unit, 1.0) if isinstance(unit, str) else 1.0


def _defaults() -> dict[str, Callable[[LoadedScenario], Any]]:
    """Key -> its parsed value in the file's units (used when the file does not give it)."""
    return {
        "controllers.sfc_output_scale": lambda sc: sc.controllers.sfc_output_scale,
        "plant.coulomb_positive_N_m": lambda sc: sc.plant.coulomb_positive,
        "plant.coulomb_negative_N_m": lambda sc: sc.plant.coulomb_negative,
        "plant.viscous_N_m_s_per_rad": lambda sc: sc.plant.viscous,
        "plant.mass_scale": lambda sc: sc.plant.mass_scale,
        "plant.disturbance_amplitude_N_m": lambda sc: sc.plant.disturbance_amplitude,
        "plant.disturbance_frequency_hz": lambda sc: sc.plant.disturbance_frequency,
        "simulation.q0": lambda sc: sc.simulation.q0 / _angle(sc),
        "simulation.dq0_per_s": lambda sc: sc.simulation.dq0 / _angle(sc),
        "simulation.steady_from_s": lambda sc: sc.simulation.steady_from_s,
        "simulation.convergence_band": lambda sc: sc.simulation.convergence_band / _angle(sc),
        "simulation.divergence_bound": lambda sc: sc.simulation.divergence_bound / _angle(sc),
        "controllers.sfc_nn.pretrain.seed": lambda sc: sc.controllers.sfc_nn.pretrain.seed,
        "controllers.sfc_nn.pretrain.iterations": lambda sc: (
            sc.controllers.sfc_nn.pretrain.iterations
        ),
    }


def _get(raw: Mapping[str, Any], key: str) -> tuple[bool, Any]:
    node: Any = raw
    for part in key.split("."):
        if not isinstance(node, Mapping) or part not in node:
            return False, None
        node = node[part]
    return True, node


def nominal(sc: LoadedScenario, key: str, source: Path | str) -> Value:
    """The value of ``key`` in ``sc`` (a number, or one number per element), in the file's units.

    Raises:
        InputError: (``source``, ``parameters.KEY``) the key is not a numeric key of a variable
            section, or is neither in the file nor a key with a default.
    """
    where = f"parameters.{key}"
    if key.split(".")[0] not in VARIABLE_SECTIONS:
        raise InputError(
            source, where, "only [controllers], [plant] and [simulation] can be varied"
        )
    found, value = _get(sc.raw, key)
    if not found:
        default = _defaults().get(key)
        if default is None:
            raise InputError(
                source, where, f"not a key of the scenario {sc.name} (and it has no default)"
            )
        value = default(sc)
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, bool) or isinstance(value, (str, dict)):
        raise InputError(source, where, f"is {value!r} in the scenario: not a number to vary")
    if isinstance(value, list):
        if not value or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) for v in value
        ):
            raise InputError(source, where, "the scenario value is not a list of numbers")
        return tuple(float(v) for v in value)
    if isinstance(value, (int, float)) and math.isfinite(value):
        return float(value)
    raise InputError(source, where, f"the scenario value {value!r} is not a finite number")


def _set(raw: dict[str, Any], key: str, value: Value) -> None:
    parts = key.split(".")
    node = raw
    for part in parts[:-1]:
        nxt = node.get(part)
        if not isinstance(nxt, dict):
            nxt = {}
            node[part] = nxt
        node = nxt
    node[parts[-1]] = list(value) if isinstance(value, tuple) else value


def with_values(
    sc: LoadedScenario, values: Mapping[str, Value], source: Path | str
) -> LoadedScenario:
    """``sc`` with ``values`` (key -> value in the file's units) replacing the file's; the
    experiment sections are parsed again.

    Raises:
        InputError: (``source``, ``parameters.KEY``) a value the scenario's parser rejects.
    """
    if not values:
        return sc
    raw = copy.deepcopy(sc.raw)
    for key, v in values.items():
        if key.split(".")[0] not in VARIABLE_SECTIONS:
            raise InputError(source, f"parameters.{key}", "not a key of a variable section")
        _set(raw, key, v)
    n, robot, path = sc.n, sc.robot, sc.path
    try:
        controllers = parse_controllers(raw.get("controllers", {}), n, path)
        plant = parse_plant(
            raw.get("plant", {}), n, robot.viscous, robot.coulomb, robot.effort_limit, path
        )
        simulation = parse_simulation(raw.get("simulation", {}), n, path)
    except InputError as exc:
        key = next((k for k in values if exc.element.startswith(k)), exc.element)
        shown = {k: values[k] for k in values}
        raise InputError(
            source, f"parameters.{key}", f"{exc.problem} (sample values {shown})"
        ) from None
    return replace(
        sc,
        raw=raw,
        controllers_or_error=controllers,
        plant_or_error=plant,
        simulation_or_error=simulation,
    )
