"""The outputs of sweep and grid designs as tables for plotting: each run labelled by its
sweep, or laid out on the grid (cells a heave bound skipped filled in)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import xarray as xr

from recoil_uq.model.factors import FACTORS
from recoil_uq.study.analysis.common import (
    SAFE_VARIABLE,
    check_kind,
    check_results,
    failed_runs,
    index_list,
    select_outputs,
)
from recoil_uq.study.designs import DNV_LEVEL, Design

__all__ = [
    "sweep_summary",
    "sweep_tables",
    "grid_summary",
    "kept_variables",
    "not_run_fill",
    "SKIPPED_STATUS",
]

#: ``status`` of a grid cell a heave bound skipped (seastate-spec §7.3): no run was made.
SKIPPED_STATUS = "outside heave bound"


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
    check_kind(design, "sweep_summary", "sweep")
    check_results(design, results)
    outputs = select_outputs(results, outputs)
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
        "failed_samples": index_list(bad),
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
    check_kind(design, "grid_summary", "grid")
    check_results(design, results)
    outputs = select_outputs(results, outputs)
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
        "failed_samples": index_list(bad),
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
