"""The arm's own scale for the certificate, and the two tests that use it.

Scale: per joint, the SFC's first positive breakpoint of the error sets (P1, rad) and of the rate
sets (the rate breakpoint, rad/s) — where the controller's first rule changes, so errors of that
size are the ones the SFC is designed for. In y = x / scale a unit is "one partition cell".

1. A candidate P is *below the arm's scale* when the smallest semi-axis of V <= c_out in y is
   < :data:`MIN_EXTENT` (= 1e-3 of a partition cell): the LMI's W = P^-1 has (numerically)
   collapsed — (L1) then holds only within the solver's tolerance (the W >= 1e-9 I floor of
   :mod:`.lmi`), not as a statement about the loop. Such a P is rejected, never sampled.
2. Without Coulomb friction the LMI (L1) is homogeneous in W and fixes P only up to a factor that
   its objective pushes to the torque margins (L2) — far beyond the partitions on an arm whose
   SFC outputs are small against its torque limits. There P is scaled up (never down) by the
   smallest factor that puts V <= c_out inside the first partition cell |q~_i| <= P1_i,
   |dq~_i| <= R1_i (:func:`fit_to_cells`): the shell is then one of errors the SFC is designed
   for, and (L1)-(L2) still hold for the linearised loop (a smaller set, the same decay).
3. A witness (t, x) is *not an obstruction* when x is below :data:`MIN_EXTENT` of a partition cell
   in every coordinate, or when |dV/dt| <= :data:`ROUNDOFF_FACTOR` x machine epsilon x the sum of
   the absolute terms of dV/dt (the floating-point error of summing them).
"""

from __future__ import annotations

import numpy as np

from sfc_verify.scenario.load import LoadedScenario

MIN_EXTENT = 1e-3  #: fraction of a partition cell below which a set or a point is "round-off"
ROUNDOFF_FACTOR = 1e3  #: multiple of eps x sum |terms| below which dV/dt is round-off


def arm_scale(scenario: LoadedScenario) -> np.ndarray:
    """(P1_1..P1_n rad, R1_1..R1_n rad/s): each joint's smallest positive breakpoint of the SFC's
    error and rate sets (the scenario's [sfc], also for PD+FF: the arm's design scale)."""
    out = []
    for attr in ("error", "rate"):
        for j in scenario.sfc.joints:
            b = np.asarray(getattr(j, attr).breakpoints(), float)
            pos = b[b > 0]
            if len(pos) == 0:
                raise ValueError(f"joint {j.index + 1}: no positive {attr} breakpoint")
            out.append(float(pos.min()))
    return np.asarray(out)


def smallest_extent(P: np.ndarray, c: float, scale: np.ndarray) -> float:
    """The smallest semi-axis of x^T P x <= c in y = x / scale (partition cells):
    sqrt(c lambda_min(S P^-1 S)), S = diag(1 / scale)."""
    S = 1.0 / np.asarray(scale, float)
    W = np.linalg.inv(P)
    W = 0.5 * (W + W.T)
    lam = float(np.min(np.linalg.eigvalsh(S[:, None] * W * S[None, :])))
    return float(np.sqrt(max(c * lam, 0.0)))


def below_scale(
    P: np.ndarray, c: float, scale: np.ndarray, min_extent: float = MIN_EXTENT
) -> str | None:
    """Why V = x^T P x <= c is below the arm's scale (rule 1 of the module, threshold
    ``min_extent`` partition cells), else None."""
    e = smallest_extent(P, c, scale)
    if e >= min_extent:
        return None
    return (
        f"below the arm's scale: V <= {c:g} reaches only {e:.3g} of a partition cell in its "
        f"thinnest direction (< {min_extent:g}; cells: the SFC's first breakpoints), so W = P^-1 "
        "has collapsed to the solver's tolerance"
    )


def fit_to_cells(P: np.ndarray, c: float, scale: np.ndarray) -> tuple[np.ndarray, float]:
    """(k P, k) with k = max(1, max_i c (P^-1)_ii / scale_i^2): the smallest k >= 1 for which
    x^T (k P) x <= c lies in the box |x_i| <= scale_i (rule 2 of the module)."""
    W = np.linalg.inv(P)
    k = max(1.0, float(np.max(c * np.diag(W) / np.asarray(scale, float) ** 2)))
    return k * P, k


def roundoff_reason(x: np.ndarray, vdot: float, terms: np.ndarray, scale: np.ndarray) -> str | None:
    """Why a point with dV/dt = ``vdot`` > 0 is no obstruction (rule 3 of the module), else None.
    ``terms``: the summands of dV/dt at the point (1/s in units of V)."""
    y = np.abs(np.asarray(x, float)) / np.asarray(scale, float)
    if float(np.max(y)) < MIN_EXTENT:
        return (
            f"the point is at round-off scale for this arm: its largest error is {np.max(y):.3g} "
            f"of a partition cell (< {MIN_EXTENT:g}), a point of an ill-scaled P, not an "
            "obstruction of the loop"
        )
    bound = ROUNDOFF_FACTOR * np.finfo(float).eps * float(np.sum(np.abs(terms)))
    if abs(vdot) <= bound:
        return (
            f"dV/dt = {vdot:+.3g} is within {ROUNDOFF_FACTOR:g} eps x sum |terms| = {bound:.3g} "
            "(the floating-point error of evaluating it): not an obstruction"
        )
    return None
