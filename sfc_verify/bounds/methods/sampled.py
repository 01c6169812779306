"""``sampled``: dense random sampling plus local ascent. Never certified: a sampled maximum only
under-estimates a supremum (the unsafe direction for a sufficient condition)."""

from __future__ import annotations

import time

import numpy as np

from sfc_verify.bounds.engine.interval import PolyObjective, local_ascent
from sfc_verify.bounds.result import BoundResult, make_result, register
from sfc_verify.bounds.spec import ConstantSpec, scale_enclosure, transform_enclosure

SAMPLES = 20_000


def sampled_max(obj: PolyObjective, count: int = SAMPLES, seed: int = 0, refine: int = 64) -> float:
    """Largest floating-point value of obj found by ``count`` samples + local ascent from the
    best."""
    if not obj.variables:
        return float(obj.value_np(np.zeros((1, 0)))[0])
    rng = np.random.default_rng(seed)
    X = obj.random(rng, count)
    f = obj.value_np(X)
    top = np.argsort(f)[-refine:]
    _, fr = local_ascent(obj, X[top])
    return float(max(f.max(), fr.max()))


@register("sampled")
def sampled(
    spec: ConstantSpec, rel_tol: float = 1e-3, budget_s: float = 10.0
) -> BoundResult | None:
    t0 = time.perf_counter()
    if spec.problem is not None:
        f = sampled_max(PolyObjective(spec.problem.f, spec.problem.domain))
        lo, hi = transform_enclosure(spec.problem.transform, f, f)
    elif spec.entries is not None:
        f = max(
            max(
                sampled_max(PolyObjective(p, spec.domain), 4096),
                sampled_max(PolyObjective(-p, spec.domain), 4096),
            )
            for p in spec.entries
        )
        lo, hi = scale_enclosure(f, f, spec.multiplier)
    else:
        return None
    est = hi if spec.sense == "max" else lo
    return make_result(
        spec.sense,
        est,
        est,
        spec.unit,
        "sampled",
        False,
        time.perf_counter() - t0,
        "sampled + local ascent: an estimate, not a bound",
    )


def _unit(x: np.ndarray) -> np.ndarray:
    return x / np.linalg.norm(x)


def _multilinear_max(
    T: np.ndarray, rng: np.random.Generator, starts: int = 8, iters: int = 50
) -> float:
    """Local maximum of T(x1, ..., xk) over unit vectors (alternating maximisation, several
    starts)."""
    if T.ndim == 1:
        return float(np.linalg.norm(T))
    if T.ndim == 2:
        return float(np.linalg.norm(T, 2))
    best = 0.0
    for _ in range(starts):
        xs = [_unit(rng.standard_normal(size=(d,))) for d in T.shape]
        for _ in range(iters):
            for a in range(T.ndim):
                R = T
                for b in reversed(range(T.ndim)):
                    if b != a:
                        R = np.tensordot(R, xs[b], axes=([b], [0])) if b > a else R
                for b in reversed(range(a)):
                    R = np.tensordot(R, xs[b], axes=([0], [0]))
                nr = np.linalg.norm(R)
                if nr == 0:
                    break
                xs[a] = R / nr
        val = T
        for b in reversed(range(T.ndim)):
            val = np.tensordot(val, xs[b], axes=([b], [0]))
        best = max(best, abs(float(val)))
    return best


def numeric_tight_sample(robot, name: str, count: int = 2000, seed: int = 0) -> float:
    """Sampled estimate of a tight constant from the numeric (Pinocchio) model, for arms too large
    for the polynomial problems: random q, then the exact matrix norm / a local multilinear maximum.
    """
    rng = np.random.default_rng(seed)
    n = robot.n
    best = -np.inf if name != "lambda_min_M" else np.inf
    h = 1e-6
    for _ in range(count):
        q = rng.uniform(-np.pi, np.pi, n)
        if name == "lambda_max_M":
            best = max(best, float(np.linalg.eigvalsh(robot.M(q))[-1]))
        elif name == "lambda_min_M":
            best = min(best, float(np.linalg.eigvalsh(robot.M(q))[0]))
        elif name == "g_max":
            best = max(best, float(np.linalg.norm(robot.g(q))))
        elif name == "k_g":
            best = max(best, float(np.linalg.norm(robot.dg_dq(q), 2)))
        elif name == "k_M":
            best = max(best, _multilinear_max(robot.dM_dq(q), rng, starts=2))  # D[k, i, j]
        elif name == "k_C1":
            best = max(best, _multilinear_max(robot.christoffel(q), rng, starts=2))
        elif name == "k_C2":
            D = np.stack(
                [
                    (robot.christoffel(q + h * e) - robot.christoffel(q - h * e)) / (2 * h)
                    for e in np.eye(n)
                ]
            )
            best = max(best, _multilinear_max(D, rng, starts=2))
        else:
            raise KeyError(name)
    return best


def _unit_rows(X: np.ndarray) -> np.ndarray:
    return X / np.linalg.norm(X, axis=-1, keepdims=True)


def multilinear_sup_samples(T: np.ndarray, rng: np.random.Generator, iters: int = 25) -> float:
    """Largest |T_q(x_1, ..., x_k)| found over sampled tensors T (shape (N, d_1, ..., d_k)) by
    alternating ascent in the unit vectors from one random start per sample (vectorised); floating
    point."""
    N, dims = T.shape[0], T.shape[1:]
    xs = [_unit_rows(rng.standard_normal((N, d))) for d in dims]
    letters = "abcdefgh"[: len(dims)]
    for _ in range(iters):
        for a in range(len(dims)):
            others = ",".join(f"n{letters[b]}" for b in range(len(dims)) if b != a)
            R = np.einsum(
                f"n{letters}," + others + f"->n{letters[a]}",
                T,
                *[xs[b] for b in range(len(dims)) if b != a],
            )
            xs[a] = _unit_rows(R + 1e-300)
    vals = np.einsum(f"n{letters}," + ",".join(f"n{x}" for x in letters) + "->n", T, *xs)
    return float(np.abs(vals).max())


def _tensor(robot, name: str, q: np.ndarray) -> np.ndarray:
    """The tensor whose multilinear sup is the tight constant ``name`` at q (Pinocchio)."""
    if name == "k_M":
        return robot.dM_dq(q)
    if name == "k_C1":
        return robot.christoffel(q)
    if name == "k_C2":
        h = 1e-6
        n = len(q)
        return np.stack(
            [
                (robot.christoffel(q + h * e) - robot.christoffel(q - h * e)) / (2 * h)
                for e in np.eye(n)
            ]
        )
    raise KeyError(name)


#: the sampled q refined by a local ascent in q (:func:`numeric_tensor_sample`), and the
#: constants refined so (k_C2's tensor is a finite difference: 12x the cost for no gain measured
#: on ur5_6dof, 4.8867 either way in 119 s)
ASCENT_STARTS = 4
ASCENT_NAMES = ("k_M", "k_C1")


def _ascend(robot, name: str, q0: np.ndarray, seed: int) -> float:
    """A local maximum over q of the multilinear sup at q (itself a local maximum over the unit
    vectors, from fixed starts so that the objective is deterministic), by Nelder-Mead from q0."""
    from scipy.optimize import minimize

    def value(q: np.ndarray) -> float:
        return _multilinear_max(_tensor(robot, name, q), np.random.default_rng(seed), 3, 30)

    res = minimize(
        lambda q: -value(q),
        q0,
        method="Nelder-Mead",
        options={"maxiter": 100 * len(q0), "xatol": 1e-6, "fatol": 1e-10},
    )
    return -float(res.fun)  # Nelder-Mead's simplex starts at q0: never below value(q0)


def numeric_tensor_sample(robot, name: str, count: int, seed: int = 0) -> float:
    """Sampled estimate of tight k_M, k_C1, k_C2 (multilinear sup) or k_g from the numeric model:
    ``count`` random q with an alternating ascent in the unit vectors, then (tensor norms) a local
    ascent in q from the :data:`ASCENT_STARTS` best of them. Floating point, an attained value:
    never above the supremum, never a bound."""
    rng = np.random.default_rng(seed)
    n = robot.n
    Q = rng.uniform(-np.pi, np.pi, size=(count, n))
    if name == "k_g":
        return float(max(np.linalg.norm(robot.dg_dq(q), 2) for q in Q))
    T = np.array([_tensor(robot, name, q) for q in Q])
    best = multilinear_sup_samples(T, rng)
    if ASCENT_STARTS and name in ASCENT_NAMES:
        per_q = np.linalg.norm(T.reshape(count, -1), axis=1)  # rank the q by the Frobenius norm
        for k in np.argsort(per_q)[::-1][:ASCENT_STARTS]:
            best = max(best, _ascend(robot, name, Q[k], seed))
    return best
