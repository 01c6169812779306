"""The study's summary record, schema ``sfc-verify/sweep/1``.

Per controller, over all runs (samples x replicates): RMS statistics of the position error
(degrees, per joint; mean, 95th percentile (linear interpolation), max, plus min and median) over
the runs that did **not** diverge (a diverged run has no meaningful RMS; how many runs the
statistics cover is stated), the fraction of runs in which each joint converged (a diverged run
counts as not converged), and the fractions of diverged and of bounded-but-not-converged runs.
For a grid, every point is listed. With a ``[compare]`` question, the samples where ``better`` has
a smaller RMS than ``than`` on every joint are listed: "in every replicate" (the worst replicate of
``better`` beats the best of ``than``) and "in the median"; a diverged run never wins.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from sfc_verify.studies.engine import StudyRuns
from sfc_verify.studies.runs import RunOutcome
from sfc_verify.studies.sampling import Sample
from sfc_verify.studies.spec import REPLICATE_SHIFT_RAD, Parameter

SCHEMA = "sfc-verify/sweep/1"


def _stats(x: np.ndarray) -> dict[str, list[float]]:
    """x: (runs, joints) -> per-joint statistics (NaN lists when there are no runs)."""
    if x.shape[0] == 0:
        nan = [float("nan")] * x.shape[1]
        return {"mean": nan, "p95": nan, "max": nan, "min": nan, "median": nan}
    return {
        "mean": x.mean(axis=0).tolist(),
        "p95": np.percentile(x, 95, axis=0).tolist(),
        "max": x.max(axis=0).tolist(),
        "min": x.min(axis=0).tolist(),
        "median": np.median(x, axis=0).tolist(),
    }


def _metric(o: RunOutcome, metric: str) -> tuple[float, ...]:
    return o.rms_steady_deg if metric == "steady" else o.rms_total_deg


def controller_summary(runs: list[RunOutcome]) -> dict[str, Any]:
    """The per-controller block of the sweep record."""
    n = len(runs)
    joints = len(runs[0].rms_total_deg) if runs else 0
    ok = [o for o in runs if not o.diverged]
    tot = np.array([o.rms_total_deg for o in ok], dtype=float).reshape(len(ok), joints)
    ss = np.array([o.rms_steady_deg for o in ok], dtype=float).reshape(len(ok), joints)
    conv = np.array([o.converged for o in runs], dtype=bool).reshape(n, joints)
    div = [o for o in runs if o.diverged]
    out: dict[str, Any] = {
        "rms_deg": {"total": _stats(tot), "steady": _stats(ss)},
        "rms_statistics_over_runs": len(ok),
        "converged_fraction": (conv.mean(axis=0) if n else np.zeros(joints)).tolist(),
        "all_joints_converged_fraction": float(conv.all(axis=1).mean()) if n else 0.0,
        "diverged_fraction": len(div) / n if n else 0.0,
        "not_converged_fraction": sum(o.status == "not converged" for o in runs) / n if n else 0.0,
        "runs": n,
    }
    if div:
        times = [o.diverged_at_s for o in div if o.diverged_at_s is not None]
        out["diverged_at_s"] = {"min": min(times), "max": max(times)} if times else None
    if ok and ok[0].max_abs_tau_N_m:
        out["max_abs_tau_N_m"] = {
            "max": np.max([o.max_abs_tau_N_m for o in ok], axis=0).tolist(),
        }
    return out


def _values_json(values: dict) -> dict:
    return {k: list(v) if isinstance(v, tuple) else v for k, v in values.items()}


def _point(s: Sample, study: StudyRuns) -> dict[str, Any]:
    d: dict[str, Any] = {"sample": s.index, "values": _values_json(s.values)}
    for c, per in study.outcomes.items():
        outs = per[s.index]
        d[c] = {
            "status": [o.status for o in outs],
            "rms_deg": {
                "total": np.median([o.rms_total_deg for o in outs], axis=0).tolist(),
                "steady": np.median([o.rms_steady_deg for o in outs], axis=0).tolist(),
            },
        }
        if len(outs) > 1:
            d[c]["rms_deg"]["steady_range"] = [
                np.min([o.rms_steady_deg for o in outs], axis=0).tolist(),
                np.max([o.rms_steady_deg for o in outs], axis=0).tolist(),
            ]
    if s.index in study.annotations:
        d.update(study.annotations[s.index])
    return d


def compare(study: StudyRuns) -> dict[str, Any] | None:
    """The answer to the study's ``[compare]`` question (None without one)."""
    q = study.spec.compare
    if q is None:
        return None
    every, median = [], []
    for s in study.samples:
        b = study.outcomes[q.better][s.index]
        t = study.outcomes[q.than][s.index]
        if any(o.diverged for o in b):
            continue
        bm = np.array([_metric(o, q.metric) for o in b], dtype=float)
        # a diverged run of `than` counts as an infinite error: anything finite beats it
        tm = np.array(
            [np.full(bm.shape[1], np.inf) if o.diverged else _metric(o, q.metric) for o in t],
            dtype=float,
        )
        if np.all(bm.max(axis=0) < tm.min(axis=0)):
            every.append(s.index)
        if np.all(np.median(bm, axis=0) < np.median(tm, axis=0)):
            median.append(s.index)
    ann = study.annotations

    def holds63(i: int) -> bool | None:
        c = ann.get(i, {}).get("condition_63")
        return None if c is None else bool(c["holds"])

    return {
        "question": f"samples where {q.better} has a smaller {q.metric}-state RMS error than "
        f"{q.than} on every joint"
        if q.metric == "steady"
        else f"samples where {q.better} has a smaller total RMS error than {q.than} on every joint",
        "better": q.better,
        "than": q.than,
        "metric": q.metric,
        "in_every_replicate": every,
        "in_median": median,
        "in_every_replicate_and_63_holds": [i for i in every if holds63(i)],
        "in_median_and_63_holds": [i for i in median if holds63(i)],
        "condition_63_evaluated": any("condition_63" in a for a in ann.values()),
    }


def _parameter_json(p: Parameter) -> dict[str, Any]:
    return {
        "key": p.key,
        "distribution": p.distribution,
        "args": [list(a) if isinstance(a, tuple) else a for a in p.args],
        "relative": p.relative,
        "per_element": p.per_element,
        "axis": p.axis,
        "description": p.describe(),
    }


def sweep_record(
    study: StudyRuns, scenario: str, extra: dict[str, Any] | None = None
) -> dict[str, Any]:
    """The ``sfc-verify/sweep/1`` record of a finished study."""
    spec = study.spec
    rec: dict[str, Any] = {
        "schema": SCHEMA,
        "study": spec.name,
        "description": spec.description,
        "kind": spec.kind,
        "scenario": scenario,
        "seed": spec.seed,
        "sampling": spec.sampling if spec.kind == "monte_carlo" else "grid",
        "samples": len(study.samples),
        "replicates": spec.replicates,
        "replicate_perturbation": f"q_1(0) + k * {REPLICATE_SHIFT_RAD:g} rad, "
        f"k = 0..{spec.replicates - 1}",
        "runs": study.runs,
        "distinct_runs": study.distinct_runs,
        "parameters": [_parameter_json(p) for p in spec.parameters],
        "controllers": {
            c: controller_summary([o for per in study.outcomes[c] for o in per])
            for c in spec.controllers
        },
        "statistics": "RMS over runs that did not diverge; p95 = 95th percentile (linear "
        "interpolation); converged: |q~_i| stays in its band from the steady window on "
        "(finite horizon, empirical); a diverged run counts as not converged",
        "execution": {
            "where": study.cluster,
            "workers": study.workers,
            "wall_time_s": study.wall_time_s,
            "distinct_runs_per_s": study.total_distinct / study.wall_time_s
            if study.wall_time_s > 0
            else None,
        },
    }
    if spec.kind == "grid":
        rec["axes"] = [[p.key for p in ax] for ax in spec.grid_axes()]
        rec["points"] = [_point(s, study) for s in study.samples]
    cmp = compare(study)
    if cmp is not None:
        rec["compare"] = cmp
    if extra:
        rec.update(extra)
    return rec
