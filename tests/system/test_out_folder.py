"""The output folder of ``recoil-uq run``: its lock, what an interrupted folder says, folders
that cannot be written, and ``--backend dask`` without dask.

- Two runs on one ``--out``: the second is refused in one line naming the lock file and the
  PID that holds it (it does not wait: a run that waited would find every chunk done and
  only repeat the analysis, and a mistaken second job should fail at once, visibly).
- ``run`` copies the study into ``OUT/study.toml`` before its first chunk; ``analyze`` and
  ``report`` on a folder without results then say how far the run got and how to resume,
  or that a run is still in progress.
- A folder that cannot be written ends ``run``, ``analyze`` and ``report`` in one line
  naming it, exit code 2, the folder unchanged (no traceback).
"""

from __future__ import annotations

import ctypes
import errno
import json
import os
import re
import shutil
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest
from cli_checks import assert_refused, snapshot

import recoil_uq
from recoil_uq.cli import main
from recoil_uq.study import store

REPO = Path(__file__).resolve().parents[2]

SWEEP = """\
[study]
name = "folder"
chunk_size = 1

[solver]
duration = {duration}

[[sweeps]]
phase_deg = {phases}

[design]
kind = "sweep"
"""


def _study(path: Path, phases, duration: float = 0.5) -> Path:
    path.write_text(SWEEP.format(duration=duration, phases=list(phases)), encoding="utf-8")
    return path


def _env() -> dict[str, str]:
    return {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]),
    }


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A finished run of three short runs (three chunks)."""
    root = tmp_path_factory.mktemp("finished")
    study = _study(root / "sweep.toml", [0, 120, 240])
    out = root / "out"
    assert main(["run", str(study), "--out", str(out), "--no-progress"]) == 0
    return study, out


# --------------------------------------------------------------------------------------------
# the lock


def test_a_run_on_a_locked_out_is_refused_in_one_line(finished, capsys):
    study, out = finished
    assert not (out / store.LOCK_FILE).exists()  # a finished run leaves no lock file
    with store.locked(out):  # as if another run held the folder
        err = assert_refused(
            ["run", str(study), "--out", str(out), "--no-progress"],
            out,
            capsys,
            f"{out / store.LOCK_FILE}: locked by PID {os.getpid()} on ",
            "another recoil-uq run is writing into this folder",
            "choose another --out",
        )
    assert "Traceback" not in err
    assert not (out / store.LOCK_FILE).exists()


def test_a_lock_file_left_by_a_killed_run_is_taken_over(finished, tmp_path, capsys):
    study, _ = finished
    out = tmp_path / "out"
    out.mkdir()
    (out / store.LOCK_FILE).write_text("PID 999999 on elsewhere since yesterday\n")
    assert store.lock_holder(out) is None  # nobody holds it: the kernel released it
    assert main(["run", str(study), "--out", str(out), "--no-progress"]) == 0
    assert not (out / store.LOCK_FILE).exists()


def test_two_runs_on_one_out_do_not_both_compute(tmp_path, capsys):
    """A run in progress (a subprocess): a second run is refused naming its PID, a report
    says it is in progress; once it is terminated the report says how far it got."""
    study = _study(tmp_path / "long.toml", range(0, 360, 9), duration=1.0)  # 40 chunks
    out = tmp_path / "out"
    first = subprocess.Popen(
        [sys.executable, "-m", "recoil_uq.cli", "run", str(study), "--out", str(out)]
        + ["--no-progress"],
        cwd=REPO,
        env=_env(),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    try:
        deadline = time.monotonic() + 120
        while not list((out / "chunks").glob("chunk_*.nc")):
            assert first.poll() is None, first.stderr.read().decode()
            assert time.monotonic() < deadline, "no chunk within 120 s"
            time.sleep(0.05)
        assert (out / "study.toml").read_text() == study.read_text()  # copied first
        code = main(["run", str(study), "--out", str(out), "--no-progress"])
        err = capsys.readouterr().err
        assert code == 2 and err.count("\n") == 1, err
        assert f"{out / store.LOCK_FILE}: locked by PID {first.pid} on " in err, err
        assert main(["report", str(out)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "Traceback" not in err, err
        assert f"{out}: a run is in progress (PID {first.pid} on " in err, err
        assert "chunks; wait for it to finish" in err
    finally:
        first.send_signal(signal.SIGTERM)
        assert first.wait(timeout=60) == 143
        first.stderr.close()
    done = len(list((out / "chunks").glob("chunk_*.nc")))
    assert 1 <= done < 40
    assert main(["report", str(out)]) == 2
    err = capsys.readouterr().err
    assert err == (
        f"recoil-uq: error: {out}: interrupted at {done}/40 chunks; rerun "
        f"`recoil-uq run {out / 'study.toml'} --out {out}` to resume\n"
    )


def test_a_lock_file_removed_meanwhile_is_not_the_one_locked(tmp_path, monkeypatch):
    """A run that opened the lock file just before its holder removed it (on leaving) must
    not lock the removed file, which a third run could not see: it locks a new one."""
    path = tmp_path / store.LOCK_FILE
    path.write_text("")
    stale = os.open(path, os.O_RDWR)  # opened before the holder removed it
    path.unlink()
    real_open, handed = os.open, []

    def open_first_the_stale_one(file, flags, *args, **kwargs):
        if not handed and Path(file) == path:
            handed.append(stale)
            return stale
        return real_open(file, flags, *args, **kwargs)

    monkeypatch.setattr(os, "open", open_first_the_stale_one)
    with store.locked(tmp_path):
        monkeypatch.undo()
        assert handed == [stale] and path.is_file()  # the file at the path is the one held
        assert store.lock_holder(tmp_path).startswith(f"PID {os.getpid()} on ")
        with pytest.raises(store.LockHeldError, match="locked by PID"):
            with store.locked(tmp_path):
                pass
    assert not path.exists()


# --------------------------------------------------------------------------------------------
# an interrupted folder


@pytest.mark.parametrize("stop_at, done", [(1, 0), (4, 3)])
def test_an_interrupted_folder_says_how_far_it_got_and_how_to_resume(
    stop_at, done, tmp_path, monkeypatch, capsys
):
    study = _study(tmp_path / "sweep.toml", [0, 72, 144, 216, 288])  # 5 chunks
    out = tmp_path / "out"
    calls = []

    def interrupted(samples, **options):  # Ctrl-C during the solve of chunk stop_at
        calls.append(len(samples))
        if len(calls) == stop_at:
            raise KeyboardInterrupt
        return recoil_uq.simulate(samples, **options)

    monkeypatch.setattr("recoil_uq.study.pipeline.simulate", interrupted)
    assert main(["run", str(study), "--out", str(out), "--no-progress"]) == 130
    capsys.readouterr()
    monkeypatch.undo()
    assert (out / "study.toml").read_text() == study.read_text()
    assert not (out / "results.nc").exists() and not (out / store.LOCK_FILE).exists()
    finished = {p.name: p.stat().st_ino for p in (out / "chunks").glob("chunk_*.nc")}
    assert len(finished) == done
    expected = (
        f"recoil-uq: error: {out}: interrupted at {done}/5 chunks; rerun "
        f"`recoil-uq run {out / 'study.toml'} --out {out}` to resume\n"
    )
    for command in ("analyze", "report"):
        assert main([command, str(out)]) == 2
        assert capsys.readouterr().err == expected

    # the command it names resumes the run (the finished chunks are kept)
    rerun = re.search(r"`recoil-uq (.*)` to resume", expected).group(1).split()
    assert main([*rerun, "--no-progress"]) == 0
    assert store.load_dataset(out / "results.nc").sizes["sample"] == 5
    for name, inode in finished.items():
        assert (out / "chunks" / name).stat().st_ino == inode


def test_a_folder_of_no_run_keeps_the_plain_message(tmp_path, capsys):
    assert main(["report", str(tmp_path)]) == 2
    assert "no results file; run the study first" in capsys.readouterr().err


# --------------------------------------------------------------------------------------------
# folders that cannot be written

_LIBC = ctypes.CDLL(None, use_errno=True) if sys.platform.startswith("linux") else None
_PR_CAPBSET_DROP = 24
_CAP_DAC_OVERRIDE, _CAP_DAC_READ_SEARCH = 1, 2


def _as_an_ordinary_user() -> None:
    """``preexec_fn``: as root, drop the capabilities that bypass permission bits from the
    bounding set, so that the program started obeys them like any user does."""
    if os.geteuid() == 0 and _LIBC is not None:
        for capability in (_CAP_DAC_OVERRIDE, _CAP_DAC_READ_SEARCH):
            if _LIBC.prctl(_PR_CAPBSET_DROP, capability, 0, 0, 0) != 0:
                raise OSError(ctypes.get_errno(), "prctl(PR_CAPBSET_DROP)")


_DRIVER = """
import contextlib, io, json, sys
from recoil_uq.cli import main
done = []
for argv in json.loads(sys.argv[1]):
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        code = main(argv)
    done.append([code, err.getvalue()])
print(json.dumps(done))
"""


def _run_unprivileged(*commands: list[str]) -> list[tuple[int, str]]:
    """The exit code and stderr of each ``recoil-uq`` command, in one process run as an
    ordinary user would."""
    process = subprocess.run(
        [sys.executable, "-c", _DRIVER, json.dumps(commands)],
        cwd=REPO,
        env=_env(),
        capture_output=True,
        text=True,
        timeout=300,
        preexec_fn=_as_an_ordinary_user,
    )
    assert process.returncode == 0, process.stderr
    return [tuple(item) for item in json.loads(process.stdout.splitlines()[-1])]


def _read_only(*paths: Path) -> None:
    for path in paths:
        path.chmod(path.stat().st_mode & ~(stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH))


@pytest.fixture
def read_only_folders(finished, tmp_path):
    """Copies of the finished run: ``all`` read-only, ``chunks`` with only its chunk folder
    read-only; ``parent``, a read-only folder to create an output folder in."""
    folders = {name: tmp_path / name for name in ("all", "chunks", "parent")}
    shutil.copytree(finished[1], folders["all"])
    shutil.copytree(finished[1], folders["chunks"])
    folders["parent"].mkdir()
    probe = tmp_path / "probe"
    probe.mkdir()
    _read_only(probe)
    check = subprocess.run(
        [sys.executable, "-c", f"open({str(probe / 'x')!r}, 'w')"],
        capture_output=True,
        preexec_fn=_as_an_ordinary_user,
    )
    if check.returncode == 0:
        pytest.skip("cannot make a folder read-only for this user (capabilities kept)")
    _read_only(*folders["all"].rglob("*"), folders["all"])
    _read_only(folders["chunks"] / "chunks", folders["parent"])
    yield folders
    for path in tmp_path.rglob("*"):  # let pytest clean up
        path.chmod(path.stat().st_mode | stat.S_IWUSR)


def test_read_only_folders_end_in_one_line(finished, read_only_folders):
    study, _ = finished
    folders = read_only_folders
    before = {name: snapshot(path) for name, path in folders.items()}
    new = folders["parent"] / "out"
    run = ["run", str(study), "--no-progress", "--out"]
    cases = [
        (run + [str(folders["all"])], f"{folders['all']}: cannot write into this folder"),
        (["analyze", str(folders["all"])], f"{folders['all']}: cannot write into this folder"),
        (["report", str(folders["all"])], f"{folders['all']}: cannot write into this folder"),
        (
            run + [str(folders["chunks"])],
            f"{folders['chunks'] / 'chunks'}: cannot write into this folder",
        ),
        (run + [str(new)], f"{new}: cannot create this folder"),
    ]
    outcomes = _run_unprivileged(*(argv for argv, _ in cases))
    for (argv, expected), (code, err) in zip(cases, outcomes):
        assert code == 2, (argv, err)
        assert err.startswith("recoil-uq: error: ") and err.count("\n") == 1, (argv, err)
        assert expected in err and "Permission denied" in err, (argv, err)
    assert {name: snapshot(path) for name, path in folders.items()} == before  # nothing lost
    assert not new.exists()


def test_a_file_that_cannot_be_written_is_named(tmp_path, monkeypatch):
    """The write itself refused (a disk full, a file system gone read-only): the target
    named, the file it replaces intact, no temporary left; still an OSError."""
    target = store.save_text("old", tmp_path / "a.txt")

    def full(self, data):
        raise OSError(errno.ENOSPC, "No space left on device", str(self))

    monkeypatch.setattr(Path, "write_bytes", full)
    with pytest.raises(store.WriteError, match=r"a\.txt: cannot write it \(No space left"):
        store.save_text("new", target)
    monkeypatch.undo()
    assert target.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["a.txt"]
    assert issubclass(store.WriteError, OSError) and issubclass(
        store.WriteError, recoil_uq.RecoilUQError
    )


# --------------------------------------------------------------------------------------------
# --backend dask without dask


def test_backend_dask_without_dask_leaves_out_untouched(finished, tmp_path, monkeypatch, capsys):
    study, out = finished
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed fails
    for target in (out, tmp_path / "new"):
        assert_refused(
            ["run", str(study), "--out", str(target), "--backend", "dask", "--no-progress"],
            target,
            capsys,
            "--backend: 'dask': needs dask.distributed, which is not installed",
            "pip install 'recoil_uq[dask]'",
        )
