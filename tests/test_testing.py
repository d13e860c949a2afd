"""reactionboom.testing: the CI assertions, their messages, the spec file and ``poles --check``."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import reactionboom as rb
from reactionboom.cli import main
from reactionboom.errors import ConfigError, ParameterError
from reactionboom.locus import closed_loop_poles
from reactionboom.loops import DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP, closed_loop
from reactionboom.statespace import Pole
from reactionboom.testing import (
    PoleCheckError,
    assert_poles_near,
    assert_poles_within,
    check_spec,
    labelled_poles,
    spec_from_dict,
)
from reactionboom.tuning import pole_groups

HZ = 2 * math.pi


@pytest.fixture(scope="module")
def model4():
    return rb.BoomModel(rb.nominal(), n_modes=4)


@pytest.fixture(scope="module")
def default_poles(model4):
    return closed_loop_poles(model4, DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP)


# --- assert_poles_within --------------------------------------------------------------------------------
def test_within_passes_and_fails_with_a_readable_message(default_poles):
    assert_poles_within(default_poles, min_damping=0.003, only="flexible")
    with pytest.raises(PoleCheckError) as info:
        assert_poles_within(default_poles, min_damping=0.004, only="flexible")
    text = str(info.value)
    assert text.startswith("2 of 8 poles break their bounds:")
    line = text.splitlines()[1]
    # label, value (real, imaginary), natural frequency in Hz, damping, the bound broken
    assert line.strip().startswith("flexible 1:")
    # the numbers are the pole's own (the message formats them; it must not recompute them differently)
    s = next(p.value for p in default_poles if p.label == "flexible 1")
    zeta = -s.real / abs(s)
    assert f"{s.real:.6g}" in line and f"{abs(s.imag):.6g}j 1/s" in line
    assert f"f_n {abs(s) / (2 * np.pi):.6g} Hz" in line and f"zeta {zeta:.4g}" in line and "< min_damping 0.004" in line


def test_within_bounds_on_real_part_and_frequency(default_poles):
    assert_poles_within(default_poles, max_real_part=-1e-5)
    with pytest.raises(PoleCheckError, match=r"natural frequency .* > max_frequency 10 rad/s"):
        assert_poles_within(default_poles, max_frequency=10.0)
    assert_poles_within(default_poles, max_frequency=10.0, ignore="delay")
    with pytest.raises(ParameterError, match="at least one bound"):
        assert_poles_within(default_poles)


def test_a_pole_at_the_origin_has_no_damping_and_can_be_ignored(model4):
    """The open-loop model: the free wheel sits at the origin (damping 0 by convention)."""
    with pytest.raises(PoleCheckError, match="wheel: 0 \\+0j 1/s"):
        assert_poles_within(model4, min_damping=1e-6)
    assert_poles_within(model4, max_real_part=1e-12, ignore=("wheel",))


def test_selections_by_word_label_group_and_slow(model4, default_poles):
    groups = pole_groups(model4, DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP)
    assert_poles_within(groups, min_damping=0.45, only="wheel-loop")
    with pytest.raises(PoleCheckError, match=r"\[attitude\]"):
        assert_poles_within(groups, min_damping=0.7, only="attitude")
    assert_poles_within(default_poles, min_damping=0.6, only="slow", ignore=("libration 2",))
    assert_poles_within(default_poles, min_damping=0.004, only="flexible 2")
    with pytest.raises(PoleCheckError, match="no pole is selected"):
        assert_poles_within(default_poles, min_damping=0.1, only="rigid")


def test_state_space_poles_by_frequency_or_by_the_open_loop_modes(model4):
    sys = closed_loop(model4, DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP)
    plain = labelled_poles(sys)
    assert len(plain) == sys.nstates and plain[0].label == "pole 1"
    pairs = [[p for p in plain if p.label == label] for label in sorted({p.label for p in plain})]
    pairs = [pair for pair in pairs if len(pair) == 2]
    assert len(pairs) >= 4 and all(a.value == pytest.approx(b.value.conjugate()) for a, b in pairs)
    matched = labelled_poles(sys, model=model4)
    flex = sorted((p for p in matched if p.label.startswith("flexible")), key=lambda p: abs(p.value))
    reference = sorted((p for p in closed_loop_poles(model4, DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP)
                        if p.label.startswith("flexible")), key=lambda p: abs(p.value))
    assert [p.label for p in flex] == [p.label for p in reference]
    assert_poles_within(sys, model=model4, min_damping=0.003, only="flexible")


def test_refuses_what_it_cannot_read():
    with pytest.raises(ParameterError, match="cannot read poles"):
        assert_poles_within("poles", min_damping=0.1)


# --- assert_poles_near ---------------------------------------------------------------------------------
def test_near_matches_each_expected_pole_once(default_poles):
    expected = [p for p in default_poles if p.label.startswith("flexible")]
    assert_poles_near(default_poles, expected, rtol=1e-12)
    assert_poles_near(default_poles, [complex(p.value) * (1 + 1e-7) for p in expected], rtol=1e-6)
    shifted = [Pole(p.value * (1.001 if p.label == "flexible 2" else 1.0), p.label) for p in expected]
    with pytest.raises(PoleCheckError) as info:
        assert_poles_near(default_poles, shifted, rtol=1e-5)
    text = str(info.value)
    assert text.startswith("2 of 8 expected poles not found:")
    assert "expected flexible 2:" in text and "nearest flexible 2" in text and "relative > rtol 1e-05" in text


def test_near_checks_its_arguments(default_poles):
    with pytest.raises(ParameterError, match="expected is empty"):
        assert_poles_near(default_poles, [], rtol=1e-3)
    with pytest.raises(PoleCheckError, match="poles expected"):
        assert_poles_near([Pole(-1 + 0j, "a")], [-1, -2], rtol=1e-3)
    with pytest.raises(ParameterError, match="complex numbers"):
        assert_poles_near(default_poles, ["x"], rtol=1e-3)


# --- spec files ---------------------------------------------------------------------------------------
SPEC = """
[flexible]
min_damping = 0.003
["flexible 1"]
max_frequency = "0.02 Hz"
[wheel-loop]
min_damping = 0.45
[all]
max_real_part = "-1e-7 rad/s"
ignore = ["delay"]
"""


def test_spec_parses_units_and_selections():
    import tomllib

    spec = spec_from_dict(tomllib.loads(SPEC), source="spec.toml")
    got = {(b.selection, b.bound): b.limit for b in spec.bounds}
    assert got[("flexible 1", "max_frequency")] == pytest.approx(HZ * 0.02)
    assert got[("all", "max_real_part")] == -1e-7
    assert spec.bounds[-1].ignore == ("delay",)


@pytest.mark.parametrize("data, message", [
    ({"flexibel": {"min_damping": 0.1}}, "unknown table [flexibel]; accepted tables: a selection (all, slow"),
    ({"flexible": {"min_damp": 0.1}}, "unknown key 'min_damp' in [flexible]; accepted keys: min_damping"),
    ({"flexible": {"max_real_part": "1 m"}}, "[flexible] max_real_part = '1 m'"),
    ({"flexible": {"min_damping": 2.0}}, "between -1 and 1"),
    ({"flexible": {"min_damping": True}}, "expected a number or a quantity string"),
    ({"flexible": {}}, "gives no bound"),
    ({"flexible": {"min_damping": 0.1, "ignore": ["nonsense"]}}, "unknown selection 'nonsense'"),
    ({}, "gives no bound"),
])
def test_bad_specs_name_the_file_key_and_value(data, message):
    with pytest.raises(ConfigError) as info:
        spec_from_dict(data, source="spec.toml")
    assert str(info.value).startswith("spec.toml: ") and message in str(info.value)


def test_check_spec_report_lines(model4, default_poles):
    import tomllib

    spec = spec_from_dict(tomllib.loads(SPEC), source="spec.toml")
    report = check_spec(spec, pole_groups(model4, DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP))
    assert report.ok, report.text()
    assert [line.text.split()[0] for line in report.lines] == ["OK"] * 4
    flexible = [p.value for p in default_poles if p.label.startswith("flexible")]
    least = min(-v.real / abs(v) for v in flexible)
    assert f"least damping {least:.6g}" in report.lines[0].text
    spec = spec_from_dict({"rigid": {"min_damping": 0.5}}, source="s.toml")
    report = check_spec(spec, default_poles)
    assert not report.ok and "no pole matches [rigid]" in report.text()


# --- reactionboom poles --check --------------------------------------------------------------------------
@pytest.fixture()
def spec_file(tmp_path):
    path = tmp_path / "spec.toml"
    path.write_text("[flexible]\nmin_damping = 0.003\n[wheel-loop]\nmin_damping = 0.45\n[all]\nmax_real_part = 0\n")
    return path


def test_cli_check_exit_0_when_every_bound_holds(spec_file, capsys):
    assert main(["poles", "--closed-loop", "--modes", "4", "--check", str(spec_file)]) == 0
    out = capsys.readouterr().out
    assert out.count("OK  ") == 3 and "all 3 bounds hold" in out


def test_cli_check_exit_1_on_a_design_that_breaks_a_bound(spec_file, tmp_path, capsys):
    """A rate loop without its roll-off and with a large delay: the first flexible modes go unstable."""
    bad = tmp_path / "bad.toml"
    bad.write_text('[gimbal_loop]\nK_B = 4e-3\nD_B = 3.7\ndelay = "1 s"\nlowpass_frequency = "1 Hz"\n')
    status = main(["poles", "--closed-loop", "--modes", "4", "--config", str(bad), "--check", str(spec_file)])
    out = capsys.readouterr().out
    assert status == 1
    assert "FAIL  [flexible] min_damping 0.003" in out and "FAIL  [all] max_real_part 0" in out
    assert "  flexible " in out and "2 of 3 bounds broken" in out


def test_cli_check_json_and_spec_loop_tables(tmp_path, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text('[flexible]\nmin_damping = 0.003\n[gimbal_loop]\nD_B = 100.0\n')
    assert main(["poles", "--closed-loop", "--modes", "4", "--check", str(spec), "--json"]) == 1
    data = json.loads(capsys.readouterr().out)
    assert data["ok"] is False and "D_B 100" in data["design"]


@pytest.mark.parametrize("content, message", [
    ("[flexible]\nmin_damping = 'low'\n", "min_damping = 'low'"),
    ("[flexible\n", "not valid TOML"),
    ("[gimbal_loop]\nK_X = 1\n[all]\nmax_real_part = 0\n", "unknown key 'K_X' in [gimbal_loop]"),
])
def test_cli_check_bad_spec_is_status_2(tmp_path, capsys, content, message):
    spec = tmp_path / "spec.toml"
    spec.write_text(content)
    assert main(["poles", "--closed-loop", "--modes", "4", "--check", str(spec)]) == 2
    assert message in capsys.readouterr().err


def test_cli_check_missing_file_is_status_2(capsys):
    assert main(["poles", "--check", "nowhere.toml"]) == 2
    assert "no such configuration file" in capsys.readouterr().err


def test_tuned_design_passes_its_own_spec(tmp_path, capsys):
    """tune --write-config, then poles --check on it with the tuner's requirements as the spec."""
    cfg = tmp_path / "design.toml"
    assert main(["tune", "--modes", "4", "--write-config", str(cfg)]) == 0
    capsys.readouterr()
    spec = tmp_path / "spec.toml"
    spec.write_text("[attitude]\nmin_damping = 0.7\n[wheel-loop]\nmin_damping = 0.5\n"
                    "[flexible]\nmin_damping = 0.0025\n[all]\nmax_real_part = 0\n")
    assert main(["poles", "--closed-loop", "--modes", "4", "--config", str(cfg), "--check", str(spec)]) == 0
    assert "all 4 bounds hold" in capsys.readouterr().out


def test_numpy_complex_lists_are_read():
    assert_poles_within(np.array([-1 + 1j, -1 - 1j]), min_damping=0.7)
