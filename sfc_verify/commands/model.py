"""``sfc-verify model``: what the toolkit reads from a URDF."""

from __future__ import annotations

import argparse
import math

import numpy as np

from sfc_verify import jsonout
from sfc_verify.commands.common import add_arm_selection, arm_selection, report_warnings
from sfc_verify.errors import InputError
from sfc_verify.resources import DEFAULT_URDF, resolve_urdf
from sfc_verify.robot.model import RobotModel

HELP = "print the joints, masses, friction, limits and M(q), g(q) of a URDF arm"
DESCRIPTION = """Load a URDF (a path, or the name of a bundled arm: cicese_2dof, ur5_3dof,
ur5_6dof) as Pinocchio reads it, reduced to the arm (--lock holds joints, --tip picks the chain
from the root to a link), validate it, and print what sfc-verify reads from it: the movable
joints; per joint the mass of its body (its child link and everything fixed or held to it, kg) and
the mass it moves (its body and everything beyond it, kg); viscous (N m s/rad) and Coulomb (N m)
friction; torque (N m), velocity (rad/s) and position (rad) limits ("-": not given); the joints
held; and M(q) (kg m^2) and g(q) (N m) at the configuration --q (rad unless --deg; default: all
zeros). Warnings (placeholder limits, odd inertias) go to stderr and into the JSON."""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("model", help=HELP, description=DESCRIPTION)
    p.add_argument(
        "--urdf", default=DEFAULT_URDF, help="URDF file or bundled name (default: %(default)s)"
    )
    add_arm_selection(p)
    p.add_argument(
        "--q",
        type=float,
        nargs="+",
        metavar="Q",
        help="joint angles, one per joint (rad, or deg with --deg; default: all 0)",
    )
    p.add_argument("--deg", action="store_true", help="--q is in degrees")
    p.add_argument("--json", action="store_true", help="print JSON (schema sfc-verify/model/1)")
    p.set_defaults(func=run)


def _g(x: float | str) -> str:
    return "-" if isinstance(x, str) else f"{x:.4g}"


def run(args: argparse.Namespace) -> int:
    lock, tip = arm_selection(args)
    robot = RobotModel.from_urdf(resolve_urdf(args.urdf), lock, tip)
    q = np.zeros(robot.n)
    if args.q is not None:
        if len(args.q) != robot.n or not all(math.isfinite(x) for x in args.q):
            raise InputError("--q", "", f"expected {robot.n} finite joint angles, got {args.q}")
        q = np.radians(args.q) if args.deg else np.array(args.q)
    info = robot.summary(q)
    report_warnings(robot.warnings)
    if args.json:
        print(jsonout.dumps(info, indent=2))
        return 0
    print(f"robot {info['robot']} ({info['dof']} DOF) from {info['urdf']}")
    print(f"  sha256 {info['urdf_sha256']}")
    if info["locked"]:
        held = ", ".join(
            f"{lj['name']} = {lj['value']:g} {lj['unit']}"
            + (" (off the chain to the tip)" if lj["reason"] == "tip" else "")
            for lj in info["locked"]
        )
        print(f"  held: {held}")
    if info["tip"]:
        print(f"  tip: {info['tip']}")
    w = max(12, max(len(j["name"]) for j in info["joints"]) + 2)
    print(
        f"  {'joint':<{w}}{'type':<12}{'body kg':>10}{'moved kg':>10}{'f_v Nms/rad':>13}"
        f"{'f_c Nm':>9}{'effort Nm':>11}{'vel rad/s':>11}  position limits rad"
    )
    for j in info["joints"]:
        lim = (
            "-"
            if j["position_limits_rad"] is None
            else "[{:.4g}, {:.4g}]".format(*j["position_limits_rad"])
        )
        print(
            f"  {j['name']:<{w}}{j['type']:<12}{j['body_mass_kg']:>10.4g}"
            f"{j['moved_mass_kg']:>10.4g}{j['viscous_N_m_s_per_rad']:>13.4g}"
            f"{j['coulomb_N_m']:>9.4g}{_g(j['effort_limit_N_m']):>11}"
            f"{_g(j['velocity_limit_rad_s']):>11}  {lim}"
        )
    np.set_printoptions(precision=6, suppress=True, linewidth=100)
    print(f"at q = {np.array(info['q_rad'])} rad:")
    print("  M(q) [kg m^2] =\n    " + str(np.array(info["M_kg_m2"])).replace("\n", "\n    "))
    print(f"  g(q) [N m]    = {np.array(info['g_N_m'])}")
    return 0
