"""The settings plane of a recoil-settings study: per condition, every setting coloured by the
check that fails first, the feasible settings outlined and the recommended one marked."""

from __future__ import annotations

import numpy as np
import xarray as xr
from matplotlib import colors as mcolors
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from recoil_uq.errors import ReportError
from recoil_uq.report.figures.common import (
    axis_label,
    display_unit,
    new_axes,
    set_title,
    value_text,
)
from recoil_uq.report.figures.envelope import CHECK_COLOURS, cell_edges, region_outline
from recoil_uq.study.settings import factor_names_of

__all__ = ["plot_settings_plane", "condition_text", "PASSES", "FAILED_RUN"]

#: Category of a setting none of whose runs fails a check.
PASSES = "passes every check"
FAILED_RUN = "failed run"


def condition_text(ds: xr.Dataset, condition: int) -> str:
    """``"water depth 3000 m, heave amplitude 2.21 m"``: the condition in words."""
    names = factor_names_of(ds, "condition")
    if not names:
        return "the one condition"
    part = ds.isel(condition=condition)
    return ", ".join(
        f"{part[n].attrs.get('long_name', n)} {value_text(n, float(part[n].values), part[n].attrs)}"
        for n in names
    )


def _plane(
    ds: xr.Dataset, x: str, y: str | None, condition: int
) -> tuple[np.ndarray, dict[str, float]]:
    """Setting indices on the (y, x) plane at the recommendation's other setting values."""
    names = factor_names_of(ds, "setting")
    shape = [int(v) for v in np.atleast_1d(ds.attrs["settings_shape"])]
    index = np.arange(ds.sizes["setting"]).reshape(shape)
    rec = int(ds["recommended_setting"].values[condition])
    at = np.unravel_index(max(rec, 0), shape)
    held = {}
    selection = []
    for axis, name in enumerate(names):
        if name in (x, y):
            selection.append(slice(None))
        else:
            selection.append(at[axis])
            held[name] = float(ds[name].values[index[tuple(at)]])
    plane = index[tuple(selection)]
    kept = [n for n in names if n in (x, y)]
    if y is None:
        plane = plane[None, :]
    elif kept != [y, x]:
        plane = plane.T
    return plane, held


def plot_settings_plane(
    ds: xr.Dataset,
    condition: int = 0,
    *,
    ax: Axes | None = None,
    x: str = "top_tension_ratio",
    y: str = "ars_orifice_diameter",
) -> Axes:
    """The settings of one condition on the ``x`` × ``y`` plane.

    Parameters
    ----------
    ds : xarray.Dataset
        The ``settings.nc`` of a settings study.
    condition : int
        Position along ``condition``.
    x, y : str
        Setting factors on the axes; when the study does not vary them, its first (and
        second) setting factor. Other setting factors are held at the recommended setting's
        values (the first ones when none is feasible), named in the title.

    Each cell is one setting, coloured by the check that most often fails first over the
    uncertainty (green: no run fails), annotated with its unsafe runs out of all; the black
    line outlines the feasible settings, the star marks the recommended one.
    """
    if "feasible" not in ds or "setting_factors" not in ds.attrs:
        raise ReportError("plot_settings_plane needs the settings.nc of a settings study")
    names = factor_names_of(ds, "setting")
    if x not in names:
        x = names[0]
    if y not in names or y == x:
        y = next((n for n in names if n != x), None)
    plane, held = _plane(ds, x, y, condition)
    part = ds.isel(condition=condition)
    checks = [str(k) for k in ds["check"].values]
    categories = [PASSES, *checks, FAILED_RUN]
    colours = [CHECK_COLOURS["safe"], *(CHECK_COLOURS[c] for c in checks), "0.6"]
    first = np.asarray(part["first_failing_check"].values).astype(str)
    code = np.array([categories.index(f) if f else 0 for f in first])[plane]
    ax = new_axes(ax)
    xscale, xunit = display_unit(x, ds[x].attrs)
    xs = np.asarray(ds[x].values, dtype=float)[plane[0]] * xscale
    x_edges = cell_edges(xs)
    if y is None:
        ys, y_edges, yunit = np.array([0.0]), np.array([-0.5, 0.5]), ""
    else:
        yscale, yunit = display_unit(y, ds[y].attrs)
        ys = np.asarray(ds[y].values, dtype=float)[plane[:, 0]] * yscale
        y_edges = cell_edges(ys)
    cmap = mcolors.ListedColormap(colours)
    ax.pcolormesh(
        x_edges,
        y_edges,
        code,
        cmap=cmap,
        norm=mcolors.BoundaryNorm(np.arange(len(colours) + 1) - 0.5, len(colours)),
        edgecolors="white",
        linewidth=0.5,
    )
    n_unsafe = np.asarray(part["n_unsafe"].values)[plane]
    n_runs = np.asarray(part["n_runs"].values)[plane]
    for j in range(plane.shape[0]):
        for i in range(plane.shape[1]):
            ax.annotate(
                f"{n_unsafe[j, i]}/{n_runs[j, i]}",
                (xs[i], ys[j]),
                xytext=(0, -14),
                textcoords="offset points",
                ha="center",
                va="center",
                fontsize=7,
                color="black",
            )
    feasible = np.asarray(part["feasible"].values, dtype=bool)[plane]
    segments = region_outline(feasible, x_edges, y_edges)
    if segments:
        ax.add_collection(
            LineCollection(segments, colors="black", linewidths=2.2, capstyle="projecting")
        )
    rec = int(part["recommended_setting"].values)
    handles = [
        Patch(facecolor=colours[c], edgecolor="0.5", label=categories[c]) for c in np.unique(code)
    ]
    handles.append(
        Line2D(
            [],
            [],
            color="black",
            linewidth=2.2,
            label=f"feasible ({int(feasible.sum())} of {feasible.size})",
        )
    )
    if rec >= 0 and rec in plane:
        j, i = np.argwhere(plane == rec)[0]
        ax.plot(
            xs[i],
            ys[j],
            marker="*",
            markersize=16,
            color="gold",
            markeredgecolor="black",
            linestyle="none",
            zorder=5,
        )
        handles.append(
            Line2D(
                [],
                [],
                marker="*",
                markersize=12,
                color="gold",
                markeredgecolor="black",
                linestyle="none",
                label="recommended",
            )
        )
    ax.set_xlim(x_edges[0], x_edges[-1])
    ax.set_ylim(y_edges[0], y_edges[-1])
    ax.set_xlabel(axis_label(x, ds[x].attrs, xunit))
    if y is None:
        ax.set_yticks([])
    else:
        ax.set_ylabel(axis_label(y, ds[y].attrs, yunit))
    ax.legend(
        handles=handles,
        fontsize=7,
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
        frameon=False,
        title="first failing check",
        title_fontsize=7,
    )
    title = f"Settings at {condition_text(ds, condition)}"
    if held:
        title += (
            " ("
            + ", ".join(
                f"{ds[n].attrs.get('long_name', n)} {value_text(n, v, ds[n].attrs)}"
                for n, v in held.items()
            )
            + ")"
        )
    set_title(ax, title, fontsize=8)
    return ax
