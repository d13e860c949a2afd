"""Finite-element reference model of the reaction-boom satellite (the independent referee).

Every natural frequency the assumed-modes model reports is checked against this module, so it is
written from first principles and shares nothing with the modal formulation (no mode shapes, no
frequency equations): the boom is a chain of Euler-Bernoulli Hermite cubic elements with consistent
mass, the vehicle a rigid body, the tip a point mass.  numpy and scipy only (DESIGN.md section 3).

Model
-----
Planar, linear, in free space (no orbit, no gravity gradient, no damping); :func:`orbit_frequencies`
adds the circular orbit (section *Orbit* below).

* Vehicle frame: ``x`` across the boom, ``z`` along the boom's nominal direction; positive angles
  rotate ``+z`` toward ``+x``, so a direction at angle ``phi`` is ``(sin phi, cos phi)`` in
  ``(x, z)`` and a small rotation ``theta`` moves the point ``r = (x, z)`` by ``theta (z, -x)``.
* Degrees of freedom (the *root parameters* first, then the boom nodes ``1..n``):
  the vehicle's mass-centre translations ``ux``, ``uz`` (m) and rotation ``theta`` (rad); gimbal
  free only, the boom's root section rotation ``psi0`` (rad); then per node the transverse
  displacement ``v_i`` (m) and section rotation ``psi_i`` (rad).  Transverse displacements are
  measured normal to the undeformed boom, positive along ``e_t = (cos beta0, -sin beta0)`` (the
  direction of increasing angle); the boom leaves the joint along ``e_a = (sin beta0, cos beta0)``;
  node ``i`` sits at arc length ``s_i = i L / n`` from the joint.
* The joint (a pin at ``g = (g1, g2)`` = ``config.vehicle.gimbal_offset`` from the vehicle's mass
  centre) moves with the vehicle: ``d = (ux + theta g2, uz - theta g1)``.  The root node's
  transverse displacement is ``v_0 = e_t . d``.  The boom is axially inextensible: every boom point
  and the tip mass move axially by ``a = e_a . d`` (their axial mass ``m L + M_T`` is carried).
* Gimbal ``"free"``: ``psi0`` is independent (frictionless pin, zero gimbal torque): the resonances
  of gimbal rate over gimbal torque.  Gimbal ``"locked"``: ``psi0 = theta`` (the nominal angle
  ``beta0`` is the constant): the antiresonances.
* The vehicle's pitch inertia is about its own mass centre; the reaction-wheel rotor spins freely
  and is not part of it (``config.wheel``, ``config.orbit`` and ``config.damping`` are ignored).
* Fixed base (classical comparison): the joint is held, pinned (``v_0 = 0``, root parameter
  ``psi0``) or clamped (``v_0 = psi0 = 0``, no root parameter); the tip mass is kept.

Rigid-body modes
----------------
Never found with an eigenvalue threshold.  Their basis ``N_r`` is built analytically
(translations ``x`` and ``z``; the rigid rotation of the whole assembly about the vehicle's mass
centre; gimbal free, the rigid rotation of the boom about the joint; pinned, the rotation about the
pin), ``K N_r = 0`` is checked, and the flexible modes are solved on the M-orthogonal complement of
``span(N_r)``.

Solution method
---------------
Each element's bending energy is ``(EI / 2l) [(psi_b - psi_a)^2 + 12 ((psi_a + psi_b)/2 -
(v_b - v_a)/l)^2]``, a sum of two squares, so ``K = G^T G`` with ``G`` the (scaled) element
*strain* matrix (:func:`element_strain`; ``G^T G`` is checked against the assembled textbook
``K``).  Every configuration is ``q = N_r c + H y``, where ``H`` integrates the element strains
``y`` outward from a motionless root (:class:`StrainBasis`; ``G H = I`` is checked).  With ``P``
the M-orthogonal projector off ``span(N_r)`` and ``M = R^T R`` (banded Cholesky), the flexible
modes are the singular triplets of ``W = R P H``: ``omega_k = 1 / sigma_k``, mode shape
``P H y_k / sigma_k`` (momentum-free and mass-normalised).  This flexibility form computes every
frequency to about ``eps omega_k / omega_1`` relative (first mode ~1e-14), whereas the stiffness
form ``eigh(Z^T K Z, Z^T M Z)``, ``Z = null((M N_r)^T)``, loses ``eps omega_max^2 / omega^2`` on
the low modes (``omega_max`` grows as ``n^2``: ~1e-6 on the first mode at 320 elements) and the
form ``eigh(W^T W)`` loses ``eps (omega_k / omega_1)^2`` on the high ones.  ``H``, ``H^T``,
``P`` and ``R`` cost ``O(n)`` each; a few modes (``n_modes`` up to 40 and below a quarter of the
flexible ones) are found by Lanczos iteration, more by a dense SVD (``O(n^3)``).

Limits: linear (small motions about the undeformed state), planar, free space, axially
inextensible, Euler-Bernoulli (no shear deformation, no section rotary inertia), no geometric
stiffness or foreshortening, uniform boom, point tip mass without rotary inertia.

Orbit
-----
:func:`orbit_frequencies` (matrices: :func:`assemble_orbit`) linearises about the equilibrium with
the boom along the local vertical, on a circular orbit of rate ``w0 = config.orbit.rate``.

* Frame and signs.  The Hill frame rotates at ``w0``; the boom points *up* (to the zenith; the
  tidal field is even in the radial coordinate, so pointing down gives the same frequencies).
  Vehicle ``z`` = radial (up), ``x`` = along-track in the direction of flight; the orbit frame
  then turns ``+z`` toward ``+x``, a positive angle, so the vehicle's inertial rate is
  ``theta' + w0``.  The composite mass centre is the Hill frame's origin.
* A point mass at ``(x, z)`` from it: ``T = m/2 [(x' + w0 z)^2 + (z' - w0 x)^2]`` (dropping the
  orbital terms that cancel gravity's first order) and gravity plus centrifugal potential to
  second order ``-3/2 m w0^2 z^2`` (along-track the gravity gradient's ``+w0^2/2`` and the
  centrifugal ``-w0^2/2`` cancel), hence Hill / Clohessy-Wiltshire:
  ``m (x'' + 2 w0 z') = f_x``, ``m (z'' - 2 w0 x' - 3 w0^2 z) = f_z``.
* Coriolis.  The Lagrangian's ``w0 sum dm (x' dz - z' x)`` is ``q'^T C q`` with ``C`` skew;
  ``G = C - C^T = 2 C``.  The boom's radial motion is the axial DOF ``a`` (inextensible) and its
  along-track motion the transverse field, so ``C = w0 (b e_a^T - e_a b^T)`` with ``b`` the
  integrals of the shape functions times ``m`` (plus ``M_T`` at the tip); the vehicle adds
  ``2 w0 M_F`` between ``ux`` and ``uz``.  Its rotation adds ``w0 I theta'``, a total time
  derivative (no planar rigid-body Coriolis torque).
* Potential to second order.  Radial tidal stiffness ``-3 w0^2`` times the radial mass (every
  point moves radially by ``uz``); none along-track.  The first-order tidal load ``3 w0^2 r dm``
  (``r`` the equilibrium radial position) does work on the *second-order* radial displacements:
  the boom's foreshortening ``-1/2 int_0^s v'^2`` and the joint's ``-g2 theta^2 / 2`` as the
  vehicle turns.  Summed outboard this is ``1/2 int P v'^2 ds + 1/2 P(0) g2 theta^2`` with the
  tension ``P(s) = 3 w0^2 [m int_s^L r dt + M_T r(L)]`` (:func:`boom_tension`; quadratic in
  ``s``, concave, ``P(0) = -3 w0^2 M_F r_F > 0``, ``P(L) >= 0``).  The vehicle's own gravity
  gradient adds ``3/2 w0^2 (roll - yaw) theta^2``.  ``K = K_bending + K_geometric +
  (P(0) g2 + 3 w0^2 (roll - yaw)) e_theta e_theta^T - 3 w0^2 M_radial``; the element geometric
  stiffness ``int P N' N'^T`` by 4-point Gauss (exact: degree 6).
* Exactness of the radial equilibrium needs ``g1 = 0`` (the tension passes through the
  vehicle's mass centre) and ``beta0 = 0``; otherwise :class:`ParameterError`.
* The mass centre's motion is removed structurally: ``K N_t`` and ``G N_t`` lie in
  ``span(M N_t)`` (checked), so the mass centre obeys Hill's equations on its own (modes 0, 0
  -- the along-track drift, a Jordan pair -- and ``w0``, the epicycle) and the subspace of
  motionless mass centre, ``q = J u``, ``J = P_t [N_rot, H]`` (``P_t`` the M-orthogonal
  projector off ``N_t``), is invariant.  On it nothing moves radially (``uz = 0``), so the
  Coriolis matrix vanishes identically, ``J^T G J = 0`` (checked): the in-plane librations and
  flexible modes of this equilibrium are those of a symmetric, non-gyroscopic problem, and it
  is stable exactly when the reduced stiffness is positive definite (else ParameterError).
* The librations are the lowest ``n_rot`` frequencies, ``n_rot`` the number of free-space
  rigid rotations (2 free, 1 locked), by count, never by a threshold.  The orbital stiffness
  ``E`` is positive semidefinite (``P >= 0``) when ``k_theta = P(0) g2 + 3 w0^2 (roll - yaw)
  >= 0`` (with the gimbal free it must be, or the vehicle alone is unstable); then by
  Rayleigh's monotonicity flexible frequency ``k`` is at least its free-space value, and the
  librations lie below ``sqrt(max Rayleigh quotient on the rotations)``.  When the two ranges
  overlap (the nominal locked satellite at ``w0 = 1e-2``) the libration and the first flexible
  mode mix and the split is a convention.  For high modes the tension shifts every frequency by
  about the same amount, ``P_mean / (2 sqrt(m EI))`` (``omega^2 = (EI k^4 + P k^2) / m``).
* Solution.  With ``K_u = F^T F`` on the coordinates ``u = (c, y)`` (rotation amplitudes and
  element strains) the first-order system in energy coordinates is skew with eigenvalues
  ``+-i / sigma(T)``, ``T = R J F^{-1}`` (purely imaginary by construction); the tension energy
  is summed from slopes built from the strains (``|S u|^2``), never from differenced nodal
  displacements.  Each frequency is then refined by its Rayleigh quotient, every energy summed
  from its parts: ``1 / sigma`` alone carries the SVD's ``eps |T|`` (relative
  ``eps omega / omega_libration``: 1e-11 on the first free mode at geosynchronous rate), the
  quotient ~1e-15.
* Convergence (nominal satellite with ``g1 = 0``, geosynchronous and 1e-2 rad/s alike): worst
  relative error of the first 8 free and 8 locked flexible frequencies against the h^4
  extrapolation of the 640- and 1280-element meshes: 40 elements 1.1e-4, 80 6.7e-6, 160
  4.2e-7, 320 2.6e-8, 640 1.7e-9 (first 4: 1.0e-10), observed order 4.00.  A libration well
  below the flexible modes is a near-rigid motion, exact for Hermite elements (geosynchronous:
  2e-15 from 10 elements on; 1e-2 rad/s, free: 4e-12 at 10, 1e-15 at 80); at 1e-2 rad/s the
  locked libration mixes with the first locked mode and converges as h^4 (7.4e-13 at 640).
  :data:`DEFAULT_ORBIT_ELEMENTS` = 640, as the free-space default; cost with ``n_modes=8``
  ~0.7-1 s for both conditions single-threaded (dense Cholesky of ``K_u``, O(N^3), and
  Lanczos), all modes ~3 s, 1280 elements ~6 s.

Limits of the orbit model: in-plane only, circular orbit, Hill's (second-order) tidal field,
radial equilibrium only, inextensible boom (no axial vibration), the limits above.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from scipy import linalg, sparse
from scipy.sparse.linalg import ArpackNoConvergence, LinearOperator, eigsh
from scipy.sparse.linalg import norm as sparse_norm

from .errors import ParameterError
from .params import Config

#: Default number of boom elements, from ``benchmarks/fem_mesh_convergence.py`` (nominal satellite).
#: Hermite elements converge as ``h^4`` (observed order 4.00) and the flexibility-form solution
#: adds only ~1e-14 of round-off, so the mesh alone sets the accuracy.  Worst relative error of
#: the first 8 free and 8 locked frequencies against the h^4 extrapolation of the 640- and
#: 1280-element meshes: 160 elements 4.2e-7, 320 elements 2.6e-8, 640 elements 1.7e-9 (first 4
#: of both: 1.0e-10); exactly 1e-9 on all 8 would take ~730.  640 is the smallest mesh of the
#: benchmark's sequence at the ~1e-9 target.  Cost: up to 40 modes (``n_modes``, Lanczos)
#: 0.03-0.2 s for both gimbal conditions; all 1280 flexible modes per condition
#: (``n_modes=None``, dense SVD, O(n^3)) ~1.8 s with single-threaded BLAS (0.15 s at 320).
DEFAULT_ELEMENTS = 640

#: Accepted joint conditions of :func:`assemble` and :func:`system_frequencies`.
GIMBAL_CONDITIONS = ("free", "locked")
#: Accepted root conditions of :func:`fixed_base_frequencies`.
FIXED_BASE_CONDITIONS = ("pinned-free", "clamped-free")
#: All four conditions (:func:`natural_modes`, :func:`strain_coordinates`).
CONDITIONS = GIMBAL_CONDITIONS + FIXED_BASE_CONDITIONS

# Consistency checks of the reduction (round-off only; a failure is a bug, not bad input).
_NULL_TOLERANCE = 1e-10  # |K N_r| / (|K| |N_r|)
_FACTOR_TOLERANCE = 1e-12  # |G^T G - K| / |K|
_INVERSE_TOLERANCE = 1e-8  # |G H y - y| / |y| on random strains
# Lanczos iteration for at most this many modes (and a quarter of the flexible ones); beyond it
# ARPACK's restarts cost more than the dense SVD (measured at 640 elements).
_LANCZOS_MAX_MODES = 40


@dataclass(frozen=True)
class FEFrequencies:
    """Flexible natural frequencies of the whole satellite from :func:`system_frequencies`.

    Attributes
    ----------
    free : numpy.ndarray
        Flexible natural frequencies (rad/s), ascending, gimbal free (resonances of gimbal rate
        over gimbal torque).
    locked : numpy.ndarray
        Flexible natural frequencies (rad/s), ascending, gimbal locked (antiresonances).
    n_rigid_free : int
        Number of rigid-body modes removed structurally, gimbal free (4).
    n_rigid_locked : int
        Number of rigid-body modes removed structurally, gimbal locked (3).
    n_elements : int
        Number of boom elements used.
    """

    free: np.ndarray
    locked: np.ndarray
    n_rigid_free: int
    n_rigid_locked: int
    n_elements: int


class FEModel(NamedTuple):
    """Assembled matrices (unpacks as ``M, K, rigid_basis, dof_names``).

    Attributes
    ----------
    mass : numpy.ndarray
        Mass matrix M (kg, kg m or kg m^2 by DOF kind), symmetric positive definite.
    stiffness : numpy.ndarray
        Stiffness matrix K (N/m, N or N m by DOF kind), symmetric positive semidefinite.
    rigid_basis : numpy.ndarray
        Columns spanning the null space of K, built analytically, shape ``(n_dof, n_rigid)``.
    dof_names : tuple of str
        Name of each degree of freedom (``"ux"``, ``"uz"``, ``"theta"``, ``"psi0"``, ``"v1"``,
        ``"psi1"``, ...).
    """

    mass: np.ndarray
    stiffness: np.ndarray
    rigid_basis: np.ndarray
    dof_names: tuple[str, ...]


# --- input checks -------------------------------------------------------------------------------
def _check_count(name: str, value, *, allow_none: bool = False) -> int | None:
    if allow_none and value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        accepted = "None or a positive integer" if allow_none else "a positive integer"
        raise ParameterError(f"{name} must be {accepted}, got {value!r}")
    return int(value)


def _check_choice(name: str, value, accepted: tuple[str, ...]) -> str:
    if not isinstance(value, str) or value not in accepted:
        options = ", ".join(repr(a) for a in accepted[:-1]) + f" or {accepted[-1]!r}"
        raise ParameterError(f"{name} must be {options}, got {value!r}")
    return value


def _check_beta0(beta0) -> float:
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


# --- strain coordinates -------------------------------------------------------------------------
def _reverse_cumsum(a: np.ndarray) -> np.ndarray:
    return np.cumsum(a[::-1], axis=0)[::-1]


@dataclass(frozen=True)
class StrainBasis:
    """The map ``H`` from element strains ``y`` to the configuration with a motionless root.

    ``H y`` has zero root parameters and boom nodes obtained by integrating the strains of
    :func:`element_strain` outward from ``v_0 = psi_0 = 0``:
    ``psi_{e+1} = psi_e + k1_e`` and ``v_{e+1} = v_e + l (psi_e + k1_e / 2 - k2_e)``, with
    ``k1_e = y_{2e} / sqrt(EI / l)`` and ``k2_e = y_{2e+1} / sqrt(12 EI / l)``.  Then ``G H = I``
    and every configuration is ``N_r c + H y``.

    Attributes
    ----------
    n_root : int
        Number of root parameters (leading DOFs, zero in ``H y``).
    n_elements : int
        Number of boom elements n.
    element_length : float
        l (m).
    bending_stiffness : float
        EI (N m^2).
    """

    n_root: int
    n_elements: int
    element_length: float
    bending_stiffness: float

    @property
    def n_dof(self) -> int:
        """Number of DOFs of the model, ``n_root + 2 n``."""
        return self.n_root + 2 * self.n_elements

    def _scales(self) -> tuple[float, float]:
        flexibility = self.element_length / self.bending_stiffness
        return math.sqrt(flexibility), math.sqrt(flexibility / 12.0)

    def apply(self, y: np.ndarray) -> np.ndarray:
        """``H y`` for strains ``y`` of shape ``(2n,)`` or ``(2n, p)``; result ``(n_dof, ...)``."""
        y = np.asarray(y, dtype=float)
        c1, c2 = self._scales()
        h = self.element_length
        k1, k2 = c1 * y[0::2], c2 * y[1::2]
        psi = np.cumsum(k1, axis=0)  # psi at nodes 1..n
        psi_start = np.concatenate([np.zeros_like(psi[:1]), psi[:-1]])  # psi at nodes 0..n-1
        v = np.cumsum(h * (psi_start + 0.5 * k1 - k2), axis=0)
        x = np.zeros((self.n_dof, *y.shape[1:]))
        x[self.n_root :: 2] = v
        x[self.n_root + 1 :: 2] = psi
        return x

    def adjoint(self, x: np.ndarray) -> np.ndarray:
        """``H^T x`` for ``x`` of shape ``(n_dof,)`` or ``(n_dof, p)``; result ``(2n, ...)``."""
        x = np.asarray(x, dtype=float)
        c1, c2 = self._scales()
        h = self.element_length
        sum_v = _reverse_cumsum(x[self.n_root :: 2])  # sum over nodes j > e of x_v
        moment_v = h * _reverse_cumsum(sum_v)  # sum over j > e of (s_j - s_e) x_v
        y = np.empty((2 * self.n_elements, *x.shape[1:]))
        y[0::2] = c1 * (_reverse_cumsum(x[self.n_root + 1 :: 2]) + moment_v - 0.5 * h * sum_v)
        y[1::2] = -h * c2 * sum_v
        return y

    def matrix(self) -> np.ndarray:
        """``H`` as a dense ``(n_dof, 2n)`` array."""
        return self.apply(np.eye(2 * self.n_elements))


@dataclass(frozen=True)
class StrainCoordinates:
    """Strain matrix ``G`` (``K = G^T G``) and its right inverse ``H`` of one model.

    Attributes
    ----------
    strain_matrix : scipy.sparse.csr_matrix
        ``G``, shape ``(2n, n_dof)``: the scaled element strains of the configuration.
    basis : StrainBasis
        ``H``, with ``G H = I``.
    """

    strain_matrix: sparse.csr_matrix
    basis: StrainBasis


# --- assembly -----------------------------------------------------------------------------------
def node_positions(config, n_elements: int) -> np.ndarray:
    """Arc lengths ``s_i = i L / n`` (m) of the boom nodes ``0..n`` from the joint."""
    n = _check_count("n_elements", n_elements)
    return np.linspace(0.0, config.boom.length, n + 1)


def _assemble_elements(n: int, element: np.ndarray) -> sparse.csr_matrix:
    """Chain assembly of one element matrix on the nodal DOFs ``(v_0, psi_0, ..., v_n, psi_n)``.

    Element ``e`` acts on columns ``2e .. 2e+3``; a 4x4 matrix (mass, stiffness) is added on rows
    ``2e .. 2e+3`` (overlapping at the shared node), a 2x4 strain matrix fills rows ``2e, 2e+1``.
    ``element`` is one matrix for every element, or a stack ``(n, rows, 4)`` of one per element.
    """
    n_rows = element.shape[-2]
    start = 2 * np.arange(n)[:, None, None]
    rows = np.broadcast_to(start + np.arange(n_rows)[None, :, None], (n, n_rows, 4))
    cols = np.broadcast_to(start + np.arange(4)[None, None, :], (n, n_rows, 4))
    data = np.broadcast_to(element, (n, n_rows, 4))
    shape = (2 * n + n_rows - 2, 2 * (n + 1))
    return sparse.coo_matrix((data.ravel(), (rows.ravel(), cols.ravel())), shape=shape).tocsr()


def _root_map(config, condition: str, beta0: float) -> tuple[np.ndarray, tuple[str, ...]]:
    """Rows ``(a, v_0, psi_0)`` as linear functions of the root parameters, and their names."""
    g1, g2 = config.vehicle.gimbal_offset
    sb, cb = math.sin(beta0), math.cos(beta0)
    joint = np.array(
        [[sb, cb, sb * g2 - cb * g1], [cb, -sb, cb * g2 + sb * g1]]
    )  # (a, v_0) = (e_a . d, e_t . d), d = (ux + theta g2, uz - theta g1)
    if condition == "free":
        return np.vstack([np.hstack([joint, np.zeros((2, 1))]), [0, 0, 0, 1]]), (
            "ux", "uz", "theta", "psi0")
    if condition == "locked":
        return np.vstack([joint, [0, 0, 1]]), ("ux", "uz", "theta")
    if condition == "pinned-free":
        return np.array([[0.0], [0.0], [1.0]]), ("psi0",)
    return np.zeros((3, 0)), ()


def _transformation(root: np.ndarray, n: int) -> sparse.csr_matrix:
    """``T`` with ``(a, v_0, psi_0, v_1, ..., psi_n) = T q``."""
    return sparse.block_diag([sparse.csr_matrix(root), sparse.identity(2 * n)], format="csr")


def _rigid_basis(config, condition: str, n: int, beta0: float) -> np.ndarray:
    """Analytical null space of K (columns) in the model's DOFs: the boom moves as a rigid line.

    A rigid mode moves the boom nodes by ``v_i = v_0 + psi s_i``, ``psi_i = psi`` (no bending).
    Translation along ``x``: ``v_0 = e_t . (1, 0) = cos beta0``; along ``z``: ``-sin beta0``;
    rotation of the whole assembly about the vehicle's mass centre (``theta = psi = 1``):
    ``v_0 = e_t . (g2, -g1)``; gimbal free, rotation of the boom about the joint (``psi0 = 1``).
    """
    g1, g2 = config.vehicle.gimbal_offset
    sb, cb = math.sin(beta0), math.cos(beta0)
    s = node_positions(config, n)[1:]
    # (root parameters, v_0, psi) of each rigid mode
    if condition == "free":  # root parameters (ux, uz, theta, psi0)
        modes = [((1, 0, 0, 0), cb, 0), ((0, 1, 0, 0), -sb, 0),
                 ((0, 0, 1, 1), cb * g2 + sb * g1, 1), ((0, 0, 0, 1), 0, 1)]
    elif condition == "locked":  # (ux, uz, theta), psi0 = theta
        modes = [((1, 0, 0), cb, 0), ((0, 1, 0), -sb, 0), ((0, 0, 1), cb * g2 + sb * g1, 1)]
    elif condition == "pinned-free":  # (psi0,): rotation about the pin
        modes = [((1,), 0, 1)]
    else:
        return np.zeros((2 * n, 0))
    columns = []
    for root, v0, psi in modes:
        nodes = np.column_stack([v0 + psi * s, np.full(n, float(psi))]).ravel()
        columns.append(np.concatenate([np.asarray(root, float), nodes]))
    return np.column_stack(columns)


def _model(config, condition: str, n: int, beta0: float) -> tuple[FEModel, StrainCoordinates]:
    """The model with sparse (CSR) mass and stiffness, and its strain coordinates."""
    if not isinstance(config, Config):
        raise ParameterError(f"config must be a reactionboom.params.Config, got {type(config).__name__}")
    boom, tip = config.boom, config.tip
    h = boom.length / n
    root, root_names = _root_map(config, condition, beta0)
    t = _transformation(root, n)
    transverse_mass = _assemble_elements(n, element_mass(boom.mass_per_length, h)).tolil()
    transverse_mass[2 * n, 2 * n] += tip.mass
    axial_mass = sparse.csr_matrix(([boom.mass + tip.mass], ([0], [0])), shape=(1, 1))
    full_mass = sparse.block_diag([axial_mass, transverse_mass.tocsr()], format="csr")
    bending = _assemble_elements(n, element_stiffness(boom.EI, h))
    full_stiffness = sparse.block_diag([sparse.csr_matrix((1, 1)), bending], format="csr")
    mass = (t.T @ full_mass @ t).tolil()
    if condition in GIMBAL_CONDITIONS:
        v = config.vehicle
        for k, value in enumerate((v.mass, v.mass, v.pitch_inertia)):
            mass[k, k] += value
    stiffness = t.T @ full_stiffness @ t
    strains = _assemble_elements(n, element_strain(boom.EI, h))
    strain = sparse.hstack([sparse.csr_matrix((2 * n, 1)), strains], format="csr") @ t
    names = root_names + tuple(f"{k}{i}" for i in range(1, n + 1) for k in ("v", "psi"))
    model = FEModel(
        _symmetric(mass.tocsr()), _symmetric(stiffness.tocsr()),
        _rigid_basis(config, condition, n, beta0), names,
    )
    return model, StrainCoordinates(strain.tocsr(), StrainBasis(len(root_names), n, h, boom.EI))


def _symmetric(a):
    return 0.5 * (a + a.T)


def _dense(model: FEModel) -> FEModel:
    return model._replace(mass=model.mass.toarray(), stiffness=model.stiffness.toarray())


def assemble(config, *, n_elements: int, gimbal: str, beta0: float = 0.0) -> FEModel:
    """Mass and stiffness matrices of the whole satellite (vehicle + boom elements + tip mass).

    Parameters
    ----------
    config : reactionboom.params.Config
        The satellite; ``config.wheel``, ``config.orbit`` and ``config.damping`` are not used.
    n_elements : int
        Number of equal boom elements (positive).
    gimbal : {"free", "locked"}
        Joint condition: frictionless pin, or root rotation tied to the vehicle rotation.
    beta0 : float, optional
        Nominal boom angle from the vehicle's ``+z`` axis (rad), positive toward ``+x``.

    Returns
    -------
    FEModel
        ``(M, K, rigid_basis, dof_names)`` as dense arrays; DOFs as in the module docstring.
    """
    n = _check_count("n_elements", n_elements)
    gimbal = _check_choice("gimbal", gimbal, GIMBAL_CONDITIONS)
    return _dense(_model(config, gimbal, n, _check_beta0(beta0))[0])


def assemble_fixed_base(config, bc: str, *, n_elements: int) -> FEModel:
    """Matrices of the boom with its tip mass on a fixed root.

    Parameters
    ----------
    config : reactionboom.params.Config
        The satellite (only the boom and the tip mass are used).
    bc : {"pinned-free", "clamped-free"}
        Root condition: ``v_0 = 0`` (rotation ``psi0`` free: one rigid mode, the rotation about the
        pin) or ``v_0 = psi0 = 0`` (no rigid mode).
    n_elements : int
        Number of equal boom elements.

    Returns
    -------
    FEModel
        Dense arrays; DOFs ``("psi0", "v1", "psi1", ...)`` pinned, ``("v1", "psi1", ...)`` clamped.
    """
    n = _check_count("n_elements", n_elements)
    bc = _check_choice("bc", bc, FIXED_BASE_CONDITIONS)
    return _dense(_model(config, bc, n, 0.0)[0])


def strain_coordinates(
    config, *, n_elements: int, condition: str, beta0: float = 0.0
) -> StrainCoordinates:
    """``G`` and ``H`` of the model :func:`assemble` (or :func:`assemble_fixed_base`) builds.

    Parameters
    ----------
    config : reactionboom.params.Config
        The satellite.
    n_elements : int
        Number of boom elements.
    condition : {"free", "locked", "pinned-free", "clamped-free"}
        Gimbal condition or fixed-base root condition.
    beta0 : float, optional
        Nominal boom angle (rad); ignored on a fixed base.
    """
    n = _check_count("n_elements", n_elements)
    condition = _check_choice("condition", condition, CONDITIONS)
    return _model(config, condition, n, _check_beta0(beta0))[1]


# --- the eigenproblem ---------------------------------------------------------------------------
def _norm(a) -> float:
    return float(sparse_norm(a) if sparse.issparse(a) else np.linalg.norm(a))


def check_rigid_basis(stiffness, rigid_basis: np.ndarray) -> float:
    """Return ``|K N_r| / (|K| |N_r|)`` (Frobenius norms) after checking it is round-off.

    Parameters
    ----------
    stiffness : numpy.ndarray or scipy.sparse matrix
        K.
    rigid_basis : numpy.ndarray
        ``N_r`` (columns).

    Raises
    ------
    RuntimeError
        If ``K N_r`` is not zero to round-off (the analytical rigid basis is wrong: a bug).
    """
    if rigid_basis.shape[1] == 0:
        return 0.0
    residual = _norm(stiffness @ rigid_basis) / (_norm(stiffness) * _norm(rigid_basis))
    if not residual < _NULL_TOLERANCE:
        raise RuntimeError(f"K @ rigid_basis is not zero: relative residual {residual:.3e}")
    return residual


def _check_reduction(stiffness, rigid: np.ndarray, coords: StrainCoordinates) -> None:
    """Check that ``q = N_r c + H y`` parametrises every configuration and ``K = G^T G``."""
    g, basis = coords.strain_matrix, coords.basis
    check_rigid_basis(stiffness, rigid)
    n_dof, n_strain = stiffness.shape[0], g.shape[0]
    if g.shape[1] != n_dof or basis.n_dof != n_dof or rigid.shape[1] != n_dof - n_strain:
        raise RuntimeError(
            f"{rigid.shape[1]} rigid modes and {n_strain} strains do not make {n_dof} DOFs"
        )
    factor_error = _norm(g.T @ g - stiffness) / _norm(stiffness)
    if not factor_error < _FACTOR_TOLERANCE:
        raise RuntimeError(f"G^T G differs from K: relative error {factor_error:.3e}")
    probe = np.random.default_rng(1).standard_normal((n_strain, 3))  # G H = I on random strains
    inverse_error = _norm(g @ basis.apply(probe) - probe) / _norm(probe)
    if not inverse_error < _INVERSE_TOLERANCE:
        raise RuntimeError(f"G H differs from the identity: relative error {inverse_error:.3e}")


def _banded_cholesky(mass) -> sparse.csr_matrix:
    """Upper triangular ``R`` with ``R^T R = M`` for the banded, positive definite ``M``."""
    mass = sparse.csr_matrix(mass)
    rows, cols = mass.nonzero()
    width = int(np.max(np.abs(rows - cols))) if rows.size else 0
    size = mass.shape[0]
    band = np.zeros((width + 1, size))
    for offset in range(width + 1):
        band[width - offset, offset:] = mass.diagonal(offset)
    factor = linalg.cholesky_banded(band, lower=False)
    diagonals = [factor[width - offset, offset:] for offset in range(width + 1)]
    r = sparse.diags(diagonals, list(range(width + 1)), shape=(size, size), format="csr")
    if not _norm(r.T @ r - mass) < 1e-13 * _norm(mass):
        raise RuntimeError("banded Cholesky factor of M is inaccurate")
    return r


class _ReducedProblem:
    """``W = R P H``: strains to mass-weighted flexible configurations; ``omega = 1 / sigma(W)``.

    ``P = I - N_r (N_r^T M N_r)^{-1} N_r^T M`` is the M-orthogonal projector off the rigid modes
    and ``M = R^T R``, so ``|W y|^2`` is the kinetic-energy norm of the momentum-free
    configuration ``P H y`` whose strain energy is ``|y|^2 / 2``: the singular values of ``W`` are
    ``1 / omega``.  Working with ``W`` rather than ``S = W^T W`` keeps the error of every mode at
    about ``eps omega_k / omega_1`` relative (``eps (omega_k / omega_1)^2`` with ``S``, which
    would spoil the highest modes).
    """

    def __init__(self, mass, rigid: np.ndarray, basis: StrainBasis):
        mass = sparse.csr_matrix(mass)
        self.factor, self.rigid, self.basis = _banded_cholesky(mass), rigid, basis
        self.shape = (basis.n_dof, 2 * basis.n_elements)
        if rigid.shape[1]:
            self.mass_rigid = mass @ rigid
            self.chol = linalg.cho_factor(rigid.T @ self.mass_rigid)
            self.momentum = basis.adjoint(self.mass_rigid).T  # N_r^T M H

    def shapes(self, y: np.ndarray) -> np.ndarray:
        """``P H y``: the momentum-free configurations (columns) of strain vectors ``y``."""
        x = self.basis.apply(y)
        if self.rigid.shape[1]:
            x -= self.rigid @ linalg.cho_solve(self.chol, self.momentum @ y)
        return x

    def matvec(self, y: np.ndarray) -> np.ndarray:
        """``W y``."""
        return self.factor @ self.shapes(y)

    def rmatvec(self, u: np.ndarray) -> np.ndarray:
        """``W^T u = H^T P^T R^T u``."""
        z = self.factor.T @ u
        if self.rigid.shape[1]:
            z -= self.mass_rigid @ linalg.cho_solve(self.chol, self.rigid.T @ z)
        return self.basis.adjoint(z)

    def dense(self) -> np.ndarray:
        return self.matvec(np.eye(self.shape[1]))


def _largest_singular(problem: _ReducedProblem, n_modes: int | None, vectors: bool):
    """Largest singular values of W (descending) and their right singular vectors (or None).

    A few are found by Lanczos iteration on the symmetric ``[[0, W], [W^T, 0]]`` (eigenvalues
    ``+-sigma``; this keeps the square-root accuracy), more of them by a dense SVD.
    """
    rows, cols = problem.shape
    if n_modes is not None and n_modes <= _LANCZOS_MAX_MODES and n_modes < cols // 4:
        def augmented(z):
            return np.concatenate([problem.matvec(z[rows:]), problem.rmatvec(z[:rows])])

        operator = LinearOperator((rows + cols, rows + cols), matvec=augmented, dtype=float)
        start = np.random.default_rng(0).standard_normal(rows + cols)
        try:
            sigma, z = eigsh(operator, k=n_modes, which="LA", tol=0.0, v0=start)
        except ArpackNoConvergence:
            pass  # fall back on the dense SVD below
        else:
            order = np.argsort(sigma)[::-1]
            y = z[rows:, order]
            return sigma[order], (y / np.linalg.norm(y, axis=0) if vectors else None)
    if vectors:
        _, sigma, vt = linalg.svd(problem.dense(), full_matrices=False)
        return sigma[:n_modes], vt[:n_modes].T
    return linalg.svd(problem.dense(), compute_uv=False)[:n_modes], None


def _flexible_eigen(model: FEModel, coords: StrainCoordinates, n_modes: int | None, vectors: bool):
    _check_reduction(model.stiffness, model.rigid_basis, coords)
    n_flexible = coords.strain_matrix.shape[0]
    if n_modes is not None and n_modes > n_flexible:
        raise ParameterError(
            f"n_modes must be at most {n_flexible} (the flexible modes of this mesh), "
            f"got {n_modes!r}"
        )
    problem = _ReducedProblem(model.mass, model.rigid_basis, coords.basis)
    sigma, y = _largest_singular(problem, n_modes, vectors)
    if not sigma[-1] > 0:
        raise RuntimeError("the reduced flexibility matrix is not positive definite")
    omega = 1.0 / sigma
    return omega, (None if y is None else problem.shapes(y) * omega)  # |W y| = sigma: M-normalised


def flexible_frequencies(
    model: FEModel, coords: StrainCoordinates, *, n_modes: int | None = None
) -> np.ndarray:
    """Flexible natural frequencies (rad/s, ascending) on the M-orthogonal complement of ``N_r``.

    Parameters
    ----------
    model : FEModel
        ``(M, K, N_r, dof_names)``.
    coords : StrainCoordinates
        ``G`` and ``H`` of the same model (:func:`strain_coordinates`).
    n_modes : int or None, optional
        Number of lowest modes wanted (default: all ``n_dof - n_rigid``).
    """
    n_modes = _check_count("n_modes", n_modes, allow_none=True)
    return _flexible_eigen(model, coords, n_modes, False)[0]


def flexible_modes(
    model: FEModel, coords: StrainCoordinates, *, n_modes: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Flexible natural frequencies (rad/s, ascending) and mode shapes.

    Parameters
    ----------
    model, coords, n_modes
        As :func:`flexible_frequencies`.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        ``omega`` and the mode shapes as columns (DOFs of ``model``), mass-normalised
        (``Phi^T M Phi = I``) and M-orthogonal to the rigid basis (no linear or angular momentum).
        The low modes' shapes are accurate to round-off; the highest, closely spaced in
        ``1 / omega``, have a normwise backward error up to ~1e-9.
    """
    return _flexible_eigen(model, coords, _check_count("n_modes", n_modes, allow_none=True), True)


def natural_modes(
    config, condition: str, *, n_elements: int = DEFAULT_ELEMENTS, n_modes: int | None = None,
    beta0: float = 0.0,
) -> tuple[np.ndarray, np.ndarray, FEModel]:
    """Flexible frequencies (rad/s), mass-normalised mode shapes and the model, for one condition.

    Parameters
    ----------
    config : reactionboom.params.Config
        The satellite.
    condition : {"free", "locked", "pinned-free", "clamped-free"}
        Gimbal condition of the whole satellite, or fixed-base root condition.
    n_elements : int, optional
        Number of boom elements (default :data:`DEFAULT_ELEMENTS`).
    n_modes : int or None, optional
        Number of lowest modes wanted (default: all).
    beta0 : float, optional
        Nominal boom angle (rad); ignored on a fixed base.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray, FEModel)
        ``omega`` (ascending), the mode shapes as columns (as :func:`flexible_modes`) and the
        model's dense ``(M, K, rigid_basis, dof_names)``.
    """
    n = _check_count("n_elements", n_elements)
    condition = _check_choice("condition", condition, CONDITIONS)
    model, coords = _model(config, condition, n, _check_beta0(beta0))
    omega, shapes = flexible_modes(model, coords, n_modes=n_modes)
    return omega, shapes, _dense(model)


def _frequencies(config, condition: str, n: int, n_modes: int | None, beta0: float):
    model, coords = _model(config, condition, n, beta0)
    return _flexible_eigen(model, coords, n_modes, False)[0], model.rigid_basis.shape[1]


def system_frequencies(
    config, *, n_elements: int = DEFAULT_ELEMENTS, n_modes: int | None = None, beta0: float = 0.0
) -> FEFrequencies:
    """Flexible natural frequencies of the whole satellite, gimbal free and gimbal locked.

    Parameters
    ----------
    config : reactionboom.params.Config
        The satellite.
    n_elements : int, optional
        Number of boom elements (default :data:`DEFAULT_ELEMENTS`).
    n_modes : int or None, optional
        Return only the first ``n_modes`` flexible frequencies of each condition (default: all).
    beta0 : float, optional
        Nominal boom angle from the vehicle's ``+z`` axis (rad).

    Returns
    -------
    FEFrequencies
        Frequencies in rad/s and the numbers of rigid modes removed (4 free, 3 locked).
    """
    n = _check_count("n_elements", n_elements)
    n_modes = _check_count("n_modes", n_modes, allow_none=True)
    beta0 = _check_beta0(beta0)
    free, n_free = _frequencies(config, "free", n, n_modes, beta0)
    locked, n_locked = _frequencies(config, "locked", n, n_modes, beta0)
    return FEFrequencies(free, locked, n_free, n_locked, n)


def fixed_base_frequencies(
    config, bc: str, *, n_elements: int = DEFAULT_ELEMENTS, n_modes: int | None = None
) -> np.ndarray:
    """Flexible natural frequencies (rad/s, ascending) of the boom with tip mass on a fixed root.

    Parameters
    ----------
    config : reactionboom.params.Config
        The satellite (only the boom and the tip mass are used).
    bc : {"pinned-free", "clamped-free"}
        Root condition.
    n_elements : int, optional
        Number of boom elements (default :data:`DEFAULT_ELEMENTS`).
    n_modes : int or None, optional
        Return only the first ``n_modes`` frequencies (default: all).

    Returns
    -------
    numpy.ndarray
        Flexible frequencies (rad/s); the pinned-free rigid rotation is removed structurally.
    """
    n = _check_count("n_elements", n_elements)
    bc = _check_choice("bc", bc, FIXED_BASE_CONDITIONS)
    n_modes = _check_count("n_modes", n_modes, allow_none=True)
    return _frequencies(config, bc, n, n_modes, 0.0)[0]


# --- the orbit: Hill frame, gravity gradient, tension -------------------------------------------
#: Default number of boom elements of :func:`orbit_frequencies`: 1.5e-9 worst on the first 8 free
#: and locked flexible frequencies, librations to round-off (module docstring, section Orbit).
DEFAULT_ORBIT_ELEMENTS = 640

#: Gauss-Legendre points per element for the geometric stiffness: the tension is quadratic in
#: ``s`` and the slopes ``N'`` quadratic, so the integrand has degree 6 and 4 points are exact.
_GAUSS_POINTS = 4
_DECOUPLING_TOLERANCE = 1e-12  # |P_t^T Y N_t| / (|Y| |N_t|), Y = K or G: the mass centre decouples
_CORIOLIS_TOLERANCE = 1e-12  # |J^T G J| entrywise against |G| |J_i| |J z|: no Coriolis coupling left
_REFINEMENT_SLACK = 1e3  # Rayleigh-quotient refinement may move 1/sigma by this many eps |T| / sigma


@dataclass(frozen=True)
class OrbitFrequencies:
    """Natural frequencies of the satellite on its circular orbit from :func:`orbit_frequencies`.

    Attributes
    ----------
    free : numpy.ndarray
        Flexible natural frequencies (rad/s), ascending, gimbal free.
    locked : numpy.ndarray
        Flexible natural frequencies (rad/s), ascending, gimbal locked.
    librations_free : numpy.ndarray
        The two gravity-gradient librations (rad/s), ascending, gimbal free (the vehicle's pitch
        and the boom's swing about the joint, coupled); empty with the orbit off.
    librations_locked : numpy.ndarray
        The one libration of the locked satellite (rad/s), shape ``(1,)``; empty with the orbit off.
    n_elements : int
        Number of boom elements used.
    """

    free: np.ndarray
    locked: np.ndarray
    librations_free: np.ndarray
    librations_locked: np.ndarray
    n_elements: int


class OrbitEquilibrium(NamedTuple):
    """The radial equilibrium of :func:`orbit_equilibrium` (boom pointing up, to the zenith).

    Attributes
    ----------
    rate : float
        Orbital rate omega_0 (rad/s).
    vehicle_radius : float
        Radial position of the vehicle's mass centre from the composite mass centre (m, <= 0).
    joint_radius : float
        Radial position of the gimbal joint, ``vehicle_radius + g2`` (m).
    root_tension : float
        Boom tension at the joint, ``P(0) = -3 omega_0^2 M_F vehicle_radius`` (N).
    pitch_stiffness : float
        Stiffness on the vehicle's rotation theta: ``P(0) g2 + 3 omega_0^2 (roll - yaw)`` (N m).
    """

    rate: float
    vehicle_radius: float
    joint_radius: float
    root_tension: float
    pitch_stiffness: float


class OrbitModel(NamedTuple):
    """Matrices of ``M q'' + G q' + K q = 0`` in the Hill frame (:func:`assemble_orbit`).

    Attributes
    ----------
    mass : numpy.ndarray
        M, as :func:`assemble` (the kinetic energy relative to the Hill frame).
    gyroscopic : numpy.ndarray
        G, skew-symmetric: the Coriolis coupling ``2 omega_0`` (radial x along-track momentum).
    stiffness : numpy.ndarray
        K = bending + geometric (tension) + gravity gradient on theta + tidal ``-3 omega_0^2`` on
        the radial motion; symmetric, indefinite (the radial tidal term).
    translation_basis : numpy.ndarray
        ``N_t``, shape ``(n_dof, 2)``: unit along-track and radial translations of the whole
        satellite (the composite mass centre's motion).
    rotation_basis : numpy.ndarray
        Rigid rotations (columns): of the assembly about the vehicle's mass centre, and with the
        gimbal free the boom's about the joint; rigid in free space, librations on the orbit.
    dof_names : tuple of str
        As :func:`assemble`; ``ux`` is along-track, ``uz`` radial (up).
    """

    mass: np.ndarray
    gyroscopic: np.ndarray
    stiffness: np.ndarray
    translation_basis: np.ndarray
    rotation_basis: np.ndarray
    dof_names: tuple[str, ...]


def _check_orbit(config, beta0) -> float:
    """The orbital rate, after checking that the radial equilibrium is exact (g1 = beta0 = 0)."""
    if not isinstance(config, Config):
        raise ParameterError(f"config must be a reactionboom.params.Config, got {type(config).__name__}")
    beta0 = _check_beta0(beta0)
    rate = config.orbit.rate
    if rate > 0:
        g1 = config.vehicle.gimbal_offset[0]
        if g1 != 0:
            raise ParameterError(
                f"vehicle.gimbal_offset[0] (g1) must be 0 with the orbit on (orbit.rate > 0), got "
                f"{g1!r} m: with the joint off the boom line through the vehicle's mass centre "
                "the boom's tension exerts a torque on the vehicle, so the equilibrium is not "
                "radial; a tilted equilibrium is not supported by the finite-element referee"
            )
        if beta0 != 0:
            raise ParameterError(
                f"beta0 must be 0 with the orbit on (orbit.rate > 0), got {beta0!r} rad: the "
                "equilibrium is then not radial; a tilted equilibrium is not supported by the "
                "finite-element referee"
            )
    return rate


def orbit_equilibrium(config) -> OrbitEquilibrium:
    """Radial equilibrium of the satellite: mass-centre positions, root tension, pitch stiffness.

    The boom points up (zenith); the radial coordinate is measured up from the composite mass
    centre (the origin of the Hill frame).  Raises :class:`ParameterError` as
    :func:`orbit_frequencies` for a non-radial equilibrium.
    """
    rate = _check_orbit(config, 0.0)
    boom, tip, vehicle = config.boom, config.tip, config.vehicle
    g2, length = vehicle.gimbal_offset[1], boom.length
    vehicle_radius = -(boom.mass * (g2 + length / 2) + tip.mass * (g2 + length)) / config.total_mass
    root_tension = -3.0 * rate**2 * vehicle.mass * vehicle_radius
    pitch_stiffness = root_tension * g2 + 3.0 * rate**2 * vehicle.roll_minus_yaw
    return OrbitEquilibrium(rate, vehicle_radius, vehicle_radius + g2, root_tension, pitch_stiffness)


def boom_tension(config, s) -> np.ndarray:
    """Steady boom tension ``P(s)`` (N) at arc length ``s`` (m) from the joint, on the orbit.

    ``P(s) = 3 omega_0^2 [m int_s^L r(t) dt + M_T r(L)]``, ``r(t) = joint_radius + t``: the tidal
    pull ``3 omega_0^2 r`` per unit mass on everything outboard of ``s``.  Quadratic in ``s``,
    concave, ``P(L) = 3 omega_0^2 M_T r(L)``; zero with the orbit off.
    """
    eq = orbit_equilibrium(config)
    boom, tip = config.boom, config.tip
    s = np.asarray(s, dtype=float)
    length, joint = boom.length, eq.joint_radius
    outboard = boom.mass_per_length * (joint * (length - s) + (length**2 - s**2) / 2)
    return 3.0 * eq.rate**2 * (outboard + tip.mass * (joint + length))


def _gauss() -> tuple[np.ndarray, np.ndarray]:
    x, w = np.polynomial.legendre.leggauss(_GAUSS_POINTS)
    return (x + 1) / 2, w / 2


def _hermite_slopes(xi: np.ndarray, length: float) -> np.ndarray:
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
    xi, w = _gauss()
    force = axial_force(xi * length) if callable(axial_force) else axial_force
    weights = length * w * np.broadcast_to(np.asarray(force, dtype=float), xi.shape)
    slopes = _hermite_slopes(xi, length)
    return (slopes * weights) @ slopes.T


def _orbit_model(config, gimbal: str, n: int):
    """Sparse ``M, G, K``, the orbital part ``E`` of K (tension + pitch), rigid basis, coords."""
    eq = orbit_equilibrium(config)
    rate, boom, tip, vehicle = eq.rate, config.boom, config.tip, config.vehicle
    model, coords = _model(config, gimbal, n, 0.0)
    h = boom.length / n
    t = _transformation(_root_map(config, gimbal, 0.0)[0], n)
    n_full = 2 * n + 3  # (a, v_0, psi_0, ..., v_n, psi_n)
    # tension: per-element geometric stiffness, 4-point Gauss on the quadratic P(s)
    xi, w = _gauss()
    tension = boom_tension(config, (np.arange(n)[:, None] + xi[None, :]) * h)  # (n, points)
    slopes = _hermite_slopes(xi, h)
    stack = h * np.einsum("ig,eg,jg->eij", slopes, tension * w, slopes)
    geometric = sparse.block_diag([sparse.csr_matrix((1, 1)), _assemble_elements(n, stack)])
    orbital = (t.T @ geometric @ t).tolil()
    orbital[2, 2] += eq.pitch_stiffness  # the joint's -g2 theta^2 / 2 drop + the vehicle's own
    orbital = _symmetric(orbital.tocsr())
    # tidal -3 w0^2 on the radial motion: the axial DOF a (boom + tip) and the vehicle's uz
    radial = sparse.csr_matrix(([boom.mass + tip.mass], ([0], [0])), shape=(n_full, n_full))
    radial = (t.T @ radial @ t).tolil()
    radial[1, 1] += vehicle.mass
    stiffness = _symmetric(model.stiffness + orbital - 3.0 * rate**2 * radial.tocsr())
    # Coriolis: L_G = w0 sum dm (x' dz - z' x); along-track x = the transverse field (integral of
    # the shape functions times m, plus the tip), radial dz = the axial DOF a
    first_moment = np.zeros(n_full)
    first_moment[1::2] = boom.mass_per_length * h  # v_i: h/2 from each side
    first_moment[[1, n_full - 2]] = boom.mass_per_length * h / 2
    first_moment[2] = boom.mass_per_length * h * h / 12  # psi_0; interior psi_i cancel
    first_moment[n_full - 1] = -boom.mass_per_length * h * h / 12  # psi_n
    first_moment[n_full - 2] += tip.mass
    column = sparse.csr_matrix((first_moment, (np.arange(n_full), np.zeros(n_full, int))),
                               shape=(n_full, n_full))  # first_moment e_a^T
    coriolis = rate * (column - column.T)
    gyroscopic = (2.0 * (t.T @ coriolis @ t)).tolil()
    gyroscopic[0, 1] += 2.0 * rate * vehicle.mass  # vehicle: ux along-track, uz radial
    gyroscopic[1, 0] -= 2.0 * rate * vehicle.mass
    gyroscopic = gyroscopic.tocsr()
    return model._replace(stiffness=stiffness), gyroscopic, orbital, coords


def assemble_orbit(config, *, n_elements: int, gimbal: str) -> OrbitModel:
    """Mass, gyroscopic and stiffness matrices of the satellite in the Hill frame.

    The whole linear system about the radial equilibrium, the composite mass centre's motion
    included (its in-plane Hill modes: along-track drift at 0, the epicycle at omega_0); DOFs as
    :func:`assemble` with ``beta0 = 0`` (module docstring, section Orbit).

    Parameters
    ----------
    config : reactionboom.params.Config
        The satellite; ``g1 = 0`` if the orbit is on.
    n_elements : int
        Number of equal boom elements.
    gimbal : {"free", "locked"}
        Joint condition.

    Returns
    -------
    OrbitModel
        Dense ``(M, G, K, N_t, N_rot, dof_names)``.
    """
    n = _check_count("n_elements", n_elements)
    gimbal = _check_choice("gimbal", gimbal, GIMBAL_CONDITIONS)
    _check_orbit(config, 0.0)
    model, gyroscopic, _, _ = _orbit_model(config, gimbal, n)
    rigid = model.rigid_basis
    return OrbitModel(model.mass.toarray(), gyroscopic.toarray(), model.stiffness.toarray(),
                      rigid[:, :2], rigid[:, 2:], model.dof_names)


def gyroscopic_eigenvalues(mass, gyroscopic, stiffness) -> np.ndarray:
    """Eigenvalues of ``M q'' + G q' + K q = 0`` from the dense first-order form (for checks).

    With ``M = L L^T`` and ``p = L^T q`` the system is ``p'' + L^-1 G L^-T p' + L^-1 K L^-T p = 0``,
    solved as ``z' = [[0, I], [-K_hat, -G_hat]] z`` by ``scipy.linalg.eigvals``.  O(n^3): coarse
    meshes only.  Returns the ``2 n_dof`` eigenvalues sorted by imaginary part.
    """
    mass, gyroscopic, stiffness = (np.asarray(a.toarray() if sparse.issparse(a) else a, float)
                                   for a in (mass, gyroscopic, stiffness))
    lower = linalg.cholesky(mass, lower=True)

    def congruence(a):
        return linalg.solve_triangular(lower, linalg.solve_triangular(lower, a, lower=True).T,
                                       lower=True).T

    size = mass.shape[0]
    first_order = np.block([[np.zeros((size, size)), np.eye(size)],
                            [-congruence(stiffness), -congruence(gyroscopic)]])
    eigenvalues = linalg.eigvals(first_order)
    return eigenvalues[np.argsort(eigenvalues.imag, kind="stable")]


class _OrbitProblem:
    """The orbit-on eigenproblem on the subspace of motionless composite mass centre.

    Coordinates ``u = (c, y)``: ``c`` the amplitudes of the rigid rotations ``N_rot``, ``y`` the
    element strains; the configuration is ``q = J u``, ``J = P_t [N_rot, H]``, with ``P_t`` the
    M-orthogonal projector off the translations ``N_t`` (it sets the composite mass centre's
    displacement to zero).  There the potential energy is ``(|y|^2 + |S u|^2 + k_theta theta^2)
    / 2``: bending ``|y|^2`` because ``G H = I``; the tension's ``int P v'^2`` as ``|S u|^2``, with
    ``S`` the slopes at the Gauss points weighted by ``sqrt(w l P)`` (the translations have none;
    the radial tidal term vanishes because ``J`` has no radial motion).  The slopes are summed
    from the strains and the rigid rotations' uniform slope, never differenced from nodal
    displacements (that loses ``n eps`` on a rigid rotation's tension energy).  The kinetic
    energy is ``|R J u'|^2 / 2`` and ``J^T G J = 0`` (checked).  With ``K_u = F^T F`` (dense
    Cholesky, ``N x N``) the first-order system in the energy coordinates ``(F u, R J u')`` is
    skew, ``[[0, B], [-B^T, 0]]``, ``B^{-1} = T = R J F^{-1}``: its eigenvalues are
    ``+-i / sigma(T)``.  ``T`` is applied in O(N^2) (the triangular solve), ``R J`` and ``S`` in
    O(N).
    """

    def __init__(self, config, model: FEModel, gyroscopic, coords: StrainCoordinates, gimbal: str):
        mass, stiffness, rigid = model.mass, model.stiffness, model.rigid_basis
        translations, self.rotations = rigid[:, :2], rigid[:, 2:]
        self.basis, self.translations = coords.basis, translations
        self.n_rotations = self.rotations.shape[1]
        self.factor = _banded_cholesky(mass)
        self.mass_translations = mass @ translations
        self.chol = linalg.cho_factor(translations.T @ self.mass_translations)
        # The mass centre decouples: K N_t and G N_t lie in span(M N_t) (Hill's equations).
        for name, matrix in (("stiffness", stiffness), ("gyroscopic", gyroscopic)):
            image = matrix @ translations
            off = image - self.mass_translations @ linalg.cho_solve(self.chol, translations.T @ image)
            residual = np.linalg.norm(off) / (_norm(matrix) * np.linalg.norm(translations))
            if not residual < _DECOUPLING_TOLERANCE:
                raise RuntimeError(f"the mass-centre motion does not decouple from the {name} "
                                   f"matrix: relative residual {residual:.3e}")
        size = self.basis.n_dof - 2
        # No Coriolis coupling survives on the subspace (random probes of J^T G J).
        j = self._project(np.hstack([self.rotations, self.basis.matrix()]))
        jz = j @ np.random.default_rng(2).standard_normal((size, 3))
        coriolis = j.T @ (gyroscopic @ jz)
        scale = (_norm(gyroscopic) * np.linalg.norm(j, axis=0)[:, None]
                 * np.linalg.norm(jz, axis=0)[None, :])
        if not np.max(np.abs(coriolis) / scale) < _CORIOLIS_TOLERANCE:
            raise RuntimeError("Coriolis coupling survives on the subspace of motionless mass "
                               f"centre: {np.max(np.abs(coriolis) / scale):.3e}")
        # slopes: each rigid rotation turns the whole boom line by its psi_n (uniformly)
        n, h = self.basis.n_elements, self.basis.element_length
        self.rotation_slope = self.rotations[-1]
        node_slopes = self.rotations[-2 * n + 1 :: 2]  # psi_1 .. psi_n
        if not np.array_equal(node_slopes, np.broadcast_to(self.rotation_slope, node_slopes.shape)):
            raise RuntimeError("a rigid rotation does not turn the boom uniformly")
        self.rotation_pitch = self.rotations[2]  # theta of each rotation
        self.pitch_stiffness = orbit_equilibrium(config).pitch_stiffness
        xi, w = _gauss()
        self.slope_coefficients = np.array([6.0 * xi * (1.0 - xi), 1.0 - 4.0 * xi + 3.0 * xi * xi,
                                            3.0 * xi * xi - 2.0 * xi])  # chord, psi_a, psi_b
        tension = boom_tension(config, (np.arange(n)[:, None] + xi[None, :]) * h)
        if not np.all(tension >= 0):
            raise RuntimeError("negative boom tension at a Gauss point")
        self.slope_weights = np.sqrt(w * h * tension).T  # (points, n)
        identity = np.eye(size)
        k_u = self.slopes_adjoint(self.slopes(identity))
        k_u[self.n_rotations:, self.n_rotations:] += np.eye(size - self.n_rotations)
        rot = slice(0, self.n_rotations)  # theta is a combination of the rotations only
        k_u[rot, rot] += self.pitch_stiffness * np.outer(self.rotation_pitch, self.rotation_pitch)
        try:
            self.stiffness_factor = linalg.cholesky(0.5 * (k_u + k_u.T), lower=False)
        except linalg.LinAlgError:
            raise ParameterError(
                f"the radial equilibrium is unstable (gimbal {gimbal!r}): the stiffness is not "
                "positive definite once the mass-centre motion is removed (no Coriolis coupling "
                "is left to stabilise it); check vehicle.roll_minus_yaw and the gimbal offset g2"
            ) from None
        self.shape = (self.basis.n_dof, size)

    def _project(self, q: np.ndarray) -> np.ndarray:
        """``P_t q``: remove the displacement of the composite mass centre."""
        return q - self.translations @ linalg.cho_solve(self.chol, self.mass_translations.T @ q)

    def _strain_scales(self) -> tuple[float, float]:
        return self.basis._scales()

    def slopes(self, u: np.ndarray) -> np.ndarray:
        """``S u``: weighted boom slopes ``sqrt(w l P) v'`` at the Gauss points, ``(points, n, p)``."""
        u = u.reshape(u.shape[0], -1)
        c1, c2 = self._strain_scales()
        y = u[self.n_rotations:]
        k1, k2 = c1 * y[0::2], c2 * y[1::2]
        psi = np.concatenate([np.zeros_like(k1[:1]), np.cumsum(k1, axis=0)])
        psi += self.rotation_slope @ u[: self.n_rotations]
        chord = psi[:-1] + 0.5 * k1 - k2
        n, p = chord.shape
        stacked = np.stack([chord, psi[:-1], psi[1:]]).reshape(3, n * p)
        slope = (self.slope_coefficients.T @ stacked).reshape(-1, n, p)
        slope *= self.slope_weights[:, :, None]
        return slope

    def slopes_adjoint(self, z: np.ndarray) -> np.ndarray:
        """``S^T z`` for ``z`` of shape ``(points, n, p)``; result ``(N, p)``."""
        c1, c2 = self._strain_scales()
        points, n, p = z.shape
        z = (self.slope_weights[:, :, None] * z).reshape(points, n * p)
        chord, start, end = (self.slope_coefficients @ z).reshape(3, n, p)
        grad_psi = np.zeros((n + 1, p))
        grad_psi[:-1] += start + chord
        grad_psi[1:] += end
        grad_k1 = _reverse_cumsum(grad_psi[1:]) + 0.5 * chord
        out = np.empty((self.n_rotations + 2 * n, p))
        out[: self.n_rotations] = np.outer(self.rotation_slope, grad_psi.sum(axis=0))
        out[self.n_rotations :: 2] = c1 * grad_k1
        out[self.n_rotations + 1 :: 2] = -c2 * chord
        return out

    def configurations(self, u: np.ndarray) -> np.ndarray:
        """``X u = N_rot c + H y`` (the mass centre not yet fixed) of coordinates ``u``."""
        return self.rotations @ u[: self.n_rotations] + self.basis.apply(u[self.n_rotations:])

    def weighted(self, u: np.ndarray) -> np.ndarray:
        """``R J u``: mass-weighted configurations (``|R J u|^2`` is twice the kinetic energy)."""
        return self.factor @ self._project(self.configurations(u))

    def matvec(self, v: np.ndarray) -> np.ndarray:
        """``T v = R J F^-1 v``."""
        return self.weighted(linalg.solve_triangular(self.stiffness_factor, v, check_finite=False))

    def rmatvec(self, w: np.ndarray) -> np.ndarray:
        """``T^T w = F^-T J^T R^T w``."""
        z = self.factor.T @ w
        z = z - self.mass_translations @ linalg.cho_solve(self.chol, self.translations.T @ z)
        ju = np.concatenate([self.rotations.T @ z, self.basis.adjoint(z)])
        return linalg.solve_triangular(self.stiffness_factor, ju, trans="T", check_finite=False)

    def dense(self) -> np.ndarray:
        return self.matvec(np.eye(self.shape[1]))

    def potential(self, u: np.ndarray) -> np.ndarray:
        """Twice the potential energy of each column of ``u``, summed from its parts."""
        u = u.reshape(u.shape[0], -1)
        strain = np.sum(u[self.n_rotations:] ** 2, axis=0)
        tension = np.sum(self.slopes(u) ** 2, axis=(0, 1))
        return strain + tension + self.pitch_stiffness * (self.rotation_pitch @ u[: self.n_rotations]) ** 2

    def rayleigh(self, u: np.ndarray) -> np.ndarray:
        """``sqrt(u^T K_u u / |R J u|^2)`` column by column."""
        return np.sqrt(self.potential(u) / np.sum(self.weighted(u) ** 2, axis=0))


def _orbit_condition(config, gimbal: str, n: int, n_modes: int | None):
    """Librations and flexible frequencies (rad/s, ascending) of one gimbal condition."""
    model, gyroscopic, _, coords = _orbit_model(config, gimbal, n)
    problem = _OrbitProblem(config, model, gyroscopic, coords, gimbal)
    n_rot = problem.n_rotations
    n_flexible = problem.shape[1] - n_rot
    if n_modes is not None and n_modes > n_flexible:
        raise ParameterError(
            f"n_modes must be at most {n_flexible} (the flexible modes of this mesh), got {n_modes!r}"
        )
    wanted = None if n_modes is None else n_modes + n_rot
    sigma, y = _largest_singular(problem, wanted, True)
    if not sigma[-1] > 0:
        raise RuntimeError("the reduced flexibility matrix is not positive definite")
    # Rayleigh-quotient refinement: 1 / sigma carries the SVD's absolute error eps |T| (relative
    # eps omega / omega_libration); the quotient, summed from positive energies, is good to ~eps
    # relative with an error quadratic in the singular vector's.
    raw = 1.0 / sigma
    omega = problem.rayleigh(linalg.solve_triangular(problem.stiffness_factor, y))
    bound = _REFINEMENT_SLACK * np.finfo(float).eps * sigma[0] / sigma + 1e-13
    moved = np.abs(omega / raw - 1.0)
    if not np.all(moved < bound):
        k = int(np.argmax(moved / bound))
        raise RuntimeError(f"Rayleigh refinement moved frequency {k} by {moved[k]:.3e} "
                           f"(bound {bound[k]:.3e}): inaccurate singular vectors")
    omega = np.sort(omega)
    return omega[:n_rot], omega[n_rot:]


def orbit_frequencies(
    config, *, n_elements: int = DEFAULT_ORBIT_ELEMENTS, n_modes: int | None = None,
    beta0: float = 0.0,
) -> OrbitFrequencies:
    """Natural frequencies of the satellite on its circular orbit, gimbal free and locked.

    Linearised about the radial equilibrium (boom along the local vertical) in the Hill frame:
    Coriolis, tidal and gravity-gradient terms, and the geometric stiffness of the boom's steady
    tension (module docstring, section Orbit).  The composite mass centre's Hill motion is
    removed structurally; the librations are the lowest ``n_rot`` frequencies (2 free, 1 locked:
    the rigid rotations of free space).  With ``config.orbit.rate == 0`` this is
    :func:`system_frequencies` with empty librations.

    Parameters
    ----------
    config : reactionboom.params.Config
        The satellite; with the orbit on, ``vehicle.gimbal_offset[0]`` (g1) must be 0.
    n_elements : int, optional
        Number of boom elements (default :data:`DEFAULT_ORBIT_ELEMENTS`).
    n_modes : int or None, optional
        Number of flexible frequencies per condition (default: all ``2 n``).
    beta0 : float, optional
        Nominal boom angle (rad); must be 0 with the orbit on.

    Returns
    -------
    OrbitFrequencies
        Flexible frequencies and librations, rad/s.

    Raises
    ------
    ParameterError
        Bad counts; g1 != 0 or beta0 != 0 with the orbit on (the equilibrium would not be
        radial); an unstable radial equilibrium (stiffness not positive definite).

    Notes
    -----
    Mesh convergence and accuracy: see the module docstring, section Orbit.
    """
    n = _check_count("n_elements", n_elements)
    n_modes = _check_count("n_modes", n_modes, allow_none=True)
    rate = _check_orbit(config, beta0)
    if rate == 0:
        result = system_frequencies(config, n_elements=n, n_modes=n_modes, beta0=beta0)
        empty = np.zeros(0)
        return OrbitFrequencies(result.free, result.locked, empty, empty.copy(), n)
    librations_free, free = _orbit_condition(config, "free", n, n_modes)
    librations_locked, locked = _orbit_condition(config, "locked", n, n_modes)
    return OrbitFrequencies(free, locked, librations_free, librations_locked, n)
