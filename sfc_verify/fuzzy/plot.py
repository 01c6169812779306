"""Control-surface plot of one joint's SFC (PNG, matplotlib Agg): the analogue of a fuzzy toolbox's
surface view, phi_i(q~, dq~) in N m over the partitions and a margin beyond them."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from sfc_verify.fuzzy.evaluate import phi
from sfc_verify.fuzzy.spec import SFCJoint

_TO_USER = {"deg": 180.0 / math.pi, "rad": 1.0, "deg/s": 180.0 / math.pi, "rad/s": 1.0}


def plot_control_surface(
    joint: SFCJoint,
    path: str | Path,
    error_unit: str = "deg",
    rate_unit: str = "deg/s",
    points: int = 121,
) -> Path:
    """Write the control surface of ``joint`` to ``path`` (PNG); axes in the given units (default:
    degrees, as in the paper's Tables 3-4). Returns the path written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    ke, kr = _TO_USER[error_unit], _TO_USER[rate_unit]
    qe = 1.2 * float(joint.error.breakpoints()[-1])
    qr = 1.2 * float(joint.rate.breakpoints()[-1])
    bpe, bpr = joint.error.breakpoints(), joint.rate.breakpoints()
    e = np.union1d(np.linspace(-qe, qe, points), np.concatenate([bpe, np.nextafter(bpe, np.inf)]))
    de = np.union1d(np.linspace(-qr, qr, points), np.concatenate([bpr, np.nextafter(bpr, np.inf)]))
    E, DE = np.meshgrid(e, de)
    Z = phi(joint, E, DE)
    fig = plt.figure(figsize=(11, 4.6))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    ax.plot_surface(E * ke, DE * kr, Z, cmap="viridis", linewidth=0, antialiased=True)
    ax.set_xlabel(f"q~ [{error_unit}]")
    ax.set_ylabel(f"dq~ [{rate_unit}]")
    ax.set_zlabel("phi [N m]")
    ax.set_title(f"SFC joint {joint.index + 1}: control surface")
    ax2 = fig.add_subplot(1, 2, 2)
    # pcolormesh, not contourf: contour levels leave plateaus that sit exactly on the top/bottom
    # level (phi = +-Y2 up to round-off) unfilled.
    cs = ax2.pcolormesh(E * ke, DE * kr, Z, cmap="viridis", shading="auto", rasterized=True)
    fig.colorbar(cs, ax=ax2, label="phi [N m]")
    bp_e = joint.error.breakpoints() * ke
    bp_r = joint.rate.breakpoints() * kr
    for x in bp_e:
        ax2.axvline(x, color="w", lw=0.5, alpha=0.6)
    for y in bp_r:
        ax2.axhline(y, color="w", lw=0.5, alpha=0.6)
    ax2.set_xlabel(f"q~ [{error_unit}]")
    ax2.set_ylabel(f"dq~ [{rate_unit}]")
    ax2.set_title("top view (lines: partition breakpoints)")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    tmp.replace(path)
    return path
