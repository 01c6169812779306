"""docs/scenario-reference.md lists every key the scenario parsers accept (recorded from the parsers
themselves while they read scenarios that use every section and every form)."""

from __future__ import annotations

import re
from pathlib import Path
from unittest import mock

import pytest

from sfc_verify.resources import sim_dir
from sfc_verify.scenario import analysis, experiment, load, robot, sfc, trajectory
from sfc_verify.scenario import fields as fields_module
from sfc_verify.scenario.load import scenario_from_table

DOC = Path(__file__).resolve().parents[2] / "docs" / "scenario-reference.md"
MODULES = (analysis, experiment, load, robot, trajectory)


def _normalise(where: str) -> str:
    where = re.sub(r"^robot\.joints\.[^.]+", "robot.joints.NAME", where)
    return re.sub(r"\[\d+\]", "[]", where)


def recorded_keys(tables: list[tuple[dict, Path]]) -> set[str]:
    """Every dotted key the parsers allow, as seen by their check_keys calls, plus the [sfc] key
    sets (checked without check_keys)."""
    seen: set[str] = set()
    real = fields_module.check_keys

    def spy(table, allowed, source, where, required=frozenset()):
        for k in allowed:
            seen.add(f"{_normalise(where)}.{k}" if where else k)
        return real(table, allowed, source, where, required)

    with mock.patch.multiple(fields_module, check_keys=spy):
        patches = [mock.patch.object(m, "check_keys", spy) for m in MODULES]
        for p in patches:
            p.start()
        try:
            for raw, source in tables:
                scenario_from_table(raw, source)
        finally:
            for p in patches:
                p.stop()
    seen |= {f"sfc.{k}" for k in sfc._SPEC_KEYS}
    seen |= {f"sfc.joints[].{k}" for k in sfc._JOINT_KEYS}
    return seen


@pytest.fixture(scope="module")
def keys(tmp_path_factory) -> set[str]:
    import tomllib

    base = tomllib.loads((sim_dir() / "paper_cicese.toml").read_text())
    out = [(base, sim_dir() / "paper_cicese.toml")]
    folder = tmp_path_factory.mktemp("scenarios")
    (folder / "path.csv").write_text("t,a,b\n0,0,0\n1,1,1\n")
    kinds = {
        "fourier": {"w": 1.0, "q0": [0, 0], "a": [[1], [1]], "b": [[0], [0]]},
        "quintic": {"times_s": [0, 1], "waypoints": [[0, 0], [1, 1]]},
        "samples": {"file": "path.csv"},
    }
    for kind, extra in kinds.items():
        raw = dict(base, trajectory={"kind": kind, "angle_unit": "deg", **extra})
        raw["robot"] = {
            "urdf": "cicese_2dof",
            "angle_unit": "deg",
            "joints": {"joint1": {"effort_N_m": 100.0, "velocity": 90.0}},
        }
        out.append((raw, folder / f"{kind}.toml"))
    return recorded_keys(out)


def test_the_recorder_sees_the_sections(keys):
    for k in (
        "robot.urdf",
        "robot.joints.NAME.effort_N_m",
        "trajectory.times_s",
        "sfc.rules",
        "controllers.sfc_nn.pretrain.ridge",
        "plant.mass_scale",
        "simulation.jit",
        "analysis.rel_tol",
        "sfc.joints[].error_sets",
        "schema",
    ):
        assert k in keys


def test_every_accepted_key_is_documented(keys):
    doc = DOC.read_text()
    documented = set(re.findall(r"`([A-Za-z_][\w.\[\]]*)`", doc))
    top = {k for k in keys if "." not in k}
    missing = sorted(k for k in keys - top if k not in documented)
    missing += sorted(k for k in top if f"`{k}`" not in doc)
    assert not missing, f"keys accepted by the parsers but not in {DOC.name}: {missing}"


def test_the_reference_documents_no_key_the_parsers_refuse(keys):
    """Every dotted key in the tables' first column is one the parsers accept."""
    doc = DOC.read_text().split("## Warnings")[0]  # the key tables; warning codes follow
    first_column = re.findall(r"^\| `([a-z_]+\.[\w.\[\]]+)` \|", doc, flags=re.M)
    assert first_column
    assert sorted(set(first_column) - keys) == []
