"""``closed_form``: exact expressions where the arm's structure gives them.

Implemented: lambda_max{M} and lambda_min{M} of a 2-DOF arm whose M(q) = A + cos(q_j) B is affine in
    a single cosine (the CICESE arm: M depends on cos q2 only). lambda_max(A + cB) is a maximum of
    affine functions of c, hence convex, and lambda_min concave, so both extremes over c in [-1, 1]
    sit at c = +-1, where the 2 x 2 eigenvalues (a + d)/2 +- sqrt(((a - d)/2)^2 + b^2) are evaluated
    in ball arithmetic. Lower and upper are then the same number up to the ball radius (both ends
    attained at q_j in {0, pi}).
"""

from __future__ import annotations

import time

from flint import arb

from sfc_verify.bounds.poly.trigpoly import down, up
from sfc_verify.bounds.result import BoundResult, make_result, register
from sfc_verify.bounds.spec import ConstantSpec


def _affine_single_cos(M) -> int | None:
    vars_: set[int] = set()
    for row in M:
        for p in row:
            for mono in p.terms:
                if mono and (len(mono) != 1 or mono[0][1:] != (1, 0)):
                    return None
                vars_.update(v for v, _, _ in mono)
    return next(iter(vars_)) if len(vars_) == 1 else None


@register("closed_form")
def closed_form(
    spec: ConstantSpec, rel_tol: float = 1e-3, budget_s: float = 10.0
) -> BoundResult | None:
    if spec.name not in ("lambda_max_M", "lambda_min_M") or spec.polys.n != 2:
        return None
    t0 = time.perf_counter()
    M = [[p.absorb_residues() for p in row] for row in spec.polys.M]
    j = _affine_single_cos(M)
    if j is None:
        return None
    key = ((j, 1, 0),)
    vals = []
    for c in (arb(1), arb(-1)):
        e = [
            [M[r][k].terms.get((), arb(0)) + c * M[r][k].terms.get(key, arb(0)) for k in range(2)]
            for r in range(2)
        ]
        a, b, d = e[0][0], e[0][1], e[1][1]  # absorbed residues widen these balls (Weyl)
        h = (a - d) / 2
        mean, half = (a + d) / 2, (h * h + b * b).sqrt()
        vals.append((mean - half, mean + half))
    if spec.name == "lambda_max_M":
        best = max((hi for _, hi in vals), key=lambda x: up(x))
    else:
        best = min((lo for lo, _ in vals), key=lambda x: down(x))
    note = f"M = A + cos(q{j + 1}) B: extremes at q{j + 1} in {{0, pi}} (convexity in cos q{j + 1})"
    return make_result(
        spec.sense,
        down(best),
        up(best),
        spec.unit,
        "closed_form",
        True,
        time.perf_counter() - t0,
        note,
    )
