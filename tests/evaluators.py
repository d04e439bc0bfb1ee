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


def ishigami(chunk: pd.DataFrame, *, a: float = 7.0, b: float = 0.1, flag_above: float = 10.0,
             marker_dir: str = "", delay: float = 0.0) -> xr.Dataset:
    """Ishigami function of columns x1, x2, x3, as a Dataset along ``sample``.

    Also returns a boolean and a string variable (like ``collision`` and ``status``, which is
    "high" where y > ``flag_above``, else "ok") and a two-dimensional one (like
    ``natural_period``). With ``marker_dir`` each call leaves one
    empty file there named after the chunk's first x1 value (to count evaluations); ``delay``
    sleeps that long per call (to interrupt a run).
    """
    x1, x2, x3 = (chunk[name].to_numpy(dtype=float) for name in ("x1", "x2", "x3"))
    y = np.sin(x1) + a * np.sin(x2) ** 2 + b * x3 ** 4 * np.sin(x1)
    if marker_dir:
        Path(marker_dir, f"{x1[0]!r}.{os.getpid()}.{uuid.uuid4().hex}").touch()
    if delay:
        time.sleep(delay)
    status = np.where(y > flag_above, "high", "ok").astype(object)
    return xr.Dataset(
        {"y": ("sample", y, {"units": "1", "long_name": "Ishigami function"}),
         "above_zero": ("sample", y > 0.0, {"long_name": "y > 0"}),
         "status": ("sample", status, {"long_name": "status"}),
         "harmonics": (("sample", "mode"), np.stack([y, 2.0 * y], axis=1),
                       {"units": "1", "long_name": "y and 2 y"})},
        coords={"mode": ("mode", [1, 2], {"long_name": "mode number"})},
        attrs={"model": "ishigami"})


def ishigami_samples(n: int, seed: int = 0) -> pd.DataFrame:
    """``n`` uniform random rows on [-pi, pi]^3."""
    rng = np.random.default_rng(seed)
    return pd.DataFrame(rng.uniform(-math.pi, math.pi, size=(n, 3)), columns=["x1", "x2", "x3"])


def count_markers(marker_dir: "str | os.PathLike[str]") -> int:
    return sum(1 for _ in Path(marker_dir).iterdir())


def wrong_length(chunk: pd.DataFrame) -> xr.Dataset:
    """A broken model: one sample too few."""
    return xr.Dataset({"y": ("sample", np.zeros(len(chunk) - 1))})
