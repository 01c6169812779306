"""Running a study: the distinct runs of every sample, in this process or on a dask cluster.

Each distinct :class:`~sfc_verify.studies.runs.RunTask` is one dask task (key = the task's hash), so
runs shared by several samples are computed once. The evaluator is scattered to the workers once.
Results are collected as they finish (the progress bar advances) and returned by task key, so their
order never depends on the workers. An exception in a run cancels the remaining runs and is raised
in the driver; so is Ctrl-C.
"""

from __future__ import annotations

import time
import uuid
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from sfc_verify.studies.progress import Progress
from sfc_verify.studies.runs import Evaluator, RunOutcome, RunTask, task_for
from sfc_verify.studies.sampling import Sample
from sfc_verify.studies.spec import StudySpec


@dataclass
class StudyRuns:
    """The outcome of every (sample, replicate, controller) of a study."""

    spec: StudySpec
    samples: list[Sample]
    #: outcomes[controller][sample index][replicate]
    outcomes: dict[str, list[list[RunOutcome]]]
    distinct_runs: dict[str, int]
    wall_time_s: float
    workers: int | None  #: None: in this process
    cluster: str  #: "in-process", "local cluster (N workers)" or the scheduler address
    annotations: dict[int, dict[str, Any]] = field(default_factory=dict)

    @property
    def runs(self) -> int:
        """Runs per controller: samples x replicates (shared runs counted once per sample)."""
        return len(self.samples) * self.spec.replicates

    @property
    def total_distinct(self) -> int:
        return sum(self.distinct_runs.values())


def _evaluate(evaluator: Evaluator, task: RunTask) -> RunOutcome:
    return evaluator(task)


def plan(
    spec: StudySpec, samples: Sequence[Sample], evaluator: Evaluator
) -> tuple[dict[str, RunTask], dict[tuple[str, int, int], str]]:
    """(distinct tasks by key, (controller, sample, replicate) -> task key)."""
    tasks: dict[str, RunTask] = {}
    where: dict[tuple[str, int, int], str] = {}
    for s in samples:
        for c in spec.controllers:
            for r in range(spec.replicates):
                t = task_for(c, s.values, r, evaluator)
                tasks.setdefault(t.key, t)
                where[(c, s.index, r)] = t.key
    return tasks, where


def run_study(
    spec: StudySpec,
    samples: Sequence[Sample],
    evaluator: Evaluator,
    client: Any = None,
    progress: bool = True,
    cluster: str | None = None,
) -> StudyRuns:
    """Run every sample of ``spec`` with ``evaluator``, on ``client`` (a ``distributed.Client``) or
    in this process when it is None."""
    t0 = time.perf_counter()
    tasks, where = plan(spec, samples, evaluator)
    bar = Progress(len(tasks), f"sweep {spec.name}", enabled=progress)
    results: dict[str, RunOutcome] = {}
    if client is None:
        for key, task in tasks.items():
            results[key] = evaluator(task)
            bar.advance()
        workers = None
        where_run = "in-process"
    else:
        results = _run_on_cluster(client, evaluator, tasks, bar)
        workers = len(client.scheduler_info().get("workers", {}))
        where_run = cluster or f"dask cluster ({workers} workers)"
    bar.close()
    outcomes: dict[str, list[list[RunOutcome]]] = {
        c: [[results[where[(c, s.index, r)]] for r in range(spec.replicates)] for s in samples]
        for c in spec.controllers
    }
    distinct = {c: len({k for (cc, _, _), k in where.items() if cc == c}) for c in spec.controllers}
    return StudyRuns(
        spec,
        list(samples),
        outcomes,
        distinct,
        time.perf_counter() - t0,
        workers,
        where_run,
    )


def _run_on_cluster(
    client: Any, evaluator: Evaluator, tasks: dict[str, RunTask], bar: Progress
) -> dict[str, RunOutcome]:
    from distributed import as_completed

    run_id = uuid.uuid4().hex[:12]  # keys unique to this study run on a shared scheduler
    ev = client.scatter(evaluator, broadcast=True, hash=False)
    futures = {
        client.submit(_evaluate, ev, task, key=f"{key}-{run_id}", pure=False, retries=0): key
        for key, task in tasks.items()
    }
    results: dict[str, RunOutcome] = {}
    try:
        for fut in as_completed(list(futures), loop=client.loop):
            results[futures[fut]] = fut.result()
            bar.advance()
    except BaseException:
        client.cancel(list(futures), force=True)
        raise
    finally:
        for fut in futures:
            fut.release()
    return results
