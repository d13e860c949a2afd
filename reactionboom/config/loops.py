"""The control loops of a configuration file as :class:`~reactionboom.loops.GimbalLoop` and
:class:`~reactionboom.loops.WheelLoop`, and the loops written back as tables.

This module sits at the loops layer (it imports :mod:`reactionboom.loops`, hence python-control); the
tables themselves are read and written by :mod:`reactionboom.config.loop_tables` at the bottom layer, as
plain validated values.  Here those values are merged over a base loop and built into the objects (and
back): ``loops_from_dict``, ``load_loops``, ``loop_table``, ``loops_toml``.
"""

from __future__ import annotations

import dataclasses

from ..errors import ConfigError, ParameterError
from ..law import law_parameters
from ..loops import DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP, GimbalLoop, Notch, RollOff, WheelLoop
from .loop_tables import FILTER_KEYS, LOOP_TABLES, loop_table_text, loop_tables
from .reading import read_toml, remap_error


def _roll_off(values: dict, base: RollOff | None) -> RollOff | None:
    if not any(k in values for k in FILTER_KEYS):
        return base
    base = RollOff() if base is None else base
    notches = base.notches
    if "notch_frequency" in values:
        freqs = values["notch_frequency"]

        def each(key, default):
            given = values.get(key, [default])
            return given * len(freqs) if len(given) == 1 else given

        notches = tuple(Notch(f, z, p) for f, z, p in zip(
            freqs, each("notch_zero_damping", Notch.zero_damping), each("notch_pole_damping", Notch.pole_damping),
            strict=True))
    return RollOff(lowpass_frequency=values.get("lowpass_frequency", base.lowpass_frequency),
                   lowpass_order=values.get("lowpass_order", base.lowpass_order), notches=notches)


def apply_loop_values(values: dict, base, *, source: str = "<config>", table: str | None = None, raw=None):
    """``base`` (a loop) with the validated table ``values`` of :func:`~reactionboom.config.loop_tables.loop_values`
    applied: its own fields replaced, its roll-off merged (filter keys not given come from ``base``)."""
    table = table or ("gimbal_loop" if isinstance(base, GimbalLoop) else "wheel_loop")
    fields = {k: v for k, v in values.items() if k not in FILTER_KEYS}
    try:
        return dataclasses.replace(base, roll_off=_roll_off(values, base.roll_off), **fields)
    except ParameterError as exc:
        raise remap_error(source, table, values if raw is None else raw, exc) from None


def loops_from_dict(data: dict, *, source: str = "<config>", gimbal: GimbalLoop | None = None,
                    wheel: WheelLoop | None = None) -> tuple[GimbalLoop, WheelLoop]:
    """``(GimbalLoop, WheelLoop)`` from parsed TOML; what the tables do not give comes from ``gimbal`` and
    ``wheel`` (default :data:`~reactionboom.loops.DEFAULT_GIMBAL_LOOP`,
    :data:`~reactionboom.loops.DEFAULT_WHEEL_LOOP`).  The keys: :mod:`reactionboom.config.loop_tables`.
    Errors name the file, the key, the value and what is accepted.
    """
    gimbal = DEFAULT_GIMBAL_LOOP if gimbal is None else gimbal
    wheel = DEFAULT_WHEEL_LOOP if wheel is None else wheel
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: expected tables, got {data!r}")
    values = loop_tables(source, data)
    return loops_from_values(values, source=source, gimbal=gimbal, wheel=wheel, raw=data)


def loops_from_values(values: dict, *, source: str = "<config>", gimbal: GimbalLoop | None = None,
                      wheel: WheelLoop | None = None, raw=None) -> tuple[GimbalLoop, WheelLoop]:
    """The loops of already validated table values (``{"gimbal_loop": {...}, "wheel_loop": {...}}``)."""
    out = []
    for table, base in zip(LOOP_TABLES, (DEFAULT_GIMBAL_LOOP if gimbal is None else gimbal,
                                         DEFAULT_WHEEL_LOOP if wheel is None else wheel), strict=True):
        given = values.get(table)
        out.append(base if given is None else apply_loop_values(
            given, base, source=source, table=table, raw=None if raw is None else raw.get(table)))
    return out[0], out[1]


def load_loops(path=None) -> tuple[GimbalLoop, WheelLoop]:
    """The loops of a configuration file's ``[gimbal_loop]`` and ``[wheel_loop]`` tables (the other tables
    are :func:`reactionboom.load_config`'s); ``None`` gives the defaults."""
    if path is None:
        return DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP
    return loops_from_dict(read_toml(path), source=str(path))


def loop_table(loop) -> dict:
    """A loop as the entries of its configuration table (SI numbers: rad/s for frequencies; a loop
    without a low-pass has ``lowpass_frequency`` ``None``, written ``"none"``)."""
    if not isinstance(loop, GimbalLoop | WheelLoop):
        raise ParameterError(f"expected a GimbalLoop or WheelLoop, got {type(loop).__name__}")
    which = "gimbal" if isinstance(loop, GimbalLoop) else "wheel"
    out = {p.name: getattr(loop, p.name) for p in law_parameters(which) if p.name not in FILTER_KEYS}
    f = RollOff() if loop.roll_off is None else loop.roll_off
    out["lowpass_frequency"] = f.lowpass_frequency
    if f.lowpass_frequency is not None:
        out["lowpass_order"] = f.lowpass_order
    if f.notches:  # none: the default loops have none either
        out["notch_frequency"] = [n.frequency for n in f.notches]
        out["notch_zero_damping"] = [n.zero_damping for n in f.notches]
        out["notch_pole_damping"] = [n.pole_damping for n in f.notches]
    return out


def loops_toml(gimbal: GimbalLoop | None, wheel: WheelLoop | None, *, comment: str = "") -> str:
    """``[gimbal_loop]`` and ``[wheel_loop]`` tables that :func:`load_loops` (and every command's
    ``--config``) reads back to the same loops (every gain, the delay and the filter, exactly; no
    low-pass is ``"none"``).  A loop given as ``None`` (open) is written with zero gains."""
    out = [f"# {line}" for line in comment.splitlines()]
    opened = (dataclasses.replace(DEFAULT_GIMBAL_LOOP, K_B=0.0, D_B=0.0),
              dataclasses.replace(DEFAULT_WHEEL_LOOP, K_W=0.0, D_W=0.0))
    for table, loop, default in zip(LOOP_TABLES, (gimbal, wheel), opened, strict=True):
        out += [*loop_table_text(table, loop_table(default if loop is None else loop)), ""]
    return "\n".join(out)
