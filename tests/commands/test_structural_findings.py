"""Structural findings said first: an arm without viscous friction makes (78b) fail for every
gamma (init, check and the report's first lines say so, with the friction needed); joints that
look like a gripper's get a suggested --lock from init."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import numpy as np
from robot_corpus import BY_ID
from toml_support import dumps

from sfc_verify.cli import main
from sfc_verify.resources import sim_dir
from sfc_verify.scenario.starter import ArmScales, gripper_like

REPO = Path(__file__).resolve().parents[2]


def test_init_suggests_locking_the_gripper_and_says_damping_is_missing(tmp_path, capsys):
    arm = BY_ID["so100"]  # no <dynamics damping>, a joint named "gripper"
    out = tmp_path / "so100.toml"
    assert main(["init", "--urdf", str(arm.path), "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "--lock gripper=0" in err
    assert "no <dynamics damping>" in err and "(78b) fails for every gamma" in err
    head = out.read_text().split("schema =")[0]
    assert "FINDING: joint 'gripper': looks like a gripper joint" in head
    assert "FINDING: robot.joints:" in head
    # locked as suggested: no gripper finding any more
    assert (
        main(["init", "--urdf", str(arm.path), "--lock", "gripper=0", "--force", "--out", str(out)])
        == 0
    )
    assert "--lock gripper" not in capsys.readouterr().err


def test_a_joint_moving_almost_nothing_looks_like_a_gripper():
    class J:
        def __init__(self, name):
            self.name = name

    class R:
        joints = [J("shoulder"), J("elbow"), J("tool")]

    M = np.array([np.diag([2.0, 0.5, 1e-4])] * 3)
    scales = ArmScales(
        lower=np.array([-1.0, -1.0, 0.2]),
        upper=np.array([1.0, 1.0, 0.6]),
        limited=np.array([True, True, True]),
        velocity=np.ones(3),
        velocity_given=np.ones(3, bool),
        effort=np.ones(3),
        inertia=np.ones(3),
        gravity=np.ones(3),
        M_samples=M,
    )
    found = gripper_like(R(), scales)
    assert [(n, v) for n, v, _ in found] == [("tool", 0.4)]  # 0 is outside [0.2, 0.6]: the middle
    assert "below 0.001 x the arm's largest" in found[0][2]


def test_check_and_report_say_first_that_no_damping_rules_out_78b(tmp_path, capsys):
    raw = tomllib.loads((sim_dir() / "paper_cicese.toml").read_text())
    raw["robot"]["urdf"] = "cicese_2dof"
    for j in ("joint1", "joint2"):
        raw["robot"]["joints"][j]["viscous_N_m_s_per_rad"] = 0.0
    raw["plant"]["viscous_N_m_s_per_rad"] = [0.0, 0.0]
    path = tmp_path / "bare.toml"
    path.write_text(dumps(raw))
    assert main(["check", "--scenario", str(path)]) == 1
    lines = capsys.readouterr().out.splitlines()
    assert lines[1].startswith("  STRUCTURAL FINDING: joint(s) 'joint1', 'joint2' have no viscous")
    assert "(78b) fails for every gamma" in lines[1] and "what-if" in lines[1]
    assert (
        main(
            ["report", "--scenario", str(path), "--out", str(tmp_path / "r")]
            + ["--no-simulate", "--no-certify"]
        )
        == 0
    )
    capsys.readouterr()
    rec = json.loads((tmp_path / "r" / "sfc-verify-report.json").read_text())
    assert rec["warnings"][0]["code"] == "structure.no-damping"
    assert {c["id"]: c for c in rec["conditions"]["tight"]}["78b"]["status"] == "fails"
    md = (tmp_path / "r" / "sfc-verify-report.md").read_text()
    first = md.split("## Verdict", 1)[1].strip().splitlines()[0]
    assert first.startswith("**Structural finding: joint(s) 'joint1', 'joint2' have no viscous")
    # the bundled arm has damping: no such finding in the committed report of the default
    rec = json.loads((REPO / "reports" / "sfc-verify-report.json").read_text())
    assert not [w for w in rec["warnings"] if w["code"] == "structure.no-damping"]


def test_78a_out_of_reach_of_the_torque_limits_is_a_structural_finding(tmp_path):
    """The paper's arm: tight k_h2 = 122.7 N m >= 15 N m (joint 2), and alpha_i <= delta_i <=
    effort_i for any table, so no SFC within the limits meets (78a); with 1000 N m limits it is
    not said."""
    from sfc_verify.pipeline import verify

    raw = tomllib.loads((sim_dir() / "paper_cicese.toml").read_text())
    raw["robot"]["urdf"] = "cicese_2dof"
    raw["analysis"]["simulate"] = False
    path = tmp_path / "p.toml"
    path.write_text(dumps(raw))
    rec = verify(path).record
    found = [w for w in rec.warnings if w.code == "structure.78a-torque-limit"]
    assert len(found) == 1 and "joint 'joint2' has 15 N m" in found[0].message
    kh2 = rec.condition_inputs["tight"]["k_h2"].value
    assert kh2 >= 15.0 and f"k_h2 = {kh2:.4g} N m" in found[0].message
    assert "lambda_min{A} <= 15 N m" in found[0].message
    for j in ("joint1", "joint2"):
        raw["robot"]["joints"][j]["effort_N_m"] = 1000.0
    path.write_text(dumps(raw))
    rec = verify(path).record
    assert not [w for w in rec.warnings if w.code == "structure.78a-torque-limit"]


def test_init_says_what_the_torque_limits_rule_out(tmp_path, capsys):
    """UR5: the design's k_h2 (~324 N m, sampled x 1.5) is above 150 / 2 and 28 / 2 N m, so no
    SFC within the limits meets (78a) on any joint (all six named); PD+FF's K_p saturates the
    wrists beyond a small error. SO-100 (35 N m limits, k_h2 ~3.7 N m): no (78a) finding."""
    out = tmp_path / "ur5.toml"
    assert main(["init", "--urdf", str(BY_ID["ur5"].path), "--out", str(out)]) == 0
    err = capsys.readouterr().err
    line = next(x for x in err.splitlines() if "(78a) lambda_min{A} > k_h2" in x)
    assert "'wrist_1_joint' (28 N m)" in line and "'shoulder_pan_joint' (150 N m)" in line
    assert "alpha_i <= Y2_i / 2 <= effort_i / 2" in line and "the other joints" not in line
    assert "saturates joint 'wrist_1_joint'" in err
    head = out.read_text().split("schema =")[0]
    assert "FINDING: condition (78a)" in head and "FINDING: controllers.pd_ff" in head
    arm = BY_ID["so100"]
    argv = ["init", "--urdf", str(arm.path), "--lock", "gripper=0", "--out", str(tmp_path / "s")]
    assert main(argv) == 0
    assert "(78a) lambda_min{A} > k_h2" not in capsys.readouterr().err


def test_a_light_wrist_is_not_called_a_gripper():
    """A joint flagged by its inertia alone (UR10's wrist_3 moves 5e-4 of 6.8 kg m^2) gets the
    --lock suggestion worded as a question, not "looks like a gripper joint"; a joint flagged by
    its name keeps that wording."""
    from types import SimpleNamespace

    from sfc_verify.commands.init import structural

    class J:
        def __init__(self, name):
            self.name, self.damping = name, 1.0

    M = np.array([np.diag([2.0, 0.5, 1e-4, 1e-4])] * 3)
    scales = ArmScales(
        lower=-np.ones(4),
        upper=np.ones(4),
        limited=np.ones(4, bool),
        velocity=np.ones(4),
        velocity_given=np.ones(4, bool),
        effort=np.ones(4),
        inertia=np.ones(4),
        gravity=np.ones(4),
        M_samples=M,
    )
    robot = SimpleNamespace(joints=[J("shoulder"), J("elbow"), J("wrist_3"), J("finger")])
    msgs = {w.element: w.problem for w in structural(robot, SimpleNamespace(scales=scales), None)}
    assert "moves almost no inertia" in msgs["joint 'wrist_3'"]
    assert "looks like a gripper" not in msgs["joint 'wrist_3'"]
    assert "--lock wrist_3=0" in msgs["joint 'wrist_3'"]
    assert msgs["joint 'finger'"].startswith("looks like a gripper joint (its name contains")


def test_a_search_stopped_by_the_clock_is_warned_about():
    """budget_s, not max_boxes, ended a search: check warns analysis.budget-stopped naming the
    constants (init scenarios had budget_s = 10 s, and Kinova's k_C1 stopped after 8 boxes); a
    run whose searches all ended on their box budget or gap gets no such warning."""
    from pathlib import Path
    from types import SimpleNamespace

    from sfc_verify.pipeline import budget_warnings

    def res(note):
        return SimpleNamespace(note=note)

    sc = SimpleNamespace(path=Path("/tmp/arm.toml"), analysis=SimpleNamespace(budget_s=10.0))
    clean = SimpleNamespace(results={"k_M": {"book": res("12 boxes"), "tight": res("done")}})
    assert budget_warnings(clean, sc) == ()
    stopped = SimpleNamespace(
        results={
            "k_M": {"book": res(""), "tight": res("x")},
            "k_C1": {"book": res(""), "tight": res("8 boxes; stopped by the wall-clock budget_s")},
            "lambda_min_M": {"tight": res("pivots: wall-clock budget spent")},
        }
    )
    (w,) = budget_warnings(stopped, sc)
    assert w.code == "analysis.budget-stopped" and w.element == "analysis.budget_s"
    assert "k_C1, lambda_min_M" in w.problem and "10 s" in w.problem and "k_M" not in w.problem


def test_init_writes_an_outer_clock_stop_not_a_binding_one(tmp_path):
    arm = BY_ID["asr_twodofs"]
    out = tmp_path / "a.toml"
    assert main(["init", "--urdf", str(arm.path), "--out", str(out)]) == 0
    assert tomllib.loads(out.read_text())["analysis"]["budget_s"] == 600.0
