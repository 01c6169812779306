"""All robot constants of the paper's stability conditions, each in two variants with an enclosure.

``robot_constants(robot, trajectory)`` returns :class:`RobotConstants`; ``.get(name, variant)`` is
a :class:`~sfc_verify.bounds.result.BoundResult`, ``.to_dict()`` the JSON record (schema
``sfc-verify/bounds/1``). Names and units: :data:`~sfc_verify.bounds.spec.UNITS`.

Definitions (paper notes section 5; Kelly, Santibanez & Loria, ch. 4):

- lambda_min_M, lambda_max_M, g_max, qd_dot_max, qd_ddot_max, k_h1_necessary have one definition:
  the ``book`` and ``tight`` entries are the same computation.
- k_M, k_C1, k_C2, k_g: ``book`` = the element-wise formulas (n^2 max|dM_ij/dq_k|, n^2 max|c_ijk|,
  n^3 max|dc_ijk/dq_l|, n max|dg_i/dq_j|), each max certified; ``tight`` = the supremum in the
  defining inequality (:mod:`sfc_verify.bounds.poly.forms`). The book values are valid constants
  too, so
  a tight upper bound is never reported above the book one.
- k_h1: residual dynamics (7) split as h = h0(t, q~) + C(q, dq~) dq_d (C is linear in its second
  argument), so ||C(q, dq~) dq_d|| <= k_C1 ||dq_d||_M ||dq~||: k_h1 = k_C1 ||dq_d||_M, with the book
  or the tight k_C1. This is the smallest value valid for every trajectory with the same ||dq_d||_M
  (C(q, x) w attains k_C1 |x| |w| for some direction w, which such a trajectory may take); the
  smallest value for this trajectory lies between k_h1_necessary and the tight k_h1.
- k_h1_necessary = sup_t ||d/dx [C(q_d(t), x) dq_d(t)]||_2 (q~ = 0 in inequality (10)): any valid
  k_h1 is at least this. Its certified end is the lower one (an attained witness t, evaluated in
  ball arithmetic); its upper end is the tight k_h1 (valid, loose).
- k_h2: h0 is Lipschitz in q~ with L = k_g + k_M ||ddq_d||_M + k_C2 ||dq_d||_M^2 (M, C, g Lipschitz;
  C bilinear) and bounded by B, so ||h0|| <= min(L r, B) <= k_h2 tanh(r) <= k_h2 ||tanh q~|| (r =
  ||q~||, ||tanh x|| >= tanh ||x||) with k_h2 = L s / tanh(s) = B / tanh(B / L), s = B / L (the
  ratio min(L r, B) / tanh r peaks at r = s). k_h2 increases in both L and B, so enclosures of L and
  B give one of k_h2. Bounds on B = sup_{t,q} ||h0||, by the triangle inequality:
    book:  B = 2 g_max + 2 lambda_max{M} ||ddq_d||_M + 2 k_C1 ||dq_d||_M^2
           (||M(x) - M(y)|| <= 2 lambda_max),
    tight: B = 2 g_max + D_M ||ddq_d||_M + 2 k_Cd ||dq_d||_M^2 with the certified suprema
           D_M = sup_{x,y} ||M(x) - M(y)||_2 (<= lambda_max - lambda_min) and
           k_Cd = sup_{q,|v|=1} ||C(q, v) v|| (<= k_C1), as the C-term of h0 is
           C(q_d, v)v - C(q, v)v with v = dq_d; and the tight k_M, k_C2, k_g in L.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from flint import arb
from threadpoolctl import threadpool_limits

from sfc_verify.bounds.certificates import sos as _sos  # noqa: F401
from sfc_verify.bounds.certificates.pivots import lambda_min_pivots, serial_revolute
from sfc_verify.bounds.certificates.pivots_max import MARGINS as PIVOT_MAX_MARGINS
from sfc_verify.bounds.certificates.pivots_max import lambda_max_pivots
from sfc_verify.bounds.certificates.sos_book import MAX_SOLVES as SOS_BOOK_SOLVES
from sfc_verify.bounds.certificates.sos_matrix import MAX_BLOCK as SOS_CLARABEL_BLOCK
from sfc_verify.bounds.certificates.sos_matrix import MAX_BLOCK_FIRST_ORDER as SOS_MAX_BLOCK
from sfc_verify.bounds.certificates.sos_matrix import MAX_GRAM as SOS_MAX_GRAM
from sfc_verify.bounds.certificates.sos_matrix import (
    SosCertificate,
    gram_size,
    lambda_min_certificate,
)
from sfc_verify.bounds.engine.entrywise import EntrywiseBound, entrywise_frobenius
from sfc_verify.bounds.engine.search import Work
from sfc_verify.bounds.methods import closed_form as _closed_form  # noqa: F401  (registers the method)
from sfc_verify.bounds.methods import interval_method as _interval  # noqa: F401
from sfc_verify.bounds.methods import sampled as _sampled
from sfc_verify.bounds.methods.eigen_method import (
    SOS_ATTAIN_BOXES,
    flattening_upper,
    problems,
)
from sfc_verify.bounds.methods.quartic_lift import LIFT_REL_TOL, lift_applies, lift_upper
from sfc_verify.bounds.methods.trajectory_adapter import enclose_q_dq, sample_window_s
from sfc_verify.bounds.methods.trajectory_adapter import sup_norm as trajectory_sup_norm
from sfc_verify.bounds.poly import ckernel
from sfc_verify.bounds.poly.forms import (
    BOOK,
    book_entries,
    joint_domain,
    tensor_entries,
    tight_problem,
)
from sfc_verify.bounds.poly.lift import RobotPolys
from sfc_verify.bounds.poly.trigpoly import cs_point, down, pruning, up
from sfc_verify.bounds.result import METHODS, BoundResult, make_result, method, registered
from sfc_verify.bounds.spec import NAMES, UNITS, VARIANTS, ConstantSpec
from sfc_verify.parallel import TopicProgress, forwarded_progress
from sfc_verify.trajectory import PaperTrajectory

SCHEMA = "sfc-verify/bounds/1"
#: Largest arm whose constants are certified: the polynomial lift of M(q) has up to 5^(n-1) terms
#: per entry (the xArm7's 28 entries: 11 000 terms; with derivatives up to second order 227 000),
#: and one box of the branch and bound cost about 6 ms at n = 7 on the 2-core machine (NumPy, the
#: URDF's frames); with near-exact frames rounded and the compiled evaluator about 0.3-0.5 ms
#: (xArm7's lambda_max{M}: 100 000 boxes in 62 s; issue 22).
MAX_DOF = 7
#: Default work budget: boxes per branch-and-bound search (results do not depend on the clock).
DEFAULT_MAX_BOXES = 100_000
#: Relative threshold of the pruning of the polynomial lift for n >= 3 (see trigpoly.pruning).
PRUNE_REL = 1e-14
#: Largest arm whose tight k_M, k_C1, k_C2 are searched over (torus x unit spheres) by the
#: second-order eigenvalue branch and bound (2n - 3 to 3n - 4 dimensions: at n = 6 about 4 ms per
#: box and a 67 % gap after 50 000 boxes); beyond, the certified Frobenius-norm relaxation.
MAX_SPHERE_SEARCH_DOF = 3
#: Largest arm whose D_M = sup ||M(x) - M(y)|| is searched (2(n - 1) dimensions); beyond, the
#: valid cap lambda_max - lambda_min.
MAX_DIAMETER_SEARCH_DOF = 3
#: Largest arm for which the tight tensor-norm problems (spheres in R^n) are built as polynomials.
MAX_TIGHT_POLY_DOF = 3
#: lambda_min{M} of serial arms with at least this many joints also tries the LDL' pivots of
#: M - mu I (:mod:`sfc_verify.bounds.certificates.pivots`) when the eigenvalue search misses its
#: gap; from
#: PIVOT_FIRST_DOF joints the pivots run first and the search only when they prove nothing.
PIVOT_MIN_DOF = 4
PIVOT_FIRST_DOF = 7
#: Box budget of all pivot attempts together, and the samples of the attained value.
PIVOT_MAX_BOXES = 200_000
PIVOT_SAMPLES = 4000
#: lambda_max{M} of serial arms with at least PIVOT_FIRST_DOF joints: the LDL' pivots of mu I - M
#: (:mod:`sfc_verify.bounds.certificates.pivots_max`) first, with the work's box budget (up to this
#: many), the
#: eigenvalue search only when they prove nothing; the attained value from PIVOT_SAMPLES samples
#: and a Nelder-Mead ascent from the best PIVOT_ASCENTS of them.
PIVOT_MAX_MAX_BOXES = 400_000
PIVOT_ASCENTS = 3
#: Largest arm for which the tight tensor norms are searched over (torus x spheres) by branch and
#: bound; beyond, a certified Frobenius-norm relaxation (or the book value) bounds them.
MAX_SPHERE_DOF = 2
#: The Frobenius SOS of tight k_M: Gram blocks up to this size to Clarabel, larger ones to SCS.
FRO_CLARABEL_BLOCK = 64
#: The scalar SOS of ||g||^2 and ||dg/dq||_F^2 (g_max, k_g): symmetry blocks up to this size go to
#: SCS (a scalar SOS has one block per sign class). Measured, 1 000 iterations each: Panda 243 + 486
#: rows, ~65 s, g_max 79 % -> 0.14 %, k_g 85 % -> 1.6 %; xArm7 one 729-row block, ~135 s, g_max
#: 76 % -> 0.06 %, k_g 83 % -> 1.6 %.
NORM_SOS_MAX_BLOCK = 750
#: Order in which methods are tried (cheapest exact first; sampled only when nothing certified).
TRY_ORDER = ("closed_form", "interval", "sos", "sampled")
_ROBOT = ("lambda_min_M", "lambda_max_M", "k_M", "k_C1", "k_C2", "k_g", "g_max")
#: Constants whose outer end may come from a matrix SOS certificate of an eigenvalue problem (for
#: k_M, k_C1, k_C2: arms with n <= MAX_SPHERE_SEARCH_DOF, where the sphere search attains a value).
_EIGEN_SOS = ("lambda_min_M", "lambda_max_M", "k_M", "k_C1", "k_C2")
#: The order in which the robot constants are handed to a Dask cluster (one task each): the
#: costliest first, measured on 6-DOF arms (Kinova, 2 workers: k_C2 57 s, k_g 47 s, lambda_min
#: 25 s, g_max 24 s, k_M 17 s, k_C1 15 s, lambda_max 12 s), so that the workers finish close
#: together.
CLUSTER_ORDER = ("k_C2", "k_g", "lambda_min_M", "g_max", "k_M", "k_C1", "lambda_max_M")


@dataclass
class RobotConstants:
    """Every constant, variant -> :class:`BoundResult`; plus what it was computed for."""

    robot: str
    dof: int
    rel_tol: float
    trajectory: str
    results: dict[str, dict[str, BoundResult]] = field(default_factory=dict)
    seconds: float = 0.0
    #: variant -> the enclosures (lower, upper) k_h2 was computed from (see :func:`_kh2`), kept so
    #: that k_h2 can be re-evaluated for a slowed-down trajectory (:meth:`residual_at`).
    kh2_parts: dict[str, dict[str, tuple[float, float]]] = field(default_factory=dict, repr=False)

    def get(self, name: str, variant: str = "tight") -> BoundResult:
        if name not in UNITS:
            raise KeyError(f"unknown constant {name!r} (known: {', '.join(NAMES)})")
        if variant not in VARIANTS:
            raise KeyError(f"unknown variant {variant!r} (known: {', '.join(VARIANTS)})")
        return self.results[name][variant]

    def residual_at(self, kappa: float, variant: str = "tight") -> dict[str, float | bool]:
        """k_h1 and k_h2 (same formulas, same robot enclosures) for the trajectory traversed kappa
        >= 1 times slower, q_d(t / kappa): ||dq_d||_M / kappa, ||ddq_d||_M / kappa^2 exactly; kappa
        = inf is the trajectory at rest. Returns {"k_h1", "k_h2", "certified"}."""
        if not kappa >= 1.0:
            raise ValueError("kappa must be >= 1")
        if variant not in self.kh2_parts:
            raise KeyError(f"no trajectory-dependent constants for variant {variant!r}")
        s1 = 0.0 if math.isinf(kappa) else 1.0 / kappa
        s2 = s1 * s1
        parts = dict(self.kh2_parts[variant])
        (v_lo, v_hi), (a_lo, a_hi) = parts["qd_dot_max"], parts["qd_ddot_max"]
        parts["qd_dot_max"] = (v_lo * s1, v_hi * s1)
        parts["qd_ddot_max"] = (a_lo * s2, a_hi * s2)
        k_h1 = self.results["k_h1"][variant]
        k_h2 = self.results["k_h2"][variant]
        r = _kh2(parts, variant, UNITS["k_h2"], k_h2.certified)
        return {
            "k_h1": float(k_h1.value) * s1,
            "k_h2": float(r.value),
            "certified": bool(k_h2.certified),
        }

    def to_dict(self) -> dict[str, Any]:
        return {
            "schema": SCHEMA,
            "robot": self.robot,
            "dof": self.dof,
            "rel_tol": self.rel_tol,
            "trajectory": self.trajectory,
            "seconds": self.seconds,
            "constants": {
                name: {v: r.to_dict() for v, r in variants.items()}
                for name, variants in self.results.items()
            },
        }


def _better(a: BoundResult | None, b: BoundResult) -> bool:
    """Whether b is a better result than a (certified first, then the tighter safe end)."""
    if a is None:
        return True
    if a.certified != b.certified:
        return b.certified
    if not b.certified:
        return False
    return b.value < a.value if b.sense == "max" else b.value > a.value


def _run(spec: ConstantSpec, methods: list[str], rel_tol: float, budget_s: float) -> BoundResult:
    best: BoundResult | None = None
    spent = 0.0
    for name in methods:
        if name == "sampled" and best is not None and best.certified:
            continue
        res = method(name)(spec, rel_tol, budget_s)
        if res is None:
            continue
        spent += res.seconds
        if _better(best, res):
            best = res
        assert best is not None  # _better(None, res) is True
        if best.certified and best.rel_gap <= rel_tol:
            break
    if best is None:
        return not_computed(
            spec.sense, spec.unit, f"not computed: none of the methods {methods} applies"
        )
    return best.with_(seconds=spent)


def not_computed(sense: str, unit: str, why: str) -> BoundResult:
    """A result no method produced: value NaN, no enclosure, never certified."""
    return make_result(sense, None, None, unit, "none", False, 0.0, why)


def check_methods(methods: list[str] | tuple[str, ...] | None) -> None:
    """ValueError unless ``methods`` can bound every constant: closed_form and sos only bound
    lambda{M} (2-DOF) and lambda{M}, g_max, k_g (small arms); k_M, k_C1, k_C2 and the book
    maxima need interval (certified) or sampled (estimate)."""
    chosen = set(methods or METHODS)
    if not chosen & {"interval", "sampled"}:
        raise ValueError(
            f"{', '.join(sorted(chosen))} alone cannot bound k_M, k_C1, k_C2 and the book "
            "constants: add interval (certified) or sampled (estimates)"
        )


def _copy(r: BoundResult, note: str) -> BoundResult:
    return r.with_(note=(r.note + "; " if r.note else "") + note)


def _mul(a: BoundResult, b: BoundResult, unit: str, what: str) -> BoundResult:
    """Product of two non-negative constants (monotone), certified when both are."""
    lo = None if a.lower is None or b.lower is None else down(arb(a.lower) * arb(b.lower))
    cert = a.certified and b.certified
    hi = up(arb(a.value) * arb(b.value)) if cert else None
    est = up(arb(a.value) * arb(b.value))
    if not cert:
        return make_result(
            "max", est, None, unit, "derived", False, 0.0, what + " (from uncertified inputs)"
        )
    return make_result("max", lo, hi, unit, "derived", True, 0.0, what)


def _kh2(
    parts: dict[str, tuple[float, float]], variant: str, unit: str, certified: bool
) -> BoundResult:
    """k_h2 = B / tanh(B / L) from enclosures (lower, upper) of the inputs (see module
    docstring)."""

    def ev(end: int) -> tuple[arb, arb, arb]:
        x = {k: arb(v[end]) for k, v in parts.items()}
        L = x["k_g"] + x["k_M"] * x["qd_ddot_max"] + x["k_C2"] * x["qd_dot_max"] * x["qd_dot_max"]
        if variant == "book":
            DM, kc = 2 * x["lambda_max_M"], x["k_C1"]
        else:
            DM, kc = x["D_M"], x["k_C_diag"]
        B = 2 * x["g_max"] + DM * x["qd_ddot_max"] + 2 * kc * x["qd_dot_max"] * x["qd_dot_max"]
        k = L if B.is_zero() else B / (B / L).tanh()
        return L, B, k

    Ll, Bl, kl = ev(0)
    Lu, Bu, ku = ev(1)
    note = (
        f"L = {float(Lu.mid()):.6g} N m/rad, B = {float(Bu.mid()):.6g} N m, s = B/L = "
        f"{float((Bu / Lu).mid()):.4g} ({'book' if variant == 'book' else 'tight'} inputs)"
    )
    if not certified:
        return make_result(
            "max", up(ku), None, unit, "derived", False, 0.0, note + "; uncertified inputs"
        )
    return make_result("max", down(kl), up(ku), unit, "derived", True, 0.0, note)


def _necessary_kh1(
    polys: RobotPolys, traj, upper: BoundResult, samples: int = 20000
) -> BoundResult:
    """k_h1_necessary: attained lower bound (ball arithmetic at the best sampled t); upper = tight
    k_h1."""
    t0 = time.perf_counter()
    n = polys.n
    k = float(traj.slow_down)
    if isinstance(traj, PaperTrajectory):
        S = max(max((math.log(1e12) / float(d)) ** (1 / 3), 1.0) for d in traj.d) * k
        ts = np.linspace(0.0, 3.0 * S + 4.0 * math.pi * k, samples)
    else:
        ts = np.linspace(0.0, sample_window_s(traj), samples)
    q, dq, _ = traj(ts)
    c = np.array(
        [[[polys.c[i][j][kk].eval_np(q.T) for kk in range(n)] for j in range(n)] for i in range(n)]
    )
    N = np.einsum("ijkt,jt->tki", c, dq)  # N[t, k, i] = sum_j c_ijk dq_j
    norms = np.linalg.norm(N, 2, axis=(1, 2))
    t_best = float(ts[int(np.argmax(norms))])
    # rigorous value at t_best: q_d, dq_d in balls, then y' N x for the top singular pair
    qa, dqa = enclose_q_dq(traj, arb(t_best))
    cs = {v: (qa[v].cos(), qa[v].sin()) for v in range(n)}
    Na = [
        [sum((polys.c[i][j][kk].eval_arb(cs) * dqa[j] for j in range(n)), arb(0)) for i in range(n)]
        for kk in range(n)
    ]
    Nf = np.array([[float(x.mid()) for x in row] for row in Na])
    U, s, Vt = np.linalg.svd(Nf)
    y, x = U[:, 0], Vt[0]
    val = sum(
        (arb(float(y[kk])) * Na[kk][i] * arb(float(x[i])) for kk in range(n) for i in range(n)),
        arb(0),
    )
    norms = (
        sum((arb(float(v)) * arb(float(v)) for v in x), arb(0)).sqrt()
        * sum((arb(float(v)) * arb(float(v)) for v in y), arb(0)).sqrt()
    )  # ||x|| ||y||, = 1 up to rounding
    lo = max(0.0, down(abs(val) / norms) if not val.contains(0) else 0.0)
    note = f"attained at t = {t_best:.6g} s; upper end = the tight k_h1 (valid, not tight)"
    if upper.certified:
        return make_result(
            "min",
            lo,
            max(upper.value, lo),
            UNITS["k_h1_necessary"],
            "interval",
            True,
            time.perf_counter() - t0,
            note,
        )
    return make_result(
        "min",
        lo,
        upper.value,
        UNITS["k_h1_necessary"],
        "interval",
        True,
        time.perf_counter() - t0,
        note + " (upper uncertified)",
    )


def _tight_B_parts(
    polys: RobotPolys,
    res,
    rel_tol: float,
    budget_s: float,
    search: bool = True,
    work=None,
    sos: bool = False,
) -> tuple[dict, str]:
    """Enclosures of D_M = sup_{x,y} ||M(x) - M(y)||_2 and k_C_diag = sup_{q,|v|=1} ||C(q, v) v||
    for the tight bound B (each capped by its valid, looser counterpart: lambda_max - lambda_min and
    k_C1; ``sos``: D_M's upper end from a matrix SOS certificate when its Gram fits)."""
    from sfc_verify.bounds.engine.eig_interval import mass_matrix_diameter
    from sfc_verify.bounds.engine.interval import PolyObjective, maximize_batch, sample_witness
    from sfc_verify.bounds.spec import gap_ok_for

    lmax, lmin, kc1 = (
        res["lambda_max_M"]["tight"],
        res["lambda_min_M"]["tight"],
        res["k_C1"]["tight"],
    )
    if not (lmax.certified and lmin.certified and kc1.certified):
        dmv = lmax.value - lmin.value
        return (
            {"D_M": (dmv, dmv), "k_C_diag": (kc1.value, kc1.value)},
            "B from uncertified lambda_max - lambda_min and k_C1",
        )
    cap_dm = up(arb(lmax.upper) - arb(lmin.lower))
    if not search:  # the interval method is not allowed: the valid caps only
        return (
            {"D_M": (0.0, cap_dm), "k_C_diag": (0.0, kc1.upper)},
            "B with D_M <= lambda_max - lambda_min and k_Cd <= k_C1 "
            "(interval search not requested)",
        )
    if polys.n >= 3:
        # D_M by the second-order eigenvalue search over two copies of the torus (small arms) or
        # its valid cap; k_Cd is the tight k_C1 exactly (Banach: c_ijk is symmetric in i, j)
        from sfc_verify.bounds.methods.eigen_method import diameter

        if polys.n <= MAX_DIAMETER_SEARCH_DOF:
            d_lo, d_hi, how = diameter(polys, rel_tol, work or Work(), cap_dm, sos=sos)
        else:
            d_lo, d_hi = 0.0, cap_dm
            how = f"not searched for n > {MAX_DIAMETER_SEARCH_DOF}: the valid cap"
        dm = (d_lo, d_hi)
        kd = (kc1.lower if kc1.lower is not None else 0.0, kc1.upper)
        note = (
            f"B = 2 g_max + D_M ||ddq_d||_M + 2 k_Cd ||dq_d||_M^2 with D_M = sup||M(x) - M(y)|| in "
            f"[{dm[0]:.5g}, {dm[1]:.5g}] kg m^2 ({how}; capped by lambda_max - lambda_min), k_Cd "
            f"= sup||C(q,v)v||/|v|^2 = the tight k_C1 (Banach's theorem: c_ijk is symmetric in "
            f"i, j) in [{kd[0]:.5g}, {kd[1]:.5g}] kg m^2"
        )
        return {"D_M": dm, "k_C_diag": kd}, note
    r = mass_matrix_diameter(polys.M, rel_tol, budget_s / 2)
    dm = (min(r.lower, cap_dm), min(r.upper, cap_dm))
    if polys.n <= MAX_TIGHT_POLY_DOF:
        pr = tight_problem(polys, "k_C_diag")
        obj = PolyObjective(pr.f, pr.domain)
        L, w = sample_witness(obj, 4096)
        rr = maximize_batch(
            obj, gap_ok_for("sqrt", rel_tol), budget_s=budget_s / 2, lower=L, witness=w
        )
        kd = (down(arb(max(rr.lower, 0.0)).sqrt()), min(up(arb(rr.upper).sqrt()), kc1.upper))
    else:
        kd = (0.0, kc1.upper)
    kd = (min(kd), kd[1])
    note = (
        f"B = 2 g_max + D_M ||ddq_d||_M + 2 k_Cd ||dq_d||_M^2 with D_M = sup||M(x) - M(y)|| in "
        f"[{dm[0]:.5g}, {dm[1]:.5g}] kg m^2, k_Cd = sup||C(q,v)v||/|v|^2 in "
        f"[{kd[0]:.5g}, {kd[1]:.5g}] kg m^2"
    )
    return {"D_M": dm, "k_C_diag": kd}, note


def k_h2_necessary_sampled(
    robot, traj, count_t: int = 60, count_q: int = 40, seed: int = 0
) -> tuple[float, float, np.ndarray]:
    """Largest ||h0(t, q~)|| / ||tanh q~|| found by sampling (t, q~) and refining with Nelder-Mead:
    q~' = 0 in inequality (10) shows that ANY valid k_h2 is at least this (floating point, sampled).
    Returns (ratio, t, q~)."""
    from scipy.optimize import minimize

    rng = np.random.default_rng(seed)
    n = robot.n
    if isinstance(traj, PaperTrajectory):
        T = (
            3.0
            * float(traj.slow_down)
            * max((math.log(1e12) / float(d)) ** (1 / 3) for d in traj.d)
            + 4 * math.pi
        )
    else:
        T = sample_window_s(traj)

    def ratio(t: float, qt: np.ndarray) -> float:
        qd, dqd, ddqd = traj(t)
        q = qd - qt
        h0 = (
            (robot.M(qd) - robot.M(q)) @ ddqd
            + (robot.C(qd, dqd) - robot.C(q, dqd)) @ dqd
            + robot.g(qd)
            - robot.g(q)
        )
        den = np.linalg.norm(np.tanh(qt))
        return float(np.linalg.norm(h0) / den) if den > 0 else 0.0

    cands = []
    for t in rng.uniform(0.0, T, count_t):
        for qt in rng.uniform(-np.pi, np.pi, (count_q, n)) * rng.uniform(0.05, 1.0, (count_q, 1)):
            cands.append((ratio(t, qt), t, qt))
    cands.sort(key=lambda c: -c[0])
    best = cands[0]
    for _, t, qt in cands[:4]:
        res = minimize(
            lambda z: -ratio(z[0], z[1:]),
            np.concatenate([[t], qt]),
            method="Nelder-Mead",
            options={"maxiter": 300, "xatol": 1e-8, "fatol": 1e-10},
        )
        if -res.fun > best[0] and res.x[0] >= 0:
            best = (-res.fun, res.x[0], res.x[1:])
    return best


def _frobenius_upper(
    polys: RobotPolys,
    name: str,
    n: int,
    rel_tol: float,
    budget_s: float,
    max_boxes: int = DEFAULT_MAX_BOXES,
    sos: bool = False,
) -> tuple[float, str]:
    """Certified upper bound of sup_q ||T(q)||_F for the tensor behind ``name`` (a valid bound of
    the tight constant): branch and bound on sum_e T_e^2 for n <= 3; for k_M of larger arms with
    ``sos``, a verified scalar SOS of sum_e T_e^2 when its Gram blocks fit (UR5: 625 rows in blocks
    of at most 188; the Frobenius norm of dM is within 0.3 % of the tight k_M there); otherwise
    sqrt(sum_e (sum |coef_e|)^2)."""
    from sfc_verify.bounds.engine.interval import PolyObjective, maximize_batch, sample_witness
    from sfc_verify.bounds.spec import gap_ok_for

    entries = tensor_entries(polys, name)
    if n <= MAX_TIGHT_POLY_DOF:
        f = entries[0] * entries[0]
        for p in entries[1:]:
            f = f + p * p
        obj = PolyObjective(f, joint_domain(n))
        L, w = sample_witness(obj, 2048)
        res = maximize_batch(
            obj,
            gap_ok_for("sqrt", rel_tol),
            budget_s=budget_s,
            lower=L,
            witness=w,
            max_boxes=max_boxes,
        )
        return up(arb(res.upper).sqrt()), "(branch and bound on its square)"
    total = arb(0)
    for p in entries:
        b = arb(p.sup_abs_coefs())
        total += b * b
    coef = up(total.sqrt())
    if sos and name == "k_M":
        got = _frobenius_sos(entries)
        if got is not None and got[0] < coef:
            return got
    return coef, "(entries bounded by their coefficient sums)"


def _frobenius_sos(
    entries: list,
    max_block_first_order: int = SOS_MAX_BLOCK,
    progress=None,
    label: str = "Frobenius norm",
) -> tuple[float, str] | None:
    """sup_q sqrt(sum_e p_e(q)^2) from a verified scalar SOS of the square, or None when its Gram
    (estimated from the entries' degrees before the square is built) is above the SOS limit, a
    symmetry block is above ``max_block_first_order`` rows, or no certificate is found
    (``progress``, ``label``: the SCS progress lines)."""
    half: dict[int, int] = {}
    for p in entries:  # (terms below 1e-12 of the entry's largest go to the pruned tail)
        scale = max((abs(float(c.mid())) for c in p.terms.values()), default=0.0)
        for m, c in p.terms.items():
            if abs(float(c.mid())) > 1e-12 * scale:
                for v, cp, sp in m:
                    half[v] = max(half.get(v, 0), cp + sp)
    if math.prod(2 * h + 1 for h in half.values()) > SOS_MAX_GRAM:  # the square's row basis
        return None
    with pruning(1e-14):  # (pruned terms stay in the polynomial's tail: in the residual)
        f = entries[0] * entries[0]
        for p in entries[1:]:
            f = f + p * p
    cert = lambda_min_certificate(
        [[-f]],
        max_block=FRO_CLARABEL_BLOCK,
        max_block_first_order=max_block_first_order,
        progress=progress,
        label=label,
    )
    if cert is None:
        return None
    # (sup f >= 0, so a sound certificate's -lower is never negative)
    return up(arb(-cert.lower).sqrt()), (
        f"(verified scalar SOS of its square: Gram {cert.gram} rows in blocks {cert.blocks}, "
        f"{cert.solver})"
    )


def _norm_sos(
    polys: RobotPolys, name: str, searched: BoundResult, t0: float, progress=None
) -> BoundResult:
    """g_max or k_g of an arm whose eigenvalue search left a gap: the upper end from a verified
    scalar SOS of ||g(q)||^2 (g_max: exact) or of ||dg/dq(q)||_F^2 (k_g: valid, the Frobenius norm
    of the gravity Hessian is 1.4-2.3 % above its spectral norm on SO-100, Kinova, Z1, Panda and
    xArm7, sampled), when its Gram fits; the lower end stays the attained value (``t0``: when the
    constant's computation started, s). ``searched`` unchanged (with a note) otherwise."""
    if not searched.certified or searched.upper is None or searched.lower is None:
        return searched
    if name == "g_max":
        entries, what = list(polys.g), "||g(q)||"
    else:
        entries, what = [p for row in polys.dg for p in row], "||dg/dq(q)||_F (>= ||dg/dq||_2)"
    entries = [p for p in entries if not p.is_zero()]
    got = _frobenius_sos(entries, NORM_SOS_MAX_BLOCK, progress, name) if entries else None
    if got is None:
        note = (
            "; scalar SOS of its square: not attempted (Gram or a symmetry block too large) "
            "or no certificate"
        )
        return searched.with_(note=searched.note + note)
    upper, how = got
    if upper < searched.lower:  # cannot happen for a sound certificate and search
        raise AssertionError(f"{name}: SOS upper end {upper} below the attained {searched}")
    if upper >= searched.upper:
        return searched.with_(note=searched.note + f"; also tried: sup {what} {how} (not lower)")
    return make_result(
        "max",
        searched.lower,
        upper,
        searched.unit,
        "sos",
        True,
        time.perf_counter() - t0,
        f"upper = sup {what} {how}; lower = attained ({searched.method}: "
        + searched.note.split(";")[0]
        + ")",
    )


def _g_max_componentwise(
    robot, polys: RobotPolys, methods: list[str], rel_tol: float, budget_s: float
) -> BoundResult:
    """g_max for large arms, where ||g||^2 is too big a polynomial: sup ||g|| <= sqrt(sum_i sup
    g_i^2), each sup |g_i| certified by branch and bound; the lower end is sampled (floating point).
    """
    t0 = time.perf_counter()
    est = _sampled.numeric_tight_sample(robot, "g_max", count=20000)
    if "interval" not in methods:
        return make_result(
            "max",
            est,
            None,
            UNITS["g_max"],
            "sampled",
            False,
            time.perf_counter() - t0,
            "sampled estimate",
        )
    from sfc_verify.bounds.engine.interval import maximize_abs_family

    total = arb(0)
    for gi in polys.g:
        if gi.is_zero():
            continue
        r = maximize_abs_family([gi], joint_domain(polys.n), rel_tol, budget_s / polys.n)
        total += arb(r.upper) * arb(r.upper)
    hi = max(up(total.sqrt()), est)
    return make_result(
        "max",
        est,
        hi,
        UNITS["g_max"],
        "interval",
        True,
        time.perf_counter() - t0,
        "upper = sqrt(sum_i (sup |g_i|)^2), each sup certified (valid, not tight); lower sampled",
    )


def _work(max_boxes: int, budget_s: float, client, progress) -> Work:
    """A fresh work budget for one constant: the box budget and an outer deadline."""
    return Work(
        max_boxes=max_boxes,
        deadline=time.monotonic() + budget_s,
        client=client,
        progress=progress,
    )


def _relaxed_tensor_norm(
    robot,
    polys: RobotPolys,
    name: str,
    book: BoundResult,
    rel_tol: float,
    budget_s: float,
    t0,
    sos: bool = False,
    work: Work | None = None,
) -> BoundResult:
    """Tight k_M, k_C1, k_C2 when the sphere search is not run: a certified upper bound from the
    flattening (n > MAX_SPHERE_SEARCH_DOF, with a ``work`` budget: the Fourier-basis eigenvalue
    search of :func:`~sfc_verify.bounds.methods.eigen_method.flattening_upper`), the Frobenius norm
    or
    the book value, whichever is lowest; a sampled attained lower end."""
    n = polys.n
    est = _sampled.numeric_tensor_sample(robot, name, count=4000 if n <= 3 else 1500)
    if not book.certified:
        return make_result(
            "max",
            est,
            None,
            UNITS[name],
            "sampled",
            False,
            time.perf_counter() - t0,
            "sampled estimate",
        )
    fro, how = _frobenius_upper(polys, name, n, rel_tol, budget_s, sos=sos)
    hi = min(book.value, fro)
    src = "the Frobenius norm " + how if fro < book.value else "the certified book value"
    why = "the operator norm is <= the Frobenius norm"
    method = "sos" if fro < book.value and "SOS" in how else "interval"
    if work is not None and n > MAX_SPHERE_SEARCH_DOF:
        got = flattening_upper(polys, name, rel_tol, work)
        if got[0] is None:
            why += f"; the flattening bound was {got[1]}"
            ent = _entrywise(polys, name, rel_tol, work)
            if ent.upper < hi:
                hi, method = ent.upper, "interval"
                src = (
                    "the Frobenius norm with each entry's sup |p| certified (entrywise branch "
                    f"and bound in the Fourier basis: {ent.searched} of {ent.distinct} distinct "
                    f"entries searched, {ent.boxes} boxes"
                    + _budget_words(ent.converged, ent.boxes, ent.timed_out, work)
                    + "; the other entries bounded by their coefficient sums; "
                    f"the coefficient-sum bound: {fro:.6g})"
                )
        elif got[0] < hi:
            flat, res, route = got
            hi, method = flat, "interval"
            src = (
                f"sqrt(sup_q lambda_max(T T')), T a flattening of the tensor ({route}; "
                f"Fourier-basis eigenvalue branch and bound, {res.boxes} boxes"
                + _budget_words(res.converged, res.boxes, res.timed_out, work)
                + f"; the Frobenius-norm bound: {fro:.6g})"
            )
            why = (
                "a multilinear form is at most the spectral norm of any flattening of it, "
                "||T(w, x, y)|| <= ||T_(k)||_2 ||w|| ||x (x) y||"
            )
        else:
            why += f"; also searched: the flattening bound {got[0]:.6g} (not lower)"
        if got[0] is not None and got[0] > 0 and name == "k_C1" and lift_applies(polys):
            lift_tol = max(rel_tol, LIFT_REL_TOL)  # (a target out of reach spreads the budget)
            lift = lift_upper(polys, lift_tol, work)
            if lift.upper < hi:
                flat_words = (
                    f", searched to a gap of {lift_tol:g}; the flattening's bound: {got[0]:.6g}"
                )
                hi, method = lift.upper, "interval"
                src = (
                    lift.how()
                    + _budget_words(
                        lift.search.converged, lift.search.boxes, lift.search.timed_out, work
                    )
                    + flat_words
                )
                why = (
                    "||C(q, v) v||^2 = z'(T'T + L)z - z'Lz with z = sym(v (x) v), |z| = |v|^2, "
                    "so k_C1^2 <= sup lambda_max(T'T + L) + sup_{|v| = 1} |z'Lz|"
                )
            else:
                why += f"; also searched: the null-quartic lift {lift.upper:.6g} (not lower)"
    return make_result(
        "max",
        est,
        max(hi, est),
        UNITS[name],
        method,
        True,
        time.perf_counter() - t0,
        f"n = {n}: upper = {src} (valid, not tight: {why}); "
        "lower = best local maximum of sampled multilinear forms (floating point)",
    )


def _budget_words(converged: bool, boxes: int, timed_out: bool, work: Work) -> str:
    """What stopped a search short of its gap, for a note ('' when it converged)."""
    spent = not converged and boxes >= work.max_boxes
    return (f", budget of {work.max_boxes} boxes spent" if spent else "") + (
        "; stopped by the wall-clock budget_s" if timed_out else ""
    )


def _entrywise(polys: RobotPolys, name: str, rel_tol: float, work: Work) -> EntrywiseBound:
    """sup_q ||T(q)||_F of the tensor behind ``name`` from certified sups of its entries
    (:func:`~sfc_verify.bounds.engine.entrywise.entrywise_frobenius`, the budget of ``work``)."""
    return entrywise_frobenius(
        tensor_entries(polys, name), joint_domain(polys.n), rel_tol, work, label=name
    )


def _tighter(a: BoundResult, b: BoundResult) -> BoundResult:
    """The intersection of two certified enclosures of the same constant (a if b is not
    certified)."""
    if not b.certified:
        return a
    if not a.certified:
        return b
    lo = max(x for x in (a.lower, b.lower) if x is not None)
    hi = min(x for x in (a.upper, b.upper) if x is not None)
    base = a if (a.upper or math.inf) <= (b.upper or math.inf) else b
    other = b if base is a else a
    note = base.note
    if other.note and other is b:
        note += "; also searched: " + other.note
    elif other.note:
        note += "; intersected with: " + other.note.split(";")[0]
    if other.lower is not None and base.lower is not None and other.lower > base.lower:
        note += "; lower end from " + other.method + " (" + other.note.split(";")[0] + ")"
    return base.with_(lower=lo, upper=max(hi, lo), value=max(hi, lo), note=note)


def _eigen_certificate(polys: RobotPolys, name: str, progress) -> tuple[SosCertificate | None, str]:
    """The matrix SOS certificate of ``name`` (:data:`_EIGEN_SOS`): of M for lambda_min, of -A for
    a supremum of lambda_max(A); (None, why) when its Gram is too large or the solver fails. The
    eigenvalue forms of k_M, k_C1, k_C2 go to SCS whatever their block sizes (ur5_3dof k_C2: Gram
    729 rows in 16 blocks <= 60; Clarabel 135 s, SCS 2.9 s to the same bound: Clarabel's cost grows
    with the number of coefficient equations, here 10^4)."""
    if name == "lambda_min_M":
        S = polys.M
    elif name == "lambda_max_M":
        S = [[-p for p in row] for row in polys.M]
    else:
        ((A, _dom),) = problems(polys, name)
        S = [[-p for p in row] for row in A]
    size = gram_size(S)
    if size > SOS_MAX_GRAM:
        return None, f"not attempted (Gram {size} rows, above {SOS_MAX_GRAM})"
    # (the eigenvalue forms of k_M, k_C1, k_C2 to SCS whatever their block sizes: see above)
    first_order = name not in ("lambda_min_M", "lambda_max_M")
    cert = lambda_min_certificate(
        S, progress=progress, label=name, max_block=0 if first_order else SOS_CLARABEL_BLOCK
    )
    if cert is None:
        return (
            None,
            f"no certificate (Gram blocks above {SOS_MAX_BLOCK} rows, or the solver failed)",
        )
    return cert, ""


def _sos_eigen(
    searched: BoundResult,
    cert: SosCertificate,
    boxes: int | None,
    name: str = "lambda_min_M",
    n: int = 0,
) -> BoundResult:
    """inf_q lambda_min(M(q)) (``name`` lambda_min_M) or a supremum sup lambda_max(A) (the other
    :data:`_EIGEN_SOS` constants: A = M, or the eigenvalue form of k_M, k_C1, k_C2 over q and unit
    vectors, :func:`~sfc_verify.bounds.methods.eigen_method.problems`) with the outer end from a
    verified
    matrix sum of squares (:mod:`sfc_verify.bounds.certificates.sos_matrix`; for a supremum a
    certificate for
    -A: lambda_max(A) <= -t) when it is tighter than the searched one; the inner end stays the
    attained value of the search (``boxes``: the search's reduced budget, for the note; None: its
    whole budget; ``n``: the arm's joints, for the note). ``searched`` unchanged (with a note) when
    the certificate is not tighter or the search has no attained end."""
    if not searched.certified or searched.upper is None or searched.lower is None:
        return searched
    syms = "; ".join(s.describe() for s in cert.symmetries) or "none"
    of = {"lambda_min_M": "M", "lambda_max_M": "-M"}.get(
        name, f"-A(q, u) (sup lambda_max(A) = {name}; angles q{n + 1}.. are the unit vectors')"
    )
    how = (
        f"matrix SOS of {of} on the cos/sin lift: Gram {cert.gram} rows in blocks {cert.blocks} "
        f"(sign symmetries: {syms}), SDP ({cert.solver}) t = {cert.t:.7g}, verified residual "
        f"<= {cert.rho:.2g}"
    )  # no time in the note: the JSON apart from `seconds` is load-independent
    search = searched.note
    if boxes is not None:  # its own outer end is not used: it ran only to attain a value
        search = search.split(";")[0] + f", {boxes} boxes to attain a value"
    if name == "lambda_min_M":
        if cert.lower > searched.upper:  # cannot happen for a sound certificate and search
            raise AssertionError(f"matrix SOS lower end {cert.lower} above the attained {searched}")
        if cert.lower <= searched.lower:
            return searched.with_(
                note=searched.note + f"; also tried: {how} (lower end not higher)"
            )
        lo, hi = cert.lower, searched.upper
        note = f"lower = {how}; upper = attained ({searched.method}: {search})"
    else:
        upper = -cert.lower  # exact negation of a downward-rounded float
        if upper < searched.lower:
            raise AssertionError(f"matrix SOS upper end {upper} below the attained {searched}")
        if upper >= searched.upper:
            tried = f"; also tried: {how} (upper end not lower)"
            return searched.with_(note=searched.note + tried)
        lo, hi = searched.lower, upper
        note = f"upper = {how}; lower = attained ({searched.method}: {search})"
    sense = "min" if name == "lambda_min_M" else "max"
    return make_result(
        sense, lo, hi, searched.unit, "sos", True, searched.seconds + cert.seconds, note
    )


def _robot_constant(
    name: str,
    robot,
    polys: RobotPolys,
    methods: list[str],
    rel_tol: float,
    budget_s: float,
    make_work,
) -> dict[str, BoundResult]:
    """Both variants of one robot constant (lambda{M}, k_M, k_C1, k_C2, k_g, g_max), on the
    polynomials of the rounded frames when ``polys`` has them (their tails carry the difference
    bound), except lambda_min{M}: on the URDF arm's own polynomials (``polys.raw``), since the
    difference bound may exceed it (see :mod:`sfc_verify.bounds.poly.frames`). The note says
    which."""
    notes = []
    use = polys
    if polys.raw is not None and name == "lambda_min_M":
        use = polys.raw
        notes.append(
            "the URDF arm's own polynomials (not those of its rounded frames: their difference "
            "bound may exceed lambda_min)"
        )
    elif polys.raw is not None:
        notes.append(polys.rounding.describe())
    out = None
    why_not: list[str] = []  # why the pivots proved nothing, for the note
    if (
        name == "lambda_max_M"
        and "interval" in methods
        and polys.n >= PIVOT_FIRST_DOF
        and serial_revolute(robot.tree)
    ):
        # 7 joints: the pivots of mu I - M first, the eigenvalue search only when they prove
        # nothing (xArm7 at 100 000 boxes: [2.23, 9.55] kg m^2)
        raw = polys.raw if polys.raw is not None else polys
        why_max: list[str] = []
        pivots_max = _pivot_lambda_max(robot, raw, make_work(), why_max)
        if pivots_max is not None:
            note = "the URDF arm's own frames (the pivots) and polynomials (the attained value)"
            return {v: _copy(r, note) for v, r in pivots_max.items()}
        notes.append(
            "also tried: LDL' pivots of mu I - M (bounds/certificates/pivots_max.py): "
            + why_max[-1]
        )
    pivot_ok = (
        name == "lambda_min_M"
        and "interval" in methods
        and polys.n >= PIVOT_MIN_DOF
        and serial_revolute(robot.tree)
    )
    if pivot_ok and polys.n >= PIVOT_FIRST_DOF:
        # 7 joints: the pivots first (seconds), the eigenvalue search (0 there, and tens of
        # minutes) only when they prove nothing
        out = _pivot_lambda_min(robot, use, None, make_work(), why_not)
    by_pivots = out is not None
    if out is None:
        out = _robot_constant_on(name, robot, use, methods, rel_tol, budget_s, make_work)
        tight = out["tight"]
        if (
            pivot_ok
            and tight.certified
            and tight.lower is not None
            and tight.upper is not None
            and tight.lower < (1.0 - rel_tol) * tight.upper
        ):
            better = _pivot_lambda_min(robot, use, tight, make_work(), why_not)
            if better is not None:
                out, by_pivots = better, True
    if why_not and not by_pivots:
        notes.append(
            "also tried: LDL' pivots of M - mu I (bounds/certificates/pivots.py): " + why_not[-1]
        )
    fallback = ckernel.evaluator_note()
    if polys.n >= 3 and "interval" in methods and fallback:
        notes.append(fallback + ": the same enclosures, slower")
    for note in notes:
        out = {v: _copy(r, note) for v, r in out.items()}
    return out


def _rayleigh_ball(polys: RobotPolys, q: np.ndarray, vec: np.ndarray) -> arb:
    """v' M(q) v / v'v in ball arithmetic on ``polys`` (kg m^2), v the floats of ``vec`` taken
    as exact: a value of M's Rayleigh quotient, so an attained eigenvalue bound at q."""
    n = polys.n
    v = [arb(float(x)) for x in vec]
    cs = cs_point(list(q))
    num = arb(0)
    for i in range(n):
        for j in range(n):
            num += v[i] * v[j] * polys.M[i][j].eval_arb(cs)
    return num / sum((x * x for x in v), arb(0))


def _attained_lambda_min(robot, polys: RobotPolys, samples: int = PIVOT_SAMPLES) -> float:
    """A rigorous upper bound of inf_q lambda_min(M(q)) attained at a sampled point: the
    Rayleigh quotient, in ball arithmetic on ``polys`` (the URDF arm's polynomials), of the
    float eigenvector of the smallest sampled eigenvalue (fixed seed)."""
    n = robot.n
    rng = np.random.default_rng(0)
    best, qb = math.inf, np.zeros(n)
    for q in rng.uniform(-math.pi, math.pi, (samples, n)):
        lam = float(np.linalg.eigvalsh(robot.M(q))[0])
        if lam < best:
            best, qb = lam, q
    _, V = np.linalg.eigh(robot.M(qb))
    return up(_rayleigh_ball(polys, qb, V[:, 0]))


def _pivot_lambda_min(
    robot,
    polys: RobotPolys,
    searched: BoundResult | None,
    work: Work,
    why_not: list[str] | None = None,
) -> dict[str, BoundResult] | None:
    """lambda_min{M} from the LDL' pivots of M - mu I
    (:mod:`sfc_verify.bounds.certificates.pivots`), with
    the attained upper end of ``searched`` (or one attained here when None): both variants, or
    None when the pivots prove nothing above ``searched``'s lower end (the reason appended to
    ``why_not``)."""
    t0 = time.perf_counter()
    why_not = [] if why_not is None else why_not
    upper = searched.upper if searched is not None else _attained_lambda_min(robot, polys)
    if upper is None or not upper > 0:
        why_not.append("not run (no positive attained value)")
        return None
    bound = lambda_min_pivots(
        robot.tree,
        upper,
        max_boxes=min(work.max_boxes, PIVOT_MAX_BOXES),
        deadline=work.deadline,
        log=why_not,
    )
    if bound is None:
        return None
    if searched is not None and searched.lower is not None and bound.mu <= searched.lower:
        why_not.append(f"proved mu = {bound.mu:.6g}, not above the search's lower end")
        return None
    note = bound.describe() + "; upper = "
    if searched is not None:
        note += f"attained ({searched.method}: {searched.note.split(';')[0]})"
    else:
        note += "attained (Rayleigh quotient at the smallest of sampled eigenvalues)"
    seconds = time.perf_counter() - t0 + (searched.seconds if searched is not None else 0.0)
    tight = make_result(
        "min", bound.mu, upper, UNITS["lambda_min_M"], "interval", True, seconds, note
    )
    return {"book": _copy(tight, "book = tight (one definition)"), "tight": tight}


def _attained_lambda_max(
    robot, polys: RobotPolys, samples: int = PIVOT_SAMPLES, ascents: int = PIVOT_ASCENTS
) -> tuple[float, float]:
    """(a rigorous lower bound of sup_q lambda_max(M(q)), the float value it came from): the
    largest of ``samples`` sampled lambda_max (fixed seed) raised by a Nelder-Mead ascent from
    the best ``ascents`` of them (floats), then the Rayleigh quotient, in ball arithmetic on
    ``polys`` (the URDF arm's polynomials), of the float eigenvector at the best point."""
    from scipy.optimize import minimize

    n = robot.n
    Q = np.random.default_rng(0).uniform(-math.pi, math.pi, (samples, n))
    lam = np.array([float(np.linalg.eigvalsh(robot.M(q))[-1]) for q in Q])
    best, qb = float(lam.max()), Q[int(np.argmax(lam))]
    for q0 in Q[np.argsort(lam)[::-1][:ascents]]:
        r = minimize(
            lambda q: -float(np.linalg.eigvalsh(robot.M(q))[-1]),
            q0,
            method="Nelder-Mead",
            options={"maxiter": 3000, "xatol": 1e-9, "fatol": 1e-13},
        )
        if -float(r.fun) > best:
            best, qb = -float(r.fun), np.asarray(r.x, dtype=float)
    _, V = np.linalg.eigh(robot.M(qb))
    return down(_rayleigh_ball(polys, qb, V[:, -1])), best


def _pivot_lambda_max(
    robot,
    polys: RobotPolys,
    work: Work,
    why_not: list[str],
    margins: tuple[float, ...] = PIVOT_MAX_MARGINS,
) -> dict[str, BoundResult] | None:
    """lambda_max{M} from the LDL' pivots of mu I - M
    (:mod:`sfc_verify.bounds.certificates.pivots_max`),
    the lower end attained (:func:`_attained_lambda_max` on ``polys``, the URDF arm's
    polynomials): both variants, or None when the pivots prove nothing (the reason appended to
    ``why_not``; ``margins``: of
    :func:`~sfc_verify.bounds.certificates.pivots_max.lambda_max_pivots`)."""
    t0 = time.perf_counter()
    lower, reference = _attained_lambda_max(robot, polys)
    bound = lambda_max_pivots(
        robot.tree,
        reference,
        max_boxes=min(work.max_boxes, PIVOT_MAX_MAX_BOXES),
        deadline=work.deadline,
        margins=margins,
        log=why_not,
    )
    if bound is None:
        return None
    note = (
        bound.describe()
        + "; lower = attained (Rayleigh quotient at the largest of sampled eigenvalues, ascended)"
    )
    tight = make_result(
        "max",
        lower,
        bound.mu,
        UNITS["lambda_max_M"],
        "interval",
        True,
        time.perf_counter() - t0,
        note,
    )
    return {"book": _copy(tight, "book = tight (one definition)"), "tight": tight}


def _robot_constant_on(
    name: str,
    robot,
    polys: RobotPolys,
    methods: list[str],
    rel_tol: float,
    budget_s: float,
    make_work,
) -> dict[str, BoundResult]:
    """Both variants of one robot constant on the polynomials ``polys``."""
    n = polys.n
    t0 = time.perf_counter()
    dom = joint_domain(n)
    large = n >= 3
    tight: BoundResult | None
    sphere_search = name not in ("k_M", "k_C1", "k_C2") or n <= MAX_SPHERE_SEARCH_DOF
    cert: SosCertificate | None = None
    eigen_sos = large and "sos" in methods and (name in _EIGEN_SOS) and sphere_search
    why_none = ""
    if eigen_sos and "interval" in methods:
        # the matrix SOS first: with a certificate the search only has to attain a value
        cert, why_none = _eigen_certificate(polys, name, make_work().progress)
    if large and "interval" in methods and sphere_search:
        # the second-order eigenvalue search (sos for lambda{M} of small arms when it is tighter)
        def search(work: Work) -> BoundResult:
            spec = ConstantSpec(name, "tight", polys, work=work, problem=None)
            if name in ("lambda_min_M", "lambda_max_M", "g_max", "k_g") and n <= MAX_TIGHT_POLY_DOF:
                spec.problem = tight_problem(polys, name)
            return _run(spec, methods, rel_tol, budget_s)

        if cert is not None:
            few = make_work(SOS_ATTAIN_BOXES)  # (the whole budget only if the gap stays above)
            tight = _sos_eigen(search(few), cert, few.max_boxes, name, n)
            if tight.method != "sos" or tight.rel_gap > rel_tol:  # the whole search after all
                tight = _sos_eigen(search(make_work()), cert, None, name, n)
        else:
            tight = search(make_work())
            if name in ("g_max", "k_g") and "sos" in methods and tight.rel_gap > rel_tol:
                tight = _norm_sos(polys, name, tight, t0, make_work().progress)
    elif name in BOOK and n > MAX_SPHERE_DOF and not (name == "k_g" and n <= MAX_TIGHT_POLY_DOF):
        # (k_M, k_C1, k_C2 of n > MAX_SPHERE_SEARCH_DOF: 2n - 3 to 3n - 4 search dimensions)
        tight = None  # relaxation below, once the book value is known
    elif n <= MAX_TIGHT_POLY_DOF or name in ("lambda_min_M", "lambda_max_M"):
        spec = ConstantSpec(
            name, "tight", polys, problem=tight_problem(polys, name), work=make_work()
        )
        tight = _run(spec, methods, rel_tol, budget_s)
    elif name == "g_max":
        tight = _g_max_componentwise(robot, polys, methods, rel_tol, budget_s)
    else:
        tight = None
    if eigen_sos and tight is not None:
        if cert is None and "interval" in methods:
            tight = tight.with_(note=tight.note + f"; matrix SOS: {why_none}")
        tight = tight.with_(seconds=time.perf_counter() - t0)
    if name not in BOOK:
        assert tight is not None
        return {"book": _copy(tight, "book = tight (one definition)"), "tight": tight}
    entries, mult = book_entries(polys, name)
    book = _run(
        ConstantSpec(
            name,
            "book",
            polys,
            entries=entries,
            multiplier=mult,
            domain=dom,
            work=make_work(),
            sos_entries=SOS_BOOK_SOLVES if large and "sos" in methods else 0,
        ),
        methods,
        rel_tol,
        budget_s,
    )
    if tight is None:
        tight = _relaxed_tensor_norm(
            robot,
            polys,
            name,
            book,
            rel_tol,
            budget_s,
            t0,
            sos="sos" in methods,
            work=make_work() if "interval" in methods else None,
        )
    elif large and name in ("k_M", "k_C1", "k_C2") and tight.rel_gap > rel_tol:
        # the search stopped on its budget: intersect with the Frobenius / book relaxation
        tight = _tighter(
            tight,
            _relaxed_tensor_norm(
                robot, polys, name, book, rel_tol, budget_s, t0, sos="sos" in methods
            ),
        )
    if tight.certified and book.certified and tight.value > book.value:
        tight = _copy(
            tight.with_(value=book.value, upper=book.value),
            "upper capped by the certified book value",
        )
    return {"book": book, "tight": tight.with_(seconds=time.perf_counter() - t0)}


def _trajectory_constant(name: str, order: int, trajectory, methods, rel_tol, budget_s):
    t0 = time.perf_counter()
    if "interval" in methods:
        nb = trajectory_sup_norm(trajectory, order, rel_tol, budget_s)
        r = make_result(
            "max",
            nb.lower,
            nb.upper,
            UNITS[name],
            "interval",
            True,
            time.perf_counter() - t0,
            nb.note + ("" if nb.converged else "; budget exhausted"),
        )
    else:
        ts = np.linspace(0, 200 * trajectory.slow_down, 400001)
        vals = np.linalg.norm(trajectory(ts)[order], axis=0)
        r = make_result(
            "max",
            float(vals.max()),
            None,
            UNITS[name],
            "sampled",
            False,
            time.perf_counter() - t0,
            "sampled on t in [0, 200 kappa] s",
        )
    return {"book": _copy(r, "book = tight (one definition)"), "tight": r}


def _uncertified_reason(g: dict[str, BoundResult]) -> str:
    bad = [k for k, r in g.items() if not r.certified]
    return "uncertified inputs: " + ", ".join(bad) if bad else ""


def _residual_constants(
    out: RobotConstants, robot, polys, trajectory, methods, rel_tol, budget_s, make_work
) -> None:
    """k_h1, k_h2 (both variants) and k_h1_necessary from the robot and trajectory constants."""
    res = out.results
    for variant in VARIANTS:
        g = {k: res[k][variant] for k in _ROBOT + ("qd_dot_max", "qd_ddot_max")}
        res.setdefault("k_h1", {})[variant] = _mul(
            g["k_C1"], g["qd_dot_max"], UNITS["k_h1"], f"k_C1 ({variant}) * ||dq_d||_M"
        )
        cert = all(r.certified for r in g.values())
        parts = {}
        for k, r in g.items():
            lo = r.lower if r.lower is not None else r.value
            hi = r.upper if r.upper is not None else r.value
            parts[k] = (lo, hi) if k != "lambda_min_M" else (hi, lo)  # enters B negatively
        t_b = time.perf_counter()
        extra_note = ""
        if variant == "tight":
            extra, extra_note = _tight_B_parts(
                polys, res, rel_tol, budget_s, "interval" in methods, make_work(), "sos" in methods
            )
            parts.update(extra)
        r_h2 = _kh2(parts, variant, UNITS["k_h2"], cert)
        if not cert:
            r_h2 = _copy(r_h2, _uncertified_reason(g))
        res.setdefault("k_h2", {})[variant] = r_h2
        out.kh2_parts[variant] = dict(parts)
        if variant == "tight":
            nec, t_n, q_n = k_h2_necessary_sampled(robot, trajectory)
            extra_note += (
                f"; any valid k_h2 >= {nec:.5g} N m (||h0||/||tanh q~|| at t = {t_n:.4g} s, "
                f"q~ = {np.array2string(q_n, precision=3)} rad; sampled, floating point)"
            )
            res["k_h2"][variant] = _copy(res["k_h2"][variant], extra_note).with_(
                seconds=time.perf_counter() - t_b
            )
    nec_kh1 = _necessary_kh1(polys, trajectory, res["k_h1"]["tight"])
    res["k_h1_necessary"] = {
        "book": _copy(nec_kh1, "book = tight (one definition)"),
        "tight": nec_kh1,
    }


def _polys(robot) -> RobotPolys:
    """The lifted M(q), g(q) of ``robot`` (pruned for n >= 3: :data:`PRUNE_REL`), with its
    near-exact frames rounded and the difference bound carried in the tails
    (:meth:`RobotPolys.from_tree_rounded`; ``raw`` then holds the URDF arm's own lift)."""
    if robot.n >= 3:
        return RobotPolys.from_tree_rounded(robot.tree, PRUNE_REL)
    return RobotPolys.from_tree(robot.tree)


def _constant_task(
    name: str, robot, methods: list[str], rel_tol: float, budget_s: float, max_boxes: int, topic
) -> dict[str, BoundResult]:
    """One robot constant in a Dask task: the same computation as the serial run (the
    polynomials rebuilt on the worker, its searches serial there), progress lines published on
    ``topic``."""
    polys = _polys(robot)
    progress = TopicProgress(topic)

    def make_work(boxes: int | None = None) -> Work:
        return _work(
            max_boxes if boxes is None else min(boxes, max_boxes), budget_s, None, progress
        )

    progress(f"{name}: bounding ({', '.join(methods)})")
    with threadpool_limits(limits=1):  # as in the serial run (see robot_constants)
        return _robot_constant(name, robot, polys, methods, rel_tol, budget_s, make_work)


def _constants_on_cluster(
    robot, methods, rel_tol, budget_s, max_boxes, client, say
) -> dict[str, dict[str, BoundResult]]:
    """The robot constants as one Dask task each, the costliest first (:data:`CLUSTER_ORDER`), so
    that the workers run independent constants side by side; each result is the serial one."""
    results: dict[str, dict[str, BoundResult]] = {}
    with forwarded_progress(client, say) as topic:
        arm = client.scatter(robot, broadcast=True)
        futures = {
            name: client.submit(
                _constant_task,
                name,
                arm,
                methods,
                rel_tol,
                budget_s,
                max_boxes,
                topic,
                key=f"sfc-verify-{name}-{topic}",
                priority=len(CLUSTER_ORDER) - i,
            )
            for i, name in enumerate(CLUSTER_ORDER)
        }
        for name in _ROBOT:
            results[name] = futures[name].result()
            r = results[name]["tight"]
            say(f"{name}: {r.method}, [{r.lower}, {r.upper}] {r.unit}, gap {r.rel_gap:.3g}")
    return results


def robot_constants(
    robot,
    trajectory=None,
    rel_tol: float = 1e-3,
    methods: tuple[str, ...] | list[str] | None = None,
    budget_s: float = 600.0,
    trajectory_label: str = "",
    max_boxes: int = DEFAULT_MAX_BOXES,
    client=None,
    progress=None,
) -> RobotConstants:
    """Bound every constant for ``robot`` (a RobotModel) and ``trajectory`` (PaperTrajectory or
    None: then the trajectory-dependent constants are left out).

    Args:
        rel_tol: requested relative gap (upper - lower) / upper of each certified enclosure.
        methods: subset of :data:`~sfc_verify.bounds.result.METHODS` to try, in order (default:
            all); it must contain interval or sampled (:func:`check_methods`).
        budget_s: outer wall-clock stop per constant and method (s). The searches are bounded by
            ``max_boxes``, so the same input gives the same enclosures on any machine load; a
            result stopped by ``budget_s`` says so in its note (it then depends on the load).
        max_boxes: work budget, boxes per branch-and-bound search (a certified bound is returned
            when it is spent, with its wider gap and a note).
        client: a ``distributed.Client`` (for an arm with n >= 3 each robot constant is one Dask
            task, :data:`CLUSTER_ORDER`, and the derived constants' searches are cut into parts;
            results identical to the serial run), or None (serial).
        progress: optional callable(str), told which constant is being bounded and how the gap
            of a running search shrinks (one line per round).

    Raises:
        ValueError: an unknown method, a method set that cannot bound every constant, or an arm
            with more than :data:`MAX_DOF` joints.
    """
    t_all = time.perf_counter()
    unknown = set(methods or []) - set(METHODS)
    if unknown:
        raise ValueError(f"unknown methods {sorted(unknown)}")
    check_methods(methods)
    n = robot.n
    if n > MAX_DOF:
        raise ValueError(
            f"{n} joints: certified constants are computed for arms of at most {MAX_DOF} joints "
            f"(the polynomial lift of M(q) has up to 5^(n-1) terms per entry, and a "
            f"{MAX_DOF}-joint arm already takes minutes)"
        )
    methods = [m for m in TRY_ORDER if m in (methods or METHODS) and m in registered()]
    say = progress or (lambda _msg: None)
    polys = _polys(robot)
    out = RobotConstants(
        robot=robot.name,
        dof=n,
        rel_tol=rel_tol,
        trajectory=trajectory_label or ("none" if trajectory is None else "paper family"),
    )

    def make_work(boxes: int | None = None) -> Work:
        return _work(
            max_boxes if boxes is None else min(boxes, max_boxes), budget_s, client, progress
        )

    # one BLAS thread here and in every Dask task: a multi-threaded BLAS sums in another order,
    # and the SDP solvers' iterates (hence a certificate's last bits) would depend on the worker
    # count and on the cluster's environment
    with threadpool_limits(limits=1):
        if client is not None and n >= 3:
            out.results.update(
                _constants_on_cluster(robot, methods, rel_tol, budget_s, max_boxes, client, say)
            )
        else:
            for name in _ROBOT:
                say(f"{name}: bounding ({', '.join(methods)})")
                out.results[name] = _robot_constant(
                    name, robot, polys, methods, rel_tol, budget_s, make_work
                )
                r = out.results[name]["tight"]
                say(f"{name}: {r.method}, [{r.lower}, {r.upper}] {r.unit}, gap {r.rel_gap:.3g}")
        if trajectory is not None:
            for name, order in (("qd_dot_max", 1), ("qd_ddot_max", 2)):
                say(f"{name}: bounding")
                out.results[name] = _trajectory_constant(
                    name, order, trajectory, methods, rel_tol, budget_s
                )
            say("k_h1, k_h2: derived (tight B: D_M search)")
            _residual_constants(
                out, robot, polys, trajectory, methods, rel_tol, budget_s, make_work
            )
            out.results = {name: out.results[name] for name in NAMES if name in out.results}
    out.seconds = time.perf_counter() - t_all
    return out
