"""The settings study in the crew's terms as a study file (model-spec-rig R5): the parser's
one-line errors name the field and what is allowed, the shipped study is R5.1's and R6's,
and a tests-sized study runs, resumes, is analysed again and reported."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from recoil_uq.errors import StudyError
from recoil_uq.model.params import KIP
from recoil_uq.study import pipeline, store
from recoil_uq.study.analysis.limiting_heave import NO_ADMISSIBLE_SETTING, limiting_amplitude
from recoil_uq.study.limiting_heave import LIMITING_HEAVE_FILE
from recoil_uq.study.parser import load_study, parse_study
from recoil_uq.study.plan import design_estimate
from recoil_uq.study.rerun import rerun

ROOT = Path(__file__).resolve().parents[2]
SMALL = ROOT / "tests" / "studies" / "recoil_settings_small.toml"
HEAD = """[study]
name = "t"
[solver]
formulation = "force_balance"
anti_recoil = true
[design]
kind = "limiting_heave"
"""


def _study(design: str = "", solver: str = "", head: str = HEAD) -> str:
    return head.replace("[design]\n", f"{solver}[design]\n") + design


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            _study('[design.settings]\nars_end_state = ["none", "lok"]\n'),
            r"design\.settings\.ars_end_state\[1\] = \"lok\": unknown ars_end_state "
            r"\(did you mean 'lock'\?\); allowed: none, isolate, lock",
        ),
        (
            _study("[design.settings]\nars_delay = [-6, 0]\n"),
            r"design\.settings\.ars_delay\[0\] = -6: outside the §7 range \[-5, 2\] s",
        ),
        (
            _study("[design.settings]\nars_opening = [25, 120]\n"),
            r"design\.settings\.ars_opening\[1\] = 120: an opening of the full-bore valve lies "
            r"in \(0, 100\] %",
        ),
        (
            _study("[design.settings]\nars_trigger_velocity = [-1.0]\n"),
            r"design\.settings\.ars_trigger_velocity\[0\] = -1\.0: allowed: None or a number "
            r"in \(0, inf\] m/s",
        ),
        (
            _study("[design.settings]\nunits_lost_at_eds = [0, 6]\n"),
            r"design\.settings\.units_lost_at_eds\[1\] = 6: at most tensioner_units - 1 = 5",
        ),
        (
            _study('[design.settings]\nars_end_state = ["lock"]\n', 'ars_end_state = "lock"\n'),
            r"design\.settings\.ars_end_state = \[\"lock\"\]: solver option 'ars_end_state' is "
            r"also in \[solver\]",
        ),
        (
            _study("[design.settings]\ntop_tension_ratio = [1.0]\n"),
            r"design\.settings\.top_tension_ratio = \[1\.0\]: unknown key \(a setting of the "
            r"anti-recoil system\); allowed keys: ars_delay, ars_ramp_time",
        ),
        (
            _study("[design.rows]\nheave_amplitude = [1.0]\n"),
            r"design\.rows\.heave_amplitude = \[1\.0\]: a row is what the rig is in",
        ),
        (
            _study("heave_period = [8, 2]\n"),
            r"design\.heave_period\[1\] = 2: outside \[4, 40\] s, the §7 range of the heave "
            r"frequency",
        ),
        (
            _study("heave_amplitude = { low = 0.5, high = 4.0, step = 0 }\n"),
            r"design\.heave_amplitude\.step = 0: must be > 0 m",
        ),
        (
            _study("heave_amplitude = { low = 0.5, high = 4.0, cap = 7 }\n"),
            r"design\.heave_amplitude\.cap = 7: unknown key; allowed keys: low, step, high, "
            r"max_velocity, max_acceleration",
        ),
        (
            _study("heave_period = [4]\nheave_amplitude = { max_acceleration = 1.0 }\n"),
            r"design\.heave_period = \[4\.0\]: at 4 s the bound A_max = 0\.405 m .* is below "
            r"the first amplitude low = 0\.5 m",
        ),
        (
            _study("tension_levels = 0\n"),
            r'design\.tension_levels = 0: must be >= 1, or "all"',
        ),
        (
            _study("phases = 4\nphase_deg = [0, 90]\n"),
            r"design = .*: give phases .* or phase_deg .*, not both",
        ),
        (
            _study("", 'heave = "irregular"\n'),
            r"solver\.heave = \"irregular\": a limiting_heave design sweeps regular heave",
        ),
        (
            HEAD.replace("anti_recoil = true\n", ""),
            r"solver\.anti_recoil = false: a limiting_heave study needs formulation = "
            r"\"force_balance\" and anti_recoil = true",
        ),
        (
            _study("[fixed]\nphase_deg = 30\n"),
            r"fixed\.phase_deg = 30\.0: a limiting_heave design sets it in every run",
        ),
        (
            _study("", "duration = 10.0\n"),
            r"solver\.duration = 10\.0: the rig's checks read a 30 s recoil window",
        ),
        (
            _study("", 'tension_basis = "wang_gao_2019"\n'),
            r"solver\.tension_basis = \"wang_gao_2019\": T_op is T_min rounded up",
        ),
        (
            _study("[design.rows]\nwater_depth = [3000]\nmud_density = [1800]\n"),
            r"design\.rows = .*: no row has an admissible setting on this rig",
        ),
        (
            _study("[design.heave_amplitude]\nstep = 1e-12\n"),
            r"design\.heave_amplitude\.step = 1e-12: gives over 1e\+07 amplitudes a period",
        ),
        (
            _study('[analysis]\nfailed = "drop"\n'),
            r"analysis\.failed = \"drop\": unknown failed-run policy .*; allowed: fail, refuse",
        ),
    ],
)
def test_parser_errors_name_the_field_and_what_is_allowed(text, message):
    with pytest.raises(StudyError, match=message) as caught:
        parse_study(text, source="t.toml")
    assert str(caught.value).startswith("t.toml: ") and "\n" not in str(caught.value)


def test_defaults_are_r5_and_r6():
    """With no table of its own the design is R5.1's: 4 rows (3 admissible), 48 settings,
    8-20 s, 15 amplitudes up to A_max = 4 m, 12 phases: 155 520 runs."""
    study = parse_study(HEAD)
    options = study.design_options
    assert dict(options["rows"]) == {
        "water_depth": (1500.0, 3000.0),
        "mud_density": (1400.0, 1800.0),
    }
    settings = dict(options["settings"])
    assert settings["ars_delay"] == (-1.0, 0.0, 1.0, 2.0)
    np.testing.assert_allclose(settings["ars_orifice_diameter"], [0.0508, 0.0762, 0.1016, 0.1524])
    assert settings["ars_end_state"] == ("none", "isolate", "lock")
    assert list(options["heave_period"]) == [8.0, 10.0, 12.0, 14.0, 16.0, 20.0]
    assert (options["max_amplitude"], options["max_velocity"], options["max_acceleration"]) == (
        4.0,
        4.0,
        2.8,
    )
    assert len(options["phase_deg"]) == 12
    assert design_estimate(study).runs == 3 * 48 * 6 * 15 * 12 == 155_520
    assert set(study.varied_factors) >= {"ars_delay", "ars_orifice_diameter", "top_tension_ratio"}


def test_the_shipped_study_is_r5_with_r6_ranges():
    study = load_study(ROOT / "studies" / "recoil_settings.toml")
    assert study.kind == "limiting_heave"
    default = parse_study(HEAD)
    for key in ("rows", "heave_period", "amplitude_start", "amplitude_step", "max_amplitude"):
        assert study.design_options[key] == default.design_options[key], key
    assert (study.design_options["max_velocity"], study.design_options["max_acceleration"]) == (
        4.0,
        2.8,
    )
    settings = dict(study.design_options["settings"])
    assert set(settings["ars_end_state"]) == {"none", "isolate", "lock"}
    assert set(settings["ars_delay"]) <= {-1.0, 0.0, 1.0, 2.0}
    assert len(study.design_options["phase_deg"]) == 12
    assert study.solver_options["duration"] == 30.0


def test_opening_in_percent_is_the_orifice_of_the_full_bore():
    study = parse_study(_study("[design.settings]\nars_opening = [25, 100]\n"))
    np.testing.assert_allclose(
        dict(study.design_options["settings"])["ars_orifice_diameter"], [0.0762, 0.1524]
    )


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("recoil_settings_small")
    first = pipeline.run_study(SMALL, out, progress=False)
    return out, first


def test_a_small_study_runs_analyses_and_resumes(small_run):
    out, first = small_run
    results, ds = first.results, first.indices
    assert first.indices_path == out / LIMITING_HEAVE_FILE
    assert results.sizes["sample"] == 12 and (results["status"].values.astype(str) == "ok").all()
    assert results["ars_end_state"].values.astype(str).tolist() == ["none"] * 6 + ["lock"] * 6
    assert np.isnan(results["time_of_lock"].values[:6]).all()  # the damper never locks
    assert ds.sizes["condition"] == 2 and ds.sizes["setting"] == 2
    # T_op of the rows: 3550 kips (15 791 kN) run, 4200 kips not admissible (R5.1)
    np.testing.assert_allclose(ds["operating_tension_kips"].values, [3550.0, 4200.0], atol=1e-9)
    np.testing.assert_allclose(results["top_tension"].values, 3550.0 * KIP, rtol=1e-12)
    assert not bool(ds["admissible"][1]) and np.isnan(ds["limiting_amplitude"][1]).all()
    assert str(ds["governing_check"][1, 0, 0].values) == NO_ADMISSIBLE_SETTING
    # the grid rule, recomputed from the runs' safe flags (rows: setting, amplitude, phase)
    safe = results["safe"].values.reshape(2, 3, 2)
    amplitudes = [0.5, 2.25, 4.0]
    for s in range(2):
        value, first_fail, cap, wavy = limiting_amplitude(safe[s].all(axis=1), amplitudes)
        cell = ds.isel(condition=0, setting=s, period=0)
        assert float(cell["limiting_amplitude"]) == value
        assert bool(cell["at_cap"]) == cap and bool(cell["not_monotone"]) == wavy
    # the damper only creeps onto the up stop at 3000 m (xp_eq 8.84 m > 8 m, R8.3): A_lim 0,
    # governed by settled_stroke at every phase
    none = ds.isel(condition=0, setting=0, period=0)
    assert float(none["limiting_amplitude"]) == 0.0
    assert str(none["governing_check"].values) == "settled_stroke"
    assert float(none["governing_failing_fraction"]) == 1.0
    # the lock at phase 0 holds the base recoil (R8.3: safe at 4.42 m, 20 s), but not every
    # phase: the lock at 90 deg fails (R8.2 "lock, phase 90")
    assert bool(results["safe"].values[6 + 2 * 2])  # lock, 4.0 m, phase 0
    lock = ds.isel(condition=0, setting=1, period=0)
    assert float(lock["limiting_amplitude"]) < 4.0 and not bool(lock["at_cap"])
    # resumed: every chunk reused, the same runs and analysis
    again = pipeline.run_study(SMALL, out, progress=False)
    for name in ("safe", "margin_settled_stroke", "max_unit_force"):
        np.testing.assert_array_equal(again.results[name].values, results[name].values)
    np.testing.assert_array_equal(
        again.indices["limiting_amplitude"].values, ds["limiting_amplitude"].values
    )
    analysed = pipeline.analyze_dir(out)
    np.testing.assert_array_equal(
        analysed.indices["margin_at_limit"].values, ds["margin_at_limit"].values
    )
    stored = store.load_dataset(out / LIMITING_HEAVE_FILE)
    assert (
        stored["governing_check"].values.astype(str).tolist()
        == ds["governing_check"].values.astype(str).tolist()
    )


def test_a_run_with_its_end_state_is_solved_again(small_run):
    """rerun passes the per-run option: the lock's runs come back as locks, metrics equal."""
    out, first = small_run
    again = rerun(first.results, [1, 10])  # raises when the clearance metrics differ
    assert np.isnan(again["time_of_lock"].values[0]) and np.isfinite(again["time_of_lock"][1])
    for name in ("time_of_lock", "max_unit_force", "min_clearance_rig"):
        np.testing.assert_array_equal(again[name].values, first.results[name].values[[1, 10]])


def test_the_report_has_the_crew_table(small_run):
    from recoil_uq.report.html import write_report
    from recoil_uq.report.sections import summary_findings

    out, first = small_run
    html = write_report(out).read_text(encoding="utf-8")
    assert "Limiting heave amplitude A_lim per heave period" in html
    assert "Recommended setting per row" in html
    assert (
        "no admissible setting on this rig: T_min 4190.6 kips rounds up to T_op 4200 kips" in html
    )
    assert re.search(r">15791<.*?>3550<", html, re.S)  # T_op in kN and kips
    assert "none, delay 0 s, 3 in (25 %)" in html and "lock, delay 0 s, 3 in (25 %)" in html
    assert "0.00 · settled_stroke @ " in html
    findings = summary_findings("limiting_heave", {}, first.indices, {})
    assert any("not a probability" in line for line in findings)
    assert any(line.startswith("3000 m, 1800 kg/m3: no admissible setting") for line in findings)


def test_nightly_key_figures_of_the_study(small_run):
    from recoil_uq.nightly.drift import key_figures

    out, first = small_run
    figures = key_figures(first.results, first.indices)
    assert figures["admissible_rows"]["value"] == 1
    keys = [k for k in figures if k.startswith("recommendation.")]
    assert len(keys) == 2
    assert figures[keys[1]]["value"] == "no admissible setting"
