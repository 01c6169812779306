"""``sfc-verify check``: the verdict on the stability conditions, with margins."""

from __future__ import annotations

import argparse

from sfc_verify import jsonout, warn
from sfc_verify.commands.common import (
    add_arm_selection,
    add_scenario,
    add_work_options,
    arm_selection,
    check_work_options,
    emit_new,
    progress_printer,
)
from sfc_verify.report.format import num
from sfc_verify.scenario.load import load_scenario

HELP = (
    "check conditions (63), (78a), (78b), (80) for a scenario; exit 0 proven, 1 fails/unproven/"
    "undecided, 2 bad input"
)
DESCRIPTION = """Compute every constant (robot: book and tight variants with certified enclosures;
fuzzy controller: exact) and evaluate the paper's sufficient stability conditions (63), (78a),
(78b), (80) for the scenario's gains, with margins, the feasible set of gamma and the verdict:
  proven    all conditions hold on certified constants (exit 0)
  fails     some condition does not hold (exit 1)
  unproven  they hold only on constants that are not all certified, or the fuzzy controller is not
            sectorial (--allow-non-sectorial) (exit 1)
  undecided some condition fails with the computed bounds but holds on their attained ends (values
            some configuration reaches): the bounds, not the design, decide it (exit 1)
The baseline PD+FF (K_p, K_v of [controllers.pd_ff]) gets its own verdict from its classical
sufficient conditions (P63)-(P80) on the same constants (JSON key "baseline"), by the same four
statuses; the exit code is the SFC+ANN verdict's. Bad input (scenario, URDF, a fuzzy controller
that breaks a design guideline) exits 2."""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "check",
        help=HELP,
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_scenario(p)
    add_arm_selection(p)
    p.add_argument(
        "--json",
        action="store_true",
        help="print the whole record as JSON (schema sfc-verify/report/1)",
    )
    p.add_argument(
        "--simulate",
        action="store_true",
        help="also run the closed-loop simulation for the empirical k_omega (N m) of the Delta "
        "condition "
        "(default: no simulation, whatever the scenario's [analysis].simulate says; that key is "
        "for the report)",
    )
    p.add_argument(
        "--allow-non-sectorial",
        action="store_true",
        help="analyse a fuzzy controller that breaks a design guideline (marked as not sectorial)",
    )
    add_work_options(p)
    p.set_defaults(func=run)


def exit_code(status: str) -> int:
    return 0 if status == "proven" else 1


def run(args: argparse.Namespace) -> int:
    from sfc_verify.pipeline import verify

    check_work_options(args)
    lock, tip = arm_selection(args)
    sc = load_scenario(args.scenario, lock, tip)
    warn.emit(sc.warnings)  # before the computation; what-if warnings follow it
    v = verify(
        sc,
        allow_non_sectorial=args.allow_non_sectorial,
        simulate=args.simulate,
        progress=progress_printer(),
        workers=args.workers,
        scheduler=args.scheduler,
        max_boxes=args.max_boxes,
    )
    rec = v.record
    emit_new(rec.warnings, sc.warnings)
    if args.json:
        print(jsonout.dumps(rec.to_dict(), indent=1))
        return exit_code(rec.verdict.status)
    print(f"scenario {rec.scenario.name} ({rec.scenario.path}), arm {rec.arm.robot}")
    for finding in rec.warnings:
        if finding.code.startswith("structure."):
            print(f"  STRUCTURAL FINDING: {finding.message}")
    if not rec.sfc.sectorial:
        print("  WARNING: the fuzzy controller is NOT sectorial (a design guideline fails)")
    for var, conds in rec.conditions.items():
        print(f"  {var} constants:")
        for c in conds:
            print(
                f"    ({c.id:>3}) {c.display_status:<20} lhs {num(c.lhs):>12} {c.relation} rhs "
                f"{num(c.rhs):>12}   margin {num(c.margin, 4):>11}"
            )
        gs = rec.gamma_set[var]
        intervals = [list(iv) for iv in gs.intervals]
        print(f"    feasible gamma: {intervals or 'none'} 1/s — {gs.explanation}")
    print("  what would have to change (tight constants, one factor at a time):")
    for w in rec.whatif.items:
        print(f"    - {w.question}: {w.explanation}")
    dc = rec.delta_condition
    if dc is not None:
        for r in dc.rows:
            print(
                f"  Delta: lambda_min = {num(dc.lambda_min_Delta)} N m vs k_omega "
                f"({r.what}) = {num(r.k_omega_empirical)} N m: {r.status}"
            )
    b = rec.baseline
    print(
        f"  baseline PD+FF (K_p, K_v of [controllers.pd_ff]; {b.variant} constants, gamma = "
        f"{num(b.per_variant[b.variant].gamma)} 1/s: {b.per_variant[b.variant].gamma_rule}):"
    )
    for c in b.conditions:
        print(
            f"    ({c.id:>4}) {c.display_status:<20} lhs {num(c.lhs):>12} {c.relation} rhs "
            f"{num(c.rhs):>12}   margin {num(c.margin, 4):>11}"
        )
    intervals = [list(iv) for iv in b.gamma_set.intervals]
    print(f"    feasible gamma: {intervals or 'none'} 1/s — {b.gamma_set.explanation}")
    print(f"    ({b.assumptions})")
    print(f"verdict: {rec.verdict.status.upper()} — {rec.verdict.reason}")
    print(f"baseline PD+FF verdict: {b.verdict.status.upper()} — {b.verdict.reason}")
    return exit_code(rec.verdict.status)
