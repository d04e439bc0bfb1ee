"""The limiting heave amplitude of the settings study in the crew's terms (model-spec-rig R5):
per (row, T_op, setting, heave period) the largest amplitude of the grid that passes every
check at every phase, with the governing check and phase and every margin
(``OUT/limiting_heave.nc``).

**Grid rule** (R5.1, after seastate-spec §7.1's "every cell with Hs′ ≤ Hs"): a grid point
``A_j`` passes when every check passes at every phase of the grid; ``A_lim`` is the largest
``A_j`` such that every ``A_i ≤ A_j`` passes; 0 when the first point fails; ``A_max`` with the
flag "cap" when all pass; "not monotone" when a larger point passes again after the first
failure. The governing check and phase are those of the worst phase of the first failing
point (its smallest normalised margin, :func:`~recoil_uq.study.analysis.common.margin_scales`;
a check failing without a value, such as ``settled_stroke`` with no settled state, ranks
below every number; a passed precondition, ``tension_setting``, is left out of the ranking).
A run that did not run (invalid input, ``status`` not "ok") fails every
check, with its reason. Cells whose runs are ``settled_near_resonance`` are flagged.

**Stating results** (R5.2): the phases are a deterministic grid, so each grid point reports
its worst phase (smallest margin, its phase and check) and the *fraction* of failing phases
k/n_φ, not a probability and without a binomial interval.
"""

from __future__ import annotations

import itertools
import warnings
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import xarray as xr

from recoil_uq.model.factors import FACTORS
from recoil_uq.model.metrics import METRICS
from recoil_uq.model.options import OPTION_RULES
from recoil_uq.model.params import KIP
from recoil_uq.model.physics.anti_recoil import ars_opening
from recoil_uq.study.analysis.common import (
    FailedPolicy,
    acceptance_runs,
    check_kind,
    check_results,
    labelled_variable,
    margin_scales,
)
from recoil_uq.study.designs import Design
from recoil_uq.study.limiting_heave import LIMITING_HEAVE_KIND

__all__ = [
    "limiting_heave_analysis",
    "limiting_amplitude",
    "FAILED",
    "INVALID",
    "NO_ADMISSIBLE_SETTING",
    "PRECONDITIONS",
    "VARIABLES",
]

#: Failed runs (status not ok: invalid input): count them as failing every check, with their
#: reason (R5.1, the default), or refuse the analysis.
FAILED = FailedPolicy(
    "limiting-heave", ("fail", "refuse"), "count them as failing every check, with their reason"
)
#: The governing "check" of a grid point decided by a run that did not run.
INVALID = "invalid input"
#: Checks decided before any dynamics (rig R2.2 ``tension_setting``: T_op - T_min is below 10
#: kips by construction): they fail a run like any check, but a passed one is left out of the
#: ranking of the phases (its margin does not depend on them).
PRECONDITIONS = ("tension_setting",)
#: What a row without an admissible tension setting reports (R5.1).
NO_ADMISSIBLE_SETTING = "no admissible setting on this rig"

_CELL = ("condition", "setting", "period")
_DIMS = {
    "cell": _CELL,
    "cell, check": (*_CELL, "check"),
    "point": (*_CELL, "step"),
    "point, check": (*_CELL, "step", "check"),
    "row": ("condition",),
}
_PHI = "k/n_phi of the phase grid, a share of a deterministic grid, not a probability"
_UNITS = "see check_units"  # worst over the phases, >= 0 passes
#: The variables of ``limiting_heave.nc``: name -> (dims: per cell (condition, setting,
#: period), grid point (..., step), "check" added, or row; units; long name).
VARIABLES: dict[str, tuple[str, str, str]] = {
    "limiting_amplitude": ("cell", "m", "A_lim, the grid rule of R5.1 (NaN: not admissible)"),
    "limiting_heave_height": ("cell", "m", "Hs_x = 2 A_lim, the significant heave of A_lim (R6)"),
    "at_cap": ("cell", "1", "every grid point passes: A_lim = A_max"),
    "not_monotone": ("cell", "1", "a grid point above the first failing one passes again"),
    "near_resonance": ("cell", "1", "a run of the cell is settled_near_resonance"),
    "flags": ("cell", "", "cap / not monotone / near resonance"),
    "first_failing_amplitude": ("cell", "m", "the first failing grid amplitude (NaN: none)"),
    "governing_check": ("cell", "", "the check of the worst phase at the first failing amplitude"),
    "governing_phase": ("cell", "deg", "the worst phase at the first failing amplitude"),
    "governing_failing_fraction": ("cell", "1", f"failing phases at the first failing A, {_PHI}"),
    "governing_reason": ("cell", "", "status of the runs that did not run ('' none)"),
    "failing_checks": ("cell", "", "the checks failing at the first failing A, with their k/n_phi"),
    "limit_worst_phase": ("cell", "deg", "the worst phase at A_lim (smallest margin)"),
    "limit_worst_check": ("cell", "", "the check with the smallest margin at A_lim"),
    "limit_normalised_margin": ("cell", "1", "smallest normalised margin at A_lim"),
    "margin_at_limit": ("cell, check", _UNITS, "worst margin of each check at A_lim"),
    "margin_at_failure": ("cell, check", _UNITS, "worst margin of each check at the first failure"),
    "failing_phase_fraction": ("point", "1", f"failing phases of the grid point, {_PHI}"),
    "n_failing_phases": ("point", "1", "failing phases of the grid point (-1: not run)"),
    "worst_phase": ("point", "deg", "the worst phase of the grid point (smallest margin)"),
    "worst_check": ("point", "", "the check with the smallest margin at the worst phase"),
    "worst_normalised_margin": ("point", "1", "smallest normalised margin (-inf: no value)"),
    "worst_margin": ("point, check", _UNITS, "worst margin of each check (NaN: fails, no value)"),
    "recommended_setting": ("row", "1", "the setting of the largest smallest A_lim (-1: none)"),
    "recommended_smallest_amplitude": ("row", "m", "its smallest A_lim over the periods"),
}


def limiting_amplitude(
    passes: Sequence[bool], amplitudes: Sequence[float]
) -> tuple[float, int, bool, bool]:
    """The grid rule of model-spec-rig R5.1 on one cell.

    Parameters
    ----------
    passes : sequence of bool
        Per grid point (ascending amplitude): every check passes at every phase.
    amplitudes : sequence of float
        The grid points ``A_j`` [m], the last ``A_max``.

    Returns
    -------
    (A_lim, first, cap, not_monotone)
        ``A_lim`` [m]: the largest ``A_j`` with every ``A_i ≤ A_j`` passing, 0 when the first
        fails; ``first``: the index of the first failing point (``len(amplitudes)`` when
        none fails); ``cap``: every point passes (``A_lim = A_max``); ``not_monotone``: a
        point above the first failing one passes again.

    >>> limiting_amplitude([True, True, False, True], [0.5, 0.75, 1.0, 1.25])
    (0.75, 2, False, True)
    >>> limiting_amplitude([False, False], [0.5, 0.75])
    (0.0, 0, False, False)
    >>> limiting_amplitude([True, True], [0.5, 0.75])
    (0.75, 2, True, False)
    """
    passes = np.asarray(passes, dtype=bool)
    amplitudes = np.asarray(amplitudes, dtype=float)
    if passes.shape != amplitudes.shape or passes.size == 0:
        raise ValueError("give one pass flag per grid point, at least one")
    failing = np.flatnonzero(~passes)
    first = int(failing[0]) if failing.size else passes.size
    value = float(amplitudes[first - 1]) if first > 0 else 0.0
    return value, first, first == passes.size, bool(passes[first + 1 :].any())


def limiting_heave_analysis(
    design: Design,
    results: xr.Dataset,
    outputs: Sequence[str] | None = None,
    *,
    failed: str = "fail",
    margin_scale: Any = (),
) -> xr.Dataset:
    """A_lim per (condition, setting, period) by the grid rule, with its governing check and
    phase and every margin (what ``OUT/limiting_heave.nc`` holds; the module docstring).

    Parameters
    ----------
    design : Design
        A :func:`~recoil_uq.study.limiting_heave.limiting_heave_design`.
    results : xarray.Dataset
        Its runs, with ``margin_<k>``, ``pass_<k>`` (and ``limit_<k>``) of every acceptance
        check (rig R4.3, or E8 under ``criteria = "engineering"``), ``status`` and
        ``settled_near_resonance`` where the model gives them.
    outputs
        Not used (the checks are the outputs); accepted for :func:`~recoil_uq.study.analysis.
        analyze`.
    failed : {"fail", "refuse"}
        A run that did not run fails every check, with its status as the reason; or raise.
    margin_scale : mapping or pairs
        Normalisation scale per check [unit of its margin] for ranking the phases.

    Returns
    -------
    xarray.Dataset
        Dims ``condition`` (a row at one T_op level; rows without an admissible setting once,
        ``admissible`` false and not run), ``setting``, ``period``, ``step`` (the amplitude
        grid of each period, NaN-padded), ``check``; ``docs/studies.md`` lists the variables.
    """
    check_kind(design, "limiting_heave_analysis", LIMITING_HEAVE_KIND)
    check_results(design, results)
    checks, bad = acceptance_runs(FAILED, failed, results, "counted as failing every check")
    runs = _runs(results, checks, bad, dict(margin_scale))
    info = design.settings
    grid = _Grid(info, design.labels)
    cube = grid.points(runs)
    cells = _cells(info, grid, cube, checks, results, design)
    return _dataset(design, results, info, grid, cube, cells, checks, runs, failed)


# --------------------------------------------------------------------------------------------


def _runs(
    results: xr.Dataset, checks: Sequence[str], bad: np.ndarray, override: Mapping[str, float]
) -> dict[str, np.ndarray]:
    """Per run: each check's margin and failure, the normalised margin (a failure without a
    value: -inf; not applicable: +inf), the run's worst check and its reason."""
    margins = np.column_stack(
        [np.asarray(results[f"margin_{k}"].values, dtype=float) for k in checks]
    )
    fails = np.column_stack([~np.asarray(results[f"pass_{k}"].values, dtype=bool) for k in checks])
    fails |= bad[:, None]
    margins = np.where(bad[:, None], np.nan, margins)
    scales, words = margin_scales(results, checks, override)
    normalised = margins / scales
    normalised = np.where(np.isnan(normalised), np.where(fails, -np.inf, np.inf), normalised)
    for j, name in enumerate(checks):  # a passed precondition is not "closest to failing"
        if name in PRECONDITIONS:
            normalised[:, j] = np.where(fails[:, j], normalised[:, j], np.inf)
    worst = np.argmin(normalised, axis=1)
    names = np.asarray(checks, dtype=object)[worst]
    status = (
        np.asarray(results["status"].values).astype(str)
        if "status" in results.variables
        else np.full(bad.size, "ok")
    )
    names = np.where(bad, INVALID, names)
    reason = np.where(bad, status, "").astype(object)
    resonance = (
        np.asarray(results["settled_near_resonance"].values, dtype=bool) & ~bad
        if "settled_near_resonance" in results
        else np.zeros(bad.size, dtype=bool)
    )
    return {
        "margins": margins,
        "fails": fails,
        "normalised": normalised,
        "worst": normalised[np.arange(bad.size), worst],
        "worst_check": names,
        "reason": reason,
        "resonance": resonance,
        "scale_words": np.asarray(words, dtype=object),
    }


class _Grid:
    """The design's grid: sizes, the grid points of each period and the run of each cell."""

    def __init__(self, info: Mapping[str, Any], labels):
        self.amplitudes = [np.asarray(a, dtype=float) for a in info["amplitudes"]]
        self.conditions = info["conditions"]
        self.n_settings = int(np.prod([len(v) for v in info["settings"].values()]))
        self.n_periods = len(self.amplitudes)
        self.n_steps = max(a.size for a in self.amplitudes)
        self.n_phases = len(info["phase_deg"])
        self.shape = (len(self.conditions), self.n_settings, self.n_periods, self.n_steps)
        self.index = tuple(
            labels[name].to_numpy(dtype=int)
            for name in ("condition", "setting", "period", "step", "phase")
        )

    def points(self, runs: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Per grid point (condition, setting, period, step): the runs laid out over the
        phases, and their failures, worst phase and fraction of failing phases."""
        full = (*self.shape, self.n_phases)
        exists = np.zeros(full, dtype=bool)
        exists[self.index] = True

        def laid(values: np.ndarray, fill: Any) -> np.ndarray:
            out = np.full(full + values.shape[1:], fill, dtype=values.dtype)
            out[self.index] = values
            return out

        fails = laid(runs["fails"], False)  # (c, s, p, j, f, k)
        normalised = laid(runs["worst"], np.inf)  # (c, s, p, j, f)
        failing = fails.any(axis=-1)
        worst_phase = np.argmin(normalised, axis=-1)
        take = lambda a: np.take_along_axis(a, worst_phase[..., None], axis=-1)[..., 0]  # noqa: E731
        margins = laid(runs["margins"], np.nan)
        # the worst margin of each check over the phases; NaN where it fails without a value
        no_value = (fails & np.isnan(margins)).any(axis=-2)
        with warnings.catch_warnings():  # a check that is NaN at every phase: NaN
            warnings.filterwarnings("ignore", message="All-NaN slice", category=RuntimeWarning)
            worst_margin = np.nanmin(margins, axis=-2)
        worst_margin = np.where(no_value, np.nan, worst_margin)
        return {
            "exists": exists.any(axis=-1),
            "n_failing": failing.sum(axis=-1),
            "n_fail_check": fails.sum(axis=-2),
            "worst_phase": worst_phase,
            "worst_normalised": take(normalised),
            "worst_check": take(laid(runs["worst_check"], "")),
            "reason": take(laid(runs["reason"], "")),
            "worst_margin": worst_margin,
            "resonance": laid(runs["resonance"], False).any(axis=(-1, -2)),
        }


def _cells(
    info: Mapping[str, Any],
    grid: _Grid,
    cube: Mapping[str, np.ndarray],
    checks: Sequence[str],
    results: xr.Dataset,
    design: Design,
) -> dict[str, np.ndarray]:
    """The grid rule on every (condition, setting, period)."""
    n_c, n_s, n_p, _ = grid.shape
    n_k = len(checks)
    phases = np.asarray(info["phase_deg"], dtype=float)
    out: dict[str, np.ndarray] = {
        "limit": np.full((n_c, n_s, n_p), np.nan),
        "first": np.full((n_c, n_s, n_p), np.nan),
        "cap": np.zeros((n_c, n_s, n_p), dtype=bool),
        "not_monotone": np.zeros((n_c, n_s, n_p), dtype=bool),
        "governing_check": np.full((n_c, n_s, n_p), "", dtype=object),
        "governing_phase": np.full((n_c, n_s, n_p), np.nan),
        "governing_fraction": np.full((n_c, n_s, n_p), np.nan),
        "governing_reason": np.full((n_c, n_s, n_p), "", dtype=object),
        "failing_checks": np.full((n_c, n_s, n_p), "", dtype=object),
        "limit_phase": np.full((n_c, n_s, n_p), np.nan),
        "limit_check": np.full((n_c, n_s, n_p), "", dtype=object),
        "limit_normalised": np.full((n_c, n_s, n_p), np.nan),
        "margin_at_limit": np.full((n_c, n_s, n_p, n_k), np.nan),
        "margin_at_failure": np.full((n_c, n_s, n_p, n_k), np.nan),
    }
    for c, condition in enumerate(grid.conditions):
        if not condition["admissible"]:
            out["governing_check"][c] = NO_ADMISSIBLE_SETTING
            continue
        for s in range(n_s):
            for p, amplitudes in enumerate(grid.amplitudes):
                m = amplitudes.size
                passes = cube["n_failing"][c, s, p, :m] == 0
                value, first, cap, wavy = limiting_amplitude(passes, amplitudes)
                out["limit"][c, s, p], out["cap"][c, s, p] = value, cap
                out["not_monotone"][c, s, p] = wavy
                if first > 0:
                    j = first - 1
                    out["limit_phase"][c, s, p] = phases[cube["worst_phase"][c, s, p, j]]
                    out["limit_check"][c, s, p] = cube["worst_check"][c, s, p, j]
                    out["limit_normalised"][c, s, p] = cube["worst_normalised"][c, s, p, j]
                    out["margin_at_limit"][c, s, p] = cube["worst_margin"][c, s, p, j]
                if cap:
                    continue
                out["first"][c, s, p] = amplitudes[first]
                out["governing_check"][c, s, p] = cube["worst_check"][c, s, p, first]
                out["governing_phase"][c, s, p] = phases[cube["worst_phase"][c, s, p, first]]
                out["governing_fraction"][c, s, p] = (
                    cube["n_failing"][c, s, p, first] / grid.n_phases
                )
                out["governing_reason"][c, s, p] = cube["reason"][c, s, p, first]
                out["margin_at_failure"][c, s, p] = cube["worst_margin"][c, s, p, first]
                counts = cube["n_fail_check"][c, s, p, first]
                out["failing_checks"][c, s, p] = ", ".join(
                    f"{k} {int(n)}/{grid.n_phases}" for k, n in zip(checks, counts) if n
                )
    return out


def _recommend(limit: np.ndarray) -> np.ndarray:
    """Per condition, the setting with the largest smallest A_lim over the periods (ties: the
    larger sum over the periods, then the first); -1 when every setting has A_lim = 0 at some
    period or the condition is not admissible."""
    best = np.full(limit.shape[0], -1)
    for c in range(limit.shape[0]):
        if not np.isfinite(limit[c]).all():
            continue
        smallest, total = limit[c].min(axis=1), limit[c].sum(axis=1)
        order = np.lexsort((np.arange(smallest.size), -total, -smallest))
        if smallest[order[0]] > 0:
            best[c] = order[0]
    return best


def _dataset(
    design: Design,
    results: xr.Dataset,
    info: Mapping[str, Any],
    grid: _Grid,
    cube: Mapping[str, np.ndarray],
    cells: Mapping[str, np.ndarray],
    checks: Sequence[str],
    runs: Mapping[str, np.ndarray],
    failed: str,
) -> xr.Dataset:
    coords = _coords(design, results, info, grid, checks, runs)
    n_phi = grid.n_phases
    phases = np.asarray(info["phase_deg"], dtype=float)
    exists = cube["exists"]
    limit = cells["limit"]
    recommended = _recommend(limit)
    none = recommended < 0
    pick = np.where(none, 0, recommended)
    rows = np.arange(limit.shape[0])
    flags = np.full(limit.shape, "", dtype=object)
    for index in np.ndindex(limit.shape):
        words = [
            word
            for word, on in (
                ("cap", cells["cap"][index]),
                ("not monotone", cells["not_monotone"][index]),
                ("near resonance", cube["resonance"][index]),
            )
            if on
        ]
        flags[index] = ", ".join(words)
    values = {
        "limiting_amplitude": limit,
        "limiting_heave_height": 2.0 * limit,
        "at_cap": cells["cap"],
        "not_monotone": cells["not_monotone"],
        "near_resonance": cube["resonance"],
        "flags": flags,
        "first_failing_amplitude": cells["first"],
        "governing_check": cells["governing_check"],
        "governing_phase": cells["governing_phase"],
        "governing_failing_fraction": cells["governing_fraction"],
        "governing_reason": cells["governing_reason"],
        "failing_checks": cells["failing_checks"],
        "limit_worst_phase": cells["limit_phase"],
        "limit_worst_check": cells["limit_check"],
        "limit_normalised_margin": cells["limit_normalised"],
        "margin_at_limit": cells["margin_at_limit"],
        "margin_at_failure": cells["margin_at_failure"],
        "failing_phase_fraction": np.where(exists, cube["n_failing"] / n_phi, np.nan),
        "n_failing_phases": np.where(exists, cube["n_failing"], -1),
        "worst_phase": np.where(exists, phases[cube["worst_phase"]], np.nan),
        "worst_check": np.where(exists, cube["worst_check"], "").astype(object),
        "worst_normalised_margin": np.where(exists, cube["worst_normalised"], np.nan),
        "worst_margin": np.where(exists[..., None], cube["worst_margin"], np.nan),
        "recommended_setting": recommended,
        "recommended_smallest_amplitude": np.where(
            none, np.nan, limit[rows, pick].min(axis=-1) if limit.size else np.nan
        ),
    }
    data = {
        name: labelled_variable(_DIMS[dims], values[name], units, long_name)
        for name, (dims, units, long_name) in VARIABLES.items()
    }
    attrs = {
        "kind": design.kind,
        "n_runs": len(design),
        "n_failed": int(runs["reason"].astype(bool).sum()),
        "failed_policy": failed,
        "phases": n_phi,
        "phase_statistics": "deterministic phase grid: worst phase and the fraction k/n_phi of "
        "failing phases, not a probability (R5.2)",
        "row_factors": ", ".join(info["rows"]),
        "setting_factors": ", ".join(info["settings"]),
        "run_options": ", ".join(info.get("run_options", [])),
        "heave_bound": info["heave_bound"],
        "amplitude_grid": f"{info['amplitude_start']:g} m in steps of {info['amplitude_step']:g} "
        "m up to A_max, the last point",
        "grid_rule": "A_lim is the largest grid amplitude A_j such that every A_i <= A_j passes "
        "every check at every phase (rig R5.1)",
        "criteria": str(results.attrs.get("criteria", "")),
        "tension_basis": str(info.get("tension_basis", "")),
        "full_bore_diameter": float(info["full_bore_diameter"]),
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _coords(
    design: Design,
    results: xr.Dataset,
    info: Mapping[str, Any],
    grid: _Grid,
    checks: Sequence[str],
    runs: Mapping[str, np.ndarray],
) -> dict[str, Any]:
    conditions, row_cells = info["conditions"], info["row_cells"]
    row = [info_row for info_row in (row_cells[c["row"]] for c in conditions)]
    coords: dict[str, Any] = {"condition": ("condition", np.arange(len(conditions)))}
    for j, name in enumerate(info["rows"]):
        coords[name] = (
            "condition",
            np.array([r["values"][j] for r in row], dtype=float),
            {"units": design.units.get(name, ""), "long_name": _long_name(name)},
        )
    tension = np.array([c["operating_tension"] for c in conditions], dtype=float)
    minimum = np.array([r["minimum_tension"] for r in row], dtype=float)
    limit = np.array([r["setting_limit"] for r in row], dtype=float)
    coords.update(
        operating_tension=(
            "condition",
            tension,
            {"units": "N", "long_name": "T_op: T_min rounded up to 10 kips (+ the level's steps)"},
        ),
        operating_tension_kips=("condition", tension / KIP, {"units": "kip", "long_name": "T_op"}),
        minimum_tension=(
            "condition",
            minimum,
            {"units": "N", "long_name": "T_min: RP 16Q minimum with one unit out (R2.1)"},
        ),
        minimum_tension_kips=("condition", minimum / KIP, {"units": "kip", "long_name": "T_min"}),
        setting_limit=(
            "condition",
            limit,
            {"units": "N", "long_name": "largest tension setting: setting_dtl_fraction * DTL"},
        ),
        dynamic_tension_limit=(
            "condition",
            np.array([r["dynamic_tension_limit"] for r in row], dtype=float),
            {"units": "N", "long_name": "the rig's dynamic tension limit DTL (R1.2)"},
        ),
        tension_level=(
            "condition",
            np.array([c["level"] for c in conditions], dtype=int),
            {"units": "1", "long_name": "T_op level: T_op + level x the tension step"},
        ),
        admissible=(
            "condition",
            np.array([c["admissible"] for c in conditions], dtype=bool),
            {"units": "1", "long_name": "T_op <= setting_dtl_fraction * DTL: the row is run"},
        ),
    )
    cells = list(itertools.product(*info["settings"].values()))
    coords["setting"] = ("setting", np.arange(len(cells)))
    for j, name in enumerate(info["settings"]):
        values = [cell[j] for cell in cells]
        text = any(isinstance(v, str) for v in values)
        coords[name] = (
            "setting",
            np.array(values, dtype=object if text else float),
            {"units": _unit(design, name), "long_name": _long_name(name)},
        )
    if "ars_orifice_diameter" in info["settings"]:
        diameter = np.asarray(coords["ars_orifice_diameter"][1], dtype=float)
        coords["ars_opening"] = (
            "setting",
            ars_opening(diameter, float(info["full_bore_diameter"])),
            {"units": METRICS["ars_opening"].unit, "long_name": METRICS["ars_opening"].long_name},
        )
    periods = np.asarray(info["heave_period"], dtype=float)
    coords.update(
        period=("period", np.arange(periods.size)),
        heave_period=("period", periods, {"units": "s", "long_name": "heave period T"}),
        heave_frequency=(
            "period",
            np.asarray(info["heave_frequency"], dtype=float),
            {"units": "rad/s", "long_name": "heave circular frequency"},
        ),
        max_amplitude=(
            "period",
            np.asarray(info["max_amplitude"], dtype=float),
            {"units": "m", "long_name": "A_max of the bounded heave (R6)"},
        ),
        step=("step", np.arange(grid.n_steps)),
    )
    amplitude = np.full((periods.size, grid.n_steps), np.nan)
    for p, a in enumerate(grid.amplitudes):
        amplitude[p, : a.size] = a
    coords["heave_amplitude"] = (
        ("period", "step"),
        amplitude,
        {"units": "m", "long_name": "grid amplitude A_j (NaN: beyond A_max)"},
    )
    coords["check"] = ("check", list(checks), {"long_name": "acceptance check"})
    coords["check_units"] = (
        "check",
        [str(results[f"margin_{k}"].attrs.get("units", "")) for k in checks],
        {"long_name": "unit of the margin"},
    )
    coords["check_scale"] = (
        "check",
        list(runs["scale_words"]),
        {"long_name": "what the margin of the check is divided by (normalised margin)"},
    )
    return coords


def _unit(design: Design, name: str) -> str:
    """The unit of a setting: its factor's, or its solver option's."""
    if name in OPTION_RULES:
        return OPTION_RULES[name].unit or ""
    return design.units.get(name, "")


def _long_name(name: str) -> str:
    return FACTORS[name].long_name if name in FACTORS else name.replace("_", " ")
