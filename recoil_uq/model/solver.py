"""Batched time integration of the three-mass recoil model (model-spec §5-6).

One call advances every sample of a batch together: each state variable is a numpy array
over samples and the time loop is the only Python loop.

The batch and its forcing are assembled in :mod:`recoil_uq.model.equations`; the ETDRK4 step
(exact modal flow, φ-functions, mud column) is :mod:`recoil_uq.model.integrator`. Here: the
options, the time loop with its monitors (extremes and crossings between steps), the
refinement of stiff samples and the dataset.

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
from collections.abc import Mapping

import numpy as np
import xarray as xr

from recoil_uq._version import __version__
from recoil_uq.model.equations import Batch, Forcing, RunOptions, subset_batch
from recoil_uq.model.extrema import CrossingTracker, ExtremumTracker
from recoil_uq.model.factors import FACTORS, check_factor_scope, physical_violations
from recoil_uq.model.heave import GENERATOR, resolve_heave_samples
from recoil_uq.model.integrator import (
    MAX_DISCHARGE_TIME,
    Propagator,
    drain_tail,
    empty_columns,
    sum3,
    to_modal,
    to_physical,
)
from recoil_uq.model.metrics import CHECKS, METRICS, metrics_of
from recoil_uq.model.options import DEFAULT_TIME_STEP, SolverOptions, rao_label
from recoil_uq.model.params import ParameterError, RecoilParameters, wang_gao_2019
from recoil_uq.model.physics.acceptance import acceptance
from recoil_uq.model.physics.mud import MudColumn

__all__ = ["simulate", "DEFAULT_TIME_STEP"]


#: Largest ω·h allowed for the part of the nonlinear gas spring that the explicit stages
#: carry (ω = sqrt(|k·K_DAT(xp) − Kt| / m1)), and the largest λ_v·h of the anti-recoil
#: valve (λ_v = 2·c_v·|ẋp|/m1, model-spec-engineering E11); a sample beyond it is solved again
#: with the step divided by the power of two that brings it under, at most 2**MAX_REFINEMENTS (32,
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
    "wall_friction": (
        ("sample", "time"),
        "N",
        "seawater and mud friction on the riser wall Ff",
        "both",
    ),
    "block_displacement": (("sample", "block", "time"), "m", "block displacement u", "both"),
    "block_velocity": (("sample", "block", "time"), "m/s", "block velocity du/dt", "both"),
    "tensioner_force": (("sample", "time"), "N", "delivered tensioner force F_T", "force_balance"),
    "effective_tension": (
        ("sample", "spring", "time"),
        "N",
        "effective tension T_eff of each riser spring",
        "force_balance",
    ),
    "heave": (("sample", "time"), "m", "vessel heave at the tensioner x0", "both"),
}
#: Heave components kept with ``keep_heave_components=True`` (realisation time, §3.6).
_COMPONENTS: dict[str, tuple[str, str]] = {
    "component_frequency": ("rad/s", "heave component frequency omega_k"),
    "component_amplitude": ("m", "heave component amplitude c_k (after the RAO)"),
    "component_phase": ("rad", "heave component phase psi_k at realisation time 0"),
}

#: Depths of the two riser springs as fractions of L (E7.2).
SPRING_DEPTHS = (1.0 / 3.0, 2.0 / 3.0)


def simulate(
    samples,
    *,
    duration: float | None = None,
    time_step: float | None = None,
    dat_model: str = "linear",
    drag: bool = True,
    mud_friction: str = "printed",
    mud_friction_sign: float = -1.0,
    frontal_force_sign: float = -1.0,
    collision_margin: float = 0.0,
    keep_time_series: bool = False,
    parameters: RecoilParameters | Mapping[str, float] | None = None,
    formulation: str = "wang_gao_2019",
    inertia: str | None = None,
    stroke_limits: tuple[float, float] | None = None,
    tension_basis: str | float | None = None,
    tensioner_stiffness: float | None = None,
    dynamic_tension_limit: float | None = None,
    anti_recoil: bool | None = None,
    ars_direction: str | None = None,
    clearance_margin: float | None = None,
    tensioner_force_limit: float | None = None,
    effective_tension_limit: float | None = None,
    lmrp_velocity_limit: float | None = None,
    heave: str | None = None,
    wave_spectrum="jonswap",
    spectrum_normalisation: str = "dnv",
    rao="sdof",
    wave_components: int = 256,
    frequency_band=(0.5, 4.0),
    component_amplitudes: str = "rayleigh",
    heave_components=None,
    keep_heave_components: bool = False,
) -> xr.Dataset:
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
    clearance_margin, tensioner_force_limit : float, optional
        Limits of the clearance and min_tension checks (E8) [m, N]; None: 1 m, 0 N.
    effective_tension_limit, lmrp_velocity_limit : float, optional
        Limits of the effective tension and LMRP velocity checks (E8) [N, m/s]; None: 0 N,
        5 m/s.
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
    given = SolverOptions(
        duration=duration,
        time_step=time_step,
        dat_model=dat_model,
        drag=drag,
        mud_friction=mud_friction,
        mud_friction_sign=mud_friction_sign,
        frontal_force_sign=frontal_force_sign,
        collision_margin=collision_margin,
        keep_time_series=keep_time_series,
        formulation=formulation,
        inertia=inertia,
        stroke_limits=stroke_limits,
        tension_basis=tension_basis,
        tensioner_stiffness=tensioner_stiffness,
        dynamic_tension_limit=dynamic_tension_limit,
        anti_recoil=anti_recoil,
        ars_direction=ars_direction,
        clearance_margin=clearance_margin,
        tensioner_force_limit=tensioner_force_limit,
        effective_tension_limit=effective_tension_limit,
        lmrp_velocity_limit=lmrp_velocity_limit,
        heave=heave,
        wave_spectrum=wave_spectrum,
        spectrum_normalisation=spectrum_normalisation,
        rao=rao,
        wave_components=wave_components,
        frequency_band=frequency_band,
        component_amplitudes=component_amplitudes,
        keep_heave_components=keep_heave_components,
    )
    options = RunOptions.of(given, parameters)
    factors = resolve_heave_samples(samples, parameters, given, heave_components)
    check_factor_scope(samples, options.force_balance, options.anti_recoil, parameters)
    status = physical_violations(factors, parameters)
    valid = np.flatnonzero(status == "")
    explicit = None if heave_components is None else heave_components.subset(valid)
    batch = Batch.build({k: v[valid] for k, v in factors.items()}, parameters, options, explicit)
    outputs, series = _integrate(batch, parameters, options)
    _refine_stiff_samples(batch, outputs, series, parameters, options)
    _flag_non_finite(outputs, options)
    outputs.update(batch.heave.summary())  # properties of the input: not flagged above
    if options.given.keep_heave_components:
        components = batch.heave.components()
        series.update(
            component_frequency=components.frequency,
            component_amplitude=components.amplitude,
            component_phase=components.phase,
        )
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
    raise ParameterError(
        "parameters must be a RecoilParameters, a mapping of overrides or "
        f"None, got {type(parameters).__name__}"
    )


class _Monitor:
    """Everything observed along the trajectory at each half step (step ends and mid-steps).

    Extremes (located between the points on Hermite cubics), crossings (stroke-out, first
    fall, re-contact) and, in force balance, the tensioner force, effective tensions and the
    energy the valve and floor take out (Simpson's rule over each step).
    """

    def __init__(self, batch: Batch, forcing: Forcing, options: RunOptions):
        n, self.half = batch.size, 0.5 * options.time_step
        self.batch, self.forcing, self.options = batch, forcing, options
        half = self.half
        self.clearance = ExtremumTracker(n, half, min_after_first_peak=True)
        self.piston = ExtremumTracker(n, half)
        self.speed = ExtremumTracker(n, half)
        self.vessel = ExtremumTracker(n, half)  # the heave x0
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
        self.last = None  # the force-balance series values of the latest point

    def observe(self, q, p, g, x0, dx0, ddx0, end: bool):
        """Feed the state at the next half step; returns the clearance there [m]."""
        b = self.batch
        lmrp, top = b.modes[2], b.modes[0]
        t = self.index * self.half
        clearance = b.elongation + sum3(lmrp, q)
        # at t = 0 the LMRP is at rest exactly (E5), not to the round-off of the modes
        velocity = b.initial_velocity[2] if self.index == 0 else sum3(lmrp, p)
        acceleration = sum3(lmrp, g - b.frequencies * b.frequencies * q)
        self.clearance.add(clearance, velocity)
        xp, rate = sum3(top, q) - x0, sum3(top, p) - dx0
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
        top_acceleration = sum3(b.modes[0], g - b.frequencies * b.frequencies * q)
        acceleration_xp = top_acceleration - ddx0  # ẍp = ü1 − ẍ0
        self.force.add(tensioner.raw, tensioner.rate_of_raw(acceleration_xp))
        u, v = to_physical(b.modes, q), to_physical(b.modes, p)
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
            "max_clearance": clear.max_value,
            "time_of_max_clearance": clear.max_time,
            "min_clearance": clear.min_value,
            "time_of_min_clearance": clear.min_time,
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
            "recontact_speed": np.where(
                self.recontact.time == self.fall.time, 0.0, -self.recontact.slope
            ),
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
            out.update(
                {
                    "max_tensioner_force": np.maximum(force.max_value, 0.0),
                    "time_of_max_tensioner_force": force.max_time,
                    "min_tensioner_force": force.min_value,
                    "time_of_min_tensioner_force": force.min_time,
                    "min_effective_tension": np.where(lower, t2.min_value, t1.min_value),
                    "time_of_min_effective_tension": np.where(lower, t2.min_time, t1.min_time),
                    "depth_of_min_effective_tension": b.water_depth
                    * np.where(lower, SPRING_DEPTHS[1], SPRING_DEPTHS[0]),
                    "ars_coefficient": b.valve,
                    "ars_energy": self.energy,
                }
            )
            out.update(b.fixed)
        return out


def _integrate(batch: Batch, parameters: RecoilParameters, options: RunOptions):
    """Advance all samples over the duration; return per-sample outputs and time series."""
    n, h, half = batch.size, options.time_step, 0.5 * options.time_step
    w = batch.frequencies
    full, mid = Propagator(w, h), Propagator(w, half)
    forcing = Forcing(batch, parameters, options)
    monitor = _Monitor(batch, forcing, options)
    top = batch.modes[0]

    q = to_modal(batch.modes, batch.masses * batch.initial_displacement)
    p = (
        to_modal(batch.modes, batch.masses * batch.initial_velocity)
        if options.force_balance
        else np.zeros_like(q)
    )
    mud_length, mud_velocity = batch.mud.length.copy(), np.zeros(batch.mud.length.size)
    discharge = np.full(batch.mud.length.size, np.nan)
    column = batch.mud_index
    shared = batch.mud.length.size < n  # else column maps sample i to i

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
            values = {
                "clearance": clearance,
                "piston_displacement": sum3(top, q) - x0,
                "mud_length": mud_length[column],
                "mud_velocity": mud_velocity[column],
                "wall_friction": friction,
                "block_displacement": to_physical(batch.modes, q),
                "block_velocity": to_physical(batch.modes, p),
                "heave": x0,
            }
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
            q_half, p_half = mid(q, p)  # E(h/2) y_n
            x0_mid, dx0_mid, ddx0_mid = next(heave)
            q_a, p_a = q_half + mid.p1 * g1, p_half + mid.v1 * g1
            g2 = forcing(t + half, q_a, p_a, friction[1], frontal[1], x0_mid, dx0_mid)
            g3 = forcing(
                t + half,
                q_half + mid.p1 * g2,
                p_half + mid.v1 * g2,
                friction[2],
                frontal[2],
                x0_mid,
                dx0_mid,
            )
            q_c, p_c = mid(q_a, p_a)
            kick = 2.0 * g3 - g1
            x0, dx0, ddx0 = next(heave)
            g4 = forcing(
                t + h, q_c + mid.p1 * kick, p_c + mid.v1 * kick, friction[3], frontal[3], x0, dx0
            )
            g23 = g2 + g3
            # Dense output at mid-step: the same quadrature of the forcing up to h/2.
            monitor.observe(
                q_half + mid.dense_p[0] * g1 + mid.dense_p[1] * g23 + mid.dense_p[2] * g4,
                p_half + mid.dense_v[0] * g1 + mid.dense_v[1] * g23 + mid.dense_v[2] * g4,
                0.5 * g23,
                x0_mid,
                dx0_mid,
                ddx0_mid,
                end=False,
            )
            q_full, p_full = full(q, p)  # E(h) y_n
            q = q_full + full.step_p[0] * g1 + full.step_p[1] * g23 + full.step_p[2] * g4
            p = p_full + full.step_v[0] * g1 + full.step_v[1] * g23 + full.step_v[2] * g4

            mud_length, mud_velocity = empty_columns(
                mud_step, mud_length, mud_velocity, discharge, t, h
            )
            monitor.update_contents(batch.mud, mud_length, mud_velocity, column)
            mud_step = mud_advance(mud_length, mud_velocity)
            g1 = forcing(t + h, q, p, mud_step[2][0], mud_step[3][0], x0, dx0)
            clearance = record(q, p, g1, x0, dx0, ddx0, mud_step[2][0])
        # A sample that diverged (it is flagged in its status) must not warn here either.
        outputs = monitor.finish()

    drain_tail(batch.mud, mud_length, mud_velocity, discharge, options.duration)
    outputs.update(
        {
            "final_clearance": clearance,
            "static_elongation": batch.elongation,
            "discharge_time": discharge[column],
            "tensioner_stiffness": batch.top_stiffness,
            "natural_period": (2.0 * np.pi / w).T,
            "stiffness_ratio": forcing.stiffness_ratio,
            "status": _status(discharge[column]),
        }
    )
    return outputs, {k: np.stack(v, axis=-1) for k, v in series.items() if v}


def _checks(outputs, options: RunOptions) -> dict:
    """The acceptance checks of E8 from the outputs of the force balance."""
    given = options.given
    s_down, s_up = options.stroke_limits
    limits = {
        "clearance": 1.0 if given.clearance_margin is None else given.clearance_margin,
        "stroke_up": s_up,
        "stroke_down": s_down,
        "max_tension": outputs["dynamic_tension_limit"],
        "min_tension": given.tensioner_force_limit or 0.0,
        "effective_tension": given.effective_tension_limit or 0.0,
        "connected_tension": given.effective_tension_limit or 0.0,
        "lmrp_velocity": 5.0 if given.lmrp_velocity_limit is None else given.lmrp_velocity_limit,
    }
    return acceptance({name: outputs[name] for name in CHECKS.values()}, limits)


def _flag_non_finite(outputs, options: RunOptions) -> None:
    """Last guard: an "ok" sample whose metrics are not all finite is reported, not returned."""
    for name in metrics_of(options.given.formulation):
        metric = METRICS[name]
        if metric.kind != "scalar" or metric.event or name not in outputs:
            continue
        bad = np.flatnonzero(~np.isfinite(outputs[name]) & (outputs["status"] == "ok"))
        for i in bad:
            outputs["status"][i] = (
                f"numerical failure: {name} is {outputs[name][i]} (the "
                "sample is beyond what the model can integrate)"
            )


def _refine_stiff_samples(batch, outputs, series, parameters, options: RunOptions) -> None:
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
        factor = 2 ** int(level)
        fine = dataclasses.replace(
            options, time_step=options.time_step / factor, steps=options.steps * factor
        )
        redo, redo_series = _integrate(subset_batch(batch, pending), parameters, fine)
        for name, values in redo.items():
            outputs[name][pending] = values
        for name, values in redo_series.items():
            series[name][..., pending, :] = values[..., ::factor]
        unresolved = pending[redo["stiffness_ratio"] * fine.time_step > 2 * STIFFNESS_STEP_LIMIT]
        what = (
            "the tensioner (gas spring or anti-recoil valve)"
            if options.force_balance
            else "the nonlinear DAT near stroke-out"
        )
        for i in unresolved[outputs["status"][unresolved] == "ok"]:
            outputs["status"][i] = (
                f"unresolved: {what} is too stiff for time_step "
                f"{fine.time_step:.3g} s; solve this sample with a smaller time_step"
            )


def _status(discharge) -> np.ndarray:
    status = np.full(discharge.size, "ok", dtype=object)
    status[np.isnan(discharge)] = f"mud column not empty after {MAX_DISCHARGE_TIME:g} s"
    return status


def _to_dataset(
    factors, valid, outputs, series, status, options: RunOptions, parameters: RecoilParameters
) -> xr.Dataset:

    n = status.size
    ok = np.zeros(n, dtype=bool)
    ok[valid] = True
    ok &= status == "ok"
    keep = ok[valid]  # among the integrated samples, the successful ones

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
            data[name] = (
                "sample",
                full(outputs[name], fill="", dtype=object).astype(str),
                attrs(name),
            )
    data["natural_period"] = (
        ("sample", "mode"),
        full(outputs["natural_period"], (3,)),
        attrs("natural_period"),
    )
    collision = np.zeros(n, dtype=bool)
    collision[ok] = data["min_clearance"][1][ok] < options.collision_margin
    data["collision"] = (
        "sample",
        collision,
        {
            "units": "1",
            "long_name": f"minimum clearance below {options.collision_margin:g} m (collision)",
        },
    )
    data["status"] = ("sample", status.astype(str), {"long_name": "ok, or why the sample failed"})
    coords = {"sample": np.arange(n), "mode": [1, 2, 3]}
    for name in factors:
        factor = FACTORS[name]
        coords[name] = (
            "sample",
            factors[name],
            {"units": factor.unit, "long_name": factor.long_name},
        )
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
            values = np.moveaxis(values, -2, 0)  # sample first: (n, [block,] time)
            arr = np.full((n,) + values.shape[1:], np.nan)
            arr[valid[keep]] = values[keep]
            data[name] = (dims, arr, {"units": units, "long_name": long_name})
    given = options.given
    model = (
        "force balance by tension setting, model-spec-engineering reading"
        if options.force_balance
        else "Wang & Gao (2019) three-mass recoil model, model-spec reading"
    )
    attrs = {
        "model": model,
        "formulation": given.formulation,
        "recoil_uq_version": __version__,
        "duration": options.duration,
        "time_step": options.time_step,
        "dat_model": "nonlinear" if options.nonlinear_dat else "linear",
        "drag": int(options.drag),
        "mud_friction": options.mud_friction,
        "mud_friction_sign": options.friction_sign,
        "frontal_force_sign": options.frontal_sign,
        "collision_margin": options.collision_margin,
        "inertia": given.resolved_inertia(),
        **_heave_attrs(given),
        "parameters": parameters.to_json(),
    }
    if options.stroke_limits is not None:
        attrs["stroke_limits"] = list(options.stroke_limits)
    if options.force_balance:
        attrs.update(
            {
                "tension_basis": str(given.tension_basis or "rp16q"),
                "anti_recoil": int(options.anti_recoil),
                "ars_direction": given.ars_direction or "up",
            }
        )
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _heave_attrs(given: SolverOptions) -> dict:
    """The heave attributes of a dataset (seastate-spec §4.1)."""
    spectrum = given.wave_spectrum
    return {
        "heave": given.heave,
        "wave_spectrum": spectrum if isinstance(spectrum, str) else "table",
        "spectrum_normalisation": given.spectrum_normalisation,
        "rao": rao_label(given.rao),
        "wave_components": given.wave_components,
        "frequency_band": list(given.frequency_band),
        "component_amplitudes": given.component_amplitudes,
        "generator": GENERATOR,
    }
