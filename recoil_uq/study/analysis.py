"""Sensitivity indices and uncertainty statistics of study results (the only module using
SALib analyzers).

:func:`analyze` takes the :class:`~recoil_uq.designs.Design` that produced the runs and the
results Dataset (dim ``sample``, one scalar variable per metric, optional ``status``) and
returns a labelled ``xarray.Dataset`` (what the runner stores as ``OUT/indices.nc``):

- Sobol' designs: ``S1, S1_conf, ST, ST_conf`` (``factor`` x ``output``) and, when second order
  is analysed, ``S2, S2_conf`` (``factor`` x ``factor_j`` x ``output``, symmetric, NaN on the
  diagonal). ``factor`` holds factor names or group names.
- Morris designs: ``mu, mu_star, mu_star_conf, sigma`` (``factor`` x ``output``).
- Monte Carlo / Latin hypercube designs: ``mean, mean_conf, std, minimum, maximum``
  (``output``), ``quantiles`` (``quantile`` x ``output``) and, when the results hold
  ``min_clearance``, the probability of collision P(min_clearance < margin) with its Wilson
  score interval; when they hold ``safe`` (force balance), P(unsafe) and P(fail) per
  acceptance check (dim ``check``) with their Wilson intervals (:func:`acceptance_probabilities`).
- Sweeps and grids: the outputs re-labelled by sweep / laid out on the grid, for plotting.

A run has *failed* when its ``status`` is not ``"ok"`` or one of the analysed metrics is not
finite. Sobol' refuses failed runs unless told to drop whole Saltelli blocks; Morris drops the
trajectories that hold them; uncertainty statistics refuse unless told to drop failed runs.
What was dropped is recorded in the attributes and logged (logger ``recoil_uq.analysis``).

References
----------
.. [1] A. Saltelli et al., "Variance based sensitivity analysis of model output. Design and
   estimator for the total sensitivity index", Comput. Phys. Commun. 181 (2010) 259-270,
   doi:10.1016/j.cpc.2009.09.018
.. [2] F. Campolongo, J. Cariboni, A. Saltelli, "An effective screening design for sensitivity
   analysis of large models", Environ. Model. Softw. 22 (2007) 1509-1518,
   doi:10.1016/j.envsoft.2006.10.004
.. [3] E. B. Wilson, "Probable inference, the law of succession, and statistical inference",
   J. Am. Stat. Assoc. 22 (1927) 209-212, doi:10.1080/01621459.1927.10502953
"""

from __future__ import annotations

import contextlib
import copy
import logging
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np
import xarray as xr
from SALib.analyze import delta as _salib_delta
from SALib.analyze import morris as _salib_morris
from SALib.analyze import rsa as _salib_rsa
from SALib.analyze import sobol as _salib_sobol
from scipy.stats import binomtest, ks_2samp, norm

from recoil_uq.errors import StudyError
from recoil_uq.model.factors import FACTORS
from recoil_uq.model.metrics import CHECKS, succeeded
from recoil_uq.study.designs import DNV_LEVEL, UNCERTAINTY_KINDS, Design, as_generator

__all__ = [
    "analyze",
    "sobol_indices",
    "morris_indices",
    "uncertainty_statistics",
    "regional_sensitivity",
    "delta_indices",
    "ECDF_POINTS",
    "sweep_summary",
    "grid_summary",
    "sweep_tables",
    "failed_runs",
    "wilson_interval",
    "wilson_score_interval",
    "sea_state_statistics",
    "acceptance_probabilities",
    "unsafe_runs",
    "SAFE_VARIABLE",
    "UNSAFE_VARIABLE",
    "SKIPPED_STATUS",
    "DEFAULT_QUANTILES",
    "DEFAULT_UNSAFE_PROBABILITY_LIMIT",
    "FAILED_POLICIES",
    "AnalysisError",
]

#: The per-run flags that decide whether a run of a sea-state grid is "unsafe" (seastate-spec
#: §6, issue 13): a run that fails an acceptance check of the force balance (``safe`` false),
#: else, in the paper's formulation (no checks), a ``collision``.
SAFE_VARIABLE = "safe"
#: ``status`` of a grid cell a heave bound skipped (seastate-spec §7.3): no run was made.
SKIPPED_STATUS = "outside heave bound"
UNSAFE_VARIABLE = "collision"


def unsafe_runs(results: xr.Dataset) -> tuple[np.ndarray, str]:
    """The unsafe mask over ``sample`` and its criterion in words (see :data:`SAFE_VARIABLE`)."""
    if SAFE_VARIABLE in results.data_vars:
        return ~np.asarray(results[SAFE_VARIABLE].values, dtype=bool), "not safe"
    if UNSAFE_VARIABLE in results.data_vars:
        return np.asarray(results[UNSAFE_VARIABLE].values, dtype=bool), UNSAFE_VARIABLE
    raise AnalysisError(
        f"results hold neither {SAFE_VARIABLE!r} nor {UNSAFE_VARIABLE!r} to count unsafe runs"
    )


class AnalysisError(StudyError):
    """The stored results cannot be analysed as asked (e.g. failed runs under ``refuse``)."""


logger = logging.getLogger(__name__)

DEFAULT_QUANTILES = (0.05, 0.25, 0.5, 0.75, 0.95)
#: Failed-run policies of each analysis; the first one is the default.
FAILED_POLICIES: dict[str, tuple[str, ...]] = {
    "sobol": ("refuse", "drop_blocks"),
    "morris": ("drop_trajectories", "refuse"),
    "monte_carlo": ("refuse", "drop"),
    "latin_hypercube": ("refuse", "drop"),
    "sea_state_grid": ("refuse", "drop"),
}
#: Default P* of a sea-state grid: a cell is operable when the upper Wilson bound is below it.
DEFAULT_UNSAFE_PROBABILITY_LIMIT = 0.01
_MAX_LISTED = 20


def analyze(
    design: Design, results: xr.Dataset, outputs: Sequence[str] | None = None, **options: Any
) -> xr.Dataset:
    """Indices or statistics of ``results`` for the kind of ``design``.

    Parameters
    ----------
    design : Design
        The design whose runs produced ``results`` (row ``i`` of ``design.samples`` is
        position ``i`` along ``sample``).
    results : xarray.Dataset
        Dim ``sample``; one variable per metric; optional ``status`` (str, ``"ok"`` when the
        run succeeded). Factor coordinates, when present, must match ``design.samples``.
    outputs : sequence of str, optional
        Metrics to analyse; default every float variable with dims ``("sample",)``.
    **options
        Passed to :func:`sobol_indices`, :func:`morris_indices`,
        :func:`uncertainty_statistics`, :func:`sweep_summary` or :func:`grid_summary`
        (``Study.analysis_options`` holds the right ones).
    """
    functions = {
        "sobol": sobol_indices,
        "morris": morris_indices,
        "sweep": sweep_summary,
        "grid": grid_summary,
        "sea_state_grid": sea_state_statistics,
        **{k: uncertainty_statistics for k in UNCERTAINTY_KINDS},
    }
    if design.kind not in functions:
        raise AnalysisError(f"unknown design kind {design.kind!r}")
    return functions[design.kind](design, results, outputs, **options)


# --------------------------------------------------------------------------------------------
# shared checks


def _select_outputs(results: xr.Dataset, outputs: Sequence[str] | None) -> list[str]:
    if outputs is None:
        chosen = [
            name
            for name, var in results.data_vars.items()
            if var.dims == ("sample",) and np.issubdtype(var.dtype, np.floating)
        ]
        if not chosen:
            raise AnalysisError("results hold no float variable along 'sample' to analyse")
        return chosen
    if isinstance(outputs, str):
        outputs = [outputs]
    chosen = list(outputs)
    for name in chosen:
        if name not in results.data_vars:
            raise AnalysisError(
                f"output {name!r} is not in the results; available: "
                f"{', '.join(map(str, results.data_vars))}"
            )
        if results[name].dims != ("sample",):
            raise AnalysisError(
                f"output {name!r} has dims {results[name].dims}, expected ('sample',)"
            )
    if not chosen:
        raise AnalysisError("give at least one output")
    return chosen


def _check_results(design: Design, results: xr.Dataset) -> None:
    if "sample" not in results.dims:
        raise AnalysisError("results have no 'sample' dimension")
    n = results.sizes["sample"]
    if n != len(design.samples):
        raise AnalysisError(
            f"results have {n} samples but the {design.kind} design has {len(design.samples)} runs"
        )
    for name in design.samples.columns:
        if name in results.variables and results[name].dims == ("sample",):
            given = np.asarray(results[name].values, dtype=float)
            expected = design.samples[name].to_numpy()
            if not np.allclose(given, expected, rtol=1e-12, atol=0.0):
                first = int(np.flatnonzero(~np.isclose(given, expected, rtol=1e-12, atol=0.0))[0])
                raise AnalysisError(
                    f"results do not belong to this design: {name!r} of sample "
                    f"{first} is {given[first]!r}, the design has "
                    f"{expected[first]!r}"
                )


def failed_runs(results: xr.Dataset, outputs: Sequence[str]) -> np.ndarray:
    """Boolean mask over ``sample``: status not ``"ok"`` or a non-finite value in ``outputs``."""
    bad = ~succeeded(results)
    for name in outputs:
        bad |= ~np.isfinite(np.asarray(results[name].values, dtype=float))
    return bad


def _describe_failed(results: xr.Dataset, bad: np.ndarray) -> str:
    indices = np.flatnonzero(bad)
    listed = ", ".join(str(i) for i in indices[:_MAX_LISTED])
    if indices.size > _MAX_LISTED:
        listed += f", ... ({indices.size - _MAX_LISTED} more)"
    text = f"{indices.size} of {bad.size} runs failed (samples {listed})"
    if "status" in results.variables:
        reasons = sorted(set(np.asarray(results["status"].values).astype(str)[indices]) - {"ok"})
        if reasons:
            text += f"; status: {'; '.join(reasons[:5])}"
    return text


def _index_list(mask: np.ndarray) -> str:
    return ", ".join(str(i) for i in np.flatnonzero(mask))


def _output_coords(results: xr.Dataset, outputs: Sequence[str]) -> dict[str, Any]:
    units = [str(results[name].attrs.get("units", "")) for name in outputs]
    names = [str(results[name].attrs.get("long_name", name)) for name in outputs]
    return {
        "output": ("output", list(outputs), {"long_name": "analysed output"}),
        "output_units": ("output", units, {"long_name": "unit of each output"}),
        "output_long_name": ("output", names, {"long_name": "meaning of each output"}),
    }


def _output_unit(results: xr.Dataset, outputs: Sequence[str]) -> str:
    """The common unit of ``outputs``, or a pointer to the per-output units."""
    units = {str(results[name].attrs.get("units", "")) for name in outputs}
    return units.pop() if len(units) == 1 else "see output_units"


def _factor_coords(design: Design) -> dict[str, Any]:
    groups = design.settings["groups"]
    members = design.settings["members"]
    return {
        "factor": ("factor", list(groups), {"long_name": "factor or group of factors"}),
        "factor_members": (
            "factor",
            [", ".join(members[g]) for g in groups],
            {"long_name": "factors of each group"},
        ),
    }


def _check_policy(failed: str, kind: str) -> None:
    if failed not in FAILED_POLICIES[kind]:
        raise AnalysisError(f"failed = {failed!r}; allowed: {', '.join(FAILED_POLICIES[kind])}")


def labelled_variable(dims: tuple[str, ...], data: Any, units: str, long_name: str) -> xr.Variable:
    """An ``xarray.Variable`` with its ``units`` and ``long_name``."""
    return xr.Variable(dims, np.asarray(data), {"units": units, "long_name": long_name})


# --------------------------------------------------------------------------------------------
# Sobol'


def sobol_indices(
    design: Design,
    results: xr.Dataset,
    outputs: Sequence[str] | None = None,
    *,
    calc_second_order: bool | None = None,
    conf_level: float = 0.95,
    num_resamples: int = 100,
    failed: str = "refuse",
    seed: int | np.random.SeedSequence | None = None,
    keep_resamples: bool = False,
) -> xr.Dataset:
    """First, total and (optionally) second-order Sobol' indices (``SALib.analyze.sobol``).

    Estimators: Saltelli et al. 2010 [1]_ for S1 and the Jansen form for ST, Saltelli 2002 for
    S2, each normalised by the sample variance of A and B; ``*_conf`` are half-widths of the
    ``conf_level`` bootstrap intervals (``num_resamples`` resamples of the base samples,
    normal approximation).

    Parameters
    ----------
    calc_second_order : bool, optional
        Default: what the design sampled. True on a design without the BA matrices raises;
        False on one with them analyses only the A, AB and B rows.
    failed : {"refuse", "drop_blocks"}
        ``"refuse"`` raises a ValueError listing the failed runs. ``"drop_blocks"`` drops every
        Saltelli block (the G + 2 or 2 G + 2 runs built from one base pair) that holds a failed
        run and analyses the rest; the estimators stay valid for the kept blocks, which are an
        unbiased subsample only when failures do not depend on the factor values.
    seed : int, SeedSequence or None
        Seed of the bootstrap (the same for every output).
    keep_resamples : bool
        Also return ``S1_resamples`` and ``ST_resamples`` (``resample`` x ``factor`` x
        ``output``): the estimates on each bootstrap resample (SALib's ``keep_resamples``;
        the same resampled base samples for every factor, so a resample gives a whole
        ranking). The indices and intervals are the same either way.
    """
    if design.kind != "sobol":
        raise AnalysisError(f"sobol_indices needs a sobol design, got {design.kind!r}")
    _check_results(design, results)
    outputs = _select_outputs(results, outputs)
    sampled = bool(design.settings["second_order"])
    calc = sampled if calc_second_order is None else bool(calc_second_order)
    if calc and not sampled:
        raise AnalysisError(
            "calc_second_order=True but the design has no second-order samples "
            "(build it with second_order=True)"
        )
    _check_policy(failed, "sobol")
    groups = design.settings["groups"]
    step = 2 * len(groups) + 2 if sampled else len(groups) + 2
    n_blocks = len(design) // step
    bad = failed_runs(results, outputs)
    keep_block = np.ones(n_blocks, dtype=bool)
    notes = []
    if bad.any():
        described = _describe_failed(results, bad)
        if failed == "refuse":
            raise AnalysisError(
                f"Sobol' indices need every run: {described}. Fix the failing "
                'runs, or set analysis failed = "drop_blocks" (unbiased only if '
                "failures do not depend on the factor values)"
            )
        keep_block = ~bad.reshape(n_blocks, step).any(axis=1)
        if keep_block.sum() < 2:
            raise AnalysisError(f"{described}; fewer than 2 Saltelli blocks are left")
        notes.append(
            f"{described}; dropped {n_blocks - keep_block.sum()} of {n_blocks} Saltelli blocks"
        )
        logger.warning("Sobol' analysis: %s", notes[-1])
    rows = np.repeat(keep_block, step)
    if sampled and not calc:
        rows &= design.labels["matrix"].to_numpy() != "BA"
    n_used = int(keep_block.sum())

    g, m = len(groups), len(outputs)
    s1, s1c, st, stc = (np.full((g, m), np.nan) for _ in range(4))
    s2, s2c = np.full((g, g, m), np.nan), np.full((g, g, m), np.nan)
    s1r, str_ = (np.full((int(num_resamples), g, m), np.nan) for _ in range(2))
    for k, name in enumerate(outputs):
        y = np.asarray(results[name].values, dtype=float)[rows]
        if np.ptp(y) == 0.0:
            notes.append(f"{name} is constant: its indices are undefined (NaN)")
            continue
        si = _salib_sobol.analyze(
            copy.deepcopy(design.problem),
            y,
            calc_second_order=calc,
            num_resamples=int(num_resamples),
            conf_level=conf_level,
            print_to_console=False,
            seed=as_generator(seed),
            keep_resamples=bool(keep_resamples),
        )
        s1[:, k], s1c[:, k] = si["S1"], si["S1_conf"]
        st[:, k], stc[:, k] = si["ST"], si["ST_conf"]
        if keep_resamples:
            s1r[:, :, k], str_[:, :, k] = si["S1_conf_all"], si["ST_conf_all"]
        if calc:
            upper = np.triu(np.ones((g, g), dtype=bool), 1)
            for target, key in ((s2, "S2"), (s2c, "S2_conf")):
                values = np.where(upper, np.asarray(si[key], dtype=float), np.nan)
                target[:, :, k] = np.where(upper, values, values.T)

    level = f"{conf_level:.0%}"
    data = {
        "S1": labelled_variable(("factor", "output"), s1, "1", "first-order Sobol' index"),
        "S1_conf": labelled_variable(
            ("factor", "output"),
            s1c,
            "1",
            f"half-width of the {level} bootstrap confidence interval of S1",
        ),
        "ST": labelled_variable(("factor", "output"), st, "1", "total-order Sobol' index"),
        "ST_conf": labelled_variable(
            ("factor", "output"),
            stc,
            "1",
            f"half-width of the {level} bootstrap confidence interval of ST",
        ),
    }
    coords = {**_factor_coords(design), **_output_coords(results, outputs)}
    if calc:
        data["S2"] = labelled_variable(
            ("factor", "factor_j", "output"), s2, "1", "second-order Sobol' index (symmetric)"
        )
        data["S2_conf"] = labelled_variable(
            ("factor", "factor_j", "output"),
            s2c,
            "1",
            f"half-width of the {level} bootstrap confidence interval of S2",
        )
        coords["factor_j"] = (
            "factor_j",
            list(groups),
            {"long_name": "second factor or group of a pair"},
        )
    if keep_resamples:
        for key, values in (("S1", s1r), ("ST", str_)):
            data[f"{key}_resamples"] = labelled_variable(
                ("resample", "factor", "output"), values, "1", f"{key} on each bootstrap resample"
            )
    attrs = {
        "kind": "sobol",
        "method": "Saltelli 2010 / Jansen estimators (SALib.analyze.sobol)",
        "n_runs": len(design),
        "n_base_samples": int(design.settings["n"]),
        "n_blocks_used": n_used,
        "n_failed": int(bad.sum()),
        "failed_samples": _index_list(bad),
        "failed_policy": failed,
        "second_order_sampled": int(sampled),
        "second_order_analysed": int(calc),
        "conf_level": float(conf_level),
        "num_resamples": int(num_resamples),
        "notes": "; ".join(notes),
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


# --------------------------------------------------------------------------------------------
# Morris


def morris_indices(
    design: Design,
    results: xr.Dataset,
    outputs: Sequence[str] | None = None,
    *,
    conf_level: float = 0.95,
    num_resamples: int = 100,
    failed: str = "drop_trajectories",
    seed: int | np.random.SeedSequence | None = None,
) -> xr.Dataset:
    """Morris elementary-effect statistics (``SALib.analyze.morris``).

    An elementary effect is the change of the output when a factor (group) moves by
    Δ = levels / (2 (levels - 1)) of its range, divided by Δ: the output change over the
    factor's whole range, linearly extrapolated, in the output's unit. ``mu`` is its mean,
    ``mu_star`` the mean of its absolute value [2]_, ``sigma`` its standard deviation (NaN for
    groups of several factors, as SALib gives), ``mu_star_conf`` the half-width of the
    ``conf_level`` bootstrap interval of ``mu_star``.

    Parameters
    ----------
    failed : {"drop_trajectories", "refuse"}
        ``"drop_trajectories"`` drops the trajectories that hold a failed run (trajectories
        are independent, so the rest stay a valid Morris sample if failures do not depend on
        the factor values); at least 2 must remain. ``"refuse"`` raises.
    """
    if design.kind != "morris":
        raise AnalysisError(f"morris_indices needs a morris design, got {design.kind!r}")
    _check_results(design, results)
    outputs = _select_outputs(results, outputs)
    _check_policy(failed, "morris")
    size = len(design.settings["groups"]) + 1
    n_traj = len(design) // size
    bad = failed_runs(results, outputs)
    keep = np.ones(n_traj, dtype=bool)
    notes = []
    if bad.any():
        described = _describe_failed(results, bad)
        if failed == "refuse":
            raise AnalysisError(f"Morris analysis refuses failed runs: {described}")
        keep = ~bad.reshape(n_traj, size).any(axis=1)
        if keep.sum() < 2:
            raise AnalysisError(f"{described}; fewer than 2 complete trajectories are left")
        notes.append(f"{described}; dropped {n_traj - keep.sum()} of {n_traj} trajectories")
        logger.warning("Morris analysis: %s", notes[-1])
    rows = np.repeat(keep, size)
    # a bounded factor moves along its unbounded coordinate (designs.FactorRange)
    x = np.column_stack(
        [
            design.labels[f"{name} (unbounded)"]
            if name in design.settings.get("bounded", {})
            else design.samples[name]
            for name in design.factors
        ]
    ).astype(float)[rows]
    g, m = len(design.settings["groups"]), len(outputs)
    mu, mu_star, mu_star_conf, sigma = (np.full((g, m), np.nan) for _ in range(4))
    for k, name in enumerate(outputs):
        y = np.asarray(results[name].values, dtype=float)[rows]
        si = _salib_morris.analyze(
            copy.deepcopy(design.problem),
            x,
            y,
            num_resamples=int(num_resamples),
            conf_level=conf_level,
            print_to_console=False,
            num_levels=int(design.settings["levels"]),
            seed=as_generator(seed),
        )
        mu[:, k] = np.ma.filled(np.ma.asarray(si["mu"], dtype=float), np.nan)
        mu_star[:, k] = np.ma.filled(np.ma.asarray(si["mu_star"], dtype=float), np.nan)
        mu_star_conf[:, k] = np.ma.filled(np.ma.asarray(si["mu_star_conf"], dtype=float), np.nan)
        sigma[:, k] = np.ma.filled(np.ma.asarray(si["sigma"], dtype=float), np.nan)
    unit = _output_unit(results, outputs)
    level = f"{conf_level:.0%}"
    data = {
        "mu": labelled_variable(("factor", "output"), mu, unit, "mean elementary effect"),
        "mu_star": labelled_variable(
            ("factor", "output"), mu_star, unit, "mean absolute elementary effect"
        ),
        "mu_star_conf": labelled_variable(
            ("factor", "output"),
            mu_star_conf,
            unit,
            f"half-width of the {level} bootstrap confidence interval of mu_star",
        ),
        "sigma": labelled_variable(
            ("factor", "output"), sigma, unit, "standard deviation of the elementary effects"
        ),
    }
    attrs = {
        "kind": "morris",
        "method": "Morris elementary effects, Campolongo mu_star (SALib.analyze.morris)",
        "n_runs": len(design),
        "n_trajectories": n_traj,
        "n_trajectories_used": int(keep.sum()),
        "n_trajectories_dropped": int(n_traj - keep.sum()),
        "levels": int(design.settings["levels"]),
        "n_failed": int(bad.sum()),
        "failed_samples": _index_list(bad),
        "failed_policy": failed,
        "conf_level": float(conf_level),
        "num_resamples": int(num_resamples),
        "notes": "; ".join(notes),
    }
    return xr.Dataset(
        data, coords={**_factor_coords(design), **_output_coords(results, outputs)}, attrs=attrs
    )


# --------------------------------------------------------------------------------------------
# uncertainty


def wilson_interval(successes: int, trials: int, conf_level: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion [3]_, from
    ``scipy.stats.binomtest(k, n).proportion_ci(method="wilson")``.

    With z the two-sided normal quantile, p = k/n:
    centre = (p + z^2/(2n)) / (1 + z^2/n), half-width = z sqrt(p(1-p)/n + z^2/(4n^2)) /
    (1 + z^2/n). Unlike the normal (Wald) interval it stays inside [0, 1] and is not empty
    at k = 0 or k = n, which matters for rare collisions.
    """
    if trials < 1 or not 0 <= successes <= trials:
        raise AnalysisError(
            f"need 0 <= successes <= trials and trials >= 1, got {successes}/{trials}"
        )
    if not 0.0 < conf_level < 1.0:
        raise AnalysisError(f"conf_level = {conf_level!r} must lie in (0, 1)")
    interval = binomtest(int(successes), int(trials)).proportion_ci(
        confidence_level=conf_level, method="wilson"
    )
    return float(interval.low), float(interval.high)


def wilson_score_interval(proportion, trials, conf_level: float = 0.95):
    """Wilson score interval of Eq. (7.1) of seastate-spec for arrays of ``p̂`` and ``n``.

    ``p̂`` need not be k/n with an integer k: several disconnect instants per seed give
    ``p̂ = k/(n·m)`` with n the number of seeds (seastate-spec §7.1), which
    :func:`wilson_interval` cannot take. At p̂ = 0 (1) the lower (upper) end is 0 (1)
    exactly; for integer k it equals :func:`wilson_interval` (tests/study/test_sea_state_grid.py).
    """
    p, n = np.asarray(proportion, dtype=float), np.asarray(trials, dtype=float)
    z = norm.ppf(0.5 + conf_level / 2.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        denominator = 1.0 + z * z / n
        centre = (p + z * z / (2.0 * n)) / denominator
        half = z * np.sqrt(p * (1.0 - p) / n + z * z / (4.0 * n * n)) / denominator
    low = np.where(p == 0.0, 0.0, np.maximum(0.0, centre - half))
    high = np.where(p == 1.0, 1.0, np.minimum(1.0, centre + half))
    return low, high


def uncertainty_statistics(
    design: Design,
    results: xr.Dataset,
    outputs: Sequence[str] | None = None,
    *,
    quantiles: Sequence[float] = DEFAULT_QUANTILES,
    conf_level: float = 0.95,
    failed: str = "refuse",
    collision_margin: float = 0.0,
) -> xr.Dataset:
    """Mean, standard deviation, quantiles and P(collision) of the outputs.

    ``mean_conf`` is the half-width of the normal-approximation ``conf_level`` interval of
    the mean, z s / sqrt(n) (exact for i.i.d. Monte Carlo as n grows; conservative for a
    Latin hypercube, whose mean has no larger variance). ``quantiles`` uses linear
    interpolation of the empirical distribution. P(collision) = k / n with
    k = #(min_clearance < ``collision_margin``) and its Wilson score interval
    (:func:`wilson_interval`). Results of the force balance (with ``safe``) also get
    P(unsafe) and P(fail) per check, :func:`acceptance_probabilities`.

    Parameters
    ----------
    failed : {"refuse", "drop"}
        ``"drop"`` computes every statistic from the successful runs only: the distribution
        *conditional on success*, recorded in the attributes.
    collision_margin : float
        Clearance below which a run counts as a collision [m].
    """
    if design.kind not in UNCERTAINTY_KINDS:
        raise AnalysisError(
            f"uncertainty_statistics needs a {' or '.join(UNCERTAINTY_KINDS)} "
            f"design, got {design.kind!r}"
        )
    _check_results(design, results)
    outputs = _select_outputs(results, outputs)
    _check_policy(failed, "latin_hypercube")
    q = np.asarray(quantiles, dtype=float)
    if q.ndim != 1 or q.size == 0 or np.any((q < 0) | (q > 1)):
        raise AnalysisError(f"quantiles = {list(quantiles)!r} must be probabilities in [0, 1]")
    has_clearance = "min_clearance" in results.data_vars
    checked = list(outputs) + (
        ["min_clearance"] if has_clearance and "min_clearance" not in outputs else []
    )
    bad = failed_runs(results, checked)
    notes = []
    if bad.any():
        described = _describe_failed(results, bad)
        if failed == "refuse":
            raise AnalysisError(
                f"uncertainty statistics refuse failed runs: {described}. Fix them "
                'or set analysis failed = "drop" (statistics conditional on '
                "success)"
            )
        notes.append(
            f"{described}; statistics use the {int((~bad).sum())} successful runs "
            "(conditional on success)"
        )
        logger.warning("uncertainty analysis: %s", notes[-1])
    ok = ~bad
    n = int(ok.sum())
    if n < 2:
        raise AnalysisError(f"need at least 2 successful runs, got {n}")
    values = np.column_stack(
        [np.asarray(results[name].values, dtype=float)[ok] for name in outputs]
    )
    z = norm.ppf(0.5 + conf_level / 2.0)
    std = values.std(axis=0, ddof=1)
    unit = _output_unit(results, outputs)
    level = f"{conf_level:.0%}"
    data = {
        "mean": labelled_variable(("output",), values.mean(axis=0), unit, "mean"),
        "mean_conf": labelled_variable(
            ("output",),
            z * std / np.sqrt(n),
            unit,
            f"half-width of the {level} confidence interval of the mean",
        ),
        "std": labelled_variable(("output",), std, unit, "standard deviation (ddof = 1)"),
        "minimum": labelled_variable(("output",), values.min(axis=0), unit, "smallest value"),
        "maximum": labelled_variable(("output",), values.max(axis=0), unit, "largest value"),
        "quantiles": labelled_variable(
            ("quantile", "output"),
            np.quantile(values, q, axis=0),
            unit,
            "empirical quantiles (linear interpolation)",
        ),
    }
    coords = {
        "quantile": ("quantile", q, {"units": "1", "long_name": "probability level"}),
        **_output_coords(results, outputs),
    }
    attrs = {
        "kind": design.kind,
        "n_runs": len(design),
        "n_used": n,
        "n_failed": int(bad.sum()),
        "failed_samples": _index_list(bad),
        "failed_policy": failed,
        "conf_level": float(conf_level),
        "notes": "; ".join(notes),
    }
    if has_clearance:
        clearance = np.asarray(results["min_clearance"].values, dtype=float)[ok]
        k = int(np.sum(clearance < collision_margin))
        low, high = wilson_interval(k, n, conf_level)
        what = f"P(min_clearance < {collision_margin:g} m)"
        data["collision_probability"] = labelled_variable(
            (), k / n, "1", f"probability of collision {what}"
        )
        data["collision_probability_low"] = labelled_variable(
            (), low, "1", f"lower end of the {level} Wilson score interval of P(collision)"
        )
        data["collision_probability_high"] = labelled_variable(
            (), high, "1", f"upper end of the {level} Wilson score interval of P(collision)"
        )
        data["n_collisions"] = labelled_variable((), k, "1", f"number of runs with {what}")
        if "collision" in results.data_vars and results["collision"].dims == ("sample",):
            flagged = int(np.sum(np.asarray(results["collision"].values, dtype=bool)[ok]))
            if flagged != k:  # the solver ran with another margin than the one given here
                notes.append(
                    f"the results' collision flag counts {flagged} collisions, "
                    f"min_clearance < {collision_margin:g} m counts {k}"
                )
                attrs["notes"] = "; ".join(notes)
        attrs["collision_margin"] = float(collision_margin)
        attrs["collision_interval"] = "Wilson score"
    if SAFE_VARIABLE in results.data_vars:
        check_data, check_coords = acceptance_probabilities(results, ok, conf_level)
        data.update(check_data)
        coords.update(check_coords)
        attrs["unsafe_criterion"] = "not safe (an acceptance check fails)"
        attrs["unsafe_interval"] = "Wilson score"
    return xr.Dataset(data, coords=coords, attrs=attrs)


def acceptance_probabilities(
    results: xr.Dataset, used: np.ndarray, conf_level: float = 0.95
) -> tuple[dict[str, xr.Variable], dict[str, Any]]:
    """P(unsafe) and P(fail) per acceptance check of force-balance results
    (model-spec-engineering E8), each with its Wilson score interval (:func:`wilson_interval`).

    Over the ``used`` runs (boolean mask over ``sample``): ``n_unsafe``,
    ``unsafe_probability`` = #(not ``safe``)/n (:func:`unsafe_runs`) with
    ``unsafe_probability_low/high``; on dim ``check`` (the checks of
    :data:`~recoil_uq.model.metrics.CHECKS` whose ``pass_<k>`` the results hold, in table
    order) ``n_fail``, ``fail_probability`` = #(not ``pass_<k>``)/n with
    ``fail_probability_low/high``. Returns the variables and the ``check`` coordinate.
    """
    used = np.asarray(used, dtype=bool)
    n = int(used.sum())
    level = f"{conf_level:.0%}"
    unsafe, criterion = unsafe_runs(results)
    k = int(unsafe[used].sum())
    low, high = wilson_interval(k, n, conf_level)
    data = {
        "n_unsafe": labelled_variable((), k, "1", f"number of unsafe runs ({criterion})"),
        "unsafe_probability": labelled_variable((), k / n, "1", f"P(unsafe) = P({criterion})"),
        "unsafe_probability_low": labelled_variable(
            (), low, "1", f"lower end of the {level} Wilson score interval of P(unsafe)"
        ),
        "unsafe_probability_high": labelled_variable(
            (), high, "1", f"upper end of the {level} Wilson score interval of P(unsafe)"
        ),
    }
    checks = [c for c in CHECKS if f"pass_{c}" in results.data_vars]
    fails = [
        int((~np.asarray(results[f"pass_{c}"].values, dtype=bool))[used].sum()) for c in checks
    ]
    intervals = np.array([wilson_interval(f, n, conf_level) for f in fails]).reshape(-1, 2)
    data.update(
        {
            "n_fail": labelled_variable(("check",), fails, "1", "number of runs failing the check"),
            "fail_probability": labelled_variable(
                ("check",),
                np.asarray(fails, dtype=float) / n,
                "1",
                "P(fail) of the acceptance check",
            ),
            "fail_probability_low": labelled_variable(
                ("check",),
                intervals[:, 0],
                "1",
                f"lower end of the {level} Wilson score interval of P(fail)",
            ),
            "fail_probability_high": labelled_variable(
                ("check",),
                intervals[:, 1],
                "1",
                f"upper end of the {level} Wilson score interval of P(fail)",
            ),
        }
    )
    coords = {"check": ("check", checks, {"long_name": "acceptance check (E8)"})}
    return data, coords


# --------------------------------------------------------------------------------------------
# pass/fail and moment-independent indices of uncertainty designs

#: Points of the empirical CDFs of safe and unsafe samples (probability levels 0 .. 1).
ECDF_POINTS = 101


def _uncertainty_inputs(
    design: Design, results: xr.Dataset, outputs: Sequence[str], failed: str
) -> tuple[dict, np.ndarray, np.ndarray, list[str]]:
    """SALib problem, factor matrix and mask of the runs used (``failed`` policy), notes."""
    if design.kind not in UNCERTAINTY_KINDS:
        raise AnalysisError(f"needs a {' or '.join(UNCERTAINTY_KINDS)} design, got {design.kind!r}")
    _check_results(design, results)
    _check_policy(failed, "latin_hypercube")
    bad = failed_runs(results, outputs)
    notes = []
    if bad.any():
        described = _describe_failed(results, bad)
        if failed == "refuse":
            raise AnalysisError(f"regional and delta indices refuse failed runs: {described}")
        notes.append(f"{described}; the indices use the {int((~bad).sum())} successful runs")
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
    outputs = _select_outputs(results, [output])
    problem, x, ok, notes = _uncertainty_inputs(design, results, outputs, failed)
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
    outputs = _select_outputs(results, outputs)
    problem, x, ok, notes = _uncertainty_inputs(design, results, outputs, failed)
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
        coords={**_uncertainty_factor_coords(design), **_output_coords(results, outputs)},
        attrs=attrs,
    )


# --------------------------------------------------------------------------------------------
# sweeps and grids


def kept_variables(results: xr.Dataset, outputs: Sequence[str]) -> list[str]:
    """``outputs`` and the per-run flags a grid lays out beside them: status, collision and
    (force balance, E8) safe and failed_checks, the first failing check of each cell."""
    extra = [
        name
        for name in ("status", "collision", SAFE_VARIABLE, "failed_checks")
        if name in results.data_vars and results[name].dims == ("sample",) and name not in outputs
    ]
    return list(outputs) + extra


def sweep_summary(
    design: Design, results: xr.Dataset, outputs: Sequence[str] | None = None
) -> xr.Dataset:
    """The outputs of a sweep design, each run labelled by its sweep.

    Dim ``sample``; coords ``sweep`` (sweep name), ``swept_factor``, ``swept_value`` (in the
    unit given by ``swept_units``). :func:`sweep_tables` splits it into one Dataset per sweep
    with the swept factor as dimension.
    """
    if design.kind != "sweep":
        raise AnalysisError(f"sweep_summary needs a sweep design, got {design.kind!r}")
    _check_results(design, results)
    outputs = _select_outputs(results, outputs)
    labels = design.labels
    factor = labels["factor"].astype(str).to_numpy()
    units = [design.units.get(f, "") for f in factor]
    data = {
        name: results[name].reset_coords(drop=True).variable
        for name in kept_variables(results, outputs)
    }
    coords = {
        "sample": ("sample", np.arange(len(design))),
        "sweep": ("sample", labels["sweep"].astype(str).to_numpy(), {"long_name": "sweep"}),
        "swept_factor": ("sample", factor, {"long_name": "factor varied by the sweep"}),
        "swept_value": (
            "sample",
            labels["value"].to_numpy(dtype=float),
            {"units": "see swept_units", "long_name": "value of the swept factor"},
        ),
        "swept_units": ("sample", units, {"long_name": "unit of swept_value"}),
    }
    bad = failed_runs(results, outputs)
    attrs = {
        "kind": "sweep",
        "sweeps": ", ".join(dict.fromkeys(labels["sweep"].astype(str))),
        "n_runs": len(design),
        "n_failed": int(bad.sum()),
        "failed_samples": _index_list(bad),
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


def sweep_tables(summary: xr.Dataset) -> dict[str, xr.Dataset]:
    """One Dataset per sweep of a :func:`sweep_summary`, the swept factor as dimension.

    ``tables["phase"].max_clearance.plot()`` then labels its axis with the factor's
    ``long_name`` and unit.
    """
    tables = {}
    for name in dict.fromkeys(summary["sweep"].values.astype(str)):
        part = summary.isel(sample=np.flatnonzero(summary["sweep"].values.astype(str) == name))
        factor = str(part["swept_factor"].values[0])
        unit = str(part["swept_units"].values[0])
        long_name = FACTORS[factor].long_name if factor in FACTORS else factor
        part = part.assign_coords(
            {
                factor: (
                    "sample",
                    part["swept_value"].values,
                    {"units": unit, "long_name": long_name},
                )
            }
        )
        part = part.swap_dims(sample=factor).drop_vars(
            ["swept_value", "swept_units", "swept_factor", "sweep"]
        )
        part.attrs = {**summary.attrs, "sweep": name, "swept_factor": factor}
        tables[name] = part
    return tables


def grid_summary(
    design: Design, results: xr.Dataset, outputs: Sequence[str] | None = None
) -> xr.Dataset:
    """The outputs of a grid design laid out on the grid (one dimension per grid factor).

    ``sample_index`` gives the run of each grid cell. Cells a heave bound skipped
    (``design.settings["skipped_cell_index"]``, seastate-spec §7.3) have ``sample_index``
    −1, ``status`` :data:`SKIPPED_STATUS`, NaN outputs, False flags and no failed checks.
    """
    if design.kind != "grid":
        raise AnalysisError(f"grid_summary needs a grid design, got {design.kind!r}")
    _check_results(design, results)
    outputs = _select_outputs(results, outputs)
    grid = design.settings["grid"]
    dims = tuple(grid)
    shape = tuple(len(v) for v in grid.values())
    run = np.ones(int(np.prod(shape)), dtype=bool)
    run[design.settings.get("skipped_cell_index", [])] = False
    data = {}
    for name in kept_variables(results, outputs):
        var = results[name]
        data[name] = xr.Variable(
            dims, _on_cells(np.asarray(var.values), run, name).reshape(shape), dict(var.attrs)
        )
    cell_runs = _on_cells(np.arange(len(design)), run, "sample_index").reshape(shape)
    data["sample_index"] = xr.Variable(
        dims,
        cell_runs,
        {"units": "1", "long_name": "run of each grid cell (-1: outside the heave bound)"},
    )
    coords = {
        name: (
            name,
            np.asarray(values, dtype=float),
            {
                "units": design.units.get(name, ""),
                "long_name": FACTORS[name].long_name if name in FACTORS else name,
            },
        )
        for name, values in grid.items()
    }
    if "peak_enhancement" in grid and DNV_LEVEL in grid["peak_enhancement"]:
        coords["peak_enhancement"][2].update(flag_values=DNV_LEVEL, flag_meanings="dnv_rule")
    bad = failed_runs(results, outputs)
    attrs = {
        "kind": "grid",
        "n_runs": len(design),
        "n_failed": int(bad.sum()),
        "failed_samples": _index_list(bad),
        "n_skipped": int((~run).sum()),
    }
    if "heave_bound" in design.settings:
        attrs["heave_bound"] = design.settings["heave_bound"]
    return xr.Dataset(data, coords=coords, attrs=attrs)


def not_run_fill(name: str, dtype: np.dtype) -> Any:
    """What a grid cell that no run has holds for the variable ``name`` of ``dtype``: NaN,
    −1, False, or for text :data:`SKIPPED_STATUS` (``status``) and ''."""
    if dtype.kind == "f":
        return np.nan
    if dtype.kind in "iu":
        return -1
    if dtype.kind == "b":
        return False
    return SKIPPED_STATUS if name == "status" else ""


def _on_cells(values: np.ndarray, run: np.ndarray, name: str) -> np.ndarray:
    """Per-run ``values`` spread over the grid cells, the cells not run (``~run``) filled
    with :func:`not_run_fill`."""
    if run.all():
        return values
    text = values.dtype.kind in "UO"
    cells = np.full(
        run.size, not_run_fill(name, values.dtype), dtype=object if text else values.dtype
    )
    cells[run] = values
    return cells.astype(str) if text else cells


# --------------------------------------------------------------------------------------------
# sea-state operability grid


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
    if design.kind != "sea_state_grid":
        raise AnalysisError(
            f"sea_state_statistics needs a sea_state_grid design, got {design.kind!r}"
        )
    _check_results(design, results)
    outputs = _select_outputs(results, outputs)
    _check_policy(failed, "sea_state_grid")
    if not 0.0 < unsafe_probability_limit < 1.0:
        raise AnalysisError(
            f"unsafe_probability_limit = {unsafe_probability_limit!r} must lie in (0, 1)"
        )
    q = np.asarray(quantiles, dtype=float)
    bad = failed_runs(results, outputs)
    if bad.any() and failed == "refuse":
        raise AnalysisError(
            f"the sea-state grid refuses failed runs: "
            f"{_describe_failed(results, bad)}. Fix them or set analysis "
            'failed = "drop" (probabilities of the successful runs)'
        )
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
            _output_unit(results, outputs),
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
        **_output_coords(results, outputs),
    }
    attrs = {
        "kind": "sea_state_grid",
        "n_runs": len(design),
        "n_failed": int(bad.sum()),
        "failed_samples": _index_list(bad),
        "failed_policy": failed,
        "conf_level": float(conf_level),
        "unsafe_probability_limit": float(unsafe_probability_limit),
        "unsafe_criterion": criterion,
        "unsafe_interval": "Wilson score, n = seeds",
        "realisations": int(settings["realisations"]),
        "disconnect_instants": instants,
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)
