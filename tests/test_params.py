"""Physical parameters (reactionboom.params): Table 1, derived quantities, validation.

References
----------
[Paper]   *Analysis of a Wheel-Damped Reaction Boom Control System*, Table 1 (the nominal satellite, in
          English units): density 0.9225e-2 slug/in^3, modulus 1.9e7 lb/in^2, STEM diameter 0.5 in,
          wall 0.002 in, length 150 ft, tip mass 0.465 slug, vehicle mass 42.88 slug, gimbal offset
          g1 = 3 ft, g2 = 5 ft, roll inertia 2820 slug ft^2, pitch inertia 1930 slug ft^2.
[DESIGN]  docs/model.md, 'Geometry and parameters' and 'Choices not in the paper, and why': STEM tube
          area pi d t, second moment pi d^3 t / 8, mass per length rho * area; tip mass a point mass;
          damping 0.1-1 %; geosynchronous orbit.
"""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import reactionboom
from reactionboom import units
from reactionboom.errors import ParameterError
from reactionboom.params import (
    DEFAULT_DAMPING_RATIO,
    DEFAULT_WHEEL_INERTIA,
    GEOSYNCHRONOUS_RATE,
    Boom,
    Config,
    Damping,
    Orbit,
    Section,
    StemTube,
    TipMass,
    Vehicle,
    Wheel,
)
from reactionboom.units import to_unit

REL = 1e-12

# Table 1 of [Paper], typed here independently of params.TABLE_1.
TABLE_1 = {
    ("boom", "density"): (0.9225e-2, "slug/in^3"),
    ("boom", "modulus"): (1.9e7, "psi"),
    ("boom", "diameter"): (0.5, "in"),
    ("boom", "thickness"): (0.002, "in"),
    ("boom", "length"): (150.0, "ft"),
    ("tip", "mass"): (0.465, "slug"),
    ("vehicle", "mass"): (42.88, "slug"),
    ("vehicle", "g1"): (3.0, "ft"),
    ("vehicle", "g2"): (5.0, "ft"),
    ("vehicle", "roll_inertia"): (2820.0, "slug*ft^2"),
    ("vehicle", "pitch_inertia"): (1930.0, "slug*ft^2"),
}


def _si_of(config, part, name):
    if part == "boom":
        return config.boom.length if name == "length" else getattr(config.boom.section, name)
    if part == "tip":
        return config.tip.mass
    if name in ("g1", "g2"):
        return config.vehicle.gimbal_offset[name == "g2"]
    return getattr(config.vehicle, name)


@pytest.fixture(scope="module")
def nom():
    return reactionboom.nominal()


# --- Table 1 ----------------------------------------------------------------------------------
@pytest.mark.parametrize(("key", "paper"), list(TABLE_1.items()), ids=[".".join(k) for k in TABLE_1])
def test_nominal_converted_back_is_table_1(nom, key, paper):
    value, unit = paper
    assert to_unit(_si_of(nom, *key), unit) == pytest.approx(value, rel=REL)


def test_nominal_si_values(nom):
    # hand conversions with the exact factors of [NIST811] (see test_units.py)
    assert nom.boom.length == pytest.approx(45.72, rel=1e-15)
    assert nom.boom.section.diameter == pytest.approx(0.0127, rel=1e-15)
    assert nom.boom.section.thickness == pytest.approx(5.08e-5, rel=1e-15)
    assert nom.vehicle.gimbal_offset == pytest.approx((0.9144, 1.524), rel=1e-15)
    assert nom.tip.mass == pytest.approx(0.465 * 14.593902937206365, rel=1e-14)
    assert nom.vehicle.pitch_inertia == pytest.approx(1930 * 14.593902937206365 * 0.3048**2, rel=1e-14)
    assert nom.boom.section.modulus == pytest.approx(1.31000388570e11, rel=1e-11)


def test_nominal_defaults(nom):
    # choices the paper does not make [DESIGN]: light damping, geosynchronous orbit
    assert nom.wheel.inertia == DEFAULT_WHEEL_INERTIA == 0.05
    assert nom.damping.ratio == DEFAULT_DAMPING_RATIO
    assert 0.001 <= nom.damping.ratio <= 0.01
    assert nom.orbit.rate == GEOSYNCHRONOUS_RATE == pytest.approx(2 * math.pi / 86164.0905, rel=1e-15)
    assert nom.vehicle.yaw_inertia is None and nom.vehicle.roll_minus_yaw == 0.0
    assert isinstance(nom.boom.section, StemTube)


def test_nominal_is_a_fresh_equal_value():
    assert reactionboom.nominal() == reactionboom.nominal()
    assert isinstance(reactionboom.nominal(), reactionboom.Config)


# --- derived quantities -------------------------------------------------------------------------
def test_tube_section_formulas(nom):
    sec = nom.boom.section
    d, t = sec.diameter, sec.thickness
    assert sec.area == pytest.approx(math.pi * d * t, rel=1e-15)
    assert sec.second_moment == pytest.approx(math.pi * d**3 * t / 8, rel=1e-15)
    assert sec.mass_per_length == pytest.approx(sec.density * math.pi * d * t, rel=1e-15)
    assert sec.EI == pytest.approx(sec.modulus * math.pi * d**3 * t / 8, rel=1e-15)
    # thin-walled tube against the exact annulus pi/64 (D^4 - d^4) with mean diameter d: the thin
    # formula drops only the t^2 term, relative (t/d)^2 = 1.6e-5 here
    outer, inner = d + t, d - t
    assert sec.second_moment == pytest.approx(math.pi / 64 * (outer**4 - inner**4), rel=2e-5)
    assert sec.area == pytest.approx(math.pi / 4 * (outer**2 - inner**2), rel=1e-12)


def test_derived_quantities_by_hand_in_english_units(nom):
    # The same numbers computed in the paper's own units, then converted.
    area_in2 = math.pi * 0.5 * 0.002  # in^2
    m_slug_per_in = 0.9225e-2 * area_in2  # slug/in
    m_slug_per_ft = 12 * m_slug_per_in
    EI_lbf_in2 = 1.9e7 * math.pi * 0.5**3 * 0.002 / 8  # lbf in^2
    boom_mass_slug = m_slug_per_ft * 150
    assert m_slug_per_ft == pytest.approx(3.47774e-4, rel=1e-5)  # printed value, 6 digits
    assert EI_lbf_in2 == pytest.approx(1865.32, rel=1e-5)
    assert to_unit(nom.boom.mass_per_length, "slug/ft") == pytest.approx(m_slug_per_ft, rel=REL)
    assert to_unit(nom.boom.EI, "lbf*in^2") == pytest.approx(EI_lbf_in2, rel=REL)
    assert to_unit(nom.boom.mass, "slug") == pytest.approx(boom_mass_slug, rel=REL)
    assert nom.tip_mass_ratio == pytest.approx(0.465 / boom_mass_slug, rel=REL)
    assert to_unit(nom.boom.pivot_inertia, "slug*ft^2") == pytest.approx(boom_mass_slug * 150**2 / 3, rel=REL)
    assert to_unit(nom.total_mass, "slug") == pytest.approx(42.88 + 0.465 + boom_mass_slug, rel=REL)
    # SI checks of the same, one digit less than printed by `reactionboom params`
    assert nom.boom.mass_per_length == pytest.approx(0.0166515, rel=1e-5)
    assert nom.boom.EI == pytest.approx(5.35312, rel=1e-5)
    assert nom.boom.mass == pytest.approx(0.761308, rel=1e-5)
    assert nom.tip_mass_ratio == pytest.approx(8.91383, rel=1e-5)


def test_boom_properties_consistent(nom):
    boom = nom.boom
    assert boom.mass_per_length == boom.section.mass_per_length
    assert boom.EI == boom.section.EI
    assert boom.mass == pytest.approx(boom.mass_per_length * boom.length, rel=1e-15)
    assert boom.pivot_inertia == pytest.approx(boom.mass * boom.length**2 / 3, rel=1e-15)
    assert nom.tip_mass_ratio == pytest.approx(nom.tip.mass / boom.mass, rel=1e-15)
    assert nom.total_mass == pytest.approx(nom.vehicle.mass + boom.mass + nom.tip.mass, rel=1e-15)


def test_section_alternative(nom):
    tube = nom.boom.section
    sec = Section(mass_per_length=tube.mass_per_length, EI=tube.EI)
    boom = Boom(length=nom.boom.length, section=sec)
    assert boom.mass_per_length == tube.mass_per_length
    assert boom.EI == tube.EI
    assert boom.mass == pytest.approx(nom.boom.mass, rel=1e-15)
    config = dataclasses.replace(nom, boom=boom)
    assert config.tip_mass_ratio == pytest.approx(nom.tip_mass_ratio, rel=1e-15)
    assert config.total_mass == pytest.approx(nom.total_mass, rel=1e-15)


def test_yaw_inertia_gives_roll_minus_yaw(nom):
    veh = dataclasses.replace(nom.vehicle, yaw_inertia=1000.0)
    assert veh.roll_minus_yaw == pytest.approx(nom.vehicle.roll_inertia - 1000.0)


def test_zero_tip_mass_gives_zero_ratio(nom):
    config = dataclasses.replace(nom, tip=TipMass(0.0))
    assert config.tip_mass_ratio == 0.0
    assert config.total_mass == pytest.approx(nom.vehicle.mass + nom.boom.mass)


# --- validation ---------------------------------------------------------------------------------
def valid():
    """Keyword arguments of every class, all valid."""
    return {
        StemTube: dict(diameter=0.0127, thickness=5.08e-5, density=8215.5, modulus=1.31e11),
        Section: dict(mass_per_length=0.0167, EI=5.35),
        Boom: dict(length=45.72, section=Section(0.0167, 5.35)),
        TipMass: dict(mass=6.79),
        Vehicle: dict(mass=625.8, pitch_inertia=2616.7, roll_inertia=3823.4, gimbal_offset=(0.9144, 1.524)),
        Wheel: dict(inertia=0.05),
        Orbit: dict(rate=7.29e-5),
        Damping: dict(ratio=0.005),
    }


# (class, field, name in the message, zero accepted)
POSITIVE_FIELDS = [
    (StemTube, "diameter", "boom.diameter"),
    (StemTube, "thickness", "boom.thickness"),
    (StemTube, "density", "boom.density"),
    (StemTube, "modulus", "boom.modulus"),
    (Section, "mass_per_length", "boom.mass_per_length"),
    (Section, "EI", "boom.bending_stiffness"),
    (Boom, "length", "boom.length"),
    (Vehicle, "mass", "vehicle.mass"),
    (Vehicle, "pitch_inertia", "vehicle.pitch_inertia"),
    (Vehicle, "roll_inertia", "vehicle.roll_inertia"),
    (Vehicle, "yaw_inertia", "vehicle.yaw_inertia"),
    (Wheel, "inertia", "wheel.inertia"),
]
NONNEGATIVE_FIELDS = [
    (TipMass, "mass", "tip.mass"),  # no tip mass: the uniform boom
    (Orbit, "rate", "orbit.rate"),  # 0 turns orbital and gravity-gradient terms off [DESIGN]
    (Damping, "ratio", "damping.ratio"),  # undamped modes
]
ALL_SCALAR_FIELDS = POSITIVE_FIELDS + NONNEGATIVE_FIELDS


def _build(cls, name, value):
    kwargs = valid()[cls]
    kwargs[name] = value
    return cls(**kwargs)


def _ids(cases):
    return [c[2] for c in cases]


def test_exact_message_example():
    with pytest.raises(ParameterError) as info:
        Boom(length=-1.0, section=Section(0.0167, 5.35))
    assert str(info.value) == "boom.length must be positive, got -1.0"


@pytest.mark.parametrize(("cls", "name", "label"), POSITIVE_FIELDS, ids=_ids(POSITIVE_FIELDS))
@pytest.mark.parametrize("bad", [-1.0, 0.0, -0.0, -1e-300])
def test_non_positive_refused(cls, name, label, bad):
    with pytest.raises(ParameterError, match=rf"^{re.escape(label)} must be positive, got "):
        _build(cls, name, bad)


@pytest.mark.parametrize(("cls", "name", "label"), NONNEGATIVE_FIELDS, ids=_ids(NONNEGATIVE_FIELDS))
def test_zero_accepted_negative_refused(cls, name, label):
    assert getattr(_build(cls, name, 0.0), name) == 0.0
    with pytest.raises(ParameterError, match=rf"^{re.escape(label)} must be zero or positive, got -1.0"):
        _build(cls, name, -1.0)


@pytest.mark.parametrize(("cls", "name", "label"), ALL_SCALAR_FIELDS, ids=_ids(ALL_SCALAR_FIELDS))
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, np.nan])
def test_non_finite_refused(cls, name, label, bad):
    with pytest.raises(ParameterError, match=rf"^{re.escape(label)} must be finite, got "):
        _build(cls, name, bad)


@pytest.mark.parametrize(("cls", "name", "label"), ALL_SCALAR_FIELDS, ids=_ids(ALL_SCALAR_FIELDS))
@pytest.mark.parametrize("bad", ["1.0", "3 ft", True, False, [1.0], 1 + 0j, object()])
def test_wrong_type_refused(cls, name, label, bad):
    with pytest.raises(ParameterError, match=rf"^{re.escape(label)} must be a real number, got "):
        _build(cls, name, bad)


@pytest.mark.parametrize(("cls", "name", "label"), ALL_SCALAR_FIELDS, ids=_ids(ALL_SCALAR_FIELDS))
@pytest.mark.parametrize("given", [1, np.float32(0.5), np.float64(0.25), np.int64(2)])
def test_numbers_stored_as_python_floats(cls, name, label, given):
    if cls is Damping and given >= 1:
        given = 0  # the ratio must stay below 1
    kwargs = valid()[cls]
    if cls is StemTube and name == "thickness":
        kwargs["diameter"] = 10.0  # keep the wall thin
    kwargs[name] = given
    obj = cls(**kwargs)
    value = getattr(obj, name)
    assert type(value) is float and value == float(given)


def test_float32_input_keeps_double_precision_in_derived_values():
    # A float32 length used to be stored as given, so boom.mass was computed (and returned) in
    # single precision.
    boom = Boom(length=np.float32(45.72), section=Section(0.0166515, 5.35))
    assert type(boom.mass) is float
    assert boom.mass == pytest.approx(float(np.float32(45.72)) * 0.0166515, rel=1e-15)


def test_yaw_none_accepted():
    assert _build(Vehicle, "yaw_inertia", None).yaw_inertia is None


@pytest.mark.parametrize("thickness", [0.0127 / 2, 0.0127, 1.0])
def test_thickness_at_or_above_half_diameter_refused(thickness):
    with pytest.raises(ParameterError, match=r"boom\.thickness must be less than half the diameter"):
        _build(StemTube, "thickness", thickness)


def test_thickness_just_below_half_diameter_accepted():
    tube = _build(StemTube, "thickness", math.nextafter(0.0127 / 2, 0.0))
    assert tube.thickness < tube.diameter / 2


@pytest.mark.parametrize("ratio", [1.0, 1.5, 100.0])
def test_damping_ratio_at_or_above_one_refused(ratio):
    with pytest.raises(ParameterError, match=r"damping.ratio must be below 1"):
        Damping(ratio)


def test_orbit_rate_zero_accepted():
    assert Orbit(0.0).rate == 0.0
    assert Orbit(0).rate == 0.0


@pytest.mark.parametrize("offset", [(0.0, 0.0), (-1.0, 2.0), [0.5, -0.5], (3, 5)])
def test_gimbal_offset_any_sign_stored_as_tuple_of_floats(offset):
    veh = _build(Vehicle, "gimbal_offset", offset)
    assert veh.gimbal_offset == tuple(float(g) for g in offset)
    assert type(veh.gimbal_offset) is tuple and all(type(g) is float for g in veh.gimbal_offset)


@pytest.mark.parametrize("offset", [(1.0,), (1.0, 2.0, 3.0), 1.0, "3 ft", None, np.array([1.0, 2.0])])
def test_gimbal_offset_must_be_a_pair(offset):
    with pytest.raises(ParameterError, match=r"vehicle.gimbal_offset must be a pair"):
        _build(Vehicle, "gimbal_offset", offset)


@pytest.mark.parametrize(
    ("offset", "label"),
    [((math.nan, 1.0), r"gimbal_offset\[0\] must be finite"), ((1.0, math.inf), r"gimbal_offset\[1\] must be finite"),
     (("3 ft", 1.0), r"gimbal_offset\[0\] must be a real number"), ((1.0, True), r"gimbal_offset\[1\] must be a real")],
)
def test_gimbal_offset_components_checked(offset, label):
    with pytest.raises(ParameterError, match=label):
        _build(Vehicle, "gimbal_offset", offset)


@pytest.mark.parametrize("section", [None, 1.0, (0.0167, 5.35), {"mass_per_length": 1, "EI": 1}])
def test_boom_section_type(section):
    with pytest.raises(ParameterError, match=r"boom.section must be a StemTube or a Section"):
        Boom(length=1.0, section=section)


@pytest.mark.parametrize("part", ["boom", "tip", "vehicle", "wheel", "orbit", "damping"])
def test_config_part_types(nom, part):
    with pytest.raises(ParameterError, match=rf"config.{part} must be a "):
        dataclasses.replace(nom, **{part: 1.0})
    with pytest.raises(ParameterError, match=rf"config.{part} must be a "):
        dataclasses.replace(nom, **{part: None})


def test_config_defaults():
    c = Config(boom=Boom(1.0, Section(1.0, 1.0)), tip=TipMass(0.0), vehicle=Vehicle(1.0, 1.0, 1.0, (0.0, 0.0)))
    assert c.wheel == Wheel() and c.orbit == Orbit() and c.damping == Damping()


def test_errors_are_value_errors():
    with pytest.raises(ValueError):
        TipMass(-1.0)


# --- frozen -----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("get", "attr"),
    [
        (lambda c: c, "boom"),
        (lambda c: c.boom, "length"),
        (lambda c: c.boom.section, "diameter"),
        (lambda c: c.tip, "mass"),
        (lambda c: c.vehicle, "gimbal_offset"),
        (lambda c: c.wheel, "inertia"),
        (lambda c: c.orbit, "rate"),
        (lambda c: c.damping, "ratio"),
    ],
)
def test_frozen(nom, get, attr):
    obj = get(nom)
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(obj, attr, 1.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        delattr(obj, attr)


def test_frozen_section():
    with pytest.raises(dataclasses.FrozenInstanceError):
        Section(1.0, 1.0).EI = 2.0


def test_hashable_and_equal_by_value(nom):
    assert hash(reactionboom.nominal()) == hash(nom)
    assert {nom: 1}[reactionboom.nominal()] == 1


# --- hypothesis ---------------------------------------------------------------------------------
pos = st.floats(min_value=1e-6, max_value=1e6, allow_nan=False, allow_infinity=False)


@settings(max_examples=150, deadline=None)
@given(
    d=pos, t_frac=st.floats(min_value=1e-6, max_value=0.499), rho=pos, E=pos, L=pos, tip=st.one_of(st.just(0.0), pos),
    mv=pos, iy=pos, ir=pos, g1=st.floats(-1e3, 1e3), g2=st.floats(-1e3, 1e3), iw=pos,
    w0=st.one_of(st.just(0.0), pos), zeta=st.floats(min_value=0.0, max_value=0.999),
)
def test_random_valid_parameters(d, t_frac, rho, E, L, tip, mv, iy, ir, g1, g2, iw, w0, zeta):
    t = t_frac * d
    assume(t > 0 and t < d / 2)
    config = Config(
        boom=Boom(L, StemTube(diameter=d, thickness=t, density=rho, modulus=E)),
        tip=TipMass(tip),
        vehicle=Vehicle(mass=mv, pitch_inertia=iy, roll_inertia=ir, gimbal_offset=(g1, g2)),
        wheel=Wheel(iw),
        orbit=Orbit(w0),
        damping=Damping(zeta),
    )
    sec, boom = config.boom.section, config.boom
    for q in (sec.area, sec.second_moment, sec.mass_per_length, sec.EI, boom.mass, boom.pivot_inertia,
              config.total_mass):
        assert q > 0 and math.isfinite(q)
    assert config.tip_mass_ratio >= 0
    assert sec.area == pytest.approx(math.pi * d * t, rel=1e-14)
    assert sec.second_moment == pytest.approx(math.pi * d**3 * t / 8, rel=1e-14)
    # consistency: I = A d^2 / 8 for the thin tube, mass and inertia from m and L
    assert sec.second_moment == pytest.approx(sec.area * d**2 / 8, rel=1e-14)
    assert boom.mass == pytest.approx(rho * sec.area * L, rel=1e-14)
    assert boom.pivot_inertia == pytest.approx(boom.mass * L**2 / 3, rel=1e-14)
    assert config.tip_mass_ratio * boom.mass == pytest.approx(tip, rel=1e-14)
    assert config.total_mass == pytest.approx(mv + boom.mass + tip, rel=1e-14)
    assert config.vehicle.gimbal_offset == (g1, g2)
    # the section form with the same m and EI gives the same boom
    alt = Boom(L, Section(sec.mass_per_length, sec.EI))
    assert (alt.mass, alt.EI) == (boom.mass, boom.EI)


@settings(max_examples=100, deadline=None)
@given(length=st.floats(max_value=0.0) | st.sampled_from([math.nan, math.inf]))
def test_random_invalid_length(length):
    with pytest.raises(ParameterError, match=r"boom\.length"):
        Boom(length, Section(1.0, 1.0))


def test_units_factor_used_by_nominal_is_the_slug(nom):
    # the tip mass in kg is exactly 0.465 slug (one rounding)
    assert nom.tip.mass == 0.465 * units.SLUG
