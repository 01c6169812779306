"""Q3 and condition (80) derived with SymPy from the term bounds, pinned against the printed (80)."""

from __future__ import annotations

import random

import sympy as sp

from sfc_verify import lyapunov as L


def test_Q3_has_the_papers_structure():
    der = L.derive()
    g = L.gamma
    expected = sp.Matrix([[der.a, -(der.b / g + der.c) / 2], [-(der.b / g + der.c) / 2, der.d / g - der.e]])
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
    """4 gamma^2 det Q3 > 0 iff (80), at random points where (78b) holds."""
    der = L.derive()
    rnd = random.Random(7)
    syms = list(L.SYMBOLS.values())
    checked = 0
    while checked < 200:
        val = {s: sp.Rational(rnd.randint(1, 4000), rnd.randint(1, 40)) for s in syms}
        val[L.n] = rnd.randint(1, 6)
        if (der.d - L.gamma * der.e).subs(val) <= 0:
            continue
        checked += 1
        lhs80 = (L.lam_A - der.rhs_80).subs(val) > 0
        assert (der.det_poly.subs(val) > 0) == lhs80
