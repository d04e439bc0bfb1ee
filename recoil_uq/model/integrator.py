"""The ETDRK4 step of the recoil solver: exact modal flow, φ-functions, and the mud column.

The stiff part of the model is linear: the riser springs ``Kr`` and the tensioner spring.
In the mass-normalised modes of ``(K, M)`` it is three harmonic oscillators, which
:class:`Propagator` advances exactly. The rest (heave forcing, nonlinear tensioner remainder,
valve, drag, mud forces) enters through the exponential Runge-Kutta scheme ETDRK4 [1]_: the
forcing over a step is the quadratic through its stage values, and its response is integrated
exactly against each oscillator. The mud column, which does not feel the riser, takes classic
RK4 steps in the same loop (ETDRK4 with no linear part); :func:`drain_tail` carries it on
alone after the riser window until it is empty.

References
----------
.. [1] S. M. Cox, P. C. Matthews, "Exponential time differencing for stiff systems",
   J. Comput. Phys. 176 (2002) 430-455, doi:10.1006/jcph.2002.6995
"""

from __future__ import annotations

import math

import numpy as np

from recoil_uq.model.extrema import hermite_zero_crossing
from recoil_uq.model.physics.mud import MudColumn

__all__ = [
    "Propagator",
    "phi_functions",
    "sum3",
    "to_physical",
    "to_modal",
    "empty_columns",
    "drain_tail",
    "MUD_TAIL_STEP",
    "MAX_DISCHARGE_TIME",
]

#: Step of the mud column after the riser window, until it is empty [s].
MUD_TAIL_STEP = 1.0


#: A column still not empty by then is reported as a failed sample [s].
MAX_DISCHARGE_TIME = 1.0e5


# Sums over the three blocks or modes written out, so that each sample's arithmetic is the
# same whatever the batch around it (numpy's einsum may regroup terms by array length).
def sum3(a, b):
    """Σ_k a_k·b_k over the leading axis of two (3, n) arrays."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def to_physical(modes, q):
    """Physical from modal coordinates: u_i = Σ_k Φ_ik q_k, (3, n)."""
    return modes[:, 0] * q[0] + modes[:, 1] * q[1] + modes[:, 2] * q[2]


def to_modal(modes, f):
    """Modal from physical forces: g_k = Σ_i Φ_ik f_i, (3, n)."""
    return modes[0] * f[0] + modes[1] * f[1] + modes[2] * f[2]


class Propagator:
    """Exact flow of the modal oscillators q̈ + ω²q = g over a time τ, for the ETDRK4 step.

    ``E(τ)`` (:meth:`__call__`) is the free flow. The forcing enters through
    ``τ·φ_j(iωτ)``, the response at τ of an oscillator at rest to the forcing
    ``(s/τ)^(j-1)/(j-1)!``: its position part ``Im(τ·φ_j)/ω`` and velocity part ``Re(τ·φ_j)``.
    ``p1, v1`` are those of j = 1 (constant forcing, the stages). With the forcing over a
    step of length 2τ (or τ) taken as the quadratic through the stage forces
    ``g1`` (start), ``(g2 + g3)/2`` (middle) and ``g4`` (end), ``dense_p/v`` weigh
    ``(g1, g2 + g3, g4)`` for the state at τ in a step of 2τ, and ``step_p/v`` for the state at
    the end of a step of τ (the ETDRK4 update).
    """

    def __init__(self, frequencies, tau: float):
        angle = frequencies * tau
        self.cos, sin = np.cos(angle), np.sin(angle)
        self.sin_over_w, self.w_sin = sin / frequencies, frequencies * sin
        responses = [tau * phi for phi in phi_functions(angle)]
        (self.p1, p2, p3), (self.v1, v2, v3) = (
            [r.imag / frequencies for r in responses],
            [r.real for r in responses],
        )
        # Quadratic g(θ) = g1 + (2(g2+g3) − 3g1 − g4)·θ + 2(g1 − (g2+g3) + g4)·θ², θ = s/step;
        # its exact response is τ·Σ_j (j−1)!·θ^(j−1)·φ_j times the j-th coefficient.
        self.dense_p = (self.p1 - 1.5 * p2 + p3, p2 - p3, p3 - 0.5 * p2)
        self.dense_v = (self.v1 - 1.5 * v2 + v3, v2 - v3, v3 - 0.5 * v2)
        self.step_p = (self.p1 - 3.0 * p2 + 4.0 * p3, 2.0 * p2 - 4.0 * p3, 4.0 * p3 - p2)
        self.step_v = (self.v1 - 3.0 * v2 + 4.0 * v3, 2.0 * v2 - 4.0 * v3, 4.0 * v3 - v2)

    def __call__(self, q, p):
        return self.cos * q + self.sin_over_w * p, self.cos * p - self.w_sin * q


def phi_functions(x, series_terms: int = 24):
    """``φ_j(i·x)`` for j = 1, 2, 3 (complex), with ``φ_j(z) = Σ_k z^k/(k+j)!``.

    The recurrence ``φ_j = (φ_(j-1) − 1/(j−1)!)/z`` from ``φ_0 = e^z`` cancels for small
    |z|, so there (|x| < 1) the series is summed instead.
    """
    z = 1j * np.asarray(x, dtype=float)
    small = np.abs(z) < 1.0
    z_small, z_large = np.where(small, z, 0.0), np.where(small, 1.0, z)
    recurrence, out = np.exp(z_large), []
    for j in range(1, 4):
        recurrence = (recurrence - 1.0 / math.factorial(j - 1)) / z_large
        series = sum(z_small**k / math.factorial(k + j) for k in range(series_terms))
        out.append(np.where(small, series, recurrence))
    return out


def empty_columns(mud_step, old_length, old_velocity, discharge, t, h):
    """Take the mud step; where a column empties within it, stop it and record the time."""
    length, velocity = mud_step[0], mud_step[1]
    crossed = np.flatnonzero((length <= 0.0) & (old_length > 0.0))
    if crossed.size:
        discharge[crossed] = t + h * hermite_zero_crossing(
            old_length[crossed], -old_velocity[crossed], length[crossed], -velocity[crossed], h
        )
    emptied = length <= 0.0
    return np.where(emptied, 0.0, length), np.where(emptied, 0.0, velocity)


def drain_tail(mud: MudColumn, length, velocity, discharge, start: float) -> None:
    """Continue the columns that outlast the riser window until they are empty.

    The column does not depend on the riser, so this loop carries only the mud and drops
    emptied samples as it goes. Fills ``discharge`` in place.
    """
    length, velocity = length.copy(), velocity.copy()
    active = np.flatnonzero(np.isnan(discharge) & (length > 0.0))
    t = start
    while active.size and t < MAX_DISCHARGE_TIME:
        column = mud.subset(active)
        lm, v, done = length[active], velocity[active], discharge[active]
        for _ in range(64):
            step = column.rk4_step(lm, v, MUD_TAIL_STEP)
            lm, v = empty_columns(step, lm, v, done, t, MUD_TAIL_STEP)
            t += MUD_TAIL_STEP
            if not np.isnan(done).any():
                break
        discharge[active] = done
        length[active], velocity[active] = lm, v
        active = active[np.isnan(done)]
