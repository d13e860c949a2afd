"""Plots of the coaxial cluster (second paper): spin-axis paths, the graphical method, errors.

Each function draws data computed by :mod:`reactionboom.coaxial` (named in its docstring) on ``ax=``
(default a new figure) and returns a :class:`control.ControlPlot` (:mod:`reactionboom.plots.figures`)
whose ``lines`` are the drawn paths and curves.  Angles are drawn in degrees.
"""

from __future__ import annotations

import math

from ..coaxial import (
    ConstructionSnapshot,
    LinearisationError,
    ReactionTorqueHistory,
    SpinAxisPath,
)
from ..errors import ParameterError
from .figures import control_plot, figure_axes, save_figure

_DEG = 180.0 / math.pi


def _label_path_axes(ax) -> None:
    ax.set_xlabel(r"$\Delta\theta$, about inertial X (deg)")
    ax.set_ylabel(r"$\Delta\mu$, about inertial Y (deg)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)


def _draw_path(ax, path: SpinAxisPath, *, style="-", color=None, label=None) -> list:
    """The path while the torque acts and after it (two lines, in degrees)."""
    on = path.time <= path.duration
    lines = ax.plot(path.dtheta[on] * _DEG, path.dmu[on] * _DEG, style, color=color,
                    label=label or path.label or None)
    return lines + ax.plot(path.dtheta[~on] * _DEG, path.dmu[~on] * _DEG, ":",
                           color=lines[0].get_color(), lw=1.0)


def spin_axis_path_plot(
    path: SpinAxisPath, *, construction: ConstructionSnapshot | None = None, ax=None
):
    """Spin-axis path (solid while the torque acts, dotted after), optionally with the construction.

    Data: :func:`reactionboom.coaxial.spin_axis_path` and
    :func:`reactionboom.coaxial.construction_data`.  ``lines[0, 0]``: the path (torque on, then
    off), the initial axis, then the construction's circles, arms and points.
    """
    if not isinstance(path, SpinAxisPath):
        raise ParameterError(f"path must be a SpinAxisPath, got {type(path).__name__}")
    fig, axes = figure_axes(ax, (1, 1), figsize=(6.0, 6.0))
    ax = axes[0, 0]
    lines = _draw_path(ax, path, color="C0")
    lines += ax.plot([0.0], [0.0], "k+", ms=10, label="initial axis")
    if construction is not None:
        lines += _draw_construction(ax, construction)
    _label_path_axes(ax)
    ax.legend(loc="best", fontsize="small")
    ax.set_title("spin-axis path")
    return control_plot(axes, {ax: lines}, fig)


def _draw_construction(ax, snap: ConstructionSnapshot) -> list:
    g = snap.construction
    fixed = snap.circle(g.centre, g.fixed_circle_radius) * _DEG
    lines = ax.plot(fixed.real, fixed.imag, color="0.3", lw=1.2, label=f"fixed circle R = "
                    f"{g.fixed_circle_radius * _DEG:.3g} deg")
    lines += ax.plot(snap.traced.real * _DEG, snap.traced.imag * _DEG, "--", color="C3", lw=1.0,
                     label=f"generating point ({g.kind})")
    for k, (c, p) in enumerate(zip(snap.rolling_centres, snap.generating_points, strict=True)):
        rolling = snap.circle(c, g.rolling_circle_radius) * _DEG
        lines += ax.plot(rolling.real, rolling.imag, color="C2", lw=0.8,
                         label=f"rolling circle r = {g.rolling_circle_radius * _DEG:.3g} deg"
                         if k == 0 else None)
        lines += ax.plot([c.real * _DEG, p.real * _DEG], [c.imag * _DEG, p.imag * _DEG], color="C2",
                         lw=0.8)
        lines += ax.plot([p.real * _DEG], [p.imag * _DEG], "o", color="C3", ms=4)
    return lines + ax.plot([g.centre.real * _DEG], [g.centre.imag * _DEG], "x", color="0.3")


def graphical_method_plot(snapshot: ConstructionSnapshot, path: SpinAxisPath, *, ax=None):
    """The rolling-circle construction drawn over the closed-form path.

    Data: :func:`reactionboom.coaxial.construction_data` and
    :func:`reactionboom.coaxial.spin_axis_path`.  Lines as :func:`spin_axis_path_plot`'s.
    """
    if not isinstance(snapshot, ConstructionSnapshot):
        raise ParameterError(f"snapshot must be a ConstructionSnapshot, got {type(snapshot).__name__}")
    cplt = spin_axis_path_plot(path, construction=snapshot, ax=ax)
    cplt.axes[0, 0].set_title(f"graphical method: {snapshot.construction.kind}")
    return cplt


def spin_axis_cases_plot(paths, *, ax=None, columns: int = 3):
    """One panel per case (several momentum, inertia and torque cases).

    Data: :func:`reactionboom.coaxial.spin_axis_cases_data`.  ``ax``: one Axes per path (default a
    new figure with ``columns`` panels a row).  The returned ``axes`` have shape (1, len(paths));
    ``lines[0, k]`` the path of case ``k`` (torque on, then off) and its initial axis.
    """
    paths = list(paths)
    if not paths or not all(isinstance(p, SpinAxisPath) for p in paths):
        raise ParameterError("paths must be a non-empty sequence of SpinAxisPath")
    if ax is None:
        import matplotlib.pyplot as plt

        columns = max(1, min(columns, len(paths)))
        rows = math.ceil(len(paths) / columns)
        fig = plt.figure(figsize=(4.0 * columns, 4.0 * rows), layout="constrained")
        ax = [fig.add_subplot(rows, columns, k + 1) for k in range(len(paths))]
    fig, axes = figure_axes(ax, (1, len(paths)), figsize=None)
    lines = {}
    for k, (a, path) in enumerate(zip(axes[0], paths, strict=True)):
        lines[a] = _draw_path(a, path, color=f"C{k % 10}")
        lines[a] += a.plot([0.0], [0.0], "k+")
        _label_path_axes(a)
        a.set_title(path.label, fontsize="medium")
    return control_plot(axes, lines, fig)


def linear_nonlinear_plot(linear: SpinAxisPath, nonlinear: SpinAxisPath, *, ax=None):
    """Two paths overlaid (solid and dashed), labelled by their ``label`` (linear, nonlinear).

    Data: :func:`reactionboom.coaxial.spin_axis_path`, :attr:`NonlinearResponse.path`.
    ``lines[0, 0]``: the first path (torque on, off), then the second.
    """
    for name, p in (("linear", linear), ("nonlinear", nonlinear)):
        if not isinstance(p, SpinAxisPath):
            raise ParameterError(f"{name} must be a SpinAxisPath, got {type(p).__name__}")
    fig, axes = figure_axes(ax, (1, 1), figsize=(6.0, 6.0))
    ax = axes[0, 0]
    lines = _draw_path(ax, linear, color="C0", label=linear.label or "linear")
    lines += _draw_path(ax, nonlinear, style="--", color="C1", label=nonlinear.label or "nonlinear")
    _label_path_axes(ax)
    ax.legend(loc="best", fontsize="small")
    return control_plot(axes, {ax: lines}, fig)


def linearisation_error_plot(table: LinearisationError, *, ax=None):
    """Relative error of the linear path against deviation angle, log-log, with the fitted slope.

    Data: :func:`reactionboom.coaxial.linearisation_error`.  ``lines[0, 0]``: the error, then the
    slope-2 reference through its first point.
    """
    if not isinstance(table, LinearisationError):
        raise ParameterError(f"table must be a LinearisationError, got {type(table).__name__}")
    fig, axes = figure_axes(ax, (1, 1), figsize=(6.0, 4.0))
    ax = axes[0, 0]
    d, e = table.deviation_deg, table.relative_error
    lines = ax.loglog(d, e, "o-", label="linear vs nonlinear")
    ref = e[0] * (d / d[0]) ** 2
    lines += ax.loglog(d, ref, "k:", label=f"slope 2 (fit {table.exponent:.3f})")
    ax.set_xlabel("largest spin-axis deviation (deg)")
    ax.set_ylabel("relative path error (-)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    return control_plot(axes, {ax: lines}, fig)


def reaction_torque_plot(history: ReactionTorqueHistory, *, ax=None):
    """Applied and reaction torques on the torqued body against time (body axes).

    Data: :func:`reactionboom.coaxial.reaction_torque_data`.  ``lines[0, 0]``: the applied torque,
    ``T_xR``, ``T_yR``.
    """
    if not isinstance(history, ReactionTorqueHistory):
        raise ParameterError(
            f"history must be a ReactionTorqueHistory, got {type(history).__name__}"
        )
    fig, axes = figure_axes(ax, (1, 1), figsize=(7.0, 4.0))
    ax = axes[0, 0]
    lines = ax.plot(history.time, history.applied, "k-", lw=1.0, label="applied $T_x$")
    lines += ax.plot(history.time, history.t_xr, label="$T_{xR}$")
    lines += ax.plot(history.time, history.t_yr, label="$T_{yR}$")
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("torque on the torqued body (N m)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    return control_plot(axes, {ax: lines}, fig)


__all__ = [
    "graphical_method_plot",
    "linear_nonlinear_plot",
    "linearisation_error_plot",
    "reaction_torque_plot",
    "save_figure",
    "spin_axis_cases_plot",
    "spin_axis_path_plot",
]
