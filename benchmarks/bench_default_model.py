"""Benchmark: the artefact-free 16-mode model (pin-free-tip, "new") against the default (16
cantilever-with-tip modes, "old"), in one process.

Issue 12, item 2.  The default's top gimbal-free mode is a Ritz artefact (6.0 Hz instead of 3.45 Hz,
gimbal-rate residue 51 times too large); it sets the nonlinear integrator's default step and the
unfiltered delay-study limit (docs/model.md, "Poles against zeros").  Printed, for both models, with the same code:

* the nonlinear closed-loop response of ``reactionboom step --nonlinear --duration 2000`` (the
  default loops, the default attitude step; 4001 samples, every 0.5 s, so that every step below
  lands on them): CPU time (``time.process_time``: the machine is shared), the integrator step and
  its accuracy, the largest difference of any signal against the same model at half the step,
  relative to the signal's peak (the hold is second order, so that is 3/4 of the error).  Each model
  at its default step, and the new one at the largest step dividing the 0.1 s delay whose error is
  no larger than the old model's at its default step (the old one fails to converge above it);
* the unfiltered delay-study limit (``max_rate_gain``, rate loop alone) at 0.1, 0.5 and 1 s against
  30 and 40 pin-free-tip modes.

Run: ``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_default_model.py`` (about 5 minutes).
"""

import time

import numpy as np

import reactionboom as rb
from reactionboom.locus import max_rate_gain
from reactionboom.loops import DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP
from reactionboom.response import SIGNALS, nonlinear_response

OLD = {"n_modes": 16, "basis": "cantilever-tip"}
NEW = {"n_modes": 16, "basis": "pin-free-tip"}
DURATION, POINTS = 2000.0, 4001


def timed_response(model, step=None):
    start = time.process_time()
    resp = nonlinear_response(model, DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP, duration=DURATION, points=POINTS,
                              step=step)
    return resp, time.process_time() - start


def step_error(resp, half):
    """Largest difference over the signals, each relative to its peak, between two step sizes."""
    assert np.allclose(resp.time, half.time)
    return max(float(np.max(np.abs(resp.signals[n] - half.signals[n])) / max(np.max(np.abs(half.signals[n])), 1e-300))
               for n in SIGNALS)


def measure(name, model, step=None):
    resp, seconds = timed_response(model, step)
    half, _ = timed_response(model, resp.step / 2)
    error = step_error(resp, half)
    print(f"  {name}: {seconds:.2f} s CPU, step {resp.step:.4g} s, step-halving error {error:.2e} of the peaks "
          f"({resp.method.split(', ')[2]})", flush=True)
    return seconds, error


def main():
    config = rb.nominal()
    old, new = rb.BoomModel(config, **OLD), rb.BoomModel(config, **NEW)
    for model in (old, new):
        model.linearize()  # assembled before the clock starts
    print(f"step --nonlinear --duration {DURATION:g} (default loops, attitude step):")
    t_old, e_old = measure("old, 16 cantilever-tip modes, default step", old)
    t_new, e_new = measure("new, 16 pin-free-tip modes, default step", new)
    print(f"  speed-up at the default steps: {t_old / t_new:.1f}x (new error {e_new / e_old:.2g} of the old)")
    for m in (1, 2, 3, 4):
        t_eq, e_eq = measure(f"new at step {DEFAULT_GIMBAL_LOOP.delay:g} / {m} s", new, DEFAULT_GIMBAL_LOOP.delay / m)
        if e_eq <= e_old:
            print(f"  speed-up for the same accuracy: {t_old / t_eq:.1f}x", flush=True)
            break
    print("unfiltered delay-study limit D_B (N m s), rate loop alone:")
    models = {"old": old, "new": new,
              "30 pin-free-tip": rb.BoomModel(config, n_modes=30, basis="pin-free-tip"),
              "40 pin-free-tip": rb.BoomModel(config, n_modes=40, basis="pin-free-tip")}
    for delay in (0.1, 0.5, 1.0):
        parts = []
        for name, model in models.items():
            lim = max_rate_gain(model, delay)
            flag = ", truncation-limited" if lim.truncation_limited else ""
            parts.append(f"{name} {lim.value:.4g} ({lim.mode}{flag})")
        print(f"  delay {delay:g} s: " + "; ".join(parts), flush=True)


if __name__ == "__main__":
    main()
