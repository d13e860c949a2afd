"""Coaxial, differentially spinning bodies: precession and nutation of an n-body cluster.

The source's second paper (only its abstract and nomenclature survive; docs/model.md, 'Coaxial
spinning bodies').  n axially symmetric bodies share one axis, each spinning at its own constant rate,
moving together transversely; a torque about the ``x`` axis of one of them (the *torqued* body)
acts for a duration ``dt``.  Linearised, the spin axis traces an epicycloid (or hypocycloid):
nutation at ``H / A`` combined with the motion forced by the torque, which turns with the torqued
body.  This module stands beside the boom model and does not depend on it.

The derivations, conventions and signs are in the docstrings of the private modules:
``_cluster`` (bodies, rates), ``_linear`` (equations, closed form, reaction torques),
``_graphical`` (rolling circles), ``_nonlinear`` (referee).

Public API
----------
Bodies and clusters
    :class:`SpinningBody`, :class:`CoaxialCluster`, :func:`example_clusters`
Linear models (python-control, named signals)
    :func:`body_frame_model` (``T_x, T_y -> w_x, w_y``), :func:`inertial_model`
    (``T_X, T_Y -> dtheta, dmu``), :func:`simulate_linear`
Closed-form response
    :func:`linear_response` -> :class:`SpinAxisResponse` (deviation, rates, reaction torques,
    nutation circle, largest deviation, ``linear_valid`` against :data:`LINEAR_VALIDITY_DEG`),
    :class:`SpinAxisPath`, :func:`default_t_end`
Graphical method
    :func:`graphical_construction` -> :class:`GraphicalConstruction`
Nonlinear referee
    :func:`simulate_nonlinear` -> :class:`NonlinearResponse`, :func:`linearisation_error` ->
    :class:`LinearisationError`
Plot data (drawn by :mod:`reactionboom.plots.coaxial`)
    :func:`spin_axis_path`, :func:`construction_data`, :func:`spin_axis_cases_data`,
    :func:`reaction_torque_data`
"""

from __future__ import annotations

from ._cluster import CoaxialCluster, SpinningBody, example_clusters
from ._data import (
    ConstructionSnapshot,
    ReactionTorqueHistory,
    construction_data,
    reaction_torque_data,
    spin_axis_cases_data,
    spin_axis_path,
)
from ._graphical import GraphicalConstruction, graphical_construction
from ._linear import (
    LINEAR_VALIDITY_DEG,
    SpinAxisPath,
    SpinAxisResponse,
    body_frame_model,
    default_points,
    default_t_end,
    inertial_model,
    linear_response,
    simulate_linear,
)
from ._nonlinear import (
    LinearisationError,
    NonlinearResponse,
    linearisation_error,
    simulate_nonlinear,
)

__all__ = [
    "LINEAR_VALIDITY_DEG",
    "CoaxialCluster",
    "ConstructionSnapshot",
    "GraphicalConstruction",
    "LinearisationError",
    "NonlinearResponse",
    "ReactionTorqueHistory",
    "SpinAxisPath",
    "SpinAxisResponse",
    "SpinningBody",
    "body_frame_model",
    "construction_data",
    "default_points",
    "default_t_end",
    "example_clusters",
    "graphical_construction",
    "inertial_model",
    "linear_response",
    "linearisation_error",
    "reaction_torque_data",
    "simulate_linear",
    "simulate_nonlinear",
    "spin_axis_cases_data",
    "spin_axis_path",
]
