"""Speed of reactionboom.frequency.freqresp against python-control's frequency_response.

The accurate model (``BoomModel(nominal())``: 16 modes, cantilever-with-tip basis, 37 states, all
6 x 4 channels) on 10,000 log-spaced frequencies from 1e-5 to 1e3 rad/s, both in this process, the
median of several repeats after one warm-up.  Prints both times, the ratio, and how far the two
results are apart: overall, and where the componentwise condition number says python-control is
accurate (``eps * kappa <= 1e-10`` for the gimbal channel ``eps_dot / T_B``; elsewhere the
difference is python-control's error, see tests/test_frequency.py).

Run: ``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_freqresp.py``
"""

from __future__ import annotations

import statistics
import time

import control
import numpy as np

import reactionboom
from reactionboom.frequency import freqresp
from reactionboom.statespace import BoomModel

N_FREQUENCIES = 10_000
REPEATS = 7


def timed(fun, *args) -> tuple[float, np.ndarray]:
    """Median wall time (s) of ``REPEATS`` calls after a warm-up, and the result."""
    result = fun(*args)
    times = []
    for _ in range(REPEATS):
        start = time.perf_counter()
        fun(*args)
        times.append(time.perf_counter() - start)
    return statistics.median(times), result


def condition(sys, omega, i, j) -> np.ndarray:
    """Componentwise condition number of channel (i, j) (see tests/test_frequency.py)."""
    M = 1j * omega[:, None, None] * np.eye(sys.nstates) - sys.A
    x = np.linalg.solve(M, sys.B[None, :, j, None])[..., 0]
    y = np.linalg.solve(np.swapaxes(M, 1, 2), sys.C[i][None, :, None])[..., 0]
    return np.einsum("fi,fij,fj->f", np.abs(y), np.abs(M), np.abs(x)) / np.abs(x @ sys.C[i])


def main() -> None:
    model = BoomModel(reactionboom.nominal())
    sys = model.linearize()
    omega = np.logspace(-5, 3, N_FREQUENCIES)
    t_ours, ours = timed(freqresp, sys, omega)
    t_theirs, response = timed(control.frequency_response, sys, omega)
    theirs = response.complex
    rel = np.abs(ours - theirs) / np.abs(theirs)
    i, j = sys.output_labels.index("eps_dot"), sys.input_labels.index("T_B")
    accurate = np.finfo(float).eps * condition(sys, omega, i, j) <= 1e-10
    print(f"system: {model!r}, {sys.nstates} states, {sys.noutputs} x {sys.ninputs} channels")
    print(f"frequencies: {N_FREQUENCIES} log-spaced, {omega[0]:g} to {omega[-1]:g} rad/s; median of {REPEATS}")
    print(f"reactionboom.frequency.freqresp : {1e3 * t_ours:8.1f} ms")
    print(f"control.frequency_response      : {1e3 * t_theirs:8.1f} ms")
    print(f"ratio (python-control / ours)   : {t_theirs / t_ours:8.1f}")
    print(f"max relative difference, all channels and frequencies : {rel.max():.1e}")
    print(f"max relative difference, eps_dot/T_B where eps*kappa <= 1e-10 ({accurate.sum()} of {len(omega)}): "
          f"{rel[i, j, accurate].max():.1e}")


if __name__ == "__main__":
    main()
