"""Units: the English-to-SI conversion factors and a small parser of quantity strings.

All of reactionboom works in SI (kg, m, s, rad, N).  The paper's Table 1 is in English units; every
factor used to convert it lives here, exactly as defined by the international yard and pound
agreement (1959) and the standard acceleration of gravity.

Quantity strings are a number followed by a unit expression: ``"150 ft"``, ``"1.9e7 psi"``,
``"1930 slug*ft^2"``, ``"0.9225e-2 slug/in^3"``, ``"7.29e-5 rad/s"``.  Units are multiplied with
``*`` (or a space) and divided with ``/``, read left to right (``a/b*c`` is ``(a/b)*c``);
``^`` raises a unit to an integer power.  Times may be in ``s``, ``ms``, ``us`` (or ``µs``), ``min``, ``h``,
``day``; frequencies in ``Hz`` or ``mHz`` (an angular rate: ``1 Hz`` is ``2 pi rad/s``).
``lb`` alone is refused as ambiguous: write ``lbf``
(pound-force) or ``lbm`` (pound-mass).

A dependency such as pint would also do this; the toolbox needs fifteen units and one dimension
check per configuration key, which this module does in a page.
"""

from __future__ import annotations

import math
import re

from .errors import ParameterError, UnitError, check_finite

# --- exact conversion factors (SI per English unit) ---------------------------------------------
FOOT = 0.3048  # m
INCH = 0.0254  # m
POUND_MASS = 0.45359237  # kg
STANDARD_GRAVITY = 9.80665  # m/s^2
POUND_FORCE = POUND_MASS * STANDARD_GRAVITY  # N
SLUG = POUND_FORCE / FOOT  # kg  (1 lbf s^2 / ft)
PSI = POUND_FORCE / INCH**2  # Pa
SIDEREAL_DAY = 86164.0905  # s (mean sidereal day)
HZ = 2.0 * math.pi  # rad/s per Hz: omega = HZ * f

# Physical dimensions as exponents of (mass, length, time).
DIMENSIONLESS = (0, 0, 0)
MASS = (1, 0, 0)
LENGTH = (0, 1, 0)
TIME = (0, 0, 1)
RATE = (0, 0, -1)
INERTIA = (1, 2, 0)
DENSITY = (1, -3, 0)
LINEAR_DENSITY = (1, -1, 0)
PRESSURE = (1, -1, -2)
BENDING_STIFFNESS = (1, 3, -2)
TORQUE = (1, 2, -2)
FORCE = (1, 1, -2)
TORQUE_TIME = (1, 2, -1)  # N m s: the gimbal loop's rate gain

DIMENSION_NAMES = {
    DIMENSIONLESS: "dimensionless number or angle (rad, deg)",
    MASS: "mass (kg)",
    LENGTH: "length (m)",
    TIME: "time (s)",
    RATE: "angular rate (rad/s)",
    INERTIA: "moment of inertia (kg*m^2)",
    DENSITY: "density (kg/m^3)",
    LINEAR_DENSITY: "mass per length (kg/m)",
    PRESSURE: "modulus / pressure (Pa)",
    BENDING_STIFFNESS: "bending stiffness (N*m^2)",
    TORQUE: "torque (N*m)",
    FORCE: "force (N)",
    TORQUE_TIME: "torque times time (N*m*s)",
}

# name -> (factor to SI, dimension)
_UNITS: dict[str, tuple[float, tuple[int, int, int]]] = {
    "m": (1.0, LENGTH),
    "cm": (0.01, LENGTH),
    "mm": (0.001, LENGTH),
    "km": (1000.0, LENGTH),
    "ft": (FOOT, LENGTH),
    "in": (INCH, LENGTH),
    "kg": (1.0, MASS),
    "g": (0.001, MASS),
    "slug": (SLUG, MASS),
    "lbm": (POUND_MASS, MASS),
    "s": (1.0, TIME),
    "ms": (1e-3, TIME),
    "us": (1e-6, TIME),
    "µs": (1e-6, TIME),
    "min": (60.0, TIME),
    "h": (3600.0, TIME),
    "day": (86400.0, TIME),
    "rad": (1.0, DIMENSIONLESS),
    "deg": (math.pi / 180.0, DIMENSIONLESS),
    "rev": (2.0 * math.pi, DIMENSIONLESS),
    "Hz": (2.0 * math.pi, RATE),
    "mHz": (2e-3 * math.pi, RATE),
    "N": (1.0, FORCE),
    "lbf": (POUND_FORCE, FORCE),
    "Pa": (1.0, PRESSURE),
    "kPa": (1e3, PRESSURE),
    "MPa": (1e6, PRESSURE),
    "GPa": (1e9, PRESSURE),
    "psi": (PSI, PRESSURE),
}

_NUMBER = re.compile(r"^\s*([+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)\s*(.*?)\s*$")
_TERM = re.compile(r"^([A-Za-zµ]+)(?:\^([+-]?\d+))?$")


def _unit(expr: str) -> tuple[float, tuple[int, int, int]]:
    """Factor to SI and dimension of a unit expression such as ``slug*ft^2`` or ``rad/s``."""
    factor, dim = 1.0, [0, 0, 0]
    tokens = re.split(r"\s*([*/·]|\s)\s*", expr.strip())
    # re.split alternates terms (even places) and operators (odd places); an empty term means a
    # leading, trailing or doubled operator ("ft/", "/s", "ft*/s"), which is malformed.
    if any(not token for token in tokens[::2]):
        raise UnitError(f"malformed unit {expr!r}: an operator (* or /) lacks a unit on one side")
    op = "*"
    for token in tokens:
        if token in ("*", "/", "·", " "):
            if token == "/":
                op = "/"
            continue
        match = _TERM.match(token)
        if not match:
            raise UnitError(f"cannot read unit {token!r} in {expr!r}")
        name, power = match.group(1), int(match.group(2) or 1)
        if name == "lb":
            raise UnitError(f"unit 'lb' in {expr!r} is ambiguous: write lbf (force) or lbm (mass)")
        if name not in _UNITS:
            raise UnitError(f"unknown unit {name!r} in {expr!r}; known units: {', '.join(_UNITS)}")
        f, d = _UNITS[name]
        sign = -1 if op == "/" else 1
        try:
            factor *= f ** (sign * power)
        except OverflowError:
            raise UnitError(f"unit {token!r} in {expr!r}: the power {power} is out of range") from None
        for k in range(3):
            dim[k] += sign * power * d[k]
        op = "*"
    return factor, (dim[0], dim[1], dim[2])


def article(noun: str) -> str:
    """``noun`` with its indefinite article (``"an angular rate"``)."""
    return ("an " if noun[:1] in "aeiou" else "a ") + noun


def parse_quantity(text, dimension: tuple[int, int, int]) -> float:
    """Value in SI of a quantity string or a bare number (taken as already in SI).

    Parameters
    ----------
    text : str or float
        ``"150 ft"``, ``"1.9e7 psi"``, ``45.72`` ...
    dimension : tuple of int
        Expected (mass, length, time) exponents, e.g. :data:`LENGTH`.

    Raises
    ------
    UnitError
        When the string cannot be read or its dimension is not ``dimension``.
    """
    if isinstance(text, bool):
        raise UnitError(f"expected a number or a quantity string, got {text!r}")
    if isinstance(text, int | float):
        return float(text)
    if not isinstance(text, str):
        raise UnitError(f"expected a number or a quantity string, got {text!r}")
    match = _NUMBER.match(text)
    if not match:
        raise UnitError(f"cannot read a number at the start of {text!r}")
    value = float(match.group(1))
    unit = match.group(2)
    if not unit:
        return value
    factor, dim = _unit(unit)
    if dim != dimension:
        raise UnitError(
            f"{text!r} is {article(DIMENSION_NAMES.get(dim, str(dim)))}, "
            f"expected {article(DIMENSION_NAMES.get(dimension, str(dimension)))}"
        )
    return value * factor


def quantity(text, dimension: tuple[int, int, int], *, dimension_name: str | None = None,
             positive: bool = False, nonnegative: bool = False) -> float:
    """The one reader of a user's quantity (configuration files and command-line options alike): the SI
    value of ``text`` (a number, taken as SI, or a quantity string), checked finite (and positive or
    non-negative when asked).

    Parameters
    ----------
    text : str or float
        ``"150 ft"``, ``"2 h"``, ``"1 mHz"``, ``45.72`` ...
    dimension : tuple of int
        Expected (mass, length, time) exponents.
    dimension_name : str, optional
        How the expected dimension is named in messages (default :data:`DIMENSION_NAMES`).
    positive, nonnegative : bool
        Also require ``> 0`` (``>= 0``).

    Raises
    ------
    UnitError
        One line: what could not be read, or what the value is and what is expected.
    """
    accepted = dimension_name or DIMENSION_NAMES.get(dimension, str(dimension))
    try:
        value = parse_quantity(text, dimension)
    except UnitError as exc:
        message = str(exc)
        if "expected" not in message:
            message = f"{message}; expected {article(accepted)}"
        elif dimension not in DIMENSION_NAMES:
            message = f"{message.split(', expected')[0]}, expected {article(accepted)}"
        raise UnitError(message) from None
    try:
        return check_finite("the value", value, positive=positive, nonnegative=nonnegative)
    except ParameterError as exc:
        raise UnitError(str(exc).removeprefix("the value ")) from None


def dimension_of(unit: str) -> tuple[int, int, int]:
    """Physical dimension of a unit expression (for example ``dimension_of("slug*ft^2") == INERTIA``)."""
    return _unit(unit)[1]


def to_unit(value_si: float, unit: str) -> float:
    """Express an SI value in ``unit`` (for example ``to_unit(45.72, "ft") == 150``)."""
    factor, _ = _unit(unit)
    return value_si / factor
