"""What a report says first: two or three plain sentences of what the study found, and the
figures that show it (issue 20: the report leads with the study, the reproduction follows).

:func:`lead` gives the sentences and the ids of the figures to open the report with. A design
kind says its own (:data:`~recoil_uq.report.sections.KIND_REPORTS`, ``lead``: the sweeps
here, :func:`sweep_lead`); the others lead with their first findings. Every report then says
how many runs collide or fail an acceptance check. Nothing is computed that the engine does
not store: the sentences read ``results.nc`` and the analysis file.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import xarray as xr

from recoil_uq.model.factors import FACTORS
from recoil_uq.model.metrics import succeeded
from recoil_uq.report.figures.common import collision_margin, factor_name, value_text
from recoil_uq.report.page import slug
from recoil_uq.report.reproduction import find_run
from recoil_uq.study.analysis import sweep_tables

__all__ = ["Lead", "lead", "sweep_lead", "outcome_sentence", "failing_runs", "LEAD_SENTENCES"]

#: At most this many sentences open a report.
LEAD_SENTENCES = 3


@dataclass(frozen=True)
class Lead:
    """The opening of a report: its sentences and the ids of the figures that follow them
    (besides the first figure group, which always opens the report)."""

    sentences: tuple[str, ...] = ()
    figures: tuple[str, ...] = ()


KindLead = Callable[[xr.Dataset, xr.Dataset], Lead]


def lead(
    kind_lead: KindLead | None,
    results: xr.Dataset,
    indices: xr.Dataset,
    findings: Sequence[str] = (),
) -> Lead:
    """The opening of a report: the kind's own lead (else its first findings), then what
    share of the runs collide or fail a check; at most :data:`LEAD_SENTENCES` sentences."""
    own = kind_lead(results, indices) if kind_lead is not None else Lead(tuple(findings[:2]))
    outcome = outcome_sentence(results)
    sentences = [*own.sentences[: LEAD_SENTENCES - 1], *([outcome] if outcome else [])]
    return Lead(tuple(sentences[:LEAD_SENTENCES]), own.figures)


def failing_runs(results: xr.Dataset) -> np.ndarray:
    """The solved runs that fail an acceptance check (a run that could not be solved is
    counted apart, as failed)."""
    ok = np.asarray(succeeded(results), dtype=bool)
    return ok & ~np.asarray(results["safe"].values, dtype=bool)


def outcome_sentence(results: xr.Dataset) -> str:
    """How many runs fail an acceptance check (the force balance) or collide, and how many
    could not be solved."""
    n = results.sizes["sample"]
    ok = np.asarray(succeeded(results), dtype=bool)
    solved = int(ok.sum())
    unsolved = (
        f"; {n - solved} run{'s' if n - solved != 1 else ''} could not be solved (see Failed runs)"
        if solved < n
        else ""
    )
    if "safe" in results:
        unsafe = failing_runs(results)
        if not unsafe.any():
            return f"Every one of the {solved} solved runs passes every acceptance check{unsolved}."
        checks = Counter(
            check
            for text in np.asarray(results["failed_checks"].values).astype(str)[unsafe]
            for check in text.replace(",", " ").split()
        )
        common = ", ".join(f"{name} ({count})" for name, count in checks.most_common(3))
        return (
            f"{int(unsafe.sum())} of {n} runs fail an acceptance check, most often {common}"
            f"{unsolved}."
        )
    if "collision" not in results:
        return ""
    margin = collision_margin(results)
    collide = ok & np.asarray(results["collision"].values, dtype=bool)
    below = f"the minimum clearance LMRP–BOP falls below {margin:g} m"
    if not collide.any():
        return f"No run collides: in none of the {solved} solved runs does {below}{unsolved}."
    if collide.sum() == n:
        return f"Every one of the {n} runs collides: {below}."
    return f"{int(collide.sum())} of {n} runs collide: {below}{unsolved}."


def sweep_lead(results: xr.Dataset, indices: xr.Dataset) -> Lead:
    """The base case's clearance, and the sweeps ranked by how far they move the minimum
    clearance (the maximum when the study did not analyse the minimum); the figure of the
    sweep that moves it most follows."""
    sentences = []
    base = _base_case_sentence(results)
    if base:
        sentences.append(base)
    output = next((o for o in ("min_clearance", "max_clearance") if o in indices), None)
    if output is None or "sweep" not in indices:
        return Lead(tuple(sentences))
    spreads = []
    for name, table in sweep_tables(indices).items():
        factor = table.attrs["swept_factor"]
        values = np.asarray(table[output].values, dtype=float)
        where = np.flatnonzero(np.isfinite(values))
        if where.size < 2:
            continue
        low, high = where[np.argmin(values[where])], where[np.argmax(values[where])]
        x = np.asarray(table[factor].values, dtype=float)
        spreads.append((values[high] - values[low], name, factor, x, values, table))
    if not spreads:
        return Lead(tuple(sentences))
    spreads.sort(key=lambda item: -item[0])
    what = "minimum" if output == "min_clearance" else "maximum"
    parts = [_spread_text(*item[2:]) for item in spreads[:2]]
    text = f"Of the {len(spreads)} sweeps, the {what} clearance moves most with {parts[0]}"
    if len(parts) > 1:
        text += f", then with {parts[1]}"
    if len(spreads) > 2:
        least = spreads[-1]
        text += f"; {_name(least[2])} moves it least, by {least[0]:.3g} m"
    sentences.append(text + ".")
    top = spreads[0][1]
    return Lead(tuple(sentences), (f"sweep-{slug(top)}-extremes",))


def _spread_text(factor: str, x: np.ndarray, values: np.ndarray, table: xr.Dataset) -> str:
    """``the heave amplitude (from 1.24 m at 2.21 m to −10.4 m at 13.26 m)``, in the order
    of the swept values."""
    where = np.flatnonzero(np.isfinite(values))
    ends = [where[np.argmax(values[where])], where[np.argmin(values[where])]]
    ends.sort(key=lambda i: x[i])
    attrs = table[factor].attrs
    first, last = ends
    return (
        f"{_name(factor)} (from {values[first]:.3g} m at {value_text(factor, x[first], attrs)} "
        f"to {values[last]:.3g} m at {value_text(factor, x[last], attrs)})"
    )


def _name(factor: str) -> str:
    return f"the {factor_name(factor)}" if factor in FACTORS else factor


def _base_case_sentence(results: xr.Dataset) -> str:
    """The clearance of the base run (phase 0°, every factor at the base case), if any."""
    position = find_run(results, "phase_deg", 0.0)
    needed = ("max_clearance", "min_clearance")
    if position is None or any(name not in results for name in needed):
        return ""
    run = results.isel(sample=position)
    high, low = float(run["max_clearance"]), float(run["min_clearance"])

    def at(name: str) -> str:
        return f" at {float(run[name]):.3g} s" if name in run and np.isfinite(run[name]) else ""

    margin = collision_margin(results)
    verdict = (
        "the LMRP comes back onto the BOP (a collision)"
        if low < margin
        else "the LMRP stays clear of the BOP"
    )
    return (
        f"In the base case (every factor at its base value, phase 0°) the clearance LMRP–BOP "
        f"rises to {high:.3g} m{at('time_of_max_clearance')} and falls to {low:.3g} m"
        f"{at('time_of_min_clearance')}: {verdict}."
    )
