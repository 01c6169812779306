"""What-if answers are consistent with the exact feasibility test they are built on."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sfc_verify.stability import whatif
from sfc_verify.stability.conditions import INPUTS, Quantity, feasible_gamma

BASE = dict(
    lambda_min_M=0.0877,
    lambda_max_M=2.53,
    k_C1=0.138,
    k_h1=1.11,
    k_h2=60.0,
    qd_dot_max=8.07,
    lambda_min_A=400.0,
    lambda_min_AB=200.0,
    lambda_max_Z=5.0,
    lambda_min_Fv=0.175,
    lambda_max_Fv=2.288,
    gamma=0.1,
    n=2,
)


def inputs(**over):
    return {k: Quantity(k, float(v), INPUTS[k], "given", True) for k, v in {**BASE, **over}.items()}


def residual_model(kappa):
    """A monotone stand-in: k_h1 ~ 1/kappa, k_h2 from 30 (at rest) to 330 (kappa = 1)."""
    if math.isinf(kappa):
        return 0.0, 30.0
    return 1.11 / kappa, 30.0 + 300.0 / kappa**2


def feasible(q):
    return not feasible_gamma(q).empty


def test_slow_down_is_the_smallest_feasible_kappa():
    q = inputs(lambda_min_Fv=10.0, lambda_max_Fv=10.0)
    w = whatif.slow_down(q, residual_model)
    assert w.feasible and w.value > 1
    for kappa, expect in ((w.value * (1 + 1e-6), True), (w.value * (1 - 1e-6), False)):
        kh1, kh2 = residual_model(kappa)
        qq = {
            **q,
            "qd_dot_max": Quantity("qd_dot_max", 8.07 / kappa, "rad/s", "x", True),
            "k_h1": Quantity("k_h1", kh1, "", "x", True),
            "k_h2": Quantity("k_h2", kh2, "", "x", True),
        }
        assert feasible(qq) == expect


def test_slow_down_reports_when_even_rest_fails():
    q = inputs(lambda_min_A=20.0)  # below k_h2 at rest (30)
    w = whatif.slow_down(q, residual_model)
    assert not w.feasible and w.value is None and "kappa -> infinity" in w.explanation


def test_friction_answer_is_feasible_and_just_below_is_not():
    q = inputs()
    w = whatif.friction(q)
    assert w.feasible
    f = w.value
    up = {
        **q,
        "lambda_min_Fv": Quantity("a", f * 1.000001, "", "x", True),
        "lambda_max_Fv": Quantity("b", max(2.288, f * 1.000001), "", "x", True),
    }
    down = {
        **q,
        "lambda_min_Fv": Quantity("a", f * 0.999999, "", "x", True),
        "lambda_max_Fv": Quantity("b", max(2.288, f * 0.999999), "", "x", True),
    }
    assert feasible(up) and not feasible(down)


def test_lambda_min_A_needed_is_the_minimum_over_gamma():
    q = inputs(lambda_min_Fv=20.0, lambda_max_Fv=20.0)
    w = whatif.lambda_min_A_needed(q)
    v = {k: x.value for k, x in q.items()}
    b, d = v["k_h2"], v["lambda_min_Fv"] - v["k_h1"]
    c = v["lambda_max_Z"] + v["lambda_max_Fv"] + v["k_h1"] + v["k_C1"] * v["qd_dot_max"]
    e = v["n"] * v["k_C1"] + v["lambda_max_M"]
    g = np.linspace(1e-6, d / e * (1 - 1e-6), 200001)
    rhs = b + (b + g * c) ** 2 / (4 * g * (d - g * e))
    assert w.value == pytest.approx(rhs.min(), rel=1e-8)
    assert w.value <= rhs.min()


def test_necessary_condition_implies_infeasible():
    rng = np.random.default_rng(3)
    outcomes: set[tuple[bool, bool]] = set()
    for _ in range(300):
        over = {
            "lambda_min_A": rng.uniform(1, 500),
            "k_h2": rng.uniform(1, 100),
            "lambda_min_Fv": rng.uniform(0.1, 50),
            "k_h1": rng.uniform(0, 5),
            "lambda_max_Z": rng.uniform(0, 50),
        }
        over["lambda_max_Fv"] = over["lambda_min_Fv"] * rng.uniform(1, 3)
        q = inputs(**over)
        necessary = whatif.necessary_ad_bc(q).feasible
        if not necessary:
            assert not feasible(q)
        outcomes.add((necessary, feasible(q)))
    # both branches were exercised: violations of a d > b c (each infeasible), and cases where the
    # necessary condition holds, feasible or not (it is necessary, not sufficient)
    assert (False, False) in outcomes and (True, True) in outcomes and (True, False) in outcomes


def test_fuzzy_gain_scaling():
    q = inputs(
        lambda_min_A=50.0,
        lambda_min_AB=25.0,
        lambda_max_Z=1.0,
        lambda_min_Fv=30.0,
        lambda_max_Fv=30.0,
    )
    w = whatif.fuzzy_gain(q, delta_max=100.0, effort_limits=[150.0, 15.0])
    assert w.feasible and w.value > 1
    assert "torque limit" in w.explanation  # s * 100 N m exceeds 15 N m
