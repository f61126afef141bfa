"""The threshold of the photo pipeline (seed 001, step 3.B.1): Otsu's level and the local contrast.

References: the true outline of the target (the exact contour force of the same pose, seed 001's
eqs. 9-14 on the projected silhouette) and the exact area of a pixel-covered square.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy import ndimage
from scipy.spatial.transform import Rotation

from ionshepherd.beam import camera as cm
from ionshepherd.beam.camera.threshold import local_contrast, sky_level
from ionshepherd.beam.force import beam_force
from ionshepherd.beam.plume import Plume
from ionshepherd.beam.projection import Pose
from ionshepherd.beam.targets import cylinder
from ionshepherd.errors import GeometryError

#: seed 001's plume (the one of examples/tumbling_loop.toml)
PLUME = Plume(ion_mass_kg=2.2e-25, density_m3=2.6e16, velocity_m_s=38000.0, radius_m=0.1,
              divergence_rad=np.radians(15.0), mach=50.0, profile_C=6.0)
#: the loop's 128 px camera (examples/tumbling_loop.toml at photo_pixels = 128)
CAMERA = cm.Camera((128, 128), 8e-5, 0.05, np.array([0.0, 0.2, 0.0]), np.zeros(3))
#: Two poses of the tumbling cylinder (2.6 m x 2.2 m, 64-gon) from that loop, whose photos show a
#: bright end cap beside a greyer side: three grey levels, where Otsu's single split falls between the faces.
THREE_LEVEL_POSES = {"photo 42": ((0.0001, -0.1035, 20.0004), (-0.8292, 1.5071, 0.2413)),
                     "photo 45": ((0.0003, -0.1138, 20.0063), (0.1559, -1.6657, 0.8665))}


def _photo_force_error(pose_key, threshold):
    pos, rotvec = THREE_LEVEL_POSES[pose_key]
    target = cylinder(2.6, 2.2, segments=64)
    pose = Pose(np.array(pos), Rotation.from_rotvec(rotvec).as_matrix())
    img = cm.render(target, pose, CAMERA, supersample=4, noise_sigma=0.02, seed=1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", cm.ImageContourWarning)
        got = np.asarray(cm.force_from_image(img, CAMERA, PLUME, z0_m=pos[2], center_of_mass_m=np.array(pos),
                                             threshold=threshold).force_N)
    exact = np.asarray(beam_force(target, pose, PLUME, method="contour", contour="convex").force_N)
    return float(np.linalg.norm(got - exact) / np.linalg.norm(exact))


@pytest.mark.parametrize("pose_key", list(THREE_LEVEL_POSES))
def test_local_contrast_keeps_the_greyer_face_that_otsu_drops(pose_key):
    """On these photos Otsu's level falls between the cap and the side: the side is taken for sky and
    the force comes out 30-38 % low (measured).  Cut at half the local contrast, the photo's force is
    within 1 % of the exact one: the error left is eq. 19's single depth and the 128 px sampling
    (0.2-0.85 % over the 46 photos of the loop)."""
    assert _photo_force_error(pose_key, "otsu") > 0.2
    assert _photo_force_error(pose_key, "local") < 0.01


def _disc(N=96, radius_px=30.3, centre=(47.2, 45.6), inside=0.8, sky=0.05, ss=16):
    """A disc's image with exact anti-aliasing (each pixel's coverage by ss x ss sub-samples)."""
    u = (np.arange(ss) + 0.5) / ss
    r, c = np.mgrid[0:N, 0:N]
    cov = np.zeros((N, N))
    for du in u:
        for dv in u:
            cov += ((c + du - 0.5 - centre[0]) ** 2 + (r + dv - 0.5 - centre[1]) ** 2 < radius_px ** 2)
    cov /= ss * ss
    return sky + (inside - sky) * cov, np.pi * radius_px ** 2


def test_on_a_one_level_target_local_contrast_is_half_coverage():
    """A uniform disc on the sky: the local contrast is the pixel coverage itself, so the contour at 0.5
    encloses the disc's area to the sub-pixel contour's own error (marching squares on a circle of
    30 px: 2e-4 of the area, the same as Otsu's level here, both at half contrast)."""
    g, area = _disc()
    cam = cm.Camera((96, 96), 1e-5, 0.01, np.zeros(3), np.zeros(3))
    for thr in ("otsu", "local"):
        c = cm.extract_contour(g, cam, threshold=thr, correct=False)
        assert c.sensor.area / 1e-10 == pytest.approx(area, rel=1e-3), thr


def test_on_a_two_level_target_each_edge_is_at_its_own_half_contrast():
    """Two half discs of grey 0.9 and 0.4 on a sky of 0.05: Otsu's one level puts the darker half's edge
    off its half contrast (or drops it); the local contrast finds both edges, and the area to 1e-3."""
    g, area = _disc(inside=0.9)
    g2, _ = _disc(inside=0.4)
    g[:, :47] = g2[:, :47]  # the left half darker
    cam = cm.Camera((96, 96), 1e-5, 0.01, np.zeros(3), np.zeros(3))
    local = cm.extract_contour(g, cam, threshold="local", correct=False)
    otsu = cm.extract_contour(g, cam, threshold="otsu", correct=False)
    assert local.sensor.area / 1e-10 == pytest.approx(area, rel=1e-3)
    assert abs(otsu.sensor.area / 1e-10 / area - 1) > 5e-3


def test_sky_level_and_its_noise():
    """The sky's level and noise from the frame: a noisy sky of 0.03 +- 0.02 around a bright target
    (the median and the MAD's sigma of 2000 frame pixels: a few per cent of sigma)."""
    rng = np.random.default_rng(3)
    g, _ = _disc(N=500, radius_px=150, centre=(250, 250), inside=0.8, sky=0.03, ss=2)
    g = g + rng.normal(0.0, 0.02, g.shape)
    b, sigma = sky_level(g)
    assert b == pytest.approx(0.03, abs=2e-3)
    assert sigma == pytest.approx(0.02, rel=0.08)


def test_a_blurred_edge_is_cut_where_otsu_cuts_a_one_level_target():
    """On one face, blurred (sigma 1.5 px), local contrast and Otsu's half contrast agree to a tenth of
    a pixel along the outline (the blur is symmetric about the half level)."""
    g, _ = _disc()
    g = ndimage.gaussian_filter(g, 1.5)
    cam = cm.Camera((96, 96), 1e-5, 0.01, np.zeros(3), np.zeros(3))
    a = cm.extract_contour(g, cam, threshold="local", correct=False).sensor
    b = cm.extract_contour(g, cam, threshold="otsu", correct=False).sensor
    assert a.symmetric_difference(b).area / (a.length * 1e-5) < 0.1


def test_no_target_in_the_sky():
    """A uniform image is refused; sky noise alone gives no target (nothing stands 5 sigma out of the
    median-filtered sky) or, at worst, specks that the pipeline reports (ManyBlobsWarning), never a
    silent contour."""
    with pytest.raises(GeometryError, match="uniform"):
        local_contrast(np.full((8, 8), 0.2))
    rng = np.random.default_rng(0)
    g = np.clip(0.03 + rng.normal(0.0, 0.01, (64, 64)), 0, 1)
    cam = cm.Camera((64, 64), 1e-5, 0.01, np.zeros(3), np.zeros(3))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", cm.ContourClippedWarning)  # the noise reaches the border
        warnings.simplefilter("error", cm.ManyBlobsWarning)
        with pytest.raises((GeometryError, cm.ManyBlobsWarning)):
            cm.extract_contour(g, cam, threshold="local", correct=False)


def test_local_contrast_on_the_noisy_photo_where_otsu_breaks_the_target():
    """docs/camera.md's noisy photo (sigma 0.15, 512 px): Otsu's level lands on the unlit faces (F_z
    -6.8 %, 19 blobs); cut at half the local contrast the target stays one blob and F_z is within
    5e-3 (the bound of the fixed level 0.25 that the page recommended for it; measured -9e-4)."""
    from tests.beam.test_camera import F_PLANE, _noisy_seed_photo

    img, cam, plume, exact = _noisy_seed_photo()
    with warnings.catch_warnings():
        warnings.simplefilter("error", cm.ImageContourWarning)
        res = cm.force_from_image(img, cam, plume, z0_m=7.0, projection_distance_m=F_PLANE, threshold="local")
    assert res.contour.blobs == 1
    assert abs(res.force_N[2] / exact[2] - 1) < 5e-3


def test_median3_is_scipys_median_filter_value_for_value():
    """The median-of-9 network gives scipy.ndimage.median_filter(size=3)'s values exactly (edges
    reflected), ties included: a median is one of the nine values, so there is no rounding to allow."""
    rng = np.random.default_rng(7)
    from ionshepherd.beam.camera.threshold import median3

    for shape in ((3, 3), (4, 9), (64, 37)):
        g = rng.random(shape)
        for img in (g, np.round(g * 3) / 3):
            np.testing.assert_array_equal(median3(img), ndimage.median_filter(img, size=3))
