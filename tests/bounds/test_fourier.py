"""The Fourier basis of the interval families (exact conversion, rigorous enclosures, tighter than
the monomial basis) and the flattening upper end of k_M, k_C1, k_C2 it makes searchable on 6-DOF
arms."""

from __future__ import annotations

import math

import numpy as np
import pytest
from flint import arb

from sfc_verify.bounds.engine.search import Work
from sfc_verify.bounds.methods.eigen_method import flattening_gram, flattening_upper
from sfc_verify.bounds.poly.polyfam import PolyFamily, _univariate_fourier, fourier_terms
from sfc_verify.bounds.poly.trigpoly import TrigPoly


@pytest.mark.parametrize("a", range(7))
@pytest.mark.parametrize("b", (0, 1))
def test_univariate_expansion_is_exact(a, b):
    x = np.linspace(-7, 7, 301)
    got = sum(
        float(c) * (np.sin(j * x) if k else np.cos(j * x))
        for (j, k), c in _univariate_fourier(a, b).items()
    )
    assert np.max(np.abs(got - np.cos(x) ** a * np.sin(x) ** b)) < 1e-13
    # dyadic coefficients with the right total weight at x = 0 (cos^a sin^b = 0 or 1 there)
    assert all(c.denominator & (c.denominator - 1) == 0 for c in _univariate_fourier(a, b).values())


def _random_poly(rng, nvars: int, terms: int) -> TrigPoly:
    p = TrigPoly()
    for _ in range(terms):
        m = TrigPoly.const(arb(float(rng.normal())))
        for v in rng.choice(nvars, size=rng.integers(1, nvars + 1), replace=False):
            for _ in range(rng.integers(1, 4)):
                m = m * (TrigPoly.cos(int(v)) if rng.random() < 0.6 else TrigPoly.sin(int(v)))
        p = p + m
    return p


def test_fourier_terms_have_the_same_values():
    rng = np.random.default_rng(3)
    p = _random_poly(rng, 3, 12)
    f = fourier_terms(p)
    X = rng.uniform(-4, 4, (200, 3))
    got = np.zeros(len(X))
    for mono, c in f.items():
        t = np.full(len(X), float(c.mid()))
        for v, j, k in mono:
            t = t * (np.sin(j * X[:, v]) if k else np.cos(j * X[:, v]))
        got += t
    want = p.eval_np(X)
    assert np.max(np.abs(got - want)) < 1e-10 * max(1.0, np.max(np.abs(want)))


def test_fourier_enclosures_contain_samples_and_are_narrower(ur5):
    """Rigorous over random boxes and at points; on the UR5's Christoffel symbols and mass matrix
    the Fourier enclosures are narrower on average than the monomial ones (the monomial basis,
    after s^2 = 1 - c^2, cancels large coefficients)."""
    _, P = ur5
    n = P.n
    polys = [
        P.c[i][j][k].absorb_residues()
        for i in range(n)
        for j in range(n)
        for k in range(n)
        if not P.c[i][j][k].is_zero()
    ][:40]
    polys += [P.M[i][j].absorb_residues() for i in range(n) for j in range(i, n)]
    rng = np.random.default_rng(0)
    widths = {}
    for basis in ("monomial", "fourier"):
        fam = PolyFamily(polys, list(range(n)), basis)
        total = 0.0
        for r in (2.0, 0.2, 0.02):
            c = rng.uniform(-math.pi, math.pi, (100, n))
            lo, hi = c - r * rng.uniform(0, 1, c.shape), c + r * rng.uniform(0, 1, c.shape)
            bl, bh = fam.eval(lo, hi)
            total += float(np.mean(bh - bl))
            for _ in range(10):
                x = lo + (hi - lo) * rng.uniform(0, 1, lo.shape)
                vals = np.stack([p.eval_np(x) for p in polys])
                assert np.all(vals >= bl - 1e-12) and np.all(vals <= bh + 1e-12)
                pl, ph = fam.eval_points(x)
                assert np.all(vals >= pl - 1e-12) and np.all(vals <= ph + 1e-12)
        widths[basis] = total
    assert widths["fourier"] < 0.8 * widths["monomial"], widths


def test_flattening_above_the_size_limit_is_not_built(ur5):
    """The expanded Gram stops at the size limit (flattening_upper then searches the factor:
    test_gram_eig.py)."""
    _, P = ur5
    assert flattening_gram(P, "k_M", max_terms=100) is None


def test_unknown_basis_is_refused():
    with pytest.raises(ValueError, match="basis"):
        PolyFamily([TrigPoly.cos(0)], [0], "chebyshev")


def _sampled_tensor_norm(robot, name: str, count: int = 1500, seed: int = 5) -> float:
    from sfc_verify.bounds.methods.sampled import numeric_tensor_sample

    return numeric_tensor_sample(robot, name, count=count, seed=seed)


def test_flattening_gram_is_the_flattening(ur5):
    """F(q) = T_(k) T_(k)' at sampled q, from Pinocchio's dM/dq and Christoffel symbols."""
    robot, P = ur5
    n = P.n
    rng = np.random.default_rng(2)
    Q = rng.uniform(-math.pi, math.pi, (5, n))
    for name in ("k_M", "k_C1"):
        F = flattening_gram(P, name)
        for q in Q:
            if name == "k_M":
                T = robot.dM_dq(q)  # (k, i, j)
                rows = [T[k].ravel() for k in range(n)]
            else:
                T = robot.christoffel(q)  # c_ijk, symmetric in i, j
                rows = [T[:, :, k].ravel() for k in range(n)]
            # the slices the polynomial lift has (an exactly-zero slice is left out)
            kept = [
                k
                for k in range(n)
                if any(
                    not (P.dM[k][i][j] if name == "k_M" else P.c[i][j][k]).is_zero()
                    for i in range(n)
                    for j in range(n)
                )
            ]
            rows = [rows[k] for k in kept]
            want = np.array([[a @ b for b in rows] for a in rows])
            got = np.array([[p.eval_np(q[None, :])[0] for p in row] for row in F])
            assert got.shape == want.shape
            assert np.max(np.abs(got - want)) < 1e-9 * max(1.0, np.max(np.abs(want)))


@pytest.mark.slow
@pytest.mark.parametrize("name", ["k_M", "k_C1", "k_C2"])
def test_flattening_upper_is_valid_and_close(ur5, name):
    """On the 6-DOF UR5: the certified flattening bound is above every sampled value of the
    tensor norm (Pinocchio), and within 5 % (k_M) or 25 % (k_C1, k_C2) of it (measured: 1.4 %,
    16.7 %, 21.5 %); the Frobenius norm's coefficient-sum bound it replaces was 90-92 % above for
    k_C1, k_C2."""
    robot, P = ur5
    upper, res, how = flattening_upper(P, name, 0.03, Work(max_boxes=100_000))
    assert "expanded Gram" in how  # (7 000-10 000 terms: below the size limit)
    assert res.converged, res
    sampled = _sampled_tensor_norm(robot, name)
    assert upper >= sampled
    assert (upper - sampled) / upper <= (0.05 if name == "k_M" else 0.25), (upper, sampled)
