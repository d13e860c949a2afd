"""Root-locus plot: labelled loci on the s-plane with damping-ratio and natural-frequency grid lines.

Data: :func:`reactionboom.locus.root_locus` (the loci) and :func:`reactionboom.locus.s_plane_grid`
(the grid lines).  Returns a :class:`control.ControlPlot` (:mod:`reactionboom.plots.figures`).
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from ..locus import DEFAULT_DAMPING_LINES, RootLocus, s_plane_grid
from .figures import control_plot, figure_axes, save_figure

__all__ = ["locus_window", "root_locus_plot", "save_figure"]


def locus_window(locus: RootLocus, *, max_frequency: float | None = None) -> tuple[tuple, tuple]:
    """``(xlim, ylim)`` (1/s) framing the loci whose poles stay within ``max_frequency`` (rad/s).

    By default the plant's loci (every label but ``"delay"`` and ``"filter"``): the far-away poles of
    a Pade delay would otherwise squash the lightly damped boom modes against the imaginary axis.
    """
    plant = [j for j, label in enumerate(locus.labels) if label not in ("delay", "filter")]
    s = locus.loci[:, plant].ravel() if plant and max_frequency is None else locus.loci.ravel()
    if max_frequency is not None:
        if not max_frequency > 0:
            raise ParameterError(f"max_frequency must be positive, got {max_frequency!r}")
        s = s[np.abs(s) <= max_frequency]
        s = np.concatenate([s, [max_frequency * 1j, -max_frequency * 1j]])
    s = s[np.isfinite(s)]
    x0, x1 = float(min(s.real.min(), 0.0)), float(max(s.real.max(), 0.0))
    y = float(np.abs(s.imag).max()) if len(s) else 1.0
    width = max(x1 - x0, 1e-3 * y, 1e-300)
    height = max(y, 0.5 * width)
    return (x0 - 0.05 * width, x1 + 0.05 * width), (-1.05 * height, 1.05 * height)


def root_locus_plot(locus: RootLocus, *, ax=None, max_frequency: float | None = None,
                    damping=DEFAULT_DAMPING_LINES, frequencies=None, legend: bool = True, title: str | None = None):
    """Draw the loci of ``locus``, one colour per label, open-loop poles ``x``, final poles ``.``,
    loop zeros ``o``, with constant-damping rays and natural-frequency arcs.

    Parameters
    ----------
    locus : RootLocus
    ax : matplotlib Axes, optional
    max_frequency : float, optional
        Frame the poles within this natural frequency (rad/s); default everything.
    damping, frequencies
        Grid lines (see :func:`reactionboom.locus.s_plane_grid`).
    legend : bool
    title : str, optional

    Returns
    -------
    control.ControlPlot
        ``axes`` of shape (1, 1); ``lines[0, 0]`` per locus (column of ``locus.loci``) its branch, its
        open-loop pole and its final pole, then the loop zeros (if any).  The s-plane grid is not listed.
    """
    if not isinstance(locus, RootLocus):
        raise ParameterError(f"locus must be a RootLocus, got {type(locus).__name__}")
    fig, axes = figure_axes(ax, (1, 1), figsize=(7.0, 6.0))
    ax = axes[0, 0]
    drawn = []
    xlim, ylim = locus_window(locus, max_frequency=max_frequency)
    for line in s_plane_grid(xlim, ylim, damping=damping, frequencies=frequencies):
        ax.plot(line["real"], line["imag"], color="0.8", lw=0.6, zorder=0)
        if line["kind"] == "damping" and line["imag"][-1] > 0:
            r = 0.9 * min(abs(ylim[1]) / max(line["imag"][-1], 1e-300), 1.0)
            ax.annotate(f"ζ={line['value']:g}", (line["real"][-1] * r, line["imag"][-1] * r), color="0.55",
                        fontsize=7)
    colours = {}
    for j, label in enumerate(locus.labels):
        shown = None if label in colours else label
        colour = colours.setdefault(label, f"C{len(colours) % 10}")
        z = locus.loci[:, j]
        drawn += ax.plot(z.real, z.imag, "-", color=colour, lw=1.2, label=shown)
        drawn += ax.plot(z.real[0], z.imag[0], "x", color=colour, ms=6)
        drawn += ax.plot(z.real[-1], z.imag[-1], ".", color=colour, ms=5)
    if len(locus.zeros):
        drawn += ax.plot(locus.zeros.real, locus.zeros.imag, "o", mfc="none", mec="k", ms=6, label="zeros")
    ax.axvline(0.0, color="0.4", lw=0.8)
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_xlabel("real part (1/s)")
    ax.set_ylabel("imaginary part (rad/s)")
    v = locus.values
    ax.set_title(title or f"root locus in {locus.parameter} ({locus.unit}) from {v[0]:.4g} to {v[-1]:.4g}")
    if legend:
        ax.legend(fontsize=7, ncol=2 if len(colours) > 8 else 1, loc="upper left")
    return control_plot(axes, {ax: drawn}, fig)
