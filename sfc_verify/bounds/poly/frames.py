"""Near-exact joint rotations rounded to exact ones, with a rigorous bound of what that changes.

URDFs write right angles in decimals: xArm7's ``rpy="-1.5708"`` is 3.67e-6 rad off -pi/2, so the
joint placement rotation has entries 3.7e-6 where the designer meant 0. Those entries are far above
the pruning threshold of the polynomial lift (:data:`~sfc_verify.bounds.robot_constants.PRUNE_REL`)
and nothing cancels: the lift of xArm7's M(q) has 11 345 terms instead of 2 315, and every
derivative grows alike.

:func:`round_frames` replaces every placement rotation within :data:`ROUND_MAX` (entry-wise) of a
signed permutation matrix by that matrix. It changes the robot, so the polynomials of the rounded
arm are not used as they are: :func:`carry_difference` adds to each rounded polynomial's ``tail``
(the rigorous bound of sup |exact - stored| over the torus, see
:class:`~sfc_verify.bounds.poly.trigpoly.TrigPoly`) the coefficient sum of the exact difference
between
the URDF arm's and the rounded arm's polynomial, and the difference's degrees to ``tdeg``. The
result is a rigorous, if wider, description of the URDF arm itself: every enclosure that adds the
tail (interval evaluation, eigenvalue bounds, SOS residuals) stays valid for the URDF's numbers,
and derivatives carry the bound through Bernstein's inequality.

The bound is a sum of |coefficients| (every basis function is at most 1 on the torus; the smaller
of the monomial and the Fourier-basis sums, :func:`coefficient_bound`), so it is loose (xArm7:
||M_raw - M_rounded||_F <= 6.35e-5 rigorous, 1.53e-4 with monomial sums alone, 9.3e-6 sampled).
That is harmless for lambda_max{M}, g_max and the tensor norms, but about half of xArm7's
lambda_min{M} (1.34e-4): lambda_min{M} keeps the polynomials of the URDF arm
(:attr:`~sfc_verify.bounds.poly.lift.RobotPolys.raw`).

Rotations already exact to :data:`ROUND_MIN` (Panda's pi/2, the bundled UR5's 1.5707963267949)
are left alone: the lift's pruning handles their 1e-16 entries, and the arm's polynomials stay
bit-identical to an unrounded run.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from flint import arb

from sfc_verify.bounds.poly.polyfam import fourier_terms
from sfc_verify.bounds.poly.trigpoly import TrigPoly, max_degrees, pruning, up
from sfc_verify.robot.tree import KinematicTree

#: Largest entry-wise change of a rotation that counts as "near-exact" (dimensionless): about the
#: angle error in rad. 4-decimal right angles (1.5708: 3.7e-6) qualify; 3-decimal ones (1.571:
#: 2e-4) do not, their difference bound would cost more than the smaller polynomials save.
ROUND_MAX = 1e-5
#: Rotations whose entries are all within this of a signed permutation are already exact for the
#: lift (pruned as today) and are not rounded.
ROUND_MIN = 1e-12


@dataclass(frozen=True)
class FrameRounding:
    """Which joint placement rotations were rounded, and by how much (largest entry change)."""

    joints: tuple[int, ...]
    max_change: float

    def __bool__(self) -> bool:
        return bool(self.joints)

    def describe(self) -> str:
        """One phrase for a constant's method text (empty when nothing was rounded)."""
        if not self.joints:
            return ""
        js = ", ".join(str(j + 1) for j in self.joints)
        return (
            f"polynomials of the arm with the placement rotations of joints {js} rounded to exact "
            f"axis permutations (largest entry change {self.max_change:.3g}), the rigorous bound "
            "of the difference to the URDF arm's polynomials (coefficient sum) carried in each "
            "enclosure"
        )


def nearest_signed_permutation(R: np.ndarray) -> np.ndarray | None:
    """The signed permutation matrix nearest to the 3 x 3 matrix R entry-wise, or None when the
    entry-wise rounding of R is not one."""
    P = np.round(np.asarray(R, dtype=float))
    if not np.all(np.isin(P, (-1.0, 0.0, 1.0))):
        return None
    if not (np.all(np.abs(P).sum(axis=0) == 1) and np.all(np.abs(P).sum(axis=1) == 1)):
        return None
    return P + 0.0  # (no negative zeros)


def round_frames(tree: KinematicTree) -> tuple[KinematicTree, FrameRounding]:
    """The tree with near-exact placement rotations (entry change in (ROUND_MIN, ROUND_MAX])
    replaced by exact signed permutations, and what was rounded. The tree is returned unchanged
    (the same object) when nothing qualifies."""
    Rs = list(tree.placement_R)
    joints, worst = [], 0.0
    for i, R in enumerate(Rs):
        P = nearest_signed_permutation(R)
        if P is None:
            continue
        change = float(np.max(np.abs(R - P)))
        if ROUND_MIN < change <= ROUND_MAX:
            Rs[i] = P
            joints.append(i)
            worst = max(worst, change)
    if not joints:
        return tree, FrameRounding((), 0.0)
    return replace(tree, placement_R=tuple(Rs)), FrameRounding(tuple(joints), worst)


def coefficient_bound(p: TrigPoly) -> float:
    """An upper bound of sup |p| over the torus (p's stored terms, tail excluded): the smaller of
    its coefficient sums in the monomial basis c^a s^b and in the Fourier basis cos(j q), sin(j q)
    (every basis function is at most 1 in absolute value; the Fourier coefficients are exact
    dyadic combinations, :func:`~sfc_verify.bounds.poly.polyfam.fourier_terms`). The Fourier sum is
    the smaller one on rounding differences (xArm7's M: ||.||_F bound 1.53e-4 in monomials,
    6.35e-5 in the Fourier basis), since the reduction s^2 = 1 - c^2 leaves large cancelling
    monomial coefficients."""
    mono = p.sup_abs_coefs(with_tail=False)
    fourier = up(sum((abs(c) for c in fourier_terms(p).values()), arb(0)))
    return min(mono, fourier)


def carry_difference(rounded: TrigPoly, raw: TrigPoly) -> TrigPoly:
    """``rounded``'s stored terms with a tail that bounds sup |exact raw - stored rounded| over
    the torus: :func:`coefficient_bound` of raw - rounded (exact ball arithmetic, no pruning)
    plus raw's own tail; tdeg covers the degrees of both (the difference is a trigonometric
    polynomial of at most those degrees, so :meth:`TrigPoly.diff` may apply Bernstein's
    inequality)."""
    with pruning(0.0):
        diff = raw - TrigPoly(rounded.terms)
    gap = arb(coefficient_bound(diff)) + arb(raw.tail)
    tail = up(gap) if not gap.is_zero() else 0.0
    tdeg = max_degrees(diff.degrees(), raw.tdeg)
    return TrigPoly(rounded.terms, tail, tdeg if tail else None)
