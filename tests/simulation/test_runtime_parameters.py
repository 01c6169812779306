"""Gains, plant parameters and initial state are inputs of the compiled kernel: one kernel serves
every value, checked against the independent NumPy integration; the Simulink variant's law
(Mexican hat, bias-first input, one rate per input) against a NumPy transcription of the .slx."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import reference_integrator as ref

from sfc_verify.scenario.load import load_scenario
from sfc_verify.simulation import control
from sfc_verify.simulation.cache import Cache
from sfc_verify.simulation.compile import compile_simulation
from sfc_verify.simulation.run import simulate_compiled
from sfc_verify.simulation.setup import Setup, load_setup


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    return load_setup(None, Cache(tmp_path_factory.mktemp("cache")))


def _gains(setup, kp, kv, gamma, delta, r, f):
    c = setup.experiment.controllers
    nn = c.sfc_nn
    return replace(
        c,
        pd_ff=replace(c.pd_ff, kp=np.asarray(kp, float), kv=np.asarray(kv, float)),
        sfc_nn=replace(
            nn,
            gamma=gamma,
            delta=np.asarray(delta, float),
            r_gain=np.full(7, r),
            f_gain=np.full(nn.hidden, f),
        ),
    )


class Changed(ref.Params):
    kp = np.array([300.0, 14.0])
    kv = np.array([50.0, 3.0])
    gamma = 1.3
    delta = np.array([0.2, 0.9])
    R = 0.05
    F = 0.7


def test_one_kernel_serves_other_gains_pd_ff(setup):
    sim = replace(setup.experiment.simulation, integrator="rk4", step_s=1e-3, horizon_s=3.0)
    comp = compile_simulation(setup, "pd-ff", sim)
    assert comp.cache is not None and comp.cache.status in ("built", "hit", "hit (code)")
    again = compile_simulation(setup, "pd-ff", sim)
    assert again.cache is not None and again.cache.status == "hit"  # gains are not in the key
    p = Changed
    g = _gains(setup, p.kp, p.kv, p.gamma, p.delta, p.R, p.F)
    run = simulate_compiled(again, setup, controllers=g)
    t, e, _ = ref.simulate("pd-ff", 3.0, 1e-3, p=p)
    assert np.max(np.abs(run.e - e)) < 1e-8
    nominal = simulate_compiled(comp, setup)
    assert np.max(np.abs(nominal.e - run.e)) > 1e-3  # the gains did change the run


def test_one_kernel_serves_other_gains_sfc_nn(setup):
    sim = replace(setup.experiment.simulation, integrator="rk4", horizon_s=0.3, steady_from_s=0.15)
    comp = compile_simulation(setup, "sfc-nn", sim)
    p = Changed
    g = _gains(setup, p.kp, p.kv, p.gamma, p.delta, p.R, p.F)
    run = simulate_compiled(comp, setup, controllers=g)
    pre = setup.pretrained
    t, e, tau = ref.simulate("sfc-nn", 0.3, sim.step_s, pre.V0, pre.W0, p=p)
    assert np.max(np.abs(run.tau_cmd - tau)) < 1e-6
    t, e0, tau0 = ref.simulate("sfc-nn", 0.3, sim.step_s, pre.V0, pre.W0)
    assert np.max(np.abs(tau0 - tau)) > 1e-2  # the changed gains matter on this window


def test_initial_state_and_plant_are_inputs(setup):
    sim = replace(setup.experiment.simulation, integrator="rk4", step_s=1e-3, horizon_s=1.0)
    comp = compile_simulation(setup, "sfc-ff", sim)
    x0 = np.array([0.3, -0.2, 0.1, 0.0])
    run = simulate_compiled(comp, setup, x0=x0)
    qd0 = np.array(setup.scenario.trajectory(np.array([0.0]))[0]).ravel()
    assert run.e[:, 0] == pytest.approx(qd0 - x0[:2], abs=1e-15)
    low = replace(setup.experiment.plant, effort_limit=np.array([20.0, 2.0]))
    clipped = simulate_compiled(comp, setup, plant=low)
    assert np.max(np.abs(clipped.tau), axis=1) == pytest.approx([20.0, 2.0])


def reference_simulink_control(kind, t, q, dq, V, W, p):
    """The .slx controller block, transcribed: x_d bias first, Mexican hat, R per input."""
    qd, dqd, ddqd = ref.desired(t)
    e, de = qd - q, dqd - dq
    phi = np.array([ref.sfc_phi(0, e[0], de[0]), ref.sfc_phi(1, e[1], de[1])])
    x = np.concatenate([[1.0], qd, dqd, ddqd])
    s = V.T @ x
    sig = (1 - s**2) * np.exp(-(s**2) / 2)
    dsig = -s * np.exp(-(s**2) / 2) * (3 - s**2)
    r = de + p.gamma * np.tanh(e)
    tau = W.T @ sig + phi + p.delta * np.sign(r)
    dV = np.diag(p.R) @ np.outer(x, r) @ W.T @ np.diag(dsig)  # R xd r^T W^T sigma'
    dW = p.F * np.outer(sig - dsig * s, r)
    return tau, dV, dW


def test_simulink_law_matches_the_slx_transcription(monkeypatch):
    sc = load_scenario("paper_cicese_simulink")
    setup = Setup(sc, sc.robot, sc.sfc, sc.experiment, Cache(enabled=False))
    nn = sc.controllers.sfc_nn
    assert (nn.activation, nn.input_layout, nn.gamma) == ("mexican_hat", "bias_first", 3.1)
    assert nn.r_gain.tolist() == [19.6851, 3.7174, 6.8267, 4.0824, 8.2604, 1.5684, 3.6767]
    # 0.1 s: round-off differences between two correct implementations grow ~1e8-fold in 0.2 s
    # with these rates (the loop is very sensitive), so only a short window is comparable
    sim = replace(sc.simulation, integrator="rk4", horizon_s=0.1, steady_from_s=0.05, jit="off")
    comp = compile_simulation(setup, "sfc-nn", sim)
    run = simulate_compiled(comp, setup)

    class P(ref.Params):
        gamma = 3.1
        delta = np.array([0.5, 0.5])
        R = nn.r_gain
        F = 2.2

    monkeypatch.setattr(ref, "control", reference_simulink_control)
    monkeypatch.setattr(ref, "LIMIT", np.array([np.inf, np.inf]))  # the .slx does not saturate
    pre = setup.pretrained
    t, e, tau = ref.simulate("sfc-nn", 0.1, sim.step_s, pre.V0, pre.W0, p=P)
    # the states agree to round-off; the torque is a very high-gain function of them (about
    # 6e6 N m/rad here), so its agreement is relative 1e-6
    assert np.max(np.abs(run.e - e)) < 1e-8
    assert np.max(np.abs(run.tau_cmd - tau)) < 1e-5 * np.max(np.abs(tau))
    assert np.max(np.abs(tau)) > 15.0  # beyond the joint-2 limit: really unsaturated


@pytest.mark.parametrize("name", ["tanh", "mexican_hat"])
def test_activation_derivative(name):
    s = np.linspace(-4, 4, 81)
    h = 1e-6
    sig, dsig = control.activation_numpy(name, s)
    fd = (control.activation_numpy(name, s + h)[0] - control.activation_numpy(name, s - h)[0]) / (
        2 * h
    )
    assert dsig == pytest.approx(fd, abs=1e-8)
    import casadi as ca

    x = ca.SX.sym("x")
    sx, dsx = control.activation(name, x)
    f = ca.Function("f", [x], [sx, dsx, ca.jacobian(sx, x)])
    for v in (-2.0, -0.3, 0.0, 0.7, 3.0):
        a, b, c = (float(o) for o in f(v))
        assert (a, b) == pytest.approx(tuple(control.activation_numpy(name, np.array(v))), 1e-14)
        assert b == pytest.approx(c, abs=1e-14)


def test_nn_input_layouts():
    import casadi as ca

    qd, dqd, ddqd = (ca.DM([1.0, 2.0]), ca.DM([3.0, 4.0]), ca.DM([5.0, 6.0]))
    last = np.array(control.nn_input(qd, dqd, ddqd)).ravel().tolist()
    first = np.array(control.nn_input(qd, dqd, ddqd, "bias_first")).ravel().tolist()
    assert last == [1, 2, 3, 4, 5, 6, 1] and first == [1, 1, 2, 3, 4, 5, 6]
    with pytest.raises(ValueError):
        control.nn_input(qd, dqd, ddqd, "middle")


def test_pretrained_weights_come_from_the_cache(tmp_path, monkeypatch):
    from sfc_verify.simulation import setup as setup_module

    first = load_setup(None, Cache(tmp_path)).pretrained

    def boom(*a, **k):
        raise AssertionError("a cache hit must not pre-train")

    monkeypatch.setattr(setup_module, "pretrain", boom)
    again = load_setup(None, Cache(tmp_path)).pretrained
    for name in ("V0", "W0", "V_ref", "W_ref"):
        assert np.array_equal(getattr(first, name), getattr(again, name))
    assert again.record["fit_rms_error_N_m"] == first.record["fit_rms_error_N_m"]
    other = load_scenario(None)
    seed1 = replace(
        other,
        controllers_or_error=replace(
            other.controllers,
            sfc_nn=replace(
                other.controllers.sfc_nn,
                pretrain=replace(other.controllers.sfc_nn.pretrain, seed=1),
            ),
        ),
    )
    with pytest.raises(AssertionError, match="must not pre-train"):  # another seed: another key
        _ = Setup(seed1, seed1.robot, seed1.sfc, seed1.experiment, Cache(tmp_path)).pretrained
