"""Compact CasADi dynamics of an arm with per-body inertial scales: O(n) RNEA instead of the
Christoffel symbols.

:mod:`sfc_verify.robot.casadi_dynamics` builds C(q, dq) from the n^3 Christoffel symbols (exact and
needed by the bounds), and the simulator's parametric plant sums one such model per body; for a
6-7-DOF arm that expands into megabytes of generated C. The closed loop needs much less:

    tau = M(q) ddq + C(q, dq) dq + g(q)  = RNEA(q, dq, ddq)            (N m),
    C(q, dq) dq + g(q)                   = RNEA(q, dq, 0),
    M(q)                                 = d RNEA(q, 0, ddq) / d ddq     (exact: linear in ddq),

with every body's mass, first moment and inertia multiplied by s_b (the plant's ``mass_scale``;
tau is linear in the inertial parameters, so this is the same plant as the sum over bodies).
Units as in :mod:`sfc_verify.robot.model` (rad, rad/s, rad/s^2, N m, kg m^2).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from sfc_verify.robot.rnea import rnea
from sfc_verify.robot.tree import KinematicTree


def _col(xs: list) -> ca.SX:
    return ca.vertcat(*[ca.SX(x) if isinstance(x, float) else x for x in xs])


@dataclass(frozen=True)
class ScaledDynamics:
    """SX Functions of one arm with per-body scales ``s`` (n entries, 1 = the URDF).

    ``inverse_dynamics(q, dq, ddq, s)`` -> tau (n), no friction;
    ``mass_matrix(q, s)`` -> M (n x n, symmetric by construction).
    """

    n: int
    inverse_dynamics: ca.Function
    mass_matrix: ca.Function


def build_scaled_dynamics(tree: KinematicTree) -> ScaledDynamics:
    """The Functions of :class:`ScaledDynamics` for ``tree``."""
    n = tree.n
    q, dq, ddq, s = (ca.SX.sym(name, n) for name in ("q", "dq", "ddq", "s"))
    scale = [s[i] for i in range(n)]

    def tau(qq: ca.SX, vv: list, aa: list, gravity: bool) -> ca.SX:
        return _col(
            rnea(tree, [qq[i] for i in range(n)], vv, aa, ca.sin, ca.cos, float, gravity, scale)
        )

    id_expr = tau(q, [dq[i] for i in range(n)], [ddq[i] for i in range(n)], True)
    J = ca.jacobian(tau(q, [0.0] * n, [ddq[i] for i in range(n)], False), ddq)
    M = ca.triu(J) + ca.triu(J, False).T
    return ScaledDynamics(
        n=n,
        inverse_dynamics=ca.Function(
            "inverse_dynamics", [q, dq, ddq, s], [id_expr], ["q", "dq", "ddq", "s"], ["tau"]
        ),
        mass_matrix=ca.Function("mass_matrix", [q, s], [M], ["q", "s"], ["M"]),
    )
