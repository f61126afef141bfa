"""The example scenarios shipped inside the package (``ionshepherd/examples/``, package data).

The repository's ``examples/`` is a symbolic link to the same folder, so ``examples/x.toml`` in the
README and ``example_path("x.toml")`` are one file.  Everything here reads the files through
:mod:`importlib.resources`, so it works from an installed wheel in any working folder.

Names are POSIX paths relative to the examples folder: ``"seed001_cylinder.toml"``,
``"sweeps/attitude_map.toml"``.  Relative paths inside the scenario files (a sweep's base scenario
``"../seed001_cylinder.toml"``, a mesh file) resolve against the file's own folder, so the folder is
always handled whole: :func:`copy_examples` copies every file, and a package that is not on the file
system (a zip) is extracted whole once per process.
"""

from __future__ import annotations

import atexit
import os
import shutil
import tempfile
from importlib import resources
from importlib.resources.abc import Traversable
from pathlib import Path

from .atomic import check_output_dir, output_dir, write_bytes_atomic

__all__ = ["EXAMPLE_SUFFIXES", "examples_root", "example_names", "example_path", "example_summary", "copy_examples"]

#: Files that belong to the examples: scenarios and the meshes they may load.
EXAMPLE_SUFFIXES = (".toml", ".stl", ".obj", ".ply")

_extracted: Path | None = None


def _resource_root() -> Traversable:
    return resources.files("ionshepherd") / "examples"


def _walk(node: Traversable, prefix: str = ""):
    for child in sorted(node.iterdir(), key=lambda c: c.name):
        name = f"{prefix}{child.name}"
        if child.is_dir():
            if not child.name.startswith((".", "__")):
                yield from _walk(child, name + "/")
        elif child.name.endswith(EXAMPLE_SUFFIXES):
            yield name, child


def examples_root() -> Path:
    """The examples folder on the file system.

    For an ordinary installation (a folder in ``site-packages``, or the source tree) this is the
    package's own folder; for a package imported from a zip, a temporary copy of the whole folder
    (removed at exit), so that relative paths between the files still resolve.
    """
    global _extracted
    root = _resource_root()
    if isinstance(root, Path) and root.is_dir():
        return root
    if _extracted is None:
        tmp = Path(tempfile.mkdtemp(prefix="ionshepherd-examples-"))
        atexit.register(shutil.rmtree, tmp, ignore_errors=True)
        for name, node in _walk(root):
            dest = tmp / name
            dest.parent.mkdir(parents=True, exist_ok=True)
            dest.write_bytes(node.read_bytes())
        _extracted = tmp
    return _extracted


def example_names() -> list[str]:
    """Every example file, as a name relative to the examples folder (``"sweeps/attitude_map.toml"``), sorted."""
    return [name for name, _ in _walk(_resource_root())]


def example_path(name: str) -> Path:
    """The path of the example ``name`` (``"seed001_cylinder.toml"``, ``"sweeps/attitude_map.toml"``).

    Raises
    ------
    FileNotFoundError
        If there is no such example; the message lists the ones there are.
    """
    names = example_names()
    key = Path(name).as_posix()
    if key not in names:
        raise FileNotFoundError(f"no example {name!r}; the examples are: {', '.join(names)}")
    return examples_root() / key


def example_summary(name: str) -> str:
    """The first comment line of an example scenario (what it is), without the ``#``."""
    text = (_resource_root() / name).read_text(encoding="utf-8")
    for line in text.splitlines():
        if line.startswith("#"):
            return line.lstrip("#").strip()
        if line.strip():
            break
    return ""


def copy_examples(dest: str | os.PathLike, *, overwrite: bool = False) -> list[Path]:
    """Copy every example file into the folder ``dest`` (sub-folders kept) and return the paths written.

    Each file is written atomically (:func:`ionshepherd.io.atomic.write_bytes_atomic`).  Like
    :func:`~ionshepherd.io.atomic.prepare_output_dir`, a folder that exists, is not empty and was not
    made by ionshepherd is refused.  A file that exists in ``dest`` (a copy the user may have edited)
    is never replaced unless ``overwrite`` is True: without it, if any of them exists, nothing is
    written and :class:`FileExistsError` names them.  Everything is checked before the first file is
    written (:func:`~ionshepherd.io.atomic.check_output_dir`), and a failure on the way (a full disk)
    removes the files and folders this call made (:func:`~ionshepherd.io.atomic.output_dir`).
    """
    files = list(_walk(_resource_root()))
    # refuses a user's folder, or one that cannot be written, before anything is written
    out = check_output_dir(dest)
    clash = [name for name, _ in files if (out / name).exists()]
    if clash and not overwrite:
        shown = ", ".join(clash[:3]) + (f" and {len(clash) - 3} more" if len(clash) > 3 else "")
        raise FileExistsError(f"{out}: {shown} exist; refusing to overwrite them (pass --overwrite to replace them)")
    with output_dir(out):
        return [write_bytes_atomic(out / name, node.read_bytes()) for name, node in files]
