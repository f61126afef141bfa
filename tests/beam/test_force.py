"""Force methods on the central projection (seed 001, eqs. 8-14) and their exact form."""

import math

import numpy as np
import pytest
import shapely
from scipy.integrate import dblquad

from ionshepherd.beam import targets
from ionshepherd.beam.force import beam_force, beam_force_batch, force_from_contour
from ionshepherd.beam.plume import Plume
from ionshepherd.beam.projection import Pose, target_contour
from ionshepherd.errors import GeometryError, InputError
from ionshepherd.frames import krylov_matrix

PLUME = Plume.seed001_example()
SEED_POSE = Pose.from_krylov([0.0, 0.0, 7.0], [0.0, 45.0, 45.0])


def rot_z(g):
    c, s = math.cos(g), math.sin(g)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def quad_force(poly, plume, f, truncate=False):
    """Reference: the plane integral of eq. 12 by adaptive quadrature over a convex polygon (rtol 1e-11)."""
    N, a = plume.plane_constants(f)
    k = plume.ion_mass_kg * plume.velocity_m_s**2 * N
    rc = f * plume.tan_divergence
    xmin, ymin, xmax, ymax = poly.bounds

    def ylim(x):
        seg = poly.intersection(shapely.LineString([(x, ymin - 1), (x, ymax + 1)]))
        lo, hi = seg.bounds[1], seg.bounds[3]
        if truncate:
            if abs(x) >= rc:
                return 0.0, 0.0
            h = math.sqrt(rc * rc - x * x)
            lo, hi = max(lo, -h), min(hi, h)
            hi = max(hi, lo)
        return lo, hi

    # split the x range where the y-limits have kinks (vertices, the circle, their crossings)
    cuts = {xmin, xmax, *np.asarray(poly.exterior.coords)[:, 0]}
    if truncate:
        circle = shapely.Point(0, 0).buffer(rc, quad_segs=4096).exterior
        cuts |= {-rc, rc, *shapely.get_coordinates(circle.intersection(poly.exterior))[:, 0]}
    cuts = sorted(c for c in cuts if xmin <= c <= xmax)
    out = []
    for comp in ("x", "y", "z"):
        def g(y, x, comp=comp):
            w = math.exp(-a * (x * x + y * y))
            return w * (x / f if comp == "x" else y / f if comp == "y" else 1.0)
        val = sum(dblquad(g, x0, x1, lambda x: ylim(x)[0], lambda x: ylim(x)[1], epsabs=0, epsrel=1e-12)[0]
                  for x0, x1 in zip(cuts[:-1], cuts[1:]) if x1 > x0)
        out.append(k * val)
    return np.array(out)


def test_seed_example_within_five_percent_of_published():
    # seed 001, numerical example: F = [-0.487e-4, 0.689e-4, 0.07] N.  The published figure comes from a
    # coarse grid; with C = 6 the exact value is within 4 % per component (docs/validation.md), so 5 %.
    r = beam_force(targets.cylinder(2.6, 2.2, 1024), SEED_POSE, PLUME, method="contour", contour="convex")
    np.testing.assert_allclose(r.force_N, [-0.487e-4, 0.689e-4, 0.07], rtol=0.05)


def test_printed_rotation_convention_cannot_give_the_example():
    # our reading: with T_psi T_phi T_theta the cylinder's lateral force has |F_x| = |F_y|
    pose = Pose.from_krylov([0, 0, 7.0], [0, 45, 45], convention="printed")
    F = beam_force(targets.cylinder(2.6, 2.2, 256), pose, PLUME).force_N
    assert abs(abs(F[0]) - abs(F[1])) < 1e-9 * abs(F[2])


@pytest.mark.parametrize("truncate", [False, True])
def test_contour_is_exact_against_quadrature(truncate):
    # a polygon that crosses the divergence cone's trace, so truncation matters; quadrature to 1e-11,
    # rounding of the closed forms ~1e-13: agreement to 1e-9 relative to |F|
    f = 0.2
    poly = shapely.Polygon([(-0.02, -0.06), (0.07, -0.01), (0.03, 0.05), (-0.05, 0.03)])
    r = force_from_contour(poly, PLUME, [0, 0, 7.0], projection_distance_m=f, truncate_at_divergence=truncate)
    ref = quad_force(poly, PLUME, f, truncate)
    np.testing.assert_allclose(r.force_N, ref, rtol=0, atol=1e-9 * np.linalg.norm(ref))
    if truncate:
        untrunc = force_from_contour(poly, PLUME, [0, 0, 7.0], projection_distance_m=f).force_N
        assert r.force_N[2] < untrunc[2] * 0.999  # the cut is really active here


def test_polygon_with_hole_subtracts():
    outer = shapely.Point(0.01, 0).buffer(0.05, quad_segs=64)
    hole = shapely.Point(0.0, 0.01).buffer(0.02, quad_segs=64)
    ring = outer.difference(hole)
    F_ring = force_from_contour(ring, PLUME, [0, 0, 7.0], projection_distance_m=0.2).force_N
    F_o = force_from_contour(outer, PLUME, [0, 0, 7.0], projection_distance_m=0.2).force_N
    F_h = force_from_contour(hole, PLUME, [0, 0, 7.0], projection_distance_m=0.2).force_N
    np.testing.assert_allclose(F_ring, F_o - F_h, rtol=1e-12, atol=1e-18)


def test_force_does_not_depend_on_the_projection_distance():
    # the conical model is scale-free: eq. 13's N ~ 1/f^2 cancels the contour's area ~ f^2
    t = targets.cylinder(2.6, 2.2, 128)
    a = beam_force(t, SEED_POSE, PLUME, projection_distance_m=0.2).force_N
    b = beam_force(t, SEED_POSE, PLUME, projection_distance_m=3.0).force_N
    np.testing.assert_allclose(a, b, rtol=1e-12)


def test_whole_beam_gives_whole_momentum_flux():
    # a plate far larger than the beam catches everything: F_z = 2 pi m n0 u0^2 R0^2 / C, no lateral force
    big = targets.plate([2000.0, 2000.0])
    pose = Pose([0, 0, 5.0], np.eye(3))
    r = beam_force(big, pose, PLUME)
    assert r.force_N[2] == pytest.approx(PLUME.momentum_flux_N, rel=1e-12)
    assert r.intercepted_fraction == pytest.approx(1.0, rel=1e-12)
    assert np.all(np.abs(r.force_N[:2]) < 1e-12 * r.force_N[2])
    # cut at the divergence cone, the plate gets the cone's share 1 - exp(-C/2)
    rt = beam_force(big, pose, PLUME, truncate_at_divergence=True)
    assert rt.force_N[2] == pytest.approx(PLUME.flux_fraction * PLUME.momentum_flux_N, rel=1e-12)


def test_sphere_on_axis_analytic():
    # a sphere of radius Rs at distance D on the axis projects to a disc of radius f tan(asin(Rs/D)):
    # F_z = m u0^2 N pi (1 - exp(-a Rp^2)) / a.  A 16384-gon disc has area error 2.5e-8 -> rtol 1e-7.
    Rs, D, f = 1.0, 6.0, 0.2
    Rp = f * math.tan(math.asin(Rs / D))
    N, a = PLUME.plane_constants(f)
    exact = PLUME.ion_mass_kg * PLUME.velocity_m_s**2 * N * math.pi * -math.expm1(-a * Rp * Rp) / a
    disc = shapely.Point(0, 0).buffer(Rp, quad_segs=4096)
    r = force_from_contour(disc, PLUME, [0, 0, D], projection_distance_m=f)
    assert r.force_N[2] == pytest.approx(exact, rel=1e-7)
    # the meshed sphere's silhouette (inscribed icosphere, subdivision 5) lies within 0.2 % of the disc
    s = targets.sphere(2 * Rs, subdivisions=5)
    for kind in ("convex", "silhouette"):
        rs = beam_force(s, Pose([0, 0, D], np.eye(3)), PLUME, contour=kind)
        assert rs.force_N[2] == pytest.approx(exact, rel=2e-3)
        assert np.all(np.abs(rs.force_N[:2]) < 1e-6 * exact)


def test_rotation_about_the_beam_axis_rotates_the_force():
    t = targets.cylinder(2.6, 2.2, 128)
    base = Pose([0.4, -0.3, 7.0], krylov_matrix(0.1, 0.7, 0.4))
    F0 = beam_force(t, base, PLUME).force_N
    for g in (0.3, 1.9, -2.5):
        Rg = rot_z(g)
        r = beam_force(t, Pose(Rg @ base.position_m, Rg @ base.rotation), PLUME)
        np.testing.assert_allclose(r.force_N, Rg @ F0, rtol=0, atol=1e-12 * np.linalg.norm(F0))


def test_target_outside_the_beam_feels_almost_nothing():
    # 40 m off axis at 7 m the beam's density is exp(-C/2 (40/7/tan15)^2) ~ 1e-590 of the axis value
    t = targets.cylinder(2.6, 2.2, 64)
    r = beam_force(t, Pose([40.0, 0, 7.0], np.eye(3)), PLUME)
    assert np.all(np.abs(r.force_N) < 1e-15 * PLUME.momentum_flux_N)


def test_grid_converges_to_the_truncated_exact_force():
    # the grid stops at the divergence cone, so its limit is the contour method with truncation.
    # Elements straddling the contour are dropped whole: error ~ 1/I; we check the error falls
    # by at least 3x from I = 25 to I = 200 and is below 1 % on F_z at I = 200.
    t = targets.cylinder(2.6, 2.2, 256)
    exact = beam_force(t, SEED_POSE, PLUME, truncate_at_divergence=True).force_N
    errs = []
    for I in (25, 200):
        g = beam_force(t, SEED_POSE, PLUME, method="grid", rings=I, sectors=4 * I, projection_distance_m=0.2).force_N
        errs.append(abs(g[2] - exact[2]) / exact[2])
    assert errs[1] < errs[0] / 3
    assert errs[1] < 1e-2
    # the "center" rule with true centroids converges faster: 0.1 % at I = 200
    g = beam_force(t, SEED_POSE, PLUME, method="grid", rings=200, sectors=800, node_rule="center",
                   center_rule="centroid").force_N
    assert abs(g[2] - exact[2]) / exact[2] < 1e-3


def test_grid_torque_direct_sum_equals_identity():
    # every elementary force passes through the apex: sum (p - B) x dF = F x B to rounding
    t = targets.cylinder(2.6, 2.2, 64)
    pose = Pose([0.3, 0.2, 7.0], krylov_matrix(0.2, 0.5, 0.9))
    r = beam_force(t, pose, PLUME, method="grid", rings=40, sectors=120)
    np.testing.assert_allclose(r.torque_Nm, np.cross(r.force_N, pose.position_m), rtol=1e-10)
    rc = beam_force(t, pose, PLUME, method="contour")
    np.testing.assert_allclose(rc.torque_Nm, np.cross(rc.force_N, pose.position_m), rtol=1e-14)


def test_grid_printed_area_rule_is_not_an_area():
    # eq. 10 as printed ((R_i^2 - R_{i-1}^2) dphi1) differs from the sector area by 2 dphi1/dphi2
    t = targets.plate([2000.0, 2000.0])
    pose = Pose([0, 0, 5.0], np.eye(3))
    I, J = 20, 60
    exact = beam_force(t, pose, PLUME, method="grid", rings=I, sectors=J, area_rule="exact").force_N[2]
    printed = beam_force(t, pose, PLUME, method="grid", rings=I, sectors=J, area_rule="printed").force_N[2]
    dphi1, dphi2 = PLUME.divergence_rad / I, 2 * math.pi / J
    assert printed / exact == pytest.approx(2 * dphi1 / dphi2, rel=1e-12)


def test_contour_kinds_agree_for_a_convex_target():
    t = targets.box([1.0, 2.0, 1.5])
    pose = Pose([0.2, 0.1, 6.0], krylov_matrix(0.3, 0.2, 0.1))
    conv = beam_force(t, pose, PLUME, contour="convex").force_N
    sil = beam_force(t, pose, PLUME, contour="silhouette").force_N
    np.testing.assert_allclose(sil, conv, rtol=1e-9)


def test_silhouette_is_smaller_than_hull_for_a_non_convex_target():
    # an L of two boxes (built as one mesh by union): the hull fills the notch
    import trimesh

    a = trimesh.creation.box(extents=[2.0, 0.5, 0.5])
    b = trimesh.creation.box(extents=[0.5, 2.0, 0.5])
    a.apply_translation([0.75, 0, 0])
    b.apply_translation([0, 0.75, 0])
    u = trimesh.boolean.union([a, b], engine="manifold")
    t = targets.from_arrays(u.vertices, u.faces, "L")
    pose = Pose([0, 0, 6.0], np.eye(3))
    hull = beam_force(t, pose, PLUME, contour="convex")
    sil = beam_force(t, pose, PLUME, contour="silhouette")
    assert sil.contour.area < 0.8 * hull.contour.area
    assert sil.force_N[2] < hull.force_N[2]


def test_batch_equals_single_evaluations():
    t = targets.cylinder(2.6, 2.2, 64)
    rng = np.random.default_rng(7)
    ang = rng.uniform(-np.pi, np.pi, (25, 3))
    from ionshepherd.frames import krylov_matrices

    R = krylov_matrices(ang)
    B = np.c_[rng.uniform(-0.5, 0.5, (25, 2)), rng.uniform(5, 9, 25)]
    for trunc in (False, True):
        batch = beam_force_batch(t, B, R, PLUME, truncate_at_divergence=trunc)
        for i in range(25):
            single = beam_force(t, Pose(B[i], R[i]), PLUME, truncate_at_divergence=trunc)
            # the hulls may start at another vertex: rounding differs at 1e-12 of |F|
            np.testing.assert_allclose(batch.force_N[i], single.force_N, rtol=0,
                                       atol=1e-12 * np.linalg.norm(single.force_N))
            np.testing.assert_allclose(batch.torque_Nm[i], single.torque_Nm, rtol=0,
                                       atol=1e-12 * np.linalg.norm(single.torque_Nm))


def test_target_behind_the_thruster_is_refused():
    t = targets.cylinder(2.6, 2.2, 64)
    with pytest.raises(GeometryError, match="behind the cone apex"):
        beam_force(t, Pose([0, 0, 1.0], np.eye(3)), PLUME)  # the cylinder straddles the apex plane
    with pytest.raises(GeometryError, match="behind the cone apex"):
        beam_force(t, Pose([0, 0, -7.0], np.eye(3)), PLUME)
    with pytest.raises(InputError, match="behind the cone apex"):
        beam_force_batch(t, [[0, 0, -7.0]], [np.eye(3)], PLUME)


def test_projection_methods_refuse_the_self_similar_plume():
    with pytest.raises(InputError, match="conical"):
        beam_force(targets.cylinder(1, 1), SEED_POSE, PLUME.with_model("self-similar"))


def test_unknown_method_and_contour():
    t = targets.cylinder(1, 1)
    with pytest.raises(InputError, match="force.method"):
        beam_force(t, SEED_POSE, PLUME, method="magic")
    with pytest.raises(InputError, match="force.contour"):
        beam_force(t, SEED_POSE, PLUME, contour="star")


def test_bad_pose():
    with pytest.raises(InputError, match="position_m"):
        Pose([0, np.nan, 7], np.eye(3))
    with pytest.raises(InputError, match="rotation_matrix"):
        Pose([0, 0, 7], 2 * np.eye(3))


@pytest.mark.parametrize("segments", [64, 128, 512, 1024])
def test_silhouette_of_a_convex_target_is_one_polygon_without_holes(segments):
    # regression: snapping the union to a grid left seams (a MultiPolygon of touching pieces)
    sil = target_contour(targets.cylinder(2.6, 2.2, segments), SEED_POSE, 0.2, "silhouette")
    hull = target_contour(targets.cylinder(2.6, 2.2, segments), SEED_POSE, 0.2, "convex")
    assert sil.geom_type == "Polygon" and len(sil.interiors) == 0
    assert sil.area == pytest.approx(hull.area, rel=1e-12)


def test_silhouette_arrangement_equals_the_union_of_all_projected_faces():
    # the fast silhouette (fold edges, polygonised) against the plain union of every projected
    # triangle, on a torus (holes, self-occlusion), an L and a plate, in random poses; exact set
    # operations on both sides: symmetric difference below 1e-12 of the area
    import trimesh

    from ionshepherd.beam.projection import central_projection, silhouette, to_thruster_frame
    from ionshepherd.frames import krylov_matrices

    tor = trimesh.creation.torus(1.0, 0.3, major_sections=48, minor_sections=24)
    shapes = [targets.from_arrays(tor.vertices, tor.faces, "torus"), targets.plate([1.0, 2.0]),
              targets.cylinder(2.6, 2.2, 128)]
    rng = np.random.default_rng(3)
    for t in shapes:
        for R in krylov_matrices(rng.uniform(-np.pi, np.pi, (6, 3))):
            pose = Pose([0.2, -0.1, 6.0], R)
            xy = central_projection(to_thruster_frame(t.vertices_m, pose), 1.0)
            tri = xy[t.faces]
            ref = shapely.union_all(shapely.polygons(np.concatenate([tri, tri[:, :1]], axis=1)))
            new = silhouette(t, pose, 1.0)
            assert ref.symmetric_difference(new).area < 1e-12 * ref.area
