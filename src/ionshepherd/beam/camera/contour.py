"""The seed's photo pipeline up to the contour: grey image ``G`` -> binary ``B`` (:mod:`.threshold`) ->
contour ``C`` (:func:`skimage.measure.find_contours`, sub-pixel) -> sensor coordinates (eq. 15) ->
the projection plane (eqs. 18-19), with speck removal and the pipeline's warnings
(seed 001, steps 3.B.1-3.B.4)."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely

from ...errors import GeometryError, InputError
from .model import Camera, _finite_positive, sensor_to_plane
from .render import RenderedImage
from .threshold import THRESHOLD_METHODS, local_contrast, threshold_level

__all__ = ["ImageContour", "ImageContourWarning", "ContourClippedWarning", "ManyBlobsWarning", "MANY_BLOBS",
           "AUTO_MIN_AREA_SHARE", "THRESHOLD_METHODS", "CONTOUR_SOURCES", "resolve_min_area_px", "threshold_level",
           "extract_contour"]

#: What ``find_contours`` runs on: the grey image at the threshold level (sub-pixel), or the binary image.
CONTOUR_SOURCES = ("grey", "binary")


#: More blobs than this left after speck removal raise :class:`ManyBlobsWarning` (the target is one body).
MANY_BLOBS = 3
#: ``min_blob_area_px = "auto"``: blobs and holes under this share of the largest blob's pixels are
#: specks (with a floor of 2 pixels), see :func:`resolve_min_area_px`.
AUTO_MIN_AREA_SHARE = 1e-3


class ImageContourWarning(UserWarning):
    """Base class of the warnings of the photo pipeline."""


class ContourClippedWarning(ImageContourWarning):
    """The target touches the image border: the contour is clipped and the force underestimated."""


class ManyBlobsWarning(ImageContourWarning):
    """Many separate blobs remain after speck removal: noise, or more than one object in the photo."""


def resolve_min_area_px(value, largest_blob_px: int) -> float:
    """The speck size in pixels: a number as given, or ``"auto"``: ``max(2, AUTO_MIN_AREA_SHARE * largest)``.

    ``"auto"`` scales with the target's image (1e-3 of the largest blob's pixels): a speck that small
    changes the intercepted flux by about 0.1 % at most, while the noise specks (a few to a few tens
    of pixels at any resolution) are removed once the target spans more than a few hundred pixels.
    """
    if value == "auto":
        return max(2.0, AUTO_MIN_AREA_SHARE * float(largest_blob_px))
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (math.isfinite(value) and value >= 0):
        raise InputError("camera.min_blob_area_px", f"got {value!r}", "\"auto\", zero or a positive area in pixels")
    return float(value)


@dataclass(frozen=True, eq=False)
class ImageContour:
    """The contour found in a photo.

    Attributes
    ----------
    level : float
        Threshold used: a grey level (full scale 1), or 0.5 of the local contrast when
        ``threshold_method`` is ``"local"``.
    binary : ndarray (M, N) of bool
        ``B``: pixels above ``level``.
    rings_px : list of ndarray (K, 2)
        ``C``: the contour rings in pixel positions ``[c1, c2]`` (column, row; 0-based, pixel centres
        at integers), closed (first point repeated).
    sensor : shapely Polygon or MultiPolygon
        The contour on the sensor plane (eq. 15), m.
    plane : shapely Polygon or MultiPolygon
        The contour on the projection plane ``z = f``, m: corrected for the camera offset (eq. 19,
        generalised) when ``corrected``, else just scaled by ``f / f_c``.
    corrected : bool
    z0_m : float or None
        Distance estimate used by the correction, m.
    projection_distance_m : float
        ``f``, m.
    blobs, holes : int
        Number of separate parts and of holes (after speck removal).
    touches_border : bool
        A kept blob reaches the image border (the contour is clipped there).
    min_blob_area_px, min_hole_area_px : float
        Speck sizes used (``"auto"`` resolved), pixels.
    dropped_blobs, filled_holes : int
        Specks removed: blobs above the level and holes below it with fewer pixels than those sizes.
    dropped_area_px : float
        Net pixels that speck removal took away (removed blob pixels less filled hole pixels).
    threshold_method : str
        ``"local"``, ``"otsu"`` or ``"fixed"``.
    """

    level: float
    binary: np.ndarray
    rings_px: list
    sensor: Any
    plane: Any
    corrected: bool
    z0_m: float | None
    projection_distance_m: float
    blobs: int
    holes: int
    touches_border: bool
    min_blob_area_px: float = 0.0
    min_hole_area_px: float = 0.0
    dropped_blobs: int = 0
    filled_holes: int = 0
    dropped_area_px: float = 0.0
    threshold_method: str = "fixed"

    def __repr__(self) -> str:
        return (f"ImageContour({self.threshold_method} level {self.level:.4g}, {self.blobs} blob(s), {self.holes} hole(s), "
                f"{sum(len(r) - 1 for r in self.rings_px)} points, area {float(self.plane.area):.4g} m^2 at "
                f"f = {self.projection_distance_m:.4g} m, {'corrected' if self.corrected else 'uncorrected'}"
                f"{', touches the border' if self.touches_border else ''})")

    def as_dict(self) -> dict:
        return {"threshold": self.threshold_method, "threshold_level": self.level, "corrected": self.corrected, "z0_m": self.z0_m,
                "blobs": self.blobs, "holes": self.holes, "touches_border": self.touches_border,
                "min_blob_area_px": self.min_blob_area_px, "min_hole_area_px": self.min_hole_area_px,
                "dropped_blobs": self.dropped_blobs, "filled_holes": self.filled_holes,
                "dropped_area_px": self.dropped_area_px,
                "contour_points": int(sum(len(r) - 1 for r in self.rings_px)),
                "contour_area_m2": float(self.plane.area), "projection_distance_m": self.projection_distance_m}


def _padded(grey: np.ndarray, level: float, source: str) -> np.ndarray:
    """The image with a one-pixel frame below the level, so that every contour closes.

    For the grey source the frame's values mirror the border pixels about the level, so a contour
    clipped by the border crosses exactly at the sensor's edge (half a pixel out).
    """
    if source == "binary":
        b = (grey > level).astype(float)
        return np.pad(b, 1, constant_values=0.0)
    g = np.pad(grey, 1, mode="edge")
    frame = np.ones_like(g, dtype=bool)
    frame[1:-1, 1:-1] = False
    mirrored = np.minimum(g, 2 * level - g) - 1e-9
    g[frame] = mirrored[frame]
    return g


def _rings_to_geometry(rings: list[np.ndarray]):
    """The region bounded by non-crossing closed rings (holes and islands kept), in O(n log n).

    Rings of one level set never cross, so the region is their even-odd union: a ring nested in an
    even number of others is a shell, in an odd number a hole of its innermost container.  The
    nesting comes from an STRtree query of one vertex of every ring against the ring polygons (a
    vertex of ring ``i`` inside ring ``j`` means ``i`` lies inside ``j``), so the cost is near-linear in
    the number of rings instead of the quadratic symmetric difference of every ring with all others.
    """
    rings = [np.asarray(r, dtype=float) for r in rings if len(r) >= 4]
    if not rings:
        return shapely.Polygon()
    polys = shapely.polygons([shapely.linearrings(r) for r in rings])
    area = shapely.area(polys)
    keep = area > 0
    rings = [r for r, k in zip(rings, keep) if k]
    polys, area = polys[keep], area[keep]
    n = len(polys)
    if n == 0:
        return shapely.Polygon()
    if n == 1:
        return shapely.make_valid(polys[0]) if not polys[0].is_valid else polys[0]
    tree = shapely.STRtree(polys)
    pts = shapely.points(np.array([r[0] for r in rings]))
    i_in, j_out = tree.query(pts, predicate="within")
    sel = i_in != j_out
    i_in, j_out = i_in[sel], j_out[sel]
    depth = np.bincount(i_in, minlength=n)
    # the innermost container: the smallest-area ring containing it
    parent = np.full(n, -1)
    best = np.full(n, np.inf)
    order = np.argsort(-area[j_out], kind="stable")  # larger first, so the smallest ends up written last
    for i, j in zip(i_in[order], j_out[order]):
        if area[j] < best[i]:
            best[i], parent[i] = area[j], j
    holes: dict[int, list] = {}
    for i in np.nonzero(depth % 2 == 1)[0]:
        holes.setdefault(int(parent[i]), []).append(rings[i])
    parts = []
    for i in np.nonzero(depth % 2 == 0)[0]:
        p = shapely.Polygon(rings[i], holes.get(int(i), []))
        if not p.is_valid:
            p = shapely.make_valid(p)
        parts.extend(g for g in shapely.get_parts(p) if isinstance(g, shapely.Polygon) and g.area > 0)
    if not parts:
        return shapely.Polygon()
    return parts[0] if len(parts) == 1 else shapely.MultiPolygon(parts)


def _remove_specks(B: np.ndarray, min_blob, min_hole):
    """Blobs (4-connected pixels above the level, as ``find_contours`` joins them) and holes (8-connected
    pixels below it, not reaching the border) with fewer pixels than the speck sizes.

    Returns ``(drop, fill, min_blob_px, min_hole_px, n_dropped, n_filled)``: boolean masks of the blob
    pixels to push below the level and the hole pixels to lift above it.  Linear in the pixels.
    """
    from scipy import ndimage

    lab, n = ndimage.label(B)  # 4-connectivity: high pixels are face-connected in find_contours
    size = np.bincount(lab.ravel(), minlength=n + 1)
    largest = int(size[1:].max()) if n else 0
    mb = resolve_min_area_px(min_blob, largest)
    mh = resolve_min_area_px(min_blob if min_hole is None else min_hole, largest)
    small = size < mb
    small[0] = False
    drop = small[lab]
    B2 = B & ~drop
    lab_h, nh = ndimage.label(~B2, structure=np.ones((3, 3), bool))  # low pixels: fully connected
    size_h = np.bincount(lab_h.ravel(), minlength=nh + 1)
    border = np.unique(np.concatenate([lab_h[0], lab_h[-1], lab_h[:, 0], lab_h[:, -1]]))
    small_h = size_h < mh
    small_h[0] = False
    small_h[border] = False
    fill = small_h[lab_h]
    return drop, fill, mb, mh, int(small.sum()), int(small_h.sum())


def extract_contour(
    grey,
    camera: Camera,
    *,
    z0_m: float | None = None,
    projection_distance_m: float = 1.0,
    threshold: str | float = "local",
    correct: bool = True,
    contour_source: str = "grey",
    min_blob_area_px: float | str = "auto",
    min_hole_area_px: float | str | None = None,
) -> ImageContour:
    """The target's contour on the projection plane from a grey image (seed 001, steps 3.B.1-3.B.4).

    Parameters
    ----------
    grey : ndarray (M, N) or RenderedImage
        The grey image ``G`` in [0, 1] (read a file with :func:`ionshepherd.io.images.read_image`).
    camera : Camera
        Must have the image's size.
    z0_m : float
        Distance from the apex to the centre of mass along the beam, m (eq. 19); needed if ``correct``.
    projection_distance_m : float
        ``f`` of the plane the contour is returned on, m.
    threshold : "otsu", "local" or float
        Level of the binary image ``B`` (:func:`~ionshepherd.beam.camera.threshold.threshold_level`);
        ``"local"``: the image is first normalised by the local contrast
        (:func:`~ionshepherd.beam.camera.threshold.local_contrast`) and cut at 0.5, half-way between
        the sky and the face next to each edge (for a target whose faces differ in brightness).
    correct : bool
        Correct the camera offset (eq. 19, generalised); False gives the seed's uncorrected contour.
    contour_source : {"grey", "binary"}
        ``find_contours`` on ``G`` at the level (sub-pixel, the default) or on ``B`` at 0.5 (the
        seed's pixel contour: a staircase through pixel edges' midpoints).
    min_blob_area_px : float or "auto"
        Blobs of fewer pixels above the level (4-connected, as ``find_contours`` joins them) are
        removed before the contour is traced: noise specks.  ``"auto"`` (default):
        ``max(2, 1e-3 x the largest blob's pixels)`` (:func:`resolve_min_area_px`); 0 keeps all.
    min_hole_area_px : float or "auto", optional
        The same for holes (8-connected pixels below the level inside a blob), which are filled;
        default: as ``min_blob_area_px``.

    Notes
    -----
    Speck removal works on the pixels (linear time): a removed blob's pixels are set just below the
    level and a filled hole's just above it, which leaves the sub-pixel contour of every kept blob
    unchanged (marching squares interpolates a kept edge between a kept pixel and its face
    neighbours, none of which is a speck pixel).

    Warns
    -----
    ContourClippedWarning
        If a kept blob touches the image border.
    ManyBlobsWarning
        If more than :data:`MANY_BLOBS` blobs remain; it says how many and the share of the area
        outside the largest.

    Raises
    ------
    GeometryError
        If no pixel is above the threshold (an empty image), or the image is uniform.
    InputError
        If the image's size does not match ``camera.pixels``.
    """
    from skimage import measure

    if isinstance(grey, RenderedImage):
        grey = grey.grey
    elif isinstance(grey, (str, bytes)) or hasattr(grey, "__fspath__"):
        raise InputError("image", f"got the path {str(grey)!r}",
                         "an array or a RenderedImage: read the file first (ionshepherd.io.images.read_image)")
    g = np.asarray(grey, dtype=float)
    if g.ndim != 2:
        raise InputError("image", f"has shape {g.shape}", "a 2-D grey image")
    if g.shape != camera.shape:
        raise InputError("camera.pixels", f"are {list(camera.pixels)} but the image is {g.shape[1]} x {g.shape[0]} "
                         "(columns x rows)", f"pixels = [{g.shape[1]}, {g.shape[0]}] to match the photo")
    if contour_source not in CONTOUR_SOURCES:
        raise InputError("camera.contour_source", f"got {contour_source!r}", "'grey' or 'binary'")
    resolve_min_area_px(min_blob_area_px, 0)  # validate early
    if min_hole_area_px is not None:
        try:
            resolve_min_area_px(min_hole_area_px, 0)
        except InputError as exc:
            raise InputError("camera.min_hole_area_px", exc.problem, exc.fix) from None
    f = _finite_positive("projection_distance_m", projection_distance_m)
    if isinstance(threshold, str) and threshold == "local":
        g, level = local_contrast(g), 0.5
    else:
        level = threshold_level(g, threshold)
    B = g > level
    if not B.any():
        raise GeometryError("image", f"no pixel is brighter than the threshold {level:.4g} (brightest {float(g.max()):.4g})",
                            "check that the target is in the field of view, or lower camera.threshold")
    drop, fill, mb, mh, n_drop, n_fill = _remove_specks(B, min_blob_area_px, min_hole_area_px)
    if n_drop or n_fill:
        B = (B & ~drop) | fill
        # just across the level: 1e-6 of full scale, far beyond rounding, far below any grey step
        # (a filled hole may hold dropped specks: the fill, computed after the drop, wins)
        g = np.where(fill, np.maximum(g, level + 1e-6), np.where(drop, np.minimum(g, level - 1e-6), g))
    if not B.any():
        raise GeometryError("image", f"no blob of {mb:g} pixels or more is brighter than the threshold {level:.4g}",
                            "check the exposure and the field of view, or lower camera.min_blob_area_px")
    touches = bool(B[0].any() or B[-1].any() or B[:, 0].any() or B[:, -1].any())
    if touches:
        warnings.warn("the target touches the image border: its contour is clipped there and the force is "
                      "underestimated (widen the field of view: larger pixel_size_m or shorter focal_length_m)",
                      ContourClippedWarning, stacklevel=2)
    padded = _padded(g, level, contour_source)
    lvl = 0.5 if contour_source == "binary" else level
    raw = measure.find_contours(padded, lvl)
    rings_px, rings_s = [], []
    for rc in raw:
        if len(rc) < 4:
            continue
        col = rc[:, 1] - 1.0
        row = rc[:, 0] - 1.0
        rings_px.append(np.c_[col, row])
        xs, ys = camera.pixel_to_sensor(col, row)
        rings_s.append(np.c_[xs, ys])
    sensor = _rings_to_geometry(rings_s)
    if sensor.is_empty:
        raise GeometryError("image", f"no contour encloses {mb:g} pixels or more above the threshold {level:.4g}",
                            "check the exposure and the field of view, or lower camera.min_blob_area_px")
    plane = shapely.transform(sensor, lambda xy: sensor_to_plane(xy, camera, z0_m, f, correct))
    plane = shapely.make_valid(plane)
    parts = [p for p in shapely.get_parts(plane) if isinstance(p, shapely.Polygon) and p.area > 0]
    plane = parts[0] if len(parts) == 1 else shapely.MultiPolygon(parts)
    n_holes = sum(len(p.interiors) for p in parts)
    if len(parts) > MANY_BLOBS:
        areas = np.sort([p.area for p in parts])[::-1]
        warnings.warn(f"{len(parts)} separate blobs remain after removing specks under {mb:g} px; the target is usually "
                      f"one body: the {len(parts) - 1} besides the largest carry {100 * areas[1:].sum() / areas.sum():.3g} % "
                      f"of the contour's area (noise or a second object: raise camera.min_blob_area_px, check "
                      f"camera.threshold, or lower the noise)", ManyBlobsWarning, stacklevel=2)
    dropped_px = float((drop & ~fill).sum()) - float((fill & ~drop).sum())
    return ImageContour(level, B, rings_px, sensor, plane, bool(correct), None if z0_m is None else float(z0_m),
                        f, len(parts), n_holes, touches, mb, mh, n_drop, n_fill, dropped_px,
                        threshold if isinstance(threshold, str) else "fixed")
