"""The worst satellite of an uncertainty box: a start design, then a bounded local search, then a check.

:func:`worst_case` looks for the satellite of an uncertainty set (the box of its parameters) on which one
measured quantity of the closed loop is worst -- the least flexible gain margin, the least damping of a
pole group, the largest real part -- for given loops:

1. *Start*: the worst of the given start points (e.g. a study's worst samples), or of a small Latin
   hypercube of the box (seeded, :class:`scipy.stats.qmc.LatinHypercube`), every point measured.
2. *Local search*: bounded Nelder-Mead (:func:`scipy.optimize.minimize`, ``method="Nelder-Mead"`` with
   bounds) on the unit cube of the set's parameters, from the best start point, its first simplex a
   fifth of the box along each axis (turned towards the inside at a bound).  Derivative-free on purpose:
   the quantities are minima over modes and groups (kinks where the limiting mode changes), and the
   worst point often sits on a face or a corner of the box, which the bounded simplex reaches by
   clipping.  It finds a local worst: a better start (more start points) is the remedy for a box with
   several.
3. *Check*: the worst satellite is rebuilt from scratch -- written as a design file
   (:func:`reactionboom.config.design.design_toml`), read back (:func:`design_from_file`), a fresh
   :class:`~reactionboom.statespace.BoomModel` -- and measured again by
   :func:`reactionboom.tuning.evaluate_loops`; both values are reported.

From a study (``reactionboom robust --worst-case``): :func:`worst_of_study` starts the search from a
:class:`~reactionboom.robust.study.RobustStudy`'s worst samples of the objective's requirement, with the
study's requirements and model; :func:`worst_objective` picks the objective when none is given (the
requirement of least pass fraction).

The measurement is :func:`reactionboom.tuning.evaluate_loops` (every requirement of the tuners); the
objective is one of :data:`OBJECTIVES` or any requirement's name, its sense ("worst") the direction that
breaks the requirement (least for ``>=``, largest for ``<=`` and ``<``).  A measurement that gives NaN
counts as the least bad value (the search moves away from it).

The uncertainty set is any object with ``names`` (config paths), ``values(unit)`` (points of the unit
cube, shape ``(n, p)``, to SI values), ``bounds()``, ``nominal(design)`` and ``apply(design, values)``
(a new :class:`~reactionboom.config.Design`).
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import scipy.optimize
from scipy.stats import qmc

from ..config.design import Design, design_from_file, design_toml
from ..config.document import design_file_from_dict
from ..errors import ParameterError
from ..model import DEFAULT_BASIS, DEFAULT_N_MODES
from ..tuning import evaluate_loops
from ..tuning.result import TuningResult, format_number, json_float
from .evaluate import loop_responses  # re-exported: its documented home
from .study import slack

__all__ = ["AUTO", "OBJECTIVES", "WORST_STARTS", "WorstCase", "box_points", "check_objective", "evaluator",
           "loop_responses", "objective_value", "rebuild", "unit_box", "worst_case", "worst_objective",
           "worst_of_study"]

#: Named objectives: ``name: (requirement name or prefix, what it is, sense)``; ``sense`` is ``"min"``
#: (the worst is the least value) or ``"max"``.  ``real_part`` is read from the closed-loop poles.
OBJECTIVES = {
    "gain_margin": ("min_gain_margin", "least flexible gain margin of either loop", "min"),
    "flexible_damping": ("min_flexible_damping", "least damping ratio of the flexible modes", "min"),
    "rigid_damping": ("rigid_damping", "least damping ratio of the attitude poles", "min"),
    "libration_damping": ("libration_damping", "least damping ratio of the wheel-loop poles", "min"),
    "stability": ("stability", "largest Re(s)/|s| of the poles the loops govern", "max"),
    "real_part": (None, "largest real part of the closed-loop poles (1/s)", "max"),
    "wheel_speed": ("wheel_speed_limit", "peak wheel speed after the disturbance (rad/s)", "max"),
}

#: An unbounded distribution's side of the box: this quantile (and one minus it) of the unit cube.
UNBOUNDED_QUANTILE = 1e-3
#: Fraction of the box along each axis of the local search's first simplex.
SIMPLEX_STEP = 0.2
#: ``objective`` of :func:`worst_of_study`: the requirement of least pass fraction (:func:`worst_objective`).
AUTO = "auto"
#: Start points of :func:`worst_of_study`: the study's worst samples of the objective's requirement.
WORST_STARTS = 5


def objective_value(result: TuningResult, objective: str) -> tuple[float, str, str]:
    """``(value, description, sense)`` of ``objective`` in a measured result (:data:`OBJECTIVES` or a
    requirement's name; ``sense`` ``"min"`` or ``"max"``, the direction that is worse)."""
    if objective == "real_part":
        value = max((p.value.real for p in result.closed_loop_poles), default=math.nan)
        return float(value), OBJECTIVES[objective][1], "max"
    if objective in OBJECTIVES:
        prefix, description, sense = OBJECTIVES[objective]
        values = [r.achieved for r in result.requirements if r.name == prefix or r.name.startswith(prefix + "_")]
        if not values:
            raise ParameterError(f"objective {objective!r}: the measurement has no requirement {prefix!r}")
        return float(min(values) if sense == "min" else max(values)), description, sense
    for r in result.requirements:
        if r.name == objective:
            if r.relation == ">=":
                return float(r.achieved), r.description, "min"
            if r.relation in ("<=", "<"):
                return float(r.achieved), r.description, "max"
            raise ParameterError(f"objective {objective!r} is an equality requirement ({r.relation}); it has no "
                                 "worst direction")
    raise ParameterError(f"unknown objective {objective!r}; objectives: {', '.join(OBJECTIVES)}, or a requirement: "
                         f"{', '.join(r.name for r in result.requirements)}")


def evaluator(*, n_modes: int | None = None, basis: str | None = None, requirements: dict | None = None
              ) -> Callable[[Design], TuningResult]:
    """The measurement of one design: ``evaluate_loops`` of its model (``n_modes``, ``basis``: as
    :meth:`Design.boom_model`) with its own loops, against ``requirements`` (the tuners' keywords)."""
    requirements = dict(requirements or {})

    def evaluate(design: Design) -> TuningResult:
        return evaluate_loops(design.boom_model(n_modes=n_modes, basis=basis), design.gimbal, design.wheel,
                              **requirements)

    return evaluate


def rebuild(design: Design, *, n_modes: int | None = None, basis: str | None = None) -> Design:
    """``design`` rebuilt from scratch: written as a design file (its satellite, loops and model options)
    and read back, nothing shared with the original but the numbers."""
    n_modes = n_modes if n_modes is not None else design.model.n_modes or DEFAULT_N_MODES
    basis = basis if basis is not None else design.model.basis or DEFAULT_BASIS
    text = design_toml(design.config, design.gimbal, design.wheel, n_modes=n_modes, basis=basis)
    return design_from_file(design_file_from_dict(tomllib.loads(text), source="<rebuilt worst case>"))


def unit_box(uncertainty) -> tuple[np.ndarray, np.ndarray]:
    """``(lo, hi)`` of the search in the unit cube: 0 and 1, or :data:`UNBOUNDED_QUANTILE` from them on a
    side where the set's value is not finite (an untruncated normal)."""
    p = len(uncertainty.names)
    lo, hi = np.zeros(p), np.ones(p)
    for side, q in ((lo, UNBOUNDED_QUANTILE), (hi, 1.0 - UNBOUNDED_QUANTILE)):
        probe = np.full((p, p), 0.5)
        np.fill_diagonal(probe, side)
        values = np.asarray(uncertainty.values(probe), dtype=float)
        side[~np.isfinite(np.diag(values))] = q
    return lo, hi


def box_points(lo, hi, n: int, *, seed: int = 0, corners: bool = True) -> np.ndarray:
    """``n`` points of the box ``[lo, hi]`` (unit cube coordinates): its corners first (all of them when
    ``2^p <= n``, else a seeded choice of ``n // 2``) when ``corners``, then a seeded Latin hypercube."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    p = lo.size
    if isinstance(n, bool) or int(n) != n or n < 1:
        raise ParameterError(f"the number of points must be a positive integer, got {n!r}")
    n = int(n)
    rng = np.random.default_rng(seed)
    pts = np.zeros((0, p))
    if corners:
        if p < 31 and 2 ** p <= n:
            bits = (np.arange(2 ** p)[:, None] >> np.arange(p)[None, :]) & 1
        else:
            chosen: set = set()
            while len(chosen) < n // 2:  # distinct corners (2^p > n of them: a few redraws at most)
                chosen.add(tuple(rng.integers(0, 2, size=p).tolist()))
            bits = np.array(sorted(chosen), dtype=int).reshape(-1, p)
        pts = np.where(bits == 1, hi, lo)
    rest = n - len(pts)
    if rest > 0:
        lhs = qmc.LatinHypercube(d=p, seed=rng).random(rest)
        pts = np.vstack([pts, lo + lhs * (hi - lo)])
    return pts


@dataclass(frozen=True, eq=False)
class WorstCase:
    """The worst satellite found by :func:`worst_case` (frozen).

    Attributes
    ----------
    objective, description : str
        What was searched (:data:`OBJECTIVES` or a requirement's name) and what it is.
    sense : str
        ``"min"`` (the worst is the least value) or ``"max"``.
    names : tuple of str
        The uncertain parameters (config paths).
    unit, values : ndarray
        The worst satellite: its point of the unit cube and its parameter values (SI).
    nominal_values : ndarray
        The design's own values of the parameters (SI).
    value : float
        The objective at the worst satellite, as the search measured it.
    checked : float
        The same, measured again on the satellite rebuilt from scratch (:func:`rebuild`).
    nominal_value : float
        The objective on the design's own satellite.
    start_value : float
        The worst objective among the start points.
    start_points, evaluations : int
        The start points, and the distinct satellites measured (start points unless their values were
        given, and the search; not the nominal satellite nor the check).
    method : str
    design : Design
        The rebuilt worst satellite with its loops.
    result : TuningResult
        Its measurement (every requirement).
    """

    objective: str
    description: str
    sense: str
    names: tuple
    unit: np.ndarray = field(repr=False)
    values: np.ndarray = field(repr=False)
    nominal_values: np.ndarray = field(repr=False)
    value: float
    checked: float
    nominal_value: float
    start_value: float
    start_points: int
    evaluations: int
    method: str = field(repr=False)
    design: Design = field(repr=False)
    result: TuningResult = field(repr=False)

    @property
    def discrepancy(self) -> float:
        """``|checked - value|`` relative to ``|value|`` (0 when both are equal, also infinite)."""
        if self.checked == self.value:
            return 0.0
        return abs(self.checked - self.value) / max(abs(self.value), 1e-300)

    def __repr__(self) -> str:
        return (f"<WorstCase {self.objective} = {format_number(self.value)} (checked {format_number(self.checked)}; "
                f"nominal {format_number(self.nominal_value)}), {self.evaluations} evaluations>")

    def _rows(self):
        return [(n, float(v0), float(v), float(v / v0 - 1.0) if v0 != 0 else math.nan, float(u))
                for n, v0, v, u in zip(self.names, self.nominal_values, self.values, self.unit, strict=True)]

    def report(self) -> str:
        """The worst satellite, the objective found and checked, and every requirement on it."""
        word = "least" if self.sense == "min" else "largest"
        lines = [f"worst case of {self.description} ({word} value): {format_number(self.value)} "
                 f"(nominal satellite {format_number(self.nominal_value)}; worst start point "
                 f"{format_number(self.start_value)})",
                 f"checked on the satellite rebuilt from scratch: {format_number(self.checked)} "
                 f"(relative difference {self.discrepancy:.2g})",
                 f"{self.evaluations} evaluations ({self.start_points} start points); {self.method}",
                 "worst satellite:"]
        lines += [f"  {n}: {v:.6g} (nominal {v0:.6g}, {100 * d:+.3g} %; unit-cube {u:.3f})"
                  for n, v0, v, d, u in self._rows()]
        lines.append("requirements on it:")
        lines += ["  " + r.line() for r in self.result.requirements]
        return "\n".join(lines)

    def _repr_html_(self) -> str:
        from ..display import html_table

        caption = (f"worst case of {self.description}: {format_number(self.value)} (checked "
                   f"{format_number(self.checked)}; nominal {format_number(self.nominal_value)}), "
                   f"{self.evaluations} evaluations")
        return (html_table(["parameter", "nominal", "worst", "change", "unit cube"], self._rows(), caption=caption)
                + html_table(["", "requirement", "achieved", "", "required"],
                             [("OK" if r.met else "FAIL", r.description, r.achieved, r.relation, r.required)
                              for r in self.result.requirements], caption="requirements on the worst satellite"))

    def as_dict(self) -> dict:
        """JSON-ready."""
        return {"objective": self.objective, "description": self.description, "sense": self.sense,
                "value": json_float(self.value), "checked": json_float(self.checked),
                "nominal_value": json_float(self.nominal_value), "start_value": json_float(self.start_value),
                "start_points": self.start_points, "evaluations": self.evaluations, "method": self.method,
                "parameters": [{"name": n, "nominal": v0, "value": v, "unit_cube": u}
                               for n, v0, v, _, u in self._rows()],
                "requirements": [r.as_dict() for r in self.result.requirements]}


def worst_case(design: Design, uncertainty, objective: str = "gain_margin", *, requirements: dict | None = None,
               start=None, start_values=None, n_start: int | None = None, seed: int = 0,
               max_evaluations: int | None = None, n_modes: int | None = None, basis: str | None = None,
               evaluate: Callable[[Design], TuningResult] | None = None) -> WorstCase:
    """Search the uncertainty box for the satellite on which ``objective`` is worst (module docstring).

    Parameters
    ----------
    design : Design
        The satellite and loops (the loops are kept; the uncertain parameters are searched).
    uncertainty : UncertaintySet
        The box (``names``, ``values(unit)``, ``nominal(design)``, ``apply(design, values)``).
    objective : str
        ``"gain_margin"``, ``"flexible_damping"``, ``"rigid_damping"``, ``"libration_damping"``,
        ``"stability"``, ``"real_part"``, ``"wheel_speed"`` (:data:`OBJECTIVES`), or a requirement's name.
    requirements : dict, optional
        The tuners' requirement keywords the measurement uses (``min_gain_margin``, ...).
    start : array_like, optional
        Start points in the unit cube, shape ``(m, p)`` (e.g. a study's worst samples); default
        ``n_start`` points of a seeded Latin hypercube of the box.
    start_values : array_like, optional
        The objective already measured at ``start`` (skips measuring them again).
    n_start : int, optional
        Latin-hypercube start points when ``start`` is not given (default ``max(8, 2 p + 1)``).
    seed : int
        Seed of the start points.
    max_evaluations : int, optional
        Measurements of the local search (default ``40 p``; the start points are not counted).
    n_modes, basis : optional
        The models' options (as :meth:`Design.boom_model`).
    evaluate : callable, optional
        ``evaluate(design) -> TuningResult``, the measurement (default :func:`evaluator` with
        ``n_modes``, ``basis`` and ``requirements``); the check uses it too, on the rebuilt design.

    Returns
    -------
    WorstCase
    """
    names = tuple(uncertainty.names)
    p = len(names)
    if p == 0:
        raise ParameterError("the uncertainty set has no parameter")
    evaluate = evaluate or evaluator(n_modes=n_modes, basis=basis, requirements=requirements)
    lo, hi = unit_box(uncertainty)
    nominal_values = np.asarray(uncertainty.nominal(design), dtype=float)
    nominal_value, description, sense = objective_value(evaluate(design), objective)
    sign = 1.0 if sense == "min" else -1.0  # the search minimises sign * value
    seen: dict[tuple, float] = {}

    def value_at(x) -> float:
        x = np.clip(np.asarray(x, dtype=float), lo, hi)
        key = tuple(x.tolist())
        if key not in seen:
            values = np.asarray(uncertainty.values(x[None, :]), dtype=float)[0]
            seen[key] = objective_value(evaluate(uncertainty.apply(design, values)), objective)[0]
        return seen[key]

    def score(x) -> float:
        v = value_at(x)
        return math.inf if math.isnan(v) else sign * v

    if start is None:
        start = box_points(lo, hi, n_start or max(8, 2 * p + 1), seed=seed, corners=False)
    start = np.atleast_2d(np.asarray(start, dtype=float))
    if start.shape[1] != p or not np.all(np.isfinite(start)):
        raise ParameterError(f"start points must be finite, shape (m, {p}); got shape {start.shape}")
    start = np.clip(start, lo, hi)
    if start_values is not None:
        start_values = np.asarray(start_values, dtype=float).ravel()
        if start_values.size != len(start):
            raise ParameterError(f"start_values must give one value per start point ({len(start)}), got "
                                 f"{start_values.size}")
        scores = [math.inf if math.isnan(v) else sign * v for v in start_values]
    else:
        scores = [score(x) for x in start]
    first = int(np.argmin(scores))
    x0, start_score = start[first], scores[first]
    budget = max_evaluations if max_evaluations is not None else 40 * p
    simplex = [x0]
    for i in range(p):
        x = x0.copy()
        step = SIMPLEX_STEP * (hi[i] - lo[i])
        x[i] = x[i] + step if x[i] + step <= hi[i] else x[i] - step
        simplex.append(x)
    best_x, best_score = x0, start_score
    if budget > 0:
        out = scipy.optimize.minimize(score, x0, method="Nelder-Mead", bounds=list(zip(lo, hi, strict=True)),
                                      options={"initial_simplex": np.array(simplex), "maxfev": budget,
                                               "xatol": 1e-4, "fatol": 0.0})
        x_opt = np.clip(out.x, lo, hi)
        if score(x_opt) < best_score:
            best_x, best_score = x_opt, score(x_opt)
    evaluations = len(seen)
    values = np.asarray(uncertainty.values(best_x[None, :]), dtype=float)[0]
    fresh = rebuild(uncertainty.apply(design, values), n_modes=n_modes, basis=basis)
    result = evaluate(fresh)
    checked = objective_value(result, objective)[0]
    method = (f"the worst of {len(start)} start points, then bounded Nelder-Mead on the unit cube "
              f"(at most {budget} evaluations); checked on the satellite rebuilt from a design file")
    return WorstCase(objective=objective, description=description, sense=sense, names=names, unit=best_x.copy(),
                     values=values, nominal_values=nominal_values, value=sign * best_score, checked=checked,
                     nominal_value=nominal_value, start_value=sign * start_score, start_points=len(start),
                     evaluations=evaluations, method=method, design=fresh, result=result)


def worst_objective(study, *, objective: str = AUTO) -> str:
    """The objective of a study's worst-case search: ``objective`` as given, or the requirement failing most.

    Parameters
    ----------
    study : RobustStudy
        A finished study (:func:`reactionboom.robust.run_study`).
    objective : str, optional
        :data:`AUTO` (default): the requirement of least pass fraction, ties broken by the least relative
        slack of its worst sample (the slack over ``|required|``, dimensionless; over 1, in the requirement's
        own unit, when the bound is 0 or not finite).  The bandwidth (``bandwidth_hz``, an equality of the
        tuner's measurement) and requirements without a worst sample are not candidates.  Any other value is
        returned as given (:func:`worst_of_study` checks it).

    Returns
    -------
    str
        A requirement's name, or ``objective``.

    Raises
    ------
    ParameterError
        With :data:`AUTO`, when no sample of the study was evaluated.
    """
    if objective != AUTO:
        return objective
    candidates = [s for s in study.summaries if s.name != "bandwidth_hz" and s.worst_index is not None]
    if not candidates:
        raise ParameterError("no sample of the study was evaluated; nothing to start from")

    def key(s):
        scale = abs(s.required) if math.isfinite(s.required) and s.required != 0.0 else 1.0
        return s.fraction, slack(s.relation, s.worst_value, s.required) / scale

    return min(candidates, key=key).name


def check_objective(objective: str, names) -> None:
    """Refuse an objective of :func:`worst_of_study` that is neither :data:`AUTO`, nor one of :data:`OBJECTIVES`,
    nor one of the requirement ``names`` of the study (``bandwidth_hz`` excepted: an equality of the tuner).

    Raises
    ------
    ParameterError
        Naming the objective and the accepted values.
    """
    names = list(names)
    if objective == "bandwidth_hz":
        raise ParameterError("objective 'bandwidth_hz': the bandwidth is an equality of the tuner; it has no worst "
                             "direction")
    if objective != AUTO and objective not in OBJECTIVES and objective not in names:
        raise ParameterError(f"unknown objective {objective!r}; objectives: {', '.join(OBJECTIVES)}, or a "
                             f"requirement: {', '.join(n for n in names if n != 'bandwidth_hz')}")


def worst_of_study(study, design: Design, uncertainty, *, objective: str = AUTO, max_evaluations: int | None = None,
                   n_start: int = WORST_STARTS) -> WorstCase:
    """:func:`worst_case` of a study's design, started from the study's worst samples.

    The start points are the ``n_start`` worst samples (:meth:`RobustStudy.worst_samples`) of the objective's
    requirement: the objective itself when it is a requirement (their measured values are then given, not
    measured again), else the requirement a named objective reads (of those, the one of least pass
    fraction; ``real_part`` reads none: the requirement :func:`worst_objective` picks).  The measurement
    uses the study's requirements (the tuners' keywords, the bandwidth's excepted) and model options.

    Parameters
    ----------
    study : RobustStudy
        A finished study of ``design`` over ``uncertainty`` (:func:`reactionboom.robust.run_study`).
    design : Design
        The satellite and loops studied.
    uncertainty : UncertaintySet
        The box studied.
    objective : str, optional
        :data:`AUTO` (default; :func:`worst_objective`), one of :data:`OBJECTIVES`, or the name of one of the
        study's requirements other than ``bandwidth_hz``.
    max_evaluations : int, optional
        Measurements of the local search at most (default ``40 p`` for ``p`` uncertain parameters).
    n_start : int, optional
        How many of the study's worst samples start the search (default :data:`WORST_STARTS`).

    Returns
    -------
    WorstCase

    Raises
    ------
    ParameterError
        For an objective that is neither named nor a requirement of the study (the message names the
        accepted values), for ``bandwidth_hz``, for ``n_start`` not a positive integer, and when no sample of
        the study was evaluated.
    """
    if isinstance(n_start, bool) or not isinstance(n_start, int | np.integer) or n_start < 1:
        raise ParameterError(f"n_start must be a positive integer (start points), got {n_start!r}")
    objective = worst_objective(study, objective=objective)
    names = [s.name for s in study.summaries]
    check_objective(objective, names)
    # the requirement whose worst samples start the search: the objective's own, or the one it reads
    prefix = OBJECTIVES[objective][0] if objective in OBJECTIVES else objective
    ranked = [n for n in names if n == prefix or (prefix and n.startswith(prefix + "_"))]
    start_from = min(ranked, key=lambda n: study.summary(n).fraction) if ranked else worst_objective(study)
    samples = study.worst_samples(start_from, int(n_start))
    start = uncertainty.unit([s.values for s in samples])
    start_values = [s.requirements[objective][0] for s in samples] if objective in names else None
    requirements = {key: v for key, v in study.requirements.items() if key != "min_bandwidth_hz"}
    return worst_case(design, uncertainty, objective, requirements=requirements, start=start,
                      start_values=start_values, max_evaluations=max_evaluations, n_modes=study.n_modes,
                      basis=study.basis)
