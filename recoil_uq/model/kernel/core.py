"""The compiled time integration of one sample, and of a batch: the loop of the kernel.

Each sample is integrated on its own, from its start (0, or the arming instant of a
negative ARS delay, model-spec-rig R3.1) to the duration, with its own step-size control,
its own tensioner mode and its own pending events. The method is the Dormand–Prince
8(5,3) pair DOP853 [1]_ with Hairer's error estimate, PI step control and 7th-order dense
output [2]_ (its three extra stages computed only in the steps that need it;
:mod:`recoil_uq.model.kernel.rk`):

- **time events** (the release at t = 0 after a clamped pre-phase, the valve schedule's
  corners t_c and t_c + t_r, the end state at max(t_e, 0), the recoil window T_r, the mud
  column's discharge, the end) are step boundaries: a step is shortened to end on the next
  one, so the right-hand side is smooth inside every step (:mod:`recoil_uq.model.kernel.events`);
- **state events** (the ARS trigger, the lock's engagement, its band edges and relocks,
  R3.4) are sign changes of an event function over an accepted step, located on the cubic
  Hermite through its values and rates at the step's ends by bisection, the state there
  taken from the step's dense output, the mode switched and the integration restarted from
  that state (:mod:`recoil_uq.model.kernel.events`, :mod:`recoil_uq.model.kernel.hermite`);
- **monitors** (extremes and crossings: stroke-limit arrival, first fall, re-contact) are
  located on the same Hermite cubics, each over its window (the whole run, the result window
  [0, t_w] of R4.1, ...); the value of an extremum inside a step is taken from the dense
  output at its location (:mod:`recoil_uq.model.kernel.monitors`).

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

import recoil_uq.model.kernel.layout as L
from recoil_uq.model.kernel.events import (
    EV_NONE,
    next_time_event,
    state_event,
    switch,
    time_events,
)
from recoil_uq.model.kernel.hermite import hermite_value
from recoil_uq.model.kernel.monitors import (
    arrival,
    dense_state,
    evaluate,
    fall_and_recontact,
    track,
)
from recoil_uq.model.kernel.physics import (
    AX_ACTIVE,
    AX_CV,
    AX_DEMAND,
    AX_FRICTION,
    AX_TOP,
    AX_U1,
    AX_V1,
    AX_X0,
    D_CLOSURE,
    D_FRACTION,
    D_MODE,
    D_UNITS,
    N_AX,
    N_D,
    N_OB,
    OB_C,
    OPTIONS,
    contents_tensions,
    mud_state,
    observe,
)
from recoil_uq.model.kernel.rk import N_DENSE, N_EXTENDED, N_STAGES, N_STATE, rk_step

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
    series[L.S_DEMAND, index] = aux[AX_DEMAND]
    t1, t2, connector = contents_tensions(t, y, aux, p, mud, discharge)
    series[L.S_T1, index] = t1
    series[L.S_T2, index] = t2
    series[L.S_TL, index] = connector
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
    evaluate(t, y, p, ds, heave, mud, discharge, k[0], aux, ob)
    if t == 0.0 and time_events(o, p, ds, y, aux, t, duration):
        evaluate(t, y, p, ds, heave, mud, discharge, k[0], aux, ob)
    out_index = 0
    if keep_series and t == 0.0:
        _record(series, 0, t, y, aux, p, ds, mud, discharge)
        out_index = 1
    # simulated_end_mean_xp: the mean of xp over the run's last heave period, or over the
    # whole run after the release if that is shorter (R4.2)
    end_mean_start = max(0.0, duration - p[L.END_PERIOD])
    end_mean_low = y[7] if t >= end_mean_start else math.nan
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
        t_stop = t + stop * h if kind != EV_NONE else t_end
        if t < end_mean_start <= t_stop:
            end_mean_low = dense_state((end_mean_start - t) / h, t, h, context)[7]
        if keep_series:
            while out_index < series.shape[1]:
                tk = out_index * output_step
                if tk > t_stop + 1e-9 * output_step:
                    break
                if tk >= t:
                    dense_state(min(max((tk - t) / h, 0.0), 1.0), t, h, context)
                    evaluate(tk, ytmp, p, ds, heave, mud, discharge, dytmp, auxtmp, obtmp)
                    _record(series, out_index, tk, ytmp, auxtmp, p, ds, mud, discharge)
                out_index += 1
        if kind != EV_NONE:
            dense_state(stop, t, h, context)
            t = t_stop
            for i in range(N_STATE):
                y[i] = ytmp[i]
            evaluate(t, y, p, ds, heave, mud, discharge, k[0], aux, ob)
            switch(kind, o, p, ds, y, aux, t)
            evaluate(t, y, p, ds, heave, mud, discharge, k[0], aux, ob)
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
                evaluate(t, y, p, ds, heave, mud, discharge, k[0], aux, ob)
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
    _finish(o, p, y, t, duration, end_mean_start, end_mean_low, steps, rejected)
    if keep_series:
        while out_index < series.shape[1]:  # round-off at the very end
            _record(series, out_index, t, y, aux, p, ds, mud, discharge)
            out_index += 1


@njit(**OPTIONS)
def _finish(o, p, y, t, duration, end_mean_start, end_mean_low, steps, rejected):
    o[L.FINAL_CLEARANCE] = y[2] + p[L.ELONGATION]
    o[L.ENERGY] = y[6]
    if duration > end_mean_start and not math.isnan(end_mean_low):
        o[L.END_MEAN_XP] = (y[7] - end_mean_low) / (duration - end_mean_start)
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
