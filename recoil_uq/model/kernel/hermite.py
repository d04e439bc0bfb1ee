"""Cubic Hermite interpolants of a signal over one accepted step: its extremes and crossings.

Through the values and time derivatives at the step's two ends; extremes from the roots of
the derivative, crossings by bisection (the step fraction halved :data:`BISECTIONS` times).
"""

from __future__ import annotations

import math

from numba import njit

from recoil_uq.model.kernel.physics import (
    OPTIONS,
)

#: Bisection of a located event or crossing: the step fraction is halved this many times.
BISECTIONS = 48


# --- cubic Hermite of a signal over a step ---------------------------------------------------


@njit(**OPTIONS)
def hermite_value(y0, m0, y1, m1, h, s):
    s2 = s * s
    s3 = s2 * s
    return (
        (2 * s3 - 3 * s2 + 1) * y0
        + (s3 - 2 * s2 + s) * h * m0
        + (-2 * s3 + 3 * s2) * y1
        + (s3 - s2) * h * m1
    )


@njit(**OPTIONS)
def _critical_points(y0, m0, y1, m1, h, lo, hi):
    """(count, r1, r2): the sorted roots in (lo, hi) of the Hermite cubic's derivative."""
    a = 6.0 * (y0 - y1) + 3.0 * h * (m0 + m1)
    b = 6.0 * (y1 - y0) - h * (4.0 * m0 + 2.0 * m1)
    c = h * m0
    if a == 0.0:
        if b != 0.0:
            r = -c / b
            if lo < r < hi:
                return 1, r, hi
        return 0, hi, hi
    disc = b * b - 4.0 * a * c
    if disc < 0.0:
        return 0, hi, hi
    q = -0.5 * (b + math.copysign(math.sqrt(disc), b))
    r1 = q / a
    r2 = c / q if q != 0.0 else r1
    if r1 > r2:
        r1, r2 = r2, r1
    ok1 = lo < r1 < hi
    ok2 = lo < r2 < hi and r2 != r1
    if ok1 and ok2:
        return 2, r1, r2
    if ok1:
        return 1, r1, hi
    if ok2:
        return 1, r2, hi
    return 0, hi, hi


@njit(**OPTIONS)
def hermite_extreme(y0, m0, y1, m1, h, lo, hi, sense):
    """(value, s) of the largest (sense +1) or smallest (−1) point of the cubic on [lo, hi]."""
    best_s = lo
    best = sense * hermite_value(y0, m0, y1, m1, h, lo)
    v = sense * hermite_value(y0, m0, y1, m1, h, hi)
    if v > best:
        best, best_s = v, hi
    count, r1, r2 = _critical_points(y0, m0, y1, m1, h, lo, hi)
    if count > 0:
        v = sense * hermite_value(y0, m0, y1, m1, h, r1)
        if v > best:
            best, best_s = v, r1
    if count > 1:
        v = sense * hermite_value(y0, m0, y1, m1, h, r2)
        if v > best:
            best, best_s = v, r2
    return sense * best, best_s


@njit(**OPTIONS)
def _below(value, strict):
    return value <= 0.0 if strict else value < 0.0


@njit(**OPTIONS)
def _bisect(y0, m0, y1, m1, h, a, b, strict):
    for _ in range(BISECTIONS):
        mid = 0.5 * (a + b)
        if _below(hermite_value(y0, m0, y1, m1, h, mid), strict):
            b = mid
        else:
            a = mid
    return b


@njit(**OPTIONS)
def first_crossing(y0, m0, y1, m1, h, lo, hi, strict):
    """First s in (lo, hi] where the cubic falls from above 0 to below it (−1: none).

    "Below" is ≤ 0 (strict) or < 0; the cubic must be above 0 at ``lo``. It is cut at its
    critical points; the first piece that ends below holds the crossing, bisected.
    """
    # the cubic stays above min(y0, y1) − (4/27)·h·(|m0| + |m1|): most steps end here
    if min(y0, y1) - 4.0 / 27.0 * h * (abs(m0) + abs(m1)) > 0.0:
        return -1.0
    if _below(hermite_value(y0, m0, y1, m1, h, lo), strict):
        return -1.0
    count, r1, r2 = _critical_points(y0, m0, y1, m1, h, lo, hi)
    left = lo
    if count > 0:
        if _below(hermite_value(y0, m0, y1, m1, h, r1), strict):
            return _bisect(y0, m0, y1, m1, h, left, r1, strict)
        left = r1
    if count > 1:
        if _below(hermite_value(y0, m0, y1, m1, h, r2), strict):
            return _bisect(y0, m0, y1, m1, h, left, r2, strict)
        left = r2
    if _below(hermite_value(y0, m0, y1, m1, h, hi), strict):
        return _bisect(y0, m0, y1, m1, h, left, hi, strict)
    return -1.0


@njit(**OPTIONS)
def crossing_of(a, b, j, h, lo, hi, sign, level, strict):
    """First s in (lo, hi] where sign·(signal j − level) falls through 0 (−1: none)."""
    return first_crossing(
        sign * (a[j] - level),
        sign * a[j + 1],
        sign * (b[j] - level),
        sign * b[j + 1],
        h,
        lo,
        hi,
        strict,
    )
