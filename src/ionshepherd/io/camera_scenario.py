"""Transitional re-export: the camera tables' reader moved to :mod:`ionshepherd.io.scenarios.camera`."""

from .scenarios.camera import *  # noqa: F401,F403  # transitional re-export
from .scenarios.camera import ImageForceCase as ImageForceScenario  # noqa: F401  # transitional re-export
from .scenarios.camera import RenderCase as RenderScenario  # noqa: F401  # transitional re-export
from .scenarios.camera import read_image_force as load_image_force_scenario  # noqa: F401  # transitional re-export
from .scenarios.camera import read_render as load_render_scenario  # noqa: F401  # transitional re-export
from .scenarios.tables import CAMERA_KEYS, RENDER_KEYS  # noqa: F401  # transitional re-export
