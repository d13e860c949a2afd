"""Uncertain satellites: a set of uncertain parameters (:class:`UncertaintySet`) and one satellite of it.

An :class:`UncertaintySet` is read from an ``[uncertainty]`` table (:mod:`reactionboom.config.uncertainty`
gives the syntax) and resolved against a design: each parameter gets its SI support ``[lo, hi]`` and its
distribution.  It maps points of the unit cube to parameter values (:meth:`UncertaintySet.values`: the
inverse cumulative distribution of each parameter, so every sampling method of
:mod:`reactionboom.robust.sampling` works on the cube) and puts those values into a design
(:meth:`UncertaintySet.apply`).

Setting a value (:meth:`UncertaintySet.apply`): a satellite path replaces that field of the
:class:`~reactionboom.params.Config`; ``boom.mass_per_length`` or ``boom.bending_stiffness`` of a design
whose boom is a tube replaces the tube by a :class:`~reactionboom.params.Section` with the tube's mass per
length and bending stiffness, the perturbed one replaced (the model reads only those two); a loop path
replaces that field of the loop (``lowpass_frequency``: its roll-off's low-pass corner).  The other fields
of the design (``[model]``, the spec, the file as read) are kept.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config import load_design
from ..config.loops import apply_loop_values
from ..config.reading import read_toml
from ..config.satellite import SCHEMA
from ..config.uncertainty import (
    UNCERTAINTY_TABLE,
    ParameterRange,
    resolve_range,
    satellite_value,
    uncertainty_entries,
)
from ..errors import ConfigError, ParameterError
from ..params import Section, StemTube, TipMass


@dataclass(frozen=True)
class UncertainParameter:
    """One uncertain parameter, resolved against a design.

    Attributes
    ----------
    name : str
        Its config path (``"boom.bending_stiffness"``).
    low, high : float
        The support (SI).
    distribution : str
        ``"uniform"``, ``"normal"`` (truncated to ``[low, high]``) or ``"log-uniform"``.
    sigma : float or None
        Standard deviation of the normal before truncation (SI); its mean is the middle of the range.
    """

    name: str
    low: float
    high: float
    distribution: str = "uniform"
    sigma: float | None = None

    def ppf(self, u: np.ndarray) -> np.ndarray:
        """The inverse cumulative distribution at ``u`` in [0, 1] (the ends map to ``low`` and ``high``
        exactly)."""
        u = np.asarray(u, dtype=float)
        if self.distribution == "uniform":
            x = self.low + u * (self.high - self.low)
        elif self.distribution == "log-uniform":
            x = np.exp(math.log(self.low) + u * (math.log(self.high) - math.log(self.low)))
        else:
            from scipy.stats import truncnorm

            mean = 0.5 * (self.low + self.high)
            a, b = (self.low - mean) / self.sigma, (self.high - mean) / self.sigma
            x = truncnorm.ppf(u, a, b, loc=mean, scale=self.sigma)
        x = np.where(u <= 0.0, self.low, np.where(u >= 1.0, self.high, x))
        return np.clip(x, self.low, self.high)

    def cdf(self, x: np.ndarray) -> np.ndarray:
        """The cumulative distribution at ``x`` (SI): the inverse of :meth:`ppf`, clipped to [0, 1]."""
        x = np.clip(np.asarray(x, dtype=float), self.low, self.high)
        if self.distribution == "uniform":
            u = (x - self.low) / (self.high - self.low)
        elif self.distribution == "log-uniform":
            u = (np.log(x) - math.log(self.low)) / (math.log(self.high) - math.log(self.low))
        else:
            from scipy.stats import truncnorm

            mean = 0.5 * (self.low + self.high)
            a, b = (self.low - mean) / self.sigma, (self.high - mean) / self.sigma
            u = truncnorm.cdf(x, a, b, loc=mean, scale=self.sigma)
        return np.clip(u, 0.0, 1.0)

    def describe(self) -> str:
        sigma = f", sigma {self.sigma:.4g}" if self.distribution == "normal" else ""
        return f"{self.name} {self.distribution} on [{self.low:.6g}, {self.high:.6g}]{sigma}"


@dataclass(frozen=True)
class UncertaintySet:
    """Uncertain parameters of a design, by config path (frozen).

    Attributes
    ----------
    names : tuple of str
        The config paths, in order (the columns of every ``values`` array).
    parameters : tuple of UncertainParameter
        Their supports and distributions (SI).
    source : str
        Where they were read from.
    """

    names: tuple[str, ...]
    parameters: tuple[UncertainParameter, ...]
    source: str = "<uncertainty>"

    def __post_init__(self):
        if len(self.names) != len(self.parameters) or not self.names:
            raise ParameterError("an UncertaintySet needs at least one parameter, one name per parameter")
        if len(set(self.names)) != len(self.names):
            raise ParameterError(f"an UncertaintySet names a parameter twice: {', '.join(self.names)}")

    def __len__(self) -> int:
        return len(self.names)

    def __repr__(self) -> str:
        return f"<UncertaintySet of {len(self.names)}: {', '.join(self.names)}>"

    def report(self) -> str:
        return "\n".join(p.describe() for p in self.parameters)

    def values(self, unit) -> np.ndarray:
        """``(n, p)`` SI values of the ``(n, p)`` points ``unit`` of the unit cube (inverse CDF per column)."""
        unit = np.atleast_2d(np.asarray(unit, dtype=float))
        if unit.shape[1] != len(self.names):
            raise ParameterError(f"unit points must have {len(self.names)} columns (one per parameter), got "
                                 f"{unit.shape[1]}")
        if np.any(~np.isfinite(unit)) or np.any(unit < 0) or np.any(unit > 1):
            raise ParameterError("unit points must lie in [0, 1]")
        return np.column_stack([p.ppf(unit[:, j]) for j, p in enumerate(self.parameters)])

    def unit(self, values) -> np.ndarray:
        """``(n, p)`` points of the unit cube of the ``(n, p)`` SI ``values`` (the inverse of :meth:`values`,
        to rounding; a value outside a support is taken at its end): a study's samples as start points of
        :func:`reactionboom.robust.worst.worst_case`."""
        values = np.atleast_2d(np.asarray(values, dtype=float))
        if values.shape[1] != len(self.names):
            raise ParameterError(f"values must have {len(self.names)} columns (one per parameter), got "
                                 f"{values.shape[1]}")
        return np.column_stack([p.cdf(values[:, j]) for j, p in enumerate(self.parameters)])

    def bounds(self) -> np.ndarray:
        """``(p, 2)``: the SI support ``[low, high]`` of each parameter."""
        return np.array([[p.low, p.high] for p in self.parameters], dtype=float)

    def nominal(self, design) -> np.ndarray:
        """``(p,)``: the design's own values of the parameters (SI)."""
        return np.array([design_value(design, name) for name in self.names], dtype=float)

    def check(self, values) -> np.ndarray:
        """``values`` as a ``(p,)`` float array inside the support (a :class:`ParameterError` otherwise)."""
        v = np.asarray(values, dtype=float).reshape(-1)
        if v.shape != (len(self.names),):
            raise ParameterError(f"expected {len(self.names)} values ({', '.join(self.names)}), got {v.size}")
        return v

    def apply(self, design, values):
        """The design with ``values`` (``(p,)``, SI, in :attr:`names` order) set (module docstring)."""
        return apply_values(design, dict(zip(self.names, self.check(values).tolist(), strict=True)))


def design_value(design, path: str) -> float:
    """The design's value of a config path (SI)."""
    table, _, key = path.partition(".")
    if table in SCHEMA:
        return satellite_value(design.config, path)
    loop = design.gimbal if table == "gimbal_loop" else design.wheel
    if key == "lowpass_frequency":
        if loop.roll_off is None or loop.roll_off.lowpass_frequency is None:
            raise ConfigError(f"[uncertainty] {path}: the design's {table} has no low-pass filter")
        return float(loop.roll_off.lowpass_frequency)
    return float(getattr(loop, key))


def _config_with(config, changes: dict):
    """``config`` with satellite paths ``changes`` set."""
    by_table: dict[str, dict] = {}
    for path, value in changes.items():
        table, _, key = path.partition(".")
        by_table.setdefault(table, {})[key] = value
    parts = {}
    for table, fields in by_table.items():
        part = getattr(config, table)
        if table == "boom":
            section = part.section
            direct = {k: fields.pop(k) for k in ("mass_per_length", "bending_stiffness") if k in fields}
            tube = {k: fields.pop(k) for k in ("diameter", "thickness", "density", "modulus") if k in fields}
            if direct:
                section = Section(mass_per_length=direct.get("mass_per_length", part.mass_per_length),
                                  EI=direct.get("bending_stiffness", part.EI))
            if tube:
                if not isinstance(section, StemTube):
                    raise ConfigError(f"[uncertainty] boom.{next(iter(tube))}: the design's boom is given by its "
                                      "section, not a tube")
                section = dataclasses.replace(section, **tube)
            parts["boom"] = dataclasses.replace(part, section=section, **fields)
        elif table == "vehicle":
            offset = list(part.gimbal_offset)
            for i in (0, 1):
                if f"gimbal_offset[{i}]" in fields:
                    offset[i] = fields.pop(f"gimbal_offset[{i}]")
            parts["vehicle"] = dataclasses.replace(part, gimbal_offset=tuple(offset), **fields)
        elif table == "tip":
            parts["tip"] = TipMass(fields["mass"])
        else:
            parts[table] = dataclasses.replace(part, **fields)
    return dataclasses.replace(config, **parts)


def apply_values(design, changes: dict):
    """``design`` with ``{path: SI value}`` set (:class:`UncertaintySet.apply`)."""
    satellite = {p: v for p, v in changes.items() if p.partition(".")[0] in SCHEMA}
    loops = {"gimbal_loop": {}, "wheel_loop": {}}
    for path, value in changes.items():
        table, _, key = path.partition(".")
        if table in loops:
            loops[table][key] = value
    config = _config_with(design.config, satellite) if satellite else design.config
    gimbal = apply_loop_values(loops["gimbal_loop"], design.gimbal, table="gimbal_loop") if loops["gimbal_loop"] \
        else design.gimbal
    wheel = apply_loop_values(loops["wheel_loop"], design.wheel, table="wheel_loop") if loops["wheel_loop"] \
        else design.wheel
    return dataclasses.replace(design, config=config, gimbal=gimbal, wheel=wheel)


def resolve_entries(entries: tuple[ParameterRange, ...], design, source: str | None = None) -> UncertaintySet:
    """The :class:`UncertaintySet` of validated ``[uncertainty]`` entries about ``design``'s own values."""
    return _resolve(entries, design, source or "<uncertainty>")


def _resolve(entries: tuple[ParameterRange, ...], design, source: str) -> UncertaintySet:
    params = []
    for entry in entries:
        lo, hi, sigma = resolve_range(entry, design_value(design, entry.path), source=source)
        params.append(UncertainParameter(entry.path, lo, hi, entry.distribution, sigma))
    return UncertaintySet(tuple(p.name for p in params), tuple(params), source)


def load_uncertainty(path_or_dict, *, design=None) -> UncertaintySet:
    """Read uncertain parameters and resolve them against ``design``.

    Parameters
    ----------
    path_or_dict : str, Path, dict or Design
        A TOML file with an ``[uncertainty]`` table (a design file, or a file of that table alone); a dict,
        either that table's entries (``{"tip.mass": "+-5 %"}``) or a document holding it; or a
        :class:`~reactionboom.config.Design` whose file has one.
    design : Design, optional
        The design the ranges are about (relative ranges, the domain checks); default the nominal
        satellite with the default loops (or ``path_or_dict`` itself when it is a Design).

    Raises
    ------
    ConfigError
        One line naming the file, the path and what is accepted (unknown path, empty range, a range
        leaving the domain, no ``[uncertainty]`` table).
    """
    if hasattr(path_or_dict, "file") and hasattr(path_or_dict, "config"):  # a Design
        design = path_or_dict if design is None else design
        source = path_or_dict.source or "<design>"
        entries = path_or_dict.file.uncertainty
        if not entries:
            raise ConfigError(f"{source}: no [{UNCERTAINTY_TABLE}] table; give one (or --uncertainty FILE)")
    else:
        if isinstance(path_or_dict, str | Path):
            source, data = str(path_or_dict), read_toml(path_or_dict)
            if UNCERTAINTY_TABLE not in data:
                raise ConfigError(f"{source}: no [{UNCERTAINTY_TABLE}] table; accepted: a file with an "
                                  f"[{UNCERTAINTY_TABLE}] table of config paths")
            unknown = [t for t in data if t != UNCERTAINTY_TABLE]
            if unknown and not _is_design_file(data):
                raise ConfigError(f"{source}: unknown table [{unknown[0]}]; an uncertainty file holds an "
                                  f"[{UNCERTAINTY_TABLE}] table")
            table = data[UNCERTAINTY_TABLE]
        elif isinstance(path_or_dict, dict):
            source = "<uncertainty>"
            table = path_or_dict[UNCERTAINTY_TABLE] if UNCERTAINTY_TABLE in path_or_dict else path_or_dict
        else:
            raise ParameterError(f"load_uncertainty takes a file, a dict or a Design, got "
                                 f"{type(path_or_dict).__name__}")
        entries = uncertainty_entries(source, table)
    design = load_design(None) if design is None else design
    return _resolve(entries, design, source)


def _is_design_file(data: dict) -> bool:
    from ..config.document import design_file_from_dict

    design_file_from_dict(data)  # validates the rest as a design file (one-line errors)
    return True


def uncertainty_set(parameters) -> UncertaintySet:
    """An :class:`UncertaintySet` from :class:`UncertainParameter` objects (Python, no file)."""
    parameters = tuple(parameters)
    for p in parameters:
        if not p.low < p.high:
            raise ParameterError(f"{p.name}: empty range [{p.low!r}, {p.high!r}]")
    return UncertaintySet(tuple(p.name for p in parameters), parameters, "<python>")
