"""The closed-loop simulation as a study evaluator: one run per (controller, sample, replicate).

A :class:`SimulationEvaluator` is sent to every worker with the scenario as *read* (its TOML table
and its path; a worker parses it again, so its URDF must exist at the same path on that machine).
On a worker, everything built for a structure (kernels, the CasADi models, the pre-trained weights)
is kept for the life of the process and found in the on-disk cache by the next one: a kernel is
built once per arm, controller structure, integrator and step, and every sample's gains, plant and
initial state are inputs of that one kernel.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sfc_verify.scenario.load import LoadedScenario, scenario_from_table
from sfc_verify.scenario.overrides import nominal, with_values
from sfc_verify.simulation.cache import Cache
from sfc_verify.simulation.compile import Compiled, compile_simulation, kernel_build_key
from sfc_verify.simulation.metrics import metrics
from sfc_verify.simulation.pretrain import Pretrained
from sfc_verify.simulation.run import simulate_many
from sfc_verify.simulation.setup import Setup, pretrain_key
from sfc_verify.studies.runs import RunOutcome, RunTask
from sfc_verify.studies.spec import REPLICATE_SHIFT_RAD, StudySpec

#: key prefix -> controllers whose run it changes (any other key changes every controller)
ONLY = {
    "controllers.pd_ff.": ("pd-ff",),
    "controllers.sfc_nn.": ("sfc-nn",),
    "controllers.sfc_output_scale": ("sfc-ff", "sfc-nn"),
}

#: per worker process: evaluator token -> its state (scenario, setups, kernels, weights)
_STATE: dict[str, _WorkerState] = {}


@dataclass
class _WorkerState:
    scenario: LoadedScenario
    base: Setup
    kernels: dict[tuple[str, str], Compiled]
    weights: dict[str, Pretrained]


@dataclass(frozen=True)
class SimulationEvaluator:
    """Runs study tasks on a scenario (see the module docstring)."""

    scenario_path: str
    raw: dict[str, Any]
    study_source: str
    use_cache: bool = True

    @property
    def token(self) -> str:
        text = json.dumps(
            [self.scenario_path, self.raw, self.use_cache], sort_keys=True, default=str
        )
        return hashlib.sha256(text.encode()).hexdigest()

    def relevant(self, controller: str, key: str) -> bool:
        for prefix, ctrls in ONLY.items():
            if key.startswith(prefix):
                return controller in ctrls
        return True

    def _state(self) -> _WorkerState:
        st = _STATE.get(self.token)
        if st is None:
            sc = scenario_from_table(self.raw, Path(self.scenario_path))
            base = Setup(sc, sc.robot, sc.sfc, sc.experiment, Cache(enabled=self.use_cache))
            st = _WorkerState(sc, base, {}, {})
            _STATE[self.token] = st
        return st

    def setup_for(self, values: dict[str, Any]) -> tuple[Setup, LoadedScenario]:
        """The setup of the scenario with ``values``; models and weights shared where they can
        be."""
        st = self._state()
        sc = with_values(st.scenario, values, self.study_source)
        setup = Setup(sc, sc.robot, sc.sfc, sc.experiment, st.base.cache)
        # the CasADi models depend on the arm only (never varied): share them
        for name in ("dyn", "bodies"):
            if name in st.base.__dict__:
                setup.__dict__[name] = st.base.__dict__[name]
        key = pretrain_key(setup)
        if key is not None and key in st.weights:
            setup.__dict__["pretrained"] = st.weights[key]
        elif key is not None:
            st.weights[key] = setup.pretrained
        return setup, sc

    def kernel(self, setup: Setup, controller: str) -> Compiled:
        st = self._state()
        sim = setup.experiment.simulation
        key = kernel_build_key(setup, controller, sim) or f"unkeyed-{id(setup)}"
        comp = st.kernels.get((controller, key))
        if comp is None:
            comp = compile_simulation(setup, controller, sim)
            st.kernels[(controller, key)] = comp
            if "dyn" in setup.__dict__ and "dyn" not in st.base.__dict__:
                st.base.__dict__["dyn"] = setup.__dict__["dyn"]
            if "bodies" in setup.__dict__ and "bodies" not in st.base.__dict__:
                st.base.__dict__["bodies"] = setup.__dict__["bodies"]
        return comp

    def __call__(self, task: RunTask) -> RunOutcome:
        values = dict(task.values)
        setup, sc = self.setup_for(values)
        comp = self.kernel(setup, task.controller)
        (run,) = simulate_many(comp, setup, [task.replicate * REPLICATE_SHIFT_RAD])
        m = metrics(run, setup, sc.simulation)
        div = m.divergence
        return RunOutcome(
            controller=task.controller,
            status=m.status,
            rms_total_deg=tuple(m.rms_deg.total),
            rms_steady_deg=tuple(m.rms_deg.steady),
            converged=tuple(j.converged for j in m.convergence.joints),
            final_error_deg=tuple(m.final_error_deg),
            max_abs_tau_N_m=tuple(m.max_abs_tau_N_m),
            diverged_at_s=None if div is None else div.at_s,
            reason="" if div is None else div.reason,
            wall_time_s=run.wall_time_s,
        )


def nominal_values(sc: LoadedScenario, spec: StudySpec) -> dict[str, Any]:
    """The scenario's value of every key the study varies (file units)."""
    return {k: nominal(sc, k, spec.source) for k in spec.keys}


GAMMA_KEY = "controllers.sfc_nn.gamma_per_s"
SCALE_KEY = "controllers.sfc_output_scale"


def condition_63_annotations(
    sc: LoadedScenario, samples: list, lambda_min_M: float, lambda_max_M: float, alpha_beta: list
) -> dict[int, dict[str, Any]]:
    """Condition (63), gamma < sqrt(lambda_min{M} lambda_min{AB}) / lambda_max{M}, at every
    sample: gamma and the SFC output scale of the sample (alpha_i scales with the outputs, beta_i
    does not), lambda{M} from the certified bounds of the arm (the URDF's, not a perturbed
    plant)."""
    out = {}
    ab = np.asarray(alpha_beta, dtype=float)
    for s in samples:
        g = float(s.values.get(GAMMA_KEY, sc.controllers.sfc_nn.gamma))
        scale = np.asarray(s.values.get(SCALE_KEY, sc.controllers.sfc_output_scale), dtype=float)
        lab = float(np.min(np.broadcast_to(scale, ab.shape) * ab))
        bound = math.sqrt(lambda_min_M * lab) / lambda_max_M
        out[s.index] = {
            "condition_63": {"gamma": g, "bound": bound, "holds": g < bound, "margin": bound - g}
        }
    return out
