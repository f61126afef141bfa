"""Transitional re-exports: the campaign's geometry now lives where each concept belongs.

ForceTable and friends: :mod:`ionshepherd.beam.force.table`; rotations and quaternions:
:mod:`ionshepherd.frames`; the Sun, the Julian date and the shadow: :mod:`ionshepherd.orbit.ephemeris`;
the solid's inertia: :mod:`ionshepherd.mission.campaign.case`.
"""

from ..beam.force.table import ForceTable, ForceTableSpec, build_force_table, constant_force_table  # noqa: F401
from ..frames import basis_from_direction, matrix_from_quat, quat_from_matrix, quat_multiply  # noqa: F401
from ..orbit.ephemeris import J2000_JD, in_cylindrical_shadow, julian_date, sun_direction_eci  # noqa: F401
from .campaign.case import solid_inertia_kg_m2  # noqa: F401
