"""PNG plots of a simulation in the layout of the paper's Figures 8-11 (errors and torques of the
three controllers, per joint), plus the NN weight norms. Matplotlib with the non-interactive Agg
backend."""

from __future__ import annotations

from pathlib import Path

import numpy as np

LABELS = {"pd-ff": "PD+FF", "sfc-ff": "SFC+FF", "sfc-nn": "SFC+ANN"}


def plot_result(result, out_dir: str | Path) -> list[Path]:
    """Write fig8..fig11-style PNGs and the weight norms into ``out_dir``; returns the paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    runs = result.runs
    n = next(iter(runs.values())).e.shape[0]
    for kind, unit in (("error", "deg"), ("torque", "N m")):
        for i in range(n):
            fig, ax = plt.subplots(figsize=(7, 3.2), dpi=110)
            for name, r in runs.items():
                y = np.degrees(r.e[i]) if kind == "error" else r.tau[i]
                ax.plot(r.t, y, lw=0.8, label=LABELS.get(name, name))
            ax.set_xlabel("t [s]")
            ax.set_ylabel(f"{'q~' if kind == 'error' else 'tau'}_{i + 1} [{unit}]")
            ax.set_title(
                f"{'Position error' if kind == 'error' else 'Applied torque'}, joint {i + 1}"
            )
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
            fig.tight_layout()
            p = out / f"sim_{kind}_joint{i + 1}.png"
            fig.savefig(p)
            plt.close(fig)
            paths.append(p)
    if "sfc-nn" in runs:
        r = runs["sfc-nn"]
        fig, ax = plt.subplots(figsize=(7, 3.2), dpi=110)
        ax.plot(r.t_slow, r.norm_V, label="|V^|_F")
        ax.plot(r.t_slow, r.norm_W, label="|W^|_F")
        ax.set_yscale("log")
        ax.set_xlabel("t [s]")
        ax.set_title("SFC+ANN weight norms")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        p = out / "sim_weight_norms.png"
        fig.savefig(p)
        plt.close(fig)
        paths.append(p)
    return paths
