"""Figures: matplotlib is imported lazily (it is the ``plot`` extra) and figures are saved atomically.

One module per domain: :mod:`.beam` (seed 001's figures 3 and 4, the ``force --plot`` figure),
:mod:`.surface` (the ``surface`` method's lit facets), :mod:`.camera` (a photo and its contour),
:mod:`.budget` (seed 000's figures 2, 3, 4, 7, 8), :mod:`.simulate` (time series), :mod:`.campaign`;
:mod:`.labels` names the axes.

Every figure gets the same style (:data:`STYLE`, applied by :func:`pyplot`): no offset notation on
the axes (a constant 0.47347 is not drawn as ``1e-13 + 4.7347e-1``), constrained layout (labels,
titles and colour bars do not overlap).  :func:`equal_aspect_3d` gives 3-D panels equal scales on
their three axes, :func:`roundoff_ylim` keeps a series that is constant to round-off from being
drawn as steps.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ...errors import InputError, IonShepherdError
from ..atomic import atomic_path

__all__ = ["pyplot", "save_figure", "STYLE", "equal_aspect_3d", "roundoff_ylim"]

#: The rcParams of every figure.
STYLE = {
    "axes.formatter.useoffset": False,  # no "1e-13 + 4.7347e-1": the values themselves on the ticks
    "figure.constrained_layout.use": True,  # titles, labels and colour bars laid out without overlap
}


def pyplot() -> Any:
    """Return ``matplotlib.pyplot`` with the non-interactive Agg backend and :data:`STYLE`, or a clear error."""
    try:
        import matplotlib
    except ImportError:  # pragma: no cover - depends on the install
        raise IonShepherdError(
            "plotting needs matplotlib: pip install 'ionshepherd[plot]'"
        ) from None
    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    matplotlib.rcParams.update(STYLE)
    return plt


_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def save_figure(fig: Any, path: str | Path, *, dpi: int = 120, overwrite: bool = True) -> Path:
    """Save a matplotlib figure to PNG atomically and close it.

    The name must end in ``.png``, and an existing file is replaced only if it is a PNG itself (a
    scenario file or any other file given by mistake is never overwritten, ``overwrite`` or not).
    """
    p = Path(path)
    if p.suffix.lower() != ".png":
        pyplot().close(fig)
        raise InputError("plot", f"{str(p)!r} does not end in .png", "a file name ending in .png")
    if overwrite and p.is_file():
        try:
            with open(p, "rb") as fh:
                head = fh.read(8)
        except OSError:
            head = b""
        if head != _PNG_SIGNATURE:
            pyplot().close(fig)
            raise InputError("plot", f"{str(p)!r} exists and is not a PNG image", "another file name; it is not replaced")
    with atomic_path(path, overwrite=overwrite) as tmp:
        fig.savefig(tmp, dpi=dpi, format="png", bbox_inches="tight")
    pyplot().close(fig)
    return Path(path)


def equal_aspect_3d(ax, points: Any) -> None:
    """Equal scales on the three axes of a 3-D panel, a cube around ``points`` (N, 3), m.

    Without it matplotlib stretches each axis to the box, and a 4 m long target looks like a line.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    c = (lo + hi) / 2
    half = float(np.max(hi - lo)) / 2 or 1.0
    ax.set_xlim(c[0] - half, c[0] + half)
    ax.set_ylim(c[1] - half, c[1] + half)
    ax.set_zlim(c[2] - half, c[2] + half)
    ax.set_box_aspect((1, 1, 1))


def roundoff_ylim(ax, values: Any) -> None:
    """When ``values`` are constant to round-off (:func:`~ionshepherd.io.format.is_constant_to_roundoff`),
    centre the y axis on their value (+-5 %, or +-1 at 0) so the last-bit steps are not drawn as structure."""
    from ..format import is_constant_to_roundoff

    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size and is_constant_to_roundoff(v):
        m = float(np.mean(v))
        half = 0.05 * abs(m) or 1.0
        ax.set_ylim(m - half, m + half)
