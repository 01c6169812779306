"""``sfc-verify bounds``: table, JSON schema, bad input -> exit 2 without traceback."""

from __future__ import annotations

import json

import pytest

from sfc_verify.cli import main


def test_json_default_scenario(capsys):
    assert main(["bounds", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["schema"] == "sfc-verify/bounds/1" and d["dof"] == 2
    kM = d["constants"]["k_M"]
    assert kM["book"]["value"] >= kM["tight"]["value"] and kM["tight"]["certified"] is True
    assert d["constants"]["lambda_min_M"]["tight"]["method"] == "closed_form"


def test_table_sampled_only(capsys):
    assert main(["bounds", "--methods", "sampled"]) == 0
    out = capsys.readouterr().out
    assert "k_C2" in out and "sampled" in out and "NO" in out


@pytest.mark.parametrize(
    "argv, what",
    [
        (["bounds", "--rel-tol", "2"], "--rel-tol"),
        (["bounds", "--budget", "0"], "--budget"),
        (["bounds", "--methods", "magic"], "--methods"),
        (["bounds", "--urdf", "/nonexistent/arm.urdf"], "arm.urdf"),
        (["bounds", "--scenario", "/nonexistent/s.toml"], "s.toml"),
    ],
)
def test_bad_input_exits_2(argv, what, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert what in err and "Traceback" not in err


def test_scenario_and_urdf_are_exclusive(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["bounds", "--scenario", "x.toml", "--urdf", "y.urdf"])
    assert exc.value.code == 2


class _Stop(Exception):
    pass


@pytest.mark.parametrize(
    "argv, rel_tol, budget",
    [
        (["--scenario", "{scenario}"], 0.02, 3.0),  # the scenario's [analysis]
        (["--scenario", "{scenario}", "--rel-tol", "0.1", "--budget", "1"], 0.1, 1.0),  # flags win
        (["--urdf", "cicese_2dof"], 1e-3, 10.0),  # no scenario: the defaults
    ],
)
def test_rel_tol_and_budget_come_from_the_scenario(tmp_path, monkeypatch, argv, rel_tol, budget):
    """QA regression: bounds --scenario used to ignore [analysis].rel_tol and budget_s silently."""
    import sfc_verify.bounds as bounds
    from sfc_verify.resources import sim_dir, urdf_dir

    text = (sim_dir() / "paper_cicese.toml").read_text()
    text = text.replace('urdf = "cicese_2dof.urdf"', f'urdf = "{urdf_dir() / "cicese_2dof.urdf"}"')
    text = text.replace("rel_tol = 1e-3", "rel_tol = 0.02").replace(
        "budget_s = 10.0", "budget_s = 3.0"
    )
    scenario = tmp_path / "s.toml"
    scenario.write_text(text)
    seen = {}

    def fake(robot, traj, rel_tol, methods, budget_s, trajectory_label):
        seen.update(rel_tol=rel_tol, budget=budget_s)
        raise _Stop

    monkeypatch.setattr(bounds, "robot_constants", fake)
    with pytest.raises(_Stop):
        main(["bounds", *[a.format(scenario=scenario) for a in argv]])
    assert seen == {"rel_tol": rel_tol, "budget": budget}
