"""The pass fractions of a robust study as bars (data: :class:`reactionboom.robust.RobustStudy`)."""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from .figures import control_plot, figure_axes

__all__ = ["pass_fraction_plot"]


def pass_fraction_plot(study, *, ax=None):
    """One horizontal bar per requirement: its pass fraction, the Clopper-Pearson interval as an error bar,
    the required fraction as a vertical line; bars of requirements that hold in one colour, the others in
    another.

    Parameters
    ----------
    study : RobustStudy
        :func:`reactionboom.robust.run_study`.
    ax : matplotlib Axes, optional
        Default a new figure.

    Returns
    -------
    control.ControlPlot
        ``lines[0, 0]``: the bar patches, in the order of ``study.summaries``.
    """
    from ..robust import RobustStudy

    if not isinstance(study, RobustStudy):
        raise ParameterError(f"study must be a RobustStudy, got {type(study).__name__}")
    s = study.summaries
    fig, axes = figure_axes(ax, (1, 1), figsize=(7, 0.45 * len(s) + 1.5), layout="constrained")
    a = axes[0, 0]
    y = np.arange(len(s))[::-1]
    frac = np.array([x.fraction for x in s])
    err = np.array([[x.fraction - x.interval[0] for x in s], [x.interval[1] - x.fraction for x in s]])
    colours = ["tab:green" if x.holds else "tab:red" for x in s]
    bars = a.barh(y, frac, xerr=err, color=colours, capsize=3)
    a.axvline(study.min_pass, color="k", linestyle="--", linewidth=1, label=f"required {study.min_pass:g}")
    a.set_yticks(y, [x.name for x in s])
    a.set_xlim(0.0, 1.02)
    a.set_xlabel(f"pass fraction ({len(study.samples)} {study.method} samples; "
                 f"{100 * study.confidence:g} % Clopper-Pearson intervals)")
    a.legend(loc="lower left")
    return control_plot(axes, {a: list(bars.patches)}, fig)
