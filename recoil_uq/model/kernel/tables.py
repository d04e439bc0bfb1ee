"""Forcing tables of the kernel: the mud column and the irregular heave, tabulated once.

Neither forcing depends on the riser, so each is computed once per column (resp. per
sample) on a fixed grid and the riser's adaptive steps read it by interpolation:

- the mud column (model-spec §4) by its own adaptive steps, and at every node of a
  :data:`MUD_STEP` grid the forces the riser feels (``Ff``, ``Fend``) and the contents'
  excess pressure force at L/3 and 2L/3 (model-spec-engineering E7.3); read back by C¹ cubic
  Hermite interpolation with central-difference node slopes (:func:`mud_at`);
- the irregular heave (seastate-spec Eq. 3.8), x0, ẋ0 and ẍ0 at every node by
  per-component rotation; read back by quintic Hermite interpolation (:func:`heave_at`).

The mud formulas mirror :class:`recoil_uq.model.physics.mud.MudColumn` (its ``rates`` and
``contents_excess_force``) operation for operation;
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
    N_MUD,
)
from recoil_uq.model.physics.mud import LAMINAR_LIMIT

#: Node spacing of the mud table over the riser window [s].
MUD_STEP = 0.025
#: Step control of the column's own integration: relative tolerance, first, smallest and
#: largest steps [s] (in the riser window, and after it until the column is empty).
MUD_TOLERANCE = 1e-7
MUD_FIRST_STEP, MUD_MIN_STEP = 1e-3, 1e-3
MUD_MAX_STEP, MUD_TAIL_MAX_STEP = 0.5, 50.0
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
def _node(mud_length, velocity, length, drive, mass_water, mass_excess, fc, c):
    """The rates and the riser's forces of the column at a state, from its wall coefficients
    ``c`` there (MudColumn.rates and .contents_excess_force, E7.3): (acceleration,
    riser-wall friction, frontal force, A·Δp at L/3, A·Δp at 2L/3)."""
    if not mud_length > 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0
    water = length - mud_length
    mud = mud_length
    riser_wall = velocity * (c[0, 0] * water + c[0, 1] * mud)
    wall_water = velocity * (c[0, 0] + c[1, 0] + c[2, 0]) * water
    wall_mud = velocity * (c[0, 1] + c[1, 1] + c[2, 1]) * mud
    frontal = fc * velocity * abs(velocity)
    driving = drive * mud
    mass_mud = (mass_water + mass_excess) * mud
    acceleration = (driving - wall_water - wall_mud - frontal) / (mass_water * water + mass_mud)
    above = mass_water * water * acceleration + wall_water
    below = driving - mass_mud * acceleration - wall_mud
    return (
        acceleration,
        riser_wall,
        frontal,
        _pressure_force(length / 3.0, water, mud, above, below),
        _pressure_force(2.0 * length / 3.0, water, mud, above, below),
    )


@njit(**_OPTIONS)
def _pressure_force(x, water, mud, above, below):
    """A·Δp at depth x from the seawater and mud shares (E7.3)."""
    in_water = -(min(x, water) / water if water > 0.0 else 0.0) * above
    in_mud = (x - water) / mud * below if x > water else 0.0
    return in_water + in_mud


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
def _column_step(lm, v, a, h, length, drive, mw, me, fc, rpv, lam, rough, fpd, c):
    """One Dormand–Prince 5(4) step of the column from (Lm, v) with its rate ``a`` there:
    the new (Lm, v), its rate, and the error norm (relative :data:`MUD_TOLERANCE`)."""
    k1l, k1v = -v, a
    l2, v2 = lm + h * 0.2 * k1l, v + h * 0.2 * k1v
    k2l, k2v = -v2, _column_rates(l2, v2, length, drive, mw, me, fc, rpv, lam, rough, fpd, c)[0]
    l3 = lm + h * (3 / 40 * k1l + 9 / 40 * k2l)
    v3 = v + h * (3 / 40 * k1v + 9 / 40 * k2v)
    k3l, k3v = -v3, _column_rates(l3, v3, length, drive, mw, me, fc, rpv, lam, rough, fpd, c)[0]
    l4 = lm + h * (44 / 45 * k1l - 56 / 15 * k2l + 32 / 9 * k3l)
    v4 = v + h * (44 / 45 * k1v - 56 / 15 * k2v + 32 / 9 * k3v)
    k4l, k4v = -v4, _column_rates(l4, v4, length, drive, mw, me, fc, rpv, lam, rough, fpd, c)[0]
    l5 = lm + h * (19372 / 6561 * k1l - 25360 / 2187 * k2l + 64448 / 6561 * k3l - 212 / 729 * k4l)
    v5 = v + h * (19372 / 6561 * k1v - 25360 / 2187 * k2v + 64448 / 6561 * k3v - 212 / 729 * k4v)
    k5l, k5v = -v5, _column_rates(l5, v5, length, drive, mw, me, fc, rpv, lam, rough, fpd, c)[0]
    l6 = lm + h * (
        9017 / 3168 * k1l
        - 355 / 33 * k2l
        + 46732 / 5247 * k3l
        + 49 / 176 * k4l
        - 5103 / 18656 * k5l
    )
    v6 = v + h * (
        9017 / 3168 * k1v
        - 355 / 33 * k2v
        + 46732 / 5247 * k3v
        + 49 / 176 * k4v
        - 5103 / 18656 * k5v
    )
    k6l, k6v = -v6, _column_rates(l6, v6, length, drive, mw, me, fc, rpv, lam, rough, fpd, c)[0]
    new_l = lm + h * (
        35 / 384 * k1l + 500 / 1113 * k3l + 125 / 192 * k4l - 2187 / 6784 * k5l + 11 / 84 * k6l
    )
    new_v = v + h * (
        35 / 384 * k1v + 500 / 1113 * k3v + 125 / 192 * k4v - 2187 / 6784 * k5v + 11 / 84 * k6v
    )
    new_a = _column_rates(new_l, new_v, length, drive, mw, me, fc, rpv, lam, rough, fpd, c)[0]
    e1, e3, e4, e5, e6, e7 = (
        71 / 57600,
        -71 / 16695,
        71 / 1920,
        -17253 / 339200,
        22 / 525,
        -1 / 40,
    )
    err_l = h * (e1 * k1l + e3 * k3l + e4 * k4l + e5 * k5l + e6 * k6l + e7 * (-new_v))
    err_v = h * (e1 * k1v + e3 * k3v + e4 * k4v + e5 * k5v + e6 * k6v + e7 * new_a)
    scale_l = MUD_TOLERANCE * (1.0 + max(abs(lm), abs(new_l)))
    scale_v = MUD_TOLERANCE * (1.0 + max(abs(v), abs(new_v)))
    err = math.sqrt(0.5 * ((err_l / scale_l) ** 2 + (err_v / scale_v) ** 2))
    return new_l, new_v, new_a, err


@njit(**_OPTIONS)
def _hermite(y0, m0, y1, m1, h, s):
    s2 = s * s
    s3 = s2 * s
    return (
        (2 * s3 - 3 * s2 + 1) * y0
        + (s3 - 2 * s2 + s) * h * m0
        + (-2 * s3 + 3 * s2) * y1
        + (s3 - s2) * h * m1
    )


@njit(**_OPTIONS)
def _fill_node(table, k, j, lm, v, length, drive, mw, me, fc, rpv, lam, rough, fpd, c):
    """The node's forces from the column's state there (one wall evaluation)."""
    _wall_coefficients(c, v, rpv, lam, rough, fpd)
    _, friction, frontal, contents_1, contents_2 = _node(lm, v, length, drive, mw, me, fc, c)
    table[k, j, MUD_FRICTION] = friction
    table[k, j, MUD_FRONTAL] = frontal
    table[k, j, MUD_CONTENTS_1] = contents_1
    table[k, j, MUD_CONTENTS_2] = contents_2
    table[k, j, MUD_LENGTH] = lm
    table[k, j, MUD_VELOCITY] = v


@njit(**_OPTIONS)
def mud_tables(consts, rpv, lam, rough, fpd, nodes, table, discharge):
    """Tabulate every column at ``nodes`` nodes of :data:`MUD_STEP` and find its discharge.

    ``consts[k]`` = (L, drive per length, ρw·A, (ρm − ρw)·A, ½ρm·A) of column k; ``rpv``,
    ``lam``, ``fpd`` (k, wall, fluid) and ``rough`` (wall,) as in MudColumn. The column is
    integrated by adaptive Dormand–Prince 5(4) steps (relative tolerance
    :data:`MUD_TOLERANCE`; a step across a laminar/turbulent switch is shortened to at least
    :data:`MUD_MIN_STEP`), its state at each node taken from the step's cubic Hermite, the
    node's forces from that state. Fills ``table[k, node, field]`` and ``discharge[k]`` (the
    time Lm reaches 0 [s], located on the Hermite cubic; NaN if not before
    :data:`MAX_DISCHARGE_TIME`).
    """
    c = np.empty((3, 2))
    end = (nodes - 1) * MUD_STEP
    for k in range(consts.shape[0]):
        length, drive, mw, me, fc = (
            consts[k, 0],
            consts[k, 1],
            consts[k, 2],
            consts[k, 3],
            (consts[k, 4]),
        )
        rk, lk, fk = rpv[k], lam[k], fpd[k]
        discharge[k] = np.nan
        lm, v, t, h = length, 0.0, 0.0, MUD_FIRST_STEP
        a = _column_rates(lm, v, length, drive, mw, me, fc, rk, lk, rough, fk, c)[0]
        _fill_node(table, k, 0, lm, v, length, drive, mw, me, fc, rk, lk, rough, fk, c)
        j = 1
        while lm > 0.0 and t < MAX_DISCHARGE_TIME:
            new_l, new_v, new_a, err = _column_step(
                lm, v, a, h, length, drive, mw, me, fc, rk, lk, rough, fk, c
            )
            if err > 1.0 and h > MUD_MIN_STEP:
                h = max(MUD_MIN_STEP, h * max(0.2, 0.9 * err**-0.2))
                continue
            t_new = t + h
            emptied = new_l <= 0.0
            if emptied:
                s = _crossing_fraction(lm, -v, new_l, -new_v, h)
                discharge[k] = t + s * h
            while j < nodes and j * MUD_STEP <= t_new:
                tj = j * MUD_STEP
                if emptied and tj >= discharge[k]:
                    break
                s = (tj - t) / h
                lj = _hermite(lm, -v, new_l, -new_v, h, s)
                vj = _hermite(v, a, new_v, new_a, h, s)
                _fill_node(table, k, j, lj, vj, length, drive, mw, me, fc, rk, lk, rough, fk, c)
                j += 1
            if emptied:
                break
            lm, v, a, t = new_l, new_v, new_a, t_new
            growth = 5.0 if err == 0.0 else min(5.0, max(0.2, 0.9 * err**-0.2))
            h = min(h * growth, MUD_MAX_STEP if t < end else MUD_TAIL_MAX_STEP)
        while j < nodes:  # after the discharge the column exerts nothing
            for field in range(N_MUD):
                table[k, j, field] = 0.0
            j += 1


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
