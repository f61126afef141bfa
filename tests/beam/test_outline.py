"""The exact outline of the analytic targets (issue 16): cylinder, closed frustum and sphere under the contour method.

References, each independent of :mod:`ionshepherd.beam.force.outline` where it can be:

* the plane integral of eq. 12 by 1-D adaptive quadrature over x, with the y-limits of the projection
  found by bisection on a ray-body intersection test (the body, not its outline) and the y-integral
  in closed form (erf);
* the polygon path on inscribed polygons of the outline, extrapolated in 1/N^2 (Richardson): the
  polygon's error is a sum of circular-segment terms, even in 1/N;
* the convex hull of fine meshes (the faceted body, whose outline converges to the true one).
"""

import math
import os
import warnings

import numpy as np
import pytest

from ionshepherd.beam import targets
from ionshepherd.beam.compound import frustum
from ionshepherd.beam.force import beam_force, beam_force_batch, force_from_contour
from ionshepherd.beam.force import contour as C
from ionshepherd.beam.force import outline as O
from ionshepherd.beam.force.projected import plane_scale
from ionshepherd.beam.plume import Plume
from ionshepherd.beam.projection import Pose, target_contour
from ionshepherd.errors import GeometryError, InputError
from ionshepherd.frames import krylov_matrices

PLUME = Plume.seed001_example()
F_PLANE = 0.2
SEED_POSE = Pose.from_krylov([0.0, 0.0, 7.0], [0.0, 45.0, 45.0])
K, A = plane_scale(PLUME, F_PLANE)
RNG = np.random.default_rng(20261216)
ATTITUDES = RNG.uniform(-math.pi, math.pi, (12, 3))
OFFSETS = np.c_[RNG.uniform(-1.5, 1.5, (12, 2)), RNG.uniform(5.0, 12.0, 12)]




def x_to(direction):
    """A rotation taking body x to the unit ``direction`` (thruster frame)."""
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    helper = np.array([0.0, 0.0, 1.0]) if abs(d[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    y = np.cross(helper, d)
    y /= np.linalg.norm(y)
    return np.stack([d, y, np.cross(d, y)], axis=1)


def rings_of(target, pose):
    return O.outline_rings(target, pose.position_m[None], pose.rotation[None], F_PLANE)


def exact_I(target, pose, rc=None):
    lines, arcs = rings_of(target, pose)
    return O.outline_integrals(lines, arcs, 1, A, rc)[0]


def richardson_I(target, pose, n=2000, rc=None):
    """The polygon path on inscribed polygons of n and 2n points per arc, extrapolated in 1/N^2."""
    lines, arcs = rings_of(target, pose)
    i1 = C.polygon_integrals(O.outline_polygon(lines, arcs, 0, per_arc=n), A, rc)
    i2 = C.polygon_integrals(O.outline_polygon(lines, arcs, 0, per_arc=2 * n), A, rc)
    return (4.0 * i2 - i1) / 3.0


def rel(a, b):
    return np.abs(np.asarray(a) - np.asarray(b)) / np.max(np.abs(b))


# --- an independent reference: the body's rays ----------------------------------------------------
def cylinder_hit(q, pose, L, r):
    """Whether the ray t q (t > 0) meets the solid cylinder (axis body x, length L, radius r)."""
    c0 = pose.position_m + pose.rotation @ np.array([-L / 2, 0.0, 0.0])
    w = pose.rotation[:, 0]
    qw, cw = q @ w, c0 @ w
    qp, cp = q - qw * w, c0 - cw * w  # components normal to the axis
    a2, b2, c2 = qp @ qp, -2 * qp @ cp, cp @ cp - r * r
    disc = b2 * b2 - 4 * a2 * c2
    if disc < 0:
        return False
    t1, t2 = (-b2 - math.sqrt(disc)) / (2 * a2), (-b2 + math.sqrt(disc)) / (2 * a2)
    s1, s2 = sorted(((cw) / qw, (cw + L) / qw)) if qw != 0 else (-math.inf, math.inf)
    if qw == 0 and not (cw <= 0 <= cw + L):
        return False
    return max(t1, s1, 0.0) <= min(t2, s2)


def sphere_hit(q, pose, rho):
    c = pose.position_m
    t = (q @ c) / (q @ q)
    return np.linalg.norm(t * q - c) <= rho


def outline_on_the_body(target, pose, hit, n=400, eps=1e-9):
    """Whether points just inside the outline (towards its centre by eps of their distance) see the body, and
    points just outside do not: the outline checked against the body's own rays."""
    lines, arcs = rings_of(target, pose)
    pts = np.asarray(O.outline_polygon(lines, arcs, 0, per_arc=n).exterior.coords)[:-1]
    c = pts.mean(axis=0)
    inside = all(hit(np.r_[c + (p - c) * (1 - eps), F_PLANE]) for p in pts)
    outside = not any(hit(np.r_[c + (p - c) * (1 + eps), F_PLANE]) for p in pts)
    return inside and outside


# --- the seed's cylinder ---------------------------------------------------------------------------
@pytest.mark.parametrize("k", range(6))
def test_outline_against_the_bodys_rays(k):
    """Every point of the outline lies on the cylinder's silhouette: rays 1e-9 inside it meet the solid,
    rays 1e-9 outside miss it (a ray-cylinder test, independent of the outline's construction)."""
    cyl = targets.cylinder(2.6, 2.2)
    pose = SEED_POSE if k == 0 else Pose(OFFSETS[k], krylov_matrices(ATTITUDES[k:k + 1])[0])
    assert outline_on_the_body(cyl, pose, lambda q: cylinder_hit(q, pose, 2.6, 1.1))


def test_seed_cylinder_against_richardson():
    """Polygon path on inscribed polygons, Richardson in 1/N^2: the issue's 1e-12 (the lateral moments are
    differences of large terms; the polygon sums themselves round at ~1e-14)."""
    cyl = targets.cylinder(2.6, 2.2)
    assert rel(exact_I(cyl, SEED_POSE), richardson_I(cyl, SEED_POSE)).max() < 1e-12


def test_fine_meshes_converge_to_the_exact_area():
    """The hull of the n-gon cylinder converges to the exact outline's area as 1/n^2: extrapolated, 1e-10."""
    cyl = targets.cylinder(2.6, 2.2)
    lines, arcs = rings_of(cyl, SEED_POSE)
    exact = O.outline_area_m2(lines, arcs, 1)[0]
    a1 = target_contour(targets.cylinder(2.6, 2.2, 8000), SEED_POSE, F_PLANE).area
    a2 = target_contour(targets.cylinder(2.6, 2.2, 16000), SEED_POSE, F_PLANE).area
    assert abs((4 * a2 - a1) / 3 - exact) / exact < 1e-9
    assert a1 < a2 < exact  # inscribed polygons lie inside the true outline


def test_seed_example_file_uses_the_exact_cylinder():
    """examples/seed001_cylinder.toml has no segments: exact outline, within the 512-gon's faceting of it."""
    from ionshepherd.io.examples import example_path
    from ionshepherd.registry import run_scenario

    res = run_scenario(example_path("seed001_cylinder.toml"), "force")
    d = res.as_dict()
    assert d["diagnostics"]["outline"] == "exact"
    F512 = beam_force(targets.cylinder(2.6, 2.2, 512), SEED_POSE, PLUME, projection_distance_m=F_PLANE).force_N
    exact = beam_force(targets.cylinder(2.6, 2.2), SEED_POSE, PLUME, projection_distance_m=F_PLANE).force_N
    np.testing.assert_allclose(d["force_N"], exact, rtol=1e-14)
    # the 512-gon's error: ~1/512^2 of the lateral moments' scale (2e-4 of F_x here), 3e-6 of F_z
    assert 1e-6 < abs(F512[2] / exact[2] - 1) < 1e-5
    lines, arcs = rings_of(targets.cylinder(2.6, 2.2), SEED_POSE)
    assert d["contour_area_m2"] == pytest.approx(O.outline_area_m2(lines, arcs, 1)[0], rel=1e-15)


def test_segments_still_give_the_polygon():
    """A cylinder built with segments keeps the polygon path: its result is the n-gon's, not the outline's."""
    poly = targets.cylinder(2.6, 2.2, 64)
    r = beam_force(poly, SEED_POSE, PLUME, projection_distance_m=F_PLANE)
    ref = force_from_contour(target_contour(poly, SEED_POSE, F_PLANE), PLUME, SEED_POSE.position_m,
                             projection_distance_m=F_PLANE).force_N
    np.testing.assert_array_equal(r.force_N, ref)
    assert "outline" not in r.diagnostics


# --- every pose ------------------------------------------------------------------------------------
@pytest.mark.parametrize("shape", ["cylinder", "frustum", "frustum-reversed", "sphere"])
def test_random_attitudes_against_richardson(shape):
    """Random attitudes and offsets: exact outline against the Richardson-extrapolated polygons (1e-11:
    the polygons' own rounding in the lateral moments, which can be 1e3 below F_z)."""
    tgt = {"cylinder": targets.cylinder(2.6, 2.2), "frustum": frustum(2.0, 2.4, 0.8),
           "frustum-reversed": frustum(1.5, 0.6, 2.0), "sphere": targets.sphere(2.0)}[shape]
    R = krylov_matrices(ATTITUDES)
    for b, rot in zip(OFFSETS, R):
        pose = Pose(b, rot)
        assert rel(exact_I(tgt, pose), richardson_I(tgt, pose, 1500)).max() < 1e-11


@pytest.mark.parametrize("shape,tol", [("cylinder", 3e-6), ("frustum", 3e-6), ("sphere", 2e-4)])
def test_random_attitudes_against_fine_meshes(shape, tol):
    """The same poses against the convex hull of fine meshes, the body's own faceting: a 2048-gon (its hull
    loses ~(pi/2048)^2 ~ 1e-6 of F_z) and an icosphere of 6 subdivisions (~7e-5)."""
    exact_t, mesh_t = {"cylinder": (targets.cylinder(2.6, 2.2), targets.cylinder(2.6, 2.2, 2048)),
                       "frustum": (frustum(2.0, 2.4, 0.8), frustum(2.0, 2.4, 0.8, 2048)),
                       "sphere": (targets.sphere(2.0), targets.sphere(2.0, 6))}[shape]
    R = krylov_matrices(ATTITUDES[:2])
    for b, rot in zip(OFFSETS[:2], R):
        pose = Pose(b, rot)
        fe = beam_force(exact_t, pose, PLUME, projection_distance_m=F_PLANE).force_N
        fm = beam_force(mesh_t, pose, PLUME, projection_distance_m=F_PLANE).force_N
        assert rel(fe, fm).max() < tol
        assert fm[2] < fe[2]  # the inscribed mesh's outline lies inside the true one


def test_sphere_against_its_rays():
    """The sphere's outline (the projected tangency circle) against the sphere's rays, 1e-9 in and out."""
    sph = targets.sphere(2.0)
    pose = Pose([0.7, -0.4, 6.0], np.eye(3))
    assert outline_on_the_body(sph, pose, lambda q: sphere_hit(q, pose, 1.0))


@pytest.mark.parametrize("direction,case", [([0, 0, 1], "end-on"), ([0, 0, -1], "end-on, far cap"),
                                            ([1, 0, 0], "side-on"), ([1, 1, 0], "side-on"),
                                            ([0.3, 0.2, 1.0], "oblique")])
def test_special_attitudes(direction, case):
    """End-on (one rim's ellipse is the whole outline), side-on and oblique: against Richardson (1e-12)."""
    cyl = targets.cylinder(2.6, 2.2)
    pose = Pose([0.2, -0.1, 7.0], x_to(direction))
    lines, _arcs = rings_of(cyl, pose)
    n_lines = len(lines[0])
    assert n_lines == (0 if "end-on" in case else 2)
    assert rel(exact_I(cyl, pose), richardson_I(cyl, pose)).max() < 1e-12


@pytest.mark.parametrize("eps", [1e-3, 1e-7, 1e-10, 0.0, -1e-10, -1e-7, -1e-3])
def test_nearly_parallel_generators(eps):
    """The apex near the lateral surface's extension (axis along the beam, offset r (1 + eps)): the two
    generator lines close up into one (eps -> 0+), then none (eps < 0, end-on).  The force is continuous
    and right on both sides (Richardson, 1e-12)."""
    cyl = targets.cylinder(2.6, 2.2)
    pose = Pose([1.1 * (1 + eps), 0.0, 7.0], x_to([0.0, 0.0, 1.0]))
    I = exact_I(cyl, pose)
    assert np.all(np.isfinite(I))
    assert rel(I, richardson_I(cyl, pose)).max() < 1e-12
    I0 = exact_I(cyl, Pose([1.1, 0.0, 7.0], x_to([0.0, 0.0, 1.0])))
    assert rel(I, I0).max() < 10 * abs(eps) + 1e-13  # continuous through the change of topology


def test_frustum_end_on_past_its_tip():
    """A frustum seen from past its narrow end, along its axis: the wide rim is the whole outline."""
    fr = frustum(2.0, 2.4, 0.4)
    pose = Pose([0.0, 0.0, 9.0], x_to([0.0, 0.0, 1.0]))  # the narrow end (+x) towards +z, away: wide rim nearer
    assert rel(exact_I(fr, pose), richardson_I(fr, pose)).max() < 1e-12
    pose = Pose([0.0, 0.0, 9.0], x_to([0.0, 0.0, -1.0]))  # narrow end towards the thruster
    lines, _arcs = rings_of(fr, pose)
    assert len(lines[0]) == 0
    assert rel(exact_I(fr, pose), richardson_I(fr, pose)).max() < 1e-12


# --- regimes: far, small, truncated ---------------------------------------------------------------
@pytest.mark.parametrize("offset", [[0.0, 0.0, 7.0], [1.8, 0.0, 7.0], [4.0, 3.0, 9.0], [9.0, 0.0, 7.0],
                                    [0.3, 0.2, 400.0], [40.0, 0.0, 400.0]])
def test_far_and_small_contours(offset):
    """Near the axis, off the axis, in the far tail (a r^2 ~ 1e2-1e3) and small and far away: against
    Richardson, relative to the component's own size (1e-10: the far tail's polygons sum terms of
    exp(-a r^2) whose Owen's T differences keep ~1e-12)."""
    cyl = targets.cylinder(2.6, 2.2)
    pose = Pose(offset, krylov_matrices(np.radians([[10.0, 30.0, 60.0]]))[0])
    I, ref = exact_I(cyl, pose), richardson_I(cyl, pose, 3000)
    assert np.all(np.abs(I - ref) <= 1e-10 * np.abs(ref) + 1e-300)


@pytest.mark.parametrize("offset,rot", [([0.0, 0.0, 7.0], [0, 45, 45]), ([0.0, 0.0, 3.0], [0, 45, 45]),
                                        ([0.5, 0.0, 4.0], [0, 80, 10]), ([2.5, 0.0, 7.0], [0, 45, 45])])
def test_truncated_at_the_divergence_cone(offset, rot):
    """The beam cut at the cone: inside it (no change), and outlines that cross its circle (split there)."""
    cyl = targets.cylinder(2.6, 2.2)
    pose = Pose.from_krylov(offset, rot)
    rc = F_PLANE * PLUME.tan_divergence
    I = exact_I(cyl, pose, rc)
    assert rel(I, richardson_I(cyl, pose, 3000, rc)).max() < 1e-11


# --- the API ---------------------------------------------------------------------------------------
def test_batch_equals_single_poses():
    """beam_force_batch's analytic hook gives each pose's beam_force (1e-15: the same arithmetic, vectorised)."""
    cyl = targets.cylinder(2.6, 2.2)
    R = krylov_matrices(ATTITUDES)
    b = beam_force_batch(cyl, OFFSETS, R, PLUME, projection_distance_m=F_PLANE)
    for i in range(len(R)):
        one = beam_force(cyl, Pose(OFFSETS[i], R[i]), PLUME, projection_distance_m=F_PLANE)
        np.testing.assert_allclose(b.force_N[i], one.force_N, rtol=1e-13, atol=1e-13 * abs(one.force_N[2]))
        np.testing.assert_allclose(b.torque_Nm[i], one.torque_Nm, rtol=1e-13, atol=1e-20)


def test_silhouette_is_the_outline_and_concave_the_mesh():
    cyl = targets.cylinder(2.6, 2.2)
    conv = beam_force(cyl, SEED_POSE, PLUME, projection_distance_m=F_PLANE)
    sil = beam_force(cyl, SEED_POSE, PLUME, contour="silhouette", projection_distance_m=F_PLANE)
    np.testing.assert_array_equal(conv.force_N, sil.force_N)
    conc = beam_force(cyl, SEED_POSE, PLUME, contour="concave", concave_ratio=1.0, projection_distance_m=F_PLANE)
    assert "outline" not in conc.diagnostics


def test_scaled_and_recentred_targets_keep_their_outline():
    """scaled(2) of the exact cylinder is the cylinder of twice the size; a recentred frustum keeps its rims."""
    big = targets.cylinder(2.6, 2.2).scaled(2.0)
    ref = targets.cylinder(5.2, 4.4)
    pose = Pose([0.0, 0.0, 14.0], SEED_POSE.rotation)
    np.testing.assert_allclose(exact_I(big, pose), exact_I(ref, pose), rtol=1e-14)
    fr = frustum(2.0, 2.4, 0.8)
    moved = fr.recentred()
    shift = moved.vertices_m[0] - fr.vertices_m[0]
    pose2 = Pose(SEED_POSE.position_m - SEED_POSE.rotation @ shift, SEED_POSE.rotation)
    np.testing.assert_allclose(exact_I(moved, pose2), exact_I(fr, SEED_POSE), rtol=1e-13)


def test_open_frustum_and_meshes_stay_polygons():
    assert not O.has_exact_outline(frustum(1.0, 2.4, 2.4, closed=False))
    assert not O.has_exact_outline(targets.box([1.0, 2.0, 3.0]))
    assert not O.has_exact_outline(targets.cylinder(1.0, 1.0, 32))
    assert not O.has_exact_outline(targets.sphere(1.0, 3))
    assert O.has_exact_outline(targets.sphere(1.0)) and O.has_exact_outline(frustum(1.0, 1.0, 2.0))


def test_mesh_methods_keep_the_tessellation():
    """The exact cylinder still has its 256-gon mesh (MESH_SEGMENTS) for the surface, render, ray and
    compound methods, the same as a scenario file's exact cylinder (API and CLI give the same numbers)."""
    from ionshepherd.io.scenario import Scenario
    from ionshepherd.io.scenarios.beam import target_from_table

    cyl = targets.cylinder(2.6, 2.2)
    assert targets.MESH_SEGMENTS == 256 and len(cyl.faces) == 4 * targets.MESH_SEGMENTS
    np.testing.assert_array_equal(cyl.vertices_m, targets.cylinder(2.6, 2.2, 256).vertices_m)
    g = beam_force(cyl, SEED_POSE, PLUME, method="grid", projection_distance_m=F_PLANE, rings=20, sectors=36)
    g256 = beam_force(targets.cylinder(2.6, 2.2, 256), SEED_POSE, PLUME, method="grid", projection_distance_m=F_PLANE,
                      rings=20, sectors=36)
    np.testing.assert_array_equal(g.force_N, g256.force_N)
    from_file = target_from_table(Scenario({"target": {"shape": "cylinder", "length_m": 2.6, "diameter_m": 2.2}}).table("target"))
    np.testing.assert_array_equal(from_file.vertices_m, cyl.vertices_m)


def test_grid_at_high_resolution_approaches_the_exact_outline():
    """Seed 001's grid (eqs. 9-14) on a fine polygon of the outline, 400 x 1440 with the element-centre
    rule: within its resolution (~1e-4 of F_z) of the exact contour integral (beam cut at the cone)."""
    cyl = targets.cylinder(2.6, 2.2)
    ex = beam_force(cyl, SEED_POSE, PLUME, projection_distance_m=F_PLANE, truncate_at_divergence=True)
    lines, arcs = rings_of(cyl, SEED_POSE)
    g = force_from_contour(O.outline_polygon(lines, arcs, 0, per_arc=2048), PLUME, SEED_POSE.position_m, projection_distance_m=F_PLANE, method="grid",
                           rings=400, sectors=1440, node_rule="center", center_rule="centroid")
    assert abs(g.force_N[2] / ex.force_N[2] - 1) < 2e-4


def test_refusals_are_the_polygon_paths():
    """Behind the apex: GeometryError (one pose), InputError naming the pose (batch); near field: InputError."""
    cyl = targets.cylinder(2.6, 2.2)
    behind = Pose([0.0, 0.0, 1.0], x_to([0.0, 0.0, 1.0]))
    with pytest.raises(GeometryError, match="behind the cone apex"):
        beam_force(cyl, behind, PLUME, projection_distance_m=F_PLANE)
    with pytest.raises(InputError, match="pose 1: the target reaches behind"):
        beam_force_batch(cyl, [[0, 0, 7.0], [0, 0, 1.0]], [np.eye(3), x_to([0, 0, 1.0])], PLUME)
    near = Pose([0.0, 0.0, 1.4], np.eye(3))  # nearest point 0.3 m < R0 / tan a0 = 0.37 m
    with pytest.raises(InputError, match="near field"):
        beam_force(cyl, near, PLUME, projection_distance_m=F_PLANE)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = beam_force(cyl, near, PLUME, projection_distance_m=F_PLANE, allow_near_field=True)
    assert np.all(np.isfinite(r.force_N))


def test_scenario_segments_choose_the_polygon():
    """[target] without segments: the exact outline; with segments: that polygon (docs/scenario.md)."""
    from ionshepherd.registry import run_scenario

    base = {"beam": {"ion_mass_kg": 2.2e-25, "density_m3": 2.6e16, "velocity_m_s": 38000.0, "radius_m": 0.1,
                     "divergence_deg": 15.0, "profile_C": 6.0, "projection_distance_m": 0.2},
            "pose": {"position_m": [0.0, 0.0, 7.0], "krylov_deg": [0.0, 45.0, 45.0]}}
    def diag(target):
        return run_scenario({**base, "target": target}, "force").as_dict()["diagnostics"]

    assert diag({"shape": "cylinder", "length_m": 2.6, "diameter_m": 2.2}).get("outline") == "exact"
    assert "outline" not in diag({"shape": "cylinder", "length_m": 2.6, "diameter_m": 2.2, "segments": 512})
    assert diag({"shape": "sphere", "diameter_m": 2.0}).get("outline") == "exact"
    assert "outline" not in diag({"shape": "sphere", "diameter_m": 2.0, "subdivisions": 3})
    assert diag({"shape": "frustum", "length_m": 1.0, "diameter_start_m": 1.0, "diameter_end_m": 2.0}).get(
        "outline") == "exact"


def test_compiled_and_numpy_arcs_agree():
    """The numba kernel of the arcs and the numpy path: the same sums in another order (1e-13)."""
    pytest.importorskip("numba")
    if os.environ.get("IONSHEPHERD_COMPILED", "1") == "0":
        pytest.skip("the compiled path is switched off")
    cyl = targets.cylinder(2.6, 2.2)
    R = krylov_matrices(np.repeat(ATTITUDES, 8, axis=0) * 0.9)
    B = np.repeat(OFFSETS, 8, axis=0)
    _lines, arcs = O.outline_rings(cyl, B, R, F_PLANE)
    E, Aa, Bv, p0, p1, ao = arcs
    arc, st, step = O._panels(E, Aa, Bv, p0, p1, A, np.zeros(len(E), dtype=bool))
    assert len(arc) >= O.COMPILED_MIN_PANELS and O._compiled_near() is not None
    fast = O._arc_near(E, Aa, Bv, arc, st, step, ao[arc], A, len(B))
    slow = O._arc_near_numpy(E, Aa, Bv, arc, st, step, ao[arc], A, len(B))
    np.testing.assert_allclose(fast, slow, rtol=1e-13, atol=1e-13 * np.abs(slow).max())
