"""Actuator and sensor limits of the nonlinear response, the report of when they were hit, and the
momentum and energy book-keeping of a response.

Limits (:class:`Limits`; all optional, absolute values, SI)
-----------------------------------------------------------
* ``gimbal_torque`` (N m): the gimbal torquer saturates, ``T_B = clip(T_B_command, -L, L)`` (the
  command includes the operating point's holding torque);
* ``wheel_torque`` (N m): the wheel motor saturates likewise;
* ``wheel_speed`` (rad/s, the wheel's speed relative to the vehicle): the motor drive's speed limiter,
  ``-k (L + omega_w) <= T_W <= k (L - omega_w)`` with ``k = I_w / tau_s`` (:data:`SPEED_LIMITER_TIME`
  ``tau_s``): near the limit the accelerating torque is cut (the wheel settles at the limit with that
  time constant), torque that slows the wheel passes (then the torque limit applies).  It is continuous
  in the speed, so the integrator's relaxation converges through it; it acts only once
  ``|T_W| > k (L - |omega_w|)``, a few ``|T_W| tau_s / I_w`` below the limit.  The wheel's momentum
  capacity is ``I_w L`` (:meth:`Limits.capacity`);
* ``attitude_quantum`` (rad): the attitude sensor reads ``q round(theta / q)`` (both loops read it);
* ``rate_quantum`` (rad/s): the rate pick-off's quantum (:func:`reactionboom.response.nonlinear_response`'s
  ``quantum``).

How the integrator applies them (see :mod:`reactionboom.response`, 'Nonlinear'): the torque limits are
a correction ``d = T_applied - T_command`` added to the plant's torque inputs, computed sequentially at
each integrator point and held first-order over the step (the end point's value from the previous
relaxation sweep), so a limit that is never reached adds nothing: the arrays are bit-identical to the
unlimited run.  The attitude quantum's error ``Q(theta) - theta`` is an input of the loop (the
``theta_noise`` input of :func:`reactionboom.loops.closed_loop`) held over each step.

The report (:class:`LimitReport`) gives, per limit, whether and when it was hit, for how long in all,
in how many separate intervals, and the peak demand against the limit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import ParameterError

#: The limits, their units and what they are called in reports.
LIMIT_UNITS = {"gimbal_torque": "N*m", "wheel_torque": "N*m", "wheel_speed": "rad/s",
               "attitude_quantum": "rad", "rate_quantum": "rad/s"}
LIMIT_NAMES = {"gimbal_torque": "gimbal torque", "wheel_torque": "wheel torque", "wheel_speed": "wheel speed",
               "attitude_quantum": "attitude-sensor quantum", "rate_quantum": "rate pick-off quantum"}
#: Time constant of the wheel drive's speed limiter (s): its torque gain is ``I_w / SPEED_LIMITER_TIME``.
SPEED_LIMITER_TIME = 10.0
#: The saturating limits (reported with hit times); the quanta act at every step.
SATURATIONS = ("gimbal_torque", "wheel_torque", "wheel_speed")


def _positive_or_none(name: str, value):
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise ParameterError(f"limits.{name} must be a number ({LIMIT_UNITS[name]}) or None, got {value!r}")
    value = float(value)
    if not (math.isfinite(value) and value > 0):
        raise ParameterError(f"limits.{name} must be positive and finite ({LIMIT_UNITS[name]}; None for no limit), "
                             f"got {value!r}")
    return value


@dataclass(frozen=True)
class Limits:
    """Actuator and sensor limits (``None``: no limit); see the module docstring.

    Attributes
    ----------
    gimbal_torque, wheel_torque : float or None
        Torque limits (N m), on the absolute torques.
    wheel_speed : float or None
        Wheel speed limit (rad/s, relative to the vehicle).
    attitude_quantum : float or None
        Attitude sensor quantum (rad).
    rate_quantum : float or None
        Rate pick-off quantum (rad/s).
    """

    gimbal_torque: float | None = None
    wheel_torque: float | None = None
    wheel_speed: float | None = None
    attitude_quantum: float | None = None
    rate_quantum: float | None = None

    def __post_init__(self):
        for name in LIMIT_UNITS:
            object.__setattr__(self, name, _positive_or_none(name, getattr(self, name)))

    @property
    def saturates(self) -> bool:
        """Whether any torque or speed limit is set."""
        return any(getattr(self, n) is not None for n in SATURATIONS)

    def capacity(self, wheel_inertia: float) -> float:
        """The wheel's momentum capacity ``I_w * wheel_speed`` (N m s); infinite without a speed limit."""
        return math.inf if self.wheel_speed is None else wheel_inertia * self.wheel_speed

    def as_dict(self) -> dict:
        return {n: getattr(self, n) for n in LIMIT_UNITS}

    def applied(self, T_B: float, T_W: float, omega_w: float, wheel_inertia: float
                ) -> tuple[float, float, bool, bool, bool]:
        """``(T_B, T_W, gimbal_hit, wheel_torque_hit, wheel_speed_hit)``: the applied absolute torques for the
        commanded ones at the absolute wheel speed ``omega_w`` (rad/s) of a wheel of inertia
        ``wheel_inertia`` (kg m^2)."""
        gb = self.gimbal_torque
        hit_b = gb is not None and abs(T_B) > gb
        if hit_b:
            T_B = math.copysign(gb, T_B)
        ws, hit_s = self.wheel_speed, False
        if ws is not None:
            k = wheel_inertia / SPEED_LIMITER_TIME
            capped = min(max(T_W, -k * (ws + omega_w)), k * (ws - omega_w))
            hit_s, T_W = capped != T_W, capped
        gw = self.wheel_torque
        hit_w = gw is not None and abs(T_W) > gw
        if hit_w:
            T_W = math.copysign(gw, T_W)
        return T_B, T_W, hit_b, hit_w, hit_s


@dataclass(frozen=True)
class LimitHit:
    """How one saturating limit was hit over a response.

    Attributes
    ----------
    name : str
        ``"gimbal_torque"``, ``"wheel_torque"`` or ``"wheel_speed"``.
    limit : float
        The limit (:data:`LIMIT_UNITS`).
    peak : float
        The largest magnitude demanded (commanded torque; for the speed, the wheel speed reached).
    first : float or None
        When it was first hit (s); ``None`` if never.
    duration : float
        How long it was hit in all (s; integrator steps while hit, times the step).
    intervals : int
        Separate intervals of hitting.
    longest : float
        The longest interval (s).
    """

    name: str
    limit: float
    peak: float
    first: float | None
    duration: float
    intervals: int
    longest: float

    @property
    def hit(self) -> bool:
        return self.first is not None

    def text(self) -> str:
        unit = LIMIT_UNITS[self.name]
        what = "peak speed" if self.name == "wheel_speed" else "peak demand"
        head = f"{LIMIT_NAMES[self.name]} limit {self.limit:g} {unit} ({what} {self.peak:.6g} {unit})"
        if not self.hit:
            return f"{head}: not reached"
        return (f"{head}: hit from {self.first:.6g} s, {self.duration:.6g} s in all, in {self.intervals} "
                f"interval{'s' if self.intervals != 1 else ''} (longest {self.longest:.6g} s)")


def limit_hit(name: str, limit: float, peak: float, flags: np.ndarray, h: float) -> LimitHit:
    """The :class:`LimitHit` of per-point flags (True while hit) at the integrator's points, step ``h`` (s): a
    flagged point counts its step (the last point, the response's end, none)."""
    flags = np.asarray(flags, dtype=bool)
    if not flags.any():
        return LimitHit(name, limit, peak, None, 0.0, 0, 0.0)
    first = float(np.argmax(flags) * h)
    steps = flags[:-1]
    edges = np.diff(np.concatenate([[0], steps.astype(np.int8), [0]]))
    starts, ends = np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0]
    longest = float(h * (ends - starts).max()) if len(starts) else 0.0
    return LimitHit(name, limit, float(peak), first, float(h * steps.sum()), max(len(starts), 1), longest)


@dataclass(frozen=True)
class LimitReport:
    """The limits of a nonlinear response and how each saturating one was hit.

    Attributes
    ----------
    limits : Limits
    hits : tuple of LimitHit
        One per saturating limit that was set.
    capacity : float
        The wheel's momentum capacity ``I_w * wheel_speed`` (N m s; infinite without a speed limit).
    peak_momentum : float
        The largest wheel momentum ``I_w |omega_w|`` reached (N m s).
    """

    limits: Limits
    hits: tuple
    capacity: float
    peak_momentum: float

    def hit(self, name: str) -> LimitHit | None:
        return next((h for h in self.hits if h.name == name), None)

    @property
    def any_hit(self) -> bool:
        return any(h.hit for h in self.hits)

    def lines(self) -> list[str]:
        out = [h.text() for h in self.hits]
        if math.isfinite(self.capacity):
            out.append(f"wheel momentum capacity {self.capacity:.6g} N*m*s: peak {self.peak_momentum:.6g} N*m*s "
                       f"({100 * self.peak_momentum / self.capacity:.4g} %)")
        quanta = [f"{LIMIT_NAMES[n]} {getattr(self.limits, n):g} {LIMIT_UNITS[n]}"
                  for n in ("attitude_quantum", "rate_quantum") if getattr(self.limits, n) is not None]
        if quanta:
            out.append("quantisation: " + ", ".join(quanta))
        return out

    def as_dict(self) -> dict:
        return {"limits": self.limits.as_dict(),
                "hits": {h.name: {"limit": h.limit, "peak": h.peak, "hit": h.hit, "first_s": h.first,
                                  "duration_s": h.duration, "intervals": h.intervals, "longest_s": h.longest}
                         for h in self.hits},
                "momentum_capacity": self.capacity if math.isfinite(self.capacity) else None,
                "peak_wheel_momentum": self.peak_momentum}


# --- momentum and energy book-keeping -----------------------------------------------------------------
@dataclass(frozen=True)
class Bookkeeping:
    """Angular momentum and energy of a nonlinear response (orbit off), against the external impulse and
    the work done.

    Attributes
    ----------
    time : ndarray
        Sample times (s).
    momentum : ndarray
        Total angular momentum about the composite mass centre, ``p_theta = (M(q) nu)_theta`` (N m s).
    impulse : ndarray
        Integral of the external torque ``Q_theta`` (thrust and solar torque; the gimbal and wheel
        torques are internal) from 0 (N m s, trapezoidal rule).
    energy : ndarray
        Kinetic plus strain energy (J).
    work : ndarray
        Integral of the power of every input less the structural damping's dissipation from 0 (J,
        trapezoidal rule).
    """

    time: np.ndarray
    momentum: np.ndarray
    impulse: np.ndarray
    energy: np.ndarray
    work: np.ndarray

    @property
    def momentum_error(self) -> float:
        """``max |p(t) - p(0) - impulse(t)|`` (N m s)."""
        return float(np.max(np.abs(self.momentum - self.momentum[0] - self.impulse)))

    @property
    def energy_error(self) -> float:
        """``max |E(t) - E(0) - work(t)|`` (J)."""
        return float(np.max(np.abs(self.energy - self.energy[0] - self.work)))


def bookkeeping(model, resp) -> Bookkeeping:
    """Momentum and energy of a nonlinear response of ``model`` (:class:`Bookkeeping`).

    Needs the orbit off (``[orbit] rate = 0``: then ``theta`` is cyclic and there is no potential but
    the strain energy) and a response with its states (:attr:`reactionboom.response.Response.states`).
    The plant's inputs are the applied torques of the response (trapezoidal rule) and its excitation
    (held over each step, as the integrator holds it), so sample the response at every integrator step
    (``points = duration / step + 1``) for the book-keeping to be second order in the step.
    """
    d = model.dynamics
    if d.omega0 != 0.0:
        raise ParameterError("momentum and energy book-keeping needs the orbit off (orbit rate 0)")
    if resp.states is None:
        raise ParameterError("the response has no states (a nonlinear response carries them)")
    x0, _ = model.equilibrium()
    x = x0 + resp.states
    nq, n = d.n_q, d.n_modes
    q, v = x[:, :nq], x[:, nq:]  # v = (theta_dot, beta_dot, W_dot, omega_w) = nu with the orbit off
    t = resp.time
    u = np.zeros((len(t), 4))
    u[:, 0] = resp.absolute("T_B")
    u[:, 1] = resp.absolute("T_W")
    k = ("attitude", "thrust", "disturbance").index(resp.kind)
    if k:
        value = np.full(len(t), resp.amplitude)
        if resp.on_time is not None:
            value[t + 0.5 * resp.step >= resp.on_time] = 0.0
        u[:, 1 + k] = value
    M = d.inertia_matrix(q)
    momentum = np.einsum("kj,kj->k", M[:, 0, :], v)
    kinetic = 0.5 * np.einsum("ki,kij,kj->k", v, M, v)
    W = q[:, 2:]
    strain = 0.5 * np.einsum("ki,ij,kj->k", W, d.modes.stiffness, W)
    # the torques are continuous (trapezoidal rule); the excitation is held over each step, as the
    # integrator holds it (its value at a step's start at both ends)
    held = u[:-1].copy()
    ext = held.copy()
    ext[:, :2] = 0.0
    dt = np.diff(t)
    impulse = 0.5 * (d.generalized_forces(q[:-1], ext) + d.generalized_forces(q[1:], ext))[:, 0] * dt
    Wd = v[:, 2 : n + 2]
    loss = np.einsum("ki,ij,kj->k", Wd, d.damping_matrix, Wd)
    held_end = held.copy()
    held_end[:, :2] = u[1:, :2]
    p0 = np.einsum("kj,kj->k", d.generalized_forces(q[:-1], held), v[:-1]) - loss[:-1]
    p1 = np.einsum("kj,kj->k", d.generalized_forces(q[1:], held_end), v[1:]) - loss[1:]
    work = 0.5 * (p0 + p1) * dt
    return Bookkeeping(t, momentum, np.concatenate([[0.0], np.cumsum(impulse)]), kinetic + strain,
                       np.concatenate([[0.0], np.cumsum(work)]))


__all__ = ["LIMIT_NAMES", "LIMIT_UNITS", "SATURATIONS", "SPEED_LIMITER_TIME", "Bookkeeping", "LimitHit",
           "LimitReport", "Limits", "bookkeeping", "limit_hit"]
