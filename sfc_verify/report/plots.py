"""Figures of the report (PNG): the lambda(M(q)) landscape with the certified bounds, the SFC
control surfaces, and the simulation plots (errors, torques, weight norms)."""

from __future__ import annotations

from pathlib import Path

from sfc_verify.record import Landscape, Verification


def _mpl():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def landscape(ls: Landscape, path: Path) -> Path:
    """Eigenvalues of M(q) (from the record) with the certified lambda_min / lambda_max bounds."""
    plt = _mpl()
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.4))
    for ax, values, bound, label in (
        (axes[0], ls.lambda_min, ls.bound_lambda_min, "λ_min"),
        (axes[1], ls.lambda_max, ls.bound_lambda_max, "λ_max"),
    ):
        ax.plot(ls.axis, values, lw=1.2, label=f"{label}(M(q))")
        ax.axhline(bound, color="C3", ls="--", lw=1, label=f"certified bound {bound:.5g}")
        ax.set_xlabel("q2 (rad)" if ls.kind.startswith("sweep") else "configuration (sorted)")
        ax.set_ylabel(f"{label} ({ls.unit})")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    fig.suptitle(f"Eigenvalues of M(q): {ls.kind}", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def draw_all(verification: Verification, folder: Path) -> dict[str, str]:
    """Every figure into ``folder/figures``; returns figure id -> path relative to ``folder``."""
    from PIL import Image

    from sfc_verify.fuzzy.plot import plot_control_surface

    figdir = folder / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    out = {
        "landscape": str(
            landscape(verification.record.landscape, figdir / "lambda_M.png").relative_to(folder)
        )
    }
    paths = []
    for i, joint in enumerate(verification.sfc.joints):
        paths.append(plot_control_surface(joint, figdir / f"sfc_surface_joint{i + 1}.png"))
    # one image for the report (side by side)
    ims = [Image.open(p) for p in paths]
    w = sum(im.width for im in ims)
    h = max(im.height for im in ims)
    canvas = Image.new("RGB", (w, h), "white")
    x = 0
    for im in ims:
        canvas.paste(im, (x, 0))
        x += im.width
    canvas.save(figdir / "sfc_surfaces.png")
    out["surfaces"] = "figures/sfc_surfaces.png"
    if verification.simulation is not None:
        from sfc_verify.simulation.plots import plot_result

        for p in sorted(plot_result(verification.simulation, figdir)):
            out["sim:" + Path(p).stem] = str(Path(p).relative_to(folder))
    return out
