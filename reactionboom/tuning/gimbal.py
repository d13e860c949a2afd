"""The gimbal-loop tuner :func:`tune_gimbal_loop` (see :mod:`reactionboom.tuning`, 'Methods')."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from ..errors import ParameterError, check_finite
from ..loops import (
    DEFAULT_PADE_ORDER,
    DEFAULT_WHEEL_LOOP,
    GimbalLoop,
    RollOff,
    WheelLoop,
    check_model,
)
from ..progress import Progress, notify
from ..rigid import rigid_body
from ..statespace import BoomModel
from ..units import HZ
from .defaults import (
    CORNER_SEPARATION,
    DEFAULT_BANDWIDTH_HZ,
    DEFAULT_DELAY,
    DEFAULT_MIN_FLEXIBLE_DAMPING,
    DEFAULT_MIN_GAIN_MARGIN,
    DEFAULT_RIGID_DAMPING,
    DESIGN_MARGIN,
    EQUALITY_RTOL,
)
from .design import (
    Designer,
    Evaluation,
    at_least,
    check_damping,
    check_order,
    least_meeting,
    make_result,
    margin_requirements,
    pole_text,
)
from .family import min_damping
from .result import Requirement, TuningResult, format_number


def _slack(achieved, required):
    """Relative slack of an ``achieved >= required`` bound (negative when broken)."""
    if not np.isfinite(achieved):
        return 10.0 if achieved > 0 else -10.0
    return min((achieved - required) / abs(required), 10.0)


@dataclass
class _Fit:
    """An attitude fit at one roll-off corner."""

    ok: bool
    p: np.ndarray
    f_d: float
    z_d: float
    bandwidth: float
    rigid: float
    note: str = ""


class _GimbalDesign:
    """The gimbal tuner's steps (module docstring, 'Methods')."""

    def __init__(self, model, *, w_bw, rigid_damping, delay, pade_order, roll_off, lowpass_order, wheel,
                 min_gain_margin, min_flexible_damping):
        self.model = model
        self.w_bw = w_bw
        self.zeta = rigid_damping
        self.gm, self.zeta_f = min_gain_margin, min_flexible_damping
        self.place = roll_off == "place"
        self.w_flex = float(model.resonances().flexible[0])
        if self.place:
            roll = RollOff(lowpass_frequency=min(5.0 * w_bw, 0.5 * self.w_flex), lowpass_order=lowpass_order)
        else:
            roll = roll_off
        self.rigid = rigid_body(model)  # the rigid-body synthesis: gains for a (frequency, damping) target
        K_B, D_B = self.rigid.gimbal_gains(w_bw / HZ, rigid_damping)
        self.gimbal0 = GimbalLoop(K_B=K_B, D_B=D_B, delay=delay, pade_order=pade_order, roll_off=roll)
        self.wheel_open = wheel is None
        self.wheel = WheelLoop(K_W=0.0, D_W=0.0) if wheel is None else wheel
        self.designer = Designer(model, self.gimbal0, self.wheel, wheel_open=self.wheel_open)
        self.family = self.designer.family
        self.p0 = self.family.params(self.gimbal0, self.wheel)
        self.evaluations = 0

    def point(self, f_d, z_d, w_c=None) -> np.ndarray:
        K_B, D_B = self.rigid.gimbal_gains(f_d, z_d)
        p = self.p0.copy()
        p[0], p[1] = K_B, D_B
        if w_c is not None:
            p[2] = w_c
        return p

    def solve_frequency(self, z_d, w_c, f_guess, w_target):
        """``f_d`` giving the bandwidth ``w_target`` (secant in log-log); ``(f_d, bandwidth)``."""
        def bw(f):
            self.evaluations += 1
            return self.designer.bandwidth(self.point(f, z_d, w_c), w_target)

        f_lo, f_hi = w_target / HZ / 20.0, 20.0 * w_target / HZ  # the rigid-body map is off by far less

        def clip(f):
            return min(max(f, f_lo), f_hi)

        f0, b0 = f_guess, bw(f_guess)
        if not np.isfinite(b0):
            return f0, b0
        f1 = clip(f0 * w_target / b0)
        b1 = bw(f1)
        for _ in range(12):
            if not np.isfinite(b1):
                return f1, b1
            if abs(b1 / w_target - 1.0) < 1e-6:
                break
            slope = (math.log(b1) - math.log(b0)) / (math.log(f1) - math.log(f0)) if f1 != f0 else 1.0
            if not slope > 0.05:
                slope = 1.0
            f0, b0 = f1, b1
            f1 = clip(math.exp(math.log(f1) + (math.log(w_target) - math.log(b1)) / slope))
            if f1 == f0:
                break
            b1 = bw(f1)
        return f1, b1

    def fit(self, w_c, w_target) -> _Fit:
        """The least design damping ``zeta_d`` (and its ``f_d``) that meets the rigid damping at the
        bandwidth ``w_target`` with the corner ``w_c``."""
        cache = {}
        guess = [w_target / HZ]
        self.designer.anchor = None  # label afresh from the open loop at each corner

        def rigid_at(z_d):
            if z_d in cache:
                return cache[z_d]
            f_d, b = self.solve_frequency(z_d, w_c, guess[0], w_target)
            if np.isfinite(b):
                guess[0] = f_d
            p = self.point(f_d, z_d, w_c)
            poles = self.designer.poles(p)
            r, _ = min_damping(poles, self.designer.bands, "attitude")
            cache[z_d] = (r, f_d, b, p)
            return cache[z_d]

        goal = self.zeta * (1.0 + DESIGN_MARGIN)
        # the attitude damping is not monotonic in zeta_d (the filter's pair and the rigid pair trade
        # places; it may be met only in a narrow window): a grid, its maximum refined by bounded Brent,
        # then the least zeta_d meeting the requirement, bisected below the first grid point that does
        grid = self.zeta * np.geomspace(0.1, 3.0, 13)
        values = []
        for z in grid:  # up to the first grid point that meets it
            values.append(rigid_at(float(z))[0])
            if values[-1] >= goal:
                break
        k = int(np.argmax(values))
        a, b = float(grid[max(k - 1, 0)]), float(grid[min(k + 1, len(grid) - 1)])
        if values[k] < goal and b > a:
            scipy.optimize.minimize_scalar(lambda x: -rigid_at(math.exp(x))[0], bounds=(math.log(a), math.log(b)),
                                           method="bounded", options={"xatol": 1e-3, "maxiter": 16})
        meets = sorted(z for z in cache if cache[z][0] >= goal)
        if not meets:  # the rigid damping is out of reach at this corner: the best try
            z_best = max(cache, key=lambda z: cache[z][0])
            r, f_d, b, p = cache[z_best]
            return _Fit(False, p, f_d, z_best, b, r, "rigid damping out of reach")
        hi = meets[0]
        below = [z for z in cache if z < hi and cache[z][0] < goal]
        if below:
            lo = max(below)
            hi = least_meeting(lambda x: rigid_at(x)[0], goal, lo, hi, xtol=1e-5 * hi)
        r, f_d, b, p = rigid_at(hi)
        return _Fit(bool(np.isfinite(b) and abs(b / w_target - 1) < EQUALITY_RTOL / 10), p, f_d, hi, b, r)

    def score(self, fit: _Fit) -> tuple[float, Evaluation]:
        """Worst relative slack of the flexible requirements (and stability) of a fit."""
        ev = self.designer.measure(fit.p, margins=("gimbal",), coarse=True)
        gm = min((m.margin for m in ev.margins), default=math.inf)
        s = min(_slack(gm, self.gm), _slack(ev.flexible, self.zeta_f), _slack(-ev.stable, 1e-9))
        if not fit.ok:
            s = -20.0 + _slack(fit.rigid, self.zeta)
        return s, ev

    def place_corner(self, w_target, *, refine=True, points=7) -> tuple[_Fit, float]:
        lo, hi = math.log(CORNER_SEPARATION * w_target), math.log(max(self.w_flex, 1.5 * CORNER_SEPARATION * w_target))
        grid = np.linspace(lo, hi, points)
        results = {}

        def objective(x):
            if x not in results:
                fit = self.fit(math.exp(x), w_target)
                results[x] = (self.score(fit)[0], fit)
            return -results[x][0]

        for x in grid:
            objective(float(x))
        best = max(results, key=lambda k: results[k][0])
        if refine:
            k = int(np.argmin(np.abs(grid - best)))
            a, b = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
            if b > a:
                scipy.optimize.minimize_scalar(objective, bounds=(a, b), method="bounded",
                                               options={"xatol": 2e-3, "maxiter": 12})
            best = max(results, key=lambda k: results[k][0])
        return results[best][1], results[best][0]

    def design(self, w_target, *, refine=True, points=7) -> _Fit:
        if self.place:
            fit, _ = self.place_corner(w_target, refine=refine, points=points)
            return fit
        return self.fit(None if not self.family.has_corner[0] else self.p0[2], w_target)

    def feasible(self, w_target) -> bool:
        """Whether the design at this bandwidth meets the rigid and flexible requirements."""
        fit = self.design(w_target)
        return fit.ok and self.score(fit)[0] >= 0.0


def _check_roll_off(roll_off, name="roll_off"):
    if roll_off is None or roll_off == "none":
        return None
    if roll_off == "place" or isinstance(roll_off, RollOff):
        return roll_off
    raise ParameterError(f"{name} must be 'place', a RollOff or None, got {roll_off!r}")


def _check_other_loop(loop, cls, name):
    if loop is not None and not isinstance(loop, cls):
        raise ParameterError(f"{name} must be a {cls.__name__} or None, got {type(loop).__name__}")
    return loop


def _second_order_settling(zeta: float) -> float:
    """``omega_n t_s`` of the 2 % settling of a second-order step (envelope), and the ratio of its -3 dB
    bandwidth to ``omega_n``: used only for the first guess of a settling-time design."""
    z = min(zeta, 0.99)
    return -math.log(0.02 * math.sqrt(1 - z * z)) / z


def _bandwidth_ratio(zeta: float) -> float:
    z2 = min(zeta, 1.5) ** 2
    return math.sqrt(1 - 2 * z2 + math.sqrt(4 * z2 * z2 - 4 * z2 + 2))


def tune_gimbal_loop(model: BoomModel, *, bandwidth_hz: float | None = None, settling_time: float | None = None,
                     rigid_damping: float = DEFAULT_RIGID_DAMPING, delay: float = DEFAULT_DELAY,
                     min_gain_margin: float = DEFAULT_MIN_GAIN_MARGIN,
                     min_flexible_damping: float = DEFAULT_MIN_FLEXIBLE_DAMPING, roll_off="place",
                     lowpass_order: int = 2, pade_order: int = DEFAULT_PADE_ORDER,
                     wheel: WheelLoop | None = DEFAULT_WHEEL_LOOP, diagnose: bool = True,
                     progress: Progress | None = None) -> TuningResult:
    """Tune ``K_B``, ``D_B`` (and the rate roll-off's corner) of the gimbal loop to requirements.

    Parameters
    ----------
    model : BoomModel
    bandwidth_hz : float, optional
        Closed-loop attitude bandwidth (Hz; -3 dB of ``theta / theta_c``).  Default
        :data:`DEFAULT_BANDWIDTH_HZ` unless ``settling_time`` is given.
    settling_time : float, optional
        2 % settling time of the attitude after a command step (s), instead of a bandwidth.
    rigid_damping : float
        Least damping ratio of the attitude poles.
    delay : float
        Rate pick-off delay (s), in the loop as a Pade approximation of ``pade_order``.
    min_gain_margin : float
        Least gain margin at every flexible resonance (a factor, > 1).
    min_flexible_damping : float
        Least damping ratio of every flexible mode.
    roll_off : "place", RollOff or None
        ``"place"``: a Butterworth low-pass of ``lowpass_order`` on the rate path, its corner tuned; a
        :class:`~reactionboom.loops.RollOff`: kept as given; ``None``: no filter.
    wheel : WheelLoop or None
        The wheel loop, closed during the tuning (``None``: open).
    diagnose : bool
        When infeasible, also search the highest bandwidth that meets the other requirements.
    progress : callable, optional
        ``progress(done, total, what)`` after each stage (design, settling-time correction, measurement,
        diagnosis; :mod:`reactionboom.progress`); ``None`` is silent.

    Returns
    -------
    TuningResult
        ``result.loop`` the GimbalLoop; ``result.feasible`` and ``result.reason``.

    Examples
    --------
    >>> import reactionboom as rb
    >>> result = tune_gimbal_loop(rb.BoomModel(rb.nominal(), n_modes=4))
    >>> result.feasible, round(result.requirement("bandwidth_hz").achieved, 6)
    (True, 0.0002)
    """
    t0 = time.perf_counter()
    check_model(model)
    if bandwidth_hz is not None and settling_time is not None:
        raise ParameterError("give bandwidth_hz or settling_time, not both")
    rigid_damping = check_damping("rigid_damping", rigid_damping, upper=1.0)
    delay = check_finite("delay", delay, nonnegative=True)
    min_gain_margin = check_finite("min_gain_margin", min_gain_margin)
    if not min_gain_margin > 1.0:
        raise ParameterError(f"min_gain_margin must exceed 1 (a factor on the gains), got {min_gain_margin!r}")
    min_flexible_damping = check_damping("min_flexible_damping", min_flexible_damping, upper=1.0)
    roll_off = _check_roll_off(roll_off)
    lowpass_order = check_order(lowpass_order)
    wheel = _check_other_loop(wheel, WheelLoop, "wheel")
    if settling_time is not None:
        settling_time = check_finite("settling_time", settling_time, positive=True)
        zeta = rigid_damping
        w_bw = _second_order_settling(zeta) / settling_time * _bandwidth_ratio(zeta)
    else:
        f = DEFAULT_BANDWIDTH_HZ if bandwidth_hz is None else check_finite("bandwidth_hz", bandwidth_hz, positive=True)
        w_bw = HZ * f
    design = _GimbalDesign(model, w_bw=w_bw, rigid_damping=rigid_damping, delay=delay, pade_order=pade_order,
                           roll_off=roll_off, lowpass_order=lowpass_order, wheel=wheel,
                           min_gain_margin=min_gain_margin, min_flexible_damping=min_flexible_damping)
    stages, what = 3 + (settling_time is not None), "tune gimbal loop"
    notify(progress, 0, stages, what)
    fit = design.design(w_bw)
    notify(progress, 1, stages, what)
    if settling_time is not None:
        fit, w_bw = _correct_settling(design, fit, w_bw, settling_time)
        notify(progress, 2, stages, what)
    ev = design.designer.measure(fit.p, w_hint=w_bw, canonical=True, margins=("gimbal",),
                                 settling=settling_time is not None)
    notify(progress, stages - 1, stages, what)
    gimbal, wheel_out = design.family.loops(fit.p)
    reqs = gimbal_requirements(ev, w_bw if settling_time is None else None, settling_time, rigid_damping, delay,
                                min_gain_margin, min_flexible_damping, gimbal)
    reason = ""
    if not all(r.met for r in reqs):
        reason = _gimbal_reason(design, ev, reqs, w_bw, delay, diagnose and settling_time is None, settling_time)
    notify(progress, stages, stages, what)
    method = ("rigid-body synthesis, then K_B, D_B refined on the full flexible model for the bandwidth and the "
              "rigid damping" + (", the roll-off corner placed for the largest flexible slack" if design.place else ""))
    return make_result("gimbal", model, gimbal, None if wheel is None else wheel_out, ev, reqs, reason, method,
                   time.perf_counter() - t0)


def _correct_settling(design: _GimbalDesign, fit: _Fit, w_bw: float, target: float):
    """The bandwidth target whose full design (corner placed afresh) gives the attitude poles' settling
    time ``target``: secant iteration in log-log from the second-order estimate, bisection once a
    bracket is known; returns the design with the settling time nearest below ``target`` (or the
    nearest at all when none is below)."""
    def settle(w, f=None):
        if f is None:  # one fit per trial: the corner at the separation rule (or the kept corner)
            w_c = CORNER_SEPARATION * w if design.place else (design.p0[2] if design.family.has_corner[0] else None)
            f = design.fit(w_c, w)
        poles = design.designer.poles(f.p)
        t = design.designer.envelope_settling_time(f.p, poles) if f.ok else math.inf
        return t, f

    tries = {w_bw: settle(w_bw, fit)}
    w0, w1 = w_bw, None
    t0 = tries[w0][0]
    w1 = w0 * t0 / target if np.isfinite(t0) else w0 * 1.2
    for _ in range(8):
        if w1 not in tries:
            tries[w1] = settle(w1)
        t1 = tries[w1][0]
        if np.isfinite(t1) and abs(t1 / target - 1.0) < 0.01:
            break
        below = [w for w, (t, _) in tries.items() if t <= target]
        above = [w for w, (t, _) in tries.items() if t > target]
        if below and above and np.isfinite(t0) and np.isfinite(t1):
            lo, hi = max(below, key=lambda w: tries[w][0]), min(above, key=lambda w: tries[w][0])
            w_next = math.sqrt(lo * hi)
        elif np.isfinite(t0) and np.isfinite(t1) and w1 != w0 and t1 != t0:
            slope = (math.log(t1) - math.log(t0)) / (math.log(w1) - math.log(w0))
            w_next = math.exp(math.log(w1) + (math.log(target) - math.log(t1)) / (slope if slope < -0.05 else -1.0))
        else:
            w_next = w1 * (1.2 if not np.isfinite(t1) else t1 / target)
        w0, t0, w1 = w1, t1, w_next
    below = [w for w, (t, _) in tries.items() if t <= target]
    w_best = max(below, key=lambda w: tries[w][0]) if below else min(tries, key=lambda w: tries[w][0])
    full = design.design(w_best)  # the corner placed properly at the bandwidth found
    t_full = settle(w_best, full)[0]
    if t_full <= max(target, tries[w_best][0]):
        return full, w_best
    return tries[w_best][1], w_best


def gimbal_requirements(ev: Evaluation, w_bw, settling_time, rigid_damping, delay, gm, zeta_f, gimbal):
    reqs = []
    if w_bw is not None:
        ach = ev.bandwidth / HZ
        reqs.append(Requirement("bandwidth_hz", "attitude bandwidth (-3 dB of theta/theta_c)", "==", w_bw / HZ, ach,
                                "Hz", bool(np.isfinite(ach) and abs(ach / (w_bw / HZ) - 1) <= EQUALITY_RTOL)))
    if settling_time is not None:
        reqs.append(Requirement("settling_time", "2 % envelope settling time of the attitude poles", "<=",
                                settling_time, ev.settling, "s",
                                bool(ev.settling <= settling_time * (1 + EQUALITY_RTOL)),
                                "the simulated theta step is within 2 % after "
                                f"{format_number(ev.settling_simulated)} s"))
    reqs.append(at_least("rigid_damping", "least damping ratio of the attitude poles", rigid_damping, ev.rigid, "",
                          pole_text(ev.poles, ev.labels, ev.rigid_at)))
    reqs.append(Requirement("delay", "rate pick-off delay designed for", "==", delay, gimbal.delay, "s",
                            gimbal.delay == delay))
    reqs += margin_requirements(ev, gm, zeta_f, ("gimbal",))
    return reqs


def _gimbal_reason(design: _GimbalDesign, ev: Evaluation, reqs, w_bw, delay, diagnose, settling_time=None) -> str:
    model = design.model
    f_anti = float(model.antiresonances().flexible[0]) / HZ
    f_res = design.w_flex / HZ
    failed = [r for r in reqs if not r.met]
    asked = (f"bandwidth {w_bw / HZ:.4g} Hz" if settling_time is None else
             f"settling time {settling_time:.4g} s (bandwidth {w_bw / HZ:.4g} Hz)")
    head = f"{asked} requested with a {delay:g} s rate pick-off delay: not feasible"
    if diagnose:
        limit = _feasible_bandwidths(design, w_bw)
        if limit is None:
            head += (f". No attitude bandwidth from {w_bw / HZ / 256:.3g} to {256 * w_bw / HZ:.3g} Hz meets the "
                     "other requirements")
        else:
            lo, hi = limit
            other = ", ".join(f"{r.description.replace('least ', '')} {r.relation} {format_number(r.required)}"
                              for r in reqs if r.name in ("rigid_damping", "min_gain_margin", "min_flexible_damping"))
            down = hi < w_bw  # (lo, hi) brackets the edge: feasible below it (down) or above it (up)
            which = "highest" if down else "lowest"
            edge, beyond = (lo, hi) if down else (hi, lo)
            limit = _limiting(design, beyond)
            head += (f". The {which} attitude bandwidth meeting the other requirements ({other}) is "
                     f"{edge / HZ:.4g} Hz" + (f", limited by {limit}" if limit else ""))
    head += (f" (first flexible antiresonance {f_anti:.4g} Hz, first flexible resonance {f_res:.4g} Hz)")
    parts = []
    for r in failed:
        if r.name == "bandwidth_hz":
            parts.append(f"bandwidth {format_number(r.achieved)} Hz")
        elif r.name == "settling_time":
            parts.append(f"settling time {format_number(r.achieved)} s")
        elif r.name == "rigid_damping":
            parts.append(f"rigid damping {format_number(r.achieved)} < {r.required:g} ({r.detail})")
        elif r.name.startswith("min_gain_margin"):
            parts.append(f"flexible gain margin {format_number(r.achieved)} < {r.required:g} ({r.detail})")
        elif r.name == "min_flexible_damping":
            parts.append(f"flexible damping {format_number(r.achieved)} < {r.required:g} ({r.detail})")
        elif r.name == "stability":
            parts.append(f"unstable: {r.detail} has Re(s)/|s| = {r.achieved:.3g}")
    return head + ". The best design at the requested bandwidth gives: " + "; ".join(parts) + "."


def _limiting(design: _GimbalDesign, w: float) -> str:
    """Which requirement fails first just beyond the feasible edge, at bandwidth ``w``."""
    fit = design.design(w)
    if not fit.ok:
        return f"the rigid damping ({format_number(fit.rigid)} at {w / HZ:.4g} Hz)"
    ev = design.designer.measure(fit.p, margins=("gimbal",), coarse=True)
    worst = min(ev.margins, key=lambda m: m.margin, default=None)
    slacks = {"gm": _slack(worst.margin if worst else math.inf, design.gm),
              "zf": _slack(ev.flexible, design.zeta_f)}
    if slacks["gm"] <= slacks["zf"] and worst is not None:
        return (f"the gain margin at {worst.label} ({worst.natural_frequency_hz:.4g} Hz): "
                f"{format_number(worst.margin)} at {w / HZ:.4g} Hz")
    return f"the flexible damping ({pole_text(ev.poles, ev.labels, ev.flexible_at)}): {format_number(ev.flexible)}"


def _feasible_bandwidths(design: _GimbalDesign, w_bw: float):
    """``(lo, hi)`` (rad/s) bracketing the edge of the feasible bandwidths nearest ``w_bw`` (infeasible),
    bisected geometrically to 3 %; ``None`` when no bandwidth within a factor 256 is feasible.  The scan
    goes toward the default bandwidth and tries it first when it lies on the way."""
    w_def = HZ * DEFAULT_BANDWIDTH_HZ
    down = w_bw > w_def
    step = 0.5 if down else 2.0
    candidates = [w_bw * step**k for k in range(1, 9)]
    if (w_def < w_bw) if down else (w_def > w_bw):
        candidates.insert(0, w_def)
    good = next((w for w in candidates if design.feasible(w)), None)
    if good is None:
        return None
    bad = w_bw
    if down:  # the nearest infeasible bandwidth above the feasible one
        bad = min([w for w in candidates if w > good] + [w_bw])
    else:
        bad = max([w for w in candidates if w < good] + [w_bw])
    while max(good, bad) / min(good, bad) > 1.03:
        mid = math.sqrt(good * bad)
        if design.feasible(mid):
            good = mid
        else:
            bad = mid
    return (good, bad) if down else (bad, good)


