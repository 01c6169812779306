"""Starts at rest inside the invariant set: the box |q~_i| <= b_i, dq~ = 0, against V <= c.

For V = x^T P x, x = (q~ rad, dq~ rad/s), the starts at rest x = (q~, 0) with |q~_i| <= b_i all
lie in V <= c iff max over the box of q~^T P_qq q~ <= c, P_qq the leading n x n block. The
maximum of a convex quadratic over a box is taken at a vertex, so it is the largest of the 2^(n-1)
values (s * b)^T P_qq (s * b), s in {-1, 1}^n with s_1 = 1 (x and -x give the same value): here
computed in exact rational arithmetic from the floats of P (the P the proof uses), then rounded up.
"""

from __future__ import annotations

import itertools
import math
from fractions import Fraction

import numpy as np


def start_level(P: np.ndarray, b_rad: np.ndarray) -> float:
    """The smallest c (rounded up) with every start at rest |q~_i| <= b_rad_i inside V <= c."""
    b = [Fraction(float(v)) for v in np.asarray(b_rad, float)]
    n = len(b)
    if P.shape[0] < n:
        raise ValueError(f"P is {P.shape[0]} x {P.shape[1]}, the box has {n} joints")
    Q = [[Fraction(float(P[i, j])) for j in range(n)] for i in range(n)]
    best = Fraction(0)
    for signs in itertools.product((1, -1), repeat=n - 1):
        x = [b[0]] + [s * v for s, v in zip(signs, b[1:], strict=True)]
        val = sum((x[i] * Q[i][j] * x[j] for i in range(n) for j in range(n)), Fraction(0))
        best = max(best, val)
    up = float(best)
    return up if Fraction(up) >= best else math.nextafter(up, math.inf)


def largest_start_box_deg(P: np.ndarray, c: float, n: int) -> float:
    """The largest b (deg, rounded down) with every start at rest |q~_i| <= b inside V <= c."""
    w = start_level(P, np.ones(n))  # the level of the unit box: V scales with b^2
    b = math.sqrt(c / w) if w > 0 else math.inf
    while math.isfinite(b) and b > 0 and start_level(P, np.full(n, b)) > c:
        b = math.nextafter(b, 0.0)  # the sqrt's rounding, at most a few steps
    return float(math.degrees(b) * (1 - 4 * np.finfo(float).eps))
