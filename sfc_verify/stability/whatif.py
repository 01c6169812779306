"""What would have to change for the conditions to hold: one factor at a time, the others as given.

Each question is answered with the exact feasibility test of
:func:`sfc_verify.stability.conditions.feasible_gamma` (is there a gamma > 0 satisfying (63),
(78a), (78b) and (80)?) applied to modified inputs:

- ``slow_down``: the trajectory traversed kappa times slower, q_d(t / kappa): ||dq_d||_M / kappa,
  ||ddq_d||_M / kappa^2, and k_h1, k_h2 recomputed from the robot constants by the same monotone
  formulas as the bounds module
  (:meth:`sfc_verify.bounds.robot_constants.RobotConstants.residual_at`).
  Every condition gets easier as kappa grows, so the smallest sufficient kappa is found by
  bisection; the limit kappa -> infinity is evaluated exactly, and when even it fails, no slow-down
  helps.
- ``friction``: the smallest lambda_min{F_v} (raising every joint's viscous friction to at least
  that value, F_v -> max(F_v, f I), so lambda_max{F_v} = max(lambda_max{F_v}, f)). Not monotone in
  general (f raises c in (80) too): a log grid of 600 points from lambda_min{F_v} to 1e6 N m s/rad,
  then bisection on the first feasible cell; reported as found on that grid, not proven minimal.
- ``fuzzy_gain``: scaling every output singleton Y by s scales phi, hence alpha, zeta (exactly: phi
  is linear in Y with complementary sets), so lambda_min{A}, lambda_min{AB}, lambda_max{Z} scale by
  s. Same grid-plus-bisection search over s in [1, 1e6]. The resulting largest |phi| (s delta) is
  compared with the actuator limits.
- ``lambda_min_A_needed``: with everything else as given, the smallest lambda_min{A} for which (78a)
  and (80) can hold: max(k_h2, k_h2 + min over gamma in (0, gamma_78b) of (k_h2 + gamma c)^2 /
  (4 gamma (d - gamma e))); the minimiser gamma* = b d / (c d + 2 b e) is closed form.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from sfc_verify.stability.conditions import Quantity, feasible_gamma

GRID = 600
MAX_FACTOR = 1e6


@dataclass(frozen=True)
class TradeoffRow:
    """One row of the two-factor table: the SFC output scale s a feasible gamma needs."""

    kappa: float | str  #: slow-down factor ("inf": the trajectory at rest)
    lambda_min_Fv: float  #: N m s/rad
    s: float | None  #: None: no scale up to MAX_FACTOR suffices
    k_h1: float  #: N m s/rad, at this kappa
    k_h2: float  #: N m, at this kappa


@dataclass(frozen=True)
class WhatIf:
    """The answer to one what-if question."""

    id: str
    question: str
    value: float | None  # the factor / value that suffices (None: nothing in range does)
    unit: str
    feasible: bool
    method: str
    explanation: str
    details: dict[str, Any]

    @property
    def finite_value(self) -> float | None:
        """``value`` when it is a finite number, else None (as in the JSON record)."""
        return None if self.value is None or not math.isfinite(self.value) else self.value

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["value"] = self.finite_value
        return d


def _with(q: dict[str, Quantity], **values: float) -> dict[str, Quantity]:
    out = dict(q)
    for k, v in values.items():
        out[k] = replace(q[k], value=float(v), method="what-if", certified=q[k].certified)
    return out


def _ok(q: dict[str, Quantity]) -> bool:
    return not feasible_gamma(q).empty


def _first_feasible(
    pred: Callable[[float], bool], lo: float, hi: float, points: int = GRID
) -> tuple[float | None, str]:
    """Smallest x in [lo, hi] (log grid of ``points``, then bisection to 1e-9 relative) with pred(x)
    True."""
    if pred(lo):
        return lo, "already feasible"
    prev = lo
    for x in np.geomspace(lo, hi, points)[1:]:
        if pred(float(x)):
            a, b = prev, float(x)
            while b - a > 1e-9 * b:
                m = math.sqrt(a * b)
                a, b = (a, m) if pred(m) else (m, b)
            return (
                b,
                f"first feasible point on a {points}-point log grid in [{lo:.4g}, {hi:.4g}], "
                f"refined by bisection",
            )
        prev = float(x)
    return None, f"infeasible on every point of a {points}-point log grid in [{lo:.4g}, {hi:.4g}]"


def slow_down(q: dict[str, Quantity], residual: Callable[[float], tuple[float, float]]) -> WhatIf:
    """Smallest kappa >= 1 with a feasible gamma; ``residual(kappa) -> (k_h1, k_h2)`` for
    q_d(t/kappa)."""
    v = q["qd_dot_max"].value

    def at(kappa: float) -> dict[str, Quantity]:
        kh1, kh2 = residual(kappa)
        return _with(q, qd_dot_max=v / kappa if math.isfinite(kappa) else 0.0, k_h1=kh1, k_h2=kh2)

    kh1_inf, kh2_inf = residual(math.inf)
    limit = at(math.inf)
    gs_inf = feasible_gamma(limit)
    details = {
        "k_h1_limit": kh1_inf,
        "k_h2_limit": kh2_inf,
        "limit_explanation": gs_inf.explanation,
    }
    if gs_inf.empty:
        return WhatIf(
            "slow_down",
            "smallest slow-down factor kappa (q_d(t/kappa)) with a feasible gamma",
            None,
            "",
            False,
            "exact limit kappa -> infinity",
            "no slow-down suffices: even for kappa -> infinity (a trajectory at rest) "
            f"{gs_inf.explanation}; there k_h1 -> {kh1_inf:.4g} N m s/rad and k_h2 -> "
            f"{kh2_inf:.4g} N m, "
            "which is then made of the gravity terms alone (k_g and g_max: g(q_d) - g(q) does not "
            "vanish with speed)",
            details,
        )
    lo, hi = 1.0, 2.0
    if _ok(at(lo)):
        return WhatIf(
            "slow_down",
            "smallest slow-down factor kappa with a feasible gamma",
            1.0,
            "",
            True,
            "exact test at kappa = 1",
            "the conditions are feasible at the given speed",
            details,
        )
    while not _ok(at(hi)):
        lo, hi = hi, hi * 2.0
        if hi > 1e12:
            return WhatIf(
                "slow_down",
                "smallest slow-down factor kappa with a feasible gamma",
                None,
                "",
                False,
                "doubling search",
                "no kappa up to 1e12 suffices although the limit does",
                details,
            )
    while hi - lo > 1e-9 * hi:
        m = math.sqrt(lo * hi)
        lo, hi = (lo, m) if _ok(at(m)) else (m, hi)
    details.update({"qd_dot_max": v / hi, "k_h1": residual(hi)[0], "k_h2": residual(hi)[1]})
    return WhatIf(
        "slow_down",
        "smallest slow-down factor kappa with a feasible gamma",
        hi,
        "",
        True,
        "bisection on the exact feasibility test (monotone in kappa), relative tolerance 1e-9",
        f"traverse the trajectory {hi:.4g} times slower (velocities / {hi:.4g})",
        details,
    )


def friction(q: dict[str, Quantity]) -> WhatIf:
    """Smallest lambda_min{F_v} (F_v -> max(F_v, f I)) with a feasible gamma."""
    fmin, fmax = q["lambda_min_Fv"].value, q["lambda_max_Fv"].value

    def at(f: float) -> dict[str, Quantity]:
        return _with(q, lambda_min_Fv=f, lambda_max_Fv=max(fmax, f))

    f, how = _first_feasible(lambda x: _ok(at(x)), max(fmin, 1e-6), MAX_FACTOR)
    if f is None:
        gs = feasible_gamma(at(MAX_FACTOR))
        return WhatIf(
            "friction",
            "smallest lambda_min{F_v} with a feasible gamma",
            None,
            "N m s/rad",
            False,
            how,
            f"no viscous friction up to {MAX_FACTOR:g} N m s/rad suffices; at that value: "
            f"{gs.explanation}",
            {},
        )
    gs = feasible_gamma(at(f * (1 + 1e-6)))
    return WhatIf(
        "friction",
        "smallest lambda_min{F_v} with a feasible gamma",
        f,
        "N m s/rad",
        True,
        how,
        f"lambda_min{{F_v}} >= {f:.4g} N m s/rad (now {fmin:.4g}); then {gs.explanation}",
        {"gamma_set": gs.to_dict()},
    )


def fuzzy_gain(q: dict[str, Quantity], delta_max: float, effort_limits: list[float]) -> WhatIf:
    """Smallest scale s of the SFC output singletons with a feasible gamma."""
    A, AB, Z = q["lambda_min_A"].value, q["lambda_min_AB"].value, q["lambda_max_Z"].value

    def at(s: float) -> dict[str, Quantity]:
        return _with(q, lambda_min_A=s * A, lambda_min_AB=s * AB, lambda_max_Z=s * Z)

    s, how = _first_feasible(lambda x: _ok(at(x)), 1.0, MAX_FACTOR)
    if s is None:
        gs = feasible_gamma(at(MAX_FACTOR))
        nec = necessary_ad_bc(q)
        why = f"no scale up to {MAX_FACTOR:g} suffices; at that scale: {gs.explanation}"
        d = nec.details
        if d["d"] > 0 and A * d["d"] <= d["b"] * Z:
            why += (
                f". Scaling cannot help: (80) needs a d > b c for some gamma, and with Y scaled "
                f"by s this "
                f"needs lambda_min{{A}}/lambda_max{{Z}} = {A / Z:.4g} s/rad > "
                f"k_h2/(lambda_min{{F_v}} - k_h1) = "
                f"{d['b'] / d['d']:.4g} s/rad, a ratio the scale does not change"
            )
        return WhatIf(
            "fuzzy_gain",
            "smallest scale s of the SFC output singletons Y with a feasible gamma",
            None,
            "",
            False,
            how,
            why,
            {},
        )
    peak = s * delta_max
    over = [i + 1 for i, lim in enumerate(effort_limits) if peak > lim]
    note = (
        f"; the SFC alone would then command up to {peak:.4g} N m, beyond the torque limit of "
        f"joint(s) "
        f"{over}"
        if over
        else ""
    )
    return WhatIf(
        "fuzzy_gain",
        "smallest scale s of the SFC output singletons Y with a feasible gamma",
        s,
        "",
        True,
        how,
        f"scale every Y by {s:.4g} (lambda_min{{A}} {A:.4g} -> {s * A:.4g} N m){note}",
        {"lambda_min_A": s * A, "lambda_max_Z": s * Z, "peak_sfc_torque_N_m": peak},
    )


def necessary_ad_bc(q: dict[str, Quantity]) -> WhatIf:
    """A gamma-free necessary condition for (78a), (78b) and (80) together: a d > b c.

    From (b + gamma c)^2 >= 4 b gamma c (AM-GM), det Q3 > 0 implies a (d - gamma e) > b c, hence a d
    > b c (with a = lambda_min{A} - k_h2, b = k_h2, c = lambda_max{Z} + lambda_max{F_v} + k_h1 +
    k_C1 ||dq_d||_M, d = lambda_min{F_v} - k_h1; a, d > 0 by (78a), (78b))."""
    v = {k: x.value for k, x in q.items()}
    a = v["lambda_min_A"] - v["k_h2"]
    b = v["k_h2"]
    c = v["lambda_max_Z"] + v["lambda_max_Fv"] + v["k_h1"] + v["k_C1"] * v["qd_dot_max"]
    d = v["lambda_min_Fv"] - v["k_h1"]
    ok = a > 0 and d > 0 and a * d > b * c
    parts = f"a = {a:.4g} N m, b = {b:.4g} N m, c = {c:.4g} N m s/rad, d = {d:.4g} N m s/rad"
    return WhatIf(
        "necessary_ad_bc",
        "gamma-free necessary condition a > 0, d > 0, a d > b c",
        a * d - b * c,
        "N^2 m^2 s/rad",
        bool(ok),
        "closed form (AM-GM on (80))",
        ("satisfied: " if ok else "violated, so no gamma can satisfy (78a), (78b), (80) together: ")
        + parts,
        {"a": a, "b": b, "c": c, "d": d},
    )


def lambda_min_A_needed(q: dict[str, Quantity]) -> WhatIf:
    """Smallest lambda_min{A} that (78a) and (80) allow, the rest as given (gamma free in (0,
    gamma_78b))."""
    v = {k: x.value for k, x in q.items()}
    b = v["k_h2"]
    c = v["lambda_max_Z"] + v["lambda_max_Fv"] + v["k_h1"] + v["k_C1"] * v["qd_dot_max"]
    d = v["lambda_min_Fv"] - v["k_h1"]
    e = v["n"] * v["k_C1"] + v["lambda_max_M"]
    if d <= 0:
        return WhatIf(
            "lambda_min_A_needed",
            "smallest lambda_min{A} that (78a) and (80) allow",
            None,
            "N m",
            False,
            "closed form",
            f"(78b) fails for every gamma (lambda_min{{F_v}} = {v['lambda_min_Fv']:.4g} <= "
            f"k_h1 = {v['k_h1']:.4g} N m s/rad): no lambda_min{{A}} makes (80) meaningful",
            {},
        )
    g_star = b * d / (c * d + 2 * b * e)
    need = b + (b + g_star * c) ** 2 / (4 * g_star * (d - g_star * e))
    return WhatIf(
        "lambda_min_A_needed",
        "smallest lambda_min{A} that (78a) and (80) allow",
        need,
        "N m",
        True,
        "closed form: minimiser gamma* = b d / (c d + 2 b e) of the right-hand side of (80)",
        f"lambda_min{{A}} > {need:.4g} N m (now {v['lambda_min_A']:.4g}), reached at gamma* = "
        f"{g_star:.4g} 1/s; "
        "(63) must then hold at gamma* too",
        {"gamma_star": g_star},
    )


def fuzzy_gain_tradeoff(
    q: dict[str, Quantity],
    residual: Callable[[float], tuple[float, float]],
    kappas: tuple[float, ...] = (1, 2, 5, 10, 20, 50, 100, math.inf),
    frictions: tuple[float, ...] = (1, 10, 100, 1000, 10000),
) -> WhatIf:
    """Two factors at a time: the smallest SFC output scale s with a feasible gamma, for each
    slow-down kappa (friction as given) and for each raised viscous friction f (F_v -> max(F_v, f
    I), speed as given)."""
    A, AB, Z = q["lambda_min_A"].value, q["lambda_min_AB"].value, q["lambda_max_Z"].value
    v = q["qd_dot_max"].value
    fmax = q["lambda_max_Fv"].value

    def s_needed(base: dict[str, Quantity]) -> float | None:
        def at(x: float) -> dict[str, Quantity]:
            return _with(base, lambda_min_A=x * A, lambda_min_AB=x * AB, lambda_max_Z=x * Z)

        return _first_feasible(lambda x: _ok(at(x)), 1.0, MAX_FACTOR, points=200)[0]

    rows = []
    for kappa in kappas:
        kh1, kh2 = residual(kappa)
        base = _with(q, qd_dot_max=0.0 if math.isinf(kappa) else v / kappa, k_h1=kh1, k_h2=kh2)
        rows.append(
            TradeoffRow(
                kappa=kappa if math.isfinite(kappa) else "inf",
                lambda_min_Fv=q["lambda_min_Fv"].value,
                s=s_needed(base),
                k_h1=kh1,
                k_h2=kh2,
            )
        )
    for kappa in (1.0, 10.0, math.inf):
        kh1, kh2 = residual(kappa)
        for f in frictions:
            if f <= q["lambda_min_Fv"].value:
                continue
            base = _with(
                q,
                qd_dot_max=0.0 if math.isinf(kappa) else v / kappa,
                k_h1=kh1,
                k_h2=kh2,
                lambda_min_Fv=f,
                lambda_max_Fv=max(fmax, f),
            )
            rows.append(
                TradeoffRow(
                    kappa=kappa if math.isfinite(kappa) else "inf",
                    lambda_min_Fv=f,
                    s=s_needed(base),
                    k_h1=kh1,
                    k_h2=kh2,
                )
            )
    ok = [(r.s, r) for r in rows if r.s is not None]
    if ok:
        s_best, best = min(ok, key=lambda sr: sr[0])
        expl = (
            f"feasible combinations exist; the smallest scale in this table is s = {s_best:.4g} "
            f"at kappa = {best.kappa}, lambda_min{{F_v}} = {best.lambda_min_Fv:.4g} N m s/rad"
        )
    else:
        expl = "no combination in this table is feasible with a scale s <= 1e6"
    return WhatIf(
        "tradeoff",
        "smallest SFC output scale s with a feasible gamma, for given slow-down kappa or "
        "viscous friction lambda_min{F_v}",
        None if not ok else min(sr[0] for sr in ok),
        "",
        bool(ok),
        f"per row: {GRID}-point log grid in s in [1, {MAX_FACTOR:g}] + bisection",
        expl,
        {"rows": rows},
    )
