"""robot_constants on the CICESE arm: every constant certified, sound against 10^5 samples + local
ascent, within the requested gap, book >= tight, and the closed forms the 2-DOF arm has."""

from __future__ import annotations

import math
from itertools import pairwise

import numpy as np
import pytest

from sfc_verify.bounds import robot_constants
from sfc_verify.bounds.engine.interval import PolyObjective, local_ascent
from sfc_verify.bounds.poly.forms import BOOK, book_entries, joint_domain, tight_problem
from sfc_verify.bounds.poly.lift import RobotPolys
from sfc_verify.bounds.spec import NAMES, VARIANTS
from sfc_verify.robot.model import RobotModel
from sfc_verify.scenario import load_scenario

ROBOT = ("lambda_min_M", "lambda_max_M", "k_M", "k_C1", "k_C2", "k_g", "g_max")
TOL = 1e-3


@pytest.fixture(scope="module")
def cicese():
    sc = load_scenario()
    robot = RobotModel.from_urdf(sc.urdf)
    return robot, sc.trajectory, robot_constants(robot, sc.trajectory, rel_tol=TOL)


def sampled_sup(obj: PolyObjective, count: int = 100_000, seed: int = 7) -> float:
    """max over `count` uniform samples and over local ascent started from every one of them."""
    X = obj.random(np.random.default_rng(seed), count)
    f0 = obj.value_np(X)
    _, f1 = local_ascent(obj, X, steps=40)
    return float(max(f0.max(), f1.max()))


def test_every_constant_and_variant_present_and_certified(cicese):
    _, _, rc = cicese
    assert list(rc.results) == list(NAMES)
    for name in NAMES:
        for v in VARIANTS:
            r = rc.get(name, v)
            assert r.certified, (name, v, r)
            assert r.lower is not None and r.upper is not None and r.lower <= r.upper
            assert r.value == (r.lower if name in ("lambda_min_M", "k_h1_necessary") else r.upper)


@pytest.mark.parametrize("name", ROBOT + ("qd_dot_max", "qd_ddot_max"))
def test_gap_within_tolerance(cicese, name):
    _, _, rc = cicese
    for v in VARIANTS:
        assert rc.get(name, v).rel_gap <= TOL, (name, v, rc.get(name, v))


@pytest.mark.parametrize("name", ("k_M", "k_C1", "k_C2", "k_g", "k_h1", "k_h2"))
def test_book_at_least_tight(cicese, name):
    _, _, rc = cicese
    assert rc.get(name, "book").value >= rc.get(name, "tight").value


@pytest.mark.parametrize("name", ROBOT)
def test_tight_upper_beats_samples_and_local_ascent(cicese, name):
    robot, _, rc = cicese
    P = RobotPolys.from_tree(robot.tree)
    pr = tight_problem(P, name)
    best = sampled_sup(PolyObjective(pr.f, pr.domain))
    r = rc.get(name, "tight")
    if pr.transform == "sqrt":
        assert r.upper >= math.sqrt(best)
    elif pr.transform == "neg":  # lambda_min: certified lower <= every sampled Rayleigh quotient
        assert r.lower <= -best
    else:
        assert r.upper >= best


@pytest.mark.parametrize("name", sorted(BOOK))
def test_book_upper_beats_samples_and_local_ascent(cicese, name):
    robot, _, rc = cicese
    P = RobotPolys.from_tree(robot.tree)
    entries, mult = book_entries(P, name)
    best = max(
        sampled_sup(PolyObjective(s * p, joint_domain(P.n)), 20_000)
        for p in entries
        for s in (1, -1)
    )
    assert rc.get(name, "book").upper >= mult * best


def test_closed_forms_of_the_cicese_arm(cicese):
    """M = [[t1 + 2 t2 cos q2, t3 + t2 cos q2], [., t3]]: dM/dq2 = -t2 sin q2 [[2, 1], [1, 0]], so
    tight k_M = t2 (1 + sqrt 2) and book k_M = 4 * 2 t2; lambda extremes at q2 in {0, pi}."""
    robot, _, rc = cicese
    M0, Mpi = robot.M(np.array([0.0, 0.0])), robot.M(np.array([0.0, np.pi]))
    t2 = (M0[0, 1] - Mpi[0, 1]) / 2
    assert rc.get("k_M", "book").lower <= 8 * t2 <= rc.get("k_M", "book").upper * (1 + 1e-12)
    kM = rc.get("k_M", "tight")
    assert kM.lower <= t2 * (1 + math.sqrt(2)) * (1 + 1e-12) and t2 * (1 + math.sqrt(2)) <= kM.upper
    lam = [np.linalg.eigvalsh(M0), np.linalg.eigvalsh(Mpi)]
    assert rc.get("lambda_max_M").method == "closed_form"
    assert abs(rc.get("lambda_max_M").upper - max(l[-1] for l in lam)) < 1e-12
    assert abs(rc.get("lambda_min_M").lower - min(l[0] for l in lam)) < 1e-12


def test_trajectory_norms_cover_dense_sampling(cicese):
    _, traj, rc = cicese
    t = np.linspace(0, 60, 600_001)
    _, dq, ddq = traj(t)
    for name, x in (("qd_dot_max", dq), ("qd_ddot_max", ddq)):
        r = rc.get(name)
        s = np.linalg.norm(x, axis=0).max()
        assert r.upper >= s and r.lower <= r.upper
        assert r.lower >= s * (1 - TOL)  # the witness is as good as dense sampling, within the gap


def test_k_h1_and_necessary_bound_are_consistent(cicese):
    robot, traj, rc = cicese
    assert rc.get("k_h1_necessary").lower <= rc.get("k_h1").upper
    # spot check: ||C(q_d, .) dq_d|| at sampled t never exceeds the certified k_h1
    for t in np.linspace(0.0, 20.0, 200):
        q, dq, _ = traj(t)
        N = np.einsum("ijk,j->ki", robot.christoffel(q), dq)
        assert np.linalg.norm(N, 2) <= rc.get("k_h1").upper
        assert np.linalg.norm(N, 2) <= rc.get("k_h1_necessary").upper


def test_k_h2_satisfies_its_inequality_on_samples(cicese):
    """||h0(t, q~)|| <= k_h2 ||tanh q~|| at random (t, q~), h0 from the numeric model."""
    robot, traj, rc = cicese
    rng = np.random.default_rng(3)
    k = rc.get("k_h2").value
    for _ in range(300):
        t = rng.uniform(0, 20)
        qd, dqd, ddqd = traj(t)
        qt = rng.normal(0, 1.5, 2)
        q = qd - qt
        h0 = (
            (robot.M(qd) - robot.M(q)) @ ddqd
            + (robot.C(qd, dqd) - robot.C(q, dqd)) @ dqd
            + robot.g(qd)
            - robot.g(q)
        )
        assert np.linalg.norm(h0) <= k * np.linalg.norm(np.tanh(qt)) + 1e-9


def test_to_dict_matches_the_schema(cicese):
    _, _, rc = cicese
    d = rc.to_dict()
    assert d["schema"] == "sfc-verify/bounds/1"
    assert set(d["constants"]) == set(NAMES)
    for variants in d["constants"].values():
        assert set(variants) == {"book", "tight"}
        for r in variants.values():
            assert {"value", "lower", "upper", "unit", "method", "certified", "seconds"} <= set(r)


def test_sampled_only_is_never_certified():
    sc = load_scenario()
    robot = RobotModel.from_urdf(sc.urdf)
    rc = robot_constants(robot, sc.trajectory, methods=["sampled"])
    for name in NAMES:
        if name == "k_h1_necessary":
            continue  # its rigorous end is an attained witness, not a method choice
        r = rc.get(name, "tight")
        assert not r.certified, name
        assert (r.upper if name != "lambda_min_M" else r.lower) is None


def test_mass_matrix_diameter_closed_form():
    """CICESE: M(x) - M(y) = t2 (cos x2 - cos y2) [[2, 1], [1, 0]], so sup ||.|| = 2 t2 (1 + sqrt
    2)."""
    from sfc_verify.bounds.engine.eig_interval import mass_matrix_diameter

    robot = RobotModel.from_urdf(load_scenario().urdf)
    M0, Mpi = robot.M(np.array([0.0, 0.0])), robot.M(np.array([0.0, np.pi]))
    t2 = (M0[0, 1] - Mpi[0, 1]) / 2
    r = mass_matrix_diameter(RobotPolys.from_tree(robot.tree).M, 1e-3, 10.0)
    exact = 2 * t2 * (1 + math.sqrt(2))
    assert r.converged and r.lower <= exact * (1 + 1e-12) and exact <= r.upper <= exact * (1 + 1e-3)


def test_necessary_k_h2_below_the_certified_one(cicese):
    """Any valid k_h2 is >= ||h0||/||tanh q~|| at every (t, q~); the sampled maximum of that ratio
    must therefore stay below the certified tight k_h2."""
    from sfc_verify.bounds.robot_constants import k_h2_necessary_sampled

    robot, traj, rc = cicese
    nec, _, _ = k_h2_necessary_sampled(robot, traj, seed=4)
    assert 0 < nec <= rc.get("k_h2", "tight").upper


def test_residual_at_kappa_one_reproduces_k_h1_k_h2_and_decreases():
    """Re-evaluating k_h1, k_h2 for q_d(t / kappa) from the stored enclosures: kappa = 1 gives back
    the computed values, and both decrease with kappa (the what-if analysis relies on this)."""
    from sfc_verify.bounds.robot_constants import robot_constants
    from sfc_verify.robot.model import RobotModel
    from sfc_verify.scenario import load_scenario

    sc = load_scenario()
    rc = robot_constants(RobotModel.from_urdf(sc.urdf), sc.trajectory)
    for variant in ("book", "tight"):
        r1 = rc.residual_at(1.0, variant)
        assert r1["k_h1"] == pytest.approx(rc.get("k_h1", variant).value, rel=1e-12)
        assert r1["k_h2"] == pytest.approx(rc.get("k_h2", variant).value, rel=1e-12)
        vals = [rc.residual_at(k, variant) for k in (1.0, 2.0, 10.0, float("inf"))]
        assert all(a["k_h2"] > b["k_h2"] for a, b in pairwise(vals))
        assert vals[-1]["k_h1"] == 0.0
