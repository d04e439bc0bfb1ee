"""The independent force-balance oracle (tests/support/engineering_reference.py) against the
sanity values and oracles of ``/work/shared/model-spec-engineering.md`` (E10).

Every test names its source. Tolerances:

- a spec value printed with d decimals is met to half a unit of its last digit
  (``printed``): 20.5707 m means |x - 20.5707| <= 5e-5 m, 4.196 s means 5e-4 s, 16.1287 MN
  means 5e-5 MN; this is "to the digits given", stricter than the E11 targets;
- oracle residuals use the spec's measured figure or a stated bound, with the reason.

This file imports nothing from ``recoil_uq``: it checks the oracle, not the product.
"""

from __future__ import annotations

import functools
import math

import engineering_reference as er
import numpy as np
import pytest
from scipy.integrate import solve_ivp

NO_MUD = dict(mud_friction_sign=0.0, frontal_force_sign=0.0)
NO_HEAVE_MUD_DRAG = dict(heave_amplitude=0.0, drag=False, **NO_MUD)
RIGID = {"steel_modulus": 2.1e17}  # Kr x 1e6 (E10.4 oracle 4)
ARS = dict(anti_recoil=True)
TIGHT_ATOL = (1e-13,) * 8 + (1e-5,)  # riser and mud states; J on the absorbed energy


def printed(value: str, scale: float = 1.0):
    """pytest.approx of a printed spec number to half a unit of its last digit.
    ``scale`` converts the printed unit to SI (1e6 for MN)."""
    decimals = len(value.split(".")[1]) if "." in value else 0
    return pytest.approx(float(value) * scale, abs=0.5 * 10.0**-decimals * scale * 1.000001)


@functools.cache
def _solve(items: tuple, params: tuple = ()):
    return er.reference_force_balance(dict(params) or None, **dict(items))


def run(params=None, **kw):
    """Cached oracle run: the E10.3 rows and oracles share their solutions."""
    return _solve(tuple(sorted(kw.items())), tuple(sorted((params or {}).items())))


# --------------------------------------------------------------------------------------
# E10.2 derived values, and the intermediate numbers printed in E2-E8
# --------------------------------------------------------------------------------------
def test_derived_values_rp16q():
    # spec E10.2 (rp16q, ratio 1); tolerance: the printed digits
    r = run()
    assert r["reference_top_tension"] == printed("15.769599", 1e6)
    assert r["top_tension"] == r["reference_top_tension"]
    assert r["rod_end_precharge"] == printed("12.953597", 1e6)
    assert r["tensioner_stiffness"] == printed("727.3373", 1e3)
    assert r["dynamic_tension_limit"] == printed("17.521777", 1e6)
    assert r["overpull"] == printed("6.428234", 1e6)
    assert r["equilibrium_piston_displacement"] == printed("8.838038")
    assert r["equilibrium_clearance"] == printed("10.869174")
    assert r["static_elongation"] == printed("3.666965")
    for got, want in zip(r["natural_periods"], ("8.1176", "1.5315", "0.8451")):
        assert got == printed(want)  # periods (dry)
    assert r["connected_effective_tension"] == printed("5.422400", 1e6)


def test_derived_values_paper_basis():
    # spec E10.2, "With the paper basis"; tolerance: the printed digits
    r = run(tension_basis="wang_gao_2019")
    assert r["top_tension"] == printed("11.243385", 1e6)
    assert r["overpull"] == printed("1.902020", 1e6)
    assert r["tensioner_stiffness"] == printed("526.494", 1e3)
    assert r["equilibrium_piston_displacement"] == printed("3.612615")
    assert r["equilibrium_clearance"] == printed("4.213598")


def test_intermediate_values_of_E2_to_E8():
    # the base-case numbers printed in the text of E2-E8; tolerance: the printed digits
    m = er.ForceBalanceModel()
    assert m.wL / m.L == printed("2776.14")  # E2.1 w
    assert m.wL == printed("8.328433", 1e6)  # E2.1 w L
    assert m.W_LMRP == printed("1.012932", 1e6)  # E2.1
    assert m.W_tot == printed("9.341365", 1e6)  # E2.1
    assert m.A_i == printed("0.182921")  # E2.2 A_i
    assert m.mud_term == printed("2.018766", 1e6)  # E2.2 mud term
    assert m.T_SRmin == printed("11.827200", 1e6)  # E2.2
    assert 100.0 * m.K / m.T_set == printed("4.612")  # E3.2: % of T_set per metre
    assert m.Vl0 - m.Ap * m.s_up == printed("0.2796")  # E3.3 rear-end volume at s_up
    nl = er.ForceBalanceModel(dat_model="nonlinear")
    assert nl.xp_eq == printed("8.022081")  # E5 nonlinear equilibrium
    assert nl.c_eq == printed("10.053217")
    # E4.3 block masses [kg] per inertia option
    table = {
        "submerged": ("321833.3", "282991.3", "386246.3"),
        "dry": ("363383.3", "324541.3", "443303.5"),
        "dry_contents": ("614711.4", "575869.4", "694631.6"),
    }
    for inertia, masses in table.items():
        got = er.ForceBalanceModel(inertia=inertia).m
        assert got == pytest.approx([float(x) for x in masses], abs=0.05 * 1.000001), inertia
    p = er.ENG_TABLE
    assert p.lmrp_mass * p.steel_density / (p.steel_density - p.seawater_density) == printed(
        "118762"
    )  # E4.3 LMRP dry mass
    ars = er.ForceBalanceModel(anti_recoil=True)
    assert ars.c_res == printed("2.897150", 1e6)  # E6.1 c_res
    assert ars.c_res * 1.5**2 == printed("6.5", 1e6)  # E6.1: 1.5 m/s up-stroke costs
    # E6.5: lambda_v <= 2 sqrt(c_v F_gas)/m1 = 187 1/s at d_o = 1.5 in and 25 MN
    c15 = er.ForceBalanceModel(anti_recoil=True, ars_orifice_diameter=0.0381).c_res
    assert 2.0 * math.sqrt(c15 * 25e6) / m.m[0] == printed("187")
    assert m.W_tot / sum(m.m) == printed("8.3")  # E6.4 deceleration bound [m/s^2]
    # E8: axial impedance Z = sqrt(EA mu) (dry) and R/Z
    A_s = math.pi / 4.0 * (p.riser_outer_diameter**2 - p.riser_inner_diameter**2)
    mu = p.steel_density * A_s + p.buoyancy_mass_per_length * p.buoyancy_length / m.L  # dry
    Z = math.sqrt(p.steel_modulus * A_s * mu)
    assert Z == printed("1.66", 1e6)
    assert m.R / Z == printed("3.9")
    assert 1e6 / Z == printed("0.6")  # 0.6 m/s per MN of overpull


@pytest.mark.parametrize(
    "phase, law, xp0, R0",
    [
        (90.0, "linear", "-3.594029", "9.0423"),
        (270.0, "linear", "3.594029", "3.8142"),
        (0.0, "linear", "0.000000", "6.4282"),
        (180.0, "linear", "0.000000", "6.4282"),
        (90.0, "nonlinear", "-3.499495", None),
        (270.0, "nonlinear", "3.661827", None),
    ],
)
def test_initial_piston_displacement_and_release_force(phase, law, xp0, R0):
    # spec E5, "Base case (linear)" / "Nonlinear law at 90/270"; tolerance: printed digits
    _, info = er.ForceBalanceModel(phase_deg=phase, dat_model=law).initial_state()
    assert info["xp0"] == printed(xp0)
    if R0 is not None:
        assert info["R0"] == printed(R0, 1e6)


# --------------------------------------------------------------------------------------
# E10.3 responses
# --------------------------------------------------------------------------------------
# variant: (keywords, max c, t, min c, t, xp min, xp max, F_T max, F_T min, T_eff min,
#           v_LMRP up, t_so ("" = none), failed checks)
ROWS = {
    "defaults": (
        dict(),
        "20.5707",
        "4.196",
        "1.3318",
        "16.352",
        "-0.494",
        "13.849",
        "16.1287",
        "5.6967",
        "0.4929",
        "8.628",
        "2.445",
        "stroke_up,lmrp_velocity",
    ),
    "+ ARS": (
        ARS,
        "14.7292",
        "25.300",
        "3.6493",
        "15.337",
        "-0.494",
        "8.425",
        "16.1287",
        "7.6468",
        "1.3888",
        "4.473",
        "23.369",
        "stroke_up",
    ),
    "+ ARS both directions": (
        dict(ARS, ars_direction="both"),
        "14.7318",
        "25.299",
        "4.2409",
        "15.366",
        "-0.429",
        "8.425",
        "16.4926",
        "7.4123",
        "1.1427",
        "4.689",
        "23.372",
        "stroke_up",
    ),
    "nonlinear": (
        dict(dat_model="nonlinear"),
        "18.2057",
        "3.517",
        "2.4939",
        "12.795",
        "-0.493",
        "10.481",
        "16.1346",
        "2.0835",
        "-1.7253",
        "8.710",
        "2.410",
        "stroke_up,effective_tension,lmrp_velocity",
    ),
    "nonlinear + ARS": (
        dict(ARS, dat_model="nonlinear"),
        "14.2557",
        "25.038",
        "4.6778",
        "14.540",
        "-0.493",
        "7.920",
        "16.1346",
        "7.6477",
        "1.3858",
        "4.475",
        "",
        "",
    ),
    "inertia submerged": (
        dict(inertia="submerged"),
        "20.0543",
        "3.945",
        "1.3653",
        "15.539",
        "-0.455",
        "13.454",
        "16.1009",
        "5.9842",
        "0.7252",
        "8.972",
        "2.301",
        "stroke_up,lmrp_velocity",
    ),
    "inertia dry_contents": (
        dict(inertia="dry_contents"),
        "22.4302",
        "5.294",
        "1.8425",
        "11.852",
        "-0.675",
        "15.603",
        "16.2605",
        "4.4207",
        "-0.3387",
        "7.433",
        "3.105",
        "stroke_up,effective_tension,lmrp_velocity",
    ),
    "tension_basis wang_gao_2019": (
        dict(tension_basis="wang_gao_2019"),
        "10.5952",
        "5.392",
        "-2.2907",
        "17.018",
        "-0.715",
        "5.274",
        "11.6200",
        "8.4665",
        "2.5931",
        "3.389",
        "",
        "clearance",
    ),
    "ratio 0.9 + ARS": (
        dict(ARS, top_tension_ratio=0.9),
        "12.6835",
        "25.351",
        "1.4172",
        "15.310",
        "-0.540",
        "6.914",
        "14.5473",
        "8.6008",
        "2.4873",
        "3.509",
        "",
        "",
    ),
    "+ ARS, phase 90": (
        dict(ARS, phase_deg=90.0),
        "14.7210",
        "20.320",
        "3.7246",
        "8.169",
        "-3.594",
        "8.423",
        "18.3837",
        "3.4805",
        "-2.1362",
        "5.911",
        "18.531",
        "stroke_up,max_tension,effective_tension,lmrp_velocity",
    ),
    "+ ARS, phase 180": (
        dict(ARS, phase_deg=180.0),
        "14.7126",
        "15.307",
        "1.0642",
        "2.652",
        "0.000",
        "8.407",
        "15.7696",
        "4.3558",
        "-0.7945",
        "4.033",
        "13.440",
        "stroke_up,effective_tension",
    ),
    "+ ARS, phase 270": (
        dict(ARS, phase_deg=270.0),
        "14.7161",
        "30.000",
        "4.1609",
        "20.076",
        "3.572",
        "8.412",
        "13.1714",
        "8.4115",
        "2.4407",
        "2.540",
        "8.760",
        "stroke_up",
    ),
    "+ ARS, mud 1800": (
        dict(ARS, mud_density=1800.0),
        "16.5344",
        "25.246",
        "5.6828",
        "15.135",
        "-0.441",
        "9.436",
        "19.0178",
        "6.2544",
        "-0.3336",
        "6.258",
        "7.784",
        "stroke_up,effective_tension,lmrp_velocity",
    ),
    "no heave, no mud, no drag": (
        NO_HEAVE_MUD_DRAG,
        "21.7258",
        "28.364",
        "0.0410",
        "24.438",
        "-0.892",
        "18.604",
        "16.4182",
        "2.2384",
        "-2.6201",
        "9.910",
        "1.911",
        "clearance,stroke_up,effective_tension,lmrp_velocity",
    ),
}


@pytest.mark.parametrize("variant", list(ROWS))
def test_response_table_row(variant):
    # spec E10.3, row `variant` (30 s; F_T min before the floor; T_eff min at 2000 m);
    # tolerance: the printed digits of every column; flags exact
    kw, cmax, tcmax, cmin, tcmin, xpmin, xpmax, ftmax, ftmin, temin, v3, tso, failed = ROWS[variant]
    r = run(**kw)
    got = {
        "max c": (r["max_clearance"], printed(cmax)),
        "t max c": (r["time_of_max_clearance"], printed(tcmax)),
        "min c": (r["min_clearance"], printed(cmin)),
        "t min c": (r["time_of_min_clearance"], printed(tcmin)),
        "xp min": (r["lowest_piston_displacement"], printed(xpmin)),
        "xp max": (r["highest_piston_displacement"], printed(xpmax)),
        "F_T max": (r["max_tensioner_force"], printed(ftmax, 1e6)),
        "F_T min": (r["min_tensioner_force"], printed(ftmin, 1e6)),
        "T_eff min": (r["min_effective_tension"], printed(temin, 1e6)),
        "v_LMRP up": (r["max_lmrp_up_velocity"], printed(v3)),
    }
    bad = {k: v[0] for k, v in got.items() if v[0] != v[1]}
    assert not bad, bad
    assert r["depth_of_min_effective_tension"] == 2000.0
    if tso:
        assert r["stroke_out"] and r["time_of_stroke_out"] == printed(tso)
    else:
        assert not r["stroke_out"] and math.isnan(r["time_of_stroke_out"])
        assert math.isnan(r["stroke_out_speed"])
    assert r["failed_checks"] == failed
    assert r["safe"] == (failed == "")


def test_default_row_extra_outputs():
    # spec E10.3, "More outputs of the default row"; tolerance: the printed digits
    r = run()
    assert r["time_of_first_fall"] == printed("4.1964")
    assert math.isnan(r["time_of_recontact"]) and math.isnan(r["recontact_speed"])
    assert r["time_of_highest_piston_displacement"] == printed("4.5054")
    assert r["time_of_lowest_piston_displacement"] == printed("0.5408")
    assert r["time_of_max_tensioner_force"] == printed("0.5408")
    assert r["time_of_min_tensioner_force"] == printed("4.5054")
    assert r["stroke_out_speed"] == printed("5.6864")
    margins = {
        "clearance": ("+0.3318", 1.0),
        "stroke_up": ("-5.8490", 1.0),
        "stroke_down": ("+7.5063", 1.0),
        "max_tension": ("+1.3931", 1e6),
        "min_tension": ("+5.6967", 1e6),
        "effective_tension": ("+0.4929", 1e6),
        "connected_tension": ("+5.4224", 1e6),
        "lmrp_velocity": ("-3.6278", 1.0),
    }
    for k, (value, scale) in margins.items():
        assert r[f"margin_{k}"] == printed(value, scale), k
        assert r[f"pass_{k}"] == (float(value) >= 0.0), k
    assert r["limit_clearance"] == 1.0 and r["limit_stroke_up"] == 8.0
    assert r["limit_stroke_down"] == -8.0 and r["limit_lmrp_velocity"] == 5.0
    assert r["limit_max_tension"] == r["dynamic_tension_limit"]
    assert r["limit_min_tension"] == 0.0 and r["limit_effective_tension"] == 0.0
    assert r["lift_off"] and r["release_force"] == r["overpull"]  # phase 0 (E5)
    assert r["ars_coefficient"] == 0.0 and r["ars_energy"] == 0.0  # no valve, floor idle


def test_statements_below_the_table():
    # spec E10.3, last paragraph: which settings pass every check; flags exact
    assert run(**ARS, dat_model="nonlinear")["safe"]
    assert run(**ARS, top_tension_ratio=0.9)["safe"]
    assert run(**ARS, top_tension_ratio=0.85, ars_orifice_diameter=0.0508, heave_amplitude=2.21)[
        "safe"
    ]
    xp_max = []
    for ratio in (0.8, 0.85, 0.9, 1.0):
        r = run(top_tension_ratio=ratio)
        assert not r["pass_stroke_up"], ratio
        xp_max.append(r["highest_piston_displacement"])
    assert min(xp_max) == printed("8.7") and max(xp_max) == printed("13.8")


# --------------------------------------------------------------------------------------
# E10.4 oracles
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("law", ["linear", "nonlinear"])
def test_oracle1_statics(law):
    # spec E10.4 oracle 1: xp_eq = R/K and c_eq = R/K + 2R/Kr exact (linear); force residual
    # at the equilibrium state 1.9e-9 N measured. Tolerance: 1e-9 m; 1e-8 N (round-off of
    # 1e7 N forces, ~1e-15 relative)
    m = er.ForceBalanceModel(dat_model=law, heave_amplitude=0.0, **NO_MUD)
    if law == "linear":
        assert m.xp_eq == pytest.approx(m.R / m.K, abs=1e-9)
    assert m.f_gas(m.xp_eq)[0] == pytest.approx(m.W_tot, abs=1e-8)
    assert m.c_eq == pytest.approx(m.xp_eq + 2.0 * m.R / m.Kr, abs=1e-9)
    W1, W2, W3 = m.W
    u1 = m.xp_eq
    u2 = u1 - (m.W_tot - W1) / m.Kr  # T1 = W_tot - W1 (E5)
    u3 = u2 - W3 / m.Kr  # T2 = W3
    assert u3 - m.u_BOP == pytest.approx(m.c_eq, abs=1e-9)
    y = np.array([u1, u2, u3, 0.0, 0.0, 0.0, m.L, 0.0, 0.0])
    mode = er._Mode(("done",), False, 1, m.branch_of(u1), 0)
    force = np.asarray(m.rhs(mode)(0.0, y)[3:6]) * np.asarray(m.m)
    assert np.abs(force).max() <= 1e-8


def test_oracle2_initial_state_residuals():
    # spec E10.4 oracle 2: 12 phases, both laws, drag and mud off: residual accelerations of
    # blocks 1, 2 <= 2.2e-14 m/s^2; m3 u3'' = R0 to 4e-9 N. Tolerance: 1e-13 m/s^2 and
    # 1e-8 N (round-off of 1e7 N spring forces)
    for law in ("linear", "nonlinear"):
        for phase in np.arange(0.0, 360.0, 30.0):
            m = er.ForceBalanceModel(phase_deg=phase, dat_model=law, drag=False, **NO_MUD)
            y0, info = m.initial_state()
            a = m.rhs(m.initial_mode(y0))(0.0, y0)
            assert abs(a[3]) <= 1e-13 and abs(a[4]) <= 1e-13, (law, phase)
            assert a[5] * m.m[2] == pytest.approx(info["R0"], abs=1e-8), (law, phase)
            assert y0[5] == 0.0 and y0[2] == m.u_BOP
    # with drag on: quasi-static velocities 0.26, 0.13 m/s at phase 0 leave 2.4e-3 m/s^2
    m = er.ForceBalanceModel(**NO_MUD)
    y0, _ = m.initial_state()
    assert y0[3] == printed("0.26") and y0[4] == printed("0.13")
    a = m.rhs(m.initial_mode(y0))(0.0, y0)
    assert abs(a[3]) == printed("2.4", 1e-3)


@pytest.mark.parametrize("phase", [0.0, 90.0, 215.0, 300.0])
def test_oracle3_exact_modal_solution(phase):
    # spec E10.4 oracle 3: linear, undamped, no mud, heave, floor inactive, paper basis.
    # Spec measured 1.2e-12 m; this oracle at rtol 1e-11: 3.7e-10 m. Tolerance 2e-9 m.
    kw = dict(
        phase_deg=phase,
        tension_basis="wang_gao_2019",
        drag=False,
        rtol=1e-11,
        atol=np.array([1e-13] * 8 + [1e-5]),
        **NO_MUD,
    )
    r = er.reference_force_balance(**kw)
    assert r["floor_time"] == 0.0 and r["min_tensioner_force"] > 0.0
    t = np.linspace(0.0, 30.0, 1501)
    exact = er.modal_exact_force_balance(r["model"], t)
    assert np.abs(r["solution"](t)[:3] - exact).max() <= 2e-9


@pytest.fixture(scope="module")
def rigid():
    # E10.4 oracle 4 setting: no heave, mud or drag; Kr x 1e6. The riser rings at ~5000
    # rad/s: the extremes of forces are not needed here, so their events are off.
    return er.reference_force_balance(
        RIGID, duration=4.0, rtol=1e-8, atol=1e-10, locate_force_extremes=False, **NO_HEAVE_MUD_DRAG
    )


@pytest.mark.slow
def test_oracle4_rigid_riser(rigid):
    # spec E10.4 oracle 4; tolerance: the printed digits, and c(t) to 1e-5 m (measured 4.6e-6)
    cf = er.rigid_riser_limit(rigid["model"], t=np.linspace(0.0, 4.0, 801), stroke=8.0)
    assert cf["time_of_stroke_out"] == printed("1.840535")  # closed form
    assert cf["stroke_out_speed"] == printed("7.0548")
    assert cf["max_clearance"] == printed("17.676076")
    assert rigid["time_of_stroke_out"] == printed("1.840535")  # reference
    assert rigid["stroke_out_speed"] == printed("7.0563")  # (keeps a little ringing)
    assert rigid["max_clearance"] == printed("17.676080")
    assert rigid["time_of_max_clearance"] == printed("3.918")
    c = rigid["solution"](np.linspace(0.0, 4.0, 801))[2] - rigid["model"].u_BOP
    assert np.abs(c - cf["clearance"]).max() <= 1e-5


def _energy_drift(r, drag: bool) -> float:
    """max |E(t) - E(0)| / (largest term) of the E10.4.5 invariant (no heave)."""
    m, sol = r["model"], r["solution"]
    t = np.linspace(0.0, 30.0, 30001)
    Y = sol(t)
    u, v = Y[:3], Y[3:6]
    terms = [
        0.5 * sum(m.m[i] * v[i] ** 2 for i in range(3)),
        0.5 * m.Kr * ((u[0] - u[1]) ** 2 + (u[1] - u[2]) ** 2),
        sum(m.W[i] * u[i] for i in range(3)),
        -np.array([m.gas_potential(x) for x in u[0]]),  # xp = u1 without heave
        Y[8],
    ]  # int (F_gas - F_T) xp' dt, the ars_energy state
    if drag:  # int sum cd |u_i'|^3 dt, composite Simpson on the dense output (h = 5e-4 s)
        tf = np.linspace(0.0, 30.0, 60001)
        p = m.c_drag * np.sum(np.abs(sol(tf)[3:6]) ** 3, axis=0)
        h = tf[1] - tf[0]
        cum = np.concatenate([[0.0], np.cumsum(h / 3.0 * (p[:-2:2] + 4 * p[1:-1:2] + p[2::2]))])
        terms.append(cum)  # on tf[::2] = t
    E = sum(terms)
    return float(np.abs(E - E[0]).max() / max(np.abs(x).max() for x in terms))


@pytest.mark.parametrize(
    "case",
    [
        dict(ARS, ars_delay=1.0, ars_ramp_time=0.2, dat_model="nonlinear", drag=True),
        dict(
            ARS,
            ars_delay=1.0,
            ars_ramp_time=0.2,
            dat_model="nonlinear",
            drag=True,
            ars_direction="both",
        ),
        dict(drag=False),
    ],
    ids=["ars_up_floor_nonlinear", "ars_both_floor_nonlinear", "undamped"],
)
def test_oracle5_energy_balance(case):
    # spec E10.4 oracle 5 (no heave, no mud). The spec measured 1e-11 (ARS, floor,
    # nonlinear) and 7e-15 (undamped) relative. Here, relative to the largest term of the
    # invariant at rtol 1e-10: 1.6e-11 / 3.8e-11 measured (drift is the integrator's and
    # scales with rtol). Tolerance 1e-10.
    r = er.reference_force_balance(
        heave_amplitude=0.0, rtol=1e-10, atol=np.array([1e-12] * 8 + [1e-5]), **NO_MUD, **case
    )
    if case.get("anti_recoil"):
        assert r["floor_time"] > 0.0 and r["ars_energy"] > 0.0  # the floor is engaged
    assert _energy_drift(r, case["drag"]) <= 1e-10


def test_oracle6_ars_terminal_velocity_1dof():
    # spec E10.4 oracle 6, 1-DOF m v' = F - c_v v|v| (tanh law); measured 2.3e-11 m/s.
    # Tolerance 1e-9 m/s (solve_ivp at rtol 1e-12)
    F, c, M = 6.4e6, 2.9e6, 1.13e6
    t = np.linspace(0.0, 3.0, 61)
    num = solve_ivp(
        lambda t, v: [(F - c * v[0] * abs(v[0])) / M],
        (0.0, 3.0),
        [0.0],
        method="DOP853",
        rtol=1e-12,
        atol=1e-14,
        t_eval=t,
    ).y[0]
    assert np.abs(num - er.ars_terminal_velocity(t, F, c, M)).max() <= 1e-9
    above = solve_ivp(
        lambda t, v: [(F - c * v[0] * abs(v[0])) / M],
        (0.0, 3.0),
        [3.0],
        method="DOP853",
        rtol=1e-12,
        atol=1e-14,
        t_eval=t,
    ).y[0]
    assert np.abs(above - er.ars_terminal_velocity(t, F, c, M, v0=3.0)).max() <= 1e-9


@pytest.mark.slow
def test_oracle6_ars_terminal_velocity_full_model():
    # spec E10.4 oracle 6, full model: constant tensioner force (tensioner_stiffness -> 0,
    # here 1e-3 N/m), rigid riser, no heave (and no mud, no drag: else sqrt(R/c_res) is not
    # the terminal velocity). The spec does not give the valve schedule: the default
    # t_r = 1 s gives v(1 s) = 1.5574 m/s; t_r = 0.5 s reproduces the spec's 1.490438.
    # The spec's v(10 s) is checked at 4 s: the coth law has converged there to 1e-10
    # relative (time constant m/sqrt(R c_res) = 0.26 s), and 4 s cost half of 10 s.
    # Tolerances: 2e-6 m/s for the velocities (the rigid limit rings at ~1e-6 m/s), 2e-4 m/s
    # to the coth law over 1-4 s (spec: 8.5e-5 over 1-10 s; measured here 6e-5).
    r = er.reference_force_balance(
        RIGID,
        duration=4.0,
        rtol=1e-8,
        atol=1e-10,
        locate_force_extremes=False,
        anti_recoil=True,
        ars_ramp_time=0.5,
        tensioner_stiffness=1e-3,
        **NO_HEAVE_MUD_DRAG,
    )
    m, sol = r["model"], r["solution"]
    assert math.sqrt(m.R / m.c_res) == printed("1.489568")
    assert r["floor_time"] == 0.0
    v1 = sol(1.0)[3]
    assert v1 == pytest.approx(1.490438, abs=2e-6)
    assert sol(4.0)[3] == pytest.approx(1.489569, abs=2e-6)  # spec: v(10 s)
    t = np.linspace(1.0, 4.0, 61)
    law = er.ars_terminal_velocity(t - 1.0, m.R, m.c_res, sum(m.m), v0=v1)
    assert np.abs(sol(t)[3] - law).max() <= 2e-4


def test_oracle7_small_valve_coefficient_is_linear():
    # spec E10.4 oracle 7: a 10 m orifice (c_v = 9.8e-3) differs from no ARS by 4.5e-7 m, a
    # 1 m orifice by 4.5e-3 m (max over t of |c_ARS - c|). rtol 1e-10: at 1e-9 the
    # integrator's own noise (2e-7 m) hides the 10 m difference. Tolerance: printed digits.
    kw = dict(rtol=1e-10, atol=(1e-12,) * 8 + (1e-5,))
    t = np.linspace(0.0, 30.0, 3001)
    c0 = run(**kw)["solution"](t)[2]
    r10 = run(**ARS, ars_orifice_diameter=10.0, **kw)
    r1 = run(**ARS, ars_orifice_diameter=1.0, **kw)
    assert r10["ars_coefficient"] == printed("9.8", 1e-3)
    d10 = np.abs(r10["solution"](t)[2] - c0).max()
    d1 = np.abs(r1["solution"](t)[2] - c0).max()
    assert d10 == printed("4.5", 1e-7) and d1 == printed("4.5", 1e-3)
    assert d1 / d10 == pytest.approx(r1["ars_coefficient"] / r10["ars_coefficient"], rel=0.01)


def test_oracle8_end_stops():
    # spec E10.4 oracle 8. Tolerances: identical (0.0) trajectories; the printed digits for
    # the C1 continuation; t_so to 1e-8 s between rtol 1e-9 and 1e-11
    t = np.linspace(0.0, 30.0, 601)
    a, b = run(), run(stroke_limits=(-1000.0, 1000.0))
    assert np.array_equal(a["solution"](t), b["solution"](t))  # limits are flags only
    assert a["stroke_out"] and not b["stroke_out"]
    m = er.ForceBalanceModel(dat_model="nonlinear")
    for s in (m.s_up, m.s_down):
        assert abs(m.f_gas(s - 1e-7)[0] - m.f_gas(s + 1e-7)[0]) < 0.6
    # the stiffness either side of +8 m over the spec's 2e-7 m window
    assert m.f_gas(8.0 - 1e-7)[1] == printed("2951.160", 1e3)
    assert m.f_gas(8.0 + 1e-7)[1] == printed("2951.161", 1e3)
    for kw in (dict(), dict(dat_model="nonlinear")):
        tight = run(rtol=1e-11, atol=TIGHT_ATOL, **kw)
        assert abs(tight["time_of_stroke_out"] - run(**kw)["time_of_stroke_out"]) < 1e-8
    # legacy planted case (A = 10.6 m, phase 276): xp(0) beyond s_up -> t_so = 0
    r = run(dat_model="nonlinear", heave_amplitude=10.6, phase_deg=276.0)
    assert r["initial_piston_displacement"] > 8.0 and r["time_of_stroke_out"] == 0.0


def test_oracle9_floor():
    # spec E10.4 oracle 9: t_d 1 s, t_r 0.2 s, 3 in. Unfloored minimum -2.919 MN at
    # 1.0885 s, delivered minimum exactly 0 for 0.056 s, min_tension fails.
    # Tolerance: the printed digits
    r = run(**ARS, ars_delay=1.0, ars_ramp_time=0.2)
    assert r["min_tensioner_force"] == printed("-2.919", 1e6)
    assert r["time_of_min_tensioner_force"] == printed("1.0885")
    assert r["floor_time"] == printed("0.056")
    assert not r["pass_min_tension"] and "min_tension" in r["failed_checks"].split(",")
    m, sol = r["model"], r["solution"]
    t = np.linspace(1.0, 1.3, 601)
    delivered = [m.forces(sol.mode_at(x), x, sol(x))[3] for x in t]
    assert min(delivered) == 0.0
    assert r["ars_energy"] > 0.0


def test_oracle10_contents_term():
    # spec E10.4 oracle 10 and E7.3: A dp(L) = Fend to 5e-5 N; dp(x, 0) = 0; base case
    # |A_i dp| <= 18.3 kN at L/3 and <= 8.1 kN at 2L/3 over 30 s. Tolerance: 5e-5 N;
    # exact 0; the printed digits of the maxima
    r = run()
    m, sol = r["model"], r["solution"]
    worst, peak = 0.0, [0.0, 0.0]
    for t in np.linspace(0.0, 30.0, 601):
        y, mode = sol(t), sol.mode_at(t)
        fend = m.mud(y[6], y[7], mode.mud)[3]
        A_dp_L = m.contents_force(y[6], y[7], mode.mud, m.L) * m.s.A_col / m.A_i
        worst = max(worst, abs(A_dp_L - fend))
        for j in (0, 1):
            peak[j] = max(peak[j], abs(m.contents_force(y[6], y[7], mode.mud, m.x_ref[j])))
    assert worst <= 5e-5
    for x in (0.0, 1000.0, 2000.0, 3000.0):
        assert m.contents_force(m.L, 0.0, ("interval", 0), x) == 0.0
    assert peak[0] == printed("18.3", 1e3) and peak[1] == printed("8.1", 1e3)


# --------------------------------------------------------------------------------------
# The oracle's own consistency
# --------------------------------------------------------------------------------------
def test_recontact_outputs():
    # spec E8: time_of_recontact = first t >= t_fall with c = 0, c' < 0; speed = -c'.
    r = run(tension_basis="wang_gao_2019")  # this row fails clearance (E10.3)
    t_rc = r["time_of_recontact"]
    assert r["time_of_first_fall"] < t_rc < r["time_of_min_clearance"]
    y = r["solution"](t_rc)
    assert y[2] - r["model"].u_BOP == pytest.approx(0.0, abs=1e-9)
    assert r["recontact_speed"] == pytest.approx(-y[5]) and r["recontact_speed"] > 0.0
    # no lift-off (paper basis at ratio 0.8: R0 < 0): the LMRP falls at once (E8, E9.4)
    r = run(tension_basis="wang_gao_2019", top_tension_ratio=0.8, duration=5.0)
    assert not r["lift_off"] and r["release_force"] < 0.0
    assert r["time_of_first_fall"] == 0.0 and r["time_of_recontact"] == 0.0
    assert r["recontact_speed"] == 0.0 and not r["pass_clearance"]


def test_converged_in_tolerance():
    # the oracle at rtol 1e-9 against rtol 1e-11 (E11 targets are 1 mm / 0.05 s / 5 kN;
    # the oracle must be far inside them). Tolerance: 1e-7 m, 1e-7 s, 1e-6 m/s, 1 N.
    for kw in (dict(), dict(ARS, dat_model="nonlinear", ars_direction="both")):
        a, b = run(**kw), run(rtol=1e-11, atol=TIGHT_ATOL, **kw)
        for key in (
            "max_clearance",
            "min_clearance",
            "highest_piston_displacement",
            "lowest_piston_displacement",
            "final_clearance",
        ):
            assert a[key] == pytest.approx(b[key], abs=1e-7), key
        for key in ("time_of_max_clearance", "time_of_min_clearance", "time_of_first_fall"):
            assert a[key] == pytest.approx(b[key], abs=1e-7), key
        assert a["max_lmrp_up_velocity"] == pytest.approx(b["max_lmrp_up_velocity"], abs=1e-6)
        for key in ("max_tensioner_force", "min_tensioner_force", "min_effective_tension"):
            assert a[key] == pytest.approx(b[key], abs=1.0), key
        assert a["ars_energy"] == pytest.approx(b["ars_energy"], rel=1e-8)


def test_invalid_options_raise():
    # spec E3.2, E3.3, E9.2: bad keywords raise ValueError naming them
    cases = [
        dict(dat_model="bogus"),
        dict(inertia="wet"),
        dict(ars_direction="down"),
        dict(tension_basis="api"),
        dict(tension_basis=-1.0),
        dict(stroke_limits=(1.0, 8.0)),
        dict(stroke_limits=(-8.0, 0.0)),
        dict(dat_model="nonlinear", tensioner_stiffness=1e5),
        dict(dat_model="nonlinear", stroke_limits=(-8.0, 9.2)),
        dict(top_tension_ratio=0.0),
        dict(ars_ramp_time=0.0),
        dict(ars_orifice_diameter=0.0),
        dict(ars_delay=-0.1),
        dict(mud_density=1000.0),
    ]
    for kw in cases:
        with pytest.raises(ValueError):
            er.ForceBalanceModel(**kw)
