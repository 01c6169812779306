"""The SFC's central-cell form of :mod:`sfc_verify.certificate.sfc_local`: the same function as the
SFC on the cell, refused where the checks fail, a sound and tighter product-form bound with it, and
the proof closing on a small window with fewer boxes."""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
from certificate_reference import vdot

from sfc_verify.certificate.interval_ad import evaluate
from sfc_verify.certificate.product import exact_product, product_upper
from sfc_verify.certificate.proof import _jacobian, prove_shell, rate_function, vdot_functions
from sfc_verify.certificate.sfc_local import float_terms, local_joint, local_sfc
from sfc_verify.fuzzy.evaluate import phi


def test_the_central_cell_form_is_the_sfc_on_the_cell(half_friction):
    loc = local_sfc(half_friction.sfc)
    assert loc is not None
    rng = np.random.default_rng(1)
    e, de = ca.SX.sym("e"), ca.SX.sym("de")
    for i, joint in enumerate(half_friction.sfc.joints):
        lj = loc.joints[i]
        # the cell is the partitions' first cell, pulled in slightly
        assert 0.99 * lj.a < lj.e_cell[1] < lj.a and lj.e_cell[0] == -lj.e_cell[1]
        f = ca.Function("f", [e, de], [loc.phi(i, e, de)])
        E = np.concatenate([rng.uniform(*lj.e_cell, 2000), [0.0, lj.e_cell[0], lj.e_cell[1]]])
        D = np.concatenate([rng.uniform(*lj.de_cell, 2000), [0.0, lj.de_cell[1], 0.0]])
        got = np.asarray(f(E, D)).ravel()
        want = phi(joint, E, D)
        assert np.all(np.abs(got - want) <= 1e-12 * (1 + np.abs(want)))
        # and on the extended precision SFC (float64 rounding aside)
        want_ld = phi(joint, E.astype(np.longdouble), D.astype(np.longdouble))
        assert np.all(np.abs(got - want_ld) <= 1e-12 * (1 + np.abs(want)))


def test_the_form_is_refused_where_its_checks_fail(half_friction):
    joint = half_friction.sfc.joints[0]
    assert local_joint(dataclasses.replace(joint, inference="minimum")) is None
    # memberships that do not sum to 1 on the cell: the zero set halved
    sets = list(joint.error.sets)
    k = next(i for i, m in enumerate(sets) if 0.0 in m.x and len(m.x) == 3)
    sets[k] = dataclasses.replace(sets[k], mu=tuple(0.5 * v for v in sets[k].mu))
    bad = dataclasses.replace(joint, error=dataclasses.replace(joint.error, sets=tuple(sets)))
    assert local_joint(bad) is None


def test_float_terms_add_up_exactly():
    from fractions import Fraction

    v = Fraction(204.5) - 2 * Fraction(82.29) + Fraction(1e-30)
    terms = float_terms(v)
    assert sum(Fraction(t) for t in terms) == v and len(terms) >= 2
    assert float_terms(Fraction(0)) == []


def test_the_bound_with_the_form_is_sound_and_tighter(half_friction, half_friction_sampled):
    """Random boxes inside the cell: the product form on the cell form's graph is above the SFC
    graph's dV/dt (CasADi) and the independent model's at random points, and below the bound on
    the SFC's own graph on most boxes."""
    P = half_friction_sampled.P
    T = np.linalg.inv(np.linalg.cholesky(P).T)
    loc = local_sfc(half_friction.sfc)
    assert loc is not None
    vf, dq = vdot_functions(half_friction, "sfc-ff", P, T)
    rf = rate_function(half_friction, "sfc-ff", T)
    vl, _ = vdot_functions(half_friction, "sfc-ff", P, T, phi_fn=loc.phi)
    rl = rate_function(half_friction, "sfc-ff", T, phi_fn=loc.phi)
    pt = exact_product(P, T)
    rng = np.random.default_rng(7)
    B = 400
    checked, tighter = 0, []
    for s in ((-1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)):
        lo = np.column_stack(
            [rng.uniform(0, 9.9, B), rng.uniform(-1.5, 1.5, (B, 4)), np.tile(s, (B, 1))]
        )
        hi = lo + np.column_stack(
            [rng.uniform(0, 0.01, B), rng.uniform(0, 0.1, (B, 4)), 0 * lo[:, 5:]]
        )
        corners = np.einsum("ij,bj->bi", T, lo[:, 1:5]), np.einsum("ij,bj->bi", T, hi[:, 1:5])
        xr = np.einsum("ij,bj->bi", np.abs(T), 0.5 * (hi - lo)[:, 1:5])
        xm = 0.5 * (corners[0] + corners[1])
        keep = loc.inside(xm - 1.01 * xr, xm + 1.01 * xr)  # x = T y over the box, widened
        lo, hi = lo[keep], hi[keep]
        b = len(lo)
        mid = 0.5 * (lo + hi)
        rad = np.nextafter(np.maximum(hi - mid, mid - lo), np.inf)

        def ins(a, c):
            return [(a[:, :1], c[:, :1]), (a[:, 1:5], c[:, 1:5]), (a[:, 5:], c[:, 5:])]

        ubs = []
        for v_f, r_f in ((vl, rl), (vf, rf)):
            pm = evaluate(v_f, ins(mid, mid), grad=False)[0]
            fm = evaluate(r_f, ins(mid, mid), grad=False)
            fmid = (np.stack([v.lo for v in fm], 1), np.stack([v.hi for v in fm], 1))
            jac = _jacobian(evaluate(r_f, ins(lo, hi)))
            ubs.append(product_upper(pm.hi, pt, mid, rad, fmid, jac)[0])
        ub = ubs[0]
        tighter.append(ub < ubs[1])
        for _ in range(5):
            p = lo + (hi - lo) * rng.uniform(size=lo.shape)
            v = np.asarray(vf.map(b)(p[:, 0], p[:, 1:5].T, p[:, 5:].T)).ravel()
            assert np.all(v <= ub)
            same = np.all(np.sign(np.asarray(dq.map(b)(p[:, 0], p[:, 1:5].T)).T) == s, axis=1)
            for k in np.flatnonzero(same)[:30]:
                assert vdot(P, p[k, 0], T @ p[k, 1:5], 0.5) <= ub[k] + 1e-9 * (1 + abs(ub[k]))
                checked += 1
    assert checked > 100
    assert np.mean(np.concatenate(tighter)) > 0.5


def test_the_proof_closes_a_window_with_fewer_boxes(half_friction, half_friction_sampled):
    r = half_friction_sampled
    kw = dict(t_pieces=1, eta_required=0.25 * r.eta_per_s)
    on = prove_shell(half_friction, "sfc-ff", r.P, r.c_in, r.c_out, (5.0, 5.002), 60_000, **kw)
    off = prove_shell(
        half_friction,
        "sfc-ff",
        r.P,
        r.c_in,
        r.c_out,
        (5.0, 5.002),
        60_000,
        local_sfc_form=False,
        **kw,
    )
    assert on.proven and off.proven
    assert on.boxes < off.boxes
    assert on.eta_per_s is not None and on.eta_per_s >= 0.25 * r.eta_per_s
