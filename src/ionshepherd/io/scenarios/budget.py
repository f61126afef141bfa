"""Scenario tables of the budget (seed 000): ``[orbit]``, ``[atmosphere]``, ``[shepherd]``, ``[debris]``,
``[compensator]`` and ``[out_of_plane]`` -> :class:`~ionshepherd.mission.budget.BudgetCase` (:func:`read_budget`).

The keys are documented in ``docs/scenario.md``, section "budget" (listed in :mod:`.tables`).  The
``simulate`` and ``campaign`` readers read these tables through :func:`read_budget` too, so every
command reads them the same way.
"""

from __future__ import annotations

import difflib
import math

import numpy as np

from ...constants import EARTH_EQUATORIAL_RADIUS_M, EARTH_ROTATION_RATE_RAD_S, MU_EARTH_M3_S2, SECONDS_PER_DAY
from ...errors import InputError, ScenarioError
from ...mission.budget import AIR_VELOCITY_MODELS, INTEGRATION_METHODS, Body, BudgetCase, BudgetConstants
from ...orbit.atmosphere import ConstantAtmosphere, ExponentialAtmosphere, MsisAtmosphere, VaryingMsisAtmosphere
from .. import sizes
from ..scenario import Scenario
from .tables import TABLES

__all__ = ["read_budget", "ATMOSPHERE_MODELS"]

ATMOSPHERE_MODELS = ("exponential", "msis", "constant")


def _atmosphere(sc: Scenario):
    t = sc.table("atmosphere", required=False)
    t.check_unknown(TABLES["atmosphere"])
    model = t.str("model", "exponential", choices=ATMOSPHERE_MODELS)
    msis_keys = ("f107", "f107a", "ap", "latitude_deg", "longitude_deg", "date", *WEATHER_KEYS)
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
    try:
        import pymsis  # noqa: F401
    except ImportError:  # pragma: no cover - depends on the install
        raise t.error("model", "'msis' needs pymsis, which is not installed",
                      "pip install 'ionshepherd[msis]', or model = 'exponential'") from None
    if "space_weather" in t:
        return _varying_msis(sc, t)
    for k in ("activity", "f107_kind"):
        if k in t:
            raise t.error(k, "is used only with space_weather", "remove the key, or set space_weather = 'FILE.csv' or 'cycle'")
    # msis at fixed indices: they must be given, so that pymsis never downloads space weather
    kw = dict(
        f107=t.float("f107", unit="sfu", positive=True, max=500.0),  # observed daily F10.7: up to ~370 sfu
        f107a=t.float("f107a", unit="sfu", positive=True, max=500.0),
        ap=t.float("ap", min=0.0, max=400.0),
        latitude_deg=t.float("latitude_deg", 0.0, unit="deg", min=-90.0, max=90.0),
        longitude_deg=t.float("longitude_deg", 0.0, unit="deg"),
        date=t.str("date", "2020-03-20T12:00"),
    )
    _check_date(t, kw["date"])
    return MsisAtmosphere(**kw)


#: [atmosphere] keys of the time-varying NRLMSIS (model = 'msis' with space_weather).
WEATHER_KEYS = ("space_weather", "activity", "f107_kind")


def _check_date(t, date: str) -> None:
    try:
        np.datetime64(date, "s")
    except (TypeError, ValueError):
        raise t.error("date", f"got {date!r}", "an ISO 8601 UTC date such as '2020-03-20T12:00'") from None


def _varying_msis(sc: Scenario, t):
    """``model = 'msis'`` with ``space_weather = 'FILE.csv'`` (CelesTrak layout) or ``'cycle'``: NRLMSIS with
    F10.7, F10.7a and Ap over time (:class:`~ionshepherd.orbit.atmosphere.VaryingMsisAtmosphere`).

    The reference epoch (``date``, used where no epoch is asked: the budget, ``simulate``) defaults to
    the campaign's start when the scenario has a ``[campaign]`` table (its ``start_date``, default
    2026-03-20T12:00), else to the file's first day (12:00 UTC) or, for the cycle, 2026-03-20T12:00.
    """
    from ...orbit.spaceweather import SolarCycle, jd_to_iso
    from ..spaceweather import F107_KINDS, read_space_weather

    for k in ("f107", "f107a", "ap"):
        if k in t:
            raise t.error(k, "is taken from space_weather", "remove the key, or remove space_weather for fixed indices")
    raw = t.raw("space_weather")
    if not isinstance(raw, str) or not raw.strip():
        raise t.error("space_weather", f"got {raw!r}", "'cycle' or the path of a CelesTrak space-weather CSV file")
    campaign = sc.data.get("campaign")
    start = None
    if isinstance(campaign, dict):  # a campaign starts at its start_date (default 2026-03-20T12:00)
        start = campaign.get("start_date", "2026-03-20T12:00")
    if raw == "cycle":
        if "f107_kind" in t:
            raise t.error("f107_kind", "is used only with a space-weather file", "remove the key")
        weather = SolarCycle(t.str("activity", "mean", choices=("low", "mean", "high")))
        default_date = start if isinstance(start, str) else "2026-03-20T12:00"
    else:
        if "activity" in t:
            raise t.error("activity", "is used only with space_weather = 'cycle'", "remove the key, or space_weather = 'cycle'")
        kind = t.str("f107_kind", "observed", choices=tuple(F107_KINDS))
        path = t.path("space_weather")
        try:
            weather = read_space_weather(path, f107=kind)
        except InputError as exc:
            raise t.error("space_weather", exc.problem, exc.fix) from None
        except ScenarioError as exc:  # the file's row and column, under the scenario's key
            raise t.error("space_weather", f"{exc.source}: {exc.where}: {exc.problem}", exc.fix) from None
        default_date = start if isinstance(start, str) else jd_to_iso(weather.span_jd[0])
    date = t.str("date", default_date)
    _check_date(t, date)
    from ...orbit.spaceweather import iso_to_jd

    lo, hi = weather.span_jd
    jd = iso_to_jd(date)
    if not (lo <= jd <= hi):
        where = "date" if "date" in t else "space_weather"
        raise t.error(where, f"the reference epoch {date} is outside {getattr(weather, 'source', 'the model')}'s span "
                      f"{jd_to_iso(lo)} to {jd_to_iso(hi)}",
                      "[atmosphere] date (and [campaign] start_date) inside the file's span, or another file")
    return VaryingMsisAtmosphere(weather, date, latitude_deg=t.float("latitude_deg", 0.0, unit="deg", min=-90.0, max=90.0),
                                 longitude_deg=t.float("longitude_deg", 0.0, unit="deg"))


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


def _check_nodes(orbit, h0_km: float, h1_km: float, step_km: float) -> None:
    """The size budget of the altitude grid (:mod:`ionshepherd.io.sizes`), before any node exists."""
    est = sizes.budget_estimate(sizes.budget_nodes(h0_km, h1_km, step_km))
    if sizes.fits(est.bytes):
        return
    allowed = sizes.memory_limit_bytes() / sizes.BYTES_PER["budget_node"] - 2.0
    if step_km < 1.0 and sizes.fits(sizes.budget_estimate(sizes.budget_nodes(h0_km, h1_km, 1.0)).bytes):
        sizes.check(orbit, "altitude_step_km", est, f"altitude_step_km >= {(h0_km - h1_km) / allowed:.3g} km")
    sizes.check(orbit, "start_altitude_km", est,
                f"a descent of at most {allowed * step_km:.3g} km (start_altitude_km - end_altitude_km) "
                f"at altitude_step_km = {step_km:g}")


def _check_compensation(sh, bc: BudgetCase) -> None:
    """Refuse, naming ``[shepherd]``'s key, a budget whose compensation thruster is never needed or too weak.

    :func:`~ionshepherd.mission.budget.compute_profile` raises this on ``compensation_max_thrust_N``
    even when the file does not set it: the cause is then the main thrust (or the bodies' drag).
    """
    from ...mission.budget import compute_profile

    try:
        compute_profile(bc, [bc.start_altitude_m])
    except InputError as exc:
        if exc.field != "compensation_max_thrust_N":
            raise sh.error(None, f"{exc.field}: {exc.problem}", exc.fix) from None
        if bc.compensation_max_thrust_N is not None and "never positive" not in exc.problem:
            raise sh.error("compensation_max_thrust_N", exc.problem, exc.fix) from None
        raise sh.error("main_thrust_N", f"is {bc.main_thrust_N:g} N: the compensation force (main thrust minus "
                       "the differential drag) is never positive on the descent, there is nothing to compensate",
                       "a main thrust above the differential drag (check also the masses and areas of "
                       "[shepherd] and [debris])") from None


def _shared(sc: Scenario, sh, key: str, default: float, checks: dict) -> float:
    """A ``[shepherd]`` key the campaign also has in ``[campaign]`` (``beam_efficiency``, ``main_isp_s``).

    ``[shepherd]``'s value, else ``[campaign]``'s (so that ``budget`` and ``campaign`` on one file use
    one value), else ``default``; both given and different: refused, naming both.
    """
    camp = sc.data.get("campaign")
    other = camp.get(key) if isinstance(camp, dict) else None
    if key not in sh:
        if other is None:
            return default
        return sc.table("campaign").float(key, **checks)
    value = sh.float(key, **checks)
    if other is not None and other != value:
        raise sh.error(key, f"is {value:g} here but [campaign] {key} = {other!r}",
                       f"one value: remove one of [shepherd] {key} and [campaign] {key}")
    return value


def read_budget(sc: Scenario, *, check_compensation: bool = True) -> BudgetCase:
    """Build a :class:`~ionshepherd.mission.budget.BudgetCase` from a scenario's tables.

    ``check_compensation`` (the ``budget`` command's reader): refuse a descent on which the compensation
    force is never positive (or above ``compensation_max_thrust_N``), naming ``[shepherd]``'s key; the
    ``simulate`` and ``campaign`` readers, which may not need the compensation thruster, pass False.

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
    rate = orbit.float("descent_rate_km_per_day", None, unit="km/day", positive=True)
    inc = orbit.float("inclination_deg", 90.0, unit="deg", min=0.0, max=180.0)
    step = orbit.float("altitude_step_km", 1.0, unit="km", positive=True)
    if step > h0 - h1:
        raise orbit.error("altitude_step_km", f"{step:g} km is longer than the descent ({h0 - h1:g} km)",
                          "a step shorter than start_altitude_km - end_altitude_km")
    _check_nodes(orbit, h0, h1, step)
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
    bc = BudgetCase(
        shepherd=body(sh),
        debris=body(de),
        main_thrust_N=sh.float("main_thrust_N", unit="N", nonnegative=True),
        compensation_isp_s=sh.float("compensation_isp_s", unit="s", positive=True),
        compensation_max_thrust_N=tmax,
        compensator_area_m2=co.float("area_m2", unit="m^2 (0 for no compensator)", nonnegative=True),
        start_altitude_m=h0 * 1e3,
        end_altitude_m=h1 * 1e3,
        descent_rate_m_s=None if rate is None else rate * 1e3 / SECONDS_PER_DAY,
        inclination_rad=math.radians(inc),
        max_amplitude_m=oop.float("max_amplitude_m", 0.5, unit="m", positive=True),
        damping_time_periods=oop.float("damping_time_periods", 0.2, unit="orbital periods", positive=True),
        control_isp_s=oop.float("control_isp_s", 220.0, unit="s", positive=True),
        atmosphere=_atmosphere(sc),
        constants=constants,
        air_velocity=air,
        integration=integration,
        altitude_step_m=step * 1e3,
        beam_efficiency=_shared(sc, sh, "beam_efficiency", 1.0, dict(positive=True, max=1.0)),
        main_isp_s=_shared(sc, sh, "main_isp_s", 3000.0, dict(unit="s", positive=True)),
    )
    if check_compensation:
        _check_compensation(sh, bc)
    return bc
