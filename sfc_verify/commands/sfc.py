"""``sfc-verify sfc``: the sectorial fuzzy controller's guideline checks and constants."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from sfc_verify import jsonout
from sfc_verify.commands.common import (
    add_arm_selection,
    add_scenario,
    arm_selection,
    report_warnings,
)
from sfc_verify.fuzzy.constants import (
    ClosedFormUnavailable,
    SFCConstants,
    SpecConstants,
    joint_constants,
)
from sfc_verify.fuzzy.guidelines import GuidelineReport, require_sectorial
from sfc_verify.outdir import check_output_dir
from sfc_verify.scenario.load import LoadedScenario, load_scenario

HELP = (
    "check the SFC design guidelines and compute its constants rho, zeta, alpha, varphi, delta, "
    "beta"
)
DESCRIPTION = """Read the [sfc] section of a scenario (default: the paper's experiment), check every
design guideline of the paper's section 3 (pass/fail with a reason), and compute the constants of
Properties 3-8 from the controller itself, exactly, cell by cell (no sampling): rho (N m/rad), zeta
(N m s/rad; the Property 3 sector and the Property 8 bound), alpha (N m; Property 7, with the
paper's formula (23) side by side), varphi (1/rad), delta (N m), beta. Exit codes: 0 sectorial and
analysed; 1 analysed with --allow-non-sectorial although a guideline fails (every output says "not
sectorial"); 2 bad input or a guideline fails."""

ROWS = (
    ("rho", "rho"),
    ("zeta_sector", "zeta (P3)"),
    ("zeta_origin", "zeta (P8)"),
    ("zeta", "zeta (both)"),
    ("alpha", "alpha"),
    ("alpha_eq23", "alpha eq.(23)"),
    ("varphi", "varphi"),
    ("delta", "delta"),
    ("beta", "beta"),
)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("sfc", help=HELP, description=DESCRIPTION)
    add_scenario(p)
    add_arm_selection(p)
    p.add_argument("--json", action="store_true", help="print JSON (schema sfc-verify/sfc/1)")
    p.add_argument(
        "--allow-non-sectorial",
        action="store_true",
        help="analyse a controller that breaks a guideline anyway (marked 'not sectorial')",
    )
    p.add_argument(
        "--plot",
        metavar="DIR",
        default=None,
        help="write a control-surface PNG per joint into DIR (created if needed; axes in the "
        "scenario's units)",
    )
    p.set_defaults(func=run)


def _fmt(v: float) -> str:
    return f"{v:.6g}" if math.isfinite(v) else str(v)


def run(args: argparse.Namespace) -> int:
    if args.plot:
        check_output_dir(args.plot, "--plot")
    lock, tip = arm_selection(args)
    scenario = load_scenario(args.scenario, lock, tip)
    warnings = report_warnings(scenario.warnings)
    spec = scenario.sfc
    report = require_sectorial(spec, allow=args.allow_non_sectorial)
    sectorial = report.sectorial
    consts, unavailable = [], None
    try:
        consts = [
            joint_constants(j, sectorial=report.joints[k].passed) for k, j in enumerate(spec.joints)
        ]
    except ClosedFormUnavailable as exc:
        unavailable = str(exc)
    written = []
    if args.plot:
        out = Path(args.plot)
        from sfc_verify.fuzzy.plot import plot_control_surface

        eu = "deg" if spec.units.get("error") == "deg" else "rad"
        ru = "deg/s" if spec.units.get("rate") == "deg/s" else "rad/s"
        for j in spec.joints:
            written.append(
                str(plot_control_surface(j, out / f"sfc_surface_joint{j.index + 1}.png", eu, ru))
            )
    if args.json:
        _print_json(scenario, report, consts, unavailable, written, warnings)
    else:
        _print_text(scenario, report, consts, unavailable, written)
    return 0 if sectorial else 1


def _print_json(
    scenario: LoadedScenario,
    report: GuidelineReport,
    consts: list[SFCConstants],
    unavailable: str | None,
    written: list[str],
    warnings: list,
) -> None:
    spec = scenario.sfc
    doc = {
        "schema": "sfc-verify/sfc/1",
        "scenario": str(scenario.path),
        "sectorial": report.sectorial,
        "units_as_written": spec.units,
        "guidelines": report.to_dict(),
        "constants": None
        if unavailable
        else SpecConstants(tuple(consts), report.sectorial).to_dict(),
        "constants_unavailable": unavailable,
        "plots": written,
        "warnings": warnings,
    }
    print(jsonout.dumps(doc, indent=2))


def _print_text(
    scenario: LoadedScenario,
    report: GuidelineReport,
    consts: list[SFCConstants],
    unavailable: str | None,
    written: list[str],
) -> None:
    spec = scenario.sfc
    sectorial = report.sectorial
    print(f"SFC of scenario {scenario.name} ({scenario.path})")
    print(
        f"  units as written: error {spec.units['error']}, rate {spec.units['rate']}, output "
        f"{spec.units['output']}; everything below is SI (rad, rad/s, N m)"
    )
    if not sectorial:
        print(
            "  *** NOT SECTORIAL: a design guideline fails; Properties 1-8 are not guaranteed ***"
        )
    print("Design guidelines (paper section 3):")
    for jg in report.joints:
        print(f"  joint {jg.joint + 1}: {'sectorial' if jg.passed else 'NOT sectorial'}")
        for check in jg.checks:
            print(f"    [{'pass' if check.passed else 'FAIL'}] {check.name}: {check.reason}")
    if unavailable:
        print(f"Constants: not available: {unavailable}")
    else:
        print(
            "Constants (method: closed_form (cell-wise), exact per partition cell; eq. (23): "
            "paper formula):"
        )
        head = "".join(f"{'joint ' + str(c.joint + 1):>16}" for c in consts)
        print(f"  {'constant':<15}{head}  unit")
        for key, label in ROWS:
            vals = "".join(f"{_fmt(getattr(c, key).value):>16}" for c in consts)
            print(f"  {label:<15}{vals}  {getattr(consts[0], key).unit}")
        for c in consts:
            if c.alpha_disagrees:
                ce = c.alpha_eq23_counterexample
                kind = (
                    "OVERESTIMATES the exact alpha: Property 7 with it fails, e.g. at q~ = "
                    f"{ce[0]:.4g} rad ({math.degrees(ce[0]):.4g} deg), dq~ = {ce[1]:.4g} rad/s, "
                    f"where "
                    f"[phi(q~,dq~) - phi(0,dq~)]/tanh(q~) = {ce[2]:.4g} N m"
                    if c.alpha_eq23_unsafe and ce is not None
                    else "is below the exact alpha (conservative)"
                )
                print(
                    f"  joint {c.joint + 1}: eq. (23) gives alpha = {_fmt(c.alpha_eq23.value)} N "
                    f"m, the exact "
                    f"infimum is {_fmt(c.alpha.value)} N m: eq. (23) {kind}"
                )
            bad = [k for k, (ok, _) in c.properties.items() if not ok]
            print(
                f"  joint {c.joint + 1}: Properties "
                f"{', '.join(k for k in c.properties if k not in bad)} hold"
                + (f"; {', '.join(bad)} FAIL" if bad else "")
            )
        print(
            "  zeta (P3): sector of phi(q~,dq~) - phi(q~,0) in dq~; zeta (P8): |phi(0,dq~)| <= "
            "zeta |dq~|, "
            "used in (26)/(80)"
        )
    for w in written:
        print(f"wrote {w}")
