"""The verification record, its three renderings, the committed report, and bad input (exit 2,
nothing written)."""

from __future__ import annotations

import json
import math
import os
import re
import shutil
from pathlib import Path

import pytest
from golden import differences, sensitive_controllers

from sfc_verify.cli import main
from sfc_verify.pipeline import verify
from sfc_verify.report.document import build_document
from sfc_verify.report.format import num, tex
from sfc_verify.report.render import REPORT_STEM, compile_pdf, to_latex, to_markdown, write_report
from sfc_verify.resources import sim_dir
from sfc_verify.stability.conditions import Quantity, evaluate

REPO = Path(__file__).resolve().parents[2]
COMMITTED = REPO / "reports"


@pytest.fixture(scope="module")
def full(tmp_path_factory):
    """The bundled scenario, with simulation and the certificate, written as a report (what
    `sfc-verify --report` does)."""
    v = verify(None, certify=True)
    out = tmp_path_factory.mktemp("report")
    write_report(v, out)
    return v, out


def test_record_structure_and_paper_verdict(full):
    rec = full[0].record
    d = rec.to_dict()
    assert d["schema"] == rec.schema == "sfc-verify/report/1"
    assert set(rec.conditions) == {"book", "tight"}
    assert [c.id for c in rec.conditions["tight"]] == ["63", "78a", "78b", "80"]
    # Never assumed: computed. The paper's gains fail (78b) because lambda_min{F_v} = 0.175 N m
    # s/rad is below any valid k_h1 (the necessary lower bound is ~0.99 N m s/rad).
    assert rec.verdict.status == "fails"
    nec = rec.constant("k_h1_necessary")
    assert nec.lower is not None
    assert nec.lower > rec.condition_inputs["tight"]["lambda_min_Fv"].value
    assert rec.gamma_set["tight"].empty
    assert d["simulation"]["schema"] == "sfc-verify/sim/1" and "plots" not in d["simulation"]
    assert rec.delta_condition is not None
    assert rec.delta_condition.lambda_min_Delta == pytest.approx(0.69)


def test_robust_failures_use_attained_values(full):
    rec = full[0].record
    rb = {c.id: c for c in rec.robust_failures.conditions}
    tight = {c.id: c for c in rec.conditions["tight"]}
    # attained values can only make (78b) and (63) easier than the certified bounds do
    assert rb["78b"].rhs <= tight["78b"].rhs
    assert rb["63"].rhs >= tight["63"].rhs
    # lambda_min{F_v} = 0.175 is below k_h1_necessary: (78b) fails for any valid constants
    assert "78b" in rec.robust_failures.fail_for_every_valid_bound


def test_conditions_recomputed_from_the_recorded_inputs(full):
    """The written JSON holds enough to recompute every condition from its recorded inputs."""
    rec = json.loads((full[1] / f"{REPORT_STEM}.json").read_text())
    for var in ("book", "tight"):
        q = {k: Quantity(**x) for k, x in rec["condition_inputs"][var].items()}
        again = [c.to_dict() for c in evaluate(q)]
        assert again == rec["conditions"][var]
        v = {k: x.value for k, x in q.items()}
        c78b = rec["conditions"][var][2]
        assert c78b["rhs"] == pytest.approx(
            v["gamma"] * (v["n"] * v["k_C1"] + v["lambda_max_M"]) + v["k_h1"]
        )


def test_markdown_latex_json_show_the_same_numbers(full):
    v, out = full
    md = (out / f"{REPORT_STEM}.md").read_text()
    tx = (out / f"{REPORT_STEM}.tex").read_text()
    js = json.loads((out / f"{REPORT_STEM}.json").read_text())
    assert js["verdict"] == v.record.verdict.to_dict()
    for var in ("book", "tight"):
        for c in js["conditions"][var]:
            for s in (num(c["lhs"]), num(c["margin"], 4)):
                if s != "—":
                    assert s in md, (var, c["id"], s)
                    assert tex(s) in tx, (var, c["id"], s)
    for _name, variants in js["constants"]["constants"].items():
        assert num(variants["tight"]["value"]) in md
        assert tex(num(variants["tight"]["value"])) in tx
    assert "FAILS" in md and "FAILS" in tx


def _section(text: str, start: str, end: str) -> str:
    return text.split(start)[1].split(end)[0]


def test_what_can_be_proven_instead_beside_the_verdict(full):
    """The default (the paper's own plant): certify finds no certificate for SFC+FF, and the
    witness names joint 1, its saturation margin and its Coulomb friction (issue 23's target), in
    the section right after the verdict and in the verdict itself, in Markdown and LaTeX; the JSON
    carries the sfc-verify/certificate/1 record."""
    v, out = full
    c = v.record.certificate
    assert c is not None and c.ran and c.result is not None and c.proof_max_boxes == 20_000
    w = c.result.witness
    assert c.result.status == "none" and w is not None and w.joint == 1 and w.vdot > 0
    md = (out / f"{REPORT_STEM}.md").read_text()
    tx = (out / f"{REPORT_STEM}.tex").read_text()
    js = json.loads((out / f"{REPORT_STEM}.json").read_text())
    assert re.findall(r"^## (.+)$", md, re.M)[:2] == ["Verdict", "What can be proven instead"]
    sec_md = _section(md, "## What can be proven instead", "## Inputs")
    sec_tx = _section(tx, r"\section{What can be proven instead}", r"\section{Inputs}")
    verdict_md = _section(md, "## Verdict", "## What can be proven instead")
    margin, coulomb = num(w.margin_N_m[0], 4), num(abs(w.coulomb_N_m[0]), 4)
    line = f"at joint 1 (joint1), where the saturation margin is {margin} N m against {coulomb} N m"
    assert line in sec_md and line in verdict_md and tex(line) in sec_tx
    assert "NONE" in sec_md and "NONE" in sec_tx
    assert "Floating point is not proof" in sec_md and "Floating point is not proof" in sec_tx
    assert "sfc-verify certify --scenario paper_cicese --controller sfc-ff" in sec_md
    cert = js["certificate"]
    assert cert["result"]["schema"] == "sfc-verify/certificate/1"
    assert cert["result"]["status"] == "none" and cert["result"]["witness"]["joint"] == 1
    assert cert["plant"]["effort_limit_N_m"] == [150.0, 15.0] and cert["ran"] is True


@pytest.mark.skipif(
    shutil.which("pdflatex") is None and not os.environ.get("CI"),
    reason="pdflatex not installed (CI installs it and runs this test)",
)
def test_latex_compiles_with_pdflatex(full):
    _, out = full
    pdf = compile_pdf(out / f"{REPORT_STEM}.tex")
    assert pdf.stat().st_size > 10_000
    assert pdf.read_bytes()[:5] == b"%PDF-"


def _masked(text: str, chaotic: set[str]) -> str:
    """The report text with its generation time and the run-derived cells of chaotic closed loops
    (and their empirical k_omega) masked: the rows that name the controller and the rows below
    them that continue its table entry with an empty first cell (joints 2..n)."""
    text = re.sub(r"generated \d{4}-\d\d-\d\dT[\d:]+\+00:00", "generated <time>", text)
    # the LMI attempts' solver statuses by class (tests/golden.py, SDP_PATH: round-off flips
    # "infeasible" <-> "infeasible_inaccurate" between runs one ulp of input apart)
    text = re.sub(r"\b(optimal|infeasible|unbounded)_inaccurate\b", r"\1", text)
    out = []
    owner = ""  # the controller of the current table row: continuation rows leave its cell empty
    for line in text.split("\n"):
        cell = re.match(r"^\|?\s*([^|&]*?)\s*[|&]", line)
        if cell is None:
            owner = ""
        elif cell.group(1):
            owner = cell.group(1)
        if any(c in line for c in chaotic) or owner in chaotic or "NN residual" in line:
            line = re.sub(r"[-−]?\d[\d.e+−-]*", "<n>", line)
            line = re.sub(r"(in band|not in band|NOT settled|settled).*", "<verdict>", line)
        out.append(line)
    return "\n".join(out)


def test_committed_report_matches_a_fresh_run(full):
    """reports/ is what `sfc-verify --report` writes now. The SFC+ANN closed loop with the printed
    learning rates is chaotic on the horizon (its recorded RMS spread under 1e-9 rad shifts is tens
    of degrees): its run-derived numbers differ between machines, so they are compared through
    their structure only (tests/golden.py), and their cells are masked in the text. The
    certificate's SDP-derived numbers are compared at 1e-6 and its solver statuses by class
    (tests/golden.py, SDP_PATH)."""
    _, out = full
    fresh = json.loads((out / f"{REPORT_STEM}.json").read_text())
    committed = json.loads((COMMITTED / f"{REPORT_STEM}.json").read_text())
    diffs = differences(committed, fresh)
    assert not diffs, "\n".join(diffs[:20])
    chaotic = sensitive_controllers(committed) | sensitive_controllers(fresh)
    assert chaotic == {"sfc-nn"}
    for ext, marker in ((".md", "## Reproducibility"), (".tex", "\\section{Reproducibility}")):
        a = (out / f"{REPORT_STEM}{ext}").read_text().split(marker)[0]
        b = (COMMITTED / f"{REPORT_STEM}{ext}").read_text().split(marker)[0]
        assert _masked(a, chaotic) == _masked(b, chaotic), f"reports/{REPORT_STEM}{ext} is stale"
    assert sorted(p.name for p in (out / "figures").iterdir()) == sorted(
        p.name for p in (COMMITTED / "figures").iterdir()
    )


def test_record_holds_no_machine_specific_path(full):
    """Bundled files are named `bundled:NAME`, so the committed report does not depend on where the
    checkout or the installation lives."""
    text = json.dumps(full[0].record.to_dict())
    assert str(REPO) not in text and "site-packages" not in text


def test_document_is_pure_rendering(full):
    rec = full[0].record
    doc = build_document(rec)
    assert to_markdown(doc) == to_markdown(build_document(rec))
    assert "\\begin{document}" in to_latex(doc)


# -- bad input: exit 2, nothing written ------------------------------------------------------------
DEFAULT = (sim_dir() / "paper_cicese.toml").read_text()

BAD = {
    "unknown key": (DEFAULT.replace("[robot]\n", '[robot]\ncolour = "red"\n'), "robot.colour"),
    "negative gamma": (re.sub(r"gamma_per_s = [0-9.]+", "gamma_per_s = -0.4", DEFAULT), "gamma"),
    "NaN gain": (re.sub(r"gamma_per_s = [0-9.]+", "gamma_per_s = nan", DEFAULT), "gamma"),
    "missing trajectory key": (DEFAULT.replace("w = [15.0, 3.5]", ""), "trajectory.w"),
    "missing gains": (
        re.sub(r"gamma_per_s = [0-9.]+.*\n", "\n", DEFAULT),
        "controllers.sfc_nn.gamma_per_s",
    ),
    "bad schema": (DEFAULT.replace('schema = "sfc-verify/scenario/1"', 'schema = "x/1"'), "schema"),
    "non-sectorial SFC": (
        DEFAULT.replace('  ["NS", "NS", "Z",  "PS", "PS"],', '  ["NS", "Z", "Z",  "PS", "PS"],'),
        "guideline",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_scenario_exits_2_and_writes_nothing(tmp_path, capsys, case):
    text, fragment = BAD[case]
    assert text != DEFAULT, "mutation did not apply"
    scen = tmp_path / "bad.toml"
    scen.write_text(text)  # urdf = "cicese_2dof.urdf" resolves to the bundled arm
    out = tmp_path / "out"
    assert main(["report", "--scenario", str(scen), "--out", str(out), "--no-simulate"]) == 2
    err = capsys.readouterr().err
    assert str(scen) in err and fragment in err and "Traceback" not in err
    assert not out.exists()
    assert main(["check", "--scenario", str(scen)]) == 2


def test_check_exit_codes(capsys):
    assert main(["check"]) == 1  # the paper's scenario fails
    out = capsys.readouterr().out
    assert "verdict: FAILS" in out and "(78b)" in out


def test_report_alias(tmp_path, capsys):
    out = tmp_path / "r"
    assert (
        main(["--report", "--out", str(out), "--no-simulate", "--no-certify"]) == 0
    )  # written; the verdict is in the files
    assert (out / f"{REPORT_STEM}.md").exists() and (out / f"{REPORT_STEM}.json").exists()
    rec = json.loads((out / f"{REPORT_STEM}.json").read_text())
    assert rec["simulation"] is None and rec["delta_condition"] is None
    assert "certificate" not in rec
    assert "Not run (--no-certify" in (out / f"{REPORT_STEM}.md").read_text()


def test_a_scenario_that_passes_is_proven(tmp_path, capsys):
    """Heavy viscous friction (1000 N m s/rad) and SFC outputs scaled by 100: the conditions become
    feasible; with gamma inside the computed set the verdict is proven (exit 0), outside it fails.
    """
    from sfc_verify.resources import urdf_dir

    urdf = (urdf_dir() / "cicese_2dof.urdf").read_text()
    urdf = urdf.replace('damping="2.288"', 'damping="1000"').replace(
        'damping="0.175"', 'damping="1000"'
    )
    (tmp_path / "heavy.urdf").write_text(urdf)
    text = DEFAULT.replace('urdf = "cicese_2dof.urdf"', 'urdf = "heavy.urdf"')
    text = text.replace("output = [0.0, 82.29, 204.5]", "output = [0.0, 8229.0, 20450.0]")
    text = text.replace("output = [0.0, 15.0, 180.0]", "output = [0.0, 1500.0, 18000.0]")
    assert "8229.0" in text and "1500.0" in text
    scen = tmp_path / "heavy.toml"
    scen.write_text(text)
    gs = verify(scen, simulate=False).record.gamma_set["tight"]
    assert not gs.empty
    lo, hi = gs.intervals[0]
    inside = math.sqrt(lo * hi)
    scen.write_text(re.sub(r"gamma_per_s = [0-9.]+", f"gamma_per_s = {inside!r}", text))
    assert main(["check", "--scenario", str(scen)]) == 0
    assert "verdict: PROVEN" in capsys.readouterr().out
    scen.write_text(re.sub(r"gamma_per_s = [0-9.]+", f"gamma_per_s = {hi * 1.01!r}", text))
    assert main(["check", "--scenario", str(scen)]) == 1


def test_simulate_refuses_a_non_sectorial_sfc(tmp_path, capsys):
    text, _ = BAD["non-sectorial SFC"]
    scen = tmp_path / "bad.toml"
    scen.write_text(text)
    assert main(["simulate", "--scenario", str(scen), "--controller", "sfc-ff"]) == 2
    assert "guideline" in capsys.readouterr().err


def test_certificate_block_compared_by_status_class_and_at_the_sdp_tolerance():
    """Round-off of the SDP (P by 1e-8, "infeasible" -> "infeasible_inaccurate") passes; a change
    of status class, P by 1e-5, or any number outside the certificate by 1e-8 does not."""
    from golden import SDP_PATH, differences

    def doc(status: str, p: float, x: float = 1.0) -> dict:
        att = {"status": status, "c_out": 2.0}
        return {
            "certificate": {"result": {"method": {"lmi": {"attempts": [att]}, "P": [p]}}},
            "x": x,
        }

    assert SDP_PATH == "$.certificate.result"
    assert differences(doc("infeasible", 1.0), doc("infeasible_inaccurate", 1.0 + 1e-8)) == []
    assert len(differences(doc("infeasible", 1.0), doc("optimal", 1.0))) == 1
    assert len(differences(doc("infeasible", 1.0), doc("infeasible", 1.0 + 1e-5))) == 1
    assert len(differences(doc("infeasible", 1.0), doc("infeasible", 1.0, 1.0 + 1e-8))) == 1
    text = "α = 10/s: infeasible_inaccurate; α = 5/s: optimal_inaccurate"
    assert _masked(text, set()) == "α = 10/s: infeasible; α = 5/s: optimal"
