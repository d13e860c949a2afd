"""Cost of building a boom mode set (reactionboom.beam) from cold caches.

For each boundary condition, n = 10 and n = 100 flexible modes, without a tip mass (mu = 0) and
with the nominal satellite's tip-mass ratio (Table 1: mu = M_T / M_u = 8.91), it times

    clear every functools cache of reactionboom.beam (_mode_set, the root tables, the quadrature),
    beam.mode_set(bc, n, mu), then its modal integrals: integral, moment, mass, stiffness,
    slope_product

with ``timeit`` (median of repeats, one call per repeat since each call is a cold build).  The
baseline, timed in the same process so that the ratio does not depend on the machine's speed, is
``numpy.linalg.eigh`` of a random symmetric n x n matrix (the eigenproblem of the same size a
finite-element or Rayleigh-Ritz model would solve instead).

Run: ``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_modes.py [--repeats R]``
"""

from __future__ import annotations

import argparse
import functools
import os
import statistics
import timeit

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

import reactionboom
from reactionboom import beam

SIZES = (10, 100)
INTEGRALS = ("integral", "moment", "mass", "stiffness", "slope_product")


def beam_caches():
    """Every ``functools.lru_cache``-wrapped function of :mod:`reactionboom.beam`."""
    return [obj for obj in vars(beam).values() if isinstance(obj, functools._lru_cache_wrapper)]


def clear_caches() -> None:
    beam._mode_set.cache_clear()
    for cached in beam_caches():
        cached.cache_clear()


def build(bc: str, n: int, mu: float) -> None:
    clear_caches()
    modes = beam.mode_set(bc, n, mu)
    for name in INTEGRALS:
        getattr(modes, name)


def median_time(stmt, repeats: int, number: int = 1) -> float:
    """Median over ``repeats`` of the time of one call (s)."""
    return statistics.median(t / number for t in timeit.repeat(stmt, number=number, repeat=repeats))


def eigh_time(n: int, repeats: int) -> float:
    rng = np.random.default_rng(12345)
    a = rng.standard_normal((n, n))
    a = a + a.T
    one = timeit.timeit(lambda: np.linalg.eigh(a), number=1)
    number = max(1, int(0.02 / max(one, 1e-7)))  # batch fast calls to ~20 ms for timer resolution
    return median_time(lambda: np.linalg.eigh(a), repeats, number)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15, help="timeit repeats (median reported)")
    args = parser.parse_args()

    mu_nominal = reactionboom.nominal().tip_mass_ratio
    build("pinned-free", 3, 0.0)  # warm imports and numpy/scipy code paths
    caches = ", ".join(sorted(c.__name__ for c in beam_caches()))
    print("Mode-set construction from cold caches (reactionboom.beam): roots, coefficients and the modal")
    print(f"integrals {', '.join(INTEGRALS)}.")
    print(f"Caches cleared before each call: {caches}.")
    print("Baseline: numpy.linalg.eigh of a random symmetric n x n matrix (seeded), same process.")
    print(f"Median of {args.repeats} repeats; OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}, "
          f"numpy {np.__version__}.")
    print()
    header = f"{'bc':<14}{'n':>5}{'mu':>8}{'mode set (ms)':>16}{'eigh n x n (ms)':>18}{'ratio':>10}"
    print(header)
    print("-" * len(header))
    baseline = {n: eigh_time(n, args.repeats) for n in SIZES}
    for bc in beam.BOUNDARY_CONDITIONS:
        for n in SIZES:
            for mu in (0.0, mu_nominal):
                t = median_time(functools.partial(build, bc, n, mu), args.repeats)
                print(f"{bc:<14}{n:>5}{mu:>8.3f}{1e3 * t:>16.3f}{1e3 * baseline[n]:>18.4f}{t / baseline[n]:>10.0f}")


if __name__ == "__main__":
    main()
