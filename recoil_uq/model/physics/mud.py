"""Mud discharge: the whole-fluid-column model (Eq. 1, App. A of [1]_, model-spec §4).

After disconnection the mud column (length ``Lm``, from L down to 0) drains out of the riser
bottom while seawater refills it from the top through the fill-up valves. One velocity ``v``
(downward) is shared by the annulus and the drill-pipe bore. The column does not feel the
riser motion, so it can be advanced on its own; the riser feels it through the wall
friction ``Ff`` (Eq. 2) and the frontal force ``Fend`` (A-5).

Wall friction (A-1, A-2) for each fluid (seawater over length ``Lw = L − Lm``, mud over
``Lm``) on each of three walls: riser inner wall (annulus, roughness ε1), drill-pipe outer
wall (annulus, ε2), drill-pipe bore (ε3). Darcy friction factor: laminar ``64/Re`` below
Re = 2300 and Haaland (A-3) at and above (a hard switch, as printed).

References
----------
.. [1] Y. Wang, D. Gao, Ocean Engineering 189 (2019) 106406, doi:10.1016/j.oceaneng.2019.106406
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from recoil_uq.model.params import RecoilParameters

__all__ = ["LAMINAR_LIMIT", "haaland_friction_factor", "darcy_friction_factor", "MudColumn"]

#: Reynolds number at which the friction factor switches from laminar to Haaland [-].
LAMINAR_LIMIT = 2300.0


def haaland_friction_factor(reynolds, relative_roughness):
    """Darcy friction factor of Haaland, Eq. (A-3) of [1]_ [-].

    ``1/√f = −1.8·log10[6.9/Re + (ε/3.7)^1.11]``. Only meaningful for turbulent flow: it has a
    pole near Re ≈ 7, which is why :func:`darcy_friction_factor` never uses it below 2300.
    """
    return _haaland(reynolds, (np.asarray(relative_roughness) / 3.7) ** 1.11)


def _haaland(reynolds, roughness_term):
    """Haaland with the roughness term ``(ε/3.7)^1.11`` already computed."""
    return 1.0 / (1.8 * np.log10(6.9 / np.asarray(reynolds) + roughness_term)) ** 2


def darcy_friction_factor(reynolds, relative_roughness):
    """Darcy friction factor: ``64/Re`` below Re = 2300, Haaland at and above [-]."""
    reynolds = np.asarray(reynolds, dtype=float)
    turbulent = haaland_friction_factor(np.maximum(reynolds, LAMINAR_LIMIT), relative_roughness)
    with np.errstate(divide="ignore"):
        return np.where(reynolds < LAMINAR_LIMIT, 64.0 / reynolds, turbulent)


@dataclass(frozen=True)
class MudColumn:
    """Per-sample constants of the fluid column, arranged as (wall, fluid, sample) arrays.

    Walls: 0 riser inner wall, 1 drill-pipe outer wall (both in the annulus), 2 drill-pipe
    bore. Fluids: 0 seawater, 1 mud. Build it with :meth:`build`.
    """

    length: np.ndarray          #: riser length L [m], shape (n,)
    area: np.ndarray            #: flow area A = Aa + Ain [m²], shape (n,)
    reynolds_per_velocity: np.ndarray  #: D/ν of each wall and fluid [s/m], (3, 2, n)
    laminar_force: np.ndarray   #: wall area × ρ × 64ν/(D·D_eff) [N·s/m²], (3, 2, n)
    roughness_term: np.ndarray  #: (ε/3.7)^1.11 of each wall, (3, 1, 1)
    force_per_dynamic: np.ndarray  #: wall area × ρ / D_eff [kg/m⁴], (3, 2, n): force = that·f·v²·L_fluid
    frontal_coefficient: np.ndarray  #: ½·ρm·A [kg/m], (n,)
    drive_per_length: np.ndarray     #: (ρm − ρw)·g·A [N/m], (n,)
    mass_water: np.ndarray      #: ρw·A [kg/m], (n,)
    mass_excess: np.ndarray     #: (ρm − ρw)·A [kg/m], (n,)

    @classmethod
    def build(cls, water_depth, riser_inner_diameter, parameters: RecoilParameters,
              friction: str = "printed", mud_density=None) -> "MudColumn":
        """Constants for riser length ``water_depth`` [m] and inner diameter [m] per sample.

        ``friction="printed"`` uses the annulus drop as printed in (A-2),
        ``Δp = ρ·v²·f·L/Dh``; ``"darcy"`` the textbook ``ρ·v²·f·L/(2·Dh)``. The bore uses
        ``ρ·v²·f·L/(2·Dsi)`` in both. ``mud_density`` [kg/m³] per sample replaces
        ``parameters.mud_density`` (the ``mud_density`` factor, model-spec-engineering E9.1).
        """
        p = parameters
        length, d_ri, rho_m = np.broadcast_arrays(
            np.atleast_1d(np.asarray(water_depth, dtype=float)),
            np.atleast_1d(np.asarray(riser_inner_diameter, dtype=float)),
            np.atleast_1d(np.asarray(p.mud_density if mud_density is None else mud_density,
                                     dtype=float)))
        d_so, d_si = p.drill_pipe_outer_diameter, p.drill_pipe_inner_diameter
        annulus = 0.25 * np.pi * (d_ri**2 - d_so**2)
        bore = 0.25 * np.pi * d_si**2
        hydraulic = d_ri - d_so
        annulus_scale = {"printed": 1.0, "darcy": 2.0}[friction]
        ones = np.ones_like(length)
        diameter = np.stack([hydraulic, hydraulic, d_si * ones])            # (3, n)
        effective = np.stack([annulus_scale * hydraulic, annulus_scale * hydraulic, 2.0 * d_si * ones])
        wall_area = np.stack([annulus, annulus, bore * ones])
        viscosity = np.array([p.seawater_viscosity, p.mud_viscosity])[None, :, None]
        density = np.stack([np.full_like(rho_m, p.seawater_density), rho_m])[None]
        roughness = np.array([p.riser_inner_roughness, p.drill_pipe_outer_roughness,
                              p.drill_pipe_inner_roughness])[:, None, None]
        area = annulus + bore
        return cls(
            length=length,
            area=area,
            reynolds_per_velocity=diameter[:, None, :] / viscosity,
            laminar_force=(wall_area / effective)[:, None, :] * density * 64.0 * viscosity
            / diameter[:, None, :],
            roughness_term=(roughness / 3.7) ** 1.11,
            force_per_dynamic=(wall_area / effective)[:, None, :] * density,
            frontal_coefficient=0.5 * rho_m * area,
            drive_per_length=(rho_m - p.seawater_density) * p.gravity * area,
            mass_water=p.seawater_density * area,
            mass_excess=(rho_m - p.seawater_density) * area,
        )

    def subset(self, index) -> "MudColumn":
        """The same column constants for the samples ``index`` only."""
        return MudColumn(**{name: value if name == "roughness_term" else value[..., index]
                            for name, value in self.__dict__.items()})

    def _wall_coefficients(self, velocity):
        """Wall force per (velocity × fluid length), (3, 2, n) [N·s/m²]: force = that·v·L_fluid.

        Laminar ``A·ρ·64ν/(D·D_eff)``; turbulent ``A·ρ·f_Haaland·|v|/D_eff``. Written without
        dividing by Re, so it is finite at rest; Haaland is only evaluated from Re = 2300 on.
        In-place operations: this is the innermost work of the solver.
        """
        speed = np.abs(velocity)
        work = self.reynolds_per_velocity * speed
        laminar = work < LAMINAR_LIMIT
        np.maximum(work, LAMINAR_LIMIT, out=work)
        np.divide(6.9, work, out=work)
        work += self.roughness_term
        np.log10(work, out=work)
        np.square(work, out=work)                      # (1.8·log10(...))² = 1/f, up to 1.8²
        np.divide(self.force_per_dynamic, work, out=work)
        work *= speed / 1.8**2
        np.copyto(work, self.laminar_force, where=laminar)
        return work

    def _fluid_lengths(self, mud_length):
        """(seawater, mud) lengths (2, n) of a column that is still draining, else zeros [m]."""
        active = mud_length > 0.0
        return np.stack([(self.length - mud_length) * active, mud_length * active])

    def forces(self, mud_length, velocity):
        """Wall forces of the column in state (``mud_length`` [m], ``velocity`` [m/s] downward).

        Returns ``(wall_forces, frontal_force)``: the (3, 2, n) wall friction forces
        ``fr1, fr2; fd1, fd2; fp1, fp2`` of (A-1) [N], each opposing the flow, and
        ``Fend = ½·ρm·A·v·|v|`` (A-5) [N]. An emptied column (``Lm <= 0``) exerts nothing.
        """
        lengths = self._fluid_lengths(mud_length)
        wall = self._wall_coefficients(velocity) * (velocity * lengths)
        frontal = self.frontal_coefficient * velocity * np.abs(velocity) * (mud_length > 0.0)
        return wall, frontal

    def rates(self, mud_length, velocity):
        """Column acceleration (Eq. 1) and the forces the riser feels.

        ``dv/dt = ((ρm − ρw)·g·Lm·A − Σ wall forces − Fend) / ((ρw·Lw + ρm·Lm)·A)`` [m/s²],
        zero once the column is empty. Returns ``(acceleration, riser_wall_friction, frontal)``
        with the riser-wall friction ``Ff = fr1 + fr2`` of Eq. (2) [N].
        """
        c = self._wall_coefficients(velocity)
        lengths = self._fluid_lengths(mud_length)
        water, mud = lengths
        active = mud > 0.0
        riser_wall = velocity * (c[0, 0] * water + c[0, 1] * mud)
        total = velocity * ((c[0, 0] + c[1, 0] + c[2, 0]) * water + (c[0, 1] + c[1, 1] + c[2, 1]) * mud)
        frontal = self.frontal_coefficient * velocity * np.abs(velocity) * active
        mass = self.mass_water * self.length + self.mass_excess * mud
        acceleration = (self.drive_per_length * mud - total - frontal) / mass * active
        return acceleration, riser_wall, frontal

    def contents_excess_force(self, mud_length, velocity, depths):
        """``A·Δp(x)``, the contents' excess pressure force at each depth of ``depths`` [N].

        model-spec-engineering E7.3: ``dp/dx = ρ(x)·(g − a) − (friction per length)/A`` from
        the column top at sea level, seawater over ``[0, Lw]`` and mud over ``[Lw, L]``, each
        fluid's wall forces spread over its length. ``A·Δp(L) = Fend``; 0 once the column is
        empty. ``depths`` is a sequence of per-sample arrays [m]; returns a list of arrays.
        """
        c = self._wall_coefficients(velocity)
        water, mud = self._fluid_lengths(mud_length)
        active = mud > 0.0
        wall_water = velocity * (c[0, 0] + c[1, 0] + c[2, 0]) * water
        wall_mud = velocity * (c[0, 1] + c[1, 1] + c[2, 1]) * mud
        drive = self.drive_per_length * mud
        frontal = self.frontal_coefficient * velocity * np.abs(velocity) * active
        mass_mud = (self.mass_water + self.mass_excess) * mud
        acceleration = (drive - wall_water - wall_mud - frontal) / (
            self.mass_water * water + mass_mud)
        above = self.mass_water * water * acceleration + wall_water    # seawater share
        below = drive - mass_mud * acceleration - wall_mud             # mud share
        out = []
        with np.errstate(invalid="ignore", divide="ignore"):
            for x in depths:
                in_water = -np.where(water > 0.0, np.minimum(x, water) / water, 0.0) * above
                in_mud = np.where(x > water, (x - water) / np.where(active, mud, 1.0), 0.0) * below
                out.append(np.where(active, in_water + in_mud, 0.0))
        return out

    def rk4_step(self, mud_length, velocity, step):
        """One classic Runge-Kutta step of ``dLm/dt = −v``, ``dv/dt`` of :meth:`rates`.

        Returns ``(mud_length, velocity, riser_wall_friction, frontal)`` where the last two
        are lists of the forces at the four stages (at t, t+h/2, t+h/2, t+h), which the
        riser integrator takes as its mud forcing.
        """
        half = 0.5 * step
        a1, ff1, fe1 = self.rates(mud_length, velocity)
        v2 = velocity + half * a1
        a2, ff2, fe2 = self.rates(mud_length - half * velocity, v2)
        v3 = velocity + half * a2
        a3, ff3, fe3 = self.rates(mud_length - half * v2, v3)
        v4 = velocity + step * a3
        a4, ff4, fe4 = self.rates(mud_length - step * v3, v4)
        sixth = step / 6.0
        new_length = mud_length - sixth * (velocity + 2.0 * (v2 + v3) + v4)
        new_velocity = velocity + sixth * (a1 + 2.0 * (a2 + a3) + a4)
        return new_length, new_velocity, [ff1, ff2, ff3, ff4], [fe1, fe2, fe3, fe4]
