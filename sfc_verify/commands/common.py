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
