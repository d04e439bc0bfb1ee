"""Reports of force-balance studies (issue 10 item 5; model-spec-engineering E8): the
formulation statement with the limits the runs used, P(unsafe) and P(fail) per check, and the
grid cells coloured by their first failing check (:func:`plot_failing_check`). Tiny studies
of tests/studies (8 and 12 runs, a few seconds each)."""

import re
from html import unescape
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from recoil_uq.model.metrics import CHECKS
from recoil_uq.report.figures import figure_to_png_bytes, plot_failing_check
from recoil_uq.report.figures.envelope import CHECK_COLOURS
from recoil_uq.report.html import REPORT_FILE, ReportError, write_report
from recoil_uq.study import store
from recoil_uq.study.pipeline import run_study
from recoil_uq.study.rerun import grid_from_results

STUDIES = Path(__file__).resolve().parents[1] / "studies"


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    dirs = {}
    for name in ("engineering_grid_small", "engineering_uncertainty_small", "grid_small"):
        out = tmp_path_factory.mktemp(name)
        run_study(STUDIES / f"{name}.toml", out, progress=False)
        write_report(out)
        dirs[name] = out
    return dirs


def _text(path: Path) -> str:
    page = path.read_text()
    page = re.sub(r"<style.*?</style>|<script.*?</script>", "", page, flags=re.S)
    return re.sub(r"\s+", " ", unescape(re.sub(r"<[^>]+>", " ", page)))


def _table_rows(page: str, table_id: str) -> dict[str, list[str]]:
    """The cells of each row of table ``table_id`` by the row's data-key."""
    block = page.split(f'id="table-{table_id}"', 1)[1].split("</table>", 1)[0]
    rows = {}
    for key, body in re.findall(r'<tr data-key="([^"]*)">(.*?)</tr>', block, flags=re.S):
        rows[key] = [
            unescape(re.sub(r"<[^>]+>", "", c)).strip()
            for c in re.findall(r"<td[^>]*>(.*?)</td>", body, flags=re.S)
        ]
    return rows


def test_force_balance_statement_lists_the_limits_used(runs):
    out = runs["engineering_grid_small"]
    page = (out / REPORT_FILE).read_text()
    results = store.load_dataset(out / "results.nc")
    summary = page.split('id="summary"', 1)[1].split("</section>", 1)[0]
    assert 'data-formulation="force_balance"' in summary
    assert "Formulation: force balance" in _text(out / REPORT_FILE)
    rows = _table_rows(page, "limits")
    assert list(rows) == list(CHECKS)
    # spec E8 defaults: clearance margin 1.0 m, stroke limits (-8, +8) m, velocity 5.0 m/s
    assert rows["clearance"][3] == "1 m" and float(results["limit_clearance"][0]) == 1.0
    assert rows["stroke_up"][3] == "8 m" and rows["stroke_down"][3] == "-8 m"
    assert rows["lmrp_velocity"][3] == "5 m/s"
    limit = float(results["limit_max_tension"][0]) / 1e3
    assert rows["max_tension"][3] == f"{limit:.5g} kN"
    for check in CHECKS:
        failing = int((~results[f"pass_{check}"].values.astype(bool)).sum())
        assert rows[check][4] == str(failing)


def test_paper_statement_calls_collision_an_artefact(runs):
    page = (runs["grid_small"] / REPORT_FILE).read_text()
    assert 'data-formulation="wang_gao_2019"' in page
    text = _text(runs["grid_small"] / REPORT_FILE)
    assert "is an artefact of the formulation, not a finding" in text
    assert 'id="table-limits"' not in page and 'id="table-acceptance"' not in page
    assert 'id="figure-failing-check' not in page


def test_uncertainty_report_has_the_acceptance_probabilities(runs):
    out = runs["engineering_uncertainty_small"]
    indices = store.load_dataset(out / "indices.nc")
    rows = _table_rows((out / REPORT_FILE).read_text(), "acceptance")
    assert list(rows) == ["unsafe", *CHECKS]
    assert rows["unsafe"][1] == str(int(indices.n_unsafe))
    # the table prints 4 significant digits
    assert float(rows["unsafe"][3]) == pytest.approx(float(indices.unsafe_probability), rel=5e-4)
    for check in CHECKS:
        part = indices.sel(check=check)
        assert rows[check][1] == str(int(part.n_fail))
        for column, name in (
            (3, "fail_probability"),
            (4, "fail_probability_low"),
            (5, "fail_probability_high"),
        ):
            assert float(rows[check][column]) == pytest.approx(float(part[name]), rel=5e-4)


def test_grid_report_has_the_failing_check_figure(runs):
    page = (runs["engineering_grid_small"] / REPORT_FILE).read_text()
    figure = page.split('id="figure-failing-check"', 1)[1].split("</figure>", 1)[0]
    assert "data:image/png;base64," in figure and "could not be drawn" not in figure


def test_plot_failing_check_colours_the_first_failing_check(runs, tmp_path):
    out = runs["engineering_grid_small"]
    indices = store.load_dataset(out / "indices.nc")
    grid = grid_from_results(
        store.load_dataset(out / "results.nc"), ("top_tension_ratio", "heave_amplitude")
    )
    categories = list(CHECK_COLOURS)
    for source in (indices, grid):
        ax = plot_failing_check(source, x="top_tension_ratio", y="heave_amplitude")
        names = (
            source["failed_checks"]
            .transpose("heave_amplitude", "top_tension_ratio")
            .values.astype(str)
        )
        expected = [
            [categories.index(n.split(",")[0] if n else "safe") for n in row] for row in names
        ]
        np.testing.assert_array_equal(ax.collections[0].get_array().reshape(2, 4), expected)
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        counts = {c: int(np.sum(np.asarray(expected) == j)) for j, c in enumerate(categories)}
        assert labels == [
            f"{c.replace('_', ' ')} ({n})" for c, n in counts.items() if n or c == "safe"
        ]
        assert ax.get_xlabel().endswith("[–]") and ax.get_ylabel() == "Heave amplitude [m]"
        assert len(figure_to_png_bytes(ax)) > 10_000


def test_plot_failing_check_synthetic_and_errors():
    """Two by two cells: safe, clearance, "stroke_up,lmrp_velocity" and a failed run."""
    grid = xr.Dataset(
        {
            "failed_checks": (
                ("a", "b"),
                np.array([["", "clearance"], ["stroke_up,lmrp_velocity", ""]], dtype=object),
            ),
            "status": (("a", "b"), np.array([["ok", "ok"], ["ok", "invalid input: x"]])),
        },
        coords={"a": [1.0, 2.0], "b": [10.0, 20.0]},
    )
    ax = plot_failing_check(grid)
    categories = list(CHECK_COLOURS)
    shown = ax.collections[0].get_array().reshape(2, 2)  # (b, a)
    assert shown[0, 0] == categories.index("safe")
    assert shown[1, 0] == categories.index("clearance")
    assert shown[0, 1] == categories.index("stroke_up")
    assert bool(np.ma.getmaskarray(shown)[1, 1])  # the failed run is blank
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["safe (1)", "clearance (1)", "stroke up (1)", "failed run (1)"]
    with pytest.raises(ReportError, match="failed_checks"):
        plot_failing_check(grid.drop_vars("failed_checks"))
    with pytest.raises(ReportError, match="exactly two grid factors"):
        plot_failing_check(grid.isel(a=0))
