"""The command line: help, the model sub-command, exit codes."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from sfc_verify.cli import COMMANDS, build_parser, main


def test_help_lists_every_sub_command(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--help"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    for name in COMMANDS:
        assert name in out


def test_no_command_prints_help_and_exits_2(capsys):
    assert main([]) == 2
    assert "usage" in capsys.readouterr().err


@pytest.mark.parametrize("name", COMMANDS)
def test_each_sub_command_has_help(capsys, name):
    with pytest.raises(SystemExit) as info:
        main([name, "--help"])
    assert info.value.code == 0
    assert f"usage: sfc-verify {name}" in capsys.readouterr().out
    sub = build_parser()._subparsers._group_actions[0].choices[name]  # type: ignore[union-attr]
    assert sub.description, f"{name}: no description"
    for action in sub._actions:
        assert action.help, f"{name}: option {action.option_strings} has no help text"


def test_sub_commands_are_the_documented_list():
    """cli.COMMANDS is what the top-level help and the README table describe."""
    from sfc_verify import cli

    for name in COMMANDS:
        assert f"  {name} " in cli.__doc__


def test_model_json(capsys, cicese):
    assert main(["model", "--json", "--q", "30", "60", "--deg"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["schema"] == "sfc-verify/model/1" and info["dof"] == 2
    q = np.radians([30, 60])
    np.testing.assert_allclose(info["M_kg_m2"], cicese.M(q), atol=1e-15)
    np.testing.assert_allclose(info["g_N_m"], cicese.g(q), atol=1e-15)
    assert [j["effort_limit_N_m"] for j in info["joints"]] == [150.0, 15.0]


def test_model_rejects_wrong_q_count(capsys):
    assert main(["model", "--q", "1", "2", "3"]) == 2
    assert "expected 2" in capsys.readouterr().err


def test_python_dash_m_entry_point():
    out = subprocess.run(
        [sys.executable, "-m", "sfc_verify", "model", "--urdf", "ur5_6dof"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert "6 DOF" in out


@pytest.mark.parametrize("command", ["check", "report", "model", "sfc", "bounds", "simulate"])
def test_unknown_option_shows_the_sub_command_usage(capsys, command):
    with pytest.raises(SystemExit) as exc:
        main([command, "--no-such-option"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert (
        f"usage: sfc-verify {command}" in err and "unrecognized arguments: --no-such-option" in err
    )


def test_json_outputs_have_no_nan_literals(capsys):
    """model --json and sfc --json (the fast ones) parse under a strict JSON reader."""

    def reject(name):
        raise ValueError(name)

    for argv in (["model", "--json", "--urdf", "ur5_6dof"], ["sfc", "--json"]):
        assert main(argv) == 0
        json.loads(capsys.readouterr().out, parse_constant=reject)


def test_a_warning_already_shown_is_not_repeated_under_its_record_name(
    tmp_path, capsys, monkeypatch
):
    """check and report print the scenario's warnings before the computation, then the record's
    new ones; the record names a bundled file ``bundled:NAME`` and any other by its absolute path,
    which is the same warning as the one shown under the path the user typed."""
    from sfc_verify.commands.common import emit_new
    from sfc_verify.resources import sim_dir
    from sfc_verify.warn import InputWarning

    mine = tmp_path / "mine.toml"
    mine.write_text("")
    monkeypatch.chdir(tmp_path)
    shown = [
        InputWarning(str(sim_dir() / "paper_cicese.toml"), "sfc.joints[0]", "too big", "sfc.x"),
        InputWarning("mine.toml", "plant", "odd", "plant.y"),
    ]
    record = [
        InputWarning("bundled:paper_cicese.toml", "sfc.joints[0]", "too big", "sfc.x"),
        InputWarning(str(mine.resolve()), "plant", "odd", "plant.y"),
        InputWarning(str(mine.resolve()), "plant", "new", "plant.z"),
        InputWarning("what-if", "tradeoff", "needs more", "whatif.t"),
    ]
    emit_new(record, shown)
    err = capsys.readouterr().err.splitlines()
    assert err == [
        f"sfc-verify: warning: {mine.resolve()}: plant: new",
        "sfc-verify: warning: what-if: tradeoff: needs more",
    ]
