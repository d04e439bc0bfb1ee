"""The product's rig step (``simulate(..., formulation="force_balance")`` with the options of
model-spec-rig R9) against the sanity values, verdicts and oracles of R8 as printed.

A printed number is met to half a unit of its last digit or to the product's accuracy
contract (R10.3: 1 mm, 0.05 s, 2 mm/s, max(5 kN, 5e-4·T_set)), whichever is larger: the
spec's numbers are the reference's at rtol 1e-9, the product's tolerance is 3e-6. Flags and
``failed_checks`` must agree exactly (every printed margin is clear of the flag tolerances).
The oracle itself is checked against the same numbers in ``test_rig_reference.py``.
"""

from __future__ import annotations

import math

import engineering_reference as er
import numpy as np
import pytest
import xarray as xr
from rig_sanity import (
    ARS,
    ISOLATE,
    LOCK,
    LOCK_ROWS,
    NO_MUD,
    ROWS,
    TABLE,
    VERDICTS,
    printed,
    printed_e,
)

import recoil_uq
from recoil_uq.errors import ModelError
from recoil_uq.model.factors import FACTORS
from recoil_uq.model.metrics import RIG_CHECKS

MN = 1e6
#: R10.3 tolerances of the product (T_set 15.77 MN: 5e-4·T_set = 7.9 kN).
LENGTH, TIME, SPEED, FORCE = 1e-3, 0.05, 2e-3, 5e-4 * 15.769599e6


def spec(value: str, tolerance: float, scale: float = 1.0, *, significant: bool = False):
    """A printed number (``significant``: printed as %.4g) to its printed digits or to the
    product's tolerance, whichever is larger."""
    want = printed_e(value) if significant else printed(value, scale)
    return pytest.approx(want.expected, abs=max(want.tolerance, tolerance))


def product(params=None, **kw) -> xr.Dataset:
    """One base-case sample (R8: 3000 m, 1400 kg/m³, phase 0, A 4.42 m at π/10, 3 in, ramp
    1 s, "up", linear, 30 s = recoil window), ``kw`` split into factors and options."""
    factors = {k: [v] for k, v in kw.items() if k in FACTORS}
    options = {k: v for k, v in kw.items() if k not in FACTORS}
    options.setdefault("duration", 30.0)
    ds = recoil_uq.simulate(
        factors or {"phase_deg": [0.0]},
        formulation="force_balance",
        parameters=params,
        **options,
    )
    assert ds.status.item() == "ok"
    return ds.isel(sample=0)


# --------------------------------------------------------------------------------------
# R8.1 and R2: the derived values (no dynamics: printed digits)
# --------------------------------------------------------------------------------------
def test_R8_1_derived_values():
    d = product(**LOCK)
    assert float(d.minimum_tension) == printed("15.769599", MN)
    assert float(d.top_tension) == printed("15.769599", MN)  # ratio 1 of the RP 16Q basis
    assert float(d.dynamic_tension_limit) == printed("20.016997", MN)
    assert float(d.lock_relief_force) == printed("19.016147", MN)
    assert str(d.rig_data_fallbacks.item()) == ""
    out = product(**ARS, units_lost_at_eds=1)
    assert float(out.overpull_after_eds) == printed("3.799968", MN)
    assert int(out.active_units) == 5


def test_R2_derived_dtl_is_a_flagged_fallback():
    d = product(**ARS, dynamic_tension_limit="derived")
    assert float(d.dynamic_tension_limit) == pytest.approx(float(d.top_tension) / 0.9, rel=1e-12)
    assert str(d.rig_data_fallbacks.item()) == "dtl"


# --------------------------------------------------------------------------------------
# R8.2 rows and R8.3 verdicts
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("variant", list(TABLE))
def test_R8_2_sanity_row(variant):
    kw = ROWS[variant]
    d = product(**kw)
    (_, xp_d, t_w, t_es, xp_es, xp_set, a_p, a_u, near, v_top, t_top, v3, cmin, c_set, a_c,
     f_unit, f_min, te, depth, reached, note, failed) = TABLE[variant]  # fmt: skip
    assert float(d.highest_piston_displacement) == spec(xp_d, LENGTH)
    if kw.get("ars_end_state") == "isolate":
        t, x = float(d.time_of_isolation), float(d.isolation_piston_displacement)
    else:
        t, x = float(d.time_of_lock), float(d.lock_piston_displacement)
    if t_es is None:
        assert math.isnan(t) and math.isnan(x)
    else:
        assert (t, x) == (spec(t_es, TIME), spec(xp_es, LENGTH))
    assert float(d.settled_piston_displacement) == spec(xp_set, LENGTH)
    assert float(d.settled_stroke_amplitude) == spec(a_p, LENGTH)
    assert float(d.settled_stroke_amplitude_undamped) == spec(a_u, LENGTH)
    assert bool(d.settled_near_resonance) is near
    if v_top is None:
        assert not bool(d.top_out_arrival) and float(d.top_out_speed) == 0.0
        assert float(t_w) == 30.0 and not bool(d.stroke_out)
    else:
        assert bool(d.top_out_arrival)
        assert float(d.top_out_speed) == spec(v_top, SPEED)
        assert float(d.time_of_top_out) == spec(t_top, TIME)
    assert float(d.max_lmrp_up_velocity_rig) == spec(v3, SPEED)
    assert float(d.min_clearance_rig) == spec(cmin, LENGTH)
    assert float(d.settled_clearance_mean) == spec(c_set, LENGTH)
    assert float(d.settled_clearance_amplitude) == spec(a_c, LENGTH)
    assert float(d.max_unit_force) == spec(f_unit, FORCE, MN)
    assert float(d.min_tensioner_force_rig) == spec(f_min, FORCE, MN)
    assert float(d.min_effective_tension_rig) == spec(te, FORCE, MN)
    assert float(d.depth_of_min_effective_tension_rig) == pytest.approx(depth, rel=1e-12)
    assert (bool(d.end_state_reached), str(d.end_state_note.item())) == (reached, note)
    assert str(d.failed_checks.item()) == failed


@pytest.mark.parametrize("variant", list(LOCK_ROWS))
def test_R8_2_lock_rows(variant):
    d = product(**ROWS[variant])
    _, slips, x_last, rmin, rmax, margin = LOCK_ROWS[variant]
    assert int(d.lock_slips) == slips
    if x_last is None:  # arrival before the lock: no settled lock, the check does not apply
        assert math.isnan(float(d.lock_piston_displacement_last))
        assert math.isnan(float(d.settled_reaction_min))
        assert math.isnan(float(d.margin_settled_lock)) and bool(d.pass_settled_lock)
    else:
        assert float(d.lock_piston_displacement_last) == spec(x_last, LENGTH)
        assert float(d.settled_reaction_min) == spec(rmin, FORCE, MN)
        assert float(d.settled_reaction_max) == spec(rmax, FORCE, MN)
        assert float(d.margin_settled_lock) == spec(margin, FORCE, MN)


@pytest.mark.parametrize("variant", list(VERDICTS))
def test_R8_3_verdicts(variant):
    d = product(**ROWS[variant])
    fails = VERDICTS[variant]
    assert str(d.failed_checks.item()) == ",".join(fails)
    assert bool(d.safe) is (not fails)
    for k, printed_value in fails.items():
        assert not bool(d[f"pass_{k}"])
        value = float(d[RIG_CHECKS[k].value])
        if printed_value is None:  # an arrival before an end state (R4.3)
            assert math.isnan(value) and math.isnan(float(d[f"margin_{k}"]))
        else:
            tolerance = {"effective_tension": FORCE, "top_out": SPEED, "lmrp_velocity": SPEED}
            want = spec(printed_value[0], tolerance.get(k, LENGTH), significant=True)
            assert value == want, k


def test_R8_3_engineering_criteria_keep_E8s_table():
    # ARS off: E8 fails stroke_up and lmrp_velocity; the damper alone fails stroke_up (creep)
    d = product(criteria="engineering", dynamic_tension_limit="derived")
    assert str(d.failed_checks.item()) == "stroke_up,lmrp_velocity"
    assert "pass_top_out" not in d and "pass_stroke_up" in d
    d = product(**ARS, criteria="engineering", dynamic_tension_limit="derived")
    assert str(d.failed_checks.item()) == "stroke_up"


def test_R8_2_margins_of_the_base_lock():
    want = {
        "tension_setting": ("0.0", FORCE),
        "clearance": ("4.2372", LENGTH),
        "top_out": ("0.5", SPEED),
        "stroke_down": ("7.5063", LENGTH),
        "max_unit_tension": ("0.6480", FORCE),
        "min_tension": ("7.6468", FORCE),
        "effective_tension": ("0.2946", FORCE),
        "connected_tension": ("5.4224", FORCE),
        "lmrp_velocity": ("0.5272", SPEED),
        "settled_stroke": ("0.1017", LENGTH),
        "settled_clearance": ("4.4245", LENGTH),
        "settled_lock": ("8.8424", FORCE),
    }
    d = product(**LOCK)
    for k, (value, tol) in want.items():
        scale = MN if tol == FORCE else 1.0
        assert float(d[f"margin_{k}"]) == spec(value, tol, scale), k


# --------------------------------------------------------------------------------------
# R8.4 oracles
# --------------------------------------------------------------------------------------
def test_R8_4_C_end_state_none_reproduces_the_engineering_formulation():
    # with E's inputs (derived DTL) and criteria="engineering", end state "none" gives E's
    # trajectories and E8's verdict: the engineering formulation's independent reference
    kw = dict(anti_recoil=True, ars_delay=1.0, phase_deg=90.0)
    d = product(**kw, dynamic_tension_limit="derived", criteria="engineering")
    e = er.reference_force_balance(**kw)
    for name in ("min_clearance", "highest_piston_displacement", "lowest_piston_displacement"):
        assert float(d[name]) == pytest.approx(e[name], abs=LENGTH), name
    for name in ("max_tensioner_force", "min_tensioner_force", "release_force"):
        assert float(d[name]) == pytest.approx(e[name], abs=FORCE), name
    assert str(d.failed_checks.item()) == e["failed_checks"]
    for k in er.CHECKS:
        assert bool(d[f"pass_{k}"]) == e[f"pass_{k}"], k


def test_R8_4_D_locked_riser_holds_its_stroke_exactly():
    # phase 0, no drag, no mud, heave on, stroke limits (-8, +20): lock at 11.2963 s at
    # 8.995444 m; xp frozen there, the reaction band 8.6323..10.0656 MN (with the ringing)
    d = product(**LOCK, drag=False, stroke_limits=(-8.0, 20.0), keep_time_series=True, **NO_MUD)
    t_L = float(d.time_of_lock)
    assert t_L == spec("11.2963", TIME)
    assert float(d.lock_piston_displacement) == spec("8.995444", LENGTH)
    assert int(d.lock_slips) == 0 and not bool(d.stroke_out)
    after = d.time > t_L + 0.01
    xp = d.piston_displacement.where(after, drop=True).values
    assert np.abs(xp - float(d.lock_piston_displacement)).max() < 1e-9
    force = d.tensioner_force.where(after, drop=True).values
    assert force.min() == spec("8.6323", FORCE, MN)
    assert force.max() == spec("10.0656", FORCE, MN)


def _mean(d, name: str, lo: float, hi: float) -> float:
    return float(d[name].sel(time=slice(lo, hi)).mean())


def test_R8_4_E_post_lock_equilibrium():
    # no heave, no mud, drag on, 60 s, (-8, +20): the analytic settled clearance 11.054232 m
    # against the simulated mean over 50-60 s (11.054925 m: the ringing decays by drag)
    d = product(
        **LOCK,
        heave_amplitude=0.0,
        stroke_limits=(-8.0, 20.0),
        duration=60.0,
        recoil_window=60.0,
        keep_time_series=True,
        **NO_MUD,
    )
    assert float(d.time_of_lock) == spec("12.2783", TIME)
    assert float(d.settled_clearance_mean) == spec("11.054232", LENGTH)
    assert _mean(d, "clearance", 50.0, 60.0) == spec("11.054925", LENGTH)
    assert _mean(d, "tensioner_force", 50.0, 60.0) == spec("9.338977", FORCE, MN)


def test_R8_4_F_post_isolation_equilibrium():
    # no heave, no mud, no drag, ARS both, 60 s: isolation at 1 s at 0.804969 m, the force
    # continuous; settled 3.535288 m analytic against 3.535338 m simulated
    d = product(
        **ISOLATE,
        ars_direction="both",
        heave_amplitude=0.0,
        drag=False,
        duration=60.0,
        recoil_window=60.0,
        keep_time_series=True,
        **NO_MUD,
    )
    assert float(d.time_of_isolation) == spec("1.000", TIME)
    assert float(d.isolation_piston_displacement) == spec("0.804969", LENGTH)
    assert float(d.settled_piston_displacement) == spec("3.535288", LENGTH)
    assert _mean(d, "piston_displacement", 50.0, 60.0) == spec("3.535338", LENGTH)
    # the force is continuous at the isolation (only its stiffness changes): its step over
    # the 1 ms series at t = 1 s is no larger than its neighbours'
    fine = product(**ISOLATE, ars_direction="both", heave_amplitude=0.0, drag=False,
                   duration=1.1, time_step=1e-3, keep_time_series=True, **NO_MUD)  # fmt: skip
    steps = np.abs(np.diff(fine.unfloored_tensioner_force.sel(time=slice(0.995, 1.005)).values))
    assert steps.max() < 1.5 * np.median(steps)


def test_R8_4_G_pre_release_phase():
    # delay -1 s: the pre-release interval with the LMRP clamped; release force 6.414068 MN
    # (E5's 6.428234 neglects the heave acceleration)
    d = product(**ROWS["none d=-1"])
    assert float(d.release_force) == spec("6.414068", FORCE, MN)
    assert float(d.time_of_ars_closure) == pytest.approx(-1.0, abs=1e-12)


def test_R8_4_H_unit_loss_statics():
    d = product(
        **ARS,
        ars_direction="both",
        units_lost_at_eds=1,
        heave_amplitude=0.0,
        drag=False,
        duration=60.0,
        recoil_window=60.0,
        keep_time_series=True,
        **NO_MUD,
    )
    assert float(d.settled_piston_displacement) == printed("6.269391")
    assert _mean(d, "piston_displacement", 50.0, 60.0) == spec("6.265649", LENGTH)


# --------------------------------------------------------------------------------------
# Outcomes independent of the step, the duration and the batch
# --------------------------------------------------------------------------------------
OUTCOMES = ("safe", "failed_checks", "lock_slips", "top_out_arrival", "end_state_reached")


def test_verdicts_do_not_depend_on_the_tolerance_nor_the_duration():
    samples = {"phase_deg": [0.0, 90.0, 180.0, 270.0], "ars_delay": [-1.0, 0.0, 1.0, 0.5]}
    kw = dict(formulation="force_balance", anti_recoil=True, ars_end_state="lock")
    base = recoil_uq.simulate(samples, duration=30.0, **kw)
    finer = recoil_uq.simulate(samples, duration=30.0, tolerance=1e-8, **kw)
    longer = recoil_uq.simulate(samples, duration=60.0, recoil_window=30.0, **kw)
    for name in OUTCOMES:
        assert (base[name].values == finer[name].values).all(), name
        assert (base[name].values == longer[name].values).all(), name
    assert np.allclose(base.time_of_lock, finer.time_of_lock, atol=TIME, equal_nan=True)


def test_a_down_stroke_stroke_out_is_located():
    # issue 19: half the Wang & Gao tension at 3000 m drives the piston to -24.9 m
    d = recoil_uq.simulate(
        {"water_depth": [3000.0], "top_tension_ratio": [0.5]},
        formulation="force_balance",
        tension_basis="wang_gao_2019",
    ).isel(sample=0)
    assert float(d.lowest_piston_displacement) < -8.0
    assert bool(d.stroke_out) and not bool(d.pass_stroke_down)
    assert 0.0 < float(d.time_of_stroke_out) < 30.0


# --------------------------------------------------------------------------------------
# Bad input
# --------------------------------------------------------------------------------------
def test_units_lost_must_leave_a_unit():
    with pytest.raises(ValueError, match="units_lost_at_eds"):
        product(**ARS, units_lost_at_eds=6)


def test_rig_keywords_are_force_balance_only():
    with pytest.raises(ValueError, match="ars_end_state"):
        recoil_uq.simulate({"phase_deg": [0.0]}, ars_end_state="lock")


def test_a_negative_delay_beyond_the_arm_time_is_a_per_sample_failure():
    ds = recoil_uq.simulate(
        {"ars_delay": [-1.0, -4.0]},
        formulation="force_balance",
        anti_recoil=True,
        parameters={"max_arm_time": 2.0},
    )
    assert ds.status.values[0] == "ok"
    assert ds.status.values[1] != "ok" and "ars_delay" in str(ds.status.values[1])


def test_an_accumulator_emptied_by_the_stroke_is_refused():
    with pytest.raises(ModelError, match="accumulator_gas_volume"):
        product(**ISOLATE, params={"accumulator_gas_volume": 0.01})


def test_irregular_heave_settles_on_the_significant_amplitude():
    # the settled state of a sea state takes A = Hs_x/2 = 2σ and ω = 2π/Tp (a property of the
    # sea state, docs/engineering.md §7.2), so its verdicts do not grow with the run
    sea = {
        "significant_wave_height": [5.0, 5.0, 6.0],
        "peak_period": [12.0, 16.0, 10.0],
        "wave_seed": [1.0, 2.0, 3.0],
    }
    kw = dict(formulation="force_balance", heave="irregular", rao="generic_drillship_beam")
    runs = [recoil_uq.simulate(sea, duration=d, recoil_window=30.0, **kw) for d in (60.0, 120.0)]
    for name in ("settled_stroke_amplitude", "settled_clearance_amplitude", "failed_checks"):
        assert (runs[0][name].values == runs[1][name].values).all(), name
    regular = recoil_uq.simulate(
        {
            "heave_amplitude": runs[0].significant_heave.values / 2.0,
            "heave_frequency": 2.0 * np.pi / np.array(sea["peak_period"]),
        },
        formulation="force_balance",
    )
    np.testing.assert_allclose(
        runs[0].settled_stroke_amplitude_undamped, regular.settled_stroke_amplitude_undamped,
        rtol=1e-12,
    )  # fmt: skip


def test_the_settled_state_of_a_sample_does_not_depend_on_its_batch():
    # R10.2: the damped amplitude's bisection stops per sample (it once stopped when the
    # whole batch had converged: 4.4e-8 m apart alone and in a batch of six)
    samples = {
        "phase_deg": [0.0, 60.0, 120.0, 180.0, 240.0, 300.0],
        "heave_amplitude": [1.0, 2.0, 3.0, 4.0, 2.5, 1.5],
        "ars_orifice_diameter": [0.0508, 0.0762, 0.1016, 0.0762, 0.1524, 0.0635],
    }
    kw = dict(formulation="force_balance", anti_recoil=True, duration=5.0)
    batch = recoil_uq.simulate(samples, **kw)
    names = [k for k in batch.data_vars if k.startswith("settled_")]
    for i in range(6):
        alone = recoil_uq.simulate({k: v[i : i + 1] for k, v in samples.items()}, **kw)
        for name in names:
            np.testing.assert_array_equal(alone[name].values, batch[name].values[i : i + 1])
