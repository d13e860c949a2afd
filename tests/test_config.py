"""Configuration files (reactionboom.config): TOML with units, merged with the nominal satellite.

References
----------
[Paper]   Table 1 of *Analysis of a Wheel-Damped Reaction Boom Control System*, the values of the nominal satellite.
[DESIGN]  docs/model.md, 'Geometry and parameters', and docs/architecture.md, 'Layers' (params is the
          bottom layer).
[config]  The module docstring of reactionboom.config: every key optional, tube keys or both
          mass_per_length and bending_stiffness, errors name the file, key, value and what is accepted.
[TOML]    TOML v1.0.0: ``nan`` and ``inf`` are floats, ``true``/``false`` booleans.
"""

from __future__ import annotations

import dataclasses
import math
import textwrap

import pytest

import reactionboom
from reactionboom import units
from reactionboom.config import OTHER_TABLES, SCHEMA, config_from_dict, config_toml, load_config
from reactionboom.errors import ConfigError, ParameterError
from reactionboom.params import Section, StemTube
from reactionboom.units import SIDEREAL_DAY

FULL = f"""
[boom]
length = "150 ft"
diameter = "0.5 in"
thickness = "0.002 in"
density = "0.9225e-2 slug/in^3"
modulus = "1.9e7 psi"

[tip]
mass = "0.465 slug"

[vehicle]
mass = "42.88 slug"
pitch_inertia = "1930 slug*ft^2"
roll_inertia = "2820 slug*ft^2"
gimbal_offset = ["3 ft", "5 ft"]

[wheel]
inertia = "0.05 kg*m^2"

[orbit]
rate = "{360 / SIDEREAL_DAY * 3600!r} deg/h"

[damping]
ratio = 0.005
"""


def flat(obj, prefix=""):
    """Leaves of a nested frozen dataclass, as {dotted name: value}."""
    out = {}
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        name = f"{prefix}{f.name}"
        if dataclasses.is_dataclass(value):
            out[f"{name}:type"] = type(value).__name__
            out.update(flat(value, name + "."))
        elif isinstance(value, tuple):
            out.update({f"{name}[{i}]": v for i, v in enumerate(value)})
        else:
            out[name] = value
    return out


def assert_same(a, b, rel=1e-12):
    fa, fb = flat(a), flat(b)
    assert fa.keys() == fb.keys()
    for key in fa:
        if isinstance(fa[key], float):
            assert fa[key] == pytest.approx(fb[key], rel=rel, abs=0.0), key
        else:
            assert fa[key] == fb[key], key


def changed(a, b, rel=1e-12):
    """Dotted names of the leaves that differ between ``a`` and ``b`` (or exist in one only)."""
    fa, fb = flat(a), flat(b)

    def same(x, y):
        if isinstance(x, float) and isinstance(y, float):
            return math.isclose(x, y, rel_tol=rel, abs_tol=0.0) or x == y
        return x == y

    return {k for k in fa.keys() | fb.keys() if k not in fa or k not in fb or not same(fa[k], fb[k])}


@pytest.fixture
def write(tmp_path):
    def _write(text, name="sat.toml"):
        path = tmp_path / name
        path.write_text(textwrap.dedent(text), encoding="utf-8")
        return path

    return _write


@pytest.fixture(scope="module")
def nom():
    return reactionboom.nominal()


# --- reading -----------------------------------------------------------------------------------
def test_full_file_in_paper_units_reproduces_nominal(write, nom):
    # the orbit is the geosynchronous one, a turn per sidereal day [DESIGN]
    assert_same(load_config(write(FULL)), nom)


def test_full_file_has_every_table():
    import tomllib

    assert set(tomllib.loads(FULL)) == set(SCHEMA)


def test_bare_si_numbers(write, nom):
    sec = nom.boom.section
    text = f"""
    [boom]
    length = {nom.boom.length!r}
    diameter = {sec.diameter!r}
    thickness = {sec.thickness!r}
    density = {sec.density!r}
    modulus = {sec.modulus!r}
    [tip]
    mass = {nom.tip.mass!r}
    [vehicle]
    mass = {nom.vehicle.mass!r}
    pitch_inertia = {nom.vehicle.pitch_inertia!r}
    roll_inertia = {nom.vehicle.roll_inertia!r}
    gimbal_offset = [{nom.vehicle.gimbal_offset[0]!r}, {nom.vehicle.gimbal_offset[1]!r}]
    [wheel]
    inertia = 0.05
    [orbit]
    rate = {nom.orbit.rate!r}
    [damping]
    ratio = 0.005
    """
    assert_same(load_config(write(text)), nom, rel=1e-15)


def test_toml_integers_are_si(write):
    config = load_config(write("[boom]\nlength = 30\n[vehicle]\ngimbal_offset = [0, 2]\n"))
    assert config.boom.length == 30.0 and type(config.boom.length) is float
    assert config.vehicle.gimbal_offset == (0.0, 2.0)


def test_none_and_empty_file_are_nominal(write, nom):
    assert load_config(None) == nom
    assert load_config(write("")) == nom
    assert load_config(write("# nothing\n[boom]\n[tip]\n")) == nom


@pytest.mark.parametrize(
    ("text", "field", "expected"),
    [
        ('[boom]\nlength = "100 ft"', "boom.length", 30.48),
        ('[boom]\ndiameter = "0.25 in"', "boom.section.diameter", 0.00635),
        ('[boom]\nmodulus = "200 GPa"', "boom.section.modulus", 2e11),
        ("[tip]\nmass = 0", "tip.mass", 0.0),
        ('[vehicle]\npitch_inertia = "1000 kg*m^2"', "vehicle.pitch_inertia", 1000.0),
        ('[vehicle]\nyaw_inertia = "2000 slug*ft^2"', "vehicle.yaw_inertia", 2000 * units.SLUG * 0.3048**2),
        ('[vehicle]\ngimbal_offset = ["-1 ft", "0 m"]', "vehicle.gimbal_offset[0]", -0.3048),
        ("[wheel]\ninertia = 0.2", "wheel.inertia", 0.2),
        ("[orbit]\nrate = 0", "orbit.rate", 0.0),  # the switch that turns orbital terms off [DESIGN]
        ('[orbit]\nrate = "1 rev/day"', "orbit.rate", 2 * math.pi / 86400),
        ("[damping]\nratio = 0.01", "damping.ratio", 0.01),
        ("[damping]\nratio = 0", "damping.ratio", 0.0),
    ],
)
def test_subset_merges_with_nominal(write, nom, text, field, expected):
    config = load_config(write(text))
    assert flat(config)[field] == pytest.approx(expected, rel=1e-15)
    diff = changed(config, nom)
    if field == "vehicle.gimbal_offset[0]":
        assert diff == {"vehicle.gimbal_offset[0]", "vehicle.gimbal_offset[1]"}
    else:
        assert diff == {field}


def test_tube_subset_keeps_the_rest_of_the_tube(write, nom):
    config = load_config(write('[boom]\nthickness = "0.004 in"\n'))
    assert isinstance(config.boom.section, StemTube)
    assert config.boom.section.thickness == pytest.approx(0.004 * 0.0254, rel=1e-15)
    assert config.boom.mass == pytest.approx(2 * nom.boom.mass, rel=1e-14)  # mass linear in t
    assert config.boom.EI == pytest.approx(2 * nom.boom.EI, rel=1e-14)


def test_direct_section(write, nom):
    config = load_config(write('[boom]\nmass_per_length = "0.0167 kg/m"\nbending_stiffness = "5.35 N*m^2"\n'))
    assert isinstance(config.boom.section, Section)
    assert config.boom.mass_per_length == 0.0167 and config.boom.EI == 5.35
    assert config.boom.length == nom.boom.length
    assert changed(config, nom) == {
        "boom.section:type", "boom.section.mass_per_length", "boom.section.EI", "boom.section.diameter",
        "boom.section.thickness", "boom.section.density", "boom.section.modulus",
    }
    assert config.tip == nom.tip and config.vehicle == nom.vehicle


def test_direct_section_in_english_units_matches_the_tube(write, nom):
    # the nominal tube's m and EI in slug/ft and lbf ft^2 (see test_params.py)
    m = units.to_unit(nom.boom.mass_per_length, "slug/ft")
    EI = units.to_unit(nom.boom.EI, "lbf*ft^2")
    config = load_config(write(f'[boom]\nmass_per_length = "{m!r} slug/ft"\nbending_stiffness = "{EI!r} lbf*ft^2"\n'))
    assert config.boom.mass_per_length == pytest.approx(nom.boom.mass_per_length, rel=1e-14)
    assert config.boom.EI == pytest.approx(nom.boom.EI, rel=1e-14)
    assert config.tip_mass_ratio == pytest.approx(nom.tip_mass_ratio, rel=1e-14)


def test_section_base_keeps_section_when_only_length_given(nom):
    base = dataclasses.replace(nom, boom=dataclasses.replace(nom.boom, section=Section(1.0, 2.0)))
    config = config_from_dict({"boom": {"length": 10}}, base=base)
    assert config.boom.section == Section(1.0, 2.0) and config.boom.length == 10.0


def test_tube_keys_on_a_section_base_refused(nom):
    base = dataclasses.replace(nom, boom=dataclasses.replace(nom.boom, section=Section(1.0, 2.0)))
    with pytest.raises(ConfigError, match="no tube to merge"):
        config_from_dict({"boom": {"diameter": "1 in"}}, base=base, source="x.toml")


@pytest.mark.parametrize("table", OTHER_TABLES)
def test_loop_tables_accepted_and_ignored(write, nom, table):
    # [gimbal_loop] and [wheel_loop] are read by the loop layers, not by the physical loader
    assert set(OTHER_TABLES) == {"gimbal_loop", "wheel_loop"}
    text = f'[{table}]\ngain = "anything"\nwhatever = [1, 2, 3]\n[tip]\nmass = "1 slug"\n'
    config = load_config(write(text))
    assert changed(config, nom) == {"tip.mass"}


def test_both_loop_tables_together(write, nom):
    config = load_config(write("[gimbal_loop]\nK_B = 1.0\n[wheel_loop]\nK_W = 2.0\n"))
    assert config == nom


# --- errors ------------------------------------------------------------------------------------
def error_of(write, text, name="bad.toml"):
    path = write(text, name)
    with pytest.raises(ConfigError) as info:
        load_config(path)
    message = str(info.value)
    assert str(path) in message, message  # the FILE
    assert "\n" not in message
    return message


def test_config_error_is_parameter_and_value_error():
    assert issubclass(ConfigError, ParameterError) and issubclass(ConfigError, ValueError)


def test_unknown_table(write):
    message = error_of(write, "[bom]\nlength = 3\n")
    assert "unknown table [bom]" in message
    for table in (*SCHEMA, *OTHER_TABLES):
        assert f"[{table}]" in message  # what is accepted


def test_unknown_key_lists_accepted_keys(write):
    message = error_of(write, '[boom]\nlenght = "150 ft"\n')
    assert "'lenght'" in message and "[boom]" in message
    assert "accepted keys: " + ", ".join(SCHEMA["boom"]) in message


@pytest.mark.parametrize("table", list(SCHEMA))
def test_unknown_key_in_every_table(write, table):
    message = error_of(write, f"[{table}]\nbogus = 1\n")
    assert "'bogus'" in message and all(key in message for key in SCHEMA[table])


def test_top_level_key_is_an_unknown_table(write):
    message = error_of(write, "length = 3\n")
    assert "unknown table [length]" in message


def test_scalar_where_a_table_is_expected(write):
    message = error_of(write, "boom = 3\n")
    assert "[boom]" in message and "3" in message


@pytest.mark.parametrize(
    ("text", "key", "value", "accepted"),
    [
        ('[boom]\nlength = "100 kg"', "length", "'100 kg'", "length (m)"),
        ('[tip]\nmass = "3 ft"', "mass", "'3 ft'", "mass (kg)"),
        ('[vehicle]\npitch_inertia = "1930 slug*ft"', "pitch_inertia", "'1930 slug*ft'", "moment of inertia"),
        ('[boom]\nmodulus = "5 N*m^2"', "modulus", "'5 N*m^2'", "modulus / pressure (Pa)"),
        ('[orbit]\nrate = "1 rev"', "rate", "'1 rev'", "angular rate (rad/s)"),
        ('[vehicle]\ngimbal_offset = ["3 ft", "5 kg"]', "gimbal_offset[1]", "'5 kg'", "length (m)"),
        ('[damping]\nratio = "1 s"', "ratio", "'1 s'", "dimensionless"),
    ],
)
def test_wrong_dimension(write, text, key, value, accepted):
    message = error_of(write, text)
    assert f"{key} = {value}" in message and accepted in message


def test_wrong_dimension_names_the_given_dimension_too(write):
    message = error_of(write, '[boom]\nlength = "100 kg"\n')
    assert "is a mass (kg), expected a length (m)" in message


@pytest.mark.parametrize(
    ("text", "key", "value", "accepted"),
    [
        ("[boom]\nlength = -1", "length", "-1", "must be positive"),
        ('[boom]\nlength = "-1 ft"', "length", "'-1 ft'", "must be positive"),  # the value as written
        ("[boom]\ndiameter = 0", "diameter", "0", "must be positive"),
        ('[boom]\ndensity = "0 kg/m^3"', "density", "'0 kg/m^3'", "must be positive"),
        ('[vehicle]\nmass = "-42.88 slug"', "mass", "'-42.88 slug'", "must be positive"),
        ("[vehicle]\nyaw_inertia = 0", "yaw_inertia", "0", "must be positive"),
        ("[wheel]\ninertia = -0.05", "inertia", "-0.05", "must be positive"),
        ("[tip]\nmass = -1", "mass", "-1", "must be zero or positive"),
        ('[orbit]\nrate = "-1 rev/day"', "rate", "'-1 rev/day'", "must be zero or positive"),
        ("[damping]\nratio = 1", "ratio", "1", "must be below 1"),
        ("[damping]\nratio = -0.1", "ratio", "-0.1", "must be zero or positive"),
        ('[boom]\nmass_per_length = "-1 kg/m"\nbending_stiffness = 1', "mass_per_length", "'-1 kg/m'",
         "must be positive"),
        ('[boom]\nmass_per_length = 1\nbending_stiffness = "0 N*m^2"', "bending_stiffness", "'0 N*m^2'",
         "must be positive"),
    ],
)
def test_out_of_range(write, text, key, value, accepted):
    message = error_of(write, text)
    assert f"{key} = {value}" in message, message
    assert accepted in message


@pytest.mark.parametrize(
    ("text", "key", "value"),
    [
        ("[boom]\nlength = nan", "length", "nan"),
        ("[boom]\nlength = -nan", "length", "nan"),
        ("[tip]\nmass = inf", "mass", "inf"),
        ("[boom]\nmodulus = -inf", "modulus", "-inf"),
        ("[vehicle]\ngimbal_offset = [nan, 1]", "gimbal_offset[0]", "nan"),
        ("[vehicle]\ngimbal_offset = [1, inf]", "gimbal_offset[1]", "inf"),
        ("[orbit]\nrate = +inf", "rate", "inf"),
        ("[damping]\nratio = nan", "ratio", "nan"),
    ],
)
def test_non_finite(write, text, key, value):
    message = error_of(write, text)
    assert f"{key} = {value}" in message and "must be finite" in message


def test_too_large_number_string_is_refused_as_infinite(write):
    message = error_of(write, '[boom]\nlength = "1e400 ft"\n')
    assert "length = '1e400 ft'" in message and "must be finite" in message


def test_thin_wall_rule_through_a_file(write):
    message = error_of(write, '[boom]\nthickness = "0.25 in"\n')
    assert "thickness = '0.25 in'" in message and "less than half the diameter" in message
    # a diameter that makes the nominal wall too thick is refused as well
    message = error_of(write, '[boom]\ndiameter = "0.003 in"\n')
    assert "less than half the diameter" in message


def test_malformed_toml(write):
    message = error_of(write, '[boom\nlength = "150 ft"\n')
    assert "not valid TOML" in message
    message = error_of(write, '[boom]\nlength = 150 ft\n')
    assert "not valid TOML" in message


def test_duplicate_key_is_malformed_toml(write):
    assert "not valid TOML" in error_of(write, "[boom]\nlength = 1\nlength = 2\n")


def test_missing_file(tmp_path):
    path = tmp_path / "absent.toml"
    with pytest.raises(ConfigError) as info:
        load_config(path)
    assert str(path) in str(info.value) and "no such configuration file" in str(info.value)


def test_directory_is_not_readable(tmp_path):
    with pytest.raises(ConfigError, match="cannot read"):
        load_config(tmp_path)


@pytest.mark.parametrize(
    "value", ['["3 ft"]', '"3 ft"', '["1 ft", "2 ft", "3 ft"]', "[]", "3", '{g1 = "3 ft", g2 = "5 ft"}']
)
def test_gimbal_offset_not_a_list_of_two(write, value):
    message = error_of(write, f"[vehicle]\ngimbal_offset = {value}\n")
    assert "gimbal_offset = " in message and "expected a list of two lengths" in message


@pytest.mark.parametrize("tube_key", ["diameter", "thickness", "density", "modulus"])
def test_mixing_tube_and_section_keys(write, tube_key):
    text = f'[boom]\n{tube_key} = 1\nmass_per_length = "0.0167 kg/m"\nbending_stiffness = 5\n'
    message = error_of(write, text)
    assert "both tube keys" in message and tube_key in message and "mass_per_length" in message
    assert "or both mass_per_length and bending_stiffness" in message


@pytest.mark.parametrize("key", ["mass_per_length", "bending_stiffness"])
def test_one_section_key_alone(write, key):
    message = error_of(write, f"[boom]\n{key} = 1\n")
    assert f"gives {key} alone" in message
    assert "both mass_per_length and bending_stiffness" in message


@pytest.mark.parametrize(
    ("text", "key", "value"),
    [
        ("[damping]\nratio = true", "ratio", "True"),
        ("[boom]\nlength = false", "length", "False"),
        ("[vehicle]\ngimbal_offset = [true, 1]", "gimbal_offset[0]", "True"),
    ],
)
def test_boolean_value(write, text, key, value):
    message = error_of(write, text)
    assert f"{key} = {value}" in message and "as a number or a quantity string" in message


@pytest.mark.parametrize("value", ["[1.0]", "{x = 1}", "1979-05-27", "12:00:00"])
def test_other_toml_types(write, value):
    message = error_of(write, f"[tip]\nmass = {value}\n")
    assert "mass = " in message and "expected a mass (kg) as a number or a quantity string" in message


@pytest.mark.parametrize(
    ("value", "why"),
    [('"1 lb"', "ambiguous"), ('"1 stone"', "unknown unit"), ('"one slug"', "cannot read"),
     ('"1 slug/"', "malformed unit")],
)
def test_unreadable_quantity(write, value, why):
    message = error_of(write, f"[tip]\nmass = {value}\n")
    assert f"mass = {value.replace(chr(34), chr(39))}" in message and why in message
    assert "mass (kg)" in message


def test_source_name_in_config_from_dict():
    with pytest.raises(ConfigError, match=r"^my-source: "):
        config_from_dict({"tip": {"mass": -1}}, source="my-source")
    with pytest.raises(ConfigError, match="expected tables"):
        config_from_dict([1, 2])


def test_config_toml_reads_back_exactly(nom):
    """config_toml is the inverse of config_from_dict: every value, SI, to the last bit (tube or direct
    section, yaw inertia given or not)."""
    import tomllib

    direct = dataclasses.replace(nom.boom, section=Section(mass_per_length=0.0167321, EI=5.35123))
    yawed = dataclasses.replace(nom.vehicle, yaw_inertia=3.3e3, gimbal_offset=(0.1, -2.5))
    for config in (nom, dataclasses.replace(nom, boom=direct), dataclasses.replace(nom, vehicle=yawed)):
        assert config_from_dict(tomllib.loads(config_toml(config))) == config


# --- the whole design file: [model], load_design, one reader for every table ------------------------------
def test_copies_kept_for_the_light_layers_agree_with_their_sources():
    """Names the bottom layer and the CLI keep to stay free of python-control agree with the model's."""
    from reactionboom import loops, model
    from reactionboom.cli import _bode, _design
    from reactionboom.config.document import BASIS_NAMES
    from reactionboom.config.loop_tables import MAX_PADE_ORDER

    assert BASIS_NAMES == tuple(model.BASES)
    assert MAX_PADE_ORDER == loops.MAX_PADE_ORDER
    assert (_design.DEFAULT_N_MODES, _design.DEFAULT_BASIS) == (model.DEFAULT_N_MODES, model.DEFAULT_BASIS)
    assert (_bode.INPUTS, _bode.OUTPUTS) == (model.INPUTS, model.OUTPUTS)
    from reactionboom import poles
    from reactionboom.config import spec

    assert (spec.GROUP_NAMES, spec.LABEL_WORDS) == (tuple(poles.GROUPS), tuple(poles.LABEL_KINDS))


def test_loop_table_keys_are_the_declared_law_parameters():
    from reactionboom.config.loop_tables import LOOP_SCHEMA
    from reactionboom.law import law_parameters

    for loop in ("gimbal", "wheel"):
        assert list(LOOP_SCHEMA[f"{loop}_loop"]) == [p.name for p in law_parameters(loop)]


def test_design_toml_reads_back_exactly(nom):
    from reactionboom.config import design_toml, load_design
    from reactionboom.loops import DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP, Notch, RollOff

    gimbal = dataclasses.replace(DEFAULT_GIMBAL_LOOP, K_B=2.1852414786521e-3, delay=0.25,
                                 roll_off=RollOff(lowpass_frequency=0.0123, notches=(Notch(0.0856, 0.01, 0.5),)))
    text = design_toml(nom, gimbal, DEFAULT_WHEEL_LOOP, n_modes=6, basis="pin-free", comment="a\nb")
    assert text.startswith("# a\n# b\n[gimbal_loop]")
    import tomllib

    from reactionboom.config.design import design_from_file
    from reactionboom.config.document import design_file_from_dict

    design = design_from_file(design_file_from_dict(tomllib.loads(text), source="d.toml"))
    assert (design.gimbal, design.wheel, design.config) == (gimbal, DEFAULT_WHEEL_LOOP, nom)
    assert (design.model.n_modes, design.model.basis) == (6, "pin-free")
    assert load_design(None).loops == (DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP)


def test_load_design_reads_the_file_once(write, monkeypatch):
    from reactionboom.config import load_design, reading

    calls = []
    original = reading.Path.read_bytes
    monkeypatch.setattr(reading.Path, "read_bytes", lambda self: calls.append(self) or original(self))
    path = write("[gimbal_loop]\nK_B = 1e-3\n[model]\nn_modes = 3\n[tip]\nmass = 1\n")
    design = load_design(path)
    assert len(calls) == 1 and design.gimbal.K_B == 1e-3 and design.model.n_modes == 3
    assert design.config.tip.mass == 1.0 and design.boom_model().n_modes == 3


@pytest.mark.parametrize("text, message", [
    ("[gimbal_loop]\nK_X = 1\n", "unknown key 'K_X' in [gimbal_loop]"),
    ("[wheel_loop]\nlowpass_order = 3\n", "lowpass_order = 3: roll-off lowpass_order must be 1 or 2"),
    ("[wheel_loop]\nnotch_frequency = '-1 Hz'\n", "notch frequency must be positive"),
    ("[gimbal_loop]\nK_B = inf\n", "K_B = inf: must be finite"),
    ("[model]\nn_modes = true\n", "n_modes = True: expected a positive integer"),
])
def test_the_whole_file_is_validated_without_python_control(write, text, message):
    from reactionboom.config import read_design_file

    with pytest.raises(ConfigError) as info:
        read_design_file(write(text))
    assert message in str(info.value) and "\n" not in str(info.value)


def test_non_utf8_file_is_one_config_error(tmp_path):
    path = tmp_path / "x.toml"
    path.write_bytes(b"[tip]\nmass = 1 # \xff\n")
    with pytest.raises(ConfigError, match=r"not a UTF-8 text file \(byte 17"):
        load_config(path)


def test_one_error_remapper_quotes_the_value_as_written(write):
    message = error_of(write, '[tip]\nmass = "-2 kg"\n')
    assert "[tip] mass = '-2 kg': tip.mass must be zero or positive" in message
    message = error_of(write, '[vehicle]\ngimbal_offset = ["1 ft", "nan ft"]\n')
    assert "gimbal_offset[1] = 'nan ft'" in message
