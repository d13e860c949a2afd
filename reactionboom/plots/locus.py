"""Root-locus plot: labelled loci on the s-plane with damping-ratio and natural-frequency grid lines,
gain marks along the branches and the crossings of the imaginary axis.

Data: :func:`reactionboom.locus.root_locus` (the loci and their crossings) and
:func:`reactionboom.locus.s_plane_grid` (the grid lines); :func:`locus_window` and :func:`gain_marks`
(what is framed and where the gains are marked; no drawing).  Returns a :class:`control.ControlPlot`
(:mod:`reactionboom.plots.figures`).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError
from ..locus import DEFAULT_DAMPING_LINES, RootLocus, s_plane_grid
from .figures import control_plot, figure_axes, save_figure

__all__ = ["FRAME_FRACTION", "framed_loci", "gain_marks", "locus_window", "root_locus_plot", "save_figure"]

#: A locus is framed by default when it moves by at least this fraction of the largest move of a locus.
FRAME_FRACTION = 0.05
_FAR = ("delay",)


def framed_loci(locus: RootLocus, *, fraction: float = FRAME_FRACTION) -> list[int]:
    """Columns of ``locus.loci`` framed by default: the loci that move, i.e. whose largest distance from
    their start is at least ``fraction`` of the largest such distance over the loci (the Pade delay's
    far-away poles are never framed; their move is not counted either).

    On the default gimbal loop in ``D_B`` (16 cantilever-tip modes) these are the librations, the filter and the first
    flexible mode, the one that crosses into the right half-plane; the fifteen other flexible modes
    move by less than 2.5 % of the filter's pole.  On the wheel loop in ``K_W``: the wheel, the
    librations and the filter (no flexible mode moves by more than 1e-9 rad/s).
    """
    if not 0.0 <= fraction <= 1.0:
        raise ParameterError(f"fraction must lie in [0, 1], got {fraction!r}")
    near = [j for j, label in enumerate(locus.labels) if label not in _FAR] or list(range(len(locus.labels)))
    z = locus.loci[:, near]
    move = np.nanmax(np.abs(z - z[0]), axis=0)
    top = float(np.nanmax(move)) if len(move) else 0.0
    if not top > 0:
        return near
    return [j for j, m in zip(near, move, strict=True) if m >= fraction * top]


def locus_window(locus: RootLocus, *, max_frequency: float | None = None,
                 fraction: float = FRAME_FRACTION) -> tuple[tuple, tuple]:
    """``(xlim, ylim)`` (1/s) framing the loci.

    With ``max_frequency`` (rad/s): every pole within that natural frequency and the imaginary axis up
    to it.  By default the loci that move (:func:`framed_loci` with ``fraction``) and the points where a
    locus crosses the imaginary axis (:attr:`RootLocus.crossings`): the region where the loop's branches
    move, not the lightly damped high modes that stay where they are.
    """
    if max_frequency is not None:
        if not max_frequency > 0:
            raise ParameterError(f"max_frequency must be positive, got {max_frequency!r}")
        s = locus.loci.ravel()
        s = s[np.abs(s) <= max_frequency]
        s = np.concatenate([s, [max_frequency * 1j, -max_frequency * 1j]])
    else:
        s = locus.loci[:, framed_loci(locus, fraction=fraction)].ravel()
        s = np.concatenate([s, [1j * c.frequency for c in locus.crossings]])
    s = s[np.isfinite(s)]
    x0, x1 = float(min(s.real.min(), 0.0)), float(max(s.real.max(), 0.0))
    y = float(np.abs(s.imag).max()) if len(s) else 1.0
    width = max(x1 - x0, 1e-3 * y, 1e-300)
    height = max(y, 0.5 * width)
    return (x0 - 0.05 * width, x1 + 0.05 * width), (-1.05 * height, 1.05 * height)


def _nice_values(lo: float, hi: float, count: int) -> np.ndarray:
    """About ``count`` round values (1, 2, 5 times a power of ten) inside ``[lo, hi]``, ``0 < lo < hi``."""
    steps = [m * 10.0**e for e in range(math.floor(math.log10(lo)) - 1, math.ceil(math.log10(hi)) + 1)
             for m in (1, 2, 5)]
    inside = np.array([v for v in steps if lo <= v <= hi])
    while len(inside) > count:
        inside = inside[1::2] if len(inside) > 2 * count else inside[::2]
    return inside


def gain_marks(locus: RootLocus, *, count: int = 6) -> np.ndarray:
    """Parameter values marked along the branches: about ``count`` round values (1-2-5 steps, thinned
    to every other), geometric over the positive part of the range of :attr:`RootLocus.values`, or
    linear when the range does not span a decade."""
    v = np.asarray(locus.values)
    lo, hi = float(np.min(v)), float(np.max(v))
    positive = v[v > 0]
    if len(positive) and hi > 0 and hi / float(positive.min()) > 10:
        return _nice_values(max(float(positive.min()), hi * 1e-3), hi, count)
    return np.linspace(lo, hi, count + 2)[1:-1]


def _on_locus(locus: RootLocus, j: int, marks: np.ndarray) -> np.ndarray:
    """The poles of locus ``j`` at ``marks``, interpolated linearly between the refined values."""
    v, z = np.asarray(locus.values), locus.loci[:, j]
    order = np.argsort(v)
    return np.interp(marks, v[order], z.real[order]) + 1j * np.interp(marks, v[order], z.imag[order])


def root_locus_plot(locus: RootLocus, *, ax=None, max_frequency: float | None = None,
                    damping=DEFAULT_DAMPING_LINES, frequencies=None, legend: bool = True, title: str | None = None,
                    marks: bool = True):
    """Draw the loci of ``locus``, one colour per label, open-loop poles ``x``, final poles ``.``,
    loop zeros ``o``, with constant-damping rays and natural-frequency arcs, gain marks along the framed
    branches and the crossings of the imaginary axis.

    Parameters
    ----------
    locus : RootLocus
    ax : matplotlib Axes, optional
    max_frequency : float, optional
        Frame the poles within this natural frequency (rad/s); default the loci that move and the
        crossings (:func:`locus_window`); the title then says how many loci lie outside the frame.
    damping, frequencies
        Grid lines (see :func:`reactionboom.locus.s_plane_grid`).
    legend : bool
        One entry per label, placed outside the axes on the right (it never covers the loci); the framed
        loci get the first colours of the cycle, distinct.
    title : str, optional
    marks : bool
        Mark the parameter values of :func:`gain_marks` along the branches inside the frame (a small
        black dot, labelled with the value where consecutive labels would not overlap) and each crossing
        of :attr:`RootLocus.crossings` (a red diamond on the imaginary axis, listed with its value and
        frequency in a box in the lower right corner).

    Returns
    -------
    control.ControlPlot
        ``axes`` of shape (1, 1); ``lines[0, 0]`` per locus (column of ``locus.loci``) its branch, its
        open-loop pole and its final pole, then the loop zeros (if any), then (with ``marks``) one line
        of gain marks per framed locus and one line of crossings (if any).  The s-plane grid is not listed.
    """
    if not isinstance(locus, RootLocus):
        raise ParameterError(f"locus must be a RootLocus, got {type(locus).__name__}")
    new = ax is None
    fig, axes = figure_axes(ax, (1, 1), figsize=(9.0, 6.0))
    ax = axes[0, 0]
    drawn = []
    xlim, ylim = locus_window(locus, max_frequency=max_frequency)
    for line in s_plane_grid(xlim, ylim, damping=damping, frequencies=frequencies):
        ax.plot(line["real"], line["imag"], color="0.8", lw=0.6, zorder=0)
        if line["kind"] == "damping" and line["imag"][-1] > 0:
            r = 0.9 * min(abs(ylim[1]) / max(line["imag"][-1], 1e-300), 1.0)
            ax.annotate(f"ζ={line['value']:g}", (line["real"][-1] * r, line["imag"][-1] * r), color="0.55",
                        fontsize=7)
    inside = [j for j in range(locus.loci.shape[1]) if _in_window(locus.loci[:, j], xlim, ylim)]
    colours = {}
    for j in inside + list(range(locus.loci.shape[1])):  # the framed loci get the first, distinct colours
        colours.setdefault(locus.labels[j], f"C{len(colours) % 10}")
    shown = set()
    for j, label in enumerate(locus.labels):
        colour = colours[label]
        shown, first = shown | {label}, label not in shown
        z = locus.loci[:, j]
        drawn += ax.plot(z.real, z.imag, "-", color=colour, lw=1.2, label=label if first else None)
        drawn += ax.plot(z.real[0], z.imag[0], "x", color=colour, ms=6)
        drawn += ax.plot(z.real[-1], z.imag[-1], ".", color=colour, ms=5)
    if len(locus.zeros):
        drawn += ax.plot(locus.zeros.real, locus.zeros.imag, "o", mfc="none", mec="k", ms=6, label="zeros")
    if marks:
        drawn += _draw_marks(ax, locus, inside, xlim, ylim)
    ax.axvline(0.0, color="0.4", lw=0.8)
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_xlabel("real part (1/s)")
    ax.set_ylabel("imaginary part (rad/s)")
    v = locus.values
    outside = locus.loci.shape[1] - len(inside)
    default = f"root locus in {locus.parameter} ({locus.unit}) from {v[0]:.4g} to {v[-1]:.4g}"
    if outside:
        default += f"\n{outside} of {locus.loci.shape[1]} loci outside the frame (max_frequency / --max-frequency)"
    ax.set_title(title or default, fontsize=10)
    if legend:
        ax.legend(fontsize=7, ncol=2 if len(colours) > 16 else 1, loc="upper left", bbox_to_anchor=(1.02, 1.0),
                  borderaxespad=0.0)
    if new:
        fig.tight_layout()
    return control_plot(axes, {ax: drawn}, fig)


def _in_window(z: np.ndarray, xlim, ylim) -> bool:
    return bool(np.any((z.real >= xlim[0]) & (z.real <= xlim[1]) & (z.imag >= ylim[0]) & (z.imag <= ylim[1])))


def _draw_marks(ax, locus: RootLocus, inside: list[int], xlim, ylim) -> list:
    """Gain marks on the loci ``inside`` the window and the crossings; returns the lines drawn."""
    drawn = []
    values = gain_marks(locus)
    span = np.array([xlim[1] - xlim[0], ylim[1] - ylim[0]])
    taken = []  # label positions in window units, so that no two gain labels overlap
    for j in inside:
        s = _on_locus(locus, j, values)
        drawn += ax.plot(s.real, s.imag, "o", ms=3, mfc="k", mec="w", mew=0.5, zorder=4)
        for value, p in zip(values, s, strict=True):
            here = np.array([p.real, p.imag]) / span
            if p.imag < 0 or not _in_window(np.array([p]), xlim, ylim):
                continue
            if any(np.hypot(*(here - t)) < 0.05 for t in taken):
                continue
            ax.annotate(f"{value:.3g}", (p.real, p.imag), textcoords="offset points", xytext=(3, 3), fontsize=6,
                        color="0.25")
            taken.append(here)
    if locus.crossings:
        f = np.array([c.frequency for c in locus.crossings])
        drawn += ax.plot(np.zeros(2 * len(f)), np.concatenate([f, -f]), "D", ms=6, mfc="none", mec="r", mew=1.2,
                         zorder=5)
        text = "\n".join(f"{c.label} {'into' if c.into_rhp else 'out of'} the RHP at {locus.parameter} = "
                         f"{c.value:.4g} {locus.unit}, {c.frequency:.3g} rad/s" for c in locus.crossings)
        ax.text(0.99, 0.01, "crossings (◇):\n" + text, transform=ax.transAxes, ha="right", va="bottom", fontsize=7,
                color="r", bbox={"facecolor": "w", "edgecolor": "r", "alpha": 0.85, "lw": 0.6})
    return drawn
