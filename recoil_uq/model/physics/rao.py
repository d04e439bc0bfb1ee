"""Heave RAOs at the moonpool (seastate-spec §2): tables, the SDOF placeholder, unity, the
generic drillship of Table 2.1, and reading a table from named columns or CSV text (§4.5).

Frozen dataclasses called as ``rao(ω) -> (|H| [m/m], φ_H [rad])``.

References
----------
.. [1] J.J. Jensen, A.E. Mansour, A.S. Olsen (2004), Estimation of ship motions using
   closed-form expressions, Ocean Eng. 31:61-85, doi:10.1016/S0029-8018(03)00108-2.
.. [2] recoil_uq seastate-spec (/work/shared/seastate-spec.md): equation numbers (2.1)-(2.5).
"""

from __future__ import annotations

import csv
from dataclasses import dataclass

import numpy as np

from recoil_uq.errors import ModelError
from recoil_uq.model.physics.wave_tables import TWO_PI, freeze, table_columns

__all__ = [
    "HeaveRAO",
    "SdofRAO",
    "UnityRAO",
    "GENERIC_DRILLSHIP_HEAD",
    "GENERIC_DRILLSHIP_BEAM",
    "RAO_NAMES",
    "resolve_rao",
    "rao_from_columns",
    "read_rao_csv",
]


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
        frequency, amplitude, phase = table_columns(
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
        freeze(self, frequency=frequency, amplitude=amplitude, phase=phase, _unwrapped=unwrapped)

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
