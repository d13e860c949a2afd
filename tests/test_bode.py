"""The Bode plot of the paper's Fig. 3: data, plot and the ``bode`` command."""

import csv
import dataclasses
import math

import numpy as np
import pytest

import reactionboom as rb
from reactionboom.cli import main
from reactionboom.frequency import bode_data, frequency_grid
from reactionboom.params import Orbit
from reactionboom.plots.bode import bode_plot

PAPER = rb.BoomModel(rb.nominal(), n_modes=4, basis="pin-free")


@pytest.fixture(scope="module")
def fig3():
    sys = PAPER.linearize()
    w = frequency_grid(sys, wmin=2 * math.pi * 1e-4, wmax=2 * math.pi * 1.0)
    return bode_data(sys, w)


def test_paper_model_has_four_resonances_and_four_antiresonances_alternating(fig3):
    # Fig. 3 of the paper: "four resonances and four antiresonances. Thus, the effective phase shift
    # is not accumulative" -- and in state space they sit at the model's modal frequencies.
    assert len(fig3.resonance_hz) == 4 and len(fig3.antiresonance_hz) == 4
    merged = np.ravel(np.column_stack([fig3.antiresonance_hz, fig3.resonance_hz]))
    assert np.all(np.diff(merged) > 0)  # z1 < p1 < z2 < p2 < ...
    hz = 1 / (2 * math.pi)
    # the located peaks sit at the damped peaks: within a few zeta^2 of the undamped frequencies
    np.testing.assert_allclose(fig3.resonance_hz, PAPER.resonances().flexible * hz, rtol=1e-4)
    np.testing.assert_allclose(fig3.antiresonance_hz, PAPER.antiresonances().flexible * hz, rtol=1e-4)
    # collocated rate: the phase never accumulates beyond +-90 deg
    phase = fig3.phase_deg[np.isfinite(fig3.phase_deg)]
    assert phase.min() > -90.5 and phase.max() < 90.5


def test_plot_draws_the_data_with_markers_and_classical_lines(fig3):
    classical = {k: v / (2 * math.pi) for k, v in PAPER.classical_frequencies().items()}
    fig = bode_plot(fig3, classical=classical).figure
    ax_m, ax_p = fig.axes
    curve = ax_m.lines[0]
    np.testing.assert_array_equal(curve.get_xdata(), fig3.frequency_hz)
    np.testing.assert_allclose(ax_p.lines[0].get_ydata(), fig3.phase_deg)
    markers = {line.get_label(): len(line.get_xdata()) for line in ax_m.lines if line.get_label() in
               ("resonances", "antiresonances")}
    assert markers == {"resonances": 4, "antiresonances": 4}
    vertical = [ln for ln in ax_m.lines if len(ln.get_xdata()) == 2 and ln.get_xdata()[0] == ln.get_xdata()[1]]
    in_range = sum(np.sum((v >= 1e-4) & (v <= 1.0)) for v in classical.values())
    assert len(vertical) == in_range
    assert "Hz" in ax_p.get_xlabel() and "dB" in ax_m.get_ylabel() and "deg" in ax_p.get_ylabel()


def test_bode_command_writes_figure_and_csv(tmp_path, capsys):
    png, table = tmp_path / "bode.png", tmp_path / "bode.csv"
    status = main(["bode", "--modes", "4", "--basis", "pin-free", "--classical", "-o", str(png), "--csv", str(table),
                   "--fmin", "1e-4", "--fmax", "0.5", "--points", "200"])
    out = capsys.readouterr().out
    assert status == 0 and png.stat().st_size > 10_000 and png.read_bytes()[:4] == b"\x89PNG"
    with table.open() as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["frequency_hz", "magnitude_db", "phase_deg"]
    values = np.array(rows[1:], dtype=float)
    assert values[0, 0] == pytest.approx(1e-4) and values[-1, 0] == pytest.approx(0.5)
    assert np.all(np.diff(values[:, 0]) > 0) and len(values) >= 200
    sys = PAPER.linearize()
    ref = bode_data(sys, 2 * math.pi * values[:, 0])
    np.testing.assert_allclose(values[:, 1], ref.magnitude_db, rtol=1e-9, atol=1e-9)
    assert "resonances (Hz)" in out and "wrote plot" in out


@pytest.mark.parametrize("suffix", [".svg", ".pdf"])
def test_bode_command_writes_svg_and_pdf(tmp_path, capsys, suffix):
    path = tmp_path / f"bode{suffix}"
    assert main(["bode", "--modes", "2", "--basis", "pin-free", "--points", "50", "-o", str(path)]) == 0
    head = path.read_bytes()[:5]
    assert head.startswith(b"%PDF") if suffix == ".pdf" else b"<?xml" in path.read_bytes()[:100]
    capsys.readouterr()


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["bode", "--signal", "gimbal_rate"], "valid outputs: theta, beta, eps, eps_dot, delta, omega_w"),
        (["bode", "--input", "T_X"], "valid inputs: T_B, T_W, F_J, T_D"),
        (["bode", "--fmin", "1", "--fmax", "0.1"], "--fmin must be below --fmax"),
        (["bode", "--fmin", "-1"], "--fmin must be a positive frequency"),
        (["bode", "-o", "bode.jpg"], "must end in .png, .svg or .pdf"),
        (["bode", "--points", "1"], "points must be an integer of at least 2"),
    ],
)
def test_bode_command_bad_input(capsys, argv, needle):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err


def test_orbit_off_low_frequency_is_the_rigid_body(capsys):
    # -20 dB/decade and -90 deg below the first antiresonance (the paper: "6 db" per octave)
    config = dataclasses.replace(rb.nominal(), orbit=Orbit(0.0))
    sys = rb.BoomModel(config, n_modes=4, basis="pin-free").linearize()
    data = bode_data(sys, 2 * math.pi * np.geomspace(1e-6, 1e-4, 50))
    slope = np.polyfit(np.log10(data.frequency_hz), data.magnitude_db, 1)[0]
    assert slope == pytest.approx(-20.0, abs=0.01)
    np.testing.assert_allclose(data.phase_deg, -90.0, atol=0.05)
