"""Certified sup norms of the desired trajectory over all t >= 0: ||dq_d||_M and ||ddq_d||_M.

For the paper's family (sfc_verify.trajectory.PaperTrajectory), in the scaled time s = t / kappa,
    q_i(s) = a_i + b_i u_i(s) + c_i u_i(s) sin(w_i s),  u_i = 1 - e_i,  e_i = exp(-d_i s^3),
and dq_d/dt = (dq/ds) / kappa, d^2q_d/dt^2 = (d^2q/ds^2) / kappa^2. Two pieces:

1. The transient window s in [0, S]: branch and bound in s with Arb-ball evaluation of the analytic
   derivatives (natural interval extension, bisection until the requested relative gap).
2. The tail s >= S, with S chosen so that e_i(S) <= 1e-12 and S >= (4 / (3 d_i))^(1/3) for every
   joint (beyond that point s e^{-d s^3}, s^2 e^{-d s^3}, s^4 e^{-d s^3} all decrease): there
       dq_i/ds   = c_i w_i cos(w_i s) + r_i,
                   |r_i| <= (|b_i| + |c_i|) 3 d_i s^2 e_i + |c_i| w_i e_i,
       d2q_i/ds2 = -c_i w_i^2 sin(w_i s) + r_i,
                   |r_i| <= (|b_i| + |c_i|)(6 d_i s + 9 d_i^2 s^4) e_i
                            + 6 |c_i| w_i d_i s^2 e_i + |c_i| w_i^2 e_i,
   and the remainders are bounded by their values at s = S. The periodic part's sup over s >= S is
   - when all frequency ratios are rational with a common period P of moderate length: the sup over
     one period [0, P] (branch and bound again), attained in the tail at s0 + m P;
   - otherwise: the sup over the whole torus of phases, sqrt(sum_i (c_i w_i^k)^2), a valid upper
     bound (approached, by Kronecker's theorem, when the frequencies are rationally independent).
   The tail's upper bound adds the remainder norm (triangle inequality); its witness is the
   trajectory evaluated at a tail point.
"""

from __future__ import annotations

import heapq
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction

from flint import arb

from sfc_verify.bounds.poly.trigpoly import down, up
from sfc_verify.trajectory import PaperTrajectory

_EPS_TAIL = 1e-12
_MAX_PERIODS = 400.0  # longest common period accepted, in units of the slowest sinusoid's period


def _joint_derivs(a: float, b: float, c: float, d: float, w: float, s: arb) -> tuple[arb, arb]:
    """(dq/ds, d2q/ds2) of one joint at the ball s (natural extension)."""
    s2 = s * s
    s3 = s2 * s
    e = (-arb(d) * s3).exp()
    u = 1 - e
    du = 3 * arb(d) * s2 * e
    ddu = (6 * arb(d) * s - 9 * arb(d) * arb(d) * s2 * s2) * e
    ws = arb(w) * s
    sn, cs = ws.sin(), ws.cos()
    dq = arb(b) * du + arb(c) * (du * sn + u * arb(w) * cs)
    ddq = arb(b) * ddu + arb(c) * (ddu * sn + 2 * du * arb(w) * cs - u * arb(w) * arb(w) * sn)
    return dq, ddq


def _params(traj: PaperTrajectory) -> list[tuple[float, float, float, float, float]]:
    return [
        (float(traj.a[i]), float(traj.b[i]), float(traj.c[i]), float(traj.d[i]), float(traj.w[i]))
        for i in range(traj.n)
    ]


def _sqnorm(xs: list[arb]) -> arb:
    total = arb(0)
    for x in xs:
        total += x * x
    return total


def _maximize_1d(
    fbox: Callable[[float, float], float],
    fpoint: Callable[[float], float],
    lo: float,
    hi: float,
    rel_tol: float,
    budget_s: float,
    pieces: int = 256,
) -> tuple[float, float, float, bool]:
    """Best-first bisection for max f over [lo, hi]; returns (lower, upper, witness s, converged).
    ``fbox`` gives a rigorous upper bound over an interval, ``fpoint`` a rigorous lower bound at a
    point. The tolerance applies to sqrt(f) (f is a squared norm)."""
    t0 = time.perf_counter()
    h = (hi - lo) / pieces
    heap: list[tuple[float, float, float]] = []
    lower, wit = -math.inf, lo
    for x in (lo, hi):
        v = fpoint(x)
        if v > lower:
            lower, wit = v, x
    for k in range(pieces):
        a, b = lo + k * h, (lo + (k + 1) * h if k < pieces - 1 else hi)
        m = 0.5 * (a + b)
        v = fpoint(m)
        if v > lower:
            lower, wit = v, m
        heapq.heappush(heap, (-fbox(a, b), a, b))
    converged = False
    if not (math.isfinite(lower) and all(math.isfinite(-u) for u, _, _ in heap)):
        # non-finite values (a huge or NaN trajectory parameter): no search can bound them
        return math.nan, math.inf, wit, False
    while heap:
        upper = -heap[0][0]
        if (
            lower > 0
            and math.sqrt(lower) >= (1 - rel_tol) * math.sqrt(max(upper, 0.0))
            or upper <= 0
        ):
            converged = True
            break
        if time.perf_counter() - t0 > budget_s:
            break
        _, a, b = heapq.heappop(heap)
        m = 0.5 * (a + b)
        for x, y in ((a, m), (m, b)):
            mm = 0.5 * (x + y)
            v = fpoint(mm)
            if v > lower:
                lower, wit = v, mm
            ub = min(fbox(x, y), upper)
            if ub > lower:
                heapq.heappush(heap, (-ub, x, y))
    upper = -heap[0][0] if heap else lower
    return lower, max(upper, lower), wit, converged or not heap


def common_period(ws: list[float]) -> float | None:
    """Smallest P > 0 with w_i P / (2 pi) an integer for all non-zero w_i (exact rational arithmetic
    on the binary floats), or None when it exceeds _MAX_PERIODS slowest periods (or no w_i is
    non-zero)."""
    fr = [Fraction(w) for w in ws if w != 0.0]
    if not fr:
        return None
    den = 1
    for f in fr:
        den = den * f.denominator // math.gcd(den, f.denominator)
    nums = [int(f * den) for f in fr]
    g = 0
    for x in nums:
        g = math.gcd(g, abs(x))
    L = Fraction(den, g)  # smallest L with L * w_i integer
    P = 2 * math.pi * float(L)
    if P > _MAX_PERIODS * 2 * math.pi / min(abs(float(f)) for f in fr):
        return None
    return P


@dataclass(frozen=True)
class NormBound:
    """Enclosure of sup_{t >= 0} ||d^k q_d / dt^k|| (k = 1: rad/s, k = 2: rad/s^2)."""

    lower: float
    upper: float
    witness_t: float
    converged: bool
    note: str


def trajectory_sup_norm(
    traj: PaperTrajectory, order: int, rel_tol: float = 1e-3, budget_s: float = 10.0
) -> NormBound:
    """Certified enclosure of sup_{t >= 0} ||q_d^{(order)}(t)||_2 for order 1 or 2 (see module
    docstring)."""
    if order not in (1, 2):
        raise ValueError("order must be 1 or 2")
    prm = _params(traj)
    k = float(traj.slow_down)
    scale = k ** (-order)
    S = max(
        max((math.log(1 / _EPS_TAIL) / d) ** (1 / 3), (4 / (3 * d)) ** (1 / 3))
        for (_, _, _, d, _) in prm
    )

    def vec(s: arb) -> list[arb]:
        return [_joint_derivs(*p, s)[order - 1] for p in prm]

    def fbox(lo: float, hi: float) -> float:
        return up(_sqnorm(vec(arb(lo).union(arb(hi)))))

    def fpoint(s: float) -> float:
        return down(_sqnorm(vec(arb(s))))

    lo1, up1, wit1, conv1 = _maximize_1d(fbox, fpoint, 0.0, S, rel_tol, budget_s / 2)

    # tail remainder bounds at s = S (upper ends), and the periodic part
    Sa = arb(S)
    rem = []
    for _, b, c, d, w in prm:
        e = (-arb(d) * Sa * Sa * Sa).exp()
        B, C, D, W = abs(arb(b)), abs(arb(c)), arb(d), arb(w)
        if order == 1:
            r = (B + C) * 3 * D * Sa * Sa * e + C * W * e
        else:
            r = (
                (B + C) * (6 * D * Sa + 9 * D * D * Sa * Sa * Sa * Sa) * e
                + 6 * C * W * D * Sa * Sa * e
                + C * W * W * e
            )
        rem.append(up(r))
    amp = [up(abs(arb(c)) * arb(w) ** order) for (_, _, c, _, w) in prm]  # no float overflow
    rem_norm = up(_sqnorm([arb(r) for r in rem]).sqrt())
    P = common_period([w for (*_, w) in prm])

    def periodic(s: arb) -> list[arb]:
        out = []
        for _, _, c, _, w in prm:
            ws = arb(w) * s
            out.append(
                arb(c) * arb(w) * ws.cos() if order == 1 else -arb(c) * arb(w) * arb(w) * ws.sin()
            )
        return out

    if P is not None:
        lo2p, up2p, wit2, conv2 = _maximize_1d(
            lambda a, b: up(_sqnorm(periodic(arb(a).union(arb(b))))),
            lambda s: down(_sqnorm(periodic(arb(s)))),
            0.0,
            P,
            rel_tol,
            budget_s / 2,
        )
        tail_up = up(arb(up2p).sqrt() + arb(rem_norm))
        m = math.ceil(S / P)
        tail_point = wit2 + m * P
        how = f"tail: common period {P:.6g} s (in t/kappa) searched"
    else:
        conv2 = True
        tail_up = up(_sqnorm([arb(x) for x in amp]).sqrt() + arb(rem_norm))
        tail_point = S + 1000.0
        how = "tail: incommensurate frequencies, torus bound sqrt(sum (c_i w_i^k)^2)"
    tail_lo = max(0.0, down(_sqnorm(vec(arb(tail_point))).sqrt()))
    lower_s = max(math.sqrt(max(lo1, 0.0)), tail_lo)
    upper_s = max(up(arb(up1).sqrt()), tail_up)
    wit_s = wit1 if math.sqrt(max(lo1, 0.0)) >= tail_lo else tail_point
    sc = arb(scale)
    note = f"sup over t >= 0: window [0, {S * k:.4g}] s by bisection; {how}"
    return NormBound(
        lower=down(arb(lower_s) * sc),
        upper=up(arb(upper_s) * sc),
        witness_t=wit_s * k,
        converged=conv1 and conv2,
        note=note,
    )


def joint_q_dq(traj: PaperTrajectory, t: arb) -> tuple[list[arb], list[arb]]:
    """(q_d(t), dq_d/dt(t)) as balls, t in s (ball)."""
    k = arb(float(traj.slow_down))
    s = t / k
    qs, dqs = [], []
    for a, b, c, d, w in _params(traj):
        e = (-arb(d) * s * s * s).exp()
        u = 1 - e
        sn = (arb(w) * s).sin()
        qs.append(arb(a) + arb(b) * u + arb(c) * u * sn)
        dqs.append(_joint_derivs(a, b, c, d, w, s)[0] / k)
    return qs, dqs
