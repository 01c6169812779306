"""A scenario validated as a whole, whatever the sub-command uses of it.

Every sub-command that takes ``--scenario`` starts here: the file is loaded (:func:`load_scenario`),
its arm is loaded and checked against the trajectory (one trajectory joint per arm joint), and every
section *present* in the file is parsed by the module that owns it — also the sections the command
does not need — so a typo in ``[simulation]`` is an error for ``sfc-verify bounds`` too, not a
surprise later. Sections a command needs but the file lacks are reported by that command's own
parser.
"""

from __future__ import annotations

from pathlib import Path

from sfc_verify.analysis import parse_analysis
from sfc_verify.errors import InputError
from sfc_verify.experiment import parse_controllers, parse_plant, parse_simulation
from sfc_verify.fuzzy import parse_sfc
from sfc_verify.robot.model import RobotModel
from sfc_verify.scenario import Scenario, load_scenario


def load_robot(sc: Scenario) -> RobotModel:
    """The scenario's arm; a trajectory with a different number of joints is an InputError."""
    robot = RobotModel.from_urdf(sc.urdf)
    if sc.trajectory.n != robot.n:
        raise InputError(
            sc.path,
            "trajectory",
            f"has {sc.trajectory.n} joints, the arm {robot.name} ({sc.urdf.name}) has {robot.n}",
        )
    return robot


def validate_sections(sc: Scenario, robot: RobotModel) -> None:
    """Parse every optional section present in ``sc`` with its owner's parser (raises InputError)."""
    raw, src, n = sc.raw, sc.path, robot.n
    if "sfc" in raw:
        parse_sfc(sc.section("sfc"), n, src)
    if "controllers" in raw:
        parse_controllers(sc.section("controllers"), n, src)
    if "plant" in raw:
        parse_plant(sc.section("plant"), n, robot.viscous, robot.coulomb, robot.effort_limit, src)
    if "simulation" in raw:
        parse_simulation(sc.section("simulation"), n, src)
    if "analysis" in raw:
        parse_analysis(sc.section("analysis"), src)


def load_checked(scenario: str | Path | Scenario | None) -> tuple[Scenario, RobotModel]:
    """Load a scenario (path, bundled name, ``None`` for the default, or a loaded Scenario) and its
    arm, and validate every section present; returns (scenario, robot)."""
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    robot = load_robot(sc)
    validate_sections(sc, robot)
    return sc, robot
