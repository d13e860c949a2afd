"""Time-response plots: attitude, gimbal angle, tip deflection, wheel speed and torques against time.

Data: :func:`response_panels` (what each panel draws, from :class:`reactionboom.response.Response`
objects; no matplotlib); drawing: :func:`response_plot`.  Several responses (linear against
nonlinear) share the panels.
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from ..response import SIGNAL_NAMES, SIGNAL_UNITS, SIGNALS, Response
from .figures import control_plot, figure_axes, save_figure

__all__ = ["DEFAULT_PANELS", "response_panels", "response_plot", "save_figure", "time_scale"]

#: Default panels: one signal each, the two torques together.
DEFAULT_PANELS = (("theta",), ("eps",), ("delta",), ("omega_w",), ("T_B", "T_W"))


def time_scale(duration: float) -> tuple[float, str]:
    """``(divisor, unit)`` to show a time axis of ``duration`` seconds in s, min or h."""
    if duration >= 3 * 3600.0:
        return 3600.0, "h"
    if duration >= 3 * 60.0:
        return 60.0, "min"
    return 1.0, "s"


def response_panels(responses, *, panels=DEFAULT_PANELS, labels=None) -> list[dict]:
    """What :func:`response_plot` draws, one dict per panel.

    Parameters
    ----------
    responses : Response or sequence of Response
    panels : sequence of sequence of str
        Signals per panel (:data:`reactionboom.response.SIGNALS`).
    labels : sequence of str, optional
        Legend names of the responses (default: linear / nonlinear and the quantum).

    Returns
    -------
    list of dict
        ``{"signals": (...), "ylabel": str, "lines": [{"label", "time", "values", "signal"}]}`` with time in
        the unit of :func:`time_scale` (``"time_unit"`` key).
    """
    if isinstance(responses, Response):
        responses = [responses]
    responses = list(responses)
    if not responses or not all(isinstance(r, Response) for r in responses):
        raise ParameterError("responses must be reactionboom Response objects")
    if labels is None:
        labels = [("nonlinear" + (f", quantum {r.quantum:g} rad/s" if r.quantum else "")) if r.nonlinear else "linear"
                  for r in responses]
    if len(labels) != len(responses):
        raise ParameterError(f"{len(labels)} labels for {len(responses)} responses")
    scale, unit = time_scale(max(float(r.time[-1]) for r in responses))
    out = []
    for signals in panels:
        signals = tuple(signals)
        for s in signals:
            if s not in SIGNALS:
                raise ParameterError(f"unknown signal {s!r}; signals: {', '.join(SIGNALS)}")
        units = {SIGNAL_UNITS[s] for s in signals}
        ylabel = " / ".join(SIGNAL_NAMES[s] for s in signals) + f" ({' | '.join(sorted(units))})"
        lines = []
        for r, name in zip(responses, labels, strict=True):
            for s in signals:
                lines.append({"label": name if len(signals) == 1 else f"{s}, {name}", "signal": s,
                              "time": np.asarray(r.time) / scale, "values": np.asarray(r[s])})
        out.append({"signals": signals, "ylabel": ylabel, "lines": lines, "time_unit": unit})
    return out


def _mark_extreme(ax, line: dict, colour) -> None:
    """Mark a curve's signed extreme (:meth:`reactionboom.response.Response.extreme`) with its value."""
    values = line["values"]
    if not len(values) or not np.any(values):
        return
    k = int(np.argmax(np.abs(values)))
    ax.plot(line["time"][k], values[k], "o", ms=4, mfc="none", mec=colour, zorder=3)
    ax.annotate(f"{values[k]:.4g}", (line["time"][k], values[k]), textcoords="offset points",
                xytext=(4, -10 if values[k] < 0 else 3), fontsize=7, color=colour)


def response_plot(responses, *, ax=None, panels=DEFAULT_PANELS, labels=None, title: str | None = None):
    """Stacked panels of the responses against time (deviations from the operating point).

    Parameters
    ----------
    responses : Response or sequence of Response
        Drawn solid, dashed, dotted, dash-dotted in turn.
    ax : sequence of matplotlib Axes, optional
        One Axes per panel; default a new figure (with the title as its suptitle; on given Axes the
        title goes on the top one).
    panels, labels
        See :func:`response_panels`.
    title : str, optional
        Default ``"<kind> response, amplitude <amplitude>"`` of the first response.

    Returns
    -------
    control.ControlPlot
        ``axes`` of shape (len(panels), 1); ``lines[i, 0]`` the curves of panel ``i`` in the order of
        ``response_panels(...)[i]["lines"]``; each curve's signed extreme is marked with its value (the
        markers are not listed).
    """
    data = response_panels(responses, panels=panels, labels=labels)
    new = ax is None
    fig, axes = figure_axes(ax, (len(data), 1), figsize=(8.0, 1.9 * len(data) + 0.8), sharex=True)
    styles = ["-", "--", ":", "-."]
    lines = {}
    for a, panel in zip(axes[:, 0], data, strict=True):
        lines[a] = []
        for k, line in enumerate(panel["lines"]):
            lines[a] += a.plot(line["time"], line["values"], styles[(k // max(len(panel["signals"]), 1)) % 4],
                               lw=1.1, label=line["label"])
            _mark_extreme(a, line, lines[a][-1].get_color())
        a.set_ylabel(panel["ylabel"], fontsize=8)
        a.grid(True, color="0.9")
        if len(panel["lines"]) > 1:
            a.legend(fontsize=7, loc="best")
    axes[-1, 0].set_xlabel(f"time ({data[0]['time_unit']})")
    if isinstance(responses, Response):
        responses = [responses]
    first = next(iter(responses))
    title = title or f"{first.kind} response, amplitude {first.amplitude:g}"
    if new:
        fig.suptitle(title, fontsize=10)
        fig.tight_layout()
    else:
        axes[0, 0].set_title(title, fontsize=10)
    return control_plot(axes, lines, fig)
