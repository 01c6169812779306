"""Runs of the compiled closed loops and the result record (schema ``sfc-verify/sim/1``)."""

from __future__ import annotations

import time
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from sfc_verify.errors import InputError
from sfc_verify.jsonout import JsonRecord, omit_if_none
from sfc_verify.scenario.load import LoadedScenario
from sfc_verify.simulation import control
from sfc_verify.simulation.cache import GRAPH_LOCK
from sfc_verify.simulation.compile import (
    JIT_FLAGS,
    Compiled,
    compact_dynamics,
    compile_simulation,
    run_all,
)
from sfc_verify.simulation.metrics import (
    ControllerMetrics,
    KOmega,
    RMSSpread,
    Run,
    k_omega_empirical,
    metrics,
    rms,
)
from sfc_verify.simulation.setup import Setup, load_setup
from sfc_verify.simulation.spec import CONTROLLERS, ControllerSpec, PlantSpec, SimulationSpec

SCHEMA = "sfc-verify/sim/1"
#: q_1(0) shift between the runs of the RMS spread (rad)
SENSITIVITY_SHIFT_RAD = 1e-9


def initial_state(setup: Setup, controller: str, sim: SimulationSpec | None = None) -> np.ndarray:
    sim = sim or setup.experiment.simulation
    z0 = (
        control.pack_weights(setup.pretrained.V0, setup.pretrained.W0)
        if controller == "sfc-nn"
        else np.zeros(0)
    )
    return np.concatenate([sim.q0, sim.dq0, z0])


def parameter_vector(
    setup: Setup,
    plant: PlantSpec | None = None,
    controllers: ControllerSpec | None = None,
    controller: str | None = None,
) -> np.ndarray:
    """P = [plant parameters (PLANT_PARAMS blocks); gains (control.GAIN_BLOCKS); vec V_ref;
    vec W_ref] (``plant``, ``controllers``: instead of the scenario's). The reference weights only
    feed SFC+ANN's omega(t); for another ``controller`` they are zeros (no pre-training needed)."""
    ctrl = controllers or setup.experiment.controllers
    nn = ctrl.sfc_nn
    if controller in (None, "sfc-nn"):
        ref = control.pack_weights(setup.pretrained.V_ref, setup.pretrained.W_ref)
    else:
        (a, b), (c, d) = control.nn_shapes(setup.n, nn.hidden)
        ref = np.zeros(a * b + c * d)
    return np.concatenate([setup.plant_vector(plant), control.gains_vector(ctrl, setup.n), ref])


def simulate_compiled(
    compiled: Compiled,
    setup: Setup,
    plant: PlantSpec | None = None,
    q0_shift: float = 0.0,
    controllers: ControllerSpec | None = None,
    x0: np.ndarray | None = None,
) -> Run:
    """One run of a compiled closed loop (``plant``, ``controllers``: instead of the scenario's;
    ``x0``: the initial state [q, dq, vec V, vec W] instead of the scenario's; ``q0_shift``: added
    to q_1(0), rad)."""
    return simulate_many(compiled, setup, [q0_shift], plant, controllers, x0)[0]


def simulate_many(
    compiled: Compiled,
    setup: Setup,
    q0_shifts: Sequence[float],
    plant: PlantSpec | None = None,
    controllers: ControllerSpec | None = None,
    x0: np.ndarray | None = None,
) -> list[Run]:
    """Runs of one compiled closed loop from initial states that differ by ``q0_shifts`` (rad,
    added to q_1(0)), on the machine's cores (:meth:`Compiled.run_many`)."""
    if not q0_shifts:
        return []
    return simulate_batches(setup, [(compiled, list(q0_shifts))], plant, controllers, x0)[0]


def simulate_batches(
    setup: Setup,
    batches: Sequence[tuple[Compiled, Sequence[float]]],
    plant: PlantSpec | None = None,
    controllers: ControllerSpec | None = None,
    x0: np.ndarray | None = None,
) -> list[list[Run]]:
    """:func:`simulate_many` for several compiled loops at once: every run shares one pool of
    threads (better use of the cores than one batch after the other)."""
    requests = []
    for compiled, shifts in batches:
        P = parameter_vector(setup, plant, controllers, compiled.controller)
        base = (
            initial_state(setup, compiled.controller, compiled.sim)
            if x0 is None
            else np.array(x0, float)
        )
        x0s = []
        for shift in shifts:
            x = base.copy()
            x[0] += shift
            x0s.append(x)
        requests.append((compiled, x0s, [P] * len(x0s)))
    t0 = time.perf_counter()
    raw = run_all(requests)
    wall = (time.perf_counter() - t0) / max(1, sum(len(r[1]) for r in requests))  # per run
    return [
        [_run(c, setup, plant, X, Y, S, wall) for X, Y, S in res]
        for (c, _, _), res in zip(requests, raw, strict=True)
    ]


def _run(
    compiled: Compiled,
    setup: Setup,
    plant: PlantSpec | None,
    X: np.ndarray,
    Y: np.ndarray,
    S: np.ndarray,
    wall: float,
) -> Run:
    n = setup.n
    pl = plant or setup.experiment.plant
    e, de, tau_cmd = Y[:n], Y[n : 2 * n], Y[2 * n : 3 * n]
    tau = (
        np.clip(tau_cmd, -pl.effort_limit[:, None], pl.effort_limit[:, None])
        if pl.saturation
        else tau_cmd
    )
    # omega_total needs the plant's Coulomb friction and eta at the slow-log instants
    idx = np.searchsorted(compiled.t_log, compiled.t_slow)
    _, dqd, _ = setup.scenario.trajectory(compiled.t_slow)
    dq = dqd - de[:, idx]
    sg = np.sign(dq)
    a, c = pl.coulomb_positive[:, None], pl.coulomb_negative[:, None]
    fc = 0.5 * (a + c) * sg + 0.5 * (a - c) * sg**2
    eta = pl.disturbance_amplitude[:, None] * np.sin(
        2 * np.pi * pl.disturbance_frequency[:, None] * compiled.t_slow
    )
    omega = S[:n]
    return Run(
        compiled.controller,
        compiled.t_log,
        e,
        de,
        tau_cmd,
        tau,
        compiled.t_slow,
        omega,
        omega + fc - eta,
        S[n],
        S[n + 1],
        X[:, -1],
        wall,
    )


@dataclass(frozen=True)
class IntegrationInfo(JsonRecord):
    """How the runs were integrated (fixed step, unrolled, JIT or interpreted)."""

    method: str
    fixed_step_s: float
    steps: int
    horizon_s: float
    sign: str
    controller: str
    controller_arithmetic: str
    jit: bool
    compiler: str | None
    jit_setting: str
    jit_flags: list[str] | None
    unrolled_with: str
    build_time_s: dict[str, float]
    compile_time_s: dict[str, float]
    casadi_version: str
    #: controller -> how its compiled kernel was obtained ("hit", "built", "not cached (...)", ...)
    kernel_cache: dict[str, str] | None = omit_if_none(default=None)
    #: the linearly implicit method in words and why its step (ros2 only)
    method_detail: str | None = omit_if_none(default=None)
    step_rule: str | None = omit_if_none(default=None)
    #: "compact RNEA ..." when the kernels use it (omitted for the default expanded dynamics)
    dynamics: str | None = omit_if_none(default=None)


@dataclass
class SimulationResult:
    """Outcome of :func:`run_scenario`; ``to_dict()`` is the JSON record (schema
    sfc-verify/sim/1)."""

    scenario: str
    runs: dict[str, Run]
    metrics: dict[str, ControllerMetrics]
    integration: IntegrationInfo
    pretrain: dict[str, Any]  #: how the initial NN weights were obtained (Pretrained.record)
    k_omega: KOmega | None
    plots: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        return {
            "schema": SCHEMA,
            "scenario": self.scenario,
            "integration": self.integration.to_dict(),
            "controllers": {k: m.to_dict() for k, m in self.metrics.items()},
            "pretrain": self.pretrain,
            "k_omega_empirical": None if self.k_omega is None else self.k_omega.to_dict(),
            "plots": self.plots,
        }


def sensitivity(
    compiled: Compiled,
    setup: Setup,
    runs: int,
    delta_rad: float = 1e-9,
    done: Sequence[Run] = (),
) -> RMSSpread:
    """Spread of the RMS figures over the nominal run and runs with q_1(0) shifted by k * delta_rad,
    k = 1..runs (empirical); ``done``: those runs already made (k = 0, 1, ... in order).

    A closed loop whose RMS changes by more than round-off under a 1e-9 rad shift is sensitive
    (chaotic on this horizon): its single-run RMS figures are then one sample of a distribution."""
    sim = compiled.sim
    st = compiled.t_log >= sim.steady_from_s
    rest = simulate_many(compiled, setup, [k * delta_rad for k in range(len(done), runs + 1)])
    all_runs = [*done, *rest] if len(done) < runs + 1 else list(done)
    with np.errstate(invalid="ignore", over="ignore"):
        tots = np.array([np.degrees(rms(r.e)) for r in all_runs])
        sss = np.array([np.degrees(rms(r.e, st)) for r in all_runs])
    return RMSSpread(
        perturbation=f"q_1(0) + k * {delta_rad:g} rad, k = 0..{runs}",
        runs=runs + 1,
        total_min=tots.min(0).tolist(),
        total_max=tots.max(0).tolist(),
        steady_min=sss.min(0).tolist(),
        steady_max=sss.max(0).tolist(),
    )


def integration_record(sim: SimulationSpec, compiled: Sequence[Compiled]) -> IntegrationInfo:
    jit = bool(compiled and compiled[0].jit)
    return IntegrationInfo(
        method=sim.integrator,
        fixed_step_s=sim.step_s,
        steps=sim.steps,
        horizon_s=sim.horizon_s,
        sign="exact (sgn(0) = 0)",
        controller=(
            "continuous"
            if sim.controller_rate_hz is None
            else f"discrete {sim.controller_rate_hz:g} Hz, zero-order hold, "
            "rectangular-rule weights"
        ),
        controller_arithmetic=(
            "float32 (emulated by rounding)" if sim.controller_float32 else "float64"
        ),
        jit=jit,
        compiler=compiled[0].compiler if compiled else None,
        jit_setting=sim.jit,
        jit_flags=list(JIT_FLAGS) if jit else None,
        unrolled_with="casadi mapaccum over chunks, each an explicit chain of step calls",
        build_time_s={c.controller: c.build_time_s for c in compiled},
        compile_time_s={c.controller: c.compile_time_s for c in compiled},
        casadi_version=str(getattr(ca, "__version__", "unknown")),
        kernel_cache={c.controller: c.cache.status for c in compiled if c.cache is not None}
        or None,
        **(_ros2_record() if sim.integrator == "ros2" else {}),
        dynamics=(
            "compact RNEA with per-body scales (one model, O(n))" if compact_dynamics(sim) else None
        ),
    )


def _ros2_record() -> dict[str, str]:
    """The ``method_detail`` and ``step_rule`` of a ROS2 integration record."""
    from sfc_verify.scenario.starter import IMPLICIT_ACCURACY, IMPLICIT_MAX_STEP_S

    return {
        "method_detail": (
            "ROS2: two-stage Rosenbrock W-method (Verwer et al. 1999), L-stable, order 2; "
            "linearly implicit in the viscous friction, the Coulomb friction's secant slope and "
            "the controller's slopes d sat(tau)/d(q, dq); sign terms explicit (exact)"
        ),
        "step_rule": (
            "not limited by the closed loop's stiff real rates (L-stable): the step is the "
            f"scenario's, chosen for accuracy (sfc-verify init: h |lambda| <= {IMPLICIT_ACCURACY:g}"
            " on the oscillatory eigenvalues of the linearised loop, at most "
            f"{IMPLICIT_MAX_STEP_S * 1e3:g} ms for SFC+ANN's sign and adaptive terms)"
        ),
    }


def compile_all(
    setup: Setup, controllers: Sequence[str], sim: SimulationSpec | None = None
) -> list[Compiled]:
    """:func:`compile_simulation` of every controller, in threads: each builds its CasADi graph and
    C code in turn (under :data:`cache.GRAPH_LOCK`) and the C compilers then run in parallel; the
    SFC+ANN pre-training (NumPy, one BLAS thread; its CasADi evaluations under the lock) runs
    beside them. Same kernels and weights as one after the other (each is built from the same
    inputs; xArm7's cold run: 45 s instead of 128 s, the same output)."""
    if len(controllers) <= 1 and "sfc-nn" not in controllers:
        return [compile_simulation(setup, c, sim) for c in controllers]
    with ThreadPoolExecutor(len(controllers) + 1) as pool:
        futures = [pool.submit(compile_simulation, setup, c, sim) for c in controllers]
        if "sfc-nn" in controllers:

            def weights() -> None:
                with GRAPH_LOCK:  # the model's CasADi Functions (the NumPy fit runs outside)
                    setup.dyn  # noqa: B018 - fills the cached property
                setup.pretrained  # noqa: B018 - fills the cached property

            pool.submit(weights).result()  # re-raises its failure (the kernels go on meanwhile)
        return [f.result() for f in futures]


def run_scenario(
    scenario: LoadedScenario | str | Path | None = None,
    controllers: Sequence[str] = CONTROLLERS,
    setup: Setup | None = None,
    sim: SimulationSpec | None = None,
    plot_dir: str | Path | None = None,
    sensitivity_runs: int = 4,
) -> SimulationResult:
    """Simulate ``controllers`` on ``scenario`` (None: the paper's) and compute every metric; with
    ``sensitivity_runs`` > 0 also the RMS spread under 1e-9 rad initial-condition shifts."""
    for c in controllers:
        if c not in CONTROLLERS:
            raise InputError(
                "--controller", c, f"unknown controller (one of {', '.join(CONTROLLERS)})"
            )
    setup = setup or load_setup(scenario)
    sim = sim or setup.experiment.simulation
    if not 0 <= sim.steady_from_s < sim.horizon_s:
        raise InputError(
            setup.scenario.path,
            "simulation.steady_from_s",
            f"{sim.steady_from_s:g} must lie in [0, horizon_s = {sim.horizon_s:g})",
        )
    comps = compile_all(setup, controllers, sim)
    shifts = [k * SENSITIVITY_SHIFT_RAD for k in range(sensitivity_runs + 1)]
    # the nominal run is k = 0 of the sensitivity runs: all made in one batch per controller
    # the longest runs (SFC+ANN) start first in the shared pool of threads
    order = sorted(comps, key=lambda c: c.controller != "sfc-nn")
    done = simulate_batches(setup, [(c, shifts) for c in order])
    batches = {c.controller: b for c, b in zip(order, done, strict=True)}
    batches = {c.controller: batches[c.controller] for c in comps}
    runs = {name: b[0] for name, b in batches.items()}
    mets = {name: metrics(r, setup, sim) for name, r in runs.items()}
    if sensitivity_runs > 0:
        for comp in comps:
            spread = sensitivity(
                comp, setup, sensitivity_runs, SENSITIVITY_SHIFT_RAD, batches[comp.controller]
            )
            mets[comp.controller] = replace(mets[comp.controller], rms_deg_spread=spread)
    kom = k_omega_empirical(runs["sfc-nn"], setup, sim) if "sfc-nn" in runs else None
    res = SimulationResult(
        setup.scenario.name,
        runs,
        mets,
        integration_record(sim, comps),
        setup.pretrained.to_dict() if "sfc-nn" in runs else {},
        kom,
    )
    if plot_dir is not None:
        from sfc_verify.simulation.plots import plot_result

        res.plots = [
            str(p)
            for p in plot_result(
                res,
                plot_dir,
                effort=setup.experiment.plant.effort_limit,
                names=[j.name for j in setup.robot.joints],
            )
        ]
    return res
