"""Chunked, parallel, resumable evaluation of a design (the only module that imports joblib).

The rows of a design are cut into fixed chunks, chunk ``k`` holding rows
``[k * chunk_size, (k + 1) * chunk_size)``. Each chunk is evaluated by *one* call of the
(vectorised) model, in parallel with joblib, and written by the driver process to
``chunk_dir/chunk_<k>.nc`` as soon as it is done (atomically, see :mod:`recoil_uq.study.store`).
Each chunk file records in its attributes the fingerprint of the design it belongs to
(:func:`design_fingerprint`), its index and the chunk size.

Running again resumes: a chunk file that is readable and belongs to the same design, chunk
size and index is reused; a missing chunk is computed; an unreadable (for example truncated)
chunk or one of another design is recomputed with a :class:`StaleChunkWarning`. The result is
the same whether a run was interrupted or not, and whatever ``n_jobs`` or the backend is:
every chunk goes through its file before the chunks are concatenated.

Backends (:func:`open_backend`): joblib's process pool ``loky`` (the default) on this
machine, or joblib's ``dask`` backend on a ``dask.distributed`` cluster: a scheduler given by
its address or scheduler file (HPC jobs, ``dask scheduler`` / ``dask worker``), or a
``LocalCluster`` of ``n_jobs`` single-threaded worker processes started for the run. Either
way a task carries one chunk of the design (a few kB) and the model options; the model
builds its constants in the worker, and the result comes back to this process, which alone
writes files (workers need no shared file system). A dask worker lost mid-run (killed,
pre-empted) costs only the chunks it was computing: the scheduler runs them again on another
worker (up to ``distributed.scheduler.allowed-failures`` times per chunk).

Workers never outlive the process that started them, however it dies (SIGKILL included):
every loky or multiprocessing worker watches its parent (:func:`exit_with_parent`, started
by the pool as each worker's initializer) and exits within :data:`PARENT_POLL_INTERVAL`
seconds of the parent's death, which closes the last write ends of the pipes that the loky
and multiprocessing resource trackers read, so they exit too (and clean up what the workers
left). The worker processes of a dask ``LocalCluster`` watch their parent by themselves
(distributed closes a "parent alive" pipe). No child is then left holding the caller's
stdout or stderr open.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import sys
import threading
import time
import warnings
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr
from joblib import Parallel, cpu_count, delayed, parallel_config
from tqdm import tqdm

from recoil_uq._version import __version__
from recoil_uq.errors import StudyError
from recoil_uq.study import store

__all__ = [
    "run_samples",
    "chunk_bounds",
    "check_run_options",
    "check_backend_options",
    "open_backend",
    "Backend",
    "BACKENDS",
    "design_fingerprint",
    "scan_chunks",
    "chunk_path",
    "ChunkInfo",
    "StaleChunkWarning",
    "SAMPLE_DIM",
    "exit_with_parent",
    "PARENT_POLL_INTERVAL",
]

#: The dimension along which samples run, in every dataset of the engine.
SAMPLE_DIM = "sample"

_CHUNK_GLOB = "chunk_*.nc"
_TEMPORARY_GLOB = ".chunk_*"
_CHUNK_ATTRS = (
    "chunk_fingerprint",
    "chunk_index",
    "chunk_size",
    "chunk_start",
    "chunk_stop",
    "chunk_count",
)

Evaluate = Callable[[pd.DataFrame], xr.Dataset]

#: Execution backends: joblib's local ones and ``dask`` (joblib's dask.distributed backend).
BACKENDS = ("loky", "dask", "threading", "multiprocessing")
#: Environment of the worker processes of a LocalCluster: one BLAS / OpenMP thread each
#: (the workers are the parallelism; nested BLAS threads would only oversubscribe the cores).
SINGLE_THREADED_ENV = {
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "VECLIB_MAXIMUM_THREADS": "1",
    "NUMEXPR_NUM_THREADS": "1",
}
#: Seconds a run waits for the first worker of a dask scheduler (HPC workers may be queued).
DEFAULT_WAIT_FOR_WORKERS = 120.0
#: Seconds between two looks of a worker process at its parent (:func:`exit_with_parent`).
PARENT_POLL_INTERVAL = 0.2
#: Backends whose workers are processes started by this one (they get :func:`exit_with_parent`).
_PROCESS_BACKENDS = ("loky", "multiprocessing")
#: joblib's warning when its result generator is closed before the end (run interrupted).
_EXIT_EARLY_WARNING = r"\d+ tasks (have been successfully executed|which were still being)"


class StaleChunkWarning(UserWarning):
    """A chunk file on disk could not be reused (unreadable or of another design)."""


@dataclass(frozen=True)
class ChunkInfo:
    """What a chunk file says about itself; ``fingerprint`` is None when it is unreadable.
    ``chunk_count`` is the number of chunks of the run that wrote it (None for the chunks of
    older versions)."""

    index: int
    path: Path
    fingerprint: str | None
    chunk_size: int | None
    chunk_count: int | None = None


def chunk_path(chunk_dir: str | Path, index: int) -> Path:
    """Path of chunk ``index`` in ``chunk_dir``."""
    return Path(chunk_dir) / f"chunk_{index:06d}.nc"


def design_fingerprint(samples: pd.DataFrame, key: str = "") -> str:
    """SHA-256 (hex) of the design's columns, dtypes and values, and of ``key``.

    ``key`` stands for everything else that decides the results (the model and its options):
    two runs share chunks only when both the samples and the key are the same.
    """
    digest = hashlib.sha256()
    header = {
        "columns": [str(c) for c in samples.columns],
        "dtypes": [str(t) for t in samples.dtypes],
        "rows": len(samples),
        "key": key,
    }
    digest.update(json.dumps(header, sort_keys=True).encode("utf-8"))
    for column in samples.columns:
        values = samples[column].to_numpy()
        if values.dtype.kind in "biuf":
            digest.update(np.ascontiguousarray(values).tobytes())
        else:
            digest.update("\x1f".join(map(str, values)).encode("utf-8"))
    return digest.hexdigest()


def scan_chunks(chunk_dir: str | Path) -> list[ChunkInfo]:
    """The chunk files in ``chunk_dir`` (reading their attributes only), by index."""
    infos = []
    for path in store.list_files(chunk_dir, _CHUNK_GLOB):
        try:
            index = int(path.stem.removeprefix("chunk_"))
        except ValueError:
            continue  # not a name this module writes
        try:
            attrs = store.load_attrs(path)
            count = int(attrs["chunk_count"]) if "chunk_count" in attrs else None
            infos.append(
                ChunkInfo(
                    index, path, str(attrs["chunk_fingerprint"]), int(attrs["chunk_size"]), count
                )
            )
        except (OSError, ValueError, KeyError):
            infos.append(ChunkInfo(index, path, None, None))
    return sorted(infos, key=lambda info: info.index)


@dataclass(frozen=True)
class Backend:
    """An open execution backend (:func:`open_backend`); pass it to :func:`run_samples`.

    ``client`` is the ``distributed.Client`` of the ``dask`` backend (None otherwise);
    ``description`` says in a few words where the chunks run.
    """

    name: str
    n_jobs: int | None
    client: Any = None
    description: str = ""


@contextlib.contextmanager
def open_backend(
    backend: str | Backend | None = None,
    *,
    n_jobs: int | None = 1,
    scheduler: Any = None,
    wait_for_workers: float = DEFAULT_WAIT_FOR_WORKERS,
) -> Iterator[Backend]:
    """Open the backend that :func:`run_samples` runs the chunks on; close it afterwards.

    Parameters
    ----------
    backend
        ``"loky"`` (default, ``None``), ``"threading"``, ``"multiprocessing"``: joblib's
        backends on this machine, ``n_jobs`` workers. ``"dask"``: joblib's dask backend on a
        ``dask.distributed`` cluster (needs ``pip install 'recoil_uq[dask]'``). An already
        open :class:`Backend` is passed through (and not closed here).
    n_jobs
        Workers as in joblib (``-1``: all cores). With ``"dask"`` and no ``scheduler``: the
        number of single-threaded worker processes of the ``distributed.LocalCluster``
        started for the run; with a ``scheduler`` the cluster decides and ``n_jobs`` is
        ignored.
    scheduler
        ``"dask"`` only: the scheduler's address (``tcp://host:8786``), the path of a
        scheduler file (``dask scheduler --scheduler-file FILE``), or a
        ``distributed.Client`` (used as is, not closed here).
    wait_for_workers
        ``"dask"`` with a scheduler: seconds to wait for its first worker.

    Raises
    ------
    ValueError
        A bad option, dask not installed, a scheduler that cannot be reached or that has no
        worker in time. The message starts with the option's name (``"scheduler: ..."``).
    """
    check_backend_options(backend, n_jobs, scheduler)
    if isinstance(backend, Backend):
        yield backend
        return
    name = backend or "loky"
    if name != "dask":
        yield Backend(name, n_jobs, None, f"joblib {name}, n_jobs={n_jobs}")
        return
    distributed = _import_distributed()
    if isinstance(scheduler, distributed.Client):
        _wait_for_workers(scheduler, scheduler, wait_for_workers)
        _check_workers(scheduler, scheduler)
        yield Backend("dask", None, scheduler, f"dask scheduler {scheduler.scheduler.address}")
        return
    with contextlib.ExitStack() as stack:
        if scheduler is None:
            workers = _resolve_n_jobs(n_jobs)
            cluster = stack.enter_context(
                distributed.LocalCluster(
                    n_workers=workers,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=":0",
                    env=dict(SINGLE_THREADED_ENV),
                )
            )
            client = stack.enter_context(distributed.Client(cluster, set_as_default=False))
            description = f"dask LocalCluster of {workers} worker process(es)"
        else:
            client = stack.enter_context(_connect(distributed, scheduler))
            _wait_for_workers(client, scheduler, wait_for_workers)
            _check_workers(client, scheduler)
            description = f"dask scheduler {client.scheduler.address}"
        yield Backend("dask", None, client, description)


def run_samples(
    samples: pd.DataFrame,
    evaluate: Evaluate,
    *,
    chunk_dir: str | Path,
    chunk_size: int,
    n_jobs: int | None = 1,
    progress: bool = True,
    backend: str | Backend | None = None,
    scheduler: Any = None,
    key: str = "",
    breaks: Sequence[int] = (),
    fingerprint: str | None = None,
) -> xr.Dataset:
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
    n_jobs, backend, scheduler
        Where the chunks run (:func:`open_backend`): by default joblib's loky processes,
        ``n_jobs`` of them (``-1``: all cores); ``backend="dask"`` on a dask.distributed
        cluster, the one at ``scheduler`` or a LocalCluster of ``n_jobs`` processes; or an
        open :class:`Backend`. The results are the same, bit for bit, on every backend.
    progress
        Show a progress bar on stderr (only when stderr is a terminal).
    key
        Identifies the model and its options in the fingerprint (:func:`design_fingerprint`).
    breaks
        Row positions where a chunk must end, besides every ``chunk_size`` rows: the rows
        between two breaks are chunked on their own. A design grown by appending rows
        (the stages of an automatically stopped Sobol' study) breaks where each stage ends,
        so the chunks of the earlier stages keep their rows.
    fingerprint
        The identity that chunks record and must match to be reused; default
        :func:`design_fingerprint` of ``samples`` and ``key``. A design grown by appending
        rows passes the fingerprint of its first stage, which stays valid for the rows of
        the later stages because they are determined by the same settings.

    Returns
    -------
    xarray.Dataset
        The chunks concatenated along ``sample``, with coordinate ``sample`` = 0..N-1, the
        attributes of ``evaluate``'s datasets and ``design_fingerprint``.
    """
    n_samples = _check_arguments(samples, evaluate, chunk_size, n_jobs, backend, scheduler)
    if fingerprint is None:
        fingerprint = design_fingerprint(samples, key)
    chunk_dir = store.ensure_directory(chunk_dir)
    store.remove_files(
        p for p in store.list_files(chunk_dir, _TEMPORARY_GLOB) if store.is_temporary(p)
    )
    bounds = chunk_bounds(n_samples, chunk_size, breaks)
    todo = [
        k
        for k, (start, stop) in enumerate(bounds)
        if not _reusable(chunk_path(chunk_dir, k), fingerprint, k, chunk_size, stop - start)
    ]
    done = n_samples - sum(bounds[k][1] - bounds[k][0] for k in todo)

    # One task per chunk, carrying only its rows (built lazily: joblib dispatches a few
    # chunks ahead of the workers, so the driver never holds the design twice).
    tasks = (
        delayed(_evaluate_chunk)(
            evaluate, k, _Rows(samples.iloc[bounds[k][0] : bounds[k][1]].reset_index(drop=True))
        )
        for k in todo
    )
    with contextlib.ExitStack() as stack:
        bar = stack.enter_context(
            tqdm(
                total=n_samples,
                initial=done,
                unit="sample",
                file=sys.stderr,
                disable=not (progress and _is_terminal(sys.stderr)),
                dynamic_ncols=True,
            )
        )
        if todo:
            opened = stack.enter_context(open_backend(backend, n_jobs=n_jobs, scheduler=scheduler))
            if opened.client is not None:
                stack.enter_context(parallel_config(backend="dask", client=opened.client))
                parallel = Parallel(n_jobs=-1, batch_size=1, return_as="generator_unordered")
            else:
                watch = (
                    {"initializer": exit_with_parent, "initargs": (os.getpid(),)}
                    if opened.name in _PROCESS_BACKENDS
                    else {}
                )
                parallel = Parallel(
                    n_jobs=opened.n_jobs,
                    backend=opened.name,
                    batch_size=1,
                    return_as="generator_unordered",
                    **watch,
                )
            # Interrupted (Ctrl-C, SIGTERM, an error), the generator is closed here, in this
            # thread: joblib stops the workers and would warn about the chunks it computed
            # or cancelled in vain, which the rerun computes again anyway.
            stack.enter_context(warnings.catch_warnings())
            warnings.filterwarnings("ignore", message=_EXIT_EARLY_WARNING, category=UserWarning)
            outputs = stack.enter_context(contextlib.closing(parallel(tasks)))
            for k, result in outputs:
                start, stop = bounds[k]
                stamped = result.assign_coords({SAMPLE_DIM: np.arange(start, stop)})
                stamped.attrs.update(
                    store.cf_attrs(
                        title=f"recoil_uq chunk {k + 1} of {len(bounds)} of a study run",
                        history=f"model runs {start} to {stop - 1} of a study",
                        source=str(stamped.attrs.get("model", "")),
                    ),
                    chunk_fingerprint=fingerprint,
                    chunk_index=k,
                    chunk_size=chunk_size,
                    chunk_start=start,
                    chunk_stop=stop,
                    chunk_count=len(bounds),
                )
                store.save_dataset(stamped, chunk_path(chunk_dir, k))
                del result, stamped  # the chunk lives on disk now
                bar.update(stop - start)
    return _combine((chunk_path(chunk_dir, k) for k in range(len(bounds))), fingerprint)


def chunk_bounds(
    n_samples: int, chunk_size: int, breaks: Sequence[int] = ()
) -> list[tuple[int, int]]:
    """``(start, stop)`` rows of each chunk: every ``chunk_size`` rows, restarting at each
    of ``breaks`` (row positions; those outside ``(0, n_samples)`` are ignored)."""
    edges = sorted({0, n_samples, *(int(b) for b in breaks if 0 < b < n_samples)})
    return [
        (start, min(start + chunk_size, end))
        for begin, end in zip(edges[:-1], edges[1:])
        for start in range(begin, end, chunk_size)
    ]


def check_run_options(
    chunk_size: Any, n_jobs: Any, backend: Any = None, scheduler: Any = None
) -> None:
    """Raise ``ValueError`` for a ``chunk_size``, ``n_jobs``, ``backend`` or ``scheduler``
    that :func:`run_samples` refuses (without connecting to a scheduler: that is done, and
    checked, by :func:`open_backend`). The message starts with the option's name."""
    if not _integer(chunk_size) or chunk_size < 1:
        raise StudyError(f"chunk_size: {chunk_size!r}: allowed: an integer >= 1")
    check_backend_options(backend, n_jobs, scheduler)


def _integer(value: Any) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def check_backend_options(backend: Any, n_jobs: Any = 1, scheduler: Any = None) -> None:
    """Raise ``ValueError`` for a ``backend`` or ``scheduler`` that :func:`open_backend`
    refuses without trying it (a scheduler that cannot be reached is found on opening), and
    for ``backend="dask"`` without dask.distributed installed.

    The message starts with the option's name: ``"backend: 'spark': allowed: ..."``.
    """
    if isinstance(backend, Backend):
        if scheduler is not None:
            raise StudyError(
                f"scheduler: {scheduler!r}: give it to open_backend, not with an open Backend"
            )
        return
    if n_jobs is not None and (not _integer(n_jobs) or n_jobs == 0):
        raise StudyError(
            f"n_jobs: {n_jobs!r}: allowed: a non-zero integer (1: serial, "
            "-1: all cores, -2: all but one) or None"
        )
    if backend is not None and (not isinstance(backend, str) or backend not in BACKENDS):
        raise StudyError(f"backend: {backend!r}: allowed: {', '.join(BACKENDS)}")
    if backend == "dask":
        _import_distributed()  # not installed: refused before anything is written
    if scheduler is None:
        return
    if backend != "dask":
        raise StudyError(
            f"scheduler: {scheduler!r}: a scheduler needs backend 'dask' "
            f"(--backend dask), got backend {backend or 'loky'!r}"
        )
    if isinstance(scheduler, os.PathLike):
        scheduler = os.fspath(scheduler)
    if isinstance(scheduler, str):
        if not scheduler.strip():
            raise StudyError(
                f"scheduler: {scheduler!r}: allowed: a scheduler address "
                "(tcp://host:8786) or the path of a scheduler file"
            )
        return
    if type(scheduler).__name__ == "Client" and "distributed" in type(scheduler).__module__:
        return
    raise StudyError(
        f"scheduler: {scheduler!r}: allowed: a scheduler address "
        "(tcp://host:8786), the path of a scheduler file, or a distributed.Client"
    )


def _import_distributed():
    try:
        import distributed
    except ImportError as error:
        raise StudyError(
            f"backend: 'dask': needs dask.distributed, which is not installed "
            f"({error}); install it with: pip install 'recoil_uq[dask]'"
        ) from None
    return distributed


def _resolve_n_jobs(n_jobs: int | None) -> int:
    """Worker processes for ``n_jobs`` as joblib counts them (-1: all cores, -2: all but one)."""
    if n_jobs is None:
        return 1
    n_jobs = int(n_jobs)
    return n_jobs if n_jobs > 0 else max(1, cpu_count() + 1 + n_jobs)


def _connect(distributed, scheduler: str | os.PathLike[str]):
    """A ``distributed.Client`` of the scheduler at an address or in a scheduler file."""
    scheduler = os.fspath(scheduler)
    is_file = os.path.isfile(scheduler)
    if not is_file:
        from distributed.comm import registry
        from distributed.comm.addressing import parse_address, parse_host_port

        try:
            protocol, location = parse_address(scheduler)
            registry.get_backend(protocol)
            if protocol != "inproc":  # the in-process transport has no port
                parse_host_port(location)
        except ValueError as error:
            raise StudyError(
                f"scheduler: {scheduler!r}: neither a scheduler file nor a "
                f"scheduler address ({error}); allowed: an address such as "
                "tcp://host:8786 (as 'dask scheduler' prints it) or the path of "
                "a scheduler file"
            ) from None
    try:
        if is_file:
            return distributed.Client(scheduler_file=scheduler, set_as_default=False)
        return distributed.Client(scheduler, set_as_default=False)
    except (OSError, ValueError, TypeError) as error:  # refused, timed out, bad address
        what = (
            "the dask scheduler of this scheduler file"
            if is_file
            else "a dask scheduler at this address"
        )
        raise StudyError(
            f"scheduler: {scheduler!r}: cannot connect to {what} "
            f"({type(error).__name__}: {error}); start one with 'dask scheduler' "
            "and give the address it prints (tcp://host:8786) or its "
            "--scheduler-file"
        ) from None


def _wait_for_workers(client, scheduler: Any, timeout: float) -> None:
    try:
        client.wait_for_workers(1, timeout=timeout)
    except (TimeoutError, OSError) as error:
        address = client.scheduler.address
        raise StudyError(
            f"scheduler: {str(scheduler)!r}: no dask worker joined the scheduler "
            f"within {timeout:g} s ({type(error).__name__}); start workers with "
            f"'dask worker {address}'"
        ) from None


def _worker_facts() -> dict[str, Any]:
    """Worker side: what decides the worker's numbers, and its thread-count variables."""

    return {
        "versions": {"recoil_uq": __version__, "numpy": np.__version__},
        "threads": {
            name: os.environ.get(name) for name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS")
        },
    }


def _check_workers(client, scheduler: Any) -> None:
    """Refuse workers that would not give this process's numbers; warn about BLAS threads.

    The results are the same bit for bit only with the same recoil_uq and numpy on every
    worker (the chunk fingerprints record this process's recoil_uq version). Workers that
    join later are not checked here. ``dask worker`` (with its nanny, the default) sets
    OMP_NUM_THREADS=1 and friends (``distributed.nanny.pre-spawn-environ``); a worker
    started otherwise may not have: a warning, not an error.
    """
    try:
        found = client.run(_worker_facts)
    except ImportError as error:  # recoil_uq (or a dependency) missing on a worker
        raise StudyError(
            f"scheduler: {str(scheduler)!r}: the dask workers cannot import "
            f"recoil_uq ({type(error).__name__}: {error}); install the same "
            "recoil_uq (pip install 'recoil_uq[dask]') where the workers run"
        ) from None
    except Exception as error:  # noqa: BLE001 - scheduler or workers gone meanwhile
        raise StudyError(
            f"scheduler: {str(scheduler)!r}: could not ask the dask workers "
            f"for their versions ({type(error).__name__}: {error})"
        ) from None
    mine = _worker_facts()["versions"]
    for address, facts in sorted(found.items()):
        if facts["versions"] != mine:
            theirs = ", ".join(f"{k} {v}" for k, v in facts["versions"].items())
            ours = ", ".join(f"{k} {v}" for k, v in mine.items())
            raise StudyError(
                f"scheduler: {str(scheduler)!r}: worker {address} runs {theirs}, "
                f"this process {ours}: install the same versions on the workers "
                "(the results must not depend on where a chunk ran)"
            )
    loose = sorted(
        address
        for address, facts in found.items()
        if any(value != "1" for value in facts["threads"].values())
    )
    if loose:
        warnings.warn(
            f"{len(loose)} dask worker(s) (e.g. {loose[0]}) run without "
            "OMP_NUM_THREADS=1 / OPENBLAS_NUM_THREADS=1: each worker thread may "
            "start several BLAS threads; start workers with 'dask worker' (its nanny "
            "sets them) or export them in the worker's job",
            RuntimeWarning,
            stacklevel=4,
        )


@dataclass(frozen=True, slots=True)
class _Rows:
    """The rows of one chunk, as the argument of a task.

    Not weak-referenceable (slots, no ``__weakref__``), so joblib's dask backend sends it
    inline with its task instead of scattering it to a single worker beforehand: a scattered
    chunk dies with that worker and its task with it (FutureCancelledError), whereas a task
    that carries its data is simply run again on another worker.
    """

    frame: pd.DataFrame


def _check_arguments(
    samples: Any, evaluate: Any, chunk_size: Any, n_jobs: Any, backend: Any, scheduler: Any
) -> int:
    if not isinstance(samples, pd.DataFrame):
        raise TypeError(f"samples must be a pandas DataFrame, got {type(samples).__name__}")
    if len(samples) == 0:
        raise StudyError("samples is empty: give at least one row")
    if not callable(evaluate):
        raise TypeError(f"evaluate must be callable, got {type(evaluate).__name__}")
    check_run_options(chunk_size, n_jobs, backend, scheduler)
    return len(samples)


def _is_terminal(stream: Any) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


def exit_with_parent(parent_pid: int, interval: float = PARENT_POLL_INTERVAL) -> None:
    """Worker side: exit (``os._exit``) as soon as the process ``parent_pid`` is gone.

    The initializer of every loky / multiprocessing worker of :func:`run_samples`: a daemon
    thread compares ``os.getppid()`` with ``parent_pid`` every ``interval`` seconds. When
    the parent dies, however (SIGKILL, OOM killer, a crash), the kernel gives the worker a
    new parent (init or a subreaper), so the worker exits within ``interval`` seconds,
    closing the pipes it holds (the caller's stdout / stderr, the resource trackers').

    Why polling the parent's PID rather than ``prctl(PR_SET_PDEATHSIG)``: the death signal
    is Linux-only and fires when the *thread* that started the worker ends, not the process
    (loky starts replacement workers from its manager thread, and a run started from a
    short-lived thread would kill the reused pool under the next run); a pipe whose write
    end only the parent holds would need loky to pass one more descriptor (it closes all
    but its own when it starts a worker). ``getppid`` works on every POSIX system, for any
    start method, costs one system call per ``interval`` and needs nothing of joblib but
    the initializer. (Windows has no reparenting: there the check never fires, and a worker
    ends when loky's pipes break, as before.)
    """
    if os.getppid() != parent_pid:  # the parent died while this worker was starting
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(interval)
            if os.getppid() != parent_pid:
                os._exit(1)

    threading.Thread(target=watch, name="recoil_uq-watch-parent", daemon=True).start()


def _evaluate_chunk(evaluate: Evaluate, index: int, rows: _Rows) -> tuple[int, xr.Dataset]:
    """Worker side: one model call on one chunk."""
    chunk = rows.frame
    result = evaluate(chunk)
    if not isinstance(result, xr.Dataset):
        raise TypeError(
            f"evaluate returned {type(result).__name__} for chunk {index}, "
            "expected an xarray.Dataset"
        )
    if result.sizes.get(SAMPLE_DIM) != len(chunk):
        raise StudyError(
            f"evaluate returned {result.sizes.get(SAMPLE_DIM)} samples along "
            f"{SAMPLE_DIM!r} for chunk {index} of {len(chunk)} rows"
        )
    return index, result


def _reusable(path: Path, fingerprint: str, index: int, chunk_size: int, n_rows: int) -> bool:
    """True when ``path`` holds this very chunk, readable; warn when it exists but does not."""
    if not path.exists():
        return False
    try:
        chunk = store.load_dataset(path)
    except (OSError, ValueError) as error:
        warnings.warn(
            f"{path}: unreadable chunk ({error}); recomputing it", StaleChunkWarning, stacklevel=3
        )
        return False
    expected = {
        "chunk_fingerprint": fingerprint,
        "chunk_index": index,
        "chunk_size": chunk_size,
        SAMPLE_DIM: n_rows,
    }
    found = {name: chunk.attrs.get(name) for name in expected}
    found[SAMPLE_DIM] = chunk.sizes.get(SAMPLE_DIM)
    if found != expected:
        differences = ", ".join(
            f"{name} {found[name]!s:.16} (expected {expected[name]!s:.16})"
            for name in expected
            if found[name] != expected[name]
        )
        warnings.warn(
            f"{path}: chunk of another design or chunk size: {differences}; recomputing it",
            StaleChunkWarning,
            stacklevel=3,
        )
        return False
    return True


def _combine(paths: Iterator[Path], fingerprint: str) -> xr.Dataset:
    chunks = [store.load_dataset(path) for path in paths]
    combined = xr.concat(
        chunks,
        dim=SAMPLE_DIM,
        data_vars="minimal",
        coords="minimal",
        compat="equals",
        join="exact",
        combine_attrs="drop_conflicts",
    )
    for name in (*_CHUNK_ATTRS, *store.cf_attrs("", "", "")):  # they describe the chunks
        combined.attrs.pop(name, None)
    combined.attrs["design_fingerprint"] = fingerprint
    return combined
