"""The random-phase realisation of a sea state (seastate-spec §3): the heave components
``x(τ) = Σ_k c_k·sin(ω_k τ + ψ_k)`` from a spectrum, a heave RAO and a pinned generator.

Model time is ``t = τ − t_d`` from the disconnect instant ``t_d``. Pure functions and a frozen
dataclass; arrays are (sample, component); SI units, phases in radians. Evaluating the
components and their statistics is :mod:`recoil_uq.model.physics.heave_statistics`.

References
----------
.. [1] M.J. Tucker, P.G. Challenor, D.J.T. Carter (1984), Numerical simulation of a random
   sea: a common error and its effect upon wave group statistics, Appl. Ocean Res. 6:118-122.
.. [2] recoil_uq seastate-spec (/work/shared/seastate-spec.md): equation numbers (3.1)-(3.10).
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np

from recoil_uq.errors import ModelError
from recoil_uq.model.physics.rao import resolve_rao
from recoil_uq.model.physics.spectrum import SpectrumTable, jonswap_spectrum
from recoil_uq.model.physics.wave_tables import TWO_PI, check_choice

__all__ = [
    "HeaveComponents",
    "wave_uniforms",
    "sea_state_violations",
    "heave_components",
    "regular_components",
    "SEED_LIMIT",
    "MAX_COMPONENTS",
    "MAX_DISCONNECT_TIME",
]

#: Largest wave_seed + 1: seeds are integers in [0, 2**53), exact in float64 (§3.5).
SEED_LIMIT = 2**53
#: Accepted range of wave_components N (§4.1).
MAX_COMPONENTS = 4096
#: Accepted range of the disconnect instant t_d [s] (§4.2).
MAX_DISCONNECT_TIME = 3600.0


def _check_integer(option: str, value, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ModelError(f"option {option!r} = {value!r} must be an integer in [{low}, {high}]")
    if not low <= value <= high:
        raise ModelError(f"option {option!r} = {value} is outside [{low}, {high}]")
    return int(value)


def _check_band(band) -> tuple[float, float]:
    try:
        low, high = (float(b) for b in band)
    except (TypeError, ValueError):
        raise ModelError(
            f"option 'frequency_band' = {band!r} must be (low, high), multiples of "
            "the peak frequency"
        ) from None
    if not (np.isfinite(high) and 0.0 < low < high):
        raise ModelError(f"option 'frequency_band' = {band!r} must satisfy 0 < low < high (finite)")
    return low, high


@dataclass(frozen=True, eq=False)
class HeaveComponents:
    """Heave components ``x(τ) = Σ_k c_k·sin(ω_k τ + ψ_k)`` in realisation time τ (§3.6).

    Parameters
    ----------
    frequency : array_like
        ω_k > 0 [rad/s], shape (K,) shared by every sample or (n_samples, K).
    amplitude : array_like
        Heave amplitude c_k >= 0, after the RAO [m], the same shape.
    phase : array_like
        Heave phase ψ_k [rad], the same shape.

    Notes
    -----
    Model time is ``t = τ − t_d``: use :meth:`at_disconnect` for the components seen from
    the disconnect instant. The arrays are validated, stored as float64 without a copy and
    must not be modified. ``to_json``/``from_json`` round-trip bit for bit (floats are
    written with ``repr``).

    Examples
    --------
    >>> c = HeaveComponents([0.5, 0.7], [1.0, 0.5], [0.0, 1.0])
    >>> HeaveComponents.from_json(c.to_json()).amplitude
    array([1. , 0.5])
    """

    frequency: np.ndarray
    amplitude: np.ndarray
    phase: np.ndarray

    def __post_init__(self):
        arrays = {
            name: np.asarray(getattr(self, name), dtype=float)
            for name in ("frequency", "amplitude", "phase")
        }
        shapes = {a.shape for a in arrays.values()}
        shape = arrays["frequency"].shape
        if len(shapes) != 1 or len(shape) not in (1, 2) or shape[-1] < 1:
            raise ModelError(
                f"option 'heave_components': frequency, amplitude and phase must share "
                f"one shape (K,) or (n_samples, K) with K >= 1 (got "
                f"{[a.shape for a in arrays.values()]})"
            )
        for name, unit, low, strict in (
            ("frequency", "rad/s", 0.0, True),
            ("amplitude", "m", 0.0, False),
            ("phase", "rad", -np.inf, False),
        ):
            a = arrays[name]
            bad = ~np.isfinite(a) | ((a <= low) if strict else (a < low))
            if bad.any():
                where = np.unravel_index(np.flatnonzero(bad)[0], a.shape)
                at = (
                    f"sample {where[0]}, component {where[1]}"
                    if a.ndim == 2
                    else f"component {where[0]}"
                )
                rule = (
                    "finite"
                    if not np.isfinite(a[where])
                    else f"{'>' if strict else '>='} {low:g} {unit}"
                )
                raise ModelError(
                    f"option 'heave_components': {name} must be {rule} ({at}: {a[where]:g})"
                )
        for name, array in arrays.items():  # not copied: the solver's arrays are large
            object.__setattr__(self, name, array)

    @property
    def n_components(self) -> int:
        """K, the number of components."""
        return self.frequency.shape[-1]

    def at_disconnect(self, disconnect_time) -> HeaveComponents:
        """The components in model time t = τ − t_d: phases ``ψ_k + ω_k·t_d`` (§3.4).

        Parameters
        ----------
        disconnect_time : array_like
            t_d >= 0 [s], scalar or (n_samples,).

        Returns
        -------
        HeaveComponents
            Shape (n_samples, K) when ``disconnect_time`` is per sample.
        """
        td = np.asarray(disconnect_time, dtype=float)[..., None]
        frequency, amplitude, phase = np.broadcast_arrays(
            self.frequency, self.amplitude, self.phase + self.frequency * td
        )
        return HeaveComponents(frequency, amplitude, phase)

    def subset(self, index) -> HeaveComponents:
        """The components of the samples ``index`` only (shared components are returned as is)."""
        if self.frequency.ndim == 1:
            return self
        return HeaveComponents(self.frequency[index], self.amplitude[index], self.phase[index])

    def to_dict(self) -> dict:
        """``{"frequency": [...], "amplitude": [...], "phase": [...]}`` as nested lists."""
        return {name: getattr(self, name).tolist() for name in ("frequency", "amplitude", "phase")}

    @classmethod
    def from_dict(cls, data) -> HeaveComponents:
        """The inverse of :meth:`to_dict`; keys ``frequency``, ``amplitude``, ``phase``."""
        keys = {"frequency", "amplitude", "phase"}
        if set(data) != keys:
            raise ModelError(
                f"option 'heave_components': keys must be {sorted(keys)} (got {sorted(data)})"
            )
        return cls(data["frequency"], data["amplitude"], data["phase"])

    def to_json(self) -> str:
        """JSON text of :meth:`to_dict`; floats round-trip exactly."""
        return json.dumps(self.to_dict())

    @classmethod
    def from_json(cls, text: str) -> HeaveComponents:
        """The inverse of :meth:`to_json`."""
        return cls.from_dict(json.loads(text))


def wave_uniforms(wave_seed, size: int) -> np.ndarray:
    """The pinned uniform draws of Eq. (3.9), ``(n_samples, size)`` numbers in [0, 1) [-].

    Parameters
    ----------
    wave_seed : array_like
        Integer-valued seeds in [0, 2**53), shape (n_samples,) or scalar.
    size : int
        Draws per seed: 2N, or 3N with Rayleigh amplitudes.

    Returns
    -------
    numpy.ndarray
        ``x_j = (bits_j >> 11)·2⁻⁵³`` with ``bits = PCG64(wave_seed).random_raw(size)``, shape
        (n_samples, size). Bit for bit ``numpy.random.default_rng(wave_seed).random(size)``.

    Notes
    -----
    Each seed is its own stream (PCG64 seeded through ``SeedSequence(wave_seed)``), so the
    generator is called once per distinct seed: that Python loop is forced by the pinning.
    Repeated seeds (several instants per seed) are drawn once.

    Examples
    --------
    >>> wave_uniforms(12345, 8)[0, :2]
    array([0.22733602, 0.31675834])
    """
    seeds = np.atleast_1d(np.asarray(wave_seed, dtype=float))
    status = sea_state_violations(wave_seed=seeds)
    if np.any(status != ""):
        bad = seeds[status != ""][0]
        raise ModelError(f"wave_uniforms: wave_seed = {bad:g} is not an integer in [0, 2**53)")
    unique, inverse = np.unique(seeds, return_inverse=True)
    bits = np.empty((unique.size, size), dtype=np.uint64)
    for row, seed in enumerate(unique):
        bits[row] = np.random.PCG64(int(seed)).random_raw(size)
    return ((bits >> np.uint64(11)) * 2.0**-53)[inverse.ravel()]


def sea_state_violations(
    significant_wave_height=None,
    peak_period=None,
    peak_enhancement=None,
    wave_seed=None,
    disconnect_time=None,
) -> np.ndarray:
    """Per-sample reason ('' when fine) for sea-state factor values out of range (§4.2).

    These are flagged per sample by the solver, not raised, like ``physical_violations``.

    Parameters
    ----------
    significant_wave_height : array_like, optional
        Hs, must be > 0 [m].
    peak_period : array_like, optional
        Tp, must be > 0 [s].
    peak_enhancement : array_like, optional
        γ, must be in [1, 7] [-].
    wave_seed : array_like, optional
        Must be integer-valued in [0, 2**53) [-].
    disconnect_time : array_like, optional
        t_d, must be in [0, 3600] [s].

    Returns
    -------
    numpy.ndarray of str (object)
        ``""`` or ``"invalid input: ..."``, the broadcast shape of the factors given.

    Examples
    --------
    >>> list(sea_state_violations(significant_wave_height=[6.0, -1.0]))
    ['', 'invalid input: significant_wave_height must be > 0 m']
    """

    def values(x):
        return np.asarray(x, dtype=float)

    checks = []
    if significant_wave_height is not None:
        hs = values(significant_wave_height)
        checks.append((~((hs > 0) & np.isfinite(hs)), "significant_wave_height must be > 0 m"))
    if peak_period is not None:
        tp = values(peak_period)
        checks.append((~((tp > 0) & np.isfinite(tp)), "peak_period must be > 0 s"))
    if peak_enhancement is not None:
        gamma = values(peak_enhancement)
        checks.append((~((gamma >= 1.0) & (gamma <= 7.0)), "peak_enhancement must be in [1, 7]"))
    if wave_seed is not None:
        seed = values(wave_seed)
        with np.errstate(invalid="ignore"):
            integral = np.isfinite(seed) & (seed == np.floor(seed))
        checks.append(
            (
                ~(integral & (seed >= 0) & (seed < SEED_LIMIT)),
                "wave_seed must be an integer in [0, 2**53)",
            )
        )
    if disconnect_time is not None:
        td = values(disconnect_time)
        checks.append(
            (
                ~((td >= 0.0) & (td <= MAX_DISCONNECT_TIME)),
                f"disconnect_time must be in [0, {MAX_DISCONNECT_TIME:g}] s",
            )
        )
    shape = np.broadcast_shapes(*(violated.shape for violated, _ in checks)) if checks else ()
    reasons = np.full(shape, "", dtype=object)
    for violated, text in checks:
        fresh = np.broadcast_to(violated, shape) & (reasons == "")
        reasons[fresh] = "invalid input: " + text
    return reasons


def heave_components(
    *,
    wave_seed,
    significant_wave_height=None,
    peak_period=None,
    peak_enhancement=None,
    wave_spectrum="jonswap",
    spectrum_normalisation="dnv",
    rao="sdof",
    wave_components: int = 256,
    frequency_band=(0.5, 4.0),
    component_amplitudes="rayleigh",
) -> HeaveComponents:
    """Seeded random-phase heave components of a sea state, one row per sample (§3.1-3.5).

    Parameters
    ----------
    wave_seed : array_like
        Integer-valued seed in [0, 2**53) per sample [-].
    significant_wave_height : array_like, optional
        Hs > 0 [m]; required with JONSWAP; with a table it scales the table (§1.2).
    peak_period : array_like, optional
        Tp > 0 [s]; required with JONSWAP, not allowed with a table.
    peak_enhancement : array_like, optional
        γ in [1, 7] [-]; JONSWAP only, default 3.3.
    wave_spectrum : "jonswap" or SpectrumTable, default "jonswap"
    spectrum_normalisation : {"dnv", "exact"}, default "dnv"
        See :func:`~recoil_uq.model.physics.spectrum.jonswap_normalisation`.
    rao : str or HeaveRAO or SdofRAO or UnityRAO, default "sdof"
        See :func:`resolve_rao`.
    wave_components : int, default 256
        N, in [1, 4096].
    frequency_band : (float, float), default (0.5, 4.0)
        (b_lo, b_hi), band ``[b_lo·ωp, b_hi·ωp]`` with 0 < b_lo < b_hi [-]; a table uses its
        own range [ω₁, ω_M].
    component_amplitudes : {"rayleigh", "deterministic"}, default "rayleigh"
        Eq. (3.4), or ``c_k = c̄_k``.

    Returns
    -------
    HeaveComponents
        Realisation-time components, arrays (n_samples, N); the per-sample factors broadcast
        to (n_samples,), scalars giving n_samples = 1. Apply
        :meth:`HeaveComponents.at_disconnect` for model time.

    Raises
    ------
    ModelError
        For a bad option, a missing or disallowed factor, or a sample flagged by
        :func:`sea_state_violations` (flag and leave those out first).

    Notes
    -----
    With ``u, v[, w]`` of :func:`wave_uniforms` (3.9), in this order (§3.5):

    .. math::

        Δω = (ω_{hi} - ω_{lo})/N \\quad (3.1), \\qquad ω_k = ω_{lo} + (k + u_k)Δω \\quad (3.2)

        a_k = \\sqrt{2 S(ω_k) Δω}, \\quad \\bar c_k = |H(ω_k)|\\,a_k \\quad (3.3)

        c_k = \\bar c_k \\sqrt{-\\ln(1 - w_k)} \\quad (3.4), \\qquad
        ψ_k = 2π v_k + φ_H(ω_k) \\quad (3.5)

    A random frequency inside each equal bin makes the ensemble autocovariance exactly the
    target at every lag and the record aperiodic; Rayleigh amplitudes make it Gaussian for
    every N [4]_. ``−ln(1 − w)`` is evaluated as ``−log1p(−w)``. Changing N changes every
    component (the draw is not a prefix).

    References
    ----------
    .. [4] Tucker, Challenor & Carter (1984), Appl. Ocean Res. 6:118-122.

    Examples
    --------
    >>> c = heave_components(wave_seed=[0, 1], significant_wave_height=6.0, peak_period=12.0)
    >>> c.amplitude.shape
    (2, 256)
    """
    n = _check_integer("wave_components", wave_components, 1, MAX_COMPONENTS)
    band = _check_band(frequency_band)
    rayleigh = (
        check_choice("component_amplitudes", component_amplitudes, ("rayleigh", "deterministic"))
        == "rayleigh"
    )
    check_choice("spectrum_normalisation", spectrum_normalisation, ("dnv", "exact"))
    response = resolve_rao(rao)
    table = wave_spectrum if isinstance(wave_spectrum, SpectrumTable) else None
    if table is None:
        check_choice("wave_spectrum", wave_spectrum, ("jonswap",))
        missing = [
            name
            for name, value in (
                ("significant_wave_height", significant_wave_height),
                ("peak_period", peak_period),
            )
            if value is None
        ]
        if missing:
            raise ModelError(f"wave_spectrum='jonswap' needs factor(s) {missing}")
        peak_enhancement = 3.3 if peak_enhancement is None else peak_enhancement
    else:
        unused = [
            name
            for name, value in (
                ("peak_period", peak_period),
                ("peak_enhancement", peak_enhancement),
            )
            if value is not None
        ]
        if unused:
            raise ModelError(f"wave_spectrum=SpectrumTable does not use factor(s) {unused}")
    factors = {
        "wave_seed": wave_seed,
        "significant_wave_height": significant_wave_height,
        "peak_period": peak_period,
        "peak_enhancement": peak_enhancement,
    }
    given = {name: value for name, value in factors.items() if value is not None}
    columns = dict(
        zip(
            given,
            np.broadcast_arrays(
                *(np.atleast_1d(np.asarray(value, dtype=float)) for value in given.values())
            ),
        )
    )
    if any(column.ndim != 1 for column in columns.values()):
        raise ModelError("heave_components: the factors must be scalars or 1-D per-sample arrays")
    status = sea_state_violations(**columns)
    bad = np.flatnonzero(status != "")
    if bad.size:
        raise ModelError(
            f"heave_components: sample {bad[0]} has {status[bad[0]]}; flag such "
            "samples with sea_state_violations and leave them out"
        )

    draws = wave_uniforms(columns["wave_seed"], (3 if rayleigh else 2) * n)
    u, v, w = draws[:, :n], draws[:, n : 2 * n], draws[:, 2 * n :]
    k = np.arange(n)
    if table is None:
        hs, tp, gamma = (
            columns[name][:, None]
            for name in ("significant_wave_height", "peak_period", "peak_enhancement")
        )
        peak = TWO_PI / tp
        low, high = band[0] * peak, band[1] * peak
    else:
        low, high = table.frequency[0], table.frequency[-1]
    step = (high - low) / n
    omega = low + (k + u) * step
    if table is None:
        density = jonswap_spectrum(omega, hs, tp, gamma, spectrum_normalisation)
    else:
        density = table(omega)
        if "significant_wave_height" in columns:
            if table.significant_wave_height == 0.0:
                raise ModelError(
                    "option 'wave_spectrum': the table has no energy; it cannot be "
                    "scaled to significant_wave_height"
                )
            density = (
                density
                * (columns["significant_wave_height"][:, None] / table.significant_wave_height) ** 2
            )
    wave_amplitude = np.sqrt(2.0 * density * step)
    gain, rao_phase = response(omega)
    mean_amplitude = gain * wave_amplitude
    amplitude = mean_amplitude * np.sqrt(-np.log1p(-w)) if rayleigh else mean_amplitude
    return HeaveComponents(omega, amplitude, TWO_PI * v + rao_phase)


def regular_components(amplitude, frequency, phase, disconnect_time=0.0) -> HeaveComponents:
    """The regular wave ``A·sin(ω t + φ)`` as one component per sample (§3.9).

    Parameters
    ----------
    amplitude : array_like
        A >= 0 [m], per sample.
    frequency : array_like
        ω > 0 [rad/s].
    phase : array_like
        φ, the phase at the disconnection t = 0 [rad].
    disconnect_time : array_like, default 0.0
        t_d [s]; the component gets ``ψ = φ − ω·t_d``, so that
        ``components.at_disconnect(t_d)`` gives ``A·sin(ω t + φ)`` for every t.

    Returns
    -------
    HeaveComponents
        Arrays (n_samples, 1).

    Examples
    --------
    >>> from recoil_uq.model.physics.heave_statistics import heave_motion
    >>> c = regular_components(2.21, np.pi / 5, np.pi / 2)
    >>> print(f"{float(heave_motion(c, 0.0)[0]):.2f}")
    2.21
    """
    a, omega, phi, td = np.broadcast_arrays(
        *(
            np.atleast_1d(np.asarray(x, dtype=float))
            for x in (amplitude, frequency, phase, disconnect_time)
        )
    )
    return HeaveComponents(omega[:, None], a[:, None], (phi - omega * td)[:, None])
