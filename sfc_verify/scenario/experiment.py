"""The experiment sections ``[controllers]``, ``[plant]`` and ``[simulation]`` ->
:mod:`sfc_verify.simulation.spec` dataclasses (SI units and radians; degrees converted here, once).

Unknown keys, wrong types, non-finite numbers, negative steps and inconsistent combinations are
:class:`~sfc_verify.errors.InputError` naming the file and the key. Defaults are the paper's
(section 6), so an absent section means "as in the paper".
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from sfc_verify.errors import InputError
from sfc_verify.scenario.fields import (
    ANGLE_UNITS,
    boolean,
    check_keys,
    choice,
    diag,
    integer,
    number,
    subtable,
)
from sfc_verify.simulation.spec import (
    ACTIVATIONS,
    DYNAMICS,
    INPUT_LAYOUTS,
    INTEGRATORS,
    PRETRAIN_METHODS,
    PRETRAIN_SOLVERS,
    ControllerSpec,
    PDFFGains,
    PlantSpec,
    PretrainSpec,
    SFCNNParams,
    SimulationSpec,
)

#: Largest number of integration steps a scenario may ask for (the paper's run is 40 000); beyond it
#: the stored trajectories would not fit in memory.
MAX_STEPS = 10**8
#: Default divergence bound on |q~_i| (deg): a tracking error of a whole revolution.
DIVERGENCE_BOUND_DEG = 360.0
#: Largest number of hidden neurons L (the paper uses 20); the NN weights are dense L x (3n + 1)
#: matrices.
MAX_HIDDEN = 10**5
#: Largest number of Levenberg-Marquardt pre-training iterations (default 100): SciPy's MINPACK
#: counts function evaluations in a C int, and each costs a pass over the samples.
MAX_PRETRAIN_ITERATIONS = 10**6


def parse_controllers(table: dict, n: int, source: Path) -> ControllerSpec:
    """``[controllers]`` with sub-tables ``pd_ff``, ``sfc_ff`` (no parameters of its own),
    ``sfc_nn``."""
    table = subtable(table, source, "controllers")
    check_keys(table, {"pd_ff", "sfc_ff", "sfc_nn", "sfc_output_scale"}, source, "controllers")
    pd = subtable(table.get("pd_ff"), source, "controllers.pd_ff")
    w = "controllers.pd_ff"
    check_keys(
        pd,
        {"kp_N_m_per_rad", "kv_N_m_s_per_rad"},
        source,
        w,
        {"kp_N_m_per_rad", "kv_N_m_s_per_rad"},
    )
    kp = diag(pd["kp_N_m_per_rad"], n, source, f"{w}.kp_N_m_per_rad", positive=True)
    kv = diag(pd["kv_N_m_s_per_rad"], n, source, f"{w}.kv_N_m_s_per_rad", positive=True)
    check_keys(
        subtable(table.get("sfc_ff"), source, "controllers.sfc_ff"),
        set(),
        source,
        "controllers.sfc_ff",
    )
    nn = subtable(table.get("sfc_nn"), source, "controllers.sfc_nn")
    w = "controllers.sfc_nn"
    check_keys(
        nn,
        {
            "hidden_neurons",
            "activation",
            "input_layout",
            "gamma_per_s",
            "delta_N_m",
            "r_gain",
            "f_gain",
            "pretrain",
        },
        source,
        w,
        {"hidden_neurons", "gamma_per_s", "delta_N_m", "r_gain", "f_gain"},
    )
    pre = subtable(nn.get("pretrain"), source, f"{w}.pretrain")
    wp = f"{w}.pretrain"
    check_keys(
        pre, {"method", "seed", "samples", "horizon_s", "iterations", "ridge", "solver"}, source, wp
    )
    d = PretrainSpec()
    pretrain = PretrainSpec(
        method=choice(pre.get("method", d.method), PRETRAIN_METHODS, source, f"{wp}.method"),
        seed=integer(pre.get("seed", d.seed), source, f"{wp}.seed", 0, 2**63 - 1),
        samples=integer(pre.get("samples", d.samples), source, f"{wp}.samples", 10, MAX_STEPS),
        horizon_s=number(
            pre.get("horizon_s", d.horizon_s), source, f"{wp}.horizon_s", positive=True
        ),
        iterations=integer(
            pre.get("iterations", d.iterations),
            source,
            f"{wp}.iterations",
            0,
            MAX_PRETRAIN_ITERATIONS,
        ),
        ridge=number(pre.get("ridge", d.ridge), source, f"{wp}.ridge", nonneg=True),
        solver=choice(pre.get("solver", d.solver), PRETRAIN_SOLVERS, source, f"{wp}.solver"),
    )
    hidden = integer(nn["hidden_neurons"], source, f"{w}.hidden_neurons", 1, MAX_HIDDEN)
    sfc_nn = SFCNNParams(
        hidden=hidden,
        activation=choice(nn.get("activation", "tanh"), ACTIVATIONS, source, f"{w}.activation"),
        gamma=number(nn["gamma_per_s"], source, f"{w}.gamma_per_s", positive=True),
        delta=diag(nn["delta_N_m"], n, source, f"{w}.delta_N_m", nonneg=True),
        r_gain=_rates(nn["r_gain"], 3 * n + 1, "NN input", source, f"{w}.r_gain"),
        f_gain=_rates(nn["f_gain"], hidden, "hidden neuron", source, f"{w}.f_gain"),
        pretrain=pretrain,
        input_layout=choice(
            nn.get("input_layout", "bias_last"), INPUT_LAYOUTS, source, f"{w}.input_layout"
        ),
    )
    scale = diag(
        table.get("sfc_output_scale", 1.0), n, source, "controllers.sfc_output_scale", positive=True
    )
    return ControllerSpec(pd_ff=PDFFGains(kp, kv), sfc_nn=sfc_nn, sfc_output_scale=scale)


def _rates(value: object, count: int, what: str, source: Path, key: str) -> np.ndarray:
    """A learning rate: one number (the same on every entry) or a list of ``count`` numbers (one
    per {what}), all >= 0."""
    if isinstance(value, list):
        if len(value) != count:
            raise InputError(
                source,
                key,
                f"expected one number or {count} values (one per {what}), got {len(value)}",
            )
        return np.array(
            [number(v, source, f"{key}[{i}]", nonneg=True) for i, v in enumerate(value)]
        )
    return np.full(count, number(value, source, key, nonneg=True))


def parse_plant(
    table: dict,
    n: int,
    urdf_viscous: np.ndarray,
    urdf_coulomb: np.ndarray,
    urdf_effort: np.ndarray,
    source: Path,
) -> PlantSpec:
    """``[plant]``; absent keys fall back to the URDF (friction, limits) or to no deviation."""
    table = subtable(table, source, "plant")
    w = "plant"
    check_keys(
        table,
        {
            "coulomb_positive_N_m",
            "coulomb_negative_N_m",
            "viscous_N_m_s_per_rad",
            "saturation",
            "mass_scale",
            "disturbance_amplitude_N_m",
            "disturbance_frequency_hz",
        },
        source,
        w,
    )
    zeros = np.zeros(n)
    effort = np.asarray(urdf_effort, dtype=float)
    saturation = boolean(table.get("saturation", True), source, f"{w}.saturation")
    if saturation and not np.all(np.isfinite(effort)):
        missing = ", ".join(str(i + 1) for i in np.nonzero(~np.isfinite(effort))[0])
        raise InputError(
            source,
            f"{w}.saturation",
            f"saturation is on (the default) but joint(s) {missing} have no effort limit (none, or "
            "the placeholder 0, in the URDF): give [robot.joints.NAME] effort_N_m, or set "
            "plant.saturation = false",
        )
    return PlantSpec(
        coulomb_positive=diag(
            table.get("coulomb_positive_N_m", list(urdf_coulomb)),
            n,
            source,
            f"{w}.coulomb_positive_N_m",
            nonneg=True,
        ),
        coulomb_negative=diag(
            table.get("coulomb_negative_N_m", list(urdf_coulomb)),
            n,
            source,
            f"{w}.coulomb_negative_N_m",
            nonneg=True,
        ),
        viscous=diag(
            table.get("viscous_N_m_s_per_rad", list(urdf_viscous)),
            n,
            source,
            f"{w}.viscous_N_m_s_per_rad",
            nonneg=True,
        ),
        saturation=saturation,
        effort_limit=effort,
        mass_scale=diag(table.get("mass_scale", 1.0), n, source, f"{w}.mass_scale", positive=True),
        disturbance_amplitude=diag(
            table.get("disturbance_amplitude_N_m", list(zeros)),
            n,
            source,
            f"{w}.disturbance_amplitude_N_m",
        ),
        disturbance_frequency=diag(
            table.get("disturbance_frequency_hz", list(zeros)),
            n,
            source,
            f"{w}.disturbance_frequency_hz",
            nonneg=True,
        ),
    )


def parse_simulation(table: dict, n: int, source: Path) -> SimulationSpec:
    """``[simulation]``; see :class:`SimulationSpec` for meanings and defaults."""
    table = subtable(table, source, "simulation")
    w = "simulation"
    check_keys(
        table,
        {
            "horizon_s",
            "step_s",
            "integrator",
            "angle_unit",
            "q0",
            "dq0_per_s",
            "steady_from_s",
            "controller_rate_hz",
            "controller_float32",
            "jit",
            "convergence_band",
            "divergence_bound",
            "dynamics",
        },
        source,
        w,
        {"horizon_s", "step_s"},
    )
    horizon = number(table["horizon_s"], source, f"{w}.horizon_s", positive=True)
    step = number(table["step_s"], source, f"{w}.step_s", positive=True)
    steps = horizon / step
    if abs(steps - round(steps)) > 1e-6 * max(1.0, steps):
        raise InputError(
            source,
            f"{w}.step_s",
            f"horizon_s = {horizon:g} is not a whole number of steps of {step:g} s",
        )
    if round(steps) < 2:
        raise InputError(source, f"{w}.step_s", "the horizon must hold at least two steps")
    if round(steps) > MAX_STEPS:
        raise InputError(
            source,
            f"{w}.step_s",
            f"horizon_s / step_s = {steps:.3g} steps; at most {MAX_STEPS:.0e} "
            "are simulated (every step is stored)",
        )
    s = ANGLE_UNITS[choice(table.get("angle_unit", "deg"), ANGLE_UNITS, source, f"{w}.angle_unit")]
    steady = number(table.get("steady_from_s", 5.0), source, f"{w}.steady_from_s", nonneg=True)
    if not steady < horizon:
        raise InputError(source, f"{w}.steady_from_s", f"must be < horizon_s = {horizon:g}")
    rate_raw = table.get("controller_rate_hz", "none")
    rate: float | None
    if isinstance(rate_raw, str) and rate_raw != "none":
        raise InputError(
            source,
            f"{w}.controller_rate_hz",
            f"expected a rate in Hz or 'none' (a continuous controller), got {rate_raw!r}",
        )
    if rate_raw == "none":
        rate = None
    else:
        rate = number(rate_raw, source, f"{w}.controller_rate_hz", positive=True)
        ratio = 1.0 / (rate * step)
        if abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
            raise InputError(
                source,
                f"{w}.controller_rate_hz",
                f"the controller period 1/{rate:g} s must be a whole number of steps of {step:g} s",
            )
        periods = horizon * rate
        if abs(periods - round(periods)) > 1e-6 * max(1.0, periods):
            raise InputError(
                source,
                f"{w}.controller_rate_hz",
                "horizon_s must be a whole number of controller periods",
            )
    f32 = boolean(table.get("controller_float32", False), source, f"{w}.controller_float32")
    if f32 and rate is None:
        raise InputError(
            source,
            f"{w}.controller_float32",
            "float32 controller arithmetic needs a discrete controller (set controller_rate_hz)",
        )
    band = (
        diag(table.get("convergence_band", 1.0), n, source, f"{w}.convergence_band", positive=True)
        * s
    )
    bound = (
        diag(
            table.get("divergence_bound", DIVERGENCE_BOUND_DEG * math.pi / 180.0 / s),
            n,
            source,
            f"{w}.divergence_bound",
            positive=True,
        )
        * s
    )
    if np.any(bound <= band):
        raise InputError(
            source, f"{w}.divergence_bound", "must exceed the convergence band on every joint"
        )
    integrator = choice(table.get("integrator", "dopri5"), INTEGRATORS, source, f"{w}.integrator")
    if integrator == "ros2" and rate is not None:
        raise InputError(
            source,
            f"{w}.integrator",
            "ros2 integrates a continuous controller only (set controller_rate_hz = 'none', or "
            "use rk4 / dopri5 for a sampled one)",
        )
    return SimulationSpec(
        horizon_s=horizon,
        step_s=step,
        integrator=integrator,
        q0=diag(table.get("q0", 0.0), n, source, f"{w}.q0") * s,
        dq0=diag(table.get("dq0_per_s", 0.0), n, source, f"{w}.dq0_per_s") * s,
        steady_from_s=steady,
        controller_rate_hz=rate,
        controller_float32=f32,
        jit=choice(table.get("jit", "auto"), ("auto", "on", "off"), source, f"{w}.jit"),
        convergence_band=band,
        divergence_bound=bound,
        dynamics=choice(table.get("dynamics", "expanded"), DYNAMICS, source, f"{w}.dynamics"),
    )
