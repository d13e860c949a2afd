"""The control loops' tables of a configuration file, ``[gimbal_loop]`` and ``[wheel_loop]``, as plain values.

This module sits at the bottom layer with the rest of :mod:`reactionboom.config` (it imports neither
python-control nor the loop classes): its keys, units and integer-ness come from the one declaration of
the control law's parameters (:data:`reactionboom.law.LAW_PARAMETERS`); it reads a table into validated
SI values (every key's dimension,
sign and range checked here, with the same messages as the loop classes give) and writes such values back
as a table.  :mod:`reactionboom.config.loops` builds :class:`~reactionboom.loops.GimbalLoop` and
:class:`~reactionboom.loops.WheelLoop` from them, one layer up, so ``params`` can validate a whole design
file without loading python-control.

Keys of ``[gimbal_loop]``: ``K_B`` (torque per radian: ``"4e-3 N*m/rad"``), ``D_B`` (``"3.7 N*m*s"``),
``delay`` (``"0.1 s"``, ``"100 ms"``), ``pade_order`` (integer 1 to 10), ``lowpass_frequency``
(``"1 mHz"``, or ``"none"``: no low-pass), ``lowpass_order`` (1 or 2), ``notch_frequency`` (a frequency
or a list), ``notch_zero_damping``, ``notch_pole_damping`` (numbers, one or one per notch); of
``[wheel_loop]``: ``K_W``, ``D_W`` (``"0.019 s"``) and the same filter keys.  Bare numbers are SI (a
frequency in rad/s).
"""

from __future__ import annotations

from dataclasses import dataclass

from .. import units
from ..errors import ConfigError, ParameterError, check_finite
from ..law import LAW_PARAMETERS, LawParameter, law_parameters
from ..units import HZ
from .reading import check_keys, table_quantity

#: Highest Pade order accepted (as :data:`reactionboom.loops.MAX_PADE_ORDER`; tests/test_config.py checks).
MAX_PADE_ORDER = 10
#: The loop tables, in the order they are written.
LOOP_TABLES = ("gimbal_loop", "wheel_loop")


@dataclass(frozen=True)
class Key:
    """One key of a loop table: its dimension (``int`` for an integer), its unit when written, whether it
    may hold a list (notches), and its range (``"any"``, ``"positive"``, ``"nonnegative"`` or
    ``(lo, hi)`` for an integer)."""

    dimension: object
    unit: str = ""
    listed: bool = False
    allowed: object = "any"


#: The range each parameter's value must lie in (the loop classes enforce the same; "any" when absent).
_ALLOWED = {"delay": "nonnegative", "pade_order": (1, MAX_PADE_ORDER), "lowpass_frequency": "positive",
            "lowpass_order": (1, 2), "notch_frequency": "positive", "notch_zero_damping": "nonnegative",
            "notch_pole_damping": "positive"}


def _key(p: LawParameter) -> Key:
    """The table key of a declared parameter (frequencies are written in Hz, read in any rate unit)."""
    unit = "Hz" if p.dimension == units.RATE else p.unit
    return Key(int if p.integer else p.dimension, unit, p.name.startswith("notch_"), _ALLOWED.get(p.name, "any"))


#: Accepted keys of each loop table, from the declaration of the control law's parameters.
LOOP_SCHEMA: dict[str, dict[str, Key]] = {
    table: {p.name: _key(p) for p in LAW_PARAMETERS if p.table == table} for table in LOOP_TABLES
}
#: Keys that may hold one value per notch.
LIST_KEYS = tuple(k for k, spec in LOOP_SCHEMA["gimbal_loop"].items() if spec.listed)
#: Keys of the roll-off filter (the rest are the loop's own fields).
FILTER_KEYS = tuple(p.name for p in law_parameters("gimbal") if p.kind == "filter" or p.name == "lowpass_order")
#: What each range check is called in messages (the loop classes' names for the same checks).
_SUBJECT = {"lowpass_frequency": "roll-off lowpass_frequency", "notch_frequency": "notch frequency",
            "notch_zero_damping": "notch zero_damping", "notch_pole_damping": "notch pole_damping"}


def _checked(table: str, key: str, spec: Key, value):
    if isinstance(spec.allowed, tuple):
        lo, hi = spec.allowed
        if not lo <= value <= hi:
            what = "1 or 2" if (lo, hi) == (1, 2) else f"an integer from {lo} to {hi}"
            name = f"roll-off {key}" if key in FILTER_KEYS else f"{table}.{key}"
            raise ParameterError(f"{name} must be {what}, got {value!r}")
        return value
    name = _SUBJECT.get(key, f"{table}.{key}")
    return check_finite(name, value, positive=spec.allowed == "positive",
                        nonnegative=spec.allowed == "nonnegative")


def loop_values(source: str, table: str, entries) -> dict:
    """The validated SI values of one loop table (``lowpass_frequency`` ``None`` for ``"none"``; the list
    keys as lists; notch dampings given without ``notch_frequency``, or a count that is neither one nor
    one per notch, refused)."""
    schema, out = LOOP_SCHEMA[table], {}
    for key, value in check_keys(source, table, entries, schema).items():
        spec, where = schema[key], f"{source}: [{table}] {key} = {value!r}"
        try:
            if spec.dimension is int:
                if isinstance(value, bool) or not isinstance(value, int):
                    raise ConfigError(f"{where}: expected an integer")
                out[key] = _checked(table, key, spec, value)
            elif key == "lowpass_frequency" and isinstance(value, str) and value.strip().lower() == "none":
                out[key] = None  # no low-pass
            elif spec.listed:
                items = value if isinstance(value, list) else [value]
                out[key] = [_checked(table, key, spec, table_quantity(where, v, spec.dimension)) for v in items]
            else:
                out[key] = _checked(table, key, spec, table_quantity(where, value, spec.dimension))
        except ConfigError:
            raise
        except ParameterError as exc:
            raise ConfigError(f"{where}: {exc}") from None
    _check_notches(source, table, out)
    return out


def _check_notches(source: str, table: str, values: dict) -> None:
    if "notch_frequency" not in values:
        if "notch_zero_damping" in values or "notch_pole_damping" in values:
            raise ConfigError(f"{source}: [{table}] gives a notch damping without notch_frequency")
        return
    n = len(values["notch_frequency"])
    for key in ("notch_zero_damping", "notch_pole_damping"):
        given = values.get(key)
        if given is not None and len(given) not in (1, n):
            raise ConfigError(f"{source}: [{table}] {key} gives {len(given)} values for {n} notch frequencies; "
                              "give one value or one per notch")


def loop_tables(source: str, data: dict) -> dict[str, dict]:
    """``{"gimbal_loop": values, "wheel_loop": values}`` of the loop tables a document gives."""
    return {table: loop_values(source, table, data[table]) for table in LOOP_TABLES if table in data}


# --- writing --------------------------------------------------------------------------------------------
def hz_text(w: float) -> str:
    """``w`` (rad/s) in Hz with the fewest digits that read back to the same ``w``."""
    hz = HZ
    for digits in range(1, 18):
        text = f"{w / hz:.{digits}g}"
        if float(text) * hz == w:
            return text
    return repr(w / hz)


def _toml_value(spec: Key, value) -> str:
    if value is None:
        return '"none"'
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(spec, v) for v in value) + "]"
    if spec.dimension is int:
        return str(int(value))
    if spec.unit == "Hz":
        return f'"{hz_text(value)} Hz"'
    return f'"{value!r} {spec.unit}"' if spec.unit else repr(value)


def loop_table_text(table: str, values: dict) -> list[str]:
    """The lines of one loop table from its SI values (the inverse of :func:`loop_values`, exactly)."""
    schema = LOOP_SCHEMA[table]
    return [f"[{table}]", *(f"{k} = {_toml_value(schema[k], v)}" for k, v in values.items())]
