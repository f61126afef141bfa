"""Force and torque of the ion beam on a target; every method has one signature and one result type.

    beam_force(target, pose, plume, method="contour", contour="convex", ...) -> ForceResult

Methods (:data:`METHODS`, :mod:`.methods`)
-------------------------------------------
``"grid"``
    Seed 001's beam finite elements and point-in-polygon test (eqs. 9-14), :mod:`.grid`.
``"contour"``
    The same integral done exactly along the contour's edges, :mod:`.contour`.
``"surface"``
    Integration of eq. 1 over the lit surface with self-shadowing, any plume model, :mod:`.surface`.

The first two work on the central projection, which is exact in the conical plume (seed 001, text
before eq. 8), :mod:`.projected`.  :func:`force_from_contour` takes a contour directly (from a photo,
for instance), and :func:`beam_force_batch` evaluates many poses at once (:mod:`.batch`).  Results
are :class:`ForceResult` and :class:`BatchForceResult` (:mod:`.result`), one JSON schema for both.
"""

from __future__ import annotations

from .batch import beam_force_batch
from .methods import METHODS, beam_force, method_options
from .projected import PROJECTION_METHODS, contour_force, force_from_contour, grid_force
from .result import BatchForceResult, ForceResult
from .surface import surface_force

__all__ = ["ForceResult", "BatchForceResult", "METHODS", "PROJECTION_METHODS", "beam_force", "force_from_contour",
           "beam_force_batch", "method_options", "grid_force", "contour_force", "surface_force"]
