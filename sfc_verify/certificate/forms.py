"""Upper bounds of f over boxes from interval gradients (:func:`~.interval_ad.evaluate`).

- centred form: f(box) <= f(m) + sum_i |g_i(box)| r_i (m the midpoint, r the radius);
- sequential (Hansen's mixed) centred form: with the coordinates taken in an order pi,
  f(x) - f(m) = sum_k [f(z_k) - f(z_k-1)], z_k = x in the first k coordinates of pi and m in the
  others, so by the mean-value theorem on each segment (f locally Lipschitz, the gradient
  enclosure containing Clarke's generalized gradient)
      f(box) <= f(m) + sum_k |g_pi(k)(B_k)| r_pi(k),
  B_k the box wide in the first k coordinates of pi only. Each B_k is thinner than the box, so its
  gradient enclosure is narrower; the order is per box, by decreasing |g_i(box)| r_i (the largest
  term gets the thinnest box). D - 1 more directional derivatives (the last B_k is the box itself).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from sfc_verify.certificate.interval_ad import IV

#: (lo, hi, seed) of shape (B, D) -> the enclosure of f over those boxes with its derivative along
#: the seed direction (glo, ghi of shape (B, 1))
Enclose = Callable[[np.ndarray, np.ndarray, np.ndarray], IV]


def _up(x: np.ndarray) -> np.ndarray:
    return np.nextafter(x, np.inf)


def gradient_terms(g: IV, rad: np.ndarray) -> np.ndarray:
    """|g_i| r_i per box and coordinate (rounded up); shape (B, D)."""
    assert g.glo is not None and g.ghi is not None
    return _up(np.maximum(np.abs(g.glo), np.abs(g.ghi)) * rad)


def _sum_up(terms: np.ndarray) -> np.ndarray:
    """An upper bound of the row sums of nonnegative terms (relative slack for the rounding)."""
    return _up(np.sum(terms, axis=1) * (1 + 1e-12))


def sequential_spread(
    enclose: Enclose,
    lo: np.ndarray,
    hi: np.ndarray,
    full_terms: np.ndarray,
) -> np.ndarray:
    """sum_k |g_pi(k)(B_k)| r_pi(k) per box (rounded up): f(box) <= f(mid) + this, mid and rad as
    in :func:`gradient_terms`; ``full_terms`` = gradient_terms of the whole box (its last term).
    ``enclose(lo, hi, seed)``: f over boxes with the derivative along seed (B, D) (one column);
    all D - 1 thinner boxes go in one call."""
    B, D = lo.shape
    mid = 0.5 * (lo + hi)
    rad = _up(np.maximum(hi - mid, mid - lo))
    order = np.argsort(-full_terms, axis=1, kind="stable")  # largest term first
    rank = np.empty_like(order)
    rank[np.arange(B)[:, None], order] = np.arange(D)[None, :]
    rows = np.arange(B)
    terms = np.zeros((B, D))
    terms[rows, order[:, -1]] = full_terms[rows, order[:, -1]]
    los, his, who, which = [], [], [], []
    for k in range(D - 1):
        i = order[:, k]
        need = rad[rows, i] > 0
        wide = rank[need] <= k
        los.append(np.where(wide, lo[need], mid[need]))
        his.append(np.where(wide, hi[need], mid[need]))
        who.append(np.flatnonzero(need))
        which.append(i[need])
    r, c = np.concatenate(who), np.concatenate(which)
    if len(r):
        seed = np.zeros((len(r), D))
        seed[np.arange(len(r)), c] = 1.0
        g = enclose(np.concatenate(los), np.concatenate(his), seed)
        assert g.glo is not None and g.ghi is not None
        gk = np.maximum(np.abs(g.glo[:, 0]), np.abs(g.ghi[:, 0]))
        terms[r, c] = np.minimum(_up(gk * rad[r, c]), full_terms[r, c])
    return _sum_up(terms)
