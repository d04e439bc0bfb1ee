"""Riser masses, stiffness, static stretch (Eq. 6, App. C; model-spec §2) and natural periods."""

import math

import numpy as np
import pytest
import scipy.linalg

import recoil_uq
from recoil_uq.model.params import wang_gao_2019 as P
from recoil_uq.model.physics.riser import mass_matrix, riser_properties, stiffness_matrix
from recoil_uq.model.physics.tensioner import linear_dat_stiffness


def hand_computation():
    """model-spec §2 for the base case, step by step in plain floats."""
    steel_area = math.pi / 4 * (0.5334**2 - 0.4826**2)
    ea = 2.1e11 * steel_area
    line_mass = (7850 - 1025) * steel_area * 3000 + 9.38 * 2024.2
    w = line_mass * 9.81 / 3000
    f0 = 1.35 * w * 3000
    elongation = (f0 * 3000 - w * 3000**2 / 2) / ea
    gamma = 0.35
    ke = (gamma**2 + gamma + 1 / 3) / (gamma**2 + gamma + 1 / 4) * ea / 3000
    masses = [line_mass / 3 + 38842, line_mass / 3, line_mass / 3 + 103255]
    return dict(
        steel_area=steel_area,
        ea=ea,
        line_mass=line_mass,
        w=w,
        f0=f0,
        elongation=elongation,
        ke=ke,
        kr=2 * ke,
        masses=masses,
    )


def test_properties_against_hand_computation():
    hand = hand_computation()
    r = riser_properties(3000.0, 0.5334, 0.4826, P)
    assert r.steel_area == pytest.approx(hand["steel_area"], rel=1e-14)
    assert r.axial_rigidity == pytest.approx(hand["ea"], rel=1e-14)
    assert r.line_mass == pytest.approx(hand["line_mass"], rel=1e-14)
    assert r.top_tension == pytest.approx(hand["f0"], rel=1e-14)
    assert r.static_elongation == pytest.approx(hand["elongation"], rel=1e-14)
    assert r.equivalent_stiffness == pytest.approx(hand["ke"], rel=1e-14)
    assert r.spring_stiffness == pytest.approx(hand["kr"], rel=1e-14)
    np.testing.assert_allclose(r.block_masses, hand["masses"], rtol=1e-14)
    assert r.static_elongation == pytest.approx(2.4948, abs=1e-4)  # model-spec §2: ≈ 2.495 m


def test_properties_broadcast_over_samples():
    depth = np.array([500.0, 1750.0, 3000.0])
    r = riser_properties(depth, 0.5334, 0.4826, P)
    one = [riser_properties(d, 0.5334, 0.4826, P) for d in depth]
    np.testing.assert_allclose(r.static_elongation, [o.static_elongation for o in one], rtol=1e-15)
    assert r.block_masses.shape == (3, 3)


def test_natural_periods_against_scipy_eigh():
    r = riser_properties(3000.0, 0.5334, 0.4826, P)
    k = stiffness_matrix(linear_dat_stiffness(P), r.spring_stiffness)
    m = mass_matrix(r.block_masses[:, None])[0]
    omega_squared = scipy.linalg.eigh(k, m, eigvals_only=True)
    periods = 2 * np.pi / np.sqrt(omega_squared)
    # model-spec §5: ≈ 9.54, 1.45, 0.79 s for the base case.
    np.testing.assert_allclose(periods, [9.54, 1.45, 0.79], atol=0.006)
    ds = recoil_uq.simulate({"phase_deg": [0.0]})
    np.testing.assert_allclose(ds.natural_period.values[0], periods, rtol=1e-12)


def test_stiffness_matrix_is_the_spring_chain():
    # Displacing block 3 alone stretches only the lower riser spring.
    k = stiffness_matrix(2.0, 5.0)
    np.testing.assert_array_equal(k @ np.array([0.0, 0.0, 1.0]), [0.0, -5.0, 5.0])
    np.testing.assert_array_equal(k @ np.array([1.0, 1.0, 1.0]), [2.0, 0.0, 0.0])  # rigid: only Kt
