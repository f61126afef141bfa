"""``[estimator]`` (the pair flown on the force estimated on board) and ``[detumbling]`` -> the cases of ``simulate``.

:func:`read_closed_loop` adds ``[estimator]`` (and ``[camera]``, ``[render]``) to a
:class:`~.simulation.SimulationCase`; :func:`read_detumbling` reads ``[beam]``, ``[target]``,
``[detumbling]`` and optionally ``[debris]``.  Keys: ``docs/scenario.md`` (sections ``[estimator]`` and
``[detumbling]``); the physics: ``docs/closed-loop.md``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ...beam.force.table import ForceTableSpec
from ...errors import InputError
from ...mission.detumbling import (
    DETUMBLING_LAWS,
    DetumblingSettings,
    build_aim_table,
    simulate_detumbling,
)
from ...mission.onboard import (
    ESTIMATORS,
    AttitudeLoopSettings,
    CameraForceSensor,
    ClosedLoopSettings,
    camera_at_resolution,
    compare_estimators,
    compare_estimators_with_attitude,
)
from ...mission.onboard.attitude_loop import AIMS
from .. import sizes
from ..scenario import Scenario
from .beam import compound_from_table, plume_from_table, target_from_table
from .camera import camera_from_table, render_settings_from_table
from .tables import DETUMBLING_KEYS, ESTIMATOR_KEYS, TUMBLING_KEYS

__all__ = ["ClosedLoopCase", "DetumblingCase", "ClosedLoopRun", "DetumblingRun", "read_closed_loop", "read_detumbling"]


class ClosedLoopRun:
    """``simulate`` with ``[estimator]``: the case and the :class:`~ionshepherd.mission.onboard.ClosedLoopResult`."""

    def __init__(self, case, result, series: bool = False):
        self.case, self.result, self.series = case, result, series

    def as_dict(self) -> dict:
        return {"kind": "closed_loop", "case": self.case.pair.derived(), **self.result.as_dict(self.series)}

    def to_dataframe(self):
        return self.result.to_dataframe()


class DetumblingRun:
    """``simulate`` with ``[detumbling]``: one :class:`~ionshepherd.mission.detumbling.DetumblingResult` per law."""

    def __init__(self, case, results: dict, series: bool = False):
        self.case, self.results, self.series = case, results, series

    def as_dict(self) -> dict:
        return {"kind": "detumbling", "case": self.case.derived(),
                "runs": {k: r.as_dict(self.series) for k, r in self.results.items()}}

    def to_dataframe(self):
        import pandas as pd

        return pd.DataFrame([{k: v for k, v in r.as_dict().items()} for r in self.results.values()]).set_index("law")


class ClosedLoopCase:
    """A :class:`~.simulation.SimulationCase` (``pair``) flown by the estimators of ``[estimator]``."""

    def __init__(self, pair, loop: ClosedLoopSettings, estimators: tuple, sensor: CameraForceSensor | None,
                 photo_pixels: tuple | None, attitude: AttitudeLoopSettings | None = None, table_options=None):
        self.pair, self.loop, self.estimators, self.sensor, self.photo_pixels = pair, loop, estimators, sensor, photo_pixels
        self.attitude, self.table_options, self._table = attitude, dict(table_options or {}), None

    @property
    def table(self):
        """With ``[tumbling]``: the target's :class:`~ionshepherd.mission.detumbling.AimTable` over attitude
        and distance (built on first use)."""
        if self._table is None and self.attitude is not None:
            fld = self.pair.model.beam_force_field
            o = self.table_options
            d = float(np.linalg.norm(fld.pose.position_m))
            h = o["depth_m"]
            self._table = build_aim_table(fld.target, fld.plume, d, step_deg=o["step_deg"], contour=fld.contour,
                                          distances_m=(d - h, d, d + h), jacobian_everywhere=False,
                                          check_tilt_deg=max(math.degrees(self.attitude.pointing_limit_rad), 1e-3))
        return self._table

    def __repr__(self) -> str:
        return f"ClosedLoopCase({self.pair!r}, estimators {list(self.estimators)})"

    # the attributes the simulate command prints and plots
    def __getattr__(self, name):
        if name in ("pair",):
            raise AttributeError(name)
        return getattr(self.pair, name)

    def run(self, *, series: bool = False, progress=None) -> ClosedLoopRun:
        p = self.pair
        extra = {"photo_pixels": list(self.photo_pixels) if self.photo_pixels else None}
        if self.attitude is not None:
            fld = p.model.beam_force_field
            tb = self.table
            extra.update({"attitude": "integrated", "detumbling": self.attitude.detumbling,
                          "table_step_deg": self.table_options["step_deg"],
                          "tilt_linearity_error": tb.linearity_error})
            res = compare_estimators_with_attitude(p.model, p.controller, p.settings, self.loop, self.attitude, tb,
                                                   fld.pose, self.estimators, self.sensor, fld.target, fld.plume,
                                                   progress, extra)
            return ClosedLoopRun(self, res, series)
        res = compare_estimators(p.model, p.controller, p.settings, self.loop, self.estimators, self.sensor, progress,
                                 extra)
        return ClosedLoopRun(self, res, series)


class DetumblingCase:
    """The beam's table of the target, its inertia and the runs of ``[detumbling] laws``."""

    def __init__(self, target, plume, inertia_kg_m2, settings: DetumblingSettings, laws: tuple, distance_m: float,
                 step_deg: float, contour: str):
        self.target, self.plume, self.inertia_kg_m2 = target, plume, np.asarray(inertia_kg_m2, dtype=float)
        self.settings, self.laws, self.distance_m, self.step_deg, self.contour = settings, laws, distance_m, step_deg, contour
        self._table = None

    def __repr__(self) -> str:
        return f"DetumblingCase({getattr(self.target, 'name', 'target')!r}, laws {list(self.laws)}, d {self.distance_m:g} m)"

    @property
    def table(self):
        """The :class:`~ionshepherd.mission.detumbling.AimTable` (built on first use)."""
        if self._table is None:
            self._table = build_aim_table(self.target, self.plume, self.distance_m, step_deg=self.step_deg,
                                          contour=self.contour,
                                          check_tilt_deg=max(math.degrees(self.settings.pointing_limit_rad), 1e-3))
        return self._table

    def derived(self) -> dict[str, Any]:
        s = self.settings
        out = {"target": getattr(self.target, "name", "target"), "distance_m": self.distance_m,
               "altitude_km": s.altitude_m / 1e3, "beam_thrust_N": float(self.plume.momentum_flux_N),
               "inertia_kg_m2": self.inertia_kg_m2.tolist(), "pointing_limit_deg": math.degrees(s.pointing_limit_rad),
               "table_step_deg": self.step_deg}
        if self._table is not None:
            out["tilt_linearity_error"] = self._table.linearity_error
        return out

    def run(self, *, series: bool = False, progress=None) -> DetumblingRun:
        import dataclasses

        need = any(law != "off" for law in self.laws)
        table = self.table if need else None
        out = {}
        m = len(self.laws)
        for i, law in enumerate(self.laws):
            cb = None if progress is None else (lambda f, i=i: progress((i + f) / m))
            out[law] = simulate_detumbling(table, self.inertia_kg_m2, dataclasses.replace(self.settings, law=law), cb)
        return DetumblingRun(self, out, series)


#: The fastest tumble accepted, deg/s (measured debris: up to ~30 deg/s; a rate of 1e9 deg/s made the
#: attitude integration run without end).
MAX_TUMBLE_DEG_S = 360.0
#: The detumbling law's tilt updates in a run are each an integration segment (about 0.1-1 ms of Python
#: around the integrator): beyond a million a run would take hours for no resolution it needs.
MAX_TILT_UPDATES = 1e6


def read_closed_loop(sc: Scenario, pair) -> ClosedLoopCase:
    """``[estimator]`` (+ ``[camera]``, ``[render]``) on top of the pair's :class:`~.simulation.SimulationCase`."""
    t = sc.table("estimator")
    t.check_unknown(ESTIMATOR_KEYS)
    raw = t.names("estimators", ESTIMATORS, list(ESTIMATORS))
    st = sc.table("simulation")
    if not pair.controller.update_interval_s > 0:
        raise st.error("update_interval_s", "is 0 (continuous control) but [estimator] needs one photo per control update",
                       "update_interval_s > 0, e.g. 60 (s)")
    isp_c, isp_comp = getattr(pair, "isp_s", (220.0, 3400.0))
    loop = ClosedLoopSettings(feed_forward=t.bool("feed_forward", True),
                              filter_time_constant_s=t.float("filter_time_constant_s", 300.0, unit="s", nonnegative=True),
                              control_isp_s=isp_c, compensation_isp_s=isp_comp)
    sensor, px = None, None
    if any(v in ("camera", "filtered") for v in raw):
        fld = pair.model.beam_force_field
        if fld is None:
            raise st.error("beam_force", "is 'constant' but [estimator] estimators photograph the target",
                           "beam_force = 'scenario' with [beam], [target], [pose] (the camera needs a target), or "
                           "estimators = ['truth', 'nominal']")
        if "camera" not in sc:
            raise t.error("estimators", "name 'camera' or 'filtered' but the file has no [camera] table",
                          "add [camera] (docs/scenario.md), or estimators = ['truth', 'nominal']")
        cs = camera_from_table(sc.table("camera"))
        rs = render_settings_from_table(sc.table("render", required=False))
        pix = t.int("photo_pixels", None, min=16, max=4096) if "photo_pixels" in t else None
        cam = camera_at_resolution(cs.camera, pix)
        px = tuple(cam.pixels)
        po = {k: v for k, v in cs.pipeline_options().items() if k not in ("z0_m", "lidar_distance_m", "center_of_mass_m")}
        sensor = CameraForceSensor(fld.target, fld.plume, fld.pose, np.asarray(fld.rotation), tuple(fld.nominal_position_m),
                                   cam, dict(rs.options), po, t.bool("center_of_mass_known", True),
                                   fld.projection_distance_m)
        try:  # the first photo, now: a camera that does not see the target is refused before the run
            sensor.estimate(np.asarray(fld.nominal_position_m))
        except InputError as exc:
            raise sc.table("camera").error("pixels", f"the photo at the nominal position fails: {exc}",
                                           "a camera whose field of view holds the target (pixels, pixel_size_m, "
                                           "focal_length_m), or [estimator] photo_pixels") from None
    attitude, topts = _read_tumbling(sc, pair, raw) if "tumbling" in sc else (None, None)
    return ClosedLoopCase(pair, loop, tuple(raw), sensor, px, attitude, topts)


def _read_tumbling(sc: Scenario, pair, estimators) -> tuple:
    """``[tumbling]``: the debris' attitude integrated in the loop (and the detumbling law coupled to it)."""
    t = sc.table("tumbling")
    t.check_unknown(TUMBLING_KEYS)
    fld = pair.model.beam_force_field
    if fld is None:
        raise sc.table("simulation").error("beam_force", "is 'constant' but [tumbling] needs the target's force over "
                                           "attitude", "beam_force = 'scenario' with [beam], [target], [pose]")
    if fld.plume.model != "conical":
        raise sc.table("beam").error("model", "the attitude loop's force table uses the conical plume", "model = 'conical'")
    if "inertia_kg_m2" in t:
        inertia = t.inertia("inertia_kg_m2")
    else:
        from ...mission.campaign import solid_inertia_kg_m2

        try:
            inertia = solid_inertia_kg_m2(fld.target, pair.model.debris.mass_kg)
        except InputError as exc:
            raise t.error("inertia_kg_m2", exc.problem, "inertia_kg_m2 = [Ixx, Iyy, Izz] (kg m^2)") from None
    rate = t.array("initial_rate_deg_s", np.array([0.0, 1.0, 0.0]), shape=(3,), unit="deg/s")
    if np.linalg.norm(rate) > MAX_TUMBLE_DEG_S:
        raise t.error("initial_rate_deg_s", f"|w| = {np.linalg.norm(rate):g} deg/s", f"at most {MAX_TUMBLE_DEG_S:g} deg/s "
                      "(debris tumbles at up to a few tens of deg/s; the beam's torque cannot act on faster)")
    step = t.float("table_step_deg", 5.0, unit="deg", positive=True, max=30.0)
    if abs(180.0 / step - round(180.0 / step)) > 1e-9:
        raise t.error("table_step_deg", f"got {step:g}", "a step dividing 180 deg (5, 10, 15, 20, 30)")
    sizes.check(t, "table_step_deg", sizes.force_table_estimate(3, step, len(fld.target.vertices_m)),
                "a coarser table_step_deg (5 deg is the default)")
    d = float(np.linalg.norm(fld.pose.position_m))
    depth = t.float("table_depth_m", 0.5, unit="m", positive=True, max=0.5 * d)
    det = t.bool("detumbling", False)
    if det and any(v in ("camera", "filtered") for v in estimators):
        raise t.error("detumbling", "is true with a camera estimator: the photo pipeline assumes the beam on the "
                      "camera's axis, the law tilts it", "estimators = ['truth', 'nominal'] with detumbling")
    try:
        att = AttitudeLoopSettings(
            inertia, initial_rate_rad_s=tuple(np.radians(rate)), gravity_gradient=t.bool("gravity_gradient", True),
            detumbling=det,
            pointing_limit_rad=math.radians(t.float("pointing_limit_deg", 2.0, unit="deg", nonnegative=True, max=19.9)),
            keep_braking=t.bool("keep_braking", True),
            tilt_interval_s=t.float("tilt_interval_s", 10.0, unit="s", positive=True),
            target_rate_rad_s=math.radians(t.float("target_rate_deg_s", 0.05, unit="deg/s", positive=True)),
            stop_at_target=t.bool("stop_at_target", True), exact_check=t.bool("exact_check", True),
            aim=t.str("aim", "centre" if det else "axis", choices=AIMS))
    except InputError as exc:
        key = {"inertia_kg_m2": "inertia_kg_m2", "initial_rate_rad_s": "initial_rate_deg_s"}.get(exc.field, "tilt_interval_s")
        raise t.error(key, exc.problem, exc.fix) from None
    return att, {"step_deg": step, "depth_m": depth}


def read_detumbling(sc: Scenario) -> DetumblingCase:
    """``[beam]``, ``[target]``, ``[detumbling]`` and optionally ``[debris]`` (mass for a solid target's inertia)."""
    t = sc.table("detumbling")
    t.check_unknown(DETUMBLING_KEYS)
    for name in ("beam", "target"):
        if name not in sc:
            raise t.error("distance_m", f"[detumbling] needs a [{name}] table", "add [beam] and [target] (docs/scenario.md)")
    plume, _ = plume_from_table(sc.table("beam"))
    if plume.model != "conical":
        raise sc.table("beam").error("model", "the detumbling's force table uses the conical plume", "model = 'conical'")
    tt = sc.table("target")
    comp = compound_from_table(tt, tt.str("name", "compound")) if tt.raw("shape", None) == "compound" else None
    target = comp.target if comp is not None else target_from_table(tt)
    if "inertia_kg_m2" in t:
        inertia = t.inertia("inertia_kg_m2")
    elif comp is not None:
        inertia = np.asarray(comp.mass.inertia_kg_m2, dtype=float)
    else:
        if "debris" not in sc:
            raise t.error("inertia_kg_m2", "missing, and no [debris] mass_kg to compute it from the target's volume",
                          "inertia_kg_m2 = [Ixx, Iyy, Izz] (kg m^2), or [debris] mass_kg")
        from ...mission.campaign import solid_inertia_kg_m2

        m = sc.table("debris").float("mass_kg", unit="kg", positive=True)
        try:
            inertia = solid_inertia_kg_m2(target, m)
        except InputError as exc:
            raise t.error("inertia_kg_m2", exc.problem, "inertia_kg_m2 = [Ixx, Iyy, Izz] (kg m^2)") from None
    laws = t.names("laws", DETUMBLING_LAWS, ["offset", "centre"])
    d = t.float("distance_m", 10.0, unit="m", positive=True)
    rate = t.array("initial_rate_deg_s", np.array([0.0, 1.0, 0.0]), shape=(3,), unit="deg/s")
    if np.linalg.norm(rate) > MAX_TUMBLE_DEG_S:
        raise t.error("initial_rate_deg_s", f"|w| = {np.linalg.norm(rate):g} deg/s", f"at most {MAX_TUMBLE_DEG_S:g} deg/s "
                      "(debris tumbles at up to a few tens of deg/s; the beam's torque cannot act on faster)")
    target_rate = t.float("target_rate_deg_s", 0.05, unit="deg/s", positive=True)
    if not np.linalg.norm(rate) > target_rate:
        raise t.error("initial_rate_deg_s", f"|w| = {np.linalg.norm(rate):g} deg/s is not above target_rate_deg_s",
                      "an initial tumble faster than the target rate")
    step = t.float("table_step_deg", 10.0, unit="deg", positive=True, max=30.0)
    if abs(180.0 / step - round(180.0 / step)) > 1e-9:
        raise t.error("table_step_deg", f"got {step:g}", "a step dividing 180 deg (5, 10, 15, 20, 30)")
    sizes.check(t, "table_step_deg", sizes.force_table_estimate(1, step, len(target.vertices_m)),
                "a coarser table_step_deg (10 deg is the default; 5 deg converges the cylinder to 1 %)")
    try:  # the table's grid and distance, checked now (the table itself is built on first use)
        ForceTableSpec(target, plume, (d,), step_deg=step)
    except (InputError, ValueError) as exc:
        raise t.error("distance_m", getattr(exc, "problem", str(exc)), getattr(exc, "fix", None)) from None
    contour = t.str("contour", "silhouette" if comp is not None or tt.raw("shape", None) == "mesh" else "convex",
                    choices=("convex", "concave", "silhouette"))
    try:
        settings = DetumblingSettings(
            initial_rate_rad_s=tuple(np.radians(rate)),
            pointing_limit_rad=math.radians(t.float("pointing_limit_deg", 2.0, unit="deg", nonnegative=True, max=19.9)),
            target_rate_rad_s=math.radians(target_rate),
            duration_s=t.float("duration_s", 86400.0, unit="s", positive=True, max=1e8),
            sample_s=t.float("sample_s", 60.0, unit="s", positive=True),
            altitude_m=t.float("altitude_km", 700.0, unit="km", min=100.0, max=1e5) * 1e3,
            gravity_gradient=t.bool("gravity_gradient", True),
            keep_braking=t.bool("keep_braking", True),
            update_interval_s=t.float("update_interval_s", 10.0, unit="s", nonnegative=True))
    except InputError as exc:
        raise t.error(exc.field if exc.field in DETUMBLING_KEYS else "duration_s", exc.problem, exc.fix) from None
    n = settings.duration_s / settings.sample_s
    sizes.check(t, "sample_s", sizes.Estimate(n, "samples", n * sizes.BYTES_PER["resolved_sample"] * 3),
                f"sample_s >= {settings.duration_s / 1e6:.3g} s (a million samples), or a shorter duration_s")
    if settings.update_interval_s > 0 and settings.duration_s / settings.update_interval_s > MAX_TILT_UPDATES:
        raise t.error("update_interval_s", f"{settings.duration_s / settings.update_interval_s:.3g} tilt updates over "
                      f"duration_s = {settings.duration_s:g} s", f"update_interval_s >= "
                      f"{settings.duration_s / MAX_TILT_UPDATES:.3g} s (at most {MAX_TILT_UPDATES:.0e} updates, "
                      "each an integration segment), or 0 for the continuous law")
    return DetumblingCase(target, plume, inertia, settings, tuple(laws), d, step, contour)
