"""Finite-element reference model of the reaction-boom satellite (the independent referee).

Every natural frequency the assumed-modes model reports is checked against this module, so it is
written from first principles and shares nothing with the modal formulation (no mode shapes, no
frequency equations): the boom is a chain of Euler-Bernoulli Hermite cubic elements with consistent
mass, the vehicle a rigid body, the tip a point mass.  numpy and scipy only (docs/architecture.md).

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

Modules
-------
* :mod:`~reactionboom.fem.elements`: Hermite element matrices and input checks.
* :mod:`~reactionboom.fem.assembly`: DOF maps, strain coordinates, mass and stiffness assembly.
* :mod:`~reactionboom.fem.free_space`: free-space (gimbal free / locked) and fixed-base frequencies.
* :mod:`~reactionboom.fem.orbit`: the Hill-frame referee (circular orbit), radial equilibrium.
* :mod:`~reactionboom.fem.tilted`: the Hill-frame referee about the tilted, pre-deflected
  equilibrium of an offset gimbal (exact elastica; any ``g1``, ``beta0``).
"""

from __future__ import annotations

from .assembly import (
    CONDITIONS,
    FIXED_BASE_CONDITIONS,
    GIMBAL_CONDITIONS,
    FEModel,
    StrainBasis,
    StrainCoordinates,
    assemble,
    assemble_fixed_base,
    node_positions,
    strain_coordinates,
)
from .elements import element_geometric_stiffness, element_mass, element_stiffness, element_strain
from .free_space import (
    DEFAULT_ELEMENTS,
    FEFrequencies,
    check_rigid_basis,
    fixed_base_frequencies,
    flexible_frequencies,
    flexible_modes,
    natural_modes,
    system_frequencies,
)
from .orbit import (
    DEFAULT_ORBIT_ELEMENTS,
    OrbitEquilibrium,
    OrbitFrequencies,
    OrbitModel,
    assemble_orbit,
    boom_tension,
    gyroscopic_eigenvalues,
    orbit_equilibrium,
    orbit_frequencies,
)
from .tilted import (
    DEFAULT_TILTED_ELEMENTS,
    TiltedEquilibrium,
    TiltedFrequencies,
    TiltedMatrices,
    tilted_equilibrium,
    tilted_frequencies,
    tilted_matrices,
)

__all__ = [
    "CONDITIONS",
    "DEFAULT_ELEMENTS",
    "DEFAULT_ORBIT_ELEMENTS",
    "DEFAULT_TILTED_ELEMENTS",
    "FIXED_BASE_CONDITIONS",
    "GIMBAL_CONDITIONS",
    "FEFrequencies",
    "FEModel",
    "OrbitEquilibrium",
    "OrbitFrequencies",
    "OrbitModel",
    "StrainBasis",
    "StrainCoordinates",
    "TiltedEquilibrium",
    "TiltedFrequencies",
    "TiltedMatrices",
    "assemble",
    "assemble_fixed_base",
    "assemble_orbit",
    "boom_tension",
    "check_rigid_basis",
    "element_geometric_stiffness",
    "element_mass",
    "element_stiffness",
    "element_strain",
    "fixed_base_frequencies",
    "flexible_frequencies",
    "flexible_modes",
    "gyroscopic_eigenvalues",
    "natural_modes",
    "node_positions",
    "orbit_equilibrium",
    "orbit_frequencies",
    "strain_coordinates",
    "system_frequencies",
    "tilted_equilibrium",
    "tilted_frequencies",
    "tilted_matrices",
]
