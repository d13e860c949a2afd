"""Plots of the pin-free against cantilever study (data: :mod:`reactionboom.convergence`)."""

from __future__ import annotations

import numpy as np

from ..convergence import ConvergenceTable, InertiaSweep
from ..errors import ParameterError
from .figures import control_plot, figure_axes

__all__ = ["convergence_plot", "inertia_sweep_plot"]


def convergence_plot(table: ConvergenceTable, *, ax=None):
    """Worst relative error of the first k resonances and antiresonances against the FE referee,
    per basis, against the number of modes (log scale).

    Parameters
    ----------
    table : ConvergenceTable
        :func:`reactionboom.convergence.convergence_table`.
    ax : pair of matplotlib Axes, optional
        Resonance and antiresonance panels (in that order); default a new figure.

    Returns
    -------
    control.ControlPlot
        ``axes`` of shape (1, 2); ``lines[0, j]`` one curve per basis (in the order of the table), the
        worst error over the first k modes (floored at 1e-16 for the log scale).
    """
    if not isinstance(table, ConvergenceTable):
        raise ParameterError(f"table must be a ConvergenceTable, got {type(table).__name__}")
    fig, axes = figure_axes(ax, (1, 2), figsize=(10, 4), sharey=True, layout="constrained")
    n = np.array(table.mode_counts)
    lines = {}
    for a, errors, title in (
        (axes[0, 0], table.resonance_error, f"first {table.k} resonances (gimbal free)"),
        (axes[0, 1], table.antiresonance_error, f"first {table.k} antiresonances (gimbal locked)"),
    ):
        lines[a] = []
        for basis, err in errors.items():
            worst = np.nanmax(np.abs(err), axis=1)  # over the modes the model has (N < k: N of them)
            lines[a] += a.loglog(n, np.maximum(worst, 1e-16), "o-", label=basis)
        a.axhspan(1e-13, 1e-9, color="0.9", zorder=0)
        a.text(n[0], 2e-13, "below the referee's mesh error", fontsize=8, color="0.4")
        a.set_ylim(1e-13, 3)
        a.set_xticks(n, [str(v) for v in n])
        a.minorticks_off()
        a.set_xlabel("number of modes N")
        a.set_title(title)
        a.grid(True, which="major", alpha=0.3)
    axes[0, 0].set_ylabel("worst |model / FE - 1|")
    axes[0, 1].legend(title="basis", loc="center right")
    return control_plot(axes, lines, fig)


def inertia_sweep_plot(sweep: InertiaSweep, *, ax=None):
    """Relative gap of the antiresonances above the clamped-free boom (and of the resonances from
    the pinned-free boom) against the vehicle's mass-and-inertia factor.

    Parameters
    ----------
    sweep : InertiaSweep
        :func:`reactionboom.convergence.inertia_sweep`.
    ax : pair of matplotlib Axes, optional
        Antiresonance and resonance panels (in that order); default a new figure.

    Returns
    -------
    control.ControlPlot
        ``axes`` of shape (1, 2); ``lines[0, j]`` one curve per mode, the absolute gap (log scale).
    """
    if not isinstance(sweep, InertiaSweep):
        raise ParameterError(f"sweep must be an InertiaSweep, got {type(sweep).__name__}")
    fig, axes = figure_axes(ax, (1, 2), figsize=(10, 4), layout="constrained")
    ax_a, ax_r = axes[0]
    lines = {ax_a: [], ax_r: []}
    for i in range(sweep.antiresonances_hz.shape[1]):
        lines[ax_a] += ax_a.loglog(sweep.factors, np.abs(sweep.antiresonance_gap[:, i]), "o-", label=f"mode {i + 1}")
        lines[ax_r] += ax_r.loglog(sweep.factors, np.abs(sweep.resonance_gap[:, i]), "o-", label=f"mode {i + 1}")
    ax_a.set_ylabel("antiresonance / clamped-free - 1")
    ax_r.set_ylabel("|resonance / pinned-free - 1|")
    for a in (ax_a, ax_r):
        a.set_xlabel("vehicle mass and inertia factor")
        a.grid(True, which="both", alpha=0.3)
        a.legend()
    ax_a.set_title("antiresonances approach the cantilever")
    ax_r.set_title("resonances approach the pinned-free boom")
    return control_plot(axes, lines, fig)
