"""Sanity checks of the independent reference model (tests/support/reference_model.py).

Reference numbers are the sanity values of ``/work/shared/model-spec.md`` §1-§5 unless a
comment says they are this oracle's own measured values (regression pins).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import reference_model as rm

STIFF_CORNER = dict(
    water_depth=500.0,
    riser_wall_thickness=0.03175,
    riser_outer_diameter=0.5842,
    heave_frequency=math.pi / 2.0,
    heave_amplitude=13.26,
)


@pytest.fixture(scope="module")
def base():
    """Base case: linear DAT, drag, printed friction, both mud signs -1, 30 s (spec §5)."""
    return rm.reference_solve(None)


def test_table1_matches_package_parameters():
    from recoil_uq.model.params import wang_gao_2019 as pkg

    for name, value in vars(rm.TABLE1).items():
        assert getattr(pkg, name) == pytest.approx(value, rel=1e-15), name


def test_base_case_derived_quantities(base):
    assert base["static_elongation"] == pytest.approx(2.4948, abs=1e-4)  # spec §2/§5
    assert base["Kt"] == pytest.approx(449e3, abs=0.5e3)  # spec §3
    assert base["F_DAT0"] == pytest.approx(6.81e6, abs=0.005e6)  # spec §3
    np.testing.assert_allclose(base["natural_periods"], [9.54, 1.45, 0.79], atol=0.005)  # §5
    assert base["discharge_time"] == pytest.approx(1104.6, abs=0.05)  # spec §4/§5


def test_base_case_max_clearance(base):
    assert base["status"] == "ok"
    assert base["max_clearance"] == pytest.approx(6.905, abs=1e-3)  # spec §5
    assert base["time_of_max_clearance"] == pytest.approx(6.51, abs=0.01)  # spec §5


def test_base_case_min_clearance_time(base):
    assert base["time_of_min_clearance"] == pytest.approx(14.56, abs=0.01)  # spec §5


@pytest.mark.xfail(
    strict=True,
    reason="at omega = pi/10 the oracle gives -5.86297 m, spec §5 "
    "says -5.858 m; the spec value matches omega = 0.314 rad/s (test below)",
)
def test_base_case_min_clearance_vs_spec(base):
    assert base["min_clearance"] == pytest.approx(-5.858, abs=1e-3)  # spec §5


def test_spec_sanity_values_correspond_to_omega_0_314():
    # Diagnostic, not a model choice: the spec §5 sanity values (6.905 m, -5.858 m) are
    # reproduced to < 0.3 mm when the heave frequency is 0.314 rad/s (pi/10 rounded, i.e.
    # 3.14/10) instead of pi/10 = 0.3141593 rad/s (spec §1, params.py). At pi/10 the minimum
    # is 5 mm lower (see the xfail above). The oracle keeps pi/10.
    r = rm.reference_solve(None, heave_frequency=0.314, compute_discharge_time=False)
    assert r["max_clearance"] == pytest.approx(6.905, abs=5e-4)
    assert r["min_clearance"] == pytest.approx(-5.858, abs=5e-4)
    assert r["time_of_max_clearance"] == pytest.approx(6.51, abs=0.005)
    assert r["time_of_min_clearance"] == pytest.approx(14.56, abs=0.005)


def test_base_case_regression_pins(base):
    # This oracle's own values (rtol 1e-9; they move < 1e-6 m / 1e-8 s at rtol 1e-11).
    assert base["max_clearance"] == pytest.approx(6.9058736, abs=1e-6)
    assert base["min_clearance"] == pytest.approx(-5.8629693, abs=1e-6)
    assert base["time_of_min_clearance"] == pytest.approx(14.5584985, abs=1e-6)
    assert base["final_clearance"] == pytest.approx(0.775718, abs=1e-5)
    assert base["discharge_time"] == pytest.approx(1104.629164, abs=1e-5)


@pytest.mark.parametrize("case", [{}, STIFF_CORNER], ids=["base", "stiff_corner"])
def test_converged_in_tolerance(case):
    a = rm.reference_solve(None, rtol=1e-9, atol=1e-11, compute_discharge_time=False, **case)
    b = rm.reference_solve(None, rtol=1e-11, atol=1e-13, compute_discharge_time=False, **case)
    for key in (
        "max_clearance",
        "min_clearance",
        "final_clearance",
        "max_piston_displacement",
        "max_lmrp_velocity",
    ):
        assert a[key] == pytest.approx(b[key], abs=1e-6), key
    for key in ("time_of_max_clearance", "time_of_min_clearance"):
        assert a[key] == pytest.approx(b[key], abs=1e-6), key
    t = np.linspace(0.0, 30.0, 601)
    np.testing.assert_allclose(a["solution"](t)[2], b["solution"](t)[2], atol=1e-6)


def _resonant_frequency():
    return (
        2.0
        * math.pi
        / rm.reference_solve(
            None, duration=0.1, compute_discharge_time=False, mud_friction_sign=0.0
        )["natural_periods"][0]
    )


@pytest.mark.parametrize(
    "case",
    [
        {},
        dict(STIFF_CORNER, phase_deg=137.0),
        dict(phase_deg=60.0, dat_stiffness_factor=4.0, water_depth=1200.0),
        "resonant",  # heave at the first natural frequency: the t*sin term of the modal solution
    ],
    ids=["base", "stiff_corner", "4K_1200m", "resonant"],
)
def test_modal_exact_matches_integration(case):
    if case == "resonant":
        case = dict(phase_deg=250.0, heave_frequency=_resonant_frequency())
    r = rm.reference_solve(
        None,
        drag=False,
        mud_friction_sign=0.0,
        frontal_force_sign=0.0,
        rtol=1e-11,
        atol=1e-13,
        compute_discharge_time=False,
        **case,
    )
    t = np.linspace(0.0, 30.0, 1501)
    exact = rm.modal_exact_linear(None, t=t, **case)
    np.testing.assert_allclose(r["static_elongation"] + r["solution"](t)[2], exact, atol=1e-6)
    fine = rm.modal_exact_linear(None, t=np.linspace(0.0, 30.0, 300001), **case)
    assert r["max_clearance"] == pytest.approx(fine.max(), abs=1e-6)  # event-located extremes
    assert r["min_clearance"] == pytest.approx(fine.min(), abs=1e-6)


def test_modal_stable_form_equals_textbook_form_off_resonance():
    t = np.linspace(0.0, 30.0, 301)
    s = rm._build_sample(
        None,
        phase_deg=30.0,
        water_depth=None,
        heave_amplitude=None,
        heave_frequency=None,
        dat_stiffness_factor=1.0,
        riser_outer_diameter=None,
        riser_wall_thickness=None,
        mud_friction="printed",
    )
    import scipy.linalg

    K, M = rm._stiffness_mass(s, s.Kt)
    lam, phi = scipy.linalg.eigh(K, M)
    W, om, ph, tt = np.sqrt(lam), s.omega, s.phase, t[:, None]
    q0 = phi.T @ M @ np.array([0.0, -s.dL / 2.0, -s.dL])
    p = phi[0] * s.Kt * s.A
    q = q0 * np.cos(W * tt) + p / (W**2 - om**2) * (
        np.sin(om * tt + ph) - np.sin(ph) * np.cos(W * tt) - om / W * np.cos(ph) * np.sin(W * tt)
    )
    np.testing.assert_allclose(
        rm.modal_exact_linear(None, t=t, phase_deg=30.0), s.dL + q @ phi[2], atol=1e-12
    )


def test_nonlinear_dat_flags_emptied_gas_volume():
    # x0(0) = -13.26 m puts xp(0) = 13.26 m beyond Vli/Ap = 9.14 m: rear-end volume < 0 (spec §3)
    r = rm.reference_solve(None, dat_model="nonlinear", heave_amplitude=13.26, phase_deg=270.0)
    assert r["status"].startswith("gas volume emptied (rear end)")
    assert math.isnan(r["max_clearance"])
    assert r["discharge_time"] == pytest.approx(1104.629164, abs=1e-5)  # still computed (§4)
    ok = rm.reference_solve(None, dat_model="nonlinear", compute_discharge_time=False)
    assert ok["status"] == "ok" and ok["min_rear_end_volume"] > 0.0
    # small-amplitude limit: natural periods from k * K_DAT(0)
    assert (
        ok["natural_periods"][0]
        > rm.reference_solve(None, duration=0.1, compute_discharge_time=False)["natural_periods"][0]
    )


def test_mud_sliding_mode_discharge():
    # Dro 0.4826 m, wall 31.75 mm, 3000 m: the column slides on the mud/pipe Re = 2300 switch
    # (Filippov). This oracle's value, checked against a brute-force chattering integration
    # (3.8e6 RHS calls) that agrees to 1e-7 s.
    s = rm._build_sample(
        None,
        phase_deg=0.0,
        water_depth=3000.0,
        heave_amplitude=None,
        heave_frequency=None,
        dat_stiffness_factor=1.0,
        riser_outer_diameter=0.4826,
        riser_wall_thickness=0.03175,
        mud_friction="printed",
    )
    t_dis, pieces = rm._discharge(s, 1e-9, 1e-11)
    assert any(mode[0] == "slide" for *_, mode in pieces)
    assert t_dis == pytest.approx(1253.90224, abs=1e-4)


def test_signs_and_options_are_applied():
    kw = dict(duration=10.0, compute_discharge_time=False)
    off = rm.reference_solve(None, mud_friction_sign=0.0, frontal_force_sign=0.0, **kw)
    down = rm.reference_solve(None, **kw)
    up = rm.reference_solve(None, mud_friction_sign=1.0, frontal_force_sign=1.0, **kw)
    assert down["max_clearance"] < off["max_clearance"] < up["max_clearance"]
    darcy = rm.reference_solve(None, mud_friction="darcy", duration=1.0)
    assert darcy["discharge_time"] < 1104.6  # half the annulus friction drains faster
    with pytest.raises(ValueError):
        rm.reference_solve(None, dat_model="bogus", **kw)
