"""Parsing of [controllers], [plant], [simulation] (sfc_verify/scenario/experiment.py)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from sfc_verify.errors import InputError
from sfc_verify.scenario import load_scenario
from sfc_verify.scenario.experiment import parse_controllers, parse_plant, parse_simulation

SRC = Path("test.toml")


@pytest.fixture(scope="module")
def paper():
    sc = load_scenario(None)
    return sc, sc.robot


def test_paper_values_and_units(paper):
    sc, robot = paper
    ex = sc.experiment
    assert ex.controllers.pd_ff.kp.tolist() == [225.0, 10.0]
    assert ex.controllers.pd_ff.kv.tolist() == [70.0, 4.0]
    nn = ex.controllers.sfc_nn
    assert (nn.hidden, nn.gamma, nn.r_gain, nn.f_gain) == (20, 0.4, 2.6, 2.2)
    assert nn.delta.tolist() == [0.69, 0.69]
    assert ex.plant.coulomb_positive.tolist() == [7.17, 1.734]
    assert ex.plant.coulomb_negative.tolist() == [8.049, 1.734]
    assert ex.plant.effort_limit.tolist() == [150.0, 15.0]
    sim = ex.simulation
    assert sim.steps == 40000 and sim.substeps == 1 and sim.integrator == "dopri5"
    assert sim.convergence_band == pytest.approx(np.radians([1.0, 1.0]))


def test_realtime_scenario_substeps(paper):
    sc = load_scenario("paper_cicese_realtime_f32")
    sim = sc.simulation
    assert sim.controller_rate_hz == 400.0 and sim.substeps == 10 and sim.controller_float32


def _sim(**kw):
    base = {"horizon_s": 10.0, "step_s": 0.00025}
    base.update(kw)
    return parse_simulation(base, 2, SRC)


@pytest.mark.parametrize(
    "bad, key",
    [
        ({"step_s": -0.001}, "simulation.step_s"),
        ({"step_s": math.nan}, "simulation.step_s"),
        ({"horizon_s": 0.0}, "simulation.horizon_s"),
        ({"step_s": 0.0003}, "simulation.step_s"),  # 10 s is not a whole number of 0.3 ms steps
        ({"integrator": "euler"}, "simulation.integrator"),
        ({"steady_from_s": 10.0}, "simulation.steady_from_s"),
        ({"controller_rate_hz": 300.0}, "simulation.controller_rate_hz"),
        ({"controller_float32": True}, "simulation.controller_float32"),
        ({"q0": [0.0]}, "simulation.q0"),
        ({"jit": "yes"}, "simulation.jit"),
        ({"angle_unit": "grad"}, "simulation.angle_unit"),
        ({"horizon": 10.0}, "simulation.horizon"),
        # QA regressions: no TypeError for non-string choices, no run that cannot fit in memory
        ({"angle_unit": ["deg"]}, "simulation.angle_unit"),
        ({"integrator": ["rk4"]}, "simulation.integrator"),
        ({"controller_rate_hz": "NONE"}, "simulation.controller_rate_hz"),
        ({"horizon_s": 1e9}, "simulation.step_s"),
        ({"step_s": 1e-12, "horizon_s": 10.0}, "simulation.step_s"),
    ],
)
def test_bad_simulation(bad, key):
    with pytest.raises(InputError) as exc:
        _sim(**bad)
    assert exc.value.element == key


def test_q0_degrees():
    assert _sim(q0=[90.0, -45.0]).q0 == pytest.approx([math.pi / 2, -math.pi / 4])
    assert _sim(q0=[1.0, 2.0], angle_unit="rad").q0.tolist() == [1.0, 2.0]


def test_missing_required():
    with pytest.raises(InputError) as exc:
        parse_simulation({"horizon_s": 1.0}, 2, SRC)
    assert exc.value.element == "simulation.step_s"
    with pytest.raises(InputError) as exc:
        parse_controllers({"pd_ff": {"kp_N_m_per_rad": [1.0, 1.0]}}, 2, SRC)
    assert exc.value.element == "controllers.pd_ff.kv_N_m_s_per_rad"


def _ctrl(**nn):
    base = {
        "hidden_neurons": 20,
        "gamma_per_s": 0.4,
        "delta_N_m": 0.69,
        "r_gain": 2.6,
        "f_gain": 2.2,
    }
    base.update(nn)
    return parse_controllers(
        {
            "pd_ff": {"kp_N_m_per_rad": [225.0, 10.0], "kv_N_m_s_per_rad": [70.0, 4.0]},
            "sfc_nn": base,
        },
        2,
        SRC,
    )


@pytest.mark.parametrize(
    "bad, key",
    [
        ({"hidden_neurons": 0}, "controllers.sfc_nn.hidden_neurons"),
        ({"hidden_neurons": 2.5}, "controllers.sfc_nn.hidden_neurons"),
        ({"gamma_per_s": -0.4}, "controllers.sfc_nn.gamma_per_s"),
        ({"delta_N_m": [0.69]}, "controllers.sfc_nn.delta_N_m"),
        ({"activation": "relu"}, "controllers.sfc_nn.activation"),
        ({"alpha": 7.7}, "controllers.sfc_nn.alpha"),
        ({"pretrain": {"method": "magic"}}, "controllers.sfc_nn.pretrain.method"),
        ({"pretrain": {"seed": -1}}, "controllers.sfc_nn.pretrain.seed"),
        ({"hidden_neurons": 10**9}, "controllers.sfc_nn.hidden_neurons"),
        ({"activation": ["tanh"]}, "controllers.sfc_nn.activation"),
        ({"pretrain": {"seed": 2**70}}, "controllers.sfc_nn.pretrain.seed"),
        ({"pretrain": {"samples": 10**12}}, "controllers.sfc_nn.pretrain.samples"),
    ],
)
def test_bad_controllers(bad, key):
    with pytest.raises(InputError) as exc:
        _ctrl(**bad)
    assert exc.value.element == key


def test_scalar_delta_broadcasts():
    assert _ctrl().sfc_nn.delta.tolist() == [0.69, 0.69]


@pytest.mark.parametrize(
    "bad, key",
    [
        ({"coulomb_negative_N_m": [-8.049, 1.734]}, "plant.coulomb_negative_N_m[0]"),
        ({"mass_scale": [1.0, 0.0]}, "plant.mass_scale[1]"),
        ({"saturation": "yes"}, "plant.saturation"),
        ({"friction": 1.0}, "plant.friction"),
        ({"viscous_N_m_s_per_rad": [math.inf, 0.1]}, "plant.viscous_N_m_s_per_rad[0]"),
    ],
)
def test_bad_plant(bad, key):
    with pytest.raises(InputError) as exc:
        parse_plant(bad, 2, np.ones(2), np.ones(2), np.array([150.0, 15.0]), SRC)
    assert exc.value.element == key


def test_plant_defaults_from_urdf():
    p = parse_plant({}, 2, np.array([2.0, 0.5]), np.array([3.0, 1.0]), np.array([150.0, 15.0]), SRC)
    assert p.viscous.tolist() == [2.0, 0.5] and p.coulomb_negative.tolist() == [3.0, 1.0]
    assert p.mass_scale.tolist() == [1.0, 1.0] and p.saturation
    with pytest.raises(InputError):
        parse_plant({}, 2, np.ones(2), np.ones(2), np.array([150.0, np.inf]), SRC)


def test_sfc_ff_takes_no_keys():
    with pytest.raises(InputError, match=r"\[controllers.sfc_ff\] takes no keys") as exc:
        parse_controllers(
            {"pd_ff": {"kp_N_m_per_rad": 1.0, "kv_N_m_s_per_rad": 1.0}, "sfc_ff": {"x": 1}}, 2, SRC
        )
    assert exc.value.element == "controllers.sfc_ff.x"
