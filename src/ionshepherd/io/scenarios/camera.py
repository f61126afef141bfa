"""Scenario tables of the camera path: ``[camera]`` (the camera and the photo pipeline) and ``[render]``
(the synthetic photo), read into :class:`RenderCase` (:func:`read_render`), :class:`ImageForceCase`
(:func:`read_image_force`) and :class:`CameraCase` (:func:`read_camera`: both, for the sweep's
``camera`` command).  Every key is documented in ``docs/scenario.md`` (section ``[camera]`` and ``[render]``).

``ionshepherd force SCENARIO.toml --image PHOTO.png`` reads ``[beam]``, ``[camera]`` and optionally
``[force]`` (the target's shape and pose are what the photo replaces; ``[target]`` and ``[pose]`` may
be present and are not used).  ``ionshepherd render SCENARIO.toml -o PHOTO.png`` reads ``[target]``,
``[pose]`` (one pose), ``[camera]`` and optionally ``[render]``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...beam.camera import CONTOUR_SOURCES, THRESHOLD_METHODS, Camera
from ...beam.plume import Plume
from ...beam.projection import Pose
from ...beam import targets as _targets
from ...errors import InputError
from .. import sizes
from ..scenario import Scenario, Section
from .beam import ForceSettings, force_settings_from_table, plume_from_table, poses_from_table, target_from_table
from .tables import CAMERA_KEYS, KNOWN_TABLES, RENDER_KEYS

__all__ = ["CameraSettings", "RenderSettings", "camera_from_table", "render_settings_from_table",
           "ImageForceCase", "RenderCase", "CameraCase", "read_image_force", "read_render", "read_camera"]


@dataclass(frozen=True, eq=False)
class CameraSettings:
    """``[camera]``: the camera and how its photo is turned into a contour."""

    camera: Camera
    z0_m: float | None = None
    lidar_distance_m: float | None = None
    threshold: str | float = "local"
    contour_source: str = "grey"
    correct: bool = True
    min_blob_area_px: float | str = "auto"
    min_hole_area_px: float | str | None = None
    center_of_mass_m: np.ndarray | None = None

    def pipeline_options(self) -> dict:
        """Keyword arguments of :func:`ionshepherd.beam.camera.force_from_image`."""
        return dict(z0_m=self.z0_m, lidar_distance_m=self.lidar_distance_m, threshold=self.threshold,
                    contour_source=self.contour_source, correct=self.correct, min_blob_area_px=self.min_blob_area_px,
                    min_hole_area_px=self.min_hole_area_px, center_of_mass_m=self.center_of_mass_m)


def _speck_size(t: Section, key: str, default):
    """``"auto"`` or a number of pixels >= 0."""
    v = t.raw(key, default)
    if v is None or v == "auto":
        return v
    if isinstance(v, str) or isinstance(v, bool) or not isinstance(v, (int, float)) or not (np.isfinite(v) and v >= 0):
        raise t.error(key, f"got {v!r}", "\"auto\" (1e-3 of the largest blob, at least 2 px) or a number of pixels >= 0")
    return float(v)


def camera_from_table(t: Section) -> CameraSettings:
    """``[camera]`` -> CameraSettings."""
    t.check_unknown(CAMERA_KEYS)
    px = t.raw("pixels")
    if not (isinstance(px, list) and len(px) == 2 and all(isinstance(v, int) and not isinstance(v, bool) and v >= 2
                                                         for v in px)):
        raise t.error("pixels", f"got {px!r}", "[N, M]: the numbers of columns (along x) and rows (along y), integers >= 2")
    sizes.check(t, "pixels", sizes.pixels_estimate(px[0], px[1]), "fewer pixels (1024 x 1024 resolves the seed's targets)")
    delta = t.float("pixel_size_m", unit="m", positive=True)
    fc = t.float("focal_length_m", unit="m", positive=True)
    offset = t.array("offset_m", np.zeros(3), shape=(3,), unit="m")
    mis = t.array("misalignment_deg", np.zeros(3), shape=(3,), unit="deg")
    if np.any(np.abs(mis) > 45):
        raise t.error("misalignment_deg", f"got {mis.tolist()}", "small angles [about x, about y, about z], |angle| <= 45 deg")
    if "z0_m" in t and "lidar_distance_m" in t:
        raise t.error("lidar_distance_m", "give z0_m or lidar_distance_m, not both",
                      "z0_m: apex to centre of mass along the beam; lidar_distance_m: range from the camera")
    z0 = t.float("z0_m", None, unit="m", positive=True)
    lidar = t.float("lidar_distance_m", None, unit="m", positive=True)
    com = t.array("center_of_mass_m", None, shape=(3,), unit="m") if "center_of_mass_m" in t else None
    if com is not None and z0 is None and lidar is None:
        z0 = float(com[2])  # the distance estimate is the centre of mass's depth
        if z0 <= 0:
            raise t.error("center_of_mass_m", f"has z = {z0!r} m", "a centre of mass in front of the thruster (z > 0), m")
    if z0 is not None and z0 <= offset[2]:
        raise t.error("z0_m", f"{z0:g} m is not beyond the camera (offset_m z = {float(offset[2]):g} m)",
                      "the distance from the cone apex to the target's centre of mass along the beam")
    thr = t.raw("threshold", "local")
    if isinstance(thr, str):
        if thr not in THRESHOLD_METHODS:
            raise t.error("threshold", f"got {thr!r}", "\"otsu\", \"local\" or a fixed grey level in (0, 1) of full scale")
    elif isinstance(thr, bool) or not isinstance(thr, (int, float)) or not (0.0 < thr < 1.0):
        raise t.error("threshold", f"got {thr!r}", "\"otsu\", \"local\" or a fixed grey level in (0, 1) of full scale")
    else:
        thr = float(thr)
    try:
        cam = Camera((px[0], px[1]), delta, fc, offset, mis)
    except InputError as exc:
        raise t.error(exc.field.split(".")[-1], exc.problem, exc.fix) from None
    return CameraSettings(
        camera=cam, z0_m=z0, lidar_distance_m=lidar, threshold=thr,
        contour_source=t.str("contour_source", "grey", choices=CONTOUR_SOURCES),
        correct=t.bool("correct", True),
        min_blob_area_px=_speck_size(t, "min_blob_area_px", "auto"),
        min_hole_area_px=_speck_size(t, "min_hole_area_px", None),
        center_of_mass_m=com,
    )


@dataclass(frozen=True)
class RenderSettings:
    """``[render]``: shading, anti-aliasing, blur and noise of a synthetic photo, and the PNG depth."""

    options: dict = field(default_factory=dict)
    bit_depth: int = 8


def render_settings_from_table(t: Section) -> RenderSettings:
    """``[render]`` -> RenderSettings (the keyword arguments of :func:`ionshepherd.beam.camera.render`)."""
    t.check_unknown(RENDER_KEYS)
    opts: dict = {}
    if "supersample" in t:
        opts["supersample"] = t.int("supersample", min=1, max=32)
    if "light_direction" in t:
        v = t.array("light_direction", shape=(3,))
        if np.linalg.norm(v) == 0:
            raise t.error("light_direction", "is the zero vector", "a direction towards the light [x, y, z], thruster frame")
        opts["light_direction"] = v
    for key in ("ambient", "diffuse", "background"):
        if key in t:
            opts[key] = t.float(key, min=0.0, max=1.0)
    if "blur_sigma_px" in t:  # wider than 100 px the photo is a grey haze (and the filter's cost grows with it)
        opts["blur_sigma_px"] = t.float("blur_sigma_px", nonnegative=True, max=100.0)
    if "noise_sigma" in t:
        opts["noise_sigma"] = t.float("noise_sigma", nonnegative=True, max=10.0)
    if "seed" in t:
        opts["seed"] = t.int("seed", min=0)
    if "engine" in t:
        opts["engine"] = t.str("engine", choices=("auto", "embree", "triangle"))
    bit_depth = t.int("bit_depth", 8)
    if bit_depth not in (8, 16):
        raise t.error("bit_depth", f"got {bit_depth}", "8 or 16")
    if opts.get("ambient", 0.45) <= opts.get("background", 0.03):
        raise t.error("ambient", "is not brighter than the background", "ambient > background")
    return RenderSettings(opts, bit_depth)


@dataclass(frozen=True, eq=False)
class ImageForceCase:
    """What ``ionshepherd force --image`` needs, validated."""

    plume: Plume
    projection_distance_m: float
    camera: CameraSettings
    settings: ForceSettings
    source: str | None = None

    def __repr__(self) -> str:
        px = self.camera.camera.pixels
        return f"ImageForceCase(camera {px[0]} x {px[1]} px, method {self.settings.method!r})"


def read_image_force(scenario: Scenario) -> ImageForceCase:
    """Read ``[beam]``, ``[camera]`` and ``[force]`` (``[target]`` and ``[pose]`` are not needed)."""
    scenario.check_tables(KNOWN_TABLES)
    plume, f = plume_from_table(scenario.table("beam"))
    cam_t = scenario.table("camera")
    cam = camera_from_table(cam_t)
    if cam.z0_m is None and cam.lidar_distance_m is None:
        raise cam_t.error("z0_m", "missing: the offset correction (eq. 19) needs the distance to the target",
                          "z0_m (apex to centre of mass along the beam, m), lidar_distance_m (range from the camera, m) "
                          "or center_of_mass_m ([x, y, z] in the thruster frame, m)")
    settings = force_settings_from_table(scenario.table("force", required=False))
    return ImageForceCase(plume, f, cam, settings, scenario.source)


@dataclass(frozen=True, eq=False)
class RenderCase:
    """What ``ionshepherd render`` needs, validated."""

    target: _targets.Target
    pose: Pose
    camera: CameraSettings
    render: RenderSettings
    source: str | None = None

    def __repr__(self) -> str:
        px = self.camera.camera.pixels
        return f"RenderCase({self.target.name!r}, camera {px[0]} x {px[1]} px, {self.render.bit_depth}-bit)"


def _check_render(cam_t: Section, render_t: Section, pixels: tuple[int, int], supersample: int) -> None:
    """The size budget of a synthetic photo: the pixels' rays and the edge band's supersampled rays."""
    est = sizes.render_estimate(pixels[0], pixels[1], supersample)
    if sizes.fits(est.bytes):
        return
    if supersample > 1 and sizes.fits(sizes.render_estimate(pixels[0], pixels[1], 1).bytes):
        sizes.check(render_t, "supersample", est, "a smaller supersample (8, the default, or 4)")
    sizes.check(cam_t, "pixels", est, "fewer pixels (1024 x 1024 resolves the seed's targets)")


def read_render(scenario: Scenario) -> RenderCase:
    """Read ``[target]``, ``[pose]`` (one pose), ``[camera]`` and ``[render]``."""
    scenario.check_tables(KNOWN_TABLES)
    target = target_from_table(scenario.table("target"))
    pose_t = scenario.table("pose")
    pos, rot, batch = poses_from_table(pose_t)
    if batch:
        raise pose_t.error("position_m", f"lists {len(pos)} poses; a photo shows one",
                           "a single position_m (and krylov_deg or rotation_matrix)")
    cam_t, render_t = scenario.table("camera"), scenario.table("render", required=False)
    cam = camera_from_table(cam_t)
    rs = render_settings_from_table(render_t)
    _check_render(cam_t, render_t, cam.camera.pixels, rs.options.get("supersample", 8))
    return RenderCase(target, Pose(pos[0], rot[0]), cam, rs, scenario.source)


@dataclass(frozen=True, eq=False)
class CameraCase:
    """What the sweep's ``camera`` command needs: a photo to render and the photo -> force pipeline to run on it.

    ``render`` is :func:`read_render`'s case (target, one pose, camera, [render]); ``image_force`` is
    :func:`read_image_force`'s (beam, camera, [force]); the true force is that of the same method on
    the target's own contour (``[force] contour``).
    """

    render: RenderCase
    image_force: ImageForceCase

    @property
    def source(self) -> str | None:
        return self.render.source

    def __repr__(self) -> str:
        return f"CameraCase({self.render!r}, {self.image_force!r})"


def read_camera(scenario: Scenario) -> CameraCase:
    """Read ``[beam]``, ``[target]``, ``[pose]`` (one pose), ``[camera]``, ``[render]`` and ``[force]``."""
    return CameraCase(read_render(scenario), read_image_force(scenario))
