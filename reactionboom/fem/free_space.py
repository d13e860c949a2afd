"""Free-space and fixed-base natural frequencies of the finite-element referee (flexibility form).

Rigid-body modes are removed structurally and the flexible modes are the singular triplets of
``W = R P H`` (package docstring, *Solution method*).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import linalg, sparse
from scipy.sparse.linalg import ArpackNoConvergence, LinearOperator, eigsh
from scipy.sparse.linalg import norm as sparse_norm

from ..errors import ParameterError
from .assembly import (
    CONDITIONS,
    FIXED_BASE_CONDITIONS,
    FEModel,
    StrainBasis,
    StrainCoordinates,
    build_model,
    dense_model,
)
from .elements import check_beta0, check_choice, check_count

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


# --- the eigenproblem ---------------------------------------------------------------------------
def frobenius_norm(a) -> float:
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
    residual = frobenius_norm(stiffness @ rigid_basis) / (frobenius_norm(stiffness) * frobenius_norm(rigid_basis))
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
    factor_error = frobenius_norm(g.T @ g - stiffness) / frobenius_norm(stiffness)
    if not factor_error < _FACTOR_TOLERANCE:
        raise RuntimeError(f"G^T G differs from K: relative error {factor_error:.3e}")
    probe = np.random.default_rng(1).standard_normal((n_strain, 3))  # G H = I on random strains
    inverse_error = frobenius_norm(g @ basis.apply(probe) - probe) / frobenius_norm(probe)
    if not inverse_error < _INVERSE_TOLERANCE:
        raise RuntimeError(f"G H differs from the identity: relative error {inverse_error:.3e}")


def banded_cholesky(mass) -> sparse.csr_matrix:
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
    if not frobenius_norm(r.T @ r - mass) < 1e-13 * frobenius_norm(mass):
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
        self.factor, self.rigid, self.basis = banded_cholesky(mass), rigid, basis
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


def largest_singular(problem: _ReducedProblem, n_modes: int | None, vectors: bool):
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
    sigma, y = largest_singular(problem, n_modes, vectors)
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
    n_modes = check_count("n_modes", n_modes, allow_none=True)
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
    return _flexible_eigen(model, coords, check_count("n_modes", n_modes, allow_none=True), True)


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
    n = check_count("n_elements", n_elements)
    condition = check_choice("condition", condition, CONDITIONS)
    model, coords = build_model(config, condition, n, check_beta0(beta0))
    omega, shapes = flexible_modes(model, coords, n_modes=n_modes)
    return omega, shapes, dense_model(model)


def _frequencies(config, condition: str, n: int, n_modes: int | None, beta0: float):
    model, coords = build_model(config, condition, n, beta0)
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
    n = check_count("n_elements", n_elements)
    n_modes = check_count("n_modes", n_modes, allow_none=True)
    beta0 = check_beta0(beta0)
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
    n = check_count("n_elements", n_elements)
    bc = check_choice("bc", bc, FIXED_BASE_CONDITIONS)
    n_modes = check_count("n_modes", n_modes, allow_none=True)
    return _frequencies(config, bc, n, n_modes, 0.0)[0]

