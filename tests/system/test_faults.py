"""The driver killed with SIGKILL at any moment: the rerun resumes, recomputes no finished
chunk, finds no half-written or corrupt file, and ends with the dataset of an uninterrupted
run.

The driver is a subprocess running :func:`recoil_uq.study.pipeline.run_study` on a 43-chunk
Sobol' study with a cheap stand-in for the solver (``evaluators.fake_simulate``, which
leaves a marker file per evaluation, named after the chunk it evaluated).
"""

from __future__ import annotations

import functools
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import evaluators
import numpy as np
import pytest
import xarray as xr
from evaluators import chunk_id, markers_per_chunk

from recoil_uq.study import pipeline, store
from recoil_uq.study.parser import load_study
from recoil_uq.study.pipeline import run_study
from recoil_uq.study.plan import build_design
from recoil_uq.study.runner import chunk_bounds, chunk_path, scan_chunks

REPO = Path(__file__).resolve().parents[2]

# 32 x (2 x 3 + 2) = 256 runs in chunks of 6: 43 chunks, the last one of 4 runs.
STUDY = """\
[study]
name = "faults"
seed = 11
chunk_size = 6
outputs = ["max_clearance", "min_clearance"]

[solver]
duration = 5.0

[design]
kind = "sobol"
n = 32
second_order = true

[factors]
phase_deg = {}
water_depth = {}
riser_outer_diameter_mm = { group = "riser geometry" }
riser_wall_thickness_mm = { group = "riser geometry" }

[analysis]
num_resamples = 10
"""
N_CHUNKS = 43
DELAY = 0.06  # seconds per chunk evaluation, so that kills land in the middle of the work

_DRIVER = r"""
import functools, sys
from pathlib import Path
import recoil_uq.study.pipeline as pipeline
from evaluators import fake_simulate

study, out, markers, n_jobs = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
delay = float(sys.argv[5])
pipeline.simulate = functools.partial(fake_simulate, marker_dir=markers, delay=delay)
if len(sys.argv) > 6:  # die inside an atomic write: SIGKILL when syncing a temporary file
    import os, signal
    import recoil_uq.study.store as store
    prefix, nth, half = "." + sys.argv[6], int(sys.argv[7]), sys.argv[8] == "half"
    calls, fsync = [0], store._fsync_file
    def dying_fsync(path):
        if Path(path).name.startswith(prefix):
            calls[0] += 1
            if calls[0] == nth:
                if half:  # as if killed while the bytes were still being written
                    size = Path(path).stat().st_size
                    Path(path).write_bytes(Path(path).read_bytes()[: size // 2])
                os.kill(os.getpid(), signal.SIGKILL)
        fsync(path)
    store._fsync_file = dying_fsync
if __name__ == "__main__":
    pipeline.run_study(study, out, n_jobs=n_jobs, progress=False)
"""

_PER_RUN_ATTRS = ("created", "history", "study_source")


def _env() -> dict[str, str]:
    return {
        **os.environ,
        "PYTHONPATH": os.pathsep.join(
            [str(REPO / "tests" / "support"), str(REPO), os.environ.get("PYTHONPATH", "")]
        ),
    }


def _driver(
    study: Path, out: Path, markers: Path, n_jobs: int, *hook: str, delay: float = DELAY
) -> subprocess.Popen:
    return subprocess.Popen(
        [
            sys.executable,
            "-c",
            _DRIVER,
            str(study),
            str(out),
            str(markers),
            str(n_jobs),
            str(delay),
            *hook,
        ],
        env=_env(),
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )


def _kill(process: subprocess.Popen) -> bool:
    """SIGKILL the driver and its workers (its process group); True if it was still running."""
    alive = process.poll() is None
    try:
        os.killpg(process.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    process.wait()
    process.stderr.close()
    return alive


def _strip(ds: xr.Dataset) -> xr.Dataset:
    return ds.drop_attrs(deep=False).assign_attrs(
        {k: v for k, v in ds.attrs.items() if k not in _PER_RUN_ATTRS}
    )


def _assert_bitwise_equal(a: xr.Dataset, b: xr.Dataset) -> None:
    assert _strip(a).identical(_strip(b))
    for name in a.variables:
        assert a[name].values.tobytes() == b[name].values.tobytes(), name


def _chunk_files(chunk_dir: Path) -> dict[str, tuple[int, int]]:
    return {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in chunk_dir.glob("chunk_*.nc")}


@pytest.fixture(scope="module")
def reference(tmp_path_factory, request):
    """The uninterrupted run (in this process, same stand-in model)."""
    root = tmp_path_factory.mktemp("reference")
    study = root / "faults.toml"
    study.write_text(STUDY)
    patch = pytest.MonkeyPatch()
    patch.setattr(pipeline, "simulate", evaluators.fake_simulate)
    try:
        result = run_study(study, root / "out", progress=False)
    finally:
        patch.undo()
    design = build_design(load_study(study))
    size = load_study(study).chunk_size
    ids = [
        chunk_id(design.samples.iloc[start : start + size].reset_index(drop=True))
        for start in range(0, len(design), size)
    ]
    assert len(ids) == len(set(ids)) == N_CHUNKS
    return result, ids


def _wait(condition, process: subprocess.Popen, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition() and process.poll() is None:
        assert time.monotonic() < deadline, "the driver made no progress within 60 s"
        time.sleep(0.002)


def test_driver_killed_at_random_moments_resumes_without_recomputing(reference, tmp_path):
    result, ids = reference
    study = tmp_path / "faults.toml"
    study.write_text(STUDY)
    out, markers = tmp_path / "out", tmp_path / "markers"
    chunk_dir = out / "chunks"
    markers.mkdir()
    reference_chunks = {
        chunk_path("", k).name: store.load_dataset(chunk_path(result.out_dir / "chunks", k))
        for k in range(N_CHUNKS)
    }

    rng = np.random.default_rng(20261212)
    # Moments: during the start (imports, checks), after a random number of chunks plus a
    # random part of a chunk (computing, writing, renaming), and once all chunks are done
    # (combining, results.nc, analysis, indices.nc).
    plan = ["start", "chunks", "chunks", "chunks", "chunks", "end", "chunks", "chunks", "end"]
    kills: list[str] = []
    finished: dict[str, tuple[int, int]] = {}  # chunk file -> (inode, mtime) when first seen
    evaluations_when_finished: dict[str, int] = {}
    for round_, moment in enumerate(plan):
        n_jobs = 1 + round_ % 2
        before = len(_chunk_files(chunk_dir)) if chunk_dir.exists() else 0
        process = _driver(study, out, markers, n_jobs)
        if moment == "start":
            time.sleep(rng.uniform(0.05, 1.0))
        elif moment == "chunks":
            target = min(before + int(rng.integers(1, 5)), N_CHUNKS)
            _wait(lambda: len(list(chunk_dir.glob("chunk_*.nc"))) >= target, process)  # noqa: B023
            time.sleep(rng.uniform(0.0, 1.5 * DELAY))
        else:
            _wait(lambda: len(list(chunk_dir.glob("chunk_*.nc"))) >= N_CHUNKS, process)
            time.sleep(rng.uniform(0.0, 0.4))
        if _kill(process):
            kills.append(f"{moment}:{len(_chunk_files(chunk_dir)) if chunk_dir.exists() else 0}")

        # Nothing on disk is half-written: every chunk file reads back, belongs to this
        # design and holds exactly the uninterrupted run's numbers.
        infos = scan_chunks(chunk_dir)
        assert all(info.fingerprint is not None for info in infos), infos
        assert len({info.fingerprint for info in infos}) <= 1
        for info in infos:
            _assert_bitwise_equal(store.load_dataset(info.path), reference_chunks[info.path.name])
        if (out / "results.nc").exists():
            _assert_bitwise_equal(store.load_dataset(out / "results.nc"), result.results)
        # No finished chunk was touched or evaluated again since it was first seen.
        now = _chunk_files(chunk_dir) if chunk_dir.exists() else {}
        counts = markers_per_chunk(markers)
        for name, stat in finished.items():
            assert now[name] == stat, f"{name} was rewritten after round {round_}"
        for name in set(now) - set(finished):
            finished[name] = now[name]
            evaluations_when_finished[name] = counts[ids[int(name[6:12])]]

    assert len(kills) >= 5, kills  # the driver really died that often in the middle of it
    final = subprocess.run(
        [sys.executable, "-c", _DRIVER, str(study), str(out), str(markers), "2", str(DELAY)],
        env=_env(),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert final.returncode == 0, final.stderr
    assert "warning" not in final.stderr.lower(), final.stderr  # nothing stale or broken
    counts = markers_per_chunk(markers)
    recomputed = [
        name for name, n in evaluations_when_finished.items() if counts[ids[int(name[6:12])]] != n
    ]
    assert recomputed == []  # the count of recomputed finished chunks is 0
    assert set(counts) == set(ids)  # and every chunk was computed
    assert _chunk_files(chunk_dir) == {
        **finished,
        **{k: v for k, v in _chunk_files(chunk_dir).items() if k not in finished},
    }
    for name, stat in finished.items():
        assert (chunk_dir / name).stat().st_ino == stat[0]
    assert not [p for p in out.rglob(".*") if p.is_file()]  # no temporaries left anywhere
    _assert_bitwise_equal(store.load_dataset(out / "results.nc"), result.results)
    assert (
        store.load_dataset(out / "indices.nc").drop_attrs().identical(result.indices.drop_attrs())
    )


@pytest.mark.parametrize(
    "target, nth, how",
    [
        ("chunk_", 3, "half"),  # a chunk half-written when the driver died
        ("results.nc", 1, "complete"),  # results.nc written but not yet renamed into place
        ("indices.nc", 1, "half"),
    ],
)
def test_killed_inside_an_atomic_write(reference, tmp_path, target, nth, how):
    """SIGKILL in the middle of writing a file: the file it replaces (if any) is intact,
    the temporary is ignored and cleaned up by the rerun, which ends as an uninterrupted
    run."""
    result, _ = reference
    study = tmp_path / "faults.toml"
    study.write_text(STUDY)
    out, markers = tmp_path / "out", tmp_path / "markers"
    markers.mkdir()
    if target != "chunk_":  # a finished earlier run whose files must survive the kill
        first = _driver(study, out, markers, 1, delay=0.0)
        assert first.wait(timeout=120) == 0, first.stderr.read()
        first.stderr.close()
        for k in (5, 17):
            chunk_path(out / "chunks", k).unlink()
    old = {p.name: p.read_bytes() for p in out.glob("*.nc")}
    process = _driver(study, out, markers, 1, target, str(nth), how, delay=0.0)
    assert process.wait(timeout=120) == -signal.SIGKILL, process.stderr.read()
    process.stderr.close()
    where = out / "chunks" if target == "chunk_" else out
    leftovers = [p for p in where.glob(f".{target}*") if store.is_temporary(p)]
    assert len(leftovers) == 1  # the temporary it was writing, and nothing else
    if target in old:  # the file it was replacing is untouched
        assert (out / target).read_bytes() == old[target]
    infos = scan_chunks(out / "chunks")
    assert all(info.fingerprint is not None for info in infos)
    if target == "chunk_":
        assert len(infos) == nth - 1

    final = _driver(study, out, markers, 2, delay=0.0)
    assert final.wait(timeout=120) == 0
    assert "warning" not in final.stderr.read().lower()
    final.stderr.close()
    assert not [p for p in out.rglob(".*") if p.is_file()]  # temporaries cleaned up
    _assert_bitwise_equal(store.load_dataset(out / "results.nc"), result.results)
    assert (
        store.load_dataset(out / "indices.nc").drop_attrs().identical(result.indices.drop_attrs())
    )


# A settings study (issue 12) on the synthetic acceptance checks: 4 conditions x 6 settings x
# 8 phases = 192 runs in 12 chunks of 16.
SETTINGS_STUDY = """\
[study]
name = "settings_faults"
chunk_size = 16

[solver]
formulation = "force_balance"
anti_recoil = true

[design]
kind = "settings"
[design.conditions]
water_depth = [1500, 3000]
heave_amplitude = [2.21, 4.42]
[design.settings]
top_tension_ratio = [1.0, 1.1, 1.2]
ars_orifice_diameter = [0.0381, 0.0508]
[design.uncertainty]
phases = 8
"""
_SETTINGS_DRIVER = _DRIVER.replace("fake_simulate", "fake_checks")


def test_settings_study_killed_mid_run_resumes_identically(tmp_path):
    """SIGKILL after a few chunks: the rerun recomputes no finished chunk and ends with the
    results.nc and settings.nc of an uninterrupted run."""
    study = tmp_path / "settings.toml"
    study.write_text(SETTINGS_STUDY)
    patch = pytest.MonkeyPatch()
    patch.setattr(pipeline, "simulate", evaluators.fake_checks)
    try:
        reference = run_study(study, tmp_path / "reference", progress=False)
    finally:
        patch.undo()
    design = build_design(load_study(study))
    ids = [
        chunk_id(design.samples.iloc[start : start + 16].reset_index(drop=True))
        for start in range(0, len(design), 16)
    ]
    assert len(set(ids)) == 12

    out, markers = tmp_path / "out", tmp_path / "markers"
    markers.mkdir()
    chunk_dir = out / "chunks"
    command = [
        sys.executable,
        "-c",
        _SETTINGS_DRIVER,
        str(study),
        str(out),
        str(markers),
        "1",
        str(DELAY),
    ]
    process = subprocess.Popen(
        command,
        env=_env(),
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    _wait(lambda: len(list(chunk_dir.glob("chunk_*.nc"))) >= 4, process)
    assert _kill(process)
    finished = _chunk_files(chunk_dir)
    assert 4 <= len(finished) < 12
    before = markers_per_chunk(markers)

    final = subprocess.run(
        command[:6] + ["2", str(DELAY)], env=_env(), capture_output=True, text=True, timeout=120
    )
    assert final.returncode == 0, final.stderr
    counts = markers_per_chunk(markers)
    assert [
        name for name in finished if counts[ids[int(name[6:12])]] != before[ids[int(name[6:12])]]
    ] == []  # 0 finished chunks recomputed
    assert set(counts) == set(ids)
    _assert_bitwise_equal(store.load_dataset(out / "results.nc"), reference.results)
    assert (
        store.load_dataset(out / "settings.nc")
        .drop_attrs()
        .identical(reference.indices.drop_attrs())
    )


# --------------------------------------------------------------------------------------------
# automatic stopping: killed while the design is being extended

# Ishigami (evaluators.ishigami_simulate) on a Sobol' design that doubles from N = 16 to
# max_n = 256 (ci_width = 0.01 is never reached): stages of 80, 80, 160, 320, 640 runs in
# chunks of 40, 32 chunks in all, 30 of them written while extending.
STOP_STUDY = """\
[study]
name = "faults-stop"
seed = 13
chunk_size = 40
outputs = ["max_clearance"]

[design]
kind = "sobol"
n = 16
stop = { ci_width = 0.01, max_n = 256 }

[factors]
phase_deg = { low = 0, high = 360 }
water_depth = { low = 1000, high = 3000 }
heave_amplitude = { low = 3, high = 9 }

[analysis]
num_resamples = 10
"""
STOP_RANGES = {
    "phase_deg": (0.0, 360.0),
    "water_depth": (1000.0, 3000.0),
    "heave_amplitude": (3.0, 9.0),
}
STOP_CHUNKS = 32
STOP_DELAY = 0.05

_STOP_DRIVER = r"""
import functools, sys
import recoil_uq.study.pipeline as pipeline
from evaluators import ishigami_simulate
study, out, markers, n_jobs, delay = sys.argv[1:6]
ranges = {"phase_deg": (0.0, 360.0), "water_depth": (1000.0, 3000.0),
          "heave_amplitude": (3.0, 9.0)}
pipeline.simulate = functools.partial(ishigami_simulate, ranges=ranges, marker_dir=markers,
                                      delay=float(delay))
if __name__ == "__main__":
    pipeline.run_study(study, out, n_jobs=int(n_jobs), progress=False)
"""


def _stop_driver(study: Path, out: Path, markers: Path, n_jobs: int) -> subprocess.Popen:
    return subprocess.Popen(
        [
            sys.executable,
            "-c",
            _STOP_DRIVER,
            str(study),
            str(out),
            str(markers),
            str(n_jobs),
            str(STOP_DELAY),
        ],
        env=_env(),
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )


def test_killed_while_extending_the_design_resumes_without_recomputing(tmp_path, monkeypatch):
    """SIGKILL at random moments of the extension phase (computing a stage, analysing
    between stages, writing the final files): the rerun takes the same stages, evaluates no
    finished chunk again (counted with marker files: 0 recomputed) and ends with the
    results, indices and convergence of an uninterrupted run."""
    study = tmp_path / "stop.toml"
    study.write_text(STOP_STUDY)
    monkeypatch.setattr(
        pipeline, "simulate", functools.partial(evaluators.ishigami_simulate, ranges=STOP_RANGES)
    )
    reference = run_study(study, tmp_path / "reference", progress=False)
    assert reference.indices.attrs["stop_reason"] == "max_n"
    assert reference.indices.attrs["stop_stages"] == "16, 32, 64, 128, 256"
    design = build_design(load_study(study), n=256)
    bounds = chunk_bounds(len(design), 40, [80 * 2**k for k in range(5)])
    ids = [chunk_id(design.samples.iloc[a:b].reset_index(drop=True)) for a, b in bounds]
    assert len(ids) == len(set(ids)) == STOP_CHUNKS

    out, markers = tmp_path / "out", tmp_path / "markers"
    chunk_dir = out / "chunks"
    markers.mkdir()
    rng = np.random.default_rng(20261215)
    finished: dict[str, tuple[int, int]] = {}
    evaluations_when_finished: dict[str, int] = {}
    kills = []
    for round_, target in enumerate(sorted(rng.integers(3, STOP_CHUNKS + 1, size=3))):
        process = _stop_driver(study, out, markers, 1 + round_ % 2)
        _wait(lambda: len(list(chunk_dir.glob("chunk_*.nc"))) >= target, process)  # noqa: B023
        time.sleep(rng.uniform(0.0, 3 * STOP_DELAY))
        if _kill(process):
            kills.append(len(_chunk_files(chunk_dir)))
        for info in scan_chunks(chunk_dir):  # nothing half-written, nothing foreign
            _assert_bitwise_equal(
                store.load_dataset(info.path),
                store.load_dataset(reference.out_dir / "chunks" / info.path.name),
            )
        now, counts = _chunk_files(chunk_dir), markers_per_chunk(markers)
        for name, stat in finished.items():
            assert now[name] == stat, f"{name} was rewritten after round {round_}"
        for name in set(now) - set(finished):
            finished[name] = now[name]
            evaluations_when_finished[name] = counts[ids[int(name[6:12])]]
    assert len(kills) >= 2, kills
    assert max(kills) > 2  # killed in the extension phase (the first stage has 2 chunks)

    final = _stop_driver(study, out, markers, 1)
    assert final.wait(timeout=120) == 0, final.stderr.read()
    assert "warning" not in final.stderr.read().lower()
    final.stderr.close()
    counts = markers_per_chunk(markers)
    recomputed = [
        name for name, n in evaluations_when_finished.items() if counts[ids[int(name[6:12])]] != n
    ]
    assert recomputed == []  # 0 finished chunks recomputed
    assert set(counts) == set(ids)
    for name in ("results.nc", "indices.nc", "convergence.nc"):
        got, expected = (store.load_dataset(d / name) for d in (out, reference.out_dir))
        _assert_bitwise_equal(got.drop_attrs(), expected.drop_attrs())
        assert _strip(got).attrs.keys() == _strip(expected).attrs.keys()
        for key in ("stop_reason", "stop_stages", "stop_message", "n_base_samples"):
            assert got.attrs.get(key) == expected.attrs.get(key), key
