"""The DAT tensioner curves: force (Fig. 5) and stiffness (Fig. 6) against piston
displacement."""

from __future__ import annotations

import numpy as np
import xarray as xr
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from recoil_uq.report.figures.common import (
    MAX_COLOUR,
    MIN_COLOUR,
    axis_label,
    display_unit,
    new_axes,
)

__all__ = ["plot_dat_force", "plot_dat_stiffness", "figure_dat_curves"]


def plot_dat_force(curves: xr.Dataset, *, ax: Axes | None = None) -> Axes:
    """DAT tension force against piston displacement (Fig. 5).

    ``curves`` is :func:`recoil_uq.model.dat_curves.dat_curves`:
    ``dat_force(piston_displacement)`` and the scalar ``static_tension`` (marked at xp = 0).
    """
    ax = new_axes(ax)
    force = curves["dat_force"]
    xp = curves["piston_displacement"]
    factor, unit = display_unit("dat_force", force.attrs, force.values)
    ylabel = axis_label("dat_force", force.attrs, unit, width=36)
    ax.plot(xp.values, force.values * factor, color="black", linewidth=1.5, label="Eq. (3)")
    if "static_tension" in curves.data_vars:
        value = float(curves["static_tension"].values)
        ax.plot(
            [0.0],
            [value * factor],
            "o",
            color=MAX_COLOUR,
            label=f"xp = 0: {value * factor:.4g} {unit}",
        )
    ax.set_xlabel(axis_label("piston_displacement", xp.attrs))
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    return ax


def plot_dat_stiffness(curves: xr.Dataset, *, ax: Axes | None = None) -> Axes:
    """DAT stiffness against piston displacement (Fig. 6), with the linear model's ``Kt``.

    ``curves`` is :func:`recoil_uq.model.dat_curves.dat_curves`:
    ``dat_stiffness(piston_displacement)`` and the scalar ``linear_stiffness`` (a dashed line
    over ``|xp| <= Sp``).
    """
    ax = new_axes(ax)
    stiffness = curves["dat_stiffness"]
    xp = curves["piston_displacement"]
    values = stiffness.values
    if "linear_stiffness" in curves.data_vars:
        values = np.append(values, float(curves["linear_stiffness"].values))
    factor, unit = display_unit("dat_stiffness", stiffness.attrs, values)
    ylabel = axis_label("dat_stiffness", stiffness.attrs, unit, width=36)
    ax.plot(xp.values, stiffness.values * factor, color="black", linewidth=1.5, label="Eq. (4)")
    if "linear_stiffness" in curves.data_vars:
        kt = float(curves["linear_stiffness"].values) * factor
        sp = float(curves.attrs.get("stiffness_piston_range", np.nanmax(np.abs(xp.values))))
        ax.plot(
            [-sp, sp],
            [kt, kt],
            linestyle="--",
            color=MIN_COLOUR,
            label=f"linear model Kt = {kt:.4g} {unit}\n(largest over |xp| ≤ {sp:g} m)",
        )
    ax.set_xlabel(axis_label("piston_displacement", xp.attrs))
    ax.set_ylabel(ylabel)
    ax.margins(y=0.1)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="center right")
    return ax


def figure_dat_curves(curves: xr.Dataset) -> Figure:
    """Figs. 5 and 6 side by side (:func:`plot_dat_force`, :func:`plot_dat_stiffness`)."""
    fig = Figure(figsize=(11.0, 4.0), layout="constrained")
    left, right = fig.subplots(1, 2)
    plot_dat_force(curves, ax=left)
    plot_dat_stiffness(curves, ax=right)
    return fig
