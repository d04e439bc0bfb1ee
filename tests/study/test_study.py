"""Study files: the shipped ones load, units convert at the edge, malformed ones fail clearly."""

import dataclasses
import pickle
from pathlib import Path

import pytest

from recoil_uq.model.factors import FACTORS
from recoil_uq.study.parser import load_study, parse_study
from recoil_uq.study.study_file import DEFAULT_OUTPUTS, METRICS, Study, StudyError

ROOT = Path(__file__).resolve().parents[2]
# studies/nightly.toml is the configuration of recoil-uq nightly, not a study file
SHIPPED = sorted(p for p in (ROOT / "studies").glob("*.toml") if p.stem != "nightly")
TEST_STUDIES = sorted((Path(__file__).resolve().parents[1] / "studies").glob("*.toml"))

HEAD = '[study]\nname = "t"\nseed = 1\n'
SOBOL = HEAD + '[design]\nkind = "sobol"\nn = 8\n'
LHS = HEAD + '[design]\nkind = "latin_hypercube"\nn = 8\n'
SWEEP = HEAD + '[design]\nkind = "sweep"\n'
TWO = "[factors]\nwater_depth = {}\nheave_amplitude = {}\n"


def test_shipped_studies():
    assert [p.stem for p in SHIPPED] == [
        "engineering_envelope",
        "engineering_sobol",
        "engineering_uncertainty",
        "envelope",
        "morris",
        "operability",
        "recoil_settings",
        "section_4_4",
        "sobol",
        "uncertainty",
    ]
    kinds = {p.stem: load_study(p).kind for p in SHIPPED}
    assert kinds == {
        "envelope": "grid",
        "morris": "morris",
        "operability": "sea_state_grid",
        "section_4_4": "sweep",
        "sobol": "sobol",
        "uncertainty": "latin_hypercube",
        "engineering_envelope": "grid",
        "engineering_sobol": "sobol",
        "engineering_uncertainty": "latin_hypercube",
        "recoil_settings": "limiting_heave",
    }
    for name in (
        "engineering_envelope",
        "engineering_sobol",
        "engineering_uncertainty",
        "recoil_settings",
    ):
        engineering = load_study(ROOT / "studies" / f"{name}.toml")
        assert engineering.solver_options["formulation"] == "force_balance"
        assert engineering.solver_options["anti_recoil"] is True
    sobol = load_study(ROOT / "studies" / "sobol.toml")
    assert sobol.design_options == {"n": 1024, "second_order": True}
    assert sobol.analysis_options["calc_second_order"] is True
    groups = {r.name: r.group for r in sobol.ranges}
    assert groups["riser_outer_diameter"] == groups["riser_wall_thickness"] == "riser geometry"
    assert sum(g is None for g in groups.values()) == 5
    unc = load_study(ROOT / "studies" / "uncertainty.toml")
    assert unc.analysis_options["collision_margin"] == 0.0
    assert unc.source.endswith("uncertainty.toml") and unc.heave == "irregular"
    assert "[factors.significant_wave_height]" in unc.text


@pytest.mark.parametrize("path", TEST_STUDIES, ids=lambda p: p.stem)
def test_test_studies_load(path):
    study = load_study(path)
    assert study.name == path.stem
    assert set(study.outputs) <= set(METRICS)


def test_section_4_4_sweeps_and_units():
    study = load_study(ROOT / "studies" / "section_4_4.toml")
    sweeps = {s.name: s for s in study.sweeps}
    assert len(sweeps) == 7
    for sweep in sweeps.values():
        assert sweep.values == FACTORS[sweep.factor].sweep_values  # exactly, mm included
    assert all(s.fixed == () for s in sweeps.values())  # base runs bitwise identical
    small = {s.name: s for s in load_study(ROOT / "tests" / "studies" / "sweep_small.toml").sweeps}
    assert dict(small["riser outer diameter"].fixed) == {"riser_wall_thickness": 0.0254}
    assert study.solver_options == {
        "duration": 30.0,
        "dat_model": "linear",
        "drag": True,
        "mud_friction": "printed",
    }
    assert study.analysis_options == {}
    assert study.seed is None


def test_defaults_and_copies():
    study = parse_study(SOBOL + TWO)
    assert study.outputs == DEFAULT_OUTPUTS
    assert study.chunk_size == 512
    assert study.design_options == {"n": 8, "second_order": False}
    assert study.analysis_options == {
        "calc_second_order": False,
        "conf_level": 0.95,
        "num_resamples": 100,
        "failed": "refuse",
        "seed": 1,
    }
    depth, amplitude = study.ranges
    assert (depth.low, depth.high, depth.group) == (500.0, 3000.0, None)  # the §7 range
    assert (amplitude.low, amplitude.high) == (2.21, 13.26)
    options = study.analysis_options
    options["failed"] = "drop_blocks"
    assert study.analysis_options["failed"] == "refuse"  # a fresh dict every time
    with pytest.raises(dataclasses.FrozenInstanceError):
        study.seed = 2
    assert pickle.loads(pickle.dumps(study)) == study  # joblib workers can receive it
    hash(study)


def test_units_in_keys():
    study = parse_study(
        LHS + "[factors.riser_wall_thickness_mm]\ndistribution = 'normal'\n"
        "mean = 25.4\nstd = 0.5\n"
        "[factors.phase_deg]\ndistribution = 'uniform'\n"
        "low = 0\nhigh = 360\n"
    )
    dists = dict(study.distributions)
    assert list(dists) == ["phase_deg", "riser_wall_thickness"]  # FACTOR_NAMES order
    assert dists["riser_wall_thickness"].parameters == {"mean": 0.0254, "std": 0.0005}
    grid = parse_study(
        HEAD + "[design]\nkind = 'grid'\n[factors]\n"
        "riser_outer_diameter_mm = [482.6, 584.2]\n"
        "heave_frequency = 'section 4.4'\n"
    )
    assert dict(grid.grid) == {
        "heave_frequency": FACTORS["heave_frequency"].sweep_values,
        "riser_outer_diameter": (0.4826, 0.5842),
    }
    assert grid.varied_factors == ("heave_frequency", "riser_outer_diameter")


def test_analysis_options_per_kind():
    morris = parse_study(HEAD + "[design]\nkind = 'morris'\ntrajectories = 5\n" + TWO)
    assert morris.design_options == {"trajectories": 5, "levels": 4}
    assert morris.analysis_options == {
        "conf_level": 0.95,
        "num_resamples": 100,
        "failed": "drop_trajectories",
        "seed": 1,
    }
    unc = parse_study(
        LHS + "[solver]\ncollision_margin = 1.5\n[factors.water_depth]\n"
        "distribution = 'uniform'\nlow = 1000\nhigh = 2000\n"
        "[analysis]\nquantiles = [0.9, 0.1]\n"
    )
    assert unc.analysis_options == {
        "quantiles": [0.1, 0.9],
        "conf_level": 0.95,
        "failed": "refuse",
        "collision_margin": 1.5,
    }


def test_missing_file(tmp_path):
    path = tmp_path / "nope.toml"
    with pytest.raises(StudyError, match=r"nope\.toml: no such study file"):
        load_study(path)


def test_invalid_toml_names_the_file(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text("[study\nname = 1\n")
    with pytest.raises(StudyError, match=r"broken\.toml: not valid TOML"):
        load_study(path)


# (id, text, fragments that the one-line message must contain)
MALFORMED = [
    (
        "unknown top-level table",
        SOBOL + TWO + "[plots]\nx = 1\n",
        ["plots = {x = 1}", "unknown key", "allowed keys: study, solver"],
    ),
    (
        "unknown key in study",
        SOBOL.replace("seed = 1", "seed = 1\nsed = 2") + TWO,
        ["study.sed = 2", "unknown key", "did you mean 'seed'"],
    ),
    (
        "unknown key in design",
        SOBOL + "nn = 4\n[factors]\nwater_depth = {}\n",
        ["design.nn = 4", "unknown key for a sobol design", "allowed keys: kind, n, second_order"],
    ),
    (
        "key of another kind",
        HEAD + "[design]\nkind = 'morris'\ntrajectories = 4\nn = 8\n" + TWO,
        ["design.n = 8", "for a morris design"],
    ),
    (
        "unknown factor",
        SOBOL + "[factors]\nwater_dept = {}\n",
        [
            "factors.water_dept = {}",
            "unknown factor",
            "did you mean 'water_depth'",
            "riser_outer_diameter_mm",
        ],
    ),
    (
        "bare phase without unit",
        SWEEP + "[[sweeps]]\nphase = [0, 90]\n",
        ["sweeps[1].phase = [0, 90]", "unknown factor", "did you mean 'phase_deg'"],
    ),
    (
        "unknown design kind",
        HEAD + "[design]\nkind = 'saltelli'\n",
        ['design.kind = "saltelli"', "unknown design kind", "sweep, grid, morris, sobol"],
    ),
    (
        "inverted range",
        SOBOL + "[factors.water_depth]\nlow = 2000\nhigh = 1000\n",
        ["factors.water_depth.high = 1000", "greater than low = 2000", "inverted"],
    ),
    (
        "empty range",
        SOBOL + "[factors.heave_amplitude]\nlow = 4\nhigh = 4\n",
        ["factors.heave_amplitude.high = 4", "empty or inverted"],
    ),
    (
        "range outside §7",
        SOBOL + "[factors.water_depth]\nlow = 100\n",
        ["factors.water_depth.low = 100", "outside the §7 range [500, 3000] m"],
    ),
    (
        "mm range outside §7",
        SOBOL + "[factors.riser_wall_thickness_mm]\nhigh = 40\n",
        ["factors.riser_wall_thickness_mm.high = 40", "outside the §7 range [19.05, 31.75] mm"],
    ),
    (
        "mm value without unit key",
        SOBOL + TWO + "[fixed]\nriser_outer_diameter = 533.4\n",
        [
            "fixed.riser_outer_diameter = 533.4",
            "looks like millimetres",
            "riser_outer_diameter_mm = 533.4",
        ],
    ),
    (
        "mm sweep without unit key",
        SWEEP + "[[sweeps]]\nriser_wall_thickness = [19.05, 25.4]\n",
        ["sweeps[1].riser_wall_thickness[0] = 19.05", "looks like millimetres"],
    ),
    (
        "factor given twice",
        SOBOL + "[factors]\nriser_outer_diameter = {}\nriser_outer_diameter_mm = {}\n",
        ["factors.riser_outer_diameter_mm = {}", "already given by the key 'riser_outer_diameter'"],
    ),
    (
        "N not a power of two",
        SOBOL.replace("n = 8", "n = 1000") + TWO,
        ["design.n = 1000", "power of two"],
    ),
    (
        "second order not sampled",
        SOBOL + TWO + "[analysis]\ncalc_second_order = true\n",
        [
            "analysis.calc_second_order = true",
            "second-order sampling",
            "design.second_order = true",
        ],
    ),
    (
        "unknown distribution",
        LHS + "[factors.water_depth]\ndistribution = 'gamma'\n",
        [
            'factors.water_depth.distribution = "gamma"',
            "unknown distribution",
            "uniform, normal, truncnormal, lognormal, triangular",
        ],
    ),
    (
        "std not positive",
        LHS + "[factors.water_depth]\ndistribution = 'normal'\nmean = 2000\nstd = 0\n",
        ["factors.water_depth.std = 0", "must be > 0"],
    ),
    (
        "mode outside [low, high]",
        LHS + "[factors.heave_amplitude]\n"
        "distribution = 'triangular'\nlow = 3\nmode = 9\nhigh = 5\n",
        ["factors.heave_amplitude.mode = 9", "must lie in [low, high] = [3, 5]"],
    ),
    (
        "positional-style parameter name",
        LHS + "[factors.water_depth]\ndistribution = 'normal'\nloc = 2000\nscale = 10\n",
        [
            "factors.water_depth.loc = 2000",
            "unknown key for a normal distribution",
            "allowed keys: distribution, mean, std",
        ],
    ),
    (
        "missing distribution parameter",
        LHS + "[factors.water_depth]\ndistribution = 'uniform'\nlow = 1000\n",
        ["factors.water_depth.high is missing", "low, high"],
    ),
    (
        "normal with much mass outside §7",
        LHS + "[factors.water_depth]\ndistribution = 'normal'\nmean = 2900\nstd = 200\n",
        [
            'factors.water_depth = {distribution = "normal", mean = 2900, std = 200}',
            "outside the §7 range [500, 3000] m",
            "truncnormal",
        ],
    ),
    (
        "wrong type",
        SOBOL.replace("n = 8", "n = '8'") + TWO,
        ['design.n = "8"', "expected an integer, got string"],
    ),
    (
        "bool is not a number",
        SWEEP + "[solver]\nduration = true\n[[sweeps]]\nphase_deg = [0]\n",
        ["solver.duration = true", "expected a number [s], got boolean"],
    ),
    (
        "unknown solver option",
        SWEEP + "[solver]\nmethod = 'rk4'\n[[sweeps]]\nphase_deg = [0]\n",
        ['solver.method = "rk4"', "unknown key", "dat_model"],
    ),
    (
        "bad dat model",
        SWEEP + "[solver]\ndat_model = 'quadratic'\n[[sweeps]]\nphase_deg = [0]\n",
        ['solver.dat_model = "quadratic"', "linear, nonlinear"],
    ),
    (
        "bad mud friction",
        SWEEP + "[solver]\nmud_friction = 'moody'\n[[sweeps]]\nphase_deg = [0]\n",
        ['solver.mud_friction = "moody"', "printed, darcy"],
    ),
    (
        "bad sign",
        SWEEP + "[solver]\nmud_friction_sign = 2\n[[sweeps]]\nphase_deg = [0]\n",
        ["solver.mud_friction_sign = 2", "-1 (downward), 0 (off), +1"],
    ),
    (
        "time step too long",
        SWEEP + "[solver]\nduration = 5\ntime_step = 10\n[[sweeps]]\nphase_deg = [0]\n",
        ["solver.time_step = 10", "at most the duration"],
    ),
    (
        "negative seed",
        SOBOL.replace("seed = 1", "seed = -3") + TWO,
        ["study.seed = -3", "integer >= 0"],
    ),
    ("missing seed", SOBOL.replace("seed = 1\n", "") + TWO, ["study.seed is missing", "random"]),
    (
        "unknown output",
        SOBOL.replace("seed = 1", "seed = 1\noutputs = ['clearance']") + TWO,
        ['study.outputs[0] = "clearance"', "unknown metric", "max_clearance"],
    ),
    (
        "phase 360 in a sweep",
        SWEEP + "[[sweeps]]\nphase_deg = [0, 360]\n",
        ["sweeps[1].phase_deg[1] = 360", "[0, 360) deg"],
    ),
    (
        "two factors in one sweep",
        SWEEP + "[[sweeps]]\nphase_deg = [0]\nwater_depth = [500]\n",
        ["sweeps[1] = {phase_deg = [0], water_depth = [500]}", "exactly one factor"],
    ),
    (
        "duplicate sweep names",
        SWEEP + "[[sweeps]]\nname = 'a'\nphase_deg = [0]\n"
        "[[sweeps]]\nname = 'a'\nwater_depth = [500]\n",
        ['sweeps[2].name = "a"', "unique"],
    ),
    (
        "factors in a sweep study",
        SWEEP + "[factors]\nphase_deg = [0]\n",
        ["factors = {phase_deg = [0]}", "[[sweeps]]"],
    ),
    (
        "duplicate grid values",
        HEAD + "[design]\nkind = 'grid'\n[factors]\nheave_amplitude = [4.42, 4.42]\n",
        ["factors.heave_amplitude = [4.42, 4.42]", "distinct"],
    ),
    (
        "grid given a table",
        HEAD + "[design]\nkind = 'grid'\n[factors.phase_deg]\nlow = 0\n",
        ["factors.phase_deg = {low = 0}", "array of values [deg]"],
    ),
    (
        "odd Morris levels",
        HEAD + "[design]\nkind = 'morris'\ntrajectories = 4\nlevels = 5\n" + TWO,
        ["design.levels = 5", "even integer"],
    ),
    (
        "too many optimal trajectories",
        HEAD + "[design]\nkind = 'morris'\ntrajectories = 4\n"
        "optimal_trajectories = 4\n[factors]\nwater_depth = {}\n",
        ["design.optimal_trajectories = 4", "[2, design.trajectories - 1 = 3]"],
    ),
    (
        "fixed and varied",
        SOBOL + TWO + "[fixed]\nwater_depth = 1000\n",
        ["factors.water_depth = {}", "also in [fixed]"],
    ),
    (
        "group named after a factor",
        SOBOL + "[factors]\nwater_depth = {}\nheave_amplitude = { group = 'water_depth' }\n",
        ['factors.heave_amplitude.group = "water_depth"', "named after another varied factor"],
    ),
    (
        "bad failed policy",
        SOBOL + TWO + "[analysis]\nfailed = 'impute_mean'\n",
        ['analysis.failed = "impute_mean"', "refuse, drop_blocks"],
    ),
    (
        "analysis key for the wrong kind",
        SOBOL + TWO + "[analysis]\nquantiles = [0.5]\n",
        ["analysis.quantiles = [0.5]", "unknown key for a sobol design"],
    ),
    (
        "confidence level",
        SOBOL + TWO + "[analysis]\nconf_level = 95\n",
        ["analysis.conf_level = 95", "(0, 1)"],
    ),
    (
        "quantile outside [0, 1]",
        LHS + "[factors.water_depth]\ndistribution = 'uniform'\n"
        "low = 1000\nhigh = 2000\n[analysis]\nquantiles = [0.5, 5]\n",
        ["analysis.quantiles[1] = 5", "[0, 1]"],
    ),
    (
        "a single group",
        SOBOL + "[factors]\nriser_outer_diameter = { group = 'geometry' }\n"
        "riser_wall_thickness = { group = 'geometry' }\n",
        [
            'factors = {riser_outer_diameter = {group = "geometry"}',
            "at least 2 factors or groups",
            "got 1 (geometry)",
        ],
    ),
    ("missing name", '[study]\nseed = 1\n[design]\nkind = "sweep"\n', ["study.name is missing"]),
    ("missing design", HEAD, ["design is missing", "required"]),
]


@pytest.mark.parametrize(
    "text, fragments", [m[1:] for m in MALFORMED], ids=[m[0] for m in MALFORMED]
)
def test_malformed_studies(tmp_path, text, fragments):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(StudyError) as info:
        load_study(path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(f"{path}: ")
    for fragment in fragments:
        assert fragment in message, message


def test_study_error_is_a_value_error():
    assert issubclass(StudyError, ValueError)
    with pytest.raises(ValueError):
        parse_study("[study]\nname = 1\n", source="inline")


def test_study_is_a_plain_frozen_dataclass():
    assert dataclasses.is_dataclass(Study)
    fields = {f.name for f in dataclasses.fields(Study)}
    assert {
        "name",
        "kind",
        "seed",
        "chunk_size",
        "outputs",
        "sweeps",
        "ranges",
        "distributions",
        "fixed",
    } <= fields
