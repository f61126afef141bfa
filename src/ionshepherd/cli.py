"""The ``ionshepherd`` command line: a thin layer over the library.

``main(argv)`` is testable without a subprocess; it returns an exit code.  Errors that a user
caused (a bad scenario key, a missing file) are printed as one line on stderr with exit code 2;
nothing is written on failure.
"""

from __future__ import annotations

import argparse
import importlib
import platform
import sys

from . import __version__
from .errors import IonShepherdError

__all__ = ["COMMANDS", "main", "build_parser", "versions_text"]

#: The sub-commands, in the order ``--help`` lists them: ``{name: (module, help)}``, the module under
#: ``ionshepherd.commands`` that registers the sub-command with ``add_parser(subparsers)``.  Only the
#: module of the command being run is imported: ``--version`` and ``--help`` import none of them
#: (``help`` is the line ``--help`` shows; tests/test_layers.py checks it is the module's own).
COMMANDS: dict[str, tuple[str, str]] = {
    "force": ("force", "force and torque of the beam on a target (seed 001)"),
    "render": ("render", "synthetic camera photo of a scenario's target (seed 001, eqs. 15-17)"),
    "budget": ("budget", "compensator, thruster and out-of-plane impulse budgets (seed 000)"),
    "simulate": ("simulate", "simulate the relative motion of the shepherd and the debris (seed 000)"),
    "campaign": ("campaign", "the whole de-orbit campaign: orbit decay, thrusters, compensator, attitude"),
    "reproduce": ("reproduce", "regenerate the seeds' tables and figures with the published values"),
    "sweep": ("sweep", "parametric sweep or Monte Carlo of a scenario, on a local or remote Dask cluster"),
    "sweep-plot": ("sweep", "summary plots of a sweep store"),
    "examples": ("examples", "copy the example scenarios into a folder (or --list them)"),
}

_DEPENDENCIES = [
    "numpy", "scipy", "shapely", "trimesh", "embreex", "rtree", "scikit-image", "pillow",
    "pymsis", "matplotlib", "tqdm", "dask", "distributed", "pyarrow", "pandas",
]


def versions_text() -> str:
    """The versions of ionshepherd, Python and every (optional) dependency, one per line."""
    import importlib.metadata

    lines = [f"ionshepherd {__version__}", f"python {platform.python_version()} ({sys.executable})"]
    for name in _DEPENDENCIES:
        try:
            v = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            v = "not installed"
        lines.append(f"{name} {v}")
    return "\n".join(lines)


class _VersionAction(argparse.Action):
    def __init__(self, option_strings, dest, **kwargs):
        super().__init__(option_strings, dest, nargs=0, help="print the versions of ionshepherd and its dependencies")

    def __call__(self, parser, namespace, values, option_string=None):
        print(versions_text())
        parser.exit()


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The ``ionshepherd`` parser, with the full sub-parser of ``command`` only.

    The other sub-commands are placeholders that carry the help line of :data:`COMMANDS`, enough
    for ``--help`` and for argparse's "invalid choice" message; ``command=None`` imports no command
    module at all.  An unknown ``command`` is left to argparse to refuse.
    """
    parser = argparse.ArgumentParser(
        prog="ionshepherd",
        description="Ion beam shepherd toolkit: plume force on debris, relative motion, budgets.",
    )
    parser.add_argument("--version", action=_VersionAction)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    loaded = None
    if command in COMMANDS:
        loaded = COMMANDS[command][0]
    for name, (module_name, help_text) in COMMANDS.items():
        if module_name != loaded:
            sub.add_parser(name, help=help_text, add_help=False)
        elif name not in sub.choices:  # the module registers all its commands (sweep, sweep-plot) at once
            importlib.import_module(f".commands.{module_name}", __package__).add_parser(sub)
    return parser


def _command_name(argv: list[str]) -> str | None:
    """The sub-command named in ``argv``: the first word that is not an option (the top level has
    only ``--version`` and ``--help``, neither takes a value)."""
    for arg in argv:
        if arg == "--":
            return None
        if not arg.startswith("-"):
            return arg
    return None


def main(argv: list[str] | None = None) -> int:
    """Run the command line with ``argv`` (default ``sys.argv[1:]``) and return the exit code."""
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(_command_name(argv))
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 1
    try:
        return int(args.func(args) or 0)
    except (IonShepherdError, FileExistsError) as exc:
        print(f"ionshepherd {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # `ionshepherd ... | head`: the reader left, nothing to report
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except KeyboardInterrupt:
        print(f"ionshepherd {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
