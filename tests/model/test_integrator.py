"""Pieces of the time integration checked on their own: the oscillator responses of the
ETDRK4 step (integrator.Propagator), and the extremum search between steps (extrema).

Independent references: scipy quadrature and solve_ivp at tight tolerance, closed forms.
"""

import math

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

import recoil_uq
from recoil_uq.model.extrema import ExtremumTracker
from recoil_uq.model.integrator import Propagator, phi_functions


@pytest.mark.parametrize("x", [1e-7, 0.3, 0.999, 1.0, 1.001, 2.7, 40.0])
def test_phi_functions_against_quadrature(x):
    # φ_j(z) = ∫_0^1 e^{(1−θ)z} θ^{j−1}/(j−1)! dθ, z = i·x; the series/recurrence switch is at 1.
    for j, phi in enumerate(phi_functions(np.array([x])), start=1):

        def part(theta, f):
            return f((1 - theta) * x) * theta ** (j - 1) / math.factorial(j - 1)  # noqa: B023

        real = quad(part, 0, 1, args=(math.cos,), epsabs=1e-14, epsrel=1e-12, limit=200)[0]
        imag = quad(part, 0, 1, args=(math.sin,), epsabs=1e-14, epsrel=1e-12, limit=200)[0]
        assert phi[0].real == pytest.approx(real, rel=1e-11, abs=1e-14)
        assert phi[0].imag == pytest.approx(imag, rel=1e-11, abs=1e-14)


@pytest.mark.parametrize("omega, step", [(0.5, 0.05), (45.0, 0.05), (45.0, 0.3), (3.0, 2.0)])
def test_step_and_dense_weights_solve_quadratic_forcing_exactly(omega, step):
    """q̈ + ω²q = g(s) with g quadratic over the step: the ETDRK4 weights give the exact
    state at the end (step_p/v) and at mid-step (dense_p/v) from g(0), 2·g(h/2), g(h)."""

    def g(s):
        return 2.0 - 3.0 * s / step + 5.0 * (s / step) ** 2

    q0, p0 = 0.3, -1.2
    exact = solve_ivp(
        lambda s, y: [y[1], g(s) - omega**2 * y[0]],
        (0, step),
        [q0, p0],
        method="DOP853",
        rtol=1e-13,
        atol=1e-15,
        dense_output=True,
    )
    w = np.array([omega])
    stages = (g(0.0), 2.0 * g(0.5 * step), g(step))
    full, mid = Propagator(w, step), Propagator(w, 0.5 * step)
    for prop, weights_p, weights_v, at in (
        (full, full.step_p, full.step_v, step),
        (mid, mid.dense_p, mid.dense_v, 0.5 * step),
    ):
        q, p = prop(q0, p0)
        q = q + sum(wp * gs for wp, gs in zip(weights_p, stages))
        p = p + sum(wv * gs for wv, gs in zip(weights_v, stages))
        np.testing.assert_allclose([q[0], p[0]], exact.sol(at), rtol=1e-10, atol=1e-12)


def test_fall_back_minimum_after_a_rise_longer_than_a_buffer_block():
    # y = 1 − cos t + 0.1 t rises until sin t < −0.1 (after t = π); its minimum after that is
    # at sin t = −0.1 near t = 2π. At a 1 ms step the first buffer block (128 steps) is
    # still rising: it must offer no minimum (it used to report y(0) = 0 at t = 0).
    step = 1e-3
    t = np.arange(0.0, 10.0 + step / 2, step)
    tracker = ExtremumTracker(1, step, min_after_first_peak=True)
    for ti in t:
        tracker.add(np.array([1 - math.cos(ti) + 0.1 * ti]), np.array([math.sin(ti) + 0.1]))
    tracker.finish()
    t_min = 2 * math.pi - math.asin(0.1)
    assert tracker.min_time[0] == pytest.approx(t_min, abs=1e-6)
    assert tracker.min_value[0] == pytest.approx(1 - math.cos(t_min) + 0.1 * t_min, abs=1e-12)


def test_positive_fall_back_minimum_does_not_depend_on_the_step():
    # A sample whose LMRP never comes back below the BOP (found in a random set): its
    # fall-back minimum, 0.1335 m at 26.1 s, the same at 2.5 ms as at the default step.
    sample = {
        "phase_deg": [4.2458],
        "water_depth": [2375.98],
        "heave_amplitude": [3.1426],
        "heave_frequency": [1.48474],
        "dat_stiffness_factor": [0.94297],
        "riser_outer_diameter": [0.55248],
        "riser_wall_thickness": [0.024624],
    }
    options = dict(mud_friction_sign=1, frontal_force_sign=1, drag=False)
    coarse = recoil_uq.simulate(sample, **options)
    fine = recoil_uq.simulate(sample, time_step=0.0025, **options)
    assert fine.min_clearance.item() == pytest.approx(0.1335, abs=1e-3)
    assert coarse.min_clearance.item() == pytest.approx(fine.min_clearance.item(), abs=1e-3)
    assert coarse.time_of_min_clearance.item() == pytest.approx(
        fine.time_of_min_clearance.item(), abs=0.02
    )
