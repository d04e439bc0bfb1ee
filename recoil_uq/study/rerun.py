"""Data for the figures, prepared apart from the plotting (which only draws what it is given).

- :func:`rerun`: stored runs of a study solved again with their time series
  (``keep_time_series=True``), checked against the stored metrics.
- :func:`sweep_time_series`: the runs of one Section 4.4 sweep with their time series
  (the families of clearance curves of Figs. 10-15).
- :func:`grid_from_results`: a grid study's flat ``results.nc`` laid out on its grid (the
  same layout as its ``indices.nc``), for the operability envelope.

Everything returns an ``xarray.Dataset`` whose variables carry ``units`` and ``long_name``.
No file is read or written here.
"""

from __future__ import annotations

import functools
import json
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr

from recoil_uq.model.factors import FACTOR_NAMES
from recoil_uq.model.metrics import METRICS, succeeded
from recoil_uq.model.options import stored_options
from recoil_uq.model.params import RecoilParameters, stored_parameters
from recoil_uq.model.solver import simulate
from recoil_uq.study.analysis.tables import kept_variables, not_run_fill
from recoil_uq.study.run_options import evaluate_with_run_options, plain_value

__all__ = ["rerun", "sweep_samples", "sweep_time_series", "grid_from_results"]

#: Stored metrics that :func:`rerun` compares with the re-solved ones.
_CHECKED = (
    "max_clearance",
    "time_of_max_clearance",
    "min_clearance",
    "time_of_min_clearance",
    "final_clearance",
)


def rerun(
    results: xr.Dataset,
    samples: Sequence[int] | np.ndarray | None = None,
    *,
    solver_options: Mapping[str, Any] | None = None,
    parameters: RecoilParameters | Mapping[str, float] | None = None,
    check: bool = True,
) -> xr.Dataset:
    """Solve stored runs again, keeping their time series.

    Parameters
    ----------
    results : xarray.Dataset
        A study's ``results.nc`` (dim ``sample``, the factors as coordinates), or any
        :func:`~recoil_uq.simulate` output.
    samples : sequence of int, optional
        Positions along ``sample`` of the runs to solve again; default all of them.
    solver_options : mapping, optional
        Keyword options of :func:`~recoil_uq.simulate`; default those stored with the
        results (:func:`~recoil_uq.model.options.stored_options`), with the ``duration``
        and ``time_step`` that the runs had (their attributes) where the study left them to
        the solver's defaults.
        ``keep_time_series`` is always true.
    parameters : RecoilParameters or mapping, optional
        Passed to :func:`~recoil_uq.simulate`; default the parameter set stored with the
        results (``attrs["parameters"]``).
    check : bool
        Compare the re-solved clearance metrics with those stored in ``results`` and raise
        ``ValueError`` when they differ (the results came from another model, parameter set
        or recoil_uq version). Runs that failed in either are compared by status only.

    Returns
    -------
    xarray.Dataset
        As :func:`~recoil_uq.simulate` with ``keep_time_series=True``; the ``sample``
        coordinate holds the runs' ``sample`` labels in ``results``.
    """
    if "sample" not in results.dims:
        raise ValueError("results have no 'sample' dimension")
    n = results.sizes["sample"]
    positions = np.arange(n) if samples is None else np.asarray(samples, dtype=int).ravel()
    if positions.size == 0:
        raise ValueError("no samples to solve again")
    if np.any((positions < 0) | (positions >= n)):
        raise ValueError(f"sample positions must lie in [0, {n - 1}], got {positions.tolist()}")
    missing = [name for name in FACTOR_NAMES if name not in results.variables]
    if missing:
        raise ValueError(
            f"results lack the factor coordinates {missing}; cannot solve the runs again"
        )
    chosen = results.isel(sample=positions)
    frame = pd.DataFrame(
        {name: np.asarray(chosen[name].values, dtype=float) for name in FACTOR_NAMES}
    )
    per_run = list(json.loads(results.attrs.get("run_options", "[]")))
    for name in per_run:  # solver options that the design set per run (Design.run_options)
        frame[name] = [plain_value(v) for v in np.asarray(chosen[name].values)]
    if solver_options is None:
        options = stored_options(results.attrs)
        # The step and duration the runs really had (simulate records them), so that a later
        # change of the solver's defaults does not change the runs solved again.
        for name in ("duration", "time_step"):
            if name not in options and name in results.attrs:
                options[name] = float(results.attrs[name])
    else:
        options = dict(solver_options)
    options["keep_time_series"] = True
    for name in per_run:
        options.pop(name, None)
    if parameters is None:  # the parameter set the runs had (the JSON attribute; the older
        # "name=value" text holds strings, and its studies ran the base set)
        stored = stored_parameters(results.attrs)
        parameters = {k: v for k, v in stored.items() if not isinstance(v, str)} or None
    solve = functools.partial(simulate, parameters=parameters, **options)
    solved = evaluate_with_run_options(frame, evaluate=solve, columns=per_run)
    solved = solved.assign_coords(
        sample=("sample", np.asarray(chosen["sample"].values), solved["sample"].attrs)
    )
    if check:
        _check_rerun(chosen, solved)
    solved.attrs["solver_options"] = json.dumps(options, sort_keys=True)
    return solved


def _check_rerun(stored: xr.Dataset, solved: xr.Dataset) -> None:
    ok_stored = succeeded(stored)
    ok_solved = succeeded(solved)
    if not np.array_equal(ok_stored, ok_solved):
        first = int(np.flatnonzero(ok_stored != ok_solved)[0])
        raise ValueError(
            f"run {stored['sample'].values[first]!r} solved again has status "
            f"{str(solved['status'].values[first])!r}, the stored results have "
            f"{str(stored['status'].values[first]) if 'status' in stored else 'ok'!r}"
        )
    for name in _CHECKED:
        if name not in stored.data_vars:
            continue
        old = np.asarray(stored[name].values, dtype=float)[ok_stored]
        new = np.asarray(solved[name].values, dtype=float)[ok_stored]
        if not np.allclose(new, old, rtol=1e-9, atol=1e-9, equal_nan=True):
            first = int(
                np.flatnonzero(~np.isclose(new, old, rtol=1e-9, atol=1e-9, equal_nan=True))[0]
            )
            raise ValueError(
                f"{name} of the runs solved again differs from the stored results "
                f"({new[first]!r} vs {old[first]!r} {METRICS[name].unit}): another "
                "model, parameter set or recoil_uq version? Pass the solver "
                "options and parameters of the study, or check=False"
            )


def sweep_samples(summary: xr.Dataset, sweep: str) -> np.ndarray:
    """Positions along ``sample`` of the runs of ``sweep`` in a sweep study's ``indices.nc``
    (:func:`recoil_uq.study.analysis.sweep_summary`), in the order of the study file."""
    if "sweep" not in summary.variables or summary["sweep"].dims != ("sample",):
        raise ValueError(
            "not the analysis of a sweep study: no 'sweep' coordinate along "
            "'sample' (pass the indices.nc of a sweep study)"
        )
    names = np.asarray(summary["sweep"].values).astype(str)
    positions = np.flatnonzero(names == sweep)
    if positions.size == 0:
        raise ValueError(
            f"no sweep named {sweep!r}; the sweeps are: {', '.join(dict.fromkeys(names))}"
        )
    return positions


def sweep_time_series(
    results: xr.Dataset,
    summary: xr.Dataset,
    sweep: str,
    *,
    solver_options: Mapping[str, Any] | None = None,
    parameters: RecoilParameters | Mapping[str, float] | None = None,
    check: bool = True,
) -> xr.Dataset:
    """The runs of one sweep, solved again with their time series (Figs. 10-15).

    Parameters
    ----------
    results, summary : xarray.Dataset
        ``results.nc`` and ``indices.nc`` of a sweep study (same run).
    sweep : str
        Name of the sweep (``[[sweeps]] name`` in the study file).
    solver_options, parameters, check
        As for :func:`rerun`.

    Returns
    -------
    xarray.Dataset
        :func:`rerun` of the sweep's runs, with attributes ``sweep`` and ``swept_factor``
        (the factor coordinate that tells the curves apart).
    """
    positions = sweep_samples(summary, sweep)
    if summary.sizes["sample"] != results.sizes.get("sample"):
        raise ValueError(
            f"the summary has {summary.sizes['sample']} runs, the results "
            f"{results.sizes.get('sample')}: not the same study"
        )
    factor = str(np.asarray(summary["swept_factor"].values)[positions[0]])
    series = rerun(
        results, positions, solver_options=solver_options, parameters=parameters, check=check
    )
    series.attrs.update(sweep=sweep, swept_factor=factor)
    return series


def grid_from_results(
    results: xr.Dataset,
    dims: Sequence[str] = ("phase_deg", "heave_amplitude"),
    outputs: Sequence[str] | None = None,
) -> xr.Dataset:
    """A grid study's ``results.nc`` laid out on its grid, one dimension per name in ``dims``.

    Keeps ``outputs`` (default every float metric along ``sample``), ``status``,
    ``collision`` and (force balance) ``safe`` and ``failed_checks``, with their attributes;
    the dims become coordinates with the factors' units and long names. The same layout as
    the grid study's ``indices.nc``: a combination no run has (a cell a heave bound skipped)
    gets what :func:`~recoil_uq.study.analysis.not_run_fill` gives, as in ``indices.nc``.
    """
    dims = list(dims)
    for name in dims:
        if name not in results.variables or results[name].dims != ("sample",):
            raise ValueError(f"{name!r} is not a factor coordinate along 'sample'")
    if outputs is None:
        outputs = [
            name
            for name, var in results.data_vars.items()
            if var.dims == ("sample",) and np.issubdtype(var.dtype, np.floating)
        ]
    keep = kept_variables(results, outputs)
    keys = pd.MultiIndex.from_arrays([np.asarray(results[name].values) for name in dims])
    if keys.has_duplicates:
        raise ValueError(f"runs repeat a combination of {dims}: not a grid over them alone")
    flat = (
        results[keep]
        .reset_coords(drop=True)
        .assign_coords({name: ("sample", np.asarray(results[name].values)) for name in dims})
    )
    text = [name for name in keep if flat[name].dtype.kind in "UO"]
    fill = {name: not_run_fill(name, flat[name].dtype) for name in keep}
    flat = flat.assign({name: flat[name].astype(object) for name in text})  # room for the fill
    grid = flat.set_index(sample=dims).unstack("sample", fill_value=fill)
    grid = grid.assign({name: grid[name].astype(str) for name in text})
    for name in dims:
        grid[name].attrs = dict(results[name].attrs)
    for name in keep:
        grid[name].attrs = dict(results[name].attrs)
    grid.attrs = {
        k: v for k, v in results.attrs.items() if k in ("collision_margin", "solver_options")
    }
    return grid.transpose(*dims)
