"""Tiny evaluate functions for tests of the runner, the store and the pipeline.

Module-level (importable by name) so that joblib's loky workers can unpickle them.
"""

from __future__ import annotations

import math
import os
import time
import uuid
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

#: Analytic first-order and total Sobol' indices of Ishigami (a = 7, b = 0.1), as SALib's
#: ``SALib.test_functions.Ishigami`` docstring states them.
ISHIGAMI_S1 = (0.3139, 0.4424, 0.0)
ISHIGAMI_ST = (0.5576, 0.4424, 0.2437)


def ishigami(
    chunk: pd.DataFrame,
    *,
    a: float = 7.0,
    b: float = 0.1,
    flag_above: float = 10.0,
    marker_dir: str = "",
    delay: float = 0.0,
) -> xr.Dataset:
    """Ishigami function of columns x1, x2, x3, as a Dataset along ``sample``.

    Also returns a boolean and a string variable (like ``collision`` and ``status``, which is
    "high" where y > ``flag_above``, else "ok") and a two-dimensional one (like
    ``natural_period``). With ``marker_dir`` each call leaves one
    empty file there named after the chunk's first x1 value (to count evaluations); ``delay``
    sleeps that long per call (to interrupt a run).
    """
    x1, x2, x3 = (chunk[name].to_numpy(dtype=float) for name in ("x1", "x2", "x3"))
    y = np.sin(x1) + a * np.sin(x2) ** 2 + b * x3**4 * np.sin(x1)
    if marker_dir:
        Path(marker_dir, f"{x1[0]!r}.{os.getpid()}.{uuid.uuid4().hex}").touch()
    if delay:
        time.sleep(delay)
    status = np.where(y > flag_above, "high", "ok").astype(object)
    return xr.Dataset(
        {
            "y": ("sample", y, {"units": "1", "long_name": "Ishigami function"}),
            "above_zero": ("sample", y > 0.0, {"long_name": "y > 0"}),
            "status": ("sample", status, {"long_name": "status"}),
            "harmonics": (
                ("sample", "mode"),
                np.stack([y, 2.0 * y], axis=1),
                {"units": "1", "long_name": "y and 2 y"},
            ),
        },
        coords={"mode": ("mode", [1, 2], {"long_name": "mode number"})},
        attrs={"model": "ishigami"},
    )


def ishigami_samples(n: int, seed: int = 0) -> pd.DataFrame:
    """``n`` uniform random rows on [-pi, pi]^3."""
    rng = np.random.default_rng(seed)
    return pd.DataFrame(rng.uniform(-math.pi, math.pi, size=(n, 3)), columns=["x1", "x2", "x3"])


def count_markers(marker_dir: str | os.PathLike[str]) -> int:
    return sum(1 for _ in Path(marker_dir).iterdir())


def wrong_length(chunk: pd.DataFrame) -> xr.Dataset:
    """A broken model: one sample too few."""
    return xr.Dataset({"y": ("sample", np.zeros(len(chunk) - 1))})


def fake_simulate(
    samples: pd.DataFrame, *, marker_dir: str = "", delay: float = 0.0, **options
) -> xr.Dataset:
    """A cheap stand-in for ``recoil_uq.simulate`` with the same variables and dimensions
    (for tests of the pipeline that must not pay for the solver).

    The metrics are smooth closed-form functions of the seven factors; ``options`` (the
    study's solver options) are accepted and ignored. With ``marker_dir`` each call leaves
    one empty file there, ``<chunk id>.<pid>.<uuid>``, where the chunk id (the first 16 hex
    digits of the SHA-1 of the chunk's values, :func:`chunk_id`) tells which chunk was
    evaluated; ``delay`` sleeps that long per call.
    """
    from recoil_uq.model.factors import FACTORS, resolve_samples

    _mark(samples, marker_dir, delay)
    f = resolve_samples(samples)
    phase = np.deg2rad(f["phase_deg"])
    reach = f["heave_amplitude"] * (1.0 + 0.5 * np.sin(phase)) / f["dat_stiffness_factor"]
    stretch = 1e-3 * f["water_depth"] * f["riser_outer_diameter"] / f["riser_wall_thickness"]
    metrics = {
        "max_clearance": stretch + reach,
        "time_of_max_clearance": 1.0 + np.cos(phase) ** 2,
        "min_clearance": stretch - reach,
        "time_of_min_clearance": 2.0 + np.sin(phase) ** 2,
        "final_clearance": stretch,
        "static_elongation": stretch,
        "discharge_time": 1e-2 * f["water_depth"],
        "max_piston_displacement": reach,
        "max_lmrp_velocity": reach * f["heave_frequency"],
    }
    n = len(phase)
    data = {
        name: ("sample", value, {"units": "m", "long_name": name})
        for name, value in metrics.items()
    }
    data["natural_period"] = (
        ("sample", "mode"),
        np.outer(stretch, [3.0, 2.0, 1.0]),
        {"units": "s"},
    )
    data["collision"] = ("sample", metrics["min_clearance"] < 0.0, {"units": "1"})
    data["status"] = ("sample", np.full(n, "ok", dtype=object), {})
    coords = {"sample": np.arange(n), "mode": [1, 2, 3]}
    coords.update({name: ("sample", f[name], {"units": FACTORS[name].unit}) for name in f})
    return xr.Dataset(data, coords=coords, attrs={"model": "fake_simulate"})


def _mark(samples: pd.DataFrame, marker_dir: str, delay: float) -> None:
    """Leave the marker file of one evaluation and sleep (see :func:`fake_simulate`)."""
    if marker_dir:
        Path(marker_dir, f"{chunk_id(samples)}.{os.getpid()}.{uuid.uuid4().hex}").touch()
    if delay:
        time.sleep(delay)


def fake_sea_state_simulate(
    samples: pd.DataFrame, *, marker_dir: str = "", delay: float = 0.0, **options
) -> xr.Dataset:
    """A cheap stand-in for ``recoil_uq.simulate(..., heave="irregular")``: min clearance
    ``1 − Hs·(0.2 + r)`` with r in [0, 1) a hash of the wave seed, so that P(collision)
    grows with Hs; markers and delay as :func:`fake_simulate`."""
    from recoil_uq.model.factors import FACTORS, resolve_samples

    _mark(samples, marker_dir, delay)
    f = resolve_samples(samples, heave="irregular")
    r = np.modf(np.abs(np.sin(f["wave_seed"] * 12.9898 + f["disconnect_time"])) * 43758.5453)[0]
    minimum = 1.0 - f["significant_wave_height"] * (0.2 + r) * (12.0 / f["peak_period"])
    data = {
        "min_clearance": ("sample", minimum, {"units": "m"}),
        "max_clearance": ("sample", 2.0 + f["significant_wave_height"] * r, {"units": "m"}),
        "collision": ("sample", minimum < 0.0, {"units": "1"}),
        "status": ("sample", np.full(minimum.size, "ok", dtype=object), {}),
    }
    coords = {"sample": np.arange(minimum.size)}
    coords.update({name: ("sample", f[name], {"units": FACTORS[name].unit}) for name in f})
    return xr.Dataset(data, coords=coords, attrs={"model": "fake_sea_state_simulate"})


def chunk_id(samples: pd.DataFrame) -> str:
    """Identifies a chunk of a design by its values (see :func:`fake_simulate`)."""
    import hashlib

    values = np.ascontiguousarray(samples.to_numpy(dtype=float))
    return hashlib.sha1(values.tobytes()).hexdigest()[:16]


def markers_per_chunk(marker_dir: str | os.PathLike[str]) -> dict[str, int]:
    """Evaluations per chunk id left by :func:`fake_simulate` in ``marker_dir``."""
    counts: dict[str, int] = {}
    for path in Path(marker_dir).iterdir():
        key = path.name.split(".", 1)[0]
        counts[key] = counts.get(key, 0) + 1
    return counts


#: Limits of the acceptance checks of :func:`fake_checks` (in the unit of each margin).
FAKE_CHECK_LIMITS = {
    "clearance": 1.0,
    "stroke_up": 8.0,
    "max_tension": 17.5e6,
    "min_tension": 0.0,
    "lmrp_velocity": 5.0,
}
FAKE_CHECK_UNITS = {
    "clearance": "m",
    "stroke_up": "m",
    "max_tension": "N",
    "min_tension": "N",
    "lmrp_velocity": "m/s",
}


def fake_check_margins(t, d, depth, amplitude, phase_deg) -> dict[str, np.ndarray]:
    """Margins of the synthetic acceptance checks of :func:`fake_checks`, closed form.

    ``t`` tension ratio, ``d`` orifice diameter [m], ``depth`` [m], ``amplitude`` [m],
    ``phase_deg`` [deg]. Over a phase grid holding 90° and 180° the worst margins are
    clearance 10 (t - 1) + 0.5 - A, stroke_up 8 - 20 (t - 1) - 40 d - A,
    max_tension 17.5e6 - 13.5e6 t 1.01, min_tension 5e6 - 2e6 (t - 1) - 1e5 A,
    lmrp_velocity 3 - 30 d - depth / 3000 (phase-free).
    """
    phase = np.deg2rad(phase_deg)
    return {
        "clearance": 10.0 * (t - 1.0) + 0.5 - 0.5 * amplitude * (1.0 - np.cos(phase)),
        "stroke_up": 8.0 - (20.0 * (t - 1.0) + 40.0 * d + 0.5 * amplitude * (1.0 + np.sin(phase))),
        "max_tension": 17.5e6 - 13.5e6 * t * (1.0 + 0.01 * np.sin(phase)),
        "min_tension": 5e6 - 2e6 * (t - 1.0) - 1e5 * amplitude * (1.0 + np.sin(phase)) / 2.0,
        "lmrp_velocity": 5.0 - (2.0 + 30.0 * d + depth / 3000.0),
    }


def fake_checks(
    samples: pd.DataFrame, *, marker_dir: str = "", delay: float = 0.0, **options
) -> xr.Dataset:
    """:func:`fake_simulate` plus acceptance checks (``limit_<k>``, ``margin_<k>``,
    ``pass_<k>``, ``safe``, ``failed_checks``) that are known functions of the settings
    ``top_tension_ratio`` and ``ars_orifice_diameter`` (:func:`fake_check_margins`): a
    stand-in for the force-balance model in tests of the settings study."""
    ds = fake_simulate(samples, marker_dir=marker_dir, delay=delay, **options)
    n = len(samples)
    margins = fake_check_margins(
        samples["top_tension_ratio"].to_numpy(dtype=float),
        samples["ars_orifice_diameter"].to_numpy(dtype=float),
        ds["water_depth"].values,
        ds["heave_amplitude"].values,
        ds["phase_deg"].values,
    )
    passes = {k: m >= 0.0 for k, m in margins.items()}
    for k, m in margins.items():
        unit = FAKE_CHECK_UNITS[k]
        ds[f"limit_{k}"] = ("sample", np.full(n, FAKE_CHECK_LIMITS[k]), {"units": unit})
        ds[f"margin_{k}"] = ("sample", m, {"units": unit, "long_name": f"{k} margin"})
        ds[f"pass_{k}"] = ("sample", passes[k], {"units": "1"})
    ds["safe"] = ("sample", np.all(list(passes.values()), axis=0), {"units": "1"})
    ds["failed_checks"] = (
        "sample",
        np.array(
            [",".join(k for k in margins if not passes[k][i]) for i in range(n)], dtype=object
        ),
        {},
    )
    return ds


def ishigami_simulate(
    samples: pd.DataFrame,
    *,
    ranges: dict[str, tuple[float, float]],
    marker_dir: str = "",
    delay: float = 0.0,
    **options,
) -> xr.Dataset:
    """Ishigami (a = 7, b = 0.1) as a stand-in for ``recoil_uq.simulate`` in a study.

    ``ranges`` maps three factor names, in the order x1, x2, x3, to the ``(low, high)`` range
    the study varies them over; each is mapped affinely onto [-pi, pi], which leaves the
    Sobol' indices those of Ishigami (:data:`ISHIGAMI_S1`, :data:`ISHIGAMI_ST`). The function
    is returned as ``max_clearance`` [m] (a metric a study may analyse), ``status`` is "ok".
    ``marker_dir`` and ``delay`` as for :func:`fake_simulate` (markers named by chunk id).
    """
    if marker_dir:
        Path(marker_dir, f"{chunk_id(samples)}.{os.getpid()}.{uuid.uuid4().hex}").touch()
    if delay:
        time.sleep(delay)
    x = [
        -math.pi + 2.0 * math.pi * (samples[name].to_numpy(dtype=float) - low) / (high - low)
        for name, (low, high) in ranges.items()
    ]
    y = np.sin(x[0]) + 7.0 * np.sin(x[1]) ** 2 + 0.1 * x[2] ** 4 * np.sin(x[0])
    n = len(y)
    return xr.Dataset(
        {
            "max_clearance": ("sample", y, {"units": "m", "long_name": "Ishigami"}),
            "status": ("sample", np.full(n, "ok", dtype=object), {}),
        },
        coords={"sample": np.arange(n)},
        attrs={"model": "ishigami_simulate"},
    )
