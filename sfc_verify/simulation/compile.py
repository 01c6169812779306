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

import functools
import hashlib
import os
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path

import casadi as ca
import numpy as np

from sfc_verify.errors import InputError
from sfc_verify.native import c_compiler
from sfc_verify.simulation import control
from sfc_verify.simulation.cache import GRAPH_LOCK, Cache, KernelInfo, digest
from sfc_verify.simulation.integrators import lowrank_rk_step, rk_step
from sfc_verify.simulation.loop import (
    LoopSymbols,
    closed_loop,
    continuous_rhs,
    exact_sign,
)
from sfc_verify.simulation.rosenbrock import ros2_unit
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

    p is the plant and gain block of P only (the reference weights are used by the slow log
    alone): a short p saves copying the rest into every step."""
    if sim.integrator == "ros2":  # linearly implicit (stiff arms), see rosenbrock.py
        if sim.controller_rate_hz is not None:
            raise ValueError("ros2 integrates a continuous controller only")
        return ros2_unit(loop, sim.step_s)[0], 1
    n = loop.n
    npl = loop.n_step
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


def compact_dynamics(sim: SimulationSpec) -> bool:
    """Whether the kernel uses the compact RNEA dynamics (:mod:`sfc_verify.robot.scaled_dynamics`):
    with ``[simulation] dynamics = "compact"`` (what init writes) or the Rosenbrock step (``ros2``);
    the default "expanded" keeps the paper's scenarios' expressions, and results, bit for bit."""
    return sim.integrator == "ros2" or sim.dynamics == "compact"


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
    build_time_s: float  #: building the CasADi graph (and generating C); 0 on a cache hit
    compile_time_s: float  #: the C compiler; 0 on a cache hit
    sim: SimulationSpec
    cache: KernelInfo | None = None  #: how the compiled kernel was obtained (None: interpreted)

    def run(self, x0: np.ndarray, P: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(X states at chunk ends, Y fast log (3n x steps), S slow log ((n+2) x chunks) at chunk
        starts)."""
        return self.run_many([x0], [P])[0]

    def run_many(
        self, x0s: list[np.ndarray], Ps: list[np.ndarray], threads: int | None = None
    ) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """:meth:`run` for several (x0, P), on ``threads`` threads (default: the machine's cores,
        at most one per run).

        Each run is evaluated through its own CasADi ``FunctionBuffer`` (NumPy memory in and out,
        its own work memory; the evaluation releases the GIL), so the runs are independent and
        their results do not depend on the number of threads."""
        return run_all([(self, x0s, Ps)], threads)[0]


def run_all(
    requests: list[tuple[Compiled, list[np.ndarray], list[np.ndarray]]], threads: int | None = None
) -> list[list[tuple[np.ndarray, np.ndarray, np.ndarray]]]:
    """The runs of several compiled loops ((compiled, x0s, Ps) each) in one pool of ``threads``
    threads (default: the machine's cores), started in the order given (put the longest first);
    results per request, in order. See :meth:`Compiled.run_many`."""
    jobs = [
        [_BufferedCall(c.fn, (x0, c.tgrid, P)) for x0, P in zip(x0s, Ps, strict=True)]
        for c, x0s, Ps in requests
    ]
    flat = [j for js in jobs for j in js]
    threads = max(1, min(len(flat), threads or os.cpu_count() or 1))
    if threads == 1:
        for j in flat:
            j()
    else:
        with ThreadPoolExecutor(threads) as pool:
            list(pool.map(lambda j: j(), flat))
    return [[j.results() for j in js] for js in jobs]  # type: ignore[misc]


class _BufferedCall:
    """One evaluation of a CasADi Function on NumPy arrays through ``Function.buffer()``."""

    def __init__(self, fn: ca.Function, args: tuple[np.ndarray, ...]) -> None:
        self.fn = fn
        self.args = [np.ascontiguousarray(np.asarray(a, dtype=float).ravel()) for a in args]
        for i, a in enumerate(self.args):
            if a.size != fn.numel_in(i):
                raise ValueError(
                    f"input {i} of {fn.name()} has {a.size} entries, not {fn.numel_in(i)}"
                )
        self.outs = [np.zeros(fn.numel_out(i)) for i in range(fn.n_out())]
        self.buf, self.eval = fn.buffer()  # keep the buffer alive while it is used
        for i, a in enumerate(self.args):
            self.buf.set_arg(i, a.data)  # type: ignore[call-arg]
        for i, a in enumerate(self.outs):
            self.buf.set_res(i, a.data)  # type: ignore[call-arg]

    def __call__(self) -> None:
        self.eval()

    def results(self) -> tuple[np.ndarray, ...]:
        return tuple(o.reshape(self.fn.size_out(i), order="F") for i, o in enumerate(self.outs))


def _grid(sim: SimulationSpec) -> tuple[int, int, int]:
    """(steps per unit K, units, units per chunk)."""
    K = 1 if sim.controller_rate_hz is None else sim.substeps
    units = sim.steps // K
    return K, units, _chunk(units, max(1, CHUNK_STEPS // K))


def _outer(
    setup: Setup, controller: str, sim: SimulationSpec, sgn: Callable, compact: bool
) -> ca.Function:
    """The whole run as one CasADi Function (x0, t grid, P) -> (X, Y, S), not compiled."""
    loop = closed_loop(setup, controller, sgn=sgn, float32=sim.controller_float32, compact=compact)
    unit, K = unit_function(loop, sim, setup.experiment.controllers.sfc_nn.hidden)
    K2, units, chunk = _grid(sim)
    if K != K2:
        raise AssertionError("steps per unit disagree")
    xs, ts, Ps = (
        ca.MX.sym("x", unit.size1_in(0)),
        ca.MX.sym("t", 1, chunk),
        ca.MX.sym("P", loop.np_),
    )
    n = loop.n
    # the chunk as an explicit chain of calls (not mapaccum, which would copy p and every step's
    # state)
    p_step, xk, ys = Ps[: loop.n_step], xs, []
    for k in range(chunk):
        xk, yk = unit(xk, ts[k], p_step)
        ys.append(yk)
    X, Y = xk, ca.horzcat(*ys)
    slow = loop.slow_log(ts[0], xs[:n], xs[n : 2 * n], xs[2 * n :], Ps)
    chunk_fn = ca.Function("chunk", [xs, ts, Ps], [X, Y, slow])
    return chunk_fn.mapaccum("outer", units // chunk)


@functools.lru_cache(maxsize=1)
def _graph_sources() -> list[str]:
    """SHA-256 of every source file of the packages that build a kernel's graph (read once per
    process)."""
    from sfc_verify import fuzzy, robot, simulation, trajectory

    return [
        hashlib.sha256(m.read_bytes()).hexdigest()
        for pkg in (simulation, fuzzy, robot, trajectory)
        for m in sorted(Path(str(pkg.__file__)).parent.glob("*.py"))
    ]


def kernel_build_key(
    setup: Setup, controller: str, sim: SimulationSpec, compact: bool | None = None
) -> str | None:
    """Everything the kernel's graph is built from (see :mod:`sfc_verify.simulation.cache`); None
    when an input cannot be keyed (the kernel is then cached by its generated code only).
    ``compact``: as for :func:`compile_simulation` (None: :func:`compact_dynamics`)."""
    nn = setup.experiment.controllers.sfc_nn
    extra = [["compact", True]] if (compact_dynamics(sim) if compact is None else compact) else []
    try:
        return digest(
            "kernel-build",
            *extra,
            controller,
            setup.robot.tree,
            np.asarray(setup.robot.viscous, dtype=float),
            setup.scenario.trajectory,
            replace(setup.sfc, source=""),
            [sim.horizon_s, sim.step_s, sim.steps, sim.integrator, sim.controller_rate_hz],
            sim.controller_float32,
            _grid(sim),
            [nn.hidden, nn.activation, nn.input_layout],
            setup.experiment.plant.saturation,
            _graph_sources(),
        )
    except TypeError:
        return None


def compile_simulation(
    setup: Setup,
    controller: str,
    sim: SimulationSpec | None = None,
    sgn: Callable = exact_sign,
    compact: bool | None = None,
) -> Compiled:
    """The unrolled closed loop of ``controller`` for ``sim`` (default: the scenario's), compiled
    with the system C compiler (through the kernel cache of ``setup``) or interpreted.

    Every gain, plant parameter and the initial state are inputs of the kernel (see
    :func:`sfc_verify.simulation.run.parameter_vector`), so one kernel serves every value; only the
    arm, the trajectory, the fuzzy partitions, the NN structure, the integrator and the step are
    compiled in. ``compact``: the arm's dynamics by the scaled RNEA (None: with ``ros2`` only, see
    :func:`compact_dynamics`; True with an explicit method: e.g. a fine-step reference that compiles
    in seconds)."""
    sim = sim or setup.experiment.simulation
    use_compact = compact_dynamics(sim) if compact is None else compact
    if sim.integrator == "ros2" and not use_compact:
        raise ValueError("ros2 needs the compact dynamics")
    compiler = c_compiler()
    use_jit = sim.jit == "on" or (sim.jit == "auto" and compiler is not None)
    if sim.jit == "on" and compiler is None:
        raise InputError(
            setup.scenario.path, "simulation.jit", "jit = 'on' but no C compiler was found"
        )
    K, units, chunk = _grid(sim)
    name = "sim_" + controller.replace("-", "_")
    info = None

    def make() -> ca.Function:
        outer = _outer(setup, controller, sim, sgn, use_compact)
        xs = ca.MX.sym("x", outer.size1_in(0))
        ts = ca.MX.sym("t", 1, units)
        Ps = ca.MX.sym("P", outer.size1_in(2))
        return ca.Function(name, [xs, ts, Ps], list(outer(xs, ts, Ps)))

    if use_jit:
        assert compiler is not None
        key = kernel_build_key(setup, controller, sim, compact) if sgn is exact_sign else None
        cache = setup.cache if key is not None else Cache(setup.cache.root, enabled=False)
        fn, info = cache.kernel(key or "", name, make, JIT_FLAGS, compiler)
        build, compile_time = info.build_time_s, info.compile_time_s
    else:
        with GRAPH_LOCK:
            t0 = time.perf_counter()
            fn = make()
            build, compile_time = time.perf_counter() - t0, 0.0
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
        sim,
        info,
    )
