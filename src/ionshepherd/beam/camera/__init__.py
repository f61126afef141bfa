"""From a camera photo of the target to the beam force (seed 001, eqs. 15-19, figure 6, steps 3.B.1-3.B.4).

The shepherd's camera is a central projection (seed 001, "ОПРЕДЕЛЕНИЕ КОНТУРА ПО ФОТОСНИМКУ"), so a
photo of the debris gives the contour that the force methods need, without knowing the target's shape
or attitude.  This package holds

* :mod:`.model`: :class:`Camera`, a pinhole camera (``N x M`` pixels of size ``Delta``, focal length
  ``f_c``, focal point at ``offset_m`` in the thruster frame, optionally misaligned), the pixel <->
  sensor map (eq. 15), the correction of the camera offset (:func:`sensor_to_plane`, eqs. 16-19) and
  :func:`z0_from_lidar`; its docstring states the conventions and the deviations from the printed
  equations;
* :mod:`.render`: :func:`render`, a synthetic photo of any target at a pose (ray casting through the
  pixels, Lambert shading, anti-aliased edges, optional blur and noise), **independent** of
  :mod:`ionshepherd.beam.projection`, which it is used to test;
* :mod:`.threshold`: the level that tells the target from the sky: the local contrast (the default:
  each edge at half the contrast between the sky and the face beside it), Otsu's level or a fixed one;
* :mod:`.contour`: grey image ``G`` -> binary ``B`` -> contour ``C`` (sub-pixel) -> sensor
  coordinates -> contour on the projection plane (:func:`extract_contour`);
* :mod:`.pipeline`: :func:`force_from_image`, the force from the photo
  (:func:`ionshepherd.beam.force.force_from_contour`, any projection method).

Physics reads and writes no files: PNG/JPEG files are read and written by :mod:`ionshepherd.io.images`.
"""

from __future__ import annotations

from .contour import (
                      AUTO_MIN_AREA_SHARE,
                      CONTOUR_SOURCES,
                      MANY_BLOBS,
                      THRESHOLD_METHODS,
                      ContourClippedWarning,
                      ImageContour,
                      ImageContourWarning,
                      ManyBlobsWarning,
                      extract_contour,
                      resolve_min_area_px,
                      threshold_level,
)
from .model import Camera, misalignment_matrix, sensor_to_plane, z0_from_lidar
from .pipeline import PhotoForceResult, force_from_image
from .render import RENDER_ENGINES, RenderedImage, render
from .threshold import local_contrast, sky_level

__all__ = [
    "Camera", "RenderedImage", "ImageContour", "PhotoForceResult", "ImageContourWarning", "ContourClippedWarning",
    "ManyBlobsWarning", "MANY_BLOBS", "AUTO_MIN_AREA_SHARE", "resolve_min_area_px",
    "misalignment_matrix", "render", "threshold_level", "local_contrast", "sky_level", "extract_contour",
    "sensor_to_plane", "z0_from_lidar", "force_from_image", "THRESHOLD_METHODS", "CONTOUR_SOURCES", "RENDER_ENGINES",
]
