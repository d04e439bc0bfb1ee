"""The sea-state operability grid (seastate-spec §7.1): design, analysis, study files, and a
grid study killed mid-run that resumes identically with no finished chunk recomputed."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import evaluators
import numpy as np
import pandas as pd
import pytest
import xarray as xr
from evaluators import chunk_id, markers_per_chunk
from scipy.stats import binomtest

from recoil_uq.errors import StudyError
from recoil_uq.study import pipeline
from recoil_uq.study.analysis import SAFE_VARIABLE, UNSAFE_VARIABLE, sea_state_statistics
from recoil_uq.study.designs import sea_state_grid_design, wave_steepness
from recoil_uq.study.parser import load_study, parse_study
from recoil_uq.study.plan import build_design

REPO = Path(__file__).resolve().parents[2]

STUDY = """\
[study]
name = "grid"
seed = 20260101
chunk_size = 5
outputs = ["min_clearance", "max_clearance"]

[solver]
heave = "irregular"
rao = "generic_drillship_beam"
duration = 60.0

[design]
kind = "sea_state_grid"
significant_wave_height = [1, 2, 6]
peak_period = [5, 10, 14]
realisations = 6
max_steepness = 0.0667

[fixed]
peak_enhancement = 3.3

[analysis]
unsafe_probability_limit = 0.3
"""


def test_design_is_the_steepness_filtered_grid_with_common_seeds():
    design = build_design(parse_study(STUDY))
    # 2 pi Hs/(g Tp^2): (6 m, 5 s) is 0.154 > 1/15, the only cell not run
    admissible = np.array(design.settings["admissible"])
    assert admissible.sum() == 8 and not admissible[2, 0]
    assert wave_steepness(6.0, 5.0) == pytest.approx(2 * np.pi * 6 / (9.81 * 25))
    assert len(design) == 8 * 6
    s = design.samples
    seeds = 20260101 * 2**20 + np.arange(6)
    for (_hs, _tp), rows in s.groupby(["significant_wave_height", "peak_period"], sort=False):
        np.testing.assert_array_equal(rows.wave_seed, seeds)  # the same seeds in every cell
    # C order over (Hs, Tp, i): the first cells are (1, 5), (1, 10), ...
    assert list(s.significant_wave_height[:12:6]) == [1.0, 1.0]
    assert list(s.peak_period[:12:6]) == [5.0, 10.0]
    assert (s.disconnect_time == 0.0).all() and (s.peak_enhancement == 3.3).all()
    assert "heave_amplitude" not in s.columns
    assert design.settings["skipped_cells"] == [[6.0, 5.0]]


def test_instants_per_seed():
    design = sea_state_grid_design(
        [2.0], [10.0], realisations=3, disconnect_instants=2, instant_spacing=90.0, seed=7
    )
    np.testing.assert_array_equal(design.samples.wave_seed, np.repeat(7 * 2**20 + np.arange(3), 2))
    np.testing.assert_array_equal(design.samples.disconnect_time, [0, 90] * 3)


def _results(design, unsafe):
    n = len(design)
    return xr.Dataset(
        {
            "min_clearance": ("sample", np.where(unsafe, -1.0, 1.0) + np.arange(n) * 1e-3),
            UNSAFE_VARIABLE: ("sample", unsafe),
            "status": ("sample", np.full(n, "ok")),
        },
        coords={"sample": np.arange(n)},
    )


def test_analysis_wilson_interval_operable_and_limiting_height():
    heights, periods = [1.0, 2.0, 3.0, 4.0], [8.0, 12.0]
    design = sea_state_grid_design(
        heights, periods, realisations=40, seed=1, max_steepness=0.025
    )  # (3 m, 8 s): 0.030, (4 m, 8 s) too steep
    labels = design.labels
    # unsafe runs per cell (Hs, Tp): 12 s: 0, 1, 8, 40 of 40; 8 s: 0, 20 of 40
    k = {(0, 0): 0, (1, 0): 20, (0, 1): 0, (1, 1): 1, (2, 1): 8, (3, 1): 40}
    unsafe = np.array(
        [
            r < k[(a, b)]
            for a, b, r in zip(labels.height_index, labels.period_index, labels.realisation)
        ]
    )
    ds = sea_state_statistics(
        design, _results(design, unsafe), ["min_clearance"], unsafe_probability_limit=0.1
    )
    assert ds.admissible.values.tolist() == [
        [True, True],
        [True, True],
        [False, True],
        [False, True],
    ]
    for (a, b), count in k.items():
        ci = binomtest(count, 40).proportion_ci(confidence_level=0.95, method="wilson")
        assert ds.n_unsafe.values[a, b] == count and ds.n_runs.values[a, b] == 40
        assert ds.unsafe_probability.values[a, b] == count / 40
        assert ds.unsafe_probability_low.values[a, b] == pytest.approx(ci.low, abs=1e-12)
        assert ds.unsafe_probability_high.values[a, b] == pytest.approx(ci.high, abs=1e-12)
    assert np.isnan(ds.unsafe_probability.values[2, 0])
    # 0/40 has upper bound 0.088 < 0.1; 1/40 has 0.129
    assert ds.operable.values.tolist() == [
        [True, True],
        [False, False],
        [False, False],
        [False, False],
    ]
    np.testing.assert_array_equal(ds.limiting_significant_wave_height, [1.0, 1.0])
    median = ds.quantiles.sel(quantile=0.5, output="min_clearance")
    assert median.values[3, 1] < 0 < median.values[0, 0]
    assert ds.attrs["unsafe_criterion"] == "collision"


def test_several_instants_use_the_number_of_seeds():
    design = sea_state_grid_design([2.0], [10.0], realisations=10, disconnect_instants=3, seed=1)
    unsafe = np.zeros(len(design), dtype=bool)
    unsafe[:3] = True  # 3 of 30 runs: p = 0.1, interval with n = 10
    ds = sea_state_statistics(design, _results(design, unsafe), ["min_clearance"])
    assert ds.unsafe_probability.item() == pytest.approx(0.1)
    z = 1.959963984540054
    centre, half = (
        (0.1 + z**2 / 20) / (1 + z**2 / 10),
        z / (1 + z**2 / 10) * np.sqrt(0.1 * 0.9 / 10 + z**2 / 400),
    )
    assert ds.unsafe_probability_high.item() == pytest.approx(centre + half, rel=1e-12)


def test_failed_runs_are_refused_or_dropped():
    design = sea_state_grid_design([2.0], [10.0], realisations=5, seed=1)
    results = _results(design, np.zeros(5, dtype=bool))
    results["status"].values[1] = "invalid input: x"
    with pytest.raises(StudyError, match="refuses failed runs"):
        sea_state_statistics(design, results, ["min_clearance"])
    ds = sea_state_statistics(design, results, ["min_clearance"], failed="drop")
    assert ds.n_failed.item() == 1 and ds.n_runs.item() == 5
    assert ds.unsafe_probability_high.item() == pytest.approx(
        binomtest(0, 4).proportion_ci(method="wilson").high
    )


@pytest.mark.parametrize(
    "change, message",
    [
        (
            ('heave = "irregular"', 'heave = "regular"'),
            r"solver.heave = \"regular\": a sea_state_grid",
        ),
        (("seed = 20260101", "seed = 4294967296"), r"study.seed = 4294967296"),
        (
            ("[fixed]", "[fixed]\nheave_amplitude = 3.0"),
            r"fixed.heave_amplitude = 3.0: heave = "
            "'irregular' does not use",
        ),
        (("realisations = 6", "realisations = 0"), r"design.realisations = 0"),
        (("[analysis]", '[analysis]\nfailed = "drop_blocks"'), r"analysis.failed"),
    ],
)
def test_study_file_errors(change, message):
    with pytest.raises(StudyError, match=message):
        parse_study(STUDY.replace(*change))


def test_sobol_refuses_irregular_heave():
    text = (
        '[study]\nname = "s"\nseed = 1\n[solver]\nheave = "irregular"\n[design]\n'
        'kind = "sobol"\nn = 8\n[factors]\nwater_depth = {}\ndat_stiffness_factor = {}\n'
    )
    with pytest.raises(StudyError, match="sobol design cannot take irregular heave"):
        parse_study(text)


# --------------------------------------------------------------------------------------------
# killed mid-run

_DRIVER = r"""
import functools, sys
import recoil_uq.study.pipeline as pipeline
from evaluators import fake_sea_state_simulate
pipeline.simulate = functools.partial(fake_sea_state_simulate, marker_dir=sys.argv[3], delay=0.15)
pipeline.run_study(sys.argv[1], sys.argv[2], progress=False)
"""


def test_grid_study_killed_mid_run_resumes_identically(tmp_path, monkeypatch):
    study = tmp_path / "grid.toml"
    study.write_text(STUDY)
    monkeypatch.setattr(pipeline, "simulate", evaluators.fake_sea_state_simulate)
    reference = pipeline.run_study(study, tmp_path / "reference", progress=False)
    n_chunks = -(-len(build_design(load_study(study))) // 5)
    assert n_chunks == 10

    out, markers = tmp_path / "out", tmp_path / "markers"
    markers.mkdir()
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join(
            [str(REPO / "tests" / "support"), str(REPO), os.environ.get("PYTHONPATH", "")]
        ),
    }
    process = subprocess.Popen(
        [sys.executable, "-c", _DRIVER, str(study), str(out), str(markers)],
        env=env,
        start_new_session=True,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 60
    while len(list((out / "chunks").glob("chunk_*.nc"))) < 4:
        assert process.poll() is None, process.stderr.read()
        assert time.monotonic() < deadline
        time.sleep(0.01)
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    process.stderr.close()
    finished = sorted((out / "chunks").glob("chunk_*.nc"))
    assert 4 <= len(finished) < n_chunks
    stats = {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in finished}
    counts = markers_per_chunk(markers)

    monkeypatch.setattr(
        pipeline,
        "simulate",
        lambda samples, **options: evaluators.fake_sea_state_simulate(
            samples, marker_dir=str(markers), **options
        ),
    )
    resumed = pipeline.run_study(study, out, progress=False)
    after = markers_per_chunk(markers)
    design = build_design(load_study(study))
    ids = [
        chunk_id(design.samples.iloc[k * 5 : (k + 1) * 5].reset_index(drop=True))
        for k in range(n_chunks)
    ]
    recomputed = [
        name for name in stats if after[ids[int(name[6:12])]] != counts[ids[int(name[6:12])]]
    ]
    assert recomputed == []  # 0 finished chunks recomputed
    assert set(after) == set(ids)  # and every chunk was computed
    for name, stat in stats.items():  # nor rewritten
        path = out / "chunks" / name
        assert (path.stat().st_ino, path.stat().st_mtime_ns) == stat
    assert resumed.results.drop_attrs().identical(reference.results.drop_attrs())
    assert resumed.indices.drop_attrs().identical(reference.indices.drop_attrs())
    assert pd.Series(resumed.indices.limiting_significant_wave_height.values).notna().all()


# --------------------------------------------------------------------------------------------
# the physically bounded regular-heave box (seastate-spec §7.3)

BOX = (
    '[study]\nname = "b"\nseed = 3\n[design]\nkind = "sobol"\nn = 64\n[factors]\n'
    "heave_amplitude = { low = 0.5, high = 7.0, max_velocity = 4.0, max_acceleration = 2.8 }\n"
    "heave_frequency = { low = 0.3141592653589793, high = 0.7853981633974483 }\n"
)


def test_bounded_box_samples_u_and_respects_eq_7_2():
    design = build_design(parse_study(BOX))
    a, w = design.samples.heave_amplitude.to_numpy(), design.samples.heave_frequency.to_numpy()
    limit = np.minimum(7.0, np.minimum(4.0 / w, 2.8 / w**2))
    u = (design.labels["heave_amplitude (unbounded)"].to_numpy() - 0.5) / 6.5
    np.testing.assert_allclose(a, 0.5 + u * (limit - 0.5), rtol=1e-14)
    assert (a * w <= 4.0 + 1e-12).all() and (a * w**2 <= 2.8 + 1e-12).all()
    # Eq. 7.2 at T = 8 s and 10 s: A_max = 4.54 m and 6.37 m
    probe = dict(
        zip(
            ["8", "10"],
            np.minimum(
                4.0 / (2 * np.pi / np.array([8, 10])), 2.8 / (2 * np.pi / np.array([8, 10])) ** 2
            ),
        )
    )
    assert probe["8"] == pytest.approx(4.54, abs=0.005) and probe["10"] == pytest.approx(
        6.37, abs=0.005
    )
    assert "heave_amplitude" in design.settings["bounded"]


def test_bounded_box_errors():
    with pytest.raises(StudyError, match="only heave_amplitude takes"):
        parse_study(BOX.replace("heave_frequency = {", "heave_frequency = { max_velocity = 1.0,"))
    with pytest.raises(StudyError, match="falls below low"):
        parse_study(BOX.replace("max_acceleration = 2.8", "max_acceleration = 0.2"))


def test_unsafe_is_not_safe_when_the_acceptance_checks_ran():
    design = sea_state_grid_design([2.0], [10.0], realisations=4, seed=1)
    results = _results(design, np.zeros(4, dtype=bool))  # no collision ...
    results[SAFE_VARIABLE] = ("sample", np.array([True, False, False, True]))  # ... 2 fail a check
    ds = sea_state_statistics(design, results, ["min_clearance"])
    assert ds.n_unsafe.item() == 2 and ds.attrs["unsafe_criterion"] == "not safe"


def test_peak_enhancement_dnv_is_resolved_per_run():
    design = build_design(
        parse_study(STUDY.replace("peak_enhancement = 3.3", 'peak_enhancement = "dnv"'))
    )
    s = design.samples
    r = s.peak_period / np.sqrt(s.significant_wave_height)  # Eq. 1.5 with r = Tp/sqrt(Hs)
    expected = np.where(r <= 3.6, 5.0, np.where(r >= 5.0, 1.0, np.exp(5.75 - 1.15 * r)))
    np.testing.assert_allclose(s.peak_enhancement, expected, rtol=1e-14)
    assert s.peak_enhancement.nunique() > 2
    with pytest.raises(StudyError, match="fixed.peak_enhancement"):
        parse_study(STUDY.replace("peak_enhancement = 3.3", 'peak_enhancement = "jonswap"'))
