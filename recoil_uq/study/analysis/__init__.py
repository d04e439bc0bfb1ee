"""Sensitivity indices and uncertainty statistics of study results (the only package using
SALib analyzers), one module per method over one helper module, as SALib's ``analyze``:

- :mod:`~recoil_uq.study.analysis.sobol`: ``S1, S1_conf, ST, ST_conf`` (``factor`` x
  ``output``) and, when second order is analysed, ``S2, S2_conf`` (``factor`` x ``factor_j``
  x ``output``, symmetric, NaN on the diagonal). ``factor`` holds factor or group names.
- :mod:`~recoil_uq.study.analysis.morris`: ``mu, mu_star, mu_star_conf, sigma`` (``factor`` x
  ``output``).
- :mod:`~recoil_uq.study.analysis.uncertainty` (Monte Carlo / Latin hypercube designs):
  ``mean, mean_conf, std, minimum, maximum`` (``output``), ``quantiles`` (``quantile`` x
  ``output``) and, when the results hold ``min_clearance``, the probability of collision
  P(min_clearance < margin) with its Wilson score interval; when they hold ``safe`` (force
  balance), P(unsafe) and P(fail) per acceptance check (dim ``check``) with their Wilson
  intervals (:func:`acceptance_probabilities`).
- :mod:`~recoil_uq.study.analysis.regional`: regional sensitivity of a pass/fail outcome and
  delta indices of uncertainty designs (``OUT/regional.nc``).
- :mod:`~recoil_uq.study.analysis.tables`: sweeps and grids, the outputs re-labelled by sweep /
  laid out on the grid, for plotting.
- :mod:`~recoil_uq.study.analysis.sea_state`: the sea-state operability grid.
- :mod:`~recoil_uq.study.analysis.limiting_heave`: the limiting heave amplitude per setting
  and heave period of the settings study in the crew's terms (model-spec-rig R5).
- :mod:`~recoil_uq.study.analysis.common`: what they share, the failed-run policy among it.

:func:`analyze` takes the :class:`~recoil_uq.study.designs.Design` that produced the runs and
the results Dataset (dim ``sample``, one scalar variable per metric, optional ``status``) and
returns the labelled ``xarray.Dataset`` of the design's kind (what the pipeline stores as
``OUT/indices.nc``): the analysis its :class:`~recoil_uq.study.kinds.DesignKind` names.

A run has *failed* when its ``status`` is not ``"ok"`` or one of the analysed metrics is not
finite. Sobol' refuses failed runs unless told to drop whole Saltelli blocks; Morris drops the
trajectories that hold them; uncertainty statistics refuse unless told to drop failed runs.
What was dropped is recorded in the attributes and logged (logger
``recoil_uq.study.analysis``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import xarray as xr

from recoil_uq.study.analysis.common import (
    DEFAULT_QUANTILES,
    SAFE_VARIABLE,
    UNSAFE_VARIABLE,
    AnalysisError,
    FailedPolicy,
    apply_failed_policy,
    failed_runs,
    labelled_variable,
    logger,
    unsafe_runs,
)
from recoil_uq.study.analysis.limiting_heave import limiting_heave_analysis
from recoil_uq.study.analysis.morris import morris_indices
from recoil_uq.study.analysis.regional import ECDF_POINTS, delta_indices, regional_sensitivity
from recoil_uq.study.analysis.sea_state import (
    DEFAULT_UNSAFE_PROBABILITY_LIMIT,
    sea_state_statistics,
)
from recoil_uq.study.analysis.sobol import sobol_indices
from recoil_uq.study.analysis.tables import (
    SKIPPED_STATUS,
    grid_summary,
    kept_variables,
    not_run_fill,
    sweep_summary,
    sweep_tables,
)
from recoil_uq.study.analysis.uncertainty import (
    acceptance_probabilities,
    uncertainty_statistics,
    wilson_interval,
    wilson_score_interval,
)
from recoil_uq.study.designs import Design

__all__ = [
    "analyze",
    "sobol_indices",
    "morris_indices",
    "uncertainty_statistics",
    "regional_sensitivity",
    "delta_indices",
    "ECDF_POINTS",
    "sweep_summary",
    "grid_summary",
    "sweep_tables",
    "failed_runs",
    "wilson_interval",
    "wilson_score_interval",
    "sea_state_statistics",
    "limiting_heave_analysis",
    "acceptance_probabilities",
    "unsafe_runs",
    "SAFE_VARIABLE",
    "UNSAFE_VARIABLE",
    "SKIPPED_STATUS",
    "DEFAULT_QUANTILES",
    "DEFAULT_UNSAFE_PROBABILITY_LIMIT",
    "AnalysisError",
    "FailedPolicy",
    "apply_failed_policy",
    "labelled_variable",
    "kept_variables",
    "not_run_fill",
    "logger",
]


def analyze(
    design: Design, results: xr.Dataset, outputs: Sequence[str] | None = None, **options: Any
) -> xr.Dataset:
    """Indices or statistics of ``results`` for the kind of ``design``: the ``analyse`` of its
    :class:`~recoil_uq.study.kinds.DesignKind`.

    Parameters
    ----------
    design : Design
        The design whose runs produced ``results`` (row ``i`` of ``design.samples`` is
        position ``i`` along ``sample``).
    results : xarray.Dataset
        Dim ``sample``; one variable per metric; optional ``status`` (str, ``"ok"`` when the
        run succeeded). Factor coordinates, when present, must match ``design.samples``.
    outputs : sequence of str, optional
        Metrics to analyse; default every float variable with dims ``("sample",)``.
    **options
        Passed to the kind's analysis (:func:`sobol_indices`, :func:`morris_indices`,
        :func:`uncertainty_statistics`, :func:`sweep_summary`, :func:`grid_summary`,
        :func:`sea_state_statistics` or :func:`~recoil_uq.study.settings.settings_analysis`;
        ``Study.analysis_options`` holds the right ones).
    """
    # The kinds' records name the methods of this package, so the registry is read here.
    from recoil_uq.study.kinds import KINDS

    if design.kind not in KINDS:
        raise AnalysisError(f"unknown design kind {design.kind!r}")
    return KINDS[design.kind].analyse(design, results, outputs, **options)
