"""The Gram eigenvalue search on the factor (sfc_verify.bounds.engine.gram_eig): sound ball
products,
enclosures of T T' and its derivatives that contain the expanded Gram's values, the flattenings
of eigen_method.flattening_factor checked against Pinocchio, and the route taken beyond the size
limit of the expanded Gram."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sfc_verify.bounds.engine.eig2 import EigenMaxObjective
from sfc_verify.bounds.engine.gram_eig import GramEigenMaxObjective, ball_matmul
from sfc_verify.bounds.engine.search import Work
from sfc_verify.bounds.methods.eigen_method import (
    factor_family_size,
    flattening_factor,
    flattening_gram,
    flattening_upper,
    gram_products,
    search_sup,
)
from sfc_verify.bounds.poly.forms import joint_domain


def test_ball_product_contains_every_product():
    rng = np.random.default_rng(0)
    for _ in range(20):
        a, k, b = rng.integers(1, 7, size=3)
        A, B = rng.normal(size=(a, k)) * 10.0 ** rng.integers(-3, 3), rng.normal(size=(k, b))
        RA, RB = np.abs(rng.normal(size=(a, k))) * 1e-3, np.abs(rng.normal(size=(k, b))) * 1e-2
        C, R = ball_matmul(A, RA, B, RB)
        assert np.all(R >= 0)
        for _ in range(50):
            # corners of the balls are the extreme cases of the bilinear product
            X = A + RA * rng.choice([-1.0, 1.0], size=A.shape)
            Y = B + RB * rng.choice([-1.0, 1.0], size=B.shape)
            assert np.all(np.abs(X @ Y - C) <= R)
    # a ball of zero radius: only the float error of A B remains, and it covers the exact product
    A, B = np.array([[1e16, 1.0, -1e16]]), np.array([[1.0], [1.0], [1.0]])
    C, R = ball_matmul(A, np.zeros_like(A), B, np.zeros_like(B))
    assert abs(1.0 - C[0, 0]) <= R[0, 0]


def test_factor_gram_is_the_expanded_gram_and_the_pinocchio_flattenings(ur5):
    """T T' of flattening_factor equals flattening_gram (the sqrt(2) weights of symmetric pairs),
    and T_(i) of k_C1 equals the Christoffel flattening by its first index (Pinocchio)."""
    robot, P = ur5
    n = P.n
    rng = np.random.default_rng(3)
    Q = rng.uniform(-math.pi, math.pi, (4, n))

    def ev(M, q):
        return np.array([[p.eval_np(q[None, :])[0] for p in row] for row in M])

    for name in ("k_M", "k_C1", "k_C2"):
        T, F = flattening_factor(P, name), flattening_gram(P, name)
        for q in Q[:2]:
            Tq, Fq = ev(T, q), ev(F, q)
            assert np.max(np.abs(Tq @ Tq.T - Fq)) < 1e-9 * max(1.0, np.max(np.abs(Fq)))
    T = flattening_factor(P, "k_C1", "i")
    for q in Q:
        c = robot.christoffel(q)  # c[i, j, k]
        want = c.reshape(n, n * n)
        rows = [i for i in range(n) if np.any(want[i] != 0.0)]
        assert np.max(np.abs(ev(T, q) @ ev(T, q).T - (want @ want.T)[np.ix_(rows, rows)])) < 1e-9


def test_factor_enclosures_contain_the_expanded_values(ur5):
    """Over random boxes, the factored enclosures of F, dF/dp and d2F/dp2 contain the values of
    the expanded Gram's family (rigorous point enclosures) at points of the box, and at the
    midpoint the two point enclosures intersect."""
    _, P = ur5
    dom = joint_domain(P.n)
    T, F = flattening_factor(P, "k_C1"), flattening_gram(P, "k_C1")
    fact = GramEigenMaxObjective(T, dom)
    prod = EigenMaxObjective(F, dom, basis="fourier")
    assert fact.variables == prod.variables and fact.pairs == prod.pairs
    rng = np.random.default_rng(1)
    d = len(fact.variables)
    c = rng.uniform(-3.0, 3.0, (8, d))
    for width in (1e-3, 0.05, 0.5):
        lo, hi = c - width, c + width
        mid = 0.5 * (lo + hi)
        pl, ph, bl, bh = fact.enclosures(lo, hi, mid)
        ql, qh = prod.fam.eval_points(mid)
        assert pl.shape == ql.shape
        assert np.all(np.maximum(pl, ql) <= np.minimum(ph, qh))
        for _ in range(5):
            x = rng.uniform(lo, hi)
            xl, xh = prod.fam.eval_points(x)
            assert np.all(bl <= xh) and np.all(xl <= bh)
        # narrow boxes give narrow enclosures (the bound is usable), wide ones wider
        if width == 1e-3:
            assert np.max(bh[: fact.E] - bl[: fact.E]) < 0.05 * np.max(np.abs(ph[: fact.E]))


@pytest.mark.slow
def test_factored_search_matches_the_expanded_one(ur5):
    """The certified supremum of lambda_max(T T') on the 6-DOF UR5 by both routes: both above
    every sampled value, their enclosures overlap, and the factored one is within 10 % of the
    expanded one at the same budget. (On large boxes the factored
    enclosures are wider: after 6 000 boxes 17.8 against 13.4.)"""
    robot, P = ur5
    dom = joint_domain(P.n)
    work = Work(max_boxes=20_000)
    fact = GramEigenMaxObjective(flattening_factor(P, "k_C1"), dom)
    from sfc_verify.bounds.engine.search import prove_max, sample_lower

    lo, wit = sample_lower(fact, count=512)
    rf = prove_max(fact, 0.01, work, lower=lo, witness=wit)
    rp, _ = search_sup(flattening_gram(P, "k_C1"), dom, 0.01, work, "x", basis="fourier")
    rng = np.random.default_rng(4)
    sampled = 0.0
    for q in rng.uniform(-math.pi, math.pi, (300, P.n)):
        c = robot.christoffel(q)
        sampled = max(sampled, np.linalg.norm(np.moveaxis(c, 2, 0).reshape(P.n, -1), 2) ** 2)
    for r in (rf, rp):
        assert r.upper >= sampled and r.lower <= r.upper
    assert max(rf.lower, rp.lower) <= min(rf.upper, rp.upper)
    # measured: 20 000 boxes give 9.83 (factored) and 9.42 (expanded) over a sampled 7.36
    assert rf.upper <= 1.10 * rp.upper


def test_beyond_the_size_limit_the_factor_is_searched(ur5):
    """With a size limit below the expanded Gram's terms, flattening_upper takes the factored
    route, says so, and stays a valid upper end of the sampled tensor norm."""
    robot, P = ur5
    from sfc_verify.bounds.methods.sampled import numeric_tensor_sample

    for name in ("k_M", "k_C1"):
        upper, res, how = flattening_upper(P, name, 0.05, Work(max_boxes=4_000), max_terms=100)
        assert "enclosures of the factor" in how and "100 terms" in how, how
        assert res.boxes > 0
        assert upper >= numeric_tensor_sample(robot, name, count=300)
    _, _, how = flattening_upper(P, "k_C1", 0.05, Work(max_boxes=200), max_terms=100)
    assert "sampled top value" in how  # two flattenings of k_C1 were compared


@pytest.mark.parametrize("name", ["k_M", "k_C1", "k_C2"])
def test_factor_has_no_zero_rows_or_columns(ur5, name):
    _, P = ur5
    T = flattening_factor(P, name)
    assert T and all(any(not p.is_zero() for p in row) for row in T)
    assert all(any(not row[j].is_zero() for row in T) for j in range(len(T[0])))


def test_a_factor_above_its_size_limit_is_not_searched(ur5):
    """Beyond both limits nothing is searched, and the answer says why with the sizes."""
    _, P = ur5
    got = flattening_upper(P, "k_C1", 0.05, Work(max_boxes=100), max_terms=100, factor_max_terms=10)
    assert got[0] is None
    assert "not searched" in got[1] and "T_(k): " in got[1] and "T_(i): " in got[1], got[1]
    T = flattening_factor(P, "k_C1")
    terms = sum(len(p.terms) for row in T for p in row)
    d = len(GramEigenMaxObjective(T, joint_domain(P.n)).variables)
    assert factor_family_size(T) == terms * (1 + d + d * (d + 1) // 2)


def test_a_gram_above_its_product_limit_is_not_expanded(ur5, monkeypatch):
    """The expanded Gram's cost is known before it is built (gram_products): above the product
    limit flattening_gram is never called, the factor is searched, and the note says why; at the
    limit itself the Gram is expanded as before."""
    import sfc_verify.bounds.methods.eigen_method as em

    _, P = ur5
    need = gram_products(P, "k_M")
    assert need > 0
    _, _, how = flattening_upper(P, "k_M", 0.05, Work(max_boxes=200), max_products=need)
    assert how.startswith("expanded Gram")

    def refuse(*args, **kwargs):
        raise AssertionError("flattening_gram called above the product limit")

    monkeypatch.setattr(em, "flattening_gram", refuse)
    upper, res, how = flattening_upper(P, "k_M", 0.05, Work(max_boxes=200), max_products=need - 1)
    assert "enclosures of the factor" in how and f"{need} monomial products" in how, how
    assert res.boxes > 0 and upper > 0
    got = flattening_upper(
        P, "k_C1", 0.05, Work(max_boxes=100), max_products=0, factor_max_terms=10
    )
    assert got[0] is None and "was not expanded" in got[1], got


@pytest.mark.parametrize("name", ["k_M", "k_C1", "k_C2"])
def test_gram_products_counts_the_pairs_the_gram_multiplies(ur5, name, monkeypatch):
    """gram_products is the number of monomial products flattening_gram performs (counted by
    wrapping the product of its pairs)."""
    import sfc_verify.bounds.methods.eigen_method as em

    _, P = ur5
    count = [0]
    real = em._scaled_sum

    def counting(terms):
        count[0] += sum(len(a.terms) * len(b.terms) for a, b in terms)
        return real(terms)

    monkeypatch.setattr(em, "_scaled_sum", counting)
    assert flattening_gram(P, name) is not None
    assert count[0] == gram_products(P, name)
