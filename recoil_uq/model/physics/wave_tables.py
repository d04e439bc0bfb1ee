"""Helpers the wave modules share: 2π, frozen table arrays, the column checks of a table
(:class:`~recoil_uq.model.physics.spectrum.SpectrumTable`,
:class:`~recoil_uq.model.physics.rao.HeaveRAO`) and the check of a choice option.

Below the spectrum, RAO and realisation modules, so none of them imports another for these.
"""

from __future__ import annotations

import numpy as np

from recoil_uq.errors import ModelError

__all__ = ["TWO_PI", "freeze", "check_choice", "table_columns"]

#: 2π, the period of a phase [rad].
TWO_PI = 2.0 * np.pi


def freeze(instance, **arrays) -> None:
    """Store read-only float copies on a frozen dataclass (tables are shared constants)."""
    for name, array in arrays.items():
        array = np.array(array, dtype=float)
        array.flags.writeable = False
        object.__setattr__(instance, name, array)


def check_choice(option: str, value, allowed):
    if not isinstance(value, str) or value not in allowed:
        raise ModelError(
            f"option {option!r} = {value!r} is not one of {', '.join(repr(a) for a in allowed)}"
        )
    return value


def table_columns(option: str, columns) -> list[np.ndarray]:
    """Check (name, values, unit, low, strict_low) columns of a table; return float arrays.

    Shared by :class:`~recoil_uq.model.physics.spectrum.SpectrumTable` and
    :class:`~recoil_uq.model.physics.rao.HeaveRAO`: at least 2 rows, equal lengths,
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
