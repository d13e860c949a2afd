"""Hill-frame (orbit-on) finite-element referee: gravity gradient, tension, Coriolis.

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

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from scipy import linalg, sparse

from ..errors import ParameterError
from ..params import Config
from .assembly import (
    GIMBAL_CONDITIONS,
    FEModel,
    StrainCoordinates,
    assemble_elements,
    build_model,
    reverse_cumsum,
    root_map,
    symmetric,
    transformation,
)
from .elements import check_beta0, check_choice, check_count, gauss_points, hermite_slopes
from .free_space import banded_cholesky, frobenius_norm, largest_singular, system_frequencies

# --- the orbit: Hill frame, gravity gradient, tension -------------------------------------------
#: Default number of boom elements of :func:`orbit_frequencies`: 1.5e-9 worst on the first 8 free
#: and locked flexible frequencies, librations to round-off (module docstring, section Orbit).
DEFAULT_ORBIT_ELEMENTS = 640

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
    beta0 = check_beta0(beta0)
    rate = config.orbit.rate
    if rate > 0:
        g1 = config.vehicle.gimbal_offset[0]
        if g1 != 0:
            raise ParameterError(
                f"vehicle.gimbal_offset[0] (g1) must be 0 with the orbit on (orbit.rate > 0), got "
                f"{g1!r} m: with the joint off the boom line through the vehicle's mass centre "
                "the boom's tension exerts a torque on the vehicle, so the equilibrium is not "
                "radial; a tilted equilibrium is not supported by the finite-element referee (use "
                "reactionboom.fem.tilted for it)"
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


def _orbit_model(config, gimbal: str, n: int):
    """Sparse ``M, G, K``, the orbital part ``E`` of K (tension + pitch), rigid basis, coords."""
    eq = orbit_equilibrium(config)
    rate, boom, tip, vehicle = eq.rate, config.boom, config.tip, config.vehicle
    model, coords = build_model(config, gimbal, n, 0.0)
    h = boom.length / n
    t = transformation(root_map(config, gimbal, 0.0)[0], n)
    n_full = 2 * n + 3  # (a, v_0, psi_0, ..., v_n, psi_n)
    # tension: per-element geometric stiffness, 4-point Gauss on the quadratic P(s)
    xi, w = gauss_points()
    tension = boom_tension(config, (np.arange(n)[:, None] + xi[None, :]) * h)  # (n, points)
    slopes = hermite_slopes(xi, h)
    stack = h * np.einsum("ig,eg,jg->eij", slopes, tension * w, slopes)
    geometric = sparse.block_diag([sparse.csr_matrix((1, 1)), assemble_elements(n, stack)])
    orbital = (t.T @ geometric @ t).tolil()
    orbital[2, 2] += eq.pitch_stiffness  # the joint's -g2 theta^2 / 2 drop + the vehicle's own
    orbital = symmetric(orbital.tocsr())
    # tidal -3 w0^2 on the radial motion: the axial DOF a (boom + tip) and the vehicle's uz
    radial = sparse.csr_matrix(([boom.mass + tip.mass], ([0], [0])), shape=(n_full, n_full))
    radial = (t.T @ radial @ t).tolil()
    radial[1, 1] += vehicle.mass
    stiffness = symmetric(model.stiffness + orbital - 3.0 * rate**2 * radial.tocsr())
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
    n = check_count("n_elements", n_elements)
    gimbal = check_choice("gimbal", gimbal, GIMBAL_CONDITIONS)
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
        self.factor = banded_cholesky(mass)
        self.mass_translations = mass @ translations
        self.chol = linalg.cho_factor(translations.T @ self.mass_translations)
        # The mass centre decouples: K N_t and G N_t lie in span(M N_t) (Hill's equations).
        for name, matrix in (("stiffness", stiffness), ("gyroscopic", gyroscopic)):
            image = matrix @ translations
            off = image - self.mass_translations @ linalg.cho_solve(self.chol, translations.T @ image)
            residual = np.linalg.norm(off) / (frobenius_norm(matrix) * np.linalg.norm(translations))
            if not residual < _DECOUPLING_TOLERANCE:
                raise RuntimeError(f"the mass-centre motion does not decouple from the {name} "
                                   f"matrix: relative residual {residual:.3e}")
        size = self.basis.n_dof - 2
        # No Coriolis coupling survives on the subspace (random probes of J^T G J).
        j = self._project(np.hstack([self.rotations, self.basis.matrix()]))
        jz = j @ np.random.default_rng(2).standard_normal((size, 3))
        coriolis = j.T @ (gyroscopic @ jz)
        scale = (frobenius_norm(gyroscopic) * np.linalg.norm(j, axis=0)[:, None]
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
        xi, w = gauss_points()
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
        return self.basis.strain_scales()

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
        grad_k1 = reverse_cumsum(grad_psi[1:]) + 0.5 * chord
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
    sigma, y = largest_singular(problem, wanted, True)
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
    n = check_count("n_elements", n_elements)
    n_modes = check_count("n_modes", n_modes, allow_none=True)
    rate = _check_orbit(config, beta0)
    if rate == 0:
        result = system_frequencies(config, n_elements=n, n_modes=n_modes, beta0=beta0)
        empty = np.zeros(0)
        return OrbitFrequencies(result.free, result.locked, empty, empty.copy(), n)
    librations_free, free = _orbit_condition(config, "free", n, n_modes)
    librations_locked, locked = _orbit_condition(config, "locked", n, n_modes)
    return OrbitFrequencies(free, locked, librations_free, librations_locked, n)
