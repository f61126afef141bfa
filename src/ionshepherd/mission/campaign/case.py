"""What a de-orbit campaign needs (:class:`CampaignCase`), its modes and statuses.

See :mod:`ionshepherd.mission.campaign` for the models.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ...beam.force.table import ForceTable, ForceTableSpec
from ...constants import J2_EARTH
from ...errors import InputError
from ...frames import basis_from_direction, orbital_frame
from ...orbit.gravity import J3_EARTH, J4_EARTH
from .. import budget as _budget
from .estimate import CampaignEstimator

__all__ = ["MODES", "IN_PLANE_CONTROLLERS", "GRAVITY_MODELS", "ACCUMULATORS", "CampaignCase", "with_changes",
           "solid_inertia_kg_m2", "PROPELLANT_WARNING_FRACTION", "STATUS_MAX_DURATION", "COMPLETE_STATUSES",
           "STATUS_NOT_ELLIPTIC", "STATUS_RISING", "STATUS_TANK_EMPTY", "STATUS_MASS_SPENT"]

MODES = ("averaged", "resolved")
IN_PLANE_CONTROLLERS = ("binomial", "lqr", "none")
#: Earth's gravity field: the central term only, with J2, or with J2, J3 and J4 (:mod:`ionshepherd.orbit.gravity`).
GRAVITY_MODELS = ("point", "J2", "J2-J4")

#: Accumulated quantities, the last entries of every state vector (both fidelities).  The shepherd's
#: mass is a state through them: m_s = m_s0 - sum_k I_k / (g0 Isp_k) over the thrusters' impulses
#: (main, compensation, control x/y/z), see :func:`shepherd_mass_kg`.
ACCUMULATORS = ("main_Ns", "compensation_Ns", "control_x_Ns", "control_y_Ns", "control_z_Ns", "unmet_Ns",
                "dv_beam_m_s", "dv_drag_m_s", "k_ac_s", "shadow_s", "beam_on_s", "efficiency_s", "dv_shepherd_m_s")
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
    mass_depletion : bool
        The shepherd's mass falls as its thrusters (beam, compensation, control) burn propellant at
        their specific impulses, and the current mass enters F_c, the control forces and the
        shepherd's acceleration (default).  False: the mass is held at ``budget.shepherd.mass_kg``
        (seed 000's and Bombardelli & Pelaez's assumption).  The debris' mass is constant either way.
    propellant_kg : float
        The shepherd's tank, shared by its thrusters, kg (default unlimited: only the shepherd's whole
        mass bounds it).  The campaign stops with :data:`STATUS_TANK_EMPTY` when it is spent (with
        ``mass_depletion = False`` too: the tank still empties).
    gravity : {"point", "J2", "J2-J4"}
        Earth's field (:mod:`ionshepherd.orbit.gravity`, harmonics about the equatorial radius
        6378.137 km whatever ``earth_radius_m`` the altitudes use).  Averaged model: J2's secular node
        and perigee rates (:func:`~ionshepherd.orbit.gravity.j2_secular_rates`), with "J2-J4" also the
        orbit average of J3's and J4's acceleration in the Gauss equations.  Resolved model: the full
        zonal acceleration on both bodies, the relative motion feeling their difference exactly.
    estimator : CampaignEstimator or None
        The force the resolved model's compensation and lateral feed-forward use
        (:mod:`~ionshepherd.mission.campaign.estimate`: truth, camera, nominal, filtered); None: the
        mean efficiency along the line of sight (as "nominal" without the lateral feed-forward).  The
        debris always feels the true force.  The averaged model keeps the formation perfectly and
        ignores it.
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
    mass_depletion: bool = True
    propellant_kg: float = math.inf
    gravity: str = "point"
    estimator: CampaignEstimator | None = None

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
        if self.gravity not in GRAVITY_MODELS:
            raise InputError("gravity", f"got {self.gravity!r}", " or ".join(map(repr, GRAVITY_MODELS)))
        e = self.estimator
        if e is not None and not isinstance(e, CampaignEstimator):
            raise InputError("estimator", f"got {type(e).__name__}", "an ionshepherd.mission.campaign.CampaignEstimator")
        if e is not None and e.uses_camera and self.force_table is None:
            raise InputError("estimator", f"{e.kind!r} photographs the target but the case has no force table",
                             "a force_table (a [target] and [beam]), or estimator 'truth' / 'nominal'")
        p = self.propellant_kg
        if isinstance(p, bool) or not isinstance(p, (int, float)) or math.isnan(p) or not p > 0:
            raise InputError("propellant_kg", f"got {p!r}", "a positive propellant mass in kg (omit it: unlimited)")
        if math.isfinite(p) and not p < b.shepherd.mass_kg:
            raise InputError("propellant_kg", f"{p:g} kg is not less than the shepherd's {b.shepherd.mass_kg:g} kg",
                             "a tank lighter than the whole shepherd ([shepherd] mass_kg includes it)")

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
    def filtered(self) -> bool:
        """Whether the state carries the filtered estimate (three states before the accumulators)."""
        return self.estimator is not None and self.estimator.filtered

    @property
    def attitude_resolved(self) -> bool:
        return self.force_table is not None and self.attitude == "free"

    @property
    def zonal_coefficients(self) -> tuple[float, float, float] | None:
        """(J2, J3, J4) of :attr:`gravity`, or None for a point mass."""
        if self.gravity == "point":
            return None
        if self.gravity == "J2":
            return (J2_EARTH, 0.0, 0.0)
        return (J2_EARTH, J3_EARTH, J4_EARTH)

    @property
    def tank_status(self) -> str:
        """The status of a campaign that ran out of :attr:`tank_kg`."""
        return STATUS_TANK_EMPTY if math.isfinite(self.propellant_kg) else STATUS_MASS_SPENT

    @property
    def tank_kg(self) -> float:
        """Propellant the shepherd can burn, kg: :attr:`propellant_kg`, or its whole mass when unlimited."""
        return float(min(self.propellant_kg, self.budget.shepherd.mass_kg))

    @property
    def propellant_per_impulse(self) -> tuple[float, float, float]:
        """1 / (g0 Isp) of the main, compensation and control thrusters, kg/(N s) (Tsiolkovsky's mass flow F / (g0 Isp))."""
        bc = self.budget
        g0 = bc.constants.g0_m_s2
        return (1.0 / (self.main_isp_s * g0), 1.0 / (bc.compensation_isp_s * g0), 1.0 / (bc.control_isp_s * g0))


def propellant_used_kg(case: CampaignCase, acc) -> float:
    """Propellant burnt so far, kg, from the accumulators ``acc`` (the state's last entries): sum_k I_k / (g0 Isp_k)."""
    cm, cc, cq = case.propellant_per_impulse
    return cm * acc[0] + cc * acc[1] + cq * (acc[2] + acc[3] + acc[4])


def shepherd_mass_kg(case: CampaignCase, acc) -> float:
    """The shepherd's current mass, kg: m_s0 minus the propellant burnt (with ``mass_depletion``), else m_s0.

    Kept above 1e-6 m_s0 (a tank event stops the campaign well before), so no evaluation divides by zero.
    """
    m0 = case.budget.shepherd.mass_kg
    if not case.mass_depletion:
        return m0
    return max(m0 - propellant_used_kg(case, acc), 1e-6 * m0)


PROPELLANT_WARNING_FRACTION = 0.10
#: Status of a campaign that ran out of time above its end altitude.
STATUS_MAX_DURATION = "stopped: max_duration_s reached before the end altitude"
#: Statuses of a campaign that reached its end (the end altitude, or a window's requested duration).
COMPLETE_STATUSES = ("final altitude reached", "duration reached")
#: Status of a campaign whose debris orbit stopped being an ellipse.
STATUS_NOT_ELLIPTIC = "stopped: the debris' orbit is no longer elliptic (e >= 1)"
#: Status of a campaign whose altitude rose above its start (the beam does not brake the debris).
STATUS_RISING = "stopped: the altitude rose above the start (the beam does not brake the debris)"
#: Status of a campaign whose shepherd burnt all its propellant (``propellant_kg``) before the end.
STATUS_TANK_EMPTY = "stopped: the shepherd's tank is empty (propellant_kg spent) before the end altitude"
#: Without ``propellant_kg`` the tank is the shepherd's whole mass: burnt before the end altitude, the
#: beam is not lowering the orbit as it should (a beam across the track, a target out of the beam).
STATUS_MASS_SPENT = ("stopped: the shepherd burnt its whole mass before the end altitude (no propellant_kg "
                     "given): the beam does not lower the orbit here; check nominal_position_m and the target")
#: How far above its start the altitude may rise (osculating oscillations) before the campaign stops, m.
_RISE_TOLERANCE_M = 1000.0



def initial_body_to_eci(case: CampaignCase, r, v) -> np.ndarray:
    """C_bi at t = 0 = C_lvlh->eci C_thruster->lvlh C_body->thruster."""
    L = orbital_frame(r, v)  # rows: lvlh axes in eci  => eci = L.T @ lvlh
    Rt = basis_from_direction(case.beam_direction)  # rows: thruster axes in lvlh => lvlh = Rt.T @ thr
    return L.T @ Rt.T @ case.initial_attitude


def with_changes(case: CampaignCase, **changes) -> CampaignCase:
    """A copy of ``case`` with fields (or budget fields, prefixed ``budget__``) replaced."""
    b = {k[8:]: v for k, v in changes.items() if k.startswith("budget__")}
    rest = {k: v for k, v in changes.items() if not k.startswith("budget__")}
    if b:
        rest["budget"] = replace(case.budget, **b)
    return replace(case, **rest)


def solid_inertia_kg_m2(target, mass_kg: float) -> np.ndarray:
    """Inertia tensor about the centre of mass (body axes) of the target as a uniform solid of ``mass_kg``.

    Uses trimesh's mass properties of the closed mesh (density 1, so inertia scales with mass/volume).
    """
    if not getattr(target, "closed", True):
        raise InputError("debris_inertia_kg_m2", f"target {target.name!r} is an open surface, it has no volume",
                         "give [campaign] debris_inertia_kg_m2 = [Ixx, Iyy, Izz]")
    tm = target.to_trimesh()
    vol = float(tm.volume)
    if not vol > 0:
        raise InputError("debris_inertia_kg_m2", "the target mesh has no positive volume",
                         "give [campaign] debris_inertia_kg_m2 = [Ixx, Iyy, Izz]")
    inertia = np.asarray(tm.moment_inertia, dtype=float) * (mass_kg / vol)
    return 0.5 * (inertia + inertia.T)
