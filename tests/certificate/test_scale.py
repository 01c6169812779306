"""The arm's own scale in ``certify`` (:mod:`sfc_verify.certificate.scale`): collapsed P rejected,
a frictionless P fitted to the first partition cell, round-off witnesses not obstructions."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from sfc_verify.certificate.scale import (
    MIN_EXTENT,
    arm_scale,
    below_scale,
    fit_to_cells,
    roundoff_reason,
    smallest_extent,
)
from sfc_verify.certificate.stage import CertifyOptions, certify
from sfc_verify.scenario.load import LoadedScenario

DEG = math.pi / 180


def _load(text: str, tmp_path, name: str = "s.toml") -> LoadedScenario:
    from sfc_verify.scenario.load import load_scenario

    f = tmp_path / name
    f.write_text(text)
    return load_scenario(str(f), None, None)


def _scaled(text: str, k: float) -> str:
    """The SFC's partitions and outputs x ``k`` (the same slopes Y1/P1, a k times larger cell)."""

    def mul(m: re.Match) -> str:
        return f"{m.group(1)}[{', '.join(repr(float(v) * k) for v in m.group(2).split(','))}]"

    for key in ("error_partition", "rate_partition", "output"):
        text, count = re.subn(rf"^({key} = )\[([^\]]*)\]", mul, text, flags=re.M)
        assert count >= 2, key
    return text


def test_arm_scale_is_the_first_breakpoints(paper):
    """The paper's Table 3-4: P1 = 6.518, 5.982 deg; rate breakpoints 122.2, 153.8 deg/s."""
    np.testing.assert_allclose(
        arm_scale(paper), np.array([6.518, 5.982, 122.2, 153.8]) * DEG, rtol=1e-12
    )


def test_rules_on_synthetic_sets():
    cells = np.array([0.1, 0.2, 1.0, 2.0])
    # V <= 2 is the box-inscribed ellipsoid of semi-axes 0.5 cell: extent 0.5, not rejected
    P = np.diag(2.0 / (0.5 * cells) ** 2)
    assert smallest_extent(P, 2.0, cells) == pytest.approx(0.5, rel=1e-12)
    assert below_scale(P, 2.0, cells) is None
    tiny = P / (0.5 * MIN_EXTENT) ** 2 * 0.25  # semi-axes 0.5 MIN_EXTENT cell
    assert smallest_extent(tiny, 2.0, cells) == pytest.approx(0.5 * MIN_EXTENT, rel=1e-9)
    assert "below the arm's scale" in below_scale(tiny, 2.0, cells)
    # fitting: semi-axes of 4 cells are scaled into the cell (k = 4^2), one inside is left alone
    big = P * (0.5 / 4) ** 2
    fitted, k = fit_to_cells(big, 2.0, cells)
    assert k == pytest.approx(16.0, rel=1e-12)
    np.testing.assert_allclose(np.sqrt(2.0 * np.diag(np.linalg.inv(fitted))), cells, rtol=1e-12)
    assert fit_to_cells(P, 2.0, cells)[1] == 1.0
    # round-off: a point far below a cell, or dV/dt within 1e3 eps of its terms
    x = np.array([1e-6, 0.0, 1e-5, 0.0])
    assert "round-off scale" in roundoff_reason(x, 47.3, np.array([1e3, -953.0]), cells)
    x = cells * 0.3
    assert roundoff_reason(x, 47.3, np.array([1e3, -953.0]), cells) is None
    assert "floating-point error" in roundoff_reason(x, 1e-10, np.array([1e3, -1e3]), cells)


@pytest.fixture(scope="module")
def tiny_sampled(tiny_arm_text, tmp_path_factory):
    """certify without the proof on the tiny arm (about 7 s)."""
    sc = _load(tiny_arm_text, tmp_path_factory.mktemp("tiny_run"))
    return sc, certify(sc, "sfc-ff", CertifyOptions(prove=False))


def test_tiny_arm_collapsed_lmi_is_rejected(tiny_sampled):
    """The alpha = 10/s solution Clarabel calls optimal has W at its floor: rejected, not sampled;
    the accepted P, fitted to the first cell, has no sampled dV/dt >= 0 on its shell."""
    sc, res = tiny_sampled
    attempts = res.method["lmi"]["attempts"]
    assert "rejected" in attempts[0] and attempts[0]["smallest_extent_cells"] < MIN_EXTENT
    assert "rejected" not in attempts[-1] and res.method["lmi"]["feasible"]
    assert res.witness is None and res.status == "undecided"  # sampled only (no proof run)
    assert "undecided_reason" not in res.method
    cells = arm_scale(sc)
    # V <= c_ref (c_ref = the accepted c_out) lies in the first cell, touching it on one side
    c_ref = attempts[-1]["c_out"]
    ext = np.sqrt(c_ref * np.diag(np.linalg.inv(res.P))) / cells
    assert np.max(ext) == pytest.approx(1.0, rel=1e-9)
    assert smallest_extent(res.P, res.c_out, cells) >= MIN_EXTENT


def test_tiny_arm_roundoff_witness_is_not_an_obstruction(tiny_arm_text, tmp_path):
    """With the rejection off (min_extent = 0) the collapsed P comes back, and with it the witness
    of last session (dV/dt > 0 at q~ ~ 1e-5 deg): undecided with the reason, not none."""
    sc = _load(tiny_arm_text, tmp_path)
    res = certify(sc, "sfc-ff", CertifyOptions(prove=False, min_extent=0.0))
    assert res.method["lmi"]["attempts"][0]["alpha_per_s"] == 10.0
    assert len(res.method["lmi"]["attempts"]) == 1  # the collapsed one accepted
    w = res.witness
    assert w is not None and w.vdot > 0 and w.not_obstruction is not None
    assert res.status == "undecided"
    assert "round-off scale" in res.method["undecided_reason"]
    assert w.explanation.startswith("NOT AN OBSTRUCTION")
    assert np.max(np.abs(w.x) / arm_scale(sc)) < MIN_EXTENT
    d = res.to_dict()
    assert d["status"] == "undecided" and "round-off" in d["method"]["undecided_reason"]


def test_scaled_copy_scales_the_sets(tiny_arm_text, tiny_sampled, tmp_path):
    """Partitions and outputs x 3 (the same slopes Y1/P1, so the same linearised loop and LMI, to
    an ulp): the cells scale by 3 and so do the sets V <= c (the levels are the same numbers).
    Not compared: P's shape. Without friction the LMI maximises lambda_min(W) only, its optimum
    is not unique, and Clarabel's point on the optimal face moved P by 6 % here between inputs
    one ulp apart; so the ratio of the extents is asserted to 10 %, and exactly that each V <=
    c_ref touches its own cell."""
    k = 3.0
    sc, res = tiny_sampled
    sc3 = _load(_scaled(tiny_arm_text, k), tmp_path)
    cells, cells3 = arm_scale(sc), arm_scale(sc3)
    np.testing.assert_allclose(cells3, k * cells, rtol=1e-12)
    res3 = certify(sc3, "sfc-ff", CertifyOptions(prove=False))
    assert res3.P is not None and res.P is not None
    assert res3.method["sampled_levels"]["c"] == res.method["sampled_levels"]["c"]
    c_ref = res.method["lmi"]["attempts"][-1]["c_out"]
    assert res3.method["lmi"]["attempts"][-1]["c_out"] == c_ref
    ext = np.sqrt(c_ref * np.diag(np.linalg.inv(res.P)))
    ext3 = np.sqrt(c_ref * np.diag(np.linalg.inv(res3.P)))
    assert np.max(ext / cells) == pytest.approx(1.0, rel=1e-9)
    assert np.max(ext3 / cells3) == pytest.approx(1.0, rel=1e-9)
    np.testing.assert_allclose(ext3 / ext, k, rtol=0.1)
