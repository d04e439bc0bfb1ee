"""One range policy for every entry point (issue 20, defect 1; docs/model.md "Factor ranges").

Above a factor's physical ceiling: wrong input, refused for the whole call before any work,
with the same message through ``simulate`` and ``recoil-uq simulate`` (the millimetre hint
of the study-file parser included). Below its floor: a physically impossible sample, flagged
per sample. Physical but outside the study range: solved, said once.
"""

from __future__ import annotations

import logging
import math
import subprocess
import sys

import numpy as np
import pytest

import recoil_uq
from recoil_uq.cli import main
from recoil_uq.model import equations
from recoil_uq.model.factors import (
    FACTORS,
    SEA_STATE_FACTORS,
    physical_violations,
    range_problem,
    resolve_samples,
)
from recoil_uq.model.physics.realisation import sea_state_violations
from recoil_uq.study.pipeline import run_study

ARS = {"formulation": "force_balance", "anti_recoil": True}


def test_every_factor_has_a_physical_range_with_its_reason_around_its_study_range():
    for name, factor in FACTORS.items():
        physical = factor.physical
        assert physical.reason and len(physical.reason) < 90, name
        low = 1025.0 if physical.low is None else physical.low
        assert low <= factor.accepted and factor.high <= physical.high, name
        top = factor.high if factor.high_inclusive else np.nextafter(factor.high, -np.inf)
        assert not physical.below(np.array([factor.accepted, top]), 1025.0).any(), name
        assert not physical.above(np.array([factor.accepted, top])).any(), name


def test_the_floors_of_the_table_are_those_the_solver_flags_per_sample():
    base = resolve_samples({})
    for name, factor in FACTORS.items():
        physical = factor.physical
        if name in SEA_STATE_FACTORS or physical.low == -math.inf:
            continue
        floor = 1025.0 if physical.low is None else physical.low
        inside = np.nextafter(floor, np.inf) if physical.low_open else floor
        below = floor if physical.low_open else np.nextafter(floor, -np.inf)
        for value, flagged in ((inside, False), (below, True)):
            factors = {**base, name: np.array([value])}
            status = physical_violations(factors)[0]  # its own reason (not the bore's)
            assert status.startswith(f"invalid input: {name} must ") == flagged, (name, status)


def test_the_sea_state_ranges_of_the_table_are_those_of_sea_state_violations():
    for name in SEA_STATE_FACTORS:
        physical = FACTORS[name].physical
        low = physical.low
        just_below = low if physical.low_open else np.nextafter(low, -np.inf)
        assert sea_state_violations(**{name: [just_below]})[0] != "", name
        if not physical.ceiling:  # its high is a bound of the model, flagged per sample
            beyond = physical.high if physical.high_open else np.nextafter(physical.high, np.inf)
            assert sea_state_violations(**{name: [beyond]})[0] != "", name


@pytest.mark.parametrize(
    "samples, options, expected",
    [
        (
            {"riser_outer_diameter": [533.4]},
            {},
            "riser_outer_diameter = 533.4: outside the physical range (0, 2] m (no drilling "
            "riser is 2 m across, the largest are about 0.6 m); the study range is [0.4826, "
            "0.5842] m; it looks like millimetres: give riser_outer_diameter = 0.5334 m",
        ),
        (
            {"water_depth": [100000.0]},
            {},
            "water_depth = 100000: outside the physical range (0, 12000] m (no sea is deeper "
            "than 11 km, the Challenger Deep); the study range is [500, 3000] m",
        ),
        (
            {"heave_amplitude": [500.0]},
            {},
            "heave_amplitude = 500: outside the physical range [0, 30] m",
        ),
        ({"riser_wall_thickness": [19.05]}, {}, "give riser_wall_thickness = 0.01905 m"),
        # held-out kinds: a second sample, a wrong unit elsewhere, the sea state
        ({"water_depth": [1000.0, 25000.0]}, {}, "water_depth = 25000: outside the physical"),
        ({"heave_frequency": [20.0]}, {}, "heave_frequency = 20: outside the physical range"),
        ({"mud_density": [14000.0]}, {}, "mud_density = 14000: outside the physical range"),
        ({"top_tension_ratio": [95.0]}, ARS, "top_tension_ratio = 95: outside the physical"),
        (
            {"significant_wave_height": [60.0]},
            {"heave": "irregular"},
            "significant_wave_height = 60: outside the physical range (0, 30] m",
        ),
    ],
)
def test_a_value_above_its_physical_ceiling_is_refused_before_any_work(
    samples, options, expected, monkeypatch
):
    def no_work(*args, **kwargs):
        raise AssertionError("the batch was built")

    monkeypatch.setattr(equations.Batch, "build", no_work)
    with pytest.raises(recoil_uq.ModelError) as error:
        recoil_uq.simulate(samples, duration=1.0, **options)
    assert expected in str(error.value) and "\n" not in str(error.value)
    if len(next(iter(samples.values()))) > 1:
        assert "(sample 1 of 2)" in str(error.value)


def test_the_command_line_gives_the_message_of_the_library(capsys):
    with pytest.raises(recoil_uq.ModelError) as error:
        recoil_uq.simulate({"riser_outer_diameter": [533.4]})
    assert main(["simulate", "--riser-outer-diameter", "533.4"]) == 2
    captured = capsys.readouterr()
    assert captured.err == f"recoil-uq: error: {error.value}\n" and captured.out == ""
    assert range_problem("riser_outer_diameter", 533.4) in captured.err


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--water-depth", "-100"], "water_depth = -100: invalid input: water_depth must be > 0"),
        (["--water-depth", "100000"], "water_depth = 100000: outside the physical range"),
        (["--riser-outer-diameter", "533.4"], "it looks like millimetres"),
        (["--heave-amplitude", "500"], "heave_amplitude = 500"),
        # held out: a wall that leaves no bore, a negative frequency, a mud lighter than water
        (["--riser-wall-thickness", "0.3"], "riser inner diameter"),
        (["--heave-frequency", "-0.3"], "heave_frequency = -0.3: invalid input"),
        (["--mud-density", "1.4"], "mud_density must exceed seawater_density"),
    ],
)
def test_simulate_on_the_command_line_refuses_bad_factor_values_in_one_line(argv, words):
    run = subprocess.run(
        [sys.executable, "-m", "recoil_uq.cli", "simulate", "--duration", "1", *argv],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 2, run
    assert run.stdout == "", run.stdout  # no table
    assert run.stderr.startswith("recoil-uq: error: ") and run.stderr.count("\n") == 1
    assert words in run.stderr and "Traceback" not in run.stderr


def test_physical_values_outside_the_study_range_run_and_are_said_once(caplog):
    samples = {"water_depth": [100.0, 6000.0, 1000.0], "heave_amplitude": [4.42, 4.42, 25.0]}
    with caplog.at_level(logging.WARNING, logger="recoil_uq.model"):
        ds = recoil_uq.simulate(samples, duration=1.0)
    assert (ds.status == "ok").all()
    (record,) = caplog.records  # one line for the call, naming both factors
    text = record.getMessage()
    assert "water_depth 6000 m (2 of 3 samples) outside the study range [500, 3000] m" in text
    assert "heave_amplitude 25 m (1 of 3 samples) outside the study range" in text
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="recoil_uq.model"):
        recoil_uq.simulate({"water_depth": [1000.0]}, duration=1.0)
    assert caplog.records == []  # inside the study range: nothing to say


def test_a_value_in_another_unit_but_physical_runs_with_the_hint(caplog):
    with caplog.at_level(logging.WARNING, logger="recoil_uq.model"):
        ds = recoil_uq.simulate({"ars_orifice_diameter": [3.0]}, duration=1.0, **ARS)
    assert ds.status.item() == "ok"  # a 3 m orifice: the vanishing valve (E10.4.7)
    assert "(in inches? ars_orifice_diameter = 0.0762 m)" in caplog.text


def test_impossible_samples_stay_per_sample_and_are_not_said_to_run(caplog):
    with caplog.at_level(logging.WARNING, logger="recoil_uq.model"):
        ds = recoil_uq.simulate({"water_depth": [-100.0, 1000.0]}, duration=1.0)
    assert ds.status.values[0] == "invalid input: water_depth must be > 0 m"
    assert ds.status.values[1] == "ok" and caplog.records == []


def test_the_phase_is_physical_at_any_angle(caplog):
    with caplog.at_level(logging.WARNING, logger="recoil_uq.model"):
        ds = recoil_uq.simulate({"phase_deg": [720.0, 0.0]}, duration=2.0)
    assert ds.status.values.tolist() == ["ok", "ok"]
    assert "phase_deg 720 deg (1 of 2 samples) outside the study range [0, 360) deg" in caplog.text
    assert ds.max_clearance.values[0] == pytest.approx(ds.max_clearance.values[1], abs=1e-9)


def test_a_study_says_its_values_outside_the_study_range_once_not_per_chunk(tmp_path, caplog):
    # a normal depth puts ~0.07 % of its runs outside [500, 3000] m (the file allows 0.1 %)
    study = tmp_path / "tail.toml"
    study.write_text(
        '[study]\nname = "tail"\nseed = 3\nchunk_size = 1000\n[solver]\nduration = 0.1\n'
        '[design]\nkind = "monte_carlo"\nn = 4000\n[factors]\n'
        'water_depth = { distribution = "normal", mean = 1750, std = 370 }\n',
        encoding="utf-8",
    )
    with caplog.at_level(logging.WARNING, logger="recoil_uq"):
        result = run_study(study, tmp_path / "out", progress=False)
    outside = result.results["water_depth"].values
    count = int(((outside < 500) | (outside > 3000)).sum())
    assert count > 0
    (record,) = caplog.records
    assert record.name == "recoil_uq.study"
    assert "the design: water_depth" in record.getMessage()
    assert f"({count} of 4000 samples) outside the study range [500, 3000] m" in record.getMessage()
