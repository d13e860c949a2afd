"""Robust design under uncertainty: uncertain satellites, sampling, and studies over many of them.

* :mod:`~reactionboom.robust.uncertainty` -- :class:`UncertaintySet` (uncertain parameters by config path,
  each with a range and a distribution; the ``[uncertainty]`` table of :mod:`reactionboom.config.uncertainty`),
  :func:`load_uncertainty`;
* :mod:`~reactionboom.robust.evaluate` -- one satellite measured, :func:`evaluate_sample` ->
  :class:`SampleResult` (poles, every tuner requirement, margins, stability);
* :mod:`~reactionboom.robust.sampling` -- Monte Carlo, Latin hypercube, Sobol, corners, a user's list;
* :mod:`~reactionboom.robust.executors` -- serial, local processes, Dask;
* :mod:`~reactionboom.robust.results_file` -- the CSV a study writes and resumes from;
* :mod:`~reactionboom.robust.study` -- :func:`run_study` -> :class:`RobustStudy` (pass fractions with
  Clopper-Pearson intervals, worst samples, rank-correlation sensitivities);
* :mod:`~reactionboom.robust.worst` -- the worst satellite of the box: :func:`worst_case` -> :class:`WorstCase`
  (a bounded local search, checked on the satellite rebuilt from scratch), :func:`worst_of_study` (started
  from a study's worst samples), :func:`worst_objective`, the named :data:`OBJECTIVES`.

See docs/robust.md.  Analysis layer (python-control; no matplotlib).

Examples
--------
>>> import reactionboom as rb
>>> from reactionboom.config import load_design
>>> from reactionboom.robust import load_uncertainty, run_study
>>> design = load_design()
>>> u = load_uncertainty({"tip.mass": "+-5 %"}, design=design)
>>> study = run_study(design, u, samples=2, seed=1, n_modes=2, margins=False)
>>> study.summary("stability").total
2
"""

from .evaluate import BANDWIDTH_FRACTION, DESIGN_ONLY, SampleResult, evaluate_sample, robust_requirements
from .executors import CONNECT_TIMEOUT, connect
from .sampling import METHODS, sample_values, unit_points
from .study import DEFAULT_MIN_PASS, RequirementSummary, RobustStudy, clopper_pearson, run_study
from .uncertainty import (
    UncertainParameter,
    UncertaintySet,
    apply_values,
    design_value,
    load_uncertainty,
    uncertainty_set,
)
from .worst import OBJECTIVES, WorstCase, worst_case, worst_objective, worst_of_study

__all__ = [
    "BANDWIDTH_FRACTION", "CONNECT_TIMEOUT", "DEFAULT_MIN_PASS", "DESIGN_ONLY", "METHODS", "OBJECTIVES",
    "RequirementSummary", "RobustStudy", "SampleResult", "UncertainParameter", "UncertaintySet", "WorstCase",
    "apply_values", "clopper_pearson", "connect", "design_value", "evaluate_sample", "load_uncertainty",
    "robust_requirements", "run_study", "sample_values", "uncertainty_set", "unit_points", "worst_case",
    "worst_objective", "worst_of_study",
]
