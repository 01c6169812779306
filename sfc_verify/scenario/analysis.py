"""The scenario section ``[analysis]``: how hard ``check`` / ``report`` work on the constants, and
whether the report includes the closed-loop simulation."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from sfc_verify.errors import InputError
from sfc_verify.scenario.fields import check_keys, number


@dataclass(frozen=True)
class AnalysisSpec:
    """The ``[analysis]`` section: how hard to work on the constants, and whether to simulate."""

    rel_tol: float = 1e-3  #: requested relative gap of each certified enclosure
    budget_s: float = 10.0  #: time budget per constant and method (s)
    simulate: bool = True  #: run the closed-loop simulation for the report


def parse_analysis(table: dict, source: Path) -> AnalysisSpec:
    check_keys(table, {"rel_tol", "budget_s", "simulate"}, source, "analysis")
    spec = AnalysisSpec()
    rel_tol = number(table.get("rel_tol", spec.rel_tol), source, "analysis.rel_tol", positive=True)
    if rel_tol >= 1:
        raise InputError(source, "analysis.rel_tol", f"must be < 1, got {rel_tol:g}")
    budget = number(
        table.get("budget_s", spec.budget_s), source, "analysis.budget_s", positive=True
    )
    sim = table.get("simulate", spec.simulate)
    if not isinstance(sim, bool):
        raise InputError(source, "analysis.simulate", f"expected true or false, got {sim!r}")
    return AnalysisSpec(rel_tol=rel_tol, budget_s=budget, simulate=sim)
