"""Irregular vessel heave: wave spectrum, heave RAO and random-phase realisation (seastate-spec).

The heave of the tensioner piston in an irregular sea is a finite sum of sinusoids,
``x(τ) = Σ_k c_k·sin(ω_k τ + ψ_k)`` in realisation time τ, with model time ``t = τ − t_d``
from the disconnect instant ``t_d`` (seastate-spec §3). This module builds the components
(frequency, amplitude, phase) from a JONSWAP spectrum or a user table, a heave RAO and a
pinned random generator, and evaluates the heave and its statistics. Pure functions and
frozen dataclasses only; arrays are (sample, component). SI units, phases in radians.

References
----------
.. [1] DNV-RP-C205 (2010), Environmental conditions and environmental loads, §3.5.5
   (JONSWAP spectrum, peak enhancement factor). Current edition DNVGL-RP-C205:2019.
.. [2] K. Hasselmann et al. (1973), Measurements of wind-wave growth and swell decay during
   the Joint North Sea Wave Project (JONSWAP), Dtsch. Hydrogr. Z. A8(12).
.. [3] J.J. Jensen, A.E. Mansour, A.S. Olsen (2004), Estimation of ship motions using
   closed-form expressions, Ocean Eng. 31:61-85, doi:10.1016/S0029-8018(03)00108-2.
.. [4] M.J. Tucker, P.G. Challenor, D.J.T. Carter (1984), Numerical simulation of a random
   sea: a common error and its effect upon wave group statistics, Appl. Ocean Res. 6:118-122.
.. [5] recoil_uq seastate-spec (/work/shared/seastate-spec.md): equation numbers (1.1)-(3.10).
"""

from __future__ import annotations

import csv
import functools
import json
from dataclasses import dataclass

import numpy as np
from scipy.integrate import quad

from recoil_uq.errors import ModelError

__all__ = [
    "jonswap_spectrum",
    "jonswap_normalisation",
    "dnv_peak_enhancement",
    "SpectrumTable",
    "HeaveRAO",
    "SdofRAO",
    "UnityRAO",
    "GENERIC_DRILLSHIP_HEAD",
    "GENERIC_DRILLSHIP_BEAM",
    "RAO_NAMES",
    "resolve_rao",
    "rao_from_columns",
    "read_rao_csv",
    "HeaveComponents",
    "wave_uniforms",
    "sea_state_violations",
    "heave_components",
    "regular_components",
    "heave_motion",
    "heave_at_disconnect",
    "spectral_moment",
    "significant_heave",
    "heave_zero_crossing_period",
    "autocorrelation",
]

#: 2π, the period of a phase [rad].
TWO_PI = 2.0 * np.pi
#: Largest wave_seed + 1: seeds are integers in [0, 2**53), exact in float64 (§3.5).
SEED_LIMIT = 2**53
#: Accepted range of wave_components N (§4.1).
MAX_COMPONENTS = 4096
#: Accepted range of the disconnect instant t_d [s] (§4.2).
MAX_DISCONNECT_TIME = 3600.0


# ------------------------------------------------------------------------------ helpers


def _freeze(instance, **arrays) -> None:
    """Store read-only float copies on a frozen dataclass (tables are shared constants)."""
    for name, array in arrays.items():
        array = np.array(array, dtype=float)
        array.flags.writeable = False
        object.__setattr__(instance, name, array)


def _check_choice(option: str, value, allowed):
    if not isinstance(value, str) or value not in allowed:
        raise ModelError(
            f"option {option!r} = {value!r} is not one of {', '.join(repr(a) for a in allowed)}"
        )
    return value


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


# --------------------------------------------------------------------------- spectrum (§1)


def jonswap_normalisation(peak_enhancement, normalisation: str = "dnv"):
    """Normalising factor A_γ of the JONSWAP spectrum, Eq. (1.3) [-].

    Parameters
    ----------
    peak_enhancement : array_like
        Peak enhancement factor γ, valid in [1, 7] [-].
    normalisation : {"dnv", "exact"}
        ``"dnv"``: the closed form of DNV-RP-C205 [1]_. ``"exact"``: the factor that makes
        ``m0 = Hs²/16``; it depends on γ only and is computed once per γ by adaptive
        quadrature to a relative accuracy better than 1e-10.

    Returns
    -------
    numpy.ndarray
        A_γ, the shape of ``peak_enhancement`` [-].

    Notes
    -----
    .. math::

        A_γ^{dnv} = 1 - 0.287 \\ln γ, \\qquad
        A_γ^{exact} = \\frac{H_s^2/16}
                           {\\int_0^\\infty S_{PM}(ω)\\,γ^{\\exp[-(ω-ω_p)^2/(2σ^2ω_p^2)]}\\,dω}

    (seastate-spec §1.1). With ``x = ω/ωp`` and ``Hs = 4`` the integral is
    ``1 + ∫ 5x⁻⁵ e^{−1.25x⁻⁴} (γ^G − 1) dx``: the PM part integrates to 1 exactly, and the
    remainder is confined near the peak, where quadrature is accurate.

    References
    ----------
    .. [1] DNV-RP-C205 (2010) §3.5.5.

    Examples
    --------
    >>> print(f"{float(jonswap_normalisation(3.3)):.6f}")
    0.657344
    """
    gamma = np.asarray(peak_enhancement, dtype=float)
    _check_choice("spectrum_normalisation", normalisation, ("dnv", "exact"))
    if normalisation == "dnv":
        return 1.0 - 0.287 * np.log(gamma)
    unique, inverse = np.unique(gamma, return_inverse=True)
    return np.array([_exact_normalisation(float(g)) for g in unique])[inverse].reshape(gamma.shape)


@functools.lru_cache(maxsize=256)
def _exact_normalisation(gamma: float) -> float:
    def excess(x, sigma):
        peak = np.exp(-((x - 1.0) ** 2) / (2.0 * sigma**2))
        return 5.0 * x**-5 * np.exp(-1.25 * x**-4) * (gamma**peak - 1.0)

    below, _ = quad(excess, 0.0, 1.0, args=(0.07,), epsabs=1e-14, epsrel=1e-12, limit=200)
    above, _ = quad(excess, 1.0, np.inf, args=(0.09,), epsabs=1e-14, epsrel=1e-12, limit=200)
    return 1.0 / (1.0 + below + above)


def jonswap_spectrum(
    frequency,
    significant_wave_height,
    peak_period,
    peak_enhancement=3.3,
    normalisation: str = "dnv",
):
    """One-sided JONSWAP wave spectrum in the DNV-RP-C205 form, Eqs. (1.1)-(1.4) [m²·s/rad].

    Parameters
    ----------
    frequency : array_like
        Angular frequency ω [rad/s]; the spectrum is 0 for ω <= 0.
    significant_wave_height : array_like
        Hs [m].
    peak_period : array_like
        Tp [s].
    peak_enhancement : array_like, default 3.3
        γ [-]; 1 gives Pierson-Moskowitz. Valid in [1, 7].
    normalisation : {"dnv", "exact"}, default "dnv"
        How A_γ is set, see :func:`jonswap_normalisation`.

    Returns
    -------
    numpy.ndarray
        S(ω), all arguments broadcast together [m²·s/rad].

    Notes
    -----
    .. math::

        ω_p = 2π/T_p \\quad (1.1)

        S_{PM}(ω) = \\tfrac{5}{16} H_s^2 ω_p^4 ω^{-5} \\exp[-\\tfrac54 (ω/ω_p)^{-4}] \\quad (1.2)

        S(ω) = A_γ S_{PM}(ω)\\, γ^{\\exp[-(ω-ω_p)^2/(2σ^2ω_p^2)]} \\quad (1.3)

        σ = 0.07 \\text{ for } ω \\le ω_p, \\; 0.09 \\text{ otherwise} \\quad (1.4)

    With ``"dnv"`` the spectral ``4√m0`` is within −0.9 % / +0.12 % of Hs over γ ∈ [1, 7]
    (seastate-spec §1.1). The form is stated as reasonable for 3.6 < Tp/√Hs < 5 [1]_.

    References
    ----------
    .. [1] DNV-RP-C205 (2010) §3.5.5.
    .. [2] Hasselmann et al. (1973), Dtsch. Hydrogr. Z. A8(12).

    Examples
    --------
    >>> print(f"{float(jonswap_spectrum(2 * np.pi / 12, 6.0, 12.0)):.4f}")
    13.3534
    """
    omega = np.asarray(frequency, dtype=float)
    hs = np.asarray(significant_wave_height, dtype=float)
    peak = TWO_PI / np.asarray(peak_period, dtype=float)
    gamma = np.asarray(peak_enhancement, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        pierson_moskowitz = (
            5.0 / 16.0 * hs**2 * peak**4 * omega**-5.0 * np.exp(-1.25 * (omega / peak) ** -4.0)
        )
        sigma = np.where(omega <= peak, 0.07, 0.09)
        shape = gamma ** np.exp(-((omega - peak) ** 2) / (2.0 * sigma**2 * peak**2))
        density = jonswap_normalisation(gamma, normalisation) * pierson_moskowitz * shape
    return np.where(omega > 0.0, density, 0.0)


def dnv_peak_enhancement(significant_wave_height, peak_period):
    """Peak enhancement factor γ from Hs and Tp, the DNV-RP-C205 rule, Eq. (1.5) [-].

    Parameters
    ----------
    significant_wave_height : array_like
        Hs [m].
    peak_period : array_like
        Tp [s].

    Returns
    -------
    numpy.ndarray
        γ in [1, 5] [-].

    Notes
    -----
    With :math:`r = T_p/\\sqrt{H_s}` (Tp in s, Hs in m):

    .. math::

        γ = 5 \\; (r \\le 3.6), \\quad γ = \\exp(5.75 - 1.15 r) \\; (3.6 < r < 5),
        \\quad γ = 1 \\; (r \\ge 5) \\quad (1.5)

    References
    ----------
    .. [1] DNV-RP-C205 (2010) §3.5.5.5.

    Examples
    --------
    >>> print(f"{float(dnv_peak_enhancement(2.5, 7.0)):.4f}")
    1.9323
    """
    r = np.asarray(peak_period, dtype=float) / np.sqrt(
        np.asarray(significant_wave_height, dtype=float)
    )
    return np.where(r <= 3.6, 5.0, np.where(r < 5.0, np.exp(5.75 - 1.15 * r), 1.0))


def _table_columns(option: str, columns) -> list[np.ndarray]:
    """Check (name, values, unit, low, strict_low) columns of a table; return float arrays.

    Shared by :class:`SpectrumTable` and :class:`HeaveRAO`: at least 2 rows, equal lengths,
    finite values, the bounds, and a strictly increasing first column (the frequency).
    """
    arrays = [np.array(values, dtype=float, ndmin=1) for _, values, *_ in columns]
    lengths = [a.size for a in arrays]
    if any(a.ndim != 1 for a in arrays) or len(set(lengths)) != 1:
        names = ", ".join(name for name, *_ in columns)
        raise ModelError(
            f"option '{option}': table {names} must be 1-D of one length (got {lengths})"
        )
    if lengths[0] < 2:
        raise ModelError(f"option '{option}': table needs at least 2 rows (got {lengths[0]})")
    for (name, _, unit, low, strict), a in zip(columns, arrays):
        bad = np.flatnonzero(~np.isfinite(a) | ((a <= low) if strict else (a < low)))
        if bad.size:
            j = bad[0]
            rule = (
                "finite" if not np.isfinite(a[j]) else f"{'>' if strict else '>='} {low:g} {unit}"
            )
            raise ModelError(
                f"option '{option}': table {name} must be {rule} (row {j + 1}: {a[j]:g})"
            )
    name, _, unit, *_ = columns[0]
    steps = np.flatnonzero(np.diff(arrays[0]) <= 0.0)
    if steps.size:
        j = steps[0] + 1
        raise ModelError(
            f"option '{option}': table {name} must be strictly increasing (row "
            f"{j + 1}: {arrays[0][j]:g} after {arrays[0][j - 1]:g} {unit})"
        )
    return arrays


@dataclass(frozen=True, eq=False)
class SpectrumTable:
    """User wave spectrum: rows (ω_j, S_j), linear in ω between rows, 0 outside (§1.2).

    Parameters
    ----------
    frequency : array_like
        ω_j, strictly increasing, ω₁ > 0 [rad/s].
    density : array_like
        S_j >= 0 [m²·s/rad].

    Notes
    -----
    The realisation band is [ω₁, ω_M]. When ``significant_wave_height`` is given to
    :func:`heave_components`, the table is scaled by ``(Hs/Hm0_table)²`` with

    .. math:: H_{m0,table} = 4\\sqrt{\\textstyle\\int S\\,dω} \\quad \\text{(trapezoid, exact here)}

    Examples
    --------
    >>> print(f"{SpectrumTable([0.5, 1.0], [2.0, 2.0]).significant_wave_height:.1f}")
    4.0
    """

    frequency: np.ndarray
    density: np.ndarray

    def __post_init__(self):
        frequency, density = _table_columns(
            "wave_spectrum",
            [
                ("frequency", self.frequency, "rad/s", 0.0, True),
                ("density", self.density, "m2 s/rad", 0.0, False),
            ],
        )
        _freeze(self, frequency=frequency, density=density)

    @property
    def significant_wave_height(self) -> float:
        """Hm0 of the table, ``4·sqrt(∫S dω)`` by the trapezoid rule [m]."""
        return 4.0 * float(np.sqrt(np.trapezoid(self.density, self.frequency)))

    def __call__(self, frequency):
        """S(ω), linear between rows and 0 outside [ω₁, ω_M] [m²·s/rad]."""
        return np.interp(frequency, self.frequency, self.density, left=0.0, right=0.0)


# ------------------------------------------------------------------------------- RAO (§2)


@dataclass(frozen=True, eq=False)
class HeaveRAO:
    """Tabulated heave RAO at the moonpool: rows (ω_j, |H|_j, φ_j) (§2.2).

    Parameters
    ----------
    frequency : array_like
        ω_j, strictly increasing, ω₁ > 0 [rad/s].
    amplitude : array_like
        |H|_j >= 0 [m/m].
    phase : array_like
        φ_j, phase lead of heave over wave elevation [rad]; a lag ε is entered as −ε.

    Notes
    -----
    A wave ``a·sin(ωτ + θ)`` heaves the moonpool by ``|H|·a·sin(ωτ + θ + φ_H)`` (2.1).
    Interpolation, pinned so that seeded cases reproduce:

    .. math::

        φ'_1 = φ_1, \\quad φ'_j = φ'_{j-1} + d_j - 2π\\lfloor (d_j + π)/(2π) \\rfloor,
        \\quad d_j = φ_j - φ_{j-1} \\quad (2.2)

    ``ω <= ω₁``: ``|H|₁, φ'₁`` (long waves); ``ω₁ < ω <= ω_M``: ``numpy.interp`` of |H|
    and φ'; ``ω > ω_M``: ``|H| = 0`` (2.3).

    Examples
    --------
    >>> rao = HeaveRAO([0.2, 1.0], [1.0, 0.0], [0.0, -np.pi])
    >>> [round(float(x), 3) for x in rao(0.6)]
    [0.5, -1.571]
    """

    frequency: np.ndarray
    amplitude: np.ndarray
    phase: np.ndarray

    def __post_init__(self):
        frequency, amplitude, phase = _table_columns(
            "rao",
            [
                ("frequency", self.frequency, "rad/s", 0.0, True),
                ("amplitude", self.amplitude, "m/m", 0.0, False),
                ("phase", self.phase, "rad", -np.inf, False),
            ],
        )
        steps = np.diff(phase)
        unwrapped = np.cumsum(
            np.concatenate([phase[:1], steps - TWO_PI * np.floor((steps + np.pi) / TWO_PI)])
        )
        _freeze(self, frequency=frequency, amplitude=amplitude, phase=phase, _unwrapped=unwrapped)

    def __call__(self, frequency):
        """``(|H| [m/m], φ_H [rad])`` at ω [rad/s] by the rule (2.3)."""
        omega = np.asarray(frequency, dtype=float)
        gain = np.where(
            omega > self.frequency[-1], 0.0, np.interp(omega, self.frequency, self.amplitude)
        )
        return gain, np.interp(omega, self.frequency, self._unwrapped)


@dataclass(frozen=True)
class SdofRAO:
    """Single-degree-of-freedom heave RAO, the placeholder default ``rao="sdof"`` (§2.3).

    Parameters
    ----------
    natural_period : float, default 10.0
        Heave natural period Tn > 0 [s].
    damping_ratio : float, default 0.5
        ζ > 0 [-].

    Notes
    -----
    .. math::

        H(ω) = \\frac{1}{1 - r^2 + 2iζr}, \\quad r = \\frac{ωT_n}{2π}, \\quad
        |H| = [(1-r^2)^2 + (2ζr)^2]^{-1/2}, \\quad
        φ_H = -\\operatorname{atan2}(2ζr, 1-r^2) \\quad (2.4)

    No Smith effect or hull cancellation; the 1/r² tail over-predicts short-wave heave.

    Examples
    --------
    >>> print(f"{float(SdofRAO()(2 * np.pi / 14.1)[0]):.3f}")
    1.155
    """

    natural_period: float = 10.0
    damping_ratio: float = 0.5

    def __post_init__(self):
        for name, unit in (("natural_period", " s"), ("damping_ratio", "")):
            value = getattr(self, name)
            if not (
                isinstance(value, (int, float, np.floating, np.integer))
                and np.isfinite(value)
                and value > 0
            ):
                raise ModelError(
                    f"option 'rao': sdof {name} = {value!r}{unit} must be a finite number > 0"
                )

    def __call__(self, frequency):
        """``(|H| [m/m], φ_H [rad])`` at ω [rad/s], Eq. (2.4)."""
        r = np.asarray(frequency, dtype=float) * self.natural_period / TWO_PI
        real, imag = 1.0 - r**2, 2.0 * self.damping_ratio * r
        return 1.0 / np.hypot(real, imag), -np.arctan2(imag, real)


@dataclass(frozen=True)
class UnityRAO:
    """``rao="unity"``: H ≡ 1, the vessel follows the wave elevation (§2.6).

    Examples
    --------
    >>> UnityRAO()([0.3, 3.0])
    (array([1., 1.]), array([0., 0.]))
    """

    def __call__(self, frequency):
        """``(|H| = 1 [m/m], φ_H = 0 [rad])`` at every ω [rad/s]."""
        omega = np.asarray(frequency, dtype=float)
        return np.ones_like(omega), np.zeros_like(omega)


# Table 2.1: |H| of Eq. (2.5) (Jensen, Mansour & Olsen 2004) for a 219 m x 42 m x 12 m box
# hull, C_B 0.8, zero speed, heave at midship; phase 0 [G]. Rows by period [s].
_DRILLSHIP_PERIOD = [
    40,
    35,
    30,
    27.5,
    25,
    22.5,
    20,
    19,
    18,
    17,
    16,
    15,
    14,
    13.5,
    13,
    12.5,
    12,
    11.5,
    11,
    10.5,
    10,
    9.5,
    9,
    8.5,
    8,
    7.5,
    7,
    6.5,
    6,
    5.5,
    5,
    4.5,
    4,
    3.5,
    3,
]
_DRILLSHIP_HEAD = [
    0.9886,
    0.9805,
    0.9639,
    0.9488,
    0.9252,
    0.8865,
    0.8203,
    0.7812,
    0.7316,
    0.6684,
    0.5878,
    0.4854,
    0.3570,
    0.2826,
    0.2017,
    0.1158,
    0.0274,
    0.0584,
    0.1341,
    0.1880,
    0.2052,
    0.1729,
    0.0969,
    0.0153,
    0.0259,
    0.0210,
    0.0034,
    0.0038,
    0.0014,
    0.0034,
    0.0025,
    0.0004,
    0.0005,
    0.0002,
    0.0000,
]
_DRILLSHIP_BEAM = [
    1.0012,
    1.0020,
    1.0035,
    1.0047,
    1.0065,
    1.0092,
    1.0131,
    1.0152,
    1.0176,
    1.0203,
    1.0234,
    1.0268,
    1.0302,
    1.0318,
    1.0330,
    1.0335,
    1.0325,
    1.0285,
    1.0183,
    0.9955,
    0.9480,
    0.8568,
    0.7058,
    0.5089,
    0.3144,
    0.1645,
    0.0736,
    0.0472,
    0.0540,
    0.0551,
    0.0471,
    0.0338,
    0.0196,
    0.0083,
    0.0021,
]
_DRILLSHIP_OMEGA = TWO_PI / np.array(_DRILLSHIP_PERIOD, dtype=float)  # increasing

#: Generic drillship, head seas (β = 180°), Table 2.1: cancellation near T = 12 s.
GENERIC_DRILLSHIP_HEAD = HeaveRAO(
    _DRILLSHIP_OMEGA, _DRILLSHIP_HEAD, np.zeros(len(_DRILLSHIP_PERIOD))
)
#: Generic drillship, beam seas (β = 90°), Table 2.1: the conservative heading.
GENERIC_DRILLSHIP_BEAM = HeaveRAO(
    _DRILLSHIP_OMEGA, _DRILLSHIP_BEAM, np.zeros(len(_DRILLSHIP_PERIOD))
)

#: The RAO names the option ``rao`` accepts, and what each stands for.
RAO_NAMES = {
    "sdof": SdofRAO(),
    "unity": UnityRAO(),
    "generic_drillship_head": GENERIC_DRILLSHIP_HEAD,
    "generic_drillship_beam": GENERIC_DRILLSHIP_BEAM,
}


def resolve_rao(rao):
    """The RAO object for the option ``rao``: a name of :data:`RAO_NAMES` or an RAO object.

    Parameters
    ----------
    rao : str or HeaveRAO or SdofRAO or UnityRAO

    Returns
    -------
    HeaveRAO or SdofRAO or UnityRAO
        Callable ``rao(ω) -> (|H| [m/m], φ_H [rad])``.

    Examples
    --------
    >>> resolve_rao("sdof")
    SdofRAO(natural_period=10.0, damping_ratio=0.5)
    """
    if isinstance(rao, (HeaveRAO, SdofRAO, UnityRAO)):
        return rao
    if isinstance(rao, str) and rao in RAO_NAMES:
        return RAO_NAMES[rao]
    names = ", ".join(repr(name) for name in RAO_NAMES)
    raise ModelError(f"option 'rao' = {rao!r} is not one of {names}, a HeaveRAO or an SdofRAO")


#: Column names of an RAO table (§4.5) and what each gives: (quantity, conversion to SI).
_RAO_COLUMNS = {
    "frequency_rad_s": ("frequency", None),
    "frequency": ("frequency", None),
    "period_s": ("frequency", "period"),
    "amplitude": ("amplitude", None),
    "phase_rad": ("phase", None),
    "phase": ("phase", None),
    "phase_deg": ("phase", "degrees"),
}


def rao_from_columns(columns) -> HeaveRAO:
    """A :class:`HeaveRAO` from named columns, rows in any order (§4.5).

    Parameters
    ----------
    columns : mapping of str to sequence of float
        One frequency column, ``frequency_rad_s`` (or ``frequency``) [rad/s] or
        ``period_s`` [s]; ``amplitude`` [m/m]; one phase column, ``phase_deg`` [deg] or
        ``phase_rad`` (or ``phase``) [rad]. The study-file form
        ``{frequency = [...], amplitude = [...], phase_deg = [...]}`` is such a mapping.

    Returns
    -------
    HeaveRAO
        Rows sorted by ω; periods become ``ω = 2π/T`` and degrees radians.

    Examples
    --------
    >>> rao = rao_from_columns(
    ...     {"period_s": [5, 20], "amplitude": [0.1, 1.0], "phase_deg": [-90, 0]}
    ... )
    >>> [round(float(w), 4) for w in rao.frequency], [float(p) for p in rao.phase]
    ([0.3142, 1.2566], [0.0, -1.5707963267948966])
    """
    given = {}
    for name, values in columns.items():
        if name not in _RAO_COLUMNS:
            raise ModelError(
                f"option 'rao': table column {name!r} is not one of {', '.join(_RAO_COLUMNS)}"
            )
        quantity = _RAO_COLUMNS[name][0]
        if quantity in given:
            raise ModelError(
                f"option 'rao': table gives {quantity} twice ({given[quantity][0]!r} and {name!r})"
            )
        given[quantity] = (name, values)
    missing = [q for q in ("frequency", "amplitude", "phase") if q not in given]
    if missing:
        raise ModelError(
            f"option 'rao': table has no {' or '.join(missing)} column (columns: "
            f"{', '.join(columns)})"
        )
    raw = {}
    for quantity, (name, values) in given.items():
        array = np.array(values, dtype=float, ndmin=1)
        bad = np.flatnonzero(~np.isfinite(array) | ((array <= 0) if name == "period_s" else False))
        if bad.size:
            rule = "finite and > 0 s" if name == "period_s" else "finite"
            raise ModelError(
                f"option 'rao': table {name} must be {rule} (row {bad[0] + 1}: {array[bad[0]]:g})"
            )
        conversion = _RAO_COLUMNS[name][1]
        raw[quantity] = (
            TWO_PI / array
            if conversion == "period"
            else np.deg2rad(array)
            if conversion == "degrees"
            else array
        )
    lengths = {q: raw[q].size for q in raw}
    if len(set(lengths.values())) != 1:
        raise ModelError(f"option 'rao': table columns differ in length ({lengths})")
    order = np.argsort(raw["frequency"], kind="stable")
    omega = raw["frequency"][order]
    repeated = np.flatnonzero(np.diff(omega) == 0.0)
    if repeated.size:
        rows = sorted(order[repeated[0] : repeated[0] + 2] + 1)
        raise ModelError(
            f"option 'rao': table frequency {omega[repeated[0]]:g} rad/s appears "
            f"twice (rows {rows[0]} and {rows[1]})"
        )
    return HeaveRAO(omega, raw["amplitude"][order], raw["phase"][order])


def read_rao_csv(text: str) -> HeaveRAO:
    """A :class:`HeaveRAO` from CSV text with a header naming the columns and units (§4.5).

    Parameters
    ----------
    text : str
        CSV: a header row with the column names of :func:`rao_from_columns` (e.g.
        ``period_s,amplitude,phase_deg``), then one row per frequency, in any order. Blank
        lines and lines starting with ``#`` are skipped.

    Returns
    -------
    HeaveRAO

    Examples
    --------
    >>> rao = read_rao_csv("period_s,amplitude,phase_deg\\n20,1.0,0\\n5,0.1,-90\\n")
    >>> rao.amplitude
    array([1. , 0.1])
    """
    lines = [
        line for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#")
    ]
    rows = list(csv.reader(lines))
    if not rows:
        raise ModelError("option 'rao': CSV table is empty (it needs a header and at least 2 rows)")
    header = [name.strip() for name in rows[0]]
    if len(set(header)) != len(header):
        raise ModelError(f"option 'rao': CSV header names a column twice ({', '.join(header)})")
    values = {name: [] for name in header}
    for number, row in enumerate(rows[1:], start=1):
        if len(row) != len(header):
            raise ModelError(
                f"option 'rao': CSV row {number} has {len(row)} values, the header "
                f"names {len(header)} columns ({', '.join(header)})"
            )
        for name, cell in zip(header, row):
            try:
                values[name].append(float(cell))
            except ValueError:
                raise ModelError(
                    f"option 'rao': CSV row {number}, column {name!r}: {cell.strip()!r} "
                    "is not a number"
                ) from None
    return rao_from_columns(values)


# ------------------------------------------------------------------ realisation (§3)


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
        See :func:`jonswap_normalisation`.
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
        _check_choice("component_amplitudes", component_amplitudes, ("rayleigh", "deterministic"))
        == "rayleigh"
    )
    _check_choice("spectrum_normalisation", spectrum_normalisation, ("dnv", "exact"))
    response = resolve_rao(rao)
    table = wave_spectrum if isinstance(wave_spectrum, SpectrumTable) else None
    if table is None:
        _check_choice("wave_spectrum", wave_spectrum, ("jonswap",))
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


# --------------------------------------------------------------- evaluation and statistics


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
    >>> float(autocorrelation(regular_components(1.0, 0.5, 0.0), 2 * np.pi)[0].round(12))
    -1.0
    """
    weight = components.amplitude**2 / np.sum(components.amplitude**2, axis=-1, keepdims=True)
    cosine = HeaveComponents(components.frequency, weight, np.full_like(weight, np.pi / 2.0))
    return heave_motion(cosine, lag)
