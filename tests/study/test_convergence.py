"""Convergence of Sobol' indices along the nested prefixes of our Sobol' design
(recoil_uq.study.convergence), Ishigami through our runner."""

from __future__ import annotations

import functools
import math
import re

import evaluators
import numpy as np
import pytest
from evaluators import ISHIGAMI_S1, ISHIGAMI_ST, ishigami, markers_per_chunk

from recoil_uq.errors import StudyError
from recoil_uq.study import pipeline, store
from recoil_uq.study.analysis import sobol_indices
from recoil_uq.study.convergence import (
    prefix_sizes,
    sobol_convergence,
    sobol_prefix,
    top_order_probability,
)
from recoil_uq.study.designs import FactorRange, sobol_design
from recoil_uq.study.parser import parse_study
from recoil_uq.study.pipeline import CONVERGENCE_FILE, analyze_dir, run_study
from recoil_uq.study.runner import run_samples, scan_chunks

ISHIGAMI = [FactorRange(name, -math.pi, math.pi) for name in ("x1", "x2", "x3")]
#: Ishigami without failed runs (the evaluator's status flags y > flag_above as "high").
EVALUATE = functools.partial(ishigami, flag_above=math.inf)


@pytest.mark.parametrize(
    "second_order, groups", [(False, None), (True, None), (False, ("g", None, "g"))]
)
def test_every_power_of_two_prefix_is_the_design_sampled_at_that_n(second_order, groups):
    """SALib's sampler draws the first N points of one scrambled Sobol' sequence
    (scipy.stats.qmc.Sobol, scrambling fixed by the seed) and lays them out block by block,
    so the design at N is the first N blocks of the design at 2N, bit for bit."""
    factors = [
        FactorRange(f.name, f.low, f.high, g) for f, g in zip(ISHIGAMI, groups or (None,) * 3)
    ]
    full = sobol_design(factors, 256, second_order=second_order, seed=7)
    for n in (2, 4, 16, 64, 128):
        direct = sobol_design(factors, n, second_order=second_order, seed=7)
        prefix = sobol_prefix(full, n)
        assert prefix.samples.to_numpy().tobytes() == direct.samples.to_numpy().tobytes()
        assert prefix.labels.equals(direct.labels)
        assert prefix.settings == direct.settings


def test_every_power_of_two_prefix_is_balanced():
    """The property that makes a prefix a valid Saltelli design on its own: the first 2^m
    points of a scrambled (LMS + shift) Sobol' sequence put exactly one point in each of the
    2^m intervals [j 2^-m, (j + 1) 2^-m) of every coordinate, in A and in B (a (0, m, 1)-net
    in each dimension; Owen 1998 / scipy.stats.qmc.Sobol docs)."""
    unit = [FactorRange(name, 0.0, 1.0) for name in ("x1", "x2", "x3")]
    design = sobol_design(unit, 512, seed=20190406)
    for n in prefix_sizes(512, 2):
        rows = sobol_prefix(design, n)
        for matrix in ("A", "B"):
            points = rows.samples[(rows.labels["matrix"] == matrix).to_numpy()].to_numpy()
            cells = np.floor(points * n).astype(int)
            for column in cells.T:
                assert sorted(column) == list(range(n)), (n, matrix)


@pytest.fixture(scope="module")
def ishigami_run(tmp_path_factory):
    """Ishigami on a 4096-point Sobol' design through our runner (chunked, on disk)."""
    design = sobol_design(ISHIGAMI, 4096, seed=3)
    results = run_samples(
        design.samples,
        EVALUATE,
        chunk_dir=tmp_path_factory.mktemp("c"),
        chunk_size=4096,
        progress=False,
    )
    return design, results


def test_row_at_the_full_n_is_the_analysis_of_the_whole_design(ishigami_run):
    design, results = ishigami_run
    convergence = sobol_convergence(design, results, ["y"], seed=3, num_resamples=50)
    assert convergence["n_base"].values.tolist() == [16, 32, 64, 128, 256, 512, 1024, 2048, 4096]
    whole = sobol_indices(design, results, ["y"], seed=3, num_resamples=50)
    for name in ("S1", "S1_conf", "ST", "ST_conf"):
        row = convergence[name].sel(n_base=4096)
        assert row.values.tobytes() == whole[name].values.tobytes(), name
    # each row is the analysis of that prefix on its own
    half = sobol_prefix(design, 2048)
    alone = sobol_indices(
        half, results.isel(sample=slice(0, len(half))), ["y"], seed=3, num_resamples=50
    )
    assert convergence["ST"].sel(n_base=2048).values.tobytes() == alone["ST"].values.tobytes()


def test_interval_width_shrinks_like_one_over_root_n(ishigami_run):
    """Bootstrap half-widths of S1 and ST of Ishigami on the prefixes N = 64 ... 4096:
    the least-squares slope of the mean log half-width against log N is -0.5 +- 0.1
    (Monte Carlo rate; issue 11)."""
    design, results = ishigami_run
    convergence = sobol_convergence(design, results, ["y"], seed=3, min_n=64)
    widths = np.concatenate([convergence["S1_conf"].values, convergence["ST_conf"].values], axis=1)[
        :, :, 0
    ]
    slope = np.polyfit(np.log(convergence["n_base"].values), np.log(widths).mean(axis=1), 1)[0]
    assert slope == pytest.approx(-0.5, abs=0.1)


def test_top_order_probability_from_the_bootstrap_resamples(ishigami_run):
    """Ishigami's total indices order x1 (0.5576) > x2 (0.4424) > x3 (0.2437): at
    N = 4096 every one of 100 resamples keeps that order; at N = 16 it is not settled (about 0.8
    of the resamples keep it, against the 0.95 that settles a ranking). The same seed gives the same
    probabilities."""
    design, results = ishigami_run
    convergence = sobol_convergence(design, results, ["y"], seed=3)
    probability = convergence["top_order_probability"].sel(output="y")
    assert probability.sel(n_base=4096) == 1.0
    assert probability.sel(n_base=16) < 0.9
    assert np.all((probability >= 0.0) & (probability <= 1.0))
    again = sobol_convergence(design, results, ["y"], seed=3)
    assert again["top_order_probability"].identical(convergence["top_order_probability"])
    indices = sobol_indices(design, results, ["y"], seed=3, keep_resamples=True)
    assert indices["ST_resamples"].sizes == {"resample": 100, "factor": 3, "output": 1}
    assert float(top_order_probability(indices).sel(output="y")) == 1.0


# --------------------------------------------------------------------------------------------
# automatic stopping (design.stop), Ishigami as the model of a study

#: Three recoil factors standing for x1, x2, x3 (each mapped onto [-pi, pi] by the evaluator).
RANGES = {"phase_deg": (0.0, 360.0), "water_depth": (1000.0, 3000.0), "heave_amplitude": (3.0, 9.0)}
STOP_STUDY = """\
[study]
name = "ishigami-stop"
seed = 5
chunk_size = 2048
outputs = ["max_clearance"]

[design]
kind = "sobol"
n = 256
stop = {{ ci_width = {width}, max_n = {max_n} }}

[factors]
phase_deg = {{ low = 0, high = 360 }}
water_depth = {{ low = 1000, high = 3000 }}
heave_amplitude = {{ low = 3, high = 9 }}
"""


def _run_ishigami_study(tmp_path, monkeypatch, text, markers=None):
    study = tmp_path / "stop.toml"
    study.write_text(text)
    evaluate = functools.partial(
        evaluators.ishigami_simulate, ranges=RANGES, marker_dir=str(markers or "")
    )
    monkeypatch.setattr(pipeline, "simulate", evaluate)
    return run_study(study, tmp_path / "out", progress=False)


def test_automatic_stop_at_ci_width_reaches_the_closed_forms(tmp_path, monkeypatch):
    """ci_width = 0.05: the study doubles N from 256 until every S1/ST interval (full width,
    95 %) is <= 0.05, reports where and why it stopped, and then every index agrees with
    Ishigami's closed form (SALib's Ishigami docstring) within its own interval; convergence.nc
    ends at that N with the values of indices.nc."""
    markers = tmp_path / "markers"
    markers.mkdir()
    result = _run_ishigami_study(
        tmp_path, monkeypatch, STOP_STUDY.format(width=0.05, max_n=65536), markers
    )
    indices = result.indices
    n = indices.attrs["n_base_samples"]
    assert indices.attrs["stop_reason"] == "ci_width"
    assert f"stopped at N = {n}" in indices.attrs["stop_message"]
    assert 256 < n < 65536 and len(result.results.sample) == n * 5
    stages = [int(s) for s in indices.attrs["stop_stages"].split(", ")]
    assert stages == [256 * 2**k for k in range(len(stages))] and stages[-1] == n
    for key, exact in (("S1", ISHIGAMI_S1), ("ST", ISHIGAMI_ST)):
        estimate = indices[key].sel(output="max_clearance").values
        half = indices[f"{key}_conf"].sel(output="max_clearance").values
        assert np.all(2.0 * half <= 0.05), (key, half)
        assert np.all(np.abs(estimate - np.asarray(exact)) <= half), (key, estimate, half)
    convergence = store.load_dataset(result.out_dir / CONVERGENCE_FILE)
    assert int(convergence["n_base"][-1]) == n
    assert convergence.attrs["stop_reason"] == "ci_width"
    assert convergence["ST"].sel(n_base=n).values.tobytes() == indices["ST"].values.tobytes()
    # each run was made once: the stages extended the design, they did not redo it
    assert sum(markers_per_chunk(markers).values()) == len(scan_chunks(result.out_dir / "chunks"))
    assert set(markers_per_chunk(markers).values()) == {1}


def test_automatic_stop_at_max_n_says_so(tmp_path, monkeypatch):
    result = _run_ishigami_study(tmp_path, monkeypatch, STOP_STUDY.format(width=0.01, max_n=1024))
    attrs = result.indices.attrs
    assert attrs["n_base_samples"] == 1024
    assert attrs["stop_reason"] == "max_n"
    assert attrs["stop_widest_interval"] > 0.01
    assert attrs["stop_stages"] == "256, 512, 1024"
    assert "before the intervals converged" in attrs["stop_message"]
    # analyze_dir finds the N the run reached
    again = analyze_dir(result.out_dir)
    assert again.indices.drop_attrs().identical(result.indices.drop_attrs())


@pytest.mark.parametrize(
    "stop, message",
    [
        ("{ ci_width = 0.05 }", "design.stop.max_n is missing"),
        (
            "{ ci_width = 0.05, max_n = 1000 }",
            "design.stop.max_n = 1000: must be a power of two >= design.n = 256",
        ),
        ("{ ci_width = 0.05, max_n = 128 }", "design.stop.max_n = 128: must be a power of two"),
        (
            "{ ci_width = 0, max_n = 1024 }",
            "design.stop.ci_width = 0: the largest accepted full width",
        ),
        ("{ ci_width = 0.05, max_n = 1024, min_n = 2 }", "design.stop.min_n = 2: unknown key"),
        ("0.05", "design.stop = 0.05: expected a table"),
    ],
)
def test_bad_stop_rules_are_refused_naming_the_key(stop, message):
    text = STOP_STUDY.format(width=0.05, max_n=1024).replace(
        "stop = { ci_width = 0.05, max_n = 1024 }", f"stop = {stop}"
    )
    with pytest.raises(StudyError, match=re.escape(message)):
        parse_study(text)
