"""The hang-off physics (physics/hangoff.py) against model-spec-rig R2.3, R3.3, R3.5, R4.2, R8.

Sources: R8.1 (derived values), the settled columns of R8.2's sanity table ("settled xp ± a_p
(undamped)", "c_set − a_c", the lock rows' reaction band), the closed forms of the oracles E, F
and H of R8.4, the periods of R3.5 and R4.2, and E5 for the nonlinear law. R8's numbers come
from an independent reference implementation. Tolerance: half a unit of the spec's last
printed digit; one unit where an input (x_i, printed to 3 decimals) is itself rounded.

Base case (R8): 3000 m, 1400 kg/m³, A 4.42 m, ω π/10, linear law, dry inertia, ARS 3 in,
valve "up". Every input is computed by the package's own physics functions.
"""

import math

import numpy as np
import pytest

from recoil_uq.model.params import wang_gao_2019 as P
from recoil_uq.model.physics.anti_recoil import valve_coefficient
from recoil_uq.model.physics.hangoff import (
    IsolatedSpring,
    fixed_top_periods,
    free_periods,
    isolated_stiffness,
    settled_state,
    unit_loss_statics,
)
from recoil_uq.model.physics.riser import inertia_masses, riser_properties
from recoil_uq.model.physics.tension import (
    GasSpring,
    connected_state,
    gas_stiffness,
    reference_top_tension,
    rod_end_precharge,
    weights,
)

GEOMETRY = (P.water_depth, P.riser_outer_diameter, P.riser_inner_diameter)
RISER = riser_properties(*GEOMETRY, P)
KR = np.atleast_1d(RISER.spring_stiffness)
DRY = inertia_masses(RISER, *GEOMETRY, P.mud_density, P, inertia="dry").reshape(3, 1)
WEIGHT = weights(np.atleast_1d(RISER.line_mass), P)
T_SET = reference_top_tension(
    "rp16q", WEIGHT, P.mud_density, P.riser_inner_diameter, P.water_depth, RISER.top_tension, P
)
PRECHARGE = rod_end_precharge(T_SET, P)
K = gas_stiffness(0.0, PRECHARGE, P)
LIMITS = np.atleast_1d(-8.0), np.atleast_1d(8.0)
LINEAR = GasSpring(T_SET, K, np.ones(1), PRECHARGE, *LIMITS, nonlinear=False)
NONLINEAR = LINEAR._replace(nonlinear=True)
BOP = connected_state(LINEAR, WEIGHT, KR, np.zeros(1), np.zeros(1), P).bop
C_RES = valve_coefficient(0.0762, P)
A, OMEGA = 4.42, math.pi / 10
V_ACC = 2.0  # accumulator_gas_volume default, R1.1
ONE_OUT = 5.0 / 6.0  # φ with one of six units lost, R2.3


def settle(end_state, amplitude=A, **keywords):
    keywords.setdefault("spring", LINEAR)
    keywords.setdefault("parameters", P)
    return settled_state(end_state, DRY, KR, WEIGHT, BOP, amplitude, OMEGA, **keywords)


def test_base_inputs_are_the_specs():
    # E10.2, R8 (the inputs of every row below)
    assert float(T_SET[0]) == pytest.approx(15.769599e6, abs=0.5)  # T_min, R2.1
    assert float(WEIGHT.total[0]) == pytest.approx(9.341365e6, abs=0.5)
    assert float(WEIGHT.lmrp[0]) == pytest.approx(1.012932e6, abs=0.5)
    assert float(WEIGHT.line[0]) == pytest.approx(8.328433e6, abs=0.5)
    assert float(PRECHARGE[0]) == pytest.approx(12.953597e6, abs=0.5)
    assert float(K[0]) == pytest.approx(727.3373e3, abs=0.05)
    assert float(BOP[0]) == pytest.approx(-3.666965, abs=5e-7)
    assert float(C_RES) == pytest.approx(2.897150e6, abs=0.5)
    np.testing.assert_allclose(DRY[:, 0], [363383.3, 324541.3, 443303.5], atol=0.05)
    assert float(1.0 + 2.0 * K[0] / KR[0]) == pytest.approx(1.2298, abs=5e-5)  # R3.1, R8.1


def test_isolated_stiffness_of_r8_1():
    # R8.1 (V_acc 2.0 m³) and R3.3 (V_acc 1.5 m³)
    k_iso = isolated_stiffness(K, PRECHARGE, V_ACC, P)
    assert float(k_iso[0]) == pytest.approx(2139.9516e3, abs=0.05)
    assert float(k_iso[0] / K[0]) == pytest.approx(2.942172, abs=5e-7)
    assert float(isolated_stiffness(K, PRECHARGE, 1.5, P)[0]) == pytest.approx(2846.259e3, abs=0.5)
    # a user tensioner_stiffness keeps the gas law's split: K_iso scales with K (R3.3)
    assert isolated_stiffness(2.0 * K, PRECHARGE, V_ACC, P) == pytest.approx(2.0 * k_iso)


def test_unit_loss_statics_of_r8_1():
    # R8.1 / R2.3: one unit out
    statics = unit_loss_statics(T_SET, WEIGHT.total, K, ONE_OUT)
    assert float(statics.overpull[0]) == pytest.approx(3.799968e6, abs=0.5)
    assert float(statics.piston_displacement[0]) == pytest.approx(6.269391, abs=5e-7)
    # all units: E5's R and xp_eq
    full = unit_loss_statics(T_SET, WEIGHT.total, K, 1.0)
    assert float(full.overpull[0]) == pytest.approx(6.428234e6, abs=0.5)
    assert float(full.piston_displacement[0]) == pytest.approx(8.838038, abs=5e-7)


# R8.2 settled columns: (keywords, xp_set, a_p, a_p undamped, c_set, a_c, tolerance)
SOFT_ROWS = {
    "ARS off": (dict(), 8.838, 0.812, 0.812, 10.869, 5.332, 5e-4),
    "none d=0": (dict(ars_coefficient=C_RES), 8.838, 0.802, 0.812, 10.869, 5.314, 5e-4),
    # x_i printed to 3 decimals (0.057 at t_i 1.000 s; 3.478 at 2.000 s): one unit
    "isolate d=0": (
        dict(ars_coefficient=C_RES, isolation_stroke=0.057, accumulator_volume=V_ACC),
        3.041,
        0.246,
        0.246,
        5.072,
        4.756,
        1e-3,
    ),
    "isolate d=+1": (
        dict(ars_coefficient=C_RES, isolation_stroke=3.478, accumulator_volume=V_ACC),
        5.300,
        0.246,
        0.246,
        7.331,
        4.756,
        1e-3,
    ),
    "none, 1 unit out": (
        dict(ars_coefficient=C_RES, active_fraction=ONE_OUT),
        6.269,
        0.991,
        1.012,
        8.301,
        5.499,
        5e-4,
    ),
}


@pytest.mark.parametrize("row", SOFT_ROWS)
def test_soft_hangoff_rows_of_r8_2(row):
    keywords, xp, a_p, undamped, c_set, a_c, tolerance = SOFT_ROWS[row]
    end_state = "isolate" if "isolation_stroke" in keywords else "none"
    state = settle(end_state, **keywords)
    assert float(state.piston_displacement[0]) == pytest.approx(xp, abs=tolerance)
    assert float(state.stroke_amplitude[0]) == pytest.approx(a_p, abs=tolerance)
    assert float(state.stroke_amplitude_undamped[0]) == pytest.approx(undamped, abs=tolerance)
    assert float(state.clearance_mean[0]) == pytest.approx(c_set, abs=tolerance)
    assert float(state.clearance_amplitude[0]) == pytest.approx(a_c, abs=tolerance)
    assert not state.near_resonance[0]  # R8.2: "near res" False
    assert np.isnan(state.reaction_min[0]) and np.isnan(state.reaction_max[0])


# R8.2 lock rows: x_L last -> c_set − a_c, reaction band 8.8424 .. 9.8403 MN
LOCK_ROWS = {
    "lock d=-1": (7.895, 9.926),
    "lock d=+0": (7.898, 9.929),
    "lock d=+1": (5.134, 7.165),
    "lock, 1 unit out": (5.376, 7.407),
}


@pytest.mark.parametrize("row", LOCK_ROWS)
def test_locked_hangoff_rows_of_r8_2(row):
    x_lock, c_set = LOCK_ROWS[row]
    state = settle("lock", lock_stroke=x_lock, spring=None, parameters=None)
    assert float(state.piston_displacement[0]) == x_lock
    assert float(state.stroke_amplitude[0]) == 0.0
    assert float(state.stroke_amplitude_undamped[0]) == 0.0
    assert float(state.clearance_mean[0]) == pytest.approx(c_set, abs=5e-4)
    assert float(state.clearance_amplitude[0]) == pytest.approx(4.505, abs=5e-4)
    assert float(state.reaction_min[0]) == pytest.approx(8.8424e6, abs=50.0)
    assert float(state.reaction_max[0]) == pytest.approx(9.8403e6, abs=50.0)
    assert not state.near_resonance[0]
    assert np.isnan(state.top_stiffness[0])


def test_lock_band_with_one_unit_out_against_the_relief():
    # R8.2 "lock, 1 unit out": margin_settled_lock 6.0065 MN = F_hi − settled_reaction_max,
    # F_hi = lock_relief_fraction · unit_dtl · N_act (R3.3), 0.95 · 750 kips · 5 (R1.1)
    state = settle("lock", lock_stroke=5.376)
    relief = 0.95 * 3.336166e6 * 5
    assert relief - float(state.reaction_max[0]) == pytest.approx(6.0065e6, abs=50.0)


def test_post_isolation_oracle_f():
    # R8.4 F: no heave, no mud, no drag, valve "both", V_acc 2.0, x_i 0.804969 -> 3.535288 m;
    # closed form xp_set = x_i + (φF(x_i) − W_tot)/(φK_iso) (R8.4 summary)
    state = settle(
        "isolate",
        amplitude=0.0,
        ars_coefficient=C_RES,
        direction="both",
        isolation_stroke=0.804969,
        accumulator_volume=V_ACC,
    )
    assert float(state.piston_displacement[0]) == pytest.approx(3.535288, abs=5e-7)
    assert float(state.top_stiffness[0]) == pytest.approx(2139.952e3, abs=0.5)
    assert float(state.stroke_amplitude[0]) == 0.0


def test_post_lock_oracle_e():
    # R8.4 E: no heave, x_L 9.023096 -> settled clearance 11.054232 m, reaction W_tot
    state = settle("lock", amplitude=0.0, lock_stroke=9.023096)
    assert float(state.clearance_mean[0]) == pytest.approx(11.054232, abs=5e-7)
    assert float(state.clearance_amplitude[0]) == 0.0
    assert float(state.reaction_min[0]) == float(state.reaction_max[0]) == float(WEIGHT.total[0])


def test_unit_loss_oracle_h_and_e5_statics():
    # R8.4 H: one unit out, no heave: xp_set 6.269391 m; E5: c_eq = xp_eq + 2R/Kr = 10.869174
    lost = settle("none", amplitude=0.0, active_fraction=ONE_OUT)
    assert float(lost.piston_displacement[0]) == pytest.approx(6.269391, abs=5e-7)
    full = settle("none", amplitude=0.0)
    assert float(full.piston_displacement[0]) == pytest.approx(8.838038, abs=5e-7)
    assert float(full.clearance_mean[0]) == pytest.approx(10.869174, abs=5e-7)


def test_nonlinear_law_reproduces_the_e5_equilibrium():
    # E5: the nonlinear law gives xp_eq = 8.022081 m, c_eq = 10.053217 m (no heave)
    state = settle("none", amplitude=0.0, spring=NONLINEAR)
    assert float(state.piston_displacement[0]) == pytest.approx(8.022081, abs=5e-7)
    assert float(state.clearance_mean[0]) == pytest.approx(10.053217, abs=5e-7)
    # k_top is the law's tangent there (beyond +8 m: the continued tangent, 2951.161 kN/m)
    assert float(state.top_stiffness[0]) == pytest.approx(2951.161e3, abs=0.5)  # E10.4


def test_periods_of_r3_5_and_r4_2():
    # R3.5: fixed-top periods 2.59 s and 0.913 s (dry); 2.42 / 0.85 s submerged
    fundamental, second = fixed_top_periods(KR, DRY)[:, 0]
    assert float(fundamental) == pytest.approx(2.59, abs=5e-3)
    assert float(second) == pytest.approx(0.913, abs=5e-4)
    submerged = RISER.block_masses.reshape(3, 1)
    np.testing.assert_allclose(fixed_top_periods(KR, submerged)[:, 0], [2.42, 0.85], atol=5e-3)
    # R4.2: soft hang-off free periods 8.118 s, 8.840 s (one unit out), 4.537 s (V_acc 1.5)
    assert float(free_periods(K, KR, DRY)[0, 0]) == pytest.approx(8.118, abs=5e-4)
    assert float(free_periods(ONE_OUT * K, KR, DRY)[0, 0]) == pytest.approx(8.840, abs=5e-4)
    k_iso = isolated_stiffness(K, PRECHARGE, 1.5, P)
    assert float(free_periods(k_iso, KR, DRY)[0, 0]) == pytest.approx(4.537, abs=5e-4)
    np.testing.assert_allclose(free_periods(K, KR, DRY)[:, 0], [8.1176, 1.5315, 0.8451], atol=5e-5)
    # the settled state reports the same fundamentals
    assert float(settle("none").natural_period[0]) == pytest.approx(8.118, abs=5e-4)
    assert float(settle("lock", lock_stroke=7.895).natural_period[0]) == pytest.approx(
        2.59, abs=5e-3
    )


def test_near_resonance_flag():
    # R4.2: |1 − (T_n/T)²| < 0.2
    period = float(free_periods(K, KR, DRY)[0, 0])
    for ratio, expected in ((1.05, True), (0.95, True), (1.2, False), (0.85, False)):
        omega = 2.0 * math.pi / (ratio * period)
        state = settled_state("none", DRY, KR, WEIGHT, BOP, 1.0, omega, spring=LINEAR, parameters=P)
        assert bool(state.near_resonance[0]) is expected, ratio


def test_damped_amplitude_is_the_harmonic_balance_fixed_point():
    # R4.2: where the fixed-point iteration converges it gives the bisection's root; "both"
    # damps twice as hard as "up"
    state = settle("none", ars_coefficient=C_RES, tolerance=1e-10)
    undamped = settle("none")
    a_p = float(undamped.stroke_amplitude[0])
    for _ in range(50):
        c_eq = 4.0 / (3.0 * math.pi) * float(C_RES) * OMEGA * a_p
        top = float(K[0])
        m = np.diag(DRY[:, 0])
        kr = float(KR[0])
        stiffness = np.array([[top + kr, -kr, 0.0], [-kr, 2 * kr, -kr], [0.0, -kr, kr]])
        system = stiffness + 1j * OMEGA * np.diag([c_eq, 0.0, 0.0]) - OMEGA**2 * m
        u = np.linalg.solve(system, np.array([top + 1j * OMEGA * c_eq, 0.0, 0.0]) * A)
        a_p = abs(u[0] - A)
    assert float(state.stroke_amplitude[0]) == pytest.approx(a_p, abs=1e-9)
    both = settle("none", ars_coefficient=C_RES, direction="both")
    assert both.stroke_amplitude[0] < state.stroke_amplitude[0] < undamped.stroke_amplitude[0]


def test_bisection_root_near_resonance():
    # R4.2: base case, A 4 m, T <= 10 s, where the fixed-point iteration oscillates: the
    # defined value solves a_p = g(a_p) to the bisection tolerance
    omega = 2.0 * math.pi / 8.5
    keywords = dict(spring=LINEAR, parameters=P, ars_coefficient=C_RES)
    state = settled_state("none", DRY, KR, WEIGHT, BOP, 4.0, omega, tolerance=1e-9, **keywords)
    a_p = float(state.stroke_amplitude[0])
    assert 0.0 < a_p < float(state.stroke_amplitude_undamped[0])
    assert state.near_resonance[0]
    # g(a_p) recomputed from an undamped call with the equivalent linear damping folded in
    c_eq = 4.0 / (3.0 * math.pi) * float(C_RES) * omega * a_p
    top, kr = float(K[0]), float(KR[0])
    stiffness = np.array([[top + kr, -kr, 0.0], [-kr, 2 * kr, -kr], [0.0, -kr, kr]])
    system = stiffness + 1j * omega * np.diag([c_eq, 0.0, 0.0]) - omega**2 * np.diag(DRY[:, 0])
    u = np.linalg.solve(system, np.array([top + 1j * omega * c_eq, 0.0, 0.0]) * 4.0)
    assert abs(u[0] - 4.0) == pytest.approx(a_p, abs=1e-6)


def test_open_valve_is_the_undamped_state():
    # R4.2 "trigger never fired": valve open, c_eq = 0
    state = settle("none", ars_coefficient=0.0)
    assert state.stroke_amplitude[0] == pytest.approx(state.stroke_amplitude_undamped[0], abs=1e-6)


def test_isolated_spring_is_continuous_and_its_tangent_is_k_iso():
    # R3.3: force continuous at t_i; the linear law's K_iso is the nonlinear law's tangent
    # when isolated at mid-stroke
    x_i = np.array([0.0, 0.804969, 3.478, -2.0])
    volume = np.full(4, V_ACC)
    springs = [
        s._replace(**{f: np.repeat(getattr(s, f), 4) for f in s._fields[:-1]})
        for s in (LINEAR, NONLINEAR)
    ]
    for spring in springs:
        law = IsolatedSpring(spring, x_i, volume)
        force, _ = law.force_and_stiffness(x_i, P)
        np.testing.assert_allclose(force, spring.force(x_i, P), rtol=1e-14)
        # stiffness = −dF/dxp (central difference), inside and beyond the continuation edges
        for xp in (x_i + 0.5, x_i - 1.0, np.full(4, 9.0), np.full(4, -7.5)):
            step = 1e-4
            slope = -(
                law.force_and_stiffness(xp + step, P)[0] - law.force_and_stiffness(xp - step, P)[0]
            ) / (2 * step)
            np.testing.assert_allclose(law.force_and_stiffness(xp, P)[1], slope, rtol=1e-6)
    tangent = IsolatedSpring(NONLINEAR, np.zeros(1), np.full(1, V_ACC)).force_and_stiffness(
        np.zeros(1), P
    )[1]
    assert float(tangent[0]) == pytest.approx(float(isolated_stiffness(K, PRECHARGE, V_ACC, P)[0]))


def test_nonlinear_isolated_law_continues_below_ten_percent_of_the_volume():
    # R3.3: tangent continuation where V_ai + Ar·(xp − x_i) < 0.1·V_ai (here above s_down)
    x_i, volume = np.array([0.0]), np.array([1.7])
    law = IsolatedSpring(NONLINEAR._replace(low=np.array([-20.0])), x_i, volume)
    edge = -0.9 * 1.7 / P.rod_end_area
    _, at_edge = law.force_and_stiffness(np.array([edge]), P)
    _, beyond = law.force_and_stiffness(np.array([edge - 1.0]), P)
    assert float(beyond[0]) == pytest.approx(float(at_edge[0]), rel=1e-12)
    # nonlinear isolated settled state: φ·F_iso(xp_set) = W_tot
    state = settle(
        "isolate",
        amplitude=0.0,
        spring=NONLINEAR,
        isolation_stroke=0.804969,
        accumulator_volume=V_ACC,
    )
    law = IsolatedSpring(NONLINEAR, np.array([0.804969]), np.array([V_ACC]))
    force = law.force(state.piston_displacement, P)
    assert float(force[0]) == pytest.approx(float(WEIGHT.total[0]), abs=1e-3)


def test_vectorised_over_samples():
    # one call over samples equals the calls per sample (batch independence)
    phi = np.array([1.0, ONE_OUT, 1.0])
    amplitude = np.array([4.42, 4.42, 2.0])
    omega = np.array([OMEGA, OMEGA, 2 * math.pi / 12])
    n = 3
    spring = LINEAR._replace(**{f: np.repeat(getattr(LINEAR, f), n) for f in LINEAR._fields[:-1]})
    weight = weights(np.repeat(RISER.line_mass, n), P)
    batch = settled_state(
        "none",
        np.repeat(DRY, n, axis=1),
        np.repeat(KR, n),
        weight,
        np.repeat(BOP, n),
        amplitude,
        omega,
        spring=spring,
        parameters=P,
        active_fraction=phi,
        ars_coefficient=C_RES,
    )
    for j in range(n):
        single = settled_state(
            "none",
            DRY,
            KR,
            WEIGHT,
            BOP,
            amplitude[j],
            omega[j],
            spring=LINEAR,
            parameters=P,
            active_fraction=phi[j],
            ars_coefficient=C_RES,
        )
        for field in ("piston_displacement", "stroke_amplitude", "clearance_mean"):
            assert getattr(batch, field)[j] == pytest.approx(getattr(single, field)[0], abs=1e-6)


def test_bad_arguments_raise():
    with pytest.raises(ValueError, match="end_state 'hold'"):
        settle("hold")
    with pytest.raises(ValueError, match="direction 'down'"):
        settle("none", direction="down")
    with pytest.raises(ValueError, match="isolation_stroke, accumulator_volume"):
        settle("isolate")
    with pytest.raises(ValueError, match="lock_stroke"):
        settle("lock")
