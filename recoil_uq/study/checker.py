"""The checker of study files: one-line errors, key and type checks, and factor values in file
units converted to SI.

Every check names the file, the key path, the value and what is allowed, in one line
(:class:`~recoil_uq.errors.StudyError`). The parser (:mod:`recoil_uq.study.parser`) and every
design kind (:mod:`recoil_uq.study.kinds`) read their tables through one :class:`Checker`, so
a kind's keys fail exactly as the common ones do.
"""

from __future__ import annotations

import difflib
import json
import math
from collections.abc import Mapping
from decimal import Decimal
from typing import Any

from recoil_uq.errors import StudyError
from recoil_uq.model.factors import FACTORS
from recoil_uq.model.options import OPTION_RULES
from recoil_uq.study.designs import DNV_LEVEL
from recoil_uq.study.study_file import DNV_PEAK_ENHANCEMENT, FACTOR_KEYS

__all__ = ["Checker", "PAPER_VALUES", "to_si", "from_si", "show"]

#: A factor list written as this string takes the paper's sweep values (Section 4.4).
PAPER_VALUES = "section 4.4"


def to_si(value: float, scale: float) -> float:
    """``value`` in file units -> SI, rounded once from the decimal the file shows.

    482.6 mm becomes the double nearest to 0.4826 m (482.6 / 1000 would give
    0.48260000000000003), so millimetre keys reproduce the metre values exactly.
    """
    if scale == 1.0:
        return float(value)
    return float(Decimal(repr(float(value))) / Decimal(repr(scale)))


def from_si(value: float, scale: float) -> float:
    """SI -> file units, for messages."""
    if scale == 1.0:
        return float(value)
    return float(Decimal(repr(float(value))) * Decimal(repr(scale)))


def show(value: Any) -> str:
    """A value as it would be written in TOML, shortened to one line."""
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, (str, int, float)):
        text = json.dumps(value) if isinstance(value, str) else repr(value)
    elif isinstance(value, dict):
        text = "{" + ", ".join(f"{k} = {show(v)}" for k, v in value.items()) + "}"
    elif isinstance(value, list):
        text = "[" + ", ".join(show(v) for v in value) + "]"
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


class Checker:
    """The checks of one study file, each raising a one-line :class:`StudyError` that names
    ``source``, the key path, the value and what is allowed.

    Errors (:meth:`fail`, :meth:`fail_missing`), keys (:meth:`check_keys`), TOML types
    (:meth:`table`, :meth:`string`, :meth:`boolean`, :meth:`integer`, :meth:`number`,
    :meth:`fraction`) and factor values (:meth:`factor_key`, :meth:`unique_factors`,
    :meth:`factor_value`, :meth:`values_list`, :meth:`fixed_table`).
    """

    def __init__(self, source: str):
        self.source = source

    # ---- errors ------------------------------------------------------------------------
    def fail(self, key: str, value: Any, problem: str) -> StudyError:
        return StudyError(f"{self.source}: {key} = {show(value)}: {problem}")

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

    def option_value(self, name: str, value: Any, key: str) -> Any:
        """A value of the solver option ``name`` with the TOML type its rule asks for
        (:data:`~recoil_uq.model.options.OPTION_RULES`); its range is the rule's to check
        (:class:`~recoil_uq.model.options.SolverOptions`)."""
        rule = OPTION_RULES[name]
        if rule.kind == "choice":
            return self.string(value, key, rule.choices, name)
        if rule.kind == "bool":
            return self.boolean(value, key)
        if rule.kind == "number":
            return self.number(value, key, rule.unit)
        if rule.kind == "integer":
            return self.integer(value, key)
        return value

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
        number = to_si(self.number(value, key, unit), scale)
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
            if mm_key in FACTOR_KEYS and factor.contains(to_si(si_value, 1000.0)):
                text += (
                    f"; it looks like millimetres: write {mm_key} = {si_value:g}, or give "
                    f"{name} in metres"
                )
            return text
        low, high = from_si(factor.accepted, scale), from_si(factor.high, scale)
        return (
            f"outside the §7 range [{low:g}, {high:g}{']' if factor.high_inclusive else ')'} {unit}"
        )

    def values_list(
        self, value: Any, key: str, name: str, scale: float, unit: str, dnv: bool = False
    ) -> tuple[float, ...]:
        """A list of values of factor ``name`` (SI), or the paper's sweep values. ``dnv``: a
        grid list, where ``peak_enhancement`` may hold "dnv" (the DNV-RP-C205 rule,
        seastate-spec §4.5), stored as the level :data:`DNV_LEVEL`."""
        if value == PAPER_VALUES:
            return FACTORS[name].sweep_values
        if not isinstance(value, list) or not value:
            raise self.fail(
                key,
                value,
                f"expected a non-empty array of numbers [{unit}] or "
                f"{PAPER_VALUES!r} for the paper's values",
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

    def range_text(self, name: str, scale: float, unit: str) -> str:
        factor = FACTORS[name]
        return (
            f"[{from_si(factor.accepted, scale):g}, {from_si(factor.high, scale):g}"
            f"{']' if factor.high_inclusive else ')'} {unit}"
        )
