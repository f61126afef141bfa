"""The independent check of the linearised model: both bodies propagated in an inertial frame.

:func:`simulate_inertial` propagates the shepherd and the debris with the full equations in an
Earth-centred inertial frame (two-body gravity of each body, not linearised; drag relative to the
co-rotating atmosphere computed as v - w_e K x R; the same thrusters and control, evaluated in the
shepherd's actual orbital frame) and returns the relative motion in that frame, so that
:func:`compare_linear_nonlinear` can measure what the linearisation of :func:`~ionshepherd.orbit.simulate.simulate`
costs.  The drag, the compensation and the feedback laws are the same kernels the linearised model
uses (:mod:`ionshepherd.orbit.relative`, :mod:`ionshepherd.orbit.control`); only gravity differs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from ..errors import InputError
from .dynamics import PairDynamics, compensation_y_N
from .pair import Controller, PairModel
from .relative import air_velocity_inertial, drag_force
from .simulate import SimulationResult, SimulationSettings, simulate

__all__ = ["InertialResult", "simulate_inertial", "LinearisationCheck", "compare_linear_nonlinear"]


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
    core = PairDynamics(model, controller)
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
        # drag relative to the co-rotating air, V - w_e K x R with K = [0, 0, 1] (seed 000, eq. (4), one body)
        return drag_force(dens(sqrt(rvec[0] ** 2 + rvec[1] ** 2 + rvec[2] ** 2) - Re), b,
                          *air_velocity_inertial(*rvec, *vvec, we))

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
            Dsy = dot(Ds, yh)
            plates = Dsy * core.bac / bs if bs > 0 else 0.0  # the compensator's share of the shepherd's drag
            Fc = compensation_y_N(Fm[1], Fb[1], Dsy, plates, dot(Dn, yh), ms, md, model.compensation_max_thrust_N)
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
