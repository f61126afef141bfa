"""Geometry helpers of the surface method: facet flags, streamline coordinates, midpoint subdivision."""

from __future__ import annotations

import numpy as np

from ....errors import GeometryError
from ...plume import Plume
from ...targets import Target

__all__ = ["face_closed_mask", "streamline_coordinates", "split", "split_to_level"]


def face_closed_mask(target: Target) -> np.ndarray:
    """Per face: True where the face belongs to a closed solid (lit on its outer side only).

    A compound target stores its parts' flags in ``meta["face_closed"]``; otherwise every face takes
    :attr:`Target.closed`.
    """
    m = target.meta.get("face_closed") if isinstance(target.meta, dict) else None
    if m is not None:
        m = np.asarray(m, dtype=bool)
        if m.shape != (len(target.faces),):
            raise GeometryError(f"{target.name}.meta.face_closed", f"has shape {m.shape}",
                                f"one flag per face ({len(target.faces)})")
        return m
    return np.full(len(target.faces), bool(target.closed))


def streamline_coordinates(points_m: np.ndarray, plume: Plume) -> np.ndarray:
    """``(X, Y) = (x, y) / h(z)``: the streamline through each thruster-frame point, labelled by its
    position at the start of the far region (m); constant along a streamline ``r = r0 h`` (seed 001)."""
    p = np.asarray(points_m, dtype=float)
    h = plume.similarity(p[:, 2])
    return p[:, :2] / h[:, None]


def split(tri: np.ndarray) -> np.ndarray:
    """Midpoint subdivision: (N, 3, 3) -> (N, 4, 3, 3); child 3 is the middle one (same centroid)."""
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    ab, bc, ca = 0.5 * (a + b), 0.5 * (b + c), 0.5 * (c + a)
    return np.stack([np.stack([a, ab, ca], 1), np.stack([ab, b, bc], 1), np.stack([ca, bc, c], 1),
                     np.stack([ab, bc, ca], 1)], axis=1)


def split_to_level(tri: np.ndarray, owner: np.ndarray, level: np.ndarray):
    """Split each triangle ``level[i]`` times (levels may differ per triangle)."""
    out_t, out_o = [], []
    tri, owner, level = np.asarray(tri), np.asarray(owner), np.asarray(level)
    while len(tri):
        done = level <= 0
        out_t.append(tri[done])
        out_o.append(owner[done])
        tri, owner, level = tri[~done], owner[~done], level[~done]
        if len(tri):
            tri = split(tri).reshape(-1, 3, 3)
            owner = np.repeat(owner, 4)
            level = np.repeat(level - 1, 4)
    return np.concatenate(out_t), np.concatenate(out_o)


_split = split
_split_to_level = split_to_level
