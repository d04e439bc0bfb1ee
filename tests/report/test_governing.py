"""The governing run of a study and its time history in the report (recoil_uq.report.governing,
model-spec-rig R7), and the acceptance criteria the report's header names.

Selection on small synthetic datasets (numbers chosen so that each rule decides); the figure
and the header on a tiny force-balance study (two 8 s runs: ratio 1.3 tops out).
"""

from __future__ import annotations

import json
import re
from html import unescape

import numpy as np
import pytest
import xarray as xr

import recoil_uq
from recoil_uq.errors import ReportError
from recoil_uq.report import sections
from recoil_uq.report.governing import (
    LEGACY_CRITERIA,
    governing_caption,
    governing_figure,
    governing_run,
    stored_criteria,
)
from recoil_uq.report.html import REPORT_FILE, write_report
from recoil_uq.report.sections import Reruns, formulation_statement
from recoil_uq.study import store
from recoil_uq.study.pipeline import run_study
from recoil_uq.study.rerun import rerun

#: check -> (unit, limit) of the synthetic runs (a subset of the rig's table, R4.3).
RIG = {
    "tension_setting": ("N", 15.77e6),
    "clearance": ("m", 1.0),
    "top_out": ("m/s", 0.5),
    "max_unit_tension": ("N", 3.336e6),
    "effective_tension": ("N", 0.0),
    "settled_stroke": ("m", 8.0),
    "settled_lock": ("N", np.nan),
}


def checks_dataset(margins: dict[str, list[float]], criteria: str | None = "rig", **extra):
    """Runs with ``margin_<k>``, ``pass_<k>`` (margin >= 0; NaN fails, except settled_lock,
    which does not apply) and ``limit_<k>``, ``status`` and ``end_state_note``."""
    n = len(next(iter(margins.values())))
    data = {}
    for check, values in margins.items():
        unit, limit = RIG.get(check, ("m", 1.0))
        values = np.asarray(values, dtype=float)
        passes = values >= 0 if check != "settled_lock" else np.ones(n, dtype=bool)
        data[f"margin_{check}"] = ("sample", values, {"units": unit})
        data[f"pass_{check}"] = ("sample", passes)
        data[f"limit_{check}"] = ("sample", np.full(n, limit), {"units": unit})
    data["status"] = ("sample", np.asarray(extra.pop("status", ["ok"] * n)))
    data["end_state_note"] = ("sample", np.asarray(extra.pop("note", [""] * n)))
    data["heave_amplitude"] = ("sample", np.linspace(1.0, 2.0 * n, n), {"units": "m"})
    attrs = {"formulation": "force_balance", **extra}
    if criteria is not None:
        attrs["criteria"] = criteria
    ds = xr.Dataset(data, coords={"sample": np.arange(10, 10 + n)}, attrs=attrs)
    return ds.set_coords("heave_amplitude")


# --------------------------------------------------------------------------------------------
# which run governs


def test_the_governing_run_is_the_argmin_of_the_governing_margin():
    """top_out fails furthest relative to its limit (−0.30/0.5 against clearance −0.2/1):
    it governs, and its run is the argmin of margin_top_out over the solved runs (run 4 has
    a smaller margin but was not solved)."""
    ds = checks_dataset(
        {
            "clearance": [3.0, -0.2, 2.0, 1.5, 9.0],
            "top_out": [0.5, 0.1, -0.30, -0.25, -5.0],
            "tension_setting": [0.0, 1e5, 2e5, 0.0, 0.0],
            "settled_lock": [np.nan] * 5,
        },
        status=["ok", "ok", "ok", "ok", "solver failed"],
    )
    run = governing_run(ds)
    ok = ds["status"].values == "ok"
    expected = int(np.argmin(np.where(ok, ds["margin_top_out"].values, np.inf)))
    assert (run.check, run.position, run.sample) == ("top_out", expected, 10 + expected)
    assert expected == 2 and run.margin == pytest.approx(-0.30) and not run.passes
    assert (run.unit, run.criteria) == ("m/s", "rig")
    assert run.describe() == (
        "the top_out check governs (rig criteria): margin -0.3 m/s, the run fails it"
    )


def test_a_measured_failure_governs_over_one_without_a_value():
    """A top-out faster than its limit leaves settled_stroke NaN (failed): the top-out
    governs, at its fastest run (3), not the first run with the NaN."""
    note = "stroke limit reached before the end state"
    ds = checks_dataset(
        {
            "top_out": [0.3, -0.1, 0.2, -0.6],
            "settled_stroke": [-0.5, np.nan, 0.4, np.nan],
        },
        note=["", note, "", note],
    )
    run = governing_run(ds)
    assert (run.check, run.position) == ("top_out", 3)


def test_a_failure_without_a_value_governs_over_every_pass():
    """The creep into the stroke limit: top_out passes everywhere, settled_stroke fails
    without a value in runs 1 and 2; of these, run 2, whose other check is nearer its limit."""
    note = "stroke limit reached before the end state"
    ds = checks_dataset(
        {"top_out": [0.1, 0.4, 0.25], "settled_stroke": [0.5, np.nan, np.nan]},
        note=["", note, note],
    )
    run = governing_run(ds)
    assert (run.check, run.position) == ("settled_stroke", 2)
    assert np.isnan(run.margin) and not run.passes
    assert run.margin_text == f"none (the check fails without a value: {note})"


def test_when_every_run_passes_the_nearest_check_governs():
    """All pass: max_unit_tension has the smallest margin relative to its limit (0.1 MN of
    3.336 MN, 3 %; clearance 0.2 m of 1 m, 20 %); effective_tension's limit is 0, so its
    scale is the largest limit of a check in newtons, max_unit_tension's: 2 MN is 60 %. The
    not-applicable settled_lock (NaN, passing) never governs."""
    ds = checks_dataset(
        {
            "clearance": [0.2, 0.5],
            "max_unit_tension": [0.3e6, 0.1e6],
            "effective_tension": [2e6, 3e6],
            "settled_lock": [np.nan, np.nan],
        }
    )
    run = governing_run(ds)
    assert (run.check, run.position, run.passes) == ("max_unit_tension", 1, True)
    assert run.margin_text == "100 kN"


def test_the_checks_are_those_of_the_criteria():
    """The same columns under the engineering criteria: E8 has no top_out, so stroke_up (the
    smallest margin of E8's checks) governs; results without the criteria attribute are
    E8's."""
    margins = {"clearance": [0.2, 0.5], "top_out": [-1.0, 0.4], "stroke_up": [0.3, 0.1]}
    assert governing_run(checks_dataset(margins)).check == "top_out"
    for criteria in ("engineering", None):
        run = governing_run(checks_dataset(margins, criteria=criteria))
        assert (run.check, run.position, run.criteria) == ("stroke_up", 1, "engineering")


def test_no_governing_run_without_checks_or_solved_runs():
    paper = checks_dataset({"clearance": [1.0]}, criteria=None)
    paper.attrs["formulation"] = "wang_gao_2019"
    assert governing_run(paper) is None
    assert governing_run(checks_dataset({"clearance": [1.0]}, status=["bad"])) is None
    no_checks = checks_dataset({"clearance": [1.0]}).drop_vars(["margin_clearance"])
    assert governing_run(no_checks) is None


def test_stored_criteria():
    assert stored_criteria({"formulation": "force_balance", "criteria": "rig"}) == "rig"
    assert stored_criteria({"formulation": "force_balance"}) == LEGACY_CRITERIA == "engineering"
    options = json.dumps({"formulation": "force_balance", "criteria": "engineering"})
    assert stored_criteria({"solver_options": options}) == "engineering"
    assert stored_criteria({"formulation": "wang_gao_2019"}) is None
    assert stored_criteria({}) is None
    with pytest.raises(ReportError, match="criteria = 'strict'"):
        stored_criteria({"formulation": "force_balance", "criteria": "strict"})
    assert recoil_uq.governing_run is governing_run  # on the public face


# --------------------------------------------------------------------------------------------
# the figure and the header of a report


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    """Two runs of the force balance with the valve, 8 s: ratio 1.3 tops out (rig R4.3)."""
    out = tmp_path_factory.mktemp("governing")
    (out / "study.toml").write_text(
        '[study]\nname = "governing"\noutputs = ["min_clearance", "margin_top_out"]\n'
        'chunk_size = 2\n\n[solver]\nduration = 8.0\nformulation = "force_balance"\n'
        'anti_recoil = true\n\n[design]\nkind = "grid"\n\n[factors]\n'
        "top_tension_ratio = [1.0, 1.3]\nheave_amplitude = [2.0]\n"
    )
    run_study(out / "study.toml", out / "out", progress=False)
    return out / "out"


def test_the_report_opens_with_the_governing_runs_time_history(study, monkeypatch):
    solved = []

    def recorded(results, positions=None, **kwargs):
        options = json.loads(results.attrs["solver_options"])
        solved.append((positions, options.get("criteria")))
        return rerun(results, positions, **kwargs)

    monkeypatch.setattr(sections, "rerun", recorded)
    write_report(study)
    page = (study / REPORT_FILE).read_text(encoding="utf-8")
    results = store.load_dataset(study / "results.nc")
    run = governing_run(results)
    assert (run.check, run.position) == ("top_out", 1) and run.margin < 0
    assert solved == [([1], "rig")]  # the governing run alone, under the results' criteria
    # it replaces the base case of a grid, and opens the report (the lead figures)
    assert 'id="figure-base-case"' not in page
    block = page.split('id="figure-governing-run"', 1)[1].split("</figure>", 1)[0]
    assert "data:image/png;base64," in block and "could not be drawn" not in block
    assert page.index('id="figure-governing-run"') < page.index('id="formulation"')
    caption = re.search(r"<figcaption[^>]*>(.*?)</figcaption>", block, re.S).group(1)
    caption = " ".join(unescape(re.sub(r"<[^>]+>", " ", caption)).split())
    assert caption == " ".join(unescape(governing_caption(results, run)).split())
    assert "run 1 (top_tension_ratio 1.3)" in caption
    assert "Governing check: top_out" in caption and "rig acceptance criteria" in caption
    assert f"its margin in this run is {run.margin:.4g} m/s, so the run fails it" in caption
    # the header says which criteria judged the runs, and lists their checks
    header = page.split('id="formulation"', 1)[1].split("</div>", 1)[0]
    assert 'data-criteria="rig"' in page
    criteria = unescape(re.search(r'<p id="criteria">(.*?)</p>', header, re.S).group(1))
    assert criteria.startswith("Acceptance criteria: rig (model-spec-rig R4.3).")
    assert "predate" not in criteria
    rows = re.findall(r'<tr data-key="([^"]*)">', page.split('id="table-limits"', 1)[1])
    assert rows[:3] == ["tension_setting", "clearance", "top_out"]


def test_stored_series_are_drawn_without_solving(study):
    results = store.load_dataset(study / "results.nc")
    with_series = Reruns(results).of([0, 1])

    def refuse(positions):
        raise AssertionError("solved again although the series are stored")

    image = governing_figure(with_series, refuse)
    assert image.data_uri and not image.error
    assert "stored time series" in image.caption


def older(results: xr.Dataset) -> xr.Dataset:
    """The results as written before the criteria option: no ``criteria`` attribute."""
    ds = results.copy(deep=False)
    ds.attrs = {k: v for k, v in results.attrs.items() if k != "criteria"}
    return ds


def test_the_header_of_older_results_names_the_engineering_criteria(study):
    results = store.load_dataset(study / "results.nc")
    statement = formulation_statement(older(results))
    assert statement["criteria"] == "engineering"
    assert statement["criteria_text"].startswith(
        "Acceptance criteria: engineering (model-spec-engineering E8)."
    )
    assert "predate the choice of criteria" in statement["criteria_text"]
    assert formulation_statement(results)["criteria"] == "rig"
    paper = formulation_statement(xr.Dataset(attrs={"formulation": "wang_gao_2019"}))
    assert (paper["criteria"], paper["criteria_text"]) == (None, "")


def test_older_results_are_solved_again_under_the_engineering_criteria(study):
    solved = Reruns(older(store.load_dataset(study / "results.nc"))).of([0])
    assert solved.attrs["criteria"] == "engineering"
    assert json.loads(solved.attrs["solver_options"])["criteria"] == "engineering"
