"""The two control laws of the reaction-boom satellite: their gains, delay and roll-off filters.

This module holds the laws as data (frozen dataclasses and the one declaration of their parameters,
:data:`LAW_PARAMETERS`); it needs neither python-control nor the plant, so the configuration reader
can use it.  Their interconnection with the plant is :mod:`reactionboom.loops` (which re-exports
every name here).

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
chosen order in every linear system of :mod:`reactionboom.loops` (the order <= 10:
:func:`control.pade` builds polynomials, which is harmless up to there) and exact in
:func:`reactionboom.response.simulate`; the optional roll-off ``F_B`` (low-pass and/or notches,
:class:`RollOff`) acts on the rate path only: the attitude term is the slow horizon-sensor signal.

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
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from . import units
from .errors import ParameterError, check_finite

#: Default order of the Pade approximation of the rate pick-off delay.
DEFAULT_PADE_ORDER = 4
#: Highest Pade order accepted (``control.pade`` works through polynomials; fine up to here).
MAX_PADE_ORDER = 10

_SIDEREAL_RATE = 2.0 * math.pi / units.SIDEREAL_DAY  # rad/s: the geosynchronous orbital rate


# --- the control law's parameters, declared once ---------------------------------------------------
@dataclass(frozen=True)
class LawParameter:
    """One parameter of a control law: its name, unit, loop, and whether the closed loop is affine in it.

    Parameters
    ----------
    name : str
        The name: the field of :class:`GimbalLoop` / :class:`WheelLoop` for gains and the delay, of
        :class:`RollOff` / :class:`Notch` for the filter (``notch_*`` name a field of every notch), and
        the key of the loop's configuration table (``[gimbal_loop]``, ``[wheel_loop]``).
    unit : str
        SI unit (``""`` for a dimensionless number or an integer).  Frequencies are in rad/s.
    loop : str
        ``"gimbal"`` or ``"wheel"``.
    affine : bool
        Whether the closed loop's ``(A, B, C, D)`` is affine in this parameter, every other held
        (checked for each in ``tests/test_loops.py``).  The gains are; the delay is not (its Pade block
        is affine in ``1 / delay``); integers (orders) are structure.
    description : str
        One line saying what it is.
    kind : str
        ``"gain"`` (``K_B``, ``D_B``, ``K_W``, ``D_W``), ``"delay"``, ``"order"`` (an integer: the Pade
        or low-pass order) or ``"filter"`` (a roll-off parameter).
    """

    name: str
    unit: str
    loop: str
    affine: bool
    description: str
    kind: str

    def __post_init__(self):
        if self.loop not in ("gimbal", "wheel"):
            raise ParameterError(f"LawParameter.loop must be 'gimbal' or 'wheel', got {self.loop!r}")
        if self.kind not in ("gain", "delay", "order", "filter"):
            raise ParameterError(f"LawParameter.kind must be gain, delay, order or filter, got {self.kind!r}")

    @property
    def integer(self) -> bool:
        """Whether the parameter is an integer (an order)."""
        return self.kind == "order"

    @property
    def dimension(self) -> tuple[int, int, int] | None:
        """``(mass, length, time)`` exponents of :attr:`unit` (:mod:`reactionboom.units`); ``None`` for
        an integer."""
        if self.integer:
            return None
        return units.dimension_of(self.unit) if self.unit else units.DIMENSIONLESS

    @property
    def table(self) -> str:
        """The configuration table: ``"gimbal_loop"`` or ``"wheel_loop"``."""
        return f"{self.loop}_loop"


def _roll_off_parameters(loop: str, signal: str) -> tuple[LawParameter, ...]:
    return (
        LawParameter("lowpass_frequency", "rad/s", loop, True,
                     f"corner of the Butterworth low-pass on the {signal} (none: no low-pass)", "filter"),
        LawParameter("lowpass_order", "", loop, False, "order of that low-pass (1 or 2)", "order"),
        LawParameter("notch_frequency", "rad/s", loop, True, f"frequency of each notch on the {signal}", "filter"),
        LawParameter("notch_zero_damping", "", loop, True, "numerator damping of each notch (0: infinitely deep)",
                     "filter"),
        LawParameter("notch_pole_damping", "", loop, True, "denominator damping of each notch (sets its width)",
                     "filter"),
    )


#: Every parameter of the two control laws, gimbal loop first, in the order of their configuration
#: tables: the one declaration that the configuration reader and writer, ``--gains``, the root locus
#: and the tuner use.
LAW_PARAMETERS: tuple[LawParameter, ...] = (
    LawParameter("K_B", "N*m/rad", "gimbal", True, "attitude gain", "gain"),
    LawParameter("D_B", "N*m*s", "gimbal", True, "gimbal-rate gain", "gain"),
    LawParameter("delay", "s", "gimbal", False, "delay of the gimbal-rate pick-off", "delay"),
    LawParameter("pade_order", "", "gimbal", False, "order of the Pade approximation of the delay (1..10)", "order"),
    *_roll_off_parameters("gimbal", "gimbal-rate signal"),
    LawParameter("K_W", "N*m/rad", "wheel", True, "torque gain on the boom root's angle", "gain"),
    LawParameter("D_W", "s", "wheel", True, "speed gain: the commanded wheel speed is (theta + eps) / D_W", "gain"),
    *_roll_off_parameters("wheel", "root-angle signal"),
)


def law_parameters(loop: str | None = None, *, kind: str | None = None) -> tuple[LawParameter, ...]:
    """The entries of :data:`LAW_PARAMETERS` of one loop and/or one kind (``None``: all)."""
    return tuple(p for p in LAW_PARAMETERS if loop in (None, p.loop) and kind in (None, p.kind))


def law_parameter(name: str, loop: str | None = None) -> LawParameter:
    """The declaration of ``name`` (a gain or the delay need no ``loop``; a filter parameter does)."""
    found = [p for p in law_parameters(loop) if p.name == name]
    if len(found) != 1:
        where = "" if loop is None else f" of the {loop} loop"
        accepted = ", ".join(dict.fromkeys(p.name for p in law_parameters(loop)))
        raise ParameterError(f"unknown control-law parameter {name!r}{where}; accepted: {accepted}"
                             if not found else f"{name!r} names a parameter of both loops; give the loop")
    return found[0]


#: The loop gains: name -> loop (``K_B``, ``D_B`` gimbal; ``K_W``, ``D_W`` wheel).
LOOP_GAINS = {p.name: p.loop for p in law_parameters(kind="gain")}
#: Units of the gains and the delay.
GAIN_UNITS = {p.name: p.unit for p in (*law_parameters(kind="gain"), *law_parameters(kind="delay"))}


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
        """``F(j omega)`` (complex) at ``omega`` (rad/s): the product of the sections' transfer
        functions, as written in the docstrings of :class:`RollOff` and :class:`Notch`."""
        s = 1j * np.atleast_1d(np.asarray(omega, dtype=float))
        out = np.ones(s.shape, dtype=complex)
        if self.lowpass_frequency is not None:
            w = self.lowpass_frequency
            out *= w / (s + w) if self.lowpass_order == 1 else w**2 / (s**2 + math.sqrt(2.0) * w * s + w**2)
        for n in self.notches:
            w = n.frequency
            out *= (s**2 + 2.0 * n.zero_damping * w * s + w**2) / (s**2 + 2.0 * n.pole_damping * w * s + w**2)
        return out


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


#: Nominal gimbal loop.  Gains from :func:`reactionboom.rigid.rigid_body_gimbal_gains` (2e-4 Hz, damping 0.7) for
#: :func:`reactionboom.nominal`, rounded (4.007e-3 N m/rad, 3.694 N m s); a 0.1 s rate pick-off
#: delay (Pade order 4) and a second-order Butterworth roll-off at 1e-3 Hz, which gain-stabilises
#: every flexible mode.  Unfiltered, the flexible modes tolerate only about 0.07 N m s of rate gain
#: with any delay of 0.1-2 s (:func:`reactionboom.locus.max_rate_gain`; the collocated residues grow
#: like the frequencies), fifty times less than the rigid-body design; filtered, about 12.7 N m s
#: (set by the first flexible mode, nearly independent of the delay), a gain margin of 3.4.
DEFAULT_GIMBAL_LOOP = GimbalLoop(
    K_B=4.0e-3, D_B=3.7, delay=0.1, pade_order=4, roll_off=RollOff(lowpass_frequency=units.HZ * 1e-3, lowpass_order=2)
)
#: Nominal wheel loop.  Gains from :func:`~reactionboom.rigid.rigid_body_wheel_gains` (three times the orbital rate,
#: damping 0.7) for :func:`reactionboom.nominal`, rounded (1.185e-3 N m/rad, 1.94e-2 s), and a
#: second-order Butterworth roll-off of the angle signal at 20 times the (geosynchronous) orbital rate
#: (2.32e-4 Hz, ten times twice the orbital rate, about the gimbal loop's bandwidth).  Without the
#: roll-off the libration closes at 2.4e-4 rad/s with damping 0.69 (the design); with it, at
#: 2.6e-4 rad/s with damping 0.48.
DEFAULT_WHEEL_LOOP = WheelLoop(
    K_W=1.2e-3, D_W=1.9e-2, roll_off=RollOff(lowpass_frequency=20 * _SIDEREAL_RATE, lowpass_order=2)
)



def zero_gains(gimbal: GimbalLoop, wheel: WheelLoop) -> tuple[GimbalLoop, WheelLoop]:
    """The same loops (delays, filters) with every gain zero: the loops open, their states kept."""
    return dataclasses.replace(gimbal, K_B=0.0, D_B=0.0), dataclasses.replace(wheel, K_W=0.0)
