"""Speed and accuracy of reactionboom.frequency.freqresp against python-control's frequency_response.

The accurate model (``BoomModel(nominal())``: 16 modes, cantilever-with-tip basis, 37 states, all
6 x 4 channels) on 10,000 log-spaced frequencies from 1e-5 to 1e3 rad/s, both in this process, the
median of several repeats after one warm-up.  Prints which python-control path is the baseline (SLICOT's
TB05AD when slycot is importable, else a dense numpy LU solve per frequency), both times and the ratio.

Accuracy is judged against an independent reference, not against python-control: 34-digit arithmetic
(mpmath) on the same double matrices at a subsample of the frequencies (every 250th, plus the
frequencies next to the two librations, where SLICOT is least accurate).  Each result's error is printed
relative and in units of ``eps * kappa``, ``kappa`` the componentwise condition number of the channel at
that frequency (see tests/test_frequency.py): freqresp's stated bound is ``10 eps kappa``.

The hardware's limit: the kernel's floating-point work is counted (one quasi-triangular solve, the
products by ``Z``, ``A`` and ``Z^T`` of the refinement step, its second solve and the two output
products: about ``(8 n^2 + 4 q n) * 2 p`` real flops per frequency for ``n`` states, ``p`` inputs, ``q``
outputs) and its rate printed against that of one real GEMM of the kernel's own block shape (``n x n``
times ``n x 2 p * CHUNK``, the operation the kernel is made of), timed in the same process.  A rate
near the GEMM's means the kernel is at the machine's limit for an O(n^2)-per-frequency method, and a
larger ratio against python-control needs fewer flops (a modal form: see docs/performance.md).

Run: ``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_freqresp.py``
"""

from __future__ import annotations

import statistics
import time

import control
import mpmath
import numpy as np

import reactionboom
from reactionboom import frequency
from reactionboom.frequency import freqresp
from reactionboom.statespace import BoomModel

N_FREQUENCIES = 10_000
REPEATS = 7
DIGITS = 34


def timed(fun, *args, repeats: int = REPEATS) -> tuple[float, np.ndarray]:
    """Median wall time (s) of ``repeats`` calls after a warm-up, and the result."""
    result = fun(*args)
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fun(*args)
        times.append(time.perf_counter() - start)
    return statistics.median(times), result


def condition(sys, omega) -> np.ndarray:
    """Componentwise condition number of every channel, shape (outputs, inputs, frequencies)."""
    M = 1j * omega[:, None, None] * np.eye(sys.nstates) - sys.A
    X = np.linalg.solve(M, np.broadcast_to(sys.B, (len(omega), *sys.B.shape)))
    Y = np.linalg.solve(np.swapaxes(M, 1, 2), np.broadcast_to(sys.C.T, (len(omega), *sys.C.T.shape)))
    numerator = np.einsum("fki,fkl,flj->ijf", np.abs(Y), np.abs(M), np.abs(X))
    return numerator / np.abs(np.einsum("ik,fkj->ijf", sys.C, X))


def reference(sys, omega) -> np.ndarray:
    """``C (j w I - A)^-1 B + D`` in ``DIGITS``-digit arithmetic, rounded to double at the end."""
    out = np.empty((sys.noutputs, sys.ninputs, len(omega)), dtype=complex)
    with mpmath.workdps(DIGITS):
        A, B, C = (mpmath.matrix(m.tolist()) for m in (sys.A, sys.B, sys.C))
        eye = mpmath.eye(sys.nstates)
        for f, w in enumerate(omega):
            G = C * (mpmath.inverse(mpmath.mpc(0, w) * eye - A) * B)  # 34 digits: far beyond any kappa here
            out[:, :, f] = np.array(G.tolist(), dtype=complex) + sys.D
    return out


def kernel_flops(sys, n_frequencies: int) -> float:
    """Real flops of one :func:`freqresp` call on all channels (see the module docstring)."""
    n, p, q = sys.nstates, sys.ninputs, sys.noutputs
    return (8 * n * n + 4 * q * n) * 2 * p * n_frequencies


def gemm_rate(n: int, columns: int) -> float:
    """Flop rate (1/s) of one real GEMM ``(n x n) @ (n x columns)``, the kernel's building block."""
    from scipy.linalg.blas import dgemm

    rng = np.random.default_rng(0)
    M, X = rng.standard_normal((n, n)), rng.standard_normal((columns, n))
    seconds, _ = timed(lambda: dgemm(1.0, X, M.T), repeats=200)
    return 2 * n * n * columns / seconds


def baseline() -> str:
    """Which path control.frequency_response takes for a state-space system with more than one state."""
    if control.exception.slycot_check():
        import slycot

        return f"SLICOT TB05AD (slycot {slycot.__version__} importable)"
    return "numpy dense LU per frequency (slycot not importable)"


def main() -> None:
    model = BoomModel(reactionboom.nominal())
    sys = model.linearize()
    omega = np.logspace(-5, 3, N_FREQUENCIES)
    t_ours, ours = timed(freqresp, sys, omega)
    t_theirs, response = timed(control.frequency_response, sys, omega)
    theirs = response.complex
    librations = np.sort(np.abs(np.linalg.eigvals(sys.A)))
    librations = librations[(librations > 1e-5) & (librations < 1e-2)]
    near = [int(np.searchsorted(omega, w)) + k for w in librations for k in (-1, 0)]
    sample = np.unique(np.concatenate([np.arange(0, N_FREQUENCIES, 250), near]))
    exact = reference(sys, omega[sample])
    eps_kappa = np.finfo(float).eps * condition(sys, omega[sample])
    print(f"python-control {control.__version__}, baseline path: {baseline()}")
    print(f"system: {model!r}, {sys.nstates} states, {sys.noutputs} x {sys.ninputs} channels")
    print(f"frequencies: {N_FREQUENCIES} log-spaced, {omega[0]:g} to {omega[-1]:g} rad/s; median of {REPEATS}")
    print(f"reactionboom.frequency.freqresp : {1e3 * t_ours:8.1f} ms")
    print(f"control.frequency_response      : {1e3 * t_theirs:8.1f} ms")
    print(f"ratio (python-control / ours)   : {t_theirs / t_ours:8.1f}")
    rate, peak = kernel_flops(sys, N_FREQUENCIES) / t_ours, gemm_rate(sys.nstates, 2 * sys.ninputs * frequency._CHUNK)
    print(f"freqresp's flop rate            : {rate / 1e9:8.2f} GFlop/s against {peak / 1e9:.2f} GFlop/s of one GEMM "
          f"of its block shape ({rate / peak:.2f} of it)")
    print(f"accuracy against {DIGITS}-digit mpmath at {len(sample)} frequencies x 24 channels "
          f"(eps * kappa from {np.nanmin(eps_kappa):.1e} to {np.nanmax(eps_kappa):.1e}):")
    finite = np.isfinite(eps_kappa) & (exact != 0)
    for name, result in (("freqresp", ours), ("python-control", theirs)):
        rel = np.abs(result[:, :, sample] - exact) / np.abs(exact)
        print(f"  {name:15s}: max relative error {rel[finite].max():.1e}, "
              f"max error / (eps kappa) {(rel[finite] / eps_kappa[finite]).max():.2g} (freqresp's bound: 10)")


if __name__ == "__main__":
    main()
