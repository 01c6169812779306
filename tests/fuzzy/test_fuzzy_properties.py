"""Property-based tests (hypothesis): Properties 1-8 of section 3 hold with the computed constants,
at random points (|q~| <= 10 rad, |dq~| <= 100 rad/s, and every breakpoint), for random controllers
that meet the guidelines, and every constant is tight (its witness is within 1e-9 relative of the
bound).

Comparisons carry a rounding allowance of 1e-12 (max |singleton|) N m: phi sums ~25 products, each
rounded to ~1e-16 relative, so this is ~100x the rounding error and far below any modelling effect.
"""

from __future__ import annotations

import math

import numpy as np
from fuzzy_support import assert_tight
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sfc_verify.fuzzy.constants import joint_constants
from sfc_verify.fuzzy.evaluate import phi
from sfc_verify.fuzzy.guidelines import check_guidelines
from sfc_verify.fuzzy.spec import PAPER_RULES
from sfc_verify.scenario import load_scenario
from sfc_verify.scenario.sfc import parse_sfc

TABLE_B = [
    ["NB", "NB", "NM", "NS", "Z"],
    ["NB", "NM", "NS", "Z", "PS"],
    ["NM", "NS", "Z", "PS", "PM"],
    ["NS", "Z", "PS", "PM", "PB"],
    ["Z", "PS", "PM", "PB", "PB"],
]

SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _partition(draw, lo, hi):
    steps = [draw(st.floats(lo, hi)) for _ in range(3)]
    return [0.0, steps[0], steps[0] + steps[1], steps[0] + steps[1] + steps[2]]


@st.composite
def controllers(draw):
    """A one-joint SFC in rad, rad/s, N m meeting every guideline (Table 2 or a seven-level
    table)."""
    joint = {
        "error_partition": _partition(draw, 1e-3, 2.0),
        "rate_partition": _partition(draw, 1e-2, 20.0),
    }
    y1 = draw(st.floats(0.1, 300.0))
    y2 = y1 + draw(st.floats(1e-3 * y1, 300.0))
    if draw(st.booleans()):
        joint["output"] = [0.0, y1, y2]
        rules = [list(r) for r in PAPER_RULES]
    else:
        y3 = y2 + draw(st.floats(1e-3 * y2, 300.0))
        joint["outputs"] = {"NB": -y3, "NM": -y2, "NS": -y1, "Z": 0.0, "PS": y1, "PM": y2, "PB": y3}
        rules = TABLE_B
    table = {
        "error_unit": "rad",
        "rate_unit": "rad/s",
        "output_unit": "N m",
        "rules": rules,
        "joints": [joint],
    }
    spec = parse_sfc(table, 1, "hypothesis")
    assert check_guidelines(spec).sectorial
    return spec.joints[0]


PAPER_JOINTS = load_scenario(None).sfc.joints
#: The paper's two joints (Tables 2-4) or a random controller meeting the guidelines.
joints = st.one_of(st.sampled_from(PAPER_JOINTS), controllers())

qs = st.floats(-10.0, 10.0, allow_subnormal=False)
dqs = st.floats(-100.0, 100.0, allow_subnormal=False)


def _points(joint, q, dq):
    """The random points plus every breakpoint pair and points just next to them."""
    bq, bd = joint.error.breakpoints(), joint.rate.breakpoints()
    bq = np.concatenate([bq, np.nextafter(bq, np.inf), bq * (1 + 1e-9)])
    bd = np.concatenate([bd, np.nextafter(bd, -np.inf), bd * (1 - 1e-9)])
    gq, gd = np.meshgrid(bq, bd, indexing="ij")
    return np.concatenate([np.asarray(q), gq.ravel()]), np.concatenate([np.asarray(dq), gd.ravel()])


@SETTINGS
@given(joints, st.lists(st.tuples(qs, dqs), min_size=1, max_size=40))
def test_properties_1_to_8_hold_with_the_computed_constants(joint, pts):
    c = joint_constants(joint)
    q, dq = _points(joint, [p[0] for p in pts], [p[1] for p in pts])
    f = phi(joint, q, dq)
    f0q = phi(joint, 0.0, dq)  # phi(0, dq~)
    fq0 = phi(joint, q, 0.0)  # phi(q~, 0)
    y = joint.consequents
    ymax = float(np.max(np.abs(y)))
    tol = 1e-12 * ymax
    nq = q != 0.0
    # P1, P2
    assert phi(joint, 0.0, 0.0) == 0.0
    assert np.all(np.abs(phi(joint, -q, -dq) + f) <= tol)
    # P3 (both sectors, strict lower bound at |.| >= 1e-9 where rounding cannot reach 0)
    D, E = f - f0q, f - fq0
    assert np.all(q * D <= c.rho.value * q**2 + tol * np.abs(q))
    assert np.all(dq * E <= c.zeta_sector.value * dq**2 + tol * np.abs(dq))
    assert np.all(q[np.abs(q) >= 1e-9] * D[np.abs(q) >= 1e-9] > 0)
    assert np.all(dq[np.abs(dq) >= 1e-9] * E[np.abs(dq) >= 1e-9] > 0)
    # P4
    assert np.all(fq0[np.abs(q) >= 1e-9] != 0.0)
    # P5
    assert np.all(np.abs(f) <= c.delta.value + tol) and c.delta.value <= ymax
    # P6: phi(q~, 0) lies between the zero-row consequents of the error sets active at q~
    r0 = y.shape[0] // 2
    mu = np.array([m(q) for m in joint.error.sets])
    active = mu > 0
    lo = np.min(np.where(active, y[r0][:, None], np.inf), axis=0)
    hi = np.max(np.where(active, y[r0][:, None], -np.inf), axis=0)
    assert np.all((lo - tol <= fq0) & (fq0 <= hi + tol))
    # P7: [phi(q~,dq~) - phi(0,dq~)] / tanh(q~) >= alpha, i.e. sign(q~) D >= alpha |tanh q~|
    assert np.all(np.sign(q[nq]) * D[nq] >= c.alpha.value * np.abs(np.tanh(q[nq])) - tol)
    # P8
    assert np.all(np.abs(f0q) <= c.zeta_origin.value * np.abs(dq) + tol)
    assert c.zeta.value >= max(c.zeta_origin.value, c.zeta_sector.value)


@SETTINGS
@given(joints)
def test_every_constant_is_tight(joint):
    c = joint_constants(joint)
    assert_tight(joint, c)
    assert all(ok for ok, _ in c.properties.values()), c.properties


@SETTINGS
@given(joints)
def test_eq23_is_the_slope_at_zero_and_exact_alpha_never_exceeds_it(joint):
    """Near q~ = 0 the ratio tends to eq. (23)'s value; the global infimum can only be lower."""
    c = joint_constants(joint)
    assert c.alpha.value <= c.alpha_eq23.value * (1 + 1e-12)
    p11 = float(joint.error.breakpoints()[joint.error.breakpoints() > 0][0])
    q = min(1e-6, p11 / 2)
    rows = joint.rate.breakpoints()
    r = (phi(joint, q, rows) - phi(joint, 0.0, rows)) / math.tanh(q)
    assert abs(float(np.min(r)) - c.alpha_eq23.value) <= 1e-6 * c.alpha_eq23.value
    if c.alpha_eq23_unsafe:
        qc, dqc, val = c.alpha_eq23_counterexample
        assert (float(phi(joint, qc, dqc) - phi(joint, 0.0, dqc))) / math.tanh(
            qc
        ) < c.alpha_eq23.value


@settings(max_examples=200, deadline=None)
@given(st.floats(1e-6, 10.0), st.booleans())
def test_beta_half_is_valid(x, negative):
    """ln cosh x >= tanh^2(x) / 2 (eq. 57 with beta = 1/2), in 50-digit arithmetic: the gap is
    ~x^4/4, relative ~x^2/2 >= 5e-13 on this range, far above the arithmetic's rounding. (Below 1e-6
    the inequality is decided by the analytic argument, d/dx[ln cosh x - tanh^2 x / 2] = tanh^3 x.)
    """
    import mpmath

    with mpmath.workdps(50):
        xv = -mpmath.mpf(x) if negative else mpmath.mpf(x)
        assert mpmath.log(mpmath.cosh(xv)) > mpmath.tanh(xv) ** 2 / 2
        # and the derivative identity the closed form rests on
        d = mpmath.diff(lambda t: mpmath.log(mpmath.cosh(t)) - mpmath.tanh(t) ** 2 / 2, xv)
        assert abs(d - mpmath.tanh(xv) ** 3) <= mpmath.mpf(10) ** -30 * (1 + abs(d))
