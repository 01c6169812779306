"""The study report (Markdown and LaTeX) and the files of ``sweep --out DIR``.

The document is built from the ``sfc-verify/sweep/1`` record alone (no number is computed here) and
rendered by :mod:`sfc_verify.report.render`, so the Markdown, the LaTeX and the JSON agree. Every
file is written under a temporary name in DIR and renamed into place, so an interrupted run never
leaves a half-written file.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from sfc_verify import jsonout
from sfc_verify.outdir import only_entries, recheck_entries, replacing_dir
from sfc_verify.report.blocks import Document, Figure, Para, Section, Table
from sfc_verify.report.format import num
from sfc_verify.report.render import to_latex, to_markdown

LABELS = {"pd-ff": "PD+FF", "sfc-ff": "SFC+FF", "sfc-nn": "SFC+ANN"}
#: Grids with more points than this are not listed point by point in the report (the CSV has all).
MAX_LISTED_POINTS = 400


def _label(c: str) -> str:
    return LABELS.get(c, c)


def _v(v: Any) -> str:
    if isinstance(v, list):
        return "[" + ", ".join(num(x, 4) for x in v) + "]"
    return num(v, 4)


def _list(ix: list[int], limit: int = 40) -> str:
    return ", ".join(map(str, ix[:limit])) + (" ..." if len(ix) > limit else "")


def _pct(x: float) -> str:
    return f"{100 * x:.0f} %"


def build_study_document(rec: dict[str, Any], figures: dict[str, str]) -> Document:
    """The report of one sweep record; ``figures`` maps file names (relative) to captions."""
    secs: list[Section] = []
    s = Section("Study")
    if rec.get("description"):
        s.blocks.append(Para(rec["description"]))
    mc = rec["kind"] == "monte_carlo"
    s.blocks.append(
        Para(
            f"{'Monte Carlo' if mc else 'Grid'} study on scenario {rec['scenario']}: "
            f"{rec['samples']} {'samples' if mc else 'grid points'}"
            + (f" ({rec['sampling']} sampling, seed {rec['seed']})" if mc else "")
            + f", {rec['replicates']} replicate(s) per sample ({rec['replicate_perturbation']}), "
            f"{rec['runs']} runs per controller; distinct runs computed: "
            + ", ".join(f"{_label(c)} {k}" for c, k in rec["distinct_runs"].items())
            + " (a run that no varied key affects is shared by the samples)."
        )
    )
    s.blocks.append(
        Table(
            ["scenario key", "varied as"],
            [[p["key"], p["description"]] for p in rec["parameters"]],
            caption="Varied parameters (values in the units of the key)",
        )
    )
    secs.append(s)

    s = Section("Results")
    rows = []
    for c, m in rec["controllers"].items():
        tot, ss = m["rms_deg"]["total"], m["rms_deg"]["steady"]
        for j in range(len(m["converged_fraction"])):
            rows.append(
                [
                    _label(c),
                    str(j + 1),
                    f"{num(tot['mean'][j], 4)} / {num(tot['p95'][j], 4)} / {num(tot['max'][j], 4)}",
                    f"{num(ss['mean'][j], 4)} / {num(ss['p95'][j], 4)} / {num(ss['max'][j], 4)}",
                    _pct(m["converged_fraction"][j]),
                    _pct(m["diverged_fraction"]),
                    str(m["rms_statistics_over_runs"]),
                ]
            )
    s.blocks.append(
        Table(
            [
                "controller",
                "joint",
                "RMS total (deg) mean / p95 / max",
                "RMS steady (deg) mean / p95 / max",
                "converged",
                "diverged",
                "RMS over runs",
            ],
            rows,
            caption="RMS position error over the runs that did not diverge; converged and "
            "diverged: fraction of all runs",
        )
    )
    for c, m in rec["controllers"].items():
        if m["diverged_fraction"] > 0:
            t = m.get("diverged_at_s") or {}
            s.blocks.append(
                Para(
                    f"{_label(c)} diverged in {_pct(m['diverged_fraction'])} of the runs"
                    + (
                        f" (first divergence between {num(t['min'], 4)} s and {num(t['max'], 4)} s)"
                        if t
                        else ""
                    )
                    + ": its state became non-finite or left the stated bound. These runs are "
                    "not in the RMS statistics and count as not converged.",
                    strong=True,
                )
            )
    s.blocks.append(Para(rec["statistics"] + "."))
    secs.append(s)

    if "compare" in rec:
        q = rec["compare"]
        s = Section("Question")
        every, med = q["in_every_replicate"], q["in_median"]
        b, t = _label(q["better"]), _label(q["than"])
        what = "steady-state" if q["metric"] == "steady" else "total"
        s.blocks.append(
            Para(
                f"Where does {b} have a smaller {what} RMS error than {t} on every joint? "
                + (
                    f"In {len(every)} of {rec['samples']} samples in every replicate "
                    f"(samples {_list(every)})"
                    if every
                    else f"In none of the {rec['samples']} samples in every replicate"
                )
                + f"; in {len(med)} in the median over replicates.",
                strong=True,
            )
        )
        if q["condition_63_evaluated"]:
            ok = q["in_every_replicate_and_63_holds"]
            s.blocks.append(
                Para(
                    (
                        f"Of these, {len(ok)} satisfy condition (63) (samples {_list(ok)})."
                        if ok
                        else "None of these satisfies condition (63)."
                    )
                    + f" In the median: {len(q['in_median_and_63_holds'])} satisfy (63)."
                )
            )
        secs.append(s)

    if rec["kind"] == "grid" and len(rec["points"]) <= MAX_LISTED_POINTS:
        s = Section("Grid points")
        ctrls = list(rec["controllers"])
        keys = [p["key"] for p in rec["parameters"]]
        header = ["#", *[k.split(".")[-1] for k in keys]]
        header += [f"{_label(c)} steady RMS (deg)" for c in ctrls]
        has63 = any("condition_63" in p for p in rec["points"])
        if has63:
            header.append("(63)")
        rows = []
        for p in rec["points"]:
            row = [str(p["sample"]), *[_v(p["values"][k]) for k in keys]]
            for c in ctrls:
                st = p[c]["status"]
                word = "diverged" if "diverged" in st else ""
                row.append(_v(p[c]["rms_deg"]["steady"]) + (f" ({word})" if word else ""))
            if has63:
                c63 = p.get("condition_63")
                row.append("—" if c63 is None else ("holds" if c63["holds"] else "fails"))
            rows.append(row)
        s.blocks.append(
            Table(header, rows, caption="Median over replicates, per joint; full runs in runs.csv")
        )
        secs.append(s)

    if figures:
        s = Section("Figures")
        for path, cap in figures.items():
            s.blocks.append(Figure(path, cap))
        secs.append(s)

    s = Section("How the runs were judged")
    s.blocks.append(
        Para(
            "Every figure is empirical: a finite-horizon simulation, not a proof. A run is "
            "'diverged' when its state becomes non-finite or leaves the stated bound (the time is "
            "recorded), 'converged' when every joint's error enters its band and stays there "
            "from the start of the steady window on, and 'not converged' otherwise (bounded, with "
            "its final error in runs.csv). Condition (63), where listed, is evaluated with the "
            "scenario's robot constants (not the perturbed plant's)."
        )
    )
    secs.append(s)
    return Document(f"Study {rec['study']}", f"scenario {rec['scenario']}", secs)


#: What ``sweep --out DIR`` writes into DIR (the folder is replaced as a whole, atomically).
SWEEP_FILES = ("runs.csv", "sweep.json", "study.md", "study.tex")
FIGURES_DIR = "figures"
#: Why an existing folder may not be replaced by a sweep's files (None when it may).
foreign_entry = only_entries(SWEEP_FILES, FIGURES_DIR, "a sweep")


def write_outputs(
    out: Path,
    rec: dict[str, Any],
    csv_text: str,
    draw_figures: Any,
) -> list[Path]:
    """Write runs.csv, sweep.json, the figures (``draw_figures(folder) -> {name: caption}``),
    study.md and study.tex as the folder ``out``: built beside it and swapped in atomically
    (:func:`sfc_verify.outdir.replacing_dir`), so after a failure or a kill ``out`` holds the
    previous complete sweep or the new one, and no file of a previous sweep survives."""
    with replacing_dir(out, recheck=recheck_entries(foreign_entry)) as build:
        (build / "runs.csv").write_text(csv_text, encoding="utf-8")
        figdir = build / FIGURES_DIR
        figdir.mkdir()
        caps = draw_figures(figdir)
        figures = {f"{FIGURES_DIR}/{name}": cap for name, cap in caps.items()}
        rec = dict(rec)
        rec["files"] = {"runs": "runs.csv", "figures": sorted(figures)}
        (build / "sweep.json").write_text(jsonout.dumps(rec, indent=1) + "\n", encoding="utf-8")
        doc = build_study_document(rec, figures)
        (build / "study.md").write_text(to_markdown(doc), encoding="utf-8")
        (build / "study.tex").write_text(to_latex(doc), encoding="utf-8")
        written = sorted(p.relative_to(build) for p in build.rglob("*") if p.is_file())
    return [out / p for p in written]
