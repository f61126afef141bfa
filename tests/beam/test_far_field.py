"""Numbers that are numbers (issue 12): the far field without cancellation, the point-target limit,
the share within [0, 1], the near field refused, non-finite results refused, render refusing what
force refuses.

The point-target limit follows from eq. 13: on the plane ``z = f`` the density is
``N exp(-a r^2)``, ``N = n0 R0^2 / (f^2 tan^2 a0)``, ``a = C / (2 f^2 tan^2 a0)``; a flat face of
area ``A`` normal to the axis at distance ``z`` projects to area ``A f^2 / z^2`` within ``r_max``
of the axis, so ``A f^2/z^2 N exp(-a r_max^2) <= I_z <= A f^2/z^2 N`` and
``F_z = m u0^2 I_z -> m u0^2 n0 R0^2 A / (z^2 tan^2 a0) = m u0^2 n(0, z) A`` (``n(0, z)`` of eq. 3 in
the cone, ``h = z tan a0 / R0``).  To first order ``F_z / (m u0^2 n(0, z) A) = 1 - a <r^2>``.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
import shapely

from ionshepherd.beam.camera import Camera, render
from ionshepherd.beam.force import beam_force, beam_force_batch
from ionshepherd.beam.force import contour as cn
from ionshepherd.beam.force.projected import NearFieldWarning, force_from_contour
from ionshepherd.beam.force.result import ForceResult, clip_share
from ionshepherd.beam.plume import Plume
from ionshepherd.beam.projection import Pose
from ionshepherd.beam.targets import box, cylinder
from ionshepherd.cli import main
from ionshepherd.errors import GeometryError, InputError

PLUME = Plume.seed001_example()
F_PLANE = 0.2  # the seed's projection distance, m
SIZE = (1.0, 2.0, 0.5)  # box edges along x, y, z, m
BOX = box(list(SIZE))
DISTANCES = [1e3, 1e4, 1e6, 1e8, 1e10, 1e11, 1e12]


def point_limit_N(z_face_m: float, area_m2: float) -> float:
    """``m u0^2 n(0, z) A`` (eq. 13's limit for a small face normal to the axis)."""
    return PLUME.ion_mass_kg * PLUME.velocity_m_s**2 * float(PLUME.density_m3_at(0.0, z_face_m)) * area_m2


def exponent(r_m: float, z_m: float) -> float:
    """``a r_p^2`` on the plane for a point at radius ``r_m`` and distance ``z_m`` (scale-free)."""
    return PLUME.profile_C / (2.0 * PLUME.tan_divergence**2) * (r_m / z_m) ** 2


@pytest.mark.parametrize("z", DISTANCES)
def test_point_target_limit_on_the_axis(z):
    # before the fix F_z went wrong from 1e8 m on and negative beyond (cancellation of dtheta - 2 pi T)
    r = beam_force(BOX, Pose([0.0, 0.0, z], np.eye(3)), PLUME, projection_distance_m=F_PLANE)
    zn = z - SIZE[2] / 2  # the near face carries the projection
    lim = point_limit_N(zn, SIZE[0] * SIZE[1])
    x_max = exponent(math.hypot(SIZE[0], SIZE[1]) / 2, zn)
    x_mean = exponent(math.sqrt((SIZE[0] ** 2 + SIZE[1] ** 2) / 12), zn)  # a <r^2> over the face
    Fz = r.force_N[2]
    assert Fz > 0 and 0 < r.intercepted_fraction <= 1
    # the rigorous bounds (1e-14: rounding of a handful of operations)
    assert lim * math.exp(-x_max) * (1 - 1e-14) <= Fz <= lim * (1 + 1e-14)
    # and the first-order form, to second order in the exponent (+ rounding)
    assert abs(Fz / lim - (1 - x_mean)) <= x_max**2 / 2 + 1e-14
    # the axis: no lateral force beyond rounding of the symmetric contour (relative to F_z)
    assert np.all(np.abs(r.force_N[:2]) <= 1e-12 * Fz)


def test_share_falls_as_the_inverse_square():
    # far away the share is A / (pi z^2 tan^2 a0 / (C/2)) exactly to 1/z^2: z^2 share is constant
    zs = np.array([1e6, 1e8, 1e10, 1e12])
    shares = [beam_force(BOX, Pose([0.0, 0.0, z], np.eye(3)), PLUME).intercepted_fraction for z in zs]
    k = np.array(shares) * (zs - SIZE[2] / 2) ** 2
    np.testing.assert_allclose(k, k[0], rtol=1e-10)  # 1e-10: the a <r^2> term at 1e6 m is 2e-11


@pytest.mark.parametrize("z", [1e4, 1e8, 1e12])
def test_far_off_axis_target_gets_the_density_at_its_direction(z):
    # a small contour at angle atan(0.1) (inside the 15 deg cone): F = m u0^2 N exp(-a rho^2) A_p [rho/f, 1]
    pose = Pose([0.1 * z, 0.0, z], np.eye(3))
    r = beam_force(BOX, pose, PLUME, projection_distance_m=F_PLANE)
    N, a = PLUME.plane_constants(F_PLANE)
    k = PLUME.ion_mass_kg * PLUME.velocity_m_s**2 * N
    c = r.contour.centroid
    expect = k * math.exp(-a * (c.x**2 + c.y**2)) * r.contour.area
    # at 1e12 m the vertices themselves carry 1e-16 z / 1 m ~ 1e-4 of rounding: they, not the
    # integral, set the tolerance; the contour's area comes from the same vertices
    assert r.force_N[2] > 0
    assert r.force_N[2] == pytest.approx(expect, rel=1e-6)
    assert r.force_N[0] / r.force_N[2] == pytest.approx(c.x / F_PLANE, rel=1e-6)  # line of action
    np.testing.assert_allclose(r.torque_Nm, np.cross(r.force_N, pose.position_m), rtol=1e-12, atol=0)


def test_batch_agrees_with_single_poses_far_away():
    zs = np.array([1e3, 1e7, 1e11])
    B = np.stack([0.05 * zs, -0.02 * zs, zs], axis=1)
    R = np.repeat(np.eye(3)[None], len(zs), axis=0)
    batch = beam_force_batch(BOX, B, R, PLUME, projection_distance_m=F_PLANE)
    for i in range(len(zs)):
        one = beam_force(BOX, Pose(B[i], R[i]), PLUME, projection_distance_m=F_PLANE)
        np.testing.assert_allclose(batch.force_N[i], one.force_N, rtol=1e-12)  # the same sums, other order


@pytest.mark.parametrize("scale", [0.3, 0.6, 1.0])
def test_quadrature_and_closed_form_agree_at_the_regime_boundary(scale):
    # a hexagon whose Gaussian exponent change a L (2 rho + L) is near SMALL_CONTOUR_EXPONENT (0.5):
    # the two evaluations (Gauss on the own fan, Owen's T on the axis fan) must agree closely there
    a = 1.0
    ang = np.linspace(0, 2 * np.pi, 7)[:-1]
    P = np.c_[0.2 + scale * 0.4 * np.cos(ang), 0.1 + scale * 0.4 * np.sin(ang)]
    Q = np.roll(P, -1, axis=0)
    C = np.repeat(P.mean(axis=0)[None], len(P), axis=0)
    qz, qx, qy = (v.sum() for v in cn._fan_quadrature(P, Q, C, a))
    ez, ex, ey = (v.sum() for v in cn.edge_integrals(P, Q, a))
    # 1e-12: both are exact to rounding at exponent 0.2-0.7 (the Gauss rule's error ~ 0.7^16/16!)
    np.testing.assert_allclose([qx, qy, qz], [ex, ey, ez], rtol=1e-12)


def test_truncated_far_target_inside_and_outside_the_cone():
    # on the axis far away the contour lies inside the divergence circle: truncation changes nothing
    pose = Pose([0.0, 0.0, 1e9], np.eye(3))
    full = beam_force(BOX, pose, PLUME)
    cut = beam_force(BOX, pose, PLUME, truncate_at_divergence=True)
    np.testing.assert_allclose(cut.force_N, full.force_N, rtol=1e-13)
    # at 27 deg from the axis (outside the 15 deg cone) a truncated beam has no ions: exactly nothing
    out = Pose([0.5e9, 0.0, 1e9], np.eye(3))
    assert beam_force(BOX, out, PLUME, truncate_at_divergence=True).intercepted_fraction == 0.0
    assert beam_force(BOX, out, PLUME).force_N[2] > 0


def test_axis_on_the_contour_boundary():
    # the axis exactly on an edge: the fan's angles do not close to a multiple of 2 pi, and must not
    # be snapped to one (half the Gaussian near the axis would be lost); a square with the axis at
    # the middle of its left edge holds, by symmetry, half of the square [-s, s]^2's moment
    s = 0.05
    half = shapely.box(0.0, -s, s, s)
    full = shapely.box(-s, -s, s, s)
    Fh = force_from_contour(half, PLUME, [0, 0, 1.0], projection_distance_m=1.0).force_N[2]
    Ff = force_from_contour(full, PLUME, [0, 0, 1.0], projection_distance_m=1.0).force_N[2]
    assert Fh == pytest.approx(Ff / 2, rel=1e-13)


# --- the share within [0, 1] and the near field ---------------------------------------------------


def test_clip_share_clips_only_round_off():
    assert clip_share(1.0000000000000002) == 1.0
    assert clip_share(-1e-17) == 0.0
    assert clip_share(1.0 + 1e-9) == 1.0 + 1e-9  # a real excess is not hidden
    np.testing.assert_array_equal(clip_share(np.array([0.5, 1 + 2e-16])), [0.5, 1.0])


def test_a_target_covering_the_whole_beam_gets_at_most_one():
    # a 400 m plate-like box 250 m away (far field) intercepts all but exp(-a r^2) ~ 0 of the beam
    r = beam_force(box([400.0, 400.0, 1.0]), Pose([0.0, 0.0, 250.0], np.eye(3)), PLUME)
    assert r.intercepted_fraction <= 1.0
    assert r.intercepted_fraction == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("method", ["contour", "grid"])
def test_near_field_is_refused_with_the_distance(method):
    # the seed's cylinder at 1.9 m reaches to z_T = 0.297 m, in front of R0 / tan a0 = 0.373 m
    tg = cylinder(2.6, 2.2, 64)
    pose = Pose.from_krylov([0.0, 0.0, 1.9], [0.0, 45.0, 45.0])
    with pytest.raises(InputError) as exc:
        beam_force(tg, pose, PLUME, method=method)
    assert exc.value.field == "pose.position_m"
    assert "near field" in exc.value.problem and "0.3732" in exc.value.problem
    with pytest.warns(NearFieldWarning, match="near field"):
        r = beam_force(tg, pose, PLUME, method=method, allow_near_field=True)
    assert 0.0 <= r.intercepted_fraction <= 1.0


def test_near_field_in_a_batch_names_the_pose():
    B = np.array([[0.0, 0.0, 7.0], [0.0, 0.0, 0.5]])
    R = np.repeat(np.eye(3)[None], 2, axis=0)
    with pytest.raises(InputError, match="pose 1 of 2") as exc:
        beam_force_batch(BOX, B, R, PLUME)
    assert exc.value.field == "pose.position_m"
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = beam_force_batch(BOX, B, R, PLUME, allow_near_field=True)
    assert any(issubclass(w.category, NearFieldWarning) for w in caught)
    assert np.all(res.intercepted_fraction <= 1.0)


def test_the_far_field_is_not_refused():
    # the nearest point just beyond R0 / tan a0 passes without a word
    z0 = PLUME.far_field_start_m
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        beam_force(BOX, Pose([0.0, 0.0, z0 + SIZE[2] / 2 + 1e-6], np.eye(3)), PLUME)


# --- non-finite results ----------------------------------------------------------------------------


@pytest.mark.parametrize("key, value", [("radius_m", 1e-300), ("velocity_m_s", 1e200), ("density_m3", 1e-320)])
def test_an_unrepresentable_thrust_names_the_constant(key, value):
    # radius_m = 1e-300 made the thrust 0.0 and the share 0/0 = NaN with exit 0 before
    kw = {k: getattr(PLUME, k) for k in ("ion_mass_kg", "density_m3", "velocity_m_s", "radius_m",
                                         "divergence_rad", "mach", "profile_C")}
    kw[key] = value
    with pytest.raises(InputError) as exc:
        beam_force(BOX, Pose([0, 0, 7.0], np.eye(3)), Plume(**kw))
    assert exc.value.field == f"beam.{key}"


def test_an_extreme_projection_distance_is_refused_not_nan():
    with pytest.raises(InputError) as exc:
        beam_force(BOX, Pose([0, 0, 7.0], np.eye(3)), PLUME, projection_distance_m=1e-160)
    assert exc.value.field == "beam.projection_distance_m"
    # a merely unusual one gives the same force (the model is scale-free)
    a = beam_force(BOX, Pose([0, 0, 7.0], np.eye(3)), PLUME, projection_distance_m=1e-60).force_N
    b = beam_force(BOX, Pose([0, 0, 7.0], np.eye(3)), PLUME, projection_distance_m=1.0).force_N
    np.testing.assert_allclose(a, b, rtol=1e-12)


def test_a_force_result_never_holds_nan():
    with pytest.raises(InputError, match="not a finite number"):
        ForceResult(np.array([0.0, np.nan, 1.0]), np.zeros(3), 0.1, "contour", None, 1.0)


def test_force_command_refuses_radius_1e_300(capsys, tmp_path, examples_dir):
    text = (examples_dir / "seed001_cylinder.toml").read_text().replace("radius_m = 0.1", "radius_m = 1e-300")
    p = tmp_path / "tiny.toml"
    p.write_text(text)
    before = sorted(tmp_path.iterdir())
    assert main(["force", str(p), "--json"]) == 2
    out = capsys.readouterr()
    assert out.out == ""  # no JSON with a NaN (nor a null) in it
    lines = out.err.strip().splitlines()
    assert len(lines) == 1 and "[beam] radius_m" in lines[0] and str(p) in lines[0]
    assert sorted(tmp_path.iterdir()) == before


def test_force_command_refuses_the_near_field(capsys, tmp_path, examples_dir):
    text = (examples_dir / "seed001_cylinder.toml").read_text().replace("[0.0, 0.0, 7.0]", "[0.0, 0.0, 1.9]")
    p = tmp_path / "near.toml"
    p.write_text(text)
    assert main(["force", str(p)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "[pose] position_m" in lines[0] and "near field" in lines[0]


# --- render refuses what force refuses -------------------------------------------------------------


def test_render_refuses_a_target_behind_the_thruster():
    cam = Camera((64, 48), 1e-5, 0.01)
    pose = Pose([0.0, 0.0, -7.0], np.eye(3))
    with pytest.raises(GeometryError) as exc:
        render(BOX, pose, cam)
    assert exc.value.field == "pose.position_m" and "behind the cone apex" in exc.value.problem
    with pytest.raises(GeometryError) as exc2:
        beam_force(BOX, pose, PLUME)
    assert exc2.value.field == exc.value.field and exc2.value.problem == exc.value.problem


def test_render_command_refuses_a_target_behind_the_thruster(capsys, tmp_path, examples_dir):
    text = (examples_dir / "seed001_camera.toml").read_text().replace("position_m = [0.0, 0.0, 7.0]",
                                                                      "position_m = [0.0, 0.0, -7.0]")
    assert "-7.0" in text
    p = tmp_path / "behind.toml"
    p.write_text(text)
    png = tmp_path / "photo.png"
    assert main(["render", str(p), "--out", str(png)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "[pose] position_m" in lines[0] and "behind" in lines[0]
    assert not png.exists()  # no blank photo


def test_the_surface_method_refuses_the_near_field_as_the_projection_methods_do():
    # a 0.2 m box at 0.3 m: its nearest face at 0.2 m, in front of R0 / tan a0 = 0.373 m (seed 001's plume)
    import warnings

    from ionshepherd.beam.force import beam_force
    from ionshepherd.beam.plume import Plume
    from ionshepherd.beam.projection import Pose
    from ionshepherd.beam.force.projected import NearFieldWarning
    from ionshepherd.beam.targets import box
    from ionshepherd.errors import InputError

    plume, tg, pose = Plume.seed001_example(), box([0.2, 0.2, 0.2]), Pose.from_krylov([0, 0, 0.3], [0, 0, 0])
    for method in ("surface", "contour"):
        with pytest.raises(InputError, match="near field"):
            beam_force(tg, pose, plume, method=method)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            r = beam_force(tg, pose, plume, method=method, allow_near_field=True)
        assert any(issubclass(w.category, NearFieldWarning) for w in caught)
        assert 0.99 < r.intercepted_fraction <= 1.0  # the box covers the whole beam there
