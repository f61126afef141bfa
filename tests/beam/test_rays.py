"""The one ray engine (ionshepherd.beam.rays): Embree and trimesh's pure engine agree; the flag is explicit."""

from __future__ import annotations

import sys
import warnings

import numpy as np
import pytest

from ionshepherd.beam import rays, targets
from ionshepherd.beam.camera import Camera, render
from ionshepherd.beam.projection import Pose
from ionshepherd.errors import InputError

embree = pytest.importorskip("embreex")


def _box():
    return targets.box([1.0, 2.0, 0.5])


def _rays(n, seed):
    """Rays from points on a sphere of radius 3 towards random points inside the box's bounds (or a bit off)."""
    rng = np.random.default_rng(seed)
    o = rng.normal(size=(n, 3))
    o = 3.0 * o / np.linalg.norm(o, axis=1, keepdims=True)
    aim = rng.uniform(-0.7, 0.7, size=(n, 3)) * np.array([1.0, 1.5, 0.6])
    return o, aim


def test_pure_engine_gives_the_same_first_hits_as_embree():
    t = _box()
    o, aim = _rays(400, 1)
    fast = rays.RayEngine(t.vertices_m, t.faces, accelerated=True)
    pure = rays.RayEngine(t.vertices_m, t.faces, accelerated=False)
    assert (fast.engine, pure.engine) == ("embree", "triangle")
    a, b = fast.first_hit(o, aim - o), pure.first_hit(o, aim - o)
    assert np.any(a >= 0) and np.any(a == -1)  # both hits and misses
    np.testing.assert_array_equal(a, b)


def test_pure_engine_gives_the_same_occlusions_as_embree():
    t = _box()
    o, aim = _rays(400, 2)
    # segments that end before, inside, or past the box: every case of "crosses before the end"
    ends = o + (aim - o) * np.random.default_rng(3).uniform(0.2, 1.6, size=(len(o), 1))
    fast = rays.RayEngine(t.vertices_m, t.faces, accelerated=True)
    pure = rays.RayEngine(t.vertices_m, t.faces, accelerated=False)
    a, b = fast.occluded(o, ends, 1e-6), pure.occluded(o, ends, 1e-6)
    assert a.any() and not a.all()
    np.testing.assert_array_equal(a, b)
    # a segment shorter than the margin is never occluded
    assert not fast.occluded(o[:3], o[:3] + 1e-9, 1e-6).any()


def test_renders_agree_between_the_engines():
    t, pose = targets.cylinder(2.6, 2.2, 32), Pose([0.1, 0.0, 7.0], np.eye(3))
    cam = Camera.framing(t, pose, pixels=(48, 48))
    a = render(t, pose, cam, engine="embree", supersample=2)
    b = render(t, pose, cam, engine="triangle", supersample=2)
    assert (a.engine, b.engine) == ("embree", "triangle")
    assert np.mean(np.abs(a.grey - b.grey) > 1e-12) < 0.01  # grazing rays aside, the same pixels


def test_without_embreex(monkeypatch):
    """No embreex: None warns once (AccelerationWarning, naming the fix) and takes the pure engine,
    True is an InputError with the fix, False is silent."""
    monkeypatch.setitem(sys.modules, "embreex", None)  # "import embreex" now raises ImportError
    t = _box()
    with pytest.warns(rays.AccelerationWarning, match=r"pip install 'ionshepherd\[mesh\]'") as rec:
        eng = rays.RayEngine(t.vertices_m, t.faces)
    assert len(rec) == 1 and eng.engine == "triangle"
    assert issubclass(rays.AccelerationWarning, UserWarning) and not issubclass(rays.AccelerationWarning, RuntimeWarning)
    with pytest.raises(InputError, match=r"ray_engine.*ionshepherd\[mesh\]"):
        rays.RayEngine(t.vertices_m, t.faces, accelerated=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert rays.RayEngine(t.vertices_m, t.faces, accelerated=False).engine == "triangle"
    pose = Pose([0.0, 0.0, 6.0], np.eye(3))
    cam = Camera.framing(t, pose, pixels=(16, 16))
    with pytest.raises(InputError, match="render.engine"):
        render(t, pose, cam, engine="embree")
    with pytest.warns(rays.AccelerationWarning):
        assert render(t, pose, cam, supersample=1).engine == "triangle"


def test_flag_and_engine_names_are_checked():
    t = _box()
    with pytest.raises(InputError, match="accelerated"):
        rays.RayEngine(t.vertices_m, t.faces, accelerated="yes")
    pose = Pose([0.0, 0.0, 6.0], np.eye(3))
    with pytest.raises(InputError, match="render.engine"):
        render(t, pose, Camera.framing(t, pose, pixels=(16, 16)), engine="optix")


def test_engine_is_cached_per_target():
    t = _box()
    assert rays.engine_for(t) is rays.engine_for(t)
    assert rays.engine_for(t, accelerated=False) is not rays.engine_for(t)
    assert "faces" in repr(rays.engine_for(t))


def test_surface_method_falls_back_to_the_same_force(monkeypatch):
    """The sampled shadowing of a plate half behind another: the same force with either engine."""
    from ionshepherd.beam.force import beam_force
    from ionshepherd.beam.plume import Plume

    def scene():
        front = targets.plate([1.0, 1.0])
        back = targets.plate([1.5, 1.5])
        v = np.vstack([front.vertices_m + [0.3, 0.2, -0.5], back.vertices_m + [0.0, 0.0, 0.5]])
        f = np.vstack([front.faces, back.faces + len(front.vertices_m)])
        return targets.Target(v, f, "plates", closed=False)

    pose, plume = Pose([0.0, 0.0, 7.0], np.eye(3)), Plume.seed001_example()
    fast = beam_force(scene(), pose, plume, method="surface", shadowing="sampled", max_level=5)
    monkeypatch.setitem(sys.modules, "embreex", None)
    with pytest.warns(rays.AccelerationWarning):
        pure = beam_force(scene(), pose, plume, method="surface", shadowing="sampled", max_level=5)
    assert fast.diagnostics["ray_engine"] == "embree" and pure.diagnostics["ray_engine"] == "triangle"
    assert 0 < fast.diagnostics["undecided_subtriangles"] or fast.diagnostics["mixed_facets"] > 0
    np.testing.assert_allclose(pure.force_N, fast.force_N, rtol=1e-12, atol=0)
