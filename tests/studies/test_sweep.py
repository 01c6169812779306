"""``sfc-verify sweep`` on the real simulation: samples as scenario overrides, shared runs, the same
results in-process and on 2 workers, bad input as exit 2, the output folder."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from sfc_verify.cli import main
from sfc_verify.parallel import dask_client
from sfc_verify.scenario.load import load_scenario
from sfc_verify.scenario.overrides import with_values
from sfc_verify.scenario.study import parse_study
from sfc_verify.simulation.compile import compile_simulation
from sfc_verify.simulation.metrics import metrics
from sfc_verify.simulation.run import simulate_compiled
from sfc_verify.simulation.setup import load_setup
from sfc_verify.studies.engine import run_study
from sfc_verify.studies.runs import RunTask
from sfc_verify.studies.sampling import draw
from sfc_verify.studies.simulate import SimulationEvaluator, nominal_values
from sfc_verify.studies.spec import SCHEMA

ROOT = Path(__file__).resolve().parents[2]
CTRL = ("pd-ff", "sfc-ff", "sfc-nn")


@pytest.fixture(scope="module")
def short(tmp_path_factory) -> Path:
    """The paper's scenario on a 0.5 s horizon, 1 ms RK4 steps, interpreted (no compiler)."""
    text = (ROOT / "sim" / "paper_cicese.toml").read_text()
    text = text.replace(
        'urdf = "cicese_2dof.urdf"', f'urdf = "{ROOT / "urdf" / "cicese_2dof.urdf"}"'
    )
    text = text.replace(
        "horizon_s = 10.0                      # s\nstep_s = 0.00025",
        "horizon_s = 0.5\nstep_s = 0.001",
    )
    text = text.replace("steady_from_s = 5.0", "steady_from_s = 0.25")
    text = text.replace('integrator = "dopri5"', 'integrator = "rk4"')
    text = text.replace('jit = "auto"', 'jit = "off"')
    p = tmp_path_factory.mktemp("sc") / "short.toml"
    p.write_text(text)
    return p


def _study(tmp: Path, body: str, name: str = "st.toml") -> Path:
    p = tmp / name
    p.write_text(f'schema = "{SCHEMA}"\n' + body)
    return p


MC = """kind = "monte_carlo"
samples = 4
seed = 2
[parameters]
"plant.mass_scale" = {uniform = [0.8, 1.2]}
"controllers.sfc_nn.gamma_per_s" = {uniform = [0.2, 0.8]}
"""


def test_a_task_is_the_simulation_of_the_overridden_scenario(short):
    sc = load_scenario(short)
    ev = SimulationEvaluator(str(sc.path), sc.raw, "st.toml")
    assert ev.relevant("pd-ff", "plant.mass_scale") and ev.relevant("sfc-nn", "plant.mass_scale")
    assert not ev.relevant("pd-ff", "controllers.sfc_nn.gamma_per_s")
    assert not ev.relevant("sfc-nn", "controllers.pd_ff.kp_N_m_per_rad")
    assert ev.relevant("sfc-ff", "controllers.sfc_output_scale")
    assert not ev.relevant("pd-ff", "controllers.sfc_output_scale")
    values = {"plant.mass_scale": (1.15, 0.85), "controllers.sfc_nn.gamma_per_s": 0.7}
    for c in ("sfc-ff", "sfc-nn"):
        kept = tuple((k, v) for k, v in values.items() if ev.relevant(c, k))
        got = ev(RunTask(c, kept, replicate=1))
        setup = load_setup(with_values(sc, dict(kept), "st.toml"))
        run = simulate_compiled(compile_simulation(setup, c), setup, q0_shift=1e-9)
        want = metrics(run, setup, setup.experiment.simulation)
        assert got.rms_total_deg == tuple(want.rms_deg.total)
        assert got.rms_steady_deg == tuple(want.rms_deg.steady)
        assert got.status == want.status


def test_in_process_and_two_workers_agree(short, tmp_path):
    sc = load_scenario(short)
    spec = parse_study(
        {
            "schema": SCHEMA,
            "kind": "grid",
            "parameters": {
                "controllers.sfc_nn.gamma_per_s": {"values": [0.3, 0.9]},
                "plant.mass_scale": {"values": [0.9, 1.1]},
            },
        },
        tmp_path / "g.toml",
        CTRL,
    )
    samples = draw(spec, nominal_values(sc, spec))
    ev = SimulationEvaluator(str(sc.path), sc.raw, str(spec.source))
    one = run_study(spec, samples, ev, progress=False)
    assert one.distinct_runs == {"pd-ff": 2, "sfc-ff": 2, "sfc-nn": 4}
    with dask_client(2) as client:
        two = run_study(spec, samples, ev, client, progress=False)
    for c in CTRL:
        for a, b in zip(one.outcomes[c], two.outcomes[c], strict=True):
            assert [o.rms_total_deg for o in a] == [o.rms_total_deg for o in b]
            assert [o.rms_steady_deg for o in a] == [o.rms_steady_deg for o in b]


def test_sweep_cli_json_and_out(short, tmp_path, capsys):
    study = _study(tmp_path, MC)
    out = tmp_path / "out"
    argv = ["sweep", "--study", str(study), "--scenario", str(short), "--workers", "1"]
    assert main([*argv, "--json", "--out", str(out), "--no-progress"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["schema"] == "sfc-verify/sweep/1" and rec["runs"] == 4
    for c in CTRL:
        m = rec["controllers"][c]
        for s in ("total", "steady"):
            assert set(m["rms_deg"][s]) >= {"mean", "p95", "max"}
            assert len(m["rms_deg"][s]["mean"]) == 2
        assert len(m["converged_fraction"]) == 2 and 0 <= m["diverged_fraction"] <= 1
    assert sorted(p.name for p in out.iterdir()) == [
        "figures",
        "runs.csv",
        "study.md",
        "study.tex",
        "sweep.json",
    ]
    assert len((out / "runs.csv").read_text().splitlines()) == 1 + 4 * 3
    again = main([*argv, "--json", "--no-progress"])
    assert again == 0
    rec2 = json.loads(capsys.readouterr().out)
    rec.pop("execution"), rec2.pop("execution")
    rec.pop("files", None)
    assert rec == rec2  # same seed, same results


@pytest.mark.parametrize(
    "body, words",
    [
        ('kind = "grid"\n[parameters]\n"plant.no_key" = {values = [1.0]}\n', "not a key"),
        (
            'kind = "monte_carlo"\nsamples = 3\n[parameters]\n'
            '"plant.mass_scale" = {uniform = [-0.5, 0.5]}\n',
            "parameters.plant.mass_scale",
        ),
        ('kind = "grid"\n[parameters]\n"plant.saturation" = {values = [1.0]}\n', "not a number"),
        ('kind = "grid"\n[parameters]\n', "at least one"),
    ],
)
def test_sweep_bad_input_is_exit_2(short, tmp_path, capsys, body, words):
    study = _study(tmp_path, body)
    out = tmp_path / "never"
    code = main(
        [
            "sweep",
            "--study",
            str(study),
            "--scenario",
            str(short),
            "--workers",
            "1",
            "--out",
            str(out),
        ]
    )
    err = capsys.readouterr().err
    assert code == 2 and words in err and err.startswith("sfc-verify: error: ")
    assert len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_sweep_missing_study_file(capsys):
    assert main(["sweep", "--study", "/nonexistent/study.toml"]) == 2
    assert "not found" in capsys.readouterr().err


def test_bundled_studies_parse():
    from sfc_verify.resources import resolve_scenario
    from sfc_verify.scenario.study import read_study

    rob = read_study(resolve_scenario("study_robustness"), CTRL)
    assert rob.kind == "monte_carlo" and set(rob.controllers) == set(CTRL)
    assert {"plant.mass_scale", "plant.disturbance_amplitude_N_m"} <= set(rob.keys)
    grid = read_study(resolve_scenario("study_gamma_rates"), CTRL)
    assert grid.kind == "grid" and grid.compare is not None and grid.replicates == 3
    sc = load_scenario(None)
    for spec in (rob, grid):
        for s in draw(spec, nominal_values(sc, spec))[:20]:
            with_values(sc, s.values, spec.source)
    assert np.isclose(
        draw(rob, nominal_values(sc, rob))[0].values["plant.disturbance_amplitude_N_m"][1],
        0.5,
        atol=0.5,
    )
