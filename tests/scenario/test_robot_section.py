"""The ``[robot]`` section: lock, tip, angle_unit, per-joint overrides, and the command line's
--lock / --tip over them."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest
from robot_corpus import BY_ID

from sfc_verify.errors import InputError
from sfc_verify.resources import sim_dir
from sfc_verify.scenario.load import scenario_from_table

BASE = tomllib.loads((sim_dir() / "paper_cicese.toml").read_text())


def scenario(tmp_path, robot: dict, **sections):
    raw = dict(BASE, robot=robot, **sections)
    return scenario_from_table(raw, tmp_path / "s.toml")


def test_overrides_replace_the_urdf_values_and_reach_the_analysis(tmp_path):
    sc = scenario(
        tmp_path,
        {
            "urdf": "cicese_2dof",
            "angle_unit": "deg",
            "joints": {
                "joint2": {
                    "effort_N_m": 20.0,
                    "velocity": 720.0,
                    "position_limits": [-170, 170],
                    "viscous_N_m_s_per_rad": 0.3,
                    "coulomb_N_m": 2.0,
                }
            },
        },
    )
    j2 = sc.robot.joints[1]
    assert j2.effort == 20.0 and j2.velocity == pytest.approx(4 * math.pi)
    assert (j2.lower, j2.upper) == pytest.approx((-math.radians(170), math.radians(170)))
    assert sc.robot.viscous.tolist() == [2.288, 0.3]
    assert sc.robot.coulomb.tolist() == [7.17, 2.0]
    assert sc.robot.effort_limit.tolist() == [150.0, 20.0]
    # [plant] defaults follow the model, and the saturation uses the new limit
    sc2 = scenario(tmp_path, {"urdf": "cicese_2dof", "joints": {"joint2": {"effort_N_m": 20.0}}})
    assert sc2.plant.effort_limit.tolist() == [150.0, 20.0]


@pytest.mark.parametrize(
    ("joints", "key", "fragment"),
    [
        ({"nope": {"effort_N_m": 1.0}}, "robot.joints.nope", "not a movable joint of the arm"),
        ({"joint1": {"effort": 1.0}}, "robot.joints.joint1.effort", "unknown key"),
        ({"joint1": {"effort_N_m": -1.0}}, "robot.joints.joint1.effort_N_m", "must be > 0"),
        ({"joint1": {"position_limits": [1, -1]}}, "robot.joints.joint1.position_limits", "below"),
        ({"joint1": 3}, "robot.joints.joint1", "must be a table"),
        ({"joint1": {"velocity": "unknown"}}, "robot.joints.joint1.velocity", '"none"'),
        ({"joint1": {"velocity": 0.0}}, "robot.joints.joint1.velocity", "must be > 0"),
    ],
)
def test_bad_overrides_name_the_key(tmp_path, joints, key, fragment):
    with pytest.raises(InputError, match=fragment) as info:
        scenario(tmp_path, {"urdf": "cicese_2dof", "joints": joints})
    assert f": {key}: " in str(info.value)


def test_placeholder_warning_is_dropped_when_the_scenario_gives_the_value(tmp_path):
    arm = BY_ID["double_pendulum"]
    traj = {
        "kind": "quintic",
        "angle_unit": "rad",
        "times_s": [0, 2],
        "waypoints": [[0, 0], [0.3, 0.3]],
    }
    raw = {k: v for k, v in BASE.items() if k not in ("sfc", "controllers", "plant", "simulation")}
    raw["trajectory"] = traj
    raw["robot"] = {"urdf": str(arm.path)}
    codes = [w.code for w in scenario_from_table(raw, tmp_path / "s.toml").robot.warnings]
    assert codes.count("urdf.placeholder-effort") == 2
    raw["robot"]["joints"] = {"joint1": {"effort_N_m": 1.0}}
    codes = [w.code for w in scenario_from_table(raw, tmp_path / "s.toml").robot.warnings]
    assert codes.count("urdf.placeholder-effort") == 1


def test_velocity_none_states_an_unknown_limit_without_the_placeholder_warning(tmp_path):
    """The bundled URDF carries velocity="0" (unpublished): alone it is warned about; the
    scenario's velocity = "none" states the limit as not known (inf) and the warning goes."""
    codes = [
        w.code for w in scenario(tmp_path, {"urdf": "cicese_2dof"}).robot.warnings
    ]  # no [robot.joints]: the URDF's placeholders
    assert codes.count("urdf.placeholder-velocity") == 2
    sc = scenario(tmp_path, {"urdf": "cicese_2dof", "joints": {"joint1": {"velocity": "none"}}})
    assert math.isinf(sc.robot.joints[0].velocity)
    codes = [w.code for w in sc.robot.warnings]
    assert codes.count("urdf.placeholder-velocity") == 1


def test_every_bundled_scenario_loads_without_a_warning_about_the_bundled_urdf(tmp_path):
    for path in sorted(sim_dir().glob("paper_cicese*.toml")):
        sc = scenario_from_table(tomllib.loads(path.read_text()), path)
        assert not [w.code for w in sc.warnings if w.code.startswith("urdf.")], path.name
        assert all(math.isinf(j.velocity) for j in sc.robot.joints)


def _arm_only(robot: dict, n: int) -> dict:
    raw = {"schema": BASE["schema"], "robot": robot}
    raw["trajectory"] = {
        "kind": "quintic",
        "angle_unit": "rad",
        "times_s": [0, 1],
        "waypoints": [[0.0] * n, [0.1] * n],
    }
    return raw


def test_lock_and_tip_from_the_scenario_and_the_command_line(tmp_path):
    arm = BY_ID["baxter_left"]
    raw = _arm_only({"urdf": str(arm.path), "tip": "left_gripper"}, 7)
    sc = scenario_from_table(raw, tmp_path / "s.toml")
    assert sc.robot.n == 7 and sc.robot.arm.tip == "left_gripper"
    # the scenario's lock in degrees for a revolute joint, metres for a prismatic one
    raw["robot"].update(angle_unit="deg", lock={"right_s0": 30.0, "l_gripper_l_finger_joint": 0.01})
    held = {
        lj.name: lj.value for lj in scenario_from_table(raw, tmp_path / "s.toml").robot.arm.locked
    }
    assert held["right_s0"] == pytest.approx(math.radians(30))
    assert held["l_gripper_l_finger_joint"] == pytest.approx(0.01)
    # the command line's lock (rad) and tip take precedence
    sc = scenario_from_table(raw, tmp_path / "s.toml", lock={"right_s0": 0.2})
    held = {lj.name: lj.value for lj in sc.robot.arm.locked}
    assert held["right_s0"] == 0.2 and sc.robot.arm.tip == "left_gripper"
    raw["robot"].pop("lock")
    sc = scenario_from_table(raw, tmp_path / "s.toml", tip="right_gripper")
    assert sc.robot.arm.tip == "right_gripper"
    assert [j.name for j in sc.robot.joints][0] == "right_s0"


def test_lock_errors_name_where_the_lock_was_given(tmp_path):
    raw = _arm_only({"urdf": "cicese_2dof", "lock": {"nope": 1.0}}, 2)
    with pytest.raises(InputError) as info:
        scenario_from_table(raw, tmp_path / "s.toml")
    assert str(info.value).startswith(f"{tmp_path / 's.toml'}: robot.lock.nope: no joint named")
    raw["robot"]["lock"] = {}
    with pytest.raises(InputError) as info:
        scenario_from_table(raw, tmp_path / "s.toml", lock={"nope": 1.0})
    assert str(info.value).startswith("--lock: nope: no joint named")
    with pytest.raises(InputError, match=r"robot.tip: no link named 'x'"):
        scenario_from_table(dict(raw, robot={"urdf": "cicese_2dof", "tip": "x"}), tmp_path / "s")


def test_a_trajectory_with_the_wrong_number_of_joints_is_an_error(tmp_path):
    raw = _arm_only({"urdf": "cicese_2dof"}, 3)
    with pytest.raises(InputError, match="has 3 joints, the arm cicese_2dof"):
        scenario_from_table(raw, tmp_path / "s.toml")
    assert np.isfinite(0)
