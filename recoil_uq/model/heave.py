"""The vessel heave that drives the tensioner, as the solver's time loop sees it.

Two heaves with one interface, for a batch of samples:

- :class:`RegularHeave`: ``x0 = A sin(ωt + φ)`` (model-spec §5), the default;
- :class:`IrregularHeave`: ``x0(t) = Σ_k c_k sin(ω_k (t + t_d) + ψ_k)``, a sea state
  (seastate-spec §3.4, Eqs. 3.7-3.8), from seeded or explicit components
  (:mod:`recoil_uq.model.physics.realisation`).

Each gives its components per sample (``amplitude``, ``frequency``, ``phase`` at t = 0,
which the compiled kernel sums or tabulates), :meth:`at` (x0 and ẋ0 at given times, for the
connected state at the start of a pre-release interval, model-spec-rig R3.1) and
:meth:`summary` (the heave outputs of seastate-spec §4.3). :func:`build_heave` picks one
from the options.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from recoil_uq.errors import ModelError
from recoil_uq.model.factors import SPECTRUM_FACTORS, resolve_samples
from recoil_uq.model.options import ResolvedOptions, SolverOptions
from recoil_uq.model.params import RecoilParameters
from recoil_uq.model.physics.heave_statistics import (
    heave_at_disconnect,
    heave_zero_crossing_period,
    significant_heave,
)
from recoil_uq.model.physics.realisation import (
    HeaveComponents,
    heave_components,
    regular_components,
)

__all__ = [
    "RegularHeave",
    "IrregularHeave",
    "build_heave",
    "resolve_heave_samples",
    "GENERATOR",
]

#: The pinned generator, as the ``generator`` dataset attribute states it (seastate-spec §3.5).
GENERATOR = "PCG64(SeedSequence(wave_seed)).random_raw; (bits>>11)*2**-53; u, v[, w]"


class RegularHeave:
    """``x0 = A sin(ωt + φ)`` per sample: amplitude A [m], frequency ω [rad/s], phase φ [rad]."""

    def __init__(self, amplitude, frequency, phase):
        self.amplitude, self.frequency, self.phase = amplitude, frequency, phase

    def at(self, time) -> tuple[np.ndarray, np.ndarray]:
        """x0 and ẋ0 of each sample at its time ``time`` [s] (model time) [m, m/s]."""
        return _sinusoids_at(self.amplitude, self.frequency, self.phase, time)

    def summary(self) -> dict[str, np.ndarray]:
        """Heave outputs of seastate-spec §4.3, regular column (all but ``max_heave``)."""
        a, w, phi = self.amplitude, self.frequency, self.phase
        return {
            "significant_heave": 2.0 * np.sqrt(2.0) * a,
            "heave_zero_crossing_period": 2.0 * np.pi / w,
            "heave_at_disconnect": a * np.sin(phi),
            "heave_velocity_at_disconnect": a * w * np.cos(phi),
        }

    def components(self) -> HeaveComponents:
        """The sinusoid as one realisation component per sample (seastate-spec §3.9)."""
        return regular_components(self.amplitude, self.frequency, self.phase)


class IrregularHeave:
    """A sum of sinusoids per sample, seen from the disconnect instant.

    Parameters
    ----------
    components : HeaveComponents
        Realisation-time components ``x(τ) = Σ c_k sin(ω_k τ + ψ_k)``, (n, K) or shared (K,).
    disconnect_time : numpy.ndarray
        t_d per sample [s]; model time is t = τ − t_d.
    """

    def __init__(self, components: HeaveComponents, disconnect_time):
        self.realisation = components
        self.disconnect_time = np.asarray(disconnect_time, dtype=float)
        shifted = components.at_disconnect(self.disconnect_time)  # ψ_k + ω_k t_d, (n, K)
        self.frequency = np.ascontiguousarray(shifted.frequency)
        self.amplitude = np.ascontiguousarray(shifted.amplitude)
        self.phase = np.ascontiguousarray(shifted.phase)

    def at(self, time) -> tuple[np.ndarray, np.ndarray]:
        """x0 and ẋ0 of each sample at its time ``time`` [s] (model time) [m, m/s]."""
        return _sinusoids_at(self.amplitude, self.frequency, self.phase, time)

    def summary(self) -> dict[str, np.ndarray]:
        """Heave outputs of seastate-spec §4.3, irregular column (all but ``max_heave``)."""
        x0, rate = heave_at_disconnect(self.realisation, self.disconnect_time)
        n = self.disconnect_time.shape
        return {
            "significant_heave": np.broadcast_to(significant_heave(self.realisation), n),
            "heave_zero_crossing_period": np.broadcast_to(
                heave_zero_crossing_period(self.realisation), n
            ),
            "heave_at_disconnect": np.broadcast_to(x0, n),
            "heave_velocity_at_disconnect": np.broadcast_to(rate, n),
        }

    def components(self) -> HeaveComponents:
        """The realisation-time components, (n, K)."""
        n = self.disconnect_time.shape + self.realisation.frequency.shape[-1:]
        c = self.realisation
        return HeaveComponents(
            *(np.broadcast_to(a, n) for a in (c.frequency, c.amplitude, c.phase))
        )


def _sinusoids_at(amplitude, frequency, phase, time):
    """``Σ_k a_k sin(ω_k t + φ_k)`` and its rate per sample (one component: 1-d arrays)."""
    a, w, phi = (
        np.atleast_2d(np.asarray(v, dtype=float).T).T for v in (amplitude, frequency, phase)
    )
    argument = w * np.asarray(time, dtype=float).reshape(-1, 1) + phi
    return (a * np.sin(argument)).sum(axis=1), (a * w * np.cos(argument)).sum(axis=1)


def resolve_heave_samples(
    samples,
    parameters: RecoilParameters,
    options: SolverOptions,
    components: HeaveComponents | None = None,
) -> dict[str, np.ndarray]:
    """The factors of the samples for the heave mode of ``options`` (seastate-spec §4.2).

    Explicit ``components`` replace the spectrum factors (they must not be given), a
    spectrum table replaces ``peak_period`` and ``peak_enhancement`` and takes
    ``significant_wave_height`` only when given; per-sample components set the number of
    samples. Raises ValueError naming the factors a mode does not use.
    """
    unused, optional, size = {}, (), None
    if components is not None:
        if options.heave != "irregular":
            raise ModelError(
                f"heave_components imply heave='irregular', got heave={options.heave!r}"
            )
        unused["heave_components"] = SPECTRUM_FACTORS
        size = components.frequency.shape[0] if components.frequency.ndim == 2 else None
    elif options.heave == "irregular" and options.wave_spectrum != "jonswap":
        unused["wave_spectrum=SpectrumTable"] = ("peak_period", "peak_enhancement")
        optional = ("significant_wave_height",)
    return resolve_samples(
        samples, parameters, heave=options.heave, unused=unused, optional=optional, size=size
    )


def build_heave(
    factors: Mapping[str, np.ndarray],
    options: SolverOptions | ResolvedOptions,
    components: HeaveComponents | None = None,
):
    """The heave of the samples ``factors`` (valid ones only, seastate-spec §4.2).

    ``heave="regular"``: from ``heave_amplitude``, ``heave_frequency``, ``phase_deg``.
    ``heave="irregular"``: explicit ``components`` (already restricted to these samples),
    else the seeded realisation of the sea-state factors (JONSWAP or a table, the RAO and
    the discretisation options), both at ``disconnect_time``.
    """
    if options.heave == "regular":
        return RegularHeave(
            factors["heave_amplitude"], factors["heave_frequency"], np.deg2rad(factors["phase_deg"])
        )
    if components is None:
        table = options.wave_spectrum != "jonswap"
        components = heave_components(
            wave_seed=factors["wave_seed"],
            significant_wave_height=factors.get("significant_wave_height"),
            peak_period=None if table else factors["peak_period"],
            peak_enhancement=None if table else factors["peak_enhancement"],
            wave_spectrum=options.wave_spectrum,
            spectrum_normalisation=options.spectrum_normalisation,
            rao=options.rao,
            wave_components=options.wave_components,
            frequency_band=options.frequency_band,
            component_amplitudes=options.component_amplitudes,
        )
    return IrregularHeave(components, factors["disconnect_time"])
