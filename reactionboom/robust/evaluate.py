"""One satellite of an uncertainty set, measured: :func:`evaluate_sample` and its :class:`SampleResult`.

A sample is the design with the sample's parameter values set (:meth:`UncertaintySet.apply`), its
:class:`~reactionboom.statespace.BoomModel` built afresh (``n_modes`` and ``basis`` of the design's
``[model]`` unless given), and the design's loops measured on it by
:func:`reactionboom.tuning.evaluate_loops`: the labelled, grouped closed-loop poles and every requirement of
the tuners (rigid damping, libration damping, peak wheel speed, the gain margin of each loop at every
flexible resonance, flexible damping, stability); then, unless ``margins=False``, the phase, delay and disk
margins of both loops (:func:`reactionboom.margins.margins`).

Robust requirements (how they differ from the tuner's).  A tuned design's attitude bandwidth is an
equality (``EQUALITY_RTOL``, 1 %): on a perturbed satellite it moves with the inertias, and a fixed
equality would fail most samples for no loss of performance.  The robust bandwidth requirement is a
**lower bound**, ``min_bandwidth_hz``: by default :data:`BANDWIDTH_FRACTION` (0.8) of the bandwidth the
design achieves on its own (nominal) satellite (:func:`robust_requirements`); without it the bandwidth is
reported and counts as met.  The tuner's ``delay`` requirement (the delay the gimbal loop was designed
for) describes the design, not the satellite, and is left out; the wheel roll-off corner is checked only
when ``rolloff_factor`` is given.  Every other requirement keeps the tuner's keyword, relation and default
(:mod:`reactionboom.tuning.defaults`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError, ReactionBoomError, check_finite
from ..tuning import Requirement, evaluate_loops

#: The default robust bandwidth requirement, as a fraction of the design's nominal bandwidth (a lower bound).
BANDWIDTH_FRACTION = 0.8
#: Requirements of :func:`~reactionboom.tuning.evaluate_loops` that describe the design, not the satellite.
DESIGN_ONLY = ("delay",)
#: The margins reported per loop (``margins[loop][name]``): phase margin (deg), delay margin (s), symmetric
#: disk margin ``alpha``.
MARGIN_NAMES = ("phase_margin_deg", "delay_margin_s", "disk_alpha")
#: The loops whose margins are measured.
LOOPS = ("gimbal", "wheel")


@dataclass(frozen=True, eq=False)
class SampleResult:
    """One satellite measured (frozen).

    Attributes
    ----------
    values : tuple of float
        The parameter values (SI), in the uncertainty set's order.
    requirements : dict
        ``{name: (achieved, met)}`` of every robust requirement (module docstring), in the tuner's order.
    poles : tuple of Pole
        The labelled closed-loop poles (:attr:`reactionboom.tuning.TuningResult.closed_loop_poles`).
    groups : tuple of str
        Each pole's group (``"attitude"``, ``"wheel-loop"``, ``"flexible"``, ``"delay"``).
    stable : bool
        The closed loop is stable (the ``stability`` requirement: every governed pole strictly left).
    margins : dict
        ``{loop: {name: value}}`` for the loops ``"gimbal"`` and ``"wheel"`` and :data:`MARGIN_NAMES`
        (empty when not measured).
    error : str
        Why the sample could not be evaluated (then every requirement is ``(nan, False)``); ``""`` otherwise.
    index : int or None
        Its index in the study.
    details : tuple of Requirement
        The full requirements (relation, required value, unit, detail); empty for a sample read back from a
        results file.
    """

    values: tuple
    requirements: dict
    poles: tuple = ()
    groups: tuple = ()
    stable: bool = False
    margins: dict = field(default_factory=dict)
    error: str = ""
    index: int | None = None
    details: tuple = field(default=(), repr=False)

    @property
    def ok(self) -> bool:
        """Every requirement met (and the sample evaluated)."""
        return not self.error and all(met for _, met in self.requirements.values())

    def __repr__(self) -> str:
        if self.error:
            return f"<SampleResult {self.index}: error: {self.error}>"
        failed = [n for n, (_, met) in self.requirements.items() if not met]
        verdict = "all requirements met" if not failed else f"fails {', '.join(failed)}"
        return f"<SampleResult {self.index}: {'stable' if self.stable else 'UNSTABLE'}, {verdict}>"

    def margin(self, loop: str, name: str) -> float:
        return self.margins.get(loop, {}).get(name, math.nan)


def _tuner_keywords(requirements: dict) -> dict:
    return {k: v for k, v in requirements.items() if k != "min_bandwidth_hz"}


def robust_requirements(design, requirements=None, *, n_modes=None, basis=None) -> dict:
    """The requirements of a robust study: ``requirements`` (the tuners' keywords and ``min_bandwidth_hz``)
    with ``min_bandwidth_hz`` filled in, when not given, as :data:`BANDWIDTH_FRACTION` of the bandwidth the
    design achieves on its own satellite."""
    req = dict(requirements or {})
    if "bandwidth_hz" in req:
        raise ParameterError("the robust bandwidth requirement is a lower bound: give min_bandwidth_hz, not "
                             "bandwidth_hz (an equality)")
    if "min_bandwidth_hz" in req:
        req["min_bandwidth_hz"] = check_finite("min_bandwidth_hz", req["min_bandwidth_hz"], positive=True)
    else:
        nominal = evaluate_loops(design.boom_model(n_modes=n_modes, basis=basis), design.gimbal, design.wheel,
                                 **_tuner_keywords(req))
        req["min_bandwidth_hz"] = BANDWIDTH_FRACTION * nominal.requirement("bandwidth_hz").achieved
    return req


def _bandwidth(r: Requirement, minimum: float | None) -> Requirement:
    if minimum is None:
        return r
    met = bool(np.isfinite(r.achieved) and r.achieved >= minimum)
    return Requirement("bandwidth_hz", r.description, ">=", minimum, r.achieved, r.unit, met, "robust lower bound")


def _loop_margins(model, gimbal, wheel) -> dict:
    from ..margins import margins

    out = {}
    for loop in LOOPS:
        m = margins(model, loop, gimbal=gimbal, wheel=wheel)
        out[loop] = {"phase_margin_deg": float(m.phase_margin), "delay_margin_s": float(m.delay_margin),
                     "disk_alpha": float(m.disk.alpha)}
    return out


def failed_sample(values, error: str, index=None, names=()) -> SampleResult:
    """A sample that could not be evaluated: every requirement ``(nan, False)``."""
    return SampleResult(tuple(float(v) for v in values), {n: (math.nan, False) for n in names}, error=error,
                        index=index)


def evaluate_sample(design, values, uncertainty, *, requirements=None, margins: bool = True,
                    n_modes: int | None = None, basis: str | None = None, index: int | None = None) -> SampleResult:
    """Measure one satellite of ``uncertainty``: ``design`` with ``values`` set.

    Parameters
    ----------
    design : Design
        The nominal design (:func:`reactionboom.config.load_design`).
    values : array_like
        ``(p,)`` SI values, in ``uncertainty.names`` order.
    uncertainty : UncertaintySet
    requirements : dict, optional
        The tuners' keywords (``rigid_damping``, ``min_gain_margin``, ...) and ``min_bandwidth_hz`` (module
        docstring; :func:`robust_requirements` fills it from the nominal design).
    margins : bool
        Also measure the phase, delay and disk margins of both loops.
    n_modes, basis : optional
        The model (default the design's ``[model]``, else the defaults).
    index : int, optional
        Recorded in the result.

    Returns
    -------
    SampleResult
        With ``error`` set (and nothing raised) when this satellite cannot be built or measured (e.g. a
        tube thicker than half its diameter).
    """
    values = uncertainty.check(values)
    req = dict(requirements or {})
    if "bandwidth_hz" in req:
        raise ParameterError("the robust bandwidth requirement is a lower bound: give min_bandwidth_hz")
    minimum = req.get("min_bandwidth_hz")
    try:
        sample = uncertainty.apply(design, values)
        model = sample.boom_model(n_modes=n_modes, basis=basis)
        result = evaluate_loops(model, sample.gimbal, sample.wheel, **_tuner_keywords(req))
        loop_margins = _loop_margins(model, sample.gimbal, sample.wheel) if margins else {}
    except (ReactionBoomError, ArithmeticError, np.linalg.LinAlgError) as exc:
        return failed_sample(values, f"{type(exc).__name__}: {exc}", index)
    details = tuple(_bandwidth(r, minimum) if r.name == "bandwidth_hz" else r
                    for r in result.requirements if r.name not in DESIGN_ONLY)
    return SampleResult(
        values=tuple(float(v) for v in values),
        requirements={r.name: (float(r.achieved), bool(r.met)) for r in details},
        poles=tuple(result.closed_loop_poles), groups=tuple(result.groups),
        stable=bool(result.requirement("stability").met), margins=loop_margins, index=index, details=details,
    )


def loop_responses(pairs, frequency_hz, *, loop: str = "gimbal") -> np.ndarray:
    """The loop transfer ``L(j 2 pi f)`` of each ``(model, gimbal, wheel)`` (broken at ``loop``'s plant input,
    the other loop closed: :func:`reactionboom.loops.loop_transfer`), shape ``(len(pairs), len(f))``: the
    input of :func:`reactionboom.plots.robust.bode_band_plot`."""
    from ..frequency import freqresp
    from ..loops import loop_transfer

    omega = 2.0 * math.pi * np.asarray(frequency_hz, dtype=float).ravel()
    return np.array([freqresp(loop_transfer(model, loop, gimbal, wheel), omega, input=0, output=0)
                     for model, gimbal, wheel in pairs])
