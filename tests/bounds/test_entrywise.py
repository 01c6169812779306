"""The entrywise Frobenius bound (sfc_verify.bounds.engine.entrywise): each entry's certified sup,
its
multiplicity, and its use for the tensor norms whose flattening is not searched."""

from __future__ import annotations

import math

import numpy as np
import pytest
from flint import arb

from sfc_verify.bounds.engine.entrywise import coefficient_bound, entrywise_frobenius
from sfc_verify.bounds.engine.search import Work
from sfc_verify.bounds.poly.forms import distinct_entries, joint_domain, tensor_entries
from sfc_verify.bounds.poly.trigpoly import TrigPoly


def test_known_sups_are_reached_from_above():
    """T = (c0, s0, 2 c0 s1, -2 c0 s1): sups 1, 1, 2, 2 (the last two merge, multiplicity 2),
    so the bound is >= sqrt(1 + 1 + 4 + 4) and, searched, within the tolerance of it (the true
    sup of ||T||_F is sqrt(9) = 3: the bound is valid, not tight)."""
    c0, s0, s1 = TrigPoly.cos(0), TrigPoly.sin(0), TrigPoly.sin(1)
    p = c0 * s1 * arb(2) + c0 * c0 * s1 * arb(0.5) - c0 * c0 * s1 * arb(0.5)
    ent, mult = distinct_entries([c0, s0, p, -p, TrigPoly()])
    assert len(ent) == 3 and sorted(mult) == [1, 1, 2]
    got = entrywise_frobenius([c0, s0, p, -p], joint_domain(2), 0.01, Work(max_boxes=20_000))
    exact = math.sqrt(10.0)
    assert exact <= got.upper <= exact * 1.02, got
    assert got.sampled <= exact + 1e-12


def test_coefficient_bound_takes_the_smaller_basis():
    """c^2 - s^2 = cos 2q: monomial coefficient sum 2 (written as 2 c^2 - 1), Fourier sum 1."""
    c = TrigPoly.cos(0)
    p = c * c * arb(2) - arb(1)
    assert p.sup_abs_coefs() >= 3.0 - 1e-12
    assert coefficient_bound(p) == pytest.approx(1.0, rel=1e-12)
    assert coefficient_bound(p) >= 1.0


@pytest.mark.parametrize("name", ["k_M", "k_C1"])
def test_bound_contains_the_sampled_frobenius_norm(ur5, name):
    """On the bundled UR5: the entrywise bound is above ||T(q)||_F at random q (each entry's sup
    is certified), and below the coefficient-sum bound it starts from."""
    _, P = ur5
    ent = tensor_entries(P, name)
    got = entrywise_frobenius(ent, joint_domain(P.n), 0.01, Work(max_boxes=20_000))
    coef = math.sqrt(sum(coefficient_bound(p) ** 2 for p in ent))
    assert got.upper < coef
    assert got.searched > 0 and got.boxes > 0
    X = np.random.default_rng(1).uniform(-np.pi, np.pi, size=(300, P.n))
    worst = max(math.sqrt(sum(float(p.eval_np(x)) ** 2 for p in ent)) for x in X)
    assert worst <= got.upper
    assert worst <= got.sampled * (1 + 1e-9) or got.sampled <= got.upper


def test_unsearched_flattening_falls_back_to_the_entrywise_bound(ur5, monkeypatch):
    """When the flattening is not searched (7-joint arms), the tight tensor norm takes the
    entrywise bound where it is below the coefficient-sum one, and the note says how."""
    import importlib

    from sfc_verify.bounds.result import make_result

    rc = importlib.import_module("sfc_verify.bounds.robot_constants")  # (the package exports a
    # function of the same name)

    robot, P = ur5
    monkeypatch.setattr(rc, "flattening_upper", lambda *a, **k: (None, "not searched (test)"))
    book = make_result("max", 0.0, 1e6, "kg m^2", "interval", True, 0.0, "test book")
    monkeypatch.setattr(rc, "MAX_SPHERE_SEARCH_DOF", 3)
    r = rc._relaxed_tensor_norm(
        robot, P, "k_C1", book, 0.01, 60.0, 0.0, work=Work(max_boxes=20_000)
    )
    assert "entrywise branch and bound" in r.note and "not searched (test)" in r.note, r.note
    ent = tensor_entries(P, "k_C1")
    coef = math.sqrt(sum(p.sup_abs_coefs() ** 2 for p in ent))
    assert r.certified and r.upper < coef
    assert r.upper >= r.lower
