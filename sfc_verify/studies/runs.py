"""The vocabulary between a study and whatever runs it: a run task and its outcome.

The study engine knows nothing about simulation. An :class:`Evaluator` (a picklable object, shipped
to every worker) says which keys matter to which controller and turns a :class:`RunTask` into a
:class:`RunOutcome`. Runs that do not depend on a varied key are shared: a grid over the SFC+ANN
learning rates runs SFC+FF once per replicate, not once per grid point.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from typing import Protocol

from sfc_verify.studies.sampling import Value

#: Run statuses, from the finite-horizon convergence check (empirical).
STATUSES = ("converged", "not converged", "diverged")


@dataclass(frozen=True)
class RunTask:
    """One run: a controller, the values of the varied keys that matter to it, a replicate."""

    controller: str
    values: tuple[tuple[str, Value], ...]  #: (key, value) pairs, study order
    replicate: int = 0  #: q_1(0) shifted by replicate * REPLICATE_SHIFT_RAD

    @property
    def key(self) -> str:
        """A stable identifier (dask task key; equal tasks share one run)."""
        text = json.dumps([self.controller, self.values, self.replicate], sort_keys=False)
        return "sfc-run-" + hashlib.sha256(text.encode()).hexdigest()[:32]


@dataclass(frozen=True)
class RunOutcome:
    """What a study records of one run (degrees for errors, N m for torques, s for times)."""

    controller: str
    #: "converged" (every joint in its band from the steady window on), "not converged" (bounded,
    #: not in band) or "diverged" (non-finite state or a stated bound left; see ``diverged_at_s``)
    status: str
    rms_total_deg: tuple[float, ...]
    rms_steady_deg: tuple[float, ...]
    converged: tuple[bool, ...]  #: per joint; always False for a diverged run
    final_error_deg: tuple[float, ...]  #: |q~_i| at the end of the run (diverged: last finite)
    max_abs_tau_N_m: tuple[float, ...] = ()
    diverged_at_s: float | None = None
    reason: str = ""  #: for a diverged run: what happened, in words
    wall_time_s: float = 0.0
    extra: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"status {self.status!r} is not one of {STATUSES}")
        if self.status == "diverged" and any(self.converged):
            raise ValueError("a diverged run cannot have a converged joint")

    @property
    def diverged(self) -> bool:
        return self.status == "diverged"

    def to_dict(self) -> dict:
        return asdict(self)


class Evaluator(Protocol):
    """Runs one task; must be picklable (it is sent to the workers) and deterministic."""

    def relevant(self, controller: str, key: str) -> bool:
        """Whether the scenario key ``key`` changes the run of ``controller``."""
        ...

    def __call__(self, task: RunTask) -> RunOutcome: ...


def task_for(
    controller: str,
    values: Mapping[str, Value],
    replicate: int,
    evaluator: Evaluator,
) -> RunTask:
    """The task of ``controller`` on a sample, keeping only the keys that matter to it."""
    kept = tuple((k, v) for k, v in values.items() if evaluator.relevant(controller, k))
    return RunTask(controller, kept, replicate)
