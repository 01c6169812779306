"""Tight constants of larger arms (n >= 3) as suprema of a top eigenvalue, certified by the
second-order branch and bound of :mod:`sfc_verify.bounds.eig2` under a work budget
(:mod:`sfc_verify.bounds.search`).

Each tight constant is sup lambda_max(A) over angles (joint angles, and hyperspherical angles of
unit vectors entering A linearly):

- lambda_max{M}: A = M(q);  lambda_min{M} = -sup lambda_max(-M(q));
- g_max = sup ||g(q)||: A = [[0, g'], [g, 0]] (eigenvalues +-||g||, 0);
- k_g = sup ||dg/dq||_2: dg/dq is symmetric (the Hessian of the potential energy), so k_g =
  max(sup lambda_max(G), sup lambda_max(-G)) with G its symmetric part;
- k_M = sup_{q, |u| = 1} ||sum_k u_k dM/dq_k||_2 (dM/dq_k symmetric), u over the whole sphere of
  the coordinates k with dM/dq_k != 0 (u -> -u flips the sign of the matrix);
- k_C1 = sup_{q, |w| = 1} lambda_max(sum_k w_k C_k), (C_k)_ij = c_ijk (symmetric in i, j): by
  Banach's theorem for forms symmetric in (i, j), sup_{|x| = |y| = |w| = 1} sum c_ijk x_i y_j w_k
  equals the sup over x = y, i.e. sup_{q, |v| = 1} ||C(q, v) v||: the constant k_Cd of the tight
  B of k_h2 is therefore exactly the tight k_C1;
- k_C2 = sup_{q, |u| = |w| = 1} lambda_max(sum_{l,k} u_l w_k d(C_k)/dq_l) (the same argument);
- D_M = sup_{x, y} ||M(x) - M(y)||_2 = sup lambda_max(M(x) - M(y)) (swapping x and y negates).
"""

from __future__ import annotations

import math
import time

from flint import arb

from sfc_verify.bounds.eig2 import EigenMaxObjective
from sfc_verify.bounds.forms import PI, joint_domain, sphere
from sfc_verify.bounds.lift import RobotPolys
from sfc_verify.bounds.result import BoundResult, make_result
from sfc_verify.bounds.search import SearchResult, Work, prove_max, sample_lower, target_for
from sfc_verify.bounds.spec import UNITS
from sfc_verify.bounds.trigpoly import TrigPoly, down, up

Mat = list[list[TrigPoly]]
#: Constants this module bounds.
EIGEN_CONSTANTS = ("lambda_max_M", "lambda_min_M", "g_max", "k_g", "k_M", "k_C1", "k_C2")


def _nonzero(p: TrigPoly) -> bool:
    return not p.is_zero()


def _full_sphere(first: int, n: int) -> tuple[list[TrigPoly], dict[int, tuple[float, float]]]:
    """A unit vector of R^n over the whole sphere (last angle over [-pi, pi])."""
    comps, dom = sphere(first, n)
    if dom:
        dom[max(dom)] = (-PI, PI)
    return comps, dom


def _scaled_sum(terms: list[tuple[TrigPoly, TrigPoly]]) -> TrigPoly:
    out = TrigPoly()
    for a, b in terms:
        if _nonzero(a) and _nonzero(b):
            out = out + a * b
    return out


def _border(v: list[TrigPoly]) -> Mat:
    """[[0, v'], [v, 0]]: top eigenvalue ||v||."""
    m = len(v)
    A = [[TrigPoly() for _ in range(m + 1)] for _ in range(m + 1)]
    for i, p in enumerate(v):
        A[0][i + 1] = p
        A[i + 1][0] = p
    return A


def problems(P: RobotPolys, name: str) -> list[tuple[Mat, dict[int, tuple[float, float]]]]:
    """The eigenvalue problems (matrix, domain) whose largest supremum is the constant (for
    lambda_min_M: minus the constant)."""
    n = P.n
    dom = joint_domain(n)
    if name == "lambda_max_M":
        return [(P.M, dom)]
    if name == "lambda_min_M":
        return [([[-P.M[i][j] for j in range(n)] for i in range(n)], dom)]
    if name == "g_max":
        return [(_border(list(P.g)), dom)]
    if name == "k_g":
        half = arb(0.5)
        G = [[(P.dg[i][j] + P.dg[j][i]) * half for j in range(n)] for i in range(n)]
        return [(G, dom), ([[-G[i][j] for j in range(n)] for i in range(n)], dom)]
    if name == "k_M":
        ks = [
            k for k in range(n) if any(_nonzero(P.dM[k][i][j]) for i in range(n) for j in range(n))
        ]
        u, du = _full_sphere(n, len(ks))
        A = [
            [_scaled_sum([(u[a], P.dM[k][i][j]) for a, k in enumerate(ks)]) for j in range(n)]
            for i in range(n)
        ]
        return [(A, {**dom, **du})]
    if name == "k_C1":
        w, dw = _full_sphere(n, n)
        A = [
            [_scaled_sum([(w[k], P.c[i][j][k]) for k in range(n)]) for j in range(n)]
            for i in range(n)
        ]
        return [(A, {**dom, **dw})]
    if name == "k_C2":
        ls = [l for l in range(n) if any(_nonzero(x) for x in _flat(P.dc[l]))]
        u, du = _full_sphere(n, len(ls))
        w, dw = _full_sphere(n + max(len(ls) - 1, 0), n)
        A = []
        for i in range(n):
            row = []
            for j in range(n):
                terms = []
                for a, l in enumerate(ls):
                    for k in range(n):
                        if _nonzero(P.dc[l][i][j][k]):
                            terms.append((u[a] * w[k], P.dc[l][i][j][k]))
                row.append(_scaled_sum(terms))
            A.append(row)
        return [(A, {**dom, **du, **dw})]
    if name == "D_M":
        shift = {v: v + n for v in range(n)}
        D = [[P.M[i][j] - P.M[i][j].rename(shift) for j in range(n)] for i in range(n)]
        return [(D, {**dom, **{v + n: (-PI, PI) for v in range(n)}})]
    raise KeyError(name)


def _flat(x):
    if isinstance(x, TrigPoly):
        yield x
    else:
        for y in x:
            yield from _flat(y)


def search_sup(
    A: Mat, domain: dict[int, tuple[float, float]], rel_tol: float, work: Work, label: str
) -> tuple[SearchResult, EigenMaxObjective]:
    """Certified enclosure of sup lambda_max(A) over ``domain``."""
    obj = EigenMaxObjective(A, domain)
    lower, wit = sample_lower(obj)
    return prove_max(obj, rel_tol, work, lower=lower, witness=wit, label=label), obj


def eigen_constant(P: RobotPolys, name: str, rel_tol: float, work: Work) -> BoundResult:
    """The tight constant ``name`` (see the module docstring) as a certified BoundResult."""
    t0 = time.perf_counter()
    results = []
    dims = 0
    for A, dom in problems(P, name):
        res, obj = search_sup(A, dom, _inner_tol(name, rel_tol), work, f"{name} (interval)")
        results.append(res)
        dims = max(dims, len(obj.variables))
    lo = max(r.lower for r in results)
    hi = max(r.upper for r in results)
    boxes = sum(r.boxes for r in results)
    converged = all(r.converged for r in results)
    timed_out = any(r.timed_out for r in results)
    note = (
        f"second-order eigenvalue branch and bound (Taylor model, eigenvector tracking, Metzler "
        f"majorant), {boxes} boxes in {dims} dims"
    )
    if not converged:
        note += (
            f"; work budget of {work.max_boxes} boxes per search spent before the requested gap "
            f"{rel_tol:g}"
        )
    if timed_out:
        note += "; stopped by the wall-clock budget_s (the enclosure depends on machine load)"
    extra = [r.note for r in results if r.note]
    if extra:
        note += "; " + "; ".join(extra)
    if name == "lambda_min_M":
        lo_c, hi_c = -hi, -lo
        if lo_c < 0:
            lo_c = 0.0
            note += "; the lower bound was negative, reported as 0 (M(q) is positive definite)"
        sense = "min"
    else:
        lo_c, hi_c = lo, hi
        sense = "max"
    if name == "g_max" or name in ("k_M", "k_C1", "k_C2", "k_g"):
        lo_c = max(lo_c, 0.0)
    return make_result(
        sense, lo_c, hi_c, UNITS[name], "interval", True, time.perf_counter() - t0, note
    )


def _inner_tol(name: str, rel_tol: float) -> float:
    """The gap of sup lambda_max that gives the requested gap of the constant (lambda_min is the
    negative of a supremum; every other constant is the supremum itself)."""
    return rel_tol


def diameter(P: RobotPolys, rel_tol: float, work: Work, cap: float) -> tuple[float, float, str]:
    """Enclosure (lower, upper) of D_M = sup ||M(x) - M(y)||_2 (kg m^2), upper capped by ``cap``
    (lambda_max - lambda_min, valid)."""
    ((A, dom),) = problems(P, "D_M")
    res, obj = search_sup(A, dom, rel_tol, work, "D_M (interval)")
    lo, hi = max(res.lower, 0.0), min(res.upper, cap)
    how = f"{res.boxes} boxes in {len(obj.variables)} dims" + (
        "" if res.converged else ", budget spent"
    )
    return min(lo, hi), hi, how


def _check_finite(*xs: float) -> bool:
    return all(math.isfinite(x) for x in xs)


__all__ = ["EIGEN_CONSTANTS", "diameter", "eigen_constant", "problems", "search_sup", "down", "up"]


def book_maximum(
    entries: list[TrigPoly], domain: dict[int, tuple[float, float]], rel_tol: float, work: Work
) -> SearchResult:
    """max over the entries of sup |p| (the book formulas' maxima), each sup of p and of -p by the
    second-order search on a 1 x 1 matrix (a scalar Taylor model), sharing the best attained
    value as the lower bound; serial (the searches are small), budget shared by the entries."""
    objs = []
    for p in entries:
        for sign in (1, -1):
            objs.append(EigenMaxObjective([[p * sign]], domain))
    sampled = [sample_lower(o, count=256, refine_rounds=2) for o in objs]
    order = sorted(range(len(objs)), key=lambda i: (-sampled[i][0], i))
    lower, wit = sampled[order[0]]
    # pass 1: a small equal share each (most entries end at their first boxes); pass 2: what is
    # left, shared by the entries that did not reach the target (searched again from scratch)
    first = max(64, work.max_boxes // (4 * max(1, len(objs))))
    results: dict[int, SearchResult] = {}
    boxes, timed_out = 0, False
    todo = list(order)
    for rnd in range(2):
        per = first if rnd == 0 else max(64, (work.max_boxes - boxes) // max(1, len(todo)))
        serial = Work(max_boxes=per, deadline=work.deadline, client=None, progress=None)
        for i in todo:
            res = prove_max(objs[i], rel_tol, serial, lower=lower, witness=wit, parts=2, batch=256)
            boxes += res.boxes
            timed_out |= res.timed_out
            if res.lower > lower:
                lower, wit = res.lower, res.witness
            results[i] = res
        todo = [i for i in order if results[i].upper > target_for(lower, rel_tol)]
        if not todo or boxes >= work.max_boxes:
            break
    upper = max(max(r.upper for r in results.values()), lower)
    converged = upper <= target_for(lower, rel_tol)
    return SearchResult(
        lower=lower,
        upper=max(upper, lower),
        witness=wit,
        boxes=boxes,
        converged=converged,
        timed_out=timed_out,
    )
