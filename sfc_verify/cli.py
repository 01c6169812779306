"""sfc-verify: do the sufficient stability conditions of the sectorial-fuzzy + adaptive-NN tracking
controller (Pizarro-Lerma et al., Mathematics 2025, 13, 977) hold for my arm, gains and trajectory?

Main job:  sfc-verify --report   (the same as ``sfc-verify report``: the gain-condition report
           of the bundled default scenario, the paper's experiment, into ./reports)

Sub-commands (``sfc-verify COMMAND --help`` explains each):
  check      verdict on conditions (63), (78a), (78b), (80): margins, feasible gamma, what-if
  report     write the report (Markdown, LaTeX, JSON, figures) into --out (default ./reports)
  model      joints, masses, friction, limits and M(q), g(q) of a URDF arm
  sfc        the fuzzy controller's design-guideline checks and constants (rho, zeta, alpha, ...)
  bounds     the robot constants (lambda{M}, k_M, k_C1, k_C2, k_g, k_h1, k_h2, ...), certified
  simulate   closed-loop simulation of PD+FF, SFC+FF and SFC+ANN: RMS errors, torques, convergence
  init       a complete, commented starting scenario for a URDF arm (--lock, --tip, --trajectory)

Exit codes: 0 success (for ``check``: proven); 1 ``check``: the verdict is fails or unproven,
``sfc``: analysed with --allow-non-sectorial although a guideline fails; 2 bad input (named with its
file and key, nothing written); 3 ``report --pdf``: the PDF could not be made.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from sfc_verify import __version__
from sfc_verify.errors import InputError

#: One module per sub-command under ``sfc_verify.commands``, each with ``register(subparsers)``;
#: ``register`` sets ``func`` (args -> exit code) on its parser.
COMMANDS = ["check", "report", "model", "sfc", "bounds", "simulate", "init"]


class _Parser(argparse.ArgumentParser):
    """Argument errors exit with code 2 and the sub-command's usage (see :func:`parse_args`)."""


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="sfc-verify", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--version", action="version", version=f"sfc-verify {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"sfc_verify.commands.{name}").register(sub)
    parser.set_defaults(_subparsers=sub)
    return parser


def parse_args(parser: argparse.ArgumentParser, argv: list[str]) -> argparse.Namespace:
    """Parse ``argv``; an unknown option is reported with the usage of the sub-command it was given
    to (argparse alone reports it against the top-level usage, which does not list the command's
    options)."""
    args, extra = parser.parse_known_args(argv)
    if extra:
        sub = getattr(args, "_subparsers", None)
        target = (
            sub.choices.get(args.command, parser) if sub is not None and args.command else parser
        )
        target.error(f"unrecognized arguments: {' '.join(extra)}")
    return args


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code (tests call this directly)."""
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["--report"]:
        argv[0] = "report"
    args = parse_args(parser, argv)
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return 2
    try:
        return int(args.func(args))
    except InputError as exc:
        for error in getattr(exc, "errors", (exc,)):
            print(f"sfc-verify: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
