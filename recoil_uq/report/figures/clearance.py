"""Time series of one run: the clearance history (Fig. 9), any series, the mud discharge
panels (Fig. 7)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import xarray as xr
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from recoil_uq.errors import ReportError
from recoil_uq.model.factors import FACTORS
from recoil_uq.report.figures.common import (
    MAX_COLOUR,
    MIN_COLOUR,
    axis_label,
    collision_margin,
    margin_line,
    new_axes,
    set_suptitle,
    set_title,
    value_text,
    var_label,
)

__all__ = ["plot_clearance_history", "plot_time_series", "figure_mud_discharge"]


def _one_sample(ds: xr.Dataset, sample: int | None, needs: str) -> xr.Dataset:
    if needs not in ds.data_vars:
        raise ReportError(
            f"the dataset has no {needs!r}: solve with keep_time_series=True "
            "(or recoil_uq.study.rerun.rerun for stored runs)"
        )
    if "sample" not in ds.dims:
        return ds
    if sample is None:
        if ds.sizes["sample"] != 1:
            raise ReportError(
                f"the dataset holds {ds.sizes['sample']} samples; choose one with sample=<position>"
            )
        sample = 0
    return ds.isel(sample=int(sample))


def _case_text(case: xr.Dataset) -> str:
    """One line naming the factor values of a run."""
    parts = []
    for name in FACTORS:
        if name in case.variables and case[name].ndim == 0:
            value = float(case[name].values)
            short = FACTORS[name].short_label
            if name == "dat_stiffness_factor":
                parts.append(f"DAT {value:g}K")
            else:
                parts.append(f"{short} {value_text(name, value, case[name].attrs)}")
    return ", ".join(parts)


def plot_clearance_history(
    ds: xr.Dataset, sample: int | None = None, *, ax: Axes | None = None, annotate: bool = True
) -> Axes:
    """Clearance LMRP-BOP against time with its maximum and minimum marked (Fig. 9).

    Parameters
    ----------
    ds : xarray.Dataset
        Output of :func:`recoil_uq.simulate` with ``keep_time_series=True`` (or
        :func:`recoil_uq.study.rerun.rerun`): ``clearance(sample, time)`` and the metrics
        ``max_clearance``, ``time_of_max_clearance``, ``min_clearance``,
        ``time_of_min_clearance`` (located between time steps by the solver).
    sample : int, optional
        Position along ``sample`` of the run to draw; needed when there are several.
    annotate : bool
        Write value and time beside the marked extremes.
    """
    case = _one_sample(ds, sample, "clearance")
    ax = new_axes(ax)
    clearance = case["clearance"]
    time = case["time"]
    ax.plot(time.values, clearance.values, color="black", linewidth=1.4, label="clearance")
    ax.axhline(0.0, color="0.6", linewidth=0.8, zorder=0)
    margin = collision_margin(ds)
    if margin != 0.0:
        margin_line(ax, margin)
    duration = float(time.values[-1]) if time.size else 1.0
    for kind, colour, marker, offset in (
        ("max", MAX_COLOUR, "^", 12),
        ("min", MIN_COLOUR, "v", -12),
    ):
        name = f"{kind}_clearance"
        if name not in case.data_vars:
            continue
        value = float(case[name].values)
        when = float(case[f"time_of_{name}"].values)
        if not (np.isfinite(value) and np.isfinite(when)):
            continue
        ax.plot(
            [when],
            [value],
            marker=marker,
            color=colour,
            markersize=9,
            linestyle="none",
            label=f"{'maximum' if kind == 'max' else 'minimum'} {value:.3f} m at {when:.2f} s",
        )
        if annotate:
            right = when < 0.7 * duration
            ax.annotate(
                f"{kind} {value:.3f} m\nat t = {when:.2f} s",
                (when, value),
                xytext=(10 if right else -10, offset),
                textcoords="offset points",
                ha="left" if right else "right",
                va="bottom" if offset > 0 else "top",
                color=colour,
                fontsize=9,
                arrowprops={"arrowstyle": "-", "color": colour, "linewidth": 0.8},
            )
    if "status" in case.variables and str(case["status"].values) != "ok":
        ax.text(
            0.02,
            0.95,
            f"failed: {case['status'].values}",
            transform=ax.transAxes,
            va="top",
            color=MIN_COLOUR,
            fontsize=8,
            wrap=True,
        )
    ax.set_xlabel(axis_label("time", time.attrs))
    ax.set_ylabel(axis_label("clearance", clearance.attrs))
    ax.set_xlim(float(time.values[0]), duration)
    ax.margins(y=0.18)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)  # where it covers least of the curve and the notes
    set_title(ax, _case_text(case), fontsize=8)
    return ax


def plot_time_series(
    ds: xr.Dataset,
    name: str,
    sample: int | None = None,
    *,
    ax: Axes | None = None,
    label_width: int | None = None,
    **line_kwargs: Any,
) -> Axes:
    """One time series of one run against time (e.g. the panels of Fig. 7).

    Parameters
    ----------
    ds : xarray.Dataset
        :func:`recoil_uq.simulate` output with ``keep_time_series=True``.
    name : str
        A ``(sample, time)`` variable: ``clearance``, ``piston_displacement``,
        ``mud_length``, ``mud_velocity``, ``wall_friction``.
    sample : int, optional
        Position along ``sample``; needed when there are several.
    label_width : int, optional
        Wrap the y label to this many characters (for stacked panels).
    **line_kwargs
        Passed to :meth:`matplotlib.axes.Axes.plot`.
    """
    case = _one_sample(ds, sample, name)
    var = case[name]
    if var.dims != ("time",):
        raise ReportError(f"{name!r} has dims {var.dims} per sample; expected ('time',)")
    ax = new_axes(ax)
    factor, ylabel = var_label(var, width=label_width)
    line_kwargs.setdefault("color", "black")
    line_kwargs.setdefault("linewidth", 1.3)
    ax.plot(case["time"].values, var.values * factor, **line_kwargs)
    ax.set_xlabel(axis_label("time", case["time"].attrs))
    ax.set_ylabel(ylabel)
    ax.set_xlim(float(case["time"].values[0]), float(case["time"].values[-1]))
    ax.grid(True, alpha=0.3)
    return ax


def figure_mud_discharge(
    ds: xr.Dataset,
    sample: int | None = None,
    *,
    names: Sequence[str] = ("mud_velocity", "mud_length", "wall_friction"),
) -> Figure:
    """Mud discharge velocity, column length and riser-wall friction against time (Fig. 7),
    one panel each, sharing the time axis. Input as :func:`plot_time_series`."""
    case = _one_sample(ds, sample, names[0])
    fig = Figure(figsize=(7.0, 2.3 * len(names) + 0.4), layout="constrained")
    axes = fig.subplots(len(names), 1, sharex=True, squeeze=False)[:, 0]
    fig.align_ylabels(axes)
    for ax, name in zip(axes, names):
        plot_time_series(case, name, ax=ax, label_width=26)
        if ax is not axes[-1]:
            ax.set_xlabel("")
    discharge = case["discharge_time"] if "discharge_time" in case.data_vars else None
    title = _case_text(case)
    if discharge is not None and np.isfinite(float(discharge.values)):
        title += f"\nmud column empty after {float(discharge.values):.4g} s"
    set_suptitle(fig, title, fontsize=8)
    return fig
