"""The LMI of :mod:`sfc_verify.certificate.lmi` built once and re-solved (cvxpy Parameters): the
same problem as with the values written in as constants, and the same results as a problem built
per attempt. A small synthetic loop (one joint, three samples), so each solve takes milliseconds."""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import pytest

from sfc_verify.certificate.lmi import LinearSample, LmiProblem, LmiSolver, solve_lmi

SCALE = np.array([0.02, 0.2])
#: (Coulomb bound N m, alpha 1/s, c_out): the grid of find_lmi, then fallback-like changes
ATTEMPTS = [
    (np.array([2.0]), 10.0, 2.0),
    (np.array([2.0]), 1.0, 2.0),
    (np.array([2.0]), 5.0, 1.5),
    (np.array([1.0]), 10.0, 1.5),
    (np.array([0.0]), 1.0, 2.0),  # no disturbance: the other problem (maximise lambda)
]


def samples(margin_N_m: float = 40.0) -> list[LinearSample]:
    """PD loop q'' = (u) / m with kp = 400 N m/rad, kd = 40 N m s/rad and mass 1..2 kg m^2."""
    out = []
    for k, m in enumerate((1.0, 1.5, 2.0)):
        K = np.array([[-400.0, -40.0]])
        A = np.array([[0.0, 1.0], [K[0, 0] / m, K[0, 1] / m]])
        out.append(LinearSample(0.1 * k, A, np.array([[1.0 / m]]), K, np.array([margin_N_m])))
    return out


def test_the_problem_is_dpp():
    assert LmiProblem(samples(), (0,), SCALE).problem.is_dpp()
    assert LmiProblem(samples(), (), SCALE).problem.is_dpp()


@pytest.mark.parametrize("coulomb, alpha, c_out", ATTEMPTS[:4])
def test_the_solver_data_equal_those_with_constants(coulomb, alpha, c_out):
    """ignore_dpp: cvxpy canonicalises with the parameter values as constants (the construction
    per attempt of before); the data differ by round-off only."""
    p = LmiProblem(samples(), (0,), SCALE)
    p.solve(coulomb, alpha, c_out)
    dpp, _, _ = p.problem.get_problem_data(cp.CLARABEL)
    const, _, _ = p.problem.get_problem_data(cp.CLARABEL, ignore_dpp=True)
    assert str(dpp["dims"]) == str(const["dims"])
    for key in ("A", "b", "c"):
        a, b = (
            np.asarray(d[key].toarray() if hasattr(d[key], "toarray") else d[key])
            for d in (dpp, const)
        )
        assert np.allclose(a, b, rtol=1e-14, atol=1e-12 * np.max(np.abs(b))), key


def test_re_solving_equals_a_problem_per_attempt():
    solver = LmiSolver(samples(), SCALE)
    for coulomb, alpha, c_out in ATTEMPTS:
        again = solver.solve(coulomb, alpha, c_out)
        fresh = solve_lmi(samples(), coulomb, alpha, c_out, SCALE)
        assert (again.status, again.feasible, again.alpha_per_s, again.c_out) == (
            fresh.status,
            fresh.feasible,
            alpha,
            c_out,
        )
        if not again.feasible:  # without disturbance nothing bounds W here: "unbounded"
            assert coulomb[0] == 0 and again.status == "unbounded"
            continue
        assert again.P is not None and fresh.P is not None
        np.testing.assert_allclose(again.P, fresh.P, rtol=1e-9)
        assert again.rho_rad2 == pytest.approx(fresh.rho_rad2, rel=1e-9)


def test_no_torque_margin_is_infeasible_without_a_solve():
    sol = LmiSolver(samples(margin_N_m=0.0), SCALE).solve(np.array([2.0]), 10.0, 2.0)
    assert (sol.feasible, sol.status, sol.P) == (False, "no torque margin", None)


def test_another_set_of_coulomb_joints_is_refused_by_a_problem():
    with pytest.raises(ValueError, match="Coulomb-active"):
        LmiProblem(samples(), (0,), SCALE).solve(np.array([0.0]), 1.0, 2.0)
