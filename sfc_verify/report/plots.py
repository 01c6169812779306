"""Figures of the report (PNG): the lambda(M(q)) landscape with the certified bounds, the SFC
control surfaces (one grid, a panel per joint), and the simulation plots (one figure per quantity,
a panel per joint, the torque panels with the effort limits)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from sfc_verify.fuzzy.evaluate import phi
from sfc_verify.fuzzy.spec import SFCJoint
from sfc_verify.panels import joint_grid
from sfc_verify.record import Landscape, Verification


def _mpl():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def landscape(ls: Landscape, path: Path) -> Path:
    """Eigenvalues of M(q) (from the record) with the certified lambda_min / lambda_max bounds.

    n = 2: lambda(M) along the sweep of q2 (M depends on q2 only). n > 2: the distribution of the
    sampled lambda_min and lambda_max (histograms, log scale), with the certified bounds marked: a
    sample never lies beyond its bound, and the gap between the bound and the sampled extreme
    shows how much sampling alone would have missed."""
    plt = _mpl()
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.4))
    sweep = ls.kind.startswith("sweep")
    for ax, values, bound, label in (
        (axes[0], ls.lambda_min, ls.bound_lambda_min, "λ_min"),
        (axes[1], ls.lambda_max, ls.bound_lambda_max, "λ_max"),
    ):
        if sweep:
            ax.plot(ls.axis, values, lw=1.2, label=f"{label}(M(q))")
            ax.axhline(bound, color="C3", ls="--", lw=1, label=f"certified bound {bound:.5g}")
            ax.set_xlabel("q2 (rad)")
            ax.set_ylabel(f"{label} ({ls.unit})")
        else:
            v = np.asarray(values, dtype=float)
            positive = v[v > 0]
            lo = min(float(positive.min()), bound) if bound > 0 else float(positive.min())
            hi = max(float(v.max()), bound)
            bins = np.geomspace(lo * 0.9, hi * 1.1, 40)
            ax.hist(v, bins=bins, color="C0", alpha=0.8, label=f"sampled {label}(M(q))")
            ax.set_xscale("log")
            ax.axvline(bound, color="C3", ls="--", lw=1.2, label=f"certified bound {bound:.4g}")
            extreme = float(v.min() if label == "λ_min" else v.max())
            ax.axvline(extreme, color="k", ls=":", lw=1, label=f"sampled extreme {extreme:.4g}")
            ax.set_xlabel(f"{label} ({ls.unit})")
            ax.set_ylabel("configurations")
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    fig.suptitle(f"Eigenvalues of M(q): {ls.kind}", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def sfc_surfaces(joints: tuple[SFCJoint, ...], names: list[str], path: Path) -> Path:
    """One figure: the top view of phi_i(q~, dq~) (N m) of every joint, a panel each (at most three
    columns), degrees and degrees per second, the partition breakpoints as lines."""
    plt = _mpl()
    fig, axes = joint_grid(len(joints), "SFC control surfaces phi(q~, dq~) (N m)", sharex=False)
    ke = kr = 180.0 / math.pi
    for ax, joint, name in zip(axes, joints, names, strict=True):
        bpe, bpr = joint.error.breakpoints(), joint.rate.breakpoints()
        qe, qr = 1.2 * float(bpe[-1]), 1.2 * float(bpr[-1])
        e = np.union1d(np.linspace(-qe, qe, 121), np.concatenate([bpe, np.nextafter(bpe, np.inf)]))
        de = np.union1d(np.linspace(-qr, qr, 121), np.concatenate([bpr, np.nextafter(bpr, np.inf)]))
        E, DE = np.meshgrid(e, de)
        Z = phi(joint, E, DE)
        cs = ax.pcolormesh(E * ke, DE * kr, Z, cmap="viridis", shading="auto", rasterized=True)
        fig.colorbar(cs, ax=ax)
        for x in bpe * ke:
            ax.axvline(x, color="w", lw=0.4, alpha=0.6)
        for y in bpr * kr:
            ax.axhline(y, color="w", lw=0.4, alpha=0.6)
        ax.set_title(f"{joint.index + 1}: {name}", fontsize=8)
        ax.set_xlabel("q~ (deg)", fontsize=7)
        ax.set_ylabel("dq~ (deg/s)", fontsize=7)
        ax.tick_params(labelsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def draw_all(verification: Verification, folder: Path) -> dict[str, str]:
    """Every figure into ``folder/figures``; returns figure id -> path relative to ``folder``."""
    figdir = folder / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    names = [j.name for j in verification.robot.joints]
    out = {
        "landscape": str(
            landscape(verification.record.landscape, figdir / "lambda_M.png").relative_to(folder)
        ),
        "surfaces": str(
            sfc_surfaces(verification.sfc.joints, names, figdir / "sfc_surfaces.png").relative_to(
                folder
            )
        ),
    }
    if verification.simulation is not None:
        from sfc_verify.simulation.plots import plot_result

        effort = [j.effort for j in verification.robot.joints]
        for p in sorted(plot_result(verification.simulation, figdir, effort, names)):
            out["sim:" + Path(p).stem] = str(Path(p).relative_to(folder))
    return out
