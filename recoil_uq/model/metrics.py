"""The one table of per-sample outputs: name, unit, long name, short label, what a study may do.

The solver writes the ``units`` and ``long_name`` attributes from it, study files accept the
``analysable`` ones as outputs, the reports and the reproduction page label tables and figures
with ``label``, and ``recoil-uq simulate`` prints the table in its order. Add an output here
and everything else sees it.

The acceptance checks (model-spec-engineering E8) are one table too, :data:`ACCEPTANCE_CHECKS`:
one :class:`AcceptanceCheck` record per check gives its value output, margin sign, limit and
meaning; the solver computes the checks from it, the settings analysis and the reports read
their names and order from it, and each check adds its ``limit_<k>``, ``margin_<k>`` and
``pass_<k>`` outputs to :data:`METRICS`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "Metric",
    "METRICS",
    "ANALYSABLE_METRICS",
    "AcceptanceCheck",
    "ACCEPTANCE_CHECKS",
    "CHECKS",
    "RIG_CHECKS",
    "CHECK_TABLES",
    "checks_of",
    "label_of",
    "metrics_of",
    "succeeded",
]


@dataclass(frozen=True)
class Metric:
    """One per-sample output of :func:`recoil_uq.simulate`.

    ``kind`` is "scalar" (a float per sample, NaN for a failed sample), "flag" (a bool per
    sample), "text" (a string per sample) or "per_mode" (a float per sample and mode).
    ``analysable``: a study may name it in ``outputs`` (sensitivity indices, statistics).
    ``scope``: "paper" (the paper's formulation only), "both" or "force_balance" (only
    ``formulation="force_balance"`` returns it). ``event``: NaN when the event it times does not
    happen (a stroke-out, a re-contact), so NaN is no failure.
    """

    unit: str
    long_name: str
    label: str
    kind: str = "scalar"
    analysable: bool = True
    scope: str = "both"
    event: bool = False


#: Every per-sample output, in the order ``recoil-uq simulate`` prints them.
METRICS: dict[str, Metric] = {
    "max_clearance": Metric("m", "maximum clearance LMRP-BOP", "max clearance"),
    "time_of_max_clearance": Metric("s", "time of maximum clearance", "time of max clearance"),
    # the fall-back minimum: after the LMRP first stops rising (model-spec §6)
    "min_clearance": Metric("m", "minimum clearance LMRP-BOP", "min clearance"),
    "time_of_min_clearance": Metric("s", "time of minimum clearance", "time of min clearance"),
    "final_clearance": Metric(
        "m", "clearance LMRP-BOP at the end of the simulation", "final clearance"
    ),
    "collision": Metric(
        "1",
        "minimum clearance below the collision margin (collision)",
        "collision",
        kind="flag",
        analysable=False,
    ),
    "static_elongation": Metric(
        "m", "static elongation of the riser before disconnection (Eq. C-3)", "static elongation ΔL"
    ),
    "discharge_time": Metric("s", "time for the mud column to empty", "discharge time"),
    "max_piston_displacement": Metric(
        "m", "largest tensioner piston displacement |xp|", "max |xp|"
    ),
    "max_lmrp_velocity": Metric("m/s", "largest LMRP speed |du3/dt|", "max LMRP speed"),
    # the vessel heave (seastate-spec §4.3), in both heave modes
    "significant_heave": Metric(
        "m",
        "significant heave of the realisation 4 sqrt(m0) (2 sqrt(2) A for regular heave)",
        "significant heave",
    ),
    "heave_zero_crossing_period": Metric(
        "s", "mean zero-crossing period of the heave 2 pi sqrt(m0/m2)", "heave zero-crossing period"
    ),
    "heave_at_disconnect": Metric("m", "heave x0 at the disconnection", "heave at disconnect"),
    "heave_velocity_at_disconnect": Metric(
        "m/s", "heave velocity dx0/dt at the disconnection", "heave velocity at disconnect"
    ),
    "max_heave": Metric("m", "largest heave |x0| over the simulation", "max |x0|"),
    "tensioner_stiffness": Metric(
        "N/m",
        "linear DAT stiffness Kt (nonlinear model: at xp = 0)",
        "DAT stiffness",
        analysable=False,
    ),
    "natural_period": Metric(
        "s",
        "natural period of the linear model",
        "natural period",
        kind="per_mode",
        analysable=False,
    ),
    # model-spec-engineering E9.4, both formulations
    "highest_piston_displacement": Metric(
        "m", "maximum of the piston displacement xp (signed)", "max xp"
    ),
    "time_of_highest_piston_displacement": Metric(
        "s", "time of the maximum of xp", "time of max xp"
    ),
    "lowest_piston_displacement": Metric(
        "m", "minimum of the piston displacement xp (signed)", "min xp"
    ),
    "time_of_lowest_piston_displacement": Metric(
        "s", "time of the minimum of xp", "time of min xp"
    ),
    "initial_piston_displacement": Metric("m", "piston displacement xp at disconnection", "xp(0)"),
    "stroke_out": Metric(
        "1", "the piston reached a stroke limit (E4.4)", "stroke-out", kind="flag", analysable=False
    ),
    "time_of_stroke_out": Metric(
        "s",
        "first time xp reaches a stroke limit",
        "time of stroke-out",
        analysable=False,
        event=True,
    ),
    "stroke_out_speed": Metric(
        "m/s",
        "piston speed |dxp/dt| at the stroke-out",
        "stroke-out speed",
        analysable=False,
        event=True,
    ),
    "time_of_recontact": Metric(
        "s",
        "first time the LMRP falls back to the BOP (E8)",
        "time of re-contact",
        analysable=False,
        event=True,
    ),
    "recontact_speed": Metric(
        "m/s",
        "LMRP downward speed at the re-contact",
        "re-contact speed",
        analysable=False,
        event=True,
    ),
    "max_lmrp_up_velocity": Metric(
        "m/s", "maximum upward LMRP velocity du3/dt (signed)", "max LMRP up velocity"
    ),
    "time_of_max_lmrp_up_velocity": Metric(
        "s", "time of the maximum upward LMRP velocity", "time of max LMRP up velocity"
    ),
    "time_of_first_fall": Metric(
        "s",
        "first time the LMRP turns down (start of the fall-back search)",
        "time of first fall",
        analysable=False,
        event=True,
    ),
    # force balance only (E9.4)
    "top_tension": Metric(
        "N", "tension setting T_set at mid-stroke (E2.3)", "tension setting", scope="force_balance"
    ),
    "reference_top_tension": Metric(
        "N",
        "reference top tension T_ref (E2.2)",
        "reference tension",
        analysable=False,
        scope="force_balance",
    ),
    "dynamic_tension_limit": Metric(
        "N", "dynamic tension limit DTL (E2.4)", "DTL", analysable=False, scope="force_balance"
    ),
    "overpull": Metric(
        "N", "setting overpull R = T_set − W_tot (E2.5)", "overpull", scope="force_balance"
    ),
    "release_force": Metric(
        "N", "connector force R0 at disconnection (E5)", "release force", scope="force_balance"
    ),
    "lift_off": Metric(
        "1",
        "release force positive: the LMRP can leave the BOP",
        "lift-off",
        kind="flag",
        analysable=False,
        scope="force_balance",
    ),
    "equilibrium_piston_displacement": Metric(
        "m",
        "piston displacement at the equilibrium after disconnection (E5)",
        "xp at equilibrium",
        scope="force_balance",
    ),
    "equilibrium_clearance": Metric(
        "m",
        "clearance at the equilibrium after disconnection (E5)",
        "clearance at equilibrium",
        scope="force_balance",
    ),
    "max_tensioner_force": Metric(
        "N", "maximum delivered tensioner force F_T", "max tensioner force", scope="force_balance"
    ),
    "time_of_max_tensioner_force": Metric(
        "s",
        "time of the maximum tensioner force",
        "time of max tensioner force",
        scope="force_balance",
    ),
    "min_tensioner_force": Metric(
        "N",
        "minimum tensioner force F_gas + F_v before the floor",
        "min tensioner force",
        scope="force_balance",
    ),
    "time_of_min_tensioner_force": Metric(
        "s",
        "time of the minimum tensioner force",
        "time of min tensioner force",
        scope="force_balance",
    ),
    "min_effective_tension": Metric(
        "N",
        "minimum effective tension of the two springs (E7)",
        "min effective tension",
        scope="force_balance",
    ),
    "time_of_min_effective_tension": Metric(
        "s",
        "time of the minimum effective tension",
        "time of min effective tension",
        scope="force_balance",
    ),
    "depth_of_min_effective_tension": Metric(
        "m",
        "depth of the minimum effective tension",
        "depth of min effective tension",
        analysable=False,
        scope="force_balance",
    ),
    "connected_effective_tension": Metric(
        "N",
        "effective tension at the LMRP of the connected riser (E7.4)",
        "connected effective tension",
        scope="force_balance",
    ),
    "ars_coefficient": Metric(
        "N s2/m2",
        "anti-recoil valve coefficient c_res (E6.1)",
        "ARS coefficient",
        analysable=False,
        scope="force_balance",
    ),
    "ars_energy": Metric(
        "J",
        "energy taken out by the valve and the cavitation floor (E6.6)",
        "ARS energy",
        scope="force_balance",
    ),
    # model-spec-rig R1-R4, R9: rig data, N-1, the anti-recoil hardware, the two windows
    "minimum_tension": Metric(
        "N",
        "RP 16Q minimum top tension with one unit out T_min (rig R2.1)",
        "T_min",
        scope="force_balance",
    ),
    "overpull_after_eds": Metric(
        "N",
        "overpull after the EDS with the units that carry load R' = phi T_set - W_tot (R2.3)",
        "overpull after EDS",
        scope="force_balance",
    ),
    "unit_dtl": Metric(
        "N",
        "dynamic tension limit of one tensioner unit DTL/N_u (R1.2)",
        "unit DTL",
        analysable=False,
        scope="force_balance",
    ),
    "lock_relief_force": Metric(
        "N",
        "relief force of the locked cylinders F_hi (R3.3)",
        "lock relief F_hi",
        analysable=False,
        scope="force_balance",
    ),
    "ars_opening": Metric(
        "%",
        "throttle opening (d_o/d_full)² of a full-bore valve full_bore_diameter (R1.4)",
        "ARS opening",
        analysable=False,
        scope="force_balance",
    ),
    "active_units": Metric(
        "1",
        "tensioner units carrying load after the EDS N_act (R2.3)",
        "active units",
        analysable=False,
        scope="force_balance",
    ),
    "stroke_limit_up": Metric(
        "m",
        "governing upper stroke limit x_up, tensioner and telescopic joint (R1.3)",
        "stroke limit up",
        analysable=False,
        scope="force_balance",
    ),
    "stroke_limit_down": Metric(
        "m",
        "governing lower stroke limit x_down, tensioner and telescopic joint (R1.3)",
        "stroke limit down",
        analysable=False,
        scope="force_balance",
    ),
    "trigger_margin_connected": Metric(
        "",
        "ARS trigger threshold minus the connected heave's stroke response (R3.1; m/s or m)",
        "trigger margin connected",
        analysable=False,
        scope="force_balance",
        event=True,
    ),
    "time_of_ars_trigger": Metric(
        "s",
        "time the velocity or stroke trigger fired (R3.1)",
        "time of ARS trigger",
        analysable=False,
        scope="force_balance",
        event=True,
    ),
    "time_of_ars_closure": Metric(
        "s",
        "start of the valve's closure t_c (R3.1)",
        "time of ARS closure",
        analysable=False,
        scope="force_balance",
        event=True,
    ),
    "time_of_isolation": Metric(
        "s",
        "time of the APV isolation t_i (R3.3)",
        "time of isolation",
        analysable=False,
        scope="force_balance",
        event=True,
    ),
    "isolation_piston_displacement": Metric(
        "m",
        "stroke at the APV isolation x_i (R3.3)",
        "xp at isolation",
        scope="force_balance",
        event=True,
    ),
    "time_of_lock": Metric(
        "s",
        "time of the lock's first engagement (R3.4)",
        "time of lock",
        analysable=False,
        scope="force_balance",
        event=True,
    ),
    "lock_piston_displacement": Metric(
        "m",
        "stroke held at the lock's first engagement x_L (R3.4)",
        "xp at lock",
        scope="force_balance",
        event=True,
    ),
    "lock_piston_displacement_last": Metric(
        "m",
        "stroke held at the last engagement in the result window (R3.4)",
        "xp at last lock",
        scope="force_balance",
        event=True,
    ),
    "lock_slips": Metric(
        "1",
        "entries of the lock into a slip in the result window (R3.4)",
        "lock slips",
        analysable=False,
        scope="force_balance",
    ),
    "top_out_arrival": Metric(
        "1",
        "the first stroke-limit arrival is at x_up within the recoil window (R4.3)",
        "top-out arrival",
        kind="flag",
        analysable=False,
        scope="force_balance",
    ),
    "time_of_top_out": Metric(
        "s",
        "time of the top-out arrival (R4.3)",
        "time of top-out",
        analysable=False,
        scope="force_balance",
        event=True,
    ),
    "top_out_speed": Metric(
        "m/s",
        "stroke speed at the top-out arrival, 0 without one (R4.3)",
        "top-out speed",
        scope="force_balance",
    ),
    "top_out_energy": Metric(
        "J",
        "kinetic energy of the whole riser at the top-out speed (R4.3)",
        "top-out energy",
        scope="force_balance",
    ),
    "max_ring_up_velocity": Metric(
        "m/s",
        "maximum upward tension-ring velocity du1/dt in the result window (R4.3)",
        "max ring up velocity",
        scope="force_balance",
    ),
    "max_unit_force": Metric(
        "N",
        "maximum tensioner force per active unit in the result window (R4.4)",
        "max unit force",
        scope="force_balance",
    ),
    "min_clearance_rig": Metric(
        "m",
        "fall-back minimum clearance in the result window (R4.3)",
        "min clearance (rig)",
        scope="force_balance",
    ),
    "lowest_piston_displacement_rig": Metric(
        "m",
        "minimum stroke xp up to the recoil window or the first top-out (R4.3)",
        "min xp (rig)",
        scope="force_balance",
    ),
    "min_tensioner_force_rig": Metric(
        "N",
        "minimum demanded tensioner force in the result window (R4.3)",
        "min tensioner force (rig)",
        scope="force_balance",
    ),
    "max_lmrp_up_velocity_rig": Metric(
        "m/s",
        "maximum upward LMRP velocity in the result window (R4.3)",
        "max LMRP up velocity (rig)",
        scope="force_balance",
    ),
    "min_effective_tension_L3": Metric(
        "N",
        "minimum effective tension at L/3 in the result window (R4.5)",
        "min T_eff at L/3",
        scope="force_balance",
    ),
    "min_effective_tension_2L3": Metric(
        "N",
        "minimum effective tension at 2L/3 in the result window (R4.5)",
        "min T_eff at 2L/3",
        scope="force_balance",
    ),
    "min_effective_tension_LMRP": Metric(
        "N",
        "minimum effective tension at the LMRP connector in the result window (R4.5)",
        "min T_eff at the LMRP",
        scope="force_balance",
    ),
    "min_effective_tension_rig": Metric(
        "N",
        "minimum effective tension at L/3, 2L/3 and the LMRP in the result window (R4.5)",
        "min effective tension (rig)",
        scope="force_balance",
    ),
    "time_of_min_effective_tension_rig": Metric(
        "s",
        "time of the rig's minimum effective tension (R4.5)",
        "time of min effective tension (rig)",
        analysable=False,
        scope="force_balance",
    ),
    "depth_of_min_effective_tension_rig": Metric(
        "m",
        "depth of the rig's minimum effective tension (R4.5)",
        "depth of min effective tension (rig)",
        analysable=False,
        scope="force_balance",
    ),
    "settled_end_state": Metric(
        "",
        "end state of the settled hang-off: none, isolate or lock (R4.2)",
        "settled end state",
        kind="text",
        analysable=False,
        scope="force_balance",
    ),
    "end_state_reached": Metric(
        "1",
        "the end state settled in the recoil window without a stroke-limit arrival (R4.2)",
        "end state reached",
        kind="flag",
        analysable=False,
        scope="force_balance",
    ),
    "end_state_note": Metric(
        "",
        "why the end state was not reached ('' when it was) (R4.2)",
        "end state note",
        kind="text",
        analysable=False,
        scope="force_balance",
    ),
    "settled_piston_displacement": Metric(
        "m",
        "stroke of the settled hang-off xp_set (R4.2)",
        "settled xp",
        scope="force_balance",
        event=True,
    ),
    "settled_stroke_amplitude": Metric(
        "m",
        "stroke heave amplitude of the settled hang-off a_p, damped (R4.2)",
        "settled stroke amplitude",
        scope="force_balance",
        event=True,
    ),
    "settled_stroke_amplitude_undamped": Metric(
        "m",
        "stroke heave amplitude of the settled hang-off without the valve (R4.2)",
        "settled stroke amplitude (undamped)",
        scope="force_balance",
        event=True,
    ),
    "settled_near_resonance": Metric(
        "1",
        "the heave period is near the settled system's fundamental period (R4.2)",
        "settled near resonance",
        kind="flag",
        analysable=False,
        scope="force_balance",
    ),
    "settled_clearance_mean": Metric(
        "m",
        "mean LMRP clearance of the settled hang-off c_set (R4.2)",
        "settled clearance",
        scope="force_balance",
        event=True,
    ),
    "settled_clearance_amplitude": Metric(
        "m",
        "LMRP heave amplitude of the settled hang-off a_c (R4.2)",
        "settled clearance amplitude",
        scope="force_balance",
        event=True,
    ),
    "settled_reaction_min": Metric(
        "N",
        "lower edge of the settled lock reaction band (R4.2; NaN unless locked)",
        "settled reaction min",
        scope="force_balance",
        event=True,
    ),
    "settled_reaction_max": Metric(
        "N",
        "upper edge of the settled lock reaction band (R4.2; NaN unless locked)",
        "settled reaction max",
        scope="force_balance",
        event=True,
    ),
    "settled_stroke_extreme": Metric(
        "m",
        "settled stroke xp_set +- a_p nearer its limit (R4.3; NaN if not reached)",
        "settled stroke extreme",
        scope="force_balance",
        event=True,
    ),
    "settled_clearance_min": Metric(
        "m",
        "lowest settled clearance c_set - a_c (R4.3)",
        "settled clearance min",
        scope="force_balance",
        event=True,
    ),
    "settled_reaction_extreme": Metric(
        "N",
        "settled lock reaction nearer its band edge (R4.3; NaN unless locked)",
        "settled reaction extreme",
        scope="force_balance",
        event=True,
    ),
    "simulated_end_mean_xp": Metric(
        "m",
        "mean stroke over the last heave period of the run (R4.2 diagnostic)",
        "end mean xp",
        analysable=False,
        scope="force_balance",
        event=True,
    ),
    "rig_data_fallbacks": Metric(
        "",
        "rig data taken from a documented fallback instead of the rig ('dtl') (R1.2)",
        "rig data fallbacks",
        kind="text",
        analysable=False,
        scope="force_balance",
    ),
}


@dataclass(frozen=True)
class AcceptanceCheck:
    """One acceptance check: a per-sample value against a limit (model-spec-engineering E8).

    ``name`` is the check ``k`` (its outputs are ``limit_<k>``, ``margin_<k>``, ``pass_<k>``).
    ``value`` is the output it checks (a :data:`METRICS` name; the check has its unit).
    ``margin_sign``: +1 for a lower bound (margin = value − limit), −1 for an upper bound
    (margin = limit − value), 0 for a window of two bounds, where the solver gives per sample
    the bound that governs and its sign (:func:`recoil_uq.model.rig.rig_checks`); a margin
    >= 0 passes. The limit of a run is set by the solver
    option ``limit_option``, whose default is its rule's
    (:data:`~recoil_uq.model.options.OPTION_RULES`): the option's resolved value, one end
    ``limit_end`` (0: s_down, 1: s_up) of a pair option, or, where the default is per sample,
    the output ``limit_output``.
    ``meaning``: what passing means, one sentence with its source (lower case, no full stop:
    the report joins them).
    """

    name: str
    value: str
    margin_sign: float
    limit_option: str
    meaning: str
    limit_end: int | None = None
    limit_output: str | None = None

    @property
    def unit(self) -> str:
        """The unit of the value, the limit and the margin."""
        return METRICS[self.value].unit

    def limit(self, options, outputs):
        """The limit of each run, from the resolved options
        (:class:`~recoil_uq.model.options.ResolvedOptions`) or, with ``limit_output``, the
        per-sample ``outputs`` of the run."""
        if self.limit_output is not None:
            return outputs[self.limit_output]
        limit = getattr(options, self.limit_option)
        return limit if self.limit_end is None else limit[self.limit_end]


def _check_table(*checks: AcceptanceCheck) -> dict[str, AcceptanceCheck]:
    """A table of checks by name, in the given order (the order of ``failed_checks``)."""
    return {check.name: check for check in checks}


#: The acceptance checks of model-spec-engineering E8, in table order.
ACCEPTANCE_CHECKS: dict[str, AcceptanceCheck] = _check_table(
    AcceptanceCheck(
        "clearance",
        "min_clearance",
        1.0,
        "clearance_margin",
        "the LMRP stays above the BOP by the clearance margin at its fall-back minimum "
        "(E8, the margin a guess [G], practice 1–3 m)",
    ),
    AcceptanceCheck(
        "stroke_up",
        "highest_piston_displacement",
        -1.0,
        "stroke_limits",
        "the tensioner piston stays below the upper end s_up of its stroke (E4.4, after "
        "the ±8–9 m stroke of drilling-riser tensioners, Grytøyr OMAE2010-20976; the "
        "governing limit of tensioner and telescopic joint, rig R1.3)",
        limit_end=1,
        limit_output="stroke_limit_up",
    ),
    AcceptanceCheck(
        "stroke_down",
        "lowest_piston_displacement",
        1.0,
        "stroke_limits",
        "the tensioner piston stays above the lower end s_down of its stroke (E4.4; the "
        "governing limit of tensioner and telescopic joint, rig R1.3)",
        limit_end=0,
        limit_output="stroke_limit_down",
    ),
    AcceptanceCheck(
        "max_tension",
        "max_tensioner_force",
        -1.0,
        "dynamic_tension_limit",
        "the delivered tensioner force stays below the dynamic tension limit, the "
        "tensioner's rating (E2.4, API RP 16Q: the setting at most 90 % of the DTL)",
        limit_output="dynamic_tension_limit",
    ),
    AcceptanceCheck(
        "min_tension",
        "min_tensioner_force",
        1.0,
        "tensioner_force_limit",
        "no tensioner goes slack, its force before the cavitation floor stays above the "
        "limit (E8, ABS: no slack tensioners or compressed DATs)",
    ),
    AcceptanceCheck(
        "effective_tension",
        "min_effective_tension",
        1.0,
        "effective_tension_limit",
        "the riser's effective tension stays positive at both springs after the release "
        "(E7.3, API RP 16Q and ABS)",
    ),
    AcceptanceCheck(
        "connected_tension",
        "connected_effective_tension",
        1.0,
        "effective_tension_limit",
        "the effective tension at the LMRP of the connected riser is positive before the "
        "release (E7.4, API RP 16Q and ABS)",
    ),
    AcceptanceCheck(
        "lmrp_velocity",
        "max_lmrp_up_velocity",
        -1.0,
        "lmrp_velocity_limit",
        "the LMRP's upward speed stays below the limit, which passes the release jump R/Z "
        "at RP 16Q overpulls and fails an uncontrolled recoil (E8, the limit a guess [G])",
    ),
)
#: The acceptance checks of E8, in table order: name -> value output.
CHECKS: dict[str, str] = {name: check.value for name, check in ACCEPTANCE_CHECKS.items()}

#: The rig's checks of model-spec-rig R4.3, in table order (the order of ``failed_checks``);
#: the default table (``criteria="rig"``).
RIG_CHECKS: dict[str, AcceptanceCheck] = _check_table(
    AcceptanceCheck(
        "tension_setting",
        "top_tension",
        0.0,
        "dynamic_tension_limit",
        "the tension setting lies between the RP 16Q minimum with one unit out and 90 % of "
        "the rig's dynamic tension limit (R2.2, API RP 16Q)",
    ),
    AcceptanceCheck(
        "clearance",
        "min_clearance_rig",
        1.0,
        "clearance_margin",
        "the LMRP stays above the BOP by the clearance margin at its fall-back minimum in "
        "the result window (R4.3, the margin a guess [G])",
    ),
    AcceptanceCheck(
        "top_out",
        "top_out_speed",
        -1.0,
        "top_out_speed_limit",
        "no arrival at the upper stroke limit in the recoil window faster than the top-out "
        "speed limit (R4.3, the limit a guess [G])",
    ),
    AcceptanceCheck(
        "stroke_down",
        "lowest_piston_displacement_rig",
        1.0,
        "telescopic_joint_stroke",
        "the stroke stays above the governing lower limit of tensioner and telescopic joint "
        "(R1.3, R4.3)",
        limit_end=0,
        limit_output="stroke_limit_down",
    ),
    AcceptanceCheck(
        "max_unit_tension",
        "max_unit_force",
        -1.0,
        "dynamic_tension_limit",
        "the force of each active tensioner unit stays below its dynamic tension limit "
        "(R4.4, the rig's rating)",
        limit_output="unit_dtl",
    ),
    AcceptanceCheck(
        "min_tension",
        "min_tensioner_force_rig",
        1.0,
        "tensioner_force_limit",
        "no tensioner goes slack: the demanded force stays above the limit in the result "
        "window (R4.3, ABS)",
    ),
    AcceptanceCheck(
        "effective_tension",
        "min_effective_tension_rig",
        1.0,
        "effective_tension_limit",
        "the effective tension stays positive at L/3, 2L/3 and the LMRP connector in the "
        "result window (R4.5, API RP 16Q and ABS)",
    ),
    AcceptanceCheck(
        "connected_tension",
        "connected_effective_tension",
        1.0,
        "effective_tension_limit",
        "the effective tension at the LMRP of the connected riser is positive before the "
        "release (E7.4, R3.1, API RP 16Q and ABS)",
    ),
    AcceptanceCheck(
        "lmrp_velocity",
        "max_lmrp_up_velocity_rig",
        -1.0,
        "lmrp_velocity_limit",
        "the LMRP's upward speed stays below the limit in the result window (R4.3, the "
        "limit a guess [G])",
    ),
    AcceptanceCheck(
        "settled_stroke",
        "settled_stroke_extreme",
        0.0,
        "settled_stroke_margin",
        "the end state settles in the recoil window and its hang-off keeps the stroke "
        "margin from both limits (R4.2, R4.3)",
    ),
    AcceptanceCheck(
        "settled_clearance",
        "settled_clearance_min",
        1.0,
        "clearance_margin",
        "the settled hang-off keeps the LMRP above the BOP by the clearance margin (R4.2)",
    ),
    AcceptanceCheck(
        "settled_lock",
        "settled_reaction_extreme",
        0.0,
        "ars_end_state",
        "the settled lock's reaction stays inside its band [F_lo, F_hi] (R3.3, R4.3; passes "
        "for other end states)",
    ),
)
#: The check tables by ``criteria`` (rig R1.5).
CHECK_TABLES: dict[str, dict[str, AcceptanceCheck]] = {
    "rig": RIG_CHECKS,
    "engineering": ACCEPTANCE_CHECKS,
}


def checks_of(criteria: str | None) -> dict[str, AcceptanceCheck]:
    """The check table of ``criteria`` ("rig", the default for None, or "engineering")."""
    return CHECK_TABLES["rig" if criteria is None else criteria]


def _add_check_metrics(checks: dict[str, AcceptanceCheck], source: str) -> None:
    """The ``limit_<k>``, ``margin_<k>`` and ``pass_<k>`` outputs of each check of a table."""
    for name, check in checks.items():
        METRICS[f"limit_{name}"] = Metric(
            check.unit,
            f"limit of the {name} check ({source})",
            f"{name} limit",
            analysable=False,
            scope="force_balance",
        )
        METRICS[f"margin_{name}"] = Metric(
            check.unit,
            f"margin of the {name} check (>= 0 passes)",
            f"{name} margin",
            scope="force_balance",
        )
        METRICS[f"pass_{name}"] = Metric(
            "1",
            f"the {name} check passes",
            f"{name} passes",
            kind="flag",
            analysable=False,
            scope="force_balance",
        )


_add_check_metrics(ACCEPTANCE_CHECKS, "E8")
_add_check_metrics(
    {name: check for name, check in RIG_CHECKS.items() if name not in ACCEPTANCE_CHECKS}, "R4.3"
)
METRICS["safe"] = Metric(
    "1",
    "every acceptance check of the table of criteria passes (E8 or R4.3)",
    "safe",
    kind="flag",
    analysable=False,
    scope="force_balance",
)
METRICS["failed_checks"] = Metric(
    "",
    "the failed acceptance checks, in table order",
    "failed checks",
    kind="text",
    analysable=False,
    scope="force_balance",
)

#: The outputs a study may analyse, in table order.
ANALYSABLE_METRICS = tuple(name for name, m in METRICS.items() if m.analysable)


def metrics_of(formulation: str, criteria: str | None = None) -> tuple[str, ...]:
    """The outputs a run of ``formulation`` returns, in table order; in force balance the
    check columns of the table of ``criteria`` only (:func:`checks_of`)."""
    scopes = ("both", "force_balance") if formulation == "force_balance" else ("both", "paper")
    chosen = checks_of(criteria)
    other = {
        f"{prefix}_{name}"
        for table in CHECK_TABLES.values()
        for name in table
        if name not in chosen
        for prefix in ("limit", "margin", "pass")
    }
    return tuple(name for name, m in METRICS.items() if m.scope in scopes and name not in other)


def label_of(name: str) -> str:
    """The short label of an output (its name with spaces if it is not in the table)."""
    metric = METRICS.get(name)
    return metric.label if metric else name.replace("_", " ")


def succeeded(results) -> np.ndarray:
    """Boolean mask over ``sample``: the runs whose ``status`` is "ok" (all of them when the
    dataset has no ``status``, e.g. a synthetic evaluator's). The one test of a successful run."""
    if "status" not in results.variables:
        return np.ones(results.sizes["sample"], dtype=bool)
    return np.asarray(results["status"].values).astype(str) == "ok"
