"""``sfc-verify certify``: exit codes, the JSON record's schema, bad input."""

from __future__ import annotations

import json

import pytest
from certificate_reference import paper_text

from sfc_verify.cli import main

KEYS = {
    "schema",
    "controller",
    "status",
    "invariant_set",
    "ultimate_bound_deg",
    "entry_time_s",
    "method",
    "witness",
    "seconds",
}
WITNESS_KEYS = {"t_s", "q_error_deg", "rate_error_deg_s", "joint", "explanation"}


def test_json_record_and_exit_code_without_proof(tmp_path, capsys):
    """--no-proof on the x 0.5 arm: undecided (sampling is never a proof), exit 1, the schema."""
    f = tmp_path / "half.toml"
    f.write_text(paper_text(0.5))
    code = main(["certify", "--scenario", str(f), "--json", "--no-proof"])
    cap = capsys.readouterr()
    d = json.loads(cap.out)
    assert set(d) == KEYS
    assert d["schema"] == "sfc-verify/certificate/1" and d["controller"] == "sfc-ff"
    assert d["status"] == "undecided" and code == 1
    assert set(d["invariant_set"]) == {"q_error_deg", "rate_error_deg_s"}
    assert len(d["ultimate_bound_deg"]) == 2 and d["witness"] is None
    assert "sfc-verify certify: " in cap.err  # progress on stderr


def test_unknown_controller_exits_2(capsys):
    with pytest.raises(SystemExit) as info:
        main(["certify", "--controller", "sfc-nn"])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert "--controller" in err and "sfc-nn" in err


def test_nan_in_the_plant_exits_2_naming_the_key(tmp_path, capsys):
    f = tmp_path / "nan.toml"
    text = paper_text(1.0).replace(
        "coulomb_positive_N_m = [7.17, 1.734]", "coulomb_positive_N_m = [nan, 1.734]"
    )
    assert "nan" in text
    f.write_text(text)
    assert main(["certify", "--scenario", str(f)]) == 2
    err = capsys.readouterr().err
    assert "sfc-verify: error:" in err and "coulomb_positive_N_m" in err


def test_help_explains_the_statuses(capsys):
    with pytest.raises(SystemExit) as info:
        main(["certify", "--help"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    for word in ("proven", "none", "undecided", "witness", "sfc-verify/certificate/1"):
        assert word in out


def test_bad_proof_budget_exits_2(capsys):
    assert main(["certify", "--proof-boxes", "0"]) == 2
    assert "--proof-boxes" in capsys.readouterr().err
