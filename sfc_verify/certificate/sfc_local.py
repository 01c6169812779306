"""The SFC on its central cell as an exact bilinear form in e, |e|, de, |de| (issue 23).

Near the equilibrium the proof's boxes straddle the memberships' kinks at q~_i = 0 and
dq~_i = 0. There the interval gradient of phi_i as the SFC computes it (tents built of fmin /
fmax, then num / den) is the hull of every tent's two slopes, summed tent by tent, so the slopes of
neighbouring tents, which cancel in phi (the memberships sum to 1), add up: on the stuck boxes
phi_1's gradient enclosure was ~120x its sampled variation. On the central cell
[-a_L, a_R] x [-b_L, b_R] (a, b: the breakpoints of the error and rate partitions next to 0) every
membership is affine on each side of 0, so with p = relu(e) / a_R, n = relu(-e) / a_L (and p', n'
for de)

    mu_c(e) = mu_c(0) + (mu_c(a_R) - mu_c(0)) p + (mu_c(-a_L) - mu_c(0)) n,

and for product inference with memberships summing to 1, phi = sum_rc y_rc mu_c nu_r / 1 =
sum_(u in 1, p, n) sum_(v in 1, p', n') K_uv u v. The cell is symmetric (a_L = a_R = a), so
p = (s + w) / 2, n = (w - s) / 2 with s = e / a, w = |e| / a, and phi = sum K'_uv u v over
u in (1, s, w), v in (1, s', w'): the linear part is smooth (on the paper's arm
phi_1 = 82.29 (s + s') + 19.96 (s w' + w s')), a kink's slope hull only meets the products. That
form is what the proof evaluates on boxes inside the cell (others keep the SFC's own graph);
bench_proof, with the shell multiplier: 9 164 and 31 590 boxes with p, n, 5 986 and 14 524 with
s, w (t in [0, 0.01] and [5, 5.01] s).

Rigour: the identity holds for the real function of the SFC's graph (its float constants), which
is what is checked, in exact rational arithmetic: each membership's graph is evaluated at -l, 0, l
(l = a SHRINK, just inside the cell: at a itself the graph's tents, with rounded slopes, switch
branch a few ulps off it; the cell used is [-l, l]); every fmin / fmax is required to keep one
branch on each closed half (its two arguments, affine there, do not change order strictly between
the ends); only affine operations of the input occur; sum_c mu_c = 1 at the three points (so on
the whole cell); the coefficients K_uv (exact rationals) are written as sums of floats that add up
to them exactly (one float for the terms without s, w: CasADi folds constants). If any check
fails, the joint, and then the proof, keeps the SFC's graph.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import casadi as ca
import numpy as np

from sfc_verify.fuzzy.spec import Membership, SFCInput, SFCJoint, SFCSpec, casadi_ops, membership

_OPS = {getattr(ca, k): k[3:] for k in dir(ca) if k.startswith("OP_")}


def _exact(f: ca.Function, x: Fraction) -> tuple[Fraction, list[Fraction], bool]:
    """(value, a - b at every fmin / fmax, affine): ``f``'s graph evaluated in rationals at x;
    ``affine``: every product or quotient has a constant factor / divisor (so each node is affine
    in x where the branches stay fixed)."""
    w: dict[int, tuple[Fraction, bool]] = {}  # value, depends on x
    gaps: list[Fraction] = []
    affine = True
    out = Fraction(0)
    for k in range(f.n_instructions()):
        op = _OPS.get(f.instruction_id(k), "?")
        ii, oo = f.instruction_input(k), f.instruction_output(k)
        if op == "INPUT":
            w[oo[0]] = (x, True)
            continue
        if op == "CONST":
            w[oo[0]] = (Fraction(float(f.instruction_constant(k))), False)
            continue
        if op == "OUTPUT":
            out = w[ii[0]][0]
            continue
        a, da = w[ii[0]]
        b, db = w[ii[1]] if len(ii) > 1 else (a, da)
        if op == "ADD":
            r = a + b
        elif op == "SUB":
            r = a - b
        elif op == "NEG":
            r = -a
        elif op == "TWICE":
            r = 2 * a
        elif op == "ASSIGN":
            r = a
        elif op == "MUL":
            affine &= not (da and db)
            r = a * b
        elif op == "DIV":
            affine &= not db
            r = a / b
        elif op in ("FMIN", "FMAX"):
            gaps.append(a - b)
            r = min(a, b) if op == "FMIN" else max(a, b)
        else:
            raise ValueError(op)
        w[oo[0]] = (r, da or db)
    return out, gaps, affine


def _membership_values(m: Membership, pts: tuple[float, float, float]) -> list[Fraction] | None:
    """mu(pts) in exact rationals when the graph of mu is affine on [pts[0], pts[1]] and on
    [pts[1], pts[2]], else None."""
    xs = ca.SX.sym("x")
    f = ca.Function("mu", [xs], [membership(m, xs, casadi_ops())])
    try:
        ev = [_exact(f, Fraction(p)) for p in pts]
    except (ValueError, ZeroDivisionError):
        return None
    if not all(e[2] for e in ev):
        return None
    for left, right in ((ev[0][1], ev[1][1]), (ev[1][1], ev[2][1])):
        if any(g1 * g2 < 0 for g1, g2 in zip(left, right, strict=True)):
            return None  # a branch switches strictly inside a half
    return [e[0] for e in ev]


def _cell(inp: SFCInput) -> tuple[float, float] | None:
    """(a_L, a_R): the breakpoints next to 0 (both > 0), or None."""
    bp = inp.breakpoints()
    neg, pos = bp[bp < 0], bp[bp > 0]
    if not len(neg) or not len(pos) or 0.0 not in bp:
        return None
    return float(-neg[-1]), float(pos[0])


#: the cell used: the breakpoints next to 0 pulled in by this factor (at a breakpoint itself the
#: graph's tents, with rounded slopes, switch branch a few ulps off it)
SHRINK = 1.0 - 2.0**-10


def _basis(
    inp: SFCInput,
) -> tuple[tuple[float, float], tuple[float, float], list[tuple[Fraction, ...]]] | None:
    """((a_L, a_R), (l, r), per set (A, B, C)): mu(x) = A + B x / a_R on [0, r] and A - C x / a_L
    on [l, 0] (l = -a_L SHRINK, r = a_R SHRINK), exactly; the sets summing to 1 on [l, r]; None if
    a check fails."""
    cell = _cell(inp)
    if cell is None:
        return None
    aL, aR = cell
    lo, hi = -aL * SHRINK, aR * SHRINK
    coefs: list[tuple[Fraction, ...]] = []
    for m in inp.sets:
        v = _membership_values(m, (lo, 0.0, hi))
        if v is None:
            return None
        coefs.append(
            (
                v[1],
                (v[2] - v[1]) * Fraction(aR) / Fraction(hi),
                (v[0] - v[1]) * Fraction(aL) / -Fraction(lo),
            )
        )
    if tuple(sum(c[k] for c in coefs) for k in range(3)) != (1, 0, 0):
        return None
    return cell, (lo, hi), coefs


def float_terms(v: Fraction) -> list[float]:
    """Floats whose exact sum is v (a dyadic rational), greedily (at most a few)."""
    out: list[float] = []
    rest = v
    while rest != 0 and len(out) < 40:
        f = float(rest)
        if f == 0.0 or not np.isfinite(f):
            raise ValueError("not a sum of floats")
        out.append(f)
        rest -= Fraction(f)
    if rest != 0:
        raise ValueError("not a sum of floats")
    return out


@dataclass(frozen=True)
class LocalJoint:
    """phi_i on its central cell: the scales a, b of s = e / a, w = |e| / a, s' = de / b,
    w' = |de| / b, the cell (``e_cell``, ``de_cell``: e, de within them) and K (3 x 3, rows
    u in (1, s, w), columns v in (1, s', w')) as sums of floats."""

    a: float
    b: float
    e_cell: tuple[float, float]
    de_cell: tuple[float, float]
    K: tuple[tuple[tuple[float, ...], ...], ...]

    def phi(self, e: Any, de: Any) -> Any:
        u = (1.0, e / self.a, ca.fabs(e) / self.a)
        v = (1.0, de / self.b, ca.fabs(de) / self.b)
        out: Any = 0.0
        for j in range(3):
            inner: Any = 0.0
            for i in range(3):
                for k in self.K[i][j]:
                    inner = inner + k * u[i]
            out = out + (inner if j == 0 else inner * v[j])
        return out


def local_joint(joint: SFCJoint) -> LocalJoint | None:
    """The central-cell form of one joint's SFC, or None (minimum inference, a check failed)."""
    if joint.inference != "product" or joint.defuzzification != "centre_average":
        return None
    be, br = _basis(joint.error), _basis(joint.rate)
    if be is None or br is None:
        return None
    y = joint.consequents  # rows: rate sets, columns: error sets
    K = [[Fraction(0)] * 3 for _ in range(3)]
    for r, cr in enumerate(br[2]):
        for c, ce in enumerate(be[2]):
            yrc = Fraction(float(y[r, c]))
            for i in range(3):
                for j in range(3):
                    K[i][j] += yrc * ce[i] * cr[j]
    # the cell is symmetric (breakpoints() holds every breakpoint's mirror image): with a_L = a_R
    # = a, (1, p, n) = (1, (s + w) / 2, (w - s) / 2) in the basis (1, s, w) = (1, x/a, |x|/a)
    if be[0][0] != be[0][1] or br[0][0] != br[0][1]:
        return None
    half = Fraction(1, 2)
    z, one = Fraction(0), Fraction(1)
    S = [[one, z, z], [z, half, half], [z, -half, half]]  # rows old, columns new
    Me = Md = S
    K = [
        [
            sum((Me[k][i] * K[k][m] * Md[m][j] for k in range(3) for m in range(3)), z)
            for j in range(3)
        ]
        for i in range(3)
    ]
    try:
        Kf = tuple(tuple(tuple(float_terms(K[i][j])) for j in range(3)) for i in range(3))
    except ValueError:
        return None
    if any(len(Kf[0][j]) > 1 for j in range(3)):
        return None  # constant terms: CasADi folds a sum of constants, rounding it
    return LocalJoint(be[0][1], br[0][1], be[1], br[1], Kf)


@dataclass(frozen=True)
class LocalSFC:
    """Every joint's central-cell form and the cell as bounds on (q~, dq~) (2n,)."""

    joints: tuple[LocalJoint, ...]
    lower: np.ndarray  #: (-a_L..., -b_L...) per joint
    upper: np.ndarray

    def phi(self, i: int, e: Any, de: Any) -> Any:
        return self.joints[i].phi(e, de)

    def inside(self, xlo: np.ndarray, xhi: np.ndarray) -> np.ndarray:
        """Boxes (B, 2n) of x = (q~, dq~) enclosures lying in the cell of every joint."""
        return np.all((xlo >= self.lower) & (xhi <= self.upper), axis=1)


def local_sfc(spec: SFCSpec) -> LocalSFC | None:
    """The central-cell form of the SFC, or None when a joint has none."""
    js = [local_joint(j) for j in spec.joints]
    if any(j is None for j in js):
        return None
    jj = tuple(j for j in js if j is not None)
    lower = np.array([j.e_cell[0] for j in jj] + [j.de_cell[0] for j in jj])
    upper = np.array([j.e_cell[1] for j in jj] + [j.de_cell[1] for j in jj])
    return LocalSFC(jj, lower, upper)
