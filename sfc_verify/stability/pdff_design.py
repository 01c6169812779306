"""PD+FF gains chosen to meet the sufficient conditions of :mod:`sfc_verify.stability.pdff`
(used by ``sfc-verify init``): sampled estimates of the arm's constants, each inflated by a stated
safety factor, then the smallest uniform lambda_min{K_p} for which some gamma and damping meet
(P63), (P78a), (P78b) and (P80) on those estimates, times a margin.

The estimates are *sampled* (a sampled supremum under-estimates the certified bound that
``sfc-verify check`` computes): the factor :data:`SAFETY` leaves room for the certified values,
and the check says whether it sufficed. Units: SI, rad.

Estimates, at :data:`SAMPLES` seeded configurations over the joint torus [-pi, pi]^n (the
certified bounds are suprema over the torus too) and along the trajectory:

- lambda_min{M}, lambda_max{M}: extreme eigenvalues of M(q);
- k_C1, k_M, k_C2: the flattening norms ||[C(q,e_1) ... C(q,e_n)]||_2, ||[dM/dq_1 ...]||_2 and
  ||[dC(q,e_i)/dq_l]_{i,l}||_2 (each at least the tensor norm it stands for), dC/dq by central
  differences (step 1e-6 rad);
- k_g: ||dg/dq||_2; g_max: ||g(q)||;
- ||dq_d||_M, ||ddq_d||_M: maxima of ||dq_d(t)||, ||ddq_d(t)|| at 4000 instants of the sample
  window;
- k_h1 = k_C1 ||dq_d||_M; k_h2 = B / tanh(B / L) with L = k_g + k_M ||ddq_d||_M + k_C2
  ||dq_d||_M^2 and B = (lambda_max{M} - lambda_min{M}) ||ddq_d||_M + 2 k_C1 ||dq_d||_M^2 + 2 g_max
  (a bound on ||h0||, paper-notes section 5).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

SAMPLES = 300  #: configurations over the joint torus (seeded)
TIMES = 4000  #: instants of the trajectory's sample window
SAFETY = 1.5  #: sampled suprema (k_C1, k_h1, k_h2, lambda_max{M}) x SAFETY, lambda_min{M} / SAFETY
MARGIN = 1.3  #: lambda_min{K_p} = MARGIN x the smallest that meets the conditions on the estimates
DAMPING_RATIO = 0.7  #: K_v,i at least 2 x 0.7 sqrt(K_p,i M_i) when the conditions allow it
GAMMAS = np.logspace(-5, 3, 321)  #: 1/s, searched
DELTAS = np.logspace(-4, 4, 161)  #: relative excess damping delta / (k_h1 + 1), searched
FD_STEP = 1e-6  #: rad
DAMPING_CAP = 1.0  #: lambda_min{K_v + F_v} at most this x critical damping on lambda_max{M}


@dataclass(frozen=True)
class Estimates:
    """Sampled estimates of the constants of the PD+FF conditions (never certified)."""

    lambda_min_M: float  #: kg m^2
    lambda_max_M: float
    k_C1: float  #: kg m^2
    k_M: float  #: kg m^2/rad
    k_C2: float  #: kg m^2/rad
    k_g: float  #: N m/rad
    g_max: float  #: N m
    qd_dot_max: float  #: rad/s
    qd_ddot_max: float  #: rad/s^2
    k_h1: float  #: N m s/rad
    k_h2: float  #: N m
    n: int

    def inflated(self, s: float = SAFETY) -> Estimates:
        """Each estimate moved by ``s`` towards its unsafe side (suprema x s, infima / s)."""
        return Estimates(
            self.lambda_min_M / s,
            self.lambda_max_M * s,
            self.k_C1 * s,
            self.k_M * s,
            self.k_C2 * s,
            self.k_g * s,
            self.g_max * s,
            self.qd_dot_max,
            self.qd_ddot_max,
            self.k_h1 * s,
            self.k_h2 * s,
            self.n,
        )


NAMES = (
    "lambda_min_M",
    "lambda_max_M",
    "k_C1",
    "k_M",
    "k_C2",
    "k_g",
    "g_max",
    "qd_dot_max",
    "qd_ddot_max",
    "k_h1",
    "k_h2",
)


def from_bounds_record(record: dict[str, Any], variant: str) -> tuple[Estimates, bool]:
    """The constants of a ``sfc-verify bounds --json`` record (``constants`` of ``check --json``)
    for one variant, each its ``value`` (the rigorous end when certified), and whether all the
    ones the PD+FF conditions use are certified. KeyError / TypeError on another shape."""
    c = record["constants"]
    vals = {k: float(c[k][variant]["value"]) for k in NAMES}
    used = ("lambda_min_M", "lambda_max_M", "k_C1", "k_h1", "k_h2", "qd_dot_max")
    certified = all(bool(c[k][variant]["certified"]) for k in used)
    return Estimates(**vals, n=int(record["dof"])), certified


def _flat_norm(blocks: list[np.ndarray]) -> float:
    return float(np.linalg.norm(np.hstack(blocks), 2))


def estimate_constants(robot: Any, trajectory: Any, seed: int = 0) -> Estimates:
    """Sampled estimates for ``robot`` (a RobotModel) along ``trajectory`` (see the module
    docstring)."""
    n = robot.n
    rng = np.random.default_rng(seed)
    Q = np.vstack([np.zeros(n), rng.uniform(-math.pi, math.pi, (SAMPLES, n))])
    lam_min, lam_max, kC1, kM, kC2, kg, gmax = math.inf, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    for q in Q:
        lam = np.linalg.eigvalsh(robot.M(q))
        lam_min, lam_max = min(lam_min, float(lam[0])), max(lam_max, float(lam[-1]))
        ch = robot.christoffel(q)  # ch[i] = C(q, e_i)^T
        kC1 = max(kC1, _flat_norm([ch[i].T for i in range(n)]))
        dM = robot.dM_dq(q)
        kM = max(kM, _flat_norm([dM[k] for k in range(n)]))
        blocks = []
        for ell in range(n):
            e = np.zeros(n)
            e[ell] = FD_STEP
            d = (robot.christoffel(q + e) - robot.christoffel(q - e)) / (2 * FD_STEP)
            blocks += [d[i].T for i in range(n)]
        kC2 = max(kC2, _flat_norm(blocks))
        kg = max(kg, float(np.linalg.norm(robot.dg_dq(q), 2)))
        gmax = max(gmax, float(np.linalg.norm(robot.g(q))))
    t = np.linspace(0.0, float(trajectory.sample_window_s()), TIMES)
    _, dq, ddq = trajectory(t)
    v = float(np.max(np.linalg.norm(dq, axis=0)))
    a = float(np.max(np.linalg.norm(ddq, axis=0)))
    L = kg + kM * a + kC2 * v**2
    B = (lam_max - lam_min) * a + 2 * kC1 * v**2 + 2 * gmax
    kh2 = B / math.tanh(B / L) if B > 0 and L > 0 else max(B, L)
    return Estimates(lam_min, lam_max, kC1, kM, kC2, kg, gmax, v, a, kC1 * v, kh2, n)


@dataclass(frozen=True)
class PDGains:
    """K_p, K_v per joint and how they were chosen."""

    kp: np.ndarray  #: N m/rad
    kv: np.ndarray  #: N m s/rad
    kp_needed: float  #: the smallest uniform lambda_min{K_p} meeting the conditions (estimates)
    damping: float  #: lambda_min{K_v + F_v} the design uses (N m s/rad)
    gamma: float  #: 1/s, the gamma of the design (the proof's free parameter)
    estimates: Estimates  #: as sampled (before the safety factor), or as given
    rule: str
    #: the constants the conditions were met on: the sampled ones x SAFETY, or the given ones
    used: Estimates


def required_kp(est: Estimates, d_max_floor: float) -> tuple[float, float, float]:
    """(smallest lambda_min{K_p}, lambda_min{D}, gamma) meeting (P63), (P78a), (P78b), (P80) on
    ``est`` with uniform damping D = K_v + F_v (and lambda_max{D} at least ``d_max_floor``),
    searched over gamma and the excess damping delta = D - k_h1 - gamma e > 0 (the damping: the
    least one needing at most MARGIN^(1/2) x the smallest K_p), with D at most
    DAMPING_CAP x 2 sqrt(K_p lambda_max{M}) (more damping than critical on the heaviest inertia:
    (P80) alone would trade any K_p for an unbounded D at a vanishing gamma)."""
    if not est.lambda_min_M > 0.0:
        raise ValueError(f"lambda_min{{M}} = {est.lambda_min_M:g}: (P63) holds for no gamma > 0")
    e = est.n * est.k_C1 + est.lambda_max_M
    g = GAMMAS[:, None]
    delta = DELTAS[None, :] * (est.k_h1 + 1.0)
    D = est.k_h1 + g * e + delta
    c = np.maximum(D, d_max_floor) + est.k_h1 + est.k_C1 * est.qd_dot_max
    need80 = est.k_h2 + (est.k_h2 + g * c) ** 2 / (4 * g * delta)
    need63 = (g * est.lambda_max_M) ** 2 / est.lambda_min_M
    need = np.maximum(need80, need63)
    cap = DAMPING_CAP
    while True:
        allowed = D <= cap * 2.0 * np.sqrt(MARGIN * need * est.lambda_max_M)
        if allowed.any():
            break
        cap *= 10.0
    masked = np.where(allowed, need, np.inf)
    best = float(np.min(masked))
    # the margin buys damping: of the (gamma, delta) that need at most MARGIN^(1/2) x the
    # smallest K_p, the least damped (a stiff, near-massless wrist sets the simulation step)
    ok = masked <= best * math.sqrt(MARGIN)
    i, j = np.unravel_index(int(np.argmin(np.where(ok, D, np.inf))), need.shape)
    return best, float(D[i, j]), float(GAMMAS[i])


def design_gains(
    robot: Any,
    trajectory: Any,
    inertia: np.ndarray,
    seed: int = 0,
    given: tuple[Estimates, str] | None = None,
) -> PDGains:
    """K_p and K_v for ``robot`` (a RobotModel) on ``trajectory``: lambda_min{K_p} = MARGIN x
    :func:`required_kp` on the inflated estimates (the same K_p on every joint: only its
    smallest entry enters the conditions); D_i = K_v,i + F_v,i = the largest of the design's
    damping, F_v,i and 2 DAMPING_RATIO sqrt(K_p,i M_i) (``inertia``: M_i, kg m^2), the resulting
    lambda_max{D} fed back into (P80) (at most 8 rounds; without the damping-ratio floor when they
    do not settle). ``given``: (constants, where from) to design on instead of the sampled
    estimates, used as they are (certified bounds need no safety factor)."""
    if given is None:
        est = estimate_constants(robot, trajectory, seed)
        inf = est.inflated()
        basis = f"sampled constants x {SAFETY}"
    else:
        est, basis = given
        inf = est
    fv = np.asarray(robot.viscous, dtype=float)
    need, D_req, gam = required_kp(inf, float(fv.max()))
    kp_u = MARGIN * need
    D = np.maximum(D_req, fv)
    settled = False
    for _ in range(8):
        D = np.maximum.reduce(
            [np.full_like(fv, D_req), fv, 2.0 * DAMPING_RATIO * np.sqrt(kp_u * inertia)]
        )
        need2, D_req2, gam2 = required_kp(inf, float(D.max()))
        if MARGIN * need2 <= kp_u and D_req2 <= D.min():
            need, D_req, gam, settled = need2, D_req2, gam2, True
            break
        need, D_req, gam = need2, D_req2, gam2
        kp_u = max(kp_u, MARGIN * need)
    if not settled:  # the damping-ratio floor does not settle: uniform damping, as first designed
        need, D_req, gam = required_kp(inf, float(fv.max()))
        kp_u = MARGIN * need
        D = np.maximum(D_req, fv)
    kp = np.full(robot.n, kp_u)
    kv = np.maximum(D - fv, 1e-6 * D_req)
    rule = (
        f"K_p,i = {kp_u:.4g} N m/rad >= {MARGIN} x {need:.4g}, the smallest lambda_min{{K_p}} "
        f"meeting the PD+FF conditions (P63)-(P80) for some gamma on {basis} (k_h2 "
        f"{est.k_h2:.4g} -> {inf.k_h2:.4g} N m, k_h1 {est.k_h1:.4g} -> {inf.k_h1:.4g} "
        f"N m s/rad); K_v,i + F_v,i >= {D_req:.4g} N m s/rad (P78b, P80 at gamma "
        f"= {gam:.3g} 1/s)"
        + (f", raised to {2 * DAMPING_RATIO:g} sqrt(K_p,i M_i)" if settled else "")
    )
    return PDGains(kp, kv, need, D_req, gam, est, rule, inf)
