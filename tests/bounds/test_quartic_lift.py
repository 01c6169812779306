"""The null-quartic lift of k_C1 (sfc_verify.bounds.methods.quartic_lift): its null forms vanish on
z(v) up to a residual that is bounded and added, the objective's enclosures contain the numeric
lambda_max(T'T + L), the certified upper end is above every sampled ||C(q, v) v|| (|v| = 1), and a
form that is not null is only usable with its residual term."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sfc_verify.bounds.engine.search import Work
from sfc_verify.bounds.methods.quartic_lift import (
    LIFT_REL_TOL,
    LiftedGramObjective,
    certified_upper,
    choose_null_form,
    lift_factor,
    lift_upper,
    null_basis,
    residual_bound,
    sym_pairs,
)
from sfc_verify.bounds.poly.forms import joint_domain


def _z(v: np.ndarray) -> np.ndarray:
    """z(v) with the sqrt(2) weights (|z| = |v|^2)."""
    return np.array(
        [(1.0 if i == j else math.sqrt(2.0)) * v[i] * v[j] for i, j in sym_pairs(len(v))]
    )


def _sampled_cvv(robot, count: int, seed: int) -> float:
    """max ||C(q, v) v|| over ``count`` random q and unit v (Pinocchio)."""
    rng = np.random.default_rng(seed)
    best = 0.0
    for _ in range(count):
        q = rng.uniform(-np.pi, np.pi, robot.n)
        v = rng.normal(size=robot.n)
        v /= np.linalg.norm(v)
        best = max(best, float(np.linalg.norm(robot.C(q, v) @ v)))
    return best


@pytest.fixture(scope="module")
def quick_L(ur5) -> np.ndarray:
    """A null form of the 6-DOF UR5 from a small SDP (30 samples, one cutting-plane round)."""
    _, P = ur5
    L, points, sampled = choose_null_form(lift_factor(P), P.n, samples=30, rounds=1, probes=300)
    assert points == 30 + 40 and sampled > 0  # one round adds SDP_CUTS
    return L


def test_null_forms_vanish_and_the_residual_bound_sees_non_null_ones():
    """At n = 6: 105 independent null forms, each z(v)'B z(v) ~ 0 at random v with a residual
    bound of rounding size; the residual bound of a random combination is above its sampled
    |z'Lz| on the unit sphere, and that of I (z'Iz = |v|^4 = 1 on the sphere) is 36, the
    coefficient sum of (sum v_i^2)^2: not null, and seen."""
    B = null_basis(6)
    assert B.shape == (105, 21, 21)
    assert np.linalg.matrix_rank(B.reshape(len(B), -1)) == 105
    assert np.allclose(B, np.swapaxes(B, 1, 2), rtol=0, atol=0)
    rng = np.random.default_rng(0)
    V = rng.normal(size=(50, 6))
    V /= np.linalg.norm(V, axis=1, keepdims=True)
    Z = np.array([_z(v) for v in V])
    assert np.max(np.abs(np.einsum("na,bac,nc->bn", Z, B, Z))) < 1e-14
    assert max(residual_bound(b, 6) for b in B) < 1e-14
    L = np.einsum("b,bij->ij", rng.normal(size=len(B)), B)
    r = residual_bound(L, 6)
    assert 0.0 < r < 1e-12
    assert np.max(np.abs(np.einsum("na,ac,nc->n", Z, L, Z))) <= r
    eye = residual_bound(np.eye(21), 6)
    assert 36.0 <= eye < 36.0 + 1e-12
    assert np.allclose(np.einsum("na,na->n", Z, Z), 1.0)  # |z| = |v|^2 = 1


def test_lifted_enclosures_contain_the_numeric_eigenvalue(ur5):
    """On the 6-DOF UR5, for a random null form L: at random q the objective's attained value
    (degenerate box) and its upper bound on a small box around q enclose lambda_max(T'T + L) of
    Pinocchio's Christoffel symbols (T'T = sum_k of the weighted c_..k outer products)."""
    robot, P = ur5
    n = P.n
    rng = np.random.default_rng(2)
    B = null_basis(n)
    L = np.einsum("b,bij->ij", rng.normal(size=len(B)), B)
    obj = LiftedGramObjective(lift_factor(P), joint_domain(n), L)
    pairs = sym_pairs(n)
    I, J = np.array([i for i, _ in pairs]), np.array([j for _, j in pairs])
    w = np.where(I == J, 1.0, math.sqrt(2.0))
    var = obj.variables
    for _ in range(6):
        q = rng.uniform(-np.pi, np.pi, n)
        c = robot.christoffel(q)  # c[i, j, k]
        T = (c[I, J, :] * w[:, None]).T  # (n, m), rows k
        want = float(np.linalg.eigvalsh(T.T @ T + L)[-1])
        x = q[var][None, :]
        _, _, lm, _ = obj.batch(x, x)
        ub, _, _, _ = obj.batch(x - 1e-3, x + 1e-3)
        tol = 1e-9 * max(1.0, abs(want))
        assert lm[0] <= want + tol
        assert want - tol <= ub[0]


def test_lift_upper_is_above_every_sampled_value(ur5, quick_L):
    """A quickly chosen L (small SDP) and a short search on the 6-DOF UR5: the certified upper
    end (with its residual) is above max ||C(q, v) v|| over 2 000 random (q, |v| = 1), and the
    residual of the SDP's float L is of rounding size."""
    robot, P = ur5
    got = lift_upper(P, 0.1, Work(max_boxes=3000), L=quick_L, refine_rounds=1)
    assert 0.0 < got.residual < 1e-12
    assert got.upper == certified_upper(got.search.upper, got.residual)
    worst = _sampled_cvv(robot, 2000, 4)
    assert worst <= got.upper
    assert got.search.lower <= got.search.upper


def test_a_non_null_form_is_only_valid_with_its_residual(ur5):
    """L = -100 I is not a null form (z'Lz = -100 on the unit sphere): sup_q lambda_max(T'T -
    100 I) is below the sampled k_C1^2 (even its short search's upper end), so its square root
    alone would not be a bound; the lift's upper end adds the residual bound (3 600) and stays
    above every sampled ||C(q, v) v||."""
    robot, P = ur5
    m = P.n * (P.n + 1) // 2
    got = lift_upper(P, 0.3, Work(max_boxes=2000), L=-100.0 * np.eye(m), refine_rounds=1)
    worst = _sampled_cvv(robot, 2000, 6)
    assert got.residual >= 100.0
    assert got.search.upper < worst**2  # without the residual: not a bound
    assert got.upper == certified_upper(got.search.upper, got.residual)
    assert got.upper >= math.sqrt(got.residual) > worst
    skew = np.zeros((m, m))
    skew[0, 1] = 1.0  # z'(skew)z != 0, but the search would only see the symmetric upper part
    with pytest.raises(ValueError):
        lift_upper(P, 0.3, Work(max_boxes=10), L=skew)


@pytest.mark.slow
def test_lift_reaches_ten_percent_on_ur5(ur5):
    """The lift as robot_constants runs it on the 6-DOF UR5 (SDP L, a gap of LIFT_REL_TOL, the
    default 100 000 boxes): converged, above every sampled ||C(q, v) v||, and within 10 % of the
    best attained k_C1 known, 2.352 kg m^2 (measured 2.587 after 93 000 boxes; the flattening's
    certified bound is 2.787, 17.3 % above)."""
    robot, P = ur5
    got = lift_upper(P, LIFT_REL_TOL, Work(max_boxes=100_000))
    worst = _sampled_cvv(robot, 3000, 8)
    assert got.search.converged
    assert worst <= got.upper
    assert (got.upper - 2.352) / got.upper <= 0.10


def test_the_tight_k_c1_takes_the_lift_when_it_is_lower(ur5, quick_L, monkeypatch):
    """In the route of 6-joint arms (robot_constants._relaxed_tensor_norm): with the flattening
    reporting a (fake) 100 kg m^2, the lift's certified bound (a short search with a small SDP's
    L) is taken, the note names the method and the flattening's value, and the upper end is above
    the sampled ||C(q, v) v||; with a (fake) 2.5, below the lift's short search, the flattening
    is kept and the note says the lift was not lower."""
    import importlib

    from sfc_verify.bounds.engine.search import SearchResult
    from sfc_verify.bounds.result import make_result

    rc = importlib.import_module("sfc_verify.bounds.robot_constants")
    robot, P = ur5
    real = rc.lift_upper
    seen = []

    def quick(polys, rel_tol, work):
        seen.append((rel_tol, work.max_boxes))
        return real(polys, rel_tol, work, L=quick_L, refine_rounds=1)

    monkeypatch.setattr(rc, "lift_upper", quick)
    monkeypatch.setattr(rc, "MAX_SPHERE_SEARCH_DOF", 3)
    book = make_result("max", 0.0, 1e6, "kg m^2", "interval", True, 0.0, "test book")
    for flat, used in ((100.0, True), (2.5, False)):
        fake = SearchResult(lower=1.0, upper=flat**2, witness=None, boxes=1, converged=True)
        monkeypatch.setattr(rc, "flattening_upper", lambda *a, f=flat, r=fake, **k: (f, r, "test"))
        r = rc._relaxed_tensor_norm(
            robot, P, "k_C1", book, 0.01, 60.0, 0.0, work=Work(max_boxes=1500)
        )
        assert r.certified
        if used:
            assert "null-quartic lift" in r.note and "flattening's bound: 100" in r.note, r.note
            assert r.upper < 100.0
            assert _sampled_cvv(robot, 1000, 9) <= r.upper
        else:
            assert r.upper == 2.5 and "null-quartic lift" in r.note and "not lower" in r.note
    assert seen == [(LIFT_REL_TOL, 1500)] * 2  # (the requested 0.01 is out of its reach)
