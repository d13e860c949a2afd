"""Speed of closed-loop poles against gains: the 100 x 100 (K_B, D_B) grid (reactionboom.locus.pole_grid)
and the root locus in one gain (reactionboom.locus.root_locus), both by the secular equation
(reactionboom.secular), against control.feedback + control.poles at the same gains.

The plant is ``BoomModel(nominal())`` (16 modes, cantilever-with-tip basis, 37 states) with the gimbal
loop ``T_B = K_B theta - D_B eps_dot`` (no delay, no filter) and the wheel free, so both sides solve
the same eigenvalue problems: python-control closes ``[theta, eps_dot] / T_B`` with the static gain
``[[-K_B, D_B]]``.  Both results are compared (poles matched one to one, at a sample of grid points or
at every value of the locus; difference relative to each pole's size, floored at 1e-3 1/s).

The root locus: ``root_locus(model, "D_B")`` and ``"K_B"`` with the default span and points (the loops
open: the other gain zero), timed end to end (the labels' continuation, the refinement, the crossings
and the loop's zeros included) against python-control at the values the refinement produced; also the
same call with the secular equation switched off (the dense eigenvalues per value, as before issue 12),
and how many values the refinement inserted.  Each timing is the median of :data:`REPEATS` runs,
interleaved (the machine is shared: see its load average, printed).

Run: ``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_locus.py [--quick]``
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import control
import numpy as np
from scipy.optimize import linear_sum_assignment

import reactionboom as rb
from reactionboom import locus
from reactionboom.locus import pole_grid, root_locus
from reactionboom.loops import GimbalLoop, rigid_body_gimbal_gains

N = 100
REPEATS = 3


def baseline(plant, kb, db) -> np.ndarray:
    """Closed-loop poles by python-control, one feedback per pair ``(kb[i], db[i])``."""
    sub = plant[["theta", "eps_dot"], ["T_B"]]
    return np.array([control.poles(control.feedback(sub, np.array([[-k, d]]))) for k, d in zip(kb, db, strict=True)])


def difference(ours, theirs) -> float:
    """Largest difference of matched poles, relative to each pole's size floored at 1e-3 1/s."""
    cost = np.abs(ours[:, None] - theirs[None, :])
    rows, cols = linear_sum_assignment(cost)
    return float(np.max(cost[rows, cols] / np.maximum(np.abs(theirs[cols]), 1e-3)))


def grid(model, label: str, n: int = N) -> None:
    K_B, D_B = rigid_body_gimbal_gains(model)
    kb, db = np.linspace(0.0, 10.0 * K_B, n), np.linspace(0.0, 10.0 * D_B, n)
    plant = model.linearize()
    gimbal = GimbalLoop(K_B=0.0, D_B=0.0)
    pole_grid(model, "K_B", kb[:2], "D_B", db[:2], gimbal=gimbal)  # warm up
    start = time.perf_counter()
    ours = pole_grid(model, "K_B", kb, "D_B", db, gimbal=gimbal)
    t_ours = time.perf_counter() - start
    K, D = np.meshgrid(kb, db, indexing="ij")
    start = time.perf_counter()
    theirs = baseline(plant, K.ravel(), D.ravel()).reshape(n, n, -1)
    t_theirs = time.perf_counter() - start
    diff = max(difference(ours[i, j], theirs[i, j]) for i, j in zip(range(0, n, 9), range(0, n, 11), strict=False))
    print(f"{label:<34} {plant.nstates:>6} {t_ours:>10.3f} {t_theirs:>12.3f} {t_theirs / t_ours:>7.1f} {diff:>10.1e}")


class _Dense:
    """``root_locus`` with the secular equation switched off (dense eigenvalues per value)."""

    def __enter__(self):
        self.saved = locus._Family.secular
        locus._Family.secular = lambda self: None

    def __exit__(self, *exc):
        locus._Family.secular = self.saved


def locus_run(model, parameter: str, repeats: int = REPEATS) -> dict:
    """Seconds of ``root_locus`` (secular, dense) and of python-control at its values, medians of ``repeats``
    interleaved runs; the values, how many the refinement inserted, the fallbacks, the largest difference."""
    plant = model.linearize()
    rl = root_locus(model, parameter)  # warm up
    with _Dense():
        dense = root_locus(model, parameter)
    other = np.zeros(len(rl.values))
    kb, db = (rl.values, other) if parameter == "K_B" else (other, rl.values)
    ours, slow, base = [], [], []
    for _ in range(repeats):
        start = time.perf_counter()
        root_locus(model, parameter)
        ours.append(time.perf_counter() - start)
        with _Dense():
            start = time.perf_counter()
            root_locus(model, parameter)
            slow.append(time.perf_counter() - start)
        start = time.perf_counter()
        theirs = baseline(plant, kb, db)
        base.append(time.perf_counter() - start)
    diff = max(difference(rl.loci[k], theirs[k]) for k in range(len(rl.values)))
    return {"ours": statistics.median(ours), "dense": statistics.median(slow), "control": statistics.median(base),
            "values": len(rl.values), "dense_values": len(dense.values), "inserted": len(rl.values) - 101,
            "fallbacks": rl.fallbacks, "diff": diff, "secular": locus._Family(model, parameter, *_open()).secular()
            is not None}


def _open():
    from reactionboom.loops import check_loops

    return check_loops(None, None)


def locus_section(model, label: str, repeats: int = REPEATS) -> None:
    print(f"   {'locus':<10}{'values':>7}{'inserted':>9}{'ours (s)':>10}{'dense (s)':>10}{'control (s)':>12}"
          f"{'ratio':>7}{'dense ratio':>12}{'fallbacks':>10}{'max diff':>10}")
    for parameter in ("D_B", "K_B"):
        r = locus_run(model, parameter, repeats)
        print(f"   {parameter:<10}{r['values']:>7}{r['inserted']:>9}{r['ours']:>10.3f}{r['dense']:>10.3f}"
              f"{r['control']:>12.3f}{r['control'] / r['ours']:>7.2f}{r['control'] / r['dense']:>12.2f}"
              f"{r['fallbacks']:>10}{r['diff']:>10.1e}" + ("" if r["secular"] else "  (dense path)"))
    print(f"   ({label})")


def construction(model, repeats: int = 20) -> None:
    """The default closed loop joined by ``loops.connect`` (closed form) and by ``control.interconnect`` (the
    joined system linearised numerically), same blocks, medians of ``repeats`` interleaved runs."""
    import warnings

    from reactionboom.loops import (
        CLOSED_LOOP_INPUTS,
        CLOSED_LOOP_OUTPUTS,
        DEFAULT_GIMBAL_LOOP,
        DEFAULT_WHEEL_LOOP,
        _blocks,
        connect,
    )

    blocks = _blocks(model, DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP)
    inputs, outputs = list(CLOSED_LOOP_INPUTS), list(CLOSED_LOOP_OUTPUTS)
    ours, theirs = [], []
    for _ in range(repeats):
        start = time.perf_counter()
        connect(blocks, inputs, outputs, "closed_loop")
        ours.append(time.perf_counter() - start)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            start = time.perf_counter()
            control.interconnect(blocks, inplist=inputs, outlist=outputs, inputs=inputs, outputs=outputs,
                                 check_unused=False)
            theirs.append(time.perf_counter() - start)
    a, b = statistics.median(ours), statistics.median(theirs)
    print(f"closed loop of the default model (default loops, {sum(bl.nstates for bl in blocks)} states): "
          f"loops.connect {a * 1e3:.2f} ms, control.interconnect {b * 1e3:.2f} ms, ratio {b / a:.1f}")

    def interconnected(blocks, inputs, outputs, name):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return control.interconnect(blocks, inplist=list(inputs), outlist=list(outputs), inputs=list(inputs),
                                        outputs=list(outputs), check_unused=False, name=name)

    from reactionboom import loops
    from reactionboom.tuning import tune_loops

    four = rb.BoomModel(rb.nominal(), n_modes=4)
    jobs = {"root_locus(default model, 'D_B')": lambda: root_locus(model, "D_B"),
            "tune_loops(4 modes)": lambda: tune_loops(four)}
    for what, job in jobs.items():
        times = {"connect": [], "interconnect": []}
        for _ in range(3):
            for joiner in times:
                saved = loops.connect
                loops.connect = connect if joiner == "connect" else interconnected
                try:
                    start = time.perf_counter()
                    job()
                    times[joiner].append(time.perf_counter() - start)
                finally:
                    loops.connect = saved
        a, b = statistics.median(times["connect"]), statistics.median(times["interconnect"])
        print(f"   {what}: {a:.3f} s, with control.interconnect {b:.3f} s, ratio {b / a:.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a 30 x 30 grid and one repeat")
    args = parser.parse_args()
    n, repeats = (30, 1) if args.quick else (N, REPEATS)
    print(f"load average {os.getloadavg()[0]:.2f} (a shared machine)")
    construction(rb.BoomModel(rb.nominal()))
    print(f"{n} x {n} grid of (K_B, D_B), 0 to 10x the rigid-body design")
    print(f"{'model':<34} {'states':>6} {'ours (s)':>10} {'control (s)':>12} {'ratio':>7} {'max diff':>10}")
    grid(rb.BoomModel(rb.nominal()), "default (16 modes, cantilever-tip)", n)
    grid(rb.BoomModel(rb.nominal(), n_modes=4, basis="pin-free"), "paper's (4 modes, pin-free)", n)
    print("root locus in one gain, default span and points (loops open), end to end")
    locus_section(rb.BoomModel(rb.nominal()), "default model, 16 modes", repeats)


if __name__ == "__main__":
    main()
