"""The report of a recoil-settings study (tests/studies/settings_small.toml, 48 runs
of the engineering model): one table row per condition that says the recommended setting,
its margins and what limits it (or why none is feasible), as settings.nc has them, and one
settings-plane figure per condition."""

from __future__ import annotations

import re
from html import unescape
from pathlib import Path

import numpy as np
import pytest

from recoil_uq.report.figures import plot_settings_plane
from recoil_uq.report.html import write_report
from recoil_uq.report.settings import limit_text
from recoil_uq.study.pipeline import run_study

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("settings_small")
    result = run_study(REPO / "tests" / "studies" / "settings_small.toml", out, progress=False)
    return result.indices, write_report(out).read_text()


def _rows(html: str, table_id: str) -> list[list[str]]:
    body = html[html.index(f'id="table-{table_id}"') :]
    body = body[: body.index("</table>")]
    rows = re.findall(r"<tr[^>]*>(.*?)</tr>", body, re.S)
    return [
        [
            unescape(re.sub(r"<[^>]+>", "", cell)).strip()
            for cell in re.findall(r"<td[^>]*>(.*?)</td>", row, re.S)
        ]
        for row in rows
        if "<td" in row
    ]


def test_one_row_per_condition_with_the_recommendation(report):
    ds, html = report
    rows = _rows(html, "recommended-settings")
    assert len(rows) == ds.sizes["condition"] == 2
    for c, row in enumerate(rows):
        assert row[0] == f"{float(ds['water_depth'][c]):g}"
        assert limit_text(ds, c) in row
        assert row[1] == f"{int(ds['n_feasible'][c])} of 6"
        if int(ds["recommended_setting"][c]) >= 0:
            assert row[2] == f"{float(ds['recommended_top_tension_ratio'][c]):g}"
    assert len(_rows(html, "all-settings")) == 12
    # the phases 0..270 deg at the base case are Section 4.4 runs, but of the force balance:
    # the report offers no reproduction of the paper's numbers
    assert "published numbers" not in html and "reproduction" not in html.lower()


def test_a_settings_plane_per_condition_without_errors(report):
    ds, html = report
    assert html.count('id="figure-settings-plane-') == 2
    figures = html[html.index('id="figure-settings-plane-0"') : html.index('id="tables"')]
    assert figures.count("data:image/png;base64,") == 2 and "Error:" not in figures
    ax = plot_settings_plane(ds, 0)
    assert ax.get_xlabel().startswith("Tension setting")
    n_cells = ax.collections[0].get_array().size
    assert n_cells == 6
    feasible = np.asarray(ds["feasible"].values[0])
    assert f"feasible ({int(feasible.sum())} of 6)" in [
        t.get_text() for t in ax.get_legend().get_texts()
    ]


def test_the_note_reads_the_meanings_of_the_results_criteria():
    from recoil_uq.model.metrics import ACCEPTANCE_CHECKS, RIG_CHECKS
    from recoil_uq.report.settings import checks_text

    rig = checks_text(["clearance", "top_out"], "rig")
    assert RIG_CHECKS["clearance"].meaning in rig and RIG_CHECKS["top_out"].meaning in rig
    old = checks_text(["clearance", "top_out"], "")  # results older than the choice: E8's
    assert ACCEPTANCE_CHECKS["clearance"].meaning in old and "top_out" not in old
    assert RIG_CHECKS["clearance"].meaning != ACCEPTANCE_CHECKS["clearance"].meaning
