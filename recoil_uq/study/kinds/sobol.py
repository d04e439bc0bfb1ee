"""The ``sobol`` design kind: Saltelli's cross-sampling of a scrambled Sobol' sequence over
uniform ranges (``[factors]``), first, total and second-order indices, their convergence over
the power-of-two prefixes, and the automatic doubling of ``design.stop``."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from recoil_uq.study.analysis.sobol import FAILED, sobol_indices
from recoil_uq.study.checker import Checker
from recoil_uq.study.convergence import sobol_convergence
from recoil_uq.study.designs import Design, sobol_design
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
    if "n" not in table:
        raise check.fail_missing(
            "design.n", "give the number of Sobol' base samples, a power of two (e.g. 1024)"
        )
    n = check.integer(table["n"], "design.n")
    if n < 2 or n & (n - 1):
        raise check.fail(
            "design.n",
            n,
            "the number of Sobol' base samples must be a power of two >= 2 (e.g. 512, 1024, 2048)",
        )
    options: dict[str, Any] = {"n": n}
    options["second_order"] = check.boolean(table.get("second_order", False), "design.second_order")
    if "stop" in table:
        options.update(_stop(check, table["stop"], n))
    return options


def _stop(check: Checker, value: Any, n: int) -> dict[str, Any]:
    """``design.stop`` -> design options ``stop_ci_width`` and ``stop_max_n``."""
    key = "design.stop"
    if not isinstance(value, dict):
        raise check.fail(key, value, "expected a table { ci_width = 0.05, max_n = 65536 }")
    check.check_keys(value, key, ("ci_width", "max_n"))
    for name in ("ci_width", "max_n"):
        if name not in value:
            raise check.fail_missing(
                f"{key}.{name}",
                "give both ci_width (largest full "
                "width of an S1/ST interval) and max_n (largest n)",
            )
    width = check.number(value["ci_width"], f"{key}.ci_width")
    if not 0.0 < width < 2.0:
        raise check.fail(
            f"{key}.ci_width",
            value["ci_width"],
            "the largest accepted full width of an S1/ST interval must lie in (0, 2)",
        )
    max_n = check.integer(value["max_n"], f"{key}.max_n")
    if max_n < n or max_n & (max_n - 1):
        raise check.fail(f"{key}.max_n", max_n, f"must be a power of two >= design.n = {n}")
    return {"stop_ci_width": width, "stop_max_n": max_n}


def parse_analysis(
    check: Checker, table: Mapping[str, Any], tables: StudyTables, design: Mapping[str, Any]
) -> dict[str, Any]:
    second = design["second_order"]
    calc = check.boolean(table.get("calc_second_order", second), "analysis.calc_second_order")
    if calc and not second:
        raise check.fail(
            "analysis.calc_second_order",
            calc,
            "second-order indices need "
            "second-order sampling; set design.second_order = true or drop "
            "this key",
        )
    return {
        "calc_second_order": calc,
        "conf_level": conf_level(check, table),
        "num_resamples": num_resamples(check, table),
        "failed": failed_policy(check, table, "sobol", FAILED.policies),
        "seed": tables.seed,
    }


def build(study: Study, columns: DesignColumns) -> Design:
    options = study.design_options
    return sobol_design(
        study.ranges,
        options["n"] if columns.n is None else columns.n,
        second_order=options["second_order"],
        seed=study.seed,
        base=columns.base,
        units=columns.units,
    )


def runs(study: Study, n: int | None) -> int:
    """Saltelli's n·(G + 2) rows, n·(2G + 2) with second order (G groups); under
    ``design.stop`` at its ``max_n``, the largest stage."""
    options = study.design_options
    if n is None:
        n = options.get("stop_max_n", options["n"])
    groups = len({r.group if r.group is not None else r.name for r in study.ranges})
    return n * ((2 * groups if options["second_order"] else groups) + 2)


KIND = DesignKind(
    name="sobol",
    design_keys=("kind", "n", "second_order", "stop"),
    analysis_keys=("calc_second_order", "conf_level", "num_resamples", "failed"),
    failed_policies=FAILED.policies,
    random=True,
    parse_design=parse_design,
    parse_factors=ranges_of("sobol"),
    parse_analysis=parse_analysis,
    build=build,
    analyse=sobol_indices,
    varied_factors=varied_ranges,
    check_heave=regular_heave_only("sobol"),
    convergence=sobol_convergence,
    resizable=True,
    runs=runs,
)
