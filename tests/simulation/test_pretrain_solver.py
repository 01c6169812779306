"""The normal-equations Levenberg-Marquardt of the pre-training (pretrain.lm_normal) against SciPy's
MINPACK on the paper's 2-DOF fit, and the scenario key that selects it."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from sfc_verify.simulation.pretrain import lm_normal, pretrain
from sfc_verify.simulation.setup import load_setup


@pytest.fixture(scope="module")
def fits():
    setup = load_setup(None)
    nn = setup.experiment.controllers.sfc_nn
    assert nn.pretrain.solver == "minpack"  # the paper's scenario keeps SciPy's MINPACK
    out = {}
    for solver in ("minpack", "normal-equations"):
        spec = replace(nn.pretrain, solver=solver)
        out[solver] = pretrain(
            spec,
            nn.hidden,
            setup.scenario.trajectory,
            setup.dyn,
            setup.robot.viscous,
            nn.activation,
            nn.input_layout,
        ).record
    return out


def test_normal_equations_fit_is_as_good_as_minpack(fits):
    """Same cost, same budget of 100 evaluations: the fit error is at most 1.2x MINPACK's on each
    joint (measured: 0.024 / 0.018 N m against 0.028 / 0.022) and 30x below the least-squares
    start (4.7 / 0.99 N m)."""
    mp, ne = fits["minpack"], fits["normal-equations"]
    assert ne["function_evaluations"] <= 100
    assert np.all(np.array(ne["fit_rms_error_N_m"]) <= 1.2 * np.array(mp["fit_rms_error_N_m"]))
    start = np.array(ne["fit_rms_error_least_squares_N_m"])
    assert np.all(np.array(ne["fit_rms_error_N_m"]) < start / 30)
    assert ne["solver"] == "normal-equations" and "solver" not in mp


def test_lm_normal_solves_a_nonlinear_least_squares_problem():
    """Rosenbrock's function as residuals r = (10 (x2 - x1^2), 1 - x1): minimum at (1, 1)."""

    def fj(x):
        r = np.array([10 * (x[1] - x[0] ** 2), 1 - x[0]])
        return r, np.array([[-20 * x[0], 10.0], [-1.0, 0.0]])

    x, nfev = lm_normal(fj, np.array([-1.2, 1.0]), 200)
    assert x == pytest.approx([1.0, 1.0], abs=1e-8)
    assert nfev <= 200
