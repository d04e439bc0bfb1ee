"""The sea-state operability grid (seastate-spec §7.1): P(unsafe) per Hs × Tp cell with its
Wilson interval, operability and the limiting Hs."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import xarray as xr

from recoil_uq.model.factors import FACTORS
from recoil_uq.study.analysis.common import (
    DEFAULT_QUANTILES,
    AnalysisError,
    FailedPolicy,
    apply_failed_policy,
    check_kind,
    check_policy,
    check_results,
    failed_runs,
    index_list,
    labelled_variable,
    note_dropped,
    output_coords,
    output_unit,
    select_outputs,
    unsafe_runs,
)
from recoil_uq.study.analysis.uncertainty import wilson_score_interval
from recoil_uq.study.designs import Design

__all__ = ["sea_state_statistics", "DEFAULT_UNSAFE_PROBABILITY_LIMIT", "FAILED"]

#: Default P* of a sea-state grid: a cell is operable when the upper Wilson bound is below it.
DEFAULT_UNSAFE_PROBABILITY_LIMIT = 0.01
#: Failed runs of a sea-state grid: refuse them (default), or leave them out of n.
FAILED = FailedPolicy("sea-state grid", ("refuse", "drop"), "probabilities of the successful runs")


def sea_state_statistics(
    design: Design,
    results: xr.Dataset,
    outputs: Sequence[str] | None = None,
    *,
    quantiles: Sequence[float] = DEFAULT_QUANTILES,
    conf_level: float = 0.95,
    unsafe_probability_limit: float = DEFAULT_UNSAFE_PROBABILITY_LIMIT,
    failed: str = "refuse",
) -> xr.Dataset:
    """P(unsafe) per sea state with its Wilson interval, operability and the limiting Hs
    (seastate-spec §7.1).

    Dims ``(significant_wave_height, peak_period)``: ``n_runs``, ``n_failed``, ``n_unsafe``
    (:func:`unsafe_runs`: not ``safe`` in the force balance, else ``collision``),
    ``unsafe_probability`` p̂ = k/(n·m),
    ``unsafe_probability_low/high`` (Eq. 7.1 with n the number of distinct seeds of the cell,
    conservative for m > 1 instants per seed, whose windows are correlated),
    ``operable`` (upper bound < P* = ``unsafe_probability_limit``), ``admissible`` (not
    steeper than the design's limit; other cells are NaN and not operable), ``quantiles``
    of each output on ``(quantile, output, Hs, Tp)``; and
    ``limiting_significant_wave_height(peak_period)``: the largest admissible grid Hs such that
    every admissible cell up to it at that Tp is operable, 0 if none is.

    ``failed="refuse"`` raises on any failed run; ``"drop"`` leaves them out of n.
    """
    check_kind(design, "sea_state_statistics", "sea_state_grid")
    check_results(design, results)
    outputs = select_outputs(results, outputs)
    check_policy(failed, FAILED.policies)
    if not 0.0 < unsafe_probability_limit < 1.0:
        raise AnalysisError(
            f"unsafe_probability_limit = {unsafe_probability_limit!r} must lie in (0, 1)"
        )
    q = np.asarray(quantiles, dtype=float)
    bad = failed_runs(results, outputs)
    described = apply_failed_policy(FAILED, failed, results, bad)
    if described:
        note_dropped(FAILED, f"{described}; left out of the probabilities of their cells")
    settings = design.settings
    heights = np.asarray(settings["grid"]["significant_wave_height"], dtype=float)
    periods = np.asarray(settings["grid"]["peak_period"], dtype=float)
    admissible = np.asarray(settings["admissible"], dtype=bool)
    instants = int(settings["disconnect_instants"])
    shape = admissible.shape
    cell = (
        design.labels["height_index"].to_numpy() * shape[1]
        + design.labels["period_index"].to_numpy()
    )
    ok = ~bad
    unsafe, criterion = unsafe_runs(results)
    unsafe &= ok
    count = lambda mask: np.bincount(cell[mask], minlength=admissible.size).reshape(shape)  # noqa: E731
    n_runs, n_used, n_unsafe = count(np.ones_like(ok)), count(ok), count(unsafe)
    seeds = np.zeros(admissible.size)  # distinct seeds with a successful run, per cell
    realisation = design.labels["realisation"].to_numpy()
    pairs = np.unique(np.stack([cell[ok], realisation[ok]]), axis=1)
    np.add.at(seeds, pairs[0], 1.0)
    seeds = seeds.reshape(shape)
    with np.errstate(invalid="ignore", divide="ignore"):
        p_hat = np.where(n_used > 0, n_unsafe / n_used, np.nan)
    low, high = wilson_score_interval(p_hat, seeds, conf_level)
    low, high = (np.where(admissible & (n_used > 0), x, np.nan) for x in (low, high))
    p_hat = np.where(admissible, p_hat, np.nan)
    operable = admissible & (high < unsafe_probability_limit)
    table = np.full((q.size, len(outputs)) + shape, np.nan)
    for k, name in enumerate(outputs):
        values = np.asarray(results[name].values, dtype=float)
        for c in np.unique(cell[ok]):
            table[:, k, c // shape[1], c % shape[1]] = np.quantile(values[ok & (cell == c)], q)
    limiting = np.zeros(periods.size)
    for b in range(periods.size):
        for a in range(heights.size):
            if not admissible[a, b]:
                continue
            if not operable[a, b]:
                break
            limiting[b] = heights[a]
    level = f"{conf_level:.0%}"
    dims = ("significant_wave_height", "peak_period")
    data = {
        "n_runs": labelled_variable(dims, n_runs, "1", "runs of the cell"),
        "n_failed": labelled_variable(
            dims, n_runs - n_used, "1", "failed runs of the cell (left out)"
        ),
        "n_unsafe": labelled_variable(dims, n_unsafe, "1", f"unsafe runs ({criterion})"),
        "unsafe_probability": labelled_variable(dims, p_hat, "1", f"P(unsafe) = P({criterion})"),
        "unsafe_probability_low": labelled_variable(
            dims, low, "1", f"lower end of the {level} Wilson score interval of P(unsafe)"
        ),
        "unsafe_probability_high": labelled_variable(
            dims, high, "1", f"upper end of the {level} Wilson score interval of P(unsafe)"
        ),
        "operable": labelled_variable(
            dims, operable, "1", f"upper bound of P(unsafe) below {unsafe_probability_limit:g}"
        ),
        "admissible": labelled_variable(
            dims, admissible, "1", f"sea state not steeper than {settings['max_steepness']:g} (run)"
        ),
        "quantiles": labelled_variable(
            ("quantile", "output") + dims,
            table,
            output_unit(results, outputs),
            "empirical quantiles per cell (linear interpolation)",
        ),
        "limiting_significant_wave_height": labelled_variable(
            ("peak_period",),
            limiting,
            "m",
            "largest Hs up to which every admissible cell is operable (0: none)",
        ),
    }
    coords = {
        "significant_wave_height": (
            "significant_wave_height",
            heights,
            {"units": "m", "long_name": FACTORS["significant_wave_height"].long_name},
        ),
        "peak_period": (
            "peak_period",
            periods,
            {"units": "s", "long_name": FACTORS["peak_period"].long_name},
        ),
        "quantile": ("quantile", q, {"units": "1", "long_name": "probability level"}),
        **output_coords(results, outputs),
    }
    attrs = {
        "kind": "sea_state_grid",
        "n_runs": len(design),
        "n_failed": int(bad.sum()),
        "failed_samples": index_list(bad),
        "failed_policy": failed,
        "conf_level": float(conf_level),
        "unsafe_probability_limit": float(unsafe_probability_limit),
        "unsafe_criterion": criterion,
        "unsafe_interval": "Wilson score, n = seeds",
        "realisations": int(settings["realisations"]),
        "disconnect_instants": instants,
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)
