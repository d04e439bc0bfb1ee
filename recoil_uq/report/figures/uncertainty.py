"""Uncertainty studies: histogram and CDF of an output, P(collision) with its Wilson
interval."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import xarray as xr
from matplotlib.axes import Axes
from matplotlib.ticker import MaxNLocator

from recoil_uq.errors import ReportError
from recoil_uq.model.metrics import succeeded
from recoil_uq.report.figures.common import (
    MAX_COLOUR,
    MIN_COLOUR,
    axis_label,
    collision_margin,
    display_unit,
    factor_name,
    margin_line,
    new_axes,
    sentence,
    set_title,
    var_label,
)

__all__ = ["plot_histogram", "plot_cdf", "plot_collision_probability", "plot_rsa_cdfs"]


def _run_values(results: xr.Dataset, output: str) -> tuple[np.ndarray, int]:
    """Values of ``output`` of the successful runs, and how many runs were left out."""
    if output not in results.data_vars or results[output].dims != ("sample",):
        raise ReportError(
            f"{output!r} is not a per-run output of the results; available: "
            + ", ".join(n for n, v in results.data_vars.items() if v.dims == ("sample",))
        )
    values = np.asarray(results[output].values, dtype=float)
    ok = np.isfinite(values) & succeeded(results)
    if ok.sum() == 0:
        raise ReportError(f"no successful run has a finite {output!r}")
    return values[ok], int((~ok).sum())


def _statistics_for(statistics: xr.Dataset | None, output: str) -> xr.Dataset | None:
    if statistics is None or "output" not in statistics.dims:
        return None
    if output not in [str(o) for o in statistics["output"].values]:
        return None
    return statistics.sel(output=output)


def _runs_text(n: int, left_out: int) -> str:
    return f"{n} runs" + (f" ({left_out} failed, left out)" if left_out else "")


def plot_histogram(
    results: xr.Dataset,
    output: str = "min_clearance",
    *,
    statistics: xr.Dataset | None = None,
    ax: Axes | None = None,
    bins: int | str = "auto",
) -> Axes:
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
    ax = new_axes(ax)
    scale, xlabel = var_label(var, values)
    ax.hist(values * scale, bins=bins, color="tab:blue", alpha=0.75, edgecolor="white")
    stats = _statistics_for(statistics, output)
    if stats is not None:
        ax.axvline(
            float(stats["mean"].values) * scale,
            color="black",
            linewidth=1.5,
            label=f"mean {float(stats['mean'].values) * scale:.3g}",
        )
        if "quantiles" in stats.data_vars:
            for _q, value in zip(stats["quantile"].values, stats["quantiles"].values):
                ax.axvline(float(value) * scale, color="black", linestyle=":", linewidth=1.0)
            qs = ", ".join(f"{float(q):g}" for q in stats["quantile"].values)
            ax.plot([], [], color="black", linestyle=":", label=f"quantiles {qs}")
    if output == "min_clearance":
        margin_line(ax, collision_margin(statistics, results) * scale, vertical=True)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("Number of runs [–]")
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax.grid(True, alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    set_title(
        ax,
        f"{sentence(str(var.attrs.get('long_name', output)))}: {_runs_text(values.size, left_out)}",
        fontsize=9,
    )
    return ax


def plot_cdf(
    results: xr.Dataset,
    output: str = "min_clearance",
    *,
    statistics: xr.Dataset | None = None,
    ax: Axes | None = None,
) -> Axes:
    """Empirical cumulative distribution of one output over the runs of an uncertainty study.

    Input as :func:`plot_histogram`. With ``statistics`` the quantiles are marked, and for
    ``min_clearance`` P(collision) with its Wilson interval is drawn at the collision margin
    (where the CDF gives the probability of a clearance below the margin).
    """
    values, left_out = _run_values(results, output)
    var = results[output]
    ax = new_axes(ax)
    scale, xlabel = var_label(var, values)
    ax.ecdf(values * scale, color="tab:blue", linewidth=1.5, label="empirical CDF")
    stats = _statistics_for(statistics, output)
    if stats is not None and "quantiles" in stats.data_vars:
        ax.plot(
            np.asarray(stats["quantiles"].values, dtype=float) * scale,
            np.asarray(stats["quantile"].values, dtype=float),
            "o",
            color="black",
            markersize=4,
            label="quantiles",
        )
    if output == "min_clearance":
        margin = collision_margin(statistics, results)
        margin_line(ax, margin * scale, vertical=True)
        if statistics is not None and "collision_probability" in statistics.data_vars:
            p = float(statistics["collision_probability"].values)
            low = float(statistics["collision_probability_low"].values)
            high = float(statistics["collision_probability_high"].values)
            ax.errorbar(
                [margin * scale],
                [p],
                yerr=[[p - low], [high - p]],
                fmt="D",
                color=MIN_COLOUR,
                capsize=4,
                label=f"P(collision) = {p:.3g} [{low:.3g}, {high:.3g}]",
            )
    ax.set_xlabel(xlabel)
    ax.set_ylabel("Cumulative probability [–]")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    set_title(
        ax,
        f"{sentence(str(var.attrs.get('long_name', output)))}: {_runs_text(values.size, left_out)}",
        fontsize=9,
    )
    return ax


def plot_collision_probability(
    statistics: xr.Dataset | Mapping[str, xr.Dataset], *, ax: Axes | None = None
) -> Axes:
    """P(collision) with its Wilson score interval, for one study or several side by side.

    ``statistics`` is the ``indices.nc`` of an uncertainty study (``collision_probability``,
    ``collision_probability_low`` / ``_high``, ``n_collisions``, attribute
    ``collision_margin``), or a mapping from a label to such datasets (one row each, in the
    mapping's order). Rows name their collision margin when the studies' margins differ.
    """
    studies = (
        {str(statistics.attrs.get("study_name", "study")): statistics}
        if isinstance(statistics, xr.Dataset)
        else dict(statistics)
    )
    if not studies:
        raise ReportError("give at least one uncertainty analysis")
    for label, ds in studies.items():
        if "collision_probability" not in ds.data_vars:
            raise ReportError(
                f"{label}: no collision_probability (not the indices.nc of an "
                "uncertainty study with min_clearance)"
            )
    margins = {label: collision_margin(ds) for label, ds in studies.items()}
    same_margin = len(set(margins.values())) == 1
    ax = new_axes(ax, figsize=(7.0, 1.6 + 0.65 * len(studies)))
    highs = []
    for row, (label, ds) in enumerate(studies.items()):  # noqa: B007
        p = float(ds["collision_probability"].values)
        low = float(ds["collision_probability_low"].values)
        high = float(ds["collision_probability_high"].values)
        highs.append(high)
        ax.errorbar(
            [p],
            [row],
            xerr=[[p - low], [high - p]],
            fmt="o",
            color=MIN_COLOUR,
            ecolor=MIN_COLOUR,
            capsize=5,
            markersize=7,
        )
        k = int(ds["n_collisions"].values) if "n_collisions" in ds.data_vars else None
        n = ds.attrs.get("n_used")
        counts = f"{k}/{n} runs; " if k is not None and n is not None else ""
        level = ds.attrs.get("conf_level")
        level = f"{float(level):.0%} " if level is not None else ""
        ax.annotate(
            f"P = {p:.3g} ({counts}{level}Wilson [{low:.3g}, {high:.3g}])",
            (p, row),
            xytext=(0, 10),
            textcoords="offset points",
            fontsize=8,
            ha="right" if p > 0.6 else ("left" if p < 0.2 else "center"),
        )
    labels = (
        list(studies)
        if same_margin
        else [f"{label}\n(margin {margins[label]:g} m)" for label in studies]
    )
    ax.set_yticks(np.arange(len(studies)), labels)
    ax.set_ylim(len(studies) - 0.4, -0.7)
    right = 1.0 if max(highs) > 0.5 else min(1.0, 1.3 * max(highs) + 1e-3)
    ax.set_xlim(-0.02 * right, right * 1.02)
    if same_margin:
        first = next(iter(studies.values()))
        ax.set_xlabel(axis_label("collision_probability", first["collision_probability"].attrs))
    else:
        ax.set_xlabel("Probability of collision P(min_clearance < margin) [–]")
    ax.grid(True, axis="x", alpha=0.3)
    return ax


def plot_rsa_cdfs(regional: xr.Dataset, factor: str, *, ax: Axes | None = None) -> Axes:
    """Regional sensitivity of a pass/fail outcome: the empirical CDFs of one factor over the
    safe and over the unsafe runs.

    ``regional`` is the ``regional.nc`` of an uncertainty study with ``analysis.rsa``
    (``ecdf_value``, ``ecdf_safe``, ``ecdf_unsafe`` over ``ecdf_level`` x ``factor``,
    :func:`recoil_uq.study.analysis.regional_sensitivity`). Curves that coincide: the factor
    does not decide pass or fail; curves far apart: it does (the title gives their largest
    distance, the Smirnov statistic, and its p-value).
    """
    for name in ("ecdf_value", "ecdf_safe", "ecdf_unsafe"):
        if name not in regional.data_vars:
            raise ReportError(
                f"the dataset has no {name!r}; expected the regional.nc of a "
                "study with analysis.rsa = true"
            )
    factors = [str(f) for f in regional["factor"].values]
    if factor not in factors:
        raise ReportError(
            f"factor {factor!r} is not in the regional analysis; available: {', '.join(factors)}"
        )
    ax = new_axes(ax)
    part = regional.sel(factor=factor)
    unit = str(part["factor_units"].values) if "factor_units" in part.coords else ""
    scale, shown = display_unit(factor, {"units": unit})
    x = np.asarray(part["ecdf_value"].values, dtype=float) * scale
    rule = regional.attrs.get("rsa_rule", "unsafe")
    for key, colour, label in (
        ("ecdf_safe", MAX_COLOUR, f"safe ({regional.attrs.get('n_safe')} runs)"),
        ("ecdf_unsafe", MIN_COLOUR, f"unsafe: {rule} ({regional.attrs.get('n_unsafe')} runs)"),
    ):
        ax.step(
            x, np.asarray(part[key].values, dtype=float), where="post", color=colour, label=label
        )
    ax.set_xlabel(axis_label(factor, {"units": unit, "long_name": factor_name(factor)}, shown))
    ax.set_ylabel("Empirical CDF")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    ks, p = (float(part[name].values) for name in ("ks_statistic", "ks_pvalue"))
    set_title(
        ax,
        f"Safe and unsafe runs: {factor_name(factor)} (Smirnov distance {ks:.3f}, p = {p:.2g})",
        fontsize=9,
    )
    return ax
