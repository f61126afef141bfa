"""Control laws for the shepherd-debris pair (seed 000, eq. (7), and in-plane laws).

Every law returns a *relative* control acceleration ``u`` (m/s^2) in the orbital frame, the quantity
seed 000 writes in eq. (5) (``z'' + k z = a_Dz + u_z``).  It is produced by a force on the shepherd,
F = -m^s u (the relative coordinates are the debris' position seen from the shepherd), which
:mod:`ionshepherd.orbit.simulate` saturates at the thrust limits.

The laws use plain arithmetic on their inputs, so they take floats (inside the integrator's
right-hand side) or numpy arrays (to evaluate a whole time series afterwards) alike.

Laws
----
:class:`BinomialOutOfPlane`
    Seed 000, eq. (7): u_z = -(Omega0^2 - k) z - 2 Omega0 z'.  The closed loop is
    z'' + 2 Omega0 z' + Omega0^2 z = a_Dz (both roots at -Omega0: the "binomial" distribution).
:class:`BinomialInPlane`
    The same idea in the plane: cancel the linearised gravity and Coriolis terms of eqs. (1)-(2) and
    add a critically damped PD on (x - x_n, y - y_n), so each axis obeys
    q'' + 2 W q' + W^2 (q - q_n) = residual disturbance.
:class:`LqrInPlane`
    A linear-quadratic regulator on the Hill-Clohessy-Wiltshire model of the reference orbit, with
    Bryson's rule weights (maximum position error, velocity error and acceleration).

The seed's compensation of the in-plane differential force is here too: :func:`compensation_force_N`
(F_c) and :func:`usage_coefficients` (how the compensation thruster and the compensator's plates
share it: k_ec, k_ac).  The simulator, the budget and the campaign all call these.

Without an in-plane position law (the seed's own simulations: only the main thruster's reaction is
compensated) the in-plane motion is neutrally stable at best: any radial offset x0 makes the debris
drift along track by -12 pi x0 per orbit (Hill-Clohessy-Wiltshire secular term), and any residual
along-track differential acceleration makes y grow quadratically.  ``tests/orbit/test_simulate.py``
checks the drift rate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from ..errors import InputError

__all__ = [
    "BinomialOutOfPlane",
    "BinomialInPlane",
    "LqrInPlane",
    "binomial_acceleration_z",
    "binomial_acceleration_xy",
    "lqr_acceleration_xy",
    "Omega0Choice",
    "choose_omega0",
    "forced_amplitude_m",
    "forced_phase_rad",
    "impulse_per_orbit_Ns",
    "compensation_force_N",
    "compensation_force",
    "UsageCoefficients",
    "usage_rule",
    "usage_coefficients",
    "plate_angle_rad",
]


def _positive(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
        raise InputError(name, f"got {value!r}", "a positive finite number")
    return float(value)


def binomial_acceleration_z(z_offset_m, vz_m_s, k_s2, omega0_rad_s):
    """Seed 000's binomial out-of-plane law, eq. (7): u_z = -(Omega0^2 - k)(z - z_n) - 2 Omega0 z', m/s^2.

    The closed loop z'' + 2 Omega0 z' + Omega0^2 z = a_Dz has both roots at -Omega0.  Floats or arrays.
    """
    return -(omega0_rad_s * omega0_rad_s - k_s2) * z_offset_m - 2.0 * omega0_rad_s * vz_m_s


@dataclass(frozen=True)
class BinomialOutOfPlane:
    """Seed 000's out-of-plane law, eq. (7): u_z = -(Omega0^2 - k)(z - z_n) - 2 Omega0 z'.

    Parameters
    ----------
    omega0_rad_s : float
        The control parameter Omega0, rad/s (> 0).  Seed 000 chooses it from a maximum forced
        amplitude and a damping time t_D = 10 / Omega0 (:func:`binomial_omega0_rad_s`).

    Notes
    -----
    k = mu / r^3 is taken at the current instant (on an eccentric orbit it varies).  The nominal
    out-of-plane position z_n is normally 0.
    """

    omega0_rad_s: float

    def __post_init__(self):
        _positive("omega0_rad_s", self.omega0_rad_s)

    @property
    def damping_time_s(self) -> float:
        """t_D = 10 / Omega0, s (seed 000, text before Table 2)."""
        return 10.0 / self.omega0_rad_s

    def acceleration_z(self, z_offset_m, vz_m_s, k_s2):
        """u_z, m/s^2, for the offset z - z_n (m), z' (m/s) and k (s^-2) (:func:`binomial_acceleration_z`)."""
        return binomial_acceleration_z(z_offset_m, vz_m_s, k_s2, self.omega0_rad_s)


@dataclass(frozen=True)
class BinomialInPlane:
    """Feedback-linearising, critically damped in-plane law (ours; the seed has none).

    u_x = -(2 w y' + w' y + (w^2 + 2k) x) - W^2 (x - x_n) - 2 W x'
    u_y = -(-2 w x' - w' x + (w^2 - k) y) - W^2 (y - y_n) - 2 W y'

    with w, w', k of the reference orbit (seed 000, eqs. (1)-(2) with the corrected -2kx).  On a
    circular orbit a nominal position on the y axis costs no steady force (w^2 = k there).

    Parameters
    ----------
    omega0_rad_s : float
        W, rad/s (> 0): the closed-loop natural frequency of each in-plane axis.
    """

    omega0_rad_s: float

    def __post_init__(self):
        _positive("omega0_rad_s", self.omega0_rad_s)

    def acceleration_xy(self, x, y, vx, vy, dx, dy, omega, omega_dot, k):
        """(u_x, u_y), m/s^2: (x, y) position (m), (vx, vy) rate (m/s), (dx, dy) offset from nominal."""
        return binomial_acceleration_xy(x, y, vx, vy, dx, dy, omega, omega_dot, k, self.omega0_rad_s)


def binomial_acceleration_xy(x, y, vx, vy, dx, dy, omega, omega_dot, k, omega0_rad_s):
    """The in-plane binomial law (:class:`BinomialInPlane`) as a kernel: (u_x, u_y), m/s^2 (floats or arrays).

    Cancels the linearised gravity and Coriolis terms of seed 000's eqs. (1)-(2) (with -2kx) and adds a
    critically damped PD on the offset (dx, dy) from the nominal position.
    """
    W = omega0_rad_s
    ux = -(2.0 * omega * vy + omega_dot * y + (omega * omega + 2.0 * k) * x) - W * W * dx - 2.0 * W * vx
    uy = -(-2.0 * omega * vx - omega_dot * x + (omega * omega - k) * y) - W * W * dy - 2.0 * W * vy
    return ux, uy


@dataclass(frozen=True)
class LqrInPlane:
    """Linear-quadratic regulator on the Hill-Clohessy-Wiltshire in-plane model (ours; the seed has none).

    State q = [x - x_n, y - y_n, x', y'], control u = [u_x, u_y] (relative acceleration), model
    x'' = 3 n^2 x + 2 n y' + u_x, y'' = -2 n x' + u_y (seed 000, eqs. (1)-(2) on a circular orbit, with
    the corrected -2kx).  Weights by Bryson's rule: Q = diag(1/p^2, 1/p^2, 1/v^2, 1/v^2),
    R = diag(1/a^2, 1/a^2).

    Parameters
    ----------
    mean_motion_rad_s : float
        n of the reference orbit, rad/s.
    max_position_error_m : float
        p, m (default 0.5, seed 000's admissible amplitude).
    max_velocity_error_m_s : float
        v, m/s (default 1e-3).
    max_acceleration_m_s2 : float
        a, m/s^2 (default 1e-5, about 5 mN on a 500 kg shepherd).
    """

    mean_motion_rad_s: float
    max_position_error_m: float = 0.5
    max_velocity_error_m_s: float = 1e-3
    max_acceleration_m_s2: float = 1e-5
    gain: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        for name in ("mean_motion_rad_s", "max_position_error_m", "max_velocity_error_m_s", "max_acceleration_m_s2"):
            _positive(name, getattr(self, name))
        from scipy.linalg import solve_continuous_are

        n = self.mean_motion_rad_s
        A = np.array([[0, 0, 1, 0], [0, 0, 0, 1], [3 * n * n, 0, 0, 2 * n], [0, 0, -2 * n, 0]], dtype=float)
        B = np.array([[0, 0], [0, 0], [1, 0], [0, 1]], dtype=float)
        p, v, a = self.max_position_error_m, self.max_velocity_error_m_s, self.max_acceleration_m_s2
        Q = np.diag([1 / p ** 2, 1 / p ** 2, 1 / v ** 2, 1 / v ** 2])
        R = np.diag([1 / a ** 2, 1 / a ** 2])
        P = solve_continuous_are(A, B, Q, R)
        object.__setattr__(self, "gain", np.linalg.solve(R, B.T @ P))

    def acceleration_xy(self, x, y, vx, vy, dx, dy, omega, omega_dot, k):
        """(u_x, u_y), m/s^2 = -K [dx, dy, vx, vy] (the orbit rates are not used: K is fixed)."""
        return lqr_acceleration_xy(dx, dy, vx, vy, self.gain)


def lqr_acceleration_xy(dx, dy, vx, vy, gain):
    """The LQR in-plane law (:class:`LqrInPlane`) as a kernel: (u_x, u_y) = -K [dx, dy, x', y'], m/s^2."""
    K = gain
    ux = -(K[0, 0] * dx + K[0, 1] * dy + K[0, 2] * vx + K[0, 3] * vy)
    uy = -(K[1, 0] * dx + K[1, 1] * dy + K[1, 2] * vx + K[1, 3] * vy)
    return ux, uy


def forced_amplitude_m(phi_m_s2, omega0_rad_s, omega_rad_s):
    """A = Phi / (Omega0^2 + Omega^2), the forced amplitude under eq. (7), m (seed 000, eq. (9)). Floats or arrays."""
    if isinstance(phi_m_s2, (int, float)) and isinstance(omega0_rad_s, (int, float)) and isinstance(omega_rad_s, (int, float)):
        return phi_m_s2 / (omega0_rad_s ** 2 + omega_rad_s ** 2)
    o0 = np.asarray(omega0_rad_s, dtype=float)
    o = np.asarray(omega_rad_s, dtype=float)
    return np.asarray(phi_m_s2, dtype=float) / (o0**2 + o**2)


def forced_phase_rad(omega0_rad_s, omega_rad_s):
    """Phase lag phi of the forced motion, tan(phi) = 2 Omega0 Omega / (Omega0^2 - Omega^2), rad.

    Seed 000, eq. (9); taken in [0, pi] (atan2), the lag of a damped oscillator, pi/2 at Omega0 = Omega.
    """
    o0 = np.asarray(omega0_rad_s, dtype=float)
    o = np.asarray(omega_rad_s, dtype=float)
    return np.arctan2(2 * o0 * o, o0**2 - o**2)


def impulse_per_orbit_Ns(shepherd_mass_kg, phi_m_s2, omega_rad_s):
    """I_P = m_s int_0^P |u_z| dt = 4 m_s Phi / Omega, N s (seed 000, eq. (12), with u_z = -Phi cos)."""
    return 4.0 * shepherd_mass_kg * np.asarray(phi_m_s2, dtype=float) / np.asarray(omega_rad_s, dtype=float)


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


def choose_omega0(phi_m_s2, omega_rad_s, max_amplitude_m: float, damping_time_periods: float) -> Omega0Choice:
    """Choose Omega0 so that A <= max_amplitude_m and t_D = 10/Omega0 <= damping_time_periods * P.

    Omega0 = max( sqrt(max(Phi/A_max - Omega^2, 0)), 10 / (f P) ) (seed 000, section "choice of the
    control parameter Omega0", figure 4 and Table 2).  The budget, the simulator's scenario reader and
    the campaign's gain schedule all take Omega0 from here.

    Parameters
    ----------
    phi_m_s2 : array_like
        Phi, m s^-2 (>= 0).
    omega_rad_s : array_like
        Omega, rad s^-1.
    max_amplitude_m : float
        A_max, m (> 0; seed 000: 0.5).
    damping_time_periods : float
        f in t_D <= f P (> 0; seed 000: 0.2 and 1.0).
    """
    _positive("max_amplitude_m", max_amplitude_m)
    _positive("damping_time_periods", damping_time_periods)
    phi = np.asarray(phi_m_s2, dtype=float)
    if not np.all(np.isfinite(phi)) or np.any(phi < 0):
        raise InputError("phi_m_s2", f"got {phi_m_s2!r}", "finite amplitudes >= 0 in m/s^2")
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


# --- the in-plane compensation (seed 000, "total impulse of the additional thruster") ----------------


def compensation_force_N(main_thrust_N, shepherd_mass_kg, debris_mass_kg, shepherd_drag_N=0.0, debris_drag_N=0.0,
                         *, beam_force_N=None):
    """F_c, the along-track force against the flight direction that keeps the pair's accelerations equal, N.

    F_c = T + (m_s/m_d)(F_b + D_d) - D_s: the shepherd's along-track deceleration equals the debris'
    one, (T - D_s - F_c)/m_s = -(F_b + D_d)/m_d, with T the main thruster's forward push on the
    shepherd, F_b the beam's braking force on the debris and D_s, D_d the bodies' along-track drags
    (all as magnitudes against the flight, floats or arrays).  With the whole thrust passed to the
    debris (``beam_force_N=None``: F_b = T) this is seed 000's F_c = T_ep (1 + m_s/m_d) - F_a,y^s +
    (m_s/m_d) F_a,y^d (the shepherd's drag without the compensator); with a beam that passes the share
    eta of T (F_b = eta T) and no drag it is Bombardelli & Pelaez (2011)'s compensation thrust
    T (1 + eta m_s/m_d) (100 mN, eta 0.7, m_s/m_d = 300/5000: 104.2 mN).
    """
    fb = main_thrust_N if beam_force_N is None else beam_force_N
    return compensation_force(main_thrust_N, fb, shepherd_mass_kg, debris_mass_kg, shepherd_drag_N, debris_drag_N)


def compensation_force(main_thrust_N, beam_force_N, shepherd_mass_kg, debris_mass_kg, shepherd_drag_N, debris_drag_N):
    """The kernel of :func:`compensation_force_N`, all arguments positional (floats or arrays; compiled as is):
    F_c = T + (m_s/m_d)(F_b + D_d) - D_s."""
    return main_thrust_N + (shepherd_mass_kg / debris_mass_kg) * (beam_force_N + debris_drag_N) - shepherd_drag_N


class UsageCoefficients(NamedTuple):
    """Named result of :func:`usage_coefficients`: thrust T (N), k_ec, k_ac (floats or arrays).

    A named tuple (not a dataclass): the integrators' right-hand sides make one per evaluation.
    """

    thrust_N: np.ndarray
    k_ec: np.ndarray
    k_ac: np.ndarray


def usage_coefficients(compensation_force_N_, compensator_force_N, max_thrust_N: float = 1.0) -> UsageCoefficients:
    """How the compensation thruster and the compensator share F_c (seed 000, k_c, k_ec and k_ac, text before fig. 2).

    k_c = (F_c - F_y^ac)/T_epc; k_ec = k_c if k_c > 0 else 0; k_ac = 1 if k_ec > 0 else F_c/F_y^ac.
    The thruster then gives T = k_ec T_epc = max(F_c - F_y^ac, 0) and the plates k_ac F_y^ac.  Where
    F_c < 0 (the shepherd's own drag exceeds what is needed) no plate angle helps: k_ac is clipped to
    [0, 1]; without plates (F_y^ac = 0) k_ac = 0.  Floats give floats (the integrators' right-hand
    sides), arrays give arrays; both follow the same rule.

    Parameters
    ----------
    compensation_force_N_ : float or array_like
        F_c, N (:func:`compensation_force_N`).
    compensator_force_N : float or array_like
        F_y^ac, transverse drag of the fully deployed compensator, N.
    max_thrust_N : float
        T_epc, N (> 0); only k_ec depends on it.
    """
    fc, fac = compensation_force_N_, compensator_force_N
    if isinstance(fc, float) and isinstance(fac, float):
        thrust, k_ac = usage_rule(fc, fac)
        return UsageCoefficients(thrust, thrust / max_thrust_N, k_ac)
    fc = np.asarray(fc, dtype=float)
    fac = np.broadcast_to(np.asarray(fac, dtype=float), fc.shape)
    thrust = np.maximum(fc - fac, 0.0)
    k_ec = thrust / max_thrust_N
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # k_ac is clipped to [0, 1] below
        ratio = np.where(fac > 0, fc / np.where(fac > 0, fac, 1.0), 0.0)
    k_ac = np.where(k_ec > 0, 1.0, np.clip(ratio, 0.0, 1.0))
    return UsageCoefficients(thrust, k_ec, k_ac)


def usage_rule(compensation_force_N_: float, compensator_force_N: float) -> tuple[float, float]:
    """The k_ac rule on floats (the kernel of :func:`usage_coefficients`): (thrust T, k_ac).

    T = F_c - F_y^ac where positive (k_ac = 1), else 0 and k_ac = F_c / F_y^ac clipped to [0, 1]
    (0 without plates).  Plain arithmetic, compiled as is by the optional numba path.
    """
    fc, fac = compensation_force_N_, compensator_force_N
    thrust = fc - fac if fc > fac else 0.0
    if thrust > 0:
        k_ac = 1.0
    elif fac > 0:
        k_ac = min(1.0, max(0.0, fc / fac))
    else:
        k_ac = 0.0
    return thrust, k_ac


def plate_angle_rad(k_ac) -> np.ndarray:
    """Angle alpha of the compensator plates to the flow that gives a usage coefficient k_ac, rad.

    Plate model (ours; seed 000 states only k_ac = 0 parallel, 1 normal to the flow): flat plates of
    constant C_D whose drag is proportional to their area projected normal to the flow, S_a sin(alpha),
    so k_ac = sin(alpha) and alpha = arcsin(k_ac).
    """
    k = np.asarray(k_ac, dtype=float)
    if np.any(~np.isfinite(k)) or np.any(k < 0) or np.any(k > 1):
        raise InputError("k_ac", "outside [0, 1]", "usage coefficients between 0 and 1")
    return np.arcsin(k)
