"""The batched solver against independent oracles (tests/support/reference_model.py).

- the exact modal solution of the linear model without drag and mud;
- a per-sample ``solve_ivp`` (DOP853, rtol 1e-9) of the full model, every option, on random
  samples across the ranges of model-spec §7: max/min clearance within 1 mm, their times
  within 0.02 s (the accuracy target of the solver issue).
"""

import numpy as np
import pytest
from reference_model import modal_exact_linear, reference_solve

import recoil_uq

NO_MUD = dict(mud_friction_sign=0.0, frontal_force_sign=0.0)


@pytest.mark.parametrize(
    "case",
    [
        {},  # base case
        dict(
            water_depth=500.0,
            riser_outer_diameter=0.5842,
            riser_wall_thickness=0.03175,
            heave_frequency=np.pi / 2,
            heave_amplitude=13.26,
            phase_deg=137.0,
        ),  # stiffest corner
        dict(water_depth=1200.0, dat_stiffness_factor=4.0, phase_deg=250.0),
    ],
)
def test_linear_model_against_the_exact_modal_solution(case):
    ds = recoil_uq.simulate(
        {k: [v] for k, v in case.items()} or {"phase_deg": [0.0]},
        drag=False,
        keep_time_series=True,
        **NO_MUD,
    )
    exact = modal_exact_linear(t=ds.time.values, **case)
    # Issue: "to better than 1e-4 m"; measured ≈ 1e-6 m at the default step.
    np.testing.assert_allclose(ds.clearance.values[0], exact, atol=1e-4, rtol=0)


OPTION_SETS = [
    dict(),  # the default model
    dict(dat_model="nonlinear"),
    dict(drag=False),
    dict(mud_friction="darcy", mud_friction_sign=1.0, frontal_force_sign=0.0),
    dict(mud_friction_sign=0.0, frontal_force_sign=1.0, dat_model="nonlinear", drag=False),
    dict(mud_friction="darcy", frontal_force_sign=-1.0, mud_friction_sign=-1.0, duration=20.0),
]


#: The seven factors of model-spec §7 (the reference model knows these).
PAPER_FACTORS = (
    "phase_deg",
    "water_depth",
    "heave_amplitude",
    "heave_frequency",
    "dat_stiffness_factor",
    "riser_outer_diameter",
    "riser_wall_thickness",
)


def random_cases(n, seed, max_amplitude=13.26):
    rng = np.random.default_rng(seed)
    cases = [
        {
            name: float(rng.uniform(recoil_uq.FACTORS[name].low, recoil_uq.FACTORS[name].high))
            for name in PAPER_FACTORS
        }
        for _ in range(n)
    ]
    for case in cases:
        case["heave_amplitude"] = min(case["heave_amplitude"], max_amplitude)
    return cases


@pytest.mark.parametrize(
    "seed, options",
    enumerate(OPTION_SETS),
    ids=lambda o: ",".join(f"{k}={v}" for k, v in o.items()) if isinstance(o, dict) else str(o),
)
def test_full_model_against_per_sample_solve_ivp(seed, options):
    # Without drag the nonlinear DAT mostly strokes out at large heave; keep it moderate there.
    # The nonlinear law strokes out (E4.4) beyond 8.2 m, where it is the tangent, not the
    # reference's gas law: keep most of those samples inside the limits.
    nonlinear = options.get("dat_model") == "nonlinear"
    undamped_nonlinear = nonlinear and options.get("drag") is False
    cases = random_cases(
        4, seed=100 + seed, max_amplitude=5.0 if undamped_nonlinear else 3.0 if nonlinear else 13.26
    )
    ds = recoil_uq.simulate({k: [c[k] for c in cases] for k in cases[0]}, **options)
    compared = 0
    for i, case in enumerate(cases):
        ref = reference_solve(**case, **options, compute_discharge_time=(i == 0))
        if ref["status"] != "ok" or ds.status[i].item() != "ok":
            # Only the nonlinear DAT can fail in the reference (a gas volume emptied); ours
            # reports that as the stroke-out outcome of model-spec-engineering E4.4.
            assert options.get("dat_model") == "nonlinear", (
                case,
                ref["status"],
                ds.status[i].item(),
            )
            assert ds.stroke_out[i].item() or ds.status[i].item().startswith("unresolved"), case
            continue
        if ds.stroke_out[i].item() and options.get("dat_model") == "nonlinear":
            # Beyond the E4.4 limits (10 % gas volume left) our law is the tangent
            # continuation, the reference's the gas law itself: not the same model there.
            continue
        compared += 1
        for name in ("max_clearance", "min_clearance", "final_clearance"):
            assert ds[name][i].item() == pytest.approx(ref[name], abs=1e-3), (name, case)
        for name in ("time_of_max_clearance", "time_of_min_clearance"):
            assert ds[name][i].item() == pytest.approx(ref[name], abs=0.02), (name, case)
        assert ds.max_piston_displacement[i].item() == pytest.approx(
            ref["max_piston_displacement"], abs=1e-3
        )
        assert ds.max_lmrp_velocity[i].item() == pytest.approx(ref["max_lmrp_velocity"], abs=2e-3)
        assert ds.static_elongation[i].item() == pytest.approx(ref["static_elongation"], rel=1e-12)
        np.testing.assert_allclose(ds.natural_period[i], ref["natural_periods"], rtol=1e-10)
        if i == 0:
            assert ds.discharge_time[i].item() == pytest.approx(ref["discharge_time"], abs=0.05)
    assert compared >= 2


def test_base_case_against_the_spec_sanity_values():
    # model-spec §5 sanity values; its minimum (−5.858 m) was computed with ω = 0.314 rad/s,
    # ours uses ω = π/10 exactly and gives −5.863 m (docs/model.md, "Sanity values").
    ds = recoil_uq.simulate({"phase_deg": [0.0]})
    assert ds.max_clearance.item() == pytest.approx(6.905, abs=1.5e-3)
    assert ds.time_of_max_clearance.item() == pytest.approx(6.51, abs=0.01)
    assert ds.min_clearance.item() == pytest.approx(-5.86297, abs=2e-4)  # oracle value
    assert ds.time_of_min_clearance.item() == pytest.approx(14.56, abs=0.01)
    assert ds.static_elongation.item() == pytest.approx(2.4948, abs=1e-4)
    assert ds.discharge_time.item() == pytest.approx(1104.6, abs=0.1)
    spec_frequency = recoil_uq.simulate({"phase_deg": [0.0], "heave_frequency": [0.314]})
    assert spec_frequency.min_clearance.item() == pytest.approx(-5.858, abs=1e-3)
