"""``reactionboom params`` through :func:`reactionboom.cli.main` (in process, with capsys).

References
----------
[Paper]  Table 1 (*Analysis of a Wheel-Damped Reaction Boom Control System*): the English values the
         table's "paper units" column must give back.
[cli]    reactionboom.cli docstring: bad input prints one line on stderr and exits with status 2.
"""

from __future__ import annotations

import json
import math

import pytest

import reactionboom
from reactionboom import units
from reactionboom.cli import main

# key -> (SI unit, English value, English unit) for the nominal satellite [Paper]; derived English
# values are the hand computations of test_params.py.
_M_SLUG_FT = 12 * 0.9225e-2 * math.pi * 0.5 * 0.002
PAPER = {
    "boom_length": ("m", 150.0, "ft"),
    "boom_diameter": ("m", 0.5, "in"),
    "boom_thickness": ("m", 0.002, "in"),
    "boom_density": ("kg/m^3", 0.9225e-2, "slug/in^3"),
    "boom_modulus": ("Pa", 1.9e7, "psi"),
    "boom_mass_per_length": ("kg/m", _M_SLUG_FT, "slug/ft"),
    "boom_EI": ("N*m^2", 1.9e7 * math.pi * 0.5**3 * 0.002 / 8 / 144, "lbf*ft^2"),
    "boom_mass": ("kg", 150 * _M_SLUG_FT, "slug"),
    "boom_pivot_inertia": ("kg*m^2", 150 * _M_SLUG_FT * 150**2 / 3, "slug*ft^2"),
    "tip_mass": ("kg", 0.465, "slug"),
    "tip_mass_ratio": ("", 0.465 / (150 * _M_SLUG_FT), ""),
    "vehicle_mass": ("kg", 42.88, "slug"),
    "vehicle_pitch_inertia": ("kg*m^2", 1930.0, "slug*ft^2"),
    "vehicle_roll_inertia": ("kg*m^2", 2820.0, "slug*ft^2"),
    "vehicle_yaw_inertia": ("kg*m^2", 2820.0, "slug*ft^2"),  # defaults to roll (params docstring)
    "gimbal_offset_g1": ("m", 3.0, "ft"),
    "gimbal_offset_g2": ("m", 5.0, "ft"),
    "wheel_inertia": ("kg*m^2", units.to_unit(0.05, "slug*ft^2"), "slug*ft^2"),
    "orbit_rate": ("rad/s", 360 / 86164.0905 * 3600, "deg/h"),  # one turn per sidereal day
    "damping_ratio": ("", 0.005, ""),
    "total_mass": ("kg", 42.88 + 0.465 + 150 * _M_SLUG_FT, "slug"),
}


def si_values(config):
    """Every configuration field and derived quantity, in SI, computed here from the objects."""
    b, s, v = config.boom, config.boom.section, config.vehicle
    out = {"boom_length": b.length}
    if hasattr(s, "diameter"):
        out |= {"boom_diameter": s.diameter, "boom_thickness": s.thickness, "boom_density": s.density,
                "boom_modulus": s.modulus}
    return out | {
        "boom_mass_per_length": b.mass_per_length,
        "boom_EI": b.EI,
        "boom_mass": b.mass,
        "boom_pivot_inertia": b.pivot_inertia,
        "tip_mass": config.tip.mass,
        "tip_mass_ratio": config.tip_mass_ratio,
        "vehicle_mass": v.mass,
        "vehicle_pitch_inertia": v.pitch_inertia,
        "vehicle_roll_inertia": v.roll_inertia,
        "vehicle_yaw_inertia": v.roll_inertia if v.yaw_inertia is None else v.yaw_inertia,
        "gimbal_offset_g1": v.gimbal_offset[0],
        "gimbal_offset_g2": v.gimbal_offset[1],
        "wheel_inertia": config.wheel.inertia,
        "orbit_rate": config.orbit.rate,
        "damping_ratio": config.damping.ratio,
        "total_mass": config.total_mass,
    }


def run(capsys, *argv):
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def table(out):
    """Rows of the human table: key -> (SI value, SI unit, English value, English unit)."""
    lines = out.strip().splitlines()
    header, body = lines[0], lines[1:]
    assert "SI" in header and "paper units" in header
    rows = {}
    for line in body:
        parts = line.split()
        key, si = parts[0], float(parts[1])
        if len(parts) == 5:
            rows[key] = (si, parts[2], float(parts[3]), parts[4])
        else:  # dimensionless: no unit columns
            assert len(parts) == 3, line
            rows[key] = (si, "", float(parts[2]), "")
    return rows


@pytest.fixture
def write(tmp_path):
    def _write(text, name="sat.toml"):
        path = tmp_path / name
        path.write_text(text, encoding="utf-8")
        return str(path)

    return _write


# --- human table -------------------------------------------------------------------------------
def test_human_table_nominal(capsys):
    status, out, err = run(capsys, "params")
    assert status == 0 and err == ""
    rows = table(out)
    assert list(rows) == list(PAPER)
    si = si_values(reactionboom.nominal())
    for key, (si_unit, eng, eng_unit) in PAPER.items():
        got_si, got_unit, got_eng, got_eng_unit = rows[key]
        assert (got_unit, got_eng_unit) == (si_unit, eng_unit), key
        # the table prints 6 significant digits
        assert got_si == pytest.approx(si[key], rel=5e-6), key
        assert got_eng == pytest.approx(eng, rel=5e-6), key


def test_human_table_literal_lines(capsys):
    _, out, _ = run(capsys, "params")
    lines = {line.split()[0]: line.split() for line in out.splitlines()[1:]}
    assert lines["boom_length"] == ["boom_length", "45.72", "m", "150", "ft"]
    assert lines["boom_diameter"] == ["boom_diameter", "0.0127", "m", "0.5", "in"]
    assert lines["boom_modulus"][3:] == ["1.9e+07", "psi"]
    assert lines["gimbal_offset_g1"] == ["gimbal_offset_g1", "0.9144", "m", "3", "ft"]
    assert lines["vehicle_pitch_inertia"][3:] == ["1930", "slug*ft^2"]
    assert lines["tip_mass"][3:] == ["0.465", "slug"]


def test_human_table_with_config(capsys, write):
    path = write('[boom]\nlength = "100 ft"\n[tip]\nmass = "1 slug"\n')
    status, out, _ = run(capsys, "params", "--config", path)
    rows = table(out)
    assert status == 0
    assert rows["boom_length"][0] == pytest.approx(30.48) and rows["boom_length"][2] == 100
    assert rows["tip_mass"][2] == 1
    assert rows["boom_mass"][2] == pytest.approx(100 * _M_SLUG_FT, rel=5e-6)


# --- JSON ----------------------------------------------------------------------------------------
def test_json_is_one_object_with_every_value(capsys):
    status, out, err = run(capsys, "params", "--json")
    assert status == 0 and err == ""
    data = json.loads(out)  # fails on anything after the object
    assert isinstance(data, dict)
    expected = si_values(reactionboom.nominal())
    assert set(data) == set(expected)
    for key, value in expected.items():
        assert isinstance(data[key], float), key
        assert data[key] == pytest.approx(value, rel=1e-15), key
    for key in ("boom_mass_per_length", "boom_EI", "boom_mass", "tip_mass_ratio"):
        assert key in data


def test_json_values_are_si(capsys):
    _, out, _ = run(capsys, "params", "--json")
    data = json.loads(out)
    assert data["boom_length"] == pytest.approx(45.72, rel=1e-15)  # m
    assert data["boom_mass_per_length"] == pytest.approx(0.0166515, rel=1e-5)  # kg/m
    assert data["boom_EI"] == pytest.approx(5.35312, rel=1e-5)  # N m^2
    assert data["boom_mass"] == pytest.approx(0.761308, rel=1e-5)  # kg
    assert data["tip_mass_ratio"] == pytest.approx(PAPER["tip_mass_ratio"][1], rel=1e-12)
    assert units.to_unit(data["boom_mass"], "slug") == pytest.approx(150 * _M_SLUG_FT, rel=1e-12)
    assert units.to_unit(data["vehicle_pitch_inertia"], "slug*ft^2") == pytest.approx(1930, rel=1e-12)


def test_json_with_config(capsys, write):
    path = write('[boom]\nlength = "100 ft"\n[orbit]\nrate = 0\n[vehicle]\nyaw_inertia = 1000\n')
    status, out, _ = run(capsys, "params", "--config", path, "--json")
    data = json.loads(out)
    assert status == 0
    assert data["boom_length"] == pytest.approx(30.48, rel=1e-15)
    assert data["boom_mass"] == pytest.approx(30.48 * data["boom_mass_per_length"], rel=1e-15)
    assert data["orbit_rate"] == 0.0
    assert data["vehicle_yaw_inertia"] == 1000.0
    assert data["total_mass"] == pytest.approx(data["vehicle_mass"] + data["boom_mass"] + data["tip_mass"])


def test_json_with_section_config(capsys, write):
    path = write('[boom]\nmass_per_length = "0.02 kg/m"\nbending_stiffness = "6 N*m^2"\n')
    status, out, _ = run(capsys, "params", "--json", "--config", path)
    data = json.loads(out)
    assert status == 0
    assert "boom_diameter" not in data
    assert data["boom_mass_per_length"] == 0.02 and data["boom_EI"] == 6.0
    assert data["boom_mass"] == pytest.approx(0.02 * 45.72, rel=1e-15)


# --- version and help ---------------------------------------------------------------------------
def test_version(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    assert out.strip() == f"reactionboom {reactionboom.__version__}"


@pytest.mark.parametrize("argv", [["--help"], ["-h"], ["params", "--help"]])
def test_help(capsys, argv):
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code in (0, None)
    out = capsys.readouterr().out
    assert out.startswith("usage: reactionboom")
    assert ("--json" in out and "--config" in out) if "params" in argv else "params" in out


# --- errors ----------------------------------------------------------------------------------------
def assert_one_line_error(status, out, err):
    assert status == 2
    assert out == ""
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("reactionboom: error:")
    assert "Traceback" not in err
    return lines[0]


def test_missing_file(capsys, tmp_path):
    path = str(tmp_path / "absent.toml")
    line = assert_one_line_error(*run(capsys, "params", "--config", path))
    assert path in line and "no such configuration file" in line


@pytest.mark.parametrize(
    ("text", "expect"),
    [
        ('[boom]\nlength = "-1 ft"\n', "length = '-1 ft'"),
        ('[boom]\nlength = "100 kg"\n', "expected a length (m)"),
        ("[boom]\nlength = nan\n", "must be finite"),
        ("[bogus]\n", "unknown table [bogus]"),
        ('[boom\nlength = "150 ft"\n', "not valid TOML"),
        ("[tip]\nmass = true\n", "mass = True"),
    ],
)
def test_bad_value(capsys, write, text, expect):
    path = write(text)
    line = assert_one_line_error(*run(capsys, "params", "--config", path, "--json"))
    assert path in line and expect in line


def test_multi_line_message_still_one_line(capsys, write):
    # a TOML error message could span lines; main() folds it to one
    path = write('[boom]\nlength = """\nx\n"""\n')
    assert_one_line_error(*run(capsys, "params", "--config", path))


@pytest.mark.parametrize(
    ("argv", "expect"),
    [
        (["params", "--bogus"], "unrecognized arguments: --bogus"),
        (["params", "--config"], "expected one argument"),
        (["--bogus"], "unrecognized arguments"),
        (["frobnicate"], "invalid choice: 'frobnicate'"),
        (["params", "extra"], "unrecognized arguments: extra"),
    ],
)
def test_usage_errors(capsys, argv, expect):
    line = assert_one_line_error(*run(capsys, *argv))
    assert expect in line


def test_no_command_prints_help_and_fails(capsys):
    status, out, _ = run(capsys)
    assert status == 2 and "usage: reactionboom" in out
