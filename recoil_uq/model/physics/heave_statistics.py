"""Evaluating a realisation and its statistics (seastate-spec §3.7-3.8, §4.3): the heave
x0(t) and its derivatives, the heave at the disconnection, spectral moments, significant
heave, zero-crossing period and autocorrelation of :class:`HeaveComponents`.

Pure functions of :class:`~recoil_uq.model.physics.realisation.HeaveComponents`; SI units.

References
----------
.. [1] recoil_uq seastate-spec (/work/shared/seastate-spec.md): equation numbers (3.7)-(3.8).
"""

from __future__ import annotations

import numpy as np

from recoil_uq.errors import ModelError
from recoil_uq.model.physics.realisation import HeaveComponents
from recoil_uq.model.physics.wave_tables import TWO_PI

__all__ = [
    "heave_motion",
    "heave_at_disconnect",
    "spectral_moment",
    "significant_heave",
    "heave_zero_crossing_period",
    "autocorrelation",
]


def heave_motion(components: HeaveComponents, time, derivative: int = 0, disconnect_time=0.0):
    """Piston heave x0(t), its rate or its acceleration at model times t, Eqs. (3.7)-(3.8).

    Parameters
    ----------
    components : HeaveComponents
        Realisation-time components, (K,) or (n_samples, K).
    time : array_like
        Model times t, scalar or 1-D (n_times,), shared by every sample [s].
    derivative : {0, 1, 2}, default 0
        0: x0 [m]; 1: ẋ0 [m/s]; 2: ẍ0 [m/s²].
    disconnect_time : array_like, default 0.0
        t_d [s], scalar or (n_samples,); ``x0(t) = x(t + t_d)``.

    Returns
    -------
    numpy.ndarray
        Shape ``components.frequency.shape[:-1] + time.shape`` [m, m/s or m/s²].

    Notes
    -----
    .. math::

        x_0^{(n)}(t) = \\sum_k c_k ω_k^n \\sin(ω_k t + ψ_k + ω_k t_d + nπ/2) \\quad (3.7, 3.8)

    On an evenly spaced grid of at least 256 times (``numpy.arange``, ``linspace``) the sum
    is evaluated by angle addition over blocks of √n_times steps, two small matrix products
    per sample instead of one sine per time and component; it agrees with the direct sum to
    round-off (≤ 1e-12 m up to t + t_d = 3600 s).

    Examples
    --------
    >>> from recoil_uq.model.physics.realisation import regular_components
    >>> c = regular_components(1.0, 0.5, 0.0)
    >>> heave_motion(c, [0.0, np.pi], derivative=1).round(12)
    array([[0.5, 0. ]])
    """
    if derivative not in (0, 1, 2):
        raise ModelError(f"heave_motion: derivative = {derivative!r} is not one of 0, 1, 2")
    shifted = components.at_disconnect(disconnect_time)
    omega = shifted.frequency
    amplitude = shifted.amplitude * omega**derivative
    phase = shifted.phase + derivative * (np.pi / 2.0)
    t = np.asarray(time, dtype=float)
    if t.ndim > 1:
        raise ModelError(f"heave_motion: time must be a scalar or 1-D (got shape {t.shape})")
    flat = np.atleast_1d(t)
    lead = omega.shape[:-1]
    omega2, amplitude2, phase2 = (x.reshape(-1, omega.shape[-1]) for x in (omega, amplitude, phase))
    if flat.size >= 256 and _evenly_spaced(flat):
        values = _sum_on_grid(
            omega2, amplitude2, phase2, flat[0], (flat[-1] - flat[0]) / (flat.size - 1), flat.size
        )
    else:
        values = np.empty((omega2.shape[0], flat.size))
        chunk = max(1, 2**21 // (omega2.size or 1))
        for start in range(0, flat.size, chunk):
            block = flat[start : start + chunk]
            argument = omega2[:, None, :] * block[None, :, None] + phase2[:, None, :]
            values[:, start : start + chunk] = np.sum(
                amplitude2[:, None, :] * np.sin(argument), axis=-1
            )
    return values.reshape(lead + t.shape)


def _evenly_spaced(t: np.ndarray) -> bool:
    """True when ``t_j = t_0 + j·Δt`` to round-off."""
    step = (t[-1] - t[0]) / (t.size - 1)
    grid = t[0] + np.arange(t.size) * step
    return bool(np.max(np.abs(t - grid)) <= 8.0 * np.finfo(float).eps * np.max(np.abs(t)))


def _sum_on_grid(omega, amplitude, phase, start, step, count):
    """``Σ_k c_k sin(ω_k (start + j·step) + ψ_k)`` for j < count, (n, count).

    With ``t = T_m + s_b`` (block anchors T_m = start + m·B·step, offsets s_b = b·step):
    ``sin(ω t + ψ) = sin(ω T_m + ψ)·cos(ω s_b) + cos(ω T_m + ψ)·sin(ω s_b)``, a (B, 2K) by
    (2K, M) product per sample. The rotations ``exp(iω s_b)`` and ``exp(iω (T_m − start))``
    are running products of one rotation each, so the whole grid costs 3K complex
    exponentials per sample; their round-off grows as √n_times·ε only.
    """
    block = int(np.ceil(np.sqrt(count)))
    blocks = -(-count // block)
    values = np.empty((omega.shape[0], blocks * block))
    for row, (w, c, psi) in enumerate(zip(omega, amplitude, phase)):
        inner = _powers(np.ones(w.size), np.exp(1j * w * step), block)  # (B, K)
        outer = _powers(
            c * np.exp(1j * (w * start + psi)), np.exp(1j * w * (block * step)), blocks
        ).T
        left = np.hstack([inner.real, inner.imag])
        right = np.vstack([outer.imag, outer.real])
        values[row] = (left @ right).T.ravel()
    return values[:, :count]


def _powers(first, rotation, count):
    """Rows ``first·rotation^j`` for j < count, by a running product."""
    rows = np.empty((count, first.size), dtype=complex)
    rows[0], rows[1:] = first, rotation
    return np.cumprod(rows, axis=0)


def heave_at_disconnect(components: HeaveComponents, disconnect_time=0.0):
    """Heave and heave velocity at the disconnection, ``(x0(0) [m], ẋ0(0) [m/s])`` (§3.8, §4.3).

    Parameters
    ----------
    components : HeaveComponents
        Realisation-time components.
    disconnect_time : array_like, default 0.0
        t_d [s], scalar or (n_samples,).

    Returns
    -------
    tuple of numpy.ndarray
        ``x(t_d) = Σ c_k sin(ψ_k + ω_k t_d)`` and ``ẋ(t_d) = Σ c_k ω_k cos(ψ_k + ω_k t_d)``,
        shape (n_samples,) or scalar for shared components.

    Examples
    --------
    >>> from recoil_uq.model.physics.realisation import regular_components
    >>> x0, v0 = heave_at_disconnect(regular_components(2.0, 0.5, np.pi / 2))
    >>> print(f"{float(x0[0]):.3f} {float(v0[0]):.3f}")
    2.000 0.000
    """
    shifted = components.at_disconnect(disconnect_time)
    c, omega, phase = shifted.amplitude, shifted.frequency, shifted.phase
    return np.sum(c * np.sin(phase), axis=-1), np.sum(c * omega * np.cos(phase), axis=-1)


def spectral_moment(components: HeaveComponents, order: int):
    """Realisation spectral moment ``m_n = ½ Σ_k c_k² ω_k^n`` (§3.4) [m²·(rad/s)^n].

    Parameters
    ----------
    components : HeaveComponents
    order : int
        n >= 0.

    Returns
    -------
    numpy.ndarray
        Shape (n_samples,), or scalar for shared components.

    Examples
    --------
    >>> from recoil_uq.model.physics.realisation import regular_components
    >>> float(spectral_moment(regular_components(2.0, 0.5, 0.0), 2)[0])
    0.5
    """
    return 0.5 * np.sum(components.amplitude**2 * components.frequency**order, axis=-1)


def significant_heave(components: HeaveComponents):
    """Spectral significant heave (double amplitude) of the realisation, ``4·√m0`` [m] (§4.3).

    Parameters
    ----------
    components : HeaveComponents

    Returns
    -------
    numpy.ndarray
        ``4·sqrt(Σ c_k²/2)``; ``2√2·A`` for a regular wave. Shape (n_samples,).

    Notes
    -----
    With Rayleigh amplitudes it scatters between realisations with CV ≈ 1/(2√N_eff); its
    ensemble mean square is the band integral ``16·∫|H|²S dω`` (§3.3).

    Examples
    --------
    >>> from recoil_uq.model.physics.realisation import regular_components
    >>> print(f"{float(significant_heave(regular_components(1.0, 0.5, 0.0))[0]):.4f}")
    2.8284
    """
    return 4.0 * np.sqrt(spectral_moment(components, 0))


def heave_zero_crossing_period(components: HeaveComponents):
    """Mean zero-crossing period of the realisation, ``2π·√(m0/m2)`` [s] (§4.3).

    Parameters
    ----------
    components : HeaveComponents

    Returns
    -------
    numpy.ndarray
        ``2π/ω`` for a regular wave; NaN for a realisation without heave. Shape (n_samples,).

    Examples
    --------
    >>> from recoil_uq.model.physics.realisation import regular_components
    >>> print(f"{float(heave_zero_crossing_period(regular_components(1.0, 0.5, 0.0))[0]):.4f}")
    12.5664
    """
    with np.errstate(invalid="ignore"):
        return TWO_PI * np.sqrt(spectral_moment(components, 0) / spectral_moment(components, 2))


def autocorrelation(components: HeaveComponents, lag):
    """Time-averaged autocorrelation of one realisation, ``ρ(s) = Σc_k² cos(ω_k s)/Σc_k²`` [-].

    Parameters
    ----------
    components : HeaveComponents
    lag : array_like
        s, scalar or 1-D [s].

    Returns
    -------
    numpy.ndarray
        Shape ``components.frequency.shape[:-1] + lag.shape``.

    Notes
    -----
    A record that repeats after T has ``|ρ(T)| = 1``; randomised bin frequencies (3.2)
    leave ``|ρ|`` of order ``1/√(2 N_eff)`` at large lags, ``N_eff = (Σc²)²/Σc⁴`` (§3.2).

    Examples
    --------
    >>> from recoil_uq.model.physics.realisation import regular_components
    >>> float(autocorrelation(regular_components(1.0, 0.5, 0.0), 2 * np.pi)[0].round(12))
    -1.0
    """
    weight = components.amplitude**2 / np.sum(components.amplitude**2, axis=-1, keepdims=True)
    cosine = HeaveComponents(components.frequency, weight, np.full_like(weight, np.pi / 2.0))
    return heave_motion(cosine, lag)
