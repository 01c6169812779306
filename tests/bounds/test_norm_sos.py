"""g_max and k_g of arms whose eigenvalue search leaves a gap: the upper end from a verified scalar
SOS of ||g||^2 (exact) or ||dg/dq||_F^2 (valid: Frobenius >= spectral), checked against Pinocchio
samples with local refinement (independent of the product's polynomials)."""

from __future__ import annotations

import time

import numpy as np
from scipy.optimize import minimize

from sfc_verify.bounds.result import make_result
from sfc_verify.bounds.robot_constants import _norm_sos


def _sup(f, n: int, seed: int) -> float:
    Q = np.random.default_rng(seed).uniform(-np.pi, np.pi, (3_000, n))
    vals = np.array([f(q) for q in Q])
    best = float(vals.max())
    for i in np.argsort(vals)[-3:]:
        res = minimize(lambda q: -f(q), Q[i], method="Nelder-Mead", options={"xatol": 1e-10})
        best = max(best, -float(res.fun))
    return best


def test_g_max_and_k_g_uppers_from_the_sos_of_their_squares(ur5_3_polys):
    robot, polys = ur5_3_polys
    g_sup = _sup(lambda q: float(np.linalg.norm(robot.g(q))), robot.n, 1)
    dg2 = _sup(lambda q: float(np.linalg.norm(robot.dg_dq(q), 2)), robot.n, 2)
    dgF = _sup(lambda q: float(np.linalg.norm(robot.dg_dq(q))), robot.n, 3)
    for name, lo, exact in (("g_max", g_sup, g_sup), ("k_g", dg2, dgF)):
        loose = make_result("max", 0.99 * lo, 2 * lo, "N m", "interval", True, 0.0, "search")
        r = _norm_sos(polys, name, loose, time.perf_counter())
        assert r.method == "sos" and r.certified, r.note
        assert r.lower == loose.lower  # the attained end is kept
        assert exact <= r.upper <= exact * (1 + 1e-3), (name, exact, r.upper)
        assert "verified scalar SOS of its square" in r.note
        tight = make_result("max", 0.99 * lo, lo, "N m", "interval", True, 0.0, "search")
        kept = _norm_sos(polys, name, tight, time.perf_counter())  # not lower: unchanged
        assert kept.upper == lo and kept.method == "interval" and "(not lower)" in kept.note


def test_a_search_stopped_early_gets_the_sos_upper_end(arms):
    """ur5_6dof (n >= 4: the eigenvalue search, no polynomial SOS method) on a 40-box budget."""
    from sfc_verify.bounds.robot_constants import _polys, _robot_constant, _work

    robot = arms["ur5_6dof"]
    polys = _polys(robot)
    methods = ["closed_form", "interval", "sos", "sampled"]

    def make_work(boxes=None):
        return _work(40, 600.0, None, None)

    for name, exact in (
        ("g_max", _sup(lambda q: float(np.linalg.norm(robot.g(q))), robot.n, 4)),
        ("k_g", _sup(lambda q: float(np.linalg.norm(robot.dg_dq(q), 2)), robot.n, 5)),
    ):
        r = _robot_constant(name, robot, polys, methods, 1e-3, 600.0, make_work)["tight"]
        assert r.certified and r.method == "sos", (name, r.note)
        assert r.lower <= exact <= r.upper, (name, r.lower, exact, r.upper)
        assert r.note.startswith("upper = sup ||") and "0 boxes in 4 dims" in r.note, r.note
    without = _robot_constant("g_max", robot, polys, ["interval"], 1e-3, 600.0, make_work)
    assert without["tight"].method == "interval" and without["tight"].upper > r.upper
