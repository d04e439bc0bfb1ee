"""Our results side by side with what Wang & Gao (2019) published (:mod:`recoil_uq.report.paper`).

:func:`compare_values` puts every published number next to the value of the same run in our
results; :func:`evaluate_claims` checks every qualitative claim by an explicit rule
(:data:`RULES`) on the sweep of our results that the claim is about. Both read a results
Dataset (``OUT/results.nc`` of a study holding the Section 4.4 runs, e.g.
``studies/section_4_4.toml``) and return pandas DataFrames, one row per number or claim.

A run is found by its factor values: the named factor at the published value, every other
factor at the base case (:func:`recoil_uq.model.factors.base_values`). A number or claim whose runs
the results do not hold is reported as "not in this study", never guessed.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
import xarray as xr

from recoil_uq.errors import ReportError
from recoil_uq.model.factors import FACTORS, base_values
from recoil_uq.model.metrics import METRICS, label_of, succeeded
from recoil_uq.report.paper import (
    CLAIMS,
    PUBLISHED_VALUES,
    REASONS,
    SIGNIFICANT_FRACTION,
    TOLERANCES,
    Check,
    Claim,
    PublishedValue,
)

__all__ = [
    "compare_values",
    "evaluate_claims",
    "find_run",
    "sweep_series",
    "sweep_table",
    "paper_sweep_reference",
    "significance_threshold",
    "summary_counts",
    "RULES",
    "REPRODUCED",
    "NOT_REPRODUCED",
    "NOT_IN_STUDY",
]

REPRODUCED = "reproduced"
NOT_REPRODUCED = "not reproduced"
NOT_IN_STUDY = "not in this study"

_RTOL = 1e-9  # factor values are matched to this relative tolerance


# --- finding runs -----------------------------------------------------------------------


def _factor_table(results: xr.Dataset) -> pd.DataFrame:
    """The factor coordinates the results carry (those of their formulation and heave mode)."""
    return pd.DataFrame(
        {
            name: np.asarray(results[name].values, dtype=float)
            for name in FACTORS
            if name in results.variables
        }
    )


def _others_at_base(table: pd.DataFrame, factor: str) -> np.ndarray:
    keep = np.ones(len(table), dtype=bool)
    for name in table.columns:
        if name != factor:
            keep &= np.isclose(table[name].to_numpy(), FACTORS[name].base(), rtol=_RTOL, atol=0.0)
    return keep


def find_run(results: xr.Dataset, factor: str, value: float) -> int | None:
    """Position along ``sample`` of the successful run with ``factor`` = ``value`` and every
    other factor at the base case (the first such run), or None."""
    table = _factor_table(results)
    if factor not in table:
        return None
    match = (
        _others_at_base(table, factor)
        & succeeded(results)
        & np.isclose(table[factor].to_numpy(), value, rtol=_RTOL, atol=1e-12)
    )
    hits = np.flatnonzero(match)
    return int(hits[0]) if hits.size else None


def sweep_series(results: xr.Dataset, factor: str, output: str) -> pd.Series:
    """``output`` of the successful runs that vary ``factor`` alone (the others at the base
    case), indexed by the factor value, sorted; one run per value."""
    table = _factor_table(results)
    keep = _others_at_base(table, factor) & succeeded(results)
    x = table[factor].to_numpy()[keep]
    y = np.asarray(results[output].values, dtype=float)[keep]
    order = np.argsort(x, kind="stable")
    x, y = x[order], y[order]
    # one run per value: the base run may appear in several sweeps, its value written in
    # another unit (25.4 mm vs the base 0.0254 m) may differ in the last bit
    first = np.ones(x.size, dtype=bool)
    first[1:] = ~np.isclose(x[1:], x[:-1], rtol=_RTOL, atol=1e-12)
    keep = first & np.isfinite(y)
    return pd.Series(y[keep], index=pd.Index(x[keep], name=factor), name=output)


# --- published numbers ------------------------------------------------------------------


def _within(value: PublishedValue, ours: float) -> tuple[bool, float]:
    kind, amount = TOLERANCES[value.tolerance]
    allowed = amount * abs(value.value) if kind == "relative" else amount
    return abs(ours - value.value) <= allowed, allowed


def compare_values(
    results: xr.Dataset, values: Sequence[PublishedValue] = PUBLISHED_VALUES
) -> pd.DataFrame:
    """Every published number next to ours.

    Returns
    -------
    pandas.DataFrame
        One row per published value: ``key, source, quantity, output, factor,
        factor_value, factor_unit, paper, ours, difference`` (ours - paper), ``unit,
        tolerance`` (the largest difference that counts as reproduced, in ``unit``),
        ``verdict`` (:data:`REPRODUCED`, :data:`NOT_REPRODUCED` or :data:`NOT_IN_STUDY`),
        ``reason`` (text of :data:`recoil_uq.report.paper.REASONS` when not reproduced), ``note``
        and ``sample`` (the run's position, -1 when missing).
    """
    rows = []
    for value in values:
        position = find_run(results, value.factor, value.factor_value)
        if value.output not in results.data_vars:
            position = None
        ours = (
            float(np.asarray(results[value.output].values, dtype=float)[position])
            if position is not None
            else math.nan
        )
        if position is None or not math.isfinite(ours):
            verdict, allowed = NOT_IN_STUDY, _within(value, 0.0)[1]
        else:
            ok, allowed = _within(value, ours)
            verdict = REPRODUCED if ok else NOT_REPRODUCED
        rows.append(
            {
                "key": value.key,
                "source": value.source,
                "quantity": label_of(value.output),
                "output": value.output,
                "factor": value.factor,
                "factor_value": value.factor_value,
                "factor_unit": FACTORS[value.factor].unit,
                "paper": value.value,
                "ours": ours,
                "difference": ours - value.value,
                "unit": value.unit,
                "tolerance": allowed,
                "verdict": verdict,
                **_reason(value.reason, verdict),
                "note": value.note,
                "sample": -1 if position is None else position,
            }
        )
    return pd.DataFrame(rows)


def _reason(key: str, verdict: str) -> dict[str, str]:
    """The reason columns of a row: only filled in when not reproduced."""
    if verdict != NOT_REPRODUCED:
        return {"reason_key": "", "reason_title": "", "reason": ""}
    title, text = REASONS[key]
    return {"reason_key": key, "reason_title": title, "reason": text}


# --- qualitative claims -----------------------------------------------------------------


@dataclass(frozen=True)
class _Context:
    """What the rules need besides the sweep: the significance threshold [m]."""

    threshold: float  # SIGNIFICANT_FRACTION x peak-to-peak clearance of the base run


class _Missing(Exception):
    """The results do not hold the runs a check needs."""


def _fmt(value: float, unit: str = "") -> str:
    text = f"{value:.3g}" if abs(value) >= 100 else f"{value:.2f}"
    return f"{text} {unit}".strip()


def _x(factor: str, value: float) -> str:
    unit = FACTORS[factor].unit
    if factor == "heave_frequency":
        return f"{value:.3f} rad/s"
    if FACTORS[factor].display_unit:
        return f"{value * FACTORS[factor].display_scale:g} {FACTORS[factor].display_unit}"
    if factor == "dat_stiffness_factor":
        return {0.5: "K/2", 1.0: "K"}.get(float(value), f"{value:g}K")
    if unit == "1":
        return f"{value:g}"
    return f"{value:g} {'°' if unit == 'deg' else unit}".replace(" °", "°")


def _listing(series: pd.Series, unit: str) -> str:
    return (
        ", ".join(f"{_fmt(y)} ({_x(series.index.name, x)})" for x, y in series.items()) + f" {unit}"
    )


def _at(series: pd.Series, value: float) -> float:
    hits = np.flatnonzero(np.isclose(series.index.to_numpy(), value, rtol=_RTOL, atol=1e-12))
    if not hits.size:
        raise _Missing(f"no run at {_x(series.index.name, value)}")
    return float(series.iloc[hits[0]])


def _need(series: pd.Series, n: int = 2) -> None:
    if len(series) < n:
        raise _Missing(f"fewer than {n} runs of the {series.index.name} sweep")


def _monotone(sign: int) -> Callable:
    word = "increasing" if sign > 0 else "decreasing"

    def rule(series, unit, context, **_):
        _need(series, 2)
        steps = np.diff(series.to_numpy())
        holds = bool(np.all(sign * steps > 0))
        bad = int(np.sum(sign * steps <= 0))
        text = (
            f"{word} at every step"
            if holds
            else f"not {word}: {bad} of {steps.size} steps go the other way"
        )
        return holds, f"{_listing(series, unit)}: {text}"

    rule.__doc__ = f"strictly {word} along the sweep"
    return rule


def _extremum(series, unit, which: str):
    """Position of the sweep's max or min, its factor value, and "largest/smallest X at Y"."""
    position = int(np.argmax(series.to_numpy()) if which == "max" else np.argmin(series.to_numpy()))
    where = float(series.index[position])
    word = "largest" if which == "max" else "smallest"
    return (
        position,
        where,
        (f"{word} {_fmt(series.iloc[position], unit)} at {_x(series.index.name, where)}"),
    )


def _arg(which: str) -> Callable:
    def rule(series, unit, context, at, **_):
        _need(series, 2)
        _, where, text = _extremum(series, unit, which)
        return bool(np.isclose(where, at, rtol=_RTOL, atol=1e-12)), text

    rule.__doc__ = f"the {which}imum over the sweep lies at the given value"
    return rule


def _interior(which: str) -> Callable:
    def rule(series, unit, context, **_):
        _need(series, 3)
        position, _, text = _extremum(series, unit, which)
        holds = 0 < position < len(series) - 1
        return holds, (
            f"{text} ({'inside the range' if holds else 'an end of the range'}); "
            f"{_listing(series, unit)}"
        )

    rule.__doc__ = f"the {which}imum over the sweep is not at either end"
    return rule


def _range(at_least: bool) -> Callable:
    def rule(series, unit, context, **_):
        _need(series, 2)
        spread = float(np.ptp(series.to_numpy()))
        holds = spread >= context.threshold if at_least else spread <= context.threshold
        return holds, (f"varies by {_fmt(spread, unit)} (threshold {_fmt(context.threshold, 'm')})")

    return rule


def _change(kind: str) -> Callable:
    def rule(series, unit, context, at, reference, **_):
        change = _at(series, at) - _at(series, reference)
        threshold = context.threshold
        holds = {
            "at_most": abs(change) <= threshold,
            "rise": change >= threshold,
            "fall": -change >= threshold,
            "lower": change < 0.0,
        }[kind]
        name = series.index.name
        text = (
            f"{_fmt(_at(series, reference), unit)} at {_x(name, reference)} → "
            f"{_fmt(_at(series, at), unit)} at {_x(name, at)} (change {change:+.2f} {unit}"
        )
        return holds, text + (")" if kind == "lower" else f"; threshold {_fmt(threshold, 'm')})")

    return rule


def _sign(positive: bool) -> Callable:
    def rule(series, unit, context, at, **_):
        value = _at(series, at)
        holds = value > 0.0 if positive else value < 0.0
        return holds, f"{_fmt(value, unit)} at {_x(series.index.name, at)}"

    return rule


def _spread_at_most(series, unit, context, tolerance, **_):
    _need(series, 2)
    kind, amount = TOLERANCES[tolerance]
    spread = float(np.ptp(series.to_numpy()))
    return spread <= amount, (
        f"{_listing(series, unit)}: spread {_fmt(spread, unit)} (tolerance {_fmt(amount, unit)})"
    )


#: name -> (rule(series, unit, context, **params) -> (holds, evidence), description)
RULES: dict[str, tuple[Callable, str]] = {
    "increasing": (_monotone(+1), "rises at every step of the sweep"),
    "decreasing": (_monotone(-1), "falls at every step of the sweep"),
    "argmax_at": (_arg("max"), "largest at {at}"),
    "argmin_at": (_arg("min"), "smallest at {at}"),
    "interior_argmax": (_interior("max"), "largest inside the range (not at an end)"),
    "interior_argmin": (_interior("min"), "smallest inside the range (not at an end)"),
    "range_at_least": (_range(True), "varies by at least the significance threshold"),
    "range_at_most": (_range(False), "varies by at most the significance threshold"),
    "change_at_most": (
        _change("at_most"),
        "moves by at most the significance threshold from {reference} to {at}",
    ),
    "rise_at_least": (
        _change("rise"),
        "rises by at least the significance threshold from {reference} to {at}",
    ),
    "fall_at_least": (
        _change("fall"),
        "falls by at least the significance threshold from {reference} to {at}",
    ),
    "lower_at": (_change("lower"), "lower at {at} than at {reference}"),
    "positive_at": (_sign(True), "above 0 m at {at}"),
    "negative_at": (_sign(False), "below 0 m at {at}"),
    "spread_at_most": (_spread_at_most, "all values within the {tolerance} tolerance"),
    "close_to_output": (None, "within {fraction:.0%} of {other} at {at}"),  # see _close
}


def _close(results: xr.Dataset, check: Check) -> tuple[bool, str]:
    params = check.arguments
    first = sweep_series(results, check.factor, check.output)
    second = sweep_series(results, check.factor, params["other"])
    value, other = _at(first, params["at"]), _at(second, params["at"])
    holds = abs(value - other) <= params["fraction"] * abs(other)
    return holds, (
        f"{label_of(check.output)} {_fmt(value, 'm')}, "
        f"{label_of(params['other'])} {_fmt(other, 'm')} "
        f"(difference {value - other:+.2f} m)"
    )


def _describe(check: Check) -> str:
    params = dict(check.arguments)
    for key in ("at", "reference"):
        if key in params:
            params[key] = _x(check.factor, params[key])
    if "other" in params:
        params["other"] = label_of(params["other"])
    what = RULES[check.rule][1].format(**params)
    factor = FACTORS[check.factor].long_name
    return f"{label_of(check.output)} vs {factor}: {what}"


def _threshold(results: xr.Dataset) -> float:
    position = find_run(results, "phase_deg", 0.0)
    if position is None or "max_clearance" not in results or "min_clearance" not in results:
        return math.nan
    spread = float(results["max_clearance"].values[position]) - float(
        results["min_clearance"].values[position]
    )
    return SIGNIFICANT_FRACTION * spread


def _run_check(results: xr.Dataset, check: Check, context: _Context) -> tuple[bool, str]:
    if check.rule not in RULES:
        raise ReportError(f"unknown rule {check.rule!r}; known: {', '.join(RULES)}")
    if check.output not in results.data_vars:
        raise _Missing(f"no {check.output} in the results")
    if check.rule == "close_to_output":
        return _close(results, check)
    if check.rule in (
        "range_at_least",
        "range_at_most",
        "change_at_most",
        "rise_at_least",
        "fall_at_least",
    ) and not math.isfinite(context.threshold):
        raise _Missing("no base-case run for the significance threshold")
    series = sweep_series(results, check.factor, check.output)
    if series.empty:
        raise _Missing(f"no runs of the {FACTORS[check.factor].long_name} sweep")
    unit = str(results[check.output].attrs.get("units", ""))
    return RULES[check.rule][0](series, unit, context, **check.arguments)


def evaluate_claims(results: xr.Dataset, claims: Sequence[Claim] = CLAIMS) -> pd.DataFrame:
    """Every qualitative claim checked by its rules on our results.

    Returns
    -------
    pandas.DataFrame
        One row per claim: ``key, source, claim`` (the paper's statement), ``rule`` (the
        checks, in words), ``ours`` (what our results show), ``verdict``, ``reason_key``,
        ``reason_title``, ``reason`` (when not reproduced), ``note``.
    """
    context = _Context(_threshold(results))
    rows = []
    for claim in claims:
        evidence, verdicts = [], []
        for check in claim.checks:
            try:
                holds, text = _run_check(results, check, context)
                verdicts.append(REPRODUCED if holds else NOT_REPRODUCED)
            except _Missing as missing:
                text = str(missing)
                verdicts.append(NOT_IN_STUDY)
            evidence.append(text)
        verdict = (
            NOT_IN_STUDY
            if NOT_IN_STUDY in verdicts
            else NOT_REPRODUCED
            if NOT_REPRODUCED in verdicts
            else REPRODUCED
        )
        rows.append(
            {
                "key": claim.key,
                "source": claim.source,
                "claim": claim.text,
                "rule": "; ".join(_describe(check) for check in claim.checks),
                "ours": "; ".join(evidence),
                "verdict": verdict,
                **_reason(claim.reason, verdict),
                "note": claim.note,
            }
        )
    return pd.DataFrame(rows)


def summary_counts(table: pd.DataFrame) -> dict[str, int]:
    """Number of rows per verdict (every verdict present, 0 when none)."""
    counts = table["verdict"].value_counts()
    return {
        verdict: int(counts.get(verdict, 0))
        for verdict in (REPRODUCED, NOT_REPRODUCED, NOT_IN_STUDY)
    }


def significance_threshold(results: xr.Dataset) -> float:
    """The threshold of "significant" / "slight" changes for ``results`` [m]
    (:data:`recoil_uq.report.paper.SIGNIFICANT_FRACTION` of the base run's peak-to-peak
    clearance); NaN without a base run."""
    return _threshold(results)


_TABLE_OUTPUTS = (
    "max_clearance",
    "time_of_max_clearance",
    "min_clearance",
    "time_of_min_clearance",
    "discharge_time",
)


def sweep_table(
    results: xr.Dataset, factor: str, outputs: Sequence[str] = _TABLE_OUTPUTS
) -> xr.Dataset | None:
    """The runs of ``results`` that vary ``factor`` alone (the others at the base case), the
    factor as dimension (the layout of :func:`recoil_uq.study.analysis.sweep_tables`, whatever
    the study); None when fewer than 2 such runs."""
    columns = {
        name: sweep_series(results, factor, name) for name in outputs if name in results.data_vars
    }
    if not columns or max(len(s) for s in columns.values()) < 2:
        return None
    index = np.unique(np.concatenate([s.index.to_numpy() for s in columns.values()]))
    keep = np.ones(index.size, dtype=bool)
    keep[1:] = ~np.isclose(index[1:], index[:-1], rtol=_RTOL, atol=1e-12)
    index = index[keep]
    data = {}
    for name, series in columns.items():
        values = np.full(index.size, np.nan)
        for x, y in series.items():
            values[np.argmin(np.abs(index - x))] = y
        data[name] = (factor, values, dict(results[name].attrs))
    margin = results.attrs.get("collision_margin", 0.0)
    coord = (factor, index, {"units": FACTORS[factor].unit, "long_name": FACTORS[factor].long_name})
    return xr.Dataset(
        data,
        coords={factor: coord},
        attrs={
            "sweep": FACTORS[factor].long_name,
            "swept_factor": factor,
            "collision_margin": float(margin),
        },
    )


def paper_sweep_reference(
    factor: str, outputs: Sequence[str], values: Sequence[PublishedValue] = PUBLISHED_VALUES
) -> xr.Dataset:
    """The published values of ``outputs`` along ``factor`` as a Dataset (NaN where the paper
    gives none), attribute ``source`` naming where they are printed; for
    ``recoil_uq.report.figures.plot_sweep_extremes(..., reference=...)``.

    Fig. 9 is the base case, so it gives the value at the base of every sweep where no
    value of the sweep's own source is printed.
    """
    base = base_values()[factor]
    chosen: dict[tuple[str, float], PublishedValue] = {}
    for value in values:
        if value.output not in outputs:
            continue
        if value.factor == factor:
            x = value.factor_value
        elif value.source == "Fig. 9":
            x = base
        else:
            continue
        key = (value.output, x)
        if key not in chosen or chosen[key].source == "Fig. 9":
            chosen[key] = value
    points = sorted({x for _, x in chosen})
    data = {}
    for output in outputs:
        column = np.full(len(points), np.nan)
        for (name, x), value in chosen.items():
            if name == output:
                column[points.index(x)] = value.value
        data[output] = (factor, column, {"units": METRICS[output].unit})
    sources = sorted({v.source for v in chosen.values()}, key=lambda s: (s.startswith("Fig"), s))
    coord = (
        factor,
        np.asarray(points, dtype=float),
        {"units": FACTORS[factor].unit, "long_name": FACTORS[factor].long_name},
    )
    return xr.Dataset(
        data, coords={factor: coord}, attrs={"source": "Wang & Gao (2019) " + ", ".join(sources)}
    )
