"""``interval``: rigorous branch and bound over the joint torus (and unit spheres)."""

from __future__ import annotations

import time

from sfc_verify.bounds.eig_interval import EigObjective
from sfc_verify.bounds.interval import (
    PolyObjective,
    maximize_abs_family,
    maximize_batch,
    sample_witness,
)
from sfc_verify.bounds.result import BoundResult, make_result, register
from sfc_verify.bounds.spec import ConstantSpec, gap_ok_for, scale_enclosure, transform_enclosure


@register("interval")
def interval(
    spec: ConstantSpec, rel_tol: float = 1e-3, budget_s: float = 10.0
) -> BoundResult | None:
    t0 = time.perf_counter()
    if spec.name in ("lambda_max_M", "lambda_min_M") and spec.polys.n >= 3:
        which = "max" if spec.name == "lambda_max_M" else "min"
        obj = EigObjective(spec.polys.M, which)
        res = maximize_batch(obj, gap_ok_for("id", rel_tol), budget_s=budget_s)
        lo, hi = (res.lower, res.upper) if which == "max" else (-res.upper, -res.lower)
        note = (
            f"Weyl + Gershgorin/Ostrowski bounds on joint boxes, {res.boxes} boxes in "
            f"{len(obj.variables)} dims"
        )
        if which == "min" and lo < 0:
            lo = 0.0
            note += (
                "; the interval lower bound was negative, reported as 0 "
                "(M(q) is positive semidefinite)"
            )
        if not res.converged:
            note += f"; budget {budget_s:g} s exhausted before the requested gap {rel_tol:g}"
        return make_result(
            spec.sense, lo, hi, spec.unit, "interval", True, time.perf_counter() - t0, note
        )
    if spec.problem is not None:
        pr = spec.problem
        pobj = PolyObjective(pr.f, pr.domain)
        L, w = sample_witness(pobj, 4096)
        res = maximize_batch(
            pobj, gap_ok_for(pr.transform, rel_tol), budget_s=budget_s, lower=L, witness=w
        )
        lo, hi = transform_enclosure(pr.transform, res.lower, res.upper)
        dims = len(pobj.variables)
    elif spec.entries is not None:
        res = maximize_abs_family(spec.entries, spec.domain, rel_tol, budget_s)
        lo, hi = scale_enclosure(res.lower, res.upper, spec.multiplier)
        dims = len({v for p in spec.entries for v in p.variables()})
    else:
        return None
    note = f"branch and bound, {res.boxes} boxes in {dims} dims"
    if not res.converged:
        note += f"; budget {budget_s:g} s exhausted before the requested gap {rel_tol:g}"
    return make_result(
        spec.sense, lo, hi, spec.unit, "interval", True, time.perf_counter() - t0, note
    )
