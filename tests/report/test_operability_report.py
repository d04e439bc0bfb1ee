"""The operability figure and the sea-state table of the report (seastate-spec §7.1), from a
synthetic sea_state_grid analysis (no model runs)."""

import numpy as np
import xarray as xr

import recoil_uq
from recoil_uq.report.sections import KIND_REPORTS
from recoil_uq.study.analysis import sea_state_statistics
from recoil_uq.study.designs import sea_state_grid_design


def _indices():
    design = sea_state_grid_design([1.0, 2.0, 6.0], [5.0, 10.0], realisations=40, seed=1)
    labels = design.labels
    unsafe = labels.realisation.to_numpy() < 10 * labels.height_index.to_numpy()  # 0, 10, 20 of 40
    n = len(design)
    results = xr.Dataset(
        {
            "min_clearance": ("sample", np.where(unsafe, -1.0, 1.0)),
            "collision": ("sample", unsafe),
            "status": ("sample", np.full(n, "ok")),
        },
        coords={"sample": np.arange(n)},
    )
    ds = sea_state_statistics(design, results, ["min_clearance"], unsafe_probability_limit=0.1)
    return ds.assign_attrs(
        solver_options='{"rao": "generic_drillship_beam", "duration": 90.0}'
    ), results


def test_plot_operability_marks_cells_and_the_limiting_height():
    ds, _ = _indices()
    ax = recoil_uq.plot_operability(ds)
    texts = [t.get_text() for t in ax.texts]
    assert "0.00\n[0.00, 0.09]" in texts and "0.25\n[0.14, 0.40]" in texts  # 10/40, Wilson
    assert len(texts) == 5  # (6 m, 5 s) is too steep: hatched, no text
    assert "generic_drillship_beam" in ax.get_title() and "90 s" in ax.get_title()
    np.testing.assert_array_equal(ds.limiting_significant_wave_height, [1.0, 1.0])


def test_sea_state_table_has_a_row_per_height_and_the_limiting_row():
    ds, results = _indices()
    section = KIND_REPORTS["sea_state_grid"].section
    figures, tables = section(results, ds, ["min_clearance"], None, {})
    table = tables[0]
    assert table.columns == ("Hs [m]", "Tp 5 s", "Tp 10 s")
    assert [row[0].text for row in table.rows] == ["1", "2", "6", "limiting Hs [m]"]
    assert table.rows[2][1].text == "not run (too steep)"
    assert table.rows[0][1].cls == "ok" and table.rows[1][1].cls == "bad"
    assert figures[0][1][0].error == ""
