"""The compiled kernel against the documented physics it mirrors, and its numerical contract.

The pure functions of ``recoil_uq.model.physics`` are the source of each force law; the
kernel (``recoil_uq.model.kernel``) mirrors them one sample at a time. These tests hold each
mirror to its source, and the integrator to what it promises: batch, thread and output-grid
independence, dense output and Hermite location of order as documented.
"""

import math

import numpy as np
import pytest
import reference_model as rm

import recoil_uq
import recoil_uq.model.kernel.layout as L
from recoil_uq.model.heave import IrregularHeave
from recoil_uq.model.kernel import hermite, is_compiled, physics, rk, tables, warm_up
from recoil_uq.model.params import wang_gao_2019 as P
from recoil_uq.model.physics.anti_recoil import closure, delivered_force, valve_force
from recoil_uq.model.physics.hydrodynamics import drag_force
from recoil_uq.model.physics.mud import MudColumn
from recoil_uq.model.physics.realisation import heave_components
from recoil_uq.model.physics.tension import GasSpring, gas_stiffness, rod_end_precharge
from recoil_uq.model.physics.tensioner import continued_gas_law, dat_force

SETTING = 15.769599381751213e6  # T_ref of the base case, rp16q (E10.2) [N]


def _row(**values) -> np.ndarray:
    """A P row with the Table 1 tensioner and the given columns."""
    p = np.zeros(L.N_P)
    p[L.ROD_VOLUME], p[L.ROD_AREA] = P.rod_end_volume, P.rod_end_area
    p[L.REAR_PRESSURE], p[L.REAR_VOLUME] = P.rear_end_pressure, P.rear_end_volume
    p[L.REAR_AREA], p[L.EXPONENT] = P.rear_end_area, P.polytropic_exponent
    for name, value in values.items():
        p[getattr(L, name)] = value
    return p


XP = np.array([-30.0, -26.0, -8.5, -3.0, 0.0, 2.5, 7.9, 8.0, 8.3, 12.0])


@pytest.mark.parametrize("factor", [1.0, 2.5])
def test_force_balance_gas_spring_mirrors_gas_spring(factor):
    precharge = float(rod_end_precharge(SETTING, P))
    k0 = float(gas_stiffness(0.0, precharge, P))
    for nonlinear in (False, True):
        spring = GasSpring(
            *np.atleast_1d(SETTING, factor * k0, factor, precharge, -8.0, 8.0), nonlinear=nonlinear
        )
        p = _row(
            NONLINEAR=float(nonlinear),
            F0=SETTING,
            K_LINEAR=factor * k0,
            K_FACTOR=factor,
            G0=SETTING,
            GAS_UNITS=P.tensioner_units,
            GAS_PRESSURE=precharge,
            STROKE_LOW=-8.0,
            STROKE_HIGH=8.0,
        )
        force, stiffness = spring.force_and_stiffness(XP, P)
        mirrored = np.array([physics.spring_force(x, p) for x in XP])
        np.testing.assert_allclose(mirrored[:, 0], force, rtol=1e-13, atol=1e-6)
        np.testing.assert_allclose(mirrored[:, 1], np.broadcast_to(stiffness, XP.shape), rtol=1e-13)


def test_paper_gas_law_mirrors_dat_force():
    low, high = -0.9 * P.rod_end_volume / P.rod_end_area, 0.9 * P.rear_end_volume / P.rear_end_area
    preload = float(dat_force(0.0, P))
    p = _row(
        NONLINEAR=1.0,
        K_FACTOR=1.7,
        G0=preload,
        GAS_UNITS=P.tensioner_count,
        GAS_PRESSURE=P.rod_end_pressure,
        STROKE_LOW=low,
        STROKE_HIGH=high,
    )
    force, stiffness = continued_gas_law(XP, low, high, P.tensioner_count, P.rod_end_pressure, P)
    mirrored = np.array([physics.spring_force(x, p) for x in XP])
    np.testing.assert_allclose(mirrored[:, 0], 1.7 * (force - preload), rtol=1e-12, atol=1e-6)
    np.testing.assert_allclose(mirrored[:, 1], 1.7 * stiffness, rtol=1e-13)


def test_valve_schedule_mirrors_closure():
    t = np.linspace(-0.5, 3.0, 36)
    fraction, rate = closure(t, 0.4, 1.3)
    mirrored = np.array([physics.closure(x, 0.4, 1.3) for x in t])
    np.testing.assert_allclose(mirrored[:, 0], fraction, rtol=0, atol=1e-15)
    np.testing.assert_allclose(mirrored[:, 1], rate, rtol=0, atol=1e-15)


@pytest.mark.parametrize("both", [False, True])
def test_right_hand_side_mirrors_the_force_laws(both):
    # one state of the force balance with the valve at mid-ramp and drag: E4.2, E6
    c_res, masses, kr, drag = 2.89715e6, (3.6e5, 3.2e5, 4.4e5), 1.1e7, 12882.1
    p = _row(
        FORCE_BALANCE=1.0,
        F0=SETTING,
        K_LINEAR=727.3373e3,
        K_FACTOR=1.0,
        G0=SETTING,
        M1=masses[0],
        M2=masses[1],
        M3=masses[2],
        KR=kr,
        W1=2.8e6,
        W2=2.8e6,
        W3=3.8e6,
        DRAG=drag,
        VALVE=c_res,
        VALVE_RAMP=1.0,
        VALVE_BOTH=float(both),
        UNITS=6.0,
    )
    ds = np.zeros(physics.N_D)
    ds[physics.D_FRACTION], ds[physics.D_UNITS], ds[physics.D_CLOSURE] = 1.0, 6.0, 0.0
    mud = np.zeros((1, 4, L.N_MUD))
    for rate in (-1.3, 0.4, 2.2):  # down-stroke, up-stroke, up-stroke into the floor
        x0, dx0 = 0.7, -0.2
        y = np.array([1.5, 0.9, -2.0, dx0 + rate, 0.5, 1.1, 0.0, 0.0])
        dy, aux = np.empty(8), np.empty(physics.N_AX)
        physics.rhs(0.5, y, x0, dx0, 0.0, 0.0, p, ds, mud, np.array([np.nan]), dy, aux)
        fraction, _ = closure(0.5, 0.0, 1.0)
        spring = SETTING - 727.3373e3 * (y[0] - x0)
        valve, _ = valve_force(rate, c_res * fraction, both)
        top = float(delivered_force(spring + valve))
        fd = drag_force(y[3:6], drag)
        expected = [
            (top - kr * (y[0] - y[1]) - 2.8e6 + fd[0]) / masses[0],
            (kr * (y[0] - y[1]) - kr * (y[1] - y[2]) - 2.8e6 + fd[1]) / masses[1],
            (kr * (y[1] - y[2]) - 3.8e6 + fd[2]) / masses[2],
        ]
        np.testing.assert_allclose(dy[3:6], expected, rtol=1e-13)
        assert aux[physics.AX_TOP] == pytest.approx(top, rel=1e-14, abs=1e-6)
        assert dy[6] == pytest.approx((spring - top) * rate, rel=1e-12)  # E6.6


def test_mud_table_mirrors_mud_column():
    # the node forces are MudColumn's at the node states, and the states follow the column's
    # equation (model-spec §4, E7.3): against RK4 steps of 1 ms with MudColumn.rk4_step
    depth = np.array([1500.0, 3000.0])
    column = MudColumn.build(
        depth, P.riser_inner_diameter, P, "printed", mud_density=np.array([1400.0, 1800.0])
    )
    nodes = 81
    table = np.empty((2, nodes, L.N_MUD))
    discharge = np.empty(2)
    tables.mud_tables(*tables.mud_table_inputs(column), nodes, table, discharge)
    lm, v = table[:, :, L.MUD_LENGTH], table[:, :, L.MUD_VELOCITY]
    for j in range(nodes):
        _, friction, frontal = column.rates(lm[:, j], v[:, j])
        contents = column.contents_excess_force(lm[:, j], v[:, j], [depth / 3.0, 2.0 * depth / 3.0])
        np.testing.assert_allclose(table[:, j, L.MUD_FRICTION], friction, rtol=1e-11)
        np.testing.assert_allclose(table[:, j, L.MUD_FRONTAL], frontal, rtol=1e-11)
        np.testing.assert_allclose(
            table[:, j, L.MUD_CONTENTS_1], contents[0], rtol=1e-10, atol=1e-9
        )
        np.testing.assert_allclose(
            table[:, j, L.MUD_CONTENTS_2], contents[1], rtol=1e-10, atol=1e-9
        )
    # the states against the reference's column, which locates the laminar/turbulent jumps
    # (and the sliding on them) exactly: measured 1.2e-4 and 5.6e-4 m/s at most
    for i, (water_depth, density) in enumerate(((1500.0, 1400.0), (3000.0, 1800.0))):
        ref = rm.reference_solve(
            P.replace(mud_density=density),
            water_depth=water_depth,
            duration=2.0,
            compute_discharge_time=False,
        )["solution"]
        states = ref(np.arange(nodes) * tables.MUD_STEP)
        np.testing.assert_allclose(lm[i], states[6], rtol=1e-7)
        np.testing.assert_allclose(v[i], states[7], rtol=0, atol=1e-3)
    # the discharge time is the column's (1104.629 s for the base column, model-spec §5)
    base = MudColumn.build(3000.0, P.riser_inner_diameter, P)
    one = np.empty(1)
    tables.mud_tables(*tables.mud_table_inputs(base), 3, np.empty((1, 3, L.N_MUD)), one)
    assert one[0] == pytest.approx(1104.629164, abs=0.01)


def test_mud_table_reads_back_smoothly_between_nodes():
    table = np.zeros((1, 100, L.N_MUD))
    t = np.arange(100) * tables.MUD_STEP
    table[0, :, L.MUD_FRICTION] = np.sin(t)
    between = np.linspace(0.1, 2.0, 40)
    values = np.array([tables.mud_at(table, 0, np.nan, x, L.MUD_FRICTION) for x in between])
    np.testing.assert_allclose(values[:, 0], np.sin(between), atol=3e-7)  # O(h³) cubic
    np.testing.assert_allclose(values[:, 1], np.cos(between), atol=5e-4)
    forces = np.array([tables.mud_forces(table, 0, np.nan, x) for x in between])
    np.testing.assert_allclose(forces[:, 0], values[:, 0], rtol=0, atol=1e-15)
    # nothing before the release, nothing after the discharge
    assert tables.mud_at(table, 0, 1.0, 1.5, L.MUD_FRICTION) == (0.0, 0.0)
    assert tables.mud_at(table, 0, np.nan, -0.1, L.MUD_FRICTION) == (0.0, 0.0)


def test_heave_table_mirrors_the_sum_of_components():
    # seastate-spec Eq. 3.8: the quintic Hermite table against the sum at arbitrary times
    components = heave_components(
        wave_seed=np.array([3, 11]),
        significant_wave_height=np.array([4.0, 6.0]),
        peak_period=np.array([6.0, 12.0]),
        peak_enhancement=np.array([3.3, 1.0]),
    )
    heave = IrregularHeave(components, np.array([120.0, 35.0]))
    nodes = 902
    table = np.empty((2, nodes, L.N_HEAVE))
    tables.heave_tables(heave.frequency, heave.amplitude, heave.phase, 0.0, nodes, table)
    for t in (0.0, 0.013, 7.77, 45.25, 89.99):
        for i in range(2):
            w, c, psi = heave.frequency[i], heave.amplitude[i], heave.phase[i]
            exact = (
                np.sum(c * np.sin(w * t + psi)),
                np.sum(c * w * np.cos(w * t + psi)),
                -np.sum(c * w * w * np.sin(w * t + psi)),
            )
            x, dx, ddx, _ = tables.heave_at(table, i, 0.0, t)
            scale = np.sum(c)
            assert abs(x - exact[0]) < 1e-7 * scale
            assert abs(dx - exact[1]) < 1e-6 * scale
            assert abs(ddx - exact[2]) < 1e-4 * scale


def test_regular_heave_rotation_is_the_sine():
    # the stages' angle addition with Taylor sin/cos of ω·dt against libm sin and cos
    p = _row(HEAVE_ROW=0.0, HEAVE_TABLE=0.0)
    components = np.array([[[4.42, math.pi / 10, 0.7], [1.3, 0.9, -2.0]]])
    heave = (np.zeros((1, 2, 3)), 0.0, components, np.empty((2, 2)))
    physics.heave_phases(3.1, p, heave)
    for dt in (0.0, 0.01, 0.25, 1.9):
        rotated = physics.heave_after(3.1, dt, p, heave)
        exact = physics.heave_state(3.1 + dt, p, heave)
        np.testing.assert_allclose(rotated, exact, rtol=1e-13, atol=1e-13)


def test_hermite_location_of_extremes_and_crossings():
    # a cubic is its own Hermite interpolant: extremes and roots exact to round-off
    def cubic(s):
        return (s - 0.2) * (s - 0.55) * (s - 1.3)

    def slope(s):
        return 3 * s * s - 2 * 2.05 * s + (0.2 * 0.55 + 0.2 * 1.3 + 0.55 * 1.3)

    h = 2.0  # the step [s]; the rates at its ends are d/dt = (d/ds)/h
    y0, m0, y1, m1 = cubic(0.0), slope(0.0) / h, cubic(1.0), slope(1.0) / h
    value, s = hermite.hermite_extreme(y0, m0, y1, m1, h, 0.0, 1.0, 1.0)
    root = (2 * 2.05 - math.sqrt(4 * 2.05**2 - 12 * (0.2 * 0.55 + 0.2 * 1.3 + 0.55 * 1.3))) / 6
    assert s == pytest.approx(root, abs=1e-13) and value == pytest.approx(cubic(root), abs=1e-14)
    crossing = hermite.first_crossing(-y0, -m0, -y1, -m1, h, 0.0, 1.0, True)
    assert crossing == pytest.approx(0.2, abs=1e-13)
    assert hermite.first_crossing(y0 + 5, m0, y1 + 5, m1, h, 0.0, 1.0, True) == -1.0


def test_dense_output_is_seventh_order():
    # one DOP853 step of a free oscillator: the dense output's error falls as h⁸
    errors = []
    for h in (0.8, 0.4, 0.2):
        p = _row(M1=1.0, M2=1.0, M3=1.0, KR=0.0, K_LINEAR=1.0, UNITS=1.0)
        ds = np.zeros(physics.N_D)
        ds[physics.D_FRACTION] = ds[physics.D_UNITS] = 1.0
        ds[physics.D_CLOSURE] = np.nan
        mud, discharge = np.zeros((1, 4, L.N_MUD)), np.array([np.nan])
        heave = (np.zeros((1, 2, 3)), 0.0, np.zeros((1, 1, 3)), np.empty((2, 1)))
        y = np.array([1.0, 0, 0, 0, 0, 0, 0, 0])
        k, ytmp, ynew = np.empty((rk.N_EXTENDED, 8)), np.empty(8), np.empty(8)
        aux = np.empty(physics.N_AX)
        physics.rhs(0.0, y, 0.0, 0.0, 0.0, 0.0, p, ds, mud, discharge, k[0], aux)
        rk.rk_step(0.0, y, h, p, ds, heave, mud, discharge, 1e-8, k, ytmp, ynew, aux)
        r, out = np.empty((rk.N_DENSE, 8)), np.empty(8)
        rk.dense_coefficients(0.0, y, ynew, k, h, p, ds, heave, mud, discharge, ytmp, aux, r)
        rk.dense(r, y, 0.37, out)
        errors.append(abs(out[0] - math.cos(0.37 * h)))
    rates = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(rates > 7.0), (rates, errors)


def test_batch_threads_and_grid_change_no_number():
    samples = {"phase_deg": [0.0, 77.0, 190.0, 300.0], "ars_delay": [0.0, 0.5, 1.0, 2.0]}
    options = dict(formulation="force_balance", anti_recoil=True, duration=12.0)
    batch = recoil_uq.simulate(samples, **options)
    threads = recoil_uq.simulate(samples, threads=2, **options)
    for i in range(4):
        alone = recoil_uq.simulate({k: [v[i]] for k, v in samples.items()}, **options)
        for name in ("max_clearance", "min_clearance", "ars_energy", "time_of_first_fall"):
            assert alone[name].values[0] == batch[name].values[i], name
    for name in batch.data_vars:
        assert np.array_equal(
            batch[name].values, threads[name].values, equal_nan=batch[name].dtype.kind == "f"
        ), name


def test_bad_threads_are_refused():
    with pytest.raises(ValueError, match="threads = 0: allowed: None or an integer >= 1"):
        recoil_uq.simulate({"phase_deg": [0.0]}, threads=0)


def test_the_kernel_is_cached_after_a_warm_up():
    warm_up()
    assert is_compiled()
