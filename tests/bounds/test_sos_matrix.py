"""Matrix SOS lower bounds of inf lambda_min(M(q)) (bounds/certificates/sos_matrix.py): the
detected sign
symmetries hold on Pinocchio's M at random q, the verified lower end lies below every sampled
eigenvalue and close to the minimum, the rigorous PD test rejects what is not PD, and
robot_constants uses the certificate for n >= 3."""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize

from sfc_verify.bounds.certificates.sos_matrix import (
    gram_layout,
    lambda_min_certificate,
    psd_exact,
    psd_verified,
    sign_symmetries,
)


def _act(sym, q: np.ndarray) -> np.ndarray:
    out = q.copy()
    for v, fc, fs in sym.flips:
        out[v] = {(0, 1): -q[v], (1, 0): np.pi - q[v], (1, 1): q[v] + np.pi}[(fc, fs)]
    return out


def test_detected_symmetries_hold_on_the_mass_matrix(ur5_3_polys):
    robot, polys = ur5_3_polys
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
    from sfc_verify.bounds.poly.trigpoly import TrigPoly

    c0, s0 = TrigPoly.cos(0), TrigPoly.sin(0)
    S = [[2.0 + c0, 0.1 * s0], [0.1 * s0, TrigPoly.const(1.0)]]
    assert [(x.flips, x.signs) for x in sign_symmetries(S)] in (
        [(((0, 0, 1),), (0, 1))],
        [(((0, 0, 1),), (1, 0))],
    )
    S[0][1] = S[1][0] = 0.1 * s0 + 0.2 * c0
    assert sign_symmetries(S) == []


def test_certificate_is_below_every_sample_and_tight(ur5_3_polys):
    robot, polys = ur5_3_polys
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


def test_certificate_of_minus_M_bounds_lambda_max_from_above(ur5_3_polys):
    """lambda_max{M} <= -t for a certificate t of -M: above every sampled (and locally refined)
    lambda_max, within 1e-4 of it."""
    robot, polys = ur5_3_polys
    cert = lambda_min_certificate([[-p for p in row] for row in polys.M], label="lambda_max_M")
    assert cert is not None
    upper = -cert.lower

    def neg_lam(q):
        return -float(np.linalg.eigvalsh(robot.M(q))[-1])

    Q = np.random.default_rng(3).uniform(-np.pi, np.pi, (5_000, robot.n))
    vals = np.array([neg_lam(q) for q in Q])
    best = -float(vals.min())
    for i in np.argsort(vals)[:5]:
        res = minimize(neg_lam, Q[i], method="Nelder-Mead", options={"xatol": 1e-9, "fatol": 1e-14})
        best = max(best, -float(res.fun))
    assert upper >= best
    assert upper <= best * (1 + 1e-4), (upper, best)


def test_certificate_without_symmetry_blocks_is_valid_too(ur5_3_polys):
    """One Gram block (what an arm without sign symmetries gets, e.g. SO-100) gives the bound of
    the symmetry-adapted blocks (to 1e-6 relative)."""
    _, polys = ur5_3_polys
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


def test_robot_constants_take_the_lower_end_from_the_certificate(ur5_3_polys):
    from sfc_verify.bounds import robot_constants

    robot, _ = ur5_3_polys
    rc = robot_constants(robot, None, rel_tol=1e-2, max_boxes=2000)
    r = rc.get("lambda_min_M", "tight")
    assert r.certified and r.method == "sos", r.note
    assert r.lower <= r.upper and (r.upper - r.lower) / r.upper < 1e-3, r
    assert "matrix SOS" in r.note and "attained" in r.note
    assert "SDP (Clarabel)" in r.note and "boxes to attain a value" in r.note, r.note
    x = rc.get("lambda_max_M", "tight")  # the upper end from a certificate of -M
    assert x.certified and x.method == "sos", x.note
    assert (x.upper - x.lower) / x.upper < 1e-3, x
    assert x.note.startswith("upper = matrix SOS of -M") and "lower = attained" in x.note
    for name in ("k_M", "k_C1", "k_C2"):  # their eigenvalue forms over q and unit vectors
        y = rc.get(name, "tight")
        assert y.certified and y.method == "sos", (name, y.note)
        assert (y.upper - y.lower) / y.upper < 1e-3, (name, y)
        assert y.note.startswith("upper = matrix SOS of -A(q, u)"), y.note
    without = robot_constants(robot, None, rel_tol=1e-2, max_boxes=2000, methods=["interval"])
    for name in ("k_C1", "k_C2"):  # the search alone stays loose on 2000 boxes
        assert without.get(name, "tight").upper > 1.05 * rc.get(name, "tight").upper, name
    w = without.get("lambda_min_M", "tight")
    assert w.method == "interval" and w.lower < r.lower
    assert without.get("lambda_max_M", "tight").upper > x.upper


def test_the_diameter_of_M_gets_its_upper_end_from_a_certificate(ur5_3_polys):
    """D_M = sup ||M(x) - M(y)|| (the tight B of k_h2): above every sampled pair and within 1e-3
    of the attained end with the certificate, looser (by > 1 %) on the same search budget
    without."""
    from sfc_verify.bounds.engine.search import Work
    from sfc_verify.bounds.methods.eigen_method import diameter

    robot, polys = ur5_3_polys
    lo, hi, how = diameter(polys, 1e-3, Work(max_boxes=20_000), 1e9, sos=True)
    assert "matrix SOS of -(M(x) - M(y))" in how and "2000 boxes" in how, how
    assert hi - lo <= 1e-3 * hi, (lo, hi)
    lo2, hi2, _ = diameter(polys, 1e-3, Work(max_boxes=20_000), 1e9)
    assert hi2 > 1.01 * hi, (hi2, hi)
    rng = np.random.default_rng(4)
    X, Y = rng.uniform(-np.pi, np.pi, (2, 3_000, robot.n))
    best = max(float(np.linalg.norm(robot.M(x) - robot.M(y), 2)) for x, y in zip(X, Y, strict=True))
    assert best <= hi


def test_blocks_above_the_limit_are_not_attempted(ur5_3_polys):
    """A Gram block larger than both limits gives no certificate (and no solver run): the caller
    keeps the search's lower end and says why."""
    _, polys = ur5_3_polys
    assert max(gram_layout(polys.M).block_sizes) == 6
    assert lambda_min_certificate(polys.M, max_block=5, max_block_first_order=5) is None
    cert = lambda_min_certificate(polys.M, max_block=6, max_block_first_order=0)
    assert cert is not None and cert.solver == "Clarabel"


def _sampled_minimum(robot, count: int, seed: int) -> float:
    def lam(q):
        return float(np.linalg.eigvalsh(robot.M(q))[0])

    Q = np.random.default_rng(seed).uniform(-np.pi, np.pi, (count, robot.n))
    vals = np.array([lam(q) for q in Q])
    best = float(vals.min())
    for i in np.argsort(vals)[:5]:
        res = minimize(lam, Q[i], method="Nelder-Mead", options={"xatol": 1e-9, "fatol": 1e-14})
        best = min(best, float(res.fun))
    return best


def test_first_order_solver_gives_a_verified_certificate_too(ur5_3_polys):
    """Blocks above max_block go to SCS: the verified lower end is below every sampled
    eigenvalue and within 1e-3 of the minimum on UR5's first three joints; progress is
    reported per chunk of iterations."""
    robot, polys = ur5_3_polys
    lines: list[str] = []
    cert = lambda_min_certificate(polys.M, max_block=0, progress=lines.append)
    assert cert is not None and cert.solver.startswith("SCS, "), cert
    best = _sampled_minimum(robot, 5_000, 3)
    assert cert.lower <= best
    assert cert.lower >= best * (1 - 1e-3), (cert.lower, best)
    assert lines and all("SCS" in x and "iterations" in x for x in lines), lines


def test_first_order_certificate_stays_sound_when_the_solver_stops_early(ur5_3_polys):
    """A few SCS iterations give an inaccurate Q: the verified residual grows and the lower end
    drops, but it never exceeds the minimum (soundness does not rest on the solver)."""
    robot, polys = ur5_3_polys
    full = lambda_min_certificate(polys.M, max_block=0)
    early = lambda_min_certificate(polys.M, max_block=0, scs_iters=30)
    assert full is not None and early is not None
    assert early.solver == "SCS, 30 iterations" and "converged" in full.solver
    assert early.rho > 1e3 * full.rho
    assert early.lower < full.lower <= _sampled_minimum(robot, 2_000, 4)
