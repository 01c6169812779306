"""Arguments shared by the sub-commands."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Iterable
from typing import Any

from sfc_verify import warn
from sfc_verify.errors import InputError
from sfc_verify.resources import displayed_source
from sfc_verify.warn import InputWarning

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


def progress_printer(prefix: str = "sfc-verify: ", suffix: str = ""):
    """A progress callback printing one line ``PREFIX MESSAGE SUFFIX`` to stderr."""
    import sys

    def say(msg: str) -> None:
        # one write of the whole line: a Ctrl-C between the text and its newline (two writes with
        # print) would glue "sfc-verify: interrupted" to the end of the progress line
        sys.stderr.write(f"{prefix}{msg}{suffix}\n")
        sys.stderr.flush()

    return say


LOCK_HELP = (
    "hold joint NAME at VALUE (rad, or m for a prismatic joint) and remove it from q; "
    "repeatable; over a scenario's [robot] lock"
)
TIP_HELP = (
    "the arm is the chain from the root link to LINK: every other joint is held (at 0 unless "
    "--lock gives its value); over a scenario's [robot] tip"
)


def _lock_entry(text: str) -> tuple[str, float]:
    name, sep, value = text.rpartition("=")
    if not sep or not name.strip():
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    try:
        x = float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{value!r} is not a number (rad or m)") from None
    if not math.isfinite(x):
        raise argparse.ArgumentTypeError(f"{value!r} is not a finite number")
    return name.strip(), x


def add_arm_selection(p: argparse.ArgumentParser) -> None:
    """``--lock NAME=VALUE`` (repeatable) and ``--tip LINK``."""
    p.add_argument(
        "--lock",
        action="append",
        type=_lock_entry,
        default=None,
        metavar="NAME=VALUE",
        help=LOCK_HELP,
    )
    p.add_argument("--tip", default=None, metavar="LINK", help=TIP_HELP)


def arm_selection(args: argparse.Namespace) -> tuple[dict[str, float], str | None]:
    """(lock, tip) from ``--lock`` / ``--tip``; a joint locked twice is an error."""
    lock: dict[str, float] = {}
    for name, value in getattr(args, "lock", None) or []:
        if name in lock:
            raise InputError("--lock", name, "given twice")
        lock[name] = value
    return lock, getattr(args, "tip", None)


def report_warnings(warnings: Iterable[InputWarning]) -> list[dict[str, Any]]:
    """Print the warnings on stderr; their ``--json`` list."""
    warn.emit(warnings)
    return warn.to_json(warnings)


def emit_new(record_warnings: Iterable[Any], shown: Iterable[InputWarning]) -> None:
    """Print the warnings of a record (``.to_dict()`` items) not among those ``shown`` already."""
    seen = [dict(w.to_dict(), source=displayed_source(w.source)) for w in shown]
    for w in record_warnings:
        d = w.to_dict()
        if dict(d, source=displayed_source(d["source"])) not in seen:
            text = str(InputWarning(d["source"], d["element"], d["message"], d["code"]))
            sys.stderr.write(f"sfc-verify: warning: {text}\n")  # one line, one write
