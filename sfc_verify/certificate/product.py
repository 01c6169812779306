"""The product form: an upper bound of dV/dt = 2 a^T b over a box, a = P T y (linear), b = f.

With z = (t, y, sigma), m the box's midpoint, d = z - m (|d_i| <= r_i) and J an enclosure of the
Jacobian of b over the box (each row b_k(z) - b_k(m) = grad b_k(xi_k) d, xi_k in the box, by the
mean-value theorem for the locally Lipschitz b with Clarke's gradient):
    dV/dt(z) = 2 a_m^T b_m + c^T d + 2 d_y^T (PT)^T J d,   c = 2 (PT)^T b_m (on y) + 2 J^T a_m,
so dV/dt(box) <= dV/dt(m) + sum_i |c_i| r_i + 2 sum_(j,i) w_ji r_j r_i with w = |(PT)^T J| on the
t and sigma columns, |M_jl + M_lj| / 2 on the y-y block (M = (PT)^T J: its skew part cancels in
the quadratic form) and max(M_jj, 0) on the diagonal d_j^2 terms. Unlike the centred form of
2 a^T b, the large skew-symmetric parts of the linear terms meet point values a_m, b_m, not
intervals.
Every product and sum is rounded outward (PT too: the exact product of the float P and T).
"""

from __future__ import annotations

import numpy as np

from sfc_verify.bounds.npinterval import imul

_U = 2.0**-52


def isum(lo: np.ndarray, hi: np.ndarray, axis: int) -> tuple[np.ndarray, np.ndarray]:
    """Enclosure of the sum of intervals along ``axis`` (error bound n u sum |x|, rounded out)."""
    n = lo.shape[axis]
    err = 2 * n * _U * np.sum(np.maximum(np.abs(lo), np.abs(hi)), axis=axis)
    return (
        np.nextafter(np.sum(lo, axis=axis) - err, -np.inf),
        np.nextafter(np.sum(hi, axis=axis) + err, np.inf),
    )


def imatmul(
    alo: np.ndarray, ahi: np.ndarray, blo: np.ndarray, bhi: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Enclosure of A B for interval matrices (..., p, k) x (..., k, q), broadcast."""
    pl, ph = imul(
        alo[..., :, :, None], ahi[..., :, :, None], blo[..., None, :, :], bhi[..., None, :, :]
    )
    return isum(pl, ph, axis=-2)


def exact_product(P: np.ndarray, T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Enclosure of the real product P T of two float matrices."""
    return imatmul(P, P, T, T)


def product_upper(
    vdot_mid_hi: np.ndarray,
    pt: tuple[np.ndarray, np.ndarray],
    mid: np.ndarray,
    rad: np.ndarray,
    b_mid: tuple[np.ndarray, np.ndarray],
    jac: tuple[np.ndarray, np.ndarray],
) -> tuple[np.ndarray, np.ndarray]:
    """(upper bound of dV/dt over each box, per-coordinate share of the spread).

    ``mid``, ``rad`` (B, D): the boxes in z = (t, y, sigma), y in columns 1..m; ``vdot_mid_hi``
    (B,): upper enclosure of dV/dt at the midpoints; ``pt``: enclosure of P T (m, m); ``b_mid``:
    enclosures of f at the midpoints (B, m); ``jac``: enclosure of f's Jacobian over the boxes
    (B, m, D)."""
    B, D = mid.shape
    m = pt[0].shape[0]
    ptl, pth = pt
    ym = mid[:, 1 : 1 + m]
    am = imatmul(ptl, pth, ym[:, :, None], ym[:, :, None])  # (B, m, 1)
    am_lo, am_hi = am[0][:, :, 0], am[1][:, :, 0]
    ptT = (np.swapaxes(ptl, 0, 1), np.swapaxes(pth, 0, 1))
    c1 = imatmul(ptT[0], ptT[1], b_mid[0][:, :, None], b_mid[1][:, :, None])  # (B, m, 1)
    jT = (np.swapaxes(jac[0], 1, 2), np.swapaxes(jac[1], 1, 2))  # (B, D, m)
    c2 = imatmul(jT[0], jT[1], am_lo[:, :, None], am_hi[:, :, None])  # (B, D, 1)
    clo, chi = 2 * c2[0][:, :, 0], 2 * c2[1][:, :, 0]
    clo[:, 1 : 1 + m] = np.nextafter(clo[:, 1 : 1 + m] + 2 * c1[0][:, :, 0], -np.inf)
    chi[:, 1 : 1 + m] = np.nextafter(chi[:, 1 : 1 + m] + 2 * c1[1][:, :, 0], np.inf)
    lin = np.nextafter(np.maximum(np.abs(clo), np.abs(chi)) * rad, np.inf)  # (B, D)
    M = imatmul(ptT[0], ptT[1], jac[0], jac[1])  # (B, m, D): (PT)^T J
    w = np.maximum(np.abs(M[0]), np.abs(M[1]))
    # y-y block: d_j M_jl d_l + d_l M_lj d_j = d_j (M_jl + M_lj) d_l, so its skew part cancels
    ys = slice(1, 1 + m)
    slo = np.nextafter(M[0][:, :, ys] + np.swapaxes(M[0][:, :, ys], 1, 2), -np.inf)
    shi = np.nextafter(M[1][:, :, ys] + np.swapaxes(M[1][:, :, ys], 1, 2), np.inf)
    w[:, :, ys] = 0.5 * np.maximum(np.abs(slo), np.abs(shi))  # each pair (j, l) counted twice
    diag = np.arange(m)
    w[:, diag, diag + 1] = np.maximum(M[1][:, diag, diag + 1], 0.0)  # 2 M_jj d_j^2 <= 2 max(.) r^2
    quad = np.nextafter(2 * w * rad[:, ys, None] * rad[:, None, :], np.inf)  # (B, m, D)
    share = lin.copy()
    share += np.sum(quad, axis=1)
    share[:, ys] += np.sum(quad, axis=2)
    # nonnegative terms, each with a relative rounding error far below 1e-12
    total = np.nextafter((np.sum(lin, axis=1) + np.sum(quad, axis=(1, 2))) * (1 + 1e-12), np.inf)
    return np.nextafter(vdot_mid_hi + total, np.inf), share
