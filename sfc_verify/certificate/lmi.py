"""The LMI that proposes P (V = x^T P x): invariant ellipsoid with bounded Coulomb disturbance and
saturation by the generalized sector condition (Gomes da Silva & Tarbouriech, IEEE TAC 2005).

At each trajectory sample t_k the loop, linearised at x = 0 without saturation and friction, is
    dx/dt = A_k x + E_k psi + E_k w,   E_k = [0; M_p(q_d(t_k))^-1],
with w = f_c (|w_i| <= F_c,i, so w^T R w <= 1 for R = diag(1 / (n_w F_c,i^2))) and
psi = u - sat_k(u) the dead zone of the feedback u = K x at the torque margin
m_k,i = limit_i - |tau_ff,i(t_k)|. With W = P^-1, S_k = T_k^-1 diagonal > 0, Y_k = G_k W:
    [[A_k W + W A_k^T + alpha W, E_k S_k + Y_k^T, E_k],
     [*, -2 S_k, 0], [*, 0, -alpha R]]  <= 0                                            (L1)
    [[m_k,i^2 / c_out, K_i W - Y_k,i], [*, W]] >= 0  for every joint i                 (L2)
(L1) gives dV/dt <= -alpha (V - w^T R w) wherever the sector condition holds, (L2) that it holds on
V <= c_out. So, for the linearised loop, V <= c_out is invariant and V <= 1 attracts. The objective
is the largest position extent of V <= 1: min rho with W_ii <= rho (rad^2), i < n; without
Coulomb friction (no disturbance) the largest W >= lambda I (scaled coordinates) instead.
Nothing here is a proof: P is a candidate that the sampled search and the interval proof judge.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class LinearSample:
    """One trajectory sample of the linearised loop."""

    t_s: float
    A: np.ndarray  #: (2n, 2n), 1/s and 1/s^2 blocks
    B: np.ndarray  #: M_p(q_d)^-1 (n, n), 1/(kg m^2)
    K: np.ndarray  #: du/dx at 0 (n, 2n), N m/rad and N m s/rad
    margin_N_m: np.ndarray  #: limit - |tau_ff(t)| per joint (inf without saturation)


@dataclass(frozen=True)
class LmiSolution:
    """The outcome of one LMI solve."""

    feasible: bool
    alpha_per_s: float
    c_out: float
    P: np.ndarray | None  #: P = W^-1 (None when infeasible)
    rho_rad2: float  #: the objective (inf when infeasible)
    status: str  #: the solver's status


def solve_lmi(
    samples: Sequence[LinearSample],
    coulomb_N_m: np.ndarray,
    alpha: float,
    c_out: float,
    scale: np.ndarray | None = None,
) -> LmiSolution:
    """Solve (L1)-(L2) over ``samples`` with the decay rate ``alpha`` (1/s) and the outer level
    ``c_out`` (> 1); Clarabel through cvxpy. ``scale`` (2n, rad and rad/s): the LMI is solved in
    x / scale (conditioning only; the result is P of x)."""
    import cvxpy as cp

    n = samples[0].B.shape[0]
    D = np.diag(np.ones(2 * n) if scale is None else np.asarray(scale, float))
    Di = np.linalg.inv(D)
    samples = [LinearSample(s.t_s, Di @ s.A @ D, s.B, s.K @ D, s.margin_N_m) for s in samples]
    pos_scale2 = np.diag(D)[:n] ** 2
    N = 2 * n
    active = [i for i in range(n) if coulomb_N_m[i] > 0]
    nw = len(active)
    W = cp.Variable((N, N), symmetric=True)
    rho = cp.Variable()
    cons = [W >> 1e-9 * np.eye(N)]
    cons += [W[i, i] * pos_scale2[i] <= rho for i in range(n)]
    for s in samples:
        E = Di @ np.vstack([np.zeros((n, n)), s.B])
        sat = [i for i in range(n) if np.isfinite(s.margin_N_m[i])]
        top = s.A @ W + W @ s.A.T + alpha * W
        row0: list = [top]
        blocks_diag: list = []
        if sat:
            S = cp.Variable(len(sat), nonneg=True)
            Y = cp.Variable((len(sat), N))
            Es = E[:, sat]
            row0.append(Es @ cp.diag(S) + Y.T)
            blocks_diag.append(-2 * cp.diag(S))
            cons.append(S >= 1e-9)
            for j, i in enumerate(sat):
                m = float(s.margin_N_m[i])
                if m <= 0:
                    return LmiSolution(False, alpha, c_out, None, np.inf, "no torque margin")
                ki = s.K[i : i + 1, :]
                g = ki @ W - Y[j : j + 1, :]
                cons.append(cp.bmat([[np.array([[m * m / c_out]]), g], [g.T, W]]) >> 0)
        if nw:  # per-joint S-procedure weights mu_i >= 0, sum mu_i = alpha
            mu = cp.Variable(nw, nonneg=True)
            cons.append(cp.sum(mu) == alpha)
            row0.append(E[:, active])
            blocks_diag.append(-cp.diag(cp.multiply(mu, 1.0 / coulomb_N_m[active] ** 2)))
        sizes = [N] + [b.shape[0] for b in blocks_diag]
        rows = [row0]
        for k, b in enumerate(blocks_diag):
            row = [row0[k + 1].T]
            for j in range(len(blocks_diag)):
                row.append(b if j == k else np.zeros((sizes[k + 1], sizes[j + 1])))
            rows.append(row)
        L = cp.bmat(rows)
        cons.append(0.5 * (L + L.T) << 0)
    if nw:
        prob = cp.Problem(cp.Minimize(rho), cons)
    else:  # no disturbance: (L1) is homogeneous; the largest ellipsoid (L2) allows instead
        lam = cp.Variable()
        cons.append(W >> lam * np.eye(N))
        prob = cp.Problem(cp.Maximize(lam), cons)
    import warnings

    try:
        with warnings.catch_warnings():  # "inaccurate" is reported in the status instead
            warnings.simplefilter("ignore", UserWarning)
            prob.solve(solver=cp.CLARABEL)
    except cp.error.SolverError as exc:
        return LmiSolution(False, alpha, c_out, None, np.inf, f"solver error: {exc}")
    Wval = W.value
    if prob.status not in ("optimal", "optimal_inaccurate") or Wval is None:
        return LmiSolution(False, alpha, c_out, None, np.inf, str(prob.status))
    Wv = D @ (0.5 * (Wval + Wval.T)) @ D
    if np.min(np.linalg.eigvalsh(Wv)) <= 0:
        return LmiSolution(False, alpha, c_out, None, np.inf, "W not positive definite")
    P = np.linalg.inv(Wv)
    rho_v = float(np.asarray(rho.value))
    return LmiSolution(True, alpha, c_out, 0.5 * (P + P.T), rho_v, str(prob.status))
