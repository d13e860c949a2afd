"""The worst-case search against the worst of many samples, and the speed-up of local workers (issue 14).

``--samples`` Monte Carlo satellites of ``examples/design.toml`` under ``examples/uncertainty.toml``
(``--modes`` modes, margins off: the requirement searched is the eigenvalue gain margin of the gimbal loop at
every flexible resonance, which the tuner's measurement gives), run on ``--workers`` local processes; then
:func:`reactionboom.robust.worst.worst_case` started from the study's five worst samples (as ``reactionboom
robust --worst-case gain_margin``).  Printed, and checked with ``assert``: the satellite found is at least as bad
as the worst sample, and its value measured again on the satellite rebuilt from scratch is the same.  The
speed-up: the first ``--speedup-samples`` samples serially and on the workers, wall time, same results.

Run: ``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_robust_worst.py [--samples 10000] [--modes 2] [--workers 2]``
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from reactionboom.config import load_design
from reactionboom.robust import load_uncertainty, run_study, worst_of_study

ROOT = Path(__file__).resolve().parents[1]
REQUIREMENT = "min_gain_margin_gimbal"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=10_000)
    parser.add_argument("--modes", type=int, default=2)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--speedup-samples", type=int, default=64)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    design = load_design(ROOT / "examples" / "design.toml")
    uncertainty = load_uncertainty(ROOT / "examples" / "uncertainty.toml", design=design)
    common = {"n_modes": args.modes, "margins": False, "seed": args.seed}

    t0 = time.perf_counter()
    serial = run_study(design, uncertainty, samples=args.speedup_samples, **common)
    t1 = time.perf_counter()
    parallel = run_study(design, uncertainty, samples=args.speedup_samples, workers=args.workers, **common)
    t2 = time.perf_counter()
    same = [s.requirements for s in serial.samples] == [s.requirements for s in parallel.samples]
    print(f"{args.speedup_samples} samples, {args.modes} modes: serial {t1 - t0:.1f} s, {args.workers} workers "
          f"{t2 - t1:.1f} s (speed-up {(t1 - t0) / (t2 - t1):.2f}, start-up included); identical results: {same}")
    assert same

    t0 = time.perf_counter()
    study = run_study(design, uncertainty, samples=args.samples, workers=args.workers, **common)
    t1 = time.perf_counter()
    worst = study.summary(REQUIREMENT)
    print(f"{args.samples} samples on {args.workers} workers: {t1 - t0:.0f} s "
          f"({args.samples / (t1 - t0) * 3600:.0f} samples per hour); worst {REQUIREMENT} {worst.worst_value:.6g} "
          f"(sample {worst.worst_index}); pass fraction {worst.fraction:.4f}")
    found = worst_of_study(study, design, uncertainty, objective="gain_margin")
    t2 = time.perf_counter()
    print(f"worst case: {found.value:.6g} (rebuilt from scratch: {found.checked:.6g}) after {found.evaluations} "
          f"evaluations, {t2 - t1:.0f} s; values {dict(zip(found.names, found.values.round(6), strict=True))}")
    assert found.value <= worst.worst_value, "the search must be at least as bad as the worst sample"
    assert abs(found.checked / found.value - 1) < 1e-9, "the rebuilt satellite must measure the same"


if __name__ == "__main__":
    main()
