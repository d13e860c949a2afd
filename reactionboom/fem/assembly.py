"""Assembly of the finite-element referee: strain coordinates, DOF maps, mass and stiffness.

DOFs, joint conditions and the strain basis ``H`` are described in the package docstring
(:mod:`reactionboom.fem`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from scipy import sparse

from ..errors import ParameterError
from ..params import Config
from .elements import (
    check_beta0,
    check_choice,
    check_count,
    element_mass,
    element_stiffness,
    element_strain,
)

#: Accepted joint conditions of :func:`assemble` and :func:`system_frequencies`.
GIMBAL_CONDITIONS = ("free", "locked")
#: Accepted root conditions of :func:`fixed_base_frequencies`.
FIXED_BASE_CONDITIONS = ("pinned-free", "clamped-free")
#: All four conditions (:func:`natural_modes`, :func:`strain_coordinates`).
CONDITIONS = GIMBAL_CONDITIONS + FIXED_BASE_CONDITIONS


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



# --- strain coordinates -------------------------------------------------------------------------
def reverse_cumsum(a: np.ndarray) -> np.ndarray:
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

    def strain_scales(self) -> tuple[float, float]:
        flexibility = self.element_length / self.bending_stiffness
        return math.sqrt(flexibility), math.sqrt(flexibility / 12.0)

    def apply(self, y: np.ndarray) -> np.ndarray:
        """``H y`` for strains ``y`` of shape ``(2n,)`` or ``(2n, p)``; result ``(n_dof, ...)``."""
        y = np.asarray(y, dtype=float)
        c1, c2 = self.strain_scales()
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
        c1, c2 = self.strain_scales()
        h = self.element_length
        sum_v = reverse_cumsum(x[self.n_root :: 2])  # sum over nodes j > e of x_v
        moment_v = h * reverse_cumsum(sum_v)  # sum over j > e of (s_j - s_e) x_v
        y = np.empty((2 * self.n_elements, *x.shape[1:]))
        y[0::2] = c1 * (reverse_cumsum(x[self.n_root + 1 :: 2]) + moment_v - 0.5 * h * sum_v)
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
    n = check_count("n_elements", n_elements)
    return np.linspace(0.0, config.boom.length, n + 1)


def assemble_elements(n: int, element: np.ndarray) -> sparse.csr_matrix:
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


def root_map(config, condition: str, beta0: float) -> tuple[np.ndarray, tuple[str, ...]]:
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


def transformation(root: np.ndarray, n: int) -> sparse.csr_matrix:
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


def build_model(config, condition: str, n: int, beta0: float) -> tuple[FEModel, StrainCoordinates]:
    """The model with sparse (CSR) mass and stiffness, and its strain coordinates."""
    if not isinstance(config, Config):
        raise ParameterError(f"config must be a reactionboom.params.Config, got {type(config).__name__}")
    boom, tip = config.boom, config.tip
    h = boom.length / n
    root, root_names = root_map(config, condition, beta0)
    t = transformation(root, n)
    transverse_mass = assemble_elements(n, element_mass(boom.mass_per_length, h)).tolil()
    transverse_mass[2 * n, 2 * n] += tip.mass
    axial_mass = sparse.csr_matrix(([boom.mass + tip.mass], ([0], [0])), shape=(1, 1))
    full_mass = sparse.block_diag([axial_mass, transverse_mass.tocsr()], format="csr")
    bending = assemble_elements(n, element_stiffness(boom.EI, h))
    full_stiffness = sparse.block_diag([sparse.csr_matrix((1, 1)), bending], format="csr")
    mass = (t.T @ full_mass @ t).tolil()
    if condition in GIMBAL_CONDITIONS:
        v = config.vehicle
        for k, value in enumerate((v.mass, v.mass, v.pitch_inertia)):
            mass[k, k] += value
    stiffness = t.T @ full_stiffness @ t
    strains = assemble_elements(n, element_strain(boom.EI, h))
    strain = sparse.hstack([sparse.csr_matrix((2 * n, 1)), strains], format="csr") @ t
    names = root_names + tuple(f"{k}{i}" for i in range(1, n + 1) for k in ("v", "psi"))
    model = FEModel(
        symmetric(mass.tocsr()), symmetric(stiffness.tocsr()),
        _rigid_basis(config, condition, n, beta0), names,
    )
    return model, StrainCoordinates(strain.tocsr(), StrainBasis(len(root_names), n, h, boom.EI))


def symmetric(a):
    return 0.5 * (a + a.T)


def dense_model(model: FEModel) -> FEModel:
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
    n = check_count("n_elements", n_elements)
    gimbal = check_choice("gimbal", gimbal, GIMBAL_CONDITIONS)
    return dense_model(build_model(config, gimbal, n, check_beta0(beta0))[0])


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
    n = check_count("n_elements", n_elements)
    bc = check_choice("bc", bc, FIXED_BASE_CONDITIONS)
    return dense_model(build_model(config, bc, n, 0.0)[0])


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
    n = check_count("n_elements", n_elements)
    condition = check_choice("condition", condition, CONDITIONS)
    return build_model(config, condition, n, check_beta0(beta0))[1]

