"""Where the satellites of a study are drawn: points of the unit cube, then SI values.

Methods (:data:`METHODS`):

* ``"mc"`` -- Monte Carlo.  Sample ``i`` is ``numpy.random.default_rng([seed, i]).random(p)``: a function
  of the seed and its index alone, so a study gives the same satellites on any number of workers, and the
  first ``n`` samples of a longer study are those of the shorter one (a study can be extended).
* ``"lhs"`` -- Latin hypercube (:class:`scipy.stats.qmc.LatinHypercube`, scrambled, seeded): ``n`` strata per
  parameter.  The whole design depends on ``n``.
* ``"sobol"`` -- a scrambled Sobol sequence (:class:`scipy.stats.qmc.Sobol`, seeded); its balance holds for
  ``n`` a power of two (other counts are accepted: the first ``n`` points).
* ``"corners"`` -- the ``2^p`` corners of the box, in binary order (the first parameter the slowest); a
  truncated normal's corners are the ends of its truncation.  ``n``, when given, takes the first ``n``.
* ``"list"`` -- a user's list of satellites: an ``(n, p)`` array of SI values (:func:`sample_values`
  ``points=``), used as given.

The unit points are mapped to values by :meth:`UncertaintySet.values` (inverse CDF of each parameter).
"""

from __future__ import annotations

import itertools
import warnings

import numpy as np

from ..errors import ParameterError

#: Sampling methods.
METHODS = ("mc", "lhs", "sobol", "corners", "list")
#: Most parameters whose corners are enumerated (2^16 = 65536 satellites).
MAX_CORNER_PARAMETERS = 16


def check_seed(seed) -> int:
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ParameterError(f"seed must be a non-negative integer, got {seed!r}")
    return int(seed)


def check_samples(n, *, name: str = "samples") -> int:
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise ParameterError(f"{name} must be a positive integer, got {n!r}")
    return int(n)


def mc_point(seed: int, index: int, p: int) -> np.ndarray:
    """The ``index``-th Monte Carlo point of ``seed`` (``(p,)`` in [0, 1))."""
    return np.random.default_rng([seed, index]).random(p)


def unit_points(method: str, n: int | None, p: int, *, seed: int = 0) -> np.ndarray:
    """``(n, p)`` points of the unit cube for ``method`` (module docstring); ``n`` may be ``None`` for
    ``"corners"`` (all of them)."""
    seed = check_seed(seed)
    if method not in METHODS or method == "list":
        raise ParameterError(f"unknown sampling method {method!r}; accepted: mc, lhs, sobol, corners (or list, with "
                             "points)")
    if method == "corners":
        if p > MAX_CORNER_PARAMETERS:
            raise ParameterError(f"the corners of {p} parameters are 2^{p} satellites; at most "
                                 f"{MAX_CORNER_PARAMETERS} parameters for method 'corners'")
        corners = np.array(list(itertools.product((0.0, 1.0), repeat=p)))
        return corners if n is None else corners[: check_samples(n)]
    n = check_samples(n)
    if method == "mc":
        return np.array([mc_point(seed, i, p) for i in range(n)])
    engine = _qmc_engine(method, p, seed)
    with warnings.catch_warnings():  # Sobol: a count that is not a power of two is documented and accepted
        warnings.simplefilter("ignore", UserWarning)
        return engine.random(n)


def _qmc_engine(method: str, p: int, seed: int):
    """The seeded :mod:`scipy.stats.qmc` engine (``rng=`` from scipy 1.15, ``seed=`` before it)."""
    from scipy.stats import qmc

    kind = qmc.LatinHypercube if method == "lhs" else qmc.Sobol
    try:
        return kind(d=p, scramble=True, rng=seed)
    except TypeError:  # scipy < 1.15
        return kind(d=p, scramble=True, seed=seed)


def sample_values(uncertainty, method: str = "mc", n: int | None = None, *, seed: int = 0, points=None) -> np.ndarray:
    """``(n, p)`` SI values of the study's satellites (module docstring)."""
    if method == "list" or points is not None:
        if points is None:
            raise ParameterError("method 'list' needs points: an (n, p) array of SI values")
        values = np.atleast_2d(np.asarray(points, dtype=float))
        if values.ndim != 2 or values.shape[1] != len(uncertainty.names) or values.shape[0] < 1:
            raise ParameterError(f"points must be an (n, {len(uncertainty.names)}) array of SI values "
                                 f"({', '.join(uncertainty.names)}), got shape {values.shape}")
        if not np.all(np.isfinite(values)):
            raise ParameterError("points must be finite")
        return values
    return uncertainty.values(unit_points(method, n, len(uncertainty.names), seed=seed))
