"""Extremes of sampled signals, located between time steps (model-spec §6).

The integrator gives each signal and its time derivative at the step ends. Between two
steps the signal is taken as the cubic Hermite polynomial through those four numbers, so
a maximum and its time are not tied to the step grid: the error is that of the
interpolant, O(h⁴), like the integrator's.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "hermite_value",
    "hermite_slope",
    "hermite_extrema",
    "hermite_zero_crossing",
    "ExtremumTracker",
    "CrossingTracker",
]


def hermite_value(y0, m0, y1, m1, step, s):
    """Cubic Hermite interpolant at fraction ``s`` ∈ [0, 1] of a step of length ``step``."""
    s2 = s * s
    s3 = s2 * s
    return (
        (2 * s3 - 3 * s2 + 1) * y0
        + (s3 - 2 * s2 + s) * step * m0
        + (-2 * s3 + 3 * s2) * y1
        + (s3 - s2) * step * m1
    )


def hermite_slope(y0, m0, y1, m1, step, s):
    """Time derivative of the cubic Hermite interpolant at fraction ``s`` of the step."""
    return (
        (6 * s * s - 6 * s) * (y0 - y1) / step
        + (3 * s * s - 4 * s + 1) * m0
        + (3 * s * s - 2 * s) * m1
    )


def hermite_zero_crossing(y0, m0, y1, m1, h, iterations: int = 8):
    """Fraction of the step where the Hermite cubic from y0 >= 0 to y1 <= 0 crosses zero.

    Newton from the chord's root, kept inside [0, 1]; the signal falls through the step
    (a mud column length, a stroke or clearance reserve), so a few iterations reach round-off.
    """
    s = np.clip(y0 / (y0 - y1), 0.0, 1.0)
    for _ in range(iterations):
        value = hermite_value(y0, m0, y1, m1, h, s)
        slope = (
            (6 * s * s - 6 * s) * (y0 - y1)
            + (3 * s * s - 4 * s + 1) * h * m0
            + (3 * s * s - 2 * s) * h * m1
        )
        s = np.clip(s - value / np.where(slope < 0.0, slope, -1e-300), 0.0, 1.0)
    return s


def hermite_extrema(y0, m0, y1, m1, step):
    """Maximum and minimum of the cubic Hermite interpolant over one step.

    Returns ``(max_value, s_of_max, min_value, s_of_min)``, ``s`` the fraction of the step.
    Candidates are the two ends and the real roots in (0, 1) of the derivative
    ``a·s² + b·s + c``.
    """
    a = 6.0 * (y0 - y1) + 3.0 * step * (m0 + m1)
    b = 6.0 * (y1 - y0) - step * (4.0 * m0 + 2.0 * m1)
    c = step * m0
    with np.errstate(invalid="ignore", divide="ignore"):
        disc = np.sqrt(b * b - 4.0 * a * c)
        # Stable quadratic roots; a ≈ 0 degenerates to the linear root -c/b.
        q = -0.5 * (b + np.copysign(disc, b))
        roots = np.stack([q / a, c / q, -c / b])
    roots = np.where(np.isfinite(roots) & (roots > 0.0) & (roots < 1.0), roots, 0.0)
    candidates = np.concatenate(
        [np.zeros((1,) + np.shape(y0)), np.ones((1,) + np.shape(y0)), roots]
    )
    values = hermite_value(y0, m0, y1, m1, step, candidates)
    imax = np.argmax(values, axis=0)[None]
    imin = np.argmin(values, axis=0)[None]
    take = np.take_along_axis
    return (
        take(values, imax, 0)[0],
        take(candidates, imax, 0)[0],
        take(values, imin, 0)[0],
        take(candidates, imin, 0)[0],
    )


class ExtremumTracker:
    """Running maximum and minimum (and their times) of a signal over a batch of samples.

    Feed it the signal and its derivative at every step end with :meth:`add`, then call
    :meth:`finish`. Steps are buffered in blocks; per block only the two intervals beside
    the grid extreme of each sample are refined, so the cost per step is two row copies.
    """

    def __init__(
        self, n_samples: int, step: float, block: int = 128, min_after_first_peak: bool = False
    ):
        self.step = step
        self._values = np.empty((block + 2, n_samples))
        self._slopes = np.empty((block + 2, n_samples))
        # With min_after_first_peak the minimum is sought only once the signal has first
        # turned down: the clearance starts at 0 and rises, and that start is no fall-back.
        self._falling_since = np.ones((block + 2, n_samples), dtype=bool)
        self._has_fallen = np.zeros(n_samples, dtype=bool) if min_after_first_peak else None
        self._fill = 1  # row 0 is the (absent) left neighbour of t = 0
        self._first_index = -1  # grid index of row 0
        self.max_value = np.full(n_samples, -np.inf)
        self.max_time = np.full(n_samples, np.nan)
        self.min_value = np.full(n_samples, np.inf)
        self.min_time = np.full(n_samples, np.nan)

    def add(self, values, slopes) -> None:
        """The signal and its derivative at the next step end (first call: at t = 0)."""
        self._values[self._fill] = values
        self._slopes[self._fill] = slopes
        if self._has_fallen is not None:
            self._has_fallen |= slopes < 0.0
            self._falling_since[self._fill] = self._has_fallen
        self._fill += 1
        if self._fill == self._values.shape[0]:
            self._scan(self._fill - 1)
            self._values[:2] = self._values[-2:]
            self._slopes[:2] = self._slopes[-2:]
            self._falling_since[:2] = self._falling_since[-2:]
            self._first_index += self._fill - 2
            self._fill = 2

    def finish(self) -> ExtremumTracker:
        """Scan what is still buffered, including the last point. Returns self.

        With ``min_after_first_peak``, a signal that never turned down has its last value as
        minimum.
        """
        self._scan(self._fill)
        if self._has_fallen is not None:
            last = self._fill - 1
            never = ~self._has_fallen
            self.min_value[never] = self._values[last, never]
            self.min_time[never] = (self._first_index + last) * self.step
        return self

    def _scan(self, stop: int) -> None:
        """Refine the extremes among buffered rows 1 .. stop-1."""
        rows = slice(1, stop)
        for sign in (1.0, -1.0):
            if sign > 0:
                row = np.argmax(self._values[rows], axis=0) + 1
            else:
                grid = np.where(self._falling_since[rows], self._values[rows], np.inf)
                row = np.argmin(grid, axis=0) + 1
            best, best_time = self._refine(row, sign, stop)
            if sign < 0:  # a block with no fall-back point has no minimum to offer
                best = np.where(self._falling_since[rows].any(axis=0), best, -np.inf)
            if sign > 0:
                better = best > self.max_value
                self.max_value = np.where(better, best, self.max_value)
                self.max_time = np.where(better, best_time, self.max_time)
            else:
                best = -best
                better = best < self.min_value
                self.min_value = np.where(better, best, self.min_value)
                self.min_time = np.where(better, best_time, self.min_time)

    def _refine(self, row, sign: float, stop: int):
        """Best of ``sign``·signal on the grid point ``row`` and its two intervals."""
        take = lambda a, r: np.take_along_axis(a, r[None], 0)[0]  # noqa: E731
        y = sign * take(self._values, row)
        time = (self._first_index + row) * self.step
        best, best_time = y, time
        for left in (row - 1, row):
            right = left + 1
            exists = (self._first_index + left >= 0) & (right < stop)
            left_c, right_c = np.clip(left, 0, stop - 1), np.clip(right, 0, stop - 1)
            if sign < 0:  # the fall-back minimum: only intervals after the first turn
                exists &= take(self._falling_since, left_c)
            hi, s_hi, _, _ = hermite_extrema(
                sign * take(self._values, left_c),
                sign * take(self._slopes, left_c),
                sign * take(self._values, right_c),
                sign * take(self._slopes, right_c),
                self.step,
            )
            better = exists & (hi > best)
            best = np.where(better, hi, best)
            best_time = np.where(better, (self._first_index + left + s_hi) * self.step, best_time)
        return best, best_time


class CrossingTracker:
    """First time a signal falls to zero, per sample, located on the Hermite cubic.

    Feed the signal and its derivative at equally spaced points with :meth:`add` (first call:
    t = 0). A crossing is a step from ``y > 0`` to ``y <= 0`` (``strict=False``: from
    ``y >= 0`` to ``y < 0``). A sample that is already at or below zero where it is first
    watched (t = 0, or when it becomes ``armed``) crosses there, at ``start_time`` if given.
    ``time`` and ``slope`` (the derivative there) are NaN until a crossing.
    """

    def __init__(self, n_samples: int, step: float, strict: bool = True, check_start: bool = True):
        self.step, self.strict, self.check_start = step, strict, check_start
        self.time = np.full(n_samples, np.nan)
        self.slope = np.full(n_samples, np.nan)
        self._previous = None
        self._armed = np.zeros(n_samples, dtype=bool)
        self._index = 0

    def add(self, values, slopes, armed=None, start_time=None) -> None:
        values = np.asarray(values, dtype=float)
        armed = np.ones(values.shape, dtype=bool) if armed is None else np.asarray(armed)
        t = self._index * self.step
        open_ = np.isnan(self.time) & armed
        fresh = open_ & ~self._armed & (self.check_start or self._index > 0)
        below = values <= 0.0 if self.strict else values < 0.0
        start = fresh & below
        if start.any():
            when = t if start_time is None else np.broadcast_to(start_time, values.shape)[start]
            self.time[start] = when
            self.slope[start] = np.asarray(slopes)[start]
        if self._previous is not None:
            y0, m0 = self._previous
            above = y0 > 0.0 if self.strict else y0 >= 0.0
            crossed = np.flatnonzero(open_ & self._armed & above & below)
            if crossed.size:
                a, b = y0[crossed], m0[crossed]
                c, d = values[crossed], np.asarray(slopes)[crossed]
                s = hermite_zero_crossing(a, b, c, d, self.step)
                self.time[crossed] = t - self.step + s * self.step
                self.slope[crossed] = hermite_slope(a, b, c, d, self.step, s)
        self._previous = (values, np.asarray(slopes, dtype=float))
        self._armed = self._armed | armed
        self._index += 1
