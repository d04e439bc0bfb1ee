"""The recoil-settings study (issue 12) on a synthetic model whose acceptance checks are
known closed-form functions of the settings (``evaluators.fake_check_margins``): the
feasible set, the recommendation and the blocking check equal the ones computed by hand
from those formulas; the study file, the design and the run through the pipeline."""

from __future__ import annotations

import itertools
import re

import numpy as np
import pytest
from evaluators import FAKE_CHECK_LIMITS, fake_check_margins, fake_checks
from scipy.stats import binomtest

from recoil_uq.errors import StudyError
from recoil_uq.model.factors import base_values
from recoil_uq.study import pipeline
from recoil_uq.study.parser import parse_study
from recoil_uq.study.plan import build_design
from recoil_uq.study.settings import SETTINGS_FILE, recommend, settings_analysis, settings_design

DEPTHS = (1500.0, 3000.0)
AMPLITUDES = (1.0, 3.0, 6.0)
RATIOS = (1.0, 1.05, 1.1, 1.15, 1.2, 1.3)
ORIFICES = (0.0381, 0.0508, 0.0762)
PHASES = tuple(30.0 * j for j in range(12))
CHECKS = tuple(FAKE_CHECK_LIMITS)
# The normalisation of docs/studies.md: |limit|, and for min_tension (limit 0 N) the largest
# |limit| in N of the run's checks, the max_tension limit.
SCALES = {
    **{k: abs(v) for k, v in FAKE_CHECK_LIMITS.items()},
    "min_tension": FAKE_CHECK_LIMITS["max_tension"],
}


def _hand_worked(depth, amplitude):
    """Feasible settings and the best one, from the closed-form margins on the phase grid."""
    feasible, score = {}, {}
    for t, d in itertools.product(RATIOS, ORIFICES):
        worst = {
            k: min(float(fake_check_margins(t, d, depth, amplitude, p)[k]) for p in PHASES)
            for k in CHECKS
        }
        feasible[(t, d)] = all(m >= 0.0 for m in worst.values())
        score[(t, d)] = min(worst[k] / SCALES[k] for k in CHECKS)
    ok = [key for key, good in feasible.items() if good]
    best = max(ok, key=lambda key: (score[key], -ok.index(key))) if ok else None
    return feasible, best, score


@pytest.fixture(scope="module")
def analysed():
    design = settings_design(
        {"water_depth": DEPTHS, "heave_amplitude": AMPLITUDES},
        {"top_tension_ratio": RATIOS, "ars_orifice_diameter": ORIFICES},
        {"phase_deg": PHASES},
        base=base_values(),
    )
    return design, settings_analysis(design, fake_checks(design.samples))


def test_design_is_the_full_product_in_c_order(analysed):
    design, _ = analysed
    assert len(design) == 2 * 3 * 6 * 3 * 12
    row = design.samples.iloc[12 * 3 * 4 + 12 + 5]  # condition 0, setting (4, 1), phase 5
    assert (row["top_tension_ratio"], row["ars_orifice_diameter"], row["phase_deg"]) == (
        1.2,
        0.0508,
        150.0,
    )
    assert design.labels["condition"].iloc[-1] == 5 and design.labels["trial"].iloc[-1] == 11


def test_feasible_set_and_recommendation_equal_the_hand_worked_ones(analysed):
    _, ds = analysed
    conditions = list(itertools.product(DEPTHS, AMPLITUDES))
    n_feasible_somewhere = 0
    for c, (depth, amplitude) in enumerate(conditions):
        feasible, best, score = _hand_worked(depth, amplitude)
        settings = list(itertools.product(RATIOS, ORIFICES))
        assert ds["feasible"].values[c].tolist() == [feasible[key] for key in settings]
        np.testing.assert_allclose(
            ds["smallest_normalised_margin"].values[c], [score[key] for key in settings], rtol=1e-12
        )
        if best is None:
            assert int(ds["recommended_setting"].values[c]) == -1
            assert np.isnan(ds["recommended_top_tension_ratio"].values[c])
        else:
            n_feasible_somewhere += 1
            assert (
                float(ds["recommended_top_tension_ratio"].values[c]),
                float(ds["recommended_ars_orifice_diameter"].values[c]),
            ) == best
    assert 0 < n_feasible_somewhere < len(conditions)  # both outcomes are exercised


def test_hand_worked_recommendation_and_blocking_check(analysed):
    _, ds = analysed
    part = ds.set_index(condition=["water_depth", "heave_amplitude"])
    # depth 1500 m, A = 1 m: clearance (10 (t-1) - 0.5) / 1 m rises with t, max_tension
    # (17.5e6 - 13.5e6 t 1.01) / 17.5e6 falls; they cross at t = 1.067, so t = 1.1 is best,
    # limited by the tension rating, which the orifice does not change: the tie goes to the
    # next smallest margin, the LMRP velocity (2.5 - 30 d) / 5, largest at d = 1.5 in.
    best = part.sel(condition=(1500.0, 1.0))
    assert float(best["recommended_top_tension_ratio"]) == 1.1
    assert float(best["recommended_ars_orifice_diameter"]) == 0.0381
    assert str(best["recommended_limiting_check"].values) == "max_tension"
    np.testing.assert_allclose(
        float(best["recommended_normalised_margin"]),
        (17.5e6 - 13.5e6 * 1.1 * 1.01) / 17.5e6,
        rtol=1e-12,
    )
    # A = 6 m: clearance needs t >= 1.55, outside the grid: it blocks all 18 settings.
    blocked = part.sel(condition=(3000.0, 6.0))
    assert str(blocked["blocking_check"].values) == "clearance"
    assert int(blocked["blocked_settings"]) == 18 and int(blocked["n_feasible"]) == 0
    # A = 3 m: clearance rules out t < 1.25 (15 settings), max_tension t = 1.3 (3).
    mixed = part.sel(condition=(1500.0, 3.0))
    assert str(mixed["blocking_check"].values) == "clearance"
    assert int(mixed["blocked_settings"]) == 15


def test_probabilities_and_wilson_intervals(analysed):
    _, ds = analysed
    n_unsafe = ds["n_unsafe"].values
    assert np.all(ds["n_runs"].values == 12)
    for k in np.unique(n_unsafe):
        interval = binomtest(int(k), 12).proportion_ci(0.95, method="wilson")
        np.testing.assert_allclose(
            ds["unsafe_probability_high"].values[n_unsafe == k], interval.high, rtol=1e-12
        )
        np.testing.assert_allclose(
            ds["unsafe_probability_low"].values[n_unsafe == k], interval.low, rtol=1e-12
        )
    np.testing.assert_allclose(ds["unsafe_probability"].values, n_unsafe / 12.0)
    # every unsafe run fails at least one check; the safe settings fail none
    assert np.all(ds["n_fail"].values.max(axis=2) <= n_unsafe)
    assert np.all((n_unsafe == 0) == (ds["n_fail"].values.sum(axis=2) == 0))


def test_worst_margin_is_the_minimum_over_the_phases(analysed):
    _, ds = analysed
    c, s = 1, 7  # depth 1500 m, A = 3 m; t = 1.1, d = 2 in
    t, d = RATIOS[s // 3], ORIFICES[s % 3]
    for j, k in enumerate(CHECKS):
        expected = min(float(fake_check_margins(t, d, 1500.0, 3.0, p)[k]) for p in PHASES)
        np.testing.assert_allclose(ds["worst_margin"].values[c, s, j], expected, rtol=1e-12)


def test_probability_criterion_admits_rare_failures():
    # 36 phases: one unsafe phase gives a Wilson upper bound of 0.142 < 0.2
    design = settings_design(
        {},
        {"top_tension_ratio": (1.0, 1.2)},
        {"phase_deg": [10.0 * j for j in range(36)]},
        base=base_values(),
    )
    results = fake_checks(design.samples)
    unsafe = np.zeros(len(design), dtype=bool)
    unsafe[[3, 40, 41, 42]] = True  # setting 0: one run; setting 1: three runs
    results["safe"] = ("sample", ~unsafe)
    for k in CHECKS:
        results[f"pass_{k}"] = ("sample", ~unsafe if k == "stroke_up" else np.ones_like(unsafe))
    ds = settings_analysis(design, results, criterion="probability", unsafe_probability_limit=0.2)
    assert ds["feasible"].values.tolist() == [[True, False]]
    assert ds["first_failing_check"].values.tolist() == [["stroke_up", "stroke_up"]]


def test_recommend_breaks_ties_on_the_next_smallest_margin():
    feasible = np.array([[False, True, True, True], [False, False, False, False]])
    normalised = np.array(
        [
            [[9.0, 9.0], [0.5, 0.7], [0.5, 0.9], [0.9, 0.5]],
            [[1.0, 1.0], [2.0, 2.0], [3.0, 3.0], [4.0, 4.0]],
        ]
    )
    assert recommend(feasible, normalised).tolist() == [2, -1]


# ---- study files ---------------------------------------------------------------------------

TENSION, ORIFICE = "top_tension_ratio", "ars_orifice_diameter"
_VALUES = {TENSION: "[1.0, 1.1, 1.2]", ORIFICE: "[0.0381, 0.0508]"}
STUDY = f"""
[study]
name = "settings"
chunk_size = 50
outputs = ["min_clearance"]

[solver]
formulation = "force_balance"
anti_recoil = true

[design]
kind = "settings"
[design.conditions]
water_depth = [1500, 3000]
heave_amplitude = [2.21, 3.0]
[design.settings]
{TENSION} = {_VALUES[TENSION]}
{ORIFICE} = {_VALUES[ORIFICE]}
[design.uncertainty]
phases = 8
"""


def test_study_file_gives_the_product_design():
    study = parse_study(STUDY)
    design = build_design(study)
    assert len(design) == 4 * 6 * 8
    assert design.settings["uncertainty"]["phase_deg"] == [45.0 * j for j in range(8)]
    assert set(study.varied_factors) == {
        "water_depth",
        "heave_amplitude",
        TENSION,
        ORIFICE,
        "phase_deg",
    }
    assert study.analysis_options["criterion"] == "all_pass"


@pytest.mark.parametrize(
    "change, message",
    [
        ("phases = 8", "design.uncertainty.phases = 0: must be >= 1"),
        (
            "[design.uncertainty]",
            "design.settings.phase_deg = [0, 90]: this factor is the uncertainty",
        ),
        ('kind = "settings"', "design.wobble"),
        (
            "[design.settings]",
            "design.settings.water_depth = [1000]: factor 'water_depth' is already a condition",
        ),
        (
            "anti_recoil = true",
            "design.settings.ars_orifice_diameter = [0.0381, 0.0508]: factor "
            "'ars_orifice_diameter': needs anti_recoil=True",
        ),
    ],
)
def test_bad_settings_files_name_the_key(change, message):
    replacement = {
        "phases = 8": "phases = 0",
        "[design.uncertainty]": "phase_deg = [0, 90]\n[design.uncertainty]",
        'kind = "settings"': 'kind = "settings"\nwobble = 1',
        "[design.settings]": "[design.settings]\nwater_depth = [1000]",
        "anti_recoil = true": "anti_recoil = false",
    }[change]
    with pytest.raises(StudyError, match=re.escape(message)):
        parse_study(STUDY.replace(change, replacement, 1))


def test_settings_study_needs_the_force_balance():
    text = (
        '[study]\nname = "s"\n[design]\nkind = "settings"\n[design.settings]\n'
        "dat_stiffness_factor = [1, 2]\n"
    )
    with pytest.raises(
        StudyError,
        match=re.escape(
            'solver.formulation = "wang_gao_2019": a settings study needs the acceptance '
            'checks of formulation = "force_balance"'
        ),
    ):
        parse_study(text)


def test_probability_limit_that_no_setting_can_meet_is_refused():
    text = STUDY + '[analysis]\ncriterion = "probability"\nunsafe_probability_limit = 0.1\n'
    with pytest.raises(
        StudyError,
        match=re.escape(
            "with 8 independent runs per setting even 0 unsafe runs give a Wilson upper "
            "bound of 0.324"
        ),
    ):
        parse_study(text)


def test_pipeline_writes_settings_nc(tmp_path, monkeypatch):
    study = tmp_path / "settings.toml"
    study.write_text(STUDY)
    monkeypatch.setattr(pipeline, "simulate", fake_checks)
    result = pipeline.run_study(study, tmp_path / "out", progress=False)
    assert result.indices_path == tmp_path / "out" / SETTINGS_FILE
    assert not (tmp_path / "out" / "indices.nc").exists()
    again = pipeline.analyze_dir(tmp_path / "out")
    assert again.indices.drop_attrs().identical(result.indices.drop_attrs())
    assert result.indices.sizes == {"condition": 4, "setting": 6, "check": 5}


def test_failed_runs_are_refused_or_counted_as_unsafe():
    from recoil_uq.study.analysis import AnalysisError

    base = {**base_values(), "heave_amplitude": 1.0, "ars_orifice_diameter": 0.0381}
    design = settings_design(
        {}, {"top_tension_ratio": (1.1, 1.2)}, {"phase_deg": (0.0, 90.0, 180.0)}, base=base
    )
    results = fake_checks(design.samples)
    assert results["safe"].values.all()  # every run passes: only the failed one is unsafe
    status = results["status"].values.astype(object)
    status[4] = "unresolved: the tensioner is too stiff"
    results["status"] = ("sample", status)
    with pytest.raises(
        AnalysisError,
        match=r"the settings analysis refuses failed runs: 1 of 6 runs failed \(samples 4\); "
        r"status: unresolved: the tensioner is too stiff\. "
        r'Fix them or set analysis failed = "unsafe"',
    ):
        settings_analysis(design, results)
    ds = settings_analysis(design, results, failed="unsafe")
    assert ds["n_unsafe"].values.tolist() == [[0, 1]]
    assert ds["feasible"].values.tolist() == [[True, False]]
    assert ds["first_failing_check"].values.tolist() == [["", "failed run"]]
    assert np.all(ds["n_fail"].values[0, 1] == 1)  # a failed run fails every check
    assert np.isneginf(ds["worst_margin"].values[0, 1]).all()


SEA_STUDY = """
[study]
name = "sea"
seed = 7

[solver]
formulation = "force_balance"
anti_recoil = true
heave = "irregular"

[design]
kind = "settings"
[design.conditions]
significant_wave_height = [2.0, 4.0]
peak_period = [10.0]
[design.settings]
top_tension_ratio = [0.85, 0.9]
[design.uncertainty]
realisations = 3
disconnect_instants = 2
"""


def test_sea_state_settings_study_uses_common_wave_seeds_and_instants():
    design = build_design(parse_study(SEA_STUDY))
    assert len(design) == 2 * 2 * 3 * 2
    assert "heave_amplitude" not in design.samples and "phase_deg" not in design.samples
    seeds = 7 * 2**20 + np.arange(3)  # seastate-spec §7.1: seed * 2**20 + i
    for s in range(4):  # the same seeds and instants for every cell
        part = design.samples.iloc[6 * s : 6 * s + 6]
        assert part["wave_seed"].tolist() == np.repeat(seeds, 2).tolist()
        assert part["disconnect_time"].tolist() == [0.0, 90.0] * 3
    assert design.settings["interval_trials"] == 3


@pytest.mark.parametrize(
    "change, replacement, message",
    [
        (
            "seed = 7",
            "",
            "study.seed = None: a settings study on sea states derives the wave seeds",
        ),
        (
            "peak_period = [10.0]",
            "peak_period = [10.0]\nheave_amplitude = [2.21]",
            "design.conditions.heave_amplitude = [2.21]: heave = 'irregular' does not use "
            "this factor",
        ),
        (
            "realisations = 3",
            "phases = 12",
            "design.uncertainty.phases = 12: unknown key with irregular heave",
        ),
    ],
)
def test_bad_sea_state_settings_files(change, replacement, message):
    with pytest.raises(StudyError, match=re.escape(message)):
        parse_study(SEA_STUDY.replace(change, replacement, 1))


def test_instants_of_one_seed_count_as_one_trial_in_the_interval():
    # 3 seeds x 2 instants: 2 unsafe windows of one seed are ceil(2/2) = 1 unsafe seed of 3
    design = settings_design(
        {},
        {"top_tension_ratio": (1.1,)},
        {"wave_seed": (0.0, 1.0, 2.0), "disconnect_time": (0.0, 90.0)},
        base={**base_values(), "heave_amplitude": 1.0},
        interval_trials=3,
    )
    results = fake_checks(design.samples.drop(columns=["wave_seed", "disconnect_time"]))
    unsafe = np.array([True, True, False, False, False, False])
    results["safe"] = ("sample", ~unsafe)
    results["pass_clearance"] = ("sample", ~unsafe)
    ds = settings_analysis(design, results)
    interval = binomtest(1, 3).proportion_ci(0.95, method="wilson")
    assert float(ds["unsafe_probability"].values[0, 0]) == 2 / 6
    assert float(ds["unsafe_probability_high"].values[0, 0]) == pytest.approx(
        interval.high, rel=1e-12
    )
