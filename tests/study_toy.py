"""A cheap, deterministic stand-in for the simulation, for the study engine's tests.

"RMS" figures are closed-form functions of the varied keys; a run "diverges" when
``controllers.sfc_nn.gamma_per_s`` exceeds ``diverge_above`` (SFC+ANN only) and raises when
``plant.mass_scale`` exceeds ``raise_above`` (to test error propagation).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sfc_verify.studies.runs import RunOutcome, RunTask

NOMINAL = {
    "plant.mass_scale": (1.0, 1.0),
    "plant.coulomb_positive_N_m": (7.17, 1.734),
    "controllers.sfc_nn.gamma_per_s": 0.4,
    "controllers.sfc_nn.r_gain": 2.6,
    "controllers.sfc_nn.f_gain": 2.2,
    "controllers.pd_ff.kp_N_m_per_rad": (225.0, 10.0),
    "simulation.q0": (0.0, 0.0),
}

BASE = {"pd-ff": 1.0, "sfc-ff": 2.0, "sfc-nn": 3.0}


@dataclass(frozen=True)
class ToyEvaluator:
    diverge_above: float = 10.0
    raise_above: float = 1e9

    def relevant(self, controller: str, key: str) -> bool:
        if key.startswith("controllers.sfc_nn."):
            return controller == "sfc-nn"
        if key.startswith("controllers.pd_ff."):
            return controller == "pd-ff"
        return True

    def __call__(self, task: RunTask) -> RunOutcome:
        v = dict(task.values)
        m = np.asarray(v.get("plant.mass_scale", (1.0, 1.0)), dtype=float)
        if m.max() > self.raise_above:
            raise RuntimeError("toy failure")
        g = float(v.get("controllers.sfc_nn.gamma_per_s", 0.4))
        r = float(v.get("controllers.sfc_nn.r_gain", 2.6))
        base = BASE[task.controller]
        tot = tuple(float(base * m[j] + 0.001 * task.replicate) for j in range(2))
        if task.controller == "sfc-nn":
            ss = tuple(float(abs(g - 1.0) * r + 0.1 * j + 1e-3 * task.replicate) for j in range(2))
        else:
            ss = tuple(float(0.5 * base + 0.1 * j) for j in range(2))
        if task.controller == "sfc-nn" and g > self.diverge_above:
            return RunOutcome(
                task.controller,
                "diverged",
                (float("nan"),) * 2,
                (float("nan"),) * 2,
                (False, False),
                (float("nan"),) * 2,
                diverged_at_s=0.5,
                reason="toy blow-up",
            )
        conv = tuple(x < 1.0 for x in ss)
        status = "converged" if all(conv) else "not converged"
        return RunOutcome(task.controller, status, tot, ss, conv, ss, max_abs_tau_N_m=(1.0, 2.0))
