"""The cos/sin-lift polynomials: exact against Pinocchio, rigorous enclosures (Arb and NumPy
intervals)."""

from __future__ import annotations

import numpy as np
import pytest
from flint import arb

from sfc_verify.bounds.poly.lift import RobotPolys
from sfc_verify.bounds.poly.npinterval import CompiledFamily, icos_sin
from sfc_verify.bounds.poly.trigpoly import TrigPoly, cs_balls, down, ipow, up
from sfc_verify.resources import resolve_urdf
from sfc_verify.robot.model import RobotModel

ARMS = ["cicese_2dof", "ur5_3dof", "ur5_6dof"]


@pytest.fixture(scope="module", params=ARMS)
def arm(request):
    robot = RobotModel.from_urdf(resolve_urdf(request.param))
    return robot, RobotPolys.from_tree(robot.tree)


def test_polynomials_match_pinocchio(arm):
    robot, P = arm
    n = robot.n
    rng = np.random.default_rng(1)
    for q in rng.uniform(-4, 4, size=(3, n)):
        M = np.array([[P.M[i][j].eval_np(q) for j in range(n)] for i in range(n)])
        g = np.array([P.g[i].eval_np(q) for i in range(n)])
        np.testing.assert_allclose(M, robot.M(q), atol=1e-12)
        np.testing.assert_allclose(g, robot.g(q), atol=1e-11)
        if n <= 3:
            c = np.array(
                [[[P.c[i][j][k].eval_np(q) for k in range(n)] for j in range(n)] for i in range(n)]
            )
            np.testing.assert_allclose(c, robot.christoffel(q), atol=1e-12)
            D = np.array(
                [[[P.dM[k][i][j].eval_np(q) for j in range(n)] for i in range(n)] for k in range(n)]
            )
            np.testing.assert_allclose(D, robot.dM_dq(q), atol=1e-12)
            G = np.array([[P.dg[i][j].eval_np(q) for j in range(n)] for i in range(n)])
            np.testing.assert_allclose(G, robot.dg_dq(q), atol=1e-10)


def test_first_joint_does_not_enter_M(arm):
    _, P = arm
    assert 0 not in P.depends_on(P.M)


def test_cicese_structure():
    P = RobotPolys.from_tree(RobotModel.from_urdf(resolve_urdf("cicese_2dof")).tree)
    assert P.depends_on(P.M) == [1]  # q2 only
    assert P.depends_on(P.g) == [0, 1]


def test_reduction_modulo_circle():
    c, s = TrigPoly.cos(0), TrigPoly.sin(0)
    p = c * c + s * s - 1.0
    assert p.is_zero()
    q = (s * s * s).diff(0)  # 3 s^2 c = 3 c - 3 c^3
    x = 0.7
    assert abs(q.eval_np(np.array([x])) - 3 * np.sin(x) ** 2 * np.cos(x)) < 1e-14


def test_ipow_is_tight_and_encloses():
    x = arb(-0.5, 0.1)
    sq = ipow(x, 2)
    assert down(sq) >= 0.16 - 1e-9 and up(sq) <= 0.36 + 1e-9


def test_arb_and_numpy_enclosures_contain_samples(arm):
    robot, P = arm
    n = robot.n
    rng = np.random.default_rng(2)
    polys = [P.M[n - 1][n - 1], P.g[min(1, n - 1)], P.M[0][0]]
    fam = CompiledFamily(polys, list(range(n)))
    for _ in range(5):
        lo = rng.uniform(-3, 3, n)
        hi = lo + rng.uniform(0, 0.5, n)
        flo, fhi = fam.eval(lo[None], hi[None])
        cs = cs_balls([(a, b) for a, b in zip(lo, hi, strict=True)])
        X = rng.uniform(lo, hi, size=(2000, n))
        for k, p in enumerate(polys):
            vals = p.eval_np(X)
            ball = p.eval_arb(cs)
            assert down(ball) - 1e-12 <= vals.min() and vals.max() <= up(ball) + 1e-12
            assert flo[k, 0] - 1e-12 <= vals.min() and vals.max() <= fhi[k, 0] + 1e-12


def test_interval_cos_sin_cover_extrema():
    a = np.array([-0.1, 3.0, 1.5, -3.2])
    b = np.array([0.1, 3.3, 1.6, -3.0])
    clo, chi, slo, shi = icos_sin(a, b)
    t = np.linspace(a, b, 1001)
    assert np.all(clo <= np.cos(t).min(axis=0)) and np.all(chi >= np.cos(t).max(axis=0))
    assert np.all(slo <= np.sin(t).min(axis=0)) and np.all(shi >= np.sin(t).max(axis=0))
    assert chi[0] == 1.0 and clo[1] == -1.0 and shi[2] == 1.0
