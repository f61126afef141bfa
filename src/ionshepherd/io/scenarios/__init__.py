"""Scenario readers: one module per domain, one naming convention (``read_<command>(scenario) -> case``).

========================  ==========================================  =============================
reader                    tables                                      case
========================  ==========================================  =============================
:func:`read_force`        [beam], [target], [pose], [force]           :class:`ForceCase`
:func:`read_image_force`  [beam], [camera], [force]                   :class:`ImageForceCase`
:func:`read_render`       [target], [pose], [camera], [render]        :class:`RenderCase`
:func:`read_camera`       all six above                               :class:`CameraCase`
:func:`read_budget`       [orbit], [atmosphere], [shepherd], [debris],  ``BudgetCase``
                          [compensator], [out_of_plane]
:func:`read_simulation`   the budget tables and [simulation]          :class:`SimulationCase`
:func:`read_campaign`     the budget tables, [beam], [target],        :class:`CampaignScenario`
                          [campaign]
========================  ==========================================  =============================

The keys of every table are in :mod:`.tables`; a reader validates and builds, it does no heavy work.
"""

from __future__ import annotations

from ..scenario import Scenario, Section, load_scenario
from .beam import ForceCase, ForceSettings, read_force
from .budget import read_budget
from .camera import CameraCase, ImageForceCase, RenderCase, read_camera, read_image_force, read_render
from .campaign import CampaignScenario, read_campaign
from .simulation import SimulationCase, read_simulation

__all__ = ["Scenario", "Section", "load_scenario", "ForceCase", "ForceSettings", "read_force", "read_budget",
           "CameraCase", "ImageForceCase", "RenderCase", "read_camera", "read_image_force", "read_render",
           "CampaignScenario", "read_campaign", "SimulationCase", "read_simulation"]
