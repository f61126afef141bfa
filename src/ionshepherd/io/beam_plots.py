"""Transitional re-export: the beam figures moved to :mod:`ionshepherd.io.plots.beam`."""

from .plots.beam import *  # noqa: F401,F403  # transitional re-export
