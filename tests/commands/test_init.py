"""``sfc-verify init``: a complete, commented scenario on which check, simulate and report run
(exit 0 or 1, never 2), with a trajectory inside the limits, SFC outputs at or below the effort
limits and a step from the arm's fastest rate; on a 2-DOF and (slow) a 6-DOF arm of
example-robot-data."""

from __future__ import annotations

import json
import math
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
        main(
            ["report", "--scenario", str(out), "--out", str(tmp_path / "r")]
            + ["--no-simulate", "--no-certify"]
        )
        == 0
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


class _CosineArm:
    """Two uncoupled unit-inertia joints with gravity torque ``G`` cos(q_i) (N m): largest in the
    middle of the range [-1.5, 1.5] rad, half as large 1.05 rad away."""

    n = 2
    viscous = np.zeros(2)

    def __init__(self, G: float) -> None:
        self.G = G

    def g(self, q):
        return self.G * np.cos(np.asarray(q, dtype=float))

    def inverse_dynamics(self, q, dq, ddq):
        return np.asarray(ddq, dtype=float) + self.g(q)


def _cosine_scales(effort: float):
    from sfc_verify.scenario.starter import ArmScales

    rng = np.random.default_rng(1)
    return ArmScales(
        lower=np.full(2, -1.5),
        upper=np.full(2, 1.5),
        limited=np.ones(2, bool),
        velocity=np.full(2, 2.0),
        velocity_given=np.ones(2, bool),
        effort=np.full(2, effort),
        inertia=np.ones(2),
        gravity=np.full(2, 10.0),
        M_samples=np.array([np.eye(2)] * 41),
        q_samples=rng.uniform(-1.5, 1.5, (41, 2)),
    )


def test_the_trajectory_moves_off_centre_where_gravity_would_use_up_the_effort_limit():
    from sfc_verify.scenario.starter import (
        LOAD_SHARE,
        _trajectory,
        feedforward_peak,
        trajectory_centre,
    )

    arm, sc = _CosineArm(10.0), _cosine_scales(12.0)
    mid_share = float(np.max(feedforward_peak(arm, _trajectory("paper", sc)[0]) / 12.0))
    assert mid_share > LOAD_SHARE  # gravity 10 N m of 12 at the middle
    centre, rule = trajectory_centre(arm, "paper", sc)
    assert rule.startswith("moved from the middle")
    traj = _trajectory("paper", sc, centre)[0]
    share = float(np.max(feedforward_peak(arm, traj) / 12.0))
    assert share < 0.8 * mid_share
    assert f"{share:.0%}" in rule and f"{mid_share:.0%}" in rule
    for e in traj.extents():  # still inside the position limits
        assert -1.5 <= e.q_min.lower and e.q_max.upper <= 1.5
    # a light load: the middle of the range is kept, exactly
    light, rule = trajectory_centre(_CosineArm(1.0), "paper", sc)
    assert np.array_equal(light, np.zeros(2)) and rule == "the middle of the position range"


def test_init_moves_talos_arm_trajectory_where_its_shoulder_can_hold_it(tmp_path, capsys):
    """Talos's left shoulder needs 23.8 N m of feedforward (gravity) against a 22.3 N m limit
    in the middle of its range: init moves the trajectory and says so."""
    rc, out = _init(tmp_path, BY_ID["talos_left_arm"])
    assert rc == 0
    err = capsys.readouterr().err
    assert "Coulomb friction alone need" not in err
    text = out.read_text()
    assert "# centre: moved from the middle of the position range" in text
    sc = load_scenario(out)
    for j, e in zip(sc.robot.joints, sc.trajectory.extents(), strict=True):
        assert j.lower <= e.q_min.lower and e.q_max.upper <= j.upper


def test_the_sfc_breaks_the_urdf_coulomb_friction_within_the_stick_error(tmp_path):
    """SFC+FF has no integral action: its static error against Coulomb friction F_c is where
    |phi(q~, 0)| reaches F_c. init sizes each joint's error P1 so that this is at most
    STICK_ERROR_RAD (Z1: F_c = 1-2 N m on every joint; 7.9 deg steady RMS before the rule)."""
    from sfc_verify.fuzzy.evaluate import phi
    from sfc_verify.scenario.starter import STICK_ERROR_RAD

    arm = BY_ID["z1"]
    rc, out = _init(tmp_path, arm)
    assert rc == 0
    sc = load_scenario(out)
    text = out.read_text()
    for j, sfc in zip(sc.robot.joints, sc.sfc.joints, strict=True):
        assert j.friction > 0
        for sign in (1.0, -1.0):
            held = abs(float(phi(sfc, sign * STICK_ERROR_RAD, 0.0)))
            # the scenario stores Y1 and P1 to 6 significant digits: each within 5e-6 relative
            assert held >= j.friction * (1 - 1e-5), (j.name, held, j.friction)
    assert "slope Y1/P1 breaks the Coulomb friction" in text


def test_pd_gains_break_the_coulomb_friction_away_and_a_friction_bound_start_is_said(
    tmp_path, capsys
):
    """Allegro's index finger: Coulomb friction 5-12 N m against 15 N m effort limits. K_p,i is
    raised to F_c,i / STICK_ERROR_RAD (PD+FF has no integral action), and the joints whose
    friction and feedforward use up 80 % of the limit are named, with the friction as cause."""
    from sfc_verify.scenario.starter import STICK_ERROR_RAD

    rc, out = _init(tmp_path, BY_ID["allegro_index"])
    assert rc == 0
    err = capsys.readouterr().err
    sc = load_scenario(out)
    raw = tomllib.loads(out.read_text())
    kp = np.array(raw["controllers"]["pd_ff"]["kp_N_m_per_rad"])
    fc = np.array([j.friction for j in sc.robot.joints])
    assert (fc > 0).all()
    assert np.all(kp >= fc / STICK_ERROR_RAD * (1 - 1e-5))  # 6 significant digits in the file
    assert f"raised to F_c,i / {math.degrees(STICK_ERROR_RAD):g} deg" in out.read_text()
    assert "mostly its Coulomb friction, 12 N m" in err
