"""Bode plot of one channel (data: :func:`reactionboom.frequency.bode_data`)."""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from ..frequency import BodeData
from .figures import control_plot, figure_axes

__all__ = ["bode_plot"]

_UNITS = {"T_B": "N m", "T_W": "N m", "F_J": "N", "T_D": "N m", "theta": "rad", "beta": "rad", "eps": "rad",
          "eps_dot": "rad/s", "delta": "m", "omega_w": "rad/s"}


def bode_plot(data: BodeData, *, ax=None, classical: dict | None = None, title: str | None = None):
    """Magnitude (dB) and phase (deg) against frequency (Hz), as the paper's Fig. 3.

    Resonances are marked with upward triangles, antiresonances with downward ones, at the peaks and
    notches located on the grid.

    Parameters
    ----------
    data : BodeData
        The channel (:func:`reactionboom.frequency.bode_data`).
    ax : pair of matplotlib Axes, optional
        Magnitude and phase axes (in that order); default a new figure.
    classical : dict, optional
        ``{"pinned-free": Hz, "clamped-free": Hz}``: the fixed-pivot boom-with-tip frequencies, drawn as
        reference lines.
    title : str, optional
        Default ``"output / input"``.

    Returns
    -------
    control.ControlPlot
        ``axes`` of shape (2, 1) (magnitude, phase); ``lines[0, 0]`` the magnitude curve (dB) then the
        resonance and antiresonance markers, ``lines[1, 0]`` the phase curve (deg).
    """
    if not isinstance(data, BodeData):
        raise ParameterError(f"data must be a BodeData, got {type(data).__name__}")
    fig, axes = figure_axes(ax, (2, 1), figsize=(8, 6), sharex=True, layout="constrained")
    ax_m, ax_p = axes[:, 0]
    f = data.frequency_hz
    mag = np.where(np.isfinite(data.magnitude_db), data.magnitude_db, np.nan)
    lines = {ax_m: ax_m.semilogx(f, mag, color="k", lw=1.2), ax_p: ax_p.semilogx(f, data.phase_deg, color="k", lw=1.2)}
    in_range = (f[0], f[-1])

    def visible(x):
        x = np.asarray(x, dtype=float)
        return (x >= in_range[0]) & (x <= in_range[1])

    with np.errstate(divide="ignore"):
        for hz, m, marker, color, label in (
            (data.resonance_hz, data.resonance_magnitude, "^", "tab:red", "resonances"),
            (data.antiresonance_hz, data.antiresonance_magnitude, "v", "tab:blue", "antiresonances"),
        ):
            keep = visible(hz) & np.isfinite(20 * np.log10(m)) if len(hz) else np.zeros(0, bool)
            if np.any(keep):
                lines[ax_m] += ax_m.plot(hz[keep], 20 * np.log10(m[keep]), marker, color=color, ls="none",
                                         label=label)
    if classical:
        for name, style, color in (("pinned-free", "--", "tab:red"), ("clamped-free", ":", "tab:blue")):
            reference = np.asarray(classical.get(name, []), dtype=float)
            for k, x in enumerate(reference[visible(reference)]):
                for a in (ax_m, ax_p):
                    label = f"classical {name}" if k == 0 and a is ax_m else None
                    a.axvline(x, ls=style, color=color, lw=0.8, label=label)
    u_in, u_out = _UNITS.get(data.input, ""), _UNITS.get(data.output, "")
    ax_m.set_ylabel(f"|{data.output} / {data.input}| (dB re 1 ({u_out})/({u_in}))")
    ax_p.set_ylabel("phase (deg)")
    ax_p.set_xlabel("frequency (Hz)")
    ax_p.set_yticks(np.arange(-360, 361, 90))
    finite = data.phase_deg[np.isfinite(data.phase_deg)]
    if finite.size:
        ax_p.set_ylim(90 * np.floor(finite.min() / 90) - 10, 90 * np.ceil(finite.max() / 90) + 10)
    for a in (ax_m, ax_p):
        a.grid(True, which="both", alpha=0.3)
    handles = ax_m.get_legend_handles_labels()[0]
    if handles:
        ax_m.legend(loc="best", fontsize=8)
    ax_m.set_title(title or f"{data.output} / {data.input}")
    return control_plot(axes, lines, fig)
