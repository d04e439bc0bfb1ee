"""The recoil-settings study (``[design] kind = "settings"``): which tension and anti-recoil
settings pass every acceptance check, per condition, with their margins (issue 12).

A settings study runs the full product

    conditions (known, uncontrollable: depth, mud, heave or sea state)
  × settings   (controllable: tension ratio, ARS orifice, delay, ramp)
  × uncertainty (what every setting must survive: heave phases, or seeds × instants)

and :func:`settings_analysis` turns the runs into ``OUT/settings.nc``: per condition and
setting P(unsafe) with its Wilson interval, P(fail) and the worst margin of every acceptance
check (model-spec-engineering E8), and per condition the feasible settings and the recommended
one (:func:`recommend`).

Normalised margin (what "the largest smallest margin" compares): a run's margin of check k
divided by its scale ``s_k`` — the check's ``|limit|`` when it is not 0; for a limit of 0
(the tension checks: 0 N) the largest ``|limit|`` of the run's other checks in the same unit
(for the forces: the dynamic tension limit); 1 in the check's unit if there is none. The
study may set ``s_k`` itself (``[analysis] margin_scale``). A normalised margin of 0.2 means
"20 % of the limit left".

Rows are in C order over (conditions..., settings..., uncertainty...): condition index
outermost, then setting, then trial, each grid in C order (the last factor fastest).
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr

from recoil_uq.model.factors import FACTORS
from recoil_uq.study.analysis.common import (
    AnalysisError,
    FailedPolicy,
    acceptance_runs,
    check_kind,
    check_policy,
    labelled_variable,
    margin_scales,
)
from recoil_uq.study.analysis.uncertainty import wilson_score_interval
from recoil_uq.study.designs import Design, study_wave_seeds

__all__ = [
    "SETTINGS_KIND",
    "CRITERIA",
    "FAILED_POLICIES",
    "UNCERTAINTY_FACTORS",
    "DEFAULT_PHASES",
    "settings_design",
    "settings_analysis",
    "recommend",
    "factor_names_of",
    "uncertainty_grid",
    "interval_trials",
    "SETTINGS_FILE",
]

SETTINGS_KIND = "settings"
#: The analysis file of a settings study (beside results.nc).
SETTINGS_FILE = "settings.nc"
#: Feasibility criteria: every run passes every check, or the Wilson upper bound of
#: P(unsafe) lies below ``unsafe_probability_limit``.
CRITERIA = ("all_pass", "probability")
#: Failed runs (status not ok): refuse the analysis, or count them as unsafe and failing
#: every check (conservative).
FAILED = FailedPolicy(
    "settings", ("refuse", "unsafe"), "count them as unsafe and failing every check"
)
FAILED_POLICIES = FAILED.policies
#: The factors the uncertainty sets per run; they may be neither a condition nor a setting.
UNCERTAINTY_FACTORS = ("phase_deg", "wave_seed", "disconnect_time")
#: Heave phases of a regular-heave study when ``[design.uncertainty]`` gives none.
DEFAULT_PHASES = 12
DEFAULT_SETTING_UNSAFE_LIMIT = 0.05


def interval_trials(design: Mapping[str, Any]) -> int:
    """Independent trials behind each setting's P(unsafe): the phases, or the wave seeds
    (instants of one seed are correlated, seastate-spec §7.1)."""
    if design.get("heave", "regular") == "irregular":
        return int(design["realisations"])
    return len(design["phase_deg"])


# --------------------------------------------------------------------------------------------
# design


def uncertainty_grid(options: Mapping[str, Any], seed: int | None) -> dict[str, np.ndarray]:
    """The uncertainty every setting must survive, as a grid of factor values.

    Regular heave: the heave phases [deg]. Sea states: ``wave_seed = seed·2²⁰ + i`` (the same
    seeds for every condition and setting: common random numbers, so settings are compared
    on the same waves) × ``disconnect_time = j·instant_spacing`` [s] (seastate-spec §7.1).
    """
    if options.get("heave", "regular") != "irregular":
        return {"phase_deg": np.asarray(options["phase_deg"], dtype=float)}
    return {
        "wave_seed": study_wave_seeds(seed, int(options["realisations"])),
        "disconnect_time": np.arange(int(options["disconnect_instants"]))
        * float(options["instant_spacing"]),
    }


def settings_design(
    conditions: Mapping[str, Sequence[float]],
    settings: Mapping[str, Sequence[float]],
    uncertainty: Mapping[str, Sequence[float]],
    *,
    base: Mapping[str, float] | None = None,
    units: Mapping[str, str] | None = None,
    interval_trials: int | None = None,
) -> Design:
    """The full product conditions × settings × uncertainty, each a grid (C order).

    Parameters
    ----------
    conditions, settings, uncertainty : mapping
        Factor name -> its distinct values [unit of the factor]; the three sets of names are
        disjoint. ``conditions`` may be empty (one condition: the base).
    base : mapping, optional
        Values of the other columns.
    interval_trials : int, optional
        Independent trials per setting for the Wilson interval (default: every run of the
        uncertainty grid).

    ``labels`` has ``condition``, ``setting`` and ``trial`` (indices into the three grids);
    ``settings`` the three grids, their shapes and ``interval_trials``.
    """
    grids = {}
    for part, values in (
        ("conditions", conditions),
        ("settings", settings),
        ("uncertainty", uncertainty),
    ):
        grid = {}
        for name, v in values.items():
            array = np.asarray(v, dtype=float).ravel()
            if array.size == 0 or np.unique(array).size != array.size:
                raise ValueError(
                    f"{part} factor {name!r}: give distinct values, got {array.tolist()}"
                )
            grid[name] = array
        grids[part] = grid
    names = [n for g in grids.values() for n in g]
    if len(set(names)) != len(names):
        raise ValueError(
            f"conditions, settings and uncertainty must name different factors, got {names}"
        )
    if not grids["settings"] or not grids["uncertainty"]:
        raise ValueError("give at least one setting factor and one uncertainty factor")
    cells = {part: _cells(g) for part, g in grids.items()}
    n_c, n_s, n_t = (len(cells[p]) for p in ("conditions", "settings", "uncertainty"))
    c, s, t = (
        i.ravel()
        for i in np.meshgrid(np.arange(n_c), np.arange(n_s), np.arange(n_t), indexing="ij")
    )
    varied = {}
    for part, index in (("conditions", c), ("settings", s), ("uncertainty", t)):
        for j, name in enumerate(grids[part]):
            varied[name] = cells[part][index, j]
    n = c.size
    base = dict(base or {})
    columns = {name: varied.get(name, value) for name, value in base.items()}
    columns.update({name: v for name, v in varied.items() if name not in base})
    samples = pd.DataFrame(
        {
            name: np.broadcast_to(np.asarray(v, dtype=float), (n,)).copy()
            for name, v in columns.items()
        }
    )
    samples.index = pd.RangeIndex(n, name="sample")
    labels = pd.DataFrame({"condition": c, "setting": s, "trial": t})
    labels.index = pd.RangeIndex(n, name="sample")
    settings_info = {part: {name: a.tolist() for name, a in g.items()} for part, g in grids.items()}
    settings_info.update(
        shape={part: [a.size for a in g.values()] for part, g in grids.items()},
        interval_trials=int(n_t if interval_trials is None else interval_trials),
    )
    units = dict(units or {})
    return Design(
        SETTINGS_KIND,
        samples,
        tuple(names),
        None,
        labels,
        settings_info,
        {col: units.get(col, "") for col in samples.columns},
    )


# --------------------------------------------------------------------------------------------
# analysis


def factor_names_of(ds: xr.Dataset, part: str) -> list[str]:
    """The factors of ``part`` ("condition", "setting" or "uncertainty") of a settings.nc,
    as :func:`settings_analysis` records them in ``<part>_factors``."""
    return [n.strip() for n in str(ds.attrs.get(f"{part}_factors", "")).split(",") if n.strip()]


def settings_analysis(
    design: Design,
    results: xr.Dataset,
    outputs: Sequence[str] | None = None,
    *,
    criterion: str = "all_pass",
    unsafe_probability_limit: float = DEFAULT_SETTING_UNSAFE_LIMIT,
    conf_level: float = 0.95,
    failed: str = "refuse",
    margin_scale: Any = (),
) -> xr.Dataset:
    """Per condition and setting: P(unsafe), P(fail) and worst margin of each check; per
    condition the feasible settings and the recommendation (what ``OUT/settings.nc`` holds).

    Parameters
    ----------
    design : Design
        A :func:`settings_design`.
    results : xarray.Dataset
        The runs, with ``margin_<k>``, ``pass_<k>``, ``limit_<k>`` per acceptance check k
        (model-spec-engineering E8) and optionally ``safe`` and ``status``.
    outputs
        Not used (the checks are the outputs); accepted for :func:`~recoil_uq.study.analysis.
        analyze`.
    criterion : {"all_pass", "probability"}
        A setting is feasible when none of its runs is unsafe, or when the upper end of the
        Wilson interval of P(unsafe) is below ``unsafe_probability_limit``.
    conf_level : float
        Of the Wilson intervals.
    failed : {"refuse", "unsafe"}
        A failed run (status not ok) raises, or counts as unsafe and failing every check.
    margin_scale : mapping or pairs
        Normalisation scale per check [unit of its margin], replacing the default rule.

    Returns
    -------
    xarray.Dataset
        Dims ``condition``, ``setting``, ``check``; the condition factors as coordinates along
        ``condition``, the setting factors along ``setting``; the variables are described by
        their ``long_name`` (``docs/studies.md`` lists them).
    """
    check_kind(design, "settings_analysis", SETTINGS_KIND)
    if criterion not in CRITERIA:
        raise AnalysisError(f"criterion = {criterion!r}; allowed: {', '.join(CRITERIA)}")
    check_policy(failed, FAILED.policies)
    if results.sizes.get("sample") != len(design):
        raise AnalysisError(
            f"results have {results.sizes.get('sample')} samples but the "
            f"settings design has {len(design)} runs"
        )
    checks, bad = acceptance_runs(
        FAILED, failed, results, "counted as unsafe and failing every check"
    )
    margins = np.column_stack(
        [np.asarray(results[f"margin_{k}"].values, dtype=float) for k in checks]
    )
    fails = (
        np.column_stack([~np.asarray(results[f"pass_{k}"].values, dtype=bool) for k in checks])
        | bad[:, None]
    )
    unsafe = (
        ~np.asarray(results["safe"].values, dtype=bool) if "safe" in results else fails.any(axis=1)
    ) | bad
    margins = np.where(np.isnan(margins), np.where(fails, -np.inf, np.inf), margins)
    scales, scale_words = margin_scales(results, checks, dict(margin_scale))
    normalised = np.where(bad[:, None], -np.inf, margins / scales)
    margins = np.where(bad[:, None], -np.inf, margins)

    info = design.settings
    n_c, n_s = (int(np.prod(info["shape"][p])) for p in ("conditions", "settings"))
    n_t = int(np.prod(info["shape"]["uncertainty"]))
    # rows are in C order over (condition, setting, trial): settings_design
    cube = lambda a: a.reshape((n_c, n_s, n_t) + a.shape[1:])  # noqa: E731
    fails_c, unsafe_c = cube(fails), cube(unsafe)
    worst = cube(margins).min(axis=2)  # (c, s, k)
    worst_normalised = cube(normalised).min(axis=2)
    n_fail = fails_c.sum(axis=2)
    n_unsafe = unsafe_c.sum(axis=2)
    trials = int(info["interval_trials"])
    share = n_t // trials  # runs per independent trial

    def interval(k: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        # the unsafe trials: a trial is unsafe when any of its runs is (conservative)
        return wilson_score_interval(np.ceil(k / share) / trials, trials, conf_level)

    low, high = interval(n_unsafe)
    fail_high = interval(n_fail)[1]
    if criterion == "all_pass":
        feasible, check_ok = n_unsafe == 0, n_fail == 0
    else:
        feasible = high < unsafe_probability_limit
        check_ok = fail_high < unsafe_probability_limit
    smallest = worst_normalised.min(axis=2)
    limiting = np.asarray(checks, dtype=object)[np.argmin(worst_normalised, axis=2)]
    first = _first_failing(fails_c, cube(bad), checks)
    rec = recommend(feasible, worst_normalised)
    blocking, blocked = _blocking(check_ok, feasible, checks)

    coords = _coords(design, results, checks)
    coords["check_scale"] = (
        "check",
        scale_words,
        {"long_name": "what the margin of the check is divided by (normalised margin)"},
    )
    dims_cs, dims_csk = ("condition", "setting"), ("condition", "setting", "check")
    level = f"{conf_level:.0%}"
    none = rec < 0
    pick = np.where(none, 0, rec)
    data = {
        "n_runs": labelled_variable(
            dims_cs, np.full((n_c, n_s), n_t), "1", "runs per condition and setting"
        ),
        "n_unsafe": labelled_variable(dims_cs, n_unsafe, "1", "runs failing at least one check"),
        "unsafe_probability": labelled_variable(
            dims_cs, n_unsafe / n_t, "1", "P(unsafe): share of the runs failing at least one check"
        ),
        "unsafe_probability_low": labelled_variable(
            dims_cs, low, "1", f"lower end of the {level} Wilson interval of P(unsafe)"
        ),
        "unsafe_probability_high": labelled_variable(
            dims_cs, high, "1", f"upper end of the {level} Wilson interval of P(unsafe)"
        ),
        "n_fail": labelled_variable(dims_csk, n_fail, "1", "runs failing the check"),
        "fail_probability": labelled_variable(dims_csk, n_fail / n_t, "1", "P(fail) of the check"),
        "fail_probability_high": labelled_variable(
            dims_csk, fail_high, "1", f"upper end of the {level} Wilson interval of P(fail)"
        ),
        "worst_margin": labelled_variable(
            dims_csk,
            worst,
            "see check_units",
            "smallest margin of the check over the uncertainty (>= 0 passes)",
        ),
        "worst_normalised_margin": labelled_variable(
            dims_csk,
            worst_normalised,
            "1",
            "smallest margin of the check over the uncertainty / its scale",
        ),
        "smallest_normalised_margin": labelled_variable(
            dims_cs, smallest, "1", "smallest normalised margin over the checks"
        ),
        "limiting_check": labelled_variable(
            dims_cs, limiting, "", "check with the smallest normalised margin"
        ),
        "first_failing_check": labelled_variable(
            dims_cs,
            first,
            "",
            "check that most often fails first "
            "(table order) in the unsafe runs; '' when none is unsafe",
        ),
        "check_feasible": labelled_variable(
            dims_csk, check_ok, "1", f"the check alone meets the criterion ({criterion})"
        ),
        "feasible": labelled_variable(
            dims_cs, feasible, "1", f"the setting meets the criterion ({criterion})"
        ),
        "n_feasible": labelled_variable(
            ("condition",), feasible.sum(axis=1), "1", "feasible settings"
        ),
        "recommended_setting": labelled_variable(
            ("condition",),
            rec,
            "1",
            "index of the recommended setting "
            "(largest smallest normalised margin among the feasible "
            "ones); -1: none feasible",
        ),
        "recommended_limiting_check": labelled_variable(
            ("condition",),
            np.where(none, "", limiting[np.arange(n_c), pick]).astype(object),
            "",
            "check with the smallest normalised margin at the recommended setting",
        ),
        "recommended_worst_margin": labelled_variable(
            ("condition", "check"),
            np.where(none[:, None], np.nan, worst[np.arange(n_c), pick]),
            "see check_units",
            "worst margin of each check at the recommended setting",
        ),
        "recommended_normalised_margin": labelled_variable(
            ("condition",),
            np.where(none, np.nan, smallest[np.arange(n_c), pick]),
            "1",
            "smallest normalised margin of the recommended setting",
        ),
        "blocking_check": labelled_variable(
            ("condition",),
            blocking,
            "",
            "when none is feasible: the check "
            "that alone rules out the most settings ('combined': no single "
            "check rules any out); '' otherwise",
        ),
        "blocked_settings": labelled_variable(
            ("condition",), blocked, "1", "settings that the blocking check alone rules out"
        ),
    }
    for name in info["settings"]:
        values = np.asarray(coords[name][1], dtype=float)
        data[f"recommended_{name}"] = labelled_variable(
            ("condition",),
            np.where(none, np.nan, values[pick]),
            design.units.get(name, ""),
            f"recommended {_long_name(name)}",
        )
    attrs = {
        "kind": SETTINGS_KIND,
        "criteria": str(results.attrs.get("criteria", "")),
        "criterion": criterion,
        "unsafe_probability_limit": float(unsafe_probability_limit)
        if criterion == "probability"
        else float("nan"),
        "conf_level": float(conf_level),
        "failed_policy": failed,
        "n_failed": int(bad.sum()),
        "n_runs": len(design),
        "runs_per_setting": n_t,
        "interval_trials": trials,
        "condition_factors": ", ".join(info["conditions"]),
        "setting_factors": ", ".join(info["settings"]),
        "uncertainty_factors": ", ".join(info["uncertainty"]),
        "settings_shape": list(info["shape"]["settings"]) or [1],
        "normalisation": "margin / |limit|; a limit of 0 uses the largest |limit| of the "
        "run's checks in the same unit, else 1"
        + "".join(f"; {k}: {v:g}" for k, v in dict(margin_scale).items()),
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


def recommend(feasible: np.ndarray, normalised: np.ndarray) -> np.ndarray:
    """Per condition (axis 0) the index of the feasible setting (axis 1) with the largest
    smallest normalised margin over the checks (axis 2), or -1 when none is feasible.

    Ties (a limiting check that the other settings do not change, e.g. the tension rating
    across orifice sizes) go to the larger second-smallest margin, and so on; then to the
    first setting.
    """
    ranked = np.sort(normalised, axis=2)
    best = np.full(feasible.shape[0], -1)
    for c in range(feasible.shape[0]):
        candidates = np.flatnonzero(feasible[c])
        if candidates.size:
            # lexsort sorts by its last key first: the smallest margin decides, then the next
            keys = [-ranked[c, candidates, j] for j in range(ranked.shape[2] - 1, -1, -1)]
            best[c] = candidates[np.lexsort(keys)[0]]
    return best


def _first_failing(fails: np.ndarray, bad: np.ndarray, checks: Sequence[str]) -> np.ndarray:
    """(c, s): the check that most often fails first (in table order) in the unsafe runs."""
    n_c, n_s, n_t, n_k = fails.shape
    first = np.where(fails.any(axis=3), np.argmax(fails, axis=3), n_k)  # n_k: none fails
    first = np.where(bad, n_k + 1, first)  # n_k + 1: failed run
    names = np.asarray([*checks, "", "failed run"], dtype=object)
    counts = np.stack([(first == j).sum(axis=2) for j in range(n_k + 2)], axis=2)
    counts[..., n_k] = 0
    return np.where(counts.sum(axis=2) > 0, names[np.argmax(counts, axis=2)], "").astype(object)


def _blocking(
    check_ok: np.ndarray, feasible: np.ndarray, checks: Sequence[str]
) -> tuple[np.ndarray, np.ndarray]:
    """Per condition with no feasible setting, the check ruling out the most settings alone."""
    blocked = (~check_ok).sum(axis=1)  # (c, k)
    best = np.argmax(blocked, axis=1)
    top = blocked[np.arange(blocked.shape[0]), best]
    none = ~feasible.any(axis=1)
    names = np.where(top > 0, np.asarray(checks, dtype=object)[best], "combined")
    return (np.where(none, names, "").astype(object), np.where(none, top, 0))


def _coords(design: Design, results: xr.Dataset, checks: Sequence[str]) -> dict[str, Any]:
    info = design.settings
    coords: dict[str, Any] = {}
    for part, dim in (("conditions", "condition"), ("settings", "setting")):
        grid = info[part]
        cells = _cells(grid)
        coords[dim] = (dim, np.arange(len(cells)))
        for j, name in enumerate(grid):
            coords[name] = (
                dim,
                cells[:, j],
                {"units": design.units.get(name, ""), "long_name": _long_name(name)},
            )
    coords["check"] = ("check", list(checks), {"long_name": "acceptance check (E8)"})
    coords["check_units"] = (
        "check",
        [str(results[f"margin_{k}"].attrs.get("units", "")) for k in checks],
        {"long_name": "unit of the margin"},
    )
    return coords


def _cells(grid: Mapping[str, Sequence[float]]) -> np.ndarray:
    """The points of a grid, (points, factors), C order; one point of no factor when empty."""
    points = list(itertools.product(*grid.values()))
    return np.array(points, dtype=float).reshape(len(points), len(grid))


def _long_name(name: str) -> str:
    return FACTORS[name].long_name if name in FACTORS else name
