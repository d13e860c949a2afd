"""Time to tune each loop for the default model (issue target: under 10 s each), and both together.

The model is ``BoomModel(nominal())``: 16 cantilever-with-tip modes, 37 plant states, 45 closed-loop
states with the Pade delay (order 4) and the two second-order roll-off filters.  Default requirements
(:mod:`reactionboom.tuning`): attitude bandwidth 2e-4 Hz, rigid damping 0.7, delay 0.1 s, gain margin 2
at every flexible resonance, flexible damping 0.0025; libration damping 0.5, wheel roll-off at 20 times
the orbital rate, wheel speed at most 50 rad/s under a 1e-4 N m boom torque.  Each tuning is run
``REPEATS`` times (fresh model each time, so no cached linearisation helps) and the best and median
wall times are reported with the tuned gains and whether every requirement is met; then the paper's
four-mode model for comparison, and an infeasible request (with its diagnosis) to show what that costs.

Where the time goes (gimbal loop): the roll-off corner search (about 15 corners), each needing the
attitude fit (bandwidth by a secant on the frequency response, least design damping by a grid and
Brent: some 40 closed-loop eigenvalue problems at 0.2 ms and 100 frequency-response solves) and the
flexible gain margins (the flexible poles followed over a logarithmic gain grid with refinement).

Run: ``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_tuning.py``
"""

from __future__ import annotations

import statistics
import time

import numpy as np

import reactionboom as rb
from reactionboom.loops import closed_loop
from reactionboom.tuning import tune_gimbal_loop, tune_loops, tune_wheel_loop

REPEATS = 3
TARGET_S = 10.0


TUNERS = (("gimbal loop", tune_gimbal_loop), ("wheel loop", tune_wheel_loop), ("both loops", tune_loops))


def timed(fn, n_modes: int, **kwargs):
    times, result = [], None
    for _ in range(REPEATS):
        model = rb.BoomModel(rb.nominal(), n_modes=n_modes)
        start = time.perf_counter()
        result = fn(model, **kwargs)
        times.append(time.perf_counter() - start)
    return min(times), statistics.median(times), result


def baseline(n_modes: int, repeats: int = 200) -> float:
    """Best time of one eigenvalue problem of the default closed loop: the tuner's unit of work."""
    A = closed_loop(rb.BoomModel(rb.nominal(), n_modes=n_modes)).A
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        np.linalg.eigvals(A)
        times.append(time.perf_counter() - start)
    return min(times)


def describe(result) -> str:
    parts = []
    if result.tuned in ("gimbal", "both"):
        g = result.gimbal
        corner = g.roll_off.lowpass_frequency / (2 * 3.141592653589793)
        parts.append(f"K_B {g.K_B:.5g} N*m/rad, D_B {g.D_B:.5g} N*m*s, corner {corner:.4g} Hz")
    if result.tuned in ("wheel", "both"):
        w = result.wheel
        parts.append(f"K_W {w.K_W:.5g} N*m/rad, D_W {w.D_W:.5g} s")
    return "; ".join(parts)


def main() -> None:
    for n_modes, title in ((16, "the default model (16 modes)"), (4, "4 modes (cantilever-with-tip)")):
        unit = baseline(n_modes)
        print(f"tuning {title}, best / median of {REPEATS} (target < {TARGET_S:g} s a loop); baseline: one "
              f"closed-loop eigenvalue problem {1e3 * unit:.3f} ms, ratios are best time / baseline")
        for name, fn in TUNERS:
            best, median, r = timed(fn, n_modes)
            flag = "" if name == "both loops" or best < TARGET_S else "  ** over target **"
            met = "met" if r.feasible else "NOT MET"
            print(f"  {name:<12} {best:6.2f} s / {median:6.2f} s  ({best / unit:7.0f} x)  {met}: {describe(r)}{flag}")
    model = rb.BoomModel(rb.nominal())
    start = time.perf_counter()
    r = tune_gimbal_loop(model, bandwidth_hz=0.01, delay=1.0)
    print(f"infeasible request (0.01 Hz, 1 s delay, 16 modes) with its diagnosis: {time.perf_counter() - start:.2f} s")
    print(f"  {r.reason}")


if __name__ == "__main__":
    main()
