"""Mesh files: :func:`ionshepherd.io.meshes.load_mesh` (STL, OBJ, PLY through trimesh)."""

import numpy as np
import pytest
import trimesh

from ionshepherd.errors import GeometryError
from ionshepherd.io.meshes import load_mesh


def test_load_mesh_round_trip_keeps_origin(tmp_path):
    m = trimesh.creation.box(extents=[1, 2, 3])
    m.apply_translation([0.5, 0, 0])  # the file's origin is not the centroid: it must be kept
    path = tmp_path / "box.stl"
    m.export(path)
    t = load_mesh(path)
    assert t.closed and t.volume_m3 == pytest.approx(6.0, rel=1e-9)
    np.testing.assert_allclose(t.centroid_m, [0.5, 0, 0], atol=1e-9)
    t2 = load_mesh(path, recenter=True, scale=2.0)
    np.testing.assert_allclose(t2.centroid_m, 0, atol=1e-9)
    assert t2.volume_m3 == pytest.approx(48.0, rel=1e-9)


def test_open_mesh_is_refused_unless_allowed(tmp_path):
    m = trimesh.creation.box(extents=[1, 1, 1])
    m.update_faces(np.arange(len(m.faces)) != 0)
    path = tmp_path / "open.ply"
    m.export(path)
    with pytest.raises(GeometryError, match="not a closed"):
        load_mesh(path)
    t = load_mesh(path, allow_open=True)
    assert not t.closed


def test_unreadable_and_missing_mesh(tmp_path):
    bad = tmp_path / "junk.stl"
    bad.write_bytes(b"\x00\x01 not a mesh")
    with pytest.raises(GeometryError, match="target.file"):
        load_mesh(bad)
    with pytest.raises(GeometryError, match="not found"):
        load_mesh(tmp_path / "none.obj")


def test_nan_vertex_in_a_mesh_file_is_reported_not_dropped(tmp_path):
    # trimesh's processing drops non-finite vertices silently; the loader must refuse them
    obj = tmp_path / "nan.obj"
    m = trimesh.creation.box(extents=[1, 1, 1])
    lines = [f"v {x} {y} {z}" for x, y, z in m.vertices]
    lines[3] = "v nan 0.5 0.5"
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in m.faces]
    obj.write_text("\n".join(lines) + "\n")
    for allow_open in (False, True):
        with pytest.raises(GeometryError, match="vertex 3 has NaN"):
            load_mesh(obj, allow_open=allow_open)


def test_inward_wound_mesh_is_turned_outwards(tmp_path):
    m = trimesh.creation.box(extents=[1, 2, 3])
    m.invert()
    m.export(tmp_path / "inv.stl")
    t = load_mesh(tmp_path / "inv.stl")
    assert t.volume_m3 == pytest.approx(6.0, rel=1e-9)


def test_folder_instead_of_mesh_file(tmp_path):
    with pytest.raises(GeometryError, match="is a folder"):
        load_mesh(tmp_path)


def test_a_fifo_is_refused_without_blocking(tmp_path):
    import os

    from ionshepherd.errors import GeometryError
    from ionshepherd.io.meshes import load_mesh

    fifo = tmp_path / "mesh.stl"
    os.mkfifo(fifo)  # opening it for reading would block until a writer comes
    with pytest.raises(GeometryError, match="FIFO|not a regular file"):
        load_mesh(fifo)
