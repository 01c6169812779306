"""Boxes where sgn(dq_i) is not known, bounded once per value of the sign.

dV/dt = 2 x^T P f is affine in the Coulomb torques f_c (the plant's ddq is M_p^-1 (tau - rest),
rest affine in f_c), and f_c,i = c+_i, -c-_i or 0 for sgn(dq_i) = 1, -1 or 0. With c+_i, c-_i >= 0,
0 lies between -c-_i and c+_i, so at every point dV/dt with sgn(dq_i) = 0 is at most the larger of
its values with sgn(dq_i) = +-1: the maximum over the copies of a box with sigma_i = -1 and +1
(and 0 when a coefficient is negative) bounds dV/dt on the box, without the spread of sigma_i in
[-1, 1] in the centred or product form.
"""

from __future__ import annotations

import numpy as np


def coulomb_sign_values(pos: object, neg: object) -> tuple[float, ...]:
    """The values of sgn(dq_i) a box must be bounded for: (-1, 1), or (-1, 0, 1) unless every
    Coulomb coefficient (N m) is >= 0."""
    p, n = np.asarray(pos, float), np.asarray(neg, float)
    return (-1.0, 1.0) if np.all(p >= 0) and np.all(n >= 0) else (-1.0, 0.0, 1.0)


def sign_copies(
    lo: np.ndarray, hi: np.ndarray, first: int, values: tuple[float, ...]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(lo, hi, owner): each box with an undecided sigma_i (column first + i, lo < hi) replaced
    by one copy per value, sigma_i fixed; owner[k] is the index of copy k's box."""
    owner = np.arange(len(lo))
    for i in range(first, lo.shape[1]):
        und = lo[:, i] < hi[:, i]
        if not np.any(und):
            continue
        keep = ~und
        los, his, owners = [lo[keep]], [hi[keep]], [owner[keep]]
        for v in values:
            a, b = lo[und].copy(), hi[und].copy()
            a[:, i] = b[:, i] = v
            los.append(a)
            his.append(b)
            owners.append(owner[und])
        lo, hi, owner = np.concatenate(los), np.concatenate(his), np.concatenate(owners)
    return lo, hi, owner


def worst_copy(
    owner: np.ndarray, boxes: int, ub: np.ndarray, mid_lo: np.ndarray, share: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per box: the largest upper bound over its copies (NaN stays NaN: undecided), the smallest
    lower enclosure at the midpoints, the largest share per coordinate."""
    out = np.full(boxes, -np.inf)
    lo = np.full(boxes, np.inf)
    with np.errstate(invalid="ignore"):  # NaN (an undecidable enclosure) propagates
        np.maximum.at(out, owner, ub)
        np.minimum.at(lo, owner, mid_lo)
    sh = np.zeros((boxes, share.shape[1]))
    np.maximum.at(sh, owner, share)
    return out, lo, sh
