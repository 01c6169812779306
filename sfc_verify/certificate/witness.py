"""The obstruction as a witness: a point (t, q~, dq~) where dV/dt > 0, with the terms that make it
positive named per joint.

With nu = M_p(q)^-T (P x)_(dq~ rows) (the loop written as M_p d/dt dq~ = -u_app + f_c + r, see
:mod:`sfc_verify.certificate.dynamics`):
    dV/dt = 2 (P x)_(q~ rows)^T dq~ + sum_j 2 nu_j (-u_app,j + f_c,j + r_j),
so joint j's share is 2 nu_j (-u_app,j + f_c,j + r_j); saturation costs 2 nu_j (u_j - u_app,j).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from sfc_verify.certificate.dynamics import ErrorDynamics
from sfc_verify.certificate.scale import roundoff_reason

_DEG = 180.0 / math.pi


@dataclass(frozen=True)
class Witness:
    """A point where dV/dt > 0 and why."""

    t_s: float
    x: np.ndarray  #: (q~, dq~) in rad, rad/s
    vdot: float  #: dV/dt at the point (1/s in units of V)
    level: float  #: V at the point
    joint: int  #: 1-based index of the joint with the largest positive share
    joint_name: str
    share: np.ndarray  #: per-joint share of dV/dt
    saturation_cost: np.ndarray  #: per-joint increase of dV/dt caused by saturation
    margin_N_m: np.ndarray  #: limit - |tau_ff(t)|
    coulomb_N_m: np.ndarray  #: f_c at the point
    feedback_N_m: np.ndarray  #: u = Phi (or PD) the controller asks
    applied_N_m: np.ndarray  #: u_app = sat(tau) - tau_ff that reaches the arm
    residual_N_m: np.ndarray  #: r (residual dynamics)
    tau_ff_N_m: np.ndarray
    vdot_without_saturation: float
    explanation: str
    #: why the point is no obstruction (round-off scale, :mod:`.scale`), else None
    not_obstruction: str | None = None

    def to_dict(self) -> dict[str, Any]:
        n = len(self.x) // 2
        return {
            "t_s": self.t_s,
            "q_error_deg": [float(v * _DEG) for v in self.x[:n]],
            "rate_error_deg_s": [float(v * _DEG) for v in self.x[n:]],
            "joint": self.joint,
            "explanation": self.explanation,
        }


def explain(
    dyn: ErrorDynamics,
    P: np.ndarray,
    t: float,
    x: np.ndarray,
    names: tuple[str, ...],
    scale: np.ndarray | None = None,
) -> Witness:
    """The witness record of the point (t, x) for V = x^T P x. ``scale`` (2n, rad and rad/s, see
    :func:`.scale.arm_scale`): when given, a point at round-off scale is marked
    :attr:`Witness.not_obstruction` and its explanation says so first."""
    n = dyn.n
    e, de = x[:n], x[n:]
    M, u, u_app, fc, r, tff = (np.asarray(v, float) for v in dyn.parts(t, e, de))
    u, u_app, fc, r, tff = (v.ravel() for v in (u, u_app, fc, r, tff))
    Px = P @ x
    nu = np.linalg.solve(M.T, Px[n:])
    share = 2 * nu * (-u_app + fc + r)
    sat_cost = 2 * nu * (u - u_app)
    vd = float(2 * Px[:n] @ de + share.sum())
    # the joint to name: the one whose saturation makes dV/dt positive, else the largest share
    j = int(np.argmax(sat_cost)) if vd - sat_cost.sum() < 0 < vd else int(np.argmax(share))
    margin = dyn.limit_N_m - np.abs(tff)
    lim = dyn.limit_N_m[j]
    saturated = abs(u[j] - u_app[j]) > 1e-9
    parts = [
        f"dV/dt = {vd:+.4g} > 0 at t = {t:.4g} s on V = {float(x @ P @ x):.4g}: joint {j + 1} "
        f"({names[j]}) contributes {share[j]:+.4g}."
    ]
    if np.isfinite(lim):
        parts.append(
            f"Its feedforward is tau_ff = {tff[j]:+.4g} N m of the {lim:.4g} N m limit, leaving a "
            f"saturation margin of {margin[j]:.4g} N m for feedback, against {abs(fc[j]):.4g} N m "
            f"of Coulomb friction (bound {dyn.coulomb_max_N_m()[j]:.4g} N m)."
        )
    else:
        parts.append(f"Coulomb friction there: {abs(fc[j]):.4g} N m (no saturation).")
    law = "the SFC" if dyn.controller == "sfc-ff" else "PD"
    parts.append(
        f"{law[0].upper() + law[1:]} asks u = {u[j]:+.4g} N m, "
        + (
            f"the actuator delivers only {u_app[j]:+.4g} N m (saturated; cost {sat_cost[j]:+.4g} "
            "to dV/dt)"
            if saturated
            else "delivered in full (not saturated)"
        )
        + f"; the residual dynamics r = {r[j]:+.4g} N m against {law}'s {u_app[j]:+.4g} N m."
    )
    vd_free = vd - float(sat_cost.sum())
    parts.append(f"Without saturation dV/dt would be {vd_free:+.4g}.")
    why = None
    if scale is not None:
        terms = np.concatenate([2 * Px[:n] * de, -2 * nu * u_app, 2 * nu * fc, 2 * nu * r])
        why = roundoff_reason(x, vd, terms, scale)
        if why is not None:
            parts.insert(0, f"NOT AN OBSTRUCTION: {why}.")
    return Witness(
        t,
        x.copy(),
        vd,
        float(x @ P @ x),
        j + 1,
        names[j],
        share,
        sat_cost,
        margin,
        fc,
        u,
        u_app,
        r,
        tff,
        vd_free,
        " ".join(parts),
        why,
    )
