"""Figures of the beam side: seed 001's figures 3 (target in the thruster frame) and 4 (contour and beam elements),
and the two together (``ionshepherd force --plot``)."""

from __future__ import annotations

import numpy as np
import shapely

from ...beam.force import ForceResult
from ...beam.force.grid import beam_grid, element_inclusion
from ...beam.plume import Plume
from ...beam.projection import Pose, to_thruster_frame
from ...beam.targets import Target
from . import pyplot

__all__ = ["figure_target_in_thruster_frame", "figure_contour_and_elements", "draw_contour", "figure_force"]


def figure_target_in_thruster_frame(target: Target, pose: Pose, plume: Plume, ax=None):
    """Seed 001, figure 3: the target's mesh in the thruster frame, with the beam's divergence cone."""
    plt = pyplot()
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    if ax is None:
        fig = plt.figure(figsize=(6, 6))
        ax = fig.add_subplot(111, projection="3d")
    else:
        fig = ax.figure
    pts = to_thruster_frame(target.vertices_m, pose)
    tri = pts[target.faces]
    ax.add_collection3d(Poly3DCollection(tri, facecolor="#9ab7d3", edgecolor="#35587a", linewidth=0.2, alpha=0.8))
    zmax = float(pts[:, 2].max()) * 1.05
    t = np.linspace(0, 2 * np.pi, 60)
    for z in np.linspace(0, zmax, 6)[1:]:
        r = z * plume.tan_divergence
        ax.plot(r * np.cos(t), r * np.sin(t), np.full_like(t, z), color="#d08030", lw=0.6)
    for ang in np.linspace(0, 2 * np.pi, 8, endpoint=False):
        r = zmax * plume.tan_divergence
        ax.plot([0, r * np.cos(ang)], [0, r * np.sin(ang)], [0, zmax], color="#d08030", lw=0.6)
    span = max(np.ptp(pts[:, 0]), np.ptp(pts[:, 1]), zmax * plume.tan_divergence * 2, 1e-9)
    c = pts.mean(axis=0)
    ax.set_xlim(c[0] - span / 2, c[0] + span / 2)
    ax.set_ylim(c[1] - span / 2, c[1] + span / 2)
    ax.set_zlim(0, zmax)
    ax.set_xlabel("x_T, m")
    ax.set_ylabel("y_T, m")
    ax.set_zlabel("z_T, m")
    ax.set_title(f"{target.name} in the thruster frame (beam cone, a0 = {np.degrees(plume.divergence_rad):.1f} deg)")
    return fig


def draw_contour(ax, geom, **kw):
    polys = [geom] if isinstance(geom, shapely.Polygon) else list(getattr(geom, "geoms", []))
    first = True
    for p in polys:
        for ring in [p.exterior, *p.interiors]:
            xy = np.asarray(ring.coords)
            ax.plot(xy[:, 0], xy[:, 1], label=kw.pop("label", None) if first else None, **kw)
            first = False


def figure_contour_and_elements(result: ForceResult, plume: Plume, rings: int = 20, sectors: int = 36,
                                node_rule: str = "all"):
    """Seed 001, figure 4: (a) the contour with the beam elements, (b) the element nodes inside the contour."""
    plt = pyplot()
    f = result.projection_distance_m
    g = beam_grid(f, plume.divergence_rad, rings, sectors)  # a coarse grid, legible as in the seed's figure
    mask = element_inclusion(g, result.contour, node_rule)
    fig, axes = plt.subplots(1, 2, figsize=(11, 5.2))
    R = g.ring_radii_m
    t = np.linspace(0, 2 * np.pi, 361)
    step_r = max(1, len(R) // 20)
    step_s = max(1, g.nodes_xy.shape[1] // 72)
    for ax in axes:
        for r in R[::step_r]:
            ax.plot(r * np.cos(t), r * np.sin(t), ":", color="0.6", lw=0.6)
        for j in range(0, g.nodes_xy.shape[1], step_s):
            ax.plot([0, g.nodes_xy[-1, j, 0]], [0, g.nodes_xy[-1, j, 1]], ":", color="0.6", lw=0.6)
        draw_contour(ax, result.contour, color="k", lw=2.0, label="contour")
        ax.set_aspect("equal")
        ax.set_xlabel("x_p, m")
        ax.set_ylabel("y_p, m")
    axes[0].set_title("(a) contour of the projection and beam elements")
    nodes = g.nodes_xy
    inside = shapely.intersects_xy(result.contour, nodes[..., 0], nodes[..., 1])
    axes[1].plot(nodes[..., 0][inside], nodes[..., 1][inside], ".", ms=3, color="#c03030", label="nodes inside")
    c = g.centers_xy[mask]
    axes[1].plot(c[:, 0], c[:, 1], ".", ms=1.5, color="#3060c0", label="counted elements")
    axes[1].set_title(f"(b) nodes inside the contour ({int(mask.sum())} of {mask.size} elements counted)")
    axes[1].legend(loc="upper right", fontsize=8)
    F = result.force_N
    fig.suptitle(f"F = [{F[0]:.4g}, {F[1]:.4g}, {F[2]:.4g}] N ({result.method})", fontsize=10)
    return fig


def figure_force(target: Target, pose: Pose, plume: Plume, result: ForceResult, contour: str):
    """``ionshepherd force --plot``: figure 3 (target and beam cone) beside figure 4's two contour panels."""
    plt = pyplot()
    fig = plt.figure(figsize=(16, 5.5))
    ax3 = fig.add_subplot(1, 3, 1, projection="3d")
    figure_target_in_thruster_frame(target, pose, plume, ax=ax3)
    sub = figure_contour_and_elements(result, plume)
    # copy the contour panels into the combined figure
    for k, src in enumerate(sub.axes):
        ax = fig.add_subplot(1, 3, k + 2)
        for line in src.get_lines():
            ax.plot(*line.get_data(), linestyle=line.get_linestyle(), marker=line.get_marker(),
                    color=line.get_color(), lw=line.get_linewidth(), ms=line.get_markersize(), label=line.get_label())
        ax.set_aspect("equal")
        ax.set_title(src.get_title(), fontsize=9)
        ax.set_xlabel("x_p, m")
        ax.set_ylabel("y_p, m")
    plt.close(sub)
    F = result.force_N
    fig.suptitle(f"{target.name}: F = [{F[0]:.4g}, {F[1]:.4g}, {F[2]:.4g}] N ({result.method}, {contour})")
    return fig
