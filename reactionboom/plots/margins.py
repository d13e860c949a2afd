"""Bode plot of a loop transfer with its margins marked (data: :func:`reactionboom.margins.margins`)."""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError
from ..margins import Margins
from .figures import control_plot, figure_axes, save_figure

__all__ = ["RELEVANT_GAIN_MARGIN", "crossing_marks", "default_band", "margins_plot", "save_figure"]

#: A crossing or a flexible resonance matters to the default band when its gain margin is within this
#: factor of 1 (40 dB): ``1 / RELEVANT_GAIN_MARGIN < GM < RELEVANT_GAIN_MARGIN``.
RELEVANT_GAIN_MARGIN = 100.0


def default_band(result: Margins) -> tuple[float, float]:
    """The frequency band (Hz) :func:`margins_plot` shows by default: from a decade below the lowest
    crossing that matters to a decade above the highest crossing or flexible resonance that matters.

    That matters: every gain crossing, the phase crossings and the flexible resonances (their
    :class:`~reactionboom.margins.ModeMargin`) whose gain margin lies within a factor
    :data:`RELEVANT_GAIN_MARGIN` (40 dB) of 1.  Clipped to the computed grid; the whole grid when nothing
    matters.  On the default gimbal loop (16 cantilever-tip modes): 5.7e-6 to 0.54 Hz (the decrease margin at 5.7e-5 Hz,
    flexible 2 at 0.054 Hz with GM 54); on the wheel loop: 2.2e-6 to 6.4e-4 Hz (no flexible mode
    crosses -180 deg there).
    """
    if not isinstance(result, Margins):
        raise ParameterError(f"result must be a Margins, got {type(result).__name__}")
    f = result.bode.frequency_hz

    def relevant(gm: float) -> bool:
        return 1.0 / RELEVANT_GAIN_MARGIN < gm < RELEVANT_GAIN_MARGIN

    low = [c.frequency_hz for c in result.gain_crossings]
    low += [c.frequency_hz for c in result.phase_crossings if c.frequency > 0 and relevant(c.gain_margin)]
    high = low + [m.natural_frequency_hz for m in result.modes if relevant(m.gain_margin)]
    low, high = [x for x in low if x > 0 and math.isfinite(x)], [x for x in high if x > 0 and math.isfinite(x)]
    if not low:
        return float(f[0]), float(f[-1])
    return max(float(f[0]), 0.1 * min(low)), min(float(f[-1]), 10.0 * max(high))


def crossing_marks(result: Margins) -> dict[str, np.ndarray]:
    """Where :func:`margins_plot` puts its markers (Hz, dB, deg on the plotted, unwrapped branch).

    Returns
    -------
    dict
        ``phase_hz, phase_db, phase_deg`` for the phase crossings (``phase_db = -20 log10`` of the gain
        margin, ``phase_deg`` the odd multiple of 180 deg nearest the unwrapped phase there) and ``gain_hz,
        gain_deg`` for the gain crossings (the unwrapped phase there, ``-180 + PM`` on its branch).
    """
    if not isinstance(result, Margins):
        raise ParameterError(f"result must be a Margins, got {type(result).__name__}")
    b = result.bode
    keep = np.isfinite(b.phase_deg)
    f, phase = b.frequency_hz[keep], b.phase_deg[keep]
    pc = [c for c in result.phase_crossings if c.frequency > 0]
    phase_hz = np.array([c.frequency_hz for c in pc])
    near = np.interp(phase_hz, f, phase) if len(pc) else np.zeros(0)
    gain_hz = np.array([c.frequency_hz for c in result.gain_crossings])
    near_gain = np.interp(gain_hz, f, phase) if len(gain_hz) else np.zeros(0)
    pm = np.array([c.phase_margin for c in result.gain_crossings])
    return {
        "phase_hz": phase_hz,
        "phase_db": np.array([-20.0 * math.log10(c.gain_margin) for c in pc]),
        "phase_deg": 360.0 * np.round((near + 180.0) / 360.0) - 180.0,
        "gain_hz": gain_hz,
        "gain_deg": 360.0 * np.round((near_gain - (pm - 180.0)) / 360.0) + pm - 180.0,
    }


def margins_plot(result: Margins, *, ax=None, fmin: float | None = None, fmax: float | None = None,
                 title: str | None = None):
    """Magnitude (dB) and unwrapped phase (deg) of ``L`` against frequency (Hz), with the 0 dB and
    odd-multiple-of-180 deg lines, phase crossings (gain margins) and gain crossings (phase margins) marked,
    and the flexible resonances as faint vertical lines.

    Parameters
    ----------
    result : Margins
    ax : pair of matplotlib Axes, optional
        Magnitude and phase axes (in that order); default a new figure.
    fmin, fmax : float, optional
        Frequency window (Hz); default :func:`default_band` (a decade below the lowest crossing to a
        decade above the highest crossing or flexible resonance with a gain margin within 40 dB of 1).
    title : str, optional

    Returns
    -------
    control.ControlPlot
        ``axes`` of shape (2, 1) (magnitude, phase); ``lines[0, 0]`` the magnitude curve (dB) then the
        upward-margin, downward-margin and gain-crossing markers, ``lines[1, 0]`` the unwrapped phase
        (deg) then the phase-crossing and gain-crossing markers.
    """
    marks = crossing_marks(result)
    b = result.bode
    f = b.frequency_hz
    band = default_band(result) if fmin is None or fmax is None else None
    lo = band[0] if fmin is None else fmin
    hi = band[1] if fmax is None else fmax
    if not 0 < lo < hi:
        raise ParameterError(f"fmin must be positive and below fmax (Hz), got {fmin!r}, {fmax!r}")
    window = (f >= lo) & (f <= hi)
    fig, axes = figure_axes(ax, (2, 1), figsize=(8, 6), sharex=True, layout="constrained")
    ax_m, ax_p = axes[:, 0]
    mag = np.where(np.isfinite(b.magnitude_db), b.magnitude_db, np.nan)
    lines = {ax_m: ax_m.semilogx(f[window], mag[window], color="k", lw=1.1),
             ax_p: ax_p.semilogx(f[window], b.phase_deg[window], color="k", lw=1.1)}
    ax_m.axhline(0.0, color="tab:green", lw=0.8, ls="--")
    phase = b.phase_deg[window & np.isfinite(b.phase_deg)]
    if phase.size:
        for k in range(math.floor((phase.min() + 180) / 360), math.ceil((phase.max() + 180) / 360) + 1):
            if phase.min() - 90.0 <= 360.0 * k - 180.0 <= phase.max() + 90.0:  # near the data only
                ax_p.axhline(360.0 * k - 180.0, color="tab:green", lw=0.8, ls="--")
    for m in result.modes:
        if lo <= m.natural_frequency_hz <= hi:
            for a in (ax_m, ax_p):
                a.axvline(m.natural_frequency_hz, color="0.85", lw=0.6, zorder=0)
    inside = (marks["phase_hz"] >= lo) & (marks["phase_hz"] <= hi)
    up = inside & (marks["phase_db"] < 0)
    down = inside & (marks["phase_db"] >= 0)
    lines[ax_m] += ax_m.plot(marks["phase_hz"][up], marks["phase_db"][up], "v", color="tab:red", ls="none",
                             label="phase crossing: upward gain margin")
    lines[ax_m] += ax_m.plot(marks["phase_hz"][down], marks["phase_db"][down], "^", color="tab:purple", ls="none",
                             label="phase crossing: downward gain margin")
    lines[ax_p] += ax_p.plot(marks["phase_hz"][inside], marks["phase_deg"][inside], "o", mfc="none",
                             color="tab:red", ls="none")
    g_inside = (marks["gain_hz"] >= lo) & (marks["gain_hz"] <= hi)
    lines[ax_m] += ax_m.plot(marks["gain_hz"][g_inside], np.zeros(int(np.sum(g_inside))), "s", color="tab:blue",
                             ls="none", label="gain crossing")
    lines[ax_p] += ax_p.plot(marks["gain_hz"][g_inside], marks["gain_deg"][g_inside], "s", color="tab:blue",
                             ls="none")
    ax_m.set_xlim(lo, hi)
    ax_m.set_ylabel("|L| (dB)")
    ax_p.set_ylabel("arg L (deg)")
    ax_p.set_xlabel("frequency (Hz)")
    for a in (ax_m, ax_p):
        a.grid(True, which="both", alpha=0.3)
    ax_m.legend(loc="best", fontsize=8)
    dm = result.delay_margin
    subtitle = (f"GM {result.lower_gain_margin:.3g} to {result.gain_margin:.3g}, PM {result.phase_margin:.1f} deg, "
                f"DM {dm:.3g} s, disk alpha {result.disk.alpha:.3g}")
    ax_m.set_title(title or f"{result.loop} loop broken at the plant input: {subtitle}", fontsize=10)
    return control_plot(axes, lines, fig)
