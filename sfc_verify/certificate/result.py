"""The typed result of the certificate stage and its JSON record (sfc-verify/certificate/1)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from sfc_verify.certificate.witness import Witness

SCHEMA = "sfc-verify/certificate/1"
_DEG = 180.0 / math.pi


def ellipsoid_extents(P: np.ndarray, c: float) -> np.ndarray:
    """max |x_i| over x^T P x <= c: sqrt(c (P^-1)_ii) (float; the proof gives rigorous ones)."""
    return np.sqrt(c * np.diag(np.linalg.inv(P)))


def level_after(bands: list[tuple[float, float, float]], c_out: float, duration: float) -> float:
    """The level V is surely below after ``duration`` s from V <= c_out, when dV/dt <= -eta_k on
    each band lo_k <= V <= hi_k (``bands``: (lo, hi, eta), covering [c_in, c_out]): the solution
    of dL/dt = -eta(L) from L = c_out, walked band by band from the top; c_in once it is reached.
    Valid only while the decrease holds, i.e. within the proven time domain."""
    left = duration
    level = c_out
    for lo, hi, eta in sorted(bands, key=lambda b: -b[1]):
        if level <= lo:
            continue
        top = min(level, hi)
        cross = (top - lo) / eta
        if cross >= left:
            return top - eta * left
        left -= cross
        level = lo
    return level


@dataclass(frozen=True)
class CertificateResult:
    """What ``certify`` found for one controller.

    status: "proven" (V' <= -eta on the shell, interval proof), "none" (a witness with V' > 0, or
    no LMI solution and a witness for the best V), "undecided" (no counterexample found, no proof).
    Extents in rad, rad/s: ``invariant_extents`` of V <= c_out, ``ultimate_extents`` of V <= c_in.
    """

    controller: str
    status: str
    P: np.ndarray | None = None
    c_in: float | None = None
    c_out: float | None = None
    eta_per_s: float | None = None  #: V' <= -eta on the shell (proven or sampled, see ``status``)
    invariant_extents: np.ndarray | None = None
    ultimate_extents: np.ndarray | None = None
    entry_time_s: float | None = None  #: (c_out - c_in) / eta
    witness: Witness | None = None
    method: dict[str, Any] = field(default_factory=dict)
    seconds: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        n = None if self.P is None else self.P.shape[0] // 2

        def deg(v: np.ndarray | None, lo: int, hi: int) -> list[float] | None:
            return None if v is None else [float(x * _DEG) for x in v[lo:hi]]

        inv = (
            None
            if self.invariant_extents is None or n is None
            else {
                "q_error_deg": deg(self.invariant_extents, 0, n),
                "rate_error_deg_s": deg(self.invariant_extents, n, 2 * n),
            }
        )
        ult = (
            None if self.ultimate_extents is None or n is None else deg(self.ultimate_extents, 0, n)
        )
        return {
            "schema": SCHEMA,
            "controller": self.controller,
            "status": self.status,
            "invariant_set": inv,
            "ultimate_bound_deg": ult,
            "entry_time_s": self.entry_time_s,
            "method": self.method,
            "witness": None if self.witness is None else self.witness.to_dict(),
            "seconds": self.seconds,
        }
