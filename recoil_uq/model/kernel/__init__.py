"""The compiled time integration of the recoil model (numba), and its Python face.

:func:`integrate` hands a batch (:class:`recoil_uq.model.equations.Batch`) to the kernel
and returns its per-sample outputs and time series. The kernel's loop is
:mod:`recoil_uq.model.kernel.core` (per-sample adaptive DOP853 with events and monitors),
its right-hand side :mod:`recoil_uq.model.kernel.physics`, its forcing tables
:mod:`recoil_uq.model.kernel.tables`, the columns of its arrays
:mod:`recoil_uq.model.kernel.layout`.

The kernel is compiled once per machine (numba, ``cache=True``: the machine code is kept
beside the sources, or in numba's user cache where that is read-only) and loaded from there
by every later process; :func:`warm_up` compiles or loads it up front, with a message while
a compilation runs.
"""

from __future__ import annotations

import hashlib
import logging
import time
from pathlib import Path

import numba
import numpy as np

import recoil_uq.model.kernel.layout as L
from recoil_uq.model.kernel.core import integrate_batch, integrate_batch_threads
from recoil_uq.model.kernel.tables import (
    HEAVE_STEP,
    MAX_DISCHARGE_TIME,
    MUD_STEP,
    heave_tables,
    mud_table_inputs,
    mud_tables,
)
from recoil_uq.model.physics.tensioner import dat_force
from recoil_uq.model.rig import rig_outputs

__all__ = ["integrate", "warm_up", "is_compiled", "SPRING_DEPTHS"]

log = logging.getLogger(__name__)

#: The modules of compiled code. numba keys a cached function by its own file only, so a
#: change in a function it calls from another of these files would leave it stale:
#: :func:`_drop_stale_cache` clears the cache when any of them changed.
_SOURCES = (
    "layout.py",
    "tables.py",
    "physics.py",
    "rk.py",
    "hermite.py",
    "monitors.py",
    "events.py",
    "core.py",
)

#: Irregular heave of at most so many components is summed at every stage (exactly as the
#: regular heave, its one-component case: seastate-spec V7); more are tabulated.
DIRECT_COMPONENTS = 4
#: Depths of the two riser springs as fractions of L (E7.2).
SPRING_DEPTHS = (1.0 / 3.0, 2.0 / 3.0)

_STATUS_TEXT = {
    L.STATUS_STEP_CAP: "unresolved: the step control needed more steps than its cap; the "
    "sample is too stiff for the kernel",
    L.STATUS_STEP_UNDERFLOW: "unresolved: the step control needed a step below its smallest "
    "(the sample is too stiff to integrate)",
    L.STATUS_NON_FINITE: "numerical failure: the state became infinite (the sample is beyond "
    "what the model can integrate)",
}


def _parameters(batch, parameters, options) -> np.ndarray:
    """The per-sample constant rows P of the batch (the P columns of
    :mod:`recoil_uq.model.kernel.layout`)."""
    n = batch.size
    P = np.zeros((n, L.N_P))
    p = parameters
    fb = options.force_balance
    P[:, L.FORCE_BALANCE] = float(fb)
    P[:, L.NONLINEAR] = float(options.dat_model == "nonlinear")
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
    rig = batch.rig
    P[:, L.LIMIT_DOWN] = rig.limit_down if fb else batch.stroke_low
    P[:, L.LIMIT_UP] = rig.limit_up if fb else batch.stroke_high
    P[:, L.W1], P[:, L.W2], P[:, L.W3] = batch.weights
    P[:, L.DRAG] = batch.drag_coefficient
    P[:, L.FRICTION_SIGN] = options.mud_friction_sign
    P[:, L.FRONTAL_SIGN] = options.frontal_force_sign
    P[:, L.VALVE] = batch.valve
    P[:, L.VALVE_DELAY] = batch.valve_delay
    P[:, L.VALVE_RAMP] = batch.valve_ramp
    P[:, L.VALVE_BOTH] = float(options.ars_direction == "both")
    heave = batch.heave
    P[:, L.HEAVE_ROW] = np.arange(n)
    P[:, L.HEAVE_TABLE] = float(_tabulated(heave))
    P[:, L.END_PERIOD] = 2.0 * np.pi / batch.settled_frequency
    P[:, L.MUD_ROW] = batch.mud_index
    P[:, L.BORE_SHARE] = batch.bore_share
    P[:, L.U1 : L.U3 + 1] = batch.initial_displacement.T
    P[:, L.V1 : L.V3 + 1] = batch.initial_velocity.T
    P[:, L.ELONGATION] = batch.elongation
    P[:, L.RECOIL_WINDOW] = options.recoil_window
    P[:, L.LMRP_MASS] = batch.masses[2] - batch.masses[1]
    P[:, L.LMRP_WEIGHT] = p.lmrp_mass * p.gravity
    if not fb:
        P[:, L.UNITS] = P[:, L.ACTIVE_UNITS] = p.tensioner_count
        P[:, L.ACTIVE_FRACTION] = 1.0
        return P
    P[:, L.UNITS] = p.tensioner_units
    P[:, L.ACTIVE_UNITS] = rig.active_units
    P[:, L.ACTIVE_FRACTION] = rig.active_fraction
    P[:, L.T_START] = rig.start
    P[:, L.TRIGGER] = TRIGGERS[options.ars_trigger]
    P[:, L.TRIGGER_LEVEL] = (
        options.ars_trigger_velocity
        if options.ars_trigger == "velocity"
        else options.ars_trigger_stroke
    )
    P[:, L.END_STATE] = END_STATES[options.ars_end_state] if options.anti_recoil else L.END_NONE
    P[:, L.END_DELAY] = options.ars_end_delay
    P[:, L.ISO_STIFFNESS] = rig.isolated_stiffness
    P[:, L.ACC_VOLUME] = p.accumulator_gas_volume
    P[:, L.LOCK_LOW] = rig.lock_low
    P[:, L.LOCK_HIGH] = rig.lock_high
    return P


#: Codes of the ``ars_trigger`` and ``ars_end_state`` options in the kernel (R3.1, R3.3).
TRIGGERS = {"eds": L.TRIGGER_EDS, "velocity": L.TRIGGER_VELOCITY, "stroke": L.TRIGGER_STROKE}
END_STATES = {"none": L.END_NONE, "isolate": L.END_ISOLATE, "lock": L.END_LOCK}


def _irregular(heave) -> bool:
    return hasattr(heave, "realisation")


def _tabulated(heave) -> bool:
    """Irregular heave of more than :data:`DIRECT_COMPONENTS` components is read from a
    table; fewer (and the regular heave, one) are summed directly at every stage."""
    return _irregular(heave) and heave.frequency.shape[1] > DIRECT_COMPONENTS


def _tables(batch, duration: float):
    """The mud table of every column, and the heave of every sample: its components, or
    for many components its table (from the earliest start, R3.1)."""
    inputs = mud_table_inputs(batch.mud)
    columns = inputs[0].shape[0]
    mud = np.empty((columns, int(np.ceil(duration / MUD_STEP - 1e-9)) + 3, L.N_MUD))
    discharge = np.empty(columns)
    mud_tables(*inputs, mud.shape[1], mud, discharge)
    heave = batch.heave
    table = np.zeros((1, 2, L.N_HEAVE))
    start = float(batch.rig.start.min(initial=0.0)) if batch.rig is not None else 0.0
    if _tabulated(heave):
        nodes = int(np.ceil((duration - start) / HEAVE_STEP - 1e-9)) + 3
        table = np.empty((batch.size, nodes, L.N_HEAVE))
        heave_tables(heave.frequency, heave.amplitude, heave.phase, start, nodes, table)
        components = np.zeros((1, 1, 3))
    elif _irregular(heave):
        components = np.ascontiguousarray(
            np.stack([heave.amplitude, heave.frequency, heave.phase], axis=-1)
        )
    else:
        components = np.ascontiguousarray(
            np.stack([heave.amplitude, heave.frequency, heave.phase], axis=-1)[:, None, :]
        )
    return mud, discharge, (table, start, components)


def integrate(batch, parameters, options, threads: int = 1):
    """Integrate every sample of ``batch`` (one sample at a time, each on its own steps).

    Returns the per-sample outputs (the names of :data:`~recoil_uq.model.metrics.METRICS`,
    and ``status``) and the time series (name -> array, sample first) when
    ``options.keep_time_series``.
    """
    mud, discharge, heave = _tables(batch, options.duration)
    P = _parameters(batch, parameters, options)
    keep = bool(options.keep_time_series)
    results = np.empty((batch.size, L.N_O))
    series = np.empty((batch.size, L.N_S, options.steps + 1 if keep else 1))
    arguments = (
        P,
        results,
        series,
        float(options.time_step),
        keep,
        float(options.duration),
        float(options.tolerance),
        heave,
        mud,
        discharge,
    )
    warm_up()
    if threads > 1:
        previous = numba.get_num_threads()
        numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
        try:
            integrate_batch_threads(*arguments[:7], *heave, mud, discharge)
        finally:
            numba.set_num_threads(previous)
    else:
        integrate_batch(*arguments)
    outputs = _outputs(results, batch, discharge, options, parameters)
    return outputs, (_series(series, options) if keep else {})


def _outputs(o, batch, discharge, options, parameters) -> dict:
    """The kernel's result columns under the names of METRICS."""

    def col(name):
        return o[:, getattr(L, name)].copy()

    arrival, slope = col("TIME_ARRIVAL"), col("ARRIVAL_SLOPE")
    fall, recontact = col("TIME_FALL"), col("TIME_RECONTACT")
    out = {
        "max_clearance": col("MAX_CLEARANCE"),
        "time_of_max_clearance": col("TIME_MAX_CLEARANCE"),
        "min_clearance": col("MIN_CLEARANCE"),
        "time_of_min_clearance": col("TIME_MIN_CLEARANCE"),
        "final_clearance": col("FINAL_CLEARANCE"),
        "max_piston_displacement": np.maximum(col("MAX_XP"), -col("MIN_XP")),
        "max_lmrp_velocity": np.maximum(col("MAX_V3"), -col("MIN_V3")),
        "max_heave": np.maximum(col("MAX_X0"), -col("MIN_X0")),
        "max_heave_rate": np.maximum(col("MAX_DX0"), -col("MIN_DX0")),
        "highest_piston_displacement": col("MAX_XP"),
        "time_of_highest_piston_displacement": col("TIME_MAX_XP"),
        "lowest_piston_displacement": col("MIN_XP"),
        "time_of_lowest_piston_displacement": col("TIME_MIN_XP"),
        "initial_piston_displacement": batch.initial_piston,
        "max_lmrp_up_velocity": col("MAX_V3"),
        "time_of_max_lmrp_up_velocity": col("TIME_MAX_V3"),
        "time_of_first_fall": fall,
        "time_of_recontact": recontact,
        # at the start of the fall the LMRP is at rest: no impact speed (E8)
        "recontact_speed": np.where(recontact == fall, 0.0, -col("RECONTACT_SLOPE")),
        "time_of_stroke_out": arrival,
        "stroke_out_speed": np.abs(slope),
        "static_elongation": batch.elongation,
        "discharge_time": discharge[batch.mud_index],
        "tensioner_stiffness": batch.top_stiffness,
        "natural_period": batch.natural_periods.T,
        "status": _status(o[:, L.STATUS], discharge[batch.mud_index]),
    }
    if options.force_balance:
        t1, t2 = col("MIN_T1"), col("MIN_T2")
        lower = t2 < t1
        out.update(
            {
                "max_tensioner_force": col("MAX_FORCE"),
                "time_of_max_tensioner_force": col("TIME_MAX_FORCE"),
                "min_tensioner_force": col("MIN_DEMAND"),
                "time_of_min_tensioner_force": col("TIME_MIN_DEMAND"),
                "min_effective_tension": np.where(lower, t2, t1),
                "time_of_min_effective_tension": np.where(
                    lower, col("TIME_MIN_T2"), col("TIME_MIN_T1")
                ),
                "depth_of_min_effective_tension": batch.water_depth
                * np.where(lower, SPRING_DEPTHS[1], SPRING_DEPTHS[0]),
                "ars_coefficient": batch.valve,
                "ars_energy": col("ENERGY"),
            }
        )
        out.update(batch.fixed)
        columns = {name.lower(): o[:, index] for name, index in L._O.items()}
        columns.update(max_heave=out["max_heave"], max_heave_rate=out.pop("max_heave_rate"))
        out.update(rig_outputs(columns, batch, options, parameters))
        _released_early(out, columns, batch)
    else:
        out.pop("max_heave_rate")
    return out


def _released_early(out: dict, columns: dict, batch) -> None:
    """With a pre-release interval (a negative ARS delay, R3.1) the state at the release is
    the simulated one, not E5's: ``release_force`` = T2(0) − W3, ``connected_effective_tension``
    from the simulated F_T(0⁻), ``initial_piston_displacement`` = xp(0)."""
    early = batch.rig.start < 0.0
    if not early.any():
        return
    weight = batch.weight
    force_e5 = out["release_force"] + weight.total
    release = columns["release_tension"] - weight.blocks[2]
    connected = out["connected_effective_tension"] + columns["connected_force"] - force_e5
    out["release_force"] = np.where(early, release, out["release_force"])
    out["connected_effective_tension"] = np.where(
        early, connected, out["connected_effective_tension"]
    )
    out["initial_piston_displacement"] = np.where(
        early, columns["xp_release"], out["initial_piston_displacement"]
    )


def _status(codes, discharge) -> np.ndarray:
    status = np.full(codes.size, "ok", dtype=object)
    status[np.isnan(discharge)] = f"mud column not empty after {MAX_DISCHARGE_TIME:g} s"
    for code, text in _STATUS_TEXT.items():
        status[codes == code] = text
    return status


def _series(s, options) -> dict:
    """The time series under the names of :data:`recoil_uq.model.dataset.SERIES`."""
    series = {
        "clearance": s[:, L.S_CLEARANCE],
        "piston_displacement": s[:, L.S_XP],
        "mud_length": s[:, L.S_MUD_LENGTH],
        "mud_velocity": s[:, L.S_MUD_VELOCITY],
        "wall_friction": s[:, L.S_WALL_FRICTION],
        "block_displacement": s[:, L.S_U1 : L.S_U3 + 1],
        "block_velocity": s[:, L.S_V1 : L.S_V3 + 1],
        "heave": s[:, L.S_HEAVE],
    }
    if options.force_balance:
        series["tensioner_force"] = s[:, L.S_FORCE]
        series["unfloored_tensioner_force"] = s[:, L.S_DEMAND]
        series["effective_tension"] = s[:, L.S_T1 : L.S_T2 + 1]
        series["connector_tension"] = s[:, L.S_TL]
        series["tensioner_mode"] = s[:, L.S_MODE]
        series["valve_coefficient"] = s[:, L.S_VALVE]
    return series


def _drop_stale_cache() -> None:
    """Remove the kernel's cached machine code if any kernel source changed since it was
    compiled (a digest of the sources is kept beside the cache)."""
    here = Path(__file__).parent
    digest = hashlib.sha1(b"".join((here / name).read_bytes() for name in _SOURCES)).hexdigest()
    try:  # numba's cache directory of these modules (private, so guarded)
        cache = Path(integrate_batch._cache._cache_path)
    except AttributeError:
        return
    stamp = cache / "recoil_uq_kernel_sources.sha1"
    try:
        if stamp.is_file() and stamp.read_text() == digest:
            return
        for module in _SOURCES:
            for path in cache.glob(f"{Path(module).stem}.*.nb[ic]"):
                path.unlink(missing_ok=True)
        cache.mkdir(parents=True, exist_ok=True)
        stamp.write_text(digest)
    except OSError:  # a read-only cache: numba then compiles in memory, nothing is stale
        return


_drop_stale_cache()


def is_compiled() -> bool:
    """Whether the kernel's machine code is in this process or in the cache on disk."""
    if integrate_batch.signatures:
        return True
    try:  # numba's on-disk cache index of the function (private, so guarded)
        return Path(integrate_batch._cache._cache_file._index_path).is_file()
    except AttributeError:
        return True


def warm_up() -> None:
    """Compile the kernel (or load it from the cache) before the first batch.

    A compilation takes about a minute, once per machine; a message says so while it runs.
    Called by :func:`integrate` and, before they start workers, by the study runner and the
    test suite, so that parallel workers load the cached code instead of compiling it each.
    """
    if getattr(integrate_batch, "signatures", True):  # compiled, or NUMBA_DISABLE_JIT
        return
    compiling = not is_compiled()
    if compiling:
        log.warning("compiling the solver kernel (numba; once per machine, about a minute)...")
    start = time.perf_counter()
    _tiny_batch()
    if compiling:
        log.warning("solver kernel compiled in %.0f s", time.perf_counter() - start)


def _tiny_batch() -> None:
    """Call every compiled function once with the argument types of a real batch."""
    consts = np.array([[100.0, 1.0, 1.0, 1.0, 1.0]])
    per_column = np.ones((1, 3, 2))
    mud = np.zeros((1, 4, L.N_MUD))
    discharge = np.zeros(1)
    mud_tables(
        consts, per_column, per_column.copy(), np.ones(3), per_column.copy(), 4, mud, discharge
    )
    components = np.ones((1, 1))
    heave = np.zeros((1, 2, L.N_HEAVE))
    heave_tables(components, components.copy(), components.copy(), 0.0, 2, heave)
    P = np.zeros((1, L.N_P))
    P[0, [L.M1, L.M2, L.M3, L.UNITS, L.ACTIVE_UNITS, L.VALVE_RAMP]] = 1.0
    forcing = (heave, 0.0, np.zeros((1, 1, 3)))
    results, series = np.empty((1, L.N_O)), np.empty((1, L.N_S, 1))
    integrate_batch(P, results, series, 1.0, False, 1e-3, 1e-3, forcing, mud, discharge)
