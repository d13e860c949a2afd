"""A pytest plugin that makes this machine round like another one: the suite run with it checks that no
test depends on the last bits of a closed-loop matrix (a tolerance taken from one machine's rounding, a
tie decided by rounding, an iterative search sent another way).

Every system :func:`reactionboom.loops.connect` joins (every closed loop and loop transfer, continuous
or sampled) has each entry of its state matrix multiplied by ``1 + u eps``, ``u`` in [-2, 2] a hash of
the entry's bits and of ``REACTIONBOOM_PERTURB_SEED`` (default 1): deterministic (the same value is
always perturbed the same way, so a study is reproducible and an affine family stays affine where
its entries do not move) and structural (zeros stay zero).  Another BLAS or compiler changes a matrix
assembled from products and sums by about this much.

Run (the CI's third step)::

    PYTHONPATH=tests python -m pytest -p perturbed_rounding tests/ \\
        --deselect tests/test_robust.py::test_dask_local_cluster_gives_identical_results

(the Dask workers are fresh processes that do not load the plugin, so their results differ from the
perturbed ones by design).  A 1-ulp change of the closed-loop matrices (``connect`` replacing
:func:`control.interconnect`) and then this plugin found eight places that depended on rounding: a Brent
fit of the tuners that jumped to its bracket's end, ties of root loci at break points, the secular
equation's trace test, and five test tolerances set from one machine's rounding (docs/verification.md,
'Another machine's rounding').
"""

from __future__ import annotations

import os

import numpy as np

_MIX = (0x9E3779B97F4A7C15, 0xBF58476D1CE4E5B9)


def perturbed(A: np.ndarray, seed: int) -> np.ndarray:
    """``A`` with each entry times ``1 + u eps``, ``u`` in [-2, 2] a hash of the entry and ``seed``."""
    bits = np.ascontiguousarray(A, dtype=np.float64).view(np.uint64)
    with np.errstate(over="ignore"):
        h = (bits ^ np.uint64(seed * _MIX[0] % 2**64)) * np.uint64(_MIX[1])
    h ^= h >> np.uint64(31)
    u = (h >> np.uint64(11)).astype(np.float64) / 2.0**53 * 4.0 - 2.0
    return A * (1.0 + u * np.finfo(float).eps)


def pytest_configure(config):
    import control

    from reactionboom import loops, sampled

    seed = int(os.environ.get("REACTIONBOOM_PERTURB_SEED", "1"))
    joined = loops.connect

    def connect(blocks, inputs, outputs, name):
        out = joined(blocks, inputs, outputs, name)
        return control.ss(perturbed(out.A, seed), out.B, out.C, out.D, out.dt, inputs=out.input_labels,
                          outputs=out.output_labels, states=out.state_labels, name=name)

    loops.connect = sampled.connect = connect  # sampled imports the name: patched there too


def pytest_report_header(config):
    seed = os.environ.get("REACTIONBOOM_PERTURB_SEED", "1")
    return f"perturbed_rounding: every closed-loop state matrix perturbed by up to 2 eps per entry (seed {seed})"
