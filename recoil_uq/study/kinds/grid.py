"""The ``grid`` design kind: a full-factorial grid over ``[factors]`` lists, the outputs laid
out on it (:func:`~recoil_uq.study.analysis.grid_summary`)."""

from __future__ import annotations

import math
from typing import Any

from recoil_uq.study.analysis.tables import grid_summary
from recoil_uq.study.checker import Checker
from recoil_uq.study.designs import Design, grid_design
from recoil_uq.study.factor_tables import factor_table, grid
from recoil_uq.study.kinds.record import (
    DesignColumns,
    DesignKind,
    DesignParts,
    StudyTables,
    no_options,
)
from recoil_uq.study.study_file import Study

__all__ = ["KIND"]


def parse_factors(check: Checker, tables: StudyTables, design: dict[str, Any]) -> DesignParts:
    factors = factor_table(check, tables.data, tables.fixed, "grid")
    levels, bound = grid(check, factors)
    return DesignParts(design, grid=levels, heave_bound=bound)


def build(study: Study, columns: DesignColumns) -> Design:
    levels = dict(study.grid)
    return grid_design(
        {name: levels[name] for name in columns.names if name in levels},
        columns.base,
        units=columns.units,
        heave_bound=study.heave_bound,
    )


def runs(study: Study, n: int | None) -> int:
    """The cells of the grid: the product of the level counts (a heave bound skips some)."""
    return math.prod(len(values) for _, values in study.grid)


KIND = DesignKind(
    name="grid",
    design_keys=("kind",),
    analysis_keys=(),
    failed_policies=(),
    random=False,
    parse_design=no_options,
    parse_factors=parse_factors,
    parse_analysis=no_options,
    build=build,
    analyse=grid_summary,
    varied_factors=lambda parts, seed: {name for name, _ in parts.grid},
    runs=runs,
)
