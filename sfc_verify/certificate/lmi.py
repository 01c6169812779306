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
V <= c_out. So, for the linearised loop, V <= c_out is invariant and V <= 1 attracts. With a start
box |q~_i| <= b_i (certify --start-box), (L3) puts its vertices (s * b, 0) inside V <= c_out.
The objective is the largest position extent of V <= 1: min rho with W_ii <= rho (rad^2), i < n;
without Coulomb friction (no disturbance) the largest W >= lambda I (scaled coordinates) instead.
Nothing here is a proof: P is a candidate that the sampled search and the interval proof judge.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import cvxpy as cp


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


def coulomb_active(coulomb_N_m: np.ndarray) -> tuple[int, ...]:
    """The joints of positive Coulomb bound (N m): the disturbance channels of (L1)."""
    return tuple(i for i in range(len(coulomb_N_m)) if coulomb_N_m[i] > 0)


class LmiProblem:
    """(L1)-(L2) over fixed samples, scale and Coulomb-active joints, built once.

    The values that change between attempts are cvxpy Parameters, all entering affinely (DPP):
    alpha (1/s), m_k,i^2 / c_out (N^2 m^2) per sample and saturating joint, 1 / F_c,i^2
    (1/(N m)^2) per active joint. cvxpy canonicalises on the first solve and then only maps the
    parameter values into the cached solver data. Those data are the ones of the problem with
    the values as constants up to round-off (about 1e-16 relative: cvxpy sums the coefficients in
    another order)."""

    def __init__(
        self,
        samples: Sequence[LinearSample],
        active: tuple[int, ...],
        scale: np.ndarray | None = None,
        box: np.ndarray | None = None,
    ) -> None:
        import cvxpy as cp

        n = samples[0].B.shape[0]
        self.n, self.active = n, active
        self.D = np.diag(np.ones(2 * n) if scale is None else np.asarray(scale, float))
        Di = np.linalg.inv(self.D)
        scaled = [
            LinearSample(s.t_s, Di @ s.A @ self.D, s.B, s.K @ self.D, s.margin_N_m) for s in samples
        ]
        #: per sample: the saturating joints and their margins (N m)
        self.sat = [[i for i in range(n) if np.isfinite(s.margin_N_m[i])] for s in scaled]
        self.margins = [
            np.array([float(s.margin_N_m[i]) for i in sat])
            for s, sat in zip(scaled, self.sat, strict=True)
        ]
        # no sign attributes: the values are not restricted beyond what the old constants were
        self.alpha = cp.Parameter()
        self.inv_f2 = cp.Parameter(len(active)) if active else None
        self.bound = [cp.Parameter(len(sat)) if sat else None for sat in self.sat]
        self.W = cp.Variable((2 * n, 2 * n), symmetric=True)
        self.rho = cp.Variable()
        cons = [self.W >> 1e-9 * np.eye(2 * n)]
        pos_scale2 = np.diag(self.D)[:n] ** 2
        cons += [self.W[i, i] * pos_scale2[i] <= self.rho for i in range(n)]
        for s, sat, q in zip(scaled, self.sat, self.bound, strict=True):
            cons += self._sample_constraints(s, Di, sat, q)
        self.c_out = cp.Parameter()
        if box is not None:  # (L3): the starts at rest |q~_i| <= box_i inside V <= c_out
            cons += self._box_constraints(np.asarray(box, float), Di)
        if active:
            self.problem = cp.Problem(cp.Minimize(self.rho), cons)
        else:  # no disturbance: (L1) is homogeneous; the largest ellipsoid (L2) allows instead
            lam = cp.Variable()
            cons.append(self.W >> lam * np.eye(2 * n))
            self.problem = cp.Problem(cp.Maximize(lam), cons)

    def _box_constraints(self, box: np.ndarray, Di: np.ndarray) -> list:
        """(L3) v^T P v <= c_out at every vertex v = (s * box, 0) of the start box (s_1 = 1: v and
        -v agree), by Schur: [[c_out, v~^T], [v~, W]] >= 0 with v~ = D^-1 v (scaled)."""
        import itertools

        import cvxpy as cp

        n, N = self.n, 2 * self.n
        if box.shape != (n,):
            raise ValueError(f"box: {n} half-widths (rad) expected, got shape {box.shape}")
        cons = []
        for signs in itertools.product((1.0, -1.0), repeat=n - 1):
            v = np.zeros(N)
            v[:n] = np.concatenate([[1.0], signs]) * box
            vt = (Di @ v).reshape(N, 1)
            c = cp.reshape(self.c_out, (1, 1), order="F")
            cons.append(cp.bmat([[c, vt.T], [vt, self.W]]) >> 0)
        return cons

    def _sample_constraints(
        self, s: LinearSample, Di: np.ndarray, sat: list[int], q: cp.Parameter | None
    ) -> list:
        """(L1) and (L2) at one (scaled) sample; ``q``: its Parameter m_i^2 / c_out."""
        import cvxpy as cp

        n, N, W = self.n, 2 * self.n, self.W
        cons: list = []
        E = Di @ np.vstack([np.zeros((n, n)), s.B])
        top = s.A @ W + W @ s.A.T + self.alpha * W
        row0: list = [top]
        blocks_diag: list = []
        if sat:
            assert q is not None
            S = cp.Variable(len(sat), nonneg=True)
            Y = cp.Variable((len(sat), N))
            row0.append(E[:, sat] @ cp.diag(S) + Y.T)
            blocks_diag.append(-2 * cp.diag(S))
            cons.append(S >= 1e-9)
            for j, i in enumerate(sat):
                g = s.K[i : i + 1, :] @ W - Y[j : j + 1, :]
                cons.append(cp.bmat([[cp.reshape(q[j], (1, 1), order="F"), g], [g.T, W]]) >> 0)
        if self.active:  # per-joint S-procedure weights mu_i >= 0, sum mu_i = alpha
            mu = cp.Variable(len(self.active), nonneg=True)
            cons.append(cp.sum(mu) == self.alpha)
            row0.append(E[:, list(self.active)])
            blocks_diag.append(-cp.diag(cp.multiply(mu, self.inv_f2)))
        sizes = [N] + [b.shape[0] for b in blocks_diag]
        rows = [row0]
        for k, b in enumerate(blocks_diag):
            row = [row0[k + 1].T]
            for j in range(len(blocks_diag)):
                row.append(b if j == k else np.zeros((sizes[k + 1], sizes[j + 1])))
            rows.append(row)
        L = cp.bmat(rows)
        cons.append(0.5 * (L + L.T) << 0)
        return cons

    def solve(self, coulomb_N_m: np.ndarray, alpha: float, c_out: float) -> LmiSolution:
        """Solve with the decay rate ``alpha`` (1/s), the outer level ``c_out`` (> 1) and the
        Coulomb bound ``coulomb_N_m`` (N m, positive on exactly :attr:`active`)."""
        if coulomb_active(coulomb_N_m) != self.active:
            raise ValueError(
                f"Coulomb-active joints {coulomb_active(coulomb_N_m)} != {self.active}"
            )
        if any(np.any(m <= 0) for m in self.margins):
            return LmiSolution(False, alpha, c_out, None, np.inf, "no torque margin")
        self.alpha.value = alpha
        self.c_out.value = c_out
        for q, m in zip(self.bound, self.margins, strict=True):
            if q is not None:
                q.value = m * m / c_out
        if self.inv_f2 is not None:
            self.inv_f2.value = 1.0 / coulomb_N_m[list(self.active)] ** 2
        return self._solve(alpha, c_out)

    def _solve(self, alpha: float, c_out: float) -> LmiSolution:
        """Clarabel on the current parameter values; P of x (unscaled)."""
        import warnings

        import cvxpy as cp

        prob = self.problem
        try:
            with warnings.catch_warnings():  # "inaccurate" is reported in the status instead
                warnings.simplefilter("ignore", UserWarning)
                # warm_start=False: a new Clarabel solver per solve, as for a new problem (no
                # update of the previous solve's solver object)
                prob.solve(solver=cp.CLARABEL, warm_start=False)
        except cp.error.SolverError as exc:
            return LmiSolution(False, alpha, c_out, None, np.inf, f"solver error: {exc}")
        Wval = self.W.value
        if prob.status not in ("optimal", "optimal_inaccurate") or Wval is None:
            return LmiSolution(False, alpha, c_out, None, np.inf, str(prob.status))
        Wv = self.D @ (0.5 * (Wval + Wval.T)) @ self.D
        if np.min(np.linalg.eigvalsh(Wv)) <= 0:
            return LmiSolution(False, alpha, c_out, None, np.inf, "W not positive definite")
        P = np.linalg.inv(Wv)
        rho_v = float(np.asarray(self.rho.value))
        return LmiSolution(True, alpha, c_out, 0.5 * (P + P.T), rho_v, str(prob.status))


class LmiSolver:
    """:class:`LmiProblem` s of one sample set and scale, one per Coulomb-active joint set, each
    built on first use and re-solved after."""

    def __init__(
        self,
        samples: Sequence[LinearSample],
        scale: np.ndarray | None = None,
        box: np.ndarray | None = None,
    ) -> None:
        """``box``: the start box's half-widths (rad) that V <= c_out must contain ((L3)), or
        None."""
        self.samples, self.scale, self.box = list(samples), scale, box
        self._problems: dict[tuple[int, ...], LmiProblem] = {}

    def solve(self, coulomb_N_m: np.ndarray, alpha: float, c_out: float) -> LmiSolution:
        """As :func:`solve_lmi` on this solver's samples and scale."""
        active = coulomb_active(coulomb_N_m)
        if active not in self._problems:
            self._problems[active] = LmiProblem(self.samples, active, self.scale, self.box)
        return self._problems[active].solve(coulomb_N_m, alpha, c_out)


def solve_lmi(
    samples: Sequence[LinearSample],
    coulomb_N_m: np.ndarray,
    alpha: float,
    c_out: float,
    scale: np.ndarray | None = None,
) -> LmiSolution:
    """Solve (L1)-(L2) over ``samples`` with the decay rate ``alpha`` (1/s) and the outer level
    ``c_out`` (> 1); Clarabel through cvxpy. ``scale`` (2n, rad and rad/s): the LMI is solved in
    x / scale (conditioning only; the result is P of x). Builds the problem for this one solve:
    use :class:`LmiSolver` to re-solve one sample set with other values."""
    return LmiProblem(samples, coulomb_active(coulomb_N_m), scale).solve(coulomb_N_m, alpha, c_out)
