"""The robot constants as maximisation problems over the joint torus (and unit spheres).

Angle variables 0..n-1 are the joint angles (each over [-pi, pi]: a revolute arm's dynamics depend
on q only through cos q_i and sin q_i, and joint limits are ignored, so the constants hold for every
configuration). A unit vector u in R^n is parametrised by n-1 hyperspherical angles, u_1 = cos p_1,
u_2 = sin p_1 cos p_2, ..., u_n = sin p_1 ... sin p_{n-1}, p_1..p_{n-2} in [0, pi], p_{n-1} in [-pi,
pi], which keeps every objective a polynomial on the cos/sin lift. Every objective below is even in
each unit vector (a quadratic form, or the squared norm of a multilinear map), so the last angle is
restricted to [0, pi]: the closed half-sphere u_n >= 0 contains u or -u for every u.

Tight constants (Kelly et al., ch. 4; paper notes section 5), each the supremum in its definition:
    lambda_max{M} = sup_{q,|v|=1} v'M(q)v,   lambda_min{M} = inf_{q,|v|=1} v'M(q)v,
    k_M  = sup_{q,|u|=|z|=1} || sum_k u_k dM/dq_k(q) z ||  (Lipschitz constant of q -> M(q)),
    k_C1 = sup_{q,|x|=|y|=1} || C(q, x) y ||,
    k_C2 = sup_{q,|u|=|x|=|y|=1} || sum_l u_l dC/dq_l(q, x) y ||,
    k_g  = sup_{q,|u|=1} || dg/dq(q) u ||,   g_max = sup_q || g(q) ||.
The Lipschitz constants of C^1 maps on the convex set R^n equal the sup of the derivative's operator
norm, so these are the smallest values satisfying the defining inequalities. Norms are maximised as
squared norms (polynomials); the bound on the norm is the square root.

Book constants (Kelly et al.): k_M = n^2 max|dM_ij/dq_k|, k_C1 = n^2 max|c_ijk|,
k_C2 = n^3 max|dc_ijk/dq_l|, k_g = n max|dg_i/dq_j|: a maximum over a finite family of entries.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sfc_verify.bounds.poly.lift import RobotPolys
from sfc_verify.bounds.poly.trigpoly import TrigPoly, max_degrees

PI = math.pi


def sphere(first: int, n: int) -> tuple[list[TrigPoly], dict[int, tuple[float, float]]]:
    """Components of a unit vector in R^n in angles first..first+n-2, and their ranges."""
    if n == 1:
        return [TrigPoly.const(1.0)], {}
    comps, dom = [], {}
    prefix = TrigPoly.const(1.0)
    for k in range(n - 1):
        v = first + k
        comps.append(prefix * TrigPoly.cos(v))
        prefix = prefix * TrigPoly.sin(v)
        dom[v] = (0.0, PI)  # the last angle over [0, pi] only: the half-sphere u_n >= 0 (see below)
    comps.append(prefix)
    return comps, dom


def sub_sphere(
    first: int, n: int, support: list[int]
) -> tuple[list[TrigPoly], dict[int, tuple[float, float]]]:
    """A unit vector in R^n that is zero outside the coordinates ``support`` (angles from
    ``first``). Used when the multilinear map ignores the other coordinates: the supremum is the
    same, with fewer angles to search."""
    comps, dom = sphere(first, max(len(support), 1))
    full = [TrigPoly() for _ in range(n)]
    for k, idx in enumerate(support or [0]):
        full[idx] = comps[k]
    return full, dom


def _nonzero(x) -> bool:
    if isinstance(x, TrigPoly):
        return not x.is_zero()
    return any(_nonzero(y) for y in x)


def _dot(a, b) -> TrigPoly:
    out = TrigPoly()
    for x, y in zip(a, b, strict=True):
        if not x.is_zero() and not y.is_zero():
            out = out + x * y
    return out


def _sqnorm(w: list[TrigPoly]) -> TrigPoly:
    return _dot(w, w)


@dataclass(frozen=True)
class Problem:
    """One maximisation: ``f`` over ``domain``; the constant is ``transform`` of max f."""

    f: TrigPoly
    domain: dict[int, tuple[float, float]]
    transform: str  # "id", "neg" (constant = -max f: an infimum), "sqrt"


def joint_domain(n: int) -> dict[int, tuple[float, float]]:
    return {i: (-PI, PI) for i in range(n)}


def tight_problem(P: RobotPolys, name: str) -> Problem:
    """The tight constant ``name`` as a :class:`Problem`."""
    n = P.n
    dom = joint_domain(n)
    if name in ("lambda_max_M", "lambda_min_M"):
        v, dv = sphere(n, n)
        f = _dot(v, [_dot(P.M[i], v) for i in range(n)])
        return Problem(
            f if name == "lambda_max_M" else -f,
            {**dom, **dv},
            "id" if name == "lambda_max_M" else "neg",
        )
    if name == "g_max":
        return Problem(_sqnorm(P.g), dom, "sqrt")
    if name == "k_g":
        u, du = sub_sphere(n, n, [j for j in range(n) if _nonzero([P.dg[i][j] for i in range(n)])])
        return Problem(_sqnorm([_dot(P.dg[i], u) for i in range(n)]), {**dom, **du}, "sqrt")
    if name == "k_M":
        u, du = sub_sphere(n, n, [k for k in range(n) if _nonzero(P.dM[k])])
        z, dz = sphere(2 * n - 1, n)
        A = [[_dot([P.dM[k][i][j] for k in range(n)], u) for j in range(n)] for i in range(n)]
        return Problem(_sqnorm([_dot(A[i], z) for i in range(n)]), {**dom, **du, **dz}, "sqrt")
    if name == "k_C1":
        x, dx = sub_sphere(n, n, [i for i in range(n) if _nonzero(P.c[i])])
        y, dy = sub_sphere(
            2 * n - 1, n, [j for j in range(n) if _nonzero([P.c[i][j] for i in range(n)])]
        )
        # [C(q, x) y]_k = sum_ij c_ijk x_i y_j
        w = [
            _dot(x, [_dot([P.c[i][j][k] for j in range(n)], y) for i in range(n)]) for k in range(n)
        ]
        return Problem(_sqnorm(w), {**dom, **dx, **dy}, "sqrt")
    if (
        name == "k_C_diag"
    ):  # sup_{q,|v|=1} ||C(q, v) v||: the bound on ||C(q, v) v|| / ||v||^2 used in B
        v, dv = sphere(n, n)
        w = [
            _dot(v, [_dot([P.c[i][j][k] for j in range(n)], v) for i in range(n)]) for k in range(n)
        ]
        return Problem(_sqnorm(w), {**dom, **dv}, "sqrt")
    if name == "k_C2":
        u, du = sub_sphere(n, n, [l for l in range(n) if _nonzero(P.dc[l])])
        x, dx = sub_sphere(
            2 * n - 1, n, [i for i in range(n) if _nonzero([P.dc[l][i] for l in range(n)])]
        )
        y, dy = sub_sphere(
            3 * n - 2,
            n,
            [j for j in range(n) if _nonzero([P.dc[l][i][j] for l in range(n) for i in range(n)])],
        )
        w = []
        for k in range(n):
            total = TrigPoly()
            for l in range(n):
                inner = _dot(x, [_dot([P.dc[l][i][j][k] for j in range(n)], y) for i in range(n)])
                if not inner.is_zero():
                    total = total + u[l] * inner
            w.append(total)
        return Problem(_sqnorm(w), {**dom, **du, **dx, **dy}, "sqrt")
    raise KeyError(name)


#: name -> (entry family, multiplier as a function of n) for the book formulas.
BOOK = {
    "k_M": ("dM", lambda n: n**2),
    "k_C1": ("c", lambda n: n**2),
    "k_C2": ("dc", lambda n: n**3),
    "k_g": ("dg", lambda n: n),
}


def tensor_entries(P: RobotPolys, name: str) -> list[TrigPoly]:
    """The non-zero entry polynomials of the tensor behind ``name`` (:data:`BOOK`'s family), in
    the family's nested order, each as often as it occurs."""
    family, _ = BOOK[name]

    def flat(x):
        if isinstance(x, TrigPoly):
            yield x
        else:
            for y in x:
                yield from flat(y)

    return [p for p in flat(getattr(P, family)) if not p.is_zero()]


def _key(p: TrigPoly, sign: float = 1.0) -> tuple:
    return tuple(sorted((m, sign * float(c.mid()), float(c.rad())) for m, c in p.terms.items()))


def distinct_entries(entries: list[TrigPoly]) -> tuple[list[TrigPoly], list[int]]:
    """The non-zero entries merged up to sign, with multiplicities; where two have the same
    stored terms the larger tail is kept (it bounds both)."""
    seen: dict[tuple, int] = {}
    out: list[TrigPoly] = []
    mult: list[int] = []
    for p in entries:
        if p.is_zero():
            continue
        at = seen.get(_key(p), seen.get(_key(p, -1.0)))
        if at is None:
            seen[_key(p)] = len(out)
            out.append(p)
            mult.append(1)
            continue
        mult[at] += 1
        if p.tail > out[at].tail:
            out[at] = TrigPoly(out[at].terms, p.tail, max_degrees(out[at].tdeg, p.tdeg))
    return out, mult


def book_entries(P: RobotPolys, name: str) -> tuple[list[TrigPoly], int]:
    """Distinct non-zero entries whose max |.| the book formula for ``name`` uses, and its
    multiplier."""
    return distinct_entries(tensor_entries(P, name))[0], BOOK[name][1](P.n)
