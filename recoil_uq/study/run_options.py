"""Solver options that a design sets per run (``Design.run_options``).

Most of what decides a run is a factor, a column of the sample table that ``simulate`` takes
per sample. A few of the crew's levers are solver options instead, one value per call: the
anti-recoil end state (``ars_end_state``, model-spec-rig R3.3) and the trigger (R3.1). A design
that varies one of them keeps it as a column of its sample table, named in
``Design.run_options``, so that the runs, their fingerprint and ``results.nc`` hold it like
any factor; :func:`evaluate_with_run_options` then evaluates a chunk as one model call per
distinct combination of those columns, the column removed and its value passed as the
keyword, and puts the runs back in the chunk's order.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import pandas as pd
import xarray as xr

__all__ = ["evaluate_with_run_options", "run_option_groups", "plain_value"]


def run_option_groups(
    samples: pd.DataFrame, columns: Sequence[str]
) -> list[tuple[dict[str, object], np.ndarray]]:
    """The distinct combinations of ``columns`` in ``samples``, in order of first appearance,
    each with the positions of its rows: ``[({"ars_end_state": "lock"}, array([0, 1, ...])),
    ...]``."""
    if not columns:
        return [({}, np.arange(len(samples)))]
    keys = pd.MultiIndex.from_frame(samples[list(columns)].reset_index(drop=True))
    codes, uniques = pd.factorize(keys)
    groups = []
    for code in range(len(uniques)):
        groups.append(
            (
                dict(zip(columns, (plain_value(v) for v in uniques[code]))),
                np.flatnonzero(codes == code),
            )
        )
    return groups


def plain_value(value):
    """A numpy scalar (or stored bytes) as the Python value ``simulate`` takes: it checks its
    keywords' types."""
    if isinstance(value, (bytes, np.bytes_)):
        return value.decode()
    return value.item() if isinstance(value, np.generic) else value


def evaluate_with_run_options(
    samples: pd.DataFrame,
    /,
    *,
    evaluate: Callable[..., xr.Dataset],
    columns: Sequence[str],
) -> xr.Dataset:
    """``evaluate(rows, **options)`` once per distinct combination of the ``columns`` of
    ``samples`` (:func:`run_option_groups`), those columns removed from the rows and passed as
    keywords; the runs joined along ``sample`` in the order of ``samples``.

    An attribute that differs between the calls (the options themselves) is dropped: the
    columns say what each run had.
    """
    factors = samples.drop(columns=list(columns))
    parts, order = [], []
    for options, rows in run_option_groups(samples, columns):
        part = evaluate(factors.iloc[rows].reset_index(drop=True), **options)
        parts.append(part.drop_vars("sample", errors="ignore"))
        order.append(rows)
    if len(parts) == 1:
        return parts[0].assign_coords(sample=np.arange(len(samples)))
    joined = xr.concat(
        parts,
        dim="sample",
        data_vars="minimal",
        coords="minimal",
        compat="override",
        join="outer",
        combine_attrs="drop_conflicts",
    )
    inverse = np.empty(len(samples), dtype=int)
    inverse[np.concatenate(order)] = np.arange(len(samples))
    return joined.isel(sample=inverse).assign_coords(sample=np.arange(len(samples)))
