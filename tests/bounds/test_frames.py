"""Near-exact frames rounded (sfc_verify.bounds.poly.frames): which rotations are rounded, and that
the
rounded polynomials with their carried difference bound still enclose the URDF arm itself.

The reference is Pinocchio on the unrounded URDF (M, g, dM/dq, the Christoffel symbols), sampled:
no sampled value may lie outside stored value +- tail, and each check also asserts that without
the carried bound it would fail (the rounding is visible above the lift's own pruning tail). Arms:
xArm7 (``rpy="-1.5708"``, 3.67e-6 off) and a synthetic 3-DOF arm (the bundled ur5_3dof with joint
2's rpy written 1.5708 and joint 3's frame turned by -1.57079 about z)."""

from __future__ import annotations

import importlib
from pathlib import Path

import numpy as np
import pytest
from robot_corpus import BY_ID

from sfc_verify.bounds.poly.frames import ROUND_MAX, nearest_signed_permutation, round_frames
from sfc_verify.bounds.poly.lift import RobotPolys
from sfc_verify.bounds.poly.trigpoly import pruning
from sfc_verify.resources import resolve_urdf
from sfc_verify.robot.model import RobotModel

rc_mod = importlib.import_module("sfc_verify.bounds.robot_constants")
PRUNE = rc_mod.PRUNE_REL
#: float evaluation of the stored midpoint polynomial vs Pinocchio's float arithmetic (absolute,
#: kg m^2 or N m): round-off of both, far below the tails checked (>= 1e-6 here).
FLOAT_SLACK = 1e-10


def synthetic(tmp: Path) -> RobotModel:
    src = Path(resolve_urdf("ur5_3dof")).read_text()
    a = '<origin xyz="0 0 0.089159" rpy="1.5707963267949 0 0"/>'
    b = '<origin xyz="-0.425 0 0" rpy="0 0 0"/>'
    assert src.count(a) == 1 and src.count(b) == 1
    s = src.replace(a, '<origin xyz="0 0 0.089159" rpy="1.5708 0 0"/>')
    s = s.replace(b, '<origin xyz="-0.425 0 0" rpy="0 0 -1.57079"/>')
    path = tmp / "ur5_3dof_perturbed.urdf"
    path.write_text(s)
    return RobotModel.from_urdf(path)


def xarm7() -> RobotModel:
    try:
        arm = BY_ID["xarm7"]
        return RobotModel.from_urdf(arm.path)
    except Exception:  # noqa: BLE001 - example-robot-data missing
        pytest.skip("example-robot-data is not installed")


@pytest.fixture(scope="module", params=["synthetic", "xarm7"])
def arm(request, tmp_path_factory):
    robot = (
        synthetic(tmp_path_factory.mktemp("frames")) if request.param == "synthetic" else xarm7()
    )
    return request.param, robot, RobotPolys.from_tree_rounded(robot.tree, PRUNE)


def test_nearest_signed_permutation():
    R = np.array([[1.0, 0.0, 0.0], [0.0, 3.7e-6, 1.0], [0.0, -1.0, 3.7e-6]])
    assert np.array_equal(nearest_signed_permutation(R), [[1, 0, 0], [0, 0, 1], [0, -1, 0]])
    c, s = np.cos(0.8), np.sin(0.8)  # rounds to [[1, -1, 0], [1, 1, 0], [0, 0, 1]]
    assert nearest_signed_permutation(np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])) is None


def test_exact_frames_are_left_alone():
    """Panda's pi/2 and the bundled UR5's 1.5707963267949 are exact to 1e-15: nothing rounded,
    the very same tree (so the same polynomials, bit for bit)."""
    for robot in (
        RobotModel.from_urdf(resolve_urdf("ur5_6dof")),
        RobotModel.from_urdf(BY_ID["panda"].path, BY_ID["panda"].lock),
    ):
        tree, how = round_frames(robot.tree)
        assert tree is robot.tree and not how and how.describe() == ""


def test_xarm7_frames_rounded():
    tree, how = round_frames(xarm7().tree)
    assert how.joints == (1, 2, 3, 4, 5, 6)
    assert 3.6e-6 < how.max_change < 3.7e-6 <= ROUND_MAX
    for R in tree.placement_R:
        assert set(np.unique(R)) <= {-1.0, 0.0, 1.0}


def test_rounding_shrinks_the_lift(arm):
    name, robot, P = arm
    assert P.raw is not None and P.rounding
    n = robot.n
    count = sum(len(P.M[i][j].terms) for i in range(n) for j in range(i + 1))
    raw = sum(len(P.raw.M[i][j].terms) for i in range(n) for j in range(i + 1))
    assert count < raw
    if name == "xarm7":
        assert (raw, count) == (11345, 2315)
        # the carried bound of ||M_raw - M_rounded||_F: Fourier-basis coefficient sums (6.35e-5;
        # monomial sums alone: 1.53e-4; sampled: 9.3e-6)
        fro = float(np.sqrt(sum(P.M[i][j].tail ** 2 for i in range(n) for j in range(n))))
        assert 9.3e-6 < fro < 6.4e-5


def _samples(robot: RobotModel, count: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-np.pi, np.pi, (count, robot.n))


def _check(q: np.ndarray, ref: np.ndarray, polys, alone) -> None:
    """ref (N, ...) exact values at the samples q (N, n); polys / alone: nested lists of TrigPoly
    of the same shape, the carried ones and the rounded arm's own (no carried bound)."""
    P = np.array(polys, dtype=object).ravel()
    A = np.array(alone, dtype=object).ravel()
    worst_ratio, visible = 0.0, False
    Q = ref.shape[0]
    R = ref.reshape(Q, -1)
    for e, (p, a) in enumerate(zip(P, A, strict=True)):
        dev = np.abs(R[:, e] - p.eval_np(q).reshape(-1)) if p.terms else np.abs(R[:, e])
        worst_ratio = max(worst_ratio, float(dev.max()) / (p.tail + FLOAT_SLACK))
        visible |= float(dev.max()) > a.tail + FLOAT_SLACK
    assert worst_ratio <= 1.0, worst_ratio
    assert visible  # without the carried bound some sampled value would fall outside


def test_tails_enclose_the_urdf_arm(arm):
    """M, g, dM/dq and c_ijk of the URDF arm (Pinocchio) at sampled q lie within the rounded
    polynomials' stored values +- tail."""
    name, robot, P = arm
    rounded_tree, _ = round_frames(robot.tree)
    with pruning(PRUNE):
        alone = RobotPolys.from_tree(rounded_tree)
    q = _samples(robot, 60 if name == "xarm7" else 300)
    _check(q, np.array([robot.M(x) for x in q]), P.M, alone.M)
    _check(q, np.array([robot.g(x) for x in q]), P.g, alone.g)
    # dM_dq(q)[k, i, j] = dM_ij / dq_k, as RobotPolys.dM[k][i][j]
    _check(q, np.array([robot.dM_dq(x) for x in q]), P.dM, alone.dM)
    # christoffel(q)[i, j, k] = c_ijk, as RobotPolys.c[i][j][k]
    _check(q, np.array([robot.christoffel(x) for x in q]), P.c, alone.c)


def _sampled_extremes(robot: RobotModel, count: int) -> dict[str, tuple[float, float]]:
    """(min, max) over sampled q of the URDF arm's lambda{M}, ||g||, ||dg/dq||_2 (Pinocchio)."""
    q = _samples(robot, count, seed=1)
    eig = np.array([np.linalg.eigvalsh(robot.M(x))[[0, -1]] for x in q])
    gn = np.array([np.linalg.norm(robot.g(x)) for x in q])
    kg = np.array([np.linalg.norm(robot.dg_dq(x), 2) for x in q])
    return {
        "lambda_min_M": (float(eig[:, 0].min()), float(eig[:, 0].max())),
        "lambda_max_M": (float(eig[:, 1].min()), float(eig[:, 1].max())),
        "g_max": (float(gn.min()), float(gn.max())),
        "k_g": (float(kg.min()), float(kg.max())),
    }


def test_constants_of_the_rounded_synthetic_arm_enclose_the_urdf_arm(tmp_path):
    """Every certified robot constant of the perturbed 3-DOF arm (computed on its rounded frames,
    lambda_min{M} on its own polynomials) against Pinocchio on the URDF: no sampled value above a
    certified upper end of a supremum, none below the lower end of lambda_min; the notes say
    which polynomials were used."""
    from sfc_verify.bounds.methods.sampled import numeric_tensor_sample

    robot = synthetic(tmp_path)
    rc = rc_mod.robot_constants(robot, None, rel_tol=0.01, max_boxes=3000, budget_s=300.0)
    ext = _sampled_extremes(robot, 3000)
    for name in ("lambda_max_M", "g_max", "k_g", "k_M", "k_C1", "k_C2"):
        r = rc.get(name)
        assert r.certified and r.upper is not None
        assert "rounded to exact axis permutations" in r.note
        top = ext[name][1] if name in ext else numeric_tensor_sample(robot, name, 400)
        assert top <= r.upper, (name, top, r.upper)
        assert r.lower is not None and r.lower <= r.upper
    lam = rc.get("lambda_min_M")
    assert lam.certified and lam.lower is not None
    assert "URDF arm's own polynomials" in lam.note
    assert lam.lower <= ext["lambda_min_M"][0]
    # tight enough that a missing difference bound could show: gaps below 1 % on lambda_max
    assert rc.get("lambda_max_M").rel_gap <= 0.01


def test_xarm7_lambda_max_and_g_max_enclose_the_urdf_arm():
    """xArm7 (small work budget: the enclosures are wide, but certified for the URDF arm)."""
    robot = xarm7()
    P = rc_mod._polys(robot)
    assert P.raw is not None

    def make_work(boxes=None):
        return rc_mod._work(300 if boxes is None else min(boxes, 300), 300.0, None, None)

    ext = _sampled_extremes(robot, 2000)
    for name in ("lambda_max_M", "g_max"):
        r = rc_mod._robot_constant(name, robot, P, ["interval"], 0.01, 300.0, make_work)["tight"]
        assert r.certified and r.upper is not None and r.lower is not None
        assert ext[name][1] <= r.upper
        assert "joints 2, 3, 4, 5, 6, 7 rounded" in r.note
