"""The Section 4.4 sweeps: families of clearance curves (Figs. 10-15) and the extremes
against the swept value (Table 3)."""

from __future__ import annotations

import textwrap
from collections.abc import Sequence

import numpy as np
import xarray as xr
from matplotlib import colormaps
from matplotlib.axes import Axes

from recoil_uq.errors import ReportError
from recoil_uq.report.figures.common import (
    MAX_COLOUR,
    MIN_COLOUR,
    axis_label,
    collision_margin,
    degree_ticks,
    display_unit,
    factor_name,
    margin_line,
    new_axes,
    sentence,
    set_title,
    unit_text,
    value_text,
)

__all__ = ["plot_sweep_clearance", "plot_sweep_extremes"]

#: Characters per line of a legend entry of :func:`plot_sweep_extremes`.
_LEGEND_WIDTH = 30


def plot_sweep_clearance(
    series: xr.Dataset,
    factor: str | None = None,
    *,
    ax: Axes | None = None,
    mark_extremes: bool = True,
    cmap: str = "viridis",
) -> Axes:
    """The family of clearance curves of one sweep (Figs. 10-15), one curve per value.

    Parameters
    ----------
    series : xarray.Dataset
        :func:`recoil_uq.study.rerun.sweep_time_series` (or any ``simulate`` output with
        ``keep_time_series=True`` whose samples differ in one factor):
        ``clearance(sample, time)``, the factor coordinates and the clearance metrics.
    factor : str, optional
        The factor that tells the curves apart; default ``series.attrs["swept_factor"]``.
    mark_extremes : bool
        Mark each curve's maximum (▲) and minimum (▼) at the times the solver located.
    """
    if "clearance" not in series.data_vars:
        raise ReportError(
            "the dataset has no 'clearance': solve with keep_time_series=True "
            "(recoil_uq.study.rerun.sweep_time_series)"
        )
    factor = factor or series.attrs.get("swept_factor")
    if factor is None or factor not in series.variables:
        raise ReportError(
            "name the swept factor: factor=<factor name> (the dataset has no "
            "'swept_factor' attribute)"
        )
    ax = new_axes(ax, figsize=(8.0, 4.4))
    values = np.asarray(series[factor].values, dtype=float)
    order = np.argsort(values, kind="stable")
    palette = colormaps[cmap]
    n = len(order)
    time = series["time"].values
    for rank, i in enumerate(order):
        colour = palette(0.9 * rank / max(n - 1, 1))
        run = series.isel(sample=int(i))
        ax.plot(
            time,
            run["clearance"].values,
            color=colour,
            linewidth=1.3,
            label=value_text(factor, values[i], series[factor].attrs),
        )
        if mark_extremes:
            for kind, marker in (("max", "^"), ("min", "v")):
                name = f"{kind}_clearance"
                if name in run.data_vars:
                    ax.plot(
                        [float(run[f"time_of_{name}"].values)],
                        [float(run[name].values)],
                        marker=marker,
                        color=colour,
                        markersize=6,
                        linestyle="none",
                        markeredgecolor="black",
                        markeredgewidth=0.5,
                        clip_on=False,
                        zorder=3,
                    )
    ax.axhline(0.0, color="0.6", linewidth=0.8, zorder=0)
    margin = collision_margin(series)
    if margin != 0.0:
        margin_line(ax, margin, label=False)
    ax.set_xlabel(axis_label("time", series["time"].attrs))
    ax.set_ylabel(axis_label("clearance", series["clearance"].attrs))
    ax.set_xlim(float(time[0]), float(time[-1]))
    ax.grid(True, alpha=0.3)
    ax.legend(
        title=sentence(factor_name(factor)),
        fontsize=8,
        title_fontsize=8,
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
        borderaxespad=0.0,
    )
    title = series.attrs.get("sweep", factor_name(factor))
    set_title(
        ax, f"Sweep: {title}" + (" (▲ maximum, ▼ minimum)" if mark_extremes else ""), fontsize=9
    )
    return ax


def plot_sweep_extremes(
    table: xr.Dataset,
    outputs: Sequence[str] = ("max_clearance", "min_clearance"),
    *,
    ax: Axes | None = None,
    reference: xr.Dataset | None = None,
) -> Axes:
    """Clearance extremes (or other outputs of the same unit) against the swept value.

    Parameters
    ----------
    table : xarray.Dataset
        One table of :func:`recoil_uq.study.analysis.sweep_tables` (of a sweep study's
        ``indices.nc``): one dimension, the swept factor, with the outputs along it.
    outputs : sequence of str
        Outputs to draw, one line each; they should share a unit.
    reference : xarray.Dataset, optional
        Published values (e.g. Table 3 of the paper) with the same output names along the
        same factor; drawn as open markers, named by ``reference.attrs["source"]``.

    The legend stands outside the axes, on their right, so that it covers none of the data.
    """
    if len(table.dims) != 1 or "sample" in table.dims:
        raise ReportError(
            "expected one sweep table, with the swept factor as its only "
            f"dimension, got dims {tuple(table.dims)}; use "
            "recoil_uq.study.analysis.sweep_tables(indices)[name]"
        )
    (factor,) = table.dims
    for name in outputs:
        if name not in table.data_vars:
            raise ReportError(
                f"output {name!r} is not in the sweep table; available: "
                f"{', '.join(map(str, table.data_vars))}"
            )
    ax = new_axes(ax, figsize=(8.6, 4.2))
    scale, xunit = display_unit(factor, table[factor].attrs)
    x = np.asarray(table[factor].values, dtype=float) * scale
    styles = {"max_clearance": (MAX_COLOUR, "^"), "min_clearance": (MIN_COLOUR, "v")}
    units = []
    for k, name in enumerate(outputs):
        var = table[name]
        colour, marker = styles.get(name, (f"C{k + 2}", "o"))
        ax.plot(
            x,
            var.values,
            marker=marker,
            color=colour,
            linewidth=1.3,
            label=sentence(str(var.attrs.get("long_name", name))),
        )
        units.append(str(var.attrs.get("units", "")))
        if reference is not None and name in reference.data_vars:
            ref = reference[name]
            rx = np.asarray(ref[factor].values, dtype=float) * scale
            ax.plot(
                rx,
                ref.values,
                marker=marker,
                color=colour,
                linestyle="none",
                markerfacecolor="none",
                markersize=8,
                label=f"{sentence(str(var.attrs.get('long_name', name)))}, "
                f"{reference.attrs.get('source', 'reference')}",
            )
    if "min_clearance" in outputs:
        ax.axhline(0.0, color="0.6", linewidth=0.8, zorder=0)
        margin = collision_margin(table)
        if margin != 0.0:
            margin_line(ax, margin)
    ax.set_xlabel(axis_label(factor, table[factor].attrs, xunit))
    degree_ticks(ax.xaxis, xunit)
    common = _common_suffix([str(table[n].attrs.get("long_name", n)) for n in outputs])
    unit = units[0] if len(set(units)) == 1 else "see legend"
    ax.set_ylabel(f"{sentence(common or 'value')} [{unit_text(unit)}]")
    ax.grid(True, alpha=0.3)
    # outside the axes, right of them: the curves and the published points fill the axes
    handles, labels = ax.get_legend_handles_labels()
    ax.legend(
        handles,
        [textwrap.fill(label, _LEGEND_WIDTH, break_long_words=False) for label in labels],
        fontsize=8,
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
        borderaxespad=0.0,
    )
    set_title(ax, f"Sweep: {table.attrs.get('sweep', factor_name(factor))}", fontsize=9)
    return ax


def _common_suffix(names: Sequence[str]) -> str:
    """The words that all ``names`` end with ("clearance LMRP-BOP" of max/min clearance)."""
    words = [name.split() for name in names]
    if len(words) == 1:
        return names[0]
    common: list[str] = []
    for group in zip(*(reversed(w) for w in words)):
        if len(set(group)) != 1:
            break
        common.insert(0, group[0])
    return " ".join(common)
