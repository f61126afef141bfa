"""placeholder: replaced by the h-app registry at merge.

The commands a scenario can be run through: ``COMMANDS[name]`` is a :class:`Command` (its scenario
reader, its runner and the tables it reads), and :func:`run_scenario` runs a scenario file, a
:class:`~ionshepherd.io.scenario.Scenario` or a dict of tables through one of them.  The result's
``as_dict()`` is the command's JSON object.

This minimal version only wraps today's readers and library calls so that :mod:`ionshepherd.sweep`
can be written against the registry interface (it never names a command module); the h-app
branch's ``registry.py`` replaces it whole.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any, Callable, Mapping

import numpy as np

from .errors import IonShepherdError
from .io.scenario import Scenario, load_scenario

__all__ = ["Command", "COMMANDS", "run_scenario"]


@dataclass(frozen=True)
class Command:
    """One command: ``read`` (Scenario -> case object), ``run`` ((case, **options) -> result with ``as_dict()``)."""

    name: str
    read: Callable[[Scenario], Any]
    run: Callable[..., Any]
    help: str
    tables: Mapping[str, tuple[str, ...]]

    def __repr__(self) -> str:
        return f"Command({self.name!r}, tables={list(self.tables)})"


class _DictResult:
    """A result whose JSON object is already built (placeholder for the commands' own result types)."""

    def __init__(self, data: dict[str, Any]):
        self._data = data

    def as_dict(self) -> dict[str, Any]:
        return self._data

    def __repr__(self) -> str:
        return f"{type(self).__name__}({', '.join(list(self._data)[:6])}...)"


# --- force ------------------------------------------------------------------------------------------------
def _read_force(sc: Scenario):
    from .io.beam_scenario import load_force_scenario

    return load_force_scenario(sc)


def _run_force(fs, *, method: str | None = None, contour: str | None = None) -> _DictResult:
    """Every pose through :func:`ionshepherd.beam.force.beam_force` (what the sweep's ``force`` cases ran)."""
    from dataclasses import replace

    from .beam.force import beam_force

    st = fs.settings
    if method:
        st = replace(st, method=method)
    if contour:
        st = replace(st, contour=contour)
    common = {"method": st.method, "contour": st.contour, "target": fs.target.name,
              "beam_momentum_flux_N": fs.plume.momentum_flux_N, "plume_model": fs.plume.model}
    rows = []
    for pose in fs.poses():
        r = beam_force(fs.target, pose, fs.plume, st.method, st.contour, projection_distance_m=fs.projection_distance_m,
                       concave_ratio=st.concave_ratio, **st.method_options())
        rows.append({"force_N": r.force_N.tolist(), "torque_Nm": r.torque_Nm.tolist(),
                     "intercepted_fraction": float(r.intercepted_fraction),
                     "momentum_transfer_efficiency": float(r.force_N[2] / fs.plume.momentum_flux_N)})
    if fs.is_batch:
        return _DictResult({**common, **{k: [r[k] for r in rows] for k in rows[0]},
                            "position_m": fs.positions_m.tolist()})
    return _DictResult({**common, **rows[0]})


# --- camera -----------------------------------------------------------------------------------------------
def _read_camera(sc: Scenario):
    from .io.camera_scenario import load_image_force_scenario, load_render_scenario

    return load_render_scenario(sc), load_image_force_scenario(sc)


def _run_camera(case, *, noise_seed: int | None = None) -> _DictResult:
    """The photo -> force pipeline on a synthetic photo, against the exact force of the same method.

    ``noise_seed`` replaces ``[render] seed``.
    """
    from .beam import camera as cam
    from .beam.force import beam_force

    rs, fs = case
    opts = dict(rs.render.options)
    if noise_seed is not None:
        opts["seed"] = int(noise_seed)
    img = cam.render(rs.target, rs.pose, rs.camera.camera, **opts)
    st = fs.settings
    est = cam.force_from_image(img, fs.camera.camera, fs.plume, projection_distance_m=fs.projection_distance_m,
                               method=st.method, **fs.camera.pipeline_options(), **st.method_options())
    true = beam_force(rs.target, rs.pose, fs.plume, st.method, st.contour, projection_distance_m=fs.projection_distance_m,
                      concave_ratio=st.concave_ratio, **st.method_options())
    F, Ft = np.asarray(est.force_N), np.asarray(true.force_N)
    err = F - Ft
    nF = float(np.linalg.norm(Ft))
    return _DictResult({
        "force_N": F.tolist(), "torque_Nm": np.asarray(est.torque_Nm).tolist(), "true_force_N": Ft.tolist(),
        "true_torque_Nm": true.torque_Nm.tolist(), "force_error_N": err.tolist(),
        "torque_error_Nm": (np.asarray(est.torque_Nm) - true.torque_Nm).tolist(),
        "relative_error": float(np.linalg.norm(err) / nF) if nF > 0 else None,
        "fz_relative_error": float(err[2] / Ft[2]) if Ft[2] != 0 else None,
        "z0_m": est.z0_m, "center_of_mass_m": np.asarray(est.center_of_mass_m).tolist(),
        "true_contour": st.contour, "beam_momentum_flux_N": fs.plume.momentum_flux_N,
        "momentum_transfer_efficiency": float(F[2] / fs.plume.momentum_flux_N),
    })


# --- budget, simulate, campaign ---------------------------------------------------------------------------
def _read_budget(sc: Scenario):
    from .commands.budget import case_from_scenario

    return case_from_scenario(sc)


def _run_budget(case):
    from .mission.budget import compute_budget

    return compute_budget(case)


def _read_simulate(sc: Scenario):
    from .commands.simulate import case_from_scenario_table

    return case_from_scenario_table(sc)


def _run_simulate(case) -> _DictResult:
    from .orbit.simulate import simulate

    res = simulate(case.model, case.controller, case.settings)
    d = res.as_dict(series=False)
    d["case"] = case.derived()
    return _DictResult(d)


def _read_campaign(sc: Scenario):
    from .commands.campaign import campaign_from_scenario

    return campaign_from_scenario(sc)


def _run_campaign(cs, *, mode: str | None = None):
    from .mission.campaign import run_campaign

    return run_campaign(cs.case, mode or cs.mode)


def _tables() -> dict[str, dict[str, tuple[str, ...]]]:
    from .commands.budget import TABLES
    from .commands.campaign import CAMPAIGN_KEYS
    from .commands.simulate import SIMULATION_KEYS
    from .io.beam_scenario import BEAM_KEYS, FORCE_KEYS, POSE_KEYS, TARGET_KEYS
    from .io.camera_scenario import CAMERA_KEYS, RENDER_KEYS

    beam = {"beam": BEAM_KEYS, "target": TARGET_KEYS, "pose": POSE_KEYS, "force": FORCE_KEYS}
    return {
        "force": beam,
        "render": {"target": TARGET_KEYS, "pose": POSE_KEYS, "camera": CAMERA_KEYS, "render": RENDER_KEYS},
        "camera": {**beam, "camera": CAMERA_KEYS, "render": RENDER_KEYS},
        "budget": dict(TABLES),
        "simulate": {**TABLES, "simulation": SIMULATION_KEYS},
        "campaign": {**TABLES, "campaign": CAMPAIGN_KEYS, "beam": BEAM_KEYS, "target": TARGET_KEYS},
    }


def _read_render(sc: Scenario):
    from .io.camera_scenario import load_render_scenario

    return load_render_scenario(sc)


def _run_render(rs):
    from .beam import camera as cam

    img = cam.render(rs.target, rs.pose, rs.camera.camera, **rs.render.options)
    return _DictResult({"pixels": list(np.shape(img))})


_T = _tables()
COMMANDS: dict[str, Command] = {
    "force": Command("force", _read_force, _run_force, "beam force and torque on a target (seed 001)", _T["force"]),
    "render": Command("render", _read_render, _run_render, "synthetic camera photo of a target", _T["render"]),
    "budget": Command("budget", _read_budget, _run_budget, "compensator and impulse budgets (seed 000)", _T["budget"]),
    "simulate": Command("simulate", _read_simulate, _run_simulate, "relative-motion simulation (seed 000)",
                        _T["simulate"]),
    "campaign": Command("campaign", _read_campaign, _run_campaign, "a whole deorbit campaign", _T["campaign"]),
    "camera": Command("camera", _read_camera, _run_camera, "the photo -> force pipeline against the exact force",
                      _T["camera"]),
}
del _T


def run_scenario(scenario: str | os.PathLike | Scenario | dict, command: str, *, source: str | None = None,
                 **options) -> Any:
    """Run ``scenario`` (a file, a Scenario or a dict of tables) through ``command``; the result object."""
    if command not in COMMANDS:
        raise IonShepherdError(f"unknown command {command!r}; one of {', '.join(COMMANDS)}")
    if isinstance(scenario, Scenario):
        sc = scenario
    elif isinstance(scenario, dict):
        sc = Scenario(scenario, source)
    else:
        sc = load_scenario(scenario)
    cmd = COMMANDS[command]
    return cmd.run(cmd.read(sc), **options)
