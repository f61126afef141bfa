"""Keplerian orbits: the reference orbit's rates, elements to position and velocity, vis-viva.

Seed 000 writes its relative equations in the orbital frame of the shepherd's Keplerian reference
orbit, with semi-major axis a, eccentricity e and true anomaly nu(t); the rates that enter them
(seed 000, text after eq. (3), with the correction noted at :func:`orbit_rates`) are::

    p = a (1 - e^2),   r = p / (1 + e cos nu),   k = mu / r^3
    omega     = sqrt(mu / p^3) (1 + e cos nu)^2          (= nu' = theta')
    omega_dot = -2 e sqrt(mu / p^3) sin(nu) (1 + e cos nu) omega

Everything here takes and returns SI floats or numpy arrays; nothing reads files or prints.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..constants import MU_EARTH_M3_S2
from ..errors import InputError

__all__ = ["FrameState", "ReferenceOrbit", "orbit_rates", "reference_rates", "elements_to_eci", "semi_major_axis_m",
           "edelbaum_delta_v_m_s"]


class FrameState(NamedTuple):
    """The shepherd's orbit quantities that the relative equations need at one instant.

    Attributes
    ----------
    radius_m : float or ndarray
        r, m.
    radial_rate_m_s : float or ndarray
        r', m/s.
    latitude_argument_rad : float or ndarray
        Argument of latitude theta = argument of perigee + nu, rad.
    omega_rad_s : float or ndarray
        Angular rate of the orbital frame, theta' = nu', rad/s.
    omega_dot_rad_s2 : float or ndarray
        Its rate of change, rad/s^2.
    k_s2 : float or ndarray
        mu / r^3, s^-2.
    """

    radius_m: float
    radial_rate_m_s: float
    latitude_argument_rad: float
    omega_rad_s: float
    omega_dot_rad_s2: float
    k_s2: float


def orbit_rates(semi_major_axis_m, eccentricity, true_anomaly_rad, mu_m3_s2: float = MU_EARTH_M3_S2,
                argument_of_perigee_rad: float = 0.0) -> FrameState:
    """r, r', theta, omega, omega-dot and k of a Keplerian orbit at true anomaly nu (seed 000, after eq. (3)).

    Floats in, floats out (``math``); arrays in, arrays out (``numpy``): the simulator's right-hand
    side calls this on floats, its post-processing on the sampled arrays.

    Parameters
    ----------
    semi_major_axis_m : float or array_like
        a, m.
    eccentricity : float or array_like
        e, 0 <= e < 1.
    true_anomaly_rad : float or array_like
        nu, rad.
    mu_m3_s2 : float
        Gravitational parameter, m^3/s^2.
    argument_of_perigee_rad : float
        Argument of perigee, rad; theta = argument_of_perigee + nu.

    Returns
    -------
    FrameState

    Notes
    -----
    Seed 000 prints omega = sqrt(mu/p^3)(1 + e cos nu).  The angular rate of the radius vector is
    nu' = h / r^2 = sqrt(mu/p^3)(1 + e cos nu)^2, and the printed omega-dot,
    -2 e sqrt(mu/p^3) sin(nu)(1 + e cos nu) omega, is the derivative of the squared form only; we use
    the squared form (the two agree on the seed's circular orbits).
    """
    a = semi_major_axis_m
    e = eccentricity
    nu = true_anomaly_rad
    if isinstance(nu, np.ndarray) or isinstance(a, np.ndarray) or isinstance(e, np.ndarray):
        c, s, sqrt = np.cos(nu), np.sin(nu), np.sqrt
    else:
        c, s, sqrt = math.cos(nu), math.sin(nu), math.sqrt
    p = a * (1.0 - e * e)
    r, rdot, omega, omega_dot, k = reference_rates(p, e, sqrt(mu_m3_s2 / p ** 3), sqrt(mu_m3_s2 / p), mu_m3_s2, c, s)
    return FrameState(r, rdot, argument_of_perigee_rad + nu, omega, omega_dot, k)


def reference_rates(p, e, n_p, v_p, mu_m3_s2, cos_nu, sin_nu):
    """The kernel of :func:`orbit_rates`: (r, r', omega, omega-dot, k) from the orbit's constants and nu.

    ``p`` the semi-latus rectum (m), ``n_p = sqrt(mu/p^3)`` (rad/s), ``v_p = sqrt(mu/p)`` (m/s), and
    the cosine and sine of the true anomaly; plain arithmetic (floats or arrays), so a right-hand side
    that holds the constants calls it without recomputing them (seed 000, text after eq. (3)).
    """
    q = 1.0 + e * cos_nu
    r = p / q
    omega = n_p * q * q
    omega_dot = -2.0 * e * n_p * sin_nu * q * omega
    rdot = v_p * e * sin_nu
    k = mu_m3_s2 / (r * r * r)
    return r, rdot, omega, omega_dot, k


def elements_to_eci(semi_major_axis_m: float, eccentricity: float, inclination_rad: float, raan_rad: float,
                    argument_of_perigee_rad: float, true_anomaly_rad: float,
                    mu_m3_s2: float = MU_EARTH_M3_S2) -> tuple[np.ndarray, np.ndarray]:
    """Position (m) and velocity (m/s) in an Earth-centred inertial frame from Keplerian elements.

    With u = argument of perigee + nu, N = [cos RAAN, sin RAAN, 0] (the node) and
    M = [-sin RAAN cos i, cos RAAN cos i, sin i]: r = p/(1 + e cos nu) (cos u N + sin u M),
    v = (mu/h) (-(sin u + e sin w) N + (cos u + e cos w) M), h = sqrt(mu p) (Vallado, 4th ed.,
    Algorithm 10 in the node/in-plane basis).
    """
    a, e, inc, raan, argp, nu = (semi_major_axis_m, eccentricity, inclination_rad, raan_rad,
                                 argument_of_perigee_rad, true_anomaly_rad)
    p = a * (1 - e * e)
    r = p / (1 + e * math.cos(nu))
    u = argp + nu
    cO, sO, ci, si = math.cos(raan), math.sin(raan), math.cos(inc), math.sin(inc)
    N = np.array([cO, sO, 0.0])
    M = np.array([-sO * ci, cO * ci, si])
    h = math.sqrt(mu_m3_s2 * p)
    pos = r * (math.cos(u) * N + math.sin(u) * M)
    vel = (mu_m3_s2 / h) * (-(math.sin(u) + e * math.sin(argp)) * N + (math.cos(u) + e * math.cos(argp)) * M)
    return pos, vel


def semi_major_axis_m(position_m, velocity_m_s, mu_m3_s2: float = MU_EARTH_M3_S2) -> float:
    """Osculating semi-major axis from the vis-viva equation, a = 1 / (2/r - v^2/mu), m."""
    r = float(np.linalg.norm(position_m))
    v2 = float(np.dot(velocity_m_s, velocity_m_s))
    return 1.0 / (2.0 / r - v2 / mu_m3_s2)


def edelbaum_delta_v_m_s(r1_m, r2_m, mu_m3_s2):
    """Delta-v of a slow tangential spiral between circular orbits, |sqrt(mu/r2) - sqrt(mu/r1)| (Edelbaum 1961, no plane change)."""
    return abs(math.sqrt(mu_m3_s2 / r2_m) - math.sqrt(mu_m3_s2 / r1_m))


@dataclass(frozen=True)
class ReferenceOrbit:
    """The shepherd's Keplerian reference orbit.

    Parameters
    ----------
    semi_major_axis_m : float
        a, m (> 0).
    eccentricity : float
        e, 0 <= e < 1 (default 0, the seed's circular orbits).
    inclination_rad : float
        i, rad (default pi/2, the seed's case).
    argument_of_perigee_rad : float
        Argument of perigee, rad (default 0).
    mu_m3_s2 : float
        Gravitational parameter, m^3/s^2.
    """

    semi_major_axis_m: float
    eccentricity: float = 0.0
    inclination_rad: float = math.pi / 2
    argument_of_perigee_rad: float = 0.0
    mu_m3_s2: float = MU_EARTH_M3_S2

    def __post_init__(self):
        if not (math.isfinite(self.semi_major_axis_m) and self.semi_major_axis_m > 0):
            raise InputError("semi_major_axis_m", f"got {self.semi_major_axis_m!r}", "a positive radius in m")
        if not (math.isfinite(self.eccentricity) and 0 <= self.eccentricity < 1):
            raise InputError("eccentricity", f"got {self.eccentricity!r}", "0 <= e < 1")
        if not math.isfinite(self.inclination_rad):
            raise InputError("inclination_rad", f"got {self.inclination_rad!r}", "a finite angle in rad")

    @classmethod
    def circular(cls, altitude_m: float, earth_radius_m: float, inclination_rad: float = math.pi / 2,
                 mu_m3_s2: float = MU_EARTH_M3_S2) -> "ReferenceOrbit":
        """A circular orbit at ``altitude_m`` above a sphere of radius ``earth_radius_m`` (m)."""
        if not (math.isfinite(altitude_m) and altitude_m > 0):
            raise InputError("altitude_m", f"got {altitude_m!r}", "a positive altitude in m")
        return cls(earth_radius_m + altitude_m, 0.0, inclination_rad, 0.0, mu_m3_s2)

    @property
    def mean_motion_rad_s(self) -> float:
        """n = sqrt(mu / a^3), rad/s (the seed's Omega on a circular orbit)."""
        return math.sqrt(self.mu_m3_s2 / self.semi_major_axis_m ** 3)

    @property
    def period_s(self) -> float:
        """P = 2 pi / n, s."""
        return 2.0 * math.pi / self.mean_motion_rad_s

    def frame_state(self, true_anomaly_rad) -> FrameState:
        """:func:`orbit_rates` of this orbit at ``true_anomaly_rad``."""
        return orbit_rates(self.semi_major_axis_m, self.eccentricity, true_anomaly_rad, self.mu_m3_s2,
                           self.argument_of_perigee_rad)

    def inertial_state(self, true_anomaly_rad: float) -> tuple[np.ndarray, np.ndarray]:
        """Position (m) and velocity (m/s) in an Earth-centred inertial frame, node on the X axis
        (:func:`elements_to_eci` with RAAN = 0)."""
        return elements_to_eci(self.semi_major_axis_m, self.eccentricity, self.inclination_rad, 0.0,
                               self.argument_of_perigee_rad, true_anomaly_rad, self.mu_m3_s2)
