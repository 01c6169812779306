"""Rigorous branch-and-bound maximisation of a polynomial on the cos/sin lift (python-flint Arb
balls).

The objective is a :class:`~sfc_verify.bounds.poly.trigpoly.TrigPoly` f in a set of angle
variables, each
ranging over an interval (joint angles over [-pi, pi], sphere angles over their hyperspherical
ranges). On a box X with midpoint m and half-widths r, the upper bound is the smaller of the natural
ball extension f(X) and the centred (mean-value) form

    f(x) <= f(m) + sum_k |df/dtheta_k (X)| r_k,

both evaluated in ball arithmetic, so every bound is rigorous. The centred form converges
quadratically near a smooth maximiser, which keeps the number of boxes small. Lower bounds are
values f(x) at witness points (box midpoints, samples refined by local ascent), evaluated in ball
arithmetic and rounded down, so they are attained values. The search stops when ``gap_ok(lower,
upper)`` holds, or when the time or box budget runs out; the upper bound is then still rigorous,
only looser.
"""

from __future__ import annotations

import heapq
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from flint import arb

from sfc_verify.bounds.engine.search import bisect_boxes
from sfc_verify.bounds.poly.trigpoly import TrigPoly, cs_balls, cs_point, down, up


@dataclass
class PolyObjective:
    """Maximise ``f`` over ``domain`` = {variable: (lo, hi)} (rad)."""

    f: TrigPoly
    domain: dict[int, tuple[float, float]]
    grads: dict[int, TrigPoly] = field(init=False)
    fv: TrigPoly = field(init=False)  # f with round-off residues absorbed (values only)

    def __post_init__(self) -> None:
        self.fv = self.f.absorb_residues()
        full = dict(self.domain)
        used = self.fv.variables()
        self.domain = {v: r for v, r in full.items() if v in used}  # unused angles: no splitting
        self.grads = {v: self.f.diff(v).absorb_residues() for v in self.domain}
        extra = (
            set().union(*(g.variables() for g in self.grads.values())) - set(self.domain)
            if self.grads
            else set()
        )
        for v in extra:  # a variable kept alive by a derivative only (not expected, but stay sound)
            self.domain[v] = full[v]
            self.grads[v] = self.f.diff(v).absorb_residues()

    @property
    def variables(self) -> list[int]:
        return sorted(self.domain)

    def upper(self, box: dict[int, tuple[float, float]]) -> tuple[float, int | None]:
        """Rigorous upper bound over ``box`` and the variable whose width costs most (to split)."""
        cs = cs_balls(box)
        natural = up(self.fv.eval_arb(cs))
        if not box:
            return natural, None
        mid = {v: 0.5 * (lo + hi) for v, (lo, hi) in box.items()}
        fm = self.fv.eval_arb(cs_point(mid))
        contrib = {}
        total = fm
        for v, (lo, hi) in box.items():
            gv = self.grads[v].eval_arb(cs)
            r = 0.5 * (hi - lo)
            term = arb(up(abs(gv))) * r  # exact float times exact float, rounded by arb
            contrib[v] = up(term)
            total = total + term
        centred = up(total)
        split = max(contrib, key=lambda v: contrib[v])
        if contrib[split] == 0.0:
            split = max(box, key=lambda v: box[v][1] - box[v][0])
        return min(natural, centred), split

    def attained(self, point: dict[int, float]) -> float:
        """A rigorous lower bound of f at ``point`` (the value there, rounded down)."""
        return down(self.fv.eval_arb(cs_point(point)))

    # -- floating-point helpers (sampling, local ascent; never used for bounds) --------------------
    def _embed(self, X: np.ndarray) -> np.ndarray:
        nv = max(self.f.variables(), default=-1) + 1
        full = np.zeros(X.shape[:-1] + (max(nv, 1),))
        for col, v in enumerate(self.variables):
            full[..., v] = X[..., col]
        return full

    def value_np(self, X: np.ndarray) -> np.ndarray:
        """f at points X (shape (N, len(variables))), floating point."""
        return self.f.eval_np(self._embed(X))

    def grad_np(self, X: np.ndarray) -> np.ndarray:
        full = self._embed(X)
        return np.stack([self.grads[v].eval_np(full) for v in self.variables], axis=-1)

    def random(self, rng: np.random.Generator, count: int) -> np.ndarray:
        lo = np.array([self.domain[v][0] for v in self.variables])
        hi = np.array([self.domain[v][1] for v in self.variables])
        return rng.uniform(lo, hi, size=(count, len(lo)))


def local_ascent(
    obj: PolyObjective, X: np.ndarray, steps: int = 60
) -> tuple[np.ndarray, np.ndarray]:
    """Gradient ascent with per-point backtracking from every row of X (vectorised). Returns the
    final points and their floating-point values (never below the starting values)."""
    X = X.copy()
    fx = obj.value_np(X)
    if X.shape[1] == 0:
        return X, fx
    step = np.full(len(X), 0.3)
    for _ in range(steps):
        g = obj.grad_np(X)
        gn = np.linalg.norm(g, axis=1)
        gn[gn == 0] = 1.0
        Y = X + (step / gn)[:, None] * g
        fy = obj.value_np(Y)
        better = fy > fx
        X[better], fx[better] = Y[better], fy[better]
        step = np.where(better, step * 1.5, step * 0.5)
        if np.all(step < 1e-10):
            break
    return X, fx


def sample_witness(
    obj: PolyObjective, count: int, seed: int = 0, refine: int = 32
) -> tuple[float, dict[int, float]]:
    """Best attained value from ``count`` uniform samples; the ``refine`` best are refined by local
    ascent. Returns (rigorous value at the best point, the point)."""
    rng = np.random.default_rng(seed)
    X = obj.random(rng, count)
    f = obj.value_np(X)
    top = np.argsort(f)[-refine:]
    Xr, fr = local_ascent(obj, X[top])
    best = Xr[int(np.argmax(fr))]
    point = {v: float(best[i]) for i, v in enumerate(obj.variables)}
    return obj.attained(point), point


@dataclass(frozen=True)
class BnBResult:
    """Outcome of :func:`maximize`: ``lower <= max f <= upper`` (both rigorous)."""

    lower: float
    upper: float
    witness: dict[int, float]
    boxes: int
    converged: bool


def maximize(
    obj: PolyObjective,
    gap_ok: Callable[[float, float], bool],
    budget_s: float = 10.0,
    max_boxes: int = 200_000,
    lower: float = -math.inf,
    witness: dict[int, float] | None = None,
    min_width: float = 1e-9,
) -> BnBResult:
    """Best-first branch and bound of ``obj`` over its domain (see the module docstring)."""
    t0 = time.perf_counter()
    root = dict(obj.domain)
    mid = {v: 0.5 * (lo + hi) for v, (lo, hi) in root.items()}
    val = obj.attained(mid)
    if val > lower:
        lower, witness = val, mid
    ub, split = obj.upper(root)
    heap = [(-ub, 0, root, split)]
    counter, boxes = 1, 1
    converged = False
    while heap:
        neg_ub, _, box, split = heap[0]
        upper = -neg_ub
        if gap_ok(lower, upper):
            converged = True
            break
        if time.perf_counter() - t0 > budget_s or boxes >= max_boxes or split is None:
            break
        heapq.heappop(heap)
        lo, hi = box[split]
        if hi - lo < min_width:
            heapq.heappush(heap, (neg_ub, counter, box, None))  # cannot refine further
            counter += 1
            continue
        m = 0.5 * (lo + hi)
        for part in ((lo, m), (m, hi)):
            child = dict(box)
            child[split] = part
            c_ub, c_split = obj.upper(child)
            boxes += 1
            cmid = {v: 0.5 * (a + b) for v, (a, b) in child.items()}
            val = obj.attained(cmid)
            if val > lower:
                lower, witness = val, cmid
            if c_ub > lower:
                heapq.heappush(heap, (-min(c_ub, upper), counter, child, c_split))
                counter += 1
    upper = -heap[0][0] if heap else lower
    if not heap:
        converged = True
    return BnBResult(
        lower=lower,
        upper=max(upper, lower),
        witness=witness or {},
        boxes=boxes,
        converged=converged,
    )


def _compiled(obj: PolyObjective):
    fam = getattr(obj, "_fam", None)
    if fam is None:
        from sfc_verify.bounds.poly.npinterval import CompiledFamily

        fam = (
            CompiledFamily([obj.fv] + [obj.grads[v] for v in obj.variables], obj.variables),
            CompiledFamily([obj.fv], obj.variables),
        )
        obj._fam = fam  # type: ignore[attr-defined]
    return fam


class BoxObjective(Protocol):
    """An objective that bounds itself on boxes (for example eig_interval.EigObjective)."""

    variables: list[int]
    domain: dict[int, tuple[float, float]]

    def batch(
        self, lo: np.ndarray, hi: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]: ...


def batch_upper(obj: PolyObjective | BoxObjective, lo: np.ndarray, hi: np.ndarray):
    """Vectorised rigorous bounds over boxes [lo, hi] (shape (N, d)): (upper, split column, rigorous
    lower value at the midpoint, midpoints)."""
    if not isinstance(obj, PolyObjective):
        return obj.batch(lo, hi)
    full, fonly = _compiled(obj)
    mid = 0.5 * (lo + hi)
    r = np.nextafter(np.maximum(hi - mid, mid - lo), np.inf)
    vl, vh = full.eval(lo, hi)
    ml, mh = fonly.eval(mid, mid)
    natural = vh[0]
    if lo.shape[1] == 0:
        return natural, np.zeros(len(lo), dtype=int), ml[0], mid
    gabs = np.maximum(np.abs(vl[1:]), np.abs(vh[1:])).T  # (N, d)
    contrib = np.nextafter(gabs * r, np.inf)
    centred = mh[0].copy()
    for k in range(contrib.shape[1]):
        centred = np.nextafter(centred + contrib[:, k], np.inf)
    split = np.argmax(contrib, axis=1)
    flat = contrib.max(axis=1) == 0.0
    split[flat] = np.argmax(hi - lo, axis=1)[flat]
    return np.minimum(natural, centred), split, ml[0], mid


def maximize_batch(
    obj: PolyObjective | BoxObjective,
    gap_ok: Callable[[float, float], bool],
    budget_s: float = 10.0,
    max_boxes: int = 5_000_000,
    lower: float = -math.inf,
    witness: dict[int, float] | None = None,
    batch: int = 4096,
    min_width: float = 1e-10,
) -> BnBResult:
    """Branch and bound like :func:`maximize`, but splitting the ``batch`` most promising boxes at a
    time and bounding all children in one vectorised interval evaluation
    (:mod:`sfc_verify.bounds.poly.npinterval`)."""
    t0 = time.perf_counter()
    var = obj.variables
    lo = np.array([[obj.domain[v][0] for v in var]])
    hi = np.array([[obj.domain[v][1] for v in var]])
    ub, split, mval, mid = batch_upper(obj, lo, hi)
    boxes = 1

    def take_witness(mval, mid, lower, witness):
        i = int(np.argmax(mval))
        if mval[i] > lower:
            return float(mval[i]), {v: float(mid[i, k]) for k, v in enumerate(var)}
        return lower, witness

    lower, witness = take_witness(mval, mid, lower, witness)
    converged = False
    while True:
        U = float(ub.max()) if len(ub) else lower
        if gap_ok(lower, U) or len(ub) == 0:
            converged = True
            break
        if time.perf_counter() - t0 > budget_s or boxes >= max_boxes or lo.shape[1] == 0:
            break
        K = min(batch, len(ub))
        top = np.argpartition(-ub, K - 1)[:K] if K < len(ub) else np.arange(len(ub))
        rest = np.setdiff1d(np.arange(len(ub)), top, assume_unique=True)
        plo, phi, pub, psp = lo[top], hi[top], ub[top], split[top]
        rows = np.arange(K)
        w = phi[rows, psp] - plo[rows, psp]
        if np.all(w < min_width):
            break
        clo, chi = bisect_boxes(plo, phi, psp)
        cub, csp, cm, cmid = batch_upper(obj, clo, chi)
        cub = np.minimum(cub, np.concatenate([pub, pub]))
        boxes += 2 * K
        lower, witness = take_witness(cm, cmid, lower, witness)
        lo = np.vstack([lo[rest], clo])
        hi = np.vstack([hi[rest], chi])
        ub = np.concatenate([ub[rest], cub])
        split = np.concatenate([split[rest], csp])
        keep = ub >= lower
        lo, hi, ub, split = lo[keep], hi[keep], ub[keep], split[keep]
    upper = float(ub.max()) if len(ub) else lower
    return BnBResult(
        lower=lower,
        upper=max(upper, lower),
        witness=witness or {},
        boxes=boxes,
        converged=converged,
    )


def maximize_abs_family(
    polys: list[TrigPoly],
    domain: dict[int, tuple[float, float]],
    rel_tol: float,
    budget_s: float,
    samples: int = 2048,
    seed: int = 0,
    max_boxes: int = 5_000_000,
) -> BnBResult:
    """Rigorous enclosure of max over the family of sup |p| on ``domain`` (the book formulas'
    maxima).

    Every entry is sampled first to get a shared attained lower bound; then each of p and -p is
    bounded by :func:`maximize_batch` until its upper bound is within ``rel_tol`` of the shared
    lower bound (most entries are discarded at the root box)."""
    t0 = time.perf_counter()
    if not polys:  # every entry is identically 0 (e.g. g(q) = 0 for an arm moving horizontally)
        return BnBResult(lower=0.0, upper=0.0, witness={}, boxes=0, converged=True)
    rng = np.random.default_rng(seed)
    objs = []
    for p in polys:
        for sign in (1, -1):
            objs.append(PolyObjective(p if sign == 1 else -p, domain))
    best = []
    for o in objs:
        X = o.random(rng, samples) if o.variables else np.zeros((1, 0))
        f = o.value_np(X)
        i = int(np.argmax(f))
        best.append((float(f[i]), {v: float(X[i, k]) for k, v in enumerate(o.variables)}))
    order = sorted(range(len(objs)), key=lambda i: -best[i][0])
    i0 = order[0]
    lower = objs[i0].attained(best[i0][1])
    witness = best[i0][1]

    def ok(l: float, u: float) -> bool:
        return u <= l or (l > 0 and l >= (1 - rel_tol) * u)

    upper, boxes, converged = lower, 0, True
    for i in order:
        left = budget_s - (time.perf_counter() - t0)
        res = maximize_batch(
            objs[i],
            ok,
            budget_s=max(left, 0.05),
            lower=lower,
            witness=witness,
            max_boxes=max(1, (max_boxes - boxes) // max(1, len(order) - order.index(i))),
        )
        boxes += res.boxes
        converged &= res.converged
        if res.lower > lower:
            lower, witness = res.lower, res.witness
        upper = max(upper, res.upper)
    return BnBResult(
        lower=lower, upper=max(upper, lower), witness=witness, boxes=boxes, converged=converged
    )
