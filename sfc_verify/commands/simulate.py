"""``sfc-verify simulate``: closed-loop simulation of PD+FF, SFC+FF and SFC+ANN (paper section
6.5)."""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING

from sfc_verify import jsonout
from sfc_verify.commands.common import (
    add_arm_selection,
    add_scenario,
    arm_selection,
    report_warnings,
)
from sfc_verify.fuzzy.guidelines import require_sectorial
from sfc_verify.outdir import check_output_dir
from sfc_verify.scenario.load import load_scenario
from sfc_verify.simulation.spec import CONTROLLERS

if TYPE_CHECKING:
    from sfc_verify.simulation.run import SimulationResult

HELP = "simulate PD+FF, SFC+FF and SFC+ANN on the scenario's experiment and print RMS errors"
DESCRIPTION = """Simulate the closed loop of the scenario (default: the paper's experiment,
sim/paper_cicese.toml) with a fixed-step integrator (CasADi, JIT-compiled when a C compiler is
found) and print, per controller and joint, the RMS position error over the whole run and the
steady-state window (degrees), max |tau| (N m), time in saturation (s), the convergence verdicts and
the empirical k_omega of eq. (52). A run whose state becomes non-finite or whose tracking error
leaves [simulation] divergence_bound (default 360 deg) is reported DIVERGED, with the time (a
warning on stderr); its RMS figures are flagged. Compiled kernels and pre-trained NN weights are
cached in $SFC_VERIFY_CACHE_DIR, else $XDG_CACHE_HOME/sfc-verify (default ~/.cache/sfc-verify), so
a second run skips the compilation (--no-cache: build in a temporary folder, cache nothing)."""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("simulate", help=HELP, description=DESCRIPTION)
    add_scenario(p)
    add_arm_selection(p)
    p.add_argument(
        "--controller",
        default="all",
        choices=[*CONTROLLERS, "all"],
        help="controller (default: all)",
    )
    p.add_argument("--json", action="store_true", help="print JSON (schema sfc-verify/sim/1)")
    p.add_argument(
        "--plots",
        metavar="DIR",
        default=None,
        help="write PNG plots (errors, torques, weights) to DIR (created if needed)",
    )
    p.add_argument(
        "--allow-non-sectorial",
        action="store_true",
        help="simulate SFC+FF / SFC+ANN with a fuzzy controller that breaks a design guideline "
        "(otherwise exit 2, as for check and report); the output is marked not sectorial",
    )
    p.add_argument(
        "--no-cache",
        action="store_true",
        help="do not read or write the kernel and weight cache (compile and pre-train afresh)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from sfc_verify.simulation.cache import Cache
    from sfc_verify.simulation.run import run_scenario
    from sfc_verify.simulation.setup import load_setup

    if args.plots is not None:
        check_output_dir(args.plots, "--plots")
    lock, tip = arm_selection(args)
    scenario = load_scenario(args.scenario, lock, tip)
    warnings = report_warnings(scenario.warnings)
    controllers = CONTROLLERS if args.controller == "all" else (args.controller,)
    sectorial = True
    if any(c != "pd-ff" for c in controllers):
        sectorial = require_sectorial(scenario.sfc, allow=args.allow_non_sectorial).sectorial
    setup = load_setup(scenario, Cache(enabled=not args.no_cache, progress=_progress))
    res = run_scenario(scenario, controllers=controllers, setup=setup, plot_dir=args.plots)
    for name, m in res.metrics.items():
        if m.divergence is not None:
            print(
                f"sfc-verify: warning: {name} DIVERGED at t = {m.divergence.at_s:.6g} s: "
                f"{m.divergence.reason}; its RMS figures do not describe tracking",
                file=sys.stderr,
            )
    if not sectorial:
        print(
            "sfc-verify: warning: the fuzzy controller is NOT sectorial (a design guideline fails)",
            file=sys.stderr,
        )
    if args.json:
        d = res.to_dict()
        d["sectorial"] = sectorial
        d["warnings"] = warnings
        print(jsonout.dumps(d, indent=2))
        return 0
    _print(res)
    return 0


def _progress(message: str) -> None:
    print(f"simulate: {message}", file=sys.stderr, flush=True)


def _print(res: SimulationResult) -> None:
    integ = res.integration
    how = f"JIT ({integ.compiler})" if integ.jit else "interpreted"
    print(
        f"scenario {res.scenario}: {integ.method} fixed step {integ.fixed_step_s * 1e3:g} ms, "
        f"{integ.steps} steps, controller {integ.controller} ({integ.controller_arithmetic}), {how}"
    )
    print(
        f"  {'controller':<10}{'joint':>6}{'RMS deg':>10}{'RMS ss deg':>12}{'max|e| ss':>11}"
        f"{'max|tau| Nm':>13}{'sat s':>8}  convergence"
    )
    for name, m in res.metrics.items():
        for i, cj in enumerate(m.convergence.joints):
            print(
                f"  {name:<10}{i + 1:>6}{m.rms_deg.total[i]:>10.4f}{m.rms_deg.steady[i]:>12.4f}"
                f"{m.max_abs_error_steady_deg[i]:>11.4f}{m.max_abs_tau_N_m[i]:>13.3f}"
                f"{m.saturation_time_s[i]:>8.3f}  {cj.verdict}"
            )
        if m.divergence is not None:
            print(f"  {'':<10}DIVERGED: {m.divergence.reason}; {m.rms_flag}")
        elif m.status == "not converged":
            err = ", ".join(f"{x:.4g}" for x in m.final_error_deg)
            print(f"  {'':<10}not converged (bounded); final |error| {err} deg")
        sp = m.rms_deg_spread
        if sp is not None and m.divergence is not None:
            print(f"  {'':<10}RMS under {sp.perturbation}: not meaningful (diverged)")
        elif sp is not None:
            rows = zip(sp.total_min, sp.total_max, sp.steady_min, sp.steady_max, strict=True)
            rng = ", ".join(
                f"joint {i + 1} total {a:.3f}-{b:.3f}, steady {c:.3f}-{d:.3f}"
                for i, (a, b, c, d) in enumerate(rows)
            )
            print(f"  {'':<10}RMS under {sp.perturbation}: {rng}")
        w = m.convergence.weights
        if w is not None:
            drift = w.relative_drift_per_s_last_20pct
            print(
                f"  {'':<10}weights: finite {w.finite}, settled {w.settled} "
                f"(drift %/s V {100 * drift['V']:.3g}, W {100 * drift['W']:.3g})"
            )
    k = res.k_omega
    if k is not None:
        print(
            "  empirical k_omega (simulation, not a bound): NN residual "
            f"{k.nn_only_N_m:.4g} N m, with Coulomb friction {k.with_friction_N_m:.4g} N m; "
            f"lambda_min(Delta) = {k.lambda_min_delta_N_m:g} N m"
        )
    p = res.pretrain
    if p:
        print(
            f"  NN pre-training: {p['method']}, seed {p['seed']}, fit RMS error "
            f"{', '.join(f'{x:.3g}' for x in p['fit_rms_error_N_m'])} N m"
        )
    for f in res.plots:
        print(f"  wrote {f}")
