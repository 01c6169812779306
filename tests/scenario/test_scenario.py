"""Scenario files (sfc_verify/scenario/load.py): every malformed file or key is an InputError
naming the file and the key, never a traceback (QA regression cases)."""

from __future__ import annotations

import copy
import tomllib
from pathlib import Path

import pytest
from toml_support import dumps as toml_dumps

from sfc_verify.errors import InputError
from sfc_verify.resources import sim_dir, urdf_dir
from sfc_verify.scenario import load_scenario

BASE = tomllib.loads((sim_dir() / "paper_cicese.toml").read_text())
BASE["robot"]["urdf"] = str(urdf_dir() / "cicese_2dof.urdf")


def _set(path, value):
    def edit(d):
        for k in path[:-1]:
            d = d[k]
        d[path[-1]] = value

    return edit


def _write(tmp_path: Path, edit) -> Path:
    d = copy.deepcopy(BASE)
    edit(d)
    p = tmp_path / "scenario.toml"
    p.write_bytes(toml_dumps(d).encode())
    return p


# (edit, key the message must name, fragment of the problem)
CASES = {
    "urdf not a string": (_set(("robot", "urdf"), 5), "robot.urdf", "expected a string"),
    "urdf a list": (_set(("robot", "urdf"), ["a.urdf"]), "robot.urdf", "expected a string"),
    "urdf empty": (_set(("robot", "urdf"), ""), "robot.urdf", "must not be empty"),
    "urdf missing file": (
        _set(("robot", "urdf"), "/nonexistent/arm.urdf"),
        "robot.urdf",
        "not found",
    ),
    "urdf a directory": (_set(("robot", "urdf"), "/"), "robot.urdf", "is not a file"),
    "angle_unit a list": (
        _set(("trajectory", "angle_unit"), ["deg"]),
        "trajectory.angle_unit",
        "is not one of",
    ),
    "kind a number": (_set(("trajectory", "kind"), 1), "trajectory.kind", "is not one of"),
    "empty trajectory": (_set(("trajectory", "a"), []), "trajectory.a", "at least one value"),
    "name a number": (_set(("name",), 3), "name", "expected a string"),
    "description a list": (_set(("description",), [1]), "description", "expected a string"),
    "robot a string": (_set(("robot",), "x"), "robot", "must be a table"),
    "trajectory NaN": (
        _set(("trajectory", "c"), [float("nan"), 1.0]),
        "trajectory.c[0]",
        "not a finite number",
    ),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_scenario_names_file_and_key(tmp_path, case):
    edit, key, problem = CASES[case]
    path = _write(tmp_path, edit)
    with pytest.raises(InputError) as info:
        load_scenario(path)
    assert info.value.source == str(path)
    assert info.value.element == key
    assert problem in info.value.problem


@pytest.mark.parametrize(
    "content, problem",
    [
        (b"", "the scenario is empty"),
        (b'schema = "sfc-verify/scenario/1"\n# caf\xe9\n', "not a UTF-8 text file"),
        (b"[robot\n", "malformed TOML"),
    ],
)
def test_bad_file_content(tmp_path, content, problem):
    p = tmp_path / "s.toml"
    p.write_bytes(content)
    with pytest.raises(InputError) as info:
        load_scenario(p)
    assert info.value.source == str(p) and problem in info.value.problem


def test_directory_is_not_a_scenario(tmp_path):
    d = tmp_path / "dir.toml"
    d.mkdir()
    with pytest.raises(InputError, match="is not a file"):
        load_scenario(d)


def test_section_that_is_not_a_table(tmp_path):
    with pytest.raises(InputError) as info:
        load_scenario(_write(tmp_path, _set(("analysis",), 1)))
    assert info.value.element == "analysis" and "must be a table" in info.value.problem
