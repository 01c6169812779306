"""Speed and tightness of the robot-constant bounds (issues 4 and 10).

Run: ``PYTHONPATH=. python benchmarks/bench_bounds.py [--arms cicese_2dof,ur5_3dof,ur5_6dof,
xarm7,...] [--boxes N] [--rel-tol X] [--workers] [--json FILE]``

1. Per-box cost of the evaluators on the same objective, as ratios measured in this process: Arb
   per box vs the vectorised NumPy intervals (issue 4), and the second-order eigenvalue bound per
   box (issue 10) for each arm's lambda_max{M}, on the polynomials the product uses (near-exact
   frames rounded, issue 22), with the NumPy and the compiled interval evaluator in the same run
   (issue 22: :mod:`sfc_verify.bounds.poly.ckernel`).
2. Per arm: time, gap and method of every constant (work budget ``--boxes`` per search), and the
   growth of the total time with n relative to the 2-DOF arm measured here.
3. ``--workers``: the same arm (the last one given) with 1 and with 2 Dask workers (one task per
   robot constant, the costliest first), the speed-up 1 -> 2 and a check that both give the same
   enclosures.

The machine is shared (other processes load the cores): the load average is printed with every
timing, and comparisons are ratios measured in the same process. Arm names: bundled ones
(cicese_2dof, ur5_3dof, ur5_6dof) or example-robot-data ones (so100, z1, kinova, xarm7, panda).
"""

from __future__ import annotations

import argparse
import importlib.metadata
import json
import os
import time
from pathlib import Path

import numpy as np

from sfc_verify.bounds import robot_constants
from sfc_verify.bounds.engine.eig2 import EigenMaxObjective
from sfc_verify.bounds.engine.interval import PolyObjective, batch_upper
from sfc_verify.bounds.poly import ckernel
from sfc_verify.bounds.poly.forms import tight_problem
from sfc_verify.bounds.poly.lift import RobotPolys
from sfc_verify.bounds.poly.polyfam import COMPILED_MIN_NODES
from sfc_verify.resources import resolve_urdf
from sfc_verify.robot.model import RobotModel
from sfc_verify.trajectory import paper_trajectory

ERD = {
    "so100": "so100.urdf",
    "z1": "z1.urdf",
    "xarm7": "xarm7.urdf",
    "kinova": "kinova.urdf",
    "panda": "panda.urdf",
}
#: The grippers held, as a user would (``--lock``): SO-100 then has 5 joints, Z1 6.
LOCK = {
    "so100": {"gripper": 0.0},
    "z1": {"jointGripper": 0.0},
    "panda": {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0},
}


def load(name: str) -> RobotModel:
    if name in ERD:
        dist = importlib.metadata.distribution("example-robot-data")
        for f in dist.files or []:
            if str(f).endswith("/" + ERD[name]):
                return RobotModel.from_urdf(Path(str(dist.locate_file(f))), LOCK.get(name))
        raise SystemExit(f"{name}: not found in example-robot-data")
    return RobotModel.from_urdf(resolve_urdf(name))


def load_avg() -> str:
    return "load %.1f" % os.getloadavg()[0]


def per_box(arms: list[str]) -> None:
    robot = load("cicese_2dof")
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
        f"per-box bound (CICESE tight k_C1): Arb {arb_box * 1e6:.0f} us, NumPy intervals "
        f"{np_box * 1e6:.1f} us, ratio {arb_box / np_box:.0f}x ({load_avg()})"
    )
    for name in arms:
        r = load(name)
        Pn = _product_polys(r)
        if Pn.raw is not None:
            raw = sum(len(Pn.raw.M[i][j].terms) for i in range(r.n) for j in range(i + 1))
            print(
                f"  {name}: frames rounded ({Pn.rounding.describe()}): M {raw} -> "
                f"{sum(len(Pn.M[i][j].terms) for i in range(r.n) for j in range(i + 1))} terms"
            )
        e = EigenMaxObjective(Pn.M, {v: (-np.pi, np.pi) for v in range(r.n)})
        d = len(e.variables)
        c = rng.uniform(-3, 3, (2048, d))
        cost = {}
        for ev in ("numpy", "compiled"):
            os.environ[ckernel.ENV] = ev
            e.fam.eval(c[:8] - 0.05, c[:8] + 0.05, compiled=ev == "compiled")  # (loads it once)
            t = time.perf_counter()
            e.fam.eval(c - 0.05, c + 0.05, compiled=ev == "compiled")
            fam_box = (time.perf_counter() - t) / len(c)
            t = time.perf_counter()
            e.batch(c - 0.05, c + 0.05)
            cost[ev] = (fam_box, (time.perf_counter() - t) / len(c))
        os.environ.pop(ckernel.ENV)
        (fn, bn), (fc, bc) = cost["numpy"], cost["compiled"]
        print(
            f"  {name} lambda_max{{M}} second-order eigenvalue bound ({d} dims, {e.fam.nterms} "
            f"terms with derivatives, {e.fam.nnodes} tree nodes): interval evaluation "
            f"{fn * 1e6:.0f} us/box NumPy, {fc * 1e6:.0f} us/box compiled ({fn / fc:.1f}x); "
            f"whole bound {bn * 1e6:.0f} -> {bc * 1e6:.0f} us/box ({bn / bc:.1f}x"
            + ("" if e.fam.compiled else f", NumPy in both: below {COMPILED_MIN_NODES} nodes")
            + f"; "
            f"{bc / np_box:.0f}x the CICESE interval box) ({load_avg()})"
        )


def _product_polys(robot: RobotModel) -> RobotPolys:
    """The polynomials the product searches (pruned for n >= 3, near-exact frames rounded)."""
    return importlib.import_module("sfc_verify.bounds.robot_constants")._polys(robot)


def table(name: str, rc) -> list[dict]:
    rows = []
    print(f"{name} ({rc.dof} DOF): total {rc.seconds:.1f} s ({load_avg()})")
    head = f"  {'constant':<15}{'var':<6}{'lower':>12} {'upper':>12} {'gap':>9}"
    print(head + "  method     cert      s")
    for cname, variants in rc.results.items():
        for v, r in variants.items():
            lo = "-" if r.lower is None else f"{r.lower:.6g}"
            hi = "-" if r.upper is None else f"{r.upper:.6g}"
            gap = "-" if r.lower is None or r.upper is None else f"{r.rel_gap:.2%}"
            print(
                f"  {cname:<15}{v:<6}{lo:>12} {hi:>12} {gap:>9}  {r.method:<10} "
                f"{'yes' if r.certified else 'NO':<4}{r.seconds:7.1f}"
            )
            rows.append(
                {
                    "arm": name,
                    "constant": cname,
                    "variant": v,
                    "lower": r.lower,
                    "upper": r.upper,
                    "gap": r.rel_gap,
                    "method": r.method,
                    "certified": r.certified,
                    "seconds": r.seconds,
                }
            )
    return rows


def _strip(d):
    if isinstance(d, dict):
        return {k: _strip(v) for k, v in d.items() if k != "seconds"}
    return d


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--arms", default="cicese_2dof,ur5_3dof")
    ap.add_argument("--boxes", type=int, default=100_000, help="work budget per search")
    ap.add_argument("--rel-tol", type=float, default=0.01)
    ap.add_argument("--workers", action="store_true", help="1 -> 2 worker speed-up (last arm)")
    ap.add_argument("--json", default=None, help="write the tables as JSON")
    args = ap.parse_args()
    arms = [a.strip() for a in args.arms.split(",") if a.strip()]
    per_box(arms)
    rows: list[dict] = []
    base = None
    for name in arms:
        r = load(name)
        rc = robot_constants(
            r, paper_trajectory(r.n), rel_tol=args.rel_tol, max_boxes=args.boxes, budget_s=3600
        )
        rows += table(name, rc)
        if base is None:
            base = rc.seconds
        else:
            print(f"  growth: {rc.seconds / base:.0f}x the time of {arms[0]}")
    if args.workers:
        from sfc_verify.parallel import dask_client

        name = arms[-1]
        r = load(name)
        t = time.perf_counter()
        serial = robot_constants(
            r, paper_trajectory(r.n), rel_tol=args.rel_tol, max_boxes=args.boxes, budget_s=3600
        )
        t1 = time.perf_counter() - t
        with dask_client(2, None) as client:
            t = time.perf_counter()
            par = robot_constants(
                r,
                paper_trajectory(r.n),
                rel_tol=args.rel_tol,
                max_boxes=args.boxes,
                budget_s=3600,
                client=client,
            )
            t2 = time.perf_counter() - t
        same = json.dumps(_strip(serial.to_dict()), default=str) == json.dumps(
            _strip(par.to_dict()), default=str
        )
        print(
            f"{name}: 1 worker {t1:.1f} s, 2 workers {t2:.1f} s, speed-up {t1 / t2:.2f}x; "
            f"same enclosures: {same} ({load_avg()})"
        )
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1, default=str))


if __name__ == "__main__":
    main()
