"""The ``[simulation]`` table (with the budget tables) -> :class:`SimulationCase` (:func:`read_simulation`).

Reads the budget tables through :func:`.budget.read_budget` (so ``budget`` and ``simulate`` read them
the same way) and ``[simulation]`` (``docs/scenario.md``, section "``[simulation]``: the ``simulate``
command").  At the simulation's altitude the shepherd's area is S_sc + k_ac S_a with the budget's k_ac
(the compensator as deployed there, as in seed 000's Table 3) unless ``shepherd_area_m2`` is given,
and Omega0 is the budget's choice from [out_of_plane] unless ``omega0_rad_s`` is given.  With
``beam_force = "scenario"`` the beam force comes from ``[beam]``, ``[target]``, ``[pose]``, ``[force]``
(:func:`beam_force_field_from_scenario`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ...beam.projection import Pose
from ...errors import InputError
from ...mission import budget
from ...mission.beam_field import BEAM_FORCE_UPDATES, BeamForceField
from ...orbit.control import BinomialInPlane, BinomialOutOfPlane, LqrInPlane, forced_amplitude_m, impulse_per_orbit_Ns
from ...orbit.kepler import ReferenceOrbit
from ...orbit.relative import BallisticBody
from ...orbit.pair import Controller, PairModel
from ...orbit.simulate import SimulationSettings, check_linearisation
from .. import sizes
from ..scenario import Scenario
from .beam import force_settings_from_table, plume_from_table, poses_from_table, target_from_table
from .budget import read_budget
from .tables import SIMULATION_KEYS

__all__ = ["CONTROLLERS", "BEAM_FORCE_SOURCES", "THRUST_MATCH_TOLERANCE", "SimulationCase", "read_simulation",
           "read_pair_simulation",
           "beam_force_field_from_scenario"]

#: Feedback laws selectable by ``[simulation] controller``.
CONTROLLERS = ("none", "binomial", "binomial-xyz", "binomial-lqr")

#: Sources of the beam force (``[simulation] beam_force``).
BEAM_FORCE_SOURCES = ("constant", "scenario")

#: Relative mismatch allowed between the beam's momentum flux and ``[shepherd] main_thrust_N``: the
#: budget's compensator deployment (k_ac, hence the shepherd's area) is computed for main_thrust_N.
THRUST_MATCH_TOLERANCE = 0.01


class SimulationCase:
    """A scenario turned into simulator inputs, with the derived values worth reporting."""

    def __init__(self, model: PairModel, controller: Controller, settings: SimulationSettings, *,
                 altitude_m: float, omega0_rad_s: float, phi_m_s2: float, orbital_rate_rad_s: float,
                 beam_force_source: str = "constant"):
        self.model, self.controller, self.settings = model, controller, settings
        self.beam_force_source = beam_force_source
        self.altitude_m = altitude_m
        self.omega0_rad_s = omega0_rad_s
        self.phi_m_s2 = phi_m_s2
        self.orbital_rate_rad_s = orbital_rate_rad_s

    def __repr__(self) -> str:
        return (f"SimulationCase(altitude {self.altitude_m / 1e3:g} km, controller {self.controller.name!r}, "
                f"{self.settings.duration_s / self.model.orbit.period_s:g} periods, beam force {self.beam_force_source!r})")

    def derived(self) -> dict[str, Any]:
        w0, om, phi = self.omega0_rad_s, self.orbital_rate_rad_s, self.phi_m_s2
        out = {
            "altitude_km": self.altitude_m / 1e3,
            "period_s": self.model.orbit.period_s,
            "shepherd_area_m2": self.model.shepherd.area_m2,
            "omega0_rad_s": w0,
            "orbital_rate_rad_s": om,
            "phi_m_s2": phi,
            "controller": self.controller.name,
            "formula_amplitude_m": float(forced_amplitude_m(phi, w0, om)),  # seed 000, eq. (9)
            "formula_impulse_per_orbit_Ns": float(impulse_per_orbit_Ns(self.model.shepherd.mass_kg, phi, om)),  # eq. (12)
            "beam_force_source": self.beam_force_source,
            "beam_force_N": [float(v) for v in self.model.beam_force_N],
            "main_thrust_force_N": [float(v) for v in self.model.main_thrust_force_N],
        }
        fld = self.model.beam_force_field
        if fld is not None:
            out.update({
                "beam_force_update": fld.update,
                "beam_thrust_N": fld.beam_thrust_N,
                "intercepted_fraction": float(fld.nominal_result.intercepted_fraction),
                "beam_force_thruster_frame_N": [float(v) for v in fld.nominal_result.force_N],
                "thruster_frame_axes": fld.rotation.tolist(),
                "beam_force_interpolation_error_N": fld.interpolation_error_N,
            })
        return out


def _check_samples(t, periods: float, spp: int, period_s: float) -> None:
    """The size budget of the samples and of the zero-order hold's segments (:mod:`ionshepherd.io.sizes`)."""
    est = sizes.simulation_estimate(sizes.simulation_samples(periods, spp))
    if not sizes.fits(est.bytes):
        allowed = sizes.memory_limit_bytes() / sizes.BYTES_PER["simulation_sample"]
        if spp > 400 and sizes.fits(sizes.simulation_estimate(sizes.simulation_samples(periods, 400)).bytes):
            sizes.check(t, "samples_per_period", est, f"samples_per_period <= {int(allowed / periods)}")
        sizes.check(t, "duration_periods", est, f"duration_periods <= {allowed / spp:.3g} at samples_per_period = {spp}")
    if "update_interval_s" in t:
        dt = t.float("update_interval_s", 0.0, unit="s", nonnegative=True)
        if dt > 0:
            seg = sizes.hold_segments_estimate(periods * period_s / dt)
            allowed = sizes.memory_limit_bytes() / sizes.BYTES_PER["hold_segment"]
            sizes.check(t, "update_interval_s", seg, f"update_interval_s >= {periods * period_s / allowed:.3g} s "
                        "(or 0: no hold)")


def read_simulation(sc: Scenario):
    """Build the simulator inputs from a scenario (the budget tables plus [simulation]).

    With ``[detumbling]`` the case is a :class:`DetumblingCase` (the beam and the target only); with
    ``[estimator]`` a :class:`ClosedLoopCase` (the pair flown on the force estimated on board);
    otherwise a :class:`SimulationCase`.

    Raises
    ------
    ScenarioError
        For a missing, unknown or bad key, naming the table and key.
    """
    from .closed_loop import read_closed_loop, read_detumbling

    if "detumbling" in sc:
        return read_detumbling(sc)
    if "estimator" in sc:
        return read_closed_loop(sc, read_pair_simulation(sc))
    return read_pair_simulation(sc)


def read_pair_simulation(sc: Scenario) -> SimulationCase:
    """The pair's simulation from the budget tables plus [simulation] (what :func:`read_simulation` reads by default).

    Raises
    ------
    ScenarioError
        For a missing, unknown or bad key, naming the table and key.
    """
    bc = read_budget(sc, check_compensation=False)
    t = sc.table("simulation")
    t.check_unknown(SIMULATION_KEYS)
    h = t.float("altitude_km", unit="km", positive=True) * 1e3
    ecc = t.float("eccentricity", 0.0, min=0.0)
    if ecc >= 1:
        raise t.error("eccentricity", f"got {ecc!r}", "0 <= e < 1 (an ellipse)")
    R = bc.constants.earth_radius_m
    a = R + h
    if a * (1 - ecc) - R <= 100e3:
        if h <= 100e3:  # the altitude itself is below the perigee limit, whatever the eccentricity
            raise t.error("altitude_km", f"got {h / 1e3:g} km: the perigee would be below 100 km",
                          "an altitude above 100 km (the linearised model needs a reference orbit above the "
                          "dense atmosphere)")
        raise t.error("eccentricity", f"the perigee is at {(a * (1 - ecc) - R) / 1e3:.1f} km", "a perigee above 100 km")
    orbit = ReferenceOrbit(a, ecc, bc.inclination_rad, math.radians(t.float("argument_of_perigee_deg", 0.0, unit="deg")),
                           bc.constants.mu_m3_s2)
    om = orbit.mean_motion_rad_s
    if "shepherd_area_m2" in t:
        area = t.float("shepherd_area_m2", unit="m^2", nonnegative=True)
        plates = max(0.0, min(area - bc.shepherd.area_m2, bc.compensator_area_m2))
    else:
        try:
            area = float(budget.compute_profile(bc, [h]).shepherd_area_m2[0])
        except InputError as exc:  # the compensator's deployment needs a compensation force somewhere
            sh = sc.table("shepherd")
            key = exc.field if exc.field in sh and "never positive" not in exc.problem else "main_thrust_N"
            raise sh.error(key, f"{exc.problem} (with main_thrust_N = {bc.main_thrust_N:g} N), so the "
                           "compensator's deployment k_ac is undefined",
                           "a main thrust above the differential drag, or [simulation] shepherd_area_m2") from None
        plates = area - bc.shepherd.area_m2
    shepherd = BallisticBody(bc.shepherd.mass_kg, area, bc.shepherd.drag_coefficient)
    debris = BallisticBody(bc.debris.mass_kg, bc.debris.area_m2, bc.debris.drag_coefficient)
    rho = float(np.asarray(bc.atmosphere.density_kg_m3(h)))
    phi = float(budget.phi_m_s2(rho, a, shepherd.ballistic_coefficient_m2_kg, debris.ballistic_coefficient_m2_kg,
                                bc.inclination_rad, constants=bc.constants, air_velocity=bc.air_velocity))
    if "omega0_rad_s" in t:
        w0 = t.float("omega0_rad_s", unit="rad/s", positive=True, max=1.0)  # a 1 s time constant: beyond, stiff
    else:
        w0 = float(budget.choose_omega0(phi, om, bc.max_amplitude_m, bc.damping_time_periods).omega0_rad_s)
    w_in = t.float("inplane_omega0_rad_s", w0, unit="rad/s", positive=True, max=1.0)
    nominal = t.array("nominal_position_m", np.array([0.0, -20.0, 0.0]), shape=(3,), unit="m")
    if np.linalg.norm(nominal) == 0:
        raise t.error("nominal_position_m", "is [0, 0, 0]", "the debris' nominal position, away from the shepherd")
    source = t.str("beam_force", "constant", choices=BEAM_FORCE_SOURCES)
    fld = None
    if source == "constant":
        for key in ("beam_force_update", "beam_force_table_half_size_m", "beam_force_table_points"):
            if key in t:
                raise t.error(key, "is used only with beam_force = 'scenario'", "remove it, or set beam_force = 'scenario'")
        beam_default = bc.main_thrust_N * nominal / np.linalg.norm(nominal)  # whole thrust along the beam
        beam = t.array("beam_force_N", beam_default, shape=(3,), unit="N")
    else:
        if "beam_force_N" in t:
            raise t.error("beam_force_N", "given with beam_force = 'scenario'",
                          "remove beam_force_N (the force comes from [beam], [target], [pose], [force]) "
                          "or set beam_force = 'constant'")
        beam = None
        fld = beam_force_field_from_scenario(sc, t, nominal, bc.main_thrust_N)
    lim = np.full(3, math.inf)
    if "max_control_force_N" in t:
        v = t.raw("max_control_force_N")
        lim = (np.full(3, t.float("max_control_force_N", unit="N", positive=True)) if not isinstance(v, list)
               else t.array("max_control_force_N", shape=(3,), unit="N", positive=True))
    model = PairModel(orbit, shepherd, debris, bc.atmosphere, earth_radius_m=R,
                      earth_rotation_rate_rad_s=bc.constants.earth_rotation_rate_rad_s,
                      beam_force_N=beam, nominal_position_m=nominal, compensation=t.bool("compensation", True),
                      compensation_max_thrust_N=bc.compensation_max_thrust_N or math.inf,
                      compensator_area_m2=plates, beam_force_field=fld)
    name = t.str("controller", "binomial", choices=CONTROLLERS)
    oop = BinomialOutOfPlane(w0) if name != "none" else None
    inplane = {"binomial-xyz": BinomialInPlane(w_in) if name == "binomial-xyz" else None,
               "binomial-lqr": LqrInPlane(om) if name == "binomial-lqr" else None}.get(name)
    controller = Controller(out_of_plane=oop, in_plane=inplane, max_force_N=lim,
                            update_interval_s=t.float("update_interval_s", 0.0, unit="s", nonnegative=True),
                            name=name)
    box = t.array("box_half_size_m", None, shape=(3,), unit="m", positive=True)
    half = t.float("beam_half_angle_deg", None, unit="deg", positive=True, max=89.9)
    periods = t.float("duration_periods", 10.0, unit="orbital periods", positive=True, max=1e5)
    spp = t.int("samples_per_period", 400, min=8, max=100000)
    _check_samples(t, periods, spp, orbit.period_s)
    settings = SimulationSettings(
        duration_s=periods * orbit.period_s,
        initial_offset_m=t.array("initial_offset_m", np.zeros(3), shape=(3,), unit="m"),
        initial_velocity_m_s=t.array("initial_velocity_m_s", np.zeros(3), shape=(3,), unit="m/s"),
        initial_true_anomaly_rad=math.radians(t.float("initial_true_anomaly_deg", 0.0, unit="deg")),
        rtol=t.float("rtol", 1e-9, positive=True, max=1e-2),
        atol=t.float("atol", 1e-10, unit="m, m/s", positive=True, max=1e-3),  # a millimetre: the station keeping is at centimetres
        samples_per_period=spp,
        box_half_size_m=None if box is None else tuple(box),
        beam_half_angle_rad=None if half is None else math.radians(half),
    )
    try:
        check_linearisation(model, settings)
    except InputError as exc:
        raise t.error(exc.field, exc.problem, exc.fix) from None
    case = SimulationCase(model, controller, settings, altitude_m=h, omega0_rad_s=w0, phi_m_s2=phi,
                          orbital_rate_rad_s=om, beam_force_source=source)
    case.isp_s = (bc.control_isp_s, bc.compensation_isp_s)
    return case


def beam_force_field_from_scenario(sc: Scenario, t, nominal_m: np.ndarray, main_thrust_N: float) -> BeamForceField:
    """``[simulation] beam_force = "scenario"``: the beam force from ``[beam]``, ``[target]``, ``[pose]``, ``[force]``.

    ``[pose]`` is the debris at its nominal position, in the thruster frame (one pose; default: on the
    axis at |nominal_position_m|, body axes along the thruster axes); ``[force]`` is optional.  The
    beam's momentum flux must match ``[shepherd] main_thrust_N`` to 1%
    (:data:`THRUST_MATCH_TOLERANCE`): the budget sizes the compensator for that thrust.
    """
    for name in ("beam", "target"):
        if name not in sc:
            raise t.error("beam_force", f"is 'scenario' but the file has no [{name}] table",
                          "add [beam] and [target] (and [pose], [force]; docs/scenario.md), or beam_force = 'constant'")
    plume, f = plume_from_table(sc.table("beam"))
    target = target_from_table(sc.table("target"))
    if "pose" in sc:
        pt = sc.table("pose")
        pos, rot, batch = poses_from_table(pt)
        if batch:
            raise pt.error("position_m", "is a list (a batch of poses)", "one pose: the debris at its nominal position")
        pose = Pose(pos[0], rot[0])
    else:
        pose = Pose(np.array([0.0, 0.0, float(np.linalg.norm(nominal_m))]), np.eye(3))
    settings = force_settings_from_table(sc.table("force", required=False))
    T = plume.momentum_flux_N
    if abs(T - main_thrust_N) > THRUST_MATCH_TOLERANCE * main_thrust_N:
        raise sc.table("shepherd").error(
            "main_thrust_N", f"is {main_thrust_N:g} N but the [beam]'s momentum flux (the main thrust) is {T:.6g} N",
            f"main_thrust_N = {T:.6g}, or a [beam] whose flux 2 pi m n0 u0^2 R0^2 / C is {main_thrust_N:g} N "
            f"(within {THRUST_MATCH_TOLERANCE:.0%}: the compensator is sized for main_thrust_N)")
    update = t.str("beam_force_update", "nominal", choices=BEAM_FORCE_UPDATES)
    half = t.array("beam_force_table_half_size_m", np.ones(3), shape=(3,), unit="m", positive=True)
    points = t.int("beam_force_table_points", 7, min=3, max=41)
    if points % 2 == 0:
        raise t.error("beam_force_table_points", f"got {points}", "an odd number (the nominal pose must be a node)")
    try:
        return BeamForceField(target, plume, pose, tuple(nominal_m), settings.method, settings.contour,
                              settings.method_options(), settings.concave_ratio, f, update, tuple(half), points)
    except InputError as exc:
        raise t.error("beam_force", f"evaluating the beam force failed: {exc}",
                      "a [pose] (and beam_force_table_half_size_m) that keeps the target in front of the thruster") from None
