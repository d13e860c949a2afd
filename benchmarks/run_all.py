"""Every speed ratio of the package's kernels against python-control, in one run and one process.

Prints, with the machine and which python-control path is the baseline (SLICOT's TB05AD for frequency
responses when slycot is importable, else numpy's dense LU per frequency):

1. frequency response, ``reactionboom.frequency.freqresp`` against ``control.frequency_response``: the
   default model (21 pin-free-tip-residual shapes) on 10,000 log-spaced frequencies, all channels, orbit on and off; the
   error of each against 34-digit arithmetic (mpmath) at a sample of frequencies (two next to each
   libration), in units of ``eps * kappa`` (``kappa`` the componentwise condition number of the channel
   at that frequency; freqresp's bound is 10);
2. the (K_B, D_B) grid, ``reactionboom.locus.pole_grid`` (secular equation, ``reactionboom.secular``)
   against ``control.feedback`` + ``control.poles`` per point, with the number of grid points that fell
   back to dense eigenvalues; then the root locus in ``D_B`` and ``K_B`` (``root_locus``, end to end)
   against the same baseline at its values and against itself with the secular equation off;
3. both against the number of modes (4, 8, 16, 32, 64, 100), with the fitted exponent ``t ~ n^p`` of
   the package's time in the number of states.

python-control's cost per grid point does not depend on the point, so it is timed on a sample of the
grid points (:data:`BASELINE_POINTS`) and scaled to the grid; each timing is the median of
:data:`REPEATS` runs after a warm-up (a 2-core machine shared with other jobs: medians, and both sides
timed in the same process, interleaved).

Run: ``OPENBLAS_NUM_THREADS=1 python benchmarks/run_all.py [--quick]`` (``--quick``: fewer
frequencies, grid points and modes, for a smoke test).
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import control
import numpy as np

import reactionboom as rb
from reactionboom.frequency import freqresp
from reactionboom.locus import pole_grid
from reactionboom.loops import GimbalLoop, rigid_body_gimbal_gains
from reactionboom.params import Orbit

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_freqresp import condition, reference, timed  # benchmarks/ is on the path
from bench_locus import locus_run

REPEATS = 5
BASELINE_POINTS = 400
MODES = (4, 8, 16, 32, 64, 100)
EPS = np.finfo(float).eps


def machine() -> str:
    load = os.getloadavg() if hasattr(os, "getloadavg") else ("?",) * 3
    return (f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, load average "
            f"{load[0]:.1f} (shared with other jobs), python {platform.python_version()}, numpy {np.__version__}, "
            f"python-control {control.__version__}, OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}")


def baseline_path() -> str:
    if control.exception.slycot_check():
        import slycot

        return f"SLICOT TB05AD (slycot {slycot.__version__})"
    return "numpy dense LU per frequency (no slycot)"


def worst(result, exact, eps_kappa) -> float:
    ok = np.isfinite(eps_kappa) & (exact != 0)
    return float(np.max(np.abs(result - exact)[ok] / np.abs(exact[ok]) / eps_kappa[ok]))


def frequency_section(frequencies: int, accuracy: bool) -> None:
    print(f"\n1. frequency response: {frequencies} log-spaced frequencies, 1e-5 to 1e3 rad/s, all channels")
    print(f"   baseline: control.frequency_response, {baseline_path()}")
    print(f"   {'model':<38}{'ours (ms)':>10}{'control (ms)':>13}{'ratio':>7}"
          f"{'ours/(eps k)':>14}{'control/(eps k)':>16}")
    omega = np.logspace(-5, 3, frequencies)
    for orbit in ("on", "off"):
        config = rb.nominal() if orbit == "on" else dataclasses.replace(rb.nominal(), orbit=Orbit(0.0))
        model = rb.BoomModel(config)
        label = f"{model.n_modes} {model.basis}"
        sys = model.linearize()
        t_ours, ours = timed(freqresp, sys, omega, repeats=REPEATS)
        t_theirs, theirs = timed(lambda s, w: control.frequency_response(s, w).complex, sys, omega, repeats=REPEATS)
        errors = ("-", "-")
        if accuracy:
            magnitude = np.sort(np.abs(np.linalg.eigvals(sys.A)))
            librations = magnitude[(magnitude > 1e-5) & (magnitude < 1e-2)]
            near = np.array([int(np.searchsorted(omega, w)) + k for w in librations for k in (-1, 0)], dtype=int)
            sample = np.unique(np.concatenate([np.arange(0, frequencies, max(frequencies // 12, 1)), near]))
            sample = sample[sample < frequencies]
            exact = reference(sys, omega[sample])
            eps_kappa = EPS * condition(sys, omega[sample])
            errors = (f"{worst(ours[:, :, sample], exact, eps_kappa):.2g}",
                      f"{worst(theirs[:, :, sample], exact, eps_kappa):.2g}")
        print(f"   {label + ', orbit ' + orbit:<38}{1e3 * t_ours:>10.1f}{1e3 * t_theirs:>13.1f}"
              f"{t_theirs / t_ours:>7.1f}{errors[0]:>14}{errors[1]:>16}")


class _Count(logging.Handler):
    def __init__(self):
        super().__init__(logging.INFO)
        self.fallbacks = 0

    def emit(self, record):
        self.fallbacks += int(record.args[0])


def grid_run(model, n: int):
    """(ours s, control s for the whole grid, fallbacks) on an ``n x n`` grid of (K_B, D_B)."""
    K, D = rigid_body_gimbal_gains(model)
    kb, db = np.linspace(0.0, 10.0 * K, n), np.linspace(0.0, 10.0 * D, n)
    gimbal = GimbalLoop(K_B=0.0, D_B=0.0)
    sub = model.linearize()[["theta", "eps_dot"], ["T_B"]]
    rng = np.random.default_rng(0)
    pick = rng.integers(0, n, size=(min(BASELINE_POINTS, n * n), 2))

    def theirs():
        for i, j in pick:
            control.poles(control.feedback(sub, np.array([[-kb[i], db[j]]])))

    counter = _Count()
    log = logging.getLogger("reactionboom.secular")
    log.addHandler(counter)
    log.setLevel(logging.INFO)
    try:
        pole_grid(model, "K_B", kb, "D_B", db, gimbal=gimbal)  # warm-up; its fallbacks are the count
        fallbacks = counter.fallbacks
        ours, base = [], []
        for _ in range(3):  # interleaved
            start = time.perf_counter()
            pole_grid(model, "K_B", kb, "D_B", db, gimbal=gimbal)
            ours.append(time.perf_counter() - start)
            start = time.perf_counter()
            theirs()
            base.append((time.perf_counter() - start) * (n * n) / len(pick))
    finally:
        log.removeHandler(counter)
    return statistics.median(ours), statistics.median(base), fallbacks


def grid_section(n: int) -> None:
    print(f"\n2. closed-loop poles on a {n} x {n} grid of (K_B, D_B), 0 to 10x the rigid-body design, wheel free")
    print(f"   baseline: control.feedback + control.poles per point (timed on {BASELINE_POINTS} random points)")
    print(f"   {'model':<38}{'ours (s)':>10}{'control (s)':>13}{'ratio':>7}{'fallbacks':>11}")
    for orbit in ("on", "off"):
        config = rb.nominal() if orbit == "on" else dataclasses.replace(rb.nominal(), orbit=Orbit(0.0))
        model = rb.BoomModel(config)
        ours, base, fallbacks = grid_run(model, n)
        label = f"{model.n_modes} {model.basis}, orbit {orbit}"
        print(f"   {label:<38}{ours:>10.2f}{base:>13.2f}{base / ours:>7.1f}{fallbacks:>11}")


def locus_section(repeats: int) -> None:
    print("\n2b. root locus in one gain, reactionboom.locus.root_locus, default span and points, loops open,"
          " end to end")
    print("   baseline: control.feedback + control.poles at the values the refinement produced; 'dense': the same")
    print("   root_locus with the secular equation switched off (dense eigenvalues per value)")
    print(f"   {'model, gain':<38}{'values':>7}{'inserted':>9}{'ours (s)':>10}{'dense (s)':>10}{'control (s)':>12}"
          f"{'ratio':>7}{'dense':>7}{'fallbacks':>10}")
    for orbit in ("on", "off"):
        config = rb.nominal() if orbit == "on" else dataclasses.replace(rb.nominal(), orbit=Orbit(0.0))
        model = rb.BoomModel(config)
        for parameter in ("D_B", "K_B"):
            r = locus_run(model, parameter, repeats)
            path = "" if r["secular"] else "  (dense path)"
            label = f"{model.n_modes} {model.basis}, orbit {orbit}, {parameter}"
            print(f"   {label:<38}{r['values']:>7}{r['inserted']:>9}"
                  f"{r['ours']:>10.3f}{r['dense']:>10.3f}{r['control']:>12.3f}{r['control'] / r['ours']:>7.2f}"
                  f"{r['control'] / r['dense']:>7.2f}{r['fallbacks']:>10}{path}")


def scaling_section(modes, frequencies: int, n: int) -> None:
    print(f"\n3. scaling in the number of modes (orbit on; {frequencies} frequencies; {n} x {n} grid)")
    print(f"   {'modes':>5}{'states':>7}{'freqresp (ms)':>15}{'control (ms)':>14}{'ratio':>7}"
          f"{'grid (s)':>10}{'control (s)':>13}{'ratio':>7}{'fallbacks':>11}")
    omega = np.logspace(-5, 3, frequencies)
    states, t_freq, t_grid = [], [], []
    for m in modes:
        model = rb.BoomModel(rb.nominal(), n_modes=m)
        sys = model.linearize()
        t_ours, _ = timed(freqresp, sys, omega, repeats=3)
        t_theirs, _ = timed(lambda s, w: control.frequency_response(s, w).complex, sys, omega, repeats=3)
        ours, base, fallbacks = grid_run(model, n)
        states.append(sys.nstates)
        t_freq.append(t_ours)
        t_grid.append(ours)
        print(f"   {m:>5}{sys.nstates:>7}{1e3 * t_ours:>15.1f}{1e3 * t_theirs:>14.1f}{t_theirs / t_ours:>7.1f}"
              f"{ours:>10.2f}{base:>13.2f}{base / ours:>7.1f}{fallbacks:>11}")
    if len(states) > 1:
        p_freq = np.polyfit(np.log(states), np.log(t_freq), 1)[0]
        p_grid = np.polyfit(np.log(states), np.log(t_grid), 1)[0]
        print(f"   fitted exponents (time ~ states^p): freqresp p = {p_freq:.2f}, grid p = {p_grid:.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer frequencies, grid points and modes")
    args = parser.parse_args()
    print(f"machine: {machine()}")
    frequencies, n = (2000, 30) if args.quick else (10_000, 100)
    frequency_section(frequencies, accuracy=not args.quick)
    grid_section(n)
    locus_section(1 if args.quick else 3)
    scaling_section(MODES[:3] if args.quick else MODES, 2000, 30 if args.quick else 50)


if __name__ == "__main__":
    main()
