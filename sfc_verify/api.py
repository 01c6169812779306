"""The Python API: the three jobs of the command line as functions returning typed results.

A scenario may be given as a path (or a bundled name such as ``"paper_cicese"``), as TOML text, as a
dict of the TOML tables, or as an already loaded :class:`~sfc_verify.scenario.load.LoadedScenario`;
``lock`` and ``tip`` select the arm as ``--lock`` and ``--tip`` do. Every result has ``to_dict()``
(the JSON record of the matching ``--json`` output); bad input raises
:class:`~sfc_verify.errors.InputError` with the same one-line message the CLI prints.

    >>> from sfc_verify import verify
    >>> v = verify("paper_cicese", simulate=False)
    >>> v.record.verdict.status
    'fails'
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from sfc_verify.bounds.robot_constants import RobotConstants
from sfc_verify.record import Verification
from sfc_verify.robot.model import RobotModel
from sfc_verify.scenario.load import (
    LoadedScenario,
    load_scenario,
    scenario_from_table,
    scenario_from_text,
)
from sfc_verify.simulation.run import SimulationResult
from sfc_verify.simulation.spec import CONTROLLERS

ScenarioLike = str | Path | Mapping[str, Any] | LoadedScenario | None


def load(
    scenario: ScenarioLike = None,
    *,
    lock: Mapping[str, float] | None = None,
    tip: str | None = None,
    base_dir: str | Path | None = None,
) -> LoadedScenario:
    """A scenario from a path or bundled name, TOML text, a dict, or a loaded one (returned as it
    is); ``None`` is the bundled default (the paper's experiment). Relative paths inside TOML text
    or a dict are relative to ``base_dir`` (default: the working directory)."""
    base = Path.cwd() if base_dir is None else Path(base_dir)
    if isinstance(scenario, Mapping):
        return scenario_from_table(dict(scenario), base / "<dict>", lock, tip)
    if isinstance(scenario, str) and ("\n" in scenario or "=" in scenario):
        # TOML text (a file name holds neither a newline nor, in practice, an "=")
        return scenario_from_text(scenario, base / "<string>", lock, tip)
    return load_scenario(scenario, lock, tip)


def verify(
    scenario: ScenarioLike = None,
    *,
    simulate: bool | None = None,
    allow_non_sectorial: bool = False,
    lock: Mapping[str, float] | None = None,
    tip: str | None = None,
    progress: Callable[[str], None] | None = None,
    certify: bool = False,
) -> Verification:
    """``sfc-verify check``: the conditions (63), (78a), (78b), (80) with margins, the feasible
    gamma set, the what-if answers and the verdict; ``simulate`` overrides ``[analysis].simulate``
    (the report's closed-loop simulation); ``certify`` adds the report's certificate of the real
    loop (``record.certificate``). ``result.record`` is the typed record,
    ``result.to_dict()`` its JSON (schema ``sfc-verify/report/1``)."""
    from sfc_verify.pipeline import verify as _verify

    sc = load(scenario, lock=lock, tip=tip)
    return _verify(
        sc,
        allow_non_sectorial=allow_non_sectorial,
        simulate=simulate,
        progress=progress,
        certify=certify,
    )


def simulate(
    scenario: ScenarioLike = None,
    *,
    controllers: str | Sequence[str] = "all",
    lock: Mapping[str, float] | None = None,
    tip: str | None = None,
) -> SimulationResult:
    """``sfc-verify simulate``: the closed loop of ``controllers`` ("all" or some of pd-ff,
    sfc-ff, sfc-nn); ``result.metrics[name]`` are typed metrics, ``result.to_dict()`` the JSON
    (schema ``sfc-verify/sim/1``)."""
    from sfc_verify.simulation.run import run_scenario

    chosen = (
        CONTROLLERS
        if controllers == "all"
        else ((controllers,) if isinstance(controllers, str) else tuple(controllers))
    )
    return run_scenario(load(scenario, lock=lock, tip=tip), controllers=chosen)


def robot_constants(
    arm: RobotModel | str | Path | Mapping[str, Any] | LoadedScenario | None = None,
    trajectory: Any = None,
    *,
    rel_tol: float | None = None,
    budget_s: float | None = None,
    methods: Sequence[str] | None = None,
    lock: Mapping[str, float] | None = None,
    tip: str | None = None,
) -> RobotConstants:
    """``sfc-verify bounds``: every robot constant with its enclosure, method and certification.

    ``arm``: a RobotModel, a URDF (``*.urdf`` path or bundled arm name such as ``"ur5_3dof"``:
    the trajectory is then the paper's, its parameters cycled over the joints, unless
    ``trajectory`` is given), or a scenario (path, TOML text, dict, loaded; its trajectory and
    ``[analysis]`` settings). ``result.get(name, variant)`` is a typed bound, ``result.to_dict()``
    the JSON (schema ``sfc-verify/bounds/1``)."""
    from sfc_verify.bounds.robot_constants import robot_constants as _robot_constants
    from sfc_verify.resources import bundled_urdfs, resolve_urdf
    from sfc_verify.trajectory import paper_trajectory

    bundled = {p.stem for p in bundled_urdfs()} | {p.name for p in bundled_urdfs()}
    robot: RobotModel
    tol, budget, label = 1e-3, 10.0, "given trajectory"
    if isinstance(arm, RobotModel):
        robot = arm
    elif isinstance(arm, (str, Path)) and (str(arm).endswith(".urdf") or str(arm) in bundled):
        robot = RobotModel.from_urdf(resolve_urdf(arm), lock, tip)
    else:
        sc = load(arm, lock=lock, tip=tip)
        robot = sc.robot
        tol, budget = sc.analysis.rel_tol, sc.analysis.budget_s
        if trajectory is None:
            trajectory, label = sc.trajectory, f"scenario {sc.name}"
    if trajectory is None:
        trajectory = paper_trajectory(robot.n)
        label = "paper section 6.5 parameters cycled over the joints (no scenario given)"
    return _robot_constants(
        robot,
        trajectory,
        rel_tol=tol if rel_tol is None else rel_tol,
        methods=None if methods is None else list(methods),
        budget_s=budget if budget_s is None else budget_s,
        trajectory_label=label,
    )
