"""The ``sea_state_grid`` design kind: Hs × Tp cells × wave realisations × disconnect
instants under irregular heave, P(unsafe) per cell with its Wilson interval and the limiting
Hs (seastate-spec §7.1)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from recoil_uq.model.factors import FACTORS
from recoil_uq.study.analysis.sea_state import (
    DEFAULT_UNSAFE_PROBABILITY_LIMIT,
    FAILED,
    sea_state_statistics,
)
from recoil_uq.study.checker import Checker
from recoil_uq.study.designs import Design, sea_state_grid_design
from recoil_uq.study.kinds.common import conf_level, failed_policy, quantiles, wave_seed_rule
from recoil_uq.study.kinds.record import DesignColumns, DesignKind, DesignParts, StudyTables
from recoil_uq.study.study_file import Study

__all__ = ["KIND"]

#: The factors the design sets per run; [fixed] may not hold them.
_PER_RUN = ("significant_wave_height", "peak_period", "wave_seed", "disconnect_time")


def parse_design(check: Checker, table: Mapping[str, Any]) -> dict[str, Any]:
    for name in ("significant_wave_height", "peak_period", "realisations"):
        if name not in table:
            raise check.fail_missing(
                f"design.{name}",
                "a sea_state_grid design needs "
                "significant_wave_height, peak_period (arrays) "
                "and realisations",
            )
    options: dict[str, Any] = {}
    for name in ("significant_wave_height", "peak_period"):
        options[name] = list(
            check.values_list(table[name], f"design.{name}", name, 1.0, FACTORS[name].unit)
        )
    options["realisations"] = check.integer(table["realisations"], "design.realisations", 1)
    options["disconnect_instants"] = check.integer(
        table.get("disconnect_instants", 1), "design.disconnect_instants", 1
    )
    options["instant_spacing"] = check.number(
        table.get("instant_spacing", 90.0), "design.instant_spacing", "s"
    )
    if options["instant_spacing"] <= 0:
        raise check.fail("design.instant_spacing", table["instant_spacing"], "must be > 0 s")
    options["max_steepness"] = check.number(
        table.get("max_steepness", 1.0 / 15.0), "design.max_steepness"
    )
    if options["max_steepness"] <= 0:
        raise check.fail(
            "design.max_steepness",
            table["max_steepness"],
            "must be > 0 (2 pi Hs / (g Tp^2); 1/15 by default)",
        )
    return options


def check_heave(check: Checker, heave: str, seed: int | None) -> None:
    if heave != "irregular":
        raise check.fail("solver.heave", heave, 'a sea_state_grid design needs heave = "irregular"')
    wave_seed_rule(check, heave, seed)


def parse_factors(check: Checker, tables: StudyTables, design: dict[str, Any]) -> DesignParts:
    data = tables.data
    if "factors" in data or "sweeps" in data:
        key = "factors" if "factors" in data else "sweeps"
        raise check.fail(
            key,
            data[key],
            "a sea_state_grid design takes its grid in "
            "[design] (significant_wave_height, peak_period); hold other "
            "factors in [fixed]",
        )
    for factor in _PER_RUN:
        if factor in tables.fixed:
            raise check.fail(
                f"fixed.{factor}",
                tables.fixed[factor],
                "the sea_state_grid design sets this factor per run",
            )
    return DesignParts(design)


def parse_analysis(
    check: Checker, table: Mapping[str, Any], tables: StudyTables, design: Mapping[str, Any]
) -> dict[str, Any]:
    return {
        "unsafe_probability_limit": check.fraction(
            table.get("unsafe_probability_limit", DEFAULT_UNSAFE_PROBABILITY_LIMIT),
            "analysis.unsafe_probability_limit",
            "the unsafe probability limit P*",
        ),
        "quantiles": quantiles(check, table),
        "conf_level": conf_level(check, table),
        "failed": failed_policy(check, table, "sea_state_grid", FAILED.policies),
    }


def build(study: Study, columns: DesignColumns) -> Design:
    options = study.design_options
    return sea_state_grid_design(
        options["significant_wave_height"],
        options["peak_period"],
        realisations=options["realisations"],
        disconnect_instants=options["disconnect_instants"],
        instant_spacing=options["instant_spacing"],
        max_steepness=options["max_steepness"],
        seed=study.seed,
        base=columns.base,
        units=columns.units,
    )


def runs(study: Study, n: int | None) -> int:
    """Hs levels × Tp levels × realisations × instants (the steep cells are skipped)."""
    options = study.design_options
    return (
        len(options["significant_wave_height"])
        * len(options["peak_period"])
        * options["realisations"]
        * options["disconnect_instants"]
    )


KIND = DesignKind(
    name="sea_state_grid",
    design_keys=(
        "kind",
        "significant_wave_height",
        "peak_period",
        "realisations",
        "disconnect_instants",
        "instant_spacing",
        "max_steepness",
    ),
    analysis_keys=("quantiles", "conf_level", "unsafe_probability_limit", "failed"),
    failed_policies=FAILED.policies,
    random=True,
    parse_design=parse_design,
    parse_factors=parse_factors,
    parse_analysis=parse_analysis,
    build=build,
    analyse=sea_state_statistics,
    varied_factors=lambda parts, seed: ("significant_wave_height", "peak_period"),
    check_heave=check_heave,
    runs=runs,
)
