"""Deterministic, work-budgeted branch and bound, serial or on a Dask cluster.

A search proves ``sup f <= U`` over a box domain for an objective with the ``batch(lo, hi)``
interface (:class:`~sfc_verify.bounds.engine.eig2.EigenMaxObjective`): it stops when every box's
upper
bound is at most the *target* U = the value that makes the relative gap (U - L) / |U| equal to the
requested one, L being the best attained value. How the work is cut, and when it stops, depends
only on the input and on the work budget (boxes), never on the clock or on the number of workers:

1. the domain is cut into :data:`PARTS` sub-boxes (bisecting the widest side, in a fixed order);
2. rounds: a slice of the budget (1/ROUNDS of it) is shared equally by the half of the unfinished
   parts with the largest upper bounds, each searched best-first on its own (``_run_part``, a pure
   function of its state, the target and its share), serially or as one Dask task per part
   (``client.map``); the results are combined in part order, the target is updated from the best
   lower bound, and the next round continues the unfinished parts from their returned state (on a
   cluster the states stay on the workers; the driver receives a summary of each);
3. the result is the largest upper bound over the parts and the best attained value.

``budget_s`` (wall clock) is only an outer stop: when it ends a search, the result says so
(``timed_out``), because it then depends on the machine's load.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np


def bisect_boxes(
    lo: np.ndarray, hi: np.ndarray, split: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Halve box k (rows of ``lo``, ``hi``) along coordinate ``split[k]``: the lower halves of every
    box, then the upper halves (arrays of twice the rows)."""
    rows = np.arange(len(lo))
    m = 0.5 * (lo[rows, split] + hi[rows, split])
    hi1, lo2 = hi.copy(), lo.copy()
    hi1[rows, split] = m
    lo2[rows, split] = m
    return np.vstack([lo, lo2]), np.vstack([hi1, hi])


#: Number of sub-boxes a domain is cut into (fixed: results do not depend on the worker count).
PARTS = 8
#: Boxes split at a time inside a part (one vectorised evaluation of 2 * BATCH children).
BATCH = 1024
#: The work budget is handed out in about this many slices (rounds), best parts first.
ROUNDS = 16
#: Largest number of live boxes a part keeps (memory guard; a part stops, unconverged, beyond).
MAX_LIVE = 400_000


@dataclass(frozen=True)
class Work:
    """What a search may spend: ``max_boxes`` (deterministic) and an outer wall-clock
    ``deadline`` (a ``time.monotonic()`` value or None); ``client``: a ``distributed.Client`` or
    None (serial, in-process); ``progress``: called with one line of text after every round."""

    max_boxes: int = 200_000
    deadline: float | None = None
    client: Any = None
    progress: Callable[[str], None] | None = None


@dataclass
class SearchResult:
    """``lower <= sup f <= upper`` (both rigorous; lower attained at ``witness``)."""

    lower: float
    upper: float
    witness: np.ndarray | None
    boxes: int
    converged: bool
    timed_out: bool = False
    rounds: int = 0
    note: str = ""
    #: per objective of a family (book_maximum): rigorous upper bounds, in the family's order
    uppers: tuple[float, ...] = ()


def target_for(lower: float, rel_tol: float) -> float:
    """The largest U with (U - lower) / |U| <= rel_tol (lower attained)."""
    if lower > 0:
        return lower / (1.0 - rel_tol)
    if lower < 0:
        return lower / (1.0 + rel_tol)
    return 0.0


def rel_gap(lower: float, upper: float) -> float:
    if not (math.isfinite(lower) and math.isfinite(upper)):
        return math.inf
    scale = max(abs(lower), abs(upper))
    return 0.0 if scale == 0 else (upper - lower) / scale


def split_domain(lo: np.ndarray, hi: np.ndarray, parts: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Cut the box [lo, hi] into ``parts`` boxes by repeated bisection of the widest side (the
    first widest box, then its first widest side: a fixed order)."""
    boxes = [(lo.copy(), hi.copy())]
    if lo.size == 0:
        return boxes
    while len(boxes) < parts:
        widths = [float((b[1] - b[0]).max()) for b in boxes]
        i = int(np.argmax(widths))
        blo, bhi = boxes.pop(i)
        k = int(np.argmax(bhi - blo))
        m = 0.5 * (blo[k] + bhi[k])
        a_hi, b_lo = bhi.copy(), blo.copy()
        a_hi[k] = m
        b_lo[k] = m
        boxes[i:i] = [(blo, a_hi), (b_lo, bhi)]
    return boxes


@dataclass
class _Part:
    lo: np.ndarray
    hi: np.ndarray
    ub: np.ndarray
    split: np.ndarray
    done_max: float = -math.inf  # largest upper bound of the boxes already at or below the target
    lower: float = -math.inf
    witness: np.ndarray | None = None
    boxes: int = 0
    finished: bool = False
    timed_out: bool = False
    stuck: bool = False
    extra: dict = field(default_factory=dict)


def _bound(obj: Any, lo: np.ndarray, hi: np.ndarray):
    return obj.batch(lo, hi)


def _start_part(obj: Any, lo: np.ndarray, hi: np.ndarray) -> _Part:
    ub, split, lm, mid = _bound(obj, lo[None, :], hi[None, :])
    return _Part(
        lo=lo[None, :].copy(),
        hi=hi[None, :].copy(),
        ub=ub,
        split=split,
        lower=float(lm[0]),
        witness=mid[0].copy(),
        boxes=1,
    )


def _run_part(
    obj: Any, part: _Part, target: float, budget: int, deadline: float | None, batch: int
) -> _Part:
    """Best-first search of one part until every box is at most ``target`` or ``budget`` more
    boxes are spent (or the deadline passes)."""
    lo, hi, ub, split = part.lo, part.hi, part.ub, part.split
    done_max, lower, witness = part.done_max, part.lower, part.witness
    spent = 0
    timed_out = stuck = False
    while True:
        low = ub <= target
        if low.any():
            done_max = max(done_max, float(ub[low].max()))
            lo, hi, ub, split = lo[~low], hi[~low], ub[~low], split[~low]
        if len(ub) == 0 or spent >= budget:
            break
        if deadline is not None and time.monotonic() > deadline:
            timed_out = True
            break
        if len(ub) > MAX_LIVE:
            stuck = True
            break
        K = min(batch, len(ub), max(1, (budget - spent) // 2))
        top = np.argpartition(-ub, K - 1)[:K] if K < len(ub) else np.arange(len(ub))
        top = np.sort(top)
        keep = np.ones(len(ub), dtype=bool)
        keep[top] = False
        plo, phi, pub, psp = lo[top], hi[top], ub[top], split[top]
        rows = np.arange(len(top))
        w = phi[rows, psp] - plo[rows, psp]
        if np.all(w < 1e-12):
            stuck = True
            break
        clo, chi = bisect_boxes(plo, phi, psp)
        cub, csp, cm, cmid = _bound(obj, clo, chi)
        cub = np.minimum(cub, np.concatenate([pub, pub]))
        spent += len(cub)
        i = int(np.argmax(cm))
        if cm[i] > lower:
            lower, witness = float(cm[i]), cmid[i].copy()
        lo = np.vstack([lo[keep], clo])
        hi = np.vstack([hi[keep], chi])
        ub = np.concatenate([ub[keep], cub])
        split = np.concatenate([split[keep], csp])
    return _Part(
        lo=lo,
        hi=hi,
        ub=ub,
        split=split,
        done_max=done_max,
        lower=lower,
        witness=witness,
        boxes=part.boxes + spent,
        finished=len(ub) == 0,
        timed_out=timed_out,
        stuck=stuck,
    )


def _upper(part: _Part) -> float:
    live = float(part.ub.max()) if len(part.ub) else -math.inf
    return max(part.done_max, live)


_EMPTY = np.zeros((0, 0))


def _summary(part: _Part) -> _Part:
    """What the driver needs of a part between rounds (its live boxes stay where they are):
    the same scalars, and the part's largest live upper bound as its only box."""
    live = part.ub[[int(np.argmax(part.ub))]] if len(part.ub) else np.zeros(0)
    return replace(part, lo=_EMPTY, hi=_EMPTY, ub=live, split=np.zeros(0, dtype=int), extra={})


def prove_max(
    obj: Any,
    rel_tol: float,
    work: Work,
    lower: float = -math.inf,
    witness: np.ndarray | None = None,
    label: str = "",
    parts: int = PARTS,
    batch: int = BATCH,
) -> SearchResult:
    """Enclose sup of ``obj`` over ``obj.domain`` to the relative gap ``rel_tol`` within ``work``
    (see the module docstring). ``lower``: an attained value known beforehand (sampling)."""
    var = list(obj.variables)
    lo = np.array([obj.domain[v][0] for v in var], dtype=float)
    hi = np.array([obj.domain[v][1] for v in var], dtype=float)
    boxes = split_domain(lo, hi, parts if var else 1)
    client = work.client
    # on a cluster the parts' live boxes stay on the workers (``held``: futures, each round's task
    # runs where its part is) and ``states`` are their summaries; serially ``states`` are the parts
    held: list[Any] = []
    if client is not None and len(boxes) > 1:
        fut = client.scatter(obj, broadcast=True)
        los, his = [b[0] for b in boxes], [b[1] for b in boxes]
        held = client.map(_start_part, [fut] * len(boxes), los, his)
        states = client.gather(client.map(_summary, held))
    else:
        fut = None
        states = [_start_part(obj, b_lo, b_hi) for b_lo, b_hi in boxes]
    best, wit = lower, witness
    for s in states:
        if s.lower > best:
            best, wit = s.lower, s.witness
    spent = sum(s.boxes for s in states)
    rounds = 0
    timed_out = False
    while True:
        target = target_for(best, rel_tol)
        todo = [i for i, s in enumerate(states) if not s.finished and not s.stuck]
        # boxes already at or below the target finish without work
        left = work.max_boxes - spent
        if not todo or left <= 0:
            break
        if work.deadline is not None and time.monotonic() > work.deadline:
            timed_out = True
            break
        # best first across parts: this round's work goes to the half of the unfinished parts
        # with the largest upper bounds (ties by index), in slices of the budget
        todo.sort(key=lambda i: (-_upper(states[i]), i))
        todo = todo[: max(1, (len(todo) + 1) // 2)]
        todo.sort()
        share = max(2, min(left, max(work.max_boxes // ROUNDS, 2 * batch)) // len(todo))
        rounds += 1
        if fut is not None:
            new = client.map(
                _run_part,
                [fut] * len(todo),
                [held[i] for i in todo],
                [target] * len(todo),
                [share] * len(todo),
                [work.deadline] * len(todo),
                [batch] * len(todo),
                pure=False,
            )
            res = client.gather(client.map(_summary, new, pure=False))
            for i, f in zip(todo, new, strict=True):
                held[i] = f
        else:
            res = [_run_part(obj, states[i], target, share, work.deadline, batch) for i in todo]
        for i, r in zip(todo, res, strict=True):
            spent += r.boxes - states[i].boxes
            states[i] = r
            timed_out |= r.timed_out
        for s in states:
            if s.lower > best:
                best, wit = s.lower, s.witness
        upper = max(_upper(s) for s in states)
        if work.progress is not None:
            work.progress(f"{label}: round {rounds}, {spent} boxes, gap {rel_gap(best, upper):.3g}")
        if timed_out:
            break
    upper = max(max(_upper(s) for s in states), best)
    converged = all(s.finished for s in states)
    note = ""
    if any(s.stuck for s in states) and not converged:
        note = "a part stopped (boxes at the resolution limit or too many live boxes)"
    return SearchResult(
        lower=best,
        upper=upper,
        witness=wit,
        boxes=spent,
        converged=converged,
        timed_out=timed_out,
        rounds=rounds,
        note=note,
    )


def sample_lower(
    obj: Any, count: int = 4096, seed: int = 0, refine_rounds: int = 6
) -> tuple[float, np.ndarray | None]:
    """An attained value of the objective (rigorous: its midpoint value on degenerate boxes) from
    ``count`` uniform samples, refined by a few rounds of random local search around the best
    (fixed seed: deterministic)."""
    var = list(obj.variables)
    if not var:
        _, _, lm, mid = obj.batch(np.zeros((1, 0)), np.zeros((1, 0)))
        return float(lm[0]), mid[0]
    rng = np.random.default_rng(seed)
    lo = np.array([obj.domain[v][0] for v in var])
    hi = np.array([obj.domain[v][1] for v in var])
    X = rng.uniform(lo, hi, size=(count, len(var)))
    _, _, lm, _ = obj.batch(X, X)
    order = np.argsort(-lm)[:16]
    best_x, best = X[order[0]].copy(), float(lm[order[0]])
    starts = X[order]
    step = 0.2 * (hi - lo) / 2
    for _ in range(refine_rounds):
        cand = starts[:, None, :] + rng.normal(size=(len(starts), 64, len(var))) * step
        cand = np.clip(cand, lo, hi).reshape(-1, len(var))
        _, _, lc, _ = obj.batch(cand, cand)
        lc = lc.reshape(len(starts), 64)
        for s in range(len(starts)):
            j = int(np.argmax(lc[s]))
            starts[s] = cand.reshape(len(starts), 64, -1)[s, j]
            if lc[s, j] > best:
                best, best_x = float(lc[s, j]), starts[s].copy()
        step = step * 0.5
    return best, best_x
