"""The governing run of a study and its time history (model-spec-rig R7).

:func:`stored_criteria` reads which acceptance criteria a force-balance dataset was judged
by: its attribute ``criteria``, ``"rig"`` (model-spec-rig R4.3) or ``"engineering"``
(model-spec-engineering E8); results written before the attribute existed ran E8's checks,
so they are ``"engineering"``. The paper's formulation has no acceptance checks (None).

Of the solved runs, :func:`governing_run` picks the run with the worst margin of the
governing check:

- the checks are those of the table of the criteria
  (:func:`recoil_uq.model.metrics.checks_of`) that the dataset holds (``margin_<k>`` and
  ``pass_<k>``), each margin taken relative to its scale, the scale of the settings
  analysis' normalised margins (its limit; where that is 0, the largest limit of a check
  with the same unit; else 1 of its unit);
- a margin ranks, worst first: a failure measured by its margin (most negative first); a
  failure without a value (a NaN margin that fails, such as ``settled_stroke`` when a
  stroke-limit arrival came before the end state, R4.3: the failure is known, not by how
  much); a pass (smallest margin first); a check that does not apply (a NaN margin that
  passes, ``settled_lock`` for an end state other than the lock);
- the **governing check** is the check whose worst run ranks worst, the first in table order
  on ties: the check that fails furthest, or comes nearest to failing. A top-out faster than
  its limit governs over the settled check it leaves without a value; a creep into the
  stroke limit that passes ``top_out`` leaves ``settled_stroke`` governing;
- the **governing run** is the run with the smallest margin of that check (the argmin of
  ``margin_<k>``), a failure without a value counting as worse than any pass; on ties the
  run whose worst other check ranks worst, then the first.

:func:`governing_figure` embeds :func:`~recoil_uq.report.figures.plot_time_history` of that
run in a report, with a caption naming the run, the check and its margin: from the stored
series when the dataset has them (``simulate(..., keep_time_series=True)``), else from the
run solved again with its series. A study of the paper's formulation has no governing run;
its report keeps the base case (the paper's Fig. 9).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import xarray as xr

from recoil_uq.errors import ReportError
from recoil_uq.model.factors import FACTORS
from recoil_uq.model.metrics import CHECK_TABLES, succeeded
from recoil_uq.model.options import stored_options
from recoil_uq.report.figures import plot_time_history
from recoil_uq.report.figures.common import display_unit, unit_text
from recoil_uq.report.page import FigureImage, embed_figure, factor_text
from recoil_uq.study.analysis.common import margin_scales

__all__ = [
    "GoverningRun",
    "stored_criteria",
    "governing_run",
    "governing_caption",
    "governing_figure",
    "has_time_series",
    "LEGACY_CRITERIA",
]

#: The criteria of force-balance results written before the ``criteria`` attribute existed.
LEGACY_CRITERIA = "engineering"


@dataclass(frozen=True)
class GoverningRun:
    """The run that governs a study's verdict, and why.

    Attributes
    ----------
    position : int
        Its position along ``sample``.
    sample : Any
        Its ``sample`` label.
    check : str
        The governing check ``k`` (``margin_<k>``).
    margin : float
        The run's margin of that check, in ``unit`` (NaN: it fails without a value).
    unit : str
        The unit of the margin.
    passes : bool
        The run passes the check (``pass_<k>``).
    criteria : str
        The acceptance criteria of the results, ``"rig"`` or ``"engineering"``.
    note : str
        Why the end state was not reached (``end_state_note``), when the run says so.
    """

    position: int
    sample: Any
    check: str
    margin: float
    unit: str
    passes: bool
    criteria: str
    note: str = ""

    @property
    def margin_text(self) -> str:
        """The margin with its unit (forces in kN or MN), or why there is none."""
        if not math.isfinite(self.margin):
            why = f": {self.note}" if self.note else ""
            return f"none (the check fails without a value{why})"
        scale, unit = display_unit("margin", {"units": self.unit}, [self.margin])
        shown = unit_text(unit)
        return f"{self.margin * scale:.4g}" + ("" if shown == "–" else f" {shown}")

    def describe(self) -> str:
        """The check, its margin and the verdict, in words."""
        verdict = "passes" if self.passes else "fails"
        return (
            f"the {self.check} check governs ({self.criteria} criteria): margin "
            f"{self.margin_text}, the run {verdict} it"
        )


def stored_criteria(attrs: Mapping[str, Any]) -> str | None:
    """The acceptance criteria of a dataset of the force balance (its ``criteria``
    attribute, else the stored solver options', else :data:`LEGACY_CRITERIA`); None for the
    paper's formulation, which has no acceptance checks."""
    options = stored_options(attrs)
    formulation = attrs.get("formulation", options.get("formulation", "wang_gao_2019"))
    if str(formulation) != "force_balance":
        return None
    criteria = attrs.get("criteria", options.get("criteria")) or LEGACY_CRITERIA
    if criteria not in CHECK_TABLES:
        raise ReportError(
            f"criteria = {criteria!r} in the results; allowed: {', '.join(CHECK_TABLES)}"
        )
    return str(criteria)


#: Ranks of a margin, worst first (module docstring).
_FAILS, _FAILS_WITHOUT_VALUE, _PASSES, _DOES_NOT_APPLY, _NOT_SOLVED = range(5)


def _worst(rank: np.ndarray, relative: np.ndarray, axis: int) -> tuple[np.ndarray, np.ndarray]:
    """The worst rank along ``axis`` and the smallest relative margin of that rank."""
    worst = rank.min(axis=axis)
    same = rank == np.expand_dims(worst, axis)
    return worst, np.where(same, relative, np.inf).min(axis=axis)


def governing_run(results: xr.Dataset) -> GoverningRun | None:
    """The run with the worst margin of the governing check (module docstring), or None when
    the results hold no acceptance check (the paper's formulation) or no solved run."""
    criteria = stored_criteria(results.attrs)
    if criteria is None or "sample" not in results.dims:
        return None
    checks = [
        k
        for k in CHECK_TABLES[criteria]
        if f"margin_{k}" in results.data_vars and f"pass_{k}" in results.data_vars
    ]
    ok = succeeded(results)
    if not checks or not ok.any():
        return None
    margins = np.column_stack([np.asarray(results[f"margin_{k}"].values, float) for k in checks])
    passes = np.column_stack([np.asarray(results[f"pass_{k}"].values, bool) for k in checks])
    valued = np.isfinite(margins)
    rank = np.where(
        passes,
        np.where(valued, _PASSES, _DOES_NOT_APPLY),
        np.where(valued, _FAILS, _FAILS_WITHOUT_VALUE),
    )
    rank[~ok] = _NOT_SOLVED
    scales, _ = margin_scales(results, checks, {})
    relative = np.where(valued, margins / scales, 0.0)
    raw = np.where(valued, margins, 0.0)

    n, k = margins.shape
    check_rank, check_relative = _worst(rank, relative, axis=0)
    j = int(np.lexsort((np.arange(k), check_relative, check_rank))[0])
    others = np.arange(k) != j
    other_rank, other_relative = (
        _worst(rank[:, others], relative[:, others], axis=1)
        if others.any()
        else (np.zeros(n), np.zeros(n))
    )
    i = int(np.lexsort((np.arange(n), other_relative, other_rank, raw[:, j], rank[:, j]))[0])

    label = results["sample"].values[i] if "sample" in results.coords else i
    note = str(results["end_state_note"].values[i]) if "end_state_note" in results else ""
    return GoverningRun(
        position=i,
        sample=label.item() if isinstance(label, np.generic) else label,
        check=checks[j],
        margin=float(margins[i, j]),
        unit=str(results[f"margin_{checks[j]}"].attrs.get("units", "")),
        passes=bool(passes[i, j]),
        criteria=criteria,
        note=note,
    )


def has_time_series(ds: xr.Dataset) -> bool:
    """The dataset holds the time series of its runs (``keep_time_series=True``)."""
    return "time" in ds.dims and "piston_displacement" in ds.data_vars


def _varied_factors(results: xr.Dataset) -> list[str]:
    """The factors whose values differ between the runs, in FACTORS order."""
    return [
        name
        for name in FACTORS
        if name in results.variables
        and results[name].dims == ("sample",)
        and np.unique(np.round(np.asarray(results[name].values, float), 12)).size > 1
    ]


def governing_caption(results: xr.Dataset, run: GoverningRun) -> str:
    """The caption of the governing run's time history: which run, which check governs
    (and what passing it means), its margin."""
    where = ", ".join(
        f"{name} {factor_text(name, float(results[name].values[run.position]))}"
        for name in _varied_factors(results)
    )
    solved = int(succeeded(results).sum())
    meaning = CHECK_TABLES[run.criteria][run.check].meaning
    source = (
        "stored time series"
        if has_time_series(results)
        else "the run solved again with its time series"
    )
    return (
        f"Governing run (model-spec-rig R7): run {run.sample}"
        + (f" ({where})" if where else "")
        + f", the worst of the {solved} solved run{'s' if solved != 1 else ''}. "
        f"Governing check: {run.check}, {meaning}, under the {run.criteria} acceptance "
        f"criteria; its margin in this run is {run.margin_text}, so the run "
        f"{'passes' if run.passes else 'fails'} it. Seven panels sharing time ({source}): "
        "the recoil window shaded; after the first stroke-limit arrival the curves are faded "
        "(not a result)."
    )


def governing_figure(
    results: xr.Dataset, solve: Callable[[Sequence[int]], xr.Dataset]
) -> FigureImage | None:
    """The governing run's time history as a report figure (id ``governing-run``), or None
    when the results have no governing run. ``solve(positions)`` gives those runs with their
    time series (the report's :class:`~recoil_uq.report.sections.Reruns`); it is called only
    when ``results`` holds no series."""
    run = governing_run(results)
    if run is None:
        return None

    def draw():
        if has_time_series(results):
            return plot_time_history(results, run.position)[0].figure
        return plot_time_history(solve([run.position]), 0)[0].figure

    return embed_figure(governing_caption(results, run), draw, "governing-run")
