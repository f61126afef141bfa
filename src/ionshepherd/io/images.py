"""Grey images on disk: :func:`write_png` and :func:`read_image` (the camera pipeline's files).

The camera physics (:mod:`ionshepherd.beam.camera`) works on arrays; these read and write the photos.
Writing goes through :func:`ionshepherd.io.atomic.atomic_path` (a file is complete or untouched).
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

import numpy as np

from ..errors import InputError
from .atomic import atomic_path, file_kind

__all__ = ["write_png", "read_image"]


def write_png(path: str | os.PathLike, grey, *, bit_depth: int = 8, overwrite: bool = True) -> Path:
    """Write a grey image (values in [0, 1], shape (M, N), or a RenderedImage) as an 8- or 16-bit PNG, atomically.

    With ``overwrite=False`` an existing file is refused (:class:`FileExistsError`) before anything is
    written.
    """
    from PIL import Image

    g = np.asarray(getattr(grey, "grey", grey), dtype=float)  # an array or a RenderedImage
    if g.ndim != 2 or not np.all(np.isfinite(g)):
        raise InputError("image", f"has shape {g.shape} or non-finite values", "a finite 2-D grey image")
    g = np.clip(g, 0.0, 1.0)
    if bit_depth == 8:
        img = Image.fromarray(np.round(g * 255).astype(np.uint8), mode="L")
    elif bit_depth == 16:
        img = Image.fromarray(np.round(g * 65535).astype(np.uint16))
    else:
        raise InputError("render.bit_depth", f"got {bit_depth!r}", "8 or 16")
    with atomic_path(path, overwrite=overwrite) as tmp:
        img.save(tmp, format="PNG")
    return Path(path)


def read_image(path: str | os.PathLike) -> np.ndarray:
    """Read a PNG/JPEG (any mode Pillow reads) as a grey float image in [0, 1], shape (M, N).

    Colour images are converted to luminance (Pillow's ITU-R 601-2 weights); 16-bit images keep their
    precision.  A missing or unreadable file raises :class:`~ionshepherd.errors.InputError` naming it.
    """
    from PIL import Image, UnidentifiedImageError

    p = Path(path)
    try:  # stat, not open: a FIFO opened for reading blocks until a writer comes
        st = os.stat(p)
    except (FileNotFoundError, NotADirectoryError):
        raise InputError("image", f"{str(p)!r} not found", "the path of a PNG or JPEG photo") from None
    except OSError as exc:
        raise InputError("image", f"cannot read {str(p)!r}: {exc.strerror or exc}",
                         "a photo file you can read (check its permissions and its name)") from None
    if stat.S_ISDIR(st.st_mode):
        raise InputError("image", f"{str(p)!r} is a folder, not an image file",
                         "the path of a PNG or JPEG photo file (e.g. a file inside that folder)")
    if not stat.S_ISREG(st.st_mode):
        raise InputError("image", f"{str(p)!r} is {file_kind(st.st_mode)}, not a regular file",
                         "the path of a PNG or JPEG photo file")
    try:
        with Image.open(p) as img:
            img.load()
            mode = img.mode
            if mode.startswith("I;16") or mode == "I":
                arr = np.asarray(img, dtype=float) / 65535.0
            elif mode == "F":
                arr = np.asarray(img, dtype=float)
            elif mode == "L":
                arr = np.asarray(img, dtype=float) / 255.0
            else:
                arr = np.asarray(img.convert("L"), dtype=float) / 255.0
    except (UnidentifiedImageError, OSError, SyntaxError, ValueError) as exc:
        raise InputError("image", f"cannot read {str(p)!r} as an image ({type(exc).__name__}: {exc})",
                         "a PNG or JPEG file") from None
    if arr.ndim != 2 or min(arr.shape) < 2:
        raise InputError("image", f"{str(p)!r} has shape {arr.shape}", "a 2-D image of at least 2 x 2 pixels")
    return np.clip(arr, 0.0, 1.0)

