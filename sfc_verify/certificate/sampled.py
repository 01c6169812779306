"""Sampled search of dV/dt = 2 x^T P f(t, x) on level sets V = c of the real error dynamics.

Points x = sqrt(c) L^-T u with P = L L^T and u uniform on the unit sphere of R^2n (a fixed seed),
at every trajectory sample t. A sample where dV/dt > 0 is a point where V decreases nowhere near —
a witness against V; "dV/dt < 0 at every sample" is evidence only, never a proof.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from sfc_verify.certificate.dynamics import ErrorDynamics


@dataclass(frozen=True)
class LevelScan:
    """max dV/dt per level (1/s times the level unit), with the maximiser of each level."""

    levels: np.ndarray  #: c values
    max_vdot: np.ndarray  #: max of dV/dt over the samples of each level
    argmax_t_s: np.ndarray  #: t of each maximiser
    argmax_x: np.ndarray  #: (levels, 2n) maximisers, rad and rad/s


def vdot(dyn: ErrorDynamics, P: np.ndarray, t: np.ndarray, x: np.ndarray) -> np.ndarray:
    """dV/dt = 2 x^T P (dq~, d/dt dq~) at the columns of x (2n, N) and times t (N,)."""
    n = dyn.n
    N = x.shape[1]
    fm = dyn.f.map(N)
    dde = np.asarray(fm(t.reshape(1, -1), x[:n], x[n:]))
    fx = np.vstack([x[n:], dde])
    return 2.0 * np.einsum("iN,ij,jN->N", x, P, fx)


def sphere_points(dim: int, count: int, seed: int = 0) -> np.ndarray:
    """``count`` points uniform on the unit sphere of R^dim (columns), a fixed seed."""
    rng = np.random.default_rng(seed)
    u = rng.standard_normal((dim, count))
    return u / np.linalg.norm(u, axis=0)


def scan_levels(
    dyn: ErrorDynamics,
    P: np.ndarray,
    levels: Sequence[float],
    times: np.ndarray,
    points: int = 100,
    seed: int = 0,
) -> LevelScan:
    """max dV/dt on each level V = c over ``times`` x ``points`` sphere points."""
    n2 = 2 * dyn.n
    L = np.linalg.cholesky(P)
    base = np.linalg.solve(L.T, sphere_points(n2, points, seed))  # x^T P x = 1
    T = np.repeat(times, points)
    out_v, out_t, out_x = [], [], []
    for c in levels:
        X = np.tile(base * np.sqrt(c), len(times))
        v = vdot(dyn, P, T, X)
        k = int(np.argmax(v))
        out_v.append(float(v[k]))
        out_t.append(float(T[k]))
        out_x.append(X[:, k].copy())
    return LevelScan(np.asarray(levels, float), np.array(out_v), np.array(out_t), np.array(out_x))


def refine_maximum(
    dyn: ErrorDynamics, P: np.ndarray, c: float, t0: float, x0: np.ndarray, t_range: tuple
) -> tuple[float, np.ndarray, float]:
    """Local ascent of dV/dt on V = c from (t0, x0) (Nelder-Mead on t and the sphere direction):
    (t, x, dV/dt) of the best point found."""
    from scipy.optimize import minimize

    L = np.linalg.cholesky(P)
    u0 = L.T @ x0 / np.sqrt(c)

    def point(z: np.ndarray) -> tuple[float, np.ndarray]:
        t = float(np.clip(z[0], *t_range))
        u = z[1:] / max(np.linalg.norm(z[1:]), 1e-300)
        return t, np.linalg.solve(L.T, u) * np.sqrt(c)

    def neg(z: np.ndarray) -> float:
        t, x = point(z)
        return -float(vdot(dyn, P, np.array([t]), x[:, None])[0])

    res = minimize(
        neg,
        np.concatenate([[t0], u0]),
        method="Nelder-Mead",
        options={"maxiter": 400, "xatol": 1e-7, "fatol": 1e-9},
    )
    t, x = point(res.x)
    return t, x, -float(res.fun)
