"""``sos``: sum-of-squares certificates on the cos/sin lift, solved with cvxpy + Clarabel and
verified.

For a symmetric polynomial matrix S(c, s) on the torus (c_i^2 + s_i^2 = 1) an upper bound gamma on
sup lambda_max(S) is certified by a Gram matrix Q >= 0 with

    gamma I - S(c, s) = Z(c, s)' Q Z(c, s) + Res(c, s)   (identity of reduced polynomials),

Z = I_n (x) m(c, s), m the monomials of degree <= d (reduced modulo s_i^2 = 1 - c_i^2, which makes
the identity a coefficient match without multipliers). The SDP minimises gamma; then verification,
since Clarabel's optimum can sit ~1e-9 on the wrong side:

1. Q' = Q + tau I with tau just above max(0, -lambda_min(Q)): its positive definiteness is checked
   exactly (LDL' in rational arithmetic on the binary floats).
2. Res = gamma I - S - Z'Q'Z is computed in ball arithmetic (S has Arb coefficients); on the torus
   every |monomial| <= 1, so ||Res(c, s)||_2 <= ||[sum_mu |Res_ij,mu|]_ij||_F =: rho.
3. Then S <= (gamma + rho) I everywhere: gamma + rho is the certified bound.

Used for lambda_max{M} (S = M), lambda_min{M} (S = -M), g_max (S = ||g||^2, 1 x 1) and k_g (S =
(dg/dq)'(dg/dq)). The witness lower bound comes from sampling + local ascent, evaluated in balls.
"""

from __future__ import annotations

import itertools
import time
from fractions import Fraction

import numpy as np
from flint import arb

from sfc_verify.bounds.engine.interval import PolyObjective, sample_witness
from sfc_verify.bounds.poly.trigpoly import TrigPoly, up
from sfc_verify.bounds.result import BoundResult, make_result, register
from sfc_verify.bounds.spec import ConstantSpec, transform_enclosure

#: Largest Gram matrix attempted (rows); beyond, the method does not apply.
MAX_GRAM = 120


def _degree(p: TrigPoly) -> int:
    return max((sum(cp + sp for _, cp, sp in m) for m in p.terms), default=0)


def _basis(variables: list[int], d: int) -> list[TrigPoly]:
    gens = [TrigPoly.cos(v) for v in variables] + [TrigPoly.sin(v) for v in variables]
    seen, out = set(), []
    for k in range(d + 1):
        for combo in itertools.combinations_with_replacement(range(len(gens)), k):
            p = TrigPoly.const(1.0)
            for g in combo:
                p = p * gens[g]
            if len(p.terms) != 1:
                continue  # reduced to several monomials: spanned by others
            (mono,) = p.terms
            if mono not in seen:
                seen.add(mono)
                out.append(TrigPoly({mono: arb(1)}))
    return out


def _psd_exact(Q: np.ndarray) -> bool:
    """Exact positive definiteness of a float matrix (LDL' in rationals)."""
    n = Q.shape[0]
    A = [[Fraction(float(Q[i, j])) for j in range(n)] for i in range(n)]
    for k in range(n):
        if A[k][k] <= 0:
            return False
        for i in range(k + 1, n):
            f = A[i][k] / A[k][k]
            if f:
                row_k = A[k]
                row_i = A[i]
                for j in range(k + 1, n):
                    row_i[j] -= f * row_k[j]
    return True


def sos_lambda_max_bound(
    S: list[list[TrigPoly]], degree: int | None = None
) -> tuple[float, dict] | None:
    """Certified upper bound of sup_{torus} lambda_max(S); None when the SDP is too large or
    fails."""
    import cvxpy as cp

    n = len(S)
    polys = [S[i][j].absorb_residues() for i in range(n) for j in range(n)]
    variables = sorted(set().union(*(p.variables() for p in polys)))
    deg = max(_degree(p) for p in polys)
    d = degree if degree is not None else max(1, (deg + 1) // 2)
    basis = _basis(variables, d)
    K = len(basis)
    N = n * K
    if N > MAX_GRAM:
        return None
    prods = [[(basis[a] * basis[b]).terms for b in range(K)] for a in range(K)]
    monos = sorted(
        {m for row in prods for t in row for m in t} | {m for p in polys for m in p.terms}
    )
    Q = cp.Variable((N, N), PSD=True)
    gamma = cp.Variable()
    cons = []
    for i in range(n):
        for j in range(i, n):
            block = Q[i * K : (i + 1) * K, j * K : (j + 1) * K]
            Sij = S[i][j].absorb_residues()
            for mu in monos:
                C = np.array(
                    [[float(prods[a][b].get(mu, arb(0)).mid()) for b in range(K)] for a in range(K)]
                )
                rhs = -float(Sij.terms.get(mu, arb(0)).mid())
                lhs = cp.sum(cp.multiply(C, block)) if C.any() else 0
                if i == j and mu == ():
                    cons.append(lhs == gamma + rhs)
                elif C.any() or rhs != 0.0:
                    cons.append(lhs == rhs)
    prob = cp.Problem(cp.Minimize(gamma), cons)
    try:
        prob.solve(solver=cp.CLARABEL)
    except Exception:  # noqa: BLE001 - solver failure: the method does not apply
        return None
    if Q.value is None or gamma.value is None:
        return None
    Qn = 0.5 * (Q.value + Q.value.T)
    g = float(gamma.value)
    lam_min = float(np.linalg.eigvalsh(Qn)[0])
    tau = max(0.0, -lam_min) * 1.01 + 1e-12 * max(1.0, float(np.abs(Qn).max()))
    Qp = Qn + tau * np.eye(N)
    if not _psd_exact(Qp):
        return None
    # residual in ball arithmetic
    rows = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            res = (TrigPoly.const(g) if i == j else TrigPoly()) - S[i][j]
            gram = TrigPoly()
            for a in range(K):
                for b in range(K):
                    qab = Qp[i * K + a, j * K + b]
                    if qab != 0.0:
                        gram = gram + basis[a] * basis[b] * float(qab)
            res = res - gram
            rows[i, j] = res.sup_abs_coefs()
    rho = up(arb(float(np.sqrt((rows**2).sum()))) * arb(1 + 1e-12))
    bound = up(arb(g) + arb(rho))
    return bound, {"gram": N, "degree": d, "gamma": g, "rho": rho, "tau": tau}


def _matrix_for(spec: ConstantSpec) -> tuple[list[list[TrigPoly]], str] | None:
    P, n = spec.polys, spec.polys.n
    if spec.name == "lambda_max_M":
        return P.M, "id"
    if spec.name == "lambda_min_M":
        return [[-P.M[i][j] for j in range(n)] for i in range(n)], "neg"
    if spec.name == "g_max":
        s = TrigPoly()
        for gi in P.g:
            s = s + gi * gi
        return [[s]], "sqrt"
    if spec.name == "k_g":
        G = P.dg
        return [
            [sum((G[k][i] * G[k][j] for k in range(n)), TrigPoly()) for j in range(n)]
            for i in range(n)
        ], "sqrt"
    return None


@register("sos")
def sos(spec: ConstantSpec, rel_tol: float = 1e-3, budget_s: float = 10.0) -> BoundResult | None:
    if spec.variant != "tight" or spec.problem is None:
        return None
    got = _matrix_for(spec)
    if got is None:
        return None
    t0 = time.perf_counter()
    S, transform = got
    out = sos_lambda_max_bound(S)
    if out is None:
        return None
    bound, info = out
    obj = PolyObjective(spec.problem.f, spec.problem.domain)
    L, _ = sample_witness(obj, 4096)
    lo, hi = transform_enclosure(transform, L, bound)
    if transform == "neg":
        lo, hi = -bound, -L
    note = (
        f"verified SOS certificate: Gram {info['gram']}x{info['gram']}, degree {info['degree']}, "
        f"residual bound {info['rho']:.2g}"
    )
    return make_result(spec.sense, lo, hi, spec.unit, "sos", True, time.perf_counter() - t0, note)
