"""Matrix SOS lower bounds of inf lambda_min(M(q)) (bounds/sos_matrix.py): the detected sign
symmetries hold on Pinocchio's M at random q, the verified lower end lies below every sampled
eigenvalue and close to the minimum, the rigorous PD test rejects what is not PD, and
robot_constants uses the certificate for n >= 3."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

from sfc_verify.bounds.lift import RobotPolys
from sfc_verify.bounds.sos_matrix import (
    gram_layout,
    lambda_min_certificate,
    psd_exact,
    psd_verified,
    sign_symmetries,
)
from sfc_verify.bounds.trigpoly import pruning
from sfc_verify.resources import resolve_urdf
from sfc_verify.robot.model import RobotModel


@pytest.fixture(scope="module")
def ur5_3():
    robot = RobotModel.from_urdf(resolve_urdf("ur5_3dof"))
    with pruning(1e-14):
        polys = RobotPolys.from_tree(robot.tree)
    return robot, polys


def _act(sym, q: np.ndarray) -> np.ndarray:
    out = q.copy()
    for v, fc, fs in sym.flips:
        out[v] = {(0, 1): -q[v], (1, 0): np.pi - q[v], (1, 1): q[v] + np.pi}[(fc, fs)]
    return out


def test_detected_symmetries_hold_on_the_mass_matrix(ur5_3):
    robot, polys = ur5_3
    syms = sign_symmetries(polys.M)
    assert syms, "UR5's M has sign symmetries (q2 -> q2 + pi, ...)"
    rng = np.random.default_rng(0)
    for sym in syms:
        D = np.diag([(-1.0) ** e for e in sym.signs])
        for q in rng.uniform(-np.pi, np.pi, (20, robot.n)):
            np.testing.assert_allclose(robot.M(_act(sym, q)), D @ robot.M(q) @ D, atol=1e-12)


def test_a_false_symmetry_is_not_detected():
    """Negative control: S = [[2 + c0, s0 / 10], [s0 / 10, 1]] has q1 -> -q1 with D = diag(1, -1);
    a c0 / 5 added off the diagonal breaks it (and every other sign action)."""
    from sfc_verify.bounds.trigpoly import TrigPoly

    c0, s0 = TrigPoly.cos(0), TrigPoly.sin(0)
    S = [[2.0 + c0, 0.1 * s0], [0.1 * s0, TrigPoly.const(1.0)]]
    assert [(x.flips, x.signs) for x in sign_symmetries(S)] in (
        [(((0, 0, 1),), (0, 1))],
        [(((0, 0, 1),), (1, 0))],
    )
    S[0][1] = S[1][0] = 0.1 * s0 + 0.2 * c0
    assert sign_symmetries(S) == []


def test_certificate_is_below_every_sample_and_tight(ur5_3):
    robot, polys = ur5_3
    cert = lambda_min_certificate(polys.M)
    assert cert is not None
    assert cert.gram == gram_layout(polys.M).size
    rng = np.random.default_rng(1)

    def lam(q):
        return float(np.linalg.eigvalsh(robot.M(q))[0])

    Q = rng.uniform(-np.pi, np.pi, (5_000, robot.n))
    vals = np.array([lam(q) for q in Q])
    best = float(vals.min())
    for i in np.argsort(vals)[:5]:  # local refinement, independent of the certificate
        res = minimize(lam, Q[i], method="Nelder-Mead", options={"xatol": 1e-9, "fatol": 1e-14})
        best = min(best, float(res.fun))
    assert cert.lower <= best
    assert cert.lower >= best * (1 - 1e-4), (cert.lower, best)
    assert 0 <= cert.rho < 1e-6


def test_certificate_without_symmetry_blocks_is_valid_too(ur5_3):
    """One Gram block (what an arm without sign symmetries gets, e.g. SO-100) gives the bound of
    the symmetry-adapted blocks (to 1e-6 relative)."""
    _, polys = ur5_3
    full = lambda_min_certificate(polys.M, use_symmetry=False)
    blocked = lambda_min_certificate(polys.M)
    assert full is not None and blocked is not None
    assert len(full.blocks) == 1 and full.symmetries == []
    assert abs(full.lower - blocked.lower) <= 1e-6 * blocked.lower


def test_rigorous_pd_test_rejects_what_is_not_positive_definite():
    rng = np.random.default_rng(2)
    A = rng.standard_normal((30, 30))
    P = A @ A.T + 30 * np.eye(30)
    assert psd_verified(P, 1e-6) and psd_exact(P)
    lam, V = np.linalg.eigh(P)
    lam[0] = -1e-9  # one tiny negative eigenvalue
    N = (V * lam) @ V.T
    N = 0.5 * (N + N.T)
    assert not psd_verified(N, 1e-12)
    assert not psd_exact(N)
    assert not psd_verified(np.array([[1.0, np.nan], [np.nan, 1.0]]), 1e-12)
    assert not psd_verified(np.array([[1.0, 0.5], [0.4, 1.0]]), 1e-12)  # not symmetric


def test_robot_constants_take_the_lower_end_from_the_certificate(ur5_3):
    from sfc_verify.bounds import robot_constants

    robot, _ = ur5_3
    rc = robot_constants(robot, None, rel_tol=1e-2, max_boxes=2000)
    r = rc.get("lambda_min_M", "tight")
    assert r.certified and r.method == "sos", r.note
    assert r.lower <= r.upper and (r.upper - r.lower) / r.upper < 1e-3, r
    assert "matrix SOS" in r.note and "attained" in r.note
    without = robot_constants(robot, None, rel_tol=1e-2, max_boxes=2000, methods=["interval"])
    w = without.get("lambda_min_M", "tight")
    assert w.method == "interval" and w.lower < r.lower


def test_blocks_above_the_limit_are_not_attempted(ur5_3):
    """A Gram block larger than max_block gives no certificate (and no solver run): the caller
    keeps the search's lower end and says why."""
    _, polys = ur5_3
    assert max(gram_layout(polys.M).block_sizes) == 6
    assert lambda_min_certificate(polys.M, max_block=5) is None
    assert lambda_min_certificate(polys.M, max_block=6) is not None
