"""The sufficient stability conditions (63), (78a), (78b), (80) of the paper, the feasible set of
gamma, and the verdict.

Inputs are :class:`Quantity` records: the robot constants (lambda{M}, k_C1, k_h1, k_h2, ||dq_d||_M)
of one variant (book or tight), the SFC constants (lambda_min{A} = min alpha_i, lambda_min{AB} = min
alpha_i beta_i, lambda_max{Z} = max zeta_i), the friction (lambda{F_v}) and the gain gamma. Every
quantity is taken on its safe side: the certified upper end of an enclosure for a supremum, the
certified lower end for an infimum.

The conditions are rational in gamma; the set of gamma > 0 satisfying all of them is computed from
their closed forms (the bounds of (63) and (78b), the roots of the quadratic polynomial that (80) is
equivalent to when (78b) holds), in 50-digit arithmetic, not by scanning.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from functools import lru_cache
from typing import Any

import mpmath
import sympy as sp

from sfc_verify.stability import lyapunov as L

#: Inputs of the conditions and their units.
INPUTS = {
    "lambda_min_M": "kg m^2",
    "lambda_max_M": "kg m^2",
    "k_C1": "kg m^2",
    "k_h1": "N m s/rad",
    "k_h2": "N m",
    "qd_dot_max": "rad/s",
    "lambda_min_A": "N m",
    "lambda_min_AB": "N m",
    "lambda_max_Z": "N m s/rad",
    "lambda_min_Fv": "N m s/rad",
    "lambda_max_Fv": "N m s/rad",
    "gamma": "1/s",
    "n": "",
}


@dataclass(frozen=True)
class Quantity:
    """One input value with its provenance."""

    name: str
    value: float
    unit: str
    method: str  # closed_form, interval, sos, sampled, given (URDF/scenario), ...
    certified: bool  # True when the value is a proven bound (or an exact given number)
    variant: str = ""  # book / tight for robot constants
    source: str = ""  # where it came from (URDF, scenario, SFC, bounds)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class Condition:
    """One condition ``lhs > rhs`` (or ``lhs < rhs`` for (63)), evaluated."""

    id: str
    title: str
    latex: str
    lhs: float
    rhs: float
    relation: str  # ">" or "<"
    margin: float  # lhs - rhs for ">", rhs - lhs for "<"; > 0 means it holds
    relative_margin: float  # margin / |rhs|
    status: str  # holds | fails | void
    uses: tuple[str, ...]
    certified: bool  # every quantity used is certified
    note: str = ""

    @property
    def display_status(self) -> str:
        if self.status == "holds" and not self.certified:
            return "holds (not proven)"
        return self.status

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["display_status"] = self.display_status
        d["uses"] = list(self.uses)
        return {k: _json_float(v) for k, v in d.items()}


@dataclass(frozen=True)
class GammaSet:
    """The set of gamma > 0 (1/s) for which all conditions hold: a union of open intervals."""

    intervals: tuple[tuple[float, float], ...]
    gamma_63: float  # (63): gamma < gamma_63
    gamma_78b: float | None  # (78b): gamma < gamma_78b (None: no gamma > 0)
    roots_80: tuple[float, float] | None  # (80) holds strictly between these (None: nowhere)
    holds_78a: bool
    explanation: str
    method: str = (
        "closed form in gamma (bounds of (63), (78b); roots of the quadratic of (80)), 50 digits"
    )

    @property
    def empty(self) -> bool:
        return not self.intervals

    def contains(self, g: float) -> bool:
        return any(lo < g < hi for lo, hi in self.intervals)

    def to_dict(self) -> dict[str, Any]:
        return {
            "intervals": [list(iv) for iv in self.intervals],
            "empty": self.empty,
            "gamma_63": self.gamma_63,
            "gamma_78b": self.gamma_78b,
            "roots_80": list(self.roots_80) if self.roots_80 else None,
            "holds_78a": self.holds_78a,
            "explanation": self.explanation,
            "method": self.method,
            "unit": "1/s",
        }


def _json_float(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return str(v)
    return v


@lru_cache(maxsize=1)
def _compiled():
    """Lambdified entries a..e, rhs of (80) and the coefficients of its polynomial in gamma."""
    der = L.derive()
    args = [
        L.SYMBOLS[k]
        for k in (
            "gamma",
            "lambda_min_A",
            "lambda_max_Z",
            "lambda_min_Fv",
            "lambda_max_Fv",
            "k_h1",
            "k_h2",
            "k_C1",
            "qd_dot_max",
            "lambda_max_M",
            "n",
        )
    ]
    f = {
        name: sp.lambdify(args, getattr(der, name), "mpmath")
        for name in ("a", "b", "c", "d", "e", "rhs_80")
    }
    coeffs = sp.Poly(der.det_poly, L.gamma).all_coeffs()  # highest degree first
    no_gamma = args[1:]
    f["poly"] = [sp.lambdify(no_gamma, cf, "mpmath") for cf in coeffs]
    return f, der


def _vals(q: dict[str, Quantity]) -> dict[str, float]:
    missing = [k for k in INPUTS if k not in q]
    if missing:
        raise KeyError(f"missing condition inputs: {missing}")
    return {k: q[k].value for k in INPUTS}


def _args(v: dict[str, float], gamma: float | None = None) -> list:
    keys = (
        "lambda_min_A",
        "lambda_max_Z",
        "lambda_min_Fv",
        "lambda_max_Fv",
        "k_h1",
        "k_h2",
        "k_C1",
        "qd_dot_max",
        "lambda_max_M",
        "n",
    )
    rest = [mpmath.mpf(v[k]) for k in keys]
    return rest if gamma is None else [mpmath.mpf(gamma)] + rest


def evaluate(q: dict[str, Quantity]) -> list[Condition]:
    """Evaluate (63), (78a), (78b), (80) at the given inputs (including ``gamma``)."""
    mpmath.mp.dps = 50
    f, _ = _compiled()
    v = _vals(q)
    g = v["gamma"]
    args = _args(v, g)
    e = f["e"](*args)
    cert = lambda names: all(q[k].certified for k in names)  # noqa: E731

    out = []
    names63 = ("gamma", "lambda_min_M", "lambda_min_AB", "lambda_max_M")
    g63 = math.sqrt(v["lambda_min_M"] * v["lambda_min_AB"]) / v["lambda_max_M"]
    out.append(
        make_condition(
            "63",
            "Lyapunov function positive definite",
            r"0 < \gamma < "
            r"\frac{\sqrt{\lambda_{\min}\{M\}\,\lambda_{\min}\{AB\}}}{\lambda_{\max}\{M\}}",
            g,
            g63,
            "<",
            names63,
            cert(names63),
        )
    )
    names78a = ("lambda_min_A", "k_h2")
    out.append(
        make_condition(
            "78a",
            "a > 0",
            r"\lambda_{\min}\{A\} > k_{h2}",
            v["lambda_min_A"],
            v["k_h2"],
            ">",
            names78a,
            cert(names78a),
        )
    )
    names78b = ("lambda_min_Fv", "gamma", "n", "k_C1", "lambda_max_M", "k_h1")
    rhs78b = float(g * e + v["k_h1"])
    c78b = make_condition(
        "78b",
        "d - gamma e > 0",
        r"\lambda_{\min}\{F_v\} > \gamma\,(n\,k_{C1} + \lambda_{\max}\{M\}) + k_{h1}",
        v["lambda_min_Fv"],
        rhs78b,
        ">",
        names78b,
        cert(names78b),
    )
    out.append(c78b)
    names80 = (
        "lambda_min_A",
        "k_h2",
        "gamma",
        "lambda_max_Z",
        "lambda_max_Fv",
        "k_h1",
        "k_C1",
        "qd_dot_max",
        "lambda_min_Fv",
        "n",
        "lambda_max_M",
    )
    latex80 = (
        r"\lambda_{\min}\{A\} > k_{h2} + \frac{(k_{h2} + \gamma c)^2}"
        r"{4\gamma\,(\lambda_{\min}\{F_v\} - \gamma\,(n k_{C1} + \lambda_{\max}\{M\}) - k_{h1})}"
    )
    if c78b.status != "holds":
        out.append(
            Condition(
                "80",
                "det Q3 > 0",
                latex80,
                v["lambda_min_A"],
                math.nan,
                ">",
                math.nan,
                math.nan,
                "void",
                names80,
                cert(names80),
                note="void: (78b) fails, so the denominator of (80) is not positive",
            )
        )
    else:
        out.append(
            make_condition(
                "80",
                "det Q3 > 0",
                latex80,
                v["lambda_min_A"],
                float(f["rhs_80"](*args)),
                ">",
                names80,
                cert(names80),
            )
        )
    return out


def make_condition(cid, title, latex, lhs, rhs, rel, uses, certified, note="") -> Condition:
    """A condition ``lhs rel rhs`` with its margin and status (holds when the margin is > 0)."""
    margin = (lhs - rhs) if rel == ">" else (rhs - lhs)
    rel_margin = margin / abs(rhs) if rhs not in (0.0,) and math.isfinite(rhs) else math.nan
    status = "holds" if margin > 0 else "fails"
    return Condition(
        cid,
        title,
        latex,
        float(lhs),
        float(rhs),
        rel,
        float(margin),
        float(rel_margin),
        status,
        tuple(uses),
        bool(certified),
        note,
    )


def feasible_gamma(q: dict[str, Quantity]) -> GammaSet:
    """All gamma > 0 for which (63), (78a), (78b) and (80) hold, with the other inputs fixed."""
    mpmath.mp.dps = 50
    f, _ = _compiled()
    v = _vals(q)
    args = _args(v)
    g63 = mpmath.sqrt(mpmath.mpf(v["lambda_min_M"]) * v["lambda_min_AB"]) / v["lambda_max_M"]
    a = f["a"](0, *args)
    d = f["d"](0, *args)
    e = f["e"](0, *args)
    g78b = d / e if d > 0 else None
    holds_78a = a > 0
    c2, c1, c0 = (cf(*args) for cf in f["poly"])  # det_poly = c2 gamma^2 + c1 gamma + c0
    return gamma_interval(
        g63,
        g78b,
        (c2, c1, c0),
        tag="",
        fail_78a=None
        if holds_78a
        else f"(78a) fails for every gamma: lambda_min{{A}} = {v['lambda_min_A']:.6g} <= k_h2 = "
        f"{v['k_h2']:.6g} N m",
        fail_78b=f"(78b) fails for every gamma > 0: lambda_min{{F_v}} = {v['lambda_min_Fv']:.6g} "
        f"<= k_h1 = {v['k_h1']:.6g} N m s/rad",
    )


def gamma_interval(
    g63: mpmath.mpf,
    g78b: mpmath.mpf | None,
    poly80: tuple[mpmath.mpf, mpmath.mpf, mpmath.mpf],
    *,
    tag: str,
    fail_78a: str | None,
    fail_78b: str,
    method: str | None = None,
) -> GammaSet:
    """The feasible gamma set (1/s) of a condition set shaped like the paper's: gamma < ``g63``
    (63), gamma < ``g78b`` (78b; None: no gamma > 0), (78a) independent of gamma (``fail_78a`` is
    None when it holds, else why it fails), and (80) strictly between the roots of
    ``c2 gamma^2 + c1 gamma + c0`` (``poly80``; it holds nowhere unless c2 < 0 and the
    discriminant is positive). ``tag`` prefixes the condition numbers in the explanation ("P" for
    PD+FF's); ``fail_78b`` is the explanation when (78b) holds for no gamma."""
    c2, c1, c0 = poly80
    holds_78a = fail_78a is None
    roots = None
    disc = c1**2 - 4 * c2 * c0
    if c2 < 0 and disc > 0:
        r = sorted([(-c1 + mpmath.sqrt(disc)) / (2 * c2), (-c1 - mpmath.sqrt(disc)) / (2 * c2)])
        roots = (float(r[0]), float(r[1]))
    why = []
    if fail_78a is not None:
        why.append(fail_78a)
    if g78b is None:
        why.append(fail_78b)
    intervals: tuple[tuple[float, float], ...] = ()
    if holds_78a and (roots is None or roots[1] <= 0):
        why.append(
            f"({tag}80) holds for no gamma > 0 (its quadratic in gamma is positive nowhere on "
            "gamma > 0)"
        )
    elif holds_78a and g78b is not None and roots is not None:
        lo = max(mpmath.mpf(0), mpmath.mpf(roots[0]))
        hi = min(g63, g78b, mpmath.mpf(roots[1]))
        if lo < hi:
            intervals = ((float(lo), float(hi)),)
        else:
            why.append(
                f"({tag}80) needs gamma in ({roots[0]:.6g}, {roots[1]:.6g}) but ({tag}63)/"
                f"({tag}78b) need gamma < {float(min(g63, g78b)):.6g}"
            )
    if intervals:
        why.append(f"feasible: gamma in ({intervals[0][0]:.6g}, {intervals[0][1]:.6g}) 1/s")
    extra = {} if method is None else {"method": method}
    return GammaSet(
        intervals=intervals,
        gamma_63=float(g63),
        gamma_78b=None if g78b is None else float(g78b),
        roots_80=roots,
        holds_78a=bool(holds_78a),
        explanation="; ".join(why),
        **extra,
    )


@dataclass(frozen=True)
class Verdict:
    """Overall outcome over the evaluated variants."""

    status: str  # proven | fails | unproven | undecided (bound too loose)
    reason: str
    per_variant: dict[str, str] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def variant_status(conds: list[Condition]) -> str:
    """proven (all hold, all certified), unproven (all hold, some input not certified) or fails."""
    if all(c.status == "holds" for c in conds):
        return "proven" if all(c.certified for c in conds) else "unproven"
    return "fails"


@dataclass(frozen=True)
class LooseBound:
    """A certified constant whose enclosure is wide: its name, relative gap (upper - lower) /
    upper, and the setting that would tighten it."""

    name: str
    gap: float
    setting: str


def overall_verdict(
    per_variant: dict[str, list[Condition]],
    attained: list[Condition] | None = None,
    loose: dict[str, LooseBound] | None = None,
) -> Verdict:
    """Proven if some variant proves all conditions (any valid set of constants gives a valid
    proof); unproven if some variant holds on uncertified constants only; otherwise fails, unless
    the bounds rather than the design decide it: ``attained`` are the conditions evaluated on the
    attained ends of the tight enclosures (values some configuration reaches; see
    :func:`sfc_verify.stability.inputs.attained_inputs`). When every condition that fails with the
    computed bounds holds on the attained ends, the verdict is "undecided" (bound too loose),
    naming the widest enclosure among the constants those conditions use (``loose``) and the
    setting that would tighten it."""
    statuses = {k: variant_status(v) for k, v in per_variant.items()}
    if "proven" in statuses.values():
        k = next(k for k, s in statuses.items() if s == "proven")
        return Verdict("proven", f"all conditions hold on certified {k} constants", statuses)
    if "unproven" in statuses.values():
        k = next(k for k, s in statuses.items() if s == "unproven")
        return Verdict(
            "unproven",
            f"all conditions hold with the {k} constants, but not all of them are "
            "certified (sampled values under-estimate suprema)",
            statuses,
        )
    failing = sorted({c.id for v in per_variant.values() for c in v if c.status != "holds"})
    undecided = _bound_too_loose(per_variant.get("tight", []), attained, loose or {})
    if undecided is not None:
        return Verdict("undecided", undecided, statuses)
    return Verdict(
        "fails", "condition(s) " + ", ".join(f"({i})" for i in failing) + " do not hold", statuses
    )


def _bound_too_loose(
    tight: list[Condition], attained: list[Condition] | None, loose: dict[str, LooseBound]
) -> str | None:
    """The reason of an "undecided" verdict, or None when some failure does not depend on the
    bounds (it also fails on the attained ends) or nothing is known about attained values."""
    if not tight or attained is None:
        return None
    att = {c.id: c for c in attained}
    fails = [c for c in tight if c.status != "holds"]
    if not fails or any(c.id not in att or att[c.id].status != "holds" for c in fails):
        return None
    parts = [
        f"({c.id}) fails with the computed bounds but holds on their attained ends"
        + widest_loose(c.uses, loose)
        for c in fails
    ]
    return "bound too loose: " + "; ".join(parts)


def widest_loose(uses, loose: dict[str, LooseBound]) -> str:
    """'; NAME has a relative gap of G % (setting)' for the widest enclosure in ``loose`` among
    the constants ``uses`` names (the first in ``uses``' order on a tie), or '' when none is."""
    cands = [loose[u] for u in uses if u in loose]
    if not cands:
        return ""
    w = max(cands, key=lambda x: x.gap)
    return f"; {w.name} has a relative gap of {100 * w.gap:.3g} % ({w.setting})"
