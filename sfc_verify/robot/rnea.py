"""Recursive Newton-Euler inverse dynamics written once over generic scalars.

The same code runs on floats, CasADi SX and SymPy expressions: only ``+``, ``*``, ``sin`` and
``cos`` are used, and multiplications by the structural zeros and ones of the arm's numeric data are
skipped, so the symbolic expressions stay as small as the arm's geometry allows.

tau = M(q) ddq + C(q, dq) dq + g(q)   (rigid body only; friction is added by the callers).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from sfc_verify.robot.tree import KinematicTree

Scalar = Any
Vec = tuple[Scalar, Scalar, Scalar]


def _lin(
    coefs: Sequence[float] | np.ndarray, terms: Sequence[Scalar], number: Callable[[float], Scalar]
) -> Scalar:
    """sum(c * t) skipping c == 0 and writing t alone for c == 1."""
    out = None
    for c, t in zip(coefs, terms, strict=True):
        if c == 0.0 or _is_zero(t):
            continue
        term = t if c == 1.0 else (-t if c == -1.0 else number(c) * t)
        out = term if out is None else out + term
    return number(0.0) if out is None else out


def _is_zero(x: Scalar) -> bool:
    if isinstance(x, (int, float)):
        return x == 0
    is_zero = getattr(x, "is_zero", None)
    if callable(is_zero):  # CasADi SX
        try:
            return bool(is_zero())
        except Exception:  # noqa: BLE001 - symbolic non-scalars
            return False
    return bool(is_zero) if is_zero is not None else False


def _add(*xs: Scalar) -> Scalar:
    out = None
    for x in xs:
        if _is_zero(x):
            continue
        out = x if out is None else out + x
    return 0.0 if out is None else out


def _mul(a: Scalar, b: Scalar) -> Scalar:
    if _is_zero(a) or _is_zero(b):
        return 0.0
    return a * b


def _neg(x: Scalar) -> Scalar:
    return 0.0 if _is_zero(x) else -x


def _cross(a: Vec, b: Vec) -> Vec:
    return (
        _add(_mul(a[1], b[2]), _neg(_mul(a[2], b[1]))),
        _add(_mul(a[2], b[0]), _neg(_mul(a[0], b[2]))),
        _add(_mul(a[0], b[1]), _neg(_mul(a[1], b[0]))),
    )


def _vadd(*vs: Vec) -> Vec:
    return tuple(_add(*(v[k] for v in vs)) for k in range(3))


def _sym_matvec(R: Sequence[Sequence[Scalar]], v: Vec, transpose: bool = False) -> Vec:
    rows = []
    for i in range(3):
        rows.append(_add(*(_mul(R[k][i] if transpose else R[i][k], v[k]) for k in range(3))))
    return tuple(rows)


def _num_matvec(A: np.ndarray, v: Vec, number: Callable[[float], Scalar]) -> Vec:
    return tuple(_lin(A[i], v, number) for i in range(3))


def _rotation(
    R0: np.ndarray, axis: np.ndarray, s: Scalar, c: Scalar, number: Callable[[float], Scalar]
):
    """R0 @ Rot(axis, q) with s = sin q, c = cos q (Rodrigues: I + s K + (1 - c) K^2)."""
    K = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    K2 = K @ K
    one_minus_c = number(1.0) - c
    Rj = [
        [
            _lin((float(i == j), K[i, j], K2[i, j]), (number(1.0), s, one_minus_c), number)
            for j in range(3)
        ]
        for i in range(3)
    ]
    return [
        [_lin(R0[i, :], [Rj[k][j] for k in range(3)], number) for j in range(3)] for i in range(3)
    ]


def rnea(
    tree: KinematicTree,
    q: Sequence[Scalar],
    dq: Sequence[Scalar],
    ddq: Sequence[Scalar],
    sin: Callable[[Scalar], Scalar],
    cos: Callable[[Scalar], Scalar],
    number: Callable[[float], Scalar] = float,
    gravity: bool = True,
    scale: Sequence[Scalar] | None = None,
) -> list[Scalar]:
    """Joint torques (N m) for joint positions q (rad), velocities dq (rad/s), accelerations ddq
    (rad/s^2).

    Args:
        tree: the arm.
        q, dq, ddq: sequences of n scalars of one backend.
        sin, cos: that backend's functions; ``number`` turns a float into its constant.
        gravity: include the gravity term g(q).
        scale: optional per-body factors s_b (one scalar per body) on mass, first moment and
            inertia; tau is linear in them (each body's force and moment scale by s_b). None
            (the default) evaluates exactly the unscaled expressions.
    """
    n = tree.n
    zero = (0.0, 0.0, 0.0)
    base_acc = tuple(number(-float(x)) for x in tree.gravity) if gravity else zero
    Rs: list = []
    ws: list[Vec] = []
    dws: list[Vec] = []
    accs: list[Vec] = []
    for i in range(n):
        R = _rotation(tree.placement_R[i], tree.axis[i], sin(q[i]), cos(q[i]), number)
        par = tree.parents[i]
        w_p, dw_p, a_p = (zero, zero, base_acc) if par < 0 else (ws[par], dws[par], accs[par])
        p = tuple(number(float(x)) for x in tree.placement_p[i])
        ax = tree.axis[i]
        a_qd = tuple(_lin((ax[k],), (dq[i],), number) for k in range(3))
        a_qdd = tuple(_lin((ax[k],), (ddq[i],), number) for k in range(3))
        w = _vadd(_sym_matvec(R, w_p, transpose=True), a_qd)
        dw = _vadd(_sym_matvec(R, dw_p, transpose=True), a_qdd, _cross(w, a_qd))
        acc_origin_parent = _vadd(a_p, _cross(dw_p, p), _cross(w_p, _cross(w_p, p)))
        acc = _sym_matvec(R, acc_origin_parent, transpose=True)
        Rs.append(R)
        ws.append(w)
        dws.append(dw)
        accs.append(acc)
    forces: list[Vec] = [zero] * n
    moments: list[Vec] = [zero] * n
    for i in range(n):
        c = tuple(number(float(x)) for x in tree.com[i])
        m = number(tree.mass[i])
        a_c = _vadd(accs[i], _cross(dws[i], c), _cross(ws[i], _cross(ws[i], c)))
        f = tuple(_mul(m, x) for x in a_c)
        Iw = _num_matvec(tree.inertia[i], ws[i], number)
        Idw = _num_matvec(tree.inertia[i], dws[i], number)
        mom = _vadd(Idw, _cross(ws[i], Iw), _cross(c, f))
        if scale is not None:
            f = tuple(_mul(scale[i], x) for x in f)
            mom = tuple(_mul(scale[i], x) for x in mom)
        forces[i] = f
        moments[i] = mom
    tau: list[Scalar] = [0.0] * n
    for i in reversed(range(n)):
        ax = tree.axis[i]
        tau[i] = _lin(ax, moments[i], number)
        par = tree.parents[i]
        if par >= 0:
            Rf = _sym_matvec(Rs[i], forces[i])
            Rn = _sym_matvec(Rs[i], moments[i])
            p = tuple(number(float(x)) for x in tree.placement_p[i])
            forces[par] = _vadd(forces[par], Rf)
            moments[par] = _vadd(moments[par], Rn, _cross(p, Rf))
    return tau
