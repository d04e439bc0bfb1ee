"""Regional sensitivity of pass/fail outcomes and moment-independent delta indices on
uncertainty designs (recoil_uq.study.analysis.regional_sensitivity / delta_indices, from
SALib), and their place in a study ([analysis] rsa / delta -> OUT/regional.nc)."""

from __future__ import annotations

import functools
import re

import evaluators
import numpy as np
import pytest
import xarray as xr

from recoil_uq.errors import StudyError
from recoil_uq.study import pipeline, store
from recoil_uq.study.analysis import regional_sensitivity
from recoil_uq.study.designs import Distribution, uncertainty_design
from recoil_uq.study.parser import parse_study
from recoil_uq.study.pipeline import REGIONAL_FILE, run_study

UNIT = Distribution("uniform", {"low": 0.0, "high": 1.0})


def test_rsa_finds_the_one_factor_that_decides_pass_or_fail():
    """g = (x1 - 0.7)(1 + x2 + x3) on U[0, 1]^3, unsafe when g > 0: pass/fail depends on x1
    only (1 + x2 + x3 > 0), the size of g on all three. Statistic: the two-sample Smirnov
    distance between a factor's empirical CDFs of safe and unsafe runs. x1 separates
    completely (distance 1, the CDFs part at x1 = 0.7); x2 and x3 do not (distance < 0.1
    and p-value > 0.01 for 2000 LHS runs). SALib's RSA (Cramér-von Mises per quantile bin
    of g) ranks x1 first too."""
    design = uncertainty_design({"x1": UNIT, "x2": UNIT, "x3": UNIT}, 2000, seed=2)
    x = design.samples
    g = (x["x1"] - 0.7) * (1.0 + x["x2"] + x["x3"])
    results = xr.Dataset({"g": ("sample", g.to_numpy(), {"units": "m"})})
    rsa = regional_sensitivity(design, results, "g", threshold=0.0, unsafe="above")
    ks = rsa["ks_statistic"].to_series()
    assert ks["x1"] == 1.0
    assert ks["x2"] < 0.1 and ks["x3"] < 0.1
    assert rsa["ks_pvalue"].sel(factor=["x2", "x3"]).min() > 0.01
    strongest = rsa["rsa"].max("rsa_bin").to_series()
    assert strongest.idxmax() == "x1" and strongest["x1"] > 3 * strongest.drop("x1").max()
    assert rsa.attrs["n_unsafe"] == int((g > 0).sum()) and rsa.attrs["rsa_rule"] == "g > 0 m"
    value = rsa["ecdf_value"].sel(factor="x1")
    safe, unsafe = (rsa[f"ecdf_{k}"].sel(factor="x1") for k in ("safe", "unsafe"))
    assert np.all(safe.where(value >= 0.7, drop=True) == 1.0)
    assert np.all(unsafe.where(value < 0.7, drop=True) == 0.0)


def test_rsa_when_nothing_fails_says_so():
    design = uncertainty_design({"x1": UNIT, "x2": UNIT}, 200, seed=1)
    results = xr.Dataset({"g": ("sample", design.samples["x1"].to_numpy())})
    rsa = regional_sensitivity(design, results, "g", threshold=2.0)
    assert rsa.attrs["n_safe"] == 0 and "every run is unsafe" in rsa.attrs["rsa_notes"]
    assert np.all(np.isnan(rsa["ks_statistic"]))


STUDY = """\
[study]
name = "ishigami-lhs"
seed = 17
outputs = ["max_clearance"]

[design]
kind = "latin_hypercube"
n = 2000

[factors]
phase_deg = {{ distribution = "uniform", low = 0, high = 360 }}
water_depth = {{ distribution = "uniform", low = 1000, high = 3000 }}
heave_amplitude = {{ distribution = "uniform", low = 3, high = 9 }}

[analysis]
{analysis}
"""
RANGES = {"phase_deg": (0.0, 360.0), "water_depth": (1000.0, 3000.0), "heave_amplitude": (3.0, 9.0)}


def test_delta_of_ishigami_matches_salibs_published_values(tmp_path, monkeypatch):
    """Ishigami (a = 7, b = 0.1) through a Latin hypercube study (2000 runs, each factor
    mapped affinely onto [-pi, pi]): delta = 0.210, 0.358, 0.155 with SALib's own
    tolerances (atol 0.05, rtol 0.1), the values of SALib's tests/test_regression.py
    (test_regression_delta, 10000 LHS runs). The study also writes the RSA of
    max_clearance > 8 (the Ishigami output) to OUT/regional.nc."""
    study = tmp_path / "lhs.toml"
    study.write_text(
        STUDY.format(
            analysis="delta = true\nrsa = true\n"
            'rsa_output = "max_clearance"\nrsa_threshold = 8.0\n'
            'rsa_unsafe = "above"'
        )
    )
    monkeypatch.setattr(
        pipeline, "simulate", functools.partial(evaluators.ishigami_simulate, ranges=RANGES)
    )
    result = run_study(study, tmp_path / "out", progress=False)
    regional = store.load_dataset(tmp_path / "out" / REGIONAL_FILE)
    assert regional.identical(result.regional)
    delta = regional["delta"].sel(output="max_clearance").values
    np.testing.assert_allclose(delta, [0.210, 0.358, 0.155], atol=5e-2, rtol=1e-1)
    assert np.all(regional["delta_conf"] > 0)
    assert regional.attrs["rsa_rule"] == "max_clearance > 8 m"
    assert regional["rsa"].sizes == {"rsa_bin": 10, "factor": 3}
    assert regional.attrs["n_unsafe"] == int((result.results["max_clearance"] > 8).sum())


@pytest.mark.parametrize(
    "analysis, message",
    [
        (
            'rsa_output = "min_clearance"',
            'analysis.rsa_output = "min_clearance": set analysis.rsa = true',
        ),
        ('rsa = true\nrsa_output = "max_clearance"', "analysis.rsa_threshold is missing"),
        (
            'rsa = true\nrsa_output = "collision"',
            'analysis.rsa_output = "collision": unknown metric',
        ),
        ('rsa = true\nrsa_unsafe = "left"', 'analysis.rsa_unsafe = "left": unknown side'),
        ("rsa = true\nrsa_bins = 1", "analysis.rsa_bins = 1: must be >= 2"),
        ("delta_resamples = 5", "analysis.delta_resamples = 5: set analysis.delta = true"),
        ("delta = 1", "analysis.delta = 1: expected true or false"),
    ],
)
def test_bad_regional_keys_are_refused_naming_the_key(analysis, message):
    with pytest.raises(StudyError, match=re.escape(message)):
        parse_study(STUDY.format(analysis=analysis))


def test_regional_defaults():
    study = parse_study(STUDY.format(analysis="rsa = true"))
    assert study.regional_options == {
        "rsa": True,
        "delta": False,
        "rsa_output": "min_clearance",
        "rsa_threshold": 0.0,
        "rsa_unsafe": "below",
        "rsa_bins": 10,
        "seed": 17,
    }
    assert "rsa" not in study.analysis_options
