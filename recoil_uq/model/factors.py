"""The study factors (model-spec §7): names, units, base values, ranges, sweep values.

A *factor* is an input that a study varies per sample. Every other physical input stays at
the parameter set (:mod:`recoil_uq.model.params`). Factor values are SI except ``phase_deg``,
whose unit is in its name (degrees are what engineers quote for the heave phase).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from recoil_uq.errors import ModelError
from recoil_uq.model.options import MAX_DURATION
from recoil_uq.model.params import INCH, RecoilParameters, wang_gao_2019
from recoil_uq.model.physics.realisation import (
    MAX_DISCONNECT_TIME,
    SEED_LIMIT,
    sea_state_violations,
)

__all__ = [
    "Factor",
    "FACTORS",
    "FACTOR_NAMES",
    "PAPER_FACTORS",
    "REGULAR_HEAVE_FACTORS",
    "SEA_STATE_FACTORS",
    "SPECTRUM_FACTORS",
    "HEAVE_MODES",
    "RISER_GEOMETRY_GROUP",
    "factor_names",
    "base_values",
    "resolve_samples",
    "physical_violations",
    "Physical",
    "refuse_unphysical",
    "range_problem",
    "study_range_note",
    "unit_slip",
    "FORCE_BALANCE_FACTORS",
    "ARS_FACTORS",
    "ENGINEERING_FACTORS",
    "check_factor_scope",
]

#: Group name of ``riser_outer_diameter`` and ``riser_wall_thickness`` in Morris/Sobol designs.
RISER_GEOMETRY_GROUP = "riser geometry"


@dataclass(frozen=True)
class Physical:
    """The values a factor can have at all (not the study range), and why.

    Below ``low`` (or at it, when ``low_open``) a sample is *physically impossible*: the
    solver flags it per sample (``status = "invalid input: ..."``, :func:`physical_violations`)
    and solves the others, so a study whose distribution reaches that edge loses no other
    run. Above ``high`` (or at it, when ``high_open``) the value is *wrong input*, a unit
    slip (millimetres under a metre key) or a typo: :func:`refuse_unphysical` refuses the whole
    call before any work, unless ``ceiling`` is false, where ``high`` is a bound of the
    model's validity that is flagged per sample like the floor (the sea-state factors,
    :func:`~recoil_uq.model.physics.realisation.sea_state_violations`). ``low = None``: the
    floor is ``seawater_density`` of the parameter set (the mud). ``reason`` says, in one
    line, why the range ends where it does.
    """

    low: float | None = -math.inf
    high: float = math.inf
    low_open: bool = False
    high_open: bool = False
    reason: str = ""
    ceiling: bool = True

    def text(self, unit: str, floor: float | None = None) -> str:
        """The range as ``(0, 12000] m`` (``floor``: the value of a parameter floor, else
        its name)."""
        low = floor if self.low is None else self.low
        low_text = "seawater_density" if low is None else f"{low:g}"
        unit = "" if unit == "1" else f" {unit}"
        return (
            f"{'(' if self.low_open or low == -math.inf else '['}{low_text}, {self.high:g}"
            f"{')' if self.high_open or self.high == math.inf else ']'}{unit}"
        )

    def above(self, values: np.ndarray) -> np.ndarray:
        """Where ``values`` lie beyond the ceiling."""
        return values >= self.high if self.high_open else values > self.high

    def below(self, values: np.ndarray, floor: float | None = None) -> np.ndarray:
        """Where ``values`` lie below the floor (``floor``: the value of a parameter floor)."""
        low = floor if self.low is None else self.low
        return values <= low if self.low_open else values < low


@dataclass(frozen=True)
class Factor:
    """One study factor: its name in files and datasets, unit, range and sweep values.

    ``low``/``high`` are the global range of model-spec §7 (``high`` excluded when
    ``high_inclusive`` is false, as for the phase), the default range of a sensitivity
    design. ``accepted_low`` (default ``low``) is the smallest value a study may give.
    ``sweep_values`` are the Section 4.4 sweep values of the paper. ``display_unit`` and
    ``display_scale`` say how tables, figures and study files show the factor to people
    (riser diameters in mm: value [m] × 1000); the data stay SI. ``physical`` is the range
    of values the factor can have at all, wider than the study range (:class:`Physical`:
    the policy of every entry point, docs/model.md "Factor ranges").
    """

    name: str
    unit: str
    long_name: str
    low: float
    high: float
    sweep_values: tuple[float, ...]
    high_inclusive: bool = True
    group: str | None = None
    accepted_low: float | None = None
    display_unit: str = ""
    display_scale: float = 1.0
    short: str = ""
    physical: Physical = Physical()

    @property
    def short_label(self) -> str:
        """A few characters naming the factor in figure legends (``short``, else the name)."""
        return self.short or self.name.replace("_", " ")

    @property
    def shown_unit(self) -> str:
        """The unit people read the factor in (``display_unit``, else the SI unit)."""
        return self.display_unit or self.unit

    def base(self, parameters: RecoilParameters = wang_gao_2019) -> float:
        """Base-case value of this factor for ``parameters`` [unit of the factor]."""
        return _BASE[self.name](parameters)

    @property
    def accepted(self) -> float:
        """The smallest value a study may give [unit of the factor]."""
        return self.low if self.accepted_low is None else self.accepted_low

    def contains(self, value: float, bound: bool = False) -> bool:
        """True when ``value`` lies in the accepted range (``bound``: the excluded high end
        too, as a range bound)."""
        return self.accepted <= value and (
            value <= self.high if self.high_inclusive or bound else value < self.high
        )

    def range_text(self) -> str:
        return f"[{self.accepted:g}, {self.high:g}{']' if self.high_inclusive else ')'} {self.unit}"


_PI = math.pi
FACTORS: dict[str, Factor] = {
    f.name: f
    for f in (
        Factor(
            "phase_deg",
            "deg",
            "heave phase at disconnection",
            0.0,
            360.0,
            tuple(float(p) for p in range(0, 360, 30)),
            high_inclusive=False,
            short="phase",
            physical=Physical(reason="the heave is periodic in the phase: every angle is physical"),
        ),
        Factor(
            "water_depth",
            "m",
            "water depth (riser length)",
            500.0,
            3000.0,
            (500.0, 1000.0, 1500.0, 2000.0, 2500.0, 3000.0),
            short="depth",
            physical=Physical(
                0.0,
                12000.0,
                low_open=True,
                reason="no sea is deeper than 11 km, the Challenger Deep",
            ),
        ),
        # Accepted from 0.5 m: the physically bounded box of seastate-spec §7.3 starts there.
        Factor(
            "heave_amplitude",
            "m",
            "heave amplitude",
            2.21,
            13.26,
            (2.21, 4.42, 8.84, 13.26),
            accepted_low=0.5,
            short="heave",
            physical=Physical(0.0, 30.0, reason="no vessel heaves 30 m, in any sea state"),
        ),
        Factor(
            "heave_frequency",
            "rad/s",
            "heave circular frequency",
            _PI / 20,
            _PI / 2,
            (_PI / 20, _PI / 10, _PI / 5, _PI / 4, _PI / 3, _PI / 2),
            short="ω",
            physical=Physical(
                0.0,
                6.0,
                low_open=True,
                reason="a heave period under 1.05 s is vibration, not vessel heave",
            ),
        ),
        Factor(
            "dat_stiffness_factor",
            "1",
            "DAT stiffness factor (multiple of K)",
            0.5,
            4.0,
            (0.5, 1.0, 2.0, 4.0),
            short="DAT ×",
            physical=Physical(
                0.0,
                100.0,
                low_open=True,
                reason="a hundredfold DAT stiffness is a rigid link, not a tensioner",
            ),
        ),
        Factor(
            "riser_outer_diameter",
            "m",
            "riser outer diameter",
            0.4826,
            0.5842,
            (0.4826, 0.5334, 0.5842),
            group=RISER_GEOMETRY_GROUP,
            display_unit="mm",
            display_scale=1000.0,
            short="OD",
            physical=Physical(
                0.0,
                2.0,
                low_open=True,
                reason="no drilling riser is 2 m across, the largest are about 0.6 m",
            ),
        ),
        Factor(
            "riser_wall_thickness",
            "m",
            "riser wall thickness",
            0.01905,
            0.03175,
            (0.01905, 0.0254, 0.03175),
            group=RISER_GEOMETRY_GROUP,
            display_unit="mm",
            display_scale=1000.0,
            short="wall",
            physical=Physical(
                0.0,
                1.0,
                low_open=True,
                reason="a wall is thinner than the radius of the widest riser",
            ),
        ),
        # model-spec-engineering E9.1
        Factor(
            "top_tension_ratio",
            "1",
            "tension setting / reference top tension",
            0.75,
            1.3,
            (0.75, 0.9, 1.0, 1.1, 1.3),
            short="T/Tref",
            physical=Physical(
                0.0,
                10.0,
                low_open=True,
                reason="ten times the reference top tension is beyond any tensioner system",
            ),
        ),
        Factor(
            "ars_delay",
            "s",
            "anti-recoil valve delay before closure (negative: armed before unlatch)",
            -5.0,
            2.0,
            (-1.0, 0.0, 0.5, 1.0, 2.0),
            short="ARS delay",
            physical=Physical(
                -30.0,
                MAX_DURATION,
                # max_arm_time (at most 30 s) bounds it per sample (rig R9)
                reason="armed over 30 s before unlatch or closing after the run is no control",
            ),
        ),
        Factor(
            "ars_ramp_time",
            "s",
            "anti-recoil valve closing time",
            0.2,
            3.0,
            (0.2, 1.0, 2.0, 3.0),
            short="ARS ramp",
            physical=Physical(
                0.0,
                MAX_DURATION,
                low_open=True,
                reason="a valve that closes after the longest simulated duration never acts",
            ),
        ),
        Factor(
            "ars_orifice_diameter",
            "m",
            "anti-recoil residual orifice diameter",
            0.0381,
            0.1524,
            (0.0381, 0.0508, 0.0762, 0.1016, 0.1524),
            display_unit="in",
            display_scale=1.0 / INCH,
            short="orifice",
            # E10.4.7: a 10 m orifice is the vanishing valve, the case without it
            physical=Physical(
                0.0,
                low_open=True,
                reason="a wide orifice is the vanishing valve, the case without it (E10.4.7)",
            ),
        ),
        Factor(
            "mud_density",
            "kg/m3",
            "drilling mud density",
            1200.0,
            2000.0,
            (1200.0, 1400.0, 1600.0, 1800.0, 2000.0),
            short="mud",
            physical=Physical(
                None,
                3000.0,
                low_open=True,
                reason="no drilling mud is heavier than 3000 kg/m3, the heaviest are about 2.6 SG",
            ),
        ),
        # Sea state of heave="irregular" (seastate-spec §4.2); ranges are the study ranges.
        Factor(
            "significant_wave_height",
            "m",
            "significant wave height Hs",
            0.5,
            15.0,
            (1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0),
            short="Hs",
            physical=Physical(
                0.0, 30.0, low_open=True, reason="the largest Hs ever measured is under 20 m"
            ),
        ),
        Factor(
            "peak_period",
            "s",
            "spectral peak period Tp",
            3.0,
            25.0,
            (6.0, 8.0, 10.0, 12.0, 14.0, 16.0, 18.0, 20.0),
            short="Tp",
            physical=Physical(
                0.0, 40.0, low_open=True, reason="no wind sea or swell peaks beyond 40 s"
            ),
        ),
        Factor(
            "peak_enhancement",
            "1",
            "JONSWAP peak enhancement factor gamma",
            1.0,
            7.0,
            (1.0, 2.0, 3.3, 5.0, 7.0),
            short="γ",
            physical=Physical(
                1.0,
                7.0,
                reason="the JONSWAP form holds for gamma in [1, 7], flagged per sample",
                ceiling=False,
            ),
        ),
        Factor(
            "wave_seed",
            "1",
            "seed of the wave realisation (PCG64)",
            0.0,
            float(SEED_LIMIT),
            (0.0,),
            high_inclusive=False,
            short="seed",
            physical=Physical(
                0.0,
                float(SEED_LIMIT),
                high_open=True,
                reason="an integer seed of PCG64 below 2**53, flagged per sample",
                ceiling=False,
            ),
        ),
        Factor(
            "disconnect_time",
            "s",
            "disconnect instant in the wave realisation",
            0.0,
            MAX_DISCONNECT_TIME,
            (0.0, 90.0, 180.0, 270.0),
            short="t_d",
            physical=Physical(
                0.0,
                MAX_DISCONNECT_TIME,
                reason="the realisation is generated for its first hour, flagged per sample",
                ceiling=False,
            ),
        ),
    )
}
#: The regular-heave heave factors: the sinusoid A sin(ωt + φ) of model-spec §5.
REGULAR_HEAVE_FACTORS: tuple[str, ...] = ("phase_deg", "heave_amplitude", "heave_frequency")
#: The sea-state factors of heave="irregular" (seastate-spec §4.2).
SEA_STATE_FACTORS: tuple[str, ...] = (
    "significant_wave_height",
    "peak_period",
    "peak_enhancement",
    "wave_seed",
    "disconnect_time",
)
#: Sea-state factors that explicit ``heave_components`` replace (all but the instant).
SPECTRUM_FACTORS: tuple[str, ...] = SEA_STATE_FACTORS[:4]
#: The seven factors of the paper's model (model-spec §7, Section 4.4 of the paper).
PAPER_FACTORS: tuple[str, ...] = (
    "phase_deg",
    "water_depth",
    "heave_amplitude",
    "heave_frequency",
    "dat_stiffness_factor",
    "riser_outer_diameter",
    "riser_wall_thickness",
)
#: The factors of the default model (regular heave), in the column order of designs.
FACTOR_NAMES: tuple[str, ...] = tuple(n for n in FACTORS if n not in SEA_STATE_FACTORS)
HEAVE_MODES = ("regular", "irregular")


def factor_names(heave: str = "regular") -> tuple[str, ...]:
    """The factors a model with ``heave`` ("regular" or "irregular") takes, in column order.

    Irregular heave replaces the three sinusoid factors by the sea-state factors.
    """
    if heave == "regular":
        return FACTOR_NAMES
    if heave == "irregular":
        return tuple(n for n in FACTOR_NAMES if n not in REGULAR_HEAVE_FACTORS) + SEA_STATE_FACTORS
    raise ValueError(f"heave = {heave!r}; allowed: {', '.join(map(repr, HEAVE_MODES))}")


_BASE = {
    "phase_deg": lambda p: 0.0,
    "water_depth": lambda p: p.water_depth,
    "heave_amplitude": lambda p: p.heave_amplitude,
    "heave_frequency": lambda p: p.heave_frequency,
    "dat_stiffness_factor": lambda p: 1.0,
    "riser_outer_diameter": lambda p: p.riser_outer_diameter,
    "riser_wall_thickness": lambda p: 0.5 * (p.riser_outer_diameter - p.riser_inner_diameter),
    "significant_wave_height": lambda p: 6.0,  # [G] seastate-spec §4.2
    "peak_period": lambda p: 12.0,  # [G]
    "peak_enhancement": lambda p: 3.3,  # [L] DNV-RP-C205
    "wave_seed": lambda p: 0.0,
    "disconnect_time": lambda p: 0.0,
    "top_tension_ratio": lambda p: 1.0,
    "ars_delay": lambda p: 0.0,
    "ars_ramp_time": lambda p: 1.0,
    "ars_orifice_diameter": lambda p: 0.0762,
    "mud_density": lambda p: p.mud_density,
}

#: Factors only the force balance takes (E1); the ``ars_*`` ones also need the valve.
FORCE_BALANCE_FACTORS = ("top_tension_ratio", "ars_delay", "ars_ramp_time", "ars_orifice_diameter")
ARS_FACTORS = ("ars_delay", "ars_ramp_time", "ars_orifice_diameter")
#: The factors model-spec-engineering E9.1 added to the seven of model-spec §7.
ENGINEERING_FACTORS = FORCE_BALANCE_FACTORS + ("mud_density",)


def check_factor_scope(
    samples: pd.DataFrame | Mapping[str, object],
    force_balance: bool,
    anti_recoil: bool,
    parameters: RecoilParameters = wang_gao_2019,
) -> None:
    """Refuse force-balance factors where the run cannot use them (E1, E9.1).

    A column that holds only the factor's base value is accepted anywhere (study designs carry
    every factor, the unvaried ones at the base case). Raises :class:`ModelError` (a
    ``ValueError``) naming the factor.
    """
    names = samples.columns if isinstance(samples, pd.DataFrame) else list(samples)
    base = base_values(parameters)
    for name in names:
        if name not in FORCE_BALANCE_FACTORS:
            continue
        values = np.atleast_1d(np.asarray(samples[name], dtype=float))
        if np.all(values == base[name]):
            continue
        if not force_balance:
            raise ModelError(
                f"factor {name!r}: only formulation='force_balance' takes it; "
                "allowed with 'wang_gao_2019': absent or its base value "
                f"{base[name]:g}"
            )
        if name in ARS_FACTORS and not anti_recoil:
            raise ModelError(
                f"factor {name!r}: needs anti_recoil=True; allowed without the "
                f"valve: absent or its base value {base[name]:g}"
            )


def base_values(
    parameters: RecoilParameters = wang_gao_2019, heave: str = "regular"
) -> dict[str, float]:
    """Base-case value of every factor of the ``heave`` mode (:func:`factor_names`)."""
    return {name: FACTORS[name].base(parameters) for name in factor_names(heave)}


def resolve_samples(
    samples: pd.DataFrame | Mapping[str, object],
    parameters: RecoilParameters = wang_gao_2019,
    *,
    heave: str = "regular",
    unused: Mapping[str, Sequence[str]] | None = None,
    optional: Sequence[str] = (),
    size: int | None = None,
) -> dict[str, np.ndarray]:
    """The factors of :func:`factor_names` ``(heave)`` as float arrays of one common length,
    missing ones at the base case.

    Raises ``ValueError`` naming the offending factor for an unknown name, a non-numeric or
    non-finite value, arrays of different lengths, or a factor the heave mode does not use
    (seastate-spec §4.2: the sinusoid factors with irregular heave, the sea-state factors
    with regular heave).

    Parameters
    ----------
    unused : mapping of str to names, optional
        Factors something else replaces, by what replaces them (e.g. ``"heave_components"``):
        they are left out, and giving one is a ValueError naming both.
    optional : names
        Factors that are returned only when given (no base value).
    size : int, optional
        Number of samples when no factor array says it (explicit per-sample components).
    """
    if isinstance(samples, pd.DataFrame):
        columns = {str(c): samples[c].to_numpy() for c in samples.columns}
    elif isinstance(samples, Mapping):
        columns = {str(k): v for k, v in samples.items()}
    else:
        raise ModelError(
            "samples must be a pandas DataFrame or a mapping of factor names to "
            f"arrays, got {type(samples).__name__}"
        )
    unknown = sorted(set(columns) - set(FACTORS))
    if unknown:
        raise ModelError(f"unknown factor(s) {unknown}; known factors: {list(FACTORS)}")
    names = factor_names(heave)
    wrong = [n for n in FACTORS if n in columns and n not in names]
    if wrong:
        raise ModelError(f"heave={heave!r} does not use factor(s) {wrong}")
    for replacement, replaced in (unused or {}).items():
        wrong = [n for n in replaced if n in columns]
        if wrong:
            raise ModelError(f"{replacement} does not use factor(s) {wrong}")
        names = tuple(n for n in names if n not in replaced)
    names = tuple(n for n in names if n in columns or n not in optional)
    arrays: dict[str, np.ndarray] = {}
    for name, values in columns.items():
        array = _real_array(name, values)
        if array.ndim != 1:
            raise ModelError(
                f"factor {name!r}: expected a 1-D array over samples, got shape {array.shape}"
            )
        bad = np.flatnonzero(~np.isfinite(array))
        if bad.size:
            raise ModelError(
                f"factor {name!r}: non-finite value {float(array[bad[0]])!r} at sample "
                f"{bad[0]}; allowed range {FACTORS[name].range_text()}"
            )
        arrays[name] = array
    lengths = {name: a.size for name, a in arrays.items() if a.size != 1}
    if len(set(lengths.values())) > 1:
        raise ModelError(f"factor arrays have different lengths: {lengths}")
    n = next(iter(lengths.values()), 1 if size is None else size)
    if n == 0:
        raise ModelError("samples is empty: give at least one sample")
    if size is not None and n != size:
        raise ModelError(f"factor arrays have {n} samples, heave_components {size}")
    base = base_values(parameters, heave)
    return {
        name: np.broadcast_to(arrays.get(name, base[name]), (n,)).astype(float) for name in names
    }


def _real_array(name: str, values) -> np.ndarray:
    """``values`` as a float array; booleans, strings and complex numbers are refused."""
    array = np.atleast_1d(np.asarray(values))
    if array.dtype.kind == "O":  # mixed Python objects: the only case inspected one by one
        odd = [
            v
            for v in array.ravel()
            if isinstance(v, (bool, np.bool_, str, bytes, complex)) or not _is_real(v)
        ]
        if not odd:
            return array.astype(float)
        bad = odd[0]
    elif array.dtype.kind in "iuf":
        return array.astype(float)
    else:  # bool, complex, strings
        bad = array.ravel()[0].item() if array.size else None
    raise ModelError(
        f"factor {name!r}: values must be real numbers [{FACTORS[name].unit}], got {bad!r}"
    )


def _is_real(value) -> bool:
    try:
        float(value)
    except (TypeError, ValueError):
        return False
    return True


#: Smallest radial gap between riser bore and drill pipe that the mud model takes [m]:
#: below it the annulus friction has no physical meaning (and overflows).
MIN_ANNULUS_GAP = 0.005


def physical_violations(
    factors: Mapping[str, np.ndarray], parameters: RecoilParameters = wang_gao_2019
) -> np.ndarray:
    """Per-sample reason ('' when fine) for factor values no riser or sea state can have.

    These are flagged per sample by the solver, not raised: a study at the edge of its ranges
    must not lose its other samples to one impossible combination. The floors are those of
    the factor table (:attr:`Factor.physical`, below which a value is impossible), then the
    combinations: a riser bore wide enough around the drill pipe; the sea-state factors are
    checked by :func:`~recoil_uq.model.physics.realisation.sea_state_violations`.
    """
    depth = factors["water_depth"]
    outer = factors["riser_outer_diameter"]
    wall = factors["riser_wall_thickness"]
    inner = outer - 2.0 * wall
    pipe = parameters.drill_pipe_outer_diameter
    checks = []
    for name, factor in FACTORS.items():  # in table order: the first reason is reported
        if name in SEA_STATE_FACTORS or name not in factors:
            continue  # only the factors of the sample's heave mode are there
        checks.extend(_floor_check(factor, factors[name], parameters))
        if name == "riser_wall_thickness":
            checks += [
                (
                    inner <= pipe,
                    f"riser inner diameter (outer - 2 wall) must exceed the drill pipe "
                    f"outer diameter {pipe} m",
                ),
                (
                    inner - pipe < 2 * MIN_ANNULUS_GAP,
                    f"the annulus between riser bore and drill pipe must be at least "
                    f"{MIN_ANNULUS_GAP * 1e3:g} mm wide",
                ),
            ]
    reasons = np.full(depth.shape, "", dtype=object)
    for violated, text in checks:
        fresh = violated & (reasons == "")
        reasons[fresh] = "invalid input: " + text
    sea = sea_state_violations(**{n: factors[n] for n in SEA_STATE_FACTORS if n in factors})
    fresh = (np.broadcast_to(sea, depth.shape) != "") & (reasons == "")
    reasons[fresh] = np.broadcast_to(sea, depth.shape)[fresh]
    return reasons


def _floor_check(factor: Factor, values: np.ndarray, parameters: RecoilParameters) -> list:
    """``[(violated, text)]`` of the physical floor of ``factor`` (none for the phase)."""
    physical = factor.physical
    if physical.low is None:  # the mud: heavier than the seawater of the parameter set
        floor = parameters.seawater_density
        return [
            (
                physical.below(values, floor),
                f"{factor.name} must exceed seawater_density {floor:g} {factor.unit}",
            )
        ]
    if physical.low == -math.inf:
        return []
    unit = "" if factor.unit == "1" else f" {factor.unit}"
    relation = ">" if physical.low_open else ">="
    return [(physical.below(values), f"{factor.name} must be {relation} {physical.low:g}{unit}")]


def unit_slip(name: str, value: float) -> tuple[str, float] | None:
    """``(display unit, SI value)`` when ``value``, read in the factor's display unit
    (millimetres for the riser, inches for the orifice), lies in the study range: what a
    value typed in the wrong unit was probably meant to be; else None."""
    factor = FACTORS[name]
    if not factor.display_unit:
        return None
    meant = float(value) / factor.display_scale
    return (factor.display_unit, meant) if factor.contains(meant) else None


def refuse_unphysical(factors: Mapping[str, np.ndarray], where: str = "") -> None:
    """Raise :class:`ModelError` for the first factor value above its physical ceiling
    (:class:`Physical`): wrong input for the whole call, before any work.

    The message names the factor, the value (and its sample), the physical range and why it
    ends there, the study range, and the unit the value looks like it was typed in (``it looks
    like millimetres: give riser_outer_diameter = 0.5334 m``). ``where`` prefixes it (a
    study file, a design).
    """
    for name, values in factors.items():
        factor = FACTORS.get(name)
        if factor is None or not factor.physical.ceiling:
            continue
        values = np.asarray(values, dtype=float)
        above = np.flatnonzero(factor.physical.above(values))
        if above.size == 0:
            continue
        value = float(values[above[0]])
        sample = f" (sample {above[0]} of {values.size})" if values.size > 1 else ""
        raise ModelError(f"{where}{range_problem(name, value)}{sample}")


def range_problem(name: str, value: float) -> str:
    """``"water_depth = 100000: outside the physical range (0, 12000] m (why); ..."``: the one
    message of a value above the physical ceiling, whichever entry point it came through."""
    factor = FACTORS[name]
    physical = factor.physical
    text = (
        f"{name} = {value:g}: outside the physical range "
        f"{physical.text(factor.unit)} ({physical.reason}); the study range is "
        f"{factor.range_text()}"
    )
    slip = unit_slip(name, value)
    if slip is not None:
        unit, meant = slip
        text += (
            f"; it looks like {_UNIT_WORDS.get(unit, unit)}: give {name} = {meant:g} {factor.unit}"
        )
    return text


#: How a display unit is named in the hint of :func:`range_problem`.
_UNIT_WORDS = {"mm": "millimetres", "in": "inches"}


def study_range_note(
    factors: Mapping[str, np.ndarray], parameters: RecoilParameters = wang_gao_2019
) -> str | None:
    """One line on the physical factor values outside the study range (model-spec §7): they
    run, the model is only validated inside it. None when there are none.

    ``"water_depth 6000 m (1 of 3 samples) outside the study range [500, 3000] m; ..."``: per
    factor the value furthest outside. Impossible values (below the floor: flagged per sample)
    and values above the ceiling (refused) are not counted, nor the samples of an impossible
    combination.
    """
    possible = physical_violations(factors, parameters) == ""  # the others are flagged
    parts = []
    for name, values in factors.items():
        factor = FACTORS.get(name)
        if factor is None:
            continue
        values = np.asarray(values, dtype=float)
        physical = possible & ~factor.physical.above(values)
        # as a range bound: the excluded end too (phase 360 deg, the heave state of 0 deg)
        inside = (values >= factor.accepted) & (values <= factor.high)
        outside = np.flatnonzero(physical & ~inside)
        if outside.size == 0:
            continue
        centre = 0.5 * (factor.accepted + factor.high)
        worst = float(values[outside[np.argmax(np.abs(values[outside] - centre))]])
        count = f" ({outside.size} of {values.size} samples)" if values.size > 1 else ""
        unit = "" if factor.unit == "1" else f" {factor.unit}"
        slip = unit_slip(name, worst)
        hint = f" (in {_UNIT_WORDS[slip[0]]}? {name} = {slip[1]:g}{unit})" if slip else ""
        parts.append(
            f"{name} {worst:g}{unit}{count} outside the study range {factor.range_text()}{hint}"
        )
    if not parts:
        return None
    return (
        "; ".join(parts)
        + ": physical, so solved, but beyond the ranges the model is validated on (model-spec §7)"
    )
