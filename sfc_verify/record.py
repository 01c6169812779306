"""The typed record of one verification (schema ``sfc-verify/report/1``).

One :class:`Record` feeds every output: ``check --json`` and the report's JSON are its
:meth:`~sfc_verify.jsonout.JsonRecord.to_dict`, and the Markdown and LaTeX are rendered from its
attributes (:mod:`sfc_verify.report`), so the formats cannot disagree. Stage results keep their own
types (:class:`~sfc_verify.bounds.robot_constants.RobotConstants`,
:class:`~sfc_verify.stability.conditions.Condition`, ...); the classes here only add what the
pipeline assembles (inputs as resolved, provenance, the what-if list, the Delta check).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from sfc_verify.bounds.result import BoundResult
from sfc_verify.bounds.robot_constants import RobotConstants
from sfc_verify.certificate.result import CertificateResult
from sfc_verify.fuzzy.constants import SpecConstants
from sfc_verify.fuzzy.guidelines import GuidelineReport
from sfc_verify.fuzzy.spec import SFCSpec
from sfc_verify.jsonout import JsonRecord, omit_if_none
from sfc_verify.robot.model import RobotModel
from sfc_verify.scenario.load import LoadedScenario
from sfc_verify.simulation.run import SimulationResult
from sfc_verify.stability.conditions import Condition, GammaSet, Quantity, Verdict
from sfc_verify.stability.inputs import RobustFailures
from sfc_verify.stability.pdff import Baseline
from sfc_verify.stability.whatif import TradeoffRow, WhatIf

SCHEMA = "sfc-verify/report/1"
#: The two variants of the robot constants: the book's element-wise formulas and the tight suprema.
VARIANTS = ("book", "tight")


# -- the scenario as resolved (SI units, rad) -----------------------------------------------------


@dataclass(frozen=True)
class ResolvedTrajectory(JsonRecord):
    """``kind = "paper"``."""

    kind: str
    a_rad: list[float]
    b_rad: list[float]
    c_rad: list[float]
    d_per_s3: list[float]
    w_rad_s: list[float]
    slow_down: float


@dataclass(frozen=True)
class ResolvedFourier(JsonRecord):
    """``kind = "fourier"``: q0 + sum_k a_k sin(k w t) + b_k cos(k w t) per joint."""

    kind: str
    q0_rad: list[float]
    a_rad: list[list[float]]
    b_rad: list[list[float]]
    w_rad_s: float
    slow_down: float


@dataclass(frozen=True)
class ResolvedQuintic(JsonRecord):
    """``kind = "quintic"``: rest-to-rest quintics through the waypoints."""

    kind: str
    times_s: list[float]
    waypoints_rad: list[list[float]]
    slow_down: float


@dataclass(frozen=True)
class ResolvedSamples(JsonRecord):
    """``kind = "samples"``: a spline through the samples of a CSV file."""

    kind: str
    file: str
    samples: int
    t_range_s: list[float]
    interpolation: str
    samples_sha256: str
    slow_down: float


AnyResolvedTrajectory = ResolvedTrajectory | ResolvedFourier | ResolvedQuintic | ResolvedSamples
RESOLVED_TRAJECTORIES: dict[str, type] = {
    "paper": ResolvedTrajectory,
    "fourier": ResolvedFourier,
    "quintic": ResolvedQuintic,
    "samples": ResolvedSamples,
}


@dataclass(frozen=True)
class ResolvedSFCJoint(JsonRecord):
    """The five-set partition form of one joint (None when given as explicit sets)."""

    P1_rad: list[float] | None
    P2_rad_s: list[float] | None
    Y_N_m: list[float] | None


@dataclass(frozen=True)
class PDFFGainsRecord(JsonRecord):
    kp_N_m_per_rad: list[float]
    kv_N_m_s_per_rad: list[float]


@dataclass(frozen=True)
class SFCNNRecord(JsonRecord):
    gamma_per_s: float
    delta_N_m: list[float]
    r_gain: float | list[float]  #: one number when every NN input has the same rate
    f_gain: float | list[float]  #: one number when every neuron has the same rate
    hidden: int
    activation: str


@dataclass(frozen=True)
class GainsRecord(JsonRecord):
    pd_ff: PDFFGainsRecord
    sfc_nn: SFCNNRecord


@dataclass(frozen=True)
class FrictionRecord(JsonRecord):
    viscous_N_m_s_per_rad: list[float]  #: the URDF's (used by the conditions)
    coulomb_positive_N_m: list[float]  #: the simulated plant's
    coulomb_negative_N_m: list[float]


@dataclass(frozen=True)
class Resolved(JsonRecord):
    urdf: str
    trajectory: AnyResolvedTrajectory
    sfc: list[ResolvedSFCJoint]
    gains: GainsRecord
    friction: FrictionRecord


@dataclass(frozen=True)
class ScenarioInfo(JsonRecord):
    name: str
    description: str
    path: str  #: ``bundled:NAME`` for a bundled file
    sha256: str
    resolved: Resolved


# -- the arm (the ``sfc-verify model --json`` record) ---------------------------------------------


@dataclass(frozen=True)
class LockedJointInfo(JsonRecord):
    name: str
    type: str
    value: float  #: rad, or m for a prismatic joint
    unit: str
    reason: str  #: "lock" (asked for) or "tip" (off the chain to the tip)


@dataclass(frozen=True)
class WarningInfo(JsonRecord):
    """One warning (:class:`sfc_verify.warn.InputWarning`)."""

    code: str
    source: str
    element: str
    message: str


@dataclass(frozen=True)
class JointInfo(JsonRecord):
    name: str
    type: str
    body_mass_kg: float  #: the joint's body: its child link and what is fixed or locked to it
    moved_mass_kg: float  #: everything the joint moves: its body and every body beyond it
    viscous_N_m_s_per_rad: float
    coulomb_N_m: float
    effort_limit_N_m: float | str  #: "inf" when the URDF gives none
    velocity_limit_rad_s: float | str
    position_limits_rad: list[float] | None


@dataclass(frozen=True)
class ArmInfo(JsonRecord):
    schema: str
    urdf: str
    urdf_sha256: str
    robot: str
    dof: int
    gravity_m_s2: list[float]
    tip: str | None  #: the link that ends the arm (``tip``), or None
    locked: list[LockedJointInfo]  #: joints held at a value and removed from q
    joints: list[JointInfo]
    q_rad: list[float]
    M_kg_m2: list[list[float]]
    g_N_m: list[float]
    warnings: list[WarningInfo]  #: what the URDF intake found legal but suspicious

    @classmethod
    def from_summary(cls, summary: dict[str, Any], urdf: str) -> ArmInfo:
        """From :meth:`RobotModel.summary` (a key it adds or drops is a TypeError here, on
        purpose: the record's type must follow)."""
        d: dict[str, Any] = dict(summary, urdf=urdf)
        d["joints"] = [JointInfo(**j) for j in summary["joints"]]
        d["locked"] = [LockedJointInfo(**j) for j in summary["locked"]]
        d["warnings"] = [WarningInfo(**w) for w in summary["warnings"]]
        return cls(**d)


# -- what the pipeline assembles ------------------------------------------------------------------


@dataclass(frozen=True)
class SFCRecord(JsonRecord):
    sectorial: bool
    guidelines: GuidelineReport
    constants: SpecConstants


@dataclass(frozen=True)
class WhatIfRecord(JsonRecord):
    variant: str  #: the constants variant the questions were answered with
    items: list[WhatIf]

    def tradeoff_rows(self) -> list[TradeoffRow] | None:
        """The two-factor table, when it was computed."""
        w = next((w for w in self.items if w.id == "tradeoff"), None)
        return None if w is None else list(w.details["rows"])


@dataclass(frozen=True)
class DeltaRow(JsonRecord):
    what: str
    k_omega_empirical: float
    status: str  #: "holds (empirical)" or "fails (empirical)"


@dataclass(frozen=True)
class DeltaCondition(JsonRecord):
    """lambda_min{Delta} >= k_omega against the empirical k_omega of a simulation (never a
    bound)."""

    lambda_min_Delta: float
    unit: str
    rows: list[DeltaRow]
    method: str
    definition: str


@dataclass(frozen=True)
class Reproducibility(JsonRecord):
    versions: dict[str, str]
    urdf: str
    urdf_sha256: str
    scenario_sha256: str
    seed: int  #: of the NN pre-training
    platform: str
    rel_tol: float


@dataclass(frozen=True)
class Landscape(JsonRecord):
    """Sampled eigenvalues of M(q) for the figure (an illustration, not a bound), and the bounds."""

    kind: str
    axis: list[float]
    lambda_min: list[float]
    lambda_max: list[float]
    bound_lambda_min: float
    bound_lambda_max: float
    unit: str


@dataclass(frozen=True)
class CertificatePlant(JsonRecord):
    """The plant the certificate is about: the scenario's [plant], as ``simulate`` integrates it."""

    saturation: bool  #: tau clipped to +-effort_limit
    effort_limit_N_m: list[float]
    coulomb_positive_N_m: list[float]  #: Coulomb torque for dq > 0
    coulomb_negative_N_m: list[float]  #: magnitude of the Coulomb torque for dq < 0
    viscous_N_m_s_per_rad: list[float]  #: the plant's F_v


@dataclass(frozen=True)
class CertificateRecord(JsonRecord):
    """What ``sfc-verify certify`` found for the report's section "What can be proven instead":
    run by the report with a bounded proof budget, or not run and why."""

    controller: str  #: the controller certified ("sfc-ff")
    ran: bool
    #: how the report ran it (what differs from the full ``certify`` run), or why it did not
    note: str
    command: str  #: the full run on the command line
    proof_max_boxes: int | None  #: the interval proof's budget in the report's run (boxes)
    plant: CertificatePlant
    #: the ``sfc-verify certify --json`` record (schema sfc-verify/certificate/1), None if not run
    result: CertificateResult | None


@dataclass(frozen=True)
class Record(JsonRecord):
    """Everything one verification found, in the order of the JSON record."""

    schema: str
    generated_at: str  #: UTC, ISO 8601
    scenario: ScenarioInfo
    arm: ArmInfo
    sfc: SFCRecord
    constants: RobotConstants
    condition_inputs: dict[str, dict[str, Quantity]]
    conditions: dict[str, list[Condition]]
    gamma_set: dict[str, GammaSet]
    verdict: Verdict
    #: the baseline PD+FF's own sufficient conditions and verdict (:mod:`sfc_verify.stability.pdff`)
    baseline: Baseline
    #: what is legal but suspicious (the arm, the trajectory, the SFC, the plant, the simulation
    #: settings, the what-if answers): :mod:`sfc_verify.warn`
    warnings: list[WarningInfo]
    robust_failures: RobustFailures
    whatif: WhatIfRecord
    delta_condition: DeltaCondition | None
    simulation: SimulationResult | None
    reproducibility: Reproducibility
    landscape: Landscape
    #: the section "What can be proven instead" (``report`` only; left out of ``check --json``)
    certificate: CertificateRecord | None = omit_if_none(default=None)

    def to_dict(self) -> dict[str, Any]:
        d = super().to_dict()
        if d["simulation"] is not None:
            d["simulation"].pop("plots", None)  # the report draws its own figures
        return d

    def constant(self, name: str, variant: str = "tight") -> BoundResult:
        return self.constants.get(name, variant)


@dataclass(frozen=True)
class Verification:
    """The record plus the objects the figures are drawn from (not part of the record)."""

    record: Record
    scenario: LoadedScenario
    robot: RobotModel
    sfc: SFCSpec
    constants: RobotConstants
    simulation: SimulationResult | None

    def to_dict(self) -> dict[str, Any]:
        """The JSON record (schema ``sfc-verify/report/1``)."""
        return self.record.to_dict()
