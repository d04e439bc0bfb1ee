"""A corpus of bad inputs, each refused at the edge with a clear message.

- study files (TOML text written to a file) and command-line options of ``recoil-uq run``:
  exit code 2, one line on stderr naming the key (or option) and the bad value, and the
  output directory of an earlier run left byte for byte as it was (not even touched);
- the same through the library (``run_study``): a ``RunError`` / ``StudyError``;
- ``recoil_uq.simulate`` called with bad options, samples or parameters: a ``ValueError``
  (or ``TypeError`` for a wrong kind of object) naming the option or factor and the value.

The cases marked "found by this corpus" were gaps when it was written (a study accepted what
the solver then refused, after OUT was created; factor values refused without being named,
or booleans taken as numbers); the lead closed them.
"""

from __future__ import annotations

import re

import numpy as np
import pandas as pd
import pytest
from cli_checks import assert_refused, snapshot

import recoil_uq
from recoil_uq.cli import main
from recoil_uq.model.params import ParameterError
from recoil_uq.study.pipeline import RunError, run_study
from recoil_uq.study.study_file import StudyError

try:
    import distributed  # noqa: F401

    HAVE_DISTRIBUTED = True
except ImportError:  # pragma: no cover
    HAVE_DISTRIBUTED = False
needs_distributed = pytest.mark.skipif(
    not HAVE_DISTRIBUTED, reason="dask.distributed not installed: pip install -e '.[test,dask]'"
)

GOOD = """\
[study]
name = "good"
seed = 1
chunk_size = 4
outputs = ["max_clearance", "min_clearance"]
{study}
[solver]
duration = 1.0
{solver}
[design]
kind = "sobol"
n = 4
{design}
[factors]
{factors}
{rest}
"""
FACTORS = "phase_deg = {}\nheave_amplitude = {}\n"


def study(*, study="", solver="", design="", factors=FACTORS, rest="", replace=()):
    text = GOOD.format(study=study, solver=solver, design=design, factors=factors, rest=rest)
    for old, new in replace:
        assert old in text, old
        text = text.replace(old, new)
    return text


def other_kind(kind: str, body: str, design: str = "") -> str:
    return study(
        replace=[
            ('kind = "sobol"\nn = 4\n', f'kind = "{kind}"\n{design}\n'),
            ("[factors]\n" + FACTORS, body),
        ]
    )


def _params(cases):
    """Plain tuples ``(id, ...)`` as pytest params with that id; marked params as they are."""
    return [c if hasattr(c, "marks") else pytest.param(*c, id=c[0]) for c in cases]


# (id, study text, substrings of the one-line error: the key path and the value)
STUDY_CASES = [
    ("toml-syntax", "[study\nname = 1\n", ["not valid TOML", "line 1"]),
    ("name-missing", study(replace=[('name = "good"\n', "")]), ["study.name is missing"]),
    ("name-empty", study(replace=[('name = "good"', 'name = ""')]), ['study.name = ""']),
    ("seed-negative", study(replace=[("seed = 1", "seed = -1")]), ["study.seed = -1", ">= 0"]),
    ("seed-float", study(replace=[("seed = 1", "seed = 1.5")]), ["study.seed = 1.5", "integer"]),
    ("seed-missing", study(replace=[("seed = 1\n", "")]), ["study.seed is missing", "sobol"]),
    (
        "chunk-size-zero",
        study(replace=[("chunk_size = 4", "chunk_size = 0")]),
        ["study.chunk_size = 0", ">= 1"],
    ),
    (
        "chunk-size-bool",
        study(replace=[("chunk_size = 4", "chunk_size = true")]),
        ["study.chunk_size = true", "integer"],
    ),
    (
        "output-typo",
        study(replace=[('"min_clearance"]', '"min_clearence"]')]),
        ['study.outputs[1] = "min_clearence"', "did you mean 'min_clearance'"],
    ),
    (
        "output-status",
        study(replace=[('["max_clearance", "min_clearance"]', '["status"]')]),
        ['study.outputs[0] = "status"', "unknown metric"],
    ),
    ("unknown-top-table", study(rest="[extra]\na = 1\n"), ["extra = {a = 1}", "unknown key"]),
    (
        "solver-typo",
        study(replace=[("duration = 1.0", "duraton = 1.0")]),
        ["solver.duraton = 1.0", "did you mean 'duration'"],
    ),
    (
        "duration-zero",
        study(replace=[("duration = 1.0", "duration = 0")]),
        ["solver.duration = 0", "(0, 3600] s"],
    ),
    (
        "duration-negative",
        study(replace=[("duration = 1.0", "duration = -5")]),
        ["solver.duration = -5"],
    ),
    (
        "duration-nan",
        study(replace=[("duration = 1.0", "duration = nan")]),
        ["solver.duration = nan", "finite"],
    ),
    (
        "duration-inf",
        study(replace=[("duration = 1.0", "duration = inf")]),
        ["solver.duration = inf", "finite"],
    ),
    (
        "duration-string",
        study(replace=[("duration = 1.0", 'duration = "30 s"')]),
        ['solver.duration = "30 s"', "number"],
    ),
    # found by this corpus: accepted by the study, refused by the solver after OUT existed
    (
        "duration-beyond-solver",
        study(replace=[("duration = 1.0", "duration = 4000.0")]),
        ["solver.duration = 4000.0", "3600"],
    ),
    (
        "time-step-too-long",
        study(solver="time_step = 2.0"),
        ["solver.time_step = 2.0", "at most the duration"],
    ),
    ("time-step-zero", study(solver="time_step = 0.0"), ["solver.time_step = 0.0", "(0, 3600] s"]),
    (
        "dat-model",
        study(solver='dat_model = "quadratic"'),
        ['solver.dat_model = "quadratic"', "linear, nonlinear"],
    ),
    ("drag-int", study(solver="drag = 1"), ["solver.drag = 1", "true or false"]),
    (
        "mud-friction-case",
        study(solver='mud_friction = "Darcy"'),
        ['solver.mud_friction = "Darcy"', "did you mean 'darcy'"],
    ),
    (
        "sign-two",
        study(solver="mud_friction_sign = 2"),
        ["solver.mud_friction_sign = 2", "-1 (downward), 0 (off), +1"],
    ),
    ("sign-half", study(solver="frontal_force_sign = 0.5"), ["solver.frontal_force_sign = 0.5"]),
    (
        "margin-beyond-limit",
        study(solver="collision_margin = -2000.0"),
        ["solver.collision_margin = -2000.0", "allowed: a number in [-1000, 1000] m"],
    ),
    (
        "margin-beyond-solver",
        study(solver="collision_margin = 2000.0"),  # found by this corpus
        ["solver.collision_margin = 2000.0", "1000"],
    ),
    ("solver-parameters", study(solver="parameters = {}"), ["solver.parameters", "unknown key"]),
    (
        "kind-typo",
        study(replace=[('kind = "sobol"', 'kind = "sobel"')]),
        ['design.kind = "sobel"', "did you mean 'sobol'"],
    ),
    (
        "sobol-n-not-power",
        study(replace=[("n = 4", "n = 1000")]),
        ["design.n = 1000", "power of two"],
    ),
    ("sobol-n-float", study(replace=[("n = 4", "n = 4.0")]), ["design.n = 4.0", "integer"]),
    (
        "factor-typo",
        study(factors="water_dept = {}\nphase_deg = {}\n"),
        ["factors.water_dept = {}", "did you mean 'water_depth'"],
    ),
    (
        "range-inverted",
        study(factors="water_depth = { low = 3000, high = 1000 }\nphase_deg = {}\n"),
        ["factors.water_depth.high = 1000", "greater than low = 3000"],
    ),
    (
        "depth-zero",
        study(factors="water_depth = { low = 0 }\nphase_deg = {}\n"),
        ["factors.water_depth.low = 0", "[500, 3000] m"],
    ),
    (
        "depth-beyond",
        study(factors="water_depth = { high = 3000.5 }\nphase_deg = {}\n"),
        ["factors.water_depth.high = 3000.5", "[500, 3000] m"],
    ),
    (
        "depth-nan",
        study(factors="water_depth = { low = nan }\nphase_deg = {}\n"),
        ["factors.water_depth.low = nan", "finite"],
    ),
    (
        "wall-zero",
        study(factors="riser_wall_thickness = { low = 0 }\nphase_deg = {}\n"),
        ["factors.riser_wall_thickness.low = 0", "[0.01905, 0.03175] m"],
    ),
    (
        "wall-millimetres-in-metres",
        study(factors="riser_wall_thickness = { low = 19.05 }\nphase_deg = {}\n"),
        ["factors.riser_wall_thickness.low = 19.05", "riser_wall_thickness_mm"],
    ),
    (
        "diameter-metres-in-mm",
        study(factors="riser_outer_diameter_mm = { low = 0.4826 }\nphase_deg = {}\n"),
        ["factors.riser_outer_diameter_mm.low = 0.4826", "[482.6, 584.2] mm"],
    ),
    (
        "factor-twice",
        study(factors="riser_outer_diameter_mm = {}\nriser_outer_diameter = {}\nphase_deg = {}\n"),
        ["factors.riser_outer_diameter = {}", "give it once"],
    ),
    (
        "phase-360-excluded",
        study(factors="phase_deg = { low = 361 }\nwater_depth = {}\n"),
        ["factors.phase_deg.low = 361", "[0, 360) deg"],
    ),
    (
        "one-factor",
        study(factors="phase_deg = {}\n"),
        ["factors = {phase_deg = {}}", "at least 2 factors"],
    ),
    (
        "fixed-and-varied",
        study(rest="[fixed]\nheave_amplitude = 5.0\n"),
        ["factors.heave_amplitude = {}", "also in [fixed]"],
    ),
    (
        "fixed-dat-zero",
        study(rest="[fixed]\ndat_stiffness_factor = 0\n"),
        ["fixed.dat_stiffness_factor = 0", "[0.5, 4]"],
    ),
    (
        "fixed-string",
        study(rest='[fixed]\nwater_depth = "deep"\n'),
        ['fixed.water_depth = "deep"', "number"],
    ),
    (
        "second-order-analysis",
        study(rest="[analysis]\ncalc_second_order = true\n"),
        ["analysis.calc_second_order = true", "second-order sampling"],
    ),
    (
        "conf-level",
        study(rest="[analysis]\nconf_level = 1.5\n"),
        ["analysis.conf_level = 1.5", "(0, 1)"],
    ),
    (
        "failed-policy",
        study(rest='[analysis]\nfailed = "ignore"\n'),
        ['analysis.failed = "ignore"', "refuse, drop_blocks"],
    ),
    (
        "sweep-two-factors",
        other_kind("sweep", "[[sweeps]]\nphase_deg = [0]\nwater_depth = [1000]\n"),
        ["sweeps[1] = ", "exactly one factor"],
    ),
    (
        "sweep-nan",
        other_kind("sweep", "[[sweeps]]\nwater_depth = [1000, nan]\n"),
        ["sweeps[1].water_depth[1] = nan", "finite"],
    ),
    (
        "sweep-negative-frequency",
        other_kind("sweep", "[[sweeps]]\nheave_frequency = [-0.1]\n"),
        ["sweeps[1].heave_frequency[0] = -0.1", "rad/s"],
    ),
    (
        "grid-duplicate",
        other_kind("grid", "[factors]\nphase_deg = [0, 0]\n"),
        ["factors.phase_deg = [0, 0]", "distinct"],
    ),
    (
        "normal-too-wide",
        other_kind(
            "latin_hypercube",
            '[factors.water_depth]\ndistribution = "normal"\nmean = 1000\nstd = 500\n',
            "n = 8",
        ),
        ["factors.water_depth = ", "15.87%", "truncnormal"],
    ),
    (
        "std-negative",
        other_kind(
            "latin_hypercube",
            '[factors.water_depth]\ndistribution = "normal"\nmean = 1000\nstd = -5\n',
            "n = 8",
        ),
        ["factors.water_depth.std = -5", "> 0"],
    ),
    (
        "morris-levels-odd",
        other_kind(
            "morris",
            "[factors]\nphase_deg = {}\nwater_depth = {}\n",
            "trajectories = 4\nlevels = 3",
        ),
        ["design.levels = 3", "even"],
    ),
]


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """An output directory of a finished run, which no bad input may touch."""
    root = tmp_path_factory.mktemp("finished")
    good = root / "good.toml"
    good.write_text(study())
    out = root / "out"
    assert main(["run", str(good), "--out", str(out), "--no-progress"]) == 0
    return good, out


@pytest.mark.parametrize("name, text, expected", _params(STUDY_CASES))
def test_bad_study_file(name, text, expected, finished, tmp_path, capsys):
    _, out = finished
    path = tmp_path / f"{name}.toml"
    path.write_text(text, encoding="utf-8")
    err = assert_refused(
        ["run", str(path), "--out", str(out), "--no-progress"], out, capsys, f"{path}: ", *expected
    )
    # The same into a new directory: it is not even created.
    assert_refused(
        ["run", str(path), "--out", str(tmp_path / "new"), "--no-progress"],
        tmp_path / "new",
        capsys,
        *expected,
    )
    # And through the library: the same message, as a StudyError.
    with pytest.raises(StudyError) as caught:
        run_study(path, out, progress=False)
    assert str(caught.value) == err.removeprefix("recoil-uq: error: ").rstrip("\n")


def test_study_file_that_is_not_readable(finished, tmp_path, capsys):
    _, out = finished
    assert_refused(
        ["run", str(tmp_path / "missing.toml"), "--out", str(out)],
        out,
        capsys,
        "missing.toml",
        "no such study file",
    )
    (tmp_path / "latin1.toml").write_bytes('[study]\nname = "Sm\xf8rbr\xf8d"\n'.encode("latin-1"))
    assert_refused(
        ["run", str(tmp_path / "latin1.toml"), "--out", str(out)],
        out,
        capsys,
        "latin1.toml",
        "cannot read",
    )
    assert_refused(["run", str(tmp_path), "--out", str(out)], out, capsys, str(tmp_path))


# (id, extra command-line arguments, substrings of the error)
OPTION_CASES = [
    ("n-jobs-zero", ["--n-jobs", "0"], ["--n-jobs", "'0'", "non-zero"]),
    ("n-jobs-word", ["--n-jobs", "all"], ["--n-jobs", "'all'"]),
    ("chunk-size-negative", ["--chunk-size", "-3"], ["--chunk-size", "'-3'", ">= 1"]),
    (
        "chunk-size-other-than-on-disk",
        ["--chunk-size", "5"],
        ["--chunk-size: 5", "chunk size 4", "--fresh"],
    ),
    ("backend-unknown", ["--backend", "spark"], ["--backend", "'spark'", "loky", "dask"]),
    (
        "scheduler-without-dask",
        ["--scheduler", "tcp://127.0.0.1:8786"],
        ["--scheduler: 'tcp://127.0.0.1:8786'", "--backend dask"],
    ),
    pytest.param(
        "scheduler-not-an-address",
        ["--backend", "dask", "--scheduler", "my laptop"],
        ["--scheduler: 'my laptop'", "tcp://host:8786"],
        id="scheduler-not-an-address",
        marks=needs_distributed,
    ),
    pytest.param(
        "scheduler-unknown-protocol",
        ["--backend", "dask", "--scheduler", "http://h:1"],
        ["--scheduler: 'http://h:1'", "unknown address scheme"],
        id="scheduler-unknown-protocol",
        marks=needs_distributed,
    ),
    pytest.param(
        "scheduler-unreachable",
        ["--backend", "dask", "--scheduler", "tcp://127.0.0.1:9"],
        ["--scheduler: 'tcp://127.0.0.1:9'", "cannot connect", "dask scheduler"],
        id="scheduler-unreachable",
        marks=needs_distributed,
    ),
    ("no-out", None, ["--out"]),
    ("unknown-option", ["--bogus"], ["--bogus"]),
]


@pytest.fixture
def short_connect_timeout():
    if HAVE_DISTRIBUTED:
        import dask

        with dask.config.set({"distributed.comm.timeouts.connect": "1s"}):
            yield
    else:  # pragma: no cover
        yield


@pytest.mark.parametrize("name, extra, expected", _params(OPTION_CASES))
def test_bad_command_line_option(name, extra, expected, finished, capsys, short_connect_timeout):
    good, out = finished
    argv = ["run", str(good)] + (["--out", str(out), *extra] if extra is not None else [])
    assert_refused(argv, out, capsys, *expected)


# (id, keyword arguments of run_study, substrings of the RunError)
API_RUN_CASES = [
    ("n-jobs-float", {"n_jobs": 1.5}, ["--n-jobs: 1.5"]),
    ("n-jobs-bool", {"n_jobs": True}, ["--n-jobs: True"]),
    ("chunk-size-zero", {"chunk_size": 0}, ["--chunk-size: 0"]),
    ("backend-typo", {"backend": "Dask"}, ["--backend: 'Dask'", "allowed: loky, dask"]),
    ("backend-not-a-string", {"backend": 3}, ["--backend: 3"]),
    (
        "scheduler-with-loky",
        {"scheduler": "tcp://127.0.0.1:8786"},
        ["--scheduler: 'tcp://127.0.0.1:8786'", "backend 'dask'"],
    ),
    (
        "scheduler-not-an-address",
        {"backend": "dask", "scheduler": 8786},
        ["--scheduler: 8786", "tcp://host:8786"],
    ),
    ("scheduler-empty", {"backend": "dask", "scheduler": " "}, ["--scheduler: ' '"]),
]


@pytest.mark.parametrize("name, options, expected", _params(API_RUN_CASES))
def test_bad_run_study_argument(name, options, expected, finished):
    good, out = finished
    before = snapshot(out)
    with pytest.raises(RunError) as caught:
        run_study(good, out, progress=False, fresh=True, **options)
    for text in expected:
        assert text in str(caught.value), (text, str(caught.value))
    assert snapshot(out) == before


# (id, samples, keyword options, exception type, substrings of its message)
ONE = {"phase_deg": [0.0]}
SIMULATE_CASES = [
    ("duration-negative", ONE, {"duration": -1.0}, ValueError, ["'duration' = -1.0"]),
    ("duration-nan", ONE, {"duration": float("nan")}, ValueError, ["'duration' = nan"]),
    ("duration-string", ONE, {"duration": "5"}, ValueError, ["'duration'", "'5'"]),
    ("duration-too-long", ONE, {"duration": 1e6}, ValueError, ["'duration' = 1000000.0"]),
    ("time-step-zero", ONE, {"time_step": 0.0}, ValueError, ["'time_step' = 0.0"]),
    (
        "time-step-beyond-duration",
        ONE,
        {"duration": 1.0, "time_step": 2.0},
        ValueError,
        ["'time_step' = 2.0", "(0, 1] s"],
    ),
    ("dat-model", ONE, {"dat_model": "quadratic"}, ValueError, ["'dat_model' = 'quadratic'"]),
    ("drag-string", ONE, {"drag": "yes"}, ValueError, ["'drag'", "'yes'"]),
    ("mud-friction", ONE, {"mud_friction": "fanning"}, ValueError, ["'mud_friction' = 'fanning'"]),
    ("sign-two", ONE, {"mud_friction_sign": 2}, ValueError, ["'mud_friction_sign' = 2"]),
    ("sign-bool", ONE, {"frontal_force_sign": True}, ValueError, ["'frontal_force_sign' = True"]),
    (
        "margin-inf",
        ONE,
        {"collision_margin": float("inf")},
        ValueError,
        ["'collision_margin' = inf"],
    ),
    ("keep-series-int", ONE, {"keep_time_series": 1}, ValueError, ["'keep_time_series'", "1"]),
    (
        "parameter-unknown",
        ONE,
        {"parameters": {"water_dept": 1.0}},
        ParameterError,
        ["'water_dept'"],
    ),
    (
        "parameter-negative",
        ONE,
        {"parameters": {"mud_density": -1.0}},
        ParameterError,
        ["'mud_density' = -1.0"],
    ),
    (
        "parameter-mud-lighter-than-sea",
        ONE,
        {"parameters": {"mud_density": 1000.0}},
        ParameterError,
        ["'mud_density' = 1000.0", "seawater_density"],
    ),
    ("parameters-wrong-type", ONE, {"parameters": [1]}, ParameterError, ["got list"]),
    ("factor-unknown", {"phase": [0.0]}, {}, ValueError, ["'phase'"]),
    (
        "factor-nan",
        {"water_depth": [1000.0, np.nan]},
        {},
        ValueError,
        ["'water_depth'", "nan", "sample 1"],
    ),
    ("factor-inf", {"heave_amplitude": [np.inf]}, {}, ValueError, ["'heave_amplitude'", "inf"]),
    ("factor-2d", {"phase_deg": [[0.0, 1.0]]}, {}, ValueError, ["'phase_deg'", "(1, 2)"]),
    (
        "factor-lengths",
        {"phase_deg": [0.0, 1.0], "water_depth": [1e3, 2e3, 3e3]},
        {},
        ValueError,
        ["'phase_deg': 2", "'water_depth': 3"],
    ),
    ("samples-empty", pd.DataFrame({"phase_deg": []}), {}, ValueError, ["empty"]),
    ("samples-list", [1.0, 2.0], {}, ValueError, ["got list"]),
    ("samples-none", None, {}, ValueError, ["got NoneType"]),
    ("factor-complex", {"phase_deg": [1j]}, {}, ValueError, ["'phase_deg'"]),
    # found by this corpus: the value was not named / booleans were taken as 1.0
    ("factor-string", {"phase_deg": ["north"]}, {}, ValueError, ["'phase_deg'", "'north'"]),
    ("factor-bool", {"phase_deg": [True]}, {}, ValueError, ["'phase_deg'", "True"]),
    (
        "factor-mixed-objects",
        {"water_depth": np.array([1000.0, "deep"], dtype=object)},
        {},
        ValueError,
        ["'water_depth'", "'deep'"],
    ),
]


@pytest.mark.parametrize("name, samples, options, error, expected", _params(SIMULATE_CASES))
def test_bad_simulate_call(name, samples, options, error, expected):
    with pytest.raises(error) as caught:
        recoil_uq.simulate(samples, **{"duration": 1.0, **options})
    message = str(caught.value)
    for text in expected:
        assert text in message, (text, message)
    assert "\n" not in message


def test_the_corpus_is_large_enough():
    assert len(STUDY_CASES) + len(OPTION_CASES) + len(API_RUN_CASES) + len(SIMULATE_CASES) >= 30
    assert len(SIMULATE_CASES) >= 20 and len(STUDY_CASES) >= 30
    ids = [c.id for c in _params(STUDY_CASES)]
    assert len(ids) == len(set(ids))
    assert all(re.fullmatch(r"[a-z0-9-]+", i) for i in ids)
