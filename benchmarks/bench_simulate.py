"""Speed of the closed-loop simulation (issues 6 and 24). Run: PYTHONPATH=. python
benchmarks/bench_simulate.py [--quick] [--arms] [--arms-only]

``--arms`` (issue 24), per arm (the bundled 2-DOF default and init scenarios of example-robot-data's
xArm7, UR5, Panda and TIAGo's arm): the integrator and step, the steps, each controller's kernel
build (graph + C) and compile time, the cost per step of each compiled loop (best of 3 runs)
and its ratio to Pinocchio's own ``pinocchio.aba`` for that arm (called from Python: includes the
~1 us call overhead), and the wall time of ``sfc-verify simulate`` cold (empty cache folder) and
warm as ratios to ``sfc-verify model --urdf`` of the same arm, all measured in this run.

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

import json
import os
import subprocess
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
    print(
        "setup (scenario; CasADi models and NN weights are built on first use): "
        f"{time.perf_counter() - t0:.2f} s"
    )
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


ARMS = {  # name: (URDF relative to example-robot-data's robots/, locks, tip)
    "xarm7": ("xarm_description/urdf/xarm7.urdf", {}, None),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", {}, None),
    "panda": (
        "panda_description/urdf/panda.urdf",
        {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0},
        None,
    ),
    "tiago_arm": ("tiago_description/robots/tiago.urdf", {"torso_lift_joint": 0.15}, "arm_7_link"),
}


def _cli(args: list[str], cache: str) -> tuple[float, str]:
    """(wall time (s), standard output) of ``sfc-verify args`` in a subprocess with the cache
    folder ``cache``."""
    env = dict(os.environ, SFC_VERIFY_CACHE_DIR=cache)
    w = time.perf_counter()
    out = subprocess.run(
        [sys.executable, "-m", "sfc_verify", *args],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    if out.returncode not in (0, 1):  # 1: a verdict (not converged), not a failure
        raise RuntimeError(f"sfc-verify {' '.join(args)} exited {out.returncode}")
    return time.perf_counter() - w, out.stdout


def _aba_us(urdf: Path | None, locks: dict, tip: str | None) -> float:
    """Pinocchio's aba on the arm of ``urdf`` (None: the bundled 2-DOF), microseconds per call."""
    import pinocchio as pin

    from sfc_verify.resources import resolve_urdf
    from sfc_verify.robot.model import RobotModel

    robot = RobotModel.from_urdf(urdf or resolve_urdf("cicese_2dof"), locks or None, tip)
    model, data = robot.model, robot.data
    rng = np.random.default_rng(0)
    qs = [pin.randomConfiguration(model) for _ in range(100)]
    vs = [rng.uniform(-1, 1, model.nv) for _ in range(100)]
    times = []
    for _ in range(7):  # best of 7 batches of 1000 calls (the machine is shared)
        w = time.perf_counter()
        for _ in range(10):
            for q, v in zip(qs, vs, strict=True):
                pin.aba(model, data, q, v, v)
        times.append((time.perf_counter() - w) / 1000 * 1e6)
    return min(times)


def arms(quick: bool = False) -> None:
    """The per-arm table of the module docstring."""
    import tempfile

    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
    import robot_corpus

    from sfc_verify.simulation.cache import Cache

    tmp = Path(tempfile.mkdtemp(prefix="bench-sim-"))
    rows: list[tuple[str, Path | None, Path | None, dict, str | None]] = [
        ("2-DOF default", None, None, {}, None)
    ]
    for name, (rel, locks, tip) in list(ARMS.items())[: 1 if quick else None]:
        urdf = robot_corpus.robots_dir() / rel
        scen = tmp / f"{name}.toml"
        arm = [a for k, v in locks.items() for a in ("--lock", f"{k}={v}")]
        arm += ["--tip", tip] if tip else []
        _cli(["init", "--urdf", str(urdf), *arm, "--out", str(scen)], str(tmp / "c0"))
        print(f"{name}: init scenario {scen}")
        rows.append((name, urdf, scen, locks, tip))
    for name, urdf, scen, locks, tip in rows:
        cache = tempfile.mkdtemp(dir=tmp, prefix="cache-")
        lock_args = [a for k, v in locks.items() for a in ("--lock", f"{k}={v}")]
        lock_args += ["--tip", tip] if tip else []
        model_args = ["model", *(["--urdf", str(urdf), *lock_args] if urdf else [])]
        sim_args = ["simulate", *(["--scenario", str(scen)] if scen else [])]
        t_model = _cli(model_args, cache)[0]
        t_cold, cold_json = _cli([*sim_args, "--json"], cache)
        t_warm = _cli(sim_args, cache)[0]
        integ = json.loads(cold_json)["integration"]
        setup = load_setup(scen, cache=Cache(Path(cache)))
        sim = setup.experiment.simulation
        print(
            f"{name}: n = {setup.n}, {sim.integrator} at {sim.step_s * 1e3:g} ms, {sim.steps} "
            f"steps; model {t_model:.2f} s; simulate cold {t_cold:.1f} s "
            f"({t_cold / t_model:.0f}x model), warm {t_warm:.1f} s ({t_warm / t_model:.1f}x)"
        )
        aba = _aba_us(urdf, locks, tip)
        for ctrl in ("pd-ff", "sfc-ff", "sfc-nn"):
            c = compile_simulation(setup, ctrl)  # from the cache of the cold run
            x0 = initial_state(setup, ctrl)
            P = parameter_vector(setup, controller=ctrl)
            wall, _ = best(lambda c=c, x0=x0, P=P: c.run(x0, P), 3)
            per = wall / sim.steps * 1e6
            print(
                f"  {ctrl}: build {integ['build_time_s'][ctrl]:.2f} s, compile "
                f"{integ['compile_time_s'][ctrl]:.2f} s "
                f"({c.compiler}); {per:.2f} us/step = {per / aba:.1f}x pinocchio.aba "
                f"({aba:.2f} us)"
            )


if __name__ == "__main__":
    if "--arms-only" not in sys.argv:
        main(quick="--quick" in sys.argv)
    if "--arms" in sys.argv or "--arms-only" in sys.argv:
        arms(quick="--quick" in sys.argv)
