"""Whole-fluid-column mud discharge (Eq. 1, App. A of Wang & Gao 2019; model-spec §4)."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import recoil_uq
from recoil_uq.model.params import wang_gao_2019 as P
from recoil_uq.model.physics.mud import (
    LAMINAR_LIMIT,
    MudColumn,
    darcy_friction_factor,
    haaland_friction_factor,
)


def colebrook(reynolds, roughness):
    """Colebrook-White, solved exactly: the implicit law Haaland approximates."""
    g = lambda x: x + 2.0 * math.log10(roughness / 3.7 + 2.51 * x / reynolds)  # x = 1/√f  # noqa: E731
    return 1.0 / brentq(g, 0.1, 100.0) ** 2


def test_haaland_closed_form_at_a_point():
    inv_sqrt = -1.8 * math.log10(6.9 / 1e5 + (1e-4 / 3.7) ** 1.11)
    assert haaland_friction_factor(1e5, 1e-4) == pytest.approx(inv_sqrt**-2, rel=1e-14)


@pytest.mark.parametrize("reynolds", [4e3, 3e4, 2e5, 1e7])
@pytest.mark.parametrize("roughness", [9.37e-5, 3.84e-4])
def test_haaland_is_within_two_percent_of_colebrook(reynolds, roughness):
    # Haaland (1983) states ±1.5 % against Colebrook-White for 4e3 <= Re <= 1e8.
    assert haaland_friction_factor(reynolds, roughness) == pytest.approx(
        colebrook(reynolds, roughness), rel=0.02
    )


def test_friction_factor_is_laminar_below_2300_and_jumps():
    assert darcy_friction_factor(1000.0, 1e-4) == pytest.approx(0.064, rel=1e-14)
    below = darcy_friction_factor(np.nextafter(LAMINAR_LIMIT, 0), 1e-4)
    at = darcy_friction_factor(LAMINAR_LIMIT, 1e-4)
    assert below == pytest.approx(64 / 2300, rel=1e-12)
    assert at == pytest.approx(haaland_friction_factor(2300.0, 1e-4), rel=1e-14)
    assert at > 1.5 * below  # a hard jump, as the spec prescribes


def test_wall_forces_against_hand_computation():
    column = MudColumn.build(3000.0, 0.4826, P)
    lm, v = np.array([1800.0]), np.array([2.0])
    wall, frontal = column.forces(lm, v)
    dh = 0.4826 - 0.127
    annulus = math.pi / 4 * (0.4826**2 - 0.127**2)
    re_mud = 2.0 * dh / 1e-4
    f_mud = haaland_friction_factor(re_mud, 9.37e-5)
    # fr2 = Aa·Δp, printed Δp = ρ·v²·f·L/Dh over the mud length.
    assert wall[0, 1, 0] == pytest.approx(annulus * 1400 * 4.0 * f_mud * 1800 / dh, rel=1e-12)
    re_pipe_water = 2.0 * 0.10862 / 1.15e-6
    f_pipe = haaland_friction_factor(re_pipe_water, 3.84e-4)
    bore = math.pi / 4 * 0.10862**2
    assert wall[2, 0, 0] == pytest.approx(
        bore * 1025 * 4.0 * f_pipe * 1200 / (2 * 0.10862), rel=1e-12
    )
    assert frontal[0] == pytest.approx(0.5 * 1400 * (annulus + bore) * 4.0, rel=1e-12)
    darcy_wall, _ = MudColumn.build(3000.0, 0.4826, P, friction="darcy").forces(lm, v)
    np.testing.assert_allclose(darcy_wall[:2], wall[:2] / 2, rtol=1e-13)  # annulus halves
    np.testing.assert_allclose(darcy_wall[2], wall[2], rtol=1e-13)  # bore unchanged


def test_column_starts_with_the_buoyancy_drive():
    column = MudColumn.build(3000.0, 0.4826, P)
    acceleration, friction, frontal = column.rates(np.array([3000.0]), np.array([0.0]))
    # At rest no friction: dv/dt = (ρm − ρw)·g / ρm = 375·9.81/1400 m/s².
    assert acceleration[0] == pytest.approx(375 * 9.81 / 1400, rel=1e-13)
    assert friction[0] == 0.0 and frontal[0] == 0.0


def discharge_time_solve_ivp(depth, inner_diameter, friction="printed"):
    """The same column ODE (our `rates`) through DOP853 at rtol 1e-11, event Lm = 0."""
    column = MudColumn.build(np.array([depth]), np.array([inner_diameter]), P, friction)

    def rhs(t, y):
        acceleration, _, _ = column.rates(np.array([y[0]]), np.array([y[1]]))
        return [-y[1], acceleration[0]]

    empty = lambda t, y: y[0]  # noqa: E731
    empty.terminal, empty.direction = True, -1
    sol = solve_ivp(
        rhs, (0, 1e4), [depth, 0.0], method="DOP853", rtol=1e-11, atol=1e-9, events=empty
    )
    return sol.t_events[0][0]


@pytest.mark.parametrize(
    "depth, inner, friction",
    [(3000.0, 0.4826, "printed"), (500.0, 0.4826, "printed"), (1700.0, 0.4191, "darcy")],
)
def test_discharge_time_against_solve_ivp(depth, inner, friction):
    expected = discharge_time_solve_ivp(depth, inner, friction)
    wall = (0.5334 - inner) / 2
    ds = recoil_uq.simulate(
        {"water_depth": [depth], "riser_wall_thickness": [wall]},
        mud_friction=friction,
        duration=5.0,
    )
    # Tail step 1 s with RK4: agreement to 0.02 s over 10² to 10³ s.
    assert float(ds.discharge_time[0]) == pytest.approx(expected, abs=0.02)


def test_discharge_time_of_the_base_case():
    # model-spec §4: ≈ 1.1e3 s for the consistent reading (Table 2 of the paper says 157.5 s).
    ds = recoil_uq.simulate({"phase_deg": [0.0]})
    assert float(ds.discharge_time[0]) == pytest.approx(1104.6, abs=0.1)


def test_discharge_time_does_not_depend_on_force_signs():
    runs = [
        recoil_uq.simulate(
            {"phase_deg": [0.0]}, duration=2.0, mud_friction_sign=s, frontal_force_sign=s
        ).discharge_time.item()
        for s in (-1, 0, 1)
    ]
    assert runs[0] == runs[1] == runs[2]
