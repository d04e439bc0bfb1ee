"""P(unsafe) and P(fail) per acceptance check of force-balance results (model-spec-engineering
E8; issue 10 item 5) in the uncertainty analysis: exact counts on a synthetic dataset, and a
tiny real force-balance study whose indices must agree with a recount of its results.nc."""

from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from recoil_uq.model.metrics import CHECKS
from recoil_uq.study import store
from recoil_uq.study.analysis import analyze, wilson_interval
from recoil_uq.study.designs import Distribution, uncertainty_design
from recoil_uq.study.pipeline import run_study

REPO = Path(__file__).resolve().parents[2]


def _synthetic(n=20):
    """clearance fails on samples 0-4, stroke_up on 3-6, the other checks pass: 7 unsafe runs;
    sample 19 failed (status) and fails every check, so that only ``failed="drop"`` counts."""
    design = uncertainty_design(
        {"x": Distribution("uniform", {"low": 0.0, "high": 1.0})}, n, seed=1
    )
    passes = {k: np.ones(n, dtype=bool) for k in CHECKS}
    passes["clearance"][0:5] = False
    passes["stroke_up"][3:7] = False
    y = design.samples["x"].to_numpy().copy()
    status = np.array(["ok"] * n, dtype=object)
    status[19] = "invalid input: test"
    y[19] = np.nan
    for k in CHECKS:
        passes[k][19] = False
    safe = np.logical_and.reduce(list(passes.values()))
    data = {
        "y": ("sample", y, {"units": "m"}),
        "status": ("sample", status),
        "safe": ("sample", safe),
        **{f"pass_{k}": ("sample", v) for k, v in passes.items()},
    }
    return design, xr.Dataset(data)


def test_synthetic_counts_are_exact():
    design, results = _synthetic()
    ds = analyze(design, results, outputs=["y"], failed="drop", conf_level=0.9)
    assert ds.attrs["n_used"] == 19
    assert int(ds.n_unsafe) == 7
    assert float(ds.unsafe_probability) == 7 / 19
    assert (float(ds.unsafe_probability_low), float(ds.unsafe_probability_high)) == wilson_interval(
        7, 19, 0.9
    )
    assert list(ds.check.values) == list(CHECKS)
    expected = {k: 0 for k in CHECKS} | {"clearance": 5, "stroke_up": 4}
    for k, count in expected.items():
        part = ds.sel(check=k)
        assert int(part.n_fail) == count
        assert float(part.fail_probability) == count / 19
        assert (
            float(part.fail_probability_low),
            float(part.fail_probability_high),
        ) == wilson_interval(count, 19, 0.9)
    assert "collision_probability" not in ds  # no min_clearance in these results


def test_paper_results_have_no_acceptance_probabilities():
    design, results = _synthetic()
    results = results.drop_vars(["safe", *(f"pass_{k}" for k in CHECKS)])
    ds = analyze(design, results, outputs=["y"], failed="drop")
    assert "unsafe_probability" not in ds and "check" not in ds.coords


def test_real_force_balance_study(tmp_path):
    """12 Latin hypercube runs of the force balance with the ARS (about 2 s)."""
    out = tmp_path / "eng"
    run_study(
        REPO / "tests" / "studies" / "engineering_uncertainty_small.toml", out, progress=False
    )
    results = store.load_dataset(out / "results.nc")
    indices = store.load_dataset(out / "indices.nc")
    n = results.sizes["sample"]
    unsafe = int((~results["safe"].values.astype(bool)).sum())
    assert 0 < unsafe < n  # the tension range gives both outcomes
    assert int(indices.n_unsafe) == unsafe
    assert float(indices.unsafe_probability) == pytest.approx(unsafe / n, rel=1e-15)
    failed = [s.split(",") for s in results["failed_checks"].values.astype(str) if s]
    for k in CHECKS:
        count = sum(k in names for names in failed)
        assert int(indices.n_fail.sel(check=k)) == count
        assert int((~results[f"pass_{k}"].values.astype(bool)).sum()) == count
        low, high = wilson_interval(count, n, float(indices.attrs["conf_level"]))
        assert float(indices.fail_probability_low.sel(check=k)) == pytest.approx(low, abs=1e-15)
        assert float(indices.fail_probability_high.sel(check=k)) == pytest.approx(high, abs=1e-15)
