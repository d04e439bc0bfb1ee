"""The worst-case time history of one run (recoil_uq.report.figures.time_history,
model-spec-rig R7).

Drawn from a synthetic dataset with the names the rig step stores (R9): two samples of the
base case with the lock (R8.2 rows "lock d=+0", safe, and "lock d=+2", a top-out at 1.772 m/s
at 2.74 s), 40 s of output with a 30 s recoil window. The curves are shapes, not solutions;
the per-sample numbers are R8.1/R8.2's. Then from what the engine produces today (the
paper and the engineering formulations), and from a minimal dataset, to show how it degrades.
"""

import json
import math

import numpy as np
import pytest
import xarray as xr
from matplotlib import image as mpimg
from matplotlib.figure import Figure

import recoil_uq
from recoil_uq.errors import ReportError
from recoil_uq.report import figures
from recoil_uq.report.figures import time_history
from recoil_uq.report.figures.time_history import (
    FADED_ALPHA,
    KIP,
    NOT_IN_RUN,
    PANELS,
    plot_time_history,
)

DURATION = 40.0  # [s]
WINDOW = 30.0  # recoil window T_r [s]
STEP = 0.02  # output step [s]
T_LOCK = 10.642  # lock d=+0 engages (R8.2) [s]
T_ARR = 2.74  # lock d=+2: top-out (R8.2) [s]
DTL = 20.016997e6  # R8.1 [N]
UNIT_DTL = DTL / 6  # [N]
F_HI = 19.016147e6  # R8.1 [N]
C_RES = 2.897150e6  # R1.4, 3 in [N s²/m²]
T_SET = 15.769599e6  # R8.1, T_min = T_op at ratio 1 [N]
TOL = 1e-9  # drawn positions against stored numbers: exact up to float rounding


def _var(dims, values, units, long_name):
    return (dims, np.asarray(values), {"units": units, "long_name": long_name})


def rig_run() -> xr.Dataset:
    """Two samples of the base case with the lock: 0 = delay 0 (safe, locked at 10.642 s),
    1 = delay +2 s (top-out at 2.74 s, 1.772 m/s, R8.2)."""
    t = np.round(np.arange(0.0, DURATION + STEP / 2, STEP), 10)
    omega, amplitude = math.pi / 10, 4.42
    heave = amplitude * np.sin(omega * t)
    rise = 7.898 * (1 - np.exp(-t / 3.0)) / (1 - math.exp(-T_LOCK / 3.0))
    xp0 = np.where(t < T_LOCK, rise, 7.898)
    xp1 = 8.0 / (1 - math.exp(-T_ARR / 1.5)) * (1 - np.exp(-t / 1.5))
    xp = np.stack([xp0, xp1])
    smooth = lambda s: np.clip(s, 0, 1) ** 2 * (3 - 2 * np.clip(s, 0, 1))  # noqa: E731
    valve = np.stack([C_RES * smooth(t / 1.0), C_RES * smooth((t - 2.0) / 1.0)])
    force = T_SET - 727.3373e3 * xp + 2e6 * np.sin(2 * omega * t)
    clearance = 1.2 * xp + 0.3 * np.stack([heave, heave])
    ring = np.gradient(xp + heave, t, axis=-1)
    lmrp = 1.3 * ring
    velocity = np.stack([ring, 0.5 * (ring + lmrp), lmrp], axis=1)  # (sample, block, time)
    tension = np.stack(
        [4.7e6 + 1e6 * np.cos(3 * t) + 0 * xp, 1.39e6 + 1e6 * np.cos(3 * t) + 0 * xp], axis=1
    )
    connector = 0.2946e6 + 0.5e6 * np.cos(5 * t) + 0 * xp
    mode = np.stack([np.where(t >= T_LOCK, 2, 0), np.zeros_like(t, dtype=int)])
    scalars = {
        "stroke_limit_up": ([8.0, 8.0], "m", "governing upper stroke limit x_up"),
        "stroke_limit_down": ([-8.0, -8.0], "m", "governing lower stroke limit x_down"),
        "settled_piston_displacement": ([7.898, 8.838], "m", "settled stroke xp_set"),
        "settled_stroke_amplitude": ([0.0, 0.802], "m", "settled stroke amplitude a_p"),
        "dynamic_tension_limit": ([DTL, DTL], "N", "dynamic tension limit (total)"),
        "unit_dtl": ([UNIT_DTL, UNIT_DTL], "N", "dynamic tension limit per unit"),
        "active_units": ([6.0, 6.0], "1", "active tensioner units after the EDS"),
        "lock_relief_force": ([F_HI, F_HI], "N", "lock relief force F_hi"),
        "ars_coefficient": ([C_RES, C_RES], "N s2/m2", "closed ARS valve coefficient c_res"),
        "time_of_ars_closure": ([0.0, 2.0], "s", "ARS closure start t_c"),
        "time_of_isolation": ([np.nan, np.nan], "s", "APV isolation time"),
        "time_of_lock": ([T_LOCK, np.nan], "s", "lock engagement time"),
        "time_of_stroke_out": ([np.nan, T_ARR], "s", "first stroke-limit arrival"),
        "stroke_out_speed": ([np.nan, 1.772], "m/s", "stroke-out speed"),
        "time_of_top_out": ([np.nan, T_ARR], "s", "top-out time"),
        "top_out_speed": ([0.0, 1.772], "m/s", "top-out speed"),
        "top_out_arrival": ([False, True], "1", "first arrival at x_up"),
        "limit_clearance": ([1.0, 1.0], "m", "limit of the clearance check"),
        "settled_clearance_mean": ([9.929, 10.869], "m", "settled clearance c_set"),
        "settled_clearance_amplitude": ([4.505, 5.314], "m", "settled clearance amplitude"),
        "limit_lmrp_velocity": ([5.0, 5.0], "m/s", "limit of the lmrp_velocity check"),
        "limit_effective_tension": ([0.0, 0.0], "N", "limit of the effective_tension check"),
        "top_tension": ([T_SET, T_SET], "N", "tension setting T_set"),
        "failed_checks": (
            ["", "top_out,effective_tension,lmrp_velocity,settled_stroke"],
            "",
            "failed checks",
        ),
        "safe": ([True, False], "1", "every check passes"),
        "settled_end_state": (["lock", "none"], "", "settled end state"),
        "status": (["ok", "ok"], "", "ok, or why the sample failed"),
    }
    data = {name: _var(("sample",), *spec) for name, spec in scalars.items()}
    data.update(
        heave=_var(("sample", "time"), np.stack([heave, heave]), "m", "vessel heave x0"),
        piston_displacement=_var(("sample", "time"), xp, "m", "tensioner piston displacement xp"),
        tensioner_force=_var(("sample", "time"), force, "N", "delivered tensioner force F_T"),
        clearance=_var(("sample", "time"), clearance, "m", "clearance LMRP-BOP"),
        block_velocity=_var(("sample", "block", "time"), velocity, "m/s", "block velocity"),
        effective_tension=_var(("sample", "spring", "time"), tension, "N", "effective tension"),
        connector_tension=_var(("sample", "time"), connector, "N", "T_eff at the connector"),
        tensioner_mode=_var(("sample", "time"), mode, "1", "tensioner mode"),
        valve_coefficient=_var(("sample", "time"), valve, "N s2/m2", "ARS valve coefficient"),
    )
    factors = {
        "water_depth": [3000.0, 3000.0],
        "mud_density": [1400.0, 1400.0],
        "phase_deg": [0.0, 0.0],
        "heave_amplitude": [amplitude, amplitude],
        "heave_frequency": [omega, omega],
        "ars_delay": [0.0, 2.0],
        "ars_orifice_diameter": [0.0762, 0.0762],
        "ars_ramp_time": [1.0, 1.0],
    }
    coords = {
        "sample": [0, 1],
        "time": ("time", t, {"units": "s", "long_name": "time after disconnection"}),
        "block": [1, 2, 3],
        "spring": [1, 2],
    }
    for name, values in factors.items():
        factor = recoil_uq.FACTORS[name]
        coords[name] = ("sample", values, {"units": factor.unit, "long_name": factor.long_name})
    attrs = {
        "formulation": "force_balance",
        "duration": DURATION,
        "recoil_window": WINDOW,
        "criteria": "rig",
        "ars_end_state": "lock",
        "ars_trigger": "eds",
        "anti_recoil": 1,
        "stroke_limits": [-8.0, 8.0],
        "collision_margin": 1.0,
        "solver_options": json.dumps({"ars_end_delay": 0.0}),
        "parameters": json.dumps(
            {
                "setting_dtl_fraction": 0.9,
                "full_bore_diameter": 0.1524,
                "tensioner_units": 6,
                "dtl_per_unit": UNIT_DTL,
            }
        ),
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


@pytest.fixture(scope="module")
def run():
    return rig_run()


def panel(axes, name):
    return axes[PANELS.index(name)]


def by_gid(ax, gid):
    return [a for a in (*ax.get_lines(), *ax.patches, *ax.texts) if a.get_gid() == gid]


def level(ax, gid):
    """The y of the horizontal line ``level:<gid>`` (exactly one)."""
    (line,) = by_gid(ax, f"level:{gid}")
    ys = np.asarray(line.get_ydata(), dtype=float)
    assert ys[0] == ys[-1]
    return float(ys[0])


def moment(ax, gid):
    (line,) = by_gid(ax, f"time:{gid}")
    return float(np.asarray(line.get_xdata(), dtype=float)[0])


def texts(ax):
    return " ".join(t.get_text() for t in ax.texts)


# --------------------------------------------------------------------------------------------
# layout


def test_seven_panels_share_the_time_axis_0_to_duration(run):
    axes = plot_time_history(run)
    assert isinstance(axes, np.ndarray) and axes.shape == (7,)
    assert [ax.get_gid() for ax in axes] == list(PANELS)
    fig = axes[0].figure
    assert isinstance(fig, Figure) and all(ax.figure is fig for ax in axes)
    for ax in axes:
        assert ax.get_shared_x_axes().joined(axes[0], ax)
        assert ax.get_xlim() == pytest.approx((0.0, DURATION), abs=TOL)
    axes[0].set_xlim(0.0, 12.0)  # shared: one zoom moves all seven
    assert axes[-1].get_xlim() == pytest.approx((0.0, 12.0), abs=TOL)
    assert "Time" in axes[-1].get_xlabel() and "[s]" in axes[-1].get_xlabel()


def test_the_recoil_window_is_shaded_on_every_panel(run):
    for ax in plot_time_history(run):
        (window,) = by_gid(ax, "window")
        box = window.get_bbox()  # x in data units
        assert (box.x0, box.x1) == pytest.approx((0.0, WINDOW), abs=TOL)


def test_after_the_first_stroke_limit_arrival_the_curves_are_faded(run):
    axes = plot_time_history(run, sample=1)
    for ax in axes:
        assert moment(ax, "t_arr") == pytest.approx(T_ARR, abs=TOL)
        solid = [ln for ln in ax.get_lines() if str(ln.get_gid()).startswith("series:")]
        faded = [ln for ln in ax.get_lines() if str(ln.get_gid()).startswith("faded:")]
        assert solid and len(faded) == len(solid), ax.get_gid()
        for line in solid:
            assert line.get_xdata()[-1] == pytest.approx(T_ARR, abs=TOL)
            assert line.get_alpha() is None
        for line in faded:
            x = np.asarray(line.get_xdata())
            assert x[0] == pytest.approx(T_ARR, abs=TOL) and x[-1] == pytest.approx(DURATION)
            assert line.get_alpha() == FADED_ALPHA
    # the two parts join at t_arr: the stroke there is x_up = 8 m (to the synthetic curve's
    # linear interpolation between the output points around 2.74 s, 1 mm)
    stroke = panel(axes, "stroke")
    (solid,) = by_gid(stroke, "series:piston_displacement")
    (faded,) = by_gid(stroke, "faded:piston_displacement")
    assert solid.get_ydata()[-1] == faded.get_ydata()[0] == pytest.approx(8.0, abs=1e-3)


def test_a_run_without_an_arrival_has_nothing_faded(run):
    for ax in plot_time_history(run, sample=0):
        assert not by_gid(ax, "time:t_arr")
        assert not [ln for ln in ax.get_lines() if str(ln.get_gid()).startswith("faded:")]


# --------------------------------------------------------------------------------------------
# limit lines at the stored values


def test_stroke_panel_limits_settled_state_and_top_out(run):
    stroke = panel(plot_time_history(run, sample=1), "stroke")
    assert level(stroke, "governing_up") == 8.0
    assert level(stroke, "governing_down") == -8.0
    assert not by_gid(stroke, "level:tensioner_up")  # the tensioner's are the governing ones
    assert level(stroke, "xp_set") == 8.838
    assert level(stroke, "xp_set_plus") == pytest.approx(8.838 + 0.802, abs=TOL)
    assert level(stroke, "xp_set_minus") == pytest.approx(8.838 - 0.802, abs=TOL)
    (mark,) = by_gid(stroke, "mark:arrival")
    assert (mark.get_xdata()[0], mark.get_ydata()[0]) == (T_ARR, 8.0)
    assert "1.772 m/s" in mark.get_label() and "top-out" in mark.get_label()
    # lock d=0: a_p = 0, so no band around xp_set; no arrival, no mark
    locked = panel(plot_time_history(run, sample=0), "stroke")
    assert level(locked, "xp_set") == 7.898
    assert not by_gid(locked, "level:xp_set_plus") and not by_gid(locked, "mark:arrival")


def test_tensioner_and_joint_limits_are_drawn_where_they_differ(run):
    ds = run.copy()
    ds["stroke_limit_up"] = ds["stroke_limit_up"] * 0 + 7.5  # the joint governs at the top
    ds.attrs = {**run.attrs, "telescopic_joint_stroke": [-9.0, 7.5]}
    stroke = panel(plot_time_history(ds), "stroke")
    assert level(stroke, "governing_up") == 7.5
    assert (level(stroke, "tensioner_down"), level(stroke, "tensioner_up")) == (-8.0, 8.0)
    assert level(stroke, "telescopic joint_down") == -9.0


def test_force_panel_in_mn_with_the_rig_ratings(run):
    force = panel(plot_time_history(run), "tensioner_force")
    assert "[MN]" in force.get_ylabel()
    assert level(force, "dtl") == pytest.approx(DTL / 1e6, abs=TOL)
    assert level(force, "setting_dtl") == pytest.approx(0.9 * DTL / 1e6, abs=TOL)
    assert level(force, "relief") == pytest.approx(F_HI / 1e6, abs=TOL)
    assert level(force, "zero") == 0.0
    # the per-unit curve's limit, the max_unit_tension check's (R4.4): 750 kips
    assert level(force, "unit_dtl") == pytest.approx(UNIT_DTL / 1e6, abs=TOL)
    labels = " ".join(line.get_label() for line in force.get_lines())
    assert f"{DTL / KIP:,.0f} kips" == "4,500 kips"  # 6 × 750 kips (R1.2)
    assert "DTL 20.02 MN (4,500 kips)" in labels
    (per_unit,) = by_gid(force, "series:tensioner_force_per_unit")
    np.testing.assert_allclose(
        per_unit.get_ydata(), run["tensioner_force"].values[0] / 6 / 1e6, rtol=1e-15
    )


def test_valve_panel_ratio_modes_and_event_times(run):
    valve = panel(plot_time_history(run, sample=0), "valve")
    (ratio,) = by_gid(valve, "series:valve")
    np.testing.assert_allclose(ratio.get_ydata()[[0, -1]], [0.0, 1.0], atol=TOL)
    assert moment(valve, "t_c") == 0.0
    assert moment(valve, "t_e") == pytest.approx(1.0, abs=TOL)  # t_c + t_r + end delay (R3.3)
    assert moment(valve, "t_lock") == T_LOCK
    (free,) = by_gid(valve, "mode:0")
    (locked,) = by_gid(valve, "mode:2")
    # the band edge is the first output time in LOCKED: within one output step of t_lock
    assert free.get_bbox().x0 == 0.0
    assert locked.get_bbox().x0 == pytest.approx(T_LOCK, abs=STEP)
    assert locked.get_bbox().x1 == pytest.approx(DURATION, abs=TOL)
    labels = [t.get_text() for t in valve.get_legend().get_texts()]
    assert "mode LOCKED" in labels and "mode FREE" in labels


def test_valve_panel_with_apv_isolation(run):
    ds = run.copy()
    ds["time_of_isolation"] = ds["time_of_isolation"].fillna(1.0)
    ds["tensioner_mode"] = xr.where(ds["time"] >= 1.0, 1, 0) + 0 * ds["tensioner_mode"]
    ds.attrs = {**run.attrs, "ars_end_state": "isolate"}
    axes = plot_time_history(ds)
    valve = panel(axes, "valve")
    assert moment(valve, "t_e") == 1.0
    assert "APVs isolated" in by_gid(valve, "time:t_e")[0].get_label()
    assert by_gid(valve, "mode:1") and not by_gid(valve, "mode:2")
    assert not by_gid(panel(axes, "tensioner_force"), "level:relief")  # no lock: no F_hi


def test_clearance_velocity_and_effective_tension_limits(run):
    axes = plot_time_history(run, sample=1)
    clearance = panel(axes, "clearance")
    assert level(clearance, "clearance_margin") == 1.0
    assert level(clearance, "c_set") == 10.869
    assert level(clearance, "c_set_plus") == pytest.approx(10.869 + 5.314, abs=TOL)
    assert level(clearance, "c_set_minus") == pytest.approx(10.869 - 5.314, abs=TOL)
    velocity = panel(axes, "velocity")
    assert level(velocity, "lmrp_velocity_limit") == 5.0
    labels = [line.get_label() for line in velocity.get_lines()]
    assert any("LMRP" in x for x in labels) and any("ring" in x for x in labels)
    tension = panel(axes, "effective_tension")
    assert level(tension, "zero") == 0.0 and "[MN]" in tension.get_ylabel()
    labels = " ".join(line.get_label() for line in tension.get_lines())
    for where in ("L/3 (1000 m)", "2L/3 (2000 m)", "L, LMRP connector (3000 m)"):
        assert where in labels


# --------------------------------------------------------------------------------------------
# the title


def title_text(axes):
    return axes[0].figure._suptitle.get_text()


def test_the_title_names_the_run_and_its_verdict(run):
    safe = " ".join(title_text(plot_time_history(run, sample=0)).split())
    for part in (
        "water depth 3000 m",
        "mud 1400 kg/m3",
        "T_op 3,545 kips (15.77 MN)",  # R8.1: T_min 3545.1 kips
        "ARS eds trigger, delay 0 s",
        "opening 25 % (3 in)",  # R1.4: 3 in of 6 in = 25 %
        "end state lock",
        "heave A 4.42 m",
        "T 20 s",
        "phase 0°",
        "rig checks: safe",
    ):
        assert part in safe, (part, safe)
    failed = " ".join(title_text(plot_time_history(run, sample=1)).split())
    assert "delay 2 s" in failed
    assert "rig checks failed: top_out, effective_tension, lmrp_velocity, settled_stroke" in failed


@pytest.mark.parametrize("width", [10.0, 4.0])
def test_the_title_wraps_and_lies_inside_the_saved_figure(run, tmp_path, width):
    if width == 10.0:
        axes = plot_time_history(run, sample=1)
    else:  # a narrow figure of the caller's: more lines, still inside
        fig = Figure(figsize=(width, 14.0), layout="constrained")
        axes = plot_time_history(run, 1, axes=fig.subplots(7, 1))
    fig = axes[0].figure
    path = figures.save_figure(fig, tmp_path / "history.png")
    fig.draw_without_rendering()
    title = fig._suptitle
    assert title.get_text().count("\n") >= (1 if width == 10.0 else 4)
    box, frame = title.get_window_extent(), fig.bbox
    assert box.x0 >= frame.x0 - 0.5 and box.x1 <= frame.x1 + 0.5
    assert box.y0 >= frame.y0 - 0.5 and box.y1 <= frame.y1 + 0.5
    for ax in axes:  # the title does not sit on the panels
        assert box.y0 >= ax.get_window_extent().y1
    image = mpimg.imread(path)
    # the saved image (cropped to what is drawn, plus its 0.06 in pad) is the figure:
    # nothing reaches past it, so the title's extent at 150 dpi lies inside the image (2 px)
    dpi_ratio = figures.PNG_DPI / fig.dpi
    assert image.shape[1] <= frame.width * dpi_ratio + 2 * 0.06 * figures.PNG_DPI + 2
    assert box.width * dpi_ratio <= image.shape[1] + 2
    assert image[..., :3].std() > 0.05


# --------------------------------------------------------------------------------------------
# degradation


def minimal_run() -> xr.Dataset:
    """Only clearance, piston_displacement, heave and block_velocity, no attributes."""
    full = rig_run().isel(sample=[0])
    keep = ["clearance", "piston_displacement", "heave", "block_velocity"]
    ds = full[keep]
    ds = ds.drop_vars([c for c in ds.coords if c not in ("sample", "time", "block")])
    ds.attrs = {}
    return ds


def test_ars_off_is_said(run):
    ds = run.copy()
    ds.attrs = {**run.attrs, "anti_recoil": 0}
    assert "; ARS off;" in " ".join(title_text(plot_time_history(ds)).split())


def test_a_minimal_dataset_draws_what_it_has(tmp_path):
    ds = minimal_run()
    axes = plot_time_history(ds)
    for name in ("tensioner_force", "valve", "effective_tension"):
        assert NOT_IN_RUN in texts(panel(axes, name)), name
    for name in ("heave", "stroke", "clearance", "velocity"):
        ax = panel(axes, name)
        assert NOT_IN_RUN not in texts(ax)
        assert [ln for ln in ax.get_lines() if str(ln.get_gid()).startswith("series:")]
        assert ax.get_xlim() == pytest.approx((0.0, DURATION), abs=TOL)  # duration = last time
        assert not by_gid(ax, "window")  # no recoil window stored, none shaded
    assert not by_gid(panel(axes, "stroke"), "level:governing_up")  # no limits stored
    assert title_text(axes) == "time history of one run"
    figures.save_figure(axes[0].figure, tmp_path / "minimal.png")


def test_a_run_without_rig_outputs_or_end_state_draws_without_them(run):
    """ars_end_state 'none' and no rig outputs (the engineering formulation before the rig
    step): no mode bands, no lock times, no F_hi, no settled state, no window."""
    gone = [
        "tensioner_mode",
        "time_of_lock",
        "time_of_isolation",
        "lock_relief_force",
        "settled_piston_displacement",
        "settled_stroke_amplitude",
        "settled_clearance_mean",
        "settled_clearance_amplitude",
        "stroke_limit_up",
        "stroke_limit_down",
        "connector_tension",
        "unit_dtl",
        "active_units",
    ]
    ds = run.drop_vars(gone)
    ds.attrs = {k: v for k, v in run.attrs.items() if k not in ("recoil_window", "criteria")}
    ds.attrs["ars_end_state"] = "none"
    axes = plot_time_history(ds)
    valve = panel(axes, "valve")
    assert NOT_IN_RUN in texts(valve) and not by_gid(valve, "time:t_e")
    assert not by_gid(panel(axes, "tensioner_force"), "level:relief")
    stroke = panel(axes, "stroke")
    assert level(stroke, "stroke_up") == 8.0  # the tensioner's stroke_limits attribute
    assert not by_gid(stroke, "level:xp_set")
    assert len(by_gid(panel(axes, "effective_tension"), "series:effective_tension_L")) == 0
    # per unit from the parameters' tensioner_units when active_units is not stored
    assert by_gid(panel(axes, "tensioner_force"), "series:tensioner_force_per_unit")


@pytest.mark.parametrize("formulation", ["wang_gao_2019", "force_balance"])
def test_what_the_engine_produces_today_is_drawn(formulation, tmp_path):
    options = {"anti_recoil": True} if formulation == "force_balance" else {}
    ds = recoil_uq.simulate(
        {"phase_deg": [0.0]},
        duration=4.0,
        keep_time_series=True,
        formulation=formulation,
        **options,
    )
    axes = plot_time_history(ds)
    assert panel(axes, "heave").get_xlim() == pytest.approx((0.0, 4.0), abs=TOL)
    force = panel(axes, "tensioner_force")
    title = title_text(axes)
    if formulation == "wang_gao_2019":
        assert NOT_IN_RUN in texts(force)
        assert "ARS" not in title  # the paper's model has no anti-recoil valve
        assert not by_gid(panel(axes, "clearance"), "level:clearance_margin")  # 0 m: the BOP
    else:
        assert NOT_IN_RUN not in texts(force)
        assert level(force, "dtl") * 1e6 == pytest.approx(
            float(ds["dynamic_tension_limit"].values[0]), rel=1e-12
        )
        assert level(panel(axes, "clearance"), "clearance_margin") == float(
            ds["limit_clearance"].values[0]
        )
        # the rig step stores full_bore_diameter (6 in): the opening in the crew's terms (R1.4)
        assert "ARS eds trigger, delay 0 s, opening 25 % (3 in)" in title
    figures.save_figure(axes[0].figure, tmp_path / f"{formulation}.png")


# --------------------------------------------------------------------------------------------
# it only reads


def test_it_only_reads_the_dataset(run):
    before = run.copy(deep=True)
    axes = plot_time_history(run, sample=0)
    xr.testing.assert_identical(run, before)
    assert run.attrs == before.attrs
    # every curve is the stored series (times its display scale), nothing recomputed
    case = run.isel(sample=0)
    (heave,) = by_gid(panel(axes, "heave"), "series:heave")
    np.testing.assert_array_equal(heave.get_ydata(), case["heave"].values)
    np.testing.assert_array_equal(heave.get_xdata(), case["time"].values)
    (xp,) = by_gid(panel(axes, "stroke"), "series:piston_displacement")
    np.testing.assert_array_equal(xp.get_ydata(), case["piston_displacement"].values)
    (force,) = by_gid(panel(axes, "tensioner_force"), "series:tensioner_force")
    np.testing.assert_allclose(force.get_ydata(), case["tensioner_force"].values / 1e6, rtol=1e-15)
    (lmrp,) = by_gid(panel(axes, "velocity"), "series:lmrp_velocity")
    np.testing.assert_array_equal(lmrp.get_ydata(), case["block_velocity"].sel(block=3).values)
    (connector,) = by_gid(panel(axes, "effective_tension"), "series:effective_tension_L")
    np.testing.assert_allclose(connector.get_ydata(), case["connector_tension"] / 1e6, rtol=1e-15)


def test_it_derives_no_limit_the_run_does_not_store(run):
    """No DTL from dtl_per_unit·tensioner_units, no settled state from the series, no
    clearance margin from nowhere: a missing output is a missing line."""
    ds = run.drop_vars(["dynamic_tension_limit", "settled_piston_displacement", "limit_clearance"])
    ds.attrs = {k: v for k, v in run.attrs.items() if k != "collision_margin"}
    axes = plot_time_history(ds)
    force = panel(axes, "tensioner_force")
    assert not by_gid(force, "level:dtl") and not by_gid(force, "level:setting_dtl")
    assert not by_gid(panel(axes, "stroke"), "level:xp_set")
    assert not by_gid(panel(axes, "clearance"), "level:clearance_margin")


# --------------------------------------------------------------------------------------------
# calling it


def test_given_axes_are_used_and_returned(run):
    fig = Figure(figsize=(9.0, 14.0), layout="constrained")
    given = fig.subplots(7, 1)
    axes = plot_time_history(run, 1, axes=given)
    assert list(axes) == list(given)
    assert all(ax.get_shared_x_axes().joined(given[0], ax) for ax in given)


def test_bad_calls_are_report_errors(run):
    with pytest.raises(ReportError, match="7 Axes"):
        plot_time_history(run, axes=Figure().subplots(3, 1))
    with pytest.raises(ReportError, match="sample=5"):
        plot_time_history(run, sample=5)
    with pytest.raises(ReportError, match="keep_time_series=True"):
        plot_time_history(run[["safe"]])


def test_it_is_on_the_public_face():
    assert (
        recoil_uq.plot_time_history is figures.plot_time_history is time_history.plot_time_history
    )
