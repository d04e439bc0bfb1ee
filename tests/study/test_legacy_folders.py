"""Result folders written before the layered redesign still resume, analyse and report.

The folders in tests/support/legacy/ were written by commit 5a2afe1 (before the redesign); see
their README. Resuming must recompute nothing and reproduce the stored results bit for bit.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
import xarray as xr

from recoil_uq import analyze_dir, run_study, write_report

LEGACY = Path(__file__).resolve().parents[1] / "support" / "legacy"


@pytest.fixture(params=["sweep_small", "monte_carlo_small"])
def folder(request, tmp_path) -> Path:
    out = tmp_path / request.param
    shutil.copytree(LEGACY / request.param, out)
    return out


def _data(path: Path) -> xr.Dataset:
    with xr.open_dataset(path) as ds:
        return ds.load()


def test_resume_recomputes_nothing_and_keeps_the_results(folder, monkeypatch):
    stored = _data(folder / "results.nc")

    def no_model_run(*args, **kwargs):
        raise AssertionError("a finished chunk was solved again")

    monkeypatch.setattr("recoil_uq.study.pipeline.simulate", no_model_run)
    result = run_study(folder / "study.toml", folder, progress=False)
    xr.testing.assert_identical(result.results.drop_attrs(), stored.drop_attrs())


def test_analyse_gives_the_stored_indices(folder):
    stored = _data(folder / "indices.nc")
    result = analyze_dir(folder)
    # 1e-14: the Wilson interval now comes from scipy's binomtest (last-bit differences)
    xr.testing.assert_allclose(result.indices.drop_attrs(), stored.drop_attrs(), rtol=1e-14, atol=0)


def test_report_is_written(folder):
    path = write_report(folder)
    text = path.read_text(encoding="utf-8")
    assert path.name == "report.html" and "<table" in text and "recoil_uq" in text
