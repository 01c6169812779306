"""The SFC constants rho_i, zeta_i, alpha_i, varphi_i, delta, beta_i (paper section 3, Properties
3-8), computed from the controller itself, exactly, cell by cell.

Why no sampling is needed. With complementary memberships and product inference the centre-average
denominator is 1, and every membership is linear between consecutive breakpoints (constant beyond
the outermost ones). So on every cell of the grid Q x DQ (Q: all error breakpoints, mirrored, and 0;
DQ the same for the rate) phi is bilinear in (q~, dq~), and on the unbounded cells it is constant in
the unbounded direction. Then, for each constant:

* rho_i = sup_{q~ != 0, dq~} D(q~, dq~) / q~ with D = phi(q~, dq~) - phi(0, dq~) (Property 3, first
  sector). For fixed q~ the ratio is linear in dq~ on a cell, so extremal at a DQ point; for fixed
  dq~, D is linear in q~ on a cell, (u + v q)/q is monotone in q, and on the cell touching 0 D(q) =
  q D(b)/b, a constant ratio. So the sup is the largest D(q_k, dq_j)/q_k over the grid (q_k != 0),
  or the limit 0 at |q~| -> infinity.
* zeta_i (Property 3, second sector) likewise with E = phi(q~, dq~) - phi(q~, 0) over dq~; and
  zeta_i (Property 8) = sup |phi(0, dq~)| / |dq~|, one-dimensional, same argument.
* alpha_i (Property 7) = inf_{q~ != 0, dq~} D(q~, dq~) / tanh(q~). For fixed q~, linear in dq~ on a
  cell (tanh q~ has the sign of q~), so extremal at a DQ point. For fixed dq~ and q in a cell [a, b]
  (a >= 0; q < 0 by mirroring), D = u + v q and f(q) = (u + v q)/tanh q has f' = sech^2(q) h(q) /
  tanh^2(q) with h(q) = v (sinh(2q)/2 - q) - u. Since sinh(2q)/2 - q is strictly increasing on q >
  0, h is monotone: for v > 0, f decreases then increases, with a unique interior minimiser where h
  = 0 (found by Brent's method on the bracketed monotone h); for v <= 0, f is unimodal with its
  minimum at an end. On [0, b], f = (D(b)/b) q / tanh q with q/tanh q increasing from 1 (limit
  D(b)/b at 0+); on [a, oo), f = u/tanh q (limit u at infinity when u >= 0).
* varphi_i = max |slope| of the zero set of the error input (1/rad); delta = sup |phi| (a bilinear
  function's extremes on a rectangle are at its vertices); beta_i = 1/2: d/dx[ln cosh x -
  tanh^2(x)/2] = tanh^3 x, so ln cosh x >= tanh^2(x)/2 with equality only at 0, and ln cosh x /
  tanh^2 x -> 1/2 as x -> 0, so no larger beta holds (a property of tanh, the same for every joint).

Each constant carries a witness (q~ in rad, dq~ in rad/s; x for beta) at which its ratio is within
1e-9 relative of the bound (exactly attained, or approached on a limit). Method string:
``"closed_form (cell-wise)"``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import brentq

from sfc_verify.fuzzy.evaluate import phi
from sfc_verify.fuzzy.spec import SFCJoint, SFCSpec

METHOD = "closed_form (cell-wise)"
#: |q~| (rad) beyond which tanh(q~) = 1 to 2e-13: witness for limits at infinity.
FAR = 15.0
#: |q~| (rad) for limits at 0+ (q/tanh q - 1 ~ q^2/3 ~ 3e-11).
NEAR = 1e-5


class ClosedFormUnavailable(ValueError):
    """The cell-wise closed form needs product inference and complementary memberships."""


@dataclass(frozen=True)
class Constant:
    """One SFC constant.

    Attributes:
        name: e.g. ``"rho"``; ``symbol`` e.g. ``"rho_1"`` (1-based joint).
        value: the bound, in ``unit`` (inf when it does not exist).
        definition: what is bounded (the paper's property).
        method: how it was obtained.
        witness: (q~ rad, dq~ rad/s) where the bounded ratio is within 1e-9 relative of ``value``
            (for beta: (x, 0)); None when value is infinite.
        attained: True if the ratio equals the bound at the witness, False if it is a limit.
        note: caveats.
    """

    name: str
    symbol: str
    value: float
    unit: str
    definition: str
    method: str = METHOD
    witness: tuple[float, float] | None = None
    attained: bool = True
    note: str = ""

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["witness"] = (
            None
            if self.witness is None
            else {"q_rad": self.witness[0], "dq_rad_s": self.witness[1]}
        )
        d["value"] = self.value if math.isfinite(self.value) else str(self.value)
        return d


@dataclass(frozen=True)
class SFCConstants:
    """The constants of one joint's SFC, and which Properties 1-8 hold for it."""

    joint: int
    rho: Constant
    zeta_sector: Constant
    zeta_origin: Constant
    zeta: Constant
    alpha: Constant
    alpha_eq23: Constant
    varphi: Constant
    delta: Constant
    beta: Constant
    alpha_disagrees: bool
    alpha_eq23_unsafe: bool
    alpha_eq23_counterexample: tuple[float, float, float] | None = None
    properties: dict[str, tuple[bool, str]] = field(default_factory=dict)
    sectorial: bool = True

    def constants(self) -> tuple[Constant, ...]:
        return (
            self.rho,
            self.zeta_sector,
            self.zeta_origin,
            self.zeta,
            self.alpha,
            self.alpha_eq23,
            self.varphi,
            self.delta,
            self.beta,
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "joint": self.joint + 1,
            "sectorial": self.sectorial,
            "constants": {c.name: c.to_dict() for c in self.constants()},
            "alpha_eq23_disagrees": self.alpha_disagrees,
            "alpha_eq23_unsafe": self.alpha_eq23_unsafe,
            "alpha_eq23_counterexample": None
            if self.alpha_eq23_counterexample is None
            else dict(
                zip(("q_rad", "dq_rad_s", "ratio_N_m"), self.alpha_eq23_counterexample, strict=True)
            ),
            "properties": {k: {"holds": v[0], "reason": v[1]} for k, v in self.properties.items()},
        }


@dataclass(frozen=True)
class SpecConstants:
    """Constants of every joint (``sectorial`` False marks a controller analysed despite its
    guidelines)."""

    joints: tuple[SFCConstants, ...]
    sectorial: bool = True

    def to_dict(self) -> dict[str, Any]:
        return {
            "schema": "sfc-verify/sfc-constants/1",
            "sectorial": self.sectorial,
            "method": METHOD,
            "joints": [j.to_dict() for j in self.joints],
        }


# --------------------------------------------------------------------------------------------------


def _require_closed_form(joint: SFCJoint) -> None:
    if joint.inference != "product":
        raise ClosedFormUnavailable(
            f"joint {joint.index + 1}: {joint.inference} inference is not piecewise "
            "bilinear; the cell-wise closed form needs product inference"
        )
    for inp in (joint.error, joint.rate):
        bp = inp.breakpoints()
        x = np.concatenate([bp, [bp[0] - 1.0, bp[-1] + 1.0]])
        total = sum(m(x) for m in inp.sets)
        if np.max(np.abs(total - 1.0)) > 1e-12:
            raise ClosedFormUnavailable(
                f"joint {joint.index + 1}: {inp.name} memberships are not complementary; "
                "the centre average is then rational, not bilinear, per cell"
            )


def _sup_ratio_grid(vals: np.ndarray, den: np.ndarray) -> tuple[float, tuple[int, int] | None]:
    """max over grid points of vals/den (den != 0), and the limit 0 (far away); index of the max."""
    r = vals / den
    k = np.unravel_index(int(np.argmax(r)), r.shape)
    best = float(r[k])
    if best < 0.0:  # the limit 0 at infinity is larger
        return 0.0, None
    return best, (int(k[0]), int(k[1]))


def _inf_over_tanh(x: np.ndarray, d: np.ndarray) -> tuple[float, float, bool]:
    """inf_{q > 0} D(q)/tanh(q) for D piecewise linear on the grid x (x[0] = 0, D(0) = 0), constant
    on [x[-1], oo). Returns (value, witness q, attained)."""
    cands: list[tuple[float, float, bool]] = []
    # [0, x1]: f = (D(x1)/x1) q/tanh q, q/tanh q increasing from 1
    s = d[1] / x[1]
    if s >= 0:
        qw = min(NEAR, x[1])
        cands.append((s, qw, False))
    else:
        cands.append((d[1] / math.tanh(x[1]), x[1], True))
    for k in range(1, len(x) - 1):
        a, b, da, db = x[k], x[k + 1], d[k], d[k + 1]
        cands.append((da / math.tanh(a), a, True))
        cands.append((db / math.tanh(b), b, True))
        v = (db - da) / (b - a)
        if v > 0:
            u = da - v * a
            bb = min(b, 300.0)

            def h(q: float, u: float = u, v: float = v) -> float:
                return v * (math.sinh(2 * q) / 2 - q) - u

            if h(a) < 0 < h(bb):
                qs = brentq(h, a, bb, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=500)
                cands.append(((u + v * qs) / math.tanh(qs), qs, True))
    u = d[-1]
    if u >= 0:
        cands.append((u, max(FAR, x[-1] + FAR), False))
    else:
        cands.append((u / math.tanh(x[-1]), x[-1], True))
    v, w, att = min(cands, key=lambda c: c[0])
    return float(v), float(w), bool(att)


@dataclass(frozen=True)
class _Grid:
    """phi on the grid of every breakpoint of both inputs (and 0): phi is bilinear on each cell."""

    Q: np.ndarray  #: error breakpoints (rad), symmetric, with 0
    DQ: np.ndarray  #: rate breakpoints (rad/s), symmetric, with 0
    P: np.ndarray  #: P[k, j] = phi(Q[k], DQ[j]) (N m)
    D: np.ndarray  #: phi(q, dq) - phi(0, dq)
    E: np.ndarray  #: phi(q, dq) - phi(q, 0)
    k0: int  #: index of q~ = 0 in Q
    j0: int  #: index of dq~ = 0 in DQ


def _grid(joint: SFCJoint) -> _Grid:
    Q = joint.error.breakpoints()
    DQ = joint.rate.breakpoints()
    qq, dd = np.meshgrid(Q, DQ, indexing="ij")
    P = phi(joint, qq, dd)
    k0 = int(np.flatnonzero(Q == 0.0)[0])
    j0 = int(np.flatnonzero(DQ == 0.0)[0])
    return _Grid(Q, DQ, P, P - P[k0][None, :], P - P[:, j0][:, None], k0, j0)


def _rho(g: _Grid, i: int) -> Constant:
    """rho (Property 3, first sector), N m/rad."""
    nzq = g.Q != 0.0
    val, idx = _sup_ratio_grid(g.D[nzq], g.Q[nzq][:, None])
    wq = (float(g.Q[nzq][idx[0]]), float(g.DQ[idx[1]])) if idx else (max(FAR, g.Q[-1]) * 1e3, 0.0)
    return Constant(
        "rho",
        f"rho_{i}",
        val,
        "N m/rad",
        "sup over q~ != 0, dq~ of [phi(q~,dq~) - phi(0,dq~)]/q~ (Property 3)",
        witness=wq,
        attained=idx is not None,
    )


def _zeta_sector(g: _Grid, i: int) -> Constant:
    """zeta (Property 3, second sector), N m s/rad."""
    nzd = g.DQ != 0.0
    val, idx = _sup_ratio_grid(g.E[:, nzd], g.DQ[nzd][None, :])
    wz = (float(g.Q[idx[0]]), float(g.DQ[nzd][idx[1]])) if idx else (0.0, max(FAR, g.DQ[-1]) * 1e3)
    return Constant(
        "zeta_sector",
        f"zeta_{i}",
        val,
        "N m s/rad",
        "sup over dq~ != 0, q~ of [phi(q~,dq~) - phi(q~,0)]/dq~ (Property 3)",
        witness=wz,
        attained=idx is not None,
    )


def _zeta_origin(g: _Grid, i: int) -> Constant:
    """zeta (Property 8): |phi(0, dq~)| <= zeta |dq~|, N m s/rad."""
    definition = "sup over dq~ != 0 of |phi(0,dq~)|/|dq~| (Property 8)"
    if abs(g.P[g.k0, g.j0]) > 0.0:
        return Constant(
            "zeta_origin",
            f"zeta_{i}",
            math.inf,
            "N m s/rad",
            definition,
            witness=None,
            note="phi(0,0) != 0: no finite zeta",
        )
    nzd = g.DQ != 0.0
    r = np.abs(g.P[g.k0][nzd]) / np.abs(g.DQ[nzd])
    m = int(np.argmax(r))
    return Constant(
        "zeta_origin",
        f"zeta_{i}",
        float(r[m]),
        "N m s/rad",
        definition,
        witness=(0.0, float(g.DQ[nzd][m])),
    )


def _zeta_both(zeta_s: Constant, zeta_o: Constant, i: int) -> Constant:
    """One zeta valid for both Property 3 and Property 8."""
    zb = zeta_s if zeta_s.value >= zeta_o.value else zeta_o
    return Constant(
        "zeta",
        f"zeta_{i}",
        zb.value,
        "N m s/rad",
        "max of the Property 3 and Property 8 zeta: one zeta valid for both",
        witness=zb.witness,
        attained=zb.attained,
        note="conditions (26)/(80) use Property 8 (zeta_origin)",
    )


def _alpha(g: _Grid, i: int) -> Constant:
    """alpha (Property 7): inf of [phi(q~,dq~) - phi(0,dq~)]/tanh(q~), N m."""
    pos = g.Q >= 0.0
    neg = g.Q <= 0.0
    best = (math.inf, 0.0, True, 0.0)
    for j in range(g.DQ.size):
        v, w, att = _inf_over_tanh(g.Q[pos], g.D[pos, j])
        if v < best[0]:
            best = (v, w, att, float(g.DQ[j]))
        xn = -g.Q[neg][::-1]
        v, w, att = _inf_over_tanh(xn, -g.D[neg, j][::-1])
        if v < best[0]:
            best = (v, -w, att, float(g.DQ[j]))
    return Constant(
        "alpha",
        f"alpha_{i}",
        best[0],
        "N m",
        "inf over q~ != 0, dq~ of [phi(q~,dq~) - phi(0,dq~)]/tanh(q~) (Property 7)",
        witness=(float(best[1]), float(best[3])),
        attained=bool(best[2]),
    )


def _varphi(joint: SFCJoint, i: int) -> Constant:
    """varphi: sup |mu'| of the error's zero set, 1/rad."""
    z = max(joint.error.sets, key=lambda s: float(s(0.0)))
    return Constant(
        "varphi",
        f"varphi_{i}",
        max(abs(s) for s in z.slopes()),
        "1/rad",
        f"sup |d mu_{z.name}/d q~| (Property 7)",
        witness=None,
        note=f"zero set {z.name}; piecewise-linear slopes",
    )


def _alpha_eq23(joint: SFCJoint, varphi: Constant, i: int) -> Constant:
    """The paper's eq. (23): varphi * |min consequent jump next to the zero column|, N m."""
    sets = joint.error.sets
    c = joint.consequents
    c0 = len(sets) // 2
    if len(sets) % 2 == 1 and len(sets) >= 3:
        jumps = np.concatenate([c[:, c0 + 1] - c[:, c0], c[:, c0] - c[:, c0 - 1]])
        a23 = varphi.value * abs(float(np.min(jumps)))
        note23 = (
            f"varphi_{i} = {varphi.value:.6g} 1/rad times min jump {float(np.min(jumps)):.6g} "
            "N m; the slope of phi at q~ = 0, used by the paper as alpha (valid for all q~ only "
            "if it is <= alpha)"
        )
    else:
        a23, note23 = math.nan, "no zero column (even number of error sets)"
    return Constant(
        "alpha_eq23",
        f"alpha_{i} (eq. 23)",
        a23,
        "N m",
        "paper eq. (23): varphi_i |min consequent jump next to the zero column|",
        method="paper formula (23)",
        witness=None,
        note=note23,
    )


def _eq23_counterexample(
    joint: SFCJoint, g: _Grid, alpha: Constant, a23: float
) -> tuple[float, float, float] | None:
    """A point where Property 7 with eq. (23)'s alpha fails (None when none is found)."""
    counter = _counterexample(g.Q, g.DQ, g.D, a23)
    if counter is None and alpha.witness is not None:  # fall back on alpha's own witness
        wq, wd = alpha.witness
        r = float((phi(joint, wq, wd) - phi(joint, 0.0, wd)) / math.tanh(wq))
        counter = (wq, wd, r) if r < a23 else None
    return counter


def _delta(joint: SFCJoint, g: _Grid, i: int) -> Constant:
    """delta (Property 5): sup |phi|, N m."""
    kd = np.unravel_index(int(np.argmax(np.abs(g.P))), g.P.shape)
    ymax = float(np.max(np.abs([v for _, v in joint.outputs])))
    return Constant(
        "delta",
        f"delta_{i}",
        float(np.abs(g.P[kd])),
        "N m",
        "sup |phi(q~,dq~)| (Property 5)",
        witness=(float(g.Q[kd[0]]), float(g.DQ[kd[1]])),
        note=f"max |singleton| = {ymax:.6g} N m (the paper's definition of delta)",
    )


def _beta(i: int) -> Constant:
    """beta = 1/2: the largest beta with ln cosh x >= beta tanh^2 x (eq. 57)."""
    return Constant(
        "beta",
        f"beta_{i}",
        0.5,
        "1",
        "largest beta with ln cosh x >= beta tanh^2 x for all x (eq. 57)",
        witness=(NEAR, 0.0),
        attained=False,
        note="d/dx[ln cosh x - tanh^2 x / 2] = tanh^3 x; ratio -> 1/2 as x -> 0",
    )


def joint_constants(joint: SFCJoint, sectorial: bool = True) -> SFCConstants:
    """All constants of one joint's SFC, exactly, cell by cell (see the module docstring).

    Args:
        joint: the SFC of one joint.
        sectorial: whether the joint passed every guideline (carried into the result for reports).

    Raises:
        ClosedFormUnavailable: minimum inference or non-complementary memberships.
    """
    _require_closed_form(joint)
    i = joint.index + 1
    g = _grid(joint)
    zeta_s, zeta_o = _zeta_sector(g, i), _zeta_origin(g, i)
    alpha = _alpha(g, i)
    varphi = _varphi(joint, i)
    alpha23 = _alpha_eq23(joint, varphi, i)
    a23 = alpha23.value
    disagrees = not (abs(a23 - alpha.value) <= 1e-9 * max(abs(alpha.value), 1e-300))
    unsafe = bool(a23 > alpha.value * (1 + 1e-9))
    return SFCConstants(
        joint=joint.index,
        rho=_rho(g, i),
        zeta_sector=zeta_s,
        zeta_origin=zeta_o,
        zeta=_zeta_both(zeta_s, zeta_o, i),
        alpha=alpha,
        alpha_eq23=alpha23,
        varphi=varphi,
        delta=_delta(joint, g, i),
        beta=_beta(i),
        alpha_disagrees=bool(disagrees),
        alpha_eq23_unsafe=unsafe,
        alpha_eq23_counterexample=_eq23_counterexample(joint, g, alpha, a23) if unsafe else None,
        properties=_properties(
            joint, g.Q, g.DQ, g.P, g.D, g.E, g.k0, g.j0, alpha.value, zeta_o.value
        ),
        sectorial=sectorial,
    )


def _counterexample(
    Q: np.ndarray, DQ: np.ndarray, D: np.ndarray, bound: float
) -> tuple[float, float, float] | None:
    """The point of smallest |q~| among grid vertices and cell midpoints (in q~) where D(q~,
    dq~)/tanh(q~) < bound: a witness (found by direct evaluation) that bound is not a valid alpha.
    """
    qm = (Q[:-1] + Q[1:]) / 2
    Dm = (D[:-1] + D[1:]) / 2  # D is linear in q~ on each cell
    qs = np.concatenate([Q, qm])
    Ds = np.concatenate([D, Dm])
    keep = qs != 0.0
    qs, Ds = qs[keep], Ds[keep]
    r = Ds / np.tanh(qs)[:, None]
    bad = np.argwhere(r < bound)
    if bad.size == 0:
        return None
    k = min(bad, key=lambda ij: (abs(qs[ij[0]]), qs[ij[0]] < 0, ij[1]))
    return float(qs[k[0]]), float(DQ[k[1]]), float(r[k[0], k[1]])


def _properties(
    joint: SFCJoint, Q, DQ, P, D, E, k0: int, j0: int, alpha: float, zeta_o: float
) -> dict[str, tuple[bool, str]]:
    """Which of Properties 1-8 hold, decided on the grid (bilinear cells, see module docstring)."""
    out: dict[str, tuple[bool, str]] = {}
    out["P1"] = (bool(P[k0, j0] == 0.0), f"phi(0,0) = {P[k0, j0]:.3g} N m")
    scale = max(1.0, float(np.max(np.abs(P))))
    odd = float(np.max(np.abs(P + P[::-1, ::-1])))  # grids are symmetric: Q[::-1] = -Q
    out["P2"] = (
        bool(odd <= 1e-12 * scale),
        f"max |phi(q,dq) + phi(-q,-dq)| = {odd:.3g} N m on the grid",
    )
    sq = np.sign(Q)[:, None] * D
    sd = np.sign(DQ)[None, :] * E
    p3q = bool(np.all(sq[Q != 0.0] > 0))
    p3d = bool(np.all(sd[:, DQ != 0.0] > 0))
    out["P3"] = (
        p3q and p3d,
        "q~ [phi(q~,dq~) - phi(0,dq~)] > 0 and dq~ [phi(q~,dq~) - phi(q~,0)] > 0 "
        + (
            "for all nonzero arguments" if p3q and p3d else "fail somewhere (a grid vertex is <= 0)"
        ),
    )
    row = P[:, j0]
    posv, negv = row[Q > 0], row[Q < 0]
    p4 = bool(
        P[k0, j0] == 0.0
        and (np.all(posv > 0) or np.all(posv < 0))
        and (np.all(negv > 0) or np.all(negv < 0))
    )
    out["P4"] = (p4, "phi(q~,0) = 0 only at q~ = 0" if p4 else "phi(q~,0) vanishes at some q~ != 0")
    ymax = float(np.max(np.abs([v for _, v in joint.outputs])))
    out["P5"] = (
        bool(np.max(np.abs(P)) <= ymax * (1 + 1e-12)),
        f"|phi| <= max |singleton| = {ymax:.6g} N m",
    )
    out["P7"] = (
        bool(alpha > 0),
        f"alpha = {alpha:.6g} N m " + ("> 0" if alpha > 0 else "<= 0: Property 7 fails"),
    )
    out["P8"] = (math.isfinite(zeta_o), f"zeta (Property 8) = {zeta_o:.6g} N m s/rad")
    return out


def spec_constants(spec: SFCSpec, sectorial: bool = True) -> SpecConstants:
    """Constants of every joint."""
    return SpecConstants(tuple(joint_constants(j, sectorial) for j in spec.joints), sectorial)
