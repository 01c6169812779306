"""Speed of the closed-loop simulation (issue 6). Run: PYTHONPATH=. python
benchmarks/bench_simulate.py [--quick]

Measures, in one process on the same machine:
  * compile time (build + JIT) of the SFC+ANN loop, RK4 and DOPRI5;
  * one 10 s SFC+ANN run at 0.25 ms (40 000 steps), compiled, best of 5 (wall and CPU time);
  * the straightforward NumPy loop of the same equations and method (tests/reference_integrator.py,
    RK4), and the ratio;
  * batch throughput: 100 runs with perturbed plant parameters (mass scale, Coulomb friction),
    serially and with CasADi's map over 2 threads.
Prints numbers and ratios; asserts nothing (speed is not a unit test).
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
import reference_integrator as ref  # noqa: E402

from sfc_verify.simulation.compile import compile_simulation  # noqa: E402
from sfc_verify.simulation.run import initial_state, parameter_vector  # noqa: E402
from sfc_verify.simulation.setup import load_setup  # noqa: E402


def best(f, k=5):
    walls, cpus = [], []
    for _ in range(k):
        w, c = time.perf_counter(), time.process_time()
        f()
        walls.append(time.perf_counter() - w)
        cpus.append(time.process_time() - c)
    return min(walls), min(cpus)


def main(quick: bool = False) -> None:
    print(
        f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} (other processes "
        f"share them)"
    )
    t0 = time.perf_counter()
    setup = load_setup(None)
    print(f"setup (URDF, CasADi model, NN pre-training): {time.perf_counter() - t0:.2f} s")
    x0, P = initial_state(setup, "sfc-nn"), parameter_vector(setup)
    comp = {}
    for method in ("rk4", "dopri5"):
        sim = replace(setup.experiment.simulation, integrator=method)
        c = compile_simulation(setup, "sfc-nn", sim)
        comp[method] = c
        print(
            f"SFC+ANN {method}: build {c.build_time_s:.2f} s, JIT compile {c.compile_time_s:.2f} s "
            f"(jit={c.jit}, {c.compiler})"
        )
    runs = {}
    for method, c in comp.items():
        wall, cpu = best(lambda c=c: c.run(x0, P))
        runs[method] = wall
        print(
            f"one 10 s SFC+ANN run, {method}, 0.25 ms, {c.sim.steps} steps: wall {wall * 1e3:.1f} "
            f"ms, "
            f"CPU {cpu * 1e3:.1f} ms (best of 5); target < 250 ms wall"
        )
    horizon = 1.0 if quick else 10.0
    w = time.perf_counter()
    ref.simulate("sfc-nn", horizon, 2.5e-4, setup.pretrained.V0, setup.pretrained.W0)
    numpy_time = (time.perf_counter() - w) * (10.0 / horizon)
    note = " (1 s run scaled x10)" if quick else ""
    print(
        f"straightforward NumPy loop, same equations, RK4, 40 000 steps: {numpy_time:.2f} s{note}"
    )
    print(
        f"ratio NumPy / compiled RK4: {numpy_time / runs['rk4']:.0f}x (target >= 200x); "
        f"NumPy RK4 / compiled DOPRI5: {numpy_time / runs['dopri5']:.0f}x"
    )
    # batch: 100 perturbed plants
    rng = np.random.default_rng(0)
    n = setup.n
    Ps = []
    for _ in range(100):
        pl = setup.experiment.plant
        pl = replace(
            pl,
            mass_scale=rng.uniform(0.9, 1.1, n),
            coulomb_positive=pl.coulomb_positive * rng.uniform(0.8, 1.2, n),
            coulomb_negative=pl.coulomb_negative * rng.uniform(0.8, 1.2, n),
        )
        Ps.append(parameter_vector(setup, pl))
    c = comp["rk4"]
    w = time.perf_counter()
    for Pk in Ps:
        c.run(x0, Pk)
    serial = time.perf_counter() - w
    print(f"batch of 100 perturbed runs (RK4), serial: {serial:.2f} s, {100 / serial:.1f} runs/s")
    mapped = c.fn.map(100, "thread", 2)
    Pm = np.array(Ps).T
    w = time.perf_counter()
    mapped(np.repeat(x0[:, None], 100, axis=1), np.tile(c.tgrid[None, :], (1, 100)), Pm)
    par = time.perf_counter() - w
    print(
        f"batch of 100 perturbed runs (RK4), casadi map over 2 threads: {par:.2f} s, "
        f"{100 / par:.1f} runs/s"
    )


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
