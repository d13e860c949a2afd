"""The secular tracker's accuracy at 64 modes against 30-digit eigenvalues (issue 12, item 4).

The check of ``tests/test_secular.py::test_grid_poles_against_30_digit_eigenvalues`` (every pole with
``|s| >= 1e-9`` within the first-order perturbation bound of the 30-digit eigenvalues of the same double
matrix, and the slow poles more accurate than dense ``eig``), run at 64 modes with the structural zeros
removed, orbit on and off.  It is the suite's test function itself, called here because mpmath takes
about 150 s a matrix at 64 modes (the suite runs it at 16 modes).  Exits non-zero if a check fails.

Run: ``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_secular_accuracy.py`` (about 5 minutes).
"""

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from test_secular import FREE_SPACE, NOMINAL, test_grid_poles_against_30_digit_eigenvalues


def main() -> None:
    for name, config in (("orbit on", NOMINAL), ("orbit off", FREE_SPACE)):
        start = time.perf_counter()
        test_grid_poles_against_30_digit_eigenvalues(config, 64, True)
        print(f"64 modes, {name}: every pole within the perturbation bound, slow poles better than eig "
              f"({time.perf_counter() - start:.0f} s)", flush=True)


if __name__ == "__main__":
    main()
