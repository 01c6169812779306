"""Warnings about a loaded scenario: legal, but likely not what the engineer meant.

- ``trajectory.position-limit`` / ``trajectory.velocity-limit``: q_d leaves (or may leave) the
  joints' position or velocity limits (certified extents of the trajectory against the limits);
- ``sfc.output-above-effort``: a joint's largest SFC output exceeds its torque limit;
- ``plant.friction-differs``: ``[plant]`` friction is not the model's (URDF or ``[robot.joints]``):
  the analysis uses the model's, the simulation the plant's;
- ``simulation.trivial``: zero initial error with the plant equal to the model (PD+FF and SFC+FF
  then track exactly from t = 0);
- ``simulation.step-too-large``: the step is above 1 / |lambda|_max of the closed loop linearised
  at rest (PD gains and SFC slopes on M(q) at q0 and along q_d): explicit Runge-Kutta steps lose
  accuracy there and diverge beyond about 2.8 / |lambda|_max (not for ``ros2``, L-stable).

Plus the arm's own warnings (:attr:`RobotModel.warnings`, from the URDF intake). Sections absent
from the scenario are not checked.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from sfc_verify.errors import InputError
from sfc_verify.fuzzy.evaluate import phi
from sfc_verify.fuzzy.spec import SFCJoint
from sfc_verify.scenario.starter import configurations_along, fastest_rate
from sfc_verify.trajectory.limits import check_limits
from sfc_verify.warn import InputWarning, unique

#: A step above STEP_FACTOR / |lambda|_max is "too large".
STEP_FACTOR = 1.0


def _joint(robot: Any, i: int) -> str:
    return f"joint '{robot.joints[i].name}'"


def trajectory_warnings(sc: Any) -> list[InputWarning]:
    """q_d against the position and velocity limits (certified extents)."""
    robot, tr = sc.robot, sc.trajectory
    checks = check_limits(
        tr.extents(rel_tol=1e-4),
        [j.name for j in robot.joints],
        [j.lower for j in robot.joints],
        [j.upper for j in robot.joints],
        [j.velocity for j in robot.joints],
    )
    out = []
    for c in checks:
        if c.status not in ("outside", "undecided"):
            continue
        where = f"trajectory: joint '{c.joint}'"
        if c.quantity == "position":
            lo, hi = c.limit  # type: ignore[misc]
            att, bnd = c.attained, c.bound
            what = (
                f"q_d reaches [{att[0]:.4g}, {att[1]:.4g}] rad (t = {c.witness_t:.3g} s), "  # type: ignore[index]
                f"outside the position limits [{lo:.4g}, {hi:.4g}] rad"
                if c.status == "outside"
                else f"q_d may leave the position limits [{lo:.4g}, {hi:.4g}] rad: its "
                f"certified range [{bnd[0]:.4g}, {bnd[1]:.4g}] rad crosses them"  # type: ignore[index]
            )
            out.append(InputWarning.of(sc.path, where, what, "trajectory.position-limit"))
        else:
            what = (
                f"|dq_d| reaches {c.attained:.4g} rad/s (t = {c.witness_t:.3g} s), above the "
                f"velocity limit {c.limit:.4g} rad/s"
                if c.status == "outside"
                else f"|dq_d| may exceed the velocity limit {c.limit:.4g} rad/s (certified bound "
                f"{c.bound:.4g} rad/s)"
            )
            out.append(InputWarning.of(sc.path, where, what, "trajectory.velocity-limit"))
    return out


def _largest_output(joint: SFCJoint) -> float:
    return max(abs(v) for _, v in joint.outputs)


def sfc_warnings(sc: Any) -> list[InputWarning]:
    """The SFC's largest output against each joint's torque limit."""
    out = []
    for j, spec in zip(sc.sfc.joints, sc.robot.joints, strict=True):
        y = _largest_output(j)
        if math.isfinite(spec.effort) and y > spec.effort:
            out.append(
                InputWarning.of(
                    sc.path,
                    f"sfc.joints[{j.index}]",
                    f"the largest SFC output {y:.4g} N m exceeds the torque limit "
                    f"{spec.effort:.4g} N m of joint '{spec.name}' (the simulated plant clips it "
                    "when [plant] "
                    "saturation is on; the analysis assumes the unclipped output)",
                    "sfc.output-above-effort",
                )
            )
    return out


def plant_warnings(sc: Any) -> list[InputWarning]:
    """``[plant]`` friction against the model's."""
    robot, plant = sc.robot, sc.plant
    out = []
    for what, plant_v, model_v, key in (
        ("viscous friction", plant.viscous, robot.viscous, "viscous_N_m_s_per_rad"),
        (
            "Coulomb friction (dq > 0)",
            plant.coulomb_positive,
            robot.coulomb,
            "coulomb_positive_N_m",
        ),
        (
            "Coulomb friction (dq < 0)",
            plant.coulomb_negative,
            robot.coulomb,
            "coulomb_negative_N_m",
        ),
    ):
        diff = [i for i in range(robot.n) if not np.isclose(plant_v[i], model_v[i], rtol=1e-12)]
        if diff:
            joints = ", ".join(f"'{robot.joints[i].name}'" for i in diff)
            out.append(
                InputWarning.of(
                    sc.path,
                    f"plant.{key}",
                    f"the plant's {what} {np.array2string(plant_v, precision=4)} differs from the "
                    f"model's {np.array2string(model_v, precision=4)} on joint(s) {joints}: the "
                    "stability analysis uses the model's (URDF or [robot.joints]), the simulation "
                    "the plant's",
                    "plant.friction-differs",
                )
            )
    return out


def _plant_is_model(sc: Any) -> bool:
    robot, plant = sc.robot, sc.plant
    return bool(
        np.allclose(plant.viscous, robot.viscous, rtol=1e-12, atol=0)
        and np.allclose(plant.coulomb_positive, robot.coulomb, rtol=1e-12, atol=0)
        and np.allclose(plant.coulomb_negative, robot.coulomb, rtol=1e-12, atol=0)
        and np.all(plant.mass_scale == 1.0)
        and np.all(plant.disturbance_amplitude == 0.0)
    )


def _slopes(joint: SFCJoint) -> tuple[float, float]:
    """Largest slopes of phi along q~ (at dq~ = 0) and along dq~ (at q~ = 0): finite differences
    between the partition breakpoints and their midpoints (phi is piecewise smooth between them)."""
    out = []
    for inp, axis in ((joint.error, 0), (joint.rate, 1)):
        bp = np.asarray(inp.breakpoints(), dtype=float)
        top = float(np.max(np.abs(bp))) or 1.0
        x = np.unique(np.concatenate([bp, -bp, np.linspace(-1.2 * top, 1.2 * top, 241)]))
        y = phi(joint, x, 0.0 * x) if axis == 0 else phi(joint, 0.0 * x, x)
        out.append(float(np.max(np.abs(np.diff(y) / np.diff(x)))))
    return out[0], out[1]


def simulation_warnings(sc: Any) -> list[InputWarning]:
    """A trivial simulation; a step too large for the closed loop."""
    robot, sim = sc.robot, sc.simulation
    out = []
    qd, dqd, _ = sc.trajectory(0.0)
    if (
        _plant_is_model(sc)
        and np.allclose(sim.q0, qd, rtol=0, atol=1e-12)
        and np.allclose(sim.dq0, dqd, rtol=0, atol=1e-12)
    ):
        out.append(
            InputWarning.of(
                sc.path,
                "simulation.q0",
                "zero initial error (q0 = q_d(0), dq0 = dq_d(0)) with the plant equal to the "
                "model: PD+FF and SFC+FF track exactly from t = 0, a trivial simulation; start "
                "away from q_d(0) or make [plant] differ",
                "simulation.trivial",
            )
        )
    kp, kv = sc.controllers.pd_ff.kp.copy(), sc.controllers.pd_ff.kv.copy()
    try:
        for i, j in enumerate(sc.sfc.joints):
            ke, kde = _slopes(j)
            kp[i], kv[i] = max(kp[i], ke), max(kv[i], kde)
    except InputError:
        pass  # no [sfc]: the PD gains alone
    lam = fastest_rate(robot, kp, kv, configurations_along(sc.trajectory, sim.q0))
    if lam > 0 and sim.step_s * lam > STEP_FACTOR and sim.integrator != "ros2":  # ROS2: L-stable
        out.append(
            InputWarning.of(
                sc.path,
                "simulation.step_s",
                f"step {sim.step_s:g} s is too large for this arm and these gains: the closed loop "
                f"linearised at rest has rates up to |lambda| = {lam:.4g} 1/s, so h |lambda| = "
                f"{sim.step_s * lam:.3g} (explicit Runge-Kutta diverges beyond about 2.8); use at "
                f"most {STEP_FACTOR / lam:.3g} s",
                "simulation.step-too-large",
            )
        )
    return out


def scenario_warnings(sc: Any) -> tuple[InputWarning, ...]:
    """Every warning about the scenario ``sc`` (a LoadedScenario), the arm's first."""
    out: list[InputWarning] = list(sc.robot.warnings)
    out += trajectory_warnings(sc)
    for part in (sfc_warnings, plant_warnings, simulation_warnings):
        try:
            out += part(sc)
        except InputError:
            continue  # a section this check needs is absent: nothing to check
    return unique(out)
