"""The design guidelines of a sectorial fuzzy controller (paper section 3, quoting ref. [10]).

Each guideline is a named check with pass/fail and a one-line reason. Memberships are piecewise
linear (:mod:`sfc_verify.fuzzy`), so a check at every breakpoint (of all sets, mirrored, plus 0) and
at every midpoint between them decides it on the whole real line. Numerical comparisons use an
absolute tolerance of 1e-12 on memberships (dimensionless, in [0, 1]) and on consequents relative to
the largest singleton, only to absorb the rounding of the degree-to-radian conversion.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from sfc_verify.errors import InputError
from sfc_verify.fuzzy.spec import SFCInput, SFCJoint, SFCSpec

TOL = 1e-12

#: name -> the guideline as the paper states it (shortened).
GUIDELINES = {
    "odd_number_of_sets": "an odd number of input and output fuzzy sets",
    "symmetric_about_zero": "all membership functions (and singletons, rule table) symmetric "
    "about zero",
    "complementary_adjacent": "adjacent input sets complementary (memberships sum to 1, only "
    "neighbours overlap)",
    "single_peak_zero_set": "only a single-peak (triangular-like) set around zero; convex sets",
    "consequents_monotone": "consequents non-decreasing left to right and top to bottom, zero at "
    "(0, 0)",
    "adjacent_to_zero_differs": "no row/column next to the zero row/column repeats its consequent",
    "product_centre_average": "product inference and centre-average defuzzification",
}


@dataclass(frozen=True)
class GuidelineCheck:
    """One guideline check: ``name`` (a key of :data:`GUIDELINES`), ``passed`` and a one-line
    ``reason``."""

    name: str
    passed: bool
    reason: str

    @property
    def guideline(self) -> str:
        return GUIDELINES[self.name]

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "guideline": self.guideline,
            "passed": self.passed,
            "reason": self.reason,
        }


@dataclass(frozen=True)
class JointGuidelines:
    """All guideline checks of one joint's SFC."""

    joint: int
    checks: tuple[GuidelineCheck, ...]

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks)

    @property
    def failures(self) -> tuple[GuidelineCheck, ...]:
        return tuple(c for c in self.checks if not c.passed)

    def to_dict(self) -> dict[str, Any]:
        return {
            "joint": self.joint + 1,
            "sectorial": self.passed,
            "checks": [c.to_dict() for c in self.checks],
        }


@dataclass(frozen=True)
class GuidelineReport:
    """Guideline checks of every joint; ``sectorial`` is True only when every check of every joint
    passes."""

    joints: tuple[JointGuidelines, ...]

    @property
    def sectorial(self) -> bool:
        return all(j.passed for j in self.joints)

    def to_dict(self) -> dict[str, Any]:
        return {"sectorial": self.sectorial, "joints": [j.to_dict() for j in self.joints]}


class NotSectorialError(InputError):
    """The SFC breaks a design guideline (the CLI exits 2 unless asked to analyse it anyway)."""


# --------------------------------------------------------------------------------------------------


def _probe(inp: SFCInput) -> np.ndarray:
    """Breakpoints, midpoints and a point beyond each end (decides any PL property)."""
    bp = inp.breakpoints()
    span = max(1.0, float(bp[-1] - bp[0]))
    return np.unique(np.concatenate([bp, (bp[:-1] + bp[1:]) / 2, [bp[0] - span, bp[-1] + span]]))


def _odd(j: SFCJoint) -> GuidelineCheck:
    counts = {"error": len(j.error.sets), "rate": len(j.rate.sets), "output": len(j.outputs)}
    even = [f"{k} has {v}" for k, v in counts.items() if v % 2 == 0]
    if even:
        return GuidelineCheck(
            "odd_number_of_sets", False, "even number of sets: " + ", ".join(even)
        )
    return GuidelineCheck(
        "odd_number_of_sets",
        True,
        f"{counts['error']} error, {counts['rate']} rate and {counts['output']} output sets",
    )


def _symmetric(j: SFCJoint) -> GuidelineCheck:
    name = "symmetric_about_zero"
    for inp in (j.error, j.rate):
        x = _probe(inp)
        n = len(inp.sets)
        for k, s in enumerate(inp.sets):
            mirror = inp.sets[n - 1 - k]
            gap = np.max(np.abs(s(x) - mirror(-x)))
            if gap > TOL:
                xm = float(x[int(np.argmax(np.abs(s(x) - mirror(-x))))])
                return GuidelineCheck(
                    name, False, f"{inp.name} set {s.name}(x) != {mirror.name}(-x) at x = {xm:.6g}"
                )
    y = np.array([v for _, v in j.outputs])
    scale = max(1.0, float(np.max(np.abs(y))))
    ys = np.sort(y)
    if np.max(np.abs(ys + ys[::-1])) > TOL * scale:
        return GuidelineCheck(
            name, False, f"output singletons {ys.tolist()} are not symmetric about zero"
        )
    c = j.consequents
    if c.shape == c[::-1, ::-1].shape and np.max(np.abs(c + c[::-1, ::-1])) > TOL * scale:
        r, k = (
            int(x) for x in np.unravel_index(int(np.argmax(np.abs(c + c[::-1, ::-1]))), c.shape)
        )
        return GuidelineCheck(
            name,
            False,
            f"rule table not odd: rule ({j.rate.names[r]}, {j.error.names[k]}) "
            f"is not minus its mirror rule",
        )
    return GuidelineCheck(name, True, "memberships, singletons and rule table are odd-symmetric")


def _complementary(j: SFCJoint) -> GuidelineCheck:
    name = "complementary_adjacent"
    for inp in (j.error, j.rate):
        x = _probe(inp)
        mu = np.array([s(x) for s in inp.sets])
        total = mu.sum(axis=0)
        bad = np.abs(total - 1.0) > TOL
        if np.any(bad):
            xb = float(x[np.argmax(bad)])
            return GuidelineCheck(
                name,
                False,
                f"{inp.name} memberships sum to {total[np.argmax(bad)]:.6g} at x = {xb:.6g}, not 1",
            )
        for col in range(x.size):
            nz = np.flatnonzero(mu[:, col] > TOL)
            if nz.size > 2 or (nz.size == 2 and nz[1] - nz[0] != 1):
                names = [inp.sets[i].name for i in nz]
                return GuidelineCheck(
                    name,
                    False,
                    f"{inp.name} sets {names} overlap at x = {x[col]:.6g} (only adjacent sets may)",
                )
    return GuidelineCheck(
        name, True, "adjacent memberships sum to 1 everywhere and only neighbours overlap"
    )


def _unimodal(v: np.ndarray) -> bool:
    d = np.diff(v)
    up = np.flatnonzero(d > TOL)
    down = np.flatnonzero(d < -TOL)
    return up.size == 0 or down.size == 0 or up[-1] < down[0]


def _single_peak(j: SFCJoint) -> GuidelineCheck:
    name = "single_peak_zero_set"
    for inp in (j.error, j.rate):
        x = _probe(inp)
        for s in inp.sets:
            if not _unimodal(s(x)):
                return GuidelineCheck(
                    name,
                    False,
                    f"{inp.name} set {s.name} is not convex (it has more than one hump)",
                )
        n = len(inp.sets)
        if n % 2 == 0:
            return GuidelineCheck(name, False, f"{inp.name} has no middle (zero) set: {n} sets")
        z = inp.sets[n // 2]
        mu = z(x)
        at0 = float(z(0.0))
        others = mu[x != 0.0]
        if at0 != 1.0 or np.any(others >= 1.0 - TOL):
            xs = x[x != 0.0][others >= 1.0 - TOL]
            where = f"also 1 at x = {float(xs[0]):.6g}" if xs.size else f"mu(0) = {at0:g}"
            return GuidelineCheck(
                name,
                False,
                f"{inp.name} zero set {z.name} has no isolated peak at 0 ({where}: trapezoid-like)",
            )
        for s in inp.sets:
            if s is not z and float(s(0.0)) > TOL:
                return GuidelineCheck(name, False, f"{inp.name} set {s.name} is nonzero at 0")
    return GuidelineCheck(
        name, True, "the zero sets have one isolated maximum (1 at 0); all sets convex"
    )


def _monotone(j: SFCJoint) -> GuidelineCheck:
    name = "consequents_monotone"
    c = j.consequents
    scale = max(1.0, float(np.max(np.abs(c))))
    rows = np.flatnonzero(np.any(np.diff(c, axis=1) < -TOL * scale, axis=1))
    if rows.size:
        return GuidelineCheck(
            name, False, f"row {j.rate.names[rows[0]]} decreases from left to right"
        )
    cols = np.flatnonzero(np.any(np.diff(c, axis=0) < -TOL * scale, axis=0))
    if cols.size:
        return GuidelineCheck(
            name, False, f"column {j.error.names[cols[0]]} decreases from top to bottom"
        )
    if c.shape[0] % 2 == 0 or c.shape[1] % 2 == 0:
        return GuidelineCheck(name, False, "no zero row/column (even number of sets)")
    y00 = c[c.shape[0] // 2, c.shape[1] // 2]
    if abs(y00) > TOL * scale:
        return GuidelineCheck(name, False, f"the (0, 0) consequent is {y00:g} N m, not 0")
    return GuidelineCheck(name, True, "rows and columns non-decreasing, consequent 0 at (Z, Z)")


def _adjacent(j: SFCJoint) -> GuidelineCheck:
    name = "adjacent_to_zero_differs"
    c = j.consequents
    if c.shape[0] % 2 == 0 or c.shape[1] % 2 == 0:
        return GuidelineCheck(name, False, "no zero row/column (even number of sets)")
    r0, c0 = c.shape[0] // 2, c.shape[1] // 2
    for r in (r0 - 1, r0 + 1):
        same = np.flatnonzero(c[r] == c[r0])
        if same.size:
            return GuidelineCheck(
                name,
                False,
                f"row {j.rate.names[r]} repeats the zero row's consequent in column "
                f"{j.error.names[same[0]]}",
            )
    for k in (c0 - 1, c0 + 1):
        same = np.flatnonzero(c[:, k] == c[:, c0])
        if same.size:
            return GuidelineCheck(
                name,
                False,
                f"column {j.error.names[k]} repeats the zero column's consequent in "
                f"row {j.rate.names[same[0]]}",
            )
    return GuidelineCheck(
        name, True, "rows/columns next to the zero row/column differ from it in every entry"
    )


def _inference(j: SFCJoint) -> GuidelineCheck:
    ok = j.inference == "product" and j.defuzzification == "centre_average"
    return GuidelineCheck(
        "product_centre_average",
        ok,
        f"{j.inference} inference, {j.defuzzification} defuzzification",
    )


def check_joint(joint: SFCJoint) -> JointGuidelines:
    """Every guideline check for one joint, in the order of :data:`GUIDELINES`."""
    checks = (
        _odd(joint),
        _symmetric(joint),
        _complementary(joint),
        _single_peak(joint),
        _monotone(joint),
        _adjacent(joint),
        _inference(joint),
    )
    return JointGuidelines(joint.index, checks)


def check_guidelines(spec: SFCSpec) -> GuidelineReport:
    """The guideline report of every joint."""
    return GuidelineReport(tuple(check_joint(j) for j in spec.joints))


def require_sectorial(
    spec: SFCSpec, report: GuidelineReport | None = None, allow: bool = False
) -> GuidelineReport:
    """The guideline report; unless ``allow`` (``--allow-non-sectorial``),
    :class:`NotSectorialError` naming the first guideline a joint breaks."""
    report = report or check_guidelines(spec)
    if allow:
        return report
    for jg in report.joints:
        if jg.failures:
            f = jg.failures[0]
            more = f" (and {len(jg.failures) - 1} more)" if len(jg.failures) > 1 else ""
            raise NotSectorialError(
                spec.source,
                f"sfc.joints[{jg.joint}]",
                f"not a sectorial fuzzy controller: breaks guideline '{f.name}' "
                f"({f.guideline}): {f.reason}{more}; use --allow-non-sectorial to analyse it "
                "anyway",
            )
    return report
