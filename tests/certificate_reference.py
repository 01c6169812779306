"""The 2-DOF paper loop from tests/reference_integrator.py (no sfc_verify code), with a Coulomb
friction factor: the independent evaluation the certificate tests compare against."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import reference_integrator as ref

from sfc_verify.scenario.load import LoadedScenario, scenario_from_text


def error_rate(t: float, x: np.ndarray, coulomb_factor: float, kind: str = "sfc-ff") -> np.ndarray:
    """d/dt (q~, dq~) of the saturated loop with friction x ``coulomb_factor``."""
    qd, dqd, ddqd = ref.desired(t)
    q, dq = qd - x[:2], dqd - x[2:]
    tau = np.clip(ref.control(kind, t, q, dq, None, None)[0], -ref.LIMIT, ref.LIMIT)
    fc = coulomb_factor * np.where(dq > 0, ref.C_POS, np.where(dq < 0, -ref.C_NEG, 0.0))
    rhs = tau - ref.coriolis(q, dq) @ dq - ref.gravity(q) - ref.FV * dq - fc
    ddq = np.linalg.solve(ref.mass(q), rhs)
    return np.concatenate([x[2:], ddqd - ddq])


def vdot(P: np.ndarray, t: float, x: np.ndarray, coulomb_factor: float) -> float:
    return float(2 * x @ P @ error_rate(t, x, coulomb_factor))


def simulate(
    t0: float, x0: np.ndarray, horizon: float, coulomb_factor: float, h: float = 2.5e-4
) -> tuple[np.ndarray, np.ndarray]:
    """Fixed-step RK4 of the error state from (t0, x0): (times, states)."""
    steps = int(round(horizon / h))
    ts = t0 + h * np.arange(steps + 1)
    xs = np.empty((steps + 1, 4))
    xs[0] = x = np.asarray(x0, float)
    for k in range(steps):
        t = ts[k]
        k1 = error_rate(t, x, coulomb_factor)
        k2 = error_rate(t + h / 2, x + h / 2 * k1, coulomb_factor)
        k3 = error_rate(t + h / 2, x + h / 2 * k2, coulomb_factor)
        k4 = error_rate(t + h, x + h * k3, coulomb_factor)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        xs[k + 1] = x
    return ts, xs


PAPER = Path(__file__).resolve().parents[1] / "sim" / "paper_cicese.toml"
#: the URDF's Coulomb friction of the CICESE arm (N m), joints 1, 2
URDF_COULOMB = (7.17, 1.734)


def paper_text(coulomb_factor: float = 1.0) -> str:
    """The paper's scenario with the Coulomb friction x ``coulomb_factor`` in [robot] (the
    model's F_c) and [plant] (the simulated arm's)."""
    text = PAPER.read_text()
    f = coulomb_factor

    def scaled(match: re.Match) -> str:
        values = [float(v) * f for v in match.group(2).split(",")]
        return f"{match.group(1)}[{', '.join(repr(v) for v in values)}]"

    text = re.sub(r"^(coulomb_positive_N_m = )\[([^\]]*)\]", scaled, text, flags=re.M)
    text = re.sub(r"^(coulomb_negative_N_m = )\[([^\]]*)\]", scaled, text, flags=re.M)
    for j, c in enumerate(URDF_COULOMB, start=1):
        text = text.replace(
            f"[robot.joints.joint{j}]\n", f"[robot.joints.joint{j}]\ncoulomb_N_m = {c * f!r}\n"
        )
    return text


def paper_scenario(coulomb_factor: float = 1.0) -> LoadedScenario:
    return scenario_from_text(paper_text(coulomb_factor), PAPER)
