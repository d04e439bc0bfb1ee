"""The ``settings`` design kind: conditions × settings × uncertainty under the force balance,
which settings pass every acceptance check and the recommended one per condition
(:mod:`recoil_uq.study.settings` builds the design and ``OUT/settings.nc``)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from recoil_uq.errors import ModelError
from recoil_uq.model.factors import check_factor_scope, factor_names
from recoil_uq.study.analysis.uncertainty import wilson_interval
from recoil_uq.study.checker import Checker
from recoil_uq.study.designs import Design
from recoil_uq.study.kinds.common import failed_policy, margin_scale, phase_grid
from recoil_uq.study.kinds.record import (
    DesignColumns,
    DesignKind,
    DesignParts,
    StudyTables,
    no_options,
)
from recoil_uq.study.settings import (
    CRITERIA,
    DEFAULT_PHASES,
    DEFAULT_SETTING_UNSAFE_LIMIT,
    FAILED,
    SETTINGS_FILE,
    SETTINGS_KIND,
    UNCERTAINTY_FACTORS,
    interval_trials,
    settings_analysis,
    settings_design,
    uncertainty_grid,
)
from recoil_uq.study.study_file import Study

__all__ = ["KIND", "DESIGN_KEYS", "ANALYSIS_KEYS", "parse_factors", "parse_analysis"]

#: Keys of ``[design]`` and ``[analysis]`` of a settings study.
DESIGN_KEYS = ("kind", "conditions", "settings", "uncertainty")
ANALYSIS_KEYS = ("criterion", "unsafe_probability_limit", "conf_level", "failed", "margin_scale")
_REGULAR_KEYS = ("phases", "phase_deg")
_IRREGULAR_KEYS = ("realisations", "disconnect_instants", "instant_spacing")


def parse_factors(check: Checker, tables: StudyTables, design: dict[str, Any]) -> DesignParts:
    """The ``[design]`` table of a settings study as design options (pairs, SI values)."""
    for key in ("factors", "sweeps"):
        if key in tables.data:
            raise check.fail(
                key,
                tables.data[key],
                "a settings design takes its grids in "
                "[design.conditions], [design.settings] and "
                "[design.uncertainty]",
            )
    return DesignParts(_options(check, tables.design, tables.solver, tables.fixed, tables.seed))


def _options(
    check: Checker,
    table: Mapping[str, Any],
    solver: Mapping[str, Any],
    fixed: Mapping[str, Any],
    seed: int | None,
) -> dict[str, Any]:
    heave = solver.get("heave", "regular")
    grids = {}
    for part, required in (("conditions", False), ("settings", True)):
        path = f"design.{part}"
        values = check.table(table, part, path, required=required)
        if required and not values:
            raise check.fail(
                path,
                values,
                "give at least one controllable factor, e.g. top_tension_ratio = [0.9, 1.0, 1.1]",
            )
        check.unique_factors(values, path)
        grid = {}
        for key, value in values.items():
            name, scale, unit = check.factor_key(key, f"{path}.{key}", value)
            if name in UNCERTAINTY_FACTORS:
                raise check.fail(
                    f"{path}.{key}",
                    value,
                    "this factor is the uncertainty "
                    "every setting must survive; set it in [design.uncertainty]",
                )
            if name not in factor_names(heave):
                raise check.fail(
                    f"{path}.{key}",
                    value,
                    f"heave = {heave!r} does not use this "
                    f"factor; its factors: {', '.join(factor_names(heave))}",
                )
            if name in fixed:
                raise check.fail(f"{path}.{key}", value, f"factor {name!r} is also in [fixed]")
            if part == "settings" and name in grids["conditions"]:
                raise check.fail(f"{path}.{key}", value, f"factor {name!r} is already a condition")
            grid[name] = check.values_list(value, f"{path}.{key}", name, scale, unit, dnv=True)
            try:  # the engineering factors need the force balance (and the valve), E1 / E9.1
                check_factor_scope(
                    {name: grid[name]},
                    solver.get("formulation") == "force_balance",
                    bool(solver.get("anti_recoil")),
                )
            except ModelError as error:
                raise check.fail(
                    f"{path}.{key}",
                    value,
                    f"{error}; set [solver] formulation "
                    '= "force_balance" (and anti_recoil = true for the ars_* '
                    "factors)",
                ) from None
        grids[part] = grid
    if solver.get("formulation") != "force_balance":
        raise check.fail(
            "solver.formulation",
            solver.get("formulation", "wang_gao_2019"),
            'a settings study needs the acceptance checks of formulation = "force_balance"',
        )
    uncertainty = check.table(table, "uncertainty", "design.uncertainty")
    options: dict[str, Any] = {
        "conditions": tuple(grids["conditions"].items()),
        "settings": tuple(grids["settings"].items()),
        "heave": heave,
    }
    if heave == "irregular":
        check.check_keys(
            uncertainty, "design.uncertainty", _IRREGULAR_KEYS, " with irregular heave"
        )
        if seed is None or seed >= 2**32:
            raise check.fail(
                "study.seed",
                seed,
                "a settings study on sea states derives the "
                "wave seeds seed * 2**20 + i from it: give an integer in "
                "[0, 2**32)",
            )
        if "realisations" not in uncertainty:
            raise check.fail_missing(
                "design.uncertainty.realisations",
                "give the number of wave seeds per setting (>= 1)",
            )
        options["realisations"] = check.integer(
            uncertainty["realisations"], "design.uncertainty.realisations", 1
        )
        options["disconnect_instants"] = check.integer(
            uncertainty.get("disconnect_instants", 1), "design.uncertainty.disconnect_instants", 1
        )
        spacing = check.number(
            uncertainty.get("instant_spacing", 90.0), "design.uncertainty.instant_spacing", "s"
        )
        if not spacing > 0:
            raise check.fail("design.uncertainty.instant_spacing", spacing, "must be > 0 s")
        options["instant_spacing"] = spacing
        return options
    check.check_keys(uncertainty, "design.uncertainty", _REGULAR_KEYS, " with regular heave")
    phases = phase_grid(check, uncertainty, "design.uncertainty", DEFAULT_PHASES)
    options["phase_deg"] = phases
    return options


def parse_analysis(
    check: Checker, table: Mapping[str, Any], tables: StudyTables, design: Mapping[str, Any]
) -> dict[str, Any]:
    """The ``[analysis]`` table of a settings study as :func:`settings_analysis` keywords."""
    criterion = check.string(
        table.get("criterion", CRITERIA[0]), "analysis.criterion", CRITERIA, "criterion"
    )
    conf_level = check.fraction(
        table.get("conf_level", 0.95), "analysis.conf_level", "the confidence level"
    )
    options: dict[str, Any] = {"criterion": criterion, "conf_level": conf_level}
    if "unsafe_probability_limit" in table and criterion != "probability":
        raise check.fail(
            "analysis.unsafe_probability_limit",
            table["unsafe_probability_limit"],
            'only the criterion "probability" takes a limit; set criterion = "probability"',
        )
    if criterion == "probability":
        limit = check.fraction(
            table.get("unsafe_probability_limit", DEFAULT_SETTING_UNSAFE_LIMIT),
            "analysis.unsafe_probability_limit",
            "the limit of P(unsafe)",
        )
        trials = interval_trials(design)
        best = wilson_interval(0, trials, conf_level)[1]
        if best >= limit:
            raise check.fail(
                "analysis.unsafe_probability_limit",
                limit,
                f"with {trials} independent runs per setting even 0 unsafe runs "
                f"give a Wilson upper bound of {best:.3g}, so no setting could "
                "be feasible; raise the limit or the number of phases / "
                "realisations",
            )
        options["unsafe_probability_limit"] = limit
    options["failed"] = failed_policy(check, table, SETTINGS_KIND, FAILED.policies)
    options["margin_scale"] = margin_scale(check, table)
    return options


def build(study: Study, columns: DesignColumns) -> Design:
    options = study.design_options
    return settings_design(
        dict(options["conditions"]),
        dict(options["settings"]),
        uncertainty_grid(options, study.seed),
        base=columns.base,
        units=columns.units,
        interval_trials=interval_trials(options),
    )


def varied_factors(parts: DesignParts, seed: int | None) -> set[str]:
    options = parts.design
    swept = {name for part in ("conditions", "settings") for name, _ in options[part]}
    return swept | set(uncertainty_grid(options, seed))


def runs(study: Study, n: int | None) -> int:
    """Conditions × settings × the uncertainty grid, counted without drawing it."""
    options = study.design_options
    cells = math.prod(
        len(values) for part in ("conditions", "settings") for _, values in options[part]
    )
    if options.get("heave", "regular") == "irregular":
        return cells * options["realisations"] * options["disconnect_instants"]
    return cells * len(options["phase_deg"])


KIND = DesignKind(
    name=SETTINGS_KIND,
    design_keys=DESIGN_KEYS,
    analysis_keys=ANALYSIS_KEYS,
    failed_policies=FAILED.policies,
    random=False,
    parse_design=no_options,
    parse_factors=parse_factors,
    parse_analysis=parse_analysis,
    build=build,
    analyse=settings_analysis,
    varied_factors=varied_factors,
    analysis_file=SETTINGS_FILE,
    runs=runs,
)
