"""Both loops together: :func:`tune_loops`, block coordinate descent (see :mod:`reactionboom.tuning`)."""

from __future__ import annotations

import time

from ..errors import ParameterError, check_finite
from ..loops import GimbalLoop, RollOff, WheelLoop, check_loops, check_model, rigid_body_wheel_gains
from ..progress import Progress, notify
from ..statespace import BoomModel
from ..units import HZ
from .defaults import (
    DEFAULT_DELAY,
    DEFAULT_DISTURBANCE,
    DEFAULT_FIRING,
    DEFAULT_LIBRATION_DAMPING,
    DEFAULT_MIN_FLEXIBLE_DAMPING,
    DEFAULT_MIN_GAIN_MARGIN,
    DEFAULT_RIGID_DAMPING,
    DEFAULT_ROLLOFF_FACTOR,
    DEFAULT_WHEEL_SPEED_LIMIT,
    MAX_SWEEPS,
)
from .design import Designer, make_result, margin_requirements
from .gimbal import gimbal_requirements, tune_gimbal_loop
from .result import TuningError, TuningResult, format_number
from .wheel import attitude_hint, check_disturbance, tune_wheel_loop, wheel_requirements

# --- both loops ---------------------------------------------------------------------------------------
_GIMBAL_KEYS = ("bandwidth_hz", "settling_time", "rigid_damping", "delay", "roll_off", "pade_order")
_WHEEL_KEYS = ("libration_damping", "rolloff_factor", "wheel_speed_limit", "disturbance", "disturbance_level",
               "firing")
_SHARED_KEYS = ("min_gain_margin", "min_flexible_damping", "lowpass_order", "diagnose")


def tune_loops(model: BoomModel, *, progress: Progress | None = None, **requirements) -> TuningResult:
    """Tune both loops together: block coordinate descent (module docstring).

    Takes every keyword of :func:`tune_gimbal_loop` and :func:`tune_wheel_loop` except the fixed other
    loop (``wheel``, ``gimbal``); ``min_gain_margin`` and ``min_flexible_damping`` apply to both.  The
    first gimbal design closes the wheel loop with its rigid-body design (three times the orbital
    rate, damping 0.7, the requested roll-off).

    ``progress(done, total, what)`` (:mod:`reactionboom.progress`), if given, is called after each loop's
    tuning in each sweep and after the final measurement: ``total`` is ``2 MAX_SWEEPS + 1``, and ``done``
    jumps to the last step when the sweeps converge early.
    """
    t0 = time.perf_counter()
    check_model(model)
    unknown = sorted(set(requirements) - set(_GIMBAL_KEYS + _WHEEL_KEYS + _SHARED_KEYS))
    if unknown:
        raise ParameterError(f"unknown requirement(s) {', '.join(unknown)}; accepted: "
                             f"{', '.join(_GIMBAL_KEYS + _WHEEL_KEYS + _SHARED_KEYS)}")
    if model.config.orbit.rate == 0.0:
        raise TuningError("tune_loops needs the orbit on (the wheel loop damps the libration); "
                          "tune the gimbal loop alone with the orbit off")
    g_req = {k: v for k, v in requirements.items() if k in _GIMBAL_KEYS + _SHARED_KEYS}
    w_req = {k: v for k, v in requirements.items() if k in _WHEEL_KEYS + _SHARED_KEYS}
    factor = w_req.get("rolloff_factor", DEFAULT_ROLLOFF_FACTOR)
    order = w_req.get("lowpass_order", 2)
    K_W, D_W = rigid_body_wheel_gains(model, 3.0 * model.config.orbit.rate / HZ, 0.7)
    wheel = WheelLoop(K_W=K_W, D_W=D_W, roll_off=None if factor is None else
                      RollOff(lowpass_frequency=factor * model.config.orbit.rate, lowpass_order=order))
    g_res = w_res = None
    history = []
    steps, what = 2 * MAX_SWEEPS + 1, "tune both loops"
    notify(progress, 0, steps, what)
    for sweep in range(1, MAX_SWEEPS + 1):
        g_res = tune_gimbal_loop(model, wheel=wheel, **{**g_req, "diagnose": False})
        notify(progress, 2 * sweep - 1, steps, what)
        w_res = tune_wheel_loop(model, gimbal=g_res.gimbal, **{**w_req, "diagnose": False})
        notify(progress, 2 * sweep, steps, what)
        new = (g_res.gimbal.K_B, g_res.gimbal.D_B, w_res.wheel.K_W, w_res.wheel.D_W)
        history.append(new)
        wheel = w_res.wheel
        if g_req.get("roll_off", "place") == "place":
            g_req["roll_off"] = g_res.gimbal.roll_off  # placed once, kept after
        if sweep > 1 and max(abs(a / b - 1) for a, b in zip(new, history[-2], strict=True)) < 1e-4:
            break
    gimbal = g_res.gimbal
    target = g_res.requirement("bandwidth_hz").required if any(r.name == "bandwidth_hz" for r in g_res.requirements) \
        else None
    ev, reqs = measure_pair(model, gimbal, wheel, requirements, bandwidth_hz=target, rolloff_factor=factor)
    notify(progress, steps, steps, what)
    reason = "; ".join(part for part in (g_res.reason, w_res.reason) if part)
    if not all(r.met for r in reqs) and not reason:
        reason = "; ".join(f"{r.description}: {format_number(r.achieved)} against {r.relation} "
                           f"{format_number(r.required)}"
                           for r in reqs if not r.met)
    method = (f"block coordinate descent, {len(history)} sweep(s): the gimbal loop tuned with the wheel loop closed, "
              "then the wheel loop with that gimbal loop")
    return make_result("both", model, gimbal, wheel, ev, reqs, reason, method, time.perf_counter() - t0)


def measure_pair(model: BoomModel, gimbal: GimbalLoop, wheel: WheelLoop, requirements: dict, *,
                 bandwidth_hz: float | None, rolloff_factor=DEFAULT_ROLLOFF_FACTOR):
    """``(Evaluation, [Requirement])`` of both loops closed together, every requirement of both tuners.

    ``bandwidth_hz``: the bandwidth required (``None``: the achieved one, so that requirement is met);
    ``rolloff_factor``: the wheel roll-off corner required (``None``: not checked).
    """
    g_req = {k: v for k, v in requirements.items() if k in _GIMBAL_KEYS + _SHARED_KEYS}
    w_req = {k: v for k, v in requirements.items() if k in _WHEEL_KEYS + _SHARED_KEYS}
    designer = Designer(model, gimbal, wheel, wheel_open=False)
    p = designer.family.params(gimbal, wheel)
    target = designer.bandwidth(p, attitude_hint(model, gimbal)) / HZ if bandwidth_hz is None else bandwidth_hz
    dist = check_disturbance(w_req.get("disturbance", DEFAULT_DISTURBANCE), w_req.get("disturbance_level"),
                              w_req.get("firing", DEFAULT_FIRING))
    settle = g_req.get("settling_time") is not None
    ev = designer.measure(p, w_hint=HZ * target, canonical=True, margins=("gimbal", "wheel"),
                          settling=settle, disturbance=dist)
    gm = requirements.get("min_gain_margin", DEFAULT_MIN_GAIN_MARGIN)
    zf = requirements.get("min_flexible_damping", DEFAULT_MIN_FLEXIBLE_DAMPING)
    shared = ("min_flexible_damping", "stability")
    reqs = gimbal_requirements(ev, None if settle else HZ * target, g_req.get("settling_time"),
                                g_req.get("rigid_damping", DEFAULT_RIGID_DAMPING), g_req.get("delay", DEFAULT_DELAY),
                                gm, zf, gimbal)
    reqs = [r for r in reqs if not r.name.startswith("min_gain_margin") and r.name not in shared]
    reqs += [r for r in wheel_requirements(ev, model.config.orbit.rate,
                                            w_req.get("libration_damping", DEFAULT_LIBRATION_DAMPING),
                                            rolloff_factor, w_req.get("wheel_speed_limit", DEFAULT_WHEEL_SPEED_LIMIT),
                                            dist, gm, zf, wheel)
             if not r.name.startswith("min_gain_margin") and r.name not in shared]
    reqs += margin_requirements(ev, gm, zf, ("gimbal", "wheel"))
    return ev, reqs


def evaluate_loops(model: BoomModel, gimbal: GimbalLoop, wheel: WheelLoop, **requirements) -> TuningResult:
    """Measure a given pair of loops against every requirement of :func:`tune_loops` (nothing tuned).

    The same measurement as the last step of :func:`tune_loops` (both loops closed together), on any model:
    the requirements are the tuners' keywords (``bandwidth_hz``, ``rigid_damping``, ``libration_damping``,
    ``min_gain_margin``, ``min_flexible_damping``, ``wheel_speed_limit``, ``disturbance``, ...); without
    ``bandwidth_hz`` the achieved bandwidth is reported (and met); ``delay`` defaults to the gimbal loop's
    own delay and the wheel roll-off corner is checked only when ``rolloff_factor`` is given.
    ``result.tuned`` is ``"none"``.

    Examples
    --------
    >>> import reactionboom as rb
    >>> from reactionboom.loops import DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP
    >>> r = evaluate_loops(rb.BoomModel(rb.nominal(), n_modes=4), DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP)
    >>> r.tuned, r.requirement("stability").met
    ('none', True)
    """
    t0 = time.perf_counter()
    check_model(model)
    if gimbal is None or wheel is None:
        raise ParameterError("evaluate_loops measures both loops closed: give a GimbalLoop and a WheelLoop")
    gimbal, wheel = check_loops(gimbal, wheel)
    unknown = sorted(set(requirements) - set(_GIMBAL_KEYS + _WHEEL_KEYS + _SHARED_KEYS) - {"diagnose"})
    if unknown:
        raise ParameterError(f"unknown requirement(s) {', '.join(unknown)}; accepted: "
                             f"{', '.join(k for k in _GIMBAL_KEYS + _WHEEL_KEYS + _SHARED_KEYS if k != 'diagnose')}")
    requirements = {"delay": gimbal.delay, **requirements}
    bandwidth = requirements.get("bandwidth_hz")
    if bandwidth is not None:
        bandwidth = check_finite("bandwidth_hz", bandwidth, positive=True)
    ev, reqs = measure_pair(model, gimbal, wheel, requirements, bandwidth_hz=bandwidth,
                            rolloff_factor=requirements.get("rolloff_factor"))
    reason = "; ".join(f"{r.description}: {format_number(r.achieved)} against {r.relation} "
                       f"{format_number(r.required)}" for r in reqs if not r.met)
    return make_result("none", model, gimbal, wheel, ev, reqs, reason, "evaluated (both loops closed, nothing tuned)",
                       time.perf_counter() - t0)


