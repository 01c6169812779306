"""The model layer on every bundled arm: Pinocchio vs CasADi SX vs SymPy vs the notes' closed forms,
and the robot properties (symmetric positive-definite M, dM/dt = C + C^T). Seeded."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from conftest import ARM_NAMES

from sfc_verify.robot.casadi_dynamics import build_casadi_dynamics
from sfc_verify.robot.symbolic import build_symbolic_dynamics

# Table 1 with lc2 = 0.048 m (shared/notes/paper-notes.md, section 1)
L1, LC1, LC2, M1, M2, I1, I2, G0 = 0.45, 0.091, 0.048, 23.902, 3.880, 1.266, 0.093, 9.81


def notes_closed_form(sym=False):
    """M, C, g of the CICESE arm from the notes (theta_1..3), as SymPy (exact) or numeric
    callables."""
    R = (lambda x: sp.Rational(repr(x))) if sym else float
    l1, lc1, lc2, m1, m2, i1, i2, g0 = map(R, (L1, LC1, LC2, M1, M2, I1, I2, G0))
    th1 = m1 * lc1**2 + m2 * (l1**2 + lc2**2) + i1 + i2
    th2 = m2 * l1 * lc2
    th3 = m2 * lc2**2 + i2
    return th1, th2, th3, (m1 * lc1 + m2 * l1) * g0, m2 * lc2 * g0


def states(n, count, seed):
    rng = np.random.default_rng(seed)
    return [
        (rng.uniform(-np.pi, np.pi, n) * 2, rng.normal(0, 3, n), rng.normal(0, 10, n))
        for _ in range(count)
    ]


@pytest.fixture(scope="module")
def casadi_models(arms):
    return {name: build_casadi_dynamics(arm.tree) for name, arm in arms.items()}


def test_cicese_matches_notes_closed_form_to_1e12(cicese):
    th1, th2, th3, ga, gb = notes_closed_form()
    for q, dq, _ in states(2, 50, seed=1):
        c2, s2 = np.cos(q[1]), np.sin(q[1])
        M = np.array([[th1 + 2 * th2 * c2, th3 + th2 * c2], [th3 + th2 * c2, th3]])
        C = th2 * s2 * np.array([[-dq[1], -(dq[0] + dq[1])], [dq[0], 0.0]])
        g = np.array([ga * np.sin(q[0]) + gb * np.sin(q[0] + q[1]), gb * np.sin(q[0] + q[1])])
        np.testing.assert_allclose(cicese.M(q), M, rtol=0, atol=1e-12)
        np.testing.assert_allclose(cicese.C(q, dq), C, rtol=0, atol=1e-12)
        np.testing.assert_allclose(cicese.g(q), g, rtol=0, atol=1e-12)


def test_cicese_authors_hard_coded_model(cicese):
    """The authors' simulation: M = [[2.351 + 0.168 c2, 0.102 + 0.084 c2], [., 0.102]], g = 9.81
    [3.921 .., 0.186 ..] (3 significant digits); lc2 = 0.048 m reproduces every coefficient."""
    th1, th2, th3, ga, gb = notes_closed_form()
    assert (round(th1, 3), round(2 * th2, 3), round(th3, 3), round(th2, 3)) == (
        2.352,
        0.168,
        0.102,
        0.084,
    )
    assert (round(ga / G0, 3), round(gb / G0, 3)) == (3.921, 0.186)


def test_cicese_sympy_equals_notes_exactly(cicese):
    sd = build_symbolic_dynamics(cicese.tree)
    q1, q2 = sd.q
    dq1, dq2 = sd.dq
    th1, th2, th3, ga, gb = notes_closed_form(sym=True)
    M_notes = sp.Matrix(
        [[th1 + 2 * th2 * sp.cos(q2), th3 + th2 * sp.cos(q2)], [th3 + th2 * sp.cos(q2), th3]]
    )
    C_notes = th2 * sp.sin(q2) * sp.Matrix([[-dq2, -(dq1 + dq2)], [dq1, 0]])
    g_notes = sp.Matrix([ga * sp.sin(q1) + gb * sp.sin(q1 + q2), gb * sp.sin(q1 + q2)])
    assert sp.simplify(sd.M - M_notes) == sp.zeros(2, 2)
    assert sp.simplify(sd.C - C_notes) == sp.zeros(2, 2)
    assert sp.simplify(sd.g - g_notes) == sp.zeros(2, 1)


@pytest.mark.parametrize("name", ARM_NAMES)
def test_casadi_agrees_with_pinocchio_to_1e10(arms, casadi_models, name):
    arm, cd = arms[name], casadi_models[name]
    for q, dq, ddq in states(arm.n, 20, seed=2):
        np.testing.assert_allclose(np.array(cd.M(q)), arm.M(q), rtol=0, atol=1e-10)
        np.testing.assert_allclose(np.array(cd.C(q, dq)), arm.C(q, dq), rtol=0, atol=1e-10)
        np.testing.assert_allclose(np.array(cd.g(q)).ravel(), arm.g(q), rtol=0, atol=1e-10)
        chris = np.array(cd.christoffel(q)).reshape(arm.n, arm.n, arm.n, order="F")  # [j, k, i]
        np.testing.assert_allclose(
            np.transpose(chris, (2, 0, 1)), arm.christoffel(q), rtol=0, atol=1e-10
        )
        np.testing.assert_allclose(
            np.array(cd.inverse_dynamics(q, dq, ddq)).ravel(),
            arm.inverse_dynamics(q, dq, ddq),
            rtol=0,
            atol=1e-9,
        )
        tau = arm.inverse_dynamics(q, dq, ddq) + arm.friction(dq)
        fd = np.array(cd.forward_dynamics(q, dq, tau, arm.viscous, arm.coulomb)).ravel()
        np.testing.assert_allclose(fd, ddq, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(arm.forward_dynamics(q, dq, tau), ddq, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("name", [n for n in ARM_NAMES if n != "cicese_2dof"][:1])
def test_sympy_agrees_with_pinocchio_3dof(arms, name):
    arm = arms[name]
    if arm.n > 3:
        pytest.skip("closed forms only for n <= 3")
    sd = build_symbolic_dynamics(arm.tree)
    fM = sp.lambdify([sd.q], sd.M, "numpy")
    fC = sp.lambdify([sd.q, sd.dq], sd.C, "numpy")
    fg = sp.lambdify([sd.q], sd.g, "numpy")
    for q, dq, _ in states(arm.n, 20, seed=3):
        np.testing.assert_allclose(np.array(fM(q), dtype=float), arm.M(q), rtol=0, atol=1e-10)
        np.testing.assert_allclose(
            np.array(fC(q, dq), dtype=float), arm.C(q, dq), rtol=0, atol=1e-10
        )
        np.testing.assert_allclose(
            np.array(fg(q), dtype=float).ravel(), arm.g(q), rtol=0, atol=1e-10
        )


def test_sympy_refuses_large_arms(arms):
    with pytest.raises(ValueError, match="n <= 3"):
        build_symbolic_dynamics(arms["ur5_6dof"].tree)


@pytest.mark.parametrize("name", ARM_NAMES)
def test_M_symmetric_positive_definite(arms, name):
    arm = arms[name]
    for q, _, _ in states(arm.n, 200, seed=4):
        M = arm.M(q)
        np.testing.assert_array_equal(M, M.T)
        assert np.linalg.eigvalsh(M)[0] > 0


@pytest.mark.parametrize("name", ARM_NAMES)
def test_Mdot_equals_C_plus_CT_by_finite_differences(arms, name):
    """Property 3: dM/dt = C + C^T, hence x^T (dM/dt - 2C) x = 0 for every x."""
    arm = arms[name]
    h = 1e-6
    rng = np.random.default_rng(5)
    for q, dq, _ in states(arm.n, 20, seed=5):
        Mdot = (arm.M(q + h * dq) - arm.M(q - h * dq)) / (2 * h)
        C = arm.C(q, dq)
        np.testing.assert_allclose(Mdot, C + C.T, rtol=0, atol=1e-7 * max(1.0, np.abs(Mdot).max()))
        x = rng.normal(size=arm.n)
        assert abs(x @ (Mdot - 2 * C) @ x) < 1e-6 * (1 + np.abs(Mdot).max()) * (x @ x)


@pytest.mark.parametrize("name", ARM_NAMES)
def test_dM_dq_and_christoffel_against_finite_differences(arms, name):
    arm = arms[name]
    h = 1e-6
    for q, _, _ in states(arm.n, 5, seed=6):
        D = arm.dM_dq(q)
        for k in range(arm.n):
            e = np.zeros(arm.n)
            e[k] = h
            np.testing.assert_allclose(
                D[k], (arm.M(q + e) - arm.M(q - e)) / (2 * h), rtol=0, atol=1e-7
            )
        c = arm.christoffel(q)
        for i in range(arm.n):
            for j in range(arm.n):
                for k in range(arm.n):
                    ref = 0.5 * (D[i, k, j] + D[j, k, i] - D[k, i, j])
                    assert abs(c[i, j, k] - ref) < 1e-10
