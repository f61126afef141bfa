"""Scenario tables of the beam side (seed 001): ``[beam]``, ``[target]`` (with compound parts), ``[pose]``, ``[force]``.

Each ``*_from_table`` function turns one validated table into a library object; :func:`read_force`
reads the four tables of ``ionshepherd force`` into a :class:`ForceCase`.  Every key is documented
in ``docs/scenario.md`` (the keys themselves are listed in :mod:`.tables`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from ...beam.force import METHODS
from ...beam.force.grid import AREA_RULES, CENTER_RULES, NODE_RULES
from ...beam.force.surface import QUADRATURES, SHADOWING_MODES
from ...beam.plume import PLUME_MODELS, Plume, profile_C_from_flux_fraction
from ...beam.projection import CONTOUR_KINDS, Pose
from ...beam import targets as _targets
from ...errors import InputError, ScenarioError
from ...frames import KRYLOV_CONVENTIONS, check_rotation_matrix, krylov_matrices, rotation_from_beam_direction
from .. import sizes
from ..meshes import load_mesh
from ..scenario import Scenario, Section
from ..varied import varied_pose_inputs
from .tables import BEAM_KEYS, FORCE_KEYS, KNOWN_TABLES, PART_KEYS, POSE_KEYS, TARGET_KEYS

__all__ = ["ForceSettings", "plume_from_table", "target_from_table", "compound_from_table", "poses_from_table",
           "force_settings_from_table", "read_force", "ForceCase"]


def _field_key(section: Section, field: str | None, key: str | None) -> str | None:
    """The key of ``section`` a library error's ``field`` names (``"force.rings"`` -> ``rings``,
    ``"size_m[a]"`` -> ``size_m``, ``"beam.radius_m"`` -> ``radius_m``), else ``key``."""
    if field:
        name = field.rsplit(".", 1)[-1].split("[", 1)[0]
        if name in section or name in _KNOWN_KEYS:
            return name
    return key


_KNOWN_KEYS = frozenset(BEAM_KEYS + TARGET_KEYS + PART_KEYS + POSE_KEYS + FORCE_KEYS) - {"name", "shape"}


def _wrap(section: Section, key: str, fn, *args, **kwargs):
    """Call a library constructor and re-raise its InputError as a ScenarioError on the key it names.

    The error's ``field`` is mapped to the scenario's key (:func:`_field_key`): a cylinder's bad
    diameter is ``diameter_m``, not the first key of the constructor; ``key`` is the fallback (an
    error on the whole object, such as degenerate faces).
    """
    try:
        return fn(*args, **kwargs)
    except ScenarioError:
        raise
    except InputError as exc:
        raise section.error(_field_key(section, exc.field, key), exc.problem, exc.fix) from None


def plume_from_table(t: Section) -> tuple[Plume, float]:
    """``[beam]`` -> (Plume, projection distance f in m)."""
    t.check_unknown(BEAM_KEYS)
    if "profile_C" in t and "flux_fraction" in t:
        raise t.error("profile_C", "give profile_C or flux_fraction, not both",
                      "profile_C (in the density as printed, eq. 3) or flux_fraction (share inside the divergence cone)")
    if "flux_fraction" in t:
        ff = t.float("flux_fraction", min=0.0, max=1.0)
        C = _wrap(t, "flux_fraction", profile_C_from_flux_fraction, ff)
    else:
        C = t.float("profile_C", 6.0, positive=True)
    mach = t.raw("mach", 50.0)
    if isinstance(mach, str) and mach.lower() in ("inf", "infinity"):
        mach = math.inf
    elif not (isinstance(mach, (int, float)) and not isinstance(mach, bool) and math.isfinite(mach) and mach > 0):
        raise t.error("mach", f"got {mach!r}", "a positive Mach number, or \"inf\" for the exact cone")
    div = t.float("divergence_deg", unit="deg", positive=True, max=89.999)
    given = [k for k in ("density_m3", "thrust_N") if k in t]
    if len(given) != 1:
        raise t.error("thrust_N" if given else "density_m3", "give density_m3 or thrust_N, not both" if given
                      else "missing", "density_m3 (n0 on the axis, m^-3) or thrust_N (the density then follows "
                      "from the ion mass, velocity, radius and profile), exactly one")
    common = dict(ion_mass_kg=t.float("ion_mass_kg", unit="kg", positive=True),
                  velocity_m_s=t.float("velocity_m_s", unit="m/s", positive=True),
                  radius_m=t.float("radius_m", unit="m", positive=True),
                  divergence_deg=div, mach=float(mach), profile_C=C,
                  model=t.str("model", "conical", choices=PLUME_MODELS))
    if given[0] == "thrust_N":
        plume = _wrap(t, "thrust_N", Plume.from_thrust, t.float("thrust_N", unit="N", positive=True), **common)
    else:
        plume = _wrap(t, "divergence_deg", Plume, density_m3=t.float("density_m3", unit="m^-3", positive=True),
                      **common)
    f = t.float("projection_distance_m", 1.0, unit="m", positive=True)
    return plume, f


def target_from_table(t: Section) -> _targets.Target:
    """``[target]`` -> Target (cylinder, box, sphere, plate or mesh)."""
    t.check_unknown(TARGET_KEYS)
    shape = t.str("shape", choices=("cylinder", "box", "sphere", "plate", "mesh", "frustum", "compound"))
    name = t.str("name", shape)
    if shape == "compound":
        return compound_from_table(t, name).target
    allowed = {
        "frustum": {"length_m", "diameter_start_m", "diameter_end_m", "segments", "closed"},
        "compound": set(),
        "cylinder": {"length_m", "diameter_m", "segments"},
        "box": {"size_m"},
        "sphere": {"diameter_m", "subdivisions"},
        "plate": {"size_m"},
        "mesh": {"file", "scale", "recenter", "allow_open"},
    }[shape] | {"shape", "name"}
    for key in t.keys():
        if key not in allowed:
            raise t.error(key, f"is not used by shape = {shape!r}", "only " + ", ".join(sorted(allowed)))
    if shape == "cylinder":
        L, D = t.float("length_m", unit="m", positive=True), t.float("diameter_m", unit="m", positive=True)
        seg = t.int("segments", min=3) if "segments" in t else None  # absent: the exact outline
        _check_segments(t, _targets.MESH_SEGMENTS if seg is None else seg)
        return _wrap(t, "diameter_m" if D < L else "length_m", _targets.cylinder, L, D, seg, name=name)
    if shape == "box":
        return _wrap(t, "size_m", _targets.box, t.array("size_m", shape=(3,), unit="m", positive=True), name=name)
    if shape == "sphere":
        D = t.float("diameter_m", unit="m", positive=True)
        sub = t.int("subdivisions", min=0, max=7) if "subdivisions" in t else None  # absent: the exact outline
        sizes.check(t, "subdivisions", sizes.faces_estimate(sizes.sphere_faces(4 if sub is None else sub)),
                    "fewer subdivisions")
        return _wrap(t, "diameter_m", _targets.sphere, D, sub, name=name)
    if shape == "plate":
        return _wrap(t, "size_m", _targets.plate, t.array("size_m", shape=(2,), unit="m", positive=True), name=name)
    if shape == "frustum":
        from ...beam.compound import frustum

        L = t.float("length_m", unit="m", positive=True)
        d0 = t.float("diameter_start_m", unit="m", positive=True)
        d1 = t.float("diameter_end_m", unit="m", positive=True)
        seg = t.int("segments", min=3) if "segments" in t else None  # absent (and closed): the exact outline
        _check_segments(t, 64 if seg is None else seg)
        small = min((L, "length_m"), (d0, "diameter_start_m"), (d1, "diameter_end_m"))[1]
        return _wrap(t, small, frustum, L, d0, d1, seg, t.bool("closed", True), name=name)
    path = t.path("file")
    mesh = _wrap(t, "file", load_mesh, path, scale=t.float("scale", 1.0, positive=True),
                 recenter=t.bool("recenter", False), allow_open=t.bool("allow_open", False))
    # the file's stem names the mesh unless [target] name says otherwise
    return dataclasses.replace(mesh, name=name) if "name" in t else mesh


def _check_segments(t: Section, segments: int) -> None:
    """The size budget of a cylinder's or frustum's segments (the contour method's cost; ``read_force``
    checks the surface method's, which grows with the square of the faces)."""
    est = sizes.segments_estimate(segments)
    allowed = int(sizes.memory_limit_bytes() / (4 * sizes.BYTES_PER["face"]))
    sizes.check(t, "segments", est, f"segments <= {allowed:,} (256, the default, is finer than any photo)")


def compound_from_table(t: Section, name: str):
    """``[target] shape = "compound"`` with ``[[target.parts]]`` -> CompoundTarget (beam.compound)."""
    from ...beam.compound import Part, compound

    for key in t.keys():
        if key not in ("shape", "name", "parts", "principal_axes"):
            raise t.error(key, "is not used by shape = 'compound'", "parts, principal_axes, name")
    parts = []
    for ps in t.sections("parts"):
        geo = {k: v for k, v in ps.data.items() if k not in PART_KEYS}
        if geo.get("shape") == "compound":
            raise ps.error("shape", "a part cannot itself be a compound", "a primitive, frustum or mesh")
        tgt = target_from_table(Section(geo, ps.name, ps.source))
        pos = np.asarray(ps.array("position_m", [0.0, 0.0, 0.0], shape=(3,), unit="m"), dtype=float)
        if "rotation_matrix" in ps:
            if "krylov_deg" in ps:
                raise ps.error("rotation_matrix", "give krylov_deg or rotation_matrix, not both")
            rot = _wrap(ps, "rotation_matrix", check_rotation_matrix, ps.array("rotation_matrix", shape=(3, 3)),
                        f"{ps.name}.rotation_matrix")
        else:
            k = np.asarray(ps.array("krylov_deg", [0.0, 0.0, 0.0], shape=(3,), unit="deg"), dtype=float)
            conv = ps.str("rotation_convention", "seed-example", choices=KRYLOV_CONVENTIONS)
            rot = krylov_matrices(np.radians(k[None]), conv)[0]
        masses = {k: ps.float(k, positive=True) for k in ("mass_kg", "density_kg_m3", "areal_density_kg_m2") if k in ps}
        if len(masses) != 1:
            raise ps.error("mass_kg", f"got {', '.join(masses) or 'none'}",
                           "exactly one of mass_kg, density_kg_m3 (closed parts), areal_density_kg_m2 (open parts)")
        parts.append(_wrap(ps, next(iter(masses)), Part, tgt, pos, rot, **masses))
    return _wrap(t, "parts", compound, parts, name, t.bool("principal_axes", False))


def poses_from_table(t: Section) -> tuple[np.ndarray, np.ndarray, bool]:
    """``[pose]`` -> (positions (P, 3), rotations (P, 3, 3), is_batch).

    ``position_m``, ``krylov_deg`` and ``rotation_matrix`` may each be one value or a list (one per
    pose); single values are broadcast against lists.
    """
    t.check_unknown(POSE_KEYS)
    attitude = [k for k in ("krylov_deg", "rotation_matrix", "beam_direction_body") if k in t]
    if len(attitude) > 1:
        raise t.error(attitude[-1], f"give one attitude, not {' and '.join(attitude)}",
                      "krylov_deg, rotation_matrix or beam_direction_body (with roll_deg)")
    if "roll_deg" in t and "beam_direction_body" not in t:
        raise t.error("roll_deg", "applies to beam_direction_body only", "remove it, or use beam_direction_body")
    pos = t.array("position_m", unit="m")
    if pos.ndim == 1 and pos.shape == (3,):
        pos_b, batch = pos[None, :], False
    elif pos.ndim == 2 and pos.shape[1] == 3:
        pos_b, batch = pos, True
    else:
        raise t.error("position_m", f"has shape {pos.shape}", "[x, y, z] in m, or a list of them")
    if ("rotation_matrix" in t or "beam_direction_body" in t) and "rotation_convention" in t:
        raise t.error("rotation_convention", "applies to krylov_deg only", "remove it, or use krylov_deg")
    if "beam_direction_body" in t:
        rot, batch_rot = _beam_direction_rotations(t)
        batch = batch or batch_rot
    elif "rotation_matrix" in t:
        rm = t.array("rotation_matrix")
        if rm.shape == (3, 3):
            rot = rm[None]
        elif rm.ndim == 3 and rm.shape[1:] == (3, 3):
            rot, batch = rm, True
        else:
            raise t.error("rotation_matrix", f"has shape {rm.shape}", "a 3x3 matrix (rows), or a list of them")
        for i, r in enumerate(rot):
            _wrap(t, "rotation_matrix", check_rotation_matrix, r, f"rotation_matrix[{i}]" if len(rot) > 1 else "rotation_matrix")
    else:
        conv = t.str("rotation_convention", "seed-example", choices=KRYLOV_CONVENTIONS)
        k = t.array("krylov_deg", [0.0, 0.0, 0.0], unit="deg") if "krylov_deg" in t else np.zeros(3)
        if k.shape == (3,):
            k = k[None]
        elif k.ndim == 2 and k.shape[1] == 3:
            batch = True
        else:
            raise t.error("krylov_deg", f"has shape {k.shape}", "[phi, theta, psi] in deg, or a list of them")
        rot = krylov_matrices(np.radians(k), conv)
    n = max(len(pos_b), len(rot))
    if len(pos_b) not in (1, n) or len(rot) not in (1, n):
        raise t.error(None, f"{len(pos_b)} positions and {len(rot)} attitudes",
                      "lists of equal length, or a single value for one of them")
    pos_b = np.broadcast_to(pos_b, (n, 3)).copy()
    rot = np.broadcast_to(rot, (n, 3, 3)).copy()
    return pos_b, rot, batch


def _beam_direction_rotations(t: Section) -> tuple[np.ndarray, bool]:
    """``[pose] beam_direction_body`` (and ``roll_deg``) -> rotations (P, 3, 3), is_batch."""
    u = t.array("beam_direction_body")
    batch = u.ndim == 2
    if u.shape == (3,):
        u = u[None]
    elif not (u.ndim == 2 and u.shape[1] == 3):
        raise t.error("beam_direction_body", f"has shape {u.shape}",
                      "[x, y, z] in body axes (the direction the ions travel), or a list of them")
    scale = np.max(np.abs(u), axis=1)
    if not np.all(scale > 0):
        raise t.error("beam_direction_body", "has a zero vector", "a non-zero direction [x, y, z] in body axes")
    u = u / scale[:, None]  # a direction: its size is immaterial (1e300 would overflow the norm)
    roll = t.array("roll_deg", np.zeros(()), unit="deg")
    batch = batch or roll.ndim == 1
    roll = np.atleast_1d(roll)
    if roll.ndim != 1:
        raise t.error("roll_deg", f"has shape {roll.shape}", "an angle in deg, or a list of them")
    n = max(len(u), len(roll))
    if len(u) not in (1, n) or len(roll) not in (1, n):
        raise t.error("roll_deg", f"{len(roll)} rolls for {len(u)} beam directions",
                      "lists of equal length, or a single value for one of them")
    rot = _wrap(t, "beam_direction_body", rotation_from_beam_direction,
                np.broadcast_to(u, (n, 3)), np.radians(np.broadcast_to(roll, (n,))))
    return rot, batch


@dataclass(frozen=True)
class ForceSettings:
    """``[force]`` settings: method, contour and method options."""

    method: str = "contour"
    contour: str = "convex"
    concave_ratio: float = 0.3
    rings: int = 100
    sectors: int = 360
    node_rule: str = "all"
    area_rule: str = "exact"
    center_rule: str = "nodes"
    truncate_at_divergence: bool = False
    shadowing: str = "auto"
    quadrature: str = "auto"
    tolerance: float = 1e-4
    base_level: int | None = None
    max_level: int | None = None
    accommodation: float = 0.0
    energy_ratio: float = 0.0
    allow_near_field: bool = False

    def method_options(self) -> dict:
        near = {"allow_near_field": True} if self.allow_near_field else {}
        if self.method == "grid":
            return dict(rings=self.rings, sectors=self.sectors, node_rule=self.node_rule,
                        area_rule=self.area_rule, center_rule=self.center_rule, **near)
        if self.method == "surface":
            return dict(truncate_at_divergence=self.truncate_at_divergence, shadowing=self.shadowing,
                        quadrature=self.quadrature, tolerance=self.tolerance, base_level=self.base_level,
                        max_level=self.max_level, accommodation=self.accommodation, energy_ratio=self.energy_ratio,
                        **near)
        return dict(truncate_at_divergence=self.truncate_at_divergence, **near)


def force_settings_from_table(t: Section) -> ForceSettings:
    """``[force]`` -> ForceSettings; ``rings x sectors`` within the size budget even when ``method`` is not
    ``"grid"`` (the command line's ``--method grid`` may choose it)."""
    t.check_unknown(FORCE_KEYS)
    rings, sectors = t.int("rings", 100, min=1), t.int("sectors", 360, min=3)
    est = sizes.grid_estimate(rings, sectors)
    if not sizes.fits(est.bytes):
        allowed = sizes.memory_limit_bytes() / sizes.BYTES_PER["grid_element"]
        if sectors > 360 and sizes.fits(sizes.grid_estimate(rings, 360).bytes):
            sizes.check(t, "sectors", est, f"sectors <= {int(allowed / rings):,} at rings = {rings}")
        sizes.check(t, "rings", est, f"rings <= {max(int(allowed / sectors), 1):,} at sectors = {sectors}")
    return ForceSettings(
        method=t.str("method", "contour", choices=METHODS),
        contour=t.str("contour", "convex", choices=CONTOUR_KINDS),
        concave_ratio=t.float("concave_ratio", 0.3, min=0.0, max=1.0),
        rings=rings,
        sectors=sectors,
        node_rule=t.str("node_rule", "all", choices=NODE_RULES),
        area_rule=t.str("area_rule", "exact", choices=AREA_RULES),
        center_rule=t.str("center_rule", "nodes", choices=CENTER_RULES),
        truncate_at_divergence=t.bool("truncate_at_divergence", False),
        shadowing=t.str("shadowing", "auto", choices=SHADOWING_MODES),
        quadrature=t.str("quadrature", "auto", choices=QUADRATURES),
        tolerance=t.float("tolerance", 1e-4, positive=True, max=1.0),
        base_level=t.int("base_level", None, min=0) if "base_level" in t else None,
        max_level=t.int("max_level", None, min=0) if "max_level" in t else None,
        accommodation=t.float("accommodation", 0.0, min=0.0, max=1.0),
        energy_ratio=t.float("energy_ratio", 0.0, min=0.0, max=1.0),
        allow_near_field=t.bool("allow_near_field", False),
    )


@dataclass(frozen=True, eq=False)
class ForceCase:
    """Everything ``ionshepherd force`` needs, validated."""

    plume: Plume
    projection_distance_m: float
    target: _targets.Target
    positions_m: np.ndarray
    rotations: np.ndarray
    is_batch: bool
    settings: ForceSettings
    source: str | None = None
    #: the [pose] inputs per pose as given (krylov_deg, ...) and the components that vary (io.varied)
    pose_inputs: dict = field(default_factory=dict)
    varied: tuple = ()

    def poses(self) -> list[Pose]:
        return [Pose(b, r) for b, r in zip(self.positions_m, self.rotations)]

    def __repr__(self) -> str:
        return (f"ForceCase({self.target.name!r}, {len(self.positions_m)} pose(s), method {self.settings.method!r}, "
                f"contour {self.settings.contour!r})")


def _planned_faces(t: Section) -> int | None:
    """The faces ``[target]`` will have, from its keys alone (None for a mesh or a compound)."""
    shape = t.data.get("shape")
    seg = t.data.get("segments", 256 if shape == "cylinder" else 64)
    if shape in ("cylinder", "frustum") and isinstance(seg, int) and not isinstance(seg, bool):
        return 4 * seg
    sub = t.data.get("subdivisions", 4)
    if shape == "sphere" and isinstance(sub, int) and not isinstance(sub, bool) and 0 <= sub <= 7:
        return int(sizes.sphere_faces(sub))
    return {"box": 12, "plate": 2}.get(shape)


def _check_surface(target_t: Section, force_t: Section, faces: int | None) -> None:
    """The surface method's size budget (quadratic in the faces), on the key that sets the faces."""
    if faces is None:
        return
    est = sizes.faces_estimate(faces, "surface")
    if sizes.fits(est.bytes):
        return
    for key in ("segments", "subdivisions"):
        if key in target_t:
            sizes.check(target_t, key, est, f"fewer {key} with [force] method = 'surface', or method = 'contour'")
    sizes.check(force_t, "method", est, "method = 'contour' (the projection, linear in the faces), or a coarser target")


def read_force(scenario: Scenario) -> ForceCase:
    """Read ``[beam]``, ``[target]``, ``[pose]`` and ``[force]`` from a scenario."""
    scenario.check_tables(KNOWN_TABLES)
    plume, f = plume_from_table(scenario.table("beam"))
    force_t = scenario.table("force", required=False)
    settings = force_settings_from_table(force_t)
    target_t = scenario.table("target")
    if settings.method == "surface":  # quadratic in the faces: check before the target is built
        _check_surface(target_t, force_t, _planned_faces(target_t))
    target = target_from_table(target_t)
    if settings.method == "surface":
        _check_surface(target_t, force_t, len(target.faces))
    pose_t = scenario.table("pose")
    pos, rot, batch = poses_from_table(pose_t)
    inputs, varied = varied_pose_inputs(pose_t.data, len(pos))
    return ForceCase(plume, f, target, pos, rot, batch, settings, scenario.source, inputs, varied)
