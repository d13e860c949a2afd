"""Deprecated shim: the figure helpers now live in :mod:`reactionboom.plots.figures` (public at
:mod:`reactionboom.plots`).  Kept until the command line imports them from there."""

from __future__ import annotations

from .figures import FIGURE_SUFFIXES, check_figure_path, save_figure

__all__ = ["FIGURE_SUFFIXES", "check_figure_path", "save_figure"]
