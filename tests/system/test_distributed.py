"""The runner on dask.distributed: a real LocalCluster of worker processes.

The results must equal those of the local (loky) backend bit for bit, also when a worker
process is killed in the middle of a study.

Needs the optional dependencies ``pip install -e '.[test,dask]'`` (CI installs them).
Without dask.distributed these tests are skipped, with the reason in pytest's summary.
"""

from __future__ import annotations

import functools
import os
import re
import signal
import threading
import time
from pathlib import Path

import evaluators
import pytest
import xarray as xr
from evaluators import ishigami, ishigami_samples

import recoil_uq
from recoil_uq.cli import main
from recoil_uq.study import runner, store
from recoil_uq.study.pipeline import run_study
from recoil_uq.study.runner import chunk_path, open_backend, run_samples

try:
    import distributed
except ImportError as error:  # pragma: no cover - depends on the installation
    pytest.skip(
        f"DASK BACKEND NOT TESTED: dask.distributed is not installed ({error}); "
        "install it with pip install -e '.[test,dask]'",
        allow_module_level=True,
    )

REPO = Path(__file__).resolve().parents[2]
STUDY = REPO / "tests" / "studies" / "sobol_chunks.toml"  # 64 runs in 16 chunks

#: Attributes that differ between two runs of the same study by design.
_PER_RUN_ATTRS = ("created", "history", "study_source")


def _assert_bitwise_equal(a: xr.Dataset, b: xr.Dataset, drop_attrs=_PER_RUN_ATTRS) -> None:
    strip = lambda ds: ds.drop_attrs(deep=False).assign_attrs(  # noqa: E731
        {k: v for k, v in ds.attrs.items() if k not in drop_attrs}
    )
    assert strip(a).identical(strip(b))
    for name in a.variables:  # bit for bit, not just within a tolerance (NaN == NaN here)
        assert a[name].values.tobytes() == b[name].values.tobytes(), name


@pytest.fixture(scope="module")
def cluster():
    """Two worker processes with one thread each, as the issue asks."""
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
    ) as cluster:
        yield cluster


@pytest.fixture(scope="module")
def loky_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("loky") / "out"
    return run_study(STUDY, out, n_jobs=2, progress=False)


def test_dask_cluster_gives_the_loky_results_bit_for_bit(cluster, loky_run, tmp_path):
    result = run_study(
        STUDY, tmp_path / "out", backend="dask", scheduler=cluster.scheduler_address, progress=False
    )
    assert result.results.sizes["sample"] == 64
    assert (result.results["status"] == "ok").all()
    _assert_bitwise_equal(result.results, loky_run.results)
    _assert_bitwise_equal(
        store.load_dataset(result.results_path), store.load_dataset(loky_run.results_path)
    )
    for k in range(16):  # every chunk file, not only the combination
        _assert_bitwise_equal(
            store.load_dataset(chunk_path(tmp_path / "out" / "chunks", k)),
            store.load_dataset(chunk_path(loky_run.out_dir / "chunks", k)),
        )
    assert result.indices.drop_attrs().identical(loky_run.indices.drop_attrs())


def test_cli_backend_dask_on_a_scheduler_and_on_its_own_local_cluster(
    cluster, loky_run, tmp_path, capsys
):
    remote, local = tmp_path / "remote", tmp_path / "local"
    assert (
        main(
            [
                "run",
                str(STUDY),
                "--out",
                str(remote),
                "--backend",
                "dask",
                "--scheduler",
                cluster.scheduler_address,
                "--no-progress",
            ]
        )
        == 0
    )
    # --backend dask alone: the run starts (and stops) a LocalCluster of --n-jobs processes.
    assert (
        main(
            [
                "run",
                str(STUDY),
                "--out",
                str(local),
                "--backend",
                "dask",
                "--n-jobs",
                "2",
                "--no-progress",
            ]
        )
        == 0
    )
    assert "64 runs (0 failed)" in capsys.readouterr().out
    for out in (remote, local):
        _assert_bitwise_equal(store.load_dataset(out / "results.nc"), loky_run.results)


def test_scheduler_file(cluster, loky_run, tmp_path):
    """HPC jobs share the scheduler through a file (dask scheduler --scheduler-file)."""
    import json

    info = tmp_path / "scheduler.json"
    info.write_text(json.dumps({"address": cluster.scheduler_address}))
    result = run_study(STUDY, tmp_path / "out", backend="dask", scheduler=str(info), progress=False)
    _assert_bitwise_equal(result.results, loky_run.results)


def test_local_cluster_workers_are_single_threaded_processes():
    with open_backend("dask", n_jobs=2) as backend:
        client = backend.client
        assert backend.name == "dask" and "LocalCluster of 2" in backend.description
        info = client.scheduler_info(n_workers=-1)["workers"]
        assert len(info) == 2 and all(w["nthreads"] == 1 for w in info.values())
        pids = client.run(os.getpid)
        assert len(set(pids.values())) == 2 and os.getpid() not in pids.values()
        env = client.run(
            lambda: {name: os.environ.get(name) for name in runner.SINGLE_THREADED_ENV}
        )
        assert all(found == runner.SINGLE_THREADED_ENV for found in env.values()), env
    assert client.status == "closed"  # the run's own cluster is shut down with it


def test_an_existing_client_is_used_and_left_open(cluster, tmp_path):
    samples = ishigami_samples(300)
    with distributed.Client(cluster, set_as_default=False) as client:
        ds = run_samples(
            samples,
            ishigami,
            chunk_dir=tmp_path / "a",
            chunk_size=25,
            backend="dask",
            scheduler=client,
            progress=False,
        )
        assert client.status == "running"
    reference = run_samples(
        samples, ishigami, chunk_dir=tmp_path / "b", chunk_size=25, n_jobs=1, progress=False
    )
    _assert_bitwise_equal(ds, reference, drop_attrs=())


def _kill_a_busy_worker_after_first_chunk(client, chunk_dir: Path, killed: dict) -> None:
    """Watcher thread: once a chunk is on disk, SIGKILL a worker process that is running a
    chunk at that moment (so that a chunk in progress is lost and must be run again)."""
    pids = client.run(os.getpid)  # worker address -> pid of its process
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not killed:
        if any(chunk_dir.glob("chunk_*.nc")):
            busy = [address for address, keys in client.processing().items() if keys]
            if busy:
                killed.update(
                    address=busy[0],
                    pid=pids[busy[0]],
                    chunks_on_disk=len(list(chunk_dir.glob("chunk_*.nc"))),
                )
                os.kill(killed["pid"], signal.SIGKILL)
                return
        time.sleep(0.005)


@pytest.fixture
def own_cluster():
    """A cluster of its own for a test that kills one of its workers."""
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
        ) as cluster,
        distributed.Client(cluster, set_as_default=False) as client,
    ):
        yield cluster, client


def _kill_a_worker_in_the_middle_of_a_chunk(
    client, chunk_dir: Path, markers: Path, killed: dict
) -> None:
    """Watcher thread: once a chunk is on disk, SIGKILL the worker process that started a
    chunk less than 0.1 s ago (each takes 0.4 s: it is certainly still computing it)."""
    pids = set(client.run(os.getpid).values())
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if any(chunk_dir.glob("chunk_*.nc")):
            now = time.time()
            for marker in markers.iterdir():
                key, pid = _marker_fields(marker)
                if pid in pids and now - marker.stat().st_mtime < 0.1:
                    os.kill(pid, signal.SIGKILL)
                    killed.update(
                        pid=pid, chunk=key, chunks_on_disk=len(list(chunk_dir.glob("chunk_*.nc")))
                    )
                    return
        time.sleep(0.005)


def _marker_fields(marker: Path) -> tuple[str, int]:
    """(chunk key, pid) of a marker ``<repr of x1[0]>.<pid>.<uuid>`` of evaluators.ishigami."""
    key, pid, _ = marker.name.rsplit(".", 2)
    return key, int(pid)


def test_killed_worker_costs_nothing_but_its_chunk(own_cluster, tmp_path):
    """A worker process killed in the middle of a chunk: that chunk is run again elsewhere,
    nothing finished is lost, and the dataset is complete and the same bit for bit.

    (With joblib's default handling the chunk would have been scattered to one worker ahead
    of its task and died with it: FutureCancelledError. See runner._Rows.)"""
    cluster, client = own_cluster
    samples = ishigami_samples(1200)  # 24 chunks of 50, 0.4 s each
    markers = tmp_path / "markers"
    markers.mkdir()
    evaluate = functools.partial(ishigami, delay=0.4, marker_dir=str(markers))
    chunk_dir = tmp_path / "chunks"
    killed: dict = {}
    watcher = threading.Thread(
        target=_kill_a_worker_in_the_middle_of_a_chunk,
        args=(client, chunk_dir, markers, killed),
        daemon=True,
    )
    watcher.start()
    ds = run_samples(
        samples,
        evaluate,
        chunk_dir=chunk_dir,
        chunk_size=50,
        backend="dask",
        scheduler=client,
        progress=False,
    )
    watcher.join(timeout=10)
    assert killed, "no worker was killed during the run"
    assert 1 <= killed["chunks_on_disk"] < 24
    with pytest.raises(ProcessLookupError):  # it really is dead
        os.kill(killed["pid"], 0)
    evaluations: dict[str, int] = {}
    for marker in markers.iterdir():
        key, _ = _marker_fields(marker)
        evaluations[key] = evaluations.get(key, 0) + 1
    assert len(evaluations) == 24  # every chunk was evaluated,
    assert evaluations[killed["chunk"]] >= 2  # the one lost with the worker once more
    reference = run_samples(
        samples, ishigami, chunk_dir=tmp_path / "reference", chunk_size=50, n_jobs=1, progress=False
    )
    _assert_bitwise_equal(ds, reference, drop_attrs=())
    assert sorted(p.name for p in chunk_dir.iterdir()) == [
        chunk_path(chunk_dir, k).name for k in range(24)
    ]


def test_killed_worker_during_a_real_study(own_cluster, loky_run, tmp_path):
    """The same with the solver, through run_study: the study's results equal loky's."""
    cluster, client = own_cluster
    out = tmp_path / "out"
    killed: dict = {}
    watcher = threading.Thread(
        target=_kill_a_busy_worker_after_first_chunk,
        args=(client, out / "chunks", killed),
        daemon=True,
    )
    watcher.start()
    result = run_study(STUDY, out, backend="dask", scheduler=client, progress=False)
    watcher.join(timeout=10)
    assert killed, "no worker was killed during the run"
    assert killed["chunks_on_disk"] < 16
    _assert_bitwise_equal(result.results, loky_run.results)
    # The nanny brought the killed worker back: the cluster is whole again.
    client.wait_for_workers(2, timeout=30)
    assert killed["pid"] not in client.run(os.getpid).values()


def test_a_failing_model_is_not_retried_forever(cluster, tmp_path):
    """A model error on a worker is the model's error, raised in the driver at once."""
    with pytest.raises(ValueError, match="9 samples along 'sample' for chunk 0 of 10 rows"):
        run_samples(
            ishigami_samples(10),
            evaluators.wrong_length,
            chunk_dir=tmp_path,
            chunk_size=10,
            backend="dask",
            scheduler=cluster.scheduler_address,
            progress=False,
        )
    assert not list(tmp_path.glob("chunk_*.nc"))


def test_no_worker_is_a_clear_error(tmp_path):
    with distributed.LocalCluster(n_workers=0, processes=True, dashboard_address=":0") as empty:
        with pytest.raises(
            ValueError,
            match=r"scheduler: .*no dask worker joined the "
            r"scheduler within 0.5 s.*dask worker tcp://",
        ):
            with open_backend("dask", scheduler=empty.scheduler_address, wait_for_workers=0.5):
                pass  # pragma: no cover


def test_workers_with_other_versions_are_refused(cluster, monkeypatch, tmp_path):
    """Bit-for-bit equality needs the same recoil_uq and numpy on the workers."""
    real = recoil_uq.__version__
    monkeypatch.setattr("recoil_uq.study.runner.__version__", "9.9.9")  # this process only
    with pytest.raises(
        ValueError,
        match=rf"scheduler: .*worker tcp://\S+ runs recoil_uq "
        rf"{re.escape(real)}, numpy .*this process recoil_uq "
        r"9\.9\.9.*install the same versions",
    ):
        run_samples(
            ishigami_samples(10),
            ishigami,
            chunk_dir=tmp_path / "chunks",
            chunk_size=5,
            backend="dask",
            scheduler=cluster.scheduler_address,
            progress=False,
        )
    assert not list((tmp_path / "chunks").glob("chunk_*"))


def test_workers_without_single_threaded_blas_are_pointed_out(monkeypatch):
    for name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        monkeypatch.delenv(name, raising=False)
    # Threads of this process as workers (no nanny to set the environment).
    with distributed.LocalCluster(n_workers=1, processes=False, dashboard_address=":0") as c:
        with pytest.warns(RuntimeWarning, match="OMP_NUM_THREADS=1 / OPENBLAS_NUM_THREADS=1"):
            with open_backend("dask", scheduler=c.scheduler_address) as backend:
                assert backend.client.status == "running"
