"""The physically bounded regular heave (seastate-spec §7.3, Eq. 7.2) in grids, sweeps and
Latin hypercube / Monte Carlo designs; and ``peak_enhancement = "dnv"`` in grid lists
(seastate-spec §4.5).

The Sobol' and Morris box is tested in ``test_sea_state_grid.py``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from recoil_uq.errors import StudyError
from recoil_uq.study.analysis import grid_summary
from recoil_uq.study.designs import (
    DNV_LEVEL,
    Distribution,
    HeaveBound,
    Sweep,
    grid_design,
    sweep_design,
    uncertainty_design,
)
from recoil_uq.study.parser import parse_study
from recoil_uq.study.plan import build_design

PI = math.pi


def a_max(w):
    """Eq. 7.2 written out: min(7 m, 4 m/s / w, 2.8 m/s^2 / w^2)."""
    w = np.asarray(w, dtype=float)
    return np.minimum(7.0, np.minimum(4.0 / w, 2.8 / w**2))


BOUND = HeaveBound(max_velocity=4.0, max_acceleration=2.8, max_amplitude=7.0)


def test_limit_is_the_table_of_section_7_3():
    # seastate-spec §7.3: A_max 4.54 m at T 8 s, 6.37 m at 10 s, 7.0 m from 12 s to 20 s
    periods = np.array([8.0, 10.0, 12.0, 16.0, 20.0])
    limit = BOUND.limit(2 * PI / periods)
    np.testing.assert_allclose(limit, [4.54, 6.37, 7.0, 7.0, 7.0], atol=0.005)
    np.testing.assert_allclose(limit, a_max(2 * PI / periods), rtol=1e-15)
    # only the bounds given apply
    np.testing.assert_allclose(HeaveBound(max_velocity=4.0).limit([0.5, 1.0]), [8.0, 4.0])
    with pytest.raises(ValueError, match="max_velocity"):
        HeaveBound()
    with pytest.raises(ValueError, match="must be > 0"):
        HeaveBound(max_acceleration=-1.0)


# --------------------------------------------------------------------------------------------
# grids


def test_grid_skips_exactly_the_cells_above_a_max():
    amplitudes = [0.5, 3.0, 4.5, 5.0, 7.0, 9.0]
    frequencies = [PI / 10, PI / 5, PI / 4]
    design = grid_design(
        {"heave_amplitude": amplitudes, "heave_frequency": frequencies},
        {"phase_deg": 0.0},
        heave_bound=BOUND,
    )
    full = np.array([(a, w) for a in amplitudes for w in frequencies])
    outside = full[:, 0] > a_max(full[:, 1])
    # 9 m everywhere (cap 7 m); 5 and 7 m at pi/4 (4.54 m); 7 m at pi/5 (6.37 m)
    assert outside.sum() == 3 + 2 + 1
    kept = design.samples[["heave_amplitude", "heave_frequency"]].to_numpy()
    np.testing.assert_array_equal(kept, full[~outside])
    assert list(design.samples.index) == list(range(len(kept)))
    assert design.settings["skipped_cell_index"] == np.flatnonzero(outside).tolist()
    skipped = design.settings["skipped"]
    assert [(p["heave_amplitude"], p["heave_frequency"]) for p in skipped] == [
        tuple(row) for row in full[outside]
    ]
    np.testing.assert_allclose(
        [p["heave_amplitude_limit"] for p in skipped], a_max(full[outside, 1]), rtol=1e-15
    )
    assert "Eq. 7.2" in design.settings["heave_bound"]
    # a value written as its limit (4.54 m at pi/4 is 4.5392) stays inside: 4.5 < 4.5392
    assert (4.5, PI / 4) in {tuple(r) for r in kept}
    with pytest.raises(ValueError, match="every grid cell lies outside"):
        grid_design({"heave_amplitude": [8.0, 9.0]}, {"heave_frequency": PI / 4}, heave_bound=BOUND)


STUDIES = Path(__file__).resolve().parents[1] / "studies"
GRID = (STUDIES / "bounded_grid_small.toml").read_text()


def test_study_file_grid_with_a_bound():
    study = parse_study(GRID)
    assert study.heave_bound == HeaveBound(4.0, 2.8)
    design = build_design(study)
    assert len(design) == 10  # 5 m and 7 m at pi/4 rad/s are above A_max 4.54 m
    assert [(p["heave_amplitude"], p["heave_frequency"]) for p in design.settings["skipped"]] == [
        (5.0, PI / 4),
        (7.0, PI / 4),
    ]
    # the bound may sit on the frequency list instead, with the 7 m cap
    moved = GRID.replace(
        "heave_frequency = [0.3141592653589793, 0.5, 0.7853981633974483]",
        "heave_frequency = { values = [0.3141592653589793, 0.5, 0.7853981633974483], "
        "max_velocity = 4.0, max_acceleration = 2.8, max_amplitude = 6.0 }",
    ).replace(
        "heave_amplitude = { values = [0.5, 3.0, 5.0, 7.0], max_velocity = 4.0, "
        "max_acceleration = 2.8 }",
        "heave_amplitude = [0.5, 3.0, 5.0, 7.0]",
    )
    capped = build_design(parse_study(moved))
    assert len(capped) == 12 - 2 - 2  # and 7 m at pi/10 and 0.5 rad/s, above the 6 m cap


@pytest.mark.parametrize(
    "change, message",
    [
        (
            (
                "heave_amplitude = {",
                "phase_deg = { values = [0, 90], max_velocity = 4.0 }\nheave_amplitude = {",
            ),
            "only heave_amplitude or heave_frequency takes",
        ),
        (
            (
                "heave_frequency = [0.3141592653589793, 0.5, 0.7853981633974483]",
                "heave_frequency = { values = [0.3141592653589793, 0.5], max_velocity = 3.0 }",
            ),
            "already given on factors.heave_frequency",
        ),
        ((", max_velocity = 4.0, max_acceleration = 2.8 }", " }"), "a table here bounds the heave"),
        (("values = [0.5, 3.0, 5.0, 7.0], ", ""), "give the values"),
        (("max_velocity = 4.0", "max_velocity = -4.0"), "must be > 0"),
        (("max_velocity = 4.0", "max_speed = 4.0"), "max_speed"),
    ],
)
def test_grid_bound_errors_name_the_field(change, message):
    with pytest.raises(StudyError, match=message):
        parse_study(GRID.replace(*change))


# --------------------------------------------------------------------------------------------
# sweeps


def test_sweep_skips_points_outside_and_lists_them():
    base = {"heave_amplitude": 4.42, "heave_frequency": PI / 10, "phase_deg": 0.0}
    sweeps = [
        Sweep("frequency", "heave_frequency", (0.2, 0.5, PI / 4, 1.2), (), BOUND),
        Sweep("amplitude", "heave_amplitude", (1.0, 9.0)),
    ]
    design = sweep_design(sweeps, base)
    # 4.42 m is below A_max at pi/4 (4.54 m) but above it at 1.2 rad/s (2.8/1.2^2 = 1.94 m)
    assert design.labels["value"].tolist() == [0.2, 0.5, PI / 4, 1.0, 9.0]
    assert design.settings["skipped"] == [
        {
            "sweep": "frequency",
            "heave_amplitude": 4.42,
            "heave_frequency": 1.2,
            "heave_amplitude_limit": pytest.approx(2.8 / 1.44),
        }
    ]
    assert "heave_bound" in design.settings["sweeps"][0]
    assert "heave_bound" not in design.settings["sweeps"][1]
    with pytest.raises(ValueError, match="sweep 'far': every value lies outside"):
        sweep_design([Sweep("far", "heave_frequency", (1.2, 1.5), (), BOUND)], base)


def test_study_file_sweep_with_a_bound():
    study = parse_study(
        '[study]\nname = "s"\n[design]\nkind = "sweep"\n[[sweeps]]\n'
        "heave_amplitude = { values = [1.0, 4.5, 6.0, 7.0], "
        "max_acceleration = 2.8 }\nfixed = { heave_frequency = 0.7853981633974483 }\n"
    )
    design = build_design(study)
    # A_max(pi/4) = 2.8/w^2 = 4.54 m: 6 m and 7 m are skipped
    assert design.labels["value"].tolist() == [1.0, 4.5]
    assert [p["heave_amplitude"] for p in design.settings["skipped"]] == [6.0, 7.0]
    assert design.settings["skipped"][0]["heave_amplitude_limit"] == pytest.approx(
        2.8 / (PI / 4) ** 2, rel=1e-15
    )
    with pytest.raises(StudyError, match="not in a sweep"):
        parse_study(
            '[study]\nname = "s"\n[solver]\nheave = "irregular"\n[design]\n'
            'kind = "sweep"\n[[sweeps]]\npeak_enhancement = [1.0, "dnv"]\n'
        )


# --------------------------------------------------------------------------------------------
# Latin hypercube and Monte Carlo


@pytest.mark.parametrize("method", ["latin_hypercube", "monte_carlo"])
def test_uncertainty_design_samples_the_bounded_box(method):
    n = 400
    dists = {
        "heave_frequency": Distribution("uniform", {"low": PI / 10, "high": PI / 4}),
        "heave_amplitude": Distribution("uniform", {"low": 0.5, "high": 7.0}),
    }
    design = uncertainty_design(
        dists, n, method=method, seed=11, heave_bound=BOUND, base={"phase_deg": 0.0}
    )
    a = design.samples["heave_amplitude"].to_numpy()
    w = design.samples["heave_frequency"].to_numpy()
    x = design.labels["heave_amplitude (unbounded)"].to_numpy()
    u = (x - 0.5) / 6.5
    np.testing.assert_allclose(a, 0.5 + u * (a_max(w) - 0.5), rtol=1e-14)
    assert (a >= 0.5).all() and (a * w <= 4.0 + 1e-12).all() and (a * w**2 <= 2.8 + 1e-12).all()
    if method == "latin_hypercube":  # u keeps one point in each 1/n stratum
        np.testing.assert_array_equal(np.sort(np.floor(u * n)), np.arange(n))
    # the unbounded column is the design drawn without the bound, bit for bit
    plain = uncertainty_design(dists, n, method=method, seed=11, base={"phase_deg": 0.0})
    np.testing.assert_array_equal(x, plain.samples["heave_amplitude"].to_numpy())
    assert "u = (x - 0.5)/(7 - 0.5)" in design.settings["bounded"]["heave_amplitude"]
    with pytest.raises(ValueError, match="finite low and high"):
        uncertainty_design(
            {"heave_amplitude": Distribution("normal", {"mean": 3, "std": 1})},
            n,
            seed=1,
            heave_bound=BOUND,
            base={"heave_frequency": 0.5},
        )


LHS = """\
[study]
name = "l"
seed = 5
[design]
kind = "latin_hypercube"
n = 64
[factors]
heave_frequency = { distribution = "uniform", low = 0.3141592653589793, high = 0.7853981633974483 }
heave_amplitude = { distribution = "triangular", low = 0.5, mode = 2.0, high = 7.0, max_velocity = 4.0, max_acceleration = 2.8 }
"""  # noqa: E501


def test_study_file_latin_hypercube_with_a_bound():
    design = build_design(parse_study(LHS))
    a, w = (design.samples[name].to_numpy() for name in ("heave_amplitude", "heave_frequency"))
    x = design.labels["heave_amplitude (unbounded)"].to_numpy()
    np.testing.assert_allclose(a, 0.5 + (x - 0.5) / 6.5 * (a_max(w) - 0.5), rtol=1e-14)
    with pytest.raises(StudyError, match=r"factors\.heave_amplitude\.distribution.*low and high"):
        parse_study(
            LHS.replace(
                'distribution = "triangular", low = 0.5, mode = 2.0, high = 7.0',
                'distribution = "normal", mean = 3.0, std = 0.5',
            )
        )
    with pytest.raises(StudyError, match="falls below low = 0.5 m at heave_frequency 1.5"):
        parse_study(
            LHS.replace("high = 0.7853981633974483", "high = 1.5").replace(
                "max_acceleration = 2.8", "max_acceleration = 1.0"
            )
        )
    with pytest.raises(StudyError, match="only heave_amplitude takes"):
        parse_study(
            LHS.replace(
                "high = 0.7853981633974483 }", "high = 0.7853981633974483, max_velocity = 4.0 }"
            )
        )


# --------------------------------------------------------------------------------------------
# peak_enhancement = "dnv" in grid lists (seastate-spec §4.5)


def dnv_by_hand(hs, tp):
    """DNV-RP-C205 Eq. 3.5.5.5 (seastate-spec Eq. 1.5), written out."""
    r = tp / math.sqrt(hs)
    return 5.0 if r <= 3.6 else (math.exp(5.75 - 1.15 * r) if r < 5.0 else 1.0)


DNV_GRID = """\
[study]
name = "dnv grid"
outputs = ["min_clearance"]
[solver]
heave = "irregular"
duration = 20.0
[design]
kind = "grid"
[factors]
significant_wave_height = [4.0]
peak_period = [7.0, 9.0, 12.0]
peak_enhancement = [1.0, "dnv"]
[fixed]
wave_seed = 7
"""


def test_dnv_level_in_a_grid_list_gives_each_run_the_rule():
    design = build_design(parse_study(DNV_GRID))
    assert design.settings["grid"]["peak_enhancement"] == [1.0, DNV_LEVEL]
    samples = design.samples
    rule = samples.iloc[1::2]  # C order: the dnv level is every second run
    expected = [dnv_by_hand(4.0, tp) for tp in (7.0, 9.0, 12.0)]  # 5, e^0.575, 1
    np.testing.assert_allclose(rule["peak_enhancement"], expected, rtol=1e-12)
    assert expected[1] == pytest.approx(1.7771, abs=1e-4)
    assert (samples.iloc[0::2]["peak_enhancement"] == 1.0).all()
    assert "level 0 of the grid" in design.settings["peak_enhancement"]
    # the indices keep the level and say what it means
    results = xr.Dataset(
        {"min_clearance": ("sample", np.arange(6.0))},
        coords={name: ("sample", samples[name].to_numpy()) for name in samples.columns},
    )
    grid = grid_summary(design, results)
    assert grid["peak_enhancement"].values.tolist() == [1.0, DNV_LEVEL]
    assert grid["peak_enhancement"].attrs["flag_meanings"] == "dnv_rule"
    np.testing.assert_array_equal(
        grid["min_clearance"].sel(peak_enhancement=DNV_LEVEL).values.ravel(), [1.0, 3.0, 5.0]
    )


def test_dnv_level_in_the_conditions_of_a_settings_study():
    text = """\
[study]
name = "dnv settings"
seed = 1
[solver]
heave = "irregular"
formulation = "force_balance"
anti_recoil = true
duration = 20.0
[design]
kind = "settings"
[design.conditions]
significant_wave_height = [2.0, 4.0]
peak_enhancement = [3.3, "dnv"]
[design.settings]
top_tension_ratio = [1.0, 1.1]
[design.uncertainty]
realisations = 2
"""
    design = build_design(parse_study(text))
    rows = design.samples
    by_rule = rows[rows["peak_enhancement"] != 3.3]
    expected = [
        dnv_by_hand(hs, tp)
        for hs, tp in zip(by_rule["significant_wave_height"], by_rule["peak_period"])
    ]
    np.testing.assert_allclose(by_rule["peak_enhancement"], expected, rtol=1e-12)
    assert len(by_rule) == len(rows) // 2
