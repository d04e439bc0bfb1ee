"""The rig step around the kernel (model-spec-rig R1-R4): rig data and N−1 before the
dynamics, the settled state and the rig's checks after it.

:func:`rig_constants` turns the rig data and options into the per-sample constants of the
integration (units lost, the lock band, the isolated stiffness, the governing stroke limits,
the start of a pre-release interval) and the outputs known before it (``minimum_tension``,
``unit_dtl``, ...). :func:`rig_outputs` reads the kernel's result-window columns into the
outputs of R4.3-R4.5 and the analytic hang-off of R4.2 (:func:`~recoil_uq.model.physics.
hangoff.settled_state`); :func:`rig_checks` evaluates the table of ``criteria``
(:data:`~recoil_uq.model.metrics.RIG_CHECKS`, or E8's under ``"engineering"``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from recoil_uq.errors import ModelError
from recoil_uq.model.metrics import checks_of
from recoil_uq.model.options import ResolvedOptions
from recoil_uq.model.params import RecoilParameters
from recoil_uq.model.physics.acceptance import acceptance
from recoil_uq.model.physics.anti_recoil import ars_opening
from recoil_uq.model.physics.hangoff import isolated_stiffness, settled_state, unit_loss_statics
from recoil_uq.model.physics.tension import Weights

__all__ = [
    "RigConstants",
    "governing_limits",
    "check_rig_inputs",
    "rig_violations",
    "rig_constants",
    "rig_outputs",
    "rig_checks",
    "NOTES",
]

#: ``end_state_note`` of each reason an end state was not reached (R4.2, R4.3).
NOTES = {
    "arrival": "stroke limit reached before the end state",
    "slipping": "lock slipping at the end of the recoil window",
    "not_engaged": "lock not engaged in the recoil window",
    "late_isolation": "isolation after the recoil window",
    "no_trigger": "trigger never fired",
}


@dataclass(frozen=True)
class RigConstants:
    """Per-sample constants of the rig step for the kernel, arrays over the samples."""

    start: np.ndarray  # t_start: ars_delay < 0 with the "eds" trigger (R3.1), else 0 [s]
    active_units: np.ndarray  # N_act = N_u − units_lost_at_eds (R2.3)
    active_fraction: np.ndarray  # φ = N_act/N_u
    lock_low: np.ndarray  # F_lo [N] (R3.3)
    lock_high: np.ndarray  # F_hi = lock_relief_fraction·unit_dtl·N_act [N]
    isolated_stiffness: np.ndarray  # K_iso of the linear law [N/m] (R3.3)
    limit_down: float  # x_down, the governing lower stroke limit [m] (R1.3)
    limit_up: float  # x_up [m]


def governing_limits(options: ResolvedOptions) -> tuple[float, float]:
    """``(x_down, x_up)``: the tighter of the tensioner stroke and the telescopic joint (R1.3)."""
    low, high = options.stroke_limits or (-np.inf, np.inf)
    joint = options.telescopic_joint_stroke if options.force_balance else None
    if joint is None:
        return float(low), float(high)
    return float(max(low, joint[0])), float(min(high, joint[1]))


def check_rig_inputs(options: ResolvedOptions, parameters: RecoilParameters) -> None:
    """The rig rules that involve both an option and a parameter (R1.1, R2.3): raise before
    any work."""
    if not options.force_balance:
        return
    units = parameters.tensioner_units
    if not 0 <= options.units_lost_at_eds < units:
        raise ModelError(
            f"units_lost_at_eds = {options.units_lost_at_eds}: allowed: 0 <= units_lost_at_eds "
            f"< tensioner_units = {units:g} (R2.3)"
        )
    low = (options.stroke_limits or (-np.inf, np.inf))[0]
    volume = parameters.accumulator_gas_volume
    if options.anti_recoil and not volume + parameters.rod_end_area * low > 0.0:
        raise ModelError(
            f"accumulator_gas_volume = {volume:g} m3: the accumulator must hold the oil of the "
            f"down-stroke, accumulator_gas_volume + rod_end_area·s_down > 0, i.e. "
            f"> {-parameters.rod_end_area * low:g} m3 with stroke_limits s_down = {low:g} m (R1.1)"
        )


def rig_violations(factors, options: ResolvedOptions, parameters: RecoilParameters) -> np.ndarray:
    """Per-sample reason ('' when fine) for an ``ars_delay`` the rig cannot have (R9): more
    negative than ``max_arm_time``, or negative with a trigger other than "eds"."""
    delay = factors["ars_delay"]
    reasons = np.full(delay.shape, "", dtype=object)
    if not (options.force_balance and options.anti_recoil):
        return reasons
    arm = parameters.max_arm_time
    reasons[delay < -arm] = (
        f"invalid input: ars_delay must be >= -max_arm_time = {-arm:g} s (armed at most "
        "max_arm_time before unlatch, R3.1)"
    )
    if options.ars_trigger != "eds":
        reasons[(delay < 0.0) & (reasons == "")] = (
            f"invalid input: ars_delay must be >= 0 s with ars_trigger = "
            f"{options.ars_trigger!r} (a valve lag after the trigger, R3.1)"
        )
    return reasons


def rig_constants(
    factors,
    setting,
    stiffness,
    precharge,
    weight: Weights,
    minimum_tension,
    dynamic_tension_limit,
    options: ResolvedOptions,
    parameters: RecoilParameters,
):
    """The rig step's constants of the samples and its outputs known before the dynamics.

    Returns ``(RigConstants, fixed)``, ``fixed`` the outputs ``minimum_tension``,
    ``overpull_after_eds``, ``unit_dtl``, ``lock_relief_force``, ``ars_opening``,
    ``active_units``,
    ``stroke_limit_up/down`` and ``rig_data_fallbacks`` (R1-R3, R9).
    """
    p = parameters
    units = p.tensioner_units
    active = units - options.units_lost_at_eds
    phi = active / units
    unit_dtl = dynamic_tension_limit / units
    lock_high = p.lock_relief_fraction * unit_dtl * active
    down, up = governing_limits(options)
    delay = factors["ars_delay"]
    armed_early = options.anti_recoil and options.ars_trigger == "eds"
    start = np.where(delay < 0.0, delay, 0.0) if armed_early else np.zeros_like(setting)
    fallback = "dtl" if options.dynamic_tension_limit == "derived" else ""
    n = setting.shape
    constants = RigConstants(
        start=start,
        active_units=np.full(n, float(active)),
        active_fraction=np.full(n, phi),
        lock_low=np.full(n, p.lock_floor_force),
        lock_high=lock_high,
        isolated_stiffness=isolated_stiffness(stiffness, precharge, p.accumulator_gas_volume, p),
        limit_down=down,
        limit_up=up,
    )
    fixed = {
        "minimum_tension": minimum_tension,
        "overpull_after_eds": unit_loss_statics(setting, weight.total, stiffness, phi).overpull,
        "unit_dtl": unit_dtl,
        "lock_relief_force": lock_high,
        "ars_opening": ars_opening(factors["ars_orifice_diameter"], p.full_bore_diameter),
        "active_units": constants.active_units,
        "stroke_limit_up": np.full(n, up),
        "stroke_limit_down": np.full(n, down),
        "rig_data_fallbacks": np.full(n, fallback, dtype=object),
    }
    return constants, fixed


def _trigger_margin(batch, options: ResolvedOptions, outputs) -> np.ndarray:
    """``trigger_margin_connected`` (R3.1): the threshold minus the connected stroke response
    ``max|ẋ0|/(1 + 2K/Kr)`` or ``max|x0|/(1 + 2K/Kr)``; NaN for the "eds" trigger. A regular
    heave's maxima are ``Aω`` and ``A`` (not the run's, which a short run would miss), an
    irregular heave's those of the run."""
    response = 1.0 + 2.0 * batch.top_stiffness / batch.riser_stiffness
    if not options.anti_recoil or options.ars_trigger == "eds":
        return np.full(batch.size, np.nan)
    heave = batch.heave
    regular = heave.amplitude.ndim == 1
    if options.ars_trigger == "velocity":
        rate = heave.amplitude * heave.frequency if regular else outputs["max_heave_rate"]
        return options.ars_trigger_velocity - rate / response
    largest = heave.amplitude if regular else outputs["max_heave"]
    return options.ars_trigger_stroke - largest / response


def rig_outputs(o, batch, options: ResolvedOptions, parameters: RecoilParameters) -> dict:
    """The outputs of R3-R4 from the kernel's result columns ``o`` (name -> array, the
    columns of :mod:`recoil_uq.model.kernel.layout` in lower case) and the batch."""
    window = options.recoil_window
    arrival = o["time_arrival"]
    arrived = arrival <= window  # NaN (no arrival) compares False
    result_end = np.fmin(window, arrival)
    top = (o["arrival_up"] == 1.0) & arrived
    speed = np.where(top, np.abs(o["arrival_slope"]), 0.0)
    fall = o["time_fall"]
    turned = fall < result_end
    tensions = np.stack([o["w_min_t1"], o["w_min_t2"], o["w_min_tl"]])
    times = np.stack([o["w_time_min_t1"], o["w_time_min_t2"], o["w_time_min_tl"]])
    lowest = np.argmin(np.where(np.isnan(tensions), np.inf, tensions), axis=0)
    pick = np.arange(batch.size)
    depth_share = np.array([1.0 / 3.0, 2.0 / 3.0, 1.0])
    out = {
        "trigger_margin_connected": _trigger_margin(batch, options, o),
        "time_of_ars_trigger": o["time_trigger"],
        "time_of_ars_closure": o["time_closure"],
        "time_of_isolation": o["time_isolation"],
        "isolation_piston_displacement": o["xp_isolation"],
        "time_of_lock": o["time_lock"],
        "lock_piston_displacement": o["xp_lock"],
        "lock_piston_displacement_last": o["xp_lock_last"],
        "lock_slips": o["lock_slips"],
        "top_out_arrival": top,
        "time_of_top_out": np.where(top, arrival, np.nan),
        "top_out_speed": speed,
        "top_out_energy": 0.5 * batch.masses.sum(axis=0) * speed**2,
        "max_ring_up_velocity": o["w_max_v1"],
        "max_unit_force": o["w_max_unit_force"],
        "min_clearance_rig": np.where(turned, o["w_min_clearance"], o["w_end_clearance"]),
        "lowest_piston_displacement_rig": o["w_min_xp"],
        "min_tensioner_force_rig": o["w_min_demand"],
        "max_lmrp_up_velocity_rig": o["w_max_v3"],
        "min_effective_tension_L3": o["w_min_t1"],
        "min_effective_tension_2L3": o["w_min_t2"],
        "min_effective_tension_LMRP": o["w_min_tl"],
        "min_effective_tension_rig": tensions[lowest, pick],
        "time_of_min_effective_tension_rig": times[lowest, pick],
        "depth_of_min_effective_tension_rig": batch.water_depth * depth_share[lowest],
        "simulated_end_mean_xp": o["end_mean_xp"],
    }
    out.update(_settled(o, batch, arrived, options, parameters))
    return out


def _settled(o, batch, arrived, options: ResolvedOptions, parameters: RecoilParameters) -> dict:
    """The analytic settled (hang-off) state of R4.2 per sample, by the end state each
    sample settles in, with ``end_state_reached`` and ``end_state_note``."""
    from recoil_uq.model.kernel.layout import MODE_LOCKED  # the kernel's mode codes

    n = batch.size
    window = options.recoil_window
    end_state = options.ars_end_state if options.anti_recoil else "none"
    triggered = ~np.isnan(o["time_closure"]) if options.anti_recoil else np.zeros(n, bool)
    engaged = (o["time_lock"] <= window) if end_state == "lock" else np.zeros(n, bool)
    locked = engaged & (o["mode_at_window"] == MODE_LOCKED) & ~arrived
    isolated = (o["time_isolation"] <= window) if end_state == "isolate" else np.zeros(n, bool)
    kind = np.where(engaged, "lock", np.where(isolated, "isolate", "none")).astype(object)
    note = np.full(n, "", dtype=object)
    note[arrived] = NOTES["arrival"]
    fresh = note == ""
    note[engaged & ~locked & fresh] = NOTES["slipping"]
    if end_state != "none":
        soft = ~engaged & ~isolated & fresh
        note[soft & ~triggered] = NOTES["no_trigger"]
        late = NOTES["not_engaged"] if end_state == "lock" else NOTES["late_isolation"]
        note[soft & triggered] = late
    reached = note == ""

    common = (
        batch.masses,
        batch.riser_stiffness,
        batch.weight,
        -batch.elongation,
        batch.settled_amplitude(),
        batch.settled_frequency,
    )
    soft = dict(
        spring=batch.spring(options.dat_model == "nonlinear"),
        parameters=parameters,
        active_fraction=batch.rig.active_fraction,
        ars_coefficient=np.where(triggered, batch.valve, 0.0),
        direction=options.ars_direction,
    )
    fields = settled_state("none", *common, **soft)._asdict()
    if isolated.any():
        state = settled_state(
            "isolate",
            *common,
            **soft,
            isolation_stroke=np.nan_to_num(o["xp_isolation"]),
            accumulator_volume=parameters.accumulator_gas_volume,
        )
        _take(fields, state._asdict(), isolated)
    if engaged.any():
        state = settled_state("lock", *common, lock_stroke=np.nan_to_num(o["xp_lock_last"]))
        _take(fields, state._asdict(), engaged)
        slipping = engaged & ~locked
        for name, values in fields.items():
            if name != "near_resonance":
                values[slipping] = np.nan
        fields["near_resonance"][slipping] = False
    xp, amplitude = fields["piston_displacement"], fields["stroke_amplitude"]
    upper = _upper_side(xp, amplitude, batch.rig.limit_up, batch.rig.limit_down)
    band_min, band_max = fields["reaction_min"], fields["reaction_max"]
    lower = _lower_side(band_min, band_max, batch.rig.lock_low, batch.rig.lock_high)
    return {
        "settled_end_state": kind,
        "end_state_reached": reached,
        "end_state_note": note,
        "settled_piston_displacement": xp,
        "settled_stroke_amplitude": amplitude,
        "settled_stroke_amplitude_undamped": fields["stroke_amplitude_undamped"],
        "settled_near_resonance": fields["near_resonance"],
        "settled_clearance_mean": fields["clearance_mean"],
        "settled_clearance_amplitude": fields["clearance_amplitude"],
        "settled_reaction_min": fields["reaction_min"],
        "settled_reaction_max": fields["reaction_max"],
        "settled_clearance_min": fields["clearance_mean"] - fields["clearance_amplitude"],
        "settled_stroke_extreme": np.where(
            reached, np.where(upper, xp + amplitude, xp - amplitude), np.nan
        ),
        "settled_reaction_extreme": np.where(
            kind == "lock", np.where(lower, band_min, band_max), np.nan
        ),
    }


def _upper_side(xp, amplitude, up, down) -> np.ndarray:
    """Whether the settled stroke ``xp ± amplitude`` is nearer the upper limit (R4.3)."""
    return up - xp - amplitude <= xp - amplitude - down


def _lower_side(band_min, band_max, low, high) -> np.ndarray:
    """Whether the settled lock reaction is nearer the band's lower edge (R4.3)."""
    return band_min - low <= high - band_max


def _take(fields: dict, other: dict, where: np.ndarray) -> None:
    """Overwrite ``fields`` with ``other`` where ``where``."""
    for name, values in fields.items():
        fields[name] = np.where(where, other[name], values)


def rig_checks(outputs, options: ResolvedOptions, parameters: RecoilParameters) -> dict:
    """``limit_/margin_/pass_<k>``, ``safe`` and ``failed_checks`` of the table of
    ``options.criteria`` (R4.3, or E8's, R1.5) from the per-sample ``outputs``."""
    table = checks_of(options.criteria)
    limits = {
        name: check.limit(options, outputs) for name, check in table.items() if check.margin_sign
    }
    signs, applicable = {}, {}
    if options.criteria == "rig":
        setting = outputs["top_tension"]
        low = outputs["minimum_tension"]
        high = parameters.setting_dtl_fraction * outputs["dynamic_tension_limit"]
        lower = setting - low <= high - setting
        limits["tension_setting"] = np.where(lower, low, high)
        signs["tension_setting"] = np.where(lower, 1.0, -1.0)

        # settled_stroke: xp_set ± a_p nearer its limit, against it less the margin
        up, down = outputs["stroke_limit_up"], outputs["stroke_limit_down"]
        margin = options.settled_stroke_margin
        upper = _upper_side(
            outputs["settled_piston_displacement"], outputs["settled_stroke_amplitude"], up, down
        )
        limits["settled_stroke"] = np.where(upper, up - margin, down + margin)
        signs["settled_stroke"] = np.where(upper, -1.0, 1.0)

        # settled_lock: the settled reaction nearer its band edge, for the settled lock only
        low, high = parameters.lock_floor_force, outputs["lock_relief_force"]
        lower = _lower_side(
            outputs["settled_reaction_min"], outputs["settled_reaction_max"], low, high
        )
        limits["settled_lock"] = np.where(lower, low, high)
        signs["settled_lock"] = np.where(lower, 1.0, -1.0)
        applicable["settled_lock"] = outputs["settled_end_state"] == "lock"
    values = {check.value: outputs[check.value] for check in table.values()}
    return acceptance(values, limits, table, signs=signs, applicable=applicable)
