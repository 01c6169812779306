"""PD+FF's own sufficient conditions (stability/pdff.py): the SymPy derivation against a numeric
evaluation, holds / fails / void, the gamma set, the verdict, and the paper's 2-DOF arm with its
certified constants (the paper's gains fail (P78a); large enough gains are proven)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from sfc_verify.stability import pdff
from sfc_verify.stability.conditions import Quantity

BASE = dict(
    lambda_min_M=0.08,
    lambda_max_M=2.5,
    k_C1=0.14,
    k_h1=1.1,
    k_h2=120.0,
    qd_dot_max=8.0,
    lambda_min_Kp=2000.0,
    lambda_min_D=300.0,
    lambda_max_D=300.0,
    n=2,
)


def inputs(certified=True, **over):
    vals = {**BASE, **over}
    return {
        k: Quantity(k, float(v), pdff.INPUTS[k], "given", certified if k in ("k_h2",) else True)
        for k, v in vals.items()
    }


def by_id(conds):
    return {c.id: c for c in conds}


def test_derivation_matches_a_numeric_evaluation_of_the_bound():
    """Q read off the summed bound equals the bound evaluated numerically at random points, and
    (P80) is det Q > 0 under (P78b)."""
    der = pdff.derive()
    rng = np.random.default_rng(3)
    for _ in range(5):
        vals = dict(zip(pdff.ARGS, rng.uniform(0.1, 5.0, len(pdff.ARGS)), strict=True))
        x = rng.uniform(0.0, 2.0, 2)
        subs = {**vals, pdff.x1: x[0], pdff.x2: x[1]}
        bound = float(der.bound.subs(subs))
        Q = np.array(der.Q.subs(vals).evalf(), dtype=float)
        assert bound == pytest.approx(-vals[pdff.gamma] * x @ Q @ x, rel=1e-12, abs=1e-12)
        det = float(der.Q.det().subs(vals))
        rhs = float(der.rhs_80.subs(vals))
        if float(der.cond_78b.subs(vals)) > 0:
            assert (det > 0) == (vals[pdff.kp] > rhs)
    # the printed form of (P80)
    g, D = pdff.gamma, pdff.d_min
    c = pdff.d_max + pdff.k_h1 + pdff.k_C1 * pdff.qd_dot
    e = pdff.n * pdff.k_C1 + pdff.lam_M_max
    printed = pdff.k_h2 + (pdff.k_h2 + g * c) ** 2 / (4 * g * (D - pdff.k_h1 - g * e))
    assert sp.simplify(der.rhs_80 - printed) == 0


def test_conditions_hold_for_large_gains_and_fail_for_small_ones():
    q = inputs()
    gs = pdff.feasible_gamma(q)
    assert gs.intervals
    g = math.sqrt(gs.intervals[0][0] * gs.intervals[0][1])
    assert all(c.status == "holds" for c in pdff.evaluate(q, g))
    # outside the interval some condition fails
    assert any(c.status != "holds" for c in pdff.evaluate(q, 1.01 * gs.intervals[0][1]))
    small = inputs(lambda_min_Kp=100.0)  # < k_h2
    c = by_id(pdff.evaluate(small, 0.1))
    assert c["P78a"].status == "fails" and c["P78a"].margin == pytest.approx(100.0 - 120.0)
    assert not pdff.feasible_gamma(small).intervals
    weak = inputs(lambda_min_D=1.0)  # < k_h1: (P78b) fails for every gamma, (P80) void
    c = by_id(pdff.evaluate(weak, 0.1))
    assert c["P78b"].status == "fails" and c["P80"].status == "void"
    assert "(P78b) fails for every gamma" in pdff.feasible_gamma(weak).explanation


def test_margins_are_the_closed_forms():
    q = inputs()
    c = by_id(pdff.evaluate(q, 0.5))
    assert c["P63"].rhs == pytest.approx(math.sqrt(0.08 * 2000.0) / 2.5)
    assert c["P78b"].rhs == pytest.approx(0.5 * (2 * 0.14 + 2.5) + 1.1)
    cc = 300.0 + 1.1 + 0.14 * 8.0
    rhs80 = 120.0 + (120.0 + 0.5 * cc) ** 2 / (4 * 0.5 * (300.0 - 1.1 - 0.5 * (2 * 0.14 + 2.5)))
    assert c["P80"].rhs == pytest.approx(rhs80, rel=1e-12)


def test_a_sampled_constant_makes_holding_conditions_unproven():
    q = inputs(certified=False)
    g, _ = pdff.chosen_gamma(pdff.feasible_gamma(q))
    conds = pdff.evaluate(q, g)
    assert all(c.status == "holds" for c in conds)
    assert pdff.variant_status(conds) == "unproven"


@pytest.fixture(scope="module")
def paper_constants():
    from sfc_verify.pipeline import scenario_constants
    from sfc_verify.scenario.load import load_scenario

    sc = load_scenario(None)
    return sc, scenario_constants(sc, workers=1, scheduler=None, max_boxes=100_000)


def test_the_paper_arm_paper_gains_fail_and_large_gains_are_proven(paper_constants):
    sc, rc = paper_constants
    kp, kv = sc.controllers.pd_ff.kp, sc.controllers.pd_ff.kv  # diag(225, 10), diag(70, 4)
    b = pdff.baseline(rc, kp, kv, sc.robot.viscous)
    assert b.verdict.status == "fails" and b.controller == "pd-ff"
    c = by_id(b.conditions)
    assert c["P78a"].status == "fails" and c["P78a"].lhs == 10.0
    assert c["P78a"].rhs == pytest.approx(rc.get("k_h2", "tight").value)
    big = pdff.baseline(rc, np.array([2000.0, 2000.0]), np.array([300.0, 300.0]), sc.robot.viscous)
    assert big.verdict.status == "proven"
    assert all(c.status == "holds" and c.certified for c in big.conditions)
    g = big.per_variant[big.variant].gamma
    assert big.gamma_set.contains(g)
    d = big.to_dict()
    assert d["controller"] == "pd-ff" and d["verdict"]["status"] == "proven"
    assert [x["id"] for x in d["conditions"]] == ["P63", "P78a", "P78b", "P80"]
    assert d["gamma_set"]["intervals"] and "saturation" in d["assumptions"]


def test_a_zero_lambda_min_m_gives_a_verdict_not_a_crash():
    """lambda_min{M} = 0 (the certified lower end on 7-joint arms) leaves no gamma > 0 for (P63),
    so the conditions are shown at gamma = 0, where (P80)'s bound is infinite: it fails there and
    the baseline fails; before, (P80) divided by zero and `check` crashed (xArm7, 35 min in)."""
    q = inputs(lambda_min_M=0.0)
    gs = pdff.feasible_gamma(q)
    assert not gs.intervals
    res = pdff.variant_result(q)
    assert res.gamma == 0.0
    c = by_id(res.conditions)
    assert c["P63"].status == "fails"
    assert c["P78b"].status == "holds"  # so (P80) is evaluated, not void
    assert c["P80"].status == "fails" and math.isinf(c["P80"].rhs)
    assert "infinite" in c["P80"].note


def _lambda_min_m_at_zero(rc):
    """The paper arm's constants with lambda_min{M}'s certified lower end put at 0 (what the
    7-joint arms get), its attained upper end kept."""
    import copy

    out = copy.deepcopy(rc)
    r = out.results["lambda_min_M"]["tight"]
    out.results["lambda_min_M"]["tight"] = r.with_(lower=0.0, value=0.0)
    out.results["lambda_min_M"]["book"] = out.results["lambda_min_M"]["book"].with_(
        lower=0.0, value=0.0
    )
    return out


def test_a_failure_through_a_loose_bound_is_undecided_and_a_gain_failure_stays_fails(
    paper_constants,
):
    """lambda_min{M} = 0 (a bound, not the arm) makes (P63) fail for every gamma; with gains for
    which the conditions hold on the attained ends the baseline is "undecided: bound too loose",
    naming lambda_min_M and its 100 % gap, never "fails"; with the paper's gains ((P78a) fails
    on the attained k_h2 too) it stays "fails"."""
    from sfc_verify.pipeline import loose_bounds

    sc, rc = paper_constants
    zero = _lambda_min_m_at_zero(rc)
    loose = loose_bounds(zero, 100_000)
    big_kp, big_kv = np.array([2000.0, 2000.0]), np.array([300.0, 300.0])
    assert pdff.baseline(rc, big_kp, big_kv, sc.robot.viscous).verdict.status == "proven"
    b = pdff.baseline(zero, big_kp, big_kv, sc.robot.viscous, loose=loose)
    assert b.verdict.status == "undecided"
    assert "bound too loose" in b.verdict.reason and "P63" in b.verdict.reason
    assert "lambda_min_M" in b.verdict.reason and "100 %" in b.verdict.reason
    assert b.verdict.per_variant == {"book": "fails", "tight": "fails"}
    assert not b.gamma_set.intervals  # the computed bounds still admit no gamma
    kp, kv = sc.controllers.pd_ff.kp, sc.controllers.pd_ff.kv
    small = pdff.baseline(zero, kp, kv, sc.robot.viscous, loose=loose)
    assert small.verdict.status == "fails" and "(P78a)" in small.verdict.reason
