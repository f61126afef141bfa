"""Linearised relative motion of the debris with respect to the shepherd (seed 000, eqs. (1)-(4)).

Frame: seed 000's orbital frame Oxyz (:func:`ionshepherd.frames.orbital_frame`), origin at the
shepherd's centre of mass, x along its radius vector, z along its orbital angular momentum, y
completing the right-handed triad.  The state is the debris' position L = [x, y, z] (m) and velocity
L' = [x', y', z'] (m/s) in that rotating frame; the reference orbit's rates (omega, omega-dot, k)
come from :func:`ionshepherd.orbit.kepler.orbit_rates`.

The linearised equations, as accelerations (``a`` is the difference of specific forces
f^d/m^d - f^s/m^s)::

    x'' =  2 omega y' + omega_dot y + omega^2 x + 2 k x + a_x          (eq. 1, corrected)
    y'' = -2 omega x' - omega_dot x + omega^2 y -   k y + a_y          (eq. 2)
    z'' =                                       -   k z + a_z          (eq. 3)

Kernels
-------
Each equation has one kernel here, written with plain arithmetic on its scalar arguments, so the
same function serves a float right-hand side (the simulator, the inertial check, the campaign) and
numpy arrays (post-processing, the budget's profiles) alike:

:func:`relative_acceleration`      eqs. (1)-(3)
:func:`air_velocity`               V_a^d of a body at L relative to the shepherd (after eq. (4));
                                   V_a^s is the same at L = 0, L' = 0
:func:`air_velocity_inertial`      the same physics in an Earth-centred inertial frame, V - w_e K x R
:func:`drag_force`                 -(1/2) rho C_D S |V_a| V_a, each body's term of eq. (4)

The array functions below (:func:`linearised_acceleration_m_s2`, :func:`shepherd_air_velocity_m_s`,
:func:`debris_air_velocity_m_s`, :func:`drag_acceleration_m_s2`,
:func:`differential_drag_acceleration_m_s2`) are thin wrappers over them.  None does I/O.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..constants import EARTH_ROTATION_RATE_RAD_S
from ..errors import InputError
from .kepler import FrameState

__all__ = [
    "BallisticBody",
    "relative_acceleration",
    "air_velocity",
    "air_velocity_inertial",
    "drag_force",
    "linearised_acceleration_m_s2",
    "shepherd_air_velocity_m_s",
    "debris_air_velocity_m_s",
    "drag_acceleration_m_s2",
    "differential_drag_acceleration_m_s2",
]


@dataclass(frozen=True)
class BallisticBody:
    """Mass and aerodynamic properties of one body (the shepherd or the debris).

    Parameters
    ----------
    mass_kg : float
        Mass m, kg (> 0).
    area_m2 : float
        Cross-section S facing the flow (the "midsection" of seed 000), m^2 (>= 0).  For the shepherd
        with a deployed compensator this is S^s = S^sc + k_ac S^a.
    drag_coefficient : float
        C_D (>= 0); seed 000 uses 2.3 for both bodies.
    """

    mass_kg: float
    area_m2: float
    drag_coefficient: float = 2.3

    def __post_init__(self):
        for name, strict in (("mass_kg", True), ("area_m2", False), ("drag_coefficient", False)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)):
                raise InputError(name, f"got {type(v).__name__}", "a number")
            if not math.isfinite(v):
                raise InputError(name, f"got {v!r}", "a finite number")
            if strict and v <= 0:
                raise InputError(name, f"got {v!r}", "a positive number")
            if not strict and v < 0:
                raise InputError(name, f"got {v!r}", "zero or a positive number")

    @property
    def ballistic_coefficient_m2_kg(self) -> float:
        """C_D S / m, m^2/kg."""
        return self.drag_coefficient * self.area_m2 / self.mass_kg

    #: The same, under the budget's older name.
    ballistic_m2_kg = ballistic_coefficient_m2_kg

    @property
    def drag_area_m2(self) -> float:
        """(1/2) C_D S, m^2: the factor of rho |V| V in the drag force (:func:`drag_force`)."""
        return 0.5 * self.drag_coefficient * self.area_m2


# --- kernels -------------------------------------------------------------------------------------


def relative_acceleration(x, y, z, vx, vy, vz, omega, omega_dot, k, ax=0.0, ay=0.0, az=0.0):
    """(x'', y'', z'') of the linearised relative motion (seed 000, eqs. (1)-(3), with -2kx in eq. (1)).

    Parameters
    ----------
    x, y, z : float or ndarray
        L, m.
    vx, vy, vz : float or ndarray
        L' in the rotating frame, m/s (only x', y' enter).
    omega, omega_dot, k : float or ndarray
        Rates of the reference orbit, rad/s, rad/s^2, s^-2 (:func:`~ionshepherd.orbit.kepler.orbit_rates`).
    ax, ay, az : float or ndarray
        f^d/m^d - f^s/m^s, m/s^2 (the right-hand sides).

    Notes
    -----
    Seed 000's eq. (1) prints ``x'' - omega^2 x - 2 omega y' - omega' y - k x``.  Linearising the
    gravity difference -mu (R + L)/|R + L|^3 + mu R/|R|^3 gives k (2x, -y, -z), so the radial term is
    ``-2 k x`` (Lawden 1963; on a circular orbit this is the Hill-Clohessy-Wiltshire 3 n^2 x).  We
    use -2 k x.  The printed -k x makes the radial motion the wrong kind (no 3 n^2 x stiffness); it
    does not enter eq. (3), so none of the seed's out-of-plane results depends on it.
    """
    return (2.0 * omega * vy + omega_dot * y + (omega * omega + 2.0 * k) * x + ax,
            -2.0 * omega * vx - omega_dot * x + (omega * omega - k) * y + ay,
            -k * z + az)


def air_velocity(x, y, z, vx, vy, vz, radius_m, radial_rate_m_s, omega, cos_theta, sin_theta, cos_i, sin_i,
                 earth_rotation_rate_rad_s):
    """V_a of a body at L = [x, y, z] (rate L') relative to the co-rotating air, orbital frame (seed 000, after eq. (4)).

    V_a^d = [x' + r' - y (theta' - w_e cos i) - z w_e cos(theta) sin i,
             y' + (r + x)(theta' - w_e cos i) + z w_e sin(theta) sin i,
             z' + (r + x) w_e cos(theta) sin i - y w_e sin(theta) sin i]

    and at L = 0, L' = 0 the shepherd's V_a^s = [r', r (theta' - w_e cos i), r w_e cos(theta) sin i].
    This is exact (no linearisation): v - w_e K x R expressed in the frame that turns at theta' about
    z, with the Earth's axis K = [sin i sin(theta), sin i cos(theta), cos i].  The seed prints the
    y-component's z-term as ``- z w_e sin(theta) sin i``; the derivation (and the inertial-frame
    test) gives ``+`` (:func:`debris_air_velocity_m_s` with ``as_printed=True`` keeps the printed one).

    Arguments are floats or arrays (m, m/s, rad/s, and the cosines and sines of the argument of
    latitude theta and of the inclination i); returns the tuple (V_x, V_y, V_z), m/s.
    """
    we = earth_rotation_rate_rad_s
    wrel = omega - we * cos_i
    wc = we * cos_theta * sin_i
    ws = we * sin_theta * sin_i
    rx = radius_m + x
    return (vx + radial_rate_m_s - y * wrel - z * wc,
            vy + rx * wrel + z * ws,
            vz + rx * wc - y * ws)


def air_velocity_inertial(rx, ry, rz, vx, vy, vz, earth_rotation_rate_rad_s):
    """A body's velocity relative to the co-rotating air in an Earth-centred inertial frame, V - w_e K x R, m/s.

    K = [0, 0, 1], the Earth's axis: (V_x + w_e R_y, V_y - w_e R_x, V_z).  The inertial propagations
    (the linearisation check, the campaign) take the air velocity from here; in the orbital frame the
    same vector is :func:`air_velocity`.  Floats or arrays; ``earth_rotation_rate_rad_s = 0`` for air
    at rest in the inertial frame.
    """
    return vx + earth_rotation_rate_rad_s * ry, vy - earth_rotation_rate_rad_s * rx, vz


def drag_force(density_kg_m3, drag_area_m2, vx, vy, vz):
    """Aerodynamic drag -(1/2) rho C_D S |V_a| V_a as the tuple (F_x, F_y, F_z), N (seed 000, eq. (4), one body).

    ``drag_area_m2`` is (1/2) C_D S (:attr:`BallisticBody.drag_area_m2`); divide by the mass for the
    acceleration.  Floats or arrays.
    """
    q = density_kg_m3 * (vx * vx + vy * vy + vz * vz) ** 0.5  # rho |V_a|
    return -(drag_area_m2 * (q * vx)), -(drag_area_m2 * (q * vy)), -(drag_area_m2 * (q * vz))


# --- array wrappers ----------------------------------------------------------------------------


def linearised_acceleration_m_s2(position_m, velocity_m_s, frame: FrameState, specific_force_m_s2=0.0):
    """Relative acceleration L'' from the linearised equations (seed 000, eqs. (1)-(3); :func:`relative_acceleration`).

    Parameters
    ----------
    position_m, velocity_m_s : array_like, shape (..., 3)
        L (m) and L' in the rotating frame (m/s).
    frame : FrameState
        omega, omega-dot and k of the reference orbit (other fields unused).
    specific_force_m_s2 : array_like, shape (..., 3)
        f^d/m^d - f^s/m^s, m/s^2.

    Returns
    -------
    numpy.ndarray, shape (..., 3), m/s^2.
    """
    L = np.asarray(position_m, dtype=float)
    V = np.asarray(velocity_m_s, dtype=float)
    f = np.broadcast_to(np.asarray(specific_force_m_s2, dtype=float), np.broadcast_shapes(L.shape, V.shape))
    acc = relative_acceleration(L[..., 0], L[..., 1], L[..., 2], V[..., 0], V[..., 1], V[..., 2],
                                frame.omega_rad_s, frame.omega_dot_rad_s2, frame.k_s2, f[..., 0], f[..., 1], f[..., 2])
    return np.stack(np.broadcast_arrays(*acc), axis=-1)


def _frame_arrays(frame: FrameState, inclination_rad: float):
    r, rd, th, w = (np.asarray(v, dtype=float) for v in frame[:4])
    return r, rd, w, np.cos(th), np.sin(th), math.cos(inclination_rad), math.sin(inclination_rad)


def shepherd_air_velocity_m_s(frame: FrameState, inclination_rad: float,
                              earth_rotation_rate_rad_s: float = EARTH_ROTATION_RATE_RAD_S) -> np.ndarray:
    """V_a^s, the shepherd's velocity relative to the co-rotating air, orbital frame (seed 000, after eq. (4)).

    V_a^s = [r', r (theta' - w_e cos i), r w_e cos(theta) sin i] (:func:`air_velocity` at L = 0).

    Returns
    -------
    numpy.ndarray, shape (..., 3), m/s.  Drag acts along minus this vector.
    """
    r, rd, w, cth, sth, ci, si = _frame_arrays(frame, inclination_rad)
    v = air_velocity(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, r, rd, w, cth, sth, ci, si, earth_rotation_rate_rad_s)
    return np.stack(np.broadcast_arrays(*v), axis=-1)


def debris_air_velocity_m_s(position_m, velocity_m_s, frame: FrameState, inclination_rad: float,
                            earth_rotation_rate_rad_s: float = EARTH_ROTATION_RATE_RAD_S, *,
                            as_printed: bool = False) -> np.ndarray:
    """V_a^d, the debris' velocity relative to the co-rotating air, orbital frame (seed 000, after eq. (4)).

    See :func:`air_velocity`.  ``as_printed=True`` gives the seed's printed sign of the y-component's
    z-term (``- z w_e sin(theta) sin i``); the term is about 1e-4 m/s per metre of z and changes no
    result of the seed.

    Returns
    -------
    numpy.ndarray, shape (..., 3), m/s.
    """
    L = np.asarray(position_m, dtype=float)
    V = np.asarray(velocity_m_s, dtype=float)
    if L.shape[-1:] != (3,) or V.shape[-1:] != (3,):
        raise InputError("position_m/velocity_m_s", f"got shapes {L.shape} and {V.shape}",
                         "arrays whose last axis has length 3")
    r, rd, w, cth, sth, ci, si = _frame_arrays(frame, inclination_rad)
    vx, vy, vz = air_velocity(L[..., 0], L[..., 1], L[..., 2], V[..., 0], V[..., 1], V[..., 2], r, rd, w, cth, sth,
                              ci, si, earth_rotation_rate_rad_s)
    if as_printed:
        vy = vy - 2.0 * L[..., 2] * earth_rotation_rate_rad_s * sth * si
    return np.stack(np.broadcast_arrays(vx, vy, vz), axis=-1)


def drag_acceleration_m_s2(density_kg_m3, body: BallisticBody, air_velocity_m_s) -> np.ndarray:
    """Aerodynamic (drag) acceleration -(1/2) rho C_D (S/m) |V_a| V_a, m/s^2 (:func:`drag_force` over the mass).

    Parameters
    ----------
    density_kg_m3 : float or array_like, shape (...)
        rho at the body, kg/m^3.
    body : BallisticBody
    air_velocity_m_s : array_like, shape (..., 3)
        The body's velocity relative to the air, m/s.
    """
    V = np.asarray(air_velocity_m_s, dtype=float)
    F = drag_force(np.asarray(density_kg_m3, dtype=float), body.drag_area_m2, V[..., 0], V[..., 1], V[..., 2])
    return np.stack(np.broadcast_arrays(*F), axis=-1) / body.mass_kg


def differential_drag_acceleration_m_s2(position_m, velocity_m_s, frame: FrameState, shepherd: BallisticBody,
                                        debris: BallisticBody, density_kg_m3: Callable, earth_radius_m: float,
                                        inclination_rad: float,
                                        earth_rotation_rate_rad_s: float = EARTH_ROTATION_RATE_RAD_S
                                        ) -> np.ndarray:
    """a_D = F_D^d/m^d - F_D^s/m^s, the differential aerodynamic acceleration (seed 000, eq. (4)).

    a_D = -(1/2) C_D (rho_d |V_a^d| (S^d/m^d) V_a^d - rho_s |V_a^s| (S^s/m^s) V_a^s)

    with V_a^s, V_a^d from :func:`air_velocity` (the seed's full expressions, not the harmonic
    approximation of eq. (6)), and each density taken at its own body's altitude (rho_s at r - R_E,
    rho_d at |R + L| - R_E).

    Parameters
    ----------
    position_m, velocity_m_s : array_like, shape (..., 3)
        L and L', m and m/s.
    frame : FrameState
    shepherd, debris : BallisticBody
        Each with its own drag coefficient (the seed uses one C_D for both).
    density_kg_m3 : callable
        ``density_kg_m3(altitude_m) -> kg/m^3``, any atmosphere model.
    earth_radius_m : float
        Radius of the sphere altitudes are measured from (seed 000: 6371 km).
    inclination_rad, earth_rotation_rate_rad_s : float

    Notes
    -----
    Seed 000 prints eq. (4) as ``+ (1/2) rho C_D (...)``: drag acts against the air-relative velocity,
    so the sign is minus.  The sign flips the phase of the out-of-plane disturbance, not its amplitude
    Phi, so it changes none of the seed's amplitudes or impulses.
    """
    L = np.asarray(position_m, dtype=float)
    va_s = shepherd_air_velocity_m_s(frame, inclination_rad, earth_rotation_rate_rad_s)
    va_d = debris_air_velocity_m_s(L, velocity_m_s, frame, inclination_rad, earth_rotation_rate_rad_s)
    r = np.asarray(frame.radius_m, dtype=float)
    rho_s = np.asarray(density_kg_m3(r - earth_radius_m), dtype=float)
    rd = np.sqrt((r + L[..., 0]) ** 2 + L[..., 1] ** 2 + L[..., 2] ** 2)
    rho_d = np.asarray(density_kg_m3(rd - earth_radius_m), dtype=float)
    return drag_acceleration_m_s2(rho_d, debris, va_d) - drag_acceleration_m_s2(rho_s, shepherd, va_s)
