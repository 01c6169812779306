"""A scenario is validated as a whole (sfc_verify/scenario/load.py): every section present is
parsed, whatever the sub-command uses, and a trajectory that does not fit the arm is an error. The
commands here fail before any computation (no bounds, no simulation)."""

from __future__ import annotations

import copy
import tomllib
from pathlib import Path

import pytest
from toml_support import dumps as toml_dumps

from sfc_verify.cli import main
from sfc_verify.errors import InputError
from sfc_verify.resources import sim_dir, urdf_dir
from sfc_verify.scenario import load_scenario

BASE = tomllib.loads((sim_dir() / "paper_cicese.toml").read_text())
BASE["robot"]["urdf"] = str(urdf_dir() / "cicese_2dof.urdf")


def _write(tmp_path: Path, section: str, key: str, value) -> Path:
    d = copy.deepcopy(BASE)
    d[section][key] = value
    p = tmp_path / "scenario.toml"
    p.write_bytes(toml_dumps(d).encode())
    return p


# a typo in a section the command does not use: (command, section, key it must be reported at)
CASES = [
    ("sfc", "simulation", "simulation.zzz"),
    ("sfc", "controllers", "controllers.zzz"),
    ("sfc", "analysis", "analysis.zzz"),
    ("sfc", "plant", "plant.zzz"),
    ("bounds", "sfc", "sfc.zzz"),
    ("bounds", "simulation", "simulation.zzz"),
    ("simulate", "analysis", "analysis.zzz"),
]


@pytest.mark.parametrize("command, section, key", CASES)
def test_unused_section_is_still_validated(tmp_path, capsys, command, section, key):
    path = _write(tmp_path, section, "zzz", 1)
    assert main([command, "--scenario", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{path}: {key}: unknown key" in err and "Traceback" not in err


def test_trajectory_must_fit_the_arm(tmp_path):
    path = _write(tmp_path, "robot", "urdf", "ur5_3dof")
    with pytest.raises(InputError) as info:
        load_scenario(path)
    assert info.value.element == "trajectory" and "has 2 joints" in info.value.problem


def test_sfc_command_rejects_a_missing_urdf(tmp_path, capsys):
    path = _write(tmp_path, "robot", "urdf", "/nonexistent/arm.urdf")
    assert main(["sfc", "--scenario", str(path)]) == 2
    assert f"{path}: robot.urdf:" in capsys.readouterr().err


def test_absent_optional_sections_are_fine_until_a_command_needs_them(tmp_path, capsys):
    d = {k: copy.deepcopy(BASE[k]) for k in ("schema", "robot", "trajectory")}
    p = tmp_path / "minimal.toml"
    p.write_bytes(toml_dumps(d).encode())
    sc = load_scenario(p)  # robot and trajectory only: loads
    assert sc.robot.n == sc.trajectory.n == 2
    assert sc.analysis.rel_tol == 1e-3 and sc.analysis.simulate  # [analysis] defaults
    with pytest.raises(InputError) as info:
        sc.sfc  # noqa: B018 - the property raises
    assert info.value.element == "sfc" and "missing or empty" in info.value.problem
    with pytest.raises(InputError) as info:
        sc.experiment  # noqa: B018
    assert info.value.element.startswith("controllers.")
    assert main(["sfc", "--scenario", str(p)]) == 2
    assert f"{p}: sfc: the [sfc] section is missing or empty" in capsys.readouterr().err


def test_a_scenario_is_parsed_once(monkeypatch):
    """Every section is parsed when the file is loaded, and never again by a stage."""
    import sfc_verify.scenario.load as load

    calls = {"sfc": 0}
    real = load.parse_sfc

    def counting(*a, **kw):
        calls["sfc"] += 1
        return real(*a, **kw)

    monkeypatch.setattr(load, "parse_sfc", counting)
    sc = load_scenario(None)
    for _ in range(3):
        assert sc.sfc.n == 2
    assert calls["sfc"] == 1
