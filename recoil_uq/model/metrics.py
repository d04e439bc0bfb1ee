"""The one table of per-sample outputs: name, unit, long name, short label, what a study may do.

The solver writes the ``units`` and ``long_name`` attributes from it, study files accept the
``analysable`` ones as outputs, the reports and the reproduction page label tables and figures
with ``label``, and ``recoil-uq simulate`` prints the table in its order. Add an output here
and everything else sees it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "Metric",
    "METRICS",
    "ANALYSABLE_METRICS",
    "CHECKS",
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
}

#: The acceptance checks of model-spec-engineering E8, in table order: name -> value output.
CHECKS: dict[str, str] = {
    "clearance": "min_clearance",
    "stroke_up": "highest_piston_displacement",
    "stroke_down": "lowest_piston_displacement",
    "max_tension": "max_tensioner_force",
    "min_tension": "min_tensioner_force",
    "effective_tension": "min_effective_tension",
    "connected_tension": "connected_effective_tension",
    "lmrp_velocity": "max_lmrp_up_velocity",
}
for _check, _value in CHECKS.items():
    _unit = METRICS[_value].unit
    METRICS[f"limit_{_check}"] = Metric(
        _unit,
        f"limit of the {_check} check (E8)",
        f"{_check} limit",
        analysable=False,
        scope="force_balance",
    )
    METRICS[f"margin_{_check}"] = Metric(
        _unit,
        f"margin of the {_check} check (>= 0 passes)",
        f"{_check} margin",
        scope="force_balance",
    )
    METRICS[f"pass_{_check}"] = Metric(
        "1",
        f"the {_check} check passes",
        f"{_check} passes",
        kind="flag",
        analysable=False,
        scope="force_balance",
    )
METRICS["safe"] = Metric(
    "1",
    "every acceptance check passes (E8)",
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


def metrics_of(formulation: str) -> tuple[str, ...]:
    """The outputs a run of ``formulation`` returns, in table order."""
    scopes = ("both", "force_balance") if formulation == "force_balance" else ("both", "paper")
    return tuple(name for name, m in METRICS.items() if m.scope in scopes)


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
