"""Result folders that refuse mismatches (issue 20, defect 2): ``analyze`` and ``report``
refuse a folder whose analysis files are of another study than its ``results.nc`` (another
``design_fingerprint``), in one line naming both files, and write nothing."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from cli_checks import assert_refused

from recoil_uq.errors import ReportError
from recoil_uq.report.html import write_report
from recoil_uq.study import store
from recoil_uq.study.pipeline import RunError, analyze_dir, run_study

SWEEP = """[study]\nname = "{name}"\nchunk_size = 4\n[solver]\nduration = 0.5
[design]\nkind = "sweep"\n[[sweeps]]\nphase_deg = {phases}\n"""
SOBOL = """[study]\nname = "{name}"\nseed = {seed}\nchunk_size = 8\n[solver]\nduration = 0.5
[design]\nkind = "sobol"\nn = 4\n[factors]\nphase_deg = {{}}\nheave_amplitude = {{}}
[analysis]\nnum_resamples = 10\n"""


@pytest.fixture(scope="module")
def folders(tmp_path_factory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("folders")
    made = {}
    for name, text in (
        ("a", SWEEP.format(name="a", phases=[0, 90])),
        ("b", SWEEP.format(name="b", phases=[0, 180, 270])),
        ("sobol_a", SOBOL.format(name="sa", seed=1)),
        ("sobol_b", SOBOL.format(name="sb", seed=2)),
    ):
        study = root / f"{name}.toml"
        study.write_text(text, encoding="utf-8")
        run_study(study, root / name, progress=False)
        made[name] = root / name
    return made


def _mixed(folders, tmp_path, own: str, other: str, file: str) -> Path:
    out = tmp_path / "mixed"
    shutil.copytree(folders[own], out)
    shutil.copy2(folders[other] / file, out / file)
    return out


@pytest.mark.parametrize(
    "own, other, file",
    [
        ("a", "b", "indices.nc"),
        ("sobol_a", "sobol_b", "indices.nc"),
        ("sobol_a", "sobol_b", "convergence.nc"),  # held out: an extra analysis file
    ],
)
@pytest.mark.parametrize("command", ["report", "analyze"])
def test_a_folder_mixing_two_studies_is_refused_naming_both_files(
    folders, tmp_path, capsys, own, other, file, command
):
    out = _mixed(folders, tmp_path, own, other, file)
    err = assert_refused([command, str(out)], out, capsys, f"{out / file}", f"{out / 'results.nc'}")
    assert "of another study than" in err and "design_fingerprint" in err


def test_the_library_refuses_the_same_way(folders, tmp_path):
    out = _mixed(folders, tmp_path, "a", "b", "indices.nc")
    with pytest.raises(ReportError, match="indices.nc: of another study than"):
        write_report(out)
    with pytest.raises(RunError, match="indices.nc: of another study than"):
        analyze_dir(out)
    assert not (out / "report.html").exists()


def test_results_of_another_study_beside_the_analysis_are_refused_too(folders, tmp_path, capsys):
    out = _mixed(folders, tmp_path, "a", "b", "results.nc")  # the results replaced
    assert_refused(["report", str(out)], out, capsys, "indices.nc", "results.nc")


def test_the_advice_works_remove_the_stray_file_and_analyze_again(folders, tmp_path, capsys):
    out = _mixed(folders, tmp_path, "a", "b", "indices.nc")
    (out / "indices.nc").unlink()
    assert (
        analyze_dir(out).indices.attrs["design_fingerprint"]
        == (store.load_attrs(out / "results.nc")["design_fingerprint"])
    )
    assert write_report(out).is_file()


def test_a_consistent_folder_and_one_without_fingerprints_pass(folders, tmp_path):
    assert write_report(folders["a"]).is_file()
    out = tmp_path / "old"
    shutil.copytree(folders["b"], out)
    indices = store.load_dataset(out / "indices.nc")
    del indices.attrs["design_fingerprint"]  # as written before the attribute existed
    store.save_dataset(indices, out / "indices.nc")
    assert write_report(out).is_file()
