"""Tight constants of larger arms (n >= 3) as suprema of a top eigenvalue, certified by the
second-order branch and bound of :mod:`sfc_verify.bounds.engine.eig2` under a work budget
(:mod:`sfc_verify.bounds.engine.search`).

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

For arms beyond the sphere search (n >= 4), k_M, k_C1, k_C2 get an upper end from a *flattening*
(:func:`flattening_gram`): with T_(k) the matrix whose row k lists every entry of the k-th slice
(dM/dq_k; c_..k; d c_..k / dq_l over l), each constant is sup w' T_(k) (x (x) y) over unit w, x, y
(and u) <= sup_q ||T_(k)(q)||_2 = sqrt(sup_q lambda_max(F(q))), F = T_(k) T_(k)' (n x n): a
problem over the joint angles only, searched in the Fourier basis (:class:`PolyFamily`). Sampled
on UR5, UR10, SO-100, Kinova and Z1 it is 0-1 % above k_M and 15-21 % above k_C1, k_C2.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np
from flint import arb

from sfc_verify.bounds.engine.eig2 import EigenMaxObjective
from sfc_verify.bounds.engine.gram_eig import GramEigenMaxObjective
from sfc_verify.bounds.engine.search import SearchResult, Work, prove_max, sample_lower, target_for
from sfc_verify.bounds.poly.forms import PI, joint_domain, sphere
from sfc_verify.bounds.poly.lift import RobotPolys
from sfc_verify.bounds.poly.polyfam import PolyFamily
from sfc_verify.bounds.poly.trigpoly import TrigPoly, down, up
from sfc_verify.bounds.result import BoundResult, make_result
from sfc_verify.bounds.spec import UNITS

Mat = list[list[TrigPoly]]
#: Constants this module bounds.
EIGEN_CONSTANTS = ("lambda_max_M", "lambda_min_M", "g_max", "k_g", "k_M", "k_C1", "k_C2")
#: Shared sample points of the book entries' attained values, and how many of the best entries
#: then get a local refinement (Panda k_C2: 1 176 entries and signs; sampling each one's own
#: objective took 75 % of its 266 s).
BOOK_SAMPLES = 4096
BOOK_REFINED = 4
#: Boxes of a search that only has to attain a value (its outer end comes from a certificate).
SOS_ATTAIN_BOXES = 2_000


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


#: Largest flattening searched with its Gram matrix expanded, in terms of its n x n matrix F (its
#: upper triangle; before derivatives: the search's family has 1 + d + d (d + 1) / 2 times as many,
#: d the number of angles). Measured here (2 workers, 10^5 boxes): the bundled UR5 7 000-10 000
#: terms, 33-63 s per constant; UR10 19 000-22 000, 33-56 s (converged in 2 300-4 800 boxes);
#: example-robot-data's UR5 15 000-19 000, 215-286 s (not converged: gap 14-26 %). Larger Grams
#: (the whole of F: SO-100 57 000-74 000 terms, Kinova 109 000-160 000, the 7-joint arms far more)
#: are searched on the factor T instead (:func:`flattening_factor`,
#: :class:`~sfc_verify.bounds.engine.gram_eig.GramEigenMaxObjective`), whose family has only the
#: tensor's own polynomials.
FLATTENING_MAX_TERMS = 25_000

#: Largest expanded Gram attempted, in monomial products (:func:`gram_products`, known before
#: any is multiplied; :data:`FLATTENING_MAX_TERMS` can only stop the build after its first
#: diagonal entry). The products cost about 37 us each here (pure Python), so this is about a
#: minute. Measured: the arms whose Grams fit FLATTENING_MAX_TERMS need at most 766 000 (UR3,
#: UR5, UR10's k_C2); SO-100's k_M 758 000 (stopped by its size); Kinova 0.5-4.6 million, Z1
#: 2.9-26 million, xArm7 11-122 million and Panda 26-307 million, where the first diagonal entry
#: alone of k_C2 (xArm7: 1.8 x 10^7 products) ran ~11 min before the size limit could stop it.
FLATTENING_MAX_PRODUCTS = 2_000_000

#: The flattenings of k_C1 searched on the factor: by the output index k (T_(k), the one the
#: expanded Gram uses) and by a velocity index i (T_(i), columns (j, k)); sampled on 7-joint arms
#: T_(i) is 7-10 % closer to k_C1, on 6-joint arms the two are within 0.5 %.
C1_MODES = ("k", "i")

#: Largest factored search, in terms of its family (:func:`factor_family_size`, the monomial
#: terms of T times 1 + d + d (d + 1) / 2; the Fourier families measured 0.7 times that).
#: Measured here (serial, machine shared): Kinova's k_C2 (estimate 328 000) 4.5 ms per box,
#: 20 000 boxes in 90 s; xArm7's k_C1 (582 000) 2.5 ms per box and k_C2 (2 820 000) 36 ms per
#: box, both still at a gap of 0.95 of the square after 20 000 boxes (50 s, 713 s): in 6 angles
#: the default budget does not get below the Frobenius bound, so those are not searched.
FACTOR_MAX_TERMS = 400_000


def factor_family_size(T: Mat) -> int:
    """The size of the factored search's family of T (its values, gradients and Hessians in d
    angles), estimated as T's monomial terms times 1 + d + d (d + 1) / 2."""
    used: set[int] = set()
    for row in T:
        for p in row:
            used |= p.variables()
    d = len(used)
    return sum(len(p.terms) for row in T for p in row) * (1 + d + d * (d + 1) // 2)


def flattening_factor(P: RobotPolys, name: str, mode: str = "k") -> Mat:
    """The flattening T (K x m) of the tensor of ``name``: k_M (dM_ij/dq_k, rows k), k_C1
    (c_ijk: rows k, or rows i with ``mode`` "i"), k_C2 (dc_ijk/dq_l, rows k). Columns: the other
    indices; where two of them are a symmetric pair (i, j) (dM_ij, c_ijk and dc_ijk in i, j), the
    pair i < j appears once with weight sqrt(2), so that T T' is the Gram of the full flattening
    (:func:`flattening_gram`) and T x is ||T_(k) (x (x) y)|| for symmetric x (x) y. All-zero rows
    and columns are left out."""
    n = P.n
    sq2 = arb(2).sqrt()
    sym = [(i, j) for i in range(n) for j in range(i, n)]

    def w(i: int, j: int, p: TrigPoly) -> TrigPoly:
        return p * sq2 if i != j and _nonzero(p) else p

    if name == "k_M":
        rows = [[w(i, j, P.dM[k][i][j]) for i, j in sym] for k in range(n)]
    elif name == "k_C1" and mode == "k":
        rows = [[w(i, j, P.c[i][j][k]) for i, j in sym] for k in range(n)]
    elif name == "k_C1" and mode == "i":
        rows = [[P.c[i][j][k] for j in range(n) for k in range(n)] for i in range(n)]
    elif name == "k_C2":
        rows = [[w(i, j, P.dc[l][i][j][k]) for l in range(n) for i, j in sym] for k in range(n)]
    else:
        raise KeyError((name, mode))
    rows = [r for r in rows if any(_nonzero(p) for p in r)]
    if not rows:
        return []
    cols = [c for c in range(len(rows[0])) if any(_nonzero(r[c]) for r in rows)]
    return [[r[c] for c in cols] for r in rows]


def _gram_rows(P: RobotPolys, name: str) -> Mat:
    """The rows of T_(k) whose products make :func:`flattening_gram` (all-zero slices left out)."""
    n = P.n
    if name == "k_M":
        rows = [[P.dM[k][i][j] for i in range(n) for j in range(n)] for k in range(n)]
    elif name == "k_C1":
        rows = [[P.c[i][j][k] for i in range(n) for j in range(n)] for k in range(n)]
    elif name == "k_C2":
        rows = [
            [P.dc[l][i][j][k] for l in range(n) for i in range(n) for j in range(n)]
            for k in range(n)
        ]
    else:
        raise KeyError(name)
    return [r for r in rows if any(_nonzero(p) for p in r)]


def gram_products(P: RobotPolys, name: str) -> int:
    """The monomial products :func:`flattening_gram` of ``name`` would multiply: the sum over
    the upper triangle of F of |a| |b| over the pairs (a, b) its entries add up (|a| = a's
    terms). Known from the term counts alone, before anything is multiplied."""
    rows = _gram_rows(P, name)
    sizes = [[len(p.terms) for p in r] for r in rows]
    K = len(sizes)
    return sum(
        sum(x * y for x, y in zip(sizes[a], sizes[b], strict=True))
        for a in range(K)
        for b in range(a, K)
    )


def flattening_gram(P: RobotPolys, name: str, max_terms: int | None = None) -> Mat | None:
    """F = T_(k) T_(k)' of ``name`` (k_M, k_C1, k_C2; see the module docstring): F_kl = the sum
    over the other indices of the products of slice k's and slice l's entries; all-zero slices
    (k_M: the first joint) are left out. None once its entries exceed ``max_terms`` terms
    (built entry by entry, so a large arm costs about the budget, not the whole product)."""
    rows = _gram_rows(P, name)
    K = len(rows)
    F: Mat = [[TrigPoly() for _ in range(K)] for _ in range(K)]
    # the diagonal first: its entries are at least as large as the others (UR10: ~1.4x), so
    # their mean times K (K + 1) / 2 predicts F's size, and an arm predicted above twice the
    # limit stops after a few entries (Z1's k_C2: after one, 12 s, not 75 s for the diagonal)
    diag = 0
    for a in range(K):
        F[a][a] = _scaled_sum(list(zip(rows[a], rows[a], strict=True)))
        diag += len(F[a][a].terms)
        if max_terms is not None and diag / (a + 1) * K * (K + 1) / 2 > 2 * max_terms:
            return None
    total = diag
    for a in range(K):
        for b in range(a + 1, K):
            F[a][b] = _scaled_sum(list(zip(rows[a], rows[b], strict=True)))
            F[b][a] = F[a][b]
            total += len(F[a][b].terms)
            if max_terms is not None and total > max_terms:
                return None
    return F


def flattening_upper(
    P: RobotPolys,
    name: str,
    rel_tol: float,
    work: Work,
    max_terms: int = FLATTENING_MAX_TERMS,
    factor_max_terms: int = FACTOR_MAX_TERMS,
    max_products: int = FLATTENING_MAX_PRODUCTS,
) -> tuple[float, SearchResult, str] | tuple[None, str]:
    """Certified upper end of ``name`` (k_M, k_C1, k_C2) from a flattening: sqrt of the
    certified sup lambda_max(T T'), searched to the gap that gives ``rel_tol`` on the square
    root, and the words saying how. Up to ``max_terms`` terms the Gram (:func:`flattening_gram`)
    is expanded and searched as an eigenvalue problem (not attempted when it would take more
    than ``max_products`` monomial products, :func:`gram_products`); beyond, the search runs on
    enclosures of the factor (:func:`flattening_factor`, :class:`GramEigenMaxObjective`), for
    k_C1 on the flattening in :data:`C1_MODES` whose sampled top value is smaller, unless the
    factor's family would exceed ``factor_max_terms`` (:func:`factor_family_size`): then (None,
    why). Valid for every n; an upper end only (the flattening's attained values are not
    attained values of the constant)."""
    tol = 1.0 - (1.0 - rel_tol) ** 2  # the gap of the square that gives rel_tol on its root
    label = f"{name} (flattening)"
    products = gram_products(P, name)
    F = flattening_gram(P, name, max_terms) if products <= max_products else None
    big = (
        f"its Gram has more than {max_terms} terms"
        if products <= max_products
        else f"its Gram was not expanded: {products} monomial products, above {max_products}"
    )
    if F is not None:
        if not F:
            zero = SearchResult(lower=0.0, upper=0.0, witness=None, boxes=0, converged=True)
            return 0.0, zero, "the tensor is zero"
        # (512 samples: the attained value only starts the search, it is not the constant's)
        res, _ = search_sup(F, joint_domain(P.n), tol, work, label, basis="fourier", samples=512)
        how = "expanded Gram T_(k) T_(k)'"
        return up(arb(max(res.upper, 0.0)).sqrt()), res, how
    modes = C1_MODES if name == "k_C1" else ("k",)
    best = None
    sizes = []
    for mode in modes:
        T = flattening_factor(P, name, mode)
        size = factor_family_size(T)
        sizes.append(f"T_({mode}): {size}")
        if size > factor_max_terms:
            continue
        obj = GramEigenMaxObjective(T, joint_domain(P.n))
        lower, wit = sample_lower(obj, count=512)
        if best is None or lower < best[0]:
            best = (lower, wit, obj, mode, len(T), len(T[0]))
    if best is None:
        return None, (
            f"not searched: {big}, and the factor's family "
            f"would have about {', '.join(sizes)} terms (above {factor_max_terms})"
        )
    lower, wit, obj, mode, K, m = best
    res = prove_max(obj, tol, work, lower=lower, witness=wit, label=label)
    how = f"T_({mode}) ({K} x {m}) T_({mode})', searched on enclosures of the factor ({big})"
    if len(modes) > 1 and len(sizes) == len(modes):
        how += f"; T_({mode}) had the smaller sampled top value of T_(k), T_(i)"
    return up(arb(max(res.upper, 0.0)).sqrt()), res, how


def _flat(x):
    if isinstance(x, TrigPoly):
        yield x
    else:
        for y in x:
            yield from _flat(y)


def search_sup(
    A: Mat,
    domain: dict[int, tuple[float, float]],
    rel_tol: float,
    work: Work,
    label: str,
    basis: str = "monomial",
    samples: int = 4096,
) -> tuple[SearchResult, EigenMaxObjective]:
    """Certified enclosure of sup lambda_max(A) over ``domain`` (``basis``: of the interval
    families, see :class:`PolyFamily`; ``samples``: the search's starting attained value)."""
    obj = EigenMaxObjective(A, domain, basis=basis)
    lower, wit = sample_lower(obj, count=samples)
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


def diameter(
    P: RobotPolys, rel_tol: float, work: Work, cap: float, sos: bool = False
) -> tuple[float, float, str]:
    """Enclosure (lower, upper) of D_M = sup ||M(x) - M(y)||_2 (kg m^2), upper capped by ``cap``
    (lambda_max - lambda_min, valid). ``sos``: first a verified matrix SOS certificate of
    -(M(x) - M(y)) on two copies of the torus (when its Gram fits); with one the search runs on
    :data:`SOS_ATTAIN_BOXES` boxes only, to attain a value."""
    from sfc_verify.bounds.certificates.sos_matrix import (
        MAX_GRAM,
        gram_size,
        lambda_min_certificate,
    )

    ((A, dom),) = problems(P, "D_M")
    cert = None
    if sos:
        S = [[-p for p in row] for row in A]
        if gram_size(S) <= MAX_GRAM:
            cert = lambda_min_certificate(S, max_block=0, progress=work.progress, label="D_M")
    if cert is not None:
        work = replace(work, max_boxes=min(work.max_boxes, SOS_ATTAIN_BOXES))
    res, obj = search_sup(A, dom, rel_tol, work, "D_M (interval)")
    lo, hi = max(res.lower, 0.0), min(res.upper, cap)
    how = f"{res.boxes} boxes in {len(obj.variables)} dims" + (
        "" if res.converged else ", budget spent"
    )
    if cert is not None:
        hi = min(hi, -cert.lower)  # exact negation of a downward-rounded float
        how = (
            f"upper: matrix SOS of -(M(x) - M(y)), Gram {cert.gram} rows in blocks {cert.blocks}, "
            f"SDP ({cert.solver}), verified residual <= {cert.rho:.2g}; lower attained: {how}"
        )
    if hi < lo:  # cannot happen for a sound certificate and search
        raise AssertionError(f"D_M: upper {hi} below the attained {lo}")
    return lo, hi, how


def _check_finite(*xs: float) -> bool:
    return all(math.isfinite(x) for x in xs)


__all__ = ["EIGEN_CONSTANTS", "diameter", "eigen_constant", "problems", "search_sup", "down", "up"]


def book_maximum(
    entries: list[TrigPoly], domain: dict[int, tuple[float, float]], rel_tol: float, work: Work
) -> SearchResult:
    """max over the entries of sup |p| (the book formulas' maxima), each sup of p and of -p by the
    second-order search on a 1 x 1 matrix (a scalar Taylor model), sharing the best attained
    value as the lower bound; serial (the searches are small). Attained values first: every entry
    at :data:`BOOK_SAMPLES` shared points (one family evaluation, rigorous at the points), the
    :data:`BOOK_REFINED` best refined locally; an entry whose coefficient sum is already at the
    target needs no search. The budget is spent in passes: a small equal share each first (most
    entries end at their first boxes), then what is left, shared by the entries still above the
    target, each pass from scratch with at least twice the share of the last, until every entry
    is at the target or the budget is spent. ``uppers``: per objective (entry 0, -entry 0,
    entry 1, ...)."""
    var = sorted(v for v in domain if any(v in p.variables() for p in entries))
    n_obj = 2 * len(entries)
    objs: dict[int, EigenMaxObjective] = {}

    def obj(i: int) -> EigenMaxObjective:  # built when first needed (most entries never are)
        if i not in objs:
            objs[i] = EigenMaxObjective([[entries[i // 2] * (1 - 2 * (i % 2))]], domain)
        return objs[i]

    if var:
        rng = np.random.default_rng(0)
        lo = np.array([domain[v][0] for v in var])
        hi = np.array([domain[v][1] for v in var])
        X = rng.uniform(lo, hi, size=(BOOK_SAMPLES, len(var)))
        vl, vh = PolyFamily([p.absorb_residues() for p in entries], var).eval_points(X)
    else:
        X = np.zeros((1, 0))
        vl = np.array([[float(down(p.terms.get((), arb(0)) - arb(p.tail)))] for p in entries])
        vh = np.array([[float(up(p.terms.get((), arb(0)) + arb(p.tail)))] for p in entries])
    vals = np.empty((n_obj, X.shape[0]))
    vals[0::2], vals[1::2] = vl, -vh  # attained values of p and of -p at the points
    at = vals.argmax(axis=1)
    sampled = vals[np.arange(n_obj), at]
    order = sorted(range(n_obj), key=lambda i: (-float(sampled[i]), i))
    lower, wit = float(sampled[order[0]]), X[at[order[0]]].copy()
    for i in order[:BOOK_REFINED]:
        if obj(i).variables:
            got, w = sample_lower(obj(i), count=256, refine_rounds=2)
            if got > lower:
                lower, wit = got, w
    results: dict[int, SearchResult] = {}
    coef = [p.sup_abs_coefs() for p in entries]
    for i in range(n_obj):
        if coef[i // 2] <= target_for(lower, rel_tol):
            s_i = float(sampled[i])
            results[i] = SearchResult(s_i, max(coef[i // 2], s_i), None, 0, True)
    first = max(64, work.max_boxes // (4 * max(1, n_obj)))
    boxes, timed_out = 0, False
    todo = [i for i in order if i not in results]
    per = first
    while todo:
        serial = Work(max_boxes=per, deadline=work.deadline, client=None, progress=None)
        for i in todo:
            res = prove_max(obj(i), rel_tol, serial, lower=lower, witness=wit, parts=2, batch=256)
            boxes += res.boxes
            timed_out |= res.timed_out
            if res.lower > lower:
                lower, wit = res.lower, res.witness
            if i not in results or res.upper < results[i].upper:
                results[i] = res
        todo = [i for i in order if results[i].upper > target_for(lower, rel_tol)]
        share = (work.max_boxes - boxes) // max(1, len(todo))
        if not todo or timed_out or share < 2 * per:  # (from scratch: less gains nothing)
            break
        per = share
    upper = max(max(r.upper for r in results.values()), lower)
    converged = upper <= target_for(lower, rel_tol)
    return SearchResult(
        lower=lower,
        upper=max(upper, lower),
        witness=wit,
        boxes=boxes,
        converged=converged,
        timed_out=timed_out,
        uppers=tuple(results[i].upper for i in range(n_obj)),
    )
