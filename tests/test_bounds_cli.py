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


@pytest.mark.parametrize("argv, what", [
    (["bounds", "--rel-tol", "2"], "--rel-tol"),
    (["bounds", "--budget", "0"], "--budget"),
    (["bounds", "--methods", "magic"], "--methods"),
    (["bounds", "--urdf", "/nonexistent/arm.urdf"], "arm.urdf"),
    (["bounds", "--scenario", "/nonexistent/s.toml"], "s.toml"),
])
def test_bad_input_exits_2(argv, what, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert what in err and "Traceback" not in err


def test_scenario_and_urdf_are_exclusive(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["bounds", "--scenario", "x.toml", "--urdf", "y.urdf"])
    assert exc.value.code == 2
