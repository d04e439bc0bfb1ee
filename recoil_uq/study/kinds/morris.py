"""The ``morris`` design kind: elementary-effect trajectories over uniform ranges
(``[factors]``) and their ``mu``, ``mu_star`` and ``sigma``."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from recoil_uq.study.analysis.morris import FAILED, morris_indices
from recoil_uq.study.checker import Checker
from recoil_uq.study.designs import Design, morris_design
from recoil_uq.study.kinds.common import (
    conf_level,
    failed_policy,
    num_resamples,
    ranges_of,
    regular_heave_only,
    varied_ranges,
)
from recoil_uq.study.kinds.record import DesignColumns, DesignKind, StudyTables
from recoil_uq.study.study_file import Study

__all__ = ["KIND"]


def parse_design(check: Checker, table: Mapping[str, Any]) -> dict[str, Any]:
    if "trajectories" not in table:
        raise check.fail_missing("design.trajectories", "give the number of trajectories (>= 2)")
    trajectories = check.integer(table["trajectories"], "design.trajectories", 2)
    levels = check.integer(table.get("levels", 4), "design.levels")
    if levels < 2 or levels % 2:
        raise check.fail("design.levels", levels, "must be an even integer >= 2")
    options: dict[str, Any] = {"trajectories": trajectories, "levels": levels}
    if "optimal_trajectories" in table:
        r = check.integer(table["optimal_trajectories"], "design.optimal_trajectories")
        if not 2 <= r < trajectories:
            raise check.fail(
                "design.optimal_trajectories",
                r,
                f"must lie in [2, design.trajectories - 1 = {trajectories - 1}]",
            )
        options["optimal_trajectories"] = r
    return options


def parse_analysis(
    check: Checker, table: Mapping[str, Any], tables: StudyTables, design: Mapping[str, Any]
) -> dict[str, Any]:
    return {
        "conf_level": conf_level(check, table),
        "num_resamples": num_resamples(check, table),
        "failed": failed_policy(check, table, "morris", FAILED.policies),
        "seed": tables.seed,
    }


def build(study: Study, columns: DesignColumns) -> Design:
    options = study.design_options
    return morris_design(
        study.ranges,
        options["trajectories"],
        levels=options["levels"],
        optimal_trajectories=options.get("optimal_trajectories"),
        seed=study.seed,
        base=columns.base,
        units=columns.units,
    )


def runs(study: Study, n: int | None) -> int:
    """G + 1 runs per trajectory (G groups), of every candidate trajectory (the candidates
    are built before the optimal ones are chosen)."""
    groups = len({r.group if r.group is not None else r.name for r in study.ranges})
    return study.design_options["trajectories"] * (groups + 1)


KIND = DesignKind(
    name="morris",
    design_keys=("kind", "trajectories", "levels", "optimal_trajectories"),
    analysis_keys=("conf_level", "num_resamples", "failed"),
    failed_policies=FAILED.policies,
    random=True,
    parse_design=parse_design,
    parse_factors=ranges_of("morris"),
    parse_analysis=parse_analysis,
    build=build,
    analyse=morris_indices,
    varied_factors=varied_ranges,
    check_heave=regular_heave_only("morris"),
    runs=runs,
)
