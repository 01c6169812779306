"""Scenario values replaced by dotted key (parameter studies)."""

from __future__ import annotations

import numpy as np
import pytest

from sfc_verify.errors import InputError
from sfc_verify.scenario.load import load_scenario
from sfc_verify.scenario.overrides import nominal, with_values


@pytest.fixture(scope="module")
def sc():
    return load_scenario(None)


def test_nominal_from_the_file_and_from_defaults(sc):
    assert nominal(sc, "controllers.sfc_nn.gamma_per_s", "s.toml") == 0.4
    assert nominal(sc, "plant.mass_scale", "s.toml") == (1.0, 1.0)
    assert nominal(sc, "plant.coulomb_negative_N_m", "s.toml") == (8.049, 1.734)
    assert nominal(sc, "simulation.q0", "s.toml") == (0.0, 0.0)
    # absent from the file: the parser's default, in the file's units
    assert nominal(sc, "controllers.sfc_output_scale", "s.toml") == (1.0, 1.0)
    assert nominal(sc, "simulation.divergence_bound", "s.toml") == pytest.approx((360.0, 360.0))


@pytest.mark.parametrize(
    "key, words",
    [
        ("plant.saturation", "not a number"),
        ("simulation.integrator", "not a number"),
        ("plant.no_such_key", "not a key of the scenario"),
        ("robot.urdf", "can be varied"),
    ],
)
def test_nominal_of_a_key_that_cannot_vary(sc, key, words):
    with pytest.raises(InputError, match=words) as ei:
        nominal(sc, key, "s.toml")
    assert ei.value.source == "s.toml" and ei.value.element == f"parameters.{key}"


def test_with_values_reparses_and_keeps_the_rest(sc):
    new = with_values(
        sc,
        {
            "plant.mass_scale": (1.2, 0.9),
            "controllers.sfc_nn.gamma_per_s": 0.8,
            "simulation.q0": (10.0, -5.0),
            "controllers.sfc_output_scale": (2.0, 1.0),
        },
        "s.toml",
    )
    assert new.plant.mass_scale.tolist() == [1.2, 0.9]
    assert new.controllers.sfc_nn.gamma == 0.8
    assert np.allclose(np.degrees(new.simulation.q0), [10.0, -5.0])
    assert new.controllers.sfc_output_scale.tolist() == [2.0, 1.0]
    assert new.plant.coulomb_positive.tolist() == sc.plant.coulomb_positive.tolist()
    assert sc.plant.mass_scale.tolist() == [1.0, 1.0]  # the original is untouched
    assert sc.raw["plant"]["mass_scale"] == [1.0, 1.0]


@pytest.mark.parametrize(
    "values, key",
    [
        ({"plant.mass_scale": (-1.0, 1.0)}, "parameters.plant.mass_scale"),
        ({"simulation.step_s": 0.0003}, "parameters.simulation.step_s"),
        ({"controllers.sfc_nn.r_gain": (1.0, 2.0)}, "parameters.controllers.sfc_nn.r_gain"),
    ],
)
def test_with_values_rejects_what_a_file_could_not_hold(sc, values, key):
    with pytest.raises(InputError) as ei:
        with_values(sc, values, "study.toml")
    assert ei.value.source == "study.toml" and ei.value.element == key
