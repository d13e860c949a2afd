"""Eigenvalues of a state matrix with its conserved quantities removed exactly: exact slow poles.

Pure numpy/scipy (a low layer: :mod:`reactionboom.poles` and every analysis use it).  See
docs/numerical-methods.md, 'Poles next to the conserved momentum'.

Why.  With the orbit off the satellite's total angular momentum is conserved and, with the boom angle
not fed back, that angle is a cyclic coordinate: the closed-loop state matrix has a defective (Jordan)
zero eigenvalue.  ``numpy.linalg.eigvals`` is normwise backward stable, so a pole ``s`` comes out with
an absolute error of about ``eps ||A|| kappa(s)``; with ``||A||`` set by the stiffest boom mode (1e9
1/s^2 at 30 modes) the poles next to the origin are lost: the slow real pole of the gimbal loop at
``D_B = 100 N m s`` (-3.31254e-5 1/s) came out 2 % off at 30 modes and the Jordan partner of the
rigid zero at +7e-7 1/s.

How (:func:`spectrum`, :func:`structured_eigvals`):

1. **Right null vectors from structure.**  A state column that is exactly zero (a cyclic coordinate:
   the boom angle ``beta`` with the orbit off, a free wheel's speed ``omega_w``) is an exact eigenvector
   of the eigenvalue 0: the state is dropped (its row and column) and an exact ``0j`` reported, labelled
   with the state's name.
2. **Left null vectors from the physics.**  A conserved quantity ``c^T x`` (``c^T A = 0`` in exact
   arithmetic: the momentum integrals of :func:`momentum_rows`) is eliminated by the change of
   coordinates ``z_k = c^T x`` (pivot ``k`` the largest ``|c_k|``): on the invariant subspace
   ``c^T x = 0`` the state matrix is ``A[-k, -k] - A[-k, k] c[-k]^T / c_k`` (a rank-one Schur
   complement, the Routh reduction of the cyclic coordinate), and ``z_k`` adds an exact ``0j``.  The
   elimination keeps the matrix's entries (no rotation mixes the stiff rows into the slow ones), so
   the rounding it adds is entrywise.  A conserved quantity that involves a dropped state is first
   combined with the others so it does not (the total momentum less the free wheel's).
3. **Refinement.**  ``eigvals`` of the reduced matrix is still normwise accurate only (measured below
   ``3e-2 eps ||A||_1 / |s|`` relative); every pole with ``eps ||A||_1 / |s| > REFINE_BOUND`` is
   refined by Newton's method on the eigenpair of the *given* matrix (:func:`refine_eigenvalues`:
   bordered Jacobian factored once in double, the residual ``A x - s x`` in double-double by an
   error-free splitting) until the correction is below :data:`REFINE_RTOL` of ``|s|``.  The last
   correction is the error estimate (:attr:`Spectrum.refine_error`).

The result has the same number of eigenvalues as ``A`` (exact zeros included), a real matrix's
complex poles in exact conjugate pairs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .errors import ParameterError

#: A pole is refined when the first-order normwise error bound of ``eigvals``, ``eps ||A||_1 / |s|``
#: (relative), exceeds this (module docstring, 'Refinement'): measured errors of the unrefined poles
#: stay below 3e-2 of that bound (40 cases, 4-60 modes), so an unrefined pole is within 1e-9 of the
#: exact eigenvalue, an order under the package's 1e-8 requirement (docs/verification.md, 'Slow poles').
REFINE_BOUND = 3e-8
#: Newton stops when the correction is below this fraction of ``|s|``.
REFINE_RTOL = 1e-14
#: Most Newton steps per pole.
REFINE_STEPS = 8
#: A momentum row ``c`` counts as conserved when every column of ``|c^T A|`` is within this multiple of
#: the round-off of the solve that made ``A`` from the mass matrix ``m``: ``n eps max_i (|m| |A_v|)_i``,
#: ``A_v`` the acceleration rows (:func:`momentum_rows`; conserved rows measured at 0.05 of it or less,
#: a wheel torque or the orbit at 1e11 and more).
CONSERVED_CHECK = 16.0
#: :func:`spectrum` refuses a given conserved row ``c`` with ``|c^T A| > CLAIM_CHECK |c| ||A||_F``.
CLAIM_CHECK = 1e-10


@dataclass(frozen=True, eq=False)
class Spectrum:
    """Eigenvalues of a state matrix, with its exact zeros and where they come from.

    Attributes
    ----------
    values : ndarray (n,) complex
        Every eigenvalue (1/s): the exact zeros first (``0j``), then the rest (conjugate pairs adjacent).
    zero_labels : tuple of str
        Why each exact zero is one, in the order of ``values``: the name of a state whose column is
        zero (a cyclic coordinate) or of a conserved quantity.
    refined : int
        How many poles were refined by Newton's method (a conjugate pair counts once).
    refine_error : float
        Largest relative size of a refined pole's last Newton correction (0 when none was refined).
    """

    values: np.ndarray
    zero_labels: tuple[str, ...]
    refined: int
    refine_error: float

    @property
    def n_zero(self) -> int:
        """Number of exact zeros."""
        return len(self.zero_labels)


def free_of_dropped(zero, rows: np.ndarray, names: list[str]) -> tuple[np.ndarray, list[str]]:
    """The conserved rows made free of the dropped states ``zero`` (pivoting on the largest entry of
    each dropped state's column: that conserved quantity is used up by the zero eigenvalue it shares);
    ``(rows, names)`` of those left.  Also the first step of :mod:`reactionboom.secular`'s reduction."""
    rows, names = rows.copy(), list(names)
    for j in zero:
        if not len(rows):
            break
        col = rows[:, j]
        if not col.any():
            continue
        p = int(np.argmax(np.abs(col)))
        others = [i for i in range(len(rows)) if i != p]
        new = rows[others] - np.outer(col[others] / col[p], rows[p])
        new[:, j] = 0.0
        rows, names = new, [names[i] for i in others]
    return rows, names


def _check_conserved(A: np.ndarray, c: np.ndarray, name: str):
    """Refuse a row that is plainly not conserved (``|c^T A| > CLAIM_CHECK |c| ||A||``, normwise)."""
    residual = float(np.linalg.norm(c @ A))
    if residual > CLAIM_CHECK * float(np.linalg.norm(c)) * float(np.linalg.norm(A, 2 if A.size < 4 else "fro")):
        raise ParameterError(f"{name} is not conserved by this matrix (|c^T A| = {residual:.3g})")


def _reduce(A: np.ndarray, conserved: np.ndarray, names: list[str]):
    """``(reduced matrix, indices of the zero columns, labels of the conserved zeros)``: steps 1-2 of the
    module docstring."""
    is_zero = ~A.any(axis=0)
    zero = np.flatnonzero(is_zero)
    if not len(conserved) and not len(zero):
        return A, zero, []
    rows, row_names = free_of_dropped(zero, conserved, names)
    keep = np.flatnonzero(~is_zero)
    B = A[np.ix_(keep, keep)] if len(zero) else A
    rows = rows[:, keep]
    labels = []
    for i in range(len(rows)):
        c = rows[i]
        if not c.any():
            continue
        _check_conserved(B, c, row_names[i])
        k = int(np.argmax(np.abs(c)))
        rest = np.arange(len(c)) != k
        w = c[rest] / c[k]
        B = B[np.ix_(rest, rest)] - np.outer(B[rest, k], w)
        rows = rows[:, rest] - np.outer(rows[:, k], w)  # the others on the subspace c^T x = 0
        labels.append(row_names[i])
    return B, zero, labels


# --- refinement: Newton on the eigenpairs with residuals in double-double -------------------------------
#: LU factorisation and solve (LAPACK getrf/getrs) by dtype character: the wrappers of scipy.linalg cost
#: more than a small solve.
_LAPACK = {c: scipy.linalg.get_lapack_funcs(("getrf", "getrs"), dtype=np.dtype(c)) for c in "dD"}
_SPLIT = 134217729.0  # 2^27 + 1: Dekker's splitting of a double into two 26-bit halves


def _two_sum(a, b):
    """``(a + b, error)`` exactly (Knuth's TwoSum)."""
    s = a + b
    bb = s - a
    return s, (a - (s - bb)) + (b - bb)


def _two_prod(a, b):
    """``(a b, error)`` exactly (Dekker's TwoProduct; no overflow for the package's magnitudes)."""
    p = a * b
    ca, cb = _SPLIT * a, _SPLIT * b
    a1, b1 = ca - (ca - a), cb - (cb - b)
    a2, b2 = a - a1, b - b1
    return p, ((a1 * b1 - p) + a1 * b2 + a2 * b1) + a2 * b2


def _slices(a: np.ndarray, axis: int, beta: int, pieces: int = 3) -> list[np.ndarray]:
    """``a`` as a sum of ``pieces`` arrays whose leading ones carry ``53 - beta`` bits each, aligned along
    ``axis`` (Ozaki's error-free splitting): products of slices summed over ``n <= 2^(2 beta - 53)``
    terms are exact in double."""
    out, rest = [], a
    for _ in range(pieces - 1):
        m = np.max(np.abs(rest), axis=axis, keepdims=True)
        sigma = np.exp2(np.ceil(np.log2(np.where(m > 0.0, m, 1.0))) + beta)
        hi = (rest + sigma) - sigma
        out.append(hi)
        rest = rest - hi
    out.append(rest)
    return out


class _DoubleDoubleProduct:
    """``A @ (X_hi + X_lo)`` to about ``2^-90 |A| |X|`` with nine BLAS products: ``A`` and ``X_hi`` split
    error-free (:func:`_slices`), every slice product exact, summed by TwoSum; ``A @ X_lo`` in double.
    The residual precision of the refinement, the same on every machine (no extended ``longdouble``)."""

    def __init__(self, A: np.ndarray):
        self.A = A
        self.beta = math.ceil((53 + math.log2(max(A.shape[0], 2))) / 2) + 1
        self.A_slices = _slices(A, 1, self.beta)

    def __call__(self, hi: np.ndarray, lo: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        terms = sorted(((i + j, Ai @ Xj) for i, Ai in enumerate(self.A_slices)
                        for j, Xj in enumerate(_slices(hi, 0, self.beta))), key=lambda t: t[0])
        s, err = terms[0][1], self.A @ lo
        for _, t in terms[1:]:
            s, e = _two_sum(s, t)
            err = err + e
        return _two_sum(s, err)


def _residuals(product: _DoubleDoubleProduct, s, X, real) -> np.ndarray:
    """``A x_j - s_j x_j`` for every column, in double-double, rounded to double.

    ``X = (hi, lo)`` of shape (n, p + q): the real poles' vectors, then the real and the imaginary parts
    of the complex poles' (``q`` each); ``s = (hi, lo)`` of the same layout (real parts, then imaginary
    parts of the complex poles); ``real`` the number ``p`` of real poles."""
    (xh, xl), (sh, sl) = X, s
    ah, al = product(xh, xl)
    q = (xh.shape[1] - real) // 2
    # (s x) per column: real poles s x; complex: (sr xr - si xi, sr xi + si xr)
    sr_h = np.r_[sh[:real], sh[real : real + q], sh[real : real + q]]
    sr_l = np.r_[sl[:real], sl[real : real + q], sl[real : real + q]]
    ph, pl = _two_prod(sr_h[None, :], xh)
    pl = pl + sr_h[None, :] * xl + sr_l[None, :] * xh
    if q:
        si_h, si_l = sh[real + q :], sl[real + q :]
        xr_h, xi_h = xh[:, real : real + q], xh[:, real + q :]
        xr_l, xi_l = xl[:, real : real + q], xl[:, real + q :]
        other_h = np.concatenate([xh[:, :real] * 0.0, -xi_h, xr_h], axis=1)
        other_l = np.concatenate([xl[:, :real] * 0.0, -xi_l, xr_l], axis=1)
        si_all_h, si_all_l = np.r_[np.zeros(real), si_h, si_h], np.r_[np.zeros(real), si_l, si_l]
        qh, ql = _two_prod(si_all_h[None, :], other_h)
        ph, e = _two_sum(ph, qh)
        pl = pl + e + ql + si_all_h[None, :] * other_l + si_all_l[None, :] * other_h
    rh, e = _two_sum(ah, -ph)
    return rh + (e + al - pl)


def refine_eigenvalues(A: np.ndarray, values, *, rtol: float = REFINE_RTOL, steps: int = REFINE_STEPS,
                       ) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues of the real matrix ``A`` next to ``values`` by Newton's method on the eigenpairs, with
    their error estimates.

    For each pole ``s`` (one of a conjugate pair), the bordered Jacobian ``[[A - s I, -x], [e_k^T, 0]]``
    (``x`` the right eigenvector by one inverse iteration, ``k`` its largest component) is factored once
    in double; each step solves it for the residual ``A x - s x``, with ``x`` and ``s`` kept in
    double-double and the residual evaluated to about ``2^-90 |A| |x|`` (Ozaki's error-free splitting,
    the residuals of all poles in nine matrix products).  A convergent inexact Newton iteration: its
    fixed point is set by the residual's precision, not by the normwise backward error ``eps ||A||`` of
    a double-precision eigenvalue solver.

    Parameters
    ----------
    A : ndarray (n, n), real
    values : array_like of complex
        Starting values (1/s), e.g. from ``numpy.linalg.eigvals``; of a conjugate pair give one.
    rtol : float
        Stop when a pole's correction is below ``rtol |s|``.
    steps : int
        Most Newton steps.

    Returns
    -------
    values : ndarray complex
        The refined eigenvalues (a pole whose iteration could not start is returned as given).
    errors : ndarray
        Each pole's last correction relative to ``|s|`` (its error estimate; a step that does not contract
        is not taken and ends that pole's iteration); ``inf`` where the iteration could not start.
    """
    A = np.asarray(A, dtype=float)
    values = np.asarray(values, dtype=complex)
    n, m = A.shape[0], len(values)
    out, errors = values.copy(), np.full(m, np.inf)
    if not m:
        return out, errors
    is_real = values.imag == 0.0
    order = np.r_[np.flatnonzero(is_real), np.flatnonzero(~is_real)]
    p = int(is_real.sum())
    vectors, factors, ok = [], [], []
    for j in order:
        s = values[j].real if is_real[j] else values[j]
        shifted = A - s * np.eye(n)
        getrf, getrs = _LAPACK[shifted.dtype.char]
        lu, piv, info = getrf(shifted)
        x = getrs(lu, piv, np.ones(n, dtype=shifted.dtype))[0] if info >= 0 else np.full(n, np.nan)
        with np.errstate(all="ignore"):
            good = bool(info >= 0 and np.all(np.isfinite(x)) and x.any())
            if good:
                k = int(np.argmax(np.abs(x)))
                x = x / x[k]
                J = np.zeros((n + 1, n + 1), dtype=shifted.dtype)
                J[:n, :n], J[:n, n], J[n, k] = shifted, -x, 1.0
                lu, piv, info = getrf(J)
                good = info == 0
                factors.append((getrs, lu, piv))
            else:
                x = np.zeros(n, dtype=shifted.dtype)
                factors.append(None)
        vectors.append(x)
        ok.append(good)
    q = m - p
    cols = [v.real for v in vectors[:p]] + [v.real for v in vectors[p:]] + [v.imag for v in vectors[p:]]
    X = (np.array(cols).T.copy(), np.zeros((n, p + 2 * q)))
    start = values[order]
    S = (np.r_[start.real, start[p:].imag], np.zeros(p + 2 * q))
    product = _DoubleDoubleProduct(A)
    active = np.array(ok)
    last = np.full(m, np.inf)
    for _ in range(steps):
        if not active.any():
            break
        R = _residuals(product, S, X, p)
        for i in np.flatnonzero(active):
            cr, ci = (i, None) if i < p else (i, i + q)
            getrs, lu, piv = factors[i]
            rhs = np.zeros(n + 1, dtype=float if ci is None else complex)
            rhs[:n] = -R[:, cr] if ci is None else -(R[:, cr] + 1j * R[:, ci])
            dz = getrs(lu, piv, rhs)[0]
            value = S[0][cr] + S[1][cr] if ci is None else complex(S[0][cr] + S[1][cr], S[0][ci] + S[1][ci])
            step = abs(dz[n]) / max(abs(value), 1e-300)
            if not np.isfinite(step) or (step > 0.5 * last[i] and step > rtol):
                active[i] = False  # not contracting: keep the last iterate
                continue
            for c, part in ((cr, dz.real), (ci, dz.imag)):
                if c is None:
                    continue
                X[0][:, c], e = _two_sum(X[0][:, c], part[:n])
                X[1][:, c] += e
                S[0][c], e = _two_sum(S[0][c], part[n])
                S[1][c] += e
            last[i] = step
            if step <= rtol:
                active[i] = False
    for i, j in enumerate(order):
        if not ok[i]:
            continue
        re = S[0][i] + S[1][i]
        out[j] = re if i < p else complex(re, S[0][i + q] + S[1][i + q])
        errors[j] = last[i]
    return out, errors


def structured_eigvals(A, *, conserved=None, conserved_names=None, refine: bool = True) -> np.ndarray:
    """Eigenvalues of ``A`` with the conserved quantities removed exactly (:func:`spectrum`'s values).

    The drop-in replacement of ``numpy.linalg.eigvals`` for a state matrix of the package; see
    :func:`spectrum` for the parameters.
    """
    return spectrum(A, conserved=conserved, conserved_names=conserved_names, refine=refine).values


def spectrum(A, *, conserved=None, conserved_names=None, state_names=None, refine: bool = True) -> Spectrum:
    """Eigenvalues of the state matrix ``A`` with exact zeros for its cyclic states and conserved
    quantities, the poles next to the origin refined (module docstring).

    Parameters
    ----------
    A : array_like (n, n)
        The state matrix (1/s).
    conserved : array_like (m, n) or None
        Rows ``c`` with ``c^T A = 0`` in exact arithmetic (conserved quantities ``c^T x``), e.g.
        :func:`momentum_rows`; refused (:class:`~reactionboom.errors.ParameterError`) when ``c^T A`` is
        far above round-off.
    conserved_names : sequence of str or None
        A name for each row (the label of its exact zero); default ``"conserved k"``.
    state_names : sequence of str or None
        Names of the states (the labels of the exact zeros of zero columns); default ``"state k"``.
    refine : bool
        Refine the poles next to the origin (``eps ||A||_1 / |s| > REFINE_BOUND``) by Newton's method
        (real ``A`` only).

    Returns
    -------
    Spectrum

    Examples
    --------
    >>> import numpy as np
    >>> A = np.array([[0.0, 0.0, 1.0], [0.0, -1.0, 1.0], [0.0, 1.0, -1.0]])  # beta cyclic, x2 + x3 conserved
    >>> sp = spectrum(A, conserved=[[0.0, 1.0, 1.0]], conserved_names=["momentum"],
    ...               state_names=["beta", "theta_dot", "beta_dot"])
    >>> sp.values.tolist(), sp.zero_labels
    ([0j, 0j, (-2+0j)], ('beta', 'momentum'))
    """
    A = np.asarray(A)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ParameterError(f"a state matrix must be square, got shape {A.shape}")
    n = A.shape[0]
    if not np.issubdtype(A.dtype, np.complexfloating):
        A = A.astype(float)
    rows = np.zeros((0, n)) if conserved is None else np.atleast_2d(np.asarray(conserved, dtype=float))
    if rows.shape[1] != n and len(rows):
        raise ParameterError(f"conserved rows have {rows.shape[1]} entries, the state matrix {n} states")
    names = list(conserved_names) if conserved_names is not None else [f"conserved {k + 1}" for k in range(len(rows))]
    if len(names) != len(rows):
        raise ParameterError(f"{len(names)} conserved_names for {len(rows)} conserved rows")
    if n == 0:
        return Spectrum(np.zeros(0, dtype=complex), (), 0, 0.0)
    B, zero, conserved_labels = _reduce(A, rows, names)
    labels = [str(state_names[j]) if state_names is not None else f"state {j + 1}" for j in zero]
    labels += conserved_labels
    rest = np.linalg.eigvals(B).astype(complex) if B.size else np.zeros(0, dtype=complex)
    real = np.isrealobj(A)
    n_refined, worst = 0, 0.0
    if refine and real and rest.size:
        radius = np.finfo(float).eps * np.linalg.norm(A, 1) / REFINE_BOUND
        pick = np.flatnonzero((np.abs(rest) < radius) & (rest != 0.0) & (rest.imag >= 0.0))
        if len(pick):
            new, err = refine_eigenvalues(A, rest[pick])
            for k, s, e in zip(pick, new, err, strict=True):
                s0 = rest[k]
                if not np.isfinite(e) or abs(s - s0) > 1e-2 * abs(s0):  # not this pole: keep eigvals's
                    continue
                n_refined += 1
                worst = max(worst, float(e))
                if s0.imag > 0.0:
                    partners = np.flatnonzero(rest == np.conj(s0))
                    if len(partners):
                        rest[partners[0]] = np.conj(s)
                rest[k] = s
    values = np.concatenate([np.zeros(len(labels), dtype=complex), rest])
    return Spectrum(values, tuple(labels), n_refined, float(worst))


def momentum_rows(dynamics, A) -> tuple[np.ndarray, list[str]]:
    """The momentum integrals of the satellite that the state matrix ``A`` conserves, as rows.

    With the orbit off the total angular momentum ``m[0, :] nu`` is conserved (the gimbal and wheel
    torques are internal; with the orbit on the gravity gradient torques the vehicle) and, with no
    wheel torque, so is the wheel's own, ``m[w, :] nu``; ``m`` is the mass matrix of the linearisation
    (``dynamics.linear_mechanics.M``) on the speeds ``nu = (theta_dot, beta_dot, W_dot, omega_w)``.
    ``A`` must have the plant's states ``(q, q_dot, omega_w)`` first (controller states after, as every
    system of :mod:`reactionboom.loops`).  A candidate is kept when ``|c^T A|`` is within the round-off
    of the solve that made ``A`` (:data:`CONSERVED_CHECK`): a wheel torque, the orbit's gravity gradient
    or another state layout leaves it out (measured: a conserved row at 0.05 of the bound or less, up to
    60 modes; the package's wheel torques and the orbit at 1e11 of it and more).

    Parameters
    ----------
    dynamics : reactionboom.model.BoomDynamics
        The plant's equations.
    A : ndarray (n, n)
        The state matrix (1/s).

    Returns
    -------
    rows : ndarray (m, n)
    names : list of str
        ``"momentum"``, ``"wheel momentum"`` (the labels of their exact zeros).
    """
    A = np.asarray(A)
    n = A.shape[0]
    nq = dynamics.n_q
    if n < 2 * nq + 1:
        return np.zeros((0, n)), []
    M = dynamics.linear_mechanics.M
    scale = n * np.finfo(float).eps * np.max(np.abs(M) @ np.abs(A[nq : 2 * nq + 1]), axis=0)
    out, names = [], []
    for row, name in ((0, "momentum"), (nq, "wheel momentum")):
        c = np.zeros(n)
        c[nq : 2 * nq + 1] = M[row]
        if np.all(np.abs(c @ A) <= CONSERVED_CHECK * scale):
            out.append(c)
            names.append(name)
    return (np.array(out) if out else np.zeros((0, n))), names


__all__ = ["REFINE_BOUND", "REFINE_RTOL", "Spectrum", "free_of_dropped", "momentum_rows", "refine_eigenvalues",
           "spectrum", "structured_eigvals"]
