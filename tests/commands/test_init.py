"""``sfc-verify init``: a complete, commented scenario on which check, simulate and report run
(exit 0 or 1, never 2), with a trajectory inside the limits, SFC outputs at or below the effort
limits and a step from the arm's fastest rate; on a 2-DOF and (slow) a 6-DOF arm of
example-robot-data."""

from __future__ import annotations

import json
import re
import tomllib

import numpy as np
import pytest
from robot_corpus import BY_ID

from sfc_verify.cli import main
from sfc_verify.scenario.load import load_scenario
from sfc_verify.scenario.starter import SPEED_SHARE


def _init(tmp_path, arm, *extra) -> tuple[int, str]:
    out = tmp_path / f"{arm.id}.toml"
    argv = ["init", "--urdf", str(arm.path), "--out", str(out), *extra]
    for name, value in arm.lock.items():
        argv += ["--lock", f"{name}={value}"]
    if arm.tip:
        argv += ["--tip", arm.tip]
    return main(argv), out


def test_every_key_has_a_comment(tmp_path):
    rc, out = _init(tmp_path, BY_ID["double_pendulum"])
    assert rc == 0
    text = out.read_text()
    for line in text.splitlines():
        if re.match(r"^[a-z_]+ = ", line) and not line.rstrip().endswith("["):
            assert "#" in line.split("=", 1)[1], line
    raw = tomllib.loads(text)
    assert {"robot", "trajectory", "sfc", "controllers", "plant", "simulation", "analysis"} <= set(
        raw
    )


@pytest.mark.parametrize("kind", ["paper", "fourier", "quintic", "samples"])
def test_generated_scenario_respects_the_limits(tmp_path, kind):
    arm = BY_ID["finger_edu"]
    rc, out = _init(tmp_path, arm, "--trajectory", kind)
    assert rc == 0
    sc = load_scenario(out)
    codes = [w.code for w in sc.warnings]
    assert not [c for c in codes if c.startswith(("trajectory.", "sfc.", "plant.", "simulation."))]
    for j, e in zip(sc.robot.joints, sc.trajectory.extents(), strict=True):
        assert j.lower <= e.q_min.lower and e.q_max.upper <= j.upper
        assert e.speed.upper <= SPEED_SHARE * j.velocity * (1 + 1e-9)
    for j, sfc in zip(sc.robot.joints, sc.sfc.joints, strict=True):
        assert max(abs(v) for _, v in sfc.outputs) <= j.effort
    plant = sc.plant
    assert np.array_equal(plant.viscous, sc.robot.viscous)
    assert np.array_equal(plant.coulomb_positive, sc.robot.coulomb)
    if kind == "samples":
        assert (tmp_path / f"{arm.id}.samples.csv").is_file()


def test_check_simulate_and_report_run_on_a_2dof_arm(tmp_path, capsys):
    rc, out = _init(tmp_path, BY_ID["asr_twodofs"])
    assert rc == 0
    capsys.readouterr()
    assert main(["check", "--scenario", str(out), "--json"]) in (0, 1)
    rec = json.loads(capsys.readouterr().out)
    assert rec["verdict"]["status"] in ("proven", "fails", "unproven")
    assert isinstance(rec["warnings"], list)
    assert main(["simulate", "--scenario", str(out), "--json"]) == 0
    sim = json.loads(capsys.readouterr().out)
    for m in sim["controllers"].values():
        assert all(np.isfinite(m["rms_deg"]["total"]))
    assert (
        main(["report", "--scenario", str(out), "--out", str(tmp_path / "r"), "--no-simulate"]) == 0
    )
    assert (tmp_path / "r" / "sfc-verify-report.md").is_file()


@pytest.mark.slow
def test_check_runs_on_a_6dof_arm(tmp_path, capsys):
    rc, out = _init(tmp_path, BY_ID["ur5"])
    assert rc == 0
    # a small work budget: this pins that check runs on what init writes, not how tight it is
    assert main(["check", "--scenario", str(out), "--max-boxes", "5000"]) in (0, 1)
    assert "verdict:" in capsys.readouterr().out


def test_init_to_stdout_and_refusals(tmp_path, capsys):
    arm = BY_ID["double_pendulum"]
    assert main(["init", "--urdf", str(arm.path)]) == 0
    text = capsys.readouterr().out
    assert tomllib.loads(text)["robot"]["urdf"] == str(arm.path.resolve())
    out = tmp_path / "x.toml"
    out.write_text("keep")
    assert main(["init", "--urdf", str(arm.path), "--out", str(out)]) == 2
    assert "exists (use --force" in capsys.readouterr().err and out.read_text() == "keep"
    assert main(["init", "--urdf", str(arm.path), "--trajectory", "samples"]) == 2
    assert "needs --out" in capsys.readouterr().err
    assert (
        main(["init", "--urdf", str(BY_ID["panda"].path), "--out", str(tmp_path / "p.toml")]) == 2
    )
    assert "prismatic joints are accepted only when locked" in capsys.readouterr().err
    assert not (tmp_path / "p.toml").exists()


def test_init_passes_the_locks_and_the_tip_into_the_scenario(tmp_path):
    rc, out = _init(tmp_path, BY_ID["baxter_left"])
    assert rc == 0
    raw = tomllib.loads(out.read_text())
    assert raw["robot"]["tip"] == "left_gripper"
    sc = load_scenario(out)
    assert sc.robot.n == 7 and sc.robot.arm.tip == "left_gripper"


def test_init_out_through_a_symlink_replaces_the_file_it_points_to(tmp_path):
    """--out is written atomically (outdir.atomic_file): a symlink keeps pointing at the new
    scenario, and nothing is left beside it."""
    arm = BY_ID["double_pendulum"]
    real = tmp_path / "real.toml"
    real.write_text("old\n")
    link = tmp_path / "link.toml"
    link.symlink_to(real)
    argv = ["init", "--urdf", str(arm.path), "--out", str(link), "--force"]
    assert main(argv) == 0
    assert link.is_symlink() and real.read_text().startswith("#")
    assert load_scenario(link).robot.n == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.toml", "real.toml"]
