"""The compiled time integration of the recoil model (numba), and its Python face.

:func:`integrate` takes a batch (:class:`recoil_uq.model.equations.Batch`) and returns the
per-sample outputs and time series; the kernel itself is :mod:`.core` (per-sample adaptive
Dormand–Prince 5(4), monitors on the dense output), its forcing tables :mod:`.tables`, the
column layout of its arrays :mod:`.layout`.
"""

from __future__ import annotations

import numpy as np

from recoil_uq.model.kernel import layout as L
from recoil_uq.model.kernel.core import integrate_batch
from recoil_uq.model.kernel.tables import (
    HEAVE_STEP,
    MUD_STEP,
    heave_tables,
    mud_table_inputs,
    mud_tables,
)

__all__ = ["integrate", "DEFAULT_TOLERANCE"]

#: Tolerance of the per-sample step control (relative and absolute, SI units).
DEFAULT_TOLERANCE = 1e-8


def _parameters(batch, parameters, options) -> np.ndarray:
    """The per-sample constant rows P of the batch (layout.P columns)."""
    n = batch.size
    P = np.zeros((n, L.N_P))
    p = parameters
    fb = options.force_balance
    P[:, L.FORCE_BALANCE] = float(fb)
    P[:, L.NONLINEAR] = float(options.nonlinear_dat)
    P[:, L.M1], P[:, L.M2], P[:, L.M3] = batch.masses
    P[:, L.KR] = batch.riser_stiffness
    P[:, L.K_LINEAR] = batch.top_stiffness
    P[:, L.K_FACTOR] = batch.dat_factor
    if fb:
        P[:, L.F0] = batch.setting
        P[:, L.G0] = batch.setting
        P[:, L.GAS_UNITS] = p.tensioner_units
        P[:, L.GAS_PRESSURE] = batch.precharge
    else:
        from recoil_uq.model.physics.tensioner import dat_force

        P[:, L.G0] = float(dat_force(0.0, p))
        P[:, L.GAS_UNITS] = p.tensioner_count
        P[:, L.GAS_PRESSURE] = p.rod_end_pressure
    P[:, L.ROD_VOLUME] = p.rod_end_volume
    P[:, L.ROD_AREA] = p.rod_end_area
    P[:, L.REAR_PRESSURE] = p.rear_end_pressure
    P[:, L.REAR_VOLUME] = p.rear_end_volume
    P[:, L.REAR_AREA] = p.rear_end_area
    P[:, L.EXPONENT] = p.polytropic_exponent
    P[:, L.STROKE_LOW] = batch.stroke_low
    P[:, L.STROKE_HIGH] = batch.stroke_high
    P[:, L.W1], P[:, L.W2], P[:, L.W3] = batch.weights
    P[:, L.DRAG] = batch.drag_coefficient
    P[:, L.FRICTION_SIGN] = options.friction_sign
    P[:, L.FRONTAL_SIGN] = options.frontal_sign
    P[:, L.VALVE] = batch.valve
    P[:, L.VALVE_DELAY] = batch.valve_delay
    P[:, L.VALVE_RAMP] = batch.valve_ramp
    P[:, L.VALVE_BOTH] = float(options.both_ways)
    heave = batch.heave
    if hasattr(heave, "realisation"):
        P[:, L.HEAVE_ROW] = np.arange(n)
    else:
        P[:, L.HEAVE_ROW] = -1.0
        P[:, L.HEAVE_AMPLITUDE] = heave.amplitude
        P[:, L.HEAVE_FREQUENCY] = heave.frequency
        P[:, L.HEAVE_PHASE] = heave.phase
    P[:, L.MUD_ROW] = batch.mud_index
    P[:, L.BORE_SHARE] = batch.bore_share
    P[:, L.U1 : L.U3 + 1] = batch.initial_displacement.T
    P[:, L.V1 : L.V3 + 1] = batch.initial_velocity.T
    P[:, L.ELONGATION] = batch.elongation
    P[:, L.LIMIT_DOWN] = batch.stroke_low
    P[:, L.LIMIT_UP] = batch.stroke_high
    P[:, L.T_START] = 0.0
    P[:, L.ACTIVE_FRACTION] = 1.0
    units = p.tensioner_units if fb else p.tensioner_count
    P[:, L.UNITS] = units
    P[:, L.ACTIVE_UNITS] = units
    P[:, L.TRIGGER] = L.TRIGGER_EDS
    P[:, L.END_STATE] = L.END_NONE
    P[:, L.RECOIL_WINDOW] = options.duration
    P[:, L.LOCK_LOW] = -np.inf
    P[:, L.LOCK_HIGH] = np.inf
    P[:, L.LMRP_MASS] = batch.masses[2] - batch.masses[1]
    P[:, L.LMRP_WEIGHT] = p.lmrp_mass * p.gravity
    P[:, L.END_PERIOD] = np.nan if hasattr(heave, "realisation") else 2 * np.pi / heave.frequency
    return P


def integrate(batch, parameters, options, tolerance: float = DEFAULT_TOLERANCE):
    """Integrate every sample of ``batch``; returns (O, series, discharge, grid step)."""
    duration = options.duration
    P = _parameters(batch, parameters, options)
    mud_nodes = int(np.ceil(duration / MUD_STEP - 1e-9)) + 2
    inputs = mud_table_inputs(batch.mud)
    mud = np.empty((inputs[0].shape[0], mud_nodes, L.N_MUD))
    discharge = np.empty(inputs[0].shape[0])
    mud_tables(*inputs, mud_nodes, mud, discharge)
    heave = batch.heave
    if hasattr(heave, "realisation"):
        nodes = int(np.ceil(duration / HEAVE_STEP - 1e-9)) + 2
        table = np.empty((batch.size, nodes, L.N_HEAVE))
        heave_tables(heave.frequency, heave.amplitude, heave.phase, 0.0, nodes, table)
    else:
        table = np.zeros((1, 2, L.N_HEAVE))
    keep = bool(options.keep_time_series)
    steps = options.steps
    O = np.empty((batch.size, L.N_O))
    S = np.empty((batch.size, L.N_S, steps + 1) if keep else (batch.size, L.N_S, 1))
    integrate_batch(
        P, O, S, options.time_step, keep, duration, tolerance, table, 0.0, mud, discharge
    )
    return O, S, discharge
