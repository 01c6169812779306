"""Issue 10: a condition that fails with the computed bounds but holds on their attained ends is
"undecided: bound too loose" (naming the constant, its gap and the setting that would tighten it),
never a plain "fails"; a failure on the attained ends stays "fails"."""

from __future__ import annotations

from sfc_verify.stability.conditions import Condition, LooseBound, overall_verdict


def cond(cid: str, holds: bool, uses=("lambda_min_M", "k_C1")) -> Condition:
    m = 1.0 if holds else -1.0
    return Condition(
        cid, "t", "", 1.0, 1.0 - m, ">", m, m, "holds" if holds else "fails", uses, True
    )


LOOSE = {
    "lambda_min_M": LooseBound("lambda_min_M", 1.0, "raise [analysis].max_boxes (now 100)"),
    "k_C1": LooseBound("k_C1", 0.3, "raise [analysis].max_boxes (now 100)"),
}


def test_fails_with_bounds_but_holds_on_attained_ends_is_undecided():
    per = {
        "book": [cond("63", False), cond("80", False)],
        "tight": [cond("63", False), cond("80", True)],
    }
    v = overall_verdict(per, attained=[cond("63", True), cond("80", True)], loose=LOOSE)
    assert v.status == "undecided"
    assert "bound too loose" in v.reason and "(63)" in v.reason
    assert "lambda_min_M" in v.reason and "100 %" in v.reason and "max_boxes" in v.reason


def test_a_failure_on_the_attained_ends_is_a_failure():
    per = {"tight": [cond("63", False), cond("78b", False)]}
    v = overall_verdict(per, attained=[cond("63", True), cond("78b", False)], loose=LOOSE)
    assert v.status == "fails" and "(78b)" in v.reason


def test_without_attained_values_the_old_verdicts_stay():
    per = {"tight": [cond("63", False)]}
    assert overall_verdict(per).status == "fails"
    assert overall_verdict({"tight": [cond("63", True)]}).status == "proven"
