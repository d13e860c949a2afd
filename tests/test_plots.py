"""The plot contract (python-control's): every plot function takes the data and ``ax=``, returns a
``control.ControlPlot`` whose ``lines`` draw the data object's own arrays; data objects draw themselves
with ``.plot()``; ``save_figure`` takes a Figure or a ControlPlot."""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")

import control
import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.axes import Axes
from matplotlib.figure import Figure

import reactionboom as rb
from reactionboom import coaxial as cx
from reactionboom import plots
from reactionboom.errors import ParameterError

HZ = 1 / (2 * math.pi)


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def model4():
    return rb.BoomModel(rb.nominal(), n_modes=4)


@pytest.fixture(scope="module")
def bode(model4):
    sys = model4.linearize()
    return rb.bode_data(sys, rb.frequency_grid(sys, wmin=2 * math.pi * 1e-4, wmax=2 * math.pi, points=200))


@pytest.fixture(scope="module")
def margins_result(model4):
    return rb.margins(model4, "gimbal", gimbal=rb.DEFAULT_GIMBAL_LOOP, wheel=rb.DEFAULT_WHEEL_LOOP, points=300)


@pytest.fixture(scope="module")
def locus(model4):
    return rb.root_locus(model4, "K_W", gimbal=rb.DEFAULT_GIMBAL_LOOP, wheel=rb.DEFAULT_WHEEL_LOOP, points=11)


@pytest.fixture(scope="module")
def responses(model4):
    g, w = rb.DEFAULT_GIMBAL_LOOP, rb.DEFAULT_WHEEL_LOOP
    return (rb.linear_response(model4, g, w, duration=2000, points=101),
            rb.nonlinear_response(model4, g, w, duration=2000, points=101))


@pytest.fixture(scope="module")
def table():
    return rb.convergence_table(rb.nominal(), mode_counts=(1, 2, 4), bases=("pin-free", "cantilever-tip"))


@pytest.fixture(scope="module")
def sweep():
    return rb.inertia_sweep(rb.nominal(), [1.0, 10.0, 100.0], n_modes=4, basis="cantilever-tip")


@pytest.fixture(scope="module")
def spin():
    response = cx.linear_response(cx.example_clusters()["counter-rotating rotor"], 0.2, 2.0)
    return response, cx.spin_axis_path(response)


def check_contract(cplt, shape):
    """The ControlPlot's shape: ``axes`` a 2-D array of Axes on ``figure``, ``lines`` lists of Line2D drawn
    on the Axes at the same index."""
    assert isinstance(cplt, control.ControlPlot)
    assert isinstance(cplt.figure, Figure)
    assert cplt.axes.shape == shape and cplt.lines.shape == shape
    for index in np.ndindex(shape):
        ax = cplt.axes[index]
        assert isinstance(ax, Axes) and ax.figure is cplt.figure
        assert cplt.lines[index], f"no data lines listed on axes {index}"
        assert all(line.axes is ax for line in cplt.lines[index])
    return cplt


# --- one test per plot: contract, data drawn, labels with units, ax= ------------------------------------
def test_bode_plot(bode):
    cplt = check_contract(rb.bode_plot(bode), (2, 1))
    mag, phase = cplt.lines[0, 0][0], cplt.lines[1, 0][0]
    np.testing.assert_array_equal(mag.get_xdata(), bode.frequency_hz)
    np.testing.assert_array_equal(mag.get_ydata(), bode.magnitude_db)  # finite on this grid
    np.testing.assert_array_equal(phase.get_ydata(), bode.phase_deg)
    ax_m, ax_p = cplt.axes[:, 0]
    assert "dB" in ax_m.get_ylabel() and "rad/s" in ax_m.get_ylabel() and "N m" in ax_m.get_ylabel()
    assert ax_p.get_ylabel() == "phase (deg)" and ax_p.get_xlabel() == "frequency (Hz)"
    assert ax_m.get_title() == "eps_dot / T_B"
    markers = {ln.get_label(): ln for ln in cplt.lines[0, 0][1:]}
    np.testing.assert_allclose(markers["resonances"].get_xdata(), bode.resonance_hz)
    np.testing.assert_allclose(markers["resonances"].get_ydata(), 20 * np.log10(bode.resonance_magnitude))


def test_margins_plot(margins_result):
    r = margins_result
    cplt = check_contract(rb.margins_plot(r, fmin=1e-6, fmax=1.0), (2, 1))
    f = r.bode.frequency_hz
    window = (f >= 1e-6) & (f <= 1.0)
    np.testing.assert_array_equal(cplt.lines[0, 0][0].get_xdata(), f[window])
    np.testing.assert_array_equal(cplt.lines[0, 0][0].get_ydata(), r.bode.magnitude_db[window])
    np.testing.assert_array_equal(cplt.lines[1, 0][0].get_ydata(), r.bode.phase_deg[window])
    gain = next(ln for ln in cplt.lines[0, 0] if ln.get_label() == "gain crossing")
    inside = [c.frequency_hz for c in r.gain_crossings if 1e-6 <= c.frequency_hz <= 1.0]
    np.testing.assert_allclose(gain.get_xdata(), inside)
    ax_m, ax_p = cplt.axes[:, 0]
    assert "dB" in ax_m.get_ylabel() and "deg" in ax_p.get_ylabel() and "Hz" in ax_p.get_xlabel()
    assert ax_m.get_title().startswith("gimbal loop broken at the plant input") and "deg" in ax_m.get_title()
    assert cplt.legend[0, 0] is ax_m.get_legend() is not None


def test_root_locus_plot(locus):
    cplt = check_contract(rb.root_locus_plot(locus), (1, 1))
    branches = cplt.lines[0, 0][0::3][: locus.loci.shape[1]]
    for j, line in enumerate(branches):
        np.testing.assert_array_equal(line.get_xdata(), locus.loci[:, j].real)
        np.testing.assert_array_equal(line.get_ydata(), locus.loci[:, j].imag)
    ax = cplt.axes[0, 0]
    assert ax.get_xlabel() == "real part (1/s)" and ax.get_ylabel() == "imaginary part (rad/s)"
    assert ax.get_title().startswith(f"root locus in K_W ({locus.unit})")


def test_response_plot(responses):
    lin, nl = responses
    cplt = check_contract(rb.response_plot([lin, nl]), (5, 1))
    scale = 60.0  # 2000 s is shown in min
    theta_lin, theta_nl = cplt.lines[0, 0]
    np.testing.assert_array_equal(theta_lin.get_xdata(), lin.time / scale)
    np.testing.assert_array_equal(theta_lin.get_ydata(), lin["theta"])
    np.testing.assert_array_equal(theta_nl.get_ydata(), nl["theta"])
    assert [ln.get_label() for ln in cplt.lines[4, 0]] == ["T_B, linear", "T_W, linear", "T_B, nonlinear",
                                                           "T_W, nonlinear"]
    assert cplt.axes[0, 0].get_ylabel() == "vehicle attitude (rad)"
    assert cplt.axes[4, 0].get_ylabel() == "gimbal torque / wheel torque (N*m)"
    assert cplt.axes[-1, 0].get_xlabel() == "time (min)"
    assert cplt.figure.get_suptitle() == f"attitude response, amplitude {lin.amplitude:g}"


def test_convergence_plot(table):
    cplt = check_contract(rb.convergence_plot(table), (1, 2))
    for j, errors in enumerate((table.resonance_error, table.antiresonance_error)):
        assert [ln.get_label() for ln in cplt.lines[0, j]] == list(errors)
        for line, err in zip(cplt.lines[0, j], errors.values(), strict=True):
            np.testing.assert_array_equal(line.get_xdata(), table.mode_counts)
            np.testing.assert_array_equal(line.get_ydata(), np.maximum(np.nanmax(np.abs(err), axis=1), 1e-16))
    assert cplt.axes[0, 0].get_xlabel() == "number of modes N"
    assert cplt.axes[0, 0].get_title() == f"first {table.k} resonances (gimbal free)"


def test_inertia_sweep_plot(sweep):
    cplt = check_contract(rb.inertia_sweep_plot(sweep), (1, 2))
    for i, line in enumerate(cplt.lines[0, 0]):
        np.testing.assert_array_equal(line.get_xdata(), sweep.factors)
        np.testing.assert_array_equal(line.get_ydata(), np.abs(sweep.antiresonance_gap[:, i]))
    for i, line in enumerate(cplt.lines[0, 1]):
        np.testing.assert_array_equal(line.get_ydata(), np.abs(sweep.resonance_gap[:, i]))
    assert cplt.axes[0, 1].get_ylabel() == "|resonance / pinned-free - 1|"


def test_coaxial_plots(spin):
    response, path = spin
    deg = 180 / math.pi
    on = path.time <= path.duration
    cplt = check_contract(rb.spin_axis_path_plot(path), (1, 1))
    np.testing.assert_allclose(cplt.lines[0, 0][0].get_xdata(), path.dtheta[on] * deg, rtol=1e-15)
    np.testing.assert_allclose(cplt.lines[0, 0][0].get_ydata(), path.dmu[on] * deg, rtol=1e-15)
    assert "deg" in cplt.axes[0, 0].get_xlabel() and "deg" in cplt.axes[0, 0].get_ylabel()
    snap = cx.construction_data(response)
    cplt = check_contract(rb.graphical_method_plot(snap, path), (1, 1))
    assert cplt.axes[0, 0].get_title() == f"graphical method: {snap.construction.kind}"
    hist = cx.reaction_torque_data(response)
    cplt = check_contract(rb.reaction_torque_plot(hist), (1, 1))
    np.testing.assert_array_equal(cplt.lines[0, 0][1].get_ydata(), hist.t_xr)
    assert "(N m)" in cplt.axes[0, 0].get_ylabel() and "(s)" in cplt.axes[0, 0].get_xlabel()
    cases = cx.spin_axis_cases_data({n: (c, 0.1, 1.0) for n, c in cx.example_clusters().items()})
    cplt = check_contract(rb.spin_axis_cases_plot(cases), (1, len(cases)))
    assert [a.get_title() for a in cplt.axes[0]] == [p.label for p in cases]
    cplt = check_contract(rb.linear_nonlinear_plot(path, path), (1, 1))
    assert len(cplt.lines[0, 0]) == 4


def test_linearisation_error_plot():
    table = cx.linearisation_error(cx.example_clusters()["oblate body"], 0.5, deviations_deg=(1, 4), points=801)
    cplt = check_contract(rb.linearisation_error_plot(table), (1, 1))
    np.testing.assert_array_equal(cplt.lines[0, 0][0].get_xdata(), table.deviation_deg)
    np.testing.assert_array_equal(cplt.lines[0, 0][0].get_ydata(), table.relative_error)
    assert "deg" in cplt.axes[0, 0].get_xlabel()
    assert table.plot().axes[0, 0].get_xscale() == "log"


# --- ax=: drawing on given Axes -------------------------------------------------------------------------
def test_single_axes_plots_draw_on_the_given_axes(locus, spin):
    _, path = spin
    for draw in (lambda ax: rb.root_locus_plot(locus, ax=ax), lambda ax: rb.spin_axis_path_plot(path, ax=ax),
                 lambda ax: rb.linear_nonlinear_plot(path, path, ax=ax)):
        fig, ax = plt.subplots()
        cplt = draw(ax)
        assert cplt.axes[0, 0] is ax and cplt.figure is fig
        assert len(fig.axes) == 1 and ax.lines


def test_multi_panel_plots_draw_on_the_given_axes(bode, margins_result, responses, table, sweep):
    cases = [
        ((2, 1), lambda ax: rb.bode_plot(bode, ax=ax)),
        ((2, 1), lambda ax: rb.margins_plot(margins_result, ax=ax)),
        ((5, 1), lambda ax: rb.response_plot(responses[0], ax=ax)),
        ((1, 2), lambda ax: rb.convergence_plot(table, ax=ax)),
        ((1, 2), lambda ax: rb.inertia_sweep_plot(sweep, ax=ax)),
    ]
    for shape, draw in cases:
        fig, axes = plt.subplots(*shape, squeeze=False)
        cplt = draw(list(axes.ravel()))  # a list works as well as an array
        assert cplt.figure is fig and cplt.axes.shape == shape
        assert all(a is b for a, b in zip(cplt.axes.ravel(), axes.ravel(), strict=True))
        assert len(fig.axes) == axes.size


def test_given_axes_keep_the_data_and_the_title_goes_on_the_top_panel(responses):
    fig, axes = plt.subplots(5, 1)
    cplt = rb.response_plot(responses[0], ax=axes, title="given")
    assert axes[0].get_title() == "given" and fig.get_suptitle() == ""
    np.testing.assert_array_equal(cplt.lines[0, 0][0].get_ydata(), responses[0]["theta"])


def test_wrong_axes_are_refused(bode, locus):
    _, ax = plt.subplots()
    with pytest.raises(ParameterError, match="2 matplotlib Axes"):
        rb.bode_plot(bode, ax=ax)
    with pytest.raises(ParameterError, match="1 matplotlib Axes"):
        rb.root_locus_plot(locus, ax=[ax, ax])
    with pytest.raises(ParameterError, match="Axes"):
        rb.root_locus_plot(locus, ax="not an axes")
    with pytest.raises(ParameterError, match="BodeData"):
        rb.bode_plot(locus)


# --- .plot() on the data objects ------------------------------------------------------------------------
def test_data_objects_plot_themselves(bode, margins_result, locus, responses, table, sweep, spin):
    response, path = spin
    snap = cx.construction_data(response)
    for obj, kwargs, shape in [
        (bode, {"title": "t"}, (2, 1)), (margins_result, {"fmin": 1e-5, "fmax": 1.0}, (2, 1)),
        (locus, {"legend": False}, (1, 1)), (responses[0], {}, (5, 1)), (table, {}, (1, 2)), (sweep, {}, (1, 2)),
        (path, {}, (1, 1)), (cx.reaction_torque_data(response), {}, (1, 1)),
    ]:
        check_contract(obj.plot(**kwargs), shape)
    assert bode.plot(title="t").axes[0, 0].get_title() == "t"
    check_contract(snap.plot(path), (1, 1))
    _, ax = plt.subplots()
    assert locus.plot(ax=ax).axes[0, 0] is ax


# --- save_figure ----------------------------------------------------------------------------------------
def test_save_figure_takes_a_figure_or_a_control_plot(tmp_path, locus):
    cplt = rb.root_locus_plot(locus)
    assert plots.save_figure(cplt, tmp_path / "a.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert plots.save_figure(cplt.figure, tmp_path / "b.svg").read_text().lstrip().startswith("<?xml")
    with pytest.raises(ParameterError, match="Figure or a ControlPlot"):
        plots.save_figure(cplt.axes[0, 0], tmp_path / "c.png")
    with pytest.raises(ParameterError, match=r"\.png, \.svg or \.pdf"):
        plots.save_figure(cplt, tmp_path / "d.jpg")
    assert not (tmp_path / "c.png").exists() and not (tmp_path / "d.jpg").exists()


def test_figure_helpers_are_public():
    from reactionboom.plots import figures

    assert plots.save_figure is figures.save_figure is rb.save_figure
    assert plots.check_figure_path is figures.check_figure_path
    assert plots.check_figure_path("x.PDF").suffix == ".PDF"
    for name in plots.__all__:
        assert getattr(plots, name) is not None


def test_root_locus_plot_frames_the_moving_branches_and_marks_crossings(model4):
    """Issue 13: the default frame holds the loci that move (the librations, the filter, flexible 1), not
    the 4th flexible mode at 1.36 rad/s; gains are marked; each crossing is a diamond on the imaginary
    axis; the legend sits outside the axes."""
    from reactionboom.plots.locus import framed_loci, gain_marks, locus_window

    rl = rb.root_locus(model4, "D_B", gimbal=rb.DEFAULT_GIMBAL_LOOP, wheel=rb.DEFAULT_WHEEL_LOOP)
    framed = {rl.labels[j] for j in framed_loci(rl)}
    assert {"libration 2", "flexible 1", "filter"} <= framed and "flexible 4" not in framed
    xlim, ylim = locus_window(rl)
    assert ylim[1] < 0.2 < abs(rl.loci[0, rl.labels.index("flexible 2")])  # flexible 2 (0.34 rad/s) left out
    assert xlim[1] > rl.loci[:, rl.labels.index("flexible 1")].real.max() > 0  # the right half-plane is in view
    cplt = rb.root_locus_plot(rl)
    ax = cplt.axes[0, 0]
    n = 3 * rl.loci.shape[1] + (1 if len(rl.zeros) else 0)
    extra = cplt.lines[0, 0][n:]
    crossings = extra[-1]
    np.testing.assert_allclose(np.abs(crossings.get_ydata()), np.tile([c.frequency for c in rl.crossings], 2))
    assert np.all(crossings.get_xdata() == 0)
    marks = gain_marks(rl)
    assert 3 <= len(marks) <= 8 and all(len(line.get_xdata()) == len(marks) for line in extra[:-1])
    box = ax.get_legend().get_window_extent()
    assert box.x0 >= ax.get_window_extent().x1  # the legend does not cover the data
    assert any("flexible 1 into the RHP at D_B = " in t.get_text() for t in ax.texts)


# --- robustness pictures (reactionboom.plots.robust) ------------------------------------------------------
def test_pole_cloud_plot_colours_by_met_and_zooms_on_the_flexible_modes():
    from reactionboom.plots.robust import pole_cloud_plot

    poles = np.array([[-1e-4 + 1e-3j, -1e-4 - 1e-3j, -2e-4 + 0.08j, -2e-4 - 0.08j],
                      [-1.2e-4 + 1.1e-3j, -1.2e-4 - 1.1e-3j, 1e-5 + 0.085j, 1e-5 - 0.085j],
                      [-0.9e-4 + 0.9e-3j, -0.9e-4 - 0.9e-3j, -3e-4 + 0.075j, -3e-4 - 0.075j]])
    flexible = np.tile([False, False, True, True], (3, 1))
    cplt = check_contract(pole_cloud_plot(poles, [True, False, True], flexible=flexible, title="cloud"), (1, 2))
    met_line, failed_line = cplt.lines[0, 0]
    np.testing.assert_array_equal(met_line.get_xdata(), np.concatenate([poles[0].real, poles[2].real]))
    np.testing.assert_array_equal(failed_line.get_ydata(), poles[1].imag)
    zoom_met, zoom_failed = cplt.lines[0, 1]
    np.testing.assert_array_equal(zoom_met.get_ydata(), np.concatenate([poles[0, 2:].imag, poles[2, 2:].imag]))
    assert np.all(np.abs(zoom_failed.get_ydata()) > 0.05)  # only the flexible pair
    assert met_line.get_color() != failed_line.get_color()
    ax = cplt.axes[0, 0]
    assert ax.get_xlabel() == "real part (1/s)" and ax.get_ylabel() == "imaginary part (rad/s)"
    assert "2 samples" in ax.get_legend().get_texts()[0].get_text()
    # default zoom: the lightly damped poles (damping below 0.05): the flexible pairs here
    default = pole_cloud_plot(poles)
    assert len(default.lines[0, 1][0].get_xdata()) == 6
    with pytest.raises(ParameterError):
        pole_cloud_plot(poles, [True])


def test_requirement_histograms_plot_counts_every_finite_sample_and_draws_the_requirement():
    from reactionboom.plots.robust import requirement_histograms_plot

    rng = np.random.default_rng(3)
    values = np.column_stack([rng.normal(0.72, 0.02, 50), rng.lognormal(1.2, 0.2, 50)])
    values[7, 1] = np.inf  # an infinite gain margin: not drawn, counted in the title
    cplt = requirement_histograms_plot(values, [0.7, 2.0], names=["rigid_damping", "min_gain_margin_gimbal"],
                                       relations=[">=", ">="], units=["", ""], title="histograms")
    check_contract(cplt, (1, 2))
    for j, (ax, artists) in enumerate(zip(cplt.axes.flat, cplt.lines.flat, strict=True)):
        *bars, line = artists
        assert sum(b.get_height() for b in bars) == np.sum(np.isfinite(values[:, j]))
        assert list(line.get_xdata()) == [[0.7, 2.0][j]] * 2
        assert ax.get_ylabel() == "samples" and ax.get_xlabel().endswith("(-)")
    assert "1 of 50 not finite" in cplt.axes[0, 1].get_title()


def test_bode_band_plot_envelope_brackets_every_sample(model4):
    from reactionboom.plots.robust import bode_band_plot
    from reactionboom.robust.worst import loop_responses

    g, w = rb.DEFAULT_GIMBAL_LOOP, rb.DEFAULT_WHEEL_LOOP
    base = rb.nominal()
    models = [rb.BoomModel(base.__class__(**{**base.__dict__, "tip": rb.params.TipMass(mass=base.tip.mass * k)}),
                           n_modes=4) for k in (0.9, 1.0, 1.1)]
    f = np.logspace(-4, -1, 120)
    L = loop_responses([(m, g, w) for m in models], f)
    assert L.shape == (3, 120)
    direct = rb.freqresp(rb.loops.loop_transfer(models[2], "gimbal", g, w), 2 * np.pi * f, input=0, output=0)
    np.testing.assert_allclose(L[2], direct)
    cplt = check_contract(bode_band_plot(f, L, nominal=L[1]), (2, 1))
    upper, lower, nominal_line = cplt.lines[0, 0]
    mag = 20 * np.log10(np.abs(L))
    assert np.all(upper.get_ydata() >= mag - 1e-12) and np.all(lower.get_ydata() <= mag + 1e-12)
    np.testing.assert_allclose(upper.get_ydata(), mag.max(axis=0))
    np.testing.assert_allclose(nominal_line.get_ydata(), mag[1])
    p_upper, p_lower, p_nominal = cplt.lines[1, 0]
    assert np.all(p_lower.get_ydata() <= p_nominal.get_ydata() + 1e-9)
    assert np.all(p_upper.get_ydata() >= p_nominal.get_ydata() - 1e-9)
    # the band is widest near the first flexible resonance (0.0136 Hz nominal), where the tip mass moves it
    spread = upper.get_ydata() - lower.get_ydata()
    assert 0.008 < f[np.argmax(spread)] < 0.02 and spread.max() > 2 * spread[0]
    assert cplt.axes[1, 0].get_xlabel() == "frequency (Hz)" and "(dB)" in cplt.axes[0, 0].get_ylabel()
    assert "(deg)" in cplt.axes[1, 0].get_ylabel() and cplt.axes[0, 0].get_title()


def test_sensitivity_plot_bars_are_the_given_values():
    from reactionboom.plots.robust import sensitivity_plot

    S = np.array([[0.8, -0.3, 0.05], [-0.6, 0.1, 0.4]])
    names = ["boom.bending_stiffness", "tip.mass", "gimbal_loop.delay"]
    cplt = check_contract(sensitivity_plot(names, S, requirements=["gain margin", "rigid damping"]), (1, 1))
    widths = [b.get_width() for b in cplt.lines[0, 0]]
    np.testing.assert_array_equal(widths, S.ravel())
    ax = cplt.axes[0, 0]
    assert [t.get_text() for t in ax.get_yticklabels()] == names
    assert ax.get_xlabel() == "rank correlation (-)" and ax.get_title()
    with pytest.raises(ParameterError):
        sensitivity_plot(names[:2], S)
