"""Data under the plots of :mod:`reactionboom.plots.coaxial` (no matplotlib here).

Each ``*_data`` function returns what one plot draws, so tests and notebooks can check it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError, check_finite
from ._cluster import CoaxialCluster
from ._graphical import GraphicalConstruction, graphical_construction
from ._linear import (
    SpinAxisPath,
    SpinAxisResponse,
    default_points,
    default_t_end,
    linear_response,
)


def spin_axis_path(
    response: SpinAxisResponse, t_end: float | None = None, *, points: int | None = None,
    label: str = "linear",
) -> SpinAxisPath:
    """The closed-form path sampled on ``[0, t_end]`` (:func:`default_t_end` if None).

    The grid always contains ``dt`` (the torque's end), so the torqued arc ends exactly there.
    """
    if not isinstance(response, SpinAxisResponse):
        raise ParameterError(f"response must be a SpinAxisResponse, got {type(response).__name__}")
    c, dt = response.cluster, response.duration
    t_end = default_t_end(c, dt) if t_end is None else check_finite("t_end (s)", t_end,
                                                                    positive=True)
    points = default_points(c, t_end) if points is None else points
    if isinstance(points, bool) or not isinstance(points, int) or points < 2:
        raise ParameterError(f"points must be an integer >= 2, got {points!r}")
    t = np.union1d(np.linspace(0.0, t_end, points), [dt] if dt < t_end else [])
    dtheta, dmu = response.deviation(t)
    return SpinAxisPath(t, dtheta, dmu, dt, label=label)


@dataclass(frozen=True)
class ConstructionSnapshot:
    """The graphical construction drawn at a few instants, over the path it generates.

    Attributes
    ----------
    construction : GraphicalConstruction
    traced : ndarray (complex)
        Generating point over ``[0, dt]`` (``dtheta + i dmu``, rad): the torqued arc.
    times : ndarray
        Instants (s) at which the rolling circle is drawn.
    rolling_centres, generating_points, contact_points : ndarray (complex)
        At ``times`` (rad).
    """

    construction: GraphicalConstruction
    traced: np.ndarray
    times: np.ndarray
    rolling_centres: np.ndarray
    generating_points: np.ndarray
    contact_points: np.ndarray

    def circle(self, centre: complex, radius: float, n: int = 361) -> np.ndarray:
        """Points of a circle (complex, rad) for drawing."""
        return centre + radius * np.exp(1j * np.linspace(0.0, 2.0 * np.pi, n))

    def plot(self, path, **kwargs):
        """Draw the construction over ``path`` (a :class:`SpinAxisPath`); returns the :class:`control.ControlPlot`.

        Keywords go to :func:`reactionboom.plots.coaxial.graphical_method_plot`."""
        from ..plots.coaxial import graphical_method_plot

        return graphical_method_plot(self, path, **kwargs)


def construction_data(
    response: SpinAxisResponse, *, snapshots: int = 3, points: int = 2001
) -> ConstructionSnapshot:
    """The construction of the torqued arc, its rolling circle drawn at ``snapshots`` times."""
    g = graphical_construction(response)
    if isinstance(snapshots, bool) or not isinstance(snapshots, int) or snapshots < 1:
        raise ParameterError(f"snapshots must be a positive integer, got {snapshots!r}")
    dt = response.duration
    t = np.linspace(0.0, dt, max(points, 2))
    times = np.linspace(0.0, dt, snapshots + 2)[1:-1]
    return ConstructionSnapshot(
        g, g.generating_point(t), times, g.rolling_centre(times), g.generating_point(times),
        g.contact_point(times),
    )


def spin_axis_cases_data(
    cases: Mapping[str, tuple[CoaxialCluster, float, float]], *, t_end: float | None = None
) -> list[SpinAxisPath]:
    """Paths of several cases, ``{label: (cluster, torque N m, duration s)}``, for one figure."""
    if not isinstance(cases, Mapping) or not cases:
        raise ParameterError("cases must be a non-empty mapping label -> (cluster, torque, dt)")
    out = []
    for label, spec in cases.items():
        try:
            cluster, torque, dt = spec
        except (TypeError, ValueError):
            raise ParameterError(
                f"cases[{label!r}] must be (cluster, torque, duration), got {spec!r}"
            ) from None
        out.append(spin_axis_path(linear_response(cluster, torque, dt), t_end, label=label))
    return out


@dataclass(frozen=True)
class ReactionTorqueHistory:
    """Reaction torques of the rest on the torqued body over a response (body axes).

    Attributes
    ----------
    time : ndarray
        t (s).
    applied : ndarray
        Applied torque ``T_x`` (N m).
    t_xr, t_yr : ndarray
        Reaction torques ``T_xR``, ``T_yR`` (N m).
    """

    time: np.ndarray
    applied: np.ndarray
    t_xr: np.ndarray
    t_yr: np.ndarray

    @property
    def magnitude(self) -> np.ndarray:
        """``sqrt(T_xR^2 + T_yR^2)`` (N m)."""
        return np.hypot(self.t_xr, self.t_yr)

    def plot(self, **kwargs):
        """Draw the applied and reaction torques; returns the :class:`control.ControlPlot`.

        Keywords go to :func:`reactionboom.plots.coaxial.reaction_torque_plot`."""
        from ..plots.coaxial import reaction_torque_plot

        return reaction_torque_plot(self, **kwargs)


def reaction_torque_data(
    response: SpinAxisResponse, t_end: float | None = None, *, points: int | None = None
) -> ReactionTorqueHistory:
    """:meth:`SpinAxisResponse.reaction_torque` sampled on the grid of :func:`spin_axis_path`."""
    t = spin_axis_path(response, t_end, points=points).time
    t_xr, t_yr = response.reaction_torque(t)
    return ReactionTorqueHistory(t, response.torque_body(t)[0], t_xr, t_yr)
