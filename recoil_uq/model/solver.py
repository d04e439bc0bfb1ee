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

from recoil_uq.model.factors import FACTORS, check_factor_scope, physical_violations
from recoil_uq.model.extrema import CrossingTracker, ExtremumTracker, hermite_zero_crossing
from recoil_uq.model.metrics import CHECKS, METRICS, metrics_of
from recoil_uq.model.heave import GENERATOR, build_heave, resolve_heave_samples
from recoil_uq.model.options import DEFAULT_TIME_STEP, OptionError, SolverOptions, rao_label
from recoil_uq.model.params import ParameterError, RecoilParameters, wang_gao_2019
from recoil_uq.model.physics.acceptance import acceptance
from recoil_uq.model.physics.anti_recoil import (closure, delivered_force, valve_coefficient,
                                                 valve_force)
from recoil_uq.model.physics.hydrodynamics import block_drag_coefficient, drag_force
from recoil_uq.model.physics.mud import MudColumn
from recoil_uq.model.physics.riser import inertia_masses, riser_properties, stiffness_matrix
from recoil_uq.model.physics.tension import (GasSpring, bore_area, connected_state,
                                             equilibrium_piston, gas_stiffness,
                                             reference_top_tension, rod_end_precharge, weights)
from recoil_uq.model.physics.tensioner import dat_force, dat_stiffness, linear_dat_stiffness
from recoil_uq._version import __version__

__all__ = ["simulate", "DEFAULT_TIME_STEP"]

#: Step of the mud column after the riser window, until it is empty [s].
MUD_TAIL_STEP = 1.0
#: A column still not empty by then is reported as a failed sample [s].
MAX_DISCHARGE_TIME = 1.0e5

#: Largest ω·h allowed for the part of the nonlinear gas spring that the explicit stages
#: carry (ω = sqrt(|k·K_DAT(xp) − Kt| / m1)), and the largest λ_v·h of the anti-recoil
#: valve (λ_v = 2·c_v·|ẋp|/m1, model-spec-engineering E11); a sample beyond it is solved again with the
#: step divided by the power of two that brings it under, at most 2**MAX_REFINEMENTS (32,
#: 1.6 ms at the default step). Near stroke-out that stiffness grows without bound, so only
#: such samples pay for the small steps.
STIFFNESS_STEP_LIMIT = 0.3
MAX_REFINEMENTS = 5

#: Time series kept with ``keep_time_series=True``: name -> (dims, units, long_name, scope).
_SERIES: dict[str, tuple[tuple[str, ...], str, str, str]] = {
    "clearance": (("sample", "time"), "m", "clearance LMRP-BOP", "both"),
    "piston_displacement": (("sample", "time"), "m", "tensioner piston displacement xp", "both"),
    "mud_length": (("sample", "time"), "m", "mud column length Lm", "both"),
    "mud_velocity": (("sample", "time"), "m/s", "mud column velocity (downward)", "both"),
    "wall_friction": (("sample", "time"), "N", "seawater and mud friction on the riser wall Ff",
                      "both"),
    "block_displacement": (("sample", "block", "time"), "m", "block displacement u", "both"),
    "block_velocity": (("sample", "block", "time"), "m/s", "block velocity du/dt", "both"),
    "tensioner_force": (("sample", "time"), "N", "delivered tensioner force F_T",
                        "force_balance"),
    "effective_tension": (("sample", "spring", "time"), "N", "effective tension T_eff of each "
                          "riser spring", "force_balance"),
    "heave": (("sample", "time"), "m", "vessel heave at the tensioner x0", "both"),
}
#: Heave components kept with ``keep_heave_components=True`` (realisation time, §3.6).
_COMPONENTS: dict[str, tuple[str, str]] = {
    "component_frequency": ("rad/s", "heave component frequency omega_k"),
    "component_amplitude": ("m", "heave component amplitude c_k (after the RAO)"),
    "component_phase": ("rad", "heave component phase psi_k at realisation time 0"),
}

#: The E4.4 default stroke limits of the paper's nonlinear law, as fractions of the gas
#: volumes that may be used: each volume keeps at least 10 % of its initial value.
PAPER_STROKE_FRACTION = 0.9
#: Depths of the two riser springs as fractions of L (E7.2).
SPRING_DEPTHS = (1.0 / 3.0, 2.0 / 3.0)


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
    force_balance: bool
    anti_recoil: bool
    both_ways: bool
    stroke_limits: tuple[float, float] | None
    given: SolverOptions

    @classmethod
    def of(cls, given: SolverOptions, parameters: RecoilParameters) -> "_Options":
        return cls(given.duration, given.step, given.steps, given.dat_model == "nonlinear",
                   given.drag, given.mud_friction, given.mud_friction_sign,
                   given.frontal_force_sign, given.collision_margin, given.keep_time_series,
                   given.force_balance, given.anti_recoil_on, given.ars_direction == "both",
                   _stroke_limits(given, parameters), given)


def _stroke_limits(given: SolverOptions, parameters: RecoilParameters):
    """The stroke limits (s_down, s_up) of E4.4 [m], or None (no stroke-out watched).

    Raises OptionError where a nonlinear law's limits leave a gas volume <= 0 (E3.2).
    """
    p = parameters
    limits = given.stroke_limits
    if limits is None:
        if given.force_balance:
            limits = (-8.0, 8.0)
        elif given.dat_model == "nonlinear":
            limits = (-PAPER_STROKE_FRACTION * p.rod_end_volume / p.rod_end_area,
                      PAPER_STROKE_FRACTION * p.rear_end_volume / p.rear_end_area)
    if limits is not None and given.dat_model == "nonlinear" and not (
            p.rod_end_volume + p.rod_end_area * limits[0] > 0.0
            and p.rear_end_volume - p.rear_end_area * limits[1] > 0.0):
        raise OptionError("stroke_limits", given.stroke_limits,
                          f"limits inside the gas volumes, ({-p.rod_end_volume / p.rod_end_area:.4g}, "
                          f"{p.rear_end_volume / p.rear_end_area:.4g}) m exclusive")
    return limits


def simulate(samples, *, duration: float | None = None, time_step: float | None = None,
             dat_model: str = "linear", drag: bool = True, mud_friction: str = "printed",
             mud_friction_sign: float = -1.0, frontal_force_sign: float = -1.0,
             collision_margin: float = 0.0, keep_time_series: bool = False,
             parameters: RecoilParameters | Mapping[str, float] | None = None,
             formulation: str = "wang_gao_2019", inertia: str | None = None,
             stroke_limits: tuple[float, float] | None = None,
             tension_basis: str | float | None = None,
             tensioner_stiffness: float | None = None,
             dynamic_tension_limit: float | None = None, anti_recoil: bool | None = None,
             ars_direction: str | None = None, clearance_margin: float | None = None,
             tensioner_force_limit: float | None = None,
             effective_tension_limit: float | None = None,
             lmrp_velocity_limit: float | None = None,
             heave: str | None = None, wave_spectrum="jonswap",
             spectrum_normalisation: str = "dnv", rao="sdof", wave_components: int = 256,
             frequency_band=(0.5, 4.0), component_amplitudes: str = "rayleigh",
             heave_components=None, keep_heave_components: bool = False) -> xr.Dataset:
    """Recoil response of a batch of samples after an emergency disconnection.

    Parameters
    ----------
    samples : pandas.DataFrame or mapping of factor name to array
        Study factors per sample (model-spec §7, model-spec-engineering E9.1):
        ``phase_deg`` [deg], ``water_depth`` [m], ``heave_amplitude`` [m],
        ``heave_frequency`` [rad/s], ``dat_stiffness_factor`` [-], ``riser_outer_diameter``
        [m], ``riser_wall_thickness`` [m], ``mud_density`` [kg/m³]; force balance only:
        ``top_tension_ratio`` [-] and, with the valve, ``ars_delay`` [s], ``ars_ramp_time``
        [s], ``ars_orifice_diameter`` [m]. A missing factor takes the base case; an unknown
        name, or a force-balance factor off its base value where the run cannot use it,
        raises ValueError.
    duration : float, optional
        Simulated time after disconnection [s]; default :data:`DEFAULT_DURATION` (30 s).
    time_step : float, optional
        Integration step [s]; default :data:`DEFAULT_TIME_STEP`. Rounded down so that a
        whole number of steps spans ``duration``.
    dat_model : {"linear", "nonlinear"}
        Tensioner as a linear spring or the gas-spring force law (Eq. 3; E3.2).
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
    formulation : {"wang_gao_2019", "force_balance"}
        The paper's displacement model (default, model-spec §5) or the engineering force
        balance (model-spec-engineering E1-E8).
    inertia : {"submerged", "dry", "dry_contents"}, optional
        Block inertia (E4.3); None: "submerged" for the paper, "dry" for the force balance.
    stroke_limits : (float, float), optional
        Piston stroke limits ``(s_down, s_up)`` [m] (E4.4); None: (−8, 8) m in force
        balance, the 10 %-volume limits for the paper's nonlinear law, none for its linear one.
    tension_basis : {"rp16q", "wang_gao_2019"} or float, optional
        Reference top tension (E2.2) [N if a number]; None: "rp16q". Force balance only, as
        are all the keywords below.
    tensioner_stiffness : float, optional
        Linear tensioner stiffness K0 [N/m] (E3.2); None: the gas-law tangent at the setting.
    dynamic_tension_limit : float, optional
        DTL [N] (E2.4); None: T_ref/0.9.
    anti_recoil : bool, optional
        The anti-recoil valve (E6); None: off.
    ars_direction : {"up", "both"}, optional
        Strokes the valve throttles (E6.3); None: "up".
    clearance_margin, tensioner_force_limit, effective_tension_limit, lmrp_velocity_limit : float, optional
        Limits of the acceptance checks (E8) [m, N, N, m/s]; None: 1 m, 0 N, 0 N, 5 m/s.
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
        metrics of :data:`recoil_uq.model.metrics.METRICS` of the formulation
        (:func:`~recoil_uq.model.metrics.metrics_of`), ``collision`` and ``status`` ("ok" or
        the reason a sample could not be solved; its metrics are then NaN). ``min_clearance``
        is the fall-back minimum: the clearance starts at 0 and rises, so the minimum is
        sought from the first time the LMRP stops rising (the clearance at the end if it
        never does). A stroke-out is an outcome, not a failure (E4.4).
    """
    parameters = _resolve_parameters(parameters)
    if heave is None:
        heave = "regular" if heave_components is None else "irregular"
    given = SolverOptions(duration=duration, time_step=time_step, dat_model=dat_model,
                          drag=drag, mud_friction=mud_friction,
                          mud_friction_sign=mud_friction_sign,
                          frontal_force_sign=frontal_force_sign,
                          collision_margin=collision_margin, keep_time_series=keep_time_series,
                          formulation=formulation, inertia=inertia, stroke_limits=stroke_limits,
                          tension_basis=tension_basis, tensioner_stiffness=tensioner_stiffness,
                          dynamic_tension_limit=dynamic_tension_limit, anti_recoil=anti_recoil,
                          ars_direction=ars_direction, clearance_margin=clearance_margin,
                          tensioner_force_limit=tensioner_force_limit,
                          effective_tension_limit=effective_tension_limit,
                          lmrp_velocity_limit=lmrp_velocity_limit, heave=heave,
                          wave_spectrum=wave_spectrum,
                          spectrum_normalisation=spectrum_normalisation, rao=rao,
                          wave_components=wave_components, frequency_band=frequency_band,
                          component_amplitudes=component_amplitudes,
                          keep_heave_components=keep_heave_components)
    options = _Options.of(given, parameters)
    factors = resolve_heave_samples(samples, parameters, given, heave_components)
    check_factor_scope(samples, options.force_balance, options.anti_recoil, parameters)
    status = physical_violations(factors, parameters)
    valid = np.flatnonzero(status == "")
    explicit = None if heave_components is None else heave_components.subset(valid)
    batch = _Batch.build({k: v[valid] for k, v in factors.items()}, parameters, options,
                         explicit)
    outputs, series = _integrate(batch, parameters, options)
    _refine_stiff_samples(batch, outputs, series, parameters, options)
    _flag_non_finite(outputs, options)
    outputs.update(batch.heave.summary())      # properties of the input: not flagged above
    if options.given.keep_heave_components:
        components = batch.heave.components()
        series.update(component_frequency=components.frequency,
                      component_amplitude=components.amplitude, component_phase=components.phase)
    if options.force_balance:
        outputs.update(_checks(outputs, options))
    status[valid] = outputs.pop("status")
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
    """Per-sample constants of the integration, arrays over the valid samples.

    Force-balance fields (E2-E6) hold zeros in the paper's formulation.
    """

    size: int
    elongation: np.ndarray        # clearance offset: ΔL (paper), −u_BOP (force balance) [m]
    masses: np.ndarray            # (3, n) [kg]
    top_stiffness: np.ndarray     # Kt or k·K0, the tensioner spring of the modes [N/m]
    dat_factor: np.ndarray        # k_factor [-]
    frequencies: np.ndarray       # ω_k of the modes, (3, n) ascending [rad/s]
    modes: np.ndarray             # Φ[i, k, n]: u_i = Σ_k Φ_ik q_k, Φᵀ M Φ = I
    heave: object                 # RegularHeave or IrregularHeave (recoil_uq.model.heave)
    drag_coefficient: np.ndarray  # c of Eq. (8) per block [N s²/m²]
    mud: MudColumn                # one column per distinct (depth, inner diameter, density)
    mud_index: np.ndarray         # the column of each sample
    initial_displacement: np.ndarray  # u(0), (3, n) [m]
    initial_velocity: np.ndarray      # u̇(0), (3, n) [m/s]
    initial_piston: np.ndarray    # xp(0) [m]
    stroke_low: np.ndarray        # s_down [m] (−inf: none)
    stroke_high: np.ndarray       # s_up [m] (+inf: none)
    weights: np.ndarray           # (W1, W2, W3), (3, n) [N]
    setting: np.ndarray           # T_set [N]
    precharge: np.ndarray         # p_h0 [Pa]
    riser_stiffness: np.ndarray   # Kr [N/m]
    bore_share: np.ndarray        # A_i / (Aa + Ain): contents force on the wall per A·Δp [-]
    valve: np.ndarray             # c_res [N s²/m²]
    valve_delay: np.ndarray       # t_d [s]
    valve_ramp: np.ndarray        # t_r [s]
    water_depth: np.ndarray       # L [m]
    fixed: dict                   # per-sample outputs known before integration (E2, E5, E7.4)

    @classmethod
    def build(cls, factors: dict[str, np.ndarray], parameters: RecoilParameters,
              options: _Options, components=None) -> "_Batch":
        p = parameters
        depth = factors["water_depth"]
        outer = factors["riser_outer_diameter"]
        inner = outer - 2.0 * factors["riser_wall_thickness"]
        density = factors["mud_density"]
        riser = riser_properties(depth, outer, inner, parameters)
        masses = inertia_masses(riser, depth, outer, inner, density, parameters,
                                options.given.resolved_inertia())
        dat_factor = factors["dat_stiffness_factor"]
        vessel = build_heave(factors, options.given, components)
        start = vessel.summary()
        heave, heave_rate = start["heave_at_disconnect"], start["heave_velocity_at_disconnect"]
        zeros = np.zeros_like(depth)
        low, high = options.stroke_limits or (-np.inf, np.inf)
        low, high = np.full_like(depth, low), np.full_like(depth, high)
        kr = riser.spring_stiffness
        if options.force_balance:
            engineering = _force_balance_constants(factors, riser, masses, inner, kr, heave,
                                                   heave_rate, low, high, parameters, options)
            top, elongation, initial_u, initial_v, initial_xp, weight, setting, precharge, \
                fixed = engineering
        else:
            base_stiffness = (dat_stiffness(0.0, parameters) if options.nonlinear_dat
                              else linear_dat_stiffness(parameters))
            top = dat_factor * float(base_stiffness)
            elongation = riser.static_elongation
            initial_u = np.stack([zeros, -0.5 * elongation, -elongation])     # Eq. (18)
            initial_v = np.zeros_like(initial_u)
            initial_xp, weight, setting, precharge, fixed = -heave, np.zeros_like(initial_u), \
                zeros, zeros, {}
        frequencies, modes = _modes(stiffness_matrix(top, kr), masses)
        drag = (block_drag_coefficient(depth, outer, p.seawater_density,
                                       p.tangential_drag_coefficient)
                if options.drag else np.zeros_like(depth))
        # Sweeps, grids and Morris designs share few mud columns: drain each one once.
        key = np.stack([depth, inner, density])
        columns, mud_index = np.unique(key, axis=1, return_inverse=True)
        if columns.shape[1] == depth.size:               # nothing shared: keep sample order
            columns, mud_index = key, np.arange(depth.size)
        mud_index = mud_index.ravel()
        mud = MudColumn.build(columns[0], columns[1], parameters, options.mud_friction,
                              mud_density=columns[2])
        anti = options.force_balance and options.anti_recoil
        valve = valve_coefficient(factors["ars_orifice_diameter"], p) if anti else zeros
        return cls(depth.size, elongation, masses, top, dat_factor, frequencies, modes,
                   vessel, drag, mud, mud_index, initial_u, initial_v,
                   initial_xp, low, high, weight, setting, precharge, kr,
                   bore_area(inner) / mud.area[mud_index], valve, factors["ars_delay"],
                   factors["ars_ramp_time"], depth, fixed)

    def spring(self, nonlinear: bool) -> GasSpring:
        """The force-balance tensioner spring of these samples (E3.2)."""
        return GasSpring(self.setting, self.top_stiffness, self.dat_factor, self.precharge,
                         self.stroke_low, self.stroke_high, nonlinear)


def _force_balance_constants(factors, riser, masses, inner, kr, heave, heave_rate, low, high,
                             parameters: RecoilParameters, options: _Options):
    """Setting, tensioner, connected initial state and the outputs known before integration."""
    p, given = parameters, options.given
    depth, density = factors["water_depth"], factors["mud_density"]
    weight = weights(riser.line_mass, p)
    reference = reference_top_tension(given.tension_basis or "rp16q", weight, density, inner,
                                      depth, riser.top_tension, p)
    setting = factors["top_tension_ratio"] * reference
    precharge = rod_end_precharge(setting, p)
    if given.tensioner_stiffness is not None:
        base = np.full_like(setting, given.tensioner_stiffness)
    else:
        base = gas_stiffness(0.0, precharge, p)
    top = factors["dat_stiffness_factor"] * base
    spring = GasSpring(setting, top, factors["dat_stiffness_factor"], precharge, low, high,
                       options.nonlinear_dat)
    state = connected_state(spring, weight, kr, heave, heave_rate, p)
    overpull = setting - weight.total
    equilibrium = equilibrium_piston(spring, weight, p)
    mud_term = (density - p.seawater_density) * p.gravity * bore_area(inner) * depth
    limit = given.dynamic_tension_limit
    fixed = {
        "top_tension": setting, "reference_top_tension": reference,
        "dynamic_tension_limit": reference / 0.9 if limit is None else np.full_like(setting, limit),
        "overpull": overpull, "release_force": state.tensioner_force - weight.total,
        "equilibrium_piston_displacement": equilibrium,
        "equilibrium_clearance": equilibrium + 2.0 * overpull / kr,
        "connected_effective_tension": state.tensioner_force - weight.line - mud_term,
    }
    return (top, -state.bop, state.displacement, state.velocity, state.piston, weight.blocks,
            setting, precharge, fixed)


def _subset(batch: _Batch, index) -> _Batch:
    """The constants of the samples ``index`` only."""
    fields = {name: value[..., index] for name, value in batch.__dict__.items()
              if isinstance(value, np.ndarray) and name != "mud_index"}
    columns, mud_index = np.unique(batch.mud_index[index], return_inverse=True)
    if columns.size == len(index):
        columns, mud_index = batch.mud_index[index], np.arange(len(index))
    fixed = {name: value[index] for name, value in batch.fixed.items()}
    return _Batch(size=len(index), mud=batch.mud.subset(columns), mud_index=mud_index,
                  heave=batch.heave.subset(index), fixed=fixed, **fields)


def _modes(stiffness: np.ndarray, masses: np.ndarray):
    """Natural frequencies (3, n) and mass-normalised mode shapes Φ (3, 3, n) of (K, M).

    With ``D = M^(-1/2)``, ``D K D = Q Λ Qᵀ`` (batched symmetric eigensolver) and ``Φ = D Q``.
    """
    scale = 1.0 / np.sqrt(masses.T)                                 # (n, 3)
    symmetric = stiffness * scale[:, :, None] * scale[:, None, :]
    eigenvalues, vectors = np.linalg.eigh(symmetric)               # ascending
    modes = vectors * scale[:, :, None]
    return np.sqrt(eigenvalues).T, np.ascontiguousarray(modes.transpose(1, 2, 0))


class _Tensioner:
    """The force-balance tensioner at one stage: gas spring, valve and floor (E3, E6).

    Attributes are per-sample arrays: ``rate`` ẋp, ``gas`` F_gas, ``stiffness`` −dF_gas/dxp,
    ``raw`` F_gas + F_v (before the floor), ``delivered`` F_T, and for the valve
    ``coefficient`` c_v(t), ``coefficient_rate`` ċ_v, ``unit_force``/``unit_slope`` F_v and
    dF_v/dẋp per unit c_v.
    """

    def __init__(self, batch: _Batch, spring: GasSpring, parameters, both_ways: bool, t,
                 u1, v1, x0, dx0):
        xp = u1 - x0
        self.rate = v1 - dx0
        self.gas, self.stiffness = spring.force_and_stiffness(xp, parameters)
        if batch.valve.any():
            schedule, schedule_rate = closure(t, batch.valve_delay, batch.valve_ramp)
            self.coefficient = batch.valve * schedule
            self.coefficient_rate = batch.valve * schedule_rate
            self.unit_force, self.unit_slope = valve_force(self.rate, 1.0, both_ways)
            self.raw = self.gas + self.coefficient * self.unit_force
        else:
            self.coefficient = None
            self.raw = self.gas
        self.delivered = delivered_force(self.raw)

    def rate_of_raw(self, acceleration_xp):
        """d(F_gas + F_v)/dt from ẍp [N/s] (E11)."""
        slope = -self.stiffness * self.rate
        if self.coefficient is not None:
            slope = slope + self.coefficient_rate * self.unit_force \
                + self.coefficient * self.unit_slope * acceleration_xp
        return slope

    def stiffness_rate(self, batch: _Batch):
        """max(ω of the gas spring beyond the modal one, λ_v of the valve) [1/s] (E11)."""
        floored = self.raw <= 0.0
        excess = np.where(floored, batch.top_stiffness, np.abs(self.stiffness - batch.top_stiffness))
        rate = np.sqrt(excess / batch.masses[0])
        if self.coefficient is not None:
            valve = np.abs(self.coefficient * self.unit_slope) / batch.masses[0]
            rate = np.maximum(rate, np.where(floored, 0.0, valve))
        return rate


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
        self.force_balance = options.force_balance
        self.both_ways = options.both_ways
        self.gravity = -_project(modes, batch.weights)                # −Φᵀ W
        self.spring = batch.spring(options.nonlinear_dat) if options.force_balance else None
        self.preload = float(dat_force(0.0, parameters))
        self.stiffness_ratio = np.zeros(batch.size)   # max rate of the explicit stiff terms [1/s]

    def tensioner(self, t: float, q, p, x0, dx0) -> _Tensioner:
        """The force-balance tensioner in modal state (q, p) at time t."""
        return _Tensioner(self.batch, self.spring, self.parameters, self.both_ways, t,
                          _dot(self.on_top, q), _dot(self.on_top, p), x0, dx0)

    def top_force(self, t: float, q, p, x0, dx0):
        """Tensioner force on block 1 beyond the linear spring ``−Kt·u1`` of the chain [N].

        Records how stiff the part of the tensioner left to the explicit stages is (see
        :func:`_refine_stiff_samples`).
        """
        b = self.batch
        if self.force_balance:
            tensioner = self.tensioner(t, q, p, x0, dx0)
            np.maximum(self.stiffness_ratio, tensioner.stiffness_rate(b), out=self.stiffness_ratio)
            return tensioner.delivered + b.top_stiffness * _dot(self.on_top, q)
        if not self.nonlinear:
            return b.top_stiffness * x0                       # F_top = −Kt (u1 − x0)
        u1 = _dot(self.on_top, q)
        xp = u1 - x0
        # Beyond the stroke limits the gas law is continued by its tangent (E4.4).
        edge = np.clip(xp, b.stroke_low, b.stroke_high)
        stiffness = dat_stiffness(edge, self.parameters)
        force = dat_force(edge, self.parameters) - stiffness * (xp - edge)
        excess = np.abs(b.dat_factor * stiffness - b.top_stiffness)
        np.maximum(self.stiffness_ratio, np.sqrt(excess / b.masses[0]), out=self.stiffness_ratio)
        return b.dat_factor * (force - self.preload) + b.top_stiffness * u1

    def __call__(self, t: float, q, p, friction, frontal, x0, dx0):
        g = self.on_top * self.top_force(t, q, p, x0, dx0) + self.on_friction * friction \
            + self.on_frontal * frontal
        if self.force_balance:
            g += self.gravity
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


class _Monitor:
    """Everything observed along the trajectory at each half step (step ends and mid-steps).

    Extremes (located between the points on Hermite cubics), crossings (stroke-out, first
    fall, re-contact) and, in force balance, the tensioner force, effective tensions and the
    energy the valve and floor take out (Simpson's rule over each step).
    """

    def __init__(self, batch: _Batch, forcing: _Forcing, options: _Options):
        n, self.half = batch.size, 0.5 * options.time_step
        self.batch, self.forcing, self.options = batch, forcing, options
        half = self.half
        self.clearance = ExtremumTracker(n, half, min_after_first_peak=True)
        self.piston = ExtremumTracker(n, half)
        self.speed = ExtremumTracker(n, half)
        self.vessel = ExtremumTracker(n, half)           # the heave x0
        self.fall = CrossingTracker(n, half, strict=False, check_start=False)
        self.recontact = CrossingTracker(n, half)
        self.watch_stroke = options.stroke_limits is not None
        self.stroke = (CrossingTracker(n, half), CrossingTracker(n, half))
        self.force_balance = options.force_balance
        if self.force_balance:
            self.force = ExtremumTracker(n, half)
            self.tension = (ExtremumTracker(n, half), ExtremumTracker(n, half))
            self.energy = np.zeros(n)
            self.contents = np.zeros((2, n))
        self.index = 0
        self.last = None      # the force-balance series values of the latest point

    def observe(self, q, p, g, x0, dx0, ddx0, end: bool):
        """Feed the state at the next half step; returns the clearance there [m]."""
        b = self.batch
        lmrp, top = b.modes[2], b.modes[0]
        t = self.index * self.half
        clearance = b.elongation + _dot(lmrp, q)
        # at t = 0 the LMRP is at rest exactly (E5), not to the round-off of the modes
        velocity = b.initial_velocity[2] if self.index == 0 else _dot(lmrp, p)
        acceleration = _dot(lmrp, g - b.frequencies * b.frequencies * q)
        self.clearance.add(clearance, velocity)
        xp, rate = _dot(top, q) - x0, _dot(top, p) - dx0
        self.piston.add(xp, rate)
        self.speed.add(velocity, acceleration)
        self.vessel.add(x0, dx0)
        self.fall.add(velocity, acceleration)
        fallen = ~np.isnan(self.fall.time)
        self.recontact.add(clearance, velocity, armed=fallen, start_time=self.fall.time)
        if self.watch_stroke:
            self.stroke[0].add(b.stroke_high - xp, -rate)
            self.stroke[1].add(xp - b.stroke_low, rate)
        if self.force_balance:
            self._observe_forces(t, q, p, g, x0, dx0, ddx0, end)
        self.index += 1
        return clearance

    def _observe_forces(self, t, q, p, g, x0, dx0, ddx0, end: bool):
        b = self.batch
        tensioner = self.forcing.tensioner(t, q, p, x0, dx0)
        top_acceleration = _dot(b.modes[0], g - b.frequencies * b.frequencies * q)
        acceleration_xp = top_acceleration - ddx0                          # ẍp = ü1 − ẍ0
        self.force.add(tensioner.raw, tensioner.rate_of_raw(acceleration_xp))
        u, v = _apply(b.modes, q), _apply(b.modes, p)
        tensions = []
        for j in range(2):
            # the contents term is held over the half step (it changes slowly, E11)
            value = b.riser_stiffness * (u[j] - u[j + 1]) - b.bore_share * self.contents[j]
            self.tension[j].add(value, b.riser_stiffness * (v[j] - v[j + 1]))
            tensions.append(value)
        weight = (1.0 if self.index == 0 else 2.0 if end else 4.0) * self.options.time_step / 6.0
        self.energy += weight * (tensioner.gas - tensioner.delivered) * tensioner.rate
        self.last = (tensioner.delivered, np.stack(tensions))
        self._last_weight_term = (tensioner.gas - tensioner.delivered) * tensioner.rate

    def update_contents(self, mud: MudColumn, length, velocity, column) -> None:
        """The contents' excess pressure force A·Δp at the spring depths (E7.3), per sample."""
        if self.force_balance:
            depths = [f * mud.length for f in SPRING_DEPTHS]
            forces = mud.contents_excess_force(length, velocity, depths)
            self.contents = np.stack([f[column] for f in forces])

    def finish(self) -> dict:
        """The observed outputs (E9.4)."""
        b, n = self.batch, self.batch.size
        clear, piston, speed = self.clearance.finish(), self.piston.finish(), self.speed.finish()
        vessel = self.vessel.finish()
        out = {
            "max_clearance": clear.max_value, "time_of_max_clearance": clear.max_time,
            "min_clearance": clear.min_value, "time_of_min_clearance": clear.min_time,
            "max_piston_displacement": np.maximum(piston.max_value, -piston.min_value),
            "max_lmrp_velocity": np.maximum(speed.max_value, -speed.min_value),
            "max_heave": np.maximum(vessel.max_value, -vessel.min_value),
            "highest_piston_displacement": piston.max_value,
            "time_of_highest_piston_displacement": piston.max_time,
            "lowest_piston_displacement": piston.min_value,
            "time_of_lowest_piston_displacement": piston.min_time,
            "initial_piston_displacement": b.initial_piston,
            "max_lmrp_up_velocity": speed.max_value,
            "time_of_max_lmrp_up_velocity": speed.max_time,
            "time_of_first_fall": self.fall.time,
            "time_of_recontact": self.recontact.time,
            # at the start of the fall the LMRP is at rest: no impact speed (E8)
            "recontact_speed": np.where(self.recontact.time == self.fall.time, 0.0,
                                        -self.recontact.slope),
        }
        stroke_time, stroke_speed = np.full(n, np.nan), np.full(n, np.nan)
        if self.watch_stroke:
            up, down = self.stroke
            first_up = ~(down.time < up.time)
            stroke_time = np.where(first_up, up.time, down.time)
            stroke_speed = np.abs(np.where(first_up, up.slope, down.slope))
        out.update({"time_of_stroke_out": stroke_time, "stroke_out_speed": stroke_speed})
        if self.force_balance:
            force = self.force.finish()
            t1, t2 = (tr.finish() for tr in self.tension)
            lower = t2.min_value < t1.min_value
            self.energy -= self.options.time_step / 6.0 * self._last_weight_term
            out.update({
                "max_tensioner_force": np.maximum(force.max_value, 0.0),
                "time_of_max_tensioner_force": force.max_time,
                "min_tensioner_force": force.min_value,
                "time_of_min_tensioner_force": force.min_time,
                "min_effective_tension": np.where(lower, t2.min_value, t1.min_value),
                "time_of_min_effective_tension": np.where(lower, t2.min_time, t1.min_time),
                "depth_of_min_effective_tension": b.water_depth * np.where(
                    lower, SPRING_DEPTHS[1], SPRING_DEPTHS[0]),
                "ars_coefficient": b.valve,
                "ars_energy": self.energy,
            })
            out.update(b.fixed)
        return out


def _integrate(batch: _Batch, parameters: RecoilParameters, options: _Options):
    """Advance all samples over the duration; return per-sample outputs and time series."""
    n, h, half = batch.size, options.time_step, 0.5 * options.time_step
    w = batch.frequencies
    full, mid = _Propagator(w, h), _Propagator(w, half)
    forcing = _Forcing(batch, parameters, options)
    monitor = _Monitor(batch, forcing, options)
    top = batch.modes[0]

    q = _project(batch.modes, batch.masses * batch.initial_displacement)
    p = (_project(batch.modes, batch.masses * batch.initial_velocity) if options.force_balance
         else np.zeros_like(q))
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

    kept = [k for k, v in _SERIES.items() if v[3] == "both" or options.force_balance]
    series: dict[str, list] = {k: [] for k in kept}

    def record(q, p, g, x0, dx0, ddx0, friction):
        clearance = monitor.observe(q, p, g, x0, dx0, ddx0, end=True)
        if options.keep_time_series:
            values = {"clearance": clearance, "piston_displacement": _dot(top, q) - x0,
                      "mud_length": mud_length[column], "mud_velocity": mud_velocity[column],
                      "wall_friction": friction, "block_displacement": _apply(batch.modes, q),
                      "block_velocity": _apply(batch.modes, p), "heave": x0}
            if options.force_balance:
                values["tensioner_force"], values["effective_tension"] = monitor.last
            for key in kept:
                series[key].append(values[key])
        return clearance

    mud_step = mud_advance(mud_length, mud_velocity)
    # the heave and its rate at every half step (its acceleration only for the force balance)
    heave = batch.heave.steps(half, acceleration=options.force_balance)
    x0, dx0, ddx0 = next(heave)
    g1 = forcing(0.0, q, p, mud_step[2][0], mud_step[3][0], x0, dx0)
    record(q, p, g1, x0, dx0, ddx0, mud_step[2][0])
    with np.errstate(over="ignore", invalid="ignore"):
        for step in range(options.steps):
            t = step * h
            _, _, friction, frontal = mud_step
            # ETDRK4 stages (Cox & Matthews): E(τ) rotates each mode exactly and the forcing
            # enters through the exact response of the oscillator to it, (P1, V1)·g.
            q_half, p_half = mid(q, p)                               # E(h/2) y_n
            x0_mid, dx0_mid, ddx0_mid = next(heave)
            q_a, p_a = q_half + mid.p1 * g1, p_half + mid.v1 * g1
            g2 = forcing(t + half, q_a, p_a, friction[1], frontal[1], x0_mid, dx0_mid)
            g3 = forcing(t + half, q_half + mid.p1 * g2, p_half + mid.v1 * g2, friction[2],
                         frontal[2], x0_mid, dx0_mid)
            q_c, p_c = mid(q_a, p_a)
            kick = 2.0 * g3 - g1
            x0, dx0, ddx0 = next(heave)
            g4 = forcing(t + h, q_c + mid.p1 * kick, p_c + mid.v1 * kick, friction[3],
                         frontal[3], x0, dx0)
            g23 = g2 + g3
            # Dense output at mid-step: the same quadrature of the forcing up to h/2.
            monitor.observe(q_half + mid.dense_p[0] * g1 + mid.dense_p[1] * g23 + mid.dense_p[2] * g4,
                            p_half + mid.dense_v[0] * g1 + mid.dense_v[1] * g23 + mid.dense_v[2] * g4,
                            0.5 * g23, x0_mid, dx0_mid, ddx0_mid, end=False)
            q_full, p_full = full(q, p)                              # E(h) y_n
            q = q_full + full.step_p[0] * g1 + full.step_p[1] * g23 + full.step_p[2] * g4
            p = p_full + full.step_v[0] * g1 + full.step_v[1] * g23 + full.step_v[2] * g4

            mud_length, mud_velocity = _empty_columns(mud_step, mud_length, mud_velocity,
                                                      discharge, t, h)
            monitor.update_contents(batch.mud, mud_length, mud_velocity, column)
            mud_step = mud_advance(mud_length, mud_velocity)
            g1 = forcing(t + h, q, p, mud_step[2][0], mud_step[3][0], x0, dx0)
            clearance = record(q, p, g1, x0, dx0, ddx0, mud_step[2][0])
        # A sample that diverged (it is flagged in its status) must not warn here either.
        outputs = monitor.finish()

    _drain_tail(batch.mud, mud_length, mud_velocity, discharge, options.duration)
    outputs.update({
        "final_clearance": clearance,
        "static_elongation": batch.elongation,
        "discharge_time": discharge[column],
        "tensioner_stiffness": batch.top_stiffness,
        "natural_period": (2.0 * np.pi / w).T,
        "stiffness_ratio": forcing.stiffness_ratio,
        "status": _status(discharge[column]),
    })
    return outputs, {k: np.stack(v, axis=-1) for k, v in series.items() if v}


def _checks(outputs, options: _Options) -> dict:
    """The acceptance checks of E8 from the outputs of the force balance."""
    given = options.given
    s_down, s_up = options.stroke_limits
    limits = {
        "clearance": 1.0 if given.clearance_margin is None else given.clearance_margin,
        "stroke_up": s_up, "stroke_down": s_down,
        "max_tension": outputs["dynamic_tension_limit"],
        "min_tension": given.tensioner_force_limit or 0.0,
        "effective_tension": given.effective_tension_limit or 0.0,
        "connected_tension": given.effective_tension_limit or 0.0,
        "lmrp_velocity": 5.0 if given.lmrp_velocity_limit is None else given.lmrp_velocity_limit,
    }
    return acceptance({name: outputs[name] for name in CHECKS.values()}, limits)


def _flag_non_finite(outputs, options: _Options) -> None:
    """Last guard: an "ok" sample whose metrics are not all finite is reported, not returned."""
    for name in metrics_of(options.given.formulation):
        metric = METRICS[name]
        if metric.kind != "scalar" or metric.event or name not in outputs:
            continue
        bad = np.flatnonzero(~np.isfinite(outputs[name]) & (outputs["status"] == "ok"))
        for i in bad:
            outputs["status"][i] = (f"numerical failure: {name} is {outputs[name][i]} (the "
                                    "sample is beyond what the model can integrate)")


def _refine_stiff_samples(batch, outputs, series, parameters, options: _Options) -> None:
    """Solve again, with smaller steps, the samples whose stiff explicit terms outran the step.

    The rate of the part of the tensioner left to the explicit stages (the nonlinear gas
    spring beyond the modal stiffness, ω; the anti-recoil valve, λ_v = 2·c_v·|ẋp|/m1, E11)
    times the step must stay under STIFFNESS_STEP_LIMIT. A sample beyond it is redone once
    with the step divided by the power of two that brings it under the limit (at most
    2**MAX_REFINEMENTS); beyond that it is reported as unresolved. Which samples are redone
    depends on each sample alone, so a batch still gives the same numbers as its samples
    solved one by one. Updates ``outputs`` and ``series`` in place.
    """
    excess = outputs["stiffness_ratio"] * options.time_step / STIFFNESS_STEP_LIMIT
    excess[(outputs["status"] != "ok") | ~np.isfinite(excess)] = 1.0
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
        what = ("the tensioner (gas spring or anti-recoil valve)" if options.force_balance
                else "the nonlinear DAT near stroke-out")
        for i in unresolved[outputs["status"][unresolved] == "ok"]:
            outputs["status"][i] = (
                f"unresolved: {what} is too stiff for time_step "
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
        discharge[crossed] = t + h * hermite_zero_crossing(old_length[crossed], -old_velocity[crossed],
                                                    length[crossed], -velocity[crossed], h)
    emptied = length <= 0.0
    return np.where(emptied, 0.0, length), np.where(emptied, 0.0, velocity)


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


def _status(discharge) -> np.ndarray:
    status = np.full(discharge.size, "ok", dtype=object)
    for i in np.flatnonzero(np.isnan(discharge)):
        status[i] = f"mud column not empty after {MAX_DISCHARGE_TIME:g} s"
    return status


def _to_dataset(factors, valid, outputs, series, status, options: _Options,
                parameters: RecoilParameters) -> xr.Dataset:

    n = status.size
    ok = np.zeros(n, dtype=bool)
    ok[valid] = True
    ok &= status == "ok"
    keep = ok[valid]                       # among the integrated samples, the successful ones

    def full(values, trailing=(), fill=np.nan, dtype=float):
        out = np.full((n,) + trailing, fill, dtype=dtype)
        out[valid] = values
        out[~ok] = fill
        return out

    def attrs(name):
        return {"units": METRICS[name].unit, "long_name": METRICS[name].long_name}

    outputs["stroke_out"] = np.isfinite(outputs["time_of_stroke_out"])
    if options.force_balance:
        outputs["lift_off"] = outputs["release_force"] > 0.0
    data = {}
    for name in metrics_of(options.given.formulation):
        kind = METRICS[name].kind
        if kind == "scalar":
            data[name] = ("sample", full(outputs[name]), attrs(name))
        elif kind == "flag" and name != "collision":
            data[name] = ("sample", full(outputs[name], fill=False, dtype=bool), attrs(name))
        elif kind == "text":
            data[name] = ("sample", full(outputs[name], fill="", dtype=object).astype(str),
                          attrs(name))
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
        if options.force_balance:
            coords["spring"] = ("spring", [1, 2], {"long_name": "riser spring (1 top, 2 bottom)"})
        for name, values in series.items():
            dims, units, long_name, _ = _SERIES[name]
            values = np.moveaxis(values, -2, 0)          # sample first: (n, [block,] time)
            arr = np.full((n,) + values.shape[1:], np.nan)
            arr[valid[keep]] = values[keep]
            data[name] = (dims, arr, {"units": units, "long_name": long_name})
    given = options.given
    model = ("force balance by tension setting, model-spec-engineering reading"
             if options.force_balance else
             "Wang & Gao (2019) three-mass recoil model, model-spec reading")
    attrs = {"model": model, "formulation": given.formulation,
             "recoil_uq_version": __version__, "duration": options.duration,
             "time_step": options.time_step, "dat_model": "nonlinear" if options.nonlinear_dat else "linear",
             "drag": int(options.drag), "mud_friction": options.mud_friction,
             "mud_friction_sign": options.friction_sign, "frontal_force_sign": options.frontal_sign,
             "collision_margin": options.collision_margin,
             "inertia": given.resolved_inertia(), **_heave_attrs(given),
             "parameters": parameters.to_json()}
    if options.stroke_limits is not None:
        attrs["stroke_limits"] = list(options.stroke_limits)
    if options.force_balance:
        attrs.update({"tension_basis": str(given.tension_basis or "rp16q"),
                      "anti_recoil": int(options.anti_recoil),
                      "ars_direction": given.ars_direction or "up"})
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
