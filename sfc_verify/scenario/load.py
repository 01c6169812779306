"""A scenario file (TOML, ``sim/*.toml``) parsed once into :class:`LoadedScenario`, the typed input
of every stage: the arm (URDF loaded and checked), the trajectory, the fuzzy controller, the
experiment and the analysis settings, all in SI units and radians.

Every section *present* in the file is parsed here, when the file is loaded, also the sections a
command does not use, so a typo in ``[simulation]`` is an error for ``sfc-verify bounds`` too. A
section a command needs but the file lacks is reported when the command asks for it (the property
raises the :class:`InputError` its parser gives for an empty section, e.g. "the [sfc] section is
missing or empty"); a command that does not need it never sees that error.
"""

from __future__ import annotations

import hashlib
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any, TypeVar

from sfc_verify.errors import InputError, LimitError
from sfc_verify.fuzzy.spec import SFCSpec
from sfc_verify.resources import resolve_scenario
from sfc_verify.robot.model import RobotModel
from sfc_verify.scenario.analysis import AnalysisSpec, parse_analysis
from sfc_verify.scenario.experiment import parse_controllers, parse_plant, parse_simulation
from sfc_verify.scenario.fields import LIMITS_DOC, check_keys, show, text
from sfc_verify.scenario.robot import load_robot, parse_robot
from sfc_verify.scenario.sfc import parse_sfc
from sfc_verify.scenario.trajectory import parse_trajectory
from sfc_verify.simulation.spec import ControllerSpec, Experiment, PlantSpec, SimulationSpec
from sfc_verify.trajectory.base import Trajectory
from sfc_verify.warn import InputWarning

SCHEMA = "sfc-verify/scenario/1"
#: Top-level keys a scenario may have.
SECTIONS = {
    "schema",
    "name",
    "description",
    "robot",
    "trajectory",
    "sfc",
    "controllers",
    "plant",
    "simulation",
    "analysis",
}

#: Largest scenario file (bytes).
MAX_SCENARIO_BYTES = 16 * 2**20
#: Deepest nesting of tables and arrays (the top-level table is level 0, ``[sfc]`` level 1).
MAX_NESTING = 32
#: Every integer of a scenario is below 2**MAX_INTEGER_BITS in magnitude (fits in 64 bits).
MAX_INTEGER_BITS = 63
_NESTING_LIMIT = f"tables and arrays nest at most {MAX_NESTING} levels deep"
_INTEGER_LIMIT = f"every integer of a scenario is below 2^{MAX_INTEGER_BITS} in magnitude"

T = TypeVar("T")


def _take(value: T | InputError) -> T:
    if isinstance(value, InputError):
        raise value
    return value


@dataclass(frozen=True)
class LoadedScenario:
    """A scenario with every section parsed (SI units, rad). ``raw`` keeps the TOML as read."""

    path: Path
    name: str
    description: str
    urdf: Path
    robot: RobotModel
    trajectory: Trajectory
    analysis: AnalysisSpec
    raw: dict[str, Any] = field(repr=False)
    # a section absent from the file holds the error its parser gives for an empty section
    sfc_or_error: SFCSpec | InputError = field(repr=False)
    controllers_or_error: ControllerSpec | InputError = field(repr=False)
    plant_or_error: PlantSpec | InputError = field(repr=False)
    simulation_or_error: SimulationSpec | InputError = field(repr=False)

    @property
    def n(self) -> int:
        """Number of joints of the arm (= of the trajectory)."""
        return self.robot.n

    @property
    def sfc(self) -> SFCSpec:
        """``[sfc]``: the sectorial fuzzy controller (InputError when the section is absent)."""
        return _take(self.sfc_or_error)

    @property
    def controllers(self) -> ControllerSpec:
        """``[controllers]``: PD+FF and SFC+ANN parameters."""
        return _take(self.controllers_or_error)

    @property
    def plant(self) -> PlantSpec:
        """``[plant]``: the simulated plant (absent keys: the URDF's friction and limits)."""
        return _take(self.plant_or_error)

    @property
    def simulation(self) -> SimulationSpec:
        """``[simulation]``: horizon, step, integrator, initial state."""
        return _take(self.simulation_or_error)

    @property
    def experiment(self) -> Experiment:
        """The three experiment sections together (errors in the order controllers, plant,
        simulation)."""
        return Experiment(self.controllers, self.plant, self.simulation)

    @cached_property
    def warnings(self) -> tuple[InputWarning, ...]:
        """What is legal but suspicious: the arm's (URDF intake), the trajectory against the
        limits, SFC outputs above the torque limits, plant friction not the model's, a trivial
        simulation, a step too large (see :mod:`sfc_verify.scenario.warnings`)."""
        from sfc_verify.scenario.warnings import scenario_warnings

        return scenario_warnings(self)

    def sha256(self) -> str:
        """SHA-256 of the scenario file as stored."""
        return hashlib.sha256(self.path.read_bytes()).hexdigest()


def _section(raw: dict[str, Any], key: str, source: Path) -> dict[str, Any]:
    value = raw.get(key, {})
    if not isinstance(value, dict):
        raise InputError(source, key, f"must be a table [{key}], got {value!r}")
    return dict(value)


def _parse(
    raw: dict[str, Any], key: str, source: Path, parser: Callable[[dict], T]
) -> T | InputError:
    """The parsed section; for an absent section, the parse of an empty table or its error."""
    table = _section(raw, key, source)
    if key in raw:
        return parser(table)
    try:
        return parser(table)
    except InputError as exc:
        return exc


def _limit(source: Path, where: str, problem: str, limit: str) -> LimitError:
    return LimitError(source, where, problem, limit, f"fixed; see {LIMITS_DOC}")


def _read(source: Path) -> dict[str, Any]:
    """The TOML of the file ``source`` (see :func:`parse_toml`); read at most one byte past the
    size limit (a growing file, a device)."""
    if not source.exists():
        raise InputError(source, "", "scenario file not found")
    if not source.is_file():
        raise InputError(source, "", "is not a file (a directory?)")
    try:
        with source.open("rb") as f:
            data = f.read(MAX_SCENARIO_BYTES + 1)
    except OSError as exc:
        raise InputError(source, "", f"cannot be read ({exc.strerror})") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise InputError(source, "", "not a UTF-8 text file") from None
    return parse_toml(text, source, size=max(len(data), source.stat().st_size))


def parse_toml(text: str, source: Path, size: int | None = None) -> dict[str, Any]:
    """Scenario TOML text -> tables, within the size and structure limits
    (:data:`MAX_SCENARIO_BYTES`, :data:`MAX_NESTING`, :data:`MAX_INTEGER_BITS`); ``size`` is the
    file's size in bytes when known. Every way into a scenario (a file, TOML text) goes through
    here; a table given as a dict goes through :func:`check_structure`."""
    size = len(text.encode("utf-8", "surrogatepass")) if size is None else size
    if size > MAX_SCENARIO_BYTES:
        raise _limit(
            source,
            "",
            f"the file is {size / 2**20:.1f} MiB",
            f"a scenario file is at most {MAX_SCENARIO_BYTES // 2**20} MiB",
        )
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(source, "", f"malformed TOML ({exc})") from None
    except RecursionError:  # tomllib recurses into inline arrays and tables
        raise _limit(
            source, "", "arrays or tables are nested too deeply to be read", _NESTING_LIMIT
        ) from None
    except ValueError as exc:  # tomllib: a decimal integer of more than 4300 digits
        raise _limit(source, "", f"a number too long to be read ({exc})", _INTEGER_LIMIT) from None
    check_structure(raw, source)
    return raw


def check_structure(raw: dict[str, Any], source: Path) -> None:
    """Nesting depth and integer sizes of a parsed scenario, without recursion: a table 3000 deep
    (``[a.a.a...]``, which tomllib reads without recursing) is refused here, and no later stage
    (messages, the JSON record) meets an integer Python cannot print or a float cannot hold.
    A table that contains itself (possible in a dict given through the Python API) ends at the
    depth limit."""
    stack: list[tuple[Any, str, int]] = [(raw, "", 0)]
    while stack:
        value, where, depth = stack.pop()
        if isinstance(value, (dict, list)):
            if depth > MAX_NESTING:
                raise _limit(
                    source,
                    _cut(where),
                    f"nested {_deepest(value, depth)} levels deep",
                    _NESTING_LIMIT,
                )
            items = value.items() if isinstance(value, dict) else enumerate(value)
            for k, v in items:
                sub = (
                    f"{where}[{k}]"
                    if isinstance(value, list)
                    else (f"{where}.{k}" if where else str(k))
                )
                stack.append((v, sub, depth + 1))
        elif isinstance(value, int) and not isinstance(value, bool):
            if not -(2**MAX_INTEGER_BITS) < value < 2**MAX_INTEGER_BITS:
                raise _limit(source, _cut(where), f"{show(value)} is too large", _INTEGER_LIMIT)


def _deepest(value: Any, depth: int) -> int:
    """Depth of the deepest container under ``value`` (itself at ``depth``), iteratively; each
    container is visited once (a table that contains itself is not followed round)."""
    best = depth
    stack = [(value, depth)]
    seen: set[int] = set()
    while stack:
        v, d = stack.pop()
        if id(v) in seen:
            continue
        seen.add(id(v))
        best = max(best, d)
        children = v.values() if isinstance(v, dict) else v if isinstance(v, list) else ()
        stack.extend((c, d + 1) for c in children if isinstance(c, (dict, list)))
    return best


def _cut(where: str, width: int = 80) -> str:
    """A key path short enough for a message (3000 levels of ``a.a.a`` are not)."""
    return where if len(where) <= width else where[: width - 4] + " ..."


def scenario_from_table(
    raw: dict[str, Any],
    source: Path,
    lock: Mapping[str, float] | None = None,
    tip: str | None = None,
) -> LoadedScenario:
    """Parse a scenario already read from TOML (``source``: its file, for messages and relative
    paths); ``lock`` and ``tip`` (the command line's) take precedence over ``[robot]``'s."""
    check_structure(raw, source)  # (again, cheap) for a table that did not come from parse_toml
    if not raw:
        raise InputError(
            source, "", "the scenario is empty (needs schema, [robot] and [trajectory])"
        )
    check_keys(raw, SECTIONS, source, "", {"schema", "robot", "trajectory"})
    if raw["schema"] != SCHEMA:
        raise InputError(source, "schema", f"{raw['schema']!r} is not {SCHEMA!r}")
    for key in ("robot", "trajectory"):
        if not isinstance(raw[key], dict):
            raise InputError(source, key, f"must be a table [{key}], got {raw[key]!r}")
    robot_spec = parse_robot(raw["robot"], source, lock, tip)
    urdf = robot_spec.urdf
    traj = parse_trajectory(raw["trajectory"], source)
    name = text(raw.get("name", source.stem), source, "name", nonempty=True)
    description = text(raw.get("description", ""), source, "description")
    robot = load_robot(robot_spec, source)
    if traj.n != robot.n:
        raise InputError(
            source,
            "trajectory",
            f"has {traj.n} joints, the arm {robot.name} ({urdf.name}) has {robot.n}",
        )
    n = robot.n
    sfc = _parse(raw, "sfc", source, lambda t: parse_sfc(t, n, source))
    controllers = _parse(raw, "controllers", source, lambda t: parse_controllers(t, n, source))
    plant = _parse(
        raw,
        "plant",
        source,
        lambda t: parse_plant(t, n, robot.viscous, robot.coulomb, robot.effort_limit, source),
    )
    simulation = _parse(raw, "simulation", source, lambda t: parse_simulation(t, n, source))
    analysis = parse_analysis(_section(raw, "analysis", source), source)
    return LoadedScenario(
        path=source,
        name=name,
        description=description,
        urdf=urdf,
        robot=robot,
        trajectory=traj,
        analysis=analysis,
        raw=raw,
        sfc_or_error=sfc,
        controllers_or_error=controllers,
        plant_or_error=plant,
        simulation_or_error=simulation,
    )


def scenario_from_text(
    text: str,
    source: Path,
    lock: Mapping[str, float] | None = None,
    tip: str | None = None,
) -> LoadedScenario:
    """Parse a scenario given as TOML text; ``source`` names it in messages and its folder is the
    base of relative paths (the URDF, a samples file)."""
    return scenario_from_table(parse_toml(text, source), source, lock, tip)


def load_scenario(
    scenario: str | Path | LoadedScenario | None = None,
    lock: Mapping[str, float] | None = None,
    tip: str | None = None,
) -> LoadedScenario:
    """Load and validate a scenario: a path, the name of a bundled scenario, ``None`` for the
    bundled default (the paper's experiment), or an already loaded one (returned as it is).
    ``lock`` (joint -> rad or m) and ``tip`` (a link) select the arm as ``--lock`` / ``--tip`` do,
    over the scenario's ``[robot] lock`` and ``tip``."""
    if isinstance(scenario, LoadedScenario):
        if lock or tip:
            raise ValueError("lock and tip apply to a scenario being loaded, not a loaded one")
        return scenario
    source = resolve_scenario(scenario)
    return scenario_from_table(_read(source), source, lock, tip)
