"""The independent rig-step oracle (tests/support/rig_reference.py) against the sanity values,
verdicts and oracles of ``/work/shared/model-spec-rig.md`` (R8, and the numbers printed in
R1-R4).

Every test names its source. Tolerances:

- a spec value printed with d decimals is met to half a unit of its last digit (``printed``):
  8.838 m means |x - 8.838| <= 5e-4 m, 2.6881 MN means 5e-5 MN;
- oracle residuals use the spec's measured figure (or a stated bound, with the reason).

Readings (also in the module docstring of ``rig_reference``):

- R8.2's "ARS energy" of the lock rows is the energy over the result window ``[0, t_w]``
  (``ars_energy_rig``): ``lock d=+2`` 9.804 MJ and ``lock, phase 90`` 58.333 MJ are
  reproduced that way, while E's ``ars_energy`` over ``[0, duration]`` (R1.5: E's outputs
  keep E's window) is 16.838 and 58.372 MJ; the rows that reach ``t_w = 30 s`` agree both
  ways.
- R8.4's "simulated mean(50-60 s)" (oracles E, F, H) is the arithmetic mean of the 0.01 s
  output grid on [50, 60] s, both ends included: this reproduces all four printed means to
  their digits (a trapezoidal mean differs by 1-2e-5 m, beyond the last digit).
- R8.4 G's ``|u(0) - E5|`` and ``|v(0) - E5|`` are max-abs norms over the three blocks.

This file imports nothing from ``recoil_uq``: it checks the oracle, not the product.
"""

from __future__ import annotations

import functools
import math

import engineering_reference as er
import numpy as np
import pytest
import rig_reference as rr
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

MN, KN = 1e6, 1e3
KIPS = rr.KIPS


@functools.cache
def _solve(items: tuple, params: tuple):
    return rr.reference_rig(dict(params) or None, **dict(items))


def run(params=None, **kw):
    """Cached reference run: the rows, verdicts and oracles share their solutions."""
    return _solve(tuple(sorted(kw.items())), tuple(sorted((params or {}).items())))


def grid_mean(r, column: str, lo: float, hi: float, dt: float = 0.01) -> float:
    """Mean of a quantity over the output grid ``lo, lo + dt, ..., hi`` (R8.4 E, F, H)."""
    sol = r["solution"]
    ts = lo + dt * np.arange(round((hi - lo) / dt) + 1)
    return float(np.mean([sol.point(t)[rr.QUANTITIES.index(column)] for t in ts]))


# --------------------------------------------------------------------------------------
# R8.1 derived values and the numbers printed in R1-R3, R5 (no integration)
# --------------------------------------------------------------------------------------
def test_R8_1_derived_values():
    m = rr.rig_model(**ARS)
    assert m.T_min == printed("15.769599", MN)
    assert m.T_min / KIPS == printed("3545.1")
    assert m.DTL == printed("20.016997", MN)
    assert m.rig.setting_dtl_fraction * m.DTL == printed("18.015298", MN)
    assert m.F_hi == printed("19.016147", MN)
    assert m.fb.K == printed("727.3373", KN)
    assert m.K_iso == printed("2139.9516", KN)
    assert m.K_iso / m.fb.K == printed("2.942172")
    assert 1.0 + 2.0 * m.fb.K / m.fb.Kr == printed("1.2298")
    one_out = rr.rig_model(**ARS, units_lost_at_eds=1)
    assert one_out.R_after == printed("3.799968", MN)
    assert one_out.R_after / (one_out.phi * one_out.fb.K) == printed("6.269391")


def test_R1_R2_printed_values():
    m = rr.rig_model(**ARS)
    # R2.1: T_SRmin and T_min; R1.2: the rating and the derived fallback
    assert m.T_SRmin == printed("11.827200", MN)
    assert m.unit_dtl == printed("3.336166", MN)
    derived = rr.rig_model(**ARS, dynamic_tension_limit="derived")
    assert derived.DTL == printed("17.521777", MN)
    assert (derived.fallbacks, m.fallbacks) == ("dtl", "")
    assert rr.rig_model(dynamic_tension_limit=1.5e7).DTL == 1.5e7
    # R1.4: orifice law and the crew's opening; R1.1: V_apv
    assert m.fb.c_res == printed("2.897150", MN)
    assert m.ars_opening == pytest.approx(25.0)
    assert m.fb.Vh0 - m.V_acc == printed("4.0")
    # R1.1: V_acc + Ar s_down > 0 needs V_acc > 1.638 m^3 with -8 m
    assert -m.fb.Ar * m.fb.s_down == printed("1.638")
    with pytest.raises(ValueError, match="accumulator_gas_volume"):
        rr.rig_model({"accumulator_gas_volume": 1.63}, **ARS)
    rr.rig_model({"accumulator_gas_volume": 1.64}, **ARS)


@pytest.mark.parametrize(
    "kw, margin",
    [
        (dict(), "0"),  # ratio 1: exactly 0 (same function)
        (dict(tension_basis=3550 * KIPS), "21.6"),
        (dict(top_tension_ratio=0.97), "-473"),
    ],
)
def test_R2_2_tension_setting(kw, margin):
    value, limit, got = rr.tension_setting(rr.rig_model(**kw))
    if margin == "0":
        assert got == 0.0
    else:
        assert got == printed(margin, KN)


def test_R1_5_R2_2_no_admissible_setting_at_3000_m_1800():
    m = rr.rig_model(mud_density=1800.0)
    assert m.T_min / KIPS == printed("4190.6")
    assert m.T_min == printed("18.64", MN)
    assert m.rig.setting_dtl_fraction * m.DTL / KIPS == printed("4050")
    assert m.rig.setting_dtl_fraction * m.DTL == printed("18.02", MN)
    assert rr.tension_setting(m)[2] < 0.0


def test_R5_1_operating_tension_rows():
    # T_op = ceil(T_min / 10 kips) 10 kips; levels {T_op, T_op + 100 kips, ...} <= 0.9 DTL
    f_dtl = 0.9 * 6 * 750.0
    for depth, mud, t_op, levels in (
        (1500.0, 1400.0, 1970, 21),
        (3000.0, 1400.0, 3550, 6),
        (1500.0, 1800.0, 2290, 18),
        (3000.0, 1800.0, 4200, 0),
    ):
        m = rr.rig_model(water_depth=depth, mud_density=mud)
        got = 10 * math.ceil(m.T_min / KIPS / 10 - 1e-12)
        assert got == t_op
        assert len([k for k in range(100) if t_op + 100 * k <= f_dtl]) == levels


def test_R3_1_connected_trigger_margins():
    # v_trig - A w/(1 + 2K/Kr) for "velocity", x_trig - A/(1 + 2K/Kr) for "stroke", NaN for
    # "eds" (regular heave: max|x0'| = A w, max|x0| = A)
    fb = rr.rig_model(**ARS).fb
    a = 1.0 + 2.0 * fb.K / fb.Kr
    v = run(**ARS, ars_trigger="velocity", ars_end_state="lock")
    assert v["trigger_margin_connected"] == pytest.approx(2.0 - fb.A * fb.omega / a, abs=1e-12)
    s = run(**ARS, ars_trigger="stroke", ars_end_state="isolate", ars_delay=0.5)
    assert s["trigger_margin_connected"] == pytest.approx(2.0 - fb.A / a, abs=1e-12)
    assert math.isnan(run(**ARS)["trigger_margin_connected"])


#: V_acc = 1.5 m^3 (the numbers R3.3, R4.2 and R8.4 F quote for it) breaks R1.1's rule
#: V_acc + Ar s_down > 0 at -8 m (1.638 m^3); K_iso does not depend on the stroke limits,
#: so these models are built with (-7, +8) m.
V_ACC_15 = dict(params={"accumulator_gas_volume": 1.5}, stroke_limits=(-7.0, 8.0))


def test_R3_3_isolated_stiffness_with_V_acc_1_5():
    m = rr.rig_model(**V_ACC_15, **ISOLATE)
    assert m.K_iso / m.fb.K == printed("3.913259")
    assert m.K_iso == printed("2846.259", KN)


def test_R3_5_R4_2_settled_periods():
    # fixed-top 2-DOF 2.59 / 0.913 s dry, 2.42 / 0.85 s submerged (R3.5)
    dry = rr.settled_lock(rr.rig_model(**LOCK), 8.0)["periods"]
    assert (dry[0], dry[1]) == (printed("2.59"), printed("0.913"))
    sub = rr.settled_lock(rr.rig_model(**LOCK, inertia="submerged"), 8.0)["periods"]
    assert (sub[0], sub[1]) == (printed("2.42"), printed("0.85"))
    # soft hang-off: 8.118 s, one unit out 8.840 s, isolated (V_acc 1.5) 4.537 s (R4.2)
    m = rr.rig_model(**ARS)
    assert rr.settled_soft(m, m.fb.f_gas, m.fb.c_res)["T_n"] == printed("8.118")
    m1 = rr.rig_model(**ARS, units_lost_at_eds=1)
    assert rr.settled_soft(m1, m1.fb.f_gas, m1.fb.c_res)["T_n"] == printed("8.840")
    mi = rr.rig_model(**V_ACC_15, **ISOLATE)
    iso = rr.settled_soft(mi, lambda x: (mi.fb.T_set - mi.K_iso * x, mi.K_iso), mi.fb.c_res)
    assert iso["T_n"] == printed("4.537")


def test_R4_2_harmonic_balance_by_bisection():
    # base case, A = 4 m: at T = 10 s the fixed-point iteration oscillates, the bisection
    # root is still a_p = g(a_p); at T = 20 s the iteration converges to the same root
    for period, converges in ((10.0, False), (20.0, True)):
        m = rr.rig_model(**ARS, heave_amplitude=4.0, heave_frequency=2.0 * math.pi / period)
        st = rr.settled_soft(m, m.fb.f_gas, m.fb.c_res)

        def g(a, m=m, st=st):
            fb, Kr, k, w = m.fb, m.fb.Kr, st["k_top"], m.fb.omega
            K = np.array([[k + Kr, -Kr, 0.0], [-Kr, 2.0 * Kr, -Kr], [0.0, -Kr, Kr]])
            c = 4.0 / (3.0 * math.pi) * fb.c_res * w * a
            Z = K - w * w * np.diag(fb.m) + 1j * w * np.diag([c, 0.0, 0.0])
            U = np.linalg.solve(Z, np.array([(k + 1j * w * c) * fb.A, 0.0, 0.0]))
            return abs(U[0] - fb.A)

        assert st["a_p"] - g(st["a_p"]) == pytest.approx(0.0, abs=2e-6)
        a = 0.0
        history = []
        for _ in range(50):
            a = g(a)
            history.append(a)
        spread = max(history[-10:]) - min(history[-10:])
        assert (spread < 1e-6) == converges
        if converges:
            assert history[-1] == pytest.approx(st["a_p"], abs=2e-6)


def test_open_item_1_top_out_energy_scale():
    # a 0.5 m/s limit is 141 kJ on sum m = 1.13e6 kg
    m = rr.rig_model(**ARS)
    assert sum(m.fb.m) == printed_e("1.13e6")
    assert 0.5 * sum(m.fb.m) * 0.5**2 == printed("141", KN)


# --------------------------------------------------------------------------------------
# R8.2 sanity table
# --------------------------------------------------------------------------------------
def _end_state_time_and_stroke(r, kw):
    if kw.get("ars_end_state") == "isolate":
        return r["time_of_isolation"], r["isolation_piston_displacement"]
    return r["time_of_lock"], r["lock_piston_displacement"]


@pytest.mark.parametrize("variant", list(TABLE))
def test_R8_2_sanity_row(variant):
    kw = ROWS[variant]
    r = run(**kw)
    (xp_w, xp_d, t_w, t_es, xp_es, xp_set, a_p, a_u, near, v_top, t_top, v3, cmin, c_set, a_c,
     f_unit, f_min, te, depth, reached, note, failed) = TABLE[variant]  # fmt: skip
    assert r["highest_piston_displacement_rig"] == printed(xp_w)
    assert r["highest_piston_displacement"] == printed(xp_d)
    assert r["t_w"] == printed(t_w)
    t, x = _end_state_time_and_stroke(r, kw)
    if t_es is None:
        assert math.isnan(t) and math.isnan(x)
    else:
        assert (t, x) == (printed(t_es), printed(xp_es))
    assert r["settled_piston_displacement"] == printed(xp_set)
    assert r["settled_stroke_amplitude"] == printed(a_p)
    assert r["settled_stroke_amplitude_undamped"] == printed(a_u)
    assert r["settled_near_resonance"] is near
    if v_top is None:
        assert not r["top_out_arrival"] and r["top_out_speed"] == 0.0
    else:
        assert r["top_out_arrival"]
        assert (r["top_out_speed"], r["time_of_top_out"]) == (printed(v_top), printed(t_top))
    assert r["max_lmrp_up_velocity_rig"] == printed(v3)
    assert r["min_clearance_rig"] == printed(cmin)
    assert r["settled_clearance_mean"] == printed(c_set)
    assert r["settled_clearance_amplitude"] == printed(a_c)
    assert r["max_unit_force"] == printed(f_unit, MN)
    assert r["min_tensioner_force_rig"] == printed(f_min, MN)
    assert r["min_effective_tension_rig"] == printed(te, MN)
    assert r["depth_of_min_effective_tension_rig"] == depth
    assert (r["end_state_reached"], r["end_state_note"]) == (reached, note)
    assert r["failed_checks"] == failed


@pytest.mark.parametrize("variant", list(LOCK_ROWS))
def test_R8_2_lock_rows(variant):
    r = run(**ROWS[variant])
    energy, slips, x_last, rmin, rmax, margin = LOCK_ROWS[variant]
    assert r["ars_energy_rig"] == printed(energy, MN)  # over [0, t_w]: see the docstring
    assert r["lock_slips"] == slips
    if x_last is None:
        assert math.isnan(r["lock_piston_displacement_last"])
        assert math.isnan(r["settled_reaction_min"]) and math.isnan(r["margin_settled_lock"])
        assert r["pass_settled_lock"]  # not applicable: settled end state "none" (R4.3)
    else:
        assert r["lock_piston_displacement_last"] == printed(x_last)
        assert r["settled_reaction_min"] == printed(rmin, MN)
        assert r["settled_reaction_max"] == printed(rmax, MN)
        assert r["margin_settled_lock"] == printed(margin, MN)


def test_R8_2_energy_windows_of_the_lock_rows():
    # the rows that reach t_w = 30 s: the same energy over [0, t_w] and [0, duration];
    # lock d=+2 keeps dissipating after its arrival at 2.74 s (E's window, R1.5)
    for variant in ("lock d=-1", "lock d=+0", "lock, 1 unit out"):
        r = run(**ROWS[variant])
        assert r["ars_energy"] == r["ars_energy_rig"]
    r = run(**ROWS["lock d=+2"])
    assert r["ars_energy"] == printed("16.838", MN)


def test_R8_2_effective_tension_of_the_base_damper():
    # base + ARS (none, d 0) over [0, t_w]: L/3, 2L/3, LMRP [MN]; E7 over [0, 30]
    r = run(**ARS)
    assert r["min_effective_tension_L3"] == printed("4.7074", MN)
    assert r["min_effective_tension_2L3"] == printed("1.3888", MN)
    assert r["min_effective_tension_LMRP"] == printed("0.2946", MN)
    assert r["min_effective_tension"] == printed("1.3888", MN)
    assert r["depth_of_min_effective_tension"] == 2000.0


def test_R8_2_margins_of_the_base_lock():
    want = {
        "tension_setting": "0.0",
        "clearance": "4.2372",
        "top_out": "0.5",
        "stroke_down": "7.5063",
        "max_unit_tension": "0.6480",
        "min_tension": "7.6468",
        "effective_tension": "0.2946",
        "connected_tension": "5.4224",
        "lmrp_velocity": "0.5272",
        "settled_stroke": "0.1017",
        "settled_clearance": "4.4245",
        "settled_lock": "8.8424",
    }
    forces = {"max_unit_tension", "min_tension", "effective_tension", "connected_tension"}
    r = run(**LOCK)
    for k, v in want.items():
        scale = MN if k in forces | {"settled_lock"} else 1.0
        assert r[f"margin_{k}"] == printed(v, scale), k
    assert r["margin_tension_setting"] == 0.0 and r["margin_top_out"] == 0.5


# --------------------------------------------------------------------------------------
# R8.3 verdicts
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("variant", list(VERDICTS))
def test_R8_3_verdicts(variant):
    r = run(**ROWS[variant])
    fails = VERDICTS[variant]
    assert r["failed_checks"] == ",".join(fails)
    assert r["safe"] is (not fails)
    for k, vm in fails.items():
        assert not r[f"pass_{k}"]
        if vm is None:  # NaN value: an arrival before an end state (R4.3)
            assert math.isnan(r[f"value_of_{k}"]) and math.isnan(r[f"margin_{k}"])
            assert r["settled_stroke_extreme"] != r["settled_stroke_extreme"]
        else:
            assert r[f"value_of_{k}"] == printed_e(vm[0]), k
            assert r[f"margin_{k}"] == printed_e(vm[1]), k


def test_R8_3_engineering_verdicts_and_the_statements():
    # the E8 verdicts of the table: ARS off "stroke_up, lmrp_velocity"; damper "stroke_up"
    off, damper = run(), run(**ARS)
    assert off["check_tables"]["engineering"]["failed_checks"] == "stroke_up,lmrp_velocity"
    assert damper["check_tables"]["engineering"]["failed_checks"] == "stroke_up"
    assert damper["stroke_out_speed"] == printed("0.204")
    assert damper["time_of_stroke_out"] == printed("23.37")
    # ARS off: the other checks over [0, 2.44 s] pass
    assert off["t_w"] == printed("2.44")
    # the base lock's settled stroke margin is thin: +0.10 m
    assert run(**LOCK)["margin_settled_stroke"] == printed("0.10")
    assert run(**ROWS["none, 1 unit out"])["overpull_after_eds"] == printed("3.80", MN)
    # R1.5: the phase-90 ARS row (F_T max 18.38 MN) passes the per-unit rating now
    p90 = run(**ROWS["lock, phase 90"])
    assert p90["max_tensioner_force"] == printed("18.38", MN) and p90["pass_max_unit_tension"]
    # R4.3: the damper's continuation is 0.43 m above the stop for the last 6.6 s (0.43
    # rounds the printed 8.425 - 8; the unrounded 0.4246 m rounds to 0.42)
    assert damper["highest_piston_displacement"] - 8.0 == printed("0.425")
    assert 30.0 - damper["t_w"] == printed("6.6")


def test_R8_3_the_pre_phase_unloading_bound():
    # R3.1: at phases with xp' > 0 before unlatch the throttle unloads the riser by up to
    # c_res xp'^2 (about 3.7 MN): the quasi-static stroke rate is A w/(1 + 2K/Kr)
    fb = rr.rig_model(**ARS).fb
    rate = fb.A * fb.omega / (1.0 + 2.0 * fb.K / fb.Kr)
    assert fb.c_res * rate**2 == printed("3.7", MN)


# --------------------------------------------------------------------------------------
# R8.4 oracles
# --------------------------------------------------------------------------------------
E_LENGTHS = (
    "max_clearance",
    "min_clearance",
    "final_clearance",
    "highest_piston_displacement",
    "lowest_piston_displacement",
    "time_of_max_clearance",
    "time_of_min_clearance",
    "time_of_stroke_out",
    "stroke_out_speed",
    "max_lmrp_up_velocity",
    "time_of_first_fall",
)
E_FORCES = (
    "max_tensioner_force",
    "min_tensioner_force",
    "min_effective_tension",
    "connected_effective_tension",
    "release_force",
)


def test_R8_4_C_end_state_none_reproduces_the_engineering_formulation():
    # measured: 7.047e-08 m (lengths/velocities/times) and 0.094 N; R1.5: with E's inputs
    # (derived DTL) criteria="engineering" gives E8's table
    kw = dict(anti_recoil=True, ars_delay=1.0, phase_deg=90.0)
    r = run(**kw, dynamic_tension_limit="derived", criteria="engineering")
    e = er.reference_force_balance(**kw)
    ts = np.linspace(0.0, 30.0, 3001)
    assert np.abs(r["solution"](ts)[:6] - e["solution"](ts)[:6]).max() < 7.1e-8
    assert max(abs(r[k] - e[k]) for k in E_LENGTHS) < 7.1e-8
    assert max(abs(r[k] - e[k]) for k in E_FORCES) < 0.1
    assert r["ars_energy"] == pytest.approx(e["ars_energy"], abs=0.1)
    for k in er.CHECKS:  # margins as their values: 7.1e-8 in m and m/s, 0.1 N in force
        assert r[f"limit_{k}"] == e[f"limit_{k}"]
        tolerance = 0.1 if k.endswith("tension") else 7.1e-8  # the four force checks
        assert r[f"margin_{k}"] == pytest.approx(e[f"margin_{k}"], abs=tolerance), k
        assert r[f"pass_{k}"] == e[f"pass_{k}"]
    assert r["failed_checks"] == e["failed_checks"]
    assert r["criteria"] == "engineering" and r["rig_data_fallbacks"] == "dtl"


def _locked_segment_start(r):
    """(t_L, state just after the engagement, x_L) of the first lock."""
    t_L, x_L = r["locks"][0]
    sol = r["solution"]
    i = next(k for k, seg in enumerate(sol.segments) if seg[0] == t_L)
    return t_L, sol.segments[i][2](t_L), x_L


@pytest.mark.slow
def test_R8_4_D_locked_riser_against_the_exact_modal_solution():
    # phase 0, no drag, no mud, heave on, stroke limits (-8, +20): lock at 11.2963 s,
    # xp_L 8.995444 m; |xp - xp_L| 6.93e-14 m, |u3 - exact| 1.67e-9 m, |R_L - exact|
    # 8.29e-3 N; R_L range 8.6323..10.0656 MN (W_tot 9.3414)
    r = run(**LOCK, drag=False, stroke_limits=(-8.0, 20.0), **NO_MUD)
    assert (r["time_of_lock"], r["lock_piston_displacement"]) == (
        printed("11.2963"),
        printed("8.995444"),
    )
    assert r["lock_slips"] == 0 and not r["stroke_out"]
    t_L, y_L, x_L = _locked_segment_start(r)
    ts = np.linspace(t_L, 30.0, 3001)
    exact = rr.locked_modal_exact(r["model"], t_L, y_L, x_L, ts)
    sol = r["solution"]
    q = np.array([sol.point(t) for t in ts])
    x0 = np.array([r["model"].heave(t)[0] for t in ts])
    assert np.abs(q[:, 0] - x_L).max() <= 6.93e-14
    assert np.abs(sol(ts)[0] - x0 - x_L).max() <= 6.93e-14  # the integrated top too
    assert np.abs(sol(ts)[2] - exact["u3"]).max() <= 1.67e-9
    RL = q[:, rr.QUANTITIES.index("RL")]
    assert np.abs(RL - exact["R_L"]).max() <= 8.29e-3
    assert (RL.min(), RL.max()) == (printed("8.6323", MN), printed("10.0656", MN))
    assert r["model"].fb.W_tot == printed("9.3414", MN)


@pytest.mark.slow
def test_R8_4_E_post_lock_equilibrium():
    # no heave, no mud, drag on, 60 s, (-8, +20): lock at 12.2783 s, xp_L 9.023096;
    # settled clearance 11.054232 m analytic vs 11.054925 m simulated mean(50-60 s);
    # reaction mean 9.338977 MN vs W_tot 9.341365 MN; max|xp - xp_L| 0
    r = run(**LOCK, heave_amplitude=0.0, stroke_limits=(-8.0, 20.0), duration=60.0, **NO_MUD)
    assert (r["time_of_lock"], r["lock_piston_displacement"]) == (
        printed("12.2783"),
        printed("9.023096"),
    )
    assert r["settled_clearance_mean"] == printed("11.054232")
    assert grid_mean(r, "c", 50.0, 60.0) == printed("11.054925")
    assert grid_mean(r, "RL", 50.0, 60.0) == printed("9.338977", MN)
    assert r["model"].fb.W_tot == printed("9.341365", MN)
    t_L, _, x_L = _locked_segment_start(r)
    sol = r["solution"]
    assert max(abs(sol.point(t)[0] - x_L) for t in np.linspace(t_L, 60.0, 501)) == 0.0


@pytest.mark.slow
def test_R8_4_F_post_isolation_equilibrium():
    # no heave, no mud, no drag, ARS both, 60 s: isolation at 1.000 s, xp_i 0.804969 m,
    # force jump 0 N, K_iso 2139.952 kN/m; settled 3.535288 analytic vs 3.535338 simulated
    r = run(
        **ISOLATE, ars_direction="both", heave_amplitude=0.0, drag=False, duration=60.0, **NO_MUD
    )
    assert r["time_of_isolation"] == printed("1.000")
    assert r["isolation_piston_displacement"] == printed("0.804969")
    sol, t_i = r["solution"], r["time_of_isolation"]
    i = next(k for k, seg in enumerate(sol.segments) if seg[0] == t_i)
    ft = rr.QUANTITIES.index("FT")
    jump = sol.point(t_i, i)[ft] - sol.point(t_i, i - 1)[ft]
    assert jump == 0.0
    assert r["K_iso"] == printed("2139.952", KN)
    assert r["settled_piston_displacement"] == printed("3.535288")
    assert grid_mean(r, "xp", 50.0, 60.0) == printed("3.535338")
    # closed form xp_set = x_i + (phi F(x_i) - W_tot)/(phi K_iso) (R8.4 summary); with
    # V_acc 1.5 m^3: 2.857752 m (printed with the earlier volume rule; same for this law)
    m, x_i = r["model"], r["isolation_piston_displacement"]
    F_i = m.fb.f_gas(x_i)[0]
    assert x_i + (F_i - m.fb.W_tot) / m.K_iso == pytest.approx(
        r["settled_piston_displacement"], abs=1e-12
    )
    m15 = rr.rig_model(**V_ACC_15, **ISOLATE)
    assert x_i + (F_i - m.fb.W_tot) / m15.K_iso == printed("2.857752")


def test_R8_4_G_pre_release_phase():
    # delay -1 s, 'up', phase 0: |u(0) - E5| 3.465e-03 m, |v(0) - E5| 3.160e-03 m/s,
    # release force 6.414068 MN (E5: 6.428234)
    r = run(**ROWS["none d=-1"])
    m = r["model"]
    y0, e5 = r["record"].y0, m.connected_state(0.0)
    assert np.abs(y0[:3] - e5[:3]).max() == printed_e("3.465e-03")
    assert np.abs(y0[3:6] - e5[3:6]).max() == printed_e("3.160e-03")
    assert r["release_force"] == printed("6.414068", MN)
    assert m.fb.R == printed("6.428234", MN)
    # the pre-release interval belongs to the tensioner-force checks only
    assert r["initial_piston_displacement"] == pytest.approx(y0[0] - m.heave(0.0)[0], abs=0)
    assert r["solution"].segments[0][0] == -1.0


@pytest.mark.slow
def test_R8_4_H_unit_loss_statics():
    # no heave, no mud, no drag, ARS both, none, 60 s: xp_set 6.269391 m analytic
    # (R'/(5/6 K)) vs simulated mean(50-60 s) 6.265649 m
    r = run(
        **ARS,
        ars_direction="both",
        units_lost_at_eds=1,
        heave_amplitude=0.0,
        drag=False,
        duration=60.0,
        **NO_MUD,
    )
    assert r["settled_piston_displacement"] == printed("6.269391")
    assert r["overpull_after_eds"] / (5.0 / 6.0 * r["tensioner_stiffness"]) == printed("6.269391")
    assert grid_mean(r, "xp", 50.0, 60.0) == printed("6.265649")


@pytest.mark.slow
def test_open_item_3_damper_ratchet_over_60_s():
    # base none d=0 over 60 s: mean xp 7.59 m over 40-60 s against the analytic 8.838 m
    r = run(**ARS, duration=60.0)
    assert grid_mean(r, "xp", 40.0, 60.0) == printed("7.59")
    assert r["simulated_end_mean_xp"] == printed("7.59")
    assert r["settled_piston_displacement"] == printed("8.838")


# --------------------------------------------------------------------------------------
# The rig options R8 prints no number for: self-consistency of the reference
# --------------------------------------------------------------------------------------
SLIPS = dict(params={"lock_relief_fraction": 0.54, "lock_floor_force": 9.7e6}, **LOCK)


def _q(r, t, name, seg=None):
    return r["solution"].point(t, seg)[rr.QUANTITIES.index(name)]


def test_velocity_trigger():
    # R3.1: t_v = first upward crossing of xp' = v_trig after t = 0; t_c = t_v + ars_delay
    r = run(**LOCK, ars_trigger="velocity", ars_trigger_velocity=1.5, ars_delay=0.3)
    t_v = r["time_of_ars_trigger"]
    assert 0.0 < t_v < 2.0 and r["time_of_ars_closure"] == t_v + 0.3
    assert _q(r, t_v, "xpd") == pytest.approx(1.5, abs=1e-9)
    assert max(_q(r, t, "xpd") for t in np.linspace(0.0, t_v, 200)[:-1]) < 1.5
    m = r["model"]
    assert m.c_v(t_v + 0.3 - 1e-9, r["solution"].mode_at(t_v + 0.3 - 1e-9)) == 0.0
    assert r["t_trigger"] == t_v and r["t_closure"] == r["time_of_ars_closure"]


def test_stroke_trigger_already_above_at_release():
    # R3.1: t_s = 0 if xp(0) is already above x_trig (phase 270: xp(0) = +3.594 m)
    r = run(**ISOLATE, ars_trigger="stroke", phase_deg=270.0, ars_delay=0.5)
    assert r["initial_piston_displacement"] == printed("3.594029")
    assert r["time_of_ars_trigger"] == 0.0 and r["time_of_ars_closure"] == 0.5
    assert r["time_of_isolation"] == 1.5


def test_stroke_trigger_crossing():
    r = run(**ARS, ars_trigger="stroke", ars_end_state="isolate", ars_delay=0.5)
    t_s = r["time_of_ars_trigger"]
    assert _q(r, t_s, "xp") == pytest.approx(2.0, abs=1e-9)
    assert r["time_of_isolation"] == pytest.approx(t_s + 1.5, abs=1e-12)
    assert r["isolation_piston_displacement"] == pytest.approx(
        _q(r, r["time_of_isolation"], "xp"), abs=1e-12
    )


def test_lock_slips_and_relocks():
    # R3.4: LOCKED -> SLIP_DOWN at R_L = F_hi (relief), SLIP_UP at R_L = F_lo; relock at
    # xp' = 0 with a new x_L; F_T = F_hi / F_lo while slipping; xp frozen while LOCKED
    r = run(**SLIPS)
    m, sol = r["model"], r["solution"]
    assert [s for _, s in r["slips"]] == ["down", "down", "up"] and r["lock_slips"] == 3
    assert len(r["locks"]) == 4
    for t, side in r["slips"]:
        edge = m.F_hi if side == "down" else m.F_lo
        assert _q(r, t, "RL") == pytest.approx(edge, abs=1.0)
    for t, x_L in r["locks"][1:]:
        i = next(k for k, seg in enumerate(sol.segments) if seg[0] == t)
        assert sol.segments[i][3].tmode == rr.LOCKED
        assert _q(r, t, "xpd", i) == 0.0 and _q(r, t, "xp", i) == x_L
        assert m.F_lo < _q(r, t, "RL", i) < m.F_hi
    for tab in sol.tables:
        if tab.mode.tmode == rr.LOCKED:
            assert np.all(tab.q[:, 0] == tab.mode.x_L)
        elif tab.mode.tmode in (rr.SLIP_UP, rr.SLIP_DOWN):
            edge = m.F_lo if tab.mode.tmode == rr.SLIP_UP else m.F_hi
            assert np.all(tab.q[:, rr.QUANTITIES.index("FT")] == edge)
    assert r["lock_piston_displacement_last"] == r["locks"][-1][1]
    assert r["settled_end_state"] == "lock" and r["end_state_reached"]
    assert r["margin_settled_lock"] == pytest.approx(r["settled_reaction_min"] - 9.7e6)
    assert not r["near_tangency"]


def test_lock_engages_at_the_top_of_an_up_stroke_only():
    # R3.3-R3.4, lock d=-1 phase 0: release and arm both at t = 0 (release first); the
    # first xp' = 0 after t = 0 is the bottom of the initial down-stroke (x_L = -0.49 m at
    # 0.54 s in the earlier draft that engaged in either direction): a rise, no engagement;
    # the lock engages at the first strict fall, with the ring lifted
    r = run(**ROWS["lock d=-1"])
    assert r["record"].t_arm == 0.0
    ext = r["solution"].local_extrema("xp", 0.0, r["time_of_lock"])
    (t_min, x_min), rest = ext[0], ext[1:]
    assert (t_min, x_min) == (printed("0.54"), printed("-0.49"))
    assert _q(r, t_min, "xp") < _q(r, t_min + 0.05, "xp")  # a minimum: xp' rises through 0
    assert all(v < r["initial_piston_displacement"] for _, v in rest[1::2])  # no top lifted
    assert r["lock_piston_displacement"] >= r["initial_piston_displacement"]


def test_nonlinear_isolated_law():
    # R3.3: force continuous at t_i; G_iso's tangent at the setting equals the linear K_iso;
    # the settled stroke solves phi F_gas,iso(xp) = W_tot
    r = run(**ISOLATE, dat_model="nonlinear", ars_end_delay=2.0)
    m, sol, t_i = r["model"], r["solution"], r["time_of_isolation"]
    assert t_i == 3.0
    i = next(k for k, seg in enumerate(sol.segments) if seg[0] == t_i)
    assert _q(r, t_i, "FT", i) == pytest.approx(_q(r, t_i, "FT", i - 1), abs=1e-6)
    x_set = r["settled_piston_displacement"]
    F = m._gas_iso(x_set, m.branch_of(x_set, rr.FREE_ISO))[0]
    assert m.phi * F == pytest.approx(m.fb.W_tot, abs=1e-3)
    m0 = rr.rig_model(**ISOLATE, dat_model="nonlinear")
    m0.isolate(0.0)
    assert m0._gas_iso(0.0, 0)[1] == pytest.approx(m0.K_iso, rel=1e-12)


def test_telescopic_joint_governs_the_stroke():
    # R1.3: x_up = min(s_up, tj_up), x_down = max(s_down, tj_down); arrival on them
    r = run(**LOCK, telescopic_joint_stroke=(-6.0, 6.0))
    assert (r["stroke_limit_down"], r["stroke_limit_up"]) == (-6.0, 6.0)
    assert r["arrival_side"] == "up" and _q(r, r["t_arrival"], "xp") == pytest.approx(6.0)
    assert r["top_out_arrival"] and not r["pass_top_out"]
    eng = r["check_tables"]["engineering"]
    assert (eng["limit_stroke_up"], eng["limit_stroke_down"]) == (6.0, -6.0)
    wide = rr.rig_model(**ARS, telescopic_joint_stroke=(-9.0, 12.0))
    assert (wide.x_down, wide.x_up) == (-8.0, 8.0)


def test_unit_lost_at_the_disconnection():
    # R2.3: at t = 0+ block 1 loses (1 - phi) F_T0; phi F_gas, phi c_v; F_hi with N_act
    r = run(**ROWS["none, 1 unit out"])
    m, rec = r["model"], r["record"]
    i = next(k for k, seg in enumerate(r["solution"].segments) if seg[0] == 0.0)
    assert _q(r, 0.0, "FT", i) == pytest.approx(5.0 / 6.0 * rec.FT0m, rel=1e-14)
    assert r["active_units"] == 5 and m.F_hi == pytest.approx(0.95 * m.unit_dtl * 5)
    assert m.c_v(5.0, r["solution"].mode_at(5.0)) == pytest.approx(5.0 / 6.0 * m.fb.c_res)
    assert r["max_unit_force"] == pytest.approx(
        max(rec.FT0m / 6.0, r["solution"].extreme("FTu", 0.0, 30.0, True)[0])
    )


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(ARS, ars_delay=-5.5), "max_arm_time"),
        (dict(ARS, ars_delay=-0.5, ars_trigger="velocity"), "ars_trigger"),
        (dict(ars_end_state="lock"), "anti_recoil"),
        (dict(ARS, units_lost_at_eds=6), "units_lost_at_eds"),
        (dict(ARS, recoil_window=40.0), "recoil_window"),
        (dict(ARS, telescopic_joint_stroke=(1.0, 6.0)), "telescopic_joint_stroke"),
        (dict(ARS, ars_end_state="hold"), "ars_end_state"),
        (dict(ARS, criteria="paper"), "criteria"),
    ],
)
def test_invalid_inputs(kw, match):
    with pytest.raises(ValueError, match=match):
        rr.rig_model(**kw)


@pytest.mark.slow
def test_event_outputs_converged():
    # R10.2: outcomes independent of the step: rtol 1e-9 -> 1e-11, max_step 0.02 -> 0.01 s
    a = run(**SLIPS)
    b = rr.reference_rig(SLIPS["params"], **LOCK, rtol=1e-11, atol=1e-11, max_step=0.01)
    assert a["lock_slips"] == b["lock_slips"]
    for (ta, xa), (tb, xb) in zip(a["locks"], b["locks"]):
        assert abs(ta - tb) < 1e-6 and abs(xa - xb) < 1e-7
    for k in ("min_clearance_rig", "settled_clearance_mean", "max_lmrp_up_velocity_rig"):
        assert a[k] == pytest.approx(b[k], abs=1e-7)
