"""The simulated experiment: scenario sections ``[controllers]``, ``[plant]`` and ``[simulation]``.

Parsed into frozen dataclasses, SI units and radians (degrees converted here, once). Unknown keys,
wrong types, non-finite numbers, negative steps and inconsistent combinations are
:class:`~sfc_verify.errors.InputError` naming the file and the key. Defaults are the paper's
(section 6), so an absent section means "as in the paper"; every default is documented on its field.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from sfc_verify.errors import InputError
from sfc_verify.scenario import ANGLE_UNITS, Scenario, check_keys, choice, number, vector

CONTROLLERS = ("pd-ff", "sfc-ff", "sfc-nn")
INTEGRATORS = ("rk4", "dopri5")
ACTIVATIONS = ("tanh",)
PRETRAIN_METHODS = ("offline-fit", "none")
#: Largest number of integration steps a scenario may ask for (the paper's run is 40 000); beyond it
#: the stored trajectories would not fit in memory.
MAX_STEPS = 10**8
#: Largest number of hidden neurons L (the paper uses 20); the NN weights are dense L x (3n + 1)
#: matrices.
MAX_HIDDEN = 10**5


@dataclass(frozen=True)
class PDFFGains:
    """PD + feedforward, eq. (17): tau = K_p q~ + K_v dq~ + tau_d(x_d)."""

    kp: np.ndarray  #: K_p diagonal (N m/rad); paper diag(225, 10)
    kv: np.ndarray  #: K_v diagonal (N m s/rad); paper diag(70, 4)


@dataclass(frozen=True)
class PretrainSpec:
    """How the initial NN weights are obtained (the paper's are unpublished, see :mod:`pretrain`)."""

    method: str = "offline-fit"  #: "offline-fit" (fit of tau_d along the trajectory) or "none"
    seed: int = 0  #: seed of the random initial input weights
    samples: int = 500  #: sample instants in [0, horizon_s] (uniform grid)
    horizon_s: float = 10.0  #: time window of the fit (s)
    iterations: int = 100  #: Levenberg-Marquardt iterations on (V, W) after the least-squares start
    ridge: float = 1e-6  #: Tikhonov weight of the linear least-squares start for W


@dataclass(frozen=True)
class SFCNNParams:
    """SFC + adaptive NN, eqs. (33)-(36)."""

    hidden: int  #: L, neurons; paper 20
    activation: str  #: sigma; paper tanh
    gamma: float  #: gamma in r = dq~ + gamma tanh(q~) (1/s); paper 0.4
    delta: np.ndarray  #: Delta diagonal (N m); paper 0.69
    r_gain: float  #: R = r_gain I (learning rate of V); paper 2.6
    f_gain: float  #: F = f_gain I (learning rate of W); paper 2.2
    pretrain: PretrainSpec


@dataclass(frozen=True)
class ControllerSpec:
    """Parameters of the controllers; SFC+FF has none besides the [sfc] section (fuzzy.py)."""

    pd_ff: PDFFGains
    sfc_nn: SFCNNParams


@dataclass(frozen=True)
class PlantSpec:
    """The simulated plant; it may differ from the model the controllers use (the URDF)."""

    coulomb_positive: np.ndarray  #: Coulomb torque for dq > 0 (N m, >= 0)
    coulomb_negative: np.ndarray  #: magnitude of the Coulomb torque for dq < 0 (N m, >= 0)
    viscous: np.ndarray  #: plant viscous friction F_v (N m s/rad)
    saturation: bool  #: clip tau to +-effort_limit
    effort_limit: np.ndarray  #: actuator limits (N m)
    mass_scale: np.ndarray  #: per-body scale of mass, first moment and inertia (1 = URDF)
    disturbance_amplitude: np.ndarray  #: eta_i(t) = A_i sin(2 pi f_i t) (N m)
    disturbance_frequency: np.ndarray  #: f_i (Hz)

    def vector(self) -> np.ndarray:
        """The numeric plant parameters p passed to the compiled simulation (see
        simulate.PLANT_PARAMS)."""
        return np.concatenate(
            [
                self.coulomb_positive,
                self.coulomb_negative,
                self.viscous,
                self.mass_scale,
                self.disturbance_amplitude,
                self.disturbance_frequency,
            ]
        )


@dataclass(frozen=True)
class SimulationSpec:
    horizon_s: float  #: simulated time (s); paper 10
    step_s: float  #: fixed integration step (s); paper 0.25 ms
    integrator: str  #: "dopri5" (paper) or "rk4"
    q0: np.ndarray  #: initial joint angles (rad); paper 0
    dq0: np.ndarray  #: initial joint velocities (rad/s); paper 0
    steady_from_s: float  #: start of the steady-state window (s); paper 5
    controller_rate_hz: (
        float | None
    )  #: None: continuous controller; else ZOH at this rate (paper's rig: 400)
    controller_float32: bool  #: emulate float32 controller arithmetic (discrete mode only)
    jit: str  #: "auto" (JIT when a C compiler is found), "on", "off"
    convergence_band: np.ndarray  #: |q~_i| band for the convergence verdict (rad)

    @property
    def steps(self) -> int:
        return int(round(self.horizon_s / self.step_s))

    @property
    def substeps(self) -> int:
        """Plant steps per controller period (1 when the controller is continuous)."""
        if self.controller_rate_hz is None:
            return 1
        return int(round(1.0 / (self.controller_rate_hz * self.step_s)))


@dataclass(frozen=True)
class Experiment:
    """Everything the simulator needs besides the robot and the fuzzy controller."""

    source: Path
    controllers: ControllerSpec
    plant: PlantSpec
    simulation: SimulationSpec
    raw: dict[str, Any] = field(repr=False, default_factory=dict)


def _table(value: Any, source: Path, key: str) -> dict:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise InputError(source, key, "must be a table")
    return value


def _diag(value: Any, n: int, source: Path, key: str, **kw) -> np.ndarray:
    """A per-joint list, or one number meaning the same value on every joint."""
    if isinstance(value, list):
        return vector(value, n, source, key, **kw)
    return np.full(n, number(value, source, key, **kw))


def _int(value: Any, source: Path, key: str, minimum: int, maximum: int | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise InputError(source, key, f"expected an integer, got {value!r}")
    if value < minimum:
        raise InputError(source, key, f"must be >= {minimum}, got {value}")
    if maximum is not None and value > maximum:
        raise InputError(source, key, f"must be <= {maximum}, got {value}")
    return value


def _bool(value: Any, source: Path, key: str) -> bool:
    if not isinstance(value, bool):
        raise InputError(source, key, f"expected true or false, got {value!r}")
    return value


def parse_controllers(table: dict, n: int, source: Path) -> ControllerSpec:
    """``[controllers]`` with sub-tables ``pd_ff``, ``sfc_ff`` (no parameters of its own),
    ``sfc_nn``."""
    table = _table(table, source, "controllers")
    check_keys(table, {"pd_ff", "sfc_ff", "sfc_nn"}, source, "controllers")
    pd = _table(table.get("pd_ff"), source, "controllers.pd_ff")
    w = "controllers.pd_ff"
    check_keys(
        pd,
        {"kp_N_m_per_rad", "kv_N_m_s_per_rad"},
        source,
        w,
        {"kp_N_m_per_rad", "kv_N_m_s_per_rad"},
    )
    kp = _diag(pd["kp_N_m_per_rad"], n, source, f"{w}.kp_N_m_per_rad", positive=True)
    kv = _diag(pd["kv_N_m_s_per_rad"], n, source, f"{w}.kv_N_m_s_per_rad", positive=True)
    check_keys(
        _table(table.get("sfc_ff"), source, "controllers.sfc_ff"),
        set(),
        source,
        "controllers.sfc_ff",
    )
    nn = _table(table.get("sfc_nn"), source, "controllers.sfc_nn")
    w = "controllers.sfc_nn"
    check_keys(
        nn,
        {
            "hidden_neurons",
            "activation",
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
    pre = _table(nn.get("pretrain"), source, f"{w}.pretrain")
    wp = f"{w}.pretrain"
    check_keys(pre, {"method", "seed", "samples", "horizon_s", "iterations", "ridge"}, source, wp)
    d = PretrainSpec()
    pretrain = PretrainSpec(
        method=choice(pre.get("method", d.method), PRETRAIN_METHODS, source, f"{wp}.method"),
        seed=_int(pre.get("seed", d.seed), source, f"{wp}.seed", 0, 2**63 - 1),
        samples=_int(pre.get("samples", d.samples), source, f"{wp}.samples", 10, MAX_STEPS),
        horizon_s=number(
            pre.get("horizon_s", d.horizon_s), source, f"{wp}.horizon_s", positive=True
        ),
        iterations=_int(pre.get("iterations", d.iterations), source, f"{wp}.iterations", 0),
        ridge=number(pre.get("ridge", d.ridge), source, f"{wp}.ridge", nonneg=True),
    )
    sfc_nn = SFCNNParams(
        hidden=_int(nn["hidden_neurons"], source, f"{w}.hidden_neurons", 1, MAX_HIDDEN),
        activation=choice(nn.get("activation", "tanh"), ACTIVATIONS, source, f"{w}.activation"),
        gamma=number(nn["gamma_per_s"], source, f"{w}.gamma_per_s", positive=True),
        delta=_diag(nn["delta_N_m"], n, source, f"{w}.delta_N_m", nonneg=True),
        r_gain=number(nn["r_gain"], source, f"{w}.r_gain", nonneg=True),
        f_gain=number(nn["f_gain"], source, f"{w}.f_gain", nonneg=True),
        pretrain=pretrain,
    )
    return ControllerSpec(pd_ff=PDFFGains(kp, kv), sfc_nn=sfc_nn)


def parse_plant(
    table: dict,
    n: int,
    urdf_viscous: np.ndarray,
    urdf_coulomb: np.ndarray,
    urdf_effort: np.ndarray,
    source: Path,
) -> PlantSpec:
    """``[plant]``; absent keys fall back to the URDF (friction, limits) or to no deviation."""
    table = _table(table, source, "plant")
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
    saturation = _bool(table.get("saturation", True), source, f"{w}.saturation")
    if saturation and not np.all(np.isfinite(effort)):
        raise InputError(
            source,
            f"{w}.saturation",
            "saturation is on but the URDF has no effort limit on a joint",
        )
    return PlantSpec(
        coulomb_positive=_diag(
            table.get("coulomb_positive_N_m", list(urdf_coulomb)),
            n,
            source,
            f"{w}.coulomb_positive_N_m",
            nonneg=True,
        ),
        coulomb_negative=_diag(
            table.get("coulomb_negative_N_m", list(urdf_coulomb)),
            n,
            source,
            f"{w}.coulomb_negative_N_m",
            nonneg=True,
        ),
        viscous=_diag(
            table.get("viscous_N_m_s_per_rad", list(urdf_viscous)),
            n,
            source,
            f"{w}.viscous_N_m_s_per_rad",
            nonneg=True,
        ),
        saturation=saturation,
        effort_limit=effort,
        mass_scale=_diag(table.get("mass_scale", 1.0), n, source, f"{w}.mass_scale", positive=True),
        disturbance_amplitude=_diag(
            table.get("disturbance_amplitude_N_m", list(zeros)),
            n,
            source,
            f"{w}.disturbance_amplitude_N_m",
        ),
        disturbance_frequency=_diag(
            table.get("disturbance_frequency_hz", list(zeros)),
            n,
            source,
            f"{w}.disturbance_frequency_hz",
            nonneg=True,
        ),
    )


def parse_simulation(table: dict, n: int, source: Path) -> SimulationSpec:
    """``[simulation]``; see :class:`SimulationSpec` for meanings and defaults."""
    table = _table(table, source, "simulation")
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
    f32 = _bool(table.get("controller_float32", False), source, f"{w}.controller_float32")
    if f32 and rate is None:
        raise InputError(
            source,
            f"{w}.controller_float32",
            "float32 controller arithmetic needs a discrete controller (set controller_rate_hz)",
        )
    band = (
        _diag(table.get("convergence_band", 1.0), n, source, f"{w}.convergence_band", positive=True)
        * s
    )
    return SimulationSpec(
        horizon_s=horizon,
        step_s=step,
        integrator=choice(
            table.get("integrator", "dopri5"), INTEGRATORS, source, f"{w}.integrator"
        ),
        q0=_diag(table.get("q0", 0.0), n, source, f"{w}.q0") * s,
        dq0=_diag(table.get("dq0_per_s", 0.0), n, source, f"{w}.dq0_per_s") * s,
        steady_from_s=steady,
        controller_rate_hz=rate,
        controller_float32=f32,
        jit=choice(table.get("jit", "auto"), ("auto", "on", "off"), source, f"{w}.jit"),
        convergence_band=band,
    )


def load_experiment(scenario: Scenario, robot) -> Experiment:
    """Parse the three sections of ``scenario`` for ``robot`` (a RobotModel)."""
    n = robot.n
    src = scenario.path
    return Experiment(
        source=src,
        controllers=parse_controllers(scenario.raw.get("controllers", {}), n, src),
        plant=parse_plant(
            scenario.raw.get("plant", {}), n, robot.viscous, robot.coulomb, robot.effort_limit, src
        ),
        simulation=parse_simulation(scenario.raw.get("simulation", {}), n, src),
        raw={k: scenario.raw.get(k, {}) for k in ("controllers", "plant", "simulation")},
    )


def deg(x: np.ndarray | float) -> np.ndarray | float:
    """rad -> degrees."""
    return np.asarray(x) * (180.0 / math.pi)
