"""Speed of the resolvent's two methods (reactionboom.frequency.Resolvent) in the tuner's use.

The tuner measures the attitude bandwidth of each candidate closed loop
(:func:`reactionboom.tuning.attitude_bandwidth`): one reference frequency, a grid of about 45 and a
dozen single frequencies for Brent's method, each candidate a new ``A``.  Timed here for the default
loops closed on the nominal plant with 4 and 8 modes: the ``"dense"`` method (a batched LU per call,
no set-up) against the ``"schur"`` method set up once per candidate (balancing and Schur form) and
reused for every call; and, for one frequency and for 100, a single call of each, set-up included.
Best of five repeats of ten.  Measured (2 cores, OPENBLAS_NUM_THREADS=1): the bandwidth takes 1.0 ms
dense against 5.6 ms Schur at 21 states, 2.0 against 7.7 ms at 29, so the tuner keeps "dense".

Run: ``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_resolvent.py``
"""

from __future__ import annotations

import math
import timeit
from unittest import mock

import numpy as np

import reactionboom as rb
from reactionboom.frequency import Resolvent
from reactionboom.loops import DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP, closed_loop
from reactionboom.tuning import family


class _SchurOnce(Resolvent):
    """The Schur method wherever the tuner asks for the dense one (set up once per candidate loop)."""

    @classmethod
    def from_matrices(cls, A, B, C, D, *, method="schur"):
        return Resolvent.from_matrices(A, B, C, D)


def best(fun, number=10, repeat=5) -> float:
    return min(timeit.repeat(fun, number=number, repeat=repeat)) / number


def measure(n_modes: int) -> None:
    model = rb.BoomModel(rb.nominal(), n_modes=n_modes)
    sys = closed_loop(model, DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP, inputs=("theta_c",), outputs=("theta",))
    A, B, C, D = sys.A, sys.B, sys.C, sys.D
    w_hint = 2 * math.pi * 2e-4
    kw = dict(w_ref=min(w_hint, model.config.orbit.rate) / 100, w_hint=w_hint,
              w_max=max(10 * w_hint, float(abs(model.poles()[-1].value))))
    w = np.geomspace(1e-5, 1.0, 100)
    for points in (1, 100):
        t_d = best(lambda p=points: Resolvent.from_matrices(A, B, C, D, method="dense")(w[:p]))
        t_s = best(lambda p=points: Resolvent.from_matrices(A, B, C, D)(w[:p]))
        print(f"{A.shape[0]} states, {points} frequencies, one call: dense {t_d * 1e3:.3f} ms, "
              f"schur {t_s * 1e3:.3f} ms")
    t_d = best(lambda: family.attitude_bandwidth(A, B[:, 0], C[0], D[0, 0], **kw))
    with mock.patch.object(family, "Resolvent", _SchurOnce):
        t_s = best(lambda: family.attitude_bandwidth(A, B[:, 0], C[0], D[0, 0], **kw))
    print(f"{A.shape[0]} states, the tuner's bandwidth: dense {t_d * 1e3:.2f} ms, schur {t_s * 1e3:.2f} ms")


if __name__ == "__main__":
    for n in (4, 8):
        measure(n)
