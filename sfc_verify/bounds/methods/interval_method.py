"""``interval``: rigorous branch and bound over the joint torus (and unit spheres)."""

from __future__ import annotations

import time

from sfc_verify.bounds.certificates.sos_book import refine_book_maximum
from sfc_verify.bounds.engine.eig_interval import EigObjective
from sfc_verify.bounds.engine.interval import (
    PolyObjective,
    maximize_abs_family,
    maximize_batch,
    sample_witness,
)
from sfc_verify.bounds.engine.search import Work, target_for
from sfc_verify.bounds.methods.eigen_method import EIGEN_CONSTANTS, book_maximum, eigen_constant
from sfc_verify.bounds.result import BoundResult, make_result, register
from sfc_verify.bounds.spec import ConstantSpec, gap_ok_for, scale_enclosure, transform_enclosure


@register("interval")
def interval(
    spec: ConstantSpec, rel_tol: float = 1e-3, budget_s: float = 10.0
) -> BoundResult | None:
    t0 = time.perf_counter()
    if spec.variant == "tight" and spec.polys.n >= 3 and spec.name in EIGEN_CONSTANTS:
        return eigen_constant(spec.polys, spec.name, rel_tol, spec.work or Work())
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
            pobj,
            gap_ok_for(pr.transform, rel_tol),
            budget_s=budget_s,
            lower=L,
            witness=w,
            max_boxes=spec.max_boxes,
        )
        lo, hi = transform_enclosure(pr.transform, res.lower, res.upper)
        dims = len(pobj.variables)
    elif spec.entries is not None and spec.polys.n >= 3:
        work = spec.work or Work()
        sr = book_maximum(spec.entries, spec.domain, rel_tol, work)
        upper, how, used = sr.upper, "", "interval"
        if spec.sos_entries and not sr.converged and sr.uppers:
            ref = refine_book_maximum(
                spec.entries,
                sr.uppers,
                sr.lower,
                rel_tol,
                spec.sos_entries,
                progress=work.progress,
                label=f"{spec.name} (book)",
            )
            how = ref.describe()
            if ref.upper < upper:
                upper, used = ref.upper, "sos"
        lo, hi = scale_enclosure(sr.lower, upper, spec.multiplier)
        dims = len({v for p in spec.entries for v in p.variables()})
        note = (
            f"second-order branch and bound (scalar Taylor model) of every entry and its "
            f"negative, {sr.boxes} boxes in {dims} dims"
        )
        if how:
            note += "; " + how
        if upper > target_for(sr.lower, rel_tol):
            note += f"; work budget spent before the requested gap {rel_tol:g}"
        if sr.timed_out:
            note += "; stopped by the wall-clock budget_s (the enclosure depends on machine load)"
        return make_result(
            spec.sense, lo, hi, spec.unit, used, True, time.perf_counter() - t0, note
        )
    elif spec.entries is not None:
        res = maximize_abs_family(
            spec.entries, spec.domain, rel_tol, budget_s, max_boxes=spec.max_boxes
        )
        lo, hi = scale_enclosure(res.lower, res.upper, spec.multiplier)
        dims = len({v for p in spec.entries for v in p.variables()})
    else:
        return None
    note = f"branch and bound, {res.boxes} boxes in {dims} dims"
    if not res.converged:
        note += (
            f"; work budget ({spec.max_boxes} boxes) or wall clock ({budget_s:g} s) spent before "
            f"the requested gap {rel_tol:g}"
        )
    return make_result(
        spec.sense, lo, hi, spec.unit, "interval", True, time.perf_counter() - t0, note
    )
