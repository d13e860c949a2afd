"""The ``[uncertainty]`` table: uncertain parameters of a design by their config path, read as plain values.

Example (in a design file, or alone in a file given to ``robust --uncertainty``)::

    [uncertainty]
    boom.bending_stiffness = "+-10 %"                 # relative to the design's own value, uniform
    tip.mass = ["0.44 slug", "0.49 slug"]             # absolute, with units, uniform
    "vehicle.gimbal_offset[1]" = "+-2 in"             # absolute half-width about the design's value
    damping.ratio = { range = [0.001, 0.01], distribution = "log-uniform" }
    vehicle.pitch_inertia = { range = "+-5 %", distribution = "normal", sigma = "2 %" }
    gimbal_loop.delay = ["50 ms", "200 ms"]

A key is a config path: ``TABLE.KEY`` of the satellite's tables (:data:`reactionboom.config.satellite.SCHEMA`;
``vehicle.gimbal_offset[0]`` and ``[1]`` for the offset's two components) or a scalar of a loop table
(``gimbal_loop.K_B``, ``D_B``, ``delay``, ``lowpass_frequency``; ``wheel_loop.K_W``, ``D_W``,
``lowpass_frequency``): :data:`UNCERTAIN_PATHS`.  TOML reads an unquoted dotted key as nested tables; both
spellings are accepted.  A value is

* ``"+-P %"`` (or ``"±P %"``): ``nominal (1 - P/100)`` to ``nominal (1 + P/100)``;
* ``"+-Q"`` with ``Q`` a quantity of the parameter's dimension: ``nominal - Q`` to ``nominal + Q``;
* ``[lo, hi]``: numbers in SI or quantity strings;
* a table ``{range = one of the above, distribution = "uniform" | "normal" | "log-uniform", sigma = ...}``.
  ``normal`` is truncated to the range, centred on its middle, with ``sigma`` (a quantity, or ``"P %"`` of
  the centre; default a third of the half-width: the range is the 3-sigma truncation).  ``log-uniform``
  (for damping) needs ``lo > 0``.

Every range must be non-empty (``lo < hi``) and stay in the parameter's valid domain (a positive mass, a
damping ratio in [0, 1), a non-negative delay): an error is one line naming the file, the path, the value as
written and what is accepted.  Relative ranges are resolved against the design's own values
(:func:`resolve_range`); :mod:`reactionboom.robust.uncertainty` builds the sampling set from them.

Bottom layer: plain values, no python-control.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from .. import units
from ..errors import ConfigError, ParameterError
from .loop_tables import LOOP_SCHEMA
from .reading import dimension_name
from .satellite import SCHEMA

#: The table's name.
UNCERTAINTY_TABLE = "uncertainty"
#: Accepted distributions.
DISTRIBUTIONS = ("uniform", "normal", "log-uniform")
#: Keys of a parameter's table.
ENTRY_KEYS = ("range", "distribution", "sigma")

_DOMAIN_TEXT = {"positive": "positive", "nonnegative": "non-negative", "any": "any real value",
                "ratio": "in [0, 1)"}


def _satellite_domain(table: str, key: str) -> str:
    if table == "vehicle" and key == "gimbal_offset":
        return "any"
    if (table, key) in (("tip", "mass"), ("orbit", "rate")):
        return "nonnegative"
    if (table, key) == ("damping", "ratio"):
        return "ratio"
    return "positive"


def _paths() -> dict[str, tuple[tuple[int, int, int], str]]:
    out = {}
    for table, keys in SCHEMA.items():
        for key, dimension in keys.items():
            domain = _satellite_domain(table, key)
            if key == "gimbal_offset":
                for i in (0, 1):
                    out[f"{table}.{key}[{i}]"] = (dimension, domain)
            else:
                out[f"{table}.{key}"] = (dimension, domain)
    for table, keys in LOOP_SCHEMA.items():
        for key, spec in keys.items():
            if spec.listed or spec.dimension is int or key.startswith("notch_"):
                continue
            out[f"{table}.{key}"] = (spec.dimension, spec.allowed)
    return out


#: Every uncertain parameter a path may name: ``path -> (dimension, domain)``; domain ``"positive"``,
#: ``"nonnegative"``, ``"any"`` or ``"ratio"`` (a damping ratio, ``[0, 1)``).
UNCERTAIN_PATHS: dict[str, tuple[tuple[int, int, int], str]] = _paths()

_RELATIVE = re.compile(r"^\s*(?:\+-|\+/-|±)\s*(?P<rest>.+?)\s*$")
_PERCENT = re.compile(r"^(?P<number>[-+0-9.eE]+)\s*%$")


@dataclass(frozen=True)
class ParameterRange:
    """One ``[uncertainty]`` entry, validated but not yet resolved against a design.

    Attributes
    ----------
    path : str
        The config path (a key of :data:`UNCERTAIN_PATHS`).
    kind : str
        ``"relative"`` (``low``/``high`` are the fractions ``-P/100``, ``+P/100``), ``"halfwidth"`` (``high`` is
        the half-width, SI) or ``"absolute"`` (``low``, ``high`` in SI).
    low, high : float
    distribution : str
        One of :data:`DISTRIBUTIONS`.
    sigma : float or None
        ``normal`` only: the standard deviation (SI), or a fraction of the centre when ``sigma_relative``;
        ``None``: a third of the half-width.
    sigma_relative : bool
    text : str
        The entry as written (for messages).
    """

    path: str
    kind: str
    low: float
    high: float
    distribution: str = "uniform"
    sigma: float | None = None
    sigma_relative: bool = False
    text: str = ""

    @property
    def domain(self) -> str:
        return UNCERTAIN_PATHS[self.path][1]


def _flatten(source: str, entries, prefix: str = "") -> dict:
    """``{"boom": {"bending_stiffness": v}}`` (an unquoted dotted key) as ``{"boom.bending_stiffness": v}``."""
    if not isinstance(entries, dict):
        raise ConfigError(f"{source}: [{UNCERTAINTY_TABLE}] must be a table of config paths, got {entries!r}")
    out = {}
    for key, value in entries.items():
        path = f"{prefix}{key}"
        if isinstance(value, dict) and "range" not in value and path not in UNCERTAIN_PATHS:
            out.update(_flatten(source, value, prefix=f"{path}."))
        else:
            out[path] = value
    return out


def _accepted_paths() -> str:
    return ", ".join(UNCERTAIN_PATHS)


def _quantity(where: str, value, dimension) -> float:
    if isinstance(value, bool) or not isinstance(value, str | int | float):
        raise ConfigError(f"{where}: expected {units.article(dimension_name(dimension))} as a number or a quantity "
                          "string")
    try:
        return units.quantity(value, dimension, dimension_name=dimension_name(dimension))
    except ParameterError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def _percent(where: str, text: str) -> float | None:
    match = _PERCENT.match(text.strip())
    if match is None:
        return None
    try:
        return float(match["number"]) / 100.0
    except ValueError:
        raise ConfigError(f"{where}: {text!r} is not a percentage such as \"10 %\"") from None


def _range(where: str, path: str, value) -> tuple[str, float, float]:
    dimension, _ = UNCERTAIN_PATHS[path]
    accepted = ('"+-P %" (relative), "+-Q" (a half-width with units) or [lo, hi] (numbers in SI or quantity '
                'strings)')
    if isinstance(value, str):
        match = _RELATIVE.match(value)
        if match is None:
            raise ConfigError(f"{where}: expected {accepted}")
        rest = match["rest"]
        fraction = _percent(where, rest)
        if fraction is not None:
            if not (math.isfinite(fraction) and fraction > 0):
                raise ConfigError(f"{where}: empty range (a relative half-width must be positive); expected e.g. "
                                  "\"+-10 %\"")
            return "relative", -fraction, fraction
        half = _quantity(where, rest, dimension)
        if not half > 0:
            raise ConfigError(f"{where}: empty range (a half-width must be positive)")
        return "halfwidth", -half, half
    if isinstance(value, list):
        if len(value) != 2:
            raise ConfigError(f"{where}: expected a list of two values [lo, hi], got {len(value)}")
        lo, hi = (_quantity(where, v, dimension) for v in value)
        if not lo < hi:
            raise ConfigError(f"{where}: empty range (lo {lo!r} must be below hi {hi!r}, in SI)")
        return "absolute", lo, hi
    raise ConfigError(f"{where}: expected {accepted}, or a table {{range = ..., distribution = ...}}")


def parameter_range(source: str, path: str, value) -> ParameterRange:
    """One validated entry (not yet resolved: :func:`resolve_range`)."""
    where = f"{source}: [{UNCERTAINTY_TABLE}] {path} = {value!r}"
    if path not in UNCERTAIN_PATHS:
        raise ConfigError(f"{source}: [{UNCERTAINTY_TABLE}] unknown config path {path!r}; accepted paths: "
                          f"{_accepted_paths()}")
    distribution, sigma, sigma_relative, spec = "uniform", None, False, value
    if isinstance(value, dict):
        unknown = [k for k in value if k not in ENTRY_KEYS]
        if unknown:
            raise ConfigError(f"{where}: unknown key {unknown[0]!r}; accepted keys: {', '.join(ENTRY_KEYS)}")
        if "range" not in value:
            raise ConfigError(f"{where}: no range; give range = \"+-10 %\" or [lo, hi]")
        spec = value["range"]
        distribution = value.get("distribution", "uniform")
        if distribution not in DISTRIBUTIONS:
            raise ConfigError(f"{where}: unknown distribution {distribution!r}; accepted: {', '.join(DISTRIBUTIONS)}")
        if "sigma" in value:
            if distribution != "normal":
                raise ConfigError(f"{where}: sigma is for a normal distribution only")
            raw = value["sigma"]
            fraction = _percent(where, raw) if isinstance(raw, str) else None
            sigma_relative = fraction is not None
            sigma = fraction if sigma_relative else _quantity(where, raw, UNCERTAIN_PATHS[path][0])
            if not (math.isfinite(sigma) and sigma > 0):
                raise ConfigError(f"{where}: sigma must be positive")
    kind, low, high = _range(where, path, spec)
    return ParameterRange(path, kind, low, high, distribution, sigma, sigma_relative, text=repr(value))


def uncertainty_entries(source: str, entries) -> tuple[ParameterRange, ...]:
    """The validated entries of an ``[uncertainty]`` table, in the order written."""
    flat = _flatten(source, entries)
    if not flat:
        raise ConfigError(f"{source}: [{UNCERTAINTY_TABLE}] gives no uncertain parameter; add e.g. "
                          "boom.bending_stiffness = \"+-10 %\"")
    out = tuple(parameter_range(source, path, value) for path, value in flat.items())
    _check_combination(source, [r.path for r in out])
    return out


def _check_combination(source: str, paths) -> None:
    tube = [p for p in paths if p in ("boom.diameter", "boom.thickness", "boom.density", "boom.modulus")]
    section = [p for p in paths if p in ("boom.mass_per_length", "boom.bending_stiffness")]
    if tube and section:
        raise ConfigError(f"{source}: [{UNCERTAINTY_TABLE}] names both tube parameters ({', '.join(tube)}) and "
                          f"section parameters ({', '.join(section)}); perturb either the tube or the section")


def resolve_range(entry: ParameterRange, nominal: float, *, source: str = "<uncertainty>"
                  ) -> tuple[float, float, float | None]:
    """``(lo, hi, sigma)`` in SI of ``entry`` about the design's own value ``nominal``, checked against the
    parameter's domain (one-line :class:`ConfigError` naming the path)."""
    where = f"{source}: [{UNCERTAINTY_TABLE}] {entry.path} = {entry.text}"
    if entry.kind == "relative":
        lo, hi = nominal * (1.0 + entry.low), nominal * (1.0 + entry.high)
        if nominal == 0.0:
            raise ConfigError(f"{where}: a relative range about the design's value 0 is empty; give [lo, hi]")
        lo, hi = min(lo, hi), max(lo, hi)
    elif entry.kind == "halfwidth":
        lo, hi = nominal + entry.low, nominal + entry.high
    else:
        lo, hi = entry.low, entry.high
    domain = entry.domain
    bad = ((domain == "positive" and not lo > 0) or (domain == "nonnegative" and not lo >= 0)
           or (domain == "ratio" and not (lo >= 0 and hi < 1)))
    if bad:
        raise ConfigError(f"{where}: the range [{lo:.6g}, {hi:.6g}] (SI) leaves the valid domain of {entry.path} "
                          f"({_DOMAIN_TEXT[domain]})")
    if entry.distribution == "log-uniform" and not lo > 0:
        raise ConfigError(f"{where}: a log-uniform range needs lo > 0, got [{lo:.6g}, {hi:.6g}]")
    sigma = entry.sigma
    if entry.distribution == "normal":
        centre = 0.5 * (lo + hi)
        sigma = (hi - lo) / 6.0 if sigma is None else (sigma * abs(centre) if entry.sigma_relative else sigma)
        if not sigma > 0:
            raise ConfigError(f"{where}: sigma is zero (a relative sigma about a centre of 0)")
    return float(lo), float(hi), sigma


def satellite_value(config, path: str) -> float:
    """The value of a satellite path in a :class:`~reactionboom.params.Config` (SI)."""
    table, _, key = path.partition(".")
    if table == "vehicle" and key.startswith("gimbal_offset["):
        return float(config.vehicle.gimbal_offset[int(key[-2])])
    part = getattr(config, table)
    if table == "boom":
        if key == "bending_stiffness":
            return float(part.EI)
        if key == "mass_per_length":
            return float(part.mass_per_length)
        if key == "length":
            return float(part.length)
        if not hasattr(part.section, key):
            raise ConfigError(f"{path}: the design's boom is given by its section (mass_per_length, "
                              "bending_stiffness), not a tube; perturb boom.mass_per_length or boom.bending_stiffness")
        return float(getattr(part.section, key))
    if table == "vehicle" and key == "yaw_inertia" and part.yaw_inertia is None:
        return float(part.roll_inertia)
    return float(getattr(part, key))


def check_design_uncertainty(source: str, entries, config, loop_values: dict) -> None:
    """Resolve every entry that can be resolved from the file alone (the satellite, the loop keys it gives),
    so a range leaving the domain is refused when the file is read."""
    for entry in entries:
        table, _, key = entry.path.partition(".")
        if table in SCHEMA:
            resolve_range(entry, satellite_value(config, entry.path), source=source)
        elif key in loop_values.get(table, {}):
            resolve_range(entry, float(loop_values[table][key]), source=source)
        elif entry.kind == "relative" and entry.domain in ("positive", "nonnegative") and entry.low <= -1.0:
            raise ConfigError(f"{source}: [{UNCERTAINTY_TABLE}] {entry.path} = {entry.text}: a relative range "
                              f"of {-100 * entry.low:g} % leaves the valid domain ({_DOMAIN_TEXT[entry.domain]})")
