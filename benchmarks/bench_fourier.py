"""The Fourier basis of the interval families against the monomial one (issue 10).

Run: ``PYTHONPATH=. python benchmarks/bench_fourier.py [--arm ur5_6dof] [--boxes 20000]``

Measured in this process, as ratios:

1. conditioning: sum |coef| / max |value| of ||C(q)||_F^2 (sampled on a grid) in both bases;
2. enclosure width: the mean width of the interval enclosures of the arm's Christoffel symbols
   and mass-matrix entries over random boxes of three radii, Fourier / monomial;
3. the branch and bound of the k_M flattening (sup_q lambda_max(T_(k) T_(k)'), n x n, the joint
   angles only) with the same box budget in both bases: gap and seconds.

The machine is shared: the load average is printed with every timing.
"""

from __future__ import annotations

import argparse
import math
import os
import time

import numpy as np

from sfc_verify.bounds.engine.eig2 import EigenMaxObjective
from sfc_verify.bounds.engine.search import Work, prove_max, sample_lower
from sfc_verify.bounds.methods.eigen_method import flattening_gram
from sfc_verify.bounds.poly.forms import joint_domain
from sfc_verify.bounds.poly.lift import RobotPolys
from sfc_verify.bounds.poly.polyfam import PolyFamily, fourier_terms
from sfc_verify.bounds.poly.trigpoly import TrigPoly, pruning
from sfc_verify.resources import resolve_urdf
from sfc_verify.robot.model import RobotModel


def _load() -> str:
    return f"load {os.getloadavg()[0]:.2f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--arm", default="ur5_6dof", help="a bundled arm (default ur5_6dof)")
    ap.add_argument("--boxes", type=int, default=20_000, help="box budget of each search")
    args = ap.parse_args()
    robot = RobotModel.from_urdf(resolve_urdf(args.arm))
    with pruning(1e-14):
        P = RobotPolys.from_tree(robot.tree)
        n = P.n
        ents = [
            P.c[i][j][k]
            for i in range(n)
            for j in range(n)
            for k in range(n)
            if not P.c[i][j][k].is_zero()
        ]
        f = TrigPoly()
        for p in ents:
            f = f + p * p
    Q = np.random.default_rng(0).uniform(-math.pi, math.pi, (20_000, n))
    top = float(np.max(np.abs(f.eval_np(Q))))
    mono = sum(abs(float(c.mid())) for c in f.terms.values())
    four = sum(abs(float(c.mid())) for c in fourier_terms(f).values())
    print(
        f"{args.arm}: ||C||_F^2, sum |coef| / sampled max: monomial {mono / top:.1f}, "
        f"Fourier {four / top:.2f} (ratio {mono / four:.1f}x)"
    )

    polys = [p.absorb_residues() for p in ents[:60]]
    polys += [P.M[i][j].absorb_residues() for i in range(n) for j in range(i, n)]
    rng = np.random.default_rng(1)
    boxes = []
    for r in (2.0, 0.2, 0.02):
        c = rng.uniform(-math.pi, math.pi, (500, n))
        boxes.append((r, c - r * rng.uniform(0, 1, c.shape), c + r * rng.uniform(0, 1, c.shape)))
    for r, lo, hi in boxes:
        w = {}
        for basis in ("monomial", "fourier"):
            lo_e, hi_e = PolyFamily(polys, list(range(n)), basis).eval(lo, hi)
            w[basis] = float(np.mean(hi_e - lo_e))
        print(
            f"  enclosure width, boxes of radius <= {r} rad: Fourier / monomial "
            f"{w['fourier'] / w['monomial']:.2f}"
        )

    F = flattening_gram(P, "k_M")
    for basis in ("monomial", "fourier"):
        obj = EigenMaxObjective(F, joint_domain(n), basis=basis)
        lower, wit = sample_lower(obj)
        t0 = time.perf_counter()
        res = prove_max(obj, 0.01, Work(max_boxes=args.boxes), lower=lower, witness=wit)
        dt = time.perf_counter() - t0
        gap = (res.upper - res.lower) / res.upper
        print(
            f"  k_M flattening, {basis:8s}: sqrt sup in [{math.sqrt(res.lower):.5g}, "
            f"{math.sqrt(res.upper):.5g}], gap of the square {gap:.3f}, {res.boxes} boxes, "
            f"{dt:.1f} s ({_load()})"
        )


if __name__ == "__main__":
    main()
