"""``reactionboom modes`` and ``reactionboom poles`` through ``main(argv)``."""

import dataclasses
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
    # resonance, conv., pinned-free, gap; antiresonance, conv., clamped-free, gap
    assert float(first[4]) == pytest.approx(float(first[1]) / float(first[3]) - 1, abs=2e-3)
    assert float(first[8]) == pytest.approx(float(first[5]) / float(first[7]) - 1, rel=1e-3)


# --- the default model's table against the FE referee (issue 12, item 2) ----------------------------
#: Issue 12's bound on every exposed mode: within 1e-4 (relative) of the FE referee.
EXPOSED_BOUND = 1e-4


def check_table_against_referee(data, free, locked, mesh_error=(1e-7, 1e-7)):
    """Every resonance within EXPOSED_BOUND of the referee and not flagged; every antiresonance either
    within EXPOSED_BOUND or flagged not converged -- and a flag is never false: Rayleigh-Ritz converges
    from above, so the change against the larger basis is at most the true error plus the referee's
    mesh error (``mesh_error``, free and locked: below 1e-7 for the first 16 modes at the default
    meshes; see :func:`tilted_mesh_error` beyond)."""
    conv = data["convergence"]
    boom = data["n_modes"] - conv["residual"]  # a residual basis's top resonance is not a boom mode
    for name, ref, mesh in (("resonance", free, mesh_error[0]), ("antiresonance", locked, mesh_error[1])):
        k = boom if name == "resonance" else data["n_modes"]
        error = np.asarray(data[f"{name}s_hz"][:k]) * 2 * math.pi / ref[:k] - 1
        converged = np.asarray(conv[f"{name}_converged"][:k])
        change = np.asarray(conv[f"{name}_change"][:k], dtype=float)
        assert np.all(converged | (np.abs(error) > EXPOSED_BOUND)), name
        assert np.all(np.abs(error[converged]) < EXPOSED_BOUND), name
        assert np.all(change <= np.abs(error) + (mesh[:k] if np.ndim(mesh) else mesh)), name
    assert all(conv["resonance_converged"][:boom])  # the poles are the exposed modes: all of them
    return conv


def tilted_mesh_error(ref, n_modes):
    """A bound on the tilted referee's mesh error per mode (free, locked): its Hermite cubic elements
    converge like ``h^4``, so the error at the default mesh is about ``|f(h) - f(2h)| / 15``; twice that.
    (Modes 13 and 21 locked: 2.3e-6 and 1.7e-5, measured against twice the elements.)"""
    from reactionboom.fem import tilted

    coarse = tilted.tilted_frequencies(rb.nominal(), n_modes=n_modes, n_elements=tilted.DEFAULT_TILTED_ELEMENTS // 2)
    return tuple(2 * np.abs(getattr(coarse, g) / getattr(ref, g) - 1) / 15 for g in ("free", "locked"))


def test_the_default_modes_table_is_within_1e4_of_the_fe_referee(capsys):
    """Issue 12's done-when for item 2.  The default model, 21 pin-free-tip-residual shapes (20
    pinned-free-with-tip modes and the residual flexibility of the rest), orbit off and on: every boom
    resonance within 1e-4 of the referee and none flagged (measured within 6.4e-8 orbit off and 1.6e-5
    orbit on, the tilted referee's mesh error at mode 20); the 21st resonance is the residual shape's
    own, labelled as such in the table and the JSON and not flagged; the antiresonances are within 1e-4
    or flagged (16-21 flagged: 1.8e-4 to 1.2e-2 against 29 shapes)."""
    from reactionboom import fem
    from reactionboom.fem import tilted

    argv = ("modes",)  # the defaults
    _, out, _ = run(capsys, *argv, "--orbit-rate", "0", "--json")
    data = json.loads(out)
    assert (data["basis"], data["n_modes"]) == ("pin-free-tip-residual", 21) == (rb.DEFAULT_BASIS, rb.DEFAULT_N_MODES)
    assert data["convergence"]["residual"] is True and data["convergence"]["resonance_change"][-1] is None
    ref = fem.system_frequencies(dataclasses.replace(rb.nominal(), orbit=rb.params.Orbit(0.0)), n_modes=21)
    check_table_against_referee(data, ref.free, ref.locked)
    # the residual's resonance lies above every boom mode the basis holds, and above the referee's 21st
    assert data["resonances_hz"][-1] * 2 * math.pi > ref.free[20]
    _, out, _ = run(capsys, *argv, "--json")
    ref = tilted.tilted_frequencies(rb.nominal(), n_modes=21)
    check_table_against_referee(json.loads(out), ref.free, ref.locked, tilted_mesh_error(ref, 21))
    status, out, _ = run(capsys, *argv)
    rows = [line.split() for line in out.splitlines() if line.strip()[:1].isdigit()]
    assert status == 0 and rows[-1][2] == "residual" and not any(row[2].endswith("!") for row in rows)
    assert "resonance 21 is the residual shape's" in out
    assert "0.0001: antiresonances " in out  # the flagged modes: antiresonances only, no resonance


def test_pin_free_tip_modes_table_is_within_1e4_of_the_fe_referee(capsys):
    """Orbit off (the free-space referee) and on (the tilted Hill-frame referee: the nominal gimbal offset
    tilts the orbit equilibrium): 16 pin-free-tip modes (the artefact-free model, issue 12) put every
    resonance within 3e-8 and 7e-6 of it (measured); the antiresonances are 2-6 % high and every one is
    flagged."""
    from reactionboom import fem
    from reactionboom.fem import tilted

    _, out, _ = run(capsys, "modes", "--basis", "pin-free-tip", "--modes", "16", "--orbit-rate", "0", "--json")
    data = json.loads(out)
    assert (data["n_modes"], data["basis"]) == (16, "pin-free-tip")
    ref = fem.system_frequencies(dataclasses.replace(rb.nominal(), orbit=rb.params.Orbit(0.0)), n_modes=16)
    conv = check_table_against_referee(data, ref.free, ref.locked)
    assert not any(conv["antiresonance_converged"])
    _, out, _ = run(capsys, "modes", "--basis", "pin-free-tip", "--modes", "16", "--json")
    ref = tilted.tilted_frequencies(rb.nominal(), n_modes=16)
    check_table_against_referee(json.loads(out), ref.free, ref.locked)


def test_modes_flags_the_cantilever_bases_artefact(capsys):
    """16 cantilever-with-tip modes (the default until 2026-12-18): the top resonance (6.0 Hz for 3.45) and
    the ones below it that are off by more than 1e-4 are flagged; the antiresonances (within 1e-7) are not."""
    from reactionboom import fem

    status, out, _ = run(capsys, "modes", "--basis", "cantilever-tip", "--modes", "16", "--orbit-rate", "0")
    assert status == 0
    rows = [line.split() for line in out.splitlines() if line.strip()[:1].isdigit()]
    assert rows[-1][2].endswith("!") and not any(row[6].endswith("!") for row in rows)
    assert "not converged to 0.0001: resonances 9, 10, 11, 12, 13, 14, 15, 16" in out
    _, out, _ = run(capsys, "modes", "--basis", "cantilever-tip", "--modes", "16", "--orbit-rate", "0", "--json")
    ref = fem.system_frequencies(dataclasses.replace(rb.nominal(), orbit=rb.params.Orbit(0.0)), n_modes=16)
    data = json.loads(out)
    conv = data["convergence"]
    error = np.asarray(data["resonances_hz"]) * 2 * math.pi / ref.free - 1
    assert error[-1] > 0.7 and not conv["resonance_converged"][-1]
    assert np.all(np.asarray(conv["resonance_change"]) <= error + 1e-7)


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
