"""An upper bound of sup_q ||T(q)||_F for a tensor of polynomial entries, each entry's sup |p|
certified by its own branch and bound: sqrt(sum_e m_e U_e^2) with U_e >= sup_q |p_e(q)| and m_e
the entry's multiplicity in T (entries equal up to sign are searched once).

It is valid (sup_q sum_e p_e^2 <= sum_e sup_q p_e^2) and needs no product of entries, so it
scales to the 7-joint arms whose flattening Grams are not expanded: there it replaces the
coefficient-sum bound U_e = sum |coef_e| (xArm7, 4 096 samples: coefficient sums give 33.6,
28.6 and 78.1 for k_M, k_C1 and k_C2, the sampled sups of the entries 4.5, 4.2 and 7.6).

The budget goes where it pays: every entry starts at its coefficient sum (monomial or Fourier
basis, :func:`coefficient_bound`) and its sampled sup; each pass searches (sup p and sup -p, the
second-order search of :mod:`sfc_verify.bounds.engine.eig2` on a 1 x 1 matrix, in the Fourier basis:
xArm7 k_C1 14.0 -> 9.4, k_C2 39.9 -> 22.0 against the monomial basis, 10^5 boxes) the entries
that carry the largest part of the gap sum_e m_e (U_e^2 - L_e^2), from scratch with twice the
share of the last pass, until the bound is within ``rel_tol`` of the sampled
sqrt(sum_e m_e L_e^2) or the boxes are spent. Units: those of the entries.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from flint import arb

from sfc_verify.bounds.engine.eig2 import EigenMaxObjective
from sfc_verify.bounds.engine.search import Work, prove_max, target_for
from sfc_verify.bounds.poly.forms import distinct_entries
from sfc_verify.bounds.poly.polyfam import PolyFamily, fourier_terms
from sfc_verify.bounds.poly.trigpoly import TrigPoly, up

SAMPLES = 4096  #: shared sample points of the entries' attained values (seeded)
#: a pass searches the entries carrying this share of the remaining gap (largest first)
GAP_SHARE = 0.9


@dataclass(frozen=True)
class EntrywiseBound:
    """``upper`` >= sup_q ||T(q)||_F (rigorous); ``sampled`` = sqrt(sum_e m_e L_e^2), L_e a
    sampled |p_e| (not a lower bound of sup ||T||_F: the sups are not attained together)."""

    upper: float
    sampled: float
    distinct: int  #: entries after merging those equal up to sign
    searched: int  #: entries whose sup was searched (the rest keep their coefficient sums)
    boxes: int
    converged: bool
    timed_out: bool


def coefficient_bound(p: TrigPoly) -> float:
    """sup |p| over the torus <= its coefficient sum, in the monomial or the Fourier basis
    (every |c^a s^b|, |cos j q|, |sin j q| <= 1), whichever is smaller, plus the pruned tail."""
    fourier = arb(0)
    for c in fourier_terms(p).values():
        fourier += abs(c)
    if p.tail:
        fourier += arb(p.tail)
    return min(p.sup_abs_coefs(), up(fourier))


def _sqrt_sum(m: np.ndarray, v: np.ndarray) -> float:
    """sqrt(sum m v^2), rounded up (arb)."""
    total = arb(0)
    for mi, vi in zip(m, v, strict=True):
        total += arb(int(mi)) * arb(float(vi)) ** 2
    return up(total.sqrt())


def entrywise_frobenius(
    entries: list[TrigPoly],
    domain: dict[int, tuple[float, float]],
    rel_tol: float,
    work: Work,
    label: str = "Frobenius norm",
) -> EntrywiseBound:
    """sqrt(sum_e sup_q p_e(q)^2) over ``domain`` (angle -> (lo, hi), rad), each sup searched
    within the shared budget ``work.max_boxes`` (see the module docstring)."""
    ent, mult_list = distinct_entries(entries)
    m = np.array(mult_list, dtype=float)
    if not ent:
        return EntrywiseBound(0.0, 0.0, 0, 0, 0, True, False)
    coef = np.array([coefficient_bound(p) for p in ent])
    var = sorted(v for v in domain if any(v in p.variables() for p in ent))
    if var:
        lo = np.array([domain[v][0] for v in var])
        hi = np.array([domain[v][1] for v in var])
        X = np.random.default_rng(0).uniform(lo, hi, size=(SAMPLES, len(var)))
        vl, vh = PolyFamily([p.absorb_residues() for p in ent], var).eval_points(X)
    else:
        X = np.zeros((1, 0))
        vl = vh = np.array([[float(p.terms.get((), arb(0)).mid())] for p in ent])
    # per objective 2e (p) and 2e + 1 (-p): attained value, witness, rigorous upper
    vals = np.empty((2 * len(ent), X.shape[0]))
    vals[0::2], vals[1::2] = vl, -vh
    at = vals.argmax(axis=1)
    att = vals[np.arange(vals.shape[0]), at]
    wit = [X[a].copy() for a in at]
    U = np.repeat(coef, 2)  # sup p <= sum |coef|, sup -p too
    L_e = np.maximum(np.maximum(att[0::2], att[1::2]), 0.0)
    sampled = float(np.sqrt((m * L_e**2).sum()))
    objs: dict[int, EigenMaxObjective] = {}
    searched: set[int] = set()
    boxes, timed_out = 0, False
    per = max(64, work.max_boxes // (8 * len(ent)))

    def bound() -> float:
        return _sqrt_sum(m, np.minimum(np.maximum(U[0::2], U[1::2]), coef))

    while var:
        U_e = np.minimum(np.maximum(U[0::2], U[1::2]), coef)
        excess = m * (U_e**2 - L_e**2)
        if bound() <= target_for(sampled, rel_tol) or excess.sum() <= 0:
            break
        order = np.argsort(-excess, kind="stable")
        cum = np.cumsum(excess[order])
        chosen = order[: int(np.searchsorted(cum, GAP_SHARE * cum[-1])) + 1]
        cost = 0
        for e in chosen:
            for i in (2 * e, 2 * e + 1):
                if U[i] <= max(att[i], 0.0) or U[i] < max(U[2 * e], U[2 * e + 1]) * 0.5:
                    continue  # settled, or the other sign decides the entry's sup
                if i not in objs:
                    sign = 1 - 2 * (i % 2)
                    objs[i] = EigenMaxObjective(
                        [[ent[int(e)] * int(sign)]], domain, basis="fourier"
                    )
                share = Work(max_boxes=per, deadline=work.deadline)
                res = prove_max(
                    objs[i], rel_tol, share, lower=float(att[i]), witness=wit[i], parts=2, batch=256
                )
                searched.add(int(e))
                cost += res.boxes
                timed_out |= res.timed_out
                U[i] = min(U[i], res.upper)
                if res.lower > att[i]:
                    att[i] = res.lower
                if timed_out or boxes + cost >= work.max_boxes:
                    break
            if timed_out or boxes + cost >= work.max_boxes:
                break
        boxes += cost
        L_e = np.maximum(np.maximum(att[0::2], att[1::2]), 0.0)
        sampled = float(np.sqrt((m * L_e**2).sum()))
        if work.progress is not None:
            work.progress(
                f"{label} (entrywise): {len(searched)} of {len(ent)} entries searched, "
                f"{boxes} boxes, bound {bound():.6g} (sampled {sampled:.6g})"
            )
        if timed_out or boxes >= work.max_boxes or cost == 0:
            break
        per *= 2
    upper = bound()
    if not math.isfinite(upper):
        raise ArithmeticError(f"{label}: non-finite entrywise bound")
    return EntrywiseBound(
        upper=upper,
        sampled=sampled,
        distinct=len(ent),
        searched=len(searched),
        boxes=boxes,
        converged=upper <= target_for(sampled, rel_tol),
        timed_out=timed_out,
    )
