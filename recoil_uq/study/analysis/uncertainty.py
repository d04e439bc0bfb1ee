"""Uncertainty statistics of Monte Carlo and Latin hypercube designs: moments, quantiles,
P(collision) and P(unsafe) with their Wilson score intervals.

References
----------
.. [3] E. B. Wilson, "Probable inference, the law of succession, and statistical inference",
   J. Am. Stat. Assoc. 22 (1927) 209-212, doi:10.1080/01621459.1927.10502953
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import xarray as xr
from scipy.stats import binomtest, norm

from recoil_uq.model.metrics import CHECKS
from recoil_uq.study.analysis.common import (
    DEFAULT_QUANTILES,
    SAFE_VARIABLE,
    AnalysisError,
    FailedPolicy,
    apply_failed_policy,
    check_kind,
    check_policy,
    check_results,
    failed_runs,
    index_list,
    labelled_variable,
    note_dropped,
    output_coords,
    output_unit,
    select_outputs,
    unsafe_runs,
)
from recoil_uq.study.designs import UNCERTAINTY_KINDS, Design

__all__ = [
    "uncertainty_statistics",
    "acceptance_probabilities",
    "wilson_interval",
    "wilson_score_interval",
    "FAILED",
]

#: Failed runs of uncertainty statistics: refuse them (default), or drop them.
FAILED = FailedPolicy(
    "uncertainty",
    ("refuse", "drop"),
    "statistics of the successful runs only, conditional on success",
)


def wilson_interval(successes: int, trials: int, conf_level: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion [3]_, from
    ``scipy.stats.binomtest(k, n).proportion_ci(method="wilson")``.

    With z the two-sided normal quantile, p = k/n:
    centre = (p + z^2/(2n)) / (1 + z^2/n), half-width = z sqrt(p(1-p)/n + z^2/(4n^2)) /
    (1 + z^2/n). Unlike the normal (Wald) interval it stays inside [0, 1] and is not empty
    at k = 0 or k = n, which matters for rare collisions.
    """
    if trials < 1 or not 0 <= successes <= trials:
        raise AnalysisError(
            f"need 0 <= successes <= trials and trials >= 1, got {successes}/{trials}"
        )
    if not 0.0 < conf_level < 1.0:
        raise AnalysisError(f"conf_level = {conf_level!r} must lie in (0, 1)")
    interval = binomtest(int(successes), int(trials)).proportion_ci(
        confidence_level=conf_level, method="wilson"
    )
    return float(interval.low), float(interval.high)


def wilson_score_interval(proportion, trials, conf_level: float = 0.95):
    """Wilson score interval of Eq. (7.1) of seastate-spec for arrays of ``p̂`` and ``n``.

    ``p̂`` need not be k/n with an integer k: several disconnect instants per seed give
    ``p̂ = k/(n·m)`` with n the number of seeds (seastate-spec §7.1), which
    :func:`wilson_interval` cannot take. At p̂ = 0 (1) the lower (upper) end is 0 (1)
    exactly; for integer k it equals :func:`wilson_interval` (tests/study/test_sea_state_grid.py).
    """
    p, n = np.asarray(proportion, dtype=float), np.asarray(trials, dtype=float)
    z = norm.ppf(0.5 + conf_level / 2.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        denominator = 1.0 + z * z / n
        centre = (p + z * z / (2.0 * n)) / denominator
        half = z * np.sqrt(p * (1.0 - p) / n + z * z / (4.0 * n * n)) / denominator
    low = np.where(p == 0.0, 0.0, np.maximum(0.0, centre - half))
    high = np.where(p == 1.0, 1.0, np.minimum(1.0, centre + half))
    return low, high


def uncertainty_statistics(
    design: Design,
    results: xr.Dataset,
    outputs: Sequence[str] | None = None,
    *,
    quantiles: Sequence[float] = DEFAULT_QUANTILES,
    conf_level: float = 0.95,
    failed: str = "refuse",
    collision_margin: float = 0.0,
) -> xr.Dataset:
    """Mean, standard deviation, quantiles and P(collision) of the outputs.

    ``mean_conf`` is the half-width of the normal-approximation ``conf_level`` interval of
    the mean, z s / sqrt(n) (exact for i.i.d. Monte Carlo as n grows; conservative for a
    Latin hypercube, whose mean has no larger variance). ``quantiles`` uses linear
    interpolation of the empirical distribution. P(collision) = k / n with
    k = #(min_clearance < ``collision_margin``) and its Wilson score interval
    (:func:`wilson_interval`). Results of the force balance (with ``safe``) also get
    P(unsafe) and P(fail) per check, :func:`acceptance_probabilities`.

    Parameters
    ----------
    failed : {"refuse", "drop"}
        ``"drop"`` computes every statistic from the successful runs only: the distribution
        *conditional on success*, recorded in the attributes.
    collision_margin : float
        Clearance below which a run counts as a collision [m].
    """
    check_kind(design, "uncertainty_statistics", *UNCERTAINTY_KINDS)
    check_results(design, results)
    outputs = select_outputs(results, outputs)
    check_policy(failed, FAILED.policies)
    q = np.asarray(quantiles, dtype=float)
    if q.ndim != 1 or q.size == 0 or np.any((q < 0) | (q > 1)):
        raise AnalysisError(f"quantiles = {list(quantiles)!r} must be probabilities in [0, 1]")
    has_clearance = "min_clearance" in results.data_vars
    checked = list(outputs) + (
        ["min_clearance"] if has_clearance and "min_clearance" not in outputs else []
    )
    bad = failed_runs(results, checked)
    notes = []
    described = apply_failed_policy(FAILED, failed, results, bad)
    if described:
        note_dropped(
            FAILED,
            f"{described}; statistics use the {int((~bad).sum())} successful runs "
            "(conditional on success)",
            notes,
        )
    ok = ~bad
    n = int(ok.sum())
    if n < 2:
        raise AnalysisError(f"need at least 2 successful runs, got {n}")
    values = np.column_stack(
        [np.asarray(results[name].values, dtype=float)[ok] for name in outputs]
    )
    z = norm.ppf(0.5 + conf_level / 2.0)
    std = values.std(axis=0, ddof=1)
    unit = output_unit(results, outputs)
    level = f"{conf_level:.0%}"
    data = {
        "mean": labelled_variable(("output",), values.mean(axis=0), unit, "mean"),
        "mean_conf": labelled_variable(
            ("output",),
            z * std / np.sqrt(n),
            unit,
            f"half-width of the {level} confidence interval of the mean",
        ),
        "std": labelled_variable(("output",), std, unit, "standard deviation (ddof = 1)"),
        "minimum": labelled_variable(("output",), values.min(axis=0), unit, "smallest value"),
        "maximum": labelled_variable(("output",), values.max(axis=0), unit, "largest value"),
        "quantiles": labelled_variable(
            ("quantile", "output"),
            np.quantile(values, q, axis=0),
            unit,
            "empirical quantiles (linear interpolation)",
        ),
    }
    coords = {
        "quantile": ("quantile", q, {"units": "1", "long_name": "probability level"}),
        **output_coords(results, outputs),
    }
    attrs = {
        "kind": design.kind,
        "n_runs": len(design),
        "n_used": n,
        "n_failed": int(bad.sum()),
        "failed_samples": index_list(bad),
        "failed_policy": failed,
        "conf_level": float(conf_level),
        "notes": "; ".join(notes),
    }
    if has_clearance:
        clearance = np.asarray(results["min_clearance"].values, dtype=float)[ok]
        k = int(np.sum(clearance < collision_margin))
        low, high = wilson_interval(k, n, conf_level)
        what = f"P(min_clearance < {collision_margin:g} m)"
        data["collision_probability"] = labelled_variable(
            (), k / n, "1", f"probability of collision {what}"
        )
        data["collision_probability_low"] = labelled_variable(
            (), low, "1", f"lower end of the {level} Wilson score interval of P(collision)"
        )
        data["collision_probability_high"] = labelled_variable(
            (), high, "1", f"upper end of the {level} Wilson score interval of P(collision)"
        )
        data["n_collisions"] = labelled_variable((), k, "1", f"number of runs with {what}")
        if "collision" in results.data_vars and results["collision"].dims == ("sample",):
            flagged = int(np.sum(np.asarray(results["collision"].values, dtype=bool)[ok]))
            if flagged != k:  # the solver ran with another margin than the one given here
                notes.append(
                    f"the results' collision flag counts {flagged} collisions, "
                    f"min_clearance < {collision_margin:g} m counts {k}"
                )
                attrs["notes"] = "; ".join(notes)
        attrs["collision_margin"] = float(collision_margin)
        attrs["collision_interval"] = "Wilson score"
    if SAFE_VARIABLE in results.data_vars:
        check_data, check_coords = acceptance_probabilities(results, ok, conf_level)
        data.update(check_data)
        coords.update(check_coords)
        attrs["unsafe_criterion"] = "not safe (an acceptance check fails)"
        attrs["unsafe_interval"] = "Wilson score"
    return xr.Dataset(data, coords=coords, attrs=attrs)


def acceptance_probabilities(
    results: xr.Dataset, used: np.ndarray, conf_level: float = 0.95
) -> tuple[dict[str, xr.Variable], dict[str, Any]]:
    """P(unsafe) and P(fail) per acceptance check of force-balance results
    (model-spec-engineering E8), each with its Wilson score interval (:func:`wilson_interval`).

    Over the ``used`` runs (boolean mask over ``sample``): ``n_unsafe``,
    ``unsafe_probability`` = #(not ``safe``)/n (:func:`unsafe_runs`) with
    ``unsafe_probability_low/high``; on dim ``check`` (the checks of
    :data:`~recoil_uq.model.metrics.CHECKS` whose ``pass_<k>`` the results hold, in table
    order) ``n_fail``, ``fail_probability`` = #(not ``pass_<k>``)/n with
    ``fail_probability_low/high``. Returns the variables and the ``check`` coordinate.
    """
    used = np.asarray(used, dtype=bool)
    n = int(used.sum())
    level = f"{conf_level:.0%}"
    unsafe, criterion = unsafe_runs(results)
    k = int(unsafe[used].sum())
    low, high = wilson_interval(k, n, conf_level)
    data = {
        "n_unsafe": labelled_variable((), k, "1", f"number of unsafe runs ({criterion})"),
        "unsafe_probability": labelled_variable((), k / n, "1", f"P(unsafe) = P({criterion})"),
        "unsafe_probability_low": labelled_variable(
            (), low, "1", f"lower end of the {level} Wilson score interval of P(unsafe)"
        ),
        "unsafe_probability_high": labelled_variable(
            (), high, "1", f"upper end of the {level} Wilson score interval of P(unsafe)"
        ),
    }
    checks = [c for c in CHECKS if f"pass_{c}" in results.data_vars]
    fails = [
        int((~np.asarray(results[f"pass_{c}"].values, dtype=bool))[used].sum()) for c in checks
    ]
    intervals = np.array([wilson_interval(f, n, conf_level) for f in fails]).reshape(-1, 2)
    data.update(
        {
            "n_fail": labelled_variable(("check",), fails, "1", "number of runs failing the check"),
            "fail_probability": labelled_variable(
                ("check",),
                np.asarray(fails, dtype=float) / n,
                "1",
                "P(fail) of the acceptance check",
            ),
            "fail_probability_low": labelled_variable(
                ("check",),
                intervals[:, 0],
                "1",
                f"lower end of the {level} Wilson score interval of P(fail)",
            ),
            "fail_probability_high": labelled_variable(
                ("check",),
                intervals[:, 1],
                "1",
                f"upper end of the {level} Wilson score interval of P(fail)",
            ),
        }
    )
    coords = {"check": ("check", checks, {"long_name": "acceptance check (E8)"})}
    return data, coords
