"""Tests of the de-orbit campaign (ionshepherd.mission.campaign).

Reference case: Bombardelli & Pelaez, "Ion Beam Shepherd for Contactless Space Debris Removal",
J. Guidance, Control and Dynamics 34(3), 916-920 (2011): 5 t debris, 1000 -> 300 km, 100 mN beam with
70 % reaching the debris, no drag, shepherd of 300 kg; published Delta-v 375.6 m/s, 310.5 days,
compensation thrust 104.2 mN.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ionshepherd.errors import InputError
from ionshepherd.mission import budget
from ionshepherd.mission.budget import Body, BudgetCase, BudgetConstants
from ionshepherd.mission.campaign import (
    CampaignCase,
    CampaignState,
    averaged_rates,
    compensation_force_N,
    edelbaum_delta_v_m_s,
    initial_state,
    run_campaign,
    run_windows,
    with_changes,
)
from ionshepherd.beam.force.table import build_force_table, constant_force_table
from ionshepherd.frames import matrix_from_quat, quat_from_matrix
from ionshepherd.orbit.ephemeris import in_cylindrical_shadow, sun_direction_eci


def bombardelli_case(**kw) -> CampaignCase:
    bc = BudgetCase(shepherd=Body(300.0, 3.0, 2.2), debris=Body(5000.0, 15.0, 2.2), main_thrust_N=0.1,
                    compensator_area_m2=0.0, start_altitude_m=1000e3, end_altitude_m=300e3, descent_rate_m_s=1.0,
                    inclination_rad=math.radians(98.0), compensation_isp_s=3000.0, constants=BudgetConstants())
    return CampaignCase(bc, beam_efficiency=0.7, drag=kw.pop("drag", False), **kw)


def seed000_case(**kw) -> CampaignCase:
    bc = BudgetCase(shepherd=Body(500.0, 5.0, 2.3), debris=Body(1575.0, 7.34, 2.3), main_thrust_N=0.031,
                    compensator_area_m2=100.0, start_altitude_m=kw.pop("start_m", 640e3),
                    end_altitude_m=kw.pop("end_m", 340e3), descent_rate_m_s=3e3 / 86400,
                    inclination_rad=math.pi / 2, compensation_isp_s=3400.0, constants=BudgetConstants.seed000(),
                    air_velocity="seed")
    return CampaignCase(bc, beam_efficiency=1.0, main_isp_s=3400.0, **kw)


@pytest.fixture(scope="module")
def reference():
    return run_campaign(bombardelli_case())


def test_bombardelli_delta_v(reference):
    # Bombardelli & Pelaez (2011), reference case: Delta-v = 375.6 m/s
    assert reference.status == "final altitude reached"
    assert reference.delta_v_m_s == pytest.approx(375.6, rel=1e-3)
    # ... and it is the Edelbaum circular-spiral value, to integration accuracy
    R, mu = 6378.137e3, 3.986004418e14
    assert reference.delta_v_m_s == pytest.approx(edelbaum_delta_v_m_s(R + 1000e3, R + 300e3, mu), rel=1e-8)


def test_bombardelli_duration(reference):
    # Bombardelli & Pelaez (2011): 310.5 days
    assert reference.duration_s / 86400 == pytest.approx(310.5, rel=1e-3)
    assert reference.final_altitude_m == pytest.approx(300e3, abs=1.0)


def test_bombardelli_compensation_thrust(reference):
    # Bombardelli & Pelaez (2011): compensation thruster 104.2 mN = T (1 + eta m_s / m_d)
    assert compensation_force_N(0.1, 300.0, 5000.0, beam_force_N=0.7 * 0.1) == pytest.approx(0.1042, rel=1e-12)
    assert reference.summary()["compensator"]["max_compensation_thrust_N"] == pytest.approx(0.1042, rel=1e-3)
    # the shepherd's impulses: beam T * t, compensation 104.2 mN * t
    t = reference.duration_s
    assert reference.impulse_Ns["main"] == pytest.approx(0.1 * t, rel=1e-9)
    assert reference.impulse_Ns["compensation"] == pytest.approx(0.1042 * t, rel=1e-9)
    assert reference.impulse_Ns["control"] == pytest.approx(0.0, abs=1e-9)


def test_compensation_force_is_seed000s_at_full_transfer():
    # seed 000 prints F_c = T_ep (1 + m_s/m_d) - F_a,y^s + (m_s/m_d) F_a,y^d (text before figure 2); the
    # kernel is written T + (m_s/m_d)(F_b + D_d) - D_s, which reduces to it when the beam passes all of T
    fs, fd, T, ms, md = 3e-3, 5e-3, 0.031, 500.0, 1575.0
    printed = T * (1 + ms / md) - fs + (ms / md) * fd
    assert compensation_force_N(T, ms, md, fs, fd) == pytest.approx(printed, rel=1e-14)
    assert compensation_force_N(T, ms, md, fs, fd, beam_force_N=T) == compensation_force_N(T, ms, md, fs, fd)


def test_drag_shortens_the_campaign():
    base = run_campaign(bombardelli_case())
    drag = run_campaign(bombardelli_case(drag=True))
    assert drag.duration_s < base.duration_s
    assert drag.summary()["delta_v_drag_m_s"] > 0
    # the beam's Delta-v falls by what drag gives instead
    assert drag.delta_v_m_s + drag.summary()["delta_v_drag_m_s"] == pytest.approx(base.delta_v_m_s, rel=0.02)


def test_averaged_resume_is_bit_for_bit():
    case = seed000_case()
    full = run_campaign(case)
    part = run_campaign(case, max_segments=7)
    assert not part.complete
    state = CampaignState.from_arrays(part.state.to_arrays())  # through the checkpoint representation
    rest = run_campaign(case, state=state)
    assert rest.complete
    for k in full.history:
        np.testing.assert_array_equal(full.history[k], rest.history[k], err_msg=k)


def test_resolved_resume_is_bit_for_bit():
    case = seed000_case(start_m=400e3, end_m=340e3, segment_s=3000.0, max_duration_s=9000.0)
    full = run_campaign(case, mode="resolved")
    part = run_campaign(case, mode="resolved", max_segments=1)
    rest = run_campaign(case, mode="resolved", state=CampaignState.from_arrays(part.state.to_arrays()))
    assert full.status == rest.status == "stopped: max_duration_s reached before the end altitude"
    assert not full.complete and not rest.complete and not full.paused
    for k in full.history:
        np.testing.assert_array_equal(full.history[k], rest.history[k], err_msg=k)


def test_resume_refuses_other_mode():
    case = seed000_case()
    part = run_campaign(case, max_segments=1)
    with pytest.raises(InputError, match="mode"):
        run_campaign(case, mode="resolved", state=part.state)


def test_averaged_matches_resolved_window():
    # half a day at 600 km: descent rate and thruster use of both fidelities agree
    case = seed000_case(segment_s=21600.0)
    (w,) = run_windows(case, [600e3], 0.5 * 86400)
    d = w.relative_differences()
    assert abs(d["descent_rate_m_s"]) < 1e-4
    assert abs(d["compensation_thrust_N"]) < 1e-4
    assert abs(d["main_thrust_N"]) < 1e-9
    assert np.all(w.offset_max_m < 0.5)  # the controls hold the pair within seed 000's 0.5 m


def test_averaged_out_of_plane_control_matches_seed000_formula():
    # the averaged model's z-control force is m_s |Phi cos u| averaged: 2 m_s Phi / pi (seed 000 eq. 12)
    case = seed000_case()
    y = initial_state(case, "averaged", altitude_m=400e3)
    n = averaged_rates(case, 0.0, y)
    area = 5.0 + float(n["kac"].mean()) * 100.0
    rho = float(case.budget.atmosphere.density_kg_m3(400e3))
    r = 6371e3 + 400e3
    phi = float(budget.phi_m_s2(rho, r, 2.3 * area / 500.0, 2.3 * 7.34 / 1575.0, math.pi / 2,
                                constants=case.budget.constants, air_velocity="exact"))
    assert n["dy"][9] == pytest.approx(2 * 500.0 * phi / math.pi, rel=0.02)


def test_eccentric_orbit_rates_match_the_averaged_gauss_equations():
    # constant transverse acceleration f_S: <da/dt> = 2 f_S sqrt(1-e^2) / n (since <p/r> = 1 - e^2), and
    # <de/dt> = -(3/2) e sqrt(1-e^2) f_S / (n a) (mean-anomaly average of Gauss's de/dt, Battin 10.5)
    e = 0.01
    case = with_changes(bombardelli_case(eccentricity=e), budget__start_altitude_m=800e3)
    y = initial_state(case, "averaged")
    dy = averaged_rates(case, 0.0, y)["dy"]
    a, mu = y[0], 3.986004418e14
    n = math.sqrt(mu / a**3)
    fS = -0.07 / 5000.0
    assert dy[1] == pytest.approx(-1.5 * e * math.sqrt(1 - e * e) * fS / (n * a), rel=1e-3)
    assert dy[0] == pytest.approx(2 * fS * math.sqrt(1 - e * e) / n, rel=1e-9)
    # drag, strongest at perigee, lowers e: the campaign with drag ends less eccentric than without
    with_drag = run_campaign(with_changes(case, drag=True, budget__end_altitude_m=700e3))
    without = run_campaign(with_changes(case, budget__end_altitude_m=700e3))
    assert with_drag.history["eccentricity"][-1] < without.history["eccentricity"][-1]


def test_eclipses_switch_the_beam_off():
    case = bombardelli_case(eclipses=True, raan_rad=0.0)
    case = with_changes(case, budget__inclination_rad=0.0)
    n = averaged_rates(case, 0.0, initial_state(case, "averaged"))
    frac = 1 - float(np.sum(n["w"] * n["on"]))
    # equatorial orbit at 1000 km near an equinox: the shadow spans 2 asin(R/r) of the orbit, less cylinder
    R, r = 6378.137e3, 7378.137e3
    assert frac == pytest.approx(math.asin(R / r) / math.pi, abs=0.03)


def test_shadow_and_sun():
    s = sun_direction_eci(2451545.0)
    assert np.linalg.norm(s) == pytest.approx(1.0)
    assert in_cylindrical_shadow(-7e6 * s, s, 6378e3)
    assert not in_cylindrical_shadow(7e6 * s, s, 6378e3)


def test_quaternion_round_trip():
    rng = np.random.default_rng(1)
    A = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    A *= np.sign(np.linalg.det(A))
    np.testing.assert_allclose(matrix_from_quat(quat_from_matrix(A)), A, atol=1e-12)


def test_force_table_lookups_agree_and_sphere_is_isotropic():
    from ionshepherd.beam import targets
    from ionshepherd.beam.plume import Plume

    table = build_force_table(targets.sphere(2.0, 3), Plume.seed001_example(), [10.0], step_deg=10.0)
    rng = np.random.default_rng(2)
    u = rng.normal(size=(20, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    G = table.lookup(u, 10.0)
    for k in range(len(u)):
        np.testing.assert_allclose(table.lookup1(*u[k], 10.0), G[k], rtol=1e-12, atol=1e-15)
    along = np.sum(G * u, axis=1)
    assert np.ptp(along) < 0.02 * along.mean()  # a sphere takes the same share from any direction
    c = constant_force_table(0.6)
    np.testing.assert_allclose(c.lookup(u, 5.0), 0.6 * u, atol=1e-3)


@pytest.mark.parametrize("kw, field", [
    (dict(beam_efficiency=0.0), "beam_efficiency"),
    (dict(beam_efficiency=0.7, eccentricity=0.2), "eccentricity"),
    (dict(beam_efficiency=0.7, nominal_position_m=np.zeros(3)), "nominal_position_m"),
    (dict(beam_efficiency=0.7, min_distance_m=30.0), "nominal_position_m"),
    (dict(beam_efficiency=0.7, in_plane_control="pid"), "in_plane_control"),
])
def test_bad_cases_name_the_field(kw, field):
    bc = bombardelli_case().budget
    with pytest.raises(InputError) as exc:
        CampaignCase(bc, **kw)
    assert exc.value.field == field


def test_free_target_needs_inertia():
    with pytest.raises(InputError, match="inertia"):
        CampaignCase(bombardelli_case().budget, force_table=constant_force_table(0.5))


@pytest.mark.slow
def test_resolved_seed000_whole_campaign_agrees_with_averaged():
    case = seed000_case()
    avg = run_campaign(case)
    res = run_campaign(case, mode="resolved")
    assert res.duration_s == pytest.approx(avg.duration_s, rel=5e-3)
    assert res.impulse_Ns["compensation"] == pytest.approx(avg.impulse_Ns["compensation"], rel=2e-2)


def test_debris_ahead_is_refused_and_a_rising_orbit_stops():
    with pytest.raises(InputError, match="nominal_position_m.*ahead of the shepherd"):
        bombardelli_case(nominal_position_m=np.array([0.0, 20.0, 0.0]))
    # a case that slipped past the check (forced here): the campaign stops with a status, no crash
    case = bombardelli_case()
    object.__setattr__(case, "nominal_position_m", np.array([0.0, 20.0, 0.0]))
    res = run_campaign(case, max_segments=50)
    assert res.status.startswith("stopped: the altitude rose")
    assert res.final_altitude_m > case.budget.start_altitude_m


def test_a_campaign_that_never_reaches_the_end_is_not_complete():
    # a radial beam does not brake the debris: the altitude stays put until max_duration_s
    case = bombardelli_case(nominal_position_m=np.array([20.0, 0.0, 0.0]), max_duration_s=30 * 86400.0)
    res = run_campaign(case)
    assert res.status == "stopped: max_duration_s reached before the end altitude"
    assert not res.complete and not res.paused and res.summary()["complete"] is False
    assert res.final_altitude_m > 990e3
