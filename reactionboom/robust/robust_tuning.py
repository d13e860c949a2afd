"""Robust tuning: both loops tuned so that the requirements hold on every satellite of a design set.

:func:`robust_tune` is an outer loop around :func:`reactionboom.tuning.tune_loops` (the nominal tuner,
unchanged): the tuner meets its targets on the nominal satellite with the least gain that does (its
damping requirements are met with almost no slack, see :mod:`reactionboom.tuning`), so a satellite a few
percent off fails them.  The outer loop raises the nominal targets by what the worst member of the set
misses, re-tunes, and measures the set again, until every member passes:

* damping requirements (``rigid_damping``, ``libration_damping``, ``min_flexible_damping``): the nominal
  target goes up by the worst member's shortfall ``required - achieved`` (damping ratios move additively
  under small parameter changes), times :data:`AIM` (a little beyond), plus :data:`MIN_RAISE` of the
  requirement (so that a member missing by a hair is not chased by ever smaller steps);
* the gimbal loop's flexible gain margin: the tuner already places the roll-off for the most flexible
  slack, so a larger margin is bought with lower gains -- a lower attitude bandwidth.  With the margin
  taken as ``bandwidth ** slope``, the log of the bandwidth target steps by ``AIM log(required /
  achieved) / slope`` (and the target by ``1 - MIN_RAISE``): ``slope`` the secant of the last two rounds
  when the bandwidth moved, else :data:`DEFAULT_MARGIN_SLOPE` (-3: measured on the nominal 4-mode
  satellite, tuned at 2e-4 Hz then 1.8e-4 Hz, margin 6.68 then 9.15; the rigid-body gains alone would
  give -2);
  with ``lower_bandwidth=False`` (or a settling-time requirement) the tuner's ``min_gain_margin`` is
  raised instead, like the wheel loop's:
* the wheel loop's gain margin and the peak wheel speed (``wheel_speed_limit``): the target is
  multiplied by the worst member's ratio ``required / achieved`` (gains and speeds scale), to the power
  :data:`AIM`, and by ``1 + MIN_RAISE`` (the limit: divided, and ``1 - MIN_RAISE``).

Targets only tighten.  The loop stops when every member passes (*robust*); when the raised targets break
a requirement *as asked* on the nominal satellite (a raised target the tuner misses by a hair while the
original holds is no failure); when a re-tuning no longer moves the worst member of any failing
requirement (the tuner cannot give more, e.g. a gain margin the roll-off cannot buy at this bandwidth:
the tuner's reason is quoted); when a damping target would reach 1; or after :data:`MAX_ROUNDS` tunings.
The best round (fewest failing members) is returned.  The attitude bandwidth is the design's target, not
a robust requirement (a different satellite has, rightly, a different bandwidth): it is kept unless a
gimbal gain margin needs it lower, and then it is the price.

When a robust design is not reached, the *driving parameter* of the limiting requirement is found one at
a time: the worst member's value of each uncertain parameter alone, the others nominal, on the last
tuned loops; the parameter that alone does the most damage is named.

The members are the uncertainty set's satellites at points of its unit cube (:func:`design_set`: the
box's corners and a Latin hypercube), each the set's values applied to the tuned design (so an uncertain
loop parameter, the pick-off delay, is the member's and the gains are the tuned ones); or given designs
or models, with the tuned loops except what a given design changes in its loops (a field of its loops
that differs from the nominal design's is its own).  With ``worst_case_objectives=``
(objectives of :data:`reactionboom.robust.worst.OBJECTIVES`), each round that the set passes also
searches the box for each objective's worst satellite (:func:`reactionboom.robust.worst.worst_case`,
started from the set) and adds it to the set when it fails a requirement.

The price is measured on the nominal satellite, the robust loops against the nominal tuning: attitude
bandwidth, the damping of each group and the least flexible gain margin, each as the difference of the
two measured values (:attr:`RobustTuning.price`).
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from ..config.design import Design
from ..errors import ParameterError
from ..statespace import BoomModel
from ..tuning import evaluate_loops, tune_loops
from ..tuning.defaults import (
    DEFAULT_BANDWIDTH_HZ,
    DEFAULT_LIBRATION_DAMPING,
    DEFAULT_MIN_FLEXIBLE_DAMPING,
    DEFAULT_MIN_GAIN_MARGIN,
    DEFAULT_RIGID_DAMPING,
    DEFAULT_WHEEL_SPEED_LIMIT,
    DESIGN_MARGIN,
)
from ..tuning.result import TuningResult, format_number, json_float
from .worst import box_points, unit_box, worst_case

__all__ = ["AIM", "DEFAULT_MARGIN_SLOPE", "MAX_ROUNDS", "MIN_RAISE", "ROBUST_REQUIREMENTS", "RobustTuning",
           "design_set", "robust_tune"]

#: The requirements checked on every member: requirement name -> (tuner keyword, default target, kind).
#: ``kind`` ``"add"``: a damping ratio, raised by the shortfall; ``"mul"``: a factor or a limit, scaled.
ROBUST_REQUIREMENTS = {
    "rigid_damping": ("rigid_damping", DEFAULT_RIGID_DAMPING, "add"),
    "libration_damping": ("libration_damping", DEFAULT_LIBRATION_DAMPING, "add"),
    "min_flexible_damping": ("min_flexible_damping", DEFAULT_MIN_FLEXIBLE_DAMPING, "add"),
    "min_gain_margin_gimbal": ("min_gain_margin", DEFAULT_MIN_GAIN_MARGIN, "mul"),
    "min_gain_margin_wheel": ("min_gain_margin", DEFAULT_MIN_GAIN_MARGIN, "mul"),
    "wheel_speed_limit": ("wheel_speed_limit", DEFAULT_WHEEL_SPEED_LIMIT, "mul"),
    "stability": (None, None, None),
}
#: The tuner's keywords that are measured on the members as given (the disturbance of the wheel speed).
_MEMBER_KEYS = ("rigid_damping", "libration_damping", "min_flexible_damping", "min_gain_margin",
                "wheel_speed_limit", "disturbance", "disturbance_level", "firing")
#: How far beyond the worst member's shortfall a raised target aims (a factor on the shortfall).
AIM = 1.25
#: The least raise of a target, relative to the requirement (the nominal tuner's own aim above a damping
#: requirement, :data:`reactionboom.tuning.DESIGN_MARGIN`): a member that misses by a hair is not chased
#: by ever smaller steps.
MIN_RAISE = DESIGN_MARGIN
#: ``d log(gimbal flexible gain margin) / d log(attitude bandwidth)`` of the tuned loops, before a secant is
#: known (module docstring).
DEFAULT_MARGIN_SLOPE = -3.0
#: Rounds of re-tuning at most.
MAX_ROUNDS = 6


def design_set(uncertainty, n: int = 8, *, seed: int = 0) -> np.ndarray:
    """``n`` points of the uncertainty set's unit cube: the box's corners first (all when ``2^p <= n``,
    else a seeded ``n // 2`` of them), then a seeded Latin hypercube (:func:`reactionboom.robust.worst.box_points`)."""
    lo, hi = unit_box(uncertainty)
    return box_points(lo, hi, n, seed=seed, corners=True)


@dataclasses.dataclass(frozen=True)
class _Member:
    satellite: Design | BoomModel
    unit: np.ndarray | None = None
    values: np.ndarray | None = None


def _loop_fields(loop) -> dict:
    return {f.name: getattr(loop, f.name) for f in dataclasses.fields(loop)}


def _member_loops(member: Design, nominal: Design, gimbal, wheel):
    """The tuned loops with every field the member changes from the nominal design's loops."""
    out = []
    for tuned, mine, base in ((gimbal, member.gimbal, nominal.gimbal), (wheel, member.wheel, nominal.wheel)):
        changed = {k: v for k, v in _loop_fields(mine).items() if _loop_fields(base)[k] != v}
        out.append(dataclasses.replace(tuned, **changed) if changed else tuned)
    return out


@dataclasses.dataclass(frozen=True, eq=False)
class RobustTuning:
    """What :func:`robust_tune` returns (frozen).

    Attributes
    ----------
    feasible : bool
        Every member meets every requirement of :data:`ROBUST_REQUIREMENTS` with the robust loops.
    nominal : TuningResult
        The nominal tuning (the requirements as asked) on the nominal satellite.
    result : TuningResult
        The last tuning (the raised targets) on the nominal satellite: its loops are the robust design.
    requirements : dict
        The requirements asked (the tuner's keywords).
    targets : dict
        The nominal targets of the last tuning.
    names : tuple of str
        The requirements measured on the members (columns of the tables below).
    required : ndarray
        Their required values, shape ``(k,)``.
    achieved, met : ndarray
        Per member and requirement with the robust loops, shape ``(m, k)``.
    nominal_achieved, nominal_met : ndarray
        The same with the nominal tuning.
    parameters : tuple of str
        The uncertain parameters (empty when the members were given).
    units, values : ndarray or None
        The members' points of the unit cube and parameter values (SI), shape ``(m, p)``.
    rounds : int
        Tunings made (the nominal one included).
    history : tuple of dict
        Per round: the targets, how many members failed, the requirements broken on the nominal satellite,
        and (with ``worst_case_objectives``) the worst satellites added to the set after it.
    limiting : dict or None
        When not robust: ``requirement``, ``member``, ``parameter`` (one at a time), ``target``.
    reason : str
        Empty when robust; otherwise what stops it.
    elapsed : float
        Wall time (s).
    """

    feasible: bool
    nominal: TuningResult = dataclasses.field(repr=False)
    result: TuningResult = dataclasses.field(repr=False)
    requirements: dict = dataclasses.field(repr=False)
    targets: dict = dataclasses.field(repr=False)
    names: tuple = dataclasses.field(repr=False)
    required: np.ndarray = dataclasses.field(repr=False)
    achieved: np.ndarray = dataclasses.field(repr=False)
    met: np.ndarray = dataclasses.field(repr=False)
    nominal_achieved: np.ndarray = dataclasses.field(repr=False)
    nominal_met: np.ndarray = dataclasses.field(repr=False)
    parameters: tuple = dataclasses.field(repr=False)
    units: np.ndarray | None = dataclasses.field(repr=False)
    values: np.ndarray | None = dataclasses.field(repr=False)
    rounds: int = 0
    history: tuple = dataclasses.field(default=(), repr=False)
    limiting: dict | None = dataclasses.field(default=None, repr=False)
    reason: str = ""
    elapsed: float = dataclasses.field(default=0.0, repr=False)

    @property
    def gimbal(self):
        return self.result.gimbal

    @property
    def wheel(self):
        return self.result.wheel

    @property
    def members(self) -> int:
        return int(self.achieved.shape[0])

    @property
    def price(self) -> dict:
        """On the nominal satellite, ``{quantity: (nominal tuning, robust tuning, robust - nominal)}``: the
        measured attitude bandwidth (Hz), the least damping of the attitude, wheel-loop and flexible
        poles, and the least flexible gain margin of the gimbal loop."""
        out = {}
        for key in ("bandwidth_hz", "rigid_damping", "libration_damping", "min_flexible_damping",
                    "min_gain_margin_gimbal"):
            a, b = _achieved(self.nominal, key), _achieved(self.result, key)
            out[key] = (a, b, b - a)
        return out

    def __repr__(self) -> str:
        word = "robust" if self.feasible else "NOT robust"
        fails = int(np.sum(~np.all(self.nominal_met, axis=1)))
        return (f"<RobustTuning {word} over {self.members} members ({fails} fail the nominal tuning), "
                f"{self.rounds} tunings: K_B={self.gimbal.K_B:.4g} D_B={self.gimbal.D_B:.4g} "
                f"K_W={self.wheel.K_W:.4g} D_W={self.wheel.D_W:.4g}>")

    def _table(self):
        rows = []
        for j, name in enumerate(self.names):
            rows.append((name, float(self.required[j]), _worst(self.nominal_achieved[:, j], name),
                         int(np.sum(~self.nominal_met[:, j])), _worst(self.achieved[:, j], name),
                         int(np.sum(~self.met[:, j]))))
        return rows

    def report(self) -> str:
        """Verdict, the loops, the targets raised, per requirement the worst member before and after,
        and the price on the nominal satellite."""
        m = self.members
        of = " of " + ", ".join(self.parameters) if self.parameters else ""
        lines = [f"robust tuning over {m} member satellites{of}: {self.rounds} tunings ({self.elapsed:.1f} s)",
                 f"gimbal loop: K_B = {self.gimbal.K_B:.6g} N*m/rad, D_B = {self.gimbal.D_B:.6g} N*m*s "
                 f"(nominal tuning {self.nominal.gimbal.K_B:.6g}, {self.nominal.gimbal.D_B:.6g})",
                 f"wheel loop:  K_W = {self.wheel.K_W:.6g} N*m/rad, D_W = {self.wheel.D_W:.6g} s "
                 f"(nominal tuning {self.nominal.wheel.K_W:.6g}, {self.nominal.wheel.D_W:.6g})"]
        raised = [f"{k} {format_number(self.requirements.get(k, _default(k)))} -> {format_number(v)}"
                  for k, v in self.targets.items() if v != self.requirements.get(k, _default(k))]
        lines.append("nominal targets changed: " + ("; ".join(raised) if raised else "none"))
        lines.append(f"{'requirement':24s} {'required':>10s} {'worst nominal':>14s} {'fail':>5s} "
                     f"{'worst robust':>13s} {'fail':>5s}   (of {m} members)")
        for name, req, w0, f0, w1, f1 in self._table():
            lines.append(f"{name:24s} {format_number(req):>10s} {format_number(w0):>14s} {f0:5d} "
                         f"{format_number(w1):>13s} {f1:5d}")
        lines.append("price on the nominal satellite (nominal tuning -> robust tuning):")
        for key, (a, b, d) in self.price.items():
            unit = " Hz" if key == "bandwidth_hz" else ""
            lines.append(f"  {key}: {format_number(a)} -> {format_number(b)}{unit} ({d:+.4g}{unit})")
        lines.append("robust: every member meets every requirement" if self.feasible else f"NOT ROBUST: {self.reason}")
        return "\n".join(lines)

    def _repr_html_(self) -> str:
        from ..display import html_table

        verdict = "robust" if self.feasible else f"NOT ROBUST: {self.reason}"
        return (html_table(["requirement", "required", "worst (nominal tuning)", "fail", "worst (robust)", "fail"],
                           self._table(), caption=f"robust tuning over {self.members} members: {verdict}")
                + html_table(["quantity", "nominal tuning", "robust tuning", "difference"],
                             [(k, a, b, d) for k, (a, b, d) in self.price.items()],
                             caption="price on the nominal satellite"))

    def as_dict(self) -> dict:
        """JSON-ready."""
        return {
            "feasible": self.feasible, "reason": self.reason, "members": self.members, "rounds": self.rounds,
            "elapsed_s": self.elapsed, "parameters": list(self.parameters),
            "requirements": {k: _plain(v) for k, v in self.requirements.items()},
            "targets": {k: _plain(v) for k, v in self.targets.items()},
            "table": [{"name": n, "required": json_float(r), "worst_nominal": json_float(w0), "failed_nominal": f0,
                       "worst_robust": json_float(w1), "failed_robust": f1} for n, r, w0, f0, w1, f1 in self._table()],
            "price": {k: {"nominal": json_float(a), "robust": json_float(b), "difference": json_float(d)}
                      for k, (a, b, d) in self.price.items()},
            "limiting": None if self.limiting is None else {k: _plain(v) for k, v in self.limiting.items()},
            "robust": self.result.as_dict(), "nominal": self.nominal.as_dict(),
        }

    def config_comment(self) -> str:
        """The comment of a design file of the robust loops: the verdict and the price."""
        head = (f"robust over {self.members} member satellites" if self.feasible
                else f"NOT ROBUST over {self.members} member satellites: {self.reason}")
        return "\n".join([head, *(f"{k}: nominal tuning {format_number(a)}, robust {format_number(b)}"
                                  for k, (a, b, _) in self.price.items())])


def _plain(v):
    if isinstance(v, float | int | str | bool) or v is None:
        return json_float(v) if isinstance(v, float) else v
    return str(v)


def _default(key):
    if key == "bandwidth_hz":
        return DEFAULT_BANDWIDTH_HZ
    for k, default, _ in ROBUST_REQUIREMENTS.values():
        if k == key:
            return default
    return None


def _achieved(result: TuningResult, name: str) -> float:
    try:
        return float(result.requirement(name).achieved)
    except KeyError:
        return math.nan


def _worst(column, name) -> float:
    column = np.asarray(column, dtype=float)
    if name in ("wheel_speed_limit", "stability"):
        return float(np.nanmax(column))
    return float(np.nanmin(column))


def robust_tune(design: Design, uncertainty=None, *, samples=8, seed: int = 0, members=None,
                requirements: dict | None = None, n_modes: int | None = None, basis: str | None = None,
                worst_case_objectives=(), max_rounds: int = MAX_ROUNDS, lower_bandwidth: bool = True,
                nominal: TuningResult | None = None) -> RobustTuning:
    """Tune both loops so that the requirements hold on every member of a design set (module docstring).

    Parameters
    ----------
    design : Design
        The nominal satellite (its loops: the structure the member loops are compared with).
    uncertainty : UncertaintySet, optional
        The members are its satellites at ``samples``.
    samples : int or array_like
        Members of the uncertainty set: a count (:func:`design_set`: corners, then a Latin hypercube), or
        points of its unit cube, shape ``(m, p)``.
    seed : int
        Seed of the design set's points.
    members : sequence of Design or BoomModel, optional
        Given member satellites (with, or instead of, the uncertainty set's).
    requirements : dict, optional
        The keywords of :func:`reactionboom.tuning.tune_loops` (``bandwidth_hz``, ``rigid_damping``,
        ``libration_damping``, ``min_gain_margin``, ``min_flexible_damping``, ``wheel_speed_limit``, ...).
    n_modes, basis : optional
        The models' options (as :meth:`Design.boom_model`).
    worst_case_objectives : sequence of str
        Objectives of :func:`reactionboom.robust.worst.worst_case` searched (with an uncertainty set) each
        time the set passes; a failing worst satellite joins the set.
    max_rounds : int
        Tunings at most (the nominal one included).
    lower_bandwidth : bool
        Buy a failing gimbal gain margin with a lower attitude bandwidth (module docstring); not with a
        ``settling_time`` requirement.  ``False``: raise the tuner's ``min_gain_margin`` instead.
    nominal : TuningResult, optional
        The nominal tuning, when already made (``tune_loops`` of the design's model with ``requirements``);
        default made here.

    Returns
    -------
    RobustTuning
    """
    t0 = time.perf_counter()
    requirements = dict(requirements or {})
    lower_bandwidth = lower_bandwidth and requirements.get("settling_time") is None
    parameters = () if uncertainty is None else tuple(uncertainty.names)
    pool = []
    if uncertainty is not None:
        units = design_set(uncertainty, samples, seed=seed) if np.ndim(samples) == 0 else \
            np.atleast_2d(np.asarray(samples, dtype=float))
        if units.shape[1] != len(parameters):
            raise ParameterError(f"samples must have {len(parameters)} columns (one per uncertain parameter), got "
                                 f"shape {units.shape}")
        vals = np.asarray(uncertainty.values(units), dtype=float)
        pool += [_Member(uncertainty.apply(design, v), u, v) for u, v in zip(units, vals, strict=True)]
    for m in members or ():
        if not isinstance(m, Design | BoomModel):
            raise ParameterError(f"members must be Designs or BoomModels, got {type(m).__name__}")
        pool.append(_Member(m))
    if not pool:
        raise ParameterError("robust_tune needs member satellites: an uncertainty set or members")
    model = design.boom_model(n_modes=n_modes, basis=basis)
    checks = {k: v for k, v in requirements.items() if k in _MEMBER_KEYS}
    models: dict[int, BoomModel] = {}

    def measure(gimbal, wheel):
        rows = []
        tuned = dataclasses.replace(design, gimbal=gimbal, wheel=wheel)
        for i, m in enumerate(pool):
            if isinstance(m.satellite, BoomModel):
                mod, (g, w) = m.satellite, (gimbal, wheel)
            else:
                if i not in models:  # the satellite does not change with the loops: built once
                    models[i] = m.satellite.boom_model(n_modes=n_modes, basis=basis)
                mod = models[i]
                # the set's members: its values applied to the tuned design; given ones: their loop changes kept
                g, w = (uncertainty.apply(tuned, m.values).loops if m.values is not None else
                        _member_loops(m.satellite, design, gimbal, wheel))
            rows.append(evaluate_loops(mod, g, w, **checks))
        return rows

    def table(rows):
        names = [r.name for r in rows[0].requirements if r.name in ROBUST_REQUIREMENTS]
        req = np.array([rows[0].requirement(n).required for n in names])
        ach = np.array([[r.requirement(n).achieved for n in names] for r in rows])
        met = np.array([[r.requirement(n).met for n in names] for r in rows], dtype=bool)
        return tuple(names), req, ach, met

    targets = dict(requirements)
    if nominal is None:
        nominal = tune_loops(model, **{**requirements, "diagnose": False})
    elif not isinstance(nominal, TuningResult) or nominal.tuned != "both":
        raise ParameterError("nominal must be the TuningResult of tune_loops (both loops)")
    names, required, nom_ach, nom_met = table(measure(nominal.gimbal, nominal.wheel))
    current, ach, met = nominal, nom_ach, nom_met
    history, reason, limiting = [], "", None
    best, previous, previous_met = None, None, None
    rounds = 1
    while True:
        home = _nominal_failures(current, requirements)
        failing = int(np.sum(~np.all(met, axis=1)))
        history.append({"targets": dict(targets), "failing_members": failing,
                        "nominal_satellite_failures": [r.name for r in home]})
        if best is None or (failing, len(home)) <= (best[0], best[1]):
            best = (failing, len(home), current, ach, met, dict(targets))
        if not home and failing == 0 and worst_case_objectives and uncertainty is not None:
            added = _worst_members(design, uncertainty, worst_case_objectives, current, pool, checks, n_modes, basis,
                                   seed)
            if added:
                pool += added
                history[-1]["worst_cases_added"] = len(added)
                names, required, ach, met = table(measure(current.gimbal, current.wheel))
                _, _, nom_ach, nom_met = table(measure(nominal.gimbal, nominal.wheel))
                failing = int(np.sum(~np.all(met, axis=1)))
                best = (failing, len(home), current, ach, met, dict(targets))
        if home:
            reason = ("the raised targets break a requirement on the nominal satellite: "
                      + "; ".join(f"{r.description}: {format_number(r.achieved)} against {r.relation} "
                                  f"{format_number(_original(r, requirements))}" for r in home))
            limiting = _limit(home[0].name, ach, names, pool, uncertainty, design, current, checks, n_modes, basis,
                              targets)
            break
        if failing == 0:
            break
        j = int(np.argmax(np.sum(~met, axis=0)))
        if rounds >= max_rounds:
            reason = f"not robust after {rounds} tunings: {names[j]} still fails on {int(np.sum(~met[:, j]))} members"
            limiting = _limit(names[j], ach, names, pool, uncertainty, design, current, checks, n_modes, basis,
                              targets)
            break
        if previous is not None and previous.shape == ach.shape and \
                not _improved(names, ach, met, previous, previous_met):
            key = ROBUST_REQUIREMENTS[names[j]][0]
            lever = "lowering the bandwidth" if key == "min_gain_margin" and lower_bandwidth else \
                f"raising the nominal target of {key or names[j]}"
            reason = (f"{lever} does not help the worst member any more "
                      f"({names[j]} still fails on {int(np.sum(~met[:, j]))} members)"
                      + (f"; the tuner: {current.reason}" if current.reason else ""))
            limiting = _limit(names[j], ach, names, pool, uncertainty, design, current, checks, n_modes, basis,
                              targets)
            break
        slope = _margin_slope(history, names, previous, ach, requirements)
        new, out_of_reach = _raise_targets(targets, names, required, ach, met, lower_bandwidth=lower_bandwidth,
                                           slope=slope)
        if new is None:
            reason = out_of_reach
            limiting = _limit(out_of_reach.split()[0], ach, names, pool, uncertainty, design, current, checks,
                              n_modes, basis, targets)
            break
        previous, previous_met = ach, met
        targets = new
        current = tune_loops(model, **{**targets, "diagnose": False})
        rounds += 1
        _, _, ach, met = table(measure(current.gimbal, current.wheel))
    robust = not reason
    if not robust:
        _, _, current, ach, met, targets = best
    units_arr = None if uncertainty is None else np.array([m.unit for m in pool if m.unit is not None])
    values_arr = None if uncertainty is None else np.array([m.values for m in pool if m.values is not None])
    return RobustTuning(feasible=robust, nominal=nominal, result=current,
                        requirements=requirements, targets=targets, names=names, required=required, achieved=ach,
                        met=met, nominal_achieved=nom_ach, nominal_met=nom_met, parameters=parameters,
                        units=units_arr, values=values_arr, rounds=rounds, history=tuple(history), limiting=limiting,
                        reason=reason, elapsed=time.perf_counter() - t0)


def _original(r, requirements):
    """The required value of ``r`` as asked (not raised)."""
    for name, (key, default, _) in ROBUST_REQUIREMENTS.items():
        if key is not None and (r.name == name or r.name == key):
            return requirements.get(key, default)
    return r.required


def _nominal_failures(result: TuningResult, requirements: dict) -> list:
    """The requirements the tuned loops break on the nominal satellite, each against its value as asked (a
    raised target missed by a hair while the original is met is not a failure)."""
    out = []
    for r in result.requirements:
        if r.met:
            continue
        if r.name in ROBUST_REQUIREMENTS or r.name == "min_gain_margin":
            want = _original(r, requirements)
            ok = r.achieved <= want if r.relation in ("<=", "<") else r.achieved >= want
            if ok:
                continue
        out.append(r)
    return out


def _improved(names, ach, met, previous, previous_met) -> bool:
    """Whether the last re-tuning moved the worst member of some requirement failing before or now towards
    it."""
    for j, name in enumerate(names):
        if np.all(met[:, j]) and np.all(previous_met[:, j]):
            continue
        now, before = _worst(ach[:, j], name), _worst(previous[:, j], name)
        if name in ("wheel_speed_limit", "stability"):
            if now < before - 1e-9 * abs(before):
                return True
        elif now > before + 1e-9 * abs(before):
            return True
    return False


def _margin_slope(history, names, previous, ach, requirements) -> float:
    """``d log(worst gimbal margin) / d log(bandwidth)`` between the last two rounds when the bandwidth
    moved (a secant, at least -8), else (or when it is above -1) :data:`DEFAULT_MARGIN_SLOPE`."""
    if previous is None or len(history) < 2 or "min_gain_margin_gimbal" not in names or \
            previous.shape != ach.shape:
        return DEFAULT_MARGIN_SLOPE
    j = names.index("min_gain_margin_gimbal")
    b0 = history[-2]["targets"].get("bandwidth_hz", requirements.get("bandwidth_hz", DEFAULT_BANDWIDTH_HZ))
    b1 = history[-1]["targets"].get("bandwidth_hz", requirements.get("bandwidth_hz", DEFAULT_BANDWIDTH_HZ))
    g0, g1 = float(np.min(previous[:, j])), float(np.min(ach[:, j]))
    if b0 == b1 or not (math.isfinite(g0) and math.isfinite(g1)) or g0 <= 0 or g1 <= 0:
        return DEFAULT_MARGIN_SLOPE
    secant = math.log(g1 / g0) / math.log(b1 / b0)
    # a secant of the wrong sign or flat: something else moved the margin too (a raised damping target)
    return DEFAULT_MARGIN_SLOPE if secant > -1.0 else float(max(secant, -8.0))


def _raise_targets(targets, names, required, ach, met, *, lower_bandwidth: bool, slope: float = -3.0):
    """``(targets, "")``: the raised nominal targets (module docstring); or ``(None, reason)`` when a target is out
    of reach -- a damping target would reach 1, or a factor or limit would need a target that is not a finite
    positive number (a member's gain margin or wheel speed at or beyond 0 or infinity): ``reason`` starts
    with the requirement's name."""
    new = dict(targets)
    for j, name in enumerate(names):
        key, default, kind = ROBUST_REQUIREMENTS[name]
        if key is None or np.all(met[:, j]):
            continue
        current = new.get(key, default)
        worst = _worst(ach[:, j], name)
        if kind == "add":
            value = current + AIM * (required[j] - worst) + MIN_RAISE * required[j]
            if value >= 1.0:
                return None, f"{name} would need a nominal damping target of 1 or more"
            new[key] = max(current, float(value))
        elif not (0.0 < worst < math.inf):
            return None, (f"{name} would need a nominal target out of reach (the worst member's value is "
                          f"{format_number(worst)})")
        elif name == "wheel_speed_limit":
            new[key] = min(current, float(current * (required[j] / worst) ** AIM * (1.0 - MIN_RAISE)))
        elif name == "min_gain_margin_gimbal" and lower_bandwidth:
            # the margin ~ bandwidth ** slope (module docstring): a step in log bandwidth
            bandwidth = new.get("bandwidth_hz", DEFAULT_BANDWIDTH_HZ)
            step = AIM * math.log(required[j] / max(worst, 1e-300)) / slope
            new["bandwidth_hz"] = min(bandwidth, float(bandwidth * math.exp(step) * (1.0 - MIN_RAISE)))
        else:
            with np.errstate(over="ignore"):
                value = float(current * (required[j] / worst) ** AIM * (1.0 + MIN_RAISE))
            if not math.isfinite(value):
                return None, (f"{name} would need a nominal target out of reach (the worst member's value is "
                              f"{format_number(worst)}, {format_number(required[j])} required)")
            new[key] = max(current, value)
    return new, ""


def _limit(requirement, ach, names, pool, uncertainty, design, result, checks, n_modes, basis, targets):
    """Which member and (one at a time) which parameter make ``requirement`` fail (module docstring)."""
    out = {"requirement": requirement, "target": targets.get(ROBUST_REQUIREMENTS.get(requirement, (None,))[0])}
    if requirement not in names:
        return out
    j = names.index(requirement)
    column = ach[:, j]
    k = int(np.nanargmax(column) if requirement in ("wheel_speed_limit", "stability") else np.nanargmin(column))
    out["member"] = k
    member = pool[k]
    if uncertainty is None or member.values is None:
        return out
    base = np.asarray(uncertainty.nominal(design), dtype=float)
    damage = []
    for i in range(len(uncertainty.names)):
        v = base.copy()
        v[i] = member.values[i]
        one = uncertainty.apply(dataclasses.replace(design, gimbal=result.gimbal, wheel=result.wheel), v)
        value = _achieved(evaluate_loops(one.boom_model(n_modes=n_modes, basis=basis), one.gimbal, one.wheel,
                                         **checks), requirement)
        damage.append(value if requirement in ("wheel_speed_limit", "stability") else -value)
    i = int(np.nanargmax(damage))
    out["parameter"] = uncertainty.names[i]
    out["parameter_value"] = float(member.values[i])
    return out


def _worst_members(design, uncertainty, objectives, result, pool, checks, n_modes, basis, seed):
    """Worst satellites of the robust design's loops that fail a requirement, as new members."""
    tuned = dataclasses.replace(design, gimbal=result.gimbal, wheel=result.wheel)
    start = np.array([m.unit for m in pool if m.unit is not None])
    added = []
    for objective in objectives:
        found = worst_case(tuned, uncertainty, objective, requirements=checks, start=start if len(start) else None,
                           seed=seed, n_modes=n_modes, basis=basis)
        if not found.result.feasible:
            added.append(_Member(uncertainty.apply(design, found.values), found.unit, found.values))
    return added

