"""PNG plots of a simulation, one figure per quantity with one panel per joint (at most three
columns), in the layout of the paper's Figures 8-11: the position errors and the applied torques of
the three controllers (the torque panels with the effort limits drawn), plus the NN weight norms.
Matplotlib with the non-interactive Agg backend."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from sfc_verify.outdir import atomic_file
from sfc_verify.panels import draw_limits, joint_grid

LABELS = {"pd-ff": "PD+FF", "sfc-ff": "SFC+FF", "sfc-nn": "SFC+ANN"}


def plot_result(
    result: Any,
    out_dir: str | Path,
    effort: Sequence[float] | np.ndarray | None = None,
    names: Sequence[str] | None = None,
) -> list[Path]:
    """Write ``sim_error.png``, ``sim_torque.png`` (and ``sim_weight_norms.png`` with SFC+ANN)
    into ``out_dir``; ``effort`` (N m per joint, inf = not given) is drawn on the torque panels,
    ``names`` titles the panels. Returns the paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    runs = result.runs
    n = next(iter(runs.values())).e.shape[0]
    names = list(names) if names is not None else [f"joint {i + 1}" for i in range(n)]
    for kind, unit, title in (
        ("error", "deg", "Position error q~"),
        ("torque", "N m", "Applied torque tau"),
    ):
        fig, axes = joint_grid(
            n, f"{title} ({unit}) of {', '.join(LABELS[c] for c in runs)}", sharex=False
        )
        for i, ax in enumerate(axes):
            for name, r in runs.items():
                y = np.degrees(r.e[i]) if kind == "error" else r.tau[i]
                ax.plot(r.t, y, lw=0.8, label=LABELS.get(name, name))
            if kind == "torque" and effort is not None:
                draw_limits(ax, float(effort[i]))
            ax.set_title(f"{i + 1}: {names[i]}", fontsize=8)
            ax.tick_params(labelsize=7)
            ax.grid(alpha=0.3)
            ax.set_xlabel("t (s)", fontsize=7)
            ax.set_ylabel(unit, fontsize=7)
        axes[0].legend(fontsize=7, loc="upper right")
        fig.tight_layout()
        p = out / f"sim_{kind}.png"
        with atomic_file(p) as tmp:  # never a half-written PNG
            fig.savefig(tmp, dpi=110)
        plt.close(fig)
        paths.append(p)
    if "sfc-nn" in runs:
        r = runs["sfc-nn"]
        fig, ax = plt.subplots(figsize=(7, 3.2), dpi=110)
        ax.plot(r.t_slow, r.norm_V, label="|V^|_F")
        ax.plot(r.t_slow, r.norm_W, label="|W^|_F")
        ax.set_yscale("log")
        ax.set_xlabel("t (s)")
        ax.set_title("SFC+ANN weight norms")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        p = out / "sim_weight_norms.png"
        with atomic_file(p) as tmp:  # never a half-written PNG
            fig.savefig(tmp)
        plt.close(fig)
        paths.append(p)
    return paths
