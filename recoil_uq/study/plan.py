"""From a validated study to its design: the one place that joins study files and designs.

``study_file`` parses and validates; ``designs`` builds sample tables from explicit
arguments; :func:`build_design` reads the one and calls the other.
"""

from __future__ import annotations

from typing import Sequence

from recoil_uq.model.factors import FACTOR_NAMES, FACTORS, base_values
from recoil_uq.study.designs import (UNCERTAINTY_KINDS, KINDS, Design, FactorRange, grid_design,
                                     morris_design, sobol_design, sweep_design,
                                     uncertainty_design)
from recoil_uq.study.settings import interval_trials, settings_design, uncertainty_grid
from recoil_uq.study.study_file import Study

__all__ = ["build_design"]


def build_design(study: Study, n: "int | None" = None) -> Design:
    """The design of a validated study: all seven factors as columns, SI, fixed order.

    Factors the study does not vary are at :func:`recoil_uq.factors.base_values` (phase 0)
    or at the study's ``[fixed]`` values. Random designs use ``study.seed``. ``n`` replaces
    ``design.n`` of a Sobol' study (a later stage of ``design.stop``: the same sequence,
    longer).
    """
    if n is not None and study.kind != "sobol":
        raise ValueError(f"n = {n!r}: only a sobol design can be built at another n")
    base = base_values()
    base.update(dict(study.fixed))
    base = {name: base[name] for name in FACTOR_NAMES}
    units = {name: FACTORS[name].unit for name in FACTOR_NAMES}
    options = study.design_options
    if study.kind == "sweep":
        return sweep_design(study.sweeps, base, units=units)
    if study.kind == "settings":
        return settings_design(dict(options["conditions"]), dict(options["settings"]),
                               uncertainty_grid(options, study.seed), base=base, units=units,
                               interval_trials=interval_trials(options))
    if study.kind == "grid":
        grid = dict(study.grid)
        return grid_design({name: grid[name] for name in FACTOR_NAMES if name in grid}, base,
                           units=units)
    if study.kind == "sobol":
        return sobol_design(_ordered(study.ranges), options["n"] if n is None else n,
                            second_order=options["second_order"], seed=study.seed, base=base,
                            units=units)
    if study.kind == "morris":
        return morris_design(_ordered(study.ranges), options["trajectories"],
                             levels=options["levels"],
                             optimal_trajectories=options.get("optimal_trajectories"),
                             seed=study.seed, base=base, units=units)
    if study.kind in UNCERTAINTY_KINDS:
        dists = dict(study.distributions)
        return uncertainty_design({name: dists[name] for name in FACTOR_NAMES if name in dists},
                                  options["n"], method=study.kind, seed=study.seed, base=base,
                                  units=units)
    raise ValueError(f"unknown design kind {study.kind!r}; allowed: {', '.join(KINDS)}")


def _ordered(ranges: Sequence[FactorRange]) -> list[FactorRange]:
    """Ranges in FACTOR_NAMES order, so that reordering a study file keeps the design."""
    by_name = {r.name: r for r in ranges}
    return [by_name[name] for name in FACTOR_NAMES if name in by_name]
