"""The plume model (seed 001, eqs. 3-7)."""

import math

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

from ionshepherd.beam.plume import Plume, flux_fraction_from_profile_C, profile_C_from_flux_fraction
from ionshepherd.errors import InputError


@pytest.fixture
def seed_plume():
    return Plume.seed001_example()


def test_profile_constant_and_flux_fraction_are_inverse():
    # 1 - exp(-C/2): C = 6 puts 95.02 % inside the cone, C = 3 only 77.7 % (the seed's inconsistency)
    assert flux_fraction_from_profile_C(6.0) == pytest.approx(1 - math.exp(-3.0), rel=1e-15)
    assert flux_fraction_from_profile_C(3.0) == pytest.approx(0.7769, abs=1e-4)
    for ff in (0.5, 0.9, 0.95, 0.999):
        assert flux_fraction_from_profile_C(profile_C_from_flux_fraction(ff)) == pytest.approx(ff, rel=1e-14)


def test_similarity_closed_form_matches_ode_integration():
    # the closed form (Dawson's integral) against a tight numerical solution of h' = sqrt(t^2 + k ln h);
    # 1e-9 is the ODE solver's own accuracy at rtol=1e-12 over this range
    for mach in (10.0, 20.0, 50.0):
        p = Plume.seed001_example("self-similar")
        p = Plume(p.ion_mass_kg, p.density_m3, p.velocity_m_s, p.radius_m, p.divergence_rad, mach, p.profile_C,
                  "self-similar")
        k = 2 * p.profile_C / mach**2
        t = p.tan_divergence
        zt = np.linspace(0, 300, 31)
        sol = solve_ivp(lambda z, h: np.sqrt(t * t + k * np.log(h)), (0, 300), [1.0], t_eval=zt, rtol=1e-12, atol=1e-14)
        h = p.similarity(p.far_field_start_m + zt * p.radius_m)
        np.testing.assert_allclose(h, sol.y[0], rtol=1e-9)


def test_self_similar_tends_to_cone_for_large_mach(seed_plume):
    # at M0 = 1e6 the ln h term is 1e-11 of tan^2 a0: the two models agree to ~1e-10 over 30 m
    z = np.linspace(1.0, 30.0, 30)
    fast = Plume(**{**seed_plume.__dict__, "mach": 1e6, "model": "self-similar"})
    np.testing.assert_allclose(fast.similarity(z), seed_plume.similarity(z), rtol=1e-8)
    inf = Plume(**{**seed_plume.__dict__, "mach": math.inf, "model": "self-similar"})
    np.testing.assert_allclose(inf.similarity(z), seed_plume.similarity(z), rtol=1e-14)


def test_conical_velocity_is_radial_from_apex(seed_plume):
    # eq. 7: u_r = u0 r / z, so the velocity points away from the apex
    r = np.array([0.0, 0.5, 1.0, 2.0])
    z = np.array([3.0, 5.0, 7.0, 9.0])
    u_r, u_z = seed_plume.velocity_at(r, z)
    np.testing.assert_allclose(u_r / u_z, r / z, rtol=1e-14)


@pytest.mark.parametrize("model", ["conical", "self-similar"])
@pytest.mark.parametrize("z", [2.0, 7.0, 25.0])
def test_momentum_flux_through_any_plane_is_the_beam_thrust(seed_plume, model, z):
    # int m n u_z^2 2 pi r dr over a plane equals 2 pi m n0 u0^2 R0^2 / C at every z (quadrature to 1e-10)
    p = seed_plume.with_model(model)
    val, _ = quad(lambda r: p.ion_mass_kg * p.density_m3_at(r, z) * p.velocity_m_s**2 * 2 * math.pi * r,
                  0, np.inf, epsabs=0, epsrel=1e-12, limit=200)
    assert val == pytest.approx(p.momentum_flux_N, rel=1e-10)


def test_flux_share_in_divergence_cone_is_flux_fraction(seed_plume):
    assert seed_plume.flux_fraction_in_cone(seed_plume.divergence_rad) == pytest.approx(seed_plume.flux_fraction, rel=1e-14)
    z = 7.0
    share = seed_plume.flux_fraction_within(z * seed_plume.tan_divergence, z)
    assert share == pytest.approx(seed_plume.flux_fraction, rel=1e-14)


def test_self_similar_spreads_more_than_the_cone(seed_plume):
    # with finite M0 the ln h term widens the beam: less flux inside the initial cone far away
    ss = seed_plume.with_model("self-similar")
    assert ss.flux_fraction_in_cone(seed_plume.divergence_rad, z_m=30.0) < seed_plume.flux_fraction


@pytest.mark.parametrize("field,value", [
    ("density_m3", -1.0), ("density_m3", float("nan")), ("radius_m", 0.0), ("divergence_rad", 2.0),
    ("mach", -5.0), ("profile_C", 0.0), ("model", "gaussian"),
])
def test_bad_plume_parameters_are_refused(seed_plume, field, value):
    kw = {**seed_plume.__dict__, field: value}
    with pytest.raises(InputError, match=f"plume.{field}"):
        Plume(**kw)


def test_before_far_field_is_nan(seed_plume):
    ss = seed_plume.with_model("self-similar")
    assert np.isnan(ss.similarity(0.5 * ss.far_field_start_m))
