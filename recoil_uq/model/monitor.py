"""What the time loop observes along the trajectory (model-spec §6, model-spec-engineering
E9.4, E11): extremes and crossings between the step points, and in force balance the
tensioner force, the effective tensions and the energy the valve and floor take out.

:class:`Monitor` is fed the modal state at every half step by
:func:`recoil_uq.model.solver.simulate`'s loop and gives the observed per-sample outputs at
the end. Extremes are located between the points on Hermite cubics
(:mod:`recoil_uq.model.extrema`).
"""

from __future__ import annotations

import numpy as np

from recoil_uq.model.equations import Batch, Forcing
from recoil_uq.model.extrema import CrossingTracker, ExtremumTracker
from recoil_uq.model.integrator import sum3, to_physical
from recoil_uq.model.options import ResolvedOptions
from recoil_uq.model.physics.mud import MudColumn

__all__ = ["Monitor", "SPRING_DEPTHS"]

#: Depths of the two riser springs as fractions of L (E7.2).
SPRING_DEPTHS = (1.0 / 3.0, 2.0 / 3.0)


class Monitor:
    """Everything observed along the trajectory at each half step (step ends and mid-steps).

    Extremes (located between the points on Hermite cubics), crossings (stroke-out, first
    fall, re-contact) and, in force balance, the tensioner force, effective tensions and the
    energy the valve and floor take out (Simpson's rule over each step).
    """

    def __init__(self, batch: Batch, forcing: Forcing, options: ResolvedOptions):
        n, self.half = batch.size, 0.5 * options.time_step
        self.batch, self.forcing, self.options = batch, forcing, options
        half = self.half
        self.clearance = ExtremumTracker(n, half, min_after_first_peak=True)
        self.piston = ExtremumTracker(n, half)
        self.speed = ExtremumTracker(n, half)
        self.vessel = ExtremumTracker(n, half)  # the heave x0
        self.fall = CrossingTracker(n, half, strict=False, check_start=False)
        self.recontact = CrossingTracker(n, half)
        self.watch_stroke = options.stroke_limits is not None
        self.stroke = (CrossingTracker(n, half), CrossingTracker(n, half))
        self.force_balance = options.force_balance
        if self.force_balance:
            self.force = ExtremumTracker(n, half)
            self.tension = (ExtremumTracker(n, half), ExtremumTracker(n, half))
            self.energy = np.zeros(n)
            self.contents = np.zeros((2, n))
        self.index = 0
        self.last = None  # the force-balance series values of the latest point

    def observe(self, q, p, g, x0, dx0, ddx0, end: bool):
        """Feed the state at the next half step; returns the clearance there [m]."""
        b = self.batch
        lmrp, top = b.modes[2], b.modes[0]
        t = self.index * self.half
        clearance = b.elongation + sum3(lmrp, q)
        # at t = 0 the LMRP is at rest exactly (E5), not to the round-off of the modes
        velocity = b.initial_velocity[2] if self.index == 0 else sum3(lmrp, p)
        acceleration = sum3(lmrp, g - b.frequencies * b.frequencies * q)
        self.clearance.add(clearance, velocity)
        xp, rate = sum3(top, q) - x0, sum3(top, p) - dx0
        self.piston.add(xp, rate)
        self.speed.add(velocity, acceleration)
        self.vessel.add(x0, dx0)
        self.fall.add(velocity, acceleration)
        fallen = ~np.isnan(self.fall.time)
        self.recontact.add(clearance, velocity, armed=fallen, start_time=self.fall.time)
        if self.watch_stroke:
            self.stroke[0].add(b.stroke_high - xp, -rate)
            self.stroke[1].add(xp - b.stroke_low, rate)
        if self.force_balance:
            self._observe_forces(t, q, p, g, x0, dx0, ddx0, end)
        self.index += 1
        return clearance

    def _observe_forces(self, t, q, p, g, x0, dx0, ddx0, end: bool):
        b = self.batch
        tensioner = self.forcing.tensioner(t, q, p, x0, dx0)
        top_acceleration = sum3(b.modes[0], g - b.frequencies * b.frequencies * q)
        acceleration_xp = top_acceleration - ddx0  # ẍp = ü1 − ẍ0
        self.force.add(tensioner.raw, tensioner.rate_of_raw(acceleration_xp))
        u, v = to_physical(b.modes, q), to_physical(b.modes, p)
        tensions = []
        for j in range(2):
            # the contents term is held over the half step (it changes slowly, E11)
            value = b.riser_stiffness * (u[j] - u[j + 1]) - b.bore_share * self.contents[j]
            self.tension[j].add(value, b.riser_stiffness * (v[j] - v[j + 1]))
            tensions.append(value)
        weight = (1.0 if self.index == 0 else 2.0 if end else 4.0) * self.options.time_step / 6.0
        self.energy += weight * (tensioner.gas - tensioner.delivered) * tensioner.rate
        self.last = (tensioner.delivered, np.stack(tensions))
        self._last_weight_term = (tensioner.gas - tensioner.delivered) * tensioner.rate

    def update_contents(self, mud: MudColumn, length, velocity, column) -> None:
        """The contents' excess pressure force A·Δp at the spring depths (E7.3), per sample."""
        if self.force_balance:
            depths = [f * mud.length for f in SPRING_DEPTHS]
            forces = mud.contents_excess_force(length, velocity, depths)
            self.contents = np.stack([f[column] for f in forces])

    def finish(self) -> dict:
        """The observed outputs (E9.4)."""
        b, n = self.batch, self.batch.size
        clear, piston, speed = self.clearance.finish(), self.piston.finish(), self.speed.finish()
        vessel = self.vessel.finish()
        out = {
            "max_clearance": clear.max_value,
            "time_of_max_clearance": clear.max_time,
            "min_clearance": clear.min_value,
            "time_of_min_clearance": clear.min_time,
            "max_piston_displacement": np.maximum(piston.max_value, -piston.min_value),
            "max_lmrp_velocity": np.maximum(speed.max_value, -speed.min_value),
            "max_heave": np.maximum(vessel.max_value, -vessel.min_value),
            "highest_piston_displacement": piston.max_value,
            "time_of_highest_piston_displacement": piston.max_time,
            "lowest_piston_displacement": piston.min_value,
            "time_of_lowest_piston_displacement": piston.min_time,
            "initial_piston_displacement": b.initial_piston,
            "max_lmrp_up_velocity": speed.max_value,
            "time_of_max_lmrp_up_velocity": speed.max_time,
            "time_of_first_fall": self.fall.time,
            "time_of_recontact": self.recontact.time,
            # at the start of the fall the LMRP is at rest: no impact speed (E8)
            "recontact_speed": np.where(
                self.recontact.time == self.fall.time, 0.0, -self.recontact.slope
            ),
        }
        stroke_time, stroke_speed = np.full(n, np.nan), np.full(n, np.nan)
        if self.watch_stroke:
            up, down = self.stroke
            first_up = ~(down.time < up.time)
            stroke_time = np.where(first_up, up.time, down.time)
            stroke_speed = np.abs(np.where(first_up, up.slope, down.slope))
        out.update({"time_of_stroke_out": stroke_time, "stroke_out_speed": stroke_speed})
        if self.force_balance:
            force = self.force.finish()
            t1, t2 = (tr.finish() for tr in self.tension)
            lower = t2.min_value < t1.min_value
            self.energy -= self.options.time_step / 6.0 * self._last_weight_term
            out.update(
                {
                    "max_tensioner_force": np.maximum(force.max_value, 0.0),
                    "time_of_max_tensioner_force": force.max_time,
                    "min_tensioner_force": force.min_value,
                    "time_of_min_tensioner_force": force.min_time,
                    "min_effective_tension": np.where(lower, t2.min_value, t1.min_value),
                    "time_of_min_effective_tension": np.where(lower, t2.min_time, t1.min_time),
                    "depth_of_min_effective_tension": b.water_depth
                    * np.where(lower, SPRING_DEPTHS[1], SPRING_DEPTHS[0]),
                    "ars_coefficient": b.valve,
                    "ars_energy": self.energy,
                }
            )
            out.update(b.fixed)
        return out
