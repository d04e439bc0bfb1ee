"""The compiled time integration: per-sample adaptive Runge–Kutta (DOP853) with events.

Each sample is integrated on its own, from its start (0, or the arming instant of a
negative ARS delay, model-spec-rig R3.1) to the duration, with its own step-size control,
its own tensioner mode and its own pending events. The method is the Dormand–Prince
8(5,3) pair DOP853 [1]_ with Hairer's error estimate, PI step control and 7th-order dense
output [2]_ (its three extra stages computed only in the steps that need it):

- **time events** (the release at t = 0 after a clamped pre-phase, the valve schedule's
  corners t_c and t_c + t_r, the end state at max(t_e, 0), the recoil window T_r, the mud
  column's discharge, the end) are step boundaries: a step is shortened to end on the next
  one, so the right-hand side is smooth inside every step;
- **state events** (the ARS trigger, the lock's engagement, its band edges and relocks,
  R3.4) are sign changes of an event function over an accepted step, located on the cubic
  Hermite through its values and rates at the step's ends by bisection, the state there
  taken from the step's dense output, the mode switched and the integration restarted from
  that state;
- **monitors** (extremes and crossings: stroke-limit arrival, first fall, re-contact) are
  located on the same Hermite cubics, each over its window (the whole run, the result window
  [0, t_w] of R4.1, ...); the value of an extremum inside a step is taken from the dense
  output at its location.

Time series are read off the dense output at the output grid, so no result depends on it.

References
----------
.. [1] P. J. Prince, J. R. Dormand, "High order embedded Runge-Kutta formulae", J. Comput.
   Appl. Math. 7 (1981) 67-75, doi:10.1016/0771-050X(81)90010-3
.. [2] E. Hairer, S. P. Nørsett, G. Wanner, "Solving Ordinary Differential Equations I",
   2nd ed., Springer (1993), Sec. II.4-II.6, II.10 (DOP853, step control, dense output).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange
from scipy.integrate._ivp import dop853_coefficients as _dop853

import recoil_uq.model.kernel.layout as L
from recoil_uq.model.kernel.physics import (
    AX_ACTIVE,
    AX_CV,
    AX_DEMAND,
    AX_DX0,
    AX_FRICTION,
    AX_REACTION,
    AX_TOP,
    AX_U1,
    AX_V1,
    AX_X0,
    D_ARMED,
    D_CLOSURE,
    D_FRACTION,
    D_ISO_FORCE,
    D_ISO_LAW,
    D_ISO_PRESSURE,
    D_ISO_VOLUME,
    D_ISO_XP,
    D_LOCK_XP,
    D_MODE,
    D_UNITS,
    N_AX,
    N_D,
    N_OB,
    OB_C,
    OB_DEMAND,
    OB_FORCE,
    OB_RATE,
    OB_REACTION,
    OB_T1,
    OB_T2,
    OB_TL,
    OB_UNIT,
    OB_V1,
    OB_V3,
    OB_X0,
    OB_XP,
    OPTIONS,
    contents_tensions,
    heave_after,
    heave_phases,
    heave_state,
    isolated_law,
    mud_state,
    observe,
    rhs,
    spring_force,
)

#: Largest step the control may take [s].
MAX_STEP = 0.25
#: Smallest step before the sample is reported as unresolved [s].
MIN_STEP = 1.0e-9
#: First trial step [s]; the control grows it from there.
FIRST_STEP = 1.0e-3
#: Accepted steps per sample before it is reported as unresolved.
MAX_STEPS = 2_000_000
#: Step control: safety factor, largest growth, and the exponent 1/(q + 1) of the error, q = 7
#: the order of the embedded estimate [2].
SAFETY = 0.9
MAX_GROWTH = 6.0
ERROR_EXPONENT = 1.0 / 8.0
PI_BETA = 0.04
#: Bound of the step by the anti-recoil valve's rate λ_v = 2·c_v·|ẋp|/m1 in the FREE
#: modes (E11, R10.2): h·λ_v ≤ this (inside the method's stability interval, ≈ 3.3).
VALVE_STEP_LIMIT = 1.0
#: Bisection of a located event or crossing: the step fraction is halved this many times.
BISECTIONS = 48

N_STATE = 8  # u1, u2, u3, u̇1, u̇2, u̇3, the valve energy E, ∫xp dt

# Dormand–Prince 8(5,3) tableau, DOP853 [1], [2]: 12 stages (the 13th is f at the end of
# the step, first-same-as-last) and 3 more for the 7th-order dense output (scipy's table).
RK_A = _dop853.A
RK_B = _dop853.B
RK_C = _dop853.C
RK_E3 = _dop853.E3
RK_E5 = _dop853.E5
RK_D = _dop853.D
N_STAGES = _dop853.N_STAGES  # 12
N_EXTENDED = _dop853.N_STAGES_EXTENDED  # 16
N_DENSE = _dop853.INTERPOLATOR_POWER  # 7

# Windows of the monitors (model-spec §6, E8, rig R4.1, R4.3)
W_FULL = 0  # [0, duration]: the outputs of E
W_FALL = 1  # [t_fall, duration]: the fall-back minimum of the clearance
W_RESULT = 2  # [0, t_w], t_w = min(T_r, t_arr): the rig's recoil checks
W_RESULT_FALL = 3  # [t_fall, t_w]
W_FORCE = 4  # [t_start, t_w]: the rig's tensioner-force checks, with the pre-release phase
W_DOWN = 5  # [0, min(T_r, t_up)]: the rig's stroke_down value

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
    (OB_FORCE, 1, W_FULL, L.MAX_FORCE),
    (OB_DEMAND, -1, W_FULL, L.MIN_DEMAND),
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

# State events that restart the integration (R3.4)
EV_NONE, EV_TRIGGER, EV_ENGAGE, EV_BAND_LOW, EV_BAND_HIGH, EV_RELOCK = range(6)


# --- the Dormand–Prince step --------------------------------------------------------------


@njit(**OPTIONS)
def _error_skipped(mode, i):
    """State components the equations prescribe in a mode (not part of the error norm)."""
    if mode == L.MODE_LOCKED:
        return i == 0 or i == 3
    if mode == L.MODE_CLAMPED:
        return i == 2 or i == 5
    return False


@njit(**OPTIONS)
def _stage_state(y, h, k, s, out):
    """y + h·Σ_j a_sj·k_j over the stages before s."""
    for i in range(N_STATE):
        acc = 0.0
        for j in range(s):
            acc += RK_A[s, j] * k[j, i]
        out[i] = y[i] + h * acc


@njit(**OPTIONS)
def rk_step(t, y, h, p, ds, heave, mud, discharge, tolerance, k, ytmp, ynew, aux):
    """One DOP853 step from (t, y) with k[0] = f(t, y); returns the error norm.

    Fills k[1..12] (k[12] = f(t + h, ynew), first-same-as-last), ``ynew`` and ``aux`` at the
    end. The norm is Hairer's blend of the 5th- and 3rd-order embedded errors [2], each
    component scaled by ``tolerance·(1 + |y|)``, over the six block states (components a
    mode prescribes left out).
    """
    heave_phases(t, p, heave)
    x0 = dx0 = ddx0 = jerk = 0.0
    for s in range(1, N_STAGES):
        _stage_state(y, h, k, s, ytmp)
        x0, dx0, ddx0, jerk = heave_after(t, RK_C[s] * h, p, heave)
        rhs(t + RK_C[s] * h, ytmp, x0, dx0, ddx0, jerk, p, ds, mud, discharge, k[s], aux)
    for i in range(N_STATE):
        acc = 0.0
        for j in range(N_STAGES):
            acc += RK_B[j] * k[j, i]
        ynew[i] = y[i] + h * acc
    rhs(t + h, ynew, x0, dx0, ddx0, jerk, p, ds, mud, discharge, k[N_STAGES], aux)  # c = 1
    mode = ds[D_MODE]
    err5 = 0.0
    err3 = 0.0
    count = 0
    for i in range(6):
        if _error_skipped(mode, i):
            continue
        e5 = 0.0
        e3 = 0.0
        for j in range(N_STAGES + 1):
            e5 += RK_E5[j] * k[j, i]
            e3 += RK_E3[j] * k[j, i]
        scale = tolerance * (1.0 + max(abs(y[i]), abs(ynew[i])))
        err5 += (e5 / scale) ** 2
        err3 += (e3 / scale) ** 2
        count += 1
    if err5 == 0.0 and err3 == 0.0:
        return 0.0
    return abs(h) * err5 / math.sqrt((err5 + 0.01 * err3) * count)


@njit(**OPTIONS)
def dense_coefficients(t, y, ynew, k, h, p, ds, heave, mud, discharge, ytmp, aux, r):
    """The 7th-order continuous extension of the accepted step [2] (3 more stages), for
    :func:`dense`."""
    heave_phases(t, p, heave)
    for s in range(N_STAGES + 1, N_EXTENDED):
        _stage_state(y, h, k, s, ytmp)
        x0, dx0, ddx0, jerk = heave_after(t, RK_C[s] * h, p, heave)
        rhs(t + RK_C[s] * h, ytmp, x0, dx0, ddx0, jerk, p, ds, mud, discharge, k[s], aux)
    for i in range(N_STATE):
        delta = ynew[i] - y[i]
        r[0, i] = delta
        r[1, i] = h * k[0, i] - delta
        r[2, i] = 2.0 * delta - h * (k[N_STAGES, i] + k[0, i])
        for row in range(4):
            acc = 0.0
            for j in range(N_EXTENDED):
                acc += RK_D[row, j] * k[j, i]
            r[3 + row, i] = h * acc


@njit(**OPTIONS)
def dense(r, y, theta, out):
    """State at fraction θ of the accepted step from ``y`` (7th order)."""
    for i in range(N_STATE):
        acc = 0.0
        for q in range(N_DENSE - 1, -1, -1):
            acc += r[q, i]
            acc *= theta if (N_DENSE - 1 - q) % 2 == 0 else 1.0 - theta
        out[i] = y[i] + acc


# --- cubic Hermite of a signal over a step ---------------------------------------------------


@njit(**OPTIONS)
def hermite_value(y0, m0, y1, m1, h, s):
    s2 = s * s
    s3 = s2 * s
    return (
        (2 * s3 - 3 * s2 + 1) * y0
        + (s3 - 2 * s2 + s) * h * m0
        + (-2 * s3 + 3 * s2) * y1
        + (s3 - s2) * h * m1
    )


@njit(**OPTIONS)
def hermite_slope(y0, m0, y1, m1, h, s):
    return (
        (6 * s * s - 6 * s) * (y0 - y1) / h
        + (3 * s * s - 4 * s + 1) * m0
        + (3 * s * s - 2 * s) * m1
    )


@njit(**OPTIONS)
def _critical_points(y0, m0, y1, m1, h, lo, hi):
    """(count, r1, r2): the sorted roots in (lo, hi) of the Hermite cubic's derivative."""
    a = 6.0 * (y0 - y1) + 3.0 * h * (m0 + m1)
    b = 6.0 * (y1 - y0) - h * (4.0 * m0 + 2.0 * m1)
    c = h * m0
    if a == 0.0:
        if b != 0.0:
            r = -c / b
            if lo < r < hi:
                return 1, r, hi
        return 0, hi, hi
    disc = b * b - 4.0 * a * c
    if disc < 0.0:
        return 0, hi, hi
    q = -0.5 * (b + math.copysign(math.sqrt(disc), b))
    r1 = q / a
    r2 = c / q if q != 0.0 else r1
    if r1 > r2:
        r1, r2 = r2, r1
    ok1 = lo < r1 < hi
    ok2 = lo < r2 < hi and r2 != r1
    if ok1 and ok2:
        return 2, r1, r2
    if ok1:
        return 1, r1, hi
    if ok2:
        return 1, r2, hi
    return 0, hi, hi


@njit(**OPTIONS)
def hermite_extreme(y0, m0, y1, m1, h, lo, hi, sense):
    """(value, s) of the largest (sense +1) or smallest (−1) point of the cubic on [lo, hi]."""
    best_s = lo
    best = sense * hermite_value(y0, m0, y1, m1, h, lo)
    v = sense * hermite_value(y0, m0, y1, m1, h, hi)
    if v > best:
        best, best_s = v, hi
    count, r1, r2 = _critical_points(y0, m0, y1, m1, h, lo, hi)
    if count > 0:
        v = sense * hermite_value(y0, m0, y1, m1, h, r1)
        if v > best:
            best, best_s = v, r1
    if count > 1:
        v = sense * hermite_value(y0, m0, y1, m1, h, r2)
        if v > best:
            best, best_s = v, r2
    return sense * best, best_s


@njit(**OPTIONS)
def _below(value, strict):
    return value <= 0.0 if strict else value < 0.0


@njit(**OPTIONS)
def _bisect(y0, m0, y1, m1, h, a, b, strict):
    for _ in range(BISECTIONS):
        mid = 0.5 * (a + b)
        if _below(hermite_value(y0, m0, y1, m1, h, mid), strict):
            b = mid
        else:
            a = mid
    return b


@njit(**OPTIONS)
def first_crossing(y0, m0, y1, m1, h, lo, hi, strict):
    """First s in (lo, hi] where the cubic falls from above 0 to below it (−1: none).

    "Below" is ≤ 0 (strict) or < 0; the cubic must be above 0 at ``lo``. It is cut at its
    critical points; the first piece that ends below holds the crossing, bisected.
    """
    # the cubic stays above min(y0, y1) − (4/27)·h·(|m0| + |m1|): most steps end here
    if min(y0, y1) - 4.0 / 27.0 * h * (abs(m0) + abs(m1)) > 0.0:
        return -1.0
    if _below(hermite_value(y0, m0, y1, m1, h, lo), strict):
        return -1.0
    count, r1, r2 = _critical_points(y0, m0, y1, m1, h, lo, hi)
    left = lo
    if count > 0:
        if _below(hermite_value(y0, m0, y1, m1, h, r1), strict):
            return _bisect(y0, m0, y1, m1, h, left, r1, strict)
        left = r1
    if count > 1:
        if _below(hermite_value(y0, m0, y1, m1, h, r2), strict):
            return _bisect(y0, m0, y1, m1, h, left, r2, strict)
        left = r2
    if _below(hermite_value(y0, m0, y1, m1, h, hi), strict):
        return _bisect(y0, m0, y1, m1, h, left, hi, strict)
    return -1.0


@njit(**OPTIONS)
def _crossing_of(a, b, j, h, lo, hi, sign, level, strict):
    """First s in (lo, hi] where sign·(signal j − level) falls through 0 (−1: none)."""
    return first_crossing(
        sign * (a[j] - level),
        sign * a[j + 1],
        sign * (b[j] - level),
        sign * b[j + 1],
        h,
        lo,
        hi,
        strict,
    )


@njit(**OPTIONS)
def _evaluate(t, y, p, ds, heave, mud, discharge, dy, aux, ob):
    """f(t, y), its by-products and the observed signals at a point."""
    x0, dx0, ddx0, jerk = heave_state(t, p, heave)
    rhs(t, y, x0, dx0, ddx0, jerk, p, ds, mud, discharge, dy, aux)
    observe(t, y, dy, aux, p, ds, mud, discharge, p[L.ELONGATION], ob)


@njit(**OPTIONS)
def _dense_state(theta, t, h, context):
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
    ytmp = _dense_state(theta, t, h, context)
    p, ds, heave, mud, discharge = context[1:6]
    dytmp, auxtmp, obtmp = context[7:10]
    _evaluate(t + theta * h, ytmp, p, ds, heave, mud, discharge, dytmp, auxtmp, obtmp)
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
    top = o[L.TIME_TOP_ARRIVAL]
    down_end = p[L.RECOIL_WINDOW] if math.isnan(top) else min(p[L.RECOIL_WINDOW], top)
    return 0.0, down_end


@njit(**OPTIONS)
def _reach(a, b, j, h):
    """Bounds of the Hermite cubic of signal j over the whole step: (lowest, highest)."""
    spread = 4.0 / 27.0 * h * (abs(a[j + 1]) + abs(b[j + 1]))
    return min(a[j], b[j]) - spread, max(a[j], b[j]) + spread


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
    for w in range(6):  # the part of the step inside each window, as fractions of it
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
        s = _crossing_of(a, b, j, h, 0.0, stop, -1.0, p[L.LIMIT_UP], True)
        if s >= 0.0:
            s, rate = _polish(s, OB_XP, p[L.LIMIT_UP], t, h, stop, context)
            o[L.TIME_TOP_ARRIVAL] = t + s * h
            if math.isnan(o[L.TIME_ARRIVAL]):
                o[L.TIME_ARRIVAL] = t + s * h
                o[L.ARRIVAL_UP] = 1.0
                o[L.ARRIVAL_SLOPE] = rate
    if math.isnan(o[L.TIME_ARRIVAL]) and p[L.LIMIT_DOWN] > -math.inf:
        s = _crossing_of(a, b, j, h, 0.0, stop, 1.0, p[L.LIMIT_DOWN], True)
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


@njit(**OPTIONS)
def state_event(o, p, ds, a, b, t, h, stop):
    """The earliest restarting state event in (0, stop] of the step: (kind, s) (R3.4)."""
    mode = ds[D_MODE]
    best, kind = 2.0, EV_NONE
    if math.isnan(ds[D_CLOSURE]) and p[L.TRIGGER] != L.TRIGGER_EDS and t >= 0.0:
        j = 2 * OB_RATE if p[L.TRIGGER] == L.TRIGGER_VELOCITY else 2 * OB_XP
        s = _crossing_of(a, b, j, h, 0.0, stop, -1.0, p[L.TRIGGER_LEVEL], True)
        if 0.0 <= s < best:
            best, kind = s, EV_TRIGGER
    if ds[D_ARMED] > 0.5 and mode == L.MODE_FREE:
        s = _crossing_of(a, b, 2 * OB_RATE, h, 0.0, stop, 1.0, 0.0, True)
        arrived = o[L.TIME_ARRIVAL]
        if 0.0 <= s < best and (math.isnan(arrived) or t + s * h < arrived):
            best, kind = s, EV_ENGAGE
    elif mode == L.MODE_LOCKED:
        j = 2 * OB_REACTION
        s = _crossing_of(a, b, j, h, 0.0, stop, 1.0, p[L.LOCK_LOW], True)
        if 0.0 <= s < best:
            best, kind = s, EV_BAND_LOW
        s = _crossing_of(a, b, j, h, 0.0, stop, -1.0, p[L.LOCK_HIGH], True)
        if 0.0 <= s < best:
            best, kind = s, EV_BAND_HIGH
    elif mode == L.MODE_SLIP_UP or mode == L.MODE_SLIP_DOWN:
        sign = 1.0 if mode == L.MODE_SLIP_UP else -1.0
        s = _crossing_of(a, b, 2 * OB_RATE, h, 0.0, stop, sign, 0.0, True)
        if 0.0 <= s < best:
            best, kind = s, EV_RELOCK
    return kind, best


# --- switching ----------------------------------------------------------------------------


@njit(**OPTIONS)
def _in_result_window(o, p, t):
    arrived = o[L.TIME_ARRIVAL]
    return t <= p[L.RECOIL_WINDOW] and (math.isnan(arrived) or t <= arrived)


@njit(**OPTIONS)
def _hold(o, p, ds, y, aux, t):
    """(Re)engage the lock at the state (u1, u̇1 = ẋ0): LOCKED, or a slip if outside the band."""
    ds[D_LOCK_XP] = y[0] - aux[AX_X0]
    y[3] = aux[AX_DX0]  # engagement at ẋp = 0 exactly: u̇1 = ẋ0 (R3.4)
    if math.isnan(o[L.TIME_LOCK]):
        o[L.TIME_LOCK] = t
        o[L.XP_LOCK] = ds[D_LOCK_XP]
    if _in_result_window(o, p, t):
        o[L.XP_LOCK_LAST] = ds[D_LOCK_XP]
    reaction = aux[AX_REACTION]
    if reaction < p[L.LOCK_LOW]:
        ds[D_MODE] = L.MODE_SLIP_UP
    elif reaction > p[L.LOCK_HIGH]:
        ds[D_MODE] = L.MODE_SLIP_DOWN
    else:
        ds[D_MODE] = L.MODE_LOCKED
        return
    if _in_result_window(o, p, t):
        o[L.LOCK_SLIPS] += 1.0


@njit(**OPTIONS)
def switch(kind, o, p, ds, y, aux, t):
    """Apply a located state event at its instant (R3.4; aux: the state before the switch)."""
    if kind == EV_TRIGGER:
        o[L.TIME_TRIGGER] = t
        ds[D_CLOSURE] = t + p[L.VALVE_DELAY]
        o[L.TIME_CLOSURE] = ds[D_CLOSURE]
    elif kind == EV_ENGAGE or kind == EV_RELOCK:
        if kind == EV_ENGAGE and y[0] - aux[AX_X0] < o[L.XP_RELEASE]:
            return  # the ring has not lifted: no lock here (R3.4)
        _hold(o, p, ds, y, aux, t)
    elif kind == EV_BAND_LOW or kind == EV_BAND_HIGH:
        ds[D_MODE] = L.MODE_SLIP_UP if kind == EV_BAND_LOW else L.MODE_SLIP_DOWN
        if _in_result_window(o, p, t):
            o[L.LOCK_SLIPS] += 1.0


@njit(**OPTIONS)
def time_events(o, p, ds, y, aux, t, duration):
    """Apply the time events at the instant t, in the order of R3.4; True if the equations
    changed (the integrator restarts)."""
    changed = False
    if t == 0.0:  # the release: ... E5 / R3.1 outputs at 0⁻, then units lost
        o[L.CONNECTED_FORCE] = aux[AX_TOP]
        o[L.XP_RELEASE] = y[0] - aux[AX_X0]
        o[L.RELEASE_TENSION] = p[L.KR] * (y[1] - y[2])
        ds[D_FRACTION] = p[L.ACTIVE_FRACTION]
        ds[D_UNITS] = p[L.ACTIVE_UNITS]
        if ds[D_MODE] == L.MODE_CLAMPED:
            ds[D_MODE] = L.MODE_FREE
        changed = True
        xp = y[0] - aux[AX_X0]  # already at or beyond a stroke limit: arrival at 0 (E4.4)
        if xp >= p[L.LIMIT_UP] or xp <= p[L.LIMIT_DOWN]:
            up = xp >= p[L.LIMIT_UP]
            o[L.TIME_ARRIVAL] = 0.0
            o[L.ARRIVAL_UP] = 1.0 if up else 0.0
            o[L.ARRIVAL_SLOPE] = aux[AX_V1] - aux[AX_DX0]
            if up:
                o[L.TIME_TOP_ARRIVAL] = 0.0
        if (
            p[L.TRIGGER] == L.TRIGGER_STROKE
            and math.isnan(ds[D_CLOSURE])
            and (y[0] - aux[AX_X0] >= p[L.TRIGGER_LEVEL])
        ):
            switch(EV_TRIGGER, o, p, ds, y, aux, 0.0)
    end = _end_state_time(p, ds)
    if (
        t == end
        and p[L.END_STATE] != L.END_NONE
        and math.isnan(o[L.TIME_ISOLATION])
        and (ds[D_ARMED] < 0.5)
    ):
        if p[L.END_STATE] == L.END_ISOLATE:
            _isolate(o, p, ds, y, aux, t)
            changed = True
        else:
            ds[D_ARMED] = 1.0
    if t == p[L.RECOIL_WINDOW]:
        o[L.MODE_AT_WINDOW] = ds[D_MODE]
        if math.isnan(o[L.W_END_CLEARANCE]):  # no arrival before T_r: c(T_r)
            o[L.W_END_CLEARANCE] = y[2] + p[L.ELONGATION]
            o[L.W_ENERGY] = y[6]
    return changed


@njit(**OPTIONS)
def _end_state_time(p, ds):
    """max(t_e, 0), t_e = t_c + t_r + ars_end_delay (R3.3); NaN while t_c is unknown."""
    return (
        max(ds[D_CLOSURE] + p[L.VALVE_RAMP] + p[L.END_DELAY], 0.0)
        if not math.isnan(ds[D_CLOSURE])
        else math.nan
    )


@njit(**OPTIONS)
def _isolate(o, p, ds, y, aux, t):
    """APV isolation at the state (R3.3): the accumulator's gas law from here on."""
    xi = y[0] - aux[AX_X0]
    clamped = min(max(xi, p[L.STROKE_LOW]), p[L.STROKE_HIGH])
    n = p[L.EXPONENT]
    ds[D_ISO_XP] = xi
    ds[D_ISO_FORCE] = spring_force(xi, p)[0]
    ds[D_ISO_PRESSURE] = (
        p[L.GAS_PRESSURE] * (p[L.ROD_VOLUME] / (p[L.ROD_VOLUME] + p[L.ROD_AREA] * clamped)) ** n
    )
    ds[D_ISO_VOLUME] = p[L.ACC_VOLUME] + p[L.ROD_AREA] * clamped
    ds[D_ISO_LAW] = 0.0
    ds[D_ISO_LAW] = isolated_law(xi, p, ds)[0]
    ds[D_MODE] = L.MODE_ISOLATED
    o[L.TIME_ISOLATION] = t
    o[L.XP_ISOLATION] = xi


@njit(**OPTIONS)
def next_time_event(p, ds, t, duration, discharge_time):
    """The next time event after t (R10.2): release, schedule corners, end state, T_r,
    discharge, end."""
    nxt = duration
    if t < 0.0:
        nxt = 0.0
    start = ds[D_CLOSURE]
    if not math.isnan(start) and p[L.VALVE] > 0.0:
        for corner in (start, start + p[L.VALVE_RAMP]):
            if t < corner < nxt:
                nxt = corner
    end = _end_state_time(p, ds)
    if p[L.END_STATE] != L.END_NONE and t < end < nxt:
        nxt = end
    window = p[L.RECOIL_WINDOW]
    if t < window < nxt:
        nxt = window
    if t < discharge_time < nxt:
        nxt = discharge_time
    return nxt


# --- one sample ---------------------------------------------------------------------------


@njit(**OPTIONS)
def _record(series, index, t, y, aux, p, ds, mud, discharge):
    """The time series at one output point."""
    column = int(p[L.MUD_ROW])
    series[L.S_CLEARANCE, index] = y[2] + p[L.ELONGATION]
    series[L.S_XP, index] = aux[AX_U1] - aux[AX_X0]
    length, velocity = mud_state(mud, column, discharge[column], t)
    series[L.S_MUD_LENGTH, index] = length
    series[L.S_MUD_VELOCITY, index] = velocity
    series[L.S_WALL_FRICTION, index] = aux[AX_FRICTION]
    series[L.S_U1, index] = aux[AX_U1]
    series[L.S_U2, index] = y[1]
    series[L.S_U3, index] = y[2]
    series[L.S_V1, index] = aux[AX_V1]
    series[L.S_V2, index] = y[4]
    series[L.S_V3, index] = y[5]
    series[L.S_HEAVE, index] = aux[AX_X0]
    series[L.S_FORCE, index] = aux[AX_TOP]
    t1, t2 = contents_tensions(t, y, aux, p, mud, discharge)
    series[L.S_T1, index] = t1
    series[L.S_T2, index] = t2
    mode = ds[D_MODE]
    series[L.S_MODE, index] = L.MODE_FREE if mode == L.MODE_CLAMPED else mode
    series[L.S_VALVE, index] = aux[AX_CV]


@njit(**OPTIONS)
def _start(o, p, ds):
    for i in range(L.N_O):
        o[i] = math.nan
    o[L.LOCK_SLIPS] = 0.0
    o[L.STATUS] = L.STATUS_OK
    for i in range(N_D):
        ds[i] = 0.0
    start = p[L.T_START]
    ds[D_MODE] = L.MODE_CLAMPED if start < 0.0 else L.MODE_FREE
    ds[D_FRACTION] = 1.0
    ds[D_UNITS] = p[L.UNITS]
    ds[D_CLOSURE] = p[L.VALVE_DELAY] if p[L.TRIGGER] == L.TRIGGER_EDS else math.nan
    if p[L.VALVE] > 0.0 and p[L.TRIGGER] == L.TRIGGER_EDS:
        o[L.TIME_CLOSURE] = ds[D_CLOSURE]


@njit(**OPTIONS)
def integrate_sample(
    p, o, series, output_step, keep_series, duration, tolerance, forcing, mud, discharge
):
    """Integrate one sample from its start to ``duration``; results into ``o``, ``series``.

    ``forcing`` = (the irregular heave table, its start time, the heave components (row, k,
    [amplitude, frequency, phase])): the heave of row ``p[HEAVE_ROW]`` of one of them.
    """
    table, start, components = forcing
    heave = (table, start, components, np.empty((2, components.shape[1])))
    y = np.empty(N_STATE)
    ynew = np.empty(N_STATE)
    ytmp = np.empty(N_STATE)
    dytmp = np.empty(N_STATE)
    k = np.empty((N_EXTENDED, N_STATE))
    r = np.empty((N_DENSE, N_STATE))
    ready = np.zeros(1)
    aux = np.empty(N_AX)
    aux_new = np.empty(N_AX)
    auxtmp = np.empty(N_AX)
    ob = np.empty(2 * N_OB)
    ob_new = np.empty(2 * N_OB)
    obtmp = np.empty(2 * N_OB)
    ds = np.empty(N_D)
    work = np.empty((4, N_OB))
    context = (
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
    )
    _start(o, p, ds)
    for i in range(6):
        y[i] = p[L.U1 + i]
    y[6] = 0.0
    y[7] = 0.0
    t = min(p[L.T_START], 0.0)
    column = int(p[L.MUD_ROW])
    _evaluate(t, y, p, ds, heave, mud, discharge, k[0], aux, ob)
    if t == 0.0 and time_events(o, p, ds, y, aux, t, duration):
        _evaluate(t, y, p, ds, heave, mud, discharge, k[0], aux, ob)
    out_index = 0
    if keep_series and t == 0.0:
        _record(series, 0, t, y, aux, p, ds, mud, discharge)
        out_index = 1
    end_mean_start = duration - p[L.END_PERIOD]
    end_mean_low = math.nan
    control = FIRST_STEP
    after_rejection = False
    previous_err = 1e-4
    steps = 0
    rejected = 0
    while t < duration:
        event = next_time_event(p, ds, t, duration, discharge[column])
        trial = min(control, MAX_STEP)
        mode = ds[D_MODE]
        if (
            aux[AX_CV] > 0.0
            and aux[AX_DEMAND] > 0.0
            and (mode == L.MODE_FREE or mode == L.MODE_ISOLATED or mode == L.MODE_CLAMPED)
        ):
            rate = 2.0 * p[L.VALVE] * ds[D_FRACTION] * aux[AX_ACTIVE] / p[L.M1]
            if rate * trial > VALVE_STEP_LIMIT:
                trial = VALVE_STEP_LIMIT / rate
        h = trial
        landing = t + h >= event - 1e-12 * max(1.0, abs(event))
        if landing:
            h = event - t
        if h < MIN_STEP:
            o[L.STATUS] = L.STATUS_STEP_UNDERFLOW
            break
        err = rk_step(t, y, h, p, ds, heave, mud, discharge, tolerance, k, ytmp, ynew, aux_new)
        if not err <= 1.0:
            finite = True
            for i in range(N_STATE):
                if not math.isfinite(ynew[i]):
                    finite = False
            if not finite and h <= 16.0 * MIN_STEP:
                o[L.STATUS] = L.STATUS_NON_FINITE
                break
            rejected += 1
            control = h * (
                0.2 if not math.isfinite(err) else max(0.2, SAFETY * err**-ERROR_EXPONENT)
            )
            after_rejection = True
            continue
        t_end = event if landing else t + h
        h = t_end - t
        observe(t_end, ynew, k[N_STAGES], aux_new, p, ds, mud, discharge, p[L.ELONGATION], ob_new)
        ready[0] = 0.0
        stop = 1.0
        if t >= 0.0:
            arrival(o, p, ob, ob_new, t, h, 1.0, context)
        kind, s_event = state_event(o, p, ds, ob, ob_new, t, h, 1.0)
        if kind != EV_NONE:
            stop = s_event
        if t >= 0.0:
            fall_and_recontact(o, ob, ob_new, t, h, stop, context)
        track(o, p, ob, ob_new, t, h, stop, duration, context, work)
        arrived = o[L.TIME_ARRIVAL]
        if (
            math.isnan(o[L.W_END_CLEARANCE])
            and not math.isnan(arrived)
            and (arrived <= t + stop * h)
            and arrived <= p[L.RECOIL_WINDOW]
        ):
            c = 2 * OB_C
            o[L.W_END_CLEARANCE] = hermite_value(
                ob[c], ob[c + 1], ob_new[c], ob_new[c + 1], h, (arrived - t) / h
            )
            o[L.W_ENERGY] = _dense_state((arrived - t) / h, t, h, context)[6]
        t_stop = t + stop * h if kind != EV_NONE else t_end
        if t < end_mean_start <= t_stop:
            end_mean_low = _dense_state((end_mean_start - t) / h, t, h, context)[7]
        if keep_series:
            while out_index < series.shape[1]:
                tk = out_index * output_step
                if tk > t_stop + 1e-9 * output_step:
                    break
                if tk >= t:
                    _dense_state(min(max((tk - t) / h, 0.0), 1.0), t, h, context)
                    _evaluate(tk, ytmp, p, ds, heave, mud, discharge, dytmp, auxtmp, obtmp)
                    _record(series, out_index, tk, ytmp, auxtmp, p, ds, mud, discharge)
                out_index += 1
        if kind != EV_NONE:
            _dense_state(stop, t, h, context)
            t = t_stop
            for i in range(N_STATE):
                y[i] = ytmp[i]
            _evaluate(t, y, p, ds, heave, mud, discharge, k[0], aux, ob)
            switch(kind, o, p, ds, y, aux, t)
            _evaluate(t, y, p, ds, heave, mud, discharge, k[0], aux, ob)
        else:
            t = t_end
            for i in range(N_STATE):
                y[i] = ynew[i]
                k[0, i] = k[N_STAGES, i]
            for i in range(N_AX):
                aux[i] = aux_new[i]
            for i in range(2 * N_OB):
                ob[i] = ob_new[i]
            if ds[D_MODE] == L.MODE_LOCKED:  # block 1 follows the vessel exactly
                y[0] = aux[AX_U1]
                y[3] = aux[AX_V1]
            if landing and time_events(o, p, ds, y, aux, t, duration):
                _evaluate(t, y, p, ds, heave, mud, discharge, k[0], aux, ob)
            if landing and t == 0.0 and keep_series and out_index == 0:
                _record(series, 0, t, y, aux, p, ds, mud, discharge)
                out_index = 1
        steps += 1
        if steps > MAX_STEPS:
            o[L.STATUS] = L.STATUS_STEP_CAP
            break
        err = max(err, 1e-10)
        factor = min(
            MAX_GROWTH,
            max(0.2, SAFETY * err ** -(ERROR_EXPONENT - 0.75 * PI_BETA) * previous_err**PI_BETA),
        )
        previous_err = max(err, 1e-4)
        if after_rejection:
            factor = min(factor, 1.0)
        after_rejection = False
        # after a step cut short by an event, the proposal before the cut stands
        control = max(trial, h * factor) if (landing or kind != EV_NONE) else h * factor
    _finish(o, p, y, t, duration, end_mean_low, steps, rejected)
    if keep_series:
        while out_index < series.shape[1]:  # round-off at the very end
            _record(series, out_index, t, y, aux, p, ds, mud, discharge)
            out_index += 1


@njit(**OPTIONS)
def _finish(o, p, y, t, duration, end_mean_low, steps, rejected):
    o[L.FINAL_CLEARANCE] = y[2] + p[L.ELONGATION]
    o[L.ENERGY] = y[6]
    if p[L.END_PERIOD] > 0.0 and not math.isnan(end_mean_low):
        o[L.END_MEAN_XP] = (y[7] - end_mean_low) / p[L.END_PERIOD]
    o[L.STEPS] = steps
    o[L.REJECTED] = rejected
    if math.isnan(o[L.TIME_FALL]):  # never turned down: the minimum is the last value
        o[L.MIN_CLEARANCE] = o[L.FINAL_CLEARANCE]
        o[L.TIME_MIN_CLEARANCE] = t


@njit(**OPTIONS)
def integrate_batch(params, results, series, *run):
    """Every sample of the batch, one after the other (each on its own steps).

    ``run``: the output step, keep_series, duration, tolerance, the heave (table, start,
    components), the mud table and the discharge times (:func:`integrate_sample`).
    """
    for i in range(params.shape[0]):
        integrate_sample(params[i], results[i], series[i], *run)


@njit(parallel=True, **OPTIONS)
def integrate_batch_threads(
    params,
    results,
    series,
    step,
    keep,
    duration,
    tolerance,
    table,
    start,
    components,
    mud,
    discharge,
):
    """:func:`integrate_batch` with the samples shared among numba's threads (the same
    numbers: each sample is integrated on its own). The heave is given unpacked (a parallel
    loop takes arrays, not a tuple of them)."""
    for i in prange(params.shape[0]):
        integrate_sample(
            params[i],
            results[i],
            series[i],
            step,
            keep,
            duration,
            tolerance,
            (table, start, components),
            mud,
            discharge,
        )
