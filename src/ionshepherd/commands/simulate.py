"""``ionshepherd simulate SCENARIO.toml [--json] [--series] [--plot DIR]``: relative motion of the pair.

Argument parsing and printing only.  With ``[estimator]`` the case is the closed loop and with
``[detumbling]`` the detumbling (:mod:`ionshepherd.io.scenarios.closed_loop`, ``docs/closed-loop.md``).  The budget tables and [simulation] (``docs/scenario.md``) are
read by :func:`ionshepherd.io.scenarios.read_simulation`; :func:`ionshepherd.registry.run_simulate`
runs :func:`ionshepherd.orbit.simulate.simulate`, with a progress bar on stderr when tqdm is
installed and stderr is a terminal; ``--plot DIR`` writes :func:`ionshepherd.io.plots.simulate.plot_simulation`.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from ..errors import ScenarioError
from ..io.atomic import check_output_dir, output_dir
from ..io.scenario import load_scenario
from ..io.scenarios.simulation import (
    SimulationCase,
)
from ..io.plots.attitude_loop import plot_attitude_loop
from ..io.plots.simulate import plot_closed_loop, plot_detumbling, plot_simulation
from ..io.scenarios.closed_loop import ClosedLoopCase, DetumblingCase
from ..orbit.simulate import SimulationResult
from ..registry import COMMANDS

__all__ = ["add_parser", "run"]


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("simulate", help=COMMANDS["simulate"].help,
                       description="Integrate seed 000's relative equations (1)-(4) with its control law (7) "
                       "or an in-plane law, at a fixed altitude; with [estimator], fly it on the force "
                       "estimated from the camera (with [tumbling], the debris' attitude integrated, and the "
                       "detumbling law coupled to the pair); with [detumbling], detumble the debris by the beam.")
    p.add_argument("scenario", help="scenario .toml file (the budget tables plus [simulation])")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the summary")
    p.add_argument("--series", action="store_true", help="with --json: include the time series")
    p.add_argument("--plot", metavar="DIR", help="write z(t), u_z(t) and the in-plane offsets as PNG files into DIR")
    p.set_defaults(func=run)


def _per_orbit(values, unit: str) -> str:
    """Three per-orbit figures, or why there are none (a run shorter than one orbit has no last orbit)."""
    if not np.all(np.isfinite(values)):
        return "n/a (no complete orbit: run at least one period)"
    return ", ".join(f"{v:.6g}" for v in values) + f" {unit}"


def _summary(case: SimulationCase, res: SimulationResult) -> str:
    d = case.derived()
    lines = [
        f"altitude {d['altitude_km']:g} km, period {d['period_s']:.1f} s, S_s {d['shepherd_area_m2']:.2f} m^2, "
        f"controller {d['controller']}, Omega0 {d['omega0_rad_s']:.6g} rad/s",
        f"simulated {res.times_s[-1] / res.period_s:.2f} periods ({len(res.impulse_per_orbit_Ns)} complete), "
        f"{res.nfev} evaluations" + (f"; stopped: debris left the {res.event} at t = {res.event_time_s:.1f} s"
                                      if res.event else ""),
        "steady amplitude (last period) x, y, z: " + _per_orbit(res.steady_amplitude_m, "m"),
        "impulse in the last orbit x, y, z:      " + _per_orbit(res.last_orbit_impulse_Ns, "N s"),
        f"formulas (eqs. 9, 12): A = {d['formula_amplitude_m']:.6g} m, I_P = {d['formula_impulse_per_orbit_Ns']:.6g} N s",
        f"total impulse {res.total_impulse_Ns:.6g} N s (control {np.sum(res.control_impulse_Ns):.6g}, "
        f"compensation thruster {res.compensation_impulse_Ns:.6g})",
        f"beam force on the debris ({d['beam_force_source']}"
        + (f", {d['beam_force_update']}; intercepted {d['intercepted_fraction']:.4g} of {d['beam_thrust_N']:.6g} N"
           if "beam_force_update" in d else "")
        + ") x, y, z: " + ", ".join(f"{v:.6g}" for v in d["beam_force_N"]) + " N",
    ]
    return "\n".join(lines)


def _summary_closed_loop(case, run) -> str:
    res = run.result
    d = case.pair.derived()
    px = res.extra.get("photo_pixels")
    lines = [f"closed loop: altitude {d['altitude_km']:g} km, controller {d['controller']}, one photo every "
             f"{res.update_interval_s:g} s" + (f" at {px[0]} x {px[1]} px" if px else "")
             + f", {res.duration_s / case.pair.model.orbit.period_s:.3g} periods",
             f"{'estimator':<10} {'dist rms m':>11} {'dist max m':>11} {'lat rms m':>11} {'lat max m':>11} "
             f"{'propellant kg':>14} {'|dF| mean N':>12} {'photos':>7}"]
    for r in res.runs.values():
        m = r.summary()
        lines.append(f"{m['estimator']:<10} {m['distance_error_rms_m']:11.4g} {m['distance_error_max_m']:11.4g} "
                     f"{m['lateral_error_rms_m']:11.4g} {m['lateral_error_max_m']:11.4g} {m['propellant_kg']:14.6g} "
                     f"{m['force_error_mean_N']:12.4g} {m['photos']:7d}" + (f"  stopped: {m['event']}" if m["event"] else ""))
    if res.extra.get("attitude"):
        lines.append(f"attitude integrated ({'detumbling law, ' if res.extra.get('detumbling') else ''}force table "
                     f"{res.extra.get('table_step_deg'):g} deg):")
        lines.append(f"{'estimator':<10} {'rate0 deg/s':>12} {'rate deg/s':>11} {'t to target s':>14} "
                     f"{'braking N s':>12} {'lost N s':>10} {'table |dF| N':>13}")
        for r in res.runs.values():
            m = r.summary()
            tt, te = m["time_to_target_s"], m["table_error_mean_N"]
            lines.append(f"{m['estimator']:<10} {m['initial_rate_deg_s']:12.4g} {m['final_rate_deg_s']:11.4g} "
                         f"{(f'{tt:.6g}' if tt is not None else 'not reached'):>14} {m['braking_impulse_Ns']:12.6g} "
                         f"{m['braking_impulse_lost_Ns']:10.3g} {(f'{te:.3g}' if te is not None else '-'):>13}")
    return "\n".join(lines)


def _summary_detumbling(case, run) -> str:
    d = case.derived()
    lines = [f"detumbling {d['target']} at {d['distance_m']:g} m, {d['altitude_km']:g} km, beam {d['beam_thrust_N']:.4g} N, "
             f"pointing limit {d['pointing_limit_deg']:g} deg (tilt table linearity error "
             f"{d.get('tilt_linearity_error', float('nan')):.3g} of |F|)",
             f"{'law':<8} {'rate0 deg/s':>12} {'rate deg/s':>11} {'t to target s':>14} {'|H| N m s':>10} "
             f"{'braking N s':>12} {'lost N s':>10}"]
    for r in run.results.values():
        m = r.as_dict()
        tt = m["time_to_target_s"]
        lines.append(f"{m['law']:<8} {m['initial_rate_deg_s']:12.4g} {m['final_rate_deg_s']:11.4g} "
                     f"{(f'{tt:.6g}' if tt is not None else 'not reached'):>14} {m['final_angular_momentum_Nms']:10.4g} "
                     f"{m['braking_impulse_Ns']:12.6g} {m['braking_impulse_lost_Ns']:10.3g}")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    cmd = COMMANDS["simulate"]
    if args.series and not args.json:
        raise ScenarioError("--series", "adds the time series to the --json output", "--json --series")
    case = cmd.read(load_scenario(args.scenario))
    if args.plot:  # before the work: the folder can be made and written
        check_output_dir(args.plot)
    bar = None
    try:
        from tqdm import tqdm

        if isinstance(case, DetumblingCase):
            bar = tqdm(total=1.0, unit="run", file=sys.stderr, disable=None, leave=False)
        else:
            total = case.settings.duration_s / case.model.orbit.period_s
            bar = tqdm(total=round(total, 3), unit="orbit", file=sys.stderr, disable=None, leave=False)
    except ImportError:  # pragma: no cover - tqdm is an optional extra
        pass

    def progress(frac: float) -> None:
        if bar is not None:
            bar.n = round(frac * bar.total, 3)
            bar.refresh()

    try:
        run = cmd.run(case, series=args.series, progress=progress)
    finally:
        if bar is not None:
            bar.close()
    if args.plot:
        with output_dir(args.plot) as out:  # a failure removes the figures this run made
            if isinstance(case, ClosedLoopCase):
                plot_closed_loop(run.result, out)
                if case.attitude is not None:
                    plot_attitude_loop(run.result, out)
            elif isinstance(case, DetumblingCase):
                plot_detumbling(run.results, out)
            else:
                plot_simulation(case, run.result, out)
    if args.json:
        print(json.dumps(run.as_dict(), indent=2, allow_nan=False))
    elif isinstance(case, ClosedLoopCase):
        print(_summary_closed_loop(case, run))
    elif isinstance(case, DetumblingCase):
        print(_summary_detumbling(case, run))
    else:
        print(_summary(case, run.result))
    return 0
