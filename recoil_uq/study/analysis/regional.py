"""What separates safe from unsafe runs of an uncertainty design: regional sensitivity
(Monte Carlo filtering, ``SALib.analyze.rsa`` and the Smirnov test) and Borgonovo's
moment-independent delta indices (``SALib.analyze.delta``), ``OUT/regional.nc``."""

from __future__ import annotations

import contextlib
import copy
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np
import xarray as xr
from SALib.analyze import delta as _salib_delta
from SALib.analyze import rsa as _salib_rsa
from scipy.stats import ks_2samp

from recoil_uq.study.analysis.common import (
    AnalysisError,
    FailedPolicy,
    apply_failed_policy,
    check_kind,
    check_results,
    failed_runs,
    labelled_variable,
    note_dropped,
    output_coords,
    select_outputs,
)
from recoil_uq.study.designs import UNCERTAINTY_KINDS, Design, as_generator

__all__ = ["regional_sensitivity", "delta_indices", "ECDF_POINTS", "FAILED"]

#: Failed runs of the regional and delta indices: refuse them (default), or drop them.
FAILED = FailedPolicy(
    "regional and delta", ("refuse", "drop"), "the indices of the successful runs only"
)

#: Points of the empirical CDFs of safe and unsafe samples (probability levels 0 .. 1).
ECDF_POINTS = 101


def _uncertainty_inputs(
    design: Design, results: xr.Dataset, outputs: Sequence[str], failed: str, function: str
) -> tuple[dict, np.ndarray, np.ndarray, list[str]]:
    """SALib problem, factor matrix and mask of the runs used (``failed`` policy), notes."""
    check_kind(design, function, *UNCERTAINTY_KINDS)
    check_results(design, results)
    bad = failed_runs(results, outputs)
    notes = []
    described = apply_failed_policy(FAILED, failed, results, bad)
    if described:
        note_dropped(
            FAILED, f"{described}; the indices use the {int((~bad).sum())} successful runs", notes
        )
    x = design.samples[list(design.factors)].to_numpy(dtype=float)
    problem = {
        "num_vars": len(design.factors),
        "names": list(design.factors),
        "bounds": [[float(c.min()), float(c.max())] for c in x.T],
    }
    return problem, x, ~bad, notes


def _uncertainty_factor_coords(design: Design) -> dict[str, Any]:
    return {
        "factor": ("factor", list(design.factors), {"long_name": "factor"}),
        "factor_units": (
            "factor",
            [design.units.get(f, "") for f in design.factors],
            {"long_name": "unit of each factor"},
        ),
    }


def regional_sensitivity(
    design: Design,
    results: xr.Dataset,
    output: str,
    *,
    threshold: float,
    unsafe: str = "below",
    bins: int = 10,
    failed: str = "refuse",
) -> xr.Dataset:
    """Regional sensitivity (Monte Carlo filtering) of a pass/fail outcome.

    A run is *unsafe* when ``output`` is below (``unsafe="below"``) or above ``threshold``.

    - ``rsa (rsa_bin, factor)``: ``SALib.analyze.rsa`` (target "Y") of ``output``: its range
      is cut into ``bins`` quantile bins and, per bin, the two-sample Cramér-von Mises
      statistic compares the factor's values of the runs in the bin with those of the other
      runs (0: the bin says nothing about the factor; NaN: a bin without variation).
    - ``ks_statistic``, ``ks_pvalue (factor)``: the Smirnov two-sample test
      (``scipy.stats.ks_2samp``) of the factor's values of the safe against the unsafe runs,
      the classical statistic of regional sensitivity analysis (Hornberger and Spear 1981):
      the largest distance between the two empirical CDFs below.
    - ``ecdf_value (ecdf_level, factor)``: the factor's quantiles at ``ECDF_POINTS`` levels
      of all used runs, and ``ecdf_safe``, ``ecdf_unsafe (ecdf_level, factor)``: the
      empirical CDFs of the safe and of the unsafe runs at those values (for the figure).
    """
    if unsafe not in ("below", "above"):
        raise AnalysisError(f"unsafe = {unsafe!r}; allowed: below, above")
    if isinstance(bins, bool) or not isinstance(bins, (int, np.integer)) or bins < 2:
        raise AnalysisError(f"bins = {bins!r} must be an integer >= 2")
    outputs = select_outputs(results, [output])
    problem, x, ok, notes = _uncertainty_inputs(
        design, results, outputs, failed, "regional_sensitivity"
    )
    x = x[ok]
    y = np.asarray(results[output].values, dtype=float)[ok]
    is_unsafe = y < threshold if unsafe == "below" else y > threshold
    si = _salib_rsa.analyze(
        copy.deepcopy(problem), x, y, bins=int(bins), target="Y", print_to_console=False
    )
    g = len(design.factors)
    levels = np.linspace(0.0, 1.0, ECDF_POINTS)
    grid = np.quantile(x, levels, axis=0)
    ks, pvalue = np.full(g, np.nan), np.full(g, np.nan)
    ecdf = {"safe": np.full((ECDF_POINTS, g), np.nan), "unsafe": np.full((ECDF_POINTS, g), np.nan)}
    groups = {"safe": x[~is_unsafe], "unsafe": x[is_unsafe]}
    for j in range(g):
        for name, values in groups.items():
            if len(values):
                ecdf[name][:, j] = np.searchsorted(
                    np.sort(values[:, j]), grid[:, j], side="right"
                ) / len(values)
        if len(groups["safe"]) and len(groups["unsafe"]):
            test = ks_2samp(groups["safe"][:, j], groups["unsafe"][:, j])
            ks[j], pvalue[j] = float(test.statistic), float(test.pvalue)
    if not (len(groups["safe"]) and len(groups["unsafe"])):
        notes.append(
            "every run is "
            + ("unsafe" if is_unsafe.all() else "safe")
            + ": nothing separates; ks and the CDFs of the empty class are NaN"
        )
    unit = str(results[output].attrs.get("units", ""))
    rule = f"{output} {'<' if unsafe == 'below' else '>'} {threshold:g}" + (
        f" {unit}" if unit not in ("", "1") else ""
    )
    data = {
        "rsa": labelled_variable(
            ("rsa_bin", "factor"),
            np.column_stack([si[f] for f in design.factors]),
            "1",
            f"Cramér-von Mises statistic of the factor's values for a quantile "
            f"bin of {output} against the other runs (SALib.analyze.rsa)",
        ),
        "ks_statistic": labelled_variable(
            ("factor",),
            ks,
            "1",
            "Smirnov distance between the factor's "
            f"empirical CDFs of safe and unsafe runs (unsafe: {rule})",
        ),
        "ks_pvalue": labelled_variable(
            ("factor",),
            pvalue,
            "1",
            "p-value of the two-sample Smirnov test (scipy.stats.ks_2samp)",
        ),
        "ecdf_value": labelled_variable(
            ("ecdf_level", "factor"),
            grid,
            "see factor_units",
            "factor value: quantile of all used runs at ecdf_level",
        ),
        "ecdf_safe": labelled_variable(
            ("ecdf_level", "factor"),
            ecdf["safe"],
            "1",
            f"empirical CDF of the factor over the safe runs (not {rule})",
        ),
        "ecdf_unsafe": labelled_variable(
            ("ecdf_level", "factor"),
            ecdf["unsafe"],
            "1",
            f"empirical CDF of the factor over the unsafe runs ({rule})",
        ),
    }
    edges = np.quantile(y, np.append(si["bins"], 1.0))
    coords = {
        **_uncertainty_factor_coords(design),
        "rsa_bin": (
            "rsa_bin",
            np.asarray(si["bins"], dtype=float),
            {"units": "1", "long_name": f"lower probability level of the quantile bin of {output}"},
        ),
        "rsa_bin_low": (
            "rsa_bin",
            edges[:-1],
            {"units": unit, "long_name": f"lower end of the bin [{output}]"},
        ),
        "rsa_bin_high": (
            "rsa_bin",
            edges[1:],
            {"units": unit, "long_name": f"upper end of the bin [{output}]"},
        ),
        "ecdf_level": (
            "ecdf_level",
            levels,
            {"units": "1", "long_name": "probability level of ecdf_value"},
        ),
    }
    attrs = {
        "rsa_output": output,
        "rsa_threshold": float(threshold),
        "rsa_unsafe": unsafe,
        "rsa_rule": rule,
        "rsa_bins": int(bins),
        "n_used": int(ok.sum()),
        "n_unsafe": int(is_unsafe.sum()),
        "n_safe": int((~is_unsafe).sum()),
        "rsa_method": "SALib.analyze.rsa (target Y, Cramér-von Mises); safe/unsafe: "
        "scipy.stats.ks_2samp",
        "rsa_notes": "; ".join(notes),
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


@contextlib.contextmanager
def _salib_global_state():
    """SALib's delta seeds numpy's global generator and changes the warning filters and
    format; put all three back afterwards."""
    state, formatter = np.random.get_state(), warnings.formatwarning
    try:
        with warnings.catch_warnings():
            yield
    finally:
        np.random.set_state(state)
        warnings.formatwarning = formatter


def delta_indices(
    design: Design,
    results: xr.Dataset,
    outputs: Sequence[str] | None = None,
    *,
    num_resamples: int = 10,
    conf_level: float = 0.95,
    failed: str = "refuse",
    seed: int | np.random.SeedSequence | None = None,
) -> xr.Dataset:
    """Borgonovo's moment-independent delta index (``SALib.analyze.delta``, Plischke et al.
    2013 estimator, SALib's ``delta_raw``) of each output, ``delta, delta_conf (factor,
    output)``: the expected shift of the output's density when the factor is fixed, in
    [0, 1]; ``delta_conf`` the half-width of the ``conf_level`` bootstrap interval
    (``num_resamples`` resamples). Needs no variance, so it suits skewed outputs."""
    outputs = select_outputs(results, outputs)
    problem, x, ok, notes = _uncertainty_inputs(design, results, outputs, failed, "delta_indices")
    g, m = len(design.factors), len(outputs)
    value, conf = np.full((g, m), np.nan), np.full((g, m), np.nan)
    # SALib seeds numpy's global generator with `if seed:`, so 0 would not seed: draw a
    # positive int from the study's seed instead.
    salib_seed = int(as_generator(seed).integers(1, 2**31 - 1))
    for k, name in enumerate(outputs):
        y = np.asarray(results[name].values, dtype=float)[ok]
        if np.ptp(y) == 0.0:
            notes.append(f"{name} is constant: its delta indices are undefined (NaN)")
            continue
        with _salib_global_state():
            warnings.simplefilter("ignore")  # SALib's notes are returned in si["notes"]
            si = _salib_delta.analyze(
                copy.deepcopy(problem),
                x[ok],
                y,
                num_resamples=int(num_resamples),
                conf_level=conf_level,
                print_to_console=False,
                seed=salib_seed,
                method="delta",
            )
        value[:, k], conf[:, k] = si["delta_raw"], si["delta_raw_conf"]
        notes.extend(f"{name}, {f}: {note}" for f, note in zip(design.factors, si["notes"]) if note)
    level = f"{conf_level:.0%}"
    data = {
        "delta": labelled_variable(
            ("factor", "output"), value, "1", "Borgonovo's moment-independent delta index"
        ),
        "delta_conf": labelled_variable(
            ("factor", "output"),
            conf,
            "1",
            f"half-width of the {level} bootstrap confidence interval of delta",
        ),
    }
    attrs = {
        "delta_method": "SALib.analyze.delta (delta_raw, Plischke et al. 2013)",
        "delta_num_resamples": int(num_resamples),
        "delta_conf_level": float(conf_level),
        "delta_notes": "; ".join(notes),
    }
    return xr.Dataset(
        data,
        coords={**_uncertainty_factor_coords(design), **output_coords(results, outputs)},
        attrs=attrs,
    )
