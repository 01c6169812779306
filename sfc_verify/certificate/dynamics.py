"""The error dynamics of the closed loop exactly as the simulation integrates it.

State x = (q~, dq~) in (rad, rad/s), q~ = q_d - q, dq~ = dq_d - dq, and with q = q_d(t) - q~:
    M_p(q) ddq = sat(tau) - C_p(q, dq) dq - g_p(q) - F_v dq - f_c(dq)             (plant, eq. 1)
    tau = tau_ff(t) + u(x),  tau_ff = M(q_d) ddq_d + C(q_d, dq_d) dq_d + g(q_d) + F_v dq_d  (eq. 17)
    u = Phi(q~, dq~) (SFC+FF, ref. [10])  or  K_p q~ + K_v dq~ (PD+FF)
    d/dt dq~ = ddq_d - ddq.
Written as M_p(q) d/dt dq~ = -u_app + f_c + r with u_app = sat(tau) - tau_ff (the feedback that
reaches the arm) and r = M_p(q) ddq_d + C_p dq + g_p + F_v dq - tau_ff (the residual dynamics,
eq. 7, plus the plant/model mismatch). The controller and plant Functions are the simulator's own
(:func:`sfc_verify.simulation.loop.closed_loop`), so this is the loop ``simulate`` integrates.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from sfc_verify.scenario.load import LoadedScenario
from sfc_verify.simulation.loop import closed_loop, exact_sign, plant_terms
from sfc_verify.simulation.run import parameter_vector
from sfc_verify.simulation.setup import Setup

#: Controllers a certificate is computed for (SFC+ANN's adaptive weights are a state of their own).
CERTIFIED_CONTROLLERS = ("sfc-ff", "pd-ff")


@dataclass(frozen=True)
class ErrorDynamics:
    """CasADi Functions of the error dynamics of one controller on one scenario.

    ``f``: (t, e, de) -> dde, the exact loop (saturation, exact sgn in the Coulomb friction).
    ``parts``: (t, e, de) -> (M_p(q), u (unsaturated feedback), u_app, f_c, r, tau_ff), N m.
    ``lin``: t -> (A, B, K, tau_ff): A (2n x 2n) the Jacobian at x = 0 of the loop without
    saturation and Coulomb friction, B = M_p(q_d)^-1 (n x n), K = du/dx at 0 (n x 2n).
    """

    n: int
    controller: str
    limit_N_m: np.ndarray  #: actuator limits (inf when the plant does not saturate)
    coulomb_pos_N_m: np.ndarray
    coulomb_neg_N_m: np.ndarray
    viscous_N_m_s_per_rad: np.ndarray  #: plant F_v
    f: ca.Function
    parts: ca.Function
    lin: ca.Function

    def coulomb_max_N_m(self) -> np.ndarray:
        """max(c+, c-) per joint: the bound |f_c,i| <= F_c,i of the disturbance (N m)."""
        return np.maximum(self.coulomb_pos_N_m, self.coulomb_neg_N_m)


def build_error_dynamics(scenario: LoadedScenario, controller: str) -> ErrorDynamics:
    """The error dynamics of ``controller`` ("sfc-ff" or "pd-ff") on the loaded scenario."""
    exp = scenario.experiment
    setup = Setup(scenario, scenario.robot, scenario.sfc, exp)
    n = setup.n
    loop = closed_loop(setup, controller)
    P = ca.DM(parameter_vector(setup, controller=controller))
    npl = len(exp.plant.vector())
    traj = scenario.trajectory
    t = ca.SX.sym("t")
    e, de = ca.SX.sym("e", n), ca.SX.sym("de", n)
    qd, dqd, ddqd = (ca.vertcat(*v) for v in traj.evaluate(t, ca))
    q, dq = qd - e, dqd - de
    z = ca.SX(0, 1)
    tau = loop.ctrl(t, q, dq, z, P)[0]
    tau_ff = loop.ctrl(t, qd, dqd, z, P)[0]
    dde = ddqd - loop.accel(t, q, dq, tau, P)
    f = ca.Function("f_err", [t, e, de], [dde], ["t", "e", "de"], ["dde"])
    plant = exp.plant
    limit = np.asarray(plant.effort_limit, float) if plant.saturation else np.full(n, np.inf)
    lim = ca.DM(np.where(np.isfinite(limit), limit, 1e300))
    u_app = ca.fmin(ca.fmax(tau, -lim), lim) - tau_ff
    M, rest, fc = plant_terms(setup, q, dq, P[:npl], exact_sign)
    r = ca.mtimes(M, ddqd) + rest - fc - tau_ff
    parts = ca.Function(
        "parts",
        [t, e, de],
        [M, tau - tau_ff, u_app, fc, r, tau_ff],
        ["t", "e", "de"],
        ["M", "u", "u_app", "fc", "r", "tau_ff"],
    )
    # linearisation: the same loop without saturation and with the Coulomb friction zeroed
    free = replace(setup, experiment=replace(exp, plant=replace(plant, saturation=False)))
    loop0 = closed_loop(free, controller)
    P0 = np.asarray(P).ravel().copy()
    P0[: 2 * n] = 0.0  # coulomb_positive, coulomb_negative blocks (PLANT_PARAMS order)
    tau_in = ca.SX.sym("tau", n)
    ddq0 = loop0.accel(t, q, dq, tau_in, ca.DM(P0))
    tau0 = loop0.ctrl(t, q, dq, z, ca.DM(P0))[0]
    x = ca.vertcat(e, de)
    dde0 = ca.substitute(ddqd - ddq0, tau_in, tau0)
    fx = ca.vertcat(de, dde0)
    zero = ca.DM.zeros(2 * n)
    A = ca.substitute(ca.jacobian(fx, x), x, zero)
    B = ca.substitute(ca.jacobian(ddq0, tau_in), x, zero)
    K = ca.substitute(ca.jacobian(tau0, x), x, zero)
    lin = ca.Function("lin", [t], [A, B, K, tau_ff], ["t"], ["A", "B", "K", "tff"])
    return ErrorDynamics(
        n,
        controller,
        limit,
        np.asarray(plant.coulomb_positive, float),
        np.asarray(plant.coulomb_negative, float),
        np.asarray(plant.viscous, float),
        f,
        parts,
        lin,
    )
