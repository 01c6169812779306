"""Arguments shared by the sub-commands."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Iterable
from typing import Any

from sfc_verify import warn
from sfc_verify.errors import InputError
from sfc_verify.warn import InputWarning

SCENARIO_HELP = (
    "scenario TOML file or bundled name (default: the paper's experiment, sim/paper_cicese.toml)"
)


def add_scenario(p: argparse.ArgumentParser | argparse._MutuallyExclusiveGroup) -> None:
    """``--scenario FILE``: a path or the name of a bundled scenario; None means the bundled
    default."""
    p.add_argument("--scenario", default=None, help=SCENARIO_HELP)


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
    seen = [w.to_dict() for w in shown]
    for w in record_warnings:
        d = w.to_dict()
        if d not in seen:
            where = f"{d['source']}: {d['element']}: " if d["element"] else f"{d['source']}: "
            print(f"sfc-verify: warning: {where}{d['message']}", file=sys.stderr)
