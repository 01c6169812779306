"""Bad URDF input: every case is an InputError naming the file, the element and the problem, and the
CLI answers exit code 2 with no traceback."""

from __future__ import annotations

from pathlib import Path

import pytest

from sfc_verify.cli import main
from sfc_verify.errors import InputError
from sfc_verify.resources import urdf_dir
from sfc_verify.robot.urdf import load_urdf

GOOD = (urdf_dir() / "cicese_2dof.urdf").read_text()
LINK2 = """  <link name="link2">
    <inertial>
      <origin xyz="0 0 -0.048" rpy="0 0 0"/>
      <mass value="3.88"/>
      <inertia ixx="0.093" ixy="0" ixz="0" iyy="0.093" iyz="0" izz="0.093"/>
    </inertial>
  </link>"""


def _write(tmp_path: Path, text: str, name: str = "arm.urdf") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


CASES = {
    "prismatic": (
        GOOD.replace('name="joint2" type="continuous"', 'name="joint2" type="prismatic"'),
        ["joint 'joint2'", "prismatic"],
    ),
    "floating": (
        GOOD.replace('name="joint1" type="continuous"', 'name="joint1" type="floating"'),
        ["joint 'joint1'", "floating"],
    ),
    "planar": (
        GOOD.replace('name="joint2" type="continuous"', 'name="joint2" type="planar"'),
        ["joint 'joint2'", "planar"],
    ),
    "zero mass": (  # massless links are accepted, but here joint2 then moves nothing
        GOOD.replace('<mass value="3.88"/>', '<mass value="0"/>'),
        ["joint 'joint2'", "moves no link with mass"],
    ),
    "negative mass": (
        GOOD.replace('<mass value="23.902"/>', '<mass value="-1.5"/>'),
        ["link 'link1'", "mass -1.5 kg is not positive"],
    ),
    "non-PD inertia": (
        GOOD.replace('iyy="0.093"', 'iyy="-0.093"'),
        ["link 'link2'", "not positive semi-definite"],
    ),
    "branching": (
        GOOD.replace(
            "</robot>",
            """  <joint name="joint3" type="revolute">
    <parent link="link1"/><child link="link3"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="link3"><inertial><mass value="1"/>
    <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
</robot>""",
        ),
        ["link 'link1'", "not one serial chain", "--tip LINK"],
    ),
    "missing limit": (
        GOOD.replace('name="joint1" type="continuous"', 'name="joint1" type="revolute"').replace(
            '<limit effort="150" velocity="0"/>', ""
        ),
        ["joint 'joint1'", "<limit"],
    ),
    "undefined link": (
        GOOD.replace('<child link="link2"/>', '<child link="nolink"/>'),
        ["joint 'joint2'", "'nolink' is not defined"],
    ),
    "not a number": (
        GOOD.replace('damping="2.288"', 'damping="fast"'),
        ["joint 'joint1' <dynamics>", "not a number"],
    ),
    "NaN": (
        GOOD.replace('damping="2.288"', 'damping="nan"'),
        ["joint 'joint1' <dynamics>", "not finite"],
    ),
    "zero axis": (
        GOOD.replace('<axis xyz="0 1 0"/>', '<axis xyz="0 0 0"/>', 1),
        ["joint 'joint1' <axis>", "zero"],
    ),
    # QA regressions. urdfdom silently drops an <inertial> with a missing off-diagonal or a bad
    # origin (M(q) then lacks the rotational inertia): they must be errors.
    "missing ixy": (
        GOOD.replace('ixx="0.093" ixy="0" ixz="0"', 'ixx="0.093" ixz="0"'),
        ["link 'link2' <inertial> <inertia>", "'ixy' is missing"],
    ),
    "NaN centre of mass": (
        GOOD.replace(
            '<origin xyz="0 0 -0.048" rpy="0 0 0"/>', '<origin xyz="0 0 nan" rpy="0 0 0"/>'
        ),
        ["link 'link2' <inertial> <origin>", "three finite numbers"],
    ),
    "short joint origin": (
        GOOD.replace(
            '<origin xyz="0 0 -0.45" rpy="0 0 0"/>', '<origin xyz="0 -0.45" rpy="0 0 0"/>'
        ),
        ["joint 'joint2' <origin>", "three finite numbers"],
    ),
    "infinite rpy": (
        GOOD.replace(
            '<origin xyz="0 0 -0.45" rpy="0 0 0"/>', '<origin xyz="0 0 -0.45" rpy="0 inf 0"/>'
        ),
        ["joint 'joint2' <origin>", "'rpy'"],
    ),
    "huge mass": (
        GOOD.replace('<mass value="3.88"/>', '<mass value="1e300"/>'),
        ["link 'link2'", "outside"],
    ),
    "tiny mass": (
        GOOD.replace('<mass value="3.88"/>', '<mass value="1e-300"/>'),
        ["link 'link2'", "outside"],
    ),
    "huge offset": (
        GOOD.replace(
            '<origin xyz="0 0 -0.048" rpy="0 0 0"/>', '<origin xyz="0 0 1e300" rpy="0 0 0"/>'
        ),
        ["link 'link2' <inertial> <origin>", "exceeds"],
    ),
    "last joint moves no mass": (
        GOOD.replace(LINK2, '  <link name="link2"/>'),
        ["joint 'joint2'", "moves no link with mass"],
    ),
    "unnamed joint": (GOOD.replace('name="joint2" type', "type"), ["<joint>", "no name"]),
    "duplicate joint name": (
        GOOD.replace('name="joint2"', 'name="joint1"'),
        ["joint 'joint1'", "defined twice"],
    ),
    "mimic joint": (
        GOOD.replace(
            '<dynamics damping="0.175"', '<mimic joint="joint1"/><dynamics damping="0.175"'
        ),
        ["joint 'joint2' <mimic>", "accepted only when locked", "--lock NAME=VALUE"],
    ),
    "lower above upper": (
        GOOD.replace('name="joint1" type="continuous"', 'name="joint1" type="revolute"').replace(
            '<limit effort="150"', '<limit lower="1" upper="-1" effort="150"'
        ),
        ["joint 'joint1' <limit>", "lower 1 rad is above upper -1 rad"],
    ),
    "negative effort": (
        GOOD.replace('<limit effort="150"', '<limit effort="-150"'),
        ["joint 'joint1' <limit>", "effort -150 N m is negative"],
    ),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_urdf_is_an_input_error_naming_file_and_element(tmp_path, case):
    text, expected = CASES[case]
    assert text != GOOD, "the mutation did not apply"
    path = _write(tmp_path, text)
    with pytest.raises(InputError) as info:
        load_urdf(path)
    message = str(info.value)
    assert str(path) in message
    for fragment in expected:
        assert fragment in message


def test_missing_file(tmp_path):
    path = tmp_path / "nothere.urdf"
    with pytest.raises(InputError, match="file not found") as info:
        load_urdf(path)
    assert str(path) in str(info.value)


def test_malformed_xml_names_the_line(tmp_path):
    path = _write(tmp_path, GOOD.replace("</link>", "</lnk>", 1))
    with pytest.raises(InputError, match=r"line \d+, column \d+: malformed XML"):
        load_urdf(path)


@pytest.mark.parametrize("case", ["prismatic", "zero mass", "branching", "non-PD inertia"])
def test_cli_exits_2_without_traceback(tmp_path, capsys, case):
    path = _write(tmp_path, CASES[case][0])
    assert main(["model", "--urdf", str(path)]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and "Traceback" not in err


def test_cli_missing_file_exits_2(tmp_path, capsys):
    assert main(["model", "--urdf", str(tmp_path / "x.urdf")]) == 2
    assert "file not found" in capsys.readouterr().err


def test_continuous_joint_loads_as_one_angle(cicese):
    assert cicese.model.nq == cicese.n == 2
    assert [j.type for j in cicese.joints] == ["continuous", "continuous"]
    assert [j.lower for j in cicese.joints] == [None, None]


def test_friction_and_limits_read_from_urdf(cicese):
    assert cicese.viscous.tolist() == [2.288, 0.175]
    assert cicese.coulomb.tolist() == [7.17, 1.734]
    assert cicese.effort_limit.tolist() == [150.0, 15.0]
    # Pinocchio reads <dynamics damping> too; ours agrees with it.
    assert cicese.model.damping.tolist() == [2.288, 0.175]


def test_urdfdom_messages_are_errors_not_noise(tmp_path, capfd):
    """Whatever urdfdom prints on stderr means it skipped something: an InputError, and no C++
    noise."""
    from sfc_verify.robot import urdf as urdf_module

    # bypass the XML checks that normally catch this first, to exercise the last line of defence
    text = GOOD.replace('ixx="0.093" ixy="0" ixz="0"', 'ixx="0.093" ixz="0"')
    root = urdf_module.ET.fromstring(text)
    with pytest.raises(InputError, match="urdfdom"):
        urdf_module._build_pinocchio(_write(tmp_path, text), root)
    assert "Error:" not in capfd.readouterr().err


def test_missing_off_diagonal_no_longer_drops_the_inertia(tmp_path):
    """The old loader accepted a missing ixy and urdfdom then built M without the link's inertia."""
    good = load_urdf(_write(tmp_path, GOOD, "good.urdf"))
    assert good.model.inertias[2].inertia[1, 1] == pytest.approx(0.093)
