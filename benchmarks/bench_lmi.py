"""Speed of the LMI phase of ``sfc-verify certify`` (the bundled default scenario, SFC+FF).
Run: PYTHONPATH=. python benchmarks/bench_lmi.py [--repeats K]

The attempts certify makes there: the 6 (c_out, alpha) of the grid (all infeasible) and the
fallback's Coulomb bound x 0.75 and x 0.5, on the same 52 trajectory samples. Measured in one
process, alternating K times:
  * baseline: a problem built per attempt, canonicalised with the parameter values as constants
    (cvxpy's ignore_dpp: the work the code did before the problem was built once);
  * built per attempt (:func:`solve_lmi`), canonicalised as a parametric (DPP) problem each time;
  * re-solved: one :class:`LmiSolver` (built and canonicalised on the first attempt, then only the
    Parameters change).
Prints the totals of construction, canonicalisation (cvxpy's compilation_time), Clarabel's
solve_time and wall, the ratio baseline / re-solved, and whether statuses and P of the
baseline and the re-solved agree (round-off: they may differ at about 1e-8).
Asserts nothing (speed is not a unit test).
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable

import cvxpy as cp
import numpy as np

from sfc_verify.certificate.dynamics import build_error_dynamics
from sfc_verify.certificate.lmi import LinearSample, LmiSolution, LmiSolver, solve_lmi
from sfc_verify.certificate.stage import CertifyOptions, _scale, choose_samples, linear_samples
from sfc_verify.scenario.load import load_scenario

Solve = Callable[[np.ndarray, float, float], LmiSolution]
PHASES: list[dict[str, float]] = []  #: one row per cvxpy solve, filled by the patched solve
IGNORE_DPP = [False]  #: the patched solve canonicalises Parameters as constants when True


def _record_phases() -> None:
    """Wrap cvxpy's Problem.solve to record its canonicalisation and Clarabel times (s)."""
    original = cp.Problem.solve

    def solve(self: cp.Problem, *args: object, **kwargs: object) -> object:
        t0 = time.perf_counter()
        out = original(self, *args, ignore_dpp=IGNORE_DPP[0], **kwargs)
        st = self.solver_stats
        PHASES.append(
            {
                "call": time.perf_counter() - t0,
                "canon": float(getattr(self, "compilation_time", None) or 0.0),
                "clarabel": float(st.solve_time or 0.0) if st is not None else 0.0,
            }
        )
        return out

    cp.Problem.solve = solve  # type: ignore[method-assign]


def attempts() -> tuple[list[LinearSample], np.ndarray, list[tuple[np.ndarray, float, float]]]:
    """The samples, the scale and the (Coulomb bound N m, alpha 1/s, c_out) certify tries."""
    sc = load_scenario(None, None, None)
    dyn = build_error_dynamics(sc, "sfc-ff")
    opt = CertifyOptions()
    fine = linear_samples(dyn, np.linspace(0.0, float(sc.simulation.horizon_s), opt.grid))
    samples = choose_samples(fine, opt.lmi_uniform, opt.lmi_worst)
    F = dyn.coulomb_max_N_m()
    grid = [(F, a, c) for c in opt.c_outs for a in opt.alphas]
    fallback = [(F * f, opt.alphas[0], opt.c_outs[-1]) for f in (0.75, 0.5)]
    return samples, _scale(dyn.n), grid + fallback


def run(
    label: str, solve: Solve, todo: list[tuple[np.ndarray, float, float]]
) -> tuple[list[LmiSolution], float]:
    """Each attempt through ``solve``: prints its phases (s); the solutions and the wall (s)."""
    out, tot = [], {"build": 0.0, "canon": 0.0, "clarabel": 0.0, "wall": 0.0}
    for F, alpha, c_out in todo:
        t0 = time.perf_counter()
        sol = solve(F, alpha, c_out)
        wall = time.perf_counter() - t0
        ph = PHASES[-1]
        row = {"build": wall - ph["call"], "canon": ph["canon"], "clarabel": ph["clarabel"]}
        row["wall"] = wall
        for k in tot:
            tot[k] += row[k]
        out.append(sol)
    print(
        f"{label}: wall {tot['wall']:.2f} s = construction {tot['build']:.2f} s + canonicalisation "
        f"{tot['canon']:.2f} s + Clarabel {tot['clarabel']:.2f} s + rest "
        f"{tot['wall'] - tot['build'] - tot['canon'] - tot['clarabel']:.2f} s"
    )
    return out, tot["wall"]


def main(repeats: int) -> None:
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} before")
    _record_phases()
    samples, scale, todo = attempts()
    base_t, dpp_t, new_t = [], [], []

    def per_attempt(F: np.ndarray, alpha: float, c_out: float) -> LmiSolution:
        return solve_lmi(samples, F, alpha, c_out, scale)

    for _ in range(repeats):
        IGNORE_DPP[0] = True
        base, tb = run("baseline, constants, built per attempt", per_attempt, todo)
        IGNORE_DPP[0] = False
        _, td = run("DPP, built per attempt               ", per_attempt, todo)
        new, tn = run(
            "DPP, built once and re-solved        ", LmiSolver(samples, scale).solve, todo
        )
        base_t.append(tb)
        dpp_t.append(td)
        new_t.append(tn)
    print(
        f"best: baseline {min(base_t):.2f} s, DPP per attempt {min(dpp_t):.2f} s, re-solved "
        f"{min(new_t):.2f} s; baseline / re-solved {min(base_t) / min(new_t):.1f}x"
    )
    same = [a.status == b.status for a, b in zip(base, new, strict=True)]
    dP = [
        float(np.max(np.abs(a.P - b.P)) / np.max(np.abs(a.P)))
        for a, b in zip(base, new, strict=True)
        if a.P is not None and b.P is not None
    ]
    print(
        f"statuses equal: {same}; max relative P difference (feasible ones): "
        f"{max(dP, default=0):.1e}"
    )
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=1)
    main(ap.parse_args().repeats)
