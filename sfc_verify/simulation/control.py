"""The three tracking control laws, one CasADi SX definition each (the simulator uses these only).

Notation (paper section 2-4): q~ = q_d - q, dq~ = dq_d - dq (rad, rad/s), x_d = [q_d; dq_d; ddq_d;
    1] (eq. 34), the desired torque of the *model* the controller knows (eq. 47)
    tau_d(x_d) = M(q_d) ddq_d + C(q_d, dq_d) dq_d + g(q_d) + F_v dq_d        (N m).
- PD+FF (17):   tau = K_p q~ + K_v dq~ + tau_d
- SFC+FF [10]:  tau = Phi(q~, dq~) + tau_d
- SFC+ANN (33): tau = W^T sigma(V^T x_d) + Phi(q~, dq~) + Delta sgn(r),
  r = dq~ + gamma tanh(q~) (37),
  (35) dV/dt = R x_d r^T W^T sigma',  (36) dW/dt = F (sigma - sigma' V^T x_d) r^T,
  sigma = tanh (the paper) or the Mexican hat (1 - x^2) e^{-x^2/2} (the authors' Simulink model),
  sigma' its derivative as a diagonal matrix; R = diag(one rate per NN input), F = diag(one rate per
  neuron); V is (3n+1) x L, W is L x n; x_d with the bias last (eq. 34) or first (Simulink).
Phi is scaled per joint by the SFC output scale (1 = the [sfc] section) in SFC+FF and SFC+ANN.
The NN state z stacks vec(V) then vec(W) (column-major, CasADi's reshape order).

Every gain is a CasADi value (:class:`Gains`): the simulator passes SX parameters, so that one
compiled kernel serves every gain value.

``sgn`` is passed in so that the same law runs with the exact sign (fixed-step integration) or a
regularised tanh(x/eps) (adaptive-solver cross-check). ``rnd`` emulates reduced-precision controller
arithmetic (float32) at the points listed in :func:`sfc_nn`; identity by default.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np

from sfc_verify.simulation.spec import ControllerSpec

Sym = ca.SX
PhiFn = Callable[[int, Sym, Sym], Sym]  # (joint index, e rad, de rad/s) -> N m


def identity(x: Sym) -> Sym:
    return x


#: 2^29 + 1: Veltkamp's splitting constant that rounds a double to a 24-bit significand (float32).
_VELTKAMP = float(2**29 + 1)


def round_float32(x: Sym) -> Sym:
    """Round to the nearest float32-representable value (24-bit significand), in double arithmetic.

    Veltkamp splitting, y = c x, x32 = y - (y - x), exact under round-to-nearest for normal numbers
    (float32's exponent range is not emulated: the controller's signals are far from it)."""
    y = _VELTKAMP * x
    return y - (y - x)


def tanh_via_exp(x: Sym) -> Sym:
    """tanh(x) = 1 - 2 / (1 + e^{2x}), for the hidden layer of the fast simulation path.

    One exp instead of libm's tanh (which calls expm1): about 3x cheaper here. Absolute error <=
    3.4e-16 (measured against long-double tanh on 2.2e6 points in [-30, 30] and 1e-12..31; libm
    tanh: 1e-16), relative error poor only near 0, where |tanh| << 1; exact limits +-1 for |x| > 355
    (exp overflows to inf or underflows to 0), NaN propagates."""
    return 1 - 2 / (1 + ca.exp(2 * x))


def desired_torque(dyn, viscous: np.ndarray, qd: Sym, dqd: Sym, ddqd: Sym) -> Sym:
    """tau_d(x_d) = M(q_d) ddq_d + C(q_d, dq_d) dq_d + g(q_d) + F_v dq_d (eq. 47), N m.

    ``dyn`` is a :class:`~sfc_verify.robot.casadi_dynamics.CasadiDynamics`; ``viscous`` the F_v
    diagonal."""
    return (
        ca.mtimes(dyn.M(qd), ddqd)
        + ca.mtimes(dyn.C(qd, dqd), dqd)
        + dyn.g(qd)
        + ca.DM(viscous) * dqd
    )


def desired_torque_rnea(inverse_dynamics, viscous: np.ndarray, qd: Sym, dqd: Sym, ddqd: Sym) -> Sym:
    """tau_d(x_d) of eq. (47) by the recursive Newton-Euler algorithm: RNEA(q_d, dq_d, ddq_d) +
    F_v dq_d (N m); the same torque as :func:`desired_torque` in O(n) operations (round-off
    differs). ``inverse_dynamics``: ScaledDynamics.inverse_dynamics (q, dq, ddq, s)."""
    n = qd.shape[0]
    return inverse_dynamics(qd, dqd, ddqd, ca.DM.ones(n)) + ca.DM(viscous) * dqd


#: Blocks of the gain vector (see :func:`gains_vector`), with their sizes for n joints and L
#: neurons.
GAIN_BLOCKS = ("kp", "kv", "sfc_scale", "gamma", "delta", "r", "f")


def gain_sizes(n: int, hidden: int) -> dict[str, int]:
    return {
        "kp": n,
        "kv": n,
        "sfc_scale": n,
        "gamma": 1,
        "delta": n,
        "r": 3 * n + 1,
        "f": hidden,
    }


@dataclass(frozen=True)
class Gains:
    """The controllers' gains as CasADi values (SX parameters in the simulator)."""

    kp: Sym  #: K_p diagonal (N m/rad)
    kv: Sym  #: K_v diagonal (N m s/rad)
    sfc_scale: Sym  #: per-joint factor on Phi
    gamma: Sym  #: gamma of r (1/s)
    delta: Sym  #: Delta diagonal (N m)
    r: Sym  #: R diagonal, one rate per NN input
    f: Sym  #: F diagonal, one rate per neuron

    @staticmethod
    def split(p: Sym, n: int, hidden: int) -> Gains:
        """The gains stored in the vector p (layout of :func:`gains_vector`)."""
        out, i = {}, 0
        for name, size in gain_sizes(n, hidden).items():
            out[name] = p[i : i + size]
            i += size
        return Gains(**out)


def gains_vector(spec: ControllerSpec, n: int) -> np.ndarray:
    """The numeric gains in the order of :data:`GAIN_BLOCKS` (a number where a diagonal is
    expected means that number on every entry)."""
    nn = spec.sfc_nn
    scale = 1.0 if spec.sfc_output_scale is None else spec.sfc_output_scale
    values = {
        "kp": spec.pd_ff.kp,
        "kv": spec.pd_ff.kv,
        "sfc_scale": scale,
        "gamma": nn.gamma,
        "delta": nn.delta,
        "r": nn.r_gain,
        "f": nn.f_gain,
    }
    sizes = gain_sizes(n, nn.hidden)
    return np.concatenate(
        [np.broadcast_to(np.asarray(values[k], dtype=float), (sizes[k],)) for k in GAIN_BLOCKS]
    )


def pd_ff(kp: Sym, kv: Sym, e: Sym, de: Sym, tau_d: Sym) -> Sym:
    """PD plus feedforward, eq. (17)."""
    return kp * e + kv * de + tau_d


def sfc_term(phi: PhiFn, e: Sym, de: Sym) -> Sym:
    """Phi(q~, dq~) = [phi_1(q~_1, dq~_1), ..., phi_n(q~_n, dq~_n)] (N m), decentralised per
    joint."""
    return ca.vertcat(*[phi(i, e[i], de[i]) for i in range(e.shape[0])])


def sfc_ff(phi: PhiFn, e: Sym, de: Sym, tau_d: Sym, scale: Sym | float = 1.0) -> Sym:
    """SFC plus feedforward (ref. [10]), Phi scaled per joint by ``scale``."""
    return scale * sfc_term(phi, e, de) + tau_d


def nn_shapes(n: int, hidden: int) -> tuple[tuple[int, int], tuple[int, int]]:
    """(shape of V, shape of W) = ((3n+1, L), (L, n))."""
    return (3 * n + 1, hidden), (hidden, n)


def unpack_weights(z: Sym, n: int, hidden: int) -> tuple[Sym, Sym]:
    """Split the NN state z = [vec(V); vec(W)] into V ((3n+1) x L) and W (L x n)."""
    (a, b), (c, d) = nn_shapes(n, hidden)
    return ca.reshape(z[: a * b], a, b), ca.reshape(z[a * b : a * b + c * d], c, d)


def pack_weights(V: np.ndarray, W: np.ndarray) -> np.ndarray:
    """Inverse of :func:`unpack_weights` for NumPy arrays (column-major)."""
    return np.concatenate(
        [np.asarray(V).reshape(-1, order="F"), np.asarray(W).reshape(-1, order="F")]
    )


def nn_input(qd: Sym, dqd: Sym, ddqd: Sym, layout: str = "bias_last") -> Sym:
    """x_d = [q_d; dq_d; ddq_d; 1] (eq. 34, "bias_last") or [1; q_d; dq_d; ddq_d]
    ("bias_first", the authors' Simulink model)."""
    if layout == "bias_first":
        return ca.vertcat(1.0, qd, dqd, ddqd)
    if layout != "bias_last":
        raise ValueError(f"unknown NN input layout {layout!r}")
    return ca.vertcat(qd, dqd, ddqd, 1.0)


def activation(
    name: str, s: Sym, rnd: Callable[[Sym], Sym] = identity, tanh: Callable[[Sym], Sym] = ca.tanh
) -> tuple[Sym, Sym]:
    """(sigma(s), sigma'(s)) elementwise for the hidden layer; ``tanh`` is tanh's implementation.

    "tanh": sigma' = 1 - sigma^2 (of the rounded sigma); "mexican_hat":
    sigma = (1 - s^2) e^{-s^2/2}, sigma' = -s (3 - s^2) e^{-s^2/2}."""
    if name == "tanh":
        sigma = rnd(tanh(s))
        return sigma, 1 - sigma**2
    if name == "mexican_hat":
        s2 = s * s
        ex = ca.exp(-0.5 * s2)
        return rnd((1 - s2) * ex), -s * (3 - s2) * ex
    raise ValueError(f"unknown activation {name!r}")


def activation_numpy(name: str, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`activation` for NumPy arrays (pre-training)."""
    if name == "tanh":
        sigma = np.tanh(s)
        return sigma, 1 - sigma**2
    if name == "mexican_hat":
        s2 = s * s
        ex = np.exp(-0.5 * s2)
        return (1 - s2) * ex, -s * (3 - s2) * ex
    raise ValueError(f"unknown activation {name!r}")


class LowRank:
    """The matrix A + sum_j c_j l_j m_j^T, kept factored (A SX matrix, l_j, m_j SX column vectors).

    The weight derivatives (35)-(36) are outer products, so a Runge-Kutta stage's weights
    V_i = V + h sum_j a_ij dV_j have this form; the law only needs V_i^T x and W_i y, which cost
    O(rows + cols) per term instead of forming V_i. Mathematically identical; round-off differs."""

    def __init__(self, base: Sym, terms: list[tuple[float, Sym, Sym]] | None = None) -> None:
        self.base = base
        self.terms = list(terms or [])

    def tdot(self, x: Sym) -> Sym:
        """(A + sum c l m^T)^T x = A^T x + sum c (l^T x) m."""
        out = ca.mtimes(self.base.T, x)
        for c, l, m in self.terms:
            out = out + (c * ca.dot(l, x)) * m
        return out

    def dot(self, y: Sym) -> Sym:
        """(A + sum c l m^T) y = A y + sum c (m^T y) l."""
        out = ca.mtimes(self.base, y)
        for c, l, m in self.terms:
            out = out + (c * ca.dot(m, y)) * l
        return out


def _tdot(A, x: Sym) -> Sym:
    return A.tdot(x) if isinstance(A, LowRank) else ca.mtimes(A.T, x)


def _dot(A, y: Sym) -> Sym:
    return A.dot(y) if isinstance(A, LowRank) else ca.mtimes(A, y)


@dataclass(frozen=True)
class NNOutput:
    tau: Sym  #: control torque (N m)
    dV: Sym  #: dV/dt, eq. (35)
    dW: Sym  #: dW/dt, eq. (36)
    r: Sym  #: filtered error r (eq. 37)
    sigma: Sym  #: hidden layer output sigma(V^T x_d)
    nn: Sym  #: W^T sigma (N m)
    dV_factors: tuple[Sym, ...] = ()  #: (l, m) with dV = l m^T (rounding ``rnd`` not applied)
    dW_factors: tuple[Sym, ...] = ()  #: (l, m) with dW = l m^T (rounding ``rnd`` not applied)


def sfc_nn(
    gains: Gains,
    act: str,
    phi: PhiFn,
    e: Sym,
    de: Sym,
    xd: Sym,
    V: Sym | LowRank,
    W: Sym | LowRank,
    sgn: Callable[[Sym], Sym] = ca.sign,
    rnd: Callable[[Sym], Sym] = identity,
    tanh: Callable[[Sym], Sym] = ca.tanh,
) -> NNOutput:
    """SFC plus adaptive NN, eqs. (33), (35)-(37), activation ``act``. V, W may be
    :class:`LowRank` (RK stage weights); ``tanh`` is the implementation of tanh in the hidden layer
    (:func:`tanh_via_exp` in the fast path).

    With ``rnd`` = :func:`round_float32`, rounding is applied to the hidden pre-activation and
    output, the NN torque, Phi, the final torque and both weight derivatives (the caller rounds its
    inputs and the stored weights)."""
    s = rnd(_tdot(V, xd))
    sigma, dsigma = activation(act, s, rnd, tanh)  # dsigma: diagonal of sigma'
    r = rnd(de + gains.gamma * ca.tanh(e))
    nn = rnd(_tdot(W, sigma))
    tau = rnd(nn + rnd(gains.sfc_scale * sfc_term(phi, e, de)) + gains.delta * sgn(r))
    # (35): R x_d (r^T W^T sigma') = (R x_d) u^T, u = sigma' W r: a (3n+1) x L matrix
    u = _dot(W, r) * dsigma
    l = gains.r * xd
    dV = rnd(ca.mtimes(l, u.T))
    # (36): F (sigma - sigma' V^T x_d) r^T, an L x n matrix
    g = gains.f * (sigma - dsigma * s)
    dW = rnd(ca.mtimes(g, r.T))
    return NNOutput(
        tau=tau, dV=dV, dW=dW, r=r, sigma=sigma, nn=nn, dV_factors=(l, u), dW_factors=(g, r)
    )


def nn_residual(
    tau_d: Sym, xd: Sym, V: Sym, W: Sym, V_ref: Sym, W_ref: Sym, act: str = "tanh"
) -> Sym:
    """omega(t) of eq. (51)-(52) for reference ("ideal") weights (V_ref, W_ref), N m:

    omega = tau_d - W^T sigma^ - W~^T (sigma^ - sigma^' V^T x_d) - W^T sigma^' V~^T x_d,
    V~ = V_ref - V, W~ = W_ref - W; the identity behind (51) holds exactly with this omega."""
    s = ca.mtimes(V.T, xd)
    sigma, dsigma = activation(act, s)
    Wt, Vt = W_ref - W, V_ref - V
    return (
        tau_d
        - ca.mtimes(W.T, sigma)
        - ca.mtimes(Wt.T, sigma - dsigma * s)
        - ca.mtimes(W.T, dsigma * ca.mtimes(Vt.T, xd))
    )
