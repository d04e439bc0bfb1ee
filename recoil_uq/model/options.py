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
from recoil_uq.model.physics.rao import RAO_NAMES, HeaveRAO, SdofRAO, UnityRAO, rao_from_columns
from recoil_uq.model.physics.realisation import MAX_COMPONENTS
from recoil_uq.model.physics.riser import INERTIAS
from recoil_uq.model.physics.spectrum import SpectrumTable

__all__ = [
    "SolverOptions",
    "OptionError",
    "stored_options",
    "OptionRule",
    "OPTION_RULES",
    "DEFAULT_DURATION",
    "DEFAULT_IRREGULAR_DURATION",
    "DEFAULT_TIME_STEP",
    "MAX_DURATION",
    "MAX_COLLISION_MARGIN",
    "FORCE_BALANCE_OPTIONS",
    "SEA_STATE_OPTIONS",
    "rao_label",
]

#: Simulated time after disconnection when ``duration`` is not given [s].
DEFAULT_DURATION = 30.0
#: The same for ``heave="irregular"`` [s] (seastate-spec §5: 7.5 peak periods at Tp 12 s).
DEFAULT_IRREGULAR_DURATION = 90.0
#: Step used when ``time_step=None`` [s]; meets 1 mm / 0.02 s over the ranges of model-spec §7
#: with a margin of 3 or more (see ``tests/model/test_solver_reference.py``, docs/model.md).
DEFAULT_TIME_STEP = 0.05
#: Longest simulated duration accepted [s], and the largest |collision_margin| [m].
MAX_DURATION = 3600.0
MAX_COLLISION_MARGIN = 1000.0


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
    """

    kind: str
    unit: str = ""
    low: float = -math.inf
    high: float = math.inf
    low_open: bool = False
    choices: tuple = ()
    help: str = ""
    optional: bool = False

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


#: The rule of every option; ``time_step`` is further bounded by the duration.
OPTION_RULES: dict[str, OptionRule] = {
    "duration": OptionRule(
        "number", "s", 0.0, MAX_DURATION, low_open=True, help="simulated time after disconnection"
    ),
    "time_step": OptionRule(
        "number",
        "s",
        0.0,
        MAX_DURATION,
        low_open=True,
        help="integration step (rounded down to divide the duration)",
    ),
    "dat_model": OptionRule(
        "choice",
        choices=("linear", "nonlinear"),
        help="tensioner as the linear spring Kt or the gas law Eq. (3)",
    ),
    "drag": OptionRule("bool", help="hydrodynamic drag on the blocks, Eq. (8)"),
    "mud_friction": OptionRule(
        "choice",
        choices=("printed", "darcy"),
        help="annulus pressure drop as printed (A-2) or Darcy-Weisbach",
    ),
    "mud_friction_sign": OptionRule("sign", help="sign of the riser-wall friction Ff/3"),
    "frontal_force_sign": OptionRule("sign", help="sign of the frontal force Fend on the LMRP"),
    "collision_margin": OptionRule(
        "number",
        "m",
        -MAX_COLLISION_MARGIN,
        MAX_COLLISION_MARGIN,
        help="collision: minimum clearance below this",
    ),
    "keep_time_series": OptionRule("bool", help="also return the time series"),
    # The engineering formulation, model-spec-engineering E1-E9.
    "formulation": OptionRule(
        "choice",
        choices=("wang_gao_2019", "force_balance"),
        help="the paper's displacement model or the force balance (E1)",
    ),
    "inertia": OptionRule(
        "choice",
        choices=INERTIAS,
        optional=True,
        help="block inertia (E4.3); None: submerged (paper), dry (force balance)",
    ),
    "stroke_limits": OptionRule(
        "limits",
        "m",
        optional=True,
        help="piston stroke limits (s_down, s_up) from mid-stroke (E4.4)",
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
        "number",
        "N",
        0.0,
        math.inf,
        low_open=True,
        optional=True,
        help="dynamic tension limit DTL (E2.4); None: T_ref/0.9",
    ),
    "anti_recoil": OptionRule("bool", optional=True, help="anti-recoil valve (E6); None: off"),
    "ars_direction": OptionRule(
        "choice",
        choices=("up", "both"),
        optional=True,
        help="strokes the valve throttles (E6.3); None: up",
    ),
    "clearance_margin": OptionRule(
        "number",
        "m",
        -MAX_COLLISION_MARGIN,
        MAX_COLLISION_MARGIN,
        optional=True,
        help="clearance check limit (E8); None: 1 m",
    ),
    "tensioner_force_limit": OptionRule(
        "number",
        "N",
        -math.inf,
        math.inf,
        optional=True,
        help="min_tension check limit (E8); None: 0 N",
    ),
    "effective_tension_limit": OptionRule(
        "number",
        "N",
        -math.inf,
        math.inf,
        optional=True,
        help="effective tension check limits (E8); None: 0 N",
    ),
    "lmrp_velocity_limit": OptionRule(
        "number",
        "m/s",
        0.0,
        math.inf,
        low_open=True,
        optional=True,
        help="LMRP up-velocity check limit (E8); None: 5 m/s",
    ),
    # Irregular heave (seastate-spec §4.1)
    "heave": OptionRule(
        "choice",
        choices=("regular", "irregular"),
        help="heave A sin(wt + phi), or a sea state (JONSWAP x RAO)",
    ),
    "wave_spectrum": OptionRule("spectrum", help="wave spectrum: JONSWAP or a table"),
    "spectrum_normalisation": OptionRule(
        "choice",
        choices=("dnv", "exact"),
        help="JONSWAP A_gamma: 1 - 0.287 ln(gamma), or m0 = Hs^2/16",
    ),
    "rao": OptionRule("rao", help="heave RAO at the moonpool"),
    "wave_components": OptionRule(
        "integer", "", 1, MAX_COMPONENTS, help="number N of wave components"
    ),
    "frequency_band": OptionRule("band", help="realisation band (b_lo, b_hi) x peak frequency"),
    "component_amplitudes": OptionRule(
        "choice",
        choices=("rayleigh", "deterministic"),
        help="Rayleigh-distributed or deterministic amplitudes",
    ),
    "keep_heave_components": OptionRule("bool", help="also return the heave components"),
}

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

    ``duration`` None means :data:`DEFAULT_DURATION` (:data:`DEFAULT_IRREGULAR_DURATION`
    with ``heave="irregular"``); ``time_step`` None means
    :data:`DEFAULT_TIME_STEP`. Every field is checked against :data:`OPTION_RULES` on
    construction.
    """

    duration: float | None = None
    time_step: float | None = None
    dat_model: str = "linear"
    drag: bool = True
    mud_friction: str = "printed"
    mud_friction_sign: float = -1.0
    frontal_force_sign: float = -1.0
    collision_margin: float = 0.0
    keep_time_series: bool = False
    formulation: str = "wang_gao_2019"
    inertia: str | None = None
    stroke_limits: tuple[float, float] | None = None
    tension_basis: str | float | None = None
    tensioner_stiffness: float | None = None
    dynamic_tension_limit: float | None = None
    anti_recoil: bool | None = None
    ars_direction: str | None = None
    clearance_margin: float | None = None
    tensioner_force_limit: float | None = None
    effective_tension_limit: float | None = None
    lmrp_velocity_limit: float | None = None
    heave: str = "regular"
    wave_spectrum: Any = "jonswap"
    spectrum_normalisation: str = "dnv"
    rao: Any = "sdof"
    wave_components: int = 256
    frequency_band: tuple[float, float] = (0.5, 4.0)
    component_amplitudes: str = "rayleigh"
    keep_heave_components: bool = False

    def __post_init__(self):
        heave = OPTION_RULES["heave"].check("heave", self.heave)
        default = DEFAULT_IRREGULAR_DURATION if heave == "irregular" else DEFAULT_DURATION
        duration = default if self.duration is None else self.duration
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

    @property
    def anti_recoil_on(self) -> bool:
        """The anti-recoil valve is modelled (E6)."""
        return bool(self.anti_recoil)

    def resolved_inertia(self) -> str:
        """The inertia option with its per-formulation default (E4.3)."""
        if self.inertia is not None:
            return self.inertia
        return "dry" if self.force_balance else "submerged"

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
        step = DEFAULT_TIME_STEP if self.time_step is None else self.time_step
        return max(1, math.ceil(self.duration / step - 1e-9))

    @property
    def step(self) -> float:
        """The step actually taken [s]: ``duration / steps``."""
        return self.duration / self.steps


def stored_options(attrs: Mapping[str, Any]) -> dict[str, Any]:
    """The ``solver_options`` JSON attribute of a dataset (the options a study file set),
    decoded; ``{}`` (the defaults) when it is missing or empty. The one decoder of it."""
    options = attrs.get("solver_options", {})
    if isinstance(options, str):
        return dict(json.loads(options)) if options else {}
    return dict(options or {})
