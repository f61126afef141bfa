"""``ionshepherd render SCENARIO.toml -o PHOTO.png``: the synthetic camera photo of a scenario's target.

Also holds :func:`run_force_image`, the ``--image`` mode of ``ionshepherd force`` (the force from a
photo, seed 001 eqs. 15-19), so that the camera path's command-line code lives in one place.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ..errors import InputError, ScenarioError
from ..io.scenario import load_scenario

#: Methods that work on a contour (the photo gives a contour, not a surface).
_PROJECTION_METHODS = ("contour", "grid")


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("render", help="synthetic camera photo of a scenario's target (seed 001, eqs. 15-17)",
                       description="Ray-cast the [target] at the [pose] as the [camera] sees it and write a grey PNG "
                                   "(dark background, Lambert shading, optional [render] blur and noise); see "
                                   "docs/camera.md and docs/scenario.md.")
    p.add_argument("scenario", help="scenario .toml file with [target], [pose], [camera] and optionally [render]")
    p.add_argument("-o", "--output", required=True, metavar="PHOTO.png", help="PNG file to write")
    p.add_argument("--overwrite", action="store_true", help="replace PHOTO.png if it exists")
    p.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..beam.camera import render
    from ..io.images import write_png
    from ..io.camera_scenario import load_render_scenario

    out = Path(args.output)
    if out.exists() and not args.overwrite:
        raise FileExistsError(f"{out}: exists; refusing to overwrite it (pass --overwrite to replace it)")
    if out.suffix.lower() != ".png":
        raise InputError("--output", f"{str(out)!r} is not a .png file", "a file name ending in .png")
    sc = load_render_scenario(load_scenario(args.scenario))
    img = render(sc.target, sc.pose, sc.camera.camera, **sc.render.options)
    write_png(out, img.grey, bit_depth=sc.render.bit_depth, overwrite=args.overwrite)
    cam = sc.camera.camera
    covered = float(img.coverage.mean())
    border = bool(img.coverage[0].any() or img.coverage[-1].any() or img.coverage[:, 0].any()
                  or img.coverage[:, -1].any())
    summary = {"output": str(out), "pixels": list(cam.pixels), "field_of_view_deg": list(cam.field_of_view_deg),
               "target": sc.target.name, "covered_fraction": covered, "touches_border": border,
               "rays": img.rays, "engine": img.engine, **{k: v for k, v in img.settings.items()}}
    if args.json:
        json.dump(summary, sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        fx, fy = cam.field_of_view_deg
        print(f"{out}: {cam.pixels[0]} x {cam.pixels[1]} px, field of view {fx:.3g} x {fy:.3g} deg, "
              f"target covers {100 * covered:.3g} % of the image ({img.rays} rays, {img.engine})")
    if border:
        print(f"ionshepherd render: warning: the target touches the image border; widen the field of view",
              file=sys.stderr)
    return 0


def run_force_image(args: argparse.Namespace) -> int:
    """``ionshepherd force SCENARIO.toml --image PHOTO.png``: the force from a photo and the [camera] table."""
    import warnings
    from dataclasses import replace

    from ..beam.camera import ImageContourWarning, force_from_image
    from ..io.images import read_image
    from ..io.camera_scenario import load_image_force_scenario

    if getattr(args, "contour", None):
        raise InputError("--contour", "does not apply with --image: the photo gives the contour",
                         "drop --contour, or drop --image to use the mesh's contour")
    sc = load_image_force_scenario(load_scenario(args.scenario))
    settings = sc.settings
    if args.method:
        settings = replace(settings, method=args.method)
    if settings.method not in _PROJECTION_METHODS:
        raise ScenarioError("[force] method", f"{settings.method!r} needs the target's surface, which a photo does not give",
                            "one of " + ", ".join(map(repr, _PROJECTION_METHODS)) + " with --image", sc.source)
    grey = read_image(args.image)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ImageContourWarning)
        res = force_from_image(grey, sc.camera.camera, sc.plume, projection_distance_m=sc.projection_distance_m,
                               method=settings.method, **sc.camera.pipeline_options(), **settings.method_options())
    for w in caught:
        if issubclass(w.category, ImageContourWarning):
            print(f"ionshepherd force: warning: {w.message}", file=sys.stderr)
        else:  # pragma: no cover - pass other warnings on
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    if args.plot:
        _plot_image(args, grey, res)
    d = res.as_dict()
    com_key = "center_of_mass_estimate_m" if res.torque_is_estimate else "center_of_mass_m"
    out = {"force_N": d["force_N"], "torque_Nm": d["torque_Nm"], "torque_is_estimate": d["torque_is_estimate"],
           com_key: d[com_key], "intercepted_fraction": d["intercepted_fraction"],
           "method": settings.method, "contour": "image", "image": str(args.image),
           "beam_momentum_flux_N": sc.plume.momentum_flux_N, "plume_model": sc.plume.model,
           **{k: d[k] for k in ("threshold_level", "corrected", "z0_m", "blobs", "holes", "touches_border",
                                 "min_blob_area_px", "min_hole_area_px", "dropped_blobs", "filled_holes",
                                 "dropped_area_px", "contour_points", "contour_area_m2", "projection_distance_m")}}
    if args.json:
        json.dump(out, sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0
    F, T = out["force_N"], out["torque_Nm"]
    print(f"photo {args.image}, method {settings.method}, threshold {out['threshold_level']:.4g}, "
          f"z0 {out['z0_m']:.4g} m, {'corrected' if out['corrected'] else 'uncorrected'} contour "
          f"({out['blobs']} blob(s), {out['holes']} hole(s)), beam thrust {sc.plume.momentum_flux_N:.6g} N")
    print(f"{'F_x N':>13} {'F_y N':>13} {'F_z N':>13} {'T_x N m':>13} {'T_y N m':>13} {'T_z N m':>13} {'share':>7}")
    print(f"{F[0]:13.5e} {F[1]:13.5e} {F[2]:13.5e} {T[0]:13.5e} {T[1]:13.5e} {T[2]:13.5e} "
          f"{out['intercepted_fraction']:7.4f}")
    B = res.center_of_mass_m
    if res.torque_is_estimate:
        print(f"note: the torque is an estimate: the centre of mass is guessed at [{B[0]:.4g}, {B[1]:.4g}, {B[2]:.4g}] m "
              f"(depth z0 on the line of sight through the contour's centroid); an error dB moves the torque by about "
              f"F_z |dB| = {abs(F[2]) * 1e-3:.2e} N m per mm. Give [camera] center_of_mass_m for the torque about a "
              f"known centre of mass (docs/camera.md).")
    else:
        print(f"torque about the given centre of mass [{B[0]:.4g}, {B[1]:.4g}, {B[2]:.4g}] m ([camera] center_of_mass_m)")
    return 0


def _plot_image(args, grey, res) -> None:
    """The photo with the contour found in it (pixel coordinates)."""
    from ..io.plotting import pyplot, save_figure

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 7))
    ax.imshow(grey, cmap="gray", vmin=0, vmax=1, origin="upper")
    for k, ring in enumerate(res.contour.rings_px):
        ax.plot(ring[:, 0], ring[:, 1], "r-", lw=0.8, label="contour" if k == 0 else None)
    ax.set_xlabel("c1 (column, +x)")
    ax.set_ylabel("c2 (row, +y)")
    F = res.force_N
    ax.set_title(f"F = [{F[0]:.4g}, {F[1]:.4g}, {F[2]:.4g}] N, threshold {res.contour.level:.3g}", fontsize=9)
    ax.legend(loc="upper right", fontsize=8)
    save_figure(fig, args.plot, overwrite=args.overwrite)
