"""Probe: what a compiled kernel (numba) would buy for a root locus in a gain, against numpy and python-control.

Not part of the package (numba is not a dependency); this measures the case for an optional extra.  A
root locus asks for its values one at a time (the refinement decides each from the last), so each value is
one small Newton solve of the secular equation (``reactionboom.secular``): about 36 roots at 16 modes, a few
steps, all numpy per-call overhead.  Printed, for ``K_B`` on the default model (the gimbal loop alone, no
delay or filter, 101 values): time per value of

* ``secular.LocusPoles`` (numpy, certified: converged, separated, trace),
* the same Newton steps compiled by numba (every root, the same stopping rule and the trace check; the
  starting values extrapolated from the last two values, as LocusPoles does), and its compile time,
* python-control (``control.feedback`` + ``control.poles``) at the same values,

and the largest difference of the numba roots from LocusPoles', relative to each root's size (floored at
``1e-3 1/s``).  Without numba it says so and stops.

Run: ``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_numba_probe.py`` (needs ``pip install numba``).
"""

import sys
import time

import control
import numpy as np

import reactionboom as rb
from reactionboom import secular
from reactionboom.locus import _Family
from reactionboom.loops import GimbalLoop

try:
    import numba
except ImportError:  # pragma: no cover
    print("numba is not installed (pip install numba): nothing to probe")
    sys.exit(0)

VALUES = 101


@numba.njit(cache=False)
def newton_point(z, lam, ru, x, zeros, rtol, floor, max_steps):
    """Newton on every root of ``1 + x sum ru_j / (s - lam_j) = 0`` (times ``s^-zeros``), each to
    ``|step| <= max(rtol |z|, floor)``; returns the roots and whether all converged."""
    n = z.shape[0]
    out = z.copy()
    ok = True
    for i in range(n - zeros):
        s = out[i]
        done = False
        for _ in range(max_steps):
            for j in range(lam.shape[0]):
                if s == lam[j]:  # exactly at an open-loop eigenvalue: evaluate next to it
                    s += 0.25 * floor
            F = 0j
            G = 0j
            T = 0j
            for j in range(lam.shape[0]):
                w = 1.0 / (s - lam[j])
                F += ru[j] * w
                G += ru[j] * w * w
                T += w
            if zeros:
                T -= zeros / s
            d = 1.0 - x * F
            if d == 0:  # exactly at a root (numba raises where numpy gives inf): no step
                step = 0j
            else:
                step = 1.0 / (T + x * G / d)
            s -= step
            if abs(step) <= max(rtol * abs(s), floor):
                done = True
                break
        out[i] = s
        ok = ok and done
    for i in range(n - zeros, n):
        out[i] = 0.0
    return out, ok


def main():
    model = rb.BoomModel(rb.nominal())
    model.linearize()
    gimbal = GimbalLoop(K_B=0.0, D_B=0.0)
    family = _Family(model, "K_B", gimbal, None)
    locus = family.secular()
    fam = locus.family
    values = np.linspace(0.0, 10.0 * 4e-3, VALUES)
    start = time.perf_counter()
    ref = [locus(v)[: len(fam.rows)] for v in values]
    t_numpy = (time.perf_counter() - start) / VALUES
    zeros = [int(fam.cyclic_zeros(v, 0.0)) for v in values]
    floor = secular.CERTIFY_FLOOR * fam.radius
    lam, ru = fam.lam.astype(complex), fam.ru.astype(complex)
    start = time.perf_counter()
    newton_point(ref[1].astype(complex), lam, ru, values[1], zeros[1], secular.CERTIFY_RTOL, floor, secular.MAX_STEPS)
    compile_s = time.perf_counter() - start

    def run():
        roots = [ref[0].astype(complex)]
        good = 0
        for k in range(1, VALUES):
            guess = roots[-1] if k < 2 else roots[-1] + (roots[-1] - roots[-2])
            z, ok = newton_point(guess, lam, ru, values[k], zeros[k], secular.CERTIFY_RTOL, floor, secular.MAX_STEPS)
            trace = fam.trace[0] + values[k] * fam.trace[1]
            ok = ok and abs(z.sum() - trace) <= secular.trace_tolerance(z, fam.norm, floor)[0]  # the package's
            good += bool(ok)
            roots.append(z if ok else ref[k])  # not certified: the package would reseed (not timed here)
        return roots, good

    start = time.perf_counter()
    roots, good = run()
    t_numba = (time.perf_counter() - start) / (VALUES - 1)
    worst = 0.0
    for a, b in zip(roots[1:], ref[1:], strict=True):  # each root against the nearest of LocusPoles'
        d = np.abs(a[:, None] - b[None, :]).min(axis=1) / np.maximum(np.abs(a), 1e-3)
        worst = max(worst, float(d.max()))
    plant = model.linearize()[["theta", "eps_dot"], ["T_B"]]
    start = time.perf_counter()
    for v in values:
        control.poles(control.feedback(plant, np.array([[-v, 0.0]])))
    t_pc = (time.perf_counter() - start) / VALUES
    print(f"root locus in K_B, default model ({len(fam.rows)} roots a value), {VALUES} values, per value:")
    print(f"  secular.LocusPoles (numpy, certified): {t_numpy * 1e3:.3f} ms")
    print(f"  the same Newton steps, numba:          {t_numba * 1e3:.4f} ms  (compile {compile_s:.2f} s; "
          f"{good} of "
          f"{VALUES - 1} values converged and trace-checked (the rest would be reseeded, not timed); "
          f"largest difference {worst:.1e})")
    print(f"  python-control feedback + poles:       {t_pc * 1e3:.3f} ms")
    print(f"  numba / numpy: {t_numpy / t_numba:.0f}x; numba / python-control: {t_pc / t_numba:.0f}x; "
          f"numpy / python-control: {t_pc / t_numpy:.2f}x")


if __name__ == "__main__":
    main()
