"""Closed-loop poles of a rank-one gain family by a secular equation, tracked over a grid.

A loop closed through one input column ``b`` gives ``A(x, y) = A_0 + b (x u + y v)^T``: a rank-one
update of the open loop for every pair of gains (the gimbal loop's ``K_B, D_B``: ``T_B`` enters through
one column of the closed-loop matrix).  Its characteristic function is

    ``q(s) = det(s I - A(x, y)) = det(s I - A_0) (1 - k^T (s I - A_0)^-1 b)``,   ``k = x u + y v``,

evaluated in O(n) per root from one decomposition of ``A_0``: the eigenvalues near the origin (the
rigid modes, the wheel and the librations, defective or nearly so: a Jordan block at ``s = 0`` with the
orbit off) stay together in a small block in complex Schur form, decoupled from the rest by a Sylvester
equation, and the rest (the flexible modes, well separated) is diagonalised.  The poles are the roots
of ``q``: Newton steps, all roots of a row of the grid at once, from the poles at the previous two rows
extrapolated linearly.  ``q`` itself has no poles (the factor ``det(s I - A_0)`` cancels those of the
secular term), so a root next to an open-loop eigenvalue with a tiny residue is found as well.

Certification.  A point's roots are accepted when every Newton correction has fallen below
:data:`CERTIFY_RTOL` of its root (floored at :data:`CERTIFY_FLOOR` times the spectral radius) within
:data:`MAX_STEPS` steps, every root is :data:`SEPARATION` times its last correction away from its
neighbours (two approximations converged to one root fail this), and the roots sum to the trace of
the matrix (to :data:`_TRACE_TOL` ``n eps`` of their size: a root lost or found twice fails this); then
the ``n`` distinct roots of the degree-``n`` polynomial ``q`` are all of them.  A point that fails is
retried from its neighbour in the row, then computed by ``numpy.linalg.eigvals`` of its matrix
(:func:`_dense_poles`, the one fallback), and counted (:attr:`GridPoles.fallbacks`, and a message in
this module's log at level INFO).  Roots at the origin for every gain (the free wheel; the conserved
momentum with the orbit off) are deflated, ``q(s) / s^k``, and reported as exact zeros.  Only the
upper half-plane and the real axis are iterated: ``q`` is real, so the conjugates follow.

Accuracy.  The roots are those of one backward-stable decomposition of the balanced open loop
(error ``~ n eps ||A_0||`` in the matrix, once) rather than of a fresh dense eigenvalue problem at each
point: against 30-digit eigenvalues of the default model the slow poles (librations, the gimbal's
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

from .spectrum import structured_eigvals

__all__ = ["CERTIFY_RTOL", "ORIGIN_RTOL", "GridPoles", "RankOneFamily", "grid_poles"]

_EPS = np.finfo(float).eps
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
#: The slow block holds the eigenvalues below the widest gap (a ratio of at least this) in ``|s|``
#: among the smallest :data:`_SLOW_MAX` of them.
_SLOW_GAP = 100.0
_SLOW_MAX = 16
#: The roots' sum must match the trace to this many ``n eps`` of the roots' and the matrix's size.
_TRACE_TOL = 64.0
#: Up to this many states the first row is seeded by one batched dense eigenvalue call (cheaper than
#: tracking it point by point, where the per-call overhead dominates); above, point by point.
_DENSE_FIRST_ROW = 80
#: Neighbours in the real-part order checked for separation.
_NEIGHBOURS = 4


def _dense_poles(A: np.ndarray) -> np.ndarray:
    """The fallback: every eigenvalue of ``A`` by :func:`reactionboom.spectrum.structured_eigvals` (the states
    whose column is exactly zero deflated to exact zeros, the rest by the dense QR algorithm; not refined,
    as the grid's own roots are not)."""
    return structured_eigvals(A, refine=False).astype(complex)


@dataclass(frozen=True)
class RankOneFamily:
    """``A(x, y) = A_0 + b (x u + y v)^T``, with ``A_0`` decomposed for the secular equation.

    Attributes
    ----------
    A0, b, u, v : ndarray
        The family (``b, u, v`` vectors of length ``n``).
    S : ndarray (m, m) complex
        Upper triangular: the slow block of ``A_0`` (eigenvalues near the origin), complex Schur form.
    b1, u1, v1 : ndarray (m,) complex
        ``b``, ``u``, ``v`` in the slow block's coordinates.
    lam : ndarray (n - m,) complex
        The other eigenvalues of ``A_0``.
    ru, rv : ndarray (n - m,) complex
        Their residues in ``u^T (s I - A_0)^-1 b`` and ``v^T (s I - A_0)^-1 b``.
    radius : float
        Spectral radius of ``A_0`` (1/s).
    norm : float
        1-norm of the balanced ``A_0`` (1/s).
    trace : tuple of float
        ``trace A(x, y) = trace[0] + x trace[1] + y trace[2]``.
    """

    A0: np.ndarray
    b: np.ndarray
    u: np.ndarray
    v: np.ndarray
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

    @classmethod
    def of(cls, A0: np.ndarray, dx: np.ndarray, dy: np.ndarray) -> RankOneFamily | None:
        """The family ``A_0 + x dx + y dy``, or ``None`` unless ``[dx, dy]`` is of rank one to round-off
        (one common column ``b``)."""
        n = A0.shape[0]
        U, sigma, Vt = np.linalg.svd(np.hstack([dx, dy]))
        if n == 0 or sigma[0] == 0.0 or (len(sigma) > 1 and sigma[1] > 8 * n * _EPS * sigma[0]):
            return None
        b = U[:, 0] * sigma[0]
        u, v = Vt[0, :n], Vt[0, n:]
        return cls.decompose(A0, b, u, v)

    @classmethod
    def decompose(cls, A0, b, u, v) -> RankOneFamily | None:
        n = A0.shape[0]
        A, (scale, _) = scipy.linalg.matrix_balance(A0, permute=False, separate=True)  # exact: powers of 2
        magnitude = np.sort(np.abs(np.linalg.eigvals(A)))
        m = 0
        for j in range(min(n - 1, _SLOW_MAX)):
            if magnitude[j + 1] >= _SLOW_GAP * magnitude[j]:
                m = j + 1
        rho = math.sqrt(magnitude[m - 1] * magnitude[m]) if m else -1.0
        T, Z, sdim = scipy.linalg.schur(A, output="complex", sort=lambda z: abs(z) <= rho)
        if sdim != m:
            return None
        T11, T12, T22 = T[:m, :m], T[:m, m:], T[m:, m:]
        Y = scipy.linalg.solve_sylvester(T11, -T22, -T12) if m else np.zeros((0, n), complex)
        lam, V = np.linalg.eig(T22)
        bt, ut, vt = Z.conj().T @ (b / scale), Z.T @ (u * scale), Z.T @ (v * scale)  # u^T S Z: row vectors
        b1, b2 = bt[:m] - Y @ bt[m:], np.linalg.solve(V, bt[m:])
        u2, v2 = (ut[:m] @ Y + ut[m:]) @ V, (vt[:m] @ Y + vt[m:]) @ V
        trace = (float(np.trace(A0)), float(u @ b), float(v @ b))
        return cls(A0, b, u, v, T11, b1, ut[:m], vt[:m], lam, u2 * b2, v2 * b2, float(magnitude[-1]),
                   float(np.linalg.norm(A, 1)), trace)

    @property
    def residues(self) -> np.ndarray:
        """``[ru, rv]`` as columns, ``(n - m, 2)``."""
        return self._residues

    def __post_init__(self):
        object.__setattr__(self, "_residues", np.stack([self.ru, self.rv], axis=1))

    def matrix(self, x: float, y: float) -> np.ndarray:
        return self.A0 + np.outer(self.b, x * self.u + y * self.v)

    def newton(self, z: np.ndarray, x: np.ndarray, y: np.ndarray, zeros: int = 0) -> np.ndarray:
        """Newton corrections ``q(z) / q'(z)`` for roots ``z`` at gains ``x, y`` (1-D, one each), of
        ``q(s) / s^zeros`` with ``zeros`` roots at the origin deflated."""
        W = 1.0 / (z[:, None] - self.lam[None, :])
        R = self.residues
        fu, fv = (W @ R).T
        du, dv = ((W * W) @ R).T  # -f' = k^T (s I - A_0)^-2 b
        trace = W.sum(axis=1)
        f, df = x * fu + y * fv, x * du + y * dv
        m = len(self.b1)
        if m:
            S = self.S
            X = np.empty((m, len(z)), complex)
            X2 = np.empty_like(X)
            for i in range(m - 1, -1, -1):
                inv = 1.0 / (z - S[i, i])
                X[i] = (self.b1[i] + S[i, i + 1 :] @ X[i + 1 :]) * inv
                X2[i] = (X[i] + S[i, i + 1 :] @ X2[i + 1 :]) * inv
                trace += inv
            f += x * (self.u1 @ X) + y * (self.v1 @ X)
            df += x * (self.u1 @ X2) + y * (self.v1 @ X2)
        if zeros:
            trace -= zeros / z
        return 1.0 / (trace + df / (1.0 - f))


def _mirrored(z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For the points (rows of ``z``) whose roots are exactly closed under conjugation: the flat
    indices of their lower-half-plane roots paired with their conjugates in the upper half, and of
    their real roots; the polynomial is real, so Newton steps keep that symmetry and only the upper
    half and the real axis need computing."""
    P, n = z.shape
    flat = z.ravel()
    point = np.arange(P * n) // n
    lower, upper = np.flatnonzero(flat.imag < 0), np.flatnonzero(flat.imag > 0)
    even = np.bincount(point[lower], minlength=P) == np.bincount(point[upper], minlength=P)
    lower, upper = lower[even[point[lower]]], upper[even[point[upper]]]
    lower = lower[np.lexsort((-flat[lower].imag, flat[lower].real, point[lower]))]
    upper = upper[np.lexsort((flat[upper].imag, flat[upper].real, point[upper]))]
    symmetric = even.copy()
    symmetric[point[lower[flat[lower] != flat[upper].conj()]]] = False
    pairs = symmetric[point[lower]]
    real = np.flatnonzero((flat.imag == 0) & symmetric[point])
    return lower[pairs], upper[pairs], real


def _newton(family: RankOneFamily, z: np.ndarray, x: np.ndarray, y: np.ndarray, zeros: int = 0
            ) -> tuple[np.ndarray, np.ndarray]:
    """Newton steps on every root ``z (P, n)`` at gains ``x, y (P,)`` until each correction is below the
    certification tolerance; returns the roots and whether each point is certified: every root
    converged and separated from the others (so that the ``n`` distinct roots of the degree-``n``
    characteristic polynomial are all of them), and their sum equal to the trace of the matrix."""
    P, n = z.shape
    floor = CERTIFY_FLOOR * max(family.radius, np.finfo(float).tiny)
    lower, upper, real = _mirrored(z)
    z = z.ravel().astype(complex)
    xs, ys = np.repeat(x, n), np.repeat(y, n)
    step = np.full(z.shape, np.inf)
    skip = np.zeros(len(z), bool)
    skip[lower] = True
    skip.reshape(P, n)[:, n - zeros :] = True  # the roots at the origin (exact zeros) stay
    step.reshape(P, n)[:, n - zeros :] = 0.0
    active = np.flatnonzero(~skip)
    on_axis = np.zeros(len(z), bool)
    on_axis[real] = True
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for _ in range(MAX_STEPS):
            if not len(active):
                break
            za = z[active]
            N = family.newton(za, xs[active], ys[active], zeros)
            hit = ~np.isfinite(N)  # a root exactly at an open-loop eigenvalue: evaluate next to it
            if hit.any():
                za[hit] += 0.25 * floor
                N[hit] = family.newton(za[hit], xs[active[hit]], ys[active[hit]], zeros)
            N[on_axis[active]] = N[on_axis[active]].real  # a real root of a real polynomial stays real
            z[active] = za - N
            step[active] = np.abs(N)
            active = active[~(step[active] <= np.maximum(CERTIFY_RTOL * np.abs(z[active]), floor))]
        crossed = point_of(upper[z[upper].imag <= 0], n)
        z[lower], step[lower] = z[upper].conj(), step[upper]
        z, step = z.reshape(P, n), step.reshape(P, n)
        ok = np.all(np.isfinite(z), axis=1)
        ok[point_of(active, n)] = False
        ok[crossed] = False
        ok &= _separated(z, step)
        trace = family.trace[0] + x * family.trace[1] + y * family.trace[2]
        size = np.abs(z).sum(axis=1) + family.norm
        ok &= np.abs(z.sum(axis=1) - trace) <= _TRACE_TOL * n * _EPS * size
    return z, ok


def _separated(z: np.ndarray, step: np.ndarray) -> np.ndarray:
    """Whether each root of each point is :data:`SEPARATION` times its last step away from the roots
    next to it in the order of real, then imaginary part (:data:`_NEIGHBOURS` each side: a pair of
    near-coincident roots has near-equal real parts, so it is among them)."""
    P, n = z.shape
    order = np.lexsort((z.imag, z.real), axis=1)
    zs, ss = np.take_along_axis(z, order, axis=1), np.take_along_axis(step, order, axis=1)
    ok = np.ones(P, bool)
    for k in range(1, min(_NEIGHBOURS, n - 1) + 1):
        gap = np.abs(zs[:, k:] - zs[:, :-k])
        ok &= np.all(gap >= SEPARATION * np.maximum(ss[:, k:], ss[:, :-k]), axis=1)
    return ok


def point_of(flat_index: np.ndarray, n: int) -> np.ndarray:
    return np.unique(flat_index // n)


@dataclass(frozen=True)
class GridPoles:
    """Closed-loop poles over a grid of two gains.

    Attributes
    ----------
    poles : ndarray (len(x), len(y), n) complex
        ``poles[i, j]``: every pole at ``(x[i], y[j])`` (1/s), unordered.
    fallbacks : int
        Grid points whose roots the tracking could not certify, computed by the dense eigenvalue
        fallback instead.
    points : int
        Grid points in all.
    """

    poles: np.ndarray
    fallbacks: int
    points: int


def _matched(previous: np.ndarray, new: np.ndarray) -> np.ndarray:
    """``new`` reordered to follow ``previous`` (the extrapolation along the grid needs each column to
    be one root)."""
    rows, cols = linear_sum_assignment(np.abs(previous[:, None] - new[None, :]))
    out = np.empty_like(new)
    out[rows] = new[cols]
    return out


def grid_poles(family: RankOneFamily, x: np.ndarray, y: np.ndarray) -> GridPoles:
    """Poles of ``family.matrix(x[i], y[j])`` for every ``i, j``.

    Each row ``i`` is tracked from the previous two (linear extrapolation in ``x``), all its points at
    once.  A point that is not certified is retried from its neighbour in the row (extrapolated in
    ``y``), and only then computed by the dense fallback; the first row starts from the dense
    eigenvalues at its first point, polished, and is tracked along ``y``.  Roots at the origin for
    every gain (conserved quantities: the free wheel, the total momentum with the orbit off), counted
    at the grid's middle point (within :data:`ORIGIN_RTOL` of the spectral radius), are exact zeros,
    deflated from the secular equation."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    n = family.A0.shape[0]
    middle = _dense_poles(family.matrix(x[len(x) // 2], y[len(y) // 2]))
    zeros = int(np.count_nonzero(np.abs(middle) <= ORIGIN_RTOL * family.radius))
    out = np.empty((len(x), len(y), n), complex)
    fallbacks = 0
    for i, xi in enumerate(x):
        if i == 0 and n <= _DENSE_FIRST_ROW:  # seeds: dense eigenvalues of the whole row, one batched call
            start = None
            rows = xi * family.u[None, :] + y[:, None] * family.v[None, :]  # k^T at each point
            seeds = np.linalg.eigvals(family.A0 + family.b[None, :, None] * rows[:, None, :]).astype(complex)
            seeds = np.array([_origin_last(row, zeros) for row in seeds])
            z, ok = _newton(family, seeds, np.full(len(y), xi), y, zeros)
        elif i == 0:  # seed the first point only and track along the row
            start, z, ok = None, np.empty((len(y), n), complex), np.zeros(len(y), bool)
            seed, certified = _newton(family, _origin_last(_dense_poles(family.matrix(xi, y[0])), zeros)[None],
                                      x[:1], y[:1], zeros)
            z[0], ok[0] = (seed[0], True) if certified[0] else (z[0], False)
        else:
            start = out[i - 1].copy()
            if i > 1 and x[i - 1] != x[i - 2]:
                start += (out[i - 1] - out[i - 2]) * ((xi - x[i - 1]) / (x[i - 1] - x[i - 2]))
            z, ok = _newton(family, start, np.full(len(y), xi), y, zeros)
        for j in np.flatnonzero(~ok):
            found = _along_row(family, xi, y, j, z, ok, zeros)
            if found is None:
                found = _origin_last(_dense_poles(family.matrix(xi, y[j])), zeros)
                fallbacks += 1
            z[j] = found if start is None else _matched(start[j], found)
            ok[j] = True
        out[i] = z
    if fallbacks:
        _LOG.info("%d of %d grid points fell back to dense eigenvalues", fallbacks, len(x) * len(y))
    return GridPoles(out, fallbacks, len(x) * len(y))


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
