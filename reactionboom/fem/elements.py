"""Hermite cubic beam elements and the input checks of the finite-element referee.

Element mass, bending stiffness, its square-root (strain) factor and the geometric (initial-stress)
stiffness, on ``(v_a, psi_a, v_b, psi_b)`` (transverse displacement, m; section rotation, rad).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError

#: Gauss-Legendre points per element for the geometric stiffness: the tension is quadratic in
#: ``s`` and the slopes ``N'`` quadratic, so the integrand has degree 6 and 4 points are exact.
_GAUSS_POINTS = 4


# --- input checks -------------------------------------------------------------------------------
def check_count(name: str, value, *, allow_none: bool = False) -> int | None:
    if allow_none and value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        accepted = "None or a positive integer" if allow_none else "a positive integer"
        raise ParameterError(f"{name} must be {accepted}, got {value!r}")
    return int(value)


def check_choice(name: str, value, accepted: tuple[str, ...]) -> str:
    if not isinstance(value, str) or value not in accepted:
        options = ", ".join(repr(a) for a in accepted[:-1]) + f" or {accepted[-1]!r}"
        raise ParameterError(f"{name} must be {options}, got {value!r}")
    return value


def check_beta0(beta0) -> float:
    real = isinstance(beta0, int | float | np.integer | np.floating) and not isinstance(beta0, bool)
    if not real or not math.isfinite(beta0):
        raise ParameterError(f"beta0 must be a finite real angle (rad), got {beta0!r}")
    return float(beta0)


# --- element matrices ---------------------------------------------------------------------------
def element_mass(mass_per_length: float, length: float) -> np.ndarray:
    """Consistent mass matrix of a uniform Hermite cubic beam element.

    Parameters
    ----------
    mass_per_length : float
        Mass per unit length m (kg/m).
    length : float
        Element length l (m).

    Returns
    -------
    numpy.ndarray
        4x4 matrix on ``(v_a, psi_a, v_b, psi_b)`` (transverse displacement, m; rotation, rad):
        ``m l / 420 [[156, 22l, 54, -13l], [22l, 4l^2, 13l, -3l^2], [54, 13l, 156, -22l],
        [-13l, -3l^2, -22l, 4l^2]]`` (Przemieniecki, Theory of Matrix Structural Analysis, 1968).
    """
    h = length
    return (mass_per_length * h / 420.0) * np.array(
        [
            [156.0, 22.0 * h, 54.0, -13.0 * h],
            [22.0 * h, 4.0 * h * h, 13.0 * h, -3.0 * h * h],
            [54.0, 13.0 * h, 156.0, -22.0 * h],
            [-13.0 * h, -3.0 * h * h, -22.0 * h, 4.0 * h * h],
        ]
    )


def element_stiffness(bending_stiffness: float, length: float) -> np.ndarray:
    """Bending stiffness matrix of a uniform Hermite cubic (Euler-Bernoulli) beam element.

    Parameters
    ----------
    bending_stiffness : float
        EI (N m^2).
    length : float
        Element length l (m).

    Returns
    -------
    numpy.ndarray
        4x4 matrix on ``(v_a, psi_a, v_b, psi_b)``: ``EI / l^3 [[12, 6l, -12, 6l],
        [6l, 4l^2, -6l, 2l^2], [-12, -6l, 12, -6l], [6l, 2l^2, -6l, 4l^2]]`` (Przemieniecki).
    """
    h = length
    return (bending_stiffness / h**3) * np.array(
        [
            [12.0, 6.0 * h, -12.0, 6.0 * h],
            [6.0 * h, 4.0 * h * h, -6.0 * h, 2.0 * h * h],
            [-12.0, -6.0 * h, 12.0, -6.0 * h],
            [6.0 * h, 2.0 * h * h, -6.0 * h, 4.0 * h * h],
        ]
    )


def element_strain(bending_stiffness: float, length: float) -> np.ndarray:
    """Scaled strain matrix ``G_e`` of a Hermite element, with ``G_e^T G_e = element_stiffness``.

    Row 1 is ``sqrt(EI / l)`` times the relative rotation ``psi_b - psi_a``; row 2 is
    ``sqrt(12 EI / l)`` times ``(psi_a + psi_b) / 2 - (v_b - v_a) / l`` (mean section rotation less
    chord rotation).  Both vanish for a rigid motion; the element's strain energy is
    ``|G_e q_e|^2 / 2`` (units sqrt(J)).

    Parameters
    ----------
    bending_stiffness : float
        EI (N m^2).
    length : float
        Element length l (m).

    Returns
    -------
    numpy.ndarray
        2x4 matrix on ``(v_a, psi_a, v_b, psi_b)``.
    """
    h = length
    return np.array(
        [
            [0.0, -1.0, 0.0, 1.0],
            [math.sqrt(12.0) / h, math.sqrt(3.0), -math.sqrt(12.0) / h, math.sqrt(3.0)],
        ]
    ) * math.sqrt(bending_stiffness / h)



def gauss_points() -> tuple[np.ndarray, np.ndarray]:
    x, w = np.polynomial.legendre.leggauss(_GAUSS_POINTS)
    return (x + 1) / 2, w / 2


def hermite_slopes(xi: np.ndarray, length: float) -> np.ndarray:
    """``dN/dx`` of the Hermite cubics on ``(v_a, psi_a, v_b, psi_b)`` at ``xi = x / l``, (4, k)."""
    return np.array([
        6.0 * (xi * xi - xi) / length,
        1.0 - 4.0 * xi + 3.0 * xi * xi,
        6.0 * (xi - xi * xi) / length,
        3.0 * xi * xi - 2.0 * xi,
    ])


def element_geometric_stiffness(axial_force, length: float) -> np.ndarray:
    """Geometric (initial-stress) stiffness ``int_0^l P(x) N'(x) N'(x)^T dx`` of a Hermite element.

    Parameters
    ----------
    axial_force : callable or float
        Tension ``P(x)`` (N, positive in tension) at the element coordinate ``x`` in ``[0, l]``
        (vectorised), or a constant.
    length : float
        Element length l (m).

    Returns
    -------
    numpy.ndarray
        4x4 matrix on ``(v_a, psi_a, v_b, psi_b)``, by 4-point Gauss quadrature: exact for a
        tension polynomial of degree <= 3.  Constant ``P``: ``P / (30 l) [[36, 3l, -36, 3l],
        [3l, 4l^2, -3l, -l^2], [-36, -3l, 36, -3l], [3l, -l^2, -3l, 4l^2]]`` (Przemieniecki).
    """
    xi, w = gauss_points()
    force = axial_force(xi * length) if callable(axial_force) else axial_force
    weights = length * w * np.broadcast_to(np.asarray(force, dtype=float), xi.shape)
    slopes = hermite_slopes(xi, length)
    return (slopes * weights) @ slopes.T

