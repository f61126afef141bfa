"""The shepherd-debris pair: its physics (:class:`PairModel`) and its feedback control (:class:`Controller`).

Forces (all constant in the orbital frame unless stated)
---------------------------------------------------------
on the debris : the beam force, either the constant ``beam_force_N`` or a beam-force field
    (:class:`ionshepherd.mission.beam_field.BeamForceField`: the force methods of seed 001 on a
    target in the plume, at the nominal position or following the debris' position), and its drag;
on the shepherd : the main thruster's reaction ``main_thrust_force_N`` (default minus the beam force,
    i.e. the whole thrust is transferred; with a field, minus the beam's whole momentum flux along
    the beam axis, whatever part of it the debris intercepts), the compensation thruster (along -y,
    seed 000's F_c, :func:`ionshepherd.orbit.control.compensation_force_N`, limited to its maximum),
    its drag (the area includes the compensator: S^s = S^sc + k_ac S^a) and the control force
    F = -m^s u, saturated per axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from ..constants import EARTH_EQUATORIAL_RADIUS_M, EARTH_ROTATION_RATE_RAD_S
from ..errors import InputError
from .atmosphere import density_function
from .control import BinomialInPlane, BinomialOutOfPlane, LqrInPlane
from .kepler import ReferenceOrbit
from .relative import BallisticBody

__all__ = ["PairModel", "Controller"]


def _vec3(name: str, value, *, allow_inf: bool = False) -> tuple[float, float, float]:
    arr = np.asarray(value, dtype=float)
    if arr.shape == ():
        arr = np.full(3, float(arr))
    if arr.shape != (3,):
        raise InputError(name, f"got shape {arr.shape}", "three numbers [x, y, z] in the orbital frame")
    ok = ~np.isnan(arr) if allow_inf else np.isfinite(arr)
    if not np.all(ok):
        raise InputError(name, f"got {arr.tolist()}", "finite numbers")
    return tuple(float(v) for v in arr)  # type: ignore[return-value]


#: What the simulator asks of a beam-force field (:class:`ionshepherd.mission.beam_field.BeamForceField`
#: provides it; the orbit layer knows nothing of the plume or the target).
_FIELD_PROTOCOL = ("nominal_position_m", "nominal_force_N", "main_thrust_force_N", "follows_position", "force_N",
                   "inside_table")


@dataclass(frozen=True)
class PairModel:
    """Everything physical about the pair: orbit, bodies, atmosphere, beam and thrusters.

    Parameters
    ----------
    orbit : ReferenceOrbit
        The shepherd's Keplerian reference orbit.
    shepherd, debris : BallisticBody
        Masses and aerodynamic properties; the shepherd's area includes the deployed compensator.
    atmosphere : object or callable
        An atmosphere model with ``density_kg_m3(altitude_m)`` or a plain callable.
    earth_radius_m : float
        Sphere the altitudes are measured from, m (default the WGS 84 equatorial radius; seed 000
        used 6371 km, which its example files and the report set explicitly).
    earth_rotation_rate_rad_s : float
        Rotation rate of the atmosphere, rad/s.
    beam_force_N : sequence of 3 floats, optional
        Constant force of the ion beam on the debris, orbital frame, N (seed 000: the whole main
        thrust along the line to the debris; default [0, -0.031, 0] for a debris behind the
        shepherd).  Not with ``beam_force_field``, which sets it to the field's nominal force.
    main_thrust_force_N : sequence of 3 floats, optional
        Reaction of the main thruster on the shepherd, N (default: minus ``beam_force_N``; with a
        field, minus the beam's momentum flux along the beam axis).
    beam_force_field : BeamForceField, optional
        The beam force from a force method of the plume (:class:`BeamForceField`), at the nominal
        position or following the debris; its ``nominal_position_m`` must be this model's.
    nominal_position_m : sequence of 3 floats
        The debris' nominal position relative to the shepherd, m (default [0, -20, 0]).
    compensation : bool
        Fly the compensation thruster (seed 000's in-plane compensation; default True).
    compensation_max_thrust_N : float
        Its maximum thrust T_epc, N (default unlimited).
    compensator_area_m2 : float
        The part of the shepherd's area that is the compensator's plates as deployed (k_ac S_a), m^2
        (default 0).  Turning them towards the flow can give back up to their whole drag, so the
        compensation force can also be positive (seed 000's regulation of k_ac once the thruster is off).
    """

    orbit: ReferenceOrbit
    shepherd: BallisticBody
    debris: BallisticBody
    atmosphere: Any
    earth_radius_m: float = EARTH_EQUATORIAL_RADIUS_M
    earth_rotation_rate_rad_s: float = EARTH_ROTATION_RATE_RAD_S
    beam_force_N: Sequence[float] | None = None
    main_thrust_force_N: Sequence[float] | None = None
    nominal_position_m: Sequence[float] = (0.0, -20.0, 0.0)
    compensation: bool = True
    compensation_max_thrust_N: float = math.inf
    compensator_area_m2: float = 0.0
    beam_force_field: Any = None

    def __post_init__(self):
        if not (0.0 <= self.compensator_area_m2 <= self.shepherd.area_m2):
            raise InputError("compensator_area_m2", f"got {self.compensator_area_m2!r}",
                             f"between 0 and the shepherd's area ({self.shepherd.area_m2:g} m^2)")
        object.__setattr__(self, "nominal_position_m", _vec3("nominal_position_m", self.nominal_position_m))
        fld = self.beam_force_field
        main = self.main_thrust_force_N
        if fld is not None:
            missing = [a for a in _FIELD_PROTOCOL if not hasattr(fld, a)]
            if missing:
                raise InputError("beam_force_field", f"got {type(fld).__name__} (no {', '.join(missing)})",
                                 "an ionshepherd.mission.beam_field.BeamForceField or None")
            if self.beam_force_N is not None:
                raise InputError("beam_force_N", "given together with beam_force_field",
                                 "one of them: a constant force, or the field")
            if not np.allclose(fld.nominal_position_m, self.nominal_position_m, rtol=0, atol=1e-12):
                raise InputError("beam_force_field", f"built for L_n = {list(fld.nominal_position_m)}, the model's is "
                                 f"{list(self.nominal_position_m)}", "the same nominal_position_m for both")
            object.__setattr__(self, "beam_force_N", _vec3("beam_force_N", fld.nominal_force_N))
            if main is None:
                main = fld.main_thrust_force_N
        else:
            beam = (0.0, -0.031, 0.0) if self.beam_force_N is None else self.beam_force_N
            object.__setattr__(self, "beam_force_N", _vec3("beam_force_N", beam))
        main = tuple(-f for f in self.beam_force_N) if main is None else _vec3("main_thrust_force_N", main)
        object.__setattr__(self, "main_thrust_force_N", main)
        if not (self.compensation_max_thrust_N > 0):
            raise InputError("compensation_max_thrust_N", f"got {self.compensation_max_thrust_N!r}",
                             "a positive thrust in N (or inf for no limit)")
        density_function(self.atmosphere)  # validates the model

    @property
    def beam_direction(self) -> np.ndarray:
        """Unit vector of the beam axis: from the shepherd to the nominal debris position."""
        L = np.asarray(self.nominal_position_m)
        n = np.linalg.norm(L)
        if n == 0:
            raise InputError("nominal_position_m", "is [0, 0, 0]", "the debris' nominal position, away from the shepherd")
        return L / n


@dataclass(frozen=True)
class Controller:
    """The feedback part of the control and its implementation limits.

    Parameters
    ----------
    out_of_plane : BinomialOutOfPlane or None
        Seed 000's eq. (7), or None (no out-of-plane control: the seed's figures 9, 11, 13).
    in_plane : BinomialInPlane, LqrInPlane or None
        An in-plane position law, or None (the seed: compensation only).
    max_force_N : float or 3 floats
        Thrust limit of the control force on the shepherd per axis, N (default unlimited).
    update_interval_s : float
        0 (default) for continuous control; otherwise the control is computed every this many
        seconds and held constant in between (zero-order hold).
    name : str
        Label for reports.
    """

    out_of_plane: BinomialOutOfPlane | None = None
    in_plane: BinomialInPlane | LqrInPlane | None = None
    max_force_N: Any = math.inf
    update_interval_s: float = 0.0
    name: str = ""

    def __post_init__(self):
        lim = _vec3("max_force_N", self.max_force_N, allow_inf=True)
        if any(v <= 0 for v in lim):
            raise InputError("max_force_N", f"got {list(lim)}", "positive thrust limits in N (inf for none)")
        object.__setattr__(self, "max_force_N", lim)
        if not (math.isfinite(self.update_interval_s) and self.update_interval_s >= 0):
            raise InputError("update_interval_s", f"got {self.update_interval_s!r}",
                             "0 for continuous control or a positive interval in s")

    @property
    def active(self) -> bool:
        return self.out_of_plane is not None or self.in_plane is not None
