"""What Wang & Gao (2019) published about the recoil of the base case and its Section 4.4
sweeps: the numbers (Fig. 9, Tables 2 and 3, Secs. 4.4.3 and 4.4.5) and the qualitative
claims (Secs. 4.3, 4.4.1-4.4.6 and Conclusion (2)), as data.

This module holds no computation. The numbers are transcribed from model-spec §8 (which
reads them off the paper; the signs of the Table 3 minima are reconstructed from the text,
the 30° row is uncertain) and, where §8 gives no time, from the paper's text. Each claim
names the simple rule of :mod:`recoil_uq.report.reproduction` that checks it against our results
and the reason to give when our model does not reproduce it (a pointer into
``docs/model.md``). Nothing here is, or may be, tuned to our results: a value or a claim is
what the paper says, and a tolerance is what an independent re-implementation of the same
equations should meet.

References
----------
.. [1] Y. Wang, D. Gao, "Recoil analysis of deepwater drilling riser after emergency
   disconnection", Ocean Engineering 189 (2019) 106406, doi:10.1016/j.oceaneng.2019.106406
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from recoil_uq.model.metrics import METRICS

__all__ = [
    "REFERENCE",
    "PublishedValue",
    "Check",
    "Claim",
    "PUBLISHED_VALUES",
    "CLAIMS",
    "REASONS",
    "TOLERANCES",
    "SIGNIFICANT_FRACTION",
]

REFERENCE = (
    'Y. Wang, D. Gao, "Recoil analysis of deepwater drilling riser after emergency '
    'disconnection", Ocean Engineering 189 (2019) 106406, '
    "doi:10.1016/j.oceaneng.2019.106406"
)

#: Largest |ours - paper| for which a published number counts as reproduced, by the kind of
#: quantity: clearances [m], times of the extremes [s] (the paper prints 0.1 s), discharge
#: times (relative). An independent implementation of the same equations and parameters
#: agrees far better (model-spec §5: 1e-6 m); these leave room for another integrator and
#: the rounding of the printed values, no more.
TOLERANCES: dict[str, tuple[str, float]] = {
    "clearance": ("absolute", 0.10),  # m
    "time": ("absolute", 0.30),  # s
    "discharge": ("relative", 0.02),  # of the paper's value
}

#: A change counts as "significant" (or "a lot") above, and as "slight" (or "little") below,
#: this fraction of the base case's peak-to-peak clearance (max - min clearance of the run at
#: the base case, phase 0°), in the results being checked.
SIGNIFICANT_FRACTION = 0.10

#: Why our model does not reproduce a published number or claim: key -> (short title,
#: text). The sections of docs/model.md hold the derivations.
REASONS: dict[str, tuple[str, str]] = {
    "discharge": (
        "Table 2 not reproducible (mud discharge)",
        "Table 2 is not reproduced by any dimensionally consistent reading of the whole "
        "fluid column model (Eq. 1, App. A) that we found: ours drains about 7 times slower "
        "(1104.6 s at 3000 m; Table 2 implies a mean speed of 19 m/s from rest). The model "
        "is not tuned to it (docs/model.md §4, 'Not reproduced: Table 2').",
    ),
    "heave_trough": (
        "persistent heave drives the minimum negative",
        "No consistent reading of Eqs. (5)-(8) and (18) that we found reproduces the "
        "paper's minima: the 4.42 m heave at a 20 s period goes on after the disconnection "
        "and drives the clearance negative near the first heave trough (docs/model.md §5, "
        "'Not reproduced: the Fig. 9 minimum and Table 3').",
    ),
    "modal_solution": (
        "the paper's modal solution",
        "The paper's numbers come from its modal solution (Eqs. 9-22), valid for the linear "
        "model only, which conflates the response phase lag with the disconnection phase; "
        "we integrate the equations in time, and no consistent reading we found reproduces "
        "Fig. 9 or Table 3, so the extremes, their times and their ordering differ "
        "(docs/model.md §5, 'Departure' and 'Not reproduced').",
    ),
    "persistent_heave": (
        "heave goes on after disconnection",
        "The tensioner's heave x0(t) goes on after the disconnection (docs/model.md §5): at "
        "the end of the simulated time the riser is still forced and has not settled at the "
        "static elongation.",
    ),
    "resonance": (
        "resonance near π/5",
        "Our base case has its first natural period at 9.54 s (0.66 rad/s, next to π/5; "
        "docs/model.md §5, 'Sanity values'): heave near it amplifies the response, so the "
        "clearance extremes are worst at an interior frequency, not best.",
    ),
    "stiffness": (
        "DAT stiffness response differs",
        "Not reproduced with the linear DAT spring Kt = k·max K_DAT over |xp| ≤ Sp "
        "(docs/model.md §3); the paper's Fig. 14 values come from the same modal solution "
        "as its Fig. 9, which we do not reproduce at K either (docs/model.md §5).",
    ),
    "geometry": (
        "riser geometry response differs",
        "Not reproduced: the riser geometry moves the masses, EA, ΔL, the annulus and the "
        "drag together (model-spec §7), and the paper's Fig. 15 comes from the same modal "
        "solution as its Fig. 9, which we do not reproduce at the base geometry either "
        "(docs/model.md §5).",
    ),
}


@dataclass(frozen=True)
class PublishedValue:
    """One number printed in the paper, for one run of the Section 4.4 sweeps.

    Attributes
    ----------
    key : str
        Unique identifier, e.g. ``"table3.phase_90.min_clearance"``.
    source : str
        Where the paper prints it (``"Fig. 9"``, ``"Table 3"``, ``"Sec. 4.4.3"``).
    output : str
        The metric of our results it corresponds to (``max_clearance``,
        ``time_of_min_clearance``, ``discharge_time``, ...).
    factor : str
        The factor that selects the run; every other factor is at the base case.
    factor_value : float
        Its value [unit of the factor, SI; phase in degrees].
    value : float
        The paper's value [unit].
    unit : str
    tolerance : str
        Key of :data:`TOLERANCES`.
    reason : str
        Key of :data:`REASONS`: why ours differs, shown when it is not reproduced.
    note : str
        Remarks on the transcription (reconstructed signs, ...).
    """

    key: str
    source: str
    output: str
    factor: str
    factor_value: float
    value: float
    unit: str
    tolerance: str
    reason: str
    note: str = ""


@dataclass(frozen=True)
class Check:
    """One test of a claim: ``rule`` applied to ``output`` along the sweep of ``factor``.

    ``params`` are the rule's arguments (see :data:`recoil_uq.report.reproduction.RULES`), e.g.
    ``{"at": 60.0}`` for ``argmax_at``.
    """

    rule: str
    output: str
    factor: str
    params: tuple[tuple[str, Any], ...] = ()

    @property
    def arguments(self) -> dict[str, Any]:
        return dict(self.params)


@dataclass(frozen=True)
class Claim:
    """One qualitative statement of the paper; reproduced when all its checks hold."""

    key: str
    source: str
    text: str
    checks: tuple[Check, ...]
    reason: str
    note: str = ""


# --- the numbers ------------------------------------------------------------------------


def _values() -> tuple[PublishedValue, ...]:
    values: list[PublishedValue] = []

    def add(key, source, output, factor, factor_value, value, reason, note=""):
        unit = METRICS[output].unit
        tolerance = (
            "discharge"
            if output == "discharge_time"
            else "time"
            if output.startswith("time")
            else "clearance"
        )
        values.append(
            PublishedValue(
                key,
                source,
                output,
                factor,
                float(factor_value),
                float(value),
                unit,
                tolerance,
                reason,
                note,
            )
        )

    # Fig. 9 and Sec. 4.3 text: the base case, phase 0°.
    add("fig9.max_clearance", "Fig. 9", "max_clearance", "phase_deg", 0, 7.254, "modal_solution")
    add(
        "fig9.time_of_max_clearance",
        "Fig. 9",
        "time_of_max_clearance",
        "phase_deg",
        0,
        4.8,
        "modal_solution",
    )
    add(
        "fig9.min_clearance",
        "Fig. 9",
        "min_clearance",
        "phase_deg",
        0,
        0.1172,
        "heave_trough",
        "model-spec §5's sanity value −5.858 m used ω = 0.314 rad/s; with "
        "π/10 ours is 5 mm lower (docs/model.md §5, 'Sanity values')",
    )
    add(
        "fig9.time_of_min_clearance",
        "Fig. 9",
        "time_of_min_clearance",
        "phase_deg",
        0,
        9.7,
        "heave_trough",
    )

    # Table 2: discharge time of the mud column vs water depth.
    for depth, time in zip(
        (500, 1000, 1500, 2000, 2500, 3000), (28.0, 54.0, 79.9, 105.8, 131.6, 157.5)
    ):
        add(
            f"table2.depth_{depth}.discharge_time",
            "Table 2",
            "discharge_time",
            "water_depth",
            depth,
            time,
            "discharge",
        )

    # Table 3: extremes per phase at disconnection (model-spec §8).
    phases = range(0, 360, 30)
    max_clearance = (7.25, 10.69, 15.12, 12.79, 12.10, 10.25, 7.22, 9.81, 12.11, 12.90, 12.12, 9.94)
    time_of_max = (4.8, 13.8, 1.4, 26.4, 26.3, 26.1, 24.8, 13.3, 11.5, 9.9, 8.2, 6.5)
    min_clearance = (
        0.12,
        1.67,
        1.67,
        -10.25,
        -9.37,
        -7.02,
        -7.93,
        -3.60,
        -2.34,
        -3.05,
        -2.37,
        -0.67,
    )
    time_of_min = (9.7, 7.9, 14.6, 6.9, 6.6, 5.3, 4.9, 3.3, 24.7, 22.8, 21.4, 20.3)
    for k, phase in enumerate(phases):
        stem = f"table3.phase_{phase}"
        add(
            f"{stem}.max_clearance",
            "Table 3",
            "max_clearance",
            "phase_deg",
            phase,
            max_clearance[k],
            "modal_solution",
        )
        add(
            f"{stem}.time_of_max_clearance",
            "Table 3",
            "time_of_max_clearance",
            "phase_deg",
            phase,
            time_of_max[k],
            "modal_solution",
        )
        note = "sign reconstructed from the text (model-spec §8)" + (
            "; the sign of the 30° row is uncertain" if phase == 30 else ""
        )
        add(
            f"{stem}.min_clearance",
            "Table 3",
            "min_clearance",
            "phase_deg",
            phase,
            min_clearance[k],
            "heave_trough",
            note,
        )
        add(
            f"{stem}.time_of_min_clearance",
            "Table 3",
            "time_of_min_clearance",
            "phase_deg",
            phase,
            time_of_min[k],
            "heave_trough",
        )

    # Sec. 4.4.3: heave amplitude 2.21 -> 13.26 m (times from the text, not in §8).
    text_time = "time from the text of Sec. 4.4.3 (not in model-spec §8)"
    for amplitude, high, low in ((2.21, 6.22, 1.24), (13.26, 18.69, -10.36)):
        stem = f"sec4.4.3.amplitude_{amplitude:g}"
        add(
            f"{stem}.max_clearance",
            "Sec. 4.4.3",
            "max_clearance",
            "heave_amplitude",
            amplitude,
            high,
            "modal_solution",
        )
        add(
            f"{stem}.time_of_max_clearance",
            "Sec. 4.4.3",
            "time_of_max_clearance",
            "heave_amplitude",
            amplitude,
            4.8,
            "modal_solution",
            text_time,
        )
        add(
            f"{stem}.min_clearance",
            "Sec. 4.4.3",
            "min_clearance",
            "heave_amplitude",
            amplitude,
            low,
            "heave_trough",
            "printed as 10.36 m; sign reconstructed (model-spec §8)" if low < 0 else "",
        )
        add(
            f"{stem}.time_of_min_clearance",
            "Sec. 4.4.3",
            "time_of_min_clearance",
            "heave_amplitude",
            amplitude,
            9.7,
            "heave_trough",
            text_time,
        )

    # Sec. 4.4.5: DAT stiffness K -> K/2 (the K values are those of Fig. 9).
    add(
        "sec4.4.5.stiffness_0.5.max_clearance",
        "Sec. 4.4.5",
        "max_clearance",
        "dat_stiffness_factor",
        0.5,
        16.84,
        "stiffness",
    )
    add(
        "sec4.4.5.stiffness_0.5.min_clearance",
        "Sec. 4.4.5",
        "min_clearance",
        "dat_stiffness_factor",
        0.5,
        -7.51,
        "stiffness",
        "printed as 7.51 m; sign reconstructed (model-spec §8)",
    )
    return tuple(values)


#: Every number of model-spec §8, one entry per run and metric.
PUBLISHED_VALUES: tuple[PublishedValue, ...] = _values()


# --- the claims -------------------------------------------------------------------------


def _check(rule: str, output: str, factor: str, **params: Any) -> Check:
    return Check(rule, output, factor, tuple(sorted(params.items())))


_PHASE, _DEPTH, _AMPLITUDE = "phase_deg", "water_depth", "heave_amplitude"
_FREQUENCY, _STIFFNESS = "heave_frequency", "dat_stiffness_factor"
_DIAMETER, _WALL = "riser_outer_diameter", "riser_wall_thickness"
_MAX, _MIN = "max_clearance", "min_clearance"

_SIGNIFICANT_PHASE = (
    _check("range_at_least", _MAX, _PHASE),
    _check("range_at_least", _MIN, _PHASE),
)
_FAVOURABLE_PHASE = (_check("argmax_at", _MIN, _PHASE, at=60.0),)
_DEPTH_RISK = (_check("decreasing", _MIN, _DEPTH),)
_AMPLITUDE_RISK = (_check("decreasing", _MIN, _AMPLITUDE),)
_OPTIMAL_FREQUENCY = (_check("interior_argmax", _MIN, _FREQUENCY),)

#: The qualitative claims, in the order of the paper.
CLAIMS: tuple[Claim, ...] = (
    Claim(
        "sec4.3.final_clearance",
        "Sec. 4.3 (Fig. 9)",
        "The final clearance equals the axial elongation of the riser in static.",
        (
            _check(
                "close_to_output",
                "final_clearance",
                _PHASE,
                at=0.0,
                other="static_elongation",
                fraction=0.10,
            ),
        ),
        "persistent_heave",
        "checked at the end of the simulation: within 10 % of ΔL",
    ),
    Claim(
        "sec4.4.1.significant",
        "Sec. 4.4.1",
        "The phase difference has a significant influence on the recoil response.",
        _SIGNIFICANT_PHASE,
        "modal_solution",
    ),
    Claim(
        "sec4.4.1.largest_max",
        "Sec. 4.4.1",
        "At 60° the riser has the maximum upward displacement (15.12 m at 1.4 s).",
        (_check("argmax_at", _MAX, _PHASE, at=60.0),),
        "modal_solution",
    ),
    Claim(
        "sec4.4.1.smallest_max",
        "Sec. 4.4.1",
        "At 180° it has the minimum upward displacement (7.22 m at 24.8 s).",
        (_check("argmin_at", _MAX, _PHASE, at=180.0),),
        "modal_solution",
    ),
    Claim(
        "sec4.4.1.lowest_min",
        "Sec. 4.4.1",
        "At 90° it has the maximum downward displacement (10.25 m at 6.9 s).",
        (_check("argmin_at", _MIN, _PHASE, at=90.0),),
        "modal_solution",
    ),
    Claim(
        "sec4.4.1.favourable",
        "Sec. 4.4.1",
        "To avoid a collision the most advantageous phase difference is 60° (largest "
        "minimum clearance, 1.67 m at 14.6 s).",
        _FAVOURABLE_PHASE,
        "heave_trough",
        "the paper's own Table 3 has 1.67 m at both 30° and 60°",
    ),
    Claim(
        "sec4.4.2.max_grows",
        "Sec. 4.4.2",
        "With the increase of water depth the maximum clearance gradually increases.",
        (_check("increasing", _MAX, _DEPTH),),
        "modal_solution",
    ),
    Claim(
        "sec4.4.2.above_at_500",
        "Sec. 4.4.2",
        "At 500 m the LMRP always stays above the BOP.",
        (_check("positive_at", _MIN, _DEPTH, at=500.0),),
        "heave_trough",
    ),
    Claim(
        "sec4.4.2.min_falls",
        "Sec. 4.4.2",
        "The minimum clearance gradually decreases as the water depth increases.",
        _DEPTH_RISK,
        "heave_trough",
    ),
    Claim(
        "sec4.4.2.below_at_3000",
        "Sec. 4.4.2",
        "At 3000 m the LMRP vibrates below the BOP.",
        (_check("negative_at", _MIN, _DEPTH, at=3000.0),),
        "heave_trough",
        "contradicts the paper's own Fig. 9 minimum (+0.117 m at 3000 m)",
    ),
    Claim(
        "sec4.4.3.max_grows",
        "Sec. 4.4.3",
        "With the increase of the heave amplitude the maximum clearance increases "
        "(6.22 m at 2.21 m to 18.69 m at 13.26 m).",
        (_check("increasing", _MAX, _AMPLITUDE),),
        "modal_solution",
    ),
    Claim(
        "sec4.4.3.min_falls",
        "Sec. 4.4.3",
        "The minimum clearance decreases from 1.24 m to −10.36 m as the amplitude grows "
        "from 2.21 m to 13.26 m.",
        _AMPLITUDE_RISK,
        "heave_trough",
        "the text says 'both the maximum and the minimum clearance increase' but quotes "
        "a minimum that falls; the sign follows model-spec §8",
    ),
    Claim(
        "sec4.4.3.timing_fixed",
        "Sec. 4.4.3",
        "The moment when the 'peak value' appears does not change with the amplitude "
        "(4.8 s and 9.7 s).",
        (
            _check("spread_at_most", "time_of_max_clearance", _AMPLITUDE, tolerance="time"),
            _check("spread_at_most", "time_of_min_clearance", _AMPLITUDE, tolerance="time"),
        ),
        "modal_solution",
        "unchanged: all times within the time tolerance",
    ),
    Claim(
        "sec4.4.4.max_dips",
        "Sec. 4.4.4",
        "With the increase of the heave frequency the maximum clearance first decreases "
        "and then increases.",
        (_check("interior_argmin", _MAX, _FREQUENCY),),
        "resonance",
    ),
    Claim(
        "sec4.4.4.optimal",
        "Sec. 4.4.4",
        "The minimum clearance first increases and then decreases: there is an optimal "
        "frequency making a collision most unlikely.",
        _OPTIMAL_FREQUENCY,
        "resonance",
    ),
    Claim(
        "sec4.4.5.stiffer_little",
        "Sec. 4.4.5",
        "When the DAT stiffness increases from K to 4K the clearance changes slightly.",
        (
            _check("change_at_most", _MAX, _STIFFNESS, at=4.0, reference=1.0),
            _check("change_at_most", _MIN, _STIFFNESS, at=4.0, reference=1.0),
        ),
        "stiffness",
    ),
    Claim(
        "sec4.4.5.softer_max",
        "Sec. 4.4.5",
        "When the stiffness decreases from K to K/2 the maximum clearance increases a lot "
        "(7.25 m to 16.84 m).",
        (_check("rise_at_least", _MAX, _STIFFNESS, at=0.5, reference=1.0),),
        "stiffness",
    ),
    Claim(
        "sec4.4.5.softer_min",
        "Sec. 4.4.5",
        "... and the minimum clearance decreases a lot (0.12 m to −7.51 m).",
        (_check("fall_at_least", _MIN, _STIFFNESS, at=0.5, reference=1.0),),
        "stiffness",
    ),
    Claim(
        "sec4.4.6.slight",
        "Sec. 4.4.6",
        "The riser geometric size has a slight influence on the clearance.",
        (
            _check("range_at_most", _MAX, _DIAMETER),
            _check("range_at_most", _MIN, _DIAMETER),
            _check("range_at_most", _MAX, _WALL),
            _check("range_at_most", _MIN, _WALL),
        ),
        "geometry",
    ),
    Claim(
        "sec4.4.6.wall",
        "Sec. 4.4.6",
        "At the same outer diameter, the greater the wall thickness, the smaller the "
        "maximum clearance.",
        (_check("decreasing", _MAX, _WALL),),
        "geometry",
    ),
    Claim(
        "sec4.4.6.diameter",
        "Sec. 4.4.6",
        "At the same wall thickness, the larger the outer diameter, the smaller the "
        "maximum clearance.",
        (_check("decreasing", _MAX, _DIAMETER),),
        "geometry",
    ),
    Claim(
        "conclusion.phase_significant",
        "Conclusion (2)",
        "The phase difference has a significant influence on the recoil response.",
        _SIGNIFICANT_PHASE,
        "modal_solution",
        "same rule as Sec. 4.4.1",
    ),
    Claim(
        "conclusion.phase_60",
        "Conclusion (2)",
        "The most favourable phase difference is 60°.",
        _FAVOURABLE_PHASE,
        "heave_trough",
        "same rule as Sec. 4.4.1",
    ),
    Claim(
        "conclusion.depth_risk",
        "Conclusion (2)",
        "The possibility of collision between the LMRP and the BOP increases with water depth ...",
        _DEPTH_RISK,
        "heave_trough",
        "the minimum clearance falls with depth (Sec. 4.4.2)",
    ),
    Claim(
        "conclusion.amplitude_risk",
        "Conclusion (2)",
        "... and with the heave amplitude.",
        _AMPLITUDE_RISK,
        "heave_trough",
        "the minimum clearance falls with amplitude (Sec. 4.4.3)",
    ),
    Claim(
        "conclusion.optimal_frequency",
        "Conclusion (2)",
        "The top tensioner has an optimal heave frequency for an emergency disconnection.",
        _OPTIMAL_FREQUENCY,
        "resonance",
        "same rule as Sec. 4.4.4",
    ),
    Claim(
        "conclusion.stiffness",
        "Conclusion (2)",
        "Measures should prevent the DAT stiffness from decreasing (a softer DAT is less safe).",
        (_check("lower_at", _MIN, _STIFFNESS, at=0.5, reference=1.0),),
        "stiffness",
        "checked as: the minimum clearance at K/2 is below that at K",
    ),
    Claim(
        "conclusion.geometry",
        "Conclusion (2)",
        "A riser with a large diameter and wall thickness is conducive to a safe disconnection.",
        (_check("increasing", _MIN, _DIAMETER), _check("increasing", _MIN, _WALL)),
        "geometry",
        "checked as: the minimum clearance grows with diameter and with wall",
    ),
)


def _self_check() -> None:
    keys = [v.key for v in PUBLISHED_VALUES] + [c.key for c in CLAIMS]
    assert len(keys) == len(set(keys)), "duplicate keys"
    for item in (*PUBLISHED_VALUES, *CLAIMS):
        assert item.reason in REASONS, item.key
    for value in PUBLISHED_VALUES:
        assert value.tolerance in TOLERANCES and math.isfinite(value.value), value.key


_self_check()
