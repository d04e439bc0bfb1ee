"""What several design kinds share: the ``[analysis]`` options most of them take, the heave
rules, and the parse of Morris and Sobol' ranges."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from recoil_uq.model.guards import MAX_RUNS
from recoil_uq.model.metrics import ACCEPTANCE_CHECKS, RIG_CHECKS
from recoil_uq.study.analysis.common import DEFAULT_QUANTILES
from recoil_uq.study.checker import Checker
from recoil_uq.study.factor_tables import factor_table, ranges
from recoil_uq.study.kinds.record import DesignParts, StudyTables

__all__ = [
    "conf_level",
    "quantiles",
    "num_resamples",
    "failed_policy",
    "wave_seed_rule",
    "regular_heave_only",
    "ranges_of",
    "varied_ranges",
    "phase_grid",
    "margin_scale",
]

#: Every acceptance check of either table (E8, rig R4.3), for ``[analysis] margin_scale``.
_ALL_CHECKS = tuple(dict.fromkeys((*ACCEPTANCE_CHECKS, *RIG_CHECKS)))


def conf_level(check: Checker, table: Mapping[str, Any]) -> float:
    """``[analysis] conf_level``, default 0.95."""
    return check.fraction(
        table.get("conf_level", 0.95), "analysis.conf_level", "the confidence level"
    )


def quantiles(check: Checker, table: Mapping[str, Any]) -> list[float]:
    """``[analysis] quantiles``: distinct probabilities, sorted; default
    :data:`~recoil_uq.study.analysis.DEFAULT_QUANTILES`."""
    given = table.get("quantiles", list(DEFAULT_QUANTILES))
    if not isinstance(given, list) or not given:
        raise check.fail(
            "analysis.quantiles",
            given,
            "expected a non-empty array of probabilities in [0, 1]",
        )
    values = []
    for i, q in enumerate(given):
        number = check.number(q, f"analysis.quantiles[{i}]")
        if not 0.0 <= number <= 1.0:
            raise check.fail(f"analysis.quantiles[{i}]", q, "must lie in [0, 1]")
        values.append(number)
    if len(set(values)) != len(values):
        raise check.fail("analysis.quantiles", given, "quantiles must be distinct")
    return sorted(values)


def num_resamples(check: Checker, table: Mapping[str, Any]) -> int:
    """``[analysis] num_resamples`` of a bootstrap, default 100."""
    return check.integer(table.get("num_resamples", 100), "analysis.num_resamples", 2)


def failed_policy(
    check: Checker, table: Mapping[str, Any], kind: str, policies: tuple[str, ...]
) -> str:
    """``[analysis] failed``: one of ``policies``, default the first."""
    return check.string(
        table.get("failed", policies[0]),
        "analysis.failed",
        policies,
        f"failed-run policy for a {kind} design",
    )


def wave_seed_rule(check: Checker, heave: str, seed: int | None) -> None:
    """Irregular heave derives the wave seeds from ``study.seed`` (seastate-spec §4.2)."""
    if heave == "irregular" and not (seed is not None and seed < 2**32):
        raise check.fail(
            "study.seed",
            seed,
            "irregular heave derives the wave seeds "
            "seed * 2**20 + i from it: it must be an integer in [0, 2**32)",
        )


def regular_heave_only(kind: str) -> Callable[[Checker, str, int | None], None]:
    """The heave rule of a sensitivity design: the wave seed would be noise, not a factor."""

    def rule(check: Checker, heave: str, seed: int | None) -> None:
        if heave == "irregular":
            raise check.fail(
                "solver.heave",
                heave,
                f"a {kind} design cannot take irregular "
                "heave: the wave seed is intrinsic noise, not a factor; use "
                "sea_state_grid, monte_carlo or latin_hypercube",
            )

    return rule


def ranges_of(kind: str) -> Callable[[Checker, StudyTables, dict[str, Any]], DesignParts]:
    """The ``parse_factors`` of a Morris or Sobol' design: a uniform range per factor."""

    def parse(check: Checker, tables: StudyTables, design: dict[str, Any]) -> DesignParts:
        factors = factor_table(check, tables.data, tables.fixed, kind)
        return DesignParts(design, ranges=ranges(check, factors, tables.fixed))

    return parse


def varied_ranges(parts: DesignParts, seed: int | None) -> set[str]:
    """The factors of a Morris or Sobol' design's ranges."""
    return {r.name for r in parts.ranges}


def phase_grid(
    check: Checker, table: Mapping[str, Any], path: str, default: int
) -> tuple[float, ...]:
    """A deterministic grid of heave phases [deg] from ``table``: ``phases = N`` equally
    spaced phases (default ``default``: 0, 360/N, ...), or an explicit ``phase_deg = [...]``,
    not both; ``path`` is the table's key path."""
    if "phases" in table and "phase_deg" in table:
        raise check.fail(
            path,
            table,
            "give phases (a number of equally spaced phases) or phase_deg (a list), not both",
        )
    if "phase_deg" in table:
        return check.values_list(table["phase_deg"], f"{path}.phase_deg", "phase_deg", 1.0, "deg")
    count = check.integer(table.get("phases", default), f"{path}.phases", 1)
    if count > MAX_RUNS:  # the phases are listed in the study: refused before that
        raise check.fail(
            f"{path}.phases",
            count,
            f"at most {MAX_RUNS:,} equally spaced phases (one every "
            f"{360.0 / MAX_RUNS:g} deg), the work cap of a whole design",
        )
    return tuple(360.0 * j / count for j in range(count))


def margin_scale(check: Checker, table: Mapping[str, Any]) -> tuple[tuple[str, float], ...]:
    """``[analysis] margin_scale = { check = scale, ... }``: the normalisation scale of the
    named acceptance checks (> 0, in the unit of the check's margin;
    :func:`~recoil_uq.study.analysis.common.margin_scales`)."""
    scales = check.table(table, "margin_scale", "analysis.margin_scale")
    check.check_keys(scales, "analysis.margin_scale", _ALL_CHECKS, " (acceptance checks)")
    for key, value in scales.items():
        if not check.number(value, f"analysis.margin_scale.{key}") > 0:
            raise check.fail(
                f"analysis.margin_scale.{key}",
                value,
                "must be > 0 (in the unit of the check's margin)",
            )
    return tuple((key, float(value)) for key, value in scales.items())
