"""The two control loops of the reaction-boom satellite, as named python-control systems.

**One rule for every function that takes the laws** (``gimbal=``, ``wheel=``: :func:`closed_loop`,
:func:`loop_transfer`, :func:`reactionboom.locus.closed_loop_poles`, :func:`reactionboom.locus.root_locus`,
:func:`reactionboom.response.linear_response`, ``nonlinear_response``, :func:`reactionboom.margins.margins`,
:func:`reactionboom.nyquist.nyquist`, :func:`reactionboom.tuning.pole_groups`): a law not given is open
(``None``: zero torque); the defaults :data:`DEFAULT_GIMBAL_LOOP` and :data:`DEFAULT_WHEEL_LOOP` are used only
where passed.  The tuners alone hold the loop they do not tune at its default law unless told otherwise.

Control laws (the paper's, signs fixed by the physics and checked in ``tests/test_loops.py``)
---------------------------------------------------------------------------------------------
Gimbal loop (the attitude loop; horizon sensor and gimbal-rate pick-off)::

    T_B = K_B (theta - theta_c) - D_B eps_dot_measured,     eps_dot_measured = F_B(s) e^{-s tau} eps_dot

Torquing the gimbal positively turns the boom one way (+beta) and the vehicle the other, so a positive
attitude error needs a positive torque: ``+K_B (theta - theta_c)``.  The gimbal rate ``eps_dot`` is
collocated with ``T_B`` (virtual work ``T_B d eps``), so ``eps_dot / T_B`` is positive real and
``-D_B eps_dot`` damps.  With zero momentum the rigid vehicle-boom pair obeys
``J_rel eps_dd + D_B eps_dot + r K_B eps = 0`` (see
:meth:`reactionboom.rigid.RigidBodySynthesis.gimbal_gains`): stable for ``K_B, D_B > 0``; a negative
``K_B`` gives a real unstable pole, a negative ``D_B`` an unstable pair (the tests check all three).
``K_B`` is in N m/rad, ``D_B`` in N m s.  The pick-off's delay ``tau`` is a Pade approximation of
chosen order in every linear system of this module (the order <= 10: :func:`control.pade` builds
polynomials, which is harmless up to there) and exact in :func:`reactionboom.response.simulate`; the
optional roll-off ``F_B`` (low-pass and/or notches, :class:`RollOff`) acts on
the rate path only: the attitude term is the slow horizon-sensor signal.

Wheel loop (damps the gravity-gradient librations; paper: ``T_W = K_W (theta + eps - D_W omega_w)``)::

    T_W = K_W (F_W(s) (theta + eps) - D_W omega_w)

``theta + eps`` is the angle of the boom's root from the local vertical.  The loop commands the wheel
speed ``(theta + eps) / D_W`` through a speed loop of torque gain ``K_W D_W`` (N m per rad/s).  On the
wheel (``I_w (omega_w_dot + theta_dd) = T_W``, vehicle held by the gimbal loop) it gives
``T_W = (I_w / D_W) s phi / (1 + tau_w s)`` with ``tau_w = I_w / (K_W D_W)``: the reaction ``-T_W`` on
vehicle-plus-boom is a damping torque of coefficient ``I_w / D_W`` (N m s) on the root angle, rolled
off above ``1 / tau_w``.  Positive ``K_W`` and ``D_W`` damp the librations; either sign reversed
makes them unstable (tested).  ``K_W`` is in N m/rad, ``D_W`` in s (rad of root angle per rad/s of
wheel speed).  ``F_W`` is the optional roll-off on the angle signal.

Signals of :func:`closed_loop`: inputs ``theta_c`` (rad), ``F_J`` (N), ``T_D`` (N m); outputs the
plant's ``theta, beta, eps, eps_dot, delta, omega_w`` and the torques ``T_B, T_W`` (N m); internal
signals ``eps_dot_delayed``, ``eps_dot_measured``, ``root_angle`` (``theta + eps``),
``root_angle_measured`` can be asked for as outputs too.

The control law's parameters are declared once in :mod:`reactionboom.law` (re-exported here); the
rigid-body synthesis of both loops is :mod:`reactionboom.rigid` (:func:`rigid_body_gimbal_gains`,
:func:`rigid_body_wheel_gains` re-exported here).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, field

import control
import numpy as np
import scipy.linalg
from control.iosys import common_timebase

from . import units
from .errors import ParameterError, check_finite
from .frequency import Resolvent
from .law import (  # noqa: F401 - the declaration, re-exported (reactionboom.loops.LAW_PARAMETERS ...)
    GAIN_UNITS,
    LAW_PARAMETERS,
    LOOP_GAINS,
    LawParameter,
    law_parameter,
    law_parameters,
)
from .model import OUTPUTS
from .rigid import (  # noqa: F401 - re-exported (reactionboom.loops.rigid_body_gimbal_gains ...)
    RigidBodySynthesis,
    rigid_body,
    rigid_body_gimbal_gains,
    rigid_body_wheel_gains,
)
from .spectrum import momentum_rows, structured_eigvals
from .statespace import BoomModel, Pole

#: Default order of the Pade approximation of the rate pick-off delay.
DEFAULT_PADE_ORDER = 4
#: Highest Pade order accepted (``control.pade`` works through polynomials; fine up to here).
MAX_PADE_ORDER = 10
#: External inputs of the closed loop.
CLOSED_LOOP_INPUTS = ("theta_c", "F_J", "T_D")
#: Default outputs of the closed loop: the plant's outputs and the two control torques.
CLOSED_LOOP_OUTPUTS = (*OUTPUTS, "T_B", "T_W")
#: Sensor-error inputs of the closed loop (zero unless listed in ``inputs``): the attitude sensor's
#: ``theta_noise`` (rad, read by both loops) and the rate pick-off's ``eps_dot_noise`` (rad/s, before
#: its delay and roll-off).
SENSOR_INPUTS = ("theta_noise", "eps_dot_noise")
#: Internal signals that may also be asked for as outputs.
INTERNAL_SIGNALS = ("eps_dot_delayed", "eps_dot_measured", "root_angle", "root_angle_measured")

_SIDEREAL_RATE = 2.0 * math.pi / units.SIDEREAL_DAY  # rad/s: the geosynchronous orbital rate


# --- the control law's parameters: declared once in reactionboom.law (bottom layer, so the configuration
# reader uses the same declaration without importing python-control); re-exported here.


# --- roll-off filters ------------------------------------------------------------------------------
@dataclass(frozen=True)
class Notch:
    """Two-pole two-zero notch ``(s^2 + 2 zeta_z w_n s + w_n^2) / (s^2 + 2 zeta_p w_n s + w_n^2)``.

    Parameters
    ----------
    frequency : float
        Notch frequency ``w_n`` (rad/s).
    zero_damping : float
        Numerator damping ``zeta_z`` (0 = infinitely deep notch); default 0.02.
    pole_damping : float
        Denominator damping ``zeta_p`` (sets the width); default 0.5.
    """

    frequency: float
    zero_damping: float = 0.02
    pole_damping: float = 0.5

    def __post_init__(self):
        object.__setattr__(self, "frequency", check_finite("notch frequency", self.frequency, positive=True))
        object.__setattr__(
            self, "zero_damping", check_finite("notch zero_damping", self.zero_damping, nonnegative=True)
        )
        object.__setattr__(
            self, "pole_damping", check_finite("notch pole_damping", self.pole_damping, positive=True)
        )


@dataclass(frozen=True)
class RollOff:
    """Roll-off filter of a loop: an optional Butterworth low-pass and any number of notches.

    Parameters
    ----------
    lowpass_frequency : float or None
        Low-pass corner frequency ``w_c`` (rad/s); ``None`` for no low-pass.
    lowpass_order : int
        1 (``w_c / (s + w_c)``) or 2 (``w_c^2 / (s^2 + sqrt(2) w_c s + w_c^2)``).
    notches : tuple of Notch
        Notches in series with the low-pass.

    Examples
    --------
    >>> f = RollOff(lowpass_frequency=2 * math.pi * 1e-3)   # second-order Butterworth at 1 mHz
    >>> f.n_states
    2
    """

    lowpass_frequency: float | None = None
    lowpass_order: int = 2
    notches: tuple[Notch, ...] = field(default=())

    def __post_init__(self):
        if self.lowpass_frequency is not None:
            object.__setattr__(
                self, "lowpass_frequency",
                check_finite("roll-off lowpass_frequency", self.lowpass_frequency, positive=True),
            )
        if isinstance(self.lowpass_order, bool) or self.lowpass_order not in (1, 2):
            raise ParameterError(f"roll-off lowpass_order must be 1 or 2, got {self.lowpass_order!r}")
        notches = tuple(self.notches) if isinstance(self.notches, list | tuple) else None
        if notches is None or not all(isinstance(n, Notch) for n in notches):
            raise ParameterError(f"roll-off notches must be a tuple of Notch, got {self.notches!r}")
        object.__setattr__(self, "notches", notches)

    @property
    def n_states(self) -> int:
        return (0 if self.lowpass_frequency is None else self.lowpass_order) + 2 * len(self.notches)

    def blocks(self) -> list[tuple[str, tuple]]:
        """``[(name, (A, B, C, D)), ...]``: the SISO sections in series, well scaled (entries ~ w)."""
        out = []
        if self.lowpass_frequency is not None:
            w = self.lowpass_frequency
            if self.lowpass_order == 1:
                abcd = (np.array([[-w]]), np.array([[w]]), np.array([[1.0]]), np.zeros((1, 1)))
            else:  # x1 = y, x2 = y_dot / w
                abcd = (np.array([[0.0, w], [-w, -math.sqrt(2.0) * w]]), np.array([[0.0], [w]]),
                        np.array([[1.0, 0.0]]), np.zeros((1, 1)))
            out.append(("lowpass", abcd))
        for k, n in enumerate(self.notches, 1):
            w, zz, zp = n.frequency, n.zero_damping, n.pole_damping
            # y = u + 2 (zeta_z - zeta_p) x2 with x2 / u = w s / (s^2 + 2 zeta_p w s + w^2)
            abcd = (np.array([[0.0, w], [-w, -2.0 * zp * w]]), np.array([[0.0], [w]]),
                    np.array([[0.0, 2.0 * (zz - zp)]]), np.ones((1, 1)))
            out.append((f"notch{k}", abcd))
        return out

    def state_space(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, list[str]]:
        """``(A, B, C, D, state names)`` of the sections of :meth:`blocks` in series (SISO)."""
        return _series(self.blocks())

    def frequency_response(self, omega) -> np.ndarray:
        """``F(j omega)`` (complex) at ``omega`` (rad/s), by the package's one resolvent
        (:class:`reactionboom.frequency.Resolvent`) of :meth:`state_space`."""
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        A, B, C, D, _ = self.state_space()
        return Resolvent.from_matrices(A, B, C, D)(omega)[0, 0]


def _series(blocks):
    """Series connection of SISO ``(name, (A, B, C, D))`` sections: ``(A, B, C, D, state names)``."""
    A, B, C, D = np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.ones((1, 1))
    names: list[str] = []
    for name, (A2, B2, C2, D2) in blocks:
        n1, n2 = A.shape[0], A2.shape[0]
        A = np.block([[A, np.zeros((n1, n2))], [B2 @ C, A2]])
        B = np.vstack([B, B2 @ D])
        C = np.hstack([D2 @ C, C2])
        D = D2 @ D
        names += [f"{name}_{k + 1}" for k in range(n2)]
    return A, B, C, D, names




# --- the loops -------------------------------------------------------------------------------------
def _check_roll_off(name: str, roll_off):
    if roll_off is not None and not isinstance(roll_off, RollOff):
        raise ParameterError(f"{name}.roll_off must be a RollOff or None, got {type(roll_off).__name__}")


@dataclass(frozen=True)
class GimbalLoop:
    """Gains and filters of the gimbal loop ``T_B = K_B (theta - theta_c) - D_B eps_dot_measured``.

    Parameters
    ----------
    K_B : float
        Attitude gain (N m/rad).
    D_B : float
        Gimbal-rate gain (N m s).
    delay : float
        Delay of the rate pick-off (s), >= 0.
    pade_order : int
        Order of the Pade approximation of the delay in linear systems (1..10).
    roll_off : RollOff or None
        Roll-off filter on the rate path.
    """

    K_B: float
    D_B: float
    delay: float = 0.0
    pade_order: int = DEFAULT_PADE_ORDER
    roll_off: RollOff | None = None

    def __post_init__(self):
        object.__setattr__(self, "K_B", check_finite("gimbal_loop.K_B", self.K_B))
        object.__setattr__(self, "D_B", check_finite("gimbal_loop.D_B", self.D_B))
        object.__setattr__(self, "delay", check_finite("gimbal_loop.delay", self.delay, nonnegative=True))
        order = self.pade_order
        if isinstance(order, bool) or not isinstance(order, int | np.integer) or not 1 <= order <= MAX_PADE_ORDER:
            raise ParameterError(
                f"gimbal_loop.pade_order must be an integer from 1 to {MAX_PADE_ORDER}, got {order!r}"
            )
        object.__setattr__(self, "pade_order", int(order))
        _check_roll_off("gimbal_loop", self.roll_off)


@dataclass(frozen=True)
class WheelLoop:
    """Gains and filter of the wheel loop ``T_W = K_W (F_W (theta + eps) - D_W omega_w)``.

    Parameters
    ----------
    K_W : float
        Torque gain on the boom root's angle from the local vertical (N m/rad).
    D_W : float
        Speed gain (s): the commanded wheel speed is ``(theta + eps) / D_W``.
    roll_off : RollOff or None
        Roll-off filter on the angle signal.
    """

    K_W: float
    D_W: float
    roll_off: RollOff | None = None

    def __post_init__(self):
        object.__setattr__(self, "K_W", check_finite("wheel_loop.K_W", self.K_W))
        object.__setattr__(self, "D_W", check_finite("wheel_loop.D_W", self.D_W))
        _check_roll_off("wheel_loop", self.roll_off)


#: The gimbal loop open (gimbal free): no torque.
GIMBAL_OPEN = GimbalLoop(K_B=0.0, D_B=0.0)
#: The wheel loop open (wheel free).
WHEEL_OPEN = WheelLoop(K_W=0.0, D_W=0.0)


def check_loops(gimbal, wheel) -> tuple[GimbalLoop, WheelLoop]:
    """``(gimbal, wheel)`` with ``None`` replaced by the open loop, after checking the types."""
    gimbal = GIMBAL_OPEN if gimbal is None else gimbal
    wheel = WHEEL_OPEN if wheel is None else wheel
    if not isinstance(gimbal, GimbalLoop):
        raise ParameterError(f"gimbal must be a GimbalLoop or None, got {type(gimbal).__name__}")
    if not isinstance(wheel, WheelLoop):
        raise ParameterError(f"wheel must be a WheelLoop or None, got {type(wheel).__name__}")
    return gimbal, wheel


#: Nominal gimbal loop.  Gains from :func:`rigid_body_gimbal_gains` (2e-4 Hz, damping 0.7) for
#: :func:`reactionboom.nominal`, rounded (4.007e-3 N m/rad, 3.694 N m s); a 0.1 s rate pick-off
#: delay (Pade order 4) and a second-order Butterworth roll-off at 1e-3 Hz, which gain-stabilises
#: every flexible mode.  Unfiltered, the flexible modes tolerate only about 0.07 N m s of rate gain
#: with any delay of 0.1-2 s (:func:`reactionboom.locus.max_rate_gain`; the collocated residues grow
#: like the frequencies), fifty times less than the rigid-body design; filtered, about 12.7 N m s
#: (set by the first flexible mode, nearly independent of the delay), a gain margin of 3.4.
DEFAULT_GIMBAL_LOOP = GimbalLoop(
    K_B=4.0e-3, D_B=3.7, delay=0.1, pade_order=4, roll_off=RollOff(lowpass_frequency=units.HZ * 1e-3, lowpass_order=2)
)
#: Nominal wheel loop.  Gains from :func:`rigid_body_wheel_gains` (three times the orbital rate,
#: damping 0.7) for :func:`reactionboom.nominal`, rounded (1.185e-3 N m/rad, 1.94e-2 s), and a
#: second-order Butterworth roll-off of the angle signal at 20 times the (geosynchronous) orbital rate
#: (2.32e-4 Hz, ten times twice the orbital rate, about the gimbal loop's bandwidth).  Without the
#: roll-off the libration closes at 2.4e-4 rad/s with damping 0.69 (the design); with it, at
#: 2.6e-4 rad/s with damping 0.48.
DEFAULT_WHEEL_LOOP = WheelLoop(
    K_W=1.2e-3, D_W=1.9e-2, roll_off=RollOff(lowpass_frequency=20 * _SIDEREAL_RATE, lowpass_order=2)
)




def check_model(model) -> BoomModel:
    if not isinstance(model, BoomModel):
        raise ParameterError(f"model must be a reactionboom BoomModel, got {type(model).__name__}")
    return model


# --- state-space blocks ------------------------------------------------------------------------------
def pade_delay(delay: float, order: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(A, B, C, D)`` of the ``[order/order]`` Pade approximation of ``exp(-s delay)``.

    Built for the unit delay (:func:`control.pade`, companion form, balanced) and time-scaled
    (``A / delay``, ``B / delay``), so the coefficients do not grow with the delay.  It is all-pass:
    ``|P(j w)| = 1`` exactly; ``|P(j w) - exp(-j w delay)|`` is the classical remainder
    ``(n!)^2 / ((2n)! (2n+1)!) (w delay)^(2n+1)`` to leading order and stays below it for
    ``w delay <= 2n`` (tested for n = 1..10); it reaches 1 % near ``w delay = 1.4 n`` (n >= 4; 0.5 for n = 1).
    """
    delay = check_finite("delay", delay, positive=True)
    if isinstance(order, bool) or not isinstance(order, int | np.integer) or not 1 <= order <= MAX_PADE_ORDER:
        raise ParameterError(f"Pade order must be an integer from 1 to {MAX_PADE_ORDER}, got {order!r}")
    num, den = control.pade(1.0, int(order))
    num, den = np.asarray(num, float) / den[0], np.asarray(den, float) / den[0]
    n = len(den) - 1
    d = num[0]
    rem = num - d * den  # strictly proper remainder (degree < n)
    A = np.zeros((n, n))
    A[0, :] = -den[1:]
    A[1:, :-1] = np.eye(n - 1)
    B = np.zeros((n, 1))
    B[0, 0] = 1.0
    C = rem[1:][None, :].copy()
    _, (scale, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    A = A * scale[None, :] / scale[:, None]
    B = B / scale[:, None]
    C = C * scale[None, :]
    return A / delay, B / delay, C, np.array([[d]])


def _siso(abcd, name: str, input_name: str, output_name: str, state_names) -> control.StateSpace:
    A, B, C, D = abcd
    return control.ss(A, B, C, D, inputs=[input_name], outputs=[output_name], states=list(state_names), name=name)


def _gain(D, inputs, output: str, name: str) -> control.StateSpace:
    return control.ss(np.zeros((0, 0)), np.zeros((0, len(inputs))), np.zeros((1, 0)), np.atleast_2d(D),
                      inputs=list(inputs), outputs=[output], name=name)


def _rate_path(gimbal: GimbalLoop, *, exact_delay: bool = False) -> tuple[list, str]:
    """Blocks from ``eps_dot`` to the rate signal the gimbal controller reads, and that signal's name."""
    blocks, signal = [], "eps_dot"
    if not exact_delay:  # the pick-off reads eps_dot + eps_dot_noise (an input, zero unless asked for)
        blocks.append(_gain([[1.0, 1.0]], ["eps_dot", "eps_dot_noise"], "eps_dot_sensed", "rate_sensor"))
        signal = "eps_dot_sensed"
    if gimbal.delay > 0.0:
        if exact_delay:
            signal = "eps_dot_delayed"  # an external input, fed by the simulation's delay line
        else:
            A, B, C, D = pade_delay(gimbal.delay, gimbal.pade_order)
            blocks.append(_siso((A, B, C, D), "rate_delay", signal, "eps_dot_delayed",
                                [str(k + 1) for k in range(A.shape[0])]))
            signal = "eps_dot_delayed"
    return blocks, _filtered(blocks, gimbal.roll_off, "rate_filter", signal, "eps_dot_measured")


def _angle_path(wheel: WheelLoop) -> tuple[list, str]:
    blocks = [_gain([[1.0, 1.0, 1.0]], ["theta", "eps", "theta_noise"], "root_angle", "root_angle_sensor")]
    return blocks, _filtered(blocks, wheel.roll_off, "angle_filter", "root_angle", "root_angle_measured")


def _filtered(blocks: list, roll_off: RollOff | None, name: str, signal: str, output: str) -> str:
    """Append the roll-off block ``name`` (``signal`` -> ``output``) when there is one; the signal after it."""
    if roll_off is None or not roll_off.n_states:
        return signal
    A, B, C, D, names = roll_off.state_space()
    blocks.append(_siso((A, B, C, D), name, signal, output, names))
    return output


def _blocks(model, gimbal, wheel, *, break_at=None, exact_delay=False):
    """Plant and controller blocks, in state order: plant, rate delay, rate filter, angle filter."""
    plant = model.linearize()
    rate_blocks, rate_signal = _rate_path(gimbal, exact_delay=exact_delay)
    angle_blocks, angle_signal = _angle_path(wheel)
    sign_B = -1.0 if break_at == "gimbal" else 1.0
    sign_W = -1.0 if break_at == "wheel" else 1.0
    out_B = "L_gimbal" if break_at == "gimbal" else "T_B"
    out_W = "L_wheel" if break_at == "wheel" else "T_W"
    gimbal_ctrl = _gain(sign_B * np.array([[gimbal.K_B, -gimbal.K_B, -gimbal.D_B, gimbal.K_B]]),
                        ["theta", "theta_c", rate_signal, "theta_noise"], out_B, "gimbal_controller")
    wheel_ctrl = _gain(sign_W * np.array([[wheel.K_W, -wheel.K_W * wheel.D_W]]),
                       [angle_signal, "omega_w"], out_W, "wheel_controller")
    dynamic = [plant, *rate_blocks, *[b for b in angle_blocks if b.nstates]]
    static = [gimbal_ctrl, wheel_ctrl, *[b for b in angle_blocks if not b.nstates]]
    return dynamic + static


def connect(blocks, inputs, outputs, name: str) -> control.StateSpace:
    """Linear blocks joined on signal names, as :func:`control.interconnect` joins them, in closed form.

    Every block input named like a block output is fed by it; an input named in ``inputs`` is an external
    input (feeding every block input of that name); any other block input is zero.  With the blocks
    stacked (``x' = A x + B u``, ``y = C x + D u``) and ``u = M y + N r``, the algebraic loop is solved
    once, ``y = L (C x + D N r)`` with ``L = (I - D M)^-1``, and

        ``A + B M L C``,  ``B (M L D N + N)``,  ``S L C``,  ``S L D N``

    (``S`` selects ``outputs``).  python-control builds the same matrices by linearising the joined
    system numerically, one state at a time (about 13 ms for the closed loop of the default model, with
    a finite difference's two roundings per entry); here it is one solve of the size of the static
    signals (``tests/test_loops.py`` holds the two to that rounding).  States are named
    ``<block>_<state>``, in block order, as python-control names them.  Continuous or discrete blocks
    (all with one ``dt``); the loop is affine in the blocks' ``A``, so joining the blocks' ``A - I``
    gives the loop's ``A - I``.
    """
    known_in = {s for b in blocks for s in b.input_labels} - {s for b in blocks for s in b.output_labels}
    known_out = [s for b in blocks for s in b.output_labels]
    for s in inputs:
        if s not in known_in:
            raise ParameterError(f"unknown closed-loop input {s!r}; accepted: {', '.join(sorted(known_in))}")
    for names, kind in ((inputs, "input"), (outputs, "output")):
        if len(set(names)) != len(names):
            raise ParameterError(f"closed-loop {kind}s must be distinct, got {list(names)}")
    for s in outputs:
        if s not in known_out:
            raise ParameterError(f"unknown closed-loop output {s!r}; accepted: {', '.join(sorted(set(known_out)))}")
    if len(set(known_out)) != len(known_out):
        raise ValueError(f"blocks {[b.name for b in blocks]} have outputs of the same name")
    dt = functools.reduce(common_timebase, [b.dt for b in blocks])  # raises on different sampling times
    A = scipy.linalg.block_diag(*[b.A for b in blocks])
    B = scipy.linalg.block_diag(*[b.B for b in blocks])
    C = scipy.linalg.block_diag(*[b.C for b in blocks])
    D = scipy.linalg.block_diag(*[b.D for b in blocks])
    n_y = len(known_out)
    where = {s: i for i, s in enumerate(known_out)}
    block_in = [s for b in blocks for s in b.input_labels]
    M = np.zeros((len(block_in), n_y))
    N = np.zeros((len(block_in), len(inputs)))
    external = {s: j for j, s in enumerate(inputs)}
    for i, s in enumerate(block_in):
        if s in where:
            M[i, where[s]] = 1.0
        elif s in external:
            N[i, external[s]] = 1.0
    L = np.linalg.solve(np.eye(n_y) - D @ M, np.hstack([C, D @ N]))  # y = L[:, :n] x + L[:, n:] r
    n = A.shape[0]
    LC, LDN = L[:, :n], L[:, n:]
    S = [where[s] for s in outputs]
    states = [f"{b.name}_{s}" for b in blocks for s in b.state_labels]
    return control.ss(A + B @ (M @ LC), B @ (M @ LDN + N), LC[S], LDN[S], dt, inputs=list(inputs),
                      outputs=list(outputs), states=states, name=name)


def closed_loop(model: BoomModel, gimbal: GimbalLoop | None = None, wheel: WheelLoop | None = None, *,
                inputs=CLOSED_LOOP_INPUTS, outputs=CLOSED_LOOP_OUTPUTS, delay_input: bool = False,
                name: str = "closed_loop") -> control.StateSpace:
    """The satellite with its loops closed, its blocks joined on signal names (:func:`connect`).

    Parameters
    ----------
    model : BoomModel
        The plant.
    gimbal, wheel : GimbalLoop, WheelLoop or None
        The loops; ``None`` leaves a loop open (zero torque).
    inputs, outputs : sequence of str
        Signal names (defaults :data:`CLOSED_LOOP_INPUTS`, :data:`CLOSED_LOOP_OUTPUTS`; also
        :data:`INTERNAL_SIGNALS` as outputs; :data:`SENSOR_INPUTS` as inputs).
    delay_input : bool
        Leave the rate pick-off's delay out (when the gimbal loop has one): its output
        ``eps_dot_delayed`` is then an input of the loop, to be listed in ``inputs`` (the delay-free
        loop that :func:`reactionboom.response.simulate` steps with a delay line).
    name : str
        The system's name.

    Returns
    -------
    control.StateSpace
        States: the plant's, then the Pade delay's, the rate filter's and the angle filter's.

    Examples
    --------
    >>> import reactionboom as rb
    >>> model = rb.BoomModel(rb.nominal(), n_modes=4)
    >>> sys = closed_loop(model, DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP)
    >>> sys.input_labels, sys.output_labels[-2:]
    (['theta_c', 'F_J', 'T_D'], ['T_B', 'T_W'])
    """
    check_model(model)
    gimbal, wheel = check_loops(gimbal, wheel)
    return connect(_blocks(model, gimbal, wheel, exact_delay=delay_input), inputs, outputs, name)


def loop_transfer(model: BoomModel, loop: str = "gimbal", gimbal: GimbalLoop | None = None,
                  wheel: WheelLoop | None = None) -> control.StateSpace:
    """The loop transfer ``L`` broken at the plant input of one loop, the other loop closed.

    ``L`` maps the torque injected at the plant input (``T_B`` or ``T_W``) to minus the torque the
    controller returns, so the closed loop is ``control.feedback(L, 1)`` (negative feedback, ``1 + L``).
    Its output is named ``L_gimbal`` or ``L_wheel``.
    """
    check_model(model)
    gimbal, wheel = check_loops(gimbal, wheel)
    if loop not in ("gimbal", "wheel"):
        raise ParameterError(f"loop must be 'gimbal' or 'wheel', got {loop!r}")
    blocks = _blocks(model, gimbal, wheel, break_at=loop)
    u, y = ("T_B", "L_gimbal") if loop == "gimbal" else ("T_W", "L_wheel")
    return connect(blocks, [u], [y], f"loop_{loop}")


# --- labelled closed-loop poles -------------------------------------------------------------------------
def controller_poles(gimbal: GimbalLoop, wheel: WheelLoop) -> list[Pole]:
    """Poles of the controller blocks, labelled ``"delay"`` (Pade) or ``"filter"``, in state order."""
    out = []
    for block in _rate_path(gimbal)[0] + _angle_path(wheel)[0]:
        if block.nstates:
            label = "delay" if block.name == "rate_delay" else "filter"
            out += [Pole(complex(p), label) for p in structured_eigvals(block.A)]
    return out


def open_loop_poles(model: BoomModel, gimbal=None, wheel=None) -> list[Pole]:
    """Poles of the closed-loop structure with every gain zero: the plant's (labelled by mode), then
    the controller's (``"delay"``, ``"filter"``)."""
    gimbal, wheel = check_loops(gimbal, wheel)
    return model.poles() + controller_poles(gimbal, wheel)


def state_matrix_poles(model: BoomModel, A, *, refine: bool = True) -> np.ndarray:
    """Eigenvalues (1/s) of a state matrix of this module's systems (the plant's states first:
    :func:`closed_loop`, :func:`loop_transfer`, their feedback), the conserved momentum removed exactly.

    :func:`reactionboom.spectrum.structured_eigvals` with the rows of
    :func:`reactionboom.spectrum.momentum_rows`: the cyclic states and the conserved momenta give exact
    zeros, the poles next to the origin are refined (``refine``; see docs/numerical-methods.md, 'Poles
    next to the conserved momentum').
    """
    A = np.asarray(A, dtype=float)
    rows, names = momentum_rows(check_model(model).dynamics, A)
    return structured_eigvals(A, conserved=rows, conserved_names=names, refine=refine)


def zero_gains(gimbal: GimbalLoop, wheel: WheelLoop) -> tuple[GimbalLoop, WheelLoop]:
    """The same loops (delays, filters) with every gain zero: the loops open, their states kept."""
    return dataclasses.replace(gimbal, K_B=0.0, D_B=0.0), dataclasses.replace(wheel, K_W=0.0)
