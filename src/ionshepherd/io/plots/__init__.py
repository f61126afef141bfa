"""Figures: matplotlib is imported lazily (it is the ``plot`` extra) and figures are saved atomically.

One module per domain: :mod:`.beam` (seed 001's figures 3 and 4, the ``force --plot`` figure),
:mod:`.surface` (the ``surface`` method's lit facets), :mod:`.camera` (a photo and its contour),
:mod:`.budget` (seed 000's figures 2, 3, 4, 7, 8), :mod:`.simulate` (time series), :mod:`.campaign`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ...errors import IonShepherdError
from ..atomic import atomic_path

__all__ = ["pyplot", "save_figure"]


def pyplot() -> Any:
    """Return ``matplotlib.pyplot`` with the non-interactive Agg backend, or a clear error."""
    try:
        import matplotlib
    except ImportError:  # pragma: no cover - depends on the install
        raise IonShepherdError(
            "plotting needs matplotlib: pip install 'ionshepherd[plot]'"
        ) from None
    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig: Any, path: str | Path, *, dpi: int = 120, overwrite: bool = True) -> Path:
    """Save a matplotlib figure to PNG atomically and close it."""
    with atomic_path(path, overwrite=overwrite) as tmp:
        fig.savefig(tmp, dpi=dpi, format="png", bbox_inches="tight")
    pyplot().close(fig)
    return Path(path)
