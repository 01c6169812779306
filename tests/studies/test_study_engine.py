"""Running studies in-process and on dask clusters; the sweep record, CSV, figures and report."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import numpy as np
import pytest
from study_toy import NOMINAL, ToyEvaluator

from sfc_verify.scenario.study import parse_study
from sfc_verify.studies import figures
from sfc_verify.studies.aggregate import SCHEMA, sweep_record
from sfc_verify.studies.engine import plan, run_study
from sfc_verify.studies.report import write_outputs
from sfc_verify.studies.sampling import draw
from sfc_verify.studies.spec import SCHEMA as STUDY
from sfc_verify.studies.table import to_csv

CTRL = ("pd-ff", "sfc-ff", "sfc-nn")


def spec(kind="monte_carlo", samples=12, replicates=1, compare=None, **params):
    t = {"schema": STUDY, "kind": kind, "seed": 3, "replicates": replicates, "parameters": params}
    if kind == "monte_carlo":
        t["samples"] = samples
    if compare:
        t["compare"] = compare
    return parse_study(t, Path("toy.toml"), CTRL)


MC = {
    "plant.mass_scale": {"uniform": [0.8, 1.2]},
    "controllers.sfc_nn.gamma_per_s": {"uniform": [0.2, 0.8]},
}


def _strip(rec):
    rec = json.loads(json.dumps(rec))
    rec.pop("execution")
    return rec


def test_shared_runs_are_computed_once():
    s = spec(
        "grid",
        replicates=2,
        **{
            "controllers.sfc_nn.gamma_per_s": {"values": [0.2, 0.4, 0.8]},
            "controllers.sfc_nn.r_gain": {"values": [1.0, 2.0]},
        },
    )
    tasks, where = plan(s, draw(s, NOMINAL), ToyEvaluator())
    per = {c: len({k for (cc, _, _), k in where.items() if cc == c}) for c in CTRL}
    assert per == {"pd-ff": 2, "sfc-ff": 2, "sfc-nn": 12}
    assert len(tasks) == 16 and len(where) == 3 * 6 * 2


def test_in_process_record_and_statistics(capsys):
    s = spec(samples=12, **MC)
    study = run_study(s, draw(s, NOMINAL), ToyEvaluator(diverge_above=0.6), progress=True)
    err = capsys.readouterr().err
    assert "sweep toy [" in err and "runs" in err
    rec = sweep_record(study, "toy-scenario")
    assert rec["schema"] == SCHEMA and rec["runs"] == 12
    m = [s.values["plant.mass_scale"] for s in study.samples]
    pd = rec["controllers"]["pd-ff"]
    assert pd["rms_deg"]["total"]["mean"] == pytest.approx(np.mean(m, axis=0))
    assert pd["rms_deg"]["total"]["max"] == pytest.approx(np.max(m, axis=0))
    assert pd["rms_deg"]["total"]["p95"] == pytest.approx(np.percentile(m, 95, axis=0))
    assert pd["diverged_fraction"] == 0 and pd["converged_fraction"] == [1.0, 1.0]
    g = np.array([s.values["controllers.sfc_nn.gamma_per_s"] for s in study.samples])
    nn = rec["controllers"]["sfc-nn"]
    assert nn["diverged_fraction"] == pytest.approx(np.mean(g > 0.6))
    assert 0 < nn["diverged_fraction"] < 1
    assert nn["rms_statistics_over_runs"] == int(np.sum(g <= 0.6))
    ok = np.array([[abs(x - 1) * 2.6, abs(x - 1) * 2.6 + 0.1] for x in g[g <= 0.6]])
    assert nn["rms_deg"]["steady"]["max"] == pytest.approx(ok.max(axis=0))
    assert nn["diverged_at_s"] == {"min": 0.5, "max": 0.5}


def test_same_results_in_process_and_on_1_and_2_workers():
    from distributed import Client, LocalCluster

    s = spec(samples=10, replicates=2, **MC)
    samples = draw(s, NOMINAL)
    ev = ToyEvaluator(diverge_above=0.6)
    ref = run_study(s, samples, ev, progress=False)
    recs = []
    for workers in (1, 2):
        with (
            LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0"
            ) as cluster,
            Client(cluster) as client,
        ):
            st = run_study(s, samples, ev, client=client, progress=False)
            assert st.workers == workers
            recs.append(st)
            if workers == 2:  # an exception in a run reaches the driver
                with pytest.raises(RuntimeError, match="toy failure"):
                    run_study(
                        s, samples, ToyEvaluator(raise_above=1.1), client=client, progress=False
                    )
    want = _strip(sweep_record(ref, "x"))
    for st in recs:
        assert _strip(sweep_record(st, "x")) == want
        assert to_csv(st).replace(",0.0,", ",") == to_csv(ref).replace(",0.0,", ",")


def test_compare_question_and_condition_63_annotation():
    s = spec(
        "grid",
        replicates=2,
        compare={"better": "sfc-nn", "than": "sfc-ff"},
        **{
            "controllers.sfc_nn.gamma_per_s": {"values": [0.3, 0.9, 1.0, 1.1, 2.0]},
            "controllers.sfc_nn.r_gain": {"values": [0.5, 3.0]},
        },
    )
    study = run_study(s, draw(s, NOMINAL), ToyEvaluator(diverge_above=1.9), progress=False)
    for smp in study.samples:
        g = smp.values["controllers.sfc_nn.gamma_per_s"]
        study.annotations[smp.index] = {
            "condition_63": {"bound": 0.95, "holds": g < 0.95, "margin": 0.95 - g}
        }
    rec = sweep_record(study, "x")
    # sfc-ff steady = (1.0, 1.1); sfc-nn steady = |g - 1| r + (0, 0.1) + 1e-3 k
    want = []
    for smp in study.samples:
        g = smp.values["controllers.sfc_nn.gamma_per_s"]
        r = smp.values["controllers.sfc_nn.r_gain"]
        if g < 1.9 and abs(g - 1) * r + 1e-3 < 1.0:
            want.append(smp.index)
    c = rec["compare"]
    assert c["in_every_replicate"] == want
    assert c["in_every_replicate_and_63_holds"] == [
        i for i in want if study.samples[i].values["controllers.sfc_nn.gamma_per_s"] < 0.95
    ]
    assert len(rec["points"]) == 10 and rec["points"][0]["condition_63"]["bound"] == 0.95
    assert 9 not in c["in_median"]  # gamma = 2.0 diverges: never a win


def test_csv_has_one_row_per_run_and_exact_numbers():
    s = spec(samples=5, replicates=2, **MC)
    study = run_study(s, draw(s, NOMINAL), ToyEvaluator(), progress=False)
    rows = list(csv.DictReader(io.StringIO(to_csv(study))))
    assert len(rows) == 5 * 2 * 3
    r = rows[0]
    assert set(r) >= {
        "sample",
        "replicate",
        "controller",
        "plant.mass_scale[1]",
        "plant.mass_scale[2]",
        "controllers.sfc_nn.gamma_per_s",
        "status",
        "rms_total_deg[1]",
        "rms_steady_deg[2]",
        "converged[1]",
    }
    assert float(r["plant.mass_scale[1]"]) == study.samples[0].values["plant.mass_scale"][0]
    assert float(r["rms_total_deg[1]"]) == study.outcomes[r["controller"]][0][0].rms_total_deg[0]


@pytest.mark.parametrize(
    "kind, params, expect",
    [
        ("monte_carlo", MC, {"hist_rms_total.png", "hist_rms_steady.png"}),
        (
            "grid",
            {"controllers.sfc_nn.gamma_per_s": {"values": [0.2, 0.5, 0.9]}},
            {"line_rms_total.png", "line_rms_steady.png"},
        ),
        (
            "grid",
            {
                "controllers.sfc_nn.gamma_per_s": {"values": [0.2, 0.5, 0.9]},
                "controllers.sfc_nn.r_gain": {"logspace": [0.1, 10, 3]},
            },
            {
                "heat_rms_steady_pd-ff.png",
                "heat_rms_steady_sfc-ff.png",
                "heat_rms_steady_sfc-nn.png",
            },
        ),
        (
            "grid",
            {
                "controllers.sfc_nn.gamma_per_s": {"values": [0.2, 0.9]},
                "controllers.sfc_nn.r_gain": {"values": [0.1, 10]},
                "controllers.sfc_nn.f_gain": {"values": [1, 2]},
            },
            {
                "heat_rms_steady_pd-ff.png",
                "heat_rms_steady_sfc-ff.png",
                "heat_rms_steady_sfc-nn.png",
            },
        ),
        (
            "grid",
            {
                "controllers.sfc_nn.gamma_per_s": {"values": [0.2, 0.9]},
                "controllers.sfc_nn.r_gain": {"values": [0.1, 10]},
                "controllers.sfc_nn.f_gain": {"values": [1, 2]},
                "plant.mass_scale": {"values": [1, 1.1]},
            },
            set(),
        ),
    ],
)
def test_outputs_written_completely(tmp_path, kind, params, expect):
    s = spec(kind, samples=30, compare={"better": "sfc-nn", "than": "sfc-ff"}, **params)
    study = run_study(s, draw(s, NOMINAL), ToyEvaluator(diverge_above=0.85), progress=False)
    for smp in study.samples:
        g = smp.values["controllers.sfc_nn.gamma_per_s"]
        study.annotations[smp.index] = {
            "condition_63": {"bound": 0.32, "holds": g < 0.32, "margin": 0.32 - g}
        }
    rec = sweep_record(study, "toy")

    def draw_figs(folder):
        paths = figures.draw(study, folder, gamma_key="controllers.sfc_nn.gamma_per_s")
        return figures.figure_captions(paths, study)

    out = tmp_path / "out"
    write_outputs(out, rec, to_csv(study), draw_figs)
    names = {p.name for p in (out / "figures").iterdir()}
    assert names == expect
    assert sorted(p.name for p in out.iterdir()) == [
        "figures",
        "runs.csv",
        "study.md",
        "study.tex",
        "sweep.json",
    ]
    md = (out / "study.md").read_text()
    assert "## Results" in md and "## Question" in md
    assert ("diverged in" in md) == (rec["controllers"]["sfc-nn"]["diverged_fraction"] > 0)
    for n in expect:
        assert f"figures/{n}" in md and f"figures/{n}" in (out / "study.tex").read_text()
    assert json.loads((out / "sweep.json").read_text())["files"]["runs"] == "runs.csv"


def test_progress_lines_off_a_terminal():
    import io as _io

    from sfc_verify.studies.progress import Progress

    buf = _io.StringIO()
    bar = Progress(4, "sweep x", stream=buf, interval_s=0.0)
    for _ in range(4):
        bar.advance()
    bar.close()
    lines = buf.getvalue().splitlines()
    assert lines[-1].startswith("sweep x [") and "4/4 runs" in lines[-1]
    assert all("\r" not in ln for ln in lines)
    quiet = _io.StringIO()
    Progress(4, "q", stream=quiet, enabled=False).advance()
    assert quiet.getvalue() == ""
