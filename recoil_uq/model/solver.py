"""Batched time integration of the three-mass recoil model (model-spec §5-6).

One call advances every sample of a batch together: each state variable is a numpy array
over samples and the time loop is the only Python loop.

The batch and its forcing are assembled in :mod:`recoil_uq.model.equations`; the ETDRK4 step
(exact modal flow, φ-functions, mud column) is :mod:`recoil_uq.model.integrator`; what the
loop observes (extremes, crossings, forces) is :mod:`recoil_uq.model.monitor`; the dataset
is packed by :mod:`recoil_uq.model.dataset`. Here: :func:`simulate`, the time loop, the
refinement of stiff samples and the acceptance checks.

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

from recoil_uq.model.dataset import SERIES, to_dataset
from recoil_uq.model.equations import Batch, Forcing, subset_batch
from recoil_uq.model.factors import check_factor_scope, physical_violations
from recoil_uq.model.guards import before_solve
from recoil_uq.model.heave import resolve_heave_samples
from recoil_uq.model.integrator import (
    MAX_DISCHARGE_TIME,
    Propagator,
    drain_tail,
    empty_columns,
    sum3,
    to_modal,
    to_physical,
)
from recoil_uq.model.metrics import ACCEPTANCE_CHECKS, METRICS, metrics_of
from recoil_uq.model.monitor import Monitor
from recoil_uq.model.options import DEFAULT_TIME_STEP, ResolvedOptions, SolverOptions
from recoil_uq.model.params import ParameterError, RecoilParameters, wang_gao_2019
from recoil_uq.model.physics.acceptance import acceptance

__all__ = ["simulate", "DEFAULT_TIME_STEP"]


#: Largest ω·h allowed for the part of the nonlinear gas spring that the explicit stages
#: carry (ω = sqrt(|k·K_DAT(xp) − Kt| / m1)), and the largest λ_v·h of the anti-recoil
#: valve (λ_v = 2·c_v·|ẋp|/m1, model-spec-engineering E11); a sample beyond it is solved again
#: with the step divided by the power of two that brings it under, at most 2**MAX_REFINEMENTS (32,
#: 1.6 ms at the default step). Near stroke-out that stiffness grows without bound, so only
#: such samples pay for the small steps.
STIFFNESS_STEP_LIMIT = 0.3
MAX_REFINEMENTS = 5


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
        Simulated time after disconnection [s]; default
        :data:`~recoil_uq.model.options.DEFAULT_DURATION` (30 s), with ``heave="irregular"``
        :data:`~recoil_uq.model.options.DEFAULT_IRREGULAR_DURATION` (90 s).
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
        The parameter set (default :data:`~recoil_uq.model.params.wang_gao_2019`), or a mapping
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
    options = given.resolve(parameters)
    factors = resolve_heave_samples(samples, parameters, given, heave_components)
    check_factor_scope(samples, options.force_balance, options.anti_recoil, parameters)
    before_solve(factors, options, parameters)  # ranges, work caps (model/guards.py)
    status = physical_violations(factors, parameters)
    valid = np.flatnonzero(status == "")
    explicit = None if heave_components is None else heave_components.subset(valid)
    batch = Batch.build({k: v[valid] for k, v in factors.items()}, parameters, options, explicit)
    outputs, series = _integrate(batch, parameters, options)
    _refine_stiff_samples(batch, outputs, series, parameters, options)
    _flag_non_finite(outputs, options)
    outputs.update(batch.heave.summary())  # properties of the input: not flagged above
    if options.keep_heave_components:
        components = batch.heave.components()
        series.update(
            component_frequency=components.frequency,
            component_amplitude=components.amplitude,
            component_phase=components.phase,
        )
    if options.force_balance:
        outputs.update(_checks(outputs, options))
    status[valid] = outputs.pop("status")
    return to_dataset(factors, valid, outputs, series, status, options, parameters)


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


def _integrate(batch: Batch, parameters: RecoilParameters, options: ResolvedOptions):
    """Advance all samples over the duration; return per-sample outputs and time series."""
    n, h, half = batch.size, options.time_step, 0.5 * options.time_step
    w = batch.frequencies
    full, mid = Propagator(w, h), Propagator(w, half)
    forcing = Forcing(batch, parameters, options)
    monitor = Monitor(batch, forcing, options)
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

    kept = [k for k, v in SERIES.items() if v[3] == "both" or options.force_balance]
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


def _checks(outputs, options: ResolvedOptions) -> dict:
    """The acceptance checks of E8 (:data:`~recoil_uq.model.metrics.ACCEPTANCE_CHECKS`) from
    the outputs of the force balance."""
    values = {check.value: outputs[check.value] for check in ACCEPTANCE_CHECKS.values()}
    limits = {name: check.limit(options, outputs) for name, check in ACCEPTANCE_CHECKS.items()}
    return acceptance(values, limits)


def _flag_non_finite(outputs, options: ResolvedOptions) -> None:
    """Last guard: an "ok" sample whose metrics are not all finite is reported, not returned."""
    for name in metrics_of(options.formulation):
        metric = METRICS[name]
        if metric.kind != "scalar" or metric.event or name not in outputs:
            continue
        bad = np.flatnonzero(~np.isfinite(outputs[name]) & (outputs["status"] == "ok"))
        for i in bad:
            outputs["status"][i] = (
                f"numerical failure: {name} is {outputs[name][i]} (the "
                "sample is beyond what the model can integrate)"
            )


def _refine_stiff_samples(batch, outputs, series, parameters, options: ResolvedOptions) -> None:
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
