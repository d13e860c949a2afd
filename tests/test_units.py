"""Units: exact English-to-SI factors and the quantity-string parser (reactionboom.units).

References
----------
[NIST811] NIST Special Publication 811 (2008), "Guide for the Use of the International System of
          Units", appendix B.8/B.9: 1 ft = 0.3048 m, 1 in = 0.0254 m, 1 lb (avoirdupois) =
          0.45359237 kg (all exact, international yard and pound agreement of 1959),
          standard acceleration of gravity g_n = 9.80665 m/s^2 (exact, 3rd CGPM 1901),
          1 lbf = 4.448 222 E+00 N, 1 slug = 1.459 390 E+01 kg, 1 psi = 6.894 757 E+03 Pa.
[IERS]    IERS Conventions (2010), Technical Note 36, table 1.1: nominal mean angular velocity of the
          Earth 7.292 115 E-05 rad/s; mean sidereal day 86164.0905 s.
"""

from __future__ import annotations

import math
import re
from fractions import Fraction

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reactionboom import units
from reactionboom.errors import ParameterError, ReactionBoomError, UnitError
from reactionboom.units import parse_quantity, to_unit

# exact values as fractions [NIST811]
FT = Fraction("0.3048")
IN = Fraction("0.0254")
LBM = Fraction("0.45359237")
GN = Fraction("9.80665")
LBF = LBM * GN
SLUG = LBF / FT  # lbf s^2 / ft
PSI = LBF / IN**2


def close(a, b, rel=1e-15):
    return math.isclose(a, b, rel_tol=rel, abs_tol=0.0)


# --- the factors ------------------------------------------------------------------------------
def test_defining_factors_are_exact():
    # [NIST811] exact by definition (1959 agreement; 3rd CGPM)
    assert units.FOOT == 0.3048
    assert units.INCH == 0.0254
    assert units.POUND_MASS == 0.45359237
    assert units.STANDARD_GRAVITY == 9.80665
    assert units.INCH * 12 == pytest.approx(units.FOOT, rel=1e-16)


def test_pound_force_slug_psi_match_exact_rational_values():
    # lbf = lbm * g_n = 4.4482216152605 N exactly [NIST811]
    assert LBF == Fraction("4.4482216152605")
    assert close(units.POUND_FORCE, float(LBF))
    assert close(units.SLUG, float(SLUG))
    assert close(units.PSI, float(PSI))


def test_slug_and_psi_digits():
    # slug = lbf s^2/ft = 14.593902937206... kg; psi = 6894.757293168... Pa [NIST811 gives 7 digits]
    assert f"{units.SLUG:.12f}".startswith("14.593902937")
    assert f"{units.PSI:.9f}".startswith("6894.757293168")
    assert round(units.SLUG, 5) == 14.59390  # NIST SP 811: 1.459 390 E+01
    assert round(units.PSI, 3) == 6894.757  # NIST SP 811: 6.894 757 E+03
    assert round(units.POUND_FORCE, 6) == 4.448222  # NIST SP 811: 4.448 222 E+00


def test_sidereal_day_and_earth_rate():
    assert units.SIDEREAL_DAY == 86164.0905  # [IERS]
    assert 2 * math.pi / units.SIDEREAL_DAY == pytest.approx(7.292115e-5, rel=2e-7)  # [IERS]


# --- parse_quantity ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("text", "dimension", "expected"),
    [
        ("150 ft", units.LENGTH, 150 * FT),  # Table 1 boom length
        ("3 ft", units.LENGTH, 3 * FT),  # Table 1 g1
        ("5 ft", units.LENGTH, 5 * FT),
        ("0.5 in", units.LENGTH, Fraction("0.5") * IN),
        ("0.002 in", units.LENGTH, Fraction("0.002") * IN),
        ("1.9e7 psi", units.PRESSURE, Fraction("1.9e7") * PSI),
        ("1930 slug*ft^2", units.INERTIA, 1930 * SLUG * FT**2),
        ("2820 slug ft^2", units.INERTIA, 2820 * SLUG * FT**2),  # a space multiplies
        ("2820 slug · ft^2", units.INERTIA, 2820 * SLUG * FT**2),
        ("0.9225e-2 slug/in^3", units.DENSITY, Fraction("0.9225e-2") * SLUG / IN**3),
        ("0.465 slug", units.MASS, Fraction("0.465") * SLUG),
        ("42.88 slug", units.MASS, Fraction("42.88") * SLUG),
        ("1 lbm", units.MASS, LBM),
        ("1 lbf", units.FORCE, LBF),
        ("1 lbf*s^2/ft", units.MASS, SLUG),  # the slug's definition through the parser
        ("1 lbf/in^2", units.PRESSURE, PSI),
        ("1 lbf*ft^2", units.BENDING_STIFFNESS, LBF * FT**2),
        ("5.35 N*m^2", units.BENDING_STIFFNESS, Fraction("5.35")),
        ("0.0167 kg/m", units.LINEAR_DENSITY, Fraction("0.0167")),
        ("7.29e-5 rad/s", units.RATE, Fraction("7.29e-5")),
        ("2 N*m", units.TORQUE, Fraction(2)),
        ("131 GPa", units.PRESSURE, Fraction(131) * 10**9),
        ("12.7 mm", units.LENGTH, Fraction("0.0127")),
        ("150ft", units.LENGTH, 150 * FT),  # no space needed
        ("  +150 ft  ", units.LENGTH, 150 * FT),
        ("-3 ft", units.LENGTH, -3 * FT),  # sign is the caller's business (params validate)
        (".5 in", units.LENGTH, Fraction("0.5") * IN),
        ("45.72", units.LENGTH, Fraction("45.72")),  # a bare number string is SI
    ],
)
def test_parse_quantity_values(text, dimension, expected):
    assert close(parse_quantity(text, dimension), float(expected), rel=4e-16)


def test_rates_with_angles_and_time():
    assert close(parse_quantity("1 rev/day", units.RATE), 2 * math.pi / 86400)
    assert close(parse_quantity("1 rev/s", units.RATE), 2 * math.pi)
    assert close(parse_quantity("1 Hz", units.RATE), parse_quantity("1 rev/s", units.RATE))
    assert close(parse_quantity("15 deg/h", units.RATE), 15 * math.pi / 180 / 3600)
    assert close(parse_quantity("360 deg", units.DIMENSIONLESS), 2 * math.pi)


def test_division_reads_left_to_right():
    # "a/b*c" is (a/b)*c (module docstring): ft/s*s is a length
    assert close(parse_quantity("3 ft/s*s", units.LENGTH), 3 * 0.3048)
    assert close(parse_quantity("3 ft/s^2*s^2", units.LENGTH), 3 * 0.3048)
    assert close(parse_quantity("1 ft^-1", (0, -1, 0)), 1 / 0.3048)


@pytest.mark.parametrize("value", [0, 1, 45.72, -2.5, 1e-30, 7.292115e-5])
def test_bare_numbers_are_si(value):
    out = parse_quantity(value, units.LENGTH)
    assert out == value and type(out) is float


def test_dimension_of():
    assert units.dimension_of("slug*ft^2") == units.INERTIA
    assert units.dimension_of("slug/in^3") == units.DENSITY
    assert units.dimension_of("psi") == units.PRESSURE
    assert units.dimension_of("rev/day") == units.RATE
    assert units.dimension_of("lbf*ft^2") == units.BENDING_STIFFNESS


# --- errors -----------------------------------------------------------------------------------
def test_unit_error_hierarchy():
    assert issubclass(UnitError, ParameterError)
    assert issubclass(UnitError, ReactionBoomError)
    assert issubclass(UnitError, ValueError)


@pytest.mark.parametrize("text", ["3 furlong", "3 Ft", "3 slugs", "3 ft*parsec"])
def test_unknown_unit(text):
    with pytest.raises(UnitError, match="unknown unit") as info:
        parse_quantity(text, units.LENGTH)
    assert "known units" in str(info.value)


@pytest.mark.parametrize(
    ("text", "dimension", "got", "wanted"),
    [
        ("100 kg", units.LENGTH, "mass", "length"),
        ("150 ft", units.MASS, "length", "mass"),
        ("1930 slug*ft", units.INERTIA, "(1, 1, 0)", "moment of inertia"),
        ("1.9e7 psi", units.BENDING_STIFFNESS, "pressure", "bending stiffness"),
        ("7.29e-5 rad", units.RATE, "dimensionless", "angular rate"),
        ("1 lbf", units.MASS, "force", "mass"),  # pound-force is not a mass
    ],
)
def test_wrong_dimension_names_both(text, dimension, got, wanted):
    with pytest.raises(UnitError) as info:
        parse_quantity(text, dimension)
    message = str(info.value)
    assert got in message and wanted in message and repr(text) in message


@pytest.mark.parametrize("text", ["1 lb", "1 lb*ft^2", "1 lb/in^2", "1 lb^2"])
def test_lb_is_ambiguous(text):
    with pytest.raises(UnitError, match="ambiguous") as info:
        parse_quantity(text, units.MASS)
    assert "lbf" in str(info.value) and "lbm" in str(info.value)


@pytest.mark.parametrize(
    "text",
    [
        "",
        "   ",
        "ft",
        "one ft",
        "nan ft",
        "inf ft",
        "1,5 ft",
        "1.5.3 ft",
        "3 3 ft",
        "3 e5 ft",
        "3 ft^",
        "3 ft^x",
        "3 ft**2",
        "3 (ft)",
        # dangling operators (these used to be silently ignored: "3 ft/" read as 3 ft)
        "3 ft/",
        "3 ft*",
        "3 /ft",
        "3 ft//s",
        "3 ft * / s",
    ],
)
def test_malformed_strings(text):
    with pytest.raises(UnitError):
        parse_quantity(text, units.LENGTH)


@pytest.mark.parametrize("value", [True, False, None, [1.0], (1.0,), {"x": 1}, b"3 ft"])
def test_non_numbers_refused(value):
    with pytest.raises(UnitError):
        parse_quantity(value, units.LENGTH)


def test_to_unit_refuses_bad_units_too():
    with pytest.raises(UnitError):
        to_unit(1.0, "lb")
    with pytest.raises(UnitError):
        to_unit(1.0, "ft/")


# --- round trip ---------------------------------------------------------------------------------
def test_to_unit_examples():
    assert to_unit(45.72, "ft") == pytest.approx(150, rel=1e-15)
    assert to_unit(units.SLUG, "slug") == 1.0
    assert to_unit(1.0, "kg") == 1.0
    assert to_unit(2 * math.pi / units.SIDEREAL_DAY, "deg/h") == pytest.approx(
        360 / (units.SIDEREAL_DAY / 3600), rel=1e-14
    )


UNIT_EXPRESSIONS = [
    "ft", "in", "m", "mm", "slug", "lbm", "kg", "g", "psi", "GPa", "slug*ft^2", "slug/in^3",
    "slug/ft", "lbf*ft^2", "rad/s", "rev/day", "deg/h", "Hz", "N*m", "lbf", "kPa",
]


@settings(max_examples=200, deadline=None)
@given(
    value=st.floats(min_value=-1e12, max_value=1e12, allow_nan=False, allow_infinity=False),
    unit=st.sampled_from(UNIT_EXPRESSIONS),
)
def test_round_trip(value, unit):
    si = parse_quantity(f"{value!r} {unit}", units.dimension_of(unit))
    back = to_unit(si, unit)
    assert back == pytest.approx(value, rel=1e-13, abs=1e-300)


@pytest.mark.parametrize("text, dimension, value", [
    ("100 ms", units.TIME, 0.1),
    ("250 us", units.TIME, 2.5e-4),
    ("250 µs", units.TIME, 2.5e-4),
    ("1 mHz", units.RATE, 2e-3 * math.pi),
    ("3.7 N*m*s", units.TORQUE_TIME, 3.7),
])
def test_small_units(text, dimension, value):
    assert units.parse_quantity(text, dimension) == pytest.approx(value, rel=1e-15)


@pytest.mark.parametrize("text, kwargs, message", [
    ("1e308 km", {}, "must be finite"),
    ("1 ft^-999999", {}, "out of range"),
    ("-1 s", {"nonnegative": True}, "must be zero or positive"),
    ("0 s", {"positive": True}, "must be positive"),
    ("1 kg", {}, "is a mass (kg), expected a time (s)"),
    ("fast", {}, "cannot read a number"),
])
def test_one_quantity_reader_refuses_in_one_line(text, kwargs, message):
    dimension = units.LENGTH if "ft^" in text or "km" in text else units.TIME
    with pytest.raises(UnitError, match=re.escape(message)):
        units.quantity(text, dimension, **kwargs)
