"""The recoil-settings study on the real engineering model (force balance, anti-recoil valve
on, model-spec-engineering E8 checks at their defaults): a recommended setting survives a
finer phase grid than the study used, and the settings move the margins the way a riser
engineer expects (the figures are in docs/studies.md, "Settings: what the model does")."""

from __future__ import annotations

import numpy as np
import pytest

from recoil_uq.model.factors import base_values
from recoil_uq.model.solver import simulate
from recoil_uq.study.settings import settings_analysis, settings_design

#: E8's table on E's inputs (rig R1.5): the tension-ratio settings of this kind
OPTIONS = {
    "formulation": "force_balance",
    "anti_recoil": True,
    "criteria": "engineering",
    "dynamic_tension_limit": "derived",
}


@pytest.fixture(scope="module")
def study():
    """3000 m, A = 2.21 m, mud 1400 kg/m3; 3 tension ratios x 2 orifices x 6 phases."""
    design = settings_design(
        {"water_depth": (3000.0,), "heave_amplitude": (2.21,)},
        {"top_tension_ratio": (0.85, 0.9, 1.0), "ars_orifice_diameter": (0.0762, 0.1016)},
        {"phase_deg": tuple(60.0 * j for j in range(6))},
        base=base_values(),
    )
    return settings_analysis(design, simulate(design.samples, **OPTIONS))


def test_recommended_setting_passes_on_a_finer_phase_grid(study):
    rec = int(study["recommended_setting"].values[0])
    assert rec >= 0, "the study must recommend a setting here (measured: ratio 0.85, 4 in)"
    setting = study.isel(condition=0, setting=rec)
    # 24 phases 15 deg apart, offset by 7.5 deg: none of them is a phase of the study
    phases = 7.5 + 15.0 * np.arange(24)
    samples = {
        **base_values(),
        "water_depth": 3000.0,
        "heave_amplitude": 2.21,
        "top_tension_ratio": float(setting["top_tension_ratio"]),
        "ars_orifice_diameter": float(setting["ars_orifice_diameter"]),
    }
    fine = simulate(
        {
            name: np.full(phases.size, value) if name != "phase_deg" else phases
            for name, value in samples.items()
        },
        **OPTIONS,
    )
    assert set(fine["status"].values.astype(str)) == {"ok"}
    unsafe = float(np.mean(~fine["safe"].values.astype(bool)))
    # the study's statement: P(unsafe) inside its Wilson interval (0 of 6: [0, 0.390])
    assert unsafe <= float(setting["unsafe_probability_high"])
    assert unsafe == 0.0, fine["failed_checks"].values  # measured: every phase passes


@pytest.fixture(scope="module")
def sweeps():
    """1500 m, A = 2.21 m, 6 phases: tension ratios at 3 in, orifices at ratio 0.9."""
    ratios, orifices = (0.85, 0.9, 0.95, 1.0), (0.0508, 0.0762, 0.1016)
    pairs = [(t, 0.0762) for t in ratios] + [(0.9, d) for d in orifices if d != 0.0762]
    phases = 60.0 * np.arange(6)
    t, d, p = (
        np.repeat([a for a, _ in pairs], 6),
        np.repeat([b for _, b in pairs], 6),
        np.tile(phases, len(pairs)),
    )
    ds = simulate(
        {
            **{k: np.full(t.size, v) for k, v in base_values().items()},
            "water_depth": np.full(t.size, 1500.0),
            "top_tension_ratio": t,
            "ars_orifice_diameter": d,
            "phase_deg": p,
        },
        **OPTIONS,
    )
    worst = {}
    for i, pair in enumerate(pairs):
        part = ds.isel(sample=slice(6 * i, 6 * i + 6))
        worst[pair] = (
            float(part["margin_clearance"].min()),
            float(part["margin_stroke_up"].min()),
            float(part["max_lmrp_up_velocity"].max()),
        )
    return ratios, orifices, worst


def test_higher_tension_raises_the_clearance_margin_and_lowers_the_stroke_margin(sweeps):
    ratios, _, worst = sweeps
    clearance = [worst[(t, 0.0762)][0] for t in ratios]
    stroke = [worst[(t, 0.0762)][1] for t in ratios]
    assert np.all(np.diff(clearance) > 0.0), clearance
    assert np.all(np.diff(stroke) < 0.0), stroke


def test_a_smaller_orifice_lowers_the_lmrp_velocity(sweeps):
    _, orifices, worst = sweeps
    velocity = [worst[(0.9, d)][2] for d in orifices]
    assert np.all(np.diff(velocity) > 0.0), velocity
