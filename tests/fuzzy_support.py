"""Shared helpers for the SFC tests: the ratio each constant bounds, and the tightness check."""

from __future__ import annotations

import numpy as np

from sfc_verify.fuzzy.evaluate import phi

SUPREMA = ("rho", "zeta_sector", "zeta_origin", "delta")
INFIMA = ("alpha", "beta")


def ratio(joint, name: str, q: float, dq: float) -> float:
    """The quantity whose sup/inf the constant ``name`` is, at (q~ rad, dq~ rad/s); for beta, x = q.

    Evaluated in np.longdouble: near q~ = 0, phi(q~, dq~) - phi(0, dq~) cancels, and float64
    rounding alone would then be ~1e-9 relative.
    """
    q, dq = np.longdouble(q), np.longdouble(dq)
    zero = np.longdouble(0.0)
    if name == "rho":
        return float((phi(joint, q, dq) - phi(joint, zero, dq)) / q)
    if name == "zeta_sector":
        return float((phi(joint, q, dq) - phi(joint, q, zero)) / dq)
    if name == "zeta_origin":
        return float(abs(phi(joint, zero, dq)) / abs(dq))
    if name == "alpha":
        return float((phi(joint, q, dq) - phi(joint, zero, dq)) / np.tanh(q))
    if name == "delta":
        return float(abs(phi(joint, q, dq)))
    if name == "beta":
        return float(np.log1p(2 * np.sinh(q / 2) ** 2) / np.tanh(q) ** 2)  # ln cosh q / tanh^2 q
    raise KeyError(name)


def assert_tight(joint, consts) -> None:
    """Every constant's witness gives a ratio within 1e-9 relative of the bound, on the valid
    side."""
    for name in SUPREMA + INFIMA:
        c = getattr(consts, name)
        r = ratio(joint, name, *c.witness)
        assert abs(r - c.value) <= 1e-9 * abs(c.value), (name, r, c.value)
        if name in SUPREMA:
            assert r <= c.value * (1 + 1e-12), (name, r, c.value)
        else:
            assert r >= c.value * (1 - 1e-12), (name, r, c.value)
