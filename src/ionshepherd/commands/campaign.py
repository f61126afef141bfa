"""``ionshepherd campaign SCENARIO.toml [--json] [--plot DIR] [--checkpoint FILE] [--resume]``: a whole de-orbit.

Reads the budget tables ([orbit], [atmosphere], [shepherd], [debris], [compensator], [out_of_plane],
through :func:`ionshepherd.commands.budget.case_from_scenario`, so every command reads them the same
way; ``[orbit] descent_rate_km_per_day`` is optional here, the campaign computes its own descent),
optionally [beam] and [target] (:mod:`ionshepherd.io.beam_scenario`: the beam force then follows the
debris' attitude and shape), and [campaign] (``docs/scenario.md``, section "campaign").  Runs
:func:`ionshepherd.mission.campaign.run_campaign` with a tqdm progress bar on stderr.

Checkpoints: with ``--checkpoint FILE`` the campaign's state is written atomically (``.npz``) every
``--checkpoint-every`` seconds of wall time, at the end, and when interrupted (Ctrl-C); ``--resume``
continues from it, bit for bit (the campaign is integrated in independent segments, see
:mod:`ionshepherd.mission.campaign`).  A checkpoint records a hash of the scenario and is refused
for a different one.  Without ``--resume`` an existing FILE is replaced only if it is a checkpoint
of the same scenario and mode, or with ``--overwrite``.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ScenarioError
from ..frames import KRYLOV_CONVENTIONS, check_rotation_matrix, krylov_matrices
from ..io.atomic import atomic_path, prepare_output_dir
from ..io.beam_scenario import KNOWN_TABLES, compound_from_table, plume_from_table, target_from_table
from ..io.scenario import Scenario, load_scenario
from ..mission.campaign import (
    IN_PLANE_CONTROLLERS,
    MODES,
    CampaignCase,
    CampaignResult,
    CampaignState,
    run_campaign,
    run_windows,
)
from ..mission.campaign_geometry import ForceTableSpec, julian_date, solid_inertia_kg_m2
from .budget import case_from_scenario

__all__ = ["add_parser", "run", "CAMPAIGN_KEYS", "campaign_from_scenario", "CampaignScenario", "plot_campaign",
           "scenario_hash", "write_checkpoint", "read_checkpoint", "check_checkpoint_target"]

#: Keys of the [campaign] table (units in docs/scenario.md, section "campaign").
CAMPAIGN_KEYS = (
    "mode", "beam_efficiency", "main_isp_s", "eccentricity", "argument_of_perigee_deg", "raan_deg", "drag",
    "rotating_atmosphere", "eclipses", "start_date", "nominal_position_m", "in_plane_control",
    "out_of_plane_control", "control_max_thrust_N", "min_distance_m", "max_distance_m", "max_pointing_deg",
    "segment_days", "averaged_step_days", "max_duration_days", "rtol", "sample_s", "attitude", "initial_krylov_deg",
    "rotation_convention", "initial_rotation_matrix", "initial_rate_deg_s", "debris_inertia_kg_m2",
    "force_table_step_deg", "force_table_distances_m", "force_contour", "windows_km", "window_days", "orbit_nodes",
    "attitude_nodes",
)

#: [target] shapes whose default force_contour is "silhouette" (they may be non-convex); the
#: primitives (cylinder, box, sphere, plate, frustum) are convex and default to "convex".
NONCONVEX_SHAPES = ("compound", "mesh")

#: Placeholder for the budget reader when [orbit] has no descent rate (the campaign computes its own).
_PLACEHOLDER_RATE_KM_DAY = 1.0


class CampaignScenario:
    """A scenario turned into a :class:`CampaignCase`, the mode and the resolved windows."""

    def __init__(self, case: CampaignCase, mode: str, windows_m: list[float], window_s: float, source: str | None):
        self.case, self.mode, self.windows_m, self.window_s, self.source = case, mode, windows_m, window_s, source


def _budget_case(sc: Scenario):
    orbit = sc.data.get("orbit")
    if isinstance(orbit, dict) and "descent_rate_km_per_day" not in orbit:
        data = dict(sc.data)
        data["orbit"] = {**orbit, "descent_rate_km_per_day": _PLACEHOLDER_RATE_KM_DAY}
        return case_from_scenario(Scenario(data, sc.source))
    return case_from_scenario(sc)


#: Largest relative difference between ``[debris] mass_kg`` and a compound target's mass.
MASS_TOLERANCE = 0.01


def _compound_target(sc: Scenario):
    """The :class:`~ionshepherd.beam.compound.CompoundTarget` of ``[target] shape = "compound"``, else None."""
    if "target" not in sc:
        return None
    tt = sc.table("target")
    if "shape" not in tt or tt.raw("shape") != "compound":
        return None
    return compound_from_table(tt, tt.str("name", "compound"))


def _debris_mass_from_compound(sc: Scenario, comp) -> Scenario:
    """``[debris] mass_kg`` from a compound target when omitted; refused when it differs by more than 1 %."""
    m = float(comp.mass.mass_kg)
    de = sc.data.get("debris")
    if not isinstance(de, dict):
        return sc
    if "mass_kg" not in de:
        data = dict(sc.data)
        data["debris"] = {**de, "mass_kg": m}
        return Scenario(data, sc.source)
    given = sc.table("debris").float("mass_kg", unit="kg", positive=True)
    if abs(given - m) > MASS_TOLERANCE * m:
        raise sc.table("debris").error(
            "mass_kg", f"is {given:g} kg but the compound [target]'s parts weigh {m:g} kg "
            f"({100 * (given - m) / m:+.1f} %)",
            f"the parts' mass within {100 * MASS_TOLERANCE:g} % (or omit [debris] mass_kg to take it from the parts)")
    return sc


def campaign_from_scenario(sc: Scenario) -> CampaignScenario:
    """Build the campaign inputs from a scenario (budget tables, optional [beam]/[target], [campaign]).

    Raises
    ------
    ScenarioError
        For a missing, unknown or bad key, naming the table and key.
    """
    sc.check_tables(KNOWN_TABLES)
    comp = _compound_target(sc)
    if comp is not None:
        sc = _debris_mass_from_compound(sc, comp)
    bc = _budget_case(sc)
    t = sc.table("campaign", required=False)
    t.check_unknown(CAMPAIGN_KEYS)
    mode = t.str("mode", "averaged", choices=MODES)
    R = bc.constants.earth_radius_m
    nominal = t.array("nominal_position_m", np.array([0.0, -20.0, 0.0]), shape=(3,), unit="m")
    d = float(np.linalg.norm(nominal))
    if d == 0:
        raise t.error("nominal_position_m", "is [0, 0, 0]", "the debris' position relative to the shepherd, m")
    has_target = "target" in sc
    if has_target and "beam_efficiency" in t:
        raise t.error("beam_efficiency", "is computed from [beam] and [target] when a [target] is given",
                      "remove beam_efficiency, or remove [target] for a constant efficiency")
    if "beam" in sc and not has_target:
        raise ScenarioError("[target]", "missing table: [beam] is given but no [target]",
                            "a [target] table (the beam force then follows its attitude), or remove [beam]",
                            sc.source)
    table = inertia = None
    attitude = t.str("attitude", "free", choices=("free", "held"))
    if "initial_krylov_deg" in t and "initial_rotation_matrix" in t:
        raise t.error("initial_rotation_matrix", "give initial_krylov_deg or initial_rotation_matrix, not both")
    if "initial_rotation_matrix" in t:
        A = t.array("initial_rotation_matrix", shape=(3, 3))
        try:
            A = check_rotation_matrix(A, "initial_rotation_matrix")
        except ValueError as exc:
            raise t.error("initial_rotation_matrix", str(exc), "a proper rotation matrix (rows), body to thruster")
    else:
        conv = t.str("rotation_convention", "seed-example", choices=KRYLOV_CONVENTIONS)
        k = t.array("initial_krylov_deg", np.zeros(3), shape=(3,), unit="deg")
        A = krylov_matrices(np.radians(k)[None], conv)[0]
    rate = np.radians(t.array("initial_rate_deg_s", np.zeros(3), shape=(3,), unit="deg/s"))
    if has_target:
        plume, _ = plume_from_table(sc.table("beam"))
        if plume.model != "conical":
            raise sc.table("beam").error("model", "the campaign's force table uses the conical plume",
                                         "model = 'conical'")
        ttab = sc.table("target")
        shape = ttab.raw("shape") if "shape" in ttab else None
        target = comp.target if comp is not None else target_from_table(ttab)
        default_d = [0.8 * d, d, 1.25 * d]
        dists = t.array("force_table_distances_m", np.array(default_d), unit="m", positive=True)
        if dists.ndim != 1 or len(dists) < 1:
            raise t.error("force_table_distances_m", f"has shape {dists.shape}", "a list of distances in m")
        step = t.float("force_table_step_deg", 5.0, unit="deg", positive=True, max=30.0)
        # compound and mesh targets may be non-convex: the convex hull would overstate the force
        default_contour = "silhouette" if shape in NONCONVEX_SHAPES else "convex"
        contour = t.str("force_contour", default_contour, choices=("convex", "concave", "silhouette"))
        try:
            table = ForceTableSpec(target, plume, tuple(dists), step_deg=step, contour=contour)
        except ValueError as exc:
            key = getattr(exc, "field", "force_table_distances_m")
            raise t.error(key if key in CAMPAIGN_KEYS else "force_table_distances_m", getattr(exc, "problem", str(exc)),
                          getattr(exc, "fix", None)) from None
        if "debris_inertia_kg_m2" in t:
            v = t.raw("debris_inertia_kg_m2")
            inertia = (t.array("debris_inertia_kg_m2", shape=(3,), unit="kg m^2", positive=True)
                       if isinstance(v, list) and v and not isinstance(v[0], list)
                       else t.array("debris_inertia_kg_m2", shape=(3, 3), unit="kg m^2"))
        elif comp is not None:  # the parts' own mass properties (inertia about the combined centre of mass)
            inertia = np.asarray(comp.mass.inertia_kg_m2, dtype=float)
        elif attitude == "free":
            try:
                inertia = solid_inertia_kg_m2(target, bc.debris.mass_kg)
            except ValueError as exc:
                raise t.error("debris_inertia_kg_m2", getattr(exc, "problem", str(exc)), getattr(exc, "fix", None)) from None
    else:
        for key in ("debris_inertia_kg_m2", "force_table_distances_m", "force_table_step_deg", "force_contour"):
            if key in t:
                raise t.error(key, "is used only with a [target] table", f"remove {key}, or add [beam] and [target]")
    pt = t.float("max_pointing_deg", None, unit="deg", positive=True, max=89.9)
    eclipses = t.bool("eclipses", False)
    date = t.str("start_date", "2026-03-20T12:00")
    try:
        jd = julian_date(date)
    except ValueError:
        raise t.error("start_date", f"got {date!r}", "an ISO 8601 UTC date such as '2026-03-20T12:00'") from None
    windows = t.array("windows_km", np.zeros(0), unit="km")
    if windows.ndim != 1:
        raise t.error("windows_km", f"has shape {windows.shape}", "a list of altitudes in km")
    for h in windows:
        if not (bc.end_altitude_m < h * 1e3 <= bc.start_altitude_m):
            raise t.error("windows_km", f"{h:g} km is outside the descent ({bc.end_altitude_m / 1e3:g}-"
                          f"{bc.start_altitude_m / 1e3:g} km)", "altitudes within the descent")
    ecc = t.float("eccentricity", 0.0, min=0.0)
    if ecc >= 1:
        raise t.error("eccentricity", f"got {ecc!r}", "0 <= e < 1")
    perigee = (R + bc.start_altitude_m) * (1 - ecc) - R
    if perigee < 100e3:
        raise t.error("eccentricity", f"the initial perigee is at {perigee / 1e3:.1f} km", "a perigee above 100 km")
    min_d = t.float("min_distance_m", 0.0, unit="m", nonnegative=True)
    max_d = t.float("max_distance_m", math.inf, unit="m", positive=True) if "max_distance_m" in t else math.inf
    if not (min_d < d < max_d):
        raise t.error("nominal_position_m", f"|L_n| = {d:g} m is outside [min_distance_m, max_distance_m] = "
                      f"[{min_d:g}, {max_d:g}] m", "a nominal distance between the limits")
    try:
        case = CampaignCase(
            budget=bc,
            beam_efficiency=t.float("beam_efficiency", 1.0, positive=True, max=1.0),
            force_table=table,
            inertia_kg_m2=inertia,
            initial_attitude=A,
            initial_rate_rad_s=rate,
            attitude=attitude,
            main_isp_s=t.float("main_isp_s", 3000.0, unit="s", positive=True),
            eccentricity=ecc,
            argument_of_perigee_rad=math.radians(t.float("argument_of_perigee_deg", 0.0, unit="deg")),
            raan_rad=math.radians(t.float("raan_deg", 0.0, unit="deg")),
            drag=t.bool("drag", True),
            rotating_atmosphere=t.bool("rotating_atmosphere", True),
            eclipses=eclipses,
            start_jd=jd,
            nominal_position_m=nominal,
            in_plane_control=t.str("in_plane_control", "binomial", choices=IN_PLANE_CONTROLLERS),
            out_of_plane_control=t.bool("out_of_plane_control", True),
            control_max_thrust_N=t.float("control_max_thrust_N", math.inf, unit="N", positive=True),
            min_distance_m=min_d,
            max_distance_m=max_d,
            max_pointing_rad=None if pt is None else math.radians(pt),
            segment_s=t.float("segment_days", 1.0, unit="days", positive=True, max=100.0) * 86400.0,
            averaged_step_s=t.float("averaged_step_days", 1.0, unit="days", positive=True, max=10.0) * 86400.0,
            max_duration_s=t.float("max_duration_days", 7305.0, unit="days", positive=True) * 86400.0,
            rtol=t.float("rtol", 1e-9, positive=True, max=1e-4),
            sample_s=t.float("sample_s", 120.0, unit="s", positive=True),
            orbit_nodes=t.int("orbit_nodes", 64, min=8, max=4096),
            attitude_nodes=t.int("attitude_nodes", 36, min=8, max=720),
        )
    except ScenarioError:
        raise
    except ValueError as exc:  # InputError from the library: name its key
        field = getattr(exc, "field", None)
        raise t.error(field, getattr(exc, "problem", str(exc)), getattr(exc, "fix", None)) from None
    window_s = t.float("window_days", 1.0, unit="days", positive=True, max=100.0) * 86400.0
    return CampaignScenario(case, mode, [float(h) * 1e3 for h in windows], window_s, sc.source)


# --- checkpoints -----------------------------------------------------------------------------


def scenario_hash(sc: Scenario, mode: str) -> str:
    """SHA-256 of the parsed scenario (canonical JSON) and the mode: a checkpoint belongs to one campaign."""
    text = json.dumps(sc.data, sort_keys=True, default=str) + "|" + mode
    return hashlib.sha256(text.encode()).hexdigest()


def write_checkpoint(path: str | Path, state: CampaignState, digest: str) -> Path:
    """Write the state atomically as ``.npz`` (the previous checkpoint stays intact until the move)."""
    arrays = state.to_arrays()
    arrays["_scenario_sha256"] = np.array(digest)
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)
    return Path(path)


def read_checkpoint(path: str | Path, digest: str) -> CampaignState:
    p = Path(path)
    if not p.exists():
        raise ScenarioError("--resume", f"checkpoint {str(p)!r} not found", "the --checkpoint file of an earlier run")
    try:
        with np.load(p, allow_pickle=False) as d:
            data = {k: d[k] for k in d.files}
    except (OSError, ValueError) as exc:
        raise ScenarioError("--resume", f"cannot read checkpoint {str(p)!r}: {exc}", "a file written by --checkpoint") from None
    if str(data.get("_scenario_sha256")) != digest:
        raise ScenarioError("--resume", f"checkpoint {str(p)!r} was written for another scenario or mode",
                            "resume with the same scenario file and mode, or start afresh without --resume")
    return CampaignState.from_arrays(data)


def check_checkpoint_target(path: str | Path, digest: str, overwrite: bool = False) -> None:
    """Refuse to start a fresh campaign over an existing file that is not this scenario's checkpoint.

    An existing ``FILE`` is replaced only when it is an ionshepherd checkpoint written for the same
    scenario and mode, or when ``overwrite`` (``--overwrite``) is given.
    """
    p = Path(path)
    if overwrite or not p.exists():
        return
    if p.is_dir():
        raise ScenarioError("--checkpoint", f"{str(p)!r} is a directory", "a file name for the checkpoint (.npz)")
    ok = False
    try:
        with np.load(p, allow_pickle=False) as d:
            ok = "_scenario_sha256" in d.files and str(d["_scenario_sha256"]) == digest
    except Exception:  # not an .npz (a scenario, anything else): refuse below
        ok = False
    if not ok:
        raise ScenarioError("--checkpoint", f"{str(p)!r} exists and is not a checkpoint of this scenario and mode",
                            "a new file name, --resume to continue it, or --overwrite to replace it")


# --- plots -----------------------------------------------------------------------------------


def plot_campaign(res: CampaignResult, out_dir: str | Path, *, prefix: str = "campaign") -> list[Path]:
    """Figures against time and altitude: altitude, efficiency, compensator, impulses, relative position, attitude."""
    from ..io.plotting import pyplot, save_figure

    plt = pyplot()
    out = Path(out_dir)
    h = res.history
    days = h["time_s"] / 86400.0
    alt = h["altitude_m"] / 1e3
    paths = []

    def two(name, series, ylabel, title, logy=False):
        fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
        for ax, x, xl in ((axes[0], days, "time, days"), (axes[1], alt, "altitude, km")):
            for lab, y in series:
                ax.plot(x, y, lw=1.2, label=lab)
            ax.set_xlabel(xl)
            ax.set_ylabel(ylabel)
            ax.grid(alpha=0.3)
            if logy:
                ax.set_yscale("log")
        axes[1].invert_xaxis()
        if len(series) > 1:
            axes[0].legend(fontsize=8)
        fig.suptitle(f"{title} ({res.mode})", fontsize=10)
        paths.append(save_figure(fig, out / f"{prefix}_{name}.png"))

    fig, ax = plt.subplots(figsize=(6, 3.6))
    ax.plot(days, alt, lw=1.2)
    ax.set_xlabel("time, days")
    ax.set_ylabel("altitude a - R_E, km")
    ax.grid(alpha=0.3)
    ax.set_title(f"descent: {res.duration_s / 86400:.1f} days ({res.mode})", fontsize=10)
    paths.append(save_figure(fig, out / f"{prefix}_altitude.png"))
    two("efficiency", [("segment mean", h["efficiency"]), ("min", h["efficiency_min"]), ("max", h["efficiency_max"])],
        "force on debris / beam thrust", "momentum-transfer efficiency")
    two("compensator", [("compensation thrust, mN", h["compensation_thrust_N"] * 1e3),
                        ("k_ac x 10", h["k_ac"] * 10), ("plate angle / 10 deg", np.degrees(h["plate_angle_rad"]) / 10)],
        "", "compensation thruster and compensator")
    two("impulse", [("main (beam)", h["main_Ns"] / 1e3), ("compensation", h["compensation_Ns"] / 1e3),
                    ("control x+y+z", (h["control_x_Ns"] + h["control_y_Ns"] + h["control_z_Ns"]) / 1e3)],
        "cumulative impulse, kN s", "impulse per thruster")
    if res.mode == "resolved":
        om = h["offset_max_m"]
        two("relative_position", [(f"max |{c} - {c}_n|", om[:, j]) for j, c in enumerate("xyz")],
            "m", "relative position, per-segment maximum offset")
        if res.case.attitude_resolved:
            two("attitude", [("spin rate, deg/s", np.degrees(h["spin_rate_rad_s"]))], "deg/s", "debris spin rate")
    return paths


# --- the command -----------------------------------------------------------------------------


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("campaign", help="the whole de-orbit campaign: orbit decay, thrusters, compensator, attitude",
                       description="Simulate a de-orbit campaign from the start to the end altitude, averaged or "
                       "resolved, with checkpoints that can be resumed.")
    p.add_argument("scenario", help="scenario .toml file (budget tables, optional [beam]/[target], [campaign])")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the summary")
    p.add_argument("--plot", metavar="DIR", help="write the figures (against time and altitude) as PNG into DIR")
    p.add_argument("--mode", choices=MODES, help="override [campaign] mode")
    p.add_argument("--checkpoint", metavar="FILE", help="write the campaign's state to FILE (.npz) at intervals")
    p.add_argument("--checkpoint-every", metavar="SECONDS", type=float, default=30.0,
                   help="wall-clock interval between checkpoints (default 30 s)")
    p.add_argument("--resume", action="store_true", help="continue from --checkpoint FILE")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing --checkpoint FILE that is not a checkpoint of this scenario")
    p.add_argument("--max-segments", type=int, default=None, help=argparse.SUPPRESS)  # tests: pause after N
    p.set_defaults(func=run)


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
        f"control {prop['control']:.3f} kg",
        f"efficiency mean {s['efficiency']['mean']:.4f}; compensator mean k_ac {s['compensator']['mean_k_ac']:.3f}; "
        f"eclipse fraction {s['eclipse_fraction']:.3f}",
    ]
    if "relative_position" in s:
        rp = s["relative_position"]
        lines.append("max offset x, y, z: " + ", ".join(f"{v:.4g}" for v in rp["offset_max_m"]) +
                     f" m; min distance {rp['min_distance_m']:.3f} m")
    return "\n".join(lines)


def _finite_json(obj):
    """NaN and infinity become null (JSON has no NaN)."""
    if isinstance(obj, dict):
        return {k: _finite_json(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite_json(v) for v in obj]
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, np.integer):
        return int(obj)
    return obj


def _windows_json(cs: CampaignScenario) -> list[dict[str, Any]]:
    out = []
    for w in run_windows(cs.case, cs.windows_m, cs.window_s):
        out.append({"altitude_km": w.altitude_m / 1e3, "duration_days": w.duration_s / 86400,
                    "descent_rate_km_day": [v * 86.4 for v in w.descent_rate_m_s],
                    "compensation_thrust_N": list(w.compensation_thrust_N), "main_thrust_N": list(w.main_thrust_N),
                    "control_force_N": list(w.control_force_N), "efficiency": list(w.efficiency),
                    "offset_max_m": w.offset_max_m.tolist(), "relative_differences": w.relative_differences(),
                    "columns": ["averaged", "resolved"]})
    return out


def run(args: argparse.Namespace) -> int:
    sc = load_scenario(args.scenario)
    cs = campaign_from_scenario(sc)
    mode = args.mode or cs.mode
    if args.resume and not args.checkpoint:
        raise ScenarioError("--resume", "needs --checkpoint FILE", "the checkpoint file to continue from")
    if not (args.checkpoint_every > 0):  # NaN too
        raise ScenarioError("--checkpoint-every", f"got {args.checkpoint_every!r}", "a positive interval in s")
    digest = scenario_hash(sc, mode)
    state = read_checkpoint(args.checkpoint, digest) if args.resume else None
    if args.checkpoint and not args.resume:
        check_checkpoint_target(args.checkpoint, digest, getattr(args, "overwrite", False))
    out = prepare_output_dir(args.plot) if args.plot else None
    bc = cs.case.budget
    span_km = (bc.start_altitude_m - bc.end_altitude_m) / 1e3
    bar = None
    try:
        from tqdm import tqdm

        bar = tqdm(total=round(span_km, 1), unit="km", file=sys.stderr, disable=None, leave=False,
                   desc=f"campaign ({mode})")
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
        res = run_campaign(cs.case, mode, state=state, on_segment=on_segment, max_segments=args.max_segments,
                           progress=progress)
    except KeyboardInterrupt:
        if args.checkpoint and last["state"] is not None:
            write_checkpoint(args.checkpoint, last["state"], digest)
            print(f"ionshepherd campaign: checkpoint of segment {last['state'].segment} written to {args.checkpoint}",
                  file=sys.stderr)
        raise
    finally:
        if bar is not None:
            bar.close()
    if args.checkpoint:
        write_checkpoint(args.checkpoint, res.state, digest)
    if res.paused:
        print(f"ionshepherd campaign: paused after segment {res.state.segment}"
              + (f"; continue with --resume --checkpoint {args.checkpoint}" if args.checkpoint else ""),
              file=sys.stderr)
    elif not res.complete:
        print(f"ionshepherd campaign: {res.status} (at {res.final_altitude_m / 1e3:.2f} km after "
              f"{res.duration_s / 86400:.1f} days; end altitude {bc.end_altitude_m / 1e3:g} km): not complete",
              file=sys.stderr)
    if out is not None:
        plot_campaign(res, out)
    warn = res.propellant_warning()
    if warn:
        print(f"ionshepherd campaign: warning: {warn}", file=sys.stderr)
    if args.json:
        d = res.summary()
        if cs.windows_m and res.complete:
            d["windows"] = _windows_json(cs)
        print(json.dumps(_finite_json(d), indent=2, allow_nan=False))
    else:
        print(_summary_text(res))
        if cs.windows_m and res.complete:
            for w in _windows_json(cs):
                print(f"window at {w['altitude_km']:g} km ({w['duration_days']:g} d), averaged vs resolved: descent "
                      f"{w['descent_rate_km_day'][0]:.4f} / {w['descent_rate_km_day'][1]:.4f} km/day, compensation "
                      f"{w['compensation_thrust_N'][0] * 1e3:.4f} / {w['compensation_thrust_N'][1] * 1e3:.4f} mN, "
                      f"efficiency {w['efficiency'][0]:.4f} / {w['efficiency'][1]:.4f}")
    return 0 if res.complete else 3
