"""Scalar SOS refinement of the book formulas' entry maxima (bounds/certificates/sos_book.py): odd
sign
symmetries are found exactly (and not invented), a refined bound is never below a sampled value
of its entry, the solve cap is respected, and the interval method uses the refinement when its
branch and bound stops above the target."""

from __future__ import annotations

import numpy as np

from sfc_verify.bounds.certificates.sos_book import odd_symmetry, refine_book_maximum
from sfc_verify.bounds.engine.search import Work
from sfc_verify.bounds.methods.interval_method import interval
from sfc_verify.bounds.poly.forms import book_entries, joint_domain
from sfc_verify.bounds.poly.trigpoly import TrigPoly
from sfc_verify.bounds.spec import ConstantSpec


def test_odd_symmetry_is_found_exactly():
    c0, s0, c1 = TrigPoly.cos(0), TrigPoly.sin(0), TrigPoly.cos(1)
    assert odd_symmetry(s0)  # q -> -q
    assert odd_symmetry(c0)  # q -> pi - q
    assert odd_symmetry(c0 + s0 * c1)  # q0 -> pi - q0, q1 -> pi - q1
    assert not odd_symmetry(1.0 + c0)  # the constant never changes sign
    assert not odd_symmetry(c0 + 0.5 * c0 * c0)  # c0^2 is even under every sign action
    assert not odd_symmetry(TrigPoly())


def _sampled_sup(p: TrigPoly, n: int, count: int = 20_000) -> float:
    theta = np.random.default_rng(5).uniform(-np.pi, np.pi, (count, n))
    return float(p.eval_np(theta).max())


def test_refined_bounds_are_sound_and_the_cap_is_respected(ur5_3_polys):
    """The two largest entries start at a loose bound of 10 (the others at the target): the
    solves lower exactly those, never below a sampled value of the entry; with every objective
    loose, more solves than allowed would be needed and none is attempted."""
    robot, polys = ur5_3_polys
    entries, _ = book_entries(polys, "k_M")
    n = robot.n
    sampled = [max(_sampled_sup(p, n), _sampled_sup(-p, n)) for p in entries]
    lower = max(sampled)
    top = sorted(range(len(entries)), key=lambda k: -sampled[k])[:2]
    start = [lower] * (2 * len(entries))
    for k in top:
        start[2 * k] = start[2 * k + 1] = 10.0
    ref = refine_book_maximum(entries, tuple(start), lower, 1e-2, max_solves=4)
    assert 2 <= ref.solves <= 4 and ref.improved == 4 and ref.left == 0, ref
    assert ref.upper <= 1.01 * lower
    for k in top:
        for sign, p in ((0, entries[k]), (1, -entries[k])):
            u = ref.uppers[2 * k + sign]
            assert _sampled_sup(p, n) <= u <= 1.01 * sampled[k]
    skipped = refine_book_maximum(entries, (10.0,) * (2 * len(entries)), lower, 1e-2, 2)
    assert skipped.solves == 0 and skipped.skipped > 2 and skipped.upper == 10.0
    assert "not attempted" in skipped.describe()


def test_interval_method_refines_a_book_maximum_left_loose(ur5_3_polys):
    """With 300 boxes the book k_M branch and bound of UR5's first three joints stops above the
    1 % target; the SOS refinement brings it under, its upper end above n^2 times the sampled
    maximum entry (an independent attained value) and its attained lower end near it."""
    robot, polys = ur5_3_polys
    entries, mult = book_entries(polys, "k_M")
    dom = joint_domain(robot.n)

    def spec(sos: int) -> ConstantSpec:
        return ConstantSpec(
            "k_M",
            "book",
            polys,
            entries=entries,
            multiplier=mult,
            domain=dom,
            work=Work(max_boxes=300),
            sos_entries=sos,
        )

    plain = interval(spec(0), 1e-2, 1e9)
    refined = interval(spec(6), 1e-2, 1e9)
    assert plain is not None and refined is not None
    assert plain.method == "interval" and plain.rel_gap > 1e-2, plain
    assert refined.method == "sos" and refined.rel_gap <= 1e-2, refined
    assert "verified scalar SOS" in refined.note
    sampled = mult * max(max(_sampled_sup(p, robot.n), _sampled_sup(-p, robot.n)) for p in entries)
    assert refined.upper >= sampled and refined.lower >= (1 - 1e-2) * sampled
