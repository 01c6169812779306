"""The second-order engine of issue 10: pruned TrigPolys with rigorous tails, the sparse interval
evaluator, and the eigenvalue enclosures over boxes (each checked against independent sampling)."""

from __future__ import annotations

import numpy as np
import pytest
from flint import arb

from sfc_verify.bounds.engine.eig2 import EigenMaxObjective, metzler_lambda_max
from sfc_verify.bounds.poly.lift import RobotPolys
from sfc_verify.bounds.poly.polyfam import PolyFamily, factor_range
from sfc_verify.bounds.poly.trigpoly import TrigPoly, cs_point


def test_pruned_lift_matches_pinocchio_and_tails_cover_the_difference(ur5):
    robot, P = ur5
    exact = RobotPolys.from_tree(robot.tree)
    rng = np.random.default_rng(3)
    n = robot.n
    for q in rng.uniform(-np.pi, np.pi, (20, n)):
        M = robot.M(q)
        cs = cs_point(list(q))
        for i in range(n):
            for j in range(n):
                ball = P.M[i][j].eval_arb(cs)  # includes the tail as a radius
                assert ball.contains(arb(float(exact.M[i][j].eval_arb(cs).mid())))
                assert abs(float(ball.mid()) - M[i, j]) < 1e-12
    # pruning removed the round-off residues: far fewer terms, tiny tails
    terms = sum(len(P.M[i][j].terms) for i in range(n) for j in range(n))
    exact_terms = sum(len(exact.M[i][j].terms) for i in range(n) for j in range(n))
    assert terms < exact_terms / 5
    assert max(P.M[i][j].tail for i in range(n) for j in range(n)) < 1e-11


def test_tail_derivative_bound_is_bernstein():
    """A pruned part of degree D in an angle has a derivative bounded by D times its bound."""
    x = TrigPoly.cos(0) * TrigPoly.cos(0) * TrigPoly.sin(1)
    p = TrigPoly(dict(x.terms), tail=1e-3, tdeg={0: 2, 1: 1})
    assert p.diff(0).tail == pytest.approx(2e-3, rel=1e-12)
    assert p.diff(1).tail == pytest.approx(1e-3, rel=1e-12)
    assert p.diff(2).tail == 0.0


@pytest.mark.parametrize("a, b", [(0, 1), (1, 0), (2, 0), (1, 1), (2, 1), (3, 1), (4, 0)])
def test_factor_range_encloses_and_is_attained(a, b):
    rng = np.random.default_rng(a * 10 + b)
    lo = rng.uniform(-4, 4, 400)
    hi = lo + rng.uniform(0, 3, 400)
    flo, fhi = factor_range(lo, hi, a, b)
    t = lo[:, None] + (hi - lo)[:, None] * np.linspace(0, 1, 2001)[None, :]
    f = np.cos(t) ** a * np.sin(t) ** b
    assert np.all(flo <= f.min(axis=1)) and np.all(fhi >= f.max(axis=1))
    assert np.all(f.min(axis=1) - flo < 1e-5) and np.all(fhi - f.max(axis=1) < 1e-5)


def test_polyfamily_encloses_samples(ur5):
    _, P = ur5
    n = P.n
    polys = [P.M[i][j] for i in range(n) for j in range(i, n)] + [
        P.dM[k][i][j] for k in range(n) for i in range(n) for j in range(i, n)
    ]
    fam = PolyFamily(polys, list(range(n)))
    rng = np.random.default_rng(0)
    c = rng.uniform(-3, 3, (60, n))
    w = rng.uniform(0, 1, (60, n))
    pl, ph = fam.eval(c - w, c + w)
    for b in range(60):
        X = rng.uniform(c[b] - w[b], c[b] + w[b], (30, n))
        vals = np.array([[p.eval_np(x) for p in polys] for x in X])
        assert np.all(vals >= pl[:, b]) and np.all(vals <= ph[:, b])
    xl, xh = fam.eval_points(c)
    vals = np.array([[p.eval_np(x) for p in polys] for x in c]).T
    assert np.all(vals >= xl) and np.all(vals <= xh) and (xh - xl).max() < 1e-11


def test_metzler_bound_is_valid_and_tight():
    rng = np.random.default_rng(1)
    K = rng.normal(size=(200, 6, 6))
    K = 0.5 * (K + np.swapaxes(K, 1, 2))
    off = ~np.eye(6, dtype=bool)
    K[:, off] = np.abs(K[:, off])
    bound, _ = metzler_lambda_max(K)
    exact = np.linalg.eigvalsh(K)[:, -1]
    assert np.all(bound >= exact) and np.all(bound - exact < 1e-12 * (1 + np.abs(exact)))


@pytest.mark.parametrize("sign", [1, -1])
@pytest.mark.parametrize("width", [0.8, 0.1, 0.01])
def test_eigen_bounds_over_boxes_hold_and_tighten(ur5, sign, width):
    """sup over a box of lambda_max(+-M) is at most the bound and at least the midpoint value;
    the excess shrinks with the box (second order near a maximiser)."""
    robot, P = ur5
    n = P.n
    A = [[P.M[i][j] * sign for j in range(n)] for i in range(n)]
    obj = EigenMaxObjective(A, {v: (-np.pi, np.pi) for v in range(n)})
    d = len(obj.variables)
    rng = np.random.default_rng(7)
    c = rng.uniform(-3, 3, (40, d))
    ub, _, lower_mid, mid = obj.batch(c - width / 2, c + width / 2)
    for b in range(40):
        X = rng.uniform(c[b] - width / 2, c[b] + width / 2, (25, d))
        for x in X:
            q = np.zeros(n)
            q[obj.variables] = x
            ev = np.linalg.eigvalsh(robot.M(q))
            val = ev[-1] if sign > 0 else -ev[0]
            assert val <= ub[b] + 1e-15
        q = np.zeros(n)
        q[obj.variables] = mid[b]
        ev = np.linalg.eigvalsh(robot.M(q))
        assert lower_mid[b] <= (ev[-1] if sign > 0 else -ev[0]) + 1e-15
    if width == 0.01:
        assert np.median(np.abs(ub - lower_mid) / np.abs(lower_mid)) < 0.01
