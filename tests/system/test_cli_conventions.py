"""The conventions a user reaches for (issue 20, defects 9 and 10): ``-q``/``-v``, ``simulate
--json`` and the verdict first, ``--png`` that means PNG, a fast ``--version`` and ``--help``,
CF global attributes and flag attributes in the netCDF files of a run."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import recoil_uq
from recoil_uq.cli import main
from recoil_uq.study import store

REPO = Path(__file__).resolve().parents[2]
SWEEP = """[study]\nname = "conventions"\nchunk_size = 2\n[solver]\nduration = 0.5
[design]\nkind = "sweep"\n[[sweeps]]\nphase_deg = [0, 90, 180]\n"""


def _command(*argv: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, *argv], capture_output=True, text=True, timeout=120, env=env
    )


@pytest.mark.parametrize("argv", [["--version"], ["--help"]])
def test_version_and_help_import_neither_numpy_nor_the_model(argv):
    run = _command("-X", "importtime", "-m", "recoil_uq.cli", *argv)
    assert run.returncode == 0 and "recoil-uq" in run.stdout
    imported = {line.rsplit("|", 1)[-1].strip() for line in run.stderr.splitlines()}
    assert not {"numpy", "pandas", "xarray", "recoil_uq.model"} & imported, sorted(imported)


def test_the_public_face_loads_its_names_on_first_use():
    code = (
        "import sys, recoil_uq; assert 'numpy' not in sys.modules; "
        "assert set(recoil_uq.__all__) <= set(dir(recoil_uq)); "
        "recoil_uq.FACTORS; assert 'numpy' in sys.modules; "
        "assert recoil_uq.simulate is recoil_uq.model.solver.simulate; print('ok')"
    )
    run = _command("-c", code)
    assert run.stdout.strip() == "ok", run.stderr
    with pytest.raises(AttributeError, match="no attribute 'simulat'"):
        recoil_uq.simulat  # noqa: B018


def test_simulate_prints_its_verdict_first(capsys):
    assert main(["simulate", "--duration", "5"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "status: ok"
    assert lines[1].startswith("verdict: no collision (min clearance ")
    assert lines[2] == "factors:"
    assert main(["simulate", "--duration", "5", "--formulation", "force_balance"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "status: ok" and lines[1].startswith("verdict: ")
    assert "(failed checks: " in lines[1] and lines[2].startswith("collision: ")


def test_simulate_json_is_machine_readable(capsys):
    assert main(["simulate", "--duration", "5", "--water-depth", "1500", "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    assert record["status"] == "ok" and record["verdict"] in ("collision", "no collision")
    assert record["collision"] is (record["outputs"]["min_clearance"]["value"] < 0.0)
    assert record["factors"]["water_depth"] == {
        "value": 1500.0,
        "units": "m",
        "long_name": "water depth (riser length)",
    }
    assert record["outputs"]["max_clearance"]["units"] == "m"
    assert len(record["outputs"]["natural_period"]["value"]) == 3
    assert record["recoil_uq_version"] == recoil_uq.__version__
    ds = recoil_uq.simulate({"water_depth": [1500.0]}, duration=5.0).isel(sample=0)
    assert record["outputs"]["max_clearance"]["value"] == float(ds.max_clearance)
    assert np.isnan(ds.time_of_stroke_out)  # no stroke limits: no stroke-out, null
    assert record["outputs"]["time_of_stroke_out"]["value"] is None
    # the force balance: safe and the failed checks; an event that did not happen is null
    assert main(["simulate", "--duration", "5", "--formulation", "force_balance", "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    assert isinstance(record["safe"], bool) and isinstance(record["failed_checks"], list)
    assert record["verdict"] == ("safe" if record["safe"] else "unsafe")


def test_json_on_bad_input_is_an_error_not_a_record(capsys):
    assert main(["simulate", "--water-depth", "-100", "--json"]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.count("\n") == 1


@pytest.mark.parametrize("name", ["fig.xyz", "fig.png.txt", "fig"])
def test_png_must_be_a_png(tmp_path, capsys, name):
    assert main(["simulate", "--duration", "1", "--png", str(tmp_path / name)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("recoil-uq: error: argument --png: ") and err.count("\n") == 1
    assert "give a path ending in .png" in err and list(tmp_path.iterdir()) == []


def test_quiet_and_verbose(tmp_path, capsys):
    argv = ["simulate", "--duration", "1", "--water-depth", "6000"]
    assert main(argv) == 0
    assert "recoil-uq: warning: simulate: water_depth 6000 m" in capsys.readouterr().err
    for quiet in (["-q", *argv], [*argv, "--quiet"]):  # before or after the command
        assert main(quiet) == 0
        captured = capsys.readouterr()
        assert captured.err == "" and captured.out.startswith("status: ok")
    study = tmp_path / "s.toml"
    study.write_text(SWEEP, encoding="utf-8")
    assert main(["-v", "run", str(study), "--out", str(tmp_path / "out")]) == 0
    err = capsys.readouterr().err
    assert "recoil-uq: info: " in err and "a sweep design of 3 runs in 2 chunks of 2" in err
    assert main(["run", str(study), "--out", str(tmp_path / "out"), "-q"]) == 0
    assert capsys.readouterr().err == ""


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("cf")
    study = root / "s.toml"
    study.write_text(SWEEP, encoding="utf-8")
    assert main(["-q", "run", str(study), "--out", str(root / "out")]) == 0
    return root / "out"


@pytest.mark.parametrize("file", ["results.nc", "indices.nc", "chunks/chunk_000000.nc"])
def test_the_files_of_a_run_carry_cf_global_attributes(folder, file):
    with xr.open_dataset(folder / file) as ds:
        attrs = dict(ds.attrs)
    assert attrs["Conventions"] == "CF-1.10"
    assert attrs["title"].startswith("recoil_uq ")
    assert attrs["history"][:4].isdigit() and attrs["history"].count("\n") == 0
    assert attrs["source"].startswith(f"recoil_uq {recoil_uq.__version__}: ")
    assert "doi:10.1016/j.oceaneng.2019.106406" in attrs["references"]


def test_booleans_carry_flags_and_stay_booleans(folder):
    with xr.open_dataset(folder / "results.nc") as raw:
        flags = {n: v for n, v in raw.data_vars.items() if v.dtype == bool}
        assert "collision" in flags
        for variable in flags.values():
            assert np.array_equal(variable.attrs["flag_values"], [0, 1])
            assert variable.attrs["flag_meanings"] == "false true"
        assert "flag_values" not in raw["status"].attrs  # free text, no flags
    # read by the engine: the dataset that was written, without the flags
    results = store.load_dataset(folder / "results.nc")
    assert results["collision"].dtype == bool
    assert "flag_values" not in results["collision"].attrs
    path = folder.parent / "again.nc"
    store.save_dataset(results, path)
    assert store.load_dataset(path).identical(results)
