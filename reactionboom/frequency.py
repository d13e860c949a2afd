"""Frequency response of reaction-boom systems, computed in state space (no polynomials).

Four entry points, all in rad/s (the command line converts to Hz on top):

* :func:`freqresp` -- ``G(j omega) = C (j omega I - A)^-1 B + D`` on a frequency array;
* :func:`frequency_grid` -- a log-spaced grid refined around every lightly damped pole and zero of
  one channel, with its peaks and notches located to 1e-10 relative;
* :func:`bode_data` -- magnitude and a continuously unwrapped, anchored phase (:class:`BodeData`),
  with the exact +-180 deg jumps of undamped poles and zeros;
* :func:`low_frequency_slope`, :func:`peaks` -- read numbers off a :class:`BodeData`.

Method of :func:`freqresp` (docs/numerical-methods.md)
-----------------------------------------------------
``A`` is balanced once (diagonal similarity by powers of 2, exact) and reduced once to real Schur
form ``T = Z^T A Z``: the Hessenberg form carried on to quasi-triangular by the QR algorithm.  Per
frequency, ``(s I - T) X = Z^T B`` is a quasi-triangular solve, O(n^2), with no factorisation at
all: only the diagonal depends on ``s``, so the solve is written as a recursive block
back-substitution whose off-diagonal updates are real matrix products over all frequencies at once.
Stopping at the Hessenberg form needs an LU factorisation of ``s I - H`` per frequency, an
element-by-element loop over the rows that (vectorised over frequencies, and refined as below)
measured about as slow as python-control's dense solve.  A modal (eigenvector) form would be a
single product but inverts the eigenvector matrix, which is singular for the defective ``A`` of this
model (Jordan blocks at ``s = 0`` with the orbit off) and ill-conditioned near it; the Schur form
needs no eigenvectors.

The Schur form is backward stable in the norm of ``A`` only, and that is not enough here: the model
is badly scaled (stiff boom modes at ``||A|| ~ 3e7`` against gravity-gradient terms of 1e-9), has an
exact pole at ``s = 0`` (the free wheel) and structural zeros (``B`` enters through the rates, ``C``
reads positions).  Any rotated basis fills those zeros with round-off, and the response then loses
up to 4 digits at the lowest and the highest frequencies.  One step of iterative refinement with the
residual computed in the original (balanced) coordinates, ``R = B - (s I - A) X``, restores them
(Skeel: one step of fixed-precision refinement makes the solve componentwise backward stable; a
second step changes nothing measurable).  Against a 34-digit evaluation the result is within a few
``eps * kappa`` (``kappa`` the componentwise condition number of the channel): 1e-10 relative or
better on all 24 channels of the nominal models from 1e-7 to 1e3 rad/s except at the bottoms of deep
notches (worst 1.2e-9).  python-control (a dense LU per frequency) is off by up to 2e-6 there below
2e-6 rad/s with the orbit on, and by 3e-6 on the wheel-torque channels near 20 rad/s.

Conventions
-----------
* A frequency that is exactly a pole gives ``complex(inf, nan)`` (python-control's rule).
  ``omega = 0`` is refused when ``A`` has an eigenvalue at the origin (:data:`ORIGIN_RADIUS`).
* Roots (poles of ``A``, zeros from the Rosenbrock pencil) are classified without guessed
  thresholds: at the origin if ``|s| <= sqrt(eps) ||A||_1`` (the round-off radius of a double
  eigenvalue, a rigid-body Jordan block), undamped if ``|Re s| <= sqrt(eps) |s|``, cancelled if a
  pole and a zero are within ``sqrt(eps)`` relative, lightly damped if ``|zeta| <= LIGHT_DAMPING``.
  A cancelled pair shapes ``|G|`` by about its gap over ``zeta``: for the wheel channel
  ``omega_w / T_W`` every boom mode is such a pair (1e-9 apart, a 3e-7 ripple), and gets no cluster.
* Phase (:func:`bode_data`): see :class:`BodeData`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np
import scipy.linalg
from scipy.linalg.blas import dgemm

from .errors import ParameterError

__all__ = [
    "RESOLVENT_METHODS", "BodeData", "Resolvent", "bode_data", "freqresp", "frequency_grid", "low_frequency_slope",
    "peaks",
]

_EPS = np.finfo(float).eps
_SQRT_EPS = math.sqrt(_EPS)
_TINY = np.finfo(float).tiny
#: Poles and zeros with ``|zeta|`` at most this get a refined cluster of grid points.
LIGHT_DAMPING = 0.1
#: Half-gap, relative, of the pair of grid points that straddle an undamped pole or zero.
JUMP_GAP = 1e-8
#: Relative distance to the origin below which a root counts as at the origin: ``sqrt(eps)``
#: times ``||A||_1`` of the balanced ``A`` (see the module docstring).
ORIGIN_RADIUS = _SQRT_EPS
#: Cluster offsets around a lightly damped root, in units of ``zeta w_n``.
_CLUSTER = np.array([0.125, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 5.0, 8.0])
#: Cluster offsets around an undamped root, relative to ``w_n``.
_UNDAMPED_CLUSTER = np.array([1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 3e-2])
#: Frequencies per block of the vectorised solve (keeps the work arrays in cache).
_CHUNK = 512
#: Golden-section iterations: the bracket (two cluster steps, at most 6 zeta) shrinks by 0.618 each,
#: to below 1e-10 zeta relative.
_GOLDEN_STEPS = 48


# --- the solve ------------------------------------------------------------------------------
def _real_view(X: np.ndarray) -> np.ndarray:
    """``(n, p, F)`` complex as ``(n, 2 p F)`` real, no copy."""
    return X.reshape(X.shape[0], -1).view(float)


def _product(M: np.ndarray, X: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``M @ X`` for real ``M (m, n)`` and complex ``X (n, p, F)``, or ``out += M @ X``: one real GEMM."""
    _, p, F = X.shape
    if out is None:
        return dgemm(1.0, _real_view(X).T, M.T).T.view(complex).reshape(M.shape[0], p, F)
    target = _real_view(out).T
    result = dgemm(1.0, _real_view(X).T, M.T, beta=1.0, c=target, overwrite_c=True)
    if not np.shares_memory(result, target):
        target[...] = result
    return out


def _atoms(T: np.ndarray) -> list[tuple[int, int]]:
    """Diagonal blocks of a real Schur form: ``(start, stop)`` of each 1x1 or 2x2 block."""
    atoms, k, n = [], 0, T.shape[0]
    while k < n:
        size = 2 if k + 1 < n and T[k + 1, k] != 0.0 else 1
        atoms.append((k, k + size))
        k += size
    return atoms


def _atom_inverses(T: np.ndarray, atoms: tuple, s: np.ndarray) -> list[tuple[np.ndarray, ...]]:
    """``(s I - T_aa)^-1`` of each diagonal block for all ``s``: ``(1/(s - t),)`` for a 1x1 block,
    its four entries ``(alpha, beta, gamma, delta)`` (row by row) for a 2x2 one."""
    inverses = []
    for k0, k1 in atoms:
        if k1 - k0 == 1:
            inverses.append((1.0 / (s - T[k0, k0]),))
            continue
        a, b, c, d = T[k0, k0], T[k0, k1 - 1], T[k1 - 1, k0], T[k1 - 1, k1 - 1]
        inv = 1.0 / ((s - a) * (s - d) - b * c)
        inverses.append(((s - d) * inv, b * inv, c * inv, (s - a) * inv))
    return inverses


def _atom_solve(inverse: tuple[np.ndarray, ...], R: np.ndarray) -> None:
    """In place: ``R <- (s I - T_aa)^-1 R`` on one diagonal block (``R`` is ``(1 or 2, p, F)``)."""
    if len(inverse) == 1:
        R *= inverse[0]
        return
    alpha, beta, gamma, delta = inverse
    first = R[1] * beta
    R[1] *= delta
    R[1] += R[0] * gamma
    R[0] *= alpha
    R[0] += first


def _schur_solve(T: np.ndarray, atoms: tuple, inverses: list, R: np.ndarray) -> np.ndarray:
    """In place: ``(s_f I - T) X_f = R_f`` for quasi-triangular ``T``; ``R`` is ``(m, p, F)`` over
    the rows of ``atoms``, ``inverses`` their :func:`_atom_inverses`.  Recursive block
    back-substitution: the coupling ``T12`` does not depend on ``s``, so it is one real GEMM for all
    frequencies."""
    if len(atoms) == 1:
        _atom_solve(inverses[0], R)
        return R
    half = len(atoms) // 2
    start, split, stop = atoms[0][0], atoms[half][0], atoms[-1][1]
    _schur_solve(T, atoms[half:], inverses[half:], R[split - start :])
    _product(T[start:split, split:stop], R[split - start :], out=R[: split - start])
    _schur_solve(T, atoms[:half], inverses[:half], R[: split - start])
    return R


#: Methods of :class:`Resolvent`.
RESOLVENT_METHODS = ("schur", "dense")


@dataclass(frozen=True)
class Resolvent:
    """``G(s) = C (s I - A)^-1 B + D`` of one state-space system, on the imaginary axis: the package's
    one frequency-response kernel.

    Two methods (see docs/numerical-methods.md and the module docstring):

    * ``"schur"`` (default) -- one balancing and one real Schur form of ``A``, then per frequency a
      quasi-triangular solve and one step of iterative refinement: normwise backward stable (within
      ``eps kappa_N``), and after the refinement a few ``eps kappa`` componentwise on the model's
      channels; on a loop transfer at its deepest notches (gain margins of 1e3 to 1e5) measured up to 600
      ``eps kappa`` (1e-4 to 3e-3 of ``eps kappa_N``), for Bode plots, grids and margins.  ``A, B, C``
      are the balanced matrices (``A = S^-1 A_0 S``, ``B = S^-1 B_0``, ``C = C_0 S``, ``S`` diagonal
      powers of 2), ``T = Z^T A Z``.
    * ``"dense"`` -- no set-up: per frequency a dense LU solve of ``(j w I - A) X = B`` (batched over
      the frequencies, :func:`numpy.linalg.solve`), the matrices as given.  Backward stable in the norm
      of ``A`` only (no refinement); the tuner's use, about 60 frequencies in a dozen calls for each of
      many candidate closed loops, where it is five times faster than the Schur method's set-up and
      solves (``benchmarks/bench_resolvent.py``).  A frequency that is exactly a pole raises
      :class:`numpy.linalg.LinAlgError`.

    Build it with :meth:`of` (a ``control.StateSpace``) or :meth:`from_matrices`.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    T: np.ndarray | None = None
    Z: np.ndarray | None = None
    Bt: np.ndarray | None = None
    Ct: np.ndarray | None = None
    atoms: tuple = ()
    method: str = "schur"

    @classmethod
    def of(cls, sys: control.StateSpace, inputs=slice(None), outputs=slice(None), *,
           method: str = "schur") -> Resolvent:
        """The resolvent of ``sys`` restricted to ``inputs`` and ``outputs`` (index lists or slices)."""
        return cls.from_matrices(sys.A, sys.B[:, inputs], sys.C[outputs], sys.D[outputs][:, inputs], method=method)

    @classmethod
    def from_matrices(cls, A, B, C, D, *, method: str = "schur") -> Resolvent:
        """The resolvent of ``(A, B, C, D)`` (2-D arrays: ``n x n``, ``n x m``, ``p x n``, ``p x m``)."""
        if method not in RESOLVENT_METHODS:
            raise ParameterError(f"method must be one of {', '.join(RESOLVENT_METHODS)}, got {method!r}")
        if method == "dense":
            return cls(A, B, C, D, method="dense")
        A, (scale, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
        B = B / scale[:, None]
        C = C * scale
        T, Z = scipy.linalg.schur(A, output="real")
        return cls(A, B, C, D, T, Z, Z.T @ B, C @ Z, tuple(_atoms(T)))

    @property
    def origin_radius(self) -> float:
        """Roots with ``|s|`` up to this (1/s) count as at the origin (:data:`ORIGIN_RADIUS` times
        ``||A||_1`` of the stored, for ``"schur"`` balanced, ``A``)."""
        return ORIGIN_RADIUS * np.linalg.norm(self.A, 1)

    def __call__(self, omega: np.ndarray) -> np.ndarray:
        """``G(j omega)``, shape ``(outputs, inputs, len(omega))``, for ``omega`` (rad/s) a number or 1-D array.

        ``"schur"``: a frequency that is exactly a pole gives ``complex(inf, nan)``."""
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        if self.method == "dense":
            return self._dense(omega)
        out = np.empty((self.C.shape[0], self.B.shape[1], len(omega)), complex)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            for start in range(0, len(omega), _CHUNK):
                out[:, :, start : start + _CHUNK] = self._block(1j * omega[start : start + _CHUNK])
        out[~np.isfinite(out)] = complex(np.inf, np.nan)
        return out

    def _dense(self, omega: np.ndarray) -> np.ndarray:
        n, m = self.B.shape
        M = 1j * omega[:, None, None] * np.eye(n)[None] - self.A[None]
        X = np.linalg.solve(M, np.broadcast_to(self.B, (len(omega), n, m)))
        out = np.empty((self.C.shape[0], m, len(omega)), complex)
        for j in range(m):
            x = X[:, :, j]
            for i in range(self.C.shape[0]):
                out[i, j] = x @ self.C[i] + self.D[i, j]
        return out

    def _block(self, s: np.ndarray) -> np.ndarray:
        if self.A.shape[0] == 0:
            return np.repeat(self.D[:, :, None].astype(complex), len(s), axis=2)
        n, p = self.B.shape
        inverses = _atom_inverses(self.T, self.atoms, s)
        Xt = np.empty((n, p, len(s)), complex)
        Xt[:] = self.Bt[:, :, None]
        X = _product(self.Z, _schur_solve(self.T, self.atoms, inverses, Xt))
        residual = np.empty_like(X)  # R = B - (s I - A) X, in the balanced coordinates
        residual[:] = self.B[:, :, None]
        _product(self.A, X, out=residual)
        residual -= s * X
        correction = _schur_solve(self.T, self.atoms, inverses, _product(self.Z.T, residual))
        G = _product(self.C, X)
        _product(self.Ct, correction, out=G)
        return G + self.D[:, :, None]

    def transmission_zeros(self) -> np.ndarray:
        """Finite zeros of a SISO resolvent: eigenvalues of the Rosenbrock pencil
        ``[[A, b], [c, d]] - s [[I, 0], [0, 0]]`` (of the stored, for ``"schur"`` balanced, matrices;
        ``b``, ``c`` scaled to unit norm)."""
        n = self.A.shape[0]
        b_norm, c_norm = max(np.linalg.norm(self.B), _TINY), max(np.linalg.norm(self.C), _TINY)
        pencil = np.block([[self.A, self.B / b_norm], [self.C / c_norm, self.D / (b_norm * c_norm)]])
        E = np.zeros_like(pencil)
        E[:n, :n] = np.eye(n)
        alpha, beta = scipy.linalg.eig(pencil, E, right=False, homogeneous_eigvals=True)
        finite = np.abs(beta) > _EPS * np.abs(alpha)  # the rest are infinite zeros (relative degree)
        return alpha[finite] / beta[finite]


# --- checking helpers -----------------------------------------------------------------------
def _check_system(sys) -> control.StateSpace:
    if not isinstance(sys, control.StateSpace):
        raise ParameterError(
            f"sys must be a control.StateSpace (use control.ss on a transfer function), got {type(sys).__name__}"
        )
    if not control.isctime(sys, strict=True):
        raise ParameterError(f"sys must be a continuous-time system (dt = 0), got dt = {sys.dt!r}")
    return sys


def _signal_index(labels: list[str], name, kind: str) -> int:
    """Index of signal ``name`` (label or integer index) among ``labels``."""
    if isinstance(name, int | np.integer) and not isinstance(name, bool) and 0 <= name < len(labels):
        return int(name)
    if isinstance(name, str) and name in labels:
        return labels.index(name)
    raise ParameterError(f"unknown {kind} {name!r}; valid {kind}s are {', '.join(labels)}")


def _channel(sys: control.StateSpace, input, output) -> tuple[int, int]:
    return _signal_index(sys.input_labels, input, "input"), _signal_index(sys.output_labels, output, "output")


def _check_omega(omega) -> np.ndarray:
    w = np.asarray(omega)
    if w.ndim > 1 or not np.issubdtype(w.dtype, np.number) or np.iscomplexobj(w):
        raise ParameterError(f"omega must be a 1-D array of real frequencies (rad/s), got shape {w.shape}, {w.dtype}")
    w = np.atleast_1d(w.astype(float))
    if not np.all(np.isfinite(w)):
        raise ParameterError("omega must be finite (rad/s)")
    return w


def freqresp(sys: control.StateSpace, omega, *, input=None, output=None) -> np.ndarray:
    """Frequency response ``G(j omega) = C (j omega I - A)^-1 B + D`` in state space.

    Parameters
    ----------
    sys : control.StateSpace
        Continuous-time system, for example ``BoomModel(...).linearize()``.
    omega : array_like
        Frequencies (rad/s), 1-D, real, finite.  ``0`` is refused when ``A`` has an eigenvalue at
        the origin (the model's wheel and rigid-body modes): the response there is infinite.
    input, output : str or int, optional
        Give both to select one channel (signal names such as ``"T_B"``, ``"eps_dot"``, or indices).

    Returns
    -------
    ndarray of complex
        Shape ``(outputs, inputs, len(omega))``, or ``(len(omega),)`` for one channel, in the units
        of output per unit of input (for ``eps_dot / T_B``: rad/s per N m).  A frequency that is
        exactly a pole gives ``complex(inf, nan)``.

    Raises
    ------
    ParameterError
        Unknown signal name (the message lists the valid ones), bad ``omega`` or ``sys``.

    Notes
    -----
    Balanced real Schur form once, a quasi-triangular solve per frequency and one step of iterative
    refinement in the original coordinates; see the module docstring for why.

    Examples
    --------
    >>> import numpy as np, reactionboom as rb
    >>> from reactionboom.statespace import BoomModel
    >>> sys = BoomModel(rb.nominal(), n_modes=4, basis="pin-free").linearize()
    >>> freqresp(sys, np.array([0.01, 0.1])).shape
    (6, 4, 2)
    >>> g = freqresp(sys, [0.001], input="T_B", output="eps_dot")
    >>> bool(abs(np.angle(g[0], deg=True) + 90) < 1)     # rigid body: -90 deg
    True
    """
    sys = _check_system(sys)
    w = _check_omega(omega)
    if (input is None) != (output is None):
        raise ParameterError("give both input and output to select one channel, or neither")
    if input is None:
        res = Resolvent.of(sys)
    else:
        j, i = _channel(sys, input, output)
        res = Resolvent.of(sys, [j], [i])
    if np.any(w == 0.0):
        _refuse_dc_pole(res)
    G = res(w)
    return G[0, 0] if input is not None else G


def _refuse_dc_pole(res: Resolvent) -> None:
    if res.A.shape[0] and np.min(np.abs(scipy.linalg.eigvals(res.T))) <= res.origin_radius:
        raise ParameterError(
            "omega = 0 is a pole of the system (A has an eigenvalue at the origin: rigid-body or wheel "
            "modes); evaluate at omega > 0"
        )


# --- poles and zeros of one channel ---------------------------------------------------------
@dataclass(frozen=True)
class _Roots:
    """Poles and zeros of one channel, classified (module docstring, "Conventions").

    ``poles``/``zeros`` exclude the origin and cancelled pairs; undamped ones have ``Re s = 0``
    exactly.  ``integrators`` is the number of poles minus zeros at the origin.
    """

    poles: np.ndarray
    zeros: np.ndarray
    integrators: int

    @classmethod
    def of(cls, res: Resolvent) -> _Roots:
        radius = res.origin_radius
        poles, zeros = scipy.linalg.eigvals(res.T), res.transmission_zeros()
        integrators = int(np.sum(np.abs(poles) <= radius) - np.sum(np.abs(zeros) <= radius))
        poles, zeros = _cancel(poles[np.abs(poles) > radius], zeros[np.abs(zeros) > radius])
        return cls(_snap_to_axis(poles), _snap_to_axis(zeros), integrators)

    def light(self, kind: str) -> tuple[np.ndarray, np.ndarray]:
        """``(w_n, zeta)`` (rad/s, 1) of the lightly damped poles or zeros, upper half-plane."""
        s = self.poles if kind == "pole" else self.zeros
        s = s[s.imag > 0]
        wn = np.abs(s)
        zeta = -s.real / wn
        keep = np.abs(zeta) <= LIGHT_DAMPING
        return wn[keep], zeta[keep]

    def undamped(self, kind: str) -> np.ndarray:
        wn, zeta = self.light(kind)
        return wn[zeta == 0.0]


def _cancel(poles: np.ndarray, zeros: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Remove pole-zero pairs closer than ``sqrt(eps)`` relative (decoupled modes)."""
    keep_p, keep_z = np.ones(len(poles), bool), np.ones(len(zeros), bool)
    for k, z in enumerate(zeros):
        gap = np.where(keep_p, np.abs(poles - z), np.inf)
        if len(gap) and gap.min() <= _SQRT_EPS * abs(z):
            keep_p[np.argmin(gap)], keep_z[k] = False, False
    return poles[keep_p], zeros[keep_z]


def _snap_to_axis(s: np.ndarray) -> np.ndarray:
    """Set ``Re s = 0`` where ``|Re s| <= sqrt(eps) |s|`` (undamped to round-off)."""
    return np.where(np.abs(s.real) <= _SQRT_EPS * np.abs(s), 1j * s.imag, s)


def _phase_travel(w: float, roots: np.ndarray) -> float:
    """Sum over ``roots`` of the continuous change of ``arg(j w - s)`` from ``w = 0+`` to ``w`` (rad).

    Left-half-plane and undamped roots (as the limit of positive damping) turn by
    ``atan2(w - b, |sigma|) - atan2(-b, |sigma|)``; right-half-plane roots by its negative.
    """
    sigma, b = roots.real, roots.imag
    sense = np.where(sigma > 0, -1.0, 1.0)
    x = np.abs(sigma)
    return float(np.sum(sense * (np.arctan2(w - b, x) - np.arctan2(-b, x))))


# --- the grid ---------------------------------------------------------------------------------
def _default_range(roots: _Roots) -> tuple[float, float]:
    everything = np.abs(np.concatenate([roots.poles, roots.zeros]))
    if not len(roots.poles):
        raise ParameterError("the channel has no pole away from the origin: give wmin and wmax (rad/s)")
    return 0.1 * everything.min(), 10.0 * np.abs(roots.poles).max()


def _clusters(roots: _Roots) -> np.ndarray:
    """Points around every lightly damped pole and zero (rad/s), before refinement."""
    points = []
    for kind in ("pole", "zero"):
        wn, zeta = roots.light(kind)
        for w, z in zip(wn, zeta, strict=True):
            if z == 0.0:
                offsets = np.concatenate([[JUMP_GAP], _UNDAMPED_CLUSTER])
                points.append(w * np.concatenate([[1.0], 1.0 - offsets, 1.0 + offsets]))
            else:
                offsets = np.concatenate([[0.0], _CLUSTER, -_CLUSTER]) * abs(z)
                points.append(w * np.concatenate([1.0 + offsets[offsets > -1.0], [math.sqrt(max(1 - 2 * z * z, 0.0))]]))
    return np.concatenate(points) if points else np.empty(0)


def _extremum_brackets(res, roots: _Roots, wmin: float, wmax: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(lo, hi, sign)`` around the local max of ``|G|`` near each damped pole (``sign = -1``) and
    the local min near each damped zero (``sign = +1``): the neighbours of the best cluster point."""
    lo, hi, sign = [], [], []
    for kind, sgn in (("pole", -1.0), ("zero", 1.0)):
        wn, zeta = roots.light(kind)
        for w, z in zip(wn, zeta, strict=True):
            if z == 0.0 or not wmin <= w <= wmax:
                continue
            offsets = np.sort(np.concatenate([[0.0], _CLUSTER, -_CLUSTER]) * abs(z))
            grid = w * (1.0 + offsets[offsets > -1.0])
            with np.errstate(divide="ignore"):
                value = sgn * np.log(np.abs(res(grid)[0, 0]))
            k = int(np.argmin(value))
            if 0 < k < len(grid) - 1:
                lo.append(grid[k - 1])
                hi.append(grid[k + 1])
                sign.append(sgn)
    return np.array(lo), np.array(hi), np.array(sign)


def _golden_section(res: Resolvent, lo: np.ndarray, hi: np.ndarray, sign: np.ndarray) -> np.ndarray:
    """Minimise ``sign * log|G(j w)|`` on each bracket at once (golden section, vectorised)."""
    if not len(lo):
        return lo
    g = (math.sqrt(5.0) - 1.0) / 2.0

    def f(w):
        with np.errstate(divide="ignore"):
            return sign * np.log(np.abs(res(w)[0, 0]))

    x1, x2 = hi - g * (hi - lo), lo + g * (hi - lo)
    f1, f2 = f(x1), f(x2)
    for _ in range(_GOLDEN_STEPS):
        left = f1 < f2  # the minimum is in [lo, x2]
        hi, lo = np.where(left, x2, hi), np.where(left, lo, x1)
        new = np.where(left, hi - g * (hi - lo), lo + g * (hi - lo))
        fn = f(new)
        x1, x2 = np.where(left, new, x2), np.where(left, x1, new)
        f1, f2 = np.where(left, fn, f2), np.where(left, f1, fn)
    return np.where(f1 < f2, x1, x2)


def frequency_grid(sys: control.StateSpace, *, wmin: float | None = None, wmax: float | None = None,
                   points: int = 500, input="T_B", output="eps_dot") -> np.ndarray:
    """Frequency grid (rad/s) that resolves the peaks and notches of one channel.

    Parameters
    ----------
    sys : control.StateSpace
        Continuous-time system.
    wmin, wmax : float, optional
        Range (rad/s; the command line takes Hz).  Defaults: a decade
        below the lowest pole or zero of the channel away from the origin, a decade above its
        highest pole.
    points : int
        Number of log-spaced base points over ``[wmin, wmax]`` (default 500).
    input, output : str or int
        The channel (default the gimbal rate per gimbal torque, ``eps_dot / T_B``).

    Returns
    -------
    ndarray
        Sorted, unique frequencies (rad/s) in ``[wmin, wmax]``.

    Notes
    -----
    Around each lightly damped pole and zero (``|zeta| <= LIGHT_DAMPING``; zeros from the Rosenbrock
    pencil) it adds ``w_n (1 + k zeta)`` for ``k`` in +-{1/8, ..., 8} (+-8 half-power half-widths),
    ``w_n`` and ``w_n sqrt(1 - 2 zeta^2)``, then locates the local maximum (pole) or minimum (zero) of
    ``|G(j w)|`` by golden section from the best cluster point to 1e-10 relative and adds it.
    Around an undamped one it adds ``w_n`` itself, the pair ``w_n (1 +- JUMP_GAP)`` that straddles
    it and points at ``w_n (1 +- 10^-k)``.

    Examples
    --------
    >>> import reactionboom as rb
    >>> from reactionboom.statespace import BoomModel
    >>> sys = BoomModel(rb.nominal(), n_modes=4, basis="pin-free").linearize()
    >>> w = frequency_grid(sys, wmin=1e-3, wmax=10.0, points=200)
    >>> bool(w[0] == 1e-3 and w[-1] == 10.0 and np.all(np.diff(w) > 0))
    True
    """
    sys = _check_system(sys)
    if isinstance(points, bool) or not isinstance(points, int | np.integer) or points < 2:
        raise ParameterError(f"points must be an integer of at least 2, got {points!r}")
    j, i = _channel(sys, input, output)
    res = Resolvent.of(sys, [j], [i])
    roots = _Roots.of(res)
    wmin, wmax = _check_range(wmin, wmax, roots)
    refined = _golden_section(res, *_extremum_brackets(res, roots, wmin, wmax))
    w = np.concatenate([np.geomspace(wmin, wmax, points), _clusters(roots), refined])
    return np.unique(w[(w >= wmin) & (w <= wmax)])


def _check_range(wmin, wmax, roots: _Roots) -> tuple[float, float]:
    if wmin is None or wmax is None:
        low, high = _default_range(roots)
        wmin, wmax = (low if wmin is None else wmin), (high if wmax is None else wmax)
    for name, value in (("wmin", wmin), ("wmax", wmax)):
        if isinstance(value, bool) or not isinstance(value, int | float | np.floating) or not 0 < value < math.inf:
            raise ParameterError(f"{name} must be a positive finite frequency (rad/s), got {value!r}")
    if not wmin < wmax:
        raise ParameterError(f"wmin must be below wmax, got wmin = {wmin!r}, wmax = {wmax!r} (rad/s)")
    return float(wmin), float(wmax)


# --- Bode data ------------------------------------------------------------------------------
@dataclass(frozen=True)
class BodeData:
    """Frequency response of one channel, ready to plot or read.

    Attributes
    ----------
    omega : ndarray
        Frequencies (rad/s), ascending.
    frequency_hz : ndarray
        The same in Hz.
    response : ndarray
        ``G(j omega)`` (complex, output unit per input unit), as computed (numerically huge, or
        ``complex(inf, nan)``, at the exact frequency of an undamped pole).
    magnitude, magnitude_db : ndarray
        ``|G|`` and ``20 log10 |G|`` (dB).  At the exact frequency of an undamped pole ``inf``, of an
        undamped zero ``0``.
    phase_deg : ndarray
        Unwrapped phase (deg).  Continuous (as ``np.unwrap``) except across an undamped pole or zero,
        where it jumps by exactly -180 deg (pole) or +180 deg (zero) -- the limit of vanishing
        positive damping -- between the two grid points that straddle it; it is NaN at the exact
        frequency.  Anchored at the lowest frequency on the branch of the low-frequency asymptote
        ``K (j w)^-r`` (``r`` = poles minus zeros at the origin): ``-90 r`` deg for ``K > 0``,
        ``-90 r + 180`` for ``K < 0``, continued to the first grid point through the roots below it
        (each undamped pole -180, zero +180; damped ones continuously).  For ``eps_dot / T_B`` with
        the orbit off (rigid body, ``r = 1``): -90 deg; with the orbit on ``eps_dot ~ s`` below the
        librations (``r = -1``, +90 deg) and -90 deg above them.
    resonance_hz, resonance_magnitude : ndarray
        Peak frequencies (Hz) and ``|G|`` there: the grid's local maximum near each lightly damped
        pole (its natural frequency for an undamped one, with ``inf``).
    antiresonance_hz, antiresonance_magnitude : ndarray
        Notch frequencies (Hz) and ``|G|`` there, likewise for the zeros (``0`` if undamped).
    input, output : str
        The channel.
    """

    omega: np.ndarray
    frequency_hz: np.ndarray
    response: np.ndarray
    magnitude: np.ndarray
    magnitude_db: np.ndarray
    phase_deg: np.ndarray
    resonance_hz: np.ndarray
    resonance_magnitude: np.ndarray
    antiresonance_hz: np.ndarray
    antiresonance_magnitude: np.ndarray
    input: str
    output: str

    def plot(self, **kwargs):
        """Draw the Bode plot; returns the :class:`control.ControlPlot`.

        Keywords go to :func:`reactionboom.plots.bode.bode_plot`."""
        from .plots.bode import bode_plot

        return bode_plot(self, **kwargs)

    def __repr__(self) -> str:
        f = self.frequency_hz
        span = f"{f[0]:.3g} to {f[-1]:.3g} Hz" if len(f) else "no frequencies"
        return (f"<BodeData {self.output}/{self.input}: {len(f)} points, {span}, {len(self.resonance_hz)} resonances, "
                f"{len(self.antiresonance_hz)} antiresonances>")


def bode_data(sys: control.StateSpace, omega=None, *, input="T_B", output="eps_dot") -> BodeData:
    """Magnitude, phase, resonances and antiresonances of one channel.

    Parameters
    ----------
    sys : control.StateSpace
        Continuous-time system.
    omega : array_like, optional
        Frequencies (rad/s), positive.  Default :func:`frequency_grid` of the channel.  A grid of
        your own must resolve the lightly damped peaks for the phase to unwrap correctly.
    input, output : str or int
        The channel (default ``eps_dot / T_B``, the paper's Fig. 3).

    Returns
    -------
    BodeData
        See there for the phase convention.

    Examples
    --------
    >>> import dataclasses, reactionboom as rb
    >>> from reactionboom.statespace import BoomModel
    >>> config = dataclasses.replace(rb.nominal(), orbit=rb.params.Orbit(0.0))
    >>> data = bode_data(BoomModel(config, n_modes=4, basis="pin-free").linearize())
    >>> round(float(data.phase_deg[0]))
    -90
    >>> len(data.resonance_hz), len(data.antiresonance_hz)
    (4, 4)
    """
    sys = _check_system(sys)
    j, i = _channel(sys, input, output)
    w = frequency_grid(sys, input=j, output=i) if omega is None else np.sort(_check_omega(omega))
    if not np.all(w > 0):
        raise ParameterError("bode_data needs positive frequencies (rad/s)")
    res = Resolvent.of(sys, [j], [i])
    roots = _Roots.of(res)
    G = res(w)[0, 0]
    at_pole, at_zero = _exact_hits(w, roots.undamped("pole")), _exact_hits(w, roots.undamped("zero"))
    magnitude = np.abs(G)
    magnitude[at_pole], magnitude[at_zero] = np.inf, 0.0
    with np.errstate(divide="ignore"):
        magnitude_db = 20.0 * np.log10(magnitude)
    phase = _unwrapped_phase(w, G, roots, at_pole | at_zero)
    res_w, res_m = _extrema(w, magnitude, roots, "pole")
    anti_w, anti_m = _extrema(w, magnitude, roots, "zero")
    hz = 1.0 / (2.0 * math.pi)
    return BodeData(w, w * hz, G, magnitude, magnitude_db, phase, res_w * hz, res_m, anti_w * hz, anti_m,
                    sys.input_labels[j], sys.output_labels[i])


def _exact_hits(w: np.ndarray, frequencies: np.ndarray) -> np.ndarray:
    """Grid points within 4 eps of one of ``frequencies``."""
    hit = np.zeros(len(w), bool)
    for f in frequencies:
        hit |= np.abs(w - f) <= 4 * _EPS * f
    return hit


def _unwrapped_phase(w: np.ndarray, G: np.ndarray, roots: _Roots, exact: np.ndarray) -> np.ndarray:
    """Phase (deg) by the convention of :class:`BodeData`; NaN at ``exact`` points."""
    phase = np.full(len(w), np.nan)
    keep = np.flatnonzero(~exact)
    if not len(keep):
        return phase
    wk, angle = w[keep], np.angle(G[keep])
    crossings = np.zeros(len(keep) - 1)
    for sign, kind in ((-1.0, "pole"), (1.0, "zero")):
        for f in roots.undamped(kind):
            crossings += sign * math.pi * ((wk[:-1] < f) & (f < wk[1:]))
    step = np.diff(angle) - crossings
    step = crossings + (step + math.pi) % (2 * math.pi) - math.pi  # nearest to the expected jump
    phase[keep] = np.degrees(_anchor(wk[0], angle[0], roots) + np.concatenate([[0.0], np.cumsum(step)]))
    return phase


def _anchor(w0: float, angle0: float, roots: _Roots) -> float:
    """The branch of ``angle0 = arg G(j w0)`` continued from the low-frequency asymptote (rad)."""
    expected = -0.5 * math.pi * roots.integrators + _phase_travel(w0, roots.zeros) - _phase_travel(w0, roots.poles)
    offset = (angle0 - expected + 0.5 * math.pi) % (2 * math.pi) - 0.5 * math.pi  # 0 for K > 0, pi for K < 0
    return expected + offset


def _extrema(w: np.ndarray, magnitude: np.ndarray, roots: _Roots, kind: str) -> tuple[np.ndarray, np.ndarray]:
    """Peak (``kind="pole"``) or notch frequencies (rad/s) and ``|G|`` there on the grid: the exact
    point of an undamped root, else the extremum within +-4 zeta of a damped one if it is a local
    extremum of the grid."""
    pick = np.argmax if kind == "pole" else np.argmin
    found = []
    for wn, zeta in zip(*roots.light(kind), strict=True):
        if zeta == 0.0:
            found += [(w[k], magnitude[k]) for k in np.flatnonzero(_exact_hits(w, [wn]))[:1]]
            continue
        window = np.flatnonzero(np.abs(w - wn) <= 4.0 * abs(zeta) * wn)
        if len(window) == 0:
            continue
        k = window[pick(magnitude[window])]
        if 0 < k < len(w) - 1 and pick(magnitude[k - 1 : k + 2]) == 1:
            found.append((w[k], magnitude[k]))
    found.sort()
    return np.array([f for f, _ in found]), np.array([m for _, m in found])


# --- reading numbers off ----------------------------------------------------------------------
def low_frequency_slope(data: BodeData, *, below_hz: float, above_hz: float = 0.0) -> float:
    """Slope (dB/decade) of the least-squares line through ``magnitude_db`` against ``log10 f``
    on the grid points with ``above_hz <= f < below_hz`` (Hz).  -20 for a rigid body (``1/s``)."""
    f = data.frequency_hz
    use = (f < below_hz) & (f >= above_hz) & np.isfinite(data.magnitude_db)
    if np.count_nonzero(use) < 2:
        raise ParameterError(f"fewer than 2 grid points between {above_hz!r} and {below_hz!r} Hz")
    slope, _ = np.polyfit(np.log10(f[use]), data.magnitude_db[use], 1)
    return float(slope)


def peaks(data: BodeData, *, kind: str = "max") -> tuple[np.ndarray, np.ndarray]:
    """All strict local maxima (``kind="max"``) or minima (``"min"``) of ``|G|`` on the grid.

    Returns ``(frequency_hz, magnitude)``; infinite peaks and zero notches of undamped roots
    included.  Unlike :attr:`BodeData.resonance_hz` it is not tied to the computed poles.
    """
    if kind not in ("max", "min"):
        raise ParameterError(f"kind must be 'max' or 'min', got {kind!r}")
    m = data.magnitude if kind == "max" else -data.magnitude
    k = np.flatnonzero((m[1:-1] > m[:-2]) & (m[1:-1] > m[2:])) + 1
    return data.frequency_hz[k], data.magnitude[k]
