"""Chunking, parallel execution, resume and stale-chunk handling of recoil_uq.study.runner."""

from __future__ import annotations

import functools
import math
import os
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import evaluators
import numpy as np
import pytest
from evaluators import ISHIGAMI_S1, ISHIGAMI_ST, count_markers, ishigami, ishigami_samples

from recoil_uq.study import store
from recoil_uq.study.analysis import analyze
from recoil_uq.study.designs import FactorRange, sobol_design
from recoil_uq.study.runner import (
    StaleChunkWarning,
    chunk_path,
    design_fingerprint,
    run_samples,
    scan_chunks,
)

REPO = Path(__file__).resolve().parents[2]


def _run(samples, directory, **options):
    options = {"chunk_size": 64, "n_jobs": 1, "progress": False, **options}
    return run_samples(samples, options.pop("evaluate", ishigami), chunk_dir=directory, **options)


def test_result_follows_the_rows_in_order(tmp_path):
    samples = ishigami_samples(300)
    ds = _run(samples, tmp_path, chunk_size=64)
    np.testing.assert_array_equal(ds["sample"].values, np.arange(300))
    direct = ishigami(samples)
    for name in ("y", "above_zero", "harmonics"):
        np.testing.assert_array_equal(ds[name].values, direct[name].values)
    np.testing.assert_array_equal(
        ds["status"].values.astype(str), direct["status"].values.astype(str)
    )
    assert ds["above_zero"].dtype == bool
    assert ds["y"].attrs == {"units": "1", "long_name": "Ishigami function"}
    assert ds.attrs == {"model": "ishigami", "design_fingerprint": design_fingerprint(samples)}
    assert [info.index for info in scan_chunks(tmp_path)] == [0, 1, 2, 3, 4]
    assert store.load_dataset(chunk_path(tmp_path, 4)).sizes["sample"] == 300 - 4 * 64


def test_serial_and_parallel_runs_are_identical(tmp_path):
    samples = ishigami_samples(500)
    serial = _run(samples, tmp_path / "serial", n_jobs=1)
    evaluate = functools.partial(ishigami, a=7.0, b=0.1)  # a picklable partial, as for simulate
    parallel = _run(samples, tmp_path / "parallel", n_jobs=2, evaluate=evaluate)
    assert parallel.identical(serial)
    for name in serial.variables:  # bit for bit, not just within a tolerance
        assert serial[name].values.tobytes() == parallel[name].values.tobytes(), name
    # The chunking does not change the numbers either (each sample is independent).
    other = _run(samples, tmp_path / "other", chunk_size=37)
    assert other.drop_attrs().identical(serial.drop_attrs())


def test_same_inputs_give_identical_results(tmp_path):
    samples = ishigami_samples(200, seed=3)
    assert _run(samples, tmp_path / "a").identical(
        _run(ishigami_samples(200, seed=3), tmp_path / "b")
    )


def test_resume_reuses_finished_chunks(tmp_path):
    samples = ishigami_samples(640)
    markers = tmp_path / "markers"
    markers.mkdir()
    evaluate = functools.partial(ishigami, marker_dir=str(markers))
    first = _run(samples, tmp_path / "chunks", evaluate=evaluate)
    assert count_markers(markers) == 10
    for k in (2, 7):
        chunk_path(tmp_path / "chunks", k).unlink()
    again = _run(samples, tmp_path / "chunks", evaluate=evaluate, n_jobs=2)
    assert count_markers(markers) == 12  # only the two missing chunks were computed
    assert again.identical(first)


def test_truncated_chunk_is_recomputed(tmp_path):
    samples = ishigami_samples(256)
    first = _run(samples, tmp_path)
    broken = chunk_path(tmp_path, 1)
    broken.write_bytes(broken.read_bytes()[:500])
    chunk_path(tmp_path, 2).write_bytes(b"")
    assert [info.fingerprint is None for info in scan_chunks(tmp_path)] == [
        False,
        True,
        True,
        False,
    ]
    with pytest.warns(StaleChunkWarning, match="unreadable") as record:
        again = _run(samples, tmp_path)
    assert {Path(str(w.message).split(":")[0]).name for w in record} == {
        broken.name,
        chunk_path(tmp_path, 2).name,
    }
    assert again.identical(first)
    assert [info.fingerprint is not None for info in scan_chunks(tmp_path)] == [True] * 4


def test_chunk_of_another_design_is_not_reused(tmp_path):
    _run(ishigami_samples(256, seed=1), tmp_path)
    samples = ishigami_samples(256, seed=2)
    with pytest.warns(StaleChunkWarning, match="another design"):
        ds = _run(samples, tmp_path)
    assert ds.identical(_run(samples, tmp_path / "fresh"))
    # Another model option (the key) makes the chunks stale too.
    with pytest.warns(StaleChunkWarning, match="another design"):
        _run(samples, tmp_path, key="b=0.2")
    with pytest.warns(StaleChunkWarning, match="chunk_size"):
        _run(samples, tmp_path, key="b=0.2", chunk_size=50)


def test_leftover_temporaries_are_removed(tmp_path):
    leftover = tmp_path / ".chunk_000000.nc.abc123.tmp"
    leftover.write_bytes(b"half a file")
    unrelated = tmp_path / "notes.txt"
    unrelated.write_text("keep me")
    _run(ishigami_samples(10), tmp_path)
    assert not leftover.exists() and unrelated.exists()


def test_bad_arguments_fail_before_any_work(tmp_path):
    samples = ishigami_samples(10)
    chunk_dir = tmp_path / "chunks"
    for options, match in (
        ({"chunk_size": 0}, "chunk_size"),
        ({"chunk_size": 2.5}, "chunk_size"),
        ({"n_jobs": 0}, "n_jobs"),
    ):
        with pytest.raises(ValueError, match=match):
            _run(samples, chunk_dir, **options)
    with pytest.raises(ValueError, match="empty"):
        _run(samples.iloc[:0], chunk_dir)
    assert not chunk_dir.exists()


def test_broken_model_is_reported(tmp_path):
    with pytest.raises(ValueError, match="9 samples along 'sample' for chunk 0 of 10 rows"):
        _run(ishigami_samples(10), tmp_path, evaluate=evaluators.wrong_length, chunk_size=10)


def test_progress_bar_only_on_a_terminal(tmp_path, capfd, monkeypatch):
    _run(ishigami_samples(50), tmp_path / "a", progress=True)
    assert capfd.readouterr().err == ""  # pytest's stderr is not a terminal
    monkeypatch.setattr("recoil_uq.study.runner._is_terminal", lambda stream: True)
    _run(ishigami_samples(50), tmp_path / "b", progress=True, chunk_size=10)
    captured = capfd.readouterr()
    assert "50/50" in captured.err and "sample" in captured.err and captured.out == ""
    _run(ishigami_samples(50), tmp_path / "c", progress=False)
    assert capfd.readouterr().err == ""


def test_fingerprint_sees_every_value_column_and_key():
    samples = ishigami_samples(20)
    reference = design_fingerprint(samples)
    assert design_fingerprint(ishigami_samples(20)) == reference
    nudged = samples.copy()
    nudged.iloc[7, 1] = np.nextafter(nudged.iloc[7, 1], np.inf)
    assert design_fingerprint(nudged) != reference
    assert design_fingerprint(samples[["x2", "x1", "x3"]]) != reference
    assert design_fingerprint(samples.iloc[:19]) != reference
    assert design_fingerprint(samples, key="duration=5") != reference
    assert design_fingerprint(samples.set_axis(range(100, 120))) == reference  # index ignored


def test_ishigami_through_the_runner_gives_the_analytic_indices(tmp_path):
    """Sobol' design -> parallel chunked runner -> analysis, against the closed forms."""
    factors = [FactorRange(name, -math.pi, math.pi) for name in ("x1", "x2", "x3")]
    design = sobol_design(factors, 4096, seed=1)
    results = run_samples(
        design.samples,
        functools.partial(ishigami, flag_above=math.inf),
        chunk_dir=tmp_path,
        chunk_size=5000,
        n_jobs=2,
        progress=False,
    )
    indices = analyze(design, results, outputs=["y"], num_resamples=20, seed=0)
    np.testing.assert_allclose(indices["S1"].sel(output="y"), ISHIGAMI_S1, atol=0.03)
    np.testing.assert_allclose(indices["ST"].sel(output="y"), ISHIGAMI_ST, atol=0.03)


_INTERRUPTED_RUN = """
import functools, sys
from evaluators import ishigami, ishigami_samples
from recoil_uq.study.runner import run_samples
run_samples(ishigami_samples(2000), functools.partial(ishigami, delay=0.1, marker_dir=sys.argv[2]),
            chunk_dir=sys.argv[1], chunk_size=50, n_jobs=int(sys.argv[3]), progress=False)
"""


@pytest.mark.parametrize("n_jobs", [1, 2])
def test_killed_run_resumes_without_recomputing(tmp_path, n_jobs):
    samples = ishigami_samples(2000)  # 40 chunks of 50, 0.1 s each
    chunk_dir, markers = tmp_path / "chunks", tmp_path / "markers"
    markers.mkdir()
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join(
            [str(REPO / "tests" / "support"), str(REPO), os.environ.get("PYTHONPATH", "")]
        ),
    }
    process = subprocess.Popen(
        [sys.executable, "-c", _INTERRUPTED_RUN, str(chunk_dir), str(markers), str(n_jobs)],
        env=env,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 60
        while len(list(chunk_dir.glob("chunk_*.nc"))) < 4:
            assert process.poll() is None, "the run ended before it could be interrupted"
            assert time.monotonic() < deadline, "no chunks written within 60 s"
            time.sleep(0.02)
    finally:
        os.killpg(process.pid, signal.SIGKILL)  # the run and its workers, nothing else
        process.wait()
    finished = {p.name: p.stat() for p in chunk_dir.glob("chunk_*.nc")}
    assert 4 <= len(finished) < 40

    evaluate = functools.partial(ishigami, marker_dir=str(markers))
    before = count_markers(markers)
    with warnings.catch_warnings():
        warnings.simplefilter("error", StaleChunkWarning)  # killed writes leave no bad chunk
        resumed = _run(samples, chunk_dir, evaluate=evaluate, chunk_size=50)
    assert count_markers(markers) - before == 40 - len(finished)
    for name, stat in finished.items():
        now = (chunk_dir / name).stat()
        assert (now.st_ino, now.st_mtime_ns) == (stat.st_ino, stat.st_mtime_ns), name
    assert not list(chunk_dir.glob(".*"))
    uninterrupted = _run(samples, tmp_path / "uninterrupted", chunk_size=50)
    assert resumed.identical(uninterrupted)
