"""Designs: reproducibility, layouts, distributions, and the designs of the shipped studies."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from recoil_uq.model.factors import FACTORS, PAPER_FACTORS, base_values
from recoil_uq.study.designs import (
    Distribution,
    DistributionError,
    FactorRange,
    Sweep,
    as_generator,
    grid_design,
    morris_design,
    sobol_design,
    sweep_design,
    uncertainty_design,
)
from recoil_uq.study.parser import load_study, parse_study
from recoil_uq.study.plan import build_design, design_factors

ROOT = Path(__file__).resolve().parents[2]
TEST_STUDIES = Path(__file__).resolve().parents[1] / "studies"

RANGES = [FactorRange("x1", 0.0, 1.0), FactorRange("x2", -5.0, 5.0), FactorRange("x3", 10.0, 20.0)]
NORMAL = {
    "x": Distribution("normal", {"mean": 1.0, "std": 2.0}),
    "y": Distribution("triangular", {"low": 0.0, "mode": 1.0, "high": 4.0}),
}

BUILDERS = {
    "sobol": lambda seed: sobol_design(RANGES, 16, second_order=True, seed=seed),
    "morris": lambda seed: morris_design(RANGES, 6, seed=seed),
    "morris_optimal": lambda seed: morris_design(RANGES, 12, optimal_trajectories=4, seed=seed),
    "monte_carlo": lambda seed: uncertainty_design(NORMAL, 32, method="monte_carlo", seed=seed),
    "latin_hypercube": lambda seed: uncertainty_design(NORMAL, 32, seed=seed),
}


@pytest.mark.parametrize("kind", list(BUILDERS))
def test_same_seed_same_design_different_seed_different(kind):
    build = BUILDERS[kind]
    a, b, c = build(42), build(42), build(43)
    pd.testing.assert_frame_equal(a.samples, b.samples)
    assert not a.samples.equals(c.samples)
    # 0 is a seed like any other (not "no seed")
    pd.testing.assert_frame_equal(build(0).samples, build(0).samples)
    # a SeedSequence is accepted and reproducible
    ss = np.random.SeedSequence(42)
    pd.testing.assert_frame_equal(build(ss).samples, build(ss).samples)
    assert ss.n_children_spawned == 0  # the caller's SeedSequence is not advanced


def test_no_seed_draws_fresh_entropy():
    assert not BUILDERS["sobol"](None).samples.equals(BUILDERS["sobol"](None).samples)


@pytest.mark.parametrize("seed", [True, -1, 1.5, np.random.default_rng(1), "1"])
def test_bad_seeds(seed):
    with pytest.raises((TypeError, ValueError)):
        as_generator(seed)


def test_sobol_layout_and_power_of_two():
    design = sobol_design(RANGES, 8, second_order=True, seed=1)
    assert len(design) == 8 * (2 * 3 + 2)
    labels = design.labels
    block0 = labels[labels.block == 0]
    assert list(block0.matrix) == ["A", "AB", "AB", "AB", "BA", "BA", "BA", "B"]
    assert list(block0.moved) == ["", "x1", "x2", "x3", "x1", "x2", "x3", ""]
    x = design.samples.to_numpy()[:8]
    a, b = x[0], x[7]
    np.testing.assert_array_equal(x[2], [a[0], b[1], a[2]])  # AB_2: x2 from B
    np.testing.assert_array_equal(x[5], [b[0], a[1], b[2]])  # BA_2: x2 from A
    for f in RANGES:
        assert design.samples[f.name].between(f.low, f.high).all()
    for n in (0, 1, 6, 1000, 8.0, True):
        with pytest.raises(ValueError, match="power of two"):
            sobol_design(RANGES, n, seed=1)


def test_sobol_groups_move_together():
    ranges = [
        RANGES[0],
        FactorRange("x2", -5.0, 5.0, group="g"),
        FactorRange("x3", 10.0, 20.0, group="g"),
    ]
    design = sobol_design(ranges, 8, seed=1)
    assert design.problem["groups"] == ["x1", "g", "g"]
    assert len(design) == 8 * (2 + 2)
    x = design.samples.to_numpy()
    a, ab_g, b = x[0], x[2], x[3]
    np.testing.assert_array_equal(ab_g, [a[0], b[1], b[2]])
    with pytest.raises(ValueError, match="also the name of a factor"):
        sobol_design([RANGES[0], FactorRange("x2", 0.0, 1.0, group="x1")], 8, seed=1)
    # one group has S1 = ST = 1 by definition (and SALib's sampler would ignore it)
    one_group = [FactorRange("a", 0, 1, group="g"), FactorRange("b", 0, 1, group="g")]
    for single in ([RANGES[0]], one_group):
        with pytest.raises(ValueError, match="at least 2 factors or groups"):
            sobol_design(single, 8, seed=1)
        with pytest.raises(ValueError, match="at least 2 factors or groups"):
            morris_design(single, 4, seed=1)


def test_morris_trajectories_move_one_group_by_delta():
    levels = 4
    design = morris_design(RANGES, 5, levels=levels, seed=3)
    assert len(design) == 5 * 4
    delta = levels / (2 * (levels - 1))
    width = np.array([f.high - f.low for f in RANGES])
    for _, rows in design.samples.groupby(design.labels.trajectory):
        steps = np.diff(rows.to_numpy(), axis=0) / width
        moved = np.abs(steps) > 1e-12
        assert moved.sum(axis=1).tolist() == [1, 1, 1]  # one factor per step
        assert sorted(np.argmax(moved, axis=1)) == [0, 1, 2]  # each factor once
        np.testing.assert_allclose(np.abs(steps[moved]), delta)
    optimal = morris_design(RANGES, 12, optimal_trajectories=4, seed=3)
    assert len(optimal) == 4 * 4 and optimal.settings["n_trajectories"] == 4
    for bad in ({"levels": 3}, {"levels": 0}, {"optimal_trajectories": 6}):
        with pytest.raises(ValueError):
            morris_design(RANGES, 6, seed=1, **bad)


def test_latin_hypercube_stratifies_every_marginal():
    n = 50
    design = uncertainty_design(NORMAL, n, seed=9)
    for name, dist in NORMAL.items():
        strata = np.floor(dist.frozen().cdf(design.samples[name].to_numpy()) * n).astype(int)
        assert sorted(strata) == list(range(n))


def test_distribution_conventions():
    trunc = Distribution("truncnormal", {"mean": 25.4, "std": 2.0, "low": 22.0, "high": 27.0})
    frozen = trunc.frozen()
    # scipy's a, b are standardised: (bound - mean) / std
    assert frozen.support() == pytest.approx((22.0, 27.0))
    expected = stats.truncnorm((22.0 - 25.4) / 2.0, (27.0 - 25.4) / 2.0, loc=25.4, scale=2.0)
    assert frozen.mean() == pytest.approx(expected.mean())
    design = uncertainty_design({"w": trunc}, 2000, seed=1)
    w = design.samples["w"]
    assert w.between(22.0, 27.0).all()
    assert w.mean() == pytest.approx(expected.mean(), abs=2e-3)  # LHS: tight
    lognormal = Distribution("lognormal", {"median": 2.0, "log_std": 0.3}).frozen()
    assert lognormal.median() == pytest.approx(2.0)
    assert np.log(lognormal.ppf(0.8413447460685429)) == pytest.approx(np.log(2.0) + 0.3)
    triangular = Distribution("triangular", {"low": 1.0, "mode": 2.0, "high": 5.0}).frozen()
    assert triangular.mean() == pytest.approx((1 + 2 + 5) / 3)
    uniform = Distribution("uniform", {"low": -1.0, "high": 3.0}).frozen()
    assert (uniform.mean(), uniform.var()) == pytest.approx((1.0, 16 / 12))
    assert Distribution("normal", {"mean": 1, "std": 2}).describe() == "normal(mean=1, std=2)"


@pytest.mark.parametrize(
    "kind, params, parameter",
    [
        ("normal", {"mean": 0.0, "std": 0.0}, "std"),
        ("normal", {"mean": 0.0}, "std"),
        ("normal", {"mean": 0.0, "std": 1.0, "sigma": 1.0}, "sigma"),
        ("lognormal", {"median": -1.0, "log_std": 0.1}, "median"),
        ("triangular", {"low": 0.0, "mode": 3.0, "high": 2.0}, "mode"),
        ("uniform", {"low": 2.0, "high": 2.0}, "high"),
        ("truncnormal", {"mean": 5.0, "std": 1.0, "low": 0.0, "high": 4.0}, "mean"),
        ("gamma", {"a": 1.0}, "distribution"),
    ],
)
def test_bad_distributions(kind, params, parameter):
    with pytest.raises(DistributionError) as info:
        Distribution(kind, params)
    assert info.value.parameter == parameter


def test_sweep_and_grid_designs():
    base = {"a": 1.0, "b": 2.0, "c": 3.0}
    design = sweep_design([Sweep("A", "a", (5, 6)), Sweep("B", "b", (7,), fixed={"c": 9})], base)
    assert design.samples.to_numpy().tolist() == [[5, 2, 3], [6, 2, 3], [1, 7, 9]]
    assert list(design.labels.sweep) == ["A", "A", "B"]
    assert base == {"a": 1.0, "b": 2.0, "c": 3.0}  # caller's mapping untouched
    grid = grid_design({"b": [1, 2], "a": [3, 4, 5]}, base)
    assert list(grid.samples.columns) == ["a", "b", "c"]
    assert grid.samples[["b", "a"]].to_numpy().tolist() == [
        [1, 3],
        [1, 4],
        [1, 5],
        [2, 3],
        [2, 4],
        [2, 5],
    ]
    with pytest.raises(ValueError, match="distinct"):
        grid_design({"a": [1, 1]})


def test_salib_does_not_mutate_our_problem():
    design = sobol_design(RANGES, 8, seed=1)
    assert set(design.problem) == {"num_vars", "names", "bounds"}
    design = morris_design(RANGES, 4, seed=1)
    assert set(design.problem) == {"num_vars", "names", "bounds"}


# --------------------------------------------------------------------------------------------
# the shipped studies


def test_section_4_4_design():
    design = build_design(load_study(ROOT / "studies" / "section_4_4.toml"))
    # the paper's seven factors only: its formulation takes no force-balance factor
    assert list(design.samples.columns) == list(PAPER_FACTORS)
    assert len(design) == 12 + 6 + 4 + 6 + 4 + 3 + 3
    base = {name: base_values()[name] for name in PAPER_FACTORS}
    by_sweep = dict(list(design.samples.groupby(design.labels.sweep, sort=False)))
    assert list(by_sweep) == [
        "phase",
        "water depth",
        "heave amplitude",
        "heave frequency",
        "DAT stiffness factor",
        "riser outer diameter",
        "riser wall thickness",
    ]
    for name, rows in by_sweep.items():
        factor = design.labels.factor[rows.index[0]]
        np.testing.assert_allclose(rows[factor], FACTORS[factor].sweep_values)
        others = rows.drop(columns=factor)
        for column in others:
            np.testing.assert_allclose(
                others[column], base[column], rtol=1e-15, atol=0, err_msg=f"{name}: {column}"
            )
    geometry = by_sweep["riser outer diameter"]
    np.testing.assert_allclose(geometry.riser_wall_thickness, 0.0254, rtol=1e-15)
    assert (by_sweep["riser wall thickness"].riser_outer_diameter == 0.5334).all()
    # one base run per sweep; the wall sweep's 25.4 mm is 0.0254 m while the base wall is
    # 0.5 (Dro - Dri) = 0.025400000000000006 m: the same inner diameter, 0.4826 m, either way
    same = np.isclose(design.samples, pd.Series(base)[list(PAPER_FACTORS)], rtol=1e-15, atol=0).all(
        axis=1
    )
    assert same.sum() == 7


def test_shipped_random_designs_sizes_and_ranges():
    sobol = build_design(load_study(ROOT / "studies" / "sobol.toml"))
    assert len(sobol) == 1024 * (2 * 6 + 2)
    assert sobol.settings["groups"][-1] == "riser geometry"
    morris = build_design(load_study(ROOT / "studies" / "morris.toml"))
    assert len(morris) == 20 * (6 + 1)
    for design in (sobol, morris):
        for name in PAPER_FACTORS:
            f = FACTORS[name]
            assert design.samples[name].between(f.accepted, f.high).all(), name
        # seastate-spec Eq. 7.2: heave velocity <= 4 m/s, acceleration <= 2.8 m/s2
        a, w = design.samples.heave_amplitude, design.samples.heave_frequency
        assert (a * w <= 4.0 + 1e-12).all() and (a * w**2 <= 2.8 + 1e-12).all()
        assert a.min() < 1.0 and a.max() > 6.0
    unc = build_design(load_study(ROOT / "studies" / "uncertainty.toml"))
    assert len(unc) == 2048 and (unc.samples.water_depth == 3000.0).all()
    np.testing.assert_array_equal(unc.samples.wave_seed, 20190406 * 2**20 + np.arange(2048))
    operability = build_design(load_study(ROOT / "studies" / "operability.toml"))
    assert len(operability) == 57 * 400  # seastate-spec §7.2
    grid = build_design(load_study(ROOT / "studies" / "envelope.toml"))
    assert len(grid) == 24 * 6 and grid.factors == ("phase_deg", "heave_amplitude")


@pytest.mark.parametrize("path", sorted(TEST_STUDIES.glob("*.toml")), ids=lambda p: p.stem)
def test_test_studies_build(path):
    study = load_study(path)
    design = build_design(study)
    # the factors, then the solver options the design sets per run (Design.run_options)
    assert list(design.samples.columns) == [*design_factors(study), *design.run_options]
    assert design.kind == study.kind
    assert np.isfinite(design.samples[list(design_factors(study))].to_numpy()).all()


def test_fixed_values_and_file_order_do_not_matter():
    text = """
[study]
name = "t"
seed = 5
[design]
kind = "sobol"
n = 8
[factors]
{first}
{second}
[fixed]
water_depth = 1500
"""
    one = "heave_amplitude = {}"
    two = "riser_wall_thickness_mm = { low = 20, high = 30 }"
    a = build_design(parse_study(text.format(first=one, second=two)))
    b = build_design(parse_study(text.format(first=two, second=one)))
    pd.testing.assert_frame_equal(a.samples, b.samples)
    assert (a.samples.water_depth == 1500.0).all()
    assert a.samples.riser_wall_thickness.between(0.020, 0.030).all()
    assert (a.samples.phase_deg == 0.0).all()


def test_engineering_study_adds_only_the_factors_it_names():
    design = build_design(load_study(ROOT / "studies" / "engineering_sobol.toml"))
    named = ["top_tension_ratio", "ars_delay", "ars_orifice_diameter", "mud_density"]
    assert list(design.samples.columns) == list(PAPER_FACTORS) + named
