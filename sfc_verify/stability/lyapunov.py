"""SymPy derivation of the matrix Q3 of the paper's eq. (72)-(77) and of conditions (78a), (78b),
(80).

The time derivative of the Lyapunov function (55) is bounded (eqs. (64)-(71)) term by term in
x1 = ||tanh(q~)|| and x2 = ||dq~||. Each bound below is one inequality of the proof; their sum is
-gamma [x1 x2] Q3 [x1 x2]^T (plus terms <= 0 that do not enter Q3: the sector term
-dq~^T [Phi(q~,dq~) - Phi(q~,0)] and -(lambda_min{Delta} - k_omega) sum |r_j|).

    -gamma tanh^T Phi(q~,dq~)   <= -gamma lambda_min{A} x1^2 + gamma lambda_max{Z} x1 x2
                                                                        (Props. 7, 8)
    -dq~^T F_v dq~             <= -lambda_min{F_v} x2^2
    -gamma tanh^T F_v dq~       <=  gamma lambda_max{F_v} x1 x2
    -dq~^T h                   <=  k_h1 x2^2 + k_h2 x1 x2                           (10)
    -gamma tanh^T h            <=  gamma k_h1 x1 x2 + gamma k_h2 x1^2               (10)
     gamma tanh^T C^T(q,dq) dq~ <=  gamma k_C1 (||dq_d||_M + x2) x1 x2
                               <=  gamma k_C1 ||dq_d||_M x1 x2 + gamma n k_C1 x2^2
                                                                        (x1 <= sqrt(n) <= n)
     gamma dq~^T sech^2 M dq~    <=  gamma lambda_max{M} x2^2

Q3 = [[a, -(b/gamma + c)/2], [-(b/gamma + c)/2, d/gamma - e]] is then read off the coefficients, and
its positive definiteness is a > 0 (78a), d - gamma e > 0 (78b), det Q3 > 0 (80).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import sympy as sp

#: Symbols, in the paper's notation. Units: N m for A and k_h2 (they multiply tanh); N m s/rad for
#: Z, F_v, k_h1; kg m^2 for lambda{M}, k_C1; rad/s for ||dq_d||_M; gamma in 1/s.
gamma, lam_A, lam_Z, fv_min, fv_max, k_h1, k_h2, k_C1, qd_dot, lam_M_max, n = sp.symbols(
    "gamma lambda_A lambda_Z f_v_min f_v_max k_h1 k_h2 k_C1 qd_dot lambda_M_max n", positive=True
)
x1, x2 = sp.symbols("x1 x2", nonnegative=True)

SYMBOLS = {
    "gamma": gamma,
    "lambda_min_A": lam_A,
    "lambda_max_Z": lam_Z,
    "lambda_min_Fv": fv_min,
    "lambda_max_Fv": fv_max,
    "k_h1": k_h1,
    "k_h2": k_h2,
    "k_C1": k_C1,
    "qd_dot_max": qd_dot,
    "lambda_max_M": lam_M_max,
    "n": n,
}


@dataclass(frozen=True)
class Derivation:
    """The derived bound, Q3, its entries a..e and the three positivity conditions (as ``expr >
    0``)."""

    bound: sp.Expr  # sum of the term bounds, a quadratic form in x1, x2
    Q3: sp.Matrix
    a: sp.Expr
    b: sp.Expr
    c: sp.Expr
    d: sp.Expr
    e: sp.Expr
    cond_78a: sp.Expr  # a > 0
    cond_78b: sp.Expr  # d - gamma e > 0
    cond_80: sp.Expr  # lambda_min{A} - rhs_80 > 0 (when d - gamma e > 0)
    rhs_80: sp.Expr  # the right-hand side of (80), derived
    det_poly: sp.Expr  # 4 gamma (d - gamma e) det-numerator: polynomial in gamma, > 0 <=> (80)


def term_bounds() -> list[sp.Expr]:
    """The right-hand sides of the term-by-term inequalities listed in the module docstring."""
    return [
        -gamma * lam_A * x1**2 + gamma * lam_Z * x1 * x2,
        -fv_min * x2**2,
        gamma * fv_max * x1 * x2,
        k_h1 * x2**2 + k_h2 * x1 * x2,
        gamma * k_h1 * x1 * x2 + gamma * k_h2 * x1**2,
        gamma * k_C1 * qd_dot * x1 * x2 + gamma * n * k_C1 * x2**2,
        gamma * lam_M_max * x2**2,
    ]


def quadratic_form(bound: sp.Expr, x1: sp.Symbol, x2: sp.Symbol, gamma: sp.Symbol) -> sp.Matrix:
    """The symmetric Q with ``bound`` = -gamma [x1 x2] Q [x1 x2]^T, read off its coefficients
    (``bound`` must be a quadratic form in x1, x2)."""
    poly = sp.Poly(bound, x1, x2)
    if any(sum(m) != 2 for m in poly.monoms()):
        raise ValueError(f"not a quadratic form in {x1}, {x2}: {bound}")
    q11 = -poly.coeff_monomial(x1**2) / gamma
    q12 = -poly.coeff_monomial(x1 * x2) / (2 * gamma)
    q22 = -poly.coeff_monomial(x2**2) / gamma
    return sp.Matrix([[q11, q12], [q12, q22]]).applyfunc(sp.simplify)


@lru_cache(maxsize=1)
def derive() -> Derivation:
    """Read Q3 off the summed bound and derive its positivity conditions."""
    bound = sp.expand(sum(term_bounds()))
    Q3 = quadratic_form(bound, x1, x2, gamma)
    # The paper's grouping of the entries:
    a = lam_A - k_h2
    b = k_h2
    c = lam_Z + fv_max + k_h1 + k_C1 * qd_dot
    d = fv_min - k_h1
    e = n * k_C1 + lam_M_max
    assert sp.simplify(
        Q3 - sp.Matrix([[a, -(b / gamma + c) / 2], [-(b / gamma + c) / 2, d / gamma - e]])
    ) == sp.zeros(2, 2)
    det = sp.together(Q3.det())
    # det Q3 > 0  <=>  lambda_A > rhs_80, solved for lambda_A (det is affine in lambda_A, slope
    # d/gamma - e > 0).
    slope = sp.diff(det, lam_A)
    rhs_80 = sp.simplify(lam_A - det / slope)
    det_poly = sp.expand(
        sp.simplify(det * 4 * gamma**2)
    )  # = 4 gamma a (d - gamma e) - (b + gamma c)^2
    return Derivation(
        bound=bound,
        Q3=Q3,
        a=a,
        b=b,
        c=c,
        d=d,
        e=e,
        cond_78a=Q3[0, 0],
        cond_78b=sp.expand(Q3[1, 1] * gamma),
        cond_80=sp.simplify(lam_A - rhs_80),
        rhs_80=rhs_80,
        det_poly=det_poly,
    )


def printed_rhs_80() -> sp.Expr:
    """The right-hand side of (80) as printed in the paper (restated in the notes)."""
    a_c = lam_Z + fv_max + k_h1 + k_C1 * qd_dot
    return k_h2 + (k_h2 + gamma * a_c) ** 2 / (
        4 * gamma * (fv_min - gamma * (n * k_C1 + lam_M_max) - k_h1)
    )
