"""The beam force on the debris in the relative-motion simulation, from the force methods (seed 001 in seed 000).

:class:`BeamForceField` joins the two seeds: it evaluates seed 001's beam force on a target at its
pose in the thruster frame (:mod:`ionshepherd.beam.force`) and hands the simulator of seed 000
(:mod:`ionshepherd.orbit.simulate`) the force in the orbital frame, constant or following the
debris' position through a table.  It lives in ``mission`` because it needs both ``beam`` and
``orbit``, which do not know each other; the simulator asks only for the attributes listed in
``ionshepherd.orbit.simulate._FIELD_PROTOCOL``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from ..beam.force import beam_force, beam_force_batch
from ..beam.projection import Pose
from ..errors import InputError
from ..frames import basis_from_direction
from ..orbit.pair import _vec3

__all__ = ["BEAM_FORCE_UPDATES", "BeamForceField"]


#: How a :class:`BeamForceField` follows the debris.
BEAM_FORCE_UPDATES = ("nominal", "position")


@dataclass(frozen=True, eq=False)
class BeamForceField:
    """The beam force on the debris from a force method of :mod:`ionshepherd.beam.force`.

    Frames.  The thruster frame is fixed in the orbital frame, its axes the rows of
    ``R = basis_from_direction(nominal_position_m)`` (z_T along the shepherd-to-debris line).  The pose's
    ``position_m`` B_n is the debris' centre of mass in the thruster frame when the debris is at its
    nominal position L_n; when it moves to L, the centre of mass moves to

        B(L) = B_n + R (L - L_n)

    (the cone apex sits at L_n - R^T B_n in the orbital frame: |L_n| - B_n,z ahead of the shepherd's
    centre of mass for a pose on the axis; the beam keeps pointing along L_n, it does not follow the
    debris).  The debris' attitude relative to the thruster frame is the pose's and stays fixed (the
    linearised model has no attitude dynamics).  The force found in the thruster frame F_T maps to
    F = R^T F_T on the debris in the orbital frame.  The main thruster's reaction on the shepherd is
    minus the beam's whole momentum flux (the thrust) along z_T: -T R^T [0, 0, 1], whatever part of
    the beam the debris intercepts.

    Parameters
    ----------
    target : Target
    plume : Plume
    pose : Pose
        B_n and the body-to-thruster attitude at the nominal position.
    nominal_position_m : 3 floats
        L_n, orbital frame, m (must be the :class:`PairModel`'s).
    method, contour : str
        Passed to :func:`ionshepherd.beam.force.beam_force` (``"contour"`` tables go through
        :func:`~ionshepherd.beam.force.beam_force_batch`, the same integral vectorised).
    method_options : dict
        Further options of the method (``truncate_at_divergence``, the grid's ``rings``...).
    concave_ratio, projection_distance_m : float
        As in ``beam_force``.
    update : {"nominal", "position"}
        ``"nominal"`` (default): the force at L_n, held constant in the orbital frame.
        ``"position"``: the force follows L through a table of ``beam_force`` on a regular
        ``table_points``^3 grid of B(L) about B_n, interpolated trilinearly (about 25 microseconds per
        evaluation, against milliseconds for a contour integral; a run is about half as fast as
        with ``"nominal"``); the run stops (event
        ``"force_table"``) when the debris leaves the table.
    table_half_size_m : 3 floats
        Half-sizes of the table along x_T, y_T, z_T, m (default 1 m each).
    table_points : int
        Nodes per axis, odd (so that B_n is a node: the table is exact there), >= 3 (default 7).

    Attributes
    ----------
    rotation : ndarray (3, 3)
        R.
    nominal_result : ForceResult
        ``beam_force`` at the nominal pose.
    nominal_force_N : ndarray (3,)
        R^T F_T at L_n, orbital frame, N.
    beam_thrust_N : float
        The plume's momentum flux, N.
    interpolation_error_N : float
        ``"position"`` only: largest |table - beam_force| at the centres of the 8 cells around B_n
        (where trilinear interpolation is least accurate), N; 0 for ``"nominal"``.
    """

    target: Any
    plume: Any
    pose: Any
    nominal_position_m: Sequence[float]
    method: str = "contour"
    contour: str = "convex"
    method_options: dict = field(default_factory=dict)
    concave_ratio: float = 0.3
    projection_distance_m: float = 1.0
    update: str = "nominal"
    table_half_size_m: Sequence[float] = (1.0, 1.0, 1.0)
    table_points: int = 7

    def __post_init__(self):
        if self.update not in BEAM_FORCE_UPDATES:
            raise InputError("update", f"got {self.update!r}", "one of " + ", ".join(map(repr, BEAM_FORCE_UPDATES)))
        Ln = np.asarray(_vec3("nominal_position_m", self.nominal_position_m))
        object.__setattr__(self, "nominal_position_m", tuple(Ln))
        if not np.any(Ln):
            raise InputError("nominal_position_m", f"got {list(Ln)}", "the debris' nominal position, away from the shepherd")
        R = basis_from_direction(Ln)
        object.__setattr__(self, "rotation", R)
        res = beam_force(self.target, self.pose, self.plume, method=self.method, contour=self.contour,
                         projection_distance_m=self.projection_distance_m, concave_ratio=self.concave_ratio,
                         **self.method_options)
        object.__setattr__(self, "nominal_result", res)
        object.__setattr__(self, "nominal_force_N", R.T @ np.asarray(res.force_N, dtype=float))
        object.__setattr__(self, "beam_thrust_N", float(self.plume.momentum_flux_N))
        object.__setattr__(self, "interpolation_error_N", 0.0)
        if self.update == "nominal":
            return
        h = np.asarray(_vec3("table_half_size_m", self.table_half_size_m))
        if np.any(h <= 0):
            raise InputError("table_half_size_m", f"got {h.tolist()}", "positive half-sizes in m")
        n = self.table_points
        if isinstance(n, bool) or not isinstance(n, int) or n < 3 or n % 2 == 0 or n > 41:
            raise InputError("table_points", f"got {n!r}", "an odd integer from 3 to 41 (B_n must be a node)")
        object.__setattr__(self, "table_half_size_m", tuple(h))
        B0 = np.asarray(self.pose.position_m, dtype=float)
        axes = [B0[i] + np.linspace(-h[i], h[i], n) for i in range(3)]
        nodes = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
        F_T = self._forces_thruster(nodes)
        table = (F_T @ R).reshape(n, n, n, 3)  # orbital frame: F = R^T F_T, row by row
        object.__setattr__(self, "_step", tuple(2 * h / (n - 1)))
        object.__setattr__(self, "_table", table)
        object.__setattr__(self, "_flat", [tuple(v) for v in table.reshape(-1, 3).tolist()])
        # the interpolation error where it is largest: the centres of the cells around B_n
        st = np.asarray(self._step)
        corners = np.array([[sx, sy, sz] for sx in (-0.5, 0.5) for sy in (-0.5, 0.5) for sz in (-0.5, 0.5)]) * st
        direct = self._forces_thruster(B0 + corners) @ R
        L = Ln + corners @ R  # R (L - L_n) = corner
        interp = np.column_stack(self.force_N(L[:, 0], L[:, 1], L[:, 2]))
        object.__setattr__(self, "interpolation_error_N", float(np.max(np.linalg.norm(interp - direct, axis=1))))

    def _forces_thruster(self, B: np.ndarray) -> np.ndarray:
        rot = np.asarray(self.pose.rotation, dtype=float)
        if self.method == "contour":
            opts = {k: v for k, v in self.method_options.items() if k == "truncate_at_divergence"}
            return np.asarray(beam_force_batch(self.target, B, np.broadcast_to(rot, (len(B), 3, 3)), self.plume,
                                               contour=self.contour, concave_ratio=self.concave_ratio, **opts).force_N)
        return np.array([beam_force(self.target, Pose(b, rot), self.plume, method=self.method, contour=self.contour,
                                    projection_distance_m=self.projection_distance_m,
                                    concave_ratio=self.concave_ratio, **self.method_options).force_N for b in B])

    @property
    def follows_position(self) -> bool:
        return self.update == "position"

    @property
    def main_thrust_force_N(self) -> np.ndarray:
        """The main thruster's reaction on the shepherd, orbital frame: -T along the beam axis, N."""
        return -self.beam_thrust_N * self.rotation[2]

    def thruster_offset_m(self, x, y, z):
        """R (L - L_n): how far B(L) is from B_n along x_T, y_T, z_T, m (floats or arrays)."""
        Ln, R = self.nominal_position_m, self.rotation
        dx, dy, dz = x - Ln[0], y - Ln[1], z - Ln[2]
        return tuple(R[i, 0] * dx + R[i, 1] * dy + R[i, 2] * dz for i in range(3))

    def force_N(self, x, y, z):
        """The force on the debris at L = [x, y, z] (orbital frame, floats or arrays), N, as (Fx, Fy, Fz).

        ``"nominal"``: the constant nominal force.  ``"position"``: trilinear interpolation in the
        table; outside it, the value at the nearest point of the table's boundary (the run has
        stopped there by then).
        """
        if self.update == "nominal":
            F = self.nominal_force_N
            if isinstance(x, np.ndarray):
                return tuple(np.full(np.shape(x), v) for v in F)
            return float(F[0]), float(F[1]), float(F[2])
        d = self.thruster_offset_m(x, y, z)
        n, h, st = self.table_points, self.table_half_size_m, self._step
        if isinstance(x, np.ndarray) or isinstance(y, np.ndarray) or isinstance(z, np.ndarray):
            u = [np.clip((np.asarray(d[i], dtype=float) + h[i]) / st[i], 0.0, n - 1.0) for i in range(3)]
            i0 = [np.minimum(np.floor(ui).astype(int), n - 2) for ui in u]
            t = [ui - ii for ui, ii in zip(u, i0)]
            T = self._table
            out = 0.0
            for a in (0, 1):
                wa = t[0] if a else 1.0 - t[0]
                for b in (0, 1):
                    wb = t[1] if b else 1.0 - t[1]
                    for c in (0, 1):
                        wc = t[2] if c else 1.0 - t[2]
                        out = out + (wa * wb * wc)[..., None] * T[i0[0] + a, i0[1] + b, i0[2] + c]
            return out[..., 0], out[..., 1], out[..., 2]
        flat = self._flat
        idx, frac = [], []
        for i in range(3):
            u = (d[i] + h[i]) / st[i]
            u = 0.0 if u < 0.0 else (n - 1.0 if u > n - 1.0 else u)
            k = int(u)
            if k > n - 2:
                k = n - 2
            idx.append(k)
            frac.append(u - k)
        (i, j, k), (tx, ty, tz) = idx, frac
        fx = fy = fz = 0.0
        for a, wa in ((0, 1.0 - tx), (1, tx)):
            for b, wb in ((0, 1.0 - ty), (1, ty)):
                row = ((i + a) * n + j + b) * n + k
                w0, w1 = wa * wb * (1.0 - tz), wa * wb * tz
                p, q = flat[row], flat[row + 1]
                fx += w0 * p[0] + w1 * q[0]
                fy += w0 * p[1] + w1 * q[1]
                fz += w0 * p[2] + w1 * q[2]
        return fx, fy, fz

    def inside_table(self, x, y, z) -> float:
        """min_i (h_i - |offset_i|), m: positive inside the table (the ``"force_table"`` event's function)."""
        d = self.thruster_offset_m(x, y, z)
        h = self.table_half_size_m
        return min(h[0] - abs(d[0]), h[1] - abs(d[1]), h[2] - abs(d[2]))
