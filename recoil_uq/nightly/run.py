"""Nightly runs: a set of studies run every night, their reports, and drift flags.

:func:`run_nightly` runs every study of a nightly configuration (:mod:`recoil_uq.nightly.config`)
into ``OUT/YYYY-MM-DD/<study>/`` (``results.nc``, ``indices.nc``, ``study.toml``,
``report.html``), extracts the *key figures* of each (:mod:`recoil_uq.nightly.drift`),
compares them with the previous night in ``OUT/history.json`` and rewrites
``OUT/index.html`` (:mod:`recoil_uq.nightly.index`): the history of the nights, their key
figures, and a **drift flag** wherever a night differs from the previous one by more than
the declared tolerances (a changed ranking, a moved metric, more failed runs, a study that
failed).
"""

from __future__ import annotations

import json
import os
import time
import traceback
from collections.abc import Mapping
from dataclasses import dataclass, field
from datetime import UTC, datetime
from datetime import date as Date
from pathlib import Path
from typing import Any

from recoil_uq._version import __version__
from recoil_uq.errors import NightlyError
from recoil_uq.nightly.config import NightlyConfig, load_config
from recoil_uq.nightly.drift import key_figures, night_drift
from recoil_uq.nightly.index import render_index
from recoil_uq.report.html import write_report
from recoil_uq.study import store
from recoil_uq.study.pipeline import CHUNK_DIR, STUDY_FILE, run_study

__all__ = [
    "run_nightly",
    "NightlyResult",
    "NightlyError",
    "load_history",
    "update_index",
    "HISTORY_FILE",
    "INDEX_FILE",
]

HISTORY_FILE = "history.json"


INDEX_FILE = "index.html"


HISTORY_FORMAT = 1


@dataclass
class NightlyResult:
    """What :func:`run_nightly` did."""

    date: str
    night_dir: Path
    index_path: Path
    history_path: Path
    entry: dict[str, Any]
    drift: list[dict[str, Any]] = field(default_factory=list)

    @property
    def drifted(self) -> bool:
        return bool(self.drift)


def _night(date: str | Date | datetime | None) -> str:
    if date is None:
        return datetime.now(UTC).date().isoformat()
    if isinstance(date, datetime):
        return date.date().isoformat()
    if isinstance(date, Date):
        return date.isoformat()
    try:
        return Date.fromisoformat(str(date)).isoformat()
    except ValueError:
        raise NightlyError(f"date = {date!r}: expected YYYY-MM-DD") from None


def load_history(out_root: str | os.PathLike[str]) -> dict[str, Any]:
    """The nightly history in ``out_root/history.json`` (empty when there is none)."""
    path = Path(out_root) / HISTORY_FILE
    if not path.is_file():
        return {"format": HISTORY_FORMAT, "nights": []}
    try:
        history = json.loads(store.read_text(path))
    except (OSError, ValueError) as error:
        raise NightlyError(
            f"{path}: cannot read the nightly history ({error}); move it "
            "away to start a new history"
        ) from None
    if not isinstance(history, dict) or not isinstance(history.get("nights"), list):
        raise NightlyError(f"{path}: not a nightly history file (no 'nights' list)")
    return history


def run_nightly(
    config: str | os.PathLike[str] | NightlyConfig,
    out_root: str | os.PathLike[str],
    date: str | Date | None = None,
    *,
    n_jobs: int | None = None,
    progress: bool = False,
) -> NightlyResult:
    """Run the nightly studies of ``config`` for the night ``date`` (default: today, UTC).

    Writes ``out_root/DATE/<study>/`` (results, indices, the study that ran and its
    ``report.html``) for every study, updates ``out_root/history.json`` (the entry of
    ``date`` is replaced when it exists) and rewrites ``out_root/index.html``. A study that
    fails while running is recorded (with its error) and flagged as drift; the others still
    run. Everything that can be checked (the configuration, every study file with its
    overrides, the history file) is checked before any study runs.

    Returns
    -------
    NightlyResult
        ``drift`` holds the drift flags against the previous night (the latest earlier date
        in the history); empty when there was none or nothing moved.
    """
    if not isinstance(config, NightlyConfig):
        config = load_config(config)
    night = _night(date)
    out_root = Path(out_root)
    if out_root.exists() and not out_root.is_dir():
        raise NightlyError(f"{out_root}: --out exists and is not a directory")
    history = load_history(out_root)  # checked before any work
    jobs = config.n_jobs if n_jobs is None else n_jobs
    night_dir = store.ensure_directory(out_root / night)
    started = time.monotonic()
    entry: dict[str, Any] = {
        "date": night,
        "started": store.utc_timestamp(),
        "recoil_uq_version": __version__,
        "config": str(config.source),
        "config_sha256": store.sha256_text(config.text),
        "description": config.description,
        "tolerances": dict(config.tolerances),
        "studies": {},
    }
    for study in config.studies:
        out_dir = store.ensure_directory(night_dir / study.name)
        # the study file itself, or (with overrides) the merged text, written where
        # run_study keeps its copy of the study
        study_file = (
            store.save_text(study.text, out_dir / STUDY_FILE) if study.overrides else study.file
        )
        record: dict[str, Any] = {
            "dir": f"{night}/{study.name}",
            "file": str(study.file),
            "overrides": json.loads(json.dumps(study.overrides)),
            "study_sha256": store.sha256_text(study.text),
        }
        clock = time.monotonic()
        try:
            result = run_study(study_file, out_dir, n_jobs=jobs, fresh=True, progress=progress)
            record["report"] = f"{night}/{study.name}/" + write_report(out_dir).name
            if (out_dir / "reproduction.html").is_file():
                record["reproduction"] = f"{night}/{study.name}/reproduction.html"
            record["kind"] = str(result.results.attrs.get("design_kind", ""))
            record["figures"] = key_figures(result.results, result.indices)
            record["status"] = "ok"
            _remove_chunks(out_dir)
        except Exception as error:  # a nightly goes on with the other studies
            record["status"] = f"failed: {type(error).__name__}: {error}"
            record["traceback"] = traceback.format_exc(limit=8)
            record["figures"] = {}
        record["elapsed_s"] = round(time.monotonic() - clock, 2)
        entry["studies"][study.name] = record
    entry["elapsed_s"] = round(time.monotonic() - started, 2)
    entry["finished"] = store.utc_timestamp()

    nights = [n for n in history["nights"] if n.get("date") != night]
    earlier = sorted((n for n in nights if str(n.get("date", "")) < night), key=lambda n: n["date"])
    previous = earlier[-1] if earlier else None
    drift, notes = night_drift(previous, entry, config.tolerances)
    entry["compared_with"] = previous["date"] if previous else None
    entry["drift"] = drift
    entry["notes"] = notes
    nights.append(entry)
    nights.sort(key=lambda n: n["date"])
    history = {"format": HISTORY_FORMAT, "nights": nights}
    history_path = store.save_text(
        json.dumps(history, indent=1, sort_keys=True) + "\n", out_root / HISTORY_FILE
    )
    index_path = update_index(out_root, history)
    return NightlyResult(night, night_dir, index_path, history_path, entry, drift)


def _remove_chunks(out_dir: Path) -> None:
    """The chunk files duplicate results.nc once a night's study has finished."""
    chunk_dir = out_dir / CHUNK_DIR
    store.remove_files(store.list_files(chunk_dir, "*"))
    try:
        chunk_dir.rmdir()
    except OSError:
        pass


def update_index(
    out_root: str | os.PathLike[str], history: Mapping[str, Any] | None = None
) -> Path:
    """Rewrite ``out_root/index.html`` from the history (read from ``out_root`` unless
    given); return its path."""
    out_root = Path(out_root)
    if history is None:
        history = load_history(out_root)
    return store.save_text(render_index(history), out_root / INDEX_FILE)
