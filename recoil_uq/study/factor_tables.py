"""The tables that say what a design varies, read through a :class:`~recoil_uq.study.checker.
Checker`: ``[[sweeps]]``, grid lists, Morris / Sobol' ranges, distributions, and the
physically bounded heave (seastate-spec §7.3) that any of them may carry.

Each returns what :class:`~recoil_uq.study.study_file.Study` holds (SI values, FACTORS order);
the design kinds (:mod:`recoil_uq.study.kinds`) call the one they take.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from recoil_uq.model.factors import FACTORS
from recoil_uq.study.checker import PAPER_VALUES, Checker, from_si, to_si
from recoil_uq.study.designs import (
    DISTRIBUTIONS,
    Distribution,
    DistributionError,
    FactorRange,
    HeaveBound,
    Sweep,
)
from recoil_uq.study.study_file import DNV_PEAK_ENHANCEMENT, FACTOR_KEYS

__all__ = [
    "factor_table",
    "sweeps",
    "grid",
    "ranges",
    "distributions",
    "heave_bound",
    "bounded_values",
    "check_bound_reach",
    "BOUND_KEYS",
]

#: Bounds of the regular-heave amplitude box (seastate-spec §7.3) and their units.
BOUND_KEYS = {"max_velocity": "m/s", "max_acceleration": "m/s2"}
#: The grid and sweep lists that may carry the bound: it tests each run's (A, omega) pair.
_BOUNDED_LISTS = ("heave_amplitude", "heave_frequency")
_BOUND_TABLE = (
    "only heave_amplitude or heave_frequency takes a table { values = [...], "
    "max_velocity = ..., max_acceleration = ... } (the bounded heave)"
)
_TAIL_LIMIT = 1e-3  # largest probability an unbounded distribution may put outside §7


def factor_table(
    check: Checker, data: Mapping[str, Any], fixed: Mapping[str, Any], kind: str
) -> Mapping[str, Any]:
    """The ``[factors]`` table of a ``kind`` design that takes one (not ``[[sweeps]]``):
    present, not empty, each factor once and none also in ``[fixed]``."""
    if "sweeps" in data:
        raise check.fail(
            "sweeps",
            data["sweeps"],
            f"[[sweeps]] is for sweep designs; a {kind} design takes [factors]",
        )
    factors = check.table(data, "factors", "factors", required=True)
    if not factors:
        raise check.fail("factors", factors, "give at least one factor")
    check.unique_factors(factors, "factors")
    for key in factors:
        if FACTOR_KEYS[key][0] in fixed:
            raise check.fail(
                f"factors.{key}",
                factors[key],
                f"factor {FACTOR_KEYS[key][0]!r} is also in [fixed]",
            )
    return factors


def heave_bound(
    check: Checker,
    table: Mapping[str, Any],
    path: str,
    name: str,
    carriers: tuple[str, ...] = ("heave_amplitude",),
) -> HeaveBound | None:
    """The ``max_velocity`` / ``max_acceleration`` keys of a factor table
    (seastate-spec §7.3), or None when it has neither. ``carriers``: the factors that may
    carry them."""
    given = {key: table[key] for key in BOUND_KEYS if key in table}
    if not given:
        return None
    if name not in carriers:
        key = next(iter(given))
        raise check.fail(
            f"{path}.{key}",
            given[key],
            f"only {' or '.join(carriers)} takes a velocity or acceleration bound",
        )
    bounds = {}
    for key, value in given.items():
        bounds[key] = check.number(value, f"{path}.{key}", BOUND_KEYS[key])
        if bounds[key] <= 0:
            raise check.fail(f"{path}.{key}", value, "must be > 0")
    return HeaveBound(**bounds)


def bounded_values(
    check: Checker, value: Any, path: str, name: str, scale: float, unit: str, dnv: bool = False
) -> tuple[tuple[float, ...], HeaveBound | None]:
    """A grid or sweep list, plain or as ``{ values = [...], max_velocity = ...,
    max_acceleration = ... }`` on the heave amplitude or frequency: the heaves outside
    Eq. 7.2 are skipped (seastate-spec §7.3)."""
    if not isinstance(value, dict):
        return check.values_list(value, path, name, scale, unit, dnv), None
    check.check_keys(value, path, ("values", *BOUND_KEYS, "max_amplitude"))
    if "values" not in value:
        raise check.fail_missing(f"{path}.values", f"give the values [{unit}] beside the bound")
    bound = heave_bound(check, value, path, name, _BOUNDED_LISTS)
    if bound is None:
        raise check.fail(
            path,
            value,
            "a table here bounds the heave: give max_velocity "
            "[m/s] and/or max_acceleration [m/s2], or write the plain list",
        )
    if "max_amplitude" in value:  # the 7 m cap of Eq. 7.2
        cap = check.factor_value(
            value["max_amplitude"], f"{path}.max_amplitude", "heave_amplitude", 1.0, "m"
        )
        bound = dataclasses.replace(bound, max_amplitude=cap)
    return check.values_list(value["values"], f"{path}.values", name, scale, unit, dnv), bound


def sweeps(check: Checker, value: Any, fixed: Mapping[str, float]) -> tuple[Sweep, ...]:
    if value is None:
        raise check.fail_missing("sweeps", "a sweep design needs at least one [[sweeps]] table")
    if not isinstance(value, list) or not value or not all(isinstance(v, dict) for v in value):
        raise check.fail("sweeps", value, "expected one or more [[sweeps]] tables")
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
            raise check.fail(
                path,
                table,
                f"a sweep varies exactly one factor, this one "
                f"{problem}; allowed keys: name, fixed, and one factor key of "
                f"{', '.join(FACTOR_KEYS)}",
            )
        key = factor_keys[0]
        name_, scale, unit = check.factor_key(key, f"{path}.{key}", table[key])
        if isinstance(table[key], dict) and name_ not in _BOUNDED_LISTS:
            raise check.fail(
                f"{path}.{key}",
                table[key],
                f"expected an array of values [{unit}] (or {PAPER_VALUES!r}); {_BOUND_TABLE}",
            )
        values, bound = bounded_values(check, table[key], f"{path}.{key}", name_, scale, unit)
        label = check.string(table.get("name", key), f"{path}.name")
        if not label.strip():
            raise check.fail(f"{path}.name", label, "must not be empty")
        own = check.table(table, "fixed", f"{path}.fixed")
        own_fixed = check.fixed_table(own, f"{path}.fixed")
        if own_fixed.get("peak_enhancement") == DNV_PEAK_ENHANCEMENT:
            raise check.fail(
                f"{path}.fixed.peak_enhancement",
                DNV_PEAK_ENHANCEMENT,
                "the DNV rule is not for sweeps; give a number",
            )
        if name_ in own_fixed:
            raise check.fail(f"{path}.fixed", own, f"fixes the swept factor {name_!r}")
        if name_ in fixed:
            raise check.fail(f"{path}.{key}", table[key], f"factor {name_!r} is also in [fixed]")
        sweeps.append(Sweep(label, name_, values, tuple({**fixed, **own_fixed}.items()), bound))
    names = [s.name for s in sweeps]
    for i, label in enumerate(names, start=1):
        if names.index(label) != i - 1:
            raise check.fail(
                f"sweeps[{i}].name",
                label,
                "sweep names must be unique (give each sweep its own name = ...)",
            )
    return tuple(sweeps)


def grid(
    check: Checker, factors: Mapping[str, Any]
) -> tuple[tuple[tuple[str, tuple[float, ...]], ...], HeaveBound | None]:
    """The grid levels (FACTORS order) and the heave bound one of them carries."""
    grid = {}
    bound, carrier = None, ""
    for key, value in factors.items():
        name, scale, unit = FACTOR_KEYS[key]
        path = f"factors.{key}"
        if isinstance(value, dict) and name not in _BOUNDED_LISTS:
            raise check.fail(
                path,
                value,
                "a grid design takes an array of values "
                f"[{unit}] (or {PAPER_VALUES!r}) per factor; {_BOUND_TABLE}",
            )
        grid[name], own = bounded_values(check, value, path, name, scale, unit, dnv=True)
        if own is not None and bound is not None:
            raise check.fail(
                path, value, f"the heave bound is already given on {carrier}; give it once"
            )
        if own is not None:
            bound, carrier = own, path
    return tuple((name, grid[name]) for name in FACTORS if name in grid), bound


def ranges(
    check: Checker, factors: Mapping[str, Any], fixed: Mapping[str, Any]
) -> tuple[FactorRange, ...]:
    ranges = {}
    groups: dict[str, str] = {}
    for key, value in factors.items():
        path = f"factors.{key}"
        name, scale, unit = FACTOR_KEYS[key]
        if not isinstance(value, dict):
            raise check.fail(
                path,
                value,
                "a Morris or Sobol' design takes a table per factor"
                f" (low, high [{unit}], group), e.g. [{path}] or {key} = {{}}",
            )
        check.check_keys(value, path, ("low", "high", "group", *BOUND_KEYS))
        factor = FACTORS[name]
        low = (
            check.factor_value(value["low"], f"{path}.low", name, scale, unit, bound=True)
            if "low" in value
            else factor.low
        )
        high = (
            check.factor_value(value["high"], f"{path}.high", name, scale, unit, bound=True)
            if "high" in value
            else factor.high
        )
        if not low < high:
            raise check.fail(
                f"{path}.high",
                value.get("high", from_si(high, scale)),
                f"must be greater than low = {from_si(low, scale):g} {unit} "
                "(the range is empty or inverted)",
            )
        group = None
        if "group" in value:
            group = check.string(value["group"], f"{path}.group")
            if not group.strip():
                raise check.fail(f"{path}.group", group, "must not be empty")
            groups[name] = group
        bound = heave_bound(check, value, path, name)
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
            raise check.fail(
                f"factors.{key}.group",
                group,
                "a group may not be named after another varied factor",
            )
    amplitude = ranges.get("heave_amplitude")
    if amplitude is not None and amplitude.bounded:
        key = next(k for k in factors if FACTOR_KEYS[k][0] == "heave_amplitude")
        varied = ranges.get("heave_frequency")
        check_bound_reach(
            check,
            f"factors.{key}",
            factors[key],
            amplitude.heave_bound,
            amplitude.low,
            fixed,
            None if varied is None else varied.high,
        )
    units = {r.group if r.group is not None else r.name for r in ranges.values()}
    if len(units) < 2:
        raise check.fail(
            "factors",
            factors,
            "a sensitivity design needs at least 2 factors "
            f"or groups, got {len(units)} ({', '.join(sorted(units))})",
        )
    return tuple(ranges[name] for name in FACTORS if name in ranges)


def check_bound_reach(
    check: Checker,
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
        raise check.fail(
            path,
            value,
            f"the bound A_max(omega) falls below low = {low:g} m at heave_frequency {top:g} rad/s",
        )


def distributions(
    check: Checker, factors: Mapping[str, Any], fixed: Mapping[str, Any]
) -> tuple[tuple[tuple[str, Distribution], ...], HeaveBound | None]:
    """The distributions (FACTORS order) and the heave bound of the amplitude's."""
    result = {}
    bound = None
    for key, value in factors.items():
        path = f"factors.{key}"
        name, scale, unit = FACTOR_KEYS[key]
        if not isinstance(value, dict):
            raise check.fail(
                path,
                value,
                "an uncertainty design takes a table per factor "
                "with distribution = ... and its named parameters",
            )
        if "distribution" not in value:
            raise check.fail_missing(
                f"{path}.distribution", f"allowed distributions: {', '.join(DISTRIBUTIONS)}"
            )
        kind = check.string(
            value["distribution"], f"{path}.distribution", tuple(DISTRIBUTIONS), "distribution"
        )
        parameters = DISTRIBUTIONS[kind]
        check.check_keys(
            value,
            path,
            ("distribution", *parameters, *BOUND_KEYS),
            f" for a {kind} distribution",
        )
        own = heave_bound(check, value, path, name)
        if own is not None and "high" not in parameters:
            raise check.fail(
                f"{path}.distribution",
                kind,
                "a bounded heave amplitude needs "
                "a distribution with low and high (uniform, triangular, "
                "truncnormal)",
            )
        for p in parameters:
            if p not in value:
                raise check.fail_missing(
                    f"{path}.{p}", f"a {kind} distribution takes {', '.join(parameters)}"
                )
        raw = {
            p: check.number(value[p], f"{path}.{p}", "1" if p == "log_std" else unit)
            for p in parameters
        }
        try:  # the checks (std > 0, low <= mode <= high, ...) do not depend on the unit
            Distribution(kind, raw)
        except DistributionError as error:
            p = error.parameter or "distribution"
            raise check.fail(f"{path}.{p}", value.get(p), _without_value(str(error), p)) from None
        si = {}
        for p in parameters:
            if p == "log_std":
                si[p] = raw[p]
            elif p == "std":
                si[p] = to_si(raw[p], scale)
            else:  # a location (low, high, mode, mean, median): inside the §7 range
                si[p] = check.factor_value(value[p], f"{path}.{p}", name, scale, unit, bound=True)
        dist = Distribution(kind, si)
        if kind in ("normal", "lognormal"):
            frozen = dist.frozen()
            factor = FACTORS[name]
            outside = float(frozen.cdf(factor.low) + frozen.sf(factor.high))
            if outside > _TAIL_LIMIT:
                raise check.fail(
                    path,
                    value,
                    f"this {kind} distribution puts "
                    f"{outside:.2%} of its probability outside the §7 range "
                    f"{check.range_text(name, scale, unit)} (at most "
                    f"{_TAIL_LIMIT:.1%} allowed); narrow it or use truncnormal",
                )
        result[name] = dist
        if own is not None:
            bound, bound_path, bound_value = own, path, value
    if bound is not None:
        varied = result.get("heave_frequency")
        check_bound_reach(
            check,
            bound_path,
            bound_value,
            bound,
            result["heave_amplitude"].parameters["low"],
            fixed,
            None if varied is None else float(varied.ppf(1.0)),
        )
    return tuple((name, result[name]) for name in FACTORS if name in result), bound


def _without_value(message: str, parameter: str) -> str:
    """``"std = -1 must be > 0"`` -> ``"must be > 0"`` (the key path already shows the value)."""
    prefix = f"{parameter} = "
    if message.startswith(prefix):
        rest = message[len(prefix) :]
        return rest.split(" ", 1)[1] if " " in rest else rest
    return message
