"""The linearly implicit step for stiff arms: Verwer's two-stage Rosenbrock W-method ROS2.

A wrist of tiny inertia under viscous friction (or a steep controller slope) has a time constant of
~0.1 ms: explicit Runge-Kutta needs h |lambda| < 2.8 there, whatever the accuracy asks for. Those
rates come from terms linear in (q, dq): the plant's viscous friction F_v dq and the slopes of the
applied torque sat(tau(q, dq)). ROS2 treats exactly them implicitly (J. G. Verwer, E. J. Spee,
J. G. Blom, W. Hundsdorfer, "A second-order Rosenbrock method applied to photochemical dispersion
problems", SIAM J. Sci. Comput. 20 (1999) 1456-1480, eqs. 2.1-2.2):

    W = I - gamma h J,        gamma = 1 + 1/sqrt(2),
    W k1 = f(t_n, x_n),
    W k2 = f(t_n + h, x_n + h k1) - 2 k1,
    x_{n+1} = x_n + (3/2) h k1 + (1/2) h k2.

It is L-stable and of order 2 for *any* J (a W-method), so J may keep only the stiff part. For
x = [q, dq, z] (z: the NN weights, explicit) the J used is

    J = [[0, I, 0], [-M^-1 K, -M^-1 D, 0], [0, 0, 0]],
    D = F_v + F_c / max(|dq|, floor) - d sat(tau)/d dq,   K = -d sat(tau)/d q,

at t_n, x_n (N m s/rad, N m/rad), M = M_p(q_n) (kg m^2). The Coulomb secant matters: the sign
terms have zero derivative, and with J holding F_v alone a stuck light joint drifts at a velocity
O(F_c / F_v) whatever h is (the stage-2 sign flip is not damped): PD+FF was 30 deg away from a fine
explicit reference on xArm7 at 1 ms; with the secant 0.8 deg (floor =
``COULOMB_SECANT_FLOOR_RAD_S`` of :mod:`sfc_verify.simulation.loop`). Solving W k = r then needs
one n x n system, A = M + gamma h D + (gamma h)^2 K (the issue's "(M + h D) dq = h (...)"):

    A k_dq = M r_dq - gamma h K r_q,   k_q = r_q + gamma h k_dq,   k_z = r_z.

The right-hand side keeps the exact sign (sgn(0) = 0, as in the explicit steps) with the fixed
step; only J, which a W-method may choose freely, uses the secant.

The step is an MX Function calling three SX Functions (the closed loop's right-hand side, the
Jacobian blocks, the W solve), so the generated C holds the arm's dynamics once, called at both
stages, instead of expanding it per stage.
"""

from __future__ import annotations

import math

import casadi as ca

from sfc_verify.simulation.loop import LoopSymbols

#: gamma of ROS2 (L-stable choice, Verwer et al. 1999)
GAMMA = 1.0 + 1.0 / math.sqrt(2.0)


def stability_function(z: complex) -> complex:
    """R(z) of ROS2 with the exact Jacobian on y' = lambda y, z = h lambda: y_{n+1} = R(z) y_n."""
    g = GAMMA
    w = 1.0 - g * z
    hk1 = z / w
    hk2 = (z * (1.0 + hk1) - 2.0 * hk1) / w
    return 1.0 + 1.5 * hk1 + 0.5 * hk2


def ros2_unit(loop: LoopSymbols, h: float) -> tuple[ca.Function, ca.Function]:
    """(unit, stage): one ROS2 step of ``loop`` with step ``h`` (s) as an MX Function (x, t, p) ->
    (x_next, y = [q~, dq~, tau_cmd] at t_n), p the step's part of P (plant and gains); and the SX
    right-hand side it calls, (x, t, p) -> (dx/dt, M_p, tau_cmd)."""
    if loop.plant is None or loop.damping is None:
        raise ValueError("the Rosenbrock step needs a closed loop built with compact=True")
    n, nz, npl = loop.n, loop.nz, loop.n_step
    # --- SX pieces (each generated once)
    x, t, p = ca.SX.sym("x", 2 * n + nz), ca.SX.sym("t"), ca.SX.sym("p", npl)
    unused = ca.SX.sym("unused", loop.np_ - npl)  # the reference weights: unused by a step
    P = ca.vertcat(p, unused)
    q, dq, z = x[:n], x[n : 2 * n], x[2 * n :]
    tau, dz = loop.ctrl(t, q, dq, z, P)
    M, F = loop.plant(t, q, dq, tau, P)
    xdot = ca.vertcat(dq, ca.solve(M, F), dz)
    stage = ca.Function(
        "ros2_rhs", [x, t, p], [xdot, M, tau], ["x", "t", "p"], ["xdot", "M", "tau"]
    )
    D, K = loop.damping(t, q, dq, z, P)
    if ca.depends_on(ca.vertcat(xdot, ca.vec(M), tau, ca.vec(D), ca.vec(K)), unused):
        raise AssertionError("a step depends on the reference weights")
    jac = ca.Function("ros2_jac", [x, t, p], [D, K], ["x", "t", "p"], ["D", "K"])
    Ms, Ds, Ks = (ca.SX.sym(s, n, n) for s in ("M", "D", "K"))
    r = ca.SX.sym("r", 2 * n + nz)
    gh = GAMMA * h
    A = Ms + gh * Ds + (gh * gh) * Ks
    r_q, r_dq = r[:n], r[n : 2 * n]
    k_dq = ca.solve(A, ca.mtimes(Ms, r_dq) - gh * ca.mtimes(Ks, r_q))
    k = ca.vertcat(r_q + gh * k_dq, k_dq, r[2 * n :])
    wsolve = ca.Function("ros2_solve", [Ms, Ds, Ks, r], [k], ["M", "D", "K", "r"], ["k"])
    # --- the step (MX: calls of the pieces above)
    X, T, Pm = ca.MX.sym("x", 2 * n + nz), ca.MX.sym("t"), ca.MX.sym("p", npl)
    f1, M1, tau1 = stage(X, T, Pm)
    D1, K1 = jac(X, T, Pm)
    k1 = wsolve(M1, D1, K1, f1)
    f2 = stage(X + h * k1, T + h, Pm)[0]
    k2 = wsolve(M1, D1, K1, f2 - 2 * k1)
    x_next = X + (1.5 * h) * k1 + (0.5 * h) * k2
    y = loop.log(T, X[:n], X[n : 2 * n], tau1)
    unit = ca.Function("unit", [X, T, Pm], [x_next, y], ["x", "t", "p"], ["x_next", "y"])
    return unit, stage
