"""The proof: dV/dt <= -eta < 0 on the shell c_in <= V <= c_out for every t in [0, T], by interval
branch and bound over boxes of (t, y), x = T y (T = L^-T, P = L L^T, so V ~ |y|^2).

- P is rounded to a symmetric float matrix P~ and shown positive definite exactly (LDL^T in
  rational arithmetic, :func:`exact_positive_definite`); V = x^T P~ x from then on.
- Shell membership of a y box: V = y^T Q y with Q = T^T P~ T, |y^T (Q - I) y| <= eps |y|^2 where
  eps >= ||Q - I||_F exactly (rationals), so a box is dropped only if it is surely outside.
- dV/dt = 2 x^T P~ (dq~, ddq_d - ddq) of the loop the simulation integrates (controller, clipping to
  the effort limits, plant with viscous friction), with sgn(dq_i) replaced by an input sigma_i:
  sigma_i = +1 or -1 where the box's enclosure of dq_i has that sign, [-1, 1] where dq_i may vanish
  (the Coulomb term 0.5 (c+ + c-) sigma + 0.5 (c+ - c-) sigma^2 then encloses every value it takes).
- dV/dt's graph has q_d(t) - (q_d(t) - q~) written q~ (:mod:`.rewrite`: the same function).
- A box is proven when the product form (:mod:`.product`: dV/dt = 2 (P T y)^T f expanded at the
  midpoint with f's interval Jacobian) is < 0; otherwise it is split along the variable of
  largest share in that bound. (The centred form dV/dt(m) + grad(box) (box - m) and the sequential
  centred form of :mod:`.forms` remain as options, for the benchmark.) A box midpoint whose
  enclosure is >= 0 and surely inside the shell is a rigorous counterexample.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction

import casadi as ca
import numpy as np

from sfc_verify.certificate.forms import gradient_terms, sequential_spread
from sfc_verify.certificate.interval_ad import IV, evaluate
from sfc_verify.certificate.product import exact_product, imatmul, product_upper
from sfc_verify.certificate.rewrite import cancel_differences
from sfc_verify.certificate.sfc_local import LocalSFC, local_sfc
from sfc_verify.certificate.signs import coulomb_sign_values, sign_copies, worst_copy
from sfc_verify.scenario.load import LoadedScenario
from sfc_verify.simulation.control import PhiFn
from sfc_verify.simulation.loop import closed_loop, plant_terms
from sfc_verify.simulation.run import parameter_vector
from sfc_verify.simulation.setup import Setup


def exact_positive_definite(P: np.ndarray) -> bool:
    """P (floats, symmetric) is positive definite: LDL^T in exact rationals, every pivot > 0."""
    A = [[Fraction(float(v)) for v in row] for row in P]
    m = len(A)
    if any(A[i][j] != A[j][i] for i in range(m) for j in range(m)):
        return False
    for k in range(m):
        if A[k][k] <= 0:
            return False
        for i in range(k + 1, m):
            f = A[i][k] / A[k][k]
            for j in range(k, m):
                A[i][j] -= f * A[k][j]
    return True


def _frac_matmul(A: list, B: list) -> list:
    return [
        [sum(A[i][k] * B[k][j] for k in range(len(B))) for j in range(len(B[0]))]
        for i in range(len(A))
    ]


def shell_eps(P: np.ndarray, T: np.ndarray) -> float:
    """An upper bound (float, rounded up) of ||T^T P T - I||_F, computed in rationals."""
    Pf = [[Fraction(float(v)) for v in row] for row in P]
    Tf = [[Fraction(float(v)) for v in row] for row in T]
    Tt = [list(r) for r in zip(*Tf, strict=True)]
    Q = _frac_matmul(_frac_matmul(Tt, Pf), Tf)
    s = sum((Q[i][j] - (1 if i == j else 0)) ** 2 for i in range(len(Q)) for j in range(len(Q)))
    return float(np.nextafter(math.sqrt(float(s)) * (1 + 1e-12), np.inf))


def extents_upper(P: np.ndarray, c: float) -> np.ndarray:
    """max |x_i| over x^T P x <= c, rounded up: sqrt(c (P^-1)_ii) with P^-1 in rationals."""
    m = P.shape[0]
    A = [
        [Fraction(float(v)) for v in row] + [Fraction(int(i == j)) for j in range(m)]
        for i, row in enumerate(P)
    ]
    for k in range(m):  # Gauss-Jordan (P is positive definite: no pivoting needed)
        piv = A[k][k]
        A[k] = [v / piv for v in A[k]]
        for i in range(m):
            if i != k:
                f = A[i][k]
                A[i] = [a - f * b for a, b in zip(A[i], A[k], strict=True)]
    out = []
    for i in range(m):
        v = Fraction(c) * A[i][m + i]
        out.append(float(np.nextafter(math.sqrt(float(v)) * (1 + 1e-14), np.inf)))
    return np.array(out)


def shell_coordinates(P: np.ndarray, order: tuple[int, ...] | None = None) -> np.ndarray:
    """T with T^T P T ~ I (floats; the proof checks how close, :func:`shell_eps`): T = L^-T of
    the Cholesky factor of P with its coordinates in ``order`` (default as given), rows back in
    x's order. T is then triangular in that order: x_(order[-1]) depends on y's last coordinate
    alone, so the hyperplane x_(order[-1]) = c is a face of the y boxes."""
    perm = list(range(P.shape[0])) if order is None else list(order)
    Pp = P[np.ix_(perm, perm)]
    Tp = np.linalg.inv(np.linalg.cholesky(Pp).T)
    T = np.empty_like(Tp)
    T[perm, :] = Tp
    return T


def _loop(
    scenario: LoadedScenario, controller: str, T: np.ndarray, phi_fn: PhiFn | None = None
) -> tuple[ca.SX, ca.SX, ca.SX, ca.SX, ca.SX, ca.SX]:
    """(t, y, sigma, x, f, dq): symbols, x = T y, the state rate f = (dq~, ddq_d - ddq) of the loop
    the simulation integrates with sgn(dq) = sigma, and dq = dq_d - dq~ (rad/s); ``phi_fn``: the
    SFC in another form (:mod:`.sfc_local`)."""
    exp = scenario.experiment
    setup = Setup(scenario, scenario.robot, scenario.sfc, exp)
    n = setup.n
    loop = closed_loop(setup, controller, phi_fn=phi_fn)
    Pv = ca.DM(parameter_vector(setup, controller=controller))
    npl = len(exp.plant.vector())
    t, y, sigma = ca.SX.sym("t"), ca.SX.sym("y", 2 * n), ca.SX.sym("sigma", n)
    x = ca.mtimes(ca.DM(T), y)
    e, de = x[:n], x[n:]
    qd, dqd, ddqd = (ca.vertcat(*v) for v in scenario.trajectory.evaluate(t, ca))
    q, dq = qd - e, dqd - de
    tau = loop.ctrl(t, q, dq, ca.SX(0, 1), Pv)[0]
    plant = exp.plant
    if plant.saturation:
        lim = ca.DM(np.asarray(plant.effort_limit, float))
        tau = ca.fmin(ca.fmax(tau, -lim), lim)
    amp = np.asarray(plant.disturbance_amplitude, float)
    if np.any(amp != 0):
        fr = ca.DM(np.asarray(plant.disturbance_frequency, float))
        tau = tau + ca.DM(amp) * ca.sin(2 * math.pi * fr * t)
    M, rest, _ = plant_terms(setup, q, dq, Pv[:npl], lambda _v: sigma)
    ddq = ca.solve(M, tau - rest)
    return t, y, sigma, x, ca.vertcat(de, ddqd - ddq), dq


def vdot_functions(
    scenario: LoadedScenario,
    controller: str,
    P: np.ndarray,
    T: np.ndarray,
    cancel: bool = True,
    phi_fn: PhiFn | None = None,
) -> tuple[ca.Function, ca.Function]:
    """(vdot(t, y, sigma), dq(t, y)): dV/dt of the simulated loop with sgn(dq) as the input sigma,
    and the joint velocities dq = dq_d - dq~ (rad/s), at x = T y. ``cancel``: the graph with
    q_d(t) - (q_d(t) - q~) written q~ (:func:`~sfc_verify.certificate.rewrite.cancel_differences`,
    the same real function, far narrower enclosures over a t interval)."""
    t, y, sigma, x, fx, dq = _loop(scenario, controller, T, phi_fn)
    vd = 2 * ca.mtimes(ca.mtimes(x.T, ca.DM(P)), fx)
    if cancel:
        vd = cancel_differences(vd)
    return (
        ca.Function("vdot", [t, y, sigma], [vd], ["t", "y", "sigma"], ["vdot"]),
        ca.Function("dq", [t, y], [dq], ["t", "y"], ["dq"]),
    )


def rate_function(
    scenario: LoadedScenario, controller: str, T: np.ndarray, phi_fn: PhiFn | None = None
) -> ca.Function:
    """f(t, y, sigma) = (dq~, ddq_d - ddq) at x = T y (rad/s, rad/s^2), the graph rewritten as in
    :func:`vdot_functions`: dV/dt = 2 (P T y)^T f."""
    t, y, sigma, _, fx, _ = _loop(scenario, controller, T, phi_fn)
    return ca.Function("rate", [t, y, sigma], [cancel_differences(fx)], ["t", "y", "sigma"], ["f"])


@dataclass(frozen=True)
class ProofResult:
    """Outcome of the branch and bound."""

    proven: bool  #: the whole t range closed
    proven_until_s: float  #: dV/dt < 0 is proven on the shell for t in [t_range[0], this]
    eta_per_s: float | None  #: min over the proven boxes of -(upper bound of dV/dt)
    band_eta: tuple[tuple[float, float, float], ...]  #: (c_lo, c_hi, eta) per level band
    boxes: int  #: boxes evaluated
    seconds: float
    counterexample: tuple[float, np.ndarray] | None = None  #: (t, x) where dV/dt >= 0 is proven
    reason: str = ""
    eps: float = 0.0


#: at most this many boxes in one t piece's initial grid (4 slabs per y coordinate up to 3 joints;
#: 4^12 = 16.8 M boxes at 6 joints, 4^14 = 268 M at 7, would not fit in memory)
MAX_INITIAL_BOXES = 16_384


def _initial_boxes(t_lo: float, t_hi: float, R: float, n2: int) -> tuple[np.ndarray, np.ndarray]:
    """One t piece x s slabs per y coordinate over [-R, R]: s = 4, 3, 2 or 1, the largest with
    s^n2 <= :data:`MAX_INITIAL_BOXES` (4 for up to 3 joints)."""
    s = next(k for k in (4, 3, 2, 1) if k**n2 <= MAX_INITIAL_BOXES)
    ys = np.linspace(-R, R, s + 1)
    grids = np.meshgrid(*([np.arange(s)] * n2), indexing="ij")
    idx = np.stack([g.ravel() for g in grids], axis=1)
    lo = np.concatenate([np.full((len(idx), 1), t_lo), ys[idx]], axis=1)
    hi = np.concatenate([np.full((len(idx), 1), t_hi), ys[idx + 1]], axis=1)
    return lo, hi


def _inputs(lo: np.ndarray, hi: np.ndarray, n2: int) -> list[tuple[np.ndarray, np.ndarray]]:
    return [
        (lo[:, :1], hi[:, :1]),
        (lo[:, 1 : 1 + n2], hi[:, 1 : 1 + n2]),
        (lo[:, 1 + n2 :], hi[:, 1 + n2 :]),
    ]


def _jacobian(rows: list[IV]) -> tuple[np.ndarray, np.ndarray]:
    """The gradient enclosures of the outputs stacked: (B, outputs, D)."""
    lo, hi = [], []
    for v in rows:
        assert v.glo is not None and v.ghi is not None
        lo.append(v.glo)
        hi.append(v.ghi)
    return np.stack(lo, axis=1), np.stack(hi, axis=1)


def _seeds(d: np.ndarray, n2: int) -> list[np.ndarray]:
    """One direction d (B, 1 + n2 + n) of (t, y, sigma) as the seeds of :func:`evaluate`."""
    return [d[:, :1, None], d[:, 1 : 1 + n2, None], d[:, 1 + n2 :, None]]


def clip_to_ball(lo: np.ndarray, hi: np.ndarray, r2: float) -> tuple[np.ndarray, np.ndarray]:
    """Boxes (t, y) cut to contain every point of theirs with |y|^2 <= r2: |y_i| <= b_i with
    b_i^2 = r2 - sum_(j != i) min over the box of y_j^2 (rounded so b_i is an upper bound)."""
    ylo, yhi = lo[:, 1:], hi[:, 1:]
    amin = np.where((ylo <= 0) & (yhi >= 0), 0.0, np.minimum(np.abs(ylo), np.abs(yhi)))
    a2 = np.nextafter(amin * amin, -np.inf)
    rest = np.maximum(
        np.nextafter((np.sum(a2, axis=1, keepdims=True) - a2) * (1 - 1e-15), -np.inf), 0
    )
    b = np.nextafter(
        np.sqrt(np.maximum(np.nextafter(r2 - rest, np.inf), 0.0)) * (1 + 1e-15), np.inf
    )
    out_lo, out_hi = lo.copy(), hi.copy()
    out_lo[:, 1:] = np.maximum(ylo, -b)
    out_hi[:, 1:] = np.minimum(yhi, b)
    return out_lo, out_hi


def _upper_bounds(
    vdot_f: ca.Function,
    rate_f: ca.Function | None,
    pt: tuple[np.ndarray, np.ndarray],
    flo: np.ndarray,
    fhi: np.ndarray,
    n2: int,
    eta_required: float,
    sequential: bool,
    shell: tuple[float, float] | None = None,
    joint: bool = True,
) -> tuple[np.ndarray, IV, np.ndarray]:
    """(upper bound of dV/dt per box, enclosure at the midpoints, share of each coordinate in the
    bound's spread): the product form when ``rate_f`` is given, else the centred form and the
    plain enclosure; then, where ``sequential`` and still undecided, the sequential centred form."""
    mid = 0.5 * (flo + fhi)
    rad = np.nextafter(np.maximum(fhi - mid, mid - flo), np.inf)
    pm = evaluate(vdot_f, _inputs(mid, mid, n2), grad=False)[0]
    g = None
    if rate_f is not None:
        fm = evaluate(rate_f, _inputs(mid, mid, n2), grad=False)
        fmid = (np.stack([v.lo for v in fm], 1), np.stack([v.hi for v in fm], 1))
        jac = _jacobian(evaluate(rate_f, _inputs(flo, fhi, n2)))
        ub, share = product_upper(pm.hi, pt, mid, rad, fmid, jac, shell, joint)
    else:
        g = evaluate(vdot_f, _inputs(flo, fhi, n2))[0]
        share = gradient_terms(g, rad)
        spread = np.nextafter(np.sum(share, axis=1) * (1 + 1e-12), np.inf)
        ub = np.minimum(g.hi, np.nextafter(pm.hi + spread, np.inf))
    u = np.flatnonzero(~((ub < 0) & (ub <= -eta_required)))
    if sequential and len(u):
        gu = evaluate(vdot_f, _inputs(flo[u], fhi[u], n2))[0] if g is None else None
        terms = gradient_terms(gu, rad[u]) if gu is not None else share[u]
        sp = sequential_spread(
            lambda a, b, d: evaluate(vdot_f, _inputs(a, b, n2), seeds=_seeds(d, n2))[0],
            flo[u],
            fhi[u],
            terms,
        )
        ub[u] = np.minimum(ub[u], np.nextafter(pm.hi[u] + sp, np.inf))
    return ub, pm, share


#: seconds between progress lines while one t piece stays open
PROGRESS_S = 10.0


def prove_shell(
    scenario: LoadedScenario,
    controller: str,
    P: np.ndarray,
    c_in: float,
    c_out: float,
    t_range: tuple[float, float],
    max_boxes: int = 1_000_000,
    batch: int = 5_000,
    t_pieces: int = 100,
    bands: int = 8,
    progress: Callable[[str], None] | None = None,
    eta_required: float = 0.0,
    cancel: bool = True,
    sequential: bool = False,
    product: bool = True,
    sign_cases: bool = True,
    clip: bool = True,
    shell_multiplier: bool = True,
    local_sfc_form: bool = True,
    joint_terms: bool = True,
    order: tuple[int, ...] | None = None,
) -> ProofResult:
    """Prove dV/dt <= -eta_required (and < 0) on c_in <= x^T P x <= c_out for t in ``t_range``
    (P exactly as given), one t piece after the other (so a spent budget still says up to which
    t it is proven). ``cancel``: see :func:`vdot_functions`; ``product``: boxes bounded by the
    product form (:mod:`.product`), else by the centred form; ``sequential``: the boxes left
    undecided tried by the sequential centred form (:mod:`.forms`) before a split (no gain
    measured after the product form); ``sign_cases``: where sgn(dq_i) is not known on a box,
    the box is bounded once per value of sgn(dq_i) (:mod:`.signs`) instead of with sigma_i in
    [-1, 1] (on since the SFC's central-cell form: where the boxes straddle dq_i = 0 the sigma
    terms were then what was left; t in [0.61, 0.62] s closes in 9 376 boxes, open after 600 000
    without; before that form x1.36 fewer boxes near t = 0 but x1.2-1.6 more seconds); ``clip``:
    each box cut to the bounding box of its part inside |y|^2 <= c_out / (1 - eps);
    ``shell_multiplier``: the product form bounds dV/dt + alpha (|y|^2 - rho) with the shell's
    rho_in <= |y|^2 <= rho_out (:mod:`.product`), which is >= dV/dt on the shell;
    ``local_sfc_form``: boxes whose (q~, dq~) lie in the SFC's central cell are bounded with the
    SFC written as its exact bilinear form in relu(+-q~_i), relu(+-dq~_i) there
    (:mod:`.sfc_local`; the same real function, without the tents' summed slope hulls);
    ``joint_terms``: the product form bounds the linear and the diagonal quadratic term of each
    y_j together (:func:`~.product.product_upper`); ``order``: the coordinates' order of the
    shell coordinates' Cholesky factor (:func:`shell_coordinates`; on the target case (2, 0, 3, 1)
    took x1.0-1.4 fewer boxes on four windows, not the default: tuned on one case)."""
    t0 = time.perf_counter()
    say = progress or (lambda _m: None)
    if not exact_positive_definite(P):
        return ProofResult(False, t_range[0], None, (), 0, 0.0, None, "P is not positive definite")
    T = shell_coordinates(P, order)
    eps = shell_eps(P, T)
    if not eps < 0.5:
        return ProofResult(False, t_range[0], None, (), 0, 0.0, None, f"ill-conditioned P ({eps})")
    vdot_f, dq_f = vdot_functions(scenario, controller, P, T, cancel)
    rate_f = rate_function(scenario, controller, T) if product else None
    # the SFC's central-cell form for boxes inside that cell (:mod:`.sfc_local`)
    loc: LocalSFC | None = None
    if local_sfc_form and controller != "pd-ff":
        loc = local_sfc(scenario.sfc)
    fns_local = (vdot_f, rate_f)
    if loc is not None:
        fns_local = (
            vdot_functions(scenario, controller, P, T, cancel, loc.phi)[0],
            rate_function(scenario, controller, T, loc.phi) if product else None,
        )
    pt = exact_product(P, T)
    plant = scenario.experiment.plant
    sign_values = coulomb_sign_values(plant.coulomb_positive, plant.coulomb_negative)
    n2 = T.shape[0]
    R = math.sqrt(c_out / (1 - eps))
    r2_out = float(np.nextafter(c_out / (1 - eps) * (1 + 1e-15), np.inf))  # |y|^2 on the shell
    r2_in = float(np.nextafter(c_in / (1 + eps) * (1 - 1e-15), -np.inf))
    shell = (r2_in, r2_out) if shell_multiplier and product else None
    edges = np.linspace(c_in, c_out, bands + 1)
    band_eta = np.full(bands, np.inf)
    eta = np.inf
    done = 0
    cuts = np.linspace(t_range[0], t_range[1], t_pieces + 1)
    heard = time.perf_counter()  # progress within a piece every PROGRESS_S seconds
    for piece in range(t_pieces):
        lo, hi = _initial_boxes(float(cuts[piece]), float(cuts[piece + 1]), R, n2)
        while len(lo):
            if done >= max_boxes:
                return ProofResult(
                    False,
                    float(cuts[piece]),
                    None,
                    (),
                    done,
                    time.perf_counter() - t0,
                    None,
                    f"budget of {max_boxes} boxes spent in t in [{cuts[piece]:.4g}, "
                    f"{cuts[piece + 1]:.4g}] s ({len(lo)} boxes open)",
                    eps,
                )
            take = min(batch, len(lo))  # last in, first out: the open list stays short
            blo, bhi = lo[-take:], hi[-take:]
            lo, hi = lo[:-take], hi[:-take]
            done += take
            if time.perf_counter() - heard > PROGRESS_S:
                heard = time.perf_counter()
                say(
                    f"proof: t in [{cuts[piece]:.4g}, {cuts[piece + 1]:.4g}] s open, {done} of "
                    f"{max_boxes} boxes spent, {len(lo) + take} open"
                )
            # shell membership: V in |y|^2 [1 - eps, 1 + eps]
            ylo, yhi = blo[:, 1:], bhi[:, 1:]
            amin = np.where((ylo <= 0) & (yhi >= 0), 0.0, np.minimum(np.abs(ylo), np.abs(yhi)))
            amax = np.maximum(np.abs(ylo), np.abs(yhi))
            r2lo = np.nextafter(np.sum(amin * amin, axis=1) * (1 - 1e-15), -np.inf)
            r2hi = np.nextafter(np.sum(amax * amax, axis=1) * (1 + 1e-15), np.inf)
            vlo, vhi = r2lo * (1 - eps), r2hi * (1 + eps)
            keep = (vhi >= c_in) & (vlo <= c_out)
            blo, bhi, vlo, vhi = blo[keep], bhi[keep], vlo[keep], vhi[keep]
            if not len(blo):
                continue
            if clip:
                blo, bhi = clip_to_ball(blo, bhi, r2_out)
            # sgn(dq) per box: +1, -1, or [-1, 1] where dq_i may vanish
            dq = evaluate(dq_f, _inputs(blo, bhi, n2)[:2], grad=False)
            slo = np.stack([np.where(d.lo > 0, 1.0, -1.0) for d in dq], axis=1)
            shi = np.stack([np.where(d.hi < 0, -1.0, 1.0) for d in dq], axis=1)
            flo, fhi = np.concatenate([blo, slo], 1), np.concatenate([bhi, shi], 1)
            owner = np.arange(len(flo))
            if sign_cases:
                flo, fhi, owner = sign_copies(flo, fhi, 1 + n2, sign_values)
            inside = np.zeros(len(flo), dtype=bool)
            if loc is not None:
                xlo, xhi = imatmul(T, T, flo[:, 1 : 1 + n2, None], fhi[:, 1 : 1 + n2, None])
                inside = loc.inside(xlo[:, :, 0], xhi[:, :, 0])
            ub_c = np.empty(len(flo))
            pm_c_lo = np.empty(len(flo))
            share_c = np.empty(flo.shape)
            for sel, fns in ((~inside, (vdot_f, rate_f)), (inside, fns_local)):
                if np.any(sel):
                    ub_s, pm_s, share_s = _upper_bounds(
                        *fns,
                        pt,
                        flo[sel],
                        fhi[sel],
                        n2,
                        eta_required,
                        sequential,
                        shell,
                        joint_terms,
                    )
                    ub_c[sel], pm_c_lo[sel], share_c[sel] = ub_s, pm_s.lo, share_s
            ub, pm_lo, share = worst_copy(owner, len(blo), ub_c, pm_c_lo, share_c)
            mid = 0.5 * (np.concatenate([blo, slo], 1) + np.concatenate([bhi, shi], 1))
            ok = (ub < 0) & (ub <= -eta_required)
            if np.any(ok):
                eta = min(eta, float(np.min(-ub[ok])))
                for k in range(bands):
                    inb = ok & (vhi >= edges[k]) & (vlo <= edges[k + 1])
                    if np.any(inb):
                        band_eta[k] = min(band_eta[k], float(np.min(-ub[inb])))
            bad = ~ok
            # a rigorous counterexample: the midpoint's enclosure >= 0, sgn(dq) known there
            cand = bad & (pm_lo >= 0) & np.all(slo == shi, axis=1)
            for k in np.flatnonzero(cand)[np.argsort(-pm_lo[cand])][:10]:
                ym = mid[k, 1 : 1 + n2]
                r2 = float(ym @ ym)
                if r2 * (1 - eps) * (1 - 1e-12) >= c_in and r2 * (1 + eps) * (1 + 1e-12) <= c_out:
                    return ProofResult(
                        False,
                        float(cuts[piece]),
                        None,
                        (),
                        done,
                        time.perf_counter() - t0,
                        (float(mid[k, 0]), T @ ym),
                        "dV/dt >= 0 proven at a point of the shell",
                        eps,
                    )
            if not np.any(bad):
                continue
            # split the undecided boxes along the variable (t or y) of largest |grad| x radius
            blo, bhi = blo[bad], bhi[bad]
            dim = np.argmax(share[bad][:, : 1 + n2], axis=1)
            rows = np.arange(len(blo))
            cut = 0.5 * (blo[rows, dim] + bhi[rows, dim])
            left_hi, right_lo = bhi.copy(), blo.copy()
            left_hi[rows, dim] = cut
            right_lo[rows, dim] = cut
            lo = np.concatenate([lo, blo, right_lo])
            hi = np.concatenate([hi, left_hi, bhi])
        say(f"proof: t in [{cuts[0]:.4g}, {cuts[piece + 1]:.4g}] s closed, {done} boxes")
    bands_out = tuple(
        (float(edges[k]), float(edges[k + 1]), float(band_eta[k])) for k in range(bands)
    )
    return ProofResult(
        True, float(t_range[1]), eta, bands_out, done, time.perf_counter() - t0, None, "", eps
    )
