"""A grid of one panel per joint (at most three columns), shared by the report's and the
simulation's figures, so that a 7-DOF arm gives one readable figure per quantity instead of seven
files or a 7000-pixel strip."""

from __future__ import annotations

import math
from typing import Any

MAX_COLUMNS = 3
PANEL_W_IN, PANEL_H_IN = 3.6, 2.5


def grid_shape(n: int, max_columns: int = MAX_COLUMNS) -> tuple[int, int]:
    """(rows, columns) for n panels: one row up to ``max_columns``, then full rows."""
    if n < 1:
        raise ValueError("at least one panel")
    cols = min(n, max_columns)
    return math.ceil(n / cols), cols


def joint_grid(
    n: int,
    title: str = "",
    panel_size: tuple[float, float] = (PANEL_W_IN, PANEL_H_IN),
    max_columns: int = MAX_COLUMNS,
    sharex: bool = True,
    **subplot_kw: Any,
):
    """(figure, list of n axes) on a grid of ``grid_shape(n)``; unused cells are hidden."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows, cols = grid_shape(n, max_columns)
    fig, axes = plt.subplots(
        rows,
        cols,
        figsize=(panel_size[0] * cols, panel_size[1] * rows + (0.4 if title else 0.0)),
        squeeze=False,
        sharex=sharex,
        subplot_kw=subplot_kw or None,
    )
    flat = [ax for row in axes for ax in row]
    for ax in flat[n:]:
        ax.set_visible(False)
    if title:
        fig.suptitle(title, fontsize=10)
    return fig, flat[:n]


def draw_limits(ax: Any, limit: float | None, label: str = "effort limit") -> None:
    """Dashed lines at +-limit (nothing when the limit is not given)."""
    if limit is None or not math.isfinite(limit):
        return
    for sign in (1.0, -1.0):
        ax.axhline(sign * limit, color="k", ls="--", lw=0.8, label=label if sign > 0 else None)
