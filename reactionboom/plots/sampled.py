"""Plots of the sampled loop (data: :mod:`reactionboom.sampled_margins`, :mod:`reactionboom.rate_study`)."""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError
from .figures import control_plot, figure_axes

__all__ = ["sample_rate_plot", "sampled_plot"]


def sampled_plot(design, *, ax=None):
    """Closed-loop poles (damping ratio against natural frequency) and the gain margin at each flexible
    resonance, sampled against continuous.

    Parameters
    ----------
    design : SampledDesign
        :func:`reactionboom.sampled_margins.sampled_design`.
    ax : pair of matplotlib Axes, optional
        The poles panel and the margins panel; default a new figure.

    Returns
    -------
    control.ControlPlot
        ``axes`` of shape (1, 2); ``lines[0, 0]`` the continuous and sampled poles, ``lines[0, 1]`` one
        curve per loop and kind (continuous, sampled).
    """
    from ..sampled_margins import SampledDesign

    if not isinstance(design, SampledDesign):
        raise ParameterError(f"design must be a SampledDesign, got {type(design).__name__}")
    fig, axes = figure_axes(ax, (1, 2), figsize=(11, 4.2), layout="constrained")
    a, b = axes[0, 0], axes[0, 1]
    cont = [p for p, g in design.continuous_poles if p.value.imag >= 0 and g != "delay" and abs(p.value) > 0]
    samp = [p for p in design.poles if p.value.imag >= 0 and p.group != "delay" and 0 < abs(p.value) < math.inf]
    lines = {a: [], b: []}
    lines[a] += a.semilogx([abs(p.value) / (2 * math.pi) for p in cont], [p.damping_ratio for p in cont], "o",
                           mfc="none", label="continuous")
    lines[a] += a.semilogx([p.natural_frequency / (2 * math.pi) for p in samp], [p.damping_ratio for p in samp], "x",
                           label=f"sampled, {design.controller.method}")
    a.axvline(design.nyquist_hz, color="0.5", ls="--", lw=1)
    a.text(design.nyquist_hz, 0.5, " Nyquist", color="0.4", fontsize=8)
    a.set_yscale("log")
    a.set_xlabel("natural frequency (Hz)")
    a.set_ylabel("damping ratio")
    a.set_title(f"closed-loop poles at {design.controller.rate_hz:.4g} Hz")
    a.grid(True, which="major", alpha=0.3)
    a.legend(loc="best")
    for loop, m in design.margins.items():
        for kind, mm, style in (("continuous", design.continuous_margins.get(loop), "o--"), ("sampled", m, "x-")):
            if mm is None:
                continue
            f = np.array([x.natural_frequency_hz for x in mm.modes])
            g = np.array([x.gain_margin for x in mm.modes])
            ok = np.isfinite(g)
            if ok.any():
                lines[b] += b.loglog(f[ok], g[ok], style, label=f"{loop}, {kind}")
    b.axvline(design.nyquist_hz, color="0.5", ls="--", lw=1)
    b.set_xlabel("flexible mode natural frequency (Hz)")
    b.set_ylabel("gain margin at the resonance")
    b.set_title("flexible-mode gain margins (inf not drawn)")
    b.grid(True, which="major", alpha=0.3)
    if lines[b]:
        b.legend(loc="best")
    return control_plot(axes, lines, fig)


def sample_rate_plot(study, *, ax=None):
    """The sample-rate study: least flexible damping and the flexible gain margin against the sample rate,
    the requirements, the slowest acceptable rate, and where the modes above Nyquist fold.

    Parameters
    ----------
    study : RateStudy
        :func:`reactionboom.rate_study.rate_study`.
    ax : three matplotlib Axes, optional
        Damping, margins and aliasing panels; default a new figure.

    Returns
    -------
    control.ControlPlot
        ``axes`` of shape (1, 3).
    """
    from ..rate_study import RateStudy

    if not isinstance(study, RateStudy):
        raise ParameterError(f"study must be a RateStudy, got {type(study).__name__}")
    fig, axes = figure_axes(ax, (1, 3), figsize=(15, 4.2), layout="constrained")
    a, b, c = axes[0]
    lines = {a: [], b: [], c: []}
    r = np.array(study.rates_hz)
    lines[a] += a.semilogx(r, np.array(study.least_flexible_damping, float), "o-", label="sampled")
    if math.isfinite(study.continuous_least_damping):
        a.axhline(study.continuous_least_damping, color="C0", ls=":", lw=1, label="continuous")
    if study.min_flexible_damping is not None:
        a.axhline(study.min_flexible_damping, color="C3", ls="--", lw=1, label="requirement")
    a.set_ylabel("least flexible damping ratio")
    for loop, values in study.flexible_gain_margin.items():
        g = np.array([np.nan if v is None else v for v in values], float)
        lines[b] += b.loglog(r, np.where(np.isfinite(g) & (g > 0), g, np.nan), "o-", label=f"{loop} loop")
    if study.min_gain_margin is not None:
        b.axhline(study.min_gain_margin, color="C3", ls="--", lw=1, label="requirement")
    b.set_ylabel("least flexible-mode gain margin")
    for k, label in enumerate(study.mode_labels):
        f = study.mode_frequencies_hz[k]
        alias = [abs(((f + 0.5 * q) % q) - 0.5 * q) for q in r]
        lines[c] += c.loglog(r, alias, "-", lw=1, label=label if k < 3 or k == len(study.mode_labels) - 1 else None)
    lines[c] += c.loglog(r, 0.5 * r, "k--", lw=1, label="Nyquist")
    c.set_ylabel("apparent frequency in the samples (Hz)")
    c.set_title("flexible modes: folding above Nyquist")
    for ax_ in (a, b, c):
        ax_.set_xlabel("sample rate (Hz)")
        ax_.grid(True, which="major", alpha=0.3)
        if study.slowest_rate_hz is not None:
            ax_.axvline(study.slowest_rate_hz, color="C2", lw=1)
        ax_.legend(loc="best", fontsize=8)
    title = ("slowest rate meeting every requirement: "
             + (f"{study.slowest_rate_hz:.4g} Hz" if study.slowest_rate_hz is not None else "none in the range"))
    a.set_title(title, fontsize=9)
    b.set_title("gain margin at the flexible resonances", fontsize=9)
    return control_plot(axes, lines, fig)
