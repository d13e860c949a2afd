"""Reading configuration files: the TOML file, one quantity reader and one error remapper for every table.

Every table of every file (the satellite's, the loops', ``[model]``, a pole spec's) goes through
:func:`read_toml`, :func:`table_quantity` and :func:`remap_error`, so an error always names the file, the
table, the key and the value as written, and what is accepted, on one line.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

from .. import units
from ..errors import ConfigError, ParameterError

#: ``table.key`` or ``table.key[i]`` at the start of a parameter constructor's message: the one place
#: that maps a validation error back to the key (and list item) of the file that caused it.
_NAMED_KEY = re.compile(r"(?P<table>\w+)\.(?P<key>\w+)(?:\[(?P<item>\d+)\])?")


def read_toml(path) -> dict:
    """Parse a TOML file, turning I/O, encoding and syntax errors into one-line :class:`ConfigError`."""
    import tomllib  # here, not at import: it costs the start-up of every command (--help included)

    path = Path(path)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such configuration file") from None
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read: {exc.strerror}") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not a UTF-8 text file (byte {exc.start}: {data[exc.start:exc.start + 1]!r}); "
                          "a TOML file is UTF-8") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML: {exc}") from None


def dimension_name(dimension) -> str:
    """How a dimension is named in messages (``units.DIMENSION_NAMES`` or the exponents)."""
    return units.DIMENSION_NAMES.get(dimension, str(dimension))


def table_quantity(where: str, value, dimension, *, name: str | None = None) -> float:
    """The SI value of one table entry (a number or a quantity string), finite.

    Parameters
    ----------
    where : str
        ``"FILE: [table] key = value"``, the head of every message.
    value : object
        The entry as parsed from TOML.
    dimension : tuple of int
        Expected (mass, length, time) exponents.
    name : str, optional
        How the dimension is named (default :func:`dimension_name`).
    """
    accepted = dimension_name(dimension) if name is None else name
    if isinstance(value, bool) or not isinstance(value, str | int | float):
        raise ConfigError(f"{where}: expected {units.article(accepted)} as a number or a quantity string")
    try:
        return units.quantity(value, dimension, dimension_name=accepted)
    except ParameterError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def remap_error(source: str, table: str, raw, exc: ParameterError) -> ConfigError:
    """A parameter constructor's error as a configuration error: prefixed with the file and the table and,
    when the message names a key of the table (``"boom.length must be ..."``), that key and its value as
    written in the file (``"-1 ft"``, not only its SI value)."""
    match = _NAMED_KEY.match(str(exc))
    if match and match["table"] == table and isinstance(raw, dict) and match["key"] in raw:
        key = match["key"]
        value, shown = raw[key], key
        if match["item"] is not None and isinstance(value, list) and int(match["item"]) < len(value):
            value, shown = value[int(match["item"])], f"{key}[{match['item']}]"
        return ConfigError(f"{source}: [{table}] {shown} = {value!r}: {exc}")
    return ConfigError(f"{source}: [{table}] {exc}")


def check_tables(source: str, data, accepted) -> None:
    """Refuse a document that is not tables, or has a table not in ``accepted``."""
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: expected tables, got {data!r}")
    for table in data:
        if table not in accepted:
            raise ConfigError(f"{source}: unknown table [{table}]; accepted tables: "
                              f"{', '.join(f'[{t}]' for t in accepted)}")


def check_keys(source: str, table: str, entries, accepted) -> dict:
    """``entries`` after checking it is a table whose keys are all in ``accepted``."""
    if not isinstance(entries, dict):
        raise ConfigError(f"{source}: [{table}] must be a table, got {entries!r}")
    for key in entries:
        if key not in accepted:
            raise ConfigError(f"{source}: unknown key {key!r} in [{table}]; accepted keys: {', '.join(accepted)}")
    return entries


# --- writing tables back ----------------------------------------------------------------------------
_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def _toml_key(key: str) -> str:
    return key if _BARE_KEY.fullmatch(key) else json.dumps(key, ensure_ascii=False)


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return {math.inf: "inf", -math.inf: "-inf"}.get(value, "nan" if math.isnan(value) else repr(value))
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)  # a TOML basic string (JSON's escapes are TOML's)
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{_toml_key(k)} = {_toml_value(v)}" for k, v in value.items()) + " }"
    raise TypeError(f"no TOML form for {type(value).__name__}")  # dates: no table of the package has one


def tables_toml(data: dict, names) -> str:
    """The tables ``names`` of a parsed TOML document, written back as TOML (``tomllib.loads`` of the text
    gives the same values; nested tables and dotted keys come back as inline tables).  Tables not in
    ``data`` are skipped; ``""`` when none is there."""
    out = []
    for name in names:
        if name in data:
            out.append(f"[{_toml_key(name)}]")
            out += [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in data[name].items()]
            out.append("")
    return "\n".join(out)
