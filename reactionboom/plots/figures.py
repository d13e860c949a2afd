"""Figures: the plot contract shared by every plot function, and writing figures to files.

Every plot function of :mod:`reactionboom.plots` follows python-control's contract: it takes the data,
draws on ``ax=`` (an Axes, or for a multi-panel plot an array or list of Axes; ``None`` makes a new
pyplot figure) and returns a :class:`control.ControlPlot` with ``lines`` (an object array shaped like
``axes``, each entry the list of data lines drawn on that Axes; reference and grid lines are not
listed), ``axes`` (2-D array of Axes), ``figure`` and ``legend`` (array shaped like ``axes``, each entry
a Legend or None).

This module imports matplotlib and python-control only inside the functions that need them, so
:func:`check_figure_path` is cheap to call before computing.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..errors import ParameterError

__all__ = ["FIGURE_SUFFIXES", "check_figure_path", "control_plot", "figure_axes", "save_figure"]

#: File suffixes a figure can be written to.
FIGURE_SUFFIXES = (".png", ".svg", ".pdf")


def check_figure_path(path) -> Path:
    """``path`` as a Path after checking its suffix names a figure format (PNG, SVG, PDF)."""
    path = Path(path)
    if path.suffix.lower() not in FIGURE_SUFFIXES:
        raise ParameterError(f"figure file must end in .png, .svg or .pdf, got {str(path)!r}")
    return path


def save_figure(fig, path) -> Path:
    """Write ``fig`` (a :class:`matplotlib.figure.Figure` or the :class:`control.ControlPlot` a plot
    function returns) to ``path`` as PNG, SVG or PDF, chosen by the suffix.  Returns the path."""
    path = check_figure_path(path)
    from matplotlib.figure import Figure

    if not isinstance(fig, Figure):
        from control import ControlPlot

        if not isinstance(fig, ControlPlot):
            raise ParameterError(f"fig must be a matplotlib Figure or a ControlPlot, got {type(fig).__name__}")
        fig = fig.figure
    fig.savefig(path, format=path.suffix[1:].lower(), dpi=150, bbox_inches="tight")
    return path


def figure_axes(ax, shape: tuple[int, int], *, figsize, sharex: bool = False, sharey: bool = False,
                layout: str | None = None):
    """``(figure, axes)``: the Axes to draw on, as a 2-D object array of ``shape``.

    Parameters
    ----------
    ax : matplotlib Axes, array_like of Axes, or None
        Where to draw: ``prod(shape)`` Axes (any nesting, taken in row-major order).  ``None`` makes a
        new pyplot figure of ``figsize`` (inches) with a ``shape`` grid of subplots.
    shape : (int, int)
        Rows and columns of panels.
    figsize : (float, float)
        Size of a new figure (in).
    sharex, sharey : bool
        Share the axes of a new figure's subplots (given Axes are used as they are).
    layout : str, optional
        Layout engine of a new figure (``"constrained"``).
    """
    if ax is None:
        import matplotlib.pyplot as plt

        fig = plt.figure(figsize=figsize, layout=layout)
        axes = fig.subplots(*shape, sharex=sharex, sharey=sharey, squeeze=False)
        return fig, axes
    from matplotlib.axes import Axes

    flat = list(np.ravel(ax)) if isinstance(ax, list | tuple | np.ndarray) else [ax]
    if len(flat) != math.prod(shape) or not all(isinstance(a, Axes) for a in flat):
        raise ParameterError(f"ax must be {math.prod(shape)} matplotlib Axes for this plot, got {ax!r}")
    axes = np.empty(len(flat), dtype=object)
    axes[:] = flat
    return flat[0].figure, axes.reshape(shape)


def control_plot(axes: np.ndarray, lines: dict, figure=None):
    """The :class:`control.ControlPlot` of a drawing: ``lines`` maps each Axes to its data lines."""
    from control import ControlPlot

    line_array = np.empty(axes.shape, dtype=object)
    legends = np.empty(axes.shape, dtype=object)
    for index in np.ndindex(axes.shape):
        line_array[index] = list(lines.get(axes[index], []))
        legends[index] = axes[index].get_legend()
    return ControlPlot(line_array, axes, figure if figure is not None else axes.flat[0].figure, legends)
