"""Polynomials on the cos/sin lift of a torus, with Arb-ball coefficients.

A revolute arm's M(q), g(q), their partial derivatives and the Christoffel symbols are polynomials
in c_i = cos(theta_i), s_i = sin(theta_i). A :class:`TrigPoly` stores such a polynomial as
{monomial: coefficient}, a monomial being a sorted tuple of (variable, power of c, power of s), and
keeps it reduced modulo c_i^2 + s_i^2 = 1 (every power of s_i is 0 or 1), which makes the
representation canonical and interval evaluation less pessimistic.

Coefficients are python-flint ``arb`` balls: running the recursive Newton-Euler algorithm
(:mod:`sfc_verify.robot.rnea`) on TrigPolys gives coefficients that rigorously enclose the exact
coefficients of the URDF's (binary floating-point) numbers. Evaluating on balls (:meth:`TrigPoly.
eval_arb`) is therefore a rigorous enclosure of the true function; :meth:`TrigPoly.eval_np`
evaluates the midpoint polynomial in floating point (for sampling and local optimisation only).

Pruning (:func:`pruning`): inside a ``with pruning(rel):`` block, every sum and product drops the
terms whose coefficient is at most ``rel`` times the scale of the operation (the sum of the
operands' coefficient sums, or their product) and adds their coefficient sum to the polynomial's
``tail``: a rigorous bound of sup |exact - stored| over the torus. Real arms need it: float
rotations such as cos(1.5707963267949) = 6e-17 and round-off residues of exact cancellations
otherwise make every entry depend on every monomial (xArm7: 5.3 million Christoffel-derivative
terms instead of a few hundred thousand). Tails propagate through arithmetic (|P1 E2 + E1 P2 + E1
E2| <= S1 t2 + t1 S2 + t1 t2, S = coefficient sum) and through differentiation by Bernstein's
inequality: the pruned part is a trigonometric polynomial of degree <= D_v in angle v, so its
derivative is bounded by D_v times its bound (``tdeg`` keeps the degree bounds D_v).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from contextlib import contextmanager

import numpy as np
from flint import arb

Mono = tuple[tuple[int, int, int], ...]
_ONE: Mono = ()
#: Relative pruning threshold of sums and products (0: exact arithmetic, the default).
_PRUNE = [0.0]


@contextmanager
def pruning(rel: float) -> Iterator[None]:
    """Within the block, sums and products prune terms below ``rel`` times their scale into the
    rigorous ``tail`` (see the module docstring)."""
    old = _PRUNE[0]
    _PRUNE[0] = float(rel)
    try:
        yield
    finally:
        _PRUNE[0] = old


def _mag(c: arb) -> float:
    """An upper bound of |c| for a ball c."""
    return up(abs(c))


def _degrees(terms: dict[Mono, arb]) -> dict[int, int]:
    out: dict[int, int] = {}
    for m in terms:
        for v, cp, sp in m:
            d = cp + sp
            if d > out.get(v, 0):
                out[v] = d
    return out


def _merge_max(a: dict[int, int], b: dict[int, int]) -> dict[int, int]:
    out = dict(a)
    for v, d in b.items():
        if d > out.get(v, 0):
            out[v] = d
    return out


def max_degrees(a: dict[int, int], b: dict[int, int]) -> dict[int, int]:
    """Per-angle maximum of two degree maps (angle -> degree)."""
    return _merge_max(a, b)


def _merge_sum(a: dict[int, int], b: dict[int, int]) -> dict[int, int]:
    out = dict(a)
    for v, d in b.items():
        out[v] = out.get(v, 0) + d
    return out


def _mono_mul(a: Mono, b: Mono) -> list[tuple[Mono, int]]:
    """Product of two monomials, reduced: list of (monomial, integer multiplier)."""
    d: dict[int, list[int]] = {}
    for v, cp, sp in a:
        d[v] = [cp, sp]
    for v, cp, sp in b:
        if v in d:
            d[v][0] += cp
            d[v][1] += sp
        else:
            d[v] = [cp, sp]
    return _reduce(d)


def _reduce(d: dict[int, list[int]]) -> list[tuple[Mono, int]]:
    """Reduce s^k with s^2 = 1 - c^2 for each variable; returns (monomial, int coefficient)
    pairs."""
    out: list[tuple[dict[int, tuple[int, int]], int]] = [({}, 1)]
    for v in sorted(d):
        cp, sp = d[v]
        k, e = divmod(sp, 2)
        # (1 - c^2)^k = sum_j binom(k, j) (-1)^j c^{2j}
        expansions = []
        binom = 1
        for j in range(k + 1):
            expansions.append((cp + 2 * j, e, binom * (-1) ** j))
            binom = binom * (k - j) // (j + 1)
        new = []
        for mono, coef in out:
            for c2, s2, mult in expansions:
                m = dict(mono)
                if c2 or s2:
                    m[v] = (c2, s2)
                new.append((m, coef * mult))
        out = new
    return [(tuple((v, *m[v]) for v in sorted(m)), coef) for m, coef in out]


class TrigPoly:
    """A polynomial in (c_i, s_i) with arb coefficients, reduced modulo c_i^2 + s_i^2 = 1.

    ``tail`` >= 0 bounds sup |exact - stored| over the torus (terms pruned away, see
    :func:`pruning`); ``tdeg`` maps each angle to a bound of the pruned part's degree in it.
    """

    __slots__ = ("terms", "tail", "tdeg")

    def __init__(
        self,
        terms: dict[Mono, arb] | None = None,
        tail: float = 0.0,
        tdeg: dict[int, int] | None = None,
    ) -> None:
        self.terms: dict[Mono, arb] = (
            {} if terms is None else {m: c for m, c in terms.items() if not c.is_zero()}
        )
        self.tail = float(tail)
        self.tdeg: dict[int, int] = dict(tdeg) if tdeg else {}

    def _pruned(self, scale: float) -> TrigPoly:
        """Self with the terms below _PRUNE * scale moved into the tail (in place; returns self)."""
        rel = _PRUNE[0]
        if rel <= 0.0 or not self.terms:
            return self
        thr = rel * scale
        drop = [m for m, c in self.terms.items() if _mag(c) <= thr]
        if not drop:
            return self
        total = arb(0)
        deg = dict(self.tdeg)
        for m in drop:
            total += abs(self.terms.pop(m))
            for v, cp, sp in m:
                if cp + sp > deg.get(v, 0):
                    deg[v] = cp + sp
        self.tail = up(arb(self.tail) + total)
        self.tdeg = deg
        return self

    def degrees(self) -> dict[int, int]:
        """Per-angle degree bound of the exact polynomial (stored terms and tail)."""
        return _merge_max(_degrees(self.terms), self.tdeg)

    # -- constructors -----------------------------------------------------------------------------
    @classmethod
    def const(cls, x: float | arb) -> TrigPoly:
        return cls({_ONE: arb(x)})

    @classmethod
    def cos(cls, v: int) -> TrigPoly:
        return cls({((v, 1, 0),): arb(1)})

    @classmethod
    def sin(cls, v: int) -> TrigPoly:
        return cls({((v, 0, 1),): arb(1)})

    # -- arithmetic (floats are promoted) ------------------------------------------------------
    @staticmethod
    def _lift(x: TrigPoly | float | int | arb) -> TrigPoly:
        return x if isinstance(x, TrigPoly) else TrigPoly.const(x)

    def is_zero(self) -> bool:
        """Exactly zero (no terms and no tail)."""
        return not self.terms and self.tail == 0.0

    def __add__(self, other: TrigPoly | float) -> TrigPoly:
        other = self._lift(other)
        out = dict(self.terms)
        for m, c in other.terms.items():
            out[m] = out[m] + c if m in out else c
        res = TrigPoly(
            out,
            up(arb(self.tail) + arb(other.tail)) if (self.tail or other.tail) else 0.0,
            _merge_max(self.tdeg, other.tdeg),
        )
        if _PRUNE[0] > 0.0:
            res._pruned(self.sup_abs_coefs() + other.sup_abs_coefs())
        return res

    __radd__ = __add__

    def __neg__(self) -> TrigPoly:
        return TrigPoly({m: -c for m, c in self.terms.items()}, self.tail, self.tdeg)

    def __sub__(self, other: TrigPoly | float) -> TrigPoly:
        return self + (-self._lift(other))

    def __rsub__(self, other: TrigPoly | float) -> TrigPoly:
        return self._lift(other) + (-self)

    def __mul__(self, other: TrigPoly | arb | float) -> TrigPoly:
        if not isinstance(other, TrigPoly):
            a = arb(other)
            tail = up(arb(self.tail) * abs(a)) if self.tail else 0.0
            return TrigPoly({m: c * a for m, c in self.terms.items()}, tail, self.tdeg)
        out: dict[Mono, arb] = {}
        for m1, c1 in self.terms.items():
            for m2, c2 in other.terms.items():
                c = c1 * c2
                for m, k in _mono_mul(m1, m2):
                    term = c * k
                    out[m] = out[m] + term if m in out else term
        tail, tdeg = 0.0, {}
        if self.tail or other.tail:
            s1, s2 = arb(self.sup_abs_coefs(False)), arb(other.sup_abs_coefs(False))
            t1, t2 = arb(self.tail), arb(other.tail)
            tail = up(s1 * t2 + t1 * s2 + t1 * t2)
            tdeg = _merge_sum(self.degrees(), other.degrees())
        res = TrigPoly(out, tail, tdeg)
        if _PRUNE[0] > 0.0:
            res._pruned(self.sup_abs_coefs() * other.sup_abs_coefs())
        return res

    __rmul__ = __mul__

    # -- calculus ------------------------------------------------------------------------------
    def diff(self, v: int) -> TrigPoly:
        """d/dtheta_v (dc/dtheta = -s, ds/dtheta = c), reduced."""
        out: dict[Mono, arb] = {}
        for mono, coef in self.terms.items():
            rest = {u: [cp, sp] for u, cp, sp in mono if u != v}
            own = [(cp, sp) for u, cp, sp in mono if u == v]
            if not own:
                continue
            cp, sp = own[0]
            for dc, ds, mult in ((cp - 1, sp + 1, -cp), (cp + 1, sp - 1, sp)):
                if mult == 0:
                    continue
                d = {u: list(x) for u, x in rest.items()}
                d[v] = [dc, ds]
                for m, k in _reduce(d):
                    term = coef * (mult * k)
                    out[m] = out[m] + term if m in out else term
        # Bernstein: |d/dtheta_v E| <= deg_v(E) sup |E| for the pruned part E
        deg = self.tdeg.get(v, 0)
        tail = up(arb(self.tail) * deg) if (self.tail and deg) else 0.0
        return TrigPoly(out, tail, self.tdeg if tail else None)

    def absorb_residues(self, tol: float = 1e-12) -> TrigPoly:
        """Move terms whose coefficient ball contains 0 with radius <= tol times the largest
        coefficient (round-off residues of exact cancellations, such as c^2 + s^2 - 1) into the
        radius of the constant term. Valid for values on the torus (|monomial| <= 1), NOT for
        derivatives: differentiate the original polynomial."""
        out, extra = {}, arb(0)
        scale = max([1.0] + [abs(float(c.mid())) for c in self.terms.values()])
        for m, c in self.terms.items():
            if m and c.contains(0) and float(c.rad()) <= tol * scale:
                extra += arb(0, up(abs(c)))
            else:
                out[m] = c
        if self.tail:
            extra += arb(0, self.tail)  # the pruned part, as a radius (values only)
        if not extra.is_zero():
            out[_ONE] = out.get(_ONE, arb(0)) + extra
        return TrigPoly(out)

    def rename(self, mapping: dict[int, int]) -> TrigPoly:
        """The same polynomial in renamed angle variables (``mapping``: old -> new index)."""
        out: dict[Mono, arb] = {}
        for m, c in self.terms.items():
            key = tuple(sorted((mapping.get(v, v), cp, sp) for v, cp, sp in m))
            out[key] = out[key] + c if key in out else c
        return TrigPoly(out, self.tail, {mapping.get(v, v): d for v, d in self.tdeg.items()})

    def variables(self) -> set[int]:
        """Indices of the angles the polynomial depends on."""
        return {v for m in self.terms for v, _, _ in m}

    def sup_abs_coefs(self, with_tail: bool = True) -> float:
        """Sum of |coefficient| upper ends (plus the tail): a bound on sup |p| over the torus
        (every |monomial| <= 1)."""
        total = sum((abs(c) for c in self.terms.values()), arb(0))
        if with_tail and self.tail:
            total += arb(self.tail)
        return up(total)

    # -- evaluation --------------------------------------------------------------------------------
    def eval_arb(self, cs: dict[int, tuple[arb, arb]]) -> arb:
        """Rigorous enclosure given balls (cos theta_v, sin theta_v) for every variable used."""
        total = arb(0)
        cache: dict[tuple[int, int, int], arb] = {}
        for mono, coef in self.terms.items():
            t = coef
            for key in mono:
                f = cache.get(key)
                if f is None:
                    v, cp, sp = key
                    c, s = cs[v]
                    f = ipow(c, cp) * s if sp else ipow(c, cp)
                    cache[key] = f
                t = t * f
            total += t
        if self.tail:
            total += arb(0, self.tail)
        return total

    def compile_np(self) -> tuple[np.ndarray, list[list[tuple[int, int, int]]]]:
        """(midpoint coefficients, monomials) for :meth:`eval_np`."""
        coefs = np.array([float(c.mid()) for c in self.terms.values()])
        return coefs, [list(m) for m in self.terms]

    def eval_np(self, theta: np.ndarray) -> np.ndarray:
        """Midpoint polynomial at angles theta (shape (..., nvars)); floating point, not
        rigorous."""
        theta = np.asarray(theta, dtype=float)
        c, s = np.cos(theta), np.sin(theta)
        out = np.zeros(theta.shape[:-1])
        for mono, coef in self.terms.items():
            t = np.full(theta.shape[:-1], float(coef.mid()))
            for v, cp, sp in mono:
                if cp:
                    t = t * c[..., v] ** cp
                if sp:
                    t = t * s[..., v]
            out = out + t
        return out


def cs_balls(
    box: Sequence[tuple[float, float]] | dict[int, tuple[float, float]],
) -> dict[int, tuple[arb, arb]]:
    """Ball enclosures of (cos, sin) over angle intervals [lo, hi] (rad), keyed by variable."""
    items = box.items() if isinstance(box, dict) else enumerate(box)
    out = {}
    for v, (lo, hi) in items:
        x = arb(lo).union(arb(hi))
        if hi - lo >= 2 * math.pi:
            out[v] = (arb(0, 1), arb(0, 1))
        else:
            out[v] = (x.cos().intersection(arb(0, 1)), x.sin().intersection(arb(0, 1)))
    return out


def cs_point(theta: Sequence[float] | dict[int, float]) -> dict[int, tuple[arb, arb]]:
    """Balls (cos, sin) at exact float angles."""
    items = theta.items() if isinstance(theta, dict) else enumerate(theta)
    return {v: (arb(x).cos(), arb(x).sin()) for v, x in items}


def up(x: arb) -> float:
    """A float >= every point of the ball x (outward-rounded upper end)."""
    m, r = float(x.mid()), float(x.rad())
    return math.nextafter(math.nextafter(m + r, math.inf), math.inf)


def down(x: arb) -> float:
    """A float <= every point of the ball x (outward-rounded lower end)."""
    m, r = float(x.mid()), float(x.rad())
    return math.nextafter(math.nextafter(m - r, -math.inf), -math.inf)


def _mulpow(x: arb, k: int) -> arb:
    out = arb(1)
    for _ in range(k):
        out = out * x
    return out


def ipow(x: arb, k: int) -> arb:
    """x**k for an integer k >= 0, tight on balls (arb's own ``**`` goes through exp/log: NaN or
    wide when the ball contains negative numbers)."""
    if k == 0:
        return arb(1)
    if k == 1:
        return x
    if x.rad() == 0:
        return _mulpow(x, k)
    lo, hi = down(x), up(x)
    a, b = _mulpow(arb(lo), k), _mulpow(arb(hi), k)
    out = a.union(b)
    if k % 2 == 0 and lo <= 0.0 <= hi:
        out = out.union(arb(0))
    return out
