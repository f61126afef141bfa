"""The whole de-orbit campaign in one closed-loop simulation: orbit decay, thrusters, compensator, attitude.

A shepherd of mass m_s flies beside a debris object of mass m_d at a nominal relative position L_n in
the orbital frame (seed 000's frame Oxyz: x radial, y transverse, z along the orbital angular
momentum; default L_n = [0, -20, 0] m, the debris behind), and aims its ion beam of thrust T at the
debris.  The beam brakes the debris (force F_b, a share eta of T along the beam: the momentum-transfer
efficiency), the reaction -T pushes the shepherd forward, and drag acts on both.  The shepherd keeps
formation with

* a compensation thruster along -y and an aerodynamic compensator (plates of area S_a) following seed
  000's budget logic (:mod:`ionshepherd.mission.budget`): the along-track force the shepherd needs is

      F_c = T + (m_s/m_d) (eta T + D_d) - D_s,

  (seed 000's F_c = T_ep (1 + m_s/m_d) - F_s + (m_s/m_d) F_d with the beam's share eta; Bombardelli &
  Pelaez 2011's compensation thrust T (1 + eta m_s/m_d) without drag), the compensator gives up to its
  full drag F_ac (k_ac = 1, the thruster gives max(F_c - F_ac, 0) = k_ec T_epc), and once the thruster
  is off the plates turn to give exactly F_c (k_ac = F_c/F_ac, plate angle arcsin k_ac);
* control thrusters for everything else: the radial and out-of-plane differential forces (the rotating
  atmosphere's Phi cos(Omega t), seed 000 eq. (5)) and any along-track remainder (a limited or
  eclipsed compensation thruster, a shepherd whose own drag exceeds what is needed).

Two fidelities share one :class:`CampaignCase`:

``"averaged"`` (:func:`averaged_rates`)
    The debris' orbit (a, e cos w, e sin w, i, RAAN) under the orbit-averaged Gauss variational
    equations (Vallado, 4th ed., eqs. 9-24; Battin 1999, section 10.5) in the radial/transverse/normal
    form, the average taken over the mean anomaly by the periodic trapezoid rule on the eccentric
    anomaly (spectrally accurate, near-circular and eccentric alike).  At each node: the beam force
    (the attitude-averaged G of :mod:`.campaign_geometry`, or a constant efficiency), drag on both
    bodies relative to the rotating atmosphere, the shadow (thrusters off), and the shepherd's
    thrusters as above.  The formation is assumed perfectly kept, so the shepherd's thrusters supply
    exactly m_s times the debris' perturbing acceleration minus the shepherd's own forces.
``"resolved"`` (:func:`resolved_segment`)
    The shepherd's orbit (two-body + drag + its thrusters, Cartesian ECI), the debris' position
    relative to it (exact gravity difference, no linearisation), the debris' attitude (quaternion and
    Euler's equations under the beam torque tau = F x B and the gravity-gradient torque
    3 mu/r^5 (r_b x I r_b)), with the beam force from the actual attitude (a table look-up of the
    contour method), the seed's binomial out-of-plane law (eq. 7, Omega0 rescheduled each segment
    from the current altitude as the budget chooses it), an in-plane law, thrust limits, the beam aimed
    at the debris (pointing limit optional), and minimum/maximum distance events.

What the averaged model neglects (quantified in ``docs/campaign.md`` on the examples): the relative
motion (the formation is perfect, so the controls' transient and damping costs are absent), the
attitude dynamics (the spin axis is inertially fixed and the spin steady; beam and gravity-gradient
torques do not change it), the correlation between the shadow and the attitude/orbit phase, and the
short-periodic terms of the orbit.  The resolved model is two-body (no J2) in both fidelities.

The campaign advances in segments (default one day); each segment is one independent integration
from the state at its start, so a campaign interrupted between segments and resumed from a
:class:`CampaignState` continues bit for bit.  Nothing here reads or writes files.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field, replace
from typing import Any, Callable

import numpy as np
from scipy.integrate import solve_ivp

from ..errors import InputError
from ..orbit.control import BinomialInPlane, LqrInPlane
from ..orbit.atmosphere import density_function
from . import budget as _budget
from .campaign_geometry import (
    ForceTable,
    ForceTableSpec,
    basis_from_direction,
    in_cylindrical_shadow,
    matrix_from_quat,
    quat_from_matrix,
    sun_direction_eci,
)

__all__ = [
    "MODES",
    "IN_PLANE_CONTROLLERS",
    "CampaignCase",
    "CampaignState",
    "CampaignResult",
    "WindowComparison",
    "compensation_force_N",
    "mean_beam_force_per_thrust",
    "averaged_rates",
    "initial_state",
    "run_campaign",
    "run_windows",
    "edelbaum_delta_v_m_s",
]

MODES = ("averaged", "resolved")
IN_PLANE_CONTROLLERS = ("binomial", "lqr", "none")

#: Accumulated quantities, the last entries of every state vector (both fidelities).
ACCUMULATORS = ("main_Ns", "compensation_Ns", "control_x_Ns", "control_y_Ns", "control_z_Ns", "unmet_Ns",
                "dv_beam_m_s", "dv_drag_m_s", "k_ac_s", "shadow_s", "beam_on_s", "efficiency_s")
_NA = len(ACCUMULATORS)
_ORBIT = ("a_m", "ex", "ey", "inc_rad", "raan_rad")


def _pos(name, v, *, zero=False, inf=False):
    v = float(v)
    if math.isnan(v) or (math.isinf(v) and not inf) or (v < 0 if zero else v <= 0):
        raise InputError(name, f"got {v!r}", "a positive number" if not zero else "a number >= 0")
    return v


@dataclass(frozen=True, eq=False)
class CampaignCase:
    """Everything a campaign needs.

    Parameters
    ----------
    budget : BudgetCase
        Bodies, main thrust T (``main_thrust_N``), compensator area, start and end altitudes,
        inclination, specific impulses, out-of-plane control limits (amplitude, damping time), the
        compensation thruster's limit (``compensation_max_thrust_N``; None: unlimited), atmosphere and
        constants (seed 000's tables, :mod:`ionshepherd.mission.budget`).  Its descent rate is not used.
    beam_efficiency : float
        Share of T that reaches the debris along the beam when no ``force_table`` is given (0 < eta <= 1).
    force_table : ForceTable, ForceTableSpec or None
        Body-frame beam force per unit thrust against the beam direction (attitude-dependent force).
    inertia_kg_m2 : ndarray (3, 3) or None
        Debris inertia about its centre of mass, body axes, kg m^2 (needed by the resolved attitude).
    initial_attitude : ndarray (3, 3)
        Body-to-thruster rotation at t = 0 (seed 001's T of the Krylov angles); the thruster frame has
        z along the beam (L_n direction) and x as close to radial as possible.
    initial_rate_rad_s : ndarray (3,)
        Debris angular velocity (inertial, body components) at t = 0, rad/s.
    attitude : {"free", "held"}
        "free": the debris rotates freely (resolved: integrated under the beam and gravity-gradient
        torques, needs ``inertia_kg_m2``; averaged: steady spin about the initial rate, averaged over
        the spin phase and the orbit).  "held": its attitude is fixed in the orbital frame
        (``initial_attitude`` relative to the beam) in both fidelities.
    main_isp_s : float
        Specific impulse of the beam thruster, s (for its propellant).
    eccentricity, argument_of_perigee_rad, raan_rad : float
        Initial orbit (the start altitude is a - R_E; the campaign ends when a - R_E reaches the end).
    drag, rotating_atmosphere : bool
        Drag on both bodies; air co-rotating with the Earth (else at rest in the inertial frame).
    eclipses : bool
        Ion thrusters (beam and compensation) off in the Earth's cylindrical shadow.
    start_jd : float
        Julian date of t = 0 (for the Sun), days.
    nominal_position_m : ndarray (3,)
        L_n, the debris' nominal position relative to the shepherd, orbital frame, m.
    in_plane_control : {"binomial", "lqr", "none"}
        Resolved model's in-plane law (:mod:`ionshepherd.orbit.control`).
    out_of_plane_control : bool
        Seed 000's binomial law (7) on z (resolved model).
    control_max_thrust_N : float
        Per-axis limit of the control thrusters, N (inf: none).
    min_distance_m, max_distance_m : float
        Resolved model stops when |L| leaves [min, max], m (0 and inf: never).
    max_pointing_rad : float or None
        Largest angle between the beam (aimed at the debris) and L_n; beyond it the beam is off.
    segment_s, max_duration_s : float
        Segment length and the longest campaign, s.
    averaged_step_s : float
        Largest step of the averaged model's fourth-order Runge-Kutta integration, s (default 1 day).
    rtol : float
        Integrator tolerance of the resolved model (DOP853); the averaged model uses 1e-10.
    sample_s : float
        Resolved model's sampling interval for relative-position statistics, s.
    orbit_nodes, attitude_nodes : int
        Quadrature nodes over the orbit, and over the orbit and spin phase for the attitude average.
    """

    budget: _budget.BudgetCase
    beam_efficiency: float = 1.0
    force_table: ForceTable | ForceTableSpec | None = None
    inertia_kg_m2: np.ndarray | None = None
    initial_attitude: np.ndarray = field(default_factory=lambda: np.eye(3))
    initial_rate_rad_s: np.ndarray = field(default_factory=lambda: np.zeros(3))
    attitude: str = "free"
    main_isp_s: float = 3000.0
    eccentricity: float = 0.0
    argument_of_perigee_rad: float = 0.0
    raan_rad: float = 0.0
    drag: bool = True
    rotating_atmosphere: bool = True
    eclipses: bool = False
    start_jd: float = 2461120.0
    nominal_position_m: np.ndarray = field(default_factory=lambda: np.array([0.0, -20.0, 0.0]))
    in_plane_control: str = "binomial"
    out_of_plane_control: bool = True
    control_max_thrust_N: float = math.inf
    min_distance_m: float = 0.0
    max_distance_m: float = math.inf
    max_pointing_rad: float | None = None
    segment_s: float = 86400.0
    averaged_step_s: float = 86400.0
    max_duration_s: float = 20 * 365.25 * 86400.0
    rtol: float = 1e-9
    sample_s: float = 120.0
    orbit_nodes: int = 64
    attitude_nodes: int = 36

    def __post_init__(self):
        b = self.budget
        if not isinstance(b, _budget.BudgetCase):
            raise InputError("budget", f"got {type(b).__name__}", "an ionshepherd.mission.budget.BudgetCase")
        if not (0 < self.beam_efficiency <= 1):
            raise InputError("beam_efficiency", f"got {self.beam_efficiency!r}", "a share in (0, 1]")
        if not b.main_thrust_N > 0:
            raise InputError("main_thrust_N", f"got {b.main_thrust_N!r}", "a positive beam thrust in N")
        _pos("main_isp_s", self.main_isp_s)
        if not (0 <= self.eccentricity < 1):
            raise InputError("eccentricity", f"got {self.eccentricity!r}", "0 <= e < 1")
        R = b.constants.earth_radius_m
        a = R + b.start_altitude_m
        if a * (1 - self.eccentricity) - R < 100e3:
            raise InputError("eccentricity", f"the perigee is at {(a * (1 - self.eccentricity) - R) / 1e3:.1f} km",
                             "a perigee above 100 km")
        L = np.asarray(self.nominal_position_m, dtype=float)
        if L.shape != (3,) or not np.all(np.isfinite(L)) or np.linalg.norm(L) == 0:
            raise InputError("nominal_position_m", f"got {L.tolist()}", "[x, y, z] in m, not zero")
        if L[1] > 0:
            raise InputError("nominal_position_m",
                             f"got {L.tolist()}: the debris is ahead of the shepherd (y > 0), so the beam would "
                             "push it forward and raise its orbit instead of braking it",
                             "the debris behind the shepherd, y < 0 (default [0, -20, 0])")
        object.__setattr__(self, "nominal_position_m", L)
        if self.in_plane_control not in IN_PLANE_CONTROLLERS:
            raise InputError("in_plane_control", f"got {self.in_plane_control!r}",
                             " or ".join(map(repr, IN_PLANE_CONTROLLERS)))
        A = np.asarray(self.initial_attitude, dtype=float)
        if A.shape != (3, 3) or not np.allclose(A @ A.T, np.eye(3), atol=1e-6) or np.linalg.det(A) < 0:
            raise InputError("initial_attitude", "is not a rotation matrix", "a proper orthonormal 3x3 matrix")
        object.__setattr__(self, "initial_attitude", A)
        w = np.asarray(self.initial_rate_rad_s, dtype=float)
        if w.shape != (3,) or not np.all(np.isfinite(w)):
            raise InputError("initial_rate_rad_s", f"got {w.tolist()}", "three finite rates in rad/s")
        object.__setattr__(self, "initial_rate_rad_s", w)
        if self.attitude not in ("free", "held"):
            raise InputError("attitude", f"got {self.attitude!r}", "'free' or 'held'")
        if self.force_table is not None and self.attitude == "free" and self.inertia_kg_m2 is None:
            raise InputError("inertia_kg_m2", "a freely rotating debris needs its inertia",
                             "give the inertia, or attitude = 'held'")
        if self.inertia_kg_m2 is not None:
            I = np.asarray(self.inertia_kg_m2, dtype=float)
            if I.shape == (3,):
                I = np.diag(I)
            if I.shape != (3, 3) or not np.allclose(I, I.T) or np.any(np.linalg.eigvalsh(I) <= 0):
                raise InputError("inertia_kg_m2", "is not a symmetric positive-definite 3x3 tensor",
                                 "[Ixx, Iyy, Izz] or a 3x3 matrix in kg m^2")
            object.__setattr__(self, "inertia_kg_m2", I)
        _pos("segment_s", self.segment_s)
        _pos("averaged_step_s", self.averaged_step_s)
        _pos("max_duration_s", self.max_duration_s)
        _pos("sample_s", self.sample_s)
        _pos("control_max_thrust_N", self.control_max_thrust_N, inf=True)
        _pos("min_distance_m", self.min_distance_m, zero=True)
        if not self.max_distance_m > self.min_distance_m:
            raise InputError("max_distance_m", f"got {self.max_distance_m!r}", "a distance above min_distance_m")
        d = float(np.linalg.norm(L))
        if not (self.min_distance_m < d < self.max_distance_m):
            raise InputError("nominal_position_m", f"|L_n| = {d:g} m is outside [min_distance_m, max_distance_m]",
                             "a nominal distance between the limits")
        if self.max_pointing_rad is not None and not (0 < self.max_pointing_rad < math.pi / 2):
            raise InputError("max_pointing_rad", f"got {self.max_pointing_rad!r}", "an angle in (0, pi/2) rad")
        if not (0 < self.rtol < 1e-3):
            raise InputError("rtol", f"got {self.rtol!r}", "a tolerance in (0, 1e-3)")
        for name in ("orbit_nodes", "attitude_nodes"):
            v = getattr(self, name)
            if not (isinstance(v, int) and v >= 8):
                raise InputError(name, f"got {v!r}", "an integer >= 8")

    # convenience
    @property
    def thrust_N(self) -> float:
        return float(self.budget.main_thrust_N)

    @property
    def beam_direction(self) -> np.ndarray:
        L = self.nominal_position_m
        return L / np.linalg.norm(L)

    @property
    def compensation_limit_N(self) -> float:
        v = self.budget.compensation_max_thrust_N
        return math.inf if v is None else float(v)

    @property
    def table(self) -> ForceTable | None:
        """The beam-force table (a :class:`ForceTableSpec` is built here, on first use), or None."""
        t = self.force_table
        return t.build() if isinstance(t, ForceTableSpec) else t

    @property
    def attitude_resolved(self) -> bool:
        return self.force_table is not None and self.attitude == "free"


# --- formulas ----------------------------------------------------------------------------------


def compensation_force_N(thrust_N, efficiency, shepherd_mass_kg, debris_mass_kg, shepherd_drag_N=0.0,
                         debris_drag_N=0.0):
    """Along-track force the shepherd needs against its flight direction to keep formation, N.

    F_c = T + (m_s/m_d) (eta T + D_d) - D_s: the shepherd's deceleration equals the debris' one,
    (T - D_s - F_c)/m_s = -(eta T + D_d)/m_d.  With eta = 1 this is seed 000's F_c (text before
    figure 2, :func:`ionshepherd.mission.budget.compensation_force_N`); without drag, T (1 + eta m_s/m_d),
    Bombardelli & Pelaez (2011)'s compensation thrust (100 mN, eta 0.7, m_s/m_d = 300/5000: 104.2 mN).
    Drag magnitudes D >= 0.  Floats or arrays.
    """
    return thrust_N + (shepherd_mass_kg / debris_mass_kg) * (efficiency * thrust_N + debris_drag_N) - shepherd_drag_N


def edelbaum_delta_v_m_s(r1_m, r2_m, mu_m3_s2):
    """Delta-v of a slow tangential spiral between circular orbits, |sqrt(mu/r2) - sqrt(mu/r1)| (Edelbaum 1961, no plane change)."""
    return abs(math.sqrt(mu_m3_s2 / r2_m) - math.sqrt(mu_m3_s2 / r1_m))


def _rodrigues(axis, angle):
    k = np.asarray(axis, dtype=float)
    n = np.linalg.norm(k)
    if n == 0:
        return np.eye(3)
    k = k / n
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * (K @ K)


def _elements_to_eci(a, e, inc, raan, argp, nu, mu):
    """Position and velocity (ECI, m and m/s) from Keplerian elements."""
    p = a * (1 - e * e)
    r = p / (1 + e * math.cos(nu))
    u = argp + nu
    cO, sO, ci, si = math.cos(raan), math.sin(raan), math.cos(inc), math.sin(inc)
    N = np.array([cO, sO, 0.0])
    M = np.array([-sO * ci, cO * ci, si])
    h = math.sqrt(mu * p)
    pos = r * (math.cos(u) * N + math.sin(u) * M)
    vel = (mu / h) * (-(math.sin(u) + e * math.sin(argp)) * N + (math.cos(u) + e * math.cos(argp)) * M)
    return pos, vel


def _lvlh(r, v):
    """Rows of seed 000's orbital frame (x radial, y transverse, z normal) in ECI, for one state."""
    x = r / np.linalg.norm(r)
    z = np.cross(r, v)
    z /= np.linalg.norm(z)
    return np.array([x, np.cross(z, x), z])


def _initial_body_to_eci(case: CampaignCase, r, v) -> np.ndarray:
    """C_bi at t = 0 = C_lvlh->eci C_thruster->lvlh C_body->thruster."""
    L = _lvlh(r, v)  # rows: lvlh axes in eci  => eci = L.T @ lvlh
    Rt = basis_from_direction(case.beam_direction)  # rows: thruster axes in lvlh => lvlh = Rt.T @ thr
    return L.T @ Rt.T @ case.initial_attitude


def mean_beam_force_per_thrust(case: CampaignCase) -> np.ndarray:
    """The averaged model's beam force on the debris per unit thrust, orbital frame (dimensionless, (3,)).

    Without a force table: eta times the beam direction.  With one: the mean of G over the orbit
    angle and, for a spinning debris, the spin phase, for a steady rotation about the initial angular
    velocity (inertially fixed; a principal-axis spin is torque-free steady) of the attitude at t = 0,
    the beam along L_n in the rotating orbital frame (the orbit plane's rotation of the beam in the
    inertial frame, once per orbit, is what an inertially fixed debris sees).
    """
    b = case.beam_direction
    if case.force_table is None:
        return case.beam_efficiency * b
    if case.attitude == "held":
        S = basis_from_direction(b).T @ case.initial_attitude  # body -> orbital frame
        ub = S.T @ b
        return S @ case.table.lookup(ub[None], float(np.linalg.norm(case.nominal_position_m)))[0]
    mu = case.budget.constants.mu_m3_s2
    a0 = case.budget.constants.earth_radius_m + case.budget.start_altitude_m
    r, v = _elements_to_eci(a0, 0.0, case.budget.inclination_rad, case.raan_rad, 0.0, 0.0, mu)
    L0 = _lvlh(r, v)
    C0 = _initial_body_to_eci(case, r, v)
    h_axis = L0[2]
    w = case.initial_rate_rad_s
    spin = float(np.linalg.norm(w))
    nu_ = case.attitude_nodes
    n_phase = nu_ if spin > 0 else 1
    d = float(np.linalg.norm(case.nominal_position_m))
    acc = np.zeros(3)
    for k in range(nu_):
        du = 2 * math.pi * k / nu_
        Lk = L0 @ _rodrigues(h_axis, du).T  # rows: lvlh axes after du
        b_i = Lk.T @ b
        Cs = np.array([C0 @ _rodrigues(w, 2 * math.pi * j / n_phase) for j in range(n_phase)])
        ub = np.einsum("pji,j->pi", Cs, b_i)
        G = case.table.lookup(ub, d)
        F_i = np.einsum("pij,pj->pi", Cs, G)
        acc += (F_i @ Lk.T).mean(axis=0)
    return acc / nu_


# --- the averaged model ------------------------------------------------------------------------


class _NotElliptic(ArithmeticError):
    """The averaged orbit left the ellipses (e >= 1): the averaged equations no longer apply."""


#: Propellant share of the shepherd's (constant) mass above which the result warns.
PROPELLANT_WARNING_FRACTION = 0.10
#: Status of a campaign that ran out of time above its end altitude.
STATUS_MAX_DURATION = "stopped: max_duration_s reached before the end altitude"
#: Statuses of a campaign that reached its end (the end altitude, or a window's requested duration).
COMPLETE_STATUSES = ("final altitude reached", "duration reached")
#: Status of a campaign whose debris orbit stopped being an ellipse.
STATUS_NOT_ELLIPTIC = "stopped: the debris' orbit is no longer elliptic (e >= 1)"
#: Status of a campaign whose altitude rose above its start (the beam does not brake the debris).
STATUS_RISING = "stopped: the altitude rose above the start (the beam does not brake the debris)"
#: How far above its start the altitude may rise (osculating oscillations) before the campaign stops, m.
_RISE_TOLERANCE_M = 1000.0


class _Averaged:
    """Orbit-averaged Gauss equations for one case (numpy over the quadrature nodes)."""

    def __init__(self, case: CampaignCase):
        self.case = case
        c = case.budget.constants
        self.mu, self.Re, self.we = c.mu_m3_s2, c.earth_radius_m, c.earth_rotation_rate_rad_s
        N = case.orbit_nodes
        self.E = 2 * np.pi * np.arange(N) / N
        self.cE, self.sE = np.cos(self.E), np.sin(self.E)
        self.fbar = mean_beam_force_per_thrust(case)
        self.b = case.beam_direction
        self.eta = float(self.fbar @ self.b)
        bc = case.budget
        self.ms, self.md = bc.shepherd.mass_kg, bc.debris.mass_kg
        self.ks = 0.5 * bc.shepherd.drag_coefficient * bc.shepherd.area_m2
        self.kd = 0.5 * bc.debris.drag_coefficient * bc.debris.area_m2
        self.kac = 0.5 * bc.shepherd.drag_coefficient * bc.compensator_area_m2
        self.T = case.thrust_N
        self.Lc = case.compensation_limit_N
        self.Lctl = case.control_max_thrust_N

    def nodes(self, t, y):
        """Everything at the quadrature nodes for state y at time t."""
        case = self.case
        a, ex, ey, inc, raan = (float(v) for v in y[:5])
        e = math.hypot(ex, ey)
        if not (e < 1 and a > 0):
            raise _NotElliptic(e)
        argp = math.atan2(ey, ex) if e > 0 else 0.0
        mu = self.mu
        cE, sE = self.cE, self.sE
        eta_e = math.sqrt(1 - e * e)
        r = a * (1 - e * cE)
        nu = np.arctan2(eta_e * sE, cE - e)
        w = (1 - e * cE) / len(cE)  # weights of the mean-anomaly average
        u = argp + nu
        cO, sO, ci, si = math.cos(raan), math.sin(raan), math.cos(inc), math.sin(inc)
        Nv = np.array([cO, sO, 0.0])
        Mv = np.array([-sO * ci, cO * ci, si])
        p = a * (1 - e * e)
        h = math.sqrt(mu * p)
        cu, su = np.cos(u), np.sin(u)
        R = r[:, None] * (cu[:, None] * Nv + su[:, None] * Mv)
        V = (mu / h) * (-(su + e * math.sin(argp))[:, None] * Nv + (cu + e * math.cos(argp))[:, None] * Mv)
        xh = R / r[:, None]
        zh = np.cross(Nv, Mv)
        yh = np.cross(zh, xh)
        # shadow
        if case.eclipses:
            s = sun_direction_eci(case.start_jd + t / 86400.0)
            on = (~in_cylindrical_shadow(R, s, self.Re)).astype(float)
        else:
            on = np.ones_like(r)
        # drag (orbital-frame components)
        if case.drag:
            Va = V - (self.we * np.cross([0.0, 0.0, 1.0], R) if case.rotating_atmosphere else 0.0)
            rho = np.asarray(case.budget.atmosphere.density_kg_m3(r - self.Re), dtype=float)
            Val = np.stack([np.sum(Va * xh, 1), np.sum(Va * yh, 1), np.sum(Va * zh, 1)], 1)
            q = (rho * np.linalg.norm(Val, axis=1))[:, None] * Val
            Dd, Ds, Dac = -self.kd * q, -self.ks * q, -self.kac * q
        else:
            Dd = Ds = Dac = np.zeros((len(r), 3))
            rho = np.zeros_like(r)
        T = self.T
        Fb = T * on[:, None] * self.fbar[None, :]
        Fm = -T * on[:, None] * self.b[None, :]
        ad = (Fb + Dd) / self.md
        need = self.ms * ad - Fm - Ds  # what the shepherd's thrusters and plates must give
        Fc = -need[:, 1]
        Fac = -Dac[:, 1]
        use = _budget.usage_coefficients(Fc, Fac, 1.0)
        kac = use.k_ac
        thrust = use.thrust_N
        delivered = np.minimum(thrust, self.Lc) * on
        ctrl = need - kac[:, None] * Dac
        ctrl[:, 1] += delivered  # the compensation thruster's -y force
        sat = np.clip(ctrl, -self.Lctl, self.Lctl)
        unmet = np.sum(np.abs(ctrl - sat), axis=1)
        return dict(a=a, e=e, argp=argp, inc=inc, raan=raan, r=r, nu=nu, u=u, w=w, h=h, p=p, on=on, rho=rho,
                    ad=ad, Fc=Fc, Fac=Fac, kac=kac, thrust=thrust, delivered=delivered, ctrl=sat, unmet=unmet,
                    Fb=Fb, Dd=Dd, Ds=Ds)

    def rates(self, t, y):
        n = self.nodes(t, y)
        mu = self.mu
        a, e, argp, inc, w = n["a"], n["e"], n["argp"], n["inc"], n["w"]
        r, nu, u, p, h = n["r"], n["nu"], n["u"], n["p"], n["h"]
        fR, fS, fW = n["ad"][:, 0], n["ad"][:, 1], n["ad"][:, 2]
        mm = math.sqrt(mu / a**3)
        eta_e = math.sqrt(1 - e * e)
        snu, cnu = np.sin(nu), np.cos(nu)
        da = np.sum(w * 2 / (mm * eta_e) * (e * snu * fR + (p / r) * fS))
        de = np.sum(w * eta_e / (mm * a) * (snu * fR + (cnu + (e + cnu) / (1 + e * cnu)) * fS))
        si = math.sin(inc)
        dO = np.sum(w * r * np.sin(u) * fW / (h * si)) if abs(si) > 1e-12 else 0.0
        di = np.sum(w * r * np.cos(u) * fW / h)
        edw = np.sum(w * eta_e / (mm * a) * (-cnu * fR + snu * (1 + r / p) * fS)) - e * math.cos(inc) * dO
        cw, sw = math.cos(argp), math.sin(argp)
        dex = de * cw - edw * sw
        dey = de * sw + edw * cw
        on = n["on"]
        acc = [
            np.sum(w * self.T * on),
            np.sum(w * n["delivered"]),
            np.sum(w * np.abs(n["ctrl"][:, 0])),
            np.sum(w * np.abs(n["ctrl"][:, 1])),
            np.sum(w * np.abs(n["ctrl"][:, 2])),
            np.sum(w * (n["unmet"] + n["thrust"] - n["delivered"])),
            np.sum(w * np.linalg.norm(n["Fb"], axis=1)) / self.md,
            np.sum(w * np.linalg.norm(n["Dd"], axis=1)) / self.md,
            np.sum(w * n["kac"]),
            np.sum(w * (1 - on)),
            np.sum(w * on),
            np.sum(w * on) * self.eta,
        ]
        return np.array([da, dex, dey, di, dO, *acc], dtype=float), n


@functools.lru_cache(maxsize=16)
def _averaged_model(case: CampaignCase) -> _Averaged:
    return _Averaged(case)


@functools.lru_cache(maxsize=16)
def _mean_efficiency(case: CampaignCase) -> float:
    return float(mean_beam_force_per_thrust(case) @ case.beam_direction)


def averaged_rates(case: CampaignCase, t_s: float, state) -> dict[str, Any]:
    """Orbit-averaged rates and node values of the averaged model at one state (for reports and tests).

    Returns a dict with ``dy`` (the state derivative; state = [a, e cos w, e sin w, i, RAAN, accumulators])
    and the node arrays (``Fc``, ``thrust``, ``kac``, ``on``, ...).
    """
    model = _averaged_model(case)
    dy, nodes = model.rates(t_s, np.asarray(state, dtype=float))
    nodes["dy"] = dy
    return nodes


# --- the resolved model ------------------------------------------------------------------------


def _gains(case: CampaignCase, altitude_m: float):
    """Omega0 of the out-of-plane law at this altitude (seed 000's choice from [out_of_plane]) and the in-plane law."""
    bc = case.budget
    h = max(altitude_m, bc.end_altitude_m)
    r = bc.constants.earth_radius_m + h
    om = math.sqrt(bc.constants.mu_m3_s2 / r**3)
    prof = _budget.compute_profile(bc, [h], max_compensation_thrust_N=1.0)
    area = float(prof.shepherd_area_m2[0]) if case.drag else bc.shepherd.area_m2
    rho = float(np.asarray(bc.atmosphere.density_kg_m3(h))) if case.drag else 0.0
    bs = bc.shepherd.drag_coefficient * area / bc.shepherd.mass_kg
    phi = float(_budget.phi_m_s2(rho, r, bs, bc.debris.ballistic_m2_kg, bc.inclination_rad,
                                 constants=bc.constants, air_velocity=bc.air_velocity))
    w0 = float(_budget.choose_omega0(phi, om, bc.max_amplitude_m, bc.damping_time_periods).omega0_rad_s)
    if case.in_plane_control == "binomial":
        ip = BinomialInPlane(w0)
    elif case.in_plane_control == "lqr":
        ip = LqrInPlane(om)
    else:
        ip = None
    return w0, ip


def _resolved_rhs(case: CampaignCase, w0: float, inplane, eta_ff: float):
    """The resolved model's right-hand side (pure-float arithmetic), for gains held over a segment."""
    bc = case.budget
    c = bc.constants
    mu, Re, we = c.mu_m3_s2, c.earth_radius_m, c.earth_rotation_rate_rad_s
    if not case.rotating_atmosphere:
        we = 0.0
    ms, md = bc.shepherd.mass_kg, bc.debris.mass_kg
    ks = 0.5 * bc.shepherd.drag_coefficient * bc.shepherd.area_m2
    kd = 0.5 * bc.debris.drag_coefficient * bc.debris.area_m2
    kac = 0.5 * bc.shepherd.drag_coefficient * bc.compensator_area_m2
    dens = density_function(bc.atmosphere) if case.drag else None
    T = case.thrust_N
    eta = case.beam_efficiency
    Lc = case.compensation_limit_N
    Lctl = case.control_max_thrust_N
    xn, yn, zn = (float(v) for v in case.nominal_position_m)
    bx, by, bz = (float(v) for v in case.beam_direction)
    cos_point = math.cos(case.max_pointing_rad) if case.max_pointing_rad is not None else -2.0
    table = case.table
    att = case.attitude_resolved
    if att:
        I = case.inertia_kg_m2
        Ii = np.linalg.inv(I)
        I00, I01, I02, I11, I12, I22 = I[0, 0], I[0, 1], I[0, 2], I[1, 1], I[1, 2], I[2, 2]
        J = [[float(v) for v in row] for row in Ii]
    static_C = None
    if table is not None and not att:  # attitude held fixed in the orbital frame
        Rt = basis_from_direction(case.beam_direction)
        static_C = Rt.T @ case.initial_attitude  # body -> lvlh
    eclipses = case.eclipses
    jd0 = case.start_jd
    sun_cache: dict[int, tuple] = {}
    oop = case.out_of_plane_control
    sqrt = math.sqrt

    def rhs(t, s):
        v = s.tolist()
        rx, ry, rz, vx, vy, vz, px, py, pz, qx, qy, qz = v[:12]
        r2 = rx * rx + ry * ry + rz * rz
        r = sqrt(r2)
        # orbital frame of the shepherd
        hx, hy, hz = ry * vz - rz * vy, rz * vx - rx * vz, rx * vy - ry * vx
        hn = sqrt(hx * hx + hy * hy + hz * hz)
        Xx, Xy, Xz = rx / r, ry / r, rz / r
        Zx, Zy, Zz = hx / hn, hy / hn, hz / hn
        Yx, Yy, Yz = Zy * Xz - Zz * Xy, Zz * Xx - Zx * Xz, Zx * Xy - Zy * Xx
        w = hn / r2
        rdot = (rx * vx + ry * vy + rz * vz) / r
        wd = -2.0 * rdot * w / r
        k = mu / (r2 * r)
        # debris
        dx_, dy_, dz_ = rx + px, ry + py, rz + pz
        rd2 = dx_ * dx_ + dy_ * dy_ + dz_ * dz_
        rd = sqrt(rd2)
        # shadow
        on_sun = 1.0
        if eclipses:
            day = int(t // 3600.0)
            sv = sun_cache.get(day)
            if sv is None:
                sv = tuple(float(x) for x in sun_direction_eci(jd0 + day / 24.0))
                if len(sun_cache) > 64:
                    sun_cache.clear()
                sun_cache[day] = sv
            dot = rx * sv[0] + ry * sv[1] + rz * sv[2]
            if dot < 0 and r2 - dot * dot < Re * Re:
                on_sun = 0.0
        # line of sight and pointing
        d = sqrt(px * px + py * py + pz * pz)
        lx, ly, lz = px / d, py / d, pz / d
        # in orbital-frame components
        Lx_ = lx * Xx + ly * Xy + lz * Xz
        Ly_ = lx * Yx + ly * Yy + lz * Yz
        Lz_ = lx * Zx + ly * Zy + lz * Zz
        on = on_sun if (Lx_ * bx + Ly_ * by + Lz_ * bz) >= cos_point else 0.0
        # beam force on the debris and torque
        tqx = tqy = tqz = 0.0
        if table is not None:
            if att:
                qw, q1, q2, q3 = v[12:16]
                qn = sqrt(qw * qw + q1 * q1 + q2 * q2 + q3 * q3)
                qw, q1, q2, q3 = qw / qn, q1 / qn, q2 / qn, q3 / qn
                C00 = 1 - 2 * (q2 * q2 + q3 * q3); C01 = 2 * (q1 * q2 - qw * q3); C02 = 2 * (q1 * q3 + qw * q2)
                C10 = 2 * (q1 * q2 + qw * q3); C11 = 1 - 2 * (q1 * q1 + q3 * q3); C12 = 2 * (q2 * q3 - qw * q1)
                C20 = 2 * (q1 * q3 - qw * q2); C21 = 2 * (q2 * q3 + qw * q1); C22 = 1 - 2 * (q1 * q1 + q2 * q2)
                ubx = C00 * lx + C10 * ly + C20 * lz
                uby = C01 * lx + C11 * ly + C21 * lz
                ubz = C02 * lx + C12 * ly + C22 * lz
            else:
                S = static_C
                ubx = S[0, 0] * Lx_ + S[1, 0] * Ly_ + S[2, 0] * Lz_
                uby = S[0, 1] * Lx_ + S[1, 1] * Ly_ + S[2, 1] * Lz_
                ubz = S[0, 2] * Lx_ + S[1, 2] * Ly_ + S[2, 2] * Lz_
            gx, gy, gz = table.lookup1(ubx, uby, ubz, d)
            Fbx_b, Fby_b, Fbz_b = T * on * gx, T * on * gy, T * on * gz
            if att:
                Fbx = C00 * Fbx_b + C01 * Fby_b + C02 * Fbz_b
                Fby = C10 * Fbx_b + C11 * Fby_b + C12 * Fbz_b
                Fbz = C20 * Fbx_b + C21 * Fby_b + C22 * Fbz_b
                Bx, By, Bz = d * ubx, d * uby, d * ubz
                tqx, tqy, tqz = Fby_b * Bz - Fbz_b * By, Fbz_b * Bx - Fbx_b * Bz, Fbx_b * By - Fby_b * Bx
            else:
                fl0 = S[0, 0] * Fbx_b + S[0, 1] * Fby_b + S[0, 2] * Fbz_b
                fl1 = S[1, 0] * Fbx_b + S[1, 1] * Fby_b + S[1, 2] * Fbz_b
                fl2 = S[2, 0] * Fbx_b + S[2, 1] * Fby_b + S[2, 2] * Fbz_b
                Fbx = fl0 * Xx + fl1 * Yx + fl2 * Zx
                Fby = fl0 * Xy + fl1 * Yy + fl2 * Zy
                Fbz = fl0 * Xz + fl1 * Yz + fl2 * Zz
        else:
            Fbx, Fby, Fbz = T * on * eta * lx, T * on * eta * ly, T * on * eta * lz
        Fmx, Fmy, Fmz = -T * on * lx, -T * on * ly, -T * on * lz
        # drag
        if dens is not None:
            ax_, ay_, az_ = vx + we * ry, vy - we * rx, vz
            qs = dens(r - Re) * sqrt(ax_ * ax_ + ay_ * ay_ + az_ * az_)
            Dsx, Dsy, Dsz = -ks * qs * ax_, -ks * qs * ay_, -ks * qs * az_
            Dax, Day, Daz = -kac * qs * ax_, -kac * qs * ay_, -kac * qs * az_
            wx_, wy_, wz_ = vx + qx + we * dy_, vy + qy - we * dx_, vz + qz
            qd = kd * dens(rd - Re) * sqrt(wx_ * wx_ + wy_ * wy_ + wz_ * wz_)
            Ddx, Ddy, Ddz = -qd * wx_, -qd * wy_, -qd * wz_
        else:
            Dsx = Dsy = Dsz = Dax = Day = Daz = Ddx = Ddy = Ddz = 0.0
        # compensation thruster and plates (feed-forward, seed 000's logic with the mean efficiency)
        Dd_y = Ddx * Yx + Ddy * Yy + Ddz * Yz
        Ds_y = Dsx * Yx + Dsy * Yy + Dsz * Yz
        Fm_y = Fmx * Yx + Fmy * Yy + Fmz * Yz
        Fbff_y = T * on * eta_ff * Ly_
        Fc = -(ms * (Fbff_y + Dd_y) / md - Fm_y - Ds_y)
        Fac = -(Dax * Yx + Day * Yy + Daz * Yz)
        thrust = Fc - Fac if Fc > Fac else 0.0
        if thrust > 0:
            k_ac = 1.0
        elif Fac > 0:
            k_ac = min(1.0, max(0.0, Fc / Fac))
        else:
            k_ac = 0.0
        delivered = min(thrust, Lc) * on_sun
        # feedback control (orbital frame), F = -m_s u
        xl = px * Xx + py * Xy + pz * Xz
        yl = px * Yx + py * Yy + pz * Yz
        zl = px * Zx + py * Zy + pz * Zz
        vxl = qx * Xx + qy * Xy + qz * Xz + w * yl
        vyl = qx * Yx + qy * Yy + qz * Yz - w * xl
        vzl = qx * Zx + qy * Zy + qz * Zz
        ux = uy = uz = 0.0
        if inplane is not None:
            ux, uy = inplane.acceleration_xy(xl, yl, vxl, vyl, xl - xn, yl - yn, w, wd, k)
        if oop:
            uz = -(w0 * w0 - k) * (zl - zn) - 2.0 * w0 * vzl
        cx, cy, cz = -ms * ux, -ms * uy, -ms * uz
        sx, sy, sz = max(-Lctl, min(Lctl, cx)), max(-Lctl, min(Lctl, cy)), max(-Lctl, min(Lctl, cz))
        unmet = abs(cx - sx) + abs(cy - sy) + abs(cz - sz) + (thrust - delivered)
        Fcx = (sx * Xx + sy * Yx + sz * Zx) - delivered * Yx
        Fcy = (sx * Xy + sy * Yy + sz * Zy) - delivered * Yy
        Fcz = (sx * Xz + sy * Yz + sz * Zz) - delivered * Yz
        # accelerations
        gs = -mu / (r2 * r)
        gd = -mu / (rd2 * rd)
        as_x = gs * rx + (Fmx + Dsx + k_ac * Dax + Fcx) / ms
        as_y = gs * ry + (Fmy + Dsy + k_ac * Day + Fcy) / ms
        as_z = gs * rz + (Fmz + Dsz + k_ac * Daz + Fcz) / ms
        arx = gd * dx_ - gs * rx + (Fbx + Ddx) / md - (Fmx + Dsx + k_ac * Dax + Fcx) / ms
        ary = gd * dy_ - gs * ry + (Fby + Ddy) / md - (Fmy + Dsy + k_ac * Day + Fcy) / ms
        arz = gd * dz_ - gs * rz + (Fbz + Ddz) / md - (Fmz + Dsz + k_ac * Daz + Fcz) / ms
        out = [vx, vy, vz, as_x, as_y, as_z, qx, qy, qz, arx, ary, arz]
        if att:
            wbx, wby, wbz = v[16:19]
            # gravity gradient: 3 mu / r^5 (r_b x I r_b)
            rbx = (C00 * dx_ + C10 * dy_ + C20 * dz_)
            rby = (C01 * dx_ + C11 * dy_ + C21 * dz_)
            rbz = (C02 * dx_ + C12 * dy_ + C22 * dz_)
            Irx = I00 * rbx + I01 * rby + I02 * rbz
            Iry = I01 * rbx + I11 * rby + I12 * rbz
            Irz = I02 * rbx + I12 * rby + I22 * rbz
            gg = 3 * mu / (rd2 * rd2 * rd)
            tqx += gg * (rby * Irz - rbz * Iry)
            tqy += gg * (rbz * Irx - rbx * Irz)
            tqz += gg * (rbx * Iry - rby * Irx)
            Iwx = I00 * wbx + I01 * wby + I02 * wbz
            Iwy = I01 * wbx + I11 * wby + I12 * wbz
            Iwz = I02 * wbx + I12 * wby + I22 * wbz
            mx = tqx - (wby * Iwz - wbz * Iwy)
            my = tqy - (wbz * Iwx - wbx * Iwz)
            mz = tqz - (wbx * Iwy - wby * Iwx)
            dq = [0.5 * (-q1 * wbx - q2 * wby - q3 * wbz), 0.5 * (qw * wbx + q2 * wbz - q3 * wby),
                  0.5 * (qw * wby + q3 * wbx - q1 * wbz), 0.5 * (qw * wbz + q1 * wby - q2 * wbx)]
            dw = [J[0][0] * mx + J[0][1] * my + J[0][2] * mz, J[1][0] * mx + J[1][1] * my + J[1][2] * mz,
                  J[2][0] * mx + J[2][1] * my + J[2][2] * mz]
            out += dq + dw
        Fb_n = sqrt(Fbx * Fbx + Fby * Fby + Fbz * Fbz)
        out += [T * on, delivered, abs(sx), abs(sy), abs(sz), unmet, Fb_n / md,
                sqrt(Ddx * Ddx + Ddy * Ddy + Ddz * Ddz) / md, k_ac, 1.0 - on_sun, on,
                (Fbx * lx + Fby * ly + Fbz * lz) / T]
        return out

    return rhs


# --- state, segments and the driver ------------------------------------------------------------


@dataclass
class CampaignState:
    """Where a campaign is: enough to continue it bit for bit (see :meth:`to_arrays`).

    Attributes
    ----------
    mode : str
    segment : int
        Segments completed.
    t_s : float
        Campaign time at the end of the last completed segment, s.
    y : ndarray
        State vector there.
    history : dict of str -> list of float or list of ndarray
        One entry per history row (t = 0 and every segment end).
    status : str
        "running", "final altitude reached", "stopped: ...".
    """

    mode: str
    segment: int
    t_s: float
    y: np.ndarray
    history: dict[str, list]
    status: str = "running"

    def to_arrays(self) -> dict[str, np.ndarray]:
        """Flat dict of arrays (for ``numpy.savez``); :meth:`from_arrays` inverts it exactly."""
        out = {"_mode": np.array(self.mode), "_segment": np.array(self.segment), "_t_s": np.array(self.t_s),
               "_y": np.asarray(self.y), "_status": np.array(self.status)}
        for k, v in self.history.items():
            out["h_" + k] = np.asarray(v, dtype=float)
        return out

    @classmethod
    def from_arrays(cls, d) -> "CampaignState":
        hist = {k[2:]: [np.array(row) if np.ndim(row) else float(row) for row in np.asarray(d[k])]
                for k in d if k.startswith("h_")}
        return cls(str(d["_mode"]), int(d["_segment"]), float(d["_t_s"]), np.array(d["_y"], dtype=float), hist,
                   str(d["_status"]))


def initial_state(case: CampaignCase, mode: str, *, altitude_m: float | None = None) -> np.ndarray:
    """The state vector at t = 0 (the start altitude, or ``altitude_m``), both fidelities."""
    bc = case.budget
    c = bc.constants
    a0 = c.earth_radius_m + (bc.start_altitude_m if altitude_m is None else altitude_m)
    e, w = case.eccentricity, case.argument_of_perigee_rad
    acc = np.zeros(_NA)
    if mode == "averaged":
        return np.r_[a0, e * math.cos(w), e * math.sin(w), bc.inclination_rad, case.raan_rad, acc]
    if mode != "resolved":
        raise InputError("mode", f"got {mode!r}", " or ".join(map(repr, MODES)))
    r, v = _elements_to_eci(a0, e, bc.inclination_rad, case.raan_rad, w, 0.0, c.mu_m3_s2)
    L = _lvlh(r, v)
    rho = L.T @ case.nominal_position_m
    wv = np.cross(r, v) / np.dot(r, r)
    rhod = np.cross(wv, rho)  # at rest in the rotating orbital frame
    parts = [r, v, rho, rhod]
    if case.attitude_resolved:
        C = _initial_body_to_eci(case, r, v)
        parts += [quat_from_matrix(C), case.initial_rate_rad_s]
    return np.concatenate(parts + [acc])


def _osc_altitude(case, y):
    c = case.budget.constants
    r = np.linalg.norm(y[:3])
    v2 = float(np.dot(y[3:6], y[3:6]))
    a = 1.0 / (2.0 / r - v2 / c.mu_m3_s2)
    return a - c.earth_radius_m, a


def _history_row(case: CampaignCase, mode: str, t: float, y: np.ndarray, prev: dict | None,
                 samples: dict | None = None) -> dict[str, Any]:
    """One history row: state summary at the end of a segment plus segment means of the rates."""
    R = case.budget.constants.earth_radius_m
    acc = y[-_NA:]
    row: dict[str, Any] = {"time_s": t}
    if mode == "averaged":
        row["semi_major_axis_m"] = float(y[0])
        row["eccentricity"] = float(math.hypot(y[1], y[2]))
        row["inclination_rad"] = float(y[3])
        m = _averaged_model(case)
        dy, n = m.rates(t, y)
        row["descent_rate_m_s"] = float(-dy[0])
        row["compensation_force_N"] = float(np.sum(n["w"] * n["Fc"]))
        row["density_kg_m3"] = float(np.sum(n["w"] * n["rho"]))
    else:
        h, a = _osc_altitude(case, y)
        row["semi_major_axis_m"] = float(a)
        r, v = y[:3], y[3:6]
        hv = np.cross(r, v)
        ev = np.cross(v, hv) / case.budget.constants.mu_m3_s2 - r / np.linalg.norm(r)
        row["eccentricity"] = float(np.linalg.norm(ev))
        row["inclination_rad"] = float(math.acos(max(-1.0, min(1.0, hv[2] / np.linalg.norm(hv)))))
        row["descent_rate_m_s"] = math.nan if prev is None else float(
            (prev["semi_major_axis_m"] - a) / max(t - prev["time_s"], 1e-9))
        row["compensation_force_N"] = math.nan
        row["density_kg_m3"] = float(np.asarray(case.budget.atmosphere.density_kg_m3(max(h, 0.0))))
    row["altitude_m"] = row["semi_major_axis_m"] - R
    for k, name in enumerate(ACCUMULATORS):
        row[name] = float(acc[k])
    # segment means of the rates
    if prev is None:
        dt = 0.0
    else:
        dt = t - prev["time_s"]
    def mean(name):
        if prev is None or dt <= 0:
            return math.nan
        return (row[name] - prev[name]) / dt
    row["compensation_thrust_N"] = mean("compensation_Ns")
    row["k_ac"] = mean("k_ac_s")
    row["eclipse_fraction"] = mean("shadow_s")
    on = (row["beam_on_s"] - prev["beam_on_s"]) if prev is not None else 0.0
    row["efficiency"] = (row["efficiency_s"] - prev["efficiency_s"]) / on if prev is not None and on > 0 else math.nan
    if prev is None and mode == "averaged":
        m = _averaged_model(case)
        _, n = m.rates(t, y)
        row["compensation_thrust_N"] = float(np.sum(n["w"] * n["delivered"]))
        row["k_ac"] = float(np.sum(n["w"] * n["kac"]))
        row["eclipse_fraction"] = float(np.sum(n["w"] * (1 - n["on"])))
        row["efficiency"] = m.eta
    kac = row["k_ac"]
    row["plate_angle_rad"] = float(np.arcsin(min(max(kac, 0.0), 1.0))) if math.isfinite(kac) else math.nan
    # relative motion and attitude
    for k in ("offset_mean_m", "offset_std_m", "offset_max_m"):
        row[k] = np.full(3, math.nan) if samples is None else samples[k]
    for k in ("min_distance_m", "max_pointing_rad", "spin_rate_rad_s", "efficiency_min", "efficiency_max"):
        row[k] = math.nan if samples is None else samples[k]
    if mode == "resolved" and case.attitude_resolved:
        row["quaternion"] = y[12:16] / np.linalg.norm(y[12:16])
        row["body_rate_rad_s"] = y[16:19].copy()
        row["spin_rate_rad_s"] = float(np.linalg.norm(y[16:19]))
    else:
        row["quaternion"] = np.full(4, math.nan)
        row["body_rate_rad_s"] = np.full(3, math.nan)
    return row


def _resolved_samples(case: CampaignCase, Y: np.ndarray) -> dict[str, Any]:
    """Relative-position statistics and attitude extremes from samples Y (n_state, n) of a segment."""
    r, v, rho, rhod = Y[0:3].T, Y[3:6].T, Y[6:9].T, Y[9:12].T
    x = r / np.linalg.norm(r, axis=1, keepdims=True)
    z = np.cross(r, v)
    z /= np.linalg.norm(z, axis=1, keepdims=True)
    yv = np.cross(z, x)
    L = np.stack([np.sum(rho * x, 1), np.sum(rho * yv, 1), np.sum(rho * z, 1)], 1)
    off = L - case.nominal_position_m
    d = np.linalg.norm(L, axis=1)
    cosang = np.clip(L @ case.beam_direction / d, -1, 1)
    out = {"offset_mean_m": off.mean(0), "offset_std_m": off.std(0), "offset_max_m": np.abs(off).max(0),
           "min_distance_m": float(d.min()), "max_pointing_rad": float(np.arccos(cosang).max()),
           "spin_rate_rad_s": math.nan, "efficiency_min": math.nan, "efficiency_max": math.nan}
    if case.force_table is not None:
        los = rho / np.linalg.norm(rho, axis=1, keepdims=True)
        if case.attitude_resolved:
            C = matrix_from_quat(Y[12:16].T)
            ub = np.einsum("nji,nj->ni", C, los)
            out["spin_rate_rad_s"] = float(np.linalg.norm(Y[16:19, -1]))
        else:
            S = basis_from_direction(case.beam_direction).T @ case.initial_attitude
            ub = (L / d[:, None]) @ S
        g = np.sum(case.table.lookup(ub, d) * ub, axis=1)
        out["efficiency_min"], out["efficiency_max"] = float(g.min()), float(g.max())
    else:
        out["efficiency_min"] = out["efficiency_max"] = case.beam_efficiency
    return out


def _rk4(f, t, y, h):
    k1 = f(t, y)
    k2 = f(t + h / 2, y + (h / 2) * k1)
    k3 = f(t + h / 2, y + (h / 2) * k2)
    k4 = f(t + h, y + h * k3)
    return y + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)


def _rk4_segment(f, t0, y0, t1, max_step, event):
    """Classical fourth-order Runge-Kutta from t0 to t1 in equal steps of at most ``max_step``.

    The averaged equations vary on the scale of the whole descent (hundreds of days), so one-day
    steps give relative errors of order (1/300)^4.  If ``event(y)`` (decreasing) crosses zero in a
    step, the step length to the crossing is found by the secant method on the same RK4 step and the
    segment ends there.  Returns (t_end, y_end, hit, nfev).  Deterministic: the same (t0, y0, t1) give
    the same result.
    """
    n = max(1, int(math.ceil((t1 - t0) / max_step - 1e-12)))
    h = (t1 - t0) / n
    t, y = t0, np.asarray(y0, dtype=float)
    nf = 0
    for _ in range(n):
        y1 = _rk4(f, t, y, h)
        nf += 4
        if event(y1) <= 0 < event(y):
            g0, g1 = event(y), event(y1)
            lo, hi = 0.0, h
            x = h * g0 / (g0 - g1)
            for _ in range(50):
                yx = _rk4(f, t, y, x)
                nf += 4
                gx = event(yx)
                if abs(gx) < 1e-6:
                    break
                if gx > 0:
                    lo, g0 = x, gx
                else:
                    hi, g1 = x, gx
                x = lo + (hi - lo) * g0 / (g0 - g1)
            return t + x, yx, True, nf
        t, y = t + h, y1
    return t1, y, False, nf


def _segment(case: CampaignCase, mode: str, t0: float, y0: np.ndarray, t1: float):
    """Integrate one segment; returns (t_end, y_end, status or None, samples or None, nfev)."""
    bc = case.budget
    R = bc.constants.earth_radius_m
    a_end = R + bc.end_altitude_m
    if mode == "averaged":
        model = _averaged_model(case)
        try:
            t_end, y_end, hit, nf = _rk4_segment(lambda t, y: model.rates(t, y)[0], t0, y0, t1,
                                                 case.averaged_step_s, lambda y: y[0] - a_end)
        except _NotElliptic:
            return t0, np.asarray(y0, dtype=float).copy(), STATUS_NOT_ELLIPTIC, None, 0
        return t_end, y_end, ("final altitude reached" if hit else None), None, nf
    # resolved
    h0, _ = _osc_altitude(case, y0)
    w0, inplane = _gains(case, h0)
    eta_ff = _mean_efficiency(case)
    y0 = y0.copy()
    if case.attitude_resolved:
        y0[12:16] /= np.linalg.norm(y0[12:16])
    rhs = _resolved_rhs(case, w0, inplane, eta_ff)
    mu = bc.constants.mu_m3_s2

    def ev_alt(t, y):
        r = math.sqrt(y[0] * y[0] + y[1] * y[1] + y[2] * y[2])
        v2 = y[3] * y[3] + y[4] * y[4] + y[5] * y[5]
        return 1.0 / (2.0 / r - v2 / mu) - a_end

    def ev_min(t, y):
        return math.sqrt(y[6] * y[6] + y[7] * y[7] + y[8] * y[8]) - case.min_distance_m

    def ev_max(t, y):
        return case.max_distance_m - math.sqrt(y[6] * y[6] + y[7] * y[7] + y[8] * y[8])

    events = [ev_alt]
    for e in (ev_alt, ev_min, ev_max):
        e.terminal, e.direction = True, -1
    if case.min_distance_m > 0:
        events.append(ev_min)
    if math.isfinite(case.max_distance_m):
        events.append(ev_max)
    n = max(int(math.ceil((t1 - t0) / case.sample_s)), 2)
    t_eval = np.linspace(t0, t1, n + 1)
    atol = np.full(len(y0), 1e-6)
    atol[3:6] = 1e-9
    atol[6:9] = 1e-5  # 10 um: the relative offsets of interest are centimetres to metres
    atol[9:12] = 1e-8
    if case.attitude_resolved:
        atol[12:16] = 1e-10
        atol[16:19] = 1e-12
    atol[-_NA:] = 1e-3
    sol = solve_ivp(rhs, (t0, t1), y0, method="DOP853", rtol=case.rtol, atol=atol, t_eval=t_eval, events=events)
    if not sol.success:
        raise InputError("campaign", f"the resolved integration failed at t = {sol.t[-1]:.0f} s: {sol.message}",
                         "check the scenario's forces and altitudes, or loosen [campaign] rtol")
    status = None
    t_end, y_end = t1, sol.y[:, -1].copy()
    if sol.status == 1:
        names = ["final altitude reached", f"stopped: distance below min_distance_m = {case.min_distance_m:g} m",
                 f"stopped: distance above max_distance_m = {case.max_distance_m:g} m"]
        used = [0] + ([1] if case.min_distance_m > 0 else []) + ([2] if math.isfinite(case.max_distance_m) else [])
        for j, te in enumerate(sol.t_events):
            if len(te):
                status = names[used[j]]
                t_end = float(te[0])
                y_end = sol.y_events[j][0].copy()
                break
    Y = sol.y if sol.y.shape[1] >= 2 else np.c_[y0, y_end]
    return t_end, y_end, status, _resolved_samples(case, Y), int(sol.nfev)


@dataclass
class CampaignResult:
    """What :func:`run_campaign` returns.

    Attributes
    ----------
    mode, status : str
    complete : bool
        True only when the campaign reached its end altitude (or a window its duration).  False when
        it paused (``max_segments``, status ``"running"``: ``state`` continues it, see :attr:`paused`)
        or stopped before the end (``"stopped: ..."``: max_duration_s, a distance limit, a rising
        altitude, an orbit no longer elliptic).
    state : CampaignState
    history : dict of str -> ndarray
        One row per segment end (and t = 0): time, altitude, elements, cumulative impulses
        (``main_Ns``, ``compensation_Ns``, ``control_{x,y,z}_Ns``, ``unmet_Ns``), beam and drag
        Delta-v of the debris, segment means of efficiency, compensation thrust, k_ac, plate angle,
        eclipse fraction, and (resolved) relative-position statistics and attitude.
    duration_s, final_altitude_m, delta_v_m_s : float
        Campaign time, final altitude (a - R_E), the debris' Delta-v from the beam.  The summary's
        ``shepherd_delta_v_m_s`` is the shepherd's total thruster impulse (main + compensation +
        control) over its mass, held constant: the sum of what its thrusters give, not its net
        velocity change, and an underestimate of the rocket-equation figure once the propellant is
        a sizeable share of that mass (:meth:`propellant_warning`).
    impulse_Ns, propellant_kg : dict
        Per thruster: "main", "compensation", "control" (and "control_x/y/z", "unmet" for the impulse).
    nfev : int
        Right-hand-side evaluations in this run (not across resumes).
    """

    case: CampaignCase
    mode: str
    status: str
    complete: bool
    state: CampaignState
    history: dict[str, np.ndarray]
    nfev: int = 0

    @property
    def paused(self) -> bool:
        """True when the run paused between segments (``max_segments``) and can be resumed."""
        return self.status == "running"

    @property
    def duration_s(self) -> float:
        return float(self.history["time_s"][-1])

    @property
    def final_altitude_m(self) -> float:
        return float(self.history["altitude_m"][-1])

    def total(self, name: str) -> float:
        return float(self.history[name][-1])

    @property
    def delta_v_m_s(self) -> float:
        return self.total("dv_beam_m_s")

    @property
    def impulse_Ns(self) -> dict[str, float]:
        c = {k: self.total(f"control_{k}_Ns") for k in "xyz"}
        return {"main": self.total("main_Ns"), "compensation": self.total("compensation_Ns"),
                "control": sum(c.values()), **{f"control_{k}": v for k, v in c.items()},
                "unmet": self.total("unmet_Ns")}

    @property
    def propellant_kg(self) -> dict[str, float]:
        bc = self.case.budget
        g0 = bc.constants.g0_m_s2
        imp = self.impulse_Ns
        return {"main": imp["main"] / (self.case.main_isp_s * g0),
                "compensation": imp["compensation"] / (bc.compensation_isp_s * g0),
                "control": imp["control"] / (bc.control_isp_s * g0)}

    def propellant_warning(self) -> str | None:
        """A warning when the propellant exceeds 10 % of the shepherd's mass (held constant here), else None."""
        m = self.case.budget.shepherd.mass_kg
        used = sum(self.propellant_kg.values())
        if used > PROPELLANT_WARNING_FRACTION * m:
            return (f"the shepherd uses {used:.1f} kg of propellant, {100 * used / m:.0f} % of its "
                    f"{m:g} kg; the campaign holds its mass constant, so its thrust-to-mass figures are approximate")
        return None

    def __repr__(self) -> str:
        return (f"CampaignResult({self.mode}, {self.status!r}, {self.duration_s / 86400:.1f} days, "
                f"final altitude {self.final_altitude_m / 1e3:.2f} km, {len(self.history['time_s'])} history rows)")

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready summary (the ``--json`` object of ``ionshepherd campaign``): :meth:`summary`."""
        return self.summary()

    def summary(self) -> dict[str, Any]:
        """JSON-ready summary (the ``--json`` object of ``ionshepherd campaign``)."""
        h = self.history
        bc = self.case.budget
        dur = self.duration_s
        comp_t = h["compensation_thrust_N"]
        kac = h["k_ac"]
        fin = np.isfinite(kac)
        eff = h["efficiency"][np.isfinite(h["efficiency"])]
        imp = self.impulse_Ns
        out = {
            "mode": self.mode,
            "status": self.status,
            "complete": self.complete,
            "duration_days": dur / 86400.0,
            "final_altitude_km": self.final_altitude_m / 1e3,
            "start_altitude_km": bc.start_altitude_m / 1e3,
            "end_altitude_km": bc.end_altitude_m / 1e3,
            "delta_v_m_s": self.delta_v_m_s,
            "delta_v_drag_m_s": self.total("dv_drag_m_s"),
            "shepherd_delta_v_m_s": (imp["main"] + imp["compensation"] + imp["control"]) / bc.shepherd.mass_kg,
            "impulse_Ns": imp,
            "propellant_kg": self.propellant_kg,
            "compensator": {
                "mean_k_ac": float(self.total("k_ac_s") / dur) if dur > 0 else math.nan,
                "max_compensation_thrust_N": float(np.nanmax(comp_t)) if np.any(np.isfinite(comp_t)) else 0.0,
                "thruster_off_fraction": float(np.mean(comp_t[np.isfinite(comp_t)] <= 0)) if np.any(np.isfinite(comp_t)) else math.nan,
                "min_plate_angle_deg": float(np.degrees(np.nanmin(h["plate_angle_rad"]))) if np.any(fin) else math.nan,
            },
            "efficiency": {"mean": float(self.total("efficiency_s") / self.total("beam_on_s")) if self.total("beam_on_s") > 0 else math.nan,
                           "min": float(eff.min()) if eff.size else math.nan,
                           "max": float(eff.max()) if eff.size else math.nan},
            "eclipse_fraction": float(self.total("shadow_s") / dur) if dur > 0 else 0.0,
            "segments": int(len(h["time_s"]) - 1),
        }
        if self.mode == "resolved":
            om = h["offset_max_m"][1:]
            out["relative_position"] = {
                "offset_max_m": np.nanmax(om, axis=0).tolist() if len(om) else [math.nan] * 3,
                "offset_rms_m": np.sqrt(np.nanmean(h["offset_std_m"][1:] ** 2 + h["offset_mean_m"][1:] ** 2,
                                                   axis=0)).tolist() if len(om) else [math.nan] * 3,
                "min_distance_m": float(np.nanmin(h["min_distance_m"][1:])) if len(om) else math.nan,
                "max_pointing_deg": float(np.degrees(np.nanmax(h["max_pointing_rad"][1:]))) if len(om) else math.nan,
            }
            if self.case.attitude_resolved:
                out["attitude"] = {"final_spin_rate_deg_s": float(np.degrees(h["spin_rate_rad_s"][-1])),
                                   "initial_spin_rate_deg_s": float(np.degrees(h["spin_rate_rad_s"][0]))}
        return out


def _stack_history(hist: dict[str, list]) -> dict[str, np.ndarray]:
    return {k: np.asarray(v, dtype=float) for k, v in hist.items()}


def run_campaign(case: CampaignCase, mode: str = "averaged", *, state: CampaignState | None = None,
                 on_segment: Callable[[CampaignState], None] | None = None, max_segments: int | None = None,
                 progress: Callable[[float], None] | None = None, altitude_m: float | None = None,
                 duration_s: float | None = None) -> CampaignResult:
    """Run (or continue) a campaign segment by segment.

    Parameters
    ----------
    case : CampaignCase
    mode : {"averaged", "resolved"}
    state : CampaignState, optional
        Continue from here (a checkpoint); the result is identical to an uninterrupted run.
    on_segment : callable, optional
        Called with the state after every segment (the command line writes checkpoints from it).
    max_segments : int, optional
        Pause after this many segments of this call (the result has ``complete = False``).
    progress : callable, optional
        Called with the fraction of the descent done (0 ... 1).
    altitude_m, duration_s : float, optional
        Start at this altitude instead of the case's, and stop after this long (a resolved window).
    """
    if mode not in MODES:
        raise InputError("mode", f"got {mode!r}", " or ".join(map(repr, MODES)))
    if state is None:
        y0 = initial_state(case, mode, altitude_m=altitude_m)
        row = _history_row(case, mode, 0.0, y0, None)
        state = CampaignState(mode, 0, 0.0, y0, {k: [v] for k, v in row.items()})
    elif state.mode != mode:
        raise InputError("mode", f"the checkpoint is of a {state.mode!r} campaign, not {mode!r}",
                         f"resume with mode = {state.mode!r}, or start afresh")
    bc = case.budget
    limit = case.max_duration_s if duration_s is None else duration_s
    h_start = bc.start_altitude_m if altitude_m is None else altitude_m
    span = max(h_start - bc.end_altitude_m, 1.0)
    nfev = 0
    done = 0
    while state.status == "running":
        if max_segments is not None and done >= max_segments:
            break
        t0 = state.t_s
        t1 = min(t0 + case.segment_s, limit)
        if limit - t1 < 1e-6 * case.segment_s:
            t1 = limit
        t_end, y_end, status, samples, nf = _segment(case, mode, t0, state.y, t1)
        nfev += nf
        prev = {k: v[-1] for k, v in state.history.items()}
        row = _history_row(case, mode, t_end, y_end, prev, samples)
        for k, v in row.items():
            state.history[k].append(v)
        state.segment += 1
        state.t_s = t_end
        state.y = y_end
        if status is None and row["altitude_m"] > h_start + _RISE_TOLERANCE_M:
            status = STATUS_RISING
        elif status is None and mode == "resolved" and not (math.hypot(*y_end[3:6]) ** 2 / 2 <
                                                              bc.constants.mu_m3_s2 / math.hypot(*y_end[0:3])):
            status = STATUS_NOT_ELLIPTIC
        if status is not None:
            state.status = status
        elif t_end >= limit * (1 - 1e-12):
            state.status = "duration reached" if duration_s is not None else STATUS_MAX_DURATION
        done += 1
        if progress is not None:
            progress(min(1.0, max(0.0, (h_start - row["altitude_m"]) / span)))
        if on_segment is not None:
            on_segment(state)
    return CampaignResult(case, mode, state.status, state.status in COMPLETE_STATUSES, state,
                          _stack_history(state.history), nfev)


# --- windows: resolved against averaged at chosen altitudes -------------------------------------


@dataclass(frozen=True)
class WindowComparison:
    """A resolved window at one altitude against the averaged model's rates there.

    Attributes
    ----------
    altitude_m, duration_s : float
    descent_rate_m_s : (averaged, resolved)
    compensation_thrust_N, main_thrust_N, control_force_N : (averaged, resolved)
        Mean rates of the impulses (control: sum of the three axes).
    efficiency : (averaged, resolved)
    offset_max_m : ndarray (3,)
        Resolved: largest |L - L_n| per axis over the window.
    """

    altitude_m: float
    duration_s: float
    descent_rate_m_s: tuple[float, float]
    compensation_thrust_N: tuple[float, float]
    main_thrust_N: tuple[float, float]
    control_force_N: tuple[float, float]
    efficiency: tuple[float, float]
    offset_max_m: np.ndarray
    resolved: CampaignResult

    def relative_differences(self) -> dict[str, float]:
        out = {}
        for name in ("descent_rate_m_s", "compensation_thrust_N", "main_thrust_N", "efficiency"):
            a, r = getattr(self, name)
            out[name] = (r - a) / abs(a) if a else math.nan
        return out


def run_windows(case: CampaignCase, altitudes_m, duration_s: float) -> list[WindowComparison]:
    """Resolved windows of ``duration_s`` starting at each altitude, against the averaged model over the same window.

    Both start from the same circular (or the case's eccentric) orbit at the altitude; the rates are
    the windows' mean rates (increments over the duration), so the altitude's drift within the window
    is the same for both.
    """
    out = []
    for h in altitudes_m:
        h = float(h)
        bc = case.budget
        if not (bc.end_altitude_m < h <= bc.start_altitude_m):
            raise InputError("windows_km", f"{h / 1e3:g} km is outside the descent",
                             "altitudes between end_altitude_km and start_altitude_km")
        avg = run_campaign(case, "averaged", altitude_m=h, duration_s=duration_s)
        res = run_campaign(case, "resolved", altitude_m=h, duration_s=duration_s)

        def rates(r):
            d = r.duration_s
            hh = r.history
            on = r.total("beam_on_s")
            return dict(descent=float((hh["semi_major_axis_m"][0] - hh["semi_major_axis_m"][-1]) / d),
                        comp=r.total("compensation_Ns") / d, main=r.total("main_Ns") / d,
                        ctl=sum(r.total(f"control_{k}_Ns") for k in "xyz") / d,
                        eta=r.total("efficiency_s") / on if on > 0 else math.nan)

        A, Rz = rates(avg), rates(res)
        hist = res.history
        out.append(WindowComparison(
            altitude_m=h, duration_s=res.duration_s,
            descent_rate_m_s=(A["descent"], Rz["descent"]),
            compensation_thrust_N=(A["comp"], Rz["comp"]),
            main_thrust_N=(A["main"], Rz["main"]),
            control_force_N=(A["ctl"], Rz["ctl"]),
            efficiency=(A["eta"], Rz["eta"]),
            offset_max_m=np.nanmax(hist["offset_max_m"][1:], axis=0),
            resolved=res,
        ))
    return out


def with_changes(case: CampaignCase, **changes) -> CampaignCase:
    """A copy of ``case`` with fields (or budget fields, prefixed ``budget__``) replaced."""
    b = {k[8:]: v for k, v in changes.items() if k.startswith("budget__")}
    rest = {k: v for k, v in changes.items() if not k.startswith("budget__")}
    if b:
        rest["budget"] = replace(case.budget, **b)
    return replace(case, **rest)
