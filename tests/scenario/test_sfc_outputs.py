"""The SFC outputs ``sfc-verify init`` designs to condition (78a) (scenario/sfc_outputs.py): the
alpha_i formula of init's table against the toolkit's own Property-7 computation, the per-joint
rule, and two arms: one where every joint reaches alpha* = MARGIN x the design's k_h2 (MARGIN:
the PD+FF design's margin), one where a joint's effort limit is too small (named, with the
value it would need)."""

from __future__ import annotations

import re

import numpy as np
import pytest

from sfc_verify.cli import main
from sfc_verify.fuzzy.constants import joint_constants
from sfc_verify.fuzzy.spec import PAPER_RULES, SFCInput, SFCJoint, five_sets
from sfc_verify.resources import resolve_urdf
from sfc_verify.robot.model import RobotModel
from sfc_verify.scenario.load import load_scenario
from sfc_verify.scenario.sfc_outputs import sfc_outputs, table_alpha
from sfc_verify.scenario.starter import MAX_STEP_S, MIN_STEP_S, GainChoice, design
from sfc_verify.stability.pdff_design import MARGIN, design_gains


def _joint(err: np.ndarray, rate: np.ndarray, y1: float, y2: float) -> SFCJoint:
    """An SFC joint of init's table shape: partitions P0..P3 (rad, rad/s), singletons 0, Y1, Y2."""
    outs = (("NB", -y2), ("NS", -y1), ("Z", 0.0), ("PS", y1), ("PB", y2))
    return SFCJoint(
        0,
        SFCInput("error", "rad", five_sets(err)),
        SFCInput("rate", "rad/s", five_sets(rate)),
        outs,
        PAPER_RULES,
    )


@pytest.mark.parametrize("seed", range(8))
def test_table_alpha_is_the_toolkits_property_7_infimum(seed):
    """min(Y1, Y2 - Y1) min(1, 1/P1) against fuzzy.constants' cell-wise alpha, on random
    outputs (Y1 below and above Y2/2) and error P1 on both sides of 1 rad."""
    rng = np.random.default_rng(seed)
    y2 = float(rng.uniform(0.1, 300.0))
    y1 = float(rng.uniform(0.02, 0.98)) * y2
    p1 = float(np.exp(rng.uniform(np.log(0.005), np.log(4.0))))
    p1r = float(np.exp(rng.uniform(np.log(0.05), np.log(5.0))))
    err = p1 * np.array([0.0, 1.0, 5.0, 15.0])
    rate = p1r * np.array([0.0, 1.0, 2.0, 7.0])
    alpha = joint_constants(_joint(err, rate, y1, y2)).alpha.value
    assert table_alpha(y1, y2, p1) == pytest.approx(alpha, rel=1e-12)
    assert alpha <= y2 / 2 * (1 + 1e-12)  # the bound init's warning states


def test_the_rule_keeps_raises_or_names_each_joint():
    """Joint 0 meets alpha* already (kept), joint 1 is raised (Y1 = alpha*, Y2 >= 2 alpha*),
    joint 2's limit is below 2 alpha* (kept, named), joint 3 has no limit (raised)."""
    need = np.array([100.0, 1.0, 1.0, 1.0])
    grav = np.array([40.0, 0.5, 0.5, 0.5])
    zero = np.zeros(4)
    effort = np.array([500.0, 50.0, 15.0, np.inf])
    before = sfc_outputs(need, grav, zero, effort, None)
    after = sfc_outputs(need, grav, zero, effort, 10.0)
    assert before.target is None and not before.short
    assert before.y1[0] >= 10.0  # 1.5 x 40 N m of gravity
    np.testing.assert_array_equal(after.y1[[0, 2]], before.y1[[0, 2]])
    np.testing.assert_array_equal(after.y2[[0, 2]], before.y2[[0, 2]])
    np.testing.assert_array_equal(after.y1[[1, 3]], [10.0, 10.0])
    np.testing.assert_array_equal(after.y2[[1, 3]], [20.0, 20.0])
    assert after.short == (2,)
    assert "it would need an effort limit of 20 N m" in after.rules[2]
    assert "Y1 = alpha* = 10 N m" in after.rules[1]
    assert "within the effort limit 50 N m" in after.rules[1]
    assert "no effort limit: alpha* is always reachable" in after.rules[3]
    assert "alpha_i = Y1 >= alpha*" in after.rules[0]
    assert np.all(after.y1 <= 0.5 * after.y2) and np.all(after.y2 <= effort)


def _cicese(tmp_path, efforts: tuple[float, float]):
    """The paper's arm with other effort limits (N m) on joints 1 and 2."""
    text = resolve_urdf("cicese_2dof").read_text()
    text = text.replace('effort="150"', f'effort="{efforts[0]:g}"')
    text = text.replace('effort="15"', f'effort="{efforts[1]:g}"')
    path = tmp_path / "arm.urdf"
    path.write_text(text)
    return path, RobotModel.from_urdf(path)


def _init_gains(robot, traj, inertia) -> GainChoice:
    g = design_gains(robot, traj, inertia)
    return GainChoice(g.kp, g.kv, g.rule, g.used.k_h2, MARGIN)  # as init passes them


def _designed_alpha(st) -> np.ndarray:
    """alpha_i of the designed SFC by fuzzy.constants (not the formula)."""
    return np.array(
        [
            joint_constants(
                _joint(st.error_partition[i], st.rate_partition[i], *st.output[i, 1:])
            ).alpha.value
            for i in range(len(st.output))
        ]
    )


def test_where_the_limits_allow_every_joint_meets_the_78a_target(tmp_path, capsys):
    """With 1000 N m limits the paper's arm reaches alpha* on both joints (its 150 / 15 N m
    do not: 2 alpha* is about 374 N m), and init says no (78a) finding."""
    path, robot = _cicese(tmp_path, (1000.0, 1000.0))
    st = design(robot, pd_gains=_init_gains)
    k_h2 = design_gains(robot, st.trajectory, st.scales.inertia).used.k_h2
    assert st.alpha_target == pytest.approx(MARGIN * k_h2, rel=1e-12)
    alpha = _designed_alpha(st)
    assert np.all(alpha >= st.alpha_target * (1 - 1e-12)), (alpha, st.alpha_target)
    np.testing.assert_allclose(st.alpha, alpha, rtol=1e-12)
    assert not st.alpha_short and np.all(st.output[:, 2] <= 1000.0)
    # Delta = 0.005 Y2 follows the raised Y2; the step rule still gives a step it accepts
    np.testing.assert_allclose(st.delta, 0.005 * st.output[:, 2])
    assert MIN_STEP_S <= st.step_s <= MAX_STEP_S
    out = tmp_path / "arm.toml"
    assert main(["init", "--urdf", str(path), "--out", str(out)]) == 0
    assert "condition (78a)" not in capsys.readouterr().err
    text = re.sub(r"\s*\n#\s+", " ", out.read_text())  # wrapped comments joined
    assert text.count("for (78a) (alpha_i = Y1)") + text.count("alpha_i = Y1 >= alpha*") == 2
    sc = load_scenario(out)  # the file stores 6 significant digits
    for j in sc.sfc.joints:
        assert joint_constants(j).alpha.value >= st.alpha_target * (1 - 1e-5)


def test_a_joint_whose_limit_is_too_small_is_named_and_the_others_meet_the_target(tmp_path, capsys):
    """Joint 1 at 1000 N m reaches alpha*; joint 2 keeps the paper's 15 N m, below 2 alpha*:
    it keeps the acceleration rule, and the warning and its comment name it, its limit and
    the 2 alpha* it would need."""
    path, robot = _cicese(tmp_path, (1000.0, 15.0))
    st = design(robot, pd_gains=_init_gains)
    alpha = _designed_alpha(st)
    assert st.alpha_short == (1,)
    assert alpha[0] >= st.alpha_target * (1 - 1e-12) and alpha[1] < st.alpha_target
    assert st.output[1, 2] <= 15.0
    out = tmp_path / "arm.toml"
    assert main(["init", "--urdf", str(path), "--out", str(out)]) == 0
    err = capsys.readouterr().err
    need = f"{2 * st.alpha_target:.4g} N m"
    line = next(x for x in err.splitlines() if "condition (78a)" in x)
    assert "'joint2' (15 N m)" in line and need in line and "'joint1'" not in line
    assert "the other joints meet alpha*" in line
    assert f"target alpha* = {MARGIN:g} k_h2 = {st.alpha_target:.4g} N m" in line  # init's margin
    text = out.read_text()
    flat = re.sub(r"\s*\n#\s+", " ", text)  # the comments wrapped at 94 characters, joined
    assert f"it would need an effort limit of {need}" in flat
    assert "FINDING: condition (78a)" in text.split("schema =")[0]
