"""Physical inputs of the recoil model: a frozen, validated, SI parameter set.

The named set :data:`wang_gao_2019` is Table 1 of Wang & Gao (2019) as reconstructed in
``model-spec.md`` §1 (the PDF extraction scrambled the printed table; see ``docs/model.md``).

References
----------
.. [1] Y. Wang, D. Gao, "Recoil analysis of deepwater drilling riser after emergency
   disconnection", Ocean Engineering 189 (2019) 106406, doi:10.1016/j.oceaneng.2019.106406
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from recoil_uq.errors import ModelError

__all__ = [
    "RecoilParameters",
    "ParameterError",
    "wang_gao_2019",
    "parameter_table",
    "stored_parameters",
    "KIP",
    "INCH",
]


#: One kip (1000 lbf) [N].
KIP = 4448.2216152605
#: One inch [m].
INCH = 0.0254


class ParameterError(ModelError):
    """An input value outside its allowed range (the message names field, value and range)."""


def _field(
    unit: str, meaning: str, low: float = 0.0, high: float = math.inf, low_inclusive: bool = False
) -> Any:
    return field(
        metadata={
            "unit": unit,
            "meaning": meaning,
            "low": low,
            "high": high,
            "low_inclusive": low_inclusive,
        }
    )


@dataclass(frozen=True)
class RecoilParameters:
    """Physical inputs of the three-mass recoil model, SI units (Table 1 of [1]_).

    Every field carries its unit, meaning and allowed range in ``dataclasses.fields(...)``
    metadata; construction validates them and raises :class:`ParameterError` naming the field.
    """

    water_depth: float = _field("m", "riser length L = water depth")
    riser_outer_diameter: float = _field("m", "riser outer diameter Dro")
    riser_inner_diameter: float = _field("m", "riser inner diameter Dri")
    drill_pipe_outer_diameter: float = _field("m", "drill pipe outer diameter Dso")
    drill_pipe_inner_diameter: float = _field("m", "drill pipe inner diameter Dsi")
    riser_inner_roughness: float = _field(
        "-", "relative roughness of the riser inner wall, eps1", 0.0, 0.05, True
    )
    drill_pipe_outer_roughness: float = _field(
        "-", "relative roughness of the drill-pipe outer wall, eps2", 0.0, 0.05, True
    )
    drill_pipe_inner_roughness: float = _field(
        "-", "relative roughness of the drill-pipe inner wall, eps3", 0.0, 0.05, True
    )
    rod_end_pressure: float = _field(
        "Pa", "initial gas pressure of the rod (high-pressure) end, phi"
    )
    rear_end_pressure: float = _field(
        "Pa", "initial gas pressure of the rear (low-pressure) end, pli", 0.0, math.inf, True
    )
    rod_end_volume: float = _field("m3", "initial gas volume of the rod end, Vhi")
    rear_end_volume: float = _field("m3", "initial gas volume of the rear end, Vli")
    tensioner_count: float = _field("-", "number of tensioners N")
    rod_end_area: float = _field("m2", "rod-end (annular) piston area Ar")
    rear_end_area: float = _field("m2", "rear-end piston area Ap")
    polytropic_exponent: float = _field("-", "polytropic exponent n of the gas", 1.0, 1.67, True)
    over_tension_coefficient: float = _field(
        "-", "over-tension coefficient gamma: F0 = (1+gamma) wet weight", 0.0, 5.0
    )
    tensioner_mass: float = _field(
        "kg", "moving mass of all tensioner rods and pistons", 0.0, math.inf, True
    )
    lmrp_mass: float = _field("kg", "LMRP mass in seawater", 0.0, math.inf, True)
    buoyancy_length: float = _field("m", "buoyancy section length Lb", 0.0, math.inf, True)
    buoyancy_mass_per_length: float = _field(
        "kg/m", "buoyancy section mass per length in seawater mb", 0.0, math.inf, True
    )
    steel_density: float = _field("kg/m3", "steel density rho_s")
    seawater_density: float = _field("kg/m3", "seawater density rho_w")
    mud_density: float = _field("kg/m3", "drilling mud density rho_m")
    steel_modulus: float = _field("Pa", "Young's modulus of steel E")
    mud_viscosity: float = _field("m2/s", "kinematic viscosity of the mud nu_m")
    seawater_viscosity: float = _field("m2/s", "kinematic viscosity of seawater nu_w")
    heave_amplitude: float = _field(
        "m", "heave amplitude of the piston, base case Sp", 0.0, math.inf, True
    )
    heave_frequency: float = _field("rad/s", "heave circular frequency omega_t")
    stiffness_piston_range: float = _field(
        "m", "piston range |xp| <= Sp over which the linear DAT stiffness Kt is the maximum"
    )
    tangential_drag_coefficient: float = _field(
        "-", "tangential drag coefficient Ct (Eq. 8)", 0.0, math.inf, True
    )
    gravity: float = _field("m/s2", "gravitational acceleration g")
    # The engineering formulation (model-spec-engineering E9.3); the paper's ignores them.
    tensioner_units: float = field(
        default=6.0,
        metadata={
            "unit": "-",
            "meaning": "number of tensioner units N_u of the force balance (RP 16Q)",
            "low": 1.0,
            "high": math.inf,
            "low_inclusive": True,
        },
    )
    tensioners_out_of_service: float = field(
        default=1.0,
        metadata={
            "unit": "-",
            "meaning": "tensioner units subject to sudden failure n (RP 16Q)",
            "low": 0.0,
            "high": math.inf,
            "low_inclusive": True,
        },
    )
    ring_reduction_factor: float = field(
        default=0.90,
        metadata={
            "unit": "-",
            "meaning": "ring/setting reduction factor R_f (RP 16Q)",
            "low": 0.0,
            "high": 1.0,
            "low_inclusive": False,
        },
    )
    weight_tolerance_factor: float = field(
        default=1.05,
        metadata={
            "unit": "-",
            "meaning": "weight tolerance factor f_wt (RP 16Q)",
            "low": 1.0,
            "high": 2.0,
            "low_inclusive": True,
        },
    )
    oil_density: float = field(
        default=870.0,
        metadata={
            "unit": "kg/m3",
            "meaning": "hydraulic oil density of the anti-recoil valve",
            "low": 0.0,
            "high": math.inf,
            "low_inclusive": False,
        },
    )
    orifice_discharge_coefficient: float = field(
        default=0.61,
        metadata={
            "unit": "-",
            "meaning": "discharge coefficient Cd of the anti-recoil orifice",
            "low": 0.0,
            "high": 1.0,
            "low_inclusive": False,
        },
    )

    # The rig's data (model-spec-rig R1.1); the [G] values are guesses to replace.
    dtl_per_unit: float = field(
        default=750.0 * KIP,
        metadata={
            "unit": "N",
            "meaning": "dynamic tension limit (rating) of one tensioner unit (750 kips [G])",
            "low": 0.0,
            "high": math.inf,
            "low_inclusive": False,
        },
    )
    setting_dtl_fraction: float = field(
        default=0.90,
        metadata={
            "unit": "-",
            "meaning": "largest tension setting as a fraction of the DTL (RP 16Q 90 %)",
            "low": 0.0,
            "high": 1.0,
            "low_inclusive": False,
        },
    )
    accumulator_gas_volume: float = field(
        default=2.0,
        metadata={
            "unit": "m3",
            "meaning": "rod-end gas volume of one unit's accumulator at mid-stroke, connected "
            "after APV isolation [G]",
            "low": 0.0,
            "high": math.inf,
            "low_inclusive": False,
        },
    )
    lock_relief_fraction: float = field(
        default=0.95,
        metadata={
            "unit": "-",
            "meaning": "relief of the locked cylinders as a fraction of the unit DTL [G]",
            "low": 0.0,
            "high": 1.0,
            "low_inclusive": False,
        },
    )
    lock_floor_force: float = field(
        default=0.0,
        metadata={
            "unit": "N",
            "meaning": "lower edge F_lo of the lock band (the rod end cannot pull below vapour "
            "pressure)",
            "low": 0.0,
            "high": math.inf,
            "low_inclusive": True,
        },
    )
    max_arm_time: float = field(
        default=5.0,
        metadata={
            "unit": "s",
            "meaning": "most negative allowed ars_delay (the ARS armed before unlatch) [G]",
            "low": 0.0,
            "high": 30.0,
            "low_inclusive": True,
        },
    )
    full_bore_diameter: float = field(
        default=0.1524,
        metadata={
            "unit": "m",
            "meaning": "bore of the full-bore valve the ARS opening refers to (6 in [G])",
            "low": 0.0,
            "high": math.inf,
            "low_inclusive": False,
        },
    )

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ParameterError(
                    f"parameter {f.name!r}: expected a real number "
                    f"[{f.metadata['unit']}], got {value!r}"
                )
            _check_range(f.name, float(value), f.metadata)
        if not self.riser_inner_diameter < self.riser_outer_diameter:
            raise ParameterError(
                f"parameter 'riser_inner_diameter' = {self.riser_inner_diameter} m must be smaller "
                f"than riser_outer_diameter = {self.riser_outer_diameter} m"
            )
        if not self.drill_pipe_inner_diameter < self.drill_pipe_outer_diameter:
            raise ParameterError(
                f"parameter 'drill_pipe_inner_diameter' = {self.drill_pipe_inner_diameter} m must "
                f"be smaller than drill_pipe_outer_diameter = {self.drill_pipe_outer_diameter} m"
            )
        if not self.drill_pipe_outer_diameter < self.riser_inner_diameter:
            raise ParameterError(
                f"parameter 'drill_pipe_outer_diameter' = {self.drill_pipe_outer_diameter} m must "
                f"be smaller than riser_inner_diameter = {self.riser_inner_diameter} m "
                "(the annulus must be open)"
            )
        if not self.seawater_density < self.mud_density:
            raise ParameterError(
                f"parameter 'mud_density' = {self.mud_density} kg/m3 must exceed seawater_density "
                f"= {self.seawater_density} kg/m3 (the mud column must drain)"
            )
        for name in ("tensioner_units", "tensioners_out_of_service"):
            if float(getattr(self, name)) != round(float(getattr(self, name))):
                raise ParameterError(
                    f"parameter {name!r} = {getattr(self, name)!r} must be integer-valued"
                )
        if not self.tensioners_out_of_service < self.tensioner_units:
            raise ParameterError(
                f"parameter 'tensioner_units' = {self.tensioner_units} must exceed "
                f"tensioners_out_of_service = {self.tensioners_out_of_service}"
            )
        if not self.accumulator_gas_volume < self.rod_end_volume:
            raise ParameterError(
                f"parameter 'accumulator_gas_volume' = {self.accumulator_gas_volume} m3 must be "
                f"smaller than rod_end_volume = {self.rod_end_volume} m3 (R1.1: (0, V_h0))"
            )
        if not self.seawater_density < self.steel_density:
            raise ParameterError(
                f"parameter 'steel_density' = {self.steel_density} kg/m3 must exceed "
                f"seawater_density = {self.seawater_density} kg/m3"
            )

    def replace(self, **changes: float) -> RecoilParameters:
        """A validated copy with ``changes`` applied; unknown names raise ParameterError."""
        unknown = sorted(set(changes) - set(field_names()))
        if unknown:
            raise ParameterError(f"unknown parameter(s) {unknown}; known: {sorted(field_names())}")
        return dataclasses.replace(self, **changes)

    def to_json(self) -> str:
        """Every field as one JSON object (the ``parameters`` attribute of a dataset)."""
        return json.dumps(dataclasses.asdict(self))

    @classmethod
    def from_mapping(
        cls, values: Mapping[str, float], base: RecoilParameters | None = None
    ) -> RecoilParameters:
        """Parameters from a mapping of field names to values, missing fields from ``base``."""
        return (base or wang_gao_2019).replace(**dict(values))


def _check_range(name: str, value: float, meta: Mapping[str, Any]) -> None:
    low, high = meta["low"], meta["high"]
    low_ok = value >= low if meta["low_inclusive"] else value > low
    if not (math.isfinite(value) and low_ok and value <= high):
        bracket = "[" if meta["low_inclusive"] else "("
        raise ParameterError(
            f"parameter {name!r} = {value!r} {meta['unit']} is outside the "
            f"allowed range {bracket}{low}, {high}]"
        )


def field_names() -> tuple[str, ...]:
    return tuple(f.name for f in dataclasses.fields(RecoilParameters))


def parameter_table(parameters: RecoilParameters | None = None) -> list[dict[str, Any]]:
    """Rows ``{name, value, unit, meaning}`` for docs and reports."""
    parameters = parameters or wang_gao_2019
    return [
        {
            "name": f.name,
            "value": getattr(parameters, f.name),
            "unit": f.metadata["unit"],
            "meaning": f.metadata["meaning"],
        }
        for f in dataclasses.fields(parameters)
    ]


#: Table 1 of Wang & Gao (2019), reconstructed (model-spec §1). SI units.
wang_gao_2019 = RecoilParameters(
    water_depth=3000.0,
    riser_outer_diameter=0.5334,
    riser_inner_diameter=0.4826,
    drill_pipe_outer_diameter=0.127,
    drill_pipe_inner_diameter=0.10862,
    riser_inner_roughness=9.37e-5,
    drill_pipe_outer_roughness=2.06e-4,
    drill_pipe_inner_roughness=3.84e-4,
    rod_end_pressure=11.2e6,
    rear_end_pressure=1.0e5,
    rod_end_volume=6.0,
    rear_end_volume=2.25,
    tensioner_count=3.0,
    rod_end_area=0.2048,
    rear_end_area=0.2463,
    polytropic_exponent=1.3,
    over_tension_coefficient=0.35,
    tensioner_mass=38842.0,
    lmrp_mass=103255.0,
    buoyancy_length=2024.2,
    buoyancy_mass_per_length=9.38,
    steel_density=7850.0,
    seawater_density=1025.0,
    mud_density=1400.0,
    steel_modulus=2.1e11,
    mud_viscosity=1e-4,
    seawater_viscosity=1.15e-6,
    heave_amplitude=4.42,
    heave_frequency=math.pi / 10.0,
    stiffness_piston_range=4.42,
    tangential_drag_coefficient=0.015,
    gravity=9.81,
)


def stored_parameters(attrs: Mapping[str, Any]) -> dict[str, Any]:
    """The ``parameters`` attribute of a dataset, decoded: field name -> value.

    Reads :meth:`RecoilParameters.to_json` and, for result folders written before it, the
    older ``"name=value; name=value"`` text (values then come back as their repr strings).
    ``{}`` when the attribute is missing. The one decoder of it.
    """
    text = str(attrs.get("parameters", "")).strip()
    if text.startswith("{"):
        return dict(json.loads(text))
    pairs = (item.partition("=") for item in text.split(";") if item.strip())
    return {name.strip(): value.strip() for name, _, value in pairs}
