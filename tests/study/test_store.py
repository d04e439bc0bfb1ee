"""netCDF round trips, atomic writes and provenance of recoil_uq.study.store."""

from __future__ import annotations

import hashlib
import json
import os
from datetime import UTC, datetime

import numpy as np
import pytest
import xarray as xr

from recoil_uq.study import store


def _dataset() -> xr.Dataset:
    n = 5
    return xr.Dataset(
        {
            "max_clearance": (
                "sample",
                np.array([1.5, np.nan, -0.0, 1e300, 2.0]),
                {"units": "m", "long_name": "maximum clearance"},
            ),
            "collision": (
                "sample",
                np.array([True, False, False, True, False]),
                {"long_name": "collision"},
            ),
            "status": (
                "sample",
                np.array(["ok", "", "failed: ode", "ok", "ünïcode"], dtype=object),
                {"long_name": "status"},
            ),
            "count": ("sample", np.arange(n, dtype=np.int64) * 2**40),
            "natural_period": (
                ("sample", "mode"),
                np.arange(3.0 * n).reshape(n, 3),
                {"units": "s", "long_name": "natural period", "modes": [1, 2, 3], "exact": True},
            ),
        },
        coords={
            "sample": np.arange(n),
            "phase_deg": ("sample", np.linspace(0.0, 330.0, n), {"units": "deg"}),
            "mode": ("mode", [1, 2, 3]),
        },
        attrs={
            "title": "t",
            "seed": 0,
            "ratio": 0.25,
            "nothing": None,
            "flag": False,
            "options": {"drag": True, "nested": {"margin": 0.0, "names": ["a", "b"]}},
            "pair": [1, 2],
            "array": np.array([1.0, 2.0]),
        },
    )


def _assert_same(loaded: xr.Dataset, original: xr.Dataset) -> None:
    assert loaded.identical(original)
    for name, variable in original.variables.items():
        assert loaded[name].dtype.kind == variable.dtype.kind or (
            variable.dtype.kind == "O" and loaded[name].dtype.kind == "U"
        ), name
        assert loaded[name].attrs.keys() == variable.attrs.keys()
        for key, value in variable.attrs.items():
            assert type(loaded[name].attrs[key]) is type(value), (name, key)


def test_round_trip_is_exact(tmp_path):
    ds = _dataset()
    path = store.save_dataset(ds, tmp_path / "results.nc")
    loaded = store.load_dataset(path)
    _assert_same(loaded, ds)
    assert loaded["collision"].dtype == bool
    np.testing.assert_array_equal(
        loaded["status"].values.astype(str), ds["status"].values.astype(str)
    )
    assert np.signbit(loaded["max_clearance"].values[2])  # -0.0 survives, bit for bit
    assert loaded.attrs["options"] == ds.attrs["options"]
    assert loaded.attrs["nothing"] is None and loaded.attrs["flag"] is False
    assert loaded.attrs["pair"] == [1, 2]
    np.testing.assert_array_equal(loaded.attrs["array"], [1.0, 2.0])
    # The in-memory dataset was not changed by the encoding.
    assert ds.attrs["options"]["drag"] is True and "json_attrs" not in ds.attrs


def test_saving_a_loaded_dataset_again_is_exact(tmp_path):
    first = store.load_dataset(store.save_dataset(_dataset(), tmp_path / "a.nc"))
    again = store.load_dataset(store.save_dataset(first, tmp_path / "b.nc"))
    _assert_same(again, first)


def test_load_closes_the_file(tmp_path):
    path = store.save_dataset(_dataset(), tmp_path / "a.nc")
    store.load_dataset(path)
    store.load_attrs(path)
    if os.path.isdir("/proc/self/fd"):
        targets = {
            os.path.realpath(os.path.join("/proc/self/fd", fd))
            for fd in os.listdir("/proc/self/fd")
        }
        assert os.path.realpath(path) not in targets
    store.save_dataset(_dataset().isel(sample=[0]), path)  # overwrite while "in use"
    assert store.load_dataset(path).sizes["sample"] == 1


def test_failed_save_keeps_the_old_file_and_leaves_no_temporary(tmp_path):
    path = store.save_dataset(_dataset(), tmp_path / "results.nc")
    before = path.read_bytes()
    broken = _dataset().assign_attrs(unstorable=object())
    with pytest.raises(TypeError, match="unstorable"):
        store.save_dataset(broken, path)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.nc"]


def test_reserved_attribute_name_is_refused(tmp_path):
    with pytest.raises(ValueError, match="reserved"):
        store.save_dataset(xr.Dataset(attrs={store.JSON_ATTRS: "x"}), tmp_path / "a.nc")


def test_truncated_file_raises_oserror(tmp_path):
    path = store.save_dataset(_dataset(), tmp_path / "a.nc")
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    with pytest.raises(OSError):
        store.load_dataset(path)
    with pytest.raises(OSError):
        store.load_attrs(path)


def test_text_is_written_atomically(tmp_path):
    path = store.save_text("a = 1\n", tmp_path / "study.toml")
    assert store.read_text(path) == "a = 1\n"
    assert [p.name for p in tmp_path.iterdir()] == ["study.toml"]


def test_provenance_attrs_are_netcdf_legal_and_complete(tmp_path):
    text = '[study]\nname = "x"\n'
    created = datetime(2024, 5, 1, 12, 0, tzinfo=UTC)
    attrs = store.provenance_attrs(
        study_text=text,
        seed=None,
        solver_options={"drag": True, "duration": 30.0},
        design_kind="sobol",
        factor_units={"water_depth": "m"},
        created=created,
    )
    assert attrs["study_sha256"] == hashlib.sha256(text.encode()).hexdigest()
    assert json.loads(attrs["solver_options"]) == {"drag": True, "duration": 30.0}
    assert json.loads(attrs["factor_units"]) == {"water_depth": "m"}
    assert attrs["created"] == "2024-05-01T12:00:00+00:00"
    assert attrs["seed"] == "none"
    assert (
        store.provenance_attrs(
            study_text=text, seed=0, solver_options={}, design_kind="oat", factor_units={}
        )["seed"]
        == 0
    )
    import recoil_uq

    assert attrs["recoil_uq_version"] == recoil_uq.__version__
    path = store.save_dataset(xr.Dataset(attrs=attrs), tmp_path / "p.nc")
    with xr.open_dataset(path, engine=store.ENGINE) as raw:
        assert store.JSON_ATTRS not in raw.attrs  # nothing needed the JSON fallback
    assert store.load_attrs(path) == attrs
