"""``ionshepherd force SCENARIO.toml``: the beam's force and torque on a target.

Argument parsing and printing only: the scenario is read and run through
:data:`ionshepherd.registry.COMMANDS` ``["force"]`` (:func:`ionshepherd.io.scenarios.read_force`,
:func:`ionshepherd.registry.run_force`); the figure is :func:`ionshepherd.io.plots.beam.figure_force`.
"""

from __future__ import annotations

import argparse
import json
import sys

from ..beam.force import METHODS
from ..beam.projection import CONTOUR_KINDS
from ..io.atomic import check_output_file
from ..io.scenario import load_scenario
from ..registry import COMMANDS, as_scenario_error


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("force", help=COMMANDS["force"].help,
                       description="Force (thruster frame, N) and torque about the centre of mass (N m) of the ion beam "
                                   "on the target of a scenario file; see docs/scenario.md.")
    p.add_argument("scenario", help="scenario .toml file with [beam], [target], [pose] and optionally [force]")
    p.add_argument("--method", choices=METHODS, help="override [force] method")
    p.add_argument("--contour", choices=CONTOUR_KINDS, help="override [force] contour")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--plot", metavar="FILE.png", help="draw seed 001's figures 3 and 4 (first pose) into FILE.png")
    p.add_argument("--overwrite", action="store_true", help="replace the --plot file if it exists")
    p.add_argument("--image", metavar="PHOTO.png", help="take the contour from this photo and the [camera] table "
                   "(seed 001, eqs. 15-19; docs/camera.md) instead of [target] and [pose]")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if getattr(args, "image", None):
        from .render import run_force_image

        return run_force_image(args)
    if args.plot:  # before the work: the file can be written
        check_output_file(args.plot, overwrite=args.overwrite)
    cmd = COMMANDS["force"]
    case = cmd.read(load_scenario(args.scenario))
    res = cmd.run(case, method=args.method, contour=args.contour)
    if args.plot:
        _plot(args, res)
    if args.json:
        json.dump(res.as_dict(), sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0
    sc = case
    print(f"target {sc.target.name}, method {res.method}, contour {res.contour}, "
          f"beam thrust {sc.plume.momentum_flux_N:.6g} N")
    print(f"{'pose':>5} {'F_x N':>13} {'F_y N':>13} {'F_z N':>13} {'T_x N m':>13} {'T_y N m':>13} {'T_z N m':>13} {'share':>7}")
    for i, r in enumerate(res.rows()):
        F, T = r["force_N"], r["torque_Nm"]
        print(f"{i:5d} {F[0]:13.5e} {F[1]:13.5e} {F[2]:13.5e} {T[0]:13.5e} {T[1]:13.5e} {T[2]:13.5e} "
              f"{r['intercepted_fraction']:7.4f}")
    return 0


def _plot(args, res) -> None:
    """The first pose's figure: lit facets (``surface``) or seed 001's figures 3 and 4 (io.plots)."""
    from ..beam.force import beam_force
    from ..errors import InputError
    from ..io.plots import save_figure

    sc, first, pose = res.case, res.first, res.case.poses()[0]
    try:
        if res.method == "surface":  # lit and shadowed facets
            from ..io.plots.surface import figure_lit_facets

            if first is None:
                first = beam_force(sc.target, pose, sc.plume, method="surface", projection_distance_m=sc.projection_distance_m)
            save_figure(figure_lit_facets(sc.target, pose, first), args.plot, overwrite=args.overwrite)
            return
        from ..io.plots.beam import figure_force

        if first is None:
            st = sc.settings
            first = beam_force(sc.target, pose, sc.plume, method=res.method, contour=res.contour,
                               projection_distance_m=sc.projection_distance_m,
                               **_method_options(st, res.method))
        save_figure(figure_force(sc.target, pose, sc.plume, first, res.contour), args.plot, overwrite=args.overwrite)
    except InputError as exc:
        raise as_scenario_error(exc, sc.source) from None


def _method_options(settings, method: str) -> dict:
    from dataclasses import replace

    return replace(settings, method=method).method_options()
