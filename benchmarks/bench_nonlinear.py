"""Benchmark: the nonlinear closed-loop response of the default model, its step against its accuracy.

``reactionboom step --nonlinear --duration 2000`` in Python: the default 16-mode model and loops, the
default 1e-3 rad attitude step, 4001 samples.  Printed, in one process: CPU time (``time.process_time``:
the machine may be shared; the least of a few runs) and relaxation sweeps at the default step
(``h omega_max <= 0.5``, 12.5 ms) and at one step per pick-off delay (0.1 s), the error of each (the largest
difference of any signal against the same integrator at ``delay / 16`` and ``rtol = 1e-10``, relative to the
signal's peak; the integrator converges at order 2, tests/test_response.py), and the ratio of the two
times; one step a delay at ``rtol = 1e-10`` (the default until 2026-12-18; the error is the step's); each
time against the previous integrator's (below).  Also the linear loop with the exact delay (``simulate``)
at one and eight steps per delay against the converged response.

The previous integrator (the delayed rate held first-order between samples, before the delayed state)
took 10.3-10.7 s at the default step with an error of 2.2e-5, and was 2.0e-3 off at 0.1 s
(docs/performance.md, section 4), on 16 cantilever-tip modes (the default until 2026-12-18).  Both the
default model (21 pin-free-tip-residual shapes) and those 16 modes are measured.

Run: ``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_nonlinear.py`` (about 6 minutes).
"""

import time

import numpy as np

import reactionboom as rb
from reactionboom.delayline import simulate
from reactionboom.loops import DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP
from reactionboom.response import SIGNALS, default_step, nonlinear_response

DURATION, POINTS = 2000.0, 4001
REPEAT = {"default step": 2, "one step a delay": 5}  # CPU time: the least of these runs


def error(resp, ref) -> float:
    return max(float(np.max(np.abs(resp[n] - ref[n])) / max(np.max(np.abs(ref[n])), 1e-300)) for n in SIGNALS)


def run(model, step, repeat=1, rtol=None):
    """The response and its CPU time, the least of ``repeat`` runs (the machine's noise is one-sided)."""
    seconds = []
    for _ in range(repeat):
        start = time.process_time()
        kw = {} if rtol is None else {"rtol": rtol}  # None: the default
        resp = nonlinear_response(model, DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP, duration=DURATION, points=POINTS,
                                  step=step, **kw)
        seconds.append(time.process_time() - start)
    return resp, min(seconds)


def main():
    # the default model, and the one the previous integrator's figures are of (the default until 2026-12-18)
    for model in (rb.BoomModel(rb.nominal()), rb.BoomModel(rb.nominal(), n_modes=16, basis="cantilever-tip")):
        bench(model)


def bench(model):
    model.linearize()  # assembled before the clock starts
    tau = DEFAULT_GIMBAL_LOOP.delay
    ref, _ = run(model, tau / 16, rtol=1e-10)
    print(f"nonlinear response, {model.n_modes} {model.basis} modes, {DURATION:g} s, default loops and attitude step")
    times = {}
    for name, step in (("default step", default_step(model, DEFAULT_GIMBAL_LOOP)), ("one step a delay", tau)):
        resp, seconds = run(model, step, repeat=REPEAT[name])
        times[name] = seconds
        sweeps = resp.method.split(", ")[3]
        print(f"  {name:16s} h = {resp.step:.4g} s: {seconds:6.2f} s CPU, {sweeps}, "
              f"error {error(resp, ref):.2e}")
    ratio = times["default step"] / times["one step a delay"]
    print(f"  one step a delay is {ratio:.1f}x faster than the default step")
    resp, seconds = run(model, tau, repeat=REPEAT["one step a delay"], rtol=1e-10)
    print(f"  one step a delay, rtol 1e-10 (the default until 2026-12-18): {seconds:6.2f} s CPU, "
          f"{resp.method.split(', ')[3]}, error {error(resp, ref):.2e}")
    for name, now in (*times.items(), ("one step a delay, rtol 1e-10", seconds)):
        print(f"  {name}: {10.3 / now:.1f}-{10.7 / now:.1f}x faster than the previous integrator (10.3-10.7 s)")
    t = np.linspace(0.0, DURATION, POINTS)
    out = {m: np.asarray(simulate(model, t, DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP, inputs={"theta_c": 1e-3},
                                  steps_per_delay=m).outputs) for m in (32, 8, 1)}
    scale = np.max(np.abs(out[32]), axis=1, keepdims=True)
    for m in (8, 1):
        print(f"  linear, exact delay, {m} step(s) a delay: {np.max(np.abs(out[m] - out[32]) / scale):.2e} "
              "of the response against 32")


if __name__ == "__main__":
    main()
