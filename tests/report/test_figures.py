"""Figures (recoil_uq.report.figures) and their data (recoil_uq.study.rerun) on real, small
datasets.

Every plot function is drawn from what the engine really produces: short ``simulate`` runs
and the tiny studies of ``tests/studies`` run through ``recoil_uq.study.pipeline.run_study``
into a temporary directory and read back from its ``results.nc`` / ``indices.nc``. Each
figure is written to PNG and checked not to be blank; axis labels must carry the units.
"""

import io
import json
import subprocess
import sys
from html import unescape
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from matplotlib import image as mpimg
from matplotlib._pylab_helpers import Gcf
from matplotlib.axes import Axes
from matplotlib.figure import Figure

import recoil_uq
from recoil_uq.model.dat_curves import dat_curves
from recoil_uq.report import figures
from recoil_uq.report.figures import envelope
from recoil_uq.report.figures.common import new_axes, set_title
from recoil_uq.report.html import write_report
from recoil_uq.report.sections import factor_summary
from recoil_uq.study import rerun as curves
from recoil_uq.study import store
from recoil_uq.study.analysis import sweep_tables
from recoil_uq.study.pipeline import CONVERGENCE_FILE, INDICES_FILE, RESULTS_FILE, run_study

STUDIES = Path(__file__).resolve().parents[1] / "studies"
PACKAGE = Path(recoil_uq.__file__).parent


# --------------------------------------------------------------------------------------------
# fixtures: real data


@pytest.fixture(scope="module")
def base_case():
    """The base case (phase 0) with its time series, 10 s."""
    return recoil_uq.simulate({"phase_deg": [0.0]}, duration=10.0, keep_time_series=True)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """Run a study of tests/studies once per module; return (results, indices) read back
    (the output folder of each is ``run_dir.outs[name]``)."""
    done = {}

    def run(name):
        if name not in done:
            out = tmp_path_factory.mktemp(name)
            run_study(STUDIES / f"{name}.toml", out, progress=False)
            run.outs[name] = out
            done[name] = (
                store.load_dataset(out / RESULTS_FILE),
                store.load_dataset(out / INDICES_FILE),
            )
        return done[name]

    run.outs = {}
    return run


def assert_titles_inside(fig: Figure) -> None:
    """Laid out and drawn, every title of ``fig`` (and its suptitle) lies inside the figure:
    none is clipped at an edge of the image."""
    fig.draw_without_rendering()  # the layout engine runs, the text is measured
    titles = [ax.title for ax in fig.get_axes()] + [fig._suptitle]
    for title in (t for t in titles if t is not None and t.get_text()):
        box, frame = title.get_window_extent(), fig.bbox
        assert (
            box.x0 >= frame.x0 - 0.5
            and box.x1 <= frame.x1 + 0.5
            and box.y0 >= frame.y0 - 0.5
            and box.y1 <= frame.y1 + 0.5
        ), f"title {title.get_text()!r} at {box.bounds} outside the figure {frame.bounds}"


def check_png(obj, path: Path) -> np.ndarray:
    """Write ``obj`` (Axes or Figure) as PNG; assert the image is not blank and that no
    title is clipped; return the image."""
    assert_titles_inside(obj.figure if isinstance(obj, Axes) else obj)
    data = figures.figure_to_png_bytes(obj)
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    store.save_bytes(data, path)
    assert path.stat().st_size > 10_000
    image = mpimg.imread(path)[..., :3]
    assert image.std() > 0.05
    assert np.mean(np.any(image < 0.8, axis=-1)) > 0.01  # more than a frame is drawn
    return image


def lines_with_marker(ax: Axes, marker: str):
    return [line for line in ax.get_lines() if line.get_marker() == marker]


# --------------------------------------------------------------------------------------------
# one run: Figs. 9 and 7


def test_clearance_history_marks_the_solver_extremes(base_case, tmp_path):
    ax = figures.plot_clearance_history(base_case)
    assert isinstance(ax, Axes) and isinstance(ax.figure, Figure)
    assert ax.get_xlabel().endswith("[s]") and ax.get_ylabel().endswith("[m]")
    assert "clearance" in ax.get_ylabel().lower()
    case = base_case.isel(sample=0)
    (curve,) = [line for line in ax.get_lines() if line.get_label() == "clearance"]
    np.testing.assert_array_equal(curve.get_ydata(), case["clearance"].values)
    for kind, marker in (("max", "^"), ("min", "v")):
        (point,) = lines_with_marker(ax, marker)
        assert point.get_xdata()[0] == float(case[f"time_of_{kind}_clearance"])
        assert point.get_ydata()[0] == float(case[f"{kind}_clearance"])
        value = f"{float(case[f'{kind}_clearance']):.3f} m"
        assert any(value in text.get_text() for text in ax.texts)
    check_png(ax, tmp_path / "fig09.png")


def test_long_titles_wrap_inside_the_figure(base_case, tmp_path):
    """The base case's title (every factor of the run) and any longer one break into lines
    within the axes' width; laid out, drawn and saved, no title is cut at the edges."""
    ax = figures.plot_clearance_history(base_case)
    title = ax.get_title()
    assert "\n" in title and title.startswith("phase 0 deg, depth 3000 m")
    assert "orifice 3 in" in title  # the whole factor list, every part of it drawn
    assert_titles_inside(ax.figure)
    fig = figures.figure_mud_discharge(base_case)
    assert "\n" in fig._suptitle.get_text()
    assert_titles_inside(fig)

    for figsize, fontsize, repeat in ((figures.FIGSIZE, 9, 6), ((4.5, 3.5), 10, 3)):
        ax = new_axes(None, figsize=figsize)
        ax.plot([0, 1], [0, 1])
        text = "A title far longer than any figure of ours would carry, " * repeat
        set_title(ax, text.strip(), fontsize=fontsize)
        lines = ax.get_title().split("\n")
        assert len(lines) > 2 and " ".join(lines) == text.strip()  # only spaces replaced
        assert_titles_inside(ax.figure)
        assert ax.get_window_extent().height > 20  # the layout kept room for the plot
        # nothing drawn reaches past the figure's edges (the saved image, cropped to what
        # is drawn, shows all of it anyway)
        drawn, frame = ax.figure.get_tightbbox(), ax.figure.bbox_inches
        assert drawn.x0 >= frame.x0 and drawn.x1 <= frame.x1, drawn
        assert drawn.y0 >= frame.y0 and drawn.y1 <= frame.y1, drawn
        image = mpimg.imread(io.BytesIO(figures.figure_to_png_bytes(ax)))
        assert image.shape[0] > 100 and image.shape[1] > 100


def test_clearance_history_needs_time_series_and_one_sample(tmp_path):
    no_series = recoil_uq.simulate({"phase_deg": [0.0]}, duration=2.0)
    with pytest.raises(ValueError, match="keep_time_series"):
        figures.plot_clearance_history(no_series)
    two = recoil_uq.simulate({"phase_deg": [0.0, 90.0]}, duration=4.0, keep_time_series=True)
    with pytest.raises(ValueError, match="sample="):
        figures.plot_clearance_history(two)
    ax = figures.plot_clearance_history(two, sample=1)
    np.testing.assert_array_equal(
        ax.get_lines()[0].get_ydata(), two["clearance"].isel(sample=1).values
    )
    assert "phase 90 deg" in ax.get_title()


def test_clearance_history_draws_on_a_given_axes(base_case):
    fig = Figure()
    left, right = fig.subplots(1, 2)
    assert figures.plot_clearance_history(base_case, ax=right) is right
    assert not left.get_lines()


def test_mud_discharge_figure_shows_forces_in_kilonewtons(base_case, tmp_path):
    fig = figures.figure_mud_discharge(base_case)
    axes = fig.get_axes()
    assert len(axes) == 3
    labels = [" ".join(ax.get_ylabel().split()) for ax in axes]
    assert labels[0].startswith("Mud column velocity") and labels[0].endswith("[m/s]")
    assert labels[1].startswith("Mud column length") and labels[1].endswith("[m]")
    assert labels[2].endswith("[kN]")  # wall friction ~ 1e5 N over 10 s
    assert axes[-1].get_xlabel().endswith("[s]")
    friction = base_case["wall_friction"].isel(sample=0).values
    np.testing.assert_allclose(axes[2].get_lines()[0].get_ydata(), friction * 1e-3)
    check_png(fig, tmp_path / "fig07.png")


def test_time_series_rejects_unknown_series(base_case):
    with pytest.raises(ValueError, match="no 'nonsense'"):
        figures.plot_time_series(base_case, "nonsense")
    ax = figures.plot_time_series(base_case, "piston_displacement")
    assert ax.get_ylabel() == "Tensioner piston displacement xp [m]"


# --------------------------------------------------------------------------------------------
# DAT: Figs. 5 and 6


def test_dat_curves_values():
    dat = dat_curves()
    xp = dat["piston_displacement"].values
    # model-spec §3: F_DAT(0) ≈ 6.81 MN; Kt ≈ 449 kN/m at xp = −Sp = −4.42 m
    assert float(dat["static_tension"]) == pytest.approx(6.81e6, rel=2e-3)
    assert float(dat["linear_stiffness"]) == pytest.approx(449e3, rel=2e-3)
    assert xp[0] == -4.42 and xp[-1] == 4.42
    assert float(dat["dat_stiffness"][0]) == pytest.approx(float(dat["linear_stiffness"]))
    assert np.all(np.diff(dat["dat_force"].values) < 0)  # force falls with xp
    assert np.all(np.diff(dat["dat_stiffness"].values, 2) > 0)  # stiffness convex
    for name in ("dat_force", "dat_stiffness", "static_tension", "linear_stiffness"):
        assert dat[name].attrs["units"] and dat[name].attrs["long_name"]
    beyond = dat_curves(piston_displacement=[0.0, 20.0])  # rear end stroked out
    assert np.isnan(beyond["dat_force"].values[1])
    with pytest.raises(ValueError, match="1-D"):
        dat_curves(piston_displacement=[1.0])


def test_dat_figures_label_units(tmp_path):
    dat = dat_curves()
    fig = figures.figure_dat_curves(dat)
    force_ax, stiffness_ax = fig.get_axes()
    assert force_ax.get_ylabel().endswith("[MN]")
    assert stiffness_ax.get_ylabel().endswith("[kN/m]")
    assert force_ax.get_xlabel().endswith("[m]")
    np.testing.assert_allclose(force_ax.get_lines()[0].get_ydata(), dat["dat_force"] * 1e-6)
    kt = [line for line in stiffness_ax.get_lines() if line.get_linestyle() == "--"]
    assert kt[0].get_ydata()[0] == pytest.approx(float(dat["linear_stiffness"]) * 1e-3)
    check_png(fig, tmp_path / "fig05_06.png")


# --------------------------------------------------------------------------------------------
# Section 4.4 sweeps: Figs. 10-15


def test_sweep_time_series_reproduces_the_stored_runs(run_dir):
    results, summary = run_dir("sweep_small")
    series = curves.sweep_time_series(results, summary, "riser outer diameter")
    assert series.attrs["swept_factor"] == "riser_outer_diameter"
    assert list(series["sample"].values) == [2, 3, 4]
    assert series.sizes["time"] == round(5.0 / results.attrs["time_step"]) + 1  # 5 s
    assert series.attrs["time_step"] == results.attrs["time_step"]
    stored = results.isel(sample=[2, 3, 4])
    for name in ("max_clearance", "min_clearance", "time_of_min_clearance"):
        np.testing.assert_allclose(series[name].values, stored[name].values, rtol=1e-12)
    with pytest.raises(ValueError, match="no sweep named 'depth'.*phase, riser outer"):
        curves.sweep_time_series(results, summary, "depth")


def test_rerun_refuses_other_solver_options(run_dir):
    results, _ = run_dir("sweep_small")
    with pytest.raises(ValueError, match="differs from the stored results"):
        curves.rerun(results, [1], solver_options={"duration": 4.0})
    again = curves.rerun(results, [1], solver_options={"duration": 4.0}, check=False)
    assert float(again["time"][-1]) == 4.0
    with pytest.raises(ValueError, match="positions"):
        curves.rerun(results, [7])


def test_rerun_keeps_the_stored_time_step(run_dir):
    results, _ = run_dir("sweep_small")
    # the spacing of the series changes no result, and the stored one is the one used
    finer = results.assign_attrs(time_step=results.attrs["time_step"] / 2)
    assert curves.rerun(finer, [1]).attrs["time_step"] == finer.attrs["time_step"]
    assert curves.rerun(results, [1]).attrs["time_step"] == results.attrs["time_step"]
    # results solved with other options than the stored ones are refused
    options = json.loads(results.attrs.get("solver_options") or "{}")
    other = results.assign_attrs(solver_options=json.dumps({**options, "tolerance": 1e-4}))
    with pytest.raises(ValueError, match="differs from the stored results"):
        curves.rerun(other, [1])


def test_sweep_clearance_family(run_dir, tmp_path):
    results, summary = run_dir("sweep_small")
    for sweep, labels in (
        ("phase", ["0 deg", "180 deg"]),
        ("riser outer diameter", ["482.6 mm", "533.4 mm", "584.2 mm"]),
    ):
        series = curves.sweep_time_series(results, summary, sweep)
        ax = figures.plot_sweep_clearance(series)
        legend = ax.get_legend()
        assert [t.get_text() for t in legend.get_texts()] == labels
        assert legend.get_title().get_text() == (
            "Heave phase at disconnection" if sweep == "phase" else "Riser outer diameter"
        )
        assert ax.get_xlabel().endswith("[s]") and ax.get_ylabel().endswith("[m]")
        assert len(lines_with_marker(ax, "^")) == len(labels)
        check_png(ax, tmp_path / f"sweep_{len(labels)}.png")
    with pytest.raises(ValueError, match="swept factor"):
        figures.plot_sweep_clearance(
            recoil_uq.simulate({"phase_deg": [0.0]}, duration=1.0, keep_time_series=True)
        )


def test_sweep_extremes_against_the_factor(run_dir, tmp_path):
    _, summary = run_dir("sweep_small")
    tables = sweep_tables(summary)
    ax = figures.plot_sweep_extremes(tables["riser outer diameter"])
    assert ax.get_xlabel() == "Riser outer diameter [mm]"
    assert ax.get_ylabel() == "Clearance LMRP-BOP [m]"
    maximum = lines_with_marker(ax, "^")[0]
    np.testing.assert_allclose(maximum.get_xdata(), [482.6, 533.4, 584.2])
    np.testing.assert_array_equal(
        maximum.get_ydata(), tables["riser outer diameter"]["max_clearance"].values
    )
    check_png(ax, tmp_path / "extremes_od.png")
    # Table 3 of Wang & Gao (2019), phases 0 and 180 deg (for the side-by-side display only)
    paper = xr.Dataset(
        {
            "max_clearance": ("phase_deg", [7.25, 7.22]),
            "min_clearance": ("phase_deg", [0.12, -7.93]),
        },
        coords={"phase_deg": [0.0, 180.0]},
        attrs={"source": "paper Table 3"},
    )
    ax = figures.plot_sweep_extremes(tables["phase"], reference=paper)
    assert ax.get_xlabel() == "Heave phase at disconnection [deg]"
    texts = [" ".join(t.get_text().split()) for t in ax.get_legend().get_texts()]
    assert "Maximum clearance LMRP-BOP, paper Table 3" in texts
    check_png(ax, tmp_path / "extremes_phase.png")
    # the legend covers no data: it lies outside the axes, and inside the figure
    legend = ax.get_legend().get_window_extent()
    assert not legend.overlaps(ax.get_window_extent())
    assert ax.figure.bbox.contains(legend.x0, legend.y0)
    assert ax.figure.bbox.contains(legend.x1, legend.y1)
    for line in ax.get_lines():
        points = line.get_transform().transform(line.get_xydata())
        assert not any(legend.contains(x, y) for x, y in points), line.get_label()
    with pytest.raises(ValueError, match="sweep_tables"):
        figures.plot_sweep_extremes(summary)


# --------------------------------------------------------------------------------------------
# sensitivity indices


def test_morris_scatter(run_dir, tmp_path):
    _, indices = run_dir("morris_small")
    ax = figures.plot_morris(indices, "max_clearance")
    assert ax.get_xlabel().endswith("μ* [m]") and ax.get_ylabel().endswith("σ [m]")
    names = {t.get_text() for t in ax.texts}
    assert {"heave amplitude", "water depth (riser length)", "riser geometry"} <= names
    assert "max" in ax.get_title().lower()
    check_png(ax, tmp_path / "morris.png")
    with pytest.raises(ValueError, match="available: max_clearance, min_clearance"):
        figures.plot_morris(indices, "discharge_time")


def test_sobol_bars_and_second_order_map(run_dir, tmp_path):
    _, indices = run_dir("sobol_small")
    ax = figures.plot_sobol_indices(indices, "min_clearance")
    assert ax.get_xlabel().startswith("Sobol' index [–]")
    assert len(ax.patches) == 2 * indices.sizes["factor"]
    widths = [p.get_width() for p in ax.patches]
    np.testing.assert_allclose(widths[:3], indices["S1"].sel(output="min_clearance").values)
    assert [t.get_text() for t in ax.get_yticklabels()] == [
        "heave phase at disconnection",
        "heave amplitude",
        "riser geometry",
    ]
    check_png(ax, tmp_path / "sobol.png")

    ax = figures.plot_sobol_s2(indices, "max_clearance")
    colorbar_axes = [a for a in ax.figure.get_axes() if a is not ax]
    assert colorbar_axes[0].get_ylabel() == "Second-order Sobol' index S2 [–]"
    shown = ax.get_images()[0].get_array()
    assert shown.mask.diagonal().all()
    np.testing.assert_allclose(
        shown[0, 1], float(indices["S2"].sel(output="max_clearance").isel(factor=0, factor_j=1))
    )
    check_png(ax, tmp_path / "sobol_s2.png")
    _, morris = run_dir("morris_small")
    with pytest.raises(ValueError, match="no 'S2'"):
        figures.plot_sobol_s2(morris, "max_clearance")


def test_sobol_convergence_of_a_single_n_says_so(run_dir, tmp_path):
    """N = 8 has one power-of-two prefix: the figure says there is no convergence to show
    (no dot per index, no legend); the report's caption promises no bands."""
    run_dir("sobol_small")
    out = run_dir.outs["sobol_small"]
    convergence = store.load_dataset(out / CONVERGENCE_FILE)
    assert convergence.sizes["n_base"] == 1
    ax = figures.plot_sobol_convergence(convergence, "max_clearance")
    assert [t.get_text() for t in ax.texts] == ["one N (N = 8): no convergence to show"]
    assert not ax.get_lines() and not ax.collections and ax.get_legend() is None
    assert "Convergence of the Sobol' indices" in ax.get_title()
    assert_titles_inside(ax.figure)
    figures.figure_to_png_bytes(ax)

    page = unescape(store.read_text(write_report(out)))
    assert "single power-of-two prefix, so there is no convergence to show" in page
    assert "bands: bootstrap intervals" not in page


def test_factor_table_caption_names_the_units_shown(run_dir):
    """The factors table shows riser sizes in mm and the ARS orifice in inches: its caption
    says so, factor by factor, instead of "the rest SI"."""
    results, _ = run_dir("sobol_small")
    table = factor_summary(results)
    assert "the rest SI" not in table.note
    assert table.note.startswith("units as shown: ")
    for name in ("riser_outer_diameter", "ars_orifice_diameter", "phase_deg", "water_depth"):
        factor = recoil_uq.FACTORS[name]
        assert f"{factor.long_name} [{factor.display_unit or factor.unit}]" in table.note
    assert "anti-recoil residual orifice diameter [in]" in table.note
    assert "riser outer diameter [mm]" in table.note
    row = next(r for r in table.rows if r[1].text == "ars_orifice_diameter")
    assert row[2].text == "3"  # 0.0762 m shown as 3 (in), as the caption says


# --------------------------------------------------------------------------------------------
# uncertainty


def test_histogram_and_cdf(run_dir, tmp_path):
    results, indices = run_dir("uncertainty_small")
    ax = figures.plot_histogram(results, "min_clearance", statistics=indices)
    assert ax.get_xlabel() == "Minimum clearance LMRP-BOP [m]"
    assert ax.get_ylabel().startswith("Number of runs")
    margin = [line for line in ax.get_lines() if line.get_label().startswith("collision margin")]
    assert margin[0].get_xdata()[0] == 0.5  # solver.collision_margin
    assert sum(p.get_height() for p in ax.patches) == results.sizes["sample"]
    check_png(ax, tmp_path / "histogram.png")

    ax = figures.plot_cdf(results, "min_clearance", statistics=indices)
    assert ax.get_ylabel().startswith("Cumulative probability")
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    p = float(indices["collision_probability"])
    assert any(t.startswith(f"P(collision) = {p:.3g}") for t in texts)
    check_png(ax, tmp_path / "cdf.png")

    ax = figures.plot_histogram(results, "max_clearance")  # without statistics
    assert ax.get_xlabel() == "Maximum clearance LMRP-BOP [m]"
    with pytest.raises(ValueError, match="not a per-run output"):
        figures.plot_cdf(results, "natural_period")


def test_collision_probability(run_dir, tmp_path):
    _, lhs = run_dir("uncertainty_small")
    _, mc = run_dir("monte_carlo_small")
    ax = figures.plot_collision_probability(lhs)
    assert ax.get_xlabel() == "Probability of collision P(min_clearance < 0.5 m) [–]"
    low, high = (float(lhs[f"collision_probability_{e}"]) for e in ("low", "high"))
    assert any(f"[{low:.3g}, {high:.3g}]" in t.get_text() for t in ax.texts)
    check_png(ax, tmp_path / "pcoll.png")
    ax = figures.plot_collision_probability({"LHS": lhs, "Monte Carlo": mc})
    labels = [t.get_text() for t in ax.get_yticklabels()]
    assert labels == ["LHS\n(margin 0.5 m)", "Monte Carlo\n(margin 0 m)"]  # margins differ
    assert ax.get_xlabel().endswith("[–]")
    check_png(ax, tmp_path / "pcoll_two.png")


# --------------------------------------------------------------------------------------------
# operability envelope


def test_envelope_from_indices_and_from_results(run_dir, tmp_path):
    results, indices = run_dir("grid_small")
    grid = curves.grid_from_results(results)
    xr.testing.assert_equal(
        grid["min_clearance"].reset_coords(drop=True),
        indices["min_clearance"].reset_coords(drop=True),
    )
    for source in (indices, grid):
        ax = figures.plot_envelope(source)
        assert ax.get_xlabel() == "Heave phase at disconnection [deg]"
        assert ax.get_ylabel() == "Heave amplitude [m]"
        colorbar = [a for a in ax.figure.get_axes() if a is not ax][0]
        assert colorbar.get_ylabel() == "Minimum clearance LMRP-BOP [m]"
        shown = ax.collections[0].get_array().reshape(2, 3)  # (amplitude, phase)
        np.testing.assert_array_equal(shown, indices["min_clearance"].values.T)
        safe = int((~indices["collision"].values).sum())
        legend = ax.get_legend().get_texts()[0].get_text()
        assert legend == f"safe: min clearance ≥ 0 m ({safe} of 6 runs)"
        outline = ax.collections[1].get_segments()
        assert 0 < safe < 6 and len(outline) > 0
        check_png(ax, tmp_path / "envelope.png")
    ax = figures.plot_envelope(indices, "max_clearance")
    check_png(ax, tmp_path / "envelope_max.png")
    with pytest.raises(ValueError, match="exactly two grid factors"):
        figures.plot_envelope(indices.isel(heave_amplitude=0))


def test_region_outline_follows_the_cell_edges():
    edges_x = envelope.cell_edges(np.array([0.0, 1.0, 2.0]))
    edges_y = envelope.cell_edges(np.array([10.0, 20.0]))
    np.testing.assert_allclose(edges_x, [-0.5, 0.5, 1.5, 2.5])
    np.testing.assert_allclose(edges_y, [5.0, 15.0, 25.0])
    inside = np.array([[True, False, False], [False, False, False]])  # one corner cell
    segments = envelope.region_outline(inside, edges_x, edges_y)
    assert sorted(map(tuple, map(np.ravel, segments))) == sorted(
        [
            (-0.5, 5.0, -0.5, 15.0),
            (0.5, 5.0, 0.5, 15.0),
            (-0.5, 5.0, 0.5, 5.0),
            (-0.5, 15.0, 0.5, 15.0),
        ]
    )


# --------------------------------------------------------------------------------------------
# no global state, matplotlib only here, the CLI's figure


def test_no_pyplot_state_and_matplotlib_only_in_figures():
    assert Gcf.get_num_fig_managers() == 0  # nothing registered with pyplot
    code = (
        "import sys, recoil_uq.report.figures, recoil_uq.study.rerun; "
        "sys.exit('matplotlib.pyplot' in sys.modules)"
    )
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0
    figures_dir = PACKAGE / "report" / "figures"
    importers = [
        str(path.relative_to(PACKAGE))
        for path in PACKAGE.rglob("*.py")
        if figures_dir not in path.parents
        and any(
            line.lstrip().startswith(("import matplotlib", "from matplotlib"))
            for line in path.read_text(encoding="utf-8").splitlines()
        )
    ]
    assert importers == []


def test_rerun_solves_with_the_stored_parameters(run_dir):
    results, _ = run_dir("sweep_small")
    stored = json.loads(results.attrs["parameters"])
    assert curves.rerun(results, [1]).sizes["sample"] == 1  # the stored set reproduces them
    heavier = results.assign_attrs(parameters=json.dumps({**stored, "lmrp_mass": 4.0e5}))
    with pytest.raises(ValueError, match="differs from the stored results"):
        curves.rerun(heavier, [1])  # solved with the stored set, which these runs did not have
