"""Fixed-step explicit Runge-Kutta steps: RK4 and the 6-stage 5th-order solution of Dormand-Prince
(DOPRI5), on any CasADi or NumPy state; and the SFC+ANN step that keeps the weight stages factored.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import casadi as ca

from sfc_verify.simulation import control

if TYPE_CHECKING:
    from sfc_verify.simulation.loop import LoopSymbols


# Butcher tableaus (c, A, b) of the fixed-step methods.
TABLEAUS = {
    "rk4": (
        [0.0, 0.5, 0.5, 1.0],
        [[], [0.5], [0.0, 0.5], [0.0, 0.0, 1.0]],
        [1 / 6, 1 / 3, 1 / 3, 1 / 6],
    ),
    "dopri5": (
        [0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0],
        [
            [],
            [1 / 5],
            [3 / 40, 9 / 40],
            [44 / 45, -56 / 15, 32 / 9],
            [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729],
            [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
        ],
        [35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84],
    ),
}


def rk_step(f: Callable, x, t, h: float, method: str, k1=None):
    """One explicit Runge-Kutta step of dx/dt = f(x, t) with the tableau ``method`` (k1 = f(x, t) if
    given)."""
    c, A, b = TABLEAUS[method]
    ks = [] if k1 is None else [k1]
    for i, ci in enumerate(c):
        if i < len(ks):
            continue
        xi = x
        for j, a in enumerate(A[i]):
            if a != 0.0:
                xi = xi + (h * a) * ks[j]
        ks.append(f(xi, t + ci * h))
    out = x
    for bi, k in zip(b, ks, strict=True):
        if bi != 0.0:
            out = out + (h * bi) * k
    return out


def lowrank_rk_step(loop: LoopSymbols, hidden: int, x, t, P, h: float, method: str):
    """One Runge-Kutta step of the SFC+ANN loop with the weight stages kept factored: (x_next,
    tau(t)).

    Same tableau and same equations as :func:`rk_step` on :func:`continuous_rhs`, but the stage
    weights V_i = V + h sum_j a_ij x_d,j u_j^T (eq. 35 is an outer product; W likewise by eq. 36)
    are :class:`control.LowRank`, never formed; only the step's result is. Fewer operations;
    round-off differs."""
    n = loop.n
    c, A, b = TABLEAUS[method]
    V, W = control.unpack_weights(x[2 * n :], n, hidden)
    xp = x[: 2 * n]
    ks: list[Any] = []
    fV: list[tuple[Any, Any]] = []
    fW: list[tuple[Any, Any]] = []
    tau1 = None
    nn_law = loop.nn_law
    if nn_law is None:
        raise ValueError("the factored step needs the SFC+ANN law (float64, continuous)")
    for i, ci in enumerate(c):
        xi = xp
        for j, a in enumerate(A[i]):
            if a != 0.0:
                xi = xi + (h * a) * ks[j]
        Vi = control.LowRank(V, [(h * a, *fV[j]) for j, a in enumerate(A[i]) if a != 0.0])
        Wi = control.LowRank(W, [(h * a, *fW[j]) for j, a in enumerate(A[i]) if a != 0.0])
        ti = t + ci * h
        out = nn_law(ti, xi[:n], xi[n:], Vi, Wi, P)
        tau1 = out.tau if tau1 is None else tau1
        ks.append(ca.vertcat(xi[n:], loop.accel(ti, xi[:n], xi[n:], out.tau, P)))
        fV.append(out.dV_factors)
        fW.append(out.dW_factors)
    for bi, k in zip(b, ks, strict=True):
        if bi != 0.0:
            xp = xp + (h * bi) * k
    for bi, (l, m) in zip(b, fV, strict=True):
        if bi != 0.0:
            V = V + ca.mtimes((h * bi) * l, m.T)
    for bi, (l, m) in zip(b, fW, strict=True):
        if bi != 0.0:
            W = W + ca.mtimes((h * bi) * l, m.T)
    return ca.vertcat(xp, ca.vec(V), ca.vec(W)), tau1
