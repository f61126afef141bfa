"""The whole de-orbit campaign in one closed-loop simulation: orbit decay, thrusters, compensator, attitude.

A shepherd of mass m_s flies beside a debris object of mass m_d at a nominal relative position L_n in
the orbital frame (seed 000's frame Oxyz: x radial, y transverse, z along the orbital angular
momentum; default L_n = [0, -20, 0] m, the debris behind), and aims its ion beam of thrust T at the
debris.  The beam brakes the debris (force F_b, a share eta of T along the beam: the momentum-transfer
efficiency), the reaction -T pushes the shepherd forward, and drag acts on both.  The shepherd keeps
formation with

* a compensation thruster along -y and an aerodynamic compensator (plates of area S_a) following seed
  000's budget logic (:mod:`ionshepherd.mission.budget`): the along-track force the shepherd needs is

      F_c = T + (m_s/m_d) (eta T + D_d) - D_s,

  (seed 000's F_c = T_ep (1 + m_s/m_d) - F_s + (m_s/m_d) F_d with the beam's share eta; Bombardelli &
  Pelaez 2011's compensation thrust T (1 + eta m_s/m_d) without drag), the compensator gives up to its
  full drag F_ac (k_ac = 1, the thruster gives max(F_c - F_ac, 0) = k_ec T_epc), and once the thruster
  is off the plates turn to give exactly F_c (k_ac = F_c/F_ac, plate angle arcsin k_ac);
* control thrusters for everything else: the radial and out-of-plane differential forces (the rotating
  atmosphere's Phi cos(Omega t), seed 000 eq. (5)) and any along-track remainder (a limited or
  eclipsed compensation thruster, a shepherd whose own drag exceeds what is needed).

Two fidelities share one :class:`CampaignCase`:

``"averaged"`` (:func:`averaged_rates`)
    The debris' orbit (a, e cos w, e sin w, i, RAAN) under the orbit-averaged Gauss variational
    equations (Vallado, 4th ed., eqs. 9-24; Battin 1999, section 10.5) in the radial/transverse/normal
    form, the average taken over the mean anomaly by the periodic trapezoid rule on the eccentric
    anomaly (spectrally accurate, near-circular and eccentric alike).  At each node: the beam force
    (the attitude-averaged G of :mod:`ionshepherd.beam.force.table`, or a constant efficiency), drag on both
    bodies relative to the rotating atmosphere, the shadow (thrusters off), and the shepherd's
    thrusters as above.  The formation is assumed perfectly kept, so the shepherd's thrusters supply
    exactly m_s times the debris' perturbing acceleration minus the shepherd's own forces.
``"resolved"`` (:func:`resolved_segment`)
    The shepherd's orbit (two-body + drag + its thrusters, Cartesian ECI), the debris' position
    relative to it (exact gravity difference, no linearisation), the debris' attitude (quaternion and
    Euler's equations under the beam torque tau = F x B and the gravity-gradient torque
    3 mu/r^5 (r_b x I r_b)), with the beam force from the actual attitude (a table look-up of the
    contour method), the seed's binomial out-of-plane law (eq. 7, Omega0 rescheduled each segment
    from the current altitude as the budget chooses it), an in-plane law, thrust limits, the beam aimed
    at the debris (pointing limit optional), and minimum/maximum distance events.

What the averaged model neglects (quantified in ``docs/campaign.md`` on the examples): the relative
motion (the formation is perfect, so the controls' transient and damping costs are absent), the
attitude dynamics (the spin axis is inertially fixed and the spin steady; beam and gravity-gradient
torques do not change it), the correlation between the shadow and the attitude/orbit phase, and the
short-periodic terms of the orbit.

Flight fidelity (issue 14), in both fidelities:

* the shepherd's mass falls as every thruster (beam, compensation, control) burns propellant at its
  specific impulse, dm_s/dt = -sum_k |F_k| / (g0 Isp_k); the mass is carried by the state's impulse
  accumulators (m_s = m_s0 - sum_k I_k / (g0 Isp_k)) and enters F_c (through
  :func:`~ionshepherd.orbit.control.compensation_force_N` called with the current mass), the control
  forces and the shepherd's acceleration at every evaluation; the debris' mass is constant.  A tank
  (``propellant_kg``) that runs dry stops the campaign (:data:`STATUS_TANK_EMPTY`).
  ``mass_depletion = False`` holds the mass (the seeds' assumption);
* Earth's zonal field (``gravity = "J2"`` or ``"J2-J4"``, :mod:`ionshepherd.orbit.gravity`): the
  averaged model adds J2's secular node and perigee rates (the Sun geometry and the shadow then follow
  the precessing plane) and, for "J2-J4", the orbit average of J3's and J4's acceleration; the resolved
  model integrates the full zonal acceleration on both bodies, the relative motion feeling the exact
  difference a_Z(r_s + rho) - a_Z(r_s), and measures its altitude by the orbital energy including the
  zonal potential (conserved by it);
* an atmosphere with ``at_epoch(julian_date_utc)`` (space weather) is replaced, for each segment, by
  the static atmosphere it returns for the segment's start (:func:`segment_atmosphere`).

The force estimated on board (issue 15, :mod:`.estimate`): with a :class:`CampaignEstimator` on the
case, the resolved model's compensation and a lateral feed-forward use the truth, the camera's estimate
(seed 001's photo pipeline tabulated over the beam direction by
:func:`~ionshepherd.mission.onboard.camera_table.build_camera_table`), the nominal mean force or the
filtered camera, while the debris feels the true force; :func:`compare_campaign_estimators` runs each.

The campaign advances in segments (default one day); each segment is one independent integration
from the state at its start, so a campaign interrupted between segments and resumed from a
:class:`CampaignState` continues bit for bit.  Nothing here reads or writes files.
"""

from __future__ import annotations

from ...orbit.control import compensation_force_N
from ...orbit.kepler import edelbaum_delta_v_m_s
from .averaged import averaged_rates, mean_beam_force_per_thrust
from .case import (ACCUMULATORS, COMPLETE_STATUSES, GRAVITY_MODELS, IN_PLANE_CONTROLLERS, MODES,
                   PROPELLANT_WARNING_FRACTION, STATUS_MAX_DURATION, STATUS_NOT_ELLIPTIC, STATUS_RISING,
                   STATUS_MASS_SPENT, STATUS_TANK_EMPTY, CampaignCase, propellant_used_kg, shepherd_mass_kg, solid_inertia_kg_m2,
                   with_changes)
from .estimate import ESTIMATORS, CampaignEstimator, EstimatorComparison, compare_campaign_estimators
from .integrate import run_campaign, run_windows, segment_atmosphere
from .result import CampaignResult, WindowComparison, atmosphere_name
from .state import CampaignState, initial_state, resolved_semi_major_axis_m, zonal_potential_m2_s2

__all__ = [
    "MODES",
    "IN_PLANE_CONTROLLERS",
    "ACCUMULATORS",
    "CampaignCase",
    "CampaignState",
    "CampaignResult",
    "WindowComparison",
    "compensation_force_N",
    "mean_beam_force_per_thrust",
    "averaged_rates",
    "initial_state",
    "run_campaign",
    "run_windows",
    "with_changes",
    "solid_inertia_kg_m2",
    "edelbaum_delta_v_m_s",
    "PROPELLANT_WARNING_FRACTION",
    "STATUS_MAX_DURATION",
    "COMPLETE_STATUSES",
    "STATUS_NOT_ELLIPTIC",
    "STATUS_RISING",
    "STATUS_TANK_EMPTY",
    "STATUS_MASS_SPENT",
    "GRAVITY_MODELS",
    "shepherd_mass_kg",
    "propellant_used_kg",
    "segment_atmosphere",
    "atmosphere_name",
    "resolved_semi_major_axis_m",
    "zonal_potential_m2_s2",
    "ESTIMATORS",
    "CampaignEstimator",
    "EstimatorComparison",
    "compare_campaign_estimators",
]
