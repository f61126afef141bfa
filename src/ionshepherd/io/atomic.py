"""Atomic output: a file is either its complete new content or untouched; destinations checked first.

Everything ionshepherd writes goes through these helpers: the content is written to a temporary
file in the destination's folder and moved into place with :func:`os.replace`, so a crash or a
full disk never leaves a half-written file, and the previous version stays intact until then.

The commands check every destination before the work starts (:func:`check_output_file`,
:func:`check_output_dir`: the names fit, no file stands where a folder must be, and the folder
takes a new file), and write a folder of outputs inside :func:`output_dir`, which on a failure
removes what this run created there and nothing else.  An :class:`OSError` raised here always names
the destination (``OSError.filename``), so that the command line can print it on one line.
"""

from __future__ import annotations

import contextlib
import errno
import os
import shutil
import stat
import tempfile
from pathlib import Path
from typing import Iterator

from ..errors import InputError

__all__ = ["atomic_path", "write_text_atomic", "write_bytes_atomic", "OUTPUT_MARKER", "prepare_output_dir",
           "check_output_file", "check_output_dir", "output_dir", "regular_file", "file_kind"]

#: Name of the marker file that identifies a folder written by ionshepherd.
OUTPUT_MARKER = ".ionshepherd-output"

#: Name limits used when the file system does not tell (POSIX ``NAME_MAX``, Linux ``PATH_MAX``), bytes.
_NAME_MAX_BYTES = 255
_PATH_MAX_BYTES = 4096


def file_kind(mode: int) -> str:
    """What a file is, in words (``"a file"``, ``"a folder"``, ``"a FIFO (named pipe)"``, ``"a device"``, ...),
    from its ``st_mode``."""
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    if stat.S_ISREG(mode):
        return "a file"
    return "not a regular file"  # pragma: no cover - a door, a whiteout: not on Linux


def regular_file(path: str | os.PathLike, field: str, fix: str) -> Path:
    """Check that ``path`` is an existing regular file, without opening it, and return it.

    A FIFO opened for reading blocks until a writer comes; a device may never end: both are refused
    from :func:`os.stat` alone.

    Raises
    ------
    InputError
        ``field`` names the input; the problem names the path (missing, a folder, a FIFO, ...).
    OSError
        Other failures of :func:`os.stat` (permission, a name too long), naming the path.
    """
    p = Path(path)
    try:
        st = os.stat(p)
    except (FileNotFoundError, NotADirectoryError):
        raise InputError(field, f"{str(p)!r} not found", fix) from None
    if not stat.S_ISREG(st.st_mode):
        raise InputError(field, f"{str(p)!r} is {file_kind(st.st_mode)}, not a regular file", fix)
    return p


def _limit(folder: Path, name: str, default: int) -> int:
    try:
        return int(os.pathconf(folder, name))
    except (OSError, ValueError, AttributeError):  # pragma: no cover - depends on the platform
        return default


def _existing_folder(path: Path, dest: Path) -> Path:
    """The deepest existing folder on the way to ``path`` (``path`` itself if it is a folder).

    Raises :class:`NotADirectoryError` naming the file that stands where a folder must be (on the way
    to ``dest``).
    """
    for q in (path, *path.parents):
        try:
            st = os.stat(q)
        except (FileNotFoundError, NotADirectoryError):
            continue
        if stat.S_ISDIR(st.st_mode):
            return q
        raise NotADirectoryError(errno.ENOTDIR, f"is {file_kind(st.st_mode)}, not a folder, so {str(dest)!r} "
                                 "cannot be made in it", str(q))
    return Path(".")  # pragma: no cover - the current folder exists


def _check_names(path: Path) -> None:
    """Refuse a name too long for the file system (``ENAMETOOLONG``) before anything is created."""
    folder = Path(".")
    for q in path.parents:  # the limits of the deepest folder that exists (a long name cannot be stat'ed)
        try:
            if os.path.isdir(q):
                folder = q
                break
        except (OSError, ValueError):  # pragma: no cover - isdir swallows most errors itself
            continue
    name_max = _limit(folder, "PC_NAME_MAX", _NAME_MAX_BYTES)
    for part in path.parts:
        n = len(os.fsencode(part))
        if n > name_max:
            raise OSError(errno.ENAMETOOLONG, f"File name too long (one name has {n} bytes; the limit is {name_max})",
                          str(path))
    n = len(os.fsencode(os.path.abspath(path)))
    path_max = _limit(folder, "PC_PATH_MAX", _PATH_MAX_BYTES)
    if n >= path_max:
        raise OSError(errno.ENAMETOOLONG, f"File name too long (the path has {n} bytes; the limit is {path_max})",
                      str(path))


def _probe(folder: Path, dest: Path) -> None:
    """Create and remove a temporary file in ``folder``: the folder takes new files (permissions, a
    read-only file system, no inodes left), checked the way the write itself will do it."""
    try:
        fd, tmp = tempfile.mkstemp(prefix=".ionshepherd-probe-", dir=folder)
    except OSError as exc:
        where = "this folder" if folder == dest else f"{str(folder)!r}, where {str(dest)!r} goes"
        raise OSError(exc.errno, f"{exc.strerror}: cannot create a file in {where}", str(dest)) from None
    os.close(fd)
    os.unlink(tmp)


def check_output_file(path: str | os.PathLike, *, overwrite: bool = True) -> Path:
    """Check, before any work, that ``path`` can be written as a file; create nothing.

    The name fits the file system, no file stands where a folder of the path must be, ``path`` is
    not a folder (or a FIFO, a device), it exists only if ``overwrite``, and its folder (or the
    deepest existing one on the way) takes a new file.

    Raises
    ------
    FileExistsError
        ``path`` exists and ``overwrite`` is False.
    InputError
        ``path`` is a folder, a FIFO, a device.
    OSError
        Any other failure (a name too long, a file on the way, a folder not writable), naming ``path``.
    """
    p = Path(path)
    _check_names(p)
    folder = _existing_folder(p.parent, p)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        st = None
    if st is not None:
        if not stat.S_ISREG(st.st_mode):
            raise InputError(str(p), f"is {file_kind(st.st_mode)}, not a file", "the name of a file to write")
        if not overwrite:
            raise FileExistsError(f"{p}: exists; refusing to overwrite it (pass --overwrite to replace it)")
    _probe(folder, p)
    return p


def check_output_dir(path: str | os.PathLike, *, ours_only: bool = True) -> Path:
    """Check, before any work, that ``path`` can be used as an output folder; create nothing.

    The names fit, no file stands where a folder of the path must be, and the folder (or the deepest
    existing one on the way) takes a new file.  With ``ours_only`` (the default) also the rules of
    :func:`prepare_output_dir`: a file there, or a folder with files not written by ionshepherd, is
    refused (without, only a file there: a sweep store applies its own rules).
    """
    p = Path(path)
    _check_names(p)
    folder = _existing_folder(p.parent, p)
    if p.exists():
        if ours_only:
            _reusable(p)
        elif not p.is_dir():
            raise FileExistsError(f"{p}: exists and is not a folder; choose another output folder")
        folder = p
    _probe(folder, p)
    return p


def _reusable(out: Path) -> None:
    if not out.is_dir():
        raise FileExistsError(f"{out}: exists and is not a folder; choose another output folder")
    if any(out.iterdir()) and not (out / OUTPUT_MARKER).exists():
        raise FileExistsError(
            f"{out}: folder is not empty and was not written by ionshepherd; "
            "choose an empty or new output folder"
        )


def _missing_folders(folder: Path) -> list[Path]:
    """The folders on the way to ``folder`` (itself included) that do not exist, outermost first."""
    missing = []
    for q in (folder, *folder.parents):
        if q.exists() or q.is_symlink():
            break
        missing.append(q)
    return missing[::-1]


def _make_folders(folder: Path) -> list[Path]:
    """Create ``folder`` and its missing parents; return the ones created, outermost first."""
    created = []
    try:
        for q in _missing_folders(folder):
            q.mkdir()
            created.append(q)
    except BaseException:
        _remove_folders(created)
        raise
    return created


def _remove_folders(created: list[Path]) -> None:
    """Remove the folders this run created (innermost first), if they are still empty."""
    for q in reversed(created):
        with contextlib.suppress(OSError):
            q.rmdir()


def _named(exc: OSError, dest: Path, tmp: Path | None) -> OSError:
    """``exc`` with ``dest`` as its file name when it had none or named the temporary file."""
    names = (None, str(tmp) if tmp is not None else None)
    if exc.filename in names or exc.filename2 is not None:
        return OSError(exc.errno, exc.strerror or str(exc), str(dest))
    return exc


def _reraise_named(exc: OSError, dest: Path, tmp: Path | None):
    new = _named(exc, dest, tmp)
    if new is exc:
        raise exc
    raise new from exc


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, *, overwrite: bool = True) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; on success move it onto ``path``.

    On a failure the temporary file and the folders this call created are removed, and an
    :class:`OSError` (a full disk, a permission) is re-raised naming ``path``.

    Parameters
    ----------
    path : path-like
        Final destination.
    overwrite : bool
        If False and ``path`` exists, raise :class:`FileExistsError` before writing anything.
    """
    dest = Path(path)
    if not overwrite and dest.exists():
        raise FileExistsError(f"{dest}: exists; refusing to overwrite it (pass --overwrite to replace it)")
    try:
        created = _make_folders(dest.parent)
    except OSError as exc:
        _reraise_named(exc, dest, None)
    tmp_path = None
    done = False
    try:
        try:
            fd, tmp = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=".tmp", dir=dest.parent)
        except OSError as exc:
            _reraise_named(exc, dest, None)
        os.close(fd)
        tmp_path = Path(tmp)
        try:
            yield tmp_path
            # mkstemp makes the file private (0600); give it the mode an ordinary new file would get,
            # or keep the mode of the file it replaces
            try:
                mode = dest.stat().st_mode & 0o777
            except FileNotFoundError:
                mode = 0o666 & ~_umask()
            os.chmod(tmp_path, mode)
            os.replace(tmp_path, dest)
            done = True
        except OSError as exc:
            _reraise_named(exc, dest, tmp_path)
    finally:
        if tmp_path is not None and tmp_path.exists():
            tmp_path.unlink()
        if not done:
            _remove_folders(created)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_bytes_atomic(path: str | os.PathLike, data: bytes, *, overwrite: bool = True) -> Path:
    """Write ``data`` to ``path`` atomically and return the path."""
    with atomic_path(path, overwrite=overwrite) as tmp:
        tmp.write_bytes(data)
    return Path(path)


def write_text_atomic(path: str | os.PathLike, text: str, *, overwrite: bool = True) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically and return the path."""
    return write_bytes_atomic(path, text.encode("utf-8"), overwrite=overwrite)


def prepare_output_dir(path: str | os.PathLike) -> Path:
    """Create an output folder, or reuse one that ionshepherd made before.

    A folder that exists, is not empty and has no :data:`OUTPUT_MARKER` was not made by
    ionshepherd: it is refused, so that nothing a user wrote there is overwritten.
    """
    out = Path(path)
    if out.exists():
        _reusable(out)
    try:
        _make_folders(out)
    except OSError as exc:
        _reraise_named(exc, out, None)
    write_text_atomic(out / OUTPUT_MARKER, "This folder is written by ionshepherd; its files may be replaced.\n")
    return out


def _entries(folder: Path) -> set[str]:
    """Every file and folder under ``folder``, as paths relative to it."""
    found: set[str] = set()
    for root, dirs, files in os.walk(folder):
        rel = os.path.relpath(root, folder)
        for name in dirs + files:
            found.add(os.path.normpath(os.path.join(rel, name)))
    return found


@contextlib.contextmanager
def output_dir(path: str | os.PathLike) -> Iterator[Path]:
    """The output folder ``path`` (:func:`prepare_output_dir`) for the body to write into.

    If the body fails (an error, a full disk, Ctrl-C), what this run created is removed: the files
    and folders that were not in ``path`` before, ``path`` itself and its parents if this run made
    them.  Files that were there before are kept (a figure of an earlier run that this run replaced
    keeps its new content: the folder carries :data:`OUTPUT_MARKER`, its files may be replaced).
    """
    out = Path(path)
    check_output_dir(out)
    created = _missing_folders(out)
    before = _entries(out) if not created else set()
    try:
        yield prepare_output_dir(out)
    except BaseException:
        if out.is_dir():
            for rel in sorted(_entries(out) - before, key=len):
                p = out / rel
                with contextlib.suppress(OSError):
                    if p.is_dir() and not p.is_symlink():
                        shutil.rmtree(p)
                    else:
                        p.unlink()
        _remove_folders(created)
        raise
