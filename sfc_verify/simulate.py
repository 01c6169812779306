"""Closed-loop simulation of the paper's experiment (section 6.5) with CasADi.

Plant (eq. 1 plus the experiment's extras), q in rad, tau in N m:
    M_p(q) ddq + C_p(q, dq) dq + g_p(q) + F_v dq + f_c(dq) = sat(tau) + eta(t), f_c,i = c+_i if dq_i
    > 0, -c-_i if dq_i < 0, 0 at dq_i = 0 (asymmetric Coulomb friction), sat = clip to +-effort
    limit (optional), eta_i = A_i sin(2 pi f_i t), M_p, C_p, g_p: each body's spatial inertia scaled
    by ``mass_scale`` (RNEA is linear in the inertial parameters, so M_p = sum_b s_b M_b with M_b
    built from body b alone). The controllers use the URDF.
Controllers: :mod:`sfc_verify.control`. Continuous mode: state x = [q, dq, vec V, vec W] integrated
    by a fixed-step explicit Runge-Kutta method, RK4 or 5th-order Dormand-Prince (its 6-stage
    5th-order solution), sign exact (sgn(0) = 0). Discrete mode (the paper's rig): the controller is
    sampled at ``controller_rate_hz`` with zero-order hold, the weights integrated by the
    rectangular rule (V_{k+1} = V_k + T dV_k), the plant integrated as above between samples;
    optionally float32 controller arithmetic (:func:`sfc_verify.control.round_float32`).

One step (or controller period) is a CasADi Function; a chunk of steps is an explicit chain of calls
to it and an outer ``mapaccum`` runs the chunks (only one state per chunk is stored), JIT-compiled
with the system C compiler when one is found (``jit = "auto"``), interpreted otherwise; the choice
is recorded.
"""

from __future__ import annotations

import math
import shutil
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import casadi as ca
import numpy as np

from sfc_verify import control
from sfc_verify.errors import InputError
from sfc_verify.experiment import (
    CONTROLLERS,
    Experiment,
    PlantSpec,
    SimulationSpec,
    load_experiment,
)
from sfc_verify.fuzzy import SFCSpec, load_sfc, phi_casadi
from sfc_verify.pretrain import Pretrained, pretrain
from sfc_verify.robot.casadi_dynamics import CasadiDynamics, build_casadi_dynamics
from sfc_verify.robot.model import RobotModel
from sfc_verify.scenario import Scenario, load_scenario

SCHEMA = "sfc-verify/sim/1"
#: Layout of the plant parameter vector p (each block has n entries), see PlantSpec.vector().
PLANT_PARAMS = (
    "coulomb_positive",
    "coulomb_negative",
    "viscous",
    "mass_scale",
    "disturbance_amplitude",
    "disturbance_frequency",
)
#: Rows of the logged signal matrix, each block n rows, then two scalars.
LOG_BLOCKS = ("e", "de", "tau_cmd", "tau", "omega_nn", "friction", "eta")

# Butcher tableaus (c, A, b) of the fixed-step methods.
TABLEAUS = {
    "rk4": (
        [0.0, 0.5, 0.5, 1.0],
        [[], [0.5], [0.0, 0.5], [0.0, 0.0, 1.0]],
        [1 / 6, 1 / 3, 1 / 3, 1 / 6],
    ),
    "dopri5": (
        [0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0],
        [
            [],
            [1 / 5],
            [3 / 40, 9 / 40],
            [44 / 45, -56 / 15, 32 / 9],
            [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729],
            [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
        ],
        [35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84],
    ),
}


def rk_step(f: Callable, x, t, h: float, method: str, k1=None):
    """One explicit Runge-Kutta step of dx/dt = f(x, t) with the tableau ``method`` (k1 = f(x, t) if
    given)."""
    c, A, b = TABLEAUS[method]
    ks = [] if k1 is None else [k1]
    for i, ci in enumerate(c):
        if i < len(ks):
            continue
        xi = x
        for j, a in enumerate(A[i]):
            if a != 0.0:
                xi = xi + (h * a) * ks[j]
        ks.append(f(xi, t + ci * h))
    out = x
    for bi, k in zip(b, ks, strict=True):
        if bi != 0.0:
            out = out + (h * bi) * k
    return out


#: gcc flags of the JIT. -fno-math-errno / -fno-trapping-math only drop errno and trap semantics and
#: -ffp-contract=off forbids fused multiply-add, so results are bit-identical to plain -O2 (checked
#: on a 2 s SFC+ANN run, whose sensitivity would expose any round-off change); about 25 % faster
#: here. -fno-plt calls libm (exp, sin, ...) directly instead of through the PLT (~2 %). -std=gnu89
#: makes CasADi's runtime define casadi_fmin/fmax as x<y ? x : y (its pre-C99 branch) instead of
#: calling libm's fmin/fmax (the fuzzy memberships and the saturation use 240 per RK4 step): ~10 %
#: on SFC+ANN. Identical results for non-NaN arguments (and for a NaN first argument); all three
#: controllers' 10 s runs, RK4 and DOPRI5, are bit-identical with and without both flags (the
#: chaotic SFC+ANN run included).
JIT_FLAGS = [
    "-O2",
    "-fno-math-errno",
    "-fno-trapping-math",
    "-ffp-contract=off",
    "-march=native",
    "-fno-plt",
    "-std=gnu89",
]


def c_compiler() -> str | None:
    """Path of the system C compiler CasADi's "shell" JIT would use (None when absent)."""
    for name in ("gcc", "cc", "clang"):
        p = shutil.which(name)
        if p:
            return p
    return None


def exact_sign(x):
    return ca.sign(x)


def tanh_sign(eps: float) -> Callable:
    """sgn regularised as tanh(x / eps) (for adaptive solvers only)."""
    return lambda x: ca.tanh(x / eps)


# ------------------------------------------------------------------------------------------------
# Setup: everything loaded once per scenario.


@dataclass(frozen=True)
class Setup:
    """A scenario loaded for simulation (robot, model Functions, SFC, experiment, pre-trained
    weights)."""

    scenario: Scenario
    robot: RobotModel
    dyn: CasadiDynamics  #: the controller's model (URDF)
    bodies: tuple[
        CasadiDynamics, ...
    ]  #: one per body (others massless): the plant's parametric model
    sfc: SFCSpec
    experiment: Experiment
    pretrained: Pretrained

    @property
    def n(self) -> int:
        return self.robot.n

    def plant_vector(self, plant: PlantSpec | None = None) -> np.ndarray:
        return (plant or self.experiment.plant).vector()


def load_setup(scenario: Scenario | str | Path | None = None) -> Setup:
    """Load a scenario (object, path or bundled name; None = the paper's) for simulation."""
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    robot = RobotModel.from_urdf(sc.urdf)
    if robot.n != sc.trajectory.n:
        raise InputError(
            sc.path, "trajectory", f"has {sc.trajectory.n} joints, the robot {robot.n}"
        )
    exp = load_experiment(sc, robot)
    sfc = load_sfc(sc)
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


# ------------------------------------------------------------------------------------------------
# Closed-loop expressions.


def _blocks(p, n: int) -> dict:
    return {name: p[i * n : (i + 1) * n] for i, name in enumerate(PLANT_PARAMS)}


def plant_terms(setup: Setup, q, dq, p, sgn: Callable):
    """(M_p, C_p dq + g_p + F_v dq + f_c, f_c) of the plant with parameters p (SX)."""
    n = setup.n
    pb = _blocks(p, n)
    s = pb["mass_scale"]
    M = sum(s[b] * body.M(q) for b, body in enumerate(setup.bodies))
    h = sum(
        s[b] * (ca.mtimes(body.C(q, dq), dq) + body.g(q)) for b, body in enumerate(setup.bodies)
    )
    sg = sgn(dq)
    a, c = pb["coulomb_positive"], pb["coulomb_negative"]
    fc = 0.5 * (a + c) * sg + 0.5 * (a - c) * sg**2  # a for dq > 0, -c for dq < 0, 0 at 0
    return M, h + pb["viscous"] * dq + fc, fc


def plant_desired_torque(setup: Setup, qd, dqd, ddqd, p):
    """tau_d of the plant (its own M, C, g, F_v) along x_d: what an ideal NN would learn."""
    pb = _blocks(p, setup.n)
    s = pb["mass_scale"]
    tau = sum(
        s[b] * (ca.mtimes(body.M(qd), ddqd) + ca.mtimes(body.C(qd, dqd), dqd) + body.g(qd))
        for b, body in enumerate(setup.bodies)
    )
    return tau + pb["viscous"] * dqd


@dataclass(frozen=True)
class LoopSymbols:
    """SX Functions of one closed loop; see :func:`closed_loop`."""

    controller: str
    n: int
    nz: int
    np_: int
    ctrl: ca.Function  #: (t, q, dq, z, P) -> (tau_cmd, dz)
    accel: ca.Function  #: (t, q, dq, tau_cmd, P) -> ddq   (saturation and eta inside)
    log: ca.Function  #: (t, q, dq, tau_cmd) -> y = [q~, dq~, tau_cmd]  (every step)
    slow_log: ca.Function  #: (t, q, dq, z, P) -> [omega_nn, |V|_F, |W|_F]  (once per chunk)
    ny: int
    #: sfc-nn in float64 only: (t, q, dq, V, W) -> control.NNOutput, V and W matrices or
    #: control.LowRank; the same law as ``ctrl``, used by :func:`lowrank_rk_step`.
    nn_law: Callable | None = None


def closed_loop(
    setup: Setup, controller: str, sgn: Callable = exact_sign, float32: bool = False
) -> LoopSymbols:
    """Build the controller, plant and logging Functions of ``controller`` ("pd-ff", "sfc-ff",
    "sfc-nn")."""
    if controller not in CONTROLLERS:
        raise InputError(
            "--controller", controller, f"unknown controller (one of {', '.join(CONTROLLERS)})"
        )
    n = setup.n
    exp = setup.experiment
    nn = exp.controllers.sfc_nn
    traj = setup.scenario.trajectory
    (a, b), (c, d) = control.nn_shapes(n, nn.hidden)
    nref = a * b + c * d
    nz = nref if controller == "sfc-nn" else 0
    np_ = len(PLANT_PARAMS) * n + nref
    t = ca.SX.sym("t")
    q, dq, tau_in = ca.SX.sym("q", n), ca.SX.sym("dq", n), ca.SX.sym("tau", n)
    z = ca.SX.sym("z", nz)
    P = ca.SX.sym("P", np_)
    p_plant, p_ref = P[: len(PLANT_PARAMS) * n], P[len(PLANT_PARAMS) * n :]
    rnd = control.round_float32 if float32 else control.identity
    qd, dqd, ddqd = (ca.vertcat(*v) for v in traj.evaluate(t, ca))
    phi = lambda i, e_, de_: phi_casadi(setup.sfc.joints[i], e_, de_)  # noqa: E731
    # --- controller (inputs as the controller sees them)
    qm, dqm, qdm, dqdm, ddqdm = (rnd(v) for v in (q, dq, qd, dqd, ddqd))
    e, de = rnd(qdm - qm), rnd(dqdm - dqm)
    nn_law = None
    if controller == "sfc-nn":
        V, W = control.unpack_weights(rnd(z), n, nn.hidden)  # weights as stored by the controller
        out = control.sfc_nn(
            nn, phi, e, de, control.nn_input(qdm, dqdm, ddqdm), V, W, sgn=sgn, rnd=rnd
        )
        tau, dz = out.tau, ca.vertcat(ca.vec(out.dV), ca.vec(out.dW))
        if not float32:

            def nn_law(tt, qq, dqq, VV, WW):
                xq, xdq, xddq = (ca.vertcat(*v) for v in traj.evaluate(tt, ca))
                return control.sfc_nn(
                    nn,
                    phi,
                    xq - qq,
                    xdq - dqq,
                    control.nn_input(xq, xdq, xddq),
                    VV,
                    WW,
                    sgn=sgn,
                    tanh=control.tanh_via_exp,
                )
    else:
        tau_d = rnd(control.desired_torque(setup.dyn, setup.robot.viscous, qdm, dqdm, ddqdm))
        tau = rnd(
            control.pd_ff(exp.controllers.pd_ff, e, de, tau_d)
            if controller == "pd-ff"
            else control.sfc_ff(phi, e, de, tau_d)
        )
        dz = ca.SX(0, 1)
    ctrl = ca.Function(
        "ctrl", [t, q, dq, z, P], [tau, dz], ["t", "q", "dq", "z", "P"], ["tau", "dz"]
    )
    # --- plant
    lim = ca.DM(exp.plant.effort_limit) if exp.plant.saturation else None
    tau_app = ca.fmin(ca.fmax(tau_in, -lim), lim) if lim is not None else tau_in
    pb = _blocks(p_plant, n)
    eta = pb["disturbance_amplitude"] * ca.sin(2 * math.pi * pb["disturbance_frequency"] * t)
    M, rest, fc = plant_terms(setup, q, dq, p_plant, sgn)
    ddq = ca.solve(M, tau_app + eta - rest)
    accel = ca.Function(
        "accel", [t, q, dq, tau_in, P], [ddq], ["t", "q", "dq", "tau", "P"], ["ddq"]
    )
    # --- logs: [e, de, tau_cmd] every step; [omega_nn, |V|_F, |W|_F] once per chunk
    y = ca.vertcat(qd - q, dqd - dq, tau_in)
    log = ca.Function("log", [t, q, dq, tau_in], [y], ["t", "q", "dq", "tau"], ["y"])
    if controller == "sfc-nn":
        V, W = control.unpack_weights(z, n, nn.hidden)
        Vr, Wr = control.unpack_weights(p_ref, n, nn.hidden)
        omega = control.nn_residual(
            plant_desired_torque(setup, qd, dqd, ddqd, p_plant),
            control.nn_input(qd, dqd, ddqd),
            V,
            W,
            Vr,
            Wr,
        )
        norms = [ca.norm_fro(V), ca.norm_fro(W)]
    else:
        omega, norms = ca.SX.zeros(n), [ca.SX(0), ca.SX(0)]
    slow = ca.Function(
        "slow_log", [t, q, dq, z, P], [ca.vertcat(omega, *norms)], ["t", "q", "dq", "z", "P"], ["w"]
    )
    return LoopSymbols(controller, n, nz, np_, ctrl, accel, log, slow, int(y.shape[0]), nn_law)


def continuous_rhs(loop: LoopSymbols) -> ca.Function:
    """f(x, t, P) = dx/dt for x = [q, dq, z] with a continuous controller."""
    n = loop.n
    x, t, P = ca.SX.sym("x", 2 * n + loop.nz), ca.SX.sym("t"), ca.SX.sym("P", loop.np_)
    q, dq, z = x[:n], x[n : 2 * n], x[2 * n :]
    tau, dz = loop.ctrl(t, q, dq, z, P)
    return ca.Function(
        "rhs",
        [x, t, P],
        [ca.vertcat(dq, loop.accel(t, q, dq, tau, P), dz)],
        ["x", "t", "P"],
        ["xdot"],
    )


def lowrank_rk_step(loop: LoopSymbols, hidden: int, x, t, P, h: float, method: str):
    """One Runge-Kutta step of the SFC+ANN loop with the weight stages kept factored: (x_next,
    tau(t)).

    Same tableau and same equations as :func:`rk_step` on :func:`continuous_rhs`, but the stage
    weights V_i = V + h sum_j a_ij x_d,j u_j^T (eq. 35 is an outer product; W likewise by eq. 36)
    are :class:`control.LowRank`, never formed; only the step's result is. Fewer operations;
    round-off differs."""
    n = loop.n
    c, A, b = TABLEAUS[method]
    V, W = control.unpack_weights(x[2 * n :], n, hidden)
    xp = x[: 2 * n]
    ks, fV, fW = [], [], []
    tau1 = None
    for i, ci in enumerate(c):
        xi = xp
        for j, a in enumerate(A[i]):
            if a != 0.0:
                xi = xi + (h * a) * ks[j]
        Vi = control.LowRank(V, [(h * a, *fV[j]) for j, a in enumerate(A[i]) if a != 0.0])
        Wi = control.LowRank(W, [(h * a, *fW[j]) for j, a in enumerate(A[i]) if a != 0.0])
        ti = t + ci * h
        out = loop.nn_law(ti, xi[:n], xi[n:], Vi, Wi)
        tau1 = out.tau if tau1 is None else tau1
        ks.append(ca.vertcat(xi[n:], loop.accel(ti, xi[:n], xi[n:], out.tau, P)))
        fV.append(out.dV_factors)
        fW.append(out.dW_factors)
    for bi, k in zip(b, ks, strict=True):
        if bi != 0.0:
            xp = xp + (h * bi) * k
    for bi, (l, m) in zip(b, fV, strict=True):
        if bi != 0.0:
            V = V + ca.mtimes((h * bi) * l, m.T)
    for bi, (l, m) in zip(b, fW, strict=True):
        if bi != 0.0:
            W = W + ca.mtimes((h * bi) * l, m.T)
    return ca.vertcat(xp, ca.vec(V), ca.vec(W)), tau1


def unit_function(
    loop: LoopSymbols, sim: SimulationSpec, hidden: int | None = None
) -> tuple[ca.Function, int]:
    """One step (continuous) or one controller period (discrete): (x, t, p) -> (x_next, Y (ny x K)).

    p is the plant block of P only (the reference weights are used by the slow log alone):
    ``mapaccum`` copies its non-accumulated inputs once per step, so a short p saves that copy."""
    n, h = loop.n, sim.step_s
    npl = len(PLANT_PARAMS) * n
    x, t, p = ca.SX.sym("x", 2 * n + loop.nz), ca.SX.sym("t"), ca.SX.sym("p", npl)
    unused = ca.SX.sym("unused", loop.np_ - npl)
    P = ca.vertcat(p, unused)
    q, dq, z = x[:n], x[n : 2 * n], x[2 * n :]
    fn, K = _unit_function(loop, sim, hidden, n, h, x, t, P, q, dq, z)
    if ca.depends_on(ca.vertcat(*(ca.vec(o) for o in fn(x, t, P))), unused):
        raise AssertionError("a step depends on the reference weights")
    return ca.Function("unit", [x, t, p], list(fn(x, t, P)), ["x", "t", "p"], ["x_next", "y"]), K


def _unit_function(loop, sim, hidden, n, h, x, t, P, q, dq, z) -> tuple[ca.Function, int]:
    if sim.controller_rate_hz is None and loop.nn_law is not None and hidden is not None:
        xn, tau = lowrank_rk_step(loop, hidden, x, t, P, h, sim.integrator)
        xn, y = ca.cse([xn, loop.log(t, q, dq, tau)])
        return ca.Function("unit", [x, t, P], [xn, y], ["x", "t", "P"], ["x_next", "y"]), 1
    if sim.controller_rate_hz is None:
        rhs = continuous_rhs(loop)
        tau, dz = loop.ctrl(t, q, dq, z, P)
        y = loop.log(t, q, dq, tau)
        k1 = ca.vertcat(dq, loop.accel(t, q, dq, tau, P), dz)
        xn = rk_step(lambda xx, tt: rhs(xx, tt, P), x, t, h, sim.integrator, k1=k1)
        xn, y = ca.cse([xn, y])  # common subexpressions (e.g. x_d at the shared stage times)
        return ca.Function("unit", [x, t, P], [xn, y], ["x", "t", "P"], ["x_next", "y"]), 1
    K = sim.substeps
    period = K * h
    tau, dz = loop.ctrl(t, q, dq, z, P)  # sampled at t_k, held over the period
    ys = []
    xp = ca.vertcat(q, dq)
    for j in range(K):
        tj = t + j * h
        ys.append(loop.log(tj, xp[:n], xp[n:], tau))
        xp = rk_step(
            lambda xx, tt: ca.vertcat(xx[n:], loop.accel(tt, xx[:n], xx[n:], tau, P)),
            xp,
            tj,
            h,
            sim.integrator,
        )
    rnd = control.round_float32 if sim.controller_float32 else control.identity
    zn = rnd(z + period * dz) if loop.nz else z
    xn, y = ca.cse([ca.vertcat(xp, zn), ca.horzcat(*ys)])
    return ca.Function("unit", [x, t, P], [xn, y], ["x", "t", "P"], ["x_next", "y"]), K


#: Steps per chunk of the nested unrolling (the slow log, omega and weight norms, is taken once per
#: chunk): 40 steps = 10 ms at 0.25 ms. Measured on the SFC+ANN RK4 run (inner mapaccum, before the
#: rank-1 step): 10 steps 0.32 s, 40 steps 0.26 s, 200 0.25 s. Changing it changes the slow log's
#: sampling (k_omega).
CHUNK_STEPS = 40


def _chunk(units: int, limit: int = 10) -> int:
    for k in range(min(units, limit), 0, -1):
        if units % k == 0:
            return k
    return 1


@dataclass
class Compiled:
    """The unrolled simulation of one controller: ``run(x0, P)`` -> (X chunk states, Y logs)."""

    controller: str
    fn: ca.Function
    tgrid: np.ndarray  #: times of the units (controller samples or steps)
    t_log: np.ndarray  #: times of the logged samples (every step)
    t_slow: np.ndarray  #: times of the slow log (chunk starts)
    jit: bool
    compiler: str | None
    build_time_s: float
    compile_time_s: float
    loop: LoopSymbols
    sim: SimulationSpec

    def run(self, x0: np.ndarray, P: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(X states at chunk ends, Y fast log (3n x steps), S slow log ((n+2) x chunks) at chunk
        starts)."""
        X, Y, S = self.fn(x0, self.tgrid[None, :], P)
        return np.array(X), np.array(Y), np.array(S)


def compile_simulation(
    setup: Setup, controller: str, sim: SimulationSpec | None = None, sgn: Callable = exact_sign
) -> Compiled:
    """Build and (JIT-)compile the unrolled closed loop of ``controller`` for ``sim`` (default:
    scenario's)."""
    sim = sim or setup.experiment.simulation
    t0 = time.perf_counter()
    loop = closed_loop(setup, controller, sgn=sgn, float32=sim.controller_float32)
    unit, K = unit_function(loop, sim, setup.experiment.controllers.sfc_nn.hidden)
    units = sim.steps // K
    chunk = _chunk(units, max(1, CHUNK_STEPS // K))
    xs, ts, Ps = (
        ca.MX.sym("x", unit.size1_in(0)),
        ca.MX.sym("t", 1, chunk),
        ca.MX.sym("P", loop.np_),
    )
    n = loop.n
    # the chunk as an explicit chain of calls (not mapaccum, which would copy p and every step's
    # state)
    p_plant, xk, ys = Ps[: len(PLANT_PARAMS) * n], xs, []
    for k in range(chunk):
        xk, yk = unit(xk, ts[k], p_plant)
        ys.append(yk)
    X, Y = xk, ca.horzcat(*ys)
    slow = loop.slow_log(ts[0], xs[:n], xs[n : 2 * n], xs[2 * n :], Ps)
    chunk_fn = ca.Function("chunk", [xs, ts, Ps], [X, Y, slow])
    outer = chunk_fn.mapaccum("outer", units // chunk)
    compiler = c_compiler()
    use_jit = sim.jit == "on" or (sim.jit == "auto" and compiler is not None)
    if sim.jit == "on" and compiler is None:
        raise InputError(
            setup.scenario.path, "simulation.jit", "jit = 'on' but no C compiler was found"
        )
    build = time.perf_counter() - t0
    t1 = time.perf_counter()
    if use_jit:
        xs, ts, Ps = (
            ca.MX.sym("x", unit.size1_in(0)),
            ca.MX.sym("t", 1, units),
            ca.MX.sym("P", loop.np_),
        )
        fn = ca.Function(
            "sim_" + controller.replace("-", "_"),
            [xs, ts, Ps],
            list(outer(xs, ts, Ps)),
            {
                "jit": True,
                "compiler": "shell",
                "jit_options": {"flags": JIT_FLAGS, "verbose": False},
            },
        )
    else:
        fn = outer
    compile_time = time.perf_counter() - t1
    tgrid = np.arange(units) * (K * sim.step_s)
    t_log = np.arange(units * K) * sim.step_s
    t_slow = tgrid[::chunk]
    return Compiled(
        controller,
        fn,
        tgrid,
        t_log,
        t_slow,
        use_jit,
        compiler if use_jit else None,
        build,
        compile_time,
        loop,
        sim,
    )


# ------------------------------------------------------------------------------------------------
# Runs, metrics, results.


def initial_state(setup: Setup, controller: str, sim: SimulationSpec | None = None) -> np.ndarray:
    sim = sim or setup.experiment.simulation
    z0 = (
        control.pack_weights(setup.pretrained.V0, setup.pretrained.W0)
        if controller == "sfc-nn"
        else np.zeros(0)
    )
    return np.concatenate([sim.q0, sim.dq0, z0])


def parameter_vector(setup: Setup, plant: PlantSpec | None = None) -> np.ndarray:
    """P = [plant parameters (PLANT_PARAMS blocks); vec V_ref; vec W_ref]."""
    return np.concatenate(
        [
            setup.plant_vector(plant),
            control.pack_weights(setup.pretrained.V_ref, setup.pretrained.W_ref),
        ]
    )


@dataclass
class Run:
    """Signals of one simulated controller (SI units, rad); arrays are (n, samples)."""

    controller: str
    t: np.ndarray  #: log times (s), every step
    e: np.ndarray  #: q~ (rad)
    de: np.ndarray  #: dq~ (rad/s)
    tau_cmd: np.ndarray  #: commanded torque (N m)
    tau: np.ndarray  #: applied torque after saturation (N m)
    t_slow: np.ndarray  #: times of the slow log (s)
    omega_nn: np.ndarray  #: omega(t) of eq. (52) at t_slow (N m), zeros unless sfc-nn
    omega_total: np.ndarray  #: omega_nn + plant Coulomb friction - eta at t_slow (N m)
    norm_V: np.ndarray  #: |V^|_F at t_slow
    norm_W: np.ndarray  #: |W^|_F at t_slow
    x_final: np.ndarray
    wall_time_s: float


def _simulate(
    compiled: Compiled, setup: Setup, plant: PlantSpec | None = None, q0_shift: float = 0.0
) -> Run:
    sim = compiled.sim
    n = setup.n
    P = parameter_vector(setup, plant)
    x0 = initial_state(setup, compiled.controller, sim)
    x0[0] += q0_shift
    t0 = time.perf_counter()
    X, Y, S = compiled.run(x0, P)
    wall = time.perf_counter() - t0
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


def _rms(x: np.ndarray, mask: np.ndarray | None = None) -> list[float]:
    x = x if mask is None else x[:, mask]
    return np.sqrt(np.mean(x**2, axis=1)).tolist()


def convergence(run: Run, sim: SimulationSpec) -> dict:
    """Finite-horizon convergence check (empirical): does |q~_i| enter the band and stay there, and
    do the weight norms stop growing? Reported, not assumed; a finite run cannot show asymptotic
    limits."""
    band = sim.convergence_band
    joints = []
    for i in range(run.e.shape[0]):
        out = np.abs(run.e[i]) > band[i]
        if not out.any():
            enter = 0.0
        elif out[-1]:
            enter = None
        else:
            enter = float(run.t[np.nonzero(out)[0][-1] + 1])
        st = run.t >= sim.steady_from_s
        last = run.t >= sim.horizon_s - 1.0
        first = st & (run.t < sim.steady_from_s + 1.0)
        trend = float(
            np.sqrt(np.mean(run.e[i, last] ** 2))
            / max(np.sqrt(np.mean(run.e[i, first] ** 2)), 1e-300)
        )
        verdict = (
            "in band from {:.3f} s (before the steady window)".format(enter)
            if enter is not None and enter <= sim.steady_from_s
            else "in band only from {:.3f} s (after the steady window starts)".format(enter)
            if enter is not None
            else "not in band at the end of the run"
        )
        joints.append(
            {
                "band_deg": math.degrees(band[i]),
                "stays_in_band_from_s": enter,
                "converged": enter is not None and enter <= sim.steady_from_s,
                "rms_last_second_over_rms_first_steady_second": trend,
                "verdict": verdict,
            }
        )
    out = {
        "joints": joints,
        "converged": all(j["converged"] for j in joints),
        "definition": (
            "converged: |q~_i(t)| <= band_i for every logged t >= some t* <= steady_from_s; "
            "finite-horizon, empirical"
        ),
    }
    if run.controller == "sfc-nn":
        finite = bool(np.all(np.isfinite(run.x_final)))
        k = max(1, int(round(len(run.t_slow) * 0.2)))
        drift = {}
        for name, v in (("V", run.norm_V), ("W", run.norm_W)):
            span = run.t_slow[-1] - run.t_slow[-k]
            drift[name] = float(abs(v[-1] - v[-k]) / max(abs(v[-1]), 1e-300) / max(span, 1e-300))
        bounded = finite and max(drift.values()) < 0.01
        out["weights"] = {
            "finite": finite,
            "relative_drift_per_s_last_20pct": drift,
            "settled": bounded,
            "definition": "settled: relative change of |V^|_F and |W^|_F over the last 20 % of "
            "the run below 1 %/s (finite horizon, empirical)",
        }
    return out


def metrics(run: Run, setup: Setup, sim: SimulationSpec) -> dict:
    """Per-joint metrics (degrees for errors, N m for torques, s for times)."""
    pl = setup.experiment.plant
    st = run.t >= sim.steady_from_s
    h = sim.step_s
    sat = (
        (np.abs(run.tau_cmd) > pl.effort_limit[:, None])
        if pl.saturation
        else np.zeros_like(run.tau_cmd, bool)
    )
    m = {
        "rms_deg": {
            "total": np.degrees(_rms(run.e)).tolist(),
            "steady": np.degrees(_rms(run.e, st)).tolist(),
        },
        "max_abs_error_steady_deg": np.degrees(np.max(np.abs(run.e[:, st]), axis=1)).tolist(),
        "max_abs_tau_N_m": np.max(np.abs(run.tau), axis=1).tolist(),
        "max_abs_tau_commanded_N_m": np.max(np.abs(run.tau_cmd), axis=1).tolist(),
        "saturation_time_s": (sat.sum(axis=1) * h).tolist(),
        "convergence": convergence(run, sim),
        "wall_time_s": run.wall_time_s,
    }
    if run.controller == "sfc-nn":
        m["weight_norms"] = {
            "t_s": run.t_slow[:: max(1, len(run.t_slow) // 200)].tolist(),
            "V_fro": run.norm_V[:: max(1, len(run.t_slow) // 200)].tolist(),
            "W_fro": run.norm_W[:: max(1, len(run.t_slow) // 200)].tolist(),
            "V_initial": float(run.norm_V[0]),
            "V_final": float(run.norm_V[-1]),
            "W_initial": float(run.norm_W[0]),
            "W_final": float(run.norm_W[-1]),
            "V_max": float(run.norm_V.max()),
            "W_max": float(run.norm_W.max()),
        }
    return m


def k_omega_empirical(run: Run, setup: Setup, sim: SimulationSpec) -> dict:
    """Empirical (simulation, NOT a bound) estimate of k_omega of eq. (52).

    omega(t) is the residual of eq. (51) with the reference ("ideal") weights taken as the offline
    fit (V_ref, W_ref): omega = tau_d - W^T s^ - W~^T (s^ - s^' V^T x_d) - W^T s^' V~^T x_d,
    evaluated along the simulated run (tau_d of the plant). Since the proof uses r^T omega <= |r|_1
    |omega|_inf, the estimate is the sampled sup_t |omega(t)|_inf. "with_friction" adds the plant's
    Coulomb friction and minus eta (the paper folds Coulomb friction into the uncertainty that Delta
    sign(r) must dominate)."""
    st = run.t_slow >= sim.steady_from_s
    lam = float(np.min(setup.experiment.controllers.sfc_nn.delta))

    def sup(w: np.ndarray, mask=None) -> float:
        w = w if mask is None else w[:, mask]
        return float(np.max(np.abs(w)))

    est = {
        "definition": (
            "sampled sup over the run of |omega(t)|_inf, omega of eq. (52) with the offline-fit "
            "weights as the ideal weights; empirical, from simulation, not a bound"
        ),
        "samples": int(len(run.t_slow)),
        "sample_period_s": float(run.t_slow[1] - run.t_slow[0]),
        "nn_only_N_m": sup(run.omega_nn),
        "nn_only_steady_N_m": sup(run.omega_nn, st),
        "with_friction_N_m": sup(run.omega_total),
        "with_friction_steady_N_m": sup(run.omega_total, st),
        "per_joint_nn_only_N_m": np.max(np.abs(run.omega_nn), axis=1).tolist(),
        "per_joint_with_friction_N_m": np.max(np.abs(run.omega_total), axis=1).tolist(),
        "lambda_min_delta_N_m": lam,
    }
    est["delta_dominates_nn_only"] = est["nn_only_N_m"] <= lam
    est["delta_dominates_with_friction"] = est["with_friction_N_m"] <= lam
    return est


@dataclass
class SimulationResult:
    """Outcome of :func:`run_scenario`; ``to_dict()`` is the JSON record (schema sfc-verify/sim/1)."""

    scenario: str
    runs: dict[str, Run]
    metrics: dict[str, dict]
    integration: dict
    pretrain: dict
    k_omega: dict | None
    plots: list[str] = field(default_factory=list)

    def to_dict(self) -> dict:
        return {
            "schema": SCHEMA,
            "scenario": self.scenario,
            "integration": self.integration,
            "controllers": self.metrics,
            "pretrain": self.pretrain,
            "k_omega_empirical": self.k_omega,
            "plots": self.plots,
        }


def sensitivity(compiled: Compiled, setup: Setup, runs: int, delta_rad: float = 1e-9) -> dict:
    """Spread of the RMS figures over the nominal run and runs with q_1(0) shifted by k * delta_rad,
    k = 1..runs (empirical).

    A closed loop whose RMS changes by more than round-off under a 1e-9 rad shift is sensitive
    (chaotic on this horizon): its single-run RMS figures are then one sample of a distribution."""
    sim = compiled.sim
    st = compiled.t_log >= sim.steady_from_s
    tot, ss = [], []
    for k in range(0, runs + 1):
        r = _simulate(compiled, setup, q0_shift=k * delta_rad)
        tot.append(np.degrees(_rms(r.e)))
        ss.append(np.degrees(_rms(r.e, st)))
    tot, ss = np.array(tot), np.array(ss)
    return {
        "perturbation": f"q_1(0) + k * {delta_rad:g} rad, k = 0..{runs}",
        "runs": runs + 1,
        "total_min": tot.min(0).tolist(),
        "total_max": tot.max(0).tolist(),
        "steady_min": ss.min(0).tolist(),
        "steady_max": ss.max(0).tolist(),
    }


def integration_record(setup: Setup, sim: SimulationSpec, compiled: Sequence[Compiled]) -> dict:
    return {
        "method": sim.integrator,
        "fixed_step_s": sim.step_s,
        "steps": sim.steps,
        "horizon_s": sim.horizon_s,
        "sign": "exact (sgn(0) = 0)",
        "controller": (
            "continuous"
            if sim.controller_rate_hz is None
            else f"discrete {sim.controller_rate_hz:g} Hz, zero-order hold, rectangular-rule weights"
        ),
        "controller_arithmetic": "float32 (emulated by rounding)"
        if sim.controller_float32
        else "float64",
        "jit": bool(compiled and compiled[0].jit),
        "compiler": compiled[0].compiler if compiled else None,
        "jit_setting": sim.jit,
        "jit_flags": JIT_FLAGS if compiled and compiled[0].jit else None,
        "unrolled_with": "casadi mapaccum over chunks, each an explicit chain of step calls",
        "build_time_s": {c.controller: c.build_time_s for c in compiled},
        "compile_time_s": {c.controller: c.compile_time_s for c in compiled},
        "casadi_version": ca.__version__,
    }


def run_scenario(
    scenario: Scenario | str | Path | None = None,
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
        raise ValueError(
            f"steady_from_s = {sim.steady_from_s:g} must lie in [0, horizon_s = {sim.horizon_s:g})"
        )
    comps = [compile_simulation(setup, c, sim) for c in controllers]
    runs = {c.controller: _simulate(c, setup) for c in comps}
    mets = {name: metrics(r, setup, sim) for name, r in runs.items()}
    if sensitivity_runs > 0:
        for c in comps:
            mets[c.controller]["rms_deg_spread"] = sensitivity(c, setup, sensitivity_runs)
    kom = k_omega_empirical(runs["sfc-nn"], setup, sim) if "sfc-nn" in runs else None
    res = SimulationResult(
        setup.scenario.name,
        runs,
        mets,
        integration_record(setup, sim, comps),
        setup.pretrained.to_dict(),
        kom,
    )
    if plot_dir is not None:
        from sfc_verify.sim_plots import plot_result

        res.plots = [str(p) for p in plot_result(res, plot_dir)]
    return res
