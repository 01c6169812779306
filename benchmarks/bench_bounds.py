"""Speed of the robot-constant bounds (issue 4). Run: PYTHONPATH=. python benchmarks/bench_bounds.py
[--six]

1. Per-box cost of the two rigorous evaluators on the same objective (CICESE tight k_C1):
   python-flint Arb per box (``PolyObjective.upper``) vs the vectorised NumPy interval code
   (``batch_upper``), as a ratio measured in this process — the reason the branch and bound uses the
   latter.
2. All certified constants of the 2-DOF arm (target: < 5 s on the 2-core machine).
3. How the time grows with n: the 3-DOF arm (default budget) and, with --six, the 6-DOF arm, per
   constant with method, certification and gap.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from sfc_verify.bounds import robot_constants
from sfc_verify.bounds.forms import tight_problem
from sfc_verify.bounds.interval import PolyObjective, batch_upper
from sfc_verify.bounds.lift import RobotPolys
from sfc_verify.resources import resolve_urdf
from sfc_verify.robot.model import RobotModel
from sfc_verify.scenario import load_scenario
from sfc_verify.trajectory import paper_trajectory


def per_box() -> None:
    robot = RobotModel.from_urdf(resolve_urdf("cicese_2dof"))
    P = RobotPolys.from_tree(robot.tree)
    pr = tight_problem(P, "k_C1")
    obj = PolyObjective(pr.f, pr.domain)
    rng = np.random.default_rng(0)
    var = obj.variables
    lo = np.array([[rng.uniform(*obj.domain[v]) for v in var] for _ in range(4096)])
    hi = lo + 0.01
    t = time.perf_counter()
    for i in range(200):
        obj.upper({v: (lo[i, k], hi[i, k]) for k, v in enumerate(var)})
    arb_box = (time.perf_counter() - t) / 200
    t = time.perf_counter()
    batch_upper(obj, lo, hi)
    np_box = (time.perf_counter() - t) / len(lo)
    print(
        f"per-box bound (CICESE tight k_C1, {len(obj.variables)} dims, {len(pr.f.terms)} terms): "
        f"Arb {arb_box * 1e6:.0f} us, NumPy intervals {np_box * 1e6:.1f} us, ratio "
        f"{arb_box / np_box:.0f}x"
    )


def table(rc) -> None:
    for name, variants in rc.results.items():
        for v, r in variants.items():
            gap = "-" if r.lower is None or r.upper is None else f"{r.rel_gap:.1e}"
            print(
                f"  {name:<15}{v:<7}{r.method:<12}{'cert' if r.certified else 'NOT':<6}gap "
                f"{gap:<9}{r.seconds:7.2f} s"
            )
    print(f"  total {rc.seconds:.2f} s")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--six", action="store_true", help="also the 6-DOF arm (minutes)")
    ap.add_argument("--budget", type=float, default=10.0)
    args = ap.parse_args()
    per_box()
    sc = load_scenario()
    robot = RobotModel.from_urdf(sc.urdf)
    rc2 = robot_constants(robot, sc.trajectory)
    cert = all(r.certified for vs in rc2.results.values() for r in vs.values())
    print(
        f"CICESE 2-DOF: all constants {'certified' if cert else 'NOT all certified'} in "
        f"{rc2.seconds:.2f} s "
        f"(target < 5 s: {'met' if rc2.seconds < 5 else 'MISSED'})"
    )
    table(rc2)
    arms = ["ur5_3dof"] + (["ur5_6dof"] if args.six else [])
    for arm in arms:
        r = RobotModel.from_urdf(resolve_urdf(arm))
        rc = robot_constants(r, paper_trajectory(r.n), budget_s=args.budget)
        print(
            f"{arm} ({r.n} DOF): {rc.seconds:.1f} s = {rc.seconds / rc2.seconds:.0f}x the 2-DOF "
            f"time"
        )
        table(rc)


if __name__ == "__main__":
    main()
