"""Running a campaign: segments, the fixed-step integration of the averaged model, the driver and the windows.

The campaign advances in segments (default one day); each segment is one independent integration
from the state at its start, so a campaign interrupted between segments and resumed from a
:class:`~ionshepherd.mission.campaign.state.CampaignState` continues bit for bit.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np
from scipy.integrate import solve_ivp

from ...errors import InputError
from .averaged import _averaged_model, _mean_efficiency, _NotElliptic
from .case import (_NA, _RISE_TOLERANCE_M, COMPLETE_STATUSES, MODES, STATUS_MAX_DURATION, STATUS_NOT_ELLIPTIC,
                   STATUS_RISING, CampaignCase, propellant_used_kg, shepherd_mass_kg)
from .resolved import _gains, _resolved_rhs, _resolved_samples, event_parameters, segment_events
from .result import CampaignResult, WindowComparison, _stack_history
from .state import CampaignState, _history_row, _osc_altitude, initial_state

__all__ = ["run_campaign", "run_windows", "segment_atmosphere"]


def _rk4(f, t, y, h):
    k1 = f(t, y)
    k2 = f(t + h / 2, y + (h / 2) * k1)
    k3 = f(t + h / 2, y + (h / 2) * k2)
    k4 = f(t + h, y + h * k3)
    return y + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)


def _rk4_segment(f, t0, y0, t1, max_step, event, *more_events):
    """Classical fourth-order Runge-Kutta from t0 to t1 in equal steps of at most ``max_step``.

    The averaged equations vary on the scale of the whole descent (hundreds of days), so one-day
    steps give relative errors of order (1/300)^4.  If ``event(y)`` (decreasing; or one of
    ``more_events``) crosses zero in a step, the step length to the crossing is found by the secant
    method on the same RK4 step and the segment ends there (at the earliest crossing).  Returns
    (t_end, y_end, hit, nfev) with ``hit`` the index of the event that ended it (0 for ``event``) or
    None.  Deterministic: the same (t0, y0, t1) give the same result.
    """
    events = (event, *more_events)
    n = max(1, int(math.ceil((t1 - t0) / max_step - 1e-12)))
    h = (t1 - t0) / n
    t, y = t0, np.asarray(y0, dtype=float)
    nf = 0
    for _ in range(n):
        y1 = _rk4(f, t, y, h)
        nf += 4
        best = None
        for j, ev in enumerate(events):
            if not ev(y1) <= 0 < ev(y):
                continue
            g0, g1 = ev(y), ev(y1)
            lo, hi = 0.0, h
            x = h * g0 / (g0 - g1)
            for _ in range(50):
                yx = _rk4(f, t, y, x)
                nf += 4
                gx = ev(yx)
                if abs(gx) < 1e-6:
                    break
                if gx > 0:
                    lo, g0 = x, gx
                else:
                    hi, g1 = x, gx
                x = lo + (hi - lo) * g0 / (g0 - g1)
            if best is None or x < best[0]:
                best = (x, yx, j)
        if best is not None:
            return t + best[0], best[1], best[2], nf
        t, y = t + h, y1
    return t1, y, None, nf


def segment_atmosphere(case: CampaignCase, t0_s: float):
    """The atmosphere of the segment starting at campaign time ``t0_s``.

    An atmosphere with a method ``at_epoch(julian_date_utc)`` (a time-varying one: space weather) gives
    the static atmosphere valid at the segment's start, ``start_jd + t0 / 86400``; any other is the
    budget's own, unchanged.
    """
    atm = case.budget.atmosphere
    at_epoch = getattr(atm, "at_epoch", None)
    if at_epoch is None:
        return atm
    return at_epoch(case.start_jd + t0_s / 86400.0)


def _segment(case: CampaignCase, mode: str, t0: float, y0: np.ndarray, t1: float, atmosphere=None):
    """Integrate one segment; returns (t_end, y_end, status or None, samples or None, nfev)."""
    bc = case.budget
    R = bc.constants.earth_radius_m
    a_end = R + bc.end_altitude_m
    atm = bc.atmosphere if atmosphere is None else atmosphere
    tank = case.tank_kg
    ev_tank = lambda y: tank - propellant_used_kg(case, y[-_NA:])  # noqa: E731 - >= 0 while propellant is left
    if mode == "averaged":
        model = _averaged_model(case).with_atmosphere(atm)
        try:
            t_end, y_end, hit, nf = _rk4_segment(lambda t, y: model.rates(t, y)[0], t0, y0, t1,
                                                 case.averaged_step_s, lambda y: y[0] - a_end, ev_tank)
        except _NotElliptic:
            return t0, np.asarray(y0, dtype=float).copy(), STATUS_NOT_ELLIPTIC, None, 0
        return t_end, y_end, {0: "final altitude reached", 1: case.tank_status}.get(hit), None, nf
    # resolved
    h0, _ = _osc_altitude(case, y0)
    w0, inplane = _gains(case, h0, atmosphere=atm, shepherd_mass_kg=shepherd_mass_kg(case, y0[-_NA:]))
    eta_ff = _mean_efficiency(case)
    y0 = y0.copy()
    if case.attitude_resolved:
        y0[12:16] /= np.linalg.norm(y0[12:16])
    used = [True, case.min_distance_m > 0, math.isfinite(case.max_distance_m), True]
    names = ["final altitude reached", f"stopped: distance below min_distance_m = {case.min_distance_m:g} m",
             f"stopped: distance above max_distance_m = {case.max_distance_m:g} m", case.tank_status]
    n = max(int(math.ceil((t1 - t0) / case.sample_s)), 2)
    t_eval = np.linspace(t0, t1, n + 1)
    atol = np.full(len(y0), 1e-6)
    atol[3:6] = 1e-9
    atol[6:9] = 1e-5  # 10 um: the relative offsets of interest are centimetres to metres
    atol[9:12] = 1e-8
    if case.attitude_resolved:
        # at the scale of rtol: a quaternion's components are <= 1 and a tumble's rates 1e-3 ... 1e-1 rad/s.  A
        # tumble's phase over months is not predictable at any tolerance: on the tumbling cylinder's whole
        # campaign, 10x tighter or looser moves the duration by 3e-6 either way (docs/campaign.md)
        atol[12:16] = 1e-9
        atol[16:19] = 1e-11
    atol[-_NA:] = 1e-3
    from . import compiled as _compiled  # numba and the compiled functions load on the first resolved segment

    if _compiled.eligible(case, atm):
        res = _compiled.integrate_resolved(case, w0, inplane, eta_ff, atm, t0, y0, t1, case.rtol, atol, t_eval, used)
        if res is not None:
            t_end, y_end, hit, Y, nfev = res
            Y = Y if Y.shape[1] >= 2 else np.c_[y0, y_end]
            return t_end, y_end, (None if hit is None else names[hit]), _resolved_samples(case, Y), nfev
    rhs = _resolved_rhs(case, w0, inplane, eta_ff, atmosphere=atm)
    pe = event_parameters(case).tolist()
    g = [0.0] * 4

    def event(j):
        def ev(t, y):
            segment_events(y, pe, g)
            return g[j]
        ev.terminal, ev.direction = True, -1
        return ev

    events = [event(j) for j in range(4) if used[j]]
    sol = solve_ivp(rhs, (t0, t1), y0, method="DOP853", rtol=case.rtol, atol=atol, t_eval=t_eval, events=events)
    if not sol.success:
        raise InputError("campaign", f"the resolved integration failed at t = {sol.t[-1]:.0f} s: {sol.message}",
                         "check the scenario's forces and altitudes, or loosen [campaign] rtol")
    status = None
    t_end, y_end = t1, sol.y[:, -1].copy()
    if sol.status == 1:
        index = [j for j in range(4) if used[j]]
        hits = [(float(te[0]), j) for j, te in enumerate(sol.t_events) if len(te)]
        if hits:
            t_end, j = min(hits)
            status = names[index[j]]
            y_end = sol.y_events[j][0].copy()
    Y = sol.y if sol.y.shape[1] >= 2 else np.c_[y0, y_end]
    return t_end, y_end, status, _resolved_samples(case, Y), int(sol.nfev)



def run_campaign(case: CampaignCase, *, mode: str = "averaged", state: CampaignState | None = None,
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
        row = _history_row(case, mode, 0.0, y0, None, atmosphere=segment_atmosphere(case, 0.0))
        state = CampaignState(mode, 0, 0.0, y0, {k: [v] for k, v in row.items()})
    elif state.mode != mode:
        raise InputError("mode", f"the checkpoint is of a {state.mode!r} campaign, not {mode!r}",
                         f"resume with mode = {state.mode!r}, or start afresh")
    else:
        n = len(initial_state(case, mode, altitude_m=altitude_m))
        if np.shape(state.y) != (n,) or set(state.history) != set(
                _history_row(case, mode, 0.0, initial_state(case, mode, altitude_m=altitude_m), None)):
            raise InputError("state", f"the checkpoint's state has {np.size(state.y)} entries, this campaign's {n} "
                             "(a checkpoint of another version or case)", "start afresh, without --resume")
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
        atm = segment_atmosphere(case, t0)
        t_end, y_end, status, samples, nf = _segment(case, mode, t0, state.y, t1, atmosphere=atm)
        nfev += nf
        prev = {k: v[-1] for k, v in state.history.items()}
        row = _history_row(case, mode, t_end, y_end, prev, samples, atmosphere=atm)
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
        avg = run_campaign(case, mode="averaged", altitude_m=h, duration_s=duration_s)
        res = run_campaign(case, mode="resolved", altitude_m=h, duration_s=duration_s)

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
