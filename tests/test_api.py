"""The Python API: importable from sfc_verify, a scenario as a path, TOML text or a dict, typed
results with to_dict(), and the README's example runs as written."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import pytest

import sfc_verify
from sfc_verify.errors import InputError
from sfc_verify.resources import sim_dir

README = Path(__file__).resolve().parents[1] / "README.md"


def test_the_api_is_importable_from_the_package():
    from sfc_verify import load, robot_constants, simulate, verify  # noqa: F401

    assert {"verify", "simulate", "robot_constants", "load"} <= set(sfc_verify.__all__)
    with pytest.raises(AttributeError):
        sfc_verify.no_such_function  # noqa: B018


def test_a_scenario_as_path_text_or_dict_is_the_same_scenario():
    path = sim_dir() / "paper_cicese.toml"
    text = path.read_text()
    a = sfc_verify.load(path)
    b = sfc_verify.load(text)
    c = sfc_verify.load(tomllib.loads(text))
    d = sfc_verify.load("paper_cicese")
    for sc in (b, c, d):
        assert sc.name == a.name and sc.robot.n == a.robot.n
        assert (sc.trajectory.a == a.trajectory.a).all()
        assert sc.sfc.joints[1].outputs == a.sfc.joints[1].outputs


def test_bad_input_is_an_input_error_naming_the_origin():
    with pytest.raises(InputError, match="<string>: malformed TOML"):
        sfc_verify.load("schema = \n[robot")
    with pytest.raises(InputError, match=r"<dict>: robot.urdf: required key is missing"):
        sfc_verify.load({"schema": "sfc-verify/scenario/1", "robot": {}, "trajectory": {}})


def test_robot_constants_of_a_urdf_and_of_a_scenario():
    rc = sfc_verify.robot_constants("cicese_2dof", rel_tol=1e-2, budget_s=5)
    assert rc.get("lambda_min_M").certified and rc.dof == 2
    assert rc.to_dict()["schema"] == "sfc-verify/bounds/1"
    assert "paper section 6.5" in rc.trajectory
    rs = sfc_verify.robot_constants("paper_cicese", rel_tol=1e-2, budget_s=5)
    assert rs.trajectory.startswith("scenario paper-cicese")


def test_readme_example_runs(capsys):
    text = README.read_text()
    block = re.search(r"<!-- api-example.*?-->\n```python\n(.*?)```", text, flags=re.S)
    assert block, "the README's API example is missing"
    code = block.group(1)
    assert len(code.strip().splitlines()) <= 12
    exec(compile(code, "README.md", "exec"), {})
    out = capsys.readouterr().out
    assert out.splitlines()[0].startswith("fails - ")
    assert "78b" in out and "warning: " in out and "k_g <=" in out
