"""The ``ionshepherd`` command line: a thin layer over the library.

``main(argv)`` is testable without a subprocess; it returns an exit code.  Errors that a user
caused (a bad scenario key, a missing file) and failures of the operating system (a folder not
writable, a full disk, a name too long, a folder where a file is expected, a damaged JSON file)
are printed here, at one place, as one line on stderr with exit code 2 (:func:`error_line`);
``ionshepherd --debug COMMAND ...`` raises them instead, with the traceback.  Ctrl-C ends with exit
code 130, SIGTERM (in the commands that handle it) with 143.
"""

from __future__ import annotations

import argparse
import errno
import importlib
import json
import os
import platform
import sys

from . import __version__
from .errors import IonShepherdError, interrupt_of

__all__ = ["COMMANDS", "main", "build_parser", "versions_text", "error_line"]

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
        try:
            print(versions_text(), flush=True)
        except BrokenPipeError:  # `ionshepherd --version | head -1`: the reader left
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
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
    parser.add_argument("--debug", action="store_true", help=_DEBUG_HELP)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    loaded = None
    if command in COMMANDS:
        loaded = COMMANDS[command][0]
    for name, (module_name, help_text) in COMMANDS.items():
        if module_name != loaded:
            sub.add_parser(name, help=help_text, add_help=False)
        elif name not in sub.choices:  # the module registers all its commands (sweep, sweep-plot) at once
            importlib.import_module(f".commands.{module_name}", __package__).add_parser(sub)
            for own, (mod, _) in COMMANDS.items():  # --debug after the command name too
                if mod == module_name and own in sub.choices:
                    sub.choices[own].add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                                                  help=_DEBUG_HELP)
    return parser


_DEBUG_HELP = "on an error, show the Python traceback instead of one line"

#: What to do about an :class:`OSError`, by ``errno`` (the ``fix:`` of its one line).
_OS_FIXES: dict[int, str] = {
    errno.EACCES: "check the permissions of the path, or choose a folder you can write to",
    errno.EPERM: "check the permissions of the path, or choose a folder you can write to",
    errno.EROFS: "choose a folder on a writable file system",
    errno.ENOSPC: "free some disk space, or choose a folder on another disk",
    errno.EDQUOT: "free some space in your disk quota, or choose a folder on another disk",
    errno.EFBIG: "choose a folder on a file system that takes larger files",
    errno.ENAMETOOLONG: "a shorter name (at most 255 bytes per file or folder name on most file systems)",
    errno.EISDIR: "the name of a file, not of a folder",
    errno.ENOTDIR: "a path whose parents are all folders (one of them is a file)",
    errno.ENOENT: "the path of an existing file or folder",
    errno.EEXIST: "another name, or remove the file that is there",
    errno.ENOTEMPTY: "another name, or an empty folder",
    errno.ELOOP: "a path without a loop of symbolic links",
    errno.EMFILE: "close other programs' files, or raise the limit of open files (ulimit -n)",
    errno.ENFILE: "close other programs' files",
    errno.EIO: "check the disk (an input/output error), or choose a folder on another disk",
    errno.ENXIO: "a regular file, not a device or a FIFO",
    errno.ECONNREFUSED: "check the --scheduler address and that the scheduler is running",
    errno.ETIMEDOUT: "check the --scheduler address and the network, or raise --connect-timeout",
}


def _one_line(text: str) -> str:
    """``text`` on one line (an error message with line breaks joined by "; ")."""
    return "; ".join(line.strip() for line in str(text).splitlines() if line.strip())


def error_line(exc: BaseException) -> str:
    """The one line printed for an error: ``PATH: what happened (fix: ...)`` for an :class:`OSError`,
    the message of an :class:`~ionshepherd.errors.IonShepherdError` (it names the file, the table and
    the key), a located message for a damaged JSON file."""
    if isinstance(exc, OSError) and not (exc.errno is None and exc.filename is None):
        what = exc.strerror or str(exc)
        names = [os.fsdecode(f) for f in (exc.filename, exc.filename2) if f is not None]
        head = " -> ".join(names) + ": " if names else ""
        fix = _OS_FIXES.get(exc.errno, "check the path and the folder it is in")
        return _one_line(f"{head}{what} (fix: {fix})")
    if isinstance(exc, json.JSONDecodeError):
        return _one_line(f"damaged JSON file: {exc.msg} at line {exc.lineno} column {exc.colno} "
                         "(fix: restore the file from the run that wrote it, or run that command again)")
    return _one_line(str(exc))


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
    debug = getattr(args, "debug", False)
    try:
        return int(args.func(args) or 0)
    except BrokenPipeError:  # `ionshepherd ... | head`: the reader left, nothing to report
        if debug:
            raise
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except (IonShepherdError, OSError, json.JSONDecodeError) as exc:
        if debug:
            raise
        print(f"ionshepherd {args.command}: error: {error_line(exc)}", file=sys.stderr)
        return 2
    except MemoryError:  # past the size budget's estimates (io/sizes.py): still one line
        if debug:
            raise
        print(f"ionshepherd {args.command}: error: ran out of memory (fix: a smaller case, or a lower "
              "IONSHEPHERD_MEMORY_LIMIT so that the size budget refuses it before it starts)", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, SystemError) as exc:
        exc = interrupt_of(exc)
        if exc is None:  # a SystemError that no signal caused
            raise
        code = int(getattr(exc, "exit_code", 130))  # 143: SIGTERM, raised as a KeyboardInterrupt by the command
        print(f"ionshepherd {args.command}: {'terminated' if code == 143 else 'interrupted'}", file=sys.stderr)
        return code


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
