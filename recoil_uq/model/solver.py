"""Batched time integration of the three-mass recoil model (model-spec §5-6).

One call advances every sample of a batch together: each state variable is a numpy array
over samples and the time loop is the only Python loop.

Integrator
----------
The stiff part of the model is linear: the riser springs ``Kr`` and the tensioner spring.
In the mass-normalised modes of ``(K, M)`` it is three harmonic oscillators, which are
advanced exactly. The rest (heave forcing, nonlinear DAT remainder, drag, mud forces) enters
through the exponential Runge-Kutta scheme ETDRK4 [2]_: the forcing over a step is the
quadratic through its stage values, and its response is integrated exactly against each
oscillator. So neither the step nor the error constant is set by the shortest natural
period, only by how fast the forcing changes. The mud column, which does not feel the
riser, takes classic RK4 steps in the same loop (ETDRK4 with no linear part) and hands its
stage forces to the riser stages.

References
----------
.. [1] Y. Wang, D. Gao, Ocean Engineering 189 (2019) 106406, doi:10.1016/j.oceaneng.2019.106406
.. [2] S. M. Cox, P. C. Matthews, "Exponential time differencing for stiff systems",
   J. Comput. Phys. 176 (2002) 430-455, doi:10.1006/jcph.2002.6995
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np
import xarray as xr

from recoil_uq.model.factors import FACTORS, physical_violations
from recoil_uq.model.extrema import ExtremumTracker, hermite_value
from recoil_uq.model.heave import GENERATOR, build_heave, resolve_heave_samples
from recoil_uq.model.metrics import METRICS, SCALAR_METRICS
from recoil_uq.model.options import DEFAULT_TIME_STEP, SolverOptions, rao_label
from recoil_uq.model.params import ParameterError, RecoilParameters, wang_gao_2019
from recoil_uq.model.physics.hydrodynamics import block_drag_coefficient, drag_force
from recoil_uq.model.physics.mud import MudColumn
from recoil_uq.model.physics.riser import riser_properties, stiffness_matrix
from recoil_uq.model.physics.tensioner import dat_force, dat_stiffness, linear_dat_stiffness
from recoil_uq._version import __version__

__all__ = ["simulate", "DEFAULT_TIME_STEP"]

#: Step of the mud column after the riser window, until it is empty [s].
MUD_TAIL_STEP = 1.0
#: A column still not empty by then is reported as a failed sample [s].
MAX_DISCHARGE_TIME = 1.0e5

#: Largest ω·h allowed for the part of the nonlinear gas spring that the explicit stages
#: carry (ω = sqrt(|k·K_DAT(xp) − Kt| / m1)); a sample beyond it is solved again with the
#: step divided by the power of two that brings it under, at most 2**MAX_REFINEMENTS (32,
#: 1.6 ms at the default step). Near stroke-out that stiffness grows without bound, so only
#: such samples pay for the small steps.
STIFFNESS_STEP_LIMIT = 0.3
MAX_REFINEMENTS = 5

#: Time series kept with ``keep_time_series=True``: name -> (dims, units, long_name).
_SERIES: dict[str, tuple[tuple[str, ...], str, str]] = {
    "clearance": (("sample", "time"), "m", "clearance LMRP-BOP"),
    "piston_displacement": (("sample", "time"), "m", "tensioner piston displacement xp"),
    "mud_length": (("sample", "time"), "m", "mud column length Lm"),
    "mud_velocity": (("sample", "time"), "m/s", "mud column velocity (downward)"),
    "wall_friction": (("sample", "time"), "N", "seawater and mud friction on the riser wall Ff"),
    "block_displacement": (("sample", "block", "time"), "m", "block displacement u from equilibrium"),
    "block_velocity": (("sample", "block", "time"), "m/s", "block velocity du/dt"),
    "heave": (("sample", "time"), "m", "vessel heave at the tensioner x0"),
}
#: Heave components kept with ``keep_heave_components=True`` (realisation time, §3.6).
_COMPONENTS: dict[str, tuple[str, str]] = {
    "component_frequency": ("rad/s", "heave component frequency omega_k"),
    "component_amplitude": ("m", "heave component amplitude c_k (after the RAO)"),
    "component_phase": ("rad", "heave component phase psi_k at realisation time 0"),
}


@dataclass(frozen=True)
class _Options:
    """The run settings the integrator reads, resolved from :class:`SolverOptions`."""

    duration: float
    time_step: float
    steps: int
    nonlinear_dat: bool
    drag: bool
    mud_friction: str
    friction_sign: float
    frontal_sign: float
    collision_margin: float
    keep_time_series: bool
    given: SolverOptions

    @classmethod
    def of(cls, given: SolverOptions) -> "_Options":
        return cls(given.duration, given.step, given.steps, given.dat_model == "nonlinear",
                   given.drag, given.mud_friction, given.mud_friction_sign,
                   given.frontal_force_sign, given.collision_margin, given.keep_time_series,
                   given)


def simulate(samples, *, duration: float | None = None, time_step: float | None = None,
             dat_model: str = "linear", drag: bool = True, mud_friction: str = "printed",
             mud_friction_sign: float = -1.0, frontal_force_sign: float = -1.0,
             collision_margin: float = 0.0, keep_time_series: bool = False,
             parameters: RecoilParameters | Mapping[str, float] | None = None,
             heave: str | None = None, wave_spectrum="jonswap",
             spectrum_normalisation: str = "dnv", rao="sdof", wave_components: int = 256,
             frequency_band=(0.5, 4.0), component_amplitudes: str = "rayleigh",
             heave_components=None, keep_heave_components: bool = False) -> xr.Dataset:
    """Recoil response of a batch of samples after an emergency disconnection.

    Parameters
    ----------
    samples : pandas.DataFrame or mapping of factor name to array
        Study factors per sample (model-spec §7): ``phase_deg`` [deg], ``water_depth`` [m],
        ``heave_amplitude`` [m], ``heave_frequency`` [rad/s], ``dat_stiffness_factor`` [-],
        ``riser_outer_diameter`` [m], ``riser_wall_thickness`` [m]. A missing factor takes
        the base case; an unknown name raises ValueError.
    duration : float, optional
        Simulated time after disconnection [s]; default :data:`DEFAULT_DURATION` (30 s).
    time_step : float, optional
        Integration step [s]; default :data:`DEFAULT_TIME_STEP`. Rounded down so that a
        whole number of steps spans ``duration``.
    dat_model : {"linear", "nonlinear"}
        Tensioner as the spring ``Kt`` of Sec. 4.4.5, or the gas-spring force law Eq. (3).
    drag : bool
        Hydrodynamic drag on the blocks (Eq. 8).
    mud_friction : {"printed", "darcy"}
        Annulus pressure drop as printed (A-2) or the textbook Darcy-Weisbach form.
    mud_friction_sign, frontal_force_sign : {-1, 0, 1}
        Sign of the riser-wall friction ``Ff/3`` on each block and of the frontal force
        ``Fend`` on the LMRP block; -1 is downward, 0 switches the force off.
    collision_margin : float
        ``collision`` is true where the minimum clearance falls below this [m].
    keep_time_series : bool
        Also return ``clearance(sample, time)`` and the other time series.
    parameters : RecoilParameters or mapping, optional
        The parameter set (default :data:`~recoil_uq.params.wang_gao_2019`), or a mapping
        of field overrides applied to it.
    heave : {"regular", "irregular"}, optional
        ``"regular"`` (default): ``A sin(ωt + φ)`` from ``heave_amplitude``,
        ``heave_frequency``, ``phase_deg``. ``"irregular"``: a sea state (seastate-spec
        §3), from the factors ``significant_wave_height`` [m], ``peak_period`` [s],
        ``peak_enhancement``, ``wave_seed`` and ``disconnect_time`` [s]; every sample its own
        sea state, seed and instant. The default duration is then 90 s.
    wave_spectrum : "jonswap" or SpectrumTable
        JONSWAP (DNV-RP-C205 form, §1.1) or a table (§1.2; no ``peak_period`` or
        ``peak_enhancement`` then, ``significant_wave_height`` scales it when given).
    spectrum_normalisation : {"dnv", "exact"}
        JONSWAP ``A_γ = 1 − 0.287 ln γ``, or the exact ``m0 = Hs²/16``.
    rao : str, HeaveRAO, SdofRAO or mapping
        Heave RAO at the moonpool (§2): "sdof" (Tn 10 s, ζ 0.5), "unity",
        "generic_drillship_head", "generic_drillship_beam", a table or an SdofRAO.
    wave_components : int
        N components, in [1, 4096].
    frequency_band : (float, float)
        Band ``(b_lo, b_hi)`` as multiples of the peak frequency.
    component_amplitudes : {"rayleigh", "deterministic"}
        Rayleigh-distributed amplitudes (Eq. 3.4) or ``c_k = c̄_k``.
    heave_components : HeaveComponents, optional
        Explicit realisation-time components, (K,) shared or (n_samples, K) (§3.6); imply
        ``heave="irregular"`` and replace the spectrum factors (not ``disconnect_time``).
    keep_heave_components : bool
        Also return ``component_frequency`` [rad/s], ``component_amplitude`` [m] and
        ``component_phase`` [rad] (sample, component), in realisation time.

    Returns
    -------
    xarray.Dataset
        Dimension ``sample`` (and ``mode``, ``time``); the factors as coordinates; the
        metrics of :data:`recoil_uq.model.metrics.METRICS`, ``natural_period``, ``collision`` and ``status``
        ("ok" or the reason a sample could not be solved; its metrics are then NaN).
        ``min_clearance`` is the fall-back minimum: the clearance starts at 0 and rises, so
        the minimum is sought from the first time the LMRP stops rising (the clearance at
        the end if it never does); ``collision`` compares it with ``collision_margin``.
    """
    parameters = _resolve_parameters(parameters)
    if heave is None:
        heave = "regular" if heave_components is None else "irregular"
    given = SolverOptions(duration=duration, time_step=time_step, dat_model=dat_model,
                          drag=drag, mud_friction=mud_friction,
                          mud_friction_sign=mud_friction_sign,
                          frontal_force_sign=frontal_force_sign,
                          collision_margin=collision_margin, keep_time_series=keep_time_series,
                          heave=heave, wave_spectrum=wave_spectrum,
                          spectrum_normalisation=spectrum_normalisation, rao=rao,
                          wave_components=wave_components, frequency_band=frequency_band,
                          component_amplitudes=component_amplitudes,
                          keep_heave_components=keep_heave_components)
    options = _Options.of(given)
    base_stiffness = (dat_stiffness(0.0, parameters) if options.nonlinear_dat
                      else linear_dat_stiffness(parameters))
    factors = resolve_heave_samples(samples, parameters, given, heave_components)
    status = physical_violations(factors, parameters)
    valid = np.flatnonzero(status == "")
    explicit = None if heave_components is None else heave_components.subset(valid)
    batch = _Batch.build({k: v[valid] for k, v in factors.items()}, parameters,
                         float(base_stiffness), options, explicit)
    outputs, series = _integrate(batch, parameters, options)
    _refine_stiff_samples(batch, outputs, series, parameters, options)
    _flag_non_finite(outputs)
    outputs.update(batch.heave.summary())      # properties of the input: not flagged above
    status[valid] = outputs.pop("status")
    if options.given.keep_heave_components:
        components = batch.heave.components()
        series.update(component_frequency=components.frequency,
                      component_amplitude=components.amplitude, component_phase=components.phase)
    return _to_dataset(factors, valid, outputs, series, status, options, parameters)


def _resolve_parameters(parameters) -> RecoilParameters:
    if parameters is None:
        return wang_gao_2019
    if isinstance(parameters, RecoilParameters):
        return parameters
    if isinstance(parameters, Mapping):
        return wang_gao_2019.replace(**dict(parameters))
    raise ParameterError("parameters must be a RecoilParameters, a mapping of overrides or "
                         f"None, got {type(parameters).__name__}")


@dataclass(frozen=True)
class _Batch:
    """Per-sample constants of the integration, arrays over the valid samples."""

    size: int
    elongation: np.ndarray        # ΔL [m]
    masses: np.ndarray            # (3, n) [kg]
    top_stiffness: np.ndarray     # Kt, linear part of the tensioner [N/m]
    dat_factor: np.ndarray        # k_factor [-]
    frequencies: np.ndarray       # ω_k of the modes, (3, n) ascending [rad/s]
    modes: np.ndarray             # Φ[i, k, n]: u_i = Σ_k Φ_ik q_k, Φᵀ M Φ = I
    heave: object                 # RegularHeave or IrregularHeave (recoil_uq.model.heave)
    drag_coefficient: np.ndarray  # c of Eq. (8) per block [N s²/m²]
    mud: MudColumn                # one column per distinct (depth, inner diameter)
    mud_index: np.ndarray         # the column of each sample

    @classmethod
    def build(cls, factors: dict[str, np.ndarray], parameters: RecoilParameters,
              base_stiffness: float, options: _Options, components=None) -> "_Batch":
        depth = factors["water_depth"]
        outer = factors["riser_outer_diameter"]
        inner = outer - 2.0 * factors["riser_wall_thickness"]
        riser = riser_properties(depth, outer, inner, parameters)
        dat_factor = factors["dat_stiffness_factor"]
        top = dat_factor * base_stiffness
        frequencies, modes = _modes(stiffness_matrix(top, riser.spring_stiffness), riser.block_masses)
        drag = (block_drag_coefficient(depth, outer, parameters.seawater_density,
                                       parameters.tangential_drag_coefficient)
                if options.drag else np.zeros_like(depth))
        # Sweeps, grids and Morris designs share few mud columns: drain each one once.
        columns, mud_index = np.unique(np.stack([depth, inner]), axis=1, return_inverse=True)
        if columns.shape[1] == depth.size:               # nothing shared: keep sample order
            columns, mud_index = np.stack([depth, inner]), np.arange(depth.size)
        mud = MudColumn.build(columns[0], columns[1], parameters, options.mud_friction)
        return cls(depth.size, riser.static_elongation, riser.block_masses, top, dat_factor,
                   frequencies, modes, build_heave(factors, options.given, components), drag,
                   mud, mud_index.ravel())


def _subset(batch: _Batch, index) -> _Batch:
    """The constants of the samples ``index`` only."""
    fields = {name: value[..., index] for name, value in batch.__dict__.items()
              if isinstance(value, np.ndarray) and name != "mud_index"}
    columns, mud_index = np.unique(batch.mud_index[index], return_inverse=True)
    if columns.size == len(index):
        columns, mud_index = batch.mud_index[index], np.arange(len(index))
    return _Batch(size=len(index), mud=batch.mud.subset(columns), mud_index=mud_index,
                  heave=batch.heave.subset(index), **fields)


def _modes(stiffness: np.ndarray, masses: np.ndarray):
    """Natural frequencies (3, n) and mass-normalised mode shapes Φ (3, 3, n) of (K, M).

    With ``D = M^(-1/2)``, ``D K D = Q Λ Qᵀ`` (batched symmetric eigensolver) and ``Φ = D Q``.
    """
    scale = 1.0 / np.sqrt(masses.T)                                 # (n, 3)
    symmetric = stiffness * scale[:, :, None] * scale[:, None, :]
    eigenvalues, vectors = np.linalg.eigh(symmetric)               # ascending
    modes = vectors * scale[:, :, None]
    return np.sqrt(eigenvalues).T, np.ascontiguousarray(modes.transpose(1, 2, 0))


class _Forcing:
    """Modal forcing g = Φᵀ f(t, u, u̇) of everything that is not the linear spring chain."""

    def __init__(self, batch: _Batch, parameters: RecoilParameters, options: _Options):
        self.batch = batch
        self.parameters = parameters
        modes = batch.modes
        self.on_top = modes[0]                                        # Φᵀ e1, (3, n)
        self.on_friction = options.friction_sign / 3.0 * (modes[0] + modes[1] + modes[2])
        self.on_frontal = options.frontal_sign * modes[2]
        self.drag = options.drag
        self.nonlinear = options.nonlinear_dat
        self.preload = float(dat_force(0.0, parameters))
        p = parameters
        # Failure when a gas volume is not positive: xp outside (low, high) [m].
        self.stroke_low = -p.rod_end_volume / p.rod_end_area
        self.stroke_high = p.rear_end_volume / p.rear_end_area
        self.failed_at = np.full(batch.size, np.nan)
        self.failed_high = np.zeros(batch.size, dtype=bool)
        self.stiffness_ratio = np.zeros(batch.size)     # max sqrt(|K_DAT·k − Kt| / m1) [rad/s]

    def top_force(self, t: float, q, x0, step_end: bool):
        """Tensioner force on block 1 beyond the linear spring ``−Kt·u1`` of the chain [N].

        A stroke-out is judged on the solution at step ends (``step_end``), not on the
        predictions of the inner stages, which may overshoot where the step is too coarse
        for the gas spring (those samples are solved again, see simulate).
        """
        b = self.batch
        if not self.nonlinear:
            return b.top_stiffness * x0                       # F_top = −Kt (u1 − x0)
        u1 = _dot(self.on_top, q)
        xp = u1 - x0
        if step_end:
            self._check_stroke(t, xp)
        xp = np.clip(xp, 0.999 * self.stroke_low, 0.999 * self.stroke_high)
        # How stiff the part of the gas spring left to the explicit stages is, per step:
        # near stroke-out it grows without bound and the step must follow (see simulate).
        excess = np.abs(b.dat_factor * dat_stiffness(xp, self.parameters) - b.top_stiffness)
        np.maximum(self.stiffness_ratio, np.sqrt(excess / b.masses[0]), out=self.stiffness_ratio)
        return b.dat_factor * (dat_force(xp, self.parameters) - self.preload) + b.top_stiffness * u1

    def _check_stroke(self, t: float, xp) -> None:
        out = ((xp <= self.stroke_low) | (xp >= self.stroke_high)) & np.isnan(self.failed_at)
        if out.any():
            self.failed_at[out] = t
            self.failed_high[out] = xp[out] >= self.stroke_high

    def __call__(self, t: float, q, p, friction, frontal, x0, step_end: bool = False):
        g = self.on_top * self.top_force(t, q, x0, step_end) + self.on_friction * friction \
            + self.on_frontal * frontal
        if self.drag:
            velocity = _apply(self.batch.modes, p)
            g += _project(self.batch.modes, drag_force(velocity, self.batch.drag_coefficient))
        return g


# Sums over the three blocks or modes written out, so that each sample's arithmetic is the
# same whatever the batch around it (numpy's einsum may regroup terms by array length).
def _dot(a, b):
    """Σ_k a_k·b_k over the leading axis of two (3, n) arrays."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _apply(modes, q):
    """Physical from modal coordinates: u_i = Σ_k Φ_ik q_k, (3, n)."""
    return modes[:, 0] * q[0] + modes[:, 1] * q[1] + modes[:, 2] * q[2]


def _project(modes, f):
    """Modal from physical forces: g_k = Σ_i Φ_ik f_i, (3, n)."""
    return modes[0] * f[0] + modes[1] * f[1] + modes[2] * f[2]


def _integrate(batch: _Batch, parameters: RecoilParameters, options: _Options):
    """Advance all samples over the duration; return per-sample outputs and time series."""
    n, h, half = batch.size, options.time_step, 0.5 * options.time_step
    w = batch.frequencies
    full, mid = _Propagator(w, h), _Propagator(w, half)
    forcing = _Forcing(batch, parameters, options)
    lmrp, top = batch.modes[2], batch.modes[0]

    u0 = np.stack([np.zeros(n), -0.5 * batch.elongation, -batch.elongation])   # Eq. (18)
    q = _project(batch.modes, batch.masses * u0)
    p = np.zeros_like(q)
    mud_length, mud_velocity = batch.mud.length.copy(), np.zeros(batch.mud.length.size)
    discharge = np.full(batch.mud.length.size, np.nan)
    column = batch.mud_index
    shared = batch.mud.length.size < n                 # else column maps sample i to i

    def mud_advance(length, velocity):
        """A mud RK4 step; its stage forces (riser-wall friction, frontal) per sample."""
        new_length, new_velocity, friction, frontal = batch.mud.rk4_step(length, velocity, h)
        if shared:
            friction, frontal = [f[column] for f in friction], [f[column] for f in frontal]
        return new_length, new_velocity, friction, frontal

    # Clearance (its minimum is the fall-back, after the LMRP first stops rising), piston
    # displacement, LMRP velocity, heave; fed at every half step (the step end and the dense
    # output at mid-step), so fast modes are sampled finely enough for the Hermite search.
    trackers = [ExtremumTracker(n, half, min_after_first_peak=True), ExtremumTracker(n, half),
                ExtremumTracker(n, half), ExtremumTracker(n, half)]
    series: dict[str, list] = {k: [] for k in _SERIES}

    def track(q, p, g, x0, dx0):
        clearance = batch.elongation + _dot(lmrp, q)
        velocity = _dot(lmrp, p)
        trackers[0].add(clearance, velocity)
        trackers[1].add(_dot(top, q) - x0, _dot(top, p) - dx0)
        trackers[2].add(velocity, _dot(lmrp, g - w * w * q))
        trackers[3].add(x0, dx0)
        return clearance

    def record(q, p, g, x0, dx0, friction):
        clearance = track(q, p, g, x0, dx0)
        if options.keep_time_series:
            piston = _dot(top, q) - x0
            blocks = (_apply(batch.modes, q), _apply(batch.modes, p))
            mud = (mud_length[column], mud_velocity[column], friction)
            for key, value in zip(series, (clearance, piston) + mud + blocks + (x0,)):
                series[key].append(value)
        return clearance

    mud_step = mud_advance(mud_length, mud_velocity)
    heave = batch.heave.steps(half)
    x0, dx0 = next(heave)
    g1 = forcing(0.0, q, p, mud_step[2][0], mud_step[3][0], x0, step_end=True)
    record(q, p, g1, x0, dx0, mud_step[2][0])
    with np.errstate(over="ignore", invalid="ignore"):
        for step in range(options.steps):
            t = step * h
            _, _, friction, frontal = mud_step
            # ETDRK4 stages (Cox & Matthews): E(τ) rotates each mode exactly and the forcing
            # enters through the exact response of the oscillator to it, (P1, V1)·g.
            q_half, p_half = mid(q, p)                               # E(h/2) y_n
            x0_mid, dx0_mid = next(heave)
            q_a, p_a = q_half + mid.p1 * g1, p_half + mid.v1 * g1
            g2 = forcing(t + half, q_a, p_a, friction[1], frontal[1], x0_mid)
            g3 = forcing(t + half, q_half + mid.p1 * g2, p_half + mid.v1 * g2, friction[2],
                         frontal[2], x0_mid)
            q_c, p_c = mid(q_a, p_a)
            kick = 2.0 * g3 - g1
            x0, dx0 = next(heave)
            g4 = forcing(t + h, q_c + mid.p1 * kick, p_c + mid.v1 * kick, friction[3],
                         frontal[3], x0)
            g23 = g2 + g3
            # Dense output at mid-step: the same quadrature of the forcing up to h/2.
            track(q_half + mid.dense_p[0] * g1 + mid.dense_p[1] * g23 + mid.dense_p[2] * g4,
                  p_half + mid.dense_v[0] * g1 + mid.dense_v[1] * g23 + mid.dense_v[2] * g4,
                  0.5 * g23, x0_mid, dx0_mid)
            q_full, p_full = full(q, p)                              # E(h) y_n
            q = q_full + full.step_p[0] * g1 + full.step_p[1] * g23 + full.step_p[2] * g4
            p = p_full + full.step_v[0] * g1 + full.step_v[1] * g23 + full.step_v[2] * g4

            mud_length, mud_velocity = _empty_columns(mud_step, mud_length, mud_velocity,
                                                      discharge, t, h)
            mud_step = mud_advance(mud_length, mud_velocity)
            g1 = forcing(t + h, q, p, mud_step[2][0], mud_step[3][0], x0, step_end=True)
            clearance = record(q, p, g1, x0, dx0, mud_step[2][0])
        # A sample that diverged (it is flagged in its status) must not warn here either.
        clear, piston, speed, vessel = (tr.finish() for tr in trackers)

    _drain_tail(batch.mud, mud_length, mud_velocity, discharge, options.duration)
    outputs = {
        "max_clearance": clear.max_value, "time_of_max_clearance": clear.max_time,
        "min_clearance": clear.min_value, "time_of_min_clearance": clear.min_time,
        "final_clearance": clearance,
        "static_elongation": batch.elongation,
        "discharge_time": discharge[column],
        "max_piston_displacement": np.maximum(piston.max_value, -piston.min_value),
        "max_lmrp_velocity": np.maximum(speed.max_value, -speed.min_value),
        "max_heave": np.maximum(vessel.max_value, -vessel.min_value),
        "tensioner_stiffness": batch.top_stiffness,
        "natural_period": (2.0 * np.pi / w).T,
        "stiffness_ratio": forcing.stiffness_ratio,
        "status": _status(forcing, discharge[column]),
    }
    return outputs, {k: np.stack(v, axis=-1) for k, v in series.items() if v}


def _flag_non_finite(outputs) -> None:
    """Last guard: an "ok" sample whose metrics are not all finite is reported, not returned."""
    for name in (name for name in SCALAR_METRICS if name in outputs):
        bad = np.flatnonzero(~np.isfinite(outputs[name]) & (outputs["status"] == "ok"))
        for i in bad:
            outputs["status"][i] = (f"numerical failure: {name} is {outputs[name][i]} (the "
                                    "sample is beyond what the model can integrate)")


def _refine_stiff_samples(batch, outputs, series, parameters, options: _Options) -> None:
    """Solve again, with smaller steps, the samples whose gas spring outran the step.

    A sample whose measured ω·h exceeded STIFFNESS_STEP_LIMIT is redone once with the step
    divided by the power of two that brings it under the limit (at most 2**MAX_REFINEMENTS);
    beyond that it is reported as unresolved. Which samples are redone depends on each
    sample alone, so a batch still gives the same numbers as its samples solved one by one.
    Updates ``outputs`` and ``series`` in place.
    """
    excess = outputs["stiffness_ratio"] * options.time_step / STIFFNESS_STEP_LIMIT
    excess[(outputs["status"] != "ok") | ~np.isfinite(excess)] = 1.0   # stroked out: no refining
    levels = np.minimum(np.ceil(np.log2(np.maximum(excess, 1.0))), MAX_REFINEMENTS).astype(int)
    for level in np.unique(levels[levels > 0]):
        pending = np.flatnonzero(levels == level)
        factor = 2**int(level)
        fine = dataclasses.replace(options, time_step=options.time_step / factor,
                                   steps=options.steps * factor)
        redo, redo_series = _integrate(_subset(batch, pending), parameters, fine)
        for name, values in redo.items():
            outputs[name][pending] = values
        for name, values in redo_series.items():
            series[name][..., pending, :] = values[..., ::factor]
        unresolved = pending[redo["stiffness_ratio"] * fine.time_step > 2 * STIFFNESS_STEP_LIMIT]
        for i in unresolved[outputs["status"][unresolved] == "ok"]:
            outputs["status"][i] = (
                f"unresolved: the nonlinear DAT near stroke-out is too stiff for time_step "
                f"{fine.time_step:.3g} s; solve this sample with a smaller time_step")


class _Propagator:
    """Exact flow of the modal oscillators q̈ + ω²q = g over a time τ, for the ETDRK4 step.

    ``E(τ)`` (:meth:`__call__`) is the free flow. The forcing enters through
    ``τ·φ_j(iωτ)``, the response at τ of an oscillator at rest to the forcing
    ``(s/τ)^(j-1)/(j-1)!``: its position part ``Im(τ·φ_j)/ω`` and velocity part ``Re(τ·φ_j)``.
    ``p1, v1`` are those of j = 1 (constant forcing, the stages). With the forcing over a
    step of length 2τ (or τ) taken as the quadratic through the stage forces
    ``g1`` (start), ``(g2 + g3)/2`` (middle) and ``g4`` (end), ``dense_p/v`` weigh
    ``(g1, g2 + g3, g4)`` for the state at τ in a step of 2τ, and ``step_p/v`` for the state at
    the end of a step of τ (the ETDRK4 update).
    """

    def __init__(self, frequencies, tau: float):
        angle = frequencies * tau
        self.cos, sin = np.cos(angle), np.sin(angle)
        self.sin_over_w, self.w_sin = sin / frequencies, frequencies * sin
        responses = [tau * phi for phi in _phi_functions(angle)]
        (self.p1, p2, p3), (self.v1, v2, v3) = ([r.imag / frequencies for r in responses],
                                                [r.real for r in responses])
        # Quadratic g(θ) = g1 + (2(g2+g3) − 3g1 − g4)·θ + 2(g1 − (g2+g3) + g4)·θ², θ = s/step;
        # its exact response is τ·Σ_j (j−1)!·θ^(j−1)·φ_j times the j-th coefficient.
        self.dense_p = (self.p1 - 1.5 * p2 + p3, p2 - p3, p3 - 0.5 * p2)
        self.dense_v = (self.v1 - 1.5 * v2 + v3, v2 - v3, v3 - 0.5 * v2)
        self.step_p = (self.p1 - 3.0 * p2 + 4.0 * p3, 2.0 * p2 - 4.0 * p3, 4.0 * p3 - p2)
        self.step_v = (self.v1 - 3.0 * v2 + 4.0 * v3, 2.0 * v2 - 4.0 * v3, 4.0 * v3 - v2)

    def __call__(self, q, p):
        return self.cos * q + self.sin_over_w * p, self.cos * p - self.w_sin * q


def _phi_functions(x, series_terms: int = 24):
    """``φ_j(i·x)`` for j = 1, 2, 3 (complex), with ``φ_j(z) = Σ_k z^k/(k+j)!``.

    The recurrence ``φ_j = (φ_(j-1) − 1/(j−1)!)/z`` from ``φ_0 = e^z`` cancels for small
    |z|, so there (|x| < 1) the series is summed instead.
    """
    z = 1j * np.asarray(x, dtype=float)
    small = np.abs(z) < 1.0
    z_small, z_large = np.where(small, z, 0.0), np.where(small, 1.0, z)
    recurrence, out = np.exp(z_large), []
    for j in range(1, 4):
        recurrence = (recurrence - 1.0 / math.factorial(j - 1)) / z_large
        series = sum(z_small**k / math.factorial(k + j) for k in range(series_terms))
        out.append(np.where(small, series, recurrence))
    return out


def _empty_columns(mud_step, old_length, old_velocity, discharge, t, h):
    """Take the mud step; where a column empties within it, stop it and record the time."""
    length, velocity = mud_step[0], mud_step[1]
    crossed = np.flatnonzero((length <= 0.0) & (old_length > 0.0))
    if crossed.size:
        discharge[crossed] = t + h * _zero_crossing(old_length[crossed], -old_velocity[crossed],
                                                    length[crossed], -velocity[crossed], h)
    emptied = length <= 0.0
    return np.where(emptied, 0.0, length), np.where(emptied, 0.0, velocity)


def _zero_crossing(y0, m0, y1, m1, h, iterations: int = 8):
    """Fraction of the step where the Hermite cubic from y0 > 0 to y1 <= 0 crosses zero.

    Newton from the chord's root, kept inside [0, 1]; the column length falls
    monotonically through a step, so a few iterations reach round-off.
    """
    s = np.clip(y0 / (y0 - y1), 0.0, 1.0)
    for _ in range(iterations):
        value = hermite_value(y0, m0, y1, m1, h, s)
        slope = ((6 * s * s - 6 * s) * (y0 - y1) + (3 * s * s - 4 * s + 1) * h * m0
                 + (3 * s * s - 2 * s) * h * m1)
        s = np.clip(s - value / np.where(slope < 0.0, slope, -1e-300), 0.0, 1.0)
    return s


def _drain_tail(mud: MudColumn, length, velocity, discharge, start: float) -> None:
    """Continue the columns that outlast the riser window until they are empty.

    The column does not depend on the riser, so this loop carries only the mud and drops
    emptied samples as it goes. Fills ``discharge`` in place.
    """
    length, velocity = length.copy(), velocity.copy()
    active = np.flatnonzero(np.isnan(discharge) & (length > 0.0))
    t = start
    while active.size and t < MAX_DISCHARGE_TIME:
        column = mud.subset(active)
        lm, v, done = length[active], velocity[active], discharge[active]
        for _ in range(64):
            step = column.rk4_step(lm, v, MUD_TAIL_STEP)
            lm, v = _empty_columns(step, lm, v, done, t, MUD_TAIL_STEP)
            t += MUD_TAIL_STEP
            if not np.isnan(done).any():
                break
        discharge[active] = done
        length[active], velocity[active] = lm, v
        active = active[np.isnan(done)]


def _status(forcing: _Forcing, discharge) -> np.ndarray:
    status = np.full(forcing.batch.size, "ok", dtype=object)
    for i in np.flatnonzero(~np.isnan(forcing.failed_at)):
        end, limit = (("rear", forcing.stroke_high) if forcing.failed_high[i]
                      else ("rod", forcing.stroke_low))
        status[i] = (f"nonlinear DAT: {end}-end gas volume emptied at t = "
                     f"{forcing.failed_at[i]:.3f} s (piston displacement reached {limit:.3f} m)")
    for i in np.flatnonzero(np.isnan(discharge) & (status == "ok")):
        status[i] = f"mud column not empty after {MAX_DISCHARGE_TIME:g} s"
    return status


def _to_dataset(factors, valid, outputs, series, status, options: _Options,
                parameters: RecoilParameters) -> xr.Dataset:

    n = status.size
    ok = np.zeros(n, dtype=bool)
    ok[valid] = True
    ok &= status == "ok"
    keep = ok[valid]                       # among the integrated samples, the successful ones

    def full(values, trailing=()):
        out = np.full((n,) + trailing, np.nan)
        out[valid] = values
        out[~ok] = np.nan
        return out

    def attrs(name):
        return {"units": METRICS[name].unit, "long_name": METRICS[name].long_name}

    data = {name: ("sample", full(outputs[name]), attrs(name)) for name in SCALAR_METRICS}
    data["natural_period"] = (("sample", "mode"), full(outputs["natural_period"], (3,)),
                              attrs("natural_period"))
    collision = np.zeros(n, dtype=bool)
    collision[ok] = data["min_clearance"][1][ok] < options.collision_margin
    data["collision"] = ("sample", collision,
                         {"units": "1", "long_name": f"minimum clearance below "
                          f"{options.collision_margin:g} m (collision)"})
    data["status"] = ("sample", status.astype(str), {"long_name": "ok, or why the sample failed"})
    coords = {"sample": np.arange(n), "mode": [1, 2, 3]}
    for name in factors:
        factor = FACTORS[name]
        coords[name] = ("sample", factors[name], {"units": factor.unit, "long_name": factor.long_name})
    for name, (units, long_name) in _COMPONENTS.items():
        if name in series:
            values = series.pop(name)
            arr = np.full((n, values.shape[1]), np.nan)
            arr[valid[keep]] = values[keep]
            data[name] = (("sample", "component"), arr, {"units": units, "long_name": long_name})
    if series:
        time = np.arange(options.steps + 1) * options.time_step
        coords["time"] = ("time", time, {"units": "s", "long_name": "time after disconnection"})
        coords["block"] = ("block", [1, 2, 3], {"long_name": "mass block (1 top, 3 LMRP end)"})
        for name, values in series.items():
            dims, units, long_name = _SERIES[name]
            values = np.moveaxis(values, -2, 0)          # sample first: (n, [block,] time)
            arr = np.full((n,) + values.shape[1:], np.nan)
            arr[valid[keep]] = values[keep]
            data[name] = (dims, arr, {"units": units, "long_name": long_name})
    attrs = {"model": "Wang & Gao (2019) three-mass recoil model, model-spec reading",
             "recoil_uq_version": __version__, "duration": options.duration,
             "time_step": options.time_step, "dat_model": "nonlinear" if options.nonlinear_dat else "linear",
             "drag": int(options.drag), "mud_friction": options.mud_friction,
             "mud_friction_sign": options.friction_sign, "frontal_force_sign": options.frontal_sign,
             "collision_margin": options.collision_margin,
             **_heave_attrs(options.given),
             "parameters": "; ".join(f"{k}={v!r}" for k, v in parameters.__dict__.items())}
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _heave_attrs(given: SolverOptions) -> dict:
    """The heave attributes of a dataset (seastate-spec §4.1)."""
    spectrum = given.wave_spectrum
    return {"heave": given.heave,
            "wave_spectrum": spectrum if isinstance(spectrum, str) else "table",
            "spectrum_normalisation": given.spectrum_normalisation, "rao": rao_label(given.rao),
            "wave_components": given.wave_components,
            "frequency_band": list(given.frequency_band),
            "component_amplitudes": given.component_amplitudes, "generator": GENERATOR}
