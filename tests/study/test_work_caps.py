"""Guards before work (issue 20, defects 4 and 5): a design's runs and memory and a run's
steps are estimated before anything is built; above a cap the command refuses in one line
with the estimate and the way to force it (``--force``, ``[study] force = true``,
``with recoil_uq.force()``), within a second."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from cli_checks import assert_refused

import recoil_uq
from recoil_uq.cli import main
from recoil_uq.errors import StudyError
from recoil_uq.model import guards
from recoil_uq.model.guards import WorkLimitError, estimate_call
from recoil_uq.model.options import SolverOptions
from recoil_uq.study.kinds import uncertainty
from recoil_uq.study.parser import load_study, parse_study
from recoil_uq.study.pipeline import run_study
from recoil_uq.study.plan import build_design, design_estimate

REPO = Path(__file__).resolve().parents[2]
STUDIES = sorted((REPO / "tests" / "studies").glob("*.toml")) + sorted(
    p for p in (REPO / "studies").glob("*.toml") if p.name != "nightly.toml"
)


def _levels(low: float, high: float, n: int) -> str:
    return "[" + ", ".join(f"{v:.6f}" for v in np.linspace(low, high, n)) + "]"


#: The three inputs of the issue, and held-out ones of the same kinds.
HUGE = {
    "grid 400^3": f"""[study]\nname = "g"\n[design]\nkind = "grid"\n[factors]
water_depth = {_levels(500, 3000, 400)}
heave_amplitude = {_levels(2.21, 13.26, 400)}
phase_deg = {_levels(0, 359, 400)}
""",
    "sobol 2**30": """[study]\nname = "s"\nseed = 1\n[design]\nkind = "sobol"\nn = 1073741824
[factors]\nwater_depth = {}\nphase_deg = {}\n""",
    # the kernel takes its own steps: time_step spaces only the series, so it is their memory
    "3000 s at 1e-6 s": """[study]\nname = "t"\n[solver]\nduration = 3000\ntime_step = 1e-6
keep_time_series = true\n[design]\nkind = "sweep"\n[[sweeps]]\nphase_deg = [0, 90]\n""",
    "tolerance 1e-12 over 3600 s x 10**6": """[study]\nname = "tol"\nseed = 1\n[solver]
duration = 3600\ntolerance = 1e-12\n[design]\nkind = "monte_carlo"\nn = 1000000
[factors]\nwater_depth = { distribution = "uniform", low = 500, high = 3000 }
""",
    # held out
    "morris 10**8": """[study]\nname = "m"\nseed = 1\n[design]\nkind = "morris"
trajectories = 100000000\n[factors]\nwater_depth = {}\nphase_deg = {}\n""",
    "monte carlo 10**9": """[study]\nname = "mc"\nseed = 1\n[design]\nkind = "monte_carlo"
n = 1000000000\n[factors]\nwater_depth = { distribution = "uniform", low = 500, high = 3000 }
""",
    "sea states 10**8": """[study]\nname = "ss"\nseed = 1\n[solver]\nheave = "irregular"
[design]\nkind = "sea_state_grid"\nsignificant_wave_height = [2, 4]\npeak_period = [10, 12]
realisations = 100000000\n""",
    "settings 10**6 phases x 20": """[study]\nname = "st"\n[solver]
formulation = "force_balance"\n[design]\nkind = "settings"\n[design.settings]
top_tension_ratio = [0.8, 0.85, 0.9, 0.95, 1.0, 1.05, 1.1, 1.15, 1.2, 1.25]
[design.conditions]\nwater_depth = [1000, 2000]\n[design.uncertainty]\nphases = 1000000\n""",
    "time series 1000 x 1e5 steps": """[study]\nname = "ts"\nseed = 1\n[solver]
duration = 100\ntime_step = 0.001\nkeep_time_series = true\n[design]\nkind = "monte_carlo"
n = 1000\n[factors]\nwater_depth = { distribution = "uniform", low = 500, high = 3000 }
""",
}


@pytest.mark.parametrize("name", HUGE)
def test_a_huge_study_is_refused_in_one_line_within_a_second(name, tmp_path, capsys):
    study = tmp_path / "huge.toml"
    study.write_text(HUGE[name], encoding="utf-8")
    out = tmp_path / "out"
    start = time.perf_counter()
    err = assert_refused(["run", str(study), "--out", str(out)], out, capsys, "above the work caps")
    assert time.perf_counter() - start < 1.0, err
    assert "(cap " in err and "--force" in err and "[study] force = true" in err


def test_the_issue_inputs_name_their_estimates(tmp_path):
    expected = {
        "grid 400^3": "64,000,000 runs (cap 10,000,000)",
        "sobol 2**30": "4,294,967,296 runs (cap 10,000,000)",
        "3000 s at 1e-6 s": "TiB of memory (cap 16 GiB)",
        "tolerance 1e-12 over 3600 s x 10**6": "sample-steps",
        "time series 1000 x 1e5 steps": "GiB of memory (cap 16 GiB)",
    }
    for name, words in expected.items():
        with pytest.raises(StudyError, match=r"above the work caps") as error:
            build_design(parse_study(HUGE[name]))
        assert words in str(error.value), (name, str(error.value))


def test_the_command_line_refuses_without_a_traceback(tmp_path):
    study = tmp_path / "huge.toml"
    study.write_text(HUGE["grid 400^3"], encoding="utf-8")
    run = subprocess.run(
        [sys.executable, "-m", "recoil_uq.cli", "run", str(study), "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 2 and run.stdout == ""
    assert run.stderr.startswith("recoil-uq: error: ") and run.stderr.count("\n") == 1
    assert "Traceback" not in run.stderr and not (tmp_path / "o").exists()


@pytest.mark.parametrize("study", STUDIES, ids=[p.stem for p in STUDIES])
def test_every_kind_counts_its_runs_before_building_and_nothing_shipped_trips_a_cap(study):
    parsed = load_study(study)
    estimate = design_estimate(parsed)
    assert estimate is not None and estimate.excess() == []
    design = build_design(parsed)
    # at most: a heave bound or the steepness limit skips runs, Morris counts its candidate
    # trajectories (built before the optimal ones are chosen), a stopping Sobol' its max_n
    assert len(design) <= estimate.runs
    options = parsed.design_options
    if not ({"skipped", "max_steepness"} & set(design.settings)) and not (
        {"stop_max_n", "optimal_trajectories"} & set(options)
    ):
        assert len(design) == estimate.runs


def test_simulate_refuses_absurd_step_counts_at_once_and_can_be_forced(monkeypatch):
    start = time.perf_counter()
    with pytest.raises(WorkLimitError) as error:  # the series' memory (time_step spaces them)
        recoil_uq.simulate({}, duration=3000.0, time_step=1e-6, keep_time_series=True)
    assert time.perf_counter() - start < 1.0
    text = str(error.value)
    assert "GiB of memory (cap 16 GiB)" in text and "\n" not in text
    assert "with recoil_uq.force(): simulate(...)" in text and "--force" in text
    # forced: the same call runs (caps lowered here, so that the forced run is short)
    monkeypatch.setattr(guards, "MAX_STEPS_PER_RUN", 10)
    with pytest.raises(WorkLimitError):
        recoil_uq.simulate({}, duration=1.0)
    with recoil_uq.force():
        assert recoil_uq.simulate({}, duration=1.0).status.item() == "ok"
    assert not guards.forced()  # only inside the block


def test_the_time_series_memory_counts_samples_series_and_steps():
    options = SolverOptions(duration=10.0, time_step=0.01, keep_time_series=True).resolve(None)
    without = SolverOptions(duration=10.0, time_step=0.01).resolve(None)
    per_run = estimate_call(1, options).memory - estimate_call(1, without).memory
    # 12 values per time point (6 series, 2 of 3 blocks), 1001 points, kept twice, 8 bytes
    assert per_run == 2 * 12 * 1001 * 8
    assert estimate_call(1000, options).memory == pytest.approx(
        1000 * estimate_call(1, options).memory
    )


def test_the_command_line_forces_a_case(monkeypatch, capsys):
    monkeypatch.setattr(guards, "MAX_STEPS_PER_RUN", 10)
    assert main(["simulate", "--duration", "1"]) == 2
    assert "steps per run (cap 10)" in capsys.readouterr().err
    assert main(["simulate", "--duration", "1", "--force"]) == 0


SWEEP = """[study]\nname = "three"\nchunk_size = 2\n{force}[solver]\nduration = 0.5
[design]\nkind = "sweep"\n[[sweeps]]\nphase_deg = [0, 90, 180]\n"""


def test_a_study_is_forced_by_its_key_by_run_force_and_by_the_command_line(
    monkeypatch, tmp_path, capsys
):
    monkeypatch.setattr(guards, "MAX_RUNS", 2)
    plain = tmp_path / "plain.toml"
    plain.write_text(SWEEP.format(force=""), encoding="utf-8")
    assert_refused(["run", str(plain), "--out", str(tmp_path / "a")], tmp_path / "a", capsys)
    assert main(["run", str(plain), "--out", str(tmp_path / "a"), "--force", "-q"]) == 0
    assert run_study(plain, tmp_path / "b", progress=False, force=True).results.sizes["sample"] == 3
    keyed = tmp_path / "keyed.toml"
    keyed.write_text(SWEEP.format(force="force = true\n"), encoding="utf-8")
    assert run_study(keyed, tmp_path / "c", progress=False).results.sizes["sample"] == 3
    # analyze rebuilds the design that ran, whatever its size
    assert main(["analyze", str(tmp_path / "a")]) == 0


def test_a_settings_study_lists_at_most_the_cap_of_phases():
    text = HUGE["settings 10**6 phases x 20"].replace("phases = 1000000", "phases = 100000000")
    start = time.perf_counter()
    with pytest.raises(StudyError, match=r"design\.uncertainty\.phases = 100000000: at most "):
        parse_study(text)
    assert time.perf_counter() - start < 1.0


def test_the_force_key_is_a_boolean():
    with pytest.raises(StudyError, match=r"study\.force = 1: expected true or false"):
        parse_study(SWEEP.format(force="force = 1\n"))


def test_a_drawn_value_beyond_a_physical_ceiling_is_refused_before_any_run(monkeypatch):
    text = """[study]\nname = "tail"\nseed = 1\n[design]\nkind = "monte_carlo"\nn = 64
[factors]\nwater_depth = { distribution = "uniform", low = 500, high = 3000 }\n"""
    study = parse_study(text)
    assert len(build_design(study)) == 64
    drawn = uncertainty.uncertainty_design

    def far_tail(*args, **kwargs):  # a distribution's tail far beyond any sea
        design = drawn(*args, **kwargs)
        design.samples.loc[3, "water_depth"] = 20000.0
        return design

    monkeypatch.setattr(uncertainty, "uncertainty_design", far_tail)
    with pytest.raises(StudyError) as error:
        build_design(study)
    assert str(error.value).startswith(
        "<string>: the drawn design: water_depth = 20000: outside the physical range"
    )
    assert "(sample 3 of 64); narrow the distribution" in str(error.value)
