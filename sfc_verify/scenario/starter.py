"""Starting values of a scenario for an arm nobody has tuned yet (``sfc-verify init``).

Everything is derived from the arm itself — its limits, its inertia along the trajectory and its
gravity torques at seeded random configurations inside the position limits — with simple, stated
rules; the scenario written from it comments every value with its rule. These are a starting point
for the engineer, not a
design: the checks (``sfc-verify check``) say whether the conditions hold with them.

Rules (per joint i; r_i = half the position range, or pi/2 without position limits; v_i = the
velocity limit, or 2 rad/s without one; M_i = the median along q_d of 1 / (M^-1(q))_ii, the inertia
joint i feels with the others free; G_i = max_q |g_i(q)|; sampled):

- trajectory: centred in the position range, spanning at most 40 % of it (at most 0.9 rad), slowed
  down until its certified peak speed is at most 60 % of v_i (``--trajectory`` paper | fourier |
  quintic | samples). When its feedforward peak max_t |tau_d,i| there exceeds 60 % of an effort
  limit (3/4 of the 80 % below; an arm whose gravity load is large where its range is centred),
  the centre moves to whichever of the middle and the 16 sampled configurations with the least
  gravity load max_i |g_i(q)| / effort_i (moved inside the limits by half the span) gives the
  trajectory the smallest feedforward load (:func:`trajectory_centre`);
- initial state: at rest, 0.1 r_i (at most 0.1 rad) away from q_d(0), towards the middle of the
  range (a zero initial error with the plant equal to the model would make the simulation trivial),
  reduced where the PD+FF torque there, K_p,i e0_i + max_t |tau_d,i(t)| + F_c,i, would exceed 80 %
  of the effort limit (so the run starts inside the region the saturation-free analysis
  describes); a joint whose feedforward and Coulomb friction alone, max_t |tau_d,i| + F_c,i,
  reach 80 % of its limit is a finding (``findings``): no gains fit there;
- SFC: the paper's table shape (five sets per input, three singletons). Outputs
  (:mod:`sfc_verify.scenario.sfc_outputs`), first the acceleration rule: Y2 = twice the torque
  the joint needs (G_i + M_i 20 rad/s^2 + its URDF Coulomb friction F_c,i + viscous friction at
  v_i), at most the effort limit; Y1 = 1.5 max(G_i, F_c,i) kept within [0.2, 0.5] Y2. Then
  condition (78a), lambda_min{A} > k_h2, joint by joint: with this table and P1 <= 1 rad,
  alpha_i (Property 7) = min(Y1, Y2 - Y1) = Y1, at most Y2 / 2 <= effort_i / 2. The target is
  alpha* = the PD+FF design's margin (pdff_design.MARGIN, 1.3, given with the gains) x the k_h2
  the PD+FF gains were designed on (``pd_gains``: sampled x 1.5, or certified). Where Y1 <
  alpha*: Y1 = alpha* and Y2 = the larger of 2 alpha* and the acceleration rule's Y2, when 2
  alpha* fits the effort limit (a joint without one always fits); where it does not (effort_i
  < 2 alpha*) the acceleration rule stays and the joint is named (``alpha_short``: init's
  warning and the joint's comment say the limit and the 2 alpha* it would need). Without
  ``pd_gains`` (no k_h2): the acceleration rule.
  Partitions (from the final Y1, so a larger Y1 moves P1 out and the slope keeps its
  bandwidth): P1 such that the slopes at the origin, Y1 / P1, give a 20 rad/s critically damped
  loop on M_i, or a stiffer one where F_c,i would otherwise hold the joint more than 0.5 deg
  away (error P1 <= Y1 0.5 deg / F_c,i, the rate P1 critically damping that loop: SFC+FF has
  no integral action); error P1 in [0.005, 0.5] rad (so alpha_i = Y1 above; a large Y1 on a
  light joint gives a stiffer loop at P1 = 0.5 rad, which the step rule below takes in), rate
  P1 in [0.05, 5] rad/s; then the paper's proportions (error 1 : 5 : 15, rate 1 : 2 : 7);
- PD+FF (``sfc-verify init``): gains from the classical PD+FF sufficient conditions
  (:mod:`sfc_verify.stability.pdff_design`, given as ``pd_gains``): the same K_p on every joint,
  1.3 x the smallest lambda_min{K_p} that meets (P63)-(P80) for some gamma on sampled constants
  x 1.5 (so lambda_min{K_p} > k_h2 >= k_g: gravity cannot win), K_v,i + F_v,i at least the damping
  the conditions need, raised towards a 0.7 damping ratio; K_p,i raised to F_c,i / 0.5 deg where
  the URDF's Coulomb friction F_c,i would hold the joint further away (the conditions read
  lambda_min{K_p} only, so they are unchanged); without ``pd_gains`` (the fallback):
  K_p = M_i w^2, K_v = 2 M_i w (w = 10 rad/s, critical damping, the paper's bandwidth). Gains
  for which the step rule below gives less than 1e-5 s (an oscillatory mode of a near-massless
  joint, a tiny lambda_min{M}; a fast overdamped mode does not count: ROS2 takes it) are halved
  until it does not, and that is a finding;
- SFC+ANN: the paper's L = 20, gamma = 0.4 1/s, R = 2.6, F = 2.2; Delta_i = 0.005 Y2 (the paper's
  0.69 N m on a 150 N m joint);
- step and integrator (:func:`integration_rule`): lambda the eigenvalues of the linearised closed
  loop [[0, I], [-M^-1 K_e, -M^-1 (K_de + F_v)]] at q0 and along q_d, with K_e, K_de the larger of
  the PD gains and the SFC slopes at the origin (Y1 / P1 in each input); "nice" = the largest of
  1, 2, 2.5, 5 x 10^k s not above. Explicit RK4 at nice(0.5 / |lambda|_max), at most 1 ms (its
  stability limit, h |lambda| < 2.8, with margin), unless that is below half the accuracy step
  of the linearly implicit ROS2 (L-stable, :mod:`sfc_verify.simulation.rosenbrock`):
  nice(0.1 / |lambda|) over the oscillatory eigenvalues (Im lambda != 0: each ringing mode
  resolved, about 60 steps per period), at most 0.25 ms (the paper's step: SFC+ANN's exact-sign
  and adaptive terms chatter at 0.5 and 1 ms on xArm7, 60 N m away from a fine explicit
  reference, and agree within 1 N m at 0.25 ms); real eigenvalues, however fast (a light wrist
  under viscous friction), are damped correctly by an L-stable step and do not limit it. Then
  ROS2 at its accuracy step: the step is chosen by accuracy, not by explicit stability. Either
  way ``dynamics = "compact"`` (the O(n) recursive Newton-Euler kernels).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from sfc_verify.scenario.sfc_outputs import sfc_outputs, table_alpha
from sfc_verify.trajectory import (
    FourierTrajectory,
    PaperTrajectory,
    QuinticTrajectory,
    SampledTrajectory,
)

KINDS = ("paper", "fourier", "quintic", "samples")
SAMPLES = 400  #: configurations sampled for g(q) over the position range (seeded)
LOOP_SAMPLES = 100  #: configurations along the trajectory for the inertia and the step
PD_BANDWIDTH = 10.0  #: rad/s
SFC_BANDWIDTH = 20.0  #: rad/s
#: rad: the largest error at which the SFC's linear zone (slope Y1 / P1), and PD+FF's K_p, hold a
#: joint against its URDF Coulomb friction (neither has integral action: this is its static
#: error). Half the simulation's 1 deg convergence band; 0.25 deg made SFC+ANN's switching on
#: xArm7 need a finer step than ROS2's 0.25 ms (joint 1 RMS 0.87 against 0.81 deg of a 25 us RK4
#: reference; 0.035 deg at 0.5 deg)
STICK_ERROR_RAD = math.radians(0.5)
DESIGN_ACCELERATION = 20.0  #: rad/s^2, the acceleration the SFC outputs are sized for
SPEED_SHARE = 0.6  #: largest share of the velocity limit the trajectory may use
SPAN_SHARE = 0.4  #: largest share of the position range the trajectory may span
DEFAULT_SPEED = 2.0  #: rad/s, the speed scale of a joint without a velocity limit
MAX_STEP_S = 1e-3
MIN_STEP_S = 1e-5  #: the smallest step init designs for (10 s = 1e6 steps)
SAMPLES_RATE_HZ = 100.0  #: rate of the CSV written for ``--trajectory samples``


@dataclass(frozen=True)
class ArmScales:
    """What the rules read from the arm (SI units, rad)."""

    lower: np.ndarray  #: position range used (rad): the limits, or +-pi/2 around 0
    upper: np.ndarray
    limited: np.ndarray  #: bool, position limits given
    velocity: np.ndarray  #: rad/s used (the limit, or DEFAULT_SPEED)
    velocity_given: np.ndarray
    effort: np.ndarray  #: N m, inf when not given
    inertia: np.ndarray  #: M_i (kg m^2), see the module docstring
    gravity: np.ndarray  #: G_i = max_q |g_i(q)| (N m), sampled
    M_samples: np.ndarray = field(repr=False)  #: (SAMPLES + 1, n, n)
    #: the configurations sampled (SAMPLES + 1, n), rad
    q_samples: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)), repr=False)


def arm_scales(robot: Any, seed: int = 0) -> ArmScales:
    """Limits, and M(q), g(q) at q = 0 and at seeded random q inside the position range."""
    n = robot.n
    limited = np.array([j.lower is not None for j in robot.joints])
    lo = np.array([j.lower if j.lower is not None else -math.pi / 2 for j in robot.joints])
    hi = np.array([j.upper if j.upper is not None else math.pi / 2 for j in robot.joints])
    vel = np.array([j.velocity for j in robot.joints])
    vgiven = np.isfinite(vel)
    rng = np.random.default_rng(seed)
    # sample over the full reachable range: the limits, or a full turn for unlimited joints
    slo = np.where(limited, lo, -math.pi)
    shi = np.where(limited, hi, math.pi)
    Q = np.vstack([np.clip(np.zeros(n), slo, shi), rng.uniform(slo, shi, (SAMPLES, n))])
    Ms = np.array([robot.M(q) for q in Q])
    gs = np.array([robot.g(q) for q in Q])
    return ArmScales(
        lower=lo,
        upper=hi,
        limited=limited,
        velocity=np.where(vgiven, vel, DEFAULT_SPEED),
        velocity_given=vgiven,
        effort=np.array([j.effort for j in robot.joints]),
        inertia=np.median(np.diagonal(Ms, axis1=1, axis2=2), axis=0),
        gravity=np.max(np.abs(gs), axis=0),
        M_samples=Ms,
        q_samples=Q,
    )


@dataclass(frozen=True)
class Starter:
    """The designed values (SI, rad), with the rule each follows (``notes``)."""

    scales: ArmScales
    trajectory: Any
    q0: np.ndarray
    error_partition: np.ndarray  #: (n, 4) rad
    rate_partition: np.ndarray  #: (n, 4) rad/s
    output: np.ndarray  #: (n, 3) N m
    kp: np.ndarray
    kv: np.ndarray
    delta: np.ndarray
    step_s: float
    horizon_s: float
    fastest_rate: float  #: |lambda|_max of the linearised closed loop (1/s)
    viscous: np.ndarray
    coulomb: np.ndarray
    notes: dict[str, str]
    samples_csv: np.ndarray | None = None  #: (rows, 1 + n) for kind "samples"
    #: what the limits do not allow (joint, limit, value needed): comments and warnings of init
    findings: tuple[str, ...] = ()
    integrator: str = "rk4"  #: "rk4" or "ros2", see :func:`integration_rule`
    #: per joint: the error P1 was set by the Coulomb friction (STICK_ERROR_RAD), not the loop
    #: (where Y1 exceeds the friction, the SFC breaks it away within STICK_ERROR_RAD)
    stick: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))
    #: alpha* = alpha_margin x the design's k_h2 (N m), None without them (no ``pd_gains``)
    alpha_target: float | None = None
    alpha_margin: float | None = None  #: the margin of alpha* over k_h2 (GainChoice.margin)
    #: alpha_i of Property 7 (N m) of the designed SFC (:func:`sfc_outputs.table_alpha`)
    alpha: np.ndarray = field(default_factory=lambda: np.zeros(0))
    #: per joint, the rule that set Y1 and Y2 (the scenario's comment)
    output_rules: tuple[str, ...] = ()
    #: joints whose effort limit is below 2 alpha*: (78a) out of reach, the acceleration rule kept
    alpha_short: tuple[int, ...] = ()


def _nice_step(limit: float) -> float:
    """The largest of 1, 2, 2.5, 5 x 10^k not above ``limit``."""
    k = math.floor(math.log10(limit))
    for m in (5.0, 2.5, 2.0, 1.0):
        if m * 10.0**k <= limit:
            return m * 10.0**k
    return 10.0 ** (k - 1) * 5.0  # pragma: no cover - 1 x 10^k always fits


def _span(sc: ArmScales) -> np.ndarray:
    """The total excursion of q_d per joint (rad): SPAN_SHARE of the range, at most 0.9 rad."""
    return np.minimum(SPAN_SHARE * (sc.upper - sc.lower), 0.9)


def _trajectory(
    kind: str, sc: ArmScales, centre: np.ndarray | None = None
) -> tuple[Any, float, np.ndarray | None]:
    """(trajectory, motion duration (s) or 0, samples array or None) inside the limits, q_d
    within ``centre`` +- half the span (default: the middle of the position range)."""
    if centre is None:
        centre = 0.5 * (sc.lower + sc.upper)
    span = _span(sc)
    n = len(centre)
    if kind == "paper":
        b, c = 0.5 * span, 0.5 * span * 0.5  # q in [a, a + b + c]
        a = centre - 0.5 * (b + c)
        d = np.full(n, 2.0)
        w = np.full(n, 3.0)
        traj: Any = PaperTrajectory(a, b, c, d, w)
        duration = 0.0
    elif kind == "fourier":
        A = 0.5 * span
        traj = FourierTrajectory(
            centre, np.zeros((n, 2)), np.c_[-0.75 * A, -0.25 * A], 1.0
        )  # q(0) = centre - A, at rest
        duration = 0.0
    else:
        A = 0.5 * span
        times = np.array([0.0, 1.0, 2.0, 3.0])
        wp = np.vstack([centre, centre + A, centre - A, centre])
        traj = QuinticTrajectory(times, wp)
        duration = 3.0
    # slow down (exactly: q_d(t / kappa)) until the certified peak speed fits every joint
    speed = np.array([e.speed.upper for e in traj.extents()])
    kappa = max(1.0, float(np.max(speed / (SPEED_SHARE * sc.velocity))))
    if kind == "paper":
        traj = PaperTrajectory(traj.a, traj.b, traj.c, traj.d / kappa**3, traj.w / kappa)
    elif kind == "fourier":
        traj = FourierTrajectory(traj.q0, traj.a, traj.b, traj.w / kappa)
    else:
        traj = QuinticTrajectory(traj.times * kappa, traj.waypoints)
        duration *= kappa
    samples = None
    if kind == "samples":
        t = np.arange(0.0, duration + 0.5 / SAMPLES_RATE_HZ, 1.0 / SAMPLES_RATE_HZ)
        t[-1] = duration
        q, _, _ = traj(t)
        samples = np.c_[t, q.T]
        traj = SampledTrajectory(t, q.T)
    return traj, duration, samples


def configurations_along(traj: Any, q0: np.ndarray, count: int = LOOP_SAMPLES) -> np.ndarray:
    """q0 and q_d(t) at ``count`` times spread over the trajectory's sample window (rad)."""
    t = np.linspace(0.0, traj.sample_window_s(), count)
    return np.vstack([q0, traj(t)[0].T])


def fastest_rate(robot: Any, kp: np.ndarray, kv: np.ndarray, configurations: np.ndarray) -> float:
    """|lambda|_max (1/s) of the closed loop linearised at rest, [[0, I], [-M^-1 K_p, -M^-1 (K_v +
    F_v)]], over the given configurations."""
    n = robot.n
    K, D = np.diag(kp), np.diag(kv + robot.viscous)
    lam = 0.0
    for q in configurations:
        Mi = np.linalg.inv(robot.M(q))
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ K, -Mi @ D]])
        lam = max(lam, float(np.max(np.abs(np.linalg.eigvals(A)))))
    return lam


@dataclass(frozen=True)
class GainChoice:
    """What a PD+FF gain rule gives :func:`design`."""

    kp: np.ndarray  #: N m/rad
    kv: np.ndarray  #: N m s/rad
    rule: str  #: the rule in words (the scenario's comment)
    #: N m, the k_h2 the gains were designed on (sampled x SAFETY, or certified); None: unknown
    k_h2: float | None = None
    #: the margin the gains keep over their conditions (init: pdff_design.MARGIN); the SFC's
    #: outputs are sized to (78a) with the same one, alpha_i >= alpha* = margin x k_h2
    margin: float | None = None


#: PD+FF gain rule: (robot, trajectory, M_i) -> the gains, their rule and the design's k_h2
PDRule = Callable[[Any, Any, np.ndarray], GainChoice]
TORQUE_SHARE = 0.8  #: the initial PD+FF torque stays within this share of the effort limit
#: the trajectory stays centred in the position range while its feedforward peak is within this
#: share of every effort limit: 3/4 of TORQUE_SHARE, so a quarter of the PD+FF start's budget is
#: left for the feedback
LOAD_SHARE = 0.75 * TORQUE_SHARE
CENTRE_CANDIDATES = 16  #: sampled configurations whose trajectories are tried as centres


GRIPPER_WORDS = ("gripper", "finger", "jaw")
GRIPPER_INERTIA_SHARE = 1e-3  #: a joint moving less than this share of the largest M_ii


def gripper_like(robot: Any, scales: ArmScales) -> list[tuple[str, float, str]]:
    """Joints that look like a gripper's, with a value to hold them at (rad: 0, or the middle of
    the position range when 0 is outside it) and why: a name containing gripper / finger / jaw,
    or a joint whose inertia M_ii (median over the sampled configurations) is below
    GRIPPER_INERTIA_SHARE of the arm's largest. (Prismatic and mimic joints are refused unless
    locked: the URDF intake says so with the --lock to give.)"""
    mii = np.median(np.diagonal(scales.M_samples, axis1=1, axis2=2), axis=0)
    out = []
    for i, j in enumerate(robot.joints):
        words = [w for w in GRIPPER_WORDS if w in j.name.lower()]
        why = []
        if words:
            why.append(f"its name contains '{words[0]}'")
        if mii[i] < GRIPPER_INERTIA_SHARE * mii.max():
            why.append(
                f"it moves M_ii = {mii[i]:.3g} kg m^2, below {GRIPPER_INERTIA_SHARE:g} x the "
                f"arm's largest {mii.max():.3g}"
            )
        if why:
            lo, hi = scales.lower[i], scales.upper[i]
            value = 0.0 if (not scales.limited[i] or lo <= 0.0 <= hi) else 0.5 * (lo + hi)
            out.append((j.name, float(value), " and ".join(why)))
    return out


def _within_step(
    robot: Any,
    kp: np.ndarray,
    kv: np.ndarray,
    rule: str,
    along: np.ndarray,
    findings: list[str],
) -> tuple[np.ndarray, np.ndarray, str]:
    """K_p, K_v scaled down (by halves) until the step :func:`integration_rule` chooses for the
    linearised PD+FF loop is at least MIN_STEP_S, with a finding naming the joint, its inertia and
    the rate the conditions' gains would need: a loop that needs a smaller step is beyond what
    this tool simulates in reasonable time and memory. A fast *real* mode (a light joint under
    the conditions' large damping: overdamped) does not force a scaling: the L-stable ROS2 step
    integrates it at the step its oscillatory modes need."""

    def step(f: float) -> float:
        return integration_rule(robot, f * kp, f * kv, along)[1]

    if step(1.0) >= MIN_STEP_S:
        return kp, kv, rule
    rate = fastest_rate(robot, kp, kv, along)
    f = 1.0
    while f > 1e-12 and step(f) < MIN_STEP_S:
        f *= 0.5
    i = int(np.argmin(np.median([np.diag(robot.M(q)) for q in along], axis=0)))
    findings.append(
        f"the PD+FF conditions need K_p = {kp.min():.4g} N m/rad and K_v + F_v >= {kv.min():.4g} "
        f"N m s/rad on every joint; on joint '{robot.joints[i].name}' (the lightest) that is a "
        f"loop of rate {rate:.3g} 1/s, beyond a step of {MIN_STEP_S:g} s: K_p and K_v scaled by "
        f"{f:g} "
        "(`sfc-verify check` then says which PD+FF condition fails)"
    )
    return f * kp, f * kv, rule + f"; then scaled by {f:g} to keep the step >= {MIN_STEP_S:g} s"


def feedforward_peak(robot: Any, traj: Any, count: int = LOOP_SAMPLES) -> np.ndarray:
    """max_t |tau_d,i(t)| (N m), tau_d = M(q_d) ddq_d + C(q_d, dq_d) dq_d + g(q_d) + F_v dq_d, at
    ``count`` instants of the sample window (sampled)."""
    t = np.linspace(0.0, traj.sample_window_s(), count)
    q, dq, ddq = traj(t)
    tau = [
        robot.inverse_dynamics(q[:, k], dq[:, k], ddq[:, k]) + robot.viscous * dq[:, k]
        for k in range(len(t))
    ]
    return np.max(np.abs(np.array(tau)), axis=0)


def _against_coulomb(
    kp: np.ndarray, coulomb: np.ndarray, names: list[str], rule: str
) -> tuple[np.ndarray, str]:
    """K_p (N m/rad) raised to F_c,i / STICK_ERROR_RAD where the URDF's Coulomb friction would
    otherwise hold joint i further than STICK_ERROR_RAD from q_d (PD+FF has no integral action).
    Raising one joint's K_p leaves lambda_min{K_p}, hence the PD+FF conditions, as they were."""
    need = coulomb / STICK_ERROR_RAD
    up = np.flatnonzero(need > kp)
    if not up.size:
        return kp, rule
    return np.maximum(kp, need), rule + (
        f"; raised to F_c,i / {math.degrees(STICK_ERROR_RAD):g} deg on joint(s) "
        f"{', '.join(names[i] for i in up)} (the Coulomb friction breaks away within that error)"
    )


def gravity_peak(robot: Any, traj: Any, count: int = LOOP_SAMPLES) -> np.ndarray:
    """max_t |g_i(q_d(t))| (N m) at ``count`` instants of the sample window (sampled)."""
    q = traj(np.linspace(0.0, traj.sample_window_s(), count))[0]
    return np.max(np.abs(np.array([robot.g(q[:, k]) for k in range(q.shape[1])])), axis=0)


def _load_share(ff: np.ndarray, effort: np.ndarray) -> float:
    """max_i ff_i / effort_i over the joints with an effort limit (0 when none has one)."""
    lim = np.isfinite(effort) & (effort > 0)
    return float(np.max(ff[lim] / effort[lim])) if lim.any() else 0.0


def trajectory_centre(robot: Any, kind: str, sc: ArmScales) -> tuple[np.ndarray, str]:
    """The centre of q_d (rad) and the rule it followed (module docstring): the middle of the
    position range while the trajectory's feedforward peak there stays within LOAD_SHARE of
    every effort limit; otherwise, of the middle and the CENTRE_CANDIDATES sampled
    configurations (moved inside the limits by half the span) with the smallest gravity load
    max_i |g_i(q)| / effort_i, the one whose trajectory has the smallest feedforward load."""
    mid = 0.5 * (sc.lower + sc.upper)
    share_mid = _load_share(feedforward_peak(robot, _trajectory(kind, sc, mid)[0]), sc.effort)
    rule = "the middle of the position range"
    if share_mid <= LOAD_SHARE or sc.q_samples.size == 0:
        return mid, rule
    half_span = 0.5 * _span(sc)
    lo, hi = sc.lower + half_span, sc.upper - half_span
    cands = np.clip(sc.q_samples, lo, hi)
    static = np.array([_load_share(np.abs(robot.g(q)), sc.effort) for q in cands])
    best_share, best = share_mid, mid
    for k in np.argsort(static, kind="stable")[:CENTRE_CANDIDATES]:
        sh = _load_share(feedforward_peak(robot, _trajectory(kind, sc, cands[k])[0]), sc.effort)
        if sh < best_share:
            best_share, best = sh, cands[k]
    if best is mid:
        return mid, rule + (
            f" (its feedforward peak is {share_mid:.0%} of an effort limit; no sampled centre "
            "does better)"
        )
    return best, (
        f"moved from the middle of the position range, where the feedforward peak is "
        f"{share_mid:.0%} of an effort limit, to the sampled configuration where it is "
        f"{best_share:.0%}"
    )


#: h |lambda| of ROS2 on the oscillatory eigenvalues of the linearised loop (accuracy, not
#: stability)
IMPLICIT_ACCURACY = 0.1
#: largest ROS2 step (s): SFC+ANN's sign and adaptive terms are resolved there (module docstring)
IMPLICIT_MAX_STEP_S = 2.5e-4


def integration_rule(
    robot: Any, ke: np.ndarray, kde: np.ndarray, configurations: np.ndarray
) -> tuple[str, float, float, str]:
    """(integrator, step (s), |lambda|_max (1/s), the rule as a note) for stiffness gains ``ke``
    (N m/rad) and damping gains ``kde`` (N m s/rad, without F_v); see the module docstring."""
    n = robot.n
    K, D = np.diag(ke), np.diag(kde + robot.viscous)
    lam = np.concatenate(
        [
            np.linalg.eigvals(np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ K, -Mi @ D]]))
            for Mi in (np.linalg.inv(robot.M(q)) for q in configurations)
        ]
    )
    fastest = float(np.max(np.abs(lam)))
    explicit = min(MAX_STEP_S, _nice_step(0.5 / fastest))
    osc = np.abs(lam[np.abs(lam.imag) > 1e-9 * np.abs(lam)])
    w_osc = float(np.max(osc)) if osc.size else 0.0
    implicit = IMPLICIT_MAX_STEP_S
    if w_osc > 0:
        implicit = min(implicit, _nice_step(IMPLICIT_ACCURACY / w_osc))
    if implicit >= 2.0 * explicit:  # fewer steps by 2x at least: worth the implicit step
        return (
            "ros2",
            implicit,
            fastest,
            f"ROS2 (linearly implicit, L-stable) for accuracy: <= {IMPLICIT_ACCURACY:g} / "
            f"{w_osc:.4g} 1/s (fastest oscillatory mode), <= {IMPLICIT_MAX_STEP_S * 1e3:g} ms; "
            "explicit RK4 would need "
            f"<= 0.5 / {fastest:.4g} 1/s = {0.5 / fastest:.3g} s (real stiff mode)",
        )
    return (
        "rk4",
        explicit,
        fastest,
        f"0.5 / |lambda|_max = {0.5 / fastest:.3g} s, |lambda|_max = {fastest:.4g} 1/s",
    )


def design(
    robot: Any, kind: str = "paper", seed: int = 0, pd_gains: PDRule | None = None
) -> Starter:
    """The starting values for ``robot`` (a RobotModel) with a trajectory of ``kind``;
    ``pd_gains`` chooses K_p, K_v and gives the k_h2 they were designed on, to which the SFC's
    outputs are sized ((78a); without it: the fallback PD rule and the SFC's acceleration rule,
    see the module docstring)."""
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {', '.join(KINDS)}")
    sc = arm_scales(robot, seed)
    n = robot.n
    centre_q, centre_rule = trajectory_centre(robot, kind, sc)
    traj, duration, samples = _trajectory(kind, sc, centre_q)
    half = 0.5 * (sc.upper - sc.lower)
    qd0 = traj(0.0)[0]
    e0 = np.minimum(0.1 * half, 0.1)
    centre = 0.5 * (sc.lower + sc.upper)
    towards = np.where(qd0 >= centre, -1.0, 1.0)  # start on the side of the middle
    q0 = qd0 + towards * e0
    # the configurations the arm visits: q0 and q_d(t); the inertia each joint feels there with
    # the other joints free, 1 / (M^-1)_ii (smaller than M_ii when the joints are coupled)
    along = configurations_along(traj, q0)
    eff = np.array([1.0 / np.diag(np.linalg.inv(robot.M(q))) for q in along])
    sc = replace(sc, inertia=np.median(eff, axis=0))
    viscous = np.array([j.damping for j in robot.joints])
    coulomb = np.array([j.friction for j in robot.joints])
    has_effort = np.isfinite(sc.effort)
    kp = sc.inertia * PD_BANDWIDTH**2
    kv = 2.0 * sc.inertia * PD_BANDWIDTH
    pd_rule = f"K_p = M_ii w^2, K_v = 2 M_ii w, w = {PD_BANDWIDTH:g} rad/s"
    findings: list[str] = []
    names = [j.name for j in robot.joints]
    e0_rule = "0.1 r_i (<= 0.1 rad) from q_d(0), towards mid-range"
    k_h2 = margin = None
    if pd_gains is not None:
        chosen = pd_gains(robot, traj, sc.inertia)
        kp, kv, pd_rule = chosen.kp, chosen.kv, chosen.rule
        k_h2, margin = chosen.k_h2, chosen.margin
        kp, pd_rule = _against_coulomb(kp, coulomb, names, pd_rule)
        kp, kv, pd_rule = _within_step(robot, kp, kv, pd_rule, along, findings)
        ff = feedforward_peak(robot, traj)
        # the motor also carries the plant's Coulomb friction, which tau_d does not compensate
        room = TORQUE_SHARE * sc.effort - ff - coulomb
        over = np.flatnonzero(has_effort & (room <= 0))
        grav = gravity_peak(robot, traj) if over.size else ff
        for i in over:
            if coulomb[i] >= 0.5 * (ff[i] + coulomb[i]):
                cure = (
                    f"mostly its Coulomb friction, {coulomb[i]:.4g} N m: check the URDF's "
                    "<dynamics friction> against the effort limit"
                )
            elif grav[i] >= 0.5 * ff[i]:
                cure = (
                    f"mostly gravity, {grav[i]:.4g} N m along q_d: move the trajectory where the "
                    "arm is less loaded (init tried the sampled configurations), or check the "
                    "effort limit (a counterbalance, if the arm has one, is not in the URDF)"
                )
            else:
                cure = "slow the trajectory down"
            findings.append(
                f"joint '{names[i]}': the feedforward and the Coulomb friction alone need "
                f"{ff[i]:.4g} + {coulomb[i]:.4g} N m, at or above {TORQUE_SHARE:g} x its effort "
                f"limit {sc.effort[i]:.4g} N m: no PD gains keep the start unsaturated ({cure})"
            )
        fits = np.where(has_effort & (room > 0), room / kp, np.inf)
        shrink = has_effort & (room > 0) & (np.abs(q0 - qd0) > fits)
        if shrink.any():
            q0 = np.where(shrink, qd0 + towards * fits, q0)
            e0_rule += (
                f"; reduced on joint(s) {', '.join(names[i] for i in np.flatnonzero(shrink))} so "
                f"that K_p e0 + max|tau_d| + F_c <= {TORQUE_SHARE:g} x the effort limit"
            )
    # torque the joint needs: gravity, the design acceleration, friction at the velocity scale
    need = sc.gravity + sc.inertia * DESIGN_ACCELERATION + coulomb + viscous * sc.velocity
    alpha_target = None if k_h2 is None or margin is None else margin * k_h2
    outputs = sfc_outputs(need, sc.gravity, coulomb, sc.effort, alpha_target)
    Y1, Y2 = outputs.y1, outputs.y2
    out = np.c_[np.zeros(n), Y1, Y2]
    # partitions: the SFC's slopes at the origin (Y1 / P1) give the bandwidth SFC_BANDWIDTH, or
    # more where the Coulomb friction would hold the joint at more than STICK_ERROR_RAD
    p1_loop = Y1 / (sc.inertia * SFC_BANDWIDTH**2)
    p1_stick = np.where(
        coulomb > 0, Y1 * STICK_ERROR_RAD / np.where(coulomb > 0, coulomb, 1.0), np.inf
    )
    stick = p1_stick < p1_loop  # (the promise holds where Y1 > F_c: see ``weak``)
    p1e = np.clip(np.minimum(p1_loop, p1_stick), 0.005, 0.5)
    w_damp = np.where(stick, np.sqrt(Y1 / (p1e * sc.inertia)), SFC_BANDWIDTH)
    p1r = np.clip(Y1 / (2.0 * sc.inertia * w_damp), 0.05, 5.0)
    err = p1e[:, None] * np.array([0.0, 1.0, 5.0, 15.0])
    rate = p1r[:, None] * np.array([0.0, 1.0, 2.0, 7.0])
    for i in np.flatnonzero((coulomb > 0) & (coulomb >= Y1)):
        findings.append(
            f"joint '{names[i]}': its Coulomb friction {coulomb[i]:.4g} N m is at or above the "
            f"SFC's first output Y1 = {Y1[i]:.4g} N m (Y1 <= 0.5 Y2, Y2 <= the effort limit "
            f"{sc.effort[i]:.4g} N m): SFC+FF breaks it away only beyond the error P1 (a "
            "friction this large against the limit is worth checking in the URDF)"
        )
    for i in np.flatnonzero(coulomb / kp > math.radians(1.0)):
        findings.append(
            f"joint '{names[i]}': PD+FF's K_p = {kp[i]:.4g} N m/rad holds the Coulomb friction "
            f"{coulomb[i]:.4g} N m at errors up to {math.degrees(coulomb[i] / kp[i]):.3g} deg "
            "(no integral action)"
        )
    delta = 0.005 * Y2
    Ke = np.maximum(kp, Y1 / err[:, 1])
    Kde = np.maximum(kv, Y1 / rate[:, 1]) + viscous
    integrator, step, lam, step_note = integration_rule(robot, Ke, Kde - viscous, along)
    horizon = max(10.0, math.ceil(duration + 5.0))
    notes = {
        "pd": pd_rule,
        "q0": e0_rule,
        "step": step_note,
        "sampled": f"M_ii and |g_i| maxima over {SAMPLES + 1} seeded configurations (sampled)",
        "centre": centre_rule,
    }
    return Starter(
        scales=sc,
        trajectory=traj,
        q0=q0,
        error_partition=err,
        rate_partition=rate,
        output=out,
        kp=kp,
        kv=kv,
        delta=delta,
        step_s=step,
        horizon_s=float(horizon),
        fastest_rate=lam,
        viscous=viscous,
        coulomb=coulomb,
        notes=notes,
        samples_csv=samples,
        findings=tuple(findings),
        integrator=integrator,
        stick=stick,
        alpha_target=outputs.target,
        alpha_margin=None if outputs.target is None else margin,
        alpha=table_alpha(Y1, Y2, err[:, 1]),
        output_rules=outputs.rules,
        alpha_short=outputs.short,
    )
