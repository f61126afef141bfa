"""The photo-to-force pipeline (seed 001, eqs. 15-19): camera model, renderer, contour, correction, force."""

from __future__ import annotations

import time
import warnings

import numpy as np
import pytest
import shapely

from ionshepherd.beam import camera as cm
from ionshepherd.beam.force import beam_force, force_from_contour
from ionshepherd.beam.plume import Plume
from ionshepherd.beam.projection import Pose, target_contour
from ionshepherd.beam.targets import cylinder, plate
from ionshepherd.errors import GeometryError, InputError

F_PLANE = 0.2  # seed 001's projection distance f, m


def _square_image(N=64, M=80, squares=((10, 30, 40, 60),), level=1.0, bg=0.0):
    """A crisp image: value ``level`` in pixel columns c0..c1-1, rows r0..r1-1 of each square."""
    g = np.full((M, N), bg)
    for c0, c1, r0, r1 in squares:
        g[r0:r1, c0:c1] = level
    return g


def _cam(N=64, M=80, delta=1e-5, f=0.01, offset=(0, 0, 0), mis=(0, 0, 0)):
    return cm.Camera((N, M), delta, f, np.asarray(offset, float), np.asarray(mis, float))


# -- eq. 15: pixel indices to sensor coordinates ------------------------------------------------------
@pytest.mark.parametrize("source", ["binary", "grey"])
def test_eq15_square_lands_where_its_pixels_are(source):
    """A square of pixels columns 10..29, rows 40..59 on a 64 x 80 sensor: its edges are the pixels' outer
    edges, x from Delta(10 - 32) to Delta(30 - 32) and y from Delta(40 - 40) to Delta(60 - 40)
    (pixel centres at Delta (c + 1/2 - N/2)).  A half-pixel error in the convention would move every
    edge by Delta/2 = 5e-6 m; the bound is rounding (1e-15 m)."""
    d = 1e-5
    cam = _cam(delta=d)
    ic = cm.extract_contour(_square_image(), cam, projection_distance_m=cam.focal_length_m, threshold=0.5,
                            correct=False, contour_source=source)
    xmin, ymin, xmax, ymax = ic.sensor.bounds
    assert xmin == pytest.approx(d * (10 - 32), abs=1e-15)
    assert xmax == pytest.approx(d * (30 - 32), abs=1e-15)
    assert ymin == pytest.approx(d * (40 - 40), abs=1e-15)
    assert ymax == pytest.approx(d * (60 - 40), abs=1e-15)
    # marching squares cuts each corner by a right triangle of legs 1/2 pixel: 4 x 1/8 px^2
    assert ic.sensor.area == pytest.approx((20 * 20 - 0.5) * d * d, rel=1e-12)
    # f = f_c and no correction: the plane contour is the sensor contour
    assert ic.plane.equals_exact(ic.sensor, 1e-18)
    assert ic.blobs == 1 and ic.holes == 0 and not ic.touches_border


def test_eq15_column_is_x_and_row_is_y():
    """Pixels at large column and small row indices are at +x, -y (row index along +y)."""
    cam = _cam()
    ic = cm.extract_contour(_square_image(squares=((50, 60, 5, 15),)), cam, threshold=0.5, correct=False,
                            projection_distance_m=cam.focal_length_m)
    c = ic.sensor.centroid
    assert c.x > 0 and c.y < 0
    col, row = cam.sensor_to_pixel(c.x, c.y)
    assert (float(col), float(row)) == pytest.approx((54.5, 9.5), abs=1e-9)


def test_pixel_sensor_round_trip_and_centre():
    cam = _cam(N=10, M=6, delta=2e-6)
    x, y = cam.pixel_to_sensor([0, 4.5, 9], [0, 2.5, 5])
    assert np.allclose(x, [-9e-6, 0.0, 9e-6]) and np.allclose(y, [-5e-6, 0.0, 5e-6])
    c, r = cam.sensor_to_pixel(x, y)
    assert np.allclose(c, [0, 4.5, 9]) and np.allclose(r, [0, 2.5, 5])


# -- eqs. 17-19: the offset correction ---------------------------------------------------------------
@pytest.mark.parametrize("offset,mis", [((0.0, 0.2, 0.0), (0, 0, 0)), ((0.15, -0.2, 0.05), (0.4, -0.3, 1.0))])
def test_correction_exact_for_points_at_z0(offset, mis):
    """Points at depth z0 seen by an offset (and misaligned, known) camera are put back exactly where the
    apex sees them: the correction is exact there (module docstring).  Bound: rounding."""
    cam = _cam(offset=offset, mis=mis)
    rng = np.random.default_rng(1)
    z0 = 6.5
    P = np.c_[rng.uniform(-1.5, 1.5, (50, 2)), np.full(50, z0)]
    xy_s = cam.project(P)
    xy_p = cm.sensor_to_plane(xy_s, cam, z0, F_PLANE)
    assert np.allclose(xy_p, F_PLANE * P[:, :2] / z0, rtol=0, atol=1e-14)


def test_correction_is_eq19_with_factor_f():
    """Aligned camera with c_z = 0: x_p = (f / f_c) x_s + f c_x / z0 (eq. 19 with f and our sign of L_TC)."""
    cam = _cam(offset=(0.1, -0.2, 0.0), f=0.02)
    xy_s = np.array([[1e-3, -2e-3], [0.0, 0.0]])
    z0 = 7.0
    got = cm.sensor_to_plane(xy_s, cam, z0, F_PLANE)
    want = xy_s * F_PLANE / 0.02 + F_PLANE * np.array([0.1, -0.2]) / z0
    assert np.allclose(got, want, rtol=0, atol=1e-15)
    # uncorrected: only the scaling
    assert np.allclose(cm.sensor_to_plane(xy_s, cam, None, F_PLANE, correct=False), xy_s * F_PLANE / 0.02)


def test_correction_of_a_rendered_plate_at_z0():
    """A plate facing the beam at depth z0, photographed by a camera offset by 0.2 m: the corrected
    contour matches the apex's silhouette to a mean edge displacement under 0.1 pixel (the anti-aliasing
    is quantised to 1/64 of a pixel and the polygon's corners are cut by marching squares; measured 0.04
    px); the uncorrected one is off by the offset's parallax f c / z0 (about 21 pixels here)."""
    z0 = 6.0
    pose = Pose.from_krylov([0.1, -0.05, z0], [0, 0, 20])
    t = plate([2.0, 1.4])
    cam = cm.Camera.framing(t, pose, pixels=(512, 512), focal_length_m=0.05, offset_m=(0, 0.2, 0), fill=0.8)
    img = cm.render(t, pose, cam)
    true = target_contour(t, pose, F_PLANE, "silhouette")
    px = cam.pixel_size_m * F_PLANE / cam.focal_length_m  # one pixel on the plane at z0 (c_z = 0)
    good = cm.extract_contour(img, cam, z0_m=z0, projection_distance_m=F_PLANE)
    assert good.plane.symmetric_difference(true).area / (true.length * px) < 0.1
    bad = cm.extract_contour(img, cam, z0_m=z0, projection_distance_m=F_PLANE, correct=False)
    shift = bad.plane.centroid.y - true.centroid.y
    assert shift == pytest.approx(-F_PLANE * 0.2 / z0, rel=0.01)


# -- thresholds ------------------------------------------------------------------------------------------
def test_otsu_and_fixed_threshold_agree_on_a_two_level_image():
    """On a crisp two-level image (0.1 and 0.7) Otsu's level lies between the two and gives the same binary
    image and contour as any fixed level between them."""
    g = _square_image(level=0.7, bg=0.1)
    lvl = cm.threshold_level(g, "otsu")
    assert 0.1 <= lvl < 0.7
    cam = _cam()
    a = cm.extract_contour(g, cam, threshold="otsu", correct=False, contour_source="binary")
    b = cm.extract_contour(g, cam, threshold=0.4, correct=False, contour_source="binary")
    assert np.array_equal(a.binary, b.binary)
    assert a.plane.equals_exact(b.plane, 0)


def test_fixed_threshold_moves_a_blurred_edge_and_otsu_finds_the_middle():
    """On a blurred edge a fixed level moves the sub-pixel contour: a higher level gives a smaller contour."""
    from scipy import ndimage

    g = ndimage.gaussian_filter(_square_image(level=0.8, bg=0.05), 1.5)
    cam = _cam()
    lo = cm.extract_contour(g, cam, threshold=0.2, correct=False)
    hi = cm.extract_contour(g, cam, threshold=0.6, correct=False)
    assert hi.sensor.area < lo.sensor.area
    assert 0.05 < cm.threshold_level(g) < 0.8


def test_bad_threshold():
    with pytest.raises(InputError, match="camera.threshold"):
        cm.threshold_level(np.eye(4), "median")
    with pytest.raises(InputError, match="camera.threshold"):
        cm.threshold_level(np.eye(4), 1.5)


# -- error cases ------------------------------------------------------------------------------------------
def test_empty_image_is_a_clear_error():
    with pytest.raises(GeometryError, match="image: no pixel is brighter"):
        cm.extract_contour(np.zeros((80, 64)), _cam(), threshold=0.5, correct=False)
    with pytest.raises(GeometryError, match="image: is uniform"):
        cm.extract_contour(np.full((80, 64), 0.3), _cam(), correct=False)


def test_image_size_must_match_camera():
    with pytest.raises(InputError, match=r"camera.pixels.*pixels = \[64, 80\]"):
        cm.extract_contour(_square_image(), _cam(N=80, M=64), threshold=0.5, correct=False)


def test_border_warning_and_clipped_contour():
    """A target cut by the left border: a warning, and the contour runs along the sensor's edge."""
    cam = _cam()
    with pytest.warns(cm.ContourClippedWarning, match="touches the image border"):
        ic = cm.extract_contour(_square_image(squares=((0, 20, 10, 30),), level=0.8), cam, correct=False)
    assert ic.touches_border
    # the frame mirrors the border pixels about the level, less 1e-9 so that it stays below it: 1e-9 px
    assert ic.sensor.bounds[0] == pytest.approx(-32 * cam.pixel_size_m, abs=1e-9 * cam.pixel_size_m)


def test_no_warning_inside():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        cm.extract_contour(_square_image(level=0.8), _cam(), correct=False)


def test_several_blobs_make_a_multipolygon():
    d = 1e-5
    ic = cm.extract_contour(_square_image(squares=((5, 15, 5, 15), (40, 60, 50, 70)), level=0.9), _cam(delta=d),
                            threshold=0.5, correct=False, contour_source="binary", projection_distance_m=0.01)
    assert isinstance(ic.plane, shapely.MultiPolygon) and ic.blobs == 2
    assert ic.sensor.area == pytest.approx((100 - 0.5 + 400 - 0.5) * d * d, rel=1e-12)


def test_a_hole_is_kept():
    """A square ring: outer 30 x 30 pixels, inner hole 10 x 10; marching squares cuts the corners of both
    the square and the hole (each by 4 x 1/8 px^2)."""
    d = 1e-5
    g = _square_image(squares=((10, 40, 20, 50),), level=0.9)
    g[30:40, 20:30] = 0.0
    ic = cm.extract_contour(g, _cam(delta=d), threshold=0.5, correct=False, contour_source="binary",
                            projection_distance_m=0.01)
    assert ic.holes == 1 and ic.blobs == 1
    assert ic.sensor.area == pytest.approx((900 - 0.5 - (100 - 0.5)) * d * d, rel=1e-12)


def test_noise_specks_are_dropped_by_min_blob_area():
    g = _square_image(level=0.9)
    g[2, 2] = 0.9  # one hot pixel: a ring of half a pixel's area
    cam = _cam()
    assert cm.extract_contour(g, cam, threshold=0.5, correct=False).blobs == 1
    assert cm.extract_contour(g, cam, threshold=0.5, correct=False, min_blob_area_px=0).blobs == 2


def test_camera_validation():
    with pytest.raises(InputError, match="camera.pixels"):
        cm.Camera((1024,), 1e-5, 0.05)
    with pytest.raises(InputError, match="camera.pixel_size_m"):
        cm.Camera((8, 8), -1.0, 0.05)
    with pytest.raises(InputError, match="camera.misalignment_deg"):
        cm.Camera((8, 8), 1e-5, 0.05, np.zeros(3), [0, 90, 0])
    with pytest.raises(InputError, match="camera.z0_m"):
        cm.sensor_to_plane([[0, 0]], cm.Camera((8, 8), 1e-5, 0.05), None, 0.2)


# -- renderer ---------------------------------------------------------------------------------------------
def _seed():
    t = cylinder(2.6, 2.2, 512)
    pose = Pose.from_krylov([0, 0, 7], [0, 45, 45])
    return t, pose, Plume.seed001_example()


def test_render_is_deterministic_and_noise_is_seeded():
    t, pose, _ = _seed()
    cam = cm.Camera.framing(t, pose, pixels=(64, 64))
    a = cm.render(t, pose, cam, noise_sigma=0.02, seed=3)
    b = cm.render(t, pose, cam, noise_sigma=0.02, seed=3)
    c = cm.render(t, pose, cam, noise_sigma=0.02, seed=4)
    assert np.array_equal(a.grey, b.grey) and not np.array_equal(a.grey, c.grey)
    assert a.grey.shape == (64, 64) and 0 <= a.grey.min() and a.grey.max() <= 1


def test_renderer_matches_the_apex_silhouette():
    """Camera at the apex: the image contour is the mesh's silhouette to a mean edge displacement under a
    quarter pixel (the Lambert shading puts a fixed threshold off the half-coverage point by up to
    about 0.4 px where the target is darkest or brightest)."""
    t, pose, _ = _seed()
    cam = cm.Camera.framing(t, pose, pixels=(256, 256), fill=0.9)
    ic = cm.extract_contour(cm.render(t, pose, cam), cam, z0_m=7.0, projection_distance_m=F_PLANE)
    true = target_contour(t, pose, F_PLANE, "silhouette")
    px = cam.pixel_size_m * F_PLANE / cam.focal_length_m
    assert ic.plane.symmetric_difference(true).area / (true.length * px) < 0.25


# -- agreement with the mesh path: the criterion -----------------------------------------------
def test_seed_cylinder_1024_camera_offset_02m_within_1pct():
    """Issue 4's criterion: the seed's cylinder, 1024 x 1024 camera offset by 0.2 m along y, corrected
    with the true z0 = 7 m: |F_image - F_exact| / |F_exact| < 1 % (measured 2.4e-4).  F_z to 0.2 %:
    the contour's threshold bias (< 0.5 px on a ~2700 px perimeter) and the depth spread of the cylinder
    (eq. 19 uses one z0 for points at 5.6-8.4 m) each move F_z by under 0.1 %.  Uncorrected, the
    parallax of the 0.2 m offset gives about 1.2 %: more than ten times the corrected error."""
    t, pose, plume = _seed()
    exact = beam_force(t, pose, plume, method="contour", contour="convex", projection_distance_m=F_PLANE).force_N
    cam = cm.Camera.framing(t, pose, pixels=(1024, 1024), focal_length_m=0.05, offset_m=(0, 0.2, 0), fill=0.9)
    img = cm.render(t, pose, cam)
    res = cm.force_from_image(img, cam, plume, z0_m=7.0, projection_distance_m=F_PLANE)
    err = np.linalg.norm(res.force_N - exact) / np.linalg.norm(exact)
    assert err < 0.01
    assert abs(res.force_N[2] / exact[2] - 1) < 2e-3
    unc = cm.force_from_image(img, cam, plume, z0_m=7.0, projection_distance_m=F_PLANE, correct=False)
    assert np.linalg.norm(unc.force_N - exact) / np.linalg.norm(exact) > 10 * err
    # the torque uses the estimated centre of mass (on the line of sight through the contour's centroid)
    assert res.center_of_mass_m[2] == pytest.approx(7.0)
    assert np.allclose(res.torque_Nm, np.cross(res.force_N, res.center_of_mass_m))


def test_grid_method_from_the_image():
    """Any projection method takes the image's contour: the grid (100 rings, 360 sectors) on the image's
    contour agrees with the grid on the exact contour to 0.5 % in F_z (both share the grid's first-order
    error, so their difference is the contour's, plus whole elements flipping in or out)."""
    t, pose, plume = _seed()
    cam = cm.Camera.framing(t, pose, pixels=(256, 256), fill=0.9)
    res = cm.force_from_image(cm.render(t, pose, cam), cam, plume, z0_m=7.0, projection_distance_m=F_PLANE,
                              method="grid")
    ref = force_from_contour(target_contour(t, pose, F_PLANE, "convex"), plume, pose.position_m,
                             projection_distance_m=F_PLANE, method="grid")
    assert res.force.method == "grid"
    assert res.force_N[2] == pytest.approx(ref.force_N[2], rel=5e-3)


def test_known_misalignment_is_corrected():
    """A camera turned by 1 deg about x: the pipeline that knows it recovers |F| to 0.2 % (the pixel-limited
    error at 512 px, about 1e-3); one that assumes an aligned camera sees the target displaced by
    f tan(1 deg) and errs several times more."""
    t, pose, plume = _seed()
    exact = beam_force(t, pose, plume, method="contour", contour="convex", projection_distance_m=F_PLANE).force_N
    cam = cm.Camera.framing(t, pose, pixels=(512, 512), fill=0.85, misalignment_deg=(1.0, 0, 0))
    img = cm.render(t, pose, cam)
    good = cm.force_from_image(img, cam, plume, z0_m=7.0, projection_distance_m=F_PLANE)
    naive = cm.force_from_image(img, cam.with_(misalignment_deg=np.zeros(3)), plume, z0_m=7.0,
                                projection_distance_m=F_PLANE)
    e_good = np.linalg.norm(good.force_N - exact) / np.linalg.norm(exact)
    e_naive = np.linalg.norm(naive.force_N - exact) / np.linalg.norm(exact)
    assert e_good < 2e-3 and e_naive > 3 * e_good


def test_lidar_distance_gives_z0():
    """Camera at the apex, a target on the axis: the lidar range along the centroid's line of sight is z0."""
    t, _, plume = _seed()
    pose = Pose.from_krylov([0, 0, 7], [0, 0, 90])
    cam = cm.Camera.framing(t, pose, pixels=(128, 128), fill=0.9)
    img = cm.render(t, pose, cam)
    a = cm.force_from_image(img, cam, plume, lidar_distance_m=7.0, projection_distance_m=F_PLANE)
    assert a.z0_m == pytest.approx(7.0, rel=1e-4)
    with pytest.raises(InputError, match="exactly one of z0_m and lidar_distance_m"):
        cm.force_from_image(img, cam, plume, projection_distance_m=F_PLANE)


@pytest.mark.slow
def test_resolution_2048_offset_02m():
    """Finer sensor, same criterion with a tighter bound on F_z (the threshold bias halves with the pixel)."""
    t, pose, plume = _seed()
    exact = beam_force(t, pose, plume, method="contour", contour="convex", projection_distance_m=F_PLANE).force_N
    cam = cm.Camera.framing(t, pose, pixels=(2048, 2048), offset_m=(0, 0.2, 0), fill=0.9)
    res = cm.force_from_image(cm.render(t, pose, cam), cam, plume, z0_m=7.0, projection_distance_m=F_PLANE)
    assert np.linalg.norm(res.force_N - exact) / np.linalg.norm(exact) < 0.01
    assert abs(res.force_N[2] / exact[2] - 1) < 2e-3


# -- noisy photos: speck removal, near-linear region building, the many-blobs warning ------------------------
def _noisy_seed_photo(N=512, sigma=0.15, seed=7):
    t, pose, plume = _seed()
    exact = beam_force(t, pose, plume, method="contour", contour="convex", projection_distance_m=F_PLANE).force_N
    cam = cm.Camera((N, N), 10e-6 * 1024 / N, 0.016, np.array([0.0, 0.2, 0.0]))  # the example's camera, scaled
    return cm.render(t, pose, cam, noise_sigma=sigma, seed=seed), cam, plume, exact


def test_noisy_photo_is_fast_and_gives_fz():
    """The seed's cylinder, 512 x 512, Gaussian noise sigma 0.15 (thousands of specks and holes at the level
    0.25, midway between the sky 0.03 and the unlit faces 0.45, each 1.5 sigma away): the pipeline takes
    well under a second (the old pairwise symmetric difference of every ring took minutes on such images)
    and leaves one blob with no hole.  F_z within 5e-3: the noise-free error at 512 px is 6e-4; noise adds
    a bias, since sky pixels next to the edge that cross the level (7 %) join the blob while the target's
    edge pixels lose as many only on the unlit side -- about 0.1 px x 1400 edge pixels / 77000 px = 1.5e-3
    (measured +1.2e-3) -- and a random part, about 0.3 px x sqrt(1400) / 77000 = 1.5e-4."""
    img, cam, plume, exact = _noisy_seed_photo()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no clipping (border specks are removed) and no many-blobs warning
        t0 = time.perf_counter()
        res = cm.force_from_image(img, cam, plume, z0_m=7.0, projection_distance_m=F_PLANE, threshold=0.25)
        elapsed = time.perf_counter() - t0
    assert elapsed < 10.0
    ic = res.contour
    assert ic.blobs == 1 and ic.holes == 0 and not ic.touches_border
    assert ic.dropped_blobs > 1000 and ic.filled_holes > 100  # there were specks to remove
    assert abs(res.force_N[2] / exact[2] - 1) < 5e-3


def test_many_blobs_warning_says_how_many_and_their_share():
    """With Otsu's level on the noisy photo (0.449: on the unlit faces' grey 0.45) the target falls apart into
    pieces bigger than specks: the warning names their number and the area they carry."""
    img, cam, plume, _ = _noisy_seed_photo(N=256)
    with pytest.warns(cm.ManyBlobsWarning, match=r"(\d+) separate blobs remain .* carry [0-9.]+ % of the contour's area"):
        ic = cm.extract_contour(img, cam, z0_m=7.0, projection_distance_m=F_PLANE, threshold="otsu")
    assert ic.blobs > cm.MANY_BLOBS


def test_speck_removal_leaves_the_main_contour_exactly():
    """A blurred square with hot pixels around it (one diagonal to the square's corner pixel) and a dark 3 x 3
    patch inside around a hot pixel: with specks under 10 px removed the sub-pixel contour is that of the clean
    image, point for point."""
    from scipy import ndimage

    clean = ndimage.gaussian_filter(_square_image(level=0.8, bg=0.05), 1.0)
    dirty = clean.copy()
    dirty[[5, 70, 20], [5, 50, 60]] = 0.9   # isolated hot pixels
    r, c = np.argwhere(clean > 0.4).max(axis=0)
    dirty[r + 1, c + 1] = 0.9               # diagonal to the last pixel above the level: its own 4-connected blob
    dirty[49:52, 19:22] = 0.0               # a dark 3 x 3 patch inside ...
    dirty[50, 20] = 0.9                     # ... around a hot pixel: a speck in a hole, both removed
    cam = _cam()
    a = cm.extract_contour(clean, cam, threshold=0.4, correct=False)
    b = cm.extract_contour(dirty, cam, threshold=0.4, correct=False, min_blob_area_px=10)
    assert b.dropped_blobs == 5 and b.filled_holes == 1 and b.blobs == 1 and b.holes == 0
    assert b.sensor.equals_exact(a.sensor, 0)
    with pytest.warns(cm.ManyBlobsWarning, match="6 separate blobs"):
        keep = cm.extract_contour(dirty, cam, threshold=0.4, correct=False, min_blob_area_px=0)
    assert keep.blobs == 6 and keep.holes == 1


def test_island_in_a_hole_is_a_separate_blob():
    """Even-odd nesting: a 30 x 30 square with a 16 x 16 hole holding a 6 x 6 island: two blobs, one hole,
    and the area of the three rings' alternating sum (each corner cut by 1/8 px^2)."""
    d = 1e-5
    g = _square_image(squares=((10, 40, 20, 50),), level=0.9)
    g[27:43, 17:33] = 0.0
    g[32:38, 22:28] = 0.9
    ic = cm.extract_contour(g, _cam(delta=d), threshold=0.5, correct=False, contour_source="binary",
                            projection_distance_m=0.01, min_blob_area_px=0)
    assert ic.blobs == 2 and ic.holes == 1
    assert ic.sensor.area == pytest.approx((900 - 0.5 - (256 - 0.5) + (36 - 0.5)) * d * d, rel=1e-12)


def test_auto_speck_size_scales_with_the_target():
    assert cm.resolve_min_area_px("auto", 400) == 2.0            # small targets: the 2-pixel floor
    assert cm.resolve_min_area_px("auto", 300_000) == pytest.approx(300.0)
    assert cm.resolve_min_area_px(7, 300_000) == 7.0
    with pytest.raises(InputError, match="camera.min_blob_area_px"):
        cm.resolve_min_area_px(-1, 10)
    with pytest.raises(InputError, match="camera.min_hole_area_px"):
        cm.extract_contour(_square_image(level=0.9), _cam(), threshold=0.5, correct=False, min_hole_area_px="big")


@pytest.mark.slow
def test_random_noise_image_finishes():
    """A photo of pure noise (uniform grey levels, 1024 x 1024): tens of thousands of blobs, done in seconds
    (measured 5 s; the old pairwise build ran for over ten minutes), with the many-blobs warning."""
    cam = cm.Camera((1024, 1024), 10e-6, 0.016, np.array([0.0, 0.2, 0.0]))
    g = np.random.default_rng(0).random((1024, 1024))
    t0 = time.perf_counter()
    with pytest.warns(cm.ManyBlobsWarning):
        warnings.simplefilter("ignore", cm.ContourClippedWarning)  # noise reaches the border too: expected
        cm.force_from_image(g, cam, Plume.seed001_example(), z0_m=7.0, projection_distance_m=F_PLANE)
    assert time.perf_counter() - t0 < 60


# -- the torque: a given centre of mass, or a labelled estimate -----------------------------------------------
def test_torque_with_a_given_centre_of_mass_and_the_estimate():
    """With the true centre of mass the torque is F x B (the contour method's force lines pass through the
    apex), so its relative error equals the lateral force's, exactly (B on the axis); the estimate on the
    centroid's line of sight is off by millimetres laterally, which at F_z = 0.071 N is more than the whole
    torque (4.6e-4 N m): its error exceeds 50 %."""
    t, pose, plume = _seed()
    ex = beam_force(t, pose, plume, method="contour", contour="convex", projection_distance_m=F_PLANE)
    cam = cm.Camera((512, 512), 20e-6, 0.016, np.array([0.0, 0.2, 0.0]))
    img = cm.render(t, pose, cam)
    given = cm.force_from_image(img, cam, plume, projection_distance_m=F_PLANE, center_of_mass_m=[0, 0, 7.0])
    assert not given.torque_is_estimate and given.z0_m == 7.0  # z0 from the centre of mass's depth
    assert np.allclose(given.torque_Nm, np.cross(given.force_N, [0, 0, 7.0]), rtol=0, atol=1e-15)
    e_T = np.linalg.norm(given.torque_Nm - ex.torque_Nm) / np.linalg.norm(ex.torque_Nm)
    e_xy = np.linalg.norm(given.force_N[:2] - ex.force_N[:2]) / np.linalg.norm(ex.force_N[:2])
    assert e_T == pytest.approx(e_xy, rel=1e-9)
    d = given.as_dict()
    assert d["torque_is_estimate"] is False and d["center_of_mass_m"] == [0.0, 0.0, 7.0]
    assert "center_of_mass_estimate_m" not in d
    est = cm.force_from_image(img, cam, plume, z0_m=7.0, projection_distance_m=F_PLANE)
    assert est.torque_is_estimate
    d = est.as_dict()
    assert d["torque_is_estimate"] is True and len(d["center_of_mass_estimate_m"]) == 3 and "center_of_mass_m" not in d
    assert np.linalg.norm(est.torque_Nm - ex.torque_Nm) / np.linalg.norm(ex.torque_Nm) > 0.5
    with pytest.raises(InputError, match="camera.center_of_mass_m"):
        cm.force_from_image(img, cam, plume, projection_distance_m=F_PLANE, center_of_mass_m=[0, 7.0])




@pytest.mark.parametrize("offset, mis, z", [((0, 0.2, 0), (0, 0, 0), 7.0), ((0.1, 0.3, 0), (0.5, -0.3, 0.2), 20.0)])
def test_cropped_render_is_the_full_render(offset, mis, z):
    """Rays only inside the projected bounding box (issue 16): every pixel outside it is background, so
    the photo must be the one of a ray through every pixel, bit for bit (same rays, same engine)."""
    cyl = cylinder(2.6, 2.2, 64)
    pose = Pose.from_krylov([0.0, 0.0, z], [0.0, 45.0, 45.0])
    cam = cm.Camera.framing(cyl, Pose.from_krylov([0.0, 0.0, 7.0], [0.0, 45.0, 45.0]), pixels=(96, 80),
                            focal_length_m=0.016, offset_m=offset, fill=0.8).with_(
                                misalignment_deg=np.array(mis, float))
    full = cm.render(cyl, pose, cam, crop=False, engine="triangle")
    crop = cm.render(cyl, pose, cam, engine="triangle")
    assert np.array_equal(full.grey, crop.grey) and np.array_equal(full.coverage, crop.coverage)
    assert crop.rays < full.rays  # the box leaves background pixels out (the test would be empty otherwise)
