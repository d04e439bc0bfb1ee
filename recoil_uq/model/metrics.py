"""The one table of per-sample outputs: name, unit, long name, short label, what a study may do.

The solver writes the ``units`` and ``long_name`` attributes from it, study files accept the
``analysable`` ones as outputs, the reports and the reproduction page label tables and figures
with ``label``, and ``recoil-uq simulate`` prints the table in its order. Add an output here
and everything else sees it.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Metric", "METRICS", "SCALAR_METRICS", "ANALYSABLE_METRICS", "label_of"]


@dataclass(frozen=True)
class Metric:
    """One per-sample output of :func:`recoil_uq.simulate`.

    ``kind`` is "scalar" (a float per sample, NaN for a failed sample), "flag" (a bool per
    sample) or "per_mode" (a float per sample and mode). ``analysable``: a study may name it
    in ``outputs`` (sensitivity indices, statistics).
    """

    unit: str
    long_name: str
    label: str
    kind: str = "scalar"
    analysable: bool = True


#: Every per-sample output, in the order ``recoil-uq simulate`` prints them.
METRICS: dict[str, Metric] = {
    "max_clearance": Metric("m", "maximum clearance LMRP-BOP", "max clearance"),
    "time_of_max_clearance": Metric("s", "time of maximum clearance", "time of max clearance"),
    # the fall-back minimum: after the LMRP first stops rising (model-spec §6)
    "min_clearance": Metric("m", "minimum clearance LMRP-BOP", "min clearance"),
    "time_of_min_clearance": Metric("s", "time of minimum clearance", "time of min clearance"),
    "final_clearance": Metric("m", "clearance LMRP-BOP at the end of the simulation",
                              "final clearance"),
    "collision": Metric("1", "minimum clearance below the collision margin (collision)",
                        "collision", kind="flag", analysable=False),
    "static_elongation": Metric("m", "static elongation of the riser before disconnection "
                                "(Eq. C-3)", "static elongation ΔL"),
    "discharge_time": Metric("s", "time for the mud column to empty", "discharge time"),
    "max_piston_displacement": Metric("m", "largest tensioner piston displacement |xp|",
                                      "max |xp|"),
    "max_lmrp_velocity": Metric("m/s", "largest LMRP speed |du3/dt|", "max LMRP speed"),
    # the vessel heave (seastate-spec §4.3), in both heave modes
    "significant_heave": Metric("m", "significant heave of the realisation 4 sqrt(m0) (2 sqrt(2) A "
                                "for regular heave)", "significant heave"),
    "heave_zero_crossing_period": Metric("s", "mean zero-crossing period of the heave "
                                         "2 pi sqrt(m0/m2)", "heave zero-crossing period"),
    "heave_at_disconnect": Metric("m", "heave x0 at the disconnection", "heave at disconnect"),
    "heave_velocity_at_disconnect": Metric("m/s", "heave velocity dx0/dt at the disconnection",
                                           "heave velocity at disconnect"),
    "max_heave": Metric("m", "largest heave |x0| over the simulation", "max |x0|"),
    "tensioner_stiffness": Metric("N/m", "linear DAT stiffness Kt (nonlinear model: at xp = 0)",
                                  "DAT stiffness", analysable=False),
    "natural_period": Metric("s", "natural period of the linear model", "natural period",
                             kind="per_mode", analysable=False),
}

#: The float-per-sample outputs, in table order.
SCALAR_METRICS = tuple(name for name, m in METRICS.items() if m.kind == "scalar")
#: The outputs a study may analyse, in table order.
ANALYSABLE_METRICS = tuple(name for name, m in METRICS.items() if m.analysable)


def label_of(name: str) -> str:
    """The short label of an output (its name with spaces if it is not in the table)."""
    metric = METRICS.get(name)
    return metric.label if metric else name.replace("_", " ")
