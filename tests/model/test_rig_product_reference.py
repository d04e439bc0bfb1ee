"""The product's rig step against the independent rig oracle (tests/support/rig_reference.py;
scipy DOP853, rtol 1e-9, event restarts), as issue 19's "How it is checked" asks.

Seeded random samples over the rig options of ``/work/shared/model-spec-rig.md`` R9: the three
triggers (``"eds"`` with a negative delay, ``"velocity"``, ``"stroke"``), the three end states
(``"none"``, ``"isolate"`` with the linear and the nonlinear law, ``"lock"`` with slips in both
directions), ``ars_end_delay``, units lost at the EDS, the telescopic-joint stroke, a recoil
window shorter than the run, ``top_out_speed_limit``, ``settled_stroke_margin``, both criteria,
the DTL as rating, fallback and number, and the rig fields ``accumulator_gas_volume``,
``setting_dtl_fraction``, ``max_arm_time`` and the lock band. Compared within R10.3's
tolerances:

- lengths 1 mm, times 0.05 s, velocities 2 mm/s, forces max(5 kN, 5e-4·T_set), energies 0.5 %
  or 1 kJ;
- pass flags equal where the reference margin is clear of the check's flag tolerance (1 mm,
  2 kN, 1 mm/s); ``lock_slips`` exactly;
- R10.3's exclusions (the settled flags of a lock engaging within 0.05 s of ``T_r``; the
  event outputs and everything after a near-tangent engagement, trigger or band edge; the
  arrival outputs and the result-window quantities of an arrival tangent to a limit) are
  flagged by the reference (``tangency``); each case asserts that its seeded draw is clear
  of them and does what its name says, so nothing is excluded silently. 11 reference
  samples.

The test runs as soon as ``recoil_uq.simulate`` accepts ``ars_end_state`` (R9); until then it
is skipped with that reason.
"""

from __future__ import annotations

import inspect
import math
from collections import namedtuple

import numpy as np
import pytest
import rig_reference as rr

import recoil_uq


def _product_has_the_rig_step() -> bool:
    try:
        return "ars_end_state" in inspect.signature(recoil_uq.simulate).parameters
    except (TypeError, ValueError):
        return False


pytestmark = pytest.mark.skipif(
    not _product_has_the_rig_step(),
    reason="recoil_uq.simulate does not accept ars_end_state yet (rig step, issue 19, "
    "model-spec-rig.md R9): nothing to compare with the rig oracle",
)

ARS = dict(anti_recoil=True)

#: The outputs R9 adds (names exact, issue 19: "keep the names exact").
R9_OUTPUTS = (
    "minimum_tension",
    "overpull_after_eds",
    "unit_dtl",
    "lock_relief_force",
    "ars_opening",
    "active_units",
    "stroke_limit_up",
    "stroke_limit_down",
    "trigger_margin_connected",
    "time_of_ars_trigger",
    "time_of_ars_closure",
    "time_of_isolation",
    "isolation_piston_displacement",
    "time_of_lock",
    "lock_piston_displacement",
    "lock_piston_displacement_last",
    "lock_slips",
    "top_out_arrival",
    "time_of_top_out",
    "top_out_speed",
    "top_out_energy",
    "max_ring_up_velocity",
    "max_unit_force",
    "min_clearance_rig",
    "lowest_piston_displacement_rig",
    "min_tensioner_force_rig",
    "max_lmrp_up_velocity_rig",
    "min_effective_tension_L3",
    "min_effective_tension_2L3",
    "min_effective_tension_LMRP",
    "min_effective_tension_rig",
    "time_of_min_effective_tension_rig",
    "depth_of_min_effective_tension_rig",
    "settled_end_state",
    "end_state_reached",
    "end_state_note",
    "settled_piston_displacement",
    "settled_stroke_amplitude",
    "settled_stroke_amplitude_undamped",
    "settled_near_resonance",
    "settled_clearance_mean",
    "settled_clearance_amplitude",
    "settled_reaction_min",
    "settled_reaction_max",
    "settled_stroke_extreme",
    "settled_clearance_min",
    "settled_reaction_extreme",
    "simulated_end_mean_xp",
)

# ---- R10.3 tolerances by quantity kind -------------------------------------------------
#: Static values (no dynamics): derived from the sample and the rig data.
STATIC_FORCES = (
    "minimum_tension",
    "overpull_after_eds",
    "unit_dtl",
    "lock_relief_force",
    "top_tension",
    "dynamic_tension_limit",
)
#: Before any event: the connected state (the pre-release phase with a negative delay).
INITIAL_FORCES = ("release_force", "connected_effective_tension")
INITIAL_LENGTHS = ("initial_piston_displacement",)
#: Event outputs (R10.3: excluded after a near-tangent trigger/engagement/band edge).
EVENT_TIMES = ("time_of_ars_trigger", "time_of_ars_closure", "time_of_isolation", "time_of_lock")
EVENT_LENGTHS = (
    "isolation_piston_displacement",
    "lock_piston_displacement",
    "lock_piston_displacement_last",
)
#: The arrival (excluded when tangent to a limit).
ARRIVAL_TIMES = ("time_of_top_out", "time_of_stroke_out")
ARRIVAL_VELOCITIES = ("top_out_speed", "stroke_out_speed")
ARRIVAL_ENERGIES = ("top_out_energy",)
#: Over the result window [0, t_w] (or E's [0, duration]).
WINDOW_LENGTHS = (
    "min_clearance_rig",
    "lowest_piston_displacement_rig",
    "max_clearance",
    "min_clearance",
    "highest_piston_displacement",
    "lowest_piston_displacement",
)
WINDOW_VELOCITIES = ("max_lmrp_up_velocity_rig", "max_ring_up_velocity", "max_lmrp_up_velocity")
WINDOW_FORCES = (
    "max_unit_force",
    "min_tensioner_force_rig",
    "min_effective_tension_L3",
    "min_effective_tension_2L3",
    "min_effective_tension_LMRP",
    "min_effective_tension_rig",
    "max_tensioner_force",
    "min_tensioner_force",
    "min_effective_tension",
)
WINDOW_ENERGIES = ("ars_energy",)
#: The settled (hang-off) state (R4.2).
SETTLED_LENGTHS = (
    "settled_piston_displacement",
    "settled_stroke_amplitude",
    "settled_stroke_amplitude_undamped",
    "settled_clearance_mean",
    "settled_clearance_amplitude",
    "settled_stroke_extreme",
    "settled_clearance_min",
)
SETTLED_FORCES = ("settled_reaction_min", "settled_reaction_max", "settled_reaction_extreme")
#: R10.3 flag tolerances (in the unit of each check's margin).
FLAG_TOLERANCE = {
    "tension_setting": 2e3,
    "clearance": 1e-3,
    "top_out": 1e-3,
    "stroke_down": 1e-3,
    "max_unit_tension": 2e3,
    "min_tension": 2e3,
    "effective_tension": 2e3,
    "connected_tension": 2e3,
    "lmrp_velocity": 1e-3,
    "settled_stroke": 1e-3,
    "settled_clearance": 1e-3,
    "settled_lock": 2e3,
    # criteria="engineering" (E11)
    "stroke_up": 1e-3,
    "max_tension": 2e3,
}

#: Factor ranges of the draws (the static factor ranges of E9.1/R9, amplitude and frequency
#: kept to drillship heave, as the force-balance comparison test does).
BASE_RANGES = dict(
    phase_deg=(0.0, 360.0),
    water_depth=(1500.0, 3000.0),
    heave_amplitude=(2.21, 4.5),
    heave_frequency=(math.pi / 20.0, 0.55),
    top_tension_ratio=(1.0, 1.1),
    mud_density=(1200.0, 1800.0),
    ars_delay=(0.0, 1.0),
    ars_ramp_time=(0.5, 2.0),
    ars_orifice_diameter=(0.05, 0.1),
)

#: Lock-friendly ranges: a smaller orifice and an RP 16Q setting close to T_min, so that the
#: lock engages before the riser reaches the stop.
LOCK_RANGES = dict(
    top_tension_ratio=(1.0, 1.05),
    ars_orifice_diameter=(0.05, 0.0762),
    heave_frequency=(0.25, 0.55),
    water_depth=(2000.0, 3000.0),
)
#: The band of the slip case: 70 % of the way from the engagement reaction of its draw to
#: the extremes of the locked reaction with the default band (so the lock engages inside
#: the band, then slips down at the relief and up at the floor, each followed by a relock).
SLIP_BAND = {"lock_floor_force": 7.014e6, "lock_relief_fraction": 0.4029}

Case = namedtuple("Case", "seed ranges options params exercises")


def case(seed, exercises="", ranges=None, params=None, **options) -> Case:
    """A seeded draw: ``ranges`` override :data:`BASE_RANGES` (a pair = uniform range, a
    number = fixed); ``exercises`` names what the draw must do (lock, slips, trigger,
    isolate, arrival)."""
    return Case(seed, ranges or {}, options, params or {}, exercises)


NEGATIVE_DELAY = dict(ars_delay=(-2.0, -0.2))
#: The seeds were chosen so that each draw does what its name says and is clear of R10.3's
#: exclusions and of the flag tolerances (11 reference samples).
CASES = {
    "eds negative delay, none": case(
        100, "arrival", NEGATIVE_DELAY, {"max_arm_time": 2.5}, **ARS, top_out_speed_limit=1.0
    ),
    "eds negative delay, lock": case(
        201, "lock", dict(LOCK_RANGES, **NEGATIVE_DELAY), **ARS, ars_end_state="lock"
    ),
    "velocity trigger, lock, T_r < duration": case(
        300,
        "trigger lock",
        dict(LOCK_RANGES, ars_delay=(0.0, 0.5)),
        **ARS,
        ars_trigger="velocity",
        ars_trigger_velocity=1.2,
        ars_end_state="lock",
        recoil_window=20.0,
    ),
    "stroke trigger, isolate": case(
        402,
        "trigger isolate",
        dict(ars_delay=(0.0, 0.5)),
        **ARS,
        ars_trigger="stroke",
        ars_trigger_stroke=1.5,
        ars_end_state="isolate",
        ars_end_delay=1.0,
        params={"accumulator_gas_volume": 2.5},
    ),
    "isolate, nonlinear law": case(
        501,
        "isolate",
        **ARS,
        dat_model="nonlinear",
        ars_end_state="isolate",
        ars_end_delay=2.0,
        dynamic_tension_limit=2.2e7,
    ),
    "isolate, both directions, joint stroke": case(
        600,
        "isolate",
        **ARS,
        ars_direction="both",
        ars_end_state="isolate",
        ars_end_delay=3.0,
        telescopic_joint_stroke=(-7.0, 7.5),
    ),
    "lock with slips both ways": case(
        189,
        "lock slips",
        dict(LOCK_RANGES, ars_delay=(-1.0, 0.5)),
        SLIP_BAND,
        **ARS,
        ars_end_state="lock",
    ),
    "one unit lost, lock": case(
        800,
        "lock",
        dict(LOCK_RANGES, ars_delay=(-1.0, 0.5)),
        **ARS,
        ars_end_state="lock",
        units_lost_at_eds=1,
        settled_stroke_margin=0.5,
    ),
    "one unit lost, none, derived DTL": case(
        901,
        params={"setting_dtl_fraction": 0.95},
        **ARS,
        units_lost_at_eds=1,
        dynamic_tension_limit="derived",
    ),
    "ARS off, engineering criteria": case(1000, "arrival", criteria="engineering"),
    "lock, engineering criteria": case(
        1102, "lock", LOCK_RANGES, **ARS, ars_end_state="lock", criteria="engineering"
    ),
}
DURATION = 30.0


def draw(seed: int, overrides: dict, anti_recoil: bool) -> dict:
    """One seeded sample of the factors (a pair is a uniform range, a number is fixed)."""
    rng = np.random.default_rng(seed)
    ranges = dict(BASE_RANGES, **overrides)
    if not anti_recoil:
        for name in ("ars_delay", "ars_ramp_time", "ars_orifice_diameter"):
            ranges.pop(name)
    return {
        k: float(rng.uniform(*v)) if isinstance(v, tuple) else float(v) for k, v in ranges.items()
    }


def _close(got, want, tol: float, name: str, sample):
    if isinstance(want, float) and math.isnan(want):
        assert math.isnan(got), (name, got, sample)
    else:
        assert got == pytest.approx(want, abs=tol), (name, got, want, sample)


def _compare(d, ref: dict, names, tol, sample, rel=None):
    for name in names:
        want = ref[name]
        t = tol if rel is None else max(tol, rel * abs(want))
        _close(float(d[name]), float(want), t, name, sample)


def _assert_the_draw_exercises(ref: dict, exercises: str, name: str) -> None:
    """The draw does what its sample is for, and is clear of R10.3's exclusions (a lock
    engaging within 0.05 s of T_r, a near-tangent trigger, engagement or band edge, an
    arrival tangent to a limit): then nothing has to be excluded from the comparison."""
    assert not ref["near_tangency"], (name, ref["tangency"])
    if "lock" in exercises:
        assert math.isfinite(ref["time_of_lock"]), name
    if "slips" in exercises:
        assert ref["lock_slips"] >= 2 and {s for _, s in ref["slips"]} == {"up", "down"}
    if "trigger" in exercises:
        assert ref["time_of_ars_trigger"] > 0.0, name
    if "isolate" in exercises:
        assert ref["time_of_isolation"] < ref["t_w"], name
    if "arrival" in exercises:
        assert ref["stroke_out"], name


@pytest.mark.parametrize("name", list(CASES))
def test_rig_sample_against_the_reference(name):
    seed, overrides, options, params, exercises = CASES[name]
    sample = draw(seed, overrides, options.get("anti_recoil", False))
    options = dict(options, duration=DURATION)
    options.setdefault("recoil_window", DURATION)
    ref = rr.reference_rig(params or None, **sample, **options)
    _assert_the_draw_exercises(ref, exercises, name)
    ds = recoil_uq.simulate(
        {k: [v] for k, v in sample.items()},
        formulation="force_balance",
        parameters=params or None,
        **options,
    )
    assert ds.attrs["criteria"] == options.get("criteria", "rig")
    d = ds.isel(sample=0)
    assert d.status.item() == "ok", (name, d.status.item())
    missing = [k for k in R9_OUTPUTS if k not in ds]
    assert not missing, missing
    force = max(5e3, 5e-4 * ref["top_tension"])

    # static and initial values
    _compare(d, ref, STATIC_FORCES + INITIAL_FORCES, force, sample)
    _compare(d, ref, INITIAL_LENGTHS, 1e-3, sample)
    assert int(d.active_units) == ref["active_units"]
    assert str(d.rig_data_fallbacks.item()) == ref["rig_data_fallbacks"]
    _compare(d, ref, ("stroke_limit_up", "stroke_limit_down"), 1e-9, sample)
    _compare(d, ref, ("trigger_margin_connected", "ars_opening"), 1e-9, sample)

    # events (trigger, closure, isolation, lock), the slips and the arrival
    _compare(d, ref, EVENT_TIMES, 0.05, sample)
    _compare(d, ref, EVENT_LENGTHS, 1e-3, sample)
    assert int(d.lock_slips) == ref["lock_slips"], (name, sample)
    assert bool(d.top_out_arrival) == ref["top_out_arrival"], (name, sample)
    assert bool(d.stroke_out) == ref["stroke_out"], (name, sample)
    _compare(d, ref, ARRIVAL_TIMES, 0.05, sample)
    _compare(d, ref, ARRIVAL_VELOCITIES, 2e-3, sample)
    _compare(d, ref, ARRIVAL_ENERGIES, 1e3, sample, rel=5e-3)

    # the result window and E's window
    _compare(d, ref, WINDOW_LENGTHS, 1e-3, sample)
    _compare(d, ref, WINDOW_VELOCITIES, 2e-3, sample)
    _compare(d, ref, WINDOW_FORCES, force, sample)
    if options.get("anti_recoil"):
        _compare(d, ref, WINDOW_ENERGIES, 1e3, sample, rel=5e-3)
    minima = sorted(ref[f"min_effective_tension_{j}"] for j in ("L3", "2L3", "LMRP"))
    if minima[1] - minima[0] > force:  # the depth is decided
        depth = ref["depth_of_min_effective_tension_rig"]
        assert float(d.depth_of_min_effective_tension_rig) == pytest.approx(depth, rel=1e-12)

    # the settled state (R4.2)
    assert bool(d.end_state_reached) == ref["end_state_reached"], (name, sample)
    if ref["end_state_reached"]:
        assert str(d.settled_end_state.item()) == ref["settled_end_state"]
        assert str(d.end_state_note.item()) == ""
    period = 2.0 * math.pi / sample.get("heave_frequency", math.pi / 10.0)
    if abs(abs(1.0 - (ref["settled_natural_period"] / period) ** 2) - 0.2) > 0.01:
        assert bool(d.settled_near_resonance) == ref["settled_near_resonance"]
    _compare(d, ref, SETTLED_LENGTHS, 1e-3, sample)
    _compare(d, ref, SETTLED_FORCES, force, sample)
    _compare(d, ref, ("simulated_end_mean_xp",), 1e-3, sample)

    # the check table of the chosen criteria: flags where the margin is clear
    table = rr.RIG_CHECKS if options.get("criteria", "rig") == "rig" else rr.ENGINEERING_CHECKS
    clear = True
    for k in table:
        margin = ref[f"margin_{k}"]
        if math.isnan(margin) or abs(margin) > FLAG_TOLERANCE[k]:
            assert bool(d[f"pass_{k}"]) == ref[f"pass_{k}"], (name, k, sample)
        else:
            clear = False
    if clear:
        assert str(d.failed_checks.item()) == ref["failed_checks"], (name, sample)
        assert bool(d.safe) == ref["safe"]
