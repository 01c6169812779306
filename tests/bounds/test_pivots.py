"""lambda_min{M} from the LDL' pivots of M - mu I (sfc_verify.bounds.certificates.pivots).

The recursion is checked against the symmetric elimination of Pinocchio's M(q) - mu I from the
last joint upwards; the Taylor-model enclosures against the float recursion at points inside the
box; the scaled positive-definiteness test on matrices with known spectra; the certified bound
against the exact infimum of the bundled 2-DOF arm (closed form) and against sampled minima of
xArm7 and Panda (7 joints, lambda_min 1.345e-4 and 4.397e-3 kg m^2, where the eigenvalue search
gives 0)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from flint import arb, arb_mat
from robot_corpus import BY_ID

from sfc_verify.bounds.certificates import pivots as pv
from sfc_verify.robot.model import RobotModel


def _bottom_up_pivots(M: np.ndarray, mu: float) -> list[float]:
    A = M - mu * np.eye(len(M))
    out = []
    for k in range(len(M) - 1, -1, -1):
        out.append(A[k, k])
        A[:k, :k] -= np.outer(A[:k, k], A[k, :k]) / A[k, k]
    return out


@pytest.fixture(scope="module")
def xarm7() -> RobotModel:
    arm = BY_ID["xarm7"]
    return RobotModel.from_urdf(arm.path, arm.lock, arm.tip)


def _sampled_min(robot: RobotModel, count: int, seed: int = 0) -> np.ndarray:
    Q = np.random.default_rng(seed).uniform(-math.pi, math.pi, (count, robot.n))
    return np.array([np.linalg.eigvalsh(robot.M(q))[0] for q in Q])


@pytest.mark.parametrize("name", ["ur5_6dof", "ur5_3dof"])
def test_recursion_is_the_bottom_up_elimination(arms, name):
    robot = arms[name]
    ch = pv.ChainPivots(robot.tree)
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(-math.pi, math.pi, robot.n)
        mu = 0.3 * float(np.linalg.eigvalsh(robot.M(q))[0])
        ref = _bottom_up_pivots(robot.M(q), mu)
        got = ch.pivots_at(mu, q)
        np.testing.assert_allclose(got, ref, rtol=1e-10, atol=1e-14)


def test_taylor_models_enclose_the_recursion(xarm7):
    """The articulated inertia of the wrist segment over a box contains its float values at
    points of the box (to the float recursion's round-off)."""
    ch = pv.TaylorPivots(xarm7.tree)
    fc = pv.FloatChain(ch, xarm7.tree)
    mu = 1.2e-4
    rng = np.random.default_rng(1)
    for r in (1e-3, 0.02, 0.05):
        q0 = rng.uniform(-math.pi, math.pi, xarm7.n)
        lo, hi = q0 - r, q0 + r
        k, Ia = ch._run(mu, lo, hi, 6, 4, None, [5, 6])
        assert k is None and Ia is not None
        mid, rad = pv._mid_rad(Ia.V)
        Q = rng.uniform(lo, hi, (200, xarm7.n))
        Q[0], Q[1] = lo, hi
        pts, low = fc.run(Q, mu, 6, 4, None)
        assert np.all(low > 0)
        slack = 1e-9 * np.abs(pts).max()
        assert np.all(np.abs(pts - mid) <= rad + slack)


def _ball(a: np.ndarray, r: float = 0.0) -> arb_mat:
    return arb_mat([[arb(float(x), r) if r else arb(float(x)) for x in row] for row in a])


def test_positive_definite_scaled_test():
    rng = np.random.default_rng(0)
    Q, _ = np.linalg.qr(rng.normal(size=(6, 6)))
    spd = Q @ np.diag([1e-4, 1e-2, 0.1, 1.0, 2.0, 3.0]) @ Q.T
    spd = 0.5 * (spd + spd.T)
    assert pv.positive_definite(_ball(spd))
    assert pv.positive_definite(_ball(spd, 1e-7))
    # a ball that contains a singular matrix
    assert not pv.positive_definite(_ball(spd, 1e-3))
    indefinite = Q @ np.diag([-1e-6, 1e-2, 0.1, 1.0, 2.0, 3.0]) @ Q.T
    assert not pv.positive_definite(_ball(0.5 * (indefinite + indefinite.T)))
    # large and small directions: an off-diagonal radius counts against sqrt(d_i d_j) (Weyl's
    # bound would need a radius below 1e-4 here)
    coupled = arb_mat([[arb(1e-4), arb(0, 5e-4)], [arb(0, 5e-4), arb(10.0)]])
    assert pv.positive_definite(coupled)
    too = arb_mat([[arb(1e-4), arb(0, 4e-2)], [arb(0, 4e-2), arb(10.0)]])  # det < 0 inside
    assert not pv.positive_definite(too)


def test_two_link_arm_exact_infimum(cicese):
    """The bundled 2-DOF arm: M = A + cos(q2) B, inf lambda_min at q2 in {0, pi}."""
    lam = min(float(np.linalg.eigvalsh(cicese.M(np.array([0.0, q2])))[0]) for q2 in (0, math.pi))
    b = pv.lambda_min_pivots(cicese.tree, lam)
    assert b is not None and b.fraction == pv.FRACTIONS[0]
    assert b.mu <= lam and b.mu >= 0.99 * lam * (1 - 1e-15)
    # just below the exact infimum it is still proven; above it, never
    below = pv.lambda_min_pivots(cicese.tree, lam, fractions=(1 - 1e-6,))
    assert below is not None and below.mu < lam
    assert pv.lambda_min_pivots(cicese.tree, lam, fractions=(1.0 + 1e-6,), max_boxes=20_000) is None


def test_xarm7_lower_end_within_one_percent_and_sound(xarm7):
    lam = _sampled_min(xarm7, 2000)
    b = pv.lambda_min_pivots(xarm7.tree, float(lam.min()))
    assert b is not None
    assert b.mu >= 0.99 * lam.min() * (1 - 1e-15)
    assert np.all(b.mu <= _sampled_min(xarm7, 2000, seed=7))
    assert b.mu <= lam.min()
    assert "LDL' pivots of M - mu I" in b.describe()


def test_panda_lower_end_sound():
    """Panda (fingers held): the stand-ins along the joint axes; mu = 0.9 x the sampled minimum
    (4.397e-3 kg m^2), below every sampled value."""
    arm = BY_ID["panda"]
    robot = RobotModel.from_urdf(arm.path, arm.lock, arm.tip)
    lam = _sampled_min(robot, 2000)
    b = pv.lambda_min_pivots(robot.tree, float(lam.min()), max_boxes=50_000)
    assert b is not None and b.fraction >= 0.9
    assert np.all(b.mu <= _sampled_min(robot, 2000, seed=11))


def test_not_a_serial_chain_is_refused(cicese):
    from dataclasses import replace

    tree = replace(cicese.tree, parents=(-1, -1))
    assert not pv.serial_revolute(tree)
    assert pv.lambda_min_pivots(tree, 1.0) is None


def test_robot_constant_route_on_xarm7(xarm7):
    """The route of robot_constants for 7 joints: pivots first, upper end attained on the URDF
    arm's own polynomials (a rigorous Rayleigh quotient), both variants the same result."""
    import importlib

    from sfc_verify.bounds.engine.search import Work

    rc = importlib.import_module("sfc_verify.bounds.robot_constants")
    polys = rc._polys(xarm7)
    use = polys.raw if polys.raw is not None else polys
    upper = rc._attained_lambda_min(xarm7, use, samples=500)
    assert upper >= _sampled_min(xarm7, 500).min() * (1 - 1e-12)
    out = rc._pivot_lambda_min(xarm7, use, None, Work(max_boxes=100_000))
    assert out is not None
    tight = out["tight"]
    assert tight.certified and tight.sense == "min" and tight.method == "interval"
    assert tight.value == tight.lower and tight.lower >= 0.99 * tight.upper * (1 - 1e-15)
    assert "LDL' pivots of M - mu I" in tight.note
    assert out["book"].value == tight.value


def test_a_failed_pivot_proof_says_why():
    """With too small a budget nothing is proven: None, and the log line the constant's note
    carries names the boxes spent and the budget (no silent fallback to the eigenvalue search)."""
    arm = BY_ID["xarm7"]
    robot = RobotModel.from_urdf(str(arm.path))
    log: list[str] = []
    assert pv.lambda_min_pivots(robot.tree, 1.345e-4, max_boxes=50, log=log) is None
    assert len(log) == 1 and log[0].startswith("nothing proven in") and "budget 50" in log[0]
