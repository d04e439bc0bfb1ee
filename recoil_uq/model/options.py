"""Solver options: one frozen, validated record, whichever door they come through.

``simulate(...)`` keywords, a study file's ``[solver]`` table and the command line all build a
:class:`SolverOptions`; its rules (:data:`OPTION_RULES`) are the only ones. Two choices the
three doors used to disagree on, now one rule each:

- ``collision_margin`` may be negative (within ±1000 m): ``collision`` is then "the LMRP fell
  more than that far below its level at disconnection", which is how the paper's
  formulation (whose fall-back minimum is always negative) is screened for the worst cases.
- ``time_step == duration`` is allowed: one step is a valid (coarse) solution.

Invalid values raise :class:`OptionError` before any work, naming the option, the value and
the allowed values. A study's options are stored with its results as one JSON attribute,
``solver_options`` (the study file's ``[solver]`` table), read back by
:func:`stored_options`.

Defaults, in one place: each rule holds the option's ``default`` (the :class:`SolverOptions`
field default, what ``simulate`` takes when the keyword is not given) and its ``fallback``
(what None stands for in a run, a value or a function of the options and the parameters where
it depends on the formulation). :meth:`SolverOptions.resolve` applies them and gives the
:class:`ResolvedOptions` the model reads, under the same field names. Two defaults are per
sample: :func:`dynamic_tension_limit_of` (T_ref/0.9) and the tensioner stiffness (the gas-law
tangent at the setting, :mod:`recoil_uq.model.equations`).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from recoil_uq.errors import ModelError
from recoil_uq.model.params import RecoilParameters
from recoil_uq.model.physics.rao import RAO_NAMES, HeaveRAO, SdofRAO, UnityRAO, rao_from_columns
from recoil_uq.model.physics.realisation import MAX_COMPONENTS
from recoil_uq.model.physics.riser import INERTIAS
from recoil_uq.model.physics.spectrum import SpectrumTable

__all__ = [
    "SolverOptions",
    "ResolvedOptions",
    "OptionError",
    "stored_options",
    "OptionRule",
    "OPTION_RULES",
    "DEFAULT_DURATION",
    "DEFAULT_IRREGULAR_DURATION",
    "DEFAULT_TIME_STEP",
    "DEFAULT_TOLERANCE",
    "MAX_DURATION",
    "MAX_COLLISION_MARGIN",
    "FORCE_BALANCE_OPTIONS",
    "SEA_STATE_OPTIONS",
    "PAPER_STROKE_FRACTION",
    "FORCE_BALANCE_STROKE_LIMITS",
    "dynamic_tension_limit_of",
    "rao_label",
]

#: Simulated time after disconnection when ``duration`` is not given [s].
DEFAULT_DURATION = 30.0
#: The same for ``heave="irregular"`` [s] (seastate-spec §5: 7.5 peak periods at Tp 12 s).
DEFAULT_IRREGULAR_DURATION = 90.0
#: Tolerance of the per-sample step control (relative and absolute, in SI units: m, m/s):
#: lengths within about 2e-4 m, times within 2e-3 s, forces within 1 kN of the independent
#: references at it (tests/model/test_solver_reference.py, test_force_balance_reference.py,
#: test_rig_product_reference.py; docs/model.md §6).
DEFAULT_TOLERANCE = 3e-6
MIN_TOLERANCE, MAX_TOLERANCE = 1e-12, 1e-3
#: Recoil window of the rig checks when ``recoil_window`` is not given [s] (rig R4.1).
DEFAULT_RECOIL_WINDOW = 30.0
#: Spacing of the time series when ``time_step=None`` [s] (no result depends on it).
DEFAULT_TIME_STEP = 0.05
#: Longest simulated duration accepted [s], and the largest |collision_margin| [m].
MAX_DURATION = 3600.0
MAX_COLLISION_MARGIN = 1000.0
#: The E4.4 default stroke limits of the paper's nonlinear law, as fractions of the gas
#: volumes that may be used: each volume keeps at least 10 % of its initial value.
PAPER_STROKE_FRACTION = 0.9
#: The force balance's default stroke limits (s_down, s_up) [m] (E3.3).
FORCE_BALANCE_STROKE_LIMITS = (-8.0, 8.0)


class OptionError(ModelError):
    """A solver option with a bad value; ``option`` names it, ``allowed`` says what is allowed."""

    def __init__(self, option: str, value: Any, allowed: str):
        super().__init__(f"option {option!r} = {value!r}: allowed: {allowed}")
        self.option, self.value, self.allowed = option, value, allowed


@dataclass(frozen=True)
class OptionRule:
    """What one option accepts.

    ``kind`` is "number", "integer", "choice", "bool", "sign", "limits" (a pair
    ``(s_down, s_up)`` with ``s_down < 0 < s_up``), "basis" (one of ``choices`` or a number in
    the range), "band" (a pair 0 < low < high), "rao" or "spectrum" (a name or a table,
    seastate-spec §1.2, §2). ``optional``: None is accepted (it means "the default of the
    formulation").

    ``default`` is the option's value when it is not given (the :class:`SolverOptions` field
    default). ``fallback`` is what None stands for in a run (:meth:`resolve`): a value, or a
    function ``(options, parameters) -> value`` where it depends on the formulation or the
    parameters (its docstring says what it gives); None where None stays None (no stroke
    limits, or a default per sample).
    """

    kind: str
    unit: str = ""
    low: float = -math.inf
    high: float = math.inf
    low_open: bool = False
    choices: tuple = ()
    help: str = ""
    optional: bool = False
    default: Any = None
    fallback: Any = None

    def resolve(
        self, value: Any, options: SolverOptions, parameters: RecoilParameters | None
    ) -> Any:
        """What the (checked) ``value`` means in a run: itself, or the fallback for None.

        A zero given where the fallback is zero (the zero force limits) reads as the
        fallback, +0.0.
        """
        fallback = self.fallback
        if value is None or (self.kind == "number" and fallback == 0.0 and value == 0.0):
            return fallback(options, parameters) if callable(fallback) else fallback
        return value

    def allowed(self) -> str:
        text = self._allowed()
        return f"None or {text}" if self.optional else text

    def _allowed(self) -> str:
        if self.kind == "limits":
            return f"a pair (s_down, s_up) of numbers with s_down < 0 < s_up [{self.unit}]"
        if self.kind == "basis":
            return (
                ", ".join(repr(c) for c in self.choices)
                + f" or a number > {self.low:g} {self.unit}"
            )
        if self.kind == "choice":
            return ", ".join(repr(c) for c in self.choices)
        if self.kind == "bool":
            return "true or false"
        if self.kind == "sign":
            return "-1 (downward), 0 (off), +1"
        if self.kind == "integer":
            return f"an integer in [{self.low:g}, {self.high:g}]"
        if self.kind == "band":
            return "(low, high) with 0 < low < high, multiples of the peak frequency"
        if self.kind == "rao":
            return (
                ", ".join(map(repr, RAO_NAMES)) + ", a HeaveRAO, an SdofRAO or a table "
                "{frequency_rad_s | period_s, amplitude, phase_rad | phase_deg}"
            )
        if self.kind == "spectrum":
            return "'jonswap' or a SpectrumTable (or {frequency = [...], density = [...]})"
        left = "(" if self.low_open else "["
        unit = f" {self.unit}" if self.unit else ""
        return f"a number in {left}{self.low:g}, {self.high:g}]{unit}"

    def check(self, name: str, value: Any) -> Any:
        """The value in its canonical type, or OptionError."""
        if value is None and self.optional:
            return None
        if self.kind == "limits":
            if (
                isinstance(value, (tuple, list, np.ndarray))
                and len(value) == 2
                and all(_is_number(v) and math.isfinite(float(v)) for v in value)
                and float(value[0]) < 0.0 < float(value[1])
            ):
                return (float(value[0]), float(value[1]))
            raise OptionError(name, value, self.allowed())
        if self.kind == "basis" and isinstance(value, str):
            if value in self.choices:
                return value
            raise OptionError(name, value, self.allowed())
        if self.kind == "choice":
            if isinstance(value, str) and value in self.choices:
                return value
        elif self.kind == "bool":
            if isinstance(value, (bool, np.bool_)):
                return bool(value)
        elif self.kind == "sign":
            if _is_number(value) and value in (-1, 0, 1):
                return float(value)
        elif self.kind == "integer":
            if _is_number(value) and float(value).is_integer() and self.low <= value <= self.high:
                return int(value)
        elif self.kind == "band":
            if (
                isinstance(value, (tuple, list))
                and len(value) == 2
                and all(_is_number(v) and math.isfinite(v) for v in value)
                and 0.0 < value[0] < value[1]
            ):
                return (float(value[0]), float(value[1]))
        elif self.kind in ("rao", "spectrum"):
            try:  # a table or an SDOF built from the value may refuse it
                return (
                    _rao(name, value, self.allowed())
                    if self.kind == "rao"
                    else _spectrum(name, value, self.allowed())
                )
            except OptionError:
                raise
            except (TypeError, ValueError) as error:
                raise OptionError(name, value, f"{self.allowed()} ({error})") from None
        elif _is_number(value):  # "number" and the numeric form of "basis"
            number = float(value)
            above = number > self.low if self.low_open else number >= self.low
            if math.isfinite(number) and above and number <= self.high:
                return number
        raise OptionError(name, value, self.allowed())


def _rao(name: str, value: Any, allowed: str):
    """The option ``rao`` in its canonical form: a name, or an RAO object (seastate-spec §2).

    A mapping is a table of named columns (:func:`~recoil_uq.model.physics.rao.rao_from_columns`)
    or ``{"sdof": {"natural_period": ..., "damping_ratio": ...}}``.
    """
    if isinstance(value, str) and value in RAO_NAMES:
        return value
    if isinstance(value, (HeaveRAO, SdofRAO, UnityRAO)):
        return value
    if isinstance(value, Mapping) and set(value) == {"sdof"} and isinstance(value["sdof"], Mapping):
        return SdofRAO(**dict(value["sdof"]))
    if isinstance(value, Mapping) and value:
        return rao_from_columns(value)
    raise OptionError(name, value, allowed)


def _spectrum(name: str, value: Any, allowed: str):
    """The option ``wave_spectrum``: "jonswap" or a :class:`SpectrumTable` (seastate-spec §1.2)."""
    if (isinstance(value, str) and value == "jonswap") or isinstance(value, SpectrumTable):
        return value
    if isinstance(value, Mapping) and set(value) == {"frequency", "density"}:
        return SpectrumTable(value["frequency"], value["density"])
    raise OptionError(name, value, allowed)


def rao_label(rao: Any) -> str:
    """The RAO as the ``rao`` dataset attribute names it (seastate-spec §4.1): its name,
    ``sdof(Tn=.. s, zeta=..)`` or ``table:<sha1 of the rows>``."""
    if isinstance(rao, str):
        return rao
    if isinstance(rao, SdofRAO):
        return f"sdof(natural_period={rao.natural_period:g} s, damping_ratio={rao.damping_ratio:g})"
    if isinstance(rao, UnityRAO):
        return "unity"
    rows = np.stack([rao.frequency, rao.amplitude, rao.phase], axis=1)
    return "table:" + hashlib.sha1(np.ascontiguousarray(rows).tobytes()).hexdigest()


def _is_number(value: Any) -> bool:
    return not isinstance(value, (bool, np.bool_)) and isinstance(
        value, (int, float, np.integer, np.floating)
    )


def _duration(options: SolverOptions, parameters: RecoilParameters) -> float:
    """30 s (DEFAULT_DURATION); 90 s with heave="irregular" (DEFAULT_IRREGULAR_DURATION)."""
    return DEFAULT_IRREGULAR_DURATION if options.heave == "irregular" else DEFAULT_DURATION


def _recoil_window(options: SolverOptions, parameters: RecoilParameters) -> float:
    """30 s (DEFAULT_RECOIL_WINDOW), or the duration if it is shorter (R4.1)."""
    return min(DEFAULT_RECOIL_WINDOW, options.duration)


def _inertia(options: SolverOptions, parameters: RecoilParameters) -> str:
    """ "submerged" for the paper's formulation, "dry" for the force balance (E4.3)."""
    return "dry" if options.force_balance else "submerged"


def _stroke_limits(options: SolverOptions, parameters: RecoilParameters):
    """(−8, 8) m in force balance (E3.3); for the paper's nonlinear law the limits that leave
    10 % of each gas volume, (−0.9·V_rod/A_rod, 0.9·V_rear/A_rear); none for its linear law
    (E4.4)."""
    p = parameters
    if options.force_balance:
        return FORCE_BALANCE_STROKE_LIMITS
    if options.dat_model == "nonlinear":
        return (
            -PAPER_STROKE_FRACTION * p.rod_end_volume / p.rod_end_area,
            PAPER_STROKE_FRACTION * p.rear_end_volume / p.rear_end_area,
        )
    return None


def dynamic_tension_limit_of(options, reference, like, parameters: RecoilParameters):
    """The dynamic tension limit DTL of each sample, all units [N] (rig R1.2).

    Parameters
    ----------
    options : SolverOptions or ResolvedOptions
        Its ``dynamic_tension_limit``: None, "derived" or a number [N].
    reference : numpy.ndarray
        The reference top tension T_ref per sample [N] (E2.2).
    like : numpy.ndarray
        An array over the samples: a given limit is broadcast to its shape.
    parameters : RecoilParameters
        ``dtl_per_unit`` [N] and ``tensioner_units``.

    Returns
    -------
    numpy.ndarray
        None: the rig's rating ``dtl_per_unit·tensioner_units``; "derived": ``T_ref/0.9``
        (API RP 16Q: the setting at most 90 % of the DTL; a fallback, flagged in the outputs'
        ``rig_data_fallbacks``); a number: that total.
    """
    limit = options.dynamic_tension_limit
    if limit is None:
        return np.full_like(like, parameters.dtl_per_unit * parameters.tensioner_units)
    if limit == "derived":
        return reference / 0.9
    return np.full_like(like, limit)


#: The rule of every option; ``time_step`` is further bounded by the duration.
OPTION_RULES: dict[str, OptionRule] = {
    "duration": OptionRule(
        "number",
        "s",
        0.0,
        MAX_DURATION,
        low_open=True,
        help="simulated time after disconnection",
        fallback=_duration,
    ),
    "time_step": OptionRule(
        "number",
        "s",
        0.0,
        MAX_DURATION,
        low_open=True,
        help="spacing of the time series (rounded down to divide the duration); the "
        "integration takes its own steps, see tolerance",
        fallback=DEFAULT_TIME_STEP,
    ),
    "tolerance": OptionRule(
        "number",
        "",
        MIN_TOLERANCE,
        MAX_TOLERANCE,
        help="tolerance of each sample's step control (relative and absolute, SI units)",
        default=DEFAULT_TOLERANCE,
    ),
    "dat_model": OptionRule(
        "choice",
        choices=("linear", "nonlinear"),
        help="tensioner as the linear spring Kt or the gas law Eq. (3)",
        default="linear",
    ),
    "drag": OptionRule("bool", help="hydrodynamic drag on the blocks, Eq. (8)", default=True),
    "mud_friction": OptionRule(
        "choice",
        choices=("printed", "darcy"),
        help="annulus pressure drop as printed (A-2) or Darcy-Weisbach",
        default="printed",
    ),
    "mud_friction_sign": OptionRule(
        "sign", help="sign of the riser-wall friction Ff/3", default=-1.0
    ),
    "frontal_force_sign": OptionRule(
        "sign", help="sign of the frontal force Fend on the LMRP", default=-1.0
    ),
    "collision_margin": OptionRule(
        "number",
        "m",
        -MAX_COLLISION_MARGIN,
        MAX_COLLISION_MARGIN,
        help="collision: minimum clearance below this",
        default=0.0,
    ),
    "keep_time_series": OptionRule("bool", help="also return the time series", default=False),
    # The engineering formulation, model-spec-engineering E1-E9.
    "formulation": OptionRule(
        "choice",
        choices=("wang_gao_2019", "force_balance"),
        help="the paper's displacement model or the force balance (E1)",
        default="wang_gao_2019",
    ),
    "inertia": OptionRule(
        "choice",
        choices=INERTIAS,
        optional=True,
        help="block inertia (E4.3); None: submerged (paper), dry (force balance)",
        fallback=_inertia,
    ),
    "stroke_limits": OptionRule(
        "limits",
        "m",
        optional=True,
        help="piston stroke limits (s_down, s_up) from mid-stroke (E4.4)",
        fallback=_stroke_limits,
    ),
    "tension_basis": OptionRule(
        "basis",
        "N",
        0.0,
        math.inf,
        low_open=True,
        optional=True,
        choices=("rp16q", "wang_gao_2019"),
        help="reference top tension T_ref (E2.2); None: rp16q",
        fallback="rp16q",
    ),
    "tensioner_stiffness": OptionRule(
        "number",
        "N/m",
        0.0,
        math.inf,
        low_open=True,
        optional=True,
        help="linear tensioner stiffness K0 (E3.2); None: K_G(0)",
    ),
    "dynamic_tension_limit": OptionRule(
        "basis",
        "N",
        0.0,
        math.inf,
        low_open=True,
        optional=True,
        choices=("derived",),
        help='None: dtl_per_unit·tensioner_units; "derived": T_ref/0.9; a number: the total '
        "[N] (rig R1.2; dynamic_tension_limit_of)",
    ),
    "anti_recoil": OptionRule(
        "bool", optional=True, help="anti-recoil valve (E6); None: off", fallback=False
    ),
    "ars_direction": OptionRule(
        "choice",
        choices=("up", "both"),
        optional=True,
        help="strokes the valve throttles (E6.3); None: up",
        fallback="up",
    ),
    "clearance_margin": OptionRule(
        "number",
        "m",
        -MAX_COLLISION_MARGIN,
        MAX_COLLISION_MARGIN,
        optional=True,
        help="clearance check limit (E8); None: 1 m",
        fallback=1.0,
    ),
    "tensioner_force_limit": OptionRule(
        "number",
        "N",
        -math.inf,
        math.inf,
        optional=True,
        help="min_tension check limit (E8); None: 0 N",
        fallback=0.0,
    ),
    "effective_tension_limit": OptionRule(
        "number",
        "N",
        -math.inf,
        math.inf,
        optional=True,
        help="effective tension check limits (E8); None: 0 N",
        fallback=0.0,
    ),
    "lmrp_velocity_limit": OptionRule(
        "number",
        "m/s",
        0.0,
        math.inf,
        low_open=True,
        optional=True,
        help="LMRP up-velocity check limit (E8); None: 5 m/s",
        fallback=5.0,
    ),
    # The rig step, model-spec-rig R1-R4, R9.
    "ars_trigger": OptionRule(
        "choice",
        choices=("eds", "velocity", "stroke"),
        optional=True,
        help="what starts the valve's closure (R3.1): the EDS signal, a stroke rate, a stroke; "
        "None: eds",
        fallback="eds",
    ),
    "ars_trigger_velocity": OptionRule(
        "number",
        "m/s",
        0.0,
        math.inf,
        low_open=True,
        optional=True,
        help='stroke rate of the "velocity" trigger (R3.1); None: 2 m/s',
        fallback=2.0,
    ),
    "ars_trigger_stroke": OptionRule(
        "number",
        "m",
        -MAX_COLLISION_MARGIN,
        MAX_COLLISION_MARGIN,
        optional=True,
        help='stroke of the "stroke" trigger (R3.1); None: 2 m',
        fallback=2.0,
    ),
    "ars_end_state": OptionRule(
        "choice",
        choices=("none", "isolate", "lock"),
        optional=True,
        help="the anti-recoil system's end state (R3.3): the damper only, APV isolation, the "
        "lock; None: none",
        fallback="none",
    ),
    "ars_end_delay": OptionRule(
        "number",
        "s",
        0.0,
        MAX_DURATION,
        optional=True,
        help="from the end of the closure to the end state (R3.3); None: 0 s",
        fallback=0.0,
    ),
    "units_lost_at_eds": OptionRule(
        "integer",
        "",
        0,
        1000,
        optional=True,
        help="tensioner units that stop carrying load at the disconnection (R2.3); None: 0",
        fallback=0,
    ),
    "telescopic_joint_stroke": OptionRule(
        "limits",
        "m",
        optional=True,
        help="telescopic-joint stroke (down, up) in the piston coordinate (R1.3); None: the "
        "stroke_limits",
    ),
    "recoil_window": OptionRule(
        "number",
        "s",
        0.0,
        MAX_DURATION,
        low_open=True,
        optional=True,
        help="recoil window T_r of the rig checks (R4.1), at most the duration; None: 30 s "
        "(the duration if shorter)",
        fallback=_recoil_window,
    ),
    "top_out_speed_limit": OptionRule(
        "number",
        "m/s",
        0.0,
        math.inf,
        low_open=True,
        optional=True,
        help="top_out check limit (R4.3); None: 0.5 m/s",
        fallback=0.5,
    ),
    "settled_stroke_margin": OptionRule(
        "number",
        "m",
        0.0,
        math.inf,
        optional=True,
        help="stroke the settled hang-off keeps from either limit (R4.3); None: 0 m",
        fallback=0.0,
    ),
    "criteria": OptionRule(
        "choice",
        choices=("rig", "engineering"),
        optional=True,
        help="the check table: the rig's (R4.3) or the engineering formulation's (E8); None: rig",
        fallback="rig",
    ),
    # Irregular heave (seastate-spec §4.1)
    "heave": OptionRule(
        "choice",
        choices=("regular", "irregular"),
        help="heave A sin(wt + phi), or a sea state (JONSWAP x RAO)",
        default="regular",
    ),
    "wave_spectrum": OptionRule(
        "spectrum", help="wave spectrum: JONSWAP or a table", default="jonswap"
    ),
    "spectrum_normalisation": OptionRule(
        "choice",
        choices=("dnv", "exact"),
        help="JONSWAP A_gamma: 1 - 0.287 ln(gamma), or m0 = Hs^2/16",
        default="dnv",
    ),
    "rao": OptionRule("rao", help="heave RAO at the moonpool", default="sdof"),
    "wave_components": OptionRule(
        "integer", "", 1, MAX_COMPONENTS, help="number N of wave components", default=256
    ),
    "frequency_band": OptionRule(
        "band",
        help="realisation band (b_lo, b_hi) x peak frequency",
        default=(0.5, 4.0),
    ),
    "component_amplitudes": OptionRule(
        "choice",
        choices=("rayleigh", "deterministic"),
        help="Rayleigh-distributed or deterministic amplitudes",
        default="rayleigh",
    ),
    "keep_heave_components": OptionRule(
        "bool", help="also return the heave components", default=False
    ),
}


def _default(name: str) -> Any:
    """The default of an option (its rule's): the :class:`SolverOptions` field default."""
    return OPTION_RULES[name].default


#: The formulations of model-spec-engineering E1 (the first is the default).
#: Options that only the force balance takes (E1); with the paper's formulation they must be None.
FORCE_BALANCE_OPTIONS = (
    "tension_basis",
    "tensioner_stiffness",
    "dynamic_tension_limit",
    "anti_recoil",
    "ars_direction",
    "clearance_margin",
    "tensioner_force_limit",
    "effective_tension_limit",
    "lmrp_velocity_limit",
    "ars_trigger",
    "ars_trigger_velocity",
    "ars_trigger_stroke",
    "ars_end_state",
    "ars_end_delay",
    "units_lost_at_eds",
    "telescopic_joint_stroke",
    "recoil_window",
    "top_out_speed_limit",
    "settled_stroke_margin",
    "criteria",
)
#: Options that only irregular heave uses (seastate-spec §4.1).
SEA_STATE_OPTIONS = (
    "wave_spectrum",
    "spectrum_normalisation",
    "rao",
    "wave_components",
    "frequency_band",
    "component_amplitudes",
)


@dataclass(frozen=True)
class SolverOptions:
    """The validated options of one :func:`recoil_uq.simulate` call.

    The field defaults are the rules' (:data:`OPTION_RULES`). ``duration`` None means
    :data:`DEFAULT_DURATION` (:data:`DEFAULT_IRREGULAR_DURATION` with ``heave="irregular"``);
    ``time_step`` None means :data:`DEFAULT_TIME_STEP`. Every field is checked against
    :data:`OPTION_RULES` on construction. :meth:`resolve` gives the options a run reads, every
    None replaced by its fallback.
    """

    duration: float | None = _default("duration")
    time_step: float | None = _default("time_step")
    tolerance: float = _default("tolerance")
    dat_model: str = _default("dat_model")
    drag: bool = _default("drag")
    mud_friction: str = _default("mud_friction")
    mud_friction_sign: float = _default("mud_friction_sign")
    frontal_force_sign: float = _default("frontal_force_sign")
    collision_margin: float = _default("collision_margin")
    keep_time_series: bool = _default("keep_time_series")
    formulation: str = _default("formulation")
    inertia: str | None = _default("inertia")
    stroke_limits: tuple[float, float] | None = _default("stroke_limits")
    tension_basis: str | float | None = _default("tension_basis")
    tensioner_stiffness: float | None = _default("tensioner_stiffness")
    dynamic_tension_limit: float | None = _default("dynamic_tension_limit")
    anti_recoil: bool | None = _default("anti_recoil")
    ars_direction: str | None = _default("ars_direction")
    clearance_margin: float | None = _default("clearance_margin")
    tensioner_force_limit: float | None = _default("tensioner_force_limit")
    effective_tension_limit: float | None = _default("effective_tension_limit")
    lmrp_velocity_limit: float | None = _default("lmrp_velocity_limit")
    ars_trigger: str | None = _default("ars_trigger")
    ars_trigger_velocity: float | None = _default("ars_trigger_velocity")
    ars_trigger_stroke: float | None = _default("ars_trigger_stroke")
    ars_end_state: str | None = _default("ars_end_state")
    ars_end_delay: float | None = _default("ars_end_delay")
    units_lost_at_eds: int | None = _default("units_lost_at_eds")
    telescopic_joint_stroke: tuple[float, float] | None = _default("telescopic_joint_stroke")
    recoil_window: float | None = _default("recoil_window")
    top_out_speed_limit: float | None = _default("top_out_speed_limit")
    settled_stroke_margin: float | None = _default("settled_stroke_margin")
    criteria: str | None = _default("criteria")
    heave: str = _default("heave")
    wave_spectrum: Any = _default("wave_spectrum")
    spectrum_normalisation: str = _default("spectrum_normalisation")
    rao: Any = _default("rao")
    wave_components: int = _default("wave_components")
    frequency_band: tuple[float, float] = _default("frequency_band")
    component_amplitudes: str = _default("component_amplitudes")
    keep_heave_components: bool = _default("keep_heave_components")

    def __post_init__(self):
        OPTION_RULES["heave"].check("heave", self.heave)  # the duration's fallback reads it
        duration = OPTION_RULES["duration"].resolve(self.duration, self, None)
        object.__setattr__(self, "duration", OPTION_RULES["duration"].check("duration", duration))
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if field.name in ("duration",) or (field.name == "time_step" and value is None):
                continue
            object.__setattr__(self, field.name, OPTION_RULES[field.name].check(field.name, value))
        if self.time_step is not None and self.time_step > self.duration:
            raise OptionError(
                "time_step",
                self.time_step,
                f"a number in (0, {self.duration:g}] s (at most the duration)",
            )
        if self.formulation != "force_balance":
            for name in FORCE_BALANCE_OPTIONS:
                if getattr(self, name) is not None:
                    raise OptionError(
                        name,
                        getattr(self, name),
                        "None (only formulation='force_balance' takes it)",
                    )
        if self.recoil_window is not None and self.recoil_window > self.duration:
            raise OptionError(
                "recoil_window",
                self.recoil_window,
                f"a number in (0, {self.duration:g}] s (at most the duration, R4.1)",
            )
        if self.ars_end_state not in (None, "none") and not self.anti_recoil:
            raise OptionError(
                "ars_end_state",
                self.ars_end_state,
                '"none" or None without anti_recoil=True (the end state is the valve\'s, R3.3)',
            )
        if self.ars_trigger not in (None, "eds") and not self.anti_recoil:
            raise OptionError(
                "ars_trigger", self.ars_trigger, '"eds" or None without anti_recoil=True (R3.1)'
            )
        if self.tensioner_stiffness is not None and self.dat_model == "nonlinear":
            raise OptionError(
                "tensioner_stiffness",
                self.tensioner_stiffness,
                "None with dat_model='nonlinear' (the gas law sets the stiffness)",
            )

    @property
    def force_balance(self) -> bool:
        """True for the engineering formulation (model-spec-engineering)."""
        return self.formulation == "force_balance"

    def resolve(self, parameters: RecoilParameters) -> ResolvedOptions:
        """The options of a run with these ``parameters``: every None replaced by its rule's
        fallback, ``time_step`` the step taken (:attr:`step`) and ``steps``.

        Raises OptionError where the stroke limits of a nonlinear law leave a gas volume <= 0
        (E3.2).
        """
        values = {
            name: rule.resolve(getattr(self, name), self, parameters)
            for name, rule in OPTION_RULES.items()
        }
        values["time_step"] = self.step
        _check_stroke_limits(values["stroke_limits"], self, parameters)
        return ResolvedOptions(**values, steps=self.steps)

    @classmethod
    def from_mapping(cls, options: Mapping[str, Any]) -> SolverOptions:
        """From keyword options; an unknown name raises OptionError listing the known ones."""
        unknown = sorted(set(options) - set(OPTION_RULES))
        if unknown:
            raise OptionError(
                unknown[0], options[unknown[0]], f"one of the options {', '.join(OPTION_RULES)}"
            )
        return cls(**dict(options))

    @property
    def steps(self) -> int:
        """Number of steps spanning the duration (the step is rounded down to divide it)."""
        step = OPTION_RULES["time_step"].resolve(self.time_step, self, None)
        return max(1, math.ceil(self.duration / step - 1e-9))

    @property
    def step(self) -> float:
        """The step actually taken [s]: ``duration / steps``."""
        return self.duration / self.steps


@dataclass(frozen=True)
class ResolvedOptions:
    """The options one run reads: the fields of :class:`SolverOptions` under the same names,
    every None replaced by its rule's fallback (:meth:`SolverOptions.resolve`).

    ``time_step`` is the step taken, ``duration / steps`` [s]; ``stroke_limits`` is None
    where no stroke-out is watched (the paper's linear law); ``tensioner_stiffness`` and
    ``dynamic_tension_limit`` stay None where their default is per sample. Force-balance
    options hold their fallback in either formulation; the paper's does not read them.
    """

    duration: float
    time_step: float
    tolerance: float
    dat_model: str
    drag: bool
    mud_friction: str
    mud_friction_sign: float
    frontal_force_sign: float
    collision_margin: float
    keep_time_series: bool
    formulation: str
    inertia: str
    stroke_limits: tuple[float, float] | None
    tension_basis: str | float
    tensioner_stiffness: float | None
    dynamic_tension_limit: float | None
    anti_recoil: bool
    ars_direction: str
    clearance_margin: float
    tensioner_force_limit: float
    effective_tension_limit: float
    lmrp_velocity_limit: float
    ars_trigger: str
    ars_trigger_velocity: float
    ars_trigger_stroke: float
    ars_end_state: str
    ars_end_delay: float
    units_lost_at_eds: int
    telescopic_joint_stroke: tuple[float, float] | None
    recoil_window: float
    top_out_speed_limit: float
    settled_stroke_margin: float
    criteria: str
    heave: str
    wave_spectrum: Any
    spectrum_normalisation: str
    rao: Any
    wave_components: int
    frequency_band: tuple[float, float]
    component_amplitudes: str
    keep_heave_components: bool
    steps: int

    @property
    def force_balance(self) -> bool:
        """True for the engineering formulation (model-spec-engineering)."""
        return self.formulation == "force_balance"


def _check_stroke_limits(limits, given: SolverOptions, parameters: RecoilParameters) -> None:
    """OptionError where a nonlinear law's stroke limits leave a gas volume <= 0 (E3.2)."""
    p = parameters
    if (
        limits is not None
        and given.dat_model == "nonlinear"
        and not (
            p.rod_end_volume + p.rod_end_area * limits[0] > 0.0
            and p.rear_end_volume - p.rear_end_area * limits[1] > 0.0
        )
    ):
        raise OptionError(
            "stroke_limits",
            given.stroke_limits,
            f"limits inside the gas volumes, ({-p.rod_end_volume / p.rod_end_area:.4g}, "
            f"{p.rear_end_volume / p.rear_end_area:.4g}) m exclusive",
        )


def stored_options(attrs: Mapping[str, Any]) -> dict[str, Any]:
    """The ``solver_options`` JSON attribute of a dataset (the options a study file set),
    decoded; ``{}`` (the defaults) when it is missing or empty. The one decoder of it."""
    options = attrs.get("solver_options", {})
    if isinstance(options, str):
        return dict(json.loads(options)) if options else {}
    return dict(options or {})
