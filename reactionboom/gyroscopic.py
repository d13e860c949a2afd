"""Eigensolvers of the linearised satellite: flexible modes about rigid coordinates and the
undamped gyroscopic problem ``M q_dd + G q_d + K q = 0`` (numpy and scipy only).

See docs/numerical-methods.md; used by :mod:`reactionboom.model`.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg


def flexible_modes(M: np.ndarray, K_W: np.ndarray, *, n_rigid: int):
    """Flexible modes of ``M q_dd + K q = 0`` whose first ``n_rigid`` coordinates are rigid.

    The stiffness acts on the last coordinates ``W`` only (``K = blockdiag(0, K_W)``, ``K_W``
    positive definite), so the rigid coordinates are known structurally: in a flexible mode their
    momentum vanishes, ``r = -M_rr^-1 M_rW w``, leaving ``K_W w = omega^2 M_eff w`` with the Schur
    complement ``M_eff``.  That pencil is solved in flexibility form: with ``K_W = L_K L_K^T`` and
    ``M_eff = L_M L_M^T``, the singular values of ``L_K^-1 L_M`` are ``1 / omega`` -- every
    frequency to round-off relative to itself (the stiffness form ``eigh(K, M)`` would lose
    ``eps omega_max^2 / omega^2`` on the low modes).

    Returns
    -------
    omega : ndarray
        Natural frequencies (rad/s), ascending.
    w : ndarray
        Their ``W`` parts (columns), ``w^T M_eff w = I``.
    M_eff : ndarray
        The momentum-free mass of ``W``.
    """
    r = slice(0, n_rigid)
    f = slice(n_rigid, None)
    M_eff = M[f, f] - M[f, r] @ np.linalg.solve(M[r, r], M[r, f]) if n_rigid else M[f, f]
    M_eff = 0.5 * (M_eff + M_eff.T)
    L_K = scipy.linalg.cholesky(K_W, lower=True)
    L_M = scipy.linalg.cholesky(M_eff, lower=True)
    X = scipy.linalg.solve_triangular(L_K, L_M, lower=True)
    U, sigma, _ = scipy.linalg.svd(X)
    w = scipy.linalg.solve_triangular(L_K.T, U, lower=False) / sigma
    return 1.0 / sigma, w, M_eff


def undamped_gyroscopic_frequencies(M: np.ndarray, G: np.ndarray, K: np.ndarray) -> np.ndarray:
    """Natural frequencies (rad/s, ascending) of ``M q_dd + G q_d + K q = 0``, ``G`` skew, ``M`` and
    ``K`` symmetric positive definite.

    With ``B = blockdiag(K, M) = L L^T`` the first-order pencil is ``A z = s B z``,
    ``A = [[0, K], [-K, -G]]`` skew; its inverse in Cholesky coordinates,
    ``H = [[-L_K^-1 G L_K^-T, -L_K^-1 L_M], [L_M^T L_K^-T, 0]]``, is real skew-symmetric with
    eigenvalues ``+- i / omega``, so ``i H`` is Hermitian: the frequencies come out real, and the
    low ones (librations, first flexible modes) to round-off relative to themselves.
    """
    L_K = scipy.linalg.cholesky(0.5 * (K + K.T), lower=True)
    L_M = scipy.linalg.cholesky(0.5 * (M + M.T), lower=True)
    X = scipy.linalg.solve_triangular(L_K, L_M, lower=True)
    Y = scipy.linalg.solve_triangular(L_K, scipy.linalg.solve_triangular(L_K, G, lower=True).T, lower=True).T
    n = M.shape[0]
    H = np.zeros((2 * n, 2 * n))
    H[:n, :n] = -0.5 * (Y - Y.T)
    H[:n, n:] = -X
    H[n:, :n] = X.T
    mu = scipy.linalg.eigvalsh(1j * H)
    return np.sort(1.0 / mu[mu > 0])


def gyroscopic_modes(M: np.ndarray, G: np.ndarray, K: np.ndarray) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
    """Modes of ``M q_dd + G q_d + K q = 0`` (``G`` skew) for any symmetric ``K``, ascending ``|s|``.

    With ``M = L L^T`` and ``p = L^T q`` the first-order matrix ``[[0, I], [-L^-1 K L^-T,
    -L^-1 G L^-T]]`` is Hamiltonian: its eigenvalues come as ``+-s`` (and conjugates).  From each
    pair the one with ``Im s > 0`` (``Re s > 0`` for a real pair) is kept.  ``K`` need not be
    positive definite (a statically unstable or neutral equilibrium).  Accuracy: each ``s`` to
    ``eps |A|`` absolute; a defective double zero (zero stiffness) spreads to ``sqrt(eps |A|)``,
    so a mode with ``|s| <= 10 sqrt(eps |A|)`` is reported neutral (frequency 0).

    Returns
    -------
    frequencies : ndarray
        ``|Im s|`` (rad/s), one per mode.
    growth : ndarray
        ``|Re s|`` beyond the round-off bound ``10 eps |A|`` (1/s), else 0.
    status : tuple of str
        ``"stable"``, ``"neutral"`` or ``"unstable"`` per mode.
    """
    L = scipy.linalg.cholesky(0.5 * (M + M.T), lower=True)

    def congruent(a):
        return scipy.linalg.solve_triangular(L, scipy.linalg.solve_triangular(L, a, lower=True).T, lower=True).T

    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-congruent(0.5 * (K + K.T)), -congruent(0.5 * (G - G.T))]])
    s = scipy.linalg.eigvals(A)
    s = s[np.argsort(np.abs(s), kind="stable")]
    size = np.linalg.norm(A, 2)
    neutral_bound = 10 * math.sqrt(np.finfo(float).eps * size)
    growth_bound = 10 * np.finfo(float).eps * size
    picked = []
    for a, b in zip(s[0::2], s[1::2], strict=True):
        picked.append(max((a, b), key=lambda z: (z.imag > 0, z.imag, z.real)))
    picked = np.array(picked)
    status = tuple("neutral" if abs(z) <= neutral_bound else "unstable" if abs(z.real) > growth_bound
                   and abs(z.real) > 1e-6 * abs(z) else "stable" for z in picked)
    freq = np.where([st == "neutral" for st in status], 0.0, np.abs(picked.imag))
    growth = np.where([st == "unstable" for st in status], np.abs(picked.real), 0.0)
    return freq, growth, status
