"""The failed-run policy, written once (recoil_uq.study.analysis.common.apply_failed_policy):
the six analyses that take a ``failed`` option refuse a failed run in one message form that
names how many of how many runs failed, which samples, their status, and the policy to set
instead; under the other policy they go on and log what they dropped."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr
from evaluators import fake_checks

from recoil_uq.model.factors import base_values
from recoil_uq.study.analysis import (
    AnalysisError,
    delta_indices,
    morris_indices,
    regional_sensitivity,
    sea_state_statistics,
    sobol_indices,
    uncertainty_statistics,
)
from recoil_uq.study.designs import (
    Distribution,
    FactorRange,
    morris_design,
    sea_state_grid_design,
    sobol_design,
    uncertainty_design,
)
from recoil_uq.study.settings import settings_analysis, settings_design

REASON = "numerical failure: planted by the test"
RANGES = [FactorRange("a", 0.0, 1.0), FactorRange("b", 0.0, 2.0)]


def _with_failure(design, results: xr.Dataset, sample: int) -> xr.Dataset:
    status = np.full(len(design), "ok", dtype=object)
    status[sample] = REASON
    return results.assign(status=("sample", status.astype(str)))


def _y(design) -> xr.Dataset:
    x = design.samples[list(design.factors)].to_numpy()
    return xr.Dataset(
        {
            "y": ("sample", x.sum(axis=1), {"units": "m"}),
            "min_clearance": ("sample", x[:, 0] - 0.5, {"units": "m"}),
        }
    )


def _sobol():
    design = sobol_design(RANGES, 8, seed=1)
    return design, sobol_indices, {}, "Sobol'", "drop_blocks"


def _morris():
    design = morris_design(RANGES, 6, seed=1)
    return design, morris_indices, {}, "Morris", "drop_trajectories"


def _uncertainty():
    design = uncertainty_design(
        {"a": Distribution("uniform", {"low": 0.0, "high": 1.0})}, 200, seed=1
    )
    return design, uncertainty_statistics, {}, "uncertainty", "drop"


def _regional():
    design, *_ = _uncertainty()

    def analyse(design, results, outputs, **options):
        return regional_sensitivity(design, results, "y", threshold=0.5, **options)

    return design, analyse, {}, "regional and delta", "drop"


def _delta():
    design, *_ = _uncertainty()
    return design, delta_indices, {"seed": 1}, "regional and delta", "drop"


def _sea_state():
    design = sea_state_grid_design([2.0], [10.0], realisations=6, seed=1)
    return design, sea_state_statistics, {}, "sea-state grid", "drop"


CASES = {
    "sobol": _sobol,
    "morris": _morris,
    "uncertainty": _uncertainty,
    "regional": _regional,
    "delta": _delta,
    "sea_state": _sea_state,
}


def _results_of(design) -> xr.Dataset:
    if design.kind == "sea_state_grid":
        n = len(design)
        return xr.Dataset(
            {
                "min_clearance": ("sample", np.linspace(0.5, 1.0, n), {"units": "m"}),
                "collision": ("sample", np.zeros(n, dtype=bool)),
            }
        )
    return _y(design)


@pytest.mark.parametrize("case", sorted(CASES))
def test_every_analysis_refuses_failed_runs_in_one_form(case):
    design, analyse, options, name, other = CASES[case]()
    results = _with_failure(design, _results_of(design), 3)
    expected = (
        rf"^the {name} analysis refuses failed runs: 1 of {len(design)} runs failed "
        rf"\(samples 3\); status: {REASON}\. Fix them or set analysis "
        rf'failed = "{other}" \(.+\)$'
    )
    with pytest.raises(AnalysisError, match=expected):
        analyse(design, results, ["y"] if case != "sea_state" else None, failed="refuse", **options)


@pytest.mark.parametrize("case", sorted(CASES))
def test_the_other_policy_goes_on_and_logs_what_it_dropped(case, caplog):
    design, analyse, options, name, other = CASES[case]()
    results = _with_failure(design, _results_of(design), 3)
    outputs = ["y"] if case != "sea_state" else None
    with caplog.at_level("WARNING", logger="recoil_uq.study.analysis"):
        analyse(design, results, outputs, failed=other, **options)
    assert f"{name} analysis: 1 of {len(design)} runs failed (samples 3)" in caplog.text


def test_the_settings_analysis_refuses_in_the_same_form(caplog):
    base = {**base_values(), "heave_amplitude": 1.0, "ars_orifice_diameter": 0.0381}
    design = settings_design(
        {}, {"top_tension_ratio": (1.1, 1.2)}, {"phase_deg": (0.0, 90.0, 180.0)}, base=base
    )
    results = _with_failure(design, fake_checks(design.samples), 4)
    with pytest.raises(
        AnalysisError,
        match=r"^the settings analysis refuses failed runs: 1 of 6 runs failed \(samples 4\); "
        rf'status: {REASON}\. Fix them or set analysis failed = "unsafe" \(.+\)$',
    ):
        settings_analysis(design, results)
    with caplog.at_level("WARNING", logger="recoil_uq.study.analysis"):
        settings_analysis(design, results, failed="unsafe")
    assert "settings analysis: 1 of 6 runs failed (samples 4)" in caplog.text


def test_a_policy_another_analysis_takes_is_refused():
    design, analyse, *_ = _sobol()
    with pytest.raises(AnalysisError, match="failed = 'drop'; allowed: refuse, drop_blocks"):
        analyse(design, _y(design), ["y"], failed="drop")
