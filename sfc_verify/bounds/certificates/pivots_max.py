"""A certified upper bound of sup_q lambda_max(M(q)) from the LDL' pivots of mu I - M(q).

M(q) - mu I < 0 iff mu I - M(q) > 0, and mu I - M(q) is the mass matrix of the same serial chain
with every spatial inertia negated and an armature of +mu at every joint. So the machinery of
:mod:`sfc_verify.bounds.certificates.pivots` applies unchanged to the negated chain
(:class:`NegatedPivots`:
bodies -I_i, and mu replaced by -mu): lambda_max(M(q)) < mu for every q of a box on which every
pivot D_i = mu - s_i' I^A_i s_i (I^A_i of the negated chain), enclosed in first-order Taylor
models of Arb balls, is positive. lambda_max does not depend on q_1.

Measured on xArm7 (sup lambda_max ~ 2.23 kg m^2): the whole chain as one segment (six angles)
does not converge, not even at mu = 2 x the attained value (30 000 boxes, the base pivot failing
on boxes 0.2-0.4 rad wide). So the chain is cut, as for lambda_min, into a tip segment and the
rest, the tip's articulated inertia A(q) (of the negated chain, in the frame of the segment's
lowest joint, axis a) replaced by a constant lower stand-in J <= A(q) (the rest's pivots are
monotone in the carried inertia, Loewner). A is close to minus the locked rigid inertia of the
subtree, so J = -S with S the spatial inertia of a rigid body on the axis (:func:`rigid_stand_in`:
mass m_s, centre of mass z a, rotational inertia about it g_p (I - a a') + g_a a a'), invariant
under the rotations about a. Its numbers are fitted on samples (:func:`fit_stand_in`, floats) and
only checked by the proof (A(q) - J > 0 over boxes,
:func:`~sfc_verify.bounds.certificates.pivots.positive_definite`).

Measured on xArm7 (2 cores shared, under load; reference the ascended maximum 2.22953 kg m^2, the
tip segment joints 7-5, the rest joints 4-1 over q2, q3, q4): mu = (1 + f) x reference proven
with 6 000 boxes at f = 0.5, 15 000 at 0.2, 63 000 (66 s) at 0.05, 121 000 (184 s) at 0.02,
151 000 at 0.01 (gap 0.99 %; the whole call from f = 0.2 down 369 s, 400 000 boxes with the
attempt at 0.005 stopped by the cap with 8 420 boxes left); the rest's base pivot takes nearly
all of them (first-order models). The whole call, gap and seconds: Panda (fingers held) 1.96 %
(f = 0.02; at 0.01 no stand-in fits the samples), 274 s; Baxter's left arm 0.99 %, 66 s; TIAGo's
arm 0.99 %, 49 s; PR2's left arm (tip 7-6) 0.50 %, 144 s.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from flint import arb_mat

from sfc_verify.bounds.certificates.pivots import (
    FloatChain,
    TaylorPivots,
    branch_and_bound,
    nothing_proven,
    positive_definite,
    serial_revolute,
    spatial_inertia,
)
from sfc_verify.robot.tree import KinematicTree


class NegatedPivots(TaylorPivots):
    """:class:`~sfc_verify.bounds.certificates.pivots.TaylorPivots` of the chain with every spatial
    inertia
    negated: its pivots at -mu are those of mu I - M(q)."""

    def __init__(self, tree: KinematicTree) -> None:
        super().__init__(tree)
        self.body = [-b for b in self.body]


def _rigid_np(m: float, z: float, g_p: float, g_a: float, a: np.ndarray) -> np.ndarray:
    """The float spatial inertia of :func:`rigid_stand_in` (for the fit)."""
    a = np.asarray(a, dtype=float)
    P = np.outer(a, a)
    c = z * a
    Cx = np.array([[0.0, -c[2], c[1]], [c[2], 0.0, -c[0]], [-c[1], c[0], 0.0]])
    out = np.zeros((6, 6))
    out[:3, :3] = g_p * (np.eye(3) - P) + g_a * P + m * (c @ c * np.eye(3) - np.outer(c, c))
    out[:3, 3:] = m * Cx
    out[3:, :3] = -m * Cx
    out[3:, 3:] = m * np.eye(3)
    return out


def rigid_stand_in(m: float, z: float, g_p: float, g_a: float, a: np.ndarray) -> arb_mat:
    """The spatial inertia (kg, m, kg m^2) of a rigid body of mass ``m`` with its centre of mass
    at z a and rotational inertia g_p (I - a a') + g_a a a' about it, in Arb balls from the
    floats: invariant under the rotations about the unit vector a."""
    a = np.asarray(a, dtype=float)
    Ic = g_p * (np.eye(3) - np.outer(a, a)) + g_a * np.outer(a, a)
    # Ic from floats: the proof only needs *a* stand-in, so its (rounded) float entries are data
    return spatial_inertia(m, z * a, Ic)


@dataclass(frozen=True)
class MaxCut:
    """The tip segment, joints ``first`` (the last joint) down to ``last`` (0-based), its
    articulated inertia replaced by -S, S = rigid_stand_in(*``stand_in``, axis of ``last``), in
    the rest (joints last - 1 down to 0)."""

    first: int
    last: int
    stand_in: tuple[float, float, float, float]


def fit_stand_in(
    fc: FloatChain,
    tree: KinematicTree,
    mu: float,
    first: int,
    last: int,
    samples: int = 1500,
    seed: int = 0,
    rest_samples: int = 500,
) -> MaxCut | None:
    """The stand-in of the tip segment ``first``..``last`` at mu (floats, on samples; the proof
    checks it): mass m_s = (1 + eps) x the largest sampled mass block of -A, centre z the mean
    sampled a'c, rotational k x the largest sampled deficits along and across a; of the
    candidates eps in {0.002, ..., 0.1}, k in {1.05, 1.2, 1.5}, the one with the largest
    min(relative margin lambda_min(A + S) / m_s, smallest pivot of the rest carrying -S on the
    first ``rest_samples`` samples) among those whose rest stays positive after descents from
    its :data:`DESCENTS` worst samples (:func:`_descended_min`). None when none has both
    positive."""
    n = tree.n
    Q = np.random.default_rng(seed).uniform(-math.pi, math.pi, (samples, n))
    A, low = fc.run(Q, -mu, first, last, None)
    if not np.all(low > 0):
        return None
    A = 0.5 * (A + np.swapaxes(A, 1, 2))
    a = np.asarray(tree.axis[last], dtype=float)
    m_A = float(np.linalg.eigvalsh(-A[:, 3:, 3:])[:, -1].max())
    if not m_A > 0:
        return None
    X = -A[:, :3, 3:] / m_A  # m [c]x
    c = np.stack([X[:, 2, 1], X[:, 0, 2], X[:, 1, 0]], axis=1)
    z = float(np.mean(c @ a))
    B = np.linalg.svd(np.eye(3) - np.outer(a, a))[0][:, :2]
    best = None
    for eps in (0.002, 0.005, 0.01, 0.02, 0.05, 0.1):
        m_s = m_A * (1 + eps)
        T = _rigid_np(m_s, z, 0.0, 0.0, a) + A
        T22 = T[:, 3:, 3:]
        if not np.all(np.linalg.eigvalsh(T22)[:, 0] > 0):
            continue
        R = -(T[:, :3, :3] - T[:, :3, 3:] @ np.linalg.solve(T22, T[:, 3:, :3]))
        R = 0.5 * (R + np.swapaxes(R, 1, 2))
        g_a0 = max(float((R @ a @ a).max()), 1e-12)
        g_p0 = max(float(np.linalg.eigvalsh(B.T @ R @ B)[:, -1].max()), 1e-12)
        for k in (1.05, 1.2, 1.5):
            S = _rigid_np(m_s, z, k * g_p0, k * g_a0, a)
            margin = float(np.linalg.eigvalsh(A + S)[:, 0].min()) / m_s
            if not margin > 0:
                continue
            carry = fc.carry(last, -S)
            _, rest = fc.run(Q[:rest_samples], -mu, last - 1, 0, carry)
            score = min(margin, float(rest.min()))
            if score > 0 and (best is None or score > best[0]):
                # (a filter only: the rest's smallest pivot descended from its worst samples)
                worst = Q[np.argsort(rest)[:DESCENTS]]
                if all(_descended_min(fc, mu, last, carry, q) > 0 for q in worst):
                    best = (score, (m_s, z, k * g_p0, k * g_a0))
    if best is None:
        return None
    return MaxCut(first, last, best[1])


#: Descents of the rest's smallest pivot that a fitted stand-in must survive (from the worst
#: samples): on Baxter's left arm and TIAGo's the samples alone accepted stand-ins whose rest
#: reaches 0 (9e-8 kg m^2 at q4 = 0 on Baxter at f = 0.05) and the proof then failed.
DESCENTS = 3


def _descended_min(
    fc: FloatChain, mu: float, last: int, carry: np.ndarray, q0: np.ndarray
) -> float:
    """The smallest pivot of the rest (joints last - 1..0 carrying ``carry``) after a
    Nelder-Mead descent over its angles q_2..q_last from ``q0`` (floats; a stand-in that the
    samples accept can still fail near a maximum of lambda_max they miss)."""
    from scipy.optimize import minimize

    var = list(range(1, last))
    if not var:
        return float(fc.run(q0[None, :], -mu, last - 1, 0, carry)[1][0])

    def low(x: np.ndarray) -> float:
        q = q0.copy()
        q[var] = x
        return float(fc.run(q[None, :], -mu, last - 1, 0, carry)[1][0])

    r = minimize(low, q0[var], method="Nelder-Mead", options={"maxiter": 400, "xatol": 1e-7})
    return min(float(r.fun), low(q0[var]))


def _prove(
    chain: NegatedPivots,
    mu: float,
    first: int,
    last: int,
    carried: arb_mat | None,
    bound: arb_mat | None,
    max_boxes: int,
    deadline: float | None,
) -> tuple[bool, int, str]:
    """Branch and bound over the angles last + 1..first: the negated chain's pivots of joints
    first..last positive at -mu (with ``carried`` added to body first) and, with ``bound``, the
    articulated inertia at joint last minus ``bound`` positive definite."""
    var = list(range(last + 1, first + 1))

    def check(lo, hi):
        k, Ia = chain._run(-mu, lo, hi, first, last, carried, var)
        if k is not None:
            sh = chain.last_share
            if len(sh) and sh.max() > 0:
                return var[int(np.argmax(sh))]
            return var
        if bound is None:
            return None
        assert Ia is not None
        return None if positive_definite(Ia.V - bound) else var

    n = chain.n
    lo0, hi0 = np.zeros(n), np.zeros(n)
    lo0[var], hi0[var] = -math.pi, math.pi
    return branch_and_bound(check, lo0, hi0, max_boxes, deadline)


def max_cuts(n: int) -> list[tuple[int, int] | None]:
    """The cuts tried, in order, as (first, last) of the tip segment (the rest: last - 1..0):
    the last three joints, then two, then four; None: the whole chain as one segment (the only
    cut for n <= 3)."""
    if n <= 3:
        return [None]
    return [(n - 1, n - k) for k in (3, 2, 4) if n - k >= 1]


#: The margins f tried, mu = (1 + f) x the attained value, highest first: each proven one is
#: followed by the next lower, and the certified upper end is the last proven. (The proof's cost
#: grows as f falls: xArm7 6 000, 15 000, 63 000, 121 000 boxes at f = 0.5, 0.2, 0.05, 0.02; a
#: failed attempt spends its whole budget, so the cheap loose ones come first.)
MARGINS = (0.2, 0.1, 0.05, 0.02, 0.01, 0.005)
#: Tried, in order, only when the first of the margins fails.
LOOSE_MARGINS = (0.5, 1.0)
#: Box budget of one attempt (one mu, one cut).
ATTEMPT_BOXES = 200_000


@dataclass(frozen=True)
class MaxPivotBound:
    """lambda_max(M(q)) < ``mu`` (kg m^2) for every q, proven; ``margin`` f (mu = (1 + f) x the
    reference), ``boxes`` of the proof, ``cut`` as proven (None: the whole chain), ``seconds`` of
    the whole call, ``tried``: the attempts that failed (and why), ``total_boxes`` of every
    attempt."""

    mu: float
    margin: float
    boxes: int
    cut: MaxCut | None
    seconds: float
    tried: tuple[str, ...] = ()
    total_boxes: int = 0

    def describe(self) -> str:
        if self.cut is None:
            how = "the whole chain as one segment"
        else:
            m, z, g_p, g_a = self.cut.stand_in
            how = (
                f"cut into joints {self.cut.first + 1}-{self.cut.last + 1} and "
                f"{self.cut.last}-1, the tip's articulated inertia bounded below by -S, S a rigid "
                f"body on joint {self.cut.last + 1}'s axis (mass {m:.4g} kg, centre {z:.3g} m, "
                f"inertia {g_p:.3g} / {g_a:.3g} kg m^2 across / along)"
            )
        return (
            f"LDL' pivots of mu I - M, mu = {self.mu:.6g} kg m^2 ((1 + {self.margin:g}) x the "
            f"attained value): articulated-body recursion from the tip of the negated chain in "
            f"first-order Taylor models of Arb balls, {how}, {self.boxes} boxes "
            f"({self.total_boxes} with the attempts at higher mu or other cuts)"
        )


def _cut_text(cut: tuple[int, int] | None) -> str:
    return "whole chain" if cut is None else f"tip {cut[0] + 1}-{cut[1] + 1}"


def lambda_max_pivots(
    tree: KinematicTree,
    reference: float,
    max_boxes: int = 400_000,
    deadline: float | None = None,
    margins: tuple[float, ...] = MARGINS,
    attempt_boxes: int = ATTEMPT_BOXES,
    log: list[str] | None = None,
    loose: tuple[float, ...] = LOOSE_MARGINS,
) -> MaxPivotBound | None:
    """The lowest mu = (1 + f) ``reference`` proven with lambda_max(M(q)) < mu for every q
    (module docstring), f in ``margins`` taken in their order (highest first) until one fails or
    the budget is spent (when the first fails, ``loose`` in its order until one is proven); None
    when none is proven. ``reference``: an attained (sampled) value of
    sup lambda_max (kg m^2), used only to choose mu; ``max_boxes``: the budget of all attempts
    together; ``log``: when nothing is proven, one line saying why is appended to it.

    An attempt is one mu and one cut of :func:`max_cuts` whose stand-in fits the samples; at
    each mu the cuts are tried in order (the one that proved the previous mu first) with up to
    ``attempt_boxes`` each."""
    t0 = time.perf_counter()
    if not (serial_revolute(tree) and reference > 0):
        if log is not None:
            log.append("not run (not a serial revolute chain, or no positive attained value)")
        return None
    chain = NegatedPivots(tree)
    fc = FloatChain(chain, tree)
    n = tree.n
    tried: list[str] = []
    spent = 0

    def attempt(f: float, mu: float, cut: MaxCut | None, budget: int) -> int | None:
        nonlocal spent
        if cut is None:
            ok, boxes, why = _prove(chain, mu, n - 1, 0, None, None, budget, deadline)
            spent += boxes
            if not ok:
                tried.append(f"{f:g}, whole chain: {why} ({boxes} boxes)")
                return None
            return boxes
        S = rigid_stand_in(*cut.stand_in, tree.axis[cut.last])
        ok, b1, why = _prove(chain, mu, cut.first, cut.last, None, -S, budget, deadline)
        b2, seg = 0, f"joints {cut.first + 1}-{cut.last + 1}"
        if ok:
            carried = chain._transfer(cut.last, -S, -math.pi, math.pi)
            ok, b2, why = _prove(chain, mu, cut.last - 1, 0, carried, None, budget - b1, deadline)
            seg = f"tip {cut.first + 1}-{cut.last + 1} proven, joints {cut.last}-1"
        spent += b1 + b2
        if not ok:
            tried.append(f"{f:g}, {seg}: {why} ({b1 + b2} boxes)")
            return None
        return b1 + b2

    def out_of_budget() -> bool:
        return spent >= max_boxes or (deadline is not None and time.monotonic() > deadline)

    best: tuple[float, float, MaxCut | None, int] | None = None
    specs = max_cuts(n)

    def at(f: float) -> bool:
        """One margin, its cuts in order (the one that proved the previous margin first)."""
        nonlocal best, specs
        mu = float(np.nextafter((1 + f) * reference, np.inf))
        for spec in specs:
            if out_of_budget():
                return False
            cut = None
            if spec is not None:
                cut = fit_stand_in(fc, tree, mu, spec[0], spec[1])
                if cut is None:
                    tried.append(f"{f:g}, {_cut_text(spec)}: no stand-in fits the samples")
                    continue
            got = attempt(f, mu, cut, min(attempt_boxes, max_boxes - spent))
            if got is not None:
                best = (f, mu, cut, got)
                specs = [spec] + [s for s in specs if s != spec]
                return True
        return False

    for k, f in enumerate(margins):
        if not at(f):
            if k == 0:
                for g in loose:
                    if at(g):
                        break
            break
    if best is None:
        if log is not None:
            log.append(
                nothing_proven(
                    spent, max_boxes, deadline, f"(1 + {margins[0]:g}) x the attained value", tried
                )
            )
        return None
    f, mu, cut, boxes = best
    return MaxPivotBound(mu, f, boxes, cut, time.perf_counter() - t0, tuple(tried), spent)
