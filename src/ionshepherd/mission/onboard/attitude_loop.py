"""The closed loop with the debris' attitude: a tumbling debris photographed and pushed, and detumbling coupled to the pair.

:func:`simulate_closed_loop` holds the debris' attitude (the relative-motion simulator has none).
:func:`simulate_attitude_loop` integrates it with the pair: the state is seed 000's relative position,
velocity and true anomaly plus the debris' quaternion (body to inertial, the orbit plane's frame with
x at the perigee) and its inertial angular velocity in body axes, under

* the beam torque tau_b = F_b x B_b, exact for the conical plume (every element's force passes
  through the apex, :mod:`ionshepherd.beam.force`), from the target's force table over attitude and
  distance and its tilt derivative (:class:`~ionshepherd.mission.detumbling.AimTable`):
  F_b = T [G(u_b, d) + M(u_b, d) w_b], u_b the apex-to-centre-of-mass line in body axes, d its length,
  w_b the beam axis' tilt from that line (the debris' lateral offset from the axis, and the aim's
  tilt of the detumbling law);
* the gravity gradient 3 mu / r^5 (r_b x I r_b) at the reference orbit's radius;

the kernels of :mod:`ionshepherd.mission.attitude` (Euler's equations, the quaternion rate).  The
debris feels F = R^T C_bT F_b in the orbital frame (C_bT body to thruster, R the thruster axes), the
shepherd the beam's reaction -T a along the beam axis a; the rest of the pair's right-hand side is
:class:`~ionshepherd.orbit.dynamics.PairDynamics`.  At each control update the estimator of
:class:`~.loop.ClosedLoopSettings` sets the compensation and the lateral feed-forward: the camera
photographs the debris at its true attitude and place.  With ``detumbling`` the tilt law of
:func:`~ionshepherd.mission.detumbling.tilt_law` is recomputed every ``tilt_interval_s`` and held in
body axes, as :func:`~ionshepherd.mission.detumbling.simulate_detumbling` does with the pair's distance
held; here the beam axis is the nominal axis plus that tilt, so the debris' drift adds to the tilt.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np
from scipy.integrate import solve_ivp

from ...beam.force import beam_force
from ...beam.projection import Pose
from ...errors import InputError
from ...frames import quat_from_matrix
from ...orbit.pair import Controller, PairModel
from ...orbit.simulate import SimulationSettings, check_linearisation
from ..attitude import euler_angular_acceleration, gravity_gradient_torque, quaternion_rate
from ..detumbling import AimTable, _inertia, tilt_law
from .estimator import CameraForceSensor, ExponentialFilter
from .loop import ClosedLoopRun, ClosedLoopSettings, _EstimatedDynamics, _held_control, _loop_series, _segment_compensation

#: Where the beam points: the nominal axis, or the debris' centre of mass (then the law's tilt from it).
AIMS = ("axis", "centre")

__all__ = ["AIMS", "AttitudeLoopSettings", "simulate_attitude_loop", "compare_estimators_with_attitude"]


@dataclass(frozen=True)
class AttitudeLoopSettings:
    """The debris' attitude in the closed loop.

    Parameters
    ----------
    inertia_kg_m2 : (3,) or (3, 3)
        About the centre of mass, body axes.
    initial_rate_rad_s : 3 floats
        Inertial angular velocity at t = 0, body axes, rad/s (the attitude at t = 0 is the ``pose``'s).
    gravity_gradient : bool
    detumbling : bool
        Tilt the beam by :func:`~ionshepherd.mission.detumbling.tilt_law` (else the beam stays on the nominal axis).
    pointing_limit_rad, keep_braking : float, bool
        The law's tilt and its braking constraint.
    tilt_interval_s : float
        The tilt is recomputed at this interval and held in body axes, s (> 0).
    target_rate_rad_s : float
        The time |w| first falls to this is reported.
    stop_at_target : bool
        With ``detumbling``: end the run there.
    exact_check : bool
        At each update also evaluate the exact contour force at the true pose (untilted beam): the
        table's own error along the run (a few ms per update).
    aim : {"axis", "centre"} or None
        ``"axis"``: the beam on the nominal axis (along L_n, as :class:`~ionshepherd.mission.beam_field.BeamForceField`),
        the debris' lateral drift tilting it from the line of sight; ``"centre"``: the beam aimed at the
        debris' centre of mass (the shepherd tracks it), the law's tilt taken from there.  Default:
        ``"centre"`` with ``detumbling``, else ``"axis"``.
    """

    inertia_kg_m2: Any
    initial_rate_rad_s: tuple = (0.0, math.radians(1.0), 0.0)
    gravity_gradient: bool = True
    detumbling: bool = False
    pointing_limit_rad: float = math.radians(2.0)
    keep_braking: bool = True
    tilt_interval_s: float = 10.0
    target_rate_rad_s: float = math.radians(0.05)
    stop_at_target: bool = True
    exact_check: bool = True
    aim: str | None = None

    def __post_init__(self):
        if self.aim is None:
            object.__setattr__(self, "aim", "centre" if self.detumbling else "axis")
        if self.aim not in AIMS:
            raise InputError("aim", f"got {self.aim!r}", "one of " + ", ".join(map(repr, AIMS)))
        _inertia(self.inertia_kg_m2)
        w = np.asarray(self.initial_rate_rad_s, dtype=float)
        if w.shape != (3,) or not np.all(np.isfinite(w)):
            raise InputError("initial_rate_rad_s", f"got {self.initial_rate_rad_s!r}", "three finite rates, rad/s")
        if not (math.isfinite(self.tilt_interval_s) and self.tilt_interval_s > 0):
            raise InputError("tilt_interval_s", f"got {self.tilt_interval_s!r}", "a positive interval, s")
        if not (0 <= self.pointing_limit_rad < math.radians(20)):
            raise InputError("pointing_limit_rad", f"got {self.pointing_limit_rad!r}", "a tilt from 0 to 20 deg")


class _HeldForce:
    """The field protocol with the force set by the attitude right-hand side before each evaluation."""

    follows_position = True

    def __init__(self, model: PairModel, force_N):
        self.nominal_position_m = tuple(model.nominal_position_m)
        self.nominal_force_N = np.asarray(model.beam_force_N, dtype=float)
        self.main_thrust_force_N = np.asarray(model.main_thrust_force_N, dtype=float)
        self.value = tuple(float(v) for v in force_N)

    def force_N(self, x, y, z):
        if isinstance(x, np.ndarray):  # afterwards, for the compensation thrust only (it does not use it)
            return tuple(np.full(np.shape(x), v) for v in self.value)
        return self.value

    def inside_table(self, x, y, z) -> float:
        return math.inf


class _StackedTable:
    """G and the three columns of M of an :class:`AimTable` at one beam direction and distance, as one list
    of 12: each through the one interpolation kernel of the force table
    (:func:`~ionshepherd.beam.force.table.lookup1_kernel`, the tensor cubic spline), as the decoupled law
    of :mod:`~ionshepherd.mission.detumbling` reads them."""

    def __init__(self, table: AimTable):
        self.tables = (table.force, *table.jacobian)

    def __call__(self, ux, uy, uz, d) -> list:
        g = []
        for t in self.tables:
            g.extend(t.lookup1(ux, uy, uz, d))
        return g


def _orbital(cth, sth):
    """Rows: the orbital axes (x radial, y along the flight, z the normal) in the orbit plane's inertial frame."""
    return np.array([[cth, sth, 0.0], [-sth, cth, 0.0], [0.0, 0.0, 1.0]])


def simulate_attitude_loop(model: PairModel, controller: Controller, settings: SimulationSettings,
                           loop: ClosedLoopSettings, attitude: AttitudeLoopSettings, table: AimTable, pose,
                           sensor: CameraForceSensor | None = None, target=None, plume=None,
                           progress: Callable[[float], None] | None = None) -> ClosedLoopRun:
    """Fly the pair with the debris' attitude integrated (module docstring).

    Parameters
    ----------
    model : PairModel
        The pair; its ``beam_force_N`` is the nominal estimator's force and its beam field's
        ``rotation`` the thruster axes (or the basis of ``nominal_position_m``).
    controller, settings, loop
        As :func:`~.loop.simulate_closed_loop` (``controller.update_interval_s > 0``: one photo per update).
    attitude : AttitudeLoopSettings
    table : AimTable
        The target's force table (several distances about the nominal one, :func:`build_aim_table`).
    pose : Pose
        The debris at its nominal place, thruster frame: B_n and the attitude at t = 0.
    sensor : CameraForceSensor
        For the camera estimators (its pose's attitude is replaced by the true one at each photo).
    target, plume : Target, Plume
        For ``attitude.exact_check``.

    Returns
    -------
    ClosedLoopRun
        With ``attitude`` (a dict: times, rates, |H|, braking impulses, the time to the target rate,
        and the table's error against the exact force at the updates).
    """
    from ...frames import basis_from_direction

    dt = controller.update_interval_s
    if not dt > 0:
        raise InputError("update_interval_s", "is 0 (continuous control)", "a control update interval > 0 s")
    if loop.estimator in ("camera", "filtered") and sensor is None:
        raise InputError("sensor", f"is None with estimator {loop.estimator!r}", "a CameraForceSensor ([camera])")
    check_linearisation(model, settings)
    att = attitude
    I = _inertia(att.inertia_kg_m2)
    J = [[float(v) for v in row] for row in np.linalg.inv(I)]
    I00, I01, I02, I11, I12, I22 = (float(I[0, 0]), float(I[0, 1]), float(I[0, 2]), float(I[1, 1]), float(I[1, 2]),
                                    float(I[2, 2]))
    Ln = np.asarray(model.nominal_position_m, dtype=float)
    fld0 = model.beam_force_field
    R = np.asarray(fld0.rotation) if fld0 is not None and hasattr(fld0, "rotation") else basis_from_direction(Ln)
    Rt = R.T
    Bn = np.asarray(pose.position_m, dtype=float)
    T_beam = table.thrust_N
    holder = _HeldForce(model, model.beam_force_N)
    true_model = dataclasses.replace(model, beam_force_N=None, beam_force_field=holder,
                                     main_thrust_force_N=tuple(model.main_thrust_force_N))
    core = _EstimatedDynamics(true_model, controller)
    mu = core.mu
    dlo, dhi = float(table.force.distances_m[0]), float(table.force.distances_m[-1])
    stacked = _StackedTable(table)
    tilt = [None]
    centre = att.aim == "centre"

    r00, r01, r02, r10, r11, r12, r20, r21, r22 = (float(v) for v in R.ravel())
    Bnx, Bny, Bnz = (float(v) for v in Bn)
    Lnx, Lny, Lnz = (float(v) for v in Ln)
    argp = core.argp

    def forces(s):
        """At state s, pure floats (the right-hand side's cost): the force on the debris (orbital frame, N),
        the beam torque (body, N m), F . u_b and the aligned beam's F . u_b (N), the beam axis (thruster
        frame, unit), C_bi and C_bT (row-major 9-tuples), u_b and d (m)."""
        x, y, z, nu, qw, q1, q2, q3 = s[0], s[1], s[2], s[6], s[7], s[8], s[9], s[10]
        qn = math.sqrt(qw * qw + q1 * q1 + q2 * q2 + q3 * q3)
        qw, q1, q2, q3 = qw / qn, q1 / qn, q2 / qn, q3 / qn
        c00 = 1 - 2 * (q2 * q2 + q3 * q3); c01 = 2 * (q1 * q2 - qw * q3); c02 = 2 * (q1 * q3 + qw * q2)
        c10 = 2 * (q1 * q2 + qw * q3); c11 = 1 - 2 * (q1 * q1 + q3 * q3); c12 = 2 * (q2 * q3 - qw * q1)
        c20 = 2 * (q1 * q3 - qw * q2); c21 = 2 * (q2 * q3 + qw * q1); c22 = 1 - 2 * (q1 * q1 + q2 * q2)
        th = argp + nu
        co, so = math.cos(th), math.sin(th)
        # R O (O: rows the orbital axes in the inertial frame), then C_bT = R O C_bi
        m00, m01, m02 = r00 * co - r01 * so, r00 * so + r01 * co, r02
        m10, m11, m12 = r10 * co - r11 * so, r10 * so + r11 * co, r12
        m20, m21, m22 = r20 * co - r21 * so, r20 * so + r21 * co, r22
        t00 = m00 * c00 + m01 * c10 + m02 * c20; t01 = m00 * c01 + m01 * c11 + m02 * c21
        t02 = m00 * c02 + m01 * c12 + m02 * c22; t10 = m10 * c00 + m11 * c10 + m12 * c20
        t11 = m10 * c01 + m11 * c11 + m12 * c21; t12 = m10 * c02 + m11 * c12 + m12 * c22
        t20 = m20 * c00 + m21 * c10 + m22 * c20; t21 = m20 * c01 + m21 * c11 + m22 * c21
        t22 = m20 * c02 + m21 * c12 + m22 * c22
        dx, dy, dz = x - Lnx, y - Lny, z - Lnz
        Bx = Bnx + r00 * dx + r01 * dy + r02 * dz
        By = Bny + r10 * dx + r11 * dy + r12 * dz
        Bz = Bnz + r20 * dx + r21 * dy + r22 * dz
        d = math.sqrt(Bx * Bx + By * By + Bz * Bz)
        ux, uy, uz = Bx / d, By / d, Bz / d
        ubx = t00 * ux + t10 * uy + t20 * uz
        uby = t01 * ux + t11 * uy + t21 * uz
        ubz = t02 * ux + t12 * uy + t22 * uz
        ax, ay, az = (ux, uy, uz) if centre else (0.0, 0.0, 1.0)
        w = tilt[0]
        if w is not None:
            wx, wy, wz = w
            wu = wx * ubx + wy * uby + wz * ubz
            wx, wy, wz = wx - wu * ubx, wy - wu * uby, wz - wu * ubz
            ax += t00 * wx + t01 * wy + t02 * wz
            ay += t10 * wx + t11 * wy + t12 * wz
            az += t20 * wx + t21 * wy + t22 * wz
        au = ax * ux + ay * uy + az * uz
        # the beam axis' tilt from the line of sight (its tangent), thruster then body axes
        ex, ey, ez_ = (ax - au * ux) / au, (ay - au * uy) / au, (az - au * uz) / au
        wbx = t00 * ex + t10 * ey + t20 * ez_
        wby = t01 * ex + t11 * ey + t21 * ez_
        wbz = t02 * ex + t12 * ey + t22 * ez_
        g = stacked(ubx, uby, ubz, d)
        Fx = T_beam * (g[0] + g[3] * wbx + g[6] * wby + g[9] * wbz)
        Fy = T_beam * (g[1] + g[4] * wbx + g[7] * wby + g[10] * wbz)
        Fz = T_beam * (g[2] + g[5] * wbx + g[8] * wby + g[11] * wbz)
        Px, Py, Pz = d * ubx, d * uby, d * ubz
        tq = (Fy * Pz - Fz * Py, Fz * Px - Fx * Pz, Fx * Py - Fy * Px)
        FTx = t00 * Fx + t01 * Fy + t02 * Fz
        FTy = t10 * Fx + t11 * Fy + t12 * Fz
        FTz = t20 * Fx + t21 * Fy + t22 * Fz
        Fo = (r00 * FTx + r10 * FTy + r20 * FTz, r01 * FTx + r11 * FTy + r21 * FTz, r02 * FTx + r12 * FTy + r22 * FTz)
        na = math.sqrt(ax * ax + ay * ay + az * az)
        return (Fo, tq, Fx * ubx + Fy * uby + Fz * ubz, T_beam * (g[0] * ubx + g[1] * uby + g[2] * ubz),
                (ax / na, ay / na, az / na), (c00, c01, c02, c10, c11, c12, c20, c21, c22),
                (t00, t01, t02, t10, t11, t12, t20, t21, t22), (ubx, uby, ubz), d)

    def rhs(held):
        def f(t, s):
            s = s.tolist()
            F_o, tq, Fu, Fu0, a, Cbi, _, _, _ = forces(s)
            holder.value = F_o
            core.Fm = (-T_beam * (r00 * a[0] + r10 * a[1] + r20 * a[2]), -T_beam * (r01 * a[0] + r11 * a[1] + r21 * a[2]),
                       -T_beam * (r02 * a[0] + r12 * a[1] + r22 * a[2]))
            x, y, z, vx, vy, vz, nu = s[:7]
            (ax, ay, az, wr), *_ = core.evaluate(x, y, z, vx, vy, vz, nu, held)
            qw, q1, q2, q3, wx, wy, wz = s[7:14]
            qn = math.sqrt(qw * qw + q1 * q1 + q2 * q2 + q3 * q3)
            qw, q1, q2, q3 = qw / qn, q1 / qn, q2 / qn, q3 / qn
            tqx, tqy, tqz = tq
            if att.gravity_gradient:
                r, _, _, _, _, cth, sth = core.rates(nu)
                rx, ry = r * cth, r * sth  # the debris from the Earth's centre, inertial (the reference orbit)
                g = gravity_gradient_torque(Cbi[0] * rx + Cbi[3] * ry, Cbi[1] * rx + Cbi[4] * ry, Cbi[2] * rx + Cbi[5] * ry,
                                            I00, I01, I02, I11, I12, I22, mu, r * r, r)
                tqx, tqy, tqz = tqx + g[0], tqy + g[1], tqz + g[2]
            dq = quaternion_rate(qw, q1, q2, q3, wx, wy, wz)
            dw = euler_angular_acceleration(wx, wy, wz, tqx, tqy, tqz, I00, I01, I02, I11, I12, I22, J)
            return [vx, vy, vz, ax, ay, az, wr, *dq, *dw, Fu, Fu0]
        return f

    target_rate = att.target_rate_rad_s

    def reached(t, s):
        return math.sqrt(s[11] * s[11] + s[12] * s[12] + s[13] * s[13]) - target_rate

    reached.direction = -1
    reached.terminal = bool(att.detumbling and att.stop_at_target)

    def table_event(t, s):
        d = forces_distance(s[0], s[1], s[2])
        return min(d - dlo, dhi - d) if dhi > dlo else math.inf

    def forces_distance(x, y, z):
        dx, dy, dz = x - Lnx, y - Lny, z - Lnz
        Bx = Bnx + r00 * dx + r01 * dy + r02 * dz
        By = Bny + r10 * dx + r11 * dy + r12 * dz
        Bz = Bnz + r20 * dx + r21 * dy + r22 * dz
        return math.sqrt(Bx * Bx + By * By + Bz * Bz)

    table_event.terminal, table_event.direction = True, -1
    P = model.orbit.period_s
    T = settings.duration_s
    grid_dt = P / settings.samples_per_period
    n = int(math.floor(T / grid_dt + 1e-9))
    grid = np.arange(n + 1) * grid_dt
    if T - grid[-1] > 1e-9 * grid_dt:
        grid = np.append(grid, T)
    C0 = np.asarray(pose.rotation, dtype=float)  # body -> thruster at t = 0
    th0 = core.argp + settings.initial_true_anomaly_rad
    Cbi0 = _orbital(math.cos(th0), math.sin(th0)).T @ Rt @ C0
    state = np.concatenate([Ln + np.asarray(settings.initial_offset_m), np.asarray(settings.initial_velocity_m_s),
                            [settings.initial_true_anomaly_rad], quat_from_matrix(Cbi0),
                            np.asarray(att.initial_rate_rad_s, dtype=float), [0.0, 0.0]])
    ctrl_times = list(np.arange(0.0, T, dt))
    tilt_times = list(np.arange(0.0, T, att.tilt_interval_s)) if att.detumbling else []
    bounds = sorted(set([float(v) for v in ctrl_times + tilt_times] + [T]))
    bounds = [b for i, b in enumerate(bounds) if i == 0 or b - bounds[i - 1] > 1e-9 * dt]
    is_ctrl = {float(v) for v in ctrl_times}
    is_tilt = {float(v) for v in tilt_times}
    filt = ExponentialFilter(loop.filter_time_constant_s) if loop.estimator == "filtered" else None
    nominal = np.asarray(model.beam_force_N, dtype=float)
    ts, ys = [np.array([0.0])], [state[None, :]]
    upd_t, F_true, F_est, helds, exact_err, comp_F, comp_t = [], [], [], [], [], [], [np.array([0.0])]
    control_impulse, photos, rays, event, t_hit, held, k_photo = 0.0, 0, 0, None, None, (0.0, 0.0, 0.0), 0
    Fe = nominal
    for a, b in zip(bounds[:-1], bounds[1:]):
        if a in is_tilt:
            ub_los = np.asarray(forces(state.tolist())[7])  # the line of sight apex -> centre of mass, body axes
            tilt[0] = tuple(float(v) for v in tilt_law(table, ub_los, I @ state[11:14], att.pointing_limit_rad,
                                                        att.keep_braking))
        if a in is_ctrl:
            F_o, _, _, _, _, _, CbT, _, _ = forces(state.tolist())
            CbT = np.asarray(CbT).reshape(3, 3)
            Ft = np.asarray(F_o, dtype=float)
            if loop.estimator == "truth":
                Fe = Ft
            elif loop.estimator == "nominal":
                Fe = nominal
            else:
                s_k = dataclasses.replace(sensor, pose=Pose(np.asarray(sensor.pose.position_m, dtype=float), CbT))
                est = s_k.estimate(state[:3], photo_index=k_photo)
                photos += 1
                rays += est.rays
                Fe = est.force_N if filt is None else Rt @ filt.update(est.force_thruster_N, dt)
            k_photo += 1
            if att.exact_check and target is not None and tilt[0] is None and not centre:
                B = Bn + R @ (state[:3] - Ln)
                ex = beam_force(target, Pose(B, CbT), plume, method="contour", contour="convex")
                exact_err.append(float(np.linalg.norm(Rt @ np.asarray(ex.force_N, dtype=float) - Ft)))
            held = _held_control(core, state, Fe, loop.feed_forward)
            upd_t.append(a)
            F_true.append(Ft)
            F_est.append(np.asarray(Fe, dtype=float))
            helds.append(held)
        tol = 1e-12 * P
        t_eval = np.append(grid[(grid > a + tol) & (grid < b - tol)], b)
        sol = solve_ivp(rhs(held), (a, b), state, method=settings.method, rtol=settings.rtol, atol=settings.atol,
                        t_eval=t_eval, events=[reached, table_event])
        if sol.status < 0:
            raise InputError("simulation", f"the integrator failed at t = {a:g} s: {sol.message}",
                             "check the scenario values, or loosen rtol/atol")
        St, Sy = sol.t, np.asarray(sol.y).reshape(len(state), -1)
        if len(sol.t_events[0]) and t_hit is None:
            t_hit = float(sol.t_events[0][0])
        stop = None
        if sol.status == 1:
            if len(sol.t_events[1]):
                stop, event = sol.y_events[1][0], "force_table"
            else:
                stop, event = sol.y_events[0][0], "target_rate"
            St = np.append(St, sol.t_events[1 if event == "force_table" else 0][:1])
            Sy = np.column_stack([Sy, stop])
        ts.append(St)
        ys.append(Sy.T)
        comp_t.append(St)
        comp_F.append(_segment_compensation(core, St, Sy, held))
        control_impulse += float(np.sum(np.abs(held))) * ((St[-1] if len(St) else b) - a)
        if stop is not None:
            break
        state = sol.y[:, -1].copy()
        if progress is not None:
            progress(min(1.0, b / T))
    t, Y, along, lateral, comp_impulse, prop = _loop_series(core, ts, ys, comp_t, comp_F, F_est[0], helds[0], Ln,
                                                             control_impulse, loop)
    W = Y[:, 11:14]
    info = {"times_s": t, "rate_rad_s": np.linalg.norm(W, axis=1), "angular_momentum_Nms": np.linalg.norm(W @ I.T, axis=1),
            "braking_impulse_Ns": Y[:, 14], "aligned_braking_impulse_Ns": Y[:, 15], "time_to_target_s": t_hit,
            "target_rate_rad_s": target_rate, "detumbling": att.detumbling,
            "table_error_N": np.asarray(exact_err), "quaternion": Y[:, 7:11], "rate_body_rad_s": W}
    return ClosedLoopRun(loop.estimator, t, Y[:, :3], along, lateral, np.asarray(upd_t), np.asarray(F_true),
                         np.asarray(F_est), np.asarray(helds), control_impulse, comp_impulse, prop, photos, rays, event,
                         None, attitude=info)


def compare_estimators_with_attitude(model: PairModel, controller: Controller, settings: SimulationSettings,
                                     loop: ClosedLoopSettings, attitude: AttitudeLoopSettings, table: AimTable, pose,
                                     estimators, sensor: CameraForceSensor | None = None, target=None, plume=None,
                                     progress: Callable[[float], None] | None = None, extra: dict | None = None):
    """:func:`simulate_attitude_loop` for each of ``estimators`` (the same case otherwise): a ClosedLoopResult.

    Parameters as :func:`simulate_attitude_loop` (``attitude``, the tumble and the detumbling law;
    ``table``, the exact force table over attitude and distance; ``pose``, the debris at t = 0 in the
    thruster frame; ``target`` and ``plume`` for its ``exact_check``), with ``estimators`` a sequence of
    names from :data:`~ionshepherd.mission.onboard.estimator.ESTIMATORS` and ``progress`` called with the
    fraction done over all runs; ``extra`` is kept in the result.
    """
    from .loop import ClosedLoopResult

    runs: dict[str, Any] = {}
    m = len(estimators)
    for i, name in enumerate(estimators):
        cb = None if progress is None else (lambda f, i=i: progress((i + f) / m))
        runs[name] = simulate_attitude_loop(model, controller, settings, dataclasses.replace(loop, estimator=name),
                                            attitude, table, pose, sensor, target, plume, cb)
    return ClosedLoopResult(runs, controller.update_interval_s, settings.duration_s, dict(extra or {}))
