"""The limiting heave of a settings study in the crew's terms (model-spec-rig R5): per row and
T_op, every setting × heave period coloured by A_lim, from ``OUT/limiting_heave.nc``; and the
words the report uses for a row and a setting."""

from __future__ import annotations

import numpy as np
import xarray as xr
from matplotlib.axes import Axes

from recoil_uq.model.params import INCH, KIP
from recoil_uq.report.figures.common import new_axes, set_title, value_text
from recoil_uq.study.settings import factor_names_of

__all__ = ["plot_limiting_heave", "row_text", "setting_text", "SETTING_ORDER"]

#: The order a setting is said in: the end state first, then the trigger and its delay, the
#: opening, the other levers.
SETTING_ORDER = (
    "ars_end_state",
    "ars_trigger",
    "ars_trigger_velocity",
    "ars_trigger_stroke",
    "ars_delay",
    "ars_orifice_diameter",
    "ars_ramp_time",
    "ars_end_delay",
    "units_lost_at_eds",
)


def row_text(ds: xr.Dataset, condition: int, *, tension: bool = True) -> str:
    """``"1500 m, 1400 kg/m3, T_op 1970 kips (8763 kN)"``: a row at its operating tension."""
    part = ds.isel(condition=condition)
    words = [
        value_text(n, float(part[n].values), part[n].attrs) for n in factor_names_of(ds, "row")
    ]
    if tension:
        top = float(part["operating_tension"].values)
        words.append(f"T_op {top / KIP:.0f} kips ({top / 1e3:.0f} kN)")
    return ", ".join(words) or "the base row"


def setting_text(ds: xr.Dataset, setting: int) -> str:
    """``"lock, delay 0 s, 3 in (25 %)"``: one setting of the anti-recoil system in words."""
    part = ds.isel(setting=setting)
    names = factor_names_of(ds, "setting")
    words = []
    for name in sorted(names, key=lambda n: SETTING_ORDER.index(n) if n in SETTING_ORDER else 99):
        value = part[name].values.item()
        if name == "ars_orifice_diameter":
            opening = f" ({float(part['ars_opening'].values):.0f} %)" if "ars_opening" in ds else ""
            words.append(f"{value / INCH:.3g} in{opening}")
        elif name == "ars_delay":
            words.append(f"delay {value:+g} s" if value else "delay 0 s")
        elif isinstance(value, str):
            words.append(value if name in ("ars_end_state", "ars_trigger") else f"{name} {value}")
        else:
            unit = str(part[name].attrs.get("units", ""))
            short = name.removeprefix("ars_").replace("_", " ")
            words.append(f"{short} {value:g} {unit}".strip())
    return ", ".join(words)


def plot_limiting_heave(ds: xr.Dataset, condition: int, ax: Axes | None = None) -> Axes:
    """A_lim per setting (rows) and heave period (columns) of one condition: the colour and
    the number the limiting amplitude [m], "cap" where every grid point passed, "~" where a
    larger point passed again (not monotone), "r" near resonance; ★ the recommended setting.
    """
    n_s, n_p = ds.sizes["setting"], ds.sizes["period"]
    ax = new_axes(ax, figsize=(1.6 + 1.05 * n_p, 1.2 + 0.28 * n_s))
    part = ds.isel(condition=condition)
    values = np.asarray(part["limiting_amplitude"].values, dtype=float)
    top = float(np.nanmax(ds["max_amplitude"].values))
    image = ax.imshow(values, cmap="viridis", vmin=0.0, vmax=top, aspect="auto")
    ax.figure.colorbar(image, ax=ax, label="limiting heave amplitude A_lim [m]")
    for s in range(n_s):
        for p in range(n_p):
            value = values[s, p]
            if not np.isfinite(value):
                continue
            mark = "".join(
                m
                for m, flag in (
                    (" cap", "at_cap"),
                    (" ~", "not_monotone"),
                    (" r", "near_resonance"),
                )
                if bool(part[flag].values[s, p])
            )
            colour = "black" if value > 0.6 * top else "white"
            ax.text(p, s, f"{value:.2f}{mark}", ha="center", va="center", fontsize=7, color=colour)
    ax.set_xticks(range(n_p), [f"{t:g}" for t in ds["heave_period"].values])
    ax.set_xlabel("heave period T [s]")
    best = int(part["recommended_setting"].values)
    labels = [("★ " if s == best else "") + setting_text(ds, s) for s in range(n_s)]
    ax.set_yticks(range(n_s), labels, fontsize=7)
    set_title(ax, f"A_lim per setting at {row_text(ds, condition)}", fontsize="medium")
    return ax
