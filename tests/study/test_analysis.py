"""Analysis against closed forms: Ishigami and Sobol' G (Sobol'), a linear model (Morris),
uniform inputs through a linear model and the Wilson interval (uncertainty).

The test functions go through our own pipeline: ``sobol_design`` / ``morris_design`` /
``uncertainty_design`` -> direct numpy evaluation -> ``analyze``.
"""

import numpy as np
import pytest
import xarray as xr
from scipy import stats

from recoil_uq.study.analysis import analyze, sweep_tables, wilson_interval
from recoil_uq.study.designs import (
    Distribution,
    FactorRange,
    Sweep,
    grid_design,
    morris_design,
    sobol_design,
    sweep_design,
    uncertainty_design,
)

PI = np.pi


def ishigami(x, a=7.0, b=0.1):
    """Ishigami & Homma (1990), x_i ~ U(-pi, pi).

    Analytic indices for a = 7, b = 0.1 (as stated in SALib's Ishigami test function):
    S1 = 0.3139, 0.4424, 0; ST = 0.5576, 0.4424, 0.2437; S13 = 0.2437, S12 = S23 = 0.
    """
    return np.sin(x[:, 0]) + a * np.sin(x[:, 1]) ** 2 + b * x[:, 2] ** 4 * np.sin(x[:, 0])


def ishigami_indices(a=7.0, b=0.1):
    """Closed forms of the Ishigami variance decomposition."""
    v1 = 0.5 * (1 + b * PI**4 / 5) ** 2
    v2 = a**2 / 8
    v13 = b**2 * PI**8 * (1 / 18 - 1 / 50)
    v = v1 + v2 + v13
    s1 = np.array([v1, v2, 0.0]) / v
    st = np.array([v1 + v13, v2, v13]) / v
    return s1, st, v13 / v


def g_function(x, a):
    """Sobol' G function, x_i ~ U(0, 1): prod (|4 x_i - 2| + a_i) / (1 + a_i)."""
    return np.prod((np.abs(4 * x - 2) + a) / (1 + a), axis=1)


def g_indices(a):
    """Closed forms: V_i = 1 / (3 (1 + a_i)^2), V = prod(1 + V_i) - 1,
    S_i = V_i / V, ST_i = V_i prod_{j != i}(1 + V_j) / V, S_ij = V_i V_j / V."""
    vi = 1.0 / (3.0 * (1.0 + np.asarray(a)) ** 2)
    v = np.prod(1 + vi) - 1
    s1 = vi / v
    st = np.array([vi[i] * np.prod(np.delete(1 + vi, i)) for i in range(vi.size)]) / v
    s2 = np.outer(vi, vi) / v
    return s1, st, s2, vi, v


def _results(y, **extra):
    return xr.Dataset(
        {
            "y": ("sample", np.asarray(y, dtype=float), {"units": "m", "long_name": "y"}),
            **{k: ("sample", v) for k, v in extra.items()},
        }
    )


ISHIGAMI_FACTORS = [FactorRange(f"x{i}", -PI, PI) for i in (1, 2, 3)]


@pytest.fixture(scope="module")
def ishigami_result():
    design = sobol_design(ISHIGAMI_FACTORS, 4096, second_order=True, seed=20190406)
    y = ishigami(design.samples[["x1", "x2", "x3"]].to_numpy())
    return design, analyze(design, _results(y), seed=1)


def test_ishigami_first_and_total_order(ishigami_result):
    # N = 4096 (32768 runs): the 95 % bootstrap half-widths are 0.01-0.04; the scrambled
    # Sobol' estimates are closer than that, so we assert |error| <= the stated interval and
    # that the interval itself is small enough to make the test meaningful.
    _, ds = ishigami_result
    s1, st, _ = ishigami_indices()
    np.testing.assert_allclose(s1, [0.3139, 0.4424, 0.0], atol=5e-5)  # the docstring values
    np.testing.assert_allclose(st, [0.5576, 0.4424, 0.2437], atol=5e-5)
    got_s1 = ds.S1.sel(output="y").values
    got_st = ds.ST.sel(output="y").values
    conf_s1 = ds.S1_conf.sel(output="y").values
    conf_st = ds.ST_conf.sel(output="y").values
    assert np.all(conf_s1 < 0.05) and np.all(conf_st < 0.05)
    assert np.all(np.abs(got_s1 - s1) <= conf_s1)
    assert np.all(np.abs(got_st - st) <= conf_st)
    assert list(ds.factor.values) == ["x1", "x2", "x3"]


def test_ishigami_second_order(ishigami_result):
    _, ds = ishigami_result
    _, _, s13 = ishigami_indices()
    s2 = ds.S2.sel(output="y")
    conf = ds.S2_conf.sel(output="y")
    expected = {("x1", "x2"): 0.0, ("x1", "x3"): s13, ("x2", "x3"): 0.0}
    for (i, j), value in expected.items():
        assert abs(float(s2.sel(factor=i, factor_j=j)) - value) <= float(
            conf.sel(factor=i, factor_j=j)
        )
        # stored symmetric
        assert float(s2.sel(factor=i, factor_j=j)) == float(s2.sel(factor=j, factor_j=i))
    assert np.all(np.isnan(np.diag(s2.values)))


G_A = np.array([0.0, 1.0, 4.5, 9.0, 99.0, 99.0])  # Saltelli et al. (2010), Sec. 4


@pytest.fixture(scope="module")
def g_design():
    factors = [FactorRange(f"x{i + 1}", 0.0, 1.0) for i in range(G_A.size)]
    design = sobol_design(factors, 4096, second_order=True, seed=7)
    y = g_function(design.samples[[f.name for f in factors]].to_numpy(), G_A)
    return design, analyze(design, _results(y), seed=2)


def test_g_function_indices(g_design):
    _, ds = g_design
    s1, st, s2, _, _ = g_indices(G_A)
    for name, expected in (("S1", s1), ("ST", st)):
        got = ds[name].sel(output="y").values
        conf = ds[f"{name}_conf"].sel(output="y").values
        assert np.all(conf < 0.06)
        assert np.all(np.abs(got - expected) <= np.maximum(conf, 2e-3)), (name, got, expected)
    got = ds.S2.sel(output="y", factor="x1", factor_j="x2").item()
    conf = ds.S2_conf.sel(output="y", factor="x1", factor_j="x2").item()
    assert abs(got - s2[0, 1]) <= conf


def test_g_function_grouped():
    """Group {x3, x4}: closed first-order index (prod_{i in G}(1 + V_i) - 1) / V and total
    index 1 - (prod_{i not in G}(1 + V_i) - 1) / V."""
    _, _, _, vi, v = g_indices(G_A)
    factors = [
        FactorRange(f"x{i + 1}", 0.0, 1.0, group="g34" if i in (2, 3) else None)
        for i in range(G_A.size)
    ]
    design = sobol_design(factors, 4096, seed=11)
    assert design.settings["groups"] == ["x1", "x2", "g34", "x5", "x6"]
    assert len(design) == 4096 * (5 + 2)
    y = g_function(design.samples[[f.name for f in factors]].to_numpy(), G_A)
    ds = analyze(design, _results(y), seed=3)
    s_group = (np.prod(1 + vi[2:4]) - 1) / v
    st_group = 1 - (np.prod(1 + np.delete(vi, [2, 3])) - 1) / v
    got = ds.sel(output="y", factor="g34")
    assert abs(float(got.S1) - s_group) <= float(got.S1_conf)
    assert abs(float(got.ST) - st_group) <= max(float(got.ST_conf), 2e-3)
    assert str(got.factor_members.values) == "x3, x4"
    assert "S2" not in ds


def test_first_order_analysis_of_a_second_order_design(ishigami_result):
    """calc_second_order=False on a second-order design uses only the A, AB, B rows: the
    same numbers as the first-order design with the same seed."""
    design2, _ = ishigami_result
    design1 = sobol_design(ISHIGAMI_FACTORS, 4096, second_order=False, seed=20190406)
    y2 = ishigami(design2.samples.to_numpy())
    y1 = ishigami(design1.samples.to_numpy())
    a = analyze(design2, _results(y2), calc_second_order=False, seed=1)
    b = analyze(design1, _results(y1), seed=1)
    np.testing.assert_allclose(a.S1.values, b.S1.values, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.ST.values, b.ST.values, rtol=0, atol=1e-12)
    assert "S2" not in a


def test_second_order_analysis_needs_second_order_samples():
    design = sobol_design(ISHIGAMI_FACTORS, 8, seed=1)
    y = ishigami(design.samples.to_numpy())
    with pytest.raises(ValueError, match="second-order samples"):
        analyze(design, _results(y), calc_second_order=True)


def test_sobol_refuses_failed_runs_and_lists_them():
    design = sobol_design(ISHIGAMI_FACTORS, 64, seed=1)
    y = ishigami(design.samples.to_numpy())
    y[[3, 17]] = np.nan
    status = np.full(len(design), "ok", dtype=object)
    status[[3, 17]] = "integration failed"
    status[40] = "invalid input: heave_amplitude must be >= 0 m"
    with pytest.raises(ValueError, match=r"3 of 320 runs failed \(samples 3, 17, 40\)"):
        analyze(design, _results(y, status=status))
    ds = analyze(design, _results(y, status=status), failed="drop_blocks", seed=1)
    # samples 3 and 17 are in blocks 0 and 3 (5 runs per block), sample 40 in block 8
    assert ds.attrs["n_blocks_used"] == 61
    assert ds.attrs["failed_samples"] == "3, 17, 40"
    assert "dropped 3 of 64 Saltelli blocks" in ds.attrs["notes"]
    assert np.all(np.isfinite(ds.S1.values))


def test_results_must_match_the_design():
    design = sobol_design(ISHIGAMI_FACTORS, 8, seed=1)
    y = ishigami(design.samples.to_numpy())
    with pytest.raises(ValueError, match="results have 39 samples"):
        analyze(design, _results(y[:-1]))
    shuffled = _results(y).assign_coords(x1=("sample", design.samples["x1"].to_numpy()[::-1]))
    with pytest.raises(ValueError, match="do not belong to this design"):
        analyze(design, shuffled)
    with pytest.raises(ValueError, match="'z' is not in the results"):
        analyze(design, _results(y), outputs=["z"])


def test_constant_output_gives_nan_indices():
    design = sobol_design(ISHIGAMI_FACTORS, 8, seed=1)
    y = ishigami(design.samples.to_numpy())
    results = _results(y).assign(c=("sample", np.ones(len(design))))
    ds = analyze(design, results, outputs=["y", "c"], seed=0)
    assert np.all(np.isnan(ds.S1.sel(output="c").values))
    assert "c is constant" in ds.attrs["notes"]


# --------------------------------------------------------------------------------------------
# Morris

LINEAR_FACTORS = [
    FactorRange("a", 0.0, 2.0),
    FactorRange("b", -1.0, 9.0),
    FactorRange("c", 100.0, 100.5),
]
LINEAR_COEFFICIENTS = np.array([3.0, -0.5, 40.0])


@pytest.mark.parametrize("levels", [4, 6])
def test_morris_linear_function_exact(levels):
    """y = sum c_i x_i. Every elementary effect is Δy / Δ with the step Δ = p / (2 (p - 1))
    in unit-range coordinates, i.e. Δ (high_i - low_i) in x_i, so EE_i = c_i (high_i - low_i)
    exactly on every trajectory: mu = c_i range_i, mu* = |c_i| range_i, sigma = 0."""
    design = morris_design(LINEAR_FACTORS, 10, levels=levels, seed=5)
    y = design.samples[["a", "b", "c"]].to_numpy() @ LINEAR_COEFFICIENTS
    ds = analyze(design, _results(y), seed=0)
    ranges = np.array([f.high - f.low for f in LINEAR_FACTORS])
    np.testing.assert_allclose(
        ds.mu_star.sel(output="y"), np.abs(LINEAR_COEFFICIENTS) * ranges, rtol=1e-10
    )
    np.testing.assert_allclose(ds.mu.sel(output="y"), LINEAR_COEFFICIENTS * ranges, rtol=1e-10)
    np.testing.assert_allclose(ds.sigma.sel(output="y"), 0.0, atol=1e-9)
    assert ds.mu_star.attrs["units"] == "m"
    assert ds.attrs["n_trajectories_used"] == 10


def test_morris_drops_only_the_failed_trajectories(caplog):
    design = morris_design(LINEAR_FACTORS, 10, seed=5)
    y = design.samples[["a", "b", "c"]].to_numpy() @ LINEAR_COEFFICIENTS
    y[5] = np.nan  # trajectory 1 (4 runs per trajectory)
    status = np.full(len(design), "ok", dtype=object)
    status[37] = "integration failed"  # trajectory 9
    with caplog.at_level("WARNING", logger="recoil_uq.study.analysis"):
        ds = analyze(design, _results(y, status=status), seed=0)
    assert ds.attrs["n_trajectories_dropped"] == 2
    assert ds.attrs["n_trajectories_used"] == 8
    assert "dropped 2 of 10 trajectories" in caplog.text
    ranges = np.array([f.high - f.low for f in LINEAR_FACTORS])
    np.testing.assert_allclose(
        ds.mu_star.sel(output="y"), np.abs(LINEAR_COEFFICIENTS) * ranges, rtol=1e-10
    )
    with pytest.raises(ValueError, match=r"2 of 40 runs failed \(samples 5, 37\)"):
        analyze(design, _results(y, status=status), failed="refuse")


def test_morris_groups():
    factors = [
        FactorRange("a", 0.0, 2.0),
        FactorRange("b", -1.0, 9.0, group="g"),
        FactorRange("c", 100.0, 100.5, group="g"),
    ]
    design = morris_design(factors, 8, seed=1)
    assert len(design) == 8 * 3
    y = design.samples[["a", "b", "c"]].to_numpy() @ LINEAR_COEFFICIENTS
    ds = analyze(design, _results(y), seed=0)
    assert list(ds.factor.values) == ["a", "g"]
    assert float(ds.mu_star.sel(factor="a", output="y")) == pytest.approx(6.0)
    assert np.isnan(float(ds.sigma.sel(factor="g", output="y")))  # SALib: groups have no sigma


# --------------------------------------------------------------------------------------------
# uncertainty


def test_wilson_interval_textbook_values():
    # 3 successes in 10 trials, 95 %: the Wilson score interval is (0.1078, 0.6032)
    low, high = wilson_interval(3, 10)
    assert low == pytest.approx(0.1078, abs=5e-5)
    assert high == pytest.approx(0.6032, abs=5e-5)
    # none in n: lower end 0, upper end z^2 / (n + z^2)
    z = stats.norm.ppf(0.975)
    assert wilson_interval(0, 100) == (0.0, pytest.approx(z**2 / (100 + z**2)))
    assert wilson_interval(100, 100)[1] == 1.0


@pytest.mark.parametrize(
    "k, n, level", [(1, 7, 0.9), (3, 10, 0.95), (17, 256, 0.99), (250, 256, 0.95)]
)
def test_wilson_interval_is_the_closed_form(k, n, level):
    """Wilson (1927): centre (p + z^2/2n) / (1 + z^2/n), half-width
    z sqrt(p(1-p)/n + z^2/4n^2) / (1 + z^2/n); equal to round-off."""
    z = stats.norm.ppf(0.5 + level / 2)
    p = k / n
    centre = (p + z**2 / (2 * n)) / (1 + z**2 / n)
    half = z * np.sqrt(p * (1 - p) / n + z**2 / (4 * n**2)) / (1 + z**2 / n)
    np.testing.assert_allclose(
        wilson_interval(k, n, level), (centre - half, centre + half), rtol=0, atol=1e-14
    )


@pytest.mark.parametrize("method", ["latin_hypercube", "monte_carlo"])
def test_uniform_through_linear_model(method):
    """x ~ U(-1, 3), y = 2 x + 1: mean 3, std 4 / sqrt(3), quantile q at 8 q - 1."""
    n = 4000
    design = uncertainty_design(
        {"x": Distribution("uniform", {"low": -1.0, "high": 3.0})}, n, method=method, seed=3
    )
    x = design.samples["x"].to_numpy()
    results = xr.Dataset(
        {
            "y": ("sample", 2 * x + 1, {"units": "m", "long_name": "y"}),
            "min_clearance": ("sample", x, {"units": "m"}),
        }
    )
    ds = analyze(design, results, outputs=["y"], quantiles=[0.1, 0.5, 0.9])
    std = 4 / np.sqrt(3)
    # LHS: the mean of a linear function is stratified, error ~ std / n^1.5; MC: ~ std / sqrt(n)
    tol = 4 * std / n**1.5 if method == "latin_hypercube" else 4 * std / np.sqrt(n)
    assert float(ds["mean"].sel(output="y")) == pytest.approx(3.0, abs=tol)
    assert float(ds["std"].sel(output="y")) == pytest.approx(std, rel=0.05)
    np.testing.assert_allclose(
        ds.quantiles.sel(output="y"),
        [-0.2, 3.0, 6.2],
        atol=0.02 if method == "latin_hypercube" else 0.3,
    )
    k = int(ds.n_collisions)
    if method == "latin_hypercube":
        assert k == n // 4  # P(x < 0) = 1/4, and 0 is a stratum boundary
    assert float(ds.collision_probability) == k / n
    low, high = wilson_interval(k, n)
    assert float(ds.collision_probability_low) == low
    assert float(ds.collision_probability_high) == high
    assert low < 0.25 < high


def test_uncertainty_failed_runs():
    design = uncertainty_design(
        {"x": Distribution("normal", {"mean": 0.0, "std": 1.0})}, 50, seed=0
    )
    y = design.samples["x"].to_numpy().copy()
    y[7] = np.nan
    with pytest.raises(ValueError, match=r"1 of 50 runs failed \(samples 7\)"):
        analyze(design, _results(y))
    ds = analyze(design, _results(y), failed="drop")
    assert ds.attrs["n_used"] == 49
    assert float(ds["mean"].sel(output="y")) == pytest.approx(np.nanmean(y))


# --------------------------------------------------------------------------------------------
# sweeps, grids, storage


def test_sweep_summary_and_tables():
    base = {"p": 0.0, "q": 1.0}
    design = sweep_design(
        [Sweep("p sweep", "p", (0, 1, 2)), Sweep("q sweep", "q", (5, 6))],
        base,
        units={"p": "deg", "q": "m"},
    )
    y = design.samples["p"].to_numpy() + 10 * design.samples["q"].to_numpy()
    ds = analyze(design, _results(y, status=np.array(["ok"] * 5, dtype=object)))
    assert list(ds.sweep.values) == ["p sweep"] * 3 + ["q sweep"] * 2
    tables = sweep_tables(ds)
    assert list(tables) == ["p sweep", "q sweep"]
    q = tables["q sweep"]
    assert q.y.dims == ("q",)
    np.testing.assert_array_equal(q.q.values, [5.0, 6.0])
    assert q.q.attrs["units"] == "m"
    np.testing.assert_array_equal(q.y.values, [50.0, 60.0])


def test_grid_summary_layout():
    design = grid_design({"a": [1.0, 2.0], "b": [10.0, 20.0, 30.0]})
    y = design.samples["a"].to_numpy() * design.samples["b"].to_numpy()
    ds = analyze(design, _results(y))
    assert ds.y.dims == ("a", "b")
    assert float(ds.y.sel(a=2.0, b=30.0)) == 60.0
    assert int(ds.sample_index.sel(a=2.0, b=10.0)) == 3


def test_every_variable_labelled_and_netcdf_round_trip(tmp_path, ishigami_result):
    design = morris_design(LINEAR_FACTORS, 4, seed=5)
    y = design.samples[["a", "b", "c"]].to_numpy() @ LINEAR_COEFFICIENTS
    unc = uncertainty_design({"x": Distribution("uniform", {"low": -1.0, "high": 3.0})}, 20, seed=1)
    datasets = {
        "sobol": ishigami_result[1],
        "morris": analyze(design, _results(y), seed=0),
        "uncertainty": analyze(
            unc,
            xr.Dataset(
                {
                    "min_clearance": (
                        "sample",
                        unc.samples["x"].to_numpy(),
                        {"units": "m", "long_name": "minimum clearance"},
                    )
                }
            ),
        ),
    }
    for kind, ds in datasets.items():
        for name, var in ds.data_vars.items():
            assert var.attrs.get("units") and var.attrs.get("long_name"), (kind, name)
        path = tmp_path / f"{kind}.nc"
        ds.to_netcdf(path)
        with xr.open_dataset(path) as back:
            xr.testing.assert_allclose(back.load(), ds)
