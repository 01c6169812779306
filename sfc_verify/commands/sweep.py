"""``sfc-verify sweep``: a parameter study (grid or Monte Carlo) of the closed-loop simulation."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from sfc_verify import jsonout
from sfc_verify.fuzzy.guidelines import require_sectorial
from sfc_verify.outdir import check_replaceable_dir
from sfc_verify.resources import resolve_scenario
from sfc_verify.scenario.load import load_scenario
from sfc_verify.scenario.study import read_study
from sfc_verify.simulation.spec import CONTROLLERS

HELP = "run a parameter study (grid or Monte Carlo) of the simulation on a Dask cluster"
DESCRIPTION = """Run the study file's samples of the scenario's closed loop for each controller and
summarise the RMS position errors (degrees: mean, 95th percentile, max per joint), the fraction of
runs that converged (per joint) and that diverged. A study file (schema sfc-verify/study/1, see
sim/study_*.toml) names dotted scenario keys ("plant.mass_scale", "controllers.sfc_nn.gamma_per_s")
with a distribution (kind = "monte_carlo": uniform, loguniform, normal, values; samples, seed) or
value lists (kind = "grid": every combination). Samples depend on the seed only, never on the number
of workers. Runs go to a local Dask cluster (--workers N processes; default: the machine's cores; 1
= in this process) or to an existing one (--scheduler tcp://HOST:8786, started with `dask scheduler`
and `dask worker tcp://HOST:8786`; the workers need sfc-verify installed and the scenario's URDF at
the same path). One kernel is compiled per controller structure and cached (see `simulate --help`);
every gain, plant parameter and initial state of a sample is an input of it. --out DIR writes every
run as runs.csv, the summary as sweep.json, figures (histograms; heat maps for 2-D and 3-D grids,
with the bound of condition (63) when gamma varies) and a study report (study.md, study.tex). Exit
codes: 0 done (divergent runs are results, reported and warned about), 2 bad input."""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("sweep", help=HELP, description=DESCRIPTION)
    p.add_argument("--study", required=True, help="study TOML file or bundled name (sim/)")
    p.add_argument(
        "--scenario",
        default=None,
        help="scenario TOML file or bundled name (default: the study's `scenario`, else the "
        "paper's experiment)",
    )
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="local Dask cluster of N worker processes (default: the machine's cores; 1: run in "
        "this process)",
    )
    where.add_argument(
        "--scheduler", default=None, metavar="ADDRESS", help="an existing Dask scheduler"
    )
    p.add_argument("--json", action="store_true", help="print the summary as JSON (sweep/1)")
    p.add_argument(
        "--out",
        metavar="DIR",
        default=None,
        help="write runs.csv, sweep.json, figures/ and study.md/.tex into DIR (created if needed)",
    )
    p.add_argument(
        "--no-cache", action="store_true", help="do not read or write the kernel and weight cache"
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.add_argument(
        "--allow-non-sectorial",
        action="store_true",
        help="run SFC+FF / SFC+ANN with a fuzzy controller that breaks a design guideline",
    )
    p.set_defaults(func=run)


def _scenario_arg(args: argparse.Namespace, study_path: Path, study_scenario: str | None) -> Any:
    if args.scenario is not None:
        return args.scenario
    if study_scenario is None:
        return None
    local = (study_path.parent / study_scenario).resolve()
    return local if local.exists() else study_scenario


def run(args: argparse.Namespace) -> int:
    from sfc_verify.parallel import check_workers, dask_client
    from sfc_verify.scenario.overrides import with_values
    from sfc_verify.studies import figures
    from sfc_verify.studies.aggregate import sweep_record
    from sfc_verify.studies.engine import run_study
    from sfc_verify.studies.report import foreign_entry, write_outputs
    from sfc_verify.studies.sampling import draw
    from sfc_verify.studies.simulate import (
        GAMMA_KEY,
        SCALE_KEY,
        SimulationEvaluator,
        nominal_values,
    )
    from sfc_verify.studies.table import to_csv

    out = check_replaceable_dir(args.out, "--out", foreign_entry) if args.out is not None else None
    if args.workers is not None:
        check_workers(args.workers)
    study_path = resolve_scenario(args.study)
    spec = read_study(study_path, CONTROLLERS)
    sc = load_scenario(_scenario_arg(args, study_path, spec.scenario))
    if any(c != "pd-ff" for c in spec.controllers):
        require_sectorial(sc.sfc, allow=args.allow_non_sectorial)
    _ = sc.experiment  # a missing or bad experiment section is an error now, not on a worker
    samples = draw(spec, nominal_values(sc, spec))
    for s in samples:  # every sample is a valid scenario before any run starts
        with_values(sc, s.values, spec.source)
    evaluator = SimulationEvaluator(
        str(sc.path), sc.raw, str(spec.source), use_cache=not args.no_cache
    )
    annotations: dict[int, dict[str, Any]] = {}
    c63: dict[str, Any] | None = None
    if GAMMA_KEY in spec.keys or SCALE_KEY in spec.keys or spec.compare is not None:
        annotations, c63 = _condition_63(sc, samples, args.no_progress)
    if args.scheduler is not None:
        cluster = f"Dask scheduler {args.scheduler}"
    elif (args.workers or 0) == 1:
        cluster = "in-process"
    else:
        cluster = "local Dask cluster"
    with dask_client(args.workers, args.scheduler) as client:
        if client is not None and args.scheduler is None:
            cluster += f" ({len(client.scheduler_info()['workers'])} worker processes)"
        study = run_study(
            spec, samples, evaluator, client, progress=not args.no_progress, cluster=cluster
        )
    study.annotations.update(annotations)
    extra: dict[str, Any] = {"study_file": str(spec.source)}
    if c63 is not None:
        extra["condition_63"] = c63
    rec = sweep_record(study, sc.name, extra)
    for c, m in rec["controllers"].items():
        if m["diverged_fraction"] > 0:
            k = round(m["diverged_fraction"] * m["runs"])
            print(
                f"sfc-verify: warning: {c} diverged in {k} of {m['runs']} runs "
                "(non-finite state or the divergence bound left); not in its RMS statistics",
                file=sys.stderr,
            )
    if out is not None:

        def draw_figs(folder: Path) -> dict[str, str]:
            paths = figures.draw(study, folder, gamma_key=GAMMA_KEY)
            return figures.figure_captions(paths, study)

        write_outputs(out, rec, to_csv(study), draw_figs)
    if args.json:
        print(jsonout.dumps(rec, indent=2))
    else:
        _print(rec, out)
    return 0


def _condition_63(sc: Any, samples: list, quiet: bool) -> tuple[dict, dict]:
    from sfc_verify.bounds.robot_constants import robot_constants
    from sfc_verify.fuzzy.constants import spec_constants
    from sfc_verify.studies.simulate import condition_63_annotations

    if not quiet:
        print("sweep: certified lambda{M} bounds and SFC constants for (63) ...", file=sys.stderr)
    const = robot_constants(
        sc.robot, None, rel_tol=sc.analysis.rel_tol, budget_s=sc.analysis.budget_s
    )
    lo = const.get("lambda_min_M", "tight")
    hi = const.get("lambda_max_M", "tight")
    sfc = spec_constants(sc.sfc)
    ab = [j.alpha.value * j.beta.value for j in sfc.joints]
    ann = condition_63_annotations(sc, samples, float(lo.value), float(hi.value), ab)
    info = {
        "definition": "gamma < sqrt(lambda_min{M} lambda_min{AB}) / lambda_max{M} (63), at each "
        "sample's gamma and SFC output scale; lambda{M} of the URDF arm (tight variant)",
        "lambda_min_M": float(lo.value),
        "lambda_max_M": float(hi.value),
        "certified": bool(lo.certified and hi.certified),
        "method": f"{lo.method} / {hi.method}",
        "alpha_beta_N_m": ab,
    }
    return ann, info


def _print(rec: dict[str, Any], out: Path | None) -> None:
    ex = rec["execution"]
    print(
        f"study {rec['study']} on {rec['scenario']}: {rec['kind']}, {rec['samples']} samples x "
        f"{rec['replicates']} replicate(s), {sum(rec['distinct_runs'].values())} distinct runs in "
        f"{ex['wall_time_s']:.1f} s ({ex['where']})"
    )
    print(
        f"  {'controller':<10}{'joint':>6}{'RMS total deg mean/p95/max':>30}"
        f"{'RMS steady deg mean/p95/max':>31}{'converged':>11}{'diverged':>10}"
    )
    for c, m in rec["controllers"].items():
        tot, ss = m["rms_deg"]["total"], m["rms_deg"]["steady"]
        for j in range(len(m["converged_fraction"])):
            t = f"{tot['mean'][j]:.4g}/{tot['p95'][j]:.4g}/{tot['max'][j]:.4g}"
            s = f"{ss['mean'][j]:.4g}/{ss['p95'][j]:.4g}/{ss['max'][j]:.4g}"
            print(
                f"  {c:<10}{j + 1:>6}{t:>30}{s:>31}{100 * m['converged_fraction'][j]:>10.0f}%"
                f"{100 * m['diverged_fraction']:>9.0f}%"
            )
    if "compare" in rec:
        q = rec["compare"]
        every = q["in_every_replicate"]
        print(
            f"  {q['better']} beats {q['than']} ({q['metric']} RMS, every joint, every replicate) "
            f"in {len(every)} of {rec['samples']} samples"
            + (
                f"; (63) holds in {len(q['in_every_replicate_and_63_holds'])} of them"
                if q["condition_63_evaluated"]
                else ""
            )
        )
    if out is not None:
        print(f"  wrote {out}/runs.csv, sweep.json, study.md, study.tex, figures/")
