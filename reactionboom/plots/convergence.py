"""Plots of the pin-free against cantilever study (data: :mod:`reactionboom.convergence`)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..convergence import ConvergenceTable, InertiaSweep


def convergence_plot(table: ConvergenceTable):
    """Worst relative error of the first k resonances and antiresonances against the FE referee,
    per basis, against the number of modes (log scale).  Returns the Figure."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True, layout="constrained")
    n = np.array(table.mode_counts)
    for ax, errors, title in (
        (axes[0], table.resonance_error, f"first {table.k} resonances (gimbal free)"),
        (axes[1], table.antiresonance_error, f"first {table.k} antiresonances (gimbal locked)"),
    ):
        for basis, err in errors.items():
            worst = np.nanmax(np.abs(err), axis=1)  # over the modes the model has (N < k: N of them)
            ax.loglog(n, np.maximum(worst, 1e-16), "o-", label=basis)
        ax.axhspan(1e-13, 1e-9, color="0.9", zorder=0)
        ax.text(n[0], 2e-13, "below the referee's mesh error", fontsize=8, color="0.4")
        ax.set_ylim(1e-13, 3)
        ax.set_xticks(n, [str(v) for v in n])
        ax.minorticks_off()
        ax.set_xlabel("number of modes N")
        ax.set_title(title)
        ax.grid(True, which="major", alpha=0.3)
    axes[0].set_ylabel("worst |model / FE - 1|")
    axes[1].legend(title="basis", loc="center right")
    return fig


def inertia_sweep_plot(sweep: InertiaSweep):
    """Relative gap of the antiresonances above the clamped-free boom (and of the resonances from
    the pinned-free boom) against the vehicle's mass-and-inertia factor.  Returns the Figure."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), layout="constrained")
    for i in range(sweep.antiresonances_hz.shape[1]):
        axes[0].loglog(sweep.factors, np.abs(sweep.antiresonance_gap[:, i]), "o-", label=f"mode {i + 1}")
        axes[1].loglog(sweep.factors, np.abs(sweep.resonance_gap[:, i]), "o-", label=f"mode {i + 1}")
    axes[0].set_ylabel("antiresonance / clamped-free - 1")
    axes[1].set_ylabel("|resonance / pinned-free - 1|")
    for ax in axes:
        ax.set_xlabel("vehicle mass and inertia factor")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
    axes[0].set_title("antiresonances approach the cantilever")
    axes[1].set_title("resonances approach the pinned-free boom")
    return fig
