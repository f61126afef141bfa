"""Kernels of the linearised relative motion (seed 000, eqs. (1)-(4))."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ionshepherd.constants import EARTH_ROTATION_RATE_RAD_S, MU_EARTH_M3_S2
from ionshepherd.errors import InputError
from ionshepherd.orbit import atmosphere as atm
from ionshepherd.orbit.atmosphere import density_function
from ionshepherd.orbit.kepler import FrameState, ReferenceOrbit, orbit_rates
from ionshepherd.orbit.relative import (
    BallisticBody,
    air_velocity,
    debris_air_velocity_m_s,
    differential_drag_acceleration_m_s2,
    drag_acceleration_m_s2,
    linearised_acceleration_m_s2,
    shepherd_air_velocity_m_s,
)

RE = 6371e3
MU = MU_EARTH_M3_S2


def test_orbit_rates_circular_equal_mean_motion():
    a = RE + 340e3
    fs = orbit_rates(a, 0.0, 1.234)
    n = math.sqrt(MU / a**3)
    assert fs.radius_m == pytest.approx(a, rel=1e-15)
    assert fs.omega_rad_s == pytest.approx(n, rel=1e-15)
    assert fs.k_s2 == pytest.approx(n * n, rel=1e-15)
    assert fs.omega_dot_rad_s2 == 0.0 and fs.radial_rate_m_s == 0.0


def test_orbit_rates_eccentric_match_finite_differences():
    """omega = nu', omega-dot = nu'' and r' from the conic, checked by differentiating Kepler's r(nu)."""
    a, e = 7000e3, 0.1
    orb = ReferenceOrbit(a, e)
    nu = 0.7
    fs = orb.frame_state(nu)
    p = a * (1 - e * e)
    # angular momentum h = r^2 nu' must be sqrt(mu p)
    assert fs.radius_m**2 * fs.omega_rad_s == pytest.approx(math.sqrt(MU * p), rel=1e-13)
    d = 1e-6
    w_plus, w_minus = orb.frame_state(nu + d).omega_rad_s, orb.frame_state(nu - d).omega_rad_s
    assert fs.omega_dot_rad_s2 == pytest.approx((w_plus - w_minus) / (2 * d) * fs.omega_rad_s, rel=1e-7)
    r_plus, r_minus = orb.frame_state(nu + d).radius_m, orb.frame_state(nu - d).radius_m
    assert fs.radial_rate_m_s == pytest.approx((r_plus - r_minus) / (2 * d) * fs.omega_rad_s, rel=1e-7)


def test_linearised_gravity_matches_exact_difference():
    """The -2kx of the corrected eq. (1): with no rotation terms the linear part is the gravity gradient."""
    a = RE + 340e3
    fs = orbit_rates(a, 0.0, 0.0)
    L = np.array([3.0, -20.0, 1.5])
    R = np.array([a, 0.0, 0.0])
    exact = -MU * (R + L) / np.linalg.norm(R + L) ** 3 + MU * R / a**3
    # the linearised equations in the rotating frame at rest: a = omega^2 (x, y, 0) + k (2x, -y, -z)
    lin = linearised_acceleration_m_s2(L, np.zeros(3), fs)
    centrifugal = fs.omega_rad_s**2 * np.array([L[0], L[1], 0.0])
    np.testing.assert_allclose(lin - centrifugal, exact, rtol=0, atol=np.linalg.norm(exact) * 1e-5)
    # the printed -kx would give half the radial gradient: check our radial term is 2 k x
    assert (lin - centrifugal)[0] == pytest.approx(2 * fs.k_s2 * L[0], rel=1e-15)


def test_air_velocity_agrees_with_inertial_computation_on_an_eccentric_orbit():
    """V_a^d = v_d - w_e K x R_d, worked out in an inertial frame, against the orbital-frame formula."""
    inc = math.radians(63.0)
    orb = ReferenceOrbit(RE + 400e3, 0.02, inc, argument_of_perigee_rad=0.4)
    nu = 1.1
    fs = orb.frame_state(nu)
    R, V = orb.inertial_state(nu)
    xh = R / np.linalg.norm(R)
    zh = np.cross(R, V) / np.linalg.norm(np.cross(R, V))
    yh = np.cross(zh, xh)
    C = np.array([xh, yh, zh])
    L = np.array([4.0, -25.0, 7.0])
    Ld = np.array([0.01, -0.02, 0.03])
    wf = np.array([0.0, 0.0, fs.omega_rad_s])
    Rd = R + C.T @ L
    Vd = V + C.T @ (Ld + np.cross(wf, L))
    K = np.array([0.0, 0.0, EARTH_ROTATION_RATE_RAD_S])
    expected_d = C @ (Vd - np.cross(K, Rd))
    expected_s = C @ (V - np.cross(K, R))
    got_d = debris_air_velocity_m_s(L, Ld, fs, inc)
    got_s = shepherd_air_velocity_m_s(fs, inc)
    np.testing.assert_allclose(got_d, expected_d, rtol=0, atol=1e-8)
    np.testing.assert_allclose(got_s, expected_s, rtol=0, atol=1e-8)
    # the float kernel (what the integrators call) gives the same vector as the array wrapper
    th = fs.latitude_argument_rad
    k = air_velocity(*L, *Ld, fs.radius_m, fs.radial_rate_m_s, fs.omega_rad_s, math.cos(th), math.sin(th),
                     math.cos(inc), math.sin(inc), EARTH_ROTATION_RATE_RAD_S)
    np.testing.assert_array_equal(np.array(k), got_d)  # the same arithmetic: bit for bit


def test_drag_opposes_air_velocity_and_scales_as_rho_v2_area_over_mass():
    # the drag law's structure, not its formula: antiparallel to V, linear in rho and in C_D S / m,
    # quadratic in |V| (Vallado, 4th ed., eq. 8-28; the magnitude itself is checked against Orekit's
    # IsotropicDrag in tests/orbit/test_orekit.py::test_drag_in_the_rotating_atmosphere)
    body = BallisticBody(500.0, 5.0, 2.3)
    V = np.array([0.0, 7700.0, 490.0])
    a = drag_acceleration_m_s2(1e-11, body, V)
    cos = np.dot(a, V) / (np.linalg.norm(a) * np.linalg.norm(V))
    assert cos == pytest.approx(-1.0, abs=1e-15)
    n = np.linalg.norm(a)
    assert np.linalg.norm(drag_acceleration_m_s2(3e-11, body, V)) == pytest.approx(3 * n, rel=1e-14)
    assert np.linalg.norm(drag_acceleration_m_s2(1e-11, body, 2 * V)) == pytest.approx(4 * n, rel=1e-14)
    assert np.linalg.norm(drag_acceleration_m_s2(1e-11, BallisticBody(1000.0, 10.0, 2.3), V)) == pytest.approx(n, rel=1e-14)


def test_differential_drag_vanishes_for_equal_ballistic_coefficients_at_the_shepherd():
    fs = orbit_rates(RE + 340e3, 0.0, 0.3)
    s = BallisticBody(500.0, 40.0)
    d = BallisticBody(1000.0, 80.0)
    rho = atm.ExponentialAtmosphere().density_kg_m3
    aD = differential_drag_acceleration_m_s2(np.zeros(3), np.zeros(3), fs, s, d, rho, RE, math.pi / 2)
    np.testing.assert_allclose(aD, 0.0, atol=1e-20)


def test_fast_density_matches_the_model():
    model = atm.ExponentialAtmosphere()
    f = density_function(model)
    for h in (0.0, 25e3, 339.9e3, 340e3, 350e3, 999e3, 1200e3):
        assert f(h) == pytest.approx(float(model.density_kg_m3(h)), rel=1e-14)
    with pytest.raises(InputError, match="altitude_m"):
        f(-1.0)
    g = density_function(lambda h: 2.0e-12)
    assert g(3e5) == 2.0e-12
    with pytest.raises(InputError, match="atmosphere"):
        density_function(42)


def test_bad_inputs_name_the_field():
    with pytest.raises(InputError, match="eccentricity"):
        ReferenceOrbit(7e6, 1.2)
    with pytest.raises(InputError, match="mass_kg"):
        BallisticBody(0.0, 1.0)
    with pytest.raises(InputError, match="altitude_m"):
        ReferenceOrbit.circular(-5.0, RE)


# --- air velocity -------------------------------------------------------------------------------

def _inertial_air_velocity(L, Ld, r, theta, inc, raan=0.3):
    """Independent check: build every vector in an inertial frame, subtract the air's velocity, and
    project on the orbital axes (circular orbit, frame rate n = sqrt(mu/r^3) about z)."""
    n = math.sqrt(MU / r**3)
    cO, sO, ci, si, ct, st = math.cos(raan), math.sin(raan), math.cos(inc), math.sin(inc), math.cos(theta), math.sin(theta)
    xh = np.array([cO * ct - sO * st * ci, sO * ct + cO * st * ci, st * si])
    yh = np.array([-cO * st - sO * ct * ci, -sO * st + cO * ct * ci, ct * si])
    zh = np.array([sO * si, -cO * si, ci])
    C = np.vstack([xh, yh, zh])  # rows: orbital axes in inertial coordinates
    R_s = r * xh
    v_s = r * n * yh
    w_frame = n * zh
    R_d = R_s + C.T @ L
    v_d = v_s + C.T @ Ld + np.cross(w_frame, C.T @ L)
    w_e = EARTH_ROTATION_RATE_RAD_S * np.array([0.0, 0.0, 1.0])
    va_s = C @ (v_s - np.cross(w_e, R_s))
    va_d = C @ (v_d - np.cross(w_e, R_d))
    return va_s, va_d, n


@pytest.mark.parametrize("theta, inc", [(0.0, math.pi / 2), (0.7, 1.2), (2.5, 0.4), (4.0, 1.7)])
def test_air_velocity_against_inertial_frame(theta, inc):
    r = 6711e3
    L = np.array([3.0, -40.0, 2.0])
    Ld = np.array([0.01, -0.02, 0.03])
    va_s, va_d, n = _inertial_air_velocity(L, Ld, r, theta, inc)
    fs = FrameState(r, 0.0, theta, n, 0.0, MU / r**3)
    ours_s = shepherd_air_velocity_m_s(fs, inc)
    ours_d = debris_air_velocity_m_s(L, Ld, fs, inc)
    # the inertial route loses ~1e-16 * 7.7 km/s per operation; 1e-8 m/s is far below any physics
    np.testing.assert_allclose(ours_s, va_s, atol=1e-8)
    np.testing.assert_allclose(ours_d, va_d, atol=1e-8)


def test_printed_sign_differs_only_in_the_y_z_term():
    r, n, theta, inc = 6711e3, 1.148e-3, 0.9, 1.3
    L, Ld = np.array([0.0, 0.0, 5.0]), np.zeros(3)
    fs = FrameState(r, 0.0, theta, n, 0.0, MU / r**3)
    derived = debris_air_velocity_m_s(L, Ld, fs, inc)
    printed = debris_air_velocity_m_s(L, Ld, fs, inc, as_printed=True)
    diff = derived - printed
    assert diff[0] == 0 and diff[2] == 0
    assert diff[1] == pytest.approx(2 * 5.0 * EARTH_ROTATION_RATE_RAD_S * math.sin(theta) * math.sin(inc))


def test_debris_at_the_shepherd_sees_the_shepherd_air_velocity():
    # seed 000 assumes V_a^d = V_a^s when L and L' are neglected (text before eq. (6))
    th = np.linspace(0, 2 * np.pi, 7)
    fs = FrameState(6711e3, 0.0, th, 1.148e-3, 0.0, MU / 6711e3**3)
    vs = shepherd_air_velocity_m_s(fs, 1.0)
    vd = debris_air_velocity_m_s(np.zeros((7, 3)), np.zeros((7, 3)), fs, 1.0)
    assert vs.shape == (7, 3)
    np.testing.assert_allclose(vs, vd, rtol=1e-15, atol=1e-12)  # same terms, other order


def test_polar_orbit_out_of_plane_air_speed_is_r_we_cos_theta():
    # seed 000: (V_a^s)_z,max = r w_e sin i, at i = 90 deg
    v = shepherd_air_velocity_m_s(FrameState(6711e3, 0.0, 0.0, 1.148e-3, 0.0, MU / 6711e3**3), math.pi / 2)
    assert v[2] == pytest.approx(6711e3 * EARTH_ROTATION_RATE_RAD_S, rel=1e-15)
    assert v[1] == pytest.approx(6711e3 * 1.148e-3, rel=1e-12)  # cos 90 deg ~ 6e-17
