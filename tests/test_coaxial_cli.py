"""``reactionboom spin`` through ``reactionboom.cli.main(argv)``."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from reactionboom.cli import main
from reactionboom.coaxial import (
    CoaxialCluster,
    SpinningBody,
    graphical_construction,
    linear_response,
)

ARGS = ["spin", "--body", "2,1.5,10", "--body", "1,2,-5", "--torque", "0.5", "--duration", "3"]
KEYS = {"transverse_inertia", "spin_momentum", "nutation_rate_inertial", "nutation_rate_body",
        "equivalent_axial_inertia", "fixed_circle_radius", "rolling_circle_radius",
        "max_deviation_deg"}


def _json(capsys, argv):
    assert main([*argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_json_has_the_documented_keys_and_matches_the_api(capsys):
    data = _json(capsys, ARGS)
    assert KEYS <= set(data)
    cluster = CoaxialCluster([SpinningBody(2.0, 1.5, 10.0), SpinningBody(1.0, 2.0, -5.0)])
    response = linear_response(cluster, 0.5, 3.0)
    g = graphical_construction(response)
    assert data["transverse_inertia"] == pytest.approx(3.5)
    assert data["spin_momentum"] == pytest.approx(15.0)
    assert data["nutation_rate_inertial"] == pytest.approx(15.0 / 3.5)
    assert data["nutation_rate_body"] == pytest.approx(15.0 / 3.5 - 10.0)
    assert data["equivalent_axial_inertia"] == pytest.approx(1.5)
    assert data["fixed_circle_radius"] == pytest.approx(g.fixed_circle_radius, rel=1e-15)
    assert data["fixed_circle_radius"] == pytest.approx(0.5 / (15.0 * 10.0))
    assert data["rolling_circle_radius"] == pytest.approx(g.rolling_circle_radius, rel=1e-15)
    assert data["max_deviation_deg"] == pytest.approx(math.degrees(response.max_deviation))
    assert data["curve"] == "epicycloid"


def test_torqued_option_selects_the_body(capsys):
    data = _json(capsys, [*ARGS, "--torqued", "1"])
    assert data["torqued"] == 1
    assert data["nutation_rate_body"] == pytest.approx(15.0 / 3.5 + 5.0)
    assert data["curve"] == "hypocycloid"  # body 1 spins against H
    assert data["equivalent_axial_inertia"] == pytest.approx(-3.0)


def test_non_spinning_torqued_body_gives_nulls_not_nan(capsys):
    data = _json(capsys, ["spin", "--body", "2,1.5,0", "--body", "1,1,20", "--torque", "1",
                          "--duration", "1"])
    assert data["equivalent_axial_inertia"] is None
    assert data["fixed_circle_radius"] is None and data["rolling_circle_radius"] is None
    assert data["max_deviation_deg"] > 0


def test_text_table(capsys):
    assert main(ARGS) == 0
    out = capsys.readouterr().out
    assert "nutation_rate_inertial" in out and "rad/s" in out and "epicycloid" in out


def test_csv_columns_and_values(tmp_path, capsys):
    path = tmp_path / "spin.csv"
    assert main([*ARGS, "--time", "5", "--points", "501", "--csv", str(path)]) == 0
    with open(path) as fh:
        rows = list(csv.reader(fh))
    assert rows[0][:3] == ["time_s", "dtheta_rad", "dmu_rad"]
    assert "T_xR_Nm" in rows[0]
    data = np.array(rows[1:], dtype=float)
    assert data[0, 0] == 0.0 and data[-1, 0] == pytest.approx(5.0)
    response = linear_response(
        CoaxialCluster([SpinningBody(2.0, 1.5, 10.0), SpinningBody(1.0, 2.0, -5.0)]), 0.5, 3.0)
    dtheta, dmu = response.deviation(data[:, 0])
    assert np.allclose(data[:, 1], dtheta, rtol=1e-10, atol=1e-15)
    assert np.allclose(data[:, 2], dmu, rtol=1e-10, atol=1e-15)


@pytest.mark.parametrize("suffix, magic", [(".png", b"\x89PNG"), (".svg", b"<?xml"),
                                           (".pdf", b"%PDF")])
def test_figure_written_by_suffix(tmp_path, capsys, suffix, magic):
    path = tmp_path / f"spin{suffix}"
    assert main([*ARGS, "-o", str(path)]) == 0
    assert path.read_bytes()[:len(magic)] == magic


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--body", "1,2"], "expected C,A,SPIN"),
        (["--body", "a,b,c"], "expected C,A,SPIN"),
        (["--body=-1,2,3"], "axial_inertia C (kg m^2) must be positive"),
        (["--body", "0,2,3"], "must be positive"),
        (["--body", "4,1,3"], "at least half the axial inertia"),
        (["--body", "1,1,1", "--torqued", "1"], "torqued must be a body index 0..0"),
        (["--body", "1,1,1", "--duration", "0"], "duration dt (s) must be positive"),
        (["--body", "1,1,1", "-o", "x.jpg"], "must end in .png, .svg or .pdf"),
        ([], "--body"),
    ],
)
def test_bad_input_exits_2_with_one_line(capsys, extra, message):
    argv = ["spin", "--torque", "1", "--duration", "1", *extra]
    # the later --duration wins, so the "--duration 0" case overrides the default above
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("reactionboom: error:") and err.count("\n") == 1
    assert message in err


# --- validity warning (issue 13, defect 6) -----------------------------------------------------------------
def test_past_the_linear_validity_warns_on_stderr_and_flags_the_json(capsys):
    argv = ["spin", "--body", "2,1.5,10", "--torque", "1e6", "--duration", "3"]
    assert main([*argv, "--json"]) == 0
    captured = capsys.readouterr()
    data = json.loads(captured.out)  # stdout stays one valid JSON object
    assert data["linear_valid"] is False
    assert data["max_deviation_deg"] > 1e6
    assert captured.err.startswith("reactionboom: warning:") and captured.err.count("\n") == 1
    assert "10 deg" in captured.err and "simulate_nonlinear" in captured.err
    assert main(argv) == 0  # the table too
    captured = capsys.readouterr()
    assert "linear_valid" in captured.out and "simulate_nonlinear" in captured.err


def test_within_the_linear_validity_no_warning_and_no_new_key(capsys):
    assert main([*ARGS, "--json"]) == 0
    captured = capsys.readouterr()
    assert "linear_valid" not in json.loads(captured.out)  # the golden output is unchanged
    assert captured.err == ""
