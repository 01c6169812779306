"""Soundness on the paper's arm and on two example-robot-data arms: SO-100 (gripper held: 5 joints,
no sign symmetries, the matrix SOS in one Gram block) and Kinova (6 joints, the lambda_min and
lambda_max certificates from SCS on blocks of 40-144 rows): no value found by an estimator
independent of the product's search (Pinocchio, 10^4 random q plus local refinement with SciPy;
BFGS over free vectors for the multilinear maps) lies outside a certified enclosure. The bundled
UR5 arms have the same checks in test_larger_arms.py. Z1 and xArm7 are not run here: their
constants take minutes (see the closing notes of issue 10). Slow (small work budgets here;
soundness does not depend on the budget)."""

from __future__ import annotations

import importlib.metadata
from itertools import pairwise
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import minimize

from sfc_verify.bounds import robot_constants
from sfc_verify.resources import resolve_urdf
from sfc_verify.robot.model import RobotModel

SAMPLES = 10_000
ERD = {"so100": "so100.urdf", "kinova": "kinova.urdf"}
#: Joints held as a user would (the grippers).
LOCK = {"so100": {"gripper": 0.0}}


def erd_urdf(name: str) -> Path | None:
    """An example-robot-data URDF, found through the installed distribution."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        return None
    for f in dist.files or []:
        if str(f).endswith("/" + ERD[name]):
            return Path(str(dist.locate_file(f)))
    return None


ARMS = ["cicese_2dof", "so100", "kinova"]


def load(name: str) -> RobotModel:
    if name in ERD:
        path = erd_urdf(name)
        if path is None:
            pytest.skip("example-robot-data is not installed")
        return RobotModel.from_urdf(path, LOCK.get(name))
    return RobotModel.from_urdf(resolve_urdf(name))


@pytest.fixture(scope="module", params=ARMS)
def arm(request):
    robot = load(request.param)
    boxes = 20_000 if robot.n <= 3 else (3_000 if robot.n <= 6 else 600)
    rc = robot_constants(robot, None, rel_tol=0.01, max_boxes=boxes, budget_s=900.0)
    return robot, rc


def _refine(f, q0: np.ndarray) -> float:
    """max of f by Nelder-Mead from q0 (independent of the product's search)."""
    res = minimize(lambda q: -f(q), q0, method="Nelder-Mead", options={"maxiter": 400})
    return max(f(q0), -float(res.fun))


def _scalar_sup(robot: RobotModel, f, rng) -> float:
    Q = rng.uniform(-np.pi, np.pi, (SAMPLES, robot.n))
    vals = np.array([f(q) for q in Q])
    best = float(vals.max())
    for i in np.argsort(vals)[-5:]:
        best = max(best, _refine(f, Q[i]))
    return best


def _tensor_sup(T_of_q, robot: RobotModel, rng, count: int = 300) -> float:
    """sup over q and unit vectors of |T(q)(x_1, ..., x_k)|: the 20 largest-Frobenius samples of
    ``count`` random q, BFGS over free vectors normalised inside the objective."""
    Q = rng.uniform(-np.pi, np.pi, (count, robot.n))
    Ts = [T_of_q(q) for q in Q]
    order = np.argsort([-np.linalg.norm(T) for T in Ts])[:20]
    best = 0.0
    for i in order:
        T = Ts[i]
        dims = T.shape
        cuts = np.cumsum((0,) + dims)
        letters = "abcd"[: len(dims)]
        spec = f"{letters}," + ",".join(letters) + "->"

        def val(v, T=T, cuts=cuts, spec=spec):
            xs = [v[a:b] / max(np.linalg.norm(v[a:b]), 1e-300) for a, b in pairwise(cuts)]
            return -abs(float(np.einsum(spec, T, *xs)))

        for _ in range(2):
            res = minimize(val, rng.standard_normal(cuts[-1]), method="BFGS")
            best = max(best, -val(res.x))
    return best


def _dc(robot: RobotModel, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    return np.stack(
        [
            (robot.christoffel(q + h * e) - robot.christoffel(q - h * e)) / (2 * h)
            for e in np.eye(robot.n)
        ]
    )


@pytest.mark.slow
def test_eigenvalues_and_gravity_inside_the_enclosures(arm):
    robot, rc = arm
    rng = np.random.default_rng(0)
    lmax = _scalar_sup(robot, lambda q: float(np.linalg.eigvalsh(robot.M(q))[-1]), rng)
    lmin = -_scalar_sup(robot, lambda q: -float(np.linalg.eigvalsh(robot.M(q))[0]), rng)
    gmax = _scalar_sup(robot, lambda q: float(np.linalg.norm(robot.g(q))), rng)
    kg = _scalar_sup(robot, lambda q: float(np.linalg.norm(robot.dg_dq(q), 2)), rng)
    for name, val in (("lambda_max_M", lmax), ("g_max", gmax), ("k_g", kg)):
        r = rc.get(name, "tight")
        assert r.certified and r.upper >= val * (1 - 1e-9), (name, r, val)
    r = rc.get("lambda_min_M", "tight")
    assert r.certified and r.lower <= lmin * (1 + 1e-9), (r, lmin)
    # the attained ends are values some configuration reaches (within sampling's reach)
    assert rc.get("lambda_max_M", "tight").lower <= lmax * (1 + 1e-6)
    assert rc.get("g_max", "tight").lower <= gmax * (1 + 1e-6)


@pytest.mark.slow
def test_tensor_norms_and_book_values_inside_the_enclosures(arm):
    robot, rc = arm
    rng = np.random.default_rng(1)
    n = robot.n
    for name, T_of_q, mult in (
        ("k_M", robot.dM_dq, n**2),
        ("k_C1", robot.christoffel, n**2),
        ("k_C2", lambda q: _dc(robot, q), n**3),
        ("k_g", robot.dg_dq, n),
    ):
        tight = rc.get(name, "tight")
        book = rc.get(name, "book")
        est = _tensor_sup(T_of_q, robot, rng, count=150 if n > 3 else 300)
        assert tight.certified and tight.upper >= est * (1 - 1e-6), (name, tight, est)
        Q = rng.uniform(-np.pi, np.pi, (300, n))
        ent = max(float(np.abs(T_of_q(q)).max()) for q in Q)
        assert book.certified and book.upper >= mult * ent * (1 - 1e-6), (name, book, ent)
        assert book.value >= tight.value
