"""The control law's parameters, declared once: name, unit, loop, whether the closed loop is affine in it.

Bottom layer (it imports only :mod:`reactionboom.units` and :mod:`reactionboom.errors`): the loops
(:mod:`reactionboom.loops`, which re-exports every name here), the configuration tables
(:mod:`reactionboom.config.loop_tables`), the command line's ``--gains``, the root locus and the tuner
read this one declaration.  The control laws themselves: docs/model.md, "Control laws".
"""

from __future__ import annotations

from dataclasses import dataclass

from . import units
from .errors import ParameterError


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


