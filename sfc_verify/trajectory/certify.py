"""Certified maxima of functions of one variable, in Arb ball arithmetic (python-flint).

:func:`maximize` is a best-first branch and bound over an interval: ``fbox(lo, hi)`` must return a
rigorous upper bound of f over [lo, hi] (an Arb ball's upper end), ``fpoint(x)`` a rigorous lower
bound of f(x) (so the best one is an attained value). It stops when the gap is within ``rel_tol``
or after ``max_boxes`` bisections (a work budget: the same input gives the same result on any
machine, whatever its load); the enclosure is valid either way.

``up``/``down`` turn a ball into a float that is >= / <= every value it contains (outward rounding
of the ball's ends).
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable
from dataclasses import dataclass

from flint import arb

#: Default work budget of one maximisation (bisections).
MAX_BOXES = 20000


def up(x: arb) -> float:
    """A float >= every value in the ball x (inf when x is not finite)."""
    if not x.is_finite():
        return math.inf
    return math.nextafter(float(x.upper()), math.inf)


def down(x: arb) -> float:
    """A float <= every value in the ball x (-inf when x is not finite)."""
    if not x.is_finite():
        return -math.inf
    return math.nextafter(float(x.lower()), -math.inf)


def box(lo: float, hi: float) -> arb:
    """The ball containing [lo, hi] (floats, exact)."""
    return arb(lo).union(arb(hi))


@dataclass(frozen=True)
class Maximum:
    """lower <= max f <= upper; lower attained at ``witness``; ``converged``: gap within tol."""

    lower: float
    upper: float
    witness: float
    converged: bool
    boxes: int


def maximize(
    fbox: Callable[[float, float], float],
    fpoint: Callable[[float], float],
    lo: float,
    hi: float,
    rel_tol: float = 1e-3,
    max_boxes: int = MAX_BOXES,
    pieces: int = 64,
    gap: Callable[[float, float], float] | None = None,
) -> Maximum:
    """Certified enclosure of max_{x in [lo, hi]} f(x) (see the module docstring).

    ``gap(lower, upper)`` measures convergence (default: (upper - lower) / |upper|); the search
    stops when it is <= rel_tol.
    """
    if gap is None:

        def gap(a: float, b: float) -> float:
            return (b - a) / abs(b) if b != 0 else 0.0

    h = (hi - lo) / pieces
    lower, witness = -math.inf, lo
    for x in (lo, hi):
        v = fpoint(x)
        if v > lower:
            lower, witness = v, x
    heap: list[tuple[float, float, float]] = []
    for k in range(pieces):
        a = lo + k * h
        b = hi if k == pieces - 1 else lo + (k + 1) * h
        m = 0.5 * (a + b)
        v = fpoint(m)
        if v > lower:
            lower, witness = v, m
        heapq.heappush(heap, (-fbox(a, b), a, b))
    boxes = 0
    converged = False
    while heap:
        upper = -heap[0][0]
        if upper <= lower or gap(lower, upper) <= rel_tol:
            converged = True
            break
        if boxes >= max_boxes:
            break
        _, a, b = heapq.heappop(heap)
        boxes += 1
        m = 0.5 * (a + b)
        if not a < m < b:  # the box cannot be split in double precision
            heapq.heappush(heap, (-upper, a, b))
            break
        for x, y in ((a, m), (m, b)):
            mm = 0.5 * (x + y)
            v = fpoint(mm)
            if v > lower:
                lower, witness = v, mm
            ub = min(fbox(x, y), upper)
            if ub > lower:
                heapq.heappush(heap, (-ub, x, y))
    upper = -heap[0][0] if heap else lower
    return Maximum(lower, max(upper, lower), witness, converged or not heap, boxes)
