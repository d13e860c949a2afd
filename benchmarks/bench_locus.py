"""Speed of closed-loop poles over a 100 x 100 grid of (K_B, D_B): reactionboom.locus.pole_grid against
a loop of control.feedback and control.poles (issue target: 20 times faster).

The plant is ``BoomModel(nominal())`` (16 modes, cantilever-with-tip basis, 37 states) with the gimbal
loop ``T_B = K_B theta - D_B eps_dot`` (no delay, no filter) and the wheel free, so both sides solve
the same eigenvalue problems: python-control closes ``[theta, eps_dot] / T_B`` with the static gain
``[[-K_B, D_B]]``; :func:`pole_grid` assembles ``A(K_B, D_B) = A_0 + K_B dA_1 + D_B dA_2`` once and
calls one batched ``numpy.linalg.eigvals``.  Also run on the paper's four-mode model (13 states),
where the fixed cost of python-control's objects dominates.  Both results are compared (sorted
poles matched one to one, at a sample of grid points;
difference relative to each pole's size, floored at 1e-3 1/s).

Why not more than a few times: at 37 states the eigenvalue problem itself (LAPACK ``dgeev``, about
0.13 ms here) is a third of python-control's 0.3-0.5 ms per point, and both sides must solve it; a
large speed-up needs an O(n^2) structured eigensolver for the rank-one family (Hessenberg form
with a varying first row), which numpy and scipy do not expose.

Run: ``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_locus.py``
"""

from __future__ import annotations

import time

import control
import numpy as np
from scipy.optimize import linear_sum_assignment

import reactionboom as rb
from reactionboom.locus import pole_grid
from reactionboom.loops import GimbalLoop, rigid_body_gimbal_gains

N = 100


def baseline(plant, kb, db) -> np.ndarray:
    """Closed-loop poles by python-control, one feedback per grid point."""
    sub = plant[["theta", "eps_dot"], ["T_B"]]
    out = np.empty((len(kb), len(db), plant.nstates), dtype=complex)
    for i, k in enumerate(kb):
        for j, d in enumerate(db):
            out[i, j] = control.poles(control.feedback(sub, np.array([[-k, d]])))
    return out


def run(model, label: str) -> None:
    K_B, D_B = rigid_body_gimbal_gains(model)
    kb, db = np.linspace(0.0, 10.0 * K_B, N), np.linspace(0.0, 10.0 * D_B, N)
    plant = model.linearize()
    gimbal = GimbalLoop(K_B=0.0, D_B=0.0)
    pole_grid(model, "K_B", kb[:2], "D_B", db[:2], gimbal=gimbal)  # warm up
    start = time.perf_counter()
    ours = pole_grid(model, "K_B", kb, "D_B", db, gimbal=gimbal)
    t_ours = time.perf_counter() - start
    start = time.perf_counter()
    theirs = baseline(plant, kb, db)
    t_theirs = time.perf_counter() - start
    diff = 0.0
    for i, j in zip(range(0, N, 9), range(0, N, 11), strict=False):  # a sample of grid points
        cost = np.abs(ours[i, j][:, None] - theirs[i, j][None, :])
        rows, cols = linear_sum_assignment(cost)
        diff = max(diff, float(np.max(cost[rows, cols] / np.maximum(np.abs(theirs[i, j][cols]), 1e-3))))
    print(f"{label:<34} {plant.nstates:>6} {t_ours:>10.3f} {t_theirs:>12.3f} {t_theirs / t_ours:>7.1f} {diff:>10.1e}")


def main() -> None:
    print(f"{N} x {N} grid of (K_B, D_B), 0 to 10x the rigid-body design")
    print(f"{'model':<34} {'states':>6} {'ours (s)':>10} {'control (s)':>12} {'ratio':>7} {'max diff':>10}")
    run(rb.BoomModel(rb.nominal()), "default (16 modes, cantilever-tip)")
    run(rb.BoomModel(rb.nominal(), n_modes=4, basis="pin-free"), "paper's (4 modes, pin-free)")


if __name__ == "__main__":
    main()
