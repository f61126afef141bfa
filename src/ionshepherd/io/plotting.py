"""Transitional re-export: the plot helpers moved to :mod:`ionshepherd.io.plots`."""

from .plots import pyplot, save_figure  # noqa: F401  # transitional re-export

__all__ = ["pyplot", "save_figure"]
