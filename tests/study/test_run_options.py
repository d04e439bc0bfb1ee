"""Solver options set per run (``Design.run_options``, :mod:`recoil_uq.study.run_options`):
one model call per distinct combination, the runs put back in the order of the rows, and
the results bit for bit those of one call per option, serial or parallel."""

from __future__ import annotations

import functools

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from recoil_uq import simulate
from recoil_uq.study.run_options import evaluate_with_run_options, run_option_groups
from recoil_uq.study.runner import run_samples

OPTIONS = {"formulation": "force_balance", "anti_recoil": True, "duration": 4.0}


def _echo(rows: pd.DataFrame, **options) -> xr.Dataset:
    """A model that returns its rows and the options it was called with."""
    n = len(rows)
    return xr.Dataset(
        {
            "x": ("sample", rows["x"].to_numpy() * 2.0),
            "state": ("sample", np.full(n, options.get("ars_end_state", ""), dtype=object)),
            "delay": ("sample", np.full(n, options.get("ars_end_delay", np.nan))),
            "calls": ("sample", np.full(n, n)),
        },
        attrs={"model": "echo", "options": repr(sorted(options.items()))},
    )


def test_groups_are_in_order_of_first_appearance():
    rows = pd.DataFrame(
        {
            "x": np.arange(7.0),
            "ars_end_state": np.array(
                ["lock", "none", "lock", "isolate", "none", "lock", "lock"], dtype=object
            ),
            "ars_end_delay": [0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        }
    )
    groups = run_option_groups(rows, ["ars_end_state"])
    assert [g[0] for g in groups] == [
        {"ars_end_state": "lock"},
        {"ars_end_state": "none"},
        {"ars_end_state": "isolate"},
    ]
    assert [g[1].tolist() for g in groups] == [[0, 2, 5, 6], [1, 4], [3]]
    both = run_option_groups(rows, ["ars_end_state", "ars_end_delay"])
    assert [g[1].tolist() for g in both] == [[0, 5], [1, 4], [2, 6], [3]]
    assert type(both[0][0]["ars_end_delay"]) is float  # a Python value, as simulate checks
    assert run_option_groups(rows, [])[0][1].tolist() == list(range(7))

    joined = evaluate_with_run_options(
        rows, evaluate=_echo, columns=["ars_end_state", "ars_end_delay"]
    )
    np.testing.assert_array_equal(joined["x"].values, 2.0 * np.arange(7.0))  # the rows' order
    assert joined["state"].values.tolist() == rows["ars_end_state"].tolist()
    np.testing.assert_array_equal(joined["delay"].values, rows["ars_end_delay"].to_numpy())
    assert joined["calls"].values.tolist() == [2, 2, 2, 1, 2, 2, 2]  # one call per group
    assert joined["sample"].values.tolist() == list(range(7))
    assert joined.attrs == {"model": "echo"}  # the options differ between the calls: dropped


@pytest.fixture(scope="module")
def rows():
    """Eight runs of the rig model, the end state alternating (every chunk mixes them)."""
    return pd.DataFrame(
        {
            "water_depth": [1500.0, 3000.0] * 4,
            "heave_amplitude": np.linspace(0.5, 4.0, 8),
            "heave_frequency": [2 * np.pi / 10.0] * 4 + [2 * np.pi / 16.0] * 4,
            "phase_deg": [0.0, 90.0, 180.0, 270.0] * 2,
            "ars_delay": [-1.0, 0.0, 1.0, 0.0] * 2,
            "ars_end_state": np.array(["lock", "isolate", "none", "lock"] * 2, dtype=object),
        }
    )


def _identical(a: xr.Dataset, b: xr.Dataset) -> None:
    assert set(a.data_vars) == set(b.data_vars)
    for name in a.data_vars:
        x, y = np.asarray(a[name].values), np.asarray(b[name].values)
        if x.dtype.kind in "fc":
            np.testing.assert_array_equal(x, y, err_msg=name)  # NaN == NaN, bit for bit
        else:
            assert x.astype(str).tolist() == y.astype(str).tolist(), name


def test_one_call_per_option_is_the_same_as_calls_by_hand(rows):
    evaluate = functools.partial(simulate, **OPTIONS)
    joined = evaluate_with_run_options(rows, evaluate=evaluate, columns=["ars_end_state"])
    factors = rows.drop(columns="ars_end_state")
    for state in ("lock", "isolate", "none"):
        where = np.flatnonzero(rows["ars_end_state"].to_numpy() == state)
        alone = simulate(factors.iloc[where].reset_index(drop=True), ars_end_state=state, **OPTIONS)
        _identical(joined.isel(sample=where).drop_vars("sample"), alone.drop_vars("sample"))
    isolated = np.isfinite(joined["time_of_isolation"].values)  # the isolate runs, at 1 s
    assert isolated.tolist() == (rows["ars_end_state"] == "isolate").tolist()


def test_serial_and_parallel_runs_are_bit_identical(rows, tmp_path):
    evaluate = functools.partial(
        evaluate_with_run_options,
        evaluate=functools.partial(simulate, **OPTIONS),
        columns=("ars_end_state",),
    )
    common = {"evaluate": evaluate, "chunk_size": 3, "progress": False}
    serial = run_samples(rows, chunk_dir=tmp_path / "serial", n_jobs=1, **common)
    parallel = run_samples(rows, chunk_dir=tmp_path / "parallel", n_jobs=2, **common)
    _identical(serial, parallel)
    assert serial["sample"].values.tolist() == list(range(8))
    isolated = np.isfinite(serial["time_of_isolation"].values)
    assert isolated.tolist() == (rows["ars_end_state"] == "isolate").tolist()
    assert np.isfinite(serial["max_unit_force"].values).all()
