"""The recoil-uq command line and the study pipeline behind it, end to end with the solver.

The studies are tiny (a few short runs) so that the real solver stays cheap.
"""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr
from cli_checks import assert_refused, snapshot

import recoil_uq
from recoil_uq.cli import _simulate_options, build_parser, main
from recoil_uq.model.factors import FACTOR_NAMES
from recoil_uq.study import store
from recoil_uq.study.parser import load_study
from recoil_uq.study.pipeline import RunError, analysis_file, analyze_dir, run_study
from recoil_uq.study.plan import build_design

REPO = Path(__file__).resolve().parents[2]

SOBOL = """\
[study]
name = "tiny sobol"
seed = {seed}
chunk_size = 4
outputs = ["max_clearance", "min_clearance"]

[solver]
duration = 1.0

[design]
kind = "sobol"
n = 4

[factors]
phase_deg = {{}}
heave_amplitude = {{}}

[analysis]
num_resamples = 10
"""

SWEEP = """\
[study]
name = "phase sweep"
chunk_size = 1

[solver]
duration = {duration}

[[sweeps]]
phase_deg = {phases}

[design]
kind = "sweep"
"""

#: Attributes that differ between two runs of the same study by design.
_PER_RUN_ATTRS = ("created", "history", "study_source")


def _write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


def _without_run_attrs(ds: xr.Dataset) -> xr.Dataset:
    return ds.drop_attrs(deep=False).assign_attrs(
        {k: v for k, v in ds.attrs.items() if k not in _PER_RUN_ATTRS}
    )


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A tiny Sobol' study run through the command line into OUT."""
    root = tmp_path_factory.mktemp("finished")
    study = _write(root / "tiny.toml", SOBOL.format(seed=7))
    out = root / "out"
    assert main(["run", str(study), "--out", str(out), "--no-progress"]) == 0
    return study, out


def test_run_writes_results_indices_and_provenance(finished):
    study, out = finished
    assert sorted(p.name for p in out.iterdir()) == [
        "chunks",
        "convergence.nc",
        "indices.nc",
        "results.nc",
        "study.toml",
    ]
    assert len(list((out / "chunks").glob("chunk_*.nc"))) == 4  # 16 runs, chunks of 4
    results = store.load_dataset(out / "results.nc")
    assert results.sizes["sample"] == 16
    np.testing.assert_array_equal(results["sample"].values, np.arange(16))
    assert set(FACTOR_NAMES) <= set(results.coords)
    assert results["water_depth"].attrs["units"] == "m"
    assert results["collision"].dtype == bool
    text = study.read_text()
    attrs = results.attrs
    assert attrs["study_text"] == text == (out / "study.toml").read_text()
    assert attrs["study_sha256"] == store.sha256_text(text)
    assert attrs["seed"] == 7 and attrs["design_kind"] == "sobol"
    assert attrs["recoil_uq_version"] == recoil_uq.__version__
    assert attrs["solver_options"] == '{"duration": 1.0}'
    assert '"water_depth": "m"' in attrs["factor_units"]
    indices = store.load_dataset(out / "indices.nc")
    assert {"S1", "ST"} <= set(indices.data_vars)
    assert list(indices["output"].values) == ["max_clearance", "min_clearance"]
    assert indices.attrs["study_sha256"] == attrs["study_sha256"]


def test_a_run_alone_equals_its_row_in_the_results(finished):
    _, out = finished
    results = store.load_dataset(out / "results.nc")
    for k in (0, 13):
        row = pd.DataFrame({name: [results[name].values[k]] for name in FACTOR_NAMES})
        alone = recoil_uq.simulate(row, duration=1.0).isel(sample=0)
        stored = results.isel(sample=k)
        for name, variable in alone.data_vars.items():
            assert (
                np.asarray(stored[name].values).tobytes()
                == np.asarray(variable.values).astype(stored[name].dtype).tobytes()
            ), (k, name)


def test_rerun_reuses_everything_and_same_seed_is_identical(finished, tmp_path):
    study, out = finished
    chunks = {p.name: p.stat().st_mtime_ns for p in (out / "chunks").iterdir()}
    first = store.load_dataset(out / "results.nc")
    assert main(["run", str(study), "--out", str(out), "--no-progress"]) == 0
    assert {p.name: p.stat().st_mtime_ns for p in (out / "chunks").iterdir()} == chunks
    again = store.load_dataset(out / "results.nc")
    assert _without_run_attrs(again).identical(_without_run_attrs(first))
    # Same seed, another directory, in parallel and with other chunks: the same results.
    other = tmp_path / "other"
    copy = _write(tmp_path / "copy.toml", study.read_text())
    assert (
        main(
            [
                "run",
                str(copy),
                "--out",
                str(other),
                "--n-jobs",
                "2",
                "--chunk-size",
                "3",
                "--no-progress",
            ]
        )
        == 0
    )
    parallel = store.load_dataset(other / "results.nc")
    assert _without_run_attrs(parallel).identical(_without_run_attrs(first))
    assert (
        store.load_dataset(other / "indices.nc")
        .drop_attrs()
        .identical(store.load_dataset(out / "indices.nc").drop_attrs())
    )


def test_analyze_rewrites_the_indices_from_the_stored_study(finished, capsys):
    _, out = finished
    before = store.load_dataset(out / "indices.nc")
    (out / "indices.nc").unlink()
    assert main(["analyze", str(out)]) == 0
    assert "indices.nc" in capsys.readouterr().out
    after = store.load_dataset(out / "indices.nc")
    assert after.drop_attrs().identical(before.drop_attrs())


def test_bad_input_is_refused_before_any_work(finished, tmp_path, capsys):
    study, out = finished
    bad_n = _write(tmp_path / "bad_n.toml", SOBOL.format(seed=7).replace("n = 4", "n = 1000"))
    bad_toml = _write(tmp_path / "bad.toml", "[study\nname = 1\n")
    unknown = _write(
        tmp_path / "unknown.toml", SOBOL.format(seed=7).replace("duration = 1.0", "duraton = 1.0")
    )
    cases = [
        (["run", str(bad_n), "--out", str(out)], ("bad_n.toml", "design.n = 1000", "power of two")),
        (["run", str(bad_toml), "--out", str(out)], ("bad.toml", "TOML")),
        (["run", str(unknown), "--out", str(out)], ("solver.duraton", "did you mean")),
        (["run", str(tmp_path / "missing.toml"), "--out", str(out)], ("missing.toml",)),
        (["run", str(study), "--out", str(out), "--n-jobs", "0"], ("--n-jobs", "'0'", "allowed")),
        (["run", str(study), "--out", str(out), "--chunk-size", "-3"], ("--chunk-size", "allowed")),
        (["run", str(study), "--out", str(out), "--chunk-size", "x"], ("--chunk-size",)),
        (["run", str(study)], ("--out",)),
        (["run", str(study), "--out", str(out), "--bogus"], ("--bogus",)),
        (["frobnicate"], ("frobnicate",)),
    ]
    for argv, expected in cases:
        assert_refused(argv, out, capsys, *expected)
    # Chunks written with another chunk size: resume with it, or start fresh.
    assert_refused(
        ["run", str(study), "--out", str(out), "--chunk-size", "5"],
        out,
        capsys,
        "chunk size 4",
        "--fresh",
    )
    # A new directory is not even created for bad input.
    assert_refused(
        ["run", str(bad_n), "--out", str(tmp_path / "new")], tmp_path / "new", capsys, "design.n"
    )
    assert_refused(
        ["analyze", str(tmp_path / "nothing")],
        tmp_path / "nothing",
        capsys,
        "results.nc",
        "run the study first",
    )
    # The library refuses the same way (for callers other than the command line).
    before = snapshot(out)
    for options, match in (
        ({"n_jobs": 0}, "--n-jobs: 0: allowed"),
        ({"chunk_size": 0}, "--chunk-size: 0: allowed"),
        ({"n_jobs": 1.5}, "--n-jobs"),
    ):
        with pytest.raises(RunError, match=match):
            run_study(study, out, fresh=True, **options)
    assert snapshot(out) == before


def test_output_of_another_study_is_refused_unless_fresh(finished, tmp_path, capsys):
    _, finished_out = finished
    out = tmp_path / "out"
    first = _write(tmp_path / "first.toml", SOBOL.format(seed=7))
    other = _write(tmp_path / "other.toml", SOBOL.format(seed=8))
    assert main(["run", str(first), "--out", str(out), "--no-progress"]) == 0
    assert_refused(
        ["run", str(other), "--out", str(out)], out, capsys, "different study", "--fresh"
    )
    (out / "results.nc").unlink()  # the chunks alone are enough to refuse
    assert_refused(["run", str(other), "--out", str(out)], out, capsys, "chunk")
    assert main(["run", str(other), "--out", str(out), "--fresh", "--no-progress"]) == 0
    results = store.load_dataset(out / "results.nc")
    assert results.attrs["seed"] == 8
    with pytest.raises(RunError, match="different study"):
        run_study(first, out, progress=False)
    assert not results.identical(store.load_dataset(finished_out / "results.nc"))


def test_a_failing_run_destroys_nothing_and_resumes(tmp_path, monkeypatch):
    study = _write(tmp_path / "sweep.toml", SWEEP.format(duration=0.5, phases=[0, 90, 180]))
    out = tmp_path / "out"
    first = run_study(study, out, progress=False)
    finished = snapshot(out)
    (out / "chunks" / "chunk_000001.nc").unlink()
    (out / "chunks" / "chunk_000002.nc").unlink()
    calls = []

    def crashing(samples, **options):  # the solver dies on its second call
        calls.append(len(samples))
        if len(calls) == 2:
            raise RuntimeError("solver crashed")
        return recoil_uq.simulate(samples, **options)

    monkeypatch.setattr("recoil_uq.study.pipeline.simulate", crashing)
    with pytest.raises(RuntimeError, match="solver crashed"):  # a bug keeps its traceback
        main(["run", str(study), "--out", str(out), "--no-progress"])
    now = snapshot(out)
    for name in ("results.nc", "indices.nc", "study.toml", "chunks/chunk_000000.nc"):
        assert now[name] == finished[name], name
    assert "chunks/chunk_000001.nc" in now and "chunks/chunk_000002.nc" not in now
    monkeypatch.undo()
    again = run_study(study, out, progress=False)
    assert _without_run_attrs(again.results).identical(_without_run_attrs(first.results))


def test_out_that_is_a_file_is_refused(tmp_path, capsys):
    study = _write(tmp_path / "s.toml", SOBOL.format(seed=1))
    target = _write(tmp_path / "out", "not a directory")
    assert main(["run", str(study), "--out", str(target)]) == 2
    assert "not a directory" in capsys.readouterr().err
    assert target.read_text() == "not a directory"


def test_help_explains_commands(capsys):
    assert main(["--help"]) == 0
    text = capsys.readouterr().out
    assert "run" in text and "analyze" in text
    assert main(["run", "--help"]) == 0
    text = capsys.readouterr().out
    for word in ("results.nc", "indices.nc", "Resume", "--fresh", "--n-jobs", "--chunk-size"):
        assert word in text
    assert main([]) == 2


def test_killed_cli_run_resumes(tmp_path):
    """SIGKILL mid-study, then the same command again: done chunks are kept, the result is
    that of an uninterrupted run."""
    phases = list(range(0, 360, 30))  # 12 runs, one chunk each
    study = _write(tmp_path / "sweep.toml", SWEEP.format(duration=1.0, phases=phases))
    out = tmp_path / "out"
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]),
    }
    command = [
        sys.executable,
        "-m",
        "recoil_uq.cli",
        "run",
        str(study),
        "--out",
        str(out),
        "--no-progress",
    ]
    process = subprocess.Popen(
        command, env=env, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    )
    try:
        deadline = time.monotonic() + 60
        while len(list(out.glob("chunks/chunk_*.nc"))) < 3:
            assert process.poll() is None, process.stderr.read().decode()
            assert time.monotonic() < deadline, "no chunks within 60 s"
            time.sleep(0.02)
    finally:
        os.killpg(process.pid, signal.SIGKILL)
        process.wait()
        process.stderr.close()
    done = {p.name: p.stat() for p in out.glob("chunks/chunk_*.nc")}
    assert 3 <= len(done) < 12 and not (out / "results.nc").exists()

    resumed = subprocess.run(command, env=env, capture_output=True, text=True, timeout=120)
    assert resumed.returncode == 0, resumed.stderr
    assert "warning" not in resumed.stderr  # nothing half-written was found
    for name, stat in done.items():
        now = (out / "chunks" / name).stat()
        assert (now.st_ino, now.st_mtime_ns) == (stat.st_ino, stat.st_mtime_ns), name
    reference = run_study(study, tmp_path / "reference", progress=False).results
    assert _without_run_attrs(store.load_dataset(out / "results.nc")).identical(
        _without_run_attrs(reference)
    )
    assert analyze_dir(out).indices.sizes["sample"] == 12


STUDIES = sorted((REPO / "tests" / "studies").glob("*.toml"))


@pytest.mark.parametrize("study", STUDIES, ids=[p.stem for p in STUDIES])
def test_every_small_study_runs_end_to_end(study, tmp_path):
    out = tmp_path / "out"
    n_jobs = "2" if study.stem == "sobol_small" else "1"
    assert main(["run", str(study), "--out", str(out), "--n-jobs", n_jobs, "--no-progress"]) == 0
    results = store.load_dataset(out / "results.nc")
    design = build_design(load_study(study))
    assert results.sizes["sample"] == len(design)
    for name in design.samples.columns:
        np.testing.assert_array_equal(results[name].values, design.samples[name].to_numpy())
    assert (results["status"] == "ok").all()
    indices = store.load_dataset(out / analysis_file(design.kind))
    assert indices.attrs["design_kind"] == design.kind
    assert analyze_dir(out).indices.drop_attrs().identical(indices.drop_attrs())


@pytest.mark.parametrize(
    "argv, expected",
    [
        (
            ["simulate", "--duration", "-1"],
            "option 'duration' = -1.0: allowed: a number in (0, 3600] s",
        ),
        (
            ["simulate", "--time-step", "0"],
            "option 'time_step' = 0.0: allowed: a number in (0, 3600] s",
        ),
        (["simulate", "--duration", "1", "--time-step", "2"], "at most the duration"),
    ],
)
def test_bad_simulate_options_give_one_line_not_a_traceback(argv, expected, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("recoil-uq: error: ") and err.count("\n") == 1 and expected in err, err


def test_simulate_defaults_equal_solver_options_name_for_name():
    """``recoil-uq simulate`` with no option gives the SolverOptions defaults: every argparse
    default, through the flags' mapping (--no-drag, --anti-recoil, --png), equals the field."""
    args = build_parser().parse_args(["simulate"])
    options = _simulate_options(args)
    defaults = {f.name: f.default for f in dataclasses.fields(recoil_uq.SolverOptions)}
    assert set(options) <= set(defaults)
    for name, value in options.items():
        assert value == defaults[name] and type(value) is type(defaults[name]), name
    # the flags: off by default, and mapped onto their option when given
    assert (args.no_drag, args.anti_recoil, args.png) == (False, False, None)
    flags = _simulate_options(
        build_parser().parse_args(["simulate", "--no-drag", "--anti-recoil", "--png", "x.png"])
    )
    assert (flags["drag"], flags["anti_recoil"], flags["keep_time_series"]) == (False, True, True)
    # every option the command line declares reaches simulate
    assert {name for name in vars(args) if name in defaults} <= set(options)


def test_failed_runs_refused_by_the_uncertainty_analysis_give_one_line(
    tmp_path, monkeypatch, capsys
):
    def one_failure(samples, **options):  # the first run of the study fails
        ds = recoil_uq.simulate(samples, **options)
        status = ds["status"].values.astype(object)
        status[0] = "numerical failure: planted by the test"
        return ds.assign(status=("sample", status.astype(str)))

    monkeypatch.setattr("recoil_uq.study.pipeline.simulate", one_failure)
    study = REPO / "tests" / "studies" / "monte_carlo_small.toml"
    assert main(["run", str(study), "--out", str(tmp_path / "out"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("recoil-uq: error: ") and err.count("\n") == 1, err
    assert "the uncertainty analysis refuses failed runs" in err, err
    assert "planted by the test" in err and 'failed = "drop"' in err, err


# --- simulate --png: the time history of the run (model-spec-rig R7) -----------------------


def test_simulate_png_writes_the_seven_panel_time_history(tmp_path, monkeypatch, capsys):
    """The force balance with the valve (8 s): a PNG of the seven panels of the run, its
    title wrapped inside the figure after saving, and the governing check named."""
    from recoil_uq.report.figures.time_history import PANELS

    saved, governing = [], []
    save, pick = recoil_uq.save_figure, recoil_uq.governing_run

    def recorded_save(figure, path, **kwargs):
        saved.append(figure)
        return save(figure, path, **kwargs)

    def recorded_pick(ds):
        governing.append(pick(ds))
        return governing[-1]

    monkeypatch.setattr(recoil_uq, "save_figure", recorded_save)
    monkeypatch.setattr(recoil_uq, "governing_run", recorded_pick)
    path = tmp_path / "history.png"
    argv = ["simulate", "--formulation", "force_balance", "--anti-recoil", "--duration", "8"]
    assert main([*argv, "--png", str(path)]) == 0
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    (figure,) = saved
    assert [ax.get_gid() for ax in figure.axes if ax.get_gid()] == list(PANELS)
    # the title lies inside the figure as saved: wrapped, never clipped
    figure.draw_without_rendering()
    title = figure._suptitle
    assert title is not None and "\n" in title.get_text()
    box, frame = title.get_window_extent(), figure.bbox
    assert frame.x0 - 0.5 <= box.x0 and box.x1 <= frame.x1 + 0.5
    assert frame.y0 - 0.5 <= box.y0 and box.y1 <= frame.y1 + 0.5
    assert all(box.y0 >= ax.get_window_extent().y1 for ax in figure.axes)
    # the line naming the file names the governing check and its margin
    (run,) = governing
    assert run.position == 0 and run.criteria == "rig"
    line = capsys.readouterr().out.strip().splitlines()[-1]
    assert line == f"{path}: time history of run 0 (7 panels); {run.describe()}"
    assert f"the {run.check} check governs" in line and run.margin_text in line


def test_simulate_help_says_what_the_png_draws(capsys):
    assert main(["simulate", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "write the time history of the run here, as PNG" in text
    assert "seven panels sharing time (heave, stroke, tensioner force, valve and mode" in text
    assert "clearance LMRP-BOP against time (the paper's Fig. 9)" not in text


def test_simulate_sets_the_rig_step(capsys):
    # R8.3: the base case with the lock armed 1 s before the unlatch is safe; the damper alone
    # fails only settled_stroke (it creeps into the stop)
    argv = ["simulate", "--formulation", "force_balance", "--anti-recoil", "--json"]
    assert main([*argv, "--ars-end-state", "lock", "--ars-delay", "-1"]) == 0
    lock = json.loads(capsys.readouterr().out)
    assert lock["safe"] is True and lock["criteria"] == "rig"
    assert lock["outputs"]["time_of_lock"]["value"] == pytest.approx(10.670, abs=0.05)
    assert main(argv) == 0
    assert json.loads(capsys.readouterr().out)["failed_checks"] == ["settled_stroke"]
    assert main([*argv, "--criteria", "engineering"]) == 0
    assert json.loads(capsys.readouterr().out)["failed_checks"] == ["stroke_up"]
