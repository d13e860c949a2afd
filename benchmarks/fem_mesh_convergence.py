"""Mesh convergence of the finite-element referee (reactionboom.fem) on the nominal satellite.

Prints, for each mesh, the first four flexible frequencies (Hz) with the gimbal free (resonances)
and locked (antiresonances), their relative change against the finest mesh, the worst relative
change over the first eight of both, the observed convergence order and the solve time.  The
meshes asked for (10 ... 320 elements) are followed by 640 and 1280 so that the finest mesh is
well converged itself: Hermite cubic elements converge as h^4, so the 1280-element values differ
from the limit by about 1/16 of the 640-element change.  ``DEFAULT_ELEMENTS`` in
``reactionboom.fem`` is chosen from this table.

Run: ``python benchmarks/fem_mesh_convergence.py``
"""

from __future__ import annotations

import math
import time

import numpy as np

import reactionboom
from reactionboom import fem

MESHES = (10, 20, 40, 80, 160, 320, 640, 1280)
N_SHOWN = 4
N_CHECKED = 8


def solve(config, n: int) -> tuple[np.ndarray, float]:
    """First ``N_CHECKED`` free then locked frequencies (rad/s) and the solve time (s)."""
    start = time.perf_counter()
    result = fem.system_frequencies(config, n_elements=n, n_modes=N_CHECKED)
    elapsed = time.perf_counter() - start
    return np.concatenate([result.free, result.locked]), elapsed


def main() -> None:
    config = reactionboom.nominal()
    runs = {n: solve(config, n) for n in MESHES}
    reference = runs[MESHES[-1]][0]
    print(f"Nominal satellite, first {N_SHOWN} flexible frequencies (Hz); relative change against "
          f"{MESHES[-1]} elements below each row")
    header = [f"free {i + 1}" for i in range(N_SHOWN)] + [f"locked {i + 1}" for i in range(N_SHOWN)]
    print(f"{'n':>5}  " + "  ".join(f"{h:>12}" for h in header) + f"  {'max8 change':>11}  {'time s':>7}")
    shown = np.r_[0:N_SHOWN, N_CHECKED : N_CHECKED + N_SHOWN]
    for n, (omega, elapsed) in runs.items():
        change = omega / reference - 1.0
        hz = omega[shown] / (2 * math.pi)
        print(f"{n:>5}  " + "  ".join(f"{f:12.9f}" for f in hz)
              + f"  {np.abs(change).max():11.2e}  {elapsed:7.3f}")
        if n != MESHES[-1]:
            print(f"{'':>5}  " + "  ".join(f"{c:12.2e}" for c in change[shown]))

    print("\nObserved order log2(|f_n - f_2n| / |f_2n - f_4n|), first 4 free | first 4 locked:")
    for n0, n1, n2 in zip(MESHES, MESHES[1:], MESHES[2:], strict=False):
        d01 = np.abs(runs[n0][0] - runs[n1][0])
        d12 = np.abs(runs[n1][0] - runs[n2][0])
        with np.errstate(divide="ignore", invalid="ignore"):
            order = np.log2(d01 / d12)[shown]
        print(f"{n0:>5}-{n2:<5} " + " ".join(f"{p:5.2f}" for p in order))

    # Error of each mesh against the h^4 (Richardson) extrapolation of the two finest meshes.
    fine, finer = runs[MESHES[-2]][0], runs[MESHES[-1]][0]
    limit = finer + (finer - fine) / 15.0
    print(f"\nWorst error over the first {N_CHECKED} free and locked frequencies against the "
          "h^4 extrapolation of the two finest meshes:")
    for n, (omega, _) in runs.items():
        error = np.abs(omega / limit - 1.0)
        print(f"{n:>5}  free {error[:N_CHECKED].max():9.2e}  locked {error[N_CHECKED:].max():9.2e}  "
              f"first 4 of both {max(error[:4].max(), error[8:12].max()):9.2e}")
    print(f"\nDEFAULT_ELEMENTS = {fem.DEFAULT_ELEMENTS}")


if __name__ == "__main__":
    main()
