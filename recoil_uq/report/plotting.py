"""Figures of recoil_uq results (the only module that imports matplotlib).

Two kinds of function, used the same way everywhere:

- ``plot_*(data, ..., ax=None) -> matplotlib.axes.Axes`` draws on one Axes. With ``ax=None``
  it makes a new :class:`matplotlib.figure.Figure` (not through pyplot: nothing is
  registered globally, nothing leaks between calls, any backend or none works); the figure
  is ``returned_axes.figure``. Functions with a colour scale add a colorbar beside ``ax``.
- ``figure_*(data, ...) -> matplotlib.figure.Figure`` lays out several panels, each drawn by
  a ``plot_*`` function.

Plot functions compute nothing: they draw the Datasets that the engine stores
(``simulate`` outputs, ``results.nc``, ``indices.nc``) or that :mod:`recoil_uq.curves`
prepares. Axis labels are ``long_name [units]`` from the variables' attributes; forces and
stiffnesses are shown in kN or MN and riser diameters and wall thicknesses in mm (display
only). Nothing is written to files here: :func:`figure_to_png_bytes` gives PNG bytes, which
``recoil_uq.store.save_bytes`` writes or ``recoil_uq.report`` embeds.

======================================  ===========================================  =======
function                                input                                        paper
======================================  ===========================================  =======
:func:`plot_clearance_history`          ``simulate(..., keep_time_series=True)``     Fig. 9
:func:`plot_time_series`                same (any series: ``mud_velocity``, ...)     Fig. 7
:func:`figure_mud_discharge`            same                                         Fig. 7
:func:`plot_dat_force`                  :func:`recoil_uq.curves.dat_curves`          Fig. 5
:func:`plot_dat_stiffness`              same                                         Fig. 6
:func:`figure_dat_curves`               same                                         5-6
:func:`plot_sweep_clearance`            :func:`recoil_uq.curves.sweep_time_series`   10-15
:func:`plot_sweep_extremes`             one table of ``analysis.sweep_tables``       Tab. 3
:func:`plot_morris`                     ``indices.nc`` of a Morris study
:func:`plot_sobol_indices`              ``indices.nc`` of a Sobol' study
:func:`plot_sobol_s2`                   same, second order
:func:`plot_histogram`                  ``results.nc`` (+ ``indices.nc``) of an
                                        uncertainty study
:func:`plot_cdf`                        same
:func:`plot_collision_probability`      ``indices.nc`` of uncertainty studies
:func:`plot_envelope`                   ``indices.nc`` of a grid study (or
                                        :func:`recoil_uq.curves.grid_from_results`)
======================================  ===========================================  =======
"""

from __future__ import annotations

import io
import json
import textwrap
from typing import Any, Mapping, Sequence

import numpy as np
import xarray as xr
from matplotlib import colors as mcolors
from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import MaxNLocator

from recoil_uq.model.factors import FACTORS
from recoil_uq.study import store

__all__ = ["plot_clearance_history", "plot_time_series", "figure_mud_discharge",
           "save_figure", "plot_dat_force", "plot_dat_stiffness", "figure_dat_curves",
           "plot_sweep_clearance", "plot_sweep_extremes", "plot_morris", "plot_sobol_indices",
           "plot_sobol_s2", "plot_histogram", "plot_cdf", "plot_collision_probability",
           "plot_envelope", "figure_to_png_bytes", "FIGSIZE"]

#: Size of a figure made by a ``plot_*`` function [in].
FIGSIZE = (7.0, 4.2)
#: Resolution of :func:`figure_to_png_bytes` [dots per inch].
PNG_DPI = 150

_MAX_COLOUR = "tab:blue"
_MIN_COLOUR = "tab:red"
_MARGIN_COLOUR = "0.35"
#: Variables shown in millimetres when stored in metres (engineers quote pipe sizes in mm).
_MILLIMETRE_VARIABLES = frozenset({"riser_outer_diameter", "riser_wall_thickness"})
#: Units shown with an SI prefix chosen from the magnitude of the data.
_PREFIXED_UNITS = frozenset({"N", "N/m", "Pa", "J", "W"})


# --------------------------------------------------------------------------------------------
# labels and units (display only)


def _new_axes(ax: "Axes | None", figsize=FIGSIZE) -> Axes:
    if ax is not None:
        return ax
    return Figure(figsize=figsize, layout="constrained").add_subplot()


def _unit_text(units: str) -> str:
    return "–" if units in ("1", "-", "") else units


def _sentence(text: str) -> str:
    return text[:1].upper() + text[1:]


def _display(name: str, attrs: Mapping[str, Any], values=None) -> tuple[float, str]:
    """Scale factor and unit to show a variable in (values are multiplied by the factor)."""
    units = str(attrs.get("units", ""))
    if name in _MILLIMETRE_VARIABLES and units == "m":
        return 1e3, "mm"
    if units in _PREFIXED_UNITS and values is not None:
        finite = np.abs(np.asarray(values, dtype=float))
        finite = finite[np.isfinite(finite)]
        largest = float(finite.max()) if finite.size else 0.0
        for factor, prefix in ((1e-9, "G"), (1e-6, "M"), (1e-3, "k")):
            if largest >= 1.0 / factor:
                return factor, prefix + units
    return 1.0, units


def _label(name: str, attrs: Mapping[str, Any], unit: "str | None" = None,
           width: "int | None" = None) -> str:
    """``Long name [unit]`` of a variable, wrapped to ``width`` characters when given."""
    long_name = str(attrs.get("long_name", name))
    unit = str(attrs.get("units", "")) if unit is None else unit
    text = f"{_sentence(long_name)} [{_unit_text(unit)}]"
    return textwrap.fill(text, width, break_long_words=False) if width else text


def _var_label(var: xr.DataArray, values=None, width: "int | None" = None) -> tuple[float, str]:
    factor, unit = _display(str(var.name), var.attrs, var.values if values is None else values)
    return factor, _label(str(var.name), var.attrs, unit, width)


def _factor_name(name: str) -> str:
    """Readable name of a factor or group (the factor's long name when it is one)."""
    return FACTORS[name].long_name if name in FACTORS else name


def _value_text(name: str, value: float, attrs: Mapping[str, Any]) -> str:
    factor, unit = _display(name, attrs)
    unit = _unit_text(unit)
    return f"{value * factor:.4g} {unit}" if unit != "–" else f"{value * factor:.4g}"


def _degree_ticks(axis, units: str) -> None:
    if units == "deg":
        axis.set_major_locator(MaxNLocator(nbins=9, steps=[1, 3, 4.5, 6, 9, 10]))


def _output_units(indices: xr.Dataset, variable: str, output: str) -> str:
    units = str(indices[variable].attrs.get("units", ""))
    if units == "see output_units" and "output_units" in indices.coords:
        units = str(indices["output_units"].sel(output=output).values)
    return units


def _output_long_name(indices: xr.Dataset, output: str) -> str:
    if "output_long_name" in indices.coords:
        return str(indices["output_long_name"].sel(output=output).values)
    return output


def _check_output(indices: xr.Dataset, output: str, variables: Sequence[str]) -> None:
    for name in variables:
        if name not in indices.data_vars:
            kind = indices.attrs.get("kind", "?")
            raise ValueError(f"the dataset (kind {kind!r}) has no {name!r}; "
                             f"expected the indices.nc of a study with {', '.join(variables)}")
    available = [str(o) for o in indices["output"].values]
    if output not in available:
        raise ValueError(f"output {output!r} was not analysed; available: {', '.join(available)}")


def _collision_margin(*datasets: "xr.Dataset | None") -> float:
    """The collision margin stored with the data (solver attribute or solver options) [m]."""
    for ds in datasets:
        if ds is None:
            continue
        if "collision_margin" in ds.attrs:
            return float(ds.attrs["collision_margin"])
        options = ds.attrs.get("solver_options")
        if isinstance(options, str) and options:
            options = json.loads(options)
        if isinstance(options, Mapping) and "collision_margin" in options:
            return float(options["collision_margin"])
    return 0.0


def _one_sample(ds: xr.Dataset, sample: "int | None", needs: str) -> xr.Dataset:
    if needs not in ds.data_vars:
        raise ValueError(f"the dataset has no {needs!r}: solve with keep_time_series=True "
                         "(or recoil_uq.curves.rerun for stored runs)")
    if "sample" not in ds.dims:
        return ds
    if sample is None:
        if ds.sizes["sample"] != 1:
            raise ValueError(f"the dataset holds {ds.sizes['sample']} samples; choose one with "
                             "sample=<position>")
        sample = 0
    return ds.isel(sample=int(sample))


def _case_text(case: xr.Dataset) -> str:
    """One line naming the factor values of a run."""
    parts = []
    for name in FACTORS:
        if name in case.variables and case[name].ndim == 0:
            value = float(case[name].values)
            short = {"phase_deg": "phase", "water_depth": "depth", "heave_amplitude": "heave",
                     "heave_frequency": "ω", "dat_stiffness_factor": "DAT ×",
                     "riser_outer_diameter": "OD", "riser_wall_thickness": "wall"}[name]
            if name == "dat_stiffness_factor":
                parts.append(f"DAT {value:g}K")
            else:
                parts.append(f"{short} {_value_text(name, value, case[name].attrs)}")
    return ", ".join(parts)


def _margin_line(ax: Axes, margin: float, *, vertical: bool = False, label: bool = True) -> None:
    text = f"collision margin {margin:g} m" if label else None
    line = ax.axvline if vertical else ax.axhline
    line(margin, color=_MARGIN_COLOUR, linestyle="--", linewidth=1.0, label=text, zorder=1)


# --------------------------------------------------------------------------------------------
# time series of one run (Figs. 7 and 9)


def plot_clearance_history(ds: xr.Dataset, sample: "int | None" = None, *,
                           ax: "Axes | None" = None, annotate: bool = True) -> Axes:
    """Clearance LMRP-BOP against time with its maximum and minimum marked (Fig. 9).

    Parameters
    ----------
    ds : xarray.Dataset
        Output of :func:`recoil_uq.simulate` with ``keep_time_series=True`` (or
        :func:`recoil_uq.curves.rerun`): ``clearance(sample, time)`` and the metrics
        ``max_clearance``, ``time_of_max_clearance``, ``min_clearance``,
        ``time_of_min_clearance`` (located between time steps by the solver).
    sample : int, optional
        Position along ``sample`` of the run to draw; needed when there are several.
    annotate : bool
        Write value and time beside the marked extremes.
    """
    case = _one_sample(ds, sample, "clearance")
    ax = _new_axes(ax)
    clearance = case["clearance"]
    time = case["time"]
    ax.plot(time.values, clearance.values, color="black", linewidth=1.4, label="clearance")
    ax.axhline(0.0, color="0.6", linewidth=0.8, zorder=0)
    margin = _collision_margin(ds)
    if margin != 0.0:
        _margin_line(ax, margin)
    duration = float(time.values[-1]) if time.size else 1.0
    for kind, colour, marker, offset in (("max", _MAX_COLOUR, "^", 12),
                                         ("min", _MIN_COLOUR, "v", -12)):
        name = f"{kind}_clearance"
        if name not in case.data_vars:
            continue
        value = float(case[name].values)
        when = float(case[f"time_of_{name}"].values)
        if not (np.isfinite(value) and np.isfinite(when)):
            continue
        ax.plot([when], [value], marker=marker, color=colour, markersize=9, linestyle="none",
                label=f"{'maximum' if kind == 'max' else 'minimum'} {value:.3f} m at {when:.2f} s")
        if annotate:
            right = when < 0.7 * duration
            ax.annotate(f"{kind} {value:.3f} m\nat t = {when:.2f} s", (when, value),
                        xytext=(10 if right else -10, offset), textcoords="offset points",
                        ha="left" if right else "right", va="bottom" if offset > 0 else "top",
                        color=colour, fontsize=9,
                        arrowprops={"arrowstyle": "-", "color": colour, "linewidth": 0.8})
    if "status" in case.variables and str(case["status"].values) != "ok":
        ax.text(0.02, 0.95, f"failed: {case['status'].values}", transform=ax.transAxes,
                va="top", color=_MIN_COLOUR, fontsize=8, wrap=True)
    ax.set_xlabel(_label("time", time.attrs))
    ax.set_ylabel(_label("clearance", clearance.attrs))
    ax.set_xlim(float(time.values[0]), duration)
    ax.margins(y=0.18)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    ax.set_title(_case_text(case), fontsize=8)
    return ax


def plot_time_series(ds: xr.Dataset, name: str, sample: "int | None" = None, *,
                     ax: "Axes | None" = None, label_width: "int | None" = None,
                     **line_kwargs: Any) -> Axes:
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
        raise ValueError(f"{name!r} has dims {var.dims} per sample; expected ('time',)")
    ax = _new_axes(ax)
    factor, ylabel = _var_label(var, width=label_width)
    line_kwargs.setdefault("color", "black")
    line_kwargs.setdefault("linewidth", 1.3)
    ax.plot(case["time"].values, var.values * factor, **line_kwargs)
    ax.set_xlabel(_label("time", case["time"].attrs))
    ax.set_ylabel(ylabel)
    ax.set_xlim(float(case["time"].values[0]), float(case["time"].values[-1]))
    ax.grid(True, alpha=0.3)
    return ax


def figure_mud_discharge(ds: xr.Dataset, sample: "int | None" = None, *,
                         names: Sequence[str] = ("mud_velocity", "mud_length", "wall_friction")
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
    fig.suptitle(title, fontsize=8)
    return fig


# --------------------------------------------------------------------------------------------
# DAT tensioner (Figs. 5 and 6)


def plot_dat_force(curves: xr.Dataset, *, ax: "Axes | None" = None) -> Axes:
    """DAT tension force against piston displacement (Fig. 5).

    ``curves`` is :func:`recoil_uq.curves.dat_curves`: ``dat_force(piston_displacement)``
    and the scalar ``static_tension`` (marked at xp = 0).
    """
    ax = _new_axes(ax)
    force = curves["dat_force"]
    xp = curves["piston_displacement"]
    factor, unit = _display("dat_force", force.attrs, force.values)
    ylabel = _label("dat_force", force.attrs, unit, width=36)
    ax.plot(xp.values, force.values * factor, color="black", linewidth=1.5,
            label="Eq. (3)")
    if "static_tension" in curves.data_vars:
        value = float(curves["static_tension"].values)
        ax.plot([0.0], [value * factor], "o", color=_MAX_COLOUR,
                label=f"xp = 0: {value * factor:.4g} {unit}")
    ax.set_xlabel(_label("piston_displacement", xp.attrs))
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    return ax


def plot_dat_stiffness(curves: xr.Dataset, *, ax: "Axes | None" = None) -> Axes:
    """DAT stiffness against piston displacement (Fig. 6), with the linear model's ``Kt``.

    ``curves`` is :func:`recoil_uq.curves.dat_curves`: ``dat_stiffness(piston_displacement)``
    and the scalar ``linear_stiffness`` (a dashed line over ``|xp| <= Sp``).
    """
    ax = _new_axes(ax)
    stiffness = curves["dat_stiffness"]
    xp = curves["piston_displacement"]
    values = stiffness.values
    if "linear_stiffness" in curves.data_vars:
        values = np.append(values, float(curves["linear_stiffness"].values))
    factor, unit = _display("dat_stiffness", stiffness.attrs, values)
    ylabel = _label("dat_stiffness", stiffness.attrs, unit, width=36)
    ax.plot(xp.values, stiffness.values * factor, color="black", linewidth=1.5, label="Eq. (4)")
    if "linear_stiffness" in curves.data_vars:
        kt = float(curves["linear_stiffness"].values) * factor
        sp = float(curves.attrs.get("stiffness_piston_range", np.nanmax(np.abs(xp.values))))
        ax.plot([-sp, sp], [kt, kt], linestyle="--", color=_MIN_COLOUR,
                label=f"linear model Kt = {kt:.4g} {unit}\n(largest over |xp| ≤ {sp:g} m)")
    ax.set_xlabel(_label("piston_displacement", xp.attrs))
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


# --------------------------------------------------------------------------------------------
# Section 4.4 sweeps (Figs. 10-15, Table 3)


def plot_sweep_clearance(series: xr.Dataset, factor: "str | None" = None, *,
                         ax: "Axes | None" = None, mark_extremes: bool = True,
                         cmap: str = "viridis") -> Axes:
    """The family of clearance curves of one sweep (Figs. 10-15), one curve per value.

    Parameters
    ----------
    series : xarray.Dataset
        :func:`recoil_uq.curves.sweep_time_series` (or any ``simulate`` output with
        ``keep_time_series=True`` whose samples differ in one factor):
        ``clearance(sample, time)``, the factor coordinates and the clearance metrics.
    factor : str, optional
        The factor that tells the curves apart; default ``series.attrs["swept_factor"]``.
    mark_extremes : bool
        Mark each curve's maximum (▲) and minimum (▼) at the times the solver located.
    """
    if "clearance" not in series.data_vars:
        raise ValueError("the dataset has no 'clearance': solve with keep_time_series=True "
                         "(recoil_uq.curves.sweep_time_series)")
    factor = factor or series.attrs.get("swept_factor")
    if factor is None or factor not in series.variables:
        raise ValueError("name the swept factor: factor=<factor name> (the dataset has no "
                         "'swept_factor' attribute)")
    ax = _new_axes(ax, figsize=(8.0, 4.4))
    values = np.asarray(series[factor].values, dtype=float)
    order = np.argsort(values, kind="stable")
    palette = colormaps[cmap]
    n = len(order)
    time = series["time"].values
    for rank, i in enumerate(order):
        colour = palette(0.9 * rank / max(n - 1, 1))
        run = series.isel(sample=int(i))
        ax.plot(time, run["clearance"].values, color=colour, linewidth=1.3,
                label=_value_text(factor, values[i], series[factor].attrs))
        if mark_extremes:
            for kind, marker in (("max", "^"), ("min", "v")):
                name = f"{kind}_clearance"
                if name in run.data_vars:
                    ax.plot([float(run[f"time_of_{name}"].values)], [float(run[name].values)],
                            marker=marker, color=colour, markersize=6, linestyle="none",
                            markeredgecolor="black", markeredgewidth=0.5, clip_on=False,
                            zorder=3)
    ax.axhline(0.0, color="0.6", linewidth=0.8, zorder=0)
    margin = _collision_margin(series)
    if margin != 0.0:
        _margin_line(ax, margin, label=False)
    ax.set_xlabel(_label("time", series["time"].attrs))
    ax.set_ylabel(_label("clearance", series["clearance"].attrs))
    ax.set_xlim(float(time[0]), float(time[-1]))
    ax.grid(True, alpha=0.3)
    ax.legend(title=_sentence(_factor_name(factor)), fontsize=8, title_fontsize=8,
              loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    title = series.attrs.get("sweep", _factor_name(factor))
    ax.set_title(f"Sweep: {title}" + (" (▲ maximum, ▼ minimum)" if mark_extremes else ""),
                 fontsize=9)
    return ax


def plot_sweep_extremes(table: xr.Dataset,
                        outputs: Sequence[str] = ("max_clearance", "min_clearance"), *,
                        ax: "Axes | None" = None, reference: "xr.Dataset | None" = None) -> Axes:
    """Clearance extremes (or other outputs of the same unit) against the swept value.

    Parameters
    ----------
    table : xarray.Dataset
        One table of :func:`recoil_uq.analysis.sweep_tables` (of a sweep study's
        ``indices.nc``): one dimension, the swept factor, with the outputs along it.
    outputs : sequence of str
        Outputs to draw, one line each; they should share a unit.
    reference : xarray.Dataset, optional
        Published values (e.g. Table 3 of the paper) with the same output names along the
        same factor; drawn as open markers, named by ``reference.attrs["source"]``.
    """
    if len(table.dims) != 1 or "sample" in table.dims:
        raise ValueError("expected one sweep table, with the swept factor as its only "
                         f"dimension, got dims {tuple(table.dims)}; use "
                         "recoil_uq.analysis.sweep_tables(indices)[name]")
    (factor,) = table.dims
    for name in outputs:
        if name not in table.data_vars:
            raise ValueError(f"output {name!r} is not in the sweep table; available: "
                             f"{', '.join(map(str, table.data_vars))}")
    ax = _new_axes(ax)
    scale, xunit = _display(factor, table[factor].attrs)
    x = np.asarray(table[factor].values, dtype=float) * scale
    styles = {"max_clearance": (_MAX_COLOUR, "^"), "min_clearance": (_MIN_COLOUR, "v")}
    units = []
    for k, name in enumerate(outputs):
        var = table[name]
        colour, marker = styles.get(name, (f"C{k + 2}", "o"))
        ax.plot(x, var.values, marker=marker, color=colour, linewidth=1.3,
                label=_sentence(str(var.attrs.get("long_name", name))))
        units.append(str(var.attrs.get("units", "")))
        if reference is not None and name in reference.data_vars:
            ref = reference[name]
            rx = np.asarray(ref[factor].values, dtype=float) * scale
            ax.plot(rx, ref.values, marker=marker, color=colour, linestyle="none",
                    markerfacecolor="none", markersize=8,
                    label=f"{_sentence(str(var.attrs.get('long_name', name)))}, "
                          f"{reference.attrs.get('source', 'reference')}")
    if "min_clearance" in outputs:
        ax.axhline(0.0, color="0.6", linewidth=0.8, zorder=0)
        margin = _collision_margin(table)
        if margin != 0.0:
            _margin_line(ax, margin)
    ax.set_xlabel(_label(factor, table[factor].attrs, xunit))
    _degree_ticks(ax.xaxis, xunit)
    common = _common_suffix([str(table[n].attrs.get("long_name", n)) for n in outputs])
    unit = units[0] if len(set(units)) == 1 else "see legend"
    ax.set_ylabel(f"{_sentence(common or 'value')} [{_unit_text(unit)}]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"Sweep: {table.attrs.get('sweep', _factor_name(factor))}", fontsize=9)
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


# --------------------------------------------------------------------------------------------
# sensitivity indices


def plot_morris(indices: xr.Dataset, output: str, *, ax: "Axes | None" = None) -> Axes:
    """Morris screening: sigma against mu* for one output, each factor labelled.

    ``indices`` is the ``indices.nc`` of a Morris study (``mu_star``, ``mu_star_conf``,
    ``sigma`` over ``factor`` x ``output``). Horizontal bars are the bootstrap interval of
    mu*. Groups of several factors have no sigma (SALib): they are drawn as open markers on
    the mu* axis. The dotted line sigma = mu* separates mostly linear, additive effects
    (below) from non-linear or interacting ones (above).
    """
    _check_output(indices, output, ("mu_star", "sigma"))
    ax = _new_axes(ax)
    part = indices.sel(output=output)
    mu_star = np.asarray(part["mu_star"].values, dtype=float)
    sigma = np.asarray(part["sigma"].values, dtype=float)
    conf = (np.asarray(part["mu_star_conf"].values, dtype=float)
            if "mu_star_conf" in part.data_vars else np.zeros_like(mu_star))
    unit = _unit_text(_output_units(indices, "mu_star", output))
    names = [str(f) for f in part["factor"].values]
    has_sigma = np.isfinite(sigma)
    ax.errorbar(mu_star[has_sigma], sigma[has_sigma], xerr=conf[has_sigma], fmt="o",
                color=_MAX_COLOUR, ecolor="0.5", capsize=3, label="factor")
    if (~has_sigma).any():
        ax.errorbar(mu_star[~has_sigma], np.zeros((~has_sigma).sum()), xerr=conf[~has_sigma],
                    fmt="s", markerfacecolor="none", color=_MIN_COLOUR, ecolor="0.5",
                    capsize=3, label="group (σ not defined)")
    for name, x, y, has in zip(names, mu_star, sigma, has_sigma):
        if np.isfinite(x):
            ax.annotate(_factor_name(name), (x, y if has else 0.0), xytext=(5, 5),
                        textcoords="offset points", fontsize=8)
    finite = np.concatenate([mu_star[np.isfinite(mu_star)] + conf[np.isfinite(mu_star)],
                             sigma[has_sigma]])
    top = float(finite.max()) if finite.size and finite.max() > 0 else 1.0
    ax.plot([0.0, 1.15 * top], [0.0, 1.15 * top], ":", color="0.5", linewidth=1.0,
            label="σ = μ*")
    ax.set_xlim(0.0, 1.25 * top)
    ax.set_ylim(-0.05 * top, 1.25 * top)
    ax.set_xlabel(f"Mean absolute elementary effect μ* [{unit}]")
    ax.set_ylabel(f"Standard deviation of the elementary effects σ [{unit}]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    ax.set_title(f"Morris screening: {_output_long_name(indices, output)}", fontsize=9)
    return ax


def plot_sobol_indices(indices: xr.Dataset, output: str, *, ax: "Axes | None" = None) -> Axes:
    """First-order and total Sobol' indices of one output as bars with confidence intervals.

    ``indices`` is the ``indices.nc`` of a Sobol' study (``S1, S1_conf, ST, ST_conf`` over
    ``factor`` x ``output``); error bars are the ``*_conf`` half-widths (bootstrap, at the
    study's ``conf_level``). Factors in the order of the study.
    """
    _check_output(indices, output, ("S1", "ST"))
    names = [str(f) for f in indices["factor"].values]
    ax = _new_axes(ax, figsize=(7.0, 1.2 + 0.55 * len(names)))
    part = indices.sel(output=output)
    y = np.arange(len(names))
    height = 0.38
    for offset, key, colour in ((-height / 2, "S1", _MAX_COLOUR), (height / 2, "ST", "tab:orange")):
        values = np.asarray(part[key].values, dtype=float)
        conf = (np.asarray(part[f"{key}_conf"].values, dtype=float)
                if f"{key}_conf" in part.data_vars else None)
        ax.barh(y + offset, values, height, xerr=conf, color=colour, ecolor="0.25",
                capsize=3, label=f"{key}: {part[key].attrs.get('long_name', key)}")
    ax.set_yticks(y, [_factor_name(n) for n in names])
    ax.invert_yaxis()
    ax.axvline(0.0, color="0.4", linewidth=0.8)
    level = indices.attrs.get("conf_level")
    interval = f", bars ± {float(level):.0%} interval" if level is not None else ""
    ax.set_xlabel(f"Sobol' index [{_unit_text(str(part['S1'].attrs.get('units', '1')))}]"
                  f"{interval}")
    ax.grid(True, axis="x", alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    n = indices.attrs.get("n_base_samples")
    ax.set_title(f"Sobol' indices: {_output_long_name(indices, output)}"
                 + (f" (N = {n})" if n is not None else ""), fontsize=9)
    return ax


def plot_sobol_s2(indices: xr.Dataset, output: str, *, ax: "Axes | None" = None,
                  annotate: bool = True) -> Axes:
    """Second-order Sobol' indices of one output as a heat map (diagonal blank).

    ``indices`` is the ``indices.nc`` of a second-order Sobol' study (``S2, S2_conf`` over
    ``factor`` x ``factor_j`` x ``output``). Cells show S2 ± its confidence half-width; the
    colour scale is symmetric about 0 (small negative values are estimation noise).
    """
    _check_output(indices, output, ("S2",))
    part = indices.sel(output=output)
    names = [str(f) for f in part["factor"].values]
    ax = _new_axes(ax, figsize=(3.4 + 1.1 * len(names), 2.2 + 0.9 * len(names)))
    s2 = np.asarray(part["S2"].transpose("factor", "factor_j").values, dtype=float)
    conf = (np.asarray(part["S2_conf"].transpose("factor", "factor_j").values, dtype=float)
            if "S2_conf" in part.data_vars else np.full_like(s2, np.nan))
    finite = np.abs(s2[np.isfinite(s2)])
    limit = max(float(finite.max()) if finite.size else 0.0, 0.05)
    image = ax.imshow(np.ma.masked_invalid(s2), cmap="RdBu_r", vmin=-limit, vmax=limit)
    labels = [_factor_name(n) for n in names]
    ax.set_xticks(np.arange(len(names)), labels, rotation=30, ha="right")
    ax.set_yticks(np.arange(len(names)), labels)
    if annotate:
        for i in range(len(names)):
            for j in range(len(names)):
                if np.isfinite(s2[i, j]):
                    text = f"{s2[i, j]:.2f}"
                    if np.isfinite(conf[i, j]):
                        text += f"\n±{conf[i, j]:.2f}"
                    dark = abs(s2[i, j]) > 0.6 * limit
                    ax.text(j, i, text, ha="center", va="center", fontsize=8,
                            color="white" if dark else "black")
    unit = _unit_text(str(part["S2"].attrs.get("units", "1")))
    ax.figure.colorbar(image, ax=ax, label=f"Second-order Sobol' index S2 [{unit}]",
                       shrink=0.85)
    ax.set_title(f"Second-order Sobol' indices\n{_output_long_name(indices, output)}",
                 fontsize=9)
    return ax


# --------------------------------------------------------------------------------------------
# uncertainty


def _run_values(results: xr.Dataset, output: str) -> tuple[np.ndarray, int]:
    """Values of ``output`` of the successful runs, and how many runs were left out."""
    if output not in results.data_vars or results[output].dims != ("sample",):
        raise ValueError(f"{output!r} is not a per-run output of the results; available: "
                         + ", ".join(n for n, v in results.data_vars.items()
                                     if v.dims == ("sample",)))
    values = np.asarray(results[output].values, dtype=float)
    ok = np.isfinite(values)
    if "status" in results.variables:
        ok &= np.asarray(results["status"].values).astype(str) == "ok"
    if ok.sum() == 0:
        raise ValueError(f"no successful run has a finite {output!r}")
    return values[ok], int((~ok).sum())


def _statistics_for(statistics: "xr.Dataset | None", output: str) -> "xr.Dataset | None":
    if statistics is None or "output" not in statistics.dims:
        return None
    if output not in [str(o) for o in statistics["output"].values]:
        return None
    return statistics.sel(output=output)


def _runs_text(n: int, left_out: int) -> str:
    return f"{n} runs" + (f" ({left_out} failed, left out)" if left_out else "")


def plot_histogram(results: xr.Dataset, output: str = "min_clearance", *,
                   statistics: "xr.Dataset | None" = None, ax: "Axes | None" = None,
                   bins: "int | str" = "auto") -> Axes:
    """Histogram of one output over the runs of an uncertainty study.

    Parameters
    ----------
    results : xarray.Dataset
        ``results.nc`` of the study (failed runs are left out and counted in the title).
    output : str
        A per-run output, e.g. ``min_clearance``.
    statistics : xarray.Dataset, optional
        The study's ``indices.nc``: marks the mean and the quantiles of ``output``.
    bins
        Passed to :meth:`matplotlib.axes.Axes.hist`.

    For ``min_clearance`` the collision margin of the study is drawn as a dashed line.
    """
    values, left_out = _run_values(results, output)
    var = results[output]
    ax = _new_axes(ax)
    scale, xlabel = _var_label(var, values)
    ax.hist(values * scale, bins=bins, color="tab:blue", alpha=0.75, edgecolor="white")
    stats = _statistics_for(statistics, output)
    if stats is not None:
        ax.axvline(float(stats["mean"].values) * scale, color="black", linewidth=1.5,
                   label=f"mean {float(stats['mean'].values) * scale:.3g}")
        if "quantiles" in stats.data_vars:
            for q, value in zip(stats["quantile"].values, stats["quantiles"].values):
                ax.axvline(float(value) * scale, color="black", linestyle=":", linewidth=1.0)
            qs = ", ".join(f"{float(q):g}" for q in stats["quantile"].values)
            ax.plot([], [], color="black", linestyle=":", label=f"quantiles {qs}")
    if output == "min_clearance":
        _margin_line(ax, _collision_margin(statistics, results) * scale, vertical=True)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("Number of runs [–]")
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax.grid(True, alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    ax.set_title(f"{_sentence(str(var.attrs.get('long_name', output)))}: "
                 f"{_runs_text(values.size, left_out)}", fontsize=9)
    return ax


def plot_cdf(results: xr.Dataset, output: str = "min_clearance", *,
             statistics: "xr.Dataset | None" = None, ax: "Axes | None" = None) -> Axes:
    """Empirical cumulative distribution of one output over the runs of an uncertainty study.

    Input as :func:`plot_histogram`. With ``statistics`` the quantiles are marked, and for
    ``min_clearance`` P(collision) with its Wilson interval is drawn at the collision margin
    (where the CDF gives the probability of a clearance below the margin).
    """
    values, left_out = _run_values(results, output)
    var = results[output]
    ax = _new_axes(ax)
    scale, xlabel = _var_label(var, values)
    ax.ecdf(values * scale, color="tab:blue", linewidth=1.5, label="empirical CDF")
    stats = _statistics_for(statistics, output)
    if stats is not None and "quantiles" in stats.data_vars:
        ax.plot(np.asarray(stats["quantiles"].values, dtype=float) * scale,
                np.asarray(stats["quantile"].values, dtype=float), "o", color="black",
                markersize=4, label="quantiles")
    if output == "min_clearance":
        margin = _collision_margin(statistics, results)
        _margin_line(ax, margin * scale, vertical=True)
        if statistics is not None and "collision_probability" in statistics.data_vars:
            p = float(statistics["collision_probability"].values)
            low = float(statistics["collision_probability_low"].values)
            high = float(statistics["collision_probability_high"].values)
            ax.errorbar([margin * scale], [p], yerr=[[p - low], [high - p]], fmt="D",
                        color=_MIN_COLOUR, capsize=4,
                        label=f"P(collision) = {p:.3g} [{low:.3g}, {high:.3g}]")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("Cumulative probability [–]")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    ax.set_title(f"{_sentence(str(var.attrs.get('long_name', output)))}: "
                 f"{_runs_text(values.size, left_out)}", fontsize=9)
    return ax


def plot_collision_probability(statistics: "xr.Dataset | Mapping[str, xr.Dataset]", *,
                               ax: "Axes | None" = None) -> Axes:
    """P(collision) with its Wilson score interval, for one study or several side by side.

    ``statistics`` is the ``indices.nc`` of an uncertainty study (``collision_probability``,
    ``collision_probability_low`` / ``_high``, ``n_collisions``, attribute
    ``collision_margin``), or a mapping from a label to such datasets (one row each, in the
    mapping's order). Rows name their collision margin when the studies' margins differ.
    """
    studies = ({str(statistics.attrs.get("study_name", "study")): statistics}
               if isinstance(statistics, xr.Dataset) else dict(statistics))
    if not studies:
        raise ValueError("give at least one uncertainty analysis")
    for label, ds in studies.items():
        if "collision_probability" not in ds.data_vars:
            raise ValueError(f"{label}: no collision_probability (not the indices.nc of an "
                             "uncertainty study with min_clearance)")
    margins = {label: _collision_margin(ds) for label, ds in studies.items()}
    same_margin = len(set(margins.values())) == 1
    ax = _new_axes(ax, figsize=(7.0, 1.6 + 0.65 * len(studies)))
    highs = []
    for row, (label, ds) in enumerate(studies.items()):
        p = float(ds["collision_probability"].values)
        low = float(ds["collision_probability_low"].values)
        high = float(ds["collision_probability_high"].values)
        highs.append(high)
        ax.errorbar([p], [row], xerr=[[p - low], [high - p]], fmt="o", color=_MIN_COLOUR,
                    ecolor=_MIN_COLOUR, capsize=5, markersize=7)
        k = int(ds["n_collisions"].values) if "n_collisions" in ds.data_vars else None
        n = ds.attrs.get("n_used")
        counts = f"{k}/{n} runs; " if k is not None and n is not None else ""
        level = ds.attrs.get("conf_level")
        level = f"{float(level):.0%} " if level is not None else ""
        ax.annotate(f"P = {p:.3g} ({counts}{level}Wilson [{low:.3g}, {high:.3g}])", (p, row),
                    xytext=(0, 10), textcoords="offset points", fontsize=8,
                    ha="right" if p > 0.6 else ("left" if p < 0.2 else "center"))
    labels = list(studies) if same_margin else [f"{label}\n(margin {margins[label]:g} m)"
                                                  for label in studies]
    ax.set_yticks(np.arange(len(studies)), labels)
    ax.set_ylim(len(studies) - 0.4, -0.7)
    right = 1.0 if max(highs) > 0.5 else min(1.0, 1.3 * max(highs) + 1e-3)
    ax.set_xlim(-0.02 * right, right * 1.02)
    if same_margin:
        first = next(iter(studies.values()))
        ax.set_xlabel(_label("collision_probability", first["collision_probability"].attrs))
    else:
        ax.set_xlabel("Probability of collision P(min_clearance < margin) [–]")
    ax.grid(True, axis="x", alpha=0.3)
    return ax


# --------------------------------------------------------------------------------------------
# operability envelope


def _cell_edges(centres: np.ndarray) -> np.ndarray:
    """Edges of the cells around sorted centres (midpoints; half a spacing beyond the ends),
    as ``pcolormesh(shading="nearest")`` draws them."""
    if centres.size == 1:
        return np.array([centres[0] - 0.5, centres[0] + 0.5])
    mid = 0.5 * (centres[1:] + centres[:-1])
    return np.concatenate([[2 * centres[0] - mid[0]], mid, [2 * centres[-1] - mid[-1]]])


def _region_outline(inside: np.ndarray, x_edges: np.ndarray, y_edges: np.ndarray) -> list:
    """Segments of the cell edges between cells inside and outside a region (``inside`` is
    (ny, nx)), and of the outer border where the region touches it."""
    padded = np.pad(inside, 1, constant_values=False)
    segments = []
    for j in range(inside.shape[0]):          # vertical edges: between columns i-1 and i
        for i in range(inside.shape[1] + 1):
            if padded[j + 1, i] != padded[j + 1, i + 1]:
                segments.append([(x_edges[i], y_edges[j]), (x_edges[i], y_edges[j + 1])])
    for j in range(inside.shape[0] + 1):      # horizontal edges: between rows j-1 and j
        for i in range(inside.shape[1]):
            if padded[j, i + 1] != padded[j + 1, i + 1]:
                segments.append([(x_edges[i], y_edges[j]), (x_edges[i + 1], y_edges[j])])
    return segments


def plot_envelope(grid: xr.Dataset, output: str = "min_clearance", *,
                  ax: "Axes | None" = None, margin: "float | None" = None,
                  x: "str | None" = None, y: "str | None" = None,
                  cmap: "str | None" = None) -> Axes:
    """An output over a two-factor grid (phase x heave amplitude), safe region outlined.

    Parameters
    ----------
    grid : xarray.Dataset
        The ``indices.nc`` of a grid study (or :func:`recoil_uq.curves.grid_from_results`
        of its ``results.nc``): two dimensions, the grid factors, with ``output`` and
        ``min_clearance`` laid out on them.
    output : str
        The colour field; each cell is one run (``pcolormesh``, no interpolation).
    margin : float, optional
        Collision margin [m]; default the one the study's solver used. The safe region, the
        runs without collision (``min_clearance >= margin``, the complement of the solver's
        ``collision``), is outlined in black along the cell edges.
    x, y : str, optional
        Grid dimensions on the horizontal and vertical axes; default the first and second.
    cmap : str, optional
        Default for ``min_clearance``: red-blue centred on the margin when some runs stay
        above it, else yellow (at the margin) to dark red; viridis for other outputs.
    Failed runs (NaN) are blank cells marked with x.
    """
    if output not in grid.data_vars:
        raise ValueError(f"{output!r} is not in the grid; available: "
                         f"{', '.join(map(str, grid.data_vars))}")
    var = grid[output]
    if var.ndim != 2:
        raise ValueError(f"{output!r} has dims {var.dims}: the envelope needs exactly two grid "
                         "factors (select the others first, e.g. grid.sel(water_depth=3000))")
    x = x or var.dims[0]
    y = y or next(d for d in var.dims if d != x)
    grid = grid.sortby([x, y])
    var = grid[output]
    margin = _collision_margin(grid) if margin is None else float(margin)
    ax = _new_axes(ax)
    xscale, xunit = _display(x, grid[x].attrs)
    yscale, yunit = _display(y, grid[y].attrs)
    xs = np.asarray(grid[x].values, dtype=float) * xscale
    ys = np.asarray(grid[y].values, dtype=float) * yscale
    z = np.asarray(var.transpose(y, x).values, dtype=float)
    finite = z[np.isfinite(z)]
    norm = None
    if cmap is None:
        cmap = "viridis"
        if output == "min_clearance" and finite.size:
            low, high = float(finite.min()), float(finite.max())
            spread = max(high - low, 1e-6)
            if high - margin > 0.05 * spread and margin - low > 0.05 * spread:
                cmap = "RdBu"
                norm = mcolors.TwoSlopeNorm(vcenter=margin, vmin=low, vmax=high)
            elif margin - low > 0.05 * spread:      # nothing clearly above the margin
                cmap = "YlOrRd_r"
                norm = mcolors.Normalize(vmin=low, vmax=max(high, margin))
    x_edges, y_edges = _cell_edges(xs), _cell_edges(ys)
    mesh = ax.pcolormesh(x_edges, y_edges, np.ma.masked_invalid(z), cmap=cmap, norm=norm,
                         edgecolors="face", linewidth=0.0)
    ax.figure.colorbar(mesh, ax=ax, label=_label(output, var.attrs, width=34))
    handles = []
    if "min_clearance" in grid.data_vars:
        clearance = np.asarray(grid["min_clearance"].transpose(y, x).values, dtype=float)
        safe = np.isfinite(clearance) & (clearance >= margin)
        segments = _region_outline(safe, x_edges, y_edges)
        if segments:
            ax.add_collection(LineCollection(segments, colors="black", linewidths=2.2,
                                             capstyle="projecting"))
        handles.append(Line2D([], [], color="black", linewidth=2.2,
                              label=f"safe: min clearance ≥ {margin:g} m "
                                    f"({int(safe.sum())} of {safe.size} runs)"))
    failed = ~np.isfinite(z)
    if failed.any():
        fx, fy = np.meshgrid(xs, ys)
        ax.plot(fx[failed], fy[failed], "kx", markersize=6, linestyle="none")
        handles.append(Line2D([], [], color="black", marker="x", linestyle="none",
                              label="failed run"))
    ax.set_xlim(x_edges[0], x_edges[-1])
    ax.set_ylim(y_edges[0], y_edges[-1])
    ax.set_xlabel(_label(x, grid[x].attrs, xunit))
    ax.set_ylabel(_label(y, grid[y].attrs, yunit))
    _degree_ticks(ax.xaxis, xunit)
    _degree_ticks(ax.yaxis, yunit)
    if handles:
        ax.legend(handles=handles, fontsize=8, loc="lower center", bbox_to_anchor=(0.5, 1.0),
                  frameon=False, ncols=len(handles))
    ax.set_title(f"Operability envelope: {var.attrs.get('long_name', output)}", fontsize=9,
                 pad=22 if handles else None)
    return ax


# --------------------------------------------------------------------------------------------
# output


def save_figure(figure: "Figure | Axes", path, *, dpi: int = PNG_DPI):
    """Write the figure (or the figure of an Axes) to ``path`` as PNG, atomically; the path."""
    return store.save_bytes(figure_to_png_bytes(figure, dpi=dpi), path)


def figure_to_png_bytes(figure: "Figure | Axes", *, dpi: int = PNG_DPI) -> bytes:
    """The figure (or the figure of an Axes) as PNG bytes, for ``store.save_bytes`` or for
    embedding (base64) in an HTML report."""
    fig = figure.figure if isinstance(figure, Axes) else figure
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi)
    return buffer.getvalue()
