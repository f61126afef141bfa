"""``ionshepherd simulate SCENARIO.toml [--json] [--series] [--plot DIR]``: relative motion of the pair.

Argument parsing and printing only.  The budget tables and [simulation] (``docs/scenario.md``) are
read by :func:`ionshepherd.io.scenarios.read_simulation`; :func:`ionshepherd.registry.run_simulate`
runs :func:`ionshepherd.orbit.simulate.simulate`, with a progress bar on stderr when tqdm is
installed and stderr is a terminal; ``--plot DIR`` writes :func:`ionshepherd.io.plots.simulate.plot_simulation`.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from ..io.atomic import check_output_dir, output_dir
from ..io.scenario import load_scenario
from ..io.scenarios.simulation import (
    SimulationCase,
)
from ..io.plots.simulate import plot_simulation
from ..orbit.simulate import SimulationResult
from ..registry import COMMANDS

__all__ = ["add_parser", "run"]


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("simulate", help=COMMANDS["simulate"].help,
                       description="Integrate seed 000's relative equations (1)-(4) with its control law (7) "
                       "or an in-plane law, at a fixed altitude.")
    p.add_argument("scenario", help="scenario .toml file (the budget tables plus [simulation])")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the summary")
    p.add_argument("--series", action="store_true", help="with --json: include the time series")
    p.add_argument("--plot", metavar="DIR", help="write z(t), u_z(t) and the in-plane offsets as PNG files into DIR")
    p.set_defaults(func=run)


def _summary(case: SimulationCase, res: SimulationResult) -> str:
    d = case.derived()
    lines = [
        f"altitude {d['altitude_km']:g} km, period {d['period_s']:.1f} s, S_s {d['shepherd_area_m2']:.2f} m^2, "
        f"controller {d['controller']}, Omega0 {d['omega0_rad_s']:.6g} rad/s",
        f"simulated {res.times_s[-1] / res.period_s:.2f} periods ({len(res.impulse_per_orbit_Ns)} complete), "
        f"{res.nfev} evaluations" + (f"; stopped: debris left the {res.event} at t = {res.event_time_s:.1f} s"
                                      if res.event else ""),
        "steady amplitude (last period) x, y, z: " + ", ".join(f"{v:.6g}" for v in res.steady_amplitude_m) + " m",
        "impulse in the last orbit x, y, z:      " + ", ".join(f"{v:.6g}" for v in res.last_orbit_impulse_Ns) + " N s",
        f"formulas (eqs. 9, 12): A = {d['formula_amplitude_m']:.6g} m, I_P = {d['formula_impulse_per_orbit_Ns']:.6g} N s",
        f"total impulse {res.total_impulse_Ns:.6g} N s (control {np.sum(res.control_impulse_Ns):.6g}, "
        f"compensation thruster {res.compensation_impulse_Ns:.6g})",
        f"beam force on the debris ({d['beam_force_source']}"
        + (f", {d['beam_force_update']}; intercepted {d['intercepted_fraction']:.4g} of {d['beam_thrust_N']:.6g} N"
           if "beam_force_update" in d else "")
        + ") x, y, z: " + ", ".join(f"{v:.6g}" for v in d["beam_force_N"]) + " N",
    ]
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    cmd = COMMANDS["simulate"]
    case = cmd.read(load_scenario(args.scenario))
    if args.plot:  # before the work: the folder can be made and written
        check_output_dir(args.plot)
    bar = None
    try:
        from tqdm import tqdm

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
            plot_simulation(case, run.result, out)
    if args.json:
        print(json.dumps(run.as_dict(), indent=2, allow_nan=False))
    else:
        print(_summary(case, run.result))
    return 0
