"""The settings study in the crew's terms (model-spec-rig R5, R6): the grid rule on a
synthetic pass/fail table whose answer is known in closed form, T_op rounded up to 10 kips
(kN and kips) with the spec's measured rows, and the row with no admissible setting."""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr

from recoil_uq import simulate
from recoil_uq.model.factors import base_values
from recoil_uq.model.options import SolverOptions
from recoil_uq.model.params import wang_gao_2019
from recoil_uq.study.analysis.limiting_heave import (
    INVALID,
    NO_ADMISSIBLE_SETTING,
    limiting_amplitude,
    limiting_heave_analysis,
)
from recoil_uq.study.designs import HeaveBound
from recoil_uq.study.limiting_heave import (
    DEFAULT_ROWS,
    KIP,
    amplitude_grid,
    conditions,
    limiting_heave_design,
    operating_tensions,
    reference_tension,
)

OPTIONS = SolverOptions(formulation="force_balance", anti_recoil=True).resolve(wang_gao_2019)
ROWS = {"water_depth": (1500.0, 3000.0), "mud_density": (1400.0, 1800.0)}
SETTINGS = {"ars_delay": (0.0, 1.0), "ars_end_state": ("none", "lock")}
PERIODS = (10.0, 20.0)
PHASES = (0.0, 90.0, 180.0, 270.0)
BOUND = HeaveBound(max_velocity=4.0, max_acceleration=2.8, max_amplitude=3.5)
GRID = (0.5, 1.5, 2.5, 3.5)  # step 1 m up to the 3.5 m cap at both periods
CLEARANCE_LIMIT, TOP_OUT_LIMIT = 1.0, 0.5


def _theta(c, s, p):
    """The amplitude [m] at which the synthetic clearance margin reaches 0 at phases 0/180."""
    if (c, s, p) in ((0, 0, 0), (1, 0, 0)):
        return 10.0  # every point passes (cap), but for the top_out spike in (1, 0, 0)
    if (c, s, p) == (0, 1, 1):
        return 0.6  # 0.6 - 0.5 - 0.2 < 0 at 270 deg: the first point fails, A_lim = 0
    return 1.0 + 0.6 * s + 0.45 * p + 0.35 * c


def _synthetic(design):
    """Rig-style check columns: clearance margin theta - A + 0.2 sin(phase) [m] (worst at
    270 deg); top_out fails in one cell only at A = 1.5 m and 90 deg (not monotone there);
    one run invalid; one cell near resonance."""
    labels = design.labels
    c, s, p = (labels[k].to_numpy() for k in ("condition", "setting", "period"))
    amplitude = design.samples["heave_amplitude"].to_numpy()
    phase = design.samples["phase_deg"].to_numpy()
    theta = np.array([_theta(*cell) for cell in zip(c, s, p)])
    clearance = theta - amplitude + 0.2 * np.sin(np.radians(phase))
    top_out = np.full(amplitude.size, 0.3)
    spike = (c == 1) & (s == 0) & (p == 0) & np.isclose(amplitude, 1.5) & (phase == 90.0)
    top_out[spike] = -0.25
    status = np.full(amplitude.size, "ok", dtype=object)
    invalid = (c == 2) & (s == 3) & (p == 1) & np.isclose(amplitude, 0.5) & (phase == 180.0)
    status[invalid] = "invalid input: ars_delay -1 s < 0 with ars_trigger 'velocity'"
    clearance[invalid] = top_out[invalid] = np.nan
    resonance = (c == 1) & (s == 2) & (p == 1)
    dims = ("sample",)
    data = {
        "margin_clearance": (dims, clearance, {"units": "m"}),
        "pass_clearance": (dims, clearance >= 0),
        "limit_clearance": (dims, np.full(amplitude.size, CLEARANCE_LIMIT), {"units": "m"}),
        "margin_top_out": (dims, top_out, {"units": "m/s"}),
        "pass_top_out": (dims, top_out >= 0),
        "limit_top_out": (dims, np.full(amplitude.size, TOP_OUT_LIMIT), {"units": "m/s"}),
        "status": (dims, status),
        "settled_near_resonance": (dims, resonance),
    }
    return xr.Dataset(data, attrs={"criteria": "rig"}), theta


@pytest.fixture(scope="module")
def synthetic():
    design = limiting_heave_design(
        ROWS,
        SETTINGS,
        [2 * math.pi / t for t in PERIODS],
        PHASES,
        base=base_values(),
        options=OPTIONS,
        parameters=wang_gao_2019,
        bound=BOUND,
        amplitude_step=1.0,
    )
    results, theta = _synthetic(design)
    return design, results, theta, limiting_heave_analysis(design, results)


def _by_hand(c, s, p):
    """The grid rule written out for the synthetic margins: the answer the analysis must give."""
    theta = _theta(c, s, p)
    passes = []
    for a in GRID:
        ok = all(theta - a + 0.2 * math.sin(math.radians(f)) >= 0 for f in PHASES)
        ok &= not ((c, s, p) == (1, 0, 0) and a == 1.5)  # the top_out spike at 90 deg
        ok &= not ((c, s, p) == (2, 3, 1) and a == 0.5)  # the invalid run
        passes.append(ok)
    first = passes.index(False) if False in passes else len(GRID)
    again = any(passes[first + 1 :])
    return (GRID[first - 1] if first else 0.0), first, again


def test_grid_rule_on_a_known_table(synthetic):
    design, results, theta, ds = synthetic
    assert ds.sizes == {"condition": 4, "setting": 4, "period": 2, "step": 4, "check": 2}
    assert list(ds["check"].values) == ["clearance", "top_out"]
    for c in range(3):  # the admissible rows
        for s in range(4):
            for p in range(2):
                value, first, again = _by_hand(c, s, p)
                cell = ds.isel(condition=c, setting=s, period=p)
                assert float(cell["limiting_amplitude"]) == pytest.approx(value, abs=1e-12)
                assert float(cell["limiting_heave_height"]) == pytest.approx(2 * value, abs=1e-12)
                assert bool(cell["at_cap"]) == (first == len(GRID))
                assert bool(cell["not_monotone"]) == again
    # the cap cell, the cell failing at the first point, and an ordinary one
    assert float(ds["limiting_amplitude"][0, 0, 0]) == 3.5 and bool(ds["at_cap"][0, 0, 0])
    assert str(ds["flags"][0, 0, 0].values) == "cap"
    assert np.isnan(ds["first_failing_amplitude"][0, 0, 0])
    assert float(ds["limiting_amplitude"][0, 1, 1]) == 0.0
    # theta = 1.0 + 2 x 0.6 = 2.2 at (0, 2, 0): 1.5 m passes (margin 0.5 at 270 deg), at 2.5 m
    # every phase fails (-0.3 + 0.2 sin < 0)
    cell = ds.isel(condition=0, setting=2, period=0)
    assert float(cell["limiting_amplitude"]) == 1.5
    assert float(cell["first_failing_amplitude"]) == 2.5
    assert str(cell["governing_check"].values) == "clearance"
    assert float(cell["governing_phase"]) == 270.0  # the worst phase: sin = -1
    assert float(cell["governing_failing_fraction"]) == pytest.approx(4 / 4)
    assert str(cell["failing_checks"].values) == "clearance 4/4"
    # every margin at A_lim: clearance worst at 270 deg, 2.2 - 1.5 - 0.2; top_out 0.3 m/s
    np.testing.assert_allclose(cell["margin_at_limit"].values, [2.2 - 1.5 - 0.2, 0.3], atol=1e-12)
    np.testing.assert_allclose(cell["margin_at_failure"].values, [2.2 - 2.5 - 0.2, 0.3], atol=1e-12)
    assert float(cell["limit_worst_phase"]) == 270.0
    assert str(cell["limit_worst_check"].values) == "clearance"
    assert float(cell["limit_normalised_margin"]) == pytest.approx(0.5 / CLEARANCE_LIMIT)


def test_phase_fraction_and_worst_phase_of_each_point(synthetic):
    """R5.2: per grid point the worst phase and k/n_phi, no interval."""
    design, results, theta, ds = synthetic
    # (1, 1, 1): theta = 1 + 0.6 + 0.45 + 0.35 = 2.4; at A = 2.5 the margins are -0.1 + 0.2 sin
    cell = ds.isel(condition=1, setting=1, period=1)
    margins = [2.4 - 2.5 + 0.2 * math.sin(math.radians(f)) for f in PHASES]
    failing = sum(m < 0 for m in margins)
    assert failing == 3
    point = cell.isel(step=2)
    assert float(point["failing_phase_fraction"]) == pytest.approx(failing / len(PHASES))
    assert int(point["n_failing_phases"]) == failing
    assert float(point["worst_phase"]) == 270.0
    assert float(point["worst_normalised_margin"]) == pytest.approx(min(margins))
    assert float(point["worst_margin"].sel(check="clearance")) == pytest.approx(min(margins))
    assert not any("wilson" in name or "probability" in name for name in ds.data_vars)
    assert "not a probability" in ds["governing_failing_fraction"].attrs["long_name"]


def test_not_monotone_invalid_input_and_near_resonance(synthetic):
    design, results, theta, ds = synthetic
    spike = ds.isel(condition=1, setting=0, period=0)  # top_out fails at 1.5 m, 90 deg only
    assert float(spike["limiting_amplitude"]) == 0.5
    assert bool(spike["not_monotone"]) and "not monotone" in str(spike["flags"].values)
    assert str(spike["governing_check"].values) == "top_out"
    assert float(spike["governing_phase"]) == 90.0
    assert float(spike["governing_failing_fraction"]) == pytest.approx(0.25)
    np.testing.assert_allclose(spike["margin_at_failure"].values, [10.0 - 1.5 - 0.2, -0.25])
    invalid = ds.isel(condition=2, setting=3, period=1)  # the first point holds an invalid run
    assert float(invalid["limiting_amplitude"]) == 0.0
    assert str(invalid["governing_check"].values) == INVALID
    assert "ars_trigger 'velocity'" in str(invalid["governing_reason"].values)
    assert float(invalid["governing_phase"]) == 180.0
    assert bool(ds["near_resonance"][1, 2, 1]) and int(ds["near_resonance"].sum()) == 1
    assert ds.attrs["n_failed"] == 1


def test_recommended_setting_is_the_largest_smallest_limit(synthetic):
    design, results, theta, ds = synthetic
    limits = ds["limiting_amplitude"].values
    for c in range(3):
        smallest, total = limits[c].min(axis=1), limits[c].sum(axis=1)
        best = max(range(4), key=lambda s: (smallest[s], total[s], -s))
        assert int(ds["recommended_setting"][c]) == best
        assert float(ds["recommended_smallest_amplitude"][c]) == pytest.approx(smallest[best])
    assert smallest.max() > 0  # (the rule gives -1 only when no setting holds 0.5 m)


def test_the_row_without_an_admissible_setting_is_reported_not_run(synthetic):
    design, results, theta, ds = synthetic
    # 3000 m with 1800 kg/m3: T_min 4190.6 kips -> T_op 4200 kips > 0.9 x 6 x 750 = 4050 kips
    row = ds.isel(condition=3)
    assert not bool(row["admissible"])
    assert float(row["operating_tension_kips"]) == pytest.approx(4200.0, abs=1e-9)
    assert float(row["minimum_tension_kips"]) == pytest.approx(4190.6, abs=0.05)
    assert float(row["setting_limit"]) / KIP == pytest.approx(4050.0, abs=1e-6)
    assert np.isnan(row["limiting_amplitude"].values).all()
    assert set(row["governing_check"].values.ravel()) == {NO_ADMISSIBLE_SETTING}
    assert int(row["recommended_setting"]) == -1
    assert 3 not in set(design.labels["condition"])
    assert len(design) == 3 * 4 * (4 + 4) * 4


def test_grid_rule_by_itself():
    assert limiting_amplitude([True, True, True], [0.5, 0.75, 1.0]) == (1.0, 3, True, False)
    assert limiting_amplitude([False, True, True], [0.5, 0.75, 1.0]) == (0.0, 0, False, True)
    assert limiting_amplitude([True, False, False], [0.5, 0.75, 1.0]) == (0.5, 1, False, False)
    with pytest.raises(ValueError, match="one pass flag per grid point"):
        limiting_amplitude([True], [0.5, 0.75])


def test_operating_tension_rounds_t_min_up_to_10_kips():
    """R5.1's measured rows: T_op 1970 / 3550 kips at 1400 kg/m3, 2290 / 4200 kips at 1800
    (1500 / 3000 m), the last above setting_dtl_fraction DTL; the T_op steps of 100 kips give
    21 / 6 / 18 levels in the rows 1500/1400, 3000/1400, 1500/1800."""
    rows, table = conditions(DEFAULT_ROWS, base_values(), OPTIONS, wang_gao_2019)
    kips = [round(r["operating_tension"] / KIP, 9) for r in rows]
    assert kips == [1970.0, 2290.0, 3550.0, 4200.0]
    kilonewtons = [r["operating_tension"] / 1e3 for r in rows]
    np.testing.assert_allclose(kilonewtons, [8762.997, 10186.427, 15791.187, 18682.531], atol=5e-4)
    assert [r["admissible"] for r in rows] == [True, True, True, False]
    assert [c["admissible"] for c in table] == [True, True, True, False]
    assert rows[2]["minimum_tension"] / KIP == pytest.approx(3545.1, abs=0.05)  # R2.1 base
    assert rows[2]["minimum_tension"] == pytest.approx(15.769599e6, abs=1.0)
    for r in rows:  # never below T_min, less than 10 kips above it
        assert 0 <= r["operating_tension"] - r["minimum_tension"] < 10 * KIP
    levels = [
        len(r["operating_tensions"])
        for r in conditions(DEFAULT_ROWS, base_values(), OPTIONS, wang_gao_2019, levels=None)[0]
    ]
    assert levels == [21, 18, 6, 0]
    # a T_min on the 10 kips grid is its own T_op; one just above it rounds up a whole step
    assert operating_tensions(3550 * KIP, 4050 * KIP)[0] / KIP == pytest.approx(3550.0)
    assert operating_tensions(3550.001 * KIP, 4050 * KIP)[0] / KIP == pytest.approx(3560.0)
    assert operating_tensions(4045.0 * KIP, 4050 * KIP) == (4050 * KIP, [4050 * KIP])


def test_t_min_and_t_op_are_the_model_s():
    """The design's T_min is the model's output minimum_tension, and its tension ratio gives
    the model's top_tension = T_op (no dynamics needed: a 1 s run)."""
    rows, table = conditions(DEFAULT_ROWS, base_values(), OPTIONS, wang_gao_2019)
    frame = {
        "water_depth": [1500.0, 1500.0, 3000.0],
        "mud_density": [1400.0, 1800.0, 1400.0],
        "top_tension_ratio": [c["top_tension_ratio"] for c in table[:3]],
    }
    ds = simulate(frame, formulation="force_balance", anti_recoil=True, duration=1.0)
    np.testing.assert_allclose(
        ds["minimum_tension"].values, [r["minimum_tension"] for r in rows[:3]], rtol=1e-12
    )
    np.testing.assert_allclose(
        ds["top_tension"].values, [r["operating_tension"] for r in rows[:3]], rtol=1e-12
    )
    assert (ds["margin_tension_setting"].values >= 0).all()
    base = {k: np.array([v]) for k, v in base_values().items()}
    assert float(reference_tension(base, "rp16q", wang_gao_2019)[0]) == pytest.approx(
        float(ds["minimum_tension"].values[2]), rel=1e-12
    )


def test_amplitude_grid_follows_the_bounded_heave_of_r6():
    """A in [0.5 m, A_max(w)], A_max = min(4.0, 4.0/w, 2.8/w^2): 4.0 m at 8-20 s, 2.55 m at
    6 s (R6), in steps of 0.25 m with A_max the last point."""
    for period in (8.0, 10.0, 12.0, 20.0):
        grid = amplitude_grid(2 * math.pi / period)
        assert grid.size == 15 and grid[0] == 0.5 and grid[-1] == pytest.approx(4.0)
        np.testing.assert_allclose(np.diff(grid), 0.25)
    six = amplitude_grid(2 * math.pi / 6.0)
    assert (
        six[-1] == pytest.approx(2.8 / (2 * math.pi / 6.0) ** 2) == pytest.approx(2.553, abs=5e-4)
    )
    assert six[-2] == 2.5 and six.size == 10
    assert amplitude_grid(2 * math.pi / 2.0).size == 0  # A_max 0.28 m < 0.5 m
