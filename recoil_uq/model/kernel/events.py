"""The kernel's events (model-spec-rig R3.4, R10.2): the state events located in a step and
the switches they make, the time events applied at a step boundary, the next time event.
"""

from __future__ import annotations

import math

from numba import njit

import recoil_uq.model.kernel.layout as L
from recoil_uq.model.kernel.hermite import crossing_of
from recoil_uq.model.kernel.physics import (
    AX_DX0,
    AX_REACTION,
    AX_TOP,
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
    OB_RATE,
    OB_REACTION,
    OB_XP,
    OPTIONS,
    isolated_law,
    spring_force,
)

# State events that restart the integration (R3.4)
EV_NONE, EV_TRIGGER, EV_ENGAGE, EV_BAND_LOW, EV_BAND_HIGH, EV_RELOCK = range(6)


@njit(**OPTIONS)
def state_event(o, p, ds, a, b, t, h, stop):
    """The earliest restarting state event in (0, stop] of the step: (kind, s) (R3.4)."""
    mode = ds[D_MODE]
    best, kind = 2.0, EV_NONE
    if math.isnan(ds[D_CLOSURE]) and p[L.TRIGGER] != L.TRIGGER_EDS and t >= 0.0:
        j = 2 * OB_RATE if p[L.TRIGGER] == L.TRIGGER_VELOCITY else 2 * OB_XP
        s = crossing_of(a, b, j, h, 0.0, stop, -1.0, p[L.TRIGGER_LEVEL], True)
        if 0.0 <= s < best:
            best, kind = s, EV_TRIGGER
    if ds[D_ARMED] > 0.5 and mode == L.MODE_FREE:
        s = crossing_of(a, b, 2 * OB_RATE, h, 0.0, stop, 1.0, 0.0, True)
        arrived = o[L.TIME_ARRIVAL]
        if 0.0 <= s < best and (math.isnan(arrived) or t + s * h < arrived):
            best, kind = s, EV_ENGAGE
    elif mode == L.MODE_LOCKED:
        j = 2 * OB_REACTION
        s = crossing_of(a, b, j, h, 0.0, stop, 1.0, p[L.LOCK_LOW], True)
        if 0.0 <= s < best:
            best, kind = s, EV_BAND_LOW
        s = crossing_of(a, b, j, h, 0.0, stop, -1.0, p[L.LOCK_HIGH], True)
        if 0.0 <= s < best:
            best, kind = s, EV_BAND_HIGH
    elif mode == L.MODE_SLIP_UP or mode == L.MODE_SLIP_DOWN:
        sign = 1.0 if mode == L.MODE_SLIP_UP else -1.0
        s = crossing_of(a, b, 2 * OB_RATE, h, 0.0, stop, sign, 0.0, True)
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
        # leave the lock from its exact state (ẋp = 0): a rounding-level ẋp of the dense
        # output would read as an instant relock, and the slip would be counted twice
        y[0] = aux[AX_X0] + ds[D_LOCK_XP]
        y[3] = aux[AX_DX0]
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
        y[6] = 0.0  # the valve's energy counts from the release (E6.6)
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
