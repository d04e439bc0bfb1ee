"""A grid whose heave list carries the bound of seastate-spec Eq. 7.2, run, analysed and
reported: the skipped cells on the full grid of ``indices.nc``, hatched in the figures and
listed in the report's summary (tests/studies/bounded_grid_small.toml, 10 runs)."""

import math
from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from recoil_uq.report.figures.envelope import plot_envelope, plot_failing_check
from recoil_uq.report.html import write_report
from recoil_uq.study import pipeline
from recoil_uq.study.analysis import SKIPPED_STATUS
from recoil_uq.study.rerun import grid_from_results

STUDY = Path(__file__).resolve().parents[1] / "studies" / "bounded_grid_small.toml"
PI = math.pi


def test_bounded_grid_runs_and_lays_out_the_skipped_cells(tmp_path: Path):
    result = pipeline.run_study(STUDY, tmp_path / "out", progress=False)
    assert result.results.sizes["sample"] == 10
    indices = xr.open_dataset(tmp_path / "out" / "indices.nc")
    assert indices.attrs["n_skipped"] == 2 and "Eq. 7.2" in indices.attrs["heave_bound"]
    cells = indices.sel(heave_frequency=PI / 4, heave_amplitude=[5.0, 7.0])
    assert (cells["status"].values == SKIPPED_STATUS).all()
    assert (cells["sample_index"].values == -1).all()
    assert np.isnan(cells["min_clearance"].values).all()
    assert not cells["safe"].values.any() and (cells["failed_checks"].values == "").all()
    # every run sits in its own cell
    run = indices["sample_index"].values
    assert sorted(run[run >= 0].tolist()) == list(range(10))
    for i in range(10):
        a, w = (
            float(result.results[name].values[i]) for name in ("heave_amplitude", "heave_frequency")
        )
        cell = indices.sel(heave_amplitude=a, heave_frequency=w)
        assert int(cell["sample_index"]) == i
        assert float(cell["min_clearance"]) == float(result.results["min_clearance"].values[i])
    # the flat results laid out again give the same grid, skipped cells included
    again = grid_from_results(result.results, ("heave_amplitude", "heave_frequency"))
    for name in ("status", "failed_checks", "safe", "collision", "min_clearance"):
        np.testing.assert_array_equal(again[name].values, indices[name].values, err_msg=name)
    # figures hatch the two cells and mark no failed run
    for plot, grid in (
        (plot_envelope, indices),
        (plot_failing_check, indices),
        (plot_failing_check, again),
    ):
        ax = Figure().add_subplot()
        plot(grid, ax=ax, x="heave_frequency")
        hatched = [p for p in ax.patches if isinstance(p, Rectangle) and p.get_hatch()]
        assert len(hatched) == 2
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        assert any("not run (2)" in t for t in labels)
        assert not any("failed run" in t for t in labels)
    page = write_report(tmp_path / "out").read_text()
    assert "2 points of the design lie outside the physically bounded heave" in page
