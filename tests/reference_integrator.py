"""An independent plain-NumPy simulation of the paper's experiment, written from the equations.

Nothing here calls sfc_verify's control laws, fuzzy controller, dynamics or integrators: the 2-DOF
model is the closed form of paper section 6.1 (with lc2 = 0.048 m), the trajectory is differentiated
by hand, the SFC is the five-set centre average of Tables 2-4, the NN law is (33)-(37), the
integrator a hand-written fixed-step classic RK4. Used by tests/simulation/test_simulate.py
(validation) and benchmarks/bench_simulate.py (the "straightforward NumPy loop" baseline).
"""

from __future__ import annotations

import math

import numpy as np

# Table 1 (lc2 corrected), g = 9.81
L1, LC1, LC2, M1, M2, I1, I2, G0 = 0.45, 0.091, 0.048, 23.902, 3.880, 1.266, 0.093, 9.81
TH1 = M1 * LC1**2 + M2 * (L1**2 + LC2**2) + I1 + I2
TH2 = M2 * L1 * LC2
TH3 = M2 * LC2**2 + I2
FV = np.array([2.288, 0.175])
LIMIT = np.array([150.0, 15.0])
C_POS = np.array([7.17, 1.734])
C_NEG = np.array([8.049, 1.734])
# Section 6.5 trajectory
A = np.array([math.pi / 2, math.pi / 2])
B = np.array([math.pi / 4, math.pi / 3])
C = np.array([math.pi / 18, 25 * math.pi / 36])
D = np.array([2.0, 1.8])
WF = np.array([15.0, 3.5])
# Tables 3-4: (P11, P12, P13) deg, (P21, P22, P23) deg/s, (Y1, Y2) N m
SFC = [
    ((6.518, 53.770, 125.5), (122.2, 138.5, 871.8), (82.29, 204.5)),
    ((5.982, 36.67, 163.5), (153.8, 318.7, 1016.0), (15.0, 180.0)),
]
RULES = [
    ["NB", "NB", "NS", "Z", "Z"],
    ["NB", "NB", "NS", "Z", "Z"],
    ["NS", "NS", "Z", "PS", "PS"],
    ["Z", "Z", "PS", "PB", "PB"],
    ["Z", "Z", "PS", "PB", "PB"],
]


def mass(q):
    c2 = math.cos(q[1])
    return np.array([[TH1 + 2 * TH2 * c2, TH3 + TH2 * c2], [TH3 + TH2 * c2, TH3]])


def coriolis(q, dq):
    s2 = TH2 * math.sin(q[1])
    return np.array([[-s2 * dq[1], -s2 * (dq[0] + dq[1])], [s2 * dq[0], 0.0]])


def gravity(q):
    s12 = math.sin(q[0] + q[1])
    return np.array(
        [(M1 * LC1 + M2 * L1) * G0 * math.sin(q[0]) + M2 * LC2 * G0 * s12, M2 * LC2 * G0 * s12]
    )


def desired(t):
    """q_d, dq_d, ddq_d at time t (hand derivatives of a + b u + c u sin(w t), u = 1 - exp(-d
    t^3))."""
    ex = np.exp(-D * t**3)
    u = 1 - ex
    du = 3 * D * t**2 * ex
    ddu = 6 * D * t * ex - 9 * D**2 * t**4 * ex
    s, c = np.sin(WF * t), np.cos(WF * t)
    q = A + B * u + C * u * s
    dq = B * du + C * (du * s + u * WF * c)
    ddq = B * ddu + C * (ddu * s + 2 * du * WF * c - u * WF**2 * s)
    return q, dq, ddq


def tau_desired(qd, dqd, ddqd):
    return mass(qd) @ ddqd + coriolis(qd, dqd) @ dqd + gravity(qd) + FV * dqd


def _mu(x, p1, p2, p3):
    """Memberships (NB, NS, Z, PS, PB) at x for the mirrored five-set partition 0 < p1 < p2 < p3."""
    a = abs(x)
    z = max(0.0, 1 - a / p1)
    small = min(a / p1, 1.0) if a <= p2 else max(0.0, (p3 - a) / (p3 - p2))
    big = 0.0 if a <= p2 else min(1.0, (a - p2) / (p3 - p2))
    return (big, small, z, 0.0, 0.0) if x < 0 else (0.0, 0.0, z, small, big)


def sfc_phi(i, e, de):
    """phi_i(e rad, de rad/s) in N m, centre average of Table 2 over products of memberships."""
    (p11, p12, p13), (p21, p22, p23), (y1, y2) = SFC[i]
    d2r = math.pi / 180
    m1 = _mu(e, p11 * d2r, p12 * d2r, p13 * d2r)
    m2 = _mu(de, p21 * d2r, p22 * d2r, p23 * d2r)
    out = {"NB": -y2, "NS": -y1, "Z": 0.0, "PS": y1, "PB": y2}
    num = den = 0.0
    for r in range(5):
        for c in range(5):
            w = m2[r] * m1[c]
            num += w * out[RULES[r][c]]
            den += w
    return num / den


class Params:
    """Paper section 6 values; PD gains (6.2), NN (6.4)."""

    kp = np.array([225.0, 10.0])
    kv = np.array([70.0, 4.0])
    gamma = 0.4
    delta = np.array([0.69, 0.69])
    R = 2.6
    F = 2.2


def control(kind, t, q, dq, V, W, p=Params):
    """(tau, dV, dW) of 'pd-ff', 'sfc-ff' or 'sfc-nn' (dV, dW None unless sfc-nn)."""
    qd, dqd, ddqd = desired(t)
    e, de = qd - q, dqd - dq
    if kind == "pd-ff":
        return p.kp * e + p.kv * de + tau_desired(qd, dqd, ddqd), None, None
    phi = np.array([sfc_phi(0, e[0], de[0]), sfc_phi(1, e[1], de[1])])
    if kind == "sfc-ff":
        return phi + tau_desired(qd, dqd, ddqd), None, None
    x = np.concatenate([qd, dqd, ddqd, [1.0]])
    s = V.T @ x
    sig = np.tanh(s)
    dsig = 1 - sig**2
    r = de + p.gamma * np.tanh(e)
    tau = W.T @ sig + phi + p.delta * np.sign(r)
    dV = p.R * np.outer(x, (W @ r) * dsig)  # R x_d r^T W^T sigma'
    dW = p.F * np.outer(sig - dsig * s, r)  # F (sigma - sigma' V^T x_d) r^T
    return tau, dV, dW


def plant_accel(q, dq, tau):
    tau = np.clip(tau, -LIMIT, LIMIT)
    fc = np.where(dq > 0, C_POS, np.where(dq < 0, -C_NEG, 0.0))
    return np.linalg.solve(mass(q), tau - coriolis(q, dq) @ dq - gravity(q) - FV * dq - fc)


def simulate(kind, horizon, h, V0=None, W0=None, rate_hz=None, p=Params):
    """Fixed-step classic RK4; continuous controller, or (rate_hz) ZOH with rectangular-rule
    weights.

    Returns (t, e (2 x N), tau_cmd (2 x N)) logged at the start of every step."""
    N = int(round(horizon / h))
    q, dq = np.zeros(2), np.zeros(2)
    V = None if V0 is None else V0.copy()
    W = None if W0 is None else W0.copy()
    ts, es, taus = np.arange(N) * h, np.empty((2, N)), np.empty((2, N))
    nn = kind == "sfc-nn"

    def f(t, q, dq, V, W):
        tau, dV, dW = control(kind, t, q, dq, V, W, p)
        return tau, dq, plant_accel(q, dq, tau), dV, dW

    K = 1 if rate_hz is None else int(round(1 / (rate_hz * h)))
    tau_hold = None
    for k in range(N):
        t = ts[k]
        if rate_hz is not None:
            if k % K == 0:
                tau_hold, dV, dW = control(kind, t, q, dq, V, W, p)
                if nn:
                    V, W = (
                        V + K * h * dV,
                        W + K * h * dW,
                    )  # applied after this period's torque is fixed
                    # the torque of the period uses the weights before the update (already computed)
            qd, _, _ = desired(t)
            es[:, k], taus[:, k] = qd - q, tau_hold
            a1 = plant_accel(q, dq, tau_hold)
            a2 = plant_accel(q + h / 2 * dq, dq + h / 2 * a1, tau_hold)
            a3 = plant_accel(q + h / 2 * (dq + h / 2 * a1), dq + h / 2 * a2, tau_hold)
            a4 = plant_accel(q + h * (dq + h / 2 * a2), dq + h * a3, tau_hold)
            q = q + h / 6 * (dq + 2 * (dq + h / 2 * a1) + 2 * (dq + h / 2 * a2) + (dq + h * a3))
            dq = dq + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
            continue
        tau1, v1, a1, dV1, dW1 = f(t, q, dq, V, W)
        qd, _, _ = desired(t)
        es[:, k], taus[:, k] = qd - q, tau1
        if nn:
            _, v2, a2, dV2, dW2 = f(
                t + h / 2, q + h / 2 * v1, dq + h / 2 * a1, V + h / 2 * dV1, W + h / 2 * dW1
            )
            _, v3, a3, dV3, dW3 = f(
                t + h / 2, q + h / 2 * v2, dq + h / 2 * a2, V + h / 2 * dV2, W + h / 2 * dW2
            )
            _, v4, a4, dV4, dW4 = f(t + h, q + h * v3, dq + h * a3, V + h * dV3, W + h * dW3)
            V = V + h / 6 * (dV1 + 2 * dV2 + 2 * dV3 + dV4)
            W = W + h / 6 * (dW1 + 2 * dW2 + 2 * dW3 + dW4)
        else:
            _, v2, a2, _, _ = f(t + h / 2, q + h / 2 * v1, dq + h / 2 * a1, V, W)
            _, v3, a3, _, _ = f(t + h / 2, q + h / 2 * v2, dq + h / 2 * a2, V, W)
            _, v4, a4, _, _ = f(t + h, q + h * v3, dq + h * a3, V, W)
        q = q + h / 6 * (v1 + 2 * v2 + 2 * v3 + v4)
        dq = dq + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
    return ts, es, taus


def rms_deg(t, e, t_from=0.0):
    m = t >= t_from
    return np.degrees(np.sqrt(np.mean(e[:, m] ** 2, axis=1)))
