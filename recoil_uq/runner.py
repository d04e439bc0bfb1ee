"""Chunked, parallel, resumable evaluation of a design (the only module that imports joblib).

The rows of a design are cut into fixed chunks, chunk ``k`` holding rows
``[k * chunk_size, (k + 1) * chunk_size)``. Each chunk is evaluated by *one* call of the
(vectorised) model, in parallel with joblib, and written by the driver process to
``chunk_dir/chunk_<k>.nc`` as soon as it is done (atomically, see :mod:`recoil_uq.store`).
Each chunk file records in its attributes the fingerprint of the design it belongs to
(:func:`design_fingerprint`), its index and the chunk size.

Running again resumes: a chunk file that is readable and belongs to the same design, chunk
size and index is reused; a missing chunk is computed; an unreadable (for example truncated)
chunk or one of another design is recomputed with a :class:`StaleChunkWarning`. The result is
the same whether a run was interrupted or not, and whatever ``n_jobs`` is: every chunk goes
through its file before the chunks are concatenated.
"""

from __future__ import annotations

import hashlib
import json
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterator

import numpy as np
import pandas as pd
import xarray as xr
from joblib import Parallel, delayed
from tqdm import tqdm

from . import store

__all__ = ["run_samples", "check_run_options", "design_fingerprint", "scan_chunks",
           "chunk_path", "ChunkInfo", "StaleChunkWarning", "SAMPLE_DIM"]

#: The dimension along which samples run, in every dataset of the engine.
SAMPLE_DIM = "sample"

_CHUNK_GLOB = "chunk_*.nc"
_TEMPORARY_GLOB = ".chunk_*"
_CHUNK_ATTRS = ("chunk_fingerprint", "chunk_index", "chunk_size", "chunk_start", "chunk_stop")

Evaluate = Callable[[pd.DataFrame], xr.Dataset]


class StaleChunkWarning(UserWarning):
    """A chunk file on disk could not be reused (unreadable or of another design)."""


@dataclass(frozen=True)
class ChunkInfo:
    """What a chunk file says about itself; ``fingerprint`` is None when it is unreadable."""

    index: int
    path: Path
    fingerprint: "str | None"
    chunk_size: "int | None"


def chunk_path(chunk_dir: "str | Path", index: int) -> Path:
    """Path of chunk ``index`` in ``chunk_dir``."""
    return Path(chunk_dir) / f"chunk_{index:06d}.nc"


def design_fingerprint(samples: pd.DataFrame, key: str = "") -> str:
    """SHA-256 (hex) of the design's columns, dtypes and values, and of ``key``.

    ``key`` stands for everything else that decides the results (the model and its options):
    two runs share chunks only when both the samples and the key are the same.
    """
    digest = hashlib.sha256()
    header = {"columns": [str(c) for c in samples.columns],
              "dtypes": [str(t) for t in samples.dtypes], "rows": len(samples), "key": key}
    digest.update(json.dumps(header, sort_keys=True).encode("utf-8"))
    for column in samples.columns:
        values = samples[column].to_numpy()
        if values.dtype.kind in "biuf":
            digest.update(np.ascontiguousarray(values).tobytes())
        else:
            digest.update("\x1f".join(map(str, values)).encode("utf-8"))
    return digest.hexdigest()


def scan_chunks(chunk_dir: "str | Path") -> list[ChunkInfo]:
    """The chunk files in ``chunk_dir`` (reading their attributes only), by index."""
    infos = []
    for path in store.list_files(chunk_dir, _CHUNK_GLOB):
        try:
            index = int(path.stem.removeprefix("chunk_"))
        except ValueError:
            continue  # not a name this module writes
        try:
            attrs = store.load_attrs(path)
            infos.append(ChunkInfo(index, path, str(attrs["chunk_fingerprint"]),
                                   int(attrs["chunk_size"])))
        except (OSError, ValueError, KeyError):
            infos.append(ChunkInfo(index, path, None, None))
    return sorted(infos, key=lambda info: info.index)


def run_samples(samples: pd.DataFrame, evaluate: Evaluate, *, chunk_dir: "str | Path",
                chunk_size: int, n_jobs: "int | None" = 1, progress: bool = True,
                backend: "str | None" = None, key: str = "") -> xr.Dataset:
    """Evaluate every row of ``samples`` in chunks, in parallel, resuming from ``chunk_dir``.

    Parameters
    ----------
    samples
        The design, one row per run. Rows are numbered 0..N-1 by position (the index is
        ignored); each chunk reaches ``evaluate`` as its own DataFrame with a fresh index.
    evaluate
        ``evaluate(chunk) -> xarray.Dataset`` with dimension ``sample`` of ``len(chunk)``,
        in the order of the rows. It must be picklable for process backends: a module-level
        function, or a ``functools.partial`` of one with its options.
    chunk_dir
        Directory of the chunk files (created when missing).
    chunk_size
        Rows per chunk (the last chunk may be shorter). Resuming reuses chunks only of the
        same chunk size.
    n_jobs, backend
        As in :class:`joblib.Parallel` (``n_jobs=-1``: all cores; ``backend=None``: loky).
    progress
        Show a progress bar on stderr (only when stderr is a terminal).
    key
        Identifies the model and its options in the fingerprint (:func:`design_fingerprint`).

    Returns
    -------
    xarray.Dataset
        The chunks concatenated along ``sample``, with coordinate ``sample`` = 0..N-1, the
        attributes of ``evaluate``'s datasets and ``design_fingerprint``.
    """
    n_samples = _check_arguments(samples, evaluate, chunk_size, n_jobs)
    fingerprint = design_fingerprint(samples, key)
    chunk_dir = store.ensure_directory(chunk_dir)
    store.remove_files(p for p in store.list_files(chunk_dir, _TEMPORARY_GLOB)
                       if store.is_temporary(p))
    bounds = [(start, min(start + chunk_size, n_samples))
              for start in range(0, n_samples, chunk_size)]
    todo = [k for k, (start, stop) in enumerate(bounds)
            if not _reusable(chunk_path(chunk_dir, k), fingerprint, k, chunk_size, stop - start)]
    done = n_samples - sum(bounds[k][1] - bounds[k][0] for k in todo)

    tasks = (delayed(_evaluate_chunk)(evaluate, k,
                                      samples.iloc[bounds[k][0]:bounds[k][1]]
                                      .reset_index(drop=True))
             for k in todo)
    with tqdm(total=n_samples, initial=done, unit="sample", file=sys.stderr,
              disable=not (progress and _is_terminal(sys.stderr)), dynamic_ncols=True) as bar:
        if todo:
            parallel = Parallel(n_jobs=n_jobs, backend=backend, return_as="generator_unordered")
            for k, result in parallel(tasks):
                start, stop = bounds[k]
                stamped = result.assign_coords({SAMPLE_DIM: np.arange(start, stop)})
                stamped.attrs.update(chunk_fingerprint=fingerprint, chunk_index=k,
                                     chunk_size=chunk_size, chunk_start=start, chunk_stop=stop)
                store.save_dataset(stamped, chunk_path(chunk_dir, k))
                del result, stamped  # the chunk lives on disk now
                bar.update(stop - start)
    return _combine((chunk_path(chunk_dir, k) for k in range(len(bounds))), fingerprint)


def check_run_options(chunk_size: Any, n_jobs: Any) -> None:
    """Raise ``ValueError`` for a ``chunk_size`` or ``n_jobs`` that :func:`run_samples` refuses."""
    def integer(value: Any) -> bool:
        return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))

    if not integer(chunk_size) or chunk_size < 1:
        raise ValueError(f"chunk_size: {chunk_size!r}: allowed: an integer >= 1")
    if n_jobs is not None and (not integer(n_jobs) or n_jobs == 0):
        raise ValueError(f"n_jobs: {n_jobs!r}: allowed: a non-zero integer (1: serial, "
                         "-1: all cores, -2: all but one) or None")


def _check_arguments(samples: Any, evaluate: Any, chunk_size: Any, n_jobs: Any) -> int:
    if not isinstance(samples, pd.DataFrame):
        raise TypeError(f"samples must be a pandas DataFrame, got {type(samples).__name__}")
    if len(samples) == 0:
        raise ValueError("samples is empty: give at least one row")
    if not callable(evaluate):
        raise TypeError(f"evaluate must be callable, got {type(evaluate).__name__}")
    check_run_options(chunk_size, n_jobs)
    return len(samples)


def _is_terminal(stream: Any) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


def _evaluate_chunk(evaluate: Evaluate, index: int, chunk: pd.DataFrame
                    ) -> tuple[int, xr.Dataset]:
    """Worker side: one model call on one chunk."""
    result = evaluate(chunk)
    if not isinstance(result, xr.Dataset):
        raise TypeError(f"evaluate returned {type(result).__name__} for chunk {index}, "
                        "expected an xarray.Dataset")
    if result.sizes.get(SAMPLE_DIM) != len(chunk):
        raise ValueError(f"evaluate returned {result.sizes.get(SAMPLE_DIM)} samples along "
                         f"{SAMPLE_DIM!r} for chunk {index} of {len(chunk)} rows")
    return index, result


def _reusable(path: Path, fingerprint: str, index: int, chunk_size: int, n_rows: int) -> bool:
    """True when ``path`` holds this very chunk, readable; warn when it exists but does not."""
    if not path.exists():
        return False
    try:
        chunk = store.load_dataset(path)
    except (OSError, ValueError) as error:
        warnings.warn(f"{path}: unreadable chunk ({error}); recomputing it",
                      StaleChunkWarning, stacklevel=3)
        return False
    expected = {"chunk_fingerprint": fingerprint, "chunk_index": index,
                "chunk_size": chunk_size, SAMPLE_DIM: n_rows}
    found = {name: chunk.attrs.get(name) for name in expected}
    found[SAMPLE_DIM] = chunk.sizes.get(SAMPLE_DIM)
    if found != expected:
        differences = ", ".join(f"{name} {found[name]!s:.16} (expected {expected[name]!s:.16})"
                                for name in expected if found[name] != expected[name])
        warnings.warn(f"{path}: chunk of another design or chunk size: {differences}; "
                      "recomputing it", StaleChunkWarning, stacklevel=3)
        return False
    return True


def _combine(paths: Iterator[Path], fingerprint: str) -> xr.Dataset:
    chunks = [store.load_dataset(path) for path in paths]
    combined = xr.concat(chunks, dim=SAMPLE_DIM, data_vars="minimal", coords="minimal",
                         compat="equals", join="exact", combine_attrs="drop_conflicts")
    for name in _CHUNK_ATTRS:
        combined.attrs.pop(name, None)
    combined.attrs["design_fingerprint"] = fingerprint
    return combined
