"""Benchmark: ``BoomModel(...).linearize()`` for 10 and 100 modes (issue targets: 5 ms and 0.5 s).

Measured from a fresh ``BoomModel`` each time (operating point, damping, linearisation and the
python-control object), with the boom's mode set already built (its construction is timed by
``bench_modes.py``).  Reported with the ratio against a baseline run in the same process:
``control.linearize`` of the same model's nonlinear system (finite differences), the route a
python-control user would otherwise take.

Run: ``python benchmarks/bench_model.py``.  Single-threaded BLAS is advised on small machines
(``OPENBLAS_NUM_THREADS=1``): small dense problems run slower with threads contending.
"""

import timeit

import control

import reactionboom as rb


def best(fn, repeat=5):
    number = max(1, int(0.2 / max(timeit.timeit(fn, number=1), 1e-6)))
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def main():
    config = rb.nominal()
    print(f"{'n_modes':>8} {'linearize (ms)':>15} {'control.linearize (ms)':>23} {'ratio':>7}")
    for n in (10, 100):
        rb.BoomModel(config, n_modes=n, basis="cantilever-tip").linearize()  # warm the mode-set cache
        ours = best(lambda n=n: rb.BoomModel(config, n_modes=n, basis="cantilever-tip").linearize())
        model = rb.BoomModel(config, n_modes=n, basis="cantilever-tip")
        x0, u0 = model.equilibrium()
        nonlinear = model.nonlinear()
        theirs = best(lambda nl=nonlinear, x=x0, u=u0: control.linearize(nl, x, u), repeat=3)
        print(f"{n:>8} {ours * 1e3:>15.3f} {theirs * 1e3:>23.3f} {theirs / ours:>7.1f}")


if __name__ == "__main__":
    main()
