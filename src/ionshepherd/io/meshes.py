"""Target meshes from files: :func:`load_mesh` reads STL, OBJ and PLY (through trimesh).

The mesh is *not* re-centred unless asked, because a mesh file's origin is usually the user's chosen
centre of mass; :class:`ionshepherd.beam.targets.Target` holds the arrays.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..beam.targets import Target
from ..errors import GeometryError, InputError
from .atomic import regular_file

__all__ = ["load_mesh", "MESH_FORMATS"]

#: File suffixes :func:`load_mesh` reads.
MESH_FORMATS = ("stl", "obj", "ply")


def load_mesh(path: str | os.PathLike, scale: float = 1.0, recenter: bool = False, allow_open: bool = False) -> Target:
    """Read a triangle mesh from an STL, OBJ or PLY file (through trimesh).

    Parameters
    ----------
    path : path-like
        Mesh file.  Units are taken as metres times ``scale``.
    scale : float
        Factor applied to the coordinates (0.001 for a file in millimetres).
    recenter : bool
        Move the mesh so that its uniform-density centroid is the origin.  By default the file's
        origin is kept as the centre of mass.
    allow_open : bool
        Accept an open surface (lit on both sides) instead of refusing it.

    Raises
    ------
    GeometryError
        Unreadable file, no triangles, NaN coordinates, degenerate faces, an open mesh.
    """
    import trimesh

    p = Path(path)
    if not p.exists():
        raise GeometryError("target.file", f"{str(p)!r} not found", "the path of an STL, OBJ or PLY file")
    if p.is_dir():
        raise GeometryError("target.file", f"{str(p)!r} is a folder", "the path of an STL, OBJ or PLY file")
    try:  # a FIFO or a device would block or never end: refused from stat alone
        regular_file(p, "target.file", "the path of an STL, OBJ or PLY file")
    except InputError as exc:
        raise GeometryError(exc.field, exc.problem, exc.fix) from None
    kind = p.suffix.lower().lstrip(".")
    if kind not in MESH_FORMATS:
        raise GeometryError("target.file", f"{str(p)!r} is not an STL, OBJ or PLY file (suffix {p.suffix!r})",
                            "a mesh file named .stl, .obj or .ply")
    try:
        # unprocessed first: trimesh's processing silently drops NaN vertices, which must be an error
        raw = trimesh.load(str(p), force="mesh", process=False)
    except ImportError:  # trimesh guesses a text encoding (charset_normalizer) for bytes it cannot parse
        raise GeometryError("target.file", f"{str(p)!r} is not a readable {kind.upper()} file (neither a binary "
                            f"{kind.upper()} nor text trimesh can parse)", "a valid STL, OBJ or PLY file") from None
    except Exception as exc:  # trimesh raises many types for corrupt files
        raise GeometryError("target.file", f"{str(p)!r} is not a readable {kind.upper()} file "
                            f"({type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else 'no detail'})",
                            "a valid STL, OBJ or PLY file") from None
    if not isinstance(raw, trimesh.Trimesh) or len(raw.faces) == 0:
        raise GeometryError("target.file", f"{str(p)!r} is not a readable {kind.upper()} file: it holds no triangles",
                            "a triangle mesh in an STL, OBJ or PLY file")
    v = np.asarray(raw.vertices, dtype=float)
    if not np.all(np.isfinite(v)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(v), axis=1))[0])
        raise GeometryError("target.file", f"{str(p)!r}: vertex {bad} has NaN or infinite coordinates",
                            "a mesh with finite coordinates")
    mesh = trimesh.Trimesh(vertices=v, faces=np.asarray(raw.faces), process=True)  # merge duplicate vertices
    closed = bool(mesh.is_watertight)
    if not closed and not allow_open:
        raise GeometryError("target.file", f"{str(p)!r} is not a closed (watertight) mesh",
                            "repair it, or set allow_open = true to treat it as a surface lit on both sides")
    tgt = Target(np.asarray(mesh.vertices), np.asarray(mesh.faces), p.stem, closed, {"shape": "mesh", "file": str(p)})
    if scale != 1.0:
        tgt = tgt.scaled(scale)
    if closed and tgt.volume_m3 < 0:  # consistently wound inwards: turn it outwards
        tgt = Target(tgt.vertices_m, tgt.faces[:, ::-1], tgt.name, True, tgt.meta)
    tgt.validate()
    if recenter:
        tgt = tgt.recentred()
    return tgt
