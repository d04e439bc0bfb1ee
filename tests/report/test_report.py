"""HTML reports (recoil_uq.report) and the Section 4.4 reproduction page, checked in a real
headless Chromium (Selenium and chromedriver: tests/support/selenium_chromium.py) and
against the stored datasets.

The reproduction page is built from the full studies/section_4_4.toml (38 runs, a few
seconds); the other design kinds use the tiny studies of tests/studies/.
"""

from __future__ import annotations

import inspect
import os
import re
import shutil
import warnings
from html import unescape
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
from selenium_chromium import Browser, missing

from recoil_uq.cli import main
from recoil_uq.model.factors import base_values
from recoil_uq.report import paper
from recoil_uq.report.html import REPORT_FILE, REPRODUCTION_FILE, ReportError, write_report
from recoil_uq.report.reproduction import evaluate_claims
from recoil_uq.report.sections import KIND_REPORTS
from recoil_uq.study import store
from recoil_uq.study.kinds import KINDS
from recoil_uq.study.pipeline import analyze_dir, run_study

REPO = Path(__file__).resolve().parents[2]
SMALL = (
    "morris_small",
    "sobol_small",
    "uncertainty_small",
    "grid_small",
    "operability_small",
    "sweep_failed",
)

#: A study with a failed run (not in tests/studies/, whose studies all run cleanly). The
#: kernel solves every case the factor ranges allow, so the failure is planted afterwards as
#: the solver reports one (:func:`_fail_first_run`).
SWEEP_FAILED = """\
[study]
name = "sweep_failed"
description = "Test: an orifice sweep whose first run is marked failed after the run"
outputs = ["max_clearance", "min_clearance"]
chunk_size = 3

[solver]
duration = 3.0
time_step = 0.5
formulation = "force_balance"
anti_recoil = true

[design]
kind = "sweep"

[[sweeps]]
name = "orifice"
ars_orifice_diameter = [0.0381, 0.0762, 0.1524]
"""
FAILED_STATUS = (
    "unresolved: the step control needed more steps than its cap; the sample is too stiff "
    "for the kernel"
)


def _fail_first_run(out: Path) -> None:
    """Mark run 0 of a finished study failed (status, NaN outputs), then analyse again."""
    path = out / "results.nc"
    results = store.load_dataset(path).load()
    status = results["status"].values.astype(object)
    status[0] = FAILED_STATUS
    results["status"] = ("sample", status.astype(str), results["status"].attrs)
    for var in results.data_vars.values():
        if var.dims[:1] == ("sample",) and var.dtype.kind == "f":
            var.values[0] = np.nan
    store.save_dataset(results, path)
    analyze_dir(out)


# model-spec §8, transcribed again here (independently of recoil_uq/report/paper.py).
SPEC_FIG9 = {
    "max_clearance": 7.254,
    "time_of_max_clearance": 4.8,
    "min_clearance": 0.1172,
    "time_of_min_clearance": 9.7,
}
SPEC_TABLE2 = dict(
    zip((500, 1000, 1500, 2000, 2500, 3000), (28.0, 54.0, 79.9, 105.8, 131.6, 157.5))
)
SPEC_TABLE3 = {
    "max_clearance": (
        7.25,
        10.69,
        15.12,
        12.79,
        12.10,
        10.25,
        7.22,
        9.81,
        12.11,
        12.90,
        12.12,
        9.94,
    ),
    "time_of_max_clearance": (4.8, 13.8, 1.4, 26.4, 26.3, 26.1, 24.8, 13.3, 11.5, 9.9, 8.2, 6.5),
    "min_clearance": (
        0.12,
        1.67,
        1.67,
        -10.25,
        -9.37,
        -7.02,
        -7.93,
        -3.60,
        -2.34,
        -3.05,
        -2.37,
        -0.67,
    ),
    "time_of_min_clearance": (9.7, 7.9, 14.6, 6.9, 6.6, 5.3, 4.9, 3.3, 24.7, 22.8, 21.4, 20.3),
}
SPEC_AMPLITUDE = {
    (2.21, "max_clearance"): 6.22,
    (13.26, "max_clearance"): 18.69,
    (2.21, "min_clearance"): 1.24,
    (13.26, "min_clearance"): -10.36,
}
SPEC_STIFFNESS = {"max_clearance": 16.84, "min_clearance": -7.51}  # at K/2


def _spec_values() -> dict[str, float]:
    spec = {f"fig9.{k}": v for k, v in SPEC_FIG9.items()}
    spec.update({f"table2.depth_{d}.discharge_time": v for d, v in SPEC_TABLE2.items()})
    for output, values in SPEC_TABLE3.items():
        spec.update({f"table3.phase_{30 * k}.{output}": v for k, v in enumerate(values)})
    for (amplitude, output), value in SPEC_AMPLITUDE.items():
        spec[f"sec4.4.3.amplitude_{amplitude:g}.{output}"] = value
        # the times of Sec. 4.4.3 are in the paper's text (not in §8): peak 4.8 s, trough 9.7 s
        spec[f"sec4.4.3.amplitude_{amplitude:g}.time_of_{output}"] = (
            4.8 if output == "max_clearance" else 9.7
        )
    spec.update({f"sec4.4.5.stiffness_0.5.{k}": v for k, v in SPEC_STIFFNESS.items()})
    return spec


# --- fixtures ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def section(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("section_4_4")
    run_study(REPO / "studies" / "section_4_4.toml", out, progress=False)
    write_report(out)
    return out


@pytest.fixture(scope="module")
def small(tmp_path_factory) -> dict[str, Path]:
    dirs = {}
    for name in SMALL:
        out = tmp_path_factory.mktemp(name)
        study = REPO / "tests" / "studies" / f"{name}.toml"
        if name == "sweep_failed":
            study = out.parent / "sweep_failed.toml"
            study.write_text(SWEEP_FAILED)
        run_study(study, out, progress=False)
        if name == "sweep_failed":
            _fail_first_run(out)
        write_report(out)
        dirs[name] = out
    return dirs


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    problem = missing()
    if problem is not None:
        reason = f"NO BROWSER: the report tests in a real browser are SKIPPED: {problem}"
        warnings.warn(reason, stacklevel=2)
        pytest.skip(reason)
    with Browser.launch(tmp_path_factory.mktemp("chromium-profile")) as running:
        yield running


def _screenshot_dir(tmp_path: Path) -> Path:
    """Screenshots go to $RECOIL_UQ_SCREENSHOTS when set (to look at them), else tmp."""
    target = Path(os.environ.get("RECOIL_UQ_SCREENSHOTS", tmp_path))
    target.mkdir(parents=True, exist_ok=True)
    return target


# --- in the browser ---------------------------------------------------------------------

_DECODE_IMAGES = """Promise.all(Array.from(document.images).map(function (img) {
    return img.decode().then(function () { return img.naturalWidth; },
                             function () { return 0; });
}))"""


def _check_page(browser: Browser, path: Path, screenshot: Path) -> object:
    page = browser.open(path, offline=True)
    widths = page.evaluate(_DECODE_IMAGES)  # the promise is awaited
    assert widths and all(w > 0 for w in widths), f"{path}: images that do not decode: {widths}"
    assert page.console_errors == [], f"{path}: {page.console_errors}"
    foreign = [u for u in page.requests if not u.startswith(("file:", "data:", "about:"))]
    assert foreign == [], f"{path} asked the network for {foreign}"
    page.screenshot(screenshot)
    assert screenshot.stat().st_size > 10_000
    return page


def test_section_report_in_chromium(section, browser, tmp_path):
    shots = _screenshot_dir(tmp_path)
    page = _check_page(browser, section / REPORT_FILE, shots / "report_section_4_4.png")
    n_img = page.evaluate("document.images.length")
    assert n_img == len(re.findall(r"<img ", (section / REPORT_FILE).read_text()))
    assert n_img >= 15  # base case, 7 sweeps x 2, reproduction figures
    page.evaluate("document.getElementById('table-claims').scrollIntoView()")
    page.screenshot(shots / "report_section_4_4_claims.png")
    _check_page(browser, section / REPRODUCTION_FILE, shots / "reproduction_section_4_4.png")


def test_every_section_takes_the_arguments_render_report_passes():
    # the sea-state section once lagged behind a new argument: its report raised TypeError
    expected = ["results", "indices", "outputs", "reruns", "extra"]
    for kind, presented in KIND_REPORTS.items():
        assert list(inspect.signature(presented.section).parameters) == expected, kind


def test_every_design_kind_has_one_report_entry():
    assert list(KIND_REPORTS) == list(KINDS)


def test_operability_report_shows_the_sea_state_table(small):
    page = (small["operability_small"] / REPORT_FILE).read_text(encoding="utf-8")
    assert 'id="table-operability"' in page and "limiting Hs [m]" in page
    assert "P(unsafe) per sea state" in page


@pytest.mark.parametrize("name", SMALL)
def test_small_reports_in_chromium(small, browser, tmp_path, name):
    _check_page(
        browser, small[name] / REPORT_FILE, _screenshot_dir(tmp_path) / f"report_{name}.png"
    )


def test_tables_sort_when_a_header_is_clicked(section, browser):
    page = browser.open(section / REPORT_FILE)
    column = (
        "Array.from(document.querySelectorAll('#table-published-values tbody tr'))"
        ".map(function (r) { return Number(r.cells[4].getAttribute('data-sort')); })"
    )
    before = page.evaluate(column)
    page.evaluate("document.querySelectorAll('#table-published-values th')[4].click()")
    ascending = page.evaluate(column)
    page.evaluate("document.querySelectorAll('#table-published-values th')[4].click()")
    descending = page.evaluate(column)
    assert ascending == sorted(before) and descending == sorted(before, reverse=True)
    assert page.console_errors == []


# --- without a browser ------------------------------------------------------------------


def test_reports_are_self_contained(section, small):
    for path in [
        section / REPORT_FILE,
        section / REPRODUCTION_FILE,
        *(d / REPORT_FILE for d in small.values()),
    ]:
        html = path.read_text(encoding="utf-8")
        assert "<link" not in html and not re.search(r"<script[^>]+src=", html)
        for attribute, value in re.findall(r"\b(src|href)=\"([^\"]*)\"", html):
            assert value.startswith(("data:image/png;base64,", "#")) or value in (
                REPRODUCTION_FILE,
                REPORT_FILE,
            ), f"{path}: {attribute}={value[:60]}"
        assert "url(" not in html.split("<body>")[0].replace("url(#", "")  # no CSS imports


def test_report_shows_provenance(section):
    html = (section / REPORT_FILE).read_text(encoding="utf-8")
    results = store.load_dataset(section / "results.nc")
    assert results.attrs["study_sha256"] in html
    assert results.attrs["created"] in html
    assert f"recoil_uq (runs)</dt><dd>{results.attrs['recoil_uq_version']}" in html
    assert 'name = "section_4_4"' in unescape(html)  # the study file text
    assert "<code>dat_model</code>" in html  # solver options


def test_failed_runs_are_listed(small):
    html = (small["sweep_failed"] / REPORT_FILE).read_text(encoding="utf-8")
    results = store.load_dataset(small["sweep_failed"] / "results.nc")
    status = [str(s) for s in results["status"].values]
    failed = [s for s in status if s != "ok"]
    assert failed == [FAILED_STATUS]
    assert 'id="table-failed"' in html and failed[0] in html
    assert 'id="table-failed"' not in (small["grid_small"] / REPORT_FILE).read_text()


class _Rows(HTMLParser):
    """The rows (data-key -> cells with text and data-sort) of one table of a page."""

    def __init__(self, table_id: str):
        super().__init__()
        self.table_id, self.inside, self.rows = table_id, False, {}
        self.key = self.cell = None

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "div" and attrs.get("id") == f"table-{self.table_id}":
            self.inside = True
        elif self.inside and tag == "tr" and "data-key" in attrs:
            self.key = attrs["data-key"]
            self.rows[self.key] = []
        elif self.inside and self.key and tag == "td":
            self.cell = {"text": "", "sort": attrs.get("data-sort")}
            self.rows[self.key].append(self.cell)

    def handle_endtag(self, tag):
        if tag == "td":
            self.cell = None
        elif tag == "table" and self.inside:
            self.inside = False

    def handle_data(self, data):
        if self.cell is not None:
            self.cell["text"] += data


def _page_rows(path: Path, table_id: str) -> dict[str, list[dict]]:
    parser = _Rows(table_id)
    parser.feed(path.read_text(encoding="utf-8"))
    return parser.rows


def test_paper_module_matches_model_spec_section_8():
    spec = _spec_values()
    transcribed = {v.key: v.value for v in paper.PUBLISHED_VALUES}
    assert transcribed == spec


def _our_run(results, factor: str, value: float) -> int:
    """The run with ``factor`` = ``value`` and the rest at the base case, found here
    directly in the dataset."""
    base = base_values()
    match = np.ones(results.sizes["sample"], dtype=bool)
    for name, default in base.items():
        target = value if name == factor else default
        match &= np.abs(results[name].values - target) <= 1e-9 * max(1.0, abs(target))
    (hits,) = np.nonzero(match)
    assert hits.size >= 1, (factor, value)
    return int(hits[0])


def test_reproduction_page_numbers(section):
    rows = _page_rows(section / REPRODUCTION_FILE, "published-values")
    spec = _spec_values()
    assert set(rows) == set(spec)
    results = store.load_dataset(section / "results.nc")
    values = {v.key: v for v in paper.PUBLISHED_VALUES}
    for key, cells in rows.items():
        source, quantity, run, paper_cell, ours_cell, difference, tolerance, verdict, _ = cells
        # the paper's column: the value of model-spec §8, as printed
        assert float(paper_cell["sort"]) == spec[key]
        assert float(paper_cell["text"].split()[0]) == spec[key]
        # ours: the stored dataset, for the run of the published number
        value = values[key]
        ours = float(
            results[value.output].values[_our_run(results, value.factor, value.factor_value)]
        )
        assert float(ours_cell["sort"]) == ours
        shown = float(ours_cell["text"].split()[0])
        assert shown == pytest.approx(ours, rel=1e-3, abs=1e-3)
        assert float(difference["sort"]) == pytest.approx(ours - spec[key], abs=1e-12)
        allowed = float(tolerance["sort"])
        expected = "reproduced" if abs(ours - spec[key]) <= allowed else "not reproduced"
        assert verdict["text"] == expected, key
    # the known non-reproductions (docs/model.md §§4-5)
    assert rows["table2.depth_3000.discharge_time"][7]["text"] == "not reproduced"
    assert float(rows["table2.depth_3000.discharge_time"][4]["sort"]) == pytest.approx(
        1104.6, abs=1
    )
    assert rows["fig9.min_clearance"][7]["text"] == "not reproduced"
    assert float(rows["fig9.min_clearance"][4]["sort"]) == pytest.approx(-5.863, abs=0.01)
    assert "modal solution" in rows["fig9.max_clearance"][8]["text"]


def test_reproduction_claims_follow_their_rules(section):
    """The verdicts on the page are those of the rules, and a few rules recomputed here."""
    rows = _page_rows(section / REPRODUCTION_FILE, "claims")
    results = store.load_dataset(section / "results.nc")
    table = evaluate_claims(results)
    assert set(rows) == set(table["key"]) == {c.key for c in paper.CLAIMS}
    for row in table.itertuples():
        assert rows[row.key][4]["text"] == row.verdict
        assert row.verdict in ("reproduced", "not reproduced")  # every run is in the study

    def sweep(factor, output, values):
        return np.array([results[output].values[_our_run(results, factor, v)] for v in values])

    phases = np.arange(0.0, 360.0, 30.0)
    favourable = phases[np.argmax(sweep("phase_deg", "min_clearance", phases))]
    assert (rows["sec4.4.1.favourable"][4]["text"] == "reproduced") == (favourable == 60.0)
    amplitude = sweep("heave_amplitude", "max_clearance", (2.21, 4.42, 8.84, 13.26))
    assert (rows["sec4.4.3.max_grows"][4]["text"] == "reproduced") == bool(
        np.all(np.diff(amplitude) > 0)
    )
    frequencies = np.pi / np.array([20, 10, 5, 4, 3, 2])
    best = np.argmax(sweep("heave_frequency", "min_clearance", frequencies))
    assert (rows["sec4.4.4.optimal"][4]["text"] == "reproduced") == (0 < best < 5)
    wall = sweep("riser_wall_thickness", "max_clearance", (0.01905, 0.0254, 0.03175))
    assert (rows["sec4.4.6.wall"][4]["text"] == "reproduced") == bool(np.all(np.diff(wall) < 0))
    for key in ("sec4.4.1.favourable", "sec4.4.4.optimal"):  # not reproduced: a reason
        if rows[key][4]["text"] == "not reproduced":
            assert "→" in rows[key][5]["text"]


def test_report_command(section, tmp_path, capsys):
    copy = tmp_path / "copy"
    shutil.copytree(section, copy)
    (copy / REPORT_FILE).unlink()
    assert main(["report", str(copy)]) == 0
    assert (copy / REPORT_FILE).is_file() and (copy / REPRODUCTION_FILE).is_file()
    assert "report" in capsys.readouterr().out
    assert main(["report", str(tmp_path / "missing")]) == 2
    assert "results.nc: no results file" in capsys.readouterr().err
    with pytest.raises(ReportError):
        write_report(tmp_path / "missing")


def test_no_reproduction_page_for_other_studies(small):
    for name in ("morris_small", "sobol_small", "uncertainty_small"):
        assert not (small[name] / REPRODUCTION_FILE).exists()
        assert 'id="reproduction"' not in (small[name] / REPORT_FILE).read_text()


# --- what the report says first (issue 20, defect 8) ------------------------------------


def test_the_main_report_leads_with_findings_and_its_first_figures(section):
    html = (section / REPORT_FILE).read_text(encoding="utf-8")
    summary = html.index('<section id="summary">')
    lead = re.search(r'<div class="lead" id="lead">(.*?)</div>', html, re.S)
    assert lead and lead.start() < html.index('<div class="callout formulation"')
    sentences = [unescape(s) for s in re.findall(r'<p class="finding">(.*?)</p>', lead.group(1))]
    assert 2 <= len(sentences) <= 3 and all("nan" not in s for s in sentences), sentences
    assert sentences[0].startswith("In the base case") and "clearance" in sentences[0]
    assert "Of the 7 sweeps, the minimum clearance moves most with the" in sentences[1]
    results = store.load_dataset(section / "results.nc")
    collide, n = int(results["collision"].values.sum()), results.sizes["sample"]
    assert collide == n  # the paper's model with its mud forces: every run collides
    assert sentences[-1].startswith(f"Every one of the {n} runs collides: "), sentences[-1]
    # the first figures follow the sentences, before the reproduction and its tables
    first_image = html.index("<img ", summary)
    details = html.index('<details id="reproduction-details">')
    assert lead.end() < first_image < details
    assert html.index('id="figure-base-case"') < details
    assert html.index('id="figure-lead-sweep-') < details  # the sweep that moves it most
    assert details < html.index('id="table-published-values"') < html.index("</details>", details)
    headline = unescape(re.search(r'id="reproduction-headline">(.*?)</p>', html).group(1))
    assert re.match(r"\d+ of 68 published numbers and \d+ of 28 qualitative claims", headline)
    assert "published numbers reproduced" not in html  # no scorecard among the cards
    # the page of its own keeps the tables open
    page = (section / REPRODUCTION_FILE).read_text(encoding="utf-8")
    assert 'id="table-published-values"' in page and "<details id=" not in page


@pytest.mark.parametrize("name", SMALL)
def test_every_report_leads_with_what_its_runs_did(small, name):
    html = (small[name] / REPORT_FILE).read_text(encoding="utf-8")
    lead = re.search(r'<div class="lead" id="lead">(.*?)</div>', html, re.S)
    assert lead, name
    text = unescape(lead.group(1))
    assert re.search(r"collide|acceptance check|could not be solved", text), text
