"""What the simulator runs: controller gains, the plant, the integration settings (typed data).

Frozen dataclasses in SI units and radians; the scenario sections ``[controllers]``, ``[plant]`` and
``[simulation]`` are parsed into them by :mod:`sfc_verify.scenario.experiment`. Defaults are the
paper's (section 6); every default is documented on its field.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: The three controllers of the paper's comparison: PD+FF (17), SFC+FF (ref. [10]), SFC+ANN (33).
CONTROLLERS = ("pd-ff", "sfc-ff", "sfc-nn")
#: "ros2": the linearly implicit Rosenbrock W-method for stiff arms (simulation.rosenbrock)
INTEGRATORS = ("rk4", "dopri5", "ros2")
#: Hidden-layer activations: "tanh" (the paper, section 6.4) and "mexican_hat",
#: sigma(x) = (1 - x^2) exp(-x^2 / 2) (the authors' Simulink model).
ACTIVATIONS = ("tanh", "mexican_hat")
#: Order of the NN input x_d: "bias_last" [q_d; dq_d; ddq_d; 1] (eq. 34) or "bias_first"
#: [1; q_d; dq_d; ddq_d] (the authors' Simulink model).
INPUT_LAYOUTS = ("bias_last", "bias_first")
PRETRAIN_METHODS = ("offline-fit", "none")
DYNAMICS = ("expanded", "compact")
#: Levenberg-Marquardt implementations of the pre-training fit: "minpack" (SciPy's least_squares,
#: method "lm": QR of the m x p Jacobian per iteration, 1.5 s per iteration for 7 joints) and
#: "normal-equations" (J^T J by BLAS and a Cholesky solve, :func:`pretrain.lm_normal`).
PRETRAIN_SOLVERS = ("minpack", "normal-equations")


@dataclass(frozen=True)
class PDFFGains:
    """PD + feedforward, eq. (17): tau = K_p q~ + K_v dq~ + tau_d(x_d)."""

    kp: np.ndarray  #: K_p diagonal (N m/rad); paper diag(225, 10)
    kv: np.ndarray  #: K_v diagonal (N m s/rad); paper diag(70, 4)


@dataclass(frozen=True)
class PretrainSpec:
    """How the initial NN weights are obtained (the paper's are unpublished, see
    :mod:`sfc_verify.simulation.pretrain`)."""

    method: str = "offline-fit"  #: "offline-fit" (fit of tau_d along the trajectory) or "none"
    seed: int = 0  #: seed of the random initial input weights
    samples: int = 500  #: sample instants in [0, horizon_s] (uniform grid)
    horizon_s: float = 10.0  #: time window of the fit (s)
    iterations: int = 100  #: Levenberg-Marquardt iterations on (V, W) after the least-squares start
    ridge: float = 1e-6  #: Tikhonov weight of the linear least-squares start for W
    solver: str = "minpack"  #: one of PRETRAIN_SOLVERS (the paper's scenarios: minpack)


@dataclass(frozen=True)
class SFCNNParams:
    """SFC + adaptive NN, eqs. (33)-(36)."""

    hidden: int  #: L, neurons; paper 20
    activation: str  #: sigma, one of ACTIVATIONS; paper tanh
    gamma: float  #: gamma in r = dq~ + gamma tanh(q~) (1/s); paper 0.4
    delta: np.ndarray  #: Delta diagonal (N m); paper 0.69
    #: R = diag(r_gain), one learning rate of V per NN input (3n + 1 entries, in the order of
    #: ``input_layout``); paper 2.6 on every input
    r_gain: np.ndarray
    f_gain: np.ndarray  #: F = diag(f_gain), one learning rate of W per neuron (L); paper 2.2
    pretrain: PretrainSpec
    input_layout: str = "bias_last"  #: one of INPUT_LAYOUTS; paper bias last (eq. 34)


@dataclass(frozen=True)
class ControllerSpec:
    """Parameters of the controllers; SFC+FF has none besides the fuzzy controller ([sfc])."""

    pd_ff: PDFFGains
    sfc_nn: SFCNNParams
    #: per-joint factor on the fuzzy output Phi in SFC+FF and SFC+ANN (1 = the [sfc] section)
    sfc_output_scale: np.ndarray | None = None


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
        """The numeric plant parameters passed to the compiled simulation, in the order of
        :data:`sfc_verify.simulation.loop.PLANT_PARAMS`."""
        return np.concatenate(
            [
                self.coulomb_positive,
                self.coulomb_negative,
                self.viscous,
                self.mass_scale,
                self.disturbance_amplitude,
                self.disturbance_frequency,
                self.effort_limit,
            ]
        )


@dataclass(frozen=True)
class SimulationSpec:
    horizon_s: float  #: simulated time (s); paper 10
    step_s: float  #: fixed integration step (s); paper 0.25 ms
    integrator: str  #: "dopri5" (paper), "rk4" or "ros2" (linearly implicit, stiff arms)
    q0: np.ndarray  #: initial joint angles (rad); paper 0
    dq0: np.ndarray  #: initial joint velocities (rad/s); paper 0
    steady_from_s: float  #: start of the steady-state window (s); paper 5
    controller_rate_hz: (
        float | None
    )  #: None: continuous controller; else ZOH at this rate (paper's rig: 400)
    controller_float32: bool  #: emulate float32 controller arithmetic (discrete mode only)
    jit: str  #: "auto" (JIT when a C compiler is found), "on", "off"
    convergence_band: np.ndarray  #: |q~_i| band for the convergence verdict (rad)
    #: a run whose |q~_i| exceeds this (rad), or whose state is not finite, is "diverged"
    divergence_bound: np.ndarray | None = None
    #: the arm's dynamics in the kernels: "expanded" (Christoffel symbols, one model per body: the
    #: paper's scenarios, bit for bit) or "compact" (scaled RNEA, O(n): what init writes); ROS2
    #: always uses "compact"
    dynamics: str = "expanded"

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

    controllers: ControllerSpec
    plant: PlantSpec
    simulation: SimulationSpec
