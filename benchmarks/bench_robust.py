"""Cost of one sample of a robust study, as a ratio to one closed-loop eigenvalue solve plus its margins,
and the speed-up on local worker processes; the samples per hour a user gets.

The design is ``examples/design.toml`` (16 cantilever-with-tip modes, 45 closed-loop states), the
uncertainty ``examples/uncertainty.toml`` (EI, damping, tip mass, pitch inertia, delay).

* reference: on a model already built, ``numpy.linalg.eigvals`` of the closed-loop state matrix plus
  :func:`reactionboom.margins.margins` of both loops (phase, gain, delay and disk margins);
* a sample: :func:`reactionboom.robust.evaluate_sample` -- the design's values set, the model built from
  scratch, :func:`reactionboom.tuning.evaluate_loops` (poles labelled by continuation from the open loop,
  pole groups by mode shape, bandwidth, damping of every group, peak wheel speed after a disturbance, the
  eigenvalue gain margin of each loop at every flexible resonance) and the margins of both loops;
* the study: :func:`reactionboom.robust.run_study` of ``--samples`` Monte Carlo samples serially and on
  ``--workers`` local processes (start-up included), same results checked.

Run: ``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_robust.py [--samples 16] [--workers 2] [--modes 16]``
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

from reactionboom.config import load_design
from reactionboom.loops import closed_loop
from reactionboom.margins import margins
from reactionboom.robust import evaluate_sample, load_uncertainty, run_study

ROOT = Path(__file__).resolve().parents[1]
TARGET_RATIO = 3.0


def best_and_median(fn, repeats: int) -> tuple[float, float]:
    """Best and median wall time; CPU time (``time.process_time``) is the best on a shared machine, whose
    wall time counts the other jobs: :data:`CPU` keeps the best CPU time of each call."""
    times, cpu = [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    CPU.append(min(cpu))
    return min(times), statistics.median(times)


CPU: list[float] = []


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=16)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--modes", type=int, default=16)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()

    design = load_design(ROOT / "examples" / "design.toml")
    u = load_uncertainty(ROOT / "examples" / "uncertainty.toml", design=design)
    model = design.boom_model(n_modes=args.modes)

    def reference():
        np.linalg.eigvals(closed_loop(model, design.gimbal, design.wheel).A)
        for loop in ("gimbal", "wheel"):
            margins(model, loop, gimbal=design.gimbal, wheel=design.wheel)

    def eigen_only():
        np.linalg.eigvals(closed_loop(model, design.gimbal, design.wheel).A)

    values = u.nominal(design)
    ref, ref_med = best_and_median(reference, args.repeats)
    eig, _ = best_and_median(eigen_only, args.repeats)
    full, full_med = best_and_median(lambda: evaluate_sample(design, values, u, n_modes=args.modes), args.repeats)
    lean, _ = best_and_median(lambda: evaluate_sample(design, values, u, n_modes=args.modes, margins=False),
                              args.repeats)
    print(f"{args.modes} modes; best (median) wall time of {args.repeats}")
    print(f"  closed-loop eigenvalues alone:            {1e3 * eig:8.2f} ms")
    print(f"  reference (eigenvalues + both margins):   {1e3 * ref:8.2f} ms ({1e3 * ref_med:.2f})")
    print(f"  one sample, with margins:                 {1e3 * full:8.2f} ms ({1e3 * full_med:.2f})")
    print(f"  one sample, requirements only:            {1e3 * lean:8.2f} ms")
    ratio = full / ref
    cpu_ref, _, cpu_full, cpu_lean = CPU
    print(f"  CPU time: reference {1e3 * cpu_ref:.0f} ms, sample {1e3 * cpu_full:.0f} ms, requirements only "
          f"{1e3 * cpu_lean:.0f} ms")
    print(f"  ratio sample / reference: {ratio:.2f} wall, {cpu_full / cpu_ref:.2f} CPU (target <= {TARGET_RATIO:g}: "
          f"{'met' if max(ratio, cpu_full / cpu_ref) <= TARGET_RATIO else 'NOT met'})")
    print(f"  samples per hour on one quiet core (CPU time): {3600 / cpu_full:.0f} with margins, "
          f"{3600 / cpu_lean:.0f} without")

    t0 = time.perf_counter()
    serial = run_study(design, u, samples=args.samples, seed=1, n_modes=args.modes)
    t_serial = time.perf_counter() - t0
    t0 = time.perf_counter()
    parallel = run_study(design, u, samples=args.samples, seed=1, n_modes=args.modes, workers=args.workers)
    t_parallel = time.perf_counter() - t0
    same = serial.as_dict() == parallel.as_dict()
    print(f"study of {args.samples} samples: serial {t_serial:.1f} s, {args.workers} workers {t_parallel:.1f} s "
          f"(speed-up {t_serial / t_parallel:.2f}; identical results: {same})")
    per = t_serial / args.samples
    print(f"samples per hour: {3600 / per:.0f} on one process, {3600 / t_parallel * args.samples:.0f} on "
          f"{args.workers}; N workers of this speed give about N x {3600 / per:.0f} per hour")


if __name__ == "__main__":
    main()
