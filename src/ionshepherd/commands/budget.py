"""``ionshepherd budget SCENARIO.toml [--json] [--plot DIR]``: compensator and impulse budgets.

Reads the tables [orbit], [atmosphere], [shepherd], [debris], [compensator] and [out_of_plane]
(documented in ``docs/scenario.md``, section "budget"), runs :func:`ionshepherd.mission.budget.compute_budget`
and prints a summary, or with ``--json`` one JSON object; ``--plot DIR`` writes seed 000's figures
2, 3, 4, 7 and 8 for the scenario as PNG files.  The figure functions here are also used by the
reproduction report (:mod:`ionshepherd.reproduce.seed000_budget`).
"""

from __future__ import annotations

import argparse
import difflib
import json
import math
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ..constants import EARTH_EQUATORIAL_RADIUS_M, EARTH_ROTATION_RATE_RAD_S, MU_EARTH_M3_S2, SECONDS_PER_DAY
from ..errors import ScenarioError
from ..io.atomic import prepare_output_dir
from ..io.scenario import Scenario, load_scenario
from ..mission.budget import (
    AIR_VELOCITY_MODELS,
    INTEGRATION_METHODS,
    Body,
    BudgetCase,
    BudgetConstants,
    BudgetResult,
    compute_budget,
    forced_amplitude_m,
    orbital_rate_rad_s,
    phi_m_s2,
)
from ..orbit.atmosphere import ConstantAtmosphere, ExponentialAtmosphere, MsisAtmosphere

__all__ = ["add_parser", "run", "case_from_scenario", "result_to_json", "plot_figures",
           "plot_compensation_force", "plot_usage_coefficients", "plot_amplitude_vs_omega0",
           "plot_impulse_per_orbit", "plot_total_impulse", "TABLES"]

#: The tables this command reads, and the keys of each.
TABLES: dict[str, tuple[str, ...]] = {
    "orbit": ("start_altitude_km", "end_altitude_km", "descent_rate_km_per_day", "inclination_deg",
              "earth_radius_km", "mu_m3_s2", "earth_rotation_rate_rad_s", "altitude_step_km",
              "integration", "air_velocity"),
    "atmosphere": ("model", "f107", "f107a", "ap", "latitude_deg", "longitude_deg", "date", "density_kg_m3"),
    "shepherd": ("mass_kg", "area_m2", "drag_coefficient", "main_thrust_N", "compensation_isp_s",
                 "compensation_max_thrust_N"),
    "debris": ("mass_kg", "area_m2", "drag_coefficient"),
    "compensator": ("area_m2",),
    "out_of_plane": ("max_amplitude_m", "damping_time_periods", "control_isp_s"),
}

_ATMOSPHERE_MODELS = ("exponential", "msis", "constant")


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("budget", help="compensator, thruster and out-of-plane impulse budgets (seed 000)",
                       description="Impulse and propellant of the compensation thruster with and without an "
                       "aerodynamic compensator, and of the out-of-plane control (seed 000).")
    p.add_argument("scenario", help="scenario .toml file (tables [orbit], [atmosphere], [shepherd], [debris], "
                   "[compensator], [out_of_plane])")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the summary")
    p.add_argument("--plot", metavar="DIR", help="write figures 2, 3, 4, 7, 8 as PNG files into DIR")
    p.set_defaults(func=run)


# --- scenario -> case ----------------------------------------------------------------------------


def _atmosphere(sc: Scenario):
    t = sc.table("atmosphere", required=False)
    t.check_unknown(TABLES["atmosphere"])
    model = t.str("model", "exponential", choices=_ATMOSPHERE_MODELS)
    msis_keys = ("f107", "f107a", "ap", "latitude_deg", "longitude_deg", "date")
    if model != "msis":
        for k in msis_keys:
            if k in t:
                raise t.error(k, f"is used only by model = 'msis' (model is {model!r})", "remove the key or set model = 'msis'")
    if model != "constant" and "density_kg_m3" in t:
        raise t.error("density_kg_m3", f"is used only by model = 'constant' (model is {model!r})",
                      "remove the key or set model = 'constant'")
    if model == "exponential":
        return ExponentialAtmosphere()
    if model == "constant":
        return ConstantAtmosphere(t.float("density_kg_m3", unit="kg/m^3", nonnegative=True))
    # msis: the indices must be given, so that pymsis never downloads space weather
    kw = dict(
        f107=t.float("f107", unit="sfu", positive=True),
        f107a=t.float("f107a", unit="sfu", positive=True),
        ap=t.float("ap", min=0.0, max=400.0),
        latitude_deg=t.float("latitude_deg", 0.0, unit="deg", min=-90.0, max=90.0),
        longitude_deg=t.float("longitude_deg", 0.0, unit="deg"),
        date=t.str("date", "2020-03-20T12:00"),
    )
    try:
        np.datetime64(kw["date"], "s")
    except (TypeError, ValueError):
        raise t.error("date", f"got {kw['date']!r}", "an ISO 8601 UTC date such as '2020-03-20T12:00'") from None
    try:
        import pymsis  # noqa: F401
    except ImportError:  # pragma: no cover - depends on the install
        raise t.error("model", "'msis' needs pymsis, which is not installed",
                      "pip install 'ionshepherd[msis]', or model = 'exponential'") from None
    return MsisAtmosphere(**kw)


def _check_table_typos(sc: Scenario) -> None:
    """Refuse a top-level table that looks like a misspelt budget table (``[compensater]``).

    Other tables are left alone: one scenario file may also feed other commands (``[beam]``...).
    """
    for key in sc.data:
        if key in TABLES or not isinstance(sc.data[key], dict):
            continue
        close = difflib.get_close_matches(key, list(TABLES), n=1, cutoff=0.8)
        if close:
            raise ScenarioError(f"[{key}]", "unknown table", f"did you mean [{close[0]}]?", sc.source)


def case_from_scenario(sc: Scenario) -> BudgetCase:
    """Build a :class:`~ionshepherd.mission.budget.BudgetCase` from a scenario's tables.

    Raises
    ------
    ScenarioError
        For a missing, unknown or bad key, naming the table and key.
    """
    _check_table_typos(sc)
    orbit = sc.table("orbit")
    orbit.check_unknown(TABLES["orbit"])
    h0 = orbit.float("start_altitude_km", unit="km", positive=True)
    h1 = orbit.float("end_altitude_km", unit="km", nonnegative=True)
    if not h0 > h1:
        raise orbit.error("start_altitude_km", f"{h0:g} km is not above end_altitude_km = {h1:g} km",
                          "the descent's start above its end")
    if "descent_rate_km_per_day" in orbit.data:
        v = orbit.data["descent_rate_km_per_day"]
        if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v < 0:
            raise orbit.error("descent_rate_km_per_day", f"got {v!r}",
                              f"the rate of descent as a positive number (seed 000's v_h = -3 km/day is written 3; "
                              f"here {-v:g})")
    rate = orbit.float("descent_rate_km_per_day", unit="km/day", positive=True)
    inc = orbit.float("inclination_deg", 90.0, unit="deg", min=0.0, max=180.0)
    step = orbit.float("altitude_step_km", 1.0, unit="km", positive=True)
    if step > h0 - h1:
        raise orbit.error("altitude_step_km", f"{step:g} km is longer than the descent ({h0 - h1:g} km)",
                          "a step shorter than start_altitude_km - end_altitude_km")
    constants = BudgetConstants(
        earth_radius_m=orbit.float("earth_radius_km", EARTH_EQUATORIAL_RADIUS_M / 1e3, unit="km", positive=True) * 1e3,
        mu_m3_s2=orbit.float("mu_m3_s2", MU_EARTH_M3_S2, unit="m^3/s^2", positive=True),
        earth_rotation_rate_rad_s=orbit.float("earth_rotation_rate_rad_s", EARTH_ROTATION_RATE_RAD_S,
                                              unit="rad/s", nonnegative=True),
    )
    integration = orbit.str("integration", "exact", choices=INTEGRATION_METHODS)
    air = orbit.str("air_velocity", "exact", choices=AIR_VELOCITY_MODELS)

    sh = sc.table("shepherd")
    sh.check_unknown(TABLES["shepherd"])
    de = sc.table("debris")
    de.check_unknown(TABLES["debris"])
    co = sc.table("compensator")
    co.check_unknown(TABLES["compensator"])
    oop = sc.table("out_of_plane", required=False)
    oop.check_unknown(TABLES["out_of_plane"])

    def body(t):
        return Body(t.float("mass_kg", unit="kg", positive=True), t.float("area_m2", unit="m^2", nonnegative=True),
                    t.float("drag_coefficient", nonnegative=True))

    tmax = sh.float("compensation_max_thrust_N", None, unit="N", positive=True)
    return BudgetCase(
        shepherd=body(sh),
        debris=body(de),
        main_thrust_N=sh.float("main_thrust_N", unit="N", nonnegative=True),
        compensation_isp_s=sh.float("compensation_isp_s", unit="s", positive=True),
        compensation_max_thrust_N=tmax,
        compensator_area_m2=co.float("area_m2", unit="m^2 (0 for no compensator)", nonnegative=True),
        start_altitude_m=h0 * 1e3,
        end_altitude_m=h1 * 1e3,
        descent_rate_m_s=rate * 1e3 / SECONDS_PER_DAY,
        inclination_rad=math.radians(inc),
        max_amplitude_m=oop.float("max_amplitude_m", 0.5, unit="m", positive=True),
        damping_time_periods=oop.float("damping_time_periods", 0.2, unit="orbital periods", positive=True),
        control_isp_s=oop.float("control_isp_s", 220.0, unit="s", positive=True),
        atmosphere=_atmosphere(sc),
        constants=constants,
        air_velocity=air,
        integration=integration,
        altitude_step_m=step * 1e3,
    )


# --- output -------------------------------------------------------------------------------------


def result_to_json(res: BudgetResult) -> dict[str, Any]:
    """The ``--json`` object: :meth:`BudgetResult.as_dict` (kept for existing callers)."""
    return res.as_dict()


def _summary(res: BudgetResult) -> str:
    ip, op, case = res.in_plane, res.out_of_plane, res.case
    off = "never" if ip.thruster_off_altitude_m is None else f"{ip.thruster_off_altitude_m / 1e3:.2f} km"
    lines = [
        f"descent {case.start_altitude_m / 1e3:g} -> {case.end_altitude_m / 1e3:g} km, integration {case.integration}, "
        f"air velocity {case.air_velocity}, R_E {case.constants.earth_radius_m / 1e3:g} km",
        "compensation thruster           impulse (kN s)   propellant (kg)",
        f"  without compensator          {ip.impulse_without_Ns / 1e3:12.2f}   {ip.propellant_without_kg:12.3f}",
        f"  with compensator             {ip.impulse_with_Ns / 1e3:12.2f}   {ip.propellant_with_kg:12.3f}",
        f"  saved                        {ip.impulse_saved_Ns / 1e3:12.2f}   {ip.propellant_saved_kg:12.3f}",
        f"  thruster switches off at     {off}",
        f"out-of-plane control (Isp {op.control_isp_s:g} s)",
        f"  without compensator          {op.impulse_without_Ns / 1e3:12.3f}   {op.propellant_without_kg:12.3f}",
        f"  with compensator             {op.impulse_with_Ns / 1e3:12.3f}   {op.propellant_with_kg:12.3f}",
        f"  extra                        {op.impulse_extra_Ns / 1e3:12.3f}   {op.propellant_extra_kg:12.3f}",
    ]
    return "\n".join(lines)


# --- figures (seed 000, figures 2, 3, 4, 7, 8) ---------------------------------------------------


def _plt():
    from ..io.plotting import pyplot

    return pyplot()


def plot_compensation_force(res: BudgetResult, path: Path, *, title: str = "Compensation force (seed 000, fig. 2)"):
    """F_c(h), the compensator's full drag and the no-drag limit T_ep (1 + m_s/m_d), PNG at ``path``."""
    from ..io.plotting import save_figure

    plt = _plt()
    p, case = res.profile, res.case
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    h = p.altitude_m / 1e3
    ax.plot(h, p.compensation_force_N * 1e3, label="F_c (ours)")
    ax.plot(h, p.compensator_force_N * 1e3, "--", label="compensator drag, plates normal to flow")
    ax.axhline(case.main_thrust_N * (1 + case.shepherd.mass_kg / case.debris.mass_kg) * 1e3, color="grey", lw=0.8,
               ls=":", label="no-drag limit T_ep (1 + m_s/m_d)")
    if res.in_plane.thruster_off_altitude_m is not None:
        ax.axvline(res.in_plane.thruster_off_altitude_m / 1e3, color="k", lw=0.8, ls="-.", label="thruster off")
    ax.set_xlabel("altitude h, km")
    ax.set_ylabel("force, mN")
    ax.set_ylim(0, max(60.0, float(np.max(p.compensation_force_N)) * 1.5e3))
    ax.set_title(title)
    ax.legend(fontsize=8)
    return save_figure(fig, path)


def plot_usage_coefficients(res: BudgetResult, path: Path, *, published: Sequence[tuple[float, float]] = (),
                            title: str = "Usage coefficients (seed 000, fig. 3)"):
    """k_ec(h) and k_ac(h); ``published``: (altitude km, k_ac) points to overlay."""
    from ..io.plotting import save_figure

    plt = _plt()
    p = res.profile
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    h = p.altitude_m / 1e3
    ax.plot(h, p.k_ec, label="k_ec (thruster)")
    ax.plot(h, p.k_ac, "--", label="k_ac (compensator)")
    if published:
        hp, kp = zip(*published)
        ax.plot(hp, kp, "o", mfc="none", color="C3", label="k_ac S_a / S_a, seed 000 Table 3")
    ax.set_xlabel("altitude h, km")
    ax.set_ylabel("coefficient")
    ax.set_ylim(-0.05, 1.1)
    ax.set_title(title)
    ax.legend(fontsize=8)
    return save_figure(fig, path)


def plot_amplitude_vs_omega0(case: BudgetCase, altitude_m: float, areas_m2: Sequence[float], path: Path, *,
                             damping_periods: Sequence[float] = (0.2, 1.0),
                             published_mm: Sequence[float] = (), title: str | None = None):
    """A(Omega0) at one altitude for several shepherd areas S_s, with the A_max and t_D limits (fig. 4)."""
    from ..io.plotting import save_figure

    plt = _plt()
    c = case.constants
    r = c.earth_radius_m + altitude_m
    om = float(orbital_rate_rad_s(r, c.mu_m3_s2))
    rho = float(case.atmosphere.density_kg_m3(altitude_m))
    o0 = np.linspace(0.0, 0.012, 600)
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for j, s in enumerate(areas_m2):
        phi = float(phi_m_s2(rho, r, case.shepherd.drag_coefficient * s / case.shepherd.mass_kg,
                             case.debris.ballistic_m2_kg, case.inclination_rad, constants=c,
                             air_velocity=case.air_velocity))
        ax.plot(o0, forced_amplitude_m(phi, o0, om), label=f"S_s = {s:g} m^2")
    ax.axhline(case.max_amplitude_m, color="k", ls="--", lw=0.8, label=f"A = {case.max_amplitude_m:g} m")
    for f in damping_periods:
        ax.axvline(10 * om / (2 * math.pi * f), color="grey", lw=0.8, ls=":")
        ax.text(10 * om / (2 * math.pi * f), 0.02, f" t_D = {f:g} P", fontsize=7, transform=ax.get_xaxis_transform())
    if published_mm:
        x = 10 * om / (2 * math.pi * damping_periods[0])
        ax.plot([x] * len(published_mm), np.asarray(published_mm) / 1e3, "o", mfc="none", color="C3",
                label="amplitudes quoted in seed 000's text")
    ax.set_xlabel("Omega0, 1/s")
    ax.set_ylabel("forced amplitude A, m")
    ax.set_ylim(0, 1.0)
    ax.set_title(title or f"Forced amplitude at h = {altitude_m / 1e3:g} km (seed 000, fig. 4)")
    ax.legend(fontsize=8)
    return save_figure(fig, path)


def plot_impulse_per_orbit(res: BudgetResult, path: Path, *, published: Sequence[tuple[float, float]] = (),
                           title: str = "Impulse per orbit (seed 000, fig. 7)"):
    """I_P(h) with (1) and without (2) the compensator, and (3) their difference."""
    from ..io.plotting import save_figure

    plt = _plt()
    p = res.profile
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    h = p.altitude_m / 1e3
    ax.plot(h, p.impulse_per_orbit_with_Ns, label="1: I_P with compensator")
    ax.plot(h, p.impulse_per_orbit_without_Ns, "--", label="2: I_P,out without")
    ax.plot(h, p.impulse_per_orbit_with_Ns - p.impulse_per_orbit_without_Ns, ":", label="3: difference")
    if published:
        hp, ip = zip(*published)
        ax.plot(hp, ip, "o", mfc="none", color="C3", label="seed 000 Table 3 (simulation)")
    ax.set_xlabel("altitude h, km")
    ax.set_ylabel("impulse per orbit, N s")
    ax.set_title(title)
    ax.legend(fontsize=8)
    return save_figure(fig, path)


def cumulative_out_of_plane_impulse(res: BudgetResult) -> tuple[np.ndarray, np.ndarray]:
    """I_Sigma accumulated from the start of the descent down to each grid altitude, with and without (N s).

    Trapezoidal on the profile's grid (for plots; the totals come from the case's integration).
    """
    from scipy.integrate import cumulative_trapezoid

    p, case = res.profile, res.case
    scale = 4 * case.shepherd.mass_kg / (2 * math.pi * case.descent_rate_m_s)
    h = p.altitude_m[::-1]  # from the top down
    w = scale * -cumulative_trapezoid(p.phi_with_m_s2[::-1], h, initial=0.0)
    wo = scale * -cumulative_trapezoid(p.phi_without_m_s2[::-1], h, initial=0.0)
    return w[::-1], wo[::-1]


def plot_total_impulse(res: BudgetResult, path: Path, *, published_extra_Ns: float | None = None,
                       title: str = "Out-of-plane impulse over the descent (seed 000, fig. 8)"):
    """I_Sigma accumulated as the orbit descends, with (1), without (2) the compensator, difference (3)."""
    from ..io.plotting import save_figure

    plt = _plt()
    p = res.profile
    w, wo = cumulative_out_of_plane_impulse(res)
    h = p.altitude_m / 1e3
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ax.plot(h, w / 1e3, label="1: I_Sigma with compensator")
    ax.plot(h, wo / 1e3, "--", label="2: I_Sigma,out without")
    ax.plot(h, (w - wo) / 1e3, ":", label="3: difference")
    if published_extra_Ns is not None:
        ax.plot([p.altitude_m[0] / 1e3], [published_extra_Ns / 1e3], "o", mfc="none", color="C3",
                label=f"seed 000: {published_extra_Ns / 1e3:g} kN s extra")
    ax.invert_xaxis()
    ax.set_xlabel("altitude h, km (descending)")
    ax.set_ylabel("impulse, kN s")
    ax.set_title(title)
    ax.legend(fontsize=8)
    return save_figure(fig, path)


def plot_figures(res: BudgetResult, out_dir: Path) -> list[Path]:
    """Figures 2, 3, 4, 7, 8 of seed 000 for ``res`` (fig. 4 at the end altitude), PNG files in ``out_dir``."""
    out_dir = Path(out_dir)
    case = res.case
    h_end = case.end_altitude_m
    k_end = float(res.profile.k_ac[0])
    areas = sorted({case.shepherd.area_m2, case.shepherd.area_m2 + k_end * case.compensator_area_m2})
    return [
        plot_compensation_force(res, out_dir / "fig2_compensation_force.png"),
        plot_usage_coefficients(res, out_dir / "fig3_usage_coefficients.png"),
        plot_amplitude_vs_omega0(case, h_end, areas, out_dir / "fig4_amplitude_vs_omega0.png",
                                 damping_periods=(case.damping_time_periods,)),
        plot_impulse_per_orbit(res, out_dir / "fig7_impulse_per_orbit.png"),
        plot_total_impulse(res, out_dir / "fig8_total_impulse.png"),
    ]


def run(args: argparse.Namespace) -> int:
    sc = load_scenario(args.scenario)
    case = case_from_scenario(sc)
    res = compute_budget(case)
    if args.plot:
        out = prepare_output_dir(args.plot)
        plot_figures(res, out)
    if args.json:
        print(json.dumps(result_to_json(res), indent=2))
    else:
        print(_summary(res))
    return 0
