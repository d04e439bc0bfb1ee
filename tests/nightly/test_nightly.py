"""Nightly runs (recoil_uq.nightly, recoil-uq nightly): dated nights, the history and index,
and drift flags. Tiny studies of tests/studies/ keep each night to a few seconds."""

from __future__ import annotations

import json
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from selenium_chromium import Browser, missing

from recoil_uq.cli import main
from recoil_uq.errors import NightlyError
from recoil_uq.nightly.config import apply_overrides, load_config
from recoil_uq.nightly.drift import DEFAULT_TOLERANCES, compare_figures, key_figures, night_drift
from recoil_uq.nightly.run import run_nightly
from recoil_uq.study.parser import parse_study
from recoil_uq.study.plan import build_design

REPO = Path(__file__).resolve().parents[2]
STUDIES = REPO / "tests" / "studies"

CONFIG = """\
[nightly]
description = "test nights"

[drift]
clearance = 0.001
ranking = 2

[[studies]]
name = "sweep"
file = "{studies}/sweep_small.toml"
{sweep_overrides}
[[studies]]
name = "morris"
file = "{studies}/morris_small.toml"

[[studies]]
name = "uncertainty"
file = "{studies}/uncertainty_small.toml"
[studies.design]
n = 8
"""


def _config(folder: Path, name: str = "nightly.toml", sweep_overrides: str = "") -> Path:
    path = folder / name
    path.write_text(CONFIG.format(studies=STUDIES, sweep_overrides=sweep_overrides))
    return path


@pytest.fixture(scope="module")
def nights(tmp_path_factory):
    """Three nights: a first one, an identical rerun, and one with a planted change (the
    sweep's water depth fixed at 2000 m instead of the base 3000 m)."""
    folder = tmp_path_factory.mktemp("nightly")
    reports = folder / "reports"
    same = _config(folder)
    changed = _config(folder, "changed.toml", "[studies.fixed]\nwater_depth = 2000\n")
    codes = [
        main(["nightly", "--config", str(same), "--out", str(reports), "--date", "2026-01-01"]),
        main(["nightly", "--config", str(same), "--out", str(reports), "--date", "2026-01-02"]),
        main(["nightly", "--config", str(changed), "--out", str(reports), "--date", "2026-01-03"]),
    ]
    history = json.loads((reports / "history.json").read_text())
    return reports, codes, history


def test_dated_nights_and_index(nights):
    reports, codes, history = nights
    assert [n["date"] for n in history["nights"]] == ["2026-01-01", "2026-01-02", "2026-01-03"]
    index = (reports / "index.html").read_text()
    for night in history["nights"]:
        assert f'id="night-{night["date"]}"' in index
        for name, record in night["studies"].items():
            assert record["status"] == "ok"
            folder = reports / night["date"] / name
            assert (folder / "results.nc").is_file() and (folder / "report.html").is_file()
            assert not (folder / "chunks").exists()
            assert f'href="{night["date"]}/{name}/report.html"' in index
    # key figures per night: base-case clearances, P(collision), the top of the ranking
    figures = history["nights"][0]["studies"]
    assert "base.max_clearance" in figures["sweep"]["figures"]
    assert "collision_probability" in figures["uncertainty"]["figures"]
    ranking = figures["morris"]["figures"]["ranking.mu_star.min_clearance"]["value"]
    assert sorted(ranking) == ["heave_amplitude", "riser geometry", "water_depth"]


def test_identical_rerun_flags_no_drift(nights):
    reports, codes, history = nights
    assert codes[:2] == [0, 0]
    assert history["nights"][0]["compared_with"] is None
    second = history["nights"][1]
    assert second["compared_with"] == "2026-01-01" and second["drift"] == []
    assert (
        second["studies"]["sweep"]["figures"] == history["nights"][0]["studies"]["sweep"]["figures"]
    )


def test_planted_change_flags_drift(nights):
    reports, codes, history = nights
    assert codes[2] == 1
    third = history["nights"][2]
    assert third["compared_with"] == "2026-01-02"
    flagged = {(f["study"], f["figure"]) for f in third["drift"]}
    assert ("sweep", "extreme.max_clearance") in flagged
    assert {study for study, _ in flagged} == {"sweep"}  # the unchanged studies do not drift
    assert any("study text differs" in note for note in third["notes"])
    # the study that ran is the one with the override, recorded with the night
    ran = (reports / "2026-01-03" / "sweep" / "study.toml").read_text()
    assert tomllib.loads(ran)["fixed"]["water_depth"] == 2000
    index = (reports / "index.html").read_text()
    assert "Drift:" in index and "2026-01-03" in index


def test_rerun_of_a_night_replaces_it(nights, tmp_path):
    reports, codes, history = nights
    copy = tmp_path / "reports"
    copy.mkdir()
    (copy / "history.json").write_text(json.dumps(history))
    result = run_nightly(_config(tmp_path), copy, "2026-01-02")
    dates = [n["date"] for n in json.loads((copy / "history.json").read_text())["nights"]]
    assert dates == ["2026-01-01", "2026-01-02", "2026-01-03"]
    assert result.entry["compared_with"] == "2026-01-01" and not result.drifted


def test_index_in_chromium(nights, tmp_path):
    problem = missing()
    if problem is not None:
        reason = f"NO BROWSER: the index is not checked in a browser: {problem}"
        warnings.warn(reason, stacklevel=2)
        pytest.skip(reason)
    reports, _, _ = nights
    with Browser.launch(tmp_path / "profile") as browser:
        page = browser.open(reports / "index.html")
        assert page.console_errors == []
        assert all(u.startswith(("file:", "data:", "about:")) for u in page.requests)
        assert page.evaluate("document.querySelectorAll('section[id^=night-]').length") == 3
        page.screenshot(tmp_path / "index.png")


def test_input_errors_exit_2_before_any_work(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(CONFIG.format(studies=STUDIES, sweep_overrides="") + "\n[drift2]\n")
    assert main(["nightly", "--config", str(bad), "--out", str(tmp_path / "out")]) == 2
    assert "drift2" in capsys.readouterr().err
    override = _config(tmp_path, "override.toml", "[studies.design]\nn = 3\n")
    assert main(["nightly", "--config", str(override), "--out", str(tmp_path / "out")]) == 2
    assert "design.n" in capsys.readouterr().err  # the sweep design has no n: StudyError
    assert not (tmp_path / "out").exists()
    with pytest.raises(NightlyError, match="date"):
        run_nightly(_config(tmp_path), tmp_path / "out", "01/02/2026")


def test_config_checks():
    config = load_config(REPO / "studies" / "nightly.toml")
    assert [s.name for s in config.studies] == [
        "section_4_4",
        "envelope",
        "morris",
        "sobol",
        "uncertainty",
        "engineering_envelope",
        "engineering_sobol",
        "engineering_uncertainty",
        "recoil_settings",
    ]
    sobol = next(s for s in config.studies if s.name == "sobol")
    assert parse_study(sobol.text).design_options["n"] == 256
    settings = parse_study(next(s for s in config.studies if s.name == "recoil_settings").text)
    assert settings.kind == "limiting_heave"
    assert settings.design_options["phase_deg"] == [60.0 * j for j in range(6)]
    assert len(dict(settings.design_options["settings"])["ars_delay"]) == 2
    assert settings.chunk_size == 540
    assert config.tolerances["ranking"] == 3


def test_nightly_engineering_studies_are_small():
    """The force-balance studies of the nightly set (issues 10 and 12): the three engineering
    studies at most 300 runs together (about 0.3 s per run per core with the valve), and the
    settings table in the crew's terms at 12 settings and 6 phases (19 440 runs of the rig
    model, about 3 ms each per core: under a minute of CPU)."""
    config = load_config(REPO / "studies" / "nightly.toml")
    sizes = {}
    for entry in config.studies:
        study = parse_study(entry.text)
        if study.solver_options.get("formulation") == "force_balance":
            sizes[entry.name] = len(build_design(study))
    # 8 x 3 x 2 grid (the [studies.factors] override), Sobol' N = 8 x (7 + 2), LHS 128;
    # 3 admissible rows x 12 settings x 90 amplitudes x 6 phases
    assert sizes == {
        "engineering_envelope": 48,
        "engineering_sobol": 72,
        "engineering_uncertainty": 128,
        "recoil_settings": 19440,
    }
    assert (
        sizes["engineering_envelope"]
        + sizes["engineering_sobol"]
        + sizes["engineering_uncertainty"]
        <= 300
    )


def test_overridden_study_text_round_trips():
    path = STUDIES / "uncertainty_small.toml"
    data = tomllib.loads(path.read_text())
    assert tomllib.loads(apply_overrides(path.read_text(), {}, path)) == data
    path = STUDIES / "sweep_small.toml"
    sweep = tomllib.loads(path.read_text())
    written = apply_overrides(path.read_text(), {}, path)
    assert tomllib.loads(written) == sweep
    assert parse_study(written).sweeps == parse_study(path.read_text()).sweeps
    merged = tomllib.loads(
        apply_overrides(path.read_text(), {"fixed": {"water_depth": 2000}}, path)
    )
    assert merged["fixed"]["water_depth"] == 2000
    assert {k: v for k, v in merged.items() if k != "fixed"} == {
        k: v for k, v in sweep.items() if k != "fixed"
    }


def test_compare_figures_rules():
    tolerances = dict(DEFAULT_TOLERANCES, clearance=0.01, ranking=2)

    def figure(value, tolerance):
        return {"label": "x", "value": value, "unit": "m", "tolerance": tolerance}

    before = {
        "a": figure(1.0, "clearance"),
        "r": figure(["x", "y", "z"], "ranking"),
        "n_failed": figure(0, "failed"),
    }
    assert compare_figures(before, before, tolerances) == []
    within = {**before, "a": figure(1.009, "clearance"), "r": figure(["x", "y", "w"], "ranking")}
    assert compare_figures(before, within, tolerances) == []  # only the top 2 count
    moved = {
        **before,
        "a": figure(1.02, "clearance"),
        "r": figure(["y", "x", "z"], "ranking"),
        "n_failed": figure(1, "failed"),
    }
    assert {f["figure"] for f in compare_figures(before, moved, tolerances)} == {
        "a",
        "r",
        "n_failed",
    }
    undefined = {**before, "a": figure(None, "clearance")}
    assert [f["figure"] for f in compare_figures(before, undefined, tolerances)] == ["a"]
    # a settings study: any change of a recommendation is drift, however small
    rec = {
        "r.1": figure("top_tension_ratio=0.85", "recommendation"),
        "r.2": figure("none feasible (clearance)", "recommendation"),
    }
    assert compare_figures(rec, rec, tolerances) == []
    changed = {**rec, "r.1": figure("top_tension_ratio=0.9", "recommendation")}
    assert [f["message"] for f in compare_figures(rec, changed, tolerances)] == [
        "top_tension_ratio=0.85 → top_tension_ratio=0.9"
    ]


def test_a_study_that_does_not_finish_is_drift():
    entry = {
        "recoil_uq_version": "x",
        "studies": {
            "ok": {"status": "ok", "study_sha256": "a", "figures": {}},
            "broken": {
                "status": "failed: AnalysisError: refused",
                "study_sha256": "b",
                "figures": {},
            },
        },
    }
    flags, notes = night_drift(None, entry, DEFAULT_TOLERANCES)
    assert [(f["study"], f["figure"]) for f in flags] == [("broken", "status")]
    assert "did not finish" in flags[0]["message"] and notes == []


def test_sobol_indices_drift_only_where_their_intervals_say_the_change_is_real():
    """docs/nightly.md: an index that moved by |d| > index drifts only if also
    |d| > sqrt(c_before^2 + c_now^2); a change inside both intervals never drifts. A
    changed ST ranking drifts only if a swapped pair is told apart by its intervals."""
    tolerances = dict(DEFAULT_TOLERANCES, index=0.02, ranking=2)

    def index(value, conf):
        return {"label": "ST", "value": value, "unit": "", "tolerance": "index", "conf": conf}

    def ranking(order, intervals):
        return {
            "label": "r",
            "value": order,
            "unit": "",
            "tolerance": "ranking",
            "intervals": intervals,
        }

    before = {"ST": index(0.50, 0.04)}
    inside = {"ST": index(0.53, 0.04)}  # |d| = 0.03 <= both half-widths
    between = {"ST": index(0.555, 0.04)}  # 0.04 < 0.055 <= hypot(0.04, 0.04) = 0.0566
    beyond = {"ST": index(0.56, 0.04)}  # 0.06 > 0.0566
    assert compare_figures(before, inside, tolerances) == []
    assert compare_figures(before, between, tolerances) == []
    flags = compare_figures(before, beyond, tolerances)
    assert [f["figure"] for f in flags] == ["ST"] and "beyond the intervals" in flags[0]["message"]
    # without intervals (history of before the rule) the tolerance alone decides
    assert len(compare_figures({"ST": index(0.50, None)}, inside, tolerances)) == 1

    close = {"a": [0.40, 0.05], "b": [0.38, 0.05], "c": [0.10, 0.01]}
    swapped_close = {"a": [0.38, 0.05], "b": [0.40, 0.05], "c": [0.10, 0.01]}
    swapped_far = {"a": [0.30, 0.01], "b": [0.40, 0.01], "c": [0.10, 0.01]}
    old = {"r": ranking(["a", "b", "c"], close)}
    assert compare_figures(old, {"r": ranking(["b", "a", "c"], swapped_close)}, tolerances) == []
    assert [
        f["figure"]
        for f in compare_figures(old, {"r": ranking(["b", "a", "c"], swapped_far)}, tolerances)
    ] == ["r"]


def test_settings_study_key_figures_are_its_recommendations():
    from evaluators import fake_checks

    from recoil_uq.model.factors import base_values
    from recoil_uq.nightly.drift import key_figures
    from recoil_uq.study.settings import settings_analysis, settings_design

    design = settings_design(
        {"heave_amplitude": (1.0, 6.0)},
        {"top_tension_ratio": (1.0, 1.1), "ars_orifice_diameter": (0.0381,)},
        {"phase_deg": (0.0, 90.0, 180.0, 270.0)},
        base=base_values(),
    )
    results = fake_checks(design.samples)
    figures = key_figures(results, settings_analysis(design, results))
    # evaluators.fake_check_margins: clearance needs t >= 1.05 at A = 1 m, t >= 1.55 at 6 m
    assert (
        figures["recommendation.heave_amplitude=1"]["value"]
        == "top_tension_ratio=1.1, ars_orifice_diameter=0.0381"
    )
    assert figures["recommendation.heave_amplitude=6"]["value"] == "none feasible (clearance)"
    assert figures["feasible_conditions"]["value"] == 1


def test_base_case_figures_of_a_paper_study_with_seven_factor_columns():
    """A paper-formulation study stores only the seven paper factors (no engineering
    columns): its base run is still found and its base-case clearances tracked."""
    folder = REPO / "tests" / "support" / "legacy" / "sweep_small"
    with (
        xr.open_dataset(folder / "results.nc") as results,
        xr.open_dataset(folder / "indices.nc") as indices,
    ):
        figures = key_figures(results.load(), indices.load())
        expected = float(
            results["max_clearance"].values[
                int(np.flatnonzero(results["phase_deg"].values == 0.0)[0])
            ]
        )
    assert figures["base.max_clearance"]["value"] == pytest.approx(expected, rel=0, abs=0)


def test_every_design_kind_has_one_key_figure_function():
    from recoil_uq.nightly.drift import KEY_FIGURES
    from recoil_uq.study.kinds import KINDS

    assert list(KEY_FIGURES) == list(KINDS)
