"""SymPy closed forms of M(q), C(q, dq), g(q) for small arms (n <= 3).

Built by the same recursive Newton-Euler code as the CasADi model (:mod:`sfc_verify.robot.rnea`),
with every number of the arm turned into an exact rational (its shortest decimal form, as written in
the URDF; values below 1e-14 in magnitude, such as cos(pi/2) in a rotation, become 0), then
simplified.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from sfc_verify.robot.rnea import rnea
from sfc_verify.robot.tree import KinematicTree

MAX_DOF = 3


def exact(x: float) -> sp.Expr:
    """Exact rational of a float through its shortest decimal representation; |x| < 1e-14 -> 0."""
    x = float(x)
    return sp.Integer(0) if abs(x) < 1e-14 else sp.Rational(repr(x))


@dataclass(frozen=True)
class SymbolicDynamics:
    """Closed forms in the symbols ``q`` (q1..qn, rad) and ``dq`` (dq1..dqn, rad/s)."""

    q: tuple[sp.Symbol, ...]
    dq: tuple[sp.Symbol, ...]
    M: sp.Matrix
    C: sp.Matrix
    g: sp.Matrix
    christoffel: tuple[sp.Matrix, ...]  # christoffel[i][j, k] = c_ijk


def build_symbolic_dynamics(tree: KinematicTree, simplify: bool = True) -> SymbolicDynamics:
    """Closed-form dynamics of ``tree``; raises ValueError for n > 3 (expression swell)."""
    n = tree.n
    if n > MAX_DOF:
        raise ValueError(
            f"closed forms are built for n <= {MAX_DOF} joints only (this arm has {n})"
        )
    q = sp.symbols(f"q1:{n + 1}", real=True)
    dq = sp.symbols(f"dq1:{n + 1}", real=True)
    ddq = sp.symbols(f"ddq1:{n + 1}", real=True)
    zeros = [sp.Integer(0)] * n
    tau = sp.Matrix(
        [sp.expand(t) for t in rnea(tree, q, zeros, ddq, sp.sin, sp.cos, exact, gravity=False)]
    )
    M = tau.jacobian(ddq)
    g = sp.Matrix([sp.expand(t) for t in rnea(tree, q, zeros, zeros, sp.sin, sp.cos, exact)])
    tidy = (lambda e: sp.trigsimp(sp.expand(e))) if simplify else sp.expand
    M = M.applyfunc(tidy)
    g = g.applyfunc(tidy)
    chris = []
    for i in range(n):
        c = sp.zeros(n, n)
        for j in range(n):
            for k in range(n):
                c[j, k] = tidy(
                    sp.Rational(1, 2)
                    * (sp.diff(M[k, j], q[i]) + sp.diff(M[k, i], q[j]) - sp.diff(M[i, j], q[k]))
                )
        chris.append(c)
    C = sp.zeros(n, n)
    for k in range(n):
        for j in range(n):
            C[k, j] = tidy(sum((chris[i][j, k] * dq[i] for i in range(n)), sp.Integer(0)))
    return SymbolicDynamics(q=tuple(q), dq=tuple(dq), M=M, C=C, g=g, christoffel=tuple(chris))
