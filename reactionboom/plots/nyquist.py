"""Nyquist plot of a loop broken at the plant input (data: :func:`reactionboom.nyquist.nyquist`).

The view
--------
The lightly damped boom modes, the free wheel's pole at the origin and the rigid-body gain at low
frequency send ``L`` to magnitudes of 1e6 and more, while what matters is the neighbourhood of ``-1``.
The plot therefore compresses the radius beyond ``R = linear_radius`` (default 2): a point ``L`` with
``|L| > R`` is drawn in its own direction at radius ``R (2 - R / |L|)``, which is continuous and
monotone, has slope 1 at ``|L| = R`` and maps infinity onto the circle of radius ``2 R``.  Inside
``|L| <= R`` (the unit circle, ``-1`` and the minimum-distance circle) nothing is distorted, and since
the map is a one-to-one map of the plane onto that disk that leaves ``|L| <= R`` alone, the picture
encircles ``-1`` exactly as ``L`` does.  ``linear_radius=None`` draws ``L`` itself.  The solid line is
``L(j w)`` for ``w > 0``, the dashed one its mirror image (``w < 0``); the contour's indentation around
poles on the imaginary axis and its arc at infinity are not drawn (they lie at or beyond radius
``2 R``).
"""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np
from control import ControlPlot

from ..errors import ParameterError
from ..nyquist import NyquistData

__all__ = ["DEFAULT_LINEAR_RADIUS", "close", "compressed", "nyquist_plot"]

#: Radius up to which the plot draws ``L`` undistorted.
DEFAULT_LINEAR_RADIUS = 2.0


def compressed(values, linear_radius: float | None = DEFAULT_LINEAR_RADIUS) -> np.ndarray:
    """The plotted image of ``values`` (module docstring, "The view"); non-finite values become NaN.

    Parameters
    ----------
    values : array_like of complex
        ``L(j w)``.
    linear_radius : float or None
        ``R`` (> 1, so that ``-1`` stays in the undistorted disk); ``None``: no compression.
    """
    z = np.asarray(values, dtype=complex)
    out = np.where(np.isfinite(z), z, complex(np.nan, np.nan))
    if linear_radius is None:
        return out
    R = float(linear_radius)
    if not (math.isfinite(R) and R > 1.0):
        raise ParameterError(f"linear_radius must be a finite number above 1 (or None), got {linear_radius!r}")
    rho = np.abs(out)
    with np.errstate(invalid="ignore", divide="ignore"):
        far = rho > R
        scale = np.where(far, R * (2.0 - R / rho) / rho, 1.0)
    return out * scale


def _circle(ax, center: complex, radius: float, **kwargs):
    t = np.linspace(0.0, 2.0 * np.pi, 361)
    return ax.plot(center.real + radius * np.cos(t), center.imag + radius * np.sin(t), **kwargs)[0]


def nyquist_plot(data: NyquistData, *, ax=None, linear_radius: float | None = DEFAULT_LINEAR_RADIUS,
                 mirror: bool = True, unit_circle: bool = True, title: str | None = None) -> ControlPlot:
    """Nyquist curve of ``L`` with ``-1``, the minimum-distance circle about it and the closest point,
    the unit circle, the encirclement count and ``P``, ``Z`` in the legend.

    Parameters
    ----------
    data : NyquistData
    ax : matplotlib Axes, optional
        Where to draw; default a new figure.
    linear_radius : float or None
        Radius beyond which the drawn radius is compressed (module docstring); ``None``: none.
    mirror : bool
        Also draw the mirror image (negative frequencies), dashed.
    unit_circle : bool
        Draw ``|L| = 1`` (its crossings are the gain crossings).
    title : str, optional
        Default: the loop and the model.

    Returns
    -------
    control.ControlPlot
        ``lines[0, 0]`` is ``[primary]`` or ``[primary, mirror]`` (the data lines, in the compressed
        coordinates of :func:`compressed`); ``axes``, ``figure``, ``legend`` as python-control's.
    """
    if not isinstance(data, NyquistData):
        raise ParameterError(f"data must be a NyquistData, got {type(data).__name__}")
    z = compressed(data.response, linear_radius)
    if ax is None:
        fig, ax = plt.subplots(figsize=(9.0, 6.0), layout="constrained")
    else:
        fig = ax.figure
    n, p, zz = data.encirclements, data.open_loop_unstable, data.closed_loop_unstable
    lines = [ax.plot(z.real, z.imag, color="tab:blue", lw=1.2,
                     label=f"L(jw), w > 0: N = {n} clockwise, P = {p}, Z = {zz}")[0]]
    if mirror:
        lines.append(ax.plot(z.real, -z.imag, color="tab:blue", lw=0.9, ls="--", label="L(jw), w < 0")[0])
    ax.plot([-1.0], [0.0], "+", color="tab:red", ms=12, mew=2, label="critical point -1")
    _circle(ax, complex(-1.0, 0.0), data.min_distance, color="tab:red", lw=0.9, ls=":",
            label=f"min |1 + L| = {data.min_distance:.3g} at {data.min_distance_frequency_hz:.3g} Hz")
    closest = compressed([data.closest_point], linear_radius)[0]
    ax.plot([closest.real], [closest.imag], "o", color="tab:red", mfc="none", ms=7)
    if unit_circle:
        _circle(ax, complex(0.0), 1.0, color="0.5", lw=0.7, ls="--", label="|L| = 1")
    if linear_radius is not None:
        R = float(linear_radius)
        _circle(ax, complex(0.0), R, color="0.75", lw=0.6, ls=":",
                label=f"|L| = {R:g}: beyond, radius drawn as R (2 - R/|L|)")
        _circle(ax, complex(0.0), 2.0 * R, color="0.6", lw=0.8, label="|L| = infinity")
        ax.set_xlim(-2.1 * R, 2.1 * R)
        ax.set_ylim(-2.1 * R, 2.1 * R)
    ax.axhline(0.0, color="0.85", lw=0.6, zorder=0)
    ax.axvline(0.0, color="0.85", lw=0.6, zorder=0)
    ax.set_aspect("equal")
    ax.set_xlabel("Re L")
    ax.set_ylabel("Im L")
    state = "stable" if data.stable else "UNSTABLE"
    ax.set_title(title or f"Nyquist: {data.loop} loop broken at the plant input\n({data.description}; "
                 f"closed loop {state})", fontsize=10)
    legend = ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8)
    line_array = np.empty((1, 1), dtype=object)
    line_array[0, 0] = lines
    axes = np.empty((1, 1), dtype=object)
    axes[0, 0] = ax
    legends = np.empty((1, 1), dtype=object)
    legends[0, 0] = legend
    return ControlPlot(line_array, axes, fig, legends)


def close(plot: ControlPlot) -> None:
    """Close the pyplot figure of ``plot`` (release it once written)."""
    plt.close(plot.figure)
