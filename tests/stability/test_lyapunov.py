"""Q3 and condition (80) derived with SymPy from the term bounds, pinned against the printed
(80)."""

from __future__ import annotations

import random

import pytest
import sympy as sp

from sfc_verify.stability import lyapunov as L


def test_Q3_has_the_papers_structure():
    der = L.derive()
    g = L.gamma
    expected = sp.Matrix(
        [[der.a, -(der.b / g + der.c) / 2], [-(der.b / g + der.c) / 2, der.d / g - der.e]]
    )
    assert sp.simplify(der.Q3 - expected) == sp.zeros(2, 2)
    assert sp.simplify(der.a - (L.lam_A - L.k_h2)) == 0
    assert sp.simplify(der.c - (L.lam_Z + L.fv_max + L.k_h1 + L.k_C1 * L.qd_dot)) == 0
    assert sp.simplify(der.e - (L.n * L.k_C1 + L.lam_M_max)) == 0


def test_bound_equals_minus_gamma_quadratic_form():
    der = L.derive()
    x = sp.Matrix([L.x1, L.x2])
    assert sp.expand(der.bound + L.gamma * (x.T * der.Q3 * x)[0]) == 0


def test_derived_80_equals_printed_80():
    der = L.derive()
    assert sp.simplify(der.rhs_80 - L.printed_rhs_80()) == 0


def test_det_polynomial_sign_matches_80_where_78b_holds():
    """4 gamma^2 det Q3 > 0 iff (80), in exact rational arithmetic at random points where (78b)
    holds."""
    der = L.derive()
    rnd = random.Random(7)
    excess80 = L.lam_A - der.rhs_80
    agree = {True: 0, False: 0}
    for _ in range(100):
        val = {s: sp.Rational(rnd.randint(1, 4000), rnd.randint(1, 40)) for s in L.SYMBOLS.values()}
        val[L.n] = rnd.randint(1, 6)
        val[L.fv_min] = val[L.k_h1] + sp.Rational(rnd.randint(1, 4000), rnd.randint(1, 40))
        g_max = (der.d / der.e).xreplace(val)
        val[L.gamma] = g_max * sp.Rational(rnd.randint(1, 999), 1000)  # so that (78b) holds
        assert (der.d - L.gamma * der.e).xreplace(val) > 0
        rhs = der.rhs_80.xreplace(val)  # independent of lambda_A
        assert rhs.is_Rational
        val[L.lam_A] = rhs * sp.Rational(
            rnd.choice([rnd.randint(500, 999), rnd.randint(1001, 1500)]), 1000
        )
        holds80 = bool(excess80.xreplace(val) > 0)
        assert bool(der.det_poly.xreplace(val) > 0) == holds80
        agree[holds80] += 1
    assert agree[True] > 0 and agree[False] > 0  # both outcomes were exercised


def test_quadratic_form_reads_q_off_and_rejects_other_degrees():
    import sympy as sp

    from sfc_verify.stability.lyapunov import quadratic_form

    a, b, g = sp.symbols("a b g", positive=True)
    x, y = sp.symbols("x y")
    Q = quadratic_form(-g * (a * x**2 + 3 * x * y + b * y**2), x, y, g)
    assert Q == sp.Matrix([[a, sp.Rational(3, 2)], [sp.Rational(3, 2), b]])
    with pytest.raises(ValueError, match="not a quadratic form"):
        quadratic_form(-g * (x**2 + x), x, y, g)
