"""The URDF intake on what real files contain: massless frames, fixed side branches, locked joints,
a tip, semi-definite inertias, exporter placeholders, and every problem of a file in one run; plus
the hostile files of issue 13 (deep nesting, huge fixed chains, disconnected cycles)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import sfc_verify
from sfc_verify.cli import main
from sfc_verify.errors import InputError, InputErrors
from sfc_verify.robot.model import RobotModel
from sfc_verify.robot.urdf import MAX_LINKS, MAX_XML_DEPTH, load_urdf
from sfc_verify.robot.urdf_read import MAX_JOINTS

ROOT = Path(sfc_verify.__file__).resolve().parent.parent  # where sfc_verify is importable


def inertial(mass: float, ixx=0.01, iyy=0.01, izz=0.01, xyz="0 0 -0.2", ixy=0.0) -> str:
    return (
        f'<inertial><origin xyz="{xyz}" rpy="0 0 0"/><mass value="{mass}"/>'
        f'<inertia ixx="{ixx}" ixy="{ixy}" ixz="0" iyy="{iyy}" iyz="0" izz="{izz}"/></inertial>'
    )


def link(name: str, body: str = "") -> str:
    return f'<link name="{name}">{body}</link>'


def joint(
    name: str,
    parent: str,
    child: str,
    type_: str = "revolute",
    xyz: str = "0 0 -0.5",
    limit: str = 'lower="-3" upper="3" effort="50" velocity="4"',
    extra: str = "",
) -> str:
    lim = f"<limit {limit}/>" if limit and type_ != "fixed" else ""
    axis = '<axis xyz="0 1 0"/>' if type_ != "fixed" else ""
    return (
        f'<joint name="{name}" type="{type_}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{xyz}" rpy="0 0 0"/>{axis}{lim}{extra}</joint>'
    )


def robot(*parts: str) -> str:
    return '<?xml version="1.0"?><robot name="test">' + "".join(parts) + "</robot>"


#: A 2-DOF pendulum: massless root, two links with mass.
ARM = [
    link("base"),
    joint("j1", "base", "l1", xyz="0 0 0"),
    link("l1", inertial(2.0)),
    joint("j2", "l1", "l2"),
    link("l2", inertial(1.0)),
]


def write(tmp_path: Path, *parts: str, name: str = "arm.urdf") -> Path:
    p = tmp_path / name
    p.write_text(robot(*parts))
    return p


def problems(exc: InputError) -> list[str]:
    return [str(e) for e in getattr(exc, "errors", (exc,))]


# -- what real files contain ----------------------------------------------------------------------


def test_massless_frames_on_fixed_joints_change_nothing(tmp_path):
    """A world link, a massless tool frame and a link without <inertial> (as in UR, Panda, Kinova
    files) load, and the dynamics are those of the bare arm."""
    bare = RobotModel.from_urdf(write(tmp_path, *ARM, name="bare.urdf"))
    framed = RobotModel.from_urdf(
        write(
            tmp_path,
            link("world"),
            joint("world_joint", "world", "base", "fixed", xyz="0 0 0"),
            *ARM,
            joint("tool_joint", "l2", "tool0", "fixed", xyz="0 0 -0.3"),
            link("tool0", inertial(0.0, 0, 0, 0)),
            joint("flange_joint", "tool0", "flange", "fixed"),
            link("flange"),
            name="framed.urdf",
        )
    )
    assert framed.n == 2 and not framed.warnings
    q = np.array([0.3, -1.1])
    np.testing.assert_allclose(framed.M(q), bare.M(q), rtol=0, atol=1e-14)
    np.testing.assert_allclose(framed.g(q), bare.g(q), rtol=0, atol=1e-14)


def test_fixed_link_with_mass_is_merged_into_its_parent_body(tmp_path):
    r = RobotModel.from_urdf(
        write(
            tmp_path,
            *ARM,
            joint("sensor_joint", "l2", "sensor", "fixed", xyz="0.1 0 -0.3"),
            link("sensor", inertial(0.5, xyz="0 0 0")),
        )
    )
    np.testing.assert_allclose(r.body_masses, [2.0, 1.5])
    np.testing.assert_allclose(r.moved_masses, [3.5, 1.5])


def test_side_branch_of_fixed_joints_is_accepted(tmp_path):
    r = RobotModel.from_urdf(
        write(
            tmp_path,
            *ARM,
            joint("cam_joint", "l1", "camera", "fixed", xyz="0.05 0 0"),
            link("camera", inertial(0.2, xyz="0 0 0")),
            joint("cam_optical", "camera", "camera_optical", "fixed"),
            link("camera_optical"),
        )
    )
    assert [j.name for j in r.joints] == ["j1", "j2"]


BRANCHED = [
    *ARM,
    joint("finger", "l2", "f1", xyz="0 0 -0.3"),
    link("f1", inertial(0.1)),
    joint("other", "l1", "o1", xyz="0.1 0 0"),
    link("o1", inertial(0.3)),
]


def test_movable_side_branch_is_an_error_that_says_how_to_pick_the_arm(tmp_path):
    with pytest.raises(InputError) as info:
        load_urdf(write(tmp_path, *BRANCHED))
    msg = str(info.value)
    assert "link 'l1'" in msg and "not one serial chain" in msg
    assert "--tip LINK" in msg and "--lock NAME=VALUE" in msg


def test_lock_removes_the_joint_and_holds_its_body(tmp_path):
    path = write(tmp_path, *BRANCHED)
    r = RobotModel.from_urdf(path, lock={"other": 0.4})
    assert [j.name for j in r.joints] == ["j1", "j2", "finger"]
    assert [(lj.name, lj.value, lj.reason) for lj in r.arm.locked] == [("other", 0.4, "lock")]
    # the held branch's mass moves with joint 1
    assert r.body_masses[0] == pytest.approx(2.3)
    # and it is held where asked: gravity on joint 1 depends on the lock value
    r0 = RobotModel.from_urdf(path, lock={"other": 0.0})
    assert abs(r.g(np.zeros(3))[0] - r0.g(np.zeros(3))[0]) > 1e-6


def test_tip_picks_the_chain_and_holds_every_other_joint_at_zero(tmp_path):
    path = write(tmp_path, *BRANCHED)
    r = RobotModel.from_urdf(path, tip="l2")
    assert [j.name for j in r.joints] == ["j1", "j2"]
    assert {(lj.name, lj.value, lj.reason) for lj in r.arm.locked} == {
        ("finger", 0.0, "tip"),
        ("other", 0.0, "tip"),
    }
    assert r.arm.tip == "l2"
    held = RobotModel.from_urdf(path, lock={"other": 1.0}, tip="l2")
    assert ("other", 1.0, "lock") in {(lj.name, lj.value, lj.reason) for lj in held.arm.locked}
    assert held.n == 2
    assert abs(held.g(np.zeros(2))[0] - r.g(np.zeros(2))[0]) > 1e-6


def test_tip_in_the_middle_of_a_chain_holds_the_joints_beyond_it(tmp_path):
    r = RobotModel.from_urdf(write(tmp_path, *ARM), tip="l1")
    assert [j.name for j in r.joints] == ["j1"]
    assert r.moved_masses[0] == pytest.approx(3.0)


@pytest.mark.parametrize(
    ("lock", "tip", "fragments"),
    [
        ({"nope": 0.0}, None, ["--lock: nope: no joint named 'nope'", "j1"]),
        ({"j1": 5.0}, None, ["--lock: j1: 5 rad is outside the joint's limits [-3, 3] rad"]),
        ({"j1": float("nan")}, None, ["--lock: j1: lock value nan is not a finite number"]),
        ({}, "nowhere", ["--tip: no link named 'nowhere'"]),
        ({}, "base", ["--tip: 'base' is the root link"]),
        ({"j1": 0.0, "j2": 0.0}, None, ["no movable (revolute or continuous) joint left"]),
    ],
)
def test_bad_lock_or_tip_names_the_option(tmp_path, lock, tip, fragments):
    with pytest.raises(InputError) as info:
        load_urdf(write(tmp_path, *ARM), lock, tip)
    msg = " | ".join(problems(info.value))
    for f in fragments:
        assert f in msg


def test_locking_a_fixed_joint_is_an_error(tmp_path):
    path = write(tmp_path, *ARM, joint("t", "l2", "tool", "fixed"), link("tool"))
    with pytest.raises(InputError, match="joint 't' is fixed: nothing to lock"):
        load_urdf(path, {"t": 0.0})


def test_lock_errors_name_the_scenario_keys_when_given_by_a_scenario(tmp_path):
    from sfc_verify.robot.urdf import Selection

    sel = Selection({"nope": 1.0}, None, {"nope": (str(tmp_path / "s.toml"), "robot.lock.nope")})
    with pytest.raises(InputError) as info:
        load_urdf(write(tmp_path, *ARM), selection=sel)
    assert str(info.value).startswith(f"{tmp_path / 's.toml'}: robot.lock.nope: ")


GRIPPER = [
    *ARM,
    joint(
        "finger_l",
        "l2",
        "fl",
        "prismatic",
        limit='lower="0" upper="0.04" effort="20" velocity="0.2"',
    ),
    link("fl", inertial(0.05, xyz="0 0 0")),
    joint(
        "finger_r",
        "l2",
        "fr",
        "prismatic",
        limit='lower="0" upper="0.04" effort="20" velocity="0.2"',
        extra='<mimic joint="finger_l"/>',
    ),
    link("fr", inertial(0.05, xyz="0 0 0")),
]


def test_prismatic_and_mimic_joints_unlocked_say_how_to_lock_them(tmp_path):
    with pytest.raises(InputErrors) as info:
        load_urdf(write(tmp_path, *GRIPPER))
    msgs = problems(info.value)
    assert len(msgs) == 2
    assert (
        "joint 'finger_l'" in msgs[0]
        and "prismatic joints are accepted only when locked" in msgs[0]
    )
    assert "joint 'finger_r'" in msgs[1]
    for m in msgs:
        assert "--lock NAME=VALUE" in m and "[robot] lock = {NAME = VALUE}" in m


def test_locked_gripper_loads_and_its_mass_rides_on_the_last_joint(tmp_path):
    r = RobotModel.from_urdf(write(tmp_path, *GRIPPER), {"finger_l": 0.02, "finger_r": 0.02})
    assert r.n == 2 and {lj.unit for lj in r.arm.locked} == {"m"}
    assert r.body_masses[1] == pytest.approx(1.1)


def test_lock_value_of_a_prismatic_joint_is_in_metres(tmp_path):
    with pytest.raises(InputError, match=r"0.5 m is outside the joint's limits \[0, 0.04\] m"):
        load_urdf(write(tmp_path, *GRIPPER), {"finger_l": 0.5, "finger_r": 0.0})


def test_locked_mimic_whose_master_moves_is_a_warning(tmp_path):
    parts = [
        *ARM,
        joint("wrist", "l2", "w", xyz="0 0 -0.2"),
        link("w", inertial(0.3)),
        joint("follower", "w", "fo", xyz="0 0 -0.1", extra='<mimic joint="wrist"/>'),
        link("fo", inertial(0.1)),
    ]
    r = RobotModel.from_urdf(write(tmp_path, *parts), {"follower": 0.0})
    assert [w.code for w in r.warnings] == ["urdf.mimic-master-moves"]


# -- inertias -------------------------------------------------------------------------------------


def test_semi_definite_inertias_are_physical(tmp_path):
    """A thin rod (moments 0, I, I) and a point mass (all 0) load without a warning."""
    parts = [
        link("base"),
        joint("j1", "base", "l1", xyz="0 0 0"),
        link("l1", inertial(2.0, ixx=0.0, iyy=0.02, izz=0.02)),
        joint("j2", "l1", "l2"),
        link("l2", inertial(1.0, 0.0, 0.0, 0.0)),
    ]
    r = RobotModel.from_urdf(write(tmp_path, *parts))
    assert not r.warnings
    assert np.linalg.eigvalsh(r.M(np.array([0.1, 0.2])))[0] > 0


def test_triangle_inequality_violated_is_a_warning_not_an_error(tmp_path):
    parts = [*ARM[:-1], link("l2", inertial(1.0, 0.001, 0.001, 0.01))]
    r = RobotModel.from_urdf(write(tmp_path, *parts))
    assert [w.code for w in r.warnings] == ["urdf.triangle-inequality"]
    assert "link 'l2' <inertial>" in str(r.warnings[0])


def test_negative_moment_is_an_error_on_the_arm_but_ignored_on_the_fixed_base(tmp_path):
    bad = inertial(0.1, ixx=-0.01)
    with pytest.raises(
        InputError, match="link 'l2' <inertial>: inertia tensor is not positive semi"
    ):
        load_urdf(write(tmp_path, *ARM[:-1], link("l2", bad)))
    r = RobotModel.from_urdf(
        write(tmp_path, *ARM, joint("ant", "base", "antenna", "fixed"), link("antenna", bad))
    )
    assert [w.code for w in r.warnings] == ["urdf.base-link-ignored"]
    assert "part of the fixed base" in str(r.warnings[0])


def test_rounding_noise_in_a_zero_tensor_is_zero(tmp_path):
    """icub_reduced.urdf: eigenvalues of +-2e-35 kg m^2 in an all-zero tensor."""
    parts = [
        *ARM,
        joint("t", "l2", "tip", "fixed"),
        link("tip", inertial(0.0, ixx=-1e-35, iyy=0.0, izz=0.0, ixy=1e-35)),
    ]
    assert not RobotModel.from_urdf(write(tmp_path, *parts)).warnings


def test_massless_link_with_an_inertia_is_a_warning(tmp_path):
    parts = [*ARM, joint("t", "l2", "tip", "fixed"), link("tip", inertial(0.0, 0.1, 0.1, 0.1))]
    r = RobotModel.from_urdf(write(tmp_path, *parts))
    assert [w.code for w in r.warnings] == ["urdf.massless-inertia"]


def test_joint_whose_masses_lie_on_its_axis_makes_M_singular(tmp_path):
    parts = [
        *ARM[:-1],
        link("l2", inertial(1.0, 0.0, 0.0, 0.0, xyz="0 0.3 0")),  # a point mass on the y axis
    ]
    with pytest.raises(InputError, match="joint 'j2': M.q. at q = 0 is singular"):
        load_urdf(write(tmp_path, *parts))


# -- exporter placeholders ------------------------------------------------------------------------


def test_zero_effort_velocity_and_equal_bounds_read_as_not_given(tmp_path):
    parts = [
        *ARM[:3],
        joint("j2", "l1", "l2", limit='lower="0" upper="0" effort="0" velocity="0"'),
        ARM[4],
    ]
    r = RobotModel.from_urdf(write(tmp_path, *parts))
    j2 = r.joints[1]
    assert (j2.lower, j2.upper, j2.effort, j2.velocity) == (None, None, np.inf, np.inf)
    assert sorted(w.code for w in r.warnings) == [
        "urdf.placeholder-effort",
        "urdf.placeholder-position",
        "urdf.placeholder-velocity",
    ]
    assert all("joint 'j2' <limit>" in str(w) for w in r.warnings)


# -- every problem in one run ---------------------------------------------------------------------


def test_every_problem_of_a_file_is_reported_in_one_run(tmp_path, capsys):
    parts = [
        link("base"),
        joint(
            "j1", "base", "l1", xyz="0 0 0", limit='lower="-1" upper="1" effort="-5" velocity="1"'
        ),
        link("l1", inertial(-2.0)),
        joint("j2", "l1", "l2", extra='<dynamics damping="fast"/>'),
        link("l2", inertial(1.0, xyz="0 nan 0")),
    ]
    path = write(tmp_path, *parts)
    with pytest.raises(InputErrors) as info:
        load_urdf(path)
    msgs = problems(info.value)
    expected = [
        "link 'l1' <inertial>: mass -2 kg is not positive",
        "link 'l2' <inertial> <origin>: attribute 'xyz'",
        "joint 'j1' <limit>: effort -5 N m is negative",
        "joint 'j2' <dynamics>: attribute 'damping'='fast' is not a number",
    ]
    assert len(msgs) == len(expected)
    for e in expected:
        assert sum(e in m for m in msgs) == 1, e
    assert all(m.startswith(f"{path}: ") for m in msgs)
    assert "(and 3 more problems)" in str(info.value)
    # the CLI prints each as its own one-line error
    assert main(["model", "--urdf", str(path)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 4 and all(ln.startswith(f"sfc-verify: error: {path}: ") for ln in lines)


# -- hostile files (issue 13) ---------------------------------------------------------------------


def test_unknown_element_nested_20000_deep_is_one_input_error(tmp_path):
    deep = "<x>" * 20000 + "</x>" * 20000
    path = write(tmp_path, *ARM, f"<gazebo>{deep}</gazebo>")
    with pytest.raises(InputError, match=f"elements nested more than {MAX_XML_DEPTH} deep"):
        load_urdf(path)


def _fixed_chain(count: int) -> list[str]:
    parts = [*ARM]
    parent = "l2"
    for i in range(count):
        parts += [joint(f"f{i}", parent, f"m{i}", "fixed", xyz="0 0 -0.001"), link(f"m{i}")]
        parent = f"m{i}"
    return parts


def test_5000_massless_fixed_links_are_refused_before_pinocchio_sees_them(tmp_path):
    """Pinocchio's parser overflows the stack (exit 139) on such a chain: run in a subprocess, so
    that a regression shows as a crash code rather than killing the test run."""
    path = write(tmp_path, *_fixed_chain(5000))
    proc = subprocess.run(
        [sys.executable, "-m", "sfc_verify", "model", "--urdf", str(path)],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
        timeout=120,
    )
    assert proc.returncode == 2, proc.stderr[-500:]
    assert f"5003 links exceed the limit of {MAX_LINKS} links" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_the_stated_limits_leave_room_for_real_robots(tmp_path):
    """Right at the limit a chain still loads (Pinocchio needs ~2 KB of stack per link)."""
    assert MAX_LINKS == MAX_JOINTS
    r = RobotModel.from_urdf(write(tmp_path, *_fixed_chain(MAX_LINKS - 3)))
    assert r.n == 2


def test_disconnected_cycle_of_links_is_an_error(tmp_path):
    parts = [
        *ARM,
        link("a", inertial(1.0)),
        link("b", inertial(1.0)),
        joint("ab", "a", "b", "fixed"),
        joint("ba", "b", "a", "fixed"),
    ]
    with pytest.raises(InputError, match=r"2 link\(s\) not connected to the root link 'base'"):
        load_urdf(write(tmp_path, *parts))


def test_oversized_file_is_refused_before_parsing(tmp_path, monkeypatch):
    from sfc_verify.robot import urdf as urdf_module

    monkeypatch.setattr(urdf_module, "MAX_URDF_BYTES", 100)
    with pytest.raises(InputError, match="exceeds the limit of 100 bytes"):
        load_urdf(write(tmp_path, *ARM))
