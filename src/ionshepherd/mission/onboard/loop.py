"""The closed loop: seed 000's station keeping flown on the force the shepherd estimates on board (seed 001).

At each control update (``Controller.update_interval_s``, the photo period) the force estimate is
refreshed (:data:`~.estimator.ESTIMATORS`: the truth, the camera, the nominal constant, the filtered
camera); the compensation thruster's feed-forward F_c (seed 000) takes the estimate's along-track part,
the optional lateral feed-forward cancels its other parts ((m_s / m_d) F_x, F_z on the shepherd), the
feedback law is sampled and held; the pair's motion between updates is integrated with the one
right-hand side (:class:`~ionshepherd.orbit.dynamics.PairDynamics`), the debris feeling the true force.
With the truth and no lateral force this is :func:`ionshepherd.orbit.simulate.simulate` with a
zero-order hold, sample for sample (tested).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
from scipy.integrate import solve_ivp

from ...constants import G0_M_S2
from ...errors import InputError
from ...orbit.dynamics import PairDynamics, saturate
from ...orbit.pair import Controller, PairModel
from ...orbit.simulate import SimulationSettings, check_linearisation
from .estimator import ESTIMATORS, CameraForceSensor, ExponentialFilter

__all__ = ["ClosedLoopSettings", "ClosedLoopRun", "ClosedLoopResult", "simulate_closed_loop", "compare_estimators"]


class _ConstantField:
    """A constant true force in the field protocol, so that the compensation's force can differ from it."""

    follows_position = True

    def __init__(self, model: PairModel):
        self.nominal_position_m = tuple(model.nominal_position_m)
        self.nominal_force_N = np.asarray(model.beam_force_N, dtype=float)
        self.main_thrust_force_N = np.asarray(model.main_thrust_force_N, dtype=float)
        self._F = tuple(float(v) for v in model.beam_force_N)

    def force_N(self, x, y, z):
        if isinstance(x, np.ndarray):
            return tuple(np.full(np.shape(x), v) for v in self._F)
        return self._F

    def inside_table(self, x, y, z) -> float:
        return math.inf


class _EstimatedDynamics(PairDynamics):
    """PairDynamics whose compensation feed-forward uses a force set at each update (``Fb``), the debris
    feeling the model's true force (its field)."""

    def set_estimate(self, force_N) -> None:
        self.Fb = tuple(float(v) for v in force_N)


@dataclass(frozen=True)
class ClosedLoopSettings:
    """How the loop uses its estimate.

    Parameters
    ----------
    estimator : one of :data:`ESTIMATORS`
    feed_forward : bool
        Cancel the estimated lateral force (x, z in the orbital frame) with the control thrusters.
    filter_time_constant_s : float
        The ``"filtered"`` estimator's time constant, s.
    control_isp_s, compensation_isp_s : float
        Specific impulses of the control thrusters and of the compensation thruster, s (propellant).
    """

    estimator: str = "truth"
    feed_forward: bool = True
    filter_time_constant_s: float = 300.0
    control_isp_s: float = 220.0
    compensation_isp_s: float = 3400.0

    def __post_init__(self):
        if self.estimator not in ESTIMATORS:
            raise InputError("estimator", f"got {self.estimator!r}", "one of " + ", ".join(map(repr, ESTIMATORS)))
        for k in ("control_isp_s", "compensation_isp_s"):
            if not getattr(self, k) > 0:
                raise InputError(k, f"got {getattr(self, k)!r}", "a positive specific impulse, s")


@dataclass(frozen=True, eq=False)
class ClosedLoopRun:
    """One estimator's run.

    Attributes
    ----------
    estimator : str
    times_s, positions_m : ndarray (n,), (n, 3)
        Samples of the relative position (orbital frame).
    distance_error_m, lateral_error_m : ndarray (n,)
        (L - L_n) along the beam axis and its part across it (magnitude), m.
    update_times_s : ndarray (k,)
    true_force_N, estimated_force_N : ndarray (k, 3)
        At each update, orbital frame, N.
    held_control_N : ndarray (k, 3)
    control_impulse_Ns, compensation_impulse_Ns, propellant_kg : float
    photos, rays : int
    """

    estimator: str
    times_s: np.ndarray
    positions_m: np.ndarray
    distance_error_m: np.ndarray
    lateral_error_m: np.ndarray
    update_times_s: np.ndarray
    true_force_N: np.ndarray
    estimated_force_N: np.ndarray
    held_control_N: np.ndarray
    control_impulse_Ns: float
    compensation_impulse_Ns: float
    propellant_kg: float
    photos: int = 0
    rays: int = 0
    event: str | None = None
    torque_error_Nm: np.ndarray | None = None
    attitude: dict | None = None

    @property
    def force_error_N(self) -> np.ndarray:
        """|F_estimate - F_true| at each update, N."""
        return np.linalg.norm(self.estimated_force_N - self.true_force_N, axis=1)

    @property
    def relative_force_error(self) -> np.ndarray:
        return self.force_error_N / np.maximum(np.linalg.norm(self.true_force_N, axis=1), 1e-300)

    def summary(self) -> dict:
        def rms(v):
            return float(np.sqrt(np.mean(np.square(v))))

        return {
            "estimator": self.estimator,
            "distance_error_rms_m": rms(self.distance_error_m),
            "distance_error_max_m": float(np.max(np.abs(self.distance_error_m))),
            "lateral_error_rms_m": rms(self.lateral_error_m),
            "lateral_error_max_m": float(np.max(self.lateral_error_m)),
            "control_impulse_Ns": self.control_impulse_Ns,
            "compensation_impulse_Ns": self.compensation_impulse_Ns,
            "propellant_kg": self.propellant_kg,
            "force_error_mean_N": float(np.mean(self.force_error_N)),
            "force_error_max_N": float(np.max(self.force_error_N)),
            "relative_force_error_mean": float(np.mean(self.relative_force_error)),
            "torque_error_mean_Nm": (None if self.torque_error_Nm is None or not len(self.torque_error_Nm)
                                     else float(np.mean(self.torque_error_Nm))),
            "photos": self.photos,
            "event": self.event,
        } | (self._attitude_summary() if self.attitude is not None else {})

    def _attitude_summary(self) -> dict:
        """The debris' attitude (:func:`~.attitude_loop.simulate_attitude_loop`): rates, time to the target
        rate, braking impulse (and what the tilt cost against the aligned beam), the table's error."""
        a = self.attitude
        te = a["table_error_N"]
        return {"initial_rate_deg_s": math.degrees(float(a["rate_rad_s"][0])),
                "final_rate_deg_s": math.degrees(float(a["rate_rad_s"][-1])),
                "time_to_target_s": a["time_to_target_s"],
                "braking_impulse_Ns": float(a["braking_impulse_Ns"][-1]),
                "braking_impulse_lost_Ns": float(a["aligned_braking_impulse_Ns"][-1] - a["braking_impulse_Ns"][-1]),
                "table_error_mean_N": float(np.mean(te)) if len(te) else None}

    def as_dict(self, series: bool = False) -> dict:
        d = self.summary()
        if series:
            d["series"] = {"time_s": self.times_s.tolist(), "distance_error_m": self.distance_error_m.tolist(),
                           "lateral_error_m": self.lateral_error_m.tolist(),
                           "update_time_s": self.update_times_s.tolist(),
                           "true_force_N": self.true_force_N.tolist(),
                           "estimated_force_N": self.estimated_force_N.tolist()}
            if self.attitude is not None:
                d["series"]["rate_deg_s"] = np.degrees(self.attitude["rate_rad_s"]).tolist()
        return d


@dataclass(frozen=True, eq=False)
class ClosedLoopResult:
    """The runs of several estimators on one case (:func:`compare_estimators`)."""

    runs: dict
    update_interval_s: float
    duration_s: float
    extra: dict = field(default_factory=dict)

    def as_dict(self, series: bool = False) -> dict:
        return {"update_interval_s": self.update_interval_s, "duration_s": self.duration_s, **self.extra,
                "runs": {k: r.as_dict(series) for k, r in self.runs.items()}}

    def to_dataframe(self):
        """One row per estimator: the summary (:meth:`ClosedLoopRun.summary`)."""
        import pandas as pd

        return pd.DataFrame([r.summary() for r in self.runs.values()]).set_index("estimator")


def _true_field(model: PairModel) -> PairModel:
    fld = model.beam_force_field
    if fld is not None and fld.follows_position:
        return model
    return dataclasses.replace(model, beam_force_N=None, beam_force_field=_ConstantField(model),
                               main_thrust_force_N=tuple(model.main_thrust_force_N))


def _held_control(core: "_EstimatedDynamics", state: np.ndarray, estimate_N, feed_forward: bool) -> tuple:
    """The control force held over the next update (seed 000's feedback law at ``state``, the force
    estimate ``estimate_N`` in the model), plus the lateral feed-forward (m_s/m_d) F_est when asked."""
    core.set_estimate(estimate_N)
    x, y, z, vx, vy, vz, nu = state[:7].tolist()
    fs = core.evaluate(x, y, z, vx, vy, vz, nu)
    held = core.feedback(x, y, z, vx, vy, vz, fs[0][3], *core.rates(nu)[3:5])
    if feed_forward:
        ms, md = core.model.shepherd.mass_kg, core.model.debris.mass_kg
        lim = core.controller.max_force_N
        held = (saturate(held[0] + ms / md * float(estimate_N[0]), lim[0]), held[1],
                saturate(held[2] + ms / md * float(estimate_N[2]), lim[2]))
    return held


def _segment_compensation(core: "_EstimatedDynamics", times_s: np.ndarray, states: np.ndarray, held) -> np.ndarray:
    """The compensation force F_c,y along one segment's samples (states (>= 7, N)), with its estimate."""
    _, _, Fc, _, _ = core.evaluate(*(states[i] for i in range(7)), held=tuple(np.full(times_s.shape, h) for h in held))
    return np.broadcast_to(Fc, times_s.shape)


def _loop_series(core: "_EstimatedDynamics", ts: list, ys: list, comp_t: list, comp_F: list, first_estimate_N,
                 first_held, nominal_m: np.ndarray, control_impulse_Ns: float, loop: "ClosedLoopSettings"):
    """The run's samples joined (times, states, along-beam and lateral offsets) and its compensation
    impulse and propellant (control impulse over the control Isp, compensation over its own)."""
    core.set_estimate(first_estimate_N)
    comp_F = [np.atleast_1d(np.asarray(core.evaluate(*ys[0][0][:7].tolist(), held=first_held)[2], dtype=float))] + comp_F
    t = np.concatenate(ts)
    Y = np.concatenate(ys)
    tc = np.concatenate(comp_t)
    Fc = np.concatenate([np.atleast_1d(np.asarray(f, dtype=float)) for f in comp_F])
    keep = np.concatenate([[True], np.diff(t) > 0])
    t, Y = t[keep], Y[keep]
    keepc = np.concatenate([[True], np.diff(tc) > 0])
    tc, Fc = tc[keepc], Fc[keepc]
    axis = nominal_m / np.linalg.norm(nominal_m)
    off = Y[:, :3] - nominal_m
    along = off @ axis
    lateral = np.linalg.norm(off - along[:, None] * axis, axis=1)
    comp_impulse = float(np.trapezoid(np.maximum(-Fc, 0.0), tc))
    prop = control_impulse_Ns / (loop.control_isp_s * G0_M_S2) + comp_impulse / (loop.compensation_isp_s * G0_M_S2)
    return t, Y, along, lateral, comp_impulse, prop


def simulate_closed_loop(model: PairModel, controller: Controller, settings: SimulationSettings,
                         loop: ClosedLoopSettings, sensor: CameraForceSensor | None = None,
                         progress: Callable[[float], None] | None = None) -> ClosedLoopRun:
    """Fly the pair with the compensation (and lateral feed-forward) on ``loop.estimator``'s force.

    Parameters
    ----------
    model : PairModel
        The true pair: its beam force (constant, or a :class:`BeamForceField`) is what the debris feels.
    controller : Controller
        Must have ``update_interval_s > 0``: the photo period.
    settings : SimulationSettings
    loop : ClosedLoopSettings
    sensor : CameraForceSensor
        Needed by the ``"camera"`` and ``"filtered"`` estimators.
    progress : callable, optional
    """
    dt = controller.update_interval_s
    if not dt > 0:
        raise InputError("update_interval_s", "is 0 (continuous control)",
                         "a control update interval > 0 s: one photo per update")
    if loop.estimator in ("camera", "filtered") and sensor is None:
        raise InputError("sensor", f"is None with estimator {loop.estimator!r}", "a CameraForceSensor ([camera])")
    check_linearisation(model, settings)
    true_model = _true_field(model)
    core = _EstimatedDynamics(true_model, controller)
    fld = true_model.beam_force_field
    P = model.orbit.period_s
    T = settings.duration_s
    grid_dt = P / settings.samples_per_period
    n = int(math.floor(T / grid_dt + 1e-9))
    grid = np.arange(n + 1) * grid_dt
    if T - grid[-1] > 1e-9 * grid_dt:
        grid = np.append(grid, T)
    Ln = np.asarray(model.nominal_position_m)
    state = np.concatenate([Ln + np.asarray(settings.initial_offset_m), np.asarray(settings.initial_velocity_m_s),
                            [settings.initial_true_anomaly_rad]])
    bounds = list(np.arange(0.0, T, dt)) + [T]
    if len(bounds) > 2 and bounds[-1] - bounds[-2] < 1e-9 * dt:
        bounds.pop(-2)
    filt = ExponentialFilter(loop.filter_time_constant_s) if loop.estimator == "filtered" else None
    nominal = np.asarray(model.beam_force_N, dtype=float)

    def table_event(t, s):
        return fld.inside_table(s[0], s[1], s[2])

    table_event.terminal, table_event.direction = True, -1
    events = [table_event] if isinstance(model.beam_force_field, type(fld)) and model.beam_force_field is fld else []
    ts, ys = [np.array([0.0])], [state[None, :]]
    upd_t, F_true, F_est, helds, comp_t, comp_F = [], [], [], [], [np.array([0.0])], []
    control_impulse, photos, rays, event = 0.0, 0, 0, None
    dtorque: list[float] = []
    for k, (a, b) in enumerate(zip(bounds[:-1], bounds[1:])):
        x, y, z, vx, vy, vz, nu = state.tolist()
        Ft = np.asarray(fld.force_N(x, y, z), dtype=float)
        if loop.estimator == "truth":
            Fe = Ft
        elif loop.estimator == "nominal":
            Fe = nominal
        else:
            est = sensor.estimate(state[:3], photo_index=k)
            photos += 1
            rays += est.rays
            # the true torque about the centre of mass: tau = F x B exactly (every element's force passes
            # through the apex), thruster frame
            B = np.asarray(est.pose.position_m, dtype=float)
            dtorque.append(float(np.linalg.norm(est.torque_Nm - np.cross(np.asarray(sensor.rotation) @ Ft, B))))
            Fe = est.force_N if filt is None else np.asarray(sensor.rotation).T @ filt.update(est.force_thruster_N, dt)
        held = _held_control(core, state, Fe, loop.feed_forward)
        upd_t.append(a)
        F_true.append(Ft)
        F_est.append(np.asarray(Fe, dtype=float))
        helds.append(held)
        tol = 1e-12 * P
        t_eval = np.append(grid[(grid > a + tol) & (grid < b - tol)], b)
        sol = solve_ivp(core.rhs(held), (a, b), state, method=settings.method, rtol=settings.rtol,
                        atol=settings.atol, t_eval=t_eval, events=events or None)
        if sol.status < 0:
            raise InputError("simulation", f"the integrator failed at t = {a:g} s: {sol.message}",
                             "check the scenario values, or loosen rtol/atol")
        St, Sy = sol.t, sol.y
        if sol.status == 1 and len(sol.t_events[0]):
            event = "force_table"
            St = np.append(St, sol.t_events[0][:1])
            Sy = np.column_stack([Sy, sol.y_events[0][0]])
        ts.append(St)
        ys.append(Sy.T)
        comp_t.append(St)
        comp_F.append(_segment_compensation(core, St, Sy, held))
        control_impulse += float(np.sum(np.abs(held))) * ((St[-1] if len(St) else b) - a)
        if event is not None:
            break
        state = sol.y[:, -1].copy()
        if progress is not None:
            progress(min(1.0, b / T))
    t, Y, along, lateral, comp_impulse, prop = _loop_series(core, ts, ys, comp_t, comp_F, F_est[0], helds[0], Ln,
                                                             control_impulse, loop)
    return ClosedLoopRun(loop.estimator, t, Y[:, :3], along, lateral, np.asarray(upd_t), np.asarray(F_true),
                         np.asarray(F_est), np.asarray(helds), control_impulse, comp_impulse, prop, photos, rays, event,
                         np.asarray(dtorque) if photos else None)


def compare_estimators(model: PairModel, controller: Controller, settings: SimulationSettings,
                       loop: ClosedLoopSettings, estimators=ESTIMATORS, sensor: CameraForceSensor | None = None,
                       progress: Callable[[float], None] | None = None, extra: dict | None = None) -> ClosedLoopResult:
    """:func:`simulate_closed_loop` for each of ``estimators`` (the same case otherwise).

    Parameters
    ----------
    model, controller, settings
        The pair (its true beam force a position-dependent field or a constant), the control law and
        the integration, as for :func:`~ionshepherd.orbit.simulate.simulate`.
    loop : ClosedLoopSettings
        Its ``estimator`` is replaced by each name in turn.
    estimators : sequence of str
        Names from :data:`~ionshepherd.mission.onboard.estimator.ESTIMATORS`.
    sensor : CameraForceSensor, optional
        The camera and pipeline; needed by ``"camera"`` and ``"filtered"``.
    progress : callable, optional
        Called with the fraction done (0-1) over all runs.
    extra : dict, optional
        Kept in the result (for its report: the photo's size and so on).

    Returns
    -------
    ClosedLoopResult
        One :class:`ClosedLoopRun` per estimator.
    """
    runs: dict[str, Any] = {}
    m = len(estimators)
    for i, name in enumerate(estimators):
        cb = None if progress is None else (lambda f, i=i: progress((i + f) / m))
        runs[name] = simulate_closed_loop(model, controller, settings, dataclasses.replace(loop, estimator=name),
                                          sensor, cb)
    return ClosedLoopResult(runs, controller.update_interval_s, settings.duration_s, dict(extra or {}))
