"""Write a complete scenario (TOML, every key commented) from the starting values of
:mod:`sfc_verify.scenario.starter` — what ``sfc-verify init`` prints or saves."""

from __future__ import annotations

import json
import math
import textwrap
from collections.abc import Mapping
from typing import Any

import numpy as np

from sfc_verify.scenario.load import SCHEMA
from sfc_verify.scenario.starter import (
    DESIGN_ACCELERATION,
    SFC_BANDWIDTH,
    SPAN_SHARE,
    SPEED_SHARE,
    STICK_ERROR_RAD,
    Starter,
)


def _num(x: float) -> str:
    """A TOML float with 6 significant digits (never inf or nan here)."""
    if not math.isfinite(x):
        raise ValueError(f"not finite: {x}")
    if x == 0:
        return "0.0"
    s = f"{x:.6g}"
    return s if any(c in s for c in ".en") else s + ".0"


def _vec(xs: Any) -> str:
    return "[" + ", ".join(_num(float(x)) for x in xs) + "]"


def _error_rule(st: Starter, i: int, coulomb: float) -> str:
    """The comment of joint ``i``'s error partition: which rule set P1 (starter's docstring)."""
    if not (st.stick.size and st.stick[i]):
        p1, y1, m = st.error_partition[i, 1], st.output[i, 1], st.scales.inertia[i]
        w = math.sqrt(y1 / (p1 * m)) if p1 > 0 and m > 0 else SFC_BANDWIDTH
        if abs(w - SFC_BANDWIDTH) <= 1e-6 * SFC_BANDWIDTH:
            return f"P0..P3 rad: slope Y1/P1 = a {SFC_BANDWIDTH:g} rad/s loop on M_ii"
        return (
            f"P0..P3 rad: P1 = {p1:.3g} rad, the bound of [0.005, 0.5] rad: slope Y1/P1 = a "
            f"{w:.3g} rad/s loop on M_ii (the rule's {SFC_BANDWIDTH:g} needs P1 outside the bound)"
        )
    stick = math.degrees(STICK_ERROR_RAD)
    if st.output[i, 1] > coulomb:
        return (
            f"P0..P3 rad: slope Y1/P1 breaks the Coulomb friction {coulomb:.3g} N m away at "
            f"{stick:g} deg"
        )
    return (
        f"P0..P3 rad: P1 from the Coulomb friction {coulomb:.3g} N m, which is above Y1: it "
        "breaks away only beyond P1"
    )


def _rate_rule(st: Starter, i: int) -> str:
    """The comment of joint ``i``'s rate partition: the damping ratio its slope Y1/P1' gives the
    loop of the error's slope Y1/P1 on M_ii (1: critical, the rule; else a bound held P1 or P1')."""
    stick = bool(st.stick.size and st.stick[i])
    y1, m = st.output[i, 1], st.scales.inertia[i]
    p1, p1r = st.error_partition[i, 1], st.rate_partition[i, 1]
    if not (y1 > 0 and m > 0):
        return "P0..P3 rad/s: critical damping" + (" of that loop" if stick else "")
    ratio = (y1 / p1r) / (2.0 * math.sqrt(y1 / p1 * m))
    if abs(ratio - 1.0) <= 1e-6:
        return "P0..P3 rad/s: critical damping" + (" of that loop" if stick else "")
    if not 0.05 < p1r < 5.0:
        return (
            f"P0..P3 rad/s: P1 = {p1r:.3g} rad/s, the bound of [0.05, 5] rad/s: damping ratio "
            f"{ratio:.3g} of the error's loop"
        )
    return (
        f"P0..P3 rad/s: critical damping of a {SFC_BANDWIDTH:g} rad/s loop, damping ratio "
        f"{ratio:.3g} of the error's loop"
    )


def _output(st: Starter, i: int) -> str:
    """Joint ``i``'s output line, after a comment saying which rule set Y1 and Y2 (the
    acceleration rule, or condition (78a): starter's docstring)."""
    sc = st.scales
    accel = (
        f"Y2 = 2 x (gravity {sc.gravity[i]:.3g} + inertia x {DESIGN_ACCELERATION:g} rad/s^2 + "
        "friction), <= the effort limit"
    )
    if not st.output_rules:
        return _line("output", _vec(st.output[i]), f"Y0..Y2 N m: {accel}")
    lines = textwrap.wrap(f"Y1, Y2: {st.output_rules[i]}", 94)
    head = "".join(f"# {'  ' if k else ''}{line}\n" for k, line in enumerate(lines))
    alpha = f", alpha_{i + 1} = {st.alpha[i]:.4g} (Property 7)" if st.alpha.size else ""
    return head + _line("output", _vec(st.output[i]), f"Y0..Y2 N m{alpha}")


def _rows(rows: Any) -> str:
    return "[\n" + "".join(f"  {_vec(r)},\n" for r in rows) + "]"


def _key(name: str) -> str:
    bare = name and all(c.isascii() and (c.isalnum() or c in "_-") for c in name)
    return name if bare else json.dumps(name)


def _table(name: str, comment: str, width: int = 38) -> str:
    """A ``[table]`` header line with its comment."""
    head = f"[{name}]"
    return f"\n{head}{' ' * max(1, width - len(head))}# {comment}\n"


def _line(key: str, value: str, comment: str, width: int = 38) -> str:
    text = f"{key} = {value}"
    pad = " " * max(1, width - len(text))
    return f"{text}{pad}# {comment}\n"


def scenario_toml(
    robot: Any,
    st: Starter,
    urdf_ref: str,
    lock: Mapping[str, float],
    tip: str | None,
    kind: str,
    samples_file: str | None = None,
    findings: tuple[str, ...] = (),
) -> str:
    """The scenario text (see the module docstring); ``findings`` (what the arm's structure
    decides, said by init) are commented right after the header."""
    n = robot.n
    names = [j.name for j in robot.joints]
    sc = st.scales
    out: list[str] = []
    w = out.append
    w(f"# Starting scenario for the arm '{robot.name}' ({n} joints: {', '.join(names)}),\n")
    w("# written by `sfc-verify init`. Every value follows a stated rule (see\n")
    w("# sfc_verify/scenario/starter.py) from the arm's own limits, inertia and gravity; none is\n")
    w("# tuned. Units are SI and radians. Next: `sfc-verify check --scenario THIS_FILE`, then\n")
    w("# `sfc-verify report --scenario THIS_FILE`.\n")
    for finding in findings:
        for k, line in enumerate(textwrap.wrap("FINDING: " + finding, 94)):
            w(f"# {'  ' if k else ''}{line}\n")
    w(_line("schema", json.dumps(SCHEMA), "the scenario format"))
    w(_line("name", json.dumps(f"{robot.name}-starter"), "a name for the reports"))
    w(
        _line(
            "description",
            json.dumps(f"sfc-verify init starting point for {robot.name} ({kind} trajectory)"),
            "free text",
        )
    )
    w("\n[robot]\n")
    w(_line("urdf", json.dumps(urdf_ref), "the arm (a path relative to this file)"))
    if lock:
        pairs = ", ".join(f"{_key(k)} = {_num(v)}" for k, v in lock.items())
        w(_line("lock", "{" + pairs + "}", "joints held (rad, m for prismatic), not in q"))
    else:
        w("# lock = {NAME = VALUE}                # joints held (rad, m for prismatic), not in q\n")
    if tip is not None:
        w(_line("tip", json.dumps(tip), "the chain root -> tip is the arm; others held at 0"))
    else:
        w('# tip = "LINK"                         # the chain root -> LINK is the arm\n')
    w(_line("angle_unit", '"rad"', "unit of lock values and of [robot.joints] angles"))
    w("# [robot.joints.NAME] effort_N_m, velocity, position_limits, viscous_N_m_s_per_rad,\n")
    w("# coulomb_N_m override the URDF's values of one joint (see docs/scenario-reference.md).\n")
    if robot.warnings:
        w("# The URDF intake warned (sfc-verify model --urdf ... lists it):\n")
        for warning in robot.warnings:
            for k, line in enumerate(textwrap.wrap(f"{warning.element}: {warning.problem}", 92)):
                w(f"#   {'  ' if k else ''}{line}\n")

    w(_trajectory(st, kind, samples_file))

    w(_table("sfc", "sectorial fuzzy controller, the paper's table shape"))
    w(_line("error_unit", '"rad"', "unit of error_partition (q~)"))
    w(_line("rate_unit", '"rad/s"', "unit of rate_partition (dq~)"))
    w(_line("output_unit", '"N m"', "unit of the output singletons"))
    w(_line("inference", '"product"', "product inference (a design guideline)"))
    w(_line("defuzzification", '"centre_average"', "centre-average defuzzification"))
    w("# the paper's Table 2: rows are the error-rate sets NB..PB, columns the error sets NB..PB\n")
    w("rules = [\n")
    for row in (
        ["NB", "NB", "NS", "Z", "Z"],
        ["NB", "NB", "NS", "Z", "Z"],
        ["NS", "NS", "Z", "PS", "PS"],
        ["Z", "Z", "PS", "PB", "PB"],
        ["Z", "Z", "PS", "PB", "PB"],
    ):
        w("  [" + ", ".join(json.dumps(x) for x in row) + "],\n")
    w("]\n")
    for i, name in enumerate(names):
        eff = robot.joints[i].effort
        lim = f"{eff:.4g} N m" if math.isfinite(eff) else "no effort limit in the URDF"
        w(f"\n[[sfc.joints]]                        # joint {i + 1}: {name} ({lim})\n")
        w(
            _line(
                "error_partition",
                _vec(st.error_partition[i]),
                _error_rule(st, i, robot.joints[i].friction),
            )
        )
        w(
            _line(
                "rate_partition",
                _vec(st.rate_partition[i]),
                _rate_rule(st, i),
            )
        )
        w(_output(st, i))

    w("\n# ---- closed-loop simulation (sfc-verify simulate) ----\n")
    w("[controllers.pd_ff]                   # PD + feedforward, eq. (17)\n")
    for k, line in enumerate(textwrap.wrap(st.notes["pd"], 94)):
        w(f"# {'  ' if k else ''}{line}\n")
    for finding in st.findings:
        for k, line in enumerate(textwrap.wrap("FINDING: " + finding, 94)):
            w(f"# {'  ' if k else ''}{line}\n")
    w(_line("kp_N_m_per_rad", _vec(st.kp), "K_p (N m/rad), the rule above"))
    w(_line("kv_N_m_s_per_rad", _vec(st.kv), "K_v (N m s/rad), the rule above"))
    w("\n[controllers.sfc_ff]                  # SFC + feedforward: [sfc] plus the feedforward\n")
    w("\n[controllers.sfc_nn]                  # SFC + adaptive NN, eqs. (33)-(36)\n")
    w(_line("hidden_neurons", "20", "L, the paper's"))
    w(_line("activation", '"tanh"', "sigma, the paper's"))
    w(_line("gamma_per_s", "0.4", "gamma in r = dq~ + gamma tanh(q~) (1/s), the paper's"))
    w(_line("delta_N_m", _vec(st.delta), "Delta = 0.005 Y2 (the paper's 0.69 on 150 N m)"))
    w(_line("r_gain", "2.6", "R = 2.6 I, learning rate of V^, the paper's"))
    w(_line("f_gain", "2.2", "F = 2.2 I, learning rate of W^, the paper's"))
    w(_table("controllers.sfc_nn.pretrain", "initial NN weights (simulation/pretrain.py)"))
    w(_line("method", '"offline-fit"', "fit tau_d along the trajectory, then adapt on-line"))
    w(_line("seed", "0", "seed of the random initial V"))
    w(_line("samples", "500", "sample instants in [0, horizon_s]"))
    w(_line("horizon_s", _num(st.horizon_s), "s, the simulated horizon"))
    w(_line("iterations", "100", "Levenberg-Marquardt iterations"))
    w(_line("ridge", "1e-06", "Tikhonov weight of the least-squares start"))
    w(_line("solver", '"normal-equations"', 'LM by J^T J (BLAS): seconds; "minpack": minutes'))

    all_limits = bool(np.all(np.isfinite(sc.effort)))
    w("\n[plant]                               # the simulated arm = the URDF's (no deviation)\n")
    w(_line("coulomb_positive_N_m", _vec(st.coulomb), "F_c for dq > 0: the URDF's friction"))
    w(_line("coulomb_negative_N_m", _vec(st.coulomb), "|F_c| for dq < 0: the URDF's"))
    w(_line("viscous_N_m_s_per_rad", _vec(st.viscous), "F_v: the URDF's damping"))
    w(
        _line(
            "saturation",
            "true" if all_limits else "false",
            "clip tau to the URDF effort limits"
            if all_limits
            else "false: some joint has no effort limit",
        )
    )
    w(_line("mass_scale", _vec(np.ones(n)), "plant inertia / URDF (1 = no deviation)"))
    w(_line("disturbance_amplitude_N_m", _vec(np.zeros(n)), "eta_i = A_i sin(2 pi f_i t)"))
    w(_line("disturbance_frequency_hz", _vec(np.zeros(n)), "f_i"))

    w("\n[simulation]\n")
    w(_line("horizon_s", _num(st.horizon_s), "s"))
    if st.integrator == "ros2":
        w(_line("step_s", _num(st.step_s), f"s: {st.notes['step']}"))
        w(
            _line(
                "integrator",
                '"ros2"',
                "linearly implicit Rosenbrock (stiff arm: viscous friction on light links)",
            )
        )
    else:
        w(
            _line(
                "step_s",
                _num(st.step_s),
                f"s: <= 0.5 / {st.fastest_rate:.4g} 1/s (the closed loop's fastest rate), <= 1 ms",
            )
        )
        w(_line("integrator", '"rk4"', 'fixed-step RK4 ("dopri5" also available)'))
    w(_line("dynamics", '"compact"', 'RNEA in the kernels (O(n); "expanded": Christoffel)'))
    w(_line("angle_unit", '"rad"', "unit of q0, dq0_per_s and convergence_band"))
    w(_line("q0", _vec(st.q0), "rad: " + st.notes["q0"]))
    w(_line("dq0_per_s", _vec(np.zeros(n)), "rad/s: at rest"))
    w(_line("steady_from_s", _num(st.horizon_s / 2), "s: start of the steady-state window"))
    w(_line("controller_rate_hz", '"none"', "continuous controller (a rate in Hz: ZOH)"))
    w(_line("controller_float32", "false", "float32 controller arithmetic (needs a rate)"))
    w(_line("jit", '"auto"', "JIT-compile with the system C compiler when found"))
    w(_line("convergence_band", _vec(np.full(n, math.radians(1.0))), "rad (1 deg)"))

    w("\n# ---- stability analysis (sfc-verify check / report) ----\n")
    w("[analysis]\n")
    w(_line("rel_tol", "0.001", "requested relative gap of every certified enclosure"))
    w(
        _line(
            "budget_s",
            "600.0",
            "s: outer wall-clock stop per constant and method; max_boxes decides the enclosures",
        )
    )
    w(_line("simulate", "true", "the report includes the closed-loop simulation"))
    return "".join(out)


def _trajectory(st: Starter, kind: str, samples_file: str | None) -> str:
    tr = st.trajectory
    head = (
        f"\n[trajectory]                          # spanning <= {SPAN_SHARE:.0%} of the limits, "
        f"peak speed <= {SPEED_SHARE:.0%} of the velocity limit\n"
        f"# centre: {st.notes.get('centre', 'the middle of the position range')}\n"
    )
    out = [head, _line("kind", json.dumps(kind), "the trajectory family")]
    out.append(_line("angle_unit", '"rad"', "unit of the angles below"))
    if kind == "paper":
        out.append("# q_d = a + b (1 - e^{-d t^3}) + c (1 - e^{-d t^3}) sin(w t)\n")
        out.append(_line("a", _vec(tr.a), "rad: start"))
        out.append(_line("b", _vec(tr.b), "rad: offset reached"))
        out.append(_line("c", _vec(tr.c), "rad: oscillation amplitude"))
        out.append(_line("d", _vec(tr.d), "1/s^3: rise"))
        out.append(_line("w", _vec(tr.w), "rad/s: oscillation frequency"))
    elif kind == "fourier":
        out.append("# q_d = q0 + sum_k a_k sin(k w t) + b_k cos(k w t), at rest at t = 0\n")
        out.append(_line("w", _num(tr.w), "rad/s: the fundamental"))
        out.append(_line("q0", _vec(tr.q0), "rad: offsets"))
        out.append("a = " + _rows(tr.a) + "  # rad: sine coefficients, one row per joint\n")
        out.append("b = " + _rows(tr.b) + "  # rad: cosine coefficients, one row per joint\n")
    elif kind == "quintic":
        out.append("# rest-to-rest quintic segments through the waypoints\n")
        out.append(_line("times_s", _vec(tr.times), "s"))
        out.append("waypoints = " + _rows(tr.waypoints) + "  # rad: one row per time\n")
    else:
        out.append(_line("file", json.dumps(samples_file), "CSV: t (s), q per joint (rad)"))
    return "".join(out)
