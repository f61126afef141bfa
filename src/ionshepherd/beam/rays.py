"""One ray engine for the beam package: occlusion and first-hit queries against a triangle mesh.

    RayEngine(vertices_m, faces, accelerated=None)

Both the surface method's shadowing (:mod:`ionshepherd.beam.force.surface`) and the camera's
renderer (:mod:`ionshepherd.beam.camera.render`) cast rays through it.  Two engines do the work,
both through trimesh:

* ``"embree"``: Intel's Embree (the ``embreex`` package, ``pip install 'ionshepherd[mesh]'``),
  100-1000x faster; trimesh scales the mesh into a unit box for it (``scale_to_box``) and Embree
  works in single precision.
* ``"triangle"``: trimesh's pure-numpy intersector, always available.

``accelerated``: ``None`` takes Embree when ``embreex`` imports and otherwise the pure engine, with
one :class:`AccelerationWarning`; ``True`` insists on Embree (an :class:`InputError` naming the fix
without it); ``False`` takes the pure engine.

:func:`engine_for` keeps one engine per :class:`~ionshepherd.beam.targets.Target` (in its body frame),
so that the scene is built once per target and reused for every pose.
"""

from __future__ import annotations

import warnings
import weakref

import numpy as np

from ..errors import InputError

__all__ = ["RayEngine", "AccelerationWarning", "engine_for", "ENGINES", "FIX"]

#: Engine names, as :attr:`RayEngine.engine` reports them.
ENGINES = ("embree", "triangle")
#: How to get the accelerated engine.
FIX = "pip install 'ionshepherd[mesh]'"

_CHUNK = 1 << 20  # rays per first-hit call (bounds the intersectors' memory)


class AccelerationWarning(UserWarning):
    """Embree (embreex) is not installed: rays are cast by trimesh's pure-numpy engine, much slower."""


def _embree_module():
    """trimesh's Embree intersector module; ImportError when embreex is missing or unusable."""
    import embreex  # noqa: F401 - the accelerated engine's presence test
    from trimesh.ray import ray_pyembree

    if not getattr(ray_pyembree, "rtcore_scene", None):
        raise ImportError("embreex")
    return ray_pyembree


class RayEngine:
    """Ray queries against a fixed triangle mesh.

    Parameters
    ----------
    vertices_m : array (V, 3)
        Vertex coordinates, m (any frame: the rays are given in the same one).
    faces : array of int (F, 3)
    accelerated : bool, optional
        ``None`` (default): Embree when it imports, else the pure engine with one
        :class:`AccelerationWarning`; ``True``: Embree or an :class:`InputError`; ``False``: the pure engine.

    Attributes
    ----------
    engine : str
        ``"embree"`` or ``"triangle"``.
    mesh : trimesh.Trimesh
        The mesh (unprocessed: same vertex and face order).
    """

    def __init__(self, vertices_m, faces, *, accelerated: bool | None = None):
        import trimesh

        if accelerated not in (None, True, False):
            raise InputError("accelerated", f"got {accelerated!r}", "None (automatic), True (Embree) or False (pure engine)")
        self.mesh = trimesh.Trimesh(vertices=np.array(vertices_m, dtype=float), faces=np.array(faces), process=False)
        module = None
        if accelerated is not False:
            try:
                module = _embree_module()
            except Exception:  # noqa: BLE001 - ImportError, or embreex present but unusable
                if accelerated:
                    raise InputError("ray_engine", "the accelerated engine (Embree, package embreex) is not installed",
                                     f"{FIX}, or the pure engine ('triangle' / accelerated=False)") from None
                warnings.warn("embreex is not installed: rays are cast by trimesh's pure-numpy engine, which is "
                              f"100-1000x slower ({FIX})", AccelerationWarning, stacklevel=2)
        if module is not None:
            self._inter = module.RayMeshIntersector(self.mesh, scale_to_box=True)
            self._scene = self._inter._scene  # trimesh's scaled Embree scene (built once here)
            self.engine = "embree"
        else:
            from trimesh.ray import ray_triangle

            self._inter = ray_triangle.RayMeshIntersector(self.mesh)
            self._scene = None
            self.engine = "triangle"

    def __repr__(self) -> str:
        return f"RayEngine({self.engine}, {len(self.mesh.faces)} faces)"

    def occluded(self, origins: np.ndarray, ends: np.ndarray, margin: float) -> np.ndarray:
        """For each segment ``origin -> end`` (K, 3 each, m): does it cross the mesh before ``end - margin``?

        Segments no longer than ``margin`` are never occluded.
        """
        origins = np.asarray(origins, dtype=float)
        d = np.asarray(ends, dtype=float) - origins
        L = np.linalg.norm(d, axis=1)
        ok = L > margin
        out = np.zeros(len(origins), dtype=bool)
        if not np.any(ok):
            return out
        o, dd, LL = origins[ok], d[ok] / L[ok, None], L[ok] - margin
        if self._scene is not None:
            res = self._scene.run(o, dd, dists=(LL * self._scene.scale).astype(np.float32), query="OCCLUDED")
            out[ok] = np.asarray(res) != -1
            return out
        locs, ray_idx, _ = self._inter.intersects_location(o, dd, multiple_hits=True)
        hit = np.zeros(len(o), dtype=bool)
        if len(ray_idx):
            t = np.einsum("ij,ij->i", locs - o[ray_idx], dd[ray_idx])
            close = t < LL[ray_idx]
            hit[np.unique(ray_idx[close])] = True
        out[ok] = hit
        return out

    def first_hit(self, origins, directions) -> np.ndarray:
        """Index of the first face each ray meets, or -1 (K,); ``origins`` and ``directions`` (K, 3)."""
        d = np.asarray(directions, dtype=float)
        o = np.broadcast_to(np.asarray(origins, dtype=float), d.shape)
        out = np.full(len(d), -1, dtype=np.int64)
        for k in range(0, len(d), _CHUNK):
            out[k:k + _CHUNK] = self._inter.intersects_first(np.ascontiguousarray(o[k:k + _CHUNK]), d[k:k + _CHUNK])
        return out


_CACHE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def engine_for(target, *, accelerated: bool | None = None) -> RayEngine:
    """The engine of ``target``'s mesh in its body frame, built on first use and kept with the target."""
    per = _CACHE.get(target)
    if per is None:
        per = {}
        _CACHE[target] = per
    eng = per.get(accelerated)
    if eng is None:
        eng = RayEngine(target.vertices_m, target.faces, accelerated=accelerated)
        per[accelerated] = eng
    return eng
