"""What an output folder without results says about itself: a run in progress, or one that
was interrupted, and how far it got.

``recoil-uq run`` copies the study file into ``OUT/study.toml`` before it computes anything
and holds the folder's lock (:func:`recoil_uq.study.store.locked`) while it works, so a
folder with ``study.toml`` and no ``results.nc`` is either being run (the lock is held) or
was interrupted (Ctrl-C, SIGTERM, a crash, a killed job). :func:`unfinished_run` turns that
into the one line that ``analyze`` and ``report`` print instead of "no results file".
"""

from __future__ import annotations

import os
from collections import Counter
from pathlib import Path

from recoil_uq.errors import RecoilUQError
from recoil_uq.study import runner, store
from recoil_uq.study.parser import parse_study
from recoil_uq.study.plan import build_design

__all__ = ["unfinished_run"]


def unfinished_run(
    out_dir: str | os.PathLike[str], *, study_file: str, chunk_dir: str
) -> str | None:
    """One line on the run that ``out_dir`` holds the beginning of, or None when it holds
    none: no copy of the study (``out_dir/study_file``, which a run writes first; the chunks
    are in ``out_dir/chunk_dir``).

    ``"OUT: interrupted at 7/16 chunks; rerun `recoil-uq run OUT/study.toml --out OUT` to
    resume"``, or ``"OUT: a run is in progress (PID 4242 on node7 since ...), at 7/16
    chunks; ..."`` while the folder's lock is held. The chunks counted are those written
    for the study that the folder's ``study.toml`` gives (other chunks, unreadable ones
    included, are not). The rerun names ``study.toml`` when it can be read as it is there
    (a study whose table files lie beside the original study file cannot): else the
    original ``STUDY.toml``.
    """
    out_dir = Path(out_dir)
    copy = out_dir / study_file
    if not copy.is_file():
        return None
    done, total, study_readable = _progress(out_dir / chunk_dir, copy)
    where = f"{done}/{total}" if total is not None else f"{done}"
    holder = store.lock_holder(out_dir)
    if holder is not None:
        return (
            f"{out_dir}: a run is in progress ({holder}), at {where} chunks; wait for it to finish"
        )
    study = copy if study_readable else "STUDY.toml"
    return (
        f"{out_dir}: interrupted at {where} chunks; rerun "
        f"`recoil-uq run {study} --out {out_dir}` to resume"
    )


def _progress(chunk_dir: Path, copy: Path) -> tuple[int, int | None, bool]:
    """Chunks written, chunks in all (None when unknown) and whether the copy of the study
    can be read as a study."""
    chunks = [info for info in runner.scan_chunks(chunk_dir) if info.fingerprint]
    # the chunks of the run: those of the fingerprint most of them share
    common = Counter(info.fingerprint for info in chunks).most_common(1)
    ours = [info for info in chunks if common and info.fingerprint == common[0][0]]
    counts = [info.chunk_count for info in ours if info.chunk_count is not None]
    try:
        study = parse_study(store.read_text(copy), source=str(copy))
    except (RecoilUQError, OSError, UnicodeDecodeError):
        return len(ours), max(counts) if counts else None, False
    if counts:
        return len(ours), max(counts), True
    # no chunk says how many there are: those of the first stage of the design
    try:
        design = build_design(study)
    except RecoilUQError:
        return len(ours), None, True
    size = ours[0].chunk_size if ours and ours[0].chunk_size else study.chunk_size
    return len(ours), len(runner.chunk_bounds(len(design), size)), True
