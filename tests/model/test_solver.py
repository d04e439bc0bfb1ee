"""The batched solver: balances, convergence order, batch independence, bad input.

Comparisons with the independent solve_ivp reference and the exact modal solution are in
``test_solver_reference.py``.
"""

import numpy as np
import pytest
import reference_model as rm

import recoil_uq
from recoil_uq.model.params import ParameterError
from recoil_uq.model.params import wang_gao_2019 as P
from recoil_uq.model.physics.riser import riser_properties, stiffness_matrix
from recoil_uq.model.physics.tensioner import linear_dat_stiffness

NO_MUD = dict(mud_friction_sign=0, frontal_force_sign=0)


def mechanical_energy(ds, sample=0):
    """½·u̇ᵀMu̇ + ½·uᵀKu of the spring chain (heave held at zero) [J]."""
    r = riser_properties(
        float(ds.water_depth[sample]),
        float(ds.riser_outer_diameter[sample]),
        float(ds.riser_outer_diameter[sample] - 2 * ds.riser_wall_thickness[sample]),
        P,
    )
    k = stiffness_matrix(
        linear_dat_stiffness(P) * float(ds.dat_stiffness_factor[sample]), r.spring_stiffness
    )
    u = ds.block_displacement.values[sample]  # (block, time)
    v = ds.block_velocity.values[sample]
    kinetic = 0.5 * np.einsum("i,it->t", r.block_masses, v * v)
    potential = 0.5 * np.einsum("it,ij,jt->t", u, k, u)
    return kinetic + potential, r


@pytest.mark.parametrize("tolerance, drift", [(3e-6, 2e-5), (1e-9, 1e-8), (1e-11, 1e-10)])
def test_energy_is_conserved_without_heave_drag_and_mud(tolerance, drift):
    # The step control's error, proportional to its tolerance (measured 6.8e-6, 3.0e-9 and
    # 2.7e-11 of the initial energy).
    ds = recoil_uq.simulate(
        {"heave_amplitude": [0.0], "water_depth": [1200.0]},
        drag=False,
        keep_time_series=True,
        tolerance=tolerance,
        **NO_MUD,
    )
    energy, _ = mechanical_energy(ds)
    assert np.ptp(energy) / energy[0] < drift


def test_energy_lost_equals_the_work_of_drag():
    ds = recoil_uq.simulate(
        {"heave_amplitude": [0.0]}, drag=True, keep_time_series=True, time_step=0.005, **NO_MUD
    )
    energy, _ = mechanical_energy(ds)
    v = ds.block_velocity.values[0]
    c = 0.5 * np.pi * 1025 * 0.5334 * 0.015 * 3000 / 3  # Eq. (8), per block
    power = c * np.sum(np.abs(v) ** 3, axis=0)  # drag power, W
    dissipated = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * 0.005)])
    lost = energy[0] - energy
    assert lost[-1] > 0.5 * energy[0]  # drag matters here
    # Trapezoid rule on a 5 ms grid: agreement to 1e-4 of the initial energy.
    np.testing.assert_allclose(lost, dissipated, atol=1e-4 * energy[0])


@pytest.mark.parametrize(
    "options",
    [dict(drag=False, **NO_MUD), dict(drag=True, **NO_MUD)],
    ids=["heave", "heave and drag"],
)
def test_the_error_falls_with_the_tolerance(options):
    # The per-sample step control keeps the global error about proportional to its tolerance:
    # over 1e-5 .. 1e-9 the least-squares slope of log10(error) against log10(tolerance) is
    # about one (measured errors 2.0e-5, 2.7e-6, 3.9e-8, 1.4e-8, 2.4e-9 without drag; 2.2e-5,
    # 4.6e-6, 3.1e-7, 5.7e-8, 5.1e-9 with it), against a solution at 1e-12.
    samples = {"phase_deg": [40.0], "heave_frequency": [np.pi / 4], "water_depth": [2200.0]}
    tolerances = np.array([1e-5, 1e-6, 1e-7, 1e-8, 1e-9])
    finals = [
        recoil_uq.simulate(samples, tolerance=tol, **options).final_clearance.item()
        for tol in tolerances
    ]
    exact = recoil_uq.simulate(samples, tolerance=1e-12, **options).final_clearance.item()
    errors = np.abs(np.array(finals) - exact)
    slope = np.polyfit(np.log10(tolerances), np.log10(errors), 1)[0]
    assert 0.7 < slope < 1.4, (slope, errors)
    assert errors[0] < 1e-4 and errors[-1] < 1e-7, errors


def test_mud_forcing_error_is_far_below_a_millimetre():
    # The mud forcing is tabulated on a 25 ms grid (MUD_STEP) and read between its nodes by
    # a cubic that smears the jump of the wall friction at the laminar/turbulent switch; against the
    # reference, which locates the jump exactly, the clearance stays within 0.5 mm (measured
    # 0.31 and 0.37 mm, linear in the grid step; 2e-6 m with the mud forces off).
    ds = recoil_uq.simulate({"phase_deg": [0.0, 120.0]})
    for i, phase in enumerate((0.0, 120.0)):
        ref = rm.reference_solve(None, phase_deg=phase, compute_discharge_time=False)
        for name in ("max_clearance", "min_clearance", "final_clearance"):
            assert float(ds[name][i]) == pytest.approx(ref[name], abs=5e-4), (name, phase)


#: The seven factors of model-spec §7.
PAPER_FACTORS = (
    "phase_deg",
    "water_depth",
    "heave_amplitude",
    "heave_frequency",
    "dat_stiffness_factor",
    "riser_outer_diameter",
    "riser_wall_thickness",
)


def random_samples(n, seed):
    rng = np.random.default_rng(seed)
    return {
        name: rng.uniform(recoil_uq.FACTORS[name].low, recoil_uq.FACTORS[name].high, n)
        for name in PAPER_FACTORS
    }


@pytest.mark.parametrize("options", [{}, dict(dat_model="nonlinear", mud_friction="darcy")])
def test_batch_equals_each_sample_alone(options):
    samples = random_samples(7, seed=3)
    samples["heave_amplitude"] = np.minimum(samples["heave_amplitude"], 6.0)
    batch = recoil_uq.simulate(samples, **options)
    for i in range(7):
        alone = recoil_uq.simulate({k: v[i : i + 1] for k, v in samples.items()}, **options)
        for name in (
            "max_clearance",
            "time_of_min_clearance",
            "discharge_time",
            "max_lmrp_velocity",
        ):
            np.testing.assert_equal(alone[name].item(), batch[name][i].item())  # bitwise
        assert alone.status.item() == batch.status[i].item()


def test_missing_factors_take_the_base_case_and_coordinates_are_kept():
    ds = recoil_uq.simulate({"phase_deg": [90.0]})
    assert ds.water_depth.item() == 3000.0 and ds.riser_wall_thickness.item() == pytest.approx(
        0.0254
    )
    assert ds.phase_deg.attrs["units"] == "deg"
    for name in (
        "max_clearance",
        "time_of_max_clearance",
        "min_clearance",
        "time_of_min_clearance",
        "final_clearance",
        "static_elongation",
        "discharge_time",
        "max_piston_displacement",
        "max_lmrp_velocity",
        "collision",
        "status",
    ):
        assert "long_name" in ds[name].attrs, name
        if name != "status":
            assert "units" in ds[name].attrs, name


def test_a_dataframe_works_like_a_mapping():
    import pandas as pd

    frame = pd.DataFrame({"phase_deg": [0.0, 60.0], "heave_amplitude": [2.21, 8.84]})
    a = recoil_uq.simulate(frame)
    b = recoil_uq.simulate(frame.to_dict("list"))
    assert a.identical(b)


def test_collision_flag_follows_the_margin():
    ds = recoil_uq.simulate({"phase_deg": [0.0]}, collision_margin=-6.0)
    assert ds.min_clearance.item() > -6.0 and not ds.collision.item()
    assert recoil_uq.simulate({"phase_deg": [0.0]}).collision.item()  # min ≈ −5.86 m < 0


def test_stroke_out_is_an_outcome_per_sample_and_spares_the_batch():
    # Phase 270°: xp(0) = −A·sin φ = 13.26 m, beyond the rear-end limit 0.9·Vli/Ap = 8.222 m
    # of model-spec-engineering E4.4: a stroke-out at t = 0, status "ok" (it used to be a
    # "gas volume emptied" failure); the tangent continuation keeps every metric finite.
    samples = {
        "heave_amplitude": [13.26, 4.42],
        "dat_stiffness_factor": [0.5, 1.0],
        "phase_deg": [270.0, 0.0],
    }
    ds = recoil_uq.simulate(samples, dat_model="nonlinear")
    assert ds.status[0].item() == "ok" and ds.stroke_out[0].item()
    assert ds.time_of_stroke_out[0].item() == 0.0
    assert ds.initial_piston_displacement[0].item() == pytest.approx(13.26, abs=1e-12)
    assert np.isfinite(ds.max_clearance[0])
    alone = recoil_uq.simulate({k: v[1:] for k, v in samples.items()}, dat_model="nonlinear")
    assert ds.status[1].item() == "ok" and not ds.stroke_out[1].item()
    assert ds.max_clearance[1].item() == alone.max_clearance.item()


def test_physically_impossible_samples_are_flagged_not_raised():
    ds = recoil_uq.simulate(
        {"riser_wall_thickness": [0.0, 0.0254, 0.21], "water_depth": [3000, 1000, 3000]}
    )
    assert ds.status[0].item() == "invalid input: riser_wall_thickness must be > 0 m"
    assert "drill pipe" in ds.status[2].item()
    assert ds.status[1].item() == "ok" and np.isfinite(ds.max_clearance[1])
    assert np.isnan(ds.max_clearance[[0, 2]]).all()


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(samples={"phase": [0.0]}), r"unknown factor\(s\) \['phase'\]"),
        (
            dict(samples={"water_depth": [np.nan]}),
            r"'water_depth': non-finite value nan at sample 0; allowed range \[500, 3000\] m",
        ),
        (dict(samples={"water_depth": ["deep"]}), r"'water_depth': values must be real numbers"),
        (dict(samples={"water_depth": [1000, 2000], "phase_deg": [0, 1, 2]}), r"different lengths"),
        (dict(samples={"water_depth": []}), r"samples is empty"),
        (dict(duration=0.0), r"option 'duration' = 0.0: allowed: a number in \(0, 3600\] s"),
        (
            dict(time_step=60.0),
            r"option 'time_step' = 60.0: allowed: a number in \(0, 30\] s \(at most the duration\)",
        ),
        (
            dict(dat_model="quadratic"),
            r"option 'dat_model' = 'quadratic': allowed: 'linear', 'nonlinear'",
        ),
        (dict(mud_friction="colebrook"), r"allowed: 'printed', 'darcy'"),
        (
            dict(mud_friction_sign=-2),
            r"option 'mud_friction_sign' = -2: allowed: -1 \(downward\), 0 \(off\), \+1",
        ),
        (dict(frontal_force_sign=True), r"'frontal_force_sign' = True"),
        (dict(drag="yes"), r"option 'drag' = 'yes': allowed: true or false"),
        (dict(collision_margin=float("inf")), r"'collision_margin' = inf"),
        (
            dict(parameters={"mud_density": 900.0}),
            r"'mud_density' = 900.0 kg/m3 must exceed seawater_density",
        ),
        (
            dict(parameters={"steel_modulus": -1.0}),
            r"'steel_modulus' = -1.0 Pa is outside the allowed range \(0.0, inf\]",
        ),
        (
            dict(parameters={"riser_inner_diameter": 0.6}),
            r"'riser_inner_diameter' = 0.6 m must be smaller than riser_outer_diameter",
        ),
        (dict(parameters={"youngs_modulus": 2e11}), r"unknown parameter\(s\) \['youngs_modulus'\]"),
        (dict(parameters={"rear_end_volume": -2.25}), r"'rear_end_volume' = -2.25 m3 is outside"),
        (dict(parameters="wang_gao_2019"), r"parameters must be a RecoilParameters"),
    ],
)
def test_bad_input_gives_a_clear_error(kwargs, message):
    samples = kwargs.pop("samples", {"phase_deg": [0.0]})
    with pytest.raises((ValueError, TypeError), match=message):
        recoil_uq.simulate(samples, **kwargs)


def test_parameter_errors_are_value_errors_naming_the_field():
    with pytest.raises(ParameterError, match="'gravity'"):
        P.replace(gravity=0.0)


def test_minimum_clearance_is_the_fall_back_not_the_start():
    # 3 s after disconnection the LMRP is still on its first rise but for the wiggle of the
    # third mode: the minimum is that wiggle (≈ 0.745 m at 1.40 s), not c(0) = 0.
    ds = recoil_uq.simulate(
        {"phase_deg": [0.0]}, duration=3.0, keep_time_series=True, collision_margin=0.5
    )
    c, t = ds.clearance.values[0], ds.time.values
    first_peak = np.flatnonzero(np.diff(c) < 0)[0]
    assert ds.min_clearance.item() == pytest.approx(c[first_peak:].min(), abs=1e-3)
    assert ds.time_of_min_clearance.item() > t[first_peak]
    assert ds.min_clearance.item() > 0.5 and not ds.collision.item()
    # A run that never stops rising within the window: its minimum is the final clearance.
    rising = recoil_uq.simulate({"phase_deg": [0.0]}, duration=0.3)
    assert rising.min_clearance.item() == rising.final_clearance.item()
    assert rising.time_of_min_clearance.item() == pytest.approx(0.3)
