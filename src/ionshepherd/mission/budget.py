"""Compensator and impulse budgets of the ion beam shepherd (seed 000, the analytic part).

Seed 000 (Fokov, Khoroshylov, Svorobin, *Space Sci. Technol.* 27(2), 2021) estimates, for a shepherd
that lowers a debris object at a constant rate v_h = dh/dt from h_max to h_min:

* in the orbit plane, the compensation force F_c(h) that keeps the pair's transverse accelerations
  equal, how much of it an aerodynamic compensator (plates of area S_a) can give instead of the
  compensation thruster (coefficients k_ec and k_ac), and the thruster's impulse W and propellant G
  with and without the compensator (section "total impulse of the additional thruster", Table 1,
  figures 2 and 3);
* out of the plane, the harmonic differential-drag disturbance Phi cos(Omega t) that the rotating
  atmosphere causes, the forced amplitude and phase under the binomial control law (eqs. (5)-(11)),
  the impulse per orbit I_P = 4 m_s Phi / Omega (eq. (12)), the choice of the control parameter
  Omega0 (figure 4, Table 2), and the total I_Sigma over the descent with and without the compensator
  (figures 7, 8, the 4.35 kN s and Table 3).

Everything here is SI (m, kg, s, N, rad) and vectorised over altitude.  Orbits are circular: the
orbit radius is r = R_E + h, the orbital rate Omega = sqrt(mu / r^3).

Two models of the air's velocity (``air_velocity``):

``"seed"``
    The seed's working approximation, valid at i = 90 deg: the air speed is the circular speed
    sqrt(mu/r), the transverse drag is (1/2) rho C_D S mu/r, and Phi = (1/2) rho C_D sqrt(mu/r)
    |S_d/m_d - S_s/m_s| r w_e sin i (text before figure 7).
``"exact"``
    The rotating atmosphere in full, at any inclination: V_a = [0, r(Omega - w_e cos i),
    r w_e sin i cos(theta)] (seed 000, V_a^s); the transverse force is the orbit average of the
    transverse drag component, and Phi is the first Fourier harmonic (at the orbital frequency) of
    the out-of-plane differential drag acceleration.  At i = 90 deg it differs from "seed" by ~0.1%.

Two ways to integrate over altitude (``integration``):

``"exact"``
    :func:`scipy.integrate.quad`, split at the atmosphere's layer boundaries and at the thruster's
    switch-off altitude (where the integrands have kinks).
``"node-sum"``
    The sum of the integrand at nodes h_min, h_min + dh, ..., h_max (both ends included), times dh.
    With dh = 1 km this reproduces the rounding of the seed's Table 1; it exceeds the exact integral by
    about half a node at each end (0.3-0.4% for 300 km).

The compensator's plate model (``plate_angle_rad``): the plates are flat, their drag coefficient is
the same C_D at any angle and the drag is proportional to the area they project on a plane normal to
the flow, S_a sin(alpha); so k_ac = sin(alpha) and the out-of-plane area is S_s = S_sc + k_ac S_a
(seed 000, text before I_Sigma).  Lift of inclined plates is neglected, as in the seed.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Callable, Literal, Sequence

import numpy as np
from scipy import integrate, optimize

from ..constants import (
    EARTH_EQUATORIAL_RADIUS_M,
    EARTH_ROTATION_RATE_RAD_S,
    G0_M_S2,
    MU_EARTH_M3_S2,
    SEED000_EARTH_RADIUS_M,
)
from ..errors import InputError
from ..orbit.atmosphere import Atmosphere, ExponentialAtmosphere

__all__ = [
    "BudgetConstants",
    "Body",
    "BudgetCase",
    "Omega0Choice",
    "BudgetProfile",
    "InPlaneBudget",
    "OutOfPlaneBudget",
    "BudgetResult",
    "AIR_VELOCITY_MODELS",
    "INTEGRATION_METHODS",
    "orbital_rate_rad_s",
    "transverse_drag_N",
    "compensation_force_N",
    "UsageCoefficients",
    "usage_coefficients",
    "plate_angle_rad",
    "phi_m_s2",
    "forced_amplitude_m",
    "forced_phase_rad",
    "impulse_per_orbit_Ns",
    "choose_omega0",
    "propellant_kg",
    "integrate_altitude",
    "compute_profile",
    "compute_budget",
]

AIR_VELOCITY_MODELS = ("seed", "exact")
INTEGRATION_METHODS = ("exact", "node-sum")
AirVelocity = Literal["seed", "exact"]
Integration = Literal["exact", "node-sum"]

#: Nodes of the periodic trapezoid rule over the argument of latitude (spectrally accurate; the
#: integrands are smooth and 2 pi-periodic, 64 nodes reach machine precision).
_THETA_NODES = 64


def _finite(name: str, value, *, positive=False, nonnegative=False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise InputError(name, f"got {type(value).__name__}", "a number")
    value = float(value)
    if not math.isfinite(value):
        raise InputError(name, f"got {value!r}", "a finite number")
    if positive and value <= 0:
        raise InputError(name, f"got {value!r}", "a positive number")
    if nonnegative and value < 0:
        raise InputError(name, f"got {value!r}", "zero or a positive number")
    return value


# --- inputs ----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class BudgetConstants:
    """Physical constants of a budget.  The defaults are the library's; :meth:`seed000` is the seed's.

    Parameters
    ----------
    earth_radius_m : float
        R_E in r = R_E + h, m (default WGS 84 equatorial 6378.137 km; seed 000: mean 6371 km).
    mu_m3_s2 : float
        Earth's gravitational parameter, m^3 s^-2.
    earth_rotation_rate_rad_s : float
        w_e, rad s^-1.
    g0_m_s2 : float
        Standard gravity turning a specific impulse (s) into an exhaust speed, m s^-2.
    """

    earth_radius_m: float = EARTH_EQUATORIAL_RADIUS_M
    mu_m3_s2: float = MU_EARTH_M3_S2
    earth_rotation_rate_rad_s: float = EARTH_ROTATION_RATE_RAD_S
    g0_m_s2: float = G0_M_S2

    def __post_init__(self):
        for name in ("earth_radius_m", "mu_m3_s2", "g0_m_s2"):
            _finite(f"constants.{name}", getattr(self, name), positive=True)
        _finite("constants.earth_rotation_rate_rad_s", self.earth_rotation_rate_rad_s, nonnegative=True)

    @classmethod
    def seed000(cls) -> "BudgetConstants":
        """The constants that reproduce seed 000: R_E = 6371 km, the rest as the library's."""
        return cls(earth_radius_m=SEED000_EARTH_RADIUS_M)


@dataclass(frozen=True)
class Body:
    """Mass and drag of one body (the shepherd without its compensator, or the debris).

    Parameters
    ----------
    mass_kg : float
        Mass, kg (> 0).
    area_m2 : float
        Cross-section normal to the flow (the midship area S), m^2 (>= 0).
    drag_coefficient : float
        C_D (>= 0; seed 000 uses 2.3 for both bodies).
    """

    mass_kg: float
    area_m2: float
    drag_coefficient: float = 2.3

    def __post_init__(self):
        _finite("mass_kg", self.mass_kg, positive=True)
        _finite("area_m2", self.area_m2, nonnegative=True)
        _finite("drag_coefficient", self.drag_coefficient, nonnegative=True)

    @property
    def ballistic_m2_kg(self) -> float:
        """C_D S / m, m^2 kg^-1."""
        return self.drag_coefficient * self.area_m2 / self.mass_kg


@dataclass(frozen=True)
class BudgetCase:
    """Everything a compensator budget needs (seed 000's "input data", text before Table 1).

    Parameters
    ----------
    shepherd, debris : Body
        The shepherd without its compensator (m_s, S_sc, C_D) and the debris (m_d, S_d, C_D).
    main_thrust_N : float
        T_ep, thrust of the main (beam) thruster, N; the beam passes T_ep to the debris.
    compensator_area_m2 : float
        S_a, total area of the compensator's plates, m^2 (0: no compensator).  The plates take the
        shepherd's drag coefficient.
    start_altitude_m, end_altitude_m : float
        h_max and h_min, m (start above end).
    descent_rate_m_s : float
        |v_h|, the constant rate of descent, m s^-1 (> 0; seed 000: 3 km/day).
    inclination_rad : float
        i, rad (seed 000: pi/2).
    compensation_isp_s : float
        Specific impulse of the compensation thruster, s (seed 000: 3400 s).
    control_isp_s : float
        Specific impulse of the out-of-plane control thruster, s (seed 000: 220 s hydrazine, 3400 s xenon).
    max_amplitude_m : float
        Largest forced out-of-plane amplitude allowed, m (seed 000: 0.5 m).
    damping_time_periods : float
        Largest damping time t_D = 10/Omega0 allowed, in orbital periods (seed 000: 0.2, also 1.0).
    compensation_max_thrust_N : float or None
        T_epc, the compensation thruster's maximum thrust, N; None: the largest F_c over the descent,
        as the seed suggests.  Only k_ec depends on it.
    atmosphere : Atmosphere
        Density model (default Vallado's exponential table).
    constants : BudgetConstants
        Default: the library's; ``BudgetConstants.seed000()`` for the seed's.
    air_velocity : {"seed", "exact"}
        Model of the air's velocity (see the module docstring).
    integration : {"exact", "node-sum"}
        How the altitude integrals are done (see the module docstring).
    altitude_step_m : float
        Node spacing of "node-sum" and of the profile, m (seed 000: 1 km).
    """

    shepherd: Body
    debris: Body
    main_thrust_N: float
    compensator_area_m2: float
    start_altitude_m: float
    end_altitude_m: float
    descent_rate_m_s: float
    inclination_rad: float = math.pi / 2
    compensation_isp_s: float = 3400.0
    control_isp_s: float = 220.0
    max_amplitude_m: float = 0.5
    damping_time_periods: float = 0.2
    compensation_max_thrust_N: float | None = None
    atmosphere: Atmosphere = field(default_factory=ExponentialAtmosphere)
    constants: BudgetConstants = field(default_factory=BudgetConstants)
    air_velocity: AirVelocity = "exact"
    integration: Integration = "exact"
    altitude_step_m: float = 1000.0

    def __post_init__(self):
        _finite("main_thrust_N", self.main_thrust_N, nonnegative=True)
        _finite("compensator_area_m2", self.compensator_area_m2, nonnegative=True)
        h0 = _finite("start_altitude_m", self.start_altitude_m, nonnegative=True)
        h1 = _finite("end_altitude_m", self.end_altitude_m, nonnegative=True)
        if not h0 > h1:
            raise InputError("start_altitude_m", f"{h0:g} m is not above end_altitude_m = {h1:g} m",
                             "a descent: start above end")
        _finite("descent_rate_m_s", self.descent_rate_m_s, positive=True)
        _finite("inclination_rad", self.inclination_rad)
        if not 0 <= self.inclination_rad <= math.pi:
            raise InputError("inclination_rad", f"got {self.inclination_rad!r}", "an inclination in [0, pi]")
        for name in ("compensation_isp_s", "control_isp_s", "max_amplitude_m", "damping_time_periods",
                     "altitude_step_m"):
            _finite(name, getattr(self, name), positive=True)
        if self.compensation_max_thrust_N is not None:
            _finite("compensation_max_thrust_N", self.compensation_max_thrust_N, positive=True)
        if self.air_velocity not in AIR_VELOCITY_MODELS:
            raise InputError("air_velocity", f"got {self.air_velocity!r}", " or ".join(map(repr, AIR_VELOCITY_MODELS)))
        if self.integration not in INTEGRATION_METHODS:
            raise InputError("integration", f"got {self.integration!r}", " or ".join(map(repr, INTEGRATION_METHODS)))
        if not hasattr(self.atmosphere, "density_kg_m3"):
            raise InputError("atmosphere", f"got {type(self.atmosphere).__name__}",
                             "an object with density_kg_m3(altitude_m)")

    def altitude_grid_m(self) -> np.ndarray:
        """The nodes end, end + step, ..., start (both ends included; the last step may be shorter)."""
        span = self.start_altitude_m - self.end_altitude_m
        n = int(math.floor(span / self.altitude_step_m + 1e-9))
        nodes = self.end_altitude_m + self.altitude_step_m * np.arange(n + 1)
        if self.start_altitude_m - nodes[-1] > 1e-6 * self.altitude_step_m:
            nodes = np.append(nodes, self.start_altitude_m)
        return nodes


# --- kernels ---------------------------------------------------------------------------------------


def orbital_rate_rad_s(radius_m, mu_m3_s2: float = MU_EARTH_M3_S2) -> np.ndarray:
    """Circular orbital rate Omega = sqrt(mu / r^3), rad s^-1 (seed 000: k = Omega^2 = mu/r^3)."""
    r = np.asarray(radius_m, dtype=float)
    return np.sqrt(mu_m3_s2 / r**3)


def _air_components(radius_m, inclination_rad, constants: BudgetConstants):
    """V_y = r (Omega - w_e cos i) and c = r w_e sin i, the amplitude of V_z = c cos(theta) (m/s)."""
    r = np.asarray(radius_m, dtype=float)
    om = orbital_rate_rad_s(r, constants.mu_m3_s2)
    we = constants.earth_rotation_rate_rad_s
    return r * (om - we * math.cos(inclination_rad)), r * we * abs(math.sin(inclination_rad))


def _theta_mean(fun) -> np.ndarray:
    """Mean over theta in [0, 2 pi) of fun(cos theta), periodic trapezoid rule."""
    c = np.cos(2 * np.pi * np.arange(_THETA_NODES) / _THETA_NODES)
    return np.mean(fun(c), axis=-1)


def transverse_drag_N(density_kg_m3, area_m2, drag_coefficient, radius_m, inclination_rad=math.pi / 2,
                      *, constants: BudgetConstants = BudgetConstants(), air_velocity: AirVelocity = "seed"):
    """Transverse (along-track) component of a body's drag, averaged over an orbit, N.

    "seed": F = (1/2) rho C_D S mu/r (seed 000 takes |V| = sqrt(mu/r), text before Table 1 and before
    figure 7).  "exact": F = (1/2) rho C_D S <|V_a| V_y>, the mean over the argument of latitude with
    V_a = [0, V_y, c cos(theta)], V_y = r (Omega - w_e cos i), c = r w_e sin i (V_a^s after eq. (4)).

    Parameters
    ----------
    density_kg_m3, area_m2, drag_coefficient, radius_m : array_like
        rho (kg m^-3), S (m^2), C_D, r (m); broadcast together.
    inclination_rad : float
        i, rad.
    constants : BudgetConstants
    air_velocity : {"seed", "exact"}

    Returns
    -------
    numpy.ndarray
        The force's magnitude (it points against the motion), N.
    """
    rho = np.asarray(density_kg_m3, dtype=float)
    k = 0.5 * rho * np.asarray(drag_coefficient, dtype=float) * np.asarray(area_m2, dtype=float)
    r = np.asarray(radius_m, dtype=float)
    if air_velocity == "seed":
        return k * constants.mu_m3_s2 / r
    vy, c = _air_components(r, inclination_rad, constants)
    vy_, c_ = np.asarray(vy)[..., None], np.asarray(c)[..., None]
    mean_speed = _theta_mean(lambda ct: np.sqrt(vy_**2 + (c_ * ct) ** 2))
    return k * vy * mean_speed


def compensation_force_N(main_thrust_N, shepherd_mass_kg, debris_mass_kg, shepherd_drag_N, debris_drag_N):
    """Compensation force F_c = T_ep (1 + m_s/m_d) - F_a,y^s + (m_s/m_d) F_a,y^d, N.

    Seed 000, F_c after the list of assumptions: the force that makes the shepherd's transverse
    acceleration equal to the debris' when the beam passes T_ep to the debris, the main thruster's
    reaction T_ep pushes the shepherd, and both bodies feel their drag (shepherd without compensator).

    Parameters
    ----------
    main_thrust_N : float
        T_ep, N.
    shepherd_mass_kg, debris_mass_kg : float
        m_s, m_d, kg.
    shepherd_drag_N, debris_drag_N : array_like
        Transverse drag magnitudes F_a,y^s (shepherd without compensator) and F_a,y^d, N.
    """
    ratio = shepherd_mass_kg / debris_mass_kg
    return main_thrust_N * (1 + ratio) - np.asarray(shepherd_drag_N, dtype=float) + ratio * np.asarray(debris_drag_N, dtype=float)


@dataclass(frozen=True)
class UsageCoefficients:
    """Named result of :func:`usage_coefficients` (arrays): thrust T (N), k_ec, k_ac."""

    thrust_N: np.ndarray
    k_ec: np.ndarray
    k_ac: np.ndarray


def usage_coefficients(compensation_force_N_, compensator_force_N, max_thrust_N: float) -> UsageCoefficients:
    """Thruster and compensator usage, seed 000, k_c, k_ec and k_ac (text before figure 2).

    k_c = (F_c - F_y^ac)/T_epc; k_ec = k_c if k_c > 0 else 0; k_ac = 1 if k_ec > 0 else F_c/F_y^ac.
    The thruster then gives T = k_ec T_epc = max(F_c - F_y^ac, 0).  Where F_c < 0 (the shepherd's own
    drag exceeds what is needed) no plate angle helps: k_ac is clipped to [0, 1].

    Parameters
    ----------
    compensation_force_N_ : array_like
        F_c, N.
    compensator_force_N : array_like
        F_y^ac, transverse drag of the fully deployed compensator, N.
    max_thrust_N : float
        T_epc, N (> 0).

    Returns
    -------
    UsageCoefficients
        Named arrays ``thrust_N``, ``k_ec``, ``k_ac``.
    """
    fc = np.asarray(compensation_force_N_, dtype=float)
    fac = np.broadcast_to(np.asarray(compensator_force_N, dtype=float), fc.shape)
    thrust = np.maximum(fc - fac, 0.0)
    k_ec = thrust / max_thrust_N
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(fac > 0, fc / np.where(fac > 0, fac, 1.0), 0.0)
    k_ac = np.where(k_ec > 0, 1.0, np.clip(ratio, 0.0, 1.0))
    return UsageCoefficients(thrust, k_ec, k_ac)


def plate_angle_rad(k_ac) -> np.ndarray:
    """Angle alpha of the compensator plates to the flow that gives a usage coefficient k_ac, rad.

    Plate model (ours; seed 000 states only k_ac = 0 parallel, 1 normal to the flow): flat plates of
    constant C_D whose drag is proportional to their area projected normal to the flow, S_a sin(alpha),
    so k_ac = sin(alpha) and alpha = arcsin(k_ac).

    Parameters
    ----------
    k_ac : array_like
        In [0, 1].
    """
    k = np.asarray(k_ac, dtype=float)
    if np.any(~np.isfinite(k)) or np.any(k < 0) or np.any(k > 1):
        raise InputError("k_ac", "outside [0, 1]", "usage coefficients between 0 and 1")
    return np.arcsin(k)


def phi_m_s2(density_kg_m3, radius_m, shepherd_ballistic_m2_kg, debris_ballistic_m2_kg,
             inclination_rad=math.pi / 2, *, constants: BudgetConstants = BudgetConstants(),
             air_velocity: AirVelocity = "seed") -> np.ndarray:
    """Amplitude Phi of the harmonic out-of-plane disturbance a_Dz = Phi cos(Omega t), m s^-2.

    "seed" (seed 000, text before figure 7, its i = 90 deg form):
        Phi = (1/2) rho C_D sqrt(mu/r) |S_d/m_d - S_s/m_s| r w_e sin i.
    "exact" (any inclination): the first Fourier harmonic of eq. (4)'s z-component with V_a^d = V_a^s,
        Phi = (1/2) rho |B_d - B_s| c (1/pi) int_0^2pi sqrt(V_y^2 + c^2 cos^2 theta) cos^2 theta dtheta,
        V_y = r (Omega - w_e cos i), c = r w_e sin i, B = C_D S / m.

    Parameters
    ----------
    density_kg_m3, radius_m : array_like
        rho (kg m^-3) and r (m).
    shepherd_ballistic_m2_kg, debris_ballistic_m2_kg : array_like
        B = C_D S / m of the shepherd (with whatever compensator area it shows) and the debris, m^2/kg.
    inclination_rad : float
        i, rad.

    Returns
    -------
    numpy.ndarray
        Phi >= 0 (the sign of the disturbance only sets its phase), m s^-2.  0 when the ballistic
        coefficients are equal or i = 0.
    """
    rho = np.asarray(density_kg_m3, dtype=float)
    r = np.asarray(radius_m, dtype=float)
    dB = np.abs(np.asarray(debris_ballistic_m2_kg, dtype=float) - np.asarray(shepherd_ballistic_m2_kg, dtype=float))
    c = r * constants.earth_rotation_rate_rad_s * abs(math.sin(inclination_rad))
    if air_velocity == "seed":
        return 0.5 * rho * dB * np.sqrt(constants.mu_m3_s2 / r) * c
    vy, c = _air_components(r, inclination_rad, constants)
    vy_, c_ = np.asarray(vy)[..., None], np.asarray(c)[..., None]
    g = 2.0 * _theta_mean(lambda ct: np.sqrt(vy_**2 + (c_ * ct) ** 2) * ct**2)
    return 0.5 * rho * dB * c * g


def forced_amplitude_m(phi_m_s2_, omega0_rad_s, omega_rad_s):
    """A = Phi / (Omega0^2 + Omega^2), m (seed 000, eq. (9))."""
    o0 = np.asarray(omega0_rad_s, dtype=float)
    o = np.asarray(omega_rad_s, dtype=float)
    return np.asarray(phi_m_s2_, dtype=float) / (o0**2 + o**2)


def forced_phase_rad(omega0_rad_s, omega_rad_s):
    """Phase lag phi of the forced motion, tan(phi) = 2 Omega0 Omega / (Omega0^2 - Omega^2), rad.

    Seed 000, eq. (9); taken in [0, pi] (atan2), the lag of a damped oscillator, pi/2 at Omega0 = Omega.
    """
    o0 = np.asarray(omega0_rad_s, dtype=float)
    o = np.asarray(omega_rad_s, dtype=float)
    return np.arctan2(2 * o0 * o, o0**2 - o**2)


def impulse_per_orbit_Ns(shepherd_mass_kg, phi_m_s2_, omega_rad_s):
    """I_P = m_s int_0^P |u_z| dt = 4 m_s Phi / Omega, N s (seed 000, eq. (12), with u_z = -Phi cos)."""
    return 4.0 * shepherd_mass_kg * np.asarray(phi_m_s2_, dtype=float) / np.asarray(omega_rad_s, dtype=float)


@dataclass(frozen=True)
class Omega0Choice:
    """The control parameter Omega0 chosen from an amplitude and a damping-time limit (seed 000, fig. 4).

    Attributes
    ----------
    omega0_amplitude_rad_s : array
        Smallest Omega0 with A <= max_amplitude: sqrt(Phi/A_max - Omega^2), 0 if any Omega0 will do.
    omega0_damping_rad_s : array
        Smallest Omega0 with t_D = 10/Omega0 <= f P: 10 Omega / (2 pi f).
    omega0_rad_s : array
        The larger of the two (Table 2, third column).
    ratio : array
        Omega0 / Omega (Table 2, fourth column).
    amplitude_m : array
        A at the chosen Omega0 (eq. (9)).
    phase_rad : array
        Phase lag at the chosen Omega0 (eq. (9)).
    damping_time_s, damping_time_periods : array
        t_D = 10/Omega0, in s and in orbital periods (Table 2, last column).
    limited_by_damping : array of bool
        True where the damping-time limit sets Omega0.
    """

    omega0_amplitude_rad_s: np.ndarray
    omega0_damping_rad_s: np.ndarray
    omega0_rad_s: np.ndarray
    ratio: np.ndarray
    amplitude_m: np.ndarray
    phase_rad: np.ndarray
    damping_time_s: np.ndarray
    damping_time_periods: np.ndarray
    limited_by_damping: np.ndarray


def choose_omega0(phi_m_s2_, omega_rad_s, max_amplitude_m: float, damping_time_periods: float) -> Omega0Choice:
    """Choose Omega0 so that A <= max_amplitude_m and t_D = 10/Omega0 <= damping_time_periods * P.

    Seed 000, section "choice of the control parameter Omega0", figure 4 and Table 2.

    Parameters
    ----------
    phi_m_s2_ : array_like
        Phi, m s^-2.
    omega_rad_s : array_like
        Omega, rad s^-1.
    max_amplitude_m : float
        A_max, m (> 0; seed 000: 0.5).
    damping_time_periods : float
        f in t_D <= f P (> 0; seed 000: 0.2 and 1.0).
    """
    _finite("max_amplitude_m", max_amplitude_m, positive=True)
    _finite("damping_time_periods", damping_time_periods, positive=True)
    phi = np.asarray(phi_m_s2_, dtype=float)
    om = np.asarray(omega_rad_s, dtype=float)
    o_a = np.sqrt(np.maximum(phi / max_amplitude_m - om**2, 0.0))
    period = 2 * np.pi / om
    o_d = 10.0 / (damping_time_periods * period)
    o0 = np.maximum(o_a, o_d)
    t_d = 10.0 / o0
    return Omega0Choice(
        omega0_amplitude_rad_s=o_a,
        omega0_damping_rad_s=o_d,
        omega0_rad_s=o0,
        ratio=o0 / om,
        amplitude_m=forced_amplitude_m(phi, o0, om),
        phase_rad=forced_phase_rad(o0, om),
        damping_time_s=t_d,
        damping_time_periods=t_d / period,
        limited_by_damping=o_d >= o_a,
    )


def propellant_kg(impulse_Ns, isp_s: float, g0_m_s2: float = G0_M_S2):
    """Propellant mass G = W / (Isp g0), kg (seed 000, Table 1; the 2 kg / 0.13 kg after figure 8)."""
    _finite("isp_s", isp_s, positive=True)
    return np.asarray(impulse_Ns, dtype=float) / (isp_s * g0_m_s2)


def integrate_altitude(fun: Callable[[np.ndarray], np.ndarray], low_m: float, high_m: float, *,
                       method: Integration = "exact", step_m: float = 1000.0,
                       breakpoints_m: Sequence[float] = ()) -> float:
    """Integral of fun(h) dh from low_m to high_m (m times the integrand's unit).

    Parameters
    ----------
    fun : callable
        Vectorised integrand of altitude (m).
    low_m, high_m : float
        Limits, m (low < high).
    method : {"exact", "node-sum"}
        "exact": adaptive quadrature split at ``breakpoints_m``; "node-sum": step_m times the sum of
        fun at low, low + step, ..., high (the seed's 1 km node sum, both ends included).
    step_m : float
        Node spacing of "node-sum", m.
    breakpoints_m : sequence of float
        Altitudes where fun has kinks (layer boundaries, the thruster's switch-off), m.
    """
    if method == "node-sum":
        n = int(math.floor((high_m - low_m) / step_m + 1e-9))
        nodes = low_m + step_m * np.arange(n + 1)
        return float(np.sum(fun(nodes)) * step_m)
    if method != "exact":
        raise InputError("integration", f"got {method!r}", "'exact' or 'node-sum'")
    cuts = sorted({low_m, high_m, *(b for b in breakpoints_m if low_m < b < high_m)})
    total = 0.0
    for a, b in zip(cuts[:-1], cuts[1:]):
        with warnings.catch_warnings():
            # NRLMSIS returns float32 densities: quad then reports round-off at 1e-7, far below
            # anything a budget needs; the warning says nothing about the result's use.
            warnings.simplefilter("ignore", integrate.IntegrationWarning)
            val, _ = integrate.quad(lambda h: float(fun(np.asarray(h))), a, b, epsabs=0.0, epsrel=1e-10, limit=200)
        total += val
    return total


# --- the whole budget ----------------------------------------------------------------------------


@dataclass(frozen=True)
class BudgetProfile:
    """Every quantity of the budget along an altitude grid (arrays of the grid's length).

    Attributes
    ----------
    altitude_m, radius_m, density_kg_m3 : array
    compensation_force_N : array
        F_c (figure 2).
    compensator_force_N : array
        F_y^ac, the fully deployed compensator's transverse drag.
    thrust_without_N, thrust_with_N : array
        Compensation thrust without the compensator (max(F_c, 0)) and with it (max(F_c - F_y^ac, 0)).
    k_ec, k_ac : array
        Usage coefficients (figure 3).
    plate_angle_rad : array
        arcsin(k_ac) (plate model of :func:`plate_angle_rad`).
    shepherd_area_m2 : array
        S_s = S_sc + k_ac S_a, the out-of-plane area with the compensator (Table 3: k_ac S_a).
    omega_rad_s : array
        Orbital rate Omega.
    phi_with_m_s2, phi_without_m_s2 : array
        Phi with and without the compensator.
    choice_with, choice_without : Omega0Choice
        Omega0, amplitude, phase, t_D with and without the compensator.
    impulse_per_orbit_with_Ns, impulse_per_orbit_without_Ns : array
        I_P (figure 7, curves 1 and 2).
    """

    altitude_m: np.ndarray
    radius_m: np.ndarray
    density_kg_m3: np.ndarray
    compensation_force_N: np.ndarray
    compensator_force_N: np.ndarray
    thrust_without_N: np.ndarray
    thrust_with_N: np.ndarray
    k_ec: np.ndarray
    k_ac: np.ndarray
    plate_angle_rad: np.ndarray
    shepherd_area_m2: np.ndarray
    omega_rad_s: np.ndarray
    phi_with_m_s2: np.ndarray
    phi_without_m_s2: np.ndarray
    choice_with: Omega0Choice
    choice_without: Omega0Choice
    impulse_per_orbit_with_Ns: np.ndarray
    impulse_per_orbit_without_Ns: np.ndarray


@dataclass(frozen=True)
class InPlaneBudget:
    """Compensation thruster's impulse and propellant over the descent (seed 000, Table 1).

    Attributes
    ----------
    impulse_without_Ns, impulse_with_Ns, impulse_saved_Ns : float
        W without and with the compensator, and their difference.
    propellant_without_kg, propellant_with_kg, propellant_saved_kg : float
        G = W / (Isp g0).
    thruster_off_altitude_m : float or None
        Highest altitude below which the compensator alone suffices (F_c = F_y^ac); None if it never does
        within the descent.
    max_compensation_thrust_N : float
        T_epc used for k_ec.
    """

    impulse_without_Ns: float
    impulse_with_Ns: float
    impulse_saved_Ns: float
    propellant_without_kg: float
    propellant_with_kg: float
    propellant_saved_kg: float
    thruster_off_altitude_m: float | None
    max_compensation_thrust_N: float


@dataclass(frozen=True)
class OutOfPlaneBudget:
    """Out-of-plane control impulse over the descent, I_Sigma (seed 000, figure 8 and the 4.35 kN s).

    Attributes
    ----------
    impulse_without_Ns, impulse_with_Ns, impulse_extra_Ns : float
        I_Sigma without the compensator (S_s = S_sc), with it (S_s = S_sc + k_ac S_a), and the difference.
    propellant_without_kg, propellant_with_kg, propellant_extra_kg : float
        For ``control_isp_s``.
    control_isp_s : float
    """

    impulse_without_Ns: float
    impulse_with_Ns: float
    impulse_extra_Ns: float
    propellant_without_kg: float
    propellant_with_kg: float
    propellant_extra_kg: float
    control_isp_s: float


@dataclass(frozen=True)
class BudgetResult:
    """The result of :func:`compute_budget`."""

    case: BudgetCase
    in_plane: InPlaneBudget
    out_of_plane: OutOfPlaneBudget
    profile: BudgetProfile

    def __repr__(self) -> str:
        ip, op = self.in_plane, self.out_of_plane
        return (f"BudgetResult(W without {ip.impulse_without_Ns / 1e3:.4g} kN s, with {ip.impulse_with_Ns / 1e3:.4g} kN s, "
                f"saved {ip.impulse_saved_Ns / 1e3:.4g} kN s; out-of-plane extra {op.impulse_extra_Ns / 1e3:.4g} kN s; "
                f"{len(self.profile.altitude_m)} altitudes)")

    def as_dict(self) -> dict:
        """Plain-JSON summary: what ``ionshepherd budget FILE --json`` prints (schema in ``docs/scenario.md``)."""

        ip, op, p, case = self.in_plane, self.out_of_plane, self.profile, self.case
        ch = p.choice_with
        profile = []
        for j in range(len(p.altitude_m)):
            profile.append({
                "altitude_km": float(p.altitude_m[j] / 1e3),
                "density_kg_m3": float(p.density_kg_m3[j]),
                "compensation_force_N": float(p.compensation_force_N[j]),
                "compensator_force_N": float(p.compensator_force_N[j]),
                "k_ec": float(p.k_ec[j]),
                "k_ac": float(p.k_ac[j]),
                "plate_angle_deg": float(math.degrees(p.plate_angle_rad[j])),
                "shepherd_area_m2": float(p.shepherd_area_m2[j]),
                "phi_m_s2": float(p.phi_with_m_s2[j]),
                "phi_without_compensator_m_s2": float(p.phi_without_m_s2[j]),
                "omega_rad_s": float(p.omega_rad_s[j]),
                "omega0_rad_s": float(ch.omega0_rad_s[j]),
                "amplitude_m": float(ch.amplitude_m[j]),
                "impulse_per_orbit_Ns": float(p.impulse_per_orbit_with_Ns[j]),
                "impulse_per_orbit_without_compensator_Ns": float(p.impulse_per_orbit_without_Ns[j]),
            })
        return {
            "impulse_Ns": {"without_compensator": ip.impulse_without_Ns, "with_compensator": ip.impulse_with_Ns,
                           "saved": ip.impulse_saved_Ns},
            "propellant_kg": {"without_compensator": ip.propellant_without_kg, "with_compensator": ip.propellant_with_kg,
                              "saved": ip.propellant_saved_kg},
            "thruster_off_altitude_km": None if ip.thruster_off_altitude_m is None else ip.thruster_off_altitude_m / 1e3,
            "max_compensation_thrust_N": ip.max_compensation_thrust_N,
            "out_of_plane": {
                "impulse_Ns": {"without_compensator": op.impulse_without_Ns, "with_compensator": op.impulse_with_Ns,
                               "extra": op.impulse_extra_Ns},
                "propellant_kg": {"without_compensator": op.propellant_without_kg,
                                  "with_compensator": op.propellant_with_kg, "extra": op.propellant_extra_kg},
                "control_isp_s": op.control_isp_s,
            },
            "settings": {
                "integration": case.integration, "air_velocity": case.air_velocity,
                "altitude_step_km": case.altitude_step_m / 1e3,
                "earth_radius_km": case.constants.earth_radius_m / 1e3, "mu_m3_s2": case.constants.mu_m3_s2,
                "earth_rotation_rate_rad_s": case.constants.earth_rotation_rate_rad_s,
                "g0_m_s2": case.constants.g0_m_s2, "atmosphere": type(case.atmosphere).__name__,
            },
            "profile": profile,
        }


class _Model:
    """The budget's integrands as functions of altitude, for one case."""

    def __init__(self, case: BudgetCase, max_thrust_N: float | None = None):
        self.case = case
        self.c = case.constants
        self.max_thrust_N = max_thrust_N

    def radius(self, h):
        return self.c.earth_radius_m + np.asarray(h, dtype=float)

    def forces(self, h):
        cs = self.case
        h = np.asarray(h, dtype=float)
        r = self.radius(h)
        rho = np.asarray(cs.atmosphere.density_kg_m3(h), dtype=float)
        kw = dict(constants=self.c, air_velocity=cs.air_velocity)
        i = cs.inclination_rad
        f_s = transverse_drag_N(rho, cs.shepherd.area_m2, cs.shepherd.drag_coefficient, r, i, **kw)
        f_d = transverse_drag_N(rho, cs.debris.area_m2, cs.debris.drag_coefficient, r, i, **kw)
        f_ac = transverse_drag_N(rho, cs.compensator_area_m2, cs.shepherd.drag_coefficient, r, i, **kw)
        fc = compensation_force_N(cs.main_thrust_N, cs.shepherd.mass_kg, cs.debris.mass_kg, f_s, f_d)
        return r, rho, fc, f_ac

    def thrust_without(self, h):
        return np.maximum(self.forces(h)[2], 0.0)

    def thrust_with(self, h):
        _, _, fc, fac = self.forces(h)
        return np.maximum(fc - fac, 0.0)

    def k_ac(self, h):
        _, _, fc, fac = self.forces(h)
        return usage_coefficients(fc, fac, 1.0).k_ac

    def phi(self, h, with_compensator: bool):
        cs = self.case
        r, rho, fc, fac = self.forces(h)
        area = cs.shepherd.area_m2 + (usage_coefficients(fc, fac, 1.0).k_ac * cs.compensator_area_m2
                                      if with_compensator else 0.0)
        b_s = cs.shepherd.drag_coefficient * area / cs.shepherd.mass_kg
        return phi_m_s2(rho, r, b_s, cs.debris.ballistic_m2_kg, cs.inclination_rad,
                        constants=self.c, air_velocity=cs.air_velocity)

    def thruster_off_altitude(self) -> float | None:
        """Where the compensation thruster switches off on the way down (F_c = F_y^ac), m.

        The start altitude if it is off from the start, None if it stays on to the end.  Found on the
        case's grid from the top down, then refined by Brent's method between the two nodes.
        """
        grid = self.case.altitude_grid_m()
        _, _, fc, fac = self.forces(grid)
        on = (fc - fac) > 0
        if not on[-1]:
            return float(grid[-1])
        off = np.nonzero(~on)[0]
        if off.size == 0:
            return None
        j = int(off[-1])  # highest node where it is off; node j + 1 above it is on

        def gap(h):
            _, _, a, b = self.forces(np.asarray(h))
            return float(a - b)

        if gap(grid[j]) == 0.0:
            return float(grid[j])
        return float(optimize.brentq(gap, grid[j], grid[j + 1], xtol=1e-6, rtol=1e-14))

    def breakpoints(self, extra=()):
        pts = list(getattr(self.case.atmosphere, "layer_boundaries_m", ()))
        return [float(p) for p in (*pts, *extra) if p is not None]


def compute_profile(case: BudgetCase, altitudes_m=None, *, max_compensation_thrust_N: float | None = None) -> BudgetProfile:
    """Every budget quantity at the given altitudes (default: the case's grid), seed 000 figs 2-4, 7.

    Parameters
    ----------
    case : BudgetCase
    altitudes_m : array_like, optional
        Altitudes, m (default :meth:`BudgetCase.altitude_grid_m`).
    max_compensation_thrust_N : float, optional
        T_epc for k_ec (default: ``case.compensation_max_thrust_N``, else the largest F_c on the
        case's grid).
    """
    m = _Model(case)
    h = case.altitude_grid_m() if altitudes_m is None else np.atleast_1d(np.asarray(altitudes_m, dtype=float))
    r, rho, fc, fac = m.forces(h)
    t_max = max_compensation_thrust_N or case.compensation_max_thrust_N
    if t_max is None:
        t_max = float(np.max(m.forces(case.altitude_grid_m())[2]))
    if not t_max > 0:
        raise InputError("compensation_max_thrust_N", "the compensation force is never positive on the descent",
                         "check the masses, areas and main thrust: no compensation thruster is needed")
    use = usage_coefficients(fc, fac, t_max)
    if case.compensation_max_thrust_N is not None:
        grid = case.altitude_grid_m()
        _, _, fc_g, fac_g = m.forces(grid)
        need = np.maximum(fc_g - fac_g, 0.0)
        j = int(np.argmax(need))
        if need[j] > t_max * (1 + 1e-12):
            raise InputError("compensation_max_thrust_N",
                             f"{t_max:g} N is below the thrust needed at {grid[j] / 1e3:g} km ({need[j]:.6g} N)",
                             "a larger maximum thrust, a larger compensator, or leave it unset (largest F_c)")
    area = case.shepherd.area_m2 + use.k_ac * case.compensator_area_m2
    om = orbital_rate_rad_s(r, case.constants.mu_m3_s2)
    phi_w = m.phi(h, True)
    phi_wo = m.phi(h, False)
    return BudgetProfile(
        altitude_m=h, radius_m=r, density_kg_m3=rho, compensation_force_N=fc, compensator_force_N=fac,
        thrust_without_N=np.maximum(fc, 0.0), thrust_with_N=use.thrust_N, k_ec=use.k_ec, k_ac=use.k_ac,
        plate_angle_rad=plate_angle_rad(use.k_ac), shepherd_area_m2=area, omega_rad_s=om,
        phi_with_m_s2=phi_w, phi_without_m_s2=phi_wo,
        choice_with=choose_omega0(phi_w, om, case.max_amplitude_m, case.damping_time_periods),
        choice_without=choose_omega0(phi_wo, om, case.max_amplitude_m, case.damping_time_periods),
        impulse_per_orbit_with_Ns=impulse_per_orbit_Ns(case.shepherd.mass_kg, phi_w, om),
        impulse_per_orbit_without_Ns=impulse_per_orbit_Ns(case.shepherd.mass_kg, phi_wo, om),
    )


def compute_budget(case: BudgetCase) -> BudgetResult:
    """The in-plane (Table 1) and out-of-plane (I_Sigma) budgets of a descent, and the profile.

    W = (1/|v_h|) int T(h) dh (seed 000, W = A / v_h) with T = max(F_c, 0) without the compensator and
    max(F_c - F_y^ac, 0) with it; G = W/(Isp g0).  I_Sigma = 4 m_s/(2 pi |v_h|) int Phi(h) dh (seed 000,
    the equation for I_Sigma after eq. (12)), with S_s = S_sc (without) or S_sc + k_ac S_a (with).
    """
    m = _Model(case)
    h_off = m.thruster_off_altitude()
    lo, hi = case.end_altitude_m, case.start_altitude_m
    kw = dict(method=case.integration, step_m=case.altitude_step_m, breakpoints_m=m.breakpoints([h_off]))
    vh = case.descent_rate_m_s
    w_wo = integrate_altitude(m.thrust_without, lo, hi, **kw) / vh
    w_w = integrate_altitude(m.thrust_with, lo, hi, **kw) / vh
    g0 = case.constants.g0_m_s2
    profile = compute_profile(case)
    t_max = case.compensation_max_thrust_N
    if t_max is None:
        t_max = float(np.max(profile.compensation_force_N))
    in_plane = InPlaneBudget(
        impulse_without_Ns=w_wo, impulse_with_Ns=w_w, impulse_saved_Ns=w_wo - w_w,
        propellant_without_kg=float(propellant_kg(w_wo, case.compensation_isp_s, g0)),
        propellant_with_kg=float(propellant_kg(w_w, case.compensation_isp_s, g0)),
        propellant_saved_kg=float(propellant_kg(w_wo - w_w, case.compensation_isp_s, g0)),
        thruster_off_altitude_m=h_off, max_compensation_thrust_N=t_max,
    )
    scale = 4 * case.shepherd.mass_kg / (2 * math.pi * vh)
    i_wo = scale * integrate_altitude(lambda h: m.phi(h, False), lo, hi, **kw)
    i_w = scale * integrate_altitude(lambda h: m.phi(h, True), lo, hi, **kw)
    isp = case.control_isp_s
    out = OutOfPlaneBudget(
        impulse_without_Ns=i_wo, impulse_with_Ns=i_w, impulse_extra_Ns=i_w - i_wo,
        propellant_without_kg=float(propellant_kg(i_wo, isp, g0)),
        propellant_with_kg=float(propellant_kg(i_w, isp, g0)),
        propellant_extra_kg=float(propellant_kg(i_w - i_wo, isp, g0)), control_isp_s=isp,
    )
    return BudgetResult(case=case, in_plane=in_plane, out_of_plane=out, profile=profile)
