"""Metrics of one simulated run: RMS errors, torques, saturation, finite-horizon convergence, the
empirical k_omega of eq. (52). Degrees for errors, N m for torques, s for times."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sfc_verify.jsonout import JsonRecord, omit_if_none
from sfc_verify.simulation.setup import Setup
from sfc_verify.simulation.spec import SimulationSpec


@dataclass
class Run:
    """Signals of one simulated controller (SI units, rad); arrays are (n, samples)."""

    controller: str
    t: np.ndarray  #: log times (s), every step
    e: np.ndarray  #: q~ (rad)
    de: np.ndarray  #: dq~ (rad/s)
    tau_cmd: np.ndarray  #: commanded torque (N m)
    tau: np.ndarray  #: applied torque after saturation (N m)
    t_slow: np.ndarray  #: times of the slow log (s)
    omega_nn: np.ndarray  #: omega(t) of eq. (52) at t_slow (N m), zeros unless sfc-nn
    omega_total: np.ndarray  #: omega_nn + plant Coulomb friction - eta at t_slow (N m)
    norm_V: np.ndarray  #: |V^|_F at t_slow
    norm_W: np.ndarray  #: |W^|_F at t_slow
    x_final: np.ndarray
    wall_time_s: float


def rms(x: np.ndarray, mask: np.ndarray | None = None) -> list[float]:
    x = x if mask is None else x[:, mask]
    return np.sqrt(np.mean(x**2, axis=1)).tolist()


@dataclass(frozen=True)
class RMS(JsonRecord):
    """RMS of q~ per joint (deg) over the whole run and over the steady-state window."""

    total: list[float]
    steady: list[float]


@dataclass(frozen=True)
class JointConvergence(JsonRecord):
    """Finite-horizon convergence of one joint (empirical)."""

    band_deg: float  #: |q~_i| band (deg)
    stays_in_band_from_s: float | None  #: from when on |q~_i| stays in the band (None: never)
    converged: bool  #: in the band from some t* <= steady_from_s on
    rms_last_second_over_rms_first_steady_second: float
    verdict: str  #: in words


@dataclass(frozen=True)
class WeightsConvergence(JsonRecord):
    """Whether the SFC+ANN weight norms settle (empirical)."""

    finite: bool
    relative_drift_per_s_last_20pct: dict[str, float]  #: "V", "W" -> 1/s
    settled: bool
    definition: str


@dataclass(frozen=True)
class Convergence(JsonRecord):
    joints: list[JointConvergence]
    converged: bool  #: every joint converged
    definition: str
    weights: WeightsConvergence | None = omit_if_none(default=None)  #: SFC+ANN only


@dataclass(frozen=True)
class WeightNorms(JsonRecord):
    """|V^|_F and |W^|_F over the run (at most ~200 samples) and their summary values."""

    t_s: list[float]
    V_fro: list[float]
    W_fro: list[float]
    V_initial: float
    V_final: float
    W_initial: float
    W_final: float
    V_max: float
    W_max: float


@dataclass(frozen=True)
class RMSSpread(JsonRecord):
    """Range of the RMS figures (deg) over runs with slightly shifted initial conditions."""

    perturbation: str
    runs: int
    total_min: list[float]
    total_max: list[float]
    steady_min: list[float]
    steady_max: list[float]


@dataclass(frozen=True)
class ControllerMetrics(JsonRecord):
    """Per-joint metrics of one controller (degrees for errors, N m for torques, s for times)."""

    rms_deg: RMS
    max_abs_error_steady_deg: list[float]
    max_abs_tau_N_m: list[float]  #: applied (after saturation)
    max_abs_tau_commanded_N_m: list[float]
    saturation_time_s: list[float]
    convergence: Convergence
    wall_time_s: float
    weight_norms: WeightNorms | None = omit_if_none(default=None)  #: SFC+ANN only
    rms_deg_spread: RMSSpread | None = omit_if_none(
        default=None
    )  #: when sensitivity runs were made


@dataclass(frozen=True)
class KOmega(JsonRecord):
    """Empirical (simulation, NOT a bound) estimate of k_omega of eq. (52), N m."""

    definition: str
    samples: int
    sample_period_s: float
    nn_only_N_m: float
    nn_only_steady_N_m: float
    with_friction_N_m: float
    with_friction_steady_N_m: float
    per_joint_nn_only_N_m: list[float]
    per_joint_with_friction_N_m: list[float]
    lambda_min_delta_N_m: float
    delta_dominates_nn_only: bool
    delta_dominates_with_friction: bool


def convergence(run: Run, sim: SimulationSpec) -> Convergence:
    """Finite-horizon convergence check (empirical): does |q~_i| enter the band and stay there, and
    do the weight norms stop growing? Reported, not assumed; a finite run cannot show asymptotic
    limits."""
    band = sim.convergence_band
    joints = []
    for i in range(run.e.shape[0]):
        out = np.abs(run.e[i]) > band[i]
        enter: float | None
        if not out.any():
            enter = 0.0
        elif out[-1]:
            enter = None
        else:
            enter = float(run.t[np.nonzero(out)[0][-1] + 1])
        st = run.t >= sim.steady_from_s
        last = run.t >= sim.horizon_s - 1.0
        first = st & (run.t < sim.steady_from_s + 1.0)
        trend = float(
            np.sqrt(np.mean(run.e[i, last] ** 2))
            / max(np.sqrt(np.mean(run.e[i, first] ** 2)), 1e-300)
        )
        if enter is not None and enter <= sim.steady_from_s:
            verdict = f"in band from {enter:.3f} s (before the steady window)"
        elif enter is not None:
            verdict = f"in band only from {enter:.3f} s (after the steady window starts)"
        else:
            verdict = "not in band at the end of the run"
        joints.append(
            JointConvergence(
                band_deg=math.degrees(band[i]),
                stays_in_band_from_s=enter,
                converged=enter is not None and enter <= sim.steady_from_s,
                rms_last_second_over_rms_first_steady_second=trend,
                verdict=verdict,
            )
        )
    weights = None
    if run.controller == "sfc-nn":
        finite = bool(np.all(np.isfinite(run.x_final)))
        k = max(1, int(round(len(run.t_slow) * 0.2)))
        drift = {}
        for name, v in (("V", run.norm_V), ("W", run.norm_W)):
            span = run.t_slow[-1] - run.t_slow[-k]
            drift[name] = float(abs(v[-1] - v[-k]) / max(abs(v[-1]), 1e-300) / max(span, 1e-300))
        weights = WeightsConvergence(
            finite=finite,
            relative_drift_per_s_last_20pct=drift,
            settled=finite and max(drift.values()) < 0.01,
            definition="settled: relative change of |V^|_F and |W^|_F over the last 20 % of "
            "the run below 1 %/s (finite horizon, empirical)",
        )
    return Convergence(
        joints=joints,
        converged=all(j.converged for j in joints),
        definition=(
            "converged: |q~_i(t)| <= band_i for every logged t >= some t* <= steady_from_s; "
            "finite-horizon, empirical"
        ),
        weights=weights,
    )


def metrics(run: Run, setup: Setup, sim: SimulationSpec) -> ControllerMetrics:
    """Per-joint metrics of one run."""
    pl = setup.experiment.plant
    st = run.t >= sim.steady_from_s
    h = sim.step_s
    sat = (
        (np.abs(run.tau_cmd) > pl.effort_limit[:, None])
        if pl.saturation
        else np.zeros_like(run.tau_cmd, bool)
    )
    norms = None
    if run.controller == "sfc-nn":
        every = max(1, len(run.t_slow) // 200)
        norms = WeightNorms(
            t_s=run.t_slow[::every].tolist(),
            V_fro=run.norm_V[::every].tolist(),
            W_fro=run.norm_W[::every].tolist(),
            V_initial=float(run.norm_V[0]),
            V_final=float(run.norm_V[-1]),
            W_initial=float(run.norm_W[0]),
            W_final=float(run.norm_W[-1]),
            V_max=float(run.norm_V.max()),
            W_max=float(run.norm_W.max()),
        )
    return ControllerMetrics(
        rms_deg=RMS(
            total=np.degrees(rms(run.e)).tolist(), steady=np.degrees(rms(run.e, st)).tolist()
        ),
        max_abs_error_steady_deg=np.degrees(np.max(np.abs(run.e[:, st]), axis=1)).tolist(),
        max_abs_tau_N_m=np.max(np.abs(run.tau), axis=1).tolist(),
        max_abs_tau_commanded_N_m=np.max(np.abs(run.tau_cmd), axis=1).tolist(),
        saturation_time_s=(sat.sum(axis=1) * h).tolist(),
        convergence=convergence(run, sim),
        wall_time_s=run.wall_time_s,
        weight_norms=norms,
    )


def k_omega_empirical(run: Run, setup: Setup, sim: SimulationSpec) -> KOmega:
    """Empirical (simulation, NOT a bound) estimate of k_omega of eq. (52).

    omega(t) is the residual of eq. (51) with the reference ("ideal") weights taken as the offline
    fit (V_ref, W_ref): omega = tau_d - W^T s^ - W~^T (s^ - s^' V^T x_d) - W^T s^' V~^T x_d,
    evaluated along the simulated run (tau_d of the plant). Since the proof uses r^T omega <= |r|_1
    |omega|_inf, the estimate is the sampled sup_t |omega(t)|_inf. "with_friction" adds the plant's
    Coulomb friction and minus eta (the paper folds Coulomb friction into the uncertainty that Delta
    sign(r) must dominate)."""
    st = run.t_slow >= sim.steady_from_s
    lam = float(np.min(setup.experiment.controllers.sfc_nn.delta))

    def sup(w: np.ndarray, mask: np.ndarray | None = None) -> float:
        w = w if mask is None else w[:, mask]
        return float(np.max(np.abs(w)))

    nn_only, with_friction = sup(run.omega_nn), sup(run.omega_total)
    return KOmega(
        definition=(
            "sampled sup over the run of |omega(t)|_inf, omega of eq. (52) with the offline-fit "
            "weights as the ideal weights; empirical, from simulation, not a bound"
        ),
        samples=int(len(run.t_slow)),
        sample_period_s=float(run.t_slow[1] - run.t_slow[0]),
        nn_only_N_m=nn_only,
        nn_only_steady_N_m=sup(run.omega_nn, st),
        with_friction_N_m=with_friction,
        with_friction_steady_N_m=sup(run.omega_total, st),
        per_joint_nn_only_N_m=np.max(np.abs(run.omega_nn), axis=1).tolist(),
        per_joint_with_friction_N_m=np.max(np.abs(run.omega_total), axis=1).tolist(),
        lambda_min_delta_N_m=lam,
        delta_dominates_nn_only=nn_only <= lam,
        delta_dominates_with_friction=with_friction <= lam,
    )
