"""The sea-state operability table as a figure: P(unsafe) per (Tp, Hs) cell (seastate-spec §7.1)."""

from __future__ import annotations

import numpy as np
import xarray as xr
from matplotlib.axes import Axes
from matplotlib.lines import Line2D

from recoil_uq.errors import ReportError
from recoil_uq.model.options import DEFAULT_IRREGULAR_DURATION, stored_options
from recoil_uq.report.figures.common import (
    new_axes,
    set_title,
)
from recoil_uq.report.figures.envelope import cell_edges, hatch_cells

__all__ = ["plot_operability"]

_NEEDED = (
    "unsafe_probability",
    "unsafe_probability_low",
    "unsafe_probability_high",
    "admissible",
    "limiting_significant_wave_height",
)


def plot_operability(ds: xr.Dataset, ax: Axes | None = None) -> Axes:
    """P(unsafe) over peak period × significant wave height, with its interval and the
    limiting Hs per Tp.

    Parameters
    ----------
    ds : xarray.Dataset
        The ``indices.nc`` of a ``sea_state_grid`` study
        (:func:`recoil_uq.study.analysis.sea_state_statistics`).
    ax : matplotlib.axes.Axes, optional

    Each admissible cell is coloured by p̂ and annotated "p̂ [low, high]" (Wilson interval);
    cells steeper than the design's limit are hatched (not run); the step line is
    ``limiting_significant_wave_height``. The title names the RAO, the window, the unsafe
    criterion, n per cell and P*.
    """
    missing = [name for name in _NEEDED if name not in ds.variables]
    if missing:
        raise ReportError(
            f"not the indices of a sea_state_grid study: {', '.join(missing)} missing"
        )
    ds = ds.sortby(["peak_period", "significant_wave_height"])
    periods = np.asarray(ds["peak_period"].values, dtype=float)
    heights = np.asarray(ds["significant_wave_height"].values, dtype=float)
    p = np.asarray(
        ds["unsafe_probability"].transpose("significant_wave_height", "peak_period").values,
        dtype=float,
    )
    low, high = (
        np.asarray(ds[name].transpose("significant_wave_height", "peak_period").values, dtype=float)
        for name in ("unsafe_probability_low", "unsafe_probability_high")
    )
    admissible = np.asarray(
        ds["admissible"].transpose("significant_wave_height", "peak_period").values, dtype=bool
    )
    limit = float(ds.attrs.get("unsafe_probability_limit", np.nan))
    ax = new_axes(ax, figsize=(7.5, 5.5))
    x_edges, y_edges = cell_edges(periods), cell_edges(heights)
    mesh = ax.pcolormesh(
        x_edges,
        y_edges,
        np.ma.masked_invalid(np.where(admissible, p, np.nan)),
        cmap="RdYlGn_r",
        vmin=0.0,
        vmax=1.0,
        edgecolors="white",
        linewidth=0.5,
    )
    ax.figure.colorbar(mesh, ax=ax, label="P(unsafe) [–]")
    size = 7 if periods.size <= 8 else 5
    for a, hs in enumerate(heights):
        for b, tp in enumerate(periods):
            if admissible[a, b] and np.isfinite(p[a, b]):
                ax.text(
                    tp,
                    hs,
                    f"{p[a, b]:.2f}\n[{low[a, b]:.2f}, {high[a, b]:.2f}]",
                    ha="center",
                    va="center",
                    fontsize=size,
                    color="white" if p[a, b] < 0.15 or p[a, b] > 0.8 else "black",
                )
    limiting = np.asarray(
        ds["limiting_significant_wave_height"].sortby("peak_period").values, dtype=float
    )
    # the step at the top edge of the limiting cell of each Tp (the bottom edge when none)
    tops = np.array(
        [
            y_edges[int(np.flatnonzero(heights == h)[0]) + 1] if h > 0 else y_edges[0]
            for h in limiting
        ]
    )
    ax.stairs(tops, x_edges, baseline=None, color="black", linewidth=2.2)
    ax.set_xlim(x_edges[0], x_edges[-1])
    ax.set_ylim(y_edges[0], y_edges[-1])
    ax.set_xlabel("peak period Tp [s]")
    ax.set_ylabel("significant wave height Hs [m]")
    ax.set_xticks(periods)
    ax.set_yticks(heights)
    handles = [
        Line2D(
            [],
            [],
            color="black",
            linewidth=2.2,
            label=f"limiting Hs (upper bound < P* = {limit:g})",
        ),
        hatch_cells(ax, ~admissible, x_edges, y_edges, "steeper than the limit: not run"),
    ]
    ax.legend(
        handles=handles,
        fontsize=8,
        loc="lower center",
        bbox_to_anchor=(0.5, 1.0),
        frameon=False,
        ncols=2,
    )
    options = stored_options(ds.attrs)
    n = int(np.nanmax(np.asarray(ds["n_runs"].values, dtype=float))) if "n_runs" in ds else 0
    criterion = ds.attrs.get("unsafe_criterion", "collision")
    rao = options.get("rao", "sdof")
    set_title(
        ax,
        f"P(unsafe: {criterion}) per sea state\nRAO "
        f"{rao if isinstance(rao, str) else 'table'}, "
        f"{float(options.get('duration', DEFAULT_IRREGULAR_DURATION)):g} s window, margin "
        f"{float(options.get('collision_margin', 0.0)):g} m, n = {n} per cell, "
        f"P* = {limit:g}",
        fontsize=9,
        pad=24,
    )
    return ax
