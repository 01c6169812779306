"""The arm's dynamics as polynomials on the cos/sin lift of the joint torus.

Every quantity the robot constants need, as :class:`~sfc_verify.bounds.poly.trigpoly.TrigPoly` in
the
joint angles (variable i = joint i, rad), built by running the generic-scalar recursive Newton-Euler
algorithm (:mod:`sfc_verify.robot.rnea`) with Arb-ball constants, so every coefficient is a rigorous
enclosure:

- ``M[i][j]`` (kg m^2): column j is tau(q, 0, e_j) without gravity;
- ``g[i]`` (N m): tau(q, 0, 0) with gravity;
- ``dM[k][i][j]`` = dM_ij/dq_k (kg m^2/rad);
- ``c[i][j][k]`` = c_ijk = 1/2 (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k) (kg m^2), C_kj = sum_i c_ijk
  dq_i;
- ``dc[l][i][j][k]`` = dc_ijk/dq_l (kg m^2/rad);
- ``dg[i][j]`` = dg_i/dq_j (N m/rad).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

from flint import arb

from sfc_verify.bounds.poly.frames import FrameRounding, carry_difference, round_frames
from sfc_verify.bounds.poly.trigpoly import TrigPoly, pruning
from sfc_verify.robot.rnea import rnea
from sfc_verify.robot.tree import KinematicTree

Mat = list[list[TrigPoly]]


def _poly(x: TrigPoly | arb | float) -> TrigPoly:
    return x if isinstance(x, TrigPoly) else TrigPoly.const(x)


@dataclass
class RobotPolys:
    """Polynomial dynamics of one arm (see the module docstring)."""

    n: int
    M: Mat
    g: list[TrigPoly]
    #: The polynomials of the URDF arm itself when these are those of its rounded frames
    #: (:meth:`from_tree_rounded`), else None (these are the URDF arm's).
    raw: RobotPolys | None = None
    #: What was rounded (empty when nothing was).
    rounding: FrameRounding = FrameRounding((), 0.0)

    @classmethod
    def from_tree_rounded(cls, tree: KinematicTree, prune_rel: float = 0.0) -> RobotPolys:
        """The polynomials of ``tree`` with its near-exact frames rounded
        (:func:`~sfc_verify.bounds.poly.frames.round_frames`), each carrying the rigorous bound of
        its
        difference to the URDF arm's polynomial in its tail, so that they describe the URDF arm;
        ``raw`` keeps the URDF arm's own polynomials (for lambda_min{M}). Without a near-exact
        frame, simply the URDF arm's polynomials. Both lifts are pruned at ``prune_rel``."""
        rounded_tree, how = round_frames(tree)
        with pruning(prune_rel):
            raw = cls.from_tree(tree)
            if not how:
                return raw
            rnd = cls.from_tree(rounded_tree)
        n = raw.n
        low = {
            (i, j): carry_difference(rnd.M[i][j], raw.M[i][j])
            for i in range(n)
            for j in range(i + 1)
        }
        M = [[low[max(i, j), min(i, j)] for j in range(n)] for i in range(n)]
        g = [carry_difference(rnd.g[i], raw.g[i]) for i in range(n)]
        return cls(n=n, M=M, g=g, raw=raw, rounding=how)

    @classmethod
    def from_tree(cls, tree: KinematicTree) -> RobotPolys:
        n = tree.n
        q = list(range(n))
        zeros = [0.0] * n
        cols = []
        for j in range(n):
            e = [0.0] * n
            e[j] = 1.0
            cols.append(
                [
                    _poly(t)
                    for t in rnea(tree, q, zeros, e, TrigPoly.sin, TrigPoly.cos, arb, gravity=False)
                ]
            )
        M = [
            [cols[max(i, j)][min(i, j)] for j in range(n)] for i in range(n)
        ]  # mirror the lower triangle
        g = [
            _poly(t)
            for t in rnea(tree, q, zeros, zeros, TrigPoly.sin, TrigPoly.cos, arb, gravity=True)
        ]
        return cls(n=n, M=M, g=g)

    @cached_property
    def dM(self) -> list[Mat]:
        n = self.n
        return [[[self.M[i][j].diff(k) for j in range(n)] for i in range(n)] for k in range(n)]

    @cached_property
    def c(self) -> list[Mat]:
        n, D = self.n, self.dM
        half = arb(0.5)
        return [
            [[(D[i][k][j] + D[j][k][i] - D[k][i][j]) * half for k in range(n)] for j in range(n)]
            for i in range(n)
        ]

    @cached_property
    def dc(self) -> list[list[Mat]]:
        n = self.n
        return [
            [[[self.c[i][j][k].diff(l) for k in range(n)] for j in range(n)] for i in range(n)]
            for l in range(n)
        ]

    @cached_property
    def dg(self) -> Mat:
        n = self.n
        return [[self.g[i].diff(j) for j in range(n)] for i in range(n)]

    def depends_on(self, polys) -> list[int]:
        """Sorted joint indices any of the (nested lists of) polynomials depends on."""
        out: set[int] = set()

        def walk(x):
            if isinstance(x, TrigPoly):
                out.update(x.variables())
            else:
                for y in x:
                    walk(y)

        walk(polys)
        return sorted(out)
