"""k_h1 and k_h2 for the trajectory traversed kappa times slower, from already computed constants.

q_d(t / kappa) has ||dq_d||_M / kappa and ||ddq_d||_M / kappa^2 (exactly), while the robot constants
(lambda{M}, k_M, k_C1, k_C2, k_g, g_max) do not depend on the trajectory; k_h1 and k_h2 are then the
same monotone formulas as in :func:`sfc_verify.bounds.constants.compute_constants`
(k_h1 = k_C1 ||dq_d||_M, k_h2 = B / tanh(B / L)), evaluated on the scaled norms. kappa = inf is the
trajectory at rest (both norms 0).
"""

from __future__ import annotations

import math

from sfc_verify.bounds.constants import _ROBOT, _kh2
from sfc_verify.bounds.spec import UNITS


def residual_constants(constants, variant: str, kappa: float) -> dict[str, float]:
    """{"k_h1": ..., "k_h2": ..., "certified": bool} for slow-down ``kappa`` >= 1 (inf allowed)."""
    if not kappa >= 1.0:
        raise ValueError("kappa must be >= 1")
    scale = {"qd_dot_max": 0.0 if math.isinf(kappa) else 1.0 / kappa,
             "qd_ddot_max": 0.0 if math.isinf(kappa) else 1.0 / kappa**2}
    parts, cert = {}, True
    for k in _ROBOT + ("qd_dot_max", "qd_ddot_max"):
        r = constants.get(k, variant)
        cert = cert and r.certified
        lo = r.lower if r.lower is not None else r.value
        hi = r.upper if r.upper is not None else r.value
        s = scale.get(k, 1.0)
        parts[k] = (lo * s, hi * s) if k != "lambda_min_M" else (hi, lo)  # lambda_min enters B negatively
    k_h1 = constants.get("k_C1", variant).value * constants.get("qd_dot_max", variant).value * scale["qd_dot_max"]
    k_h2 = _kh2(parts, variant, UNITS["k_h2"], cert).value
    return {"k_h1": float(k_h1), "k_h2": float(k_h2), "certified": bool(cert)}
