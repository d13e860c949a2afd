"""Actuator and sensor limits in the nonlinear response (reactionboom.limits): saturation against the unlimited
response (against solve_ivp: tests/test_response.py), bit-identity of unreached limits, momentum and energy
book-keeping, the report."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import reactionboom as rb
from reactionboom.errors import ParameterError
from reactionboom.limits import SPEED_LIMITER_TIME, Limits, bookkeeping
from reactionboom.loops import DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP
from reactionboom.params import Orbit
from reactionboom.response import nonlinear_response

G, W = DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP
SLEW = math.radians(30)


@pytest.fixture(scope="module")
def pinned4():
    return rb.BoomModel(rb.nominal(), n_modes=4, basis="pin-free-tip")


@pytest.fixture(scope="module")
def free():
    """Orbit off (theta cyclic, no gravity gradient): total angular momentum changes only by external torques."""
    return rb.BoomModel(dataclasses.replace(rb.nominal(), orbit=Orbit(rate=0.0)), n_modes=2, basis="pin-free-tip")


@pytest.fixture(scope="module")
def slew(pinned4):
    return nonlinear_response(pinned4, G, W, amplitude=SLEW, duration=2000, points=201)


def test_limits_above_the_peaks_change_nothing_bit_identical(pinned4, slew):
    peak_T_B = abs(slew.absolute("T_B")).max()
    peak_w = abs(slew.absolute("omega_w")).max()
    # the speed limiter acts once |T_W| > I_w / tau_s (L - |omega_w|): far above the peak it never does
    limits = Limits(gimbal_torque=2 * peak_T_B, wheel_torque=1.0, wheel_speed=10 * peak_w, attitude_quantum=None)
    r = nonlinear_response(pinned4, G, W, amplitude=SLEW, duration=2000, points=201, limits=limits)
    for name in slew.signals:
        assert np.array_equal(r[name], slew[name]), name
    assert np.array_equal(r.states, slew.states)
    assert not r.limits.any_hit
    assert all("not reached" in line for line in r.limits.lines()[:3])


def test_wheel_speed_limit_below_the_peak(pinned4, slew):
    peak = abs(slew.absolute("omega_w")).max()
    L = 0.5 * peak
    r = nonlinear_response(pinned4, G, W, amplitude=SLEW, duration=2000, points=201, limits=Limits(wheel_speed=L))
    hit = r.limits.hit("wheel_speed")
    assert hit.hit and hit.intervals >= 1 and hit.duration > 0
    # the wheel never exceeds the limit (the limiter holds it there with its time constant) ...
    assert abs(r.absolute("omega_w")).max() <= L * (1 + 1e-9)
    assert abs(r.absolute("omega_w")).max() > 0.99 * L
    # ... the response is the unlimited one until the limiter first acts (the same arithmetic) ...
    before = r.time < hit.first
    assert before.sum() > 10
    for name in ("theta", "eps", "omega_w", "T_W"):
        assert np.array_equal(r[name][before], slew[name][before]), name
    # ... then the limiter cuts the accelerating torque: while limiting, T_W omega_w <= k (L - |omega_w|) |omega_w|
    k = pinned4.config.wheel.inertia / SPEED_LIMITER_TIME
    om, tw = r.absolute("omega_w"), r.absolute("T_W")
    assert np.all(tw * np.sign(om) <= k * (L - np.abs(om)) + 1e-15)
    assert abs(r.final("omega_w") - slew.final("omega_w")) > 0.1 * L
    text = r.report()
    assert "wheel speed limit" in text and "hit from" in text and "momentum capacity" in text
    assert r.summary()["limits"]["hits"]["wheel_speed"]["hit"] is True


def test_gimbal_torque_saturation_slows_the_slew(pinned4, slew):
    limit = 0.5 * abs(slew.absolute("T_B")).max()
    r = nonlinear_response(pinned4, G, W, amplitude=SLEW, duration=2000, points=201,
                           limits=Limits(gimbal_torque=limit))
    assert abs(r.absolute("T_B")).max() <= limit * (1 + 1e-12)
    hit = r.limits.hit("gimbal_torque")
    assert hit.first == 0.0 and hit.duration > 100
    # less torque: the attitude lags the unlimited slew's while saturated
    t = np.searchsorted(r.time, 0.5 * hit.duration)
    assert abs(r["theta"][t]) < abs(slew["theta"][t])


def test_attitude_quantum_acts_and_is_reported(pinned4):
    small = nonlinear_response(pinned4, G, W, amplitude=1e-4, duration=2000, points=201)
    q = nonlinear_response(pinned4, G, W, amplitude=1e-4, duration=2000, points=201,
                           limits=Limits(attitude_quantum=1e-4))
    # a quantum as large as the step: the reading jumps a whole step, so the attitude is not the linear one
    assert np.max(np.abs(q["theta"] - small["theta"])) > 1e-6
    assert "attitude-sensor quantum 0.0001 rad" in q.report()


@pytest.mark.parametrize("kind, amplitude, limits", [
    ("attitude", math.radians(20), Limits(gimbal_torque=1e-3, wheel_torque=2e-6)),
    ("thrust", 1e-2, Limits(gimbal_torque=1e-3, wheel_speed=0.005)),
])
def test_momentum_and_energy_book_keeping_through_saturation(free, kind, amplitude, limits):
    """Orbit off: the total angular momentum changes only by the external torques' impulse (the gimbal and wheel
    torques are internal, saturated or not) and the energy by the work of the inputs less the damping.  The
    integrator's errors are first order in the step at a jump of the excitation with a torque saturated (the
    remainder's and the correction's first-order hold straddle it): halving the step halves them (checked for
    the firing); at h = 0.1 s they are at most 3e-7 of the vehicle's momentum and 1e-6 of the energy
    exchanged, so the bounds 2e-6 and 1e-5 leave a factor six to ten."""
    errors = []
    for step in (0.1, 0.05):
        T = 600.0
        r = nonlinear_response(free, G, W, kind=kind, amplitude=amplitude, duration=T, points=round(T / step) + 1,
                               step=step, limits=limits, on_time=300.0 if kind == "thrust" else None)
        assert r.limits.any_hit
        b = bookkeeping(free, r)
        scale_p = free.config.vehicle.pitch_inertia * np.abs(r.states[:, free.dynamics.n_q]).max()
        scale_e = np.abs(b.energy - b.energy[0]).max()
        assert b.momentum_error <= 2e-6 * scale_p
        assert b.energy_error <= 1e-5 * scale_e
        errors.append((b.momentum_error, b.energy_error))
    if kind == "thrust":  # first order at the pulse's end: halving the step halves the errors
        assert errors[1][0] < 0.6 * errors[0][0] and errors[1][1] < 0.6 * errors[0][1]


def test_limits_are_checked(pinned4):
    for bad in (0.0, -1.0, math.inf, "1"):
        with pytest.raises(ParameterError, match=r"limits\.gimbal_torque"):
            Limits(gimbal_torque=bad)
    with pytest.raises(ParameterError, match="differ"):
        nonlinear_response(pinned4, G, W, duration=10, points=11, quantum=1e-6, limits=Limits(rate_quantum=2e-6))
    with pytest.raises(ParameterError, match="orbit off"):
        bookkeeping(pinned4, nonlinear_response(pinned4, G, W, duration=10, points=11))
