"""A robust study: many satellites of an uncertainty set, each measured, summarised per requirement.

:func:`run_study` draws the satellites (:mod:`reactionboom.robust.sampling`), measures each one
(:func:`reactionboom.robust.evaluate.evaluate_sample`) on the executor asked for
(:mod:`reactionboom.robust.executors`), optionally writing each finished batch to a results file and
resuming from it (:mod:`reactionboom.robust.results_file`), and returns a :class:`RobustStudy`.

Per requirement (:class:`RequirementSummary`):

* the **pass fraction** ``k / n`` (a sample that could not be evaluated fails every requirement) with its
  two-sided Clopper-Pearson interval at ``confidence`` (0.95): the exact binomial interval,
  ``[B(a/2; k, n-k+1), B(1-a/2; k+1, n-k)]`` with ``B`` the beta quantile and ``a = 1 - confidence``;
* **holds** when the pass fraction is at least ``min_pass`` (the interval says how sure that is: for a
  claim at the lower confidence bound, compare ``interval[0]`` instead);
* the **worst sample**: the one with the least slack (``achieved - required`` for ``>=``, ``required -
  achieved`` for ``<=`` and ``<``; a NaN value counts as the worst), its value and its parameters;
* the **sensitivities**: Spearman's rank correlation of each parameter with the requirement's achieved value
  over the evaluated samples (``+1``: the value rises with the parameter; NaN when either is constant or
  fewer than three samples).  Rank correlation, not a derivative: it needs no model of the dependence,
  sees monotonic effects of any shape, and costs nothing beyond the samples.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path

import numpy as np

from ..errors import ParameterError
from ..progress import Progress, notify
from . import results_file
from .evaluate import BANDWIDTH_FRACTION, LOOPS, MARGIN_NAMES, SampleResult, evaluate_sample, loop_responses
from .executors import batches_of, check_workers, default_batch_size, run_batches
from .sampling import METHODS, check_samples, check_seed, sample_values

#: Default required pass fraction.
DEFAULT_MIN_PASS = 0.99
#: Default confidence of the Clopper-Pearson intervals.
DEFAULT_CONFIDENCE = 0.95
#: The pictures of :meth:`RobustStudy.plot`.
PLOTS = ("pass", "poles", "histograms", "band", "sensitivity")


def clopper_pearson(k: int, n: int, confidence: float = DEFAULT_CONFIDENCE) -> tuple[float, float]:
    """The exact two-sided binomial interval of ``k`` successes in ``n`` trials."""
    from scipy.stats import beta

    if n == 0:
        return 0.0, 1.0
    a = 1.0 - confidence
    lo = 0.0 if k == 0 else float(beta.ppf(a / 2, k, n - k + 1))
    hi = 1.0 if k == n else float(beta.ppf(1 - a / 2, k + 1, n - k))
    return lo, hi


def slack(relation: str, achieved: float, required: float) -> float:
    """How far ``achieved`` is inside its bound (negative: outside); NaN gives ``-inf``."""
    if math.isnan(achieved):
        return -math.inf
    if relation == ">=":
        return achieved - required
    if relation in ("<=", "<"):
        return required - achieved
    return -abs(achieved - required)


def spearman(x: np.ndarray, y: np.ndarray) -> float:
    """Spearman's rank correlation (NaN for fewer than three pairs or a constant input)."""
    keep = ~np.isnan(y)
    x, y = x[keep], y[keep]
    if len(x) < 3 or np.all(x == x[0]) or np.all(y == y[0]):
        return math.nan
    from scipy.stats import rankdata

    rx, ry = rankdata(x), rankdata(y)
    return float(np.corrcoef(rx, ry)[0, 1])


@dataclass(frozen=True)
class RequirementSummary:
    """One requirement over the study (module docstring).

    Attributes
    ----------
    name, description, relation, unit : str
    required : float
        The bound (SI or as the tuner states it).
    nominal : float
        The design's own value on its nominal satellite.
    passed, total : int
    fraction : float
    interval : (float, float)
        Clopper-Pearson interval of the pass fraction.
    holds : bool
        ``fraction >= min_pass``.
    worst_index : int or None
        Index of the worst sample (``None`` when no sample was evaluated).
    worst_value : float
    worst_parameters : tuple of float
    sensitivities : dict
        ``{parameter: Spearman rho}``.
    """

    name: str
    description: str
    relation: str
    required: float
    unit: str
    nominal: float
    passed: int
    total: int
    fraction: float
    interval: tuple
    holds: bool
    worst_index: int | None
    worst_value: float
    worst_parameters: tuple
    sensitivities: dict = field(default_factory=dict)

    def driver(self) -> tuple[str, float] | None:
        """The parameter of largest ``|rho|`` and its rho (``None`` when none is defined)."""
        known = [(n, r) for n, r in self.sensitivities.items() if math.isfinite(r)]
        return max(known, key=lambda nr: abs(nr[1])) if known else None

    def as_dict(self) -> dict:
        return {"name": self.name, "description": self.description, "relation": self.relation,
                "required": _json(self.required), "unit": self.unit, "nominal": _json(self.nominal),
                "passed": self.passed, "total": self.total, "fraction": self.fraction,
                "interval": list(self.interval), "holds": self.holds, "worst_index": self.worst_index,
                "worst_value": _json(self.worst_value), "worst_parameters": [_json(v) for v in self.worst_parameters],
                "sensitivities": {k: _json(v) for k, v in self.sensitivities.items()}}


def _json(x):
    return None if x is None or not math.isfinite(x) else float(x)


def _fmt(x: float) -> str:
    if x is None or math.isnan(x):
        return "-"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return f"{x:.4g}"


@dataclass(frozen=True, eq=False)
class RobustStudy:
    """What :func:`run_study` returns (frozen).

    Attributes
    ----------
    names : tuple of str
        The uncertain parameters (config paths).
    method : str
    seed : int
    samples : tuple of SampleResult
        By index.
    summaries : tuple of RequirementSummary
        One per requirement, in the tuner's order.
    min_pass, confidence : float
    requirements : dict
        The requirement keywords the samples were measured against (``min_bandwidth_hz`` included).
    nominal : SampleResult
        The design on its own satellite.
    model : str
        ``"N basis modes"``.
    design, uncertainty : optional
        The design and the uncertainty set studied (for the Bode band, which rebuilds the samples' models).
    n_modes, basis : optional
        The models' options, as given to :func:`run_study`.
    """

    names: tuple
    method: str
    seed: int
    samples: tuple
    summaries: tuple
    min_pass: float
    confidence: float
    requirements: dict
    nominal: SampleResult
    model: str = ""
    design: object = field(default=None, repr=False)
    uncertainty: object = field(default=None, repr=False)
    n_modes: int | None = None
    basis: str | None = None

    @property
    def ok(self) -> bool:
        """Every requirement holds at ``min_pass``."""
        return all(s.holds for s in self.summaries)

    @property
    def values(self) -> np.ndarray:
        """``(n, p)`` parameter values of the samples (SI)."""
        return np.array([s.values for s in self.samples], dtype=float).reshape(len(self.samples), len(self.names))

    @property
    def errors(self) -> list[SampleResult]:
        return [s for s in self.samples if s.error]

    @property
    def all_passed(self) -> int:
        return sum(1 for s in self.samples if _all_met(s, self.summaries))

    def margin_values(self, loop: str, name: str) -> np.ndarray:
        """The margin ``name`` (:data:`~reactionboom.robust.evaluate.MARGIN_NAMES`) of ``loop`` over the samples
        (NaN where not measured)."""
        return np.array([s.margin(loop, name) for s in self.samples], dtype=float)

    def margin_ranges(self) -> dict:
        """``{loop: {margin: (min, median, max)}}`` over the samples where it was measured (empty when
        margins were not measured)."""
        out = {}
        for loop in LOOPS:
            for name in MARGIN_NAMES:
                v = self.margin_values(loop, name)
                v = v[~np.isnan(v)]
                if len(v):
                    out.setdefault(loop, {})[name] = (float(np.min(v)), float(np.median(v)), float(np.max(v)))
        return out

    def achieved(self, name: str) -> np.ndarray:
        """The achieved values of requirement ``name`` over the samples (NaN where not evaluated)."""
        self.summary(name)
        return np.array([s.requirements.get(name, (math.nan, False))[0] for s in self.samples], dtype=float)

    def met(self, name: str) -> np.ndarray:
        self.summary(name)
        return np.array([s.requirements.get(name, (math.nan, False))[1] and not s.error for s in self.samples])

    def summary(self, name: str) -> RequirementSummary:
        for s in self.summaries:
            if s.name == name:
                return s
        raise KeyError(f"no requirement {name!r}; requirements: {', '.join(s.name for s in self.summaries)}")

    def worst_samples(self, name: str, k: int = 5) -> list[SampleResult]:
        """The ``k`` samples of least slack for requirement ``name`` (evaluated samples only)."""
        s = self.summary(name)
        ranked = sorted((x for x in self.samples if not x.error),
                        key=lambda x: (slack(s.relation, x.requirements[name][0], s.required), x.index))
        return ranked[:k]

    # --- the arrays of the pictures (reactionboom.plots.robust) --------------------------------------------
    def sample_met(self) -> np.ndarray:
        """``(n,)``: whether each sample meets every requirement (and was evaluated)."""
        return np.array([_all_met(s, self.summaries) for s in self.samples], dtype=bool)

    def pole_arrays(self, *, delay: bool = False) -> tuple[list, np.ndarray, list]:
        """``(poles, met, flexible)`` of the evaluated samples: a list of ``(m,)`` complex arrays of each
        sample's closed-loop poles (rad/s), its :meth:`sample_met` flag, and a list of masks of its flexible
        poles (the group ``"flexible"``).  The poles of the pick-off delay's Pade approximation (group
        ``"delay"``, far left, not the satellite's) are left out unless ``delay``."""
        kept = [s for s in self.samples if not s.error and s.poles]
        if not kept:
            raise ParameterError("no sample of the study was evaluated with its poles (read back from a results "
                                 "file, the samples carry no poles)")
        keep = [[delay or g != "delay" for g in s.groups] for s in kept]
        poles = [np.array([complex(p.value) for p, k in zip(s.poles, m, strict=True) if k], dtype=complex)
                 for s, m in zip(kept, keep, strict=True)]
        flexible = [np.array([g == "flexible" for g, k in zip(s.groups, m, strict=True) if k], dtype=bool)
                    for s, m in zip(kept, keep, strict=True)]
        met = np.array([_all_met(s, self.summaries) for s in kept], dtype=bool)
        return poles, met, flexible

    def requirement_arrays(self) -> tuple[np.ndarray, np.ndarray, list, list, list]:
        """``(values, required, names, relations, units)``: the ``(n, k)`` achieved values of the ``k``
        requirements with a bound (the stability flag left out) over the samples, and per requirement its bound,
        name, relation and unit."""
        chosen = [s for s in self.summaries if s.name != "stability"]
        values = np.column_stack([self.achieved(s.name) for s in chosen]) if chosen else \
            np.zeros((len(self.samples), 0))
        return (values, np.array([s.required for s in chosen], dtype=float), [s.name for s in chosen],
                [s.relation for s in chosen], [s.unit for s in chosen])

    def sensitivity_matrix(self, names=None) -> tuple[np.ndarray, list]:
        """``(S, requirements)``: Spearman's rho of each requirement (rows; default every one but stability)
        with each parameter (columns, :attr:`names`); NaN drawn as 0 by the plot's caller."""
        names = [s.name for s in self.summaries if s.name != "stability"] if names is None else list(names)
        S = np.array([[self.summary(n).sensitivities.get(p, math.nan) for p in self.names] for n in names],
                     dtype=float).reshape(len(names), len(self.names))
        return S, names

    def loop_band(self, frequency_hz=None, *, loop: str = "gimbal", max_samples: int | None = 200):
        """``(frequency_hz, responses, nominal)``: the loop transfer ``L(j 2 pi f)`` of ``loop`` (broken at its
        plant input, the other loop closed) of the first ``max_samples`` evaluated samples, each model rebuilt
        (:func:`reactionboom.robust.evaluate.loop_responses`), and of the nominal satellite.  Default frequencies:
        600 log-spaced points over the nominal loop's own range (:func:`reactionboom.frequency.frequency_grid`:
        a decade below its lowest pole or zero, a decade above its highest pole)."""
        if self.design is None or self.uncertainty is None:
            raise ParameterError("the study does not hold its design and uncertainty set (made by run_study)")
        d, u = self.design, self.uncertainty
        kept = [s for s in self.samples if not s.error][:max_samples]
        if not kept:
            raise ParameterError("no sample of the study was evaluated")
        home = (d.boom_model(n_modes=self.n_modes, basis=self.basis), d.gimbal, d.wheel)
        if frequency_hz is None:
            from ..frequency import frequency_grid
            from ..loops import loop_transfer

            w = frequency_grid(loop_transfer(home[0], loop, home[1], home[2]), input=0, output=0, points=100)
            frequency_hz = np.geomspace(w[0], w[-1], 600) / (2.0 * math.pi)
        triples = []
        for s in kept:
            x = u.apply(d, s.values)
            triples.append((x.boom_model(n_modes=self.n_modes, basis=self.basis), x.gimbal, x.wheel))
        f = np.asarray(frequency_hz, dtype=float).ravel()
        return f, loop_responses(triples, f, loop=loop), loop_responses([home], f, loop=loop)[0]

    def plot(self, kind: str = "pass", **kwargs):
        """Draw the study; returns the :class:`control.ControlPlot`.

        ``kind``: ``"pass"`` (the pass fractions, :func:`reactionboom.plots.pass_fractions.pass_fraction_plot`),
        ``"poles"`` (the pole cloud, :func:`reactionboom.plots.robust.pole_cloud_plot`), ``"histograms"``
        (:func:`~reactionboom.plots.robust.requirement_histograms_plot`), ``"band"`` (the Bode band of the
        gimbal loop, ``loop=`` for the wheel loop, :func:`~reactionboom.plots.robust.bode_band_plot`),
        ``"sensitivity"`` (:func:`~reactionboom.plots.robust.sensitivity_plot`).  Keywords go to the plot
        function.  The plot modules are imported here, by name, so that this module stays below the plots
        (and matplotlib) in the layers."""
        import importlib

        if kind not in PLOTS:
            raise ParameterError(f"unknown plot {kind!r}; plots: {', '.join(PLOTS)}")
        if kind == "pass":
            return importlib.import_module("reactionboom.plots.pass_fractions").pass_fraction_plot(self, **kwargs)
        plots = importlib.import_module("reactionboom.plots.robust")
        n = len(self.samples)
        if kind == "poles":
            poles, met, flexible = self.pole_arrays()
            kwargs.setdefault("title", f"closed-loop poles of {len(poles)} {self.method} samples ({self.model})")
            return plots.pole_cloud_plot(poles, met, flexible=flexible, **kwargs)
        if kind == "histograms":
            values, required, names, relations, units = self.requirement_arrays()
            kwargs.setdefault("title", f"requirements over {n} {self.method} samples ({self.model})")
            return plots.requirement_histograms_plot(values, required, names=names, relations=relations, units=units,
                                                     **kwargs)
        if kind == "band":
            loop = kwargs.pop("loop", "gimbal")
            f, responses, nominal = self.loop_band(kwargs.pop("frequency_hz", None), loop=loop)
            kwargs.setdefault("title", f"{loop} loop transfer over {len(responses)} {self.method} samples "
                              f"({self.model}); black: nominal")
            return plots.bode_band_plot(f, responses, nominal=nominal, **kwargs)
        S, names = self.sensitivity_matrix(kwargs.pop("requirements", None))
        kwargs.setdefault("title", f"Spearman rank correlation with each parameter ({n} samples)")
        return plots.sensitivity_plot(self.names, np.nan_to_num(S, nan=0.0), requirements=names, **kwargs)

    def __repr__(self) -> str:
        failing = [s.name for s in self.summaries if not s.holds]
        verdict = (f"every requirement holds at {self.min_pass:g}" if not failing
                   else f"{len(failing)} of {len(self.summaries)} requirements below {self.min_pass:g}")
        return f"<RobustStudy {len(self.samples)} {self.method} samples of {len(self.names)} parameters: {verdict}>"

    def _rows(self):
        for s in self.summaries:
            drv = s.driver()
            yield (s.name, f"{s.relation} {_fmt(s.required)}{' ' + s.unit if s.unit else ''}", _fmt(s.nominal),
                   f"{s.passed}/{s.total}", f"{s.fraction:.4f}", f"[{s.interval[0]:.4f}, {s.interval[1]:.4f}]",
                   _fmt(s.worst_value), "-" if s.worst_index is None else str(s.worst_index),
                   "-" if drv is None else f"{drv[0]} ({drv[1]:+.2f})", "OK" if s.holds else "FAIL")

    def _repr_html_(self) -> str:
        from ..display import html_table

        head = ["requirement", "bound", "nominal", "passed", "fraction", f"{100 * self.confidence:g} % interval",
                "worst", "worst sample", "driving parameter", ""]
        return html_table(head, list(self._rows()), caption=repr(self)[1:-1])

    def report(self) -> str:
        """The table per requirement, then the worst satellite of each failing requirement."""
        lines = [f"robust study: {len(self.samples)} {self.method} samples (seed {self.seed}) of "
                 f"{', '.join(self.names)}; {self.model}",
                 f"required pass fraction {self.min_pass:g}; intervals Clopper-Pearson {100 * self.confidence:g} %"]
        if self.errors:
            lines.append(f"{len(self.errors)} sample(s) could not be evaluated (they fail every requirement); "
                         f"first: {self.errors[0].error}")
        head = ("requirement", "bound", "nominal", "passed", "fraction", "interval", "worst", "at", "driver", "")
        rows = [head, *self._rows()]
        widths = [max(len(r[i]) for r in rows) for i in range(len(head))]
        lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in rows]
        for s in self.summaries:
            if s.worst_index is not None and not s.holds:
                params = ", ".join(f"{n} = {v:.6g}" for n, v in zip(self.names, s.worst_parameters, strict=True))
                lines.append(f"worst for {s.name}: sample {s.worst_index} ({_fmt(s.worst_value)}): {params}")
        for loop, ranges in self.margin_ranges().items():
            lines.append(f"{loop} loop margins (min / median / max): " + "; ".join(
                f"{name} {' / '.join(_fmt(x) for x in r)}" for name, r in ranges.items()))
        n_all = self.all_passed
        lines.append(f"every requirement met by {n_all} of {len(self.samples)} samples")
        lines.append("ROBUST: every requirement holds" if self.ok else
                     "NOT ROBUST: " + ", ".join(s.name for s in self.summaries if not s.holds)
                     + f" below the required pass fraction {self.min_pass:g}")
        return "\n".join(lines)

    def as_dict(self) -> dict:
        """JSON-ready (the samples' values and requirement values included, without their poles)."""
        return {
            "parameters": list(self.names), "method": self.method, "seed": self.seed, "samples": len(self.samples),
            "model": self.model, "min_pass": self.min_pass, "confidence": self.confidence, "ok": self.ok,
            "errors": len(self.errors), "all_passed": self.all_passed,
            "requirements": {k: (v if isinstance(v, str) else _json(v)) for k, v in self.requirements.items()},
            "summaries": [s.as_dict() for s in self.summaries],
            "margins": {loop: {name: {"min": _json(r[0]), "median": _json(r[1]), "max": _json(r[2])}
                               for name, r in ranges.items()} for loop, ranges in self.margin_ranges().items()},
        }


def _all_met(sample: SampleResult, summaries) -> bool:
    return not sample.error and all(sample.requirements.get(s.name, (math.nan, False))[1] for s in summaries)


def summarise(names, samples, definitions, nominal: SampleResult, *, min_pass: float, confidence: float):
    """The :class:`RequirementSummary` of each requirement of ``definitions`` (Requirement objects)."""
    values = np.array([s.values for s in samples], dtype=float).reshape(len(samples), len(names))
    out = []
    for d in definitions:
        got = [s.requirements.get(d.name, (math.nan, False)) for s in samples]
        achieved = np.array([a for a, _ in got], dtype=float)
        met = [bool(m) and not s.error for (_, m), s in zip(got, samples, strict=True)]
        k, n = sum(met), len(samples)
        evaluated = [i for i, s in enumerate(samples) if not s.error]
        worst = min(evaluated, key=lambda i: (slack(d.relation, achieved[i], d.required), i), default=None)
        ev = np.array(evaluated, dtype=int)
        sens = {name: spearman(values[ev, j], achieved[ev]) for j, name in enumerate(names)}
        out.append(RequirementSummary(
            d.name, d.description, d.relation, float(d.required), d.unit, nominal.requirements[d.name][0], k, n,
            k / n if n else 0.0, clopper_pearson(k, n, confidence), bool(n and k / n >= min_pass),
            None if worst is None else samples[worst].index, math.nan if worst is None else float(achieved[worst]),
            () if worst is None else tuple(float(v) for v in values[worst]), sens))
    return tuple(out)


def evaluate_batch(design, uncertainty, requirements, margins, n_modes, basis, batch) -> list[SampleResult]:
    """Evaluate ``[(index, values), ...]`` (the task every executor runs)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return [evaluate_sample(design, v, uncertainty, requirements=requirements, margins=margins, n_modes=n_modes,
                                basis=basis, index=i) for i, v in batch]


def check_min_pass(min_pass) -> float:
    if isinstance(min_pass, bool) or not isinstance(min_pass, int | float) or not 0.0 < min_pass <= 1.0:
        raise ParameterError(f"min_pass must be a fraction in (0, 1], got {min_pass!r}")
    return float(min_pass)


def run_study(design, uncertainty, *, samples: int | None = None, method: str = "mc", seed: int = 0, points=None,
              requirements=None, margins: bool = True, n_modes: int | None = None, basis: str | None = None,
              workers: int | None = None, scheduler: str | None = None, client=None, csv=None, resume: bool = True,
              min_pass: float = DEFAULT_MIN_PASS, confidence: float = DEFAULT_CONFIDENCE,
              batch_size: int | None = None, progress: Progress | None = None) -> RobustStudy:
    """Measure many satellites of ``uncertainty`` with ``design``'s loops and summarise them (module docstring).

    Parameters
    ----------
    design : Design
        The nominal design (:func:`reactionboom.config.load_design`).
    uncertainty : UncertaintySet
        :func:`reactionboom.robust.load_uncertainty`.
    samples : int
        How many satellites (``None`` for ``"corners"``: all of them; ignored with ``points``).
    method : str
        ``"mc"``, ``"lhs"``, ``"sobol"``, ``"corners"`` or ``"list"`` (:mod:`reactionboom.robust.sampling`).
    seed : int
        Of the sampling (non-negative).
    points : array_like, optional
        ``(n, p)`` SI values of a user's list of satellites (method ``"list"``).
    requirements : dict, optional
        The tuners' keywords and ``min_bandwidth_hz`` (:mod:`reactionboom.robust.evaluate`); the bandwidth
        bound defaults to :data:`~reactionboom.robust.evaluate.BANDWIDTH_FRACTION` of the nominal one.
    margins : bool
        Also measure the phase, delay and disk margins of both loops (about twice the cost of a sample).
    n_modes, basis : optional
        The model (default the design's ``[model]``).
    workers : int, optional
        Local processes (default 1: this process).
    scheduler : str, optional
        A Dask scheduler's address; or ``client``, a :class:`dask.distributed.Client`.
    csv : str or Path, optional
        The results file: resumed when it exists and ``resume`` (rows checked against this study), else
        started afresh.
    min_pass, confidence : float
        Required pass fraction; confidence of the intervals.
    batch_size : int, optional
        Samples per task (default :func:`~reactionboom.robust.executors.default_batch_size`).
    progress : callable, optional
        ``progress(done, total, "robust study")`` as batches finish.

    Raises
    ------
    KeyboardInterrupt
        After the batches finished so far were written to ``csv``: run again to resume.
    """
    if method not in METHODS:
        raise ParameterError(f"unknown sampling method {method!r}; accepted: {', '.join(METHODS)}")
    seed, min_pass = check_seed(seed), check_min_pass(min_pass)
    if not 0.0 < confidence < 1.0:
        raise ParameterError(f"confidence must lie in (0, 1), got {confidence!r}")
    if points is None and method not in ("corners", "list"):
        check_samples(samples)
    workers = check_workers(workers)
    values = sample_values(uncertainty, method, samples, seed=seed, points=points)
    req = dict(requirements or {})
    nominal = evaluate_sample(design, uncertainty.nominal(design), uncertainty, requirements=req, margins=False,
                              n_modes=n_modes, basis=basis)
    if nominal.error:
        raise ParameterError(f"the nominal design cannot be evaluated: {nominal.error}")
    if "min_bandwidth_hz" not in req:
        req["min_bandwidth_hz"] = BANDWIDTH_FRACTION * nominal.requirements["bandwidth_hz"][0]
        nominal = evaluate_sample(design, uncertainty.nominal(design), uncertainty, requirements=req,
                                  margins=False, n_modes=n_modes, basis=basis)
    definitions = nominal.details
    names_r = [d.name for d in definitions]
    done: dict[int, SampleResult] = {}
    if csv is not None:
        if resume and Path(csv).exists():
            done = results_file.read_results(csv, uncertainty.names, names_r, values)
        else:
            results_file.start(csv, uncertainty.names, names_r)
    pending = [(i, values[i]) for i in range(len(values)) if i not in done]
    size = batch_size or default_batch_size(len(pending), workers if scheduler is None and client is None else 8)
    total = len(values)
    notify(progress, len(done), total, "robust study")

    def on_batch(results):
        for r in results:
            done[r.index] = r
        if csv is not None:
            results_file.append(csv, results, names_r)
        notify(progress, len(done), total, "robust study")

    task = partial(evaluate_batch, design, uncertainty, req, margins, n_modes, basis)
    run_batches(task, batches_of(pending, size), on_batch, workers=workers, scheduler=scheduler, client=client)
    ordered = tuple(done[i] for i in range(total))
    model = design.boom_model(n_modes=n_modes, basis=basis)
    return RobustStudy(tuple(uncertainty.names), method if points is None else "list", seed, ordered,
                       summarise(uncertainty.names, ordered, definitions, nominal, min_pass=min_pass,
                                 confidence=confidence), min_pass, confidence, req, nominal,
                       f"{model.n_modes} {model.basis} modes", design=design, uncertainty=uncertainty,
                       n_modes=n_modes, basis=basis)
