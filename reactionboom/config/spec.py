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
from .reading import check_keys, read_toml, table_quantity
from .uncertainty import UNCERTAINTY_TABLE, uncertainty_entries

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


#: The robust-study table of a spec and its keys.
ROBUST_TABLE = "robust"
ROBUST_KEYS = ("samples", "seed", "min_pass", "method")
#: Sampling methods a spec's ``[robust]`` table may name (as the command line's ``robust --method``).
ROBUST_METHODS = ("mc", "lhs", "sobol", "corners")


@dataclass(frozen=True)
class RobustSpec:
    """A spec's ``[robust]`` table: a robust study the design must pass (:func:`reactionboom.testing.assert_robust`).

    ``samples`` satellites drawn by ``method`` with ``seed``; every requirement must hold for at least
    ``min_pass`` of them.  The uncertain parameters are the spec's own ``[uncertainty]`` table, else the
    design file's.
    """

    samples: int
    seed: int = 0
    min_pass: float = 0.99
    method: str = "mc"


@dataclass(frozen=True)
class Spec:
    """A parsed spec file: the bounds and the loop tables as written (validated; if any), and an optional
    robust study (``[robust]``, with its own ``[uncertainty]`` if given)."""

    source: str
    bounds: tuple
    loop_tables: dict
    robust: RobustSpec | None = None
    uncertainty: tuple = ()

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
    robust = _robust(source, data[ROBUST_TABLE]) if ROBUST_TABLE in data else None
    uncertainty = uncertainty_entries(source, data[UNCERTAINTY_TABLE]) if UNCERTAINTY_TABLE in data else ()
    if uncertainty and robust is None:
        raise ConfigError(f"{source}: [{UNCERTAINTY_TABLE}] without [{ROBUST_TABLE}]: add a [{ROBUST_TABLE}] table "
                          "(samples, seed, min_pass, method) to check the design over it")
    for table, entries in data.items():
        if table in LOOP_TABLES or table in (ROBUST_TABLE, UNCERTAINTY_TABLE):
            continue
        if not valid_selection(table):
            raise ConfigError(f"{source}: unknown table [{table}]; accepted tables: "
                              f"{accepted.replace(' or wheel_loop', ', wheel_loop, robust or uncertainty')}")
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
    if not bounds and robust is None:
        raise ConfigError(f"{source}: the spec gives no bound; add a table such as [flexible] with "
                          "min_damping = 0.0025")
    return Spec(source, tuple(bounds), {t: data[t] for t in LOOP_TABLES if t in data}, robust, uncertainty)


def _robust(source: str, entries) -> RobustSpec:
    entries = check_keys(source, ROBUST_TABLE, entries, ROBUST_KEYS)
    where = f"{source}: [{ROBUST_TABLE}]"
    if "samples" not in entries:
        raise ConfigError(f"{where} gives no samples; add samples = 100 (a positive integer)")

    def integer(key, least):
        value = entries.get(key, least)
        if isinstance(value, bool) or not isinstance(value, int) or value < least:
            raise ConfigError(f"{where} {key} = {value!r}: expected an integer of at least {least}")
        return value

    min_pass = entries.get("min_pass", 0.99)
    if isinstance(min_pass, bool) or not isinstance(min_pass, int | float) or not 0 < min_pass <= 1:
        raise ConfigError(f"{where} min_pass = {min_pass!r}: expected a fraction in (0, 1]")
    method = entries.get("method", "mc")
    if method not in ROBUST_METHODS:
        raise ConfigError(f"{where} method = {method!r}: expected one of {', '.join(ROBUST_METHODS)}")
    return RobustSpec(integer("samples", 1), integer("seed", 0), float(min_pass), method)


def load_spec(path) -> Spec:
    """Read and validate a spec file."""
    return spec_from_dict(read_toml(path), source=str(path))
