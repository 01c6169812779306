"""Unrolling and compilation of a closed loop over a whole run.

Continuous mode: one fixed-step Runge-Kutta step (RK4 or DOPRI5's 5th-order solution) of
x = [q, dq, vec V, vec W], sign exact (sgn(0) = 0). Discrete mode (the paper's rig): one controller
period, the controller sampled with zero-order hold, the weights integrated by the rectangular rule
(V_{k+1} = V_k + T dV_k), the plant integrated as above between samples; optionally float32
controller arithmetic (:func:`sfc_verify.simulation.control.round_float32`).

One step (or controller period) is a CasADi Function; a chunk of steps is an explicit chain of calls
to it and an outer ``mapaccum`` runs the chunks (only one state per chunk is stored), JIT-compiled
with the system C compiler when one is found (``jit = "auto"``), interpreted otherwise; the choice
is recorded.
"""

from __future__ import annotations

import shutil
import time
from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np

from sfc_verify.errors import InputError
from sfc_verify.simulation import control
from sfc_verify.simulation.integrators import lowrank_rk_step, rk_step
from sfc_verify.simulation.loop import (
    PLANT_PARAMS,
    LoopSymbols,
    closed_loop,
    continuous_rhs,
    exact_sign,
)
from sfc_verify.simulation.setup import Setup
from sfc_verify.simulation.spec import SimulationSpec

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


@dataclass(frozen=True)
class _UnitSymbols:
    """The SX symbols of one unit: state x = [q, dq, z] (z: NN weights), time t (s), parameters
    P."""

    x: ca.SX
    t: ca.SX
    P: ca.SX
    n: int

    @property
    def q(self) -> ca.SX:
        return self.x[: self.n]

    @property
    def dq(self) -> ca.SX:
        return self.x[self.n : 2 * self.n]

    @property
    def z(self) -> ca.SX:
        return self.x[2 * self.n :]

    def function(self, x_next: ca.SX, y: ca.SX) -> ca.Function:
        return ca.Function(
            "unit", [self.x, self.t, self.P], [x_next, y], ["x", "t", "P"], ["x_next", "y"]
        )


def unit_function(
    loop: LoopSymbols, sim: SimulationSpec, hidden: int | None = None
) -> tuple[ca.Function, int]:
    """One step (continuous) or one controller period (discrete): (x, t, p) -> (x_next, Y (ny x K)),
    and K, the number of steps per unit.

    p is the plant block of P only (the reference weights are used by the slow log alone):
    ``mapaccum`` copies its non-accumulated inputs once per step, so a short p saves that copy."""
    n = loop.n
    npl = len(PLANT_PARAMS) * n
    x, t, p = ca.SX.sym("x", 2 * n + loop.nz), ca.SX.sym("t"), ca.SX.sym("p", npl)
    unused = ca.SX.sym("unused", loop.np_ - npl)
    sym = _UnitSymbols(x, t, ca.vertcat(p, unused), n)
    if sim.controller_rate_hz is not None:
        fn, K = _discrete_period(loop, sim, sym)
    elif loop.nn_law is not None and hidden is not None:
        fn, K = _lowrank_step(loop, sim, hidden, sym), 1
    else:
        fn, K = _continuous_step(loop, sim, sym), 1
    P = sym.P
    if ca.depends_on(ca.vertcat(*(ca.vec(o) for o in fn(x, t, P))), unused):
        raise AssertionError("a step depends on the reference weights")
    return ca.Function("unit", [x, t, p], list(fn(x, t, P)), ["x", "t", "p"], ["x_next", "y"]), K


def _lowrank_step(
    loop: LoopSymbols, sim: SimulationSpec, hidden: int, s: _UnitSymbols
) -> ca.Function:
    """SFC+ANN, continuous, float64: the Runge-Kutta step with factored weight stages."""
    xn, tau = lowrank_rk_step(loop, hidden, s.x, s.t, s.P, sim.step_s, sim.integrator)
    xn, y = ca.cse([xn, loop.log(s.t, s.q, s.dq, tau)])
    return s.function(xn, y)


def _continuous_step(loop: LoopSymbols, sim: SimulationSpec, s: _UnitSymbols) -> ca.Function:
    """A continuous controller: one Runge-Kutta step of the whole state."""
    rhs = continuous_rhs(loop)
    P = s.P
    tau, dz = loop.ctrl(s.t, s.q, s.dq, s.z, P)
    y = loop.log(s.t, s.q, s.dq, tau)
    k1 = ca.vertcat(s.dq, loop.accel(s.t, s.q, s.dq, tau, P), dz)
    xn = rk_step(lambda xx, tt: rhs(xx, tt, P), s.x, s.t, sim.step_s, sim.integrator, k1=k1)
    xn, y = ca.cse([xn, y])  # common subexpressions (e.g. x_d at the shared stage times)
    return s.function(xn, y)


def _discrete_period(
    loop: LoopSymbols, sim: SimulationSpec, s: _UnitSymbols
) -> tuple[ca.Function, int]:
    """A sampled controller: tau held over K plant steps (zero-order hold), the weights advanced by
    the rectangular rule at the end of the period."""
    n, h, P = s.n, sim.step_s, s.P
    K = sim.substeps
    period = K * h
    tau, dz = loop.ctrl(s.t, s.q, s.dq, s.z, P)  # sampled at t_k, held over the period

    def plant_rhs(xx: ca.SX, tt: ca.SX) -> ca.SX:
        return ca.vertcat(xx[n:], loop.accel(tt, xx[:n], xx[n:], tau, P))

    ys = []
    xp = ca.vertcat(s.q, s.dq)
    for j in range(K):
        tj = s.t + j * h
        ys.append(loop.log(tj, xp[:n], xp[n:], tau))
        xp = rk_step(plant_rhs, xp, tj, h, sim.integrator)
    rnd = control.round_float32 if sim.controller_float32 else control.identity
    zn = rnd(s.z + period * dz) if loop.nz else s.z
    xn, y = ca.cse([ca.vertcat(xp, zn), ca.horzcat(*ys)])
    return s.function(xn, y), K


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
