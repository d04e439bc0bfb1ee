"""The engineering formulation (model-spec-engineering E1-E11) against its sanity values and
oracles.

Sources: E10.2 (derived values), E10.3 (responses of an independent reference
implementation, printed digits) and the closed-form oracles of E10.4. Tolerances are those of
E11: lengths 1 mm, times 0.05 s, velocities 2 mm/s, forces max(5 kN, 5e-4·T_set).
"""

import math

import numpy as np
import pytest

import recoil_uq
from recoil_uq.model.params import wang_gao_2019 as P
from recoil_uq.model.physics.mud import MudColumn
from recoil_uq.model.physics.riser import inertia_masses, riser_properties, stiffness_matrix
from recoil_uq.model.physics.tension import GasSpring, rod_end_precharge

#: E's inputs and E8's table (model-spec-rig R1.5: the rig step changes no E10 number then).
FB = dict(formulation="force_balance", criteria="engineering", dynamic_tension_limit="derived")
ARS = dict(FB, anti_recoil=True)
QUIET = dict(drag=False, mud_friction_sign=0, frontal_force_sign=0)
LENGTH, TIME, SPEED = 1e-3, 0.05, 2e-3
FORCE = max(5e3, 5e-4 * 15.769599e6)


def base(**samples):
    return {"phase_deg": [0.0], **{k: [v] for k, v in samples.items()}}


def test_derived_values_of_the_base_case():
    # E10.2
    d = recoil_uq.simulate(base(), duration=1.0, **FB).isel(sample=0)
    assert float(d.top_tension) == pytest.approx(15.769599e6, abs=1.0)
    assert float(d.reference_top_tension) == pytest.approx(15.769599e6, abs=1.0)
    assert float(d.tensioner_stiffness) == pytest.approx(727.3373e3, abs=0.1)
    assert float(d.dynamic_tension_limit) == pytest.approx(17.521777e6, abs=1.0)
    assert float(d.overpull) == pytest.approx(6.428234e6, abs=1.0)
    assert float(d.equilibrium_piston_displacement) == pytest.approx(8.838038, abs=1e-6)
    assert float(d.equilibrium_clearance) == pytest.approx(10.869174, abs=1e-6)
    assert float(d.static_elongation) == pytest.approx(3.666965, abs=1e-6)
    np.testing.assert_allclose(d.natural_period, [8.1176, 1.5315, 0.8451], atol=1e-4)
    assert float(d.connected_effective_tension) == pytest.approx(5.422400e6, abs=1.0)
    paper = recoil_uq.simulate(base(), duration=1.0, tension_basis="wang_gao_2019", **FB).isel(
        sample=0
    )
    assert float(paper.top_tension) == pytest.approx(11.243385e6, abs=1.0)
    assert float(paper.overpull) == pytest.approx(1.902020e6, abs=1.0)
    assert float(paper.tensioner_stiffness) == pytest.approx(526.494e3, abs=0.5)
    assert float(paper.equilibrium_piston_displacement) == pytest.approx(3.612615, abs=1e-6)
    assert float(paper.equilibrium_clearance) == pytest.approx(4.213598, abs=1e-6)
    nonlinear = recoil_uq.simulate(base(), duration=1.0, dat_model="nonlinear", **FB).isel(sample=0)
    assert float(nonlinear.equilibrium_piston_displacement) == pytest.approx(8.022081, abs=1e-6)
    assert float(nonlinear.equilibrium_clearance) == pytest.approx(10.053217, abs=1e-6)


# E10.3: max c @ t, min c @ t, xp min/max, F_T max/min [MN], T_eff min [MN], v_LMRP up,
# t_so (None: none), failed checks.
ROWS = {
    "defaults": (
        {},
        FB,
        (
            20.5707,
            4.196,
            1.3318,
            16.352,
            -0.494,
            13.849,
            16.1287,
            5.6967,
            0.4929,
            8.628,
            2.445,
            "stroke_up,lmrp_velocity",
        ),
    ),
    "ars": (
        {},
        ARS,
        (
            14.7292,
            25.300,
            3.6493,
            15.337,
            -0.494,
            8.425,
            16.1287,
            7.6468,
            1.3888,
            4.473,
            23.369,
            "stroke_up",
        ),
    ),
    "ars_both": (
        {},
        dict(ARS, ars_direction="both"),
        (
            14.7318,
            25.299,
            4.2409,
            15.366,
            -0.429,
            8.425,
            16.4926,
            7.4123,
            1.1427,
            4.689,
            23.372,
            "stroke_up",
        ),
    ),
    "nonlinear": (
        {},
        dict(FB, dat_model="nonlinear"),
        (
            18.2057,
            3.517,
            2.4939,
            12.795,
            -0.493,
            10.481,
            16.1346,
            2.0835,
            -1.7253,
            8.710,
            2.410,
            "stroke_up,effective_tension,lmrp_velocity",
        ),
    ),
    "nonlinear_ars": (
        {},
        dict(ARS, dat_model="nonlinear"),
        (14.2557, 25.038, 4.6778, 14.540, -0.493, 7.920, 16.1346, 7.6477, 1.3858, 4.475, None, ""),
    ),
    "submerged": (
        {},
        dict(FB, inertia="submerged"),
        (
            20.0543,
            3.945,
            1.3653,
            15.539,
            -0.455,
            13.454,
            16.1009,
            5.9842,
            0.7252,
            8.972,
            2.301,
            "stroke_up,lmrp_velocity",
        ),
    ),
    "dry_contents": (
        {},
        dict(FB, inertia="dry_contents"),
        (
            22.4302,
            5.294,
            1.8425,
            11.852,
            -0.675,
            15.603,
            16.2605,
            4.4207,
            -0.3387,
            7.433,
            3.105,
            "stroke_up,effective_tension,lmrp_velocity",
        ),
    ),
    "paper_basis": (
        {},
        dict(FB, tension_basis="wang_gao_2019"),
        (
            10.5952,
            5.392,
            -2.2907,
            17.018,
            -0.715,
            5.274,
            11.6200,
            8.4665,
            2.5931,
            3.389,
            None,
            "clearance",
        ),
    ),
    "ratio_0.9_ars": (
        {"top_tension_ratio": 0.9},
        ARS,
        (12.6835, 25.351, 1.4172, 15.310, -0.540, 6.914, 14.5473, 8.6008, 2.4873, 3.509, None, ""),
    ),
    "ars_phase_90": (
        {"phase_deg": 90.0},
        ARS,
        (
            14.7210,
            20.320,
            3.7246,
            8.169,
            -3.594,
            8.423,
            18.3837,
            3.4805,
            -2.1362,
            5.911,
            18.531,
            "stroke_up,max_tension,effective_tension,lmrp_velocity",
        ),
    ),
    "ars_phase_270": (
        {"phase_deg": 270.0},
        ARS,
        (
            14.7161,
            30.000,
            4.1609,
            20.076,
            3.572,
            8.412,
            13.1714,
            8.4115,
            2.4407,
            2.540,
            8.760,
            "stroke_up",
        ),
    ),
    "ars_mud_1800": (
        {"mud_density": 1800.0},
        ARS,
        (
            16.5344,
            25.246,
            5.6828,
            15.135,
            -0.441,
            9.436,
            19.0178,
            6.2544,
            -0.3336,
            6.258,
            7.784,
            "stroke_up,effective_tension,lmrp_velocity",
        ),
    ),
    "no_heave_quiet": (
        {"heave_amplitude": 0.0},
        dict(FB, **QUIET),
        (
            21.7258,
            28.364,
            0.0410,
            24.438,
            -0.892,
            18.604,
            16.4182,
            2.2384,
            -2.6201,
            9.910,
            1.911,
            "clearance,stroke_up,effective_tension,lmrp_velocity",
        ),
    ),
}


@pytest.mark.parametrize("row", ROWS)
def test_responses_match_the_reference_rows(row):
    samples, options, expected = ROWS[row]
    d = recoil_uq.simulate(base(**samples), **options).isel(sample=0)
    (c_max, t_max, c_min, t_min, xp_min, xp_max, f_max, f_min, t_eff, v_up, t_so, failed) = expected
    assert d.status.item() == "ok"
    assert float(d.max_clearance) == pytest.approx(c_max, abs=LENGTH)
    assert float(d.time_of_max_clearance) == pytest.approx(t_max, abs=TIME)
    assert float(d.min_clearance) == pytest.approx(c_min, abs=LENGTH)
    assert float(d.time_of_min_clearance) == pytest.approx(t_min, abs=TIME)
    assert float(d.lowest_piston_displacement) == pytest.approx(xp_min, abs=LENGTH)
    assert float(d.highest_piston_displacement) == pytest.approx(xp_max, abs=LENGTH)
    assert float(d.max_tensioner_force) == pytest.approx(f_max * 1e6, abs=FORCE)
    assert float(d.min_tensioner_force) == pytest.approx(f_min * 1e6, abs=FORCE)
    assert float(d.min_effective_tension) == pytest.approx(t_eff * 1e6, abs=FORCE)
    assert float(d.depth_of_min_effective_tension) == 2000.0
    assert float(d.max_lmrp_up_velocity) == pytest.approx(v_up, abs=SPEED)
    if t_so is None:
        assert not d.stroke_out.item() and np.isnan(float(d.time_of_stroke_out))
    else:
        assert d.stroke_out.item()
        assert float(d.time_of_stroke_out) == pytest.approx(t_so, abs=TIME)
    assert d.failed_checks.item() == failed
    assert d.safe.item() == (failed == "")


def test_more_outputs_of_the_default_row():
    # E10.3, "More outputs of the default row".
    d = recoil_uq.simulate(base(), **FB).isel(sample=0)
    assert float(d.time_of_first_fall) == pytest.approx(4.1964, abs=TIME)
    assert np.isnan(float(d.time_of_recontact)) and np.isnan(float(d.recontact_speed))
    assert float(d.time_of_highest_piston_displacement) == pytest.approx(4.5054, abs=TIME)
    assert float(d.time_of_lowest_piston_displacement) == pytest.approx(0.5408, abs=TIME)
    assert float(d.time_of_max_tensioner_force) == pytest.approx(0.5408, abs=TIME)
    assert float(d.time_of_min_tensioner_force) == pytest.approx(4.5054, abs=TIME)
    assert float(d.stroke_out_speed) == pytest.approx(5.6864, abs=SPEED)
    margins = {
        "clearance": (0.3318, LENGTH),
        "stroke_up": (-5.8490, LENGTH),
        "stroke_down": (7.5063, LENGTH),
        "max_tension": (1.3931e6, FORCE),
        "min_tension": (5.6967e6, FORCE),
        "effective_tension": (0.4929e6, FORCE),
        "connected_tension": (5.4224e6, FORCE),
        "lmrp_velocity": (-3.6278, SPEED),
    }
    for check, (value, tolerance) in margins.items():
        assert float(d[f"margin_{check}"]) == pytest.approx(value, abs=tolerance), check
        assert d[f"pass_{check}"].item() == (value >= 0), check
    assert float(d.limit_clearance) == 1.0 and float(d.limit_stroke_up) == 8.0
    assert d.lift_off.item() and float(d.release_force) == pytest.approx(6.4282e6, abs=100.0)


def test_paper_basis_row_reports_the_recontact():
    # E8: clearance fails -> re-contact time and impact speed (E10.3 paper-basis row).
    d = recoil_uq.simulate(base(), tension_basis="wang_gao_2019", **FB).isel(sample=0)
    assert float(d.time_of_first_fall) < float(d.time_of_recontact) < float(d.time_of_min_clearance)
    assert float(d.recontact_speed) > 0.0


@pytest.mark.parametrize(
    "phase, law, xp0, release",
    [
        (90.0, "linear", -3.594029, 9.0423e6),
        (270.0, "linear", 3.594029, 3.8142e6),
        (180.0, "linear", 0.0, 6.4282e6),
        (90.0, "nonlinear", -3.499495, None),
        (270.0, "nonlinear", 3.661827, None),
    ],
)
def test_connected_initial_state_at_the_heave_phase(phase, law, xp0, release):
    # E5 base-case values; the upper blocks balance at t = 0 (E10.4.2): u(0) from E5.
    d = recoil_uq.simulate(
        base(phase_deg=phase), duration=0.1, dat_model=law, keep_time_series=True, **FB, **QUIET
    ).isel(sample=0)
    assert float(d.initial_piston_displacement) == pytest.approx(xp0, abs=1e-6)
    assert float(d.piston_displacement[0]) == pytest.approx(
        float(d.initial_piston_displacement), abs=1e-9
    )
    assert float(d.clearance[0]) == pytest.approx(0.0, abs=1e-9)
    if release is not None:
        assert float(d.release_force) == pytest.approx(release, abs=100.0)
    u = d.block_displacement.values[:, 0]
    r = riser_properties(3000.0, P.riser_outer_diameter, P.riser_inner_diameter, P)
    kr = float(r.spring_stiffness)
    w = float(d.overpull - d.top_tension)  # −W_tot
    force = float(d.release_force) - w  # F_T0
    line = float(r.line_mass) * P.gravity
    assert kr * (u[0] - u[1]) == pytest.approx(force - line / 3, rel=1e-9)  # T1
    assert kr * (u[1] - u[2]) == pytest.approx(force - 2 * line / 3, rel=1e-9)  # T2


def _modal_error(phase, tolerance):
    """Largest clearance error [m] of the kernel against the exact modal solution (E10.4.3)."""
    d = recoil_uq.simulate(
        base(phase_deg=phase),
        duration=20.0,
        tolerance=tolerance,
        keep_time_series=True,
        tension_basis="wang_gao_2019",
        **FB,
        **QUIET,
    ).isel(sample=0)
    r = riser_properties(3000.0, P.riser_outer_diameter, P.riser_inner_diameter, P)
    m = np.ravel(
        inertia_masses(r, 3000.0, P.riser_outer_diameter, P.riser_inner_diameter, 1400.0, P, "dry")
    )
    kt = float(d.tensioner_stiffness)
    k = stiffness_matrix(kt, float(r.spring_stiffness))
    line = float(r.line_mass) * P.gravity
    weights = np.array([line / 3, line / 3, line / 3 + P.lmrp_mass * P.gravity])
    f0 = np.array([float(d.top_tension), 0.0, 0.0]) - weights
    u_eq = np.linalg.solve(k, f0)
    values, vectors = np.linalg.eigh(k / np.sqrt(np.outer(m, m)))
    phi = vectors / np.sqrt(m)[:, None]  # Φᵀ M Φ = I
    wk = np.sqrt(values)
    a, omega, ph = P.heave_amplitude, P.heave_frequency, math.radians(phase)
    t = d.time.values
    force = phi[0] * kt * a / (wk**2 - omega**2)  # particular amplitude per mode
    q_p = force[:, None] * np.sin(omega * t + ph)
    dq_p0 = force * omega * math.cos(ph)
    u0 = d.block_displacement.values[:, 0]
    v0 = d.block_velocity.values[:, 0]
    q0 = phi.T @ (m * (u0 - u_eq)) - q_p[:, 0]
    dq0 = phi.T @ (m * v0) - dq_p0
    q = q0[:, None] * np.cos(wk[:, None] * t) + (dq0 / wk)[:, None] * np.sin(wk[:, None] * t) + q_p
    u3 = u_eq[2] + phi[2] @ q
    return float(np.max(np.abs(d.clearance.values - (u3 - u0[2]))))


@pytest.mark.parametrize("phase", [0.0, 90.0, 215.0, 300.0])
def test_undamped_linear_force_balance_against_the_exact_modal_solution(phase):
    # E10.4.3: paper basis (the floor stays inactive), no drag or mud, with heave. The error
    # is the step control's: far below 1 mm at the default tolerance, and proportional to the
    # tolerance (measured 1.3-2.7e-6 m at 1e-7, 100x less per 100x smaller tolerance).
    errors = [_modal_error(phase, tolerance) for tolerance in (1e-7, 1e-9, 1e-11)]
    assert errors[0] < 1e-5
    assert errors[1] < errors[0] / 50 and errors[2] < errors[1] / 50


def test_rigid_riser_one_degree_of_freedom_limit():
    # E10.4.4: c(t) = (R/K)(1 − cos √(K/Σm)·t); stroke-out at +8 m.
    d = recoil_uq.simulate(
        base(heave_amplitude=0.0),
        duration=6.0,
        keep_time_series=True,
        parameters={"steel_modulus": 2.1e17},
        **FB,
        **QUIET,
    ).isel(sample=0)
    assert float(d.time_of_stroke_out) == pytest.approx(1.840535, abs=1e-3)
    assert float(d.stroke_out_speed) == pytest.approx(7.0563, abs=SPEED)
    assert float(d.max_clearance) == pytest.approx(17.676080, abs=LENGTH)
    assert float(d.time_of_max_clearance) == pytest.approx(3.918, abs=TIME)
    r, k = float(d.overpull), float(d.tensioner_stiffness)
    total = float(
        inertia_masses(
            riser_properties(3000.0, P.riser_outer_diameter, P.riser_inner_diameter, P),
            3000.0,
            P.riser_outer_diameter,
            P.riser_inner_diameter,
            1400.0,
            P,
            "dry",
        ).sum()
    )
    exact = r / k * (1.0 - np.cos(math.sqrt(k / total) * d.time.values))
    np.testing.assert_allclose(d.clearance.values, exact, atol=1e-4, rtol=0)


def test_energy_balance_with_valve_floor_and_drag():
    # E10.4.5 with the work of the valve and floor (ars_energy, E6.6) and of the drag: the
    # mechanical energy lost equals their sum (trapezoid rule on a 2 ms grid).
    h = 0.002
    d = recoil_uq.simulate(
        base(heave_amplitude=0.0, ars_delay=1.0, ars_ramp_time=0.2),
        duration=6.0,
        time_step=h,
        keep_time_series=True,
        mud_friction_sign=0,
        frontal_force_sign=0,
        **ARS,
    ).isel(sample=0)
    assert float(d.min_tensioner_force) < 0.0  # the floor was engaged
    r = riser_properties(3000.0, P.riser_outer_diameter, P.riser_inner_diameter, P)
    m = np.ravel(
        inertia_masses(r, 3000.0, P.riser_outer_diameter, P.riser_inner_diameter, 1400.0, P, "dry")
    )
    u, v = d.block_displacement.values, d.block_velocity.values
    kr, kt, setting = float(r.spring_stiffness), float(d.tensioner_stiffness), float(d.top_tension)
    line = float(r.line_mass) * P.gravity
    weights = np.array([line / 3, line / 3, line / 3 + P.lmrp_mass * P.gravity])
    xp = u[0]
    energy = (
        0.5 * np.einsum("i,it->t", m, v * v)
        + 0.5 * kr * ((u[0] - u[1]) ** 2 + (u[1] - u[2]) ** 2)
        + weights @ u
        - (setting * xp - 0.5 * kt * xp**2)
    )
    c = 0.5 * np.pi * 1025 * 0.5334 * 0.015 * 3000 / 3
    gas = setting - kt * xp
    valve_power = (gas - d.tensioner_force.values) * v[0]
    drag_power = c * np.sum(np.abs(v) ** 3, axis=0)
    trapezoid = lambda y: np.concatenate([[0.0], np.cumsum(0.5 * (y[1:] + y[:-1]) * h)])  # noqa: E731
    lost = energy[0] - energy
    assert float(d.ars_energy) == pytest.approx(trapezoid(valve_power)[-1], rel=1e-4)
    np.testing.assert_allclose(
        lost, trapezoid(valve_power) + trapezoid(drag_power), atol=2e-4 * float(d.ars_energy)
    )


def test_ars_terminal_velocity_with_constant_tensioner_force():
    # E10.4.6: tensioner_stiffness -> 0, rigid riser, no heave: ẋp -> √(R/c_res).
    d = recoil_uq.simulate(
        base(heave_amplitude=0.0),
        duration=10.0,
        keep_time_series=True,
        tensioner_stiffness=1e-6,
        parameters={"steel_modulus": 2.1e17},
        **ARS,
        **QUIET,
    ).isel(sample=0)
    assert float(d.ars_coefficient) == pytest.approx(2.897150e6, rel=1e-6)
    terminal = math.sqrt(float(d.overpull) / float(d.ars_coefficient))
    assert terminal == pytest.approx(1.489568, abs=1e-6)
    assert float(d.block_velocity[0, -1]) == pytest.approx(1.489569, abs=SPEED)


def test_vanishing_valve_recovers_the_case_without_it():
    # E10.4.7: a 10 m orifice differs from no ARS by ~4.5e-7 m, linear in c_v (c_v ∝ d^-4:
    # a 1 m orifice, 1e4 times the coefficient, differs by ~4.5e-3 m). At a tight tolerance,
    # so that the step control's error (the valve's schedule corners are step boundaries,
    # which change the steps) stays below the difference.
    no_valve = recoil_uq.simulate(base(), tolerance=1e-10, **FB)
    wide = recoil_uq.simulate(base(ars_orifice_diameter=10.0), tolerance=1e-10, **ARS)
    assert abs(wide.max_clearance.item() - no_valve.max_clearance.item()) < 1e-6
    assert abs(wide.min_clearance.item() - no_valve.min_clearance.item()) < 1e-6


def test_cavitation_floor():
    # E10.4.9: t_d 1 s, t_r 0.2 s, 3 in: unfloored minimum −2.919 MN at 1.0885 s.
    d = recoil_uq.simulate(
        base(ars_delay=1.0, ars_ramp_time=0.2), duration=5.0, keep_time_series=True, **ARS
    ).isel(sample=0)
    assert float(d.min_tensioner_force) == pytest.approx(-2.919e6, abs=FORCE)
    assert float(d.time_of_min_tensioner_force) == pytest.approx(1.0885, abs=TIME)
    assert float(d.tensioner_force.min()) == 0.0
    assert not d.pass_min_tension.item() and "min_tension" in d.failed_checks.item()


def test_linear_law_trajectory_does_not_depend_on_the_stroke_limits():
    # E10.4.8: limits ±8 m or ±1000 m give identical trajectories; only the flags differ.
    near = recoil_uq.simulate(base(), stroke_limits=(-8.0, 8.0), **FB)
    far = recoil_uq.simulate(base(), stroke_limits=(-1000.0, 1000.0), **FB)
    assert near.max_clearance.item() == far.max_clearance.item()
    assert near.stroke_out.item() and not far.stroke_out.item()


@pytest.mark.parametrize(
    "options, samples",
    [
        (FB, {}),
        (ARS, {}),
        (dict(FB, dat_model="nonlinear"), {}),
        (dict(dat_model="nonlinear"), {"heave_amplitude": 13.26, "phase_deg": 30.0}),
    ],
)
def test_outcomes_do_not_depend_on_the_step(options, samples):
    # E4.4, E8, E10.4: stroke-out time within 0.05 s and identical flags at two tolerances
    # of the step control; the output grid changes nothing at all.
    coarse = recoil_uq.simulate(base(**samples), **options).isel(sample=0)
    fine = recoil_uq.simulate(base(**samples), tolerance=1e-9, **options).isel(sample=0)
    grid = recoil_uq.simulate(base(**samples), time_step=0.02, **options).isel(sample=0)
    for name in coarse.data_vars:
        numeric = coarse[name].dtype.kind == "f"
        assert np.array_equal(coarse[name].values, grid[name].values, equal_nan=numeric), name
    assert coarse.stroke_out.item() == fine.stroke_out.item()
    if coarse.stroke_out.item():
        assert float(coarse.time_of_stroke_out) == pytest.approx(
            float(fine.time_of_stroke_out), abs=TIME
        )
        assert float(coarse.stroke_out_speed) == pytest.approx(
            float(fine.stroke_out_speed), abs=SPEED
        )
    if "failed_checks" in coarse:
        assert coarse.failed_checks.item() == fine.failed_checks.item()


def test_paper_formulation_nonlinear_stroke_limits_default():
    # E4.4: (−0.9·Vhi/Ar, +0.9·Vli/Ap) for the paper's nonlinear law; none for its linear one.
    d = recoil_uq.simulate(base(), duration=1.0, dat_model="nonlinear")
    assert d.attrs["stroke_limits"] == pytest.approx([-0.9 * 6.0 / 0.2048, 0.9 * 2.25 / 0.2463])
    assert "stroke_limits" not in recoil_uq.simulate(base(), duration=1.0).attrs


def test_contents_pressure_ends_at_the_frontal_force():
    # E10.4.10 / E7.3: A·Δp(L) = Fend, and Δp = 0 at rest with a full column.
    column = MudColumn.build([3000.0], [0.4826], P)
    length, velocity = np.array([1800.0]), np.array([1.3])
    (bottom,) = column.contents_excess_force(length, velocity, [column.length])
    _, frontal = column.forces(length, velocity)
    assert bottom[0] == pytest.approx(frontal[0], rel=1e-12)
    rest = column.contents_excess_force(column.length, np.zeros(1), [column.length / 3])
    assert rest[0][0] == pytest.approx(0.0, abs=1e-6)


def test_force_balance_batch_equals_each_sample_alone():
    samples = {
        "phase_deg": [0.0, 120.0, 250.0],
        "ars_orifice_diameter": [0.0762, 0.05, 0.12],
        "mud_density": [1400.0, 1700.0, 1400.0],
        "top_tension_ratio": [1.0, 0.9, 1.2],
    }
    batch = recoil_uq.simulate(samples, duration=8.0, **ARS)
    for i in range(3):
        alone = recoil_uq.simulate(
            {k: v[i : i + 1] for k, v in samples.items()}, duration=8.0, **ARS
        )
        for name in ("max_clearance", "min_effective_tension", "ars_energy", "time_of_stroke_out"):
            np.testing.assert_equal(alone[name].item(), batch[name][i].item())


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (
            dict(formulation="engineering"),
            r"option 'formulation' = 'engineering': allowed: "
            r"'wang_gao_2019', 'force_balance'",
        ),
        (
            dict(tension_basis="api"),
            r"option 'tension_basis' = 'api': allowed: None or 'rp16q', "
            r"'wang_gao_2019' or a number > 0 N",
        ),
        (dict(formulation="force_balance", tension_basis=-1.0), r"'tension_basis' = -1.0"),
        (
            dict(stroke_limits=(1.0, 2.0)),
            r"option 'stroke_limits' = \(1.0, 2.0\): allowed: None or "
            r"a pair \(s_down, s_up\)",
        ),
        (
            dict(anti_recoil=True),
            r"option 'anti_recoil' = True: allowed: None \(only "
            r"formulation='force_balance' takes it\)",
        ),
        (dict(tension_basis="rp16q"), r"'tension_basis' = 'rp16q': allowed: None \(only"),
        (
            dict(formulation="force_balance", dat_model="nonlinear", tensioner_stiffness=1e6),
            r"option 'tensioner_stiffness' = 1000000.0: allowed: None with dat_model='nonlinear'",
        ),
        (
            dict(formulation="force_balance", dat_model="nonlinear", stroke_limits=(-8.0, 9.5)),
            r"option 'stroke_limits' = \(-8.0, 9.5\): allowed: limits inside the gas volumes",
        ),
        (dict(formulation="force_balance", inertia="wet"), r"option 'inertia' = 'wet'"),
        (
            dict(formulation="force_balance", ars_direction="down"),
            r"option 'ars_direction' = 'down'",
        ),
        (
            dict(formulation="force_balance", lmrp_velocity_limit=0.0),
            r"'lmrp_velocity_limit' = 0.0",
        ),
        (
            dict(samples={"top_tension_ratio": [1.1]}),
            r"factor 'top_tension_ratio': only "
            r"formulation='force_balance' takes it",
        ),
        (
            dict(samples={"ars_delay": [0.5]}, formulation="force_balance"),
            r"factor 'ars_delay': needs anti_recoil=True",
        ),
        (
            dict(parameters={"tensioners_out_of_service": 6.0}),
            r"'tensioner_units' = 6.0 must exceed",
        ),
        (
            dict(parameters={"tensioner_units": 5.5}),
            r"'tensioner_units' = 5.5 must be integer-valued",
        ),
    ],
)
def test_bad_engineering_input_raises_before_any_work(kwargs, message):
    samples = kwargs.pop("samples", {"phase_deg": [0.0]})
    with pytest.raises(recoil_uq.ModelError, match=message):
        recoil_uq.simulate(samples, **kwargs)


def test_physical_violations_of_the_new_factors_are_flagged_per_sample():
    d = recoil_uq.simulate(
        {"ars_ramp_time": [0.0, 1.0], "mud_density": [1400.0, 1000.0]}, duration=1.0, **ARS
    )
    assert d.status[0].item() == "invalid input: ars_ramp_time must be > 0 s"
    assert (
        d.status[1].item() == "invalid input: mud_density must exceed seawater_density 1025 kg/m3"
    )
    assert not d.safe.any() and (d.failed_checks == "").all()


def test_nonlinear_continuation_is_c1_at_the_stroke_limit():
    # E10.4.8: force jump < 0.6 N over 2e-7 m, stiffness 2951.160 / 2951.161 kN/m at +8 m.
    setting = np.array([15.769599381751213e6])
    spring = GasSpring(
        setting,
        np.array([727337.26]),
        np.array([1.0]),
        rod_end_precharge(setting, P),
        np.array([-8.0]),
        np.array([8.0]),
        True,
    )
    inside, k_inside = spring.force_and_stiffness(np.array([8.0 - 1e-7]), P)
    outside, k_outside = spring.force_and_stiffness(np.array([8.0 + 1e-7]), P)
    assert abs(inside[0] - outside[0]) < 0.6
    assert k_inside[0] == pytest.approx(2951.160e3, abs=1.0)
    assert k_outside[0] == pytest.approx(2951.161e3, abs=1.0)


def test_legacy_planted_nonlinear_case_strokes_out_at_the_start():
    # E10.4.8: A = 10.6 m, φ = 276° (paper formulation, nonlinear): time_of_stroke_out = 0
    # instead of a step-dependent "gas volume emptied".
    d = recoil_uq.simulate(
        base(heave_amplitude=10.6, phase_deg=276.0), duration=5.0, dat_model="nonlinear"
    ).isel(sample=0)
    assert d.status.item() == "ok" and d.stroke_out.item()
    assert float(d.time_of_stroke_out) == 0.0
