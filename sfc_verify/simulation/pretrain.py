"""Reproducible pre-training of the SFC+ANN weights (the paper's are unpublished, section 6.4).

Procedure ("offline-fit"), deterministic for a given seed:
1. sample x_d(t_j) = [q_d; dq_d; ddq_d; 1] (or [1; q_d; dq_d; ddq_d], the "bias_first" layout) at
   ``samples`` uniform instants of [0, horizon_s] and the target tau_d(x_d) = M(q_d) ddq_d +
   C(q_d, dq_d) dq_d + g(q_d) + F_v dq_d (eq. 47) of the model the controller knows (the URDF; the
   plant may deviate from it);
2. draw V ((3n+1) x L) from N(0, 1) with row i divided by sqrt(3n+1) times the RMS of input i over
   the samples (so that every pre-activation has unit variance), numpy ``default_rng(seed)``;
3. W by ridge least squares on sigma(X V) (Tikhonov weight ``ridge`` times the number of samples),
   sigma the controller's activation (tanh or the Mexican hat);
4. ``iterations`` Levenberg-Marquardt iterations on (V, W) jointly (analytic Jacobian) minimising
   the sum over samples and joints of (W^T sigma(V^T x_d) - tau_d)^2: SciPy's ``least_squares``
   (MINPACK, ``solver = "minpack"``) or :func:`lm_normal` (``solver = "normal-equations"``).
The adaptive laws (35)-(36) then continue on-line from these weights. The fitted (V, W) also serve
as the reference ("ideal") weights of the empirical omega(t) (eq. 52), so W~(0) = V~(0) = 0. "none"
keeps the random V of step 2 and W = 0 (the reference weights are still the fit).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from sfc_verify.simulation.cache import GRAPH_LOCK
from sfc_verify.simulation.control import activation_numpy
from sfc_verify.simulation.spec import PretrainSpec
from sfc_verify.trajectory.base import Trajectory


@dataclass(frozen=True)
class Pretrained:
    V0: np.ndarray  #: initial input weights of the run ((3n+1) x L)
    W0: np.ndarray  #: initial output weights of the run (L x n)
    V_ref: np.ndarray  #: fitted input weights (reference weights of omega)
    W_ref: np.ndarray  #: fitted output weights
    record: dict  #: JSON-able description of how they were obtained

    def to_dict(self) -> dict:
        return dict(self.record)


def sample_inputs(
    traj: Trajectory, horizon_s: float, samples: int
) -> tuple[np.ndarray, np.ndarray]:
    """(t, X): t (samples,) uniform in [0, horizon_s]; X (samples, 3n+1) rows x_d(t_j)^T, bias
    last."""
    t = np.linspace(0.0, horizon_s, samples)
    qd, dqd, ddqd = traj(t)
    X = np.vstack([qd, dqd, ddqd, np.ones((1, samples))]).T
    return t, X


def to_layout(X: np.ndarray, layout: str) -> np.ndarray:
    """Columns of bias-last inputs X in the order of ``layout``."""
    if layout == "bias_last":
        return X
    if layout == "bias_first":
        return np.concatenate([X[:, -1:], X[:, :-1]], axis=1)
    raise ValueError(f"unknown NN input layout {layout!r}")


def desired_torques(dyn, viscous: np.ndarray, X: np.ndarray) -> np.ndarray:
    """tau_d for every row of X (samples x n), using the CasADi model Functions (mapped)."""
    n = dyn.n
    qd, dqd, ddqd = X[:, :n].T, X[:, n : 2 * n].T, X[:, 2 * n : 3 * n].T
    M = dyn.M.map(X.shape[0])
    C = dyn.C.map(X.shape[0])
    g = np.array(dyn.g.map(X.shape[0])(qd))
    Ms = np.array(M(qd)).reshape(
        n, X.shape[0], n
    )  # n x (samples*n): Ms[a, j, b] = M(q_d(t_j))[a, b]
    Cs = np.array(C(qd, dqd)).reshape(n, X.shape[0], n)
    tau = (
        np.einsum("isj,js->is", Ms, ddqd)
        + np.einsum("isj,js->is", Cs, dqd)
        + g
        + viscous[:, None] * dqd
    )
    return tau.T


def _residual_and_jac(theta: np.ndarray, X: np.ndarray, T: np.ndarray, L: int, act: str):
    m, N1 = X.shape
    n = T.shape[1]
    V = theta[: N1 * L].reshape(N1, L, order="F")
    W = theta[N1 * L :].reshape(L, n, order="F")
    H, D = activation_numpy(act, X @ V)
    E = H @ W - T  # m x n
    # d E[j,k] / d W[l,k] = H[j,l];  d E[j,k] / d V[i,l] = W[l,k] sigma'(j,l) X[j,i]
    JV = D[:, None, :, None] * W.T[None, :, :, None] * X[:, None, None, :]  # [j, k, l, i]
    JV = JV.reshape(m, n, L * N1)  # col-major vec(V) index = i + N1 * l
    JW = np.zeros((m, n, L, n))
    for k in range(n):
        JW[:, k, :, k] = H
    JWv = JW.transpose(0, 1, 3, 2).reshape(m, n, n * L)  # col-major vec(W) index = l + L * k
    J = np.concatenate([JV, JWv], axis=2).reshape(m * n, N1 * L + L * n)
    return E.reshape(-1), J


def lm_normal(fun_jac, theta0: np.ndarray, max_nfev: int) -> tuple[np.ndarray, int]:
    """Levenberg-Marquardt on the normal equations: (x, function evaluations).

    Minimises |r(x)|^2 with (r, J) = ``fun_jac(x)``. Each trial step solves (J^T J + mu D) dx =
    -J^T r by Cholesky, D = the running maximum of diag(J^T J) (Marquardt's scaling, as MINPACK);
    the step is accepted when it lowers the cost, mu then shrinks by max(1/3, 1 - (2 rho - 1)^3)
    (rho = actual / predicted reduction), otherwise mu grows by nu = 2, 4, 8, ... (Nielsen's
    update); it stops after ``max_nfev`` evaluations of r (MINPACK's count) or once no step lowers
    the cost any more (mu > 1e200). J^T J costs m p^2 flops in BLAS against MINPACK's 2 m p^2 in
    an unblocked QR: 8 s instead of 156 s for xArm7 (p = 580 unknowns, m = 3500 residuals)."""
    from scipy.linalg import LinAlgError, cho_factor, cho_solve

    x = np.array(theta0, dtype=float)
    r, J = fun_jac(x)
    nfev = 1
    cost = float(r @ r)
    A, g = J.T @ J, J.T @ r
    D = np.maximum(np.diag(A).copy(), 1e-12 * max(1.0, float(np.max(np.diag(A)))))
    mu, nu = 1e-3 * float(np.max(D)), 2.0
    while nfev < max_nfev and mu < 1e200:  # mu that large: no step is left at this precision
        D = np.maximum(D, np.diag(A))
        try:
            dx = -cho_solve(cho_factor(A + mu * np.diag(D)), g)
        except LinAlgError:
            mu, nu = mu * nu, nu * 2.0
            continue
        predicted = float(-(dx @ g) + mu * (dx * D) @ dx)  # = -2 dx.g - dx.A.dx > 0
        r_new, J_new = fun_jac(x + dx)
        nfev += 1
        cost_new = float(r_new @ r_new)
        rho = (cost - cost_new) / predicted if predicted > 0 else -1.0
        if cost_new < cost:
            x, r, J, cost = x + dx, r_new, J_new, cost_new
            A, g = J.T @ J, J.T @ r
            mu *= max(1.0 / 3.0, 1.0 - (2.0 * rho - 1.0) ** 3)
            nu = 2.0
        else:
            mu, nu = mu * nu, nu * 2.0
    return x, nfev


def pretrain(
    spec: PretrainSpec,
    hidden: int,
    traj: Trajectory,
    dyn,
    viscous: np.ndarray,
    activation: str = "tanh",
    layout: str = "bias_last",
) -> Pretrained:
    """Run the procedure of the module docstring; returns initial and reference weights and the
    record."""
    t0 = time.perf_counter()
    n = dyn.n
    _, X = sample_inputs(traj, spec.horizon_s, spec.samples)
    with GRAPH_LOCK:  # CasADi evaluations, maybe beside kernel builds (run.compile_all)
        T = desired_torques(dyn, np.asarray(viscous, dtype=float), X)
    X = to_layout(X, layout)
    act = activation
    N1, L = X.shape[1], hidden
    rng = np.random.default_rng(spec.seed)
    scale = np.sqrt(np.mean(X**2, axis=0))
    scale[scale == 0] = 1.0
    V = rng.standard_normal((N1, L)) / (scale[:, None] * np.sqrt(N1))
    H = activation_numpy(act, X @ V)[0]
    A = H.T @ H + spec.ridge * X.shape[0] * np.eye(L)
    W = np.linalg.solve(A, H.T @ T)
    V_rand = V.copy()
    rms_ls = np.sqrt(np.mean((H @ W - T) ** 2, axis=0))
    nfev = 0
    if spec.iterations > 0:
        theta0 = np.concatenate([V.reshape(-1, order="F"), W.reshape(-1, order="F")])
        if spec.solver == "normal-equations":
            from threadpoolctl import threadpool_limits

            # one BLAS thread: OpenBLAS's threads spin against the simulation's and other work
            # on a loaded machine (a 580 x 580 Cholesky took 0.5 s instead of 5 ms), and the bits
            # do not depend on the core count
            with threadpool_limits(1, "blas"):
                theta, nfev = lm_normal(
                    lambda th: _residual_and_jac(th, X, T, L, act), theta0, spec.iterations
                )
        else:
            from scipy.optimize import least_squares  # 0.5 s to import: only when fitting

            res = least_squares(
                lambda th: _residual_and_jac(th, X, T, L, act)[0],
                theta0,
                jac=lambda th: _residual_and_jac(th, X, T, L, act)[1],
                method="lm",
                max_nfev=spec.iterations,
            )
            theta, nfev = res.x, int(res.nfev)
        V = theta[: N1 * L].reshape(N1, L, order="F")
        W = theta[N1 * L :].reshape(L, n, order="F")
    E = activation_numpy(act, X @ V)[0] @ W - T
    record = {
        "method": spec.method,
        "procedure": (
            f"offline fit of W^T {act}(V^T x_d) to tau_d(x_d) = M(q_d)ddq_d + C(q_d,dq_d)dq_d + "
            "g(q_d) "
            "+ F_v dq_d of the controller's model along the trajectory: seeded random V scaled by "
            "the "
            "input RMS, ridge least squares for W, then Levenberg-Marquardt on (V, W); then "
            "on-line "
            "adaptation by (35)-(36)"
        )
        if spec.method == "offline-fit"
        else "random V (seeded, scaled by the input RMS), W = 0; on-line adaptation by (35)-(36) "
        "only",
        "seed": spec.seed,
        "samples": spec.samples,
        "horizon_s": spec.horizon_s,
        "hidden_neurons": L,
        **({} if act == "tanh" else {"activation": act}),
        **({} if layout == "bias_last" else {"input_layout": layout}),
        "iterations": spec.iterations,
        **({} if spec.solver == "minpack" else {"solver": spec.solver}),
        "function_evaluations": nfev,
        "ridge": spec.ridge,
        "target_rms_N_m": np.sqrt(np.mean(T**2, axis=0)).tolist(),
        "fit_rms_error_least_squares_N_m": rms_ls.tolist(),
        "fit_rms_error_N_m": np.sqrt(np.mean(E**2, axis=0)).tolist(),
        "fit_max_error_N_m": np.max(np.abs(E), axis=0).tolist(),
        "norm_V_ref": float(np.linalg.norm(V)),
        "norm_W_ref": float(np.linalg.norm(W)),
        "wall_time_s": time.perf_counter() - t0,
    }
    if spec.method == "none":
        return Pretrained(V0=V_rand, W0=np.zeros((L, n)), V_ref=V, W_ref=W, record=record)
    return Pretrained(V0=V, W0=W, V_ref=V, W_ref=W, record=record)
