"""The [actuators], [sensors] and [noise] tables, step --nonlinear with limits and the pointing command: values
with units, one-line errors (exit 2), options over the file."""

from __future__ import annotations

import json

import pytest

from reactionboom.cli import main
from reactionboom.config.document import read_design_file
from reactionboom.errors import ConfigError

TABLES = """
[actuators]
gimbal_torque_limit = "0.001 N*m"
wheel_speed_limit = "0.1 rad/s"
[sensors]
attitude_quantum = "0.005 deg"
[noise]
attitude_rms = "0.01 deg"
attitude_bandwidth = "1 Hz"
torque_psd = "1e-12 N^2*m^2/Hz"
solar_torque = "-1e-5 N*m"
"""


def write(tmp_path, text, name="d.toml"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def test_tables_read_with_units(tmp_path):
    flight = read_design_file(write(tmp_path, TABLES)).flight
    assert flight["actuators"] == {"gimbal_torque_limit": 1e-3, "wheel_speed_limit": 0.1}
    assert flight["sensors"]["attitude_quantum"] == pytest.approx(0.005 * 3.141592653589793 / 180)
    # densities per rad/s (Hz = 2 pi rad/s), as every quantity string
    assert flight["noise"]["torque_psd"] == pytest.approx(1e-12 / (2 * 3.141592653589793))
    assert flight["noise"]["solar_torque"] == -1e-5


@pytest.mark.parametrize("text, message", [
    ('[actuators]\ngimbal_torque_limit = "0 N*m"\n', "must be positive"),
    ('[actuators]\nwheel_speed_limit = "-3 rad/s"\n', "must be positive"),
    ('[actuators]\ngimbal_torque = "1 N*m"\n', "unknown key 'gimbal_torque' in [actuators]"),
    ('[sensors]\nrate_quantum = "1 N*m"\n', "expected an angular rate"),
    ('[noise]\nattitude_rms = "1 deg"\n', "attitude_rms with attitude_bandwidth"),
    ('[noise]\nattitude_psd = "1e-8 rad^2/Hz"\nattitude_rms = "1 deg"\nattitude_bandwidth = "1 Hz"\n',
     "give attitude_psd, or"),
])
def test_bad_tables_one_line(tmp_path, text, message):
    with pytest.raises(ConfigError) as info:
        read_design_file(write(tmp_path, text))
    assert message in str(info.value) and "\n" not in str(info.value)


def run(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("argv, message", [
    (["step", "--modes", "1", "--gimbal-torque-limit", "1e-3"], "needs --nonlinear"),
    (["step", "--nonlinear", "--modes", "1", "--wheel-speed-limit", "0"], "--wheel-speed-limit must be positive"),
    (["step", "--nonlinear", "--modes", "1", "--gimbal-torque-limit", "1 m"], "--gimbal-torque-limit"),
    (["pointing", "--modes", "1"], "no noise or disturbance given"),
    (["pointing", "--modes", "1", "--noise", "attitude_psd"], "expected KEY=VALUE"),
    (["pointing", "--modes", "1", "--noise", "attitude_psd=-1"], "must be positive"),
    (["pointing", "--modes", "1", "--noise", "wheel=1"], "unknown key 'wheel'"),
])
def test_bad_input_is_one_line_exit_2(capsys, argv, message):
    code, _, err = run(argv, capsys)
    assert code == 2 and message in err and err.count("\n") == 1, err


def test_step_nonlinear_takes_the_limits_from_the_file(tmp_path, capsys):
    path = write(tmp_path, TABLES)
    argv = ["step", "--nonlinear", "--config", path, "--modes", "1", "--basis", "pin-free-tip", "--amplitude",
            "30 deg", "--duration", "200", "--points", "21"]
    code, out, _ = run([*argv, "--json"], capsys)
    assert code == 0
    limits = json.loads(out)["limits"]
    assert limits["limits"]["gimbal_torque"] == 1e-3 and limits["hits"]["gimbal_torque"]["hit"]
    # an option wins over the file
    code, out, _ = run([*argv, "--gimbal-torque-limit", "1 N*m"], capsys)
    assert code == 0 and "gimbal torque limit 1 N*m" in out and "not reached" in out


def test_pointing_from_the_file_and_options(tmp_path, capsys):
    path = write(tmp_path, TABLES)
    code, out, _ = run(["pointing", "--config", path, "--modes", "2", "--json"], capsys)
    assert code == 0
    data = json.loads(out)
    assert data["noise"]["constant"] == -1e-5 and data["capacity"] == pytest.approx(0.05 * 0.1)
    theta = data["outputs"]["theta"]
    assert theta["total"] ** 2 == pytest.approx(sum(theta["contributions"].values()), rel=1e-9)
    code, out2, _ = run(["pointing", "--config", path, "--modes", "2", "--noise", "solar_torque=0", "--json"], capsys)
    assert json.loads(out2)["outputs"]["theta"]["mean"] == 0.0
    code, text, _ = run(["pointing", "--config", path, "--modes", "2"], capsys)
    assert code == 0 and "largest contributors" in text and "theta" in text
