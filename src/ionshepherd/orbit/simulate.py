"""Simulation of the shepherd-debris pair with seed 000's linearised model (eqs. (1)-(4), control (7)).

:func:`simulate` integrates the relative equations of :class:`~ionshepherd.orbit.dynamics.PairDynamics`
(the one right-hand side, built from the kernels of :mod:`ionshepherd.orbit.relative` and
:mod:`ionshepherd.orbit.control`) with scipy's ``solve_ivp`` (DOP853 by default).  The state is
[x, y, z, x', y', z', nu]: the debris' position and velocity in the shepherd's orbital frame and the
reference orbit's true anomaly.  The nonlinear check is :mod:`ionshepherd.orbit.inertial`; the pair's
physics and the controller are in :mod:`ionshepherd.orbit.pair`.

Validity
--------
The linearised equations drop terms of relative size |L|/r.  :func:`simulate` refuses an initial
position with |L|/r > :data:`MAX_LINEARISATION_SCALE` and stops a run (event ``"linearisation"``)
when the debris gets that far (see :data:`MAX_LINEARISATION_SCALE` for the argument).

Nothing here reads files or prints; progress leaves through a callback.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np
from scipy.integrate import solve_ivp

from ..errors import InputError
from . import compiled as _compiled
from .dynamics import PairDynamics
from .pair import Controller, PairModel, _vec3

__all__ = [
    "MAX_LINEARISATION_SCALE",
    "SimulationSettings",
    "SimulationResult",
    "simulate",
    "check_linearisation",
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

    def __repr__(self) -> str:
        n = len(self.impulse_per_orbit_Ns)
        amp = ", ".join(f"{v:.4g}" for v in self.steady_amplitude_m)
        stop = f", stopped by {self.event!r} at {self.event_time_s:.1f} s" if self.event else ""
        return (f"SimulationResult({len(self.times_s)} samples over {self.times_s[-1] / self.period_s:.2f} periods "
                f"({n} complete), steady amplitude [{amp}] m, total impulse {self.total_impulse_Ns:.4g} N s{stop})")

    def to_dataframe(self):
        """The sampled series as a pandas DataFrame, one row per sample, units in the column names.

        Columns: ``time_s``, ``true_anomaly_rad``, ``x_m, y_m, z_m`` (L), ``vx_m_s, vy_m_s, vz_m_s`` (L'),
        ``offset_{x,y,z}_m`` (L - L_n), ``control_force_{x,y,z}_N``, ``compensation_force_y_N``,
        ``disturbance_{x,y,z}_m_s2`` and ``beam_force_{x,y,z}_N``.  pandas is imported here (the
        ``sweep`` extra).
        """
        import pandas as pd

        cols: dict[str, Any] = {"time_s": self.times_s, "true_anomaly_rad": self.true_anomaly_rad}
        off = self.offsets_m
        for i, c in enumerate("xyz"):
            cols[f"{c}_m"] = self.states[:, i]
        for i, c in enumerate("xyz"):
            cols[f"v{c}_m_s"] = self.states[:, 3 + i]
        for i, c in enumerate("xyz"):
            cols[f"offset_{c}_m"] = off[:, i]
        for i, c in enumerate("xyz"):
            cols[f"control_force_{c}_N"] = self.control_force_N[:, i]
        cols["compensation_force_y_N"] = self.compensation_force_N[:, 1]
        for i, c in enumerate("xyz"):
            cols[f"disturbance_{c}_m_s2"] = self.disturbance_m_s2[:, i]
        if self.beam_force_N is not None:
            for i, c in enumerate("xyz"):
                cols[f"beam_force_{c}_N"] = self.beam_force_N[:, i]
        return pd.DataFrame(cols)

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
             progress: Callable[[float], None] | None = None, *, compiled: bool | None = None) -> SimulationResult:
    """Integrate the linearised relative motion (seed 000, eqs. (1)-(4) with control (7)).

    Parameters
    ----------
    model : PairModel
    controller : Controller
    settings : SimulationSettings
    progress : callable, optional
        Called with the fraction done (0-1) after each orbit (or each control update).
    compiled : bool, optional
        None (default): the compiled path (:mod:`ionshepherd.orbit.compiled`: numba, the same kernels
        and SciPy's DOP853 steps) when numba is installed, ``IONSHEPHERD_COMPILED`` is not ``0`` and
        the case is one it covers; False: SciPy's ``solve_ivp`` on the Python right-hand side; True:
        the compiled path where it covers the case, and an error without numba.

    Returns
    -------
    SimulationResult
    """
    core = PairDynamics(model, controller)
    use_compiled = _compiled.enabled() if compiled is None else bool(compiled)
    if use_compiled and not _compiled.HAVE_NUMBA:
        raise InputError("compiled", "is True but numba is not installed", "pip install 'ionshepherd[fast]', or compiled=None")
    compiled = (_compiled.CompiledPair(core) if use_compiled and _compiled.eligible(model, controller, settings)
                else None)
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
            held = core.feedback(x, y, z, vx, vy, vz, fs[0][3], *core.rates(nu)[3:5])
            held_segments.append((a, b, held))
        tol = 1e-12 * P
        t_eval = np.append(grid[np.searchsorted(grid, a + tol, side="right"):np.searchsorted(grid, b - tol, side="left")], b)
        used = events
        if compiled is not None and not events:
            sol = _compiled.integrate_segment(compiled, held, a, b, state, t_eval, settings.rtol, settings.atol)
            if sol.status < 0:  # let SciPy say what went wrong, on the Python right-hand side
                with np.errstate(all="ignore"):  # the error below says it in one line
                    sol = solve_ivp(core.rhs(held), (a, b), state, method=settings.method, rtol=settings.rtol,
                                    atol=settings.atol, t_eval=t_eval)
        else:
            sol = solve_ivp(core.rhs(held), (a, b), state, method=settings.method, rtol=settings.rtol,
                            atol=settings.atol, t_eval=t_eval, events=events or None)
        if sol.status == 0 and len(sol.t) and _peak_distance2_m2(sol) > lmax2:
            nfev += sol.nfev
            used = events_lin
            sol = solve_ivp(core.rhs(held), (a, b), state, method=settings.method, rtol=settings.rtol,
                            atol=settings.atol, t_eval=t_eval, events=used)
        nfev += sol.nfev
        status, message = sol.status, sol.message
        if sol.status < 0:
            raise InputError("simulation", f"the integrator failed at t = {sol.t[-1] if len(sol.t) else a:g} s: "
                             f"{sol.message}", "check the scenario values, or loosen rtol/atol")
        ts.append(np.asarray(sol.t, dtype=float))
        ys.append(np.asarray(sol.y, dtype=float).reshape(len(state), -1).T)  # solve_ivp gives [] if no t_eval was reached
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
    if not np.all(np.diff(t) > 0):  # an event's sample, or a segment's end twice: sort, keep the first
        order = np.argsort(t, kind="stable")
        t, Y = t[order], Y[order]
        keep = np.concatenate([[True], np.diff(t) > 0])
        t, Y = t[keep], Y[keep]
    x, y, z, vx, vy, vz, nu = (Y[:, i] for i in range(7))
    held_series = _held_series(t, held_segments, seg) if zoh else None
    if compiled is not None:  # the same kernels, compiled, on every sample (the beam force is constant here)
        Fctl, Fc, Dist = _compiled.evaluate_samples(compiled, Y, held_series)
        Fbeam = np.broadcast_to(np.asarray(core.Fb, dtype=float), (len(t), 3)).copy()
    else:
        held = None if held_series is None else (held_series[:, 0], held_series[:, 1], held_series[:, 2])
        _, F, Fc, dist, Fbeam = core.evaluate(x, y, z, vx, vy, vz, nu, held=held)
        Fctl = held_series if zoh else np.column_stack([np.broadcast_to(f, t.shape) for f in F])
        Fbeam = np.column_stack([np.broadcast_to(np.asarray(f, dtype=float), t.shape) for f in Fbeam])
        Dist = np.column_stack([np.broadcast_to(d, t.shape) for d in dist])
    Fcomp = np.column_stack([np.zeros_like(t), np.broadcast_to(Fc, t.shape), np.zeros_like(t)])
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
        # the trapezoid rule as np.trapezoid computes it, each interval once: an orbit's impulse is
        # the sum of its intervals (the same sums, in the same order, as np.trapezoid on its samples)
        absF = np.abs(Fctl)
        steps = np.diff(t)[:, None] * (absF[1:] + absF[:-1]) / 2.0
        total = steps.sum(axis=0)
        per_orbit = np.zeros((n_orbits, 3))
        for j in range(n_orbits):
            m = _orbit_slice(t, j, P)
            per_orbit[j] = steps[m.start:max(m.start, m.stop - 1)].sum(axis=0)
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


def _peak_distance2_m2(sol) -> float:
    """The largest |L|^2 over a segment's samples (the compiled path computes it with them)."""
    peak = getattr(sol, "peak_distance2_m2", None)
    return float(np.max(np.sum(sol.y[:3] ** 2, axis=0))) if peak is None else peak


def _held_series(t: np.ndarray, held_segments: list, seg: float) -> np.ndarray:
    """The held control force at each sample (N, 3): a sample at a segment boundary belongs to the
    segment that ends there."""
    starts = np.array([s[0] for s in held_segments])
    forces = np.array([s[2] for s in held_segments], dtype=float).reshape(len(held_segments), 3)
    idx = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(held_segments) - 1)
    idx[(idx > 0) & (np.abs(t - starts[idx]) < 1e-9 * seg)] -= 1
    return forces[idx]


def _orbit_slice(t: np.ndarray, j: int, P: float) -> slice:
    """The samples of orbit j, [j P, (j + 1) P] widened by 1e-9 P (``t`` sorted)."""
    return slice(int(np.searchsorted(t, j * P - 1e-9 * P, side="left")),
                 int(np.searchsorted(t, (j + 1) * P + 1e-9 * P, side="right")))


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
    core = PairDynamics(model, Controller())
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

