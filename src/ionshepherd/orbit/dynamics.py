"""The right-hand side of seed 000's relative motion: every force of the pair, from the one kernel of each equation.

:class:`PairDynamics` evaluates, at one state (floats, inside the integrator) or along a sampled
trajectory (numpy arrays, afterwards), the reference orbit's rates (:func:`~ionshepherd.orbit.kepler.reference_rates`),
the air velocities V_a^s, V_a^d (:func:`~ionshepherd.orbit.relative.air_velocity`), the drag of each
body (:func:`~ionshepherd.orbit.relative.drag_force`, eq. (4)), the compensation thruster and plates
(:func:`compensation_y_N`: F_c and the usage coefficients of :mod:`ionshepherd.orbit.control`), the
feedback laws (law (7) and the in-plane laws) and the linearised equations (1)-(3)
(:func:`~ionshepherd.orbit.relative.relative_acceleration`).  Nothing here is written twice: the
inertial check (:mod:`ionshepherd.orbit.inertial`) calls the same kernels.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from .atmosphere import density_function
from .control import compensation_force, usage_coefficients, usage_rule
from .kepler import reference_rates
from .pair import Controller, PairModel
from .relative import air_velocity, drag_force, relative_acceleration

__all__ = ["PairDynamics", "compensation_y_N", "compensation_y", "saturate"]


def saturate(v, lim):
    """``v`` clipped to [-lim, lim] (floats or arrays; ``lim = inf`` passes it through)."""
    if lim == math.inf:
        return v
    if isinstance(v, np.ndarray):
        return np.clip(v, -lim, lim)
    return -lim if v < -lim else (lim if v > lim else v)


def compensation_y_N(main_thrust_y_N, beam_force_y_N, shepherd_drag_y_N, plates_drag_y_N, debris_drag_y_N,
                     shepherd_mass_kg, debris_mass_kg, max_thrust_N):
    """The along-track (y) force of the compensation thruster and plates on the shepherd, signed, N.

    Arguments are signed y components (orbital frame, y along the flight): the main thruster's push
    on the shepherd, the beam force on the debris, the shepherd's drag (compensator plates included),
    the plates' share of it, and the debris' drag at its nominal position.  F_c is seed 000's
    compensation force with the shepherd's drag without the plates
    (:func:`~ionshepherd.orbit.control.compensation_force_N`); the thruster gives
    min(max(F_c - D_p, 0), T_max) against the flight and the plates, which the shepherd's area counts
    as deployed, give back (1 - k_ac) D_p (:func:`~ionshepherd.orbit.control.usage_coefficients`).
    Floats or arrays.
    """
    if not (isinstance(shepherd_drag_y_N, np.ndarray) or isinstance(debris_drag_y_N, np.ndarray)):
        return compensation_y(main_thrust_y_N, beam_force_y_N, shepherd_drag_y_N, plates_drag_y_N, debris_drag_y_N,
                              shepherd_mass_kg, debris_mass_kg, max_thrust_N)
    plates = -plates_drag_y_N
    fc = compensation_force(main_thrust_y_N, -beam_force_y_N, shepherd_mass_kg, debris_mass_kg,
                            -(shepherd_drag_y_N - plates_drag_y_N), -debris_drag_y_N)
    use = usage_coefficients(fc, plates)
    return -np.minimum(use.thrust_N, max_thrust_N) + (1.0 - use.k_ac) * plates


def compensation_y(main_thrust_y_N, beam_force_y_N, shepherd_drag_y_N, plates_drag_y_N, debris_drag_y_N,
                   shepherd_mass_kg, debris_mass_kg, max_thrust_N):
    """:func:`compensation_y_N` on floats (the right-hand sides; compiled as is by :mod:`.compiled`)."""
    plates = -plates_drag_y_N
    fc = compensation_force(main_thrust_y_N, -beam_force_y_N, shepherd_mass_kg, debris_mass_kg,
                            -(shepherd_drag_y_N - plates_drag_y_N), -debris_drag_y_N)
    thrust, k_ac = usage_rule(fc, plates)
    return -min(thrust, max_thrust_N) + (1.0 - k_ac) * plates


class PairDynamics:
    """Forces and accelerations of the linearised model for one pair and one controller (floats or arrays)."""

    def __init__(self, model: PairModel, controller: Controller):
        o = model.orbit
        self.model, self.controller = model, controller
        self.e = o.eccentricity
        self.p = o.semi_major_axis_m * (1 - o.eccentricity ** 2)
        self.mu = o.mu_m3_s2
        self.n_p = math.sqrt(self.mu / self.p ** 3)
        self.sq = math.sqrt(self.mu / self.p)
        self.argp = o.argument_of_perigee_rad
        self.ci, self.si = math.cos(o.inclination_rad), math.sin(o.inclination_rad)
        self.we = model.earth_rotation_rate_rad_s
        self.Re = model.earth_radius_m
        self.ms, self.md = model.shepherd.mass_kg, model.debris.mass_kg
        self.bs = model.shepherd.drag_area_m2
        self.bd = model.debris.drag_area_m2
        self.bac = 0.5 * model.shepherd.drag_coefficient * model.compensator_area_m2
        self.Fb = model.beam_force_N
        self.Fm = model.main_thrust_force_N
        self.Ln = model.nominal_position_m
        fld = model.beam_force_field
        self.field = fld if fld is not None and fld.follows_position else None
        self.dens_scalar = density_function(model.atmosphere)
        fn = getattr(model.atmosphere, "density_kg_m3", model.atmosphere)
        self.dens_array = lambda h: np.asarray(fn(h), dtype=float) * np.ones_like(h)

    def rates(self, nu):
        """(r, r', omega, omega-dot, k, cos theta, sin theta) of the reference orbit at true anomaly nu."""
        xp = np if isinstance(nu, np.ndarray) else math
        r, rd, w, wd, k = reference_rates(self.p, self.e, self.n_p, self.sq, self.mu, xp.cos(nu), xp.sin(nu))
        th = self.argp + nu
        return r, rd, w, wd, k, xp.cos(th), xp.sin(th)

    def evaluate(self, x, y, z, vx, vy, vz, nu, held=None):
        """Accelerations, control force, compensation force, disturbance and beam force at one state (or arrays)."""
        dens = self.dens_array if isinstance(nu, np.ndarray) else self.dens_scalar
        r, rd, w, wd, k, cth, sth = self.rates(nu)
        ci, si, we, Re = self.ci, self.si, self.we, self.Re
        # shepherd: V_a^s (the air velocity at L = 0) and its drag
        vsx, vsy, vsz = air_velocity(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, r, rd, w, cth, sth, ci, si, we)
        rho_s = dens(r - Re)
        Dsx, Dsy, Dsz = drag_force(rho_s, self.bs, vsx, vsy, vsz)
        # debris: V_a^d and its drag
        vdx, vdy, vdz = air_velocity(x, y, z, vx, vy, vz, r, rd, w, cth, sth, ci, si, we)
        rx = r + x
        Ddx, Ddy, Ddz = drag_force(dens((rx * rx + y * y + z * z) ** 0.5 - Re), self.bd, vdx, vdy, vdz)
        md, ms = self.md, self.ms
        # compensation thruster and plates (feed-forward at the nominal position)
        if self.model.compensation:
            xn, yn, zn = self.Ln
            vnx, vny, vnz = air_velocity(xn, yn, zn, 0.0, 0.0, 0.0, r, rd, w, cth, sth, ci, si, we)
            rn = r + xn
            _, Dny, _ = drag_force(dens((rn * rn + yn * yn + zn * zn) ** 0.5 - Re), self.bd, vnx, vny, vnz)
            _, Dpy, _ = drag_force(rho_s, self.bac, vsx, vsy, vsz)
            Fcy = compensation_y_N(self.Fm[1], self.Fb[1], Dsy, Dpy, Dny, ms, md,
                                   self.model.compensation_max_thrust_N)
        else:
            Fcy = 0.0 * x
        # feedback control
        if held is not None:
            Fx, Fy, Fz = held
        else:
            Fx, Fy, Fz = self.feedback(x, y, z, vx, vy, vz, w, wd, k)
        if self.field is not None:
            Fbx, Fby, Fbz = self.field.force_N(x, y, z)
        else:
            Fbx, Fby, Fbz = self.Fb
        Fmx, Fmy, Fmz = self.Fm
        ax, ay, az = relative_acceleration(x, y, z, vx, vy, vz, w, wd, k,
                                           (Fbx + Ddx) / md - (Fmx + Dsx + Fx) / ms,
                                           (Fby + Ddy) / md - (Fmy + Dsy + Fcy + Fy) / ms,
                                           (Fbz + Ddz) / md - (Fmz + Dsz + Fz) / ms)
        dist = (Ddx / md - Dsx / ms, Ddy / md - Dsy / ms, Ddz / md - Dsz / ms)
        return (ax, ay, az, w), (Fx, Fy, Fz), Fcy, dist, (Fbx, Fby, Fbz)

    def feedback(self, x, y, z, vx, vy, vz, w, wd, k):
        """Saturated control force on the shepherd, N (F = -m^s u)."""
        ctl = self.controller
        xn, yn, zn = self.Ln
        ux = uy = uz = 0.0 * x
        if ctl.in_plane is not None:
            ux, uy = ctl.in_plane.acceleration_xy(x, y, vx, vy, x - xn, y - yn, w, wd, k)
        if ctl.out_of_plane is not None:
            uz = ctl.out_of_plane.acceleration_z(z - zn, vz, k)
        lx, ly, lz = ctl.max_force_N
        ms = self.ms
        return saturate(-ms * ux, lx), saturate(-ms * uy, ly), saturate(-ms * uz, lz)

    def rhs(self, held=None) -> Callable:
        ev = self.evaluate

        def f(t, s):
            x, y, z, vx, vy, vz, nu = s.tolist()
            (ax, ay, az, w), *_ = ev(x, y, z, vx, vy, vz, nu, held)
            return [vx, vy, vz, ax, ay, az, w]

        return f
