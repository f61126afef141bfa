"""``ionshepherd campaign SCENARIO.toml [--json] [--plot DIR] [--checkpoint FILE] [--resume]``: a whole de-orbit.

Argument parsing and printing only.  The budget tables, optional [beam] and [target], and [campaign]
(``docs/scenario.md``, section "campaign") are read by :func:`ionshepherd.io.scenarios.read_campaign`;
:func:`ionshepherd.registry.run_campaign` runs :func:`ionshepherd.mission.campaign.run_campaign`
with a tqdm progress bar on stderr; the figures are :func:`ionshepherd.io.plots.campaign.plot_campaign`.

Checkpoints (:mod:`ionshepherd.io.checkpoint`): with ``--checkpoint FILE`` the campaign's state is written atomically (``.npz``) every
``--checkpoint-every`` seconds of wall time, at the end, and when interrupted (Ctrl-C); ``--resume``
continues from it, bit for bit (the campaign is integrated in independent segments, see
:mod:`ionshepherd.mission.campaign`).  A checkpoint records a hash of the scenario and is refused
for a different one.  Without ``--resume`` an existing FILE is replaced only if it is a checkpoint
of the same scenario and mode, or, with ``--overwrite``, a checkpoint of another one; a file that is
not a checkpoint is never replaced.  SIGTERM is handled as Ctrl-C (a final checkpoint, then exit
code 143; 130 for Ctrl-C).  The checkpoint and ``--plot`` destinations are checked before the
campaign runs; a failure while plotting removes the figures this run made.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import signal
import sys
import threading
import time
from dataclasses import replace
from typing import Iterator

from ..errors import IonShepherdError, ScenarioError, interrupt_of
from ..io.atomic import check_output_dir, check_output_file, output_dir
from ..io.checkpoint import (
    check_checkpoint_target,
    read_checkpoint,
    scenario_hash,
    write_checkpoint,
)
from ..io.plots.campaign import plot_campaign
from ..io.scenario import load_scenario
from ..mission.campaign import MODES, CampaignResult, CampaignState
from ..registry import COMMANDS, campaign_windows

__all__ = ["add_parser", "run"]


#: ``--checkpoint-every``'s default, s of wall time.
CHECKPOINT_EVERY_S = 30.0

def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("campaign", help=COMMANDS["campaign"].help,
                       description="Simulate a de-orbit campaign from the start to the end altitude, averaged or "
                       "resolved, with checkpoints that can be resumed; see the \"Campaigns\" and \"Scenario files\" pages "
                       "of the ionshepherd documentation.")
    p.add_argument("scenario", help="scenario .toml file (budget tables, optional [beam]/[target], [campaign])")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the summary")
    p.add_argument("--plot", metavar="DIR", help="write the figures (against time and altitude) as PNG into DIR")
    p.add_argument("--mode", choices=MODES, help="override [campaign] mode")
    p.add_argument("--checkpoint", metavar="FILE", help="write the campaign's state to FILE (.npz) at intervals")
    p.add_argument("--checkpoint-every", metavar="SECONDS", type=float, default=None,
                   help="wall-clock interval between checkpoints (default 30 s)")
    p.add_argument("--resume", action="store_true", help="continue from --checkpoint FILE")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing --checkpoint FILE that is a checkpoint of another scenario or mode "
                   "(a file that is not a checkpoint is never replaced)")
    p.add_argument("--weather-band", action="store_true",
                   help="also run the campaign under low, mean and high solar activity (NRLMSIS with the smooth "
                   "solar-cycle model) and report the band (with --plot: campaign_weather_band.png)")
    p.add_argument("--max-segments", type=int, default=None, help=argparse.SUPPRESS)  # tests: pause after N
    p.set_defaults(func=run)


def _estimators_text(run) -> str:
    """The table of ``[estimator] estimators`` (one resolved run each)."""
    cmp = run.comparison
    r0 = next(iter(cmp.runs.values()))
    lines = [f"resolved campaign flown by {len(cmp.runs)} estimators, {r0.duration_s / 86400:.3g} days each"]
    if cmp.table is not None:
        t = cmp.table.as_dict()
        lines.append(f"camera table: {t['photos']} photos at {t['pixels'][0]} x {t['pixels'][1]} px on a "
                     f"{t['step_deg']:g} deg grid at {', '.join(f'{d:g}' for d in t['distances_m'])} m in "
                     f"{t['build_seconds']:.1f} s; photo error per thrust rms {t['error_per_thrust_rms']:.3g}, "
                     f"max {t['error_per_thrust_max']:.3g}" + (f"; {t['clipped_photos']} photos clipped"
                                                              if t["clipped_photos"] else ""))
    if run.photo_noise_force_N is not None:
        lines.append(f"photo noise ([render] noise_sigma, not in the table): {run.photo_noise_force_N:.3g} N rms per photo")
    lines.append(f"{'estimator':<10} {'dist rms m':>11} {'dist max m':>11} {'lat rms m':>11} {'lat max m':>11} "
                 f"{'prop comp kg':>13} {'prop ctl kg':>12} {'prop tot kg':>12} {'|dF| rms N':>11} {'|dF| max N':>11}")
    for m in cmp.rows():
        lines.append(f"{m['estimator']:<10} {m['distance_error_rms_m']:11.4g} {m['distance_error_max_m']:11.4g} "
                     f"{m['lateral_error_rms_m']:11.4g} {m['lateral_error_max_m']:11.4g} "
                     f"{m['propellant_compensation_kg']:13.6g} {m['propellant_control_kg']:12.6g} "
                     f"{m['propellant_total_kg']:12.6g} {m['force_error_rms_N']:11.4g} {m['force_error_max_N']:11.4g}")
    for name, r in cmp.runs.items():
        if not r.complete:
            lines.append(f"{name}: {r.status}")
    return "\n".join(lines)


def _run_estimators(args: argparse.Namespace, cmd, cs, mode: str) -> int:
    """``[estimator]`` with several estimators: the comparison (no checkpoints: each run is a short window)."""
    for flag, used in (("--checkpoint", args.checkpoint), ("--resume", args.resume), ("--weather-band", args.weather_band)):
        if used:
            raise ScenarioError(flag, "does not apply to a comparison of [estimator] estimators",
                                f"remove {flag}, or list one name in [estimator] estimators")
    if args.plot:
        check_output_dir(args.plot)
    run = cmd.run(cs, mode=mode)
    if args.plot:
        from ..io.plots.campaign_estimator import plot_campaign_estimators

        with output_dir(args.plot) as out:
            plot_campaign_estimators(run.comparison, out)
    if args.json:
        print(json.dumps(run.as_dict(), indent=2, allow_nan=False))
    else:
        print(_estimators_text(run))
    return 0 if run.complete else 3


def _summary_text(res: CampaignResult) -> str:
    s = res.summary()
    imp, prop = s["impulse_Ns"], s["propellant_kg"]
    lines = [
        f"{s['mode']} campaign: {s['status']} after {s['duration_days']:.2f} days, "
        f"final altitude {s['final_altitude_km']:.2f} km",
        f"debris Delta-v from the beam {s['delta_v_m_s']:.2f} m/s (drag {s['delta_v_drag_m_s']:.2f} m/s)",
        f"impulse: main {imp['main'] / 1e3:.2f} kN s, compensation {imp['compensation'] / 1e3:.2f} kN s, "
        f"control {imp['control'] / 1e3:.3f} kN s (unmet {imp['unmet']:.3g} N s)",
        f"propellant: main {prop['main']:.2f} kg, compensation {prop['compensation']:.2f} kg, "
        f"control {prop['control']:.3f} kg, total {prop['total']:.2f} kg"
        + (f" of a {s['tank_kg']:g} kg tank" if s["tank_kg"] is not None and s["tank_kg"] != float("inf") else ""),
        f"masses: shepherd {s['mass_kg']['shepherd_initial']:g} -> {s['mass_kg']['shepherd_final']:.2f} kg"
        + ("" if s["mass_depletion"] else " (held constant: mass_depletion = false)")
        + f", debris {s['mass_kg']['debris']:g} kg; shepherd Delta-v {s['shepherd_delta_v_m_s']:.1f} m/s "
        f"(rocket equation {s['shepherd_delta_v_tsiolkovsky_m_s']:.1f} m/s)",
        f"compensation thrust: max {s['compensator']['max_compensation_thrust_N'] * 1e3:.2f} mN, mean "
        f"{s['compensator']['mean_compensation_thrust_N'] * 1e3:.2f} mN",
        f"gravity {s['gravity']}; atmosphere {s['atmosphere']}",
        f"efficiency mean {s['efficiency']['mean']:.4f}; compensator mean k_ac {s['compensator']['mean_k_ac']:.3f}; "
        f"eclipse fraction {s['eclipse_fraction']:.3f}",
    ]
    if "relative_position" in s:
        rp = s["relative_position"]
        lines.append("max offset x, y, z: " + ", ".join(f"{v:.4g}" for v in rp["offset_max_m"]) +
                     f" m; min distance {rp['min_distance_m']:.3f} m")
    if "estimator" in s:
        e = s["estimator"]
        lines.append(f"estimator {e['kind']}: distance error rms {e['distance_error_rms_m']:.4g} m (max "
                     f"{e['distance_error_max_m']:.4g}), lateral rms {e['lateral_error_rms_m']:.4g} m (max "
                     f"{e['lateral_error_max_m']:.4g}), force-estimate error rms {e['force_error_rms_N']:.4g} N (max "
                     f"{e['force_error_max_N']:.4g})")
    return "\n".join(lines)


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread like Ctrl-C so that the campaign stops the same way; the
    command line ends with :attr:`exit_code` (128 + 15)."""

    exit_code = 128 + signal.SIGTERM


def _raise_terminated(signum, frame) -> None:
    raise Terminated()


@contextlib.contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    """While the campaign runs, SIGTERM raises :class:`Terminated` (only the main thread can set a
    handler; elsewhere the signal keeps its handler)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


@contextlib.contextmanager
def _no_sigterm() -> Iterator[None]:
    """Hold SIGTERM back while the final checkpoint is written (a second signal must not cut it)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending = []
    old = signal.signal(signal.SIGTERM, lambda signum, frame: pending.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def done_km(state: CampaignState | None, start_altitude_m: float, span_km: float) -> float:
    """How much of the descent a resumed ``state`` has done already, km (0 for a fresh campaign).

    The progress bar starts there (tqdm's ``initial``), so that its rate and ETA count only the
    descent of this run over the time of this run.
    """
    if state is None:
        return 0.0
    km = (start_altitude_m - float(state.history["altitude_m"][-1])) / 1e3
    return round(min(max(km, 0.0), span_km), 1)


def _weather_band(args: argparse.Namespace, cs, mode: str):
    """``--weather-band``: the campaign under low, mean and high activity (:mod:`ionshepherd.mission.campaign.band`)."""
    if not getattr(args, "weather_band", False):
        return None
    from ..mission.campaign.band import run_band

    band = run_band(cs.case, mode)
    if args.plot:
        from ..io.plots.weather import plot_weather_band

        with output_dir(args.plot) as out:
            plot_weather_band(band, out)
    return band


def run(args: argparse.Namespace) -> int:
    cmd = COMMANDS["campaign"]
    sc = load_scenario(args.scenario)
    cs = cmd.read(sc)
    mode = args.mode or cs.mode
    if getattr(cs, "estimators", None) and mode != "resolved":
        raise ScenarioError("--mode", f"is {mode!r} but [estimator] flies the resolved model", "--mode resolved")
    if len(getattr(cs, "estimators", None) or ()) > 1:
        return _run_estimators(args, cmd, cs, mode)
    if args.resume and not args.checkpoint:
        raise ScenarioError("--resume", "needs --checkpoint FILE", "the checkpoint file to continue from")
    if args.checkpoint_every is not None and not args.checkpoint:
        raise ScenarioError("--checkpoint-every", "needs --checkpoint FILE", "the file to write the checkpoints to")
    if args.checkpoint_every is None:
        args.checkpoint_every = CHECKPOINT_EVERY_S
    if not (args.checkpoint_every > 0):  # NaN too
        raise ScenarioError("--checkpoint-every", f"got {args.checkpoint_every!r}", "a positive interval in s")
    digest = scenario_hash(sc, mode)
    state = read_checkpoint(args.checkpoint, digest) if args.resume else None
    if args.checkpoint:  # every destination is checked before the campaign runs
        if args.resume:
            check_output_file(args.checkpoint)
        else:
            check_checkpoint_target(args.checkpoint, digest, getattr(args, "overwrite", False))
    if args.plot:
        check_output_dir(args.plot)
    bc = cs.case.budget
    span_km = (bc.start_altitude_m - bc.end_altitude_m) / 1e3
    bar = None
    try:
        from tqdm import tqdm

        bar = tqdm(total=round(span_km, 1), initial=done_km(state, bc.start_altitude_m, span_km), unit="km",
                   file=sys.stderr, disable=None, leave=False, desc=f"campaign ({mode})")
    except ImportError:  # pragma: no cover - tqdm is a dependency, but keep the command usable
        pass

    def progress(frac: float) -> None:
        if bar is not None:
            bar.n = round(frac * span_km, 1)
            bar.refresh()

    last = {"state": state, "written": time.monotonic()}

    def on_segment(st: CampaignState) -> None:
        last["state"] = st
        if args.checkpoint and time.monotonic() - last["written"] >= args.checkpoint_every:
            write_checkpoint(args.checkpoint, st, digest)
            last["written"] = time.monotonic()

    try:
        with _sigterm_as_interrupt():
            run = cmd.run(cs, mode=mode, state=state, on_segment=on_segment, max_segments=args.max_segments,
                          progress=progress, windows=False)
    except (KeyboardInterrupt, SystemError) as exc:  # Ctrl-C, or SIGTERM (Terminated)
        interrupt = interrupt_of(exc)
        if interrupt is None:
            raise
        if args.checkpoint and last["state"] is not None:
            with _no_sigterm():
                write_checkpoint(args.checkpoint, last["state"], digest)
            print(f"ionshepherd campaign: checkpoint of segment {last['state'].segment} written to {args.checkpoint}",
                  file=sys.stderr)
        raise interrupt from None
    finally:
        if bar is not None:
            bar.close()
    res = run.result
    late_error = None
    if args.checkpoint:
        try:
            write_checkpoint(args.checkpoint, res.state, digest)
        except (OSError, IonShepherdError) as exc:  # the result is printed all the same; the error then ends the run
            late_error = exc
    if res.paused:
        print(f"ionshepherd campaign: paused after segment {res.state.segment}"
              + (f"; continue with --resume --checkpoint {args.checkpoint}" if args.checkpoint else ""),
              file=sys.stderr)
    elif not res.complete:
        print(f"ionshepherd campaign: {res.status} (at {res.final_altitude_m / 1e3:.2f} km after "
              f"{res.duration_s / 86400:.1f} days; end altitude {bc.end_altitude_m / 1e3:g} km): not complete",
              file=sys.stderr)
    if args.plot:
        with output_dir(args.plot) as out:
            plot_campaign(res, out)
    warn = res.propellant_warning()
    if warn:
        print(f"ionshepherd campaign: warning: {warn}", file=sys.stderr)
    run = replace(run, windows=campaign_windows(cs, res))
    band = _weather_band(args, cs, mode)
    if args.json:
        out = run.as_dict()
        if band is not None:
            out["weather_band"] = band.as_dict()
        print(json.dumps(out, indent=2, allow_nan=False))
    else:
        print(_summary_text(res))
        if band is not None:
            print("solar activity band: " + "; ".join(
                f"{k} {v['duration_days']:.1f} days (F10.7a {v['f107a_sfu']['mean']:.0f} sfu)"
                for k, v in band.as_dict()["activities"].items()))
        if run.windows:
            for w in run.window_dicts():
                print(f"window at {w['altitude_km']:g} km ({w['duration_days']:g} d), averaged vs resolved: descent "
                      f"{w['descent_rate_km_day'][0]:.4f} / {w['descent_rate_km_day'][1]:.4f} km/day, compensation "
                      f"{w['compensation_thrust_N'][0] * 1e3:.4f} / {w['compensation_thrust_N'][1] * 1e3:.4f} mN, "
                      f"efficiency {w['efficiency'][0]:.4f} / {w['efficiency'][1]:.4f}")
    if late_error is not None:
        sys.stdout.flush()
        raise late_error
    return 0 if res.complete else 3
