"""The output singletons Y1, Y2 of the SFC ``sfc-verify init`` writes, sized to condition (78a)
where the effort limits allow (rules: :mod:`sfc_verify.scenario.starter`'s docstring).

Property 7 for init's table (the paper's Table 2, singletons 0, +-Y1, +-Y2 with 0 < Y1 < Y2,
five sets per input with P0 = 0; SI, rad). The NB/NS and PS/PB rows and columns coincide, so for
q~ >= 0, with s1 = min(q~ / P1, 1) (P1: the error's first breakpoint) and s2 = min(|dq~| / P1',
1) (P1': the rate's),

    phi(q~, dq~) - phi(0, dq~) = s1 [(1 - s2) Y1 + s2 (Y2 - Y1)]   (dq~ >= 0)
                               = s1 Y1                            (dq~ <= 0),

and odd in q~. Its infimum over dq~ is s1 min(Y1, Y2 - Y1); s1 / tanh(q~) is at least 1 / P1 on
(0, P1] (q / tanh q increases from 1) and above 1 beyond, tending to 1 as q~ -> infinity. So

    alpha_i = min(Y1, Y2 - Y1) min(1, 1 / P1)   (N m, P1 in rad),

at most Y2 / 2 <= effort_i / 2 whatever P1. init keeps Y1 <= Y2 / 2 and P1 <= 0.5 rad, so its
alpha_i is Y1, and (78a) lambda_min{A} > k_h2 asks Y1_i > k_h2 on every joint.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Y1 at least this share of Y2 (and at most Y1_MAX_SHARE): today's rule's bounds
Y1_MIN_SHARE = 0.2
Y1_MAX_SHARE = 0.5
GRAVITY_FACTOR = 1.5  #: the acceleration rule's Y1 = 1.5 max(G_i, F_c,i)


def table_alpha(y1: np.ndarray, y2: np.ndarray, p1: np.ndarray) -> np.ndarray:
    """alpha_i of Property 7 (N m) for init's table: min(Y1, Y2 - Y1) min(1, 1 / P1), with
    Y1, Y2 in N m and the error's first breakpoint P1 in rad (module docstring)."""
    y1, y2, p1 = (np.asarray(x, dtype=float) for x in (y1, y2, p1))
    return np.minimum(y1, y2 - y1) * np.minimum(1.0, 1.0 / p1)


@dataclass(frozen=True)
class Outputs:
    """Y1, Y2 per joint (N m), the rule that set each (the scenario's comment) and the joints
    whose effort limit leaves (78a)'s target out of reach."""

    y1: np.ndarray
    y2: np.ndarray
    rules: tuple[str, ...]
    target: float | None  #: alpha* (N m); None: no k_h2 known, the acceleration rule alone
    short: tuple[int, ...] = ()  #: joints with effort_i < 2 alpha*: the acceleration rule kept


def sfc_outputs(
    need: np.ndarray,
    gravity: np.ndarray,
    coulomb: np.ndarray,
    effort: np.ndarray,
    target: float | None,
) -> Outputs:
    """Y1, Y2 (N m) per joint. The acceleration rule: Y2 = min(effort_i, 2 need_i) (``need``:
    the torque the joint needs), Y1 = 1.5 max(G_i, F_c,i) within [0.2, 0.5] Y2. Where Y1 < alpha*
    (``target``, N m; alpha_i = Y1 for init's partitions, module docstring): Y1 = alpha* and
    Y2 = max(Y2, 2 alpha*) when 2 alpha* fits the effort limit (always without one), else the
    acceleration rule is kept and the joint is in ``short``."""
    effort = np.asarray(effort, dtype=float)
    y2 = np.where(np.isfinite(effort), np.minimum(effort, 2.0 * need), 2.0 * need)
    y1 = np.clip(
        GRAVITY_FACTOR * np.maximum(gravity, coulomb), Y1_MIN_SHARE * y2, Y1_MAX_SHARE * y2
    )
    accel = [
        f"Y2 = min(effort limit, 2 x the {need[i]:.4g} N m the joint needs: gravity + inertia x "
        f"acceleration + friction); Y1 = {GRAVITY_FACTOR:g} max(gravity {gravity[i]:.3g}, Coulomb "
        f"{coulomb[i]:.3g}) in [{Y1_MIN_SHARE:g}, {Y1_MAX_SHARE:g}] Y2"
        for i in range(len(y1))
    ]
    if target is None:
        return Outputs(y1, y2, tuple(accel), None)
    met = y1 >= target
    # no effort limit (inf): always fits; a non-finite target fits nowhere
    fits = np.isfinite(target) & ~(2.0 * target > effort)
    raise_ = ~met & fits
    y2_accel = y2
    y1 = np.where(raise_, target, y1)
    y2 = np.where(raise_, np.maximum(y2, 2.0 * target), y2)
    rules = []
    for i in range(len(y1)):
        if met[i]:
            rules.append(f"{accel[i]}; that gives alpha_i = Y1 >= alpha* = {target:.4g} N m (78a)")
        elif raise_[i]:
            limit = (
                f"within the effort limit {effort[i]:.4g} N m"
                if np.isfinite(effort[i])
                else "no effort limit: alpha* is always reachable"
            )
            rules.append(
                f"Y1 = alpha* = {target:.4g} N m for (78a) (alpha_i = Y1); Y2 = the larger of 2 "
                f"alpha* and the acceleration rule's {y2_accel[i]:.4g} N m (Y1 <= Y2/2), {limit}"
            )
        else:
            rules.append(
                f"{accel[i]}; (78a) out of reach: alpha_i <= Y2/2 <= {effort[i]:.4g}/2 N m, below "
                f"alpha* = {target:.4g} N m (it would need an effort limit of "
                f"{2 * target:.4g} N m)"
            )
    short = tuple(int(i) for i in np.flatnonzero(~met & ~fits))
    return Outputs(y1, y2, tuple(rules), float(target), short)
