"""Every run of a study as CSV: one row per (sample, replicate, controller).

Columns: ``sample``, ``replicate``, ``controller``, then every varied key (a per-element key gets
one column per element, ``key[1]`` ... 1-based), then the outcome: ``status``, ``diverged_at_s``,
``rms_total_deg[j]``, ``rms_steady_deg[j]``, ``converged[j]``, ``final_error_deg[j]``,
``max_abs_tau_N_m[j]`` (j = joint, 1-based), ``wall_time_s``, ``reason``. Numbers are written with
``repr`` (shortest exact round trip), so the file reproduces the runs' figures bit for bit.
"""

from __future__ import annotations

import csv
import io

from sfc_verify.studies.engine import StudyRuns
from sfc_verify.studies.sampling import Value


def _cols(key: str, v: Value) -> list[str]:
    return [key] if isinstance(v, float) else [f"{key}[{i + 1}]" for i in range(len(v))]


def _cells(v: Value) -> list[str]:
    return [repr(v)] if isinstance(v, float) else [repr(x) for x in v]


def _num(x: float | None) -> str:
    return "" if x is None else repr(float(x))


def to_csv(study: StudyRuns) -> str:
    """The CSV text (header first)."""
    if not study.samples:
        return ""
    first = study.samples[0].values
    joints = len(next(iter(study.outcomes.values()))[0][0].rms_total_deg)
    header = ["sample", "replicate", "controller"]
    for k, v in first.items():
        header += _cols(k, v)
    header += ["status", "diverged_at_s"]
    for name in (
        "rms_total_deg",
        "rms_steady_deg",
        "converged",
        "final_error_deg",
        "max_abs_tau_N_m",
    ):
        header += [f"{name}[{j + 1}]" for j in range(joints)]
    header += ["wall_time_s", "reason"]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for s in study.samples:
        vals = [c for v in s.values.values() for c in _cells(v)]
        for r in range(study.spec.replicates):
            for c in study.spec.controllers:
                o = study.outcomes[c][s.index][r]
                tau: list[float | None] = list(o.max_abs_tau_N_m) or [None] * joints
                w.writerow(
                    [s.index, r, c, *vals, o.status, _num(o.diverged_at_s)]
                    + [_num(x) for x in o.rms_total_deg]
                    + [_num(x) for x in o.rms_steady_deg]
                    + [str(bool(x)).lower() for x in o.converged]
                    + [_num(x) for x in o.final_error_deg]
                    + [_num(x) for x in tau]
                    + [_num(o.wall_time_s), o.reason]
                )
    return buf.getvalue()
