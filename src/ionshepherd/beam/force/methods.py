"""The registry of force methods and :func:`beam_force`, which dispatches through it.

Every method has one signature (SciPy's ``integrate._ivp`` ``METHODS`` is the model)::

    fn(target, pose, plume, *, contour, projection_distance_m, concave_ratio, **options) -> ForceResult

and :data:`METHODS` maps its name to it.  Iterating :data:`METHODS` gives the names.
"""

from __future__ import annotations

import functools
import inspect
from collections.abc import Callable
from typing import Any

from ...errors import InputError
from ..plume import Plume
from ..projection import Pose
from ..targets import Target
from .projected import DEFAULT_PROJECTION_DISTANCE_M, contour_force, grid_force
from .result import ForceResult
from .surface import surface_force

__all__ = ["METHODS", "beam_force", "method_options"]

#: Force methods by name: ``"grid"`` (seed 001's beam elements), ``"contour"`` (the exact plane
#: integral along the contour), ``"surface"`` (3-D integration with self-shadowing, any plume model).
METHODS: dict[str, Callable[..., ForceResult]] = {"grid": grid_force, "contour": contour_force,
                                                  "surface": surface_force}

_COMMON = ("contour", "projection_distance_m", "concave_ratio")


def method_options(method: str) -> tuple[str, ...]:
    """The options (keyword arguments beyond the common ones) that ``method`` takes."""
    return _options_of(_lookup(method))


@functools.cache
def _options_of(fn) -> tuple[str, ...]:
    return tuple(n for n, p in inspect.signature(fn).parameters.items()
                 if p.kind is inspect.Parameter.KEYWORD_ONLY and n not in _COMMON)


def _lookup(method: str) -> Callable[..., ForceResult]:
    try:
        return METHODS[method]
    except (KeyError, TypeError):
        raise InputError("force.method", f"unknown method {method!r}", "one of " + ", ".join(map(repr, METHODS))) from None


def beam_force(
    target: Target,
    pose: Pose,
    plume: Plume,
    *,
    method: str = "contour",
    contour: str = "convex",
    projection_distance_m: float = DEFAULT_PROJECTION_DISTANCE_M,
    concave_ratio: float = 0.3,
    **method_options_: Any,
) -> ForceResult:
    """Force and torque of the beam on ``target`` at ``pose`` (seed 001, steps 1-6 of its algorithm).

    Parameters
    ----------
    target : Target
    pose : Pose
        Centre of mass and attitude in the thruster frame.
    plume : Plume
    method : {"contour", "grid", "surface"}
        A name of :data:`METHODS`.
    contour : {"convex", "concave", "silhouette"}
        How the projection's outline is built (:func:`ionshepherd.beam.projection.target_contour`);
        the surface method integrates over the mesh and ignores it.
    projection_distance_m : float
        ``f``, m.  The result does not depend on it (the conical model is scale-free); it sets the
        units of the returned contour.
    concave_ratio : float
        The concave hull's normalised parameter.
    **method_options_
        The method's own options (:func:`method_options`): ``truncate_at_divergence`` (contour);
        ``rings``, ``sectors``, ``node_rule``, ``area_rule``, ``center_rule`` (grid); those of
        :func:`~ionshepherd.beam.force.surface.surface_force` (surface).

    Raises
    ------
    InputError
        An unknown method, or an option the method does not take (named).
    """
    fn = _lookup(method)
    allowed = _options_of(fn)
    for key in method_options_:
        if key not in allowed:
            raise InputError(f"force.{key}", f"is not an option of the {method!r} method",
                             f"its options: {', '.join(allowed) or 'none'}")
    return fn(target, pose, plume, contour=contour, projection_distance_m=projection_distance_m,
              concave_ratio=concave_ratio, **method_options_)
