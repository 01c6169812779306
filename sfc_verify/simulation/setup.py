"""Everything a simulation loads once per scenario: the arm's CasADi models (the controller's and
the plant's per-body parametric one), the fuzzy controller, the experiment and the pre-trained NN
weights.

The CasADi models and the weights are built when first used: a warm run whose kernels come from the
cache (:mod:`sfc_verify.simulation.cache`) needs neither, and the weights themselves are cached
(key: the pre-training settings and seed, the hidden layer, the controller's model, the trajectory,
the source of the pre-training code and the numpy/scipy versions).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from sfc_verify.fuzzy.spec import SFCSpec
from sfc_verify.robot.casadi_dynamics import CasadiDynamics, build_casadi_dynamics
from sfc_verify.robot.model import RobotModel
from sfc_verify.robot.scaled_dynamics import ScaledDynamics, build_scaled_dynamics
from sfc_verify.scenario.load import LoadedScenario, load_scenario
from sfc_verify.simulation.cache import Cache, digest, source_digest
from sfc_verify.simulation.pretrain import Pretrained, pretrain
from sfc_verify.simulation.spec import Experiment, PlantSpec


@dataclass(frozen=True)
class Setup:
    """A scenario loaded for simulation (robot, SFC, experiment; models and weights on demand)."""

    scenario: LoadedScenario
    robot: RobotModel
    sfc: SFCSpec
    experiment: Experiment
    cache: Cache = field(default_factory=Cache, compare=False)

    @property
    def n(self) -> int:
        return self.robot.n

    def plant_vector(self, plant: PlantSpec | None = None) -> np.ndarray:
        return (plant or self.experiment.plant).vector()

    @functools.cached_property
    def dyn(self) -> CasadiDynamics:
        """The controller's model (URDF)."""
        return build_casadi_dynamics(self.robot.tree)

    @functools.cached_property
    def scaled(self) -> ScaledDynamics:
        """The compact model with per-body scales (RNEA; the plant of the Rosenbrock path)."""
        return build_scaled_dynamics(self.robot.tree)

    @functools.cached_property
    def bodies(self) -> tuple[CasadiDynamics, ...]:
        """One model per body (the others massless): the plant's parametric model."""
        tree = self.robot.tree
        out = []
        for b in range(tree.n):
            keep = [i == b for i in range(tree.n)]
            t_b = replace(
                tree,
                mass=tuple(m if k else 0.0 for m, k in zip(tree.mass, keep, strict=True)),
                inertia=tuple(
                    I if k else np.zeros((3, 3)) for I, k in zip(tree.inertia, keep, strict=True)
                ),
            )
            out.append(build_casadi_dynamics(t_b))
        return tuple(out)

    @functools.cached_property
    def pretrained(self) -> Pretrained:
        """The initial and reference NN weights (cached on disk)."""
        nn = self.experiment.controllers.sfc_nn
        key = pretrain_key(self)

        def make() -> tuple[dict[str, np.ndarray], dict[str, Any]]:
            p = pretrain(
                nn.pretrain,
                nn.hidden,
                self.scenario.trajectory,
                self.dyn,
                self.robot.viscous,
                nn.activation,
                nn.input_layout,
            )
            return {"V0": p.V0, "W0": p.W0, "V_ref": p.V_ref, "W_ref": p.W_ref}, p.record

        if key is None:
            arrays, record = make()
        else:
            arrays, record, _ = self.cache.arrays(key, make)
        return Pretrained(arrays["V0"], arrays["W0"], arrays["V_ref"], arrays["W_ref"], record)


def pretrain_key(setup: Setup) -> str | None:
    """Cache key of the pre-trained weights (None when an input cannot be keyed)."""
    import scipy

    from sfc_verify.robot import casadi_dynamics
    from sfc_verify.simulation import control
    from sfc_verify.simulation import pretrain as pretrain_module

    nn = setup.experiment.controllers.sfc_nn
    try:
        return digest(
            "weights",
            nn.pretrain,
            nn.hidden,
            nn.activation,
            nn.input_layout,
            setup.robot.tree,
            np.asarray(setup.robot.viscous, dtype=float),
            setup.scenario.trajectory,
            source_digest(pretrain_module, control, casadi_dynamics),
            np.__version__,
            scipy.__version__,
        )
    except TypeError:
        return None


def load_setup(
    scenario: LoadedScenario | str | Path | None = None, cache: Cache | None = None
) -> Setup:
    """The simulation setup of a scenario (loaded, a path or bundled name; None = the paper's).

    The arm, the SFC and the experiment come from the loaded scenario (the URDF is not read
    again)."""
    sc = load_scenario(scenario)
    return Setup(sc, sc.robot, sc.sfc, sc.experiment, cache if cache is not None else Cache())
