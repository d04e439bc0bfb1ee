"""Forcing tables of the kernel: the mud column and the irregular heave, tabulated once.

Neither forcing depends on the riser, so each is computed once per column (resp. per
sample) on a fixed grid and the riser's adaptive steps read it by interpolation:

- the mud column (model-spec §4) by classic RK4 steps of :data:`MUD_STEP`, the forces the
  riser feels (``Ff``, ``Fend``) and the contents' excess pressure force at L/3 and 2L/3
  (model-spec-engineering E7.3) at every node; read back by C¹ cubic Hermite interpolation
  with central-difference node slopes (:func:`mud_at`);
- the irregular heave (seastate-spec Eq. 3.8), x0, ẋ0 and ẍ0 at every node by
  per-component rotation; read back by quintic Hermite interpolation (:func:`heave_at`).

The mud formulas mirror :class:`recoil_uq.model.physics.mud.MudColumn` (its ``rates``,
``rk4_step`` and ``contents_excess_force``) operation for operation;
``tests/model/test_kernel.py`` checks that they agree.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from recoil_uq.model.kernel.layout import (
    MUD_CONTENTS_1,
    MUD_CONTENTS_2,
    MUD_FRICTION,
    MUD_FRONTAL,
    MUD_LENGTH,
    MUD_VELOCITY,
)
from recoil_uq.model.physics.mud import LAMINAR_LIMIT

#: Step of the mud column's RK4 tabulation over the riser window [s].
MUD_STEP = 0.05
#: Step of the mud column after the riser window, until it is empty [s].
MUD_TAIL_STEP = 1.0
#: A column still not empty by then is reported as a failed sample [s].
MAX_DISCHARGE_TIME = 1.0e5
#: Node spacing of the irregular heave table [s]: the quintic Hermite interpolant's relative
#: error at the band's top frequency (4 ω_p, Tp ≥ 4 s) is below 1e-7.
HEAVE_STEP = 0.1
#: The heave rotation is recomputed from its argument every so many nodes (round-off).
REANCHOR_NODES = 256

_OPTIONS = {"cache": True, "error_model": "numpy", "nogil": True}


@njit(**_OPTIONS)
def _wall_coefficients(c, velocity, rpv, laminar, roughness, fpd):
    """Wall force per velocity and fluid length c[wall, fluid] (MudColumn._wall_coefficients)."""
    speed = abs(velocity)
    for wall in range(3):
        for fluid in range(2):
            work = rpv[wall, fluid] * speed
            if work < LAMINAR_LIMIT:
                c[wall, fluid] = laminar[wall, fluid]
            else:
                x = math.log10(6.9 / work + roughness[wall])
                c[wall, fluid] = fpd[wall, fluid] / (x * x) * (speed / 1.8**2)


@njit(**_OPTIONS)
def _column_rates(
    mud_length, velocity, length, drive, mass_water, mass_excess, fc, rpv, lam, rough, fpd, c
):
    active = mud_length > 0.0
    _wall_coefficients(c, velocity, rpv, lam, rough, fpd)
    water = (length - mud_length) * active
    mud = mud_length * active
    riser_wall = velocity * (c[0, 0] * water + c[0, 1] * mud)
    total = velocity * ((c[0, 0] + c[1, 0] + c[2, 0]) * water + (c[0, 1] + c[1, 1] + c[2, 1]) * mud)
    frontal = fc * velocity * abs(velocity) * active
    mass = mass_water * length + mass_excess * mud
    acceleration = (drive * mud - total - frontal) / mass * active
    return acceleration, riser_wall, frontal


@njit(**_OPTIONS)
def _contents(
    mud_length, velocity, length, drive, mass_water, mass_excess, fc, rpv, lam, rough, fpd, c, x
):
    """A·Δp(x) of the contents at depth x (MudColumn.contents_excess_force, E7.3) [N]."""
    if not mud_length > 0.0:
        return 0.0
    _wall_coefficients(c, velocity, rpv, lam, rough, fpd)
    water = length - mud_length
    mud = mud_length
    wall_water = velocity * (c[0, 0] + c[1, 0] + c[2, 0]) * water
    wall_mud = velocity * (c[0, 1] + c[1, 1] + c[2, 1]) * mud
    driving = drive * mud
    frontal = fc * velocity * abs(velocity)
    mass_mud = (mass_water + mass_excess) * mud
    acceleration = (driving - wall_water - wall_mud - frontal) / (mass_water * water + mass_mud)
    above = mass_water * water * acceleration + wall_water
    below = driving - mass_mud * acceleration - wall_mud
    in_water = -(min(x, water) / water if water > 0.0 else 0.0) * above
    in_mud = (x - water) / mud * below if x > water else 0.0
    return in_water + in_mud


@njit(**_OPTIONS)
def _rk4(lm, v, h, length, drive, mw, me, fc, rpv, lam, rough, fpd, c):
    """One RK4 step of the column (MudColumn.rk4_step): the new (Lm, v)."""
    half = 0.5 * h
    a1, _, _ = _column_rates(lm, v, length, drive, mw, me, fc, rpv, lam, rough, fpd, c)
    v2 = v + half * a1
    a2, _, _ = _column_rates(lm - half * v, v2, length, drive, mw, me, fc, rpv, lam, rough, fpd, c)
    v3 = v + half * a2
    a3, _, _ = _column_rates(lm - half * v2, v3, length, drive, mw, me, fc, rpv, lam, rough, fpd, c)
    v4 = v + h * a3
    a4, _, _ = _column_rates(lm - h * v3, v4, length, drive, mw, me, fc, rpv, lam, rough, fpd, c)
    sixth = h / 6.0
    return lm - sixth * (v + 2.0 * (v2 + v3) + v4), v + sixth * (a1 + 2.0 * (a2 + a3) + a4)


@njit(**_OPTIONS)
def _crossing_fraction(y0, m0, y1, m1, h):
    """Fraction of a step where the Hermite cubic from y0 > 0 to y1 <= 0 crosses 0 (bisection)."""
    lo, hi = 0.0, 1.0
    for _ in range(60):
        s = 0.5 * (lo + hi)
        s2 = s * s
        s3 = s2 * s
        value = (
            (2 * s3 - 3 * s2 + 1) * y0
            + (s3 - 2 * s2 + s) * h * m0
            + (-2 * s3 + 3 * s2) * y1
            + (s3 - s2) * h * m1
        )
        if value > 0.0:
            lo = s
        else:
            hi = s
    return 0.5 * (lo + hi)


@njit(**_OPTIONS)
def mud_tables(consts, rpv, lam, rough, fpd, nodes, table, discharge):
    """Tabulate every column over ``nodes`` nodes of :data:`MUD_STEP` and find its discharge.

    ``consts[k]`` = (L, drive per length, ρw·A, (ρm − ρw)·A, ½ρm·A) of column k; ``rpv``,
    ``lam``, ``fpd`` (k, wall, fluid) and ``rough`` (wall,) as in MudColumn. Fills
    ``table[k, node, field]`` and ``discharge[k]`` (the time Lm reaches 0 [s], located on
    the Hermite cubic of the step; NaN if not before :data:`MAX_DISCHARGE_TIME`).
    """
    c = np.empty((3, 2))
    h = MUD_STEP
    for k in range(consts.shape[0]):
        length, drive, mw, me, fc = (
            consts[k, 0],
            consts[k, 1],
            consts[k, 2],
            consts[k, 3],
            consts[k, 4],
        )
        lm, v = length, 0.0
        discharge[k] = np.nan
        for j in range(nodes):
            if j > 0 and lm > 0.0:
                new_lm, new_v = _rk4(
                    lm, v, h, length, drive, mw, me, fc, rpv[k], lam[k], rough, fpd[k], c
                )
                if new_lm <= 0.0:
                    s = _crossing_fraction(lm, -v, new_lm, -new_v, h)
                    discharge[k] = (j - 1 + s) * h
                    new_lm, new_v = 0.0, 0.0
                lm, v = new_lm, new_v
            _, friction, frontal = _column_rates(
                lm, v, length, drive, mw, me, fc, rpv[k], lam[k], rough, fpd[k], c
            )
            table[k, j, MUD_FRICTION] = friction
            table[k, j, MUD_FRONTAL] = frontal
            table[k, j, MUD_CONTENTS_1] = _contents(
                lm, v, length, drive, mw, me, fc, rpv[k], lam[k], rough, fpd[k], c, length / 3.0
            )
            table[k, j, MUD_CONTENTS_2] = _contents(
                lm,
                v,
                length,
                drive,
                mw,
                me,
                fc,
                rpv[k],
                lam[k],
                rough,
                fpd[k],
                c,
                2.0 * length / 3.0,
            )
            table[k, j, MUD_LENGTH] = lm
            table[k, j, MUD_VELOCITY] = v
        # Beyond the window: the tail at MUD_TAIL_STEP until the column is empty.
        t = (nodes - 1) * h
        while lm > 0.0 and t < MAX_DISCHARGE_TIME:
            new_lm, new_v = _rk4(
                lm, v, MUD_TAIL_STEP, length, drive, mw, me, fc, rpv[k], lam[k], rough, fpd[k], c
            )
            if new_lm <= 0.0:
                s = _crossing_fraction(lm, -v, new_lm, -new_v, MUD_TAIL_STEP)
                discharge[k] = t + s * MUD_TAIL_STEP
            lm, v = new_lm, new_v
            t += MUD_TAIL_STEP


@njit(**_OPTIONS)
def mud_at(table, k, discharge_time, t, field):
    """Field ``field`` of mud table row ``k`` at time t, and its time derivative.

    C¹ cubic Hermite between nodes, node slopes by central differences (one-sided at the
    first node and beside the discharge, after which the column exerts nothing). Zero before
    t = 0 (connected) and after the discharge.
    """
    if t < 0.0 or t >= discharge_time:
        return 0.0, 0.0
    h = MUD_STEP
    last = table.shape[1] - 1
    j = int(t / h)
    if j >= last:
        j = last - 1
    s = t / h - j
    y0 = table[k, j, field]
    y1 = table[k, j + 1, field]
    t1 = (j + 1) * h
    if t1 >= discharge_time:  # the step holding the discharge: continue node j
        m0 = (y0 - table[k, j - 1, field]) / h if j > 0 else 0.0
        return y0 + m0 * (t - j * h), m0
    if j == 0:
        m0 = (y1 - y0) / h
    else:
        m0 = 0.5 * (y1 - table[k, j - 1, field]) / h
    if j + 2 > last or (j + 2) * h >= discharge_time:
        m1 = (y1 - y0) / h
    else:
        m1 = 0.5 * (table[k, j + 2, field] - y0) / h
    s2 = s * s
    s3 = s2 * s
    value = (
        (2 * s3 - 3 * s2 + 1) * y0
        + (s3 - 2 * s2 + s) * h * m0
        + (-2 * s3 + 3 * s2) * y1
        + (s3 - s2) * h * m1
    )
    slope = (6 * s2 - 6 * s) * (y0 - y1) / h + (3 * s2 - 4 * s + 1) * m0 + (3 * s2 - 2 * s) * m1
    return value, slope


@njit(inline="always", **_OPTIONS)
def mud_forces(table, k, discharge_time, t):
    """The riser's mud forcing (Ff, Fend) [N] at t: :func:`mud_at` of both fields."""
    if t < 0.0 or t >= discharge_time:
        return 0.0, 0.0
    h = MUD_STEP
    last = table.shape[1] - 1
    j = int(t / h)
    if j >= last:
        j = last - 1
    if j == 0 or (j + 2) * h >= discharge_time or j + 2 > last:
        return (
            mud_at(table, k, discharge_time, t, MUD_FRICTION)[0],
            mud_at(table, k, discharge_time, t, MUD_FRONTAL)[0],
        )
    s = t / h - j
    s2 = s * s
    s3 = s2 * s
    b0 = 2 * s3 - 3 * s2 + 1
    b1 = 0.5 * (s3 - 2 * s2 + s)
    b2 = -2 * s3 + 3 * s2
    b3 = 0.5 * (s3 - s2)
    out0 = 0.0
    out1 = 0.0
    for field in range(2):
        y0 = table[k, j, field]
        y1 = table[k, j + 1, field]
        value = (
            b0 * y0
            + b1 * (y1 - table[k, j - 1, field])
            + b2 * y1
            + b3 * (table[k, j + 2, field] - y0)
        )
        if field == 0:
            out0 = value
        else:
            out1 = value
    return out0, out1


@njit(**_OPTIONS)
def heave_tables(frequency, amplitude, phase, start, nodes, table):
    """x0, ẋ0, ẍ0 of every sample's components at ``start + j·HEAVE_STEP`` (Eq. 3.8).

    ``frequency``, ``amplitude``, ``phase`` (n, K): components seen from the disconnect
    instant (model time t = 0). Rotation ``z ← z·exp(iωδ)``, recomputed from its argument every
    :data:`REANCHOR_NODES` nodes; the sums run along each sample's own row.
    """
    n, kk = frequency.shape
    re = np.empty(kk)
    im = np.empty(kk)
    turn_re = np.empty(kk)
    turn_im = np.empty(kk)
    for i in range(n):
        for k in range(kk):
            turn_re[k] = math.cos(frequency[i, k] * HEAVE_STEP)
            turn_im[k] = math.sin(frequency[i, k] * HEAVE_STEP)
        for j in range(nodes):
            if j % REANCHOR_NODES == 0:
                t = start + j * HEAVE_STEP
                for k in range(kk):
                    arg = frequency[i, k] * t + phase[i, k]
                    re[k] = math.cos(arg)
                    im[k] = math.sin(arg)
            else:
                for k in range(kk):
                    r = re[k] * turn_re[k] - im[k] * turn_im[k]
                    im[k] = re[k] * turn_im[k] + im[k] * turn_re[k]
                    re[k] = r
            x = 0.0
            dx = 0.0
            ddx = 0.0
            for k in range(kk):
                c = amplitude[i, k]
                w = frequency[i, k]
                x += c * im[k]
                dx += c * w * re[k]
                ddx -= c * w * w * im[k]
            table[i, j, 0] = x
            table[i, j, 1] = dx
            table[i, j, 2] = ddx


@njit(**_OPTIONS)
def heave_at(table, row, start, t):
    """x0, ẋ0, ẍ0 and the jerk of heave table row ``row`` at t (quintic Hermite between nodes)."""
    h = HEAVE_STEP
    u = (t - start) / h
    last = table.shape[1] - 1
    j = int(u)
    if j < 0:
        j = 0
    if j >= last:
        j = last - 1
    s = u - j
    f0, d0, e0 = table[row, j, 0], table[row, j, 1] * h, table[row, j, 2] * h * h
    f1, d1, e1 = table[row, j + 1, 0], table[row, j + 1, 1] * h, table[row, j + 1, 2] * h * h
    s2 = s * s
    s3 = s2 * s
    s4 = s3 * s
    s5 = s4 * s
    # quintic Hermite basis on [0, 1]: values, first and second derivatives at both ends
    x = (
        f0 * (1 - 10 * s3 + 15 * s4 - 6 * s5)
        + d0 * (s - 6 * s3 + 8 * s4 - 3 * s5)
        + e0 * (0.5 * s2 - 1.5 * s3 + 1.5 * s4 - 0.5 * s5)
        + f1 * (10 * s3 - 15 * s4 + 6 * s5)
        + d1 * (-4 * s3 + 7 * s4 - 3 * s5)
        + e1 * (0.5 * s3 - s4 + 0.5 * s5)
    )
    dx = (
        f0 * (-30 * s2 + 60 * s3 - 30 * s4)
        + d0 * (1 - 18 * s2 + 32 * s3 - 15 * s4)
        + e0 * (s - 4.5 * s2 + 6 * s3 - 2.5 * s4)
        + f1 * (30 * s2 - 60 * s3 + 30 * s4)
        + d1 * (-12 * s2 + 28 * s3 - 15 * s4)
        + e1 * (1.5 * s2 - 4 * s3 + 2.5 * s4)
    ) / h
    ddx = (
        f0 * (-60 * s + 180 * s2 - 120 * s3)
        + d0 * (-36 * s + 96 * s2 - 60 * s3)
        + e0 * (1 - 9 * s + 18 * s2 - 10 * s3)
        + f1 * (60 * s - 180 * s2 + 120 * s3)
        + d1 * (-24 * s + 84 * s2 - 60 * s3)
        + e1 * (3 * s - 12 * s2 + 10 * s3)
    ) / (h * h)
    jerk = (
        f0 * (-60 + 360 * s - 360 * s2)
        + d0 * (-36 + 192 * s - 180 * s2)
        + e0 * (-9 + 36 * s - 30 * s2)
        + f1 * (60 - 360 * s + 360 * s2)
        + d1 * (-24 + 168 * s - 180 * s2)
        + e1 * (3 - 24 * s + 30 * s2)
    ) / (h * h * h)
    return x, dx, ddx, jerk


def mud_table_inputs(column) -> tuple:
    """The arrays :func:`mud_tables` takes, from a
    :class:`~recoil_uq.model.physics.mud.MudColumn`."""
    consts = np.stack(
        [
            column.length,
            column.drive_per_length,
            column.mass_water,
            column.mass_excess,
            column.frontal_coefficient,
        ],
        axis=1,
    )

    def per_column(a):
        return np.ascontiguousarray(np.moveaxis(a, -1, 0))

    return (
        np.ascontiguousarray(consts),
        per_column(column.reynolds_per_velocity),
        per_column(column.laminar_force),
        np.ascontiguousarray(column.roughness_term.reshape(3)),
        per_column(column.force_per_dynamic),
    )
