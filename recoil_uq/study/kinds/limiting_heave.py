"""The ``limiting_heave`` design kind: the settings study in the crew's terms
(model-spec-rig R5, R6). Rows × their operating tension × the anti-recoil settings × the heave
period, and per cell the limiting heave amplitude by the grid rule of R5.1
(:mod:`recoil_uq.study.limiting_heave` builds the design,
:mod:`recoil_uq.study.analysis.limiting_heave` ``OUT/limiting_heave.nc``)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from recoil_uq.errors import ModelError
from recoil_uq.model.factors import FACTORS, base_values, check_factor_scope, factor_names
from recoil_uq.model.guards import MAX_RUNS
from recoil_uq.model.options import (
    DEFAULT_RECOIL_WINDOW,
    OPTION_RULES,
    OptionError,
    SolverOptions,
)
from recoil_uq.model.params import wang_gao_2019
from recoil_uq.model.physics.anti_recoil import orifice_of_opening
from recoil_uq.study.analysis.limiting_heave import FAILED, limiting_heave_analysis
from recoil_uq.study.checker import Checker, from_si
from recoil_uq.study.designs import Design, HeaveBound
from recoil_uq.study.factor_tables import BOUND_KEYS
from recoil_uq.study.kinds.common import failed_policy, margin_scale, phase_grid
from recoil_uq.study.kinds.record import (
    DesignColumns,
    DesignKind,
    DesignParts,
    StudyTables,
    no_options,
)
from recoil_uq.study.limiting_heave import (
    DEFAULT_AMPLITUDE_START,
    DEFAULT_AMPLITUDE_STEP,
    DEFAULT_BOUND,
    DEFAULT_PERIODS,
    DEFAULT_PHASES,
    DEFAULT_ROWS,
    DEFAULT_SETTINGS,
    DESIGN_SET,
    LIMITING_HEAVE_FILE,
    LIMITING_HEAVE_KIND,
    SETTING_FACTORS,
    SETTING_OPTIONS,
    cell_count,
    conditions,
    limiting_heave_design,
)
from recoil_uq.study.study_file import FACTOR_KEYS, Study

__all__ = ["KIND", "DESIGN_KEYS", "ANALYSIS_KEYS", "OPENING_KEY"]

#: Keys of ``[design]`` and ``[analysis]`` of a limiting-heave study.
DESIGN_KEYS = (
    "kind",
    "rows",
    "settings",
    "heave_period",
    "heave_amplitude",
    "phases",
    "phase_deg",
    "tension_levels",
)
ANALYSIS_KEYS = ("failed", "margin_scale")
#: A setting key of the crew: the ARS opening [%] of the full-bore valve (rig R1.4), run as
#: the factor ``ars_orifice_diameter``.
OPENING_KEY = "ars_opening"
_AMPLITUDE_KEYS = ("low", "step", "high", *BOUND_KEYS)
_SOLVER_NEEDS = 'a limiting_heave study needs formulation = "force_balance" and anti_recoil = true'


def check_heave(check: Checker, heave: str, seed: int | None) -> None:
    if heave != "regular":
        raise check.fail(
            "solver.heave",
            heave,
            "a limiting_heave design sweeps regular heave (periods x amplitudes x phases, "
            "rig R5.1); the limiting Hs per Tp of sea states is not implemented here: use a "
            "sea_state_grid design at one setting",
        )


def parse_factors(check: Checker, tables: StudyTables, design: dict[str, Any]) -> DesignParts:
    """``[design]`` of a limiting-heave study as design options (pairs, SI values)."""
    for key in ("factors", "sweeps"):
        if key in tables.data:
            raise check.fail(
                key,
                tables.data[key],
                "a limiting_heave design takes its rows in [design.rows], its settings in "
                "[design.settings] and its heave in [design] (heave_period, heave_amplitude, "
                "phases); hold other factors in [fixed]",
            )
    solver, table = tables.solver, tables.design
    if solver.get("formulation") != "force_balance":
        raise check.fail(
            "solver.formulation", solver.get("formulation", "wang_gao_2019"), _SOLVER_NEEDS
        )
    if solver.get("anti_recoil") is not True:
        raise check.fail("solver.anti_recoil", solver.get("anti_recoil", False), _SOLVER_NEEDS)
    if solver.get("tension_basis", "rp16q") != "rp16q":
        raise check.fail(
            "solver.tension_basis",
            solver["tension_basis"],
            'T_op is T_min rounded up (R5.1): a limiting_heave study keeps "rp16q"',
        )
    resolved = SolverOptions.from_mapping(solver).resolve(wang_gao_2019)
    if resolved.recoil_window < DEFAULT_RECOIL_WINDOW:
        raise check.fail(
            "solver.duration",
            resolved.duration,
            f"the rig's checks read a {DEFAULT_RECOIL_WINDOW:g} s recoil window (R4.1): give "
            f"duration >= {DEFAULT_RECOIL_WINDOW:g} s",
        )
    for name in tables.fixed:
        if name in DESIGN_SET:
            raise check.fail(
                f"fixed.{name}",
                tables.fixed[name],
                "a limiting_heave design sets it in every run (T_op per row, the heave period, "
                "amplitude and phase grids); remove it from [fixed]",
            )
    rows = _rows(check, table, tables.fixed)
    base = {**base_values(), **tables.fixed}
    _, admissible = conditions(rows, base, resolved, wang_gao_2019, 1)
    if not any(c["admissible"] for c in admissible):
        raise check.fail(
            "design.rows",
            {name: list(values) for name, values in rows.items()},
            "no row has an admissible setting on this rig (T_min above "
            "setting_dtl_fraction · the dynamic tension limit, R2.2): nothing to run",
        )
    settings = _settings(check, table, tables.fixed, solver, rows)
    periods = _periods(check, table)
    start, step, bound = _amplitudes(check, table, periods)
    levels = table.get("tension_levels", 1)
    if levels != "all":
        levels = check.integer(levels, "design.tension_levels", 1, 'must be >= 1, or "all"')
    options = {
        "rows": tuple(rows.items()),
        "settings": tuple(settings.items()),
        "heave_period": periods,
        "amplitude_start": start,
        "amplitude_step": step,
        "max_amplitude": bound.max_amplitude,
        "max_velocity": bound.max_velocity,
        "max_acceleration": bound.max_acceleration,
        "phase_deg": phase_grid(check, table, "design", DEFAULT_PHASES),
        "tension_levels": None if levels == "all" else levels,
    }
    return DesignParts(options)


def _rows(check: Checker, table: Mapping[str, Any], fixed: Mapping[str, Any]) -> dict:
    """``[design.rows]``: a grid of factors (R5.1: water depth × mud density, the default)."""
    if "rows" not in table:
        return {name: tuple(values) for name, values in DEFAULT_ROWS.items()}
    path = "design.rows"
    given = check.table(table, "rows", path)
    check.unique_factors(given, path)
    rows = {}
    for key, value in given.items():
        name, scale, unit = check.factor_key(key, f"{path}.{key}", value)
        if name in DESIGN_SET or name in SETTING_FACTORS or name not in factor_names("regular"):
            raise check.fail(
                f"{path}.{key}",
                value,
                "a row is what the rig is in (water depth, mud density, the riser): not the "
                "ARS settings, the tension (T_op of each row) or the heave the design sweeps",
            )
        if name in fixed:
            raise check.fail(f"{path}.{key}", value, f"factor {name!r} is also in [fixed]")
        rows[name] = check.values_list(value, f"{path}.{key}", name, scale, unit)
    return rows


def _settings(
    check: Checker,
    table: Mapping[str, Any],
    fixed: Mapping[str, Any],
    solver: Mapping[str, Any],
    rows: Mapping[str, Any],
) -> dict:
    """``[design.settings]``: the crew's levers, factors of the ARS, its opening [%] and the
    solver options of :data:`SETTING_OPTIONS` (R5.1's 48 settings by default)."""
    if "settings" not in table:
        return {name: tuple(values) for name, values in DEFAULT_SETTINGS.items()}
    path = "design.settings"
    given = check.table(table, "settings", path)
    if not given:
        raise check.fail(path, given, "give at least one setting, e.g. ars_delay = [0, 1]")
    allowed = (*SETTING_FACTORS, "ars_orifice_diameter_in", OPENING_KEY, *SETTING_OPTIONS)
    check.check_keys(given, path, allowed, " (a setting of the anti-recoil system)")
    orifices = [
        k
        for k in given
        if k == OPENING_KEY or FACTOR_KEYS.get(k, ("",))[0] == "ars_orifice_diameter"
    ]
    if len(orifices) > 1:
        raise check.fail(
            f"{path}.{orifices[1]}",
            given[orifices[1]],
            f"the orifice is already given by {orifices[0]!r}; give it once",
        )
    settings: dict[str, tuple] = {}
    for key, value in given.items():
        where = f"{path}.{key}"
        if key in SETTING_OPTIONS:
            settings[key] = _option_values(check, key, value, where, solver)
            continue
        if key == OPENING_KEY:
            name = "ars_orifice_diameter"
            settings[name] = tuple(
                float(d)
                for d in orifice_of_opening(
                    _openings(check, value, where), wang_gao_2019.full_bore_diameter
                )
            )
        else:
            name, scale, unit = FACTOR_KEYS[key]
            settings[name] = check.values_list(value, where, name, scale, unit)
        if name in fixed:
            raise check.fail(where, value, f"factor {name!r} is also in [fixed]")
        try:  # the ARS factors need the force balance and the valve (E9.1)
            check_factor_scope({name: settings[name]}, True, True)
        except ModelError as error:
            raise check.fail(where, value, str(error)) from None
    return settings


def _openings(check: Checker, value: Any, where: str) -> tuple[float, ...]:
    """ARS openings [%] of the full bore, each in (0, 100]."""
    if not isinstance(value, list) or not value:
        raise check.fail(where, value, "expected a non-empty array of openings [%] in (0, 100]")
    openings = []
    for i, item in enumerate(value):
        number = check.number(item, f"{where}[{i}]", "%")
        if not 0.0 < number <= 100.0:
            raise check.fail(
                f"{where}[{i}]", item, "an opening of the full-bore valve lies in (0, 100] %"
            )
        openings.append(number)
    if len(set(openings)) != len(openings):
        raise check.fail(where, value, "values must be distinct")
    diameters = orifice_of_opening(openings, wang_gao_2019.full_bore_diameter)
    factor = FACTORS["ars_orifice_diameter"]
    scale, unit = factor.display_scale, factor.display_unit
    for i, d in enumerate(diameters):
        if not factor.contains(float(d)):
            raise check.fail(
                f"{where}[{i}]",
                value[i],
                f"a {from_si(float(d), scale):.3g} {unit} orifice: outside the study range "
                f"{check.range_text('ars_orifice_diameter', scale, unit)} of the orifice",
            )
    return tuple(openings)


def _option_values(
    check: Checker, name: str, value: Any, where: str, solver: Mapping[str, Any]
) -> tuple:
    """The values of a solver option as a setting: each of the TOML type and in the range of
    its rule, with the study's other options (``ars_trigger = "velocity"`` needs the valve)."""
    if name in solver:
        raise check.fail(
            where, value, f"solver option {name!r} is also in [solver]; give it in one place"
        )
    if not isinstance(value, list) or not value:
        raise check.fail(where, value, f"expected a non-empty array of values of {name}")
    values = []
    for i, item in enumerate(value):
        item = check.option_value(name, item, f"{where}[{i}]")
        try:
            SolverOptions.from_mapping({**solver, name: item})
        except OptionError as error:
            raise check.fail(f"{where}[{i}]", value[i], f"allowed: {error.allowed}") from None
        if name == "units_lost_at_eds" and item >= wang_gao_2019.tensioner_units:
            raise check.fail(
                f"{where}[{i}]",
                item,
                f"at most tensioner_units - 1 = {wang_gao_2019.tensioner_units - 1:g} units "
                "can be lost (R2.3)",
            )
        values.append(item)
    if len(set(values)) != len(values):
        raise check.fail(where, value, "values must be distinct")
    return tuple(values)


def _periods(check: Checker, table: Mapping[str, Any]) -> tuple[float, ...]:
    """``design.heave_period`` [s]: the periods swept (R5.1's 8-20 s by default)."""
    if "heave_period" not in table:
        return DEFAULT_PERIODS
    value, path = table["heave_period"], "design.heave_period"
    if not isinstance(value, list) or not value:
        raise check.fail(path, value, "expected a non-empty array of heave periods [s]")
    factor = FACTORS["heave_frequency"]
    low, high = 2.0 * math.pi / factor.high, 2.0 * math.pi / factor.low
    periods = []
    for i, item in enumerate(value):
        period = check.number(item, f"{path}[{i}]", "s")
        if not (period > 0 and factor.contains(2.0 * math.pi / period)):
            raise check.fail(
                f"{path}[{i}]",
                item,
                f"outside [{low:.4g}, {high:.4g}] s, the §7 range of the heave frequency "
                f"{factor.range_text()}",
            )
        periods.append(period)
    if len(set(periods)) != len(periods):
        raise check.fail(path, value, "values must be distinct")
    return tuple(periods)


def _amplitudes(
    check: Checker, table: Mapping[str, Any], periods: tuple[float, ...]
) -> tuple[float, float, HeaveBound]:
    """``design.heave_amplitude = { low, step, high, max_velocity, max_acceleration }``: the
    grid of R5.1 from ``low`` in steps of ``step`` up to ``A_max(ω) = min(high, v/ω, a/ω²)``
    (R6; 0.5, 0.25, 4.0 m, 4.0 m/s, 2.8 m/s² by default)."""
    path = "design.heave_amplitude"
    given = check.table(table, "heave_amplitude", path)
    check.check_keys(given, path, _AMPLITUDE_KEYS)
    start = check.factor_value(
        given.get("low", DEFAULT_AMPLITUDE_START), f"{path}.low", "heave_amplitude", 1.0, "m"
    )
    high = check.factor_value(
        given.get("high", DEFAULT_BOUND.max_amplitude), f"{path}.high", "heave_amplitude", 1.0, "m"
    )
    step = check.number(given.get("step", DEFAULT_AMPLITUDE_STEP), f"{path}.step", "m")
    if not step > 0:
        raise check.fail(f"{path}.step", given.get("step"), "must be > 0 m")
    if (high - start) / step + 1.0 > MAX_RUNS:
        raise check.fail(
            f"{path}.step", given.get("step"), f"gives over {MAX_RUNS:.0e} amplitudes a period"
        )
    if high < start:
        raise check.fail(f"{path}.high", given.get("high"), f"must be >= low = {start:g} m")
    bounds = {}
    for key, default in (
        ("max_velocity", DEFAULT_BOUND.max_velocity),
        ("max_acceleration", DEFAULT_BOUND.max_acceleration),
    ):
        bounds[key] = check.number(given.get(key, default), f"{path}.{key}", BOUND_KEYS[key])
        if not bounds[key] > 0:
            raise check.fail(f"{path}.{key}", given.get(key), "must be > 0")
    bound = HeaveBound(max_amplitude=high, **bounds)
    for period in periods:
        top = float(bound.limit(2.0 * math.pi / period))
        if top < start:
            raise check.fail(
                "design.heave_period",
                list(periods),
                f"at {period:g} s the bound A_max = {top:.3g} m ({bound.formula()}) is below "
                f"the first amplitude low = {start:g} m",
            )
    return start, step, bound


def parse_analysis(
    check: Checker, table: Mapping[str, Any], tables: StudyTables, design: Mapping[str, Any]
) -> dict[str, Any]:
    """``[analysis]`` of a limiting-heave study as :func:`limiting_heave_analysis` keywords."""
    return {
        "failed": failed_policy(check, table, LIMITING_HEAVE_KIND, FAILED.policies),
        "margin_scale": margin_scale(check, table),
    }


def _bound(options: Mapping[str, Any]) -> HeaveBound:
    return HeaveBound(
        max_velocity=options["max_velocity"],
        max_acceleration=options["max_acceleration"],
        max_amplitude=options["max_amplitude"],
    )


def _frequencies(options: Mapping[str, Any]) -> list[float]:
    return [2.0 * math.pi / t for t in options["heave_period"]]


def build(study: Study, columns: DesignColumns) -> Design:
    options = study.design_options
    return limiting_heave_design(
        {name: values for name, values in options["rows"]},
        {name: values for name, values in options["settings"]},
        _frequencies(options),
        options["phase_deg"],
        base=columns.base,
        options=study.resolved_options(),
        parameters=wang_gao_2019,
        units=columns.units,
        tension_levels=options["tension_levels"],
        bound=_bound(options),
        amplitude_start=options["amplitude_start"],
        amplitude_step=options["amplitude_step"],
    )


def runs(study: Study, n: int | None) -> int:
    """Admissible (row, T_op) conditions × settings × amplitude grid points × phases, counted
    from the rows' T_min without building the design."""
    options = study.design_options
    base = {**base_values(), **dict(study.fixed)}
    _, table = conditions(
        {name: values for name, values in options["rows"]},
        base,
        study.resolved_options(),
        wang_gao_2019,
        options["tension_levels"],
    )
    admissible = sum(c["admissible"] for c in table)
    settings = math.prod(len(values) for _, values in options["settings"])
    points = cell_count(
        _frequencies(options),
        _bound(options),
        options["amplitude_start"],
        options["amplitude_step"],
    )
    return admissible * settings * points * len(options["phase_deg"])


def varied_factors(parts: DesignParts, seed: int | None) -> set[str]:
    options = parts.design
    swept = {name for part in ("rows", "settings") for name, _ in options[part]}
    return (swept - set(OPTION_RULES)) | set(DESIGN_SET)


KIND = DesignKind(
    name=LIMITING_HEAVE_KIND,
    design_keys=DESIGN_KEYS,
    analysis_keys=ANALYSIS_KEYS,
    failed_policies=FAILED.policies,
    random=False,
    parse_design=no_options,
    parse_factors=parse_factors,
    parse_analysis=parse_analysis,
    build=build,
    analyse=limiting_heave_analysis,
    varied_factors=varied_factors,
    check_heave=check_heave,
    analysis_file=LIMITING_HEAVE_FILE,
    runs=runs,
)
