"""What every analysis method shares: the error, the logger, the checks of a design's results,
the failed-run policy and the labelled coordinates of ``indices.nc``.

A run has *failed* when its ``status`` is not ``"ok"`` or one of the analysed metrics is not
finite (:func:`failed_runs`). Each method states what it does with failed runs in one
:class:`FailedPolicy` (its ``failed`` policies, the first the default), and
:func:`apply_failed_policy` applies it the same way everywhere: it checks the policy, finds
and describes the failed runs, refuses them in one message form (how many of how many, which
samples, their status, and the policy to set instead) or hands the description back for the
method's drop; :func:`note_dropped` records what was dropped in the notes and logs it as a
warning on the logger ``recoil_uq.study.analysis`` (nothing is printed).
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import xarray as xr

from recoil_uq.errors import StudyError
from recoil_uq.model.metrics import CHECK_TABLES, checks_of, succeeded
from recoil_uq.study.designs import Design

__all__ = [
    "AnalysisError",
    "FailedPolicy",
    "apply_failed_policy",
    "note_dropped",
    "check_policy",
    "check_kind",
    "failed_runs",
    "describe_failed",
    "select_outputs",
    "check_results",
    "index_list",
    "output_coords",
    "output_unit",
    "factor_coords",
    "labelled_variable",
    "acceptance_check_names",
    "acceptance_runs",
    "margin_scales",
    "unsafe_runs",
    "SAFE_VARIABLE",
    "UNSAFE_VARIABLE",
    "DEFAULT_QUANTILES",
    "logger",
]

#: The one logger of the analyses (what a failed-run policy dropped).
logger = logging.getLogger("recoil_uq.study.analysis")

DEFAULT_QUANTILES = (0.05, 0.25, 0.5, 0.75, 0.95)
#: The per-run flags that decide whether a run of a sea-state grid is "unsafe" (seastate-spec
#: §6, issue 13): a run that fails an acceptance check of the force balance (``safe`` false),
#: else, in the paper's formulation (no checks), a ``collision``.
SAFE_VARIABLE = "safe"
UNSAFE_VARIABLE = "collision"
_MAX_LISTED = 20


class AnalysisError(StudyError):
    """The stored results cannot be analysed as asked (e.g. failed runs under ``refuse``)."""


@dataclass(frozen=True)
class FailedPolicy:
    """How one analysis method treats failed runs.

    Attributes
    ----------
    analysis : str
        The method in words ("Sobol'"): "the Sobol' analysis refuses failed runs: ...", and
        the prefix of the logged warning ("Sobol' analysis: ...").
    policies : tuple of str
        The values of its ``failed`` option, the first the default; one is ``"refuse"``.
    instead : str
        What the policy other than ``"refuse"`` does, for the refusal message.
    """

    analysis: str
    policies: tuple[str, ...]
    instead: str

    @property
    def other(self) -> str:
        """The policy a refusal suggests instead of ``"refuse"``."""
        return next(policy for policy in self.policies if policy != "refuse")


def check_policy(failed: str, policies: Sequence[str]) -> None:
    """``failed`` is one of ``policies``."""
    if failed not in policies:
        raise AnalysisError(f"failed = {failed!r}; allowed: {', '.join(policies)}")


def apply_failed_policy(
    policy: FailedPolicy, failed: str, results: xr.Dataset, bad: np.ndarray
) -> str:
    """The failed-run policy of an analysis, written once.

    Checks that ``failed`` is one of ``policy.policies``; when ``bad`` (:func:`failed_runs`)
    marks no run returns ''; otherwise describes the failed runs (:func:`describe_failed`)
    and, under ``"refuse"``, raises an :class:`AnalysisError` naming their number, samples
    and status and the policy to set instead. Under any other policy returns the
    description, for the method's own drop and :func:`note_dropped`.
    """
    check_policy(failed, policy.policies)
    if not bad.any():
        return ""
    described = describe_failed(results, bad)
    if failed == "refuse":
        raise AnalysisError(
            f"the {policy.analysis} analysis refuses failed runs: {described}. Fix them or set "
            f'analysis failed = "{policy.other}" ({policy.instead})'
        )
    return described


def note_dropped(policy: FailedPolicy, text: str, notes: list[str] | None = None) -> None:
    """Record what a policy dropped: append ``text`` to ``notes`` (the ``notes`` attribute of
    the result, when the method keeps one) and log it as a warning."""
    if notes is not None:
        notes.append(text)
    logger.warning("%s analysis: %s", policy.analysis, text)


def check_kind(design: Design, function: str, *kinds: str) -> None:
    """``design`` is of one of the design ``kinds`` that ``function`` analyses."""
    if design.kind not in kinds:
        raise AnalysisError(f"{function} needs a {' or '.join(kinds)} design, got {design.kind!r}")


def unsafe_runs(results: xr.Dataset) -> tuple[np.ndarray, str]:
    """The unsafe mask over ``sample`` and its criterion in words (see :data:`SAFE_VARIABLE`)."""
    if SAFE_VARIABLE in results.data_vars:
        return ~np.asarray(results[SAFE_VARIABLE].values, dtype=bool), "not safe"
    if UNSAFE_VARIABLE in results.data_vars:
        return np.asarray(results[UNSAFE_VARIABLE].values, dtype=bool), UNSAFE_VARIABLE
    raise AnalysisError(
        f"results hold neither {SAFE_VARIABLE!r} nor {UNSAFE_VARIABLE!r} to count unsafe runs"
    )


def select_outputs(results: xr.Dataset, outputs: Sequence[str] | None) -> list[str]:
    """The analysed outputs: ``outputs`` checked, or every float variable along ``sample``."""
    if outputs is None:
        chosen = [
            name
            for name, var in results.data_vars.items()
            if var.dims == ("sample",) and np.issubdtype(var.dtype, np.floating)
        ]
        if not chosen:
            raise AnalysisError("results hold no float variable along 'sample' to analyse")
        return chosen
    if isinstance(outputs, str):
        outputs = [outputs]
    chosen = list(outputs)
    for name in chosen:
        if name not in results.data_vars:
            raise AnalysisError(
                f"output {name!r} is not in the results; available: "
                f"{', '.join(map(str, results.data_vars))}"
            )
        if results[name].dims != ("sample",):
            raise AnalysisError(
                f"output {name!r} has dims {results[name].dims}, expected ('sample',)"
            )
    if not chosen:
        raise AnalysisError("give at least one output")
    return chosen


def check_results(design: Design, results: xr.Dataset) -> None:
    """``results`` are the runs of ``design``: as many, and the same factor values."""
    if "sample" not in results.dims:
        raise AnalysisError("results have no 'sample' dimension")
    n = results.sizes["sample"]
    if n != len(design.samples):
        raise AnalysisError(
            f"results have {n} samples but the {design.kind} design has {len(design.samples)} runs"
        )
    for name in design.samples.columns:
        if name in results.variables and results[name].dims == ("sample",):
            expected = design.samples[name].to_numpy()
            if expected.dtype.kind in "biuf":
                given = np.asarray(results[name].values, dtype=float)
                differ = ~np.isclose(given, expected, rtol=1e-12, atol=0.0)
            else:  # a solver option set per run (Design.run_options): its values as text
                given = np.asarray(results[name].values).astype(str)
                differ = given != expected.astype(str)
            if differ.any():
                first = int(np.flatnonzero(differ)[0])
                raise AnalysisError(
                    f"results do not belong to this design: {name!r} of sample "
                    f"{first} is {given[first]!r}, the design has "
                    f"{expected[first]!r}"
                )


def failed_runs(results: xr.Dataset, outputs: Sequence[str]) -> np.ndarray:
    """Boolean mask over ``sample``: status not ``"ok"`` or a non-finite value in ``outputs``."""
    bad = ~succeeded(results)
    for name in outputs:
        bad |= ~np.isfinite(np.asarray(results[name].values, dtype=float))
    return bad


def describe_failed(results: xr.Dataset, bad: np.ndarray) -> str:
    """``"3 of 320 runs failed (samples 3, 17, 40); status: ..."``."""
    indices = np.flatnonzero(bad)
    listed = ", ".join(str(i) for i in indices[:_MAX_LISTED])
    if indices.size > _MAX_LISTED:
        listed += f", ... ({indices.size - _MAX_LISTED} more)"
    text = f"{indices.size} of {bad.size} runs failed (samples {listed})"
    if "status" in results.variables:
        reasons = sorted(set(np.asarray(results["status"].values).astype(str)[indices]) - {"ok"})
        if reasons:
            text += f"; status: {'; '.join(reasons[:5])}"
    return text


def index_list(mask: np.ndarray) -> str:
    """The positions of ``mask``, comma-separated (the ``failed_samples`` attribute)."""
    return ", ".join(str(i) for i in np.flatnonzero(mask))


def output_coords(results: xr.Dataset, outputs: Sequence[str]) -> dict[str, Any]:
    """The ``output`` coordinate with the unit and meaning of each output."""
    units = [str(results[name].attrs.get("units", "")) for name in outputs]
    names = [str(results[name].attrs.get("long_name", name)) for name in outputs]
    return {
        "output": ("output", list(outputs), {"long_name": "analysed output"}),
        "output_units": ("output", units, {"long_name": "unit of each output"}),
        "output_long_name": ("output", names, {"long_name": "meaning of each output"}),
    }


def output_unit(results: xr.Dataset, outputs: Sequence[str]) -> str:
    """The common unit of ``outputs``, or a pointer to the per-output units."""
    units = {str(results[name].attrs.get("units", "")) for name in outputs}
    return units.pop() if len(units) == 1 else "see output_units"


def factor_coords(design: Design) -> dict[str, Any]:
    """The ``factor`` coordinate of a Morris or Sobol' design: its groups and their members."""
    groups = design.settings["groups"]
    members = design.settings["members"]
    return {
        "factor": ("factor", list(groups), {"long_name": "factor or group of factors"}),
        "factor_members": (
            "factor",
            [", ".join(members[g]) for g in groups],
            {"long_name": "factors of each group"},
        ),
    }


def labelled_variable(dims: tuple[str, ...], data: Any, units: str, long_name: str) -> xr.Variable:
    """An ``xarray.Variable`` with its ``units`` and ``long_name``."""
    return xr.Variable(dims, np.asarray(data), {"units": units, "long_name": long_name})


def acceptance_check_names(results: xr.Dataset) -> list[str]:
    """The acceptance checks in ``results`` (``margin_<k>`` and ``pass_<k>``), in the order of
    the check table of their ``criteria`` (rig R1.5: R4.3's, or E8's under "engineering";
    :func:`~recoil_uq.model.metrics.checks_of`); for results without the attribute, the table
    with the most checks in them."""
    criteria = results.attrs.get("criteria")
    tables = [checks_of(criteria)] if criteria in CHECK_TABLES else list(CHECK_TABLES.values())
    found = [[k for k in t if f"margin_{k}" in results and f"pass_{k}" in results] for t in tables]
    return max(found, key=len)


def margin_scales(
    results: xr.Dataset, checks: Sequence[str], override: Mapping[str, float]
) -> tuple[np.ndarray, list[str]]:
    """Normalisation scale ``s_k`` of each check in each run, (sample, check), and what it is,
    in words, per check: the check's ``|limit|`` when it is not 0; for a limit of 0 (the
    tension checks: 0 N) the largest ``|limit|`` of the run's other checks in the same unit
    (for the forces: the dynamic tension limit); 1 in the check's unit if there is none;
    ``override`` gives ``s_k`` of the named checks [unit of the margin]. A normalised margin
    ``margin_k / s_k`` of 0.2 reads "20 % of the limit left"."""
    n = results.sizes["sample"]
    units = [str(results[f"margin_{k}"].attrs.get("units", "")) for k in checks]
    limits = np.column_stack(
        [
            np.abs(np.asarray(results[f"limit_{k}"].values, dtype=float))
            if f"limit_{k}" in results
            else np.zeros(n)
            for k in checks
        ]
    ).reshape(n, len(checks))
    limits = np.where(np.isfinite(limits), limits, 0.0)
    scales, words = limits.copy(), []
    for j, k in enumerate(checks):
        if k in override:
            scales[:, j] = override[k]
            words.append(f"{override[k]:g} {units[j]}".strip())
            continue
        same = [i for i, u in enumerate(units) if u == units[j]]
        largest = np.asarray(same)[np.argmax(limits[:, same], axis=1)]
        fallback = limits[np.arange(n), largest]
        scales[:, j] = np.where(
            limits[:, j] > 0, limits[:, j], np.where(fallback > 0, fallback, 1.0)
        )
        if n == 0 or limits[0, j] > 0:
            words.append("its limit")
        elif fallback[0] > 0:
            words.append(f"the {checks[int(largest[0])]} limit")
        else:
            words.append(f"1 {units[j]}".strip())
    return scales, words


def acceptance_runs(
    policy: FailedPolicy, failed: str, results: xr.Dataset, counted: str
) -> tuple[list[str], np.ndarray]:
    """The acceptance checks of ``results`` (:func:`acceptance_check_names`; none: an
    :class:`AnalysisError`) and the runs that did not run (``status`` not "ok"), under the
    failed-run ``policy``: refused, or noted with what the analysis does with them
    (``counted``). A NaN margin of a run that ran is its check's verdict, not a failed run
    (rig R4.3: a NaN value fails its check; ``settled_lock`` not applicable passes)."""
    checks = acceptance_check_names(results)
    if not checks:
        raise AnalysisError(
            "the results hold no acceptance checks (margin_<k>, pass_<k>): "
            'run the study with formulation = "force_balance"'
        )
    bad = ~succeeded(results)
    described = apply_failed_policy(policy, failed, results, bad)
    if described:
        note_dropped(policy, f"{described}; {counted}")
    return checks, bad
