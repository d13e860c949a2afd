"""Plots: the only matplotlib importer of reactionboom.

Every plot function takes the data (a result object of the analysis layer) and ``ax=`` (an Axes, or
an array or list of Axes for a multi-panel plot; ``None`` makes a new figure), and returns a
:class:`control.ControlPlot` (``.lines``, ``.axes``, ``.figure``, ``.legend``), as python-control's
plot functions do.  The result objects draw themselves with ``.plot()``, which calls these.

Plot functions (imported on first use, with matplotlib)
    :func:`bode_plot` (:class:`~reactionboom.frequency.BodeData`),
    :func:`margins_plot` (:class:`~reactionboom.margins.Margins`),
    :func:`root_locus_plot` (:class:`~reactionboom.locus.RootLocus`),
    :func:`response_plot` (:class:`~reactionboom.response.Response`),
    :func:`convergence_plot`, :func:`inertia_sweep_plot` (:mod:`reactionboom.convergence`),
    :func:`nyquist_plot` (:class:`~reactionboom.nyquist.NyquistData`),
    :func:`sampled_plot` (:class:`~reactionboom.sampled_margins.SampledDesign`), :func:`sample_rate_plot`
    (:class:`~reactionboom.rate_study.RateStudy`),
    :func:`spin_axis_path_plot`, :func:`graphical_method_plot`, :func:`spin_axis_cases_plot`,
    :func:`linear_nonlinear_plot`, :func:`linearisation_error_plot`, :func:`reaction_torque_plot`
    (:mod:`reactionboom.coaxial`)
Files
    :func:`save_figure` (a Figure or a ControlPlot to PNG, SVG or PDF), :func:`check_figure_path`
    (cheap: no matplotlib)
"""

from __future__ import annotations

import importlib

from .figures import FIGURE_SUFFIXES, check_figure_path, save_figure

_PLOTS = {
    "bode_plot": "reactionboom.plots.bode",
    "margins_plot": "reactionboom.plots.margins",
    "crossing_marks": "reactionboom.plots.margins",
    "root_locus_plot": "reactionboom.plots.locus",
    "locus_window": "reactionboom.plots.locus",
    "response_plot": "reactionboom.plots.response",
    "response_panels": "reactionboom.plots.response",
    "convergence_plot": "reactionboom.plots.convergence",
    "inertia_sweep_plot": "reactionboom.plots.convergence",
    "spin_axis_path_plot": "reactionboom.plots.coaxial",
    "graphical_method_plot": "reactionboom.plots.coaxial",
    "spin_axis_cases_plot": "reactionboom.plots.coaxial",
    "linear_nonlinear_plot": "reactionboom.plots.coaxial",
    "linearisation_error_plot": "reactionboom.plots.coaxial",
    "reaction_torque_plot": "reactionboom.plots.coaxial",
    "nyquist_plot": "reactionboom.plots.nyquist",
    "sampled_plot": "reactionboom.plots.sampled",
    "sample_rate_plot": "reactionboom.plots.sampled",
}

__all__ = ["FIGURE_SUFFIXES", "check_figure_path", "save_figure", *sorted(_PLOTS)]


def __getattr__(name):
    if name in _PLOTS:
        return getattr(importlib.import_module(_PLOTS[name]), name)
    raise AttributeError(f"module 'reactionboom.plots' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_PLOTS))
