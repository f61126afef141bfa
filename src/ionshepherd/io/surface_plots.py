"""Transitional re-export: the surface figures moved to :mod:`ionshepherd.io.plots.surface`."""

from .plots.surface import *  # noqa: F401,F403  # transitional re-export
