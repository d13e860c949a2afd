"""``reactionboom modes`` and ``reactionboom poles`` through ``main(argv)``."""

import json
import math

import numpy as np
import pytest

import reactionboom as rb
from reactionboom.cli import main


def run(capsys, *argv):
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def test_modes_json_is_the_models_frequencies(capsys):
    status, out, err = run(capsys, "modes", "--modes", "6", "--basis", "pin-free", "--json")
    assert status == 0 and err == ""
    data = json.loads(out)
    for key in ("basis", "n_modes", "resonances_hz", "antiresonances_hz", "pin_free_hz", "cantilever_hz"):
        assert key in data
    assert data["basis"] == "pin-free" and data["n_modes"] == 6
    model = rb.BoomModel(rb.nominal(), n_modes=6, basis="pin-free")
    np.testing.assert_allclose(data["resonances_hz"], model.resonances().flexible / (2 * math.pi), rtol=1e-12)
    np.testing.assert_allclose(data["antiresonances_hz"], model.antiresonances().flexible / (2 * math.pi), rtol=1e-12)
    classical = model.classical_frequencies()
    np.testing.assert_allclose(data["cantilever_hz"], classical["clamped-free"] / (2 * math.pi), rtol=1e-12)
    for key in ("resonances_hz", "antiresonances_hz", "pin_free_hz", "cantilever_hz"):
        assert len(data[key]) == 6 and np.all(np.diff(data[key]) > 0)


def test_orbit_rate_zero_and_damping_options(capsys, tmp_path):
    _, out, _ = run(capsys, "modes", "--modes", "4", "--orbit-rate", "0", "--json")
    data = json.loads(out)
    assert data["orbit_rate"] == 0.0 and data["librations_free_hz"] == []
    _, out, _ = run(capsys, "modes", "--modes", "4", "--orbit-rate", "1 rev/day", "--json")
    assert json.loads(out)["orbit_rate"] == pytest.approx(2 * math.pi / 86400)
    _, out, _ = run(capsys, "poles", "--modes", "3", "--orbit-rate", "0", "--damping", "0.02", "--json")
    rows = json.loads(out)
    flexible = [r for r in rows if r["label"].startswith("flexible")]
    assert len(flexible) == 6 and all(r["damping_ratio"] == pytest.approx(0.02, rel=1e-10) for r in flexible)
    assert [r["label"] for r in rows].count("rigid") == 4
    assert all(r["damping_ratio"] is None for r in rows if r["label"] in ("rigid", "wheel"))


def test_modes_table_lists_every_mode_with_its_gap(capsys):
    status, out, _ = run(capsys, "modes", "--modes", "3", "--basis", "cantilever-tip", "--orbit-rate", "0")
    assert status == 0
    lines = [line for line in out.splitlines() if line.strip()[:1].isdigit()]
    assert len(lines) == 3
    first = lines[0].split()
    # resonance, pinned-free, gap; antiresonance, clamped-free, gap
    assert float(first[3]) == pytest.approx(float(first[1]) / float(first[2]) - 1, abs=2e-3)
    assert float(first[6]) == pytest.approx(float(first[4]) / float(first[5]) - 1, rel=1e-3)


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["modes", "--modes", "0"], "n_modes must be a positive integer"),
        (["modes", "--modes", "x"], "invalid int value"),
        (["modes", "--basis", "free-free"], "--basis 'free-free': expected one of pin-free, cantilever"),
        (["modes", "--orbit-rate", "3 m"], "expected an angular rate"),
        (["modes", "--orbit-rate", "-1"], "orbit.rate must be zero or positive"),
        (["poles", "--damping", "1.5"], "damping.ratio must be below 1"),
        (["modes", "--config", "missing.toml"], "no such configuration file"),
    ],
)
def test_bad_options_print_one_line_and_exit_2(capsys, argv, needle):
    status, out, err = run(capsys, *argv)
    assert status == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("reactionboom: error:") and needle in err
    assert "Traceback" not in err
