"""The wheel-loop tuner :func:`tune_wheel_loop` (see :mod:`reactionboom.tuning`, 'Methods')."""

from __future__ import annotations

import math
import time

import numpy as np
import scipy.optimize

from ..errors import ParameterError, check_finite
from ..loops import DEFAULT_GIMBAL_LOOP, GimbalLoop, RollOff, WheelLoop, check_model
from ..progress import Progress, notify
from ..rigid import rigid_body
from ..statespace import BoomModel
from ..units import HZ
from .defaults import (
    DEFAULT_DISTURBANCE,
    DEFAULT_DISTURBANCE_LEVEL,
    DEFAULT_FIRING,
    DEFAULT_LIBRATION_DAMPING,
    DEFAULT_MIN_FLEXIBLE_DAMPING,
    DEFAULT_MIN_GAIN_MARGIN,
    DEFAULT_ROLLOFF_FACTOR,
    DEFAULT_WHEEL_SPEED_LIMIT,
    DESIGN_MARGIN,
    DISTURBANCES,
    EQUALITY_RTOL,
)
from .design import (
    Designer,
    at_least,
    check_damping,
    check_order,
    least_meeting,
    make_result,
    margin_requirements,
    pole_text,
)
from .family import min_damping
from .result import Requirement, TuningError, TuningResult, format_number


# --- the wheel loop ------------------------------------------------------------------------------------
class _WheelDesign:
    """The wheel tuner's steps (module docstring, 'Methods')."""

    def __init__(self, model, *, gimbal, libration_damping, rolloff_factor, lowpass_order, disturbance,
                 min_gain_margin, min_flexible_damping, wheel_speed_limit=math.inf):
        self.model = model
        self.limit = wheel_speed_limit
        self.omega0 = model.config.orbit.rate
        self.zeta = libration_damping
        self.gm, self.zeta_f = min_gain_margin, min_flexible_damping
        self.rigid = rigid_body(model)  # the rigid-body synthesis: w_l and the gains for a target
        self.w_l = self.rigid.w_l
        self.disturbance = disturbance
        roll = None if rolloff_factor is None else RollOff(lowpass_frequency=rolloff_factor * self.omega0,
                                                           lowpass_order=lowpass_order)
        K_W, D_W = self.rigid.wheel_gains(3.0 * self.omega0 / HZ, 0.7)
        self.wheel0 = WheelLoop(K_W=K_W, D_W=D_W, roll_off=roll)
        self.gimbal = gimbal
        self.designer = Designer(model, gimbal, self.wheel0, wheel_open=False)
        self.family = self.designer.family
        self.p0 = self.family.params(gimbal, self.wheel0)
        self.w_att = self.designer.bandwidth(self.p0, attitude_hint(model, gimbal))

    def point(self, f_d, z_d) -> np.ndarray:
        K_W, D_W = self.rigid.wheel_gains(f_d, z_d)
        p = self.p0.copy()
        p[3], p[4] = K_W, K_W * D_W
        return p

    def libration(self, p) -> float:
        poles = self.designer.poles(p)
        return min_damping(poles, self.designer.bands, "wheel-loop")[0]

    def fit(self, f_d, zeta_target) -> tuple[bool, float, np.ndarray, float]:
        """The least design damping at ``f_d`` that meets ``zeta_target``: ``(ok, z_d, p, achieved)``."""
        cache = {}
        self.designer.anchor = None  # label afresh from the open loop at each design frequency

        def lib(z):
            if z not in cache:
                p = self.point(f_d, z)
                cache[z] = (self.libration(p), p)
            return cache[z]

        goal = zeta_target * (1.0 + DESIGN_MARGIN)
        z = zeta_target
        if lib(z)[0] >= goal:
            lo, hi = None, z
            while z > 0.05:
                z /= 1.2
                if lib(z)[0] < goal:
                    lo = z
                    break
                hi = z
        else:
            lo, hi = z, None
            while z < 5.0:
                z *= 1.2
                if lib(z)[0] >= goal:
                    hi = z
                    break
                lo = z
        if hi is None:
            z_best = max(cache, key=lambda k: cache[k][0])
            return False, z_best, cache[z_best][1], cache[z_best][0]
        if lo is not None:
            hi = least_meeting(lambda x: lib(x)[0], goal, lo, hi, xtol=1e-5 * hi)
        return True, hi, lib(hi)[1], lib(hi)[0]

    def speed(self, p) -> float:
        poles = self.designer.poles(p)
        return self.designer.peak_wheel_speed(p, poles, *self.disturbance)

    def design(self, zeta_target, *, refine=True, points=9):
        """The fit at the rigid-body default frequency (three times the orbital rate) if it keeps within
        the wheel-speed limit; otherwise, over design frequencies, the fit with the least peak wheel speed.
        Returns ``(ok, p, speed)``."""
        f_default = 3.0 * self.omega0 / HZ
        if f_default > 1.05 * self.w_l / HZ:
            ok, _, p, _ = self.fit(f_default, zeta_target)
            if ok:
                v = self.speed(p)
                if v <= self.limit:
                    return ok, p, v
        lo = math.log(1.02 * self.w_l / HZ)  # the least speed lies near w_l: a fast speed loop, all damping
        top = min(self.w_att / 2.0, 12.0 * self.w_l) if np.isfinite(self.w_att) else 12.0 * self.w_l
        hi = math.log(max(top, 1.3 * self.w_l) / HZ)
        results = {}

        def objective(x):
            if x not in results:
                ok, _, p, achieved = self.fit(math.exp(x), zeta_target)
                v = self.speed(p) if ok else math.inf
                results[x] = (ok, p, v, achieved)
            ok, _, v, achieved = results[x]
            return v if ok else 1e30 * (1.0 + zeta_target - achieved)

        grid = np.linspace(lo, hi, points)
        for x in grid:
            objective(float(x))
        if refine:
            best = min(results, key=objective)
            k = int(np.argmin(np.abs(grid - best)))
            a, b = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
            if b > a and results[best][0]:
                scipy.optimize.minimize_scalar(objective, bounds=(a, b), method="bounded",
                                               options={"xatol": 2e-3, "maxiter": 12})
        best = min(results, key=objective)
        ok, p, v, _ = results[best]
        return ok, p, v


def attitude_hint(model: BoomModel, gimbal: GimbalLoop) -> float:
    """Where to look for the attitude bandwidth of a gimbal loop: its rigid-body natural frequency."""
    return rigid_body(model).gimbal_frequency(gimbal.K_B)


def check_disturbance(disturbance, level, firing):
    if disturbance not in DISTURBANCES:
        raise ParameterError(f"disturbance must be one of {', '.join(repr(d) for d in DISTURBANCES)}, "
                             f"got {disturbance!r}")
    level = DEFAULT_DISTURBANCE_LEVEL[disturbance] if level is None else check_finite("disturbance_level", level)
    if level == 0.0:
        raise ParameterError("disturbance_level must be non-zero (N m for a torque, N for a thrust)")
    firing = check_finite("firing", firing, positive=True)
    return disturbance, level, firing


def tune_wheel_loop(model: BoomModel, *, libration_damping: float = DEFAULT_LIBRATION_DAMPING,
                    rolloff_factor: float | None = DEFAULT_ROLLOFF_FACTOR, lowpass_order: int = 2,
                    wheel_speed_limit: float = DEFAULT_WHEEL_SPEED_LIMIT, disturbance: str = DEFAULT_DISTURBANCE,
                    disturbance_level: float | None = None, firing: float = DEFAULT_FIRING,
                    min_gain_margin: float = DEFAULT_MIN_GAIN_MARGIN,
                    min_flexible_damping: float = DEFAULT_MIN_FLEXIBLE_DAMPING,
                    gimbal: GimbalLoop = DEFAULT_GIMBAL_LOOP, diagnose: bool = True,
                    progress: Progress | None = None) -> TuningResult:
    """Tune ``K_W``, ``D_W`` of the wheel loop to requirements, the gimbal loop closed.

    Parameters
    ----------
    model : BoomModel
        With the orbit on (the wheel loop damps the gravity-gradient libration).
    libration_damping : float
        Least damping ratio of the wheel-loop group (the boom libration, the wheel, the angle filter).
    rolloff_factor : float or None
        Corner of the Butterworth low-pass on the root-angle signal, as a multiple of the orbital rate
        (above 2: "well above twice the orbital rate"); ``None`` for no filter.
    lowpass_order : int
        1 or 2.
    wheel_speed_limit : float
        Largest wheel speed (rad/s) allowed in the response to the disturbance.
    disturbance : {"torque", "thrust"}
        A constant torque on the boom (``T_D``, N m) or a station-keeping firing (``F_J``, N, for
        ``firing`` seconds).
    disturbance_level : float, optional
        Its size (default :data:`DEFAULT_DISTURBANCE_LEVEL`).
    firing : float
        Length of a thrust firing (s).
    min_gain_margin, min_flexible_damping : float
        As :func:`tune_gimbal_loop` (the margin is the wheel loop's).
    gimbal : GimbalLoop
        The gimbal loop, closed during the tuning.
    diagnose : bool
        When the wheel-speed limit is broken, also find the largest libration damping it allows.
    progress : callable, optional
        ``progress(done, total, what)`` after each stage (design, measurement, diagnosis;
        :mod:`reactionboom.progress`); ``None`` is silent.

    Returns
    -------
    TuningResult
    """
    t0 = time.perf_counter()
    check_model(model)
    if model.config.orbit.rate == 0.0:
        raise TuningError("the wheel loop damps the gravity-gradient libration; with the orbit off there is none "
                          "(give an orbit rate)")
    if not isinstance(gimbal, GimbalLoop):
        raise TuningError("the wheel loop damps the libration of vehicle and boom held together by the gimbal loop: "
                          f"give a GimbalLoop, got {type(gimbal).__name__}")
    libration_damping = check_damping("libration_damping", libration_damping, upper=1.0)
    if rolloff_factor is not None:
        rolloff_factor = check_finite("rolloff_factor", rolloff_factor)
        if not rolloff_factor > 2.0:
            raise ParameterError(f"rolloff_factor must exceed 2 (the corner is rolled off well above twice the "
                                 f"orbital rate), got {rolloff_factor!r}")
    lowpass_order = check_order(lowpass_order)
    wheel_speed_limit = check_finite("wheel_speed_limit", wheel_speed_limit, positive=True)
    dist = check_disturbance(disturbance, disturbance_level, firing)
    min_gain_margin = check_finite("min_gain_margin", min_gain_margin)
    if not min_gain_margin > 1.0:
        raise ParameterError(f"min_gain_margin must exceed 1 (a factor on the gains), got {min_gain_margin!r}")
    min_flexible_damping = check_damping("min_flexible_damping", min_flexible_damping, upper=1.0)
    design = _WheelDesign(model, gimbal=gimbal, libration_damping=libration_damping, rolloff_factor=rolloff_factor,
                          lowpass_order=lowpass_order, disturbance=dist, min_gain_margin=min_gain_margin,
                          min_flexible_damping=min_flexible_damping, wheel_speed_limit=wheel_speed_limit)
    what = "tune wheel loop"
    notify(progress, 0, 3, what)
    _, p, _ = design.design(libration_damping)
    notify(progress, 1, 3, what)
    ev = design.designer.measure(p, canonical=True, margins=("wheel",), disturbance=dist)
    notify(progress, 2, 3, what)
    gimbal_out, wheel = design.family.loops(p)
    reqs = wheel_requirements(ev, model.config.orbit.rate, libration_damping, rolloff_factor, wheel_speed_limit,
                               dist, min_gain_margin, min_flexible_damping, wheel)
    reason = ""
    if not all(r.met for r in reqs):
        reason = _wheel_reason(design, ev, reqs, wheel_speed_limit, dist, diagnose)
    notify(progress, 3, 3, what)
    method = ("rigid-body synthesis, then the design damping solved on the full flexible model for the libration "
              "damping at three times the orbital rate (or, if the wheel-speed limit is broken there, at the design "
              "frequency of least peak wheel speed)")
    return make_result("wheel", model, gimbal_out, wheel, ev, reqs, reason, method, time.perf_counter() - t0)


def _disturbance_text(dist) -> str:
    kind, level, firing = dist
    return f"a {level:g} N*m torque on the boom" if kind == "torque" else f"a {level:g} N thrust for {firing:g} s"


def wheel_requirements(ev, omega0, zeta_l, factor, limit, dist, gm, zeta_f, wheel) -> list:
    reqs = [at_least("libration_damping", "least damping ratio of the wheel-loop poles (boom libration, wheel, "
                      "angle filter)", zeta_l, ev.libration, "", pole_text(ev.poles, ev.labels, ev.libration_at))]
    if factor is not None:
        achieved = wheel.roll_off.lowpass_frequency / omega0
        reqs.append(Requirement("rolloff_factor", "wheel-loop roll-off corner / orbital rate", "==", factor, achieved,
                                "", abs(achieved / factor - 1) <= EQUALITY_RTOL))
    reqs.append(Requirement("wheel_speed_limit", f"peak wheel speed after {_disturbance_text(dist)}", "<=", limit,
                            ev.wheel_speed, "rad/s", bool(ev.wheel_speed <= limit)))
    reqs += margin_requirements(ev, gm, zeta_f, ("wheel",))
    return reqs


def _wheel_reason(design: _WheelDesign, ev, reqs, limit, dist, diagnose) -> str:
    parts = []
    for r in reqs:
        if r.met:
            continue
        if r.name == "libration_damping":
            parts.append(f"the libration damping {r.required:g} is out of reach (best {format_number(r.achieved)}, "
                         f"{r.detail})")
        elif r.name == "wheel_speed_limit":
            text = (f"the peak wheel speed {format_number(r.achieved)} rad/s exceeds the {limit:g} rad/s limit after "
                    f"{_disturbance_text(dist)}")
            if diagnose:
                best = _largest_damping_within(design, limit)
                text += (f"; within the limit the libration damping can reach at most {best:.3g}" if best is not None
                         else "; no libration damping down to 0.05 keeps within the limit")
                if dist[0] == "torque":
                    text += (" (the torque tilts the craft against the weak gravity-gradient stiffness, and the "
                             "wheel loop holds the wheel at the root angle over D_W: more damping means a smaller "
                             "D_W, a faster wheel)")
            parts.append(text)
        elif r.name.startswith("min_gain_margin"):
            parts.append(f"the wheel loop's flexible gain margin {r.required:g} is not met: "
                         f"{format_number(r.achieved)} "
                         f"({r.detail}); lower rolloff_factor")
        elif r.name == "min_flexible_damping":
            parts.append(f"the flexible damping {r.required:g} is not met: {format_number(r.achieved)} ({r.detail})")
        elif r.name == "stability":
            parts.append(f"the closed loop is unstable ({r.detail})")
    return "; ".join(parts)


def _largest_damping_within(design: _WheelDesign, limit) -> float | None:
    def speed(z):
        ok, _, v = design.design(z, refine=False, points=5)
        return v if ok else math.inf

    lo, hi = None, design.zeta
    z = design.zeta
    for _ in range(8):
        z /= 1.5
        if z < 0.05:
            break
        if speed(z) <= limit:
            lo = z
            break
        hi = z
    if lo is None:
        return None
    while hi / lo > 1.02:
        mid = math.sqrt(lo * hi)
        if speed(mid) <= limit:
            lo = mid
        else:
            hi = mid
    return lo


