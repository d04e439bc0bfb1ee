"""Wave spectra (seastate-spec §1): JONSWAP in the DNV-RP-C205 form and a user table.

Pure functions and a frozen dataclass; SI units, angular frequency ω [rad/s], one-sided
densities [m²·s/rad].

References
----------
.. [1] DNV-RP-C205 (2010), Environmental conditions and environmental loads, §3.5.5
   (JONSWAP spectrum, peak enhancement factor). Current edition DNVGL-RP-C205:2019.
.. [2] K. Hasselmann et al. (1973), Measurements of wind-wave growth and swell decay during
   the Joint North Sea Wave Project (JONSWAP), Dtsch. Hydrogr. Z. A8(12).
.. [3] recoil_uq seastate-spec (/work/shared/seastate-spec.md): equation numbers (1.1)-(1.5).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from scipy.integrate import quad

from recoil_uq.model.physics.wave_tables import TWO_PI, check_choice, freeze, table_columns

__all__ = [
    "jonswap_spectrum",
    "jonswap_normalisation",
    "dnv_peak_enhancement",
    "SpectrumTable",
]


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
    check_choice("spectrum_normalisation", normalisation, ("dnv", "exact"))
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
    :func:`~recoil_uq.model.physics.realisation.heave_components`, the table is scaled by
    ``(Hs/Hm0_table)²`` with

    .. math:: H_{m0,table} = 4\\sqrt{\\textstyle\\int S\\,dω} \\quad \\text{(trapezoid, exact here)}

    Examples
    --------
    >>> print(f"{SpectrumTable([0.5, 1.0], [2.0, 2.0]).significant_wave_height:.1f}")
    4.0
    """

    frequency: np.ndarray
    density: np.ndarray

    def __post_init__(self):
        frequency, density = table_columns(
            "wave_spectrum",
            [
                ("frequency", self.frequency, "rad/s", 0.0, True),
                ("density", self.density, "m2 s/rad", 0.0, False),
            ],
        )
        freeze(self, frequency=frequency, density=density)

    @property
    def significant_wave_height(self) -> float:
        """Hm0 of the table, ``4·sqrt(∫S dω)`` by the trapezoid rule [m]."""
        return 4.0 * float(np.sqrt(np.trapezoid(self.density, self.frequency)))

    def __call__(self, frequency):
        """S(ω), linear between rows and 0 outside [ω₁, ω_M] [m²·s/rad]."""
        return np.interp(frequency, self.frequency, self.density, left=0.0, right=0.0)
