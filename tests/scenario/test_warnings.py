"""Warnings: each one triggered by the input it is about (and absent otherwise), printed on stderr
by every command, listed in every --json, and boxed in the report."""

from __future__ import annotations

import json
import tomllib

import pytest
from toml_support import dumps

from sfc_verify.cli import main
from sfc_verify.report.blocks import Box
from sfc_verify.report.render import to_latex, to_markdown
from sfc_verify.resources import sim_dir
from sfc_verify.scenario.load import scenario_from_table

BASE = tomllib.loads((sim_dir() / "paper_cicese.toml").read_text())


def codes(raw: dict, tmp_path) -> list[str]:
    return [w.code for w in scenario_from_table(raw, tmp_path / "s.toml").warnings]


def quiet() -> dict:
    """The paper's scenario with every warning cause removed (a slow trajectory inside the limits,
    velocity limits given, outputs within the effort limits, plant = model, a nonzero initial
    error)."""
    raw = json.loads(json.dumps(BASE))
    raw["trajectory"]["c"] = [10.0, 20.0]
    raw["sfc"]["joints"][0]["output"] = [0.0, 82.29, 150.0]
    raw["sfc"]["joints"][1]["output"] = [0.0, 5.0, 15.0]
    raw["plant"]["coulomb_negative_N_m"] = [7.17, 1.734]
    # the bundled URDF gives no velocity limits (unpublished): 2 pi rad/s here
    raw["robot"]["joints"] = {j: {"velocity": 6.283185307179586} for j in ("joint1", "joint2")}
    return raw


def test_the_quiet_scenario_has_no_warning(tmp_path):
    assert codes(quiet(), tmp_path) == []


@pytest.mark.parametrize(
    ("change", "code"),
    [
        (lambda r: r["trajectory"].update(c=[10.0, 125.0]), "trajectory.velocity-limit"),
        (
            lambda r: r["robot"]["joints"]["joint1"].update(position_limits=[-1.0, 1.0]),
            "trajectory.position-limit",
        ),
        (
            lambda r: r["sfc"]["joints"][1].update(output=[0.0, 15.0, 180.0]),
            "sfc.output-above-effort",
        ),
        (lambda r: r["plant"].update(viscous_N_m_s_per_rad=[2.0, 0.175]), "plant.friction-differs"),
        (lambda r: r["simulation"].update(step_s=0.05), "simulation.step-too-large"),
        (
            lambda r: r["simulation"].update(q0=[90.0, 90.0]),  # = q_d(0), at rest, plant = model
            "simulation.trivial",
        ),
    ],
)
def test_each_warning_is_raised_by_its_cause(tmp_path, change, code):
    raw = quiet()
    change(raw)
    assert code in codes(raw, tmp_path)


def test_a_mass_deviation_makes_a_zero_initial_error_non_trivial(tmp_path):
    raw = quiet()
    raw["simulation"]["q0"] = [90.0, 90.0]
    raw["plant"]["mass_scale"] = [1.0, 1.2]
    assert "simulation.trivial" not in codes(raw, tmp_path)


def test_commands_print_warnings_on_stderr_and_into_the_json(tmp_path, capsys):
    raw = quiet()
    raw["sfc"]["joints"][1]["output"] = [0.0, 15.0, 180.0]
    path = tmp_path / "w.toml"
    path.write_text(dumps(raw))
    assert main(["sfc", "--scenario", str(path), "--json"]) == 0
    out, err = capsys.readouterr()
    assert "sfc-verify: warning: " in err and "exceeds the torque limit 15 N m" in err
    assert [w["code"] for w in json.loads(out)["warnings"]] == ["sfc.output-above-effort"]
    assert main(["bounds", "--scenario", str(path), "--json", "--rel-tol", "0.01"]) == 0
    out, err = capsys.readouterr()
    assert "sfc.output-above-effort" in out and "sfc-verify: warning: " in err


def test_model_json_lists_the_urdf_warnings(capsys):
    from robot_corpus import BY_ID

    assert main(["model", "--urdf", str(BY_ID["double_pendulum"].path), "--json"]) == 0
    out, err = capsys.readouterr()
    warnings = json.loads(out)["warnings"]
    assert len(warnings) == 6 and err.count("sfc-verify: warning: ") == 6
    assert {w["code"] for w in warnings} == {
        "urdf.placeholder-effort",
        "urdf.placeholder-velocity",
        "urdf.placeholder-position",
    }


def test_the_report_boxes_the_warnings():
    from sfc_verify.report.blocks import Document, Section

    doc = Document("t", "s", [Section("Verdict", [Box("Warnings (1)", ["plant: differs"])])])
    assert "> **Warnings (1)**" in to_markdown(doc) and "> - plant: differs" in to_markdown(doc)
    tex = to_latex(doc)
    assert r"\fbox{" in tex and r"\item plant: differs" in tex
