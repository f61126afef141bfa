"""The level that tells the target from the sky (seed 001, step 3.B.1: "choosing some threshold").

The seed leaves the threshold open.  Three choices:

``"otsu"``
    Otsu's method on the whole image (:func:`threshold_level`).  For a target whose lit faces have
    about one grey level it puts the contour at half contrast, which is what the sub-pixel contour
    needs.  It fails on a target with two distinct face levels (a bright end cap and a greyer side of
    a cylinder seen obliquely): the image then has three levels, and Otsu's single split can fall
    between the two faces, so the greyer face is taken for sky and the force is underestimated by
    tens of per cent (measured on the tumbling cylinder of ``examples/tumbling_loop.toml``: 2 of 46
    photos at 128 px, 30 % and 38 % low).
``"local"``
    Local contrast (:func:`local_contrast`): the image is rescaled pixel by pixel so that the sky is
    0 and the face nearest to each pixel is 1, then cut at 0.5.  Every edge is then at half the
    contrast between the sky and the face it bounds, whatever the faces' levels.
a number in (0, 1)
    A fixed level of full scale.
"""

from __future__ import annotations

import numpy as np

from ...errors import GeometryError, InputError

__all__ = ["THRESHOLD_METHODS", "threshold_level", "sky_level", "local_contrast", "median3"]

#: Named thresholds (a number in (0, 1) is a fixed level).
THRESHOLD_METHODS = ("otsu", "local")

#: :func:`local_contrast`: a pixel is surely the target's when, median-filtered over 3 x 3 pixels, it
#: is this many of the filtered sky's noise sigmas above the sky (or this share of the image's range,
#: :data:`TARGET_MIN_CONTRAST`, if the photo is noiseless).  The filter divides the noise by about 2.5,
#: so a face 0.4 above a sky of sigma 0.15 (the noisy example of docs/camera.md) still stands out.
TARGET_SIGMAS = 5.0
TARGET_MIN_CONTRAST = 0.05
#: :func:`local_contrast`: the face level of an edge is read this many pixels inside the target's
#: outer pixels (past the anti-aliased edge), then, once the edges are known, this many inside half
#: contrast (past a blurred edge: 3 px is 2 sigma of a 1.5 px blur, 98 % of the face level).
INTERIOR_DEPTH_PX = 2
HALF_CONTRAST_DEPTH_PX = 3
#: :func:`local_contrast` works in the target's bounding box widened by this (beyond: the sky).
CROP_MARGIN_PX = 8


def threshold_level(grey: np.ndarray, threshold: str | float = "otsu") -> float:
    """The grey level that splits target from background (seed 001, step 3.B.1).

    ``"otsu"``: Otsu's method (:func:`skimage.filters.threshold_otsu`), the middle of the optimal range
    where it is flat (a crisp two-level image); a number in (0, 1): that fixed level of full scale.
    (``"local"`` is not one level: :func:`local_contrast`.)
    """
    if isinstance(threshold, str):
        if threshold != "otsu":
            raise InputError("camera.threshold", f"got {threshold!r}", "'otsu', 'local' or a fixed level in (0, 1)")
        from skimage.filters import threshold_otsu

        g = np.asarray(grey, dtype=float)
        _check_not_uniform(g)
        # Otsu's between-class variance is flat between the two modes of a crisp two-level image, and
        # skimage returns the lowest level of that plateau; take its middle (the same method run on the
        # negative image gives the plateau's top), so that a sub-pixel contour sits at half contrast.
        low = float(threshold_otsu(g))
        high = 1.0 - float(threshold_otsu(1.0 - g))
        return 0.5 * (low + high) if high > low else low
    if isinstance(threshold, bool) or not isinstance(threshold, (int, float)) or not (0.0 < threshold < 1.0):
        raise InputError("camera.threshold", f"got {threshold!r}", "'otsu', 'local' or a fixed level in (0, 1) of full scale")
    return float(threshold)


def _check_not_uniform(g: np.ndarray) -> None:
    if float(g.max()) == float(g.min()):
        raise GeometryError("image", f"is uniform (every pixel {float(g.max()):.4g}): no target to find",
                            "a photo in which the target is brighter than the background")


def sky_level(grey: np.ndarray) -> tuple[float, float]:
    """The sky's grey level and its noise (median and 1.4826 x the median absolute deviation, robust to
    the target's pixels while they are a minority) from the image's one-pixel frame, the sky around a
    target in view; from the pixels below Otsu's level when the target covers 30 % of the frame or more."""
    from skimage.filters import threshold_otsu

    g = np.asarray(grey, dtype=float)
    _check_not_uniform(g)
    level = float(threshold_otsu(g))  # a split between sky and target is all this needs (not the plateau's middle)
    frame = np.concatenate([g[0], g[-1], g[1:-1, 0], g[1:-1, -1]])
    sky = frame if np.count_nonzero(frame < level) >= 0.7 * frame.size else g[g < level]
    b = float(np.median(sky))
    return b, 1.4826 * float(np.median(np.abs(sky - b)))


#: The last image :func:`local_contrast` normalised, by its bytes' digest: the pipeline often contours
#: one photo twice (the grey and the binary contour, corrected and not).
_LAST: dict = {}


def local_contrast(grey: np.ndarray) -> np.ndarray:
    """The image rescaled by the local contrast: (G - b) / (s - b), b the sky's level, s the level of
    the target's face nearest to each pixel; an edge is at 0.5 of it (half coverage of a pixel).

    The image median-filtered over 3 x 3 pixels (against the noise) gives the sky (:func:`sky_level`),
    the target's pixels (above b + max(:data:`TARGET_SIGMAS` sigma, :data:`TARGET_MIN_CONTRAST` of the
    range), sigma the filtered sky's noise) and the face levels: every pixel takes the level of its nearest interior pixel
    (:func:`scipy.ndimage.distance_transform_edt`), first :data:`INTERIOR_DEPTH_PX` pixels inside the
    target's pixels (past the anti-aliasing), then, from that first cut at 0.5,
    :data:`HALF_CONTRAST_DEPTH_PX` pixels inside half contrast (past a blur).
    On a photo whose faces have one level this is Otsu's half contrast; on one with a bright and a
    grey face each edge is cut at half its own contrast.

    The same photo again (equal bytes) gets the same read-only array back from a one-photo memory.
    """
    import hashlib

    g = np.ascontiguousarray(grey, dtype=float)
    key = (g.shape, hashlib.blake2b(g.view(np.uint8), digest_size=16).digest())
    hit = _LAST.get(key)
    if hit is None:
        hit = _local_contrast(g)
        hit.flags.writeable = False
        _LAST.clear()
        _LAST[key] = hit
    return hit


def median3(grey: np.ndarray) -> np.ndarray:
    """The 3 x 3 median of an image, edges reflected: ``scipy.ndimage.median_filter(grey, size=3)`` value for
    value (a median is one of the nine values), by the 19 compare-exchanges of the optimal median-of-9
    network (Paeth 1990; Devillard's ``opt_med9``) on the nine shifted views, elementwise."""
    g = np.asarray(grey, dtype=float)
    M, N = g.shape
    q = np.pad(g, 1, mode="symmetric")  # numpy's "symmetric" is scipy's "reflect": d c b a | a b c d
    p = [q[i:i + M, j:j + N] for i in range(3) for j in range(3)]
    for a, b in ((1, 2), (4, 5), (7, 8), (0, 1), (3, 4), (6, 7), (1, 2), (4, 5), (7, 8), (0, 3), (5, 8), (4, 7),
                 (3, 6), (1, 4), (2, 5), (4, 7), (4, 2), (6, 4), (4, 2)):
        p[a], p[b] = np.minimum(p[a], p[b]), np.maximum(p[a], p[b])
    return p[4]


def _local_contrast(grey: np.ndarray) -> np.ndarray:
    """:func:`local_contrast` without its memory."""
    from scipy import ndimage

    g = np.asarray(grey, dtype=float)
    _check_not_uniform(g)
    face = median3(g) if g.size <= 2**18 else ndimage.median_filter(g, size=3)  # the same values; each the faster
    b, sigma = sky_level(face)
    top = float(face.max())
    target = face > b + max(TARGET_SIGMAS * sigma, TARGET_MIN_CONTRAST * (top - b))
    if not target.any():
        raise GeometryError("image", f"no pixel stands out of the sky (level {b:.4g}, noise {sigma:.3g} after a "
                            "3 x 3 median)", "check that the target is in the field of view, or use a fixed camera.threshold")
    # the work is done in the target's bounding box widened by CROP_MARGIN_PX; the sky beyond is scaled
    # by the faces' median level (it is far below 0.5 there whatever the scale)
    rows_t, cols_t = np.nonzero(target)
    r0, r1 = max(0, int(rows_t.min()) - CROP_MARGIN_PX), min(g.shape[0], int(rows_t.max()) + CROP_MARGIN_PX + 1)
    c0, c1 = max(0, int(cols_t.min()) - CROP_MARGIN_PX), min(g.shape[1], int(cols_t.max()) + CROP_MARGIN_PX + 1)
    gc, fc, tc = g[r0:r1, c0:c1], face[r0:r1, c0:c1], target[r0:r1, c0:c1]
    square = np.ones((3, 3), bool)

    def normalised(inner):
        rows, cols = ndimage.distance_transform_edt(~inner, return_distances=False, return_indices=True)
        return (gc - b) / np.maximum(fc[rows, cols] - b, 1e-12)

    inner = ndimage.binary_erosion(tc, square, iterations=INTERIOR_DEPTH_PX)
    if not inner.any():  # a target a few pixels across: its own pixels
        inner = tc
    first = normalised(inner)
    deeper = ndimage.binary_erosion(first > 0.5, square, iterations=HALF_CONTRAST_DEPTH_PX)
    if deeper.any():
        inner = deeper
    out = (g - b) / max(float(np.median(fc[inner])) - b, 1e-12)
    out[r0:r1, c0:c1] = normalised(inner)
    return out
