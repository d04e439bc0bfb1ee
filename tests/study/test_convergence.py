"""Convergence of Sobol' indices along the nested prefixes of our Sobol' design
(recoil_uq.study.convergence), Ishigami through our runner."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from recoil_uq.study.analysis import sobol_indices
from recoil_uq.study.convergence import (prefix_sizes, sobol_convergence, sobol_prefix,
                                         top_order_probability)
from recoil_uq.study.designs import FactorRange, sobol_design
from recoil_uq.study.runner import run_samples

from evaluators import ishigami

ISHIGAMI = [FactorRange(name, -math.pi, math.pi) for name in ("x1", "x2", "x3")]
#: Ishigami without failed runs (the evaluator's status flags y > flag_above as "high").
EVALUATE = functools.partial(ishigami, flag_above=math.inf)


@pytest.mark.parametrize("second_order, groups", [(False, None), (True, None),
                                                  (False, ("g", None, "g"))])
def test_every_power_of_two_prefix_is_the_design_sampled_at_that_n(second_order, groups):
    """SALib's sampler draws the first N points of one scrambled Sobol' sequence
    (scipy.stats.qmc.Sobol, scrambling fixed by the seed) and lays them out block by block,
    so the design at N is the first N blocks of the design at 2N, bit for bit."""
    factors = [FactorRange(f.name, f.low, f.high, g) for f, g in
               zip(ISHIGAMI, groups or (None,) * 3)]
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
    results = run_samples(design.samples, EVALUATE, chunk_dir=tmp_path_factory.mktemp("c"),
                          chunk_size=4096, progress=False)
    return design, results


def test_row_at_the_full_n_is_the_analysis_of_the_whole_design(ishigami_run):
    design, results = ishigami_run
    convergence = sobol_convergence(design, results, ["y"], seed=3, num_resamples=50)
    assert convergence["n_base"].values.tolist() == [16, 32, 64, 128, 256, 512, 1024, 2048,
                                                     4096]
    whole = sobol_indices(design, results, ["y"], seed=3, num_resamples=50)
    for name in ("S1", "S1_conf", "ST", "ST_conf"):
        row = convergence[name].sel(n_base=4096)
        assert row.values.tobytes() == whole[name].values.tobytes(), name
    # each row is the analysis of that prefix on its own
    half = sobol_prefix(design, 2048)
    alone = sobol_indices(half, results.isel(sample=slice(0, len(half))), ["y"], seed=3,
                          num_resamples=50)
    assert convergence["ST"].sel(n_base=2048).values.tobytes() == alone["ST"].values.tobytes()


def test_interval_width_shrinks_like_one_over_root_n(ishigami_run):
    """Bootstrap half-widths of S1 and ST of Ishigami on the prefixes N = 64 ... 4096:
    the least-squares slope of the mean log half-width against log N is -0.5 +- 0.1
    (Monte Carlo rate; issue 11)."""
    design, results = ishigami_run
    convergence = sobol_convergence(design, results, ["y"], seed=3, min_n=64)
    widths = np.concatenate([convergence["S1_conf"].values, convergence["ST_conf"].values],
                            axis=1)[:, :, 0]
    slope = np.polyfit(np.log(convergence["n_base"].values), np.log(widths).mean(axis=1),
                       1)[0]
    assert slope == pytest.approx(-0.5, abs=0.1)


def test_top_order_probability_from_the_bootstrap_resamples(ishigami_run):
    """Ishigami's total indices order x1 (0.5576) > x2 (0.4424) > x3 (0.2437): at
    N = 4096 every one of 100 resamples keeps that order; at N = 16 the order is far from
    settled. The same seed gives the same probabilities."""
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
