"""``ionshepherd render SCENARIO.toml -o PHOTO.png``: the synthetic camera photo of a scenario's target.

Also holds :func:`run_force_image`, the ``--image`` mode of ``ionshepherd force`` (the force from a
photo, seed 001 eqs. 15-19), so that the camera path's command-line code lives in one place.
Argument parsing and printing only: the readers are :mod:`ionshepherd.io.scenarios.camera`, the
runners :func:`ionshepherd.registry.run_render` and :func:`ionshepherd.registry.run_force`.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ..errors import InputError
from ..io.atomic import check_output_file
from ..io.scenario import load_scenario
from ..registry import COMMANDS


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("render", help=COMMANDS["render"].help,
                       description="Ray-cast the [target] at the [pose] as the [camera] sees it and write a grey PNG "
                                   "(dark background, Lambert shading, optional [render] blur and noise); see "
                                   "the \"Camera\" and \"Scenario files\" pages of the ionshepherd documentation.")
    p.add_argument("scenario", help="scenario .toml file with [target], [pose], [camera] and optionally [render]")
    p.add_argument("-o", "--output", required=True, metavar="PHOTO.png", help="PNG file to write")
    p.add_argument("--overwrite", action="store_true", help="replace PHOTO.png if it exists")
    p.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..io.images import write_png

    out = Path(args.output)
    if out.suffix.lower() != ".png":
        raise InputError("--output", f"{str(out)!r} is not a .png file", "a file name ending in .png")
    check_output_file(out, overwrite=args.overwrite)  # before the work: exists, a folder, not writable
    cmd = COMMANDS["render"]
    case = cmd.read(load_scenario(args.scenario))
    res = cmd.run(case)
    write_png(out, res.image.grey, bit_depth=case.render.bit_depth, overwrite=args.overwrite)
    cam = case.camera.camera
    if args.json:
        json.dump({"output": str(out), **res.as_dict()}, sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        fx, fy = cam.field_of_view_deg
        print(f"{out}: {cam.pixels[0]} x {cam.pixels[1]} px, field of view {fx:.3g} x {fy:.3g} deg, "
              f"target covers {100 * res.covered_fraction:.3g} % of the image ({res.image.rays} rays, {res.image.engine})")
    if res.touches_border:
        print("ionshepherd render: warning: the target touches the image border; widen the field of view",
              file=sys.stderr)
    return 0


def run_force_image(args: argparse.Namespace) -> int:
    """``ionshepherd force SCENARIO.toml --image PHOTO.png``: the force from a photo and the [camera] table."""
    from ..io.scenarios import read_image_force

    if getattr(args, "contour", None):
        raise InputError("--contour", "does not apply with --image: the photo gives the contour",
                         "drop --contour, or drop --image to use the mesh's contour")
    if args.plot:
        check_output_file(args.plot, overwrite=args.overwrite)
    case = read_image_force(load_scenario(args.scenario))
    run = COMMANDS["force"].run(case, method=args.method, image=args.image)
    for message in run.warnings:
        print(f"ionshepherd force: warning: {message}", file=sys.stderr)
    res = run.result
    if args.plot:
        from ..io.plots import save_figure
        from ..io.plots.camera import figure_photo_contour

        save_figure(figure_photo_contour(run.grey, res), args.plot, overwrite=args.overwrite)
    out = run.as_dict()
    if args.json:
        json.dump(out, sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0
    sc = case
    F, T = out["force_N"], out["torque_Nm"]
    thr = ("local (half the local contrast at each edge)" if out["threshold"] == "local"
           else f"{out['threshold']} {out['threshold_level']:.4g}")
    print(f"photo {args.image}, method {run.method}, threshold {thr}, "
          f"z0 {out['z0_m']:.4g} m, {'corrected' if out['corrected'] else 'uncorrected'} contour "
          f"({out['blobs']} blob(s), {out['holes']} hole(s)), beam thrust {sc.plume.momentum_flux_N:.6g} N")
    print(f"{'F_x N':>13} {'F_y N':>13} {'F_z N':>13} {'T_x N m':>13} {'T_y N m':>13} {'T_z N m':>13} {'share':>7}")
    from ..io.format import force_scales, format_e

    f_scale, t_scale = force_scales(F, T)  # round-off of the force's and the torque's scale printed as 0
    print(" ".join(format_e(x, f_scale) for x in F) + " " + " ".join(format_e(x, t_scale) for x in T)
          + f" {out['intercepted_fraction']:7.4f}")
    B = res.center_of_mass_m
    if res.torque_is_estimate:
        print(f"note: the torque is an estimate: the centre of mass is guessed at [{B[0]:.4g}, {B[1]:.4g}, {B[2]:.4g}] m "
              f"(depth z0 on the line of sight through the contour's centroid); an error dB moves the torque by about "
              f"F_z |dB| = {abs(F[2]) * 1e-3:.2e} N m per mm. Give [camera] center_of_mass_m for the torque about a "
              f"known centre of mass (the \"Camera\" page of the documentation).")
    else:
        print(f"torque about the given centre of mass [{B[0]:.4g}, {B[1]:.4g}, {B[2]:.4g}] m ([camera] center_of_mass_m)")
    return 0
