"""Simulation of the shepherd-debris pair: the linearised model and an independent nonlinear check.

:func:`simulate` integrates seed 000's relative equations (1)-(3) (with the corrected -2kx, see
:mod:`ionshepherd.orbit.relative`) under the differential drag of eq. (4), the beam force on the
debris, the main and compensation thrusters on the shepherd and a feedback law
(:mod:`ionshepherd.orbit.control`), with scipy's ``solve_ivp`` (DOP853 by default).  The state is
[x, y, z, x', y', z', nu]: the debris' position and velocity in the shepherd's orbital frame and the
reference orbit's true anomaly.

:func:`simulate_inertial` propagates both bodies with the full equations in an Earth-centred inertial
frame (two-body gravity of each body, drag relative to the co-rotating atmosphere computed as
v - w_e K x R, the same thrusters and control, evaluated in the shepherd's actual orbital frame) and
returns the relative motion in that frame, so the two can be compared (:func:`compare_linear_nonlinear`).

Forces (all constant in the orbital frame unless stated)
---------------------------------------------------------
on the debris : the beam force, either the constant ``beam_force_N`` or a :class:`BeamForceField`
    (the force methods of :mod:`ionshepherd.beam.force` on a target in the plume, at the nominal
    position or following the debris' position through a precomputed table), and its drag;
on the shepherd : the main thruster's reaction ``main_thrust_force_N`` (default minus the beam force,
    i.e. the whole thrust is transferred; with a :class:`BeamForceField`, minus the beam's whole
    momentum flux along the beam axis, whatever part of it the debris intercepts), the compensation
    thruster (along -y, the value that makes
    the nominal transverse accelerations equal, limited to [-max, 0]: seed 000's F_c), its drag (the
    area includes the compensator: S^s = S^sc + k_ac S^a) and the control force F = -m^s u,
    saturated per axis.

Validity
--------
The linearised equations drop terms of relative size |L|/r.  :func:`simulate` refuses an initial
position with |L|/r > :data:`MAX_LINEARISATION_SCALE` and stops a run (event ``"linearisation"``)
when the debris gets that far (see :data:`MAX_LINEARISATION_SCALE` for the argument).

Nothing here reads files or prints.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np
from scipy.integrate import solve_ivp

from ..constants import EARTH_ROTATION_RATE_RAD_S, SEED000_EARTH_RADIUS_M
from ..errors import InputError
from .control import BinomialInPlane, BinomialOutOfPlane, LqrInPlane, compensation_force_y_N
from .relative import BallisticBody, ReferenceOrbit, density_function

__all__ = [
    "MAX_LINEARISATION_SCALE",
    "PairModel",
    "Controller",
    "SimulationSettings",
    "SimulationResult",
    "InertialResult",
    "LinearisationCheck",
    "simulate",
    "check_linearisation",
    "simulate_inertial",
    "compare_linear_nonlinear",
    "out_of_plane_disturbance_m_s2",
    "out_of_plane_harmonic_amplitude_m_s2",
]


#: Largest |L|/r the linearised model accepts (L the debris' position relative to the shepherd, r the
#: reference orbit's perigee radius, its smallest).  Linearising the gravity difference drops terms
#: of relative size (3/2)|L|/r: at 1e-3 (6.7 km at 340 km) the gravity terms are wrong by 0.15%, and the largest dropped
#: term, the radial (3/2) k |L|^2 / r, drifts an uncontrolled pair along track by 6 pi |L|^2 / r per
#: orbit, 1.9% of |L| per orbit.  Beyond that the numbers would describe another motion than the one
#: flown (at |L|/r = 0.15, as for an initial offset of 1e6 m, the "linear" result is meaningless), so
#: the initial state is refused and a run stops (event "linearisation") when the debris gets there.
#: The seed's pair (20 m at 6711 km) sits at 3e-6.
MAX_LINEARISATION_SCALE = 1e-3


def _vec3(name: str, value, *, allow_inf: bool = False) -> tuple[float, float, float]:
    arr = np.asarray(value, dtype=float)
    if arr.shape == ():
        arr = np.full(3, float(arr))
    if arr.shape != (3,):
        raise InputError(name, f"got shape {arr.shape}", "three numbers [x, y, z] in the orbital frame")
    ok = ~np.isnan(arr) if allow_inf else np.isfinite(arr)
    if not np.all(ok):
        raise InputError(name, f"got {arr.tolist()}", "finite numbers")
    return tuple(float(v) for v in arr)  # type: ignore[return-value]


#: What the simulator asks of a beam-force field (:class:`ionshepherd.mission.beam_field.BeamForceField`
#: provides it; the orbit layer knows nothing of the plume or the target).
_FIELD_PROTOCOL = ("nominal_position_m", "nominal_force_N", "main_thrust_force_N", "follows_position", "force_N",
                   "inside_table")


@dataclass(frozen=True)
class PairModel:
    """Everything physical about the pair: orbit, bodies, atmosphere, beam and thrusters.

    Parameters
    ----------
    orbit : ReferenceOrbit
        The shepherd's Keplerian reference orbit.
    shepherd, debris : BallisticBody
        Masses and aerodynamic properties; the shepherd's area includes the deployed compensator.
    atmosphere : object or callable
        An atmosphere model with ``density_kg_m3(altitude_m)`` or a plain callable.
    earth_radius_m : float
        Sphere the altitudes are measured from (default 6371 km, seed 000's).
    earth_rotation_rate_rad_s : float
        Rotation rate of the atmosphere, rad/s.
    beam_force_N : sequence of 3 floats, optional
        Constant force of the ion beam on the debris, orbital frame, N (seed 000: the whole main
        thrust along the line to the debris; default [0, -0.031, 0] for a debris behind the
        shepherd).  Not with ``beam_force_field``, which sets it to the field's nominal force.
    main_thrust_force_N : sequence of 3 floats, optional
        Reaction of the main thruster on the shepherd, N (default: minus ``beam_force_N``; with a
        field, minus the beam's momentum flux along the beam axis).
    beam_force_field : BeamForceField, optional
        The beam force from a force method of the plume (:class:`BeamForceField`), at the nominal
        position or following the debris; its ``nominal_position_m`` must be this model's.
    nominal_position_m : sequence of 3 floats
        The debris' nominal position relative to the shepherd, m (default [0, -20, 0]).
    compensation : bool
        Fly the compensation thruster (seed 000's in-plane compensation; default True).
    compensation_max_thrust_N : float
        Its maximum thrust T_epc, N (default unlimited).
    compensator_area_m2 : float
        The part of the shepherd's area that is the compensator's plates as deployed (k_ac S_a), m^2
        (default 0).  Turning them towards the flow can give back up to their whole drag, so the
        compensation force can also be positive (seed 000's regulation of k_ac once the thruster is off).
    """

    orbit: ReferenceOrbit
    shepherd: BallisticBody
    debris: BallisticBody
    atmosphere: Any
    earth_radius_m: float = SEED000_EARTH_RADIUS_M
    earth_rotation_rate_rad_s: float = EARTH_ROTATION_RATE_RAD_S
    beam_force_N: Sequence[float] | None = None
    main_thrust_force_N: Sequence[float] | None = None
    nominal_position_m: Sequence[float] = (0.0, -20.0, 0.0)
    compensation: bool = True
    compensation_max_thrust_N: float = math.inf
    compensator_area_m2: float = 0.0
    beam_force_field: Any = None

    def __post_init__(self):
        if not (0.0 <= self.compensator_area_m2 <= self.shepherd.area_m2):
            raise InputError("compensator_area_m2", f"got {self.compensator_area_m2!r}",
                             f"between 0 and the shepherd's area ({self.shepherd.area_m2:g} m^2)")
        object.__setattr__(self, "nominal_position_m", _vec3("nominal_position_m", self.nominal_position_m))
        fld = self.beam_force_field
        main = self.main_thrust_force_N
        if fld is not None:
            missing = [a for a in _FIELD_PROTOCOL if not hasattr(fld, a)]
            if missing:
                raise InputError("beam_force_field", f"got {type(fld).__name__} (no {', '.join(missing)})",
                                 "an ionshepherd.mission.beam_field.BeamForceField or None")
            if self.beam_force_N is not None:
                raise InputError("beam_force_N", "given together with beam_force_field",
                                 "one of them: a constant force, or the field")
            if not np.allclose(fld.nominal_position_m, self.nominal_position_m, rtol=0, atol=1e-12):
                raise InputError("beam_force_field", f"built for L_n = {list(fld.nominal_position_m)}, the model's is "
                                 f"{list(self.nominal_position_m)}", "the same nominal_position_m for both")
            object.__setattr__(self, "beam_force_N", _vec3("beam_force_N", fld.nominal_force_N))
            if main is None:
                main = fld.main_thrust_force_N
        else:
            beam = (0.0, -0.031, 0.0) if self.beam_force_N is None else self.beam_force_N
            object.__setattr__(self, "beam_force_N", _vec3("beam_force_N", beam))
        main = tuple(-f for f in self.beam_force_N) if main is None else _vec3("main_thrust_force_N", main)
        object.__setattr__(self, "main_thrust_force_N", main)
        if not (self.compensation_max_thrust_N > 0):
            raise InputError("compensation_max_thrust_N", f"got {self.compensation_max_thrust_N!r}",
                             "a positive thrust in N (or inf for no limit)")
        density_function(self.atmosphere)  # validates the model

    @property
    def beam_direction(self) -> np.ndarray:
        """Unit vector of the beam axis: from the shepherd to the nominal debris position."""
        L = np.asarray(self.nominal_position_m)
        n = np.linalg.norm(L)
        if n == 0:
            raise InputError("nominal_position_m", "is [0, 0, 0]", "the debris' nominal position, away from the shepherd")
        return L / n


@dataclass(frozen=True)
class Controller:
    """The feedback part of the control and its implementation limits.

    Parameters
    ----------
    out_of_plane : BinomialOutOfPlane or None
        Seed 000's eq. (7), or None (no out-of-plane control: the seed's figures 9, 11, 13).
    in_plane : BinomialInPlane, LqrInPlane or None
        An in-plane position law, or None (the seed: compensation only).
    max_force_N : float or 3 floats
        Thrust limit of the control force on the shepherd per axis, N (default unlimited).
    update_interval_s : float
        0 (default) for continuous control; otherwise the control is computed every this many
        seconds and held constant in between (zero-order hold).
    name : str
        Label for reports.
    """

    out_of_plane: BinomialOutOfPlane | None = None
    in_plane: BinomialInPlane | LqrInPlane | None = None
    max_force_N: Any = math.inf
    update_interval_s: float = 0.0
    name: str = ""

    def __post_init__(self):
        lim = _vec3("max_force_N", self.max_force_N, allow_inf=True)
        if any(v <= 0 for v in lim):
            raise InputError("max_force_N", f"got {list(lim)}", "positive thrust limits in N (inf for none)")
        object.__setattr__(self, "max_force_N", lim)
        if not (math.isfinite(self.update_interval_s) and self.update_interval_s >= 0):
            raise InputError("update_interval_s", f"got {self.update_interval_s!r}",
                             "0 for continuous control or a positive interval in s")

    @property
    def active(self) -> bool:
        return self.out_of_plane is not None or self.in_plane is not None


@dataclass(frozen=True)
class SimulationSettings:
    """How to integrate.

    Parameters
    ----------
    duration_s : float
        Simulated time, s.
    initial_offset_m : 3 floats
        Initial L - L_nominal, m.
    initial_velocity_m_s : 3 floats
        Initial L' (rotating frame), m/s.
    initial_true_anomaly_rad : float
        nu at t = 0 (argument of latitude = argument of perigee + nu).
    rtol, atol : float
        solve_ivp tolerances (atol in m and m/s).
    method : str
        solve_ivp method (default "DOP853").
    samples_per_period : int
        Output samples per orbital period (the impulse is integrated on them by the trapezoid rule;
        400 gives 1e-5 relative).
    box_half_size_m : 3 floats or None
        Stop when |L_i - L_nominal,i| exceeds this on any axis.
    beam_half_angle_rad : float or None
        Stop when the debris leaves the cone of this half-angle about the beam axis (apex at the
        shepherd).
    """

    duration_s: float
    initial_offset_m: Sequence[float] = (0.0, 0.0, 0.0)
    initial_velocity_m_s: Sequence[float] = (0.0, 0.0, 0.0)
    initial_true_anomaly_rad: float = 0.0
    rtol: float = 1e-9
    atol: float = 1e-10
    method: str = "DOP853"
    samples_per_period: int = 400
    box_half_size_m: Sequence[float] | None = None
    beam_half_angle_rad: float | None = None

    def __post_init__(self):
        if not (math.isfinite(self.duration_s) and self.duration_s > 0):
            raise InputError("duration_s", f"got {self.duration_s!r}", "a positive duration in s")
        object.__setattr__(self, "initial_offset_m", _vec3("initial_offset_m", self.initial_offset_m))
        object.__setattr__(self, "initial_velocity_m_s", _vec3("initial_velocity_m_s", self.initial_velocity_m_s))
        for name in ("rtol", "atol"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise InputError(name, f"got {v!r}", "a positive tolerance")
        if not (isinstance(self.samples_per_period, int) and self.samples_per_period >= 8):
            raise InputError("samples_per_period", f"got {self.samples_per_period!r}", "an integer >= 8")
        if self.box_half_size_m is not None:
            box = _vec3("box_half_size_m", self.box_half_size_m, allow_inf=True)
            if any(v <= 0 for v in box):
                raise InputError("box_half_size_m", f"got {list(box)}", "positive half-sizes in m")
            object.__setattr__(self, "box_half_size_m", box)
        if self.beam_half_angle_rad is not None and not (0 < self.beam_half_angle_rad < math.pi / 2):
            raise InputError("beam_half_angle_rad", f"got {self.beam_half_angle_rad!r}", "an angle in (0, pi/2) rad")


@dataclass
class SimulationResult:
    """What :func:`simulate` returns.

    Attributes
    ----------
    times_s : ndarray (N,)
    states : ndarray (N, 6)
        [x, y, z, x', y', z'] of the debris relative to the shepherd, m and m/s.
    true_anomaly_rad : ndarray (N,)
    control_force_N : ndarray (N, 3)
        Feedback control force on the shepherd, orbital frame (the held value under zero-order hold).
    compensation_force_N : ndarray (N, 3)
        Compensation thruster force on the shepherd.
    disturbance_m_s2 : ndarray (N, 3)
        Differential drag acceleration a_D (seed 000, eq. (4)) along the trajectory.
    beam_force_N : ndarray (N, 3)
        The beam's force on the debris along the trajectory, orbital frame (constant unless a
        :class:`BeamForceField` follows the position).
    main_thrust_force_N : ndarray (3,)
    nominal_position_m : ndarray (3,)
    period_s : float
        Orbital period of the reference orbit.
    control_impulse_Ns : ndarray (3,)
        Integral of |F_i| over the run, per axis.
    compensation_impulse_Ns, main_thruster_impulse_Ns : float
        Integral of the compensation thruster's thrust (the negative part of the compensation force;
        the positive part is drag given back by the plates and costs no propellant), and of the main
        thruster's.
    impulse_per_orbit_Ns : ndarray (n_orbits, 3)
        Control impulse per axis in each complete orbit.
    steady_amplitude_m : ndarray (3,)
        Half the peak-to-peak excursion of L - L_nominal per axis over the last complete period.
    event : str or None
        "box" or "beam" if the run stopped because the debris left the box or the beam,
        "linearisation" if |L|/r reached :data:`MAX_LINEARISATION_SCALE`, "force_table" if it left
        the :class:`BeamForceField`'s table.
    event_time_s : float or None
    status, message, nfev
        From the integrator.
    """

    times_s: np.ndarray
    states: np.ndarray
    true_anomaly_rad: np.ndarray
    control_force_N: np.ndarray
    compensation_force_N: np.ndarray
    disturbance_m_s2: np.ndarray
    main_thrust_force_N: np.ndarray
    nominal_position_m: np.ndarray
    period_s: float
    control_impulse_Ns: np.ndarray
    compensation_impulse_Ns: float
    main_thruster_impulse_Ns: float
    impulse_per_orbit_Ns: np.ndarray
    steady_amplitude_m: np.ndarray
    event: str | None = None
    event_time_s: float | None = None
    status: int = 0
    message: str = ""
    nfev: int = 0
    beam_force_N: np.ndarray | None = None

    @property
    def offsets_m(self) -> np.ndarray:
        """L - L_nominal, (N, 3), m."""
        return self.states[:, :3] - self.nominal_position_m

    @property
    def total_impulse_Ns(self) -> float:
        """Control impulse on all axes plus the compensation thruster's, N s (the main thruster excluded)."""
        return float(np.sum(self.control_impulse_Ns) + self.compensation_impulse_Ns)

    @property
    def last_orbit_impulse_Ns(self) -> np.ndarray:
        """Control impulse per axis in the last complete orbit (NaN if none completed)."""
        if len(self.impulse_per_orbit_Ns) == 0:
            return np.full(3, np.nan)
        return self.impulse_per_orbit_Ns[-1]

    def peak_per_orbit_m(self, axis: int = 2) -> np.ndarray:
        """Largest |L_i - L_nominal,i| in each complete orbit, m."""
        n = len(self.impulse_per_orbit_Ns)
        off = np.abs(self.offsets_m[:, axis])
        return np.array([off[(self.times_s >= j * self.period_s - 1e-9) &
                             (self.times_s <= (j + 1) * self.period_s + 1e-9)].max() for j in range(n)])

    def as_dict(self, series: bool = False) -> dict[str, Any]:
        """Plain-JSON summary; the time series too when ``series``."""
        d: dict[str, Any] = {
            "period_s": self.period_s,
            "duration_s": float(self.times_s[-1]),
            "orbits_completed": int(len(self.impulse_per_orbit_Ns)),
            "steady_amplitude_m": [float(v) for v in self.steady_amplitude_m],
            "impulse_per_orbit_Ns": [float(v) for v in self.last_orbit_impulse_Ns],
            "impulse_per_orbit_each_orbit_Ns": self.impulse_per_orbit_Ns.tolist(),
            "control_impulse_Ns": [float(v) for v in self.control_impulse_Ns],
            "compensation_impulse_Ns": float(self.compensation_impulse_Ns),
            "main_thruster_impulse_Ns": float(self.main_thruster_impulse_Ns),
            "total_impulse_Ns": self.total_impulse_Ns,
            "event": self.event,
            "event_time_s": self.event_time_s,
            "integrator": {"status": self.status, "message": self.message, "nfev": self.nfev},
        }
        for k, v in list(d.items()):
            if isinstance(v, float) and not math.isfinite(v):
                d[k] = None
        d["steady_amplitude_m"] = [v if math.isfinite(v) else None for v in d["steady_amplitude_m"]]
        d["impulse_per_orbit_Ns"] = [v if math.isfinite(v) else None for v in d["impulse_per_orbit_Ns"]]
        if series:
            d["series"] = {
                "time_s": self.times_s.tolist(),
                "position_m": self.states[:, :3].tolist(),
                "velocity_m_s": self.states[:, 3:].tolist(),
                "control_force_N": self.control_force_N.tolist(),
                "compensation_force_N": self.compensation_force_N.tolist(),
                "disturbance_m_s2": self.disturbance_m_s2.tolist(),
            }
            if self.beam_force_N is not None:
                d["series"]["beam_force_N"] = self.beam_force_N.tolist()
        return d


# --------------------------------------------------------------------------------------------------
# the right-hand side, written once for floats (inside the integrator) and arrays (afterwards)
# --------------------------------------------------------------------------------------------------


def _sat(v, lim):
    if lim == math.inf:
        return v
    if isinstance(v, np.ndarray):
        return np.clip(v, -lim, lim)
    return -lim if v < -lim else (lim if v > lim else v)


class _Core:
    """Closure over a model and a controller: forces and accelerations of the linearised model."""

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
        self.bs = 0.5 * model.shepherd.drag_coefficient * model.shepherd.area_m2
        self.bd = 0.5 * model.debris.drag_coefficient * model.debris.area_m2
        self.bac = 0.5 * model.shepherd.drag_coefficient * model.compensator_area_m2
        self.Fb = model.beam_force_N
        self.Fm = model.main_thrust_force_N
        self.Ln = model.nominal_position_m
        fld = model.beam_force_field
        self.field = fld if fld is not None and fld.follows_position else None
        self.dens_scalar = density_function(model.atmosphere)
        fn = getattr(model.atmosphere, "density_kg_m3", model.atmosphere)
        self.dens_array = lambda h: np.asarray(fn(h), dtype=float) * np.ones_like(h)

    def evaluate(self, x, y, z, vx, vy, vz, nu, held=None):
        """Accelerations, control force, compensation force and disturbance at one state (or arrays)."""
        arr = isinstance(nu, np.ndarray)
        xp = np if arr else math
        dens = self.dens_array if arr else self.dens_scalar
        e, n_p = self.e, self.n_p
        c, s = xp.cos(nu), xp.sin(nu)
        q = 1.0 + e * c
        r = self.p / q
        w = n_p * q * q
        wd = -2.0 * e * n_p * s * q * w
        rd = self.sq * e * s
        k = self.mu / (r * r * r)
        th = self.argp + nu
        cth, sth = xp.cos(th), xp.sin(th)
        wrel = w - self.we * self.ci
        wc = self.we * cth * self.si
        ws = self.we * sth * self.si
        # shepherd: V_a^s and drag force
        vsx, vsy, vsz = rd, r * wrel, r * wc
        qs = dens(r - self.Re) * (vsx * vsx + vsy * vsy + vsz * vsz) ** 0.5
        fs = self.bs * qs
        Dsx, Dsy, Dsz = -fs * vsx, -fs * vsy, -fs * vsz
        # debris: V_a^d and drag force
        vdx = vx + rd - y * wrel - z * wc
        vdy = vy + (r + x) * wrel + z * ws
        vdz = vz + (r + x) * wc - y * ws
        rx = r + x
        fd = self.bd * dens((rx * rx + y * y + z * z) ** 0.5 - self.Re) * (vdx * vdx + vdy * vdy + vdz * vdz) ** 0.5
        Ddx, Ddy, Ddz = -fd * vdx, -fd * vdy, -fd * vdz
        md, ms = self.md, self.ms
        # compensation thruster (feed-forward at the nominal position)
        if self.model.compensation:
            xn, yn, zn = self.Ln
            vnx = rd - yn * wrel - zn * wc
            vny = (r + xn) * wrel + zn * ws
            vnz = (r + xn) * wc - yn * ws
            rn = r + xn
            fn = self.bd * dens((rn * rn + yn * yn + zn * zn) ** 0.5 - self.Re) * (vnx * vnx + vny * vny + vnz * vnz) ** 0.5
            Fcy = compensation_force_y_N(self.Fb[1], -fn * vny, self.Fm[1], Dsy, ms, md,
                                         self.model.compensation_max_thrust_N, self.bac * qs * vsy)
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
        ax = 2.0 * w * vy + wd * y + (w * w + 2.0 * k) * x + (Fbx + Ddx) / md - (Fmx + Dsx + Fx) / ms
        ay = -2.0 * w * vx - wd * x + (w * w - k) * y + (Fby + Ddy) / md - (Fmy + Dsy + Fcy + Fy) / ms
        az = -k * z + (Fbz + Ddz) / md - (Fmz + Dsz + Fz) / ms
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
        return _sat(-ms * ux, lx), _sat(-ms * uy, ly), _sat(-ms * uz, lz)

    def rhs(self, held=None) -> Callable:
        ev = self.evaluate

        def f(t, s):
            x, y, z, vx, vy, vz, nu = s.tolist()
            (ax, ay, az, w), *_ = ev(x, y, z, vx, vy, vz, nu, held)
            return [vx, vy, vz, ax, ay, az, w]

        return f


def check_linearisation(model: PairModel, settings: SimulationSettings) -> float:
    """|L_0| / r_p of the initial position (r_p the perigee radius); InputError above MAX_LINEARISATION_SCALE.

    The error names ``nominal_position_m`` when the nominal position alone is too far, otherwise
    ``initial_offset_m`` (see :data:`MAX_LINEARISATION_SCALE` for why 1e-3).
    """
    rp = model.orbit.semi_major_axis_m * (1.0 - model.orbit.eccentricity)
    lmax = MAX_LINEARISATION_SCALE * rp
    Ln = np.asarray(model.nominal_position_m)
    if np.linalg.norm(Ln) > lmax:
        raise InputError("nominal_position_m", f"|L_n| = {np.linalg.norm(Ln):.6g} m is {np.linalg.norm(Ln) / rp:.3g} of "
                         f"the orbit radius, beyond the linearised model's {MAX_LINEARISATION_SCALE:g}",
                         f"a separation below {lmax:.6g} m (or a nonlinear propagation: simulate_inertial)")
    L0 = Ln + np.asarray(settings.initial_offset_m)
    scale = float(np.linalg.norm(L0) / rp)
    if scale > MAX_LINEARISATION_SCALE:
        raise InputError("initial_offset_m", f"puts the debris at |L| = {np.linalg.norm(L0):.6g} m, {scale:.3g} of the "
                         f"orbit radius, beyond the linearised model's {MAX_LINEARISATION_SCALE:g}",
                         f"an offset with |L_n + offset| below {lmax:.6g} m")
    return scale


def _linearisation_limit_m(model: PairModel) -> float:
    return MAX_LINEARISATION_SCALE * model.orbit.semi_major_axis_m * (1.0 - model.orbit.eccentricity)


def _events(model: PairModel, settings: SimulationSettings, linearisation: bool = True) -> list:
    evs = []
    Ln = np.asarray(model.nominal_position_m)
    if linearisation:
        lmax = _linearisation_limit_m(model)

        def linearisation_event(t, s):
            return lmax - math.sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2])

        linearisation_event.terminal, linearisation_event.direction = True, -1
        linearisation_event.label = "linearisation"
        evs.append(linearisation_event)
    fld = model.beam_force_field
    if fld is not None and fld.follows_position:
        def table_event(t, s):
            return fld.inside_table(s[0], s[1], s[2])

        table_event.terminal, table_event.direction = True, -1
        table_event.label = "force_table"
        evs.append(table_event)
    if settings.box_half_size_m is not None:
        box = settings.box_half_size_m

        def box_event(t, s):
            return min(box[0] - abs(s[0] - Ln[0]), box[1] - abs(s[1] - Ln[1]), box[2] - abs(s[2] - Ln[2]))

        box_event.terminal, box_event.direction = True, -1
        box_event.label = "box"
        evs.append(box_event)
    if settings.beam_half_angle_rad is not None:
        axis = model.beam_direction
        cos_lim = math.cos(settings.beam_half_angle_rad)

        def beam_event(t, s):
            n = math.sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2])
            return (s[0] * axis[0] + s[1] * axis[1] + s[2] * axis[2]) - cos_lim * n

        beam_event.terminal, beam_event.direction = True, -1
        beam_event.label = "beam"
        evs.append(beam_event)
    return evs


def _peak_half_range(t: np.ndarray, v: np.ndarray) -> float:
    """Half of (max - min) of a sampled signal, each extreme refined by a parabola through 3 samples."""
    def extreme(sign):
        i = int(np.argmax(sign * v))
        if 0 < i < len(v) - 1:
            a, b, c = sign * v[i - 1], sign * v[i], sign * v[i + 1]
            den = a - 2 * b + c
            if den < 0:
                return sign * (b - 0.125 * (a - c) ** 2 / den)
        return v[i]

    if len(v) < 3:
        return float("nan")
    return 0.5 * float(extreme(1.0) - extreme(-1.0))


def simulate(model: PairModel, controller: Controller, settings: SimulationSettings,
             progress: Callable[[float], None] | None = None) -> SimulationResult:
    """Integrate the linearised relative motion (seed 000, eqs. (1)-(4) with control (7)).

    Parameters
    ----------
    model : PairModel
    controller : Controller
    settings : SimulationSettings
    progress : callable, optional
        Called with the fraction done (0-1) after each orbit (or each control update).

    Returns
    -------
    SimulationResult
    """
    core = _Core(model, controller)
    P = model.orbit.period_s
    T = settings.duration_s
    spp = settings.samples_per_period
    dt = P / spp
    n = int(math.floor(T / dt + 1e-9))
    grid = np.arange(n + 1) * dt
    if T - grid[-1] > 1e-9 * dt:
        grid = np.append(grid, T)
    Ln = np.asarray(model.nominal_position_m)
    s0 = np.concatenate([Ln + np.asarray(settings.initial_offset_m), np.asarray(settings.initial_velocity_m_s),
                         [settings.initial_true_anomaly_rad]])
    check_linearisation(model, settings)
    # the linearisation limit is watched on the samples of each segment and, only when a segment
    # crosses it, that segment is integrated again with the limit as an event (events do not change
    # the steps, so the path is the same; a permanent event would cost 8% of the speed)
    events = _events(model, settings, linearisation=False)
    events_lin = _events(model, settings)
    lmax2 = _linearisation_limit_m(model) ** 2
    zoh = controller.update_interval_s > 0 and controller.active
    seg = controller.update_interval_s if zoh else P
    bounds = list(np.arange(0.0, T, seg)) + [T]
    if len(bounds) > 2 and bounds[-1] - bounds[-2] < 1e-9 * seg:
        bounds.pop(-2)

    ts, ys = [np.array([0.0])], [s0[None, :]]
    held_segments: list[tuple[float, float, tuple]] = []
    nfev, status, message, event, t_event = 0, 0, "", None, None
    state = s0
    held = None
    for a, b in zip(bounds[:-1], bounds[1:]):
        if zoh:
            x, y, z, vx, vy, vz, nu = state.tolist()
            fs = core.evaluate(x, y, z, vx, vy, vz, nu)
            held = core.feedback(x, y, z, vx, vy, vz, fs[0][3], *_rates(core, nu))
            held_segments.append((a, b, held))
        tol = 1e-12 * P
        t_eval = np.append(grid[(grid > a + tol) & (grid < b - tol)], b)
        used = events
        sol = solve_ivp(core.rhs(held), (a, b), state, method=settings.method, rtol=settings.rtol,
                        atol=settings.atol, t_eval=t_eval, events=events or None)
        if sol.status == 0 and len(sol.t) and float(np.max(np.sum(sol.y[:3] ** 2, axis=0))) > lmax2:
            nfev += sol.nfev
            used = events_lin
            sol = solve_ivp(core.rhs(held), (a, b), state, method=settings.method, rtol=settings.rtol,
                            atol=settings.atol, t_eval=t_eval, events=used)
        nfev += sol.nfev
        status, message = sol.status, sol.message
        if sol.status < 0:
            raise InputError("simulation", f"the integrator failed at t = {sol.t[-1] if len(sol.t) else a:g} s: "
                             f"{sol.message}", "check the scenario values, or loosen rtol/atol")
        ts.append(sol.t)
        ys.append(sol.y.T)
        if sol.status == 1:
            for ev, te, ye in zip(used, sol.t_events, sol.y_events):
                if len(te):
                    event, t_event = ev.label, float(te[0])
                    ts.append(te[:1])
                    ys.append(ye[:1])
                    if zoh:
                        held_segments[-1] = (a, t_event, held)
                    break
            break
        # continue from the integrator's end state (the last t_eval point may not be b)
        state = _state_at(sol, b)
        if progress is not None:
            progress(min(1.0, b / T))

    t = np.concatenate(ts)
    Y = np.concatenate(ys)
    order = np.argsort(t, kind="stable")
    t, Y = t[order], Y[order]
    keep = np.concatenate([[True], np.diff(t) > 0])
    t, Y = t[keep], Y[keep]
    x, y, z, vx, vy, vz, nu = (Y[:, i] for i in range(7))
    if zoh:
        Fctl = np.zeros((len(t), 3))
        starts = np.array([s[0] for s in held_segments])
        idx = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(held_segments) - 1)
        # a sample exactly at a segment boundary belongs to the segment that ends there
        for j, tj in enumerate(t):
            i = idx[j]
            if i > 0 and abs(tj - starts[i]) < 1e-9 * seg:
                i -= 1
            Fctl[j] = held_segments[i][2]
        _, _, Fc, dist, Fbeam = core.evaluate(x, y, z, vx, vy, vz, nu, held=(Fctl[:, 0], Fctl[:, 1], Fctl[:, 2]))
    else:
        _, F, Fc, dist, Fbeam = core.evaluate(x, y, z, vx, vy, vz, nu)
        Fctl = np.column_stack([np.broadcast_to(f, t.shape) for f in F])
    Fbeam = np.column_stack([np.broadcast_to(np.asarray(f, dtype=float), t.shape) for f in Fbeam])
    Fcomp = np.column_stack([np.zeros_like(t), np.broadcast_to(Fc, t.shape), np.zeros_like(t)])
    Dist = np.column_stack([np.broadcast_to(d, t.shape) for d in dist])
    t_end = float(t[-1])
    n_orbits = int(math.floor(t_end / P + 1e-9))
    if zoh:
        total = np.zeros(3)
        per_orbit = np.zeros((n_orbits, 3))
        for a, b, h in held_segments:
            absF = np.abs(np.asarray(h))
            total += absF * (b - a)
            for j in range(int(a // P), min(n_orbits, int(math.ceil(b / P)) + 1)):
                overlap = min(b, (j + 1) * P) - max(a, j * P)
                if overlap > 0 and j < n_orbits:
                    per_orbit[j] += absF * overlap
    else:
        total = np.trapezoid(np.abs(Fctl), t, axis=0)
        per_orbit = np.array([np.trapezoid(np.abs(Fctl[m]), t[m], axis=0) for m in
                              (_orbit_mask(t, j, P) for j in range(n_orbits))]).reshape(n_orbits, 3)
    comp_impulse = float(np.trapezoid(np.maximum(-Fcomp[:, 1], 0.0), t))
    main_impulse = float(np.linalg.norm(model.main_thrust_force_N) * t_end)
    amp = np.full(3, np.nan)
    if t_end >= P * (1 - 1e-9):
        m = t >= t_end - P - 1e-9 * P
        off = Y[m, :3] - Ln
        amp = np.array([_peak_half_range(t[m], off[:, i]) for i in range(3)])
    return SimulationResult(
        times_s=t, states=Y[:, :6], true_anomaly_rad=nu, control_force_N=Fctl, compensation_force_N=Fcomp,
        disturbance_m_s2=Dist, main_thrust_force_N=np.asarray(model.main_thrust_force_N), nominal_position_m=Ln,
        period_s=P, control_impulse_Ns=np.asarray(total), compensation_impulse_Ns=comp_impulse,
        main_thruster_impulse_Ns=main_impulse, impulse_per_orbit_Ns=per_orbit, steady_amplitude_m=amp,
        event=event, event_time_s=t_event, status=status, message=str(message), nfev=nfev, beam_force_N=Fbeam)


def _orbit_mask(t: np.ndarray, j: int, P: float) -> np.ndarray:
    return (t >= j * P - 1e-9 * P) & (t <= (j + 1) * P + 1e-9 * P)


def _rates(core: _Core, nu: float) -> tuple[float, float]:
    c, s = math.cos(nu), math.sin(nu)
    q = 1.0 + core.e * c
    r = core.p / q
    w = core.n_p * q * q
    return -2.0 * core.e * core.n_p * s * q * w, core.mu / r ** 3


def _state_at(sol, b: float) -> np.ndarray:
    if len(sol.t) and abs(sol.t[-1] - b) <= 1e-12 * max(1.0, abs(b)):
        return sol.y[:, -1].copy()
    raise InputError("simulation", f"integration stopped at {sol.t[-1] if len(sol.t) else float('nan'):g} s "
                     f"before {b:g} s", "a shorter run or looser tolerances")  # pragma: no cover


# --------------------------------------------------------------------------------------------------
# the out-of-plane disturbance at the nominal state (for the choice of Omega0)
# --------------------------------------------------------------------------------------------------


def out_of_plane_disturbance_m_s2(model: PairModel, true_anomaly_rad) -> np.ndarray:
    """a_Dz of eq. (4) at the nominal relative state (L = L_nominal, L' = 0), m/s^2, along the orbit."""
    core = _Core(model, Controller())
    nu = np.asarray(true_anomaly_rad, dtype=float)
    x, y, z = (np.full(nu.shape, v) for v in model.nominal_position_m)
    zero = np.zeros(nu.shape)
    dist = core.evaluate(x, y, z, zero, zero, zero, nu)[3]
    return np.asarray(dist[2]) * np.ones(nu.shape)


def out_of_plane_harmonic_amplitude_m_s2(model: PairModel, samples: int = 720) -> float:
    """Amplitude of the orbital-frequency harmonic of a_Dz over one orbit (our exact Phi), m/s^2.

    Seed 000's Phi (eq. (6) and the text before Table 3) approximates |V_a| by sqrt(mu/r); the exact
    a_Dz has |V_a| = sqrt(V^2 + (r w_e cos(theta) sin i)^2), so its first harmonic is larger by about
    (3/8)(r w_e / V)^2 = 0.15% at 340 km, i = 90 deg.  Circular orbits only (nu = mean anomaly).
    """
    nu = np.linspace(0.0, 2 * np.pi, samples, endpoint=False)
    a = out_of_plane_disturbance_m_s2(model, nu)
    return float(2.0 * abs(np.mean(a * np.exp(-1j * (nu + model.orbit.argument_of_perigee_rad)))))


# --------------------------------------------------------------------------------------------------
# the independent check: both bodies in an inertial frame
# --------------------------------------------------------------------------------------------------


@dataclass
class InertialResult:
    """What :func:`simulate_inertial` returns.

    Attributes
    ----------
    times_s : ndarray (N,)
    states : ndarray (N, 6)
        Relative position and velocity of the debris in the shepherd's actual orbital frame.
    shepherd_altitude_m : ndarray (N,)
        |R_s| - earth radius.
    control_force_N : ndarray (N, 3)
    nfev : int
    """

    times_s: np.ndarray
    states: np.ndarray
    shepherd_altitude_m: np.ndarray
    control_force_N: np.ndarray
    nfev: int


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def simulate_inertial(model: PairModel, controller: Controller, settings: SimulationSettings, *,
                      keplerian_reference: bool = True, rtol: float = 1e-12, atol: float = 1e-9) -> InertialResult:
    """Propagate both bodies with the full equations in an Earth-centred inertial frame.

    State: the shepherd's position and velocity R_s, V_s, and the debris' offset dR = R_d - R_s, dV
    (Encke's split, so the relative motion keeps its digits; the gravity difference
    -mu R_d/|R_d|^3 + mu R_s/|R_s|^3 is evaluated in full, not linearised).  Drag uses each body's
    velocity relative to the air, V - w_e K x R, with the density at |R| - earth radius.  The beam,
    the thrusters and the control act as in :func:`simulate`, the control computed from the relative
    state in the shepherd's actual orbital frame (omega = |H|/r^2, omega' = -2 r' omega / r, k = mu/r^3).

    Parameters
    ----------
    keplerian_reference : bool
        True (default): the shepherd's own specific force (drag, thrusters, control) is subtracted
        from both bodies.  The relative accelerations are unchanged, the shepherd flies exactly the
        Keplerian reference orbit that the linearised model assumes, so the difference between the two
        models is the linearisation alone.  False: the physical motion, in which the pair descends
        (about 3 km/day at 340 km) and the density it meets grows.
    rtol, atol : float
        Tolerances (atol in m, m/s), tight by default: this is the reference.

    Notes
    -----
    The orbital frame's small rotation about x caused by out-of-plane forces on the shepherd is
    neglected when the relative velocity is expressed in it (zero in the Keplerian-reference mode).
    Zero-order hold is not modelled here, nor a beam force that follows the position (a
    :class:`BeamForceField` with ``update="nominal"`` is fine: its force is constant).
    """
    fld = model.beam_force_field
    if fld is not None and fld.follows_position:
        raise InputError("beam_force_field", "the inertial check models a constant beam force only",
                         "a BeamForceField with update='nominal' (or a constant beam_force_N) for the check")
    if controller.update_interval_s > 0:
        raise InputError("update_interval_s", "the inertial check models continuous control only",
                         "0 (continuous) for the inertial check")
    core = _Core(model, controller)
    o = model.orbit
    mu, we, Re = o.mu_m3_s2, model.earth_rotation_rate_rad_s, model.earth_radius_m
    dens = core.dens_scalar
    bs, bd, ms, md = core.bs, core.bd, core.ms, core.md
    Fb, Fm, Ln = model.beam_force_N, model.main_thrust_force_N, model.nominal_position_m
    sqrt = math.sqrt

    def frame(rs, vs):
        r = sqrt(rs[0] ** 2 + rs[1] ** 2 + rs[2] ** 2)
        h = _cross(rs, vs)
        hn = sqrt(h[0] ** 2 + h[1] ** 2 + h[2] ** 2)
        xh = (rs[0] / r, rs[1] / r, rs[2] / r)
        zh = (h[0] / hn, h[1] / hn, h[2] / hn)
        yh = _cross(zh, xh)
        return r, hn, xh, yh, zh

    def drag(rvec, vvec, b):
        vr = (vvec[0] + we * rvec[1], vvec[1] - we * rvec[0], vvec[2])  # V - w_e K x R, K = [0, 0, 1]
        vn = sqrt(vr[0] ** 2 + vr[1] ** 2 + vr[2] ** 2)
        f = b * dens(sqrt(rvec[0] ** 2 + rvec[1] ** 2 + rvec[2] ** 2) - Re) * vn
        return (-f * vr[0], -f * vr[1], -f * vr[2])

    def to_inertial(F, xh, yh, zh):
        return tuple(F[0] * xh[i] + F[1] * yh[i] + F[2] * zh[i] for i in range(3))

    def evaluate(s):
        rs, vs, dr, dv = s[0:3], s[3:6], s[6:9], s[9:12]
        r, hn, xh, yh, zh = frame(rs, vs)
        w = hn / (r * r)
        rdot = (rs[0] * vs[0] + rs[1] * vs[1] + rs[2] * vs[2]) / r
        k = mu / r ** 3
        wd = -2.0 * rdot * w / r
        L = tuple(dr[0] * u[0] + dr[1] * u[1] + dr[2] * u[2] for u in (xh, yh, zh))
        dvl = tuple(dv[0] * u[0] + dv[1] * u[1] + dv[2] * u[2] for u in (xh, yh, zh))
        Ld = (dvl[0] + w * L[1], dvl[1] - w * L[0], dvl[2])  # dV - omega_f x L, omega_f = [0, 0, w]
        rd = tuple(rs[i] + dr[i] for i in range(3))
        vd = tuple(vs[i] + dv[i] for i in range(3))
        Ds = drag(rs, vs, bs)
        Dd = drag(rd, vd, bd)
        Fc = 0.0
        if model.compensation:
            Lni = to_inertial(Ln, xh, yh, zh)
            wLn = to_inertial((-w * Ln[1], w * Ln[0], 0.0), xh, yh, zh)
            Dn = drag(tuple(rs[i] + Lni[i] for i in range(3)), tuple(vs[i] + wLn[i] for i in range(3)), bd)
            dot = lambda a, u: a[0] * u[0] + a[1] * u[1] + a[2] * u[2]  # noqa: E731
            relief = -dot(Ds, yh) * core.bac / bs if bs > 0 else 0.0
            Fc = compensation_force_y_N(Fb[1], dot(Dn, yh), Fm[1], dot(Ds, yh), ms, md,
                                        model.compensation_max_thrust_N, relief)
        Fctl = core.feedback(L[0], L[1], L[2], Ld[0], Ld[1], Ld[2], w, wd, k)
        Fs = to_inertial((Fm[0] + Fctl[0], Fm[1] + Fc + Fctl[1], Fm[2] + Fctl[2]), xh, yh, zh)
        Fd = to_inertial(Fb, xh, yh, zh)
        a_s = tuple((Fs[i] + Ds[i]) / ms for i in range(3))
        a_d = tuple((Fd[i] + Dd[i]) / md for i in range(3))
        g_s = -mu / r ** 3
        rdn = sqrt(rd[0] ** 2 + rd[1] ** 2 + rd[2] ** 2)
        g_d = -mu / rdn ** 3
        acc_s = tuple(g_s * rs[i] + (0.0 if keplerian_reference else a_s[i]) for i in range(3))
        acc_rel = tuple(g_d * rd[i] - g_s * rs[i] + a_d[i] - a_s[i] for i in range(3))
        return acc_s, acc_rel, L, Ld, Fctl, r

    def rhs(t, s):
        sl = s.tolist()
        acc_s, acc_rel, *_ = evaluate(sl)
        return [sl[3], sl[4], sl[5], *acc_s, sl[9], sl[10], sl[11], *acc_rel]

    rs0, vs0 = o.inertial_state(settings.initial_true_anomaly_rad)
    fs0 = o.frame_state(settings.initial_true_anomaly_rad)
    r, hn, xh, yh, zh = frame(rs0, vs0)
    L0 = np.asarray(Ln) + np.asarray(settings.initial_offset_m)
    Ld0 = np.asarray(settings.initial_velocity_m_s)
    C = np.array([xh, yh, zh])
    w0 = fs0.omega_rad_s
    dr0 = C.T @ L0
    dv0 = C.T @ (Ld0 + np.array([-w0 * L0[1], w0 * L0[0], 0.0]))
    s0 = np.concatenate([rs0, vs0, dr0, dv0])
    P = o.period_s
    dt = P / settings.samples_per_period
    n = int(math.floor(settings.duration_s / dt + 1e-9))
    t_eval = np.minimum(np.arange(n + 1) * dt, settings.duration_s)
    sol = solve_ivp(rhs, (0.0, settings.duration_s), s0, method="DOP853", rtol=rtol, atol=atol, t_eval=t_eval)
    if sol.status < 0:  # pragma: no cover - defensive
        raise InputError("simulation", f"the inertial integrator failed: {sol.message}", "check the scenario")
    states = np.empty((len(sol.t), 6))
    alt = np.empty(len(sol.t))
    F = np.empty((len(sol.t), 3))
    for j in range(len(sol.t)):
        _, _, L, Ld, Fctl, r = evaluate(sol.y[:, j].tolist())
        states[j, :3], states[j, 3:] = L, Ld
        F[j] = Fctl
        alt[j] = r - Re
    return InertialResult(times_s=sol.t, states=states, shepherd_altitude_m=alt, control_force_N=F, nfev=sol.nfev)


@dataclass
class LinearisationCheck:
    """The linearised model against the inertial one, over the same run.

    Attributes
    ----------
    max_abs_difference_m : ndarray (3,)
        max_t |L_lin - L_inertial| per axis, m (Keplerian-reference mode: the linearisation alone).
    max_offset_m : ndarray (3,)
        max_t |L - L_nominal| per axis in the inertial run, m (the size of the motion).
    relative_difference : ndarray (3,)
        max_abs_difference_m / max_offset_m.
    physical_max_abs_difference_m : ndarray (3,) or None
        The same against the physical inertial run (the pair descends), m.
    linearisation_scale : float
        |L| / r, the order of the neglected terms relative to the retained ones.
    altitude_drop_m : float or None
        How far the shepherd descended in the physical run, m.
    second_order_acceleration_m_s2 : float
        (3/2) k |L|^2 / r, the size of the largest gravity term the linearisation drops (for L along
        y it is a constant radial acceleration, which makes an uncontrolled pair drift along track by
        about 4 pi a / n^2 per orbit and a controlled one sit a / W^2 off in x).
    """

    max_abs_difference_m: np.ndarray
    max_offset_m: np.ndarray
    relative_difference: np.ndarray
    physical_max_abs_difference_m: np.ndarray | None
    linearisation_scale: float
    altitude_drop_m: float | None
    second_order_acceleration_m_s2: float
    linear: SimulationResult = field(repr=False)
    inertial: InertialResult = field(repr=False)
    physical: InertialResult | None = field(default=None, repr=False)


def compare_linear_nonlinear(model: PairModel, controller: Controller, settings: SimulationSettings, *,
                             physical: bool = True) -> LinearisationCheck:
    """Run :func:`simulate` and :func:`simulate_inertial` on the same case and measure the difference."""
    lin = simulate(model, controller, settings)
    inert = simulate_inertial(model, controller, settings, keplerian_reference=True)
    m = min(len(lin.times_s), len(inert.times_s))
    if not np.allclose(lin.times_s[:m], inert.times_s[:m], rtol=0, atol=1e-6):  # pragma: no cover
        raise InputError("settings", "the two runs were sampled differently", "no events in a comparison run")
    diff = np.max(np.abs(lin.states[:m, :3] - inert.states[:m, :3]), axis=0)
    off = np.max(np.abs(inert.states[:m, :3] - np.asarray(model.nominal_position_m)), axis=0)
    phys = drop = pdiff = None
    if physical:
        phys = simulate_inertial(model, controller, settings, keplerian_reference=False)
        mp = min(m, len(phys.times_s))
        pdiff = np.max(np.abs(lin.states[:mp, :3] - phys.states[:mp, :3]), axis=0)
        drop = float(phys.shepherd_altitude_m[0] - phys.shepherd_altitude_m[-1])
    scale = float(np.linalg.norm(np.asarray(model.nominal_position_m) + np.asarray(settings.initial_offset_m))
                  / model.orbit.semi_major_axis_m)
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.where(off > 0, diff / off, np.nan)
    a = model.orbit.semi_major_axis_m
    L = np.linalg.norm(np.asarray(model.nominal_position_m) + np.asarray(settings.initial_offset_m))
    second = 1.5 * model.orbit.mu_m3_s2 / a ** 3 * L * L / a
    return LinearisationCheck(max_abs_difference_m=diff, max_offset_m=off, relative_difference=rel,
                              physical_max_abs_difference_m=pdiff, linearisation_scale=scale,
                              altitude_drop_m=drop, second_order_acceleration_m_s2=second, linear=lin,
                              inertial=inert, physical=phys)
