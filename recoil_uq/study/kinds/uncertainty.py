"""What the uncertainty kinds (``monte_carlo``, ``latin_hypercube``) share: a distribution per
factor (``[factors]``), ``design.n`` runs drawn by the sampling ``method`` named like the kind,
uncertainty statistics (:func:`~recoil_uq.study.analysis.uncertainty_statistics`) and, when
``[analysis]`` asks, regional sensitivity and delta indices (``OUT/regional.nc``)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from recoil_uq.model.metrics import METRICS as _METRIC_TABLE
from recoil_uq.study.analysis.uncertainty import FAILED, uncertainty_statistics
from recoil_uq.study.checker import Checker
from recoil_uq.study.designs import Design, study_wave_seeds, uncertainty_design
from recoil_uq.study.factor_tables import distributions, factor_table
from recoil_uq.study.kinds.common import conf_level, failed_policy, quantiles, wave_seed_rule
from recoil_uq.study.kinds.record import DesignColumns, DesignKind, DesignParts, StudyTables
from recoil_uq.study.study_file import METRICS, Study

__all__ = ["uncertainty_kind", "REGIONAL_KEYS"]

#: ``[analysis]`` keys of uncertainty designs that ask for regional (RSA) and delta indices.
REGIONAL_KEYS = (
    "rsa",
    "rsa_output",
    "rsa_threshold",
    "rsa_unsafe",
    "rsa_bins",
    "delta",
    "delta_resamples",
)


def _parse_design(check: Checker, table: Mapping[str, Any]) -> dict[str, Any]:
    if "n" not in table:
        raise check.fail_missing("design.n", "give the number of runs (>= 2)")
    return {"n": check.integer(table["n"], "design.n", 2)}


def _parse_regional(
    check: Checker, table: Mapping[str, Any], tables: StudyTables
) -> dict[str, Any]:
    """``rsa*`` and ``delta*`` keys of ``[analysis]``."""
    solver, seed = tables.solver, tables.seed
    options: dict[str, Any] = {
        "rsa": check.boolean(table.get("rsa", False), "analysis.rsa"),
        "delta": check.boolean(table.get("delta", False), "analysis.delta"),
    }
    rsa_keys = [k for k in table if k.startswith("rsa_")]
    if rsa_keys and not options["rsa"]:
        raise check.fail(
            f"analysis.{rsa_keys[0]}",
            table[rsa_keys[0]],
            "set analysis.rsa = true to ask for regional sensitivity",
        )
    if "delta_resamples" in table and not options["delta"]:
        raise check.fail(
            "analysis.delta_resamples",
            table["delta_resamples"],
            "set analysis.delta = true to ask for delta indices",
        )
    if options["rsa"]:
        output = check.string(
            table.get("rsa_output", "min_clearance"), "analysis.rsa_output", METRICS, "metric"
        )
        if "rsa_threshold" in table:
            threshold = check.number(
                table["rsa_threshold"], "analysis.rsa_threshold", _METRIC_TABLE[output].unit
            )
        elif output == "min_clearance":  # unsafe: a collision, as the solver flags it
            threshold = float(solver.get("collision_margin", 0.0))
        else:
            raise check.fail_missing(
                "analysis.rsa_threshold",
                f"give the value of "
                f"{output} [{_METRIC_TABLE[output].unit}] that separates "
                "safe from unsafe runs",
            )
        options.update(
            rsa_output=output,
            rsa_threshold=threshold,
            rsa_unsafe=check.string(
                table.get("rsa_unsafe", "below"),
                "analysis.rsa_unsafe",
                ("below", "above"),
                "side",
            ),
            rsa_bins=check.integer(table.get("rsa_bins", 10), "analysis.rsa_bins", 2),
        )
    if options["delta"]:
        options["delta_resamples"] = check.integer(
            table.get("delta_resamples", 10), "analysis.delta_resamples", 2
        )
    options["seed"] = seed
    return options


def uncertainty_kind(method: str) -> DesignKind:
    """The record of the uncertainty kind whose sampling ``method`` (of
    :func:`~recoil_uq.study.designs.uncertainty_design`) is its name."""

    def parse_factors(check: Checker, tables: StudyTables, design: dict[str, Any]) -> DesignParts:
        factors = factor_table(check, tables.data, tables.fixed, method)
        drawn, bound = distributions(check, factors, tables.fixed)
        return DesignParts(design, distributions=drawn, heave_bound=bound)

    def parse_analysis(
        check: Checker, table: Mapping[str, Any], tables: StudyTables, design: Mapping[str, Any]
    ) -> dict[str, Any]:
        return {
            "quantiles": quantiles(check, table),
            "conf_level": conf_level(check, table),
            "failed": failed_policy(check, table, method, FAILED.policies),
            "collision_margin": float(tables.solver.get("collision_margin", 0.0)),
        }

    def build(study: Study, columns: DesignColumns) -> Design:
        options = study.design_options
        dists = dict(study.distributions)
        base = dict(columns.base)
        if (
            study.heave == "irregular"
            and "wave_seed" not in dists
            and "wave_seed" not in dict(study.fixed)
        ):
            base["wave_seed"] = study_wave_seeds(study.seed, options["n"])
        return uncertainty_design(
            {name: dists[name] for name in columns.names if name in dists},
            options["n"],
            method=method,
            seed=study.seed,
            base=base,
            units=columns.units,
            heave_bound=study.heave_bound,
        )

    return DesignKind(
        name=method,
        design_keys=("kind", "n"),
        analysis_keys=("quantiles", "conf_level", "failed", *REGIONAL_KEYS),
        failed_policies=FAILED.policies,
        random=True,
        parse_design=_parse_design,
        parse_factors=parse_factors,
        parse_analysis=parse_analysis,
        build=build,
        analyse=uncertainty_statistics,
        varied_factors=lambda parts, seed: {name for name, _ in parts.distributions},
        check_heave=wave_seed_rule,
        parse_regional=_parse_regional,
        runs=lambda study, n: int(study.design_options["n"]),
    )
