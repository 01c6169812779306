"""Closed-loop simulation: validation against the independent NumPy integration, CVODES cross-check,
discrete/float32 modes, integrator order, metrics and the CLI."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
import reference_integrator as ref

from sfc_verify.cli import main
from sfc_verify.simulation import control
from sfc_verify.simulation.compile import compile_simulation
from sfc_verify.simulation.loop import closed_loop, continuous_rhs, tanh_sign
from sfc_verify.simulation.run import SCHEMA, initial_state, parameter_vector, run_scenario
from sfc_verify.simulation.setup import load_setup

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def setup():
    return load_setup(None)


def _sim(setup, **kw):
    return replace(setup.experiment.simulation, **kw)


def test_plant_matches_closed_form(setup):
    """The parametric plant (sum of per-body models, scale 1) is the paper's closed-form arm."""
    loop = closed_loop(setup, "pd-ff")
    P = parameter_vector(setup)
    rng = np.random.default_rng(3)
    for _ in range(5):
        q, dq, tau = rng.uniform(-3, 3, 2), rng.uniform(-3, 3, 2), rng.uniform(-10, 10, 2)
        got = np.array(loop.accel(0.0, q, dq, tau, P)).ravel()
        assert got == pytest.approx(ref.plant_accel(q, dq, tau), rel=1e-10, abs=1e-10)


@pytest.mark.parametrize("controller", ["pd-ff", "sfc-ff"])
def test_rms_agrees_with_numpy_reference(setup, controller):
    """Full 10 s paper run (RK4, 1 ms step in both): RMS total and steady agree to 0.5 % (in fact
    ~1e-9)."""
    sim = _sim(setup, integrator="rk4", step_s=1e-3, jit="off")
    res = run_scenario(setup=setup, controllers=(controller,), sim=sim)
    t, e, tau = ref.simulate(controller, 10.0, 1e-3)
    m = res.metrics[controller].rms_deg
    assert m.total == pytest.approx(ref.rms_deg(t, e), rel=5e-3)
    assert m.steady == pytest.approx(ref.rms_deg(t, e, 5.0), rel=5e-3)
    assert np.max(np.abs(res.runs[controller].e - e)) < 1e-8


def test_sfc_nn_agrees_with_numpy_reference_short(setup):
    """SFC+ANN: same trajectory over 0.3 s. Beyond, round-off differences grow by ~1e14 in about 0.8
    s (measured: the closed loop with the paper's R, F is extremely sensitive), so the 10 s RMS of
    two correct implementations can differ by tens of percent; only the short window is comparable.
    """
    sim = _sim(setup, integrator="rk4", horizon_s=0.3, steady_from_s=0.15, jit="off")
    res = run_scenario(setup=setup, controllers=("sfc-nn",), sim=sim)
    t, e, tau = ref.simulate("sfc-nn", 0.3, sim.step_s, setup.pretrained.V0, setup.pretrained.W0)
    m = res.metrics["sfc-nn"].rms_deg
    assert m.total == pytest.approx(ref.rms_deg(t, e), rel=5e-3)
    assert m.steady == pytest.approx(ref.rms_deg(t, e, 0.15), rel=5e-3)
    assert np.max(np.abs(res.runs["sfc-nn"].tau_cmd - tau)) < 1e-6


@pytest.mark.parametrize("controller, horizon", [("pd-ff", 2.0), ("sfc-nn", 0.3)])
def test_discrete_controller_matches_reference(setup, controller, horizon):
    """400 Hz ZOH controller, rectangular-rule weights, 0.5 ms plant steps (5 per period)."""
    sim = _sim(
        setup,
        integrator="rk4",
        step_s=5e-4,
        horizon_s=horizon,
        steady_from_s=horizon / 2,
        controller_rate_hz=400.0,
        jit="off",
    )
    res = run_scenario(setup=setup, controllers=(controller,), sim=sim)
    t, e, tau = ref.simulate(
        controller, horizon, 5e-4, setup.pretrained.V0, setup.pretrained.W0, rate_hz=400.0
    )
    run = res.runs[controller]
    assert np.max(np.abs(run.tau_cmd - tau)) < 1e-6
    assert res.metrics[controller].rms_deg.total == pytest.approx(ref.rms_deg(t, e), rel=5e-3)
    # ZOH: the commanded torque is constant over each period of 5 steps
    assert np.all(run.tau_cmd[:, 0::5] == run.tau_cmd[:, 4::5])


def test_round_float32_matches_numpy():
    x = ca.SX.sym("x")
    f = ca.Function("f", [x], [control.round_float32(x)])
    vals = np.random.default_rng(0).standard_normal(2000) * 10.0 ** np.random.default_rng(
        1
    ).integers(-6, 6, 2000)
    got = np.array(f.map(len(vals))(vals[None, :])).ravel()
    assert np.array_equal(got, vals.astype(np.float32).astype(np.float64))


def test_float32_mode_changes_nn_run_only_slightly_at_first(setup):
    """float32 controller arithmetic is active (results differ from float64) but close at the
    start."""
    base = _sim(setup, horizon_s=0.1, steady_from_s=0.05, controller_rate_hz=400.0, jit="off")
    r64 = run_scenario(setup=setup, controllers=("sfc-nn",), sim=base).runs["sfc-nn"]
    r32 = run_scenario(
        setup=setup, controllers=("sfc-nn",), sim=replace(base, controller_float32=True)
    ).runs["sfc-nn"]
    d = np.max(np.abs(r32.tau_cmd - r64.tau_cmd))
    assert 0 < d < 1e-2


def _cvodes_vs_fixed(setup, controller, eps, horizon=1.0, h=2.5e-4):
    sgn = tanh_sign(eps)
    loop = closed_loop(setup, controller, sgn=sgn)
    rhs = continuous_rhs(loop)
    x, t, P = ca.SX.sym("x", rhs.size1_in(0)), ca.SX.sym("t"), ca.SX.sym("P", rhs.size1_in(2))
    grid = np.linspace(0, horizon, 41)
    F = ca.integrator(
        "F",
        "cvodes",
        {"x": x, "t": t, "p": P, "ode": rhs(x, t, P)},
        0.0,
        grid[1:],
        {"abstol": 1e-10, "reltol": 1e-10, "max_num_steps": 200000},
    )
    x0, Pv = initial_state(setup, controller), parameter_vector(setup)
    xa = np.hstack([x0[:, None], np.array(F(x0=x0, p=Pv)["xf"])])
    sim = _sim(setup, horizon_s=horizon, step_s=h, steady_from_s=horizon / 2, jit="off")
    run_reg = compile_simulation(setup, controller, sim, sgn=sgn)
    run_exact = compile_simulation(setup, controller, sim)
    idx = np.rint(grid / h).astype(int)
    qd = np.array(setup.scenario.trajectory(grid)[0])
    e_cv = qd - xa[:2]
    e_reg = run_reg.run(x0, Pv)[1][:2]
    e_ex = run_exact.run(x0, Pv)[1][:2]
    # the log holds t_0 .. t_{N-1}: the last grid point (t = horizon) is left out
    return (
        np.max(np.abs(e_cv[:, :-1] - e_reg[:, idx[:-1]])),
        np.max(np.abs(e_cv[:, :-1] - e_ex[:, idx[:-1]])),
    )


def test_cvodes_cross_check_converges_as_eps_shrinks(setup):
    """PD-FF over 1 s from q(0) = 0 (saturation and Coulomb friction active). CVODES (rtol = atol =
    1e-10) on the tanh(x/eps)-regularised loop agrees with the fixed-step DOPRI5 (0.25 ms) of the
    same loop, and its distance to the exact-sign fixed-step run shrinks as eps -> 0. Measured
    (rad): eps 0.1: 7.8e-9 / 2.0e-3, 0.01: 2.2e-8 / 3.4e-4, 1e-3: 2.2e-6 / 4.1e-6 (same loop / exact
    sign); at 1e-4 the gap stops shrinking (4e-5), the regularised law being then too stiff for both
    integrators."""
    gaps = []
    for eps, tol_same in ((1e-1, 1e-7), (1e-2, 1e-7), (1e-3, 1e-5)):
        same, exact = _cvodes_vs_fixed(setup, "pd-ff", eps)
        assert same < tol_same
        gaps.append(exact)
    assert gaps[0] > gaps[1] > gaps[2]
    assert gaps[2] < 1e-5


def test_dopri5_is_fifth_order_on_smooth_loop(setup):
    """Global error vs step on a smooth loop: PD-FF, sign regularised (eps = 0.1), starting on the
    trajectory (q0 = q_d(0), so no saturation): halving h divides the error by ~2^5 (DOPRI5), ~2^4
    (RK4)."""
    loop_sgn = tanh_sign(0.1)
    q0 = np.array(setup.scenario.trajectory(0.0)[0])
    Pv = parameter_vector(setup)
    x0 = np.concatenate([q0, np.zeros(2)])

    def final(h, method):
        sim = _sim(
            setup, horizon_s=0.2, step_s=h, steady_from_s=0.1, integrator=method, jit="off", q0=q0
        )
        X = compile_simulation(setup, "pd-ff", sim, sgn=loop_sgn).run(x0, Pv)[0]
        return X[:, -1]

    xr = final(1.25e-5, "dopri5")
    for method, order in (("dopri5", 5), ("rk4", 4)):
        e1 = np.max(np.abs(final(4e-3, method) - xr))
        e2 = np.max(np.abs(final(2e-3, method) - xr))
        assert np.log2(e1 / e2) == pytest.approx(order, abs=0.7)


def test_paper_run_metrics_shape_and_units(setup):
    """Short paper-scenario run of all three controllers: JSON schema, units, saturation
    accounting."""
    sim = _sim(setup, horizon_s=1.0, steady_from_s=0.5, jit="off")
    res = run_scenario(setup=setup, sim=sim)
    d = json.loads(json.dumps(res.to_dict()))
    assert d["schema"] == SCHEMA and set(d["controllers"]) == {"pd-ff", "sfc-ff", "sfc-nn"}
    for m in d["controllers"].values():
        assert len(m["rms_deg"]["total"]) == 2 and len(m["rms_deg"]["steady"]) == 2
        assert all(
            t <= lim + 1e-9 for t, lim in zip(m["max_abs_tau_N_m"], (150.0, 15.0), strict=True)
        )
    pd = d["controllers"]["pd-ff"]
    # q(0) = 0: the initial error is 90 deg on both joints; PD asks K_p * pi/2 = 353 N m > 150 on
    # joint 1
    assert pd["max_abs_tau_commanded_N_m"][0] > 150.0 and pd["saturation_time_s"][0] > 0
    assert d["k_omega_empirical"]["lambda_min_delta_N_m"] == 0.69
    assert d["pretrain"]["seed"] == 0 and d["integration"]["jit"] is False


def test_pretraining_is_reproducible_and_fits(setup):
    from sfc_verify.simulation.pretrain import pretrain

    nn = setup.experiment.controllers.sfc_nn
    again = pretrain(
        nn.pretrain, nn.hidden, setup.scenario.trajectory, setup.dyn, setup.robot.viscous
    )
    assert np.array_equal(again.V0, setup.pretrained.V0) and np.array_equal(
        again.W0, setup.pretrained.W0
    )
    rec = setup.pretrained.record
    assert max(rec["fit_rms_error_N_m"]) < 0.01 * max(rec["target_rms_N_m"])


def test_cli_bad_scenario_exit_2(tmp_path, capsys):
    bad = (
        (ROOT / "sim" / "paper_cicese.toml")
        .read_text()
        .replace("step_s = 0.00025", "step_s = -1.0")
    )
    p = tmp_path / "bad.toml"
    p.write_text(bad)
    assert main(["simulate", "--scenario", str(p)]) == 2
    assert "simulation.step_s" in capsys.readouterr().err


def test_cli_json(tmp_path, capsys):
    txt = (ROOT / "sim" / "paper_cicese.toml").read_text()
    txt = txt.replace("horizon_s = 10.0                      # s", "horizon_s = 0.2")
    txt = txt.replace("steady_from_s = 5.0", "steady_from_s = 0.1").replace(
        'jit = "auto"', 'jit = "off"'
    )
    txt = txt.replace("iterations = 100 ", "iterations = 5 ")
    p = tmp_path / "short.toml"
    p.write_text(txt)
    assert main(["simulate", "--scenario", str(p), "--controller", "pd-ff", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["schema"] == "sfc-verify/sim/1" and list(d["controllers"]) == ["pd-ff"]
    assert d["integration"]["steps"] == 800


def test_sensitivity_spread_reported(setup):
    sim = _sim(setup, horizon_s=0.5, steady_from_s=0.25, jit="off")
    m = run_scenario(setup=setup, controllers=("pd-ff",), sim=sim, sensitivity_runs=2).metrics[
        "pd-ff"
    ]
    sp = m.rms_deg_spread
    assert sp is not None and sp.runs == 3
    assert sp.total_min[0] <= m.rms_deg.total[0] <= sp.total_max[0]
    # PD-FF is not sensitive
    assert max(b - a for a, b in zip(sp.total_min, sp.total_max, strict=True)) < 1e-5


def test_k_omega_with_frozen_weights_is_the_fit_error(setup):
    """R = F = 0: W~ = V~ = 0 for all t, so omega(t) = tau_d(x_d) - W^T sigma(V^T x_d) exactly (eq.
    51); the sampled sup must equal the NumPy evaluation of the fit error at the same instants."""
    nn = setup.experiment.controllers.sfc_nn
    ex = replace(
        setup.experiment,
        controllers=replace(
            setup.experiment.controllers, sfc_nn=replace(nn, r_gain=0.0, f_gain=0.0)
        ),
    )
    s2 = replace(setup, experiment=ex)
    sim = _sim(s2, horizon_s=1.0, steady_from_s=0.5, jit="off")
    res = run_scenario(setup=s2, controllers=("sfc-nn",), sim=sim, sensitivity_runs=0)
    ts = res.runs["sfc-nn"].t_slow
    err = []
    for t in ts:
        qd, dqd, ddqd = ref.desired(t)
        x = np.concatenate([qd, dqd, ddqd, [1.0]])
        err.append(
            ref.tau_desired(qd, dqd, ddqd)
            - setup.pretrained.W0.T @ np.tanh(setup.pretrained.V0.T @ x)
        )
    k = res.k_omega
    assert k is not None
    assert k.nn_only_N_m == pytest.approx(np.max(np.abs(err)), rel=1e-6)
    # with friction: the Coulomb levels (8.049 N m on joint 1 for dq1 < 0) dominate
    assert k.with_friction_N_m > 7.0 and not k.delta_dominates_with_friction


def test_convergence_verdicts_on_synthetic_runs(setup):
    from sfc_verify.simulation.metrics import Run, convergence

    sim = _sim(setup)
    t = np.arange(0, 10, 0.01)
    band = np.radians(1.0)
    settle = np.vstack(
        [np.radians(90) * np.exp(-3 * t), 0.5 * band * np.sin(t)]
    )  # joint 1 enters at ~1.5 s
    late = np.vstack([np.where(t < 7, 2 * band, 0.1 * band), 2 * band * np.ones_like(t)])
    z = np.zeros(2)

    def run(e):
        return Run(
            "pd-ff", t, e, e, e, e, t[::10], e[:, ::10], e[:, ::10], t[::10], t[::10], z, 0.0
        )

    c = convergence(run(settle), sim)
    assert c.converged
    assert c.joints[0].stays_in_band_from_s == pytest.approx(np.log(90) / 3, abs=0.02)
    c = convergence(run(late), sim)
    assert not c.converged
    assert c.joints[0].stays_in_band_from_s == pytest.approx(7.0, abs=0.011)
    assert c.joints[1].stays_in_band_from_s is None


def test_mass_scale_deviation_scales_the_rigid_body_dynamics(setup):
    """Scaling every body's inertia by s scales M, C, g by s: without friction, ddq(tau; s) =
    ddq(tau / s; 1)."""
    loop = closed_loop(setup, "pd-ff")
    zero = replace(
        setup.experiment.plant,
        coulomb_positive=np.zeros(2),
        coulomb_negative=np.zeros(2),
        viscous=np.zeros(2),
    )
    P1 = parameter_vector(setup, zero)
    P2 = parameter_vector(setup, replace(zero, mass_scale=np.array([1.7, 1.7])))
    P3 = parameter_vector(setup, replace(zero, mass_scale=np.array([1.0, 1.3])))
    q, dq, tau = np.array([0.3, -1.1]), np.array([0.7, 0.2]), np.array([5.0, -3.0])
    a1 = np.array(loop.accel(0.0, q, dq, tau / 1.7, P1)).ravel()
    a2 = np.array(loop.accel(0.0, q, dq, tau, P2)).ravel()
    assert a2 == pytest.approx(a1, rel=1e-12)
    assert not np.allclose(
        np.array(loop.accel(0.0, q, dq, tau, P3)).ravel(),
        np.array(loop.accel(0.0, q, dq, tau, P1)).ravel(),
    )


def test_plots_written(setup, tmp_path):
    sim = _sim(setup, horizon_s=0.2, steady_from_s=0.1, jit="off")
    res = run_scenario(setup=setup, sim=sim, plot_dir=tmp_path, sensitivity_runs=0)
    names = sorted(Path(p).name for p in res.plots)
    assert names == ["sim_error.png", "sim_torque.png", "sim_weight_norms.png"]  # joints as panels
    assert all(Path(p).stat().st_size > 5000 for p in res.plots)
