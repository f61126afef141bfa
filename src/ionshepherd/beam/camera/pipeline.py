"""From a photo to the beam force: :func:`force_from_image` (seed 001, steps 3.B and 4-6)."""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...errors import InputError
from ..force.projected import force_from_contour
from ..plume import Plume
from .contour import ImageContour, ImageContourWarning, extract_contour
from .model import Camera, z0_from_lidar

__all__ = ["PhotoForceResult", "force_from_image"]

#: The force result's keys that :meth:`PhotoForceResult.as_dict` carries.
_FORCE_KEYS = ("force_N", "torque_Nm", "intercepted_fraction", "method", "contour_area_m2", "projection_distance_m",
               "diagnostics")


@dataclass(frozen=True, eq=False)
class PhotoForceResult:
    """The force estimated from a photo.

    Attributes
    ----------
    force : ForceResult
        The force method's result (force in N, torque in N m, ...).
    contour : ImageContour
        The contour found in the photo.
    z0_m : float
        Distance estimate used, m.
    center_of_mass_m : ndarray (3,)
        ``B`` used for the torque: given, or estimated as the point at depth ``z0`` on the apex's line
        of sight through the plane contour's centroid.
    torque_is_estimate : bool
        True when ``B`` was estimated: the torque is then only indicative (docs/camera.md: about
        ``F_z |dB_xy|`` of error, 8 mm of ``B`` and more than the torque itself in the seed's case).
    """

    force: Any
    contour: ImageContour
    z0_m: float
    center_of_mass_m: np.ndarray
    torque_is_estimate: bool = True

    def __repr__(self) -> str:
        F = ", ".join(f"{float(v):.4g}" for v in self.force_N)
        return (f"PhotoForceResult(method={self.force.method!r}, force_N=[{F}], z0_m={self.z0_m:.4g}, "
                f"torque_is_estimate={bool(self.torque_is_estimate)}, {self.contour.blobs} blob(s))")

    @property
    def force_N(self) -> np.ndarray:
        return self.force.force_N

    @property
    def torque_Nm(self) -> np.ndarray:
        return self.force.torque_Nm

    def as_dict(self) -> dict:
        """JSON-friendly summary: the force's numbers, the contour's (:meth:`ImageContour.as_dict`) and the distance."""
        f = self.force.as_dict()
        d = {k: f[k] for k in _FORCE_KEYS}
        d.update(self.contour.as_dict())
        d["z0_m"] = self.z0_m
        d["torque_is_estimate"] = bool(self.torque_is_estimate)
        key = "center_of_mass_estimate_m" if self.torque_is_estimate else "center_of_mass_m"
        d[key] = [float(v) for v in self.center_of_mass_m]
        return d


def force_from_image(
    image,
    camera: Camera,
    plume: Plume,
    *,
    z0_m: float | None = None,
    lidar_distance_m: float | None = None,
    projection_distance_m: float = 1.0,
    threshold: str | float = "local",
    method: str = "contour",
    correct: bool = True,
    contour_source: str = "grey",
    min_blob_area_px: float | str = "auto",
    min_hole_area_px: float | str | None = None,
    center_of_mass_m=None,
    **method_options,
) -> PhotoForceResult:
    """The beam force on the target in a photo (seed 001, steps 3.B and 4-6).

    Parameters
    ----------
    image : ndarray (M, N) or RenderedImage
        The photo (read a file with :func:`ionshepherd.io.images.read_image`).
    camera : Camera
    plume : Plume
        Conical plume (the projection methods' requirement).
    z0_m, lidar_distance_m : float
        The distance estimate, one of them (:func:`z0_from_lidar`), m.
    projection_distance_m : float
        ``f``, m (the force does not depend on it).
    threshold, correct, contour_source, min_blob_area_px, min_hole_area_px
        See :func:`extract_contour`.
    method : {"contour", "grid"}
        Any projection method of :func:`ionshepherd.beam.force.force_from_contour`.
    center_of_mass_m : array (3,), optional
        ``B`` for the torque, thruster frame, m.  If omitted it is estimated as the point at depth
        ``z0`` on the apex's line of sight through the plane contour's centroid, and the result's
        ``torque_is_estimate`` is True: the torque is then only as good as that guess
        (``|dT| ~ F_z |dB_xy|``, docs/camera.md).  Given without ``z0_m`` and ``lidar_distance_m``,
        its ``z`` is the distance estimate ``z0``.
    **method_options
        Passed to :func:`~ionshepherd.beam.force.force_from_contour`.
    """
    if center_of_mass_m is not None:
        Bg = np.asarray(center_of_mass_m, dtype=float)
        if Bg.shape != (3,) or not np.all(np.isfinite(Bg)):
            raise InputError("camera.center_of_mass_m", f"got {center_of_mass_m!r}",
                             "[x, y, z] of the target's centre of mass in the thruster frame, m")
        if z0_m is None and lidar_distance_m is None:
            z0_m = float(Bg[2])
    if (z0_m is None) == (lidar_distance_m is None):
        raise InputError("camera.z0_m", "give exactly one of z0_m and lidar_distance_m",
                         "z0_m: distance apex to centre of mass along the beam; lidar_distance_m: range from the camera")
    if z0_m is None:
        first = extract_contour(image, camera, z0_m=None, projection_distance_m=projection_distance_m,
                                threshold=threshold, correct=False, contour_source=contour_source,
                                min_blob_area_px=min_blob_area_px, min_hole_area_px=min_hole_area_px)
        z0_m = z0_from_lidar(camera, first.sensor, lidar_distance_m)
    with warnings.catch_warnings():
        if lidar_distance_m is not None:
            warnings.simplefilter("ignore", ImageContourWarning)  # already warned by the first pass
        ic = extract_contour(image, camera, z0_m=z0_m, projection_distance_m=projection_distance_m,
                             threshold=threshold, correct=correct, contour_source=contour_source,
                             min_blob_area_px=min_blob_area_px, min_hole_area_px=min_hole_area_px)
    f = ic.projection_distance_m
    estimated = center_of_mass_m is None
    if estimated:
        cen = ic.plane.centroid
        B = np.array([cen.x, cen.y, f]) * (float(z0_m) / f)
    else:
        B = np.asarray(center_of_mass_m, dtype=float)
    res = force_from_contour(ic.plane, plume, B, projection_distance_m=f, method=method, contour_kind="image",
                             **method_options)
    return PhotoForceResult(res, ic, float(z0_m), B, estimated)
