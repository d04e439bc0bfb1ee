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
    r"""Darcy friction factor of Haaland for turbulent pipe flow, Eq. (A-3) of [1]_.

    Parameters
    ----------
    reynolds : array_like
        Reynolds number Re = v·D/ν of the flow [-].
    relative_roughness : array_like
        Relative wall roughness ε (roughness height over diameter) [-].

    Returns
    -------
    numpy.ndarray
        Darcy friction factor f, the broadcast shape of the arguments [-].

    Notes
    -----
    .. math::

       \frac{1}{\sqrt f} = -1.8 \log_{10}\left[\frac{6.9}{Re}
                           + \left(\frac{\varepsilon}{3.7}\right)^{1.11}\right]

    Only meaningful for turbulent flow: it has a pole near Re ≈ 7, which is why
    :func:`darcy_friction_factor` never uses it below :data:`LAMINAR_LIMIT`.

    References
    ----------
    .. [1] Y. Wang, D. Gao, Ocean Engineering 189 (2019) 106406,
       doi:10.1016/j.oceaneng.2019.106406
    .. [2] S.E. Haaland, "Simple and explicit formulas for the friction factor in turbulent
       pipe flow", J. Fluids Eng. 105 (1983) 89-90, doi:10.1115/1.3240948

    Examples
    --------
    Riser inner wall (ε1 = 9.37e-5) at Re = 1e5:

    >>> round(float(haaland_friction_factor(1e5, 9.37e-5)), 6)
    0.018235
    """
    return _haaland(reynolds, (np.asarray(relative_roughness) / 3.7) ** 1.11)


def _haaland(reynolds, roughness_term):
    """Haaland with the roughness term ``(ε/3.7)^1.11`` already computed."""
    return 1.0 / (1.8 * np.log10(6.9 / np.asarray(reynolds) + roughness_term)) ** 2


def darcy_friction_factor(reynolds, relative_roughness):
    r"""Darcy friction factor with the laminar/turbulent switch of model-spec §4.

    Parameters
    ----------
    reynolds : array_like
        Reynolds number Re = v·D/ν of the flow, ≥ 0 [-].
    relative_roughness : array_like
        Relative wall roughness ε [-].

    Returns
    -------
    numpy.ndarray
        Darcy friction factor f, the broadcast shape of the arguments; ``inf`` at Re = 0 [-].

    Notes
    -----
    .. math::

       f = \begin{cases} 64/Re & Re < 2300 \\
                         f_{Haaland}(Re, \varepsilon) \text{ of (A-3)} & Re \ge 2300
           \end{cases}

    A hard switch, as printed in [1]_ (no transition blending).

    References
    ----------
    .. [1] Y. Wang, D. Gao, Ocean Engineering 189 (2019) 106406,
       doi:10.1016/j.oceaneng.2019.106406

    Examples
    --------
    >>> [round(float(f), 6) for f in darcy_friction_factor([1000.0, 1e5], 9.37e-5)]
    [0.064, 0.018235]
    """
    reynolds = np.asarray(reynolds, dtype=float)
    turbulent = haaland_friction_factor(np.maximum(reynolds, LAMINAR_LIMIT), relative_roughness)
    with np.errstate(divide="ignore"):
        return np.where(reynolds < LAMINAR_LIMIT, 64.0 / reynolds, turbulent)


@dataclass(frozen=True)
class MudColumn:
    """Per-sample constants of the whole-fluid-column mud model, Eq. (1) and App. A of [1]_.

    Arrays are arranged as (wall, fluid, sample). Walls: 0 riser inner wall, 1 drill-pipe
    outer wall (both in the annulus), 2 drill-pipe bore. Fluids: 0 seawater, 1 mud. Build it
    with :meth:`build`; the state is the mud length ``Lm`` [m] and the column velocity ``v``
    (downward) [m/s].

    References
    ----------
    .. [1] Y. Wang, D. Gao, Ocean Engineering 189 (2019) 106406,
       doi:10.1016/j.oceaneng.2019.106406

    Examples
    --------
    >>> from recoil_uq.model.params import wang_gao_2019 as p
    >>> column = MudColumn.build(p.water_depth, p.riser_inner_diameter, p)
    >>> round(float(column.area[0]), 6)
    0.17952
    """

    length: np.ndarray  #: riser length L [m], shape (n,)
    area: np.ndarray  #: flow area A = Aa + Ain [m²], shape (n,)
    reynolds_per_velocity: np.ndarray  #: D/ν of each wall and fluid [s/m], (3, 2, n)
    laminar_force: np.ndarray  #: wall area × ρ × 64ν/(D·D_eff) [N·s/m²], (3, 2, n)
    roughness_term: np.ndarray  #: (ε/3.7)^1.11 of each wall, (3, 1, 1)
    force_per_dynamic: (
        np.ndarray
    )  #: wall area × ρ / D_eff [kg/m⁴], (3, 2, n): force = that·f·v²·L_fluid
    frontal_coefficient: np.ndarray  #: ½·ρm·A [kg/m], (n,)
    drive_per_length: np.ndarray  #: (ρm − ρw)·g·A [N/m], (n,)
    mass_water: np.ndarray  #: ρw·A [kg/m], (n,)
    mass_excess: np.ndarray  #: (ρm − ρw)·A [kg/m], (n,)

    @classmethod
    def build(
        cls,
        water_depth,
        riser_inner_diameter,
        parameters: RecoilParameters,
        friction: str = "printed",
        mud_density=None,
    ) -> MudColumn:
        r"""Constants of the column for each sample (model-spec §4).

        Parameters
        ----------
        water_depth : array_like
            Riser length L, equal to the water depth [m].
        riser_inner_diameter : array_like
            Riser inner diameter Dri [m].
        parameters : RecoilParameters
            Drill-pipe diameters Dso, Dsi [m], relative roughnesses ε1, ε2, ε3 [-],
            densities ρw, ρm [kg/m³], viscosities νw, νm [m²/s] and gravity g [m/s²].
        friction : {"printed", "darcy"}, default "printed"
            Annulus pressure drop: ``"printed"`` as printed in (A-2) (model-spec §4), or the
            textbook Darcy-Weisbach form.
        mud_density : array_like, optional
            Mud density ρm per sample, replacing ``parameters.mud_density`` (the
            ``mud_density`` factor, model-spec-engineering E9.1) [kg/m³].

        Returns
        -------
        MudColumn
            The constants, broadcast over the samples (at least 1-d).

        Notes
        -----
        Areas :math:`A_a = \tfrac{\pi}{4}(D_{ri}^2 - D_{so}^2)`,
        :math:`A_{in} = \tfrac{\pi}{4} D_{si}^2`, :math:`A = A_a + A_{in}`, hydraulic
        diameter :math:`D_h = D_{ri} - D_{so}`. Pressure drops, Eq. (A-2) as read by
        model-spec §4:

        .. math::

           \Delta p_{annulus} = \frac{\rho v^2 f L_{fluid}}{D_h} \;(\text{"printed"}), \quad
           \frac{\rho v^2 f L_{fluid}}{2 D_h} \;(\text{"darcy"}), \qquad
           \Delta p_{bore} = \frac{\rho v^2 f L_{fluid}}{2 D_{si}}

        with ρ, ν and :math:`L_{fluid}` of the fluid concerned (seawater over
        :math:`L_w = L - L_m`, mud over :math:`L_m`).

        References
        ----------
        .. [1] Y. Wang, D. Gao, Ocean Engineering 189 (2019) 106406,
           doi:10.1016/j.oceaneng.2019.106406

        Examples
        --------
        >>> from recoil_uq.model.params import wang_gao_2019 as p
        >>> column = MudColumn.build([500.0, 3000.0], p.riser_inner_diameter, p)
        >>> column.length.tolist(), round(float(column.area[1]), 6)
        ([500.0, 3000.0], 0.17952)
        """
        p = parameters
        length, d_ri, rho_m = np.broadcast_arrays(
            np.atleast_1d(np.asarray(water_depth, dtype=float)),
            np.atleast_1d(np.asarray(riser_inner_diameter, dtype=float)),
            np.atleast_1d(
                np.asarray(p.mud_density if mud_density is None else mud_density, dtype=float)
            ),
        )
        d_so, d_si = p.drill_pipe_outer_diameter, p.drill_pipe_inner_diameter
        annulus = 0.25 * np.pi * (d_ri**2 - d_so**2)
        bore = 0.25 * np.pi * d_si**2
        hydraulic = d_ri - d_so
        annulus_scale = {"printed": 1.0, "darcy": 2.0}[friction]
        ones = np.ones_like(length)
        diameter = np.stack([hydraulic, hydraulic, d_si * ones])  # (3, n)
        effective = np.stack(
            [annulus_scale * hydraulic, annulus_scale * hydraulic, 2.0 * d_si * ones]
        )
        wall_area = np.stack([annulus, annulus, bore * ones])
        viscosity = np.array([p.seawater_viscosity, p.mud_viscosity])[None, :, None]
        density = np.stack([np.full_like(rho_m, p.seawater_density), rho_m])[None]
        roughness = np.array(
            [p.riser_inner_roughness, p.drill_pipe_outer_roughness, p.drill_pipe_inner_roughness]
        )[:, None, None]
        area = annulus + bore
        return cls(
            length=length,
            area=area,
            reynolds_per_velocity=diameter[:, None, :] / viscosity,
            laminar_force=(wall_area / effective)[:, None, :]
            * density
            * 64.0
            * viscosity
            / diameter[:, None, :],
            roughness_term=(roughness / 3.7) ** 1.11,
            force_per_dynamic=(wall_area / effective)[:, None, :] * density,
            frontal_coefficient=0.5 * rho_m * area,
            drive_per_length=(rho_m - p.seawater_density) * p.gravity * area,
            mass_water=p.seawater_density * area,
            mass_excess=(rho_m - p.seawater_density) * area,
        )

    def _wall_coefficients(self, velocity):
        """Wall force per velocity and fluid length, (3, 2, n) [N·s/m²], computed in place."""
        speed = np.abs(velocity)
        work = self.reynolds_per_velocity * speed
        laminar = work < LAMINAR_LIMIT
        np.maximum(work, LAMINAR_LIMIT, out=work)
        np.divide(6.9, work, out=work)
        work += self.roughness_term
        np.log10(work, out=work)
        np.square(work, out=work)  # (1.8·log10(...))² = 1/f, up to 1.8²
        np.divide(self.force_per_dynamic, work, out=work)
        work *= speed / 1.8**2
        np.copyto(work, self.laminar_force, where=laminar)
        return work

    def _fluid_lengths(self, mud_length):
        """(seawater, mud) lengths (2, n) of a column that is still draining, else zeros [m]."""
        active = mud_length > 0.0
        return np.stack([(self.length - mud_length) * active, mud_length * active])

    def forces(self, mud_length, velocity):
        r"""Wall friction and frontal forces of the column, Eqs. (A-1), (A-5) of [1]_.

        Parameters
        ----------
        mud_length : array_like
            Mud length Lm still in the riser, from L down to 0, per sample [m].
        velocity : array_like
            Column velocity v, positive downward (draining), per sample [m/s].

        Returns
        -------
        wall_forces : numpy.ndarray
            ``fr1, fr2; fd1, fd2; fp1, fp2`` of (A-1), shape (3, 2, n): (wall, fluid,
            sample), each positive when it opposes the downward flow [N].
        frontal_force : numpy.ndarray
            Fend, shape (n,), positive for a draining column [N].

        Notes
        -----
        .. math::

           f_{r} = A_a \Delta p_r, \quad f_{d} = A_a \Delta p_d, \quad
           f_{p} = A_{in} \Delta p_p \quad \text{(A-1)}, \qquad
           F_{end} = \tfrac12 \rho_m A\, v |v| \quad \text{(A-5)}

        with the pressure drops of (A-2) (see :meth:`build`). An emptied column
        (``Lm <= 0``) exerts nothing.

        References
        ----------
        .. [1] Y. Wang, D. Gao, Ocean Engineering 189 (2019) 106406,
           doi:10.1016/j.oceaneng.2019.106406

        Examples
        --------
        >>> import numpy as np
        >>> from recoil_uq.model.params import wang_gao_2019 as p
        >>> column = MudColumn.build(p.water_depth, p.riser_inner_diameter, p)
        >>> wall, frontal = column.forces(np.array([3000.0]), np.array([1.0]))
        >>> round(float(wall[0, 1, 0]), 1), round(float(frontal[0]), 3)
        (84486.9, 125.664)
        """
        lengths = self._fluid_lengths(mud_length)
        wall = self._wall_coefficients(velocity) * (velocity * lengths)
        frontal = self.frontal_coefficient * velocity * np.abs(velocity) * (mud_length > 0.0)
        return wall, frontal

    def rates(self, mud_length, velocity):
        r"""Column acceleration, Eq. (1) of [1]_, and the forces the riser feels.

        Parameters
        ----------
        mud_length : array_like
            Mud length Lm still in the riser, from L down to 0, per sample [m].
        velocity : array_like
            Column velocity v, positive downward (draining), per sample [m/s].

        Returns
        -------
        acceleration : numpy.ndarray
            dv/dt, positive downward; zero once the column is empty [m/s²].
        riser_wall_friction : numpy.ndarray
            Ff = fr1 + fr2 of Eq. (2), the friction on the riser inner wall, positive when it
            opposes the downward flow [N].
        frontal : numpy.ndarray
            Fend of (A-5) [N].

        Notes
        -----
        .. math::

           \frac{dv}{dt} = \frac{(\rho_m - \rho_w) g L_m A - \sum f - F_{end}}
                                {(\rho_w L_w + \rho_m L_m) A} \quad \text{(1), (A-4)}

        with :math:`\sum f` the six wall forces of (A-1) (model-spec §4).

        References
        ----------
        .. [1] Y. Wang, D. Gao, Ocean Engineering 189 (2019) 106406,
           doi:10.1016/j.oceaneng.2019.106406

        Examples
        --------
        At rest the mud column starts to fall at :math:`(\rho_m - \rho_w) g / \rho_m`:

        >>> import numpy as np
        >>> from recoil_uq.model.params import wang_gao_2019 as p
        >>> column = MudColumn.build(p.water_depth, p.riser_inner_diameter, p)
        >>> acceleration, friction, frontal = column.rates(np.array([3000.0]), np.array([0.0]))
        >>> round(float(acceleration[0]), 6)
        2.627679
        """
        c = self._wall_coefficients(velocity)
        lengths = self._fluid_lengths(mud_length)
        water, mud = lengths
        active = mud > 0.0
        riser_wall = velocity * (c[0, 0] * water + c[0, 1] * mud)
        total = velocity * (
            (c[0, 0] + c[1, 0] + c[2, 0]) * water + (c[0, 1] + c[1, 1] + c[2, 1]) * mud
        )
        frontal = self.frontal_coefficient * velocity * np.abs(velocity) * active
        mass = self.mass_water * self.length + self.mass_excess * mud
        acceleration = (self.drive_per_length * mud - total - frontal) / mass * active
        return acceleration, riser_wall, frontal

    def contents_excess_force(self, mud_length, velocity, depths):
        r"""The contents' excess pressure force ``A·Δp(x)`` at given depths (E7.3).

        Parameters
        ----------
        mud_length : array_like
            Mud length Lm still in the riser, from L down to 0, per sample [m].
        velocity : array_like
            Column velocity v, positive downward (draining), per sample [m/s].
        depths : sequence of array_like
            Depths x below the column top at sea level, each per sample, in [0, L] [m].

        Returns
        -------
        list of numpy.ndarray
            ``A·Δp(x)`` for each entry of ``depths``, with Δp = p_i − p_e the excess of the
            internal over the external pressure; 0 once the column is empty [N].

        Notes
        -----
        model-spec-engineering E7.3 integrates
        :math:`dp/dx = \rho(x)(g - a) - (\text{friction per length})/A` from the column
        top, seawater over :math:`[0, L_w]` and mud over :math:`[L_w, L]`, each fluid's wall
        forces :math:`F_w`, :math:`F_m` spread over its length:

        .. math::

           A\,\Delta p(x) = \begin{cases}
               -\dfrac{x}{L_w}(\rho_w A L_w a + F_w) & x \le L_w \\
               -(\rho_w A L_w a + F_w) + \dfrac{x - L_w}{L_m}(D - \rho_m A L_m a - F_m)
               & x > L_w \end{cases}

        with the drive :math:`D = (\rho_m - \rho_w) g L_m A` and the acceleration
        :math:`a` of :meth:`rates`. Check: :math:`A\,\Delta p(L) = F_{end}`.

        References
        ----------
        .. [1] Y. Wang, D. Gao, Ocean Engineering 189 (2019) 106406,
           doi:10.1016/j.oceaneng.2019.106406
        .. [2] recoil_uq model-spec-engineering (/work/shared/model-spec-engineering.md), E7.3.

        Examples
        --------
        Half drained at 2 m/s; at the bottom the excess force is Fend:

        >>> import numpy as np
        >>> from recoil_uq.model.params import wang_gao_2019 as p
        >>> column = MudColumn.build(p.water_depth, p.riser_inner_diameter, p)
        >>> lm, v = np.array([1500.0]), np.array([2.0])
        >>> top, bottom = column.contents_excess_force(lm, v, [np.array([1000.0]),
        ...                                                    np.array([3000.0])])
        >>> round(float(top[0]), 1), round(float(bottom[0]), 3)
        (-233308.8, 502.656)
        >>> round(float(column.forces(lm, v)[1][0]), 3)
        502.656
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
            self.mass_water * water + mass_mud
        )
        above = self.mass_water * water * acceleration + wall_water  # seawater share
        below = drive - mass_mud * acceleration - wall_mud  # mud share
        out = []
        with np.errstate(invalid="ignore", divide="ignore"):
            for x in depths:
                in_water = -np.where(water > 0.0, np.minimum(x, water) / water, 0.0) * above
                in_mud = np.where(x > water, (x - water) / np.where(active, mud, 1.0), 0.0) * below
                out.append(np.where(active, in_water + in_mud, 0.0))
        return out

    def rk4_step(self, mud_length, velocity, step):
        r"""One classic Runge-Kutta step of the column, Eq. (1) of [1]_.

        Besides the new state it returns the forces at the four stages, which the riser
        integrator takes as its mud forcing.

        Parameters
        ----------
        mud_length : array_like
            Mud length Lm still in the riser, from L down to 0, per sample [m].
        velocity : array_like
            Column velocity v, positive downward (draining), per sample [m/s].
        step : float
            Time step h [s].

        Returns
        -------
        mud_length : numpy.ndarray
            Lm at t + h [m].
        velocity : numpy.ndarray
            v at t + h, downward [m/s].
        riser_wall_friction : list of numpy.ndarray
            Ff of :meth:`rates` at the four stages (t, t+h/2, t+h/2, t+h) [N].
        frontal : list of numpy.ndarray
            Fend at the four stages [N].

        Notes
        -----
        .. math::

           \frac{dL_m}{dt} = -v, \qquad \frac{dv}{dt} = a(L_m, v)

        with the acceleration :math:`a` of :meth:`rates`, from :math:`L_m = L`, :math:`v = 0`.

        References
        ----------
        .. [1] Y. Wang, D. Gao, Ocean Engineering 189 (2019) 106406,
           doi:10.1016/j.oceaneng.2019.106406

        Examples
        --------
        Drain the base-case column in steps of 1 s; the crossing of ``Lm = 0``, interpolated
        in the last step, is the discharge time (≈ 1104.6 s, model-spec §5):

        >>> import numpy as np
        >>> from recoil_uq.model.params import wang_gao_2019 as p
        >>> column = MudColumn.build(p.water_depth, p.riser_inner_diameter, p)
        >>> lm, v, t = np.array([3000.0]), np.array([0.0]), 0.0
        >>> while lm[0] > 0.0:
        ...     lm, v, _, _ = column.rk4_step(lm, v, 1.0)
        ...     t += 1.0
        >>> round(t + float(lm[0] / v[0]), 1)
        1104.6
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
