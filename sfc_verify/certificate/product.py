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

The shell multiplier (``shell``): only points with rho_in <= |y|^2 <= rho_out matter, so for any
real alpha, dV/dt <= dV/dt + alpha (|y|^2 - rho) on them (rho = rho_in for alpha >= 0, rho_out
for alpha < 0: the added term is >= 0 there). With y = y_m + d_y it adds alpha (|y_m|^2 - rho)
+ 2 alpha y_m^T d_y + alpha |d_y|^2 (alpha d_j^2 joins the d_j^2 term of the product form, whose
coefficient 2 M_jj is mostly negative): the y part of the linear coefficient becomes c_y + 2 alpha
y_m, which cancels its radial part (dV/dt falls off along |y| like -|y|^2 near the equilibrium),
and boxes that straddle the inner level V = c_in meet a constant alpha (|y_m|^2 - rho_in) near 0.
alpha is chosen per box in floating point (:func:`shell_alpha`), then the bound is evaluated
rigorously for the chosen alpha.

Where the d_j^2 coefficient h_j (2 M_jj + alpha, upper end) is negative, the linear and the
diagonal term of y_j are bounded together, exactly for the worst |c_j| <= g: the maximum of
c d + h d^2 over |d| <= r, g r + h r^2 at the vertex (g >= 2 |h| r), else g^2 / (4 |h|).
bench_proof (with the SFC's central-cell form): [0, 0.01] 5 986 -> 5 676 boxes, [5, 5.01]
14 524 -> 10 278.
"""

from __future__ import annotations

import numpy as np

from sfc_verify.bounds.poly.npinterval import imul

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
    shell: tuple[float, float] | None = None,
    joint: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """(upper bound of dV/dt over each box, per-coordinate share of the spread).

    ``mid``, ``rad`` (B, D): the boxes in z = (t, y, sigma), y in columns 1..m; ``vdot_mid_hi``
    (B,): upper enclosure of dV/dt at the midpoints; ``pt``: enclosure of P T (m, m); ``b_mid``:
    enclosures of f at the midpoints (B, m); ``jac``: enclosure of f's Jacobian over the boxes
    (B, m, D); ``shell``: (rho_in, rho_out), a lower and an upper bound of |y|^2 on the shell:
    the bound then holds at the boxes' points in the shell only, with the shell multiplier;
    ``joint``: the linear and the diagonal quadratic term of each y_j bounded together."""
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
    ys = slice(1, 1 + m)
    diag = np.arange(m)
    M = imatmul(ptT[0], ptT[1], jac[0], jac[1])  # (B, m, D): (PT)^T J
    const = np.zeros(B)  # alpha (|y_m|^2 - rho), an upper bound (may be negative)
    alpha = np.zeros(B)
    if shell is not None:
        alpha = shell_alpha(
            clo[:, ys], chi[:, ys], 2 * M[1][:, diag, diag + 1], ym, rad[:, ys], shell
        )
        tlo, thi = imul(2 * alpha[:, None], 2 * alpha[:, None], ym, ym)  # 2 alpha y_m
        clo[:, ys] = np.nextafter(clo[:, ys] + tlo, -np.inf)
        chi[:, ys] = np.nextafter(chi[:, ys] + thi, np.inf)
        sq_lo, sq_hi = imul(ym, ym, ym, ym)
        m2 = isum(sq_lo, sq_hi, axis=1)
        rho = np.where(alpha >= 0, shell[0], shell[1])
        const = imul(
            alpha, alpha, np.nextafter(m2[0] - rho, -np.inf), np.nextafter(m2[1] - rho, np.inf)
        )[1]
    lin = np.nextafter(np.maximum(np.abs(clo), np.abs(chi)) * rad, np.inf)  # (B, D)
    w = np.maximum(np.abs(M[0]), np.abs(M[1]))
    # y-y block: d_j M_jl d_l + d_l M_lj d_j = d_j (M_jl + M_lj) d_l, so its skew part cancels
    slo = np.nextafter(M[0][:, :, ys] + np.swapaxes(M[0][:, :, ys], 1, 2), -np.inf)
    shi = np.nextafter(M[1][:, :, ys] + np.swapaxes(M[1][:, :, ys], 1, 2), np.inf)
    w[:, :, ys] = 0.5 * np.maximum(np.abs(slo), np.abs(shi))  # each pair (j, l) counted twice
    # (2 M_jj + alpha) d_j^2 <= 2 max(M_jj + alpha / 2, 0) r_j^2 (alpha / 2 is exact)
    mjj = M[1][:, diag, diag + 1]
    a2 = 0.5 * alpha[:, None]
    w[:, diag, diag + 1] = np.maximum(np.where(a2 == 0, mjj, np.nextafter(mjj + a2, np.inf)), 0.0)
    quad = np.nextafter(2 * w * rad[:, ys, None] * rad[:, None, :], np.inf)  # (B, m, D)
    # where the d_j^2 coefficient h_j is negative, c_j d_j + h_j d_j^2 is bounded jointly: its
    # max over |d_j| <= r_j is g r + h r^2 (g = max |c_j|) if g >= 2 |h| r (the vertex), else
    # g^2 / (4 |h|); both never above the separate bound g r (the quadratic term then being 0)
    h = np.nextafter(2 * M[1][:, diag, diag + 1] + alpha[:, None], np.inf)
    g = np.maximum(np.abs(clo[:, ys]), np.abs(chi[:, ys]))
    r = rad[:, ys]
    neg = (h < 0) & joint
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        ah = np.abs(h)
        vertex = g >= np.nextafter(np.nextafter(2 * ah * r, np.inf) * (1 + 1e-12), np.inf)
        t1 = np.nextafter(
            np.nextafter(g * r, np.inf) + np.nextafter(np.nextafter(h * r, np.inf) * r, np.inf),
            np.inf,
        )
        t2 = np.nextafter(np.nextafter(g * g, np.inf) / np.nextafter(4 * ah, -np.inf), np.inf)
        joint = np.where(vertex, t1, t2)
    joint = np.where(neg & np.isfinite(joint), np.minimum(joint, lin[:, ys]), lin[:, ys])
    lin[:, ys] = joint  # the diagonal quad terms are 0 where h < 0 (w = max(h / 2, 0))
    share = lin.copy()
    share += np.sum(quad, axis=1)
    share[:, ys] += np.sum(quad, axis=2)
    # nonnegative terms, each with a relative rounding error far below 1e-12
    total = np.nextafter((np.sum(lin, axis=1) + np.sum(quad, axis=(1, 2))) * (1 + 1e-12), np.inf)
    total = np.nextafter(total + const, np.inf)
    return np.nextafter(vdot_mid_hi + total, np.inf), share


def joint_terms(g: np.ndarray, h: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Floating-point value of the bound of max over |d| <= r of c d + h d^2 (|c| <= g) that
    :func:`product_upper` uses: g r + max(h, 0) r^2 where h >= 0, else g r + h r^2 at the vertex
    (g >= 2 |h| r) or g^2 / (4 |h|) (elementwise; for choosing alpha, not rigorous)."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        inner = np.where(g >= 2 * np.abs(h) * r, g * r + h * r * r, g * g / (4 * np.abs(h)))
        return np.where(h < 0, np.minimum(inner, g * r), g * r + h * r * r)


def shell_alpha(
    clo: np.ndarray,
    chi: np.ndarray,
    h: np.ndarray,
    ym: np.ndarray,
    ry: np.ndarray,
    shell: tuple[float, float],
) -> np.ndarray:
    """The shell multiplier alpha per box (floats; any value gives a valid bound): the best,
    among 0 and the breakpoints -mid(c_i) / (2 y_m,i), -h_i, of the convex objective
    alpha (|y_m|^2 - rho(alpha)) + sum_i J(max |c_i + 2 alpha y_m,i|, h_i + alpha, r_i) with J
    the joint bound of :func:`joint_terms` (``clo``, ``chi``: the enclosure of the y part c_y of
    the linear coefficient, (B, m); ``h``: the upper ends of the d_i^2 coefficients 2 M_ii)."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        # max(|lo + x|, |hi + x|) = |(lo + hi) / 2 + x| + (hi - lo) / 2: breaks at -mid / (2 y_m)
        cm = 0.5 * (clo + chi)
        cands = np.concatenate([np.zeros((len(ym), 1)), -cm / (2 * ym), -h], 1)
        cands = np.where(np.isfinite(cands), cands, 0.0)
        best, alpha = np.full(len(ym), np.inf), np.zeros(len(ym))

        def keep_better(a: np.ndarray) -> None:
            nonlocal best, alpha
            F = alpha_objective(a, clo, chi, h, ym, ry, shell)
            better = F < best
            best, alpha = np.where(better, F, best), np.where(better, a, alpha)

        for k in range(cands.shape[1]):
            keep_better(cands[:, k])
        # the joint terms are not piecewise linear: a few steps around the best breakpoint
        for f in (0.5, 0.75, 0.9, 1.1, 1.25, 1.5):
            keep_better(alpha * f)
    return alpha


def alpha_objective(
    a: np.ndarray,
    clo: np.ndarray,
    chi: np.ndarray,
    h: np.ndarray,
    ym: np.ndarray,
    ry: np.ndarray,
    shell: tuple[float, float],
) -> np.ndarray:
    """The objective of :func:`shell_alpha` at alpha = ``a`` (B,), floating point."""
    rho = np.where(a >= 0, shell[0], shell[1])
    g = 2 * a[:, None] * ym
    gmax = np.maximum(np.abs(clo + g), np.abs(chi + g))
    return a * (np.sum(ym * ym, axis=1) - rho) + np.sum(
        joint_terms(gmax, h + a[:, None], ry), axis=1
    )
