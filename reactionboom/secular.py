"""Closed-loop poles of a rank-one gain family by a secular equation, tracked over a grid or a locus.

A loop closed through one input column ``b`` gives ``A(x, y) = A_0 + b (x u + y v)^T``: a rank-one
update of the open loop for every pair of gains (the gimbal loop's ``K_B, D_B``: ``T_B`` enters through
one column of the closed-loop matrix).  Its characteristic function is

    ``q(s) = det(s I - A(x, y)) = det(s I - A_0) (1 - k^T (s I - A_0)^-1 b)``,   ``k = x u + y v``,

evaluated in O(n) per root from one decomposition of ``A_0``: the eigenvalues near the origin stay
together in a small block in complex Schur form, decoupled from the rest by a Sylvester equation, and
the rest (the flexible modes, well separated) is diagonalised; the small block too when its eigenvector
matrix is well conditioned (:data:`_DIAGONAL_COND`: the librations with the orbit on), not when it is
defective (the free gimbal's double root at the origin).  The poles are the roots of ``q``: Newton
steps, all roots of a row of the grid at once, from the poles at the previous rows extrapolated
(Lagrange, :data:`_ORDER` rows).  ``q`` itself has no poles (the factor ``det(s I - A_0)`` cancels
those of the secular term), so a root next to an open-loop eigenvalue with a tiny residue is found
as well.

Structural zeros.  Before the decomposition the family's exact zeros are removed exactly, as
:mod:`reactionboom.spectrum` removes them from one matrix: a state whose column is zero for every gain
(the free wheel's speed; ``beta`` with the orbit off) is dropped, and each conserved row the caller
gives (``c^T A_0 = c^T b = 0``: the momentum integrals, conserved for every gain since the gains only
add internal torques) is eliminated by the Routh reduction.  Both keep the family rank-one (the reduced
family is ``A(x, y)[rows] @ P``, :class:`RankOneFamily`), so the tracker never has to find a root at
the origin: with the orbit off and the wheel free the open loop's five zero eigenvalues (a defective
cluster) become two.  A state not fed back at one point (``theta`` at ``K_B = 0``) leaves a zero
column of the reduced matrix there, found exactly (``x u_j + y v_j == 0``), and its zero is deflated
from ``q`` at that point, ``q(s) / s^k``; so are roots within :data:`ORIGIN_RTOL` of the origin at the
grid's middle point (a family given without its conserved rows).  Every such zero is reported exactly 0.

Certification.  A point's roots are accepted when every Newton correction has fallen below
:data:`CERTIFY_RTOL` of its root (floored at :data:`CERTIFY_FLOOR` times the spectral radius) within
:data:`MAX_STEPS` steps, every root is :data:`SEPARATION` times its last correction away from its
neighbours (two approximations converged to one root fail this), and the roots sum to the trace of
the matrix (:func:`trace_tolerance`: ``n eps`` of their size, plus four times the sum of the roots'
certificate tolerances; a root lost or found twice fails this); then
the ``r`` distinct roots of the degree-``r`` polynomial ``q`` are all of them.  A root whose correction
stops contracting is given up early (:data:`_STALL_AFTER`: a real start next to a complex pair).  A
point that fails is retried from the dense eigenvalues of its reduced matrix as starting values (the
roots, once certified, are the secular equation's: :attr:`GridPoles.reseeded`), then computed by
:func:`reactionboom.spectrum.structured_eigvals` of its matrix (:func:`_dense_poles`, the one
fallback), and counted (:attr:`GridPoles.fallbacks`, and a message in this module's log at level INFO).
Only the upper half-plane and the real axis are iterated: ``q`` is real, so the conjugates follow.

Accuracy.  The roots are those of one backward-stable decomposition of the balanced, reduced open
loop (error ``~ n eps ||A_0||`` in the matrix, once) rather than of a fresh dense eigenvalue problem at
each point: against 30-digit eigenvalues of the default model the slow poles (librations, the gimbal's
slow real pole) come out 20 to 300 times more accurately than by ``eig`` (tests/test_secular.py;
docs/performance.md for the figures and the speed).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from scipy.optimize import linear_sum_assignment

from .spectrum import CLAIM_CHECK, free_of_dropped, structured_eigvals

__all__ = ["CERTIFY_RTOL", "LOCUS_COND", "ORIGIN_RTOL", "GridPoles", "LocusPoles", "RankOneFamily", "grid_poles"]

_EPS = np.finfo(float).eps
_TINY = np.finfo(float).tiny
_LOG = logging.getLogger(__name__)
#: A root is converged when its Newton correction is below this, relative to the root.
CERTIFY_RTOL = 1e-12
#: ... or below this times the open loop's spectral radius (roots at or next to the origin).
CERTIFY_FLOOR = 1e-13
#: A converged root must be this many of its last corrections away from every other root.
SEPARATION = 1e3
#: Roots within this of the origin, relative to the spectral radius, at the middle of a grid are
#: structural zeros (for every gain), kept exactly zero.
ORIGIN_RTOL = 1e-10
#: Newton steps per grid point before it falls back to a dense eigenvalue problem.
MAX_STEPS = 8
#: From this step on, a root whose correction has not halved since the last step is given up (its point
#: is retried from dense starting values): Newton's method converging to a simple root contracts.
_STALL_AFTER = 3
#: The slow block holds the eigenvalues below the widest gap (a ratio of at least this) in ``|s|``
#: among the smallest :data:`_SLOW_MAX` of them.
_SLOW_GAP = 100.0
_SLOW_MAX = 16
#: The slow block is diagonalised (its residues join the others') when its eigenvector matrix's condition
#: number is at most this: the residues then carry ``cond * eps`` relative rounding (the librations with the
#: orbit on: 2.6e2 at 16 modes); a defective block (the Jordan block at the origin with the orbit off,
#: 1e293) stays in Schur form, solved by back substitution.
_DIAGONAL_COND = 1e3
#: The roots' sum must match the trace to this many ``n eps`` of the roots' and the matrix's size, plus four
#: times the sum of their certificate tolerances (:func:`trace_tolerance`).
_TRACE_TOL = 64.0
#: Up to this many states the first row is seeded by one batched dense eigenvalue call (cheaper than
#: tracking it point by point, where the per-call overhead dominates); above, point by point.
_DENSE_FIRST_ROW = 80
#: Neighbours in the real-part order checked for separation.
_NEIGHBOURS = 4
#: A root locus takes the secular equation only when the eigenvector matrix it diagonalises has at most
#: this condition number (the residues then within ``LOCUS_COND * eps`` relative, the roots within that
#: times their condition, as dense ``eig``'s within ``eps`` times theirs: measured 4e2 for the default
#: model with the loops open, 1e3 to 1e6 with a delay's Pade states and roll-off filters in ``A_0``, where
#: near-double slow poles came out 4e-11 off against 1.5e-13 by ``eig``); above, dense eigenvalues.
LOCUS_COND = 1e3
#: Rows the prediction of the next one extrapolates from (Lagrange, degree ``_ORDER - 1``).
_ORDER = 3


def _structural_reduction(A0, b, u, v, conserved) -> tuple[np.ndarray, np.ndarray]:
    """``(rows, P)``: the reduced family is ``A(x, y)[rows] @ P`` (module docstring, 'Structural zeros').

    A state whose column is zero for every gain (the column of ``A_0`` and the entries of ``u``, ``v``) is
    dropped; each conserved row ``c`` (``c^T A_0 = c^T b = 0``), first combined with the others so that it
    does not involve a dropped state (the one with the largest entry there is used up by that state's
    zero), is eliminated by the Routh reduction on its largest entry ``k``: ``x_k = -w^T x_rest``,
    ``w = c_rest / c_k``, i.e. ``P <- P[:, rest] - P[:, k] w^T`` and the row ``k`` left out."""
    n = A0.shape[0]
    dropped = ~A0.any(axis=0) & (u == 0.0) & (v == 0.0)
    rows_left = np.flatnonzero(~dropped)
    P = np.eye(n)[:, rows_left]
    C = np.zeros((0, n)) if conserved is None else np.array(np.atleast_2d(conserved), dtype=float)
    C, _ = free_of_dropped(np.flatnonzero(dropped), C, [""] * len(C))
    C = C @ P
    while len(C):
        c, C = C[0], C[1:]
        if not c.any():
            continue
        k = int(np.argmax(np.abs(c)))
        rest = np.arange(len(c)) != k
        w = c[rest] / c[k]
        P = P[:, rest] - np.outer(P[:, k], w)
        C = C[:, rest] - np.outer(C[:, k], w)
        rows_left = rows_left[rest]
    return rows_left, P


@dataclass(frozen=True)
class RankOneFamily:
    """``A(x, y) = A_0 + b (x u + y v)^T``, its structural zeros removed and decomposed for the secular
    equation.

    Attributes
    ----------
    A0, b, u, v : ndarray
        The family (``b, u, v`` vectors of length ``n``).
    conserved : ndarray (c, n)
        The conserved rows given (``c^T A(x, y) = 0`` for every gain), removed exactly.
    rows, P : ndarray
        The reduction: the reduced family is ``A(x, y)[rows] @ P``, of size ``r = n - deflated``.
    Ar, br, ur, vr : ndarray
        The reduced family, ``Ar + br (x ur + y vr)^T``.
    cyclic : ndarray of int
        Columns of ``Ar`` that are zero: where ``x ur_j + y vr_j == 0`` the reduced matrix has a zero
        column there (a state not fed back at that point: ``theta`` at ``K_B = 0``), an exact zero.
    S : ndarray (m, m) complex
        Upper triangular: the slow block of ``Ar`` (eigenvalues near the origin), complex Schur form.
    b1, u1, v1 : ndarray (m,) complex
        ``br``, ``ur``, ``vr`` in the slow block's coordinates.
    lam : ndarray (r - m,) complex
        The other eigenvalues of ``Ar``.
    ru, rv : ndarray (r - m,) complex
        Their residues in ``ur^T (s I - Ar)^-1 br`` and ``vr^T (s I - Ar)^-1 br``.
    radius : float
        Spectral radius of ``Ar`` (1/s).
    norm : float
        1-norm of the balanced ``Ar`` (1/s).
    trace : tuple of float
        ``trace(Ar + br k_r^T) = trace[0] + x trace[1] + y trace[2]``.
    conditioning : float
        2-norm condition number of the eigenvector matrix of the diagonalised part: the residues carry
        about ``conditioning * eps`` relative rounding.
    """

    A0: np.ndarray
    b: np.ndarray
    u: np.ndarray
    v: np.ndarray
    conserved: np.ndarray
    rows: np.ndarray
    P: np.ndarray
    Ar: np.ndarray
    br: np.ndarray
    ur: np.ndarray
    vr: np.ndarray
    cyclic: np.ndarray
    S: np.ndarray
    b1: np.ndarray
    u1: np.ndarray
    v1: np.ndarray
    lam: np.ndarray
    ru: np.ndarray
    rv: np.ndarray
    radius: float
    norm: float
    trace: tuple
    conditioning: float = 1.0

    @classmethod
    def of(cls, A0: np.ndarray, dx: np.ndarray, dy: np.ndarray, *, conserved=None) -> RankOneFamily | None:
        """The family ``A_0 + x dx + y dy``, or ``None`` unless ``[dx, dy]`` is of rank one to round-off
        (one common column ``b``).  ``conserved``: rows ``c`` with ``c^T A_0 = c^T dx = c^T dy = 0`` in
        exact arithmetic (e.g. :func:`reactionboom.spectrum.momentum_rows` of the family's matrices)."""
        n = A0.shape[0]
        D = np.hstack([dx, dy])
        U, sigma, Vt = np.linalg.svd(D)
        if n == 0 or sigma[0] == 0.0 or (len(sigma) > 1 and sigma[1] > 8 * n * _EPS * sigma[0]):
            return None
        # the factors of an exactly zero row or column of [dx, dy] are exactly zero (the structure)
        b = np.where(D.any(axis=1), U[:, 0] * sigma[0], 0.0)
        u = np.where(dx.any(axis=0), Vt[0, :n], 0.0)
        v = np.where(dy.any(axis=0), Vt[0, n:], 0.0)
        return cls.decompose(A0, b, u, v, conserved=conserved)

    @classmethod
    def decompose(cls, A0, b, u, v, *, conserved=None) -> RankOneFamily | None:
        n = A0.shape[0]
        conserved = np.zeros((0, n)) if conserved is None else np.array(np.atleast_2d(conserved), dtype=float)
        for c in conserved:
            scale = CLAIM_CHECK * np.linalg.norm(c)  # a momentum row is at round-off, ~1e-16, a torque at 1
            if np.linalg.norm(c @ A0) > scale * np.linalg.norm(A0) or abs(c @ b) > scale * np.linalg.norm(b):
                raise ValueError("a row given as conserved is not conserved by the family")
        rows, P = _structural_reduction(A0, b, u, v, conserved)
        Ar, br, ur, vr = A0[rows] @ P, b[rows], P.T @ u, P.T @ v
        r = len(rows)
        if r == 0:
            return None
        cyclic = np.flatnonzero(~Ar.any(axis=0))
        A, (scale, _) = scipy.linalg.matrix_balance(Ar, permute=False, separate=True)  # exact: powers of 2
        magnitude = np.sort(np.abs(np.linalg.eigvals(A)))
        m = 0
        for j in range(min(r - 1, _SLOW_MAX)):
            if magnitude[j + 1] >= _SLOW_GAP * magnitude[j]:
                m = j + 1
        rho = math.sqrt(magnitude[m - 1] * magnitude[m]) if m else -1.0
        T, Z, sdim = scipy.linalg.schur(A, output="complex", sort=lambda z: abs(z) <= rho)
        if sdim != m:
            return None
        T11, T12, T22 = T[:m, :m], T[:m, m:], T[m:, m:]
        Y = scipy.linalg.solve_sylvester(T11, -T22, -T12) if m else np.zeros((0, r), complex)
        lam, V = np.linalg.eig(T22)
        conditioning = float(np.linalg.cond(V)) if len(lam) else 1.0
        bt, ut, vt = Z.conj().T @ (br / scale), Z.T @ (ur * scale), Z.T @ (vr * scale)  # u^T S Z: row vectors
        b1, b2 = bt[:m] - Y @ bt[m:], np.linalg.solve(V, bt[m:])
        u2, v2 = (ut[:m] @ Y + ut[m:]) @ V, (vt[:m] @ Y + vt[m:]) @ V
        u1, v1 = ut[:m], vt[:m]
        ru, rv = u2 * b2, v2 * b2
        if m:
            w, Vs = np.linalg.eig(T11)
            slow = np.linalg.cond(Vs)
            if slow <= _DIAGONAL_COND:  # not defective, nor nearly: one sum of residues
                conditioning = max(conditioning, float(slow))
                bs = np.linalg.solve(Vs, b1)
                lam, ru, rv = np.r_[lam, w], np.r_[ru, (u1 @ Vs) * bs], np.r_[rv, (v1 @ Vs) * bs]
                T11, b1, u1, v1 = np.zeros((0, 0), complex), b1[:0], u1[:0], v1[:0]
        trace = (float(np.trace(Ar)), float(ur @ br), float(vr @ br))
        return cls(A0, b, u, v, conserved, rows, P, Ar, br, ur, vr, cyclic, T11, b1, u1, v1, lam,
                   ru, rv, float(magnitude[-1]), float(np.linalg.norm(A, 1)), trace, conditioning)

    def __post_init__(self):
        ones = np.ones(len(self.lam))
        object.__setattr__(self, "_residues", np.stack([self.ru, self.rv], axis=1))
        object.__setattr__(self, "_residues_and_ones", np.stack([self.ru, self.rv, ones], axis=1))

    @property
    def residues(self) -> np.ndarray:
        """``[ru, rv]`` as columns, ``(r - m, 2)``."""
        return self._residues

    @property
    def deflated(self) -> int:
        """Structural zeros removed from the family (exact zeros at every gain)."""
        return self.A0.shape[0] - len(self.rows)

    def matrix(self, x: float, y: float) -> np.ndarray:
        """The full matrix ``A(x, y)``."""
        return self.A0 + np.outer(self.b, x * self.u + y * self.v)

    def reduced_matrices(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """The reduced matrices at the points ``(x[p], y[p])``, stacked ``(P, r, r)``."""
        k = np.asarray(x, float)[:, None] * self.ur[None, :] + np.asarray(y, float)[:, None] * self.vr[None, :]
        return self.Ar[None] + self.br[None, :, None] * k[:, None, :]

    def cyclic_zeros(self, x, y) -> np.ndarray:
        """The number of zero columns of the reduced matrix at each point (broadcast ``x``, ``y``): exact zeros
        there beyond the deflated ones."""
        x, y = np.asarray(x, float), np.asarray(y, float)
        out = np.zeros(np.broadcast(x, y).shape, int)
        for j in self.cyclic:
            out += (x * self.ur[j] + y * self.vr[j]) == 0.0
        return out

    def newton(self, z: np.ndarray, x: np.ndarray, y: np.ndarray, zeros=0) -> np.ndarray:
        """Newton corrections ``q(z) / q'(z)`` for roots ``z`` at gains ``x, y`` (1-D, one each), of
        ``q(s) / s^zeros`` with ``zeros`` roots at the origin deflated (a number, or one per root)."""
        W = np.subtract(z[:, None], self.lam[None, :])
        np.reciprocal(W, out=W)  # in place: one temporary fewer
        F = W @ self._residues_and_ones
        np.multiply(W, W, out=W)
        G = W @ self._residues  # -f' = k^T (s I - A_0)^-2 b
        if isinstance(y, float) and y == 0.0:  # a locus in x: the y terms are exact zeros
            f, df, trace = x * F[:, 0], x * G[:, 0], F[:, 2]
        else:
            f, df, trace = x * F[:, 0] + y * F[:, 1], x * G[:, 0] + y * G[:, 1], F[:, 2]
        m = len(self.b1)
        if m:
            S = self.S
            X = np.empty((m, len(z)), complex)
            X2 = np.empty_like(X)
            inv = 1.0 / (z[None, :] - np.diagonal(S)[:, None])
            for i in range(m - 1, -1, -1):
                X[i] = (self.b1[i] + S[i, i + 1 :] @ X[i + 1 :]) * inv[i]
                X2[i] = (X[i] + S[i, i + 1 :] @ X2[i + 1 :]) * inv[i]
            trace = trace + inv.sum(axis=0)
            f = f + x * (self.u1 @ X) + y * (self.v1 @ X)
            df = df + x * (self.u1 @ X2) + y * (self.v1 @ X2)
        if zeros if isinstance(zeros, int) else zeros.any():  # a number, or an array (one per root)
            trace = trace - zeros / z
        return 1.0 / (trace + df / (1.0 - f))


def trace_tolerance(z: np.ndarray, norm: float, floor: float) -> np.ndarray:
    """How far the sum of the roots ``z`` (one point per row) may be from the trace: ``_TRACE_TOL n eps``
    of the roots' and the matrix's size (``norm``), plus four times the sum of their certificate
    tolerances ``max(CERTIFY_RTOL |s|, floor)``.  Each root is accepted at its tolerance, and the
    computed secular function is itself only about that accurate at the Pade delay's fast pairs (their
    mirrored member 7e-12 relative off its own root): the default grid's roots summed to 3e-10 from the
    trace where ``64 n eps`` of their size is 2e-10.  A root lost altogether would pass only if smaller
    than this (1.5e-9 1/s on the default grid, next to the poles' floor of 1e-9 1/s); two approximations
    of one root are caught by the separation test."""
    z = np.atleast_2d(z)
    n = z.shape[1]
    size = np.abs(z).sum(axis=1) + norm
    accepted = np.maximum(CERTIFY_RTOL * np.abs(z), floor).sum(axis=1)
    return _TRACE_TOL * n * _EPS * size + 4.0 * accepted


def _mirrored(z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For the points (rows of ``z``) whose roots are exactly closed under conjugation: the flat
    indices of their lower-half-plane roots paired with their conjugates in the upper half, and of
    their real roots; the polynomial is real, so Newton steps keep that symmetry and only the upper
    half and the real axis need computing."""
    P, n = z.shape
    last = complex(np.inf, np.inf)  # sorts after every finite root
    if P == 1:  # one point (a locus value): the same, with less overhead
        w = z[0]
        positive, negative = w.imag > 0, w.imag < 0
        count = np.count_nonzero(positive)
        none = np.zeros(0, np.intp)
        if count != np.count_nonzero(negative):
            return none, none, none
        upper = np.argsort(np.where(positive, w, last))[:count]
        lower = np.argsort(np.where(negative, w.conj(), last))[:count]
        if (w[lower] != w[upper].conj()).any():
            return none, none, none
        return lower, upper, np.flatnonzero(~(positive | negative))
    positive, negative = z.imag > 0, z.imag < 0
    offset = (np.arange(P) * n)[:, None]
    upper = np.argsort(np.where(positive, z, last), axis=1) + offset  # numpy's complex order: real, imag
    lower = np.argsort(np.where(negative, z.conj(), last), axis=1) + offset
    count = positive.sum(axis=1)
    pair = np.arange(n)[None, :] < count[:, None]
    flat = z.ravel()
    symmetric = (count == negative.sum(axis=1)) & ~np.any(pair & (flat[lower] != flat[upper].conj()), axis=1)
    keep = pair & symmetric[:, None]
    return lower[keep], upper[keep], np.flatnonzero(~(positive | negative) & symmetric[:, None])


def _newton_one(family: RankOneFamily, z: np.ndarray, x: float, zeros: int, pairs=None) -> np.ndarray | None:
    """:func:`_newton` for one point at gains ``(x, 0)``, lean (a locus asks for one value at a time): the
    roots, or ``None`` unless certified the same way (converged within :data:`MAX_STEPS` steps, a root
    that stops contracting given up, separated, their sum the trace; the ``zeros`` last exact zeros).
    ``pairs``: :func:`_mirrored` of ``z`` when known (used when its last ``zeros`` are already zero)."""
    n = len(z)
    z = z.astype(complex)
    if pairs is None or z[n - zeros :].any():
        z[n - zeros :] = 0.0
        pairs = _mirrored(z[None])
    lower, upper, real = pairs
    if not (len(lower) or len(real)):  # not closed under conjugation: every root
        upper, real = np.flatnonzero(z.imag != 0), np.flatnonzero(z.imag == 0)
    real = real[real < n - zeros]
    floor = CERTIFY_FLOOR * max(family.radius, _TINY)
    active = np.concatenate([upper, real])
    on_axis = np.zeros(n, bool)
    on_axis[real] = True
    step = np.zeros(n)
    previous = np.full(n, np.inf)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for k in range(MAX_STEPS):
            if not len(active):
                break
            za = z[active]
            N = family.newton(za, x, 0.0, zeros)
            hit = ~np.isfinite(N)
            if hit.any():
                za[hit] += 0.25 * floor
                N[hit] = family.newton(za[hit], x, 0.0, zeros)
            N[on_axis[active]] = N[on_axis[active]].real
            z[active] = za - N
            step[active] = np.abs(N)
            active = active[~(step[active] <= np.maximum(CERTIFY_RTOL * np.abs(z[active]), floor))]
            if k >= _STALL_AFTER and (step[active] > 0.5 * previous[active]).any():
                return None
            previous[active] = step[active]
        if len(active) or (z[lower].imag == 0).any() or not np.isfinite(z).all():
            return None
        z[lower], step[lower] = z[upper].conj(), step[upper]
        if (z[upper].imag <= 0).any() or not _separated(z[None], step[None])[0]:
            return None
        trace = family.trace[0] + x * family.trace[1]
        if abs(z.sum() - trace) > trace_tolerance(z, family.norm, floor)[0]:
            return None
    return z


def _symmetrized(z: np.ndarray, *, pairs: bool = False):
    """Starting values ``z (P, r)`` made exactly closed under conjugation at the points where they are not
    (an extrapolation across a change of pairing: two real roots meeting): each value paired with the
    one nearest its conjugate (minimum total distance), a value paired with itself made real, a pair
    replaced by their mean and its conjugate; a point whose pairing is not mutual is left as it is.
    Newton's steps then keep the symmetry: real roots exactly real, pairs exactly conjugate.  With
    ``pairs``, also :func:`_mirrored` of the result (the same sets of indices; their order may differ)."""
    found = _mirrored(z)
    P, n = z.shape
    symmetric = np.zeros(P, bool)
    symmetric[np.concatenate(found) // n] = True
    if symmetric.all():
        return (z, found) if pairs else z
    z = z.copy()
    asymmetric = np.flatnonzero(~symmetric)
    for p in asymmetric:
        w = z[p]
        _, partner = linear_sum_assignment(np.abs(w[:, None] - w.conj()[None, :]))
        if not np.array_equal(partner[partner], np.arange(n)):
            continue
        z[p] = 0.5 * (w + w[partner].conj())  # exactly conjugate for a pair (IEEE sums commute), real alone
    if not pairs:
        return z
    # the points are independent in _mirrored and those that were not symmetric have no entries in ``found``:
    # add theirs, computed on the repaired values, in the whole array's flat indices
    more = _mirrored(z[asymmetric])
    return z, tuple(np.concatenate([f, asymmetric[m // n] * n + m % n]) for f, m in zip(found, more, strict=True))


def _newton(family: RankOneFamily, z: np.ndarray, x: np.ndarray, y: np.ndarray, zeros=0, pairs=None
            ) -> tuple[np.ndarray, np.ndarray]:
    """Newton steps on every root ``z (P, r)`` at gains ``x, y (P,)`` until each correction is below the
    certification tolerance; returns the roots and whether each point is certified: every root
    converged and separated from the others (so that the ``r`` distinct roots of the degree-``r``
    characteristic polynomial are all of them), and their sum equal to the trace of the matrix.  The last
    ``zeros`` roots of each point (a number, or one per point) are exact zeros, deflated; ``pairs``:
    :func:`_mirrored` of ``z`` when known (with those zeros already exactly zero)."""
    P, n = z.shape
    zeros = np.broadcast_to(np.asarray(zeros, int), (P,))
    floor = CERTIFY_FLOOR * max(family.radius, _TINY)
    at_origin = np.arange(n)[None, :] >= (n - zeros)[:, None]
    if pairs is None or np.any(z[at_origin] != 0):
        z = np.where(at_origin, 0.0, z).astype(complex)
        pairs = _mirrored(z)
    z = z.astype(complex, copy=True)
    lower, upper, real = pairs
    z = z.ravel()
    xs, ys, zs = np.repeat(x, n), np.repeat(y, n), np.repeat(zeros, n)
    step = np.full(z.shape, np.inf)
    fixed = at_origin.ravel()
    step[fixed] = 0.0  # the roots at the origin (exact zeros) stay
    mirror = np.full(len(z), -1)  # the upper-half-plane root whose conjugate each lower one is
    mirror[lower] = upper
    active = np.flatnonzero(~fixed & (mirror < 0))
    on_axis = np.zeros(len(z), bool)
    on_axis[real] = True
    on_axis[fixed] = False
    turned = np.zeros(P, bool)
    paired = np.zeros(len(z), bool)  # the upper roots of the conjugate pairs
    paired[upper] = True
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        given_up, age = np.zeros(0, int), np.zeros(len(z), int)
        for _ in range(2 * MAX_STEPS):  # MAX_STEPS for each root, counted again for a pair restarted
            exhausted = age[active] >= MAX_STEPS
            if exhausted.any():
                given_up, active = np.concatenate([given_up, active[exhausted]]), active[~exhausted]
            if not len(active):
                break
            age[active] += 1
            previous = step[active]
            za = z[active]
            N = family.newton(za, xs[active], ys[active], zs[active])
            hit = ~np.isfinite(N)  # a root exactly at an open-loop eigenvalue: evaluate next to it
            if hit.any():
                za[hit] += 0.25 * floor
                N[hit] = family.newton(za[hit], xs[active[hit]], ys[active[hit]], zs[active[hit]])
            N[on_axis[active]] = N[on_axis[active]].real  # a real root of a real polynomial stays real
            za -= N
            crossed_now = paired[active] & (za.imag < 0)
            if crossed_now.any():  # an upper root that crossed the axis: its conjugate, a root as well
                za[crossed_now] = za[crossed_now].conj()
            z[active] = za
            size = np.abs(N)
            step[active] = size
            going = ~(size <= np.maximum(CERTIFY_RTOL * np.abs(za), floor))
            stalled = (age[active] > _STALL_AFTER) & (size > 0.5 * previous)
            active, stalled = active[going], stalled[going]
            if stalled.any():  # not contracting: a real start next to a complex pair, turned into one
                restarted, rest = _turned(z, step, on_axis, mirror, turned, paired, active[stalled], n)
                given_up = np.concatenate([given_up, rest])
                age[restarted] = 0
                active = np.union1d(active[~stalled], restarted)
                active = active[mirror[active] < 0]
        lower = np.flatnonzero(mirror >= 0)
        upper = mirror[lower]
        crossed = point_of(upper[z[upper].imag <= 0], n)
        z[lower], step[lower] = z[upper].conj(), step[upper]
        z, step = z.reshape(P, n), step.reshape(P, n)
        ok = np.all(np.isfinite(z), axis=1)
        ok[point_of(active, n)] = False
        ok[point_of(given_up, n)] = False
        ok[crossed] = False
        ok &= _separated(z, step)
        trace = family.trace[0] + x * family.trace[1] + y * family.trace[2]
        ok &= np.abs(z.sum(axis=1) - trace) <= trace_tolerance(z, family.norm, floor)
    return z, ok


def _turned(z, step, on_axis, mirror, turned, paired, stalled, n) -> tuple[np.ndarray, np.ndarray]:
    """Stalled real roots restarted as complex pairs (Newton's method from a real start stays real, so it
    cannot reach a complex pair): each with the nearest other real root of its point, from their mean
    plus and minus ``i`` half their distance, once per point (``turned``).  Returns the restarted roots
    (the upper one of each new pair) and the stalled roots not restarted."""
    restarted, rest = [], []
    for a in stalled:
        if mirror[a] >= 0:
            continue  # the partner of a pair just formed
        p = a // n
        others = np.flatnonzero(on_axis[p * n : (p + 1) * n]) + p * n
        others = others[others != a]
        if turned[p] or not on_axis[a] or not len(others):
            rest.append(a)
            continue
        b = others[np.argmin(np.abs(z[others] - z[a]))]
        middle, half = 0.5 * (z[a].real + z[b].real), 0.5 * abs(z[a].real - z[b].real)
        half = max(half, 1e-3 * abs(middle))
        z[a], z[b] = complex(middle, half), complex(middle, -half)
        on_axis[a] = on_axis[b] = False
        mirror[b], step[a], step[b], turned[p], paired[a] = a, np.inf, np.inf, True, True
        restarted.append(a)
    return np.array(restarted, int), np.array(rest, int)


def _separated(z: np.ndarray, step: np.ndarray) -> np.ndarray:
    """Whether each root of each point is :data:`SEPARATION` times its last step away from the roots
    next to it in the order of real, then imaginary part (:data:`_NEIGHBOURS` each side: a pair of
    near-coincident roots has near-equal real parts, so it is among them).  Exact zeros (step 0) are
    exempt among themselves: they are the deflated roots, counted, not found."""
    P, n = z.shape
    order = np.argsort(z, axis=1) + (np.arange(P) * n)[:, None]  # numpy's complex order: real, imag
    zs, ss = z.ravel()[order], SEPARATION * step.ravel()[order]
    bad = np.zeros(P, bool)
    for k in range(1, min(_NEIGHBOURS, n - 1) + 1):
        bad |= (np.abs(zs[:, k:] - zs[:, :-k]) < np.maximum(ss[:, k:], ss[:, :-k])).any(axis=1)
    return ~bad


def point_of(flat_index: np.ndarray, n: int) -> np.ndarray:
    return np.unique(flat_index // n)


@dataclass(frozen=True)
class GridPoles:
    """Closed-loop poles over a grid of two gains.

    Attributes
    ----------
    poles : ndarray (len(x), len(y), n) complex
        ``poles[i, j]``: every pole at ``(x[i], y[j])`` (1/s), unordered; the structural zeros exactly 0.
    fallbacks : int
        Grid points whose roots the tracking could not certify, computed by the dense eigenvalue
        fallback instead.
    points : int
        Grid points in all.
    reseeded : int
        Grid points whose roots were certified from the dense eigenvalues as starting values (the first
        row, and a point whose tracked start did not converge) rather than from the tracking.
    """

    poles: np.ndarray
    fallbacks: int
    points: int
    reseeded: int = 0


def _matched(previous: np.ndarray, new: np.ndarray) -> np.ndarray:
    """``new`` reordered to follow ``previous`` (the extrapolation along the grid needs each column to
    be one root)."""
    rows, cols = linear_sum_assignment(np.abs(previous[:, None] - new[None, :]))
    out = np.empty_like(new)
    out[rows] = new[cols]
    return out


def _dense_poles(family: RankOneFamily, x: float, y: float) -> np.ndarray:
    """The fallback: every eigenvalue of ``A(x, y)`` by :func:`reactionboom.spectrum.structured_eigvals`
    (its zero columns and the family's conserved rows deflated to exact zeros, the rest by the dense QR
    algorithm; not refined, as the grid's own roots are not)."""
    return structured_eigvals(family.matrix(x, y), conserved=family.conserved if len(family.conserved) else None,
                              refine=False).astype(complex)


def _dense_seeds(family: RankOneFamily, x: np.ndarray, y: np.ndarray, zeros: np.ndarray) -> np.ndarray:
    """Starting values at the points ``(x[p], y[p])``: the dense eigenvalues of the reduced matrices (one
    batched call), the ``zeros[p]`` nearest the origin set to exact zeros at the end."""
    seeds = np.linalg.eigvals(family.reduced_matrices(x, y)).astype(complex)
    return np.array([_origin_last(row, k) for row, k in zip(seeds, zeros, strict=True)])


def _reduced_roots(family: RankOneFamily, poles: np.ndarray, zeros: int) -> np.ndarray:
    """The fallback's poles of the full matrix as the reduced problem's roots: the ``deflated`` structural
    zeros taken out, the ``zeros`` others nearest the origin last, exactly zero."""
    order = np.argsort(np.abs(poles), kind="stable")
    return _origin_last(poles[order[family.deflated :]], zeros)


def grid_poles(family: RankOneFamily, x: np.ndarray, y: np.ndarray) -> GridPoles:
    """Poles of ``family.matrix(x[i], y[j])`` for every ``i, j``.

    Each row ``i`` is tracked from the previous two (linear extrapolation in ``x``), all its points at
    once.  A point that is not certified is retried from the dense eigenvalues of its (reduced) matrix
    as starting values (above :data:`_DENSE_FIRST_ROW` states first from its neighbour in the row,
    extrapolated in ``y``), and only then computed by the dense fallback; the first row starts from the
    dense eigenvalues (above :data:`_DENSE_FIRST_ROW` states: at its first point, then tracked along
    ``y``).  The structural zeros are removed from the family before (:class:`RankOneFamily`); a zero
    column of the reduced matrix at a point (:meth:`RankOneFamily.cyclic_zeros`) and the roots that stay
    within :data:`ORIGIN_RTOL` of the origin at the grid's middle point are exact zeros there,
    deflated from the secular equation."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    n, r = family.A0.shape[0], len(family.rows)
    extra = family.cyclic_zeros(x[:, None], y[None, :])
    i0, j0 = len(x) // 2, len(y) // 2
    middle = np.linalg.eigvals(family.reduced_matrices(x[i0 : i0 + 1], y[j0 : j0 + 1])[0])
    counted = int(np.count_nonzero(np.abs(middle) <= ORIGIN_RTOL * family.radius)) - int(extra[i0, j0])
    zeros = np.minimum(extra + max(counted, 0), r)
    out = np.empty((len(x), len(y), r), complex)
    fallbacks = reseeded = 0
    for i, xi in enumerate(x):
        xs = np.full(len(y), xi)
        if i == 0 and r <= _DENSE_FIRST_ROW:  # seeds: dense eigenvalues of the whole row, one batched call
            start, fresh = None, np.ones(len(y), bool)
            z, ok = _newton(family, _dense_seeds(family, xs, y, zeros[0]), xs, y, zeros[0])
        elif i == 0:  # seed the first point only and track along the row
            start, fresh = None, np.zeros(len(y), bool)
            z, ok = np.empty((len(y), r), complex), np.zeros(len(y), bool)
            seed, certified = _newton(family, _dense_seeds(family, xs[:1], y[:1], zeros[0, :1]), xs[:1], y[:1],
                                      zeros[0, :1])
            if certified[0]:
                z[0], ok[0], fresh[0] = seed[0], True, True
        else:
            start = _extrapolated(x[max(i - _ORDER, 0) : i], out[max(i - _ORDER, 0) : i], xi)
            fresh = zeros[i] != zeros[i - 1]  # a root arrives at or leaves the origin: no prediction for it
            seeds, pairs = _symmetrized(start, pairs=True)
            if fresh.any():
                seeds, pairs = seeds.copy(), None
                seeds[fresh] = _dense_seeds(family, xs[fresh], y[fresh], zeros[i, fresh])
            z, ok = _newton(family, seeds, xs, y, zeros[i], pairs)
        reseeded += int(np.count_nonzero(fresh & ok))
        bad = np.flatnonzero(~ok)
        if r > _DENSE_FIRST_ROW:
            for j in bad:
                found = _along_row(family, xi, y, j, z, ok, zeros[i, j])
                if found is not None:
                    z[j], ok[j] = found, True
            bad = np.flatnonzero(~ok)
        if len(bad):
            seeds = _dense_seeds(family, xs[bad], y[bad], zeros[i, bad])
            again, certified = _newton(family, seeds, xs[bad], y[bad], zeros[i, bad])
            reseeded += int(np.count_nonzero(certified))
            for j, roots, good in zip(bad, again, certified, strict=True):
                if not good:
                    roots = _reduced_roots(family, _dense_poles(family, xi, y[j]), zeros[i, j])
                    fallbacks += 1
                z[j] = roots if start is None else _matched(start[j], roots)
        out[i] = z
    if fallbacks:
        _LOG.info("%d of %d grid points fell back to dense eigenvalues", fallbacks, len(x) * len(y))
    poles = np.concatenate([out, np.zeros((len(x), len(y), n - r), complex)], axis=2)
    return GridPoles(poles, fallbacks, len(x) * len(y), reseeded)


def _extrapolated(xs: np.ndarray, rows: np.ndarray, xi: float) -> np.ndarray:
    """The roots at ``xi`` predicted from ``rows`` (the last rows, at ``xs``): Lagrange extrapolation through
    them (distinct ``xs`` only)."""
    keep = [k for k in range(len(xs)) if k == len(xs) - 1 or xs[k] != xs[k + 1]]  # the last of equal ones
    xs, rows = xs[keep], rows[keep]
    out = np.zeros_like(rows[-1])
    for a in range(len(xs)):
        weight = 1.0
        for c in range(len(xs)):
            if c != a:
                weight *= (xi - xs[c]) / (xs[a] - xs[c])
        out += weight * rows[a]
    return out


def _origin_last(roots: np.ndarray, zeros: int) -> np.ndarray:
    """``roots`` with the ``zeros`` nearest the origin moved to the end and set to exactly zero."""
    order = np.argsort(-np.abs(roots), kind="stable")
    out = roots[order]
    if zeros:
        out[-zeros:] = 0.0
    return out


def _along_row(family: RankOneFamily, xi: float, y: np.ndarray, j: int, z: np.ndarray, ok: np.ndarray, zeros: int):
    """The roots at ``(xi, y[j])`` tracked from the certified neighbours ``j - 1`` (and ``j - 2``) of the
    row, or ``None``."""
    if j == 0 or not ok[j - 1]:
        return None
    start = z[j - 1].copy()
    if j > 1 and ok[j - 2] and y[j - 1] != y[j - 2]:
        start += (z[j - 1] - z[j - 2]) * ((y[j] - y[j - 1]) / (y[j - 1] - y[j - 2]))
    roots, certified = _newton(family, start[None], np.array([xi]), y[j : j + 1], zeros)
    return roots[0] if certified[0] else None


class LocusPoles:
    """Poles of ``family.matrix(p, 0)`` at any value ``p`` of one gain, by the secular equation: what
    :func:`reactionboom.poles.track` calls (``poles=``) for a root locus in a gain of a rank-one family.

    A new value starts from the roots at the two computed values nearest to it (interpolated, or
    extrapolated, linearly in ``p``; the one alone, the first time from the dense eigenvalues of the
    reduced matrix), and is certified as a grid point is (:func:`_newton`).  A value that is not is
    retried from the dense eigenvalues of its reduced matrix (:attr:`reseeded`), then computed by the
    fallback (:func:`_dense_poles`, counted in :attr:`fallbacks`; :meth:`log` reports them at INFO in
    this module's log).  Each value is computed once (a value asked for again returns the same poles).

    Parameters
    ----------
    family : RankOneFamily
        The family; the gain is its ``x`` (``y = 0``).
    """

    def __init__(self, family: RankOneFamily):
        self.family = family
        self.fallbacks = 0
        self.reseeded = 0
        self._values: list[float] = []
        self._roots: list[np.ndarray] = []
        self._cache: dict[float, np.ndarray] = {}
        self._zeros = family.A0.shape[0] - len(family.rows)

    @classmethod
    def of(cls, A0: np.ndarray, dA: np.ndarray, *, conserved=None) -> LocusPoles | None:
        """For ``A(p) = A_0 + p dA``, or ``None`` unless ``dA`` is of rank one (:meth:`RankOneFamily.of`) and
        the decomposition is well conditioned (:data:`LOCUS_COND`)."""
        family = RankOneFamily.of(A0, dA, np.zeros_like(dA), conserved=conserved)
        return None if family is None or family.conditioning > LOCUS_COND else cls(family)

    @property
    def values(self) -> int:
        """How many values have been computed."""
        return len(self._values)

    def _prediction(self, p: float) -> np.ndarray | None:
        if not self._values:
            return None
        v = np.array(self._values)
        near = np.argpartition(np.abs(v - p), 1)[:2] if len(v) > 2 else np.argsort(np.abs(v - p), kind="stable")[:2]
        if len(near) == 1 or v[near[0]] == v[near[1]]:
            return self._roots[near[0]].copy()
        (a, b), (za, zb) = v[near], (self._roots[near[0]], self._roots[near[1]])
        return za + (zb - za) * ((p - a) / (b - a))

    def __call__(self, p: float) -> np.ndarray:
        p = float(p)
        if p in self._cache:
            return self._full(self._cache[p])
        family = self.family
        zeros = int(family.cyclic_zeros(p, 0.0))
        start = self._prediction(p)
        if start is None:
            roots = None
        else:
            seeds, pairs = _symmetrized(start[None], pairs=True)
            roots = _newton_one(family, seeds[0], p, zeros, pairs)
        if roots is None:  # the dense eigenvalues as starting values
            seeds = _dense_seeds(family, np.array([p]), np.zeros(1), np.array([zeros]))[0]
            roots = _newton_one(family, seeds, p, zeros)
            self.reseeded += int(roots is not None and start is not None)
            if roots is None:
                roots = _reduced_roots(family, _dense_poles(family, p, 0.0), zeros)
                self.fallbacks += 1
            if start is not None:
                roots = _matched(start, roots)
        self._cache[p] = roots
        self._values.append(p)
        self._roots.append(roots)
        return self._full(roots)

    def _full(self, roots: np.ndarray) -> np.ndarray:
        return np.concatenate([roots, np.zeros(self._zeros, complex)])

    def log(self, what: str = "locus values") -> None:
        """Report the fallbacks at INFO in this module's log (nothing when there are none)."""
        if self.fallbacks:
            _LOG.info("%d of %d %s fell back to dense eigenvalues", self.fallbacks, len(self._values), what)
