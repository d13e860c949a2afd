"""Pole-spec files (``reactionboom poles --closed-loop --check SPEC.toml``): their tables read into a
:class:`Spec` (the schema: :mod:`reactionboom.testing`, "Spec files"; checked by
:func:`reactionboom.testing.check_spec`).

Bottom layer: the selections a spec may name are listed here as names, and a spec's own
``[gimbal_loop]``/``[wheel_loop]`` tables are validated as plain values
(:mod:`reactionboom.config.loop_tables`) and kept as written, for the loop layer to apply.
"""

from __future__ import annotations

from dataclasses import dataclass

from .. import units
from ..errors import ConfigError
from ..units import HZ
from .loop_tables import LOOP_TABLES, loop_tables
from .reading import read_toml, table_quantity

#: Names every selection understands besides labels.
SPECIAL_SELECTIONS = ("all", "slow")
#: Groups of :mod:`reactionboom.tuning` (for tuning results and spec checks): as
#: :data:`reactionboom.poles.GROUPS`, which this bottom layer cannot import (tests/test_config.py checks).
GROUP_NAMES = ("attitude", "wheel-loop", "flexible", "delay")
#: Kinds of the labels of :func:`reactionboom.locus.closed_loop_poles` (as :data:`reactionboom.poles.LABEL_KINDS`).
LABEL_WORDS = ("rigid", "wheel", "libration", "flexible", "filter", "delay")
#: Bounds, with the physical dimension of their value.
BOUNDS = {"min_damping": units.DIMENSIONLESS, "max_real_part": units.RATE, "max_frequency": units.RATE}


@dataclass(frozen=True)
class SpecBound:
    """One bound of a spec: ``selection``, ``bound`` name, ``limit`` (SI) and selections to ignore."""

    selection: str
    bound: str
    limit: float
    ignore: tuple = ()

    def describe(self) -> str:
        unit = {"min_damping": "", "max_real_part": " 1/s", "max_frequency": " rad/s"}[self.bound]
        extra = f" ({self.limit / HZ:.6g} Hz)" if self.bound == "max_frequency" else ""
        return f"[{self.selection}] {self.bound} {self.limit:.6g}{unit}{extra}"


@dataclass(frozen=True)
class Spec:
    """A parsed spec file: the bounds and the loop tables as written (validated; if any)."""

    source: str
    bounds: tuple
    loop_tables: dict

    @property
    def selections(self) -> list[str]:
        return sorted({b.selection for b in self.bounds})


def valid_selection(name: str) -> bool:
    """Whether ``name`` is a selection a spec may use (a special name, a group, a label word or a label)."""
    if name in SPECIAL_SELECTIONS or name in GROUP_NAMES or name in LABEL_WORDS:
        return True
    word, _, number = name.partition(" ")
    return word in ("flexible", "libration") and number.isdigit() and int(number) >= 1


def _bound(source: str, table: str, key: str, value) -> float:
    where = f"{source}: [{table}] {key} = {value!r}"
    if isinstance(value, bool) or not isinstance(value, int | float | str):
        raise ConfigError(f"{where}: expected a number or a quantity string")
    limit = table_quantity(where, value, BOUNDS[key])
    if key == "min_damping" and not -1.0 <= limit <= 1.0:
        raise ConfigError(f"{where}: a damping ratio lies between -1 and 1")
    if key == "max_frequency" and not limit > 0:
        raise ConfigError(f"{where}: a natural frequency bound must be positive (rad/s, or give Hz)")
    return float(limit)


def _ignored(source: str, table: str, entries: dict, accepted: str) -> tuple[str, ...]:
    ignore = entries.get("ignore", [])
    if isinstance(ignore, str):
        ignore = [ignore]
    if not isinstance(ignore, list) or not all(isinstance(n, str) for n in ignore):
        raise ConfigError(f"{source}: [{table}] ignore = {ignore!r}: expected a list of labels or selections")
    for name in ignore:
        if not valid_selection(name):
            raise ConfigError(f"{source}: [{table}] ignore = {ignore!r}: unknown selection {name!r}; "
                              f"accepted: {accepted.rsplit(',', 1)[0]}")
    return tuple(ignore)


def spec_from_dict(data: dict, *, source: str = "<spec>") -> Spec:
    """Validate parsed TOML into a :class:`Spec` (:mod:`reactionboom.testing` for the schema)."""
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: expected tables, got {data!r}")
    accepted = (f"a selection ({', '.join(SPECIAL_SELECTIONS + GROUP_NAMES + LABEL_WORDS)}, or a label such as "
                "\"flexible 3\"), gimbal_loop or wheel_loop")
    bounds = []
    loop_tables(source, data)  # validated now, applied by the loop layer
    for table, entries in data.items():
        if table in LOOP_TABLES:
            continue
        if not valid_selection(table):
            raise ConfigError(f"{source}: unknown table [{table}]; accepted tables: {accepted}")
        if not isinstance(entries, dict):
            raise ConfigError(f"{source}: [{table}] must be a table of bounds, got {entries!r}")
        ignore = _ignored(source, table, entries, accepted)
        keys = [k for k in entries if k != "ignore"]
        for key in keys:
            if key not in BOUNDS:
                raise ConfigError(f"{source}: unknown key {key!r} in [{table}]; accepted keys: "
                                  f"{', '.join(BOUNDS)}, ignore")
            bounds.append(SpecBound(table, key, _bound(source, table, key, entries[key]), ignore))
        if not keys:
            raise ConfigError(f"{source}: [{table}] gives no bound; accepted keys: {', '.join(BOUNDS)}")
    if not bounds:
        raise ConfigError(f"{source}: the spec gives no bound; add a table such as [flexible] with "
                          "min_damping = 0.0025")
    return Spec(source, tuple(bounds), {t: data[t] for t in LOOP_TABLES if t in data})


def load_spec(path) -> Spec:
    """Read and validate a spec file."""
    return spec_from_dict(read_toml(path), source=str(path))
