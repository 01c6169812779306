"""Parsing of study files (schema sfc-verify/study/1)."""

from __future__ import annotations

from pathlib import Path

import pytest

from sfc_verify.errors import InputError
from sfc_verify.scenario.study import parse_study, read_study
from sfc_verify.studies.spec import SCHEMA

CTRL = ("pd-ff", "sfc-ff", "sfc-nn")
SRC = Path("study.toml")


def mc(**kw):
    t = {
        "schema": SCHEMA,
        "kind": "monte_carlo",
        "samples": 8,
        "seed": 1,
        "parameters": {"plant.mass_scale": {"uniform": [0.8, 1.2]}},
    }
    t.update(kw)
    return t


def grid(**kw):
    t = {
        "schema": SCHEMA,
        "kind": "grid",
        "parameters": {
            "controllers.sfc_nn.gamma_per_s": {"values": [0.2, 0.4, 0.8]},
            "controllers.sfc_nn.r_gain": {"logspace": [0.01, 1.0, 3]},
        },
    }
    t.update(kw)
    return t


def test_issue_example_parses_with_defaults():
    s = parse_study(mc(controllers=["sfc-ff"]), SRC, CTRL)
    assert s.kind == "monte_carlo" and s.samples == 8 and s.seed == 1
    assert s.controllers == ("sfc-ff",)
    assert s.replicates == 1 and s.sampling == "random" and s.name == "study"
    (p,) = s.parameters
    assert (p.key, p.distribution, p.args, p.relative, p.per_element) == (
        "plant.mass_scale",
        "uniform",
        (0.8, 1.2),
        False,
        True,
    )
    assert parse_study(mc(), SRC, CTRL).controllers == CTRL


def test_grid_counts_points_and_axes():
    s = parse_study(grid(), SRC, CTRL)
    assert s.samples == 9
    assert [[p.key for p in ax] for ax in s.grid_axes()] == [
        ["controllers.sfc_nn.gamma_per_s"],
        ["controllers.sfc_nn.r_gain"],
    ]
    assert s.parameters[1].grid_values() == pytest.approx([0.01, 0.1, 1.0])


def test_zipped_axis():
    t = grid()
    t["parameters"]["controllers.sfc_nn.f_gain"] = {"linspace": [1, 3, 3], "axis": "rate"}
    t["parameters"]["controllers.sfc_nn.r_gain"]["axis"] = "rate"
    s = parse_study(t, SRC, CTRL)
    assert s.samples == 9
    assert [len(ax) for ax in s.grid_axes()] == [1, 2]


@pytest.mark.parametrize(
    "table, key, words",
    [
        (mc(schema="sfc-verify/study/2"), "schema", "expected"),
        (mc(kind="sobol"), "kind", "is not one of"),
        ({k: v for k, v in mc().items() if k != "samples"}, "samples", "required"),
        (mc(samples=0), "samples", "between"),
        (mc(samples=True), "samples", "integer"),
        (mc(controllers=["lqr"]), "controllers[0]", "is not one of"),
        (mc(controllers=["pd-ff", "pd-ff"]), "controllers", "twice"),
        (mc(controllers=[]), "controllers", "non-empty"),
        (mc(replicates=0), "replicates", "between"),
        (mc(bogus=1), "bogus", "unknown key"),
        (mc(parameters={}), "parameters", "at least one"),
        (mc(parameters={"plant.mass_scale": 1.0}), "parameters.plant.mass_scale", "table"),
        (
            mc(parameters={"plant.mass_scale": {"uniform": [1, 2], "values": [1]}}),
            "parameters.plant.mass_scale",
            "exactly one",
        ),
        (mc(parameters={"plant.mass_scale": {}}), "parameters.plant.mass_scale", "exactly one"),
        (
            mc(parameters={"plant.mass_scale": {"uniform": [1.2, 0.8]}}),
            "parameters.plant.mass_scale.uniform",
            "lo < hi",
        ),
        (
            mc(parameters={"plant.mass_scale": {"uniform": [0.8, float("nan")]}}),
            "parameters.plant.mass_scale.uniform[1]",
            "finite",
        ),
        (
            mc(parameters={"plant.mass_scale": {"normal": [1, 0]}}),
            "parameters.plant.mass_scale.normal",
            "standard deviation",
        ),
        (
            mc(parameters={"plant.mass_scale": {"loguniform": [0, 1]}}),
            "parameters.plant.mass_scale.loguniform",
            "lo > 0",
        ),
        (
            mc(parameters={"plant.mass_scale": {"linspace": [0, 1, 3]}}),
            "parameters.plant.mass_scale.linspace",
            "not available",
        ),
        (
            mc(parameters={"plant.mass_scale": {"uniform": [0.8, 1.2], "axis": "a"}}),
            "parameters.plant.mass_scale.axis",
            "for kind = 'grid' only",
        ),
        (
            mc(parameters={"robot.urdf": {"values": [1]}}),
            "parameters.robot.urdf",
            "only [controllers]",
        ),
        (mc(parameters={"plant..x": {"values": [1]}}), "parameters.plant..x", "dotted"),
        (grid(samples=4), "samples", "grid points"),
        (grid(sampling="random"), "sampling", "for kind = 'monte_carlo' only"),
        (
            grid(parameters={"plant.mass_scale": {"uniform": [0.8, 1.2]}}),
            "parameters.plant.mass_scale.uniform",
            "not available",
        ),
        (
            grid(parameters={"plant.mass_scale": {"values": []}}),
            "parameters.plant.mass_scale.values",
            "non-empty",
        ),
        (
            grid(parameters={"plant.mass_scale": {"logspace": [-1, 1, 3]}}),
            "parameters.plant.mass_scale.logspace",
            "positive",
        ),
        (
            grid(
                parameters={
                    "plant.mass_scale": {"values": [1, 2], "axis": "a"},
                    "plant.viscous_N_m_s_per_rad": {"values": [1, 2, 3], "axis": "a"},
                }
            ),
            "parameters.plant.mass_scale.axis",
            "different lengths",
        ),
        (
            grid(
                parameters={
                    "plant.mass_scale": {"linspace": [0.5, 1.5, 400]},
                    "plant.viscous_N_m_s_per_rad": {"linspace": [0.5, 1.5, 400]},
                }
            ),
            "parameters",
            "at most",
        ),
        (mc(compare={"better": "sfc-nn"}), "compare.than", "required"),
        (mc(compare={"better": "sfc-nn", "than": "sfc-nn"}), "compare.than", "different"),
        (
            mc(controllers=["sfc-ff"], compare={"better": "sfc-nn", "than": "sfc-ff"}),
            "compare.better",
            "is not one of",
        ),
        (mc(name="a\nb"), "name", "one line"),
    ],
)
def test_bad_study_is_an_input_error_naming_the_key(table, key, words):
    with pytest.raises(InputError) as ei:
        parse_study(table, SRC, CTRL)
    assert ei.value.element == key
    assert words in ei.value.problem


def test_read_study_file_errors(tmp_path):
    with pytest.raises(InputError, match="not found"):
        read_study(tmp_path / "missing.toml", CTRL)
    bad = tmp_path / "bad.toml"
    bad.write_text("schema = \n")
    with pytest.raises(InputError, match="not valid TOML"):
        read_study(bad, CTRL)
    good = tmp_path / "good.toml"
    good.write_text(
        f'schema = "{SCHEMA}"\nkind = "monte_carlo"\nsamples = 3\n'
        '[parameters]\n"plant.mass_scale" = {uniform = [0.8, 1.2]}\n'
    )
    s = read_study(good, CTRL)
    assert s.name == "good" and s.samples == 3


def test_describe_is_readable():
    s = parse_study(grid(), SRC, CTRL)
    assert s.parameters[0].describe() == "values 0.2, 0.4, 0.8"
    assert s.parameters[1].describe() == "logspace 0.01 .. 1, 3 values"
    t = mc(parameters={"plant.coulomb_positive_N_m": {"uniform": [0.5, 1.5], "relative": True}})
    assert parse_study(t, SRC, CTRL).parameters[0].describe() == "uniform [0.5, 1.5] x nominal"
