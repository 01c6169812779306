"""The interval proof: exact positive definiteness, sound enclosures, a P that is not a
certificate rejected with a rigorous counterexample, the budget reported honestly."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from certificate_reference import vdot

from sfc_verify.certificate.interval_ad import evaluate
from sfc_verify.certificate.proof import (
    exact_positive_definite,
    extents_upper,
    prove_shell,
    vdot_functions,
)


def test_exact_positive_definite():
    assert exact_positive_definite(np.array([[2.0, 1.0], [1.0, 2.0]]))
    # determinant 2^-40 > 0 in exact arithmetic; -2^-40 is not positive definite
    assert exact_positive_definite(np.array([[1.0, 1.0], [1.0, 1.0 + 2.0**-40]]))
    assert not exact_positive_definite(np.array([[1.0, 1.0], [1.0, 1.0 - 2.0**-40]]))
    assert not exact_positive_definite(np.array([[1.0, 0.5], [0.4, 1.0]]))  # not symmetric


def test_extents_are_the_ellipsoid_extents_rounded_up():
    P = np.array([[4.0, 1.0], [1.0, 3.0]])
    ext = extents_upper(P, 2.0)
    exact = np.sqrt(2.0 * np.diag(np.linalg.inv(P)))
    assert np.all(ext >= exact) and np.allclose(ext, exact, rtol=1e-12)


def test_vdot_enclosures_contain_point_values(half_friction, half_friction_sampled):
    """Value and gradient enclosures of dV/dt over random boxes contain the values at random
    points of the boxes (CasADi's own evaluation and Jacobian)."""
    P = half_friction_sampled.P
    T = np.linalg.inv(np.linalg.cholesky(P).T)
    f, _ = vdot_functions(half_friction, "sfc-ff", P, T)
    t, y, s = ca.SX.sym("t"), ca.SX.sym("y", 4), ca.SX.sym("s", 2)
    z = ca.vertcat(t, y, s)
    J = ca.Function("J", [t, y, s], [ca.jacobian(f(t, y, s), z)])
    rng = np.random.default_rng(5)
    B = 300
    lo = np.column_stack([rng.uniform(0, 9.9, B), rng.uniform(-1.5, 1.5, (B, 4))])
    hi = lo + np.column_stack([rng.uniform(0, 0.05, B), rng.uniform(0, 0.2, (B, 4))])
    sig = np.where(rng.uniform(size=(B, 2)) < 0.5, -1.0, 1.0)
    enc = evaluate(f, [(lo[:, :1], hi[:, :1]), (lo[:, 1:], hi[:, 1:]), (sig, sig)])[0]
    assert enc.glo is not None and enc.ghi is not None
    for _ in range(20):
        p = lo + (hi - lo) * rng.uniform(size=lo.shape)
        v = np.asarray(f.map(B)(p[:, :1].T, p[:, 1:].T, sig.T)).ravel()
        g = np.asarray(J.map(B)(p[:, :1].T, p[:, 1:].T, sig.T)).T.reshape(B, 7)
        assert np.all((enc.lo <= v) & (v <= enc.hi))
        # CasADi's Jacobian picks one branch at a kink: inside the hull of both
        assert np.all((enc.glo[:, :5] <= g[:, :5] + 1e-9) & (g[:, :5] <= enc.ghi[:, :5] + 1e-9))


def test_a_perturbed_P_is_rejected_with_a_real_counterexample(half_friction, half_friction_sampled):
    """Flip the sign of the q~-dq~ coupling of the certificate candidate: still positive definite,
    not a Lyapunov function; the proof finds a point of the shell with dV/dt >= 0 (rigorous), and
    the independent model agrees that dV/dt > 0 there."""
    P = half_friction_sampled.P
    S = np.array([1.0, 1.0, -1.0, -1.0])
    Pf = P * np.outer(S, S)
    assert exact_positive_definite(Pf)
    c_in, c_out = 1.2, 4.0
    res = prove_shell(half_friction, "sfc-ff", Pf, c_in, c_out, (0.0, 10.0), max_boxes=50_000)
    assert not res.proven and res.counterexample is not None
    t, x = res.counterexample
    assert c_in <= x @ Pf @ x <= c_out
    assert vdot(Pf, t, x, 0.5) > 0


def test_the_proof_budget_is_reported(half_friction_sampled):
    proof = half_friction_sampled.method["proof"]
    assert proof["boxes"] >= 20_000 or proof["proven"]
    if not proof["proven"]:
        assert half_friction_sampled.status != "proven"
        assert "budget" in proof["reason"]
        lo, hi = proof["proven_for_t_s"]
        assert lo == 0.0 and hi < 10.0


@pytest.mark.slow
def test_a_closed_proof_holds_at_independent_samples(half_friction, half_friction_sampled):
    """On a short phase window the proof closes (about 30-60 s): dV/dt <= -eta there, and the
    independent model agrees at random points of the shell and window."""
    P = half_friction_sampled.P
    c_in, c_out, window = 1.0, 4.0, (0.0, 0.001)
    res = prove_shell(
        half_friction, "sfc-ff", P, c_in, c_out, window, 200_000, t_pieces=1, eta_required=0.4
    )
    assert res.proven and res.eta_per_s is not None and res.eta_per_s >= 0.4
    L = np.linalg.cholesky(P)
    rng = np.random.default_rng(2)
    for _ in range(300):
        u = rng.standard_normal(4)
        c = rng.uniform(c_in, c_out)
        x = np.linalg.solve(L.T, u / np.linalg.norm(u)) * np.sqrt(c)
        t = rng.uniform(*window)
        assert vdot(P, t, x, 0.5) <= -res.eta_per_s


def test_clipping_to_the_ball_keeps_every_point_of_the_shell():
    """clip_to_ball: every point of a box with |y|^2 <= r2 stays in the cut box; boxes that
    reach outside the ball get smaller."""
    from sfc_verify.certificate.proof import clip_to_ball

    rng = np.random.default_rng(7)
    lo = np.column_stack([np.zeros(500), rng.uniform(-2.2, 2.0, (500, 4))])
    hi = lo + np.column_stack([np.full(500, 0.01), rng.uniform(0.0, 1.0, (500, 4))])
    clo, chi = clip_to_ball(lo, hi, 4.0)
    assert np.all(clo >= lo) and np.all(chi <= hi)
    assert np.mean(np.any((clo > lo) | (chi < hi), axis=1)) > 0.2
    for _ in range(200):
        p = lo + (hi - lo) * rng.uniform(size=lo.shape)
        inside = np.sum(p[:, 1:] ** 2, axis=1) <= 4.0
        kept = np.all((clo <= p) & (p <= chi), axis=1)
        assert np.all(kept[inside])


def test_shell_coordinates_in_another_order():
    """T^T P T ~ I in any order; T is triangular in that order: x_(order[-1]) depends on y's last
    coordinate only; no order is the plain Cholesky T, bit for bit."""
    from sfc_verify.certificate.proof import shell_coordinates, shell_eps

    rng = np.random.default_rng(4)
    A = rng.standard_normal((4, 4))
    P = A @ A.T + 4 * np.eye(4)
    assert np.array_equal(shell_coordinates(P), np.linalg.inv(np.linalg.cholesky(P).T))
    for order in ((2, 0, 3, 1), (3, 2, 1, 0)):
        T = shell_coordinates(P, order)
        assert shell_eps(P, T) < 1e-12
        assert np.count_nonzero(T[order[-1]]) == 1 and T[order[-1], 3] != 0
        assert np.count_nonzero(T[order[0]]) == 4


def test_an_open_piece_reports_progress(half_friction, half_friction_sampled, monkeypatch):
    """While one t piece stays open the proof says how many boxes it has spent (every
    PROGRESS_S seconds; 0 here), not only when a piece closes."""
    import sfc_verify.certificate.proof as proof

    monkeypatch.setattr(proof, "PROGRESS_S", 0.0)
    heard: list[str] = []
    P = half_friction_sampled.P
    res = proof.prove_shell(
        half_friction, "sfc-ff", P, 1.0, 4.0, (3.0, 3.5), 12_000, t_pieces=1, progress=heard.append
    )
    assert not res.proven
    assert any(" open, " in m and "of 12000 boxes spent" in m for m in heard)


@pytest.mark.parametrize("n", [2, 3, 4, 6, 7])
def test_initial_grid_covers_the_ball_and_fits(n):
    """A t piece's first boxes tile [-R, R]^(2n) exactly, at most MAX_INITIAL_BOXES of them (a
    4-slab grid is 268 M boxes at 7 joints)."""
    from sfc_verify.certificate.proof import MAX_INITIAL_BOXES, _initial_boxes

    lo, hi = _initial_boxes(0.0, 0.01, 2.0, 2 * n)
    assert len(lo) <= MAX_INITIAL_BOXES
    assert np.all(lo[:, 0] == 0.0) and np.all(hi[:, 0] == 0.01)
    assert np.allclose(np.prod(hi[:, 1:] - lo[:, 1:], axis=1).sum(), 4.0 ** (2 * n))
    assert np.all(lo[:, 1:] >= -2.0) and np.all(hi[:, 1:] <= 2.0)
    if n <= 3:
        assert len(lo) == 4 ** (2 * n)  # the 2- and 3-joint proofs keep their grid
