"""The worst-case time history of one run (model-spec-rig R7): seven panels sharing time.

:func:`plot_time_history` draws what :func:`recoil_uq.simulate` stores with
``keep_time_series=True`` for one sample of the force-balance formulation: heave, stroke,
tensioner force, valve and tensioner mode, LMRP clearance, velocities and effective tension.
Every panel shares the time axis ``[0, duration]``; the recoil window ``[0, T_r]`` is shaded;
what follows the first stroke-limit arrival ``t_arr`` (``time_of_stroke_out``) is drawn
faded, since it is E4.4's unlimited continuation and not a result (R4.3).

The figure computes nothing: every curve is a stored series, every line a stored output,
option or parameter. Display conversions only: forces in MN (or kN) with kips where a rig
quotes them, the per-unit force as the stored force over the stored number of active units,
the valve coefficient over the stored ``c_res``, the opening ``(d_o/d_full)²`` (R1.4), the
heave period ``2π/ω`` and, for a lock, its arming time ``t_e = t_c + t_r + ars_end_delay``
(R3.3) from the stored closure start, ramp time and end delay. A curve is split at ``t_arr``
for the fading, the point at ``t_arr`` being the straight line between the two output points
around it (the line matplotlib draws anyway).

A variable or attribute that a run does not carry (a paper-formulation run, an
engineering-formulation run from before the rig step, ``ars_end_state="none"``) leaves its
line out; a panel without its series says "not in this run".
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import xarray as xr
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from recoil_uq.errors import ReportError
from recoil_uq.model.factors import FACTORS
from recoil_uq.model.kernel.layout import (
    MODE_FREE,
    MODE_ISOLATED,
    MODE_LOCKED,
    MODE_SLIP_DOWN,
    MODE_SLIP_UP,
)
from recoil_uq.model.options import OPTION_RULES, stored_options
from recoil_uq.model.params import KIP, stored_parameters
from recoil_uq.model.physics.anti_recoil import ars_opening
from recoil_uq.report.figures.common import (
    MIN_COLOUR,
    axis_label,
    collision_margin,
    display_unit,
    set_suptitle,
    value_text,
)

__all__ = [
    "plot_time_history",
    "PANELS",
    "MODE_NAMES",
    "UNFLOORED_FORCE",
    "NOT_IN_RUN",
    "FADED_ALPHA",
]

#: What each of the seven panels shows, top to bottom (the Axes' ``gid``).
PANELS = (
    "heave",
    "stroke",
    "tensioner_force",
    "valve",
    "clearance",
    "velocity",
    "effective_tension",
)
#: Tensioner mode codes of ``tensioner_mode`` (R9) -> (band label, colour).
MODE_NAMES: dict[int, tuple[str, str]] = {
    MODE_FREE: ("FREE", "0.80"),
    MODE_ISOLATED: ("FREE, APVs isolated", "tab:cyan"),
    MODE_LOCKED: ("LOCKED", "tab:green"),
    MODE_SLIP_UP: ("SLIP up (F_lo)", "tab:orange"),
    MODE_SLIP_DOWN: ("SLIP down (relief F_hi)", "tab:red"),
}
#: The unfloored tensioner force ``F_gas + F_v`` (sample, time) [N], drawn dotted when a run
#: carries it (a force-balance series, model/dataset.SERIES).
UNFLOORED_FORCE = "unfloored_tensioner_force"
#: What a panel without its series says.
NOT_IN_RUN = "not in this run"
#: Opacity of what follows the first stroke-limit arrival (not a result).
FADED_ALPHA = 0.3

_WINDOW_COLOUR = "#dce9f7"
_ARRIVAL_COLOUR = "0.35"
_LIMIT_COLOUR = MIN_COLOUR
_SETTLED_COLOUR = "tab:purple"
_LABEL_WIDTH = 24
_LEGEND = {"fontsize": 7, "loc": "upper left", "bbox_to_anchor": (1.01, 1.0), "frameon": False}


# --------------------------------------------------------------------------------------------
# reading the run


def _case(ds: xr.Dataset, sample: int) -> xr.Dataset:
    if "time" not in ds.coords and "time" not in ds.dims:
        raise ReportError(
            "plot_time_history needs the time series of a run: solve with "
            "keep_time_series=True (or recoil_uq.study.rerun.rerun for stored runs)"
        )
    if "sample" not in ds.dims:
        return ds
    n = ds.sizes["sample"]
    if not -n <= int(sample) < n:
        raise ReportError(f"sample={sample} is not a position along 'sample' (0 to {n - 1})")
    return ds.isel(sample=int(sample))


def _scalar(case: xr.Dataset, name: str) -> float | None:
    """A stored per-sample number, or None when the run does not carry it (or it is NaN)."""
    if name not in case.variables or case[name].ndim != 0:
        return None
    try:
        value = float(case[name].values)
    except (TypeError, ValueError):
        return None
    return value if math.isfinite(value) else None


def _text(case: xr.Dataset, name: str) -> str | None:
    if name not in case.variables or case[name].ndim != 0:
        return None
    return str(case[name].values)


def _flag(case: xr.Dataset, name: str) -> bool | None:
    if name not in case.variables or case[name].ndim != 0:
        return None
    return bool(case[name].values)


def _series(case: xr.Dataset, name: str, **where: int) -> xr.DataArray | None:
    """A stored time series (one line of a ``block``/``spring`` variable), or None."""
    if name not in case.data_vars:
        return None
    var = case[name]
    for dim, label in where.items():
        if dim not in var.dims:
            return None
        if dim in var.coords and label in var[dim].values:
            var = var.sel({dim: label})
        else:
            var = var.isel({dim: label - 1})
    return var if var.dims == ("time",) else None


def _setting(ds: xr.Dataset, name: str) -> Any:
    """A solver option of the run: a dataset attribute, else the stored ``solver_options``,
    else the option's default in ``OPTION_RULES``; None when none of them knows it."""
    if name in ds.attrs:
        return ds.attrs[name]
    options = stored_options(ds.attrs)
    if options.get(name) is not None:
        return options[name]
    rule = OPTION_RULES.get(name)
    if rule is None:
        return None
    if rule.default is not None:
        return rule.default
    return rule.fallback if isinstance(rule.fallback, (int, float, str)) else None


def _duration(case: xr.Dataset, ds: xr.Dataset) -> float:
    """The run's duration [s] (its attribute, else the last output time)."""
    return _number(ds.attrs.get("duration")) or float(case["time"].values[-1])


def _number(value: Any) -> float | None:
    try:
        number = float(value)
    except (TypeError, ValueError):
        return None
    return number if math.isfinite(number) else None


# --------------------------------------------------------------------------------------------
# drawing helpers


def _split(t: np.ndarray, y: np.ndarray, t_arr: float | None):
    """``(t, y)`` up to ``t_arr`` and from it (faded); the point at ``t_arr`` on the straight
    line between its neighbours belongs to both, so the curve stays joined."""
    if t_arr is None or t_arr >= t[-1]:
        return (t, y), None
    if t_arr <= t[0]:
        return None, (t, y)
    y_arr = np.interp(t_arr, t, y)
    before, after = t < t_arr, t > t_arr
    return (
        (np.append(t[before], t_arr), np.append(y[before], y_arr)),
        (np.insert(t[after], 0, t_arr), np.insert(y[after], 0, y_arr)),
    )


def _curve(ax: Axes, t, y, t_arr, gid: str, label: str, **style: Any) -> None:
    """A series drawn solid up to ``t_arr`` and faded after it (not a result, R4.3)."""
    solid, faded = _split(np.asarray(t, dtype=float), np.asarray(y, dtype=float), t_arr)
    style.setdefault("linewidth", 1.3)
    if solid is not None:
        (line,) = ax.plot(*solid, label=label, gid=f"series:{gid}", **style)
        style["color"] = line.get_color()
        label = "_nolegend_"
    if faded is not None:
        ax.plot(*faded, label=label, gid=f"faded:{gid}", alpha=FADED_ALPHA, **style)


def _level(ax: Axes, value: float | None, scale: float, gid: str, label: str, **style) -> None:
    """A horizontal line at a stored value (shown times ``scale``), when the run has it."""
    if value is None:
        return
    style.setdefault("color", _LIMIT_COLOUR)
    style.setdefault("linestyle", "--")
    style.setdefault("linewidth", 1.0)
    ax.axhline(value * scale, label=label, gid=f"level:{gid}", zorder=1.5, **style)


def _moment(ax: Axes, when: float | None, gid: str, label: str, **style) -> None:
    """A vertical line at a stored time."""
    if when is None:
        return
    style.setdefault("color", "0.25")
    style.setdefault("linewidth", 1.0)
    ax.axvline(when, label=label, gid=f"time:{gid}", zorder=1.5, **style)


def _absent(ax: Axes, what: str) -> None:
    ax.text(
        0.5,
        0.5,
        f"{what}: {NOT_IN_RUN}",
        transform=ax.transAxes,
        ha="center",
        va="center",
        fontsize=9,
        color="0.4",
        gid="absent",
    )
    ax.set_yticks([])


def _ylabel(ax: Axes, var: xr.DataArray | None, name: str, unit: str | None = None) -> None:
    attrs = var.attrs if var is not None else {"long_name": name.replace("_", " ")}
    ax.set_ylabel(axis_label(name, attrs, unit, width=_LABEL_WIDTH), fontsize=8)


def _force_scale(attrs, *values) -> tuple[float, str]:
    """Factor and unit (MN or kN) of a force panel from every number it draws."""
    finite = [np.ravel(np.asarray(v, dtype=float)) for v in values if v is not None]
    joined = np.concatenate(finite) if finite else np.zeros(1)
    return display_unit("force", {"units": str(attrs.get("units", "N"))}, joined)


def _kips(value: float) -> str:
    return f"{value / KIP:,.0f} kips"


def _mn(value: float) -> str:
    return f"{value / 1e6:.4g} MN"


# --------------------------------------------------------------------------------------------
# the seven panels


def _heave(ax: Axes, case: xr.Dataset, t, t_arr) -> None:
    heave = _series(case, "heave")
    _ylabel(ax, heave, "heave")
    if heave is None:
        _absent(ax, "heave x0")
        return
    _curve(ax, t, heave.values, t_arr, "heave", "heave x0", color="tab:blue")
    ax.axhline(0.0, color="0.6", linewidth=0.7, zorder=0)


def _stroke_limits(case: xr.Dataset, ds: xr.Dataset) -> list[tuple[str, float | None, float]]:
    """(name, down, up) of the governing stroke, then the tensioner's and the joint's where
    they differ from it."""
    tensioner = ds.attrs.get("stroke_limits")
    joint = _setting(ds, "telescopic_joint_stroke")
    governing = (_scalar(case, "stroke_limit_down"), _scalar(case, "stroke_limit_up"))
    if governing == (None, None):  # before the rig step: E8's limits or the option
        governing = (_scalar(case, "limit_stroke_down"), _scalar(case, "limit_stroke_up"))
    if governing == (None, None) and tensioner is not None:
        return [("stroke", float(tensioner[0]), float(tensioner[1]))]
    rows = [("governing", *governing)]
    for name, pair in (("tensioner", tensioner), ("telescopic joint", joint)):
        if pair is None or len(pair) != 2:
            continue
        down, up = float(pair[0]), float(pair[1])
        if (down, up) != governing:
            rows.append((name, down, up))
    return rows


def _stroke(ax: Axes, case: xr.Dataset, ds: xr.Dataset, t, t_arr) -> None:
    xp = _series(case, "piston_displacement")
    _ylabel(ax, xp, "piston_displacement")
    if xp is None:
        _absent(ax, "stroke xp")
        return
    _curve(ax, t, xp.values, t_arr, "piston_displacement", "stroke xp", color="black")
    for name, down, up in _stroke_limits(case, ds):
        solid = name in ("governing", "stroke")
        style = {"linestyle": "-" if solid else ":", "linewidth": 1.1 if solid else 0.9}
        prefix = "" if solid else f"{name} "
        _level(
            ax, up, 1.0, f"{name}_up", f"{prefix}x_up {up:g} m" if up is not None else "", **style
        )
        _level(
            ax,
            down,
            1.0,
            f"{name}_down",
            f"{prefix}x_down {down:g} m" if down is not None else "",
            **style,
        )
    _settled_band(
        ax, case, "settled_piston_displacement", "settled_stroke_amplitude", "xp_set", "a_p"
    )
    _arrival_mark(ax, case, ds)


def _arrival_mark(ax: Axes, case: xr.Dataset, ds: xr.Dataset) -> None:
    """The first stroke-limit arrival: the top-out with its speed (R4.3), or the stroke-out."""
    top = _flag(case, "top_out_arrival")
    when = _scalar(case, "time_of_top_out") if top else None
    speed = _scalar(case, "top_out_speed") if top else None
    limits = _stroke_limits(case, ds)
    at = limits[0][2]
    text = "top-out"
    if when is None:
        when = _scalar(case, "time_of_stroke_out")
        speed = _scalar(case, "stroke_out_speed")
        text = "stroke-out"
        if top is False and when is not None:
            at = limits[0][1]  # the first arrival is not at the top: at x_down
    if when is None or at is None:
        return
    label = f"{text} at {when:.2f} s" + (f", {speed:.3f} m/s" if speed is not None else "")
    ax.plot(
        [when],
        [at],
        marker="v" if at < 0 else "^",
        color=_LIMIT_COLOUR,
        markersize=8,
        linestyle="none",
        label=label,
        gid="mark:arrival",
        zorder=4,
    )
    right = when < 0.6 * _duration(case, ds)  # the text stays inside the panel
    ax.annotate(
        label,
        (when, at),
        xytext=(6 if right else -6, -12 if at > 0 else 8),
        textcoords="offset points",
        ha="left" if right else "right",
        fontsize=7,
        color=_LIMIT_COLOUR,
    )


def _force(ax: Axes, case: xr.Dataset, ds: xr.Dataset, t, t_arr) -> None:
    force = _series(case, "tensioner_force")
    unfloored = _series(case, UNFLOORED_FORCE)
    dtl = _scalar(case, "dynamic_tension_limit")
    unit_dtl = _scalar(case, "unit_dtl")
    relief = _scalar(case, "lock_relief_force")
    parameters = stored_parameters(ds.attrs)
    fraction = _number(parameters.get("setting_dtl_fraction"))
    units = _scalar(case, "active_units")
    if units is None:
        units = _number(parameters.get("tensioner_units"))
    scale, unit = _force_scale(
        force.attrs if force is not None else {},
        None if force is None else force.values,
        dtl,
        unit_dtl,
        relief,
    )
    _ylabel(ax, force, "tensioner_force", unit)
    if force is None:
        _absent(ax, "tensioner force F_T")
        return
    _curve(ax, t, force.values * scale, t_arr, "tensioner_force", "F_T total", color="black")
    if units:
        _curve(
            ax,
            t,
            force.values * scale / units,
            t_arr,
            "tensioner_force_per_unit",
            f"F_T per unit (÷ {units:g} active)",
            color="tab:blue",
        )
    if unfloored is not None:
        _curve(
            ax,
            t,
            unfloored.values * scale,
            t_arr,
            UNFLOORED_FORCE,
            "F_gas + F_v unfloored",
            color="0.3",
            linestyle=":",
        )
    if dtl is not None:
        _level(ax, dtl, scale, "dtl", f"DTL {_mn(dtl)} ({_kips(dtl)})", linestyle="-")
        if fraction is not None:
            top = fraction * dtl
            _level(
                ax,
                top,
                scale,
                "setting_dtl",
                f"{fraction:g}·DTL {_mn(top)} ({_kips(top)})",
                color="tab:orange",
            )
    if unit_dtl is not None and units:  # the limit of the per-unit curve (R4.4)
        _level(
            ax,
            unit_dtl,
            scale,
            "unit_dtl",
            f"unit DTL {_mn(unit_dtl)} ({_kips(unit_dtl)})",
            color="tab:blue",
            linewidth=0.9,
        )
    end_state = ds.attrs.get("ars_end_state")
    if relief is not None and end_state in (None, "lock"):
        _level(ax, relief, scale, "relief", f"lock relief F_hi {_mn(relief)}", color="tab:green")
    ax.axhline(0.0, color="0.5", linewidth=0.8, zorder=0, gid="level:zero", label="0")


def _end_time(case: xr.Dataset, ds: xr.Dataset) -> tuple[float | None, str]:
    """``t_e``: the stored isolation time, or for a lock its arming time ``t_c + t_r +
    ars_end_delay`` (R3.3) from the stored closure start, ramp time and end delay; the end
    state acts at ``max(t_e, 0)``."""
    isolated = _scalar(case, "time_of_isolation")
    if isolated is not None:
        return isolated, f"APVs isolated t_e {isolated:.2f} s"
    if ds.attrs.get("ars_end_state") != "lock":
        return None, ""
    t_c = _scalar(case, "time_of_ars_closure")
    t_r = _scalar(case, "ars_ramp_time")
    delay = _number(_setting(ds, "ars_end_delay"))
    if None in (t_c, t_r, delay):
        return None, ""
    armed = max(t_c + t_r + delay, 0.0)
    return armed, f"lock armed t_e {armed:.2f} s"


def _mode_bands(ax: Axes, t: np.ndarray, mode: np.ndarray) -> list:
    """One band per stretch of equal tensioner mode, on the top strip of the panel."""
    finite = np.isfinite(mode)
    if not finite.any():
        return []
    codes = np.where(finite, mode, -1).astype(int)
    starts = np.flatnonzero(np.diff(codes)) + 1
    edges = np.concatenate(([0], starts, [codes.size]))
    seen: dict[int, Patch] = {}
    for first, end in zip(edges[:-1], edges[1:]):
        code = int(codes[first])
        if code not in MODE_NAMES:
            continue
        name, colour = MODE_NAMES[code]
        right = t[end] if end < t.size else t[-1]
        ax.axvspan(
            t[first],
            right,
            ymin=0.86,
            ymax=1.0,
            color=colour,
            alpha=0.7,
            linewidth=0,
            gid=f"mode:{code}",
        )
        seen.setdefault(code, Patch(color=colour, alpha=0.7, label=f"mode {name}"))
    return [seen[c] for c in sorted(seen)]


def _valve(ax: Axes, case: xr.Dataset, ds: xr.Dataset, t, t_arr) -> list:
    valve = _series(case, "valve_coefficient")
    mode = _series(case, "tensioner_mode")
    c_res = _scalar(case, "ars_coefficient")
    handles: list = []
    if valve is None:
        _ylabel(ax, None, "valve_coefficient")
        _absent(ax, "valve coefficient c_v")
    elif c_res:
        name = str(valve.attrs.get("long_name", "valve coefficient c_v"))
        ax.set_ylabel(axis_label("valve", {"long_name": f"{name} / c_res"}, "–", _LABEL_WIDTH))
        ax.yaxis.label.set_fontsize(8)
        _curve(ax, t, valve.values / c_res, t_arr, "valve", "c_v / c_res", color="tab:brown")
        ax.axhline(1.0, color="0.5", linewidth=0.8, linestyle=":", gid="level:c_res")
        ax.set_ylim(-0.05, 1.35)
    else:  # no closed-valve coefficient: the coefficient itself
        scale, unit = display_unit("valve", {"units": "N"}, valve.values)
        unit = f"{unit}·s²/m²" if unit != "N" else str(valve.attrs.get("units", ""))
        _ylabel(ax, valve, "valve_coefficient", unit)
        _curve(ax, t, valve.values * scale, t_arr, "valve", "c_v", color="tab:brown")
    if mode is not None:
        handles = _mode_bands(ax, np.asarray(t, dtype=float), np.asarray(mode.values, float))
    elif valve is not None:
        ax.text(
            0.99,
            0.93,
            f"tensioner mode: {NOT_IN_RUN}",
            transform=ax.transAxes,
            ha="right",
            va="top",
            fontsize=7,
            color="0.4",
            gid="absent:mode",
        )
    trigger = _scalar(case, "time_of_ars_trigger")
    closure = _scalar(case, "time_of_ars_closure")
    end, end_label = _end_time(case, ds)
    lock = _scalar(case, "time_of_lock")
    if trigger is not None:
        _moment(ax, trigger, "trigger", f"trigger {trigger:.2f} s", linestyle=":")
    if closure is not None:
        _moment(ax, closure, "t_c", f"closure start t_c {closure:.2f} s", linestyle="--")
    if end is not None:
        _moment(ax, end, "t_e", end_label, linestyle="-.", color="tab:cyan")
    if lock is not None:
        _moment(ax, lock, "t_lock", f"lock engaged t_lock {lock:.2f} s", color="tab:green")
    return handles


def _clearance(ax: Axes, case: xr.Dataset, ds: xr.Dataset, t, t_arr) -> None:
    clearance = _series(case, "clearance")
    _ylabel(ax, clearance, "clearance")
    if clearance is None:
        _absent(ax, "LMRP clearance c")
        return
    _curve(ax, t, clearance.values, t_arr, "clearance", "clearance c", color="black")
    ax.axhline(0.0, color="0.5", linewidth=0.8, zorder=0, gid="level:zero", label="BOP (0)")
    margin = _scalar(case, "limit_clearance")
    if margin is None and "collision_margin" in ds.attrs:
        margin = collision_margin(ds)
    margin = margin or None  # a zero margin is the BOP line
    _level(
        ax,
        margin,
        1.0,
        "clearance_margin",
        f"clearance margin {margin:g} m" if margin is not None else "",
    )
    _settled_band(ax, case, "settled_clearance_mean", "settled_clearance_amplitude", "c_set", "a_c")


def _settled_band(ax: Axes, case, mean_output, amplitude_output, name, amplitude_name) -> None:
    """The analytic settled mean (R4.2) as a level ``name`` and its ± amplitude band
    (``name_plus``, ``name_minus``), where the case has them."""
    mean = _scalar(case, mean_output)
    amplitude = _scalar(case, amplitude_output)
    if mean is None:
        return
    _level(ax, mean, 1.0, name, f"settled {name} {mean:.3f} m", color=_SETTLED_COLOUR)
    if not amplitude:
        return
    for sign, suffix in ((1.0, "plus"), (-1.0, "minus")):
        _level(
            ax,
            mean + sign * amplitude,
            1.0,
            f"{name}_{suffix}",
            f"{name} ± {amplitude_name} ({amplitude:.3f} m)" if sign > 0 else "_nolegend_",
            color=_SETTLED_COLOUR,
            linewidth=0.8,
            linestyle=(0, (4, 3)),
        )


def _velocity(ax: Axes, case: xr.Dataset, t, t_arr) -> None:
    lmrp = _series(case, "block_velocity", block=3)
    ring = _series(case, "block_velocity", block=1)
    _ylabel(ax, lmrp if lmrp is not None else ring, "block_velocity")
    if lmrp is None and ring is None:
        _absent(ax, "velocities")
        return
    if lmrp is not None:
        _curve(ax, t, lmrp.values, t_arr, "lmrp_velocity", "LMRP u̇3 (block 3)", color="black")
    if ring is not None:
        _curve(ax, t, ring.values, t_arr, "ring_velocity", "ring u̇1 (block 1)", color="tab:blue")
    ax.axhline(0.0, color="0.6", linewidth=0.7, zorder=0)
    limit = _scalar(case, "limit_lmrp_velocity")
    _level(
        ax,
        limit,
        1.0,
        "lmrp_velocity_limit",
        f"LMRP velocity limit {limit:g} m/s" if limit is not None else "",
    )


def _effective_tension(ax: Axes, case: xr.Dataset, t, t_arr) -> None:
    springs = [_series(case, "effective_tension", spring=s) for s in (1, 2)]
    connector = _series(case, "connector_tension")
    drawn = [v for v in (*springs, connector) if v is not None]
    depth = _scalar(case, "water_depth")
    scale, unit = _force_scale(
        drawn[0].attrs if drawn else {}, *(v.values for v in drawn), np.zeros(1)
    )
    _ylabel(ax, drawn[0] if drawn else None, "effective_tension", unit)
    if not drawn:
        _absent(ax, "effective tension T_eff")
        return
    for var, where, gid, share, colour in (
        (springs[0], "L/3", "L3", 1 / 3, "tab:blue"),
        (springs[1], "2L/3", "2L3", 2 / 3, "tab:orange"),
        (connector, "L, LMRP connector", "L", 1.0, "black"),
    ):
        if var is None:
            continue
        at = f" ({share * depth:.0f} m)" if depth is not None else ""
        label = f"T_eff at {where}{at}"
        _curve(ax, t, var.values * scale, t_arr, f"effective_tension_{gid}", label, color=colour)
    ax.axhline(0.0, color=_LIMIT_COLOUR, linewidth=1.0, linestyle="--", gid="level:zero", label="0")
    limit = _scalar(case, "limit_effective_tension")
    if limit:
        _level(ax, limit, scale, "effective_tension_limit", f"limit {limit * scale:.4g} {unit}")


# --------------------------------------------------------------------------------------------
# title


def _factor(case: xr.Dataset, name: str) -> str | None:
    value = _scalar(case, name)
    if value is None:
        return None
    return value_text(name, value, case[name].attrs or {"units": FACTORS[name].unit})


def _setting_text(case: xr.Dataset, ds: xr.Dataset) -> str | None:
    """The ARS setting: trigger and delay, opening, ramp, end state."""
    flag = ds.attrs.get("anti_recoil")
    if flag is None and "ars_trigger" not in ds.attrs:
        return None  # no anti-recoil valve in the run's formulation (the paper's)
    if flag is not None and str(flag) in ("0", "False"):
        return "ARS off"
    parts = []
    trigger = ds.attrs.get("ars_trigger")
    delay = _factor(case, "ars_delay")
    if trigger is not None:
        threshold = {
            "velocity": ("ars_trigger_velocity", "m/s"),
            "stroke": ("ars_trigger_stroke", "m"),
        }
        text = f"ARS {trigger} trigger"
        if trigger in threshold:
            name, unit = threshold[trigger]
            value = _number(_setting(ds, name))
            text += f" at {value:g} {unit}" if value is not None else ""
        parts.append(text + (f", delay {delay}" if delay else ""))
    elif delay:
        parts.append(f"ARS delay {delay}")
    diameter = _scalar(case, "ars_orifice_diameter")
    opening = _scalar(case, "ars_opening")  # the output; results older than it: from R1.4
    full = _number(stored_parameters(ds.attrs).get("full_bore_diameter"))
    if opening is None and diameter is not None and full:
        opening = float(ars_opening(diameter, full))
    if diameter is not None:
        size = _factor(case, "ars_orifice_diameter")
        parts.append(f"opening {opening:.0f} % ({size})" if opening else f"orifice {size}")
    ramp = _factor(case, "ars_ramp_time")
    if ramp:
        parts.append(f"ramp {ramp}")
    end_state = ds.attrs.get("ars_end_state")
    if end_state is not None:
        parts.append(f"end state {end_state}")
    return ", ".join(parts) or None


def _verdict(case: xr.Dataset, ds: xr.Dataset) -> str | None:
    status = _text(case, "status")
    if status not in (None, "ok"):
        return f"run failed: {status}"
    criteria = ds.attrs.get("criteria")
    prefix = f"{criteria} checks" if criteria else "checks"
    failed = _text(case, "failed_checks")
    if failed:
        return f"{prefix} failed: {failed.replace(',', ', ')}"
    safe = _flag(case, "safe")
    if safe is None and failed is None:
        return None
    return f"{prefix}: safe" if safe or failed == "" else f"{prefix}: not safe"


def _title(case: xr.Dataset, ds: xr.Dataset) -> str:
    where = []
    depth, mud = _factor(case, "water_depth"), _factor(case, "mud_density")
    if depth:
        where.append(f"water depth {depth}")
    if mud:
        where.append(f"mud {mud}")
    tension = _scalar(case, "top_tension")
    if tension is not None:
        where.append(f"T_op {_kips(tension)} ({_mn(tension)})")
    units = _scalar(case, "active_units")
    installed = _number(stored_parameters(ds.attrs).get("tensioner_units"))
    if units is not None and installed is not None and units < installed:
        lost = installed - units
        where.append(f"{lost:g} unit{'s' if lost != 1 else ''} lost at the EDS")
    sea = []
    amplitude = _factor(case, "heave_amplitude")
    if amplitude:
        sea.append(f"heave A {amplitude}")
    omega = _scalar(case, "heave_frequency")
    if omega:
        sea.append(f"T {2 * math.pi / omega:.3g} s")
    phase = _scalar(case, "phase_deg")
    if phase is not None:
        sea.append(f"phase {phase:g}°")
    clauses = [", ".join(where), _setting_text(case, ds), ", ".join(sea), _verdict(case, ds)]
    text = "; ".join(c for c in clauses if c)
    return text or "time history of one run"


# --------------------------------------------------------------------------------------------
# the figure


def _new_axes() -> np.ndarray:
    fig = Figure(figsize=(10.0, 16.0), layout="constrained")
    return fig.subplots(len(PANELS), 1, sharex=True, squeeze=False)[:, 0]


def _given_axes(axes: Sequence[Axes]) -> np.ndarray:
    axes = np.asarray(axes, dtype=object).ravel()
    if axes.size != len(PANELS) or not all(isinstance(a, Axes) for a in axes):
        raise ReportError(f"axes must be {len(PANELS)} Axes (one per panel), got {axes.size}")
    first = axes[0]
    for ax in axes[1:]:
        if not first.get_shared_x_axes().joined(first, ax):
            ax.sharex(first)  # ValueError if it already shares x with other axes
    return axes


def plot_time_history(
    ds: xr.Dataset, sample: int = 0, axes: Sequence[Axes] | None = None
) -> np.ndarray:
    """The time history of one run in seven panels sharing time (model-spec-rig R7).

    Parameters
    ----------
    ds : xarray.Dataset
        Output of :func:`recoil_uq.simulate` with ``keep_time_series=True`` (or
        :func:`recoil_uq.study.rerun.rerun` of stored runs), force-balance formulation: the
        series ``heave``, ``piston_displacement``, ``tensioner_force``, ``valve_coefficient``,
        ``tensioner_mode``, ``clearance``, ``block_velocity``, ``effective_tension`` and
        ``connector_tension`` with the per-sample outputs, factor coordinates and attributes
        (``duration``, ``recoil_window``, ``criteria``, ``ars_trigger``, ``ars_end_state``,
        ``parameters``) that the rig step stores. Whatever is missing is left out.
    sample : int
        Position along ``sample`` of the run to draw (the governing run of a study).
    axes : sequence of 7 Axes, optional
        Where to draw the panels, top to bottom (they are made to share x); None: a new
        Figure (not through pyplot), ``axes[0].figure``.

    Returns
    -------
    numpy.ndarray
        The seven Axes, in the order of :data:`PANELS` (each Axes' ``gid`` is its name):

        1. heave ``x0`` [m];
        2. stroke ``xp`` with the governing limits ``x_up``, ``x_down`` (the tensioner's and
           the joint's dotted where they differ), ``xp_set`` and ``xp_set ± a_p`` dashed, the
           first stroke-limit arrival marked (a top-out with its speed);
        3. tensioner force ``F_T``, total and per active unit, with the DTL,
           ``setting_dtl_fraction·DTL``, the unit DTL where it differs, the lock relief
           ``F_hi`` (end state lock) and 0 [MN; limits also in kips]; the unfloored force
           dotted when the run stores :data:`UNFLOORED_FORCE`;
        4. the valve ``c_v(t)/c_res`` with the tensioner-mode bands (FREE, isolated, LOCKED,
           SLIP) on its top strip and the trigger, ``t_c``, ``t_e`` and ``t_lock``;
        5. LMRP clearance ``c`` with the clearance margin and ``c_set ± a_c``;
        6. velocities ``u̇3`` (LMRP) and ``u̇1`` (ring) with the LMRP velocity limit;
        7. effective tension at L/3, 2L/3 and the LMRP connector, with 0 [MN].

        The recoil window ``[0, T_r]`` is shaded on every panel; from the first stroke-limit
        arrival ``t_arr`` on the curves are faded (not a result, R4.3) and ``t_arr`` is a
        vertical line. The figure's title (wrapped to its width) gives depth, mud density,
        ``T_op`` in kips, the ARS setting, heave amplitude, period and phase, and the failed
        checks or "safe".
    """
    case = _case(ds, sample)
    t = np.asarray(case["time"].values, dtype=float)
    if t.size < 2:
        raise ReportError("plot_time_history needs at least two output times")
    duration = _duration(case, ds)
    window = _number(ds.attrs.get("recoil_window"))
    t_arr = _scalar(case, "time_of_stroke_out")
    axes = _new_axes() if axes is None else _given_axes(axes)

    _heave(axes[0], case, t, t_arr)
    _stroke(axes[1], case, ds, t, t_arr)
    _force(axes[2], case, ds, t, t_arr)
    modes = _valve(axes[3], case, ds, t, t_arr)
    _clearance(axes[4], case, ds, t, t_arr)
    _velocity(axes[5], case, t, t_arr)
    _effective_tension(axes[6], case, t, t_arr)

    for position, (ax, name) in enumerate(zip(axes, PANELS)):
        ax.set_gid(name)
        if window is not None:
            ax.axvspan(0.0, window, color=_WINDOW_COLOUR, zorder=-1, linewidth=0, gid="window")
        if t_arr is not None and t_arr <= duration:
            ax.axvline(t_arr, color=_ARRIVAL_COLOUR, linestyle=(0, (1, 2)), gid="time:t_arr")
        ax.set_xlim(0.0, duration)
        ax.grid(True, alpha=0.3)
        ax.tick_params(labelsize=8)
        if position < len(PANELS) - 1:
            ax.tick_params(labelbottom=False)
        handles, labels = ax.get_legend_handles_labels()
        extra = list(modes) if name == "valve" else []
        if name == "heave":
            extra += _window_handles(window, t_arr, duration)
        if handles or extra:
            ax.legend(handles=[*handles, *extra], **_LEGEND)
    axes[-1].set_xlabel(axis_label("time", case["time"].attrs), fontsize=8)
    figure = axes[0].figure
    figure.align_ylabels(list(axes))
    set_suptitle(figure, _title(case, ds), fontsize=9)
    return axes


def _window_handles(window: float | None, t_arr: float | None, duration: float) -> list:
    handles: list = []
    if window is not None:
        handles.append(Patch(color=_WINDOW_COLOUR, label=f"recoil window 0–{window:g} s"))
    if t_arr is not None and t_arr <= duration:
        handles.append(
            Line2D(
                [],
                [],
                color=_ARRIVAL_COLOUR,
                linestyle=(0, (1, 2)),
                label=f"first stroke-limit arrival t_arr {t_arr:.2f} s\n(after it: faded, "
                "not a result)",
            )
        )
    return handles
