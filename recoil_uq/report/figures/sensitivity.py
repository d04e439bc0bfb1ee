"""Sensitivity indices: Morris screening, first-order / total and second-order Sobol'."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import xarray as xr
from matplotlib.axes import Axes

from recoil_uq.errors import ReportError
from recoil_uq.report.figures.common import (
    MAX_COLOUR,
    MIN_COLOUR,
    factor_name,
    new_axes,
    set_title,
    unit_text,
)

__all__ = ["plot_morris", "plot_sobol_indices", "plot_sobol_s2", "plot_sobol_convergence"]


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
            raise ReportError(
                f"the dataset (kind {kind!r}) has no {name!r}; "
                f"expected the indices.nc of a study with {', '.join(variables)}"
            )
    available = [str(o) for o in indices["output"].values]
    if output not in available:
        raise ReportError(f"output {output!r} was not analysed; available: {', '.join(available)}")


def plot_morris(indices: xr.Dataset, output: str, *, ax: Axes | None = None) -> Axes:
    """Morris screening: sigma against mu* for one output, each factor labelled.

    ``indices`` is the ``indices.nc`` of a Morris study (``mu_star``, ``mu_star_conf``,
    ``sigma`` over ``factor`` x ``output``). Horizontal bars are the bootstrap interval of
    mu*. Groups of several factors have no sigma (SALib): they are drawn as open markers on
    the mu* axis. The dotted line sigma = mu* separates mostly linear, additive effects
    (below) from non-linear or interacting ones (above).
    """
    _check_output(indices, output, ("mu_star", "sigma"))
    ax = new_axes(ax)
    part = indices.sel(output=output)
    mu_star = np.asarray(part["mu_star"].values, dtype=float)
    sigma = np.asarray(part["sigma"].values, dtype=float)
    conf = (
        np.asarray(part["mu_star_conf"].values, dtype=float)
        if "mu_star_conf" in part.data_vars
        else np.zeros_like(mu_star)
    )
    unit = unit_text(_output_units(indices, "mu_star", output))
    names = [str(f) for f in part["factor"].values]
    has_sigma = np.isfinite(sigma)
    ax.errorbar(
        mu_star[has_sigma],
        sigma[has_sigma],
        xerr=conf[has_sigma],
        fmt="o",
        color=MAX_COLOUR,
        ecolor="0.5",
        capsize=3,
        label="factor",
    )
    if (~has_sigma).any():
        ax.errorbar(
            mu_star[~has_sigma],
            np.zeros((~has_sigma).sum()),
            xerr=conf[~has_sigma],
            fmt="s",
            markerfacecolor="none",
            color=MIN_COLOUR,
            ecolor="0.5",
            capsize=3,
            label="group (σ not defined)",
        )
    for name, x, y, has in zip(names, mu_star, sigma, has_sigma):
        if np.isfinite(x):
            ax.annotate(
                factor_name(name),
                (x, y if has else 0.0),
                xytext=(5, 5),
                textcoords="offset points",
                fontsize=8,
            )
    finite = np.concatenate(
        [mu_star[np.isfinite(mu_star)] + conf[np.isfinite(mu_star)], sigma[has_sigma]]
    )
    top = float(finite.max()) if finite.size and finite.max() > 0 else 1.0
    ax.plot([0.0, 1.15 * top], [0.0, 1.15 * top], ":", color="0.5", linewidth=1.0, label="σ = μ*")
    ax.set_xlim(0.0, 1.25 * top)
    ax.set_ylim(-0.05 * top, 1.25 * top)
    ax.set_xlabel(f"Mean absolute elementary effect μ* [{unit}]")
    ax.set_ylabel(f"Standard deviation of the elementary effects σ [{unit}]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    set_title(ax, f"Morris screening: {_output_long_name(indices, output)}", fontsize=9)
    return ax


def plot_sobol_indices(indices: xr.Dataset, output: str, *, ax: Axes | None = None) -> Axes:
    """First-order and total Sobol' indices of one output as bars with confidence intervals.

    ``indices`` is the ``indices.nc`` of a Sobol' study (``S1, S1_conf, ST, ST_conf`` over
    ``factor`` x ``output``); error bars are the ``*_conf`` half-widths (bootstrap, at the
    study's ``conf_level``). Factors in the order of the study.
    """
    _check_output(indices, output, ("S1", "ST"))
    names = [str(f) for f in indices["factor"].values]
    ax = new_axes(ax, figsize=(7.0, 1.2 + 0.55 * len(names)))
    part = indices.sel(output=output)
    y = np.arange(len(names))
    height = 0.38
    for offset, key, colour in ((-height / 2, "S1", MAX_COLOUR), (height / 2, "ST", "tab:orange")):
        values = np.asarray(part[key].values, dtype=float)
        conf = (
            np.asarray(part[f"{key}_conf"].values, dtype=float)
            if f"{key}_conf" in part.data_vars
            else None
        )
        ax.barh(
            y + offset,
            values,
            height,
            xerr=conf,
            color=colour,
            ecolor="0.25",
            capsize=3,
            label=f"{key}: {part[key].attrs.get('long_name', key)}",
        )
    ax.set_yticks(y, [factor_name(n) for n in names])
    ax.invert_yaxis()
    ax.axvline(0.0, color="0.4", linewidth=0.8)
    level = indices.attrs.get("conf_level")
    interval = f", bars ± {float(level):.0%} interval" if level is not None else ""
    ax.set_xlabel(f"Sobol' index [{unit_text(str(part['S1'].attrs.get('units', '1')))}]{interval}")
    ax.grid(True, axis="x", alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    n = indices.attrs.get("n_base_samples")
    set_title(
        ax,
        f"Sobol' indices: {_output_long_name(indices, output)}"
        + (f" (N = {n})" if n is not None else ""),
        fontsize=9,
    )
    return ax


def plot_sobol_s2(
    indices: xr.Dataset, output: str, *, ax: Axes | None = None, annotate: bool = True
) -> Axes:
    """Second-order Sobol' indices of one output as a heat map (diagonal blank).

    ``indices`` is the ``indices.nc`` of a second-order Sobol' study (``S2, S2_conf`` over
    ``factor`` x ``factor_j`` x ``output``). Cells show S2 ± its confidence half-width; the
    colour scale is symmetric about 0 (small negative values are estimation noise).
    """
    _check_output(indices, output, ("S2",))
    part = indices.sel(output=output)
    names = [str(f) for f in part["factor"].values]
    ax = new_axes(ax, figsize=(3.4 + 1.1 * len(names), 2.2 + 0.9 * len(names)))
    s2 = np.asarray(part["S2"].transpose("factor", "factor_j").values, dtype=float)
    conf = (
        np.asarray(part["S2_conf"].transpose("factor", "factor_j").values, dtype=float)
        if "S2_conf" in part.data_vars
        else np.full_like(s2, np.nan)
    )
    finite = np.abs(s2[np.isfinite(s2)])
    limit = max(float(finite.max()) if finite.size else 0.0, 0.05)
    image = ax.imshow(np.ma.masked_invalid(s2), cmap="RdBu_r", vmin=-limit, vmax=limit)
    labels = [factor_name(n) for n in names]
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
                    ax.text(
                        j,
                        i,
                        text,
                        ha="center",
                        va="center",
                        fontsize=8,
                        color="white" if dark else "black",
                    )
    unit = unit_text(str(part["S2"].attrs.get("units", "1")))
    ax.figure.colorbar(image, ax=ax, label=f"Second-order Sobol' index S2 [{unit}]", shrink=0.85)
    set_title(ax, f"Second-order Sobol' indices\n{_output_long_name(indices, output)}", fontsize=9)
    return ax


def plot_sobol_convergence(convergence: xr.Dataset, output: str, *, ax: Axes | None = None) -> Axes:
    """S1 (dashed) and ST (solid) of every factor of one output against the number of base
    samples N, each with its bootstrap interval as a band; with a single N (a design too
    small for two power-of-two prefixes), the text "one N: no convergence to show" instead.

    ``convergence`` is the ``convergence.nc`` of a Sobol' study (``S1, S1_conf, ST, ST_conf``
    over ``n_base`` x ``factor`` x ``output``, :func:`recoil_uq.study.convergence.
    sobol_convergence`); N on a base-2 logarithmic axis. The stop reason of an automatically
    stopped study is in the title.
    """
    _check_output(convergence, output, ("S1", "S1_conf", "ST", "ST_conf"))
    ax = new_axes(ax)
    part = convergence.sel(output=output)
    n = np.asarray(convergence["n_base"].values, dtype=float)
    if n.size < 2:  # one point per index is no convergence: say so instead of drawing dots
        only = f" (N = {n[0]:g})" if n.size else ""
        ax.text(
            0.5,
            0.5,
            f"one N{only}: no convergence to show",
            transform=ax.transAxes,
            ha="center",
            va="center",
            fontsize=10,
            color="0.3",
        )
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_xlabel("Number of base samples N")
        set_title(
            ax,
            f"Convergence of the Sobol' indices: {_output_long_name(convergence, output)}",
            fontsize=9,
        )
        return ax
    for k, factor in enumerate(str(f) for f in part["factor"].values):
        colour = f"C{k % 10}"
        for key, style in (("ST", "-"), ("S1", "--")):
            values = np.asarray(part[key].sel(factor=factor).values, dtype=float)
            conf = np.asarray(part[f"{key}_conf"].sel(factor=factor).values, dtype=float)
            ax.plot(
                n,
                values,
                style,
                color=colour,
                marker="o",
                markersize=3,
                label=f"{key} {factor_name(factor)}" if key == "ST" else None,
            )
            ax.fill_between(n, values - conf, values + conf, color=colour, alpha=0.12, linewidth=0)
    ax.set_xscale("log", base=2)
    ax.axhline(0.0, color="0.4", linewidth=0.8)
    level = convergence.attrs.get("conf_level")
    band = f"; bands ± {float(level):.0%} interval" if level is not None else ""
    ax.set_xlabel(f"Number of base samples N (ST solid, S1 dashed{band})")
    ax.set_ylabel("Sobol' index [–]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="best", ncol=2)
    reason = convergence.attrs.get("stop_reason")
    stop = {
        "ci_width": f"; stopped: every interval ≤ {convergence.attrs.get('stop_ci_width')}",
        "max_n": "; stopped at max_n before converging",
    }.get(reason, "")
    set_title(
        ax,
        f"Convergence of the Sobol' indices: {_output_long_name(convergence, output)}{stop}",
        fontsize=9,
    )
    return ax
