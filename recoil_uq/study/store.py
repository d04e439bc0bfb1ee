"""netCDF reading and writing of datasets, in one place (the only module of the engine that
touches dataset files).

Every write is atomic: the dataset goes to a temporary file in the target directory, is
flushed to disk (``fsync``) and then renamed over the target (``os.replace``), so a reader or
a killed run sees either the old file or the new one, never a half-written file.

Round trips are exact (``xarray.Dataset.identical``):

- boolean variables (netCDF has no boolean type) are stored as ``int8`` with the attribute
  ``dtype = "bool"`` and decoded back to ``bool`` (xarray's CF convention), with the CF flag
  attributes ``flag_values = [0, 1]`` and ``flag_meanings = "false true"`` for other readers
  (added on writing, taken off on reading: the dataset read equals the one written; a plain
  ``xarray.open_dataset`` shows them beside the booleans). The string ``status`` is free text,
  one reason per run, so it has no flags (CF flags are integer codes);
- string variables (``status``) are stored as netCDF-4 variable-length strings;
- attributes that netCDF cannot hold (``None``, ``bool``, ``dict``, ``list``, ``tuple``) are
  stored as JSON text and listed in the attribute :data:`JSON_ATTRS` of their variable or of
  the dataset, so that loading decodes them to the same Python values.

A SIGINT or SIGTERM that arrives while a dataset is read or written takes effect when that
read or write is over (:func:`signals_deferred`): the exception their handlers raise must not
land inside the netCDF library, whose clean-up would wait forever for a lock it holds.
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import json
import os
import signal
import socket
import threading
import time
import uuid
import warnings
from collections.abc import Iterable, Iterator, Mapping
from datetime import UTC, datetime
from numbers import Number
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

try:
    import fcntl
except ImportError:  # Windows: no flock
    fcntl = None

from recoil_uq._version import __version__
from recoil_uq.errors import RecoilUQError, StudyError

__all__ = [
    "save_dataset",
    "load_dataset",
    "load_attrs",
    "save_text",
    "ensure_text",
    "save_bytes",
    "read_text",
    "ensure_directory",
    "list_files",
    "remove_files",
    "is_temporary",
    "signals_deferred",
    "check_writable",
    "locked",
    "lock_holder",
    "WriteError",
    "LockHeldError",
    "LOCK_FILE",
    "provenance_attrs",
    "cf_attrs",
    "CONVENTIONS",
    "REFERENCES",
    "utc_timestamp",
    "sha256_text",
    "JSON_ATTRS",
    "ENGINE",
]

#: netCDF-4 (HDF5) through the netCDF4 library: int64 and variable-length strings.
ENGINE = "netcdf4"
#: Attribute listing (as a JSON list) the attributes stored as JSON text.
JSON_ATTRS = "json_attrs"

_TEMPORARY_SUFFIX = ".tmp"


def save_dataset(ds: xr.Dataset, path: str | os.PathLike[str]) -> Path:
    """Write ``ds`` to the netCDF-4 file ``path`` atomically; return the path.

    The parent directory must exist. Attributes that netCDF cannot hold are JSON-encoded (see
    the module docstring); the in-memory dataset is not modified.
    """
    encoded = _encode(ds)
    return _write_atomically(
        path, lambda tmp: encoded.to_netcdf(tmp, engine=ENGINE, format="NETCDF4")
    )


def load_dataset(path: str | os.PathLike[str]) -> xr.Dataset:
    """The dataset stored in ``path``, fully loaded into memory, with the file closed.

    Raises ``OSError`` (or ``ValueError``) when the file is missing or not readable netCDF,
    for example truncated.
    """
    with signals_deferred(), xr.open_dataset(path, engine=ENGINE, decode_timedelta=False) as stored:
        ds = stored.load()
    return _decode(ds)


def load_attrs(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The global attributes of the netCDF file ``path``, decoded, without loading the data."""
    with signals_deferred(), xr.open_dataset(path, engine=ENGINE, decode_timedelta=False) as stored:
        return _decode_attrs(dict(stored.attrs))


def save_text(text: str, path: str | os.PathLike[str]) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; return the path."""
    return save_bytes(text.encode("utf-8"), path)


def ensure_text(text: str, path: str | os.PathLike[str]) -> Path:
    """:func:`save_text` unless ``path`` holds ``text`` already (then it is not touched)."""
    try:
        if read_text(path) == text:
            return Path(path)
    except (OSError, UnicodeDecodeError):
        pass
    return save_text(text, path)


def save_bytes(data: bytes, path: str | os.PathLike[str]) -> Path:
    """Write ``data`` (e.g. the PNG of ``plotting.figure_to_png_bytes``) to ``path``
    atomically (temporary file, fsync, rename); return the path."""
    return _write_atomically(path, lambda tmp: tmp.write_bytes(bytes(data)))


def _write_atomically(path: str | os.PathLike[str], write) -> Path:
    """``write(tmp)`` a temporary file beside ``path``, fsync it, rename it over ``path``.

    A crash at any moment leaves either the old file or the new one, never half of one; the
    temporary file is removed if ``write`` fails. A folder that cannot be written raises
    :class:`WriteError` (``path`` is then unchanged).
    """
    path = Path(path)
    tmp = _temporary_path(path)
    with signals_deferred():
        try:
            write(tmp)
            _fsync_file(tmp)
            os.replace(tmp, path)
        except BaseException as error:
            with contextlib.suppress(OSError):
                tmp.unlink(missing_ok=True)
            if isinstance(error, OSError) and error.errno in _WRITE_ERRNOS:
                raise _write_error(path, error) from None
            raise
    _fsync_directory(path.parent)
    return path


class WriteError(RecoilUQError, OSError):
    """A file or folder that cannot be written: permissions, a read-only file system, a
    full disk. One line naming the path and the reason; an ``OSError`` too (its ``errno``
    and ``filename`` are those of the failed call), so ``except OSError`` still catches it.
    """

    def __str__(self) -> str:  # the message, not OSError's "[Errno 13] ..."
        return str(self.args[0]) if self.args else ""


#: errno values of a folder that cannot be written (the others are not the user's doing).
_WRITE_ERRNOS = frozenset(
    getattr(errno, name)
    for name in ("EACCES", "EPERM", "EROFS", "ENOSPC", "EDQUOT")
    if hasattr(errno, name)
)


def _refused(message: str, error: OSError, path: str | os.PathLike[str]) -> WriteError:
    """A :class:`WriteError` saying ``message``, with the ``errno`` of ``error``."""
    problem = WriteError(message)
    problem.errno, problem.strerror, problem.filename = error.errno, error.strerror, str(path)
    return problem


def _write_error(path: Path, error: OSError) -> WriteError:
    """``path: cannot write it (Permission denied: <the folder refused>); ...``."""
    refused = error.filename if error.filename not in (None, str(path)) else None
    where = Path(refused).parent if refused and is_temporary(refused) else refused
    reason = error.strerror or type(error).__name__
    detail = f"{reason}: {where}" if where else reason
    return _refused(f"{path}: cannot write it ({detail}); nothing was changed", error, path)


def check_writable(*directories: str | os.PathLike[str], advice: str = "make it writable") -> None:
    """Raise :class:`WriteError` unless a file can be created (and removed) in each of
    ``directories`` (existing folders); its message ends with ``advice``. A real probe: the
    permission bits say nothing for root, ACLs or a file system mounted read-only."""
    for directory in map(Path, directories):
        probe = _temporary_path(directory / "probe")
        try:
            probe.touch(exist_ok=False)
            probe.unlink()
        except OSError as error:
            if error.errno not in _WRITE_ERRNOS:
                raise
            raise _refused(
                f"{directory}: cannot write into this folder ({error.strerror}); {advice}",
                error,
                directory,
            ) from None


#: The lock file of an output folder (:func:`locked`), hidden; removed when the run ends.
LOCK_FILE = ".lock"


class LockHeldError(StudyError):
    """The output folder is locked by another process (:func:`locked`)."""


@contextlib.contextmanager
def locked(
    directory: str | os.PathLike[str],
    *,
    what: str = "it is writing into this folder; wait for it to end, or choose another folder",
) -> Iterator[Path]:
    """Hold the exclusive lock of ``directory`` (created when missing) inside the block.

    The lock is ``flock`` on ``directory/.lock``, which holds the holder's PID, host and
    start time. The kernel releases it when the holder exits, however it dies (a lock file
    left by a killed run is simply taken over); it works across hosts on NFS. It is taken
    without waiting: a folder that another process holds raises :class:`LockHeldError`
    naming the lock file, the holder and ``what`` (what the holder does, what to do). The
    file is removed on leaving the block, while still held; a process that opened it just
    before checks, once it holds its lock, that the path still names the file it locked,
    and starts again if not. Where ``flock`` is missing or not supported by the file
    system, a ``RuntimeWarning`` says so and the block runs unlocked.
    """
    directory = ensure_directory(directory)
    path = directory / LOCK_FILE
    fd = _lock(path, what)
    try:
        yield path
    finally:
        if fd is not None:
            with contextlib.suppress(OSError):
                path.unlink()
            os.close(fd)


def _lock(path: Path, what: str) -> int | None:
    """The descriptor of ``path``, locked (None when the file system cannot lock)."""
    if fcntl is None:  # not a POSIX system
        warnings.warn(
            f"{path}: cannot lock the folder on this platform; make sure that no other "
            "process writes into it meanwhile",
            RuntimeWarning,
            stacklevel=4,
        )
        return None
    attempts = 20
    while True:
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as error:
            if error.errno not in _WRITE_ERRNOS:
                raise
            raise _refused(
                f"{path.parent}: cannot write into this folder ({error.strerror}); "
                "make it writable or choose another folder",
                error,
                path.parent,
            ) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            holder = lock_holder(path.parent)
            attempts -= 1
            if holder is None and attempts:  # released meanwhile (or only looked at)
                time.sleep(0.01)
                continue
            raise LockHeldError(
                f"{path}: locked by {holder or 'another process'}: {what}"
            ) from None
        except OSError as error:  # ENOLCK, EOPNOTSUPP: a file system without locks
            os.close(fd)
            warnings.warn(
                f"{path}: cannot lock the folder ({error.strerror}); make sure that no "
                "other process writes into it meanwhile",
                RuntimeWarning,
                stacklevel=4,
            )
            return None
        try:
            current = os.stat(path).st_ino
        except FileNotFoundError:
            current = None
        if current == os.fstat(fd).st_ino:
            break
        os.close(fd)  # its holder removed the file we locked: lock the new one
    os.ftruncate(fd, 0)
    record = f"PID {os.getpid()} on {socket.gethostname()} since {utc_timestamp()}\n"
    os.write(fd, record.encode("utf-8"))
    return fd


def lock_holder(directory: str | os.PathLike[str]) -> str | None:
    """Who holds the lock of ``directory`` (``"PID 4242 on node7 since ..."``), or None
    when no process holds it (no lock file, or one left by a process that ended)."""
    path = Path(directory) / LOCK_FILE
    if fcntl is None:
        return None
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            pass  # held: read who holds it
        except OSError:
            return None
        else:
            return None  # nobody holds it
        for _ in range(50):  # the holder writes its name just after locking
            text = os.pread(fd, 200, 0).decode("utf-8", "replace").strip()
            if text:
                return text
            time.sleep(0.01)
        return "a process that did not say who it is"
    finally:
        os.close(fd)


#: Signals whose Python handlers :func:`signals_deferred` holds back.
_DEFERRED_SIGNALS = (signal.SIGINT, signal.SIGTERM)


@contextlib.contextmanager
def signals_deferred() -> Iterator[None]:
    """SIGINT and SIGTERM arriving inside the block are handled when it ends.

    Their Python handlers (``KeyboardInterrupt`` for SIGINT, the command line's for SIGTERM)
    raise wherever the main thread happens to be; inside ``xarray.Dataset.to_netcdf`` or
    ``open_dataset`` that exception is raised with xarray's (non-reentrant) netCDF lock
    held, and the clean-up that closes the file then waits for that lock forever. Inside
    the block a signal is only recorded; on leaving it, the handler that was in place runs
    (the default action for ``SIG_DFL``, nothing for ``SIG_IGN``). Blocks nest. Outside the
    main thread (where no Python signal handler runs) this does nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending: list[int] = []

    def record(signum, frame) -> None:
        pending.append(signum)

    previous = {}
    try:
        for signum in _DEFERRED_SIGNALS:
            handler = signal.getsignal(signum)
            if handler is not None:  # None: a handler installed from C, left alone
                previous[signum] = signal.signal(signum, record)
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        for signum in dict.fromkeys(pending):
            handler = previous[signum]
            if callable(handler):
                handler(signum, None)
            elif handler == signal.SIG_DFL:
                signal.raise_signal(signum)


def read_text(path: str | os.PathLike[str]) -> str:
    """The UTF-8 text of ``path``."""
    return Path(path).read_text(encoding="utf-8")


def ensure_directory(path: str | os.PathLike[str]) -> Path:
    """Create the directory ``path`` (and its parents) unless it exists; return it.
    :class:`WriteError` when it cannot be created."""
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        if error.errno not in _WRITE_ERRNOS:
            raise
        raise _refused(
            f"{path}: cannot create this folder ({error.strerror})", error, path
        ) from None
    return path


def list_files(directory: str | os.PathLike[str], pattern: str) -> list[Path]:
    """Files of ``directory`` whose names match the glob ``pattern``, sorted (none when the
    directory does not exist)."""
    directory = Path(directory)
    return sorted(p for p in directory.glob(pattern) if p.is_file()) if directory.is_dir() else []


def remove_files(paths: Iterable[str | os.PathLike[str]]) -> None:
    """Delete ``paths`` (those already gone are skipped); :class:`WriteError` for one that
    cannot be deleted."""
    for path in map(Path, paths):
        try:
            path.unlink(missing_ok=True)
        except OSError as error:
            if error.errno not in _WRITE_ERRNOS:
                raise
            raise _refused(f"{path}: cannot delete it ({error.strerror})", error, path) from None


def is_temporary(path: str | os.PathLike[str]) -> bool:
    """True for a temporary file left by an interrupted atomic write of this module."""
    name = Path(path).name
    return name.startswith(".") and name.endswith(_TEMPORARY_SUFFIX)


def provenance_attrs(
    *,
    study_text: str,
    seed: int | None,
    solver_options: Mapping[str, Any],
    design_kind: str,
    factor_units: Mapping[str, str],
    created: datetime | None = None,
) -> dict[str, Any]:
    """The provenance attributes of a results file (all netCDF-legal).

    ``study_sha256`` is the SHA-256 of the UTF-8 study text; ``solver_options`` and
    ``factor_units`` are JSON text (sorted keys); ``seed`` is ``"none"`` for an unseeded study;
    ``created`` is UTC ISO 8601 (now, unless given).
    """

    return {
        "recoil_uq_version": __version__,
        "study_text": study_text,
        "study_sha256": sha256_text(study_text),
        "seed": "none" if seed is None else int(seed),
        "solver_options": json.dumps(dict(solver_options), sort_keys=True),
        "design_kind": str(design_kind),
        "factor_units": json.dumps(dict(factor_units), sort_keys=True),
        "created": utc_timestamp(created),
    }


#: The CF version the global attributes of the study's files follow.
CONVENTIONS = "CF-1.10"
#: The ``references`` global attribute: the model's source.
REFERENCES = (
    "Y. Wang, D. Gao, Ocean Engineering 189 (2019) 106406, doi:10.1016/j.oceaneng.2019.106406; "
    "the model's reading: docs/model.md and docs/engineering.md of recoil_uq"
)


def cf_attrs(title: str, history: str, source: str, created: str | None = None) -> dict[str, str]:
    """The CF global attributes of a file the study writes (CF-1.10 §2.6.2): ``Conventions``,
    ``title``, ``history`` (``created`` (default: now, UTC) and ``history``, one line),
    ``source`` (``recoil_uq <version>: source``) and ``references``. ``institution`` is left
    out: the engine does not know who runs it."""
    return {
        "Conventions": CONVENTIONS,
        "title": title,
        "history": f"{created or utc_timestamp()} {history}",
        "source": f"recoil_uq {__version__}: {source}" if source else f"recoil_uq {__version__}",
        "references": REFERENCES,
    }


def utc_timestamp(moment: datetime | None = None) -> str:
    """``moment`` (default: now) as UTC ISO 8601 to the second, e.g. 2024-05-01T12:00:00+00:00."""
    return (moment or datetime.now(UTC)).astimezone(UTC).isoformat(timespec="seconds")


def sha256_text(text: str) -> str:
    """Hex SHA-256 of the UTF-8 encoding of ``text``."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


# --- encoding ---------------------------------------------------------------------------


def _native_attr(value: Any) -> bool:
    """True for attribute values that netCDF stores and returns unchanged (up to numpy type)."""
    if isinstance(value, (bool, np.bool_)):
        return False
    if isinstance(value, (str, Number, np.number)):
        return True
    return (
        isinstance(value, np.ndarray)
        and value.ndim == 1
        and value.size > 0
        and value.dtype.kind in "iuf"
    )


def _encode_attrs(attrs: Mapping[str, Any], where: str) -> dict[str, Any]:
    if JSON_ATTRS in attrs:
        raise ValueError(f"{where}: attribute name {JSON_ATTRS!r} is reserved by recoil_uq.store")
    encoded: dict[str, Any] = {}
    as_json: list[str] = []
    for key, value in attrs.items():
        if _native_attr(value):
            encoded[key] = value
            continue
        try:
            encoded[key] = json.dumps(value, sort_keys=True, allow_nan=True)
        except TypeError:
            raise TypeError(
                f"{where}: attribute {key!r} = {value!r} can be stored neither "
                "as a netCDF attribute nor as JSON"
            ) from None
        as_json.append(key)
    if as_json:
        encoded[JSON_ATTRS] = json.dumps(as_json)
    return encoded


def _decode_attrs(attrs: Mapping[str, Any]) -> dict[str, Any]:
    decoded = dict(attrs)
    names = decoded.pop(JSON_ATTRS, None)
    for key in json.loads(names) if names is not None else ():
        decoded[key] = json.loads(decoded[key])
    return decoded


#: The CF flag attributes of a boolean variable (:func:`_encode`, :func:`_decode`).
_BOOLEAN_FLAGS = {"flag_values": np.array([0, 1], dtype=np.int8), "flag_meanings": "false true"}


def _encode(ds: xr.Dataset) -> xr.Dataset:
    out = ds.copy(deep=False)
    out.attrs = _encode_attrs(ds.attrs, "dataset")
    for name, variable in out.variables.items():
        variable.attrs = _encode_attrs(ds.variables[name].attrs, f"variable {name!r}")
        if variable.dtype == bool and not set(_BOOLEAN_FLAGS) & set(variable.attrs):
            variable.attrs.update(_BOOLEAN_FLAGS)
        # Encodings carried over from a loaded file (source, chunking, string widths) must not
        # leak into the new file; xarray's defaults are exact for our dtypes.
        variable.encoding = {}
        if variable.dtype.kind == "U":
            variable.encoding = {"dtype": str}  # variable-length, not fixed-width char arrays
    return out


def _decode(ds: xr.Dataset) -> xr.Dataset:
    ds.attrs = _decode_attrs(ds.attrs)
    for variable in ds.variables.values():
        variable.attrs = _decode_attrs(variable.attrs)
        if variable.dtype == bool and _is_boolean_flags(variable.attrs):
            for key in _BOOLEAN_FLAGS:
                del variable.attrs[key]
    return ds


def _is_boolean_flags(attrs: Mapping[str, Any]) -> bool:
    """True when ``attrs`` hold the flag attributes :func:`_encode` gives a boolean."""
    values = attrs.get("flag_values")
    return (
        attrs.get("flag_meanings") == _BOOLEAN_FLAGS["flag_meanings"]
        and values is not None
        and np.array_equal(np.asarray(values), _BOOLEAN_FLAGS["flag_values"])
    )


# --- files ------------------------------------------------------------------------------


def _temporary_path(path: Path) -> Path:
    """A fresh name beside ``path``; the file is created by its writer, so it gets the usual
    permissions (``mkstemp`` would make it private to the user)."""
    return path.with_name(f".{path.name}.{uuid.uuid4().hex}{_TEMPORARY_SUFFIX}")


def _fsync_file(path: Path) -> None:
    with open(path, "rb+") as handle:
        os.fsync(handle.fileno())


def _fsync_directory(directory: Path) -> None:
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:  # platforms without directory handles (Windows)
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
