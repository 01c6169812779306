"""The baseline PD+FF's verdict in ``check --json`` (key ``baseline``), in ``check``'s text and in
the report, beside the SFC+ANN verdict; ``init``'s gains prove PD+FF on a 2-DOF arm."""

from __future__ import annotations

import json

from robot_corpus import BY_ID

from sfc_verify.cli import main


def test_check_json_has_the_baseline_verdict(capsys):
    assert main(["check", "--json"]) == 1
    rec = json.loads(capsys.readouterr().out)
    b = rec["baseline"]
    assert b["controller"] == "pd-ff"
    assert b["verdict"]["status"] in ("proven", "fails", "unproven", "undecided")
    assert [c["id"] for c in b["conditions"]] == ["P63", "P78a", "P78b", "P80"]
    assert {"intervals", "gamma_63", "gamma_78b", "roots_80", "explanation"} <= set(b["gamma_set"])
    # the paper's K_p = diag(225, 10) is below k_h2 (tight): (P78a) fails for every gamma
    p78a = {c["id"]: c for c in b["conditions"]}["P78a"]
    kh2 = rec["condition_inputs"][b["variant"]]["k_h2"]["value"]
    assert p78a["status"] == "fails" and p78a["lhs"] == 10.0 and p78a["rhs"] == kh2
    assert b["verdict"]["status"] == "fails" and b["gamma_set"]["intervals"] == []
    assert "saturation" in b["assumptions"]


def test_check_text_prints_both_verdicts(capsys):
    assert main(["check"]) == 1
    out = capsys.readouterr().out
    lines = out.splitlines()
    assert lines[-2].startswith("verdict: FAILS")
    assert lines[-1].startswith("baseline PD+FF verdict: FAILS")
    assert "(P78a) fails" in out


def test_init_gains_prove_pd_ff_on_a_2dof_arm(tmp_path, capsys):
    arm = BY_ID["double_pendulum"]
    out = tmp_path / "dp.toml"
    assert main(["init", "--urdf", str(arm.path), "--out", str(out)]) == 0
    capsys.readouterr()
    main(["check", "--scenario", str(out), "--json"])
    b = json.loads(capsys.readouterr().out)["baseline"]
    assert b["verdict"]["status"] == "proven", b["verdict"]["reason"]
    assert all(c["status"] == "holds" and c["certified"] for c in b["conditions"])


def test_the_report_states_the_baseline_and_that_it_ignores_saturation(tmp_path, capsys):
    assert main(["report", "--out", str(tmp_path / "r"), "--no-simulate", "--no-certify"]) == 0
    md = (tmp_path / "r" / "sfc-verify-report.md").read_text()
    verdict = md.split("## Inputs")[0]
    assert "Baseline PD+FF" in verdict and "ignores torque saturation" in verdict
    assert "## Baseline PD+FF" in md and "(P78a)" in md


def test_init_designs_on_certified_constants_with_constants(tmp_path, capsys):
    """init --constants: the gains from the certified constants of a bounds record of the same
    arm and trajectory prove PD+FF; another arm's record, or a file that is no record, exit 2."""
    arm = BY_ID["double_pendulum"]
    first = tmp_path / "a.toml"
    assert main(["init", "--urdf", str(arm.path), "--out", str(first)]) == 0
    capsys.readouterr()
    assert main(["bounds", "--scenario", str(first), "--json"]) == 0
    bounds = tmp_path / "bounds.json"
    bounds.write_text(capsys.readouterr().out)
    second = tmp_path / "b.toml"
    argv = ["init", "--urdf", str(arm.path), "--constants", str(bounds), "--out", str(second)]
    assert main(argv) == 0
    text = second.read_text()
    assert "on the certified" in text and "bounds.json" in text
    capsys.readouterr()
    main(["check", "--scenario", str(second), "--json"])
    b = json.loads(capsys.readouterr().out)["baseline"]
    assert b["verdict"]["status"] == "proven", b["verdict"]["reason"]
    other = BY_ID["asr_twodofs"]
    argv = ["init", "--urdf", str(other.path), "--constants", str(bounds)]
    assert main(argv) == 2
    assert "--constants" in capsys.readouterr().err
    rec = json.loads(bounds.read_text())  # lambda_min{M} = 0, as the 7-joint arms get
    for v in ("book", "tight"):
        rec["constants"]["lambda_min_M"][v].update(lower=0.0, value=0.0)
    zero = tmp_path / "zero.json"
    zero.write_text(json.dumps(rec))
    argv = ["init", "--urdf", str(arm.path), "--constants", str(zero), "--out", str(second)]
    assert main(argv + ["--force"]) == 2
    err = capsys.readouterr().err
    assert "lambda_min{M} is not positive" in err and "zero.json" in err and "(P63)" in err
    assert "on the certified" in second.read_text()  # the earlier scenario is left as it was
    junk = tmp_path / "junk.json"
    junk.write_text("[1, 2]")
    assert main(["init", "--urdf", str(arm.path), "--constants", str(junk)]) == 2
    assert "not the JSON of" in capsys.readouterr().err


def test_init_certify_designs_on_the_certified_constants(tmp_path, capsys):
    arm = BY_ID["asr_twodofs"]
    out = tmp_path / "c.toml"
    assert main(["init", "--urdf", str(arm.path), "--certify", "--out", str(out)]) == 0
    assert "scenario (--certify)" in out.read_text()
    capsys.readouterr()
    main(["check", "--scenario", str(out), "--json"])
    b = json.loads(capsys.readouterr().out)["baseline"]
    assert b["verdict"]["status"] == "proven", b["verdict"]["reason"]
    argv = ["init", "--urdf", str(arm.path), "--certify", "--constants", str(out)]
    assert main(argv) == 2
