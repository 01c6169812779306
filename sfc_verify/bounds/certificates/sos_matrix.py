"""Verified matrix sum-of-squares bounds of inf lambda_min(S(q)) on the joint torus, with the arm's
sign symmetries found automatically.

For a symmetric matrix S(q) of trig polynomials (the mass matrix M(q)) a lower bound t of
lambda_min over the whole torus follows from an identity of reduced polynomials on the cos/sin
lift (s_v^2 = 1 - c_v^2 exactly, see :mod:`sfc_verify.bounds.poly.trigpoly`)

    S(q) - t I = Z(q)' Q Z(q) + R(q),    Q >= 0,

Z block-diagonal with, for row j, the monomials prod_v {c_v^a s_v^b : a + b <= h_v, b <= 1} of the
angles v that S_jj depends on (h_v = half its degree in v, enlarged until every entry S_jk is
reachable). Then S(q) >= (t - ||R(q)||_2) I everywhere, and
||R(q)||_2 <= rho = || [sum_mu |R_jk,mu|] ||_F (every |monomial| <= 1 on the torus).

Symmetry (makes 6-DOF arms solvable in seconds): a sign action g on the angles (each v -> v, -v,
pi - v or v + pi, i.e. (c_v, s_v) -> (+-c_v, +-s_v)) and a diagonal D = diag(+-1) with S(gq) = D
S(q) D. Each monomial is an eigenvector of g (sign (-1)^<parity, g>), so the condition is linear
over GF(2) in the bits of g and D: for every monomial mu of every entry S_jk, <par(mu), g> + e_j +
e_k = 0. The null space of that system is the whole group (:func:`sign_symmetries`, exact on the
stored coefficients; terms below a relative 1e-9 of their entry are ignored, and cannot break
anything: see below). Averaging a certificate over the group keeps it a certificate, so Q may be
taken block-diagonal in the symmetry-adapted basis: basis elements (row j, monomial m) with equal
characters (<par(m), g> + e_j for every generator) form one block.

Soundness never rests on the symmetry or on the solver: the SDP (cvxpy + Clarabel, floating point)
only proposes t and Q; then every block of Q is clipped to its non-negative eigenvalues plus a tiny
shift and checked positive definite exactly (LDL' in rationals on its binary floats), and R is
computed in ball arithmetic from the Arb-ball coefficients of S (their pruning tails included).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np
from flint import arb

from sfc_verify.bounds.poly.trigpoly import Mono, TrigPoly, down, up

Mat = list[list[TrigPoly]]
_EPS = float(np.finfo(float).eps)
#: Largest symmetry block given to the interior-point solver (Clarabel, accurate: UR5's lambda_min
#: to 1e-6). Its scaling matrices are dense in each block's svec space: measured here, 50-row blocks
#: (UR5) take seconds, one 121-row block (SO-100) 70 s (SCS: 31 s, gap 0.6 % instead of 0.57 %),
#: blocks of 144 and 139 rows (Kinova) did not finish in 12 minutes.
MAX_BLOCK = 100
#: Largest symmetry block given to the first-order solver (SCS) when some block is above
#: :data:`MAX_BLOCK`: an SCS iteration costs one eigendecomposition per block, not a dense
#: factorisation. Measured here: Kinova (blocks 144, 139, 41, 40) 20 000 iterations in 125 s, a
#: certificate within 7e-4 after 2 500; Z1 (283, 81) 13 ms per iteration; Panda's 850 would take
#: about 0.8 s per iteration.
MAX_BLOCK_FIRST_ORDER = 320
#: SCS's work budget (iterations, so the result does not depend on the machine's load), in chunks
#: of :data:`SCS_CHUNK` between progress lines (each chunk warm-started from the previous one).
SCS_ITERS = 20_000
SCS_CHUNK = 1_000
#: SCS also stops after a chunk whose primal residual is below this fraction of |t| (the verified
#: residual bound is then of the same order: Kinova 3.7e-9 at t = 8.8e-5 after 2 500 iterations).
SCS_STOP_REL = 1e-4
#: SCS's stopping tolerances (absolute and relative; the certificate is verified whatever they are).
SCS_TOL = 1e-9
#: Largest total Gram size attempted (sum of the blocks).
MAX_GRAM = 1200
#: Terms of an entry below this relative size are ignored when detecting symmetries (they stay in
#: the verified residual).
SYM_TOL = 1e-9
#: Clarabel's tolerances (the certificate is verified whatever they are).
SDP_TOL = 1e-8


# -- sign symmetries --------------------------------------------------------------------------


def gf2_nullspace(A: np.ndarray) -> list[np.ndarray]:
    """A basis of {x : A x = 0 (mod 2)}."""
    A = (A % 2).astype(np.uint8)
    m, n = A.shape
    piv: list[int] = []
    r = 0
    for c in range(n):
        if r == m:
            break
        rows = np.nonzero(A[r:, c])[0]
        if len(rows) == 0:
            continue
        p = r + int(rows[0])
        if p != r:
            A[[r, p]] = A[[p, r]]
        others = np.nonzero(A[:, c])[0]
        for row in others:
            if row != r:
                A[row] ^= A[r]
        piv.append(c)
        r += 1
    free = [c for c in range(n) if c not in set(piv)]
    basis = []
    for f in free:
        v = np.zeros(n, dtype=np.uint8)
        v[f] = 1
        for i, c in enumerate(piv):
            if A[i, f]:
                v[c] = 1
        basis.append(v)
    return basis


@dataclass(frozen=True)
class SignSymmetry:
    """S(g q) = D S(q) D: ``flips`` maps an angle to (flip cos, flip sin) bits (v -> -v is (0,
    1), pi - v is (1, 0), v + pi is (1, 1)); ``signs`` are the bits e_j of D = diag((-1)^e_j)."""

    flips: tuple[tuple[int, int, int], ...]  # (variable, flip_c, flip_s), non-identity ones
    signs: tuple[int, ...]

    def describe(self) -> str:
        names = {(0, 1): "-q{}", (1, 0): "pi - q{}", (1, 1): "q{} + pi"}
        g = ", ".join(f"q{v + 1} -> " + names[(a, b)].format(v + 1) for v, a, b in self.flips)
        d = "diag(" + ", ".join("-1" if e else "1" for e in self.signs) + ")"
        return f"({g}) with D = {d}"


def _entry_terms(p: TrigPoly, tol: float) -> list[Mono]:
    if not p.terms:
        return []
    scale = max(abs(float(c.mid())) for c in p.terms.values())
    return [m for m, c in p.terms.items() if abs(float(c.mid())) > tol * scale]


def sign_symmetries(S: Mat, tol: float = SYM_TOL) -> list[SignSymmetry]:
    """Generators of the group of sign symmetries of S (see the module docstring), the trivial
    one (g = id, D = -I) left out; exact on the stored coefficients above ``tol``."""
    n = len(S)
    var = sorted(set().union(*(S[i][j].variables() for i in range(n) for j in range(n))))
    col = {v: k for k, v in enumerate(var)}
    k = len(var)
    rows = []
    for i in range(n):
        for j in range(i, n):
            for m in _entry_terms(S[i][j], tol):
                row = np.zeros(2 * k + n, dtype=np.uint8)
                for v, cp, sp in m:
                    row[2 * col[v]] = cp % 2
                    row[2 * col[v] + 1] = sp % 2
                row[2 * k + i] ^= 1
                row[2 * k + j] ^= 1
                rows.append(row)
    if not rows:
        return []
    basis = gf2_nullspace(np.array(rows))
    # drop the trivial direction (g = id, D = -I) and keep independent non-trivial generators
    trivial = np.concatenate([np.zeros(2 * k, dtype=np.uint8), np.ones(n, dtype=np.uint8)])
    out: list[SignSymmetry] = []
    span: list[np.ndarray] = [trivial]
    for b in basis:
        if _in_span(b, span):
            continue
        span.append(b)
        flips = tuple(
            (var[i], int(b[2 * i]), int(b[2 * i + 1])) for i in range(k) if b[2 * i] or b[2 * i + 1]
        )
        out.append(SignSymmetry(flips=flips, signs=tuple(int(x) for x in b[2 * k :])))
    return out


def _in_span(v: np.ndarray, vecs: list[np.ndarray]) -> bool:
    if not vecs:
        return not v.any()
    A = np.array(vecs + [v])
    return _gf2_rank(A) == _gf2_rank(np.array(vecs))


def _gf2_rank(A: np.ndarray) -> int:
    return A.shape[1] - len(gf2_nullspace(A)) if A.size else 0


# -- basis --------------------------------------------------------------------------------------


def _degrees(p: TrigPoly) -> dict[int, int]:
    d: dict[int, int] = {}
    for m in p.terms:
        for v, cp, sp in m:
            d[v] = max(d.get(v, 0), cp + sp)
    return d  # (the pruned tails are left to the verified residual)


def row_half_degrees(S: Mat) -> list[dict[int, int]]:
    """Per row j, per angle v, the half-degree h_v(j) of row j's basis: ceil(deg_v(S_jj) / 2),
    raised until deg_v(S_jk) <= h_v(j) + h_v(k) for every entry (the products of the two rows'
    bases then span every monomial of S_jk)."""
    n = len(S)
    h = [{v: (d + 1) // 2 for v, d in _degrees(S[j][j]).items()} for j in range(n)]
    for _ in range(4 * n):
        changed = False
        for j in range(n):
            for k in range(j, n):
                for v, d in _degrees(S[j][k]).items():
                    have = h[j].get(v, 0) + h[k].get(v, 0)
                    if d > have:
                        # enlarge the row that already has more angles (the one nearer the base)
                        r = j if len(h[j]) >= len(h[k]) else k
                        h[r][v] = h[r].get(v, 0) + (d - have)
                        changed = True
        if not changed:
            break
    return h


def gram_size(S: Mat) -> int:
    """The number of rows of the certificate's Gram matrix for S (before the symmetry split:
    the sum over rows j of prod_v (2 h_v(j) + 1)), cheap to compute where the layout is not."""
    return sum(math.prod(2 * d + 1 for d in h.values()) for h in row_half_degrees(S))


def _row_basis(h: dict[int, int]) -> list[Mono]:
    """All reduced monomials prod_v c_v^a s_v^b with a + b <= h_v, b <= 1."""
    monos: list[Mono] = [()]
    for v in sorted(h):
        opts = [(a, b) for b in (0, 1) for a in range(h[v] + 1) if a + b <= h[v]]
        new = []
        for m in monos:
            for a, b in opts:
                new.append(m + ((v, a, b),) if (a or b) else m)
        monos = new
    return monos


def _parity(m: Mono, col: dict[int, int], k: int) -> np.ndarray:
    out = np.zeros(2 * k, dtype=np.uint8)
    for v, cp, sp in m:
        if v in col:
            out[2 * col[v]] = cp % 2
            out[2 * col[v] + 1] = sp % 2
    return out


@dataclass
class GramLayout:
    """Row bases and their split into symmetry blocks: ``blocks[b]`` lists (row, monomial)."""

    rows: list[list[Mono]]
    blocks: list[list[tuple[int, Mono]]]
    symmetries: list[SignSymmetry] = field(default_factory=list)

    @property
    def size(self) -> int:
        return sum(len(r) for r in self.rows)

    @property
    def block_sizes(self) -> list[int]:
        return [len(b) for b in self.blocks]


def gram_layout(S: Mat, use_symmetry: bool = True) -> GramLayout:
    """Row bases (:func:`row_half_degrees`) and symmetry blocks of the certificate for S."""
    n = len(S)
    h = row_half_degrees(S)
    rows = [_row_basis(h[j]) for j in range(n)]
    syms = sign_symmetries(S) if use_symmetry else []
    var = sorted({v for d in h for v in d} | {v for s in syms for v, _, _ in s.flips})
    col = {v: i for i, v in enumerate(var)}
    k = len(var)
    gens = []
    for s in syms:
        g = np.zeros(2 * k, dtype=np.uint8)
        for v, a, b in s.flips:
            g[2 * col[v]] = a
            g[2 * col[v] + 1] = b
        gens.append((g, s.signs))
    classes: dict[tuple[int, ...], list[tuple[int, Mono]]] = {}
    for j in range(n):
        for m in rows[j]:
            par = _parity(m, col, k)
            key = tuple(int((par @ g + e[j]) % 2) for g, e in gens)
            classes.setdefault(key, []).append((j, m))
    blocks = [classes[key] for key in sorted(classes)]
    return GramLayout(rows=rows, blocks=blocks, symmetries=syms)


# -- products of basis monomials ------------------------------------------------------------------


def _mono_product(a: Mono, b: Mono) -> list[tuple[Mono, int]]:
    """a * b reduced modulo s^2 = 1 - c^2: (monomial, integer coefficient) pairs."""
    p = TrigPoly({a: arb(1)}) * TrigPoly({b: arb(1)})
    return [(m, int(round(float(c.mid())))) for m, c in p.terms.items()]


@dataclass
class _Problem:
    """Linear map Gram blocks -> coefficients of Z'QZ: for each block b, (row index into the
    constraint list, flat index i * nb + j, integer coefficient)."""

    keys: list[tuple[int, int, Mono]]  # constraint k -> (j, k, monomial), j <= k
    triples: list[tuple[np.ndarray, np.ndarray, np.ndarray]]


def _build(S: Mat, layout: GramLayout) -> _Problem:
    n = len(S)
    index: dict[tuple[int, int, Mono], int] = {}
    keys: list[tuple[int, int, Mono]] = []

    def key_of(j: int, k: int, m: Mono) -> int:
        kk = (j, k, m)
        if kk not in index:
            index[kk] = len(keys)
            keys.append(kk)
        return index[kk]

    for j in range(n):
        for k in range(j, n):
            for m in S[j][k].terms:
                key_of(j, k, m)
        key_of(j, j, ())
    cache: dict[tuple[Mono, Mono], list[tuple[Mono, int]]] = {}
    triples = []
    for blk in layout.blocks:
        nb = len(blk)
        rr, cc, vv = [], [], []
        for a in range(nb):
            ja, ma = blk[a]
            for b in range(nb):
                jb, mb = blk[b]
                if ja > jb:
                    continue  # the entry (ja, jb) with ja <= jb collects both orders
                ck = (ma, mb)
                prods = cache.get(ck)
                if prods is None:
                    prods = _mono_product(ma, mb)
                    cache[ck] = prods
                for m, c in prods:
                    rr.append(key_of(ja, jb, m))
                    cc.append(a * nb + b)
                    vv.append(c)
        triples.append((np.array(rr, dtype=int), np.array(cc, dtype=int), np.array(vv, float)))
    return _Problem(keys=keys, triples=triples)


# -- exact positive definiteness ------------------------------------------------------------------


def psd_exact(Q: np.ndarray) -> bool:
    """Exact positive definiteness of a float matrix (LDL' in rationals on its binary values);
    for small matrices (tests). :func:`psd_verified` is the fast rigorous test."""
    n = Q.shape[0]
    A = [[Fraction(float(Q[i, j])) for j in range(n)] for i in range(n)]
    for k in range(n):
        piv = A[k][k]
        if piv <= 0:
            return False
        row_k = A[k]
        for i in range(k + 1, n):
            f = A[i][k] / piv
            if f:
                row_i = A[i]
                for j in range(k + 1, n):
                    row_i[j] -= f * row_k[j]
    return True


def _cholesky_completes(B: np.ndarray) -> bool:
    """Whether the textbook (right-looking, unblocked) floating-point Cholesky of B runs to
    completion (every pivot positive)."""
    B = np.array(B, dtype=float, copy=True)
    n = B.shape[0]
    for k in range(n):
        piv = B[k, k]
        if not piv > 0.0:
            return False
        r = math.sqrt(piv)
        B[k, k + 1 :] /= r
        row = B[k, k + 1 :]
        B[k + 1 :, k + 1 :] -= np.outer(row, row)
    return True


def psd_verified(Q: np.ndarray, shift: float) -> bool:
    """Rigorous: True only if Q (a float matrix, symmetric) is positive definite.

    Cholesky of B = fl(Q - shift I) in floating point; when it completes, the computed factor
    satisfies R'R = B + E with |E| <= gamma_{n+1} |R'||R| (Higham, Accuracy and Stability, Thm
    10.3, any order of the inner products), and ||E||_2 <= ||E||_F <= gamma/(1 - gamma) tr(B) (the
    columns of R have squared norms b_ii + e_ii). So Q = R'R - E + shift I + F with F the rounding
    of the diagonal subtraction (|F_ii| <= u |B_ii|), and Q is positive definite when shift >
    gamma/(1 - gamma) tr(B) + u max |B_ii| (plus a margin for underflow)."""
    n = Q.shape[0]
    if not np.all(np.isfinite(Q)) or not np.array_equal(Q, Q.T):
        return False
    u = 0.5 * _EPS
    gamma = (n + 1) * u / (1 - (n + 1) * u)
    B = Q.copy()
    idx = np.arange(n)
    B[idx, idx] = Q[idx, idx] - shift
    diag = B[idx, idx]
    if np.any(diag <= 0):
        return False
    need = arb(gamma) / (1 - arb(gamma)) * arb(float(diag.sum())) * (1 + arb(n) * arb(u))
    need += arb(u) * arb(float(np.abs(diag).max())) + arb(1e-290) * n
    if not shift > up(need):
        return False
    return _cholesky_completes(B)


# -- the certificate ------------------------------------------------------------------------------


@dataclass
class SosCertificate:
    """S(q) >= lower I on the whole torus (rigorous), from the SDP value ``t`` and the verified
    residual bound ``rho``."""

    lower: float
    t: float
    rho: float
    gram: int
    blocks: list[int]
    symmetries: list[SignSymmetry]
    seconds: float
    note: str = ""
    solver: str = "Clarabel"  # "Clarabel" (interior point) or "SCS, N iterations" (first order)


def lambda_min_certificate(
    S: Mat,
    use_symmetry: bool = True,
    max_block: int = MAX_BLOCK,
    max_block_first_order: int = MAX_BLOCK_FIRST_ORDER,
    progress: Callable[[str], None] | None = None,
    scs_iters: int = SCS_ITERS,
    scs_stop_rel: float = SCS_STOP_REL,
    label: str = "lambda_min_M",
) -> SosCertificate | None:
    """A verified lower bound of inf_q lambda_min(S(q)); None when the Gram blocks are too large
    (:data:`MAX_BLOCK_FIRST_ORDER`, :data:`MAX_GRAM`) or the solver fails. Clarabel solves the
    SDP when every block has at most ``max_block`` rows, SCS (at most ``scs_iters`` iterations,
    ``progress`` told after every chunk, its lines starting with ``label``) when the largest has
    at most ``max_block_first_order``."""
    import cvxpy as cp
    import scipy.sparse as sps

    t0 = time.perf_counter()
    if gram_size(S) > MAX_GRAM:
        return None
    layout = gram_layout(S, use_symmetry)
    largest = max(layout.block_sizes)
    if largest > max(max_block, max_block_first_order) or layout.size > MAX_GRAM:
        return None
    first_order = largest > max_block
    prob = _build(S, layout)
    K = len(prob.keys)
    # right-hand side: the coefficients of S; t enters the constant term of the diagonal
    b = np.zeros(K)
    at = np.zeros(K)
    for idx, (j, k, m) in enumerate(prob.keys):
        c = S[j][k].terms.get(m)
        if c is not None:
            b[idx] = float(c.mid())
        if j == k and m == ():
            at[idx] = 1.0
    t = cp.Variable()
    Qs = [cp.Variable((len(blk), len(blk)), PSD=True) for blk in layout.blocks]
    expr = at * t
    for (rr, cc, vv), Qb, blk in zip(prob.triples, Qs, layout.blocks, strict=True):
        nb = len(blk)
        A = sps.csr_matrix((vv, (rr, cc)), shape=(K, nb * nb))
        # flat index a * nb + b is row-major: vec(Q.T) in column-major order = vec(Q) (symmetric)
        expr = expr + A @ cp.vec(Qb, order="F")
    problem = cp.Problem(cp.Maximize(t), [expr == b])
    solver = "Clarabel"
    try:
        if first_order:
            kind = "matrix SOS" if len(S) > 1 else "SOS"
            what = f"{label} ({kind}, SCS, Gram blocks {layout.block_sizes})"
            solver = _solve_scs(problem, scs_iters, scs_stop_rel, lambda: t.value, what, progress)
        else:
            problem.solve(
                solver=cp.CLARABEL,
                tol_gap_abs=SDP_TOL,
                tol_gap_rel=SDP_TOL,
                tol_feas=SDP_TOL,
                max_iter=200,
            )
    except Exception:  # noqa: BLE001 - solver failure: no certificate
        return None
    if t.value is None or any(Q.value is None for Q in Qs):
        return None
    t_val = float(t.value)
    # clip every block to its non-negative eigenvalues, shift it, verify it rigorously
    Qv = []
    for Q in Qs:
        Qval = np.asarray(Q.value, dtype=float)
        Qn = 0.5 * (Qval + Qval.T)
        lam, V = np.linalg.eigh(Qn)
        Qc = (V * np.maximum(lam, 0.0)) @ V.T
        Qc = 0.5 * (Qc + Qc.T)
        nb = len(Qc)
        floor = 8.0 * (nb + 1) * _EPS * max(float(np.trace(Qc)), 1e-300)
        Qc[np.arange(nb), np.arange(nb)] += 2.0 * floor
        if not psd_verified(Qc, floor):
            return None
        Qv.append(Qc)
    rho = _residual_bound(S, layout, prob, Qv, t_val)
    lower = down(arb(t_val) - arb(rho))
    return SosCertificate(
        lower=lower,
        t=t_val,
        rho=rho,
        gram=layout.size,
        blocks=layout.block_sizes,
        symmetries=layout.symmetries,
        seconds=time.perf_counter() - t0,
        solver=solver,
    )


def _solve_scs(problem, iters: int, stop_rel: float, t_value, label: str, progress) -> str:
    """Solve ``problem`` with SCS (direct QDLDL factorisation, not MKL: the same iterates on
    every run) in chunks of :data:`SCS_CHUNK` iterations, each warm-started from the last, until
    SCS reports convergence, the primal residual is below ``stop_rel`` |t| or ``iters`` are spent
    (rounded up to whole chunks); the solution is left in the problem's variables. Returns the
    solver description for the note."""
    import warnings

    import cvxpy as cp
    import scs
    from cvxpy.reductions.solvers.conic_solvers.scs_conif import dims_to_solver_dict

    def unpack() -> None:
        with warnings.catch_warnings():  # "may be inaccurate": the certificate is verified
            warnings.simplefilter("ignore", UserWarning)
            problem.unpack_results(sol, chain, inverse)

    data, chain, inverse = problem.get_problem_data(cp.SCS)
    cones = dims_to_solver_dict(data["dims"])
    chunk = min(SCS_CHUNK, iters)
    settings = dict(eps_abs=SCS_TOL, eps_rel=SCS_TOL, verbose=False, max_iters=chunk)
    engine = scs.SCS(
        {"A": data["A"], "b": data["b"], "c": data["c"]},
        cones,
        linear_solver=scs.LinearSolver.QDLDL,
        **settings,
    )
    sol = engine.solve()
    done = int(sol["info"]["iter"])
    while True:
        unpack()
        t_now, res = float(t_value()), float(sol["info"]["res_pri"])
        if progress is not None:
            progress(
                f"{label}: {done}/{iters} iterations, t = {t_now:.7g}, primal residual {res:.2g}"
            )
        small = math.isfinite(t_now) and res <= stop_rel * abs(t_now)
        if sol["info"]["status_val"] == 1 or done >= iters or small:
            break
        sol = engine.solve(warm_start=True, x=sol["x"], y=sol["y"], s=sol["s"])
        done += int(sol["info"]["iter"])
    if sol["info"]["status_val"] == 1:
        return f"SCS, {done} iterations, converged"
    if small:
        return f"SCS, {done} iterations, residual below {stop_rel:g} |t|"
    return f"SCS, {done} iterations"


def _residual_bound(
    S: Mat, layout: GramLayout, prob: _Problem, Qv: list[np.ndarray], t: float
) -> float:
    """rho >= sup_q ||S(q) - t I - Z'QZ||_2, in ball arithmetic (see the module docstring)."""
    n = len(S)
    K = len(prob.keys)
    # coefficients of Z'QZ per constraint key: exact sums of float products, in arb
    acc = [arb(0)] * K
    for (rr, cc, vv), Q in zip(prob.triples, Qv, strict=True):
        nb = Q.shape[0]
        flat = Q.reshape(-1)
        # the entries (ja, jb) with ja < jb appear once per ordered pair (a, b) with ja <= jb; the
        # symmetric partner (b, a) belongs to the same entry: count both
        blk_rows: dict[int, list[tuple[int, int, int]]] = {}
        for r, c, v in zip(rr.tolist(), cc.tolist(), vv.tolist(), strict=True):
            a, b = divmod(c, nb)
            blk_rows.setdefault(r, []).append((a, b, v))
        for r, items in blk_rows.items():
            s = arb(0)
            for a, b, v in items:
                s += arb(float(flat[a * nb + b])) * int(v)
            acc[r] = acc[r] + s
    sums = np.zeros((n, n))
    per_entry: dict[tuple[int, int], arb] = {}
    for idx, (j, k, m) in enumerate(prob.keys):
        c = S[j][k].terms.get(m, arb(0))
        if j == k and m == ():
            c = c - arb(t)
        r = c - acc[idx]
        per_entry[(j, k)] = per_entry.get((j, k), arb(0)) + abs(r)
    for j in range(n):
        for k in range(j, n):
            v = per_entry.get((j, k), arb(0)) + arb(S[j][k].tail)
            sums[j, k] = sums[k, j] = up(v)
    total = arb(0)
    for j in range(n):
        for k in range(n):
            total += arb(float(sums[j, k])) * arb(float(sums[j, k]))
    return up(total.sqrt())


__all__ = [
    "GramLayout",
    "SignSymmetry",
    "SosCertificate",
    "gf2_nullspace",
    "gram_layout",
    "lambda_min_certificate",
    "psd_exact",
    "psd_verified",
    "row_half_degrees",
    "sign_symmetries",
]
