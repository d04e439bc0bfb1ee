"""Irregular (sea-state) heave in the batched solver (seastate-spec §3.8-3.10, §4, §8).

- V7: one explicit component reproduces ``heave="regular"`` to 1e-9 m in every clearance
  metric (five cases of the spec), and with a disconnect instant and the shifted phase;
- V6: seeded runs are reproducible and independent of the batch; explicit components
  through a JSON round trip give the same metrics (difference 0);
- the independent solve_ivp oracle (tests/support/reference_model.py) driven by the heave
  sum evaluated there directly: max/min clearance within 1 mm, their times within 0.05 s;
- the outputs of §4.3 in both modes and the option rules of §4.1-4.2.
"""

import numpy as np
import pytest
from reference_model import reference_solve

import recoil_uq
from recoil_uq.model.physics.realisation import HeaveComponents, regular_components

CLEARANCE = (
    "max_clearance",
    "min_clearance",
    "final_clearance",
    "time_of_max_clearance",
    "time_of_min_clearance",
    "max_piston_displacement",
    "max_lmrp_velocity",
    "max_heave",
)
NO_MUD = dict(mud_friction_sign=0.0, frontal_force_sign=0.0)
COMPONENTS = ("component_frequency", "component_amplitude", "component_phase")

# seastate-spec §8 V7: default, φ 90°, (2.21 m, π/5, 250°), nonlinear DAT without mud,
# no drag at 1500 m.
V7_CASES = [
    (dict(), {}),
    (dict(phase_deg=90.0), {}),
    (dict(heave_amplitude=2.21, heave_frequency=np.pi / 5, phase_deg=250.0), {}),
    (dict(), dict(dat_model="nonlinear", **NO_MUD)),
    (dict(water_depth=1500.0), dict(drag=False)),
]


def _regular_case(case):
    full = {"heave_amplitude": 4.42, "heave_frequency": np.pi / 10, "phase_deg": 0.0, **case}
    return full["heave_amplitude"], full["heave_frequency"], np.deg2rad(full["phase_deg"])


@pytest.mark.parametrize("case, options", V7_CASES)
def test_v7_one_component_is_the_regular_solver(case, options):
    regular = recoil_uq.simulate(
        {k: [v] for k, v in case.items()} or {"phase_deg": [0.0]}, **options
    )
    amplitude, frequency, phase = _regular_case(case)
    rest = {k: [v] for k, v in case.items() if k == "water_depth"}
    irregular = recoil_uq.simulate(
        rest,
        heave_components=regular_components(amplitude, frequency, phase),
        duration=30.0,
        **options,
    )
    for name in CLEARANCE:
        assert abs(float(irregular[name][0]) - float(regular[name][0])) <= 1e-9, name
    for name in (
        "significant_heave",
        "heave_zero_crossing_period",
        "heave_at_disconnect",
        "heave_velocity_at_disconnect",
    ):
        np.testing.assert_allclose(irregular[name], regular[name], rtol=1e-12, atol=1e-12)


def test_v7_disconnect_instant_with_the_shifted_phase():
    # ψ = φ − ω·t_d (spec §3.9): the same sinusoid seen from t_d = 37.3 s.
    # The shifted phase's rounding (at ω t_d ≈ 23 rad) changes each step's error estimate a
    # little, so the two runs take other steps: they agree to the step control's error, here
    # at a tolerance where that is below spec V7's 2.5e-7 m (measured 2.9e-6 m at the default
    # 3e-6).
    amplitude, frequency, phase = 2.21, np.pi / 5, np.deg2rad(250.0)
    regular = recoil_uq.simulate(
        {"heave_amplitude": [amplitude], "heave_frequency": [frequency], "phase_deg": [250.0]},
        tolerance=1e-9,
    )
    shifted = recoil_uq.simulate(
        {"disconnect_time": [37.3]},
        duration=30.0,
        tolerance=1e-9,
        heave_components=regular_components(amplitude, frequency, phase, 37.3),
    )
    for name in CLEARANCE:  # lengths to V7's 2.5e-7 m; times to 1e-5 s (measured 4.9e-6 s)
        limit = 1e-5 if name.startswith("time") else 2.5e-7
        assert abs(float(shifted[name][0]) - float(regular[name][0])) <= limit, name


SEA = {
    "significant_wave_height": [2.0, 6.0, 9.0, 4.0],
    "peak_period": [8.0, 12.0, 14.0, 10.0],
    "peak_enhancement": [1.0, 3.3, 5.0, 2.0],
    "wave_seed": [0, 12345, 2**40 + 3, 7],
    "disconnect_time": [0.0, 40.0, 123.4, 3600.0],
}


def test_seeded_runs_are_reproducible_and_independent_of_the_batch():
    options = dict(dat_model="nonlinear", rao="generic_drillship_beam", duration=40.0)
    batch = recoil_uq.simulate(SEA, heave="irregular", **options)
    again = recoil_uq.simulate(SEA, heave="irregular", **options)
    assert list(batch.status.values) == ["ok"] * 4
    for i in (0, 2):
        alone = recoil_uq.simulate(
            {k: [v[i]] for k, v in SEA.items()}, heave="irregular", **options
        )
        for name in CLEARANCE + ("significant_heave", "heave_at_disconnect"):
            np.testing.assert_array_equal(alone[name].values[0], batch[name].values[i])
    for name in CLEARANCE:
        np.testing.assert_array_equal(batch[name].values, again[name].values)


def test_explicit_components_through_json_give_the_same_metrics():
    sea = {k: v[:3] for k, v in SEA.items()}
    seeded = recoil_uq.simulate(sea, heave="irregular", duration=40.0, keep_heave_components=True)
    components = HeaveComponents(*(seeded[name].values for name in COMPONENTS))
    replayed = HeaveComponents.from_json(components.to_json())
    explicit = recoil_uq.simulate(
        {"disconnect_time": sea["disconnect_time"]}, duration=40.0, heave_components=replayed
    )
    for name in CLEARANCE + (
        "significant_heave",
        "heave_zero_crossing_period",
        "heave_at_disconnect",
        "heave_velocity_at_disconnect",
    ):
        np.testing.assert_array_equal(explicit[name].values, seeded[name].values)
    assert explicit.attrs["heave"] == "irregular"


def test_heave_series_is_the_component_sum_and_the_outputs_follow_it():
    # 90 s at h = 0.05 s: 3600 half steps, so the rotation is re-anchored three times.
    sea = {k: v[:2] for k, v in SEA.items()}
    ds = recoil_uq.simulate(
        sea, heave="irregular", keep_time_series=True, keep_heave_components=True
    )
    assert ds.attrs["duration"] == 90.0 and ds.time.values[-1] == pytest.approx(90.0)
    w, c, psi = (ds[name].values for name in COMPONENTS)
    t = ds.time.values[None, :, None] + ds.disconnect_time.values[:, None, None]
    direct = np.sum(c[:, None] * np.sin(w[:, None] * t + psi[:, None]), axis=-1)
    np.testing.assert_allclose(ds.heave.values, direct, rtol=0, atol=1e-9)
    np.testing.assert_allclose(ds.heave_at_disconnect, direct[:, 0], rtol=0, atol=1e-12)
    rate = np.sum(c * w * np.cos(w * ds.disconnect_time.values[:, None] + psi), axis=-1)
    np.testing.assert_allclose(ds.heave_velocity_at_disconnect, rate, rtol=0, atol=1e-12)
    m0, m2 = 0.5 * np.sum(c**2, axis=1), 0.5 * np.sum(c**2 * w**2, axis=1)
    np.testing.assert_allclose(ds.significant_heave, 4 * np.sqrt(m0), rtol=1e-12)
    np.testing.assert_allclose(
        ds.heave_zero_crossing_period, 2 * np.pi * np.sqrt(m0 / m2), rtol=1e-12
    )
    # the located maximum lies at or above the grid maximum, and not far above (h = 0.05 s)
    grid = np.abs(direct).max(axis=1)
    assert np.all(ds.max_heave.values >= grid - 1e-12)
    assert np.all(ds.max_heave.values <= grid + 1e-3)


def test_regular_heave_outputs():
    ds = recoil_uq.simulate(
        {
            "heave_amplitude": [4.42, 2.0],
            "phase_deg": [30.0, 200.0],
            "heave_frequency": [np.pi / 10, np.pi / 4],
        }
    )
    a, w, phi = np.array([4.42, 2.0]), np.array([np.pi / 10, np.pi / 4]), np.deg2rad([30, 200])
    np.testing.assert_allclose(ds.significant_heave, 2 * np.sqrt(2) * a, rtol=1e-15)
    np.testing.assert_allclose(ds.heave_zero_crossing_period, 2 * np.pi / w, rtol=1e-15)
    np.testing.assert_allclose(ds.heave_at_disconnect, a * np.sin(phi), rtol=1e-15)
    np.testing.assert_allclose(ds.heave_velocity_at_disconnect, a * w * np.cos(phi), rtol=1e-15)
    # the crest A is reached within 30 s; Hermite location error O(h^4)
    np.testing.assert_allclose(ds.max_heave, a, rtol=0, atol=1e-6)
    assert ds.max_heave.attrs["units"] == "m"
    assert ds.attrs["heave"] == "regular" and ds.attrs["duration"] == 30.0


def _oracle_cases(n, seed):
    rng = np.random.default_rng(seed)
    cases = []
    for _ in range(n):
        geometry = {
            name: float(rng.uniform(recoil_uq.FACTORS[name].low, recoil_uq.FACTORS[name].high))
            for name in (
                "water_depth",
                "dat_stiffness_factor",
                "riser_outer_diameter",
                "riser_wall_thickness",
            )
        }
        tp = float(rng.uniform(6.0, 18.0))
        hs = float(rng.uniform(0.5, min(10.0, 9.81 * tp**2 / (2 * np.pi * 15))))  # steepness 1/15
        sea = dict(
            significant_wave_height=hs,
            peak_period=tp,
            peak_enhancement=float(rng.uniform(1.0, 7.0)),
            wave_seed=int(rng.integers(0, 2**53)),
            disconnect_time=float(rng.uniform(0.0, 600.0)),
        )
        cases.append((geometry, sea))
    return cases


@pytest.mark.parametrize(
    "seed, options",
    [
        (1, dict()),
        (2, dict(rao="generic_drillship_beam", **NO_MUD)),
        (3, dict(dat_model="nonlinear", rao="generic_drillship_head", wave_components=64)),
        (4, dict(rao="unity", component_amplitudes="deterministic", drag=False, **NO_MUD)),
    ],
)
def test_irregular_heave_against_per_sample_solve_ivp(seed, options):
    cases = _oracle_cases(2, seed=300 + seed)
    samples = {k: [{**g, **s}[k] for g, s in cases] for k in {**cases[0][0], **cases[0][1]}}
    ds = recoil_uq.simulate(samples, heave="irregular", keep_heave_components=True, **options)
    reference_options = {
        k: v
        for k, v in options.items()
        if k in ("dat_model", "drag", "mud_friction_sign", "frontal_force_sign")
    }
    for i, (geometry, sea) in enumerate(cases):
        assert ds.status.values[i] == "ok"
        w, c, psi = (ds[name].values[i] for name in COMPONENTS)
        # the oracle sums Σ c sin(ω t + ψ + ω t_d) itself (no product heave code)
        ref = reference_solve(
            **geometry,
            duration=90.0,
            compute_discharge_time=False,
            heave_sum=(w, c, psi + w * sea["disconnect_time"]),
            **reference_options,
        )
        assert ref["status"] == "ok"
        for name in ("max_clearance", "min_clearance", "max_piston_displacement"):
            assert abs(float(ds[name][i]) - ref[name]) <= 1e-3, (name, i)
        assert abs(float(ds.max_lmrp_velocity[i]) - ref["max_lmrp_velocity"]) <= 2e-3
        for name in ("time_of_max_clearance", "time_of_min_clearance"):
            assert abs(float(ds[name][i]) - ref[name]) <= 0.05, (name, i)


def test_option_and_factor_rules():
    with pytest.raises(
        ValueError,
        match=r"heave='irregular' does not use factor\(s\) "
        r"\['phase_deg', 'heave_amplitude'\]",
    ):
        recoil_uq.simulate({"phase_deg": [0.0], "heave_amplitude": [1.0]}, heave="irregular")
    with pytest.raises(
        ValueError,
        match=r"heave='regular' does not use factor\(s\) "
        r"\['significant_wave_height'\]",
    ):
        recoil_uq.simulate({"significant_wave_height": [2.0]})
    with pytest.raises(
        ValueError,
        match=r"heave_components does not use factor\(s\) "
        r"\['wave_seed'\]",
    ):
        recoil_uq.simulate({"wave_seed": [1]}, heave_components=regular_components(1, 0.5, 0))
    with pytest.raises(ValueError, match="wave_components"):
        recoil_uq.simulate({"wave_seed": [1]}, heave="irregular", wave_components=0)
    with pytest.raises(ValueError, match="rao"):
        recoil_uq.simulate({"wave_seed": [1]}, heave="irregular", rao="semi")
    ds = recoil_uq.simulate(
        {
            "significant_wave_height": [2.0, -1.0, 2.0, 2.0],
            "peak_enhancement": [3.3, 3.3, 9.0, 3.3],
            "wave_seed": [1, 1, 1, 0.5],
        },
        heave="irregular",
        duration=5.0,
    )
    assert ds.status.values[0] == "ok"
    assert ds.status.values[1] == "invalid input: significant_wave_height must be > 0 m"
    assert ds.status.values[2].startswith("invalid input: peak_enhancement")
    assert ds.status.values[3].startswith("invalid input: wave_seed")
    assert np.isnan(ds.min_clearance.values[1:]).all()


def test_v9_probability_of_collision_per_window():
    # seastate-spec §5 / V9 (reference implementation, mud forces off, beam drillship RAO,
    # Tp 12 s, gamma 3.3, N 256, seeds 0-39): P(90 s) = 0.25 at Hs 1 m and 0.88 at Hs 2 m,
    # P(30 s) = 0.10 at Hs 1 m; with mud forces 40/40 collide at Hs 1 m, median -1.67 m.
    seeds = {"peak_period": np.full(40, 12.0), "wave_seed": np.arange(40)}
    counts = {}
    for hs, duration in ((1.0, 90.0), (2.0, 90.0), (1.0, 30.0)):
        ds = recoil_uq.simulate(
            {"significant_wave_height": np.full(40, hs), **seeds},
            heave="irregular",
            rao="generic_drillship_beam",
            duration=duration,
            **NO_MUD,
        )
        counts[hs, duration] = int(ds.collision.sum())
    assert counts == {(1.0, 90.0): 10, (2.0, 90.0): 35, (1.0, 30.0): 4}
    mud = recoil_uq.simulate(
        {"significant_wave_height": np.full(40, 1.0), **seeds},
        heave="irregular",
        rao="generic_drillship_beam",
    )
    assert int(mud.collision.sum()) == 40
    assert float(np.median(mud.min_clearance)) == pytest.approx(-1.67, abs=0.005)


def test_v6_disconnect_instant_equals_the_shifted_phases():
    # seastate-spec V6: t_d = 40 s equals psi_k + 40 omega_k at t_d = 0 to 5e-8 m
    seeded = recoil_uq.simulate(
        {"wave_seed": [3, 4], "disconnect_time": [40.0, 40.0]},
        heave="irregular",
        duration=30.0,
        keep_heave_components=True,
    )
    w, c, psi = (seeded[name].values for name in COMPONENTS)
    shifted = recoil_uq.simulate(
        {"disconnect_time": [0.0, 0.0]},
        duration=30.0,
        heave_components=HeaveComponents(w, c, psi + 40.0 * w),
    )
    for name in CLEARANCE + ("heave_at_disconnect",):
        np.testing.assert_allclose(shifted[name], seeded[name], rtol=0, atol=5e-8)


@pytest.mark.parametrize(
    "options",
    [
        dict(formulation="force_balance"),
        dict(formulation="force_balance", anti_recoil=True, dat_model="nonlinear"),
    ],
)
def test_v7_holds_in_the_force_balance(options):
    # The connected initial state takes x0(0), dx0(0) and the tensioner-force slope ddx0:
    # one component must reproduce the regular force balance like the paper's model (V7).
    case = dict(heave_amplitude=2.21, heave_frequency=np.pi / 5, phase_deg=250.0)
    regular = recoil_uq.simulate({k: [v] for k, v in case.items()}, **options)
    irregular = recoil_uq.simulate(
        {}, heave_components=regular_components(*_regular_case(case)), duration=30.0, **options
    )
    for name in CLEARANCE:
        assert abs(float(irregular[name][0]) - float(regular[name][0])) <= 1e-9, name
    for name in ("max_tensioner_force", "min_effective_tension"):  # [N]
        np.testing.assert_allclose(irregular[name], regular[name], rtol=1e-12, atol=0)
    assert bool(irregular.safe[0]) == bool(regular.safe[0])
