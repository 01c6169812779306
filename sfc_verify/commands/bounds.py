"""``sfc-verify bounds``: the robot constants of the stability conditions, certified where
possible."""

from __future__ import annotations

import argparse
import math

from sfc_verify import jsonout
from sfc_verify.commands.common import (
    add_arm_selection,
    add_scenario,
    add_work_options,
    arm_selection,
    check_work_options,
    progress_printer,
    report_warnings,
)
from sfc_verify.errors import InputError
from sfc_verify.resources import resolve_urdf
from sfc_verify.robot.model import RobotModel
from sfc_verify.scenario.analysis import AnalysisSpec
from sfc_verify.scenario.load import load_scenario
from sfc_verify.trajectory import paper_trajectory
from sfc_verify.trajectory.base import Trajectory

HELP = (
    "bound the robot constants (lambda{M}, k_M, k_C1, k_C2, k_g, sup||g||, ||dq_d||_M, k_h1, "
    "k_h2, ...)"
)
DESCRIPTION = """Compute every robot constant the sufficient stability conditions use, in two
variants (book: the element-wise formulas of Kelly et al.; tight: the supremum in the defining
inequality), each with an enclosure [lower, upper], its unit, the method that produced it
(closed_form, interval, sos, sampled, derived) and whether it is certified. Without --scenario or
--urdf: the bundled paper scenario. With --urdf only, the trajectory is the paper's (section 6.5)
with joint i using the paper's joint ((i - 1) mod 2) + 1 parameters, and the output says so.

The searches are bounded by work (--max-boxes boxes per branch-and-bound search), so the same input
gives the same enclosures on an idle or a loaded machine; --budget is only an outer wall-clock stop,
and a result it stopped says so in its note. For arms with three or more joints the searches run on
Dask workers (--workers, default the machine's cores, or an existing cluster with --scheduler); the
results are identical to the serial run. Progress (which constant, method, current gap) goes to
stderr. Arms of at most 7 joints are accepted (the polynomial lift of M(q) grows as 5^(n-1) terms
per entry)."""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bounds", help=HELP, description=DESCRIPTION)
    src = p.add_mutually_exclusive_group()
    add_scenario(src)
    src.add_argument("--urdf", help="URDF file or bundled name (cicese_2dof, ur5_3dof, ur5_6dof)")
    add_arm_selection(p)
    p.add_argument("--json", action="store_true", help="print JSON (schema sfc-verify/bounds/1)")
    p.add_argument(
        "--rel-tol",
        type=float,
        default=None,
        help="requested relative gap of each certified enclosure, in (0, 1), dimensionless "
        "(default: "
        "the scenario's [analysis].rel_tol, else 0.001)",
    )
    p.add_argument(
        "--budget",
        type=float,
        default=None,
        metavar="SECONDS",
        help="outer wall-clock stop per constant and method, s (default: the scenario's "
        "[analysis].budget_s, else 600); the work budget is --max-boxes",
    )
    p.add_argument(
        "--methods",
        default=None,
        help="comma-separated subset of closed_form,interval,sos,sampled (default: all; it must "
        "include interval or sampled, the only methods for k_M, k_C1, k_C2 and the book maxima)",
    )
    add_work_options(p)
    p.set_defaults(func=run)


def _fmt(x: float | None) -> str:
    return "-" if x is None else f"{x:.6g}"


def run(args: argparse.Namespace) -> int:
    from sfc_verify.bounds import METHODS, robot_constants
    from sfc_verify.bounds.robot_constants import MAX_DOF, check_methods

    if args.rel_tol is not None and not (math.isfinite(args.rel_tol) and 0 < args.rel_tol < 1):
        raise InputError("--rel-tol", "", f"must be in (0, 1), got {args.rel_tol}")
    if args.budget is not None and not (math.isfinite(args.budget) and args.budget > 0):
        raise InputError("--budget", "", f"must be > 0 s, got {args.budget}")
    methods = None
    if args.methods is not None:
        methods = [m.strip() for m in args.methods.split(",") if m.strip()]
        bad = [m for m in methods if m not in METHODS]
        if bad or not methods:
            raise InputError(
                "--methods",
                "",
                (f"unknown method(s) {bad}" if bad else "no method given")
                + f" (choose from {', '.join(METHODS)})",
            )
    check_work_options(args)
    if methods is not None:
        try:
            check_methods(methods)
        except ValueError as exc:
            raise InputError("--methods", "", str(exc)) from None
    lock, tip = arm_selection(args)
    if args.urdf is not None:
        source = resolve_urdf(args.urdf)
        robot = RobotModel.from_urdf(source, lock, tip)
        analysis = AnalysisSpec()
        traj: Trajectory = paper_trajectory(robot.n)
        label = "paper section 6.5 parameters cycled over the joints (no scenario given)"
        warnings = report_warnings(robot.warnings)
    else:
        sc = load_scenario(args.scenario, lock, tip)
        robot, analysis = sc.robot, sc.analysis
        source = sc.urdf
        traj = sc.trajectory
        label = f"scenario {sc.name} ({sc.path.name})"
        warnings = report_warnings(sc.warnings)
    if robot.n > MAX_DOF:
        raise InputError(
            source,
            "joints",
            f"{robot.n} joints: certified bounds are computed for arms of at most {MAX_DOF} joints "
            "(the polynomial lift of M(q) grows as 5^(n-1) terms per entry; 7 joints take minutes)",
        )
    rel_tol = analysis.rel_tol if args.rel_tol is None else args.rel_tol
    budget = analysis.budget_s if args.budget is None else args.budget
    boxes = analysis.max_boxes if args.max_boxes is None else args.max_boxes
    workers = analysis.workers if args.workers is None else args.workers
    scheduler = analysis.scheduler if args.scheduler is None else args.scheduler
    kw = dict(
        rel_tol=rel_tol,
        methods=methods,
        budget_s=budget,
        trajectory_label=label,
        max_boxes=boxes,
        progress=progress_printer(),
    )
    if robot.n < 3 and scheduler is None:
        rc = robot_constants(robot, traj, **kw)
    else:
        from sfc_verify.parallel import dask_client

        with dask_client(workers, scheduler) as client:
            rc = robot_constants(robot, traj, client=client, **kw)
    if args.json:
        print(jsonout.dumps(dict(rc.to_dict(), warnings=warnings), indent=2))
        return 0
    print(
        f"robot {rc.robot} ({rc.dof} DOF); trajectory: {rc.trajectory}; requested gap "
        f"{rc.rel_tol:g}"
    )
    print(
        f"  {'name':<15}{'variant':<8}{'value':>13}  "
        f"{'enclosure':<29}{'unit':<12}{'method':<12}{'certified':<10}{'s':>7}"
    )
    for name, variants in rc.results.items():
        for v, r in variants.items():
            enc = f"[{_fmt(r.lower)}, {_fmt(r.upper)}]"
            print(
                f"  {name:<15}{v:<8}{r.value:>13.6g}  {enc:<29}{r.unit:<12}{r.method:<12}"
                f"{'yes' if r.certified else 'NO':<10}{r.seconds:>7.2f}"
            )
    notes = [
        (n, v, r.note)
        for n, vs in rc.results.items()
        for v, r in vs.items()
        if r.note and v == "tight"
    ]
    print("notes (tight):")
    for n, _variant, note in notes:
        print(f"  {n}: {note}")
    print(f"total {rc.seconds:.2f} s")
    return 0
