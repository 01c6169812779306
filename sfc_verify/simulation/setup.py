"""Everything a simulation loads once per scenario: the arm's CasADi models (the controller's and
the plant's per-body parametric one), the fuzzy controller, the experiment and the pre-trained NN
weights."""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from sfc_verify.fuzzy.spec import SFCSpec
from sfc_verify.robot.casadi_dynamics import CasadiDynamics, build_casadi_dynamics
from sfc_verify.robot.model import RobotModel
from sfc_verify.scenario.load import LoadedScenario, load_scenario
from sfc_verify.simulation.pretrain import Pretrained, pretrain
from sfc_verify.simulation.spec import Experiment, PlantSpec


@dataclass(frozen=True)
class Setup:
    """A scenario loaded for simulation (robot, model Functions, SFC, experiment, pre-trained
    weights)."""

    scenario: LoadedScenario
    robot: RobotModel
    dyn: CasadiDynamics  #: the controller's model (URDF)
    #: one per body (the others massless): the plant's parametric model
    bodies: tuple[CasadiDynamics, ...]
    sfc: SFCSpec
    experiment: Experiment
    pretrained: Pretrained

    @property
    def n(self) -> int:
        return self.robot.n

    def plant_vector(self, plant: PlantSpec | None = None) -> np.ndarray:
        return (plant or self.experiment.plant).vector()


def load_setup(scenario: LoadedScenario | str | Path | None = None) -> Setup:
    """The simulation setup of a scenario (loaded, a path or bundled name; None = the paper's).

    The arm, the SFC and the experiment come from the loaded scenario (the URDF is not read again);
    only the CasADi models are built and the NN is pre-trained here."""
    sc = load_scenario(scenario)
    robot = sc.robot
    exp = sc.experiment
    sfc = sc.sfc
    tree = robot.tree
    dyn = build_casadi_dynamics(tree)
    bodies = []
    for b in range(tree.n):
        keep = [i == b for i in range(tree.n)]
        t_b = replace(
            tree,
            mass=tuple(m if k else 0.0 for m, k in zip(tree.mass, keep, strict=True)),
            inertia=tuple(
                I if k else np.zeros((3, 3)) for I, k in zip(tree.inertia, keep, strict=True)
            ),
        )
        bodies.append(build_casadi_dynamics(t_b))
    nn = exp.controllers.sfc_nn
    pre = pretrain(nn.pretrain, nn.hidden, sc.trajectory, dyn, robot.viscous)
    return Setup(sc, robot, dyn, tuple(bodies), sfc, exp, pre)
