"""The closed loop of one controller as CasADi SX Functions: controller, plant, logs.

Plant (eq. 1 plus the experiment's extras), q in rad, tau in N m:
    M_p(q) ddq + C_p(q, dq) dq + g_p(q) + F_v dq + f_c(dq) = sat(tau) + eta(t),
    f_c,i = c+_i if dq_i > 0, -c-_i if dq_i < 0, 0 at dq_i = 0 (asymmetric Coulomb friction),
    sat = clip to +-effort limit (optional), eta_i = A_i sin(2 pi f_i t),
    M_p, C_p, g_p: each body's spatial inertia scaled by ``mass_scale`` (RNEA is linear in the
    inertial parameters, so M_p = sum_b s_b M_b with M_b built from body b alone).
The controllers (:mod:`sfc_verify.simulation.control`) use the URDF model. Continuous mode: state
x = [q, dq, vec V, vec W]; discrete mode (the paper's rig): the controller is sampled at
``controller_rate_hz`` with zero-order hold (:mod:`sfc_verify.simulation.compile`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import cast

import casadi as ca

from sfc_verify.errors import InputError
from sfc_verify.fuzzy.evaluate import phi_casadi
from sfc_verify.simulation import control
from sfc_verify.simulation.setup import Setup
from sfc_verify.simulation.spec import CONTROLLERS

#: Layout of the plant parameter vector (each block has n entries), see PlantSpec.vector().
PLANT_PARAMS = (
    "coulomb_positive",
    "coulomb_negative",
    "viscous",
    "mass_scale",
    "disturbance_amplitude",
    "disturbance_frequency",
    "effort_limit",
)

#: Floor of |dq| (rad/s) in the secant slope F_c / max(|dq|, floor) of the Coulomb friction that
#: the Rosenbrock step's Jacobian holds
#: (:mod:`sfc_verify.simulation.rosenbrock`); chosen on xArm7's init scenario (PD+FF) against a
#: fine explicit reference: 1e-5 and 1e-3 rad/s agreed worse than 1e-2.
COULOMB_SECANT_FLOOR_RAD_S = 1e-2


def exact_sign(x):
    return ca.sign(x)


def tanh_sign(eps: float) -> Callable:
    """sgn regularised as tanh(x / eps) (for adaptive solvers only)."""
    return lambda x: ca.tanh(x / eps)


def _blocks(p, n: int) -> dict:
    return {name: p[i * n : (i + 1) * n] for i, name in enumerate(PLANT_PARAMS)}


def plant_terms(setup: Setup, q, dq, p, sgn: Callable, compact: bool = False):
    """(M_p, C_p dq + g_p + F_v dq + f_c, f_c) of the plant with parameters p (SX).

    ``compact``: M_p and C_p dq + g_p from the scaled RNEA
    (:mod:`sfc_verify.robot.scaled_dynamics`) instead of the sum of per-body models with their
    Christoffel symbols: the same plant, far fewer operations, different round-off."""
    n = setup.n
    pb = _blocks(p, n)
    s = pb["mass_scale"]
    if compact:
        sd = setup.scaled
        M = sd.mass_matrix(q, s)
        h = sd.inverse_dynamics(q, dq, ca.SX.zeros(n), s)
    else:
        M = cast(ca.SX, sum(s[b] * body.M(q) for b, body in enumerate(setup.bodies)))
        h = cast(
            ca.SX,
            sum(
                s[b] * (ca.mtimes(body.C(q, dq), dq) + body.g(q))
                for b, body in enumerate(setup.bodies)
            ),
        )
    sg = sgn(dq)
    a, c = pb["coulomb_positive"], pb["coulomb_negative"]
    fc = 0.5 * (a + c) * sg + 0.5 * (a - c) * sg**2  # a for dq > 0, -c for dq < 0, 0 at 0
    return M, h + pb["viscous"] * dq + fc, fc


def plant_desired_torque(setup: Setup, qd, dqd, ddqd, p, compact: bool = False):
    """tau_d of the plant (its own M, C, g, F_v) along x_d: what an ideal NN would learn
    (``compact``: by the scaled RNEA, see :func:`plant_terms`)."""
    pb = _blocks(p, setup.n)
    s = pb["mass_scale"]
    if compact:
        return setup.scaled.inverse_dynamics(qd, dqd, ddqd, s) + pb["viscous"] * dqd
    tau = sum(
        s[b] * (ca.mtimes(body.M(qd), ddqd) + ca.mtimes(body.C(qd, dqd), dqd) + body.g(qd))
        for b, body in enumerate(setup.bodies)
    )
    return tau + pb["viscous"] * dqd


@dataclass(frozen=True)
class LoopSymbols:
    """SX Functions of one closed loop; see :func:`closed_loop`."""

    controller: str
    n: int
    nz: int
    np_: int
    ctrl: ca.Function  #: (t, q, dq, z, P) -> (tau_cmd, dz)
    accel: ca.Function  #: (t, q, dq, tau_cmd, P) -> ddq   (saturation and eta inside)
    log: ca.Function  #: (t, q, dq, tau_cmd) -> y = [q~, dq~, tau_cmd]  (every step)
    slow_log: ca.Function  #: (t, q, dq, z, P) -> [omega_nn, |V|_F, |W|_F]  (once per chunk)
    ny: int
    #: sfc-nn in float64 only: (t, q, dq, V, W, P) -> control.NNOutput, V and W matrices or
    #: control.LowRank; the same law as ``ctrl``, used by :func:`lowrank_rk_step`.
    nn_law: Callable | None = None
    #: entries of P a step uses: the plant and the gains (the rest, the reference weights, only
    #: feed the slow log)
    n_step: int = 0
    #: (t, q, dq, tau_cmd, P) -> (M_p, F) with M_p ddq = F (saturation, eta, friction inside)
    plant: ca.Function | None = None
    #: (t, q, dq, z, P) -> (D, K): D = F_v - d sat(tau)/d dq, K = -d sat(tau)/d q (n x n each),
    #: the linear damping and stiffness of plant friction and controller, for the Rosenbrock step
    #: (:mod:`sfc_verify.simulation.rosenbrock`)
    damping: ca.Function | None = None


def closed_loop(
    setup: Setup,
    controller: str,
    sgn: Callable = exact_sign,
    float32: bool = False,
    compact: bool = False,
    phi_fn: control.PhiFn | None = None,
) -> LoopSymbols:
    """Build the controller, plant and logging Functions of ``controller`` ("pd-ff", "sfc-ff",
    "sfc-nn"); ``compact``: the arm's dynamics by the scaled RNEA (see :func:`plant_terms`) in the
    plant, the controllers' tau_d (eq. 47) and the slow log; ``phi_fn``: the SFC as (joint index,
    e, de) -> phi_i instead of :func:`~sfc_verify.fuzzy.evaluate.phi_casadi` (the certificate's
    proof passes an equal form, :mod:`sfc_verify.certificate.sfc_local`)."""
    if controller not in CONTROLLERS:
        raise InputError(
            "--controller", controller, f"unknown controller (one of {', '.join(CONTROLLERS)})"
        )
    n = setup.n
    exp = setup.experiment
    nn = exp.controllers.sfc_nn
    traj = setup.scenario.trajectory
    (a, b), (c, d) = control.nn_shapes(n, nn.hidden)
    nref = a * b + c * d
    nz = nref if controller == "sfc-nn" else 0
    npl = len(PLANT_PARAMS) * n
    ngain = sum(control.gain_sizes(n, nn.hidden).values())
    np_ = npl + ngain + nref
    t = ca.SX.sym("t")
    q, dq, tau_in = ca.SX.sym("q", n), ca.SX.sym("dq", n), ca.SX.sym("tau", n)
    z = ca.SX.sym("z", nz)
    P = ca.SX.sym("P", np_)
    p_plant, p_ref = P[:npl], P[npl + ngain :]
    gains = control.Gains.split(P[npl : npl + ngain], n, nn.hidden)
    rnd = control.round_float32 if float32 else control.identity
    qd, dqd, ddqd = (ca.vertcat(*v) for v in traj.evaluate(t, ca))
    phi = phi_fn or (lambda i, e_, de_: phi_casadi(setup.sfc.joints[i], e_, de_))
    layout = nn.input_layout
    # --- controller (inputs as the controller sees them)
    qm, dqm, qdm, dqdm, ddqdm = (rnd(v) for v in (q, dq, qd, dqd, ddqd))
    e, de = rnd(qdm - qm), rnd(dqdm - dqm)
    nn_law = None
    if controller == "sfc-nn":
        V, W = control.unpack_weights(rnd(z), n, nn.hidden)  # weights as stored by the controller
        out = control.sfc_nn(
            gains,
            nn.activation,
            phi,
            e,
            de,
            control.nn_input(qdm, dqdm, ddqdm, layout),
            V,
            W,
            sgn=sgn,
            rnd=rnd,
        )
        tau, dz = out.tau, ca.vertcat(ca.vec(out.dV), ca.vec(out.dW))
        if not float32:

            def nn_law(tt, qq, dqq, VV, WW, PP):
                xq, xdq, xddq = (ca.vertcat(*v) for v in traj.evaluate(tt, ca))
                return control.sfc_nn(
                    control.Gains.split(PP[npl : npl + ngain], n, nn.hidden),
                    nn.activation,
                    phi,
                    xq - qq,
                    xdq - dqq,
                    control.nn_input(xq, xdq, xddq, layout),
                    VV,
                    WW,
                    sgn=sgn,
                    tanh=control.tanh_via_exp,
                )
    else:
        tau_d = rnd(
            control.desired_torque_rnea(
                setup.scaled.inverse_dynamics, setup.robot.viscous, qdm, dqdm, ddqdm
            )
            if compact
            else control.desired_torque(setup.dyn, setup.robot.viscous, qdm, dqdm, ddqdm)
        )
        tau = rnd(
            control.pd_ff(gains.kp, gains.kv, e, de, tau_d)
            if controller == "pd-ff"
            else control.sfc_ff(phi, e, de, tau_d, gains.sfc_scale)
        )
        dz = ca.SX(0, 1)
    ctrl = ca.Function(
        "ctrl", [t, q, dq, z, P], [tau, dz], ["t", "q", "dq", "z", "P"], ["tau", "dz"]
    )
    # --- plant
    pb = _blocks(p_plant, n)
    lim = pb["effort_limit"]
    tau_app = ca.fmin(ca.fmax(tau_in, -lim), lim) if exp.plant.saturation else tau_in
    eta = pb["disturbance_amplitude"] * ca.sin(2 * math.pi * pb["disturbance_frequency"] * t)
    M, rest, fc = plant_terms(setup, q, dq, p_plant, sgn, compact)
    force = tau_app + eta - rest
    ddq = ca.solve(M, force)
    accel = ca.Function(
        "accel", [t, q, dq, tau_in, P], [ddq], ["t", "q", "dq", "tau", "P"], ["ddq"]
    )
    plant = damping = None
    if compact:  # the Rosenbrock step's pieces (the explicit steps use ``accel`` only)
        plant = ca.Function(
            "plant", [t, q, dq, tau_in, P], [M, force], ["t", "q", "dq", "tau", "P"], ["M", "F"]
        )
        # linear damping and stiffness of the viscous friction and the applied torque
        tau_c = ctrl(t, q, dq, z, P)[0]
        tau_c_app = ca.fmin(ca.fmax(tau_c, -lim), lim) if exp.plant.saturation else tau_c
        # + the secant slope of the Coulomb friction, F_c / max(|dq|, floor): see rosenbrock.py
        f_c = 0.5 * (pb["coulomb_positive"] + pb["coulomb_negative"])
        secant = f_c / ca.fmax(ca.fabs(dq), COULOMB_SECANT_FLOOR_RAD_S)
        D = ca.diag(pb["viscous"] + secant) - ca.jacobian(tau_c_app, dq)
        K = -ca.jacobian(tau_c_app, q)
        damping = ca.Function(
            "damping", [t, q, dq, z, P], [D, K], ["t", "q", "dq", "z", "P"], ["D", "K"]
        )
    # --- logs: [e, de, tau_cmd] every step; [omega_nn, |V|_F, |W|_F] once per chunk
    y = ca.vertcat(qd - q, dqd - dq, tau_in)
    log = ca.Function("log", [t, q, dq, tau_in], [y], ["t", "q", "dq", "tau"], ["y"])
    if controller == "sfc-nn":
        V, W = control.unpack_weights(z, n, nn.hidden)
        Vr, Wr = control.unpack_weights(p_ref, n, nn.hidden)
        omega = control.nn_residual(
            plant_desired_torque(setup, qd, dqd, ddqd, p_plant, compact),
            control.nn_input(qd, dqd, ddqd, layout),
            V,
            W,
            Vr,
            Wr,
            nn.activation,
        )
        norms = [ca.norm_fro(V), ca.norm_fro(W)]
    else:
        omega, norms = ca.SX.zeros(n), [ca.SX(0), ca.SX(0)]
    slow = ca.Function(
        "slow_log", [t, q, dq, z, P], [ca.vertcat(omega, *norms)], ["t", "q", "dq", "z", "P"], ["w"]
    )
    return LoopSymbols(
        controller,
        n,
        nz,
        np_,
        ctrl,
        accel,
        log,
        slow,
        int(y.shape[0]),
        nn_law,
        npl + ngain,
        plant,
        damping,
    )


def continuous_rhs(loop: LoopSymbols) -> ca.Function:
    """f(x, t, P) = dx/dt for x = [q, dq, z] with a continuous controller."""
    n = loop.n
    x, t, P = ca.SX.sym("x", 2 * n + loop.nz), ca.SX.sym("t"), ca.SX.sym("P", loop.np_)
    q, dq, z = x[:n], x[n : 2 * n], x[2 * n :]
    tau, dz = loop.ctrl(t, q, dq, z, P)
    return ca.Function(
        "rhs",
        [x, t, P],
        [ca.vertcat(dq, loop.accel(t, q, dq, tau, P), dz)],
        ["x", "t", "P"],
        ["xdot"],
    )
