"""Figures of a study (PNG, matplotlib's Agg backend).

- Monte Carlo: histograms of the total and steady-state RMS error, one panel per joint, the
  controllers overlaid (diverged runs are counted in the legend, not drawn).
- Grid with one axis: median RMS against the axis value, per joint and controller.
- Grid with two axes: heat maps of the median steady-state RMS, one per controller and joint;
  with a third axis, one column per value of it. When gamma (``gamma_key``) is an axis and the
  samples carry the condition-(63) annotation, the bound is drawn: a line at gamma = bound when it
  is the same for every sample, else the contour where the (63) margin changes sign. With a
  ``[compare]`` question, the cells where ``better`` beats ``than`` on every joint in every
  replicate are marked.
Grids with more than three axes get no figure (the CSV and the report list every point).
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any

import numpy as np

from sfc_verify.studies.aggregate import compare
from sfc_verify.studies.engine import StudyRuns
from sfc_verify.studies.spec import Parameter

LABELS = {"pd-ff": "PD+FF", "sfc-ff": "SFC+FF", "sfc-nn": "SFC+ANN"}
COLORS = {"pd-ff": "tab:blue", "sfc-ff": "tab:orange", "sfc-nn": "tab:green"}


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _label(c: str) -> str:
    return LABELS.get(c, c)


def _nanmedian(x: np.ndarray, axis: int) -> np.ndarray:
    """Median ignoring NaN (diverged runs); NaN where every run diverged, without a warning."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return np.nanmedian(x, axis=axis)


def _metric(study: StudyRuns, c: str, metric: str) -> np.ndarray:
    """(samples, replicates, joints) RMS (deg); diverged runs NaN."""
    out = []
    for per in study.outcomes[c]:
        out.append(
            [
                np.full(len(o.rms_total_deg), np.nan)
                if o.diverged
                else (o.rms_steady_deg if metric == "steady" else o.rms_total_deg)
                for o in per
            ]
        )
    return np.array(out, dtype=float)


def histograms(study: StudyRuns, folder: Path) -> list[Path]:
    plt = _plt()
    paths = []
    for metric, title in (("total", "total"), ("steady", "steady-state")):
        data = {c: _metric(study, c, metric) for c in study.spec.controllers}
        joints = next(iter(data.values())).shape[2]
        fig, axes = plt.subplots(1, joints, figsize=(4.2 * joints, 3.4), squeeze=False)
        for j in range(joints):
            ax = axes[0, j]
            allv = np.concatenate([d[:, :, j].ravel() for d in data.values()])
            allv = allv[np.isfinite(allv)]
            if allv.size == 0:
                ax.text(0.5, 0.5, "every run diverged", ha="center", transform=ax.transAxes)
                continue
            lo, hi = float(allv.min()), float(allv.max())
            logx = lo > 0 and hi / lo > 20
            if hi <= lo:
                lo, hi = lo - 0.5 * max(abs(lo), 1e-12), hi + 0.5 * max(abs(hi), 1e-12)
            bins = np.geomspace(lo, hi, 31) if logx else np.linspace(lo, hi, 31)
            for c, d in data.items():
                v = d[:, :, j].ravel()
                div = int(np.isnan(v).sum())
                v = v[np.isfinite(v)]
                lab = f"{_label(c)} ({v.size} runs" + (f", {div} diverged)" if div else ")")
                ax.hist(v, bins=bins, histtype="step", lw=1.6, color=COLORS.get(c), label=lab)
            if logx:
                ax.set_xscale("log")
            ax.set_xlabel(f"RMS {title} error, joint {j + 1} (deg)")
            ax.set_ylabel("runs")
            ax.legend(fontsize=7)
        fig.suptitle(f"{study.spec.name}: {title} RMS error ({len(study.samples)} samples)")
        fig.tight_layout()
        p = folder / f"hist_rms_{metric}.png"
        fig.savefig(p, dpi=120)
        plt.close(fig)
        paths.append(p)
    return paths


def _axis_coords(ax: list[Parameter]) -> tuple[np.ndarray, list[str], bool]:
    """(numeric coordinates, tick labels, log scale) of a grid axis (its first parameter)."""
    vals = ax[0].grid_values()
    labels = [", ".join(f"{x:.4g}" for x in v) if isinstance(v, list) else f"{v:.4g}" for v in vals]
    if all(not isinstance(v, list) for v in vals):
        x = np.array(vals, dtype=float)
        log = bool(np.all(x > 0) and (ax[0].distribution == "logspace" or x.max() / x.min() > 20))
        return x, labels, log
    return np.arange(len(vals), dtype=float), labels, False


def _cell_position(values: np.ndarray, v: float) -> float:
    """Where ``v`` falls on an axis of equal cells centred at 0, 1, ... for ``values``
    (interpolated between neighbouring cells, logarithmically when every value is positive)."""
    order = np.argsort(values)
    vals, idx = values[order], order.astype(float)
    log = bool(np.all(vals > 0))
    t, tv = (np.log(vals), np.log(v)) if log and v > 0 else (vals, v)
    if len(vals) == 1:
        return float(idx[0]) + (0.5 if v > vals[0] else -0.5)
    if tv <= t[0]:
        return float(idx[0]) - 0.5
    if tv >= t[-1]:
        return float(idx[-1]) + 0.5
    return float(np.interp(tv, t, idx))


def _axis_name(ax: list[Parameter]) -> str:
    return " = ".join(p.key for p in ax)


def _bound(study: StudyRuns) -> tuple[float | None, np.ndarray | None]:
    """(constant (63) bound, per-sample margins) from the annotations, if present."""
    c63 = [study.annotations.get(s.index, {}).get("condition_63") for s in study.samples]
    if not c63 or any(c is None for c in c63):
        return None, None
    bounds = {round(float(c["bound"]), 12) for c in c63}  # type: ignore[index]
    margins = np.array([float(c["margin"]) for c in c63])  # type: ignore[index]
    return (bounds.pop() if len(bounds) == 1 else None), margins


def line_plots(study: StudyRuns, folder: Path, gamma_key: str | None) -> list[Path]:
    plt = _plt()
    (ax0,) = study.spec.grid_axes()
    x, labels, log = _axis_coords(ax0)
    bound, _ = _bound(study)
    paths = []
    for metric in ("total", "steady"):
        data = {c: _metric(study, c, metric) for c in study.spec.controllers}
        joints = next(iter(data.values())).shape[2]
        fig, axes = plt.subplots(1, joints, figsize=(4.2 * joints, 3.4), squeeze=False)
        for j in range(joints):
            a = axes[0, j]
            for c, d in data.items():
                a.plot(
                    x, _nanmedian(d[:, :, j], axis=1), "o-", color=COLORS.get(c), label=_label(c)
                )
            if gamma_key in [p.key for p in ax0] and bound is not None:
                a.axvline(bound, color="k", ls="--", lw=1, label=f"(63): gamma < {bound:.4g}")
            if log:
                a.set_xscale("log")
            a.set_yscale("log")
            a.set_xlabel(_axis_name(ax0))
            a.set_ylabel(f"median RMS {metric}, joint {j + 1} (deg)")
            a.legend(fontsize=7)
        fig.tight_layout()
        p = folder / f"line_rms_{metric}.png"
        fig.savefig(p, dpi=120)
        plt.close(fig)
        paths.append(p)
    return paths


def heat_maps(study: StudyRuns, folder: Path, gamma_key: str | None) -> list[Path]:
    from matplotlib.colors import LogNorm

    plt = _plt()
    axes_p = study.spec.grid_axes()
    ax_x, ax_y = axes_p[0], axes_p[1]
    facets = axes_p[2] if len(axes_p) == 3 else None
    xv, xl, _ = _axis_coords(ax_x)
    yv, yl, _ = _axis_coords(ax_y)
    # equal cells, labelled with the values (grids are rarely evenly spaced, and may hold 0)
    x, y = np.arange(len(xv), dtype=float), np.arange(len(yv), dtype=float)
    nf = len(facets[0].grid_values()) if facets else 1
    bound, margins = _bound(study)
    gamma_axis = (
        "x"
        if gamma_key in [p.key for p in ax_x]
        else "y"
        if gamma_key in [p.key for p in ax_y]
        else None
    )
    cmp = compare(study)
    wins = set(cmp["in_every_replicate"]) if cmp else set()
    shape = (len(x), len(y), nf)
    paths = []
    for c in study.spec.controllers:
        d = _metric(study, c, "steady")  # (samples, reps, joints)
        med = _nanmedian(d, axis=1)
        joints = med.shape[1]
        div = [any(o.diverged for o in per) for per in study.outcomes[c]]
        fig, axs = plt.subplots(
            joints,
            nf,
            figsize=(3.6 * nf + 1.2, 3.2 * joints),
            squeeze=False,
            layout="constrained",
        )
        for j in range(joints):
            grid = np.full(shape, np.nan)
            mgrid = np.full(shape, np.nan)
            wgrid = np.zeros(shape, dtype=bool)
            dgrid = np.zeros(shape, dtype=bool)
            for s in study.samples:
                ix, iy = s.coords[0], s.coords[1]
                iz = s.coords[2] if facets else 0
                grid[ix, iy, iz] = med[s.index, j]
                if margins is not None:
                    mgrid[ix, iy, iz] = margins[s.index]
                wgrid[ix, iy, iz] = s.index in wins
                dgrid[ix, iy, iz] = bool(div[s.index])
            finite = grid[np.isfinite(grid) & (grid > 0)]
            norm = LogNorm(finite.min(), finite.max()) if finite.size else None
            for k in range(nf):
                a = axs[j, k]
                m = a.pcolormesh(
                    np.arange(len(x) + 1) - 0.5,
                    np.arange(len(y) + 1) - 0.5,
                    grid[:, :, k].T,
                    norm=norm,
                    cmap="viridis",
                    shading="flat",
                )
                if cmp and c == cmp["better"]:
                    xs, ys = np.nonzero(wgrid[:, :, k])
                    a.plot(
                        x[xs],
                        y[ys],
                        "w*",
                        ms=7,
                        mec="k",
                        mew=0.5,
                        ls="none",
                        label=f"beats {_label(cmp['than'])} on every joint",
                    )
                xs, ys = np.nonzero(dgrid[:, :, k])
                if xs.size:
                    a.plot(x[xs], y[ys], "rx", ms=6, ls="none", label="diverged (a replicate)")
                if gamma_axis and margins is not None:
                    gv = xv if gamma_axis == "x" else yv
                    if bound is not None and all(not isinstance(v, list) for v in gv):
                        (a.axvline if gamma_axis == "x" else a.axhline)(
                            _cell_position(np.asarray(gv, dtype=float), bound),
                            color="r",
                            ls="--",
                            lw=1.2,
                            label=f"(63) bound gamma = {bound:.4g}",
                        )
                    elif np.nanmin(mgrid) < 0 < np.nanmax(mgrid) and len(x) > 1 and len(y) > 1:
                        a.contour(x, y, mgrid[:, :, k].T, levels=[0.0], colors="r")
                a.set_xticks(x, xl, fontsize=6, rotation=45 if len(x) > 6 else 0)
                a.set_yticks(y, yl, fontsize=6)
                a.set_xlabel(_axis_name(ax_x), fontsize=8)
                a.set_ylabel(_axis_name(ax_y), fontsize=8)
                title = f"{_label(c)}, joint {j + 1}"
                if facets:
                    title += f", {facets[0].key.split('.')[-1]} = {facets[0].grid_values()[k]}"
                a.set_title(title, fontsize=8)
                if k == 0 and j == 0 and a.get_legend_handles_labels()[0]:
                    a.legend(fontsize=6, loc="best")
            fig.colorbar(m, ax=axs[j, :].tolist(), label="median steady RMS (deg)")
        fig.suptitle(f"{study.spec.name}: steady-state RMS error, {_label(c)}", fontsize=10)
        p = folder / f"heat_rms_steady_{c}.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)
    return paths


def draw(study: StudyRuns, folder: Path, gamma_key: str | None = None) -> list[Path]:
    """Every figure of the study into ``folder``; returns the paths written."""
    if study.spec.kind == "monte_carlo":
        return histograms(study, folder)
    n_axes = len(study.spec.grid_axes())
    if n_axes == 1:
        return line_plots(study, folder, gamma_key)
    if n_axes in (2, 3):
        return heat_maps(study, folder, gamma_key)
    return []


def figure_captions(paths: list[Path], study: StudyRuns) -> dict[str, str]:
    """Caption of each figure (for the report)."""
    caps: dict[str, Any] = {}
    for p in paths:
        stem = p.stem
        if stem.startswith("hist_rms_"):
            caps[p.name] = f"Histogram of the {stem.removeprefix('hist_rms_')} RMS error per joint"
        elif stem.startswith("line_rms_"):
            caps[p.name] = f"Median {stem.removeprefix('line_rms_')} RMS error along the grid axis"
        elif stem.startswith("heat_rms_steady_"):
            c = stem.removeprefix("heat_rms_steady_")
            caps[p.name] = f"Median steady-state RMS error of {_label(c)} over the grid"
    return caps
