"""The section "What can be proven instead", rendered from constructed certificate results (no
certify run: each status, in Markdown and LaTeX), and the report's choice not to run certify on an
arm of more than two joints."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from sfc_verify.certificate.result import SCHEMA, CertificateResult
from sfc_verify.certificate.witness import Witness
from sfc_verify.record import CertificatePlant, CertificateRecord
from sfc_verify.report.blocks import Document
from sfc_verify.report.certificate import certificate_section, certificate_summary
from sfc_verify.report.render import to_latex, to_markdown

NAMES = ["shoulder", "elbow"]
DEG = math.pi / 180
PLANT = CertificatePlant(
    saturation=True,
    effort_limit_N_m=[150.0, 15.0],
    coulomb_positive_N_m=[7.17, 1.734],
    coulomb_negative_N_m=[8.049, 1.734],
    viscous_N_m_s_per_rad=[2.288, 0.175],
)
P = np.diag([4000.0, 3000.0, 20.0, 4.0])
LMI = {
    "samples": 52,
    "attempts": [{"c_out": 2.0, "alpha_per_s": 10.0, "status": "optimal", "seconds": 1.0}],
    "feasible": True,
}


def _record(result: CertificateResult | None, note: str = "run by the report") -> CertificateRecord:
    cmd = "sfc-verify certify --scenario paper_cicese --controller sfc-ff"
    return CertificateRecord("sfc-ff", result is not None, note, cmd, 20_000, PLANT, result)


def _render(c: CertificateRecord | None) -> tuple[str, str]:
    doc = Document("t", "s", [certificate_section(c, NAMES)])
    return to_markdown(doc), to_latex(doc).split(r"\section{")[1]


def _method(**extra) -> dict:
    return {"lyapunov": "V = x^T P x", "time_domain_s": [0.0, 10.0], "lmi": LMI, **extra}


def proven() -> CertificateResult:
    proof = {"proven": True, "proven_for_t_s": [0.0, 10.0], "boxes": 123456, "reason": ""}
    return CertificateResult(
        "sfc-ff",
        "proven",
        P,
        c_in=1.0,
        c_out=4.0,
        eta_per_s=0.5,
        invariant_extents=np.array([1.15, 2.25, 30.5, 40.5]) * DEG,
        ultimate_extents=np.array([0.575, 1.125, 15.25, 20.25]) * DEG,
        entry_time_s=6.0,
        method=_method(proof=proof, description="proven"),
    )


def undecided() -> CertificateResult:
    proof = {
        "proven": False,
        "proven_for_t_s": [0.0, 0.03],
        "eta_required_per_s": 0.41,
        "boxes": 20000,
        "reason": "budget of 20000 boxes spent in t in [0.03, 0.04] s",
    }
    return CertificateResult(
        "sfc-ff",
        "undecided",
        P,
        c_in=1.0,
        c_out=4.0,
        eta_per_s=1.64,
        invariant_extents=np.array([1.515, 2.171, 30.0, 40.0]) * DEG,
        ultimate_extents=np.array([0.758, 1.086, 15.0, 20.0]) * DEG,
        entry_time_s=1.83,
        method=_method(proof=proof, description="sampled level sets only (not a proof)"),
    )


def witness(joint: int = 2) -> Witness:
    """A witness naming ``joint`` (1-based) with distinct, recognisable numbers."""
    margin = np.array([17.38, 4.535])
    return Witness(
        t_s=3.237,
        x=np.array([0.8292 * DEG, -0.25 * DEG, -17.96 * DEG, 8.994 * DEG]),
        vdot=15.65,
        level=2.0,
        joint=joint,
        joint_name=NAMES[joint - 1],
        share=np.array([3.5, 12.15]),
        saturation_cost=np.zeros(2),
        margin_N_m=margin,
        coulomb_N_m=np.array([-8.049, 1.734]),
        feedback_N_m=np.array([-1.624, 0.8771]),
        applied_N_m=np.array([-1.624, 0.8771]),
        residual_N_m=np.array([1.022, -0.0085]),
        tau_ff_N_m=np.array([132.6, 10.46]),
        vdot_without_saturation=15.65,
        explanation=f"dV/dt = +15.65 > 0 at t = 3.237 s on V = 2: joint {joint} "
        f"({NAMES[joint - 1]}) contributes +12.15; saturation margin {margin[joint - 1]:.4g} N m",
    )


def none_with_witness(joint: int = 2) -> CertificateResult:
    lmi = dict(LMI, feasible=False, fallback="P of the LMI with the Coulomb bound x 0.5")
    method = _method(description="LMI candidate, sampled level sets: a point with dV/dt > 0")
    method["lmi"] = lmi
    return CertificateResult("sfc-ff", "none", P, witness=witness(joint), method=method)


def test_proven_shows_the_sets_in_degrees_the_entry_time_and_the_method():
    md, tx = _render(_record(proven()))
    assert "PROVEN" in md and "UNDECIDED" not in md and "NONE" not in md
    for value in ("1.15", "2.25", "30.5", "40.5", "0.575", "1.125"):  # deg, deg/s: from rad
        assert f"| {value} |" in md, value
        assert f" {value} " in tx, value
    assert "entered within 6 s" in md and "123456 boxes" in md
    assert "rounded up from P in exact rationals" in md
    assert "NOT proven" not in md  # nothing here is a sampled value
    assert "Nothing is claimed beyond the time domain" in md


def test_undecided_says_what_was_closed_and_what_not_and_that_samples_are_no_proof():
    md, tx = _render(_record(undecided()))
    assert "UNDECIDED" in md and "PROVEN" not in md.replace("NOT proven", "")
    assert "sampled, NOT proven" in md and "NOT proven" in tx
    assert "for t ∈ [0, 0.03] s (20000 boxes)" in md
    assert "Not closed: t ∈ (0.03, 10] s (budget of 20000 boxes spent" in md
    assert "| 1.515 | 30 | 0.758 |" in md  # joint 1: |q~|, |dq~| of the invariant set, ultimate
    assert "a sampled dV/dt < 0 says nothing between the samples" in md


def test_undecided_without_a_proof_run_says_so():
    r = undecided()
    r.method.pop("proof")
    md, _ = _render(_record(r))
    assert "The interval proof was not run, so nothing of the shell is proven." in md


@pytest.mark.parametrize("joint", [1, 2])
def test_none_names_the_witness_joint_its_margin_and_its_coulomb_friction(joint):
    c = _record(none_with_witness(joint))
    md, tx = _render(c)
    name = NAMES[joint - 1]
    margin = ["17.38", "4.535"][joint - 1]
    coulomb = ["8.049", "1.734"][joint - 1]
    headline = certificate_summary(c)
    assert f"at joint {joint} ({name}), where the saturation margin is {margin} N m against " in (
        headline
    )
    assert f"{coulomb} N m of Coulomb friction" in headline
    assert f"Joint {joint} ({name}) makes dV/dt positive" in md
    assert "NONE" in md and "dV/dt = +15.65 > 0" in md and "not invariant" in md
    assert "q~ = (0.8292, -0.25) deg, dq~ = (-17.96, 8.994) deg/s" in md
    assert "| shoulder | 0.8292 | -17.96 | 132.6 | 17.38 | -8.049 |" in md  # the witness table
    assert "P of the LMI with the Coulomb bound x 0.5" in md  # which V the witness is against
    assert "evaluated in floating point" in md and "proves nothing about other V" in md
    assert "without saturation dV/dt would be positive there (+15.65)" in headline
    assert f"({name})" in tx and f"{margin} N m" in tx


def test_none_without_any_quadratic_v():
    r = CertificateResult(
        "sfc-ff",
        "none",
        method={"lmi": LMI, "description": "no quadratic V: the LMI is infeasible"},
    )
    md, _ = _render(_record(r))
    assert "No certificate: no quadratic V: the LMI is infeasible." in md
    assert "| joint | q~ (deg)" not in md


def test_assumptions_plant_controller_and_the_full_run_are_stated():
    md, _ = _render(_record(none_with_witness()))
    assert "SFC+FF on the real loop with actuator saturation and Coulomb friction" in md
    assert "| elbow | 15 | 1.734 / 1.734 | 0.175 |" in md  # the plant table
    assert "no NN" in md and "eq. (17)" in md and "every t ∈ [0, 10] s" in md
    assert "The full run: " not in md  # the note is the pipeline's; here it is given
    c = _record(proven(), "run with 20000 boxes. The full run: sfc-verify certify --scenario X")
    assert (
        "How it ran: run with 20000 boxes. The full run: sfc-verify certify --scenario X."
        in (_render(c)[0])
    )


def test_not_run_and_not_asked_for():
    note = "not run: the report runs certify only on arms of up to 2 joints, and this arm has 3"
    cmd = "sfc-verify certify --scenario F"
    c = CertificateRecord("sfc-ff", False, note, cmd, None, PLANT, None)
    md, _ = _render(c)
    assert "not run on this 2-joint arm" in certificate_summary(c)
    assert f"Certify was {note}." in md
    md, _ = _render(None)
    assert "Not run (--no-certify" in md


@pytest.mark.parametrize("make", [proven, undecided, none_with_witness])
def test_latex_escapes_every_character(make):
    """No character reaches the PDF as a [U+XXXX] placeholder, none unescaped."""
    _, tx = _render(_record(make()))
    assert "[U+" not in tx
    body = tx.replace(r"\_", "").replace(r"\textasciitilde{}", "")
    body = body.replace(r"\textasciicircum{}", "")
    assert "_" not in body and "~" not in body and "^" not in body.replace("$^", "")


def test_the_json_carries_the_certificate_record():
    d = _record(none_with_witness()).to_dict()
    assert d["result"]["schema"] == SCHEMA and d["result"]["status"] == "none"
    assert d["result"]["witness"]["joint"] == 2
    assert d["plant"]["effort_limit_N_m"] == [150.0, 15.0] and d["proof_max_boxes"] == 20_000


def test_an_arm_of_three_joints_is_not_certified_by_the_report(tmp_path):
    """Instantly: the record says why and how to run it, and certify is not called."""
    from sfc_verify.cli import main
    from sfc_verify.pipeline import REPORT_CERTIFY_MAX_DOF, certificate
    from sfc_verify.record import ArmInfo
    from sfc_verify.scenario.load import load_scenario

    scen = tmp_path / "u3.toml"
    assert main(["init", "--urdf", "ur5_3dof", "--out", str(scen)]) == 0
    sc = load_scenario(scen)
    assert sc.robot.n == 3 > REPORT_CERTIFY_MAX_DOF
    c = certificate(sc, ArmInfo.from_summary(sc.robot.summary(), str(sc.urdf)))
    assert not c.ran and c.result is None
    assert c.command == f"sfc-verify certify --scenario {scen} --controller sfc-ff"
    assert "not run" in c.note and "this arm has 3" in c.note and c.command in c.note
    md, _ = _render(c)
    assert "not run on this 3-joint arm" in md and c.command in md


def test_the_command_names_a_bundled_scenario_and_the_arm_selection():
    from sfc_verify.pipeline import certify_command
    from sfc_verify.record import LockedJointInfo

    class Arm:
        locked = [
            LockedJointInfo("wrist", "revolute", 0.5, "rad", "lock"),
            LockedJointInfo("finger", "prismatic", 0.0, "m", "tip"),
        ]
        tip = "hand"

    cmd = certify_command(Arm(), "bundled:paper_cicese.toml", "sfc-ff")  # type: ignore[arg-type]
    assert cmd == (
        "sfc-verify certify --scenario paper_cicese --lock wrist=0.5 --tip hand --controller sfc-ff"
    )


def test_undecided_at_roundoff_scale_is_no_obstruction_and_names_the_rejection():
    """A witness at round-off scale (sfc_verify.certificate.scale): UNDECIDED with the reason, no
    sets table of a shell, no "NONE"; a rejected LMI attempt is named in the method line."""
    why = "the point is at round-off scale for this arm: its largest error is 2e-07 of a cell"
    lmi = dict(
        LMI,
        attempts=[
            dict(LMI["attempts"][0], rejected="below the arm's scale: V <= 2 reaches 2.2e-07"),
            {"c_out": 2.0, "alpha_per_s": 5.0, "status": "optimal", "seconds": 1.0},
        ],
        normalisation="no Coulomb friction: P x 2.6e+05 so that V <= 2 lies in the cell",
    )
    w = replace(witness(1), explanation=f"NOT AN OBSTRUCTION: {why}. dV/dt = +15.65 > 0")
    method = _method(undecided_reason=why, description="round-off")
    method["lmi"] = lmi
    r = CertificateResult("sfc-ff", "undecided", P, witness=w, method=method)
    c = _record(r)
    md, tx = _render(c)
    assert "UNDECIDED (dV/dt > 0 only at round-off scale)" in certificate_summary(c)
    assert why in certificate_summary(c) and "NONE" not in md and "not invariant" not in md
    assert f"Undecided: {why}." in md and "NOT AN OBSTRUCTION" in md
    assert "neither refutes this V nor supports it" in md
    assert "10/s: optimal, rejected (below the arm's scale" in md
    assert "Normalisation: no Coulomb friction: P x 2.6e+05" in md
    assert "invariant set |q~|" not in md and "round-off" in tx


def test_an_entry_beyond_the_time_domain_is_not_claimed():
    """Proven on t in [0, 10] s with an entry time of 36.5 s: the section and the summary say
    where V is by t = 10 s and that the entry into V <= c_in is not proven."""
    from dataclasses import replace

    r = proven()
    entry = {"time_s": 36.5, "within_time_domain": False, "level_at_end": 3.18, "rule": "-"}
    r = replace(r, entry_time_s=36.5, method={**r.method, "entry": entry})
    md, tx = _render(_record(r))
    proven_para = next(line for line in md.splitlines() if line.startswith("Proven:"))
    assert "entered within" not in proven_para
    assert "to V ≤ 3.18 by t = 10 s" in md and "lies beyond the time domain and is NOT proven" in md
    assert "NOT proven" in tx
    summary = certificate_summary(_record(r))
    assert "beyond that time domain (not proven)" in summary and "entered within" not in summary
