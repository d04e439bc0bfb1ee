"""Acceptance checks of a disconnect (model-spec-engineering E8): limits, margins, pass flags.

Pure functions of per-sample arrays. A check passes when its signed margin is >= 0. The checks
are the records of a table (:data:`~recoil_uq.model.metrics.ACCEPTANCE_CHECKS`).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from recoil_uq.model.metrics import ACCEPTANCE_CHECKS, AcceptanceCheck

__all__ = ["acceptance"]


def acceptance(
    values: Mapping[str, np.ndarray],
    limits: Mapping[str, np.ndarray],
    checks: Mapping[str, AcceptanceCheck] = ACCEPTANCE_CHECKS,
    signs: Mapping[str, np.ndarray] | None = None,
    applicable: Mapping[str, np.ndarray] | None = None,
) -> dict:
    r"""Limits, signed margins and pass flags of the acceptance checks of a disconnect (E8).

    Parameters
    ----------
    values : Mapping[str, numpy.ndarray]
        The value output of every check, keyed by its output name (``value`` of its record;
        for the checks of E8: ``min_clearance`` [m],
        ``highest_piston_displacement`` and ``lowest_piston_displacement`` [m],
        ``max_tensioner_force`` and ``min_tensioner_force`` [N], ``min_effective_tension``
        and ``connected_effective_tension`` [N], ``max_lmrp_up_velocity`` (upward) [m/s]),
        arrays over samples. A NaN value fails its check.
    limits : Mapping[str, array_like]
        Each check name to its limit, scalar or per sample, in the unit of its value.
    checks : Mapping[str, AcceptanceCheck], default ACCEPTANCE_CHECKS
        The table of checks, by name, in the order of ``failed_checks`` (the rig's:
        :data:`~recoil_uq.model.metrics.RIG_CHECKS`).
    signs : Mapping[str, numpy.ndarray], optional
        Per-sample margin signs (+1 lower bound, −1 upper bound) of the checks whose record
        has ``margin_sign`` 0 (a window of two bounds: ``limits`` holds the bound that
        governs).
    applicable : Mapping[str, numpy.ndarray], optional
        Per check, the samples it applies to; elsewhere it passes with NaN limit and margin
        (the rig's ``settled_lock`` for an end state other than the lock, R4.3).

    Returns
    -------
    dict
        For every check ``k``: ``limit_<k>`` (float array, the value's unit), ``margin_<k>``
        (the value's unit, ≥ 0 passes) and ``pass_<k>`` (bool); ``safe`` (bool: all pass) and
        ``failed_checks`` (object array of the failed check names joined by ``","`` in the
        order of ``checks``, ``""`` when safe).

    Notes
    -----
    .. math::

       \text{margin}_k = s_k\,(\text{value}_k - \text{limit}_k), \qquad
       \text{pass}_k = \text{margin}_k \ge 0

    with :math:`s_k = +1` for a lower bound and :math:`-1` for an upper bound (the record's
    ``margin_sign``). Each record names the option that sets its limit and, in ``meaning``,
    the source of the check (E8, API RP 16Q [2]_, ABS); the defaults of the limits are the
    options' (:data:`~recoil_uq.model.options.OPTION_RULES`).

    References
    ----------
    .. [1] recoil_uq model-spec-engineering (/work/shared/model-spec-engineering.md), E8.
    .. [2] API RP 16Q, "Design, selection, operation and maintenance of marine drilling riser
       systems" (quoted from memory, see docs/engineering.md).

    Examples
    --------
    The default force-balance row of E10.3 against the default limits:

    >>> import numpy as np
    >>> values = {"min_clearance": 1.3318, "highest_piston_displacement": 13.849,
    ...           "lowest_piston_displacement": -0.494, "max_tensioner_force": 16.1287e6,
    ...           "min_tensioner_force": 5.6967e6, "min_effective_tension": 0.4929e6,
    ...           "connected_effective_tension": 5.4224e6, "max_lmrp_up_velocity": 8.628}
    >>> limits = {"clearance": 1.0, "stroke_up": 8.0, "stroke_down": -8.0,
    ...           "max_tension": 17.521777e6, "min_tension": 0.0, "effective_tension": 0.0,
    ...           "connected_tension": 0.0, "lmrp_velocity": 5.0}
    >>> out = acceptance({k: np.array([v]) for k, v in values.items()}, limits)
    >>> out["failed_checks"].tolist(), round(float(out["margin_stroke_up"][0]), 4)
    (['stroke_up,lmrp_velocity'], -5.849)
    """
    out: dict[str, np.ndarray] = {}
    first = np.asarray(values[next(iter(checks.values())).value])
    failed = np.full(first.shape, "", dtype=object)
    safe = np.ones(first.shape, dtype=bool)
    for check, record in checks.items():
        value = np.asarray(values[record.value], dtype=float)
        limit = np.broadcast_to(np.asarray(limits[check], dtype=float), value.shape)
        sign = record.margin_sign if record.margin_sign else np.asarray(signs[check])
        margin = sign * (value - limit)
        passed = margin >= 0.0  # NaN compares False: a failed value fails
        if applicable is not None and check in applicable:
            where = np.asarray(applicable[check], dtype=bool)
            limit = np.where(where, limit, np.nan)
            margin = np.where(where, margin, np.nan)
            passed = passed | ~where
        out[f"limit_{check}"] = np.array(limit, dtype=float)
        out[f"margin_{check}"] = margin
        out[f"pass_{check}"] = passed
        safe &= passed
        failed = np.where(passed, failed, np.where(failed == "", check, failed + "," + check))
    out["safe"] = safe
    out["failed_checks"] = failed.astype(object)
    return out
