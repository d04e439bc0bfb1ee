"""Seeded fuzzing of ``recoil_uq.simulate``: 10,080 samples inside, at the edges of, beyond
and outside the physically possible of the §7 ranges, under every solver option.

Every sample either succeeds with finite, consistent metrics, or is flagged per sample with
a reason and NaN metrics; no exception escapes, no "ok" sample carries a NaN.

Options: the 8 model variants (linear / nonlinear DAT, drag on / off, printed / darcy mud
friction), each with 3 of the 9 sign pairs (mud_friction_sign, frontal_force_sign) in
{-1, 0, 1}^2, a Latin square so that every variant meets each value of each sign and all
9 pairs occur: 24 batches of 420 samples (128 of them the corners of the §7 box).
"""

from __future__ import annotations

import itertools
import math
import warnings

import numpy as np
import pandas as pd
import pytest

import recoil_uq
from recoil_uq.model.factors import FACTORS as ALL_FACTORS
from recoil_uq.model.factors import MIN_ANNULUS_GAP
from recoil_uq.model.metrics import METRICS as ALL_METRICS
from recoil_uq.model.metrics import metrics_of

#: The float outputs of the paper's formulation that every solved sample has (event times,
#: NaN when the event does not happen, excepted).
METRICS = tuple(
    name
    for name in metrics_of("wang_gao_2019")
    if ALL_METRICS[name].kind == "scalar" and not ALL_METRICS[name].event
)

DURATION = 5.0
#: No clearance of a successful sample is this large, even with the inputs beyond §7 of
#: this corpus (the largest seen is ~150 m: a DAT of 0.05 K under a 30 m heave) [m].
CLEARANCE_BOUND = 1e3
PER_BATCH = 420
PIPE = recoil_uq.wang_gao_2019.drill_pipe_outer_diameter

#: Physically possible values outside §7, below and above the range.
BEYOND = {
    "phase_deg": ((-720.0, 0.0), (360.0, 1080.0)),
    "water_depth": ((50.0, 500.0), (3000.0, 6000.0)),
    "heave_amplitude": ((0.0, 2.21), (13.26, 30.0)),
    "heave_frequency": ((0.01, math.pi / 20), (math.pi / 2, 4.0)),
    "dat_stiffness_factor": ((0.05, 0.5), (4.0, 20.0)),
    "riser_outer_diameter": ((0.3, 0.4826), (0.5842, 0.8)),
    "riser_wall_thickness": ((0.005, 0.01905), (0.03175, 0.06)),
}
#: The seven factors of model-spec §7 fuzzed here (the engineering ones are the force
#: balance's, tests/model/test_force_balance.py).
FACTORS = {name: ALL_FACTORS[name] for name in BEYOND}
FACTOR_NAMES = tuple(FACTORS)
#: Values no riser can have (the phase has none).
IMPOSSIBLE = {
    "water_depth": (0.0, -100.0, -1e-300),
    "heave_amplitude": (-1.0, -1e-9),
    "heave_frequency": (0.0, -0.3),
    "dat_stiffness_factor": (0.0, -1.0),
    "riser_outer_diameter": (0.0, -0.5),
    "riser_wall_thickness": (0.0, -0.01),
}

_LATIN = (((-1, -1), (0, 1), (1, 0)), ((-1, 0), (0, -1), (1, 1)), ((-1, 1), (0, 0), (1, -1)))
VARIANTS = list(itertools.product(("linear", "nonlinear"), (True, False), ("printed", "darcy")))
COMBOS = [
    (dat, drag, mud, float(fs), float(ff))
    for i, (dat, drag, mud) in enumerate(VARIANTS)
    for fs, ff in _LATIN[i % 3]
]


def corners() -> pd.DataFrame:
    """The 2^7 corners of the §7 box (the phase at 0 and just below 360)."""
    ends = [
        (f.low, f.high if f.high_inclusive else np.nextafter(f.high, -np.inf))
        for f in (FACTORS[name] for name in FACTOR_NAMES)
    ]
    return pd.DataFrame(list(itertools.product(*ends)), columns=list(FACTOR_NAMES))


def fuzz_samples(rng: np.random.Generator, n: int) -> pd.DataFrame:
    """Per factor independently: inside (45 %), at an edge (25 %), beyond the range (20 %)
    or impossible (10 %); plus riser walls that leave no bore, a bore exactly the drill
    pipe's diameter (no annulus), or a hair wider (an annulus of 1e-17 m)."""
    columns = {}
    for name, factor in ((name, FACTORS[name]) for name in FACTOR_NAMES):
        kind = rng.choice(4, p=(0.45, 0.25, 0.20, 0.10), size=n)
        high = factor.high if factor.high_inclusive else np.nextafter(factor.high, -np.inf)
        values = rng.uniform(factor.low, factor.high, n)
        edges = np.array(
            [factor.low, high, np.nextafter(factor.low, np.inf), np.nextafter(high, -np.inf)]
        )
        values = np.where(kind == 1, rng.choice(edges, n), values)
        (a, b), (c, d) = BEYOND[name]
        beyond = np.where(rng.random(n) < 0.5, rng.uniform(a, b, n), rng.uniform(c, d, n))
        values = np.where(kind == 2, beyond, values)
        if name in IMPOSSIBLE:
            values = np.where(kind == 3, rng.choice(IMPOSSIBLE[name], n), values)
        columns[name] = values
    outer = columns["riser_outer_diameter"]
    closing = rng.random(n)
    annulus = (outer - PIPE) / 2.0
    wall = columns["riser_wall_thickness"]
    wall = np.where(closing < 0.02, outer / 2.0, wall)  # no bore at all
    wall = np.where((closing >= 0.02) & (closing < 0.04), annulus, wall)  # bore = pipe
    wall = np.where(
        (closing >= 0.04) & (closing < 0.06),  # a hair wider
        np.nextafter(annulus, -np.inf),
        wall,
    )
    columns["riser_wall_thickness"] = wall
    return pd.DataFrame(columns)


def impossible(samples: pd.DataFrame) -> np.ndarray:
    """Samples that no riser can have, worked out here independently of the solver (but for
    the narrowest annulus the mud model takes, MIN_ANNULUS_GAP)."""
    s = {name: samples[name].to_numpy() for name in FACTOR_NAMES}
    inner = s["riser_outer_diameter"] - 2.0 * s["riser_wall_thickness"]
    return (
        (s["water_depth"] <= 0)
        | (s["heave_amplitude"] < 0)
        | (s["heave_frequency"] <= 0)
        | (s["dat_stiffness_factor"] <= 0)
        | (s["riser_outer_diameter"] <= 0)
        | (s["riser_wall_thickness"] <= 0)
        | (inner <= PIPE)
        | (inner - PIPE < 2 * MIN_ANNULUS_GAP)
    )


def _batch(index: int) -> pd.DataFrame:
    rng = np.random.default_rng(20261212 + index)
    batch = pd.concat([corners(), fuzz_samples(rng, PER_BATCH - 128)], ignore_index=True)
    return batch.iloc[rng.permutation(len(batch))].reset_index(drop=True)


def test_the_fuzz_corpus_covers_what_it_claims():
    assert len(COMBOS) * PER_BATCH >= 10_000
    assert {c[0] for c in COMBOS} == {"linear", "nonlinear"}
    assert {c[1] for c in COMBOS} == {True, False} and {c[2] for c in COMBOS} == {
        "printed",
        "darcy",
    }
    assert {(c[3], c[4]) for c in COMBOS} == set(itertools.product((-1.0, 0.0, 1.0), repeat=2))
    for variant in VARIANTS:  # each variant meets every value of each sign
        pairs = [(c[3], c[4]) for c in COMBOS if c[:3] == variant]
        assert {p[0] for p in pairs} == {p[1] for p in pairs} == {-1.0, 0.0, 1.0}
    batch = _batch(0)
    assert impossible(batch).mean() > 0.3  # a good share of impossible samples
    assert len(batch.drop_duplicates()) > PER_BATCH - 10


@pytest.mark.parametrize(
    "index, combo",
    list(enumerate(COMBOS)),
    ids=[f"{d}-drag{int(g)}-{m}-s{int(a):+d}{int(b):+d}" for d, g, m, a, b in COMBOS],
)
def test_every_sample_is_solved_or_flagged(index, combo):
    dat, drag, mud, friction_sign, frontal_sign = combo
    samples = _batch(index)
    margin = 0.25
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ds = recoil_uq.simulate(
            samples,
            duration=DURATION,
            dat_model=dat,
            drag=drag,
            mud_friction=mud,
            mud_friction_sign=friction_sign,
            frontal_force_sign=frontal_sign,
            collision_margin=margin,
        )
    assert not caught, {str(w.message) for w in caught}  # no warning escapes either

    assert ds.sizes["sample"] == len(samples)
    for name in FACTOR_NAMES:  # the samples come back in order, unchanged
        assert ds[name].values.tobytes() == samples[name].to_numpy().tobytes()
    status = ds["status"].values.astype(str)
    ok = status == "ok"
    metrics = np.stack([ds[name].values for name in METRICS], axis=1)
    periods = ds["natural_period"].values

    # Failed samples: a reason, NaN metrics, no collision.
    for reason in np.unique(status[~ok]):
        assert len(reason) > 15 and reason.strip() == reason, reason
    assert np.isnan(metrics[~ok]).all() and np.isnan(periods[~ok]).all()
    assert not ds["collision"].values[~ok].any()
    # The impossible ones are refused as such.
    bad = impossible(samples)
    assert all(s.startswith("invalid input: ") for s in status[bad]), set(status[bad])
    assert not any(s.startswith("invalid input: ") for s in status[~bad])

    # Successful samples: finite and consistent; never a silent NaN.
    rows = np.flatnonzero(ok)
    nan_rows = rows[~np.isfinite(metrics[ok]).all(axis=1)]
    assert nan_rows.size == 0, samples.iloc[nan_rows[:3]].to_dict("records")
    assert np.isfinite(periods[ok]).all() and (periods[ok] > 0).all()
    get = {name: ds[name].values[ok] for name in METRICS}
    for name in ("max_clearance", "min_clearance", "final_clearance"):  # plausible, even
        assert (np.abs(get[name]) < CLEARANCE_BOUND).all(), name  # beyond §7
    tol = 1e-9 * (1.0 + np.abs(get["max_clearance"]))
    assert (get["min_clearance"] <= get["final_clearance"] + tol).all()
    assert (get["final_clearance"] <= get["max_clearance"] + tol).all()
    for name in ("time_of_min_clearance", "time_of_max_clearance"):
        assert ((get[name] >= 0) & (get[name] <= DURATION + 1e-9)).all(), name
    assert (get["discharge_time"] > 0).all()
    assert (get["max_piston_displacement"] >= 0).all() and (get["max_lmrp_velocity"] >= 0).all()
    np.testing.assert_array_equal(ds["collision"].values[ok], get["min_clearance"] < margin)

    # Most of what lies in or at the edges of §7 is solvable (the fuzz is not all failures).
    assert ok.sum() > 0.2 * len(samples)


def test_a_sample_does_not_depend_on_its_batch():
    """Rows of a fuzz batch solved in a batch of their own give the same bits."""
    samples = _batch(3)
    dat, drag, mud, fs, ff = COMBOS[3]
    options = dict(
        duration=DURATION,
        dat_model="nonlinear",
        drag=drag,
        mud_friction=mud,
        mud_friction_sign=fs,
        frontal_force_sign=ff,
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        whole = recoil_uq.simulate(samples, **options)
        rows = np.random.default_rng(0).choice(len(samples), 25, replace=False)
        part = recoil_uq.simulate(samples.iloc[rows].reset_index(drop=True), **options)
    assert (whole["status"].values[rows] != "ok").any() and (part["status"] == "ok").any()
    for name in part.data_vars:
        mine, theirs = part[name].values, whole[name].values[rows]
        if mine.dtype.kind == "U":  # the width of a string array is its longest entry
            assert mine.tolist() == theirs.tolist(), name
        else:
            assert mine.tobytes() == theirs.tobytes(), name


def test_no_runtime_warning_escapes_for_a_stroked_out_sample():
    """Found by this fuzz: a NaN stiffness ratio of a stroked-out sample was cast to int
    (numpy RuntimeWarning, an exception under python -W error). The stroke-out is now an
    outcome (model-spec-engineering E4.4): solved, flagged, no warning."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ds = recoil_uq.simulate(
            {
                "phase_deg": [254.4387136106123],
                "heave_amplitude": [9.719725501536924],
                "dat_stiffness_factor": [17.594315195747342],
            },
            duration=5.0,
            time_step=0.05,
            dat_model="nonlinear",
        )
    assert ds["status"].values[0] == "ok" and ds["stroke_out"].values[0]


_ANNULUS = (0.5334 - PIPE) / 2.0  # base riser: the wall that leaves no annulus


@pytest.mark.parametrize(
    "gap",
    [np.nextafter(_ANNULUS, -np.inf), _ANNULUS - 1e-9, _ANNULUS - 1e-4],
    ids=["1ulp", "1nm", "0.1mm"],
)
@pytest.mark.parametrize("drag", [True, False], ids=["drag", "nodrag"])
def test_a_nearly_closed_annulus_is_flagged(gap, drag):
    """Found by this fuzz: a bore barely wider than the drill pipe (only beyond §7) came back
    "ok" with max_clearance -inf (drag) or 1e4..1e50 m (no drag), discharge in 1e-24 s."""
    ds = recoil_uq.simulate({"riser_wall_thickness": [gap]}, duration=DURATION, drag=drag)
    status = str(ds["status"].values[0])
    if status == "ok":  # then its numbers must be finite and plausible
        assert np.isfinite(ds["max_clearance"].values[0])
        assert abs(float(ds["max_clearance"].values[0])) < CLEARANCE_BOUND
        assert float(ds["discharge_time"].values[0]) > 1e-3
    else:
        assert len(status) > 15
