"""Arguments shared by the sub-commands."""

from __future__ import annotations

import argparse

SCENARIO_HELP = (
    "scenario TOML file or bundled name (default: the paper's experiment, sim/paper_cicese.toml)"
)


def add_scenario(p: argparse.ArgumentParser | argparse._MutuallyExclusiveGroup) -> None:
    """``--scenario FILE``: a path or the name of a bundled scenario; None means the bundled
    default."""
    p.add_argument("--scenario", default=None, help=SCENARIO_HELP)


def add_work_options(p: argparse.ArgumentParser) -> None:
    """``--workers``, ``--scheduler``, ``--max-boxes``: where and how much the certified bounds of
    an arm with three or more joints work (the results do not depend on where they run)."""
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="local Dask worker processes for the bounds of arms with 3 or more joints (default: "
        "the scenario's [analysis].workers, else the machine's cores; 1 = serial, in-process)",
    )
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="address of an existing Dask scheduler (tcp://host:8786) to run the bounds on instead "
        "of local workers (default: the scenario's [analysis].scheduler)",
    )
    p.add_argument(
        "--max-boxes",
        type=int,
        default=None,
        metavar="N",
        help="work budget: boxes per branch-and-bound search (default: the scenario's "
        "[analysis].max_boxes, else 100000); the enclosures depend on it, not on the clock",
    )


def check_work_options(args: argparse.Namespace) -> None:
    """InputError for a bad --workers / --max-boxes (before any work)."""
    from sfc_verify.errors import InputError
    from sfc_verify.scenario.analysis import MAX_BOXES_LIMIT

    if args.workers is not None and args.workers < 1:
        raise InputError("--workers", "", f"must be >= 1, got {args.workers}")
    if args.max_boxes is not None and not (1 <= args.max_boxes <= MAX_BOXES_LIMIT):
        raise InputError(
            "--max-boxes", "", f"must be in [1, {MAX_BOXES_LIMIT}], got {args.max_boxes}"
        )
    if args.scheduler is not None and not args.scheduler.strip():
        raise InputError("--scheduler", "", "expected the address of a Dask scheduler")


def progress_printer(prefix: str = "sfc-verify: "):
    """A progress callback printing one line to stderr."""
    import sys

    def say(msg: str) -> None:
        print(f"{prefix}{msg}", file=sys.stderr, flush=True)

    return say
