"""Parsing and validating study files: TOML text -> :class:`~recoil_uq.study.study_file.Study`.

Every check names the file, the key path, the value and what is allowed, in one line
(:class:`~recoil_uq.errors.StudyError`), before any work starts. The file format itself is
documented in :mod:`recoil_uq.study.study_file` and docs/studies.md.
"""

from __future__ import annotations

import dataclasses
import difflib
import json
import math
import os
import tomllib
from collections.abc import Mapping
from decimal import Decimal
from pathlib import Path
from typing import Any

import numpy as np

from recoil_uq.errors import ModelError, StudyError
from recoil_uq.model.factors import FACTORS, factor_names
from recoil_uq.model.metrics import METRICS as _METRIC_TABLE
from recoil_uq.model.options import OPTION_RULES, OptionError, SolverOptions
from recoil_uq.model.physics.rao import read_rao_csv
from recoil_uq.study import settings as settings_kind
from recoil_uq.study.designs import (
    DISTRIBUTIONS,
    DNV_LEVEL,
    KINDS,
    SENSITIVITY_KINDS,
    UNCERTAINTY_KINDS,
    Distribution,
    DistributionError,
    FactorRange,
    HeaveBound,
    Sweep,
)
from recoil_uq.study.study_file import (
    DEFAULT_CHUNK_SIZE,
    DEFAULT_OUTPUTS,
    DEFAULT_QUANTILES,
    DEFAULT_UNSAFE_PROBABILITY_LIMIT,
    DNV_PEAK_ENHANCEMENT,
    FACTOR_KEYS,
    FAILED_POLICIES,
    METRICS,
    REGIONAL_KEYS,
    Study,
)

__all__ = ["load_study", "parse_study"]


def _to_si(value: float, scale: float) -> float:
    """``value`` in file units -> SI, rounded once from the decimal the file shows.

    482.6 mm becomes the double nearest to 0.4826 m (482.6 / 1000 would give
    0.48260000000000003), so millimetre keys reproduce the metre values exactly.
    """
    if scale == 1.0:
        return float(value)
    return float(Decimal(repr(float(value))) / Decimal(repr(scale)))


def _from_si(value: float, scale: float) -> float:
    """SI -> file units, for messages."""
    if scale == 1.0:
        return float(value)
    return float(Decimal(repr(float(value))) * Decimal(repr(scale)))


_TOP_KEYS = ("study", "solver", "design", "factors", "sweeps", "fixed", "analysis")


_STUDY_KEYS = ("name", "description", "seed", "chunk_size", "outputs")


_DESIGN_KEYS = {
    "sweep": ("kind",),
    "grid": ("kind",),
    "morris": ("kind", "trajectories", "levels", "optimal_trajectories"),
    "sobol": ("kind", "n", "second_order", "stop"),
    "monte_carlo": ("kind", "n"),
    "latin_hypercube": ("kind", "n"),
    "sea_state_grid": (
        "kind",
        "significant_wave_height",
        "peak_period",
        "realisations",
        "disconnect_instants",
        "instant_spacing",
        "max_steepness",
    ),
    "settings": settings_kind.DESIGN_KEYS,
}


_ANALYSIS_KEYS = {
    "sweep": (),
    "grid": (),
    "morris": ("conf_level", "num_resamples", "failed"),
    "sobol": ("calc_second_order", "conf_level", "num_resamples", "failed"),
    "monte_carlo": ("quantiles", "conf_level", "failed", *REGIONAL_KEYS),
    "latin_hypercube": ("quantiles", "conf_level", "failed", *REGIONAL_KEYS),
    "sea_state_grid": ("quantiles", "conf_level", "unsafe_probability_limit", "failed"),
    "settings": settings_kind.ANALYSIS_KEYS,
}


_PAPER_VALUES = "section 4.4"


#: Bounds of the regular-heave amplitude box (seastate-spec §7.3) and their units.
_BOUND_KEYS = {"max_velocity": "m/s", "max_acceleration": "m/s2"}
#: The grid and sweep lists that may carry the bound: it tests each run's (A, omega) pair.
_BOUNDED_LISTS = ("heave_amplitude", "heave_frequency")
_BOUND_TABLE = (
    "only heave_amplitude or heave_frequency takes a table { values = [...], "
    "max_velocity = ..., max_acceleration = ... } (the bounded heave)"
)


_TAIL_LIMIT = 1e-3  # largest probability an unbounded distribution may put outside §7


def _pairs(mapping: Mapping[str, Any]) -> tuple[tuple[str, Any], ...]:
    return tuple((k, tuple(v) if isinstance(v, list) else v) for k, v in mapping.items())


def load_study(path: str | os.PathLike[str]) -> Study:
    """Read and validate the study file at ``path`` (TOML); raises :class:`StudyError`."""
    source = os.fspath(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise StudyError(f"{source}: no such study file") from None
    except (OSError, UnicodeDecodeError) as error:
        raise StudyError(f"{source}: cannot read the study file ({error})") from None
    return parse_study(text, source=source)


def parse_study(text: str, source: str = "<string>") -> Study:
    """Validate the TOML ``text`` of a study; ``source`` names it in error messages."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise StudyError(f"{source}: not valid TOML: {error}") from None
    return _Parser(source).study(data, text)


def _show(value: Any) -> str:
    """A value as it would be written in TOML, shortened to one line."""
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, (str, int, float)):
        text = json.dumps(value) if isinstance(value, str) else repr(value)
    elif isinstance(value, dict):
        text = "{" + ", ".join(f"{k} = {_show(v)}" for k, v in value.items()) + "}"
    elif isinstance(value, list):
        text = "[" + ", ".join(_show(v) for v in value) + "]"
    else:
        text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _type_name(value: Any) -> str:
    return {
        bool: "boolean",
        int: "integer",
        float: "float",
        str: "string",
        list: "array",
        dict: "table",
    }.get(type(value), type(value).__name__)


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


class _Parser:
    def __init__(self, source: str):
        self.source = source

    # ---- errors ------------------------------------------------------------------------
    def fail(self, key: str, value: Any, problem: str) -> StudyError:
        return StudyError(f"{self.source}: {key} = {_show(value)}: {problem}")

    def fail_missing(self, key: str, problem: str) -> StudyError:
        return StudyError(f"{self.source}: {key} is missing: {problem}")

    def check_keys(
        self, table: Mapping[str, Any], path: str, allowed: tuple[str, ...], context: str = ""
    ) -> None:
        for key, value in table.items():
            if key not in allowed:
                where = f"{path}.{key}" if path else key
                hint = difflib.get_close_matches(key, allowed, n=1)
                raise self.fail(
                    where,
                    value,
                    f"unknown key{context}"
                    + (f" (did you mean {hint[0]!r}?)" if hint else "")
                    + f"; allowed keys: {', '.join(allowed) or 'none'}",
                )

    # ---- scalars -----------------------------------------------------------------------
    def table(
        self, data: Mapping[str, Any], key: str, path: str, required: bool = False
    ) -> dict[str, Any]:
        if key not in data:
            if required:
                raise self.fail_missing(path, "this table is required")
            return {}
        value = data[key]
        if not isinstance(value, dict):
            raise self.fail(path, value, f"expected a table, got {_type_name(value)}")
        return value

    def string(
        self, value: Any, key: str, choices: tuple[str, ...] | None = None, what: str = "value"
    ) -> str:
        if not isinstance(value, str):
            raise self.fail(
                key,
                value,
                f"expected a string, got {_type_name(value)}"
                + (f"; allowed: {', '.join(choices)}" if choices else ""),
            )
        if choices is not None and value not in choices:
            hint = difflib.get_close_matches(value, choices, n=1)
            raise self.fail(
                key,
                value,
                f"unknown {what}"
                + (f" (did you mean {hint[0]!r}?)" if hint else "")
                + f"; allowed: {', '.join(choices)}",
            )
        return value

    def boolean(self, value: Any, key: str) -> bool:
        if not isinstance(value, bool):
            raise self.fail(key, value, f"expected true or false, got {_type_name(value)}")
        return value

    def integer(self, value: Any, key: str, low: int | None = None, what: str = "") -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(key, value, f"expected an integer, got {_type_name(value)}")
        if low is not None and value < low:
            raise self.fail(key, value, what or f"must be >= {low}")
        return value

    def number(self, value: Any, key: str, unit: str = "") -> float:
        if not _is_number(value):
            raise self.fail(
                key,
                value,
                f"expected a number{f' [{unit}]' if unit else ''}, got {_type_name(value)}",
            )
        if not math.isfinite(value):
            raise self.fail(key, value, "must be finite")
        return float(value)

    def fraction(self, value: Any, key: str, what: str) -> float:
        number = self.number(value, key)
        if not 0.0 < number < 1.0:
            raise self.fail(key, value, f"{what} must lie in (0, 1)")
        return number

    # ---- factors -----------------------------------------------------------------------
    def factor_key(self, key: str, path: str, value: Any) -> tuple[str, float, str]:
        if key in FACTOR_KEYS:
            return FACTOR_KEYS[key]
        hint = difflib.get_close_matches(key, FACTOR_KEYS, n=1, cutoff=0.5)
        raise self.fail(
            path,
            value,
            "unknown factor"
            + (f" (did you mean {hint[0]!r}?)" if hint else "")
            + f"; allowed factor keys: {', '.join(FACTOR_KEYS)}",
        )

    def unique_factors(self, table: Mapping[str, Any], path: str) -> None:
        seen: dict[str, str] = {}
        for key, value in table.items():
            name = self.factor_key(key, f"{path}.{key}" if path else key, value)[0]
            if name in seen:
                raise self.fail(
                    f"{path}.{key}",
                    value,
                    f"factor {name!r} is already given by the key {seen[name]!r}; give it once",
                )
            seen[name] = key

    def factor_value(
        self, value: Any, key: str, name: str, scale: float, unit: str, bound: bool = False
    ) -> float:
        """A value of factor ``name`` written in ``unit``, converted to SI and range-checked.

        ``bound`` allows the excluded end of a half-open range (phase 360 deg as a high bound).
        """
        number = _to_si(self.number(value, key, unit), scale)
        factor = FACTORS[name]
        inside = factor.contains(number, bound)
        if not inside:
            raise self.fail(key, value, self.range_problem(name, number, scale, unit))
        return number

    def range_problem(self, name: str, si_value: float, scale: float, unit: str) -> str:
        factor = FACTORS[name]
        if scale == 1.0:
            text = f"outside the §7 range {factor.range_text()}"
            mm_key = f"{name}_mm"
            if mm_key in FACTOR_KEYS and factor.contains(_to_si(si_value, 1000.0)):
                text += (
                    f"; it looks like millimetres: write {mm_key} = {si_value:g}, or give "
                    f"{name} in metres"
                )
            return text
        low, high = _from_si(factor.accepted, scale), _from_si(factor.high, scale)
        return (
            f"outside the §7 range [{low:g}, {high:g}{']' if factor.high_inclusive else ')'} {unit}"
        )

    def values_list(
        self, value: Any, key: str, name: str, scale: float, unit: str, dnv: bool = False
    ) -> tuple[float, ...]:
        """A list of values of factor ``name`` (SI), or the paper's sweep values. ``dnv``: a
        grid list, where ``peak_enhancement`` may hold "dnv" (the DNV-RP-C205 rule,
        seastate-spec §4.5), stored as the level :data:`DNV_LEVEL`."""
        if value == _PAPER_VALUES:
            return FACTORS[name].sweep_values
        if not isinstance(value, list) or not value:
            raise self.fail(
                key,
                value,
                f"expected a non-empty array of numbers [{unit}] or "
                f"{_PAPER_VALUES!r} for the paper's values",
            )
        if name == "peak_enhancement" and DNV_PEAK_ENHANCEMENT in value and not dnv:
            raise self.fail(
                key,
                value,
                f"{DNV_PEAK_ENHANCEMENT!r} (the DNV rule) is allowed "
                "in [fixed] and in grid lists, not in a sweep; give numbers",
            )
        values = tuple(
            DNV_LEVEL
            if name == "peak_enhancement" and v == DNV_PEAK_ENHANCEMENT
            else self.factor_value(v, f"{key}[{i}]", name, scale, unit)
            for i, v in enumerate(value)
        )
        if len(set(values)) != len(values):
            raise self.fail(key, value, "values must be distinct")
        return values

    def fixed_table(self, table: Mapping[str, Any], path: str) -> dict[str, Any]:
        self.unique_factors(table, path)
        fixed: dict[str, Any] = {}
        for key, value in table.items():
            name, scale, unit = FACTOR_KEYS[key]
            if name == "peak_enhancement" and value == DNV_PEAK_ENHANCEMENT:
                fixed[name] = value  # gamma of each run from its Hs and Tp (Eq. 1.5)
                continue
            fixed[name] = self.factor_value(value, f"{path}.{key}", name, scale, unit)
        return fixed

    def heave_bound(
        self,
        table: Mapping[str, Any],
        path: str,
        name: str,
        carriers: tuple[str, ...] = ("heave_amplitude",),
    ) -> HeaveBound | None:
        """The ``max_velocity`` / ``max_acceleration`` keys of a factor table
        (seastate-spec §7.3), or None when it has neither. ``carriers``: the factors that may
        carry them."""
        given = {key: table[key] for key in _BOUND_KEYS if key in table}
        if not given:
            return None
        if name not in carriers:
            key = next(iter(given))
            raise self.fail(
                f"{path}.{key}",
                given[key],
                f"only {' or '.join(carriers)} takes a velocity or acceleration bound",
            )
        bounds = {}
        for key, value in given.items():
            bounds[key] = self.number(value, f"{path}.{key}", _BOUND_KEYS[key])
            if bounds[key] <= 0:
                raise self.fail(f"{path}.{key}", value, "must be > 0")
        return HeaveBound(**bounds)

    def bounded_values(
        self, value: Any, path: str, name: str, scale: float, unit: str, dnv: bool = False
    ) -> tuple[tuple[float, ...], HeaveBound | None]:
        """A grid or sweep list, plain or as ``{ values = [...], max_velocity = ...,
        max_acceleration = ... }`` on the heave amplitude or frequency: the heaves outside
        Eq. 7.2 are skipped (seastate-spec §7.3)."""
        if not isinstance(value, dict):
            return self.values_list(value, path, name, scale, unit, dnv), None
        self.check_keys(value, path, ("values", *_BOUND_KEYS, "max_amplitude"))
        if "values" not in value:
            raise self.fail_missing(f"{path}.values", f"give the values [{unit}] beside the bound")
        bound = self.heave_bound(value, path, name, _BOUNDED_LISTS)
        if bound is None:
            raise self.fail(
                path,
                value,
                "a table here bounds the heave: give max_velocity "
                "[m/s] and/or max_acceleration [m/s2], or write the plain list",
            )
        if "max_amplitude" in value:  # the 7 m cap of Eq. 7.2
            cap = self.factor_value(
                value["max_amplitude"], f"{path}.max_amplitude", "heave_amplitude", 1.0, "m"
            )
            bound = dataclasses.replace(bound, max_amplitude=cap)
        return self.values_list(value["values"], f"{path}.values", name, scale, unit, dnv), bound

    # ---- sections ----------------------------------------------------------------------
    def study(self, data: dict[str, Any], text: str) -> Study:
        self.check_keys(data, "", _TOP_KEYS, " (top-level table)")
        head = self.table(data, "study", "study", required=True)
        self.check_keys(head, "study", _STUDY_KEYS)
        if "name" not in head:
            raise self.fail_missing("study.name", "give the study a name")
        name = self.string(head["name"], "study.name")
        if not name.strip():
            raise self.fail("study.name", name, "must not be empty")
        description = self.string(head.get("description", ""), "study.description")
        seed = None
        if "seed" in head:
            seed = self.integer(head["seed"], "study.seed", 0, "must be an integer >= 0")
        chunk_size = self.integer(head.get("chunk_size", DEFAULT_CHUNK_SIZE), "study.chunk_size", 1)
        outputs = self.outputs(head.get("outputs", list(DEFAULT_OUTPUTS)))

        design_table = self.table(data, "design", "design", required=True)
        if "kind" not in design_table:
            raise self.fail_missing("design.kind", f"allowed kinds: {', '.join(KINDS)}")
        kind = self.string(design_table["kind"], "design.kind", KINDS, "design kind")
        if kind not in ("sweep", "grid", "settings") and seed is None:
            raise self.fail_missing(
                "study.seed",
                f"a {kind} design is random; give an integer >= 0 so that it can be reproduced",
            )
        design = self.design(design_table, kind)
        solver = self.solver(self.table(data, "solver", "solver"))
        heave = solver.get("heave", "regular")
        self.check_heave(kind, heave, seed, data)
        fixed = self.fixed_table(self.table(data, "fixed", "fixed"), "fixed")
        if kind == "sweep" and fixed.get("peak_enhancement") == DNV_PEAK_ENHANCEMENT:
            raise self.fail(
                "fixed.peak_enhancement",
                DNV_PEAK_ENHANCEMENT,
                "the DNV rule needs "
                "a sea_state_grid, monte_carlo or latin_hypercube design; give a "
                "number for a sweep",
            )

        sweeps: tuple[Sweep, ...] = ()
        grid: tuple[tuple[str, tuple[float, ...]], ...] = ()
        if kind == "sea_state_grid":
            if "factors" in data or "sweeps" in data:
                key = "factors" if "factors" in data else "sweeps"
                raise self.fail(
                    key,
                    data[key],
                    "a sea_state_grid design takes its grid in "
                    "[design] (significant_wave_height, peak_period); hold other "
                    "factors in [fixed]",
                )
            for factor in (
                "significant_wave_height",
                "peak_period",
                "wave_seed",
                "disconnect_time",
            ):
                if factor in fixed:
                    raise self.fail(
                        f"fixed.{factor}",
                        fixed[factor],
                        "the sea_state_grid design sets this factor per run",
                    )
        ranges: tuple[FactorRange, ...] = ()
        distributions: tuple[tuple[str, Distribution], ...] = ()
        heave_bound: HeaveBound | None = None
        if kind == "settings":
            for key in ("factors", "sweeps"):
                if key in data:
                    raise self.fail(
                        key,
                        data[key],
                        "a settings design takes its grids in "
                        "[design.conditions], [design.settings] and "
                        "[design.uncertainty]",
                    )
            design = settings_kind.parse_design(self, design_table, solver, fixed, seed)
        elif kind == "sweep":
            if "factors" in data:
                raise self.fail(
                    "factors",
                    data["factors"],
                    "a sweep design takes [[sweeps]] tables, not [factors]",
                )
            sweeps = self.sweeps(data.get("sweeps"), fixed)
        elif kind != "sea_state_grid":
            if "sweeps" in data:
                raise self.fail(
                    "sweeps",
                    data["sweeps"],
                    f"[[sweeps]] is for sweep designs; a {kind} design takes [factors]",
                )
            factors = self.table(data, "factors", "factors", required=True)
            if not factors:
                raise self.fail("factors", factors, "give at least one factor")
            self.unique_factors(factors, "factors")
            for key in factors:
                if FACTOR_KEYS[key][0] in fixed:
                    raise self.fail(
                        f"factors.{key}",
                        factors[key],
                        f"factor {FACTOR_KEYS[key][0]!r} is also in [fixed]",
                    )
            if kind == "grid":
                grid, heave_bound = self.grid(factors)
            elif kind in SENSITIVITY_KINDS:
                ranges = self.ranges(factors, fixed)
            else:
                distributions, heave_bound = self.distributions(factors, fixed)

        analysis_table = self.table(data, "analysis", "analysis")
        analysis = self.analysis(analysis_table, kind, design, seed, solver)
        regional = (
            self.regional(analysis_table, solver, seed, outputs)
            if kind in UNCERTAINTY_KINDS
            else {}
        )
        return Study(
            name=name,
            kind=kind,
            description=description,
            seed=seed,
            chunk_size=chunk_size,
            outputs=outputs,
            solver=_pairs(solver),
            design=_pairs(design),
            sweeps=sweeps,
            grid=grid,
            ranges=ranges,
            distributions=distributions,
            heave_bound=heave_bound,
            fixed=tuple(fixed.items()),
            analysis=_pairs(analysis),
            regional=_pairs(regional),
            source=self.source,
            text=text,
        )

    def check_heave(self, kind: str, heave: str, seed: int | None, data: Mapping[str, Any]) -> None:
        """The heave mode fits the design (seastate-spec §4.2, §7.1) and every factor named
        in [factors], [fixed] and [[sweeps]] belongs to it."""
        if kind == "sea_state_grid" and heave != "irregular":
            raise self.fail(
                "solver.heave", heave, 'a sea_state_grid design needs heave = "irregular"'
            )
        if kind in SENSITIVITY_KINDS and heave == "irregular":
            raise self.fail(
                "solver.heave",
                heave,
                f"a {kind} design cannot take irregular "
                "heave: the wave seed is intrinsic noise, not a factor; use "
                "sea_state_grid, monte_carlo or latin_hypercube",
            )
        if (
            heave == "irregular"
            and kind in ("sea_state_grid", *UNCERTAINTY_KINDS)
            and not (seed is not None and seed < 2**32)
        ):
            raise self.fail(
                "study.seed",
                seed,
                "irregular heave derives the wave seeds "
                "seed * 2**20 + i from it: it must be an integer in [0, 2**32)",
            )
        allowed = factor_names(heave)
        tables = [("fixed", data.get("fixed")), ("factors", data.get("factors"))]
        tables += [
            (f"sweeps[{i}]", {k: v for k, v in sweep.items() if k not in ("name", "fixed")})
            for i, sweep in enumerate(data.get("sweeps") or [], start=1)
            if isinstance(sweep, dict)
        ]
        for path, table in tables:
            for key, value in (table or {}).items() if isinstance(table, dict) else ():
                name = FACTOR_KEYS.get(key, (key,))[0]
                if name in FACTORS and name not in allowed:
                    raise self.fail(
                        f"{path}.{key}",
                        value,
                        f"heave = {heave!r} does not use "
                        f"this factor; its factors: {', '.join(allowed)}",
                    )

    def outputs(self, value: Any) -> tuple[str, ...]:
        key = "study.outputs"
        if not isinstance(value, list) or not value:
            raise self.fail(
                key,
                value,
                f"expected a non-empty array of metric names; allowed: {', '.join(METRICS)}",
            )
        for i, item in enumerate(value):
            self.string(item, f"{key}[{i}]", METRICS, "metric")
        if len(set(value)) != len(value):
            raise self.fail(key, value, "metric names must be distinct")
        return tuple(value)

    def design(self, table: Mapping[str, Any], kind: str) -> dict[str, Any]:
        self.check_keys(table, "design", _DESIGN_KEYS[kind], f" for a {kind} design")
        options: dict[str, Any] = {}
        if kind == "sobol":
            if "n" not in table:
                raise self.fail_missing(
                    "design.n", "give the number of Sobol' base samples, a power of two (e.g. 1024)"
                )
            n = self.integer(table["n"], "design.n")
            if n < 2 or n & (n - 1):
                raise self.fail(
                    "design.n",
                    n,
                    "the number of Sobol' base samples must be a "
                    "power of two >= 2 (e.g. 512, 1024, 2048)",
                )
            options["n"] = n
            options["second_order"] = self.boolean(
                table.get("second_order", False), "design.second_order"
            )
            if "stop" in table:
                options.update(self.stop(table["stop"], n))
        elif kind == "morris":
            if "trajectories" not in table:
                raise self.fail_missing(
                    "design.trajectories", "give the number of trajectories (>= 2)"
                )
            trajectories = self.integer(table["trajectories"], "design.trajectories", 2)
            levels = self.integer(table.get("levels", 4), "design.levels")
            if levels < 2 or levels % 2:
                raise self.fail("design.levels", levels, "must be an even integer >= 2")
            options.update(trajectories=trajectories, levels=levels)
            if "optimal_trajectories" in table:
                r = self.integer(table["optimal_trajectories"], "design.optimal_trajectories")
                if not 2 <= r < trajectories:
                    raise self.fail(
                        "design.optimal_trajectories",
                        r,
                        f"must lie in [2, design.trajectories - 1 = {trajectories - 1}]",
                    )
                options["optimal_trajectories"] = r
        elif kind in UNCERTAINTY_KINDS:
            if "n" not in table:
                raise self.fail_missing("design.n", "give the number of runs (>= 2)")
            options["n"] = self.integer(table["n"], "design.n", 2)
        elif kind == "sea_state_grid":
            for name in ("significant_wave_height", "peak_period", "realisations"):
                if name not in table:
                    raise self.fail_missing(
                        f"design.{name}",
                        "a sea_state_grid design needs "
                        "significant_wave_height, peak_period (arrays) "
                        "and realisations",
                    )
            for name in ("significant_wave_height", "peak_period"):
                options[name] = list(
                    self.values_list(table[name], f"design.{name}", name, 1.0, FACTORS[name].unit)
                )
            options["realisations"] = self.integer(table["realisations"], "design.realisations", 1)
            options["disconnect_instants"] = self.integer(
                table.get("disconnect_instants", 1), "design.disconnect_instants", 1
            )
            options["instant_spacing"] = self.number(
                table.get("instant_spacing", 90.0), "design.instant_spacing", "s"
            )
            if options["instant_spacing"] <= 0:
                raise self.fail("design.instant_spacing", table["instant_spacing"], "must be > 0 s")
            options["max_steepness"] = self.number(
                table.get("max_steepness", 1.0 / 15.0), "design.max_steepness"
            )
            if options["max_steepness"] <= 0:
                raise self.fail(
                    "design.max_steepness",
                    table["max_steepness"],
                    "must be > 0 (2 pi Hs / (g Tp^2); 1/15 by default)",
                )
        return options

    def stop(self, value: Any, n: int) -> dict[str, Any]:
        """``design.stop`` -> design options ``stop_ci_width`` and ``stop_max_n``."""
        key = "design.stop"
        if not isinstance(value, dict):
            raise self.fail(key, value, "expected a table { ci_width = 0.05, max_n = 65536 }")
        self.check_keys(value, key, ("ci_width", "max_n"))
        for name in ("ci_width", "max_n"):
            if name not in value:
                raise self.fail_missing(
                    f"{key}.{name}",
                    "give both ci_width (largest full "
                    "width of an S1/ST interval) and max_n (largest n)",
                )
        width = self.number(value["ci_width"], f"{key}.ci_width")
        if not 0.0 < width < 2.0:
            raise self.fail(
                f"{key}.ci_width",
                value["ci_width"],
                "the largest accepted full width of an S1/ST interval must lie in (0, 2)",
            )
        max_n = self.integer(value["max_n"], f"{key}.max_n")
        if max_n < n or max_n & (max_n - 1):
            raise self.fail(f"{key}.max_n", max_n, f"must be a power of two >= design.n = {n}")
        return {"stop_ci_width": width, "stop_max_n": max_n}

    def solver(self, table: Mapping[str, Any]) -> dict[str, Any]:
        """The ``[solver]`` table: TOML types checked here, values by the solver's own rules
        (:class:`~recoil_uq.model.options.SolverOptions`), so a study fails before any work
        exactly where ``simulate`` would."""
        self.check_keys(table, "solver", tuple(OPTION_RULES))
        options: dict[str, Any] = {}
        for key, value in table.items():
            path, rule = f"solver.{key}", OPTION_RULES[key]
            if rule.kind == "choice":
                options[key] = self.string(value, path, rule.choices, key)
            elif rule.kind == "bool":
                options[key] = self.boolean(value, path)
            elif rule.kind == "number":
                options[key] = self.number(value, path, rule.unit)
            elif rule.kind == "integer":
                options[key] = self.integer(value, path)
            elif rule.kind == "rao" and isinstance(value, dict) and set(value) == {"file"}:
                options[key] = self.rao_file(value["file"], f"{path}.file")
            else:
                options[key] = value
        try:
            checked = SolverOptions.from_mapping(options)
        except OptionError as error:
            raise self.fail(
                f"solver.{error.option}", table[error.option], f"allowed: {error.allowed}"
            ) from None
        # tables stay as the file gives them (JSON-able provenance); simulate reads them
        return {
            key: value if OPTION_RULES[key].kind in ("rao", "spectrum") else getattr(checked, key)
            for key, value in options.items()
        }

    def rao_file(self, value: Any, key: str) -> dict[str, list[float]]:
        """An RAO CSV (seastate-spec §4.5), relative to the study file, as its columns."""
        name = self.string(value, key)
        base = Path(self.source).parent if self.source != "<string>" else Path.cwd()
        path = Path(name) if Path(name).is_absolute() else base / name
        try:
            rao = read_rao_csv(path.read_text(encoding="utf-8"))
        except OSError as error:
            raise self.fail(key, value, f"cannot read the RAO table ({error})") from None
        except ModelError as error:
            raise self.fail(key, value, str(error)) from None
        return {
            "frequency_rad_s": rao.frequency.tolist(),
            "amplitude": rao.amplitude.tolist(),
            "phase_rad": rao.phase.tolist(),
        }

    def sweeps(self, value: Any, fixed: Mapping[str, float]) -> tuple[Sweep, ...]:
        if value is None:
            raise self.fail_missing("sweeps", "a sweep design needs at least one [[sweeps]] table")
        if not isinstance(value, list) or not value or not all(isinstance(v, dict) for v in value):
            raise self.fail("sweeps", value, "expected one or more [[sweeps]] tables")
        sweeps = []
        for i, table in enumerate(value, start=1):
            path = f"sweeps[{i}]"
            factor_keys = [k for k in table if k not in ("name", "fixed")]
            if len(factor_keys) != 1:
                problem = (
                    "names no factor"
                    if not factor_keys
                    else f"names {len(factor_keys)} keys ({', '.join(factor_keys)})"
                )
                raise self.fail(
                    path,
                    table,
                    f"a sweep varies exactly one factor, this one "
                    f"{problem}; allowed keys: name, fixed, and one factor key of "
                    f"{', '.join(FACTOR_KEYS)}",
                )
            key = factor_keys[0]
            name_, scale, unit = self.factor_key(key, f"{path}.{key}", table[key])
            if isinstance(table[key], dict) and name_ not in _BOUNDED_LISTS:
                raise self.fail(
                    f"{path}.{key}",
                    table[key],
                    f"expected an array of values [{unit}] (or {_PAPER_VALUES!r}); {_BOUND_TABLE}",
                )
            values, bound = self.bounded_values(table[key], f"{path}.{key}", name_, scale, unit)
            label = self.string(table.get("name", key), f"{path}.name")
            if not label.strip():
                raise self.fail(f"{path}.name", label, "must not be empty")
            own = self.table(table, "fixed", f"{path}.fixed")
            own_fixed = self.fixed_table(own, f"{path}.fixed")
            if own_fixed.get("peak_enhancement") == DNV_PEAK_ENHANCEMENT:
                raise self.fail(
                    f"{path}.fixed.peak_enhancement",
                    DNV_PEAK_ENHANCEMENT,
                    "the DNV rule is not for sweeps; give a number",
                )
            if name_ in own_fixed:
                raise self.fail(f"{path}.fixed", own, f"fixes the swept factor {name_!r}")
            if name_ in fixed:
                raise self.fail(f"{path}.{key}", table[key], f"factor {name_!r} is also in [fixed]")
            sweeps.append(Sweep(label, name_, values, tuple({**fixed, **own_fixed}.items()), bound))
        names = [s.name for s in sweeps]
        for i, label in enumerate(names, start=1):
            if names.index(label) != i - 1:
                raise self.fail(
                    f"sweeps[{i}].name",
                    label,
                    "sweep names must be unique (give each sweep its own name = ...)",
                )
        return tuple(sweeps)

    def grid(
        self, factors: Mapping[str, Any]
    ) -> tuple[tuple[tuple[str, tuple[float, ...]], ...], HeaveBound | None]:
        """The grid levels (FACTORS order) and the heave bound one of them carries."""
        grid = {}
        bound, carrier = None, ""
        for key, value in factors.items():
            name, scale, unit = FACTOR_KEYS[key]
            path = f"factors.{key}"
            if isinstance(value, dict) and name not in _BOUNDED_LISTS:
                raise self.fail(
                    path,
                    value,
                    "a grid design takes an array of values "
                    f"[{unit}] (or {_PAPER_VALUES!r}) per factor; {_BOUND_TABLE}",
                )
            grid[name], own = self.bounded_values(value, path, name, scale, unit, dnv=True)
            if own is not None and bound is not None:
                raise self.fail(
                    path, value, f"the heave bound is already given on {carrier}; give it once"
                )
            if own is not None:
                bound, carrier = own, path
        return tuple((name, grid[name]) for name in FACTORS if name in grid), bound

    def ranges(
        self, factors: Mapping[str, Any], fixed: Mapping[str, Any]
    ) -> tuple[FactorRange, ...]:
        ranges = {}
        groups: dict[str, str] = {}
        for key, value in factors.items():
            path = f"factors.{key}"
            name, scale, unit = FACTOR_KEYS[key]
            if not isinstance(value, dict):
                raise self.fail(
                    path,
                    value,
                    "a Morris or Sobol' design takes a table per factor"
                    f" (low, high [{unit}], group), e.g. [{path}] or {key} = {{}}",
                )
            self.check_keys(value, path, ("low", "high", "group", *_BOUND_KEYS))
            factor = FACTORS[name]
            low = (
                self.factor_value(value["low"], f"{path}.low", name, scale, unit, bound=True)
                if "low" in value
                else factor.low
            )
            high = (
                self.factor_value(value["high"], f"{path}.high", name, scale, unit, bound=True)
                if "high" in value
                else factor.high
            )
            if not low < high:
                raise self.fail(
                    f"{path}.high",
                    value.get("high", _from_si(high, scale)),
                    f"must be greater than low = {_from_si(low, scale):g} {unit} "
                    "(the range is empty or inverted)",
                )
            group = None
            if "group" in value:
                group = self.string(value["group"], f"{path}.group")
                if not group.strip():
                    raise self.fail(f"{path}.group", group, "must not be empty")
                groups[name] = group
            bound = self.heave_bound(value, path, name)
            bounds = (
                {}
                if bound is None
                else {
                    "max_velocity": bound.max_velocity,
                    "max_acceleration": bound.max_acceleration,
                }
            )
            ranges[name] = FactorRange(name, low, high, group, **bounds)
        for name, group in groups.items():
            if group in ranges and group != name:
                key = next(k for k in factors if FACTOR_KEYS[k][0] == name)
                raise self.fail(
                    f"factors.{key}.group",
                    group,
                    "a group may not be named after another varied factor",
                )
        amplitude = ranges.get("heave_amplitude")
        if amplitude is not None and amplitude.bounded:
            key = next(k for k in factors if FACTOR_KEYS[k][0] == "heave_amplitude")
            varied = ranges.get("heave_frequency")
            self.check_bound_reach(
                f"factors.{key}",
                factors[key],
                amplitude.heave_bound,
                amplitude.low,
                fixed,
                None if varied is None else varied.high,
            )
        units = {r.group if r.group is not None else r.name for r in ranges.values()}
        if len(units) < 2:
            raise self.fail(
                "factors",
                factors,
                "a sensitivity design needs at least 2 factors "
                f"or groups, got {len(units)} ({', '.join(sorted(units))})",
            )
        return tuple(ranges[name] for name in FACTORS if name in ranges)

    def check_bound_reach(
        self,
        path: str,
        value: Any,
        bound: HeaveBound,
        low: float,
        fixed: Mapping[str, Any],
        top: float | None,
    ) -> None:
        """A_max(ω) of the bound stays at or above the amplitude's ``low`` up to the highest
        heave frequency of the design: ``top`` [rad/s] when the frequency is varied, else its
        [fixed] or base value. An unbounded ``top`` (a normal distribution) is left to the
        design, which checks the sampled frequencies."""
        if top is None:
            top = float(fixed.get("heave_frequency", FACTORS["heave_frequency"].base()))
        if math.isfinite(top) and float(bound.limit(np.array(top))) < low:
            raise self.fail(
                path,
                value,
                f"the bound A_max(omega) falls below low = {low:g} m "
                f"at heave_frequency {top:g} rad/s",
            )

    def distributions(
        self, factors: Mapping[str, Any], fixed: Mapping[str, Any]
    ) -> tuple[tuple[tuple[str, Distribution], ...], HeaveBound | None]:
        """The distributions (FACTORS order) and the heave bound of the amplitude's."""
        result = {}
        bound = None
        for key, value in factors.items():
            path = f"factors.{key}"
            name, scale, unit = FACTOR_KEYS[key]
            if not isinstance(value, dict):
                raise self.fail(
                    path,
                    value,
                    "an uncertainty design takes a table per factor "
                    "with distribution = ... and its named parameters",
                )
            if "distribution" not in value:
                raise self.fail_missing(
                    f"{path}.distribution", f"allowed distributions: {', '.join(DISTRIBUTIONS)}"
                )
            kind = self.string(
                value["distribution"], f"{path}.distribution", tuple(DISTRIBUTIONS), "distribution"
            )
            parameters = DISTRIBUTIONS[kind]
            self.check_keys(
                value,
                path,
                ("distribution", *parameters, *_BOUND_KEYS),
                f" for a {kind} distribution",
            )
            own = self.heave_bound(value, path, name)
            if own is not None and "high" not in parameters:
                raise self.fail(
                    f"{path}.distribution",
                    kind,
                    "a bounded heave amplitude needs "
                    "a distribution with low and high (uniform, triangular, "
                    "truncnormal)",
                )
            for p in parameters:
                if p not in value:
                    raise self.fail_missing(
                        f"{path}.{p}", f"a {kind} distribution takes {', '.join(parameters)}"
                    )
            raw = {
                p: self.number(value[p], f"{path}.{p}", "1" if p == "log_std" else unit)
                for p in parameters
            }
            try:  # the checks (std > 0, low <= mode <= high, ...) do not depend on the unit
                Distribution(kind, raw)
            except DistributionError as error:
                p = error.parameter or "distribution"
                raise self.fail(
                    f"{path}.{p}", value.get(p), _without_value(str(error), p)
                ) from None
            si = {}
            for p in parameters:
                if p == "log_std":
                    si[p] = raw[p]
                elif p == "std":
                    si[p] = _to_si(raw[p], scale)
                else:  # a location (low, high, mode, mean, median): inside the §7 range
                    si[p] = self.factor_value(
                        value[p], f"{path}.{p}", name, scale, unit, bound=True
                    )
            dist = Distribution(kind, si)
            if kind in ("normal", "lognormal"):
                frozen = dist.frozen()
                factor = FACTORS[name]
                outside = float(frozen.cdf(factor.low) + frozen.sf(factor.high))
                if outside > _TAIL_LIMIT:
                    raise self.fail(
                        path,
                        value,
                        f"this {kind} distribution puts "
                        f"{outside:.2%} of its probability outside the §7 range "
                        f"{self.range_text(name, scale, unit)} (at most "
                        f"{_TAIL_LIMIT:.1%} allowed); narrow it or use truncnormal",
                    )
            result[name] = dist
            if own is not None:
                bound, bound_path, bound_value = own, path, value
        if bound is not None:
            varied = result.get("heave_frequency")
            self.check_bound_reach(
                bound_path,
                bound_value,
                bound,
                result["heave_amplitude"].parameters["low"],
                fixed,
                None if varied is None else float(varied.ppf(1.0)),
            )
        return tuple((name, result[name]) for name in FACTORS if name in result), bound

    def range_text(self, name: str, scale: float, unit: str) -> str:
        factor = FACTORS[name]
        return (
            f"[{_from_si(factor.accepted, scale):g}, {_from_si(factor.high, scale):g}"
            f"{']' if factor.high_inclusive else ')'} {unit}"
        )

    def analysis(
        self,
        table: Mapping[str, Any],
        kind: str,
        design: Mapping[str, Any],
        seed: int | None,
        solver: Mapping[str, Any],
    ) -> dict[str, Any]:
        if kind == "settings":
            return settings_kind.parse_analysis(self, table, design)
        self.check_keys(table, "analysis", _ANALYSIS_KEYS[kind], f" for a {kind} design")
        options: dict[str, Any] = {}
        if kind in ("sweep", "grid"):
            return options
        if kind == "sea_state_grid":
            options["unsafe_probability_limit"] = self.fraction(
                table.get("unsafe_probability_limit", DEFAULT_UNSAFE_PROBABILITY_LIMIT),
                "analysis.unsafe_probability_limit",
                "the unsafe probability limit P*",
            )
        if kind == "sobol":
            second = design["second_order"]
            calc = self.boolean(
                table.get("calc_second_order", second), "analysis.calc_second_order"
            )
            if calc and not second:
                raise self.fail(
                    "analysis.calc_second_order",
                    calc,
                    "second-order indices need "
                    "second-order sampling; set design.second_order = true or drop "
                    "this key",
                )
            options["calc_second_order"] = calc
        if kind in UNCERTAINTY_KINDS or kind == "sea_state_grid":
            quantiles = table.get("quantiles", list(DEFAULT_QUANTILES))
            if not isinstance(quantiles, list) or not quantiles:
                raise self.fail(
                    "analysis.quantiles",
                    quantiles,
                    "expected a non-empty array of probabilities in [0, 1]",
                )
            values = []
            for i, q in enumerate(quantiles):
                number = self.number(q, f"analysis.quantiles[{i}]")
                if not 0.0 <= number <= 1.0:
                    raise self.fail(f"analysis.quantiles[{i}]", q, "must lie in [0, 1]")
                values.append(number)
            if len(set(values)) != len(values):
                raise self.fail("analysis.quantiles", quantiles, "quantiles must be distinct")
            options["quantiles"] = sorted(values)
        options["conf_level"] = self.fraction(
            table.get("conf_level", 0.95), "analysis.conf_level", "the confidence level"
        )
        if "num_resamples" in _ANALYSIS_KEYS[kind]:
            options["num_resamples"] = self.integer(
                table.get("num_resamples", 100), "analysis.num_resamples", 2
            )
        policies = FAILED_POLICIES[kind]
        options["failed"] = self.string(
            table.get("failed", policies[0]),
            "analysis.failed",
            policies,
            f"failed-run policy for a {kind} design",
        )
        if kind in UNCERTAINTY_KINDS:
            options["collision_margin"] = float(solver.get("collision_margin", 0.0))
        elif kind in SENSITIVITY_KINDS:
            options["seed"] = seed
        return options

    def regional(
        self,
        table: Mapping[str, Any],
        solver: Mapping[str, Any],
        seed: int | None,
        outputs: tuple[str, ...],
    ) -> dict[str, Any]:
        """``rsa*`` and ``delta*`` keys of ``[analysis]`` (uncertainty designs)."""
        options: dict[str, Any] = {
            "rsa": self.boolean(table.get("rsa", False), "analysis.rsa"),
            "delta": self.boolean(table.get("delta", False), "analysis.delta"),
        }
        rsa_keys = [k for k in table if k.startswith("rsa_")]
        if rsa_keys and not options["rsa"]:
            raise self.fail(
                f"analysis.{rsa_keys[0]}",
                table[rsa_keys[0]],
                "set analysis.rsa = true to ask for regional sensitivity",
            )
        if "delta_resamples" in table and not options["delta"]:
            raise self.fail(
                "analysis.delta_resamples",
                table["delta_resamples"],
                "set analysis.delta = true to ask for delta indices",
            )
        if options["rsa"]:
            output = self.string(
                table.get("rsa_output", "min_clearance"), "analysis.rsa_output", METRICS, "metric"
            )
            if "rsa_threshold" in table:
                threshold = self.number(
                    table["rsa_threshold"], "analysis.rsa_threshold", _METRIC_TABLE[output].unit
                )
            elif output == "min_clearance":  # unsafe: a collision, as the solver flags it
                threshold = float(solver.get("collision_margin", 0.0))
            else:
                raise self.fail_missing(
                    "analysis.rsa_threshold",
                    f"give the value of "
                    f"{output} [{_METRIC_TABLE[output].unit}] that separates "
                    "safe from unsafe runs",
                )
            options.update(
                rsa_output=output,
                rsa_threshold=threshold,
                rsa_unsafe=self.string(
                    table.get("rsa_unsafe", "below"),
                    "analysis.rsa_unsafe",
                    ("below", "above"),
                    "side",
                ),
                rsa_bins=self.integer(table.get("rsa_bins", 10), "analysis.rsa_bins", 2),
            )
        if options["delta"]:
            options["delta_resamples"] = self.integer(
                table.get("delta_resamples", 10), "analysis.delta_resamples", 2
            )
        options["seed"] = seed
        return options


def _without_value(message: str, parameter: str) -> str:
    """``"std = -1 must be > 0"`` -> ``"must be > 0"`` (the key path already shows the value)."""
    prefix = f"{parameter} = "
    if message.startswith(prefix):
        rest = message[len(prefix) :]
        return rest.split(" ", 1)[1] if " " in rest else rest
    return message
