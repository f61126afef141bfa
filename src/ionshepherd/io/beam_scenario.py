"""Transitional re-export: the beam tables' reader moved to :mod:`ionshepherd.io.scenarios.beam`."""

from .scenarios.beam import *  # noqa: F401,F403  # transitional re-export
from .scenarios.beam import ForceCase as ForceScenario  # noqa: F401  # transitional re-export
from .scenarios.beam import read_force as load_force_scenario  # noqa: F401  # transitional re-export
from .scenarios.beam import _wrap  # noqa: F401  # transitional re-export
from .scenarios.tables import (BEAM_KEYS, FORCE_KEYS, KNOWN_TABLES, PART_KEYS, POSE_KEYS,  # noqa: F401
                               TARGET_KEYS)  # transitional re-export
