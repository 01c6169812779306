"""The flattening search on the factor T (gram_eig) against the expanded Gram T T' (issue 21).

Run: ``PYTHONPATH=. python benchmarks/bench_gram.py [--arm ur5_6dof] [--urdf F --lock J=V]
[--boxes 20000] [--constant k_C1]``

Measured in this process, as ratios factored / expanded: the build (Gram products and families),
the terms of the interval family, the seconds per box, and the certified upper end of
sup lambda_max(T T') after the same box budget (both searches serial). The expanded Gram is
built without the size limit, so on large arms (SO-100, Kinova) its build alone takes minutes:
that is the point. The machine is shared: the load average is printed with every timing.
"""

from __future__ import annotations

import argparse
import os
import time

from sfc_verify.bounds.engine.eig2 import EigenMaxObjective
from sfc_verify.bounds.engine.gram_eig import GramEigenMaxObjective
from sfc_verify.bounds.engine.search import Work, prove_max, sample_lower
from sfc_verify.bounds.methods.eigen_method import flattening_factor, flattening_gram
from sfc_verify.bounds.poly.forms import joint_domain
from sfc_verify.bounds.robot_constants import _polys
from sfc_verify.resources import resolve_urdf
from sfc_verify.robot.model import RobotModel


def _load() -> str:
    return f"load {os.getloadavg()[0]:.2f}"


def _search(obj, boxes: int) -> tuple[float, float, int]:
    """(upper, seconds, boxes) of a serial search of ``boxes`` boxes."""
    t = time.perf_counter()
    lo, wit = sample_lower(obj, count=512)
    res = prove_max(obj, 1e-6, Work(max_boxes=boxes), lower=lo, witness=wit)
    return res.upper, time.perf_counter() - t, res.boxes


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--arm", default="ur5_6dof", help="a bundled arm (default ur5_6dof)")
    ap.add_argument("--urdf", help="a URDF file instead of --arm")
    ap.add_argument("--lock", action="append", default=[], help="NAME=VALUE (rad), repeatable")
    ap.add_argument("--boxes", type=int, default=20_000, help="box budget of each search")
    ap.add_argument("--constant", default="k_C1", choices=("k_M", "k_C1", "k_C2"))
    args = ap.parse_args()
    lock = {k: float(v) for k, v in (s.split("=", 1) for s in args.lock)}
    path = args.urdf or resolve_urdf(args.arm)
    robot = RobotModel.from_urdf(path, lock or None)
    P = _polys(robot)
    dom = joint_domain(P.n)
    name = args.constant

    t = time.perf_counter()
    fact = GramEigenMaxObjective(flattening_factor(P, name), dom)
    tf = time.perf_counter() - t
    t = time.perf_counter()
    prod = EigenMaxObjective(flattening_gram(P, name), dom, basis="fourier")
    tp = time.perf_counter() - t
    print(f"{path} ({P.n} joints), {name}, {args.boxes} boxes per search")
    print(f"build: factored {tf:.2f} s, expanded {tp:.2f} s, ratio {tf / tp:.3f} ({_load()})")
    print(
        f"family terms: factored {fact.fam.nterms}, expanded {prod.fam.nterms}, "
        f"ratio {fact.fam.nterms / prod.fam.nterms:.3f}"
    )
    uf, sf, bf = _search(fact, args.boxes)
    print(f"factored: upper {uf:.6g}, {sf:.1f} s, {1e3 * sf / bf:.3f} ms per box ({_load()})")
    up, sp, bp = _search(prod, args.boxes)
    print(f"expanded: upper {up:.6g}, {sp:.1f} s, {1e3 * sp / bp:.3f} ms per box ({_load()})")
    ratio = sf / bf / (sp / bp)
    print(f"ratios factored / expanded: time per box {ratio:.3f}, upper {uf / up:.4f}")


if __name__ == "__main__":
    main()
