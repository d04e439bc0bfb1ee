"""A design kind is one record (recoil_uq.study.kinds): the registry lists every kind once, the
parser, plan, pipeline and analyze read the record, and a new kind is one module and one
registration line (the worked example of docs/architecture.md, run here)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import xarray as xr

from recoil_uq.study.analysis import analyze
from recoil_uq.study.analysis.common import (
    check_results,
    labelled_variable,
    output_coords,
    select_outputs,
)
from recoil_uq.study.designs import grid_design
from recoil_uq.study.kinds import KINDS, DesignKind, kind_of
from recoil_uq.study.kinds.common import ranges_of, varied_ranges
from recoil_uq.study.kinds.record import no_options
from recoil_uq.study.parser import parse_study
from recoil_uq.study.pipeline import analysis_file
from recoil_uq.study.plan import build_design


# --- the worked example: recoil_uq/study/kinds/two_level.py --------------------------------
def build(study, columns):
    """The 2^k corners of the [factors] ranges."""
    corners = {r.name: (r.low, r.high) for r in study.ranges}
    design = grid_design(corners, columns.base, units=columns.units)
    return dataclasses.replace(design, kind="two_level")


def main_effects(design, results, outputs=None):
    """Mean of each output at each factor's high level minus its mean at the low level."""
    check_results(design, results)
    outputs = select_outputs(results, outputs)
    highs = [
        design.samples[f].to_numpy() == max(design.settings["grid"][f]) for f in design.factors
    ]
    effects = [
        [results[o].values[high].mean() - results[o].values[~high].mean() for o in outputs]
        for high in highs
    ]
    return xr.Dataset(
        {"main_effect": labelled_variable(("factor", "output"), effects, "m", "main effect")},
        coords={"factor": list(design.factors), **output_coords(results, outputs)},
    )


KIND = DesignKind(
    name="two_level",
    design_keys=("kind",),
    analysis_keys=(),
    failed_policies=(),
    random=False,
    parse_design=no_options,
    parse_factors=ranges_of("two_level"),
    parse_analysis=no_options,
    build=build,
    analyse=main_effects,
    varied_factors=varied_ranges,
)
# --------------------------------------------------------------------------------------------

STUDY = """
[study]
name = "two level"
outputs = ["max_clearance"]

[design]
kind = "two_level"

[factors.water_depth]
low = 1000
high = 3000

[factors.heave_amplitude]
low = 1.0
high = 3.0
"""


def test_the_registry_lists_every_kind_once_in_the_order_of_the_docs():
    assert list(KINDS) == [
        "sweep",
        "grid",
        "morris",
        "sobol",
        "monte_carlo",
        "latin_hypercube",
        "sea_state_grid",
        "settings",
        "limiting_heave",
    ]
    assert all(kind.name == name for name, kind in KINDS.items())
    assert [name for name, kind in KINDS.items() if kind.random] == [
        "morris",
        "sobol",
        "monte_carlo",
        "latin_hypercube",
        "sea_state_grid",
    ]
    assert analysis_file("settings") == "settings.nc" and analysis_file("sobol") == "indices.nc"
    assert analysis_file("limiting_heave") == "limiting_heave.nc"
    assert analysis_file("") == "indices.nc"  # results of a kind unknown here
    with pytest.raises(ValueError, match="unknown design kind 'saltelli'; allowed: sweep, grid"):
        kind_of("saltelli")


def test_a_kind_is_one_module_and_one_registration_line(monkeypatch):
    with pytest.raises(ValueError, match="unknown design kind"):
        parse_study(STUDY)
    monkeypatch.setitem(KINDS, KIND.name, KIND)  # the registration line
    study = parse_study(STUDY)
    assert study.kind == "two_level"
    assert study.varied_factors == ("water_depth", "heave_amplitude")
    design = build_design(study)
    assert len(design) == 4 and design.kind == "two_level"
    y = 0.1 * design.samples["water_depth"].to_numpy() + design.samples["heave_amplitude"]
    results = xr.Dataset({"max_clearance": ("sample", y.to_numpy(), {"units": "m"})})
    ds = analyze(design, results, study.outputs, **study.analysis_options)
    np.testing.assert_allclose(ds.main_effect.sel(output="max_clearance"), [200.0, 2.0])
    with pytest.raises(ValueError, match=r"design.n = 8: unknown key for a two_level design"):
        parse_study(STUDY.replace('kind = "two_level"', 'kind = "two_level"\nn = 8'))
