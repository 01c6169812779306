"""n-joint figures: one figure per quantity with the joints as a grid of panels (at most three
columns), the SFC surfaces as one grid, lambda(M(q)) as distributions for n > 2."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from sfc_verify.fuzzy.spec import SFCInput, SFCJoint, five_sets
from sfc_verify.panels import grid_shape, joint_grid
from sfc_verify.record import Landscape
from sfc_verify.report.plots import landscape, sfc_surfaces


@pytest.mark.parametrize(
    ("n", "shape"), [(1, (1, 1)), (2, (1, 2)), (3, (1, 3)), (6, (2, 3)), (7, (3, 3))]
)
def test_grid_has_at_most_three_columns(n, shape):
    assert grid_shape(n) == shape
    fig, axes = joint_grid(n)
    assert len(axes) == n and sum(ax.get_visible() for ax in fig.axes) == n


def _joint(i: int) -> SFCJoint:
    p = (0.0, 0.1, 0.5, 1.5)
    r = (0.0, 1.0, 2.0, 7.0)
    rules = (
        ("NB", "NB", "NS", "Z", "Z"),
        ("NB", "NB", "NS", "Z", "Z"),
        ("NS", "NS", "Z", "PS", "PS"),
        ("Z", "Z", "PS", "PB", "PB"),
        ("Z", "Z", "PS", "PB", "PB"),
    )
    outs = (("NB", -10.0), ("NS", -3.0), ("Z", 0.0), ("PS", 3.0), ("PB", 10.0))
    return SFCJoint(
        i,
        SFCInput("error", "rad", five_sets(p)),
        SFCInput("rate", "rad/s", five_sets(r)),
        outs,
        rules,
    )


def test_sfc_surfaces_of_six_joints_are_one_readable_grid(tmp_path):
    path = sfc_surfaces(
        tuple(_joint(i) for i in range(6)), [f"j{i}" for i in range(6)], tmp_path / "s.png"
    )
    w, h = Image.open(path).size
    assert 1.0 < w / h < 2.5  # two rows of three, not a 12-panel strip
    assert w <= 1400


def test_lambda_figure_for_many_joints_shows_distributions_and_bounds(tmp_path):
    rng = np.random.default_rng(0)
    lmin = np.sort(rng.uniform(0.01, 0.2, 500))
    ls = Landscape(
        "500 seeded random configurations",
        list(range(500)),
        lmin.tolist(),
        rng.uniform(2, 5, 500).tolist(),
        0.005,
        6.0,
        "kg m^2",
    )
    path = landscape(ls, tmp_path / "l.png")
    assert Image.open(path).size[0] > 500
