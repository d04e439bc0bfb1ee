"""The dataset of a :func:`recoil_uq.simulate` call: per-sample outputs, time series, heave
components, factors as coordinates and the provenance attributes.

Variable names, units and long names come from :data:`recoil_uq.model.metrics.METRICS`
(outputs), :data:`SERIES` (time series) and :data:`COMPONENTS` (heave components); a failed
sample's numbers are NaN (its ``status`` says why).
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from recoil_uq._version import __version__
from recoil_uq.model.factors import FACTORS
from recoil_uq.model.heave import GENERATOR
from recoil_uq.model.metrics import METRICS, metrics_of
from recoil_uq.model.options import ResolvedOptions, rao_label
from recoil_uq.model.params import RecoilParameters

__all__ = ["to_dataset", "heave_attrs", "SERIES", "COMPONENTS"]

#: Time series kept with ``keep_time_series=True``: name -> (dims, units, long_name, scope).
SERIES: dict[str, tuple[tuple[str, ...], str, str, str]] = {
    "clearance": (("sample", "time"), "m", "clearance LMRP-BOP", "both"),
    "piston_displacement": (("sample", "time"), "m", "tensioner piston displacement xp", "both"),
    "mud_length": (("sample", "time"), "m", "mud column length Lm", "both"),
    "mud_velocity": (("sample", "time"), "m/s", "mud column velocity (downward)", "both"),
    "wall_friction": (
        ("sample", "time"),
        "N",
        "seawater and mud friction on the riser wall Ff",
        "both",
    ),
    "block_displacement": (("sample", "block", "time"), "m", "block displacement u", "both"),
    "block_velocity": (("sample", "block", "time"), "m/s", "block velocity du/dt", "both"),
    "tensioner_force": (("sample", "time"), "N", "delivered tensioner force F_T", "force_balance"),
    "unfloored_tensioner_force": (
        ("sample", "time"),
        "N",
        "demanded tensioner force before the cavitation floor (F_gas + F_v; R_L locked)",
        "force_balance",
    ),
    "effective_tension": (
        ("sample", "spring", "time"),
        "N",
        "effective tension T_eff of each riser spring",
        "force_balance",
    ),
    "connector_tension": (
        ("sample", "time"),
        "N",
        "effective tension at the LMRP connector T_eff,L (rig R4.5)",
        "force_balance",
    ),
    "tensioner_mode": (
        ("sample", "time"),
        "1",
        "tensioner mode: 0 FREE, 1 FREE after APV isolation, 2 LOCKED, 3 SLIP_UP, 4 SLIP_DOWN "
        "(rig R9)",
        "force_balance",
    ),
    "valve_coefficient": (
        ("sample", "time"),
        "N s2/m2",
        "anti-recoil valve coefficient c_v(t) of its schedule (rig R3.2)",
        "force_balance",
    ),
    "heave": (("sample", "time"), "m", "vessel heave at the tensioner x0", "both"),
}
#: Heave components kept with ``keep_heave_components=True`` (realisation time, §3.6).
COMPONENTS: dict[str, tuple[str, str]] = {
    "component_frequency": ("rad/s", "heave component frequency omega_k"),
    "component_amplitude": ("m", "heave component amplitude c_k (after the RAO)"),
    "component_phase": ("rad", "heave component phase psi_k at realisation time 0"),
}


def to_dataset(
    factors, valid, outputs, series, status, options: ResolvedOptions, parameters: RecoilParameters
) -> xr.Dataset:
    """The dataset of one call: ``factors`` of all samples, ``outputs`` and ``series`` of the
    integrated ones (``valid``), ``status`` of all; a sample that is not "ok" keeps NaN, False
    or "" in every output."""
    n = status.size
    ok = np.zeros(n, dtype=bool)
    ok[valid] = True
    ok &= status == "ok"
    keep = ok[valid]  # among the integrated samples, the successful ones

    def full(values, trailing=(), fill=np.nan, dtype=float):
        out = np.full((n,) + trailing, fill, dtype=dtype)
        out[valid] = values
        out[~ok] = fill
        return out

    def attrs(name):
        return {"units": METRICS[name].unit, "long_name": METRICS[name].long_name}

    outputs["stroke_out"] = np.isfinite(outputs["time_of_stroke_out"])
    if options.force_balance:
        outputs["lift_off"] = outputs["release_force"] > 0.0
    data = {}
    for name in metrics_of(options.formulation, options.criteria):
        kind = METRICS[name].kind
        if kind == "scalar":
            data[name] = ("sample", full(outputs[name]), attrs(name))
        elif kind == "flag" and name != "collision":
            data[name] = ("sample", full(outputs[name], fill=False, dtype=bool), attrs(name))
        elif kind == "text":
            data[name] = (
                "sample",
                full(outputs[name], fill="", dtype=object).astype(str),
                attrs(name),
            )
    data["natural_period"] = (
        ("sample", "mode"),
        full(outputs["natural_period"], (3,)),
        attrs("natural_period"),
    )
    collision = np.zeros(n, dtype=bool)
    collision[ok] = data["min_clearance"][1][ok] < options.collision_margin
    data["collision"] = (
        "sample",
        collision,
        {
            "units": "1",
            "long_name": f"minimum clearance below {options.collision_margin:g} m (collision)",
        },
    )
    data["status"] = ("sample", status.astype(str), {"long_name": "ok, or why the sample failed"})
    coords = {"sample": np.arange(n), "mode": [1, 2, 3]}
    for name in factors:
        factor = FACTORS[name]
        coords[name] = (
            "sample",
            factors[name],
            {"units": factor.unit, "long_name": factor.long_name},
        )
    for name, (units, long_name) in COMPONENTS.items():
        if name in series:
            values = series.pop(name)
            arr = np.full((n, values.shape[1]), np.nan)
            arr[valid[keep]] = values[keep]
            data[name] = (("sample", "component"), arr, {"units": units, "long_name": long_name})
    if series:
        time = np.arange(options.steps + 1) * options.time_step
        coords["time"] = ("time", time, {"units": "s", "long_name": "time after disconnection"})
        coords["block"] = ("block", [1, 2, 3], {"long_name": "mass block (1 top, 3 LMRP end)"})
        if options.force_balance:
            coords["spring"] = ("spring", [1, 2], {"long_name": "riser spring (1 top, 2 bottom)"})
        for name, values in series.items():
            dims, units, long_name, _ = SERIES[name]
            arr = np.full((n,) + values.shape[1:], np.nan)
            arr[valid[keep]] = values[keep]
            data[name] = (dims, arr, {"units": units, "long_name": long_name})
    model = (
        "force balance by tension setting, model-spec-engineering reading"
        if options.force_balance
        else "Wang & Gao (2019) three-mass recoil model, model-spec reading"
    )
    attrs = {
        "model": model,
        "formulation": options.formulation,
        "recoil_uq_version": __version__,
        "duration": options.duration,
        "time_step": options.time_step,
        "dat_model": options.dat_model,
        "drag": int(options.drag),
        "mud_friction": options.mud_friction,
        "mud_friction_sign": options.mud_friction_sign,
        "frontal_force_sign": options.frontal_force_sign,
        "collision_margin": options.collision_margin,
        "inertia": options.inertia,
        **heave_attrs(options),
        "parameters": parameters.to_json(),
    }
    if options.stroke_limits is not None:
        attrs["stroke_limits"] = list(options.stroke_limits)
    if options.force_balance:
        attrs.update(
            {
                "tension_basis": str(options.tension_basis),
                "anti_recoil": int(options.anti_recoil),
                "ars_direction": options.ars_direction,
                "criteria": options.criteria,
                "recoil_window": options.recoil_window,
                "ars_trigger": options.ars_trigger,
                "ars_trigger_velocity": options.ars_trigger_velocity,
                "ars_trigger_stroke": options.ars_trigger_stroke,
                "ars_end_state": options.ars_end_state,
                "ars_end_delay": options.ars_end_delay,
                "units_lost_at_eds": options.units_lost_at_eds,
                "top_out_speed_limit": options.top_out_speed_limit,
                "settled_stroke_margin": options.settled_stroke_margin,
            }
        )
        if options.telescopic_joint_stroke is not None:
            attrs["telescopic_joint_stroke"] = list(options.telescopic_joint_stroke)
    return xr.Dataset(data, coords=coords, attrs=attrs)


def heave_attrs(options: ResolvedOptions) -> dict:
    """The heave attributes of a dataset (seastate-spec §4.1)."""
    spectrum = options.wave_spectrum
    return {
        "heave": options.heave,
        "wave_spectrum": spectrum if isinstance(spectrum, str) else "table",
        "spectrum_normalisation": options.spectrum_normalisation,
        "rao": rao_label(options.rao),
        "wave_components": options.wave_components,
        "frequency_band": list(options.frequency_band),
        "component_amplitudes": options.component_amplitudes,
        "generator": GENERATOR,
    }
