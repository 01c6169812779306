"""A trajectory given as samples (``kind = "samples"``): a CSV of t and q per joint, interpolated.

The CSV has one row per sample: the time t (s) in the first column, then one angle per joint (the
scenario's ``angle_unit``); an optional first row of column names; ``#`` starts a comment line.
Times must be >= 0 and strictly increasing. The samples are interpolated by the cubic spline with
zero velocity at both ends ("clamped": the planner's path starts and ends at rest); the arm rests at
the first sample before it and at the last after it. Its derivatives are piecewise polynomials
(dq_d quadratic, ddq_d linear on each interval), so the certified sup norms and limit extents are
exact up to rounding (:mod:`sfc_verify.trajectory.piecewise`).
"""

from __future__ import annotations

import csv
import hashlib
import io
import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from scipy.interpolate import CubicSpline

from sfc_verify.errors import InputError
from sfc_verify.trajectory.base import check_kappa
from sfc_verify.trajectory.piecewise import PiecewisePolynomial
from sfc_verify.trajectory.pp_kind import PiecewiseKind, check_times

#: Largest sample file accepted (rows, bytes).
MAX_SAMPLES = 1_000_000
MAX_CSV_BYTES = 256 * 1024 * 1024


def spline_pieces(times: np.ndarray, q: np.ndarray) -> PiecewisePolynomial:
    """The clamped cubic spline through (times[k], q[k]) as a piecewise polynomial."""
    cs = CubicSpline(times, q, axis=0, bc_type="clamped")
    c = np.transpose(cs.c[::-1], (1, 2, 0))  # (4, K, n) descending -> (K, n, 4) ascending
    return PiecewisePolynomial(np.asarray(times, dtype=float), np.ascontiguousarray(c))


def read_samples(
    path: Path, angle_scale: float = 1.0, key: str = ""
) -> tuple[np.ndarray, np.ndarray]:
    """(times (K + 1,) in s, q (K + 1, n) in rad) from the CSV at ``path``; angles multiplied by
    ``angle_scale`` (rad per unit). Problems are :class:`InputError` naming the file and line."""
    if not path.is_file():
        raise InputError(path, key, "samples file not found" if not path.exists() else "not a file")
    if path.stat().st_size > MAX_CSV_BYTES:
        raise InputError(path, "", f"larger than {MAX_CSV_BYTES} bytes")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(path, "", f"cannot be read as UTF-8 text ({exc})") from None
    rows: list[list[float]] = []
    width = None
    for lineno, row in enumerate(csv.reader(io.StringIO(text)), start=1):
        cells = [c.strip() for c in row]
        if not cells or not any(cells) or cells[0].startswith("#"):
            continue
        try:
            values = [float(c) for c in cells]
        except ValueError:
            if not rows and width is None:  # the header
                width = len(cells)
                continue
            raise InputError(path, f"line {lineno}", f"not a row of numbers: {row!r}") from None
        if width is None:
            width = len(values)
        if len(values) != width:
            raise InputError(
                path, f"line {lineno}", f"{len(values)} columns, expected {width} (t, q_1..q_n)"
            )
        if not all(math.isfinite(v) for v in values):
            raise InputError(path, f"line {lineno}", "a value is not finite")
        rows.append(values)
        if len(rows) > MAX_SAMPLES:
            raise InputError(path, "", f"more than {MAX_SAMPLES} samples")
    if width is None or width < 2:
        raise InputError(path, "", "needs a column of times and at least one joint column")
    if len(rows) < 2:
        raise InputError(path, "", f"needs at least two samples, found {len(rows)}")
    data = np.array(rows)
    t, q = data[:, 0], data[:, 1:] * angle_scale
    if t[0] < 0:
        raise InputError(path, "line of the first sample", f"time {t[0]:g} s is negative")
    bad = np.nonzero(np.diff(t) <= 0)[0]
    if len(bad):
        k = int(bad[0])
        raise InputError(
            path,
            f"sample {k + 2}",
            f"time {t[k + 1]:g} s does not increase (previous sample at {t[k]:g} s)",
        )
    return t, q


@dataclass(frozen=True)
class SampledTrajectory(PiecewiseKind):
    """``times`` (K + 1,) s and ``q`` (K + 1, n) rad, interpolated by the clamped cubic spline."""

    times: np.ndarray
    q: np.ndarray
    slow_down: float = 1.0
    source: str = ""
    piecewise: PiecewisePolynomial = field(init=False, repr=False, compare=False)

    kind = "samples"

    def __post_init__(self) -> None:
        times = np.asarray(self.times, dtype=float)
        q = np.asarray(self.q, dtype=float)
        check_times(times)
        if q.ndim != 2 or q.shape[0] != len(times) or q.shape[1] < 1:
            raise ValueError("q must be one row of joint angles per time")
        if not np.all(np.isfinite(q)):
            raise ValueError("samples must be finite")
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "q", q)
        object.__setattr__(self, "piecewise", spline_pieces(times, q))

    @classmethod
    def from_csv(
        cls, path: str | Path, angle_scale: float = 1.0, key: str = ""
    ) -> SampledTrajectory:
        t, q = read_samples(Path(path), angle_scale, key)
        return cls(t, q, source=str(path))

    def scaled(self, kappa: float) -> SampledTrajectory:
        """The same path traversed kappa times slower: q_d(t / kappa)."""
        return replace(self, slow_down=self.slow_down * check_kappa(kappa))

    def to_dict(self) -> dict[str, Any]:
        digest = hashlib.sha256(np.ascontiguousarray(np.c_[self.times, self.q]).tobytes())
        return {
            "kind": self.kind,
            "file": self.source,
            "samples": len(self.times),
            "t_range_s": [float(self.times[0]), float(self.times[-1])],
            "interpolation": "cubic spline, zero velocity at both ends (clamped)",
            "samples_sha256": digest.hexdigest(),
            "slow_down": self.slow_down,
        }
