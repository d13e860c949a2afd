"""Plots of the coaxial cluster (second paper): spin-axis paths, the graphical method, errors.

Each function draws data computed by :mod:`reactionboom.coaxial` (named in its docstring) and
returns the :class:`matplotlib.figure.Figure`.  Angles are drawn in degrees.
"""

from __future__ import annotations

import math

from matplotlib.figure import Figure

from ..coaxial import (
    ConstructionSnapshot,
    LinearisationError,
    ReactionTorqueHistory,
    SpinAxisPath,
)
from ..errors import ParameterError
from ._common import save_figure

_DEG = 180.0 / math.pi


def _figure(ax, **kwargs):
    if ax is None:
        fig = Figure(**kwargs)
        return fig, fig.add_subplot()
    return ax.figure, ax


def _label_path_axes(ax) -> None:
    ax.set_xlabel(r"$\Delta\theta$, about inertial X (deg)")
    ax.set_ylabel(r"$\Delta\mu$, about inertial Y (deg)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)


def _draw_path(ax, path: SpinAxisPath, *, style="-", color=None, label=None) -> None:
    on = path.time <= path.duration
    lines = ax.plot(path.dtheta[on] * _DEG, path.dmu[on] * _DEG, style, color=color,
                    label=label or path.label or None)
    ax.plot(path.dtheta[~on] * _DEG, path.dmu[~on] * _DEG, ":", color=lines[0].get_color(),
            lw=1.0)


def spin_axis_path_plot(
    path: SpinAxisPath, *, construction: ConstructionSnapshot | None = None, ax=None
) -> Figure:
    """Spin-axis path (solid while the torque acts, dotted after), optionally with the construction.

    Data: :func:`reactionboom.coaxial.spin_axis_path` and
    :func:`reactionboom.coaxial.construction_data`.
    """
    if not isinstance(path, SpinAxisPath):
        raise ParameterError(f"path must be a SpinAxisPath, got {type(path).__name__}")
    fig, ax = _figure(ax, figsize=(6.0, 6.0))
    _draw_path(ax, path, color="C0")
    ax.plot([0.0], [0.0], "k+", ms=10, label="initial axis")
    if construction is not None:
        _draw_construction(ax, construction)
    _label_path_axes(ax)
    ax.legend(loc="best", fontsize="small")
    ax.set_title("spin-axis path")
    return fig


def _draw_construction(ax, snap: ConstructionSnapshot) -> None:
    g = snap.construction
    fixed = snap.circle(g.centre, g.fixed_circle_radius) * _DEG
    ax.plot(fixed.real, fixed.imag, color="0.3", lw=1.2, label=f"fixed circle R = "
            f"{g.fixed_circle_radius * _DEG:.3g} deg")
    ax.plot(snap.traced.real * _DEG, snap.traced.imag * _DEG, "--", color="C3", lw=1.0,
            label=f"generating point ({g.kind})")
    for k, (c, p) in enumerate(zip(snap.rolling_centres, snap.generating_points, strict=True)):
        rolling = snap.circle(c, g.rolling_circle_radius) * _DEG
        ax.plot(rolling.real, rolling.imag, color="C2", lw=0.8,
                label=f"rolling circle r = {g.rolling_circle_radius * _DEG:.3g} deg"
                if k == 0 else None)
        ax.plot([c.real * _DEG, p.real * _DEG], [c.imag * _DEG, p.imag * _DEG], color="C2", lw=0.8)
        ax.plot([p.real * _DEG], [p.imag * _DEG], "o", color="C3", ms=4)
    ax.plot([g.centre.real * _DEG], [g.centre.imag * _DEG], "x", color="0.3")


def graphical_method_plot(snapshot: ConstructionSnapshot, path: SpinAxisPath, *, ax=None) -> Figure:
    """The rolling-circle construction drawn over the closed-form path.

    Data: :func:`reactionboom.coaxial.construction_data` and
    :func:`reactionboom.coaxial.spin_axis_path`.
    """
    fig = spin_axis_path_plot(path, construction=snapshot, ax=ax)
    fig.axes[0].set_title(f"graphical method: {snapshot.construction.kind}")
    return fig


def spin_axis_cases_plot(paths, *, columns: int = 3) -> Figure:
    """One panel per case (several momentum, inertia and torque cases).

    Data: :func:`reactionboom.coaxial.spin_axis_cases_data`.
    """
    paths = list(paths)
    if not paths or not all(isinstance(p, SpinAxisPath) for p in paths):
        raise ParameterError("paths must be a non-empty sequence of SpinAxisPath")
    columns = max(1, min(columns, len(paths)))
    rows = math.ceil(len(paths) / columns)
    fig = Figure(figsize=(4.0 * columns, 4.0 * rows), layout="constrained")
    for k, path in enumerate(paths):
        ax = fig.add_subplot(rows, columns, k + 1)
        _draw_path(ax, path, color=f"C{k % 10}")
        ax.plot([0.0], [0.0], "k+")
        _label_path_axes(ax)
        ax.set_title(path.label, fontsize="medium")
    return fig


def linear_nonlinear_plot(linear: SpinAxisPath, nonlinear: SpinAxisPath, *, ax=None) -> Figure:
    """Two paths overlaid (solid and dashed), labelled by their ``label`` (linear, nonlinear).

    Data: :func:`reactionboom.coaxial.spin_axis_path`, :attr:`NonlinearResponse.path`.
    """
    fig, ax = _figure(ax, figsize=(6.0, 6.0))
    _draw_path(ax, linear, color="C0", label=linear.label or "linear")
    _draw_path(ax, nonlinear, style="--", color="C1", label=nonlinear.label or "nonlinear")
    _label_path_axes(ax)
    ax.legend(loc="best", fontsize="small")
    return fig


def linearisation_error_plot(table: LinearisationError, *, ax=None) -> Figure:
    """Relative error of the linear path against deviation angle, log-log, with the fitted slope.

    Data: :func:`reactionboom.coaxial.linearisation_error`.
    """
    if not isinstance(table, LinearisationError):
        raise ParameterError(f"table must be a LinearisationError, got {type(table).__name__}")
    fig, ax = _figure(ax, figsize=(6.0, 4.0))
    d, e = table.deviation_deg, table.relative_error
    ax.loglog(d, e, "o-", label="linear vs nonlinear")
    ref = e[0] * (d / d[0]) ** 2
    ax.loglog(d, ref, "k:", label=f"slope 2 (fit {table.exponent:.3f})")
    ax.set_xlabel("largest spin-axis deviation (deg)")
    ax.set_ylabel("relative path error (-)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    return fig


def reaction_torque_plot(history: ReactionTorqueHistory, *, ax=None) -> Figure:
    """Applied and reaction torques on the torqued body against time (body axes).

    Data: :func:`reactionboom.coaxial.reaction_torque_data`.
    """
    if not isinstance(history, ReactionTorqueHistory):
        raise ParameterError(
            f"history must be a ReactionTorqueHistory, got {type(history).__name__}"
        )
    fig, ax = _figure(ax, figsize=(7.0, 4.0))
    ax.plot(history.time, history.applied, "k-", lw=1.0, label="applied $T_x$")
    ax.plot(history.time, history.t_xr, label="$T_{xR}$")
    ax.plot(history.time, history.t_yr, label="$T_{yR}$")
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("torque on the torqued body (N m)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    return fig


__all__ = [
    "graphical_method_plot",
    "linear_nonlinear_plot",
    "linearisation_error_plot",
    "reaction_torque_plot",
    "save_figure",
    "spin_axis_cases_plot",
    "spin_axis_path_plot",
]
