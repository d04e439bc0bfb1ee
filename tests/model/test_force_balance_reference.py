"""The force-balance solver against the independent solve_ivp oracle
(tests/support/engineering_reference.py, DOP853 rtol 1e-9; model-spec-engineering E11).

Random samples across the E9.1 ranges, linear and nonlinear law, valve on and off: clearance
and piston extremes within 1 mm, their times within 0.05 s, forces within the E11 target
max(5 kN, 5e-4 of the setting), pass flags equal where the reference margin is beyond the check's
flag tolerance.
"""

import numpy as np
import pytest
from engineering_reference import reference_force_balance

import recoil_uq

NAMES = (
    "phase_deg",
    "water_depth",
    "heave_amplitude",
    "heave_frequency",
    "top_tension_ratio",
    "mud_density",
    "ars_delay",
    "ars_ramp_time",
    "ars_orifice_diameter",
)
#: E11 flag tolerances per check unit: 1 mm, 2 kN, 1 mm/s.
FLAG_TOLERANCE = {
    "clearance": 1e-3,
    "stroke_up": 1e-3,
    "stroke_down": 1e-3,
    "max_tension": 2e3,
    "min_tension": 2e3,
    "effective_tension": 2e3,
    "connected_tension": 2e3,
    "lmrp_velocity": 1e-3,
}


def random_case(seed, anti_recoil):
    rng = np.random.default_rng(seed)
    case = {
        name: float(rng.uniform(recoil_uq.FACTORS[name].low, recoil_uq.FACTORS[name].high))
        for name in NAMES
    }
    case["heave_amplitude"] = min(case["heave_amplitude"], 6.0)
    case["heave_frequency"] = min(case["heave_frequency"], 0.6)
    case["ars_delay"] = abs(case["ars_delay"]) % 2.0  # E's delays: [0, 2] s (E9.1)
    if not anti_recoil:
        for name in ("ars_delay", "ars_ramp_time", "ars_orifice_diameter"):
            del case[name]
    return case


@pytest.mark.parametrize(
    "seed, dat_model, anti_recoil",
    [
        (1, "linear", False),
        (2, "nonlinear", False),
        (3, "linear", True),
        (4, "nonlinear", True),
    ],
)
def test_random_samples_against_the_reference(seed, dat_model, anti_recoil):
    case = random_case(seed, anti_recoil)
    options = dict(dat_model=dat_model, anti_recoil=anti_recoil, duration=15.0)
    d = recoil_uq.simulate(
        {k: [v] for k, v in case.items()},
        formulation="force_balance",
        criteria="engineering",  # E's table and E's inputs (rig R1.5)
        dynamic_tension_limit="derived",
        **options,
    ).isel(sample=0)
    ref = reference_force_balance(**case, **options)
    assert d.status.item() == "ok"
    force = max(5e3, 5e-4 * ref["top_tension"])  # E11
    for name in (
        "max_clearance",
        "min_clearance",
        "highest_piston_displacement",
        "lowest_piston_displacement",
        "final_clearance",
    ):
        assert float(d[name]) == pytest.approx(ref[name], abs=1e-3), (name, case)
    for name in (
        "time_of_max_clearance",
        "time_of_min_clearance",
        "time_of_highest_piston_displacement",
        "time_of_lowest_piston_displacement",
    ):
        assert float(d[name]) == pytest.approx(ref[name], abs=0.05), (name, case)
    for name in (
        "max_tensioner_force",
        "min_tensioner_force",
        "min_effective_tension",
        "connected_effective_tension",
        "release_force",
        "top_tension",
    ):
        assert float(d[name]) == pytest.approx(ref[name], abs=force), (name, case)
    assert float(d.max_lmrp_up_velocity) == pytest.approx(ref["max_lmrp_up_velocity"], abs=2e-3)
    assert d.stroke_out.item() == ref["stroke_out"]
    if ref["stroke_out"]:
        assert float(d.time_of_stroke_out) == pytest.approx(ref["time_of_stroke_out"], abs=0.05)
    if anti_recoil:
        assert float(d.ars_energy) == pytest.approx(ref["ars_energy"], rel=5e-3, abs=1e3)
    for check, tolerance in FLAG_TOLERANCE.items():
        if abs(ref[f"margin_{check}"]) > tolerance:
            assert d[f"pass_{check}"].item() == ref[f"pass_{check}"], (check, case)
