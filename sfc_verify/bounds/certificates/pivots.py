"""A certified lower bound of inf_q lambda_min(M(q)) from the LDL' pivots of M(q) - mu I.

For a serial chain, M(q) - mu I is the mass matrix of the same chain with an armature (rotor
inertia) of -mu at every joint. The articulated-body recursion from the tip computes the pivots of
its LDL' elimination taken from the last joint upwards (the symmetric Gaussian elimination in the
order n, n - 1, ..., 1): with s_i = (axis_i, 0) the joint's motion subspace and I_i the spatial
inertia of body i (both in joint i's frame, motion vectors ordered (omega, v)),

    I^A_i = I_i + X_{i+1}' I^a_{i+1} X_{i+1},   U_i = I^A_i s_i,   D_i = s_i' U_i - mu,
    I^a_i = I^A_i - U_i U_i' / D_i,

X_{i+1}(q_{i+1}) the motion transform from joint i's frame to joint i+1's. D_n = M_nn - mu is a
constant and D_i depends on q_{i+1}, ..., q_n only (the subtree beyond joint i moves rigidly with
it). A symmetric matrix is positive definite iff every pivot of its elimination is positive
(Sylvester), so M(q) - mu I > 0, i.e. lambda_min(M(q)) > mu, for every q of a box on which every
D_i, evaluated in ball arithmetic (python-flint's Arb) over the box, is positive.

The recursion is evaluated with every number of :class:`~sfc_verify.robot.tree.KinematicTree`
taken as exact (the floats of the URDF arm, as the polynomial lift takes them; the joint rotation
is I + s K + (1 - c) K^2 with K^2 the float product, as :func:`~sfc_verify.robot.rnea.rnea`), all
arithmetic rigorous (outward-rounded Arb balls). A joint rotation of an articulated inertia is
expanded exactly as B I B' = C_0 + c C_1 + s C_2 + cos(2q) C_3 + sin(2q) C_4.

Two things make it work on 7-joint arms (measured on xArm7, where lambda_min = 1.345e-4 kg m^2
and the proximal entries of M are 0.1-3 kg m^2):

1. **First-order Taylor models** (:class:`TaylorPivots`): every quantity is its value at the box
   midpoint plus enclosures of its derivatives over the box times the half-widths. The plain ball
   recursion loses the cancellation in I^A - U U'/D (entries of kg m^2 cancelling to a pivot of
   1e-2): its widths grow 3-5x per joint, and a box 0.01 rad wide already fails.
2. **Segments with stand-in inertias** (:class:`Segment`, :func:`prove_segment`): the chain is cut
   (default :func:`segments_for`: the wrist's three joints, then pairs). The Schur complement of a
   tip segment is the mass matrix of the rest of the chain carrying the segment's articulated
   inertia I^a(q), and that mass matrix is linear and monotone (Loewner) in the carried inertia.
   So it suffices to prove, over the segment's own angles only, that its pivots are positive and
   I^a(q) - J > 0 (:func:`positive_definite`) for a constant stand-in J
   (:func:`stand_in`, invariant under the rotation of the joint it hangs on), and then the same
   for the rest of the chain carrying J. Each segment is a branch and bound over one to three
   angles; the stand-ins are chosen on samples (:func:`choose_stand_ins`, floats) and only
   checked by the proof. The negative part of I^a (the armature -mu) lies along the lowest
   joint's axis a, hence J = diag(-gamma (I - a a') - gamma_a a a', m I).

Measured (2 cores shared with other work; certified lower end / sampled minimum of 20 000 q,
boxes of the proof, seconds of the whole call with the failed attempts): xArm7 0.99 (1.3316e-4 /
1.3450e-4 kg m^2), 12 887 boxes, 9 s; Panda (fingers held) 0.9 (3.957e-3 / 4.397e-3), 9 549, 12 s;
Baxter's left arm 0.75 (2.555e-3 / 3.407e-3), 380, 121 s; Kinova 0.85 (7.548e-5 / 8.880e-5), 221,
155 s; Z1 (gripper held) 0.6 (2.977e-4 / 4.962e-4), 331, 212 s. The higher fractions fail
because no stand-in of this form fits the samples, or because the fitted ones leave a tip segment
of three or four joints that does not converge within the attempt's budget.

:func:`lambda_min_pivots` tries mu = f x (an attained value) for f in :data:`FRACTIONS` and returns
the first that is proven.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from flint import arb, arb_mat

from sfc_verify.robot.tree import KinematicTree


def _mat(a: np.ndarray) -> arb_mat:
    """The float matrix ``a`` as an exact arb_mat."""
    a = np.asarray(a, dtype=float)
    return arb_mat(a.shape[0], a.shape[1], [arb(float(x)) for x in a.ravel()])


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _blockdiag(a: np.ndarray) -> np.ndarray:
    out = np.zeros((6, 6))
    out[:3, :3] = a
    out[3:, 3:] = a
    return out


def spatial_inertia(m: float, c: np.ndarray, Ic: np.ndarray) -> arb_mat:
    """[[I_c + m(|c|^2 I - c c'), m [c]x], [-m [c]x, m I]] (about the joint frame's origin,
    motion vectors (omega, v)), in exact ball arithmetic from the floats."""
    M, C = arb(m), [arb(float(x)) for x in c]
    cc = C[0] * C[0] + C[1] * C[1] + C[2] * C[2]
    z = arb(0)
    S = [[z, -C[2], C[1]], [C[2], z, -C[0]], [-C[1], C[0], z]]
    rows = []
    for i in range(3):
        row = [arb(float(Ic[i, j])) + M * ((cc if i == j else 0) - C[i] * C[j]) for j in range(3)]
        row += [M * S[i][j] for j in range(3)]
        rows.append(row)
    for i in range(3):
        row = [-M * S[i][j] for j in range(3)]
        row += [M if i == j else arb(0) for j in range(3)]
        rows.append(row)
    return arb_mat(rows)


def _outer(u: arb_mat) -> arb_mat:
    """u u' of a 6 x 1 ball vector, each entry from the balls of u (u_i^2 as a square)."""
    v = [u[i, 0] for i in range(6)]
    sq = [abs(x) * abs(x) for x in v]  # (x ** 2 of an exact 0 is nan in Arb)
    return arb_mat([[sq[i] if i == j else v[i] * v[j] for j in range(6)] for i in range(6)])


class ChainPivots:
    """The pivots D_i of M(q) - mu I of a serial revolute chain (module docstring)."""

    def __init__(self, tree: KinematicTree) -> None:
        if any(p != i - 1 for i, p in enumerate(tree.parents)):
            raise ValueError("the pivot recursion needs a serial chain (parent of joint i = i - 1)")
        n = tree.n
        self.n = n
        self.axis = tuple(np.asarray(a, dtype=float) for a in tree.axis)
        self.body = [spatial_inertia(tree.mass[i], tree.com[i], tree.inertia[i]) for i in range(n)]
        self.s = [_mat(np.concatenate([tree.axis[i], np.zeros(3)])[:, None]) for i in range(n)]
        self.sT = [x.transpose() for x in self.s]
        self.P: list[tuple[arb_mat, ...]] = []
        self.PT: list[tuple[arb_mat, ...]] = []
        self.Xpl: list[arb_mat] = []
        self.XplT: list[arb_mat] = []
        for i in range(n):
            K = _skew(tree.axis[i])
            K2 = K @ K
            # Rot(q) = (I + K2) + c (-K2) + s K
            Ps = tuple(_mat(_blockdiag(a)) for a in (np.eye(3) + K2, -K2, K))
            self.P.append(Ps)
            self.PT.append(tuple(a.transpose() for a in Ps))
            Rp = _mat(tree.placement_R[i])
            RpT = Rp.transpose()
            Sp = _mat(_skew(tree.placement_p[i]))
            low = -(RpT * Sp)
            rows = [[RpT[r, c] for c in range(3)] + [arb(0)] * 3 for r in range(3)]
            rows += [
                [low[r, c] for c in range(3)] + [RpT[r, c] for c in range(3)] for r in range(3)
            ]
            X = arb_mat(rows)
            self.Xpl.append(X)
            self.XplT.append(X.transpose())

    def _rotate(self, i: int, Ia: arb_mat, lo: float, hi: float) -> arb_mat:
        """B Ia B' for B = blockdiag(Rot_i(q), Rot_i(q)), q in [lo, hi], by its harmonics."""
        P, PT = self.P[i], self.PT[i]
        Q = [[P[a] * Ia * PT[b] for b in range(3)] for a in range(3)]
        half = arb(0.5)
        C0 = Q[0][0] + (Q[1][1] + Q[2][2]) * half
        C1 = Q[1][0] + Q[0][1]
        C2 = Q[2][0] + Q[0][2]
        C3 = (Q[1][1] - Q[2][2]) * half
        C4 = (Q[1][2] + Q[2][1]) * half
        m, r = 0.5 * (lo + hi), 0.5 * (hi - lo)
        q = arb(m, r * (1 + 1e-15) + 1e-300) if r > 0 else arb(m)
        q2 = q * 2
        return C0 + C1 * q.cos() + C2 * q.sin() + C3 * q2.cos() + C4 * q2.sin()

    def _step(self, i: int, Ia: arb_mat | None, mu_b: arb) -> tuple[arb, arb_mat, arb_mat]:
        """(D_i, I^A_i, U_i) of joint i given the transferred articulated inertia of its child."""
        IA = self.body[i] if Ia is None else self.body[i] + Ia
        U = IA * self.s[i]
        return (self.sT[i] * U)[0, 0] - mu_b, IA, U

    def _transfer(self, i: int, Ia: arb_mat, lo: float, hi: float) -> arb_mat:
        """X_i' Ia X_i: an inertia in joint i's frame expressed in its parent's frame, q_i in
        [lo, hi]."""
        return self.XplT[i] * self._rotate(i, Ia, lo, hi) * self.Xpl[i]

    def pivots_at(self, mu: float, q: np.ndarray) -> list[float]:
        """The pivots at one point (midpoints of the balls), joint n - 1 first (for tests)."""
        out = []
        chk_q = np.asarray(q, dtype=float)
        mu_b = arb(mu)
        Ia: arb_mat | None = None
        for i in range(self.n - 1, -1, -1):
            IA = self.body[i] if Ia is None else self.body[i] + Ia
            U = IA * self.s[i]
            D = (self.sT[i] * U)[0, 0] - mu_b
            out.append(float(D.mid()))
            if i == 0:
                break
            Ia = IA - _outer(U) / D
            J = self._rotate(i, Ia, float(chk_q[i]), float(chk_q[i]))
            Ia = self.XplT[i] * J * self.Xpl[i]
        return out


def _mid_rad(A: arb_mat) -> tuple[np.ndarray, np.ndarray]:
    """Float midpoints and radii of a ball matrix, the radii covering the rounding of the
    midpoints to floats (rounded up)."""
    r, c = A.nrows(), A.ncols()
    mid = np.empty((r, c))
    rad = np.empty((r, c))
    for i in range(r):
        for j in range(c):
            x = A[i, j]
            m = float(x.mid())
            mid[i, j] = m
            rad[i, j] = float(x.rad()) + abs(m) * _EPS + 1e-300
    return mid, np.nextafter(rad * (1 + 2 * _EPS), np.inf)


_EPS = float(np.finfo(float).eps)


def positive_definite(A: arb_mat) -> bool:
    """Whether every symmetric matrix in the ball matrix ``A`` (n x n) is positive definite,
    proven by a scaled test in the eigenbasis of its midpoint C.

    With V the float eigenvectors of C (nonsingular when ||V'V - I||_inf < 1, checked with its
    rounding error), B = V'AV has B_jj >= d_j := (V'CV)_jj - (|V|'R|V| + e)_jj and |B_ij| <=
    H_ij := |(V'CV)_ij| + (|V|'R|V| + e)_ij (R the radii, e the a-priori error g |V|'|C||V| of
    the float products). If every d_j > 0, x'Bx >= |z|^2 - z'Gz with z_j = sqrt(d_j) |x_j| and
    G_ij = H_ij / sqrt(d_i d_j) (zero diagonal), so B > 0, hence A > 0, when rho(G) < 1 (a
    Collatz-Wielandt upper bound). Each off-diagonal perturbation counts against the geometric
    mean of its two directions' own eigenvalues, not against the smallest."""
    C0, R = _mid_rad(A)
    if not (np.all(np.isfinite(C0)) and np.all(np.isfinite(R))):
        return False
    # a symmetric member S has |S - C0| <= R and |S - C0'| <= R', so |S - C| <= max(R, R')
    C = 0.5 * (C0 + C0.T)
    R = np.nextafter(np.maximum(R, R.T) * (1 + 2 * _EPS), np.inf)
    n = C.shape[0]
    g = (2 * n + 4) * _EPS
    _, V = np.linalg.eigh(C)
    aV = np.abs(V)
    W = V.T @ V
    if (np.abs(W - np.eye(n)) + g * (aV.T @ aV)).sum(axis=1).max() * (1 + g) >= 0.5:
        return False
    L = V.T @ C @ V
    E = aV.T @ R @ aV * (1 + g) + g * (aV.T @ np.abs(C) @ aV) * (1 + g)
    E = np.nextafter(E, np.inf)
    d = np.nextafter(np.diag(L) - np.diag(E), -np.inf)
    if not np.all(d > 0):
        return False
    H = np.abs(L) + E
    np.fill_diagonal(H, 0.0)
    sq = np.nextafter(np.sqrt(d) * (1 - 2 * _EPS), -np.inf)
    G = np.nextafter(H / np.outer(sq, sq) * (1 + 4 * _EPS), np.inf)
    return bool(_perron_upper(G) < 1.0)


def _perron_upper(G: np.ndarray) -> float:
    """A rigorous upper bound of the spectral radius of the non-negative matrix G
    (Collatz-Wielandt: max_i (G x)_i / x_i for any x > 0)."""
    n = G.shape[0]
    w, U = np.linalg.eigh(0.5 * (G + G.T))
    x = np.abs(U[:, -1])
    x = np.maximum(x, 1e-150 + 1e-30 * x.max())
    y = np.nextafter((G @ x) * (1 + (n + 2) * _EPS), np.inf)
    return float(np.nextafter(y / x, np.inf).max() * (1 + 2 * _EPS))


def branch_and_bound(
    check, lo0: np.ndarray, hi0: np.ndarray, max_boxes: int, deadline: float | None
):
    """Depth-first branch and bound: ``check(lo, hi)`` returns None when the box is proven,
    else the indices of the variables the failing test depends on (the widest of them is
    halved; ties to the last). Returns (proven, boxes, reason)."""
    stack = [(lo0, hi0)]
    boxes = 0
    while stack:
        if boxes >= max_boxes:
            return False, boxes, "box budget spent"
        if deadline is not None and time.monotonic() > deadline:
            return False, boxes, "wall-clock budget spent"
        lo, hi = stack.pop()
        boxes += 1
        dep = check(lo, hi)
        if dep is None:
            continue
        if isinstance(dep, int):
            j = dep
            if hi[j] - lo[j] < MIN_WIDTH:
                return False, boxes, "a box at the resolution limit failed"
        else:
            if len(dep) == 0:
                return False, boxes, "a test that depends on no angle failed"
            dep = np.asarray(dep)
            w = hi[dep] - lo[dep]
            if w.max() < MIN_WIDTH:
                return False, boxes, "a box at the resolution limit failed"
            j = int(dep[np.flatnonzero(w == w.max())[-1]])
        m = 0.5 * (lo[j] + hi[j])
        a_hi, b_lo = hi.copy(), lo.copy()
        a_hi[j] = m
        b_lo[j] = m
        stack.append((b_lo, hi))
        stack.append((lo, a_hi))
    return True, boxes, ""


class _TM:
    """A first-order Taylor model of a matrix function of the box's angles: ``P`` its value at
    the midpoint, ``G[k]`` enclosures of its derivative along variable k over the box, ``V`` an
    enclosure over the box (P + sum_k G[k] [-r_k, r_k], the mean value theorem)."""

    __slots__ = ("P", "V", "G")

    def __init__(self, P, V, G) -> None:
        self.P, self.V, self.G = P, V, G


class TaylorPivots(ChainPivots):
    """The recursion of :class:`ChainPivots` in first-order Taylor models (mean-value forms):
    every quantity is its midpoint value plus derivative enclosures over the box times the
    half-widths, so the dependency of the ball recursion (the same angle entering many entries)
    costs only at second order."""

    def _run(
        self,
        mu: float,
        lo: np.ndarray,
        hi: np.ndarray,
        first: int,
        last: int,
        Ia0: arb_mat | None,
        variables: list[int],
    ) -> tuple[int | None, _TM | None]:
        """Pivots of joints first, first - 1, ..., last (with the constant inertia ``Ia0`` in
        joint first's frame added to body first, or none); the box's angles ``variables`` are
        the Taylor variables. Returns (failing joint, None) or (None, I^a_last as a model, in
        joint last's frame)."""
        mid = 0.5 * (lo + hi)
        rad = np.nextafter(np.maximum(hi - mid, mid - lo), np.inf)
        pos = {v: k for k, v in enumerate(variables)}
        dels = [arb(0, float(rad[v]) * (1 + 1e-15) + 1e-300) for v in variables]
        zero = arb_mat(6, 6)

        def mv(P, G):
            V = P
            for g, dl in zip(G, dels, strict=True):
                V = V + g * dl
            return V

        Ia: _TM | None = None
        if Ia0 is not None:
            Ia = _TM(Ia0, Ia0, [zero] * len(variables))
        mu_b = arb(mu)
        for i in range(first, last - 1, -1):
            body = self.body[i]
            if Ia is None:
                IA = _TM(body, body, [zero] * len(variables))
            else:
                IA = _TM(body + Ia.P, body + Ia.V, Ia.G)
            s, sT = self.s[i], self.sT[i]
            UP, UG = IA.P * s, [g * s for g in IA.G]
            UV = mv(UP, UG)
            DP = (sT * UP)[0, 0] - mu_b
            DG = [(sT * g)[0, 0] for g in UG]
            DV = DP
            for g, dl in zip(DG, dels, strict=True):
                DV = DV + g * dl
            if not DV > 0:
                self.last_share = np.array(
                    [
                        float(abs(g).upper()) * float(rad[v])
                        for g, v in zip(DG, variables, strict=True)
                    ]
                )
                return i, None
            # I^a = I^A - U U' / D
            UUP = UP * UP.transpose()
            UUV = UV * UV.transpose()
            OG = [
                (g * UV.transpose() + UV * g.transpose()) / DV - UUV * (dg / (DV * DV))
                for g, dg in zip(UG, DG, strict=True)
            ]
            AP = IA.P - UUP / DP
            AG = [a - o for a, o in zip(IA.G, OG, strict=True)]
            if i == last:
                return None, _TM(AP, mv(AP, AG), AG)
            AV = mv(AP, AG)
            Ia = self._rotate_tm(
                i, _TM(AP, AV, AG), float(mid[i]), float(lo[i]), float(hi[i]), pos.get(i)
            )
            Ia = _TM(
                self.XplT[i] * Ia.P * self.Xpl[i],
                self.XplT[i] * Ia.V * self.Xpl[i],
                [self.XplT[i] * g * self.Xpl[i] for g in Ia.G],
            )
        return None, Ia

    def _harmonics(self, i: int, Ia: arb_mat) -> list[arb_mat]:
        P, PT = self.P[i], self.PT[i]
        Q = [[P[a] * Ia * PT[b] for b in range(3)] for a in range(3)]
        half = arb(0.5)
        return [
            Q[0][0] + (Q[1][1] + Q[2][2]) * half,
            Q[1][0] + Q[0][1],
            Q[2][0] + Q[0][2],
            (Q[1][1] - Q[2][2]) * half,
            (Q[1][2] + Q[2][1]) * half,
        ]

    def _rotate_tm(self, i: int, X: _TM, m: float, lo: float, hi: float, k: int | None) -> _TM:
        """B X B' (joint i's rotation, q_i in [lo, hi] with midpoint m; ``k``: q_i's Taylor
        variable, or None when q_i is not one)."""
        qm = arb(m)
        r = 0.5 * (hi - lo)
        qb = arb(m, r * (1 + 1e-15) + 1e-300) if r > 0 else qm

        def f(q):
            return [arb(1), q.cos(), q.sin(), (2 * q).cos(), (2 * q).sin()]

        def df(q):
            return [arb(0), -q.sin(), q.cos(), -2 * (2 * q).sin(), 2 * (2 * q).cos()]

        fm, fb = f(qm), f(qb)
        HP = self._harmonics(i, X.P)
        HV = self._harmonics(i, X.V)
        P = sum((h * c for h, c in zip(HP[1:], fm[1:], strict=True)), HP[0])
        V = sum((h * c for h, c in zip(HV[1:], fb[1:], strict=True)), HV[0])
        G = []
        for j, g in enumerate(X.G):
            Hg = self._harmonics(i, g)
            Gj = sum((h * c for h, c in zip(Hg[1:], fb[1:], strict=True)), Hg[0])
            if k == j:
                dfb = df(qb)
                Gj = Gj + sum((h * c for h, c in zip(HV[1:], dfb[1:], strict=True)), arb_mat(6, 6))
            G.append(Gj)
        return _TM(P, V, G)


#: Boxes narrower than this (rad) along the variable to split are not split further.
MIN_WIDTH = 1e-7


def stand_in(
    gamma: float, mass: float, axis: np.ndarray | None = None, gamma_axis: float = 0.0
) -> arb_mat:
    """[[-gamma (I - a a') - gamma_axis a a', 0], [0, mass I]] (kg m^2, kg; a = ``axis``, a unit
    coordinate vector, or none: -gamma I): the constant inertia that replaces a subtree,
    invariant under the rotations about a."""
    a = np.zeros(3) if axis is None else np.asarray(axis, dtype=float)
    ga = gamma if axis is None else gamma_axis
    rows = [[arb(0)] * 6 for _ in range(6)]
    for i in range(3):
        for j in range(3):
            aa = arb(float(a[i] * a[j]))
            rows[i][j] = -arb(gamma) * ((arb(1) if i == j else arb(0)) - aa) - arb(ga) * aa
        rows[i + 3][i + 3] = arb(mass)
    return arb_mat(rows)


@dataclass(frozen=True)
class Segment:
    """Joints ``first`` down to ``last`` (0-based) of the chain; the subtree beyond ``first``
    replaced by the stand-in ``carried`` = (gamma, gamma_axis, mass) at joint first + 1 (none for
    the tip; :func:`stand_in` about that joint's axis), and, unless ``last`` is 0, the segment's
    own articulated inertia at joint ``last`` bounded below by the stand-in ``bound``."""

    first: int
    last: int
    carried: tuple[float, float, float] | None
    bound: tuple[float, float, float] | None

    @property
    def variables(self) -> list[int]:
        return list(range(self.last + 1, self.first + 1))


@dataclass(frozen=True)
class SegmentResult:
    proven: bool
    boxes: int
    reason: str = ""


def prove_segment(
    chain: TaylorPivots,
    mu: float,
    seg: Segment,
    max_boxes: int,
    deadline: float | None = None,
) -> SegmentResult:
    """Branch and bound over the segment's angles: every pivot of its joints positive and (when
    ``seg.bound``) its articulated inertia minus the outgoing stand-in positive definite."""
    n = chain.n
    carried = None
    if seg.carried is not None:
        g, ga, m = seg.carried
        J_in = stand_in(g, m, chain.axis[seg.first + 1], ga)
        carried = chain._transfer(seg.first + 1, J_in, -math.pi, math.pi)
    J = None
    if seg.bound is not None:
        g, ga, m = seg.bound
        J = stand_in(g, m, chain.axis[seg.last], ga)
    var = seg.variables

    def check(lo, hi):
        k, Ia = chain._run(mu, lo, hi, seg.first, seg.last, carried, var)
        if k is not None:
            sh = chain.last_share
            if len(sh) and sh.max() > 0:
                return var[int(np.argmax(sh))]
            return var
        if J is None:
            return None
        assert Ia is not None
        if positive_definite(Ia.V - J):
            return None
        return var

    lo0 = np.zeros(n)
    hi0 = np.zeros(n)
    lo0[var] = -math.pi
    hi0[var] = math.pi
    ok, boxes, why = branch_and_bound(check, lo0, hi0, max_boxes, deadline)
    return SegmentResult(ok, boxes, why)


def segments_for(n: int) -> list[tuple[int, int]]:
    """The default cut of an n-joint chain into segments (first, last), tip first: the last
    three joints (the wrist: two angles), then pairs of joints (one angle each), the rest."""
    if n <= 3:
        return [(n - 1, 0)]
    out = [(n - 1, n - 3)]
    top = n - 4
    while top >= 0:
        last = max(top - 1, 0)
        out.append((top, last))
        top = last - 1
    return out


class FloatChain:
    """The recursion in floats at sample points (to choose the stand-ins; nothing is proven)."""

    def __init__(self, chain: ChainPivots, tree: KinematicTree) -> None:
        def f(x: arb_mat) -> np.ndarray:
            return np.array(
                [[float(x[a, b].mid()) for b in range(x.ncols())] for a in range(x.nrows())]
            )

        self.body = [f(b) for b in chain.body]
        self.s = [f(x)[:, 0] for x in chain.s]
        self.Xpl = [f(x) for x in chain.Xpl]
        self.K = [_skew(a) for a in tree.axis]

    def carry(self, i: int, J: np.ndarray) -> np.ndarray:
        return self.Xpl[i].T @ J @ self.Xpl[i]

    def run(self, Q: np.ndarray, mu: float, first: int, last: int, carried: np.ndarray | None):
        """(I^a_last (N, 6, 6), smallest pivot (N,)) at the sample points Q (N, n)."""
        N = len(Q)
        Ia = None if carried is None else np.broadcast_to(carried, (N, 6, 6))
        low = np.full(N, np.inf)
        for i in range(first, last - 1, -1):
            IA = self.body[i] if Ia is None else self.body[i] + Ia
            IA = np.broadcast_to(IA, (N, 6, 6))
            U = IA @ self.s[i]
            D = U @ self.s[i] - mu
            low = np.minimum(low, D)
            Ia = IA - np.einsum("ni,nj->nij", U, U) / D[:, None, None]
            if i > last:
                K = self.K[i]
                c, s_ = np.cos(Q[:, i]), np.sin(Q[:, i])
                R = np.eye(3) + s_[:, None, None] * K + (1 - c)[:, None, None] * (K @ K)
                B = np.zeros((N, 6, 6))
                B[:, :3, :3] = R
                B[:, 3:, 3:] = R
                Ia = self.Xpl[i].T @ (B @ Ia @ np.swapaxes(B, 1, 2)) @ self.Xpl[i]
        return Ia, low


def _stand_in_np(g: float, ga: float, m: float, a: np.ndarray) -> np.ndarray:
    P = np.outer(a, a)
    J = np.zeros((6, 6))
    J[:3, :3] = -g * (np.eye(3) - P) - ga * P
    J[3:, 3:] = m * np.eye(3)
    return J


def choose_stand_ins(
    chain: ChainPivots,
    tree: KinematicTree,
    mu: float,
    segments: list[tuple[int, int]],
    samples: int = 1500,
    seed: int = 0,
) -> list[Segment] | None:
    """Segments with stand-ins chosen on samples (floats; the proof checks them). The negative
    part of a segment's articulated inertia (armature -mu) lies mostly along its lowest joint's
    axis a: each outgoing stand-in is (gamma, gamma_axis, mass) with gamma_axis = k_a g_a, gamma =
    k_p g_p (g_a, g_p: the most negative sampled a'I^a a and lambda_min of the rotational block
    across a, floored at mu / 10) and mass half the largest that keeps half of the sampled margin
    lambda_min(I^a - J); of the candidates k_a, k_p in {1.5, 3, 10} the one with the largest
    min(margin, smallest pivot of the rest of the chain carrying it). None when no candidate has
    both positive (mu too high, or the cut does not fit)."""
    fc = FloatChain(chain, tree)
    Q = np.random.default_rng(seed).uniform(-math.pi, math.pi, (samples, chain.n))
    out: list[Segment] = []
    carried: tuple[float, float, float] | None = None
    for first, last in segments:
        cj = None
        if carried is not None:
            cj = fc.carry(first + 1, _stand_in_np(*carried, chain.axis[first + 1]))
        Ia, low = fc.run(Q, mu, first, last, cj)
        if not np.all(low > 0):
            return None
        if last == 0:
            out.append(Segment(first, last, carried, None))
            return out
        Ia = 0.5 * (Ia + np.swapaxes(Ia, 1, 2))
        a = chain.axis[last]
        rot = Ia[:, :3, :3]
        g_a = max(0.1 * mu, float(-(rot @ a @ a).min()))
        B = np.linalg.svd(np.eye(3) - np.outer(a, a))[0][:, :2]
        g_p = max(0.1 * mu, float(-np.linalg.eigvalsh(B.T @ rot @ B)[:, 0].min()))
        best = None
        for k_a in (1.5, 3.0, 10.0):
            for k_p in (1.5, 3.0, 10.0):
                g, ga = k_p * g_p, k_a * g_a

                def margin(m: float, g=g, ga=ga, Ia=Ia, a=a) -> float:
                    return float(np.linalg.eigvalsh(Ia - _stand_in_np(g, ga, m, a))[:, 0].min())

                m0 = margin(0.0)
                if not m0 > 0:
                    continue
                lo_m, hi_m = 0.0, float(sum(tree.mass[last:])) + 1.0
                for _ in range(25):
                    mm = 0.5 * (lo_m + hi_m)
                    if margin(mm) >= 0.5 * m0:
                        lo_m = mm
                    else:
                        hi_m = mm
                m = 0.5 * lo_m
                J = fc.carry(last, _stand_in_np(g, ga, m, a))
                _, rest = fc.run(Q[: samples // 3], mu, last - 1, 0, J)
                score = min(margin(m), float(rest.min()))
                if score > 0 and (best is None or score > best[0]):
                    best = (score, (float(g), float(ga), float(m)))
        if best is None:
            return None
        out.append(Segment(first, last, carried, best[1]))
        carried = best[1]
    return out


def segmentations(n: int) -> list[list[tuple[int, int]]]:
    """The cuts tried, in order: :func:`segments_for`, then the tip segment of 1, 2 or 4 joints
    followed by pairs."""
    out = [segments_for(n)]
    for tip in (1, 2, 4):
        if tip >= n:
            continue
        segs = [(n - 1, n - tip)]
        top = n - tip - 1
        while top >= 0:
            last = max(top - 1, 0)
            segs.append((top, last))
            top = last - 1
        if segs not in out:
            out.append(segs)
    return out


#: The fractions f of the reference (an attained value of lambda_min) tried as mu = f * ref,
#: highest first: the certified lower end is the first one proven.
FRACTIONS = (0.99, 0.97, 0.95, 0.93, 0.9, 0.85, 0.75, 0.6, 0.5)
#: Box budget of one attempt (one mu, one cut); the proven attempts measured took 173-19 443.
ATTEMPT_BOXES = 30_000
#: Box budget of the first, probing pass over the attempts.
PROBE_BOXES = 15_000


@dataclass(frozen=True)
class PivotBound:
    """lambda_min(M(q)) > ``mu`` (kg m^2) for every q, proven; ``fraction`` of the reference,
    ``boxes`` over the segments, ``segments`` as proven, ``seconds``, ``tried``: the fractions
    that failed first (and why)."""

    mu: float
    fraction: float
    boxes: int
    segments: tuple[Segment, ...]
    seconds: float
    tried: tuple[str, ...] = ()
    #: boxes of every attempt, the failed ones included
    total_boxes: int = 0

    def describe(self) -> str:
        segs = ", ".join(
            f"joints {s.first + 1}-{s.last + 1}" if s.first != s.last else f"joint {s.first + 1}"
            for s in self.segments
        )
        outs = "; ".join(
            f"{g:.3g}, {ga:.3g} kg m^2, {m:.3g} kg"
            for s in self.segments
            if s.bound
            for g, ga, m in [s.bound]
        )
        return (
            f"LDL' pivots of M - mu I, mu = {self.mu:.6g} kg m^2 ({self.fraction:g} x the attained "
            f"value): articulated-body recursion from the tip in first-order Taylor models of Arb "
            f"balls, cut into segments ({segs}), each subtree below a constant stand-in inertia "
            f"diag(-gamma (I - a a') - gamma_a a a', m I) (gamma, gamma_a, m: {outs}), "
            f"{self.boxes} boxes ({self.total_boxes} with the attempts at higher mu or other cuts)"
        )


def _cut_text(cut: list[tuple[int, int]]) -> str:
    return "segments " + ", ".join(f"{a + 1}-{b + 1}" for a, b in cut)


def nothing_proven(
    spent: int, max_boxes: int, deadline: float | None, first_mu: str, tried: list[str]
) -> str:
    """The log line of a pivot search that proved nothing: boxes spent against the budget,
    whether the wall clock stopped it, where mu started (``first_mu``), the first failures."""
    clock = deadline is not None and time.monotonic() > deadline
    return (
        f"nothing proven in {spent} boxes (budget {max_boxes}"
        + (", wall-clock budget spent" if clock else "")
        + f"; mu from {first_mu} down)"
        + ("; first failures: " + "; ".join(tried[:3]) if tried else "")
    )


def serial_revolute(tree: KinematicTree) -> bool:
    """Whether the pivot recursion applies (a serial chain: parent of joint i is i - 1)."""
    return all(p == i - 1 for i, p in enumerate(tree.parents))


def lambda_min_pivots(
    tree: KinematicTree,
    reference: float,
    max_boxes: int = 200_000,
    deadline: float | None = None,
    fractions: tuple[float, ...] = FRACTIONS,
    attempt_boxes: int = ATTEMPT_BOXES,
    probe_boxes: int = PROBE_BOXES,
    log: list[str] | None = None,
) -> PivotBound | None:
    """The highest mu = f * ``reference`` (f in ``fractions``) with lambda_min(M(q)) > mu
    proven for every q (module docstring), or None. ``reference``: an attained value of
    lambda_min (kg m^2); ``max_boxes``: the budget of all attempts together; ``log``: when
    nothing is proven, one line saying why is appended to it (for the constant's note).

    An attempt is one mu and one cut of :func:`segmentations` whose stand-ins fit the samples.
    A cut that does not fit a segment can spend any budget without converging, while the proofs
    that succeed are cheap (173-19 443 boxes measured): the attempts are probed with
    ``probe_boxes`` each, highest mu first, until one is proven (stand-ins are fitted only for
    the attempts probed); then the probed ones above it get ``attempt_boxes``, highest first."""
    t0 = time.perf_counter()
    if not (serial_revolute(tree) and reference > 0):
        if log is not None:
            log.append("not run (not a serial revolute chain, or no positive attained value)")
        return None
    chain = TaylorPivots(tree)
    tried: list[str] = []
    spent = 0
    fitted: list[tuple[float, float, list[Segment]]] = []  # attempts whose stand-ins fit

    def attempt(f: float, mu: float, segs: list[Segment], budget: int) -> int | None:
        nonlocal spent
        boxes = 0
        for seg in segs:
            r = prove_segment(chain, mu, seg, budget - boxes, deadline)
            boxes += r.boxes
            if not r.proven:
                spent += boxes
                tried.append(f"{f:g}, joints {seg.first + 1}-{seg.last + 1}: {r.reason}")
                return None
        spent += boxes
        return boxes

    def out_of_budget() -> bool:
        return spent >= max_boxes or (deadline is not None and time.monotonic() > deadline)

    best: tuple[float, float, list[Segment], int] | None = None
    for f in fractions:  # probing pass, highest mu first, stand-ins fitted only as needed
        mu = float(np.nextafter(f * reference, -np.inf))
        for cut in segmentations(tree.n):
            segs = choose_stand_ins(chain, tree, mu, cut)
            if segs is None:
                tried.append(f"{f:g}, {_cut_text(cut)}: no stand-ins fit the samples")
                continue
            fitted.append((f, mu, segs))
            got = attempt(f, mu, segs, min(probe_boxes, max_boxes - spent))
            if got is not None:
                best = (f, mu, segs, got)
                break
            if out_of_budget():
                break
        if best is not None or out_of_budget():
            break
    for f, mu, segs in fitted:  # the probed attempts above the best, with the whole budget
        if (best is not None and f <= best[0]) or out_of_budget():
            break
        got = attempt(f, mu, segs, min(attempt_boxes, max_boxes - spent))
        if got is not None:
            best = (f, mu, segs, got)
            break
    if best is None:
        if log is not None:
            log.append(
                nothing_proven(
                    spent, max_boxes, deadline, f"{fractions[0]:g} x the attained value", tried
                )
            )
        return None
    f, mu, segs, boxes = best
    return PivotBound(mu, f, boxes, tuple(segs), time.perf_counter() - t0, tuple(tried), spent)
