"""Conditions (63), (78a), (78b), (80): statuses, margins, void, the gamma set, the verdict."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sfc_verify.stability.conditions import (
    INPUTS,
    Quantity,
    evaluate,
    feasible_gamma,
    overall_verdict,
    variant_status,
)

BASE = dict(
    lambda_min_M=0.07,
    lambda_max_M=2.6,
    k_C1=0.17,
    k_h1=1.0,
    k_h2=20.0,
    qd_dot_max=8.0,
    lambda_min_A=700.0,
    lambda_min_AB=350.0,
    lambda_max_Z=5.0,
    lambda_min_Fv=30.0,
    lambda_max_Fv=30.0,
    gamma=0.4,
    n=2,
)


def inputs(certified=True, **over):
    vals = {**BASE, **over}
    return {k: Quantity(k, float(v), INPUTS[k], "given", certified) for k, v in vals.items()}


def by_id(conds):
    return {c.id: c for c in conds}


def test_all_hold_with_strong_friction():
    c = by_id(evaluate(inputs()))
    assert [c[i].status for i in ("63", "78a", "78b", "80")] == ["holds"] * 4
    assert c["63"].rhs == pytest.approx(math.sqrt(0.07 * 350) / 2.6)
    assert c["78b"].rhs == pytest.approx(0.4 * (2 * 0.17 + 2.6) + 1.0)
    assert c["78b"].margin == pytest.approx(30.0 - c["78b"].rhs)


def test_80_is_void_when_78b_fails():
    c = by_id(evaluate(inputs(lambda_min_Fv=0.175)))
    assert c["78b"].status == "fails" and c["80"].status == "void"


def test_uncertified_input_shows_not_proven():
    q = inputs()
    q["k_h2"] = Quantity("k_h2", 20.0, "N m/rad", "sampled", False, "tight")
    conds = evaluate(q)
    c = by_id(conds)
    assert c["78a"].display_status == "holds (not proven)"
    assert c["63"].display_status == "holds"  # (63) does not use k_h2
    assert variant_status(conds) == "unproven"
    assert overall_verdict({"tight": conds}).status == "unproven"


def test_gamma_set_agrees_with_pointwise_evaluation():
    q = inputs()
    gs = feasible_gamma(q)
    assert len(gs.intervals) == 1
    lo, hi = gs.intervals[0]
    for g in np.concatenate(
        [np.geomspace(lo / 10, hi * 10, 400), [lo * (1 + 1e-9), hi * (1 - 1e-9)]]
    ):
        conds = evaluate({**q, "gamma": Quantity("gamma", float(g), "1/s", "given", True)})
        assert all(c.status == "holds" for c in conds) == gs.contains(float(g)), g


def test_gamma_set_empty_when_78b_impossible():
    gs = feasible_gamma(inputs(lambda_min_Fv=0.5, k_h1=1.0))
    assert gs.empty and gs.gamma_78b is None and "(78b)" in gs.explanation


def test_gamma_set_empty_when_78a_fails():
    gs = feasible_gamma(inputs(lambda_min_A=10.0))
    assert gs.empty and not gs.holds_78a and "(78a)" in gs.explanation


def test_verdict_fails_names_conditions():
    v = overall_verdict(
        {"book": evaluate(inputs(lambda_min_Fv=0.175)), "tight": evaluate(inputs())}
    )
    assert v.status == "proven" and v.per_variant == {"book": "fails", "tight": "proven"}
    v = overall_verdict({"book": evaluate(inputs(lambda_min_Fv=0.175))})
    assert v.status == "fails" and "(78b)" in v.reason and "(80)" in v.reason


def test_gamma_interval_intersects_the_roots_of_80_with_the_63_and_78b_bounds():
    """(80) holds strictly between the roots of -g^2 + 3g - 2 = -(g - 1)(g - 2); the caps cut it."""
    import mpmath

    from sfc_verify.stability.conditions import gamma_interval

    poly = (mpmath.mpf(-1), mpmath.mpf(3), mpmath.mpf(-2))
    gs = gamma_interval(
        mpmath.mpf(1.5), mpmath.mpf(10), poly, tag="P", fail_78a=None, fail_78b="never"
    )
    assert gs.intervals == ((1.0, 1.5),)
    assert gs.roots_80 == (1.0, 2.0)
    cut = gamma_interval(mpmath.mpf(0.5), None, poly, tag="P", fail_78a=None, fail_78b="no 78b")
    assert cut.empty and "no 78b" in cut.explanation and cut.gamma_78b is None
    low = gamma_interval(
        mpmath.mpf(0.9), mpmath.mpf(10), poly, tag="P", fail_78a=None, fail_78b="never"
    )
    assert low.empty and "(P80) needs gamma in (1, 2) but (P63)/(P78b)" in low.explanation
    nowhere = gamma_interval(
        mpmath.mpf(5),
        mpmath.mpf(5),
        (mpmath.mpf(1), mpmath.mpf(0), mpmath.mpf(1)),
        tag="",
        fail_78a=None,
        fail_78b="never",
    )
    assert nowhere.empty and nowhere.roots_80 is None
    assert "(80) holds for no gamma > 0" in nowhere.explanation
    a_fails = gamma_interval(
        mpmath.mpf(5), mpmath.mpf(5), poly, tag="", fail_78a="78a is out", fail_78b="never"
    )
    assert a_fails.empty and not a_fails.holds_78a and a_fails.explanation == "78a is out"
