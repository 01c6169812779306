"""The certificate's result helpers: the level reached under a proven band-wise decrease."""

from __future__ import annotations

import pytest

from sfc_verify.certificate.result import level_after

BANDS = [(1.0, 2.0, 0.5), (2.0, 4.0, 1.0)]  # (lo, hi, eta): dV/dt <= -eta on lo <= V <= hi


@pytest.mark.parametrize(
    ("duration", "level"), [(0.0, 4.0), (1.0, 3.0), (2.0, 2.0), (3.0, 1.5), (4.0, 1.0), (50, 1.0)]
)
def test_level_after_walks_the_bands_from_the_top(duration, level):
    assert level_after(BANDS, 4.0, duration) == pytest.approx(level)


def test_level_after_starts_inside_a_band():
    assert level_after(BANDS, 3.0, 0.5) == pytest.approx(2.5)
    assert level_after(BANDS, 3.0, 2.0) == pytest.approx(1.5)  # 1 s to V = 2, then 0.5/s
