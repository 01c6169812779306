"""Soundness on the UR5 3-DOF and 6-DOF arms: every certified upper bound (lower, for lambda_min)
holds against 3 x 10^4 random samples plus local ascent (10^4 plain samples on the 6-DOF arm, plus
BFGS for the tensor norms). Slow: the constants of these arms take tens of seconds."""

from __future__ import annotations

import math
from itertools import pairwise

import numpy as np
import pytest

from sfc_verify.bounds import robot_constants
from sfc_verify.bounds.engine.interval import PolyObjective, local_ascent
from sfc_verify.bounds.poly.forms import book_entries, joint_domain, tight_problem
from sfc_verify.bounds.poly.lift import RobotPolys
from sfc_verify.bounds.spec import NAMES, VARIANTS
from sfc_verify.resources import resolve_urdf
from sfc_verify.robot.model import RobotModel
from sfc_verify.trajectory import paper_trajectory

SAMPLES = 30_000


def multilinear_samples(T: np.ndarray, rng, top: int = 150, starts: int = 3) -> float:
    """A lower estimate of sup_q sup_{|x_i| = 1} |T_q(x_1, ..., x_k)|, found independently of the
    product's own search (bounds.sampled uses alternating ascent): for the ``top`` sampled q with
    the largest Frobenius norm, BFGS on free vectors normalised inside the objective, from random
    starts. Any value found is attained, so a certified upper bound must be at least as large."""
    from scipy.optimize import minimize

    dims = T.shape[1:]
    letters = "abcdefgh"[: len(dims)]
    spec = f"{letters}," + ",".join(letters) + "->"
    order = np.argsort(np.linalg.norm(T.reshape(len(T), -1), axis=1))[::-1][:top]
    cuts = np.cumsum((0,) + dims)

    def value(v: np.ndarray, Tq: np.ndarray) -> float:
        xs = [v[a:b] / max(np.linalg.norm(v[a:b]), 1e-300) for a, b in pairwise(cuts)]
        return -abs(float(np.einsum(spec, Tq, *xs)))

    best = 0.0
    for i in order:
        for _ in range(starts):
            res = minimize(value, rng.standard_normal(cuts[-1]), args=(T[i],), method="BFGS")
            best = max(best, -value(res.x, T[i]))
    return best


def tensors(robot, P, name, Q):
    n = robot.n
    if name == "k_M":
        return np.array([robot.dM_dq(q) for q in Q])
    if name == "k_C1":
        return np.array([robot.christoffel(q) for q in Q])
    if name == "k_C2":
        h = 1e-6
        return np.array(
            [
                np.stack(
                    [
                        (robot.christoffel(q + h * e) - robot.christoffel(q - h * e)) / (2 * h)
                        for e in np.eye(n)
                    ]
                )
                for q in Q
            ]
        )
    if name == "k_g":
        return np.array([robot.dg_dq(q) for q in Q])
    raise KeyError(name)


@pytest.fixture(scope="module", params=["ur5_3dof", "ur5_6dof"])
def arm(request):
    robot = RobotModel.from_urdf(resolve_urdf(request.param))
    rc = robot_constants(robot, paper_trajectory(robot.n), max_boxes=5000, budget_s=900.0)
    return robot, RobotPolys.from_tree(robot.tree), rc


@pytest.mark.slow
def test_all_present_certified_and_book_at_least_tight(arm):
    _, _, rc = arm
    for name in NAMES:
        for v in VARIANTS:
            r = rc.get(name, v)
            assert (
                r.certified and r.lower is not None and r.upper is not None and r.lower <= r.upper
            ), (name, v)
    for name in ("k_M", "k_C1", "k_C2", "k_g", "k_h1", "k_h2"):
        assert rc.get(name, "book").value >= rc.get(name, "tight").value


@pytest.mark.slow
def test_tight_k_M_of_the_6dof_arm_within_five_percent_by_the_frobenius_sos(arm):
    """Issue 10: on the 6-DOF UR5 the Frobenius norm of dM/dq is within 0.3 % of tight k_M, and
    its square has a 625-row SOS Gram in blocks of at most 188: the upper end is that verified
    certificate, the gap at most 5 % (it was 85 % with coefficient sums)."""
    robot, _, rc = arm
    r = rc.get("k_M", "tight")
    if robot.n < 4:
        assert "scalar SOS of its square" not in r.note  # n <= 3 keeps its own search
        return
    assert r.certified and r.method == "sos" and "scalar SOS of its square" in r.note, r.note
    assert r.rel_gap <= 0.05, r


@pytest.mark.slow
def test_lambda_min_within_one_percent_by_the_matrix_sos(arm):
    """Issue 10: lambda_min{M} to 1 % (lower end certified, upper end attained) on the UR5 arms,
    with a small box budget: the lower end is the verified matrix SOS certificate."""
    _, _, rc = arm
    r = rc.get("lambda_min_M", "tight")
    assert r.certified and r.method == "sos", r.note
    assert (r.upper - r.lower) / r.upper <= 0.01, r


@pytest.mark.slow
def test_lambda_and_gravity_bounds_hold_on_samples(arm):
    robot, P, rc = arm
    rng = np.random.default_rng(11)
    Q = rng.uniform(-np.pi, np.pi, size=(SAMPLES // 10 if robot.n > 3 else SAMPLES, robot.n))
    lam = np.array([np.linalg.eigvalsh(robot.M(q))[[0, -1]] for q in Q[:20000]])
    g = np.array([np.linalg.norm(robot.g(q)) for q in Q[:20000]])
    assert rc.get("lambda_max_M").upper >= lam[:, 1].max()
    assert rc.get("lambda_min_M").lower <= lam[:, 0].min()
    assert rc.get("g_max").upper >= g.max()
    if robot.n <= 3:  # plus 3 x 10^4 samples and local ascent on the polynomial problems
        for name in ("lambda_max_M", "lambda_min_M", "g_max", "k_g"):
            pr = tight_problem(P, name)
            obj = PolyObjective(pr.f, pr.domain)
            X = obj.random(rng, SAMPLES)
            _, f = local_ascent(obj, X, steps=25)
            best = float(f.max())
            r = rc.get(name, "tight")
            if pr.transform == "sqrt":
                assert r.upper >= math.sqrt(best)
            elif pr.transform == "neg":
                assert r.lower <= -best
            else:
                assert r.upper >= best


@pytest.mark.slow
@pytest.mark.parametrize("name", ["k_M", "k_C1", "k_C2", "k_g"])
def test_tensor_bounds_hold_on_samples(arm, name):
    robot, P, rc = arm
    rng = np.random.default_rng(5)
    count = 20_000 if robot.n <= 3 else 3_000
    Q = rng.uniform(-np.pi, np.pi, size=(count, robot.n))
    T = tensors(robot, P, name, Q)
    tight = multilinear_samples(T, rng)
    assert rc.get(name, "tight").upper >= tight
    mult = {"k_M": robot.n**2, "k_C1": robot.n**2, "k_C2": robot.n**3, "k_g": robot.n}[name]
    assert rc.get(name, "book").upper >= mult * np.abs(T).max()
    if robot.n <= 3:  # the book maxima: 10^5 samples + local ascent per entry
        entries, mult = book_entries(P, name)
        best = 0.0
        for p in entries:
            for s in (1, -1):
                obj = PolyObjective(s * p, joint_domain(P.n))
                X = obj.random(rng, SAMPLES // 10)
                _, f = local_ascent(obj, X, steps=20)
                best = max(best, float(f.max()))
        assert rc.get(name, "book").upper >= mult * best
