"""The relative-motion simulator against analytic solutions, seed 000's Tables 2 and 3, and the
independent inertial-frame propagation."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from ionshepherd.errors import InputError
from ionshepherd.mission import budget
from ionshepherd.orbit.atmosphere import ConstantAtmosphere, ExponentialAtmosphere
from ionshepherd.orbit.control import BinomialInPlane, BinomialOutOfPlane, LqrInPlane, choose_omega0
from ionshepherd.orbit.kepler import ReferenceOrbit
from ionshepherd.orbit.relative import BallisticBody
from ionshepherd.orbit.inertial import compare_linear_nonlinear
from ionshepherd.orbit.pair import Controller, PairModel
from ionshepherd.orbit.simulate import SimulationSettings, out_of_plane_harmonic_amplitude_m_s2, simulate

RE = 6371e3  # seed 000's Earth radius (MISSION.md, "our reading of seed 000")
SHEPHERD_MASS, DEBRIS = 500.0, BallisticBody(1575.0, 7.34, 2.3)  # seed 000, text before Table 1


def vacuum_pair(orbit, **kw):
    return PairModel(orbit, BallisticBody(SHEPHERD_MASS, 5.0), DEBRIS, ConstantAtmosphere(0.0),
                     earth_radius_m=RE, beam_force_N=(0, 0, 0), compensation=False, **kw)


def seed_pair(altitude_km, shepherd_area_m2):
    orbit = ReferenceOrbit.circular(altitude_km * 1e3, RE)
    return PairModel(orbit, BallisticBody(SHEPHERD_MASS, shepherd_area_m2, 2.3), DEBRIS, ExponentialAtmosphere(),
                     earth_radius_m=RE)


def seed_phi(model):
    """Phi as seed 000 computes it (|V_orb| = sqrt(mu/r), i = 90 deg), from the budget module."""
    r = model.orbit.semi_major_axis_m
    rho = float(ExponentialAtmosphere().density_kg_m3(r - RE))
    return float(budget.phi_m_s2(rho, r, model.shepherd.ballistic_coefficient_m2_kg,
                                 model.debris.ballistic_coefficient_m2_kg,
                                 constants=budget.BudgetConstants.seed000(), air_velocity="seed"))


# --- analytic solutions ----------------------------------------------------------------------------


def test_free_out_of_plane_oscillation_at_sqrt_k():
    orbit = ReferenceOrbit.circular(340e3, RE)
    P = orbit.period_s
    res = simulate(vacuum_pair(orbit), Controller(),
                   SimulationSettings(duration_s=3 * P, initial_offset_m=(0, 0, 1.0), rtol=1e-11, atol=1e-13))
    n = orbit.mean_motion_rad_s
    # z'' + k z = 0 with k = n^2: z = cos(n t); tolerance 1e-8 m, a few times rtol times the path
    np.testing.assert_allclose(res.states[:, 2], np.cos(n * res.times_s), rtol=0, atol=1e-8)


def test_free_out_of_plane_oscillation_on_an_eccentric_orbit():
    """z'' + k(t) z = 0 with k = mu/r^3: (1 + e cos nu) z is harmonic in nu (Tschauner-Hempel)."""
    e = 0.05
    orbit = ReferenceOrbit(RE + 800e3, e)
    res = simulate(vacuum_pair(orbit), Controller(),
                   SimulationSettings(duration_s=2 * orbit.period_s, initial_offset_m=(0, 0, 1.0),
                                      rtol=1e-11, atol=1e-13))
    nu = res.true_anomaly_rad
    expected = (1 + e) * np.cos(nu) / (1 + e * np.cos(nu))
    np.testing.assert_allclose(res.states[:, 2], expected, rtol=0, atol=1e-8)
    assert nu[-1] == pytest.approx(4 * math.pi, rel=1e-9)  # two periods = two turns of nu


def test_in_plane_drift_without_position_control():
    """A radial offset x0 with no in-plane law drifts along track by -12 pi x0 per orbit (HCW, with
    the corrected -2kx of eq. (1); the printed -kx would give no such drift)."""
    orbit = ReferenceOrbit.circular(340e3, RE)
    P = orbit.period_s
    res = simulate(vacuum_pair(orbit, nominal_position_m=(0, -20, 0)), Controller(),
                   SimulationSettings(duration_s=2 * P, initial_offset_m=(1.0, 0, 0), rtol=1e-11, atol=1e-13))
    y = res.offsets_m[:, 1]
    i1 = np.argmin(abs(res.times_s - P))
    assert y[i1] == pytest.approx(-12 * math.pi, rel=1e-8)
    assert y[-1] == pytest.approx(-24 * math.pi, rel=1e-8)


def _resonance_growth_per_orbit(res):
    """Least-squares envelope of z = (c1 + c2 t) cos + (c3 + c4 t) sin + 3rd harmonic + const."""
    t = res.times_s
    w = 2 * math.pi / res.period_s
    A = np.column_stack([np.cos(w * t), np.sin(w * t), t * np.cos(w * t), t * np.sin(w * t),
                         np.cos(3 * w * t), np.sin(3 * w * t), np.ones_like(t)])
    c, *_ = np.linalg.lstsq(A, res.states[:, 2], rcond=None)
    return math.hypot(c[2], c[3]) * res.period_s


def test_uncontrolled_out_of_plane_grows_at_the_resonance_rate():
    """z'' + Omega^2 z = Phi cos(Omega t + p) grows by P Phi / (2 Omega) = pi Phi / Omega^2 per orbit."""
    model = seed_pair(340, 42.6)
    n = model.orbit.mean_motion_rad_s
    res = simulate(model, Controller(), SimulationSettings(duration_s=6 * model.orbit.period_s))
    growth = _resonance_growth_per_orbit(res)
    phi = out_of_plane_harmonic_amplitude_m_s2(model)
    # tolerance 1e-4: the disturbance also depends (weakly) on z' through V_a^d
    assert growth == pytest.approx(math.pi * phi / n**2, rel=1e-4)
    # the same against the seed's own Phi (|V| = sqrt(mu/r)): ours is larger by (3/8)(r w_e/V)^2 = 0.15%
    assert growth / (math.pi * seed_phi(model) / n**2) == pytest.approx(1.0015, abs=3e-4)
    # and the peaks per orbit do grow, orbit after orbit (figures 9, 11, 13)
    assert np.all(np.diff(res.peak_per_orbit_m(2)) > 9.0)


def test_controlled_steady_amplitude_and_impulse_match_eqs_9_and_12():
    model = seed_pair(340, 42.6)
    n, P = model.orbit.mean_motion_rad_s, model.orbit.period_s
    w0 = 10 / (0.2 * P)
    res = simulate(model, Controller(out_of_plane=BinomialOutOfPlane(w0)), SimulationSettings(duration_s=4 * P))
    phi = out_of_plane_harmonic_amplitude_m_s2(model)
    # tolerance 1e-3: |V_a| varies over the orbit, so a_Dz has a third harmonic of relative size
    # (r w_e / V)^2 / 8 = 5e-4 that adds to the peak and to int |u_z|
    assert res.steady_amplitude_m[2] == pytest.approx(phi / (w0**2 + n**2), rel=1e-3)
    assert res.last_orbit_impulse_Ns[2] == pytest.approx(4 * SHEPHERD_MASS * phi / n, rel=1e-3)
    # in steady state u_z = -a_Dz (eq. (11)): the control cancels the disturbance
    last = res.times_s > 3 * P
    u_z = -res.control_force_N[last, 2] / SHEPHERD_MASS
    np.testing.assert_allclose(u_z, -res.disturbance_m_s2[last, 2], rtol=0, atol=2e-3 * phi)


# --- seed 000's tables ------------------------------------------------------------------------------


@pytest.mark.parametrize("variant, damping_periods, published_A, published_IP", [
    (1, 0.2, 0.0472, 6.9606),  # seed 000, Table 2, variant 1 (t_D <= 0.2 P), simulated A and I_P
    (2, 1.0, 0.5008, 6.9906),  # seed 000, Table 2, variant 2 (t_D <= 1.0 P), simulated A and I_P
])
def test_table_2_simulated_columns(variant, damping_periods, published_A, published_IP):
    """S_s = 42.6 m^2 is the area Table 2's formula columns imply (MISSION.md), not 45 m^2."""
    model = seed_pair(340, 42.6)
    n, P = model.orbit.mean_motion_rad_s, model.orbit.period_s
    choice = budget.choose_omega0(seed_phi(model), n, 0.5, damping_periods)
    w0 = float(choice.omega0_rad_s)
    res = simulate(model, Controller(out_of_plane=BinomialOutOfPlane(w0)),
                   SimulationSettings(duration_s=(4 if variant == 1 else 8) * P))
    # 1%: the bar.  Our simulated values sit 0.15-0.4% from the printed ones: the exact |V_a|
    # raises both by ~0.15% over the formulas, and the printed A has three digits.
    assert res.steady_amplitude_m[2] == pytest.approx(published_A, rel=0.01)
    assert res.last_orbit_impulse_Ns[2] == pytest.approx(published_IP, rel=0.01)


@pytest.mark.parametrize("altitude_km, published_IP", [
    (340, 9.03),  # seed 000, Table 3, row 1
    (375, 9.22),  # seed 000, Table 3, row 2
    (450, 2.57),  # seed 000, Table 3, row 3
])
def test_table_3_simulated_impulse(altitude_km, published_IP):
    case = budget.BudgetCase(shepherd=budget.Body(500.0, 5.0, 2.3), debris=budget.Body(1575.0, 7.34, 2.3),
                             main_thrust_N=0.031, compensator_area_m2=100.0, start_altitude_m=640e3,
                             end_altitude_m=340e3, descent_rate_m_s=3000 / 86400,
                             constants=budget.BudgetConstants.seed000(), air_velocity="seed")
    area = float(budget.compute_profile(case, [altitude_km * 1e3]).shepherd_area_m2[0])
    model = seed_pair(altitude_km, area)
    P = model.orbit.period_s
    w0 = 10 / (0.2 * P)
    res = simulate(model, Controller(out_of_plane=BinomialOutOfPlane(w0)),
                   SimulationSettings(duration_s=3 * P, initial_offset_m=(0, 0, 2 * 0.05)))
    # 1.5%: the 1% plus the seed's unexplained scatter at 375 and 450 km, where its I_P sits
    # 1.2% below and above 4 m_s Phi / Omega (our simulation agrees with that formula to 0.15%)
    assert res.last_orbit_impulse_Ns[2] == pytest.approx(published_IP, rel=0.015)


# --- the independent check ---------------------------------------------------------------------------


def test_linearised_model_agrees_with_inertial_propagation():
    model = seed_pair(340, 42.6)
    P = model.orbit.period_s
    w0 = 10 / (0.2 * P)
    ctl = Controller(out_of_plane=BinomialOutOfPlane(w0), in_plane=BinomialInPlane(w0))
    chk = compare_linear_nonlinear(model, ctl, SimulationSettings(duration_s=1.5 * P, initial_offset_m=(0, 0, 0.1),
                                                                  samples_per_period=100), physical=False)
    # z: the neglected terms are of relative order |L|/r = 3e-6
    assert chk.relative_difference[2] < 10 * chk.linearisation_scale
    # x: the dropped radial gravity term (3/2) k y^2 / r holds the controlled pair a / W^2 off
    assert chk.max_abs_difference_m[0] == pytest.approx(chk.second_order_acceleration_m_s2 / w0**2, rel=0.05)


@pytest.mark.slow
def test_physical_descent_changes_the_motion_by_the_density_growth():
    model = seed_pair(340, 42.6)
    P = model.orbit.period_s
    ctl = Controller(out_of_plane=BinomialOutOfPlane(10 / (0.2 * P)))
    chk = compare_linear_nonlinear(model, ctl, SimulationSettings(duration_s=3 * P, samples_per_period=100))
    assert 500 < chk.altitude_drop_m < 800  # about 3.5 km/day at 340 km
    assert chk.physical_max_abs_difference_m[2] / chk.max_offset_m[2] < 0.02


# --- controllers, limits, hold, events ----------------------------------------------------------------


@pytest.mark.parametrize("law", ["binomial", "lqr"])
def test_in_plane_laws_remove_an_offset(law):
    orbit = ReferenceOrbit.circular(340e3, RE)
    P = orbit.period_s
    n = orbit.mean_motion_rad_s
    inplane = BinomialInPlane(10 / (0.2 * P)) if law == "binomial" else LqrInPlane(n)
    res = simulate(vacuum_pair(orbit), Controller(in_plane=inplane),
                   SimulationSettings(duration_s=2 * P, initial_offset_m=(1.0, 1.0, 0.0)))
    assert np.max(np.abs(res.offsets_m[-20:, :2])) < 1e-3
    assert np.all(res.control_impulse_Ns[:2] > 0)


def test_thrust_limit_is_respected_and_zero_order_hold_converges():
    model = seed_pair(340, 42.6)
    P = model.orbit.period_s
    w0 = 10 / (0.2 * P)
    cont = simulate(model, Controller(out_of_plane=BinomialOutOfPlane(w0)), SimulationSettings(duration_s=2 * P))
    held = simulate(model, Controller(out_of_plane=BinomialOutOfPlane(w0), update_interval_s=5.0),
                    SimulationSettings(duration_s=2 * P))
    # a 5 s hold is 0.5% of the closed loop's time constant 1/Omega0 = 110 s
    assert held.steady_amplitude_m[2] == pytest.approx(cont.steady_amplitude_m[2], rel=0.02)
    assert held.last_orbit_impulse_Ns[2] == pytest.approx(cont.last_orbit_impulse_Ns[2], rel=0.01)
    lim = 1e-3
    sat = simulate(model, Controller(out_of_plane=BinomialOutOfPlane(w0), max_force_N=(1, 1, lim)),
                   SimulationSettings(duration_s=2 * P))
    assert np.max(np.abs(sat.control_force_N[:, 2])) <= lim * (1 + 1e-12)
    assert sat.steady_amplitude_m[2] > 1.5 * cont.steady_amplitude_m[2]  # 2 mN peak demand, 1 mN allowed


def test_events_stop_the_run():
    model = seed_pair(340, 42.6)
    P = model.orbit.period_s
    res = simulate(model, Controller(), SimulationSettings(duration_s=5 * P, box_half_size_m=(10, 10, 5)))
    assert res.event == "box" and res.event_time_s < 2 * P
    assert abs(res.offsets_m[-1, 2]) == pytest.approx(5.0, abs=1e-6)
    res = simulate(model, Controller(), SimulationSettings(duration_s=5 * P, beam_half_angle_rad=math.radians(15)))
    assert res.event == "beam"
    L = res.states[-1, :3]
    assert math.degrees(math.acos(-L[1] / np.linalg.norm(L))) == pytest.approx(15.0, abs=1e-6)


def test_compensation_holds_the_pair_together_in_plane():
    """Without compensation the beam's reaction separates the pair (y - y_n grows like the beam
    acceleration); with it the in-plane residual stays below a millimetre over an orbit."""
    model = seed_pair(340, 42.6)
    P = model.orbit.period_s
    on = simulate(model, Controller(), SimulationSettings(duration_s=P))
    off = simulate(PairModel(model.orbit, model.shepherd, model.debris, model.atmosphere, earth_radius_m=RE,
                             compensation=False), Controller(), SimulationSettings(duration_s=P))
    assert np.max(np.abs(on.offsets_m[:, :2])) < 1e-3
    assert np.max(np.abs(off.offsets_m[:, :2])) > 100.0
    # seed 000's F_c = T_ep (1 + m_s/m_d) - F_s + (m_s/m_d) F_d is what the thruster gives (sign: -y);
    # the budget module averages the transverse drag over the orbit, we take it at each instant, and
    # |V_a| varies by 0.2% over the orbit (its z-component r w_e cos(theta))
    r = model.orbit.semi_major_axis_m
    rho = float(ExponentialAtmosphere().density_kg_m3(r - RE))
    kw = dict(constants=budget.BudgetConstants.seed000(), air_velocity="exact")
    f_s = budget.transverse_drag_N(rho, 42.6, 2.3, r, **kw)
    f_d = budget.transverse_drag_N(rho, 7.34, 2.3, r, **kw)
    fc = float(budget.compensation_force_N(0.031, 500.0, 1575.0, f_s, f_d))
    assert np.mean(-on.compensation_force_N[:, 1]) == pytest.approx(fc, rel=1e-3)


def test_bad_settings_name_the_field():
    with pytest.raises(InputError, match="duration_s"):
        SimulationSettings(duration_s=-1)
    with pytest.raises(InputError, match="initial_offset_m"):
        SimulationSettings(duration_s=1, initial_offset_m=(1, 2))
    with pytest.raises(InputError, match="max_force_N"):
        Controller(max_force_N=(1, 0, 1))
    with pytest.raises(InputError, match="update_interval_s"):
        Controller(update_interval_s=-2)
    with pytest.raises(InputError, match="damping_time_periods"):
        choose_omega0(1e-6, 1e-3, 0.5, 0.0)
    with pytest.raises(InputError, match="omega0_rad_s"):
        BinomialOutOfPlane(0.0)


# --- the beam force from the force methods, the thruster frame, the linearisation limit ---------------

from ionshepherd.beam import targets as _targets  # noqa: E402
from ionshepherd.beam.force import beam_force  # noqa: E402
from ionshepherd.beam.plume import Plume  # noqa: E402
from ionshepherd.beam.projection import Pose  # noqa: E402
from ionshepherd.frames import krylov_matrix  # noqa: E402
from ionshepherd.frames import basis_from_direction as beam_frame  # noqa: E402
from ionshepherd.mission.beam_field import BeamForceField  # noqa: E402
from ionshepherd.orbit.simulate import MAX_LINEARISATION_SCALE  # noqa: E402

LN = (0.0, -20.0, 0.0)


def thrust_plume(thrust_N=0.031):
    """A conical xenon plume (seed 001's shape) whose momentum flux 2 pi m n0 u0^2 R0^2 / C is ``thrust_N``."""
    m, u, R0, C = 2.18e-25, 38000.0, 0.1, 6.0
    n0 = thrust_N * C / (2 * math.pi * m * u**2 * R0**2)
    p = Plume(ion_mass_kg=m, density_m3=n0, velocity_m_s=u, radius_m=R0, divergence_rad=math.radians(15.0), mach=math.inf,
              profile_C=C)
    assert p.momentum_flux_N == pytest.approx(thrust_N, rel=1e-12)
    return p


def test_beam_frame_is_the_campaigns_and_maps_the_seed_geometry():
    from ionshepherd.frames import basis_from_direction

    # debris behind the shepherd: x_T radial, y_T orbit normal, z_T = -y (along the beam)
    np.testing.assert_allclose(beam_frame(LN), [[1, 0, 0], [0, 0, 1], [0, -1, 0]], atol=1e-15)
    rng = np.random.default_rng(3)
    for u in [*rng.normal(size=(5, 3)), (1.0, 0.1, 0.0), (0.0, 20.0, 0.0)]:
        R = beam_frame(u)
        np.testing.assert_allclose(R, basis_from_direction(u), atol=1e-15)
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-14)
        assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-14)
        np.testing.assert_allclose(R @ (np.asarray(u) / np.linalg.norm(u)), [0, 0, 1], atol=1e-14)


def test_a_target_catching_the_whole_beam_gives_the_constant_thrust_run():
    """A 200 m plate 20 m from the apex intercepts the whole beam (the flux beyond 100 m, 18 cone radii,
    is exp(-C 18^2 / 2) = 0), so its force is the thrust along the beam, and its lateral force vanishes
    wherever the plate sits (the beam's lateral momentum sums to zero): the run equals the constant-force
    run with beam_force_N = T along the beam, and the main thruster's reaction is -T in both."""
    plume = thrust_plume()
    plate = _targets.plate((200.0, 200.0))
    base = seed_pair(340, 42.6)
    P = base.orbit.period_s
    fld = BeamForceField(plate, plume, Pose((0.0, 0.0, 20.0), np.eye(3)), LN, update="position",
                         table_points=3, table_half_size_m=(1.0, 1.0, 1.0))
    np.testing.assert_allclose(fld.nominal_force_N, (0, -0.031, 0), rtol=0, atol=1e-14)
    kw = dict(earth_radius_m=RE, nominal_position_m=LN)
    scen = PairModel(base.orbit, base.shepherd, base.debris, base.atmosphere, beam_force_field=fld, **kw)
    const = PairModel(base.orbit, base.shepherd, base.debris, base.atmosphere,
                      beam_force_N=(0.0, -plume.momentum_flux_N, 0.0), **kw)
    assert scen.main_thrust_force_N == pytest.approx(const.main_thrust_force_N, abs=1e-15)
    ctl = Controller(out_of_plane=BinomialOutOfPlane(10 / (0.2 * P)), in_plane=BinomialInPlane(10 / (0.2 * P)))
    st = SimulationSettings(duration_s=2 * P, initial_offset_m=(0.3, -0.2, 0.1))
    a, b = simulate(scen, ctl, st), simulate(const, ctl, st)
    assert a.event is None and b.event is None
    # the forces agree to round-off (1e-14 N on 0.031 N), so the paths agree to far below the tolerance
    np.testing.assert_allclose(a.beam_force_N, b.beam_force_N, rtol=0, atol=1e-13)
    np.testing.assert_allclose(a.states, b.states, rtol=0, atol=1e-9)
    # impulses: 1e-9 relative, plus 1e-10 N s for the y axis's nano-impulse (1e-14 N over an orbit, 5e-11 N s)
    np.testing.assert_allclose(a.last_orbit_impulse_Ns, b.last_orbit_impulse_Ns, rtol=1e-9, atol=1e-10)
    assert a.total_impulse_Ns == pytest.approx(b.total_impulse_Ns, rel=1e-9)


def seed001_cylinder_field(update="position", **kw):
    cyl = _targets.cylinder(2.6, 2.2, 128)
    pose = Pose((0.0, 0.0, 20.0), krylov_matrix(0.0, math.radians(45), math.radians(45)))
    return BeamForceField(cyl, thrust_plume(), pose, LN, update=update, **kw), cyl, pose


def test_a_partial_target_gets_beam_forces_force_in_the_orbital_frame():
    fld, cyl, pose = seed001_cylinder_field()
    direct = beam_force(cyl, pose, fld.plume).force_N
    assert 0.1 < direct[2] / fld.beam_thrust_N < 0.5  # partial: the cylinder catches a fifth of the beam
    R = beam_frame(LN)
    np.testing.assert_allclose(fld.nominal_force_N, R.T @ direct, rtol=1e-13, atol=0)
    np.testing.assert_allclose(fld.nominal_force_N, (direct[0], -direct[2], direct[1]), rtol=1e-13)
    # the main thruster still pushes the shepherd with the whole thrust
    np.testing.assert_allclose(fld.main_thrust_force_N, (0, fld.beam_thrust_N, 0), atol=1e-15)
    # the table is beam_force at its nodes, and within its measured interpolation error between them
    h = np.asarray(fld.table_half_size_m) / 3  # the node spacing for 7 points
    for dB in ((h[0], 0, 0), (0, -2 * h[1], h[2]), (0.1, 0.17, -0.05), (-0.3, 0.4, 0.25)):
        dB = np.asarray(dB, dtype=float)
        L = np.asarray(LN) + R.T @ dB
        want = R.T @ beam_force(cyl, Pose(pose.position_m + dB, pose.rotation), fld.plume).force_N
        got = np.array(fld.force_N(*L))
        node = np.allclose(dB / h, np.round(dB / h))
        assert np.linalg.norm(got - want) <= (1e-15 if node else 2 * fld.interpolation_error_N) + 1e-16
        # the array form (post-processing) is the same interpolation as the float form (integrator)
        np.testing.assert_allclose(np.column_stack(fld.force_N(*(np.full(2, v) for v in L)))[0], got, rtol=1e-13)
    # 7 nodes over 2 m: trilinear to 1% of the force on this 2.6 m cylinder
    assert 0 < fld.interpolation_error_N < 0.01 * np.linalg.norm(direct)
    # and the simulation uses it
    base = seed_pair(340, 42.6)
    model = PairModel(base.orbit, base.shepherd, base.debris, base.atmosphere, earth_radius_m=RE,
                      nominal_position_m=LN, beam_force_field=fld)
    res = simulate(model, Controller(), SimulationSettings(duration_s=0.2 * base.orbit.period_s))
    np.testing.assert_allclose(res.beam_force_N[0], R.T @ direct, rtol=1e-12)


def test_an_offset_moves_the_force_the_right_way():
    """The ions fly radially from the apex: a debris moved off the axis is pushed further out (the
    lateral force has the offset's sign, a negative stiffness), and it intercepts less of the beam
    (the profile peaks on the axis); moved away along the beam it subtends less and gets less."""
    sph = _targets.sphere(1.0, 3)  # an icosphere is symmetric under each coordinate reflection
    fld = BeamForceField(sph, thrust_plume(), Pose((0.0, 0.0, 20.0), np.eye(3)), LN, update="position")
    F0 = np.array(fld.force_N(*LN))
    assert F0[1] < 0 and abs(F0[0]) < 1e-12 * abs(F0[1]) and abs(F0[2]) < 1e-12 * abs(F0[1])
    for axis in (0, 2):  # radial and out of plane (x_T and y_T)
        for d in (0.3, 0.5):
            L = np.array(LN)
            L[axis] += d
            Fp = np.array(fld.force_N(*L))
            L[axis] -= 2 * d
            Fm = np.array(fld.force_N(*L))
            assert Fp[axis] > 0 > Fm[axis]
            assert Fp[axis] == pytest.approx(-Fm[axis], rel=1e-9)
            assert abs(Fp[1]) < abs(F0[1]) and abs(Fm[1]) < abs(F0[1])
    far = np.array(fld.force_N(0.0, -20.6, 0.0))
    assert abs(far[1]) < abs(F0[1])
    # in a run: an uncontrolled out-of-plane oscillation feels a beam force of the sign of z
    base = seed_pair(340, 42.6)
    model = PairModel(base.orbit, base.shepherd, base.debris, base.atmosphere, earth_radius_m=RE,
                      nominal_position_m=LN, beam_force_field=fld)
    res = simulate(model, Controller(out_of_plane=BinomialOutOfPlane(5e-3)),
                   SimulationSettings(duration_s=0.5 * base.orbit.period_s, initial_offset_m=(0, 0, 0.5)))
    z = res.offsets_m[:, 2]
    m = np.abs(z) > 0.01
    assert m.sum() > 50 and np.all(np.sign(res.beam_force_N[m, 2]) == np.sign(z[m]))


def test_the_force_table_event_stops_a_run_that_leaves_it():
    fld, _, _ = seed001_cylinder_field(table_points=3, table_half_size_m=(0.2, 0.2, 0.2))
    base = seed_pair(340, 42.6)
    model = PairModel(base.orbit, base.shepherd, base.debris, base.atmosphere, earth_radius_m=RE,
                      nominal_position_m=LN, beam_force_field=fld)
    res = simulate(model, Controller(), SimulationSettings(duration_s=base.orbit.period_s, initial_offset_m=(0, 0, 0.1)))
    assert res.event == "force_table"
    assert np.max(np.abs(fld.thruster_offset_m(*res.states[-1, :3]))) == pytest.approx(0.2, abs=1e-9)


def test_beam_force_field_inputs_are_checked():
    fld, _, _ = seed001_cylinder_field(update="nominal")
    assert fld.interpolation_error_N == 0
    base = seed_pair(340, 42.6)
    with pytest.raises(InputError, match="beam_force_N"):
        PairModel(base.orbit, base.shepherd, base.debris, base.atmosphere, nominal_position_m=LN,
                  beam_force_N=(0, -0.031, 0), beam_force_field=fld)
    with pytest.raises(InputError, match="beam_force_field"):
        PairModel(base.orbit, base.shepherd, base.debris, base.atmosphere, nominal_position_m=(0, -30, 0),
                  beam_force_field=fld)
    with pytest.raises(InputError, match="table_points"):
        seed001_cylinder_field(table_points=4)
    with pytest.raises(InputError, match="update"):
        seed001_cylinder_field(update="sometimes")
    from ionshepherd.orbit.inertial import simulate_inertial

    moving, _, _ = seed001_cylinder_field(table_points=3)
    with pytest.raises(InputError, match="beam_force_field"):
        simulate_inertial(PairModel(base.orbit, base.shepherd, base.debris, base.atmosphere, nominal_position_m=LN,
                                    beam_force_field=moving), Controller(), SimulationSettings(duration_s=100.0))


def test_offsets_beyond_the_linearisation_are_refused_or_stop_the_run():
    model = seed_pair(340, 42.6)
    r = model.orbit.semi_major_axis_m
    with pytest.raises(InputError, match="initial_offset_m") as exc:
        simulate(model, Controller(), SimulationSettings(duration_s=100.0, initial_offset_m=(0, 0, 1e6)))
    assert "0.149" in str(exc.value)  # 1e6 m / 6711 km
    with pytest.raises(InputError, match="nominal_position_m"):
        simulate(vacuum_pair(model.orbit, nominal_position_m=(0, -1e4, 0)), Controller(),
                 SimulationSettings(duration_s=100.0))
    # just inside: accepted, and the radial offset's along-track drift (-12 pi x0 per orbit) takes the
    # debris out of the linearised model's range within the first orbit, where the run stops
    lmax = MAX_LINEARISATION_SCALE * r
    x0 = 0.9 * lmax
    res = simulate(vacuum_pair(model.orbit), Controller(),
                   SimulationSettings(duration_s=2 * model.orbit.period_s, initial_offset_m=(x0, 0, 0)))
    assert res.event == "linearisation" and res.event_time_s < model.orbit.period_s
    assert np.linalg.norm(res.states[-1, :3]) == pytest.approx(lmax, rel=1e-9)


def test_a_run_stopped_before_any_sample_and_an_overflow_are_one_line_errors_or_results(tmp_path, capsys):
    """An initial velocity that leaves the linearised model within seconds stops the run (event
    "linearisation") before the first output sample: a result, with no per-orbit figures (n/a, not NaN,
    in the text); a beam force that overflows the state is an error naming the integrator (exit 2)."""
    import ionshepherd
    from ionshepherd.cli import main

    src = (Path(ionshepherd.__file__).parent / "examples" / "seed000_relative.toml").read_text()
    p = tmp_path / "fast.toml"
    assert "initial_velocity_m_s = [0.0, 0.0, 0.0]" in src
    p.write_text(src.replace("initial_velocity_m_s = [0.0, 0.0, 0.0]", "initial_velocity_m_s = [0, 0, 1000]"))
    assert main(["simulate", str(p)]) == 0
    out = capsys.readouterr().out
    assert "stopped: debris left the linearisation" in out and "n/a (no complete orbit" in out and "nan" not in out
    p.write_text(src.replace("\n[simulation]\n", "\n[simulation]\nbeam_force_N = [0, 1e300, 0]\n", 1))
    assert main(["simulate", str(p)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("ionshepherd simulate: error:") and "integrator failed" in err and len(err.splitlines()) == 1
