"""A study from its file to stored results and indices: validate, sample, run, store, analyse.

Layout of an output directory ``OUT``::

    OUT/chunks/chunk_000000.nc ...   results of each chunk of runs (kept for resuming)
    OUT/results.nc                   every run: factors as coordinates, metrics, status,
                                     provenance attributes (study text, seed, versions, ...)
    OUT/indices.nc                   the analysis (recoil_uq.study.analysis.analyze): sensitivity
                                     indices, statistics, or the sweep / grid tables
                                     (OUT/settings.nc for a settings study, analysis_file)
    OUT/convergence.nc               Sobol' studies: S1, ST and their intervals on every
                                     power-of-two prefix N of the design
                                     (recoil_uq.study.convergence.sobol_convergence)
    OUT/regional.nc                  uncertainty studies with analysis.rsa or .delta:
                                     regional sensitivity of pass/fail and delta indices
    OUT/study.toml                   a copy of the study file

Everything that can be checked is checked before anything is written: the study file, the
options, and that ``OUT`` does not hold chunks or results of a different study. A failed or
interrupted run destroys nothing: chunks already finished stay and the next run resumes from
them; ``results.nc`` and ``indices.nc`` are replaced (atomically) only at the end of a
successful run.
"""

from __future__ import annotations

import contextlib
import functools
import json
import logging
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from recoil_uq._version import __version__
from recoil_uq.errors import StudyError
from recoil_uq.model.factors import FACTORS, study_range_note
from recoil_uq.model.guards import within_study
from recoil_uq.model.kernel import warm_up as warm_up_kernel
from recoil_uq.model.solver import simulate
from recoil_uq.study import runner, store
from recoil_uq.study.analysis import delta_indices, regional_sensitivity
from recoil_uq.study.convergence import StopRule
from recoil_uq.study.designs import Design
from recoil_uq.study.folder import unfinished_run
from recoil_uq.study.kinds import INDICES_FILE, KINDS, kind_of
from recoil_uq.study.parser import load_study, parse_study
from recoil_uq.study.plan import build_design, design_estimate
from recoil_uq.study.run_options import evaluate_with_run_options
from recoil_uq.study.study_file import Study

__all__ = [
    "run_study",
    "analyze_dir",
    "analysis_file",
    "load_results",
    "check_same_study",
    "ANALYSIS_FILES",
    "stored_design_settings",
    "RunResult",
    "RunError",
    "RESULTS_FILE",
    "INDICES_FILE",
    "CONVERGENCE_FILE",
    "REGIONAL_FILE",
    "STUDY_FILE",
    "CHUNK_DIR",
]

#: The logger of the study layer's notes.
logger = logging.getLogger("recoil_uq.study")

RESULTS_FILE = "results.nc"
CONVERGENCE_FILE = "convergence.nc"
REGIONAL_FILE = "regional.nc"
STUDY_FILE = "study.toml"
CHUNK_DIR = "chunks"


def analysis_file(kind: str) -> str:
    """Name of the analysis file of a study of design ``kind`` in its output directory
    (``indices.nc`` unless the kind's record names another; also for a kind unknown here)."""
    return KINDS[kind].analysis_file if kind in KINDS else INDICES_FILE


#: What the holder of an output folder's lock does (:func:`recoil_uq.study.store.locked`).
_LOCKED = (
    "another recoil-uq run is writing into this folder; wait for it to end (or stop it), "
    "or choose another --out"
)


class RunError(StudyError):
    """An output directory or option that a run cannot use (checked before any work)."""


@dataclass(frozen=True)
class RunResult:
    """What :func:`run_study` / :func:`analyze_dir` produced."""

    out_dir: Path
    results_path: Path
    indices_path: Path
    results: xr.Dataset
    indices: xr.Dataset
    chunk_size: int | None = None  # None for analyze_dir
    convergence: xr.Dataset | None = None  # Sobol' studies only
    regional: xr.Dataset | None = None  # uncertainty studies asking for rsa or delta


def run_study(
    study_path: str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    *,
    n_jobs: int | None = 1,
    chunk_size: int | None = None,
    fresh: bool = False,
    progress: bool = True,
    backend: str | None = None,
    scheduler: str | os.PathLike[str] | Any = None,
    force: bool = False,
) -> RunResult:
    """Run (or resume) the study in ``study_path`` into ``out_dir`` and analyse it.

    Parameters
    ----------
    study_path
        TOML study file (``docs/studies.md``).
    out_dir
        Output directory (created); see the module docstring for its layout.
    n_jobs
        Parallel worker processes, as in joblib (-1: all cores); with ``backend="dask"`` and
        no ``scheduler``, the worker processes of the local dask cluster.
    chunk_size
        Runs per chunk; default: that of the chunks already in ``out_dir`` when resuming,
        else the study's ``chunk_size``.
    fresh
        Discard the chunks already in ``out_dir`` (after all checks passed) instead of
        resuming from them.
    progress
        Progress bar on stderr (when it is a terminal).
    backend
        ``"loky"`` (default): joblib processes on this machine; ``"dask"``: a
        dask.distributed cluster (``docs/distributed.md``), results identical bit for bit.
    scheduler
        With ``backend="dask"``: the address (``tcp://host:8786``) or scheduler file of a
        running dask scheduler, or a ``distributed.Client``; default: a LocalCluster of
        ``n_jobs`` processes started for the run. The scheduler is reached (and must have a
        worker) before anything is written.
    force
        Run a design above the work caps (:mod:`recoil_uq.model.guards`: runs, steps per
        run, memory), as ``[study] force = true`` does; else such a study is refused before
        anything is built, in one line with its estimate.

    Raises
    ------
    StudyError
        The study file is invalid.
    RunError
        A bad option, a dask scheduler that cannot be reached, or ``out_dir`` holds the
        chunks or results of a different study (pass ``fresh=True``) or of another chunk size.
    """
    study = load_study(study_path)
    try:
        runner.check_run_options(
            study.chunk_size if chunk_size is None else chunk_size, n_jobs, backend, scheduler
        )
    except ValueError as error:
        raise _option_error(error) from None
    force = bool(force) or study.force
    design = build_design(study, force=force)
    note = study_range_note({name: design.samples[name].to_numpy() for name in design.samples})
    if note is not None:  # a distribution's tail: said once here, not by every chunk
        logger.warning("%s: the design: %s", study.source, note)
    options = study.solver_options
    key = _model_key(options)
    fingerprint = runner.design_fingerprint(design.samples, key)

    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise RunError(f"{out_dir}: --out exists and is not a directory")
    chunk_dir = out_dir / CHUNK_DIR
    chunks = runner.scan_chunks(chunk_dir)
    if not fresh:
        _refuse_foreign(out_dir, chunks, fingerprint)
    chunk_size = _resolve_chunk_size(chunk_dir, chunks, fingerprint, chunk_size, study, fresh)
    estimate = design_estimate(study)
    logger.info(
        "%s: a %s design of %d runs in %d chunks of %d%s",
        study.source,
        design.kind,
        len(design),
        len(runner.chunk_bounds(len(design), chunk_size)),
        chunk_size,
        ""
        if estimate is None
        else f", {estimate.steps_per_run:,} steps per run, about "
        f"{estimate.memory / 2**20:.3g} MiB in memory{' (forced)' if force else ''}",
    )

    with contextlib.ExitStack() as stack:
        opened = backend
        if scheduler is not None:  # reach the scheduler (and a worker) before writing
            try:
                opened = stack.enter_context(
                    runner.open_backend(backend, n_jobs=n_jobs, scheduler=scheduler)
                )
            except ValueError as error:
                raise _option_error(error) from None
        # All checks passed: from here on, work, holding the folder's lock (a second run
        # on it is refused). (A local dask cluster starts only when there are chunks to
        # compute.) The copy of the study comes first: an interrupted folder names it.
        stack.enter_context(store.locked(out_dir, what=_LOCKED))
        store.ensure_directory(chunk_dir)
        store.check_writable(out_dir, chunk_dir, advice="make it writable or choose another --out")
        _remove_temporaries(out_dir)
        store.ensure_text(study.text, out_dir / STUDY_FILE)
        if fresh:
            store.remove_files(info.path for info in chunks)
        # compiled (or loaded from its cache) here, once, not in every worker at once
        warm_up_kernel()
        evaluate = functools.partial(within_study, simulate, force=force, **options)
        if design.run_options:  # one model call per combination of the per-run options
            evaluate = functools.partial(
                evaluate_with_run_options, evaluate=evaluate, columns=design.run_options
            )
        run = functools.partial(
            runner.run_samples,
            evaluate=evaluate,
            chunk_dir=chunk_dir,
            chunk_size=chunk_size,
            n_jobs=n_jobs,
            progress=progress,
            backend=opened,
            key=key,
            fingerprint=fingerprint,
        )
        design, results, indices = _run_stages(study, design, run, force)
        results_path = store.save_dataset(results, out_dir / RESULTS_FILE)
        indices, indices_path, extra = _analyse(design, results, study, out_dir, indices)
    return RunResult(out_dir, results_path, indices_path, results, indices, chunk_size, **extra)


def load_results(out_dir: str | os.PathLike[str]) -> xr.Dataset:
    """``out_dir/results.nc`` of a ``recoil-uq run``; a one-line :class:`RunError` when it
    is missing, unreadable or not a run's results (no ``study_text``)."""
    path = Path(out_dir) / RESULTS_FILE
    if not path.is_file():
        raise RunError(
            unfinished_run(out_dir, study_file=STUDY_FILE, chunk_dir=CHUNK_DIR)
            or f"{path}: no results file; run the study first "
            f"(recoil-uq run STUDY.toml --out {out_dir})"
        )
    try:
        results = store.load_dataset(path)
    except (OSError, ValueError) as error:
        raise RunError(f"{path}: cannot read the results file ({error})") from None
    if "study_text" not in results.attrs:
        raise RunError(f"{path}: study_text: missing: not a results file of recoil-uq run")
    return results


def check_same_study(out_dir: str | os.PathLike[str], results: xr.Dataset) -> None:
    """Refuse a folder whose analysis files (:data:`ANALYSIS_FILES`) are not of the study of
    its ``results.nc`` (``results``): a one-line :class:`RunError` naming both files when a
    ``design_fingerprint`` differs. A file without one (written before it existed) or that
    cannot be read (its reader says so) is let through."""
    out_dir = Path(out_dir)
    ours = results.attrs.get("design_fingerprint")
    if not isinstance(ours, str) or not ours:
        return
    for name in ANALYSIS_FILES:
        path = out_dir / name
        if not path.is_file():
            continue
        try:
            theirs = store.load_attrs(path).get("design_fingerprint")
        except (OSError, ValueError):
            continue
        if isinstance(theirs, str) and theirs and theirs != ours:
            raise RunError(
                f"{path}: of another study than {out_dir / RESULTS_FILE} (design_fingerprint "
                f"{theirs[:12]}... against {ours[:12]}...); remove it (`recoil-uq analyze "
                f"{out_dir}` writes it again from {RESULTS_FILE}), or run the study again "
                "into another folder"
            )


def stored_design_settings(attrs: Mapping[str, Any]) -> dict[str, Any]:
    """The ``design_settings`` JSON attribute of a results file, decoded ({} when absent)."""
    text = attrs.get("design_settings", "")
    return json.loads(text) if isinstance(text, str) and text else {}


def analyze_dir(out_dir: str | os.PathLike[str]) -> RunResult:
    """Analyse ``out_dir/results.nc`` again (for example after a change of the analysis code)
    and write ``out_dir/indices.nc``. The study is the one stored in the results file."""
    out_dir = Path(out_dir)
    results_path = out_dir / RESULTS_FILE
    results = load_results(out_dir)
    check_same_study(out_dir, results)
    store.check_writable(out_dir)  # before the analysis, not after it
    study = parse_study(results.attrs["study_text"], source=f"{results_path}:study_text")
    n = None
    if kind_of(study.kind).resizable:  # the n the run reached (design.stop may double it)
        n = int(stored_design_settings(results.attrs).get("n", study.design_options["n"]))
    design = build_design(study, n=n, force=True)  # it was run: its size was allowed
    if results.sizes.get(runner.SAMPLE_DIM) != len(design) or not all(
        name in results.coords
        and np.array_equal(results[name].values, design.samples[name].to_numpy())
        for name in design.samples.columns
    ):
        raise RunError(
            f"{results_path}: the stored runs differ from the design that the "
            "stored study gives now (another recoil_uq or SALib version?); rerun "
            "the study with --fresh"
        )
    indices, indices_path, extra = _analyse(design, results, study, out_dir)
    return RunResult(out_dir, results_path, indices_path, results, indices, **extra)


# --------------------------------------------------------------------------------------------


def _option_error(error: ValueError) -> RunError:
    """``"n_jobs: 0: allowed ..."`` of the runner as the command-line option ``--n-jobs``."""
    option, _, problem = str(error).partition(":")
    return RunError(f"--{option.replace('_', '-')}:{problem}")


def _remove_temporaries(out_dir: Path) -> None:
    """Delete the temporaries that a killed run left beside results.nc, indices.nc and
    study.toml (the chunks' own are the runner's). The files they were to replace are
    intact: writes are atomic."""
    ours = tuple(
        f".{name}."
        for name in dict.fromkeys(
            (
                RESULTS_FILE,
                INDICES_FILE,
                *(kind.analysis_file for kind in KINDS.values()),
                CONVERGENCE_FILE,
                REGIONAL_FILE,
                STUDY_FILE,
            )
        )
    )
    store.remove_files(
        path
        for path in store.list_files(out_dir, ".*")
        if store.is_temporary(path) and path.name.startswith(ours)
    )


def _model_key(solver_options: dict[str, Any]) -> str:
    """What besides the samples decides the results: solver options and code version."""

    return json.dumps(
        {
            "model": "recoil_uq.simulate",
            "recoil_uq_version": __version__,
            "solver_options": solver_options,
        },
        sort_keys=True,
    )


def _refuse_foreign(out_dir: Path, chunks: list[runner.ChunkInfo], fingerprint: str) -> None:
    foreign = [info for info in chunks if info.fingerprint not in (None, fingerprint)]
    if foreign:
        raise RunError(
            f"{out_dir / CHUNK_DIR}: holds {len(foreign)} chunk(s) of a different "
            "study, design, solver options or recoil_uq version (e.g. "
            f"{foreign[0].path.name}); pass --fresh to discard them, or choose "
            "another --out"
        )
    results_path = out_dir / RESULTS_FILE
    if results_path.is_file():
        try:
            stored = store.load_attrs(results_path).get("design_fingerprint")
        except (OSError, ValueError):
            stored = None  # unreadable: a run replaces it
        if stored is not None and stored != fingerprint:
            raise RunError(
                f"{results_path}: holds the results of a different study, design, "
                "solver options or recoil_uq version; pass --fresh to replace "
                "them, or choose another --out"
            )


def _resolve_chunk_size(
    chunk_dir: Path,
    chunks: list[runner.ChunkInfo],
    fingerprint: str,
    requested: int | None,
    study: Study,
    fresh: bool,
) -> int:
    sizes = sorted({info.chunk_size for info in chunks if info.fingerprint == fingerprint})
    if fresh or not sizes:
        return study.chunk_size if requested is None else requested
    if requested is None and len(sizes) == 1:
        return sizes[0]
    if requested is not None and sizes == [requested]:
        return requested
    asked = study.chunk_size if requested is None else requested
    raise RunError(
        f"{chunk_dir}: --chunk-size: {asked}: the chunks there were written with "
        f"chunk size {', '.join(map(str, sizes))}; resume with that --chunk-size, "
        "or pass --fresh to start over"
    )


def _with_design(results: xr.Dataset, design: Design, study: Study) -> xr.Dataset:
    """The run's results with the design's factor values and the provenance attributes."""
    coords = {}
    for name in design.samples.columns:
        attrs = {"units": design.units.get(name, "")}
        if name in FACTORS:
            attrs["long_name"] = FACTORS[name].long_name
        coords[name] = (runner.SAMPLE_DIM, design.samples[name].to_numpy(), attrs)
    results = results.assign_coords(coords)
    provenance = store.provenance_attrs(
        study_text=study.text,
        seed=study.seed,
        solver_options=study.solver_options,
        design_kind=design.kind,
        factor_units=design.units,
    )
    results.attrs.update(
        store.cf_attrs(
            title=f"recoil_uq results of study {study.name!r}: {len(design)} runs of a "
            f"{design.kind} design",
            history=f"recoil-uq run {study.source}: {len(design)} runs",
            source=str(results.attrs.get("model", "")),
            created=provenance["created"],
        ),
        **provenance,
    )
    results.attrs.update(
        study_name=study.name,
        study_source=study.source,
        design_settings=json.dumps(design.settings, sort_keys=True),
        design_factors=json.dumps(list(design.factors)),
    )
    if design.run_options:  # the columns that are solver options, for solving a run again
        results.attrs["run_options"] = json.dumps(list(design.run_options))
    return results


def _stop_rule(study: Study) -> StopRule | None:
    options = study.design_options
    if "stop_ci_width" not in options:
        return None
    return StopRule(options["stop_ci_width"], options["stop_max_n"])


def _run_stages(
    study: Study, design: Design, run: Any, force: bool = False
) -> tuple[Design, xr.Dataset, xr.Dataset | None]:
    """Run the design (``run(samples, breaks=...)``: :func:`runner.run_samples` with its
    options) and, under ``design.stop``, double N until the stop rule holds; returns the
    final design, its results and, under ``design.stop``, the indices the rule read.

    Each stage extends the same scrambled Sobol' sequence: its first rows are the previous
    stage's design (checked here, bit for bit), and the chunks never straddle the end of a
    stage, so every finished chunk stays valid and is reused. The decisions depend only on
    the results, so an interrupted study, run again, takes the same stages.
    """
    rule = _stop_rule(study)
    if rule is None:
        return design, _with_design(run(design.samples), design, study), None
    stages = [int(design.settings["n"])]
    first_rows = len(design)
    while True:
        breaks = [first_rows * 2**k for k in range(len(stages))]
        results = _with_design(run(design.samples, breaks=breaks), design, study)
        indices = kind_of(design.kind).analyse(
            design, results, outputs=study.outputs, **study.analysis_options
        )
        reason = rule.reason(indices, stages[-1])
        if reason is not None:
            results.attrs.update(rule.attrs(indices, stages[-1], reason, stages))
            return design, results, indices
        longer = build_design(study, n=2 * stages[-1], force=force)
        if not longer.samples.iloc[: len(design)].equals(design.samples):
            raise RunError(
                f"{study.source}: design.stop: the design at n = {2 * stages[-1]} "
                f"does not extend the one at n = {stages[-1]} (another SALib or "
                "scipy?); automatic stopping needs nested Sobol' designs"
            )
        design = longer
        stages.append(2 * stages[-1])


def _analyse(
    design: Design,
    results: xr.Dataset,
    study: Study,
    out_dir: Path,
    indices: xr.Dataset | None = None,
) -> tuple[xr.Dataset, Path, dict[str, xr.Dataset]]:
    """indices.nc (``indices`` when the stop rule already computed them) and, after it,
    convergence.nc (Sobol') or regional.nc (uncertainty studies asking for rsa or delta);
    returns the extra datasets by RunResult field."""
    kind = kind_of(design.kind)
    if indices is None:
        indices = kind.analyse(design, results, outputs=study.outputs, **study.analysis_options)
    provenance = {
        name: value
        for name, value in results.attrs.items()
        if name in _INDICES_PROVENANCE or name.startswith("stop_")
    }
    stamp = {"results_created": results.attrs.get("created", ""), "created": store.utc_timestamp()}

    def described(file: str) -> dict[str, str]:  # the CF attributes of an analysis file
        return store.cf_attrs(
            title=f"recoil_uq analysis ({file}) of study {study.name!r}, a {design.kind} design",
            history=f"analysis of {RESULTS_FILE} ({len(design)} runs) into {file}",
            source=str(results.attrs.get("model", "")),
            created=stamp["created"],
        )

    indices = indices.assign_attrs(provenance, **stamp, **described(kind.analysis_file))
    indices_path = store.save_dataset(indices, out_dir / kind.analysis_file)
    extra = {}
    if kind.convergence is not None:
        extra["convergence"] = kind.convergence(
            design, results, study.outputs, **study.analysis_options
        )
    regional = study.regional_options
    if regional.get("rsa") or regional.get("delta"):
        extra["regional"] = _regional(design, results, study)
    for name, ds in extra.items():
        extra[name] = ds.assign_attrs(provenance, **stamp, **described(_EXTRA_FILES[name]))
        store.save_dataset(extra[name], out_dir / _EXTRA_FILES[name])
    return indices, indices_path, extra


def _regional(design: Design, results: xr.Dataset, study: Study) -> xr.Dataset:
    """RSA of the pass/fail outcome and delta indices of the outputs, one dataset."""
    options, analysis = study.regional_options, study.analysis_options
    parts = []
    if options["rsa"]:
        parts.append(
            regional_sensitivity(
                design,
                results,
                options["rsa_output"],
                threshold=options["rsa_threshold"],
                unsafe=options["rsa_unsafe"],
                bins=options["rsa_bins"],
                failed=analysis["failed"],
            )
        )
    if options["delta"]:
        parts.append(
            delta_indices(
                design,
                results,
                study.outputs,
                num_resamples=options["delta_resamples"],
                conf_level=analysis["conf_level"],
                failed=analysis["failed"],
                seed=options["seed"],
            )
        )
    return xr.merge(parts, compat="equals", join="exact", combine_attrs="no_conflicts")


_EXTRA_FILES = {"convergence": CONVERGENCE_FILE, "regional": REGIONAL_FILE}
#: The analysis files of a folder, beside its results.nc.
ANALYSIS_FILES = tuple(
    dict.fromkeys(
        (INDICES_FILE, *(kind.analysis_file for kind in KINDS.values()), *_EXTRA_FILES.values())
    )
)
_INDICES_PROVENANCE = (
    "recoil_uq_version",
    "study_name",
    "study_text",
    "study_sha256",
    "seed",
    "design_kind",
    "design_fingerprint",
    "solver_options",
    "factor_units",
)
