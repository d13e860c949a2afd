"""Benchmark: the default model against the old one (16 cantilever-with-tip modes), in one process.

Issue 12, item 2.  The old default's top gimbal-free mode was a Ritz artefact (6.0 Hz instead of
3.45 Hz, gimbal-rate residue 51 times too large); it set the nonlinear integrator's step and the
unfiltered delay-study limit.  Printed, for both models:

* the nonlinear closed-loop response (``reactionboom step --nonlinear --duration 2000``: the default
  loops, an attitude step): wall time, the integrator step, and its accuracy, measured as the
  largest difference of every signal against the same model at half the step (relative to the
  signal's peak); the ratio of the wall times;
* the unfiltered delay-study limit (``max_rate_gain``, rate loop alone) at 0.1, 0.5 and 1 s against
  30 and 40 pin-free-tip modes.

Run: ``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_default_model.py``.
"""

import time

import numpy as np

import reactionboom as rb
from reactionboom.locus import max_rate_gain
from reactionboom.loops import DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP
from reactionboom.response import SIGNALS, nonlinear_response

OLD = {"n_modes": 16, "basis": "cantilever-tip"}
NEW = {"n_modes": rb.DEFAULT_N_MODES, "basis": rb.DEFAULT_BASIS}


def timed_response(model, **options):
    start = time.perf_counter()
    resp = nonlinear_response(model, DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP, duration=2000.0, **options)
    return resp, time.perf_counter() - start


def step_error(resp, half):
    """Largest difference over the signals, each relative to its peak, between two step sizes."""
    worst = 0.0
    for name in SIGNALS:
        a, b = resp.signals[name], half.signals[name]
        worst = max(worst, float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300)))
    return worst


def main():
    config = rb.nominal()
    rows = {}
    for name, options in (("old", OLD), ("new", NEW)):
        model = rb.BoomModel(config, **options)
        resp, seconds = timed_response(model)
        half, _ = timed_response(model, step=resp.step / 2)
        rows[name] = (seconds, resp.step, step_error(resp, half))
        top = max(p.natural_frequency for p in model.poles()) / (2 * np.pi)
        print(f"{name}: {options['n_modes']} {options['basis']} modes, fastest pole {top:.4g} Hz: "
              f"step --nonlinear --duration 2000 in {seconds:.2f} s, integrator step {resp.step:.4g} s, "
              f"step-halving error {rows[name][2]:.2e} of the peaks")
    print(f"speed-up (old / new wall time): {rows['old'][0] / rows['new'][0]:.1f}x")
    print("unfiltered delay-study limit D_B (N m s), rate loop alone:")
    models = {"old": rb.BoomModel(config, **OLD), "new": rb.BoomModel(config, **NEW),
              "30 pin-free-tip": rb.BoomModel(config, n_modes=30, basis="pin-free-tip"),
              "40 pin-free-tip": rb.BoomModel(config, n_modes=40, basis="pin-free-tip")}
    for delay in (0.1, 0.5, 1.0):
        parts = []
        for name, model in models.items():
            lim = max_rate_gain(model, delay)
            flag = ", truncation-limited" if lim.truncation_limited else ""
            parts.append(f"{name} {lim.value:.4g} ({lim.mode}{flag})")
        print(f"  delay {delay:g} s: " + "; ".join(parts))


if __name__ == "__main__":
    main()
