"""``sfc-verify report`` (also ``sfc-verify --report``): the gain-condition report."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from sfc_verify import warn
from sfc_verify.commands.common import (
    add_arm_selection,
    add_scenario,
    add_work_options,
    arm_selection,
    check_work_options,
    emit_new,
    progress_printer,
)
from sfc_verify.scenario.load import load_scenario

HELP = "write the gain-condition report (Markdown, LaTeX, JSON, figures) for a scenario"
DESCRIPTION = """Run the whole analysis on a scenario (default: the paper's experiment on the CICESE
arm) and write into --out (default: ./reports):
  sfc-verify-report.md / .tex / .json   one record rendered three ways (JSON schema
                                         sfc-verify/report/1)
  figures/*.png                          lambda(M(q)) with certified bounds, SFC surfaces,
                                         simulation
The section "What can be proven instead" runs `sfc-verify certify` (SFC+FF on the loop with
saturation and Coulomb friction) with a bounded interval-proof budget, on arms of up to 2 joints
(larger arms: the section says how to run it apart); --no-certify skips it.
With --pdf the LaTeX is compiled with pdflatex (which must be installed). Exit codes: 0 report
written (whatever the verdict: `sfc-verify check` exits with the verdict), 2 bad input, 3 the PDF
could not be made (pdflatex missing or failing); after 2 or 3 nothing is written."""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "report",
        help=HELP,
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_scenario(p)
    add_arm_selection(p)
    p.add_argument(
        "--out",
        default="reports",
        help="output folder, created if needed; a previous report there is replaced as a whole and "
        "atomically (a folder holding anything else is refused) (default: %(default)s)",
    )
    p.add_argument("--pdf", action="store_true", help="also compile the LaTeX to PDF with pdflatex")
    p.add_argument(
        "--no-simulate",
        action="store_true",
        help="skip the closed-loop simulation (default: simulate when the scenario's "
        "[analysis].simulate "
        "is true, as in the bundled scenario)",
    )
    p.add_argument(
        "--no-certify",
        action="store_true",
        help="skip the search of the section 'What can be proven instead' (sfc-verify certify of "
        "SFC+FF on the real loop; run by default on arms of up to 2 joints, with a bounded proof "
        "budget)",
    )
    p.add_argument(
        "--allow-non-sectorial",
        action="store_true",
        help="analyse a fuzzy controller that breaks a design guideline (marked as not sectorial)",
    )
    add_work_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from sfc_verify.pipeline import verify
    from sfc_verify.report.render import check_report_dir, write_report

    check_report_dir(args.out, "--out")
    check_work_options(args)
    lock, tip = arm_selection(args)
    sc = load_scenario(args.scenario, lock, tip)
    warn.emit(sc.warnings)
    v = verify(
        sc,
        allow_non_sectorial=args.allow_non_sectorial,
        simulate=False if args.no_simulate else None,
        progress=progress_printer(suffix=" ..."),
        workers=args.workers,
        scheduler=args.scheduler,
        max_boxes=args.max_boxes,
        certify=not args.no_certify,
    )
    try:
        written = write_report(v, args.out, pdf=args.pdf)
    except RuntimeError as exc:  # pdflatex missing or failing: nothing was written
        print(f"sfc-verify: error: {exc}", file=sys.stderr)
        return 3
    emit_new(v.record.warnings, sc.warnings)
    out = Path(args.out)
    top = [str(p.relative_to(out)) for p in written if p.parent == out]
    deeper = [p for p in written if p.parent != out]
    folders = sorted({str(p.parent.relative_to(out)) for p in deeper})
    print(
        f"wrote {len(written)} files to {out}/: "
        + ", ".join(top)
        + (f", and {len(deeper)} in {', '.join(f + '/' for f in folders)}" if deeper else "")
    )
    vd = v.record.verdict
    print(f"verdict: {vd.status.upper()} — {vd.reason}")
    return 0
