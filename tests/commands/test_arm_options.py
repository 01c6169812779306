"""--lock / --tip on the commands that load an arm, and the model command's table."""

from __future__ import annotations

import json

import pytest
from robot_corpus import BY_ID

from sfc_verify.cli import main


def test_model_with_lock_and_tip(capsys):
    arm = BY_ID["baxter_left"]
    assert main(["model", "--urdf", str(arm.path), "--tip", "left_gripper", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["dof"] == 7 and info["tip"] == "left_gripper"
    assert {lj["name"] for lj in info["locked"]} >= {"head_pan", "right_s0"}
    panda = BY_ID["panda"]
    argv = ["model", "--urdf", str(panda.path)]
    assert main(argv) == 2
    assert "prismatic" in capsys.readouterr().err
    argv += ["--lock", "panda_finger_joint1=0.01", "--lock", "panda_finger_joint2=0.01"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "held: panda_finger_joint1 = 0.01 m, panda_finger_joint2 = 0.01 m" in out


@pytest.mark.parametrize(
    ("value", "fragment"),
    [("joint1", "expected NAME=VALUE"), ("joint1=x", "is not a number"), ("j=nan", "not a finite")],
)
def test_bad_lock_option_is_a_usage_error(capsys, value, fragment):
    with pytest.raises(SystemExit) as info:
        main(["model", "--lock", value])
    assert info.value.code == 2
    assert fragment in capsys.readouterr().err


def test_a_joint_locked_twice_is_an_error(capsys):
    assert main(["model", "--lock", "joint1=0", "--lock", "joint1=1"]) == 2
    assert "--lock: joint1: given twice" in capsys.readouterr().err


def test_model_table_columns_stay_aligned_with_long_joint_names(capsys):
    arm = BY_ID["kinova"]
    assert main(["model", "--urdf", str(arm.path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    header = next(ln for ln in lines if ln.strip().startswith("joint"))
    rows = [ln for ln in lines if ln.strip().startswith("j2s6s200_joint_")]
    assert len(rows) == 6
    col = header.index("body kg") + len("body kg")  # right-aligned column ends here
    for row in rows:
        assert row[col - 1] != " " and row[col] == " "
    assert "moved kg" in header


def test_bounds_of_a_urdf_with_a_tip(capsys):
    arm = BY_ID["finger_edu"]
    argv = ["bounds", "--urdf", str(arm.path), "--tip", "finger_middle_link", "--json"]
    argv += ["--rel-tol", "0.05", "--budget", "2"]
    assert main(argv) == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["dof"] == 2 and rec["warnings"] == []


def test_report_lists_what_it_wrote(tmp_path, capsys, monkeypatch):
    from sfc_verify.report import render

    def fake_write(v, out, pdf=False):
        files = [tmp_path / "sfc-verify-report.md", tmp_path / "sfc-verify-report.json"]
        files += [tmp_path / "figures" / f"f{i}.png" for i in range(5)]
        return files

    monkeypatch.setattr(render, "write_report", fake_write)
    import sfc_verify.pipeline as pipeline

    class V:
        class record:  # noqa: N801 - a stand-in
            warnings: list = []

            class verdict:  # noqa: N801
                status, reason = "fails", "r"

    monkeypatch.setattr(pipeline, "verify", lambda *a, **k: V)
    assert main(["report", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "wrote 7 files to" in out
    assert "sfc-verify-report.md, sfc-verify-report.json, and 5 in figures/" in out
