"""sup_q lambda_max(M(q)) from the LDL' pivots of mu I - M
(sfc_verify.bounds.certificates.pivots_max).

The negated chain's recursion is checked against the symmetric elimination of Pinocchio's
mu I - M(q); the certified bound against the exact supremum of the bundled 2-DOF arm (closed
form, the whole chain as one segment) and against sampled and locally ascended maxima of xArm7
(7 joints, sup lambda_max ~ 2.23 kg m^2, where the eigenvalue search gives [2.23, 9.55])."""

from __future__ import annotations

import math

import numpy as np
import pytest
from robot_corpus import BY_ID
from scipy.optimize import minimize

from sfc_verify.bounds.certificates import pivots_max as pm
from sfc_verify.robot.model import RobotModel


def _bottom_up_pivots(A: np.ndarray) -> list[float]:
    A = A.copy()
    out = []
    for k in range(len(A) - 1, -1, -1):
        out.append(A[k, k])
        A[:k, :k] -= np.outer(A[:k, k], A[k, :k]) / A[k, k]
    return out


def _lam_max(robot: RobotModel, q: np.ndarray) -> float:
    return float(np.linalg.eigvalsh(robot.M(q))[-1])


def _sampled_max(robot: RobotModel, count: int, seed: int = 0) -> tuple[float, np.ndarray]:
    """The largest sampled lambda_max and its point."""
    Q = np.random.default_rng(seed).uniform(-math.pi, math.pi, (count, robot.n))
    lam = np.array([_lam_max(robot, q) for q in Q])
    return float(lam.max()), Q[int(np.argmax(lam))]


def _ascended_max(robot: RobotModel, count: int, seed: int = 0, starts: int = 3) -> float:
    """The largest lambda_max after a Nelder-Mead ascent from the best ``starts`` samples."""
    Q = np.random.default_rng(seed).uniform(-math.pi, math.pi, (count, robot.n))
    lam = np.array([_lam_max(robot, q) for q in Q])
    best = float(lam.max())
    for q0 in Q[np.argsort(lam)[-starts:]]:
        r = minimize(
            lambda q: -_lam_max(robot, q),
            q0,
            method="Nelder-Mead",
            options={"maxiter": 3000, "xatol": 1e-9, "fatol": 1e-13},
        )
        best = max(best, -float(r.fun))
    return best


@pytest.fixture(scope="module")
def xarm7() -> RobotModel:
    arm = BY_ID["xarm7"]
    return RobotModel.from_urdf(arm.path, arm.lock, arm.tip)


@pytest.mark.parametrize("name", ["ur5_6dof", "cicese_2dof"])
def test_negated_recursion_is_the_elimination_of_mu_minus_M(arms, name):
    robot = arms[name]
    ch = pm.NegatedPivots(robot.tree)
    rng = np.random.default_rng(4)
    for _ in range(5):
        q = rng.uniform(-math.pi, math.pi, robot.n)
        M = robot.M(q)
        mu = 1.3 * float(np.linalg.eigvalsh(M)[-1])
        ref = _bottom_up_pivots(mu * np.eye(robot.n) - M)
        got = ch.pivots_at(-mu, q)
        np.testing.assert_allclose(got, ref, rtol=1e-10, atol=1e-14)
        assert min(got) > 0


def test_two_link_arm_exact_supremum(cicese):
    """The bundled 2-DOF arm: M = A + cos(q2) B, sup lambda_max at q2 in {0, pi}; just above the
    exact supremum it is proven, just below it never."""
    lam = max(_lam_max(cicese, np.array([0.0, q2])) for q2 in (0.0, math.pi))
    b = pm.lambda_max_pivots(cicese.tree, lam, margins=(1e-6,))
    assert b is not None and b.cut is None
    assert lam < b.mu <= (1 + 1e-6) * lam * (1 + 1e-15)
    assert "LDL' pivots of mu I - M" in b.describe()
    log: list[str] = []
    assert pm.lambda_max_pivots(cicese.tree, lam, margins=(-1e-6,), loose=(), log=log) is None
    assert "resolution limit" in log[0]


def test_xarm7_upper_end_sound(xarm7):
    """xArm7: proven at (1 + 0.5) x the ascended maximum (the tip segment 7-5 below a rigid
    stand-in, joints 4-1 carrying it; about 6 000 boxes); above every sampled and ascended
    lambda_max."""
    ref = _ascended_max(xarm7, 2000)
    b = pm.lambda_max_pivots(xarm7.tree, ref, margins=(0.5,))
    assert b is not None and b.margin == 0.5 and b.cut is not None
    lam, _ = _sampled_max(xarm7, 3000, seed=9)
    assert lam < b.mu
    assert _ascended_max(xarm7, 1000, seed=5, starts=2) < b.mu


@pytest.mark.slow
def test_xarm7_upper_end_within_five_percent(xarm7):
    """xArm7 at (1 + 0.05) x the ascended maximum (about 63 000 boxes, 1-2 min)."""
    ref = _ascended_max(xarm7, 2000)
    b = pm.lambda_max_pivots(xarm7.tree, ref, margins=(0.05,))
    assert b is not None and b.mu <= 1.05 * ref * (1 + 1e-15)
    assert _ascended_max(xarm7, 2000, seed=3) < b.mu


def test_the_proof_rejects_mu_below_an_attained_value(xarm7):
    """On a box of 1e-3 rad around the best sampled point q*, the whole chain's pivots: a pivot
    fails for mu 0.1 % below lambda_max(M(q*)), and all are proven 2 % above it (the test can
    tell the two apart)."""
    lam, q = _sampled_max(xarm7, 2000)
    ch = pm.NegatedPivots(xarm7.tree)
    var = list(range(1, xarm7.n))
    lo, hi = q - 1e-3, q + 1e-3
    k, _ = ch._run(-0.999 * lam, lo, hi, xarm7.n - 1, 0, None, var)
    assert k is not None
    k, _ = ch._run(-1.02 * lam, lo, hi, xarm7.n - 1, 0, None, var)
    assert k is None
    # and the whole procedure proves nothing there
    log: list[str] = []
    assert (
        pm.lambda_max_pivots(xarm7.tree, lam, margins=(-0.001,), loose=(), max_boxes=5000, log=log)
        is None
    )
    assert log[0].startswith("nothing proven in")


def test_not_a_serial_chain_is_refused(cicese):
    from dataclasses import replace

    tree = replace(cicese.tree, parents=(-1, -1))
    log: list[str] = []
    assert pm.lambda_max_pivots(tree, 1.0, log=log) is None
    assert log[0].startswith("not run")


def test_robot_constant_route_on_xarm7(xarm7):
    """The route of robot_constants for lambda_max{M} of 7 joints: the pivots, the lower end
    attained on the URDF arm's own polynomials (a rigorous Rayleigh quotient at the ascended
    point), both variants the same result."""
    import importlib

    from sfc_verify.bounds.engine.search import Work

    rc = importlib.import_module("sfc_verify.bounds.robot_constants")
    polys = rc._polys(xarm7)
    use = polys.raw if polys.raw is not None else polys
    lower, ref = rc._attained_lambda_max(xarm7, use, samples=500)
    assert lower <= ref * (1 + 1e-12)
    lam, _ = _sampled_max(xarm7, 500)
    assert lower >= lam * (1 - 1e-12)  # the ascent only raises it
    why: list[str] = []
    out = rc._pivot_lambda_max(xarm7, use, Work(max_boxes=50_000), why, margins=(0.5,))
    assert out is not None and why == []
    tight = out["tight"]
    assert tight.certified and tight.sense == "max" and tight.method == "interval"
    assert tight.value == tight.upper and tight.upper <= 1.5 * tight.lower * (1 + 1e-6)
    assert tight.lower < tight.upper
    assert "LDL' pivots of mu I - M" in tight.note
    assert out["book"].value == tight.value
    # too small a budget: nothing proven, and the reason is given
    assert rc._pivot_lambda_max(xarm7, use, Work(max_boxes=50), why, margins=(0.5,)) is None
    assert why[-1].startswith("nothing proven in") and "budget 50" in why[-1]


def test_robot_constant_says_when_the_pivots_prove_nothing(xarm7):
    """lambda_max{M} of a 7-joint arm with too small a budget for the pivots: the eigenvalue
    search gives it, and its note says what the pivots did."""
    import importlib

    from sfc_verify.bounds.engine.search import Work

    rc = importlib.import_module("sfc_verify.bounds.robot_constants")
    polys = rc._polys(xarm7)

    def make_work(boxes: int | None = None) -> Work:
        return Work(max_boxes=200 if boxes is None else min(boxes, 200))

    out = rc._robot_constant("lambda_max_M", xarm7, polys, ["interval"], 0.01, 60.0, make_work)
    tight = out["tight"]
    assert tight.certified and "LDL' pivots of mu I - M" not in tight.note.split(";")[0]
    assert (
        "also tried: LDL' pivots of mu I - M (bounds/certificates/pivots_max.py): nothing proven "
        "in" in tight.note
    )


def test_the_fit_checks_the_rest_beyond_its_samples(xarm7):
    """The fitted stand-in (xArm7, tip 7-5, f = 0.05): the rest carrying it is positive on the
    samples and after the descent, which goes at least as low as the best sample."""
    tree = xarm7.tree
    ch = pm.NegatedPivots(tree)
    fc = pm.FloatChain(ch, tree)
    mu = 1.05 * 2.2295
    cut = pm.fit_stand_in(fc, tree, mu, 6, 4)
    assert cut is not None
    carry = fc.carry(4, -pm._rigid_np(*cut.stand_in, tree.axis[4]))
    Q = np.random.default_rng(0).uniform(-math.pi, math.pi, (500, tree.n))
    _, low = fc.run(Q, -mu, 3, 0, carry)
    worst = Q[int(np.argmin(low))]
    d = pm._descended_min(fc, mu, 4, carry, worst)
    assert 0 < d <= float(low.min())
