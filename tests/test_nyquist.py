"""Nyquist analysis (reactionboom.nyquist), its plot and the ``nyquist`` command.

python-control's encirclement count is checked independently against the closed-loop eigenvalues
(``reactionboom.loops.closed_loop``) and the open-loop ones (``loop_transfer``) by the Nyquist criterion
``Z = N + P`` (``N`` clockwise), for the default loops, loops destabilised past the gain margins that
``reactionboom.margins`` reports, reversed-sign gains and the orbit off (poles at the origin).
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
import scipy.linalg

import reactionboom as rb
from reactionboom.cli import main
from reactionboom.errors import ParameterError
from reactionboom.frequency import ORIGIN_RADIUS, freqresp
from reactionboom.locus import STABILITY_TOLERANCE
from reactionboom.loops import DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP, closed_loop, loop_transfer
from reactionboom.margins import margins
from reactionboom.nyquist import NyquistData, nyquist
from reactionboom.params import Orbit

#: The default laws, passed explicitly (a loop not given is open).
NOMINAL = {"gimbal": DEFAULT_GIMBAL_LOOP, "wheel": DEFAULT_WHEEL_LOOP}

G, W = DEFAULT_GIMBAL_LOOP, DEFAULT_WHEEL_LOOP


@pytest.fixture(scope="module")
def model():
    return rb.BoomModel(rb.nominal())  # the default model: 16 cantilever-tip modes, geosynchronous orbit


@pytest.fixture(scope="module")
def model4():
    return rb.BoomModel(rb.nominal(), n_modes=4)


@pytest.fixture(scope="module")
def model_no_orbit():
    return rb.BoomModel(dataclasses.replace(rb.nominal(), orbit=Orbit(0.0)), n_modes=4)


def _right_half_plane(A: np.ndarray) -> int:
    """Eigenvalues of ``A`` with ``Re s > STABILITY_TOLERANCE |s|`` away from the origin (``|s| >
    ORIGIN_RADIUS ||A_bal||_1``, the round-off radius of a rigid-body Jordan block, ``A_bal`` the balanced
    ``A``, as in reactionboom.margins), after checking none is borderline: every eigenvalue away from the
    origin has ``|Re s|`` either below 1e-13 |s| (on the axis) or above 1e-7 |s|, and none lies within a
    factor 2 of the origin radius, so the classification does not hang on either tolerance."""
    lam = np.linalg.eigvals(A)
    balanced, _ = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    radius = ORIGIN_RADIUS * np.linalg.norm(balanced, 1)
    assert not np.any((np.abs(lam) > radius / 2) & (np.abs(lam) < 2 * radius))
    away = lam[np.abs(lam) > radius]
    ratio = np.abs(away.real) / np.abs(away)
    assert not np.any((ratio > 1e-13) & (ratio < 1e-7)), np.sort(ratio)
    return int(np.sum(away.real > STABILITY_TOLERANCE * np.abs(away)))


def _check_criterion(data: NyquistData, mdl, loop, gimbal, wheel):
    P = _right_half_plane(loop_transfer(mdl, loop, gimbal, wheel).A)
    Z = _right_half_plane(closed_loop(mdl, gimbal, wheel).A)
    assert (data.open_loop_unstable, data.closed_loop_unstable) == (P, Z)
    assert data.encirclements == Z - P  # python-control's count (clockwise) against the eigenvalues
    assert data.criterion_holds and data.notes == ()
    return P, Z


def _scaled(loop: str, k: float):
    if loop == "gimbal":
        return dataclasses.replace(G, K_B=k * G.K_B, D_B=k * G.D_B), W
    return G, dataclasses.replace(W, K_W=k * W.K_W)  # L_wheel is linear in K_W (T_W = K_W (...))


# --- the count against the eigenvalues ------------------------------------------------------------------
@pytest.mark.parametrize("loop, expected", [("gimbal", (-2, 2, 0)), ("wheel", (0, 0, 0))])
def test_default_loops(model, loop, expected):
    data = nyquist(model, loop, **NOMINAL)
    _check_criterion(data, model, loop, G, W)
    assert (data.encirclements, data.open_loop_unstable, data.closed_loop_unstable) == expected
    assert data.stable and data.neutral == 0


@pytest.mark.parametrize("loop", ["gimbal", "wheel"])
def test_destabilised_past_the_reported_gain_margin(model4, loop):
    m = margins(model4, loop, **NOMINAL)
    assert m.stable
    # the gimbal loop's nearest margin is upward (a flexible mode), the wheel loop's downward
    k = 1.2 * m.gain_margin if loop == "gimbal" else m.lower_gain_margin / 1.2
    assert math.isfinite(k) and k > 0
    gimbal, wheel = _scaled(loop, k)
    data = nyquist(model4, loop, gimbal=gimbal, wheel=wheel)
    P, Z = _check_criterion(data, model4, loop, gimbal, wheel)
    assert Z == 2 and not data.stable  # one pair crosses at the margin's phase crossing
    # and just inside the margin it is still stable, with the same P
    inside = 0.95 * m.gain_margin if loop == "gimbal" else m.lower_gain_margin / 0.95
    gimbal, wheel = _scaled(loop, inside)
    near = nyquist(model4, loop, gimbal=gimbal, wheel=wheel)
    _check_criterion(near, model4, loop, gimbal, wheel)
    assert near.stable and near.open_loop_unstable == P == m.open_loop_unstable  # margins' count of P too


@pytest.mark.parametrize("loop, gimbal, wheel", [
    ("gimbal", dataclasses.replace(G, K_B=-G.K_B), W),      # a real unstable pole
    ("gimbal", dataclasses.replace(G, D_B=-G.D_B), W),      # an unstable pair
    ("wheel", G, dataclasses.replace(W, K_W=-W.K_W)),
])
def test_reversed_sign_gains(model4, loop, gimbal, wheel):
    data = nyquist(model4, loop, gimbal=gimbal, wheel=wheel)
    _P, Z = _check_criterion(data, model4, loop, gimbal, wheel)
    assert Z >= 1 and not data.stable


@pytest.mark.parametrize("loop", ["gimbal", "wheel"])
def test_orbit_off_poles_at_the_origin(model_no_orbit, loop):
    # rigid modes at the origin (a Jordan block that round-off splits into +-5e-10) and the conserved
    # angular momentum: a closed-loop pole at the origin that no internal torque moves
    data = nyquist(model_no_orbit, loop, **NOMINAL)
    _check_criterion(data, model_no_orbit, loop, G, W)
    assert data.neutral == 1 and data.stable
    assert data.indent_radius < 0.1 * data.omega[0] * 1.0000001


def test_the_indentation_passes_right_of_the_free_wheel_pole(model4):
    data = nyquist(model4, "wheel", **NOMINAL)
    r = data.indent_radius
    near = data.contour[np.abs(data.contour) < 0.999 * r]
    assert len(near) == 0  # nothing inside the indentation
    arc = data.contour[np.abs(data.contour) < 1.001 * r]
    assert len(arc) > 100  # the quarter circle is resolved (INDENT_POINTS across [0, r])
    assert np.allclose(np.abs(arc), r, rtol=1e-3) and np.all(arc.real >= 0)  # right of the origin
    assert arc[0] == pytest.approx(r, rel=1e-12)  # starts on the positive real axis


# --- the distance to -1 ----------------------------------------------------------------------------------
@pytest.mark.parametrize("loop", ["gimbal", "wheel"])
def test_min_distance_is_the_minimum_and_brackets_the_disk_margin(model4, loop):
    data = nyquist(model4, loop, **NOMINAL)
    d = data.min_distance
    L = loop_transfer(model4, loop, G, W)
    # the closest point is L at the reported frequency, and no frequency of a dense grid comes closer
    # (the refinement is a bounded minimisation to 1e-12 in log w: 1e-9 relative covers it)
    assert abs(1.0 + data.closest_point) == pytest.approx(d, rel=1e-12)
    assert data.closest_point == pytest.approx(complex(freqresp(L, [data.min_distance_frequency], input=0,
                                                                output=0)[0]), rel=1e-12)
    dense = np.geomspace(data.omega[0], data.omega[-1], 20001)
    assert np.min(np.abs(1.0 + freqresp(L, dense, input=0, output=0))) >= d * (1 - 1e-9)
    assert data.sensitivity_peak == pytest.approx(1.0 / d, rel=1e-15)
    # S - T = 2 S - 1  =>  2/d - 1 <= ||S - T|| <= 2/d + 1  =>  2d/(2+d) <= alpha <= 2d/(2-d)
    alpha = margins(model4, loop, **NOMINAL).disk.alpha
    assert 2 * d / (2 + d) * (1 - 1e-9) <= alpha <= 2 * d / (2 - d) * (1 + 1e-9)


# --- the data object -------------------------------------------------------------------------------------
def test_repr_report_and_json(model4):
    data = nyquist(model4, "gimbal", **NOMINAL)
    assert len(repr(data)) < 200 and "N=-2" in repr(data)
    text = data.report()
    assert "N = -2" in text and "Z = N + P: 0 = -2 + 2 holds" in text and "min |1 + L|" in text
    out = data.as_dict()
    json.dumps(out, allow_nan=False)
    assert out["encirclements"] == -2 and out["criterion_holds"] is True and "frequency_hz" not in out
    curve = data.as_dict(curve=True)
    assert len(curve["real"]) == len(curve["frequency_hz"]) == int(np.sum(np.isfinite(data.response)))


def test_bad_input_is_refused(model4):
    with pytest.raises(ParameterError, match="loop must be"):
        nyquist(model4, "roll")
    with pytest.raises(ParameterError, match="open"):
        nyquist(model4, "gimbal", gimbal=None)
    with pytest.raises(ParameterError, match="omega"):
        nyquist(model4, "gimbal", omega=[0.0, 1.0], **NOMINAL)


# --- the plot --------------------------------------------------------------------------------------------
def test_plot_draws_the_data_in_the_stated_compression(model4):
    import control
    import matplotlib.pyplot as plt

    from reactionboom.plots.nyquist import DEFAULT_LINEAR_RADIUS as R
    from reactionboom.plots.nyquist import nyquist_plot

    data = nyquist(model4, "wheel", **NOMINAL)
    plot = nyquist_plot(data)
    try:
        assert isinstance(plot, control.ControlPlot) and plot.lines.shape == (1, 1)
        primary, mirror = plot.lines[0, 0]
        z = primary.get_xdata() + 1j * primary.get_ydata()
        assert np.array_equal(mirror.get_xdata(), primary.get_xdata())
        assert np.array_equal(mirror.get_ydata(), -primary.get_ydata())
        L = data.response
        ok = np.isfinite(L)
        assert np.array_equal(np.isfinite(z), ok)
        inside = ok & (np.abs(L) <= R)
        assert np.array_equal(z[inside], L[inside])  # undistorted up to |L| = R
        far = ok & (np.abs(L) > R)
        assert far.any() and inside.any()  # both parts are exercised (the free wheel's pole)
        rho = np.abs(L[far])
        assert np.abs(z[far]) == pytest.approx(R * (2 - R / rho), rel=1e-12)
        assert np.abs(np.angle(z[far] / L[far])) == pytest.approx(0.0, abs=1e-12)
        ax = plot.axes[0, 0]
        assert ax.get_xlabel() == "Re L" and ax.get_ylabel() == "Im L"
        assert "wheel loop" in ax.get_title()
        texts = [t.get_text() for t in plot.legend[0, 0].get_texts()]
        assert any(f"N = {data.encirclements}" in t for t in texts)
        assert any("critical point -1" in t for t in texts) and any("min |1 + L|" in t for t in texts)
    finally:
        plt.close(plot.figure)
    plot = data.plot(linear_radius=None, mirror=False)  # the data object's delegate; no compression
    try:
        (line,) = plot.lines[0, 0]
        assert np.array_equal(line.get_xdata()[ok], L[ok].real)
    finally:
        plt.close(plot.figure)


# --- the command -----------------------------------------------------------------------------------------
def _json(capsys, argv):
    assert main([*argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("loop", ["gimbal", "wheel"])
def test_cli_json_count_equals_the_eigenvalue_count(capsys, model4, loop):
    out = _json(capsys, ["nyquist", "--loop", loop, "--modes", "4"])
    assert {"encirclements", "open_loop_unstable_poles", "closed_loop_unstable_poles", "criterion_holds",
            "min_distance", "min_distance_frequency_hz", "sensitivity_peak", "model"} <= set(out)
    P = _right_half_plane(loop_transfer(model4, loop, G, W).A)
    Z = _right_half_plane(closed_loop(model4, G, W).A)
    assert out["encirclements"] == Z - P and out["criterion_holds"] is True


def test_cli_gains_and_report(capsys, model4):
    out = _json(capsys, ["nyquist", "--modes", "4", "--gains", f"K_B={-G.K_B!r}"])
    gimbal = dataclasses.replace(G, K_B=-G.K_B)
    Z = _right_half_plane(closed_loop(model4, gimbal, W).A)
    assert out["closed_loop_unstable_poles"] == Z == 1 and out["stable"] is False
    assert main(["nyquist", "--modes", "4"]) == 0
    assert "Nyquist criterion Z = N + P" in capsys.readouterr().out


def _refuses_before_computing(monkeypatch):
    import reactionboom.nyquist as module

    def boom(*args, **kwargs):
        raise AssertionError("computed before checking the output")

    monkeypatch.setattr(module, "nyquist", boom)


@pytest.mark.parametrize("extra, message", [
    (["--loop", "roll"], "invalid choice"),
    (["-o", "/nonexistent/dir/n.png"], "no such directory"),
    (["-o", "n.jpg"], "must end in .png, .svg or .pdf"),
    (["--gains", "K_X=1"], "unknown gain"),
])
def test_cli_bad_input_is_one_line_exit_2(capsys, monkeypatch, extra, message):
    _refuses_before_computing(monkeypatch)
    assert main(["nyquist", "--modes", "4", *extra]) == 2
    err = capsys.readouterr().err
    assert err.startswith("reactionboom: error:") and err.count("\n") == 1 and message in err


def test_cli_output_is_a_directory(capsys, monkeypatch, tmp_path):
    _refuses_before_computing(monkeypatch)
    (tmp_path / "fig.png").mkdir()
    assert main(["nyquist", "-o", str(tmp_path / "fig.png")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "is a directory" in err


def test_cli_figure_atomic_and_never_over_a_different_file(capsys, tmp_path):
    path = tmp_path / "n.png"
    assert main(["nyquist", "--modes", "4", "-o", str(path)]) == 0
    assert f"wrote {path}" in capsys.readouterr().out
    first = path.read_bytes()
    assert first.startswith(b"\x89PNG")
    assert main(["nyquist", "--modes", "4", "-o", str(path)]) == 0  # the same figure: fine
    capsys.readouterr()
    assert main(["nyquist", "--modes", "4", "--loop", "wheel", "-o", str(path)]) == 2  # differs
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--force" in err
    assert path.read_bytes() == first
    assert main(["nyquist", "--modes", "4", "--loop", "wheel", "-o", str(path), "--force", "--json"]) == 0
    captured = capsys.readouterr()
    json.loads(captured.out)  # stdout stays JSON; the 'wrote' line goes to stderr
    assert f"wrote {path}" in captured.err
    assert path.read_bytes() != first
    assert sorted(p.name for p in tmp_path.iterdir()) == ["n.png"]  # no temporary file left
