"""Evaluation of the SFC, one definition for NumPy and CasADi (see :mod:`sfc_verify.fuzzy.spec`).

The same sequence of floating-point operations runs in both back-ends: only ``fmin``/``fmax`` differ
(:data:`~sfc_verify.fuzzy.spec.NUMPY_OPS`, :func:`~sfc_verify.fuzzy.spec.casadi_ops`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from types import SimpleNamespace
from typing import Any

import numpy as np

from sfc_verify.fuzzy.spec import NUMPY_OPS, SFCJoint, SFCSpec, casadi_ops, membership


def _phi(joint: SFCJoint, e: Any, de: Any, ops: SimpleNamespace) -> Any:
    mu1 = [membership(m, e, ops) for m in joint.error.sets]
    mu2 = [membership(m, de, ops) for m in joint.rate.sets]
    y = joint.consequents
    num: Any = 0.0
    den: Any = 0.0
    for r, m2 in enumerate(mu2):
        for c, m1 in enumerate(mu1):
            w = m1 * m2 if joint.inference == "product" else ops.fmin(m1, m2)
            num = num + w * float(y[r, c])
            den = den + w
    return num / den


def phi(joint: SFCJoint, e: Any, de: Any) -> np.ndarray:
    """SFC output phi_i(q~, dq~) in N m; e in rad, de in rad/s (NumPy, broadcast).

    Float64 unless an argument has a wider float type (np.longdouble evaluates the same function
    with less rounding, which the tests use to check tightness where phi(q~) - phi(0) cancels).
    """
    dt = np.result_type(np.asarray(e).dtype, np.asarray(de).dtype, np.float64)
    e = np.asarray(e, dtype=dt)
    de = np.asarray(de, dtype=dt)
    return np.asarray(_phi(joint, e, de, NUMPY_OPS), dtype=dt) + np.zeros(
        np.broadcast(e, de).shape, dtype=dt
    )


def phi_casadi(joint: SFCJoint, e: Any, de: Any) -> Any:
    """The same phi_i as a CasADi expression of SX/MX scalars e (rad) and de (rad/s); N m."""
    return _phi(joint, e, de, casadi_ops())


def phi_vector(
    spec: SFCSpec, e: Sequence[Any], de: Sequence[Any], backend: str = "numpy"
) -> list[Any]:
    """Phi(q~, dq~) = [phi_1(q~_1, dq~_1), ..., phi_n(q~_n, dq~_n)] (backend "numpy" or
    "casadi")."""
    f: Callable = phi if backend == "numpy" else phi_casadi
    return [f(j, e[i], de[i]) for i, j in enumerate(spec.joints)]
