"""Closed-loop time responses of the reaction-boom satellite, linear and nonlinear.

Three kinds of excitation (:data:`KINDS`), each a step (or, with ``on_time``, a pulse) from the
operating point:

* ``"attitude"`` -- a step (a slew when large) of the attitude command ``theta_c`` (rad);
* ``"thrust"`` -- a station-keeping thrust firing ``F_J`` (N), along-track at the composite mass
  centre (the model's Eqs. 6-7);
* ``"disturbance"`` -- a constant disturbance torque ``T_D`` on the boom (N m; solar pressure).

Every response carries the attitude ``theta``, the boom angle ``beta``, the gimbal angle ``eps`` and
its rate ``eps_dot``, the tip deflection ``delta``, the wheel speed ``omega_w`` and the torques
``T_B``, ``T_W`` (:data:`SIGNALS`), as deviations from the operating point (add
:attr:`Response.operating_point` for absolute values).

Linear (:func:`linear_response`)
--------------------------------
The closed loop of :func:`reactionboom.loops.closed_loop` (the pick-off delay as its Pade
approximation) is propagated exactly for the piecewise-constant input: ``x_{k+1} = Phi x_k + Gamma u_k``
with ``Phi = expm(A h)`` and ``Gamma`` from the same block exponential, the pulse's end included as
a break point.  No step-size error: the step only sets where the response is sampled.
``delay="exact"`` uses :func:`simulate` instead (the delay exact: the loop stepped with its own state
one delay back, one step a delay; 3e-9 of the default model's response).

Nonlinear (:func:`nonlinear_response`)
---------------------------------------
The plant is :meth:`BoomModel.nonlinear`'s equations (:meth:`BoomDynamics.rhs`: absolute attitude
and angles, the gimbal offset's geometry to all orders, gravity gradient, orbital rate, the thrust's
generalised forces); the gimbal and wheel controllers are the linear laws of
:mod:`reactionboom.loops` (about the operating point: the gimbal controller holds the reference
attitude ``theta0 + theta_c`` and the holding torque ``T_B0``), with

* the rate pick-off's delay exact: a delay line of ``m`` steps, ``delay = m h``;
* the rate quantum ``q`` (rad/s): the pick-off reads ``q round(eps_dot(t - delay) / q)`` (0: none),
  before the roll-off filter (the filter is the controller's);
* optionally actuator and sensor limits (:mod:`reactionboom.limits`: torque and wheel-speed saturation,
  the attitude quantum; method and checks in docs/pointing.md).

Integrator: an exponential integrator with waveform relaxation.  The plant is split as
``x_dot = A dx + B du + r(x, u)`` with ``A, B`` its exact linearisation and ``r`` the nonlinear
remainder.  The linear closed loop (plant, filters, delay line, quantizer) is stepped exactly
(``expm``) with a first-order hold on the remainder, a zero-order hold on the external inputs, and the
delayed rate as the loop's own stored state one delay back (:func:`reactionboom.delayline.delayed_state_holds`:
exact at any step ``h <= delay``; a quantized reading, not a linear function of that state, is held
first-order between samples instead), exactly as :func:`simulate` steps the linear loop; the remainder
along a window of steps is evaluated in one batched call of the equations of motion from the previous
iterate, and the window is iterated until the outputs change by less than ``rtol`` of their size
(Picard iteration on ``r`` only: the quantizer acts inside the sequential step, on the current
iterate).  The stiff flexible modes cost nothing (their propagation is exact), so the step ``h``
is set by the delay (``h = delay / m``) and by the remainder's hold at the fastest retained mode
(``h omega_max <= 0.5`` by default).  Errors: the hold is second order in ``h`` on smooth signals and
first order at each quantizer switch.  The default model (21 pin-free-tip-residual shapes), the default
attitude step over 2000 s, against the same at ``h = delay / 16``: 6e-9 of the peaks at the default step
(0.00625 s, set by the residual shape's 12.7 Hz resonance; 35 s of computing), 4.9e-8 at
``h = delay = 0.1 s`` in 1.4-1.6 s; 16 cantilever-tip modes (the default until 2026-12-18): 8e-9 at their
0.0125 s (2.2e-5 when the delayed rate was held first-order: its kink at the torque step entered the rate
filter's integral as a one-off ``O(h^2)`` error) in 9-10 s, 2.0e-7 at 0.1 s in 0.9-1.0 s
(docs/performance.md, section 4); with ``r = 0`` and ``q = 0`` the integrator *is*
:func:`simulate` (tested to round-off), and against ``scipy.integrate.solve_ivp`` (DOP853,
``rtol = 1e-11``) on the nonlinear equations it agrees to 1e-7 of the motion (tested).  The window
adapts (halved when the relaxation converges slowly, doubled when fast) and the plant is re-linearised
at a window's start once an angle has moved 1e-3 rad from the last linearisation point, so the
remainder stays second order.  Cost: about 3 us per step and sweep plus the batched equations (5 us per
point with four modes, 16 us with 16); a 30 deg slew of the four-mode pinned-free-with-tip model over
2000 s takes about 1.4 s, and as many sweeps with four cantilever-tip modes.  A torque step at the joint
whips the boom's root, which the cantilever shapes (zero slope at the root) carry as large, nearly
cancelling ``beta`` and ``W`` motions; the mass matrix's condition (about 1e9 with 16 of them) then
puts the equations' round-off floor at 1e-10 to 2e-9 of the outputs, which a 30 deg slew's sweeps reach,
partly above ``rtol``.  A window whose sweeps contracted and then stall is accepted at that floor
(:data:`ROUND_OFF_LIMIT`; the response's ``method`` counts such windows): a 30 deg slew of 16
cantilever-tip modes runs at its default step, 1.4 s for 100 s, its departure from the linear loop within
0.2 % of the pin-free-tip model's (docs/model.md, "Large motions in the cantilever bases"); the default
model's at its 6.25 ms in 3.3 s (2 windows at the floor).

Linear against nonlinear (``tests/test_response.py``, notebook 05; four modes, the loops of
:func:`reactionboom.tuning.tune_loops`, :func:`matching_linear` with the same delay line):

* a 1e-4 rad attitude step, ``q = 0``: ``max |theta_nl - theta_lin|`` is 1.1e-6 of the step; every
  signal agrees to 6e-6 of its size, except the gimbal rate (9e-5: the boom's root whips at the step);
* a 30 deg slew departs by 1.2 % of the slew in transit (the boom turns up to 36 deg against the
  vehicle; final ``eps`` -0.4638 rad nonlinear against -0.4671 linear, peak wheel speed 4.02 against 4.24
  rad/s).  It is the gimbal offset's geometry: with the joint at the vehicle's mass centre the same slew
  stays linear to 3.7e-5 of it, with the orbit off it still departs by 0.9 %.  The offset ``g`` turns with
  the boom (``h_w = g . J e_w(beta)`` in the mass matrix), so the vehicle-boom inertia coupling, the
  ratio in which the internal gimbal torque shares the rotation between them, is no longer the linear one;
* the rate quantum: the pick-off reads zero below ``q / 2``.  With ``q = 1e-6`` rad/s (above twice the
  small step's peak gimbal rate) the rate term never acts and the attitude loop rings on ``K_B`` alone
  (error 106 % of the step, 1.6e-4 rad peak to peak after 2 h); after the slew, ``q = 1e-5`` rad/s leaves a
  2.4e-4 rad oscillation once the motion is too slow to be read.
"""

from __future__ import annotations

import csv
import dataclasses
import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .delayline import delayed_state_holds, hold_matrices, simulate
from .errors import ParameterError, ReactionBoomError, check_finite
from .limits import SATURATIONS, LimitReport, Limits, limit_hit
from .loops import GimbalLoop, WheelLoop, check_loops, check_model, closed_loop
from .progress import Progress, notify
from .statespace import BoomModel

#: Kinds of excitation and the closed-loop input each drives.
KINDS = {"attitude": "theta_c", "thrust": "F_J", "disturbance": "T_D"}
#: Units of each kind's amplitude.
AMPLITUDE_UNITS = {"attitude": "rad", "thrust": "N", "disturbance": "N*m"}
#: Default amplitudes: a 1e-3 rad attitude step, a 1 mN thrust, a 1e-4 N m solar-pressure torque (a
#: constant 1e-4 N m tilts the geosynchronous craft by 0.4 rad against its weak gravity gradient).
DEFAULT_AMPLITUDES = {"attitude": 1e-3, "thrust": 1e-3, "disturbance": 1e-4}
#: Default length of a thrust firing (s); give ``on_time >= duration`` for a continuous thrust.
DEFAULT_FIRING_S = 600.0
#: Default durations (s): the attitude loop settles in about 1.5 h, the whole craft's libration and the
#: wheel in about a day (geosynchronous orbit, default loops).
DEFAULT_DURATIONS = {"attitude": 2.0e4, "thrust": 2.0e5, "disturbance": 2.0e5}
#: Signals of a response, in order, with units.
SIGNALS = ("theta", "beta", "eps", "eps_dot", "delta", "omega_w", "T_B", "T_W")
SIGNAL_UNITS = {"theta": "rad", "beta": "rad", "eps": "rad", "eps_dot": "rad/s", "delta": "m",
                "omega_w": "rad/s", "T_B": "N*m", "T_W": "N*m"}
SIGNAL_NAMES = {"theta": "vehicle attitude", "beta": "boom angle", "eps": "gimbal angle", "eps_dot": "gimbal rate",
                "delta": "tip deflection", "omega_w": "wheel speed", "T_B": "gimbal torque", "T_W": "wheel torque"}
#: Default number of output samples.
DEFAULT_POINTS = 2001
#: Largest ``h omega_max`` of the nonlinear integrator's default step.
STEP_FACTOR = 0.5


class ConvergenceError(ReactionBoomError, RuntimeError):
    """The nonlinear integrator's waveform relaxation did not converge."""


# --- the result ---------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Response:
    """A closed-loop time response.

    Attributes
    ----------
    kind : str
        ``"attitude"``, ``"thrust"`` or ``"disturbance"``.
    amplitude : float
        The step's size (rad, N or N m: :data:`AMPLITUDE_UNITS`).
    on_time : float or None
        Length of the pulse (s); ``None`` for a step.
    time : ndarray
        Sample times (s).
    signals : dict of str -> ndarray
        :data:`SIGNALS`, deviations from the operating point (units :data:`SIGNAL_UNITS`).
    method : str
        How it was computed.
    nonlinear : bool
    quantum : float
        Rate quantum (rad/s) of a nonlinear response (0 for none).
    operating_point : dict of str -> float
        Absolute values of the signals at the operating point.
    step : float
        The nonlinear integrator's step (s); 0 for a linear response.
    limits : LimitReport or None
        The actuator and sensor limits of a nonlinear response and when each was hit
        (:mod:`reactionboom.limits`); ``None`` without limits.
    states : ndarray or None
        A nonlinear response's plant states at the samples (deviations, the order of
        :meth:`BoomDynamics.state_names`), for :func:`reactionboom.limits.bookkeeping`.
    """

    kind: str
    amplitude: float
    on_time: float | None
    time: np.ndarray
    signals: dict
    method: str
    nonlinear: bool = False
    quantum: float = 0.0
    operating_point: dict = field(default_factory=dict)
    step: float = 0.0
    limits: LimitReport | None = None
    states: np.ndarray | None = field(default=None, repr=False)

    def __getitem__(self, name: str) -> np.ndarray:
        if name == "time":
            return self.time
        if name not in self.signals:
            raise KeyError(f"unknown signal {name!r}; signals: time, {', '.join(self.signals)}")
        return self.signals[name]

    def absolute(self, name: str) -> np.ndarray:
        """Signal ``name`` in absolute terms (operating point added)."""
        return self[name] + self.operating_point.get(name, 0.0)

    def final(self, name: str) -> float:
        """Last sample of a signal."""
        return float(self[name][-1])

    def peak(self, name: str) -> float:
        """Largest magnitude of a signal over the response (``abs`` of :meth:`extreme`)."""
        return float(np.max(np.abs(self[name])))

    def extreme(self, name: str) -> float:
        """The signed value of largest magnitude of a signal (its sign next to :meth:`final`'s tells an
        overshoot from an undershoot); the first such sample when two have the same magnitude."""
        values = self[name]
        return float(values[int(np.argmax(np.abs(values)))])

    def settling_time(self, name: str = "theta", tolerance: float = 0.02, *, final: float | None = None) -> float:
        """Time (s) after which ``name`` stays within ``tolerance`` (relative) of its final value (the
        last sample unless given); NaN if it leaves that band at the last sample."""
        return settling_time(self.time, self[name], tolerance=tolerance,
                             final=self.final(name) if final is None else final)

    def table(self) -> tuple[list[str], np.ndarray]:
        """``(header, data)``: column names with units and the values, one row per sample."""
        header = ["time_s"] + [f"{n}_{_unit_tag(SIGNAL_UNITS[n])}" for n in SIGNALS]
        data = np.column_stack([self.time] + [self.signals[n] for n in SIGNALS])
        return header, data

    def to_csv(self, path) -> Path:
        """Write :meth:`table` as CSV (deviations from the operating point, SI)."""
        path = Path(path)
        header, data = self.table()
        try:
            with path.open("w", newline="") as fh:
                writer = csv.writer(fh)
                writer.writerow(header)
                for row in data:
                    writer.writerow([f"{v:.10g}" for v in row])
        except OSError as exc:
            raise ReactionBoomError(f"cannot write {str(path)!r}: {exc.strerror}") from None
        return path

    def __repr__(self) -> str:
        what = "nonlinear" if self.nonlinear else "linear"
        pulse = f" pulse of {self.on_time:g} s" if self.on_time else " step"
        head = (f"<Response {self.kind}{pulse} of {self.amplitude:g} {AMPLITUDE_UNITS[self.kind]}, {what}, "
                f"{len(self.time)} samples to {self.time[-1]:g} s: theta peak {self.peak('theta'):.3g} rad")
        if self.kind == "attitude":
            ts = self.settling_time("theta")
            head += ", not settled" if not math.isfinite(ts) else f", settles in {ts:.3g} s"
        return head + ">"

    def report(self, model=None) -> str:
        """The text report of ``reactionboom step``: what was computed, then each signal's signed extreme
        (:meth:`extreme`, the column ``peak``) and final value (deviations from the operating point) and, for
        an attitude step, the 2 % settling time.

        Parameters
        ----------
        model : BoomModel, optional
            The plant; its modes (number and basis) are named in the first line when given.
        """
        pulse = f", pulse of {self.on_time:g} s" if self.on_time else ""
        size = f"{self.amplitude:g} {AMPLITUDE_UNITS[self.kind]}"
        modes = "" if model is None else f"{model.n_modes} {model.basis} modes; "
        lines = [f"{self.kind} step of {size}{pulse}, {self.time[-1]:g} s, {len(self.time)} samples; "
                 f"{modes}{self.method}",
                 f"{'signal':<9}{'unit':>8}{'peak':>14}{'final':>14}"]
        lines += [f"{n:<9}{SIGNAL_UNITS[n]:>8}{self.extreme(n):>14.6g}{self.final(n):>14.6g}" for n in SIGNALS]
        if self.kind == "attitude":
            ts = self.summary()["theta_settling_time"]
            lines.append(f"attitude 2% settling time: {'not settled' if ts is None else f'{ts:.6g} s'}")
        return "\n".join(lines + ([] if self.limits is None else self.limits.lines()))

    def summary(self) -> dict:
        """Signed extremes (``<signal>_peak``: :meth:`extreme`) and final values of every signal, and the
        attitude's settling time (JSON-ready)."""
        out = {"kind": self.kind, "amplitude": self.amplitude, "on_time": self.on_time, "method": self.method,
               "nonlinear": self.nonlinear, "quantum": self.quantum, "duration": float(self.time[-1]),
               "samples": len(self.time)}
        for n in SIGNALS:
            out[f"{n}_peak"] = self.extreme(n)
            out[f"{n}_final"] = self.final(n)
        ts = self.settling_time("theta") if self.kind == "attitude" else math.nan
        out["theta_settling_time"] = None if not math.isfinite(ts) else ts
        if self.limits is not None:
            out["limits"] = self.limits.as_dict()
        return out

    def plot(self, **kwargs):
        """Draw the response against time; returns the :class:`control.ControlPlot`.

        Keywords go to :func:`reactionboom.plots.response.response_plot`."""
        from .plots.response import response_plot

        return response_plot(self, **kwargs)


def _unit_tag(unit: str) -> str:
    return unit.replace("*", "").replace("/", "_")


def settling_time(time, values, *, tolerance: float = 0.02, final: float | None = None) -> float:
    """Time after which ``values`` stay within ``tolerance * |final|`` of ``final`` (the last value by
    default), interpolated linearly between samples; NaN if ``final`` is 0 or the band is left at the
    last sample."""
    t, y = np.asarray(time, dtype=float), np.asarray(values, dtype=float)
    final = float(y[-1]) if final is None else float(final)
    band = tolerance * abs(final)
    if not band > 0:
        return math.nan
    outside = np.nonzero(np.abs(y - final) > band)[0]
    if len(outside) == 0:
        return float(t[0])
    k = int(outside[-1])
    if k == len(y) - 1:
        return math.nan
    # crossing of the band edge between samples k and k + 1
    e0, e1 = abs(y[k] - final) - band, abs(y[k + 1] - final) - band
    return float(t[k] + (t[k + 1] - t[k]) * e0 / (e0 - e1)) if e0 != e1 else float(t[k + 1])


# --- argument checks ----------------------------------------------------------------------------------
def check_kind(kind) -> str:
    if kind not in KINDS:
        raise ParameterError(f"kind must be one of {', '.join(repr(k) for k in KINDS)}, got {kind!r}")
    return kind


def _check_excitation(kind, amplitude, duration, points, on_time):
    kind = check_kind(kind)
    amplitude = DEFAULT_AMPLITUDES[kind] if amplitude is None else check_finite("amplitude", amplitude)
    duration = DEFAULT_DURATIONS[kind] if duration is None else check_finite("duration", duration, positive=True)
    if isinstance(points, bool) or not isinstance(points, int | np.integer) or points < 2:
        raise ParameterError(f"points must be an integer >= 2, got {points!r}")
    if on_time is None and kind == "thrust":
        on_time = DEFAULT_FIRING_S
    if on_time is not None:
        on_time = check_finite("on_time", on_time, positive=True)
        if on_time >= duration:
            on_time = None  # the pulse outlasts the response: a step
    return kind, amplitude, duration, int(points), on_time


def _operating_point(model: BoomModel) -> dict:
    x0, u0 = model.equilibrium()
    y0 = model.dynamics.outputs(x0)
    op = dict(zip(("theta", "beta", "eps", "eps_dot", "delta", "omega_w"), (float(v) for v in y0), strict=True))
    op.update(T_B=float(u0[0]), T_W=float(u0[1]))
    return op


# --- linear -------------------------------------------------------------------------------------------
def propagate(A, b, t, *, on_time: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """States ``x(t_k)`` (rows) and input ``u(t_k)`` of ``x_dot = A x + b u`` from ``x(0) = 0`` for a unit
    step (or, with ``on_time``, a unit pulse of that length) at ``t = 0``, on the uniform grid ``t``.

    Exact for the piecewise-constant input (``Phi = expm(A h)`` and the hold from one block
    exponential); the step inside which the pulse ends is taken as two exact sub-steps.  ``u`` is the
    input at each sample (0 from the pulse's end on).
    """
    points = len(t)
    h = t[1] - t[0]
    n = len(b)
    Phi, G1, _ = hold_matrices(A, b[:, None], h)
    gamma = G1[:, 0]
    x = np.zeros((points, n))
    u = np.ones(points)
    k_off = points if on_time is None else math.floor(on_time / h)
    if on_time is not None:
        u[k_off + 1 :] = 0.0
        if k_off * h == on_time:
            u[k_off] = 0.0
    for k in range(points - 1):
        if k < k_off:
            x[k + 1] = Phi @ x[k] + gamma
        elif k == k_off:  # the pulse ends inside this step: two exact sub-steps
            a = on_time - k * h
            Pa, Ga, _ = hold_matrices(A, b[:, None], a) if a > 0 else (np.eye(n), np.zeros((n, 1)), None)
            Pb, _, _ = hold_matrices(A, b[:, None], h - a)
            x[k + 1] = Pb @ (Pa @ x[k] + Ga[:, 0])
        else:
            x[k + 1] = Phi @ x[k]
    return x, u


def linear_response(model: BoomModel, gimbal: GimbalLoop | None = None, wheel: WheelLoop | None = None, *,
                    kind: str = "attitude", amplitude: float | None = None, duration: float | None = None,
                    points: int = DEFAULT_POINTS, on_time: float | None = None, delay: str = "pade") -> Response:
    """Linear closed-loop response to an attitude step, a thrust firing or a disturbance torque.

    Parameters
    ----------
    model : BoomModel
    gimbal, wheel : GimbalLoop, WheelLoop or None
        The loops (``None``: open; default loops are :data:`reactionboom.loops.DEFAULT_GIMBAL_LOOP` and
        ``DEFAULT_WHEEL_LOOP``: pass them explicitly).
    kind : str
        ``"attitude"`` (rad), ``"thrust"`` (N) or ``"disturbance"`` (N m).
    amplitude : float, optional
        The step's size (default :data:`DEFAULT_AMPLITUDES`).
    duration : float, optional
        Length of the response (s; default :data:`DEFAULT_DURATIONS`).
    points : int
        Number of samples (uniform, from 0).
    on_time : float, optional
        Make the input a pulse of this length (s).  A thrust fires for :data:`DEFAULT_FIRING_S` unless
        told otherwise (``on_time >= duration``: continuously); the other kinds are steps.
    delay : {"pade", "exact"}
        The pick-off delay as the loop's Pade approximation (exact propagation, any step; a pulse's end
        a break point) or exact (:func:`simulate`, one step a delay; a pulse ends at the step nearest
        ``on_time``, as in :func:`nonlinear_response`).

    Returns
    -------
    Response

    Examples
    --------
    >>> import reactionboom as rb
    >>> from reactionboom.loops import DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP
    >>> model = rb.BoomModel(rb.nominal(), n_modes=4)
    >>> r = linear_response(model, DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP, amplitude=1e-3)
    >>> round(r.final("theta") / 1e-3, 3), round(r.settling_time() / 3600, 2)   # fraction, hours
    (0.991, 2.67)
    """
    check_model(model)
    gimbal, wheel = check_loops(gimbal, wheel)
    kind, amplitude, duration, points, on_time = _check_excitation(kind, amplitude, duration, points, on_time)
    if delay not in ("pade", "exact"):
        raise ParameterError(f"delay must be 'pade' or 'exact', got {delay!r}")
    t = np.linspace(0.0, duration, points)
    if delay == "exact":
        return _linear_exact_delay(model, gimbal, wheel, kind, amplitude, t, on_time)
    sys = closed_loop(model, gimbal, wheel, inputs=[KINDS[kind]], outputs=list(SIGNALS))
    x, u = propagate(sys.A, sys.B[:, 0], t, on_time=on_time)
    x, u = amplitude * x, amplitude * u
    C, D = sys.C, sys.D[:, 0]
    y = x @ C.T + np.outer(u, D)
    signals = {n: y[:, i] for i, n in enumerate(SIGNALS)}
    method = f"linear, exact propagation, pick-off delay as Pade order {gimbal.pade_order}" if gimbal.delay else \
        "linear, exact propagation"
    return Response(kind, amplitude, on_time, t, signals, method, operating_point=_operating_point(model))


def _linear_exact_delay(model, gimbal, wheel, kind, amplitude, t, on_time) -> Response:
    # a pulse held over the internal steps, ending at the step nearest on_time (as the nonlinear response's)
    value = amplitude if on_time is None else (lambda s: np.where(s < on_time, amplitude, 0.0))
    resp = simulate(model, t, gimbal, wheel, inputs={KINDS[kind]: value}, outputs=list(SIGNALS))
    signals = {n: np.asarray(resp.outputs[i]) for i, n in enumerate(SIGNALS)}
    return Response(kind, amplitude, on_time, t, signals, "linear, pick-off delay exact (delay line)",
                    operating_point=_operating_point(model))


# --- nonlinear ----------------------------------------------------------------------------------------
class _NonlinearLoop:
    """The nonlinear closed loop, discretised for :func:`nonlinear_response` (see the module docstring).

    States ``z = (dx, filter states)``: the plant's deviation from the operating point first, then the
    rate and angle filters' states.  Inputs of the delay-free linear loop: the excitations
    (``theta_c, F_J, T_D``) and the measured rate ``v`` (when the pick-off has a delay or a quantum);
    the plant's state derivative gets ``c + r``, where the plant is linearised about a reference
    ``(dx_r, du_r)`` (the operating point at first): ``f(x, u) = f_r + A_r (dx - dx_r) + B_r (du - du_r)
    + r``, ``c = f_r - A_r dx_r - B_r du_r``.
    """

    def __init__(self, model: BoomModel, gimbal: GimbalLoop, wheel: WheelLoop, *, quantum: float, step: float,
                 limits: Limits | None = None):
        self.dyn = model.dynamics
        self.quantum = quantum
        self.limits = limits = Limits() if limits is None else limits
        self.attitude_quantum = limits.attitude_quantum or 0.0
        self.limited = limits.saturates or self.attitude_quantum > 0
        tau = gimbal.delay
        self.m = max(1, round(tau / step)) if tau > 0 else 0
        self.h = tau / self.m if self.m else step
        self.external_rate = tau > 0 or quantum > 0
        # with a delay or a quantum the pick-off's output is an input of the delay-free loop
        rate_loop = dataclasses.replace(gimbal, delay=max(tau, 1.0)) if self.external_rate else gimbal
        ext = list(KINDS.values()) + (["eps_dot_delayed"] if self.external_rate else []) + \
            (["theta_noise"] if self.attitude_quantum else [])  # the attitude sensor's error, held over a step
        sys = closed_loop(model, rate_loop, wheel, inputs=ext, outputs=list(SIGNALS), delay_input=self.external_rate,
                          name="closed_loop_nonlinear")
        plant = model.linearize()
        self.nx = nx = plant.nstates
        if [s.removeprefix("reaction_boom_") for s in sys.state_labels[:nx]] != list(plant.state_labels):
            raise RuntimeError("closed-loop states do not start with the plant's")  # pragma: no cover
        self.A_p, self.B_p = plant.A, plant.B
        self.A_cl, self.B_cl, self.C, self.D = sys.A, sys.B, sys.C, sys.D
        self.n, self.n_in = sys.nstates, sys.ninputs
        # du = (T_B, T_W, F_J, T_D) = C_u z + D_u w
        iB, iW = SIGNALS.index("T_B"), SIGNALS.index("T_W")
        self.C_u = np.vstack([self.C[[iB, iW]], np.zeros((2, self.n))])
        self.D_u = np.vstack([self.D[[iB, iW]], np.zeros((2, self.n_in))])
        self.D_u[2, 1] = self.D_u[3, 2] = 1.0  # F_J and T_D act on the plant directly
        self.rate_row = self.C[SIGNALS.index("eps_dot")]
        self.x0, self.u0 = model.equilibrium()
        self.states, self.sub, self.flags, self.demand, self._prev = None, 1, None, None, None
        # the delayed rate as the loop's own state one delay back (delayline.delayed_state_holds); a quantized
        # reading is not a linear function of it, and is held first-order instead
        self.delayed_state = self.m > 0 and quantum == 0
        self.excitations = None  # the whole run's, for the delayed state's inputs (set by nonlinear_response)
        self.tail_z, self.tail_du = np.zeros((2 * self.m, self.n)), np.zeros((self.m, 4))  # the steps before k0
        self._tail_r = None  # their remainder (the same in every sweep of a window: kept until either changes)
        self.tail_d, self.tail_e = np.zeros((self.m, 2)), np.zeros(self.m)  # ... their torque corrections, errors
        self.linearize_at(np.zeros(nx), np.zeros(4), exact=(plant.A, plant.B))

    def linearize_at(self, dx_r: np.ndarray, du_r: np.ndarray, *, exact=None) -> None:
        """Re-linearise the plant about ``x0 + dx_r, u0 + du_r`` and re-discretise the loop."""
        nx, n = self.nx, self.n
        if exact is None:
            f_r, A_r, B_r = self._jacobians(dx_r, du_r)
        else:
            (A_r, B_r), f_r = exact, np.zeros(nx)
        self.A_r, self.B_r = A_r, B_r
        self.dx_r, self.du_r = dx_r.copy(), du_r.copy()
        self._tail_r = None
        self.c = f_r - A_r @ dx_r - B_r @ du_r
        A = self.A_cl.copy()
        B = self.B_cl.copy()
        A[:nx] += (A_r - self.A_p) @ np.eye(nx, n) + (B_r - self.B_p) @ self.C_u
        B[:nx] += (B_r - self.B_p) @ self.D_u
        E = np.eye(n, nx)
        n_ext, n_in = len(KINDS), self.n_in
        if self.delayed_state:
            att = B[:, n_in - 1 : n_in] if self.attitude_quantum else B[:, :0]  # the attitude error, held
            Phi, self.Q, (G0, G1), (D0, D1), (self.g0, self.g1) = delayed_state_holds(
                A, np.hstack([B[:, :n_ext], E, att]), B[:, n_ext], self.rate_row, self.h)
            m, r_ = self.m, slice(n_ext, n_ext + nx)
            lags = np.zeros((n, 2 * m + 1, n))  # the states' weights by lag 2m .. 0, for one product a step
            lags[:, 0], lags[:, 1] = np.outer(self.g0, self.rate_row), np.outer(self.g1, self.rate_row)
            lags[:, m] += self.Q
            lags[:, 2 * m] += Phi
            self.Phi, self.lags = Phi, lags.reshape(n, -1)
            self.G_ext = G0[:, :n_ext] + G1[:, :n_ext]  # the excitations: zero-order hold
            self.Gr0, self.Gr1 = G0[:, r_], G1[:, r_]
            self.g_c = (self.Gr0 + self.Gr1) @ self.c
            # the delayed state's inputs: the excitations and f - A_r dx - B_r du (= c + r) one delay back
            self.D_ext, self.Dr0, self.Dr1 = D0[:, :n_ext] + D1[:, :n_ext], D0[:, r_], D1[:, r_]
            self.H0, self.H1 = self.Gr0 @ B_r[:, :2], self.Gr1 @ B_r[:, :2]  # torque corrections, first-order
            self.HD0, self.HD1 = self.Dr0 @ B_r[:, :2], self.Dr1 @ B_r[:, :2]  # ... and one delay back
            if self.attitude_quantum:
                self.g_att, self.gD_att = G0[:, -1] + G1[:, -1], D0[:, -1] + D1[:, -1]
            return
        Phi, G1, G2 = hold_matrices(A, np.hstack([B, E]), self.h)
        self.Phi = Phi
        self.G_ext = G1[:, :n_ext]  # zero-order hold: the excitations are piecewise constant
        if self.external_rate:  # first-order hold between delay-line samples; zero-order without delay
            self.g0, self.g1 = (G1[:, n_ext] - G2[:, n_ext], G2[:, n_ext]) if self.m else (G1[:, n_ext], 0 * G1[:, 0])
        self.Gr0, self.Gr1 = G1[:, n_in:] - G2[:, n_in:], G2[:, n_in:]
        self.g_c = G1[:, n_in:] @ self.c
        self.H0, self.H1 = self.Gr0 @ B_r[:, :2], self.Gr1 @ B_r[:, :2]  # torque corrections, first-order hold
        self.g_att = G1[:, n_in - 1] if self.attitude_quantum else None

    def _f(self, dx: np.ndarray, du: np.ndarray) -> np.ndarray:
        """``f(x0 + dx, u0 + du)`` for a batch (K, nx), (K, 4) (:meth:`BoomDynamics.rhs`, batched)."""
        d = self.dyn
        nq = d.n_q
        x = self.x0 + dx
        q = x[:, :nq]
        nu = x[:, nq:].copy()
        nu[:, 0] += d.omega0
        accel = np.linalg.solve(d.inertia_matrix(q), d.forces(q, nu, self.u0 + du)[..., None])[..., 0]
        return np.concatenate([x[:, nq : 2 * nq], accel], axis=1)

    def _jacobians(self, dx: np.ndarray, du: np.ndarray):
        """``f``, ``df/dx``, ``df/du`` at one point, by the complex step (exact to round-off)."""
        nx, h = self.nx, 1e-30
        X = np.tile(np.asarray(dx, dtype=complex), (nx + 4, 1))
        U = np.tile(np.asarray(du, dtype=complex), (nx + 4, 1))
        X[:nx] += 1j * h * np.eye(nx)
        U[nx:] += 1j * h * np.eye(4)
        F = self._f(X, U)
        return F[0].real, F[:nx].imag.T / h, F[nx:].imag.T / h

    def measure(self, rate: float) -> float:
        """The pick-off's reading of a (delayed) rate: rounded to the quantum."""
        q = self.quantum
        return q * round(rate / q) if q > 0 else rate

    def remainder(self, dx: np.ndarray, du: np.ndarray) -> np.ndarray:
        """``f(x0 + dx, u0 + du) - c - A_r dx - B_r du`` for a batch of states (K, nx) and inputs (K, 4)."""
        return self._f(dx, du) - self.c - dx @ self.A_r.T - du @ self.B_r.T

    def plant_inputs(self, z: np.ndarray, w: np.ndarray) -> np.ndarray:
        """``du = (T_B, T_W, F_J, T_D)`` from the loop's states and inputs (excitations, measured rate,
        attitude error), the torques as applied (:attr:`applied` of the last limited sweep)."""
        du = z @ self.C_u.T + w @ self.D_u.T
        if self.limited and self._prev is not None and len(self._prev[2]) == len(du) and self._prev[2].any():
            du[:, :2] += self._prev[2]
        return du

    def _applied(self, z: np.ndarray, w: np.ndarray):
        """At one point: the torque correction ``d = applied - commanded`` (2,), the limits hit (3,) and the
        demands ``|T_B|, |T_W|`` (commanded, absolute) and ``|omega_w|`` (absolute)."""
        T = self.u0[:2] + self.C_u[:2] @ z + self.D_u[:2] @ w
        omega = self.x0[self.nx - 1] + z[self.nx - 1]
        T_B, T_W, *hits = self.limits.applied(float(T[0]), float(T[1]), float(omega), self.dyn.I_w)
        return np.array([T_B, T_W]) - T, hits, (abs(T[0]), abs(T[1]), abs(omega))

    def attitude_error(self, z: np.ndarray) -> float:
        """The attitude sensor's quantisation error ``Q(theta) - theta`` (absolute attitude)."""
        q, theta = self.attitude_quantum, self.x0[0] + z[0]
        return q * round(theta / q) - theta

    def accept(self, k0: int, z: np.ndarray) -> None:
        """Keep the states of a converged window at the samples (every ``sub``-th step), and its limit flags."""
        if self.states is None:
            return
        K = len(z) - 1
        first = -k0 % self.sub
        self.states[(k0 + first) // self.sub : (k0 + K) // self.sub + 1] = z[first :: self.sub, : self.nx]
        if self.limited:
            self.flags[k0 : k0 + K + 1] = self._last[0]
            self.demand[k0 : k0 + K + 1] = self._last[1]

    def sweep(self, z0, w_ext, r, k0: int, rates: np.ndarray, v0: float):
        """One pass of the linear loop over a window of ``K`` steps from global step ``k0``.

        ``w_ext`` (K + 1, 3): the excitations at the window's points; ``r`` (K + 1, nx): the remainder
        there; ``rates``: the gimbal rates of the accepted steps (global, zero before ``t = 0``, the
        operating point); ``v0``: the measured rate at the first point.  Returns the states, the
        outputs, the rates and the measured rates at the K + 1 points.
        """
        K = len(w_ext) - 1
        F = w_ext[:-1] @ self.G_ext.T + r[:-1] @ self.Gr0.T + r[1:] @ self.Gr1.T + self.g_c
        if self.limited:
            return self._sweep_limited(z0, w_ext, r, F, k0, rates, v0)
        if self.delayed_state:
            return self._sweep_delayed_state(z0, w_ext, r, F, k0)
        z = np.empty((K + 1, self.n))
        z[0] = z0
        Phi = self.Phi
        v = np.zeros(K + 1)
        if not self.external_rate:
            for k in range(K):
                z[k + 1] = Phi @ z[k] + F[k]
            rate = z @ self.rate_row
        else:
            m, g0, g1, row, measure = self.m, self.g0, self.g1, self.rate_row, self.measure
            rate = np.empty(K + 1)
            rate[0] = row @ z0
            v[0] = v0
            for k in range(K):
                if m:  # the reading at step k + 1 was sampled m steps before
                    j = k + 1 - m
                    v[k + 1] = measure(rate[j] if j >= 0 else (rates[k0 + j] if k0 + j >= 0 else 0.0))
                    z[k + 1] = Phi @ z[k] + F[k] + g0 * v[k] + g1 * v[k + 1]
                else:  # no delay, a quantum: the reading is held over the step
                    z[k + 1] = Phi @ z[k] + F[k] + g0 * v[k]
                    v[k + 1] = measure(row @ z[k + 1])
                rate[k + 1] = row @ z[k + 1]
        w = np.column_stack([w_ext, v]) if self.external_rate else w_ext
        y = z @ self.C.T + w @ self.D.T
        return z, y, rate, w

    def _delayed_forcing(self, w_ext, r, k0: int):
        """The delayed state's held inputs over a window (excitations and ``c + r`` one delay back), and the
        first step whose delayed state is after the start (the operating point before it: zero)."""
        K, m = len(w_ext) - 1, self.m
        excitations = w_ext if self.excitations is None else self.excitations
        with np.errstate(all="ignore"):  # the m steps before k0, against the current linearisation
            if self._tail_r is None:
                self._tail_r = self.remainder(self.tail_z[m:, : self.nx], self.tail_du)
            rho = np.concatenate([self._tail_r, r]) + self.c
        k_on = max(0, m - k0)
        J = k0 + np.arange(k_on, K) - m
        Fd = np.zeros((K, self.n))
        Fd[k_on:] = excitations[J] @ self.D_ext.T + rho[k_on:K] @ self.Dr0.T + rho[k_on + 1 : K + 1] @ self.Dr1.T
        return Fd, k_on

    def _sweep_delayed_state(self, z0, w_ext, r, F, k0: int):
        """:meth:`sweep` with the delayed rate as the loop's stored state one delay back
        (:func:`reactionboom.delayline.delayed_state_holds`): ``z_{k+1} = Phi z_k + Q z_{k-m} + g0 c z_{k-2m}
        + g1 c z_{k+1-2m} + F_k``, one product of :attr:`lags` with the last ``2m + 1`` states a step."""
        K, m, n = len(w_ext) - 1, self.m, self.n
        F = F + self._delayed_forcing(w_ext, r, k0)[0]
        Z = np.empty((K + 1 + 2 * m, n))  # local steps -2m .. K, zero before the start
        Z[: 2 * m], Z[2 * m], Z[2 * m + 1 :] = self.tail_z, z0, F
        flat, lags, span, dot = Z.reshape(-1), self.lags, (2 * m + 1) * n, np.dot
        for k in range(K):  # Z[2m + k + 1] = F[k] + lags @ (the last 2m + 1 states), in place
            row = Z[2 * m + k + 1]
            row += dot(lags, flat[k * n : k * n + span])
        z = Z[2 * m :]
        rate = z @ self.rate_row
        w = np.column_stack([w_ext, Z[m : m + K + 1] @ self.rate_row])  # the reading: the rate one delay back
        y = z @ self.C.T + w @ self.D.T
        return z, y, rate, w

    def keep_tail(self, z: np.ndarray, du: np.ndarray) -> None:
        """After a converged window: keep the loop's states and the plant's inputs of its last m steps."""
        if self.delayed_state:
            self.tail_z = np.concatenate([self.tail_z, z[:-1]])[-2 * self.m :]
            self.tail_du = np.concatenate([self.tail_du, du[:-1]])[-self.m :]
            self._tail_r = None
            if self.limited:
                d, e = self._last[2:]
                self.tail_d = np.concatenate([self.tail_d, d[:-1]])[-self.m :]
                self.tail_e = np.concatenate([self.tail_e, e[:-1]])[-self.m :]

    def _sweep_limited(self, z0, w_ext, r, F, k0: int, rates: np.ndarray, v0: float):
        """:meth:`sweep` with the limits (module :mod:`reactionboom.limits`): the same steps, plus the torque
        correction ``d`` (held first-order: its end value from the previous sweep of this window) and the
        attitude error (held over the step) where they are non-zero, so unreached limits change nothing;
        with the delayed state, the same corrections one delay back enter it (known exactly by then)."""
        K = len(w_ext) - 1
        n, n_ext, m, row, measure = self.n, len(KINDS), self.m, self.rate_row, self.measure
        delayed = self.delayed_state
        rate, v = np.empty(K + 1), np.zeros(K + 1)
        hits, demand = np.zeros((K + 1, 3), dtype=bool), np.zeros((K + 1, 3))
        # the corrections from m steps before the window (the delayed state's), then the window's own
        d_ext, e_ext = np.zeros((m + K + 1, 2)), np.zeros(m + K + 1)
        d_ext[:m], e_ext[:m] = self.tail_d, self.tail_e
        d, e = d_ext[m:], e_ext[m:]
        prev = self._prev[2] if self._prev is not None and self._prev[:2] == (k0, K) else None
        w = np.zeros((K + 1, self.n_in))
        w[:, :n_ext] = w_ext
        i_att = self.n_in - 1
        if delayed:
            Fd, k_on = self._delayed_forcing(w_ext, r, k0)
            F = F + Fd
            Z = np.empty((K + 1 + 2 * m, n))  # local steps -2m .. K, zero before the start
            Z[: 2 * m], Z[2 * m] = self.tail_z, z0
            z, flat, span = Z[2 * m :], Z.reshape(-1), (2 * m + 1) * n
        else:
            z = np.empty((K + 1, n))
            z[0] = z0

        def point(k):
            if self.attitude_quantum:
                e[k] = w[k, i_att] = self.attitude_error(z[k])
            d[k], hits[k], demand[k] = self._applied(z[k], w[k])

        rate[0] = row @ z0
        if self.external_rate:
            v[0] = w[0, n_ext] = row @ Z[m] if delayed else v0
        point(0)
        for k in range(K):
            if delayed:
                zn = self.lags @ flat[k * n : k * n + span] + F[k]
                v[k + 1] = w[k + 1, n_ext] = row @ Z[m + k + 1]  # the reading: the rate one delay back
                if k >= k_on:
                    if d_ext[k].any() or d_ext[k + 1].any():
                        zn = zn + self.HD0 @ d_ext[k] + self.HD1 @ d_ext[k + 1]
                    if e_ext[k]:
                        zn = zn + self.gD_att * e_ext[k]
            else:
                zn = Phi_z = self.Phi @ z[k] + F[k]
                if self.external_rate:
                    if m:
                        j = k + 1 - m
                        v[k + 1] = w[k + 1, n_ext] = measure(rate[j] if j >= 0 else
                                                             (rates[k0 + j] if k0 + j >= 0 else 0.0))
                        zn = Phi_z + self.g0 * v[k] + self.g1 * v[k + 1]
                    else:
                        zn = Phi_z + self.g0 * v[k]
            if e[k]:
                zn = zn + self.g_att * e[k]
            dg = d[k] if prev is None else prev[k + 1]
            if d[k].any() or dg.any():
                zn = zn + self.H0 @ d[k] + self.H1 @ dg
            z[k + 1], rate[k + 1] = zn, row @ zn
            if self.external_rate and not m:
                v[k + 1] = w[k + 1, n_ext] = measure(rate[k + 1])
            point(k + 1)
        y = z @ self.C.T + w @ self.D.T
        if d.any():
            y[:, [SIGNALS.index("T_B"), SIGNALS.index("T_W")]] += d
        self._prev, self._last = (k0, K, d.copy()), (hits, demand, d.copy(), e.copy())
        return z, y, rate, w


def default_step(model: BoomModel, gimbal: GimbalLoop) -> float:
    """The nonlinear integrator's default step (s): ``STEP_FACTOR / omega_max`` (the fastest open-loop
    pole), shortened to divide the pick-off delay."""
    check_model(model)
    w_max = max(p.natural_frequency for p in model.poles())
    h = STEP_FACTOR / w_max
    if gimbal.delay > 0:
        h = gimbal.delay / max(1, math.ceil(gimbal.delay / h))
    return h


def nonlinear_response(model: BoomModel, gimbal: GimbalLoop | None = None, wheel: WheelLoop | None = None, *,
                       kind: str = "attitude", amplitude: float | None = None, duration: float | None = None,
                       points: int = DEFAULT_POINTS, on_time: float | None = None, quantum: float = 0.0,
                       step: float | None = None, rtol: float = 1e-9, window: int = 256,
                       limits: Limits | None = None, progress: Progress | None = None) -> Response:
    """Nonlinear closed-loop response: the full equations of motion, the exact pick-off delay and the
    rate quantum (method and accuracy in the module docstring).

    Parameters
    ----------
    model : BoomModel
        The plant (use few modes for long runs: the cost is about 10 us per step and sweep).
    gimbal, wheel : GimbalLoop, WheelLoop or None
    kind, amplitude, duration, points, on_time
        As :func:`linear_response`.  The samples are every ``k``-th integrator step, so ``duration``
        is rounded up to a whole number of steps per sample; a pulse ends at the step nearest
        ``on_time``.
    quantum : float
        Rate quantum ``q`` of the pick-off (rad/s); 0 for none (or ``limits.rate_quantum``).
    step : float, optional
        Integrator step ``h`` (s); default :func:`default_step`.  With a delay, ``h`` is shortened to
        divide it (``delay = m h``).
    rtol : float
        Convergence of the waveform relaxation: every output changes by less than ``rtol`` of its size
        in the last sweep of a window, or the sweeps have stalled at the equations' round-off floor above
        it (up to :data:`ROUND_OFF_LIMIT` ``rtol``; ``method`` then gives the floor).  The accepted sweep's
        own error is about the contraction (1e-3 to 1e-6 a sweep) times that change, far below the step's
        (8e-9 of the default model's response at the default step, 2e-7 at one step a delay, the same at
        1e-10); 1e-9 sits above most of the default model's round-off floor (1e-10 to 2e-9), where 1e-10
        made the sweep count a matter of rounding (261 or 148 at the default step).
    window : int
        Initial window of the relaxation (steps); halved when a window converges slowly, doubled when
        fast.
    limits : Limits, optional
        Actuator and sensor limits (:mod:`reactionboom.limits`): torque and wheel-speed saturation, the
        attitude sensor's quantum; the response's :attr:`Response.limits` says when each was hit.
    progress : callable, optional
        ``progress(done, total, what)`` after each converged window, ``done`` of ``total`` integrator
        steps (:mod:`reactionboom.progress`); ``None`` is silent.

    Returns
    -------
    Response
    """
    check_model(model)
    gimbal, wheel = check_loops(gimbal, wheel)
    kind, amplitude, duration, points, on_time = _check_excitation(kind, amplitude, duration, points, on_time)
    quantum = check_finite("quantum", quantum, nonnegative=True)
    if limits is not None and not isinstance(limits, Limits):
        raise ParameterError(f"limits must be a reactionboom.limits.Limits, got {type(limits).__name__}")
    if limits is not None and limits.rate_quantum is not None:
        if quantum and quantum != limits.rate_quantum:
            raise ParameterError(f"quantum {quantum:g} rad/s and limits.rate_quantum {limits.rate_quantum:g} rad/s "
                                 "differ; give one")
        quantum = limits.rate_quantum
    step = default_step(model, gimbal) if step is None else check_finite("step", step, positive=True)
    loop = _NonlinearLoop(model, gimbal, wheel, quantum=quantum, step=step, limits=limits)
    h = loop.h
    sub = max(1, math.ceil(duration / (points - 1) / h - 1e-9))
    n_steps = sub * (points - 1)
    loop.sub, loop.states = sub, np.zeros((points, loop.nx))
    loop.flags, loop.demand = np.zeros((n_steps + 1, 3), dtype=bool), np.zeros((n_steps + 1, 3))
    w_ext = loop.excitations = _excitation(kind, amplitude, on_time, h, n_steps)
    y_all, sweeps, (floor, at_floor) = _integrate(loop, w_ext, rtol=rtol, window=window, progress=progress)
    y = y_all[::sub]
    signals = {n: y[:, i] for i, n in enumerate(SIGNALS)}
    floor_note = f" ({at_floor} windows at the round-off floor: at most {floor:.1e})" if at_floor else ""
    method = (f"nonlinear equations of motion, exponential integrator, step {h:.4g} s, {sweeps} relaxation sweeps"
              f"{floor_note}; pick-off delay exact ({loop.m} steps), rate quantum {quantum:g} rad/s")
    report = None if limits is None else _limit_report(model, limits, loop)
    return Response(kind, amplitude, on_time, h * sub * np.arange(points), signals, method, nonlinear=True,
                    quantum=quantum, operating_point=_operating_point(model), step=h, limits=report,
                    states=loop.states)


def _limit_report(model: BoomModel, limits: Limits, loop: _NonlinearLoop) -> LimitReport:
    """When and how long each limit set was hit (integrator resolution), the wheel's momentum against its
    capacity."""
    hits = tuple(limit_hit(name, getattr(limits, name), float(loop.demand[:, i].max()), loop.flags[:, i], loop.h)
                 for i, name in enumerate(SATURATIONS) if getattr(limits, name) is not None)
    I_w = model.config.wheel.inertia
    return LimitReport(limits, hits, limits.capacity(I_w), I_w * float(loop.demand[:, 2].max()))


def _excitation(kind: str, amplitude: float, on_time, h: float, n_steps: int) -> np.ndarray:
    """The excitations ``(theta_c, F_J, T_D)`` at the n_steps + 1 integrator points (held over each step)."""
    t = h * np.arange(n_steps + 1)
    w = np.zeros((n_steps + 1, len(KINDS)))
    w[:, list(KINDS).index(kind)] = amplitude if on_time is None else np.where(t + 0.5 * h < on_time, amplitude, 0.0)
    return w


#: A window whose sweeps contracted (a change 100 times smaller than the one before) and then stop contracting
#: (a change within 1/2 to 4 times the one before) has reached the round-off floor of its equations of motion: a
#: contraction cannot stall above its arithmetic's rounding.  It is accepted there, up to this multiple of
#: ``rtol``, and the response's ``method`` says so.  The default model's floor is 1e-10 to 2e-9 of the outputs
#: (its mass matrix's condition is about 1e9); a 30 deg slew reaches it in its first window.
ROUND_OFF_LIMIT = 1e3


def relaxation_verdict(changes, rtol: float) -> str:
    """What a window's sweeps say so far: ``changes`` are the largest relative changes of the outputs between
    successive sweeps (the last one newest).

    ``"converged"``: the last change is at most ``rtol``; ``"floor"``: the sweeps contracted (some change 100
    times smaller than the one before it) and then stalled (the last within 1/2 to 4 times the one before), at
    most :data:`ROUND_OFF_LIMIT` ``rtol``: the round-off floor; ``"diverging"``: the last change grew, after at
    least three; else ``"continue"``.
    """
    err = changes[-1]
    if err <= rtol:
        return "converged"
    if len(changes) < 2:
        return "continue"
    prev = changes[-2]
    contracted = any(b <= 1e-2 * a for a, b in itertools.pairwise(changes[:-1]))
    if contracted and 0.5 * prev <= err <= 4 * prev and err <= ROUND_OFF_LIMIT * rtol:
        return "floor"
    if err > prev and len(changes) > 2:
        return "diverging"
    return "continue"


def _integrate(loop: _NonlinearLoop, w_ext: np.ndarray, *, rtol: float, window: int, max_sweeps: int = 10,
               max_window: int = 4096, relinearize: float = 1e-3, progress: Progress | None = None):
    """Outputs at every integrator point, shape (n_steps + 1, len(SIGNALS)), and the number of sweeps.

    A window is re-linearised at its start when an angle (``theta``, ``beta``) has moved more than
    ``relinearize`` (rad) from the reference, or when the window before needed more than three sweeps.
    """
    n_steps = len(w_ext) - 1
    y_out = np.empty((n_steps + 1, len(SIGNALS)))
    rates = np.zeros(n_steps + 1)
    z0, v0 = np.zeros(loop.n), 0.0
    r0, r_slope = np.zeros(loop.nx), np.zeros(loop.nx)
    du0 = np.zeros(4)
    scale = np.full(len(SIGNALS), 1e-300)
    k0, total, W, slow, floor, at_floor = 0, 0, max(4, int(window)), False, 0.0, 0
    notify(progress, 0, n_steps, "nonlinear response")
    while k0 < n_steps:
        moved = np.max(np.abs(z0[:2] - loop.dx_r[:2])) > relinearize
        if moved or slow:
            loop.linearize_at(z0[: loop.nx], du0)
            r0, r_slope = np.zeros(loop.nx), r_slope * 0.0
        K = min(W, n_steps - k0)
        w = w_ext[k0 : k0 + K + 1]
        r = r0 + np.outer(np.arange(K + 1), r_slope)  # first guess: the remainder extrapolated
        y_prev, changes, converged = None, [], False
        for _ in range(max_sweeps):
            z, y, rate, wv = loop.sweep(z0, w, r, k0, rates, v0)
            total += 1
            if not np.all(np.isfinite(y)):
                break
            size = np.maximum(scale, np.max(np.abs(y), axis=0))
            if y_prev is not None:
                changes.append(float(np.max(np.max(np.abs(y - y_prev), axis=0) / size)))
                verdict = relaxation_verdict(changes, rtol)
                if verdict == "floor":
                    floor, at_floor = max(floor, changes[-1]), at_floor + 1
                if verdict != "continue":
                    converged = verdict != "diverging"
                    break
            y_prev = y
            with np.errstate(all="ignore"):
                r = loop.remainder(z[:, : loop.nx], loop.plant_inputs(z, wv))
        if not converged:
            slow = True
            if W > 2:
                W //= 2
                continue
            raise ConvergenceError(f"the nonlinear integrator did not converge at t = {k0 * loop.h:.6g} s "
                                   f"(window {W} steps); try a smaller step, and check that the loop is stable")
        scale = np.maximum(scale, np.max(np.abs(y), axis=0))
        y_out[k0 : k0 + K + 1] = y
        rates[k0 : k0 + K + 1] = rate
        loop.accept(k0, z)
        z0, v0 = z[-1], wv[-1, len(KINDS)] if loop.external_rate else 0.0
        du = loop.plant_inputs(z, wv)
        loop.keep_tail(z, du)
        du0 = du[-1]
        r0, r_slope = r[-1], r[-1] - r[-2]
        k0 += K
        notify(progress, k0, n_steps, "nonlinear response")
        slow = len(changes) > 2  # more than three sweeps
        if not slow:
            W = min(2 * W, max_window)
    return y_out, total, (floor, at_floor)


# --- linear against nonlinear -------------------------------------------------------------------------
@dataclass(frozen=True)
class Comparison:
    """How a nonlinear response departs from the linear one (same loops, same excitation).

    Attributes
    ----------
    max_error : dict of str -> float
        ``max |y_nonlinear - y_linear|`` per signal (signal units).
    relative_error : dict of str -> float
        That, over the largest linear value of the signal.
    final_error : dict of str -> float
        The difference at the last sample.
    amplitude : float
        The step's size.
    """

    max_error: dict
    relative_error: dict
    final_error: dict
    amplitude: float

    @property
    def attitude_error(self) -> float:
        """``max |theta_nl - theta_lin|`` over the step's amplitude."""
        return self.max_error["theta"] / abs(self.amplitude)


def compare(linear: Response, nonlinear: Response) -> Comparison:
    """Differences between two responses sampled at the same times."""
    if len(linear.time) != len(nonlinear.time) or not np.allclose(linear.time, nonlinear.time, rtol=1e-9, atol=0):
        raise ParameterError("the responses must be sampled at the same times")
    mx, rel, fin = {}, {}, {}
    for n in SIGNALS:
        d = nonlinear[n] - linear[n]
        mx[n] = float(np.max(np.abs(d)))
        size = float(np.max(np.abs(linear[n])))
        rel[n] = mx[n] / size if size > 0 else math.inf if mx[n] > 0 else 0.0
        fin[n] = float(d[-1])
    return Comparison(mx, rel, fin, linear.amplitude)


def matching_linear(model: BoomModel, gimbal, wheel, nonlinear: Response, *, delay: str = "exact") -> Response:
    """The linear response at the samples of ``nonlinear`` (same excitation); ``delay="exact"`` uses the
    same delay line (with the nonlinear integrator's own linear mode: ``r = 0``, no quantum)."""
    if delay == "pade":
        return linear_response(model, gimbal, wheel, kind=nonlinear.kind, amplitude=nonlinear.amplitude,
                               duration=float(nonlinear.time[-1]), points=len(nonlinear.time),
                               on_time=nonlinear.on_time)
    return _linear_on_grid(model, gimbal, wheel, nonlinear)


def _linear_on_grid(model, gimbal, wheel, like: Response) -> Response:
    """The linear loop stepped by the nonlinear integrator (remainder zero, no quantum) at the samples of
    ``like``: the same delay line and holds, so the difference to ``like`` is the nonlinearity alone."""
    gimbal, wheel = check_loops(gimbal, wheel)
    dt = float(like.time[1] - like.time[0])
    loop = _NonlinearLoop(model, gimbal, wheel, quantum=0.0, step=like.step or default_step(model, gimbal))
    sub = max(1, round(dt / loop.h))
    if abs(sub * loop.h - dt) > 1e-9 * dt:
        raise ParameterError("the response's samples are not a whole number of integrator steps")
    n_steps = sub * (len(like.time) - 1)
    w_ext = _excitation(like.kind, like.amplitude, like.on_time, loop.h, n_steps)
    _, y, _, _ = loop.sweep(np.zeros(loop.n), w_ext, np.zeros((n_steps + 1, loop.nx)), 0, np.zeros(n_steps + 1), 0.0)
    y = y[::sub]
    return Response(like.kind, like.amplitude, like.on_time, like.time.copy(),
                    {n: y[:, i] for i, n in enumerate(SIGNALS)}, "linear, pick-off delay exact (delay line)",
                    operating_point=_operating_point(model))


__all__ = [
    "AMPLITUDE_UNITS", "DEFAULT_AMPLITUDES", "DEFAULT_DURATIONS", "DEFAULT_FIRING_S", "KINDS", "SIGNALS",
    "SIGNAL_UNITS", "Comparison", "ConvergenceError", "Response", "compare", "default_step", "linear_response",
    "matching_linear", "nonlinear_response", "settling_time",
]

