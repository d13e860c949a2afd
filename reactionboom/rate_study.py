"""The sample-rate study: what sampling costs the design, from well below its modes to well above them.

:func:`rate_study` samples the design (:func:`reactionboom.sampled_margins.sampled_design`) at log-spaced
rates and records, per rate, the least damping of the flexible modes, of the attitude group and of the
wheel-loop group (the groups of :func:`reactionboom.tuning.pole_groups`), the least gain margin at the
flexible resonances of each loop, and closed-loop stability.  A rate **meets the requirements** when the
sampled loop is stable and every one of the tuner's requirements on these quantities holds (defaults
of :mod:`reactionboom.tuning.defaults`: attitude damping >= 0.7, wheel-loop damping >= 0.5, flexible
damping >= 0.0025, flexible gain margin >= 2 in each loop).  The **slowest acceptable rate** is the
lowest rate above which every grid rate meets them, refined by bisection between that grid rate and
the one below it to :data:`RATE_RTOL` (relative).  The bandwidth requirement is not re-checked:
sampling moves the slow attitude poles by ``O(T)``, 1e-5 relative at 10 Hz.

Aliasing: a flexible mode at ``f`` above the Nyquist frequency ``f_s / 2`` appears in the samples at
``|f - f_s round(f / f_s)|`` (:meth:`RateStudy.alias_hz`); the sampled loop cannot tell it from a mode
there, and the margins at such rates are those of the folded loop.

Tustin's default pre-warping frequency (the first flexible resonance) must lie below the Nyquist
frequency; at rates where it does not, the study uses Tustin without pre-warping (``prewarped`` False).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import units
from .errors import ParameterError, check_finite
from .loops import GimbalLoop, WheelLoop, check_loops, check_model
from .sampled import check_computation_delay, check_method, check_period, default_prewarp
from .sampled_margins import sampled_design
from .statespace import BoomModel
from .tuning.defaults import (
    DEFAULT_LIBRATION_DAMPING,
    DEFAULT_MIN_FLEXIBLE_DAMPING,
    DEFAULT_MIN_GAIN_MARGIN,
    DEFAULT_RIGID_DAMPING,
)

#: Relative width to which the slowest acceptable rate is bisected.
RATE_RTOL = 1e-3
#: Default number of log-spaced rates.
DEFAULT_POINTS = 17


def _json(x):
    return float(x) if x is not None and math.isfinite(x) else None


@dataclass(frozen=True)
class RatePoint:
    """The sampled design at one rate (the study's row)."""

    rate_hz: float
    stable: bool
    least_flexible_damping: float
    least_flexible_label: str
    attitude_damping: float
    wheel_loop_damping: float
    flexible_gain_margin: dict
    prewarped: bool
    meets: bool
    failures: tuple


@dataclass(frozen=True)
class RateStudy:
    """:func:`rate_study`'s result (module docstring).

    Attributes
    ----------
    points : tuple of RatePoint
        By ascending rate (the grid, then the bisection's rates, merged).
    slowest_rate_hz : float or None
        The slowest acceptable rate (Hz); ``None`` when no rate of the range is acceptable down from the top.
    requirements : dict
        ``rigid_damping``, ``libration_damping``, ``min_flexible_damping``, ``min_gain_margin``.
    continuous_least_damping : float
        Least flexible damping of the continuous design.
    mode_labels, mode_frequencies_hz : tuple
        The plant's flexible modes (open loop, damped frequency in Hz).
    method : str
    n_modes : int
    basis : str
    """

    points: tuple
    slowest_rate_hz: float | None
    requirements: dict
    continuous_least_damping: float
    continuous_gain_margin: dict
    mode_labels: tuple
    mode_frequencies_hz: tuple
    method: str
    n_modes: int
    basis: str

    @property
    def rates_hz(self) -> list[float]:
        return [p.rate_hz for p in self.points]

    @property
    def least_flexible_damping(self) -> list[float]:
        return [p.least_flexible_damping for p in self.points]

    @property
    def flexible_gain_margin(self) -> dict:
        loops = self.points[0].flexible_gain_margin if self.points else {}
        return {lp: [p.flexible_gain_margin.get(lp) for p in self.points] for lp in loops}

    @property
    def min_flexible_damping(self) -> float:
        return self.requirements["min_flexible_damping"]

    @property
    def min_gain_margin(self) -> float:
        return self.requirements["min_gain_margin"]

    def alias_hz(self, rate_hz: float) -> list[tuple[str, float, float]]:
        """``(label, f, alias)`` of every flexible mode above the Nyquist frequency of ``rate_hz``."""
        return [(lab, f, abs(f - rate_hz * round(f / rate_hz)))
                for lab, f in zip(self.mode_labels, self.mode_frequencies_hz, strict=True) if f > 0.5 * rate_hz]

    def report(self) -> str:
        r = self.requirements
        lines = [f"sample-rate study: {self.method}, {self.n_modes} {self.basis} modes; requirements: attitude "
                 f"damping >= {r['rigid_damping']:g}, wheel-loop damping >= {r['libration_damping']:g}, flexible "
                 f"damping >= {r['min_flexible_damping']:g}, flexible gain margin >= {r['min_gain_margin']:g}",
                 f"continuous design: least flexible damping {self.continuous_least_damping:.6g}, flexible gain "
                 "margin " + ", ".join(f"{lp} {_fmt(g)}" for lp, g in self.continuous_gain_margin.items()),
                 f"{'rate (Hz)':>12} {'stable':>7} {'flex zeta':>10} {'attitude':>9} {'wheel':>8} "
                 f"{'GM gimbal':>10} {'GM wheel':>10}  verdict"]
        for p in self.points:
            gm = p.flexible_gain_margin
            verdict = "OK" if p.meets else "FAIL " + "; ".join(p.failures)
            lines.append(f"{p.rate_hz:>12.6g} {'yes' if p.stable else 'NO':>7} {p.least_flexible_damping:>10.4g} "
                         f"{p.attitude_damping:>9.4g} {p.wheel_loop_damping:>8.4g} {_fmt(gm.get('gimbal')):>10} "
                         f"{_fmt(gm.get('wheel')):>10}  {verdict}")
        if self.slowest_rate_hz is None:
            lines.append("no rate in the range keeps every requirement")
        else:
            lines.append(f"slowest rate keeping every requirement: {self.slowest_rate_hz:.4g} Hz "
                         f"(bisected to {RATE_RTOL:g} relative)")
            for lab, f, a in self.alias_hz(self.slowest_rate_hz):
                lines.append(f"  at it, {lab} ({f:.6g} Hz) is above Nyquist and folds to {a:.6g} Hz")
        return "\n".join(lines)

    def as_dict(self) -> dict:
        return {"method": self.method, "n_modes": self.n_modes, "basis": self.basis,
                "requirements": self.requirements, "slowest_rate_hz": _json(self.slowest_rate_hz),
                "continuous_least_flexible_damping": _json(self.continuous_least_damping),
                "continuous_flexible_gain_margin": {k: _json(v) for k, v in self.continuous_gain_margin.items()},
                "aliases_at_slowest_rate": [] if self.slowest_rate_hz is None else [
                    {"label": lab, "frequency_hz": f, "alias_hz": a}
                    for lab, f, a in self.alias_hz(self.slowest_rate_hz)],
                "points": [{"rate_hz": p.rate_hz, "stable": p.stable,
                            "least_flexible_damping": _json(p.least_flexible_damping),
                            "least_flexible_label": p.least_flexible_label,
                            "attitude_damping": _json(p.attitude_damping),
                            "wheel_loop_damping": _json(p.wheel_loop_damping),
                            "flexible_gain_margin": {k: _json(v) for k, v in p.flexible_gain_margin.items()},
                            "prewarped": p.prewarped, "meets": p.meets, "failures": list(p.failures)}
                           for p in self.points]}

    def plot(self, **kwargs):
        """:func:`reactionboom.plots.sampled.sample_rate_plot`."""
        from .plots.sampled import sample_rate_plot

        return sample_rate_plot(self, **kwargs)


def _fmt(x) -> str:
    return "-" if x is None else f"{x:.4g}"


def _least(poles, group: str) -> float:
    values = [p.damping_ratio for p in poles if p.group == group and math.isfinite(p.damping_ratio)]
    return min(values, default=math.nan)


def _point(model, gimbal, wheel, rate, method, prewarp, computation_delay, delay, req) -> RatePoint:
    T = 1.0 / rate
    warp = prewarp
    prewarped = method == "tustin"
    if method == "tustin":
        warp = default_prewarp(model) if prewarp is None else prewarp
        if warp * T >= math.pi:
            warp, prewarped = 0.0, False
    sd = sampled_design(model, gimbal, wheel, T, method=method, prewarp=warp, computation_delay=computation_delay,
                        delay=delay, continuous=False)
    flex, label = sd.least_flexible_damping()
    gms = {lp: min((x.gain_margin for x in m.modes), default=math.inf) for lp, m in sd.margins.items()}
    att, wl = _least(sd.poles, "attitude"), _least(sd.poles, "wheel-loop")
    failures = []
    if not sd.stable:
        failures.append("unstable")
    for name, value, bound in (("flexible damping", flex, req["min_flexible_damping"]),
                               ("attitude damping", att, req["rigid_damping"]),
                               ("wheel-loop damping", wl, req["libration_damping"])):
        if math.isfinite(value) and value < bound:
            failures.append(f"{name} {value:.4g} < {bound:g}")
    for lp, g in gms.items():
        if g < req["min_gain_margin"]:
            failures.append(f"{lp} flexible gain margin {g:.4g} < {req['min_gain_margin']:g}")
    return RatePoint(rate, sd.stable, flex, label, att, wl, {k: (None if not math.isfinite(v) else v)
                                                             for k, v in gms.items()},
                     prewarped, not failures, tuple(failures))


def rate_study(model: BoomModel, gimbal: GimbalLoop, wheel: WheelLoop, *, fmin: float | None = None,
               fmax: float | None = None, points: int = DEFAULT_POINTS, method: str = "tustin",
               prewarp: float | None = None, computation_delay: float = 0.0, delay: str = "exact",
               rigid_damping: float = DEFAULT_RIGID_DAMPING, libration_damping: float = DEFAULT_LIBRATION_DAMPING,
               min_flexible_damping: float = DEFAULT_MIN_FLEXIBLE_DAMPING,
               min_gain_margin: float = DEFAULT_MIN_GAIN_MARGIN, progress=None) -> RateStudy:
    """Sample the design at ``points`` log-spaced rates from ``fmin`` to ``fmax`` (Hz) (module docstring).

    Parameters
    ----------
    model : BoomModel
    gimbal, wheel : GimbalLoop, WheelLoop
    fmin, fmax : float, optional
        Rate range (Hz); default half the first flexible resonance to ten times the highest.
    points : int
        Log-spaced rates (>= 2).
    method, prewarp, computation_delay, delay
        As :func:`reactionboom.sampled_margins.sampled_design`.
    rigid_damping, libration_damping, min_flexible_damping, min_gain_margin : float
        The requirements (defaults: the tuner's).
    progress : callable, optional
        Called ``progress(done, total)``.

    Returns
    -------
    RateStudy
    """
    check_model(model)
    gimbal, wheel = check_loops(gimbal, wheel)
    check_method(method)
    computation_delay = check_computation_delay(computation_delay)
    if isinstance(points, bool) or not isinstance(points, int) or points < 2:
        raise ParameterError(f"points must be an integer >= 2, got {points!r}")
    flex = sorted((p.value.imag / units.HZ, p.label) for p in model.poles()
                  if p.label.startswith("flexible") and p.value.imag > 0)
    if not flex and (fmin is None or fmax is None):
        raise ParameterError("the model has no flexible mode: give fmin and fmax (Hz)")
    fmin = 0.5 * flex[0][0] if fmin is None else check_finite("fmin", fmin, positive=True)
    fmax = 10.0 * flex[-1][0] if fmax is None else check_finite("fmax", fmax, positive=True)
    if not fmin < fmax:
        raise ParameterError(f"fmin must be below fmax, got {fmin!r} and {fmax!r} Hz")
    check_period(1.0 / fmin)
    check_period(1.0 / fmax)
    req = {"rigid_damping": rigid_damping, "libration_damping": libration_damping,
           "min_flexible_damping": min_flexible_damping, "min_gain_margin": min_gain_margin}
    rates = np.geomspace(fmin, fmax, points)
    out = []
    for k, r in enumerate(rates):
        out.append(_point(model, gimbal, wheel, float(r), method, prewarp, computation_delay, delay, req))
        if progress is not None:
            progress(k + 1, points)
    slowest = None
    if out[-1].meets:
        k = len(out) - 1
        while k > 0 and out[k - 1].meets:
            k -= 1
        slowest = out[k].rate_hz
        if k > 0:
            lo, hi = out[k - 1].rate_hz, out[k].rate_hz
            while hi / lo - 1.0 > RATE_RTOL:
                mid = math.sqrt(lo * hi)
                p = _point(model, gimbal, wheel, mid, method, prewarp, computation_delay, delay, req)
                out.append(p)
                lo, hi = (lo, mid) if p.meets else (mid, hi)
            slowest = hi
    from .margins import margins
    from .tuning import pole_groups

    cont_flex = min((p.damping_ratio for p, g in pole_groups(model, gimbal, wheel) if g == "flexible"),
                    default=math.nan)
    cont_gm = {}
    for lp, gains in (("gimbal", (gimbal.K_B, gimbal.D_B)), ("wheel", (wheel.K_W, wheel.D_W))):
        if any(gains):
            m = margins(model, lp, gimbal=gimbal, wheel=wheel)
            g = min((x.gain_margin for x in m.modes), default=math.inf)
            cont_gm[lp] = None if not math.isfinite(g) else g
    out.sort(key=lambda p: p.rate_hz)
    return RateStudy(tuple(out), slowest, req, cont_flex, cont_gm, tuple(lab for _, lab in flex),
                     tuple(f for f, _ in flex), method, model.n_modes, model.basis)
