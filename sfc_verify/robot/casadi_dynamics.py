"""CasADi SX dynamics of an arm, rebuilt from the Pinocchio model's own data.

pip's ``pin`` has no ``pinocchio.casadi``, so the recursive Newton-Euler algorithm of
:mod:`sfc_verify.robot.rnea` is evaluated on SX symbols. From it: M(q) = d tau / d ddq (exact, tau
is linear in ddq), g(q) = tau(q, 0, 0), the Christoffel symbols c_ijk = 1/2 (dM_kj/dq_i + dM_ki/dq_j
- dM_ij/dq_k), C_kj = sum_i c_ijk dq_i, and the forward dynamics ddq = M^-1 (tau - C dq - g - F_v dq
- F_c sgn(dq)). Units as in :mod:`sfc_verify.robot.model`.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from sfc_verify.robot.rnea import rnea
from sfc_verify.robot.tree import KinematicTree


def _col(xs: list) -> ca.SX:
    return ca.vertcat(*[ca.SX(x) if isinstance(x, float) else x for x in xs])


def inverse_dynamics_expr(
    tree: KinematicTree, q: ca.SX, dq: ca.SX, ddq: ca.SX, gravity: bool = True
) -> ca.SX:
    """tau = M(q) ddq + C(q, dq) dq + g(q) as an SX column, for SX columns q, dq, ddq of length
    n."""
    n = tree.n
    return _col(
        rnea(
            tree,
            [q[i] for i in range(n)],
            [dq[i] for i in range(n)],
            [ddq[i] for i in range(n)],
            ca.sin,
            ca.cos,
            float,
            gravity,
        )
    )


def mass_matrix_expr(tree: KinematicTree, q: ca.SX) -> ca.SX:
    """M(q) (n x n SX), symmetric by construction (the upper triangle is mirrored)."""
    n = tree.n
    ddq = ca.SX.sym("ddq", n)
    tau = inverse_dynamics_expr(tree, q, ca.SX.zeros(n), ddq, gravity=False)
    J = ca.jacobian(tau, ddq)
    return ca.triu(J) + ca.triu(J, False).T


def christoffel_exprs(tree: KinematicTree, q: ca.SX, M: ca.SX) -> list[ca.SX]:
    """[c_i for i in 0..n-1], c_i an n x n SX with c_i[j, k] = c_ijk(q)."""
    n = tree.n
    dM = [
        ca.jacobian(M[:, :].reshape((n * n, 1)), q)[:, k].reshape((n, n)) for k in range(n)
    ]  # dM/dq_k
    out = []
    for i in range(n):
        c = ca.SX.zeros(n, n)
        for j in range(n):
            for k in range(n):
                c[j, k] = 0.5 * (dM[i][k, j] + dM[j][k, i] - dM[k][i, j])
        out.append(ca.simplify(c))
    return out


@dataclass(frozen=True)
class CasadiDynamics:
    """SX symbols and Functions of one arm.

    Functions (all take and return DM/SX/MX columns and matrices):
        ``M(q)``, ``C(q, dq)``, ``g(q)``, ``christoffel(q)`` -> n x n^2 matrix [c_0 | c_1 | ...],
        ``inverse_dynamics(q, dq, ddq)`` (no friction), ``forward_dynamics(q, dq, tau, fv, fc)``
        with viscous ``fv`` (N m s/rad) and symmetric Coulomb ``fc`` (N m) vectors, sgn exact
        (sgn(0) = 0).
    """

    n: int
    M: ca.Function
    C: ca.Function
    g: ca.Function
    christoffel: ca.Function
    inverse_dynamics: ca.Function
    forward_dynamics: ca.Function


def build_casadi_dynamics(tree: KinematicTree) -> CasadiDynamics:
    """Build every Function of :class:`CasadiDynamics` for ``tree``."""
    n = tree.n
    q, dq, ddq, tau = (ca.SX.sym(s, n) for s in ("q", "dq", "ddq", "tau"))
    fv, fc = ca.SX.sym("fv", n), ca.SX.sym("fc", n)
    M = mass_matrix_expr(tree, q)
    g = inverse_dynamics_expr(tree, q, ca.SX.zeros(n), ca.SX.zeros(n))
    chris = christoffel_exprs(tree, q, M)
    C = ca.SX.zeros(n, n)
    for i in range(n):
        C += chris[i].T * dq[i]  # C[k, j] += c_ijk dq_i
    rhs = tau - ca.mtimes(C, dq) - g - fv * dq - fc * ca.sign(dq)
    fd = ca.solve(M, rhs)
    return CasadiDynamics(
        n=n,
        M=ca.Function("M", [q], [M], ["q"], ["M"]),
        C=ca.Function("C", [q, dq], [C], ["q", "dq"], ["C"]),
        g=ca.Function("g", [q], [g], ["q"], ["g"]),
        christoffel=ca.Function("christoffel", [q], [ca.horzcat(*chris)], ["q"], ["c"]),
        inverse_dynamics=ca.Function(
            "inverse_dynamics",
            [q, dq, ddq],
            [inverse_dynamics_expr(tree, q, dq, ddq)],
            ["q", "dq", "ddq"],
            ["tau"],
        ),
        forward_dynamics=ca.Function(
            "forward_dynamics", [q, dq, tau, fv, fc], [fd], ["q", "dq", "tau", "fv", "fc"], ["ddq"]
        ),
    )
