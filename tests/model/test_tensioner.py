"""DAT force and stiffness (Eqs. 3-4, App. B of Wang & Gao 2019; model-spec §3)."""

import numpy as np
import pytest

from recoil_uq.model.params import wang_gao_2019 as P
from recoil_uq.model.physics.tensioner import (
    dat_force,
    dat_stiffness,
    gas_volumes,
    linear_dat_stiffness,
)


def test_force_at_rest_is_the_pressure_difference():
    # Closed form at xp = 0: N·(phi·Ar − pli·Ap) = 3·(11.2e6·0.2048 − 1e5·0.2463) N.
    expected = 3 * (11.2e6 * 0.2048 - 1.0e5 * 0.2463)
    assert dat_force(0.0, P) == pytest.approx(expected, rel=1e-14)
    assert expected == pytest.approx(6.81e6, rel=1e-3)  # model-spec §3: ≈ 6.81 MN


@pytest.mark.parametrize("xp", [-4.42, -1.3, 2.0, 4.42])
def test_force_closed_form_at_chosen_points(xp):
    # Eq. (3) evaluated term by term with plain Python floats.
    rod = 11.2e6 * (6.0 / (6.0 + 0.2048 * xp)) ** 1.3 * 0.2048
    rear = 1.0e5 * (2.25 / (2.25 - 0.2463 * xp)) ** 1.3 * 0.2463
    assert dat_force(xp, P) == pytest.approx(3 * (rod - rear), rel=1e-13)


def test_stiffness_is_minus_the_force_derivative():
    xp = np.linspace(-8.0, 8.0, 33)
    step = 1e-4
    finite_difference = -(dat_force(xp + step, P) - dat_force(xp - step, P)) / (2 * step)
    np.testing.assert_allclose(dat_stiffness(xp, P), finite_difference, rtol=1e-7)


def test_stiffness_closed_form_at_rest():
    # Eq. (4) at xp = 0: N·n·(phi·Ar²/Vhi + pli·Ap²/Vli).
    expected = 3 * 1.3 * (11.2e6 * 0.2048**2 / 6.0 + 1.0e5 * 0.2463**2 / 2.25)
    assert dat_stiffness(0.0, P) == pytest.approx(expected, rel=1e-14)


def test_shapes_of_figs_5_and_6():
    xp = np.linspace(-4.42, 4.42, 201)
    force, stiffness = dat_force(xp, P), dat_stiffness(xp, P)
    # Fig. 5: the force falls as the piston extends, so it is largest at negative xp.
    assert np.all(np.diff(force) < 0)
    assert np.argmax(force) == 0
    # Fig. 6: the stiffness falls, then rises (one interior minimum).
    turning = int(np.argmin(stiffness))
    assert 0 < turning < xp.size - 1
    assert np.all(np.diff(stiffness[: turning + 1]) < 0) and np.all(
        np.diff(stiffness[turning:]) > 0
    )


def test_linear_stiffness_is_the_maximum_over_the_piston_range():
    kt = linear_dat_stiffness(P)
    dense = dat_stiffness(np.linspace(-4.42, 4.42, 20001), P)
    assert kt == pytest.approx(dense.max(), rel=1e-12)
    assert kt == pytest.approx(dat_stiffness(-4.42, P), rel=1e-14)  # at xp = −Sp
    assert kt == pytest.approx(449e3, rel=2e-3)  # model-spec §3: ≈ 449 kN/m


def test_stroke_out_gives_nan_not_a_number():
    rod, rear = gas_volumes(np.array([-6.0 / 0.2048, 2.25 / 0.2463]), P)
    np.testing.assert_allclose([rod[0], rear[1]], [0.0, 0.0], atol=1e-12)
    beyond = np.array([-30.0, 9.2, 0.0])
    assert np.isnan(dat_force(beyond, P)[:2]).all() and np.isfinite(dat_force(beyond, P)[2])
    assert np.isnan(dat_stiffness(beyond, P)[:2]).all()


def test_linear_stiffness_refuses_a_range_that_strokes_out():
    with pytest.raises(ValueError, match="stiffness_piston_range"):
        linear_dat_stiffness(P.replace(stiffness_piston_range=10.0))
