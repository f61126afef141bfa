"""The shepherd's camera: a pinhole model, its pixels (eq. 15), its frame (eqs. 16-17) and the offset correction (eqs. 18-19).

The shepherd's camera is a central projection (seed 001, "ОПРЕДЕЛЕНИЕ КОНТУРА ПО ФОТОСНИМКУ"), so a
photo of the debris gives the contour that the force methods need, without knowing the target's shape
or attitude.  This module holds

* :class:`Camera`, a pinhole camera: ``N x M`` pixels of size ``Delta``, focal length ``f_c``, focal
  point at ``offset_m`` in the thruster frame (the seed's ``L_TC``, see "Sign of L_TC" below), axes
  parallel to the thruster frame as in the seed, optionally turned by a small misalignment;
* :func:`render`, a synthetic photo of any :class:`~ionshepherd.beam.targets.Target` at a
  :class:`~ionshepherd.beam.projection.Pose` (ray casting through the pixels with trimesh/Embree,
  Lambert shading, anti-aliased edges, optional blur and noise), **independent** of
  :mod:`ionshepherd.beam.projection`, which it is used to test;
* the seed's pipeline: grey image ``G`` -> binary ``B`` (fixed level or Otsu) -> contour ``C``
  (:func:`skimage.measure.find_contours`, sub-pixel) -> sensor coordinates (eq. 15) -> correction of
  the camera offset with the distance ``z0`` (eqs. 18-19) -> contour on the projection plane -> the
  force (:func:`ionshepherd.beam.force.force_from_contour`, any projection method).

Conventions
-----------
Frames.  Thruster frame ``T``: apex at the origin, ``z`` along the beam.  Camera frame ``C``: origin at
the focal point ``c = offset_m`` (thruster frame), axes ``R e_i`` where ``R`` is the misalignment
rotation (identity by default, the seed's case), so ``P_C = R^T (P_T - c)``.  The (virtual,
non-inverted) sensor plane is ``z_C = f_c``; a point projects to ``x_s = f_c x_C / z_C``,
``y_s = f_c y_C / z_C`` (eq. 17).

Pixels (eq. 15).  An image is an array ``G[row, col]`` of shape ``(M, N)``: the column index ``c1``
runs along ``+x_s`` and the row index ``c2`` along ``+y_s``.  Viewed as a picture (row 0 at the top),
``x`` points right and ``y`` down, ``z`` into the picture: a right-handed frame.  We use 0-based
indices with the *pixel centre* at the integer index (scikit-image's convention for
``find_contours``), and put the optical axis at the sensor's geometric centre:

    x_s = Delta (c1 + 1/2 - N/2),    y_s = Delta (c2 + 1/2 - M/2).

Eq. 15 as printed, ``x_s = Delta (c1 - n/2)``, is this formula for a 1-based index ``c1`` that
counts pixel *edges* (pixel ``k`` spans ``[k - 1, k]``); read with 1-based pixel-centre indices it
would shift every contour by half a pixel.

Sign of L_TC.  The seed defines ``L_TC = [x~, y~, z~]`` as "the position of the camera frame's origin
relative to the thruster frame" but writes ``P_C = P_T + L_TC`` (eq. 16), which is the position of
the thruster frame relative to the camera.  We follow the definition: ``offset_m = c`` is the focal
point in the thruster frame, ``P_C = P_T - c``, i.e. the seed's eq. 16 holds with ``L_TC = -c``.

Eqs. 18-19.  With ``z~ = 0`` eq. 17 is ``x_s = f_c (x_T + x~) / z_T = x_p + f_c x~ / z_T`` (with
``f = f_c``), so the exact correction is ``x_p = x_s - f x~ / z_T``.  Eq. 18 as printed,
``x'_p = x'_s - x~ / z'_T``, lacks the factor ``f``: ``x~ / z_T`` is dimensionless while ``x_s`` is a
length; it holds only for ``f = 1`` (the normalised plane).  Eq. 19 replaces the unknown ``z_T`` of
each point by ``z0``, the distance from the apex to the centre of mass.  We implement the geometric
statement behind it, which also covers ``z~ != 0`` and a known misalignment: each contour point's
line of sight is intersected with the plane ``z_T = z0`` and that point is projected centrally from
the apex onto the plane ``z = f``:

    P = c + t R [x_s, y_s, f_c],  t = (z0 - c_z) / (R [x_s, y_s, f_c])_z,   x_p = f P_x / z0.

For ``R = I`` and ``c_z = 0`` this is ``x_p = (f / f_c) x_s + f c_x / z0`` -- eq. 19 with the factor
``f`` and our sign of the offset -- and it is exact for every point that lies at depth ``z0`` (a plate
facing the beam at ``z0``).  Points at other depths ``z_T`` are misplaced by
``f |c_xy| |1/z0 - 1/z_T|``.

Limits of the renderer (documented, tested): rays go through pixel centres first; pixels within two
pixels of a hit/miss change are supersampled ``supersample x supersample`` times for anti-aliased
edges.  A feature thinner than a pixel that falls between pixel centres everywhere is missed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ...errors import GeometryError, InputError
from ..targets import Target

__all__ = ["Camera", "misalignment_matrix", "sensor_to_plane", "z0_from_lidar"]

#: Most pixels of a camera (N x M): 2^28 (16384^2) pixels are ~40 GB of rays and photo arrays.
MAX_PIXELS = 2**28


def _finite_positive(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(name, f"got {value!r}", "a positive number") from None
    if not (math.isfinite(v) and v > 0):
        raise InputError(name, f"got {value!r}", "a finite positive number")
    return v


def misalignment_matrix(angles_deg) -> np.ndarray:
    """Camera-to-thruster rotation ``R = R_z(c) R_y(b) R_x(a)`` for misalignment angles ``[a, b, c]`` in degrees.

    The columns of ``R`` are the camera's axes in the thruster frame; zero angles give the seed's
    camera, whose axes are parallel to the thruster frame.
    """
    a, b, c = np.radians(np.asarray(angles_deg, dtype=float))
    ca, sa, cb, sb, cc, sc = math.cos(a), math.sin(a), math.cos(b), math.sin(b), math.cos(c), math.sin(c)
    rx = np.array([[1, 0, 0], [0, ca, -sa], [0, sa, ca]])
    ry = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
    rz = np.array([[cc, -sc, 0], [sc, cc, 0], [0, 0, 1]])
    return rz @ ry @ rx


@dataclass(frozen=True, eq=False)
class Camera:
    """A pinhole camera on the shepherd (seed 001, eqs. 15-17).

    Parameters
    ----------
    pixels : (int, int)
        ``(N, M)``: ``N`` columns (along ``x``), ``M`` rows (along ``y``).
    pixel_size_m : float
        ``Delta``, the pixel pitch, m.
    focal_length_m : float
        ``f_c``, m: the sensor plane is ``z_C = f_c``.
    offset_m : array (3,)
        Position of the focal point in the thruster frame, m (the seed's ``L_TC`` with the sign of its
        definition, see the module docstring).  The seed considers 0.1-0.2 m across the beam.
    misalignment_deg : array (3,)
        Small rotation of the camera axes, ``[about x, about y, about z]`` in degrees
        (:func:`misalignment_matrix`); zero in the seed.
    """

    pixels: tuple[int, int]
    pixel_size_m: float
    focal_length_m: float
    offset_m: np.ndarray = field(default_factory=lambda: np.zeros(3))
    misalignment_deg: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self) -> None:
        px = tuple(self.pixels) if np.ndim(self.pixels) == 1 else ()
        if len(px) != 2 or not all(isinstance(p, (int, np.integer)) and not isinstance(p, bool) and p >= 2 for p in px):
            raise InputError("camera.pixels", f"got {self.pixels!r}", "[N, M]: two integers >= 2 (columns, rows)")
        object.__setattr__(self, "pixels", (int(px[0]), int(px[1])))
        if self.pixels[0] * self.pixels[1] > MAX_PIXELS:
            raise InputError("camera.pixels", f"{self.pixels[0]} x {self.pixels[1]} = {self.pixels[0] * self.pixels[1]:,} "
                             f"pixels", f"at most {MAX_PIXELS:,} pixels (a photo of 1024 x 1024 resolves the seed's targets)")
        object.__setattr__(self, "pixel_size_m", _finite_positive("camera.pixel_size_m", self.pixel_size_m))
        object.__setattr__(self, "focal_length_m", _finite_positive("camera.focal_length_m", self.focal_length_m))
        c = np.asarray(self.offset_m, dtype=float)
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise InputError("camera.offset_m", f"got {self.offset_m!r}", "[x, y, z] of the focal point in the thruster frame, m")
        m = np.asarray(self.misalignment_deg, dtype=float)
        if m.shape != (3,) or not np.all(np.isfinite(m)) or np.any(np.abs(m) > 45):
            raise InputError("camera.misalignment_deg", f"got {self.misalignment_deg!r}",
                             "three small angles [about x, about y, about z] in degrees (|angle| <= 45)")
        c.setflags(write=False)
        m.setflags(write=False)
        object.__setattr__(self, "offset_m", c)
        object.__setattr__(self, "misalignment_deg", m)

    def __repr__(self) -> str:
        c = ", ".join(f"{float(v):.4g}" for v in self.offset_m)
        s = (f"Camera({self.pixels[0]} x {self.pixels[1]} px of {self.pixel_size_m * 1e6:.4g} um, "
             f"f_c {self.focal_length_m * 1e3:.4g} mm, offset_m [{c}]")
        if np.any(self.misalignment_deg):
            s += ", misalignment_deg [" + ", ".join(f"{float(v):.4g}" for v in self.misalignment_deg) + "]"
        return s + ")"

    # -- geometry -----------------------------------------------------------------------------
    @property
    def shape(self) -> tuple[int, int]:
        """Image array shape ``(M, N)`` (rows, columns)."""
        return self.pixels[1], self.pixels[0]

    @property
    def rotation(self) -> np.ndarray:
        """Camera-to-thruster rotation ``R`` (columns: camera axes in the thruster frame)."""
        return misalignment_matrix(self.misalignment_deg)

    @property
    def sensor_half_size_m(self) -> tuple[float, float]:
        return self.pixels[0] * self.pixel_size_m / 2, self.pixels[1] * self.pixel_size_m / 2

    @property
    def field_of_view_deg(self) -> tuple[float, float]:
        """Full field of view across ``x`` and ``y``, degrees."""
        hx, hy = self.sensor_half_size_m
        return (2 * math.degrees(math.atan(hx / self.focal_length_m)), 2 * math.degrees(math.atan(hy / self.focal_length_m)))

    def with_(self, **changes) -> "Camera":
        d = dict(pixels=self.pixels, pixel_size_m=self.pixel_size_m, focal_length_m=self.focal_length_m,
                 offset_m=self.offset_m, misalignment_deg=self.misalignment_deg)
        d.update(changes)
        return Camera(**d)

    def to_camera_frame(self, points_T) -> np.ndarray:
        """Thruster-frame points (K, 3) to the camera frame, ``P_C = R^T (P_T - c)``."""
        return (np.asarray(points_T, dtype=float) - self.offset_m) @ self.rotation

    def project(self, points_T) -> np.ndarray:
        """Sensor coordinates ``[x_s, y_s]`` (K, 2), m, of thruster-frame points (eq. 17)."""
        pc = self.to_camera_frame(points_T)
        z = pc[..., 2]
        if np.any(~(z > 0)):
            raise GeometryError("camera.offset_m", "a point lies behind the camera (z_C <= 0)",
                                "place the target in front of the camera")
        return self.focal_length_m * pc[..., :2] / z[..., None]

    def pixel_to_sensor(self, col, row) -> tuple[np.ndarray, np.ndarray]:
        """Sensor coordinates of (sub-)pixel positions, 0-based, pixel centres at integers (eq. 15, module docstring)."""
        N, M = self.pixels
        d = self.pixel_size_m
        return d * (np.asarray(col, dtype=float) + 0.5 - N / 2), d * (np.asarray(row, dtype=float) + 0.5 - M / 2)

    def sensor_to_pixel(self, x_s, y_s) -> tuple[np.ndarray, np.ndarray]:
        """Inverse of :meth:`pixel_to_sensor`: (column, row) positions."""
        N, M = self.pixels
        d = self.pixel_size_m
        return np.asarray(x_s, dtype=float) / d - 0.5 + N / 2, np.asarray(y_s, dtype=float) / d - 0.5 + M / 2

    def ray_directions(self, x_s, y_s) -> np.ndarray:
        """Thruster-frame directions (K, 3) of the lines of sight through sensor points (not normalised)."""
        x_s = np.asarray(x_s, dtype=float).ravel()
        y_s = np.asarray(y_s, dtype=float).ravel()
        d_c = np.stack([x_s, y_s, np.full_like(x_s, self.focal_length_m)], axis=1)
        if not np.any(self.misalignment_deg):
            return d_c
        return d_c @ self.rotation.T

    @classmethod
    def framing(cls, target: Target, pose, *, pixels=(1024, 1024), focal_length_m: float = 0.05,
                offset_m=(0.0, 0.0, 0.0), misalignment_deg=(0.0, 0.0, 0.0), fill: float = 0.9) -> "Camera":
        """A camera whose pixel size makes the target's image span ``fill`` of the half-sensor.

        The target's vertices are projected through this camera model (not through
        :mod:`ionshepherd.beam.projection`) and the pixel size is chosen so that the farthest one from
        the optical axis lands at ``fill`` times the half-width (or half-height) of the sensor.
        """
        if not (0 < fill <= 1):
            raise InputError("fill", f"got {fill!r}", "a share of the half-sensor in (0, 1]")
        probe = cls(pixels, 1.0, focal_length_m, offset_m, misalignment_deg)
        V = np.asarray(target.vertices_m) @ np.asarray(pose.rotation).T + np.asarray(pose.position_m)
        xy = probe.project(V)
        N, M = probe.pixels
        need = max(np.max(np.abs(xy[:, 0])) / (N / 2), np.max(np.abs(xy[:, 1])) / (M / 2))
        return probe.with_(pixel_size_m=float(need / fill))


def sensor_to_plane(xy_s, camera: Camera, z0_m: float | None, projection_distance_m: float,
                    correct: bool = True) -> np.ndarray:
    """Sensor coordinates (K, 2) to the projection plane ``z = f`` (seed 001, eqs. 18-19).

    With ``correct``: each point's line of sight from the focal point is cut at the plane
    ``z_T = z0`` and projected from the apex (the module docstring; eq. 19 with the factor ``f`` for
    an aligned camera with ``c_z = 0``).  Without: ``(f / f_c) x_s`` -- the contour as if the camera
    sat at the apex (the seed's line 2 of figure 6a).
    """
    f = _finite_positive("projection_distance_m", projection_distance_m)
    xy = np.asarray(xy_s, dtype=float).reshape(-1, 2)
    if not correct:
        return xy * (f / camera.focal_length_m)
    if z0_m is None:
        raise InputError("camera.z0_m", "is needed to correct the camera offset (eq. 19)",
                         "give z0_m (distance to the centre of mass along the beam) or lidar_distance_m")
    z0 = _finite_positive("camera.z0_m", z0_m)
    c = camera.offset_m
    if z0 <= c[2]:
        raise InputError("camera.z0_m", f"{z0!r} m is not beyond the camera (offset z {c[2]!r} m)",
                         "the distance from the apex to the target's centre of mass, larger than the camera's z")
    d = camera.ray_directions(xy[:, 0], xy[:, 1])
    if np.any(d[:, 2] <= 0):
        raise GeometryError("camera.misalignment_deg", "a line of sight does not point along +z",
                            "a camera looking along the beam (small misalignment)")
    t = (z0 - c[2]) / d[:, 2]
    P = c[None, :] + t[:, None] * d
    return f * P[:, :2] / z0


def z0_from_lidar(camera: Camera, sensor_contour, lidar_distance_m: float) -> float:
    """``z0`` from a lidar range measured from the camera's focal point along the line of sight of the
    contour's centroid: ``z0 = c_z + r d_z``, ``d`` the unit line of sight (thruster frame)."""
    r = _finite_positive("camera.lidar_distance_m", lidar_distance_m)
    cen = sensor_contour.centroid
    d = camera.ray_directions([cen.x], [cen.y])[0]
    d = d / np.linalg.norm(d)
    return float(camera.offset_m[2] + r * d[2])
