"""Verified scalar sum-of-squares upper bounds of the book formulas' entry maxima.

The book constants (k_M = n^2 max |dM_ij/dq_k|, k_C1, k_C2) are a multiplier times the largest
sup |p| over many trig-polynomial entries p. The scalar branch and bound
(:func:`sfc_verify.bounds.methods.eigen_method.book_maximum`) settles most entries in a few boxes
but
converges slowly on the largest ones of arms with 5 or more varying angles (Kinova k_M: 37 % after
10^5 boxes). For those, sup(sign p) <= -lower end of a verified matrix SOS certificate of the 1 x 1
matrix [[-sign p]] (:func:`sfc_verify.bounds.certificates.sos_matrix.lambda_min_certificate`: Gram
blocks from
the entry's sign symmetries, Q checked positive definite rigorously, residual in ball arithmetic).

When p has an odd sign symmetry (p(gq) = -p(q) for a sign action g on the angles, found exactly on
the coefficients as a GF(2) system) sup p = sup(-p), and one certificate serves both signs.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from sfc_verify.bounds.certificates.sos_matrix import gf2_nullspace, lambda_min_certificate
from sfc_verify.bounds.engine.search import target_for
from sfc_verify.bounds.poly.trigpoly import TrigPoly

#: At most this many SOS certificates per book constant (the largest entries first); entries left
#: above the target keep their branch-and-bound upper bound, and the note says how many.
MAX_SOLVES = 12
#: Gram blocks up to this size go to Clarabel, larger ones to SCS (scalar entries of a few units
#: need no interior-point accuracy: Kinova's largest k_M entry, blocks 84 and 78, takes 60 s with
#: Clarabel and 14 s with SCS, both within 1e-4 of the attained value).
CLARABEL_BLOCK = 64
#: SCS's iteration budget per entry; it stops earlier once its primal residual is below
#: SCS_STOP_REL |t| (the bound is then within about that of the SDP value: ample for a 1 % gap).
SCS_ITERS = 5_000
SCS_STOP_REL = 1e-3


def odd_symmetry(p: TrigPoly) -> bool:
    """Whether a sign action g (each angle v -> v, -v, pi - v or v + pi) gives p(g q) = -p(q):
    every monomial of p must change sign, <parity(mu), g> = 1 over GF(2)."""
    if not p.terms:
        return False
    var = sorted(p.variables())
    col = {v: k for k, v in enumerate(var)}
    rows = []
    for m in p.terms:
        row = np.zeros(2 * len(var) + 1, dtype=np.uint8)
        for v, cp, sp in m:
            row[2 * col[v]] = cp % 2
            row[2 * col[v] + 1] = sp % 2
        row[-1] = 1  # A g + 1 = 0: the null vectors with a 1 in the last place
        rows.append(row)
    return any(b[-1] for b in gf2_nullspace(np.array(rows)))


@dataclass(frozen=True)
class Refined:
    """The book maximum after refinement: ``upper`` >= max sup |p| (rigorous), ``solves`` SOS
    certificates computed, ``improved`` objectives whose bound they lowered, ``left`` objectives
    still above the target; ``uppers`` per objective."""

    upper: float
    solves: int
    improved: int
    left: int
    solvers: tuple[str, ...]
    uppers: tuple[float, ...]
    skipped: int = 0  # > 0: that many solves were needed, more than allowed: none was attempted

    def describe(self) -> str:
        if self.skipped:
            return (
                f"scalar SOS not attempted: {self.skipped} entries above the target, more than "
                f"{MAX_SOLVES} solves (a larger work budget leaves fewer)"
            )
        if not self.solves:
            return ""
        used = ", ".join(sorted(set(self.solvers)))
        text = (
            f"{self.solves} largest entries bounded by verified scalar SOS ({used}), "
            f"{self.improved} bounds lowered"
        )
        if self.left:
            text += f"; {self.left} entries still above the target (at most {MAX_SOLVES} solves)"
        return text


def refine_book_maximum(
    entries: list[TrigPoly],
    uppers: tuple[float, ...],
    lower: float,
    rel_tol: float,
    max_solves: int = MAX_SOLVES,
    progress: Callable[[str], None] | None = None,
    label: str = "book",
) -> Refined:
    """Lower the upper bounds of the objectives (entry i with sign +1 at 2i, -1 at 2i + 1) above
    the target of ``lower`` (the best attained |p|) by SOS certificates, largest first; none is
    attempted when more than ``max_solves`` would be needed to reach the target."""
    ups = list(uppers)
    target = target_for(lower, rel_tol)
    order = sorted((i for i in range(len(ups)) if ups[i] > target), key=lambda i: (-ups[i], i))
    odd: dict[int, bool] = {}
    for i in order:
        if i // 2 not in odd:
            odd[i // 2] = odd_symmetry(entries[i // 2])
    needed = len({(i // 2,) if odd[i // 2] else (i // 2, i % 2) for i in order})
    if needed > max_solves:  # the maximum cannot reach the target: no solve is worth its time
        return Refined(
            upper=max(max(ups), lower) if ups else lower,
            solves=0,
            improved=0,
            left=len(order),
            solvers=(),
            uppers=tuple(ups),
            skipped=needed,
        )
    solves = improved = 0
    solvers: list[str] = []
    for i in order:
        if ups[i] <= target:
            continue  # its partner's certificate settled it
        if solves >= max_solves:
            break
        k, sign = divmod(i, 2)
        p = entries[k] if sign == 0 else -entries[k]
        if progress is not None:
            what = f"entry {k}" if sign == 0 else f"minus entry {k}"
            progress(f"{label}: scalar SOS of {what} (bound {ups[i]:.6g} above {target:.6g})")
        cert = lambda_min_certificate(
            [[-p]], max_block=CLARABEL_BLOCK, scs_iters=SCS_ITERS, scs_stop_rel=SCS_STOP_REL
        )
        solves += 1
        if cert is None:
            continue
        solvers.append(cert.solver.split(",")[0])
        bound = -cert.lower
        pairs = [i]
        if odd[k]:
            pairs.append(i ^ 1)  # sup p = sup(-p)
        for j in pairs:
            if bound < ups[j]:
                ups[j] = bound
                improved += 1
    left = sum(1 for u in ups if u > target)
    return Refined(
        upper=max(max(ups), lower),
        solves=solves,
        improved=improved,
        left=left,
        solvers=tuple(solvers),
        uppers=tuple(ups),
    )


__all__ = ["MAX_SOLVES", "Refined", "odd_symmetry", "refine_book_maximum"]
