"""Result objects of the commands, and :func:`finite_json`, the one NaN -> null conversion of every ``--json``.

Each command's runner (:data:`ionshepherd.registry.COMMANDS`) returns an object whose ``as_dict()``
is exactly what ``ionshepherd COMMAND FILE --json`` prints.  The library's own results serve where
their ``as_dict()`` already is that object (``budget``: :class:`~ionshepherd.mission.budget.BudgetResult`);
the small wrappers here add what a command prints besides the library result:

==========================  ===========================================================================
:class:`ForceRun`           ``force``: the per-pose force results with the case's method, contour,
                            target and plume (the JSON's common keys), batch or single pose
:class:`ImageForceRun`      ``force --image``: the photo pipeline's result with the method and plume
:class:`RenderRun`          ``render``: the synthetic photo and its summary (the PNG is the command's)
:class:`SimulationRun`      ``simulate``: the simulation result and the case's derived values
:class:`CampaignRun`        ``campaign``: the campaign result and its averaged/resolved windows
:class:`CameraRun`          the sweep's ``camera``: the force from a rendered photo against the true force
==========================  ===========================================================================
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["finite_json", "ForceRun", "ImageForceRun", "RenderRun", "SimulationRun", "CampaignRun", "CameraRun"]


def finite_json(obj: Any) -> Any:
    """``obj`` as plain JSON values: NaN and infinity become ``None`` (JSON has no NaN).

    Dicts and lists are converted recursively (tuples become lists), numpy arrays become nested
    lists and numpy scalars Python ones.
    """
    if isinstance(obj, dict):
        return {k: finite_json(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [finite_json(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return finite_json(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


# --- force ----------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class ForceRun:
    """``ionshepherd force``: the beam's force and torque on the target at each pose.

    ``results`` holds the :class:`~ionshepherd.beam.force.ForceResult` of a single pose; a batch of
    poses is evaluated together (``batch``: the :class:`~ionshepherd.beam.force.BatchForceResult`).

    ``as_dict()`` is the force library's one schema (:data:`ionshepherd.beam.force.result.FORCE_KEYS`):
    ``method``, ``contour`` (the contour kind used), ``target``, ``plume_model``,
    ``beam_momentum_flux_N``, ``force_N`` (N, thruster frame), ``torque_Nm`` (N m, about the centre
    of mass), ``intercepted_fraction``, ``momentum_transfer_efficiency`` (F_z over the beam's thrust),
    and for one pose ``contour_area_m2``, ``projection_distance_m`` and the method's ``diagnostics``;
    a batch gives per-pose lists and ``position_m``, the ``[pose]`` inputs given per pose
    (``krylov_deg``, ``rotation_matrix``, ...) and ``varied``: the components that differ between
    poses (``"pose.krylov_deg[1]"``, :func:`ionshepherd.io.varied.varied_pose_inputs`).
    """

    case: Any  # io.scenarios.beam.ForceCase
    method: str
    contour: str
    results: tuple = ()
    batch: Any = None

    @property
    def first(self):
        """The first pose's :class:`~ionshepherd.beam.force.ForceResult` (None for a batch)."""
        return self.results[0] if self.results else None

    def rows(self) -> list[dict[str, Any]]:
        """One dict per pose: ``force_N``, ``torque_Nm``, ``intercepted_fraction``."""
        if self.batch is not None:
            b = self.batch
            return [{"force_N": b.force_N[i].tolist(), "torque_Nm": b.torque_Nm[i].tolist(),
                     "intercepted_fraction": float(b.intercepted_fraction[i])} for i in range(len(b.force_N))]
        return [{"force_N": r.force_N.tolist(), "torque_Nm": r.torque_Nm.tolist(),
                 "intercepted_fraction": r.intercepted_fraction} for r in self.results]

    def as_dict(self) -> dict[str, Any]:
        """The force library's one schema: :meth:`ForceResult.as_dict` (one pose) or :meth:`BatchForceResult.as_dict`."""
        if self.batch is None:
            return finite_json(self.first.as_dict())
        d = self.batch.as_dict()  # a batch echoes the [pose] inputs per pose and names those that vary
        d.update({k: v for k, v in getattr(self.case, "pose_inputs", {}).items() if k != "position_m"})
        d["varied"] = list(getattr(self.case, "varied", ()))
        return finite_json(d)

    def to_dataframe(self):
        """One row per pose: position, force, torque, share (:meth:`~ionshepherd.beam.force.BatchForceResult.to_dataframe`)."""
        if self.batch is not None:
            return self.batch.to_dataframe()
        import pandas as pd

        d = self.first.as_dict()
        row = {f"{c}_m": v for c, v in zip("xyz", self.case.positions_m[0])}
        row.update({f"force_{c}_N": v for c, v in zip("xyz", d["force_N"])})
        row.update({f"torque_{c}_Nm": v for c, v in zip("xyz", d["torque_Nm"])})
        row.update(intercepted_fraction=d["intercepted_fraction"],
                   momentum_transfer_efficiency=d["momentum_transfer_efficiency"])
        return pd.DataFrame([row])

    def __repr__(self) -> str:
        return (f"ForceRun({self.case.target.name!r}, {len(self.case.positions_m)} pose(s), {self.method}, "
                f"{self.contour})")


#: Keys of the photo pipeline's result that ``force --image --json`` prints.
IMAGE_KEYS = ("threshold", "threshold_level", "corrected", "z0_m", "blobs", "holes", "touches_border", "min_blob_area_px",
              "min_hole_area_px", "dropped_blobs", "filled_holes", "dropped_area_px", "contour_points",
              "contour_area_m2", "projection_distance_m")


@dataclass(frozen=True, eq=False)
class ImageForceRun:
    """``ionshepherd force --image PHOTO.png``: the force from a photo (seed 001, eqs. 15-19).

    ``result`` is the pipeline's :class:`~ionshepherd.beam.camera.ImageForceResult`; ``warnings``
    the messages of the :class:`~ionshepherd.beam.camera.ImageContourWarning` it raised (the
    command prints them on stderr).
    """

    case: Any  # io.scenarios.camera.ImageForceCase
    method: str
    image: str
    grey: Any = field(repr=False)
    result: Any
    warnings: tuple[str, ...] = ()

    def as_dict(self) -> dict[str, Any]:
        res, sc = self.result, self.case
        d = res.as_dict()
        com_key = "center_of_mass_estimate_m" if res.torque_is_estimate else "center_of_mass_m"
        out = {"force_N": d["force_N"], "torque_Nm": d["torque_Nm"], "torque_is_estimate": d["torque_is_estimate"],
               com_key: d[com_key], "intercepted_fraction": d["intercepted_fraction"],
               "method": self.method, "contour": "image", "image": self.image,
               "beam_momentum_flux_N": sc.plume.momentum_flux_N, "plume_model": sc.plume.model,
               **{k: d[k] for k in IMAGE_KEYS}}
        return finite_json(out)

    def __repr__(self) -> str:
        F = self.result.force_N
        return f"ImageForceRun({self.image!r}, {self.method}, F = [{F[0]:.4g}, {F[1]:.4g}, {F[2]:.4g}] N)"


# --- render ---------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class RenderRun:
    """``ionshepherd render``: the synthetic photo (:class:`~ionshepherd.beam.camera.RenderedImage`).

    ``as_dict()`` is the ``--json`` summary: ``pixels``, ``field_of_view_deg``, ``target``,
    ``covered_fraction`` (share of pixels the target covers), ``touches_border``, ``rays``, ``engine``
    and the render settings.  Writing the PNG is the command's (``bit_depth`` from ``[render]``).
    """

    case: Any  # io.scenarios.camera.RenderCase
    image: Any

    @property
    def covered_fraction(self) -> float:
        return float(self.image.coverage.mean())

    @property
    def touches_border(self) -> bool:
        c = self.image.coverage
        return bool(c[0].any() or c[-1].any() or c[:, 0].any() or c[:, -1].any())

    def as_dict(self) -> dict[str, Any]:
        cam, img = self.case.camera.camera, self.image
        return finite_json({"pixels": list(cam.pixels), "field_of_view_deg": list(cam.field_of_view_deg),
                            "target": self.case.target.name, "covered_fraction": self.covered_fraction,
                            "touches_border": self.touches_border, "rays": img.rays, "engine": img.engine,
                            **{k: v for k, v in img.settings.items()}})

    def __repr__(self) -> str:
        px = self.case.camera.camera.pixels
        return f"RenderRun({self.case.target.name!r}, {px[0]} x {px[1]} px, covers {self.covered_fraction:.3g})"


# --- simulate -------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class SimulationRun:
    """``ionshepherd simulate``: the :class:`~ionshepherd.orbit.simulate.SimulationResult` and its case.

    ``as_dict()`` is the result's ``as_dict(series)`` with ``"case"``: the case's derived values
    (:meth:`~ionshepherd.io.scenarios.simulation.SimulationCase.derived`).
    """

    case: Any  # io.scenarios.simulation.SimulationCase
    result: Any
    series: bool = False

    def as_dict(self) -> dict[str, Any]:
        d = self.result.as_dict(series=self.series)
        d["case"] = self.case.derived()
        return finite_json(d)

    def to_dataframe(self):
        """The sampled series (:meth:`~ionshepherd.orbit.simulate.SimulationResult.to_dataframe`)."""
        return self.result.to_dataframe()

    def __repr__(self) -> str:
        r = self.result
        return (f"SimulationRun({self.case!r}, {r.times_s[-1] / r.period_s:.2f} periods, "
                f"steady z amplitude {r.steady_amplitude_m[2]:.4g} m)")


# --- campaign -------------------------------------------------------------------------------------


def window_dict(w) -> dict[str, Any]:
    """One averaged-vs-resolved window (:class:`~ionshepherd.mission.campaign.WindowComparison`) as JSON."""
    return {"altitude_km": w.altitude_m / 1e3, "duration_days": w.duration_s / 86400,
            "descent_rate_km_day": [v * 86.4 for v in w.descent_rate_m_s],
            "compensation_thrust_N": list(w.compensation_thrust_N), "main_thrust_N": list(w.main_thrust_N),
            "control_force_N": list(w.control_force_N), "efficiency": list(w.efficiency),
            "offset_max_m": w.offset_max_m.tolist(), "relative_differences": w.relative_differences(),
            "columns": ["averaged", "resolved"]}


@dataclass(frozen=True, eq=False)
class CampaignRun:
    """``ionshepherd campaign``: the :class:`~ionshepherd.mission.campaign.CampaignResult` and its windows.

    ``windows`` holds the :class:`~ionshepherd.mission.campaign.WindowComparison` of each ``[campaign]
    windows_km`` altitude, computed when the campaign completed (None otherwise).  ``as_dict()`` is
    the result's summary, with ``"windows"`` when there are any; NaN -> null.
    """

    scenario: Any  # io.scenarios.campaign.CampaignScenario
    result: Any
    windows: tuple | None = None

    @property
    def complete(self) -> bool:
        return bool(self.result.complete)

    def window_dicts(self) -> list[dict[str, Any]]:
        return [window_dict(w) for w in (self.windows or ())]

    def as_dict(self) -> dict[str, Any]:
        d = self.result.summary()
        if self.windows:
            d["windows"] = self.window_dicts()
        return finite_json(d)

    def to_dataframe(self):
        """The campaign's history, one row per segment (:meth:`~ionshepherd.mission.campaign.CampaignResult.to_dataframe`)."""
        return self.result.to_dataframe()

    def __repr__(self) -> str:
        return f"CampaignRun({self.result!r}, {len(self.windows or ())} window(s))"


# --- camera (the sweep's photo -> force check) ----------------------------------------------------


@dataclass(frozen=True, eq=False)
class CameraRun:
    """The sweep's ``camera`` command: the force from a synthetic photo against the true force.

    ``estimate`` is the photo pipeline's result (:func:`~ionshepherd.beam.camera.force_from_image`),
    ``true`` the force of the same method on the target's own contour (``true_contour``).
    ``as_dict()``: ``force_N``, ``torque_Nm``, ``true_force_N``, ``true_torque_Nm``, their errors,
    ``relative_error`` = |F - F_true| / |F_true|, ``fz_relative_error``, ``z0_m``,
    ``center_of_mass_m``, ``true_contour``, ``beam_momentum_flux_N`` and
    ``momentum_transfer_efficiency`` = F_z / (beam momentum flux).
    """

    estimate: Any
    true: Any
    true_contour: str
    beam_momentum_flux_N: float

    def as_dict(self) -> dict[str, Any]:
        est, true = self.estimate, self.true
        F, Ft = np.asarray(est.force_N), np.asarray(true.force_N)
        err = F - Ft
        nF = float(np.linalg.norm(Ft))
        return finite_json({
            "force_N": F.tolist(), "torque_Nm": np.asarray(est.torque_Nm).tolist(), "true_force_N": Ft.tolist(),
            "true_torque_Nm": true.torque_Nm.tolist(), "force_error_N": err.tolist(),
            "torque_error_Nm": (np.asarray(est.torque_Nm) - true.torque_Nm).tolist(),
            "relative_error": float(np.linalg.norm(err) / nF) if nF > 0 else None,
            "fz_relative_error": float(err[2] / Ft[2]) if Ft[2] != 0 else None,
            "z0_m": est.z0_m, "center_of_mass_m": np.asarray(est.center_of_mass_m).tolist(),
            "true_contour": self.true_contour, "beam_momentum_flux_N": self.beam_momentum_flux_N,
            "momentum_transfer_efficiency": float(F[2] / self.beam_momentum_flux_N),
        })

    def __repr__(self) -> str:
        F = self.estimate.force_N
        return f"CameraRun(F = [{F[0]:.4g}, {F[1]:.4g}, {F[2]:.4g}] N, true contour {self.true_contour})"
