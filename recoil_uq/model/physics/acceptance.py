"""Acceptance checks of a disconnect (model-spec-engineering E8): limits, margins, pass flags.

Pure functions of per-sample arrays. A check passes when its signed margin is >= 0.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from recoil_uq.model.metrics import CHECKS

__all__ = ["MARGIN_SIGN", "acceptance"]

#: +1: margin = value − limit (a lower bound), −1: margin = limit − value (an upper bound).
MARGIN_SIGN = {"clearance": 1.0, "stroke_up": -1.0, "stroke_down": 1.0, "max_tension": -1.0,
               "min_tension": 1.0, "effective_tension": 1.0, "connected_tension": 1.0,
               "lmrp_velocity": -1.0}


def acceptance(values: Mapping[str, np.ndarray], limits: Mapping[str, np.ndarray]) -> dict:
    """``limit_<k>``, ``margin_<k>``, ``pass_<k>`` of every check, ``safe`` and ``failed_checks``.

    ``values`` maps the value outputs of :data:`~recoil_uq.model.metrics.CHECKS` to arrays,
    ``limits`` each check name to its limit (scalar or array). A NaN value fails its check.
    """
    out: dict[str, np.ndarray] = {}
    first = np.asarray(values[CHECKS["clearance"]])
    failed = np.full(first.shape, "", dtype=object)
    safe = np.ones(first.shape, dtype=bool)
    for check, value_name in CHECKS.items():
        value = np.asarray(values[value_name], dtype=float)
        limit = np.broadcast_to(np.asarray(limits[check], dtype=float), value.shape)
        margin = MARGIN_SIGN[check] * (value - limit)
        passed = margin >= 0.0                       # NaN compares False: a failed value fails
        out[f"limit_{check}"] = np.array(limit, dtype=float)
        out[f"margin_{check}"] = margin
        out[f"pass_{check}"] = passed
        safe &= passed
        failed = np.where(passed, failed, np.where(failed == "", check, failed + "," + check))
    out["safe"] = safe
    out["failed_checks"] = failed.astype(object)
    return out
