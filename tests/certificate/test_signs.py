"""Boxes bounded once per value of sgn(dq_i) (:mod:`sfc_verify.certificate.signs`): the copies,
the worst copy per box, and the premise that dV/dt with sgn(dq_i) = 0 never exceeds both of its
values with sgn(dq_i) = +-1."""

from __future__ import annotations

import numpy as np

from sfc_verify.certificate.proof import vdot_functions
from sfc_verify.certificate.signs import coulomb_sign_values, sign_copies, worst_copy


def test_copies_fix_each_undecided_sign_and_keep_the_rest():
    lo = np.array([[0.0, 1.0, -1.0, -1.0], [0.0, 2.0, 1.0, -1.0], [0.0, 3.0, -1.0, 1.0]])
    hi = np.array([[0.1, 1.5, 1.0, 1.0], [0.1, 2.5, 1.0, 1.0], [0.1, 3.5, -1.0, 1.0]])
    clo, chi, owner = sign_copies(lo, hi, 2, (-1.0, 1.0))
    assert sorted(owner.tolist()) == [0, 0, 0, 0, 1, 1, 2]
    assert np.all(clo[:, 2:] == chi[:, 2:])  # every sign fixed
    for k in range(3):
        mine = owner == k
        np.testing.assert_array_equal(clo[mine][:, :2], np.tile(lo[k, :2], (mine.sum(), 1)))
        assert len({tuple(r) for r in clo[mine][:, 2:]}) == mine.sum()  # distinct sign vectors
    ub = np.arange(len(owner), dtype=float)
    ub[0] = np.nan
    out, mlo, sh = worst_copy(owner, 3, ub, -ub, np.ones((len(owner), 4)))
    for k in range(3):
        vals = ub[owner == k]
        assert (np.isnan(out[k]) and np.any(np.isnan(vals))) or out[k] == np.max(vals)
    assert coulomb_sign_values([1.0, 2.0], [0.5, 0.0]) == (-1.0, 1.0)
    assert coulomb_sign_values([1.0, -2.0], [0.5, 0.0]) == (-1.0, 0.0, 1.0)


def test_vdot_at_a_zero_sign_is_below_one_of_the_signed_values(
    half_friction, half_friction_sampled
):
    """The premise of sign_copies on the proof's dV/dt: affine in the Coulomb torque, so its value
    with sigma_i = 0 lies between those with sigma_i = -1 and +1 (random points, each joint)."""
    P = half_friction_sampled.P
    T = np.linalg.inv(np.linalg.cholesky(P).T)
    f, _ = vdot_functions(half_friction, "sfc-ff", P, T)
    rng = np.random.default_rng(4)
    B = 400
    t = rng.uniform(0, 10, B)
    y = rng.uniform(-2, 2, (B, 4))
    s = np.where(rng.uniform(size=(B, 2)) < 0.5, -1.0, 1.0)
    fm = f.map(B)
    for i in range(2):
        vals = []
        for v in (-1.0, 0.0, 1.0):
            si = s.copy()
            si[:, i] = v
            vals.append(np.asarray(fm(t, y.T, si.T)).ravel())
        lo, hi = np.minimum(vals[0], vals[2]), np.maximum(vals[0], vals[2])
        tol = 1e-9 * (1 + np.abs(vals[1]))
        assert np.all((lo - tol <= vals[1]) & (vals[1] <= hi + tol))
        assert np.median(hi - lo) > 1e-3  # the sign matters: the test is not vacuous
