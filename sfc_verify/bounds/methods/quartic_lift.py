"""k_C1 from a null-quartic lift of the (k|ij) flattening: tighter than the flattening itself.

With z(v) = (w_ij v_i v_j)_{i <= j} (m = n (n + 1) / 2 coordinates, w_ii = 1, w_ij = sqrt(2), so
|z| = |v|^2) and T(q) the n x m flattening of c_ijk (rows k, columns the pairs i <= j, weighted by
w: :func:`lift_factor`), (C(q, v) v)_k = sum_ij c_ijk v_i v_j = (T z)_k, so

    ||C(q, v) v||^2 = z' G(q) z,  G = T'T (m x m).

For a constant symmetric L, z'Gz = z'(G + L)z - r(v) with r(v) = z(v)'L z(v), a quartic form in v;
on |v| = 1,

    k_C1^2 <= sup_q lambda_max(G(q) + L) + sup_{|v| = 1} |r(v)|.

L is a combination of *null forms* (r = 0 identically in exact arithmetic; the relations
(v_i v_j)(v_k v_l) = (v_i v_k)(v_j v_l), :func:`null_basis`), chosen by a small SDP on sampled q
(:func:`choose_null_form`); the float rounding of L and the sqrt(2) weights make r only nearly
zero, so its coefficients are enclosed in ball arithmetic and their absolute sum, a bound of
sup |r| on the unit sphere (every quartic monomial is at most 1 there), is added
(:func:`residual_bound`). L = 0 is the plain flattening sup lambda_max(T'T) = sup lambda_max(T T');
the SDP's L tightens it because G + L only has to dominate G on the rank-one-like z(v), not on all
of R^m. The SDP value is never a bound: sup_q lambda_max(G + L) is certified by the factored
second-order eigenvalue branch and bound (:class:`LiftedGramObjective`: enclosures of G + L from
enclosures of T, whose sqrt(2) weights are arb balls as in
:func:`~sfc_verify.bounds.methods.eigen_method.flattening_factor`). Units: k_C1 in kg m^2, its
square in
kg^2 m^4.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from flint import arb, ctx

from sfc_verify.bounds.engine.gram_eig import GramEigenMaxObjective
from sfc_verify.bounds.engine.search import SearchResult, Work, prove_max, sample_lower
from sfc_verify.bounds.methods.eigen_method import FACTOR_MAX_TERMS, factor_family_size
from sfc_verify.bounds.poly.forms import joint_domain
from sfc_verify.bounds.poly.lift import RobotPolys
from sfc_verify.bounds.poly.polyfam import PolyFamily
from sfc_verify.bounds.poly.trigpoly import TrigPoly, up

Mat = list[list[TrigPoly]]
#: SDP of L: q samples of the first solve, cutting-plane rounds, fresh samples per round and how
#: many of their top values each round adds (ur5_6dof: the sampled sqrt(sup lambda_max(G + L))
#: 2.354 kg m^2 against the sampled k_C1 2.323-2.336).
SDP_SAMPLES = 150
SDP_ROUNDS = 3
SDP_PROBES = 3000
SDP_CUTS = 40
#: Smallest relative gap (on k_C1) the lift is searched to in robot_constants: the searches share
#: the budget equally among the parts that have not reached the target, so a target out of reach
#: spreads it thin. ur5_6dof at 100 000 boxes: at 0.01 still 2.899 kg m^2 (unconverged, above the
#: flattening's 2.787); at 0.1 converged to 2.615 in 81 000-87 000 boxes, at 0.09 to 2.587 in
#: 93 000 (9.1 % above the best attained 2.352).
LIFT_REL_TOL = 0.09
#: The SDP's solver: SCS (first order; 150 LMIs of size 21 in about 2 s here). Clarabel (interior
#: point) took 16 s at 30 and 127 s at 60 sampled LMIs on the same machine (the coupling of every
#: LMI through L fills its KKT factorization).
SDP_SOLVER = "SCS"
#: Iteration cap of each SCS solve (an inaccurate L is still valid, only less tight): Kinova's
#: four solves took 308 s uncapped, one 150-sample solve 3 050 iterations (11 s).
SDP_MAX_ITERS = 2000


def sym_pairs(n: int) -> list[tuple[int, int]]:
    """The coordinates of z: the pairs (i, j), i <= j, row-major."""
    return [(i, j) for i in range(n) for j in range(i, n)]


def _weights(n: int) -> np.ndarray:
    """The float weights w of z (1 on the diagonal pairs, sqrt(2) off it): for choosing L only."""
    return np.array([1.0 if i == j else math.sqrt(2.0) for i, j in sym_pairs(n)])


def _monomial(pairs: list[tuple[int, int]], a: int, b: int) -> tuple[int, ...]:
    return tuple(sorted(pairs[a] + pairs[b]))


def null_basis(n: int) -> np.ndarray:
    """A basis (B, m, m) of the symmetric L with z(v)'L z(v) = 0 for all v (up to the float
    rounding of its entries): for each quartic monomial v^alpha, the unordered pairs {a, b} of
    coordinates with z_a z_b = w_a w_b v^alpha, and for consecutive ones {a, b}, {c, d} the form
    z_a z_b / (w_a w_b) - z_c z_d / (w_c w_d) (an entry off the diagonal halved: it appears with
    its mirror). B = m (m + 1) / 2 - C(n + 3, 4): 105 at n = 6."""
    pairs = sym_pairs(n)
    m = len(pairs)
    w = _weights(n)
    groups: dict[tuple[int, ...], list[tuple[int, int]]] = {}
    for a in range(m):
        for b in range(a, m):
            groups.setdefault(_monomial(pairs, a, b), []).append((a, b))
    out = []
    for members in groups.values():
        for (a, b), (c, d) in zip(members, members[1:], strict=False):
            L = np.zeros((m, m))
            # z'Lz gets 2 L_ab w_a w_b v^alpha from the entry (a, b) and its mirror (a != b)
            for (x, y), sign in (((a, b), 1.0), ((c, d), -1.0)):
                val = sign / (w[x] * w[y] * (1.0 if x == y else 2.0))
                L[x, y] += val
                if x != y:
                    L[y, x] += val
            out.append(L)
    return np.array(out)


def residual_bound(L: np.ndarray, n: int) -> float:
    """A float >= sup_{|v| = 1} |z(v)'L z(v)| (units of L): the sum over the quartic monomials of
    the absolute values of their coefficients sum_{a,b} L_ab w_a w_b, enclosed in arb (200 bits;
    the float L exactly, sqrt(2) as a ball), since |v^alpha| <= 1 on the unit sphere."""
    pairs = sym_pairs(n)
    m = len(pairs)
    old = ctx.prec
    ctx.prec = 200
    try:
        sq2 = arb(2).sqrt()
        w = [arb(1) if i == j else sq2 for i, j in pairs]
        coef: dict[tuple[int, ...], arb] = {}
        for a in range(m):
            for b in range(m):
                if L[a, b] != 0.0:
                    key = _monomial(pairs, a, b)
                    coef[key] = coef.get(key, arb(0)) + arb(float(L[a, b])) * w[a] * w[b]
        total = arb(0)
        for c in coef.values():
            total += abs(c)
        return up(total)
    finally:
        ctx.prec = old


def lift_factor(P: RobotPolys) -> Mat:
    """T' (m x n): row a = (i, j) lists w_ij c_ijk over k (sqrt(2) as an arb ball, as in
    :func:`~sfc_verify.bounds.methods.eigen_method.flattening_factor`; all rows kept, zero or
    not)."""
    sq2 = arb(2).sqrt()
    return [
        [
            P.c[i][j][k] * sq2 if i != j and not P.c[i][j][k].is_zero() else P.c[i][j][k]
            for k in range(P.n)
        ]
        for i, j in sym_pairs(P.n)
    ]


class LiftedGramObjective(GramEigenMaxObjective):
    """Maximise lambda_max(T(p)'T(p) + L) over ``domain`` (rad); ``Tt``: T' (m x n TrigPolys),
    ``L``: a constant symmetric float m x m matrix. The factored enclosures of T'T (see
    :mod:`~sfc_verify.bounds.engine.gram_eig`) with L added to the value block, rounded outward; the
    derivatives of L are zero."""

    def __init__(
        self,
        Tt: Mat,
        domain: dict[int, tuple[float, float]],
        L: np.ndarray,
        basis: str = "fourier",
        order: int = 2,
    ) -> None:
        super().__init__(Tt, domain, basis=basis, order=order)
        self.L = np.array(L, dtype=float)
        self._Le = self.L[self.I, self.J][:, None]  # (E, 1), the order of ``pairs``

    def _gram(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        a, b = super()._gram(lo, hi)
        E = self.E
        # one rounded-to-nearest addition each, then one step outward: a valid directed bound
        a[:E] = np.nextafter(a[:E] + self._Le, -np.inf)
        b[:E] = np.nextafter(b[:E] + self._Le, np.inf)
        return a, b


class _FactorValues:
    """T(q)' at many q, floats (midpoints of the family's point enclosures, Fourier basis): a
    vectorised evaluation for the SDP (TrigPoly.eval_np loops over the terms in Python)."""

    def __init__(self, Tt: Mat, n: int) -> None:
        flat = [p.absorb_residues() for row in Tt for p in row]
        used: set[int] = set()
        for p in flat:
            used |= p.variables()
        self.variables = sorted(used)
        self.shape = (len(Tt), len(Tt[0]) if Tt else 0)
        self.fam = PolyFamily(flat, self.variables, "fourier")

    def __call__(self, Q: np.ndarray) -> np.ndarray:
        """(N, m, n) at the joint angles Q (N, n)."""
        lo, hi = self.fam.eval_points(np.ascontiguousarray(Q[:, self.variables]))
        return np.moveaxis(0.5 * (lo + hi), -1, 0).reshape(len(Q), *self.shape)


def choose_null_form(
    Tt: Mat,
    n: int,
    samples: int = SDP_SAMPLES,
    rounds: int = SDP_ROUNDS,
    probes: int = SDP_PROBES,
    cuts: int = SDP_CUTS,
    seed: int = 0,
) -> tuple[np.ndarray, int, float]:
    """L in the span of :func:`null_basis` minimising the sampled sup_q lambda_max(G(q) + L):
    minimise t subject to t I - G(q_s) - L >= 0 on ``samples`` uniform q_s (cvxpy,
    :data:`SDP_SOLVER`), then ``rounds`` times add the ``cuts`` of ``probes`` fresh samples where
    lambda_max(G + L) peaks and solve again. Floats only (a choice, not a bound). Returns (L,
    the number of q in the last SDP, the sampled sqrt(sup lambda_max(G + L)) over the last
    probes)."""
    import cvxpy as cp

    rng = np.random.default_rng(seed)
    basis = null_basis(n)
    m = basis.shape[1]

    values = _FactorValues(Tt, n)

    def grams(Q: np.ndarray) -> np.ndarray:
        X = values(Q)  # (N, m, n) = T'
        return X @ np.swapaxes(X, -1, -2)

    G = list(grams(rng.uniform(-np.pi, np.pi, (samples, n))))
    y = cp.Variable(len(basis))
    t = cp.Variable()
    Lexpr = cp.reshape(basis.reshape(len(basis), -1).T @ y, (m, m), order="C")
    L = np.zeros((m, m))
    top = math.inf
    for _ in range(rounds + 1):
        cons = [t * np.eye(m) - Gs - Lexpr >> 0 for Gs in G]
        with warnings.catch_warnings():  # "may be inaccurate" at the cap: L is only a choice
            warnings.simplefilter("ignore", UserWarning)
            cp.Problem(cp.Minimize(t), cons).solve(solver=SDP_SOLVER, max_iters=SDP_MAX_ITERS)
        if y.value is None:
            break
        L = np.einsum("b,bij->ij", y.value, basis)
        L = 0.5 * (L + L.T)
        Gp = grams(rng.uniform(-np.pi, np.pi, (probes, n)))
        vals = np.linalg.eigvalsh(Gp + L)[:, -1]
        top = math.sqrt(max(float(vals.max()), 0.0))
        G += list(Gp[np.argsort(-vals)[:cuts]])
    return L, len(G) - cuts, top


@dataclass
class LiftBound:
    """A certified k_C1 <= ``upper`` (kg m^2) = sqrt(search.upper + residual) rounded up;
    ``search``: the certified sup_q lambda_max(T'T + L) (kg^2 m^4); ``residual``: the bound of
    sup |z'Lz| on the unit sphere (kg^2 m^4); ``sampled``: the SDP's sampled sqrt(sup
    lambda_max(G + L)) (not a bound); ``sdp_points``: q samples of the last SDP."""

    upper: float
    search: SearchResult
    residual: float
    sampled: float
    sdp_points: int
    L: np.ndarray

    def how(self) -> str:
        return (
            "null-quartic lift of the (k|ij) flattening: sqrt(sup_q lambda_max(T'T + L) + "
            f"sup|z'Lz|), L by SDP on {self.sdp_points} samples (sampled {self.sampled:.6g}), "
            "certified by the factored second-order eigenvalue branch and bound "
            f"({self.search.boxes} boxes), residual of the null form <= {self.residual:.3g}"
        )


def certified_upper(search_upper: float, residual: float) -> float:
    """sqrt(search_upper + residual) rounded up (kg m^2): the bound of k_C1 from its parts."""
    return up((arb(max(search_upper, 0.0)) + arb(residual)).sqrt())


def lift_upper(
    P: RobotPolys,
    rel_tol: float,
    work: Work,
    L: np.ndarray | None = None,
    seed: int = 0,
    label: str = "k_C1 (null-quartic lift)",
    refine_rounds: int = 6,
) -> LiftBound:
    """Certified upper end of k_C1 (kg m^2) by the null-quartic lift (see the module
    docstring): ``L`` chosen by :func:`choose_null_form` unless given (any symmetric L is valid:
    its residual bound is added), sup_q lambda_max(T'T + L) searched to the gap of the square
    that gives ``rel_tol`` on its root within ``work``, from the attained value of 512 samples
    and ``refine_rounds`` of local search
    (:func:`~sfc_verify.bounds.engine.search.sample_lower`)."""
    n = P.n
    Tt = lift_factor(P)
    sampled, points = math.nan, 0
    if L is None:
        L, points, sampled = choose_null_form(Tt, n, seed=seed)
    if not np.array_equal(L, L.T):  # the search uses L's upper triangle, the residual all of it
        raise ValueError("L must be exactly symmetric")
    residual = residual_bound(L, n)
    obj = LiftedGramObjective(Tt, joint_domain(n), L)
    lower, wit = sample_lower(obj, count=512, refine_rounds=refine_rounds)
    tol = 1.0 - (1.0 - rel_tol) ** 2
    res = prove_max(obj, tol, work, lower=lower, witness=wit, label=label)
    return LiftBound(certified_upper(res.upper, residual), res, residual, sampled, points, L)


def lift_applies(P: RobotPolys) -> bool:
    """Whether :func:`lift_upper` is tried on ``P``: its family (that of T, the same size as the
    flattening's factor) within :data:`~sfc_verify.bounds.methods.eigen_method.FACTOR_MAX_TERMS`."""
    return factor_family_size(lift_factor(P)) <= FACTOR_MAX_TERMS
