"""Seed 001, the contour from a photo (P11-P14, eqs. 15-19, figure 6) and the force error of the photo path.

Every photo here is rendered by :func:`ionshepherd.beam.camera.render` (ray casting, independent of the
projection code) and run through the seed's pipeline; the reference is the exact force on the mesh
(:func:`ionshepherd.beam.force.beam_force`, ``contour`` method, convex contour of the 512-gon
cylinder).  Error measures: ``e = |F_photo - F_exact| / |F_exact|``; ``e_z`` the signed relative
error of ``F_z``; ``e_xy = |dF_xy| / |F_xy exact|`` for the lateral force (about 1e-3 of ``|F|`` in
the seed's example, so a small contour error is a large share of it).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import shapely

from ..beam import camera as cm
from ..beam import targets
from ..beam.force import beam_force, force_from_contour
from ..beam.plume import Plume
from ..beam.projection import Pose, target_contour
from ..io.plots import pyplot, save_figure
from ..io.report import Comparison, Figure, ReportSection, Table

PUBLISHED_F_N = (-0.487e-4, 0.689e-4, 0.07)
SOURCE = "seed 001, numerical example"
F_PLANE_M = 0.2
Z0_M = 7.0
FOCAL_M = 0.016
#: One fixed seed for every random draw of this part.
SEED = 20150212


def _setup():
    plume = Plume.seed001_example()
    pose = Pose.from_krylov([0.0, 0.0, Z0_M], [0.0, 45.0, 45.0])
    cyl = targets.cylinder(2.6, 2.2, 512)
    return plume, pose, cyl


def _exact(cyl, pose, plume) -> np.ndarray:
    return beam_force(cyl, pose, plume, method="contour", contour="convex", projection_distance_m=F_PLANE_M).force_N


def _errors(F, E) -> tuple[float, float, float]:
    e = float(np.linalg.norm(F - E) / np.linalg.norm(E))
    ez = float(F[2] / E[2] - 1)
    exy = float(np.linalg.norm(F[:2] - E[:2]) / max(np.linalg.norm(E[:2]), 1e-300))
    return e, ez, exy


def criterion_comparisons(F_corr, F_unc, E) -> list[Comparison]:
    """Issue 4's criterion row (|dF|/|F|, corrected) with the lateral errors beside it, and the uncorrected row.

    ``|F|`` is dominated by ``F_z`` (the lateral force is ~1e-3 of it in the seed's example), so the
    criterion alone hides how poorly a photo gives ``F_x`` and ``F_y``: the rows after it show
    ``|dF_xy| / |F_xy|`` and each lateral component's relative error.
    """
    F_corr, F_unc, E = (np.asarray(v, dtype=float) for v in (F_corr, F_unc, E))
    e, ez, exy = _errors(F_corr, E)
    e_u = _errors(F_unc, E)[0]
    lateral = float(np.linalg.norm(E[:2]) / np.linalg.norm(E))
    return [
        Comparison("|F_photo - F_exact| / |F_exact|, corrected (issue 4: under 1 %)", None, e, "", "issue 4 criterion",
                   note=f"dominated by F_z, which is what a photo gives well (dF_z/F_z = {ez:+.2e}); the lateral force "
                        f"is {lateral:.1e} of |F| and much less accurate: see the next rows"),
        Comparison("|F_xy photo - F_xy exact| / |F_xy exact|, corrected (lateral force)", None, exy, "",
                   "beside the issue 4 criterion",
                   note="F_z is what a photo gives well; the lateral force is a small difference of large contributions "
                        "from opposite sides of the contour, and eq. 19's single depth misplaces the near and far parts "
                        "of a deep target"),
        Comparison("dF_x / F_x, corrected", None, float(F_corr[0] / E[0] - 1), "", "beside the issue 4 criterion",
                   note=f"exact F_x {E[0]:.4e} N, photo {F_corr[0]:.4e} N"),
        Comparison("dF_y / F_y, corrected", None, float(F_corr[1] / E[1] - 1), "", "beside the issue 4 criterion",
                   note=f"exact F_y {E[1]:.4e} N, photo {F_corr[1]:.4e} N"),
        Comparison("dF_z / F_z, corrected", None, ez, "", "beside the issue 4 criterion",
                   note=f"exact F_z {E[2]:.5e} N, photo {F_corr[2]:.5e} N"),
        Comparison("|F_photo - F_exact| / |F_exact|, uncorrected", None, e_u, "", "figure 6a, line 2"),
    ]


def _plane(sensor, cam, z0, correct=True):
    g = shapely.transform(sensor, lambda xy: cm.sensor_to_plane(xy, cam, z0, F_PLANE_M, correct))
    return shapely.make_valid(g)


def _force(plane, plume, B) -> np.ndarray:
    return force_from_contour(plane, plume, B, projection_distance_m=F_PLANE_M).force_N


def _mean_offset_px(geom, true, cam) -> float:
    """Mean distance between two contours, in pixels on the plane: symmetric-difference area / perimeter."""
    px = cam.pixel_size_m * F_PLANE_M / cam.focal_length_m
    return float(geom.symmetric_difference(true).area / true.length / px)


def _random_poses(n: int, z: float, rng) -> list[Pose]:
    from scipy.spatial.transform import Rotation

    R = Rotation.random(n, random_state=rng).as_matrix()
    return [Pose([0.0, 0.0, z], r) for r in np.atleast_3d(R).reshape(-1, 3, 3)]


STUDY = "Beyond the seed: the force error of the photo path"
#: The sigmas (m) of the study's z0 Monte Carlo, in the order their draws are made.
Z0_SIGMAS = [0.0, 0.25, 0.5, 1.0, 1.5, 2.0]


def _common():
    plume, pose, cyl = _setup()
    return plume, pose, cyl, _exact(cyl, pose, plume), pose.position_m


def figure6(out_dir: Path, quick: bool = False) -> list[ReportSection]:
    """Figure 6 (a, b) and the headline photo (a job of :data:`ionshepherd.reproduce.runner.PART_JOBS`)."""
    plume, pose, cyl, E, B = _common()
    true = target_contour(cyl, pose, F_PLANE_M, "convex")  # the cylinder is convex: its exact outline
    return [_figure6(Path(out_dir), quick, plume, pose, cyl, E, true, B, 512 if quick else 1024)]


def study(out_dir: Path, quick: bool = False) -> list[ReportSection]:
    """The force-error study's offset and z0 tables (its first random draws)."""
    plume, pose, cyl, E, B = _common()
    return [_study(Path(out_dir), quick, plume, pose, cyl, E, B)]


def resolution(out_dir: Path, quick: bool = False) -> list[ReportSection]:
    """The force-error study's resolution table and figure (no random draw)."""
    plume, pose, cyl, E, B = _common()
    t_n, f_n = _resolution(Path(out_dir), quick, plume, pose, cyl, E, B)
    return [ReportSection(STUDY, tables=[t_n], figures=[f_n])]


def distance(out_dir: Path, quick: bool = False) -> list[ReportSection]:
    """The force-error study's distance table: its random draws continue the z0 Monte Carlo's sequence,
    which is replayed (the same draws, not used) so that the numbers do not depend on who runs first."""
    plume, pose, cyl, E, B = _common()
    rng = np.random.default_rng(SEED + 1)
    K = 20 if quick else 300
    for s in Z0_SIGMAS:
        rng.standard_normal(K if s > 0 else 1)
    return [_distance(Path(out_dir), quick, plume, cyl, rng)]


def build(out_dir: Path, quick: bool = False) -> list[ReportSection]:
    from .runner import PART_JOBS, merge_sections

    return merge_sections([globals()[j](out_dir, quick) for j in PART_JOBS["seed001_camera"]])


# --------------------------------------------------------------------------------------------------
def _figure6(out_dir, quick, plume, pose, cyl, E, true, B, N):
    plt = pyplot()
    cam = cm.Camera((N, N), 10e-6 * 1024 / N, FOCAL_M, np.array([0.0, 0.2, 0.0]))
    cam0 = cam.with_(offset_m=np.zeros(3))
    img = cm.render(cyl, pose, cam)
    img0 = cm.render(cyl, pose, cam0)
    ic = cm.extract_contour(img, cam, z0_m=Z0_M, projection_distance_m=F_PLANE_M)
    ic0 = cm.extract_contour(img0, cam0, z0_m=Z0_M, projection_distance_m=F_PLANE_M)
    unc = _plane(ic.sensor, cam, None, correct=False)
    rows = []
    cases = [("1: exact silhouette of the mesh", true), ("1': photo, camera at the apex", ic0.plane),
             ("2: photo, camera offset 0.2 m along y, uncorrected", unc),
             ("3: photo, offset 0.2 m, corrected (eq. 19, z0 = 7 m)", ic.plane)]
    forces = {}
    for name, g in cases:
        F = _force(g, plume, B)
        forces[name] = F
        e, ez, exy = _errors(F, E)
        rows.append([name, float(g.area), _mean_offset_px(g, true, cam), *map(float, F), e, ez, exy])
    table = Table("seed001_camera_fig6a", f"Figure 6a: contours and their forces ({N} x {N} camera, f_c 16 mm, "
                  f"pixel {cam.pixel_size_m * 1e6:.3g} um, field of view {cam.field_of_view_deg[0]:.3g} deg)",
                  ["contour", "area m^2 (plane f = 0.2 m)", "mean distance to 1, px", "F_x N", "F_y N", "F_z N",
                   "|dF|/|F|", "dF_z/F_z", "|dF_xy|/|F_xy|"], rows,
                  note="Errors against the exact force of the mesh, F = [%.4e, %.4e, %.5e] N." % tuple(E))

    # figure 6a
    fig, axes = plt.subplots(1, 2, figsize=(13, 6))
    for ax, zoom in zip(axes, (False, True)):
        for (name, g), style in zip(cases, ("k-", "c--", "r-", "b:")):
            for k, poly in enumerate(shapely.get_parts(g)):
                x, y = poly.exterior.xy
                ax.plot(x, y, style, lw=1.6 if style == "k-" else 1.2, label=name if k == 0 else None)
        _contour_axes(ax, zoom, true, "seed 001, figure 6a: contour of the projection (plane f = 0.2 m)",
                      "y_p, m (down, as in the photo)")
    save_figure(fig, out_dir / "seed001_camera_fig6a.png")

    # figure 6b: z0 with a normal error
    rng = np.random.default_rng(SEED)
    draws = {s: float(max(Z0_M + s * rng.standard_normal(), 1.0)) for s in (1.0, 1.5)}
    fig, axes = plt.subplots(1, 2, figsize=(13, 6))
    g_b = {s: _plane(ic.sensor, cam, z) for s, z in draws.items()}
    for ax, zoom in zip(axes, (False, True)):
        for (name, g), style in zip([("1: exact silhouette", true)] +
                                    [(f"{k + 2}: corrected with z0 = {draws[s]:.2f} m (sigma {s:g} m draw)", g_b[s])
                                     for k, s in enumerate(draws)], ("k-", "r--", "b:")):
            x, y = g.exterior.xy if isinstance(g, shapely.Polygon) else max(g.geoms, key=lambda p: p.area).exterior.xy
            ax.plot(x, y, style, lw=1.4, label=name)
        for s_, col in ((1.0, "r"), (1.5, "b")):
            for k_, z_ in enumerate((Z0_M - s_, Z0_M + s_)):
                g_ = _plane(ic.sensor, cam, z_)
                g_ = g_ if isinstance(g_, shapely.Polygon) else max(g_.geoms, key=lambda p: p.area)
                ax.plot(*g_.exterior.xy, col + "-", lw=0.5, alpha=0.45,
                        label=f"z0 = 7 -/+ {s_:g} m" if k_ == 0 else None)
        _contour_axes(ax, zoom, true, "seed 001, figure 6b: centre-of-mass distance with a normal error", "y_p, m")
    save_figure(fig, out_dir / "seed001_camera_fig6b.png")
    rows_b = []
    for s, z in draws.items():
        F = _force(g_b[s], plume, B)
        e, ez, exy = _errors(F, E)
        rows_b.append([s, z, _mean_offset_px(g_b[s], true, cam), e, ez, exy])
    table_b = Table("seed001_camera_fig6b", "Figure 6b: the drawn z0 and the resulting contour and force",
                    ["sigma m", "z0 drawn m", "mean distance to 1, px", "|dF|/|F|", "dF_z/F_z", "|dF_xy|/|F_xy|"], rows_b,
                    note=f"One draw per sigma from numpy's default_rng({SEED}); the Monte Carlo statistics are in the "
                         "force-error study below.")

    # the headline accuracy figure: the photo with its contour
    F3 = forces[cases[3][0]]
    F2 = forces[cases[2][0]]
    e3, ez3, exy3 = _errors(F3, E)
    e2, ez2, exy2 = _errors(F2, E)
    fig, axes = plt.subplots(1, 2, figsize=(13, 6.5))
    axes[0].imshow(img.grey, cmap="gray", vmin=0, vmax=1)
    for r in ic.rings_px:
        axes[0].plot(r[:, 0], r[:, 1], "r-", lw=0.7)
    axes[0].set_title(f"rendered photo {N} x {N}, camera offset 0.2 m along y; contour ({ic.threshold_method} threshold)",
                      fontsize=9)
    axes[0].set_xlabel("c1 (column, +x)")
    axes[0].set_ylabel("c2 (row, +y)")
    r0 = max(ic.rings_px, key=len)
    k = int(np.argmin(r0[:, 1]))
    cx, cy = r0[k]
    axes[1].imshow(img.grey, cmap="gray", vmin=0, vmax=1, interpolation="nearest")
    axes[1].plot(r0[:, 0], r0[:, 1], "r.-", lw=0.8, ms=3, label="sub-pixel contour (find_contours)")
    # the exact outline in the photo: the mesh's vertices through the camera model, convex hull (convex target)
    V = np.asarray(cyl.vertices_m) @ pose.rotation.T + pose.position_m
    hull = shapely.convex_hull(shapely.multipoints(cam.project(V)))
    hc, hr = cam.sensor_to_pixel(*np.asarray(hull.exterior.coords).T)
    axes[1].plot(hc, hr, "c-", lw=0.8, label="exact outline (mesh through the camera model)")
    axes[1].set_xlim(cx - 12, cx + 12)
    axes[1].set_ylim(cy + 8, cy - 8)
    axes[1].set_title("zoom: pixels and the sub-pixel contour", fontsize=9)
    axes[1].legend(fontsize=8, loc="lower right")
    fig.suptitle(f"Photo path, {N} x {N}, offset 0.2 m: |dF|/|F| = {e3:.2e} corrected ({e2:.2e} uncorrected); "
                 f"dF_z/F_z = {ez3:+.2e}; lateral |dF_xy|/|F_xy| = {exy3:.2f}", fontsize=10)
    save_figure(fig, out_dir / "seed001_camera_accuracy.png")

    sec = ReportSection(
        "Seed 001: the contour from a photo (P11-P13, eqs. 15-19, figure 6)",
        intro="The seed's cylinder (512-gon bases) at [0, 0, 7] m, Krylov [0, 45, 45] deg, photographed by a pinhole "
              f"camera of {N} x {N} pixels of {cam.pixel_size_m * 1e6:.3g} um, focal length 16 mm (field of view "
              f"{cam.field_of_view_deg[0]:.3g} deg), focal point at the apex or offset by 0.2 m along y. Photos are "
              "ray-cast (trimesh/Embree, 8 x 8 supersampling at the edges, Lambert shading), independently of the "
              "projection code; the pipeline is the seed's: grey image, threshold (half the local contrast at each edge, "
              "docs/camera.md), scikit-image's sub-pixel "
              "contour, eq. 15, the offset correction (eq. 19, with the factor f, see notes), the exact contour "
              "integral for the force.",
        tables=[table, table_b],
        figures=[Figure("seed001_camera_fig6a.png", "Figure 6a: contour 1 (exact), 2 (offset camera, uncorrected), "
                        "3 (corrected); 1' is the photo of a camera at the apex"),
                 Figure("seed001_camera_fig6b.png", "Figure 6b: corrected contours with z0 drawn with sigma 1 m and 1.5 m"),
                 Figure("seed001_camera_accuracy.png", f"The {N} x {N} photo with a 0.2 m offset: contour and force error")],
    )
    for i, name in enumerate(("F_x", "F_y", "F_z")):
        sec.comparisons.append(Comparison(
            f"{name} from the photo ({N} x {N}, offset 0.2 m, corrected)", PUBLISHED_F_N[i], float(F3[i]), "N", SOURCE,
            0.05, "the seed prints no force from a photo; compared with its example's force. "
                  + ("Lateral components: eq. 19's single z0 misplaces the near and far parts of the cylinder "
                     f"(depths 5.6-8.4 m); the photo's {name} differs from the exact {E[i]:.4e} N by "
                     f"{100 * (F3[i] / E[i] - 1):+.0f} %" if i < 2 else
                     f"exact F_z {E[2]:.5e} N; photo differs by {100 * ez3:+.3f} %")))
    sec.comparisons += criterion_comparisons(F3, F2, E)
    sec.notes += [
        "Figure 6a reproduces qualitatively: the uncorrected contour (2) is shifted by the offset's parallax, about "
        f"f * 0.2 m / z and {rows[2][2]:.1f} pixels on average here; the corrected one (3) lies within "
        f"{rows[3][2]:.2f} px of the exact silhouette, as close as the apex camera's own photo (1', "
        f"{rows[1][2]:.2f} px). The seed does not print its figure's numbers, so the comparison is with our exact "
        "contour, not with the seed's lines.",
        "Figure 6b reproduces the seed's statement that the contour stays acceptable: an error dz0 moves the corrected "
        "contour by f |c| |1/z0 - 1/z0_true|, about 0.8 mm on the plane f = 0.2 m per metre at 7 m (6 pixels of the "
        f"{N}-pixel camera at 1024 px, about 1 % of the contour's size; thin lines: z0 = 7 -/+ sigma). F_z moves "
        "by about 1e-3 for a 1.3 m error, but the small lateral force changes by up to 160 % (table above and the "
        "Monte Carlo below). The seed's draws are unknown; ours come from a fixed seed.",
        "Eq. 18 as printed, x'_p = x'_s - x~/z'_T, is dimensionally inconsistent (x~/z'_T has no length); from eq. 17 "
        "with z~ = 0 the exact correction is x_p = x_s - f x~ / z_T. The printed form holds on the normalised plane "
        "f = 1. Eq. 16 writes P_C = P_T + L_TC although L_TC is defined as the camera's position in the thruster "
        "frame (which would give P_C = P_T - L_TC); we take offset_m as the camera's position and use the sign "
        "that follows.",
        "Eq. 15 with 1-based pixel indices at pixel centres would shift the contour by half a pixel; we use 0-based "
        "indices with centres at integers, x_s = Delta (c1 + 1/2 - N/2), which puts the optical axis at the sensor's "
        "centre (docs/camera.md).",
        "The seed's step 3.B.4 cites eqs. (18); only eq. (19), with z0 for every point, is usable, and it is exact "
        "only for points at depth z0. For the cylinder (depths 5.6-8.4 m) the remaining error moves F_z by about "
        "1e-5 but the small lateral force by 15-30 %; the lateral components of a photo-based force are therefore "
        "much less accurate than F_z.",
    ]
    return sec


# --------------------------------------------------------------------------------------------------
def _study(out_dir, quick, plume, pose, cyl, E, B):
    plt = pyplot()
    rng = np.random.default_rng(SEED + 1)
    sec = ReportSection(
        STUDY,
        intro="The error of the force computed from a rendered photo against the exact force of the mesh, as a "
              "function of the camera offset, the error of the distance estimate z0, the image resolution and the "
              "distance. Cameras are framed so that the cylinder spans 80 % of the half-sensor seen from a 0.2 m "
              "offset (f_c 16 mm). Monte Carlo draws use numpy's default_rng with a fixed seed "
              f"({SEED + 1}).",
    )
    N_off = 256 if quick else 512
    base = cm.Camera.framing(cyl, pose, pixels=(N_off, N_off), focal_length_m=FOCAL_M, offset_m=(0, 0.2, 0), fill=0.8)

    # -- offset -------------------------------------------------------------------------------------------
    offsets = [(0, 0, 0), (0, 0.05, 0), (0, 0.1, 0), (0, 0.2, 0), (0, 0.3, 0), (0, 0.5, 0), (0.2, 0, 0),
               (0.1414, 0.1414, 0)]
    if quick:
        offsets = [(0, 0, 0), (0, 0.2, 0), (0, 0.5, 0)]
    rows = []
    sensor_02 = None
    for off in offsets:
        cam = base.with_(offset_m=np.array(off, float))
        ic = cm.extract_contour(cm.render(cyl, pose, cam), cam, z0_m=Z0_M, projection_distance_m=F_PLANE_M)
        if off == (0, 0.2, 0):
            sensor_02, cam_02 = ic.sensor, cam
        Fc = _force(ic.plane, plume, B)
        Fu = _force(_plane(ic.sensor, cam, None, correct=False), plume, B)
        ec, ezc, exyc = _errors(Fc, E)
        eu, ezu, exyu = _errors(Fu, E)
        rows.append([f"[{off[0]:g}, {off[1]:g}, {off[2]:g}]", float(np.linalg.norm(off)), ec, eu, ezc, ezu, exyc, exyu])
    t_off = Table("seed001_camera_offset", f"Force error against the camera offset ({N_off} x {N_off}, z0 exact)",
                  ["offset_m", "|offset| m", "e corrected", "e uncorrected", "e_z corrected", "e_z uncorrected",
                   "e_xy corrected", "e_xy uncorrected"], rows)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ys = [r for r in rows if r[0].startswith("[0, ")]
    d = [r[1] for r in ys]
    ax.semilogy(d, [max(r[2], 1e-7) for r in ys], "bo-", label="|dF|/|F|, corrected (eq. 19)")
    ax.semilogy(d, [max(r[3], 1e-7) for r in ys], "rs--", label="|dF|/|F|, uncorrected")
    ax.semilogy(d, [max(r[6], 1e-7) for r in ys], "b^:", label="lateral |dF_xy|/|F_xy|, corrected")
    ax.axhline(0.01, color="gray", lw=0.8)
    ax.set_xlabel("camera offset along y, m")
    ax.set_ylabel("relative error")
    ax.set_title(f"force error vs camera offset ({N_off} x {N_off}, z0 = 7 m exact)", fontsize=9)
    ax.legend(fontsize=8)
    save_figure(fig, out_dir / "seed001_camera_offset.png")

    # -- z0 error (Monte Carlo on one photo) -----------------------------------------------------------------
    sigmas = Z0_SIGMAS
    K = 20 if quick else 300
    rows_z = []
    for s in sigmas:
        z0s = np.maximum(Z0_M + s * rng.standard_normal(K if s > 0 else 1), 1.0)
        errs = np.array([_errors(_force(_plane(sensor_02, cam_02, z), plume, B), E) for z in z0s])
        e, ez, exy = errs.T
        rows_z.append([s, len(z0s), float(np.mean(e)), float(np.percentile(e, 95)), float(np.max(e)),
                       float(np.mean(np.abs(ez))), float(np.percentile(np.abs(ez), 95)), float(np.mean(exy))])
    t_z = Table("seed001_camera_z0_error", f"Force error against the z0 error (Monte Carlo, {K} draws per sigma, "
                f"{N_off} x {N_off}, offset 0.2 m, one photo)",
                ["sigma m", "draws", "mean e", "95 % e", "max e", "mean |e_z|", "95 % |e_z|", "mean e_xy"], rows_z,
                note="z0 = 7 m + sigma * N(0, 1), floored at 1 m.")
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.plot(sigmas, [r[2] for r in rows_z], "bo-", label="mean |dF|/|F|")
    ax.plot(sigmas, [r[3] for r in rows_z], "b--", label="95th percentile")
    ax.plot(sigmas, [r[5] for r in rows_z], "gs-", label="mean |dF_z|/F_z")
    ax.axhline(0.01, color="gray", lw=0.8)
    ax.set_xlabel("sigma of the z0 error, m")
    ax.set_ylabel("relative error")
    ax.set_title("force error vs distance-estimate error (offset 0.2 m)", fontsize=9)
    ax.legend(fontsize=8)
    save_figure(fig, out_dir / "seed001_camera_z0_error.png")

    sec.tables += [t_off, t_z]  # then the resolution and distance jobs' tables (merge_sections)
    sec.figures += [Figure("seed001_camera_offset.png", "Force error vs camera offset, corrected and uncorrected"),
                    Figure("seed001_camera_z0_error.png", "Force error vs the error of the distance estimate z0")]
    return sec


def _distance(out_dir, quick, plume, cyl, rng):
    """The force error against the distance, random attitudes (``rng`` where the z0 Monte Carlo left it)."""
    plt = pyplot()
    # -- distance, random attitudes ---------------------------------------------------------------------------------
    zs = [5.0, 7.0, 10.0, 15.0, 20.0]
    n_att = 1 if quick else 5
    N_d = 128 if quick else 512
    near = Pose([0.0, 0.0, zs[0]], np.eye(3))
    # frame for the nearest distance, whatever the attitude: the cylinder's bounding sphere
    r_b = cyl.extent_m
    half = math.tan(math.asin(r_b / zs[0])) + 0.2 / (zs[0] - r_b)
    cam_d = cm.Camera((N_d, N_d), 2 * half * FOCAL_M / N_d / 0.95, FOCAL_M, np.array([0.0, 0.2, 0.0]))
    del near
    rows_d = []
    for z in zs:
        poses = _random_poses(n_att, z, rng)
        res = []
        for p in poses:
            Ep = _exact(cyl, p, plume)
            ic = cm.extract_contour(cm.render(cyl, p, cam_d), cam_d, z0_m=z, projection_distance_m=F_PLANE_M)
            res.append(_errors(_force(ic.plane, plume, p.position_m), Ep)
                       + _errors(_force(_plane(ic.sensor, cam_d, max(z + rng.standard_normal(), 1.0)), plume,
                                        p.position_m), Ep)
                       + (float(Ep[2] / plume.momentum_flux_N), float(math.sqrt(ic.plane.area / math.pi) * 2
                                                                    / (cam_d.pixel_size_m * F_PLANE_M / FOCAL_M))))
        a = np.array(res)
        rows_d.append([z, n_att, float(a[:, 6].mean()), float(a[:, 7].mean()), float(a[:, 0].mean()),
                       float(a[:, 0].max()), float(np.abs(a[:, 1]).mean()), float(a[:, 3].mean()), float(a[:, 3].max())])
    t_d = Table("seed001_camera_distance", f"Force error against the distance (fixed camera {N_d} x {N_d}, "
                f"offset 0.2 m, {n_att} random attitudes per distance)",
                ["z m", "attitudes", "mean intercepted share", "mean target size px", "mean e (z0 exact)",
                 "max e (z0 exact)", "mean |e_z| (z0 exact)", "mean e (z0 sigma 1 m)", "max e (z0 sigma 1 m)"], rows_d,
                note="The camera is framed for the nearest distance; farther targets cover fewer pixels. Attitudes "
                     "uniform on SO(3) (scipy Rotation.random).")
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.semilogy(zs, [max(r[4], 1e-8) for r in rows_d], "bo-", label="mean |dF|/|F|, z0 exact")
    ax.semilogy(zs, [max(r[7], 1e-8) for r in rows_d], "rs--", label="mean |dF|/|F|, z0 with sigma 1 m")
    ax.axhline(0.01, color="gray", lw=0.8)
    ax.set_xlabel("distance to the centre of mass z, m")
    ax.set_ylabel("relative error")
    ax.set_title(f"force error vs distance ({N_d} x {N_d}, offset 0.2 m)", fontsize=9)
    ax.legend(fontsize=8)
    save_figure(fig, out_dir / "seed001_camera_distance.png")

    sec = ReportSection(STUDY, tables=[t_d],
                        figures=[Figure("seed001_camera_distance.png", "Force error vs distance, random attitudes")])
    sec.notes += [
        "The photo is cut at half the local contrast between the sky and the face beside each edge: with Lambert "
        "shading a single (fixed or Otsu) level is not, and put the contour up to about 0.4 px off the edge where "
        "the target is darkest or brightest (the former default; docs/camera.md, 'The threshold').",
        "The uncorrected contour's error grows linearly with the offset (parallax f c / z0); the corrected one is "
        "limited by eq. 19's single depth, a floor that also grows with the offset but stays far below 1 % in |F| "
        "for the seed's 0.1-0.2 m.",
    ]
    return sec


def _resolution(out_dir, quick, plume, pose, cyl, E, B):
    """The force error against the image resolution (no random draw): its table and figure."""
    plt = pyplot()
    # -- resolution ----------------------------------------------------------------------------------------------
    Ns = [64, 128, 256] if quick else [64, 128, 256, 512, 1024, 2048]
    rows_n = []
    for N in Ns:
        for off in ((0, 0, 0), (0, 0.2, 0)):
            cam = cm.Camera.framing(cyl, pose, pixels=(N, N), focal_length_m=FOCAL_M, offset_m=(0, 0.2, 0),
                                    fill=0.8).with_(offset_m=np.array(off, float))
            img = cm.render(cyl, pose, cam)
            for src in ("grey", "binary"):
                ic = cm.extract_contour(img, cam, z0_m=Z0_M, projection_distance_m=F_PLANE_M, contour_source=src)
                e, ez, exy = _errors(_force(ic.plane, plume, B), E)
                rows_n.append([N, float(off[1]), src, cam.pixel_size_m * F_PLANE_M / FOCAL_M * 1e6, e, ez, exy])
    t_n = Table("seed001_camera_resolution", "Force error against the image resolution (z0 exact)",
                ["N = M", "offset y m", "contour from", "pixel on the plane um", "e", "e_z", "e_xy"], rows_n,
                note="'grey': scikit-image's find_contours on the grey image at half the local contrast (sub-pixel); "
                     "'binary': on the binary image at 0.5 (the seed's pixel contour). With the camera at the apex the "
                     "error is the pixels' alone; with the 0.2 m offset eq. 19's single z0 adds a floor of 3-5e-4.")
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for off, src, style in ((0.0, "grey", "bo-"), (0.0, "binary", "co--"), (0.2, "grey", "rs-"), (0.2, "binary", "ms--")):
        sel = [r for r in rows_n if r[1] == off and r[2] == src]
        ax.loglog([r[0] for r in sel], [max(r[4], 1e-8) for r in sel], style, label=f"offset {off:g} m, {src} contour")
    ax.axhline(0.01, color="gray", lw=0.8)
    ax.set_xlabel("pixels across (N = M)")
    ax.set_ylabel("|dF|/|F|")
    ax.set_title("force error vs resolution (seed's cylinder, z0 exact)", fontsize=9)
    ax.legend(fontsize=8)
    save_figure(fig, out_dir / "seed001_camera_resolution.png")

    return t_n, Figure("seed001_camera_resolution.png", "Force error vs image resolution")


def _contour_axes(ax, zoom: bool, true, title: str, ylabel: str) -> None:
    """Figure 6's panel layout: the whole contour (y down, as in the photo) or a zoom at its extreme -y point."""
    if zoom:
        c = np.asarray(true.exterior.coords)
        top = c[np.argmin(c[:, 1])]
        ax.set_xlim(top[0] - 0.006, top[0] + 0.006)
        ax.set_ylim(top[1] + 0.002, top[1] - 0.008)  # y down, as in the photo
        ax.set_title("zoom at the contour's extreme -y point", fontsize=9)
    else:
        ax.set_title(title, fontsize=9)
        ax.legend(fontsize=7, loc="upper left")
        ax.invert_yaxis()
    ax.set_aspect("equal")
    ax.set_xlabel("x_p, m")
    ax.set_ylabel(ylabel)
