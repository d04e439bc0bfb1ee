"""Signals and processes: ``recoil-uq run --n-jobs 2`` killed (SIGKILL) or terminated
(SIGTERM) in the middle of its chunks leaves no process behind (loky workers, the resource
trackers, a dask LocalCluster's workers), and the pipes of the program that started it reach
end-of-file; SIGTERM ends like Ctrl-C: one line with the resume hint, exit code 143.

Every process of a run is found through ``/proc``: the test gives the run an environment
variable with a value of its own, which every child inherits (workers started with
fork + exec included) and which survives the reparenting of an orphan.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest
import xarray as xr

from recoil_uq.study import store

REPO = Path(__file__).resolve().parents[2]
TAG = "RECOIL_UQ_TEST_PROCESS_TAG"
pytestmark = pytest.mark.skipif(
    not Path("/proc/self/environ").exists(), reason="lists processes through /proc (Linux)"
)

# 60 one-second runs in chunks of one: many small chunks, so that a kill lands among them.
STUDY = """\
[study]
name = "signals"
chunk_size = 1

[solver]
duration = 1.0

[[sweeps]]
phase_deg = {phases}

[design]
kind = "sweep"
"""
N_CHUNKS = 60
TERMINATED = "recoil-uq: terminated (SIGTERM); run the same command again to resume"


def tagged(tag: str) -> dict[int, str]:
    """PID -> command line of every live process whose environment holds ``TAG=tag``."""
    needle = f"{TAG}={tag}".encode()
    found = {}
    for entry in os.scandir("/proc"):
        if not entry.name.isdigit():
            continue
        try:
            if needle not in Path(entry.path, "environ").read_bytes().split(b"\0"):
                continue  # (a zombie's environment reads empty: it holds nothing)
            command = Path(entry.path, "cmdline").read_bytes().replace(b"\0", b" ")
        except OSError:  # gone meanwhile, or not ours to read
            continue
        found[int(entry.name)] = command.decode("utf-8", "replace").strip()
    return found


def start_run(tmp_path: Path, tag: str, *options: str) -> tuple[subprocess.Popen, Path]:
    study = tmp_path / "signals.toml"
    study.write_text(STUDY.format(phases=[6 * k for k in range(N_CHUNKS)]), encoding="utf-8")
    out = tmp_path / "out"
    env = {
        **os.environ,
        TAG: tag,
        "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]),
    }
    command = [sys.executable, "-m", "recoil_uq.cli", "run", str(study), "--out", str(out)]
    process = subprocess.Popen(
        [*command, "--n-jobs", "2", "--no-progress", *options],
        cwd=REPO,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    return process, out


def wait_for_chunks(process: subprocess.Popen, out: Path, tag: str, workers: str) -> dict:
    """Wait until chunks are being written by two workers; the run's processes then."""
    deadline = time.monotonic() + 120
    while True:
        assert process.poll() is None, process.communicate()[1].decode()
        assert time.monotonic() < deadline, "no chunks computed within 120 s"
        done = len(list((out / "chunks").glob("chunk_*.nc")))
        processes = tagged(tag)
        if done >= 2 and sum(workers in command for command in processes.values()) >= 2:
            assert done < N_CHUNKS, "the run finished before it could be killed"
            return processes
        time.sleep(0.05)


def wait_until_gone(tag: str, timeout: float = 10.0) -> tuple[float, dict[int, str]]:
    """Seconds until no process of ``tag`` is left (or ``timeout``), and those left."""
    start = time.monotonic()
    while (left := tagged(tag)) and time.monotonic() - start < timeout:
        time.sleep(0.02)
    return time.monotonic() - start, left


@pytest.fixture
def tag():
    """A tag of this test's run; whatever is left of it is killed afterwards, by PID."""
    value = uuid.uuid4().hex
    yield value
    for pid in tagged(value):
        try:
            os.kill(pid, signal.SIGKILL)
        except OSError:
            pass


def kill_and_check(
    tmp_path: Path, tag: str, signum: int, workers: str, *options: str
) -> tuple[int, str, dict[int, str]]:
    """Start the run, kill it with ``signum`` among its chunks; assert that its pipes reach
    EOF and that no process of it is left within 10 s. Returns the exit code, stderr and
    the processes there were before the kill."""
    process, out = start_run(tmp_path, tag, *options)
    before = wait_for_chunks(process, out, tag, workers)
    assert process.pid in before
    killed = time.monotonic()
    os.kill(process.pid, signum)  # the run alone: its workers are not signalled
    try:
        _, err = process.communicate(timeout=30)  # returns at EOF of stdout and stderr
    except subprocess.TimeoutExpired:
        pytest.fail(f"the caller's pipes stayed open 30 s after the kill: {tagged(tag)}")
    eof = time.monotonic() - killed
    gone, left = wait_until_gone(tag)
    assert left == {}, f"left behind: {left}"
    print(
        f"\n{signal.Signals(signum).name}: {len(before) - 1} child process(es); pipes at EOF "
        f"after {eof:.2f} s, none left after {eof + gone:.2f} s"
    )
    return process.returncode, err.decode("utf-8", "replace"), before


def test_sigkill_of_a_parallel_run_leaves_no_process_behind(tmp_path, tag):
    code, _, before = kill_and_check(tmp_path, tag, signal.SIGKILL, "loky")
    assert code == -signal.SIGKILL
    children = [command for pid, command in before.items() if "recoil_uq.cli" not in command]
    assert sum("popen_loky_posix" in c for c in children) == 2, children  # two workers
    assert any("resource_tracker" in c for c in children), children


def test_sigterm_of_a_parallel_run_ends_like_ctrl_c(tmp_path, tag):
    code, err, _ = kill_and_check(tmp_path, tag, signal.SIGTERM, "loky")
    assert code == 143, err
    assert err.splitlines() == [TERMINATED], err
    # what was computed is kept, and the rerun resumes from it (see test_faults)
    chunks = store.list_files(tmp_path / "out" / "chunks", "chunk_*.nc")
    assert 2 <= len(chunks) < N_CHUNKS
    assert not (tmp_path / "out" / store.LOCK_FILE).exists()  # released and removed


def test_sigkill_of_a_run_on_its_own_dask_cluster_leaves_no_process_behind(tmp_path, tag):
    pytest.importorskip("distributed")
    code, _, before = kill_and_check(
        tmp_path, tag, signal.SIGKILL, "spawn_main", "--backend", "dask"
    )
    assert code == -signal.SIGKILL
    assert sum("spawn_main" in command for command in before.values()) >= 2


def test_signals_inside_a_netcdf_write_wait_for_its_end(tmp_path, monkeypatch):
    """A SIGTERM whose handler raises, arriving in the middle of writing a chunk, takes
    effect after the file is complete (raised inside netCDF, it would leave xarray's lock
    held and the run hung)."""
    calls = []

    def handler(signum, frame):
        calls.append(signum)
        raise KeyboardInterrupt

    fsync = store._fsync_file

    def signalled_fsync(path):  # the signal arrives while the temporary file is open
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(0.05)  # a handler would run here
        assert calls == []
        fsync(path)

    monkeypatch.setattr(store, "_fsync_file", signalled_fsync)
    previous = signal.signal(signal.SIGTERM, handler)
    try:
        ds = xr.Dataset({"x": ("sample", [1.0, 2.0])})
        with pytest.raises(KeyboardInterrupt):
            store.save_dataset(ds, tmp_path / "a.nc")
        assert calls == [signal.SIGTERM]
        assert signal.getsignal(signal.SIGTERM) is handler  # the handler is back
    finally:
        signal.signal(signal.SIGTERM, previous)
    assert store.load_dataset(tmp_path / "a.nc").identical(ds)
    assert [p.name for p in tmp_path.iterdir()] == ["a.nc"]  # no temporary left
