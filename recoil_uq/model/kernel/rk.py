"""The Runge–Kutta step of the kernel: DOP853 with its error estimate and dense output.

The Dormand–Prince 8(5,3) pair [1]_ with Hairer's blend of the 5th- and 3rd-order error
estimates and the 7th-order continuous extension (three more stages) [2]_; the tableau is
scipy's (``scipy.integrate._ivp.dop853_coefficients``).

References
----------
.. [1] P. J. Prince, J. R. Dormand, "High order embedded Runge-Kutta formulae", J. Comput.
   Appl. Math. 7 (1981) 67-75, doi:10.1016/0771-050X(81)90010-3
.. [2] E. Hairer, S. P. Nørsett, G. Wanner, "Solving Ordinary Differential Equations I",
   2nd ed., Springer (1993), Sec. II.4-II.6, II.10.
"""

from __future__ import annotations

import math

from numba import njit
from scipy.integrate._ivp import dop853_coefficients as _dop853

import recoil_uq.model.kernel.layout as L
from recoil_uq.model.kernel.physics import (
    D_MODE,
    OPTIONS,
    heave_after,
    heave_phases,
    rhs,
)

N_STATE = 8  # u1, u2, u3, u̇1, u̇2, u̇3, the valve energy E, ∫xp dt

# Dormand–Prince 8(5,3) tableau, DOP853 [1], [2]: 12 stages (the 13th is f at the end of
# the step, first-same-as-last) and 3 more for the 7th-order dense output (scipy's table).
RK_A = _dop853.A
RK_B = _dop853.B
RK_C = _dop853.C
RK_E3 = _dop853.E3
RK_E5 = _dop853.E5
RK_D = _dop853.D
N_STAGES = _dop853.N_STAGES  # 12
N_EXTENDED = _dop853.N_STAGES_EXTENDED  # 16
N_DENSE = _dop853.INTERPOLATOR_POWER  # 7

# --- the Dormand–Prince step --------------------------------------------------------------


@njit(**OPTIONS)
def _error_skipped(mode, i):
    """State components the equations prescribe in a mode (not part of the error norm)."""
    if mode == L.MODE_LOCKED:
        return i == 0 or i == 3
    if mode == L.MODE_CLAMPED:
        return i == 2 or i == 5
    return False


@njit(**OPTIONS)
def _stage_state(y, h, k, s, out):
    """y + h·Σ_j a_sj·k_j over the stages before s."""
    for i in range(N_STATE):
        acc = 0.0
        for j in range(s):
            acc += RK_A[s, j] * k[j, i]
        out[i] = y[i] + h * acc


@njit(**OPTIONS)
def rk_step(t, y, h, p, ds, heave, mud, discharge, tolerance, k, ytmp, ynew, aux):
    """One DOP853 step from (t, y) with k[0] = f(t, y); returns the error norm.

    Fills k[1..12] (k[12] = f(t + h, ynew), first-same-as-last), ``ynew`` and ``aux`` at the
    end. The norm is Hairer's blend of the 5th- and 3rd-order embedded errors [2], each
    component scaled by ``tolerance·(1 + |y|)``, over the six block states (components a
    mode prescribes left out).
    """
    heave_phases(t, p, heave)
    x0 = dx0 = ddx0 = jerk = 0.0
    for s in range(1, N_STAGES):
        _stage_state(y, h, k, s, ytmp)
        x0, dx0, ddx0, jerk = heave_after(t, RK_C[s] * h, p, heave)
        rhs(t + RK_C[s] * h, ytmp, x0, dx0, ddx0, jerk, p, ds, mud, discharge, k[s], aux)
    for i in range(N_STATE):
        acc = 0.0
        for j in range(N_STAGES):
            acc += RK_B[j] * k[j, i]
        ynew[i] = y[i] + h * acc
    rhs(t + h, ynew, x0, dx0, ddx0, jerk, p, ds, mud, discharge, k[N_STAGES], aux)  # c = 1
    mode = ds[D_MODE]
    err5 = 0.0
    err3 = 0.0
    count = 0
    for i in range(6):
        if _error_skipped(mode, i):
            continue
        e5 = 0.0
        e3 = 0.0
        for j in range(N_STAGES + 1):
            e5 += RK_E5[j] * k[j, i]
            e3 += RK_E3[j] * k[j, i]
        scale = tolerance * (1.0 + max(abs(y[i]), abs(ynew[i])))
        err5 += (e5 / scale) ** 2
        err3 += (e3 / scale) ** 2
        count += 1
    if err5 == 0.0 and err3 == 0.0:
        return 0.0
    return abs(h) * err5 / math.sqrt((err5 + 0.01 * err3) * count)


@njit(**OPTIONS)
def dense_coefficients(t, y, ynew, k, h, p, ds, heave, mud, discharge, ytmp, aux, r):
    """The 7th-order continuous extension of the accepted step [2] (3 more stages), for
    :func:`dense`."""
    heave_phases(t, p, heave)
    for s in range(N_STAGES + 1, N_EXTENDED):
        _stage_state(y, h, k, s, ytmp)
        x0, dx0, ddx0, jerk = heave_after(t, RK_C[s] * h, p, heave)
        rhs(t + RK_C[s] * h, ytmp, x0, dx0, ddx0, jerk, p, ds, mud, discharge, k[s], aux)
    for i in range(N_STATE):
        delta = ynew[i] - y[i]
        r[0, i] = delta
        r[1, i] = h * k[0, i] - delta
        r[2, i] = 2.0 * delta - h * (k[N_STAGES, i] + k[0, i])
        for row in range(4):
            acc = 0.0
            for j in range(N_EXTENDED):
                acc += RK_D[row, j] * k[j, i]
            r[3 + row, i] = h * acc


@njit(**OPTIONS)
def dense(r, y, theta, out):
    """State at fraction θ of the accepted step from ``y`` (7th order)."""
    for i in range(N_STATE):
        acc = 0.0
        for q in range(N_DENSE - 1, -1, -1):
            acc += r[q, i]
            acc *= theta if (N_DENSE - 1 - q) % 2 == 0 else 1.0 - theta
        out[i] = y[i] + acc
