"""The ``[campaign]`` table (with the budget tables and optional ``[beam]``/``[target]``) -> :class:`CampaignScenario`.

Reads the budget tables through :func:`.budget.read_budget` (``[orbit] descent_rate_km_per_day`` is
optional here, the campaign computes its own descent), optionally ``[beam]`` and ``[target]``
(:mod:`.beam`: the beam force then follows the debris' attitude and shape) and ``[campaign]``
(``docs/scenario.md``, section "campaign") and optionally ``[estimator]`` with ``[camera]`` and
``[render]`` (the force estimated on board, resolved: ``docs/closed-loop.md``).  A reader does no heavy
work: the force table is a :class:`~ionshepherd.beam.force.table.ForceTableSpec` and the camera table a
:class:`~ionshepherd.mission.onboard.camera_table.CameraTableSpec`, built on first use.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ...errors import ScenarioError
from ...frames import KRYLOV_CONVENTIONS, check_rotation_matrix, krylov_matrices
from ...mission.campaign import GRAVITY_MODELS, IN_PLANE_CONTROLLERS, MODES, CampaignCase
from ...beam.force.table import ForceTableSpec
from ...mission.campaign import solid_inertia_kg_m2
from ...orbit.ephemeris import julian_date
from .. import sizes
from ..scenario import Scenario
from .beam import compound_from_table, plume_from_table, target_from_table
from .budget import read_budget
from .tables import CAMPAIGN_ESTIMATOR_KEYS, CAMPAIGN_KEYS, KNOWN_TABLES

__all__ = ["CampaignScenario", "read_campaign", "NONCONVEX_SHAPES", "MASS_TOLERANCE"]

#: [target] shapes whose default force_contour is "silhouette" (they may be non-convex); the
#: primitives (cylinder, box, sphere, plate, frustum) are convex and default to "convex".
NONCONVEX_SHAPES = ("compound", "mesh")

#: Placeholder for the budget reader when [orbit] has no descent rate (the campaign computes its own).
_PLACEHOLDER_RATE_KM_DAY = 1.0


class CampaignScenario:
    """A scenario turned into a :class:`CampaignCase`, the mode and the resolved windows."""

    def __init__(self, case: CampaignCase, mode: str, windows_m: list[float], window_s: float, source: str | None,
                 estimators: tuple | None = None, noise_sigma: float = 0.0):
        self.case, self.mode, self.windows_m, self.window_s, self.source = case, mode, windows_m, window_s, source
        #: ``[estimator] estimators`` (None without [estimator]); the case carries the first
        self.estimators, self.noise_sigma = estimators, noise_sigma

    def compare(self, *, mode: str | None = None, progress=None) -> "CampaignEstimatorRun":
        """The campaign flown by each of ``[estimator] estimators`` over ``max_duration_days``
        (:func:`~ionshepherd.mission.campaign.compare_campaign_estimators`)."""
        from ...mission.campaign import compare_campaign_estimators
        from ...mission.onboard.camera_table import photo_noise_force_N

        case = self.case
        res = compare_campaign_estimators(case, self.estimators, mode=mode or self.mode, progress=progress,
                                          duration_s=case.max_duration_s)
        noise = None
        spec = case.estimator.camera_table
        if self.noise_sigma > 0 and spec is not None:  # the random error a photo's noise adds (not in the table)
            noise = photo_noise_force_N(spec, case.initial_attitude[2], float(np.linalg.norm(case.nominal_position_m)),
                                        self.noise_sigma, thrust_N=case.thrust_N)
        return CampaignEstimatorRun(self, res, noise)

    def __repr__(self) -> str:
        bc = self.case.budget
        return (f"CampaignScenario({self.mode}, {bc.start_altitude_m / 1e3:g} -> {bc.end_altitude_m / 1e3:g} km, "
                f"{len(self.windows_m)} window(s))")


class CampaignEstimatorRun:
    """``campaign`` with several ``[estimator] estimators``: the
    :class:`~ionshepherd.mission.campaign.EstimatorComparison` (one resolved run each)."""

    def __init__(self, scenario, comparison, photo_noise_force_N: float | None = None):
        self.scenario, self.comparison, self.photo_noise_force_N = scenario, comparison, photo_noise_force_N

    @property
    def complete(self) -> bool:
        return self.comparison.complete

    def as_dict(self) -> dict:
        from ..results import finite_json

        d = self.comparison.as_dict()
        d["photo_noise_force_N"] = self.photo_noise_force_N
        return finite_json(d)

    def to_dataframe(self):
        return self.comparison.to_dataframe()

    def __repr__(self) -> str:
        return f"CampaignEstimatorRun({list(self.comparison.runs)})"


def _camera_table(sc: Scenario, t, target, plume, table_spec, nominal_d: float, contour: str):
    """``[camera]`` (+ ``[render]``, ``[estimator] photo_pixels``, ``table_step_deg``, ``table_distances_m``) ->
    the :class:`~ionshepherd.mission.onboard.camera_table.CameraTableSpec` and the render noise."""
    from ...mission.onboard.camera_table import CameraTableSpec
    from ...mission.onboard.estimator import camera_at_resolution
    from .beam import plume_from_table
    from .camera import camera_from_table, render_settings_from_table

    if "camera" not in sc:
        raise t.error("estimators", "name 'camera' or 'filtered' but the file has no [camera] table",
                      "add [camera] (docs/scenario.md), or estimators = ['truth', 'nominal']")
    ct = sc.table("camera")
    cs = camera_from_table(ct)
    rs = render_settings_from_table(sc.table("render", required=False))
    pix = t.int("photo_pixels", None, min=16, max=4096) if "photo_pixels" in t else None
    cam = camera_at_resolution(cs.camera, pix)
    step = t.float("table_step_deg", table_spec.step_deg, unit="deg", positive=True, max=30.0)
    if abs(180.0 / step - round(180.0 / step)) > 1e-9:
        raise t.error("table_step_deg", f"got {step:g}", "a step dividing 180 deg (5, 10, 15, 20, 30)")
    dists = t.array("table_distances_m", np.array([nominal_d]), unit="m", positive=True)
    if dists.ndim != 1 or len(dists) < 1:
        raise t.error("table_distances_m", f"has shape {dists.shape}", "a list of distances in m")
    # the whole target must be in the photo in every attitude: its bounding sphere seen from the camera
    ext, dmin = float(target.extent_m), float(dists.min())
    if not dmin > ext:
        raise t.error("table_distances_m", f"{dmin:g} m is inside the target's extent ({ext:g} m)",
                      "distances larger than the target's largest half-size")
    need = math.degrees(math.asin(ext / dmin) + math.atan(float(np.linalg.norm(cam.offset_m[:2])) / dmin)
                        + math.radians(float(np.max(np.abs(cam.misalignment_deg[:2])))))
    half = 0.5 * min(cam.field_of_view_deg)
    if need > half:
        raise ct.error("focal_length_m", f"the camera's half field of view is {half:.3g} deg but the target "
                       f"(extent {ext:.3g} m) at {dmin:g} m needs {need:.3g} deg in some attitudes",
                       "a shorter focal_length_m or a larger pixel_size_m (or [estimator] table_distances_m farther)")
    po = {k: v for k, v in cs.pipeline_options().items() if k not in ("z0_m", "lidar_distance_m", "center_of_mass_m")}
    spec = CameraTableSpec(target, plume, cam, tuple(float(v) for v in dists), step_deg=step,
                           render_options=dict(rs.options), pipeline_options=po,
                           center_of_mass_known=t.bool("center_of_mass_known", True),
                           projection_distance_m=float(plume_from_table(sc.table("beam"))[1]), contour=contour)
    return spec, float(rs.options.get("noise_sigma", 0.0))


def _estimator(sc: Scenario, mode: str, table_spec, windows, nominal_d: float):
    """``[estimator]`` -> (CampaignEstimator of the first name, the names, the render noise) or (None, None, 0)."""
    from ...mission.campaign import ESTIMATORS, CampaignEstimator

    if "estimator" not in sc:
        return None, None, 0.0
    t = sc.table("estimator")
    t.check_unknown(CAMPAIGN_ESTIMATOR_KEYS)
    raw = t.names("estimators", ESTIMATORS, list(ESTIMATORS))
    if mode != "resolved":
        raise sc.table("campaign", required=False).error(
            "mode", f"is {mode!r} but [estimator] flies the resolved model (the averaged one keeps the formation "
            "perfectly)", "mode = 'resolved', or remove [estimator]")
    if len(windows):
        raise sc.table("campaign").error("windows_km", "compares the averaged and resolved models; with [estimator] "
                                         "the campaign compares estimators", "remove windows_km, or [estimator]")
    spec, noise = None, 0.0
    if any(v in ("camera", "filtered") for v in raw):
        if table_spec is None:
            raise t.error("estimators", "name 'camera' or 'filtered' but the campaign has no [target] to photograph",
                          "add [beam] and [target], or estimators = ['truth', 'nominal']")
        spec, noise = _camera_table(sc, t, table_spec.target, table_spec.plume, table_spec, nominal_d,
                                    table_spec.contour)
    est = CampaignEstimator(raw[0], spec,
                            filter_time_constant_s=t.float("filter_time_constant_s", 300.0, unit="s", positive=True),
                            feed_forward=t.bool("feed_forward", True))
    return est, tuple(raw), noise


def _budget_case(sc: Scenario):
    orbit = sc.data.get("orbit")
    if isinstance(orbit, dict) and "descent_rate_km_per_day" not in orbit:
        data = dict(sc.data)
        data["orbit"] = {**orbit, "descent_rate_km_per_day": _PLACEHOLDER_RATE_KM_DAY}
        return read_budget(Scenario(data, sc.source), check_compensation=False)
    return read_budget(sc, check_compensation=False)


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


#: CampaignCase's argument -> the (table, key) of the scenario that sets it, where the names differ.
_CASE_KEYS = {
    "main_thrust_N": ("shepherd", "main_thrust_N"),
    "segment_s": ("campaign", "segment_days"),
    "averaged_step_s": ("campaign", "averaged_step_days"),
    "max_duration_s": ("campaign", "max_duration_days"),
    "max_pointing_rad": ("campaign", "max_pointing_deg"),
    "initial_attitude": ("campaign", "initial_krylov_deg"),
    "initial_rate_rad_s": ("campaign", "initial_rate_deg_s"),
    "inertia_kg_m2": ("campaign", "debris_inertia_kg_m2"),
    "argument_of_perigee_rad": ("campaign", "argument_of_perigee_deg"),
    "raan_rad": ("campaign", "raan_deg"),
}


def _scenario_key(field: str | None) -> tuple[str, str | None]:
    """The (table, key) a library field names: ``main_thrust_N`` is ``[shepherd]``'s, ``segment_s`` is
    ``[campaign] segment_days``; a key of ``[campaign]`` is itself; anything else names the table."""
    if field in _CASE_KEYS:
        return _CASE_KEYS[field]
    if field in CAMPAIGN_KEYS:
        return "campaign", field
    return "campaign", None


def _check_sizes(t, max_duration_s: float, segment_s: float, sample_s: float) -> None:
    """The size budget of the history (one row a segment) and of a resolved segment's samples."""
    est = sizes.campaign_estimate(max_duration_s, segment_s)
    allowed = sizes.memory_limit_bytes() / sizes.BYTES_PER["history_row"]
    if not sizes.fits(est.bytes):
        if segment_s < 86400.0 and sizes.fits(sizes.campaign_estimate(max_duration_s, 86400.0).bytes):
            sizes.check(t, "segment_days", est, f"segment_days >= {max_duration_s / allowed / 86400.0:.3g}")
        sizes.check(t, "max_duration_days", est, f"max_duration_days <= {allowed * segment_s / 86400.0:.3g}")
    est = sizes.resolved_samples_estimate(segment_s, sample_s)
    allowed = sizes.memory_limit_bytes() / sizes.BYTES_PER["resolved_sample"]
    sizes.check(t, "sample_s", est, f"sample_s >= {segment_s / allowed:.3g} s at segment_days = {segment_s / 86400:g}")


def read_campaign(sc: Scenario) -> CampaignScenario:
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
    from ...orbit.simulate import MAX_LINEARISATION_SCALE

    d_max = MAX_LINEARISATION_SCALE * (R + 100e3)  # the pair's relative motion is seed 000's linearised one
    if d > d_max:
        raise t.error("nominal_position_m", f"|L_n| = {d:.6g} m is beyond the linearised relative motion's "
                      f"{MAX_LINEARISATION_SCALE:g} of the orbit radius", f"a separation below {d_max:.6g} m")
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
    if np.degrees(np.linalg.norm(rate)) > 360.0:
        raise t.error("initial_rate_deg_s", f"|w| = {np.degrees(np.linalg.norm(rate)):g} deg/s",
                      "at most 360 deg/s (debris tumbles at up to a few tens of deg/s)")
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
        est = sizes.force_table_estimate(len(dists), step, len(target.vertices_m))
        if not sizes.fits(est.bytes):
            per = sizes.force_table_estimate(1, step, len(target.vertices_m)).bytes
            if step < 5.0 and sizes.fits(sizes.force_table_estimate(len(dists), 5.0, len(target.vertices_m)).bytes):
                sizes.check(t, "force_table_step_deg", est, "a coarser force_table_step_deg (5 deg is the default)")
            sizes.check(t, "force_table_distances_m", est, f"at most {max(int(sizes.memory_limit_bytes() // per), 1)} "
                        f"distances at force_table_step_deg = {step:g}, or fewer [target] segments")
        try:
            table = ForceTableSpec(target, plume, tuple(dists), step_deg=step, contour=contour)
        except ValueError as exc:
            key = getattr(exc, "field", "force_table_distances_m")
            raise t.error(key if key in CAMPAIGN_KEYS else "force_table_distances_m", getattr(exc, "problem", str(exc)),
                          getattr(exc, "fix", None)) from None
        if "debris_inertia_kg_m2" in t:
            inertia = t.inertia("debris_inertia_kg_m2")
        elif comp is not None:  # the parts' own mass properties (inertia about the combined centre of mass)
            inertia = np.asarray(comp.mass.inertia_kg_m2, dtype=float)
        elif attitude == "free":
            try:
                inertia = solid_inertia_kg_m2(target, bc.debris.mass_kg)
            except ValueError as exc:
                raise t.error("debris_inertia_kg_m2", getattr(exc, "problem", str(exc)), getattr(exc, "fix", None)) from None
    else:
        for key in ("debris_inertia_kg_m2", "force_table_distances_m", "force_table_step_deg", "force_contour",
                    "initial_rate_deg_s", "initial_krylov_deg", "initial_rotation_matrix", "attitude"):
            if key in t:  # without a target the beam force is a constant efficiency: no attitude to set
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
    if perigee < 100e3 and bc.start_altitude_m < 100e3:
        raise sc.table("orbit").error("start_altitude_km", f"got {bc.start_altitude_m / 1e3:g} km: the initial "
                                      "perigee would be below 100 km", "a start altitude above 100 km")
    if perigee < 100e3:
        raise t.error("eccentricity", f"the initial perigee is at {perigee / 1e3:.1f} km", "a perigee above 100 km")
    min_d = t.float("min_distance_m", 0.0, unit="m", nonnegative=True)
    max_d = t.float("max_distance_m", math.inf, unit="m", positive=True) if "max_distance_m" in t else math.inf
    if not (min_d < d < max_d):
        raise t.error("nominal_position_m", f"|L_n| = {d:g} m is outside [min_distance_m, max_distance_m] = "
                      f"[{min_d:g}, {max_d:g}] m", "a nominal distance between the limits")
    seg_s = t.float("segment_days", 1.0, unit="days", positive=True, max=100.0) * 86400.0
    dur_s = t.float("max_duration_days", 7305.0, unit="days", positive=True) * 86400.0
    _check_sizes(t, dur_s, seg_s, t.float("sample_s", 120.0, unit="s", positive=True))
    try:
        case = CampaignCase(
            budget=bc,
            beam_efficiency=t.float("beam_efficiency", bc.beam_efficiency, positive=True, max=1.0),
            force_table=table,
            inertia_kg_m2=inertia,
            initial_attitude=A,
            initial_rate_rad_s=rate,
            attitude=attitude,
            main_isp_s=t.float("main_isp_s", bc.main_isp_s, unit="s", positive=True),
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
            averaged_step_s=t.float("averaged_step_days", 1.0, unit="days", min=1e-3, max=10.0) * 86400.0,
            max_duration_s=t.float("max_duration_days", 7305.0, unit="days", positive=True) * 86400.0,
            rtol=t.float("rtol", 1e-9, positive=True, max=1e-4),
            sample_s=t.float("sample_s", 120.0, unit="s", positive=True),
            orbit_nodes=t.int("orbit_nodes", 64, min=8, max=4096),
            attitude_nodes=t.int("attitude_nodes", 36, min=8, max=720),
            mass_depletion=t.bool("mass_depletion", True),
            propellant_kg=(t.float("propellant_kg", unit="kg", positive=True)
                           if "propellant_kg" in t else math.inf),
            gravity=t.str("gravity", "point", choices=GRAVITY_MODELS),
        )
    except ScenarioError:
        raise
    except ValueError as exc:  # InputError from the library: name the key the file has
        table, key = _scenario_key(getattr(exc, "field", None))
        raise sc.table(table, required=False).error(key, getattr(exc, "problem", str(exc)),
                                                    getattr(exc, "fix", None)) from None
    window_s = t.float("window_days", 1.0, unit="days", positive=True, max=100.0) * 86400.0
    est, names, noise = _estimator(sc, mode, table, windows, d)
    if est is not None:
        case = replace(case, estimator=est)
    return CampaignScenario(case, mode, [float(h) * 1e3 for h in windows], window_s, sc.source, names, noise)
