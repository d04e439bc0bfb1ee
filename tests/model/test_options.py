"""Solver options: one default per option (its OptionRule), restated nowhere that can drift.

The ``simulate`` signature restates the defaults for its readers; these tests hold it, the
``SolverOptions`` fields and the resolved options of a run to the rules, name for name and
value for value. The command line's defaults are held to them in
``tests/system/test_cli.py``.
"""

import dataclasses
import inspect

import numpy as np
import pytest

from recoil_uq.model.options import (
    DEFAULT_DURATION,
    DEFAULT_IRREGULAR_DURATION,
    DEFAULT_TIME_STEP,
    OPTION_RULES,
    PAPER_STROKE_FRACTION,
    OptionError,
    ResolvedOptions,
    SolverOptions,
)
from recoil_uq.model.params import wang_gao_2019 as P
from recoil_uq.model.solver import simulate

FIELDS = dataclasses.fields(SolverOptions)
#: Keywords of simulate that are not options: the parameter set and explicit components.
NOT_OPTIONS = ("parameters", "heave_components", "threads")


def test_solver_options_fields_are_the_rules_in_their_order():
    assert [f.name for f in FIELDS] == list(OPTION_RULES)


@pytest.mark.parametrize("field", FIELDS, ids=lambda f: f.name)
def test_a_solver_options_default_is_its_rules_and_passes_it(field):
    rule = OPTION_RULES[field.name]
    assert field.default == rule.default
    assert type(field.default) is type(rule.default)
    if field.default is not None:
        assert rule.check(field.name, field.default) == field.default


def test_the_simulate_signature_restates_solver_options_name_for_name_value_for_value():
    parameters = inspect.signature(simulate).parameters
    keywords = {
        name: p.default
        for name, p in parameters.items()
        if p.kind is inspect.Parameter.KEYWORD_ONLY and name not in NOT_OPTIONS
    }
    assert list(keywords) == [f.name for f in FIELDS]
    defaults = {f.name: f.default for f in FIELDS}
    # the one intended difference: heave=None means "regular", or "irregular" when explicit
    # heave_components are given
    assert keywords.pop("heave") is None and defaults.pop("heave") == "regular"
    for name, default in defaults.items():
        assert keywords[name] == default and type(keywords[name]) is type(default), name
    assert {n: parameters[n].default for n in NOT_OPTIONS} == dict.fromkeys(NOT_OPTIONS)


def test_resolved_options_have_the_solver_options_names_and_steps():
    assert [f.name for f in dataclasses.fields(ResolvedOptions)] == [
        *(f.name for f in FIELDS),
        "steps",
    ]


def test_the_formulation_defaults_resolve_in_the_options():
    paper = SolverOptions().resolve(P)
    assert (paper.inertia, paper.stroke_limits) == ("submerged", None)
    assert (paper.duration, paper.time_step, paper.steps) == (DEFAULT_DURATION, 0.05, 600)
    nonlinear = SolverOptions(dat_model="nonlinear").resolve(P)
    assert nonlinear.stroke_limits == (
        -PAPER_STROKE_FRACTION * P.rod_end_volume / P.rod_end_area,
        PAPER_STROKE_FRACTION * P.rear_end_volume / P.rear_end_area,
    )
    assert nonlinear.stroke_limits == pytest.approx((-26.367, 8.222), abs=1e-3)  # E4.4
    force = SolverOptions(formulation="force_balance").resolve(P)
    expected = {  # model-spec-engineering E2.2, E4.3, E4.4, E6, E8
        "inertia": "dry",
        "stroke_limits": (-8.0, 8.0),
        "tension_basis": "rp16q",
        "tensioner_stiffness": None,  # per sample: the gas-law tangent at the setting
        "dynamic_tension_limit": None,  # per sample: T_ref/0.9
        "anti_recoil": False,
        "ars_direction": "up",
        "clearance_margin": 1.0,
        "tensioner_force_limit": 0.0,
        "effective_tension_limit": 0.0,
        "lmrp_velocity_limit": 5.0,
    }
    assert {name: getattr(force, name) for name in expected} == expected
    irregular = SolverOptions(heave="irregular", time_step=0.07).resolve(P)
    assert irregular.duration == DEFAULT_IRREGULAR_DURATION
    assert irregular.steps == 1286 and irregular.time_step == irregular.duration / 1286


def test_given_values_are_kept_and_a_zero_force_limit_resolves_to_plus_zero():
    given = SolverOptions(
        formulation="force_balance",
        clearance_margin=0.0,
        tensioner_force_limit=-0.0,
        effective_tension_limit=-2.0,
        ars_direction="both",
        anti_recoil=True,
        tension_basis=1.6e7,
    ).resolve(P)
    assert given.clearance_margin == 0.0
    assert np.signbit(given.tensioner_force_limit) == np.False_  # as ``value or 0.0`` read it
    assert (given.effective_tension_limit, given.ars_direction) == (-2.0, "both")
    assert (given.anti_recoil, given.tension_basis) == (True, 1.6e7)


def test_stroke_limits_outside_the_gas_volumes_are_refused_on_resolving():
    options = SolverOptions(dat_model="nonlinear", stroke_limits=(-30.0, 8.0))
    with pytest.raises(OptionError, match="limits inside the gas volumes"):
        options.resolve(P)


def test_the_resolved_defaults_reach_the_dataset():
    ds = simulate({"phase_deg": [0.0]}, formulation="force_balance", duration=1.0)
    assert ds.attrs["inertia"] == "dry" and ds.attrs["tension_basis"] == "rp16q"
    assert ds.attrs["ars_direction"] == "up" and ds.attrs["anti_recoil"] == 0
    assert ds.attrs["stroke_limits"] == [-8.0, 8.0]
    assert ds.attrs["time_step"] == DEFAULT_TIME_STEP and ds.attrs["duration"] == 1.0
    limits = {k: float(ds[f"limit_{k}"].item()) for k in ("clearance", "lmrp_velocity")}
    assert limits == {"clearance": 1.0, "lmrp_velocity": 5.0}
    assert ds.attrs["criteria"] == "rig" and "limit_max_tension" not in ds
    assert ds["dynamic_tension_limit"].item() == pytest.approx(20.016997e6, abs=1.0)  # R8.1
    derived = simulate(
        {"phase_deg": [0.0]},
        formulation="force_balance",
        duration=1.0,
        dynamic_tension_limit="derived",
        criteria="engineering",
    )
    assert derived["limit_max_tension"].item() == derived["reference_top_tension"].item() / 0.9
