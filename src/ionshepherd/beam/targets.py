"""Target bodies as triangle meshes in the body frame (seed 001, "the target surface as a finite-element mesh").

Every target is a :class:`Target`: vertices in metres in the body frame, whose origin is the centre
of mass and whose axes are the principal axes (seed 001), and triangular faces with outward normals
(counter-clockwise seen from outside).  Primitives are built here with numpy, and any mesh from its
arrays (:func:`from_arrays`, or the :class:`Target` constructor); mesh files (STL/OBJ/PLY) are read by
:func:`ionshepherd.io.meshes.load_mesh`, which builds the Target from the file's arrays.

Conventions: a cylinder's axis is body ``x`` (the convention that reproduces seed 001's example,
see :mod:`ionshepherd.frames`); a plate lies in the body ``x-y`` plane with its normal along ``z``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import GeometryError, InputError

__all__ = ["Target", "cylinder", "box", "sphere", "plate", "from_arrays"]


@dataclass(frozen=True, eq=False)
class Target:
    """A rigid target: a triangle mesh in its body frame.

    Parameters
    ----------
    vertices_m : ndarray, shape (V, 3)
        Vertex coordinates in the body frame, m (origin at the centre of mass).
    faces : ndarray of int, shape (F, 3)
        Vertex indices of each triangle, counter-clockwise seen from outside.
    name : str
        A label for reports.
    closed : bool
        True for a watertight solid; False for a surface (a plate), which is lit on both sides.
    """

    vertices_m: np.ndarray
    faces: np.ndarray
    name: str = "target"
    closed: bool = True
    meta: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        v = np.ascontiguousarray(self.vertices_m, dtype=float)
        f = np.ascontiguousarray(self.faces, dtype=np.int64)
        if v.ndim != 2 or v.shape[1] != 3 or len(v) < 3:
            raise GeometryError(f"{self.name}.vertices_m", f"has shape {v.shape}", "an (V, 3) array with V >= 3")
        if f.ndim != 2 or f.shape[1] != 3 or len(f) < 1:
            raise GeometryError(f"{self.name}.faces", f"has shape {f.shape}", "an (F, 3) array of vertex indices")
        if not np.all(np.isfinite(v)):
            bad = int(np.flatnonzero(~np.all(np.isfinite(v), axis=1))[0])
            raise GeometryError(f"{self.name}.vertices_m", f"vertex {bad} is NaN or infinite", "finite coordinates")
        if f.min() < 0 or f.max() >= len(v):
            raise GeometryError(f"{self.name}.faces", "refer to vertices that do not exist", "indices in [0, V)")
        v.setflags(write=False)
        f.setflags(write=False)
        object.__setattr__(self, "vertices_m", v)
        object.__setattr__(self, "faces", f)

    def __repr__(self) -> str:
        return (f"Target({self.name!r}, {len(self.vertices_m)} vertices, {len(self.faces)} faces, "
                f"{'closed' if self.closed else 'open'}, extent {self.extent_m:.4g} m)")

    # -- geometry -----------------------------------------------------------------------------
    @property
    def triangles_m(self) -> np.ndarray:
        """Vertex coordinates of every face, shape (F, 3, 3), m."""
        return self.vertices_m[self.faces]

    @property
    def face_areas_m2(self) -> np.ndarray:
        t = self.triangles_m
        return 0.5 * np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1)

    @property
    def face_normals(self) -> np.ndarray:
        """Unit outward normals, shape (F, 3)."""
        t = self.triangles_m
        n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
        return n / np.linalg.norm(n, axis=1, keepdims=True)

    @property
    def extent_m(self) -> float:
        """Largest distance of a vertex from the body origin, m."""
        return float(np.max(np.linalg.norm(self.vertices_m, axis=1)))

    @property
    def surface_area_m2(self) -> float:
        return float(self.face_areas_m2.sum())

    def to_trimesh(self):
        """The mesh as a :class:`trimesh.Trimesh` (no processing, same vertex order)."""
        import trimesh

        return trimesh.Trimesh(vertices=np.array(self.vertices_m), faces=np.array(self.faces), process=False)

    def validate(self) -> "Target":
        """Refuse degenerate faces, and open or inconsistently wound meshes if :attr:`closed`."""
        areas = self.face_areas_m2
        scale = max(self.extent_m, 1e-300)
        tiny = areas <= 1e-12 * scale**2
        if np.any(tiny):
            raise GeometryError(
                f"{self.name}", f"{int(tiny.sum())} degenerate (zero-area) faces, e.g. face {int(np.flatnonzero(tiny)[0])}",
                "repair the mesh (merge duplicate vertices, drop zero-area faces)")
        if self.closed:
            edges = np.sort(self.faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
            _, counts = np.unique(edges, axis=0, return_counts=True)
            if np.any(counts != 2):
                raise GeometryError(
                    f"{self.name}", f"mesh is not closed ({int(np.sum(counts == 1))} boundary edges, "
                    f"{int(np.sum(counts > 2))} non-manifold edges)",
                    "a watertight mesh, or closed=False (allow_open=True) for a surface lit on both sides")
            directed = self.faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
            _, dcounts = np.unique(directed, axis=0, return_counts=True)
            if np.any(dcounts > 1):
                raise GeometryError(f"{self.name}", "faces are not consistently wound",
                                    "fix the winding so that normals point outwards")
            # signed volume: negative means inward normals
            t = self.triangles_m
            vol = np.einsum("ij,ij->i", t[:, 0], np.cross(t[:, 1], t[:, 2])).sum() / 6.0
            if vol <= 0:
                raise GeometryError(f"{self.name}", "normals point inwards (negative volume)", "flip the faces' winding")
        return self

    @property
    def volume_m3(self) -> float:
        if not self.closed:
            return 0.0
        t = self.triangles_m
        return float(np.einsum("ij,ij->i", t[:, 0], np.cross(t[:, 1], t[:, 2])).sum() / 6.0)

    @property
    def centroid_m(self) -> np.ndarray:
        """Centroid of the solid (uniform density) or of the surface (open meshes), m."""
        t = self.triangles_m
        if self.closed:
            vols = np.einsum("ij,ij->i", t[:, 0], np.cross(t[:, 1], t[:, 2])) / 6.0
            return (vols[:, None] * t.sum(axis=1) / 4.0).sum(axis=0) / vols.sum()
        a = self.face_areas_m2
        return (a[:, None] * t.mean(axis=1)).sum(axis=0) / a.sum()

    def recentred(self) -> "Target":
        """The same target moved so that its (uniform-density) centroid is the body origin."""
        c = self.centroid_m
        return Target(self.vertices_m - c, self.faces, self.name, self.closed, _moved_meta(self.meta, -c, 1.0))

    def scaled(self, factor: float) -> "Target":
        if not (math.isfinite(factor) and factor > 0):
            raise InputError("scale", f"got {factor!r}", "a positive finite scale factor")
        return Target(self.vertices_m * factor, self.faces, self.name, self.closed,
                      _moved_meta(self.meta, np.zeros(3), float(factor)))


def _moved_meta(meta: dict, shift_m: np.ndarray, factor: float) -> dict:
    """``meta`` of a target scaled by ``factor`` then shifted by ``shift_m``: the exact outline follows
    (its points and radii), the cached edge table is dropped only if the faces change (they do not)."""
    out = dict(meta)
    o = out.get("outline")
    if isinstance(o, dict):
        o = dict(o)
        for k, v in o.items():
            if k.startswith("center"):
                o[k] = [float(x) for x in np.asarray(v, dtype=float) * factor + shift_m]
            elif k.startswith("radius"):
                o[k] = float(v) * factor
        out["outline"] = o
    return out


#: Range of a primitive's dimensions, m: beyond it the face areas (squares of the lengths) under- or
#: overflow, or the target is no debris (1000 km).
SIZE_RANGE_M = (1e-9, 1e6)
#: Most segments of a cylinder or frustum (4 faces each): 65,536 (a faceting error of 2e-10; 2 million
#: took minutes and 3 GB before the size budget judged them).  The exact outline needs none.
MAX_SEGMENTS = 2**16
#: Most subdivisions of an icosphere (20 x 4^n faces: 10 gives 21 million faces).
MAX_SUBDIVISIONS = 10


def _positive(name: str, value: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(name, f"got {value!r}", "a positive number in metres") from None
    if not math.isfinite(v) or v <= 0:
        raise InputError(name, f"got {value!r}", "a positive number in metres")
    lo, hi = SIZE_RANGE_M
    if not lo <= v <= hi:
        raise InputError(name, f"got {value!r} m", f"a size from {lo:g} m to {hi:g} m")
    return v


def _segments(segments) -> int:
    """An integer number of segments in [3, MAX_SEGMENTS]."""
    if isinstance(segments, bool) or not isinstance(segments, (int, float, np.integer, np.floating)) or \
            not math.isfinite(segments) or int(segments) != segments or segments < 3:
        raise InputError("segments", f"got {segments!r}", "an integer >= 3")
    if segments > MAX_SEGMENTS:
        raise InputError("segments", f"got {segments!r}", f"at most {MAX_SEGMENTS:,} segments (256 is plenty)")
    return int(segments)


#: Sides of the mesh of a cylinder or frustum built without ``segments`` (the mesh-based methods use it;
#: the contour method integrates the exact outline): 256, a faceting error of 1.2e-5 in the force
#: (7.8e-4 at 64), the same mesh as a scenario file's exact cylinder.
MESH_SEGMENTS = 256
#: Subdivisions of the mesh of a sphere built without ``subdivisions``.
MESH_SUBDIVISIONS = 4


def exact_outline_meta(kind: str, **geometry) -> dict:
    """The analytic outline of a primitive for ``Target.meta["outline"]`` (body-frame points in m).

    ``kind="frustum"`` (a cylinder too): ``center0_m``, ``center1_m`` (the rim centres), ``radius0_m``,
    ``radius1_m``; ``kind="sphere"``: ``center_m``, ``radius_m``.  The contour method integrates the
    true outline of such a target (:mod:`ionshepherd.beam.force.outline`).
    """
    out = {"kind": kind}
    for k, v in geometry.items():
        out[k] = [float(x) for x in v] if np.ndim(v) else float(v)
    return out


def cylinder(length_m: float, diameter_m: float, segments: int | None = None, name: str = "cylinder",
             mesh_segments: int = MESH_SEGMENTS) -> Target:
    """A closed right circular cylinder, axis along body ``x``, centred on the origin.

    The bases are ``segments``-gons inscribed in the circles (seed 001: "for a cylinder it is enough to
    give points of its bases"), each fanned from its centre.  Without ``segments`` the cylinder is
    exact: the contour method integrates its true outline (generator lines and rim arcs), and the
    mesh-based methods (surface, render, rays, compounds) use a ``mesh_segments``-gon mesh.
    """
    L = _positive("length_m", length_m)
    D = _positive("diameter_m", diameter_m)
    exact = segments is None
    n = _segments(mesh_segments if exact else segments)
    t = 2.0 * np.pi * np.arange(n) / n
    ring = np.stack([np.cos(t), np.sin(t)], axis=1) * D / 2
    v = np.vstack([
        np.c_[np.full(n, -L / 2), ring],
        np.c_[np.full(n, L / 2), ring],
        [[-L / 2, 0.0, 0.0], [L / 2, 0.0, 0.0]],
    ])
    i = np.arange(n)
    j = (i + 1) % n
    c0, c1 = 2 * n, 2 * n + 1
    side = np.vstack([np.c_[i, j, n + j], np.c_[i, n + j, n + i]])
    # outward normals: base at -L/2 faces -x, base at +L/2 faces +x
    base0 = np.c_[np.full(n, c0), j, i]
    base1 = np.c_[np.full(n, c1), n + i, n + j]
    faces = np.vstack([side, base0, base1])
    meta = {"shape": "cylinder", "length_m": L, "diameter_m": D, "segments": n}
    if exact:
        meta["outline"] = exact_outline_meta("frustum", center0_m=[-L / 2, 0.0, 0.0], center1_m=[L / 2, 0.0, 0.0],
                                             radius0_m=D / 2, radius1_m=D / 2)
    return _orient_outward(Target(v, faces, name, True, meta))


def box(size_m, name: str = "box") -> Target:
    """A closed rectangular box with edge lengths ``size_m = [a, b, c]`` along body x, y, z, centred on the origin."""
    s = np.asarray(size_m, dtype=float)
    if s.shape != (3,):
        raise InputError("size_m", f"has shape {s.shape}", "three edge lengths [a, b, c] in metres")
    for k, val in zip("abc", s):
        _positive(f"size_m[{k}]", val)
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float) * s / 2
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    faces = np.array([f for a, b, c, d in quads for f in ((a, b, c), (a, c, d))])
    return _orient_outward(Target(corners, faces, name, True, {"shape": "box", "size_m": s.tolist()}))


def sphere(diameter_m: float, subdivisions: int | None = None, name: str = "sphere") -> Target:
    """A closed icosphere of the given diameter (vertices on the sphere) centred on the origin.

    Without ``subdivisions`` the sphere is exact: the contour method integrates its true outline (the
    projected tangency circle), the mesh-based methods use a :data:`MESH_SUBDIVISIONS` icosphere.
    """
    D = _positive("diameter_m", diameter_m)
    exact = subdivisions is None
    if exact:
        subdivisions = MESH_SUBDIVISIONS
    if isinstance(subdivisions, bool) or int(subdivisions) != subdivisions or not 0 <= subdivisions <= MAX_SUBDIVISIONS:
        raise InputError("subdivisions", f"got {subdivisions!r}", f"an integer from 0 to {MAX_SUBDIVISIONS}")
    import trimesh

    m = trimesh.creation.icosphere(subdivisions=int(subdivisions), radius=D / 2)
    meta = {"shape": "sphere", "diameter_m": D}
    if exact:
        meta["outline"] = exact_outline_meta("sphere", center_m=[0.0, 0.0, 0.0], radius_m=D / 2)
    return _orient_outward(Target(m.vertices, m.faces, name, True, meta))


def plate(size_m, name: str = "plate") -> Target:
    """A flat rectangular plate ``size_m = [a, b]`` in the body x-y plane (normal +z), lit on both sides."""
    s = np.asarray(size_m, dtype=float)
    if s.shape != (2,):
        raise InputError("size_m", f"has shape {s.shape}", "two edge lengths [a, b] in metres for a plate")
    for k, val in zip("ab", s):
        _positive(f"size_m[{k}]", val)
    a, b = s / 2
    v = np.array([[-a, -b, 0.0], [a, -b, 0.0], [a, b, 0.0], [-a, b, 0.0]])
    return Target(v, np.array([[0, 1, 2], [0, 2, 3]]), name, False, {"shape": "plate", "size_m": s.tolist()})


def from_arrays(vertices_m, faces, name: str = "mesh", closed: bool = True) -> Target:
    """A validated target from vertex and face arrays."""
    return Target(vertices_m, faces, name, closed).validate()


def _orient_outward(t: Target) -> Target:
    """Flip faces whose normal points towards the origin (valid for the star-shaped primitives here)."""
    tri = t.triangles_m
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    inward = np.einsum("ij,ij->i", n, tri.mean(axis=1)) < 0
    faces = np.array(t.faces)
    faces[inward] = faces[inward][:, ::-1]
    return Target(t.vertices_m, faces, t.name, t.closed, t.meta).validate()
