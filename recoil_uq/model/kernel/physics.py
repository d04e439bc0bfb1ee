"""The right-hand side of the kernel: forces of model-spec §3-§5, E2-E7 and rig R2-R4.

Scalar mirrors of the documented physics functions (``recoil_uq.model.physics``), one
sample at a time: the gas law (``tensioner.gas_law_force``/``gas_law_stiffness``, continued
by its tangent beyond the stroke limits as ``continued_gas_law``), the tensioner given by its
setting (``tension.GasSpring``), the valve schedule and force (``anti_recoil.closure``,
``valve_force``), the cavitation floor (``delivered_force``), the drag (``hydrodynamics.
drag_force``); ``tests/model/test_kernel.py`` checks that each agrees with its source. The
modes of the rig step (APV isolation, the lock and its slips, the clamped pre-release
interval; model-spec-rig R3) switch the top force and the equations of blocks 1 and 3.
"""

from __future__ import annotations

import math

from numba import njit

from recoil_uq.model.kernel.layout import (
    BORE_SHARE,
    DRAG,
    EXPONENT,
    F0,
    FORCE_BALANCE,
    FRICTION_SIGN,
    FRONTAL_SIGN,
    G0,
    GAS_PRESSURE,
    GAS_UNITS,
    HEAVE_ROW,
    HEAVE_TABLE,
    ISO_STIFFNESS,
    K_FACTOR,
    K_LINEAR,
    KR,
    LMRP_MASS,
    LMRP_WEIGHT,
    LOCK_HIGH,
    LOCK_LOW,
    M1,
    M2,
    M3,
    MODE_CLAMPED,
    MODE_ISOLATED,
    MODE_LOCKED,
    MODE_SLIP_DOWN,
    MODE_SLIP_UP,
    MUD_CONTENTS_1,
    MUD_CONTENTS_2,
    MUD_FRICTION,
    MUD_FRONTAL,
    MUD_LENGTH,
    MUD_ROW,
    MUD_VELOCITY,
    NONLINEAR,
    REAR_AREA,
    REAR_PRESSURE,
    REAR_VOLUME,
    ROD_AREA,
    ROD_VOLUME,
    STROKE_HIGH,
    STROKE_LOW,
    VALVE,
    VALVE_BOTH,
    VALVE_RAMP,
    W1,
    W2,
    W3,
)
from recoil_uq.model.kernel.tables import heave_at, mud_at, mud_forces

OPTIONS = {"cache": True, "error_model": "numpy", "nogil": True}

# The per-sample switching state (``ds``), changed only at events.
D_MODE = 0  # layout.MODE_*
D_CLOSURE = 1  # closure start t_c [s] (NaN: not triggered yet)
D_LOCK_XP = 2  # x_L, the stroke held by the lock [m]
D_ISO_XP = 3  # x_i, the stroke at APV isolation [m]
D_ISO_FORCE = 4  # F_gas(x_i) of all units [N]
D_ISO_PRESSURE = 5  # p_i, rod-end pressure at isolation [Pa]
D_ISO_VOLUME = 6  # V_ai, connected gas volume at isolation [m³]
D_ISO_LAW = 7  # G_iso(x_i) [N]
D_ARMED = 8  # 1: the lock is armed (t ≥ t_e)
D_FRACTION = 9  # φ: the share of the units carrying load (1 before the release)
D_UNITS = 10  # units carrying load (N_u before the release, N_act after)
N_D = 11

# By-products of the right-hand side at a state (``aux``).
AX_X0, AX_DX0, AX_DDX0, AX_JERK = 0, 1, 2, 3
AX_SPRING, AX_STIFFNESS, AX_CV, AX_CV_RATE, AX_ACTIVE = 4, 5, 6, 7, 8
AX_DEMAND, AX_TOP, AX_REACTION, AX_FRICTION, AX_FRONTAL = 9, 10, 11, 12, 13
AX_U1, AX_V1, AX_A1 = 14, 15, 16  # block 1 as the equations see it (prescribed when locked)
AX_A3 = 17  # ü3, the LMRP block's acceleration
N_AX = 18


@njit(**OPTIONS)
def gas_law(xp, p, rod_pressure, rod_volume):
    """Eq. (3) force and Eq. (4) stiffness of the gas law [N, N/m] (physics.tensioner).

    ``rod_pressure``, ``rod_volume``: the rod-end gas at xp = 0 (p_h0, V_h0; after APV
    isolation the accumulator's, seen from xp = 0).
    """
    n = p[EXPONENT]
    rod = rod_volume + p[ROD_AREA] * xp
    rear = p[REAR_VOLUME] - p[REAR_AREA] * xp
    rod_term = rod_pressure * (rod_volume / rod) ** n
    rear_term = p[REAR_PRESSURE] * (p[REAR_VOLUME] / rear) ** n
    force = p[GAS_UNITS] * (rod_term * p[ROD_AREA] - rear_term * p[REAR_AREA])
    rod_k = rod_pressure * p[ROD_AREA] ** 2 * rod_volume**n / rod ** (n + 1)
    rear_k = p[REAR_PRESSURE] * p[REAR_AREA] ** 2 * p[REAR_VOLUME] ** n / rear ** (n + 1)
    return force, p[GAS_UNITS] * n * (rod_k + rear_k)


@njit(**OPTIONS)
def continued(xp, low, high, p, rod_pressure, rod_volume):
    """The gas law inside [low, high], continued by its tangent beyond (C¹, E4.4)."""
    edge = min(max(xp, low), high)
    force, stiffness = gas_law(edge, p, rod_pressure, rod_volume)
    return force - stiffness * (xp - edge), stiffness


@njit(inline="always", **OPTIONS)
def spring_force(xp, p):
    """Tensioner spring of all units F(xp) [N] and −dF/dxp [N/m] (E3.2, E4.4; model-spec §3).

    Linear: ``F0 − K·xp``. Gas law: ``F0 + k·[G_c(xp) − G0]`` (physics.tension.GasSpring).
    """
    if p[NONLINEAR] < 0.5:
        return p[F0] - p[K_LINEAR] * xp, p[K_LINEAR]
    law, stiffness = continued(xp, p[STROKE_LOW], p[STROKE_HIGH], p, p[GAS_PRESSURE], p[ROD_VOLUME])
    return p[F0] + p[K_FACTOR] * (law - p[G0]), p[K_FACTOR] * stiffness


@njit(**OPTIONS)
def isolated_law(xp, p, ds):
    """G_iso(xp) of all units and −dG_iso/dxp: the rod end on the accumulator gas only (R3.3).

    Rod-end gas p_i·(V_ai/V)ⁿ with V = V_ai + Ar·(xp − x_i); continued by its tangent beyond
    the stroke limits and where V falls below 10 % of V_ai [N, N/m].
    """
    n = p[EXPONENT]
    low = max(p[STROKE_LOW], ds[D_ISO_XP] - 0.9 * ds[D_ISO_VOLUME] / p[ROD_AREA])
    edge = min(max(xp, low), p[STROKE_HIGH])
    volume = ds[D_ISO_VOLUME] + p[ROD_AREA] * (edge - ds[D_ISO_XP])
    rear = p[REAR_VOLUME] - p[REAR_AREA] * edge
    rod_term = ds[D_ISO_PRESSURE] * (ds[D_ISO_VOLUME] / volume) ** n
    rear_term = p[REAR_PRESSURE] * (p[REAR_VOLUME] / rear) ** n
    force = p[GAS_UNITS] * (rod_term * p[ROD_AREA] - rear_term * p[REAR_AREA])
    stiffness = (
        p[GAS_UNITS]
        * n
        * (rod_term * p[ROD_AREA] ** 2 / volume + rear_term * p[REAR_AREA] ** 2 / rear)
    )
    return force - stiffness * (xp - edge), stiffness


@njit(inline="always", **OPTIONS)
def free_spring(xp, p, ds):
    """Spring of all units in the FREE modes: the setting's law, or the isolated one (R3.3)."""
    if ds[D_MODE] != MODE_ISOLATED:
        return spring_force(xp, p)
    if p[NONLINEAR] < 0.5:  # F_gas(x_i) − K_iso·(xp − x_i)
        return ds[D_ISO_FORCE] - p[ISO_STIFFNESS] * (xp - ds[D_ISO_XP]), p[ISO_STIFFNESS]
    law, stiffness = isolated_law(xp, p, ds)
    return ds[D_ISO_FORCE] + p[K_FACTOR] * (law - ds[D_ISO_LAW]), p[K_FACTOR] * stiffness


@njit(inline="always", **OPTIONS)
def closure(t, start, ramp):
    """Smoothstep schedule S((t − t_c)/t_r) and its rate (E6.2; physics.anti_recoil.closure)."""
    s = min(max((t - start) / ramp, 0.0), 1.0)
    return s * s * (3.0 - 2.0 * s), 6.0 * s * (1.0 - s) / ramp


@njit(inline="always", **OPTIONS)
def valve_coefficient(t, p, ds):
    """c_v(t) = φ·c_res·S((t − t_c)/t_r) and its rate (R3.2); 0 while t_c is unknown."""
    start = ds[D_CLOSURE]
    if not p[VALVE] > 0.0 or math.isnan(start):
        return 0.0, 0.0
    fraction, rate = closure(t, start, p[VALVE_RAMP])
    scale = ds[D_FRACTION] * p[VALVE]
    return scale * fraction, scale * rate


@njit(inline="always", **OPTIONS)
def sin_cos_small(d):
    """sin d and cos d by their Taylor series (|d| ≤ 0.6: round-off level), else libm."""
    if abs(d) > 0.6:
        return math.sin(d), math.cos(d)
    d2 = d * d
    sin = d * (
        1.0
        - d2
        / 6.0
        * (
            1.0
            - d2
            / 20.0
            * (
                1.0
                - d2
                / 42.0
                * (1.0 - d2 / 72.0 * (1.0 - d2 / 110.0 * (1.0 - d2 / 156.0 * (1.0 - d2 / 210.0))))
            )
        )
    )
    cos = 1.0 - d2 / 2.0 * (
        1.0
        - d2
        / 12.0
        * (
            1.0
            - d2
            / 30.0
            * (
                1.0
                - d2
                / 56.0
                * (1.0 - d2 / 90.0 * (1.0 - d2 / 132.0 * (1.0 - d2 / 182.0 * (1.0 - d2 / 240.0))))
            )
        )
    )
    return sin, cos


@njit(**OPTIONS)
def heave_state(t, p, heave):
    """x0, ẋ0, ẍ0 and the jerk at t [m, m/s, m/s², m/s³]: a sum of sinusoids (the regular
    heave is one) evaluated directly, or the irregular heave table (many components).

    ``heave`` = (table, its start time, components (row, k, [a, ω, ψ]), scratch (2, K)).
    """
    table, start, components, _ = heave
    row = int(p[HEAVE_ROW])
    if p[HEAVE_TABLE] > 0.5:
        return heave_at(table, row, start, t)
    x0 = dx0 = ddx0 = jerk = 0.0
    for k in range(components.shape[1]):
        a, w, phase = components[row, k, 0], components[row, k, 1], components[row, k, 2]
        arg = w * t + phase
        xk = a * math.sin(arg)
        dxk = a * w * math.cos(arg)
        x0 += xk
        dx0 += dxk
        ddx0 -= (w * w) * xk
        jerk -= (w * w) * dxk
    return x0, dx0, ddx0, jerk


@njit(**OPTIONS)
def heave_phases(t, p, heave):
    """sin and cos of each directly evaluated component's argument at t, into ``scratch``
    (the start of a step; :func:`heave_after` rotates them to the stages)."""
    _, _, components, scratch = heave
    if p[HEAVE_TABLE] > 0.5:
        return
    row = int(p[HEAVE_ROW])
    for k in range(components.shape[1]):
        arg = components[row, k, 1] * t + components[row, k, 2]
        scratch[0, k] = math.sin(arg)
        scratch[1, k] = math.cos(arg)


@njit(inline="always", **OPTIONS)
def heave_after(t, dt, p, heave):
    """The heave at t + dt, given sin and cos of each component's argument at t (``scratch``).

    The angle addition with a Taylor sin/cos of ω·dt replaces two libm calls per component
    and stage; the irregular table is read directly.
    """
    table, start, components, scratch = heave
    row = int(p[HEAVE_ROW])
    if p[HEAVE_TABLE] > 0.5:
        return heave_at(table, row, start, t + dt)
    x0 = dx0 = ddx0 = jerk = 0.0
    for k in range(components.shape[1]):
        a, w = components[row, k, 0], components[row, k, 1]
        sin0, cos0 = scratch[0, k], scratch[1, k]
        sd, cd = sin_cos_small(w * dt)
        xk = a * (sin0 * cd + cos0 * sd)
        dxk = a * w * (cos0 * cd - sin0 * sd)
        x0 += xk
        dx0 += dxk
        ddx0 -= (w * w) * xk
        jerk -= (w * w) * dxk
    return x0, dx0, ddx0, jerk


@njit(**OPTIONS)
def rhs(t, y, x0, dx0, ddx0, jerk, p, ds, mud, discharge, dy, aux):
    """dy/dt of the state at t, the heave x0..jerk there given (E4.2 / model-spec §5, R3).

    State: u1, u2, u3, u̇1, u̇2, u̇3, the valve energy E (E6.6) and ∫xp dt. Fills ``aux``.
    """
    mode = ds[D_MODE]
    locked = mode == MODE_LOCKED
    u1 = x0 + ds[D_LOCK_XP] if locked else y[0]
    v1 = dx0 if locked else y[3]
    xp = u1 - x0
    rate = v1 - dx0
    phi = ds[D_FRACTION]
    spring, stiffness = free_spring(xp, p, ds)
    spring *= phi
    stiffness *= phi
    cv, cv_rate = valve_coefficient(t, p, ds)
    active = 0.0
    demand = spring
    if cv > 0.0:
        active = abs(rate) if p[VALVE_BOTH] > 0.5 else max(rate, 0.0)
        demand = spring - cv * rate * active
    column = int(p[MUD_ROW])
    friction, frontal = mud_forces(mud, column, discharge[column], t)
    kr = p[KR]
    drag = p[DRAG]
    t1 = kr * (u1 - y[1])
    t2 = kr * (y[1] - y[2])
    shared = p[FRICTION_SIGN] * friction / 3.0
    drag1 = drag * v1 * abs(v1)
    # the lock's constraint reaction: the force that makes block 1 follow the vessel (R3.3)
    reaction = p[M1] * ddx0 + t1 + p[W1] + drag1 - shared
    if locked:
        top = reaction
        demand = reaction
    elif mode == MODE_SLIP_UP:
        top = p[LOCK_LOW]
        demand = reaction
    elif mode == MODE_SLIP_DOWN:
        top = p[LOCK_HIGH]
        demand = top
    elif p[FORCE_BALANCE] > 0.5:
        top = max(demand, 0.0)
    else:
        top = demand
    a1 = ddx0 if locked else (top - t1 - p[W1] - drag1 + shared) / p[M1]
    dy[0] = v1
    dy[1] = y[4]
    dy[2] = y[5]
    dy[3] = a1
    dy[4] = (t1 - t2 - p[W2] - drag * y[4] * abs(y[4]) + shared) / p[M2]
    if mode == MODE_CLAMPED:
        dy[2] = 0.0
        dy[5] = 0.0
    else:
        dy[5] = (t2 - p[W3] - drag * y[5] * abs(y[5]) + shared + p[FRONTAL_SIGN] * frontal) / p[M3]
    dy[6] = (spring - top) * rate
    dy[7] = xp
    aux[AX_X0] = x0
    aux[AX_DX0] = dx0
    aux[AX_DDX0] = ddx0
    aux[AX_JERK] = jerk
    aux[AX_SPRING] = spring
    aux[AX_STIFFNESS] = stiffness
    aux[AX_CV] = cv
    aux[AX_CV_RATE] = cv_rate
    aux[AX_ACTIVE] = active
    aux[AX_DEMAND] = demand
    aux[AX_TOP] = top
    aux[AX_REACTION] = reaction
    aux[AX_FRICTION] = friction
    aux[AX_FRONTAL] = frontal
    aux[AX_U1] = u1
    aux[AX_V1] = v1
    aux[AX_A1] = a1
    aux[AX_A3] = dy[5]


# Observed signals at a point: value ob[2 i] and time derivative ob[2 i + 1].
OB_C, OB_XP, OB_RATE, OB_V3, OB_V1, OB_X0, OB_DX0 = 0, 1, 2, 3, 4, 5, 6
OB_FORCE, OB_UNIT, OB_DEMAND, OB_T1, OB_T2, OB_TL, OB_REACTION = 7, 8, 9, 10, 11, 12, 13
N_OB = 14


@njit(**OPTIONS)
def observe(t, y, dy, aux, p, ds, mud, discharge, elongation, ob):
    """Values and time derivatives of the monitored signals at a point of the trajectory."""
    mode = ds[D_MODE]
    rate = aux[AX_V1] - aux[AX_DX0]
    acceleration_xp = aux[AX_A1] - aux[AX_DDX0]
    ob[2 * OB_C] = y[2] + elongation
    ob[2 * OB_C + 1] = y[5]
    ob[2 * OB_XP] = aux[AX_U1] - aux[AX_X0]
    ob[2 * OB_XP + 1] = rate
    ob[2 * OB_RATE] = rate
    ob[2 * OB_RATE + 1] = acceleration_xp
    ob[2 * OB_V3] = y[5]
    ob[2 * OB_V3 + 1] = dy[5]
    ob[2 * OB_V1] = aux[AX_V1]
    ob[2 * OB_V1 + 1] = aux[AX_A1]
    ob[2 * OB_X0] = aux[AX_X0]
    ob[2 * OB_X0 + 1] = aux[AX_DX0]
    ob[2 * OB_DX0] = aux[AX_DX0]
    ob[2 * OB_DX0 + 1] = aux[AX_DDX0]
    column = int(p[MUD_ROW])
    kr = p[KR]
    friction_rate = mud_at(mud, column, discharge[column], t, MUD_FRICTION)[1]
    frontal_rate = mud_at(mud, column, discharge[column], t, MUD_FRONTAL)[1]
    # the reaction of the lock and its rate (R3.3): m1·x0''' + Kr(u̇1 − u̇2) − dfD1/dt − s_f·Ḟf/3
    reaction_rate = (
        p[M1] * aux[AX_JERK]
        + kr * (aux[AX_V1] - y[4])
        + 2.0 * p[DRAG] * abs(aux[AX_V1]) * aux[AX_A1]
        - p[FRICTION_SIGN] * friction_rate / 3.0
    )
    ob[2 * OB_REACTION] = aux[AX_REACTION]
    ob[2 * OB_REACTION + 1] = reaction_rate
    # d(F_gas + F_v)/dt = −K·ẋp − ċ_v·ẋp·a − 2·c_v·a·ẍp (E11), a the valve's active speed
    demand_rate = (
        -aux[AX_STIFFNESS] * rate
        - aux[AX_CV_RATE] * rate * aux[AX_ACTIVE]
        - 2.0 * aux[AX_CV] * aux[AX_ACTIVE] * acceleration_xp
    )
    force_rate = demand_rate if aux[AX_TOP] > 0.0 else 0.0
    if mode == MODE_LOCKED:
        demand_rate = force_rate = reaction_rate
    elif mode == MODE_SLIP_UP:
        demand_rate, force_rate = reaction_rate, 0.0
    elif mode == MODE_SLIP_DOWN:
        demand_rate = force_rate = 0.0
    elif p[FORCE_BALANCE] < 0.5:
        force_rate = demand_rate
    ob[2 * OB_DEMAND] = aux[AX_DEMAND]
    ob[2 * OB_DEMAND + 1] = demand_rate
    ob[2 * OB_FORCE] = aux[AX_TOP]
    ob[2 * OB_FORCE + 1] = force_rate
    ob[2 * OB_UNIT] = aux[AX_TOP] / ds[D_UNITS]
    ob[2 * OB_UNIT + 1] = force_rate / ds[D_UNITS]
    bore = p[BORE_SHARE]
    c1, dc1 = mud_at(mud, column, discharge[column], t, MUD_CONTENTS_1)
    c2, dc2 = mud_at(mud, column, discharge[column], t, MUD_CONTENTS_2)
    ob[2 * OB_T1] = kr * (aux[AX_U1] - y[1]) - bore * c1
    ob[2 * OB_T1 + 1] = kr * (aux[AX_V1] - y[4]) - bore * dc1
    ob[2 * OB_T2] = kr * (y[1] - y[2]) - bore * c2
    ob[2 * OB_T2 + 1] = kr * (y[4] - y[5]) - bore * dc2
    # the LMRP connector (R4.5): M_LI·ü3 + W_LMRP − A_i·Δp(L), A·Δp(L) = Fend
    jerk3 = (
        kr * (y[4] - y[5])
        - 2.0 * p[DRAG] * abs(y[5]) * dy[5]
        + p[FRICTION_SIGN] * friction_rate / 3.0
        + p[FRONTAL_SIGN] * frontal_rate
    ) / p[M3]
    ob[2 * OB_TL] = p[LMRP_MASS] * dy[5] + p[LMRP_WEIGHT] - bore * aux[AX_FRONTAL]
    ob[2 * OB_TL + 1] = p[LMRP_MASS] * jerk3 - bore * frontal_rate


@njit(**OPTIONS)
def mud_state(mud, column, discharge_time, t):
    """Mud length and velocity at t (for the time series) [m, m/s]."""
    return (
        mud_at(mud, column, discharge_time, t, MUD_LENGTH)[0],
        mud_at(mud, column, discharge_time, t, MUD_VELOCITY)[0],
    )


@njit(**OPTIONS)
def contents_tensions(t, y, aux, p, mud, discharge):
    """Effective tension of the two springs (E7.2) and at the LMRP connector (R4.5) at a
    point [N]."""
    column = int(p[MUD_ROW])
    kr = p[KR]
    bore = p[BORE_SHARE]
    c1 = mud_at(mud, column, discharge[column], t, MUD_CONTENTS_1)[0]
    c2 = mud_at(mud, column, discharge[column], t, MUD_CONTENTS_2)[0]
    connector = p[LMRP_MASS] * aux[AX_A3] + p[LMRP_WEIGHT] - bore * aux[AX_FRONTAL]
    return kr * (aux[AX_U1] - y[1]) - bore * c1, kr * (y[1] - y[2]) - bore * c2, connector


__all__ = [
    "rhs",
    "observe",
    "spring_force",
    "free_spring",
    "closure",
    "valve_coefficient",
    "heave_state",
    "heave_after",
    "gas_law",
    "continued",
]
