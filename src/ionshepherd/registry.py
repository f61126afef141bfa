"""The commands as data: what each reads from a scenario and how it runs (the layer between ``io`` and ``sweep``).

:data:`COMMANDS` maps a command's name to a :class:`Command`: ``read`` turns a
:class:`~ionshepherd.io.scenario.Scenario` into the command's case (:mod:`ionshepherd.io.scenarios`),
``run`` turns the case into a result object whose ``as_dict()`` is exactly what
``ionshepherd COMMAND FILE --json`` prints (:mod:`ionshepherd.io.results`; ``budget`` returns the
library's :class:`~ionshepherd.mission.budget.BudgetResult`).  :func:`run_scenario` does both.

==========  ====================================  ===============================================
command     options (as the command-line flags)   result
==========  ====================================  ===============================================
force       method, contour, image (a photo)      ForceRun (ImageForceRun with ``image``)
render                                            RenderRun (the PNG is written by the command)
budget                                            BudgetResult
simulate    series, progress                      SimulationRun
campaign    mode, state, on_segment,              CampaignRun (with the windows of ``[campaign]
            max_segments, progress, windows        windows_km`` when it completes)
camera      noise_seed                            CameraRun (the sweep's photo -> force check)
==========  ====================================  ===============================================

``camera`` is not a command-line command: it renders the target as the camera sees it, takes the
force from that photo (seed 001, eqs. 15-19) and compares it with the true force.
"""

from __future__ import annotations

import math
import os
import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Mapping

from .errors import InputError, IonShepherdError, ScenarioError
from .io.results import CameraRun, CampaignRun, ForceRun, ImageForceRun, RenderRun, SimulationRun
from .io.scenario import Scenario, load_scenario
from .io.scenarios.tables import (BEAM_KEYS, CAMERA_KEYS, CAMPAIGN_KEYS, FORCE_KEYS, POSE_KEYS, RENDER_KEYS,
                                  SIMULATION_KEYS, TABLES, TARGET_KEYS, ESTIMATOR_KEYS, DETUMBLING_KEYS,
                                  CAMPAIGN_ESTIMATOR_KEYS, TUMBLING_KEYS)

__all__ = ["Command", "COMMANDS", "run_scenario", "as_scenario_error", "campaign_windows", "PROJECTION_METHODS"]

# The readers, each imported when its command first reads a scenario: a command loads only its own
# reader and what that needs (``ionshepherd force`` does not import the orbit and campaign code).


def read_force(scenario: Scenario):
    """:func:`ionshepherd.io.scenarios.read_force` (imported on first use)."""
    from .io.scenarios.beam import read_force as read

    return read(scenario)


def read_render(scenario: Scenario):
    """:func:`ionshepherd.io.scenarios.read_render` (imported on first use)."""
    from .io.scenarios.camera import read_render as read

    return read(scenario)


def read_camera(scenario: Scenario):
    """:func:`ionshepherd.io.scenarios.read_camera` (imported on first use)."""
    from .io.scenarios.camera import read_camera as read

    return read(scenario)


def read_image_force(scenario: Scenario):
    """:func:`ionshepherd.io.scenarios.read_image_force` (imported on first use)."""
    from .io.scenarios.camera import read_image_force as read

    return read(scenario)


def read_budget(scenario: Scenario):
    """:func:`ionshepherd.io.scenarios.read_budget` (imported on first use)."""
    from .io.scenarios.budget import read_budget as read

    return read(scenario)


def read_simulation(scenario: Scenario):
    """:func:`ionshepherd.io.scenarios.read_simulation` (imported on first use)."""
    from .io.scenarios.simulation import read_simulation as read

    return read(scenario)


def read_campaign(scenario: Scenario):
    """:func:`ionshepherd.io.scenarios.read_campaign` (imported on first use)."""
    from .io.scenarios.campaign import read_campaign as read

    return read(scenario)


#: Methods that work on a contour (a photo gives a contour, not a surface): ``force --image``.
PROJECTION_METHODS = ("contour", "grid")


@dataclass(frozen=True)
class Command:
    """One command: its reader, its runner and the scenario tables (and keys) it reads.

    Attributes
    ----------
    name : str
    read : callable
        ``read(scenario) -> case`` (validation only, no heavy work).
    run : callable
        ``run(case, **options) -> result``; ``result.as_dict()`` is the command's ``--json`` object.
    help : str
    tables : dict
        Table -> the keys this command reads there (the sweep checks its parameters' keys against it).
    """

    name: str
    read: Callable[[Scenario], Any]
    run: Callable[..., Any]
    help: str
    tables: Mapping[str, tuple[str, ...]] = field(default_factory=dict)

    def __repr__(self) -> str:
        return f"Command({self.name!r}, tables {', '.join(self.tables)})"


def as_scenario_error(exc: InputError, source: str | None) -> ScenarioError:
    """Re-label a library error on ``pose.x`` / ``force.x`` / ``beam.x`` as the scenario's ``[pose] x``..."""
    table, _, key = exc.field.partition(".")
    if table in ("pose", "force", "beam", "target", "camera") and key:
        return ScenarioError(f"[{table}] {key}", exc.problem, exc.fix, source)
    return ScenarioError(exc.field, exc.problem, exc.fix, source)


# --- force ----------------------------------------------------------------------------------------


def _check_choice(option: str, value, choices) -> None:
    if value is not None and value not in choices:
        raise InputError(option, f"got {value!r}", "one of " + ", ".join(map(repr, choices)))


def _check_force_options(method=None, contour=None, image=None) -> None:
    from .beam.force import METHODS
    from .beam.projection import CONTOUR_KINDS

    _check_choice("--method", method, METHODS)
    _check_choice("--contour", contour, CONTOUR_KINDS)
    if image is not None and contour:
        raise InputError("--contour", "does not apply with --image: the photo gives the contour",
                         "drop --contour, or drop --image to use the mesh's contour")


def run_force(case, *, method: str | None = None, contour: str | None = None,
              image: str | os.PathLike | None = None):
    """The beam's force and torque on the target at each pose (seed 001, eqs. 12-14), or from a photo.

    Parameters
    ----------
    case : ForceCase or ImageForceCase
        :func:`~ionshepherd.io.scenarios.read_force`'s case; with ``image``,
        :func:`~ionshepherd.io.scenarios.read_image_force`'s.
    method, contour : str, optional
        Override ``[force] method`` / ``[force] contour`` (``--method``, ``--contour``).
    image : path, optional
        A photo (``--image``): the contour comes from it and the ``[camera]`` table (eqs. 15-19).

    Returns
    -------
    ForceRun or ImageForceRun
    """
    _check_force_options(method, contour, image)
    if image is not None:
        return _run_image_force(case, method, image)
    from .beam.force import beam_force, beam_force_batch

    settings = case.settings
    if method:
        settings = replace(settings, method=method)
    if contour:
        settings = replace(settings, contour=contour)
    try:
        if case.is_batch:  # every pose at once (vectorised for the contour method's convex hull)
            batch = beam_force_batch(case.target, case.positions_m, case.rotations, case.plume, contour=settings.contour,
                                     method=settings.method, projection_distance_m=case.projection_distance_m,
                                     concave_ratio=settings.concave_ratio, **settings.method_options())
            return ForceRun(case, settings.method, settings.contour, (), batch)
        result = beam_force(case.target, case.poses()[0], case.plume, method=settings.method, contour=settings.contour,
                            projection_distance_m=case.projection_distance_m, concave_ratio=settings.concave_ratio,
                            **settings.method_options())
    except InputError as exc:
        raise as_scenario_error(exc, case.source) from None
    return ForceRun(case, settings.method, settings.contour, (result,))


def _run_image_force(case, method: str | None, image) -> ImageForceRun:
    from .beam.camera import ImageContourWarning, force_from_image
    from .io.images import read_image

    settings = case.settings
    if method:
        settings = replace(settings, method=method)
    if settings.method not in PROJECTION_METHODS:
        raise ScenarioError("[force] method", f"{settings.method!r} needs the target's surface, which a photo does not give",
                            "one of " + ", ".join(map(repr, PROJECTION_METHODS)) + " with --image", case.source)
    grey = read_image(image)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ImageContourWarning)
        try:
            res = force_from_image(grey, case.camera.camera, case.plume, projection_distance_m=case.projection_distance_m,
                                   method=settings.method, **case.camera.pipeline_options(), **settings.method_options())
        except InputError as exc:  # the photo's own trouble names the photo, a setting's the scenario
            if exc.field == "image":
                raise ScenarioError("image", exc.problem, exc.fix, str(image)) from None
            raise as_scenario_error(exc, case.source) from None
    messages = []
    for w in caught:
        if issubclass(w.category, ImageContourWarning):
            messages.append(str(w.message))
        else:  # pragma: no cover - pass other warnings on
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return ImageForceRun(case, settings.method, str(image), grey, res, tuple(messages))


# --- render, camera -------------------------------------------------------------------------------


def run_render(case) -> RenderRun:
    """The synthetic photo of the target at the pose as the camera sees it (seed 001, eqs. 15-17)."""
    from .beam.camera import render

    try:
        return RenderRun(case, render(case.target, case.pose, case.camera.camera, **case.render.options))
    except InputError as exc:  # a target behind the thruster: [pose] position_m, as the force command says
        raise as_scenario_error(exc, case.source) from None


def run_camera(case, *, noise_seed: int | None = None) -> CameraRun:
    """Render the photo, take the force from it (eqs. 15-19) and the true force of the same method.

    ``noise_seed`` replaces ``[render] seed`` (each Monte Carlo case its own noise).
    """
    from .beam import camera as cam
    from .beam.force import beam_force

    rs, fs = case.render, case.image_force
    opts = dict(rs.render.options)
    if noise_seed is not None:
        opts["seed"] = int(noise_seed)
    img = cam.render(rs.target, rs.pose, rs.camera.camera, **opts)
    st = fs.settings
    est = cam.force_from_image(img, fs.camera.camera, fs.plume, projection_distance_m=fs.projection_distance_m,
                               method=st.method, **fs.camera.pipeline_options(), **st.method_options())
    true = beam_force(rs.target, rs.pose, fs.plume, method=st.method, contour=st.contour, projection_distance_m=fs.projection_distance_m,
                      concave_ratio=st.concave_ratio, **st.method_options())
    return CameraRun(est, true, st.contour, fs.plume.momentum_flux_N)


# --- budget, simulate, campaign -------------------------------------------------------------------


def run_budget(case):
    """Seed 000's compensator, thruster and out-of-plane budgets: :func:`~ionshepherd.mission.budget.compute_budget`."""
    import numpy as np

    from .mission.budget import compute_budget

    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):  # judged below, in one line
        res = compute_budget(case)
    d = res.as_dict()
    for group in ("impulse_Ns", "propellant_kg"):
        for name, v in (d.get(group) or {}).items():
            if v is None or not math.isfinite(v):
                raise IonShepherdError(f"budget: the {group} {name.replace('_', ' ')} is not finite: a mass, area, "
                                       "thrust, Isp or descent rate of the scenario is far outside a spacecraft's "
                                       "(fix: check the [shepherd], [debris], [orbit] and [atmosphere] values)")
    return res


def run_simulate(case, *, series: bool = False, progress: Callable[[float], None] | None = None) -> SimulationRun:
    """Integrate seed 000's relative equations (1)-(4) with the case's controller.

    ``series``: the JSON includes the time series (``--series``); ``progress(fraction)`` is called as
    the integration advances.
    """
    if hasattr(case, "run"):  # [estimator] (the closed loop) or [detumbling]: ionshepherd.io.scenarios.simulation
        return case.run(series=series, progress=progress)
    from .orbit.simulate import simulate

    res = simulate(case.model, case.controller, case.settings, progress=progress)
    return SimulationRun(case, res, series)


def campaign_windows(scenario, result) -> tuple | None:
    """The averaged-vs-resolved windows of ``[campaign] windows_km``, once the campaign is complete (else None)."""
    if not (scenario.windows_m and result.complete):
        return None
    from .mission.campaign import run_windows

    return tuple(run_windows(scenario.case, scenario.windows_m, scenario.window_s))


def run_campaign(scenario, *, mode: str | None = None, state=None, on_segment=None, max_segments: int | None = None,
                 progress: Callable[[float], None] | None = None, windows: bool = True) -> CampaignRun:
    """The whole de-orbit campaign (:func:`~ionshepherd.mission.campaign.run_campaign`).

    ``mode`` overrides ``[campaign] mode`` (``--mode``); ``state`` resumes from a checkpoint;
    ``on_segment(state)`` is called after each segment; ``windows=False`` leaves the windows out
    (the command computes them with :func:`campaign_windows` after writing its checkpoint).
    """
    from .mission.campaign import MODES
    from .mission.campaign import run_campaign as _run

    _check_choice("--mode", mode, MODES)
    if len(getattr(scenario, "estimators", None) or ()) > 1:  # [estimator] estimators: the comparison
        return scenario.compare(mode=mode, progress=progress)
    res = _run(scenario.case, mode=mode or scenario.mode, state=state, on_segment=on_segment, max_segments=max_segments,
               progress=progress)
    return CampaignRun(scenario, res, campaign_windows(scenario, res) if windows else None)


# --- the table --------------------------------------------------------------------------------------

_BEAM_TABLES = {"beam": BEAM_KEYS, "target": TARGET_KEYS, "pose": POSE_KEYS, "force": FORCE_KEYS}

#: The commands, by name.
COMMANDS: dict[str, Command] = {
    "force": Command("force", read_force, run_force, "force and torque of the beam on a target (seed 001)",
                     dict(_BEAM_TABLES)),
    "render": Command("render", read_render, run_render,
                      "synthetic camera photo of a scenario's target (seed 001, eqs. 15-17)",
                      {"target": TARGET_KEYS, "pose": POSE_KEYS, "camera": CAMERA_KEYS, "render": RENDER_KEYS}),
    "budget": Command("budget", read_budget, run_budget,
                      "compensator, thruster and out-of-plane impulse budgets (seed 000)", dict(TABLES)),
    "simulate": Command("simulate", read_simulation, run_simulate,
                        "simulate the relative motion of the shepherd and the debris (seed 000)",
                        {**TABLES, "simulation": SIMULATION_KEYS, **_BEAM_TABLES, "camera": CAMERA_KEYS,
                         "render": RENDER_KEYS, "estimator": ESTIMATOR_KEYS, "detumbling": DETUMBLING_KEYS,
                         "tumbling": TUMBLING_KEYS}),
    "campaign": Command("campaign", read_campaign, run_campaign,
                        "the whole de-orbit campaign: orbit decay, thrusters, compensator, attitude",
                        {**TABLES, "campaign": CAMPAIGN_KEYS, "beam": BEAM_KEYS, "target": TARGET_KEYS,
                         "camera": CAMERA_KEYS, "render": RENDER_KEYS, "estimator": CAMPAIGN_ESTIMATOR_KEYS}),
    "camera": Command("camera", read_camera, run_camera,
                      "the force from a synthetic photo against the true force (seed 001, eqs. 15-19)",
                      {**_BEAM_TABLES, "camera": CAMERA_KEYS, "render": RENDER_KEYS}),
}


def _as_scenario(scenario, source: str | None) -> Scenario:
    if isinstance(scenario, Scenario):
        return scenario if source is None else Scenario(scenario.data, source)
    if isinstance(scenario, Mapping):
        return Scenario(dict(scenario), source)
    if isinstance(scenario, (str, os.PathLike)):
        return load_scenario(Path(scenario))
    raise TypeError(f"scenario: got {type(scenario).__name__}; a path, a Scenario or a dict of tables")


def run_scenario(scenario, command: str, *, source: str | None = None, **options):
    """Read ``scenario`` for ``command`` and run it: ``run_scenario(p, c).as_dict()`` is ``ionshepherd c p --json``.

    Parameters
    ----------
    scenario : path, Scenario or dict
        A scenario file, a parsed :class:`~ionshepherd.io.scenario.Scenario`, or a dict of tables.
    command : str
        A key of :data:`COMMANDS`.
    source : str, optional
        For a dict (or to re-label a Scenario): the file relative paths (mesh files) are taken from
        and error messages name.
    **options
        The command's options (see the module's table), as its command-line flags.

    Raises
    ------
    IonShepherdError
        For an unknown command; ScenarioError for a bad scenario.
    """
    try:
        cmd = COMMANDS[command]
    except (KeyError, TypeError):
        raise IonShepherdError(f"unknown command {command!r}; one of {', '.join(COMMANDS)}") from None
    sc = _as_scenario(scenario, source)
    if command == "force" and options.get("image") is not None:
        # --image: the photo replaces [target] and [pose]; [beam], [camera] and [force] are read
        _check_force_options(**options)
        return cmd.run(read_image_force(sc), **options)
    return cmd.run(cmd.read(sc), **options)
