"""The convergence and regional-sensitivity parts of reports: the figures
(plot_sobol_convergence, plot_rsa_cdfs) and the report's sentences, on Ishigami stand-in
studies (evaluators.ishigami_simulate, no solver)."""

from __future__ import annotations

import functools
import re
from html import unescape

import evaluators
import numpy as np
import pytest
from matplotlib.axes import Axes

from recoil_uq.errors import ReportError
from recoil_uq.report.figures import plot_rsa_cdfs, plot_sobol_convergence
from recoil_uq.report.html import write_report
from recoil_uq.study import pipeline
from recoil_uq.study.pipeline import run_study

RANGES = {"phase_deg": (0.0, 360.0), "water_depth": (1000.0, 3000.0), "heave_amplitude": (3.0, 9.0)}
FACTORS = """
[factors]
phase_deg = {{ {a}low = 0, high = 360 }}
water_depth = {{ {a}low = 1000, high = 3000 }}
heave_amplitude = {{ {a}low = 3, high = 9 }}
"""
SOBOL = """\
[study]
name = "ishigami-sobol"
seed = 5
chunk_size = 1024
outputs = ["max_clearance"]

[design]
kind = "sobol"
n = 64
stop = { ci_width = 0.3, max_n = 1024 }
""" + FACTORS.format(a="")
LHS = (
    """\
[study]
name = "ishigami-lhs"
seed = 17
outputs = ["max_clearance"]

[design]
kind = "latin_hypercube"
n = 400
"""
    + FACTORS.format(a='distribution = "uniform", ')
    + """
[analysis]
rsa = true
rsa_output = "max_clearance"
rsa_threshold = 8.0
rsa_unsafe = "above"
delta = true
delta_resamples = 3
"""
)


@pytest.fixture(scope="module")
def studies(tmp_path_factory):
    root = tmp_path_factory.mktemp("trust")
    patch = pytest.MonkeyPatch()
    patch.setattr(
        pipeline, "simulate", functools.partial(evaluators.ishigami_simulate, ranges=RANGES)
    )
    results = {}
    try:
        for name, text in (("sobol", SOBOL), ("lhs", LHS)):
            (root / f"{name}.toml").write_text(text)
            results[name] = run_study(root / f"{name}.toml", root / name, progress=False)
    finally:
        patch.undo()
    return results


def test_convergence_figure_draws_every_index_with_its_band(studies):
    convergence = studies["sobol"].convergence
    ax = plot_sobol_convergence(convergence, "max_clearance")
    assert isinstance(ax, Axes)
    n = convergence["n_base"].values
    assert len(ax.lines) == 2 * 3 + 1  # S1 and ST of 3 factors, and the zero line
    st = convergence["ST"].sel(output="max_clearance", factor="phase_deg").values
    assert any(
        np.array_equal(line.get_xdata(), n) and np.array_equal(line.get_ydata(), st)
        for line in ax.lines
    )
    assert len(ax.collections) == 6  # one interval band per line
    assert ax.get_xscale() == "log"
    assert "stopped: every interval ≤ 0.3" in ax.get_title()
    with pytest.raises(ReportError, match="output 'min_clearance' was not analysed"):
        plot_sobol_convergence(convergence, "min_clearance")


def test_rsa_figure_draws_the_stored_cdfs(studies):
    regional = studies["lhs"].regional
    ax = plot_rsa_cdfs(regional, "water_depth")
    safe, unsafe = ax.lines
    np.testing.assert_array_equal(
        safe.get_ydata(), regional["ecdf_safe"].sel(factor="water_depth").values
    )
    np.testing.assert_array_equal(
        unsafe.get_ydata(), regional["ecdf_unsafe"].sel(factor="water_depth").values
    )
    assert "max_clearance > 8 m" in unsafe.get_label()
    assert "Smirnov distance" in ax.get_title()
    with pytest.raises(ReportError, match="factor 'x9' is not in the regional analysis"):
        plot_rsa_cdfs(regional, "x9")
    with pytest.raises(ReportError, match="no 'ecdf_value'"):
        plot_rsa_cdfs(studies["lhs"].indices, "water_depth")


def _text(html: str) -> str:
    return unescape(re.sub(r"<[^>]+>", "", html))


def test_sobol_report_says_where_it_stopped_and_whether_the_ranking_is_settled(studies):
    result = studies["sobol"]
    html = write_report(result.out_dir).read_text()
    n = result.indices.attrs["n_base_samples"]
    share = float(result.convergence["top_order_probability"].isel(n_base=-1).item())
    findings = [_text(f) for f in re.findall(r'<p class="finding">(.*?)</p>', html)]
    assert findings[0] == f"The study {result.indices.attrs['stop_message']}."
    verdict = "settled" if share >= 0.95 else "not settled yet"
    assert findings[1].startswith(
        "Max clearance: the top-3 order by ST (heave phase at disconnection > "
    )
    assert (
        f"holds in {100 * share:.0f} % of the 100 bootstrap resamples at N = {n}: {verdict}"
    ) in findings[1]
    assert 'id="figure-sobol-convergence-max_clearance"' in html
    assert 'class="figure-error"' not in html


def test_uncertainty_report_has_the_rsa_figures_and_the_delta_table(studies):
    html = write_report(studies["lhs"].out_dir).read_text()
    for factor in RANGES:
        assert f'id="figure-rsa-{factor}"' in html
    assert 'id="table-rsa"' in html and 'id="table-delta"' in html
    assert 'class="figure-error"' not in html
