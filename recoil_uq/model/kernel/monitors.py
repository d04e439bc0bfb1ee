"""The kernel's monitors: extremes over their windows, stroke-limit arrivals, first fall and
re-contact, located on each accepted step's Hermite cubics; values inside a step from the
step's dense output.
"""

from __future__ import annotations

import math

from numba import njit

import recoil_uq.model.kernel.layout as L
from recoil_uq.model.kernel.hermite import (
    crossing_of,
    first_crossing,
    hermite_extreme,
    hermite_value,
)
from recoil_uq.model.kernel.physics import (
    N_OB,
    OB_C,
    OB_DEMAND,
    OB_DX0,
    OB_FORCE,
    OB_T1,
    OB_T2,
    OB_TL,
    OB_UNIT,
    OB_V1,
    OB_V3,
    OB_X0,
    OB_XP,
    OPTIONS,
    heave_state,
    observe,
    rhs,
)
from recoil_uq.model.kernel.rk import dense, dense_coefficients

# Windows of the monitors (model-spec §6, E8, rig R4.1, R4.3)
W_FULL = 0  # [0, duration]: the outputs of E
W_FALL = 1  # [t_fall, duration]: the fall-back minimum of the clearance
W_RESULT = 2  # [0, t_w], t_w = min(T_r, t_arr): the rig's recoil checks
W_RESULT_FALL = 3  # [t_fall, t_w]
W_FORCE = 4  # [t_start, t_w]: the rig's tensioner-force checks, with the pre-release phase
W_DOWN = 5  # [0, min(T_r, t_up)]: the rig's stroke_down value
W_ALL = 6  # [t_start, duration]: E's tensioner-force outputs, with the pre-release phase
N_WINDOWS = 7

#: The monitors: (signal, +1 maximum / −1 minimum, window, output column of the value; the
#: column after it holds its time).
TRACKERS = (
    (OB_C, 1, W_FULL, L.MAX_CLEARANCE),
    (OB_C, -1, W_FALL, L.MIN_CLEARANCE),
    (OB_XP, 1, W_FULL, L.MAX_XP),
    (OB_XP, -1, W_FULL, L.MIN_XP),
    (OB_V3, 1, W_FULL, L.MAX_V3),
    (OB_V3, -1, W_FULL, L.MIN_V3),
    (OB_X0, 1, W_FULL, L.MAX_X0),
    (OB_X0, -1, W_FULL, L.MIN_X0),
    (OB_DX0, 1, W_FULL, L.MAX_DX0),
    (OB_DX0, -1, W_FULL, L.MIN_DX0),
    (OB_FORCE, 1, W_ALL, L.MAX_FORCE),
    (OB_DEMAND, -1, W_ALL, L.MIN_DEMAND),
    (OB_T1, -1, W_FULL, L.MIN_T1),
    (OB_T2, -1, W_FULL, L.MIN_T2),
    (OB_C, -1, W_RESULT_FALL, L.W_MIN_CLEARANCE),
    (OB_XP, -1, W_DOWN, L.W_MIN_XP),
    (OB_V3, 1, W_RESULT, L.W_MAX_V3),
    (OB_V1, 1, W_RESULT, L.W_MAX_V1),
    (OB_UNIT, 1, W_FORCE, L.W_MAX_UNIT_FORCE),
    (OB_DEMAND, -1, W_FORCE, L.W_MIN_DEMAND),
    (OB_T1, -1, W_RESULT, L.W_MIN_T1),
    (OB_T2, -1, W_RESULT, L.W_MIN_T2),
    (OB_TL, -1, W_RESULT, L.W_MIN_TL),
)


@njit(**OPTIONS)
def evaluate(t, y, p, ds, heave, mud, discharge, dy, aux, ob):
    """f(t, y), its by-products and the observed signals at a point."""
    x0, dx0, ddx0, jerk = heave_state(t, p, heave)
    rhs(t, y, x0, dx0, ddx0, jerk, p, ds, mud, discharge, dy, aux)
    observe(t, y, dy, aux, p, ds, mud, discharge, p[L.ELONGATION], ob)


@njit(**OPTIONS)
def dense_state(theta, t, h, context):
    """The state at fraction θ of the current step [t, t + h] into the context's ``ytmp``;
    the dense output's extra stages are computed at the first call of a step."""
    (
        r,
        p,
        ds,
        heave,
        mud,
        discharge,
        ytmp,
        dytmp,
        auxtmp,
        obtmp,
        y,
        ynew,
        k,
        ready,
    ) = context
    if ready[0] == 0.0:
        dense_coefficients(t, y, ynew, k, h, p, ds, heave, mud, discharge, ytmp, auxtmp, r)
        ready[0] = 1.0
    dense(r, y, theta, ytmp)
    return ytmp


@njit(**OPTIONS)
def _exact(theta, signal, t, h, context):
    """A signal at fraction θ of the current step [t, t + h], from the dense output."""
    ytmp = dense_state(theta, t, h, context)
    p, ds, heave, mud, discharge = context[1:6]
    dytmp, auxtmp, obtmp = context[7:10]
    evaluate(t + theta * h, ytmp, p, ds, heave, mud, discharge, dytmp, auxtmp, obtmp)
    return obtmp[2 * signal]


# --- monitors --------------------------------------------------------------------------


@njit(**OPTIONS)
def window_bounds(window, o, p, duration):
    """The time interval of a monitor window (NaN start: not open yet)."""
    fall = o[L.TIME_FALL]
    result_end = (
        min(p[L.RECOIL_WINDOW], o[L.TIME_ARRIVAL])
        if not math.isnan(o[L.TIME_ARRIVAL])
        else p[L.RECOIL_WINDOW]
    )
    if window == W_FULL:
        return 0.0, duration
    if window == W_FALL:
        return fall, duration
    if window == W_RESULT:
        return 0.0, result_end
    if window == W_RESULT_FALL:
        return fall, result_end
    if window == W_FORCE:
        return -math.inf, result_end
    if window == W_ALL:
        return -math.inf, duration
    top = o[L.TIME_TOP_ARRIVAL]
    down_end = p[L.RECOIL_WINDOW] if math.isnan(top) else min(p[L.RECOIL_WINDOW], top)
    return 0.0, down_end


@njit(**OPTIONS)
def track(o, p, a, b, t, h, stop, duration, context, work):
    """Update every monitor over the part [t, t + stop·h] of the accepted step [t, t + h].

    An extremum inside the step takes its value from the dense output (:func:`_exact`, with
    ``context``), its time from the cubic. ``work``: scratch of shape (4, N_OB).
    """
    spread = 4.0 / 27.0 * h
    for i in range(N_OB):  # the reach of each signal's cubic over the whole step
        j = 2 * i
        margin = spread * (abs(a[j + 1]) + abs(b[j + 1]))
        work[0, i] = min(a[j], b[j]) - margin
        work[1, i] = max(a[j], b[j]) + margin
    for w in range(N_WINDOWS):  # the part of the step inside each window, as fractions
        start, end = window_bounds(w, o, p, duration)
        work[2, w] = math.nan if math.isnan(start) else (0.0 if start <= t else (start - t) / h)
        work[3, w] = stop if end >= t + stop * h else (end - t) / h
    for tracker in TRACKERS:
        signal, sense, window, column = tracker
        record = o[column]
        if not math.isnan(record) and (
            work[1, signal] <= record if sense > 0 else work[0, signal] >= record
        ):
            continue
        lo, hi = work[2, window], work[3, window]
        if not (lo <= hi and lo <= stop):
            continue
        j = 2 * signal
        value, s = hermite_extreme(a[j], a[j + 1], b[j], b[j + 1], h, lo, hi, sense)
        if not math.isnan(record) and (value <= record if sense > 0 else value >= record):
            continue
        if 0.0 < s < 1.0:
            value = _exact(s, signal, t, h, context)
        if math.isnan(record) or (value > record if sense > 0 else value < record):
            o[column] = value
            o[column + 1] = t + s * h


@njit(**OPTIONS)
def _polish(s, signal, level, t, h, stop, context):
    """Newton steps on the dense output from the Hermite root s of ``signal − level``: the
    crossing to the dense output's accuracy, and the signal's rate there."""
    obtmp = context[9]
    rate = 0.0
    for _ in range(3):
        _exact(s, signal, t, h, context)
        value, rate = obtmp[2 * signal] - level, obtmp[2 * signal + 1]
        if rate == 0.0:
            break
        s = min(max(s - value / (rate * h), 0.0), stop)
    return s, rate


@njit(**OPTIONS)
def arrival(o, p, a, b, t, h, stop, context):
    """The first stroke-limit arrivals (E4.4 on the governing limits, R1.3) in the step,
    located on the Hermite cubic, the speed there from the dense output."""
    j = 2 * OB_XP
    if math.isnan(o[L.TIME_TOP_ARRIVAL]) and p[L.LIMIT_UP] < math.inf:
        s = crossing_of(a, b, j, h, 0.0, stop, -1.0, p[L.LIMIT_UP], True)
        if s >= 0.0:
            s, rate = _polish(s, OB_XP, p[L.LIMIT_UP], t, h, stop, context)
            o[L.TIME_TOP_ARRIVAL] = t + s * h
            if math.isnan(o[L.TIME_ARRIVAL]):
                o[L.TIME_ARRIVAL] = t + s * h
                o[L.ARRIVAL_UP] = 1.0
                o[L.ARRIVAL_SLOPE] = rate
    if math.isnan(o[L.TIME_ARRIVAL]) and p[L.LIMIT_DOWN] > -math.inf:
        s = crossing_of(a, b, j, h, 0.0, stop, 1.0, p[L.LIMIT_DOWN], True)
        if s >= 0.0:
            s, rate = _polish(s, OB_XP, p[L.LIMIT_DOWN], t, h, stop, context)
            o[L.TIME_ARRIVAL] = t + s * h
            o[L.ARRIVAL_UP] = 0.0
            o[L.ARRIVAL_SLOPE] = rate


@njit(**OPTIONS)
def fall_and_recontact(o, a, b, t, h, stop, context):
    """First fall of the LMRP (u̇3 below 0) and re-contact (clearance to 0 after it), E8,
    located on the Hermite cubics, the impact speed from the dense output."""
    c = 2 * OB_C
    lo = 0.0
    if math.isnan(o[L.TIME_FALL]):
        v = 2 * OB_V3
        s = first_crossing(a[v], a[v + 1], b[v], b[v + 1], h, 0.0, stop, False)
        if s < 0.0:
            return
        o[L.TIME_FALL] = t + s * h
        lo = s
        if hermite_value(a[c], a[c + 1], b[c], b[c + 1], h, s) <= 0.0:
            o[L.TIME_RECONTACT] = t + s * h  # falls from at or below the BOP: at once
            o[L.RECONTACT_SLOPE] = 0.0
    if math.isnan(o[L.TIME_RECONTACT]):
        s = first_crossing(a[c], a[c + 1], b[c], b[c + 1], h, lo, stop, True)
        if s >= 0.0:
            o[L.TIME_RECONTACT] = t + s * h
            s, rate = _polish(s, OB_C, 0.0, t, h, stop, context)
            o[L.TIME_RECONTACT] = t + s * h
            o[L.RECONTACT_SLOPE] = rate
