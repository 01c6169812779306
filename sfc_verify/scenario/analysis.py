"""The scenario section ``[analysis]``: how hard ``check`` / ``report`` work on the constants, where
the work runs, and whether the report includes the closed-loop simulation."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from sfc_verify.errors import InputError
from sfc_verify.scenario.fields import check_keys, integer, number, text

#: Largest work budget accepted (boxes per branch-and-bound search).
MAX_BOXES_LIMIT = 100_000_000


@dataclass(frozen=True)
class AnalysisSpec:
    """The ``[analysis]`` section: how hard to work on the constants, and whether to simulate."""

    rel_tol: float = 1e-3  #: requested relative gap of each certified enclosure
    budget_s: float = 600.0  #: outer wall-clock stop per constant and method (s)
    max_boxes: int = 100_000  #: work budget: boxes per branch-and-bound search
    workers: int | None = None  #: local Dask worker processes (None: the machine's cores)
    scheduler: str | None = None  #: address of an existing Dask scheduler
    simulate: bool = True  #: run the closed-loop simulation for the report


def parse_analysis(table: dict, source: Path) -> AnalysisSpec:
    check_keys(
        table,
        {"rel_tol", "budget_s", "max_boxes", "workers", "scheduler", "simulate"},
        source,
        "analysis",
    )
    spec = AnalysisSpec()
    rel_tol = number(table.get("rel_tol", spec.rel_tol), source, "analysis.rel_tol", positive=True)
    if rel_tol >= 1:
        raise InputError(source, "analysis.rel_tol", f"must be < 1, got {rel_tol:g}")
    budget = number(
        table.get("budget_s", spec.budget_s), source, "analysis.budget_s", positive=True
    )
    boxes = integer(
        table.get("max_boxes", spec.max_boxes),
        source,
        "analysis.max_boxes",
        minimum=1,
        maximum=MAX_BOXES_LIMIT,
    )
    workers = table.get("workers")
    if workers is not None:
        workers = integer(workers, source, "analysis.workers", minimum=1, maximum=1024)
    scheduler = table.get("scheduler")
    if scheduler is not None:
        scheduler = text(scheduler, source, "analysis.scheduler", nonempty=True)
    sim = table.get("simulate", spec.simulate)
    if not isinstance(sim, bool):
        raise InputError(source, "analysis.simulate", f"expected true or false, got {sim!r}")
    return AnalysisSpec(
        rel_tol=rel_tol,
        budget_s=budget,
        max_boxes=boxes,
        workers=workers,
        scheduler=scheduler,
        simulate=sim,
    )
