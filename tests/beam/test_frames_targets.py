"""Frames (seed 001's Krylov angles) and target bodies."""

import math

import numpy as np
import pytest

from ionshepherd.beam import targets
from ionshepherd.errors import GeometryError, InputError
from ionshepherd.frames import check_rotation_matrix, krylov_matrices, krylov_matrix, t_phi, t_psi, t_theta


def test_krylov_conventions_are_the_two_products_of_the_printed_matrices():
    phi, th, psi = 0.3, -0.7, 1.1
    np.testing.assert_allclose(krylov_matrix(phi, th, psi, "seed-example"), t_theta(th) @ t_phi(phi) @ t_psi(psi))
    np.testing.assert_allclose(krylov_matrix(phi, th, psi, "printed"), t_psi(psi) @ t_phi(phi) @ t_theta(th))


def test_krylov_matrices_vectorised_equal_scalar():
    rng = np.random.default_rng(1)
    ang = rng.uniform(-np.pi, np.pi, (20, 3))
    for conv in ("seed-example", "printed"):
        many = krylov_matrices(ang, conv)
        for a, m in zip(ang, many):
            np.testing.assert_allclose(m, krylov_matrix(*a, conv), atol=1e-15)


def test_krylov_matrix_is_a_rotation():
    r = krylov_matrix(0.2, 0.4, 0.8)
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-15)
    assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-15)


@pytest.mark.parametrize("bad", [np.diag([1, 1, -1.0]), 2 * np.eye(3), np.ones((3, 3)), np.eye(2), [[np.nan] * 3] * 3])
def test_bad_rotation_matrices_are_refused(bad):
    with pytest.raises(InputError, match="rotation_matrix"):
        check_rotation_matrix(bad)


def test_unknown_convention():
    with pytest.raises(InputError, match="rotation_convention"):
        krylov_matrix(0, 0, 0, "zyx")


def test_cylinder_geometry():
    c = targets.cylinder(2.6, 2.2, segments=64)
    # the volume of the prism on the inscribed 64-gon: (n/2) r^2 sin(2 pi/n) L, exact to rounding
    n, r, L = 64, 1.1, 2.6
    assert c.volume_m3 == pytest.approx(n / 2 * r * r * math.sin(2 * math.pi / n) * L, rel=1e-12)
    np.testing.assert_allclose(c.centroid_m, 0, atol=1e-12)
    assert c.closed
    # axis along body x
    assert np.ptp(c.vertices_m[:, 0]) == pytest.approx(2.6)
    assert np.ptp(c.vertices_m[:, 1]) == pytest.approx(2.2)


def test_box_sphere_plate():
    b = targets.box([1.0, 2.0, 3.0])
    assert b.volume_m3 == pytest.approx(6.0, rel=1e-12)
    s = targets.sphere(2.0, subdivisions=4)
    # an inscribed icosphere (subdivision 4) holds 99.5 % of the ball's volume
    assert s.volume_m3 == pytest.approx(4 / 3 * math.pi, rel=6e-3)
    p = targets.plate([1.0, 2.0])
    assert not p.closed and p.surface_area_m2 == pytest.approx(2.0)


@pytest.mark.parametrize("fn,args,field", [
    (targets.cylinder, (-1.0, 2.0), "length_m"),
    (targets.cylinder, (1.0, float("nan")), "diameter_m"),
    (targets.box, ([1.0, 0.0, 1.0],), "size_m"),
    (targets.box, ([1.0, 1.0],), "size_m"),
    (targets.plate, ([1.0, -2.0],), "size_m"),
])
def test_bad_primitive_dimensions(fn, args, field):
    with pytest.raises(InputError, match=field):
        fn(*args)


def test_nan_and_degenerate_meshes():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, np.nan]], float)
    with pytest.raises(GeometryError, match="NaN"):
        targets.Target(v, [[0, 1, 2], [0, 1, 3]])
    v = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0]], float)
    with pytest.raises(GeometryError, match="degenerate"):
        targets.from_arrays(v, [[0, 1, 2]], closed=False)


