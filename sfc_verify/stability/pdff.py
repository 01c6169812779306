"""Sufficient conditions for global uniform asymptotic stability of PD plus feedforward (the
paper's baseline, eq. (17)), their margins, the feasible set of gamma and the verdict.

The theorem implemented (Santibáñez & Kelly, Robotica 2001, 19, 11-19; Kelly, Santibáñez & Loría,
*Control of Robot Manipulators in Joint Space*, Springer 2005, the chapter on PD control with
feedforward), restated with the bounds the paper (section 5) uses for SFC+ANN, so that the two
verdicts rest on the same constants and the same bounding steps. The book's printed statement was
not at hand when this module was written: the conditions below are derived here, term by term,
from the Lyapunov function and the bound (10); each step is a valid inequality, so they are
sufficient whatever the book's constants (which may be more or less conservative):

    tau = K_p q~ + K_v dq~ + M(q_d) ddq_d + C(q_d, dq_d) dq_d + g(q_d) + F_v dq_d,   q~ = q_d - q,

with K_p, K_v diagonal positive definite, gives the closed loop

    M(q) ddq~ = -K_p q~ - D dq~ - C(q, dq) dq~ - h(t, q~, dq~),   D = K_v + F_v,

h the residual dynamics (7), ||h|| <= k_h1 ||dq~|| + k_h2 ||tanh q~|| (10). With the Lyapunov
function (a strict one: the cross term makes its derivative negative definite)

    V = 1/2 dq~^T M(q) dq~ + 1/2 q~^T K_p q~ + gamma tanh(q~)^T M(q) dq~,

the origin [q~, dq~] = 0 is globally uniformly asymptotically stable if some gamma > 0 satisfies

    (P63)  gamma < sqrt(lambda_min{M} lambda_min{K_p}) / lambda_max{M}     (V positive definite)
    (P78a) lambda_min{K_p} > k_h2                                          (a > 0)
    (P78b) lambda_min{D} > gamma (n k_C1 + lambda_max{M}) + k_h1           (d - gamma e > 0)
    (P80)  lambda_min{K_p} > k_h2 + (k_h2 + gamma c)^2 /
                             (4 gamma (lambda_min{D} - k_h1 - gamma (n k_C1 + lambda_max{M})))
                                                                           (det Q > 0)

with c = lambda_max{D} + k_h1 + k_C1 ||dq_d||_M. (P63): 1/2 q~^T K_p q~ >= 1/2 lambda_min{K_p}
||tanh q~||^2 and |gamma tanh^T M dq~| <= gamma lambda_max{M} ||tanh q~|| ||dq~||, so V is bounded
below by a quadratic form in (||tanh q~||, ||dq~||) that is positive definite under (P63). The
derivative is bounded term by term (x1 = ||tanh q~||, x2 = ||dq~||; Property 3, dM/dt = C + C^T):

    -gamma tanh^T K_p q~        <= -gamma lambda_min{K_p} x1^2    (x tanh x >= tanh^2 x, K_p diag.)
    -dq~^T D dq~               <= -lambda_min{D} x2^2
    -gamma tanh^T D dq~         <=  gamma lambda_max{D} x1 x2
    -dq~^T h                   <=  k_h1 x2^2 + k_h2 x1 x2                           (10)
    -gamma tanh^T h            <=  gamma k_h1 x1 x2 + gamma k_h2 x1^2               (10)
     gamma tanh^T C^T(q,dq) dq~ <=  gamma k_C1 ||dq_d||_M x1 x2 + gamma n k_C1 x2^2 (x1 <= n)
     gamma dq~^T sech^2 M dq~    <=  gamma lambda_max{M} x2^2

so dV/dt <= -gamma [x1 x2] Q [x1 x2]^T with Q = [[a, -(b/gamma + c)/2], [-(b/gamma + c)/2,
d/gamma - e]], a = lambda_min{K_p} - k_h2, b = k_h2, d = lambda_min{D} - k_h1, e = n k_C1 +
lambda_max{M}: the paper's Q3 with lambda_min{A} -> lambda_min{K_p}, F_v -> K_v + F_v and no
sector term Z (the PD's rate action is linear and sits in D). The book states the theorem for a
friction-free model (D = K_v); the viscous friction of the model, compensated in the feedforward
by F_v dq_d, only adds to the damping. Coulomb friction and torque saturation are ignored, as in
the paper's analysis and in the book's: the verdict says nothing about a clipped loop.

gamma is a free parameter of the proof (the controller has none): the conditions hold for the
gains when the feasible set of gamma > 0 is not empty. The conditions are evaluated at one gamma
of that set (:func:`chosen_gamma`), or, when it is empty, at the gamma that shows the failure.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import mpmath
import numpy as np
import sympy as sp

from sfc_verify.bounds.robot_constants import RobotConstants
from sfc_verify.jsonout import JsonRecord
from sfc_verify.stability.conditions import (
    Condition,
    GammaSet,
    LooseBound,
    Quantity,
    Verdict,
    gamma_interval,
    make_condition,
    variant_status,
    widest_loose,
)
from sfc_verify.stability.inputs import attained_robot, robot_quantities
from sfc_verify.stability.lyapunov import quadratic_form

CONTROLLER = "pd-ff"

#: Inputs of the PD+FF conditions and their units.
INPUTS = {
    "lambda_min_M": "kg m^2",
    "lambda_max_M": "kg m^2",
    "k_C1": "kg m^2",
    "k_h1": "N m s/rad",
    "k_h2": "N m",
    "qd_dot_max": "rad/s",
    "lambda_min_Kp": "N m/rad",
    "lambda_min_D": "N m s/rad",
    "lambda_max_D": "N m s/rad",
    "n": "",
}

# -- the derivation (SymPy) -------------------------------------------------------------------
gamma, kp, d_min, d_max, k_h1, k_h2, k_C1, qd_dot, lam_M_max, n = sp.symbols(
    "gamma lambda_Kp D_min D_max k_h1 k_h2 k_C1 qd_dot lambda_M_max n", positive=True
)
x1, x2 = sp.symbols("x1 x2", nonnegative=True)
ARGS = (gamma, kp, d_min, d_max, k_h1, k_h2, k_C1, qd_dot, lam_M_max, n)
ARG_NAMES = (
    "gamma",
    "lambda_min_Kp",
    "lambda_min_D",
    "lambda_max_D",
    "k_h1",
    "k_h2",
    "k_C1",
    "qd_dot_max",
    "lambda_max_M",
    "n",
)


@dataclass(frozen=True)
class Derivation:
    """The summed bound of dV/dt, Q, its entries a..e and the conditions (as ``expr > 0``)."""

    bound: sp.Expr
    Q: sp.Matrix
    a: sp.Expr
    b: sp.Expr
    c: sp.Expr
    d: sp.Expr
    e: sp.Expr
    cond_78b: sp.Expr  # d - gamma e > 0
    rhs_80: sp.Expr  # (P80): lambda_min{K_p} > rhs_80 (when (P78b) holds)
    det_poly: sp.Expr  # 4 gamma^2 det Q: a polynomial in gamma, > 0 <=> (P80) under (P78b)


def term_bounds() -> list[sp.Expr]:
    """The right-hand sides of the term-by-term inequalities of the module docstring."""
    return [
        -gamma * kp * x1**2,
        -d_min * x2**2,
        gamma * d_max * x1 * x2,
        k_h1 * x2**2 + k_h2 * x1 * x2,
        gamma * k_h1 * x1 * x2 + gamma * k_h2 * x1**2,
        gamma * k_C1 * qd_dot * x1 * x2 + gamma * n * k_C1 * x2**2,
        gamma * lam_M_max * x2**2,
    ]


@lru_cache(maxsize=1)
def derive() -> Derivation:
    """Read Q off the summed bound (dV/dt <= -gamma x^T Q x) and derive its conditions."""
    bound = sp.expand(sum(term_bounds()))
    Q = quadratic_form(bound, x1, x2, gamma)
    a, b = kp - k_h2, k_h2
    c = d_max + k_h1 + k_C1 * qd_dot
    d, e = d_min - k_h1, n * k_C1 + lam_M_max
    grouped = sp.Matrix([[a, -(b / gamma + c) / 2], [-(b / gamma + c) / 2, d / gamma - e]])
    assert sp.simplify(Q - grouped) == sp.zeros(2, 2)
    det = sp.together(Q.det())
    slope = sp.diff(det, kp)  # det is affine in lambda_min{K_p}, slope d/gamma - e
    rhs_80 = sp.simplify(kp - det / slope)
    det_poly = sp.expand(sp.simplify(det * 4 * gamma**2))
    return Derivation(bound, Q, a, b, c, d, e, sp.expand(Q[1, 1] * gamma), rhs_80, det_poly)


@lru_cache(maxsize=1)
def _compiled() -> dict[str, Any]:
    der = derive()
    f: dict[str, Any] = {
        k: sp.lambdify(ARGS, getattr(der, k), "mpmath") for k in ("c", "e", "rhs_80")
    }
    f["poly"] = [
        sp.lambdify(ARGS[1:], cf, "mpmath") for cf in sp.Poly(der.det_poly, gamma).all_coeffs()
    ]
    return f


# -- the inputs ---------------------------------------------------------------------------------
def pdff_inputs(
    constants: RobotConstants,
    kp_gain: np.ndarray,
    kv_gain: np.ndarray,
    viscous: np.ndarray,
    variant: str,
) -> dict[str, Quantity]:
    """The inputs for one variant of the robot constants (each on its safe side: the rigorous
    end of its enclosure) and the gains.

    Args:
        kp_gain: K_p diagonal (N m/rad), from ``[controllers.pd_ff]``.
        kv_gain: K_v diagonal (N m s/rad).
        viscous: the model's viscous friction F_v per joint (N m s/rad, URDF or [robot.joints]).
        variant: "book" or "tight".
    """
    q = robot_quantities(constants, variant)
    kp_a, kv_a, fv = (np.asarray(x, dtype=float) for x in (kp_gain, kv_gain, viscous))
    D = kv_a + fv
    pd = "scenario [controllers.pd_ff]"
    q["lambda_min_Kp"] = Quantity(
        "lambda_min_Kp", float(kp_a.min()), "N m/rad", "given", True, "", pd + " kp: min K_p,i"
    )
    src_d = pd + " kv + URDF <dynamics damping>: K_v,i + F_v,i"
    q["lambda_min_D"] = Quantity(
        "lambda_min_D", float(D.min()), "N m s/rad", "given", True, "", src_d + " (min)"
    )
    q["lambda_max_D"] = Quantity(
        "lambda_max_D", float(D.max()), "N m s/rad", "given", True, "", src_d + " (max)"
    )
    q["n"] = Quantity("n", float(len(D)), "", "given", True, "", "URDF")
    assert set(q) == set(INPUTS)
    return q


def _values(q: dict[str, Quantity]) -> dict[str, float]:
    missing = [k for k in INPUTS if k not in q]
    if missing:
        raise KeyError(f"missing PD+FF condition inputs: {missing}")
    return {k: q[k].value for k in INPUTS}


def _mp(v: dict[str, float], g: float | None) -> list:
    rest = [mpmath.mpf(v[k]) for k in ARG_NAMES[1:]]
    return rest if g is None else [mpmath.mpf(g)] + rest


# -- the feasible gamma set and the conditions --------------------------------------------------
def feasible_gamma(q: dict[str, Quantity]) -> GammaSet:
    """All gamma > 0 for which (P63), (P78a), (P78b) and (P80) hold (closed form, 50 digits)."""
    mpmath.mp.dps = 50
    f = _compiled()
    v = _values(q)
    args = _mp(v, None)
    g63 = mpmath.sqrt(mpmath.mpf(v["lambda_min_M"]) * v["lambda_min_Kp"]) / v["lambda_max_M"]
    e = f["e"](0, *args)
    d = mpmath.mpf(v["lambda_min_D"]) - v["k_h1"]
    g78b = d / e if d > 0 else None
    holds_78a = v["lambda_min_Kp"] > v["k_h2"]
    c2, c1, c0 = (cf(*args) for cf in f["poly"])
    return gamma_interval(
        g63,
        g78b,
        (c2, c1, c0),
        tag="P",
        fail_78a=None
        if holds_78a
        else f"(P78a) fails for every gamma: lambda_min{{K_p}} = {v['lambda_min_Kp']:.6g} <= "
        f"k_h2 = {v['k_h2']:.6g} N m",
        fail_78b=f"(P78b) fails for every gamma > 0: lambda_min{{K_v + F_v}} = "
        f"{v['lambda_min_D']:.6g} <= k_h1 = {v['k_h1']:.6g} N m s/rad",
        method="closed form in gamma (bounds of (P63), (P78b); roots of the quadratic of (P80)), "
        "50 digits",
    )


def chosen_gamma(gs: GammaSet) -> tuple[float, str]:
    """The gamma (1/s) the conditions are shown at, and why: the geometric mean of the feasible
    interval when there is one; otherwise half the smaller of the (P63) and (P78b) bounds (or
    half the (P63) bound when (P78b) holds for no gamma)."""
    if gs.intervals:
        lo, hi = gs.intervals[0]
        g = math.sqrt(lo * hi) if lo > 0 else 0.5 * hi
        return g, "the geometric mean of the feasible interval"
    cap = gs.gamma_63 if gs.gamma_78b is None else min(gs.gamma_63, gs.gamma_78b)
    return 0.5 * cap, "no gamma > 0 is feasible: shown at half the (P63)/(P78b) bound"


def evaluate(q: dict[str, Quantity], g: float) -> list[Condition]:
    """(P63), (P78a), (P78b), (P80) at gamma = ``g`` (1/s)."""
    mpmath.mp.dps = 50
    f = _compiled()
    v = _values(q)
    args = _mp(v, g)
    cert = lambda names: all(q[k].certified for k in names if k != "gamma")  # noqa: E731
    out = []
    names63 = ("gamma", "lambda_min_M", "lambda_min_Kp", "lambda_max_M")
    g63 = math.sqrt(v["lambda_min_M"] * v["lambda_min_Kp"]) / v["lambda_max_M"]
    out.append(
        make_condition(
            "P63",
            "Lyapunov function positive definite",
            r"0 < \gamma < \frac{\sqrt{\lambda_{\min}\{M\}\,\lambda_{\min}\{K_p\}}}"
            r"{\lambda_{\max}\{M\}}",
            g,
            g63,
            "<",
            names63,
            cert(names63),
        )
    )
    names78a = ("lambda_min_Kp", "k_h2")
    out.append(
        make_condition(
            "P78a",
            "a > 0",
            r"\lambda_{\min}\{K_p\} > k_{h2}",
            v["lambda_min_Kp"],
            v["k_h2"],
            ">",
            names78a,
            cert(names78a),
        )
    )
    names78b = ("lambda_min_D", "gamma", "n", "k_C1", "lambda_max_M", "k_h1")
    c78b = make_condition(
        "P78b",
        "d - gamma e > 0",
        r"\lambda_{\min}\{K_v + F_v\} > \gamma\,(n\,k_{C1} + \lambda_{\max}\{M\}) + k_{h1}",
        v["lambda_min_D"],
        float(g * f["e"](*args) + v["k_h1"]),
        ">",
        names78b,
        cert(names78b),
    )
    out.append(c78b)
    names80 = tuple(k for k in INPUTS if k != "lambda_min_M") + ("gamma",)
    latex80 = (
        r"\lambda_{\min}\{K_p\} > k_{h2} + \frac{(k_{h2} + \gamma c)^2}"
        r"{4\gamma\,(\lambda_{\min}\{K_v + F_v\} - \gamma\,(n k_{C1} + \lambda_{\max}\{M\})"
        r" - k_{h1})}"
    )
    if c78b.status != "holds":
        out.append(
            Condition(
                "P80",
                "det Q > 0",
                latex80,
                v["lambda_min_Kp"],
                math.nan,
                ">",
                math.nan,
                math.nan,
                "void",
                names80,
                cert(names80),
                note="void: (P78b) fails, so the denominator of (P80) is not positive",
            )
        )
    else:
        # gamma = 0 is shown when (P63) admits no gamma > 0 (lambda_min{M} = 0: the 7-joint arms'
        # lower end): (k_h2 + gamma c)^2 / (4 gamma (...)) -> infinity as gamma -> 0+
        at_zero = g <= 0.0
        rhs80 = math.inf if at_zero else float(f["rhs_80"](*args))
        note80 = "at gamma = 0 (no gamma > 0 meets (P63)) the bound of (P80) is infinite"
        out.append(
            make_condition(
                "P80",
                "det Q > 0",
                latex80,
                v["lambda_min_Kp"],
                rhs80,
                ">",
                names80,
                cert(names80),
                note=note80 if at_zero else "",
            )
        )
    return out


# -- the record ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class BaselineVariant(JsonRecord):
    """The PD+FF conditions with one variant of the robot constants."""

    inputs: dict[str, Quantity]
    gamma: float  #: 1/s, where the conditions are shown
    gamma_rule: str
    conditions: list[Condition]
    gamma_set: GammaSet


@dataclass(frozen=True)
class Baseline(JsonRecord):
    """The baseline controller's own verdict (``check --json`` key ``baseline``)."""

    controller: str
    theorem: str
    verdict: Verdict
    conditions: list[Condition]  #: of the variant the verdict rests on
    gamma_set: GammaSet  #: likewise
    variant: str
    per_variant: dict[str, BaselineVariant]
    assumptions: str


THEOREM = (
    "Santibáñez & Kelly 2001 / Kelly, Santibáñez & Loría 2005 (PD control with feedforward): "
    "global uniform asymptotic stability with V = 1/2 dq~^T M dq~ + 1/2 q~^T K_p q~ + gamma "
    "tanh(q~)^T M dq~ when some gamma > 0 meets (P63), (P78a), (P78b), (P80)"
)
ASSUMPTIONS = (
    "the analysis ignores torque saturation and Coulomb friction (as the paper's does): it says "
    "nothing about a loop whose torques are clipped"
)


def variant_result(q: dict[str, Quantity]) -> BaselineVariant:
    """The feasible gamma set, the gamma shown and the conditions there."""
    gs = feasible_gamma(q)
    g, rule = chosen_gamma(gs)
    return BaselineVariant(q, g, rule, evaluate(q, g), gs)


def baseline(
    constants: RobotConstants,
    kp_gain: np.ndarray,
    kv_gain: np.ndarray,
    viscous: np.ndarray,
    variants: tuple[str, ...] = ("book", "tight"),
    loose: dict[str, LooseBound] | None = None,
) -> Baseline:
    """PD+FF's verdict: proven when the conditions hold on certified constants of some variant
    (for a gamma of the feasible set), unproven when they hold only on constants not all
    certified; otherwise undecided (bound too loose) when some gamma > 0 meets all four on the
    attained ends of the tight enclosures (:func:`~sfc_verify.stability.inputs.attained_robot`:
    the computed bounds, not the gains, decide it; ``loose``: the wide enclosures and the setting
    that tightens each, named in the reason), else fails (as
    :func:`sfc_verify.stability.conditions.overall_verdict`)."""
    per = {
        v: variant_result(pdff_inputs(constants, kp_gain, kv_gain, viscous, v)) for v in variants
    }
    statuses = {v: variant_status(r.conditions) for v, r in per.items()}
    k = "tight" if "tight" in per else variants[0]
    if "proven" in statuses.values():
        k = next(k for k, s in statuses.items() if s == "proven")
        verdict = Verdict(
            "proven",
            f"all PD+FF conditions hold on certified {k} constants for gamma in "
            f"({per[k].gamma_set.intervals[0][0]:.4g}, {per[k].gamma_set.intervals[0][1]:.4g}) 1/s",
            statuses,
        )
    elif "unproven" in statuses.values():
        k = next(k for k, s in statuses.items() if s == "unproven")
        verdict = Verdict(
            "unproven",
            f"all PD+FF conditions hold with the {k} constants, but not all of them are "
            "certified (sampled values under-estimate suprema)",
            statuses,
        )
    else:
        failing = sorted({c.id for r in per.values() for c in r.conditions if c.status != "holds"})
        undecided = (
            _bound_too_loose(constants, kp_gain, kv_gain, viscous, per[k], loose or {})
            if "tight" in per
            else None
        )
        verdict = Verdict(
            "undecided" if undecided else "fails",
            undecided
            or "condition(s) "
            + ", ".join(f"({i})" for i in failing)
            + f" do not hold; {per[k].gamma_set.explanation}",
            statuses,
        )
    best = per[k]
    return Baseline(
        controller=CONTROLLER,
        theorem=THEOREM,
        verdict=verdict,
        conditions=best.conditions,
        gamma_set=best.gamma_set,
        variant=k,
        per_variant=per,
        assumptions=ASSUMPTIONS,
    )


def _bound_too_loose(
    constants: RobotConstants,
    kp_gain: np.ndarray,
    kv_gain: np.ndarray,
    viscous: np.ndarray,
    tight: BaselineVariant,
    loose: dict[str, LooseBound],
) -> str | None:
    """The reason of an "undecided" PD+FF verdict, or None when no gamma > 0 meets the four
    conditions even on the attained ends of the tight enclosures (values some configuration
    reaches: every valid constant is at least as bad, so the gains, not the bounds, fail)."""
    att = variant_result(
        attained_robot(constants, pdff_inputs(constants, kp_gain, kv_gain, viscous, "tight"))
    )
    if not att.gamma_set.intervals or any(c.status != "holds" for c in att.conditions):
        return None
    lo, hi = att.gamma_set.intervals[0]
    fails = [c for c in tight.conditions if c.status != "holds"]
    used = {u for c in fails for u in c.uses}
    words = f"({', '.join(c.id for c in fails)}) fail with the computed bounds"
    widest = widest_loose(sorted(used), loose)
    return (
        f"bound too loose: PD+FF conditions {words} but all hold on their attained ends for "
        f"gamma in ({lo:.4g}, {hi:.4g}) 1/s{widest}"
    )
