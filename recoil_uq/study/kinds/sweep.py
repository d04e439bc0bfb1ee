"""The ``sweep`` design kind: one-at-a-time sweeps (``[[sweeps]]``), each run labelled by its
sweep (:func:`~recoil_uq.study.analysis.sweep_summary`)."""

from __future__ import annotations

from typing import Any

from recoil_uq.study.analysis.tables import sweep_summary
from recoil_uq.study.checker import Checker
from recoil_uq.study.designs import Design, sweep_design
from recoil_uq.study.factor_tables import sweeps
from recoil_uq.study.kinds.record import (
    DesignColumns,
    DesignKind,
    DesignParts,
    StudyTables,
    no_options,
)
from recoil_uq.study.study_file import DNV_PEAK_ENHANCEMENT, Study

__all__ = ["KIND"]


def parse_factors(check: Checker, tables: StudyTables, design: dict[str, Any]) -> DesignParts:
    if tables.fixed.get("peak_enhancement") == DNV_PEAK_ENHANCEMENT:
        raise check.fail(
            "fixed.peak_enhancement",
            DNV_PEAK_ENHANCEMENT,
            "the DNV rule needs "
            "a sea_state_grid, monte_carlo or latin_hypercube design; give a "
            "number for a sweep",
        )
    if "factors" in tables.data:
        raise check.fail(
            "factors",
            tables.data["factors"],
            "a sweep design takes [[sweeps]] tables, not [factors]",
        )
    return DesignParts(design, sweeps=sweeps(check, tables.data.get("sweeps"), tables.fixed))


def build(study: Study, columns: DesignColumns) -> Design:
    return sweep_design(study.sweeps, columns.base, units=columns.units)


def runs(study: Study, n: int | None) -> int:
    """One run per swept value (a heave bound skips some)."""
    return sum(len(sweep.values) for sweep in study.sweeps)


KIND = DesignKind(
    name="sweep",
    design_keys=("kind",),
    analysis_keys=(),
    failed_policies=(),
    random=False,
    parse_design=no_options,
    parse_factors=parse_factors,
    parse_analysis=no_options,
    build=build,
    analyse=sweep_summary,
    varied_factors=lambda parts, seed: {s.factor for s in parts.sweeps},
    runs=runs,
)
